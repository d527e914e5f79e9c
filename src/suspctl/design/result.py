"""The result object every design function returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from ..closedloop import close_loop, loop_transfer, require_stable

__all__ = ["DesignResult", "static_controller", "combine_controllers", "finish"]


@dataclass(frozen=True)
class DesignResult:
    """A controller, its closed loop and how it was obtained.

    Attributes
    ----------
    name : str
        Design family and variant (e.g. ``"sas_both"``).
    plant : control.StateSpace
        The plant the controller was designed for (named signals).
    controller : control.StateSpace
        Inputs: the sensors (plant output names); outputs: actuator forces.
    closed_loop : control.StateSpace
        Built with :func:`control.interconnect` by signal name: inputs are the roads,
        outputs every plant output plus the actuator forces.
    gains : dict
        The design's parameters by name, SI units (e.g. ``{"kp": ..., "kd": ...}``).
    sensors, actuators : tuple of str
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
        """Closed-loop modes (:func:`suspctl.analysis.modes` of the closed loop)."""
        from ..analysis.modes import modes

        return modes(self.closed_loop)

    def loop(self, actuator: str) -> control.StateSpace:
        """Loop transfer broken at ``actuator`` (others closed), for margins."""
        return loop_transfer(self.plant, self.controller, actuator)

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(np.asarray(self.closed_loop.A))

    def close(self, plant: control.StateSpace) -> control.StateSpace:
        """The same controller closed on another plant with the same signals (e.g. a
        perturbed car), by name.

        A state-feedback controller whose sensors are the plant's states (``state_<s>``)
        is closed on :func:`~suspctl.closedloop.with_state_outputs` of ``plant``.

        Raises
        ------
        UnknownNameError
            A sensor or actuator of the controller is not a signal of ``plant`` (for
            instance a displacement-form design on a velocity-form plant).
        """
        from ..closedloop import with_state_outputs
        from ..errors import UnknownNameError

        if not isinstance(plant, control.StateSpace):
            raise TypeError(f"plant must be a control.StateSpace, got {type(plant).__name__}")
        target = plant
        if any(s not in plant.output_labels for s in self.sensors):
            target = with_state_outputs(plant)
        missing = [s for s in self.sensors if s not in target.output_labels]
        missing += [a for a in self.actuators if a not in plant.input_labels]
        if missing:
            raise UnknownNameError(
                f"design {self.name!r} cannot be closed on plant {plant.name!r}: its "
                f"signals {missing} are not outputs/inputs of that plant (outputs: "
                f"{', '.join(plant.output_labels)}; inputs: {', '.join(plant.input_labels)}); "
                f"build the plant in the design's form (inputs {list(self.plant.input_labels)})")
        return close_loop(target, self.controller, name=f"{self.name}_closed_{plant.name}")

    def simulate(self, road, t, **road_kwargs):
        """Closed-loop response on a road (see :func:`suspctl.simulate`)."""
        from ..sim import simulate

        return simulate(self.closed_loop, road, t, **road_kwargs)


def static_controller(gain: np.ndarray, sensors: list[str], actuators: list[str],
                      name: str) -> control.StateSpace:
    """A memoryless controller ``force = gain @ sensors`` with named signals."""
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
    by name), outputs the union of their actuators, forces on the same actuator add."""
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


def finish(name: str, plant, controller, gains: dict, info: dict | None = None,
           check_stable: bool = True) -> DesignResult:
    """Close the loop by name, check stability and wrap everything in a result."""
    loop = close_loop(plant, controller, name=f"{name}_closed")
    if check_stable:
        require_stable(loop, f"{name} closed loop")
    return DesignResult(name=name, plant=plant, controller=controller, closed_loop=loop,
                        gains=dict(gains), sensors=tuple(controller.input_labels),
                        actuators=tuple(controller.output_labels), info=dict(info or {}))
