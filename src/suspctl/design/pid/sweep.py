"""Parametric study of one PID gain: the step figures per swept value.

See study 004, figs. 10-12.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np

from ...closedloop import close_loop
from ...errors import UnstableSystemError
from ...model import as_plant
from .controller import pid_controller
from .step import _Evaluator, _step_test

__all__ = ["PidStudy", "pid_sweep"]


@dataclass(frozen=True)
class PidStudy:
    """Parametric study of one gain (004 figs. 10-12).

    A sweep has many loops; its ``controller`` and ``closed_loop`` are those of
    :attr:`best`, the swept value with the lowest RMS among the stable loops (the
    design the sweep points to).  When no swept value is stable they do not exist.

    Attributes
    ----------
    gain : str
        "kp", "ki" or "kd".
    values : ndarray
        The swept values of ``gain`` (its unit, e.g. N/m for kp on a travel).
    rms, overshoot_pct, settling_time : ndarray
        Of the step response, per value (inf where unstable or never settled).
    stable : ndarray of bool
        Closed-loop stability per value.
    base : dict
        The other gains, held fixed.
    peak_force : ndarray
        Peak |actuator force| of the step response [N] (inf where unstable).
    plant : control.StateSpace
        The plant the caller passed.
    measurement : str
        The output the PID regulates.
    actuators : tuple of str
        The force inputs it drives.
    output_map : ndarray
        Actuator force per unit command.
    tau : float
        Derivative filter time constant [s].
    timings : dict
        ``{"wall_s": seconds of the sweep}``.
    """

    gain: str
    values: np.ndarray
    rms: np.ndarray
    overshoot_pct: np.ndarray
    settling_time: np.ndarray
    stable: np.ndarray
    base: dict
    peak_force: np.ndarray
    plant: control.StateSpace
    measurement: str
    actuators: tuple
    output_map: np.ndarray
    tau: float
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def best(self) -> int:
        """Index of the stable value with the lowest RMS.

        Raises
        ------
        UnstableSystemError
            No swept value gives a stable loop.
        """
        if not np.any(self.stable):
            raise UnstableSystemError(
                f"no {self.gain} in the sweep gives a stable loop, so the study has no "
                "controller; sweep other values")
        return int(np.argmin(np.where(self.stable, self.rms, np.inf)))

    def controller_at(self, index: int) -> control.StateSpace:
        """The PID of one swept value.

        Parameters
        ----------
        index : int
            Position in :attr:`values`.

        Returns
        -------
        control.StateSpace
        """
        gains = {"kp": 0.0, "ki": 0.0, "kd": 0.0, **self.base,
                 self.gain: float(self.values[index])}
        return pid_controller(gains["kp"], gains["ki"], gains["kd"], self.tau,
                              self.measurement, self.actuators, self.output_map,
                              name=f"pid_{self.gain}_{index}")

    @property
    def controller(self) -> control.StateSpace:
        """The PID at :attr:`best`; a sweep without a stable loop has none (the
        attribute does not exist: ``AttributeError`` saying why)."""
        try:
            return self.controller_at(self.best)
        except UnstableSystemError as err:
            raise AttributeError(str(err)) from err

    @property
    def closed_loop(self) -> control.StateSpace:
        """The loop of :attr:`controller` on :attr:`plant` (absent, like it, when no
        swept value is stable)."""
        return close_loop(self.plant, self.controller, name=f"pid_{self.gain}_closed")

    def close(self, plant) -> control.StateSpace:
        """The PID at :attr:`best` closed on another plant with the same signals.

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            The other plant.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        UnstableSystemError
            No swept value gives a stable loop (there is no controller to close).
        """
        return close_loop(as_plant(plant), self.controller_at(self.best),
                          name=f"pid_{self.gain}_closed")


@_step_test
def pid_sweep(model, gain: str, values, *, measurement: str, actuators, output_map=None,
              response: str, step_input: str, step_height: float = 0.1,
              window=(0.0, 3.0), base=None, tau: float = 0.005, dt: float = 1e-3,
              settling_threshold: float = 0.02) -> PidStudy:
    """Sweep one gain (others at ``base``, default 0) and record the step metrics.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, or a bare named plant.
    gain : {"kp", "ki", "kd"}
        The gain swept.
    values : array_like
        Its values (e.g. N/m, N/(m·s), N·s/m for a travel measurement).
    measurement : str
        Plant output the PID regulates.
    actuators : sequence of str
        Force inputs it drives.
    output_map : array_like, optional
        Actuator force per unit command (default 1 each).
    response : str
        Output whose step response is judged.
    {step}
    base : dict, optional
        The other gains (default 0).
    tau : float
        Derivative filter time constant [s].
    dt : float
        Simulation step [s].
    settling_threshold : float
        Settling band as a fraction of the final value.

    Returns
    -------
    PidStudy
    """
    start = time.perf_counter()
    plant = as_plant(model)
    if gain not in ("kp", "ki", "kd"):
        raise ValueError(f"gain = {gain!r}: must be 'kp', 'ki' or 'kd'")
    base = {"kp": 0.0, "ki": 0.0, "kd": 0.0, **(base or {})}
    values = np.asarray(values, dtype=float)
    gains = {k: np.full(values.size, v) for k, v in base.items()}
    gains[gain] = values
    out_map = np.ones(len(actuators)) if output_map is None else output_map
    ev = _Evaluator(plant, measurement, actuators, out_map, response, step_input, step_height,
                    window, tau, dt, settling_threshold, 0.0)
    r = ev(gains["kp"], gains["kd"], gains["ki"])
    return PidStudy(gain, values, r.rms, r.overshoot, r.settling, r.stable,
                    {k: v for k, v in base.items() if k != gain}, r.peak_force,
                    plant=plant, measurement=measurement, actuators=tuple(actuators),
                    output_map=np.asarray(out_map, dtype=float), tau=float(tau),
                    timings={"wall_s": time.perf_counter() - start})
