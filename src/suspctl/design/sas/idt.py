"""Input-decoupling transformations (IDT): modal forces/torques -> corner forces.

The body feels the corner actuator forces ``F`` as modal (generalised) forces
``f = G F`` with one row per modal coordinate: heave ``[1, 1, ...]``, pitch (nose
down +) ``[-x_c]``, roll (right side down +) ``[y_c]``.  The IDT is the matrix that
realises a demanded modal force vector: ``F = T f`` with ``G T = I``.

* pitch-plane half car (study 003, eq. 3.27): ``G = [[1, 1], [-a, b]]`` and
  ``T = 1/(a+b) [[b, -1], [a, 1]]``;
* roll-plane half car: ``G = [[1, 1], [w/2, -w/2]]``, ``T = [[1/2, 1/w], [1/2, -1/w]]``;
* roll-plane half car pivoting about a front joint (study 004): the rows are pitch
  about the pivot ``[L, L]`` and roll;
* full car: heave, pitch and roll fix three of the four corner forces; the fourth
  combination, *warp* ``[+1, -1, -1, +1]`` (fl, fr, rl, rr; diagonal pairs), moves no
  body DOF, and is added so that ``G`` is square and ``T = G^-1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model import require_model
from ...params import FullCar, HalfCarPitch, HalfCarRoll, QuarterCar
from ...signals import CORNER_SETS, force_input

__all__ = ["IDT", "idt_pitch", "idt_roll", "idt_full", "idt_for"]


@dataclass(frozen=True)
class IDT:
    """An input-decoupling transformation.

    Attributes
    ----------
    modes : tuple of str
        Modal coordinates, e.g. ``("heave", "pitch")``.
    corners : tuple of str
        Corner suffixes of the actuators, in order.
    G : ndarray, shape (n_modes, n_corners)
        Modal force of unit corner forces.
    T : ndarray, shape (n_corners, n_modes)
        Corner forces realising unit modal forces (``G @ T = I``).
    """

    modes: tuple
    corners: tuple
    G: np.ndarray
    T: np.ndarray

    @property
    def actuators(self) -> list[str]:
        """The actuator inputs, in corner order (``force`` / ``force_<c>``)."""
        return [force_input(c) for c in self.corners]

    def corner_forces(self, modal) -> np.ndarray:
        """Corner forces [N] for modal forces/torques [N, N·m].

        Parameters
        ----------
        modal : array_like, shape (n_modes,)
            Modal forces [N] and torques [N·m], in :attr:`modes` order.

        Returns
        -------
        ndarray, shape (n_corners,)
        """
        return self.T @ np.asarray(modal, dtype=float)

    def modal_forces(self, corner) -> np.ndarray:
        """Modal forces [N] and torques [N·m] produced by corner forces.

        Parameters
        ----------
        corner : array_like, shape (n_corners,)
            Corner forces [N], in :attr:`corners` order.

        Returns
        -------
        ndarray, shape (n_modes,)
        """
        return self.G @ np.asarray(corner, dtype=float)


def _make(modes, corners, G) -> IDT:
    G = np.asarray(G, dtype=float)
    if G.shape[0] == G.shape[1]:
        T = np.linalg.inv(G)
    else:  # more actuators than modal coordinates: minimum-norm forces (003 eq. 3.15)
        T = G.T @ np.linalg.inv(G @ G.T)
    return IDT(tuple(modes), tuple(corners), G, T)


def idt_pitch(front_distance: float, rear_distance: float) -> IDT:
    """Study 003 eq. (3.27): (heave force, pitch torque) -> (front, rear) forces.

    Parameters
    ----------
    front_distance : float
        Centre of gravity to front axle [m].
    rear_distance : float
        Centre of gravity to rear axle [m].

    Returns
    -------
    IDT
    """
    a, b = float(front_distance), float(rear_distance)
    return _make(("heave", "pitch"), CORNER_SETS["pitch"], [[1.0, 1.0], [-a, b]])


def idt_roll(track_width: float, pitch_arm: float | None = None) -> IDT:
    """(heave force, roll torque) -> (left, right); with ``pitch_arm`` L the first
    coordinate is the pitch torque about a front pivot, ``L (F_l + F_r)``.

    Parameters
    ----------
    track_width : float
        Distance between the left and right actuators [m].
    pitch_arm : float, optional
        Distance from the front pivot to the actuators [m].

    Returns
    -------
    IDT
    """
    h = 0.5 * float(track_width)
    if pitch_arm is None:
        return _make(("heave", "roll"), CORNER_SETS["roll"], [[1.0, 1.0], [h, -h]])
    L = float(pitch_arm)
    return _make(("pitch", "roll"), CORNER_SETS["roll"], [[L, L], [h, -h]])


def idt_full(car: FullCar) -> IDT:
    """(heave, pitch, roll, warp) -> (fl, fr, rl, rr) for a full car.

    Parameters
    ----------
    car : FullCar
        The full car (corner positions [m]).

    Returns
    -------
    IDT
    """
    rows = {"heave": [], "pitch": [], "roll": [], "warp": []}
    warp = {"fl": 1.0, "fr": -1.0, "rl": -1.0, "rr": 1.0}
    for c in CORNER_SETS["full"]:
        x, y = car.corner_position(c)
        rows["heave"].append(1.0)
        rows["pitch"].append(-x)
        rows["roll"].append(y)
        rows["warp"].append(warp[c])
    return _make(tuple(rows), CORNER_SETS["full"], list(rows.values()))


def idt_for(model) -> IDT:
    """The IDT of a car (trivial, heave only, for a quarter car).

    Parameters
    ----------
    model : CarModel
        The car; its parameters give the geometry.

    Returns
    -------
    IDT

    Raises
    ------
    TypeError
        ``model`` is not a :class:`~suspctl.model.CarModel` (wrap parameters with
        :func:`suspctl.model.car_model`), or its car has no IDT.
    """
    params = require_model(model, "idt_for").params
    if isinstance(params, QuarterCar):
        return _make(("heave",), CORNER_SETS["quarter"], [[1.0]])
    if isinstance(params, HalfCarPitch):
        return idt_pitch(params.front_distance, params.rear_distance)
    if isinstance(params, HalfCarRoll):
        return idt_roll(params.strut_track, params.pitch_arm)
    if isinstance(params, FullCar):
        return idt_full(params)
    raise TypeError(f"no input-decoupling transformation for {type(params).__name__}")
