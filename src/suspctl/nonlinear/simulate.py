"""Time simulation of the nonlinear car, batched over designs and cars.

Integrator
----------
The car is the linear closed loop plus the limit forces ν (see :mod:`.system`).  One
step of length ``dt`` is the exact first-order-hold discretisation of the linear part
(:func:`suspctl.sim.discretise`, as the linear :func:`suspctl.simulate` uses) with ν
taken linear across the step:

    z(k+1) = Ad z(k) + Bd0 w(k) + Bd1 w(k+1),   w = [road, road slope, ν],

and the end value ν(k+1) = φ(s(k+1)) found by fixed-point iteration (an exponential
trapezoidal rule).  Why this one:

* with every limit off ν ≡ 0 and the recursion *is* the linear one (same matrices),
  so the linear responses are reproduced to rounding;
* while no limit is reached the same holds, exactly: a limit only changes the
  response from the step in which it acts;
* the limit forces are continuous functions of the state (a lift-off or a stop
  without damping starts from zero force), so the error is second order in ``dt``
  across a switch and zero in between; at 1 ms it agrees with ``solve_ivp`` with
  event location to well within 0.5 % on peaks (``tests/test_nonlinear.py``);
* the iteration contracts by about ``dt² k / (6 m)`` (stiffness k of a stop on mass
  m) -- 1e-3 for a 200 kN/m stop on a 40 kg wheel at 1 ms; when it does not converge
  the step is too long and the error says so;
* every step is a few batched products for all designs at once (a Python loop over
  time, none over designs).

The road it is driven by is :mod:`.road`'s (samples and corners); the responses
and their switching times are :mod:`.response`'s.
"""

from __future__ import annotations

import numpy as np

from ..errors import SimulationDivergedError, SolverError, unknown
from ..signals import signal_name
from ..sim import check_time, discretise
from .forces import force_law
from .limits import Limits
from .response import NonlinearBatchResponse, NonlinearResponse
from .road import road_breaks, road_samples
from .system import assemble

__all__ = [
    "DIVERGENCE_LIMIT",
    "NonlinearBatchResponse",
    "NonlinearResponse",
    "simulate",
    "simulate_batch",
]

#: A plant state beyond this magnitude (m, m/s, rad, rad/s) counts as diverged.
DIVERGENCE_LIMIT = 1e3
_BLOCK = 256
_MAX_ITER = 60
_SUBSTEPS = 16


def _substep_matrices(sysm, h, kn, nu_sl):
    Ad, Bd0, Bd1 = discretise(sysm.Az, sysm.Bw, h, "foh")
    Bd1n = Bd1[..., nu_sl]
    return {"Ad": Ad, "Bd0k": Bd0[..., kn], "Bd1k": Bd1[..., kn], "Bd0n": Bd0[..., nu_sl],
            "Bd1n": Bd1n, "Szk": sysm.Sz, "Swk": sysm.Sw[..., kn],
            "Gn": sysm.Sz @ Bd1n + sysm.Sw[..., nu_sl]}


def _substeps(sub, z, nu, idx, w_plus, w_minus, solve_nu, when):
    """One step of the members ``idx`` in _SUBSTEPS exact-discretisation substeps (the
    road is linear across the step, so its samples in between are interpolated): a
    switch inside the step then costs 1/_SUBSTEPS² of the error of a full step."""
    M = {k: v[idx] if v.ndim == 3 and v.shape[0] > 1 else v for k, v in sub.items()}
    for i in range(_SUBSTEPS):
        a, b = i / _SUBSTEPS, (i + 1) / _SUBSTEPS
        wa = w_plus + a * (w_minus - w_plus)
        wb = w_plus + b * (w_minus - w_plus)
        base = _mv(M["Ad"], z) + M["Bd0k"] @ wa + M["Bd1k"] @ wb + _mv(M["Bd0n"], nu)
        nu = solve_nu(_mv(M["Szk"], base) + M["Swk"] @ wb, nu, M["Gn"], when, idx)
        z = base + _mv(M["Bd1n"], nu)
    return z, nu


def _mv(M, v):
    """Batched matrix-vector product (one shared matrix: a single GEMM)."""
    if M.shape[0] == 1:
        return v @ M[0].T
    return np.einsum("nij,nj->ni", M, v)


def simulate_batch(car, road, t, *, limits: Limits, designs=None, speed=None,
                   wheelbase=None, right="same", delay=None,
                   outputs=None) -> NonlinearBatchResponse:
    """Simulate N nonlinear cars at once (see :func:`simulate`).

    Parameters
    ----------
    car : parameter set, list of parameter sets or (batched) SecondOrderModel
    road : Profile, dict or array
        A road profile (mapped by :func:`suspctl.roads.road_inputs` with ``speed``,
        ``wheelbase``, ``right``, ``delay``), ``{road_input: samples}`` or samples
        (n_road, T).
    t : array_like
        Evenly spaced, increasing times [s].
    limits : Limits
    designs : DesignResult, list of DesignResult or None
        One controller for all cars, one per car (same structure), or open loop.
    speed : float, optional
        Forward speed [m/s] mapping a space profile onto time.
    wheelbase : float, optional
        Front-to-rear axle distance [m] (cars with rear wheels).
    right : str or Profile
        Right track: ``"same"`` as the left, or its own profile.
    delay : float, optional
        Front-to-rear delay [s] instead of ``wheelbase / speed``.
    outputs : list of str, optional
        Keep only these outputs (saves memory on large batches).

    Returns
    -------
    NonlinearBatchResponse
    """
    sysm = assemble(car, limits, designs)
    law = force_law(sysm)
    t, dt = check_time(t)
    R = road_samples(sysm, road, t, speed, wheelbase, right, delay)
    T = t.size
    N, nz, nw = sysm.N, sysm.nz, sysm.nw
    cols = sysm.cols
    nu_sl = sysm.nu_slice
    has_slope = cols["slope"].stop > cols["slope"].start
    slope = np.diff(R, axis=1) / dt if has_slope else None
    Ad, Bd0, Bd1 = discretise(sysm.Az, sysm.Bw, dt, "foh")
    kn = slice(0, nu_sl.start)  # known exogenous columns: road (+ slope)
    Bd0k, Bd1k = Bd0[..., kn], Bd1[..., kn]
    Bd0n, Bd1n = Bd0[..., nu_sl], Bd1[..., nu_sl]
    Szk, Swk, Swn = sysm.Sz, sysm.Sw[..., kn], sysm.Sw[..., nu_sl]
    Gn = Szk @ Bd1n + Swn  # ds/dν at the end of a step
    # the road slope enters the switching signals only through tyre damping
    slope_matters = has_slope and bool(np.any(sysm.Sw[..., cols["slope"]] != 0))
    nonlinear = limits.any and (nu_sl.stop > nu_sl.start)
    # outputs
    all_names = list(sysm.output_names)
    corners, acts = sysm.corners, sysm.actuators
    extra = ([signal_name("contact", c) for c in corners] + [signal_name("tyre_force_total", c) for c in corners]
             + [signal_name("stop_force", c) for c in corners])
    names = all_names + extra
    keep = names if outputs is None else list(outputs)
    for o in keep:
        if o not in names:
            raise unknown("output", o, names)
    lin_idx = [all_names.index(o) for o in keep if o in all_names]
    Yz = np.ascontiguousarray(sysm.Yz[:, lin_idx].transpose(0, 2, 1))
    Yw = np.ascontiguousarray(sysm.Yw[:, lin_idx].transpose(0, 2, 1))
    Y = np.empty((T, N, len(keep)))
    margin_names = [signal_name(k, c) for k in ("lift_off", "compression_stop", "rebound_stop")
                    for c in corners]
    margins = np.empty((T, N, len(margin_names)))
    na = len(acts)
    sat = np.zeros((T, N, na))
    pos = {o: i for i, o in enumerate(keep)}

    def wknown(k_node, k_slope):
        w = np.zeros((R.shape[0] * (2 if has_slope else 1),))
        w[:R.shape[0]] = R[:, k_node]
        if has_slope:
            w[R.shape[0]:] = slope[:, min(k_slope, T - 2)]
        return w

    def solve_nu(s0, nu, G, when, rows=None):
        for _ in range(_MAX_ITER):
            nu, err, size = law.update(s0 + _mv(G, nu), nu, rows)
            if err <= 1e-9 * (1.0 + size):
                return nu
        raise SolverError(f"the limit forces did not converge at t = {when:.6g} s (fixed-point "
                          f"iteration, last change {err:.3g} N): the step dt = {dt:g} s is too "
                          "long for the stop stiffness or the controller gains; use a shorter dt")

    z = np.zeros((N, nz))
    nu = np.zeros((N, nu_sl.stop - nu_sl.start))
    sub = None
    # the road's breaks: a break on a sample splits the road into its two sides there;
    # breaks between samples split the step into segments, each integrated exactly
    tb, b_left, b_right = road_breaks(sysm, road, t, speed, wheelbase, right, delay)
    R_minus, R_plus = R, R
    inner = {}
    if tb.size:
        R_minus, R_plus = R.copy(), R.copy()
        pos_b = (tb - t[0]) / dt
        on_sample = np.abs(pos_b - np.round(pos_b)) <= 1e-7
        for i in np.flatnonzero(on_sample):
            k = int(np.rint(pos_b[i]))
            R_minus[:, k], R_plus[:, k] = b_left[:, i], b_right[:, i]
        for i in np.flatnonzero(~on_sample):
            inner.setdefault(int(np.floor(pos_b[i])), []).append(i)
        R = R_plus
        if has_slope:
            slope = (R_minus[:, 1:] - R_plus[:, :-1]) / dt
    seg_mats = {}

    def segment_matrices(h):
        key = round(h / dt, 12)
        if key not in seg_mats:
            Ad_h, Bd0_h, Bd1_h = discretise(sysm.Az, sysm.Bw, h, "foh")
            seg_mats[key] = {"Ad": Ad_h, "Bd0k": Bd0_h[..., kn], "Bd1k": Bd1_h[..., kn],
                             "Bd0n": Bd0_h[..., nu_sl], "Bd1n": Bd1_h[..., nu_sl],
                             "Gn": Szk @ Bd1_h[..., nu_sl] + Swn, "sub": None, "h": h}
        return seg_mats[key]

    def road_w(r, sl):
        return np.concatenate([r, sl]) if has_slope else r.copy()

    # A road jump (a step's edge): the plant's state is continuous across it -- tyre
    # damping enters through the state's definition, so the wheel's velocity jumps by
    # c_t h / m_u by itself (the step's Dirac road velocity through the tyre damper).
    # With lift-off a tyre cannot pull: a step down's Dirac pull does not act, so an
    # impulse through the tyre-force channel undoes the wheel's velocity jump.
    cancel = None
    if limits.lift_off and has_slope and "tyre" in cols:
        cancel = np.zeros((N, nz, R.shape[0]))
        tyre_cols = list(range(cols["tyre"].start, cols["tyre"].stop))
        for i, name in enumerate(sysm.road_inputs):
            c = name[len("road"):].lstrip("_")
            wv = signal_name("wheel_vel", c)
            if wv not in all_names or i >= len(tyre_cols):
                continue
            o = all_names.index(wv)
            jump_vu = sysm.Yw[:, o, cols["road"].start + i]  # wheel velocity per unit step
            bt = sysm.Bw[:, :, tyre_cols[i]]  # state change per unit tyre-force impulse
            gain = np.einsum("nj,nj->n", sysm.Yz[:, o], bt)
            ok = np.abs(gain) > 1e-12 * (1 + np.abs(jump_vu))
            cancel[ok, :, i] = -(jump_vu[ok] / gain[ok])[:, None] * bt[ok]

    def jump(z, nu, r_before, r_after, when):
        """The road jumps at ``when``: the limit forces are found again on its new side
        (and a step down's pull through the tyre damper is undone, see above)."""
        step = r_after - r_before
        if cancel is not None and np.any(step < 0):
            z = z + np.einsum("nji,i->nj", cancel, np.minimum(step, 0.0))
        return z, nu, bool(np.any(step != 0))

    def segment(z, nu, ta, tb_, ra, rb, resolve):
        """From ``ta`` to ``tb_`` with the road linear from ``ra`` to ``rb``."""
        M = segment_matrices(tb_ - ta)
        sl = (rb - ra) / (tb_ - ta)
        wa, wb = road_w(ra, sl), road_w(rb, sl)
        if nonlinear and resolve:
            nu = solve_nu(_mv(Szk, z) + Swk @ wa, nu, Swn, ta)
        base = _mv(M["Ad"], z) + M["Bd0k"] @ wa + M["Bd1k"] @ wb
        if not nonlinear:
            return base, nu, wb
        base += _mv(M["Bd0n"], nu)
        nu_end = solve_nu(_mv(Szk, base) + Swk @ wb, nu, M["Gn"], tb_)
        z_new = base + _mv(M["Bd1n"], nu_end)
        changed = np.any((nu != 0) != (nu_end != 0), axis=1)
        if changed.any():
            idx = np.flatnonzero(changed)
            if M["sub"] is None:
                M["sub"] = _substep_matrices(sysm, M["h"] / _SUBSTEPS, kn, nu_sl)
            z_new[idx], nu_end[idx] = _substeps(M["sub"], z[idx], nu[idx], idx, wa, wb,
                                                solve_nu, tb_)
        return z_new, nu_end, wb

    w0 = wknown(0, 0)
    if nonlinear:
        nu = solve_nu(_mv(Szk, z) + Swk @ w0, nu, Swn, t[0])
    # member-major buffers: each block's outputs are then one batched product
    Zb = np.empty((N, _BLOCK, nz))
    Wb = np.empty((N, _BLOCK, nw))
    Zb[:, 0], Wb[:, 0, kn], Wb[:, 0, nu_sl] = z, w0, nu
    start, j = 0, 1
    resolve_next = False
    for k in range(T - 1):
        if k in inner:  # breaks inside the step: exact segments between them
            nodes = [(t[k], R_plus[:, k], None)] + [
                (tb[i], b_left[:, i], b_right[:, i]) for i in inner[k]] + [
                (t[k + 1], R_minus[:, k + 1], None)]
            resolve = resolve_next
            ta, ra = nodes[0][0], nodes[0][1]
            for tn, rl, rr in nodes[1:]:
                z, nu, w_minus = segment(z, nu, ta, tn, ra, rl, resolve)
                resolve = slope_matters
                if rr is not None:
                    z, nu, jumped = jump(z, nu, rl, rr, tn)
                    resolve = resolve or jumped
                    ta, ra = tn, rr
            nu_end = nu
        else:
            w_plus = wknown(k, k)  # road at k, slope of interval k
            w_minus = wknown(k + 1, k)  # road at k+1, same slope
            if tb.size:
                w_plus[:R.shape[0]] = R_plus[:, k]
                w_minus[:R.shape[0]] = R_minus[:, k + 1]
            if nonlinear and resolve_next:
                nu = solve_nu(_mv(Szk, z) + Swk @ w_plus, nu, Swn, t[k])
            base = _mv(Ad, z) + Bd0k @ w_plus + Bd1k @ w_minus
            if nonlinear:
                base += _mv(Bd0n, nu)
                s0 = _mv(Szk, base) + Swk @ w_minus
                nu_end = solve_nu(s0, nu, Gn, t[k + 1])
                z_new = base + _mv(Bd1n, nu_end)
                changed = np.any((nu != 0) != (nu_end != 0), axis=1)
                if changed.any():  # a limit engaged or released in this step: substeps
                    idx = np.flatnonzero(changed)
                    if sub is None:
                        sub = _substep_matrices(sysm, dt / _SUBSTEPS, kn, nu_sl)
                    z_new[idx], nu_end[idx] = _substeps(sub, z[idx], nu[idx], idx, w_plus,
                                                        w_minus, solve_nu, t[k] + dt)
                z = z_new
            else:
                z = base
                nu_end = nu
        resolve_next = slope_matters and k in inner  # the next step's slope is its own
        if tb.size and np.any(R_plus[:, k + 1] != R_minus[:, k + 1]):  # a jump on the sample
            z, nu_end, resolve_next = jump(z, nu_end, R_minus[:, k + 1], R_plus[:, k + 1],
                                           t[k + 1])
            w_minus = w_minus.copy()
            w_minus[:R.shape[0]] = R_plus[:, k + 1]
        if nonlinear:
            if slope_matters and k + 1 < T - 1 and np.any(slope[:, k + 1] != slope[:, k]):
                resolve_next = True
            if resolve_next and k + 1 < T - 1 and (k + 1) not in inner:
                nu = solve_nu(_mv(Szk, z) + Swk @ wknown(k + 1, k + 1), nu_end, Swn, t[k + 1])
                resolve_next = False
            else:
                nu = nu_end
        else:
            nu = nu_end
        Zb[:, j], Wb[:, j, kn], Wb[:, j, nu_sl] = z, w_minus, nu_end
        j += 1
        if j == _BLOCK or k == T - 2:
            flush_block(sysm, law, t, start, j, Zb, Wb, Yz, Yw, Y, margins, sat, pos, keep,
                   all_names, lin_idx)
            start += j
            j = 0
    final = z
    outputs_arr = np.moveaxis(Y, 0, -1)
    return NonlinearBatchResponse(
        t, outputs_arr, tuple(keep), final,
        margins={n: margins[:, :, i].T.copy() for i, n in enumerate(margin_names)},
        saturated=np.moveaxis(sat, 0, -1), corners=corners, actuators=acts,
        jumps=tuple(float(x) for x in t[np.flatnonzero(np.any(R_plus != R_minus, axis=0))]))


def flush_block(sysm, law, t, start, nb, Zb, Wb, Yz, Yw, Y, margins, sat, pos, keep, all_names,
           lin_idx) -> None:
    """Outputs, switching functions and saturation flags of a block of stored steps;
    stops with an error at the first diverged state.  The step engine shared by
    :func:`simulate_batch` and :func:`suspctl.nonlinear.reference_simulate`: ``Zb``,
    ``Wb`` hold ``nb`` steps from sample ``start``; ``Y``, ``margins`` and ``sat`` are
    filled in place."""
    Zt, Wt = Zb[:, :nb], Wb[:, :nb]  # (N, nb, .)
    xs = Zt[:, :, :sysm.n_plant]
    bad = ~np.isfinite(xs) | (np.abs(xs) > DIVERGENCE_LIMIT)
    if bad.any():
        first = np.argwhere(bad)
        i, k, s = first[np.argmin(first[:, 1])]
        raise SimulationDivergedError(
            f"the nonlinear simulation diverged at t = {t[start + k]:.6g} s: state "
            f"{sysm.state_names[s]!r} of car/design {i} reached {Zt[i, k, s]:.3g} "
            f"(limit {DIVERGENCE_LIMIT:g} in SI units); the controller does not stabilise "
            "this car with these limits -- check its gains, or the limits")
    sl = slice(start, start + nb)
    if lin_idx:
        Y[sl, :, :len(lin_idx)] = (Zt @ Yz + Wt @ Yw).transpose(1, 0, 2)
    S = (Zt @ sysm.Sz.transpose(0, 2, 1) + Wt @ sysm.Sw.transpose(0, 2, 1))  # (N, nb, ns)
    Sf = S.reshape(-1, S.shape[-1])
    N = Zt.shape[0]
    law_n = law
    lift = np.repeat(law_n.loads, nb, axis=0)
    f_e = Sf[:, sysm.srows["tyre_element"]]
    travel = Sf[:, sysm.srows["travel"]]
    m_lift = lift - f_e
    m_comp = -law_n.comp_clear - travel
    m_reb = travel - law_n.reb_clear
    if not sysm.limits.lift_off:
        total = lift - f_e
        contact = np.ones_like(f_e)
    else:
        total = np.maximum(lift - f_e, 0.0)
        contact = (m_lift > 0).astype(float)
    nu = Wt[:, :, sysm.nu_slice].reshape(N * nb, -1)
    c = sysm.cols
    off = sysm.nu_slice.start
    stop = nu[:, c["stop"].start - off:c["stop"].stop - off]
    margins[sl] = np.concatenate([m_lift, m_comp, m_reb], axis=1).reshape(N, nb, -1).transpose(1, 0, 2)
    na = len(sysm.actuators)
    if na:
        delta = nu[:, c["delta"].start - off:c["delta"].stop - off]
        flag = np.abs(delta) > 1e-9 * (1.0 + np.abs(Sf[:, sysm.srows["f_lin"]]))
        if c["rho"].stop > c["rho"].start:
            rho = nu[:, c["rho"].start - off:c["rho"].stop - off]
            flag |= np.abs(rho) > 1e-9 * (1.0 + law_n.rate)
        sat[sl] = flag.reshape(N, nb, na).transpose(1, 0, 2)
    extras = {}
    for jc, corner in enumerate(sysm.corners):
        extras[signal_name("contact", corner)] = contact[:, jc]
        extras[signal_name("tyre_force_total", corner)] = total[:, jc]
        extras[signal_name("stop_force", corner)] = stop[:, jc]
    for o, i in pos.items():
        if o in extras:
            Y[sl, :, i] = extras[o].reshape(N, nb).T


def simulate(car, road, t, *, limits: Limits, design=None, speed=None, wheelbase=None,
             right="same", delay=None, outputs=None) -> NonlinearResponse:
    """Simulate one car with tyre lift-off, travel stops and actuator limits.

    Parameters
    ----------
    car : parameter set (e.g. ``QuarterCar``) or SecondOrderModel
        The car, as validated parameters or its second-order model.
    road : Profile, dict or array
        Road profile (with ``speed`` [m/s] for space profiles and ``wheelbase`` [m]
        for cars with rear wheels; ``right`` and ``delay`` as in
        :func:`suspctl.roads.road_inputs`),
        or road samples by input name.
    t : array_like
        Evenly spaced, increasing times [s] (:func:`suspctl.sim.time_vector`).
    limits : Limits
        ``Limits()`` (all off) reproduces the linear :func:`suspctl.simulate`.
    design : DesignResult, optional
        Closes the loop with the design's controller as designed; its sensors are
        taken from the nonlinear car by name, its actuators are ``force_<c>``.
    speed, wheelbase, right, delay
        How a road profile maps onto time, as in :func:`simulate`.
    outputs : list of str, optional
        Keep only these outputs.

    Returns
    -------
    NonlinearResponse
        Every output of the linear plant (closed loop: plus the applied actuator
        forces ``force_<c>``), ``tyre_force_<c>`` (dynamic part, compression +, of the
        actual tyre force), ``tyre_force_total_<c>`` [N], ``contact_<c>`` (1/0) and
        ``stop_force_<c>`` [N, extension +].

    Raises
    ------
    SimulationDivergedError
        If a state grows beyond :data:`DIVERGENCE_LIMIT` (names the time and state).
    """
    if isinstance(car, (list, tuple)):
        raise TypeError("simulate takes one car; use suspctl.nonlinear.simulate_batch for many")
    b = simulate_batch(car, road, t, limits=limits, designs=design, speed=speed,
                       wheelbase=wheelbase, right=right, delay=delay, outputs=outputs)
    if len(b) != 1:
        raise ValueError("simulate takes one car and one design; use simulate_batch")
    tt = np.asarray(t, float)
    sysm_inputs = ()
    return NonlinearResponse(b.t, b.outputs[0], b.output_names, np.zeros((0, tt.size)),
                             sysm_inputs, "nonlinear", b.final_state[0],
                             margins={k: v[0] for k, v in b.margins.items()},
                             saturated=b.saturated[0], corners=b.corners, actuators=b.actuators,
                             jumps=b.jumps)
