"""The design protocol and the result object most design functions return.

Every result of :mod:`suspctl.design` satisfies :class:`Design`: it has a
``controller``, a ``closed_loop``, ``timings`` (seconds by phase, ``"wall_s"`` the whole
design) and ``close(plant)`` (the same controller closed on another plant with the same
signals).  :class:`DesignResult` is the linear controller's result; the other results
(:class:`~suspctl.design.pid.PidStudy`, :class:`~suspctl.design.limits.TunedToLimits`,
:class:`~suspctl.design.passive.PassiveResult`,
:class:`~suspctl.design.velocity.skyhook.SemiActiveSkyhook`, the fixed-gain H∞ designs) follow
the same protocol, each in its own way (see :class:`Design`).  The one exception is
:class:`~suspctl.design.hinf.scheduled.ScheduledHinfDesign`: its law ``(K0 + θ K1) x`` is
bilinear in θ and the states, so it has no single LTI controller; ``close(plant)`` and
``close_at(plant, θ)`` freeze it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import control
import numpy as np

from ..closedloop import close_loop, loop_transfer, require_stable, with_state_outputs
from ..docstrings import fill_doc
from ..plants.silent import silent_modes

__all__ = ["Design", "DesignResult", "static_controller", "combine_controllers", "finish",
           "empty_controller", "ROAD_PARAMETERS"]

#: numpydoc lines of the ``road`` and ``t`` parameters of a design's ``simulate``
#: (filled in with :func:`suspctl.docstrings.fill_doc`).
ROAD_PARAMETERS = """
road : Profile or dict or ndarray
    The road profile, or the input samples by name.
t : ndarray
    Evenly spaced times [s].
"""


@runtime_checkable
class Design(Protocol):
    """What every design result offers (a :class:`typing.Protocol`, checked with
    ``isinstance(result, Design)``).

    Parameters
    ----------
    *args, **kwargs
        None: a protocol is not instantiated.

    Attributes
    ----------
    controller : object
        A linear design's is a ``control.StateSpace`` (inputs: the sensors, plant
        output names; outputs: the actuator forces); a passive design's is an empty one;
        the semi-active skyhook's is its clipped law (a function).
    closed_loop : object
        A linear design's is the controller closed on the design's plant by signal
        name; a passive design's is the chosen car's plant; the semi-active skyhook's
        is the object itself (nonlinear: simulate it).
    timings : dict
        Wall-clock seconds by phase; ``"wall_s"`` is the whole design.
    """

    controller: object
    closed_loop: object
    timings: dict

    def close(self, plant):
        """The same controller closed on ``plant`` (same signals), by name.

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            Another plant with the design's sensor outputs and actuator inputs (e.g.
            a perturbed car, ``model.replace(sprung_mass=...).plant``); a passive
            design needs the :class:`~suspctl.model.CarModel` (its parameters).
        """

@dataclass(frozen=True)
class DesignResult:
    """A controller, its closed loop and how it was obtained.

    Attributes
    ----------
    name : str
        Design family and variant (e.g. ``"sas_both"``).
    plant : control.StateSpace
        The plant the caller passed (``model.plant`` for a
        :class:`~suspctl.model.CarModel`), named signals.  A state-feedback design
        is closed on :func:`~suspctl.closedloop.with_state_outputs` of it.
    controller : control.StateSpace
        Inputs: the sensors (plant output names); outputs: actuator forces.
    closed_loop : control.StateSpace
        Built with :func:`control.interconnect` by signal name: inputs are the roads,
        outputs every plant output plus the actuator forces.
    gains : dict
        The design's parameters by name, SI units (e.g. ``{"kp": ..., "kd": ...}``).
    sensors : tuple of str
        The controller's inputs (plant outputs, or ``state_<s>`` for full-state
        feedback).
    actuators : tuple of str
        The controller's outputs (plant force inputs).
    info : dict
        Method-specific details (tuning history, weights, notes on measurability).
    timings : dict
        Wall-clock seconds of the design's phases by name; ``"wall_s"`` is the whole
        design (every result of :mod:`suspctl.design` has it).
    """

    name: str
    plant: control.StateSpace
    controller: control.StateSpace
    closed_loop: control.StateSpace
    gains: dict
    sensors: tuple
    actuators: tuple
    info: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    def __init_subclass__(cls, **kwargs):
        # keep the short repr in subclasses: @dataclass only writes a __repr__ the
        # class body does not define, and this runs before the decorator
        super().__init_subclass__(**kwargs)
        if "__repr__" not in cls.__dict__:
            cls.__repr__ = DesignResult.__repr__

    def __repr__(self) -> str:
        from ..display import design_repr

        return design_repr(self)

    def _repr_html_(self) -> str:
        """Gains, γ, stability, timings and specs (not whole matrices), for Jupyter."""
        from ..display import design_html

        return design_html(self)

    def modes(self):
        """Closed-loop modes (:func:`suspctl.analysis.modes` of the closed loop).

        Returns
        -------
        Modes
        """
        from ..analysis.modes import modes

        return modes(self.closed_loop)

    def loop(self, actuator: str) -> control.StateSpace:
        """Loop transfer broken at one actuator (the others closed), for margins.

        Parameters
        ----------
        actuator : str
            The actuator input at which the loop is broken (e.g. ``"force"``).

        Returns
        -------
        control.StateSpace
            See :func:`suspctl.closedloop.loop_transfer`.
        """
        return loop_transfer(self._target(self.plant), self.controller, actuator)

    def poles(self) -> np.ndarray:
        """Closed-loop poles (eigenvalues of the closed loop's A) [1/s]."""
        return np.linalg.eigvals(np.asarray(self.closed_loop.A))

    def _target(self, plant: control.StateSpace) -> control.StateSpace:
        """``plant``, with state outputs when the controller feeds states back."""
        if any(s not in plant.output_labels for s in self.sensors):
            return with_state_outputs(plant)
        return plant

    def close(self, plant: control.StateSpace) -> control.StateSpace:
        """The same controller closed on another plant with the same signals (e.g. a
        perturbed car), by name.

        A state-feedback controller whose sensors are the plant's states (``state_<s>``)
        is closed on :func:`~suspctl.closedloop.with_state_outputs` of ``plant``.

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            The other plant (a :class:`~suspctl.model.CarModel` gives its ``plant``).

        Returns
        -------
        control.StateSpace
            The closed loop (inputs the roads, outputs every plant output plus the
            actuator forces), not checked for stability.

        Raises
        ------
        UnknownNameError
            A sensor or actuator of the controller is not a signal of ``plant`` (for
            instance a displacement-form design on a velocity-form plant).
        """
        from ..errors import UnknownNameError
        from ..model import CarModel

        if isinstance(plant, CarModel):
            plant = plant.plant
        if not isinstance(plant, control.StateSpace):
            raise TypeError(f"plant must be a control.StateSpace or a CarModel, got "
                            f"{type(plant).__name__}")
        target = self._target(plant)
        missing = [s for s in self.sensors if s not in target.output_labels]
        missing += [a for a in self.actuators if a not in plant.input_labels]
        if missing:
            raise UnknownNameError(
                f"design {self.name!r} cannot be closed on plant {plant.name!r}: its "
                f"signals {missing} are not outputs/inputs of that plant (outputs: "
                f"{', '.join(plant.output_labels)}; inputs: {', '.join(plant.input_labels)}); "
                f"build the plant in the design's form (inputs {list(self.plant.input_labels)})")
        return close_loop(target, self.controller, name=f"{self.name}_closed_{plant.name}")

    @fill_doc(road=ROAD_PARAMETERS)
    def simulate(self, road, t, **road_kwargs):
        """Closed-loop response on a road (see :func:`suspctl.simulate`).

        Parameters
        ----------
        {road}
        **road_kwargs
            Road options of :func:`suspctl.roads.road_inputs` (``speed`` [m/s], ...).

        Returns
        -------
        Response
        """
        from ..sim import simulate

        return simulate(self.closed_loop, road, t, **road_kwargs)


def static_controller(gain: np.ndarray, sensors: list[str], actuators: list[str],
                      name: str) -> control.StateSpace:
    """A memoryless controller ``force = gain @ sensors`` with named signals.

    Parameters
    ----------
    gain : array_like, shape (len(actuators), len(sensors))
        Force per unit sensor signal (e.g. N/m, N·s/m).
    sensors : list of str
        Input names (plant outputs).
    actuators : list of str
        Output names (plant force inputs).
    name : str
        The controller's system name.

    Returns
    -------
    control.StateSpace
    """
    gain = np.atleast_2d(np.asarray(gain, dtype=float))
    if gain.shape != (len(actuators), len(sensors)):
        raise ValueError(f"gain has shape {gain.shape}, expected "
                         f"({len(actuators)}, {len(sensors)}) for actuators {actuators} "
                         f"and sensors {sensors}")
    if not np.all(np.isfinite(gain)):
        raise ValueError("controller gain contains NaN or infinite entries")
    return control.ss(np.zeros((0, 0)), np.zeros((0, len(sensors))),
                      np.zeros((len(actuators), 0)), gain, inputs=list(sensors),
                      outputs=list(actuators), name=name)


def combine_controllers(controllers, name: str = "combined") -> control.StateSpace:
    """Controllers acting in parallel: inputs are the union of their sensors (shared
    by name), outputs the union of their actuators, forces on the same actuator add.

    Parameters
    ----------
    controllers : iterable of control.StateSpace
        Named controllers.
    name : str
        The combined system's name.

    Returns
    -------
    control.StateSpace
    """
    controllers = [c if isinstance(c, control.StateSpace) else control.ss(c) for c in controllers]
    inputs, outputs, states = [], [], []
    for c in controllers:
        inputs += [i for i in c.input_labels if i not in inputs]
        outputs += [o for o in c.output_labels if o not in outputs]
        states += [f"{c.name}_{s}" for s in c.state_labels]
    n = len(states)
    A = np.zeros((n, n))
    B = np.zeros((n, len(inputs)))
    C = np.zeros((len(outputs), n))
    D = np.zeros((len(outputs), len(inputs)))
    k = 0
    for c in controllers:
        q = c.nstates
        ii = [inputs.index(i) for i in c.input_labels]
        oo = [outputs.index(o) for o in c.output_labels]
        A[k:k + q, k:k + q] = np.asarray(c.A)
        B[k:k + q, ii] += np.asarray(c.B)
        C[np.ix_(oo, range(k, k + q))] += np.asarray(c.C)
        D[np.ix_(oo, ii)] += np.asarray(c.D)
        k += q
    return control.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=states, name=name)


def empty_controller(name: str = "none") -> control.StateSpace:
    """A controller with no sensors, no actuators and no states (a passive car's).

    Parameters
    ----------
    name : str
        The system name.

    Returns
    -------
    control.StateSpace
        Zero inputs, zero outputs, zero states; closing it on a plant leaves the plant.
    """
    return control.ss(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)),
                      np.zeros((0, 0)), name=name)


def finish(name: str, plant, controller, gains: dict, info: dict | None = None,
           check_stable: bool = True, *, start: float | None = None,
           timings: dict | None = None, loop_plant=None) -> DesignResult:
    """Close the loop by name, check stability and wrap everything in a result.

    Parameters
    ----------
    name : str
        The design's name.
    plant : control.StateSpace
        The plant the caller passed (stored as :attr:`DesignResult.plant`).
    controller : control.StateSpace
        Named controller (inputs sensors, outputs actuator forces).
    gains : dict
        The design's parameters by name, SI units.
    info : dict, optional
        Method-specific details.
    check_stable : bool
        Raise :class:`~suspctl.errors.UnstableSystemError` for an unstable loop.
    start : float, optional
        :func:`time.perf_counter` at the start of the design; ``timings["wall_s"]``
        runs from it to the end of this call (default: this call alone).
    timings : dict, optional
        Seconds of earlier phases by name.
    loop_plant : control.StateSpace, optional
        The plant the loop is closed on when it is not ``plant`` itself (e.g. ``plant``
        with state outputs); default ``plant``.

    Returns
    -------
    DesignResult
    """
    t0 = time.perf_counter() if start is None else start
    loop = close_loop(plant if loop_plant is None else loop_plant, controller,
                      name=f"{name}_closed")
    if check_stable:
        require_stable(loop, f"{name} closed loop")
    info = dict(info or {})
    silent = silent_modes(loop)
    if silent and "structural_modes" not in info:  # say what is done with the warp mode
        info["structural_modes"] = silent.note
    timings = {**(timings or {}), "wall_s": time.perf_counter() - t0}
    return DesignResult(name=name, plant=plant, controller=controller, closed_loop=loop,
                        gains=dict(gains), sensors=tuple(controller.input_labels),
                        actuators=tuple(controller.output_labels), info=info,
                        timings=timings)
