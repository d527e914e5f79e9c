"""Skyhook damping: the ideal (active) law and the clipped semi-active damper.

Ideal skyhook: each corner's actuator pushes against the body's absolute vertical
velocity above it, ``F_c = -c_sky v_body,c`` -- a damper to an inertial "sky".  A
linear controller (:func:`skyhook_design`).

Clipped (semi-active) skyhook: a controllable damper replaces the passive one.  It
can only produce force against the relative velocity ``v_rel = travel_vel`` (it
dissipates), with a coefficient between ``c_min`` and ``c_max``:

    c = clip(c_sky v_body / v_rel, c_min, c_max)  if v_body v_rel > 0
    c = c_min                                      otherwise
    F = -c v_rel

so its power ``F v_rel = -c v_rel² <= 0`` at all times.  This is a nonlinear system;
:meth:`SemiActiveSkyhook.simulate` integrates it (``scipy.integrate.solve_ivp``) with
the road interpolated linearly between samples.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.integrate import solve_ivp

from ...docstrings import fill_doc
from ...errors import SolverError
from ...model import CarModel, require_model
from ...params import FullCar, HalfCarPitch, HalfCarRoll, QuarterCar
from ...plants import plant as build_plant
from ...sim import Response, check_time, input_array
from ..result import ROAD_PARAMETERS, DesignResult
from .law import (
    actuator_inputs,
    body_velocity_sensor,
    corner_sensor,
    corner_velocity_feedback,
)

__all__ = ["skyhook_design", "SemiActiveSkyhook", "clipped_skyhook", "body_velocity_sensor"]


def skyhook_design(model, c_sky: float | dict, name: str = "skyhook") -> DesignResult:
    """Ideal skyhook on every corner of a car.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car (displacement or velocity form); a bare plant is enough (it needs
        ``heave_vel`` or ``body_vel_<c>`` outputs).
    c_sky : float or dict
        Skyhook coefficient [N·s/m], one for all corners or ``{force_name: c}``.
    name : str
        The design's name.

    Returns
    -------
    DesignResult
        ``gains = {"c_sky_<force>": c}`` [N·s/m]; ``info["law"]`` states the law.
    """
    return corner_velocity_feedback(
        model, c_sky, body_velocity_sensor, -1.0, "c_sky",
        "F_c = -c_sky * body velocity above corner c (ideal, active)", name)


def _without_strut_damping(params):
    """The same car with its passive strut dampers removed (the semi-active damper
    replaces them)."""
    if isinstance(params, QuarterCar):
        return dataclasses.replace(params, damping=0.0)
    if isinstance(params, (HalfCarPitch, HalfCarRoll, FullCar)):
        changes = {name: dataclasses.replace(c, damping=0.0) for name, c in params.corners.items()}
        return dataclasses.replace(params, **changes)
    raise TypeError(f"no semi-active model for {type(params).__name__}")


@dataclass(frozen=True)
class SemiActiveSkyhook:
    """Clipped skyhook damper on every corner (see module docstring).

    The controller is nonlinear, so this result has no linear closed loop: its
    ``closed_loop`` is the object itself (:meth:`simulate` integrates it) and its
    ``controller`` is the clipped law :meth:`damping`.

    Attributes
    ----------
    plant : control.StateSpace
        The car without its passive strut dampers, displacement form.
    c_sky : float
        Skyhook coefficient [N·s/m].
    c_min : float
        The controllable damper's lowest coefficient [N·s/m].
    c_max : float
        The controllable damper's highest coefficient [N·s/m].
    timings : dict
        ``{"wall_s": seconds to build it}``.
    """

    plant: control.StateSpace
    c_sky: float
    c_min: float
    c_max: float
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def actuators(self) -> list[str]:
        """The damper force inputs (``force`` / ``force_<c>``)."""
        return actuator_inputs(self.plant)

    @property
    def controller(self):
        """The clipped law: a function ``(v_body [m/s], v_rel [m/s]) -> coefficient
        [N·s/m]`` (:meth:`damping`); nonlinear, so not a ``control.StateSpace``."""
        return self.damping

    @property
    def closed_loop(self) -> SemiActiveSkyhook:
        """The nonlinear closed loop: this object (simulate it with :meth:`simulate`)."""
        return self

    def close(self, plant) -> SemiActiveSkyhook:
        """The same clipped law on another car.

        Parameters
        ----------
        plant : CarModel or control.StateSpace
            A :class:`~suspctl.model.CarModel` (its passive strut dampers are removed
            first, as :func:`clipped_skyhook` does), or a displacement-form plant
            already without them (taken as it is).

        Returns
        -------
        SemiActiveSkyhook
        """
        start = time.perf_counter()
        if isinstance(plant, CarModel):
            plant = build_plant(_without_strut_damping(plant.params))
        if not isinstance(plant, control.StateSpace):
            raise TypeError(f"plant must be a CarModel or a control.StateSpace, got "
                            f"{type(plant).__name__}")
        return SemiActiveSkyhook(plant, self.c_sky, self.c_min, self.c_max,
                                 {"wall_s": time.perf_counter() - start})

    def damping(self, v_body: np.ndarray, v_rel: np.ndarray) -> np.ndarray:
        """Damper coefficient demanded by the clipped skyhook law [N·s/m].

        Parameters
        ----------
        v_body : array_like
            Body velocity above each damper [m/s].
        v_rel : array_like
            Relative (travel) velocity of each damper [m/s].

        Returns
        -------
        ndarray
            ``clip(c_sky v_body / v_rel, c_min, c_max)`` where the damper can dissipate
            (``v_body v_rel > 0``), else ``c_min``.
        """
        v_body, v_rel = np.asarray(v_body, float), np.asarray(v_rel, float)
        dissipative = v_body * v_rel > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(dissipative, self.c_sky * v_body / np.where(v_rel == 0, 1, v_rel), 0.0)
        return np.where(dissipative, np.clip(ratio, self.c_min, self.c_max), self.c_min)

    @fill_doc(road=ROAD_PARAMETERS)
    def simulate(self, road, t, rtol: float = 1e-8, **road_kwargs) -> Response:
        """Nonlinear simulation on a road.

        Parameters
        ----------
        {road}
        rtol : float
            Relative tolerance of :func:`scipy.integrate.solve_ivp`.
        **road_kwargs
            Road options of :func:`suspctl.roads.road_inputs` (``speed`` [m/s], ...).

        Returns
        -------
        Response
            Outputs: the plant outputs, the damper forces ``force_<c>`` [N], their
            coefficients ``damping_<c>`` [N·s/m] and powers ``power_<c>`` = force ·
            travel rate [W] (never positive).

        Raises
        ------
        SolverError
            The integrator failed (its message is included).
        """
        p = self.plant
        t, _ = check_time(t)
        u_all = input_array(p, road, t, **road_kwargs)
        A, B, C, D = (np.asarray(x) for x in (p.A, p.B, p.C, p.D))
        fi = [p.input_labels.index(a) for a in self.actuators]
        ri = [k for k in range(len(p.input_labels)) if k not in fi]
        iv = [p.output_labels.index(body_velocity_sensor(a)) for a in self.actuators]
        ir = [p.output_labels.index(corner_sensor(a, "travel_vel")) for a in self.actuators]
        if np.any(D[np.ix_(iv + ir, fi)]) or np.any(D[np.ix_(iv + ir, ri)]):
            raise ValueError("velocity sensors with feedthrough are not supported")
        road_u = u_all[ri]

        def road_at(tt):
            return np.array([np.interp(tt, t, r) for r in road_u])

        def force(x):
            vb, vr = C[iv] @ x, C[ir] @ x
            return -self.damping(vb, vr) * vr

        def rhs(tt, x):
            return A @ x + B[:, ri] @ road_at(tt) + B[:, fi] @ force(x)

        sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(A.shape[0]), t_eval=t, rtol=rtol,
                        atol=1e-10, max_step=float(t[1] - t[0]) * 4)
        if not sol.success:
            raise SolverError(f"semi-active simulation failed: {sol.message}; try a "
                              "looser rtol or a smaller time step")
        X = sol.y
        vb, vr = C[iv] @ X, C[ir] @ X
        c = self.damping(vb, vr)
        F = -c * vr
        U = u_all.copy()
        U[fi] = F
        Y = C @ X + D @ U
        names = list(p.output_labels)
        extra, extra_names = [], []
        for k, a in enumerate(self.actuators):
            corner = a[len("force"):]
            extra += [F[k], c[k], F[k] * vr[k]]
            extra_names += [a, "damping" + corner, "power" + corner]
        return Response(t, np.vstack([Y] + [np.atleast_2d(e) for e in extra]),
                        tuple(names + extra_names), U, tuple(p.input_labels),
                        f"{p.name}_semi_active", X[:, -1])


def clipped_skyhook(model, c_sky: float, c_min: float, c_max: float) -> SemiActiveSkyhook:
    """Semi-active clipped skyhook for a car (its passive strut dampers replaced).

    Parameters
    ----------
    model : CarModel
        The car (parameters needed: the dampers are removed from them).
    c_sky : float
        Skyhook coefficient [N·s/m].
    c_min : float
        The controllable damper's lowest coefficient [N·s/m], ``>= 0``.
    c_max : float
        Its highest coefficient [N·s/m], ``>= c_min``.

    Returns
    -------
    SemiActiveSkyhook

    Raises
    ------
    TypeError
        ``model`` is not a :class:`~suspctl.model.CarModel` (wrap parameters with
        :func:`suspctl.model.car_model`).
    """
    start = time.perf_counter()
    model = require_model(model, "clipped_skyhook")
    for name, v in (("c_sky", c_sky), ("c_min", c_min), ("c_max", c_max)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name} = {v!r}: must be finite and >= 0 [N·s/m]")
    if c_min > c_max:
        raise ValueError(f"c_min = {c_min} exceeds c_max = {c_max}")
    p = build_plant(_without_strut_damping(model.params))
    return SemiActiveSkyhook(p, float(c_sky), float(c_min), float(c_max),
                             {"wall_s": time.perf_counter() - start})
