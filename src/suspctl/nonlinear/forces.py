"""The nonlinear forces ν = φ(s) of the limits.

They are shared by the fast stepper and the ``solve_ivp`` reference, so both integrate
the same equations."""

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
        # everything __call__ needs that does not depend on s, computed once: the law
        # runs a few times per step of every nonlinear simulation (issue 24).  The
        # operations left in __call__ are the same ones in the same order (a negation
        # and an index are exact), so the forces are the same to the last bit.
        r = sysm.srows
        tr0, tv0 = r["travel"].start, r["travel_vel"].start
        self._r_flin, self._r_cmd, self._r_tyre = r["f_lin"], r.get("command"), r["tyre_element"]
        self._neg_fmax = -self.f_max
        self._any_semi = bool(self._semi.any())
        self._all_semi = bool(self._semi.all())
        if self._any_semi:
            self._v_cols = tv0 + np.asarray(sysm.actuator_corner)
            self._neg_cmx = -np.where(self._semi, self.c_max, 0.0)
            self._neg_cmin = -self.c_min
        self._neg_rate = -self.rate
        j = self._comp
        self._comp_cols = (tr0 + j, tv0 + j, self._stop.start + j)
        self._comp_par = (-self.comp_clear[j], self.comp_k[j], self.comp_c[j])
        j = self._reb
        self._reb_cols = (tr0 + j, tv0 + j, self._stop.start + j)
        self._reb_par = (self.reb_clear[j], self.reb_k[j], self.reb_c[j])
        self._packed = None

    def __call__(self, s: np.ndarray, rows=None) -> np.ndarray:
        """Deviations ν = [δ, ρ, stop, tyre] (N, nν) from switching signals s (N, ns)
        (of the members ``rows`` of the batch, if given)."""
        kernel = _LAW[0] if _LAW else _kernel()
        if kernel is not None and s.dtype == np.float64 and s.ndim == 2:
            return self._compiled(kernel, s, rows, None)[0]
        return self._numpy(s, rows)

    def update(self, s: np.ndarray, nu: np.ndarray, rows=None) -> tuple:
        """One step of the fixed-point iteration for ν: ``(new, err, size)`` with
        ``new = self(s, rows)``, ``err = max |new - nu|`` and ``size = max |new|``
        (0 for an empty ν), the reductions done with the law where it is compiled.

        Parameters
        ----------
        s : numpy.ndarray
            Switching signals (N, ns).
        nu : numpy.ndarray
            The previous iterate (N, nν).
        rows : array_like, optional
            Members of the batch the rows of ``s`` belong to.
        """
        kernel = _LAW[0] if _LAW else _kernel()
        if kernel is not None and s.dtype == np.float64 and s.ndim == 2 \
                and nu.dtype == np.float64 and nu.shape == (s.shape[0], self._n):
            return self._compiled(kernel, s, rows, nu)
        new = self._numpy(s, rows)
        if not new.size:
            return new, 0.0, 0.0
        return new, float(np.abs(new - nu).max()), float(np.abs(new).max())

    def _pack(self):
        """The constants of the compiled law as one int and one float table."""
        sysm = self.sys
        na = len(sysm.actuators)
        act_i = np.zeros((na, 1), dtype=np.int64)
        act_f = np.zeros((na, 6))
        if na:
            act_f[:, 0], act_f[:, 1], act_f[:, 2] = self.f_max, self._neg_fmax, self.rate
            act_f[:, 3] = self._neg_rate
            if self._any_semi:
                act_i[:, 0] = self._v_cols
                act_f[:, 4], act_f[:, 5] = self._neg_cmx, self._neg_cmin
        stops = []
        for cols, par in ((self._comp_cols, self._comp_par), (self._reb_cols, self._reb_par)):
            stops.append((np.ascontiguousarray(np.column_stack(cols), dtype=np.int64),
                          np.ascontiguousarray(np.column_stack(par), dtype=float)))
        semi = np.asarray(self._semi, dtype=np.int64)
        if not na:
            semi = np.zeros(0, dtype=np.int64)
        flags = np.array([
            self._r_flin.start if na else 0,
            self._r_cmd.start if (na and self._has_rate) else 0,
            self._delta.start, self._rho.start, self._tyre.start, self._r_tyre.start,
            int(self._sat), int(self._has_rate and na > 0), int(self._any_semi),
            int(bool(self.lift_off)), na, self._n, self._tyre.stop - self._tyre.start],
            dtype=np.int64)
        self._packed = (flags, act_i, act_f, semi, stops[0][0], stops[0][1],
                        stops[1][0], stops[1][1], float(self.omega),
                        np.ascontiguousarray(self.loads, dtype=float))
        return self._packed

    def _compiled(self, kernel, s, rows, prev):
        packed = self._packed or self._pack()
        flags, act_i, act_f, semi, ci, cf, ri, rf, omega, loads_all = packed
        loads = loads_all if rows is None else loads_all[rows]
        if loads.shape[0] != s.shape[0]:
            loads = np.ascontiguousarray(np.broadcast_to(loads, (s.shape[0], loads.shape[1])))
        out = np.zeros((s.shape[0], self._n))
        if not s.flags.c_contiguous:
            s = np.ascontiguousarray(s)
        if prev is None:
            prev = out
        elif not prev.flags.c_contiguous:
            prev = np.ascontiguousarray(prev)
        err, size = kernel(s, out, prev, loads, flags, act_i, act_f, semi, ci, cf, ri, rf,
                           omega)
        return out, err, size

    def _numpy(self, s, rows):
        """:meth:`__call__` in numpy (numba not installed)."""
        out = np.zeros((s.shape[0], self._n))
        # np.minimum(np.maximum(x, lo), hi) is np.clip(x, lo, hi) for numbers (numpy
        # defines clip so), without clip's Python wrappers
        if self.sys.actuators:
            f_lin = s[:, self._r_flin]
            f = np.minimum(np.maximum(f_lin, self._neg_fmax), self.f_max) if self._sat \
                else f_lin
            if self._any_semi:
                v = s[:, self._v_cols]
                a, b = self._neg_cmx * v, self._neg_cmin * v
                lo, hi = np.minimum(a, b), np.maximum(a, b)
                if not self._all_semi:
                    lo = np.where(self._semi, lo, -np.inf)
                    hi = np.where(self._semi, hi, np.inf)
                f = np.minimum(np.maximum(f, lo), hi)
            out[:, self._delta] = f - f_lin
            if self._has_rate:
                demand = self.omega * (s[:, self._r_cmd] - f_lin)
                out[:, self._rho] = np.minimum(np.maximum(demand, self._neg_rate),
                                               self.rate) - demand
        if self._comp.size:
            tr, tv, st = self._comp_cols
            neg_clear, k, c = self._comp_par
            pc = neg_clear - s[:, tr]
            force = np.maximum(k * pc - c * s[:, tv], 0.0)
            out[:, st] += np.where(pc > 0, force, 0.0)
        if self._reb.size:
            tr, tv, st = self._reb_cols
            clear, k, c = self._reb_par
            pr = s[:, tr] - clear
            force = np.maximum(k * pr + c * s[:, tv], 0.0)
            out[:, st] -= np.where(pr > 0, force, 0.0)
        if self.lift_off:
            loads = self.loads if rows is None else self.loads[rows]
            out[:, self._tyre] = np.maximum(s[:, self._r_tyre] - loads, 0.0)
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


_LAW = []  # [compiled law] once numba has compiled it (or [None] without numba)


def _kernel():
    """The compiled force law (numba, cached on disk), or None without numba."""
    if not _LAW:
        import importlib.util

        if importlib.util.find_spec("numba") is None:
            _LAW.append(None)
        else:
            import numba

            _LAW.append(numba.njit(cache=True, nogil=True, fastmath=False)(_law_rows))
    return _LAW[0]


def _law_rows(s, out, prev, loads, flags, act_i, act_f, semi, ci, cf, ri, rf,
              omega):  # pragma: no cover
    """:meth:`ForceLaw._numpy` as loops (compiled by numba): the same operations on
    each element, in the same order, so the same forces to the last bit (a clip is
    ``min(max(x, lo), hi)``, as numpy defines it).  Returns ``(max |out - prev|, max
    |out|)`` (exact reductions: the order of a maximum does not matter)."""
    flin0, cmd0, delta0, rho0, tyre0, rtyre0 = (flags[0], flags[1], flags[2], flags[3],
                                                 flags[4], flags[5])
    sat, has_rate, any_semi, lift = flags[6] != 0, flags[7] != 0, flags[8] != 0, flags[9] != 0
    na, nt = flags[10], flags[12]
    for i in range(s.shape[0]):
        for a in range(na):
            f_lin = s[i, flin0 + a]
            f = f_lin
            if sat:
                f = min(max(f, act_f[a, 1]), act_f[a, 0])
            if any_semi and semi[a] != 0:
                v = s[i, act_i[a, 0]]
                x, y = act_f[a, 4] * v, act_f[a, 5] * v
                lo, hi = min(x, y), max(x, y)
                f = min(max(f, lo), hi)
            out[i, delta0 + a] = f - f_lin
            if has_rate:
                demand = omega * (s[i, cmd0 + a] - f_lin)
                out[i, rho0 + a] = min(max(demand, act_f[a, 3]), act_f[a, 2]) - demand
        for q in range(ci.shape[0]):
            pc = cf[q, 0] - s[i, ci[q, 0]]
            force = max(cf[q, 1] * pc - cf[q, 2] * s[i, ci[q, 1]], 0.0)
            out[i, ci[q, 2]] += force if pc > 0 else 0.0
        for q in range(ri.shape[0]):
            pr = s[i, ri[q, 0]] - rf[q, 0]
            force = max(rf[q, 1] * pr + rf[q, 2] * s[i, ri[q, 1]], 0.0)
            out[i, ri[q, 2]] -= force if pr > 0 else 0.0
        if lift:
            for c in range(nt):
                out[i, tyre0 + c] = max(s[i, rtyre0 + c] - loads[i, c], 0.0)
    err = 0.0
    size = 0.0
    nan = False
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            d = abs(out[i, j] - prev[i, j])
            if d != d:  # a NaN propagates, as through numpy's max
                nan = True
            elif d > err:
                err = d
            a = abs(out[i, j])
            if a > size:
                size = a
    if nan:
        err = np.nan
    return err, size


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
