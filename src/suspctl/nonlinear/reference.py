"""Reference integration of the nonlinear car by ``scipy.integrate.solve_ivp``.

The same equations as :func:`suspctl.nonlinear.simulate` (the matrices of
:func:`~suspctl.nonlinear.assemble` and the force law of :mod:`.forces`), integrated
by an adaptive Runge-Kutta method with every switch -- a wheel leaving or meeting the
road, a stop closing or opening, an actuator entering or leaving a limit -- located
as a terminal event and the integration restarted there, so no step straddles a
kink.  With ``per_sample=True`` (default) each sample interval, over which the road is
linear, is integrated separately.  Slow (one ``solve_ivp`` per design), and meant to
be: it is the yardstick of the tests and the benchmark.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SolverError
from ..signals import signal_name
from ..sim import check_time
from .forces import force_law
from .limits import Limits
from .response import NonlinearResponse
from .road import road_samples
from .simulate import flush_block
from .system import assemble

__all__ = ["reference_simulate"]


def reference_simulate(car, road, t, *, limits: Limits, design=None, speed=None,
                       wheelbase=None, right="same", delay=None, rtol: float = 1e-10, atol: float = 1e-12,
                       method: str = "RK45", per_sample: bool = True) -> NonlinearResponse:
    """One car (one design) by ``solve_ivp`` with event-located switching.

    ``events`` of the result holds the located switching times [s] by switching
    function (``lift_off_<c>``, ``compression_stop_<c>`` ...).

    Parameters
    ----------
    car : parameter set or SecondOrderModel
        One car.
    road : Profile, dict or array
        The road, as in :func:`suspctl.nonlinear.simulate`.
    t : array_like
        Evenly spaced, increasing output times [s].
    limits : Limits
        The nonlinearities that apply.
    design : DesignResult, optional
        Closes the loop with its controller (None: open loop).
    speed, wheelbase, right, delay
        How a road profile maps onto time, as in :func:`suspctl.nonlinear.simulate`.
    rtol, atol : float
        ``solve_ivp`` relative and absolute tolerances.
    method : str
        ``solve_ivp`` method (``"RK45"``, ``"DOP853"``, ``"Radau"`` ...).
    per_sample : bool
        Integrate each sample interval separately (the road's kinks at samples are
        integration boundaries); False: one span with ``max_step = 20 dt``.
    """
    sysm = assemble(car, limits, design)
    if sysm.N != 1:
        raise ValueError("reference_simulate takes one car and one design")
    law = force_law(sysm)
    t, dt = check_time(t)
    R = road_samples(sysm, road, t, speed, wheelbase, right, delay)
    nr = R.shape[0]
    cols, nu_sl = sysm.cols, sysm.nu_slice
    has_slope = cols["slope"].stop > cols["slope"].start
    slope = np.diff(R, axis=1) / dt
    Az, Bw, Sz, Sw = sysm.Az[0], sysm.Bw[0], sysm.Sz[0], sysm.Sw[0]
    nk = nu_sl.start
    r = sysm.srows

    def known(tt, k):
        w = np.zeros(nk)
        w[:nr] = R[:, k] + (tt - t[k]) * slope[:, k]
        if has_slope:
            w[nr:] = slope[:, k]
        return w

    def nu_of(z, wk):
        s0 = Sz @ z + Sw[:, :nk] @ wk
        nu = np.zeros(nu_sl.stop - nk)
        for _ in range(100):
            new = law((s0 + Sw[:, nu_sl] @ nu)[None])[0]
            if np.allclose(new, nu, rtol=1e-13, atol=1e-12):
                return new, s0 + Sw[:, nu_sl] @ new
            nu = new
        raise SolverError("reference: the limit forces do not converge")

    def rhs_k(k):
        def f(tt, z):
            wk = known(tt, k)
            nu, _ = nu_of(z, wk)
            return Az @ z + Bw[:, :nk] @ wk + Bw[:, nu_sl] @ nu
        return f

    kinks = []  # (name, function of s)
    for j, c in enumerate(sysm.corners):
        if limits.lift_off:
            kinks.append((signal_name("lift_off", c), lambda s, j=j: law.loads[0, j] - s[r["tyre_element"]][j]))
        if np.isfinite(law.comp_clear[j]):
            kinks.append((signal_name("compression_stop", c),
                          lambda s, j=j: -law.comp_clear[j] - s[r["travel"]][j]))
            if law.comp_c[j] > 0:
                kinks.append((signal_name("compression_stop_force", c), lambda s, j=j: law.comp_k[j] * (
                    -law.comp_clear[j] - s[r["travel"]][j]) - law.comp_c[j] * s[r["travel_vel"]][j]))
        if np.isfinite(law.reb_clear[j]):
            kinks.append((signal_name("rebound_stop", c),
                          lambda s, j=j: s[r["travel"]][j] - law.reb_clear[j]))
            if law.reb_c[j] > 0:
                kinks.append((signal_name("rebound_stop_force", c), lambda s, j=j: law.reb_k[j] * (
                    s[r["travel"]][j] - law.reb_clear[j]) + law.reb_c[j] * s[r["travel_vel"]][j]))
    for a, name in enumerate(sysm.actuators):
        ic = sysm.actuator_corner[a]
        if np.isfinite(law.f_max[a]):
            for sign in (1, -1):
                kinks.append((f"saturation_{name}",
                              lambda s, a=a, sg=sign: s[r["f_lin"]][a] - sg * law.f_max[a]))
        if np.isfinite(law.c_max[a]):
            kinks.append((f"damper_{name}_v", lambda s, ic=ic: s[r["travel_vel"]][ic]))
            for cc in (law.c_min[a], law.c_max[a]):
                kinks.append((f"damper_{name}", lambda s, a=a, ic=ic, cc=cc:
                              s[r["f_lin"]][a] + cc * s[r["travel_vel"]][ic]))
        if np.isfinite(law.rate[a]):
            for sign in (1, -1):
                kinks.append((f"rate_{name}", lambda s, a=a, sg=sign: law.omega * (
                    s[r["command"]][a] - s[r["f_lin"]][a]) - sg * law.rate[a]))

    def event_k(k, g):
        def ev(tt, z):
            _, s = nu_of(z, known(tt, k))
            return g(s)
        ev.terminal = True
        return ev

    events: dict = {}
    Z = np.zeros((t.size, sysm.nz))
    z = np.zeros(sysm.nz)
    spans = [(k, k + 1) for k in range(t.size - 1)] if per_sample else [(0, t.size - 1)]
    for k0, k1 in spans:
        t0 = t[k0]
        while True:
            if per_sample:
                f = rhs_k(k0)
                evs = [event_k(k0, g) for _, g in kinks]
                t_eval = None
            else:
                def f(tt, zz):
                    k = min(int(np.searchsorted(t, tt, side="right")) - 1, t.size - 2)
                    return rhs_k(k)(tt, zz)

                evs = []
                for _, g in kinks:
                    def ev(tt, zz, g=g):
                        k = min(int(np.searchsorted(t, tt, side="right")) - 1, t.size - 2)
                        return g(nu_of(zz, known(tt, k))[1])
                    ev.terminal = True
                    evs.append(ev)
                t_eval = t[(t > t0) & (t <= t[k1])]
            sol = solve_ivp(f, (t0, t[k1]), z, method=method, rtol=rtol, atol=atol,
                            events=evs or None, t_eval=t_eval, max_step=np.inf if per_sample else dt * 20)
            if not sol.success:
                raise SolverError(f"solve_ivp failed at t = {sol.t[-1]:.6g} s: {sol.message}")
            if not per_sample:
                idx = np.searchsorted(t, sol.t)
                Z[idx] = sol.y.T
            hit = [i for i, te in enumerate(sol.t_events or []) if len(te)]
            if sol.status == 1 and hit:
                i = hit[0]
                te = float(sol.t_events[i][0])
                events.setdefault(kinks[i][0], []).append(te)
                z = sol.y_events[i][0]
                # step 1 ns past the switch (explicit Euler, error ~1e-18) so the event
                # that stopped the integration is not found again at its own root
                h = 1e-9
                z = z + h * f(te, z)
                t0 = te + h
                if t0 >= t[k1]:
                    z = z + (t[k1] - t0) * f(t0, z)
                    break
                continue
            z = sol.y[:, -1]
            break
        Z[k1] = z
    # outputs at the samples, deviations as the stepper reports them (left limits)
    W = np.zeros((t.size, sysm.nw))
    for k in range(t.size):
        ks = max(k - 1, 0)
        wk = known(t[k], ks) if k < t.size - 1 or k == 0 else known(t[k], t.size - 2)
        nu, _ = nu_of(Z[k], wk)
        W[k, :nk], W[k, nu_sl] = wk, nu
    from .response import NonlinearBatchResponse  # noqa: F401 (type of the batch)

    names = list(sysm.output_names)
    extra = ([signal_name("contact", c) for c in sysm.corners]
             + [signal_name("tyre_force_total", c) for c in sysm.corners]
             + [signal_name("stop_force", c) for c in sysm.corners])
    keep = names + extra
    Yz = np.ascontiguousarray(sysm.Yz.transpose(0, 2, 1))
    Yw = np.ascontiguousarray(sysm.Yw.transpose(0, 2, 1))
    Y = np.empty((t.size, 1, len(keep)))
    margin_names = [signal_name(k, c) for k in ("lift_off", "compression_stop", "rebound_stop")
                    for c in sysm.corners]
    margins = np.empty((t.size, 1, len(margin_names)))
    sat = np.zeros((t.size, 1, len(sysm.actuators)))
    flush_block(sysm, law, t, 0, t.size, Z[None], W[None], Yz, Yw, Y, margins, sat,
           {o: i for i, o in enumerate(keep)}, keep, names, list(range(len(names))))
    return NonlinearResponse(t, Y[:, 0].T.copy(), tuple(keep), np.zeros((0, t.size)), (),
                             "solve_ivp reference", z,
                             margins={n: margins[:, 0, i].copy() for i, n in enumerate(margin_names)},
                             saturated=sat[:, 0].T.copy(), corners=sysm.corners,
                             actuators=sysm.actuators,
                             events={k: np.array(v) for k, v in events.items()})
