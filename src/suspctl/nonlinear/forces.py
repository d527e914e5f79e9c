"""The nonlinear forces ν = φ(s) of the limits (shared by the fast stepper and the
``solve_ivp`` reference, so both integrate the same equations)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .system import NonlinearSystem

__all__ = ["ForceLaw", "force_law"]


@dataclass
class ForceLaw:
    """Per-corner / per-actuator limit values as arrays (``inf`` where off); called on
    switching signals it returns the deviations of the nonlinear forces from linear.

    Attributes
    ----------
    lift_off : bool
        The tyre force is clipped at zero total load.
    loads : numpy.ndarray
        Static tyre loads (N, nc) [N].
    comp_clear, comp_k, comp_c : numpy.ndarray
        Compression-stop clearance [m] (``inf``: none), stiffness [N/m] and damping
        [N·s/m], one per corner (nc,).
    reb_clear, reb_k, reb_c : numpy.ndarray
        Rebound-stop clearance [m], stiffness [N/m] and damping [N·s/m] (nc,).
    f_max : numpy.ndarray
        Actuator force limits (na,) [N].
    rate : numpy.ndarray
        Actuator force-rate limits (na,) [N/s].
    c_min, c_max : numpy.ndarray
        Semi-active damping bounds (na,) [N·s/m] (``c_max`` inf: not semi-active).
    omega : float
        Actuator bandwidth 2π f_b [rad/s] (0: ideal actuator).
    sys : NonlinearSystem
        The assembled car the law belongs to.
    """

    lift_off: bool
    loads: np.ndarray  # (N, nc)
    comp_clear: np.ndarray  # (nc,)
    comp_k: np.ndarray
    comp_c: np.ndarray
    reb_clear: np.ndarray
    reb_k: np.ndarray
    reb_c: np.ndarray
    f_max: np.ndarray  # (na,)
    rate: np.ndarray  # (na,)
    c_min: np.ndarray  # (na,), nan where not semi-active
    c_max: np.ndarray
    omega: float
    sys: NonlinearSystem

    def __post_init__(self):
        sysm = self.sys
        off = sysm.nu_slice.start
        c = sysm.cols
        self._delta = slice(c["delta"].start - off, c["delta"].stop - off)
        self._rho = slice(c["rho"].start - off, c["rho"].stop - off)
        self._stop = slice(c["stop"].start - off, c["stop"].stop - off)
        self._tyre = slice(c["tyre"].start - off, c["tyre"].stop - off)
        self._n = sysm.nu_slice.stop - off
        self._comp = np.flatnonzero(np.isfinite(self.comp_clear))
        self._reb = np.flatnonzero(np.isfinite(self.reb_clear))
        self._sat = bool(np.isfinite(self.f_max).any())
        self._semi = np.isfinite(self.c_max)
        self._has_rate = self._rho.stop > self._rho.start

    def __call__(self, s: np.ndarray, rows=None) -> np.ndarray:
        """Deviations ν = [δ, ρ, stop, tyre] (N, nν) from switching signals s (N, ns)
        (of the members ``rows`` of the batch, if given)."""
        sysm = self.sys
        r = sysm.srows
        out = np.zeros((s.shape[0], self._n))
        tr0, tv0 = r["travel"].start, r["travel_vel"].start
        if sysm.actuators:
            f_lin = s[:, r["f_lin"]]
            f = np.clip(f_lin, -self.f_max, self.f_max) if self._sat else f_lin
            if self._semi.any():
                semi = self._semi
                v = s[:, tv0 + sysm.actuator_corner]
                cmx = np.where(semi, self.c_max, 0.0)
                lo = np.where(semi, np.minimum(-cmx * v, -self.c_min * v), -np.inf)
                hi = np.where(semi, np.maximum(-cmx * v, -self.c_min * v), np.inf)
                f = np.clip(f, lo, hi)
            out[:, self._delta] = f - f_lin
            if self._has_rate:
                demand = self.omega * (s[:, r["command"]] - f_lin)
                out[:, self._rho] = np.clip(demand, -self.rate, self.rate) - demand
        if self._comp.size:
            j = self._comp
            pc = -self.comp_clear[j] - s[:, tr0 + j]
            force = np.maximum(self.comp_k[j] * pc - self.comp_c[j] * s[:, tv0 + j], 0.0)
            out[:, self._stop.start + j] += np.where(pc > 0, force, 0.0)
        if self._reb.size:
            j = self._reb
            pr = s[:, tr0 + j] - self.reb_clear[j]
            force = np.maximum(self.reb_k[j] * pr + self.reb_c[j] * s[:, tv0 + j], 0.0)
            out[:, self._stop.start + j] -= np.where(pr > 0, force, 0.0)
        if self.lift_off:
            loads = self.loads if rows is None else self.loads[rows]
            out[:, self._tyre] = np.maximum(s[:, r["tyre_element"]] - loads, 0.0)
        return out

    def margins(self, s: np.ndarray) -> dict:
        """Switching functions (zero at a switch) by kind, each (N, k).

        Parameters
        ----------
        s : numpy.ndarray
            Switching signals (N, ns) (rows as in ``sys.srows``).
        """
        r = self.sys.srows
        travel = s[:, r["travel"]]
        out = {"lift_off": self.loads - s[:, r["tyre_element"]],
               "compression_stop": -self.comp_clear - travel,
               "rebound_stop": travel - self.reb_clear}
        return out


def force_law(sysm: NonlinearSystem) -> ForceLaw:
    """The :class:`ForceLaw` of an assembled car: its limits as per-corner and
    per-actuator arrays.

    Parameters
    ----------
    sysm : NonlinearSystem
        The assembled car (its ``limits``, ``corners`` and static ``loads``).
    """
    lim = sysm.limits
    corners = sysm.corners

    def stops(name):
        per = lim.per_corner(name, corners)
        clear = np.array([np.inf if per[c] is None else per[c].clearance for c in corners])
        k = np.array([0.0 if per[c] is None else per[c].stiffness for c in corners])
        cc = np.array([0.0 if per[c] is None else per[c].damping for c in corners])
        return clear, k, cc

    comp = stops("compression_stop")
    reb = stops("rebound_stop")
    act_c = [corners[i] for i in sysm.actuator_corner]

    def per_act(name, default):
        per = lim.per_corner(name, corners)
        return np.array([default if per[c] is None else per[c] for c in act_c], dtype=float)

    f_max = per_act("force_limit", np.inf)
    rate = per_act("force_rate_limit", np.inf)
    bounds = lim.per_corner("damper_bounds", corners)
    c_min = np.array([np.nan if bounds[c] is None else bounds[c][0] for c in act_c])
    c_max = np.array([np.inf if bounds[c] is None else bounds[c][1] for c in act_c])
    c_min = np.where(np.isfinite(c_max), c_min, 0.0)
    omega = 2 * np.pi * lim.bandwidth_hz if lim.bandwidth_hz is not None else 0.0
    return ForceLaw(lim.lift_off, sysm.loads, *comp, *reb, f_max, rate, c_min, c_max, omega, sysm)
