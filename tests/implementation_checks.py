"""Second routes of the comparison's implementation ids (issue 22 §5), one per id:

* ``D.C.estimated.rms_heave_acc`` -- the Kalman gain solved here from the filter's
  stated model (:func:`scipy.linalg.solve_continuous_are`, not ``control.lqe``) and
  checked against the design's, the observer-based controller assembled here, closed
  on the car by ``control.interconnect`` (by signal name) and run by
  ``control.forced_response`` on the road typed here;
* ``D.C.sampled.rms_heave_acc`` and ``D.C.slowest_rate_hz`` -- the discretised loop
  simulated here: the car stepped exactly by one block matrix exponential of its own
  (force held, road linear over each step), the controller by
  :func:`scipy.signal.cont2discrete`, the computation delay a queue, on the road typed
  here; the slowest rate is checked at its own rate (no figure 5 % worse than the
  ideal, the ideal by ``forced_response``) and at the next slower rate of the grid
  typed here (outside the band or unstable);
* ``D.C.disk_margin_db`` -- ``control.disk_margins`` (slycot's μ bound, ab13md) of the
  loop broken at the plant input, built here, on a 4000-point frequency grid (the
  production code: its own μ bound by diagonal scaling on 500 points).

The routes rebuild each design at its published tuned scale (``figure_checks``'s
``_cmp_design``) and read the study's stated set-up (road, speed, seeds, sensor set).
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg
import scipy.signal

from suspctl import presets, roads

#: what designs/comparison.py states: 1 kHz, one sample of delay, 5 % band, the grid
#: 10**(j/n) Hz from 10 kHz down to 1 Hz with n = 3 per decade in fast mode, 12 otherwise
DT, DELAY, BAND = 1e-3, 1, 0.05
#: the longest step of the car between controller samples (the figures are RMS over
#: every step), and the ideal's output step [s]
H_MAX = 1e-3


def rate_grid(fast: bool) -> np.ndarray:
    """The slowest-rate search's grid [Hz], fastest first, typed here."""
    n = 3 if fast else 12
    return 10.0 ** (np.arange(4 * n, -1, -1) / n)


def _setup(ctx, car):
    from figure_checks import _CARS

    mod = ctx.module
    params = presets.get(_CARS[car]).params
    cls = mod.ROAD_CLASS[car]
    left = roads.ISO8608(cls, seed=mod.SEED, fade_in=5.0)
    right = roads.ISO8608(cls, seed=mod.SEED + 1, fade_in=5.0)
    return mod, params, left, right


def road_samples(ctx, car, names, t) -> np.ndarray:
    """The comparison road of ``car`` at times ``t`` for the inputs ``names`` (road
    heights or road velocities; the full car's tracks independent, rear delayed)."""
    from figure_checks import profile_inputs

    mod, params, left, right = _setup(ctx, car)
    kw = dict(speed=mod.SPEED)
    if car == "full":
        kw.update(wheelbase=params.wheelbase, right=right)

    out = profile_inputs(control.ss([], [], [], np.zeros((0, len(names))),
                                    inputs=list(names)), left, t, **kw)
    for name in names:
        if name.startswith("road_vel"):
            corner = name[len("road_vel"):].lstrip("_")
            track = left if corner in ("", "fl", "rl", "front", "rear", "left") else right
            tt = t - (params.wheelbase / mod.SPEED if corner in ("rl", "rr") else 0.0)
            out[name] = mod.SPEED * np.asarray(track.slope(mod.SPEED * tt))
    return np.vstack([out[n] for n in names])


def _duration(ctx) -> float:
    return 8.0 if ctx.fast else 20.0


def _design(ctx, fid, car):
    from figure_checks import _cmp_design

    return _cmp_design(ctx, fid, car)[0]


def _is_road(name) -> bool:
    return name == "road" or name.startswith("road_")


def _rows(plant, names):
    """Rows ``(C, D)`` of ``plant`` for ``names``: its outputs, or its states (unit
    rows), whichever the name is."""
    A = np.asarray(plant.A, dtype=float)
    C, D = np.asarray(plant.C, dtype=float), np.asarray(plant.D, dtype=float)
    outs, states = list(plant.output_labels), list(plant.state_labels)
    Cr, Dr = [], []
    for n in names:
        if n in outs:
            Cr.append(C[outs.index(n)])
            Dr.append(D[outs.index(n)])
        else:
            assert n in states, f"{n} is neither an output nor a state of {plant.name}"
            Cr.append(np.eye(A.shape[0])[states.index(n)])
            Dr.append(np.zeros(D.shape[1]))
    return np.array(Cr).reshape(len(names), A.shape[0]), np.array(Dr).reshape(len(names), -1)


def _figure_rows(plant):
    """The outputs the figures are of: heave_acc, travel, tyre_force (by corner)."""
    from figure_checks import CORNERS

    def of(base):
        return [n for n in plant.output_labels
                if n == base or (n.startswith(base + "_") and n[len(base) + 1:] in CORNERS)]
    return {"heave_acc": ["heave_acc"], "travel": of("travel"), "tyre_force": of("tyre_force")}


def _ms(y) -> float:
    return float(np.sqrt(np.mean(np.asarray(y) ** 2)))


def _figures(signals: dict) -> dict:
    """The four figures (mean square over the samples, as the study states them)."""
    out = {"rms_heave_acc": _ms(signals["heave_acc"][0])}
    for key, base in (("rms_travel", "travel"), ("rms_tyre_force", "tyre_force"),
                      ("rms_force", "force")):
        out[key] = max((_ms(y) for y in signals[base]), default=0.0)
    return out


def ideal_figures(ctx, fid, car) -> dict:
    """The continuous loop's figures by forced_response at 1 ms on the road typed here."""
    def build():
        design = _design(ctx, fid, car)
        loop = design.closed_loop
        t = H_MAX * np.arange(round(_duration(ctx) / H_MAX) + 1)
        names = [n for n in loop.input_labels if _is_road(n)]
        u = np.zeros((loop.ninputs, t.size))
        u[[list(loop.input_labels).index(n) for n in names]] = road_samples(ctx, car, names, t)
        y = np.atleast_2d(control.forced_response(loop, T=t, U=u).outputs)
        labels = list(loop.output_labels)
        rows = _figure_rows(design.plant)
        forces = list(design.controller.output_labels)
        sig = {k: [y[labels.index(n)] for n in v] for k, v in rows.items()}
        sig["force"] = [y[labels.index(n)] for n in forces]
        return _figures(sig)
    return ctx.cached(("impl-ideal", fid, car), build)


def sampled_run(ctx, fid, car, dt, delay) -> dict | None:
    """The sampled loop's figures, simulated here (None: unstable, the state grows)."""
    def build():
        design = _design(ctx, fid, car)
        plant, ctrl = design.plant, design.controller
        forces = list(ctrl.output_labels)
        ins = list(plant.input_labels)
        road_names = [n for n in ins if _is_road(n)]
        A = np.asarray(plant.A, dtype=float)
        B = np.asarray(plant.B, dtype=float)
        Bu, Br = B[:, [ins.index(f) for f in forces]], B[:, [ins.index(r) for r in road_names]]
        n, na, nr = A.shape[0], Bu.shape[1], Br.shape[1]
        m = max(1, int(np.ceil(dt / H_MAX - 1e-9)))
        h = dt / m
        # [x, u, r, s]' = [A x + Bu u + Br r, 0, s, 0]: force held, road r + s (t - t_k)
        N = n + na + 2 * nr
        M = np.zeros((N, N))
        M[:n, :n], M[:n, n:n + na], M[:n, n + na:n + na + nr] = A, Bu, Br
        M[n + na:n + na + nr, n + na + nr:] = np.eye(nr)
        E = scipy.linalg.expm(M * h)
        Phi, Gu = E[:n, :n], E[:n, n:n + na]
        Gr, Gs = E[:n, n + na:n + na + nr], E[:n, n + na + nr:]
        Cs, Ds = _rows(plant, list(ctrl.input_labels))
        Dsu, Dsr = Ds[:, [ins.index(f) for f in forces]], Ds[:, [ins.index(r) for r in road_names]]
        rows = _figure_rows(plant)
        names = [x for v in rows.values() for x in v]
        Cf, Df = _rows(plant, names)
        Dfu, Dfr = Df[:, [ins.index(f) for f in forces]], Df[:, [ins.index(r) for r in road_names]]
        if ctrl.nstates:
            Ac, Bc, Cc, Dc, _ = scipy.signal.cont2discrete(
                (np.asarray(ctrl.A), np.asarray(ctrl.B), np.asarray(ctrl.C),
                 np.asarray(ctrl.D)), dt, method="zoh")
        else:
            Ac, Bc = np.zeros((0, 0)), np.zeros((0, ctrl.ninputs))
            Cc, Dc = np.zeros((na, 0)), np.asarray(ctrl.D, dtype=float)
        if not _stable(Phi, Gu, Cs, Dsu, Ac, Bc, Cc, Dc, m, delay):
            return None
        t = h * np.arange(round(_duration(ctx) / h) + 1)
        # the road as the study states it: its samples every 1 ms, linear between them
        t1 = H_MAX * np.arange(round(_duration(ctx) / H_MAX) + 1)
        r1 = road_samples(ctx, car, road_names, t1)
        r = np.vstack([np.interp(t, t1, row) for row in r1])
        x, xc, u = np.zeros(n), np.zeros(Ac.shape[0]), np.zeros(na)
        queue = [np.zeros(na) for _ in range(delay)]
        Y = np.empty((len(names), t.size))
        U = np.empty((na, t.size))
        for k in range(t.size):
            if k % m == 0:
                y = Cs @ x + Dsr @ r[:, k] + Dsu @ u  # the force acting until t_k
                v = Cc @ xc + Dc @ y
                xc = Ac @ xc + Bc @ y
                queue.append(v)
                u = queue.pop(0)
            Y[:, k] = Cf @ x + Dfr @ r[:, k] + Dfu @ u
            U[:, k] = u
            if k + 1 < t.size:
                x = Phi @ x + Gu @ u + Gr @ r[:, k] + Gs @ ((r[:, k + 1] - r[:, k]) / h)
        sig, i = {}, 0
        for key, v in rows.items():
            sig[key] = list(Y[i:i + len(v)])
            i += len(v)
        sig["force"] = list(U)
        return _figures(sig)
    return ctx.cached(("impl-sampled", fid, car, float(dt), int(delay)), build)


def _stable(Phi, Gu, Cs, Dsu, Ac, Bc, Cc, Dc, m, delay) -> bool:
    """The loop's map over one controller period (no road), built column by column by
    the same steps as the run; stable when every eigenvalue is inside the unit circle
    (one at 1 within 1e-9: an integrator no force reaches, let through)."""
    n, q, na = Phi.shape[0], Ac.shape[0], Gu.shape[1]
    N = n + q + na * (1 + delay)

    def period(z):
        x, xc, u = z[:n], z[n:n + q], z[n + q:n + q + na]
        queue = list(z[n + q + na:].reshape(delay, na)) if delay else []
        y = Cs @ x + Dsu @ u
        v = Cc @ xc + Dc @ y
        xc = Ac @ xc + Bc @ y
        queue.append(v)
        u = queue.pop(0)
        for _ in range(m):
            x = Phi @ x + Gu @ u
        return np.concatenate([x, xc, u, *queue])

    T = np.column_stack([period(e) for e in np.eye(N)])
    lam = np.linalg.eigvals(T)
    return bool(np.all((np.abs(lam) < 1.0) | (np.abs(lam - 1.0) < 1e-9)))


def _within(figs, ref) -> float:
    """How far the worst figure is above the ideal's, relatively (each figure an RMS,
    larger being worse; <= 0 when every figure is at or below the ideal's)."""
    return max((figs[k] - ref[k]) / ref[k] for k in ref if ref[k] > 0)


def sampled_rms(ctx, fig):
    fid, car = fig["id"].split(".")[:2]
    figs = sampled_run(ctx, fid, car, DT, DELAY)
    assert figs is not None, f"{fig['id']}: the loop sampled at {1 / DT:g} Hz diverges here"
    return figs["rms_heave_acc"]


def slowest_rate(ctx, fig):
    """The published rate must be a rate of the grid, within the band there, and the
    grid's next slower rate outside it (or unstable)."""
    fid, car = fig["id"].split(".")[:2]
    rate = float(fig["ours"])
    grid = rate_grid(ctx.fast)
    i = int(np.argmin(np.abs(grid - rate)))
    assert abs(grid[i] / rate - 1) < 1e-9, f"{fig['id']} = {rate} Hz is not a rate of the grid"
    ref = ideal_figures(ctx, fid, car)
    here = sampled_run(ctx, fid, car, 1.0 / grid[i], DELAY)
    assert here is not None and _within(here, ref) <= BAND * (1 + 1e-3), \
        f"{fig['id']}: at {rate:.4g} Hz the figures are not within {BAND:.0%} ({here}, {ref})"
    if i + 1 < grid.size:
        slower = sampled_run(ctx, fid, car, 1.0 / grid[i + 1], DELAY)
        assert slower is None or _within(slower, ref) > BAND * (1 - 1e-3), \
            (f"{fig['id']}: the next slower rate {grid[i + 1]:.4g} Hz is still within "
             f"{BAND:.0%}: the published rate is not the slowest")
    return rate


def estimated_rms(ctx, fig):
    """The Kalman gain solved here, the observer-based controller built here and closed
    on the car by name, run by forced_response on the road typed here."""
    from suspctl.implement import estimated_design, estimator_model, sensor_set

    fid, car = fig["id"].split(".")[:2]

    def build():
        design = _design(ctx, fid, car)
        plant, ctrl = design.plant, design.controller
        names = sensor_set(plant, ctx.module.DEFAULT_SENSORS)
        mdl = estimator_model(design, names)
        A, Bw, Bu, Cm, Dmu, Cs, Dsu = (np.asarray(mdl[k], dtype=float) for k in
                                       ("A", "Bw", "Bu", "Cm", "Dmu", "Cs", "Dsu"))
        W, V = np.asarray(mdl["W"], dtype=float), np.asarray(mdl["V"], dtype=float)
        P = scipy.linalg.solve_continuous_are(A.T, Cm.T, Bw @ W @ Bw.T, V)
        L = P @ Cm.T @ np.linalg.inv(V)
        est = estimated_design(design, names)
        # two Riccati solvers (slycot's and scipy's) on the full car's filter agree to
        # ~1e-5 of the largest gain
        np.testing.assert_allclose(np.asarray(est.gains["L"]), L, rtol=1e-3,
                                   atol=1e-4 * np.abs(L).max())
        # x̂' = A x̂ + Bu u + L (y - Cm x̂ - Dmu u); the design's controller on
        # ŷ = Cs x̂ + Dsu u; its output u (no feedthrough from ŷ to itself assumed away:
        # solved below)
        Ac, Bc, Cc, Dc = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
        # u = Cc xc + Dc (Cs x̂ + Dsu u)  =>  u = G (Cc xc + Dc Cs x̂)
        G = np.linalg.inv(np.eye(Dc.shape[0]) - Dc @ Dsu)
        q = Ac.shape[0]
        Kx, Kc = G @ Dc @ Cs, G @ Cc
        AA = np.block([[A - L @ Cm + (Bu - L @ Dmu) @ Kx, (Bu - L @ Dmu) @ Kc],
                       [Bc @ (Cs + Dsu @ Kx), Ac + Bc @ Dsu @ Kc]]) if q else \
            A - L @ Cm + (Bu - L @ Dmu) @ Kx
        BB = np.vstack([L, np.zeros((q, len(names)))])
        CC = np.hstack([Kx, Kc])
        K = control.ss(AA, BB, CC, np.zeros((CC.shape[0], len(names))), inputs=list(names),
                       outputs=list(ctrl.output_labels), name="kalman_here")
        from suspctl.implement import with_sensor_outputs

        sp = with_sensor_outputs(plant, names)  # the sensors' rows (signal definitions)
        sp = control.ss(sp.A, sp.B, sp.C, sp.D, inputs=list(sp.input_labels),
                        outputs=list(sp.output_labels), name="car_here")
        road_names = [r for r in sp.input_labels if _is_road(r)]
        loop = control.interconnect([sp, K], inplist=road_names, outlist=["heave_acc"],
                                    check_unused=False)
        t = H_MAX * np.arange(round(_duration(ctx) / H_MAX) + 1)
        u = road_samples(ctx, car, road_names, t)
        y = np.atleast_2d(control.forced_response(loop, T=t, U=u).outputs)
        return _ms(y[0])
    return ctx.cached(("impl-estimated", fid, car), build)


def disk_margin(ctx, fig):
    """control.disk_margins (slycot's μ) of -K(s) P(s), P from the forces to the
    controller's inputs, built here."""
    fid, car = fig["id"].split(".")[:2]

    def build():
        design = _design(ctx, fid, car)
        plant, ctrl = design.plant, design.controller
        forces = list(ctrl.output_labels)
        ins = list(plant.input_labels)
        Cs, Ds = _rows(plant, list(ctrl.input_labels))
        Pu = control.ss(np.asarray(plant.A, dtype=float),
                        np.asarray(plant.B, dtype=float)[:, [ins.index(f) for f in forces]],
                        Cs, Ds[:, [ins.index(f) for f in forces]])
        Kc = control.ss(*(np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D)))
        L = -1.0 * (Kc * Pu)  # u = K y: the loop at the plant input, negative feedback
        omega = np.logspace(-3, 4.5, 4000)
        _dm, dgm, _dpm = control.disk_margins(L, omega, skew=0.0)
        return float(dgm)
    return ctx.cached(("impl-disk", fid, car), build)


def state_feedback_loop(d, delay: int = 0) -> control.StateSpace:
    """``K_x (zI - A_d)⁻¹ B_d z^-delay`` of a discrete state-feedback design (a preview
    LQR), built here: the car's state matrices sampled with the force held (scipy
    expm), the design's state gain, the delay as a shift register; no sensors, no
    controller realisation (the second route of the discrete disk margins)."""
    p, dt = d.plant, d.dt
    ins = list(p.input_labels)
    A = np.asarray(p.A, dtype=float)
    B = np.asarray(p.B, dtype=float)[:, [ins.index(a) for a in d.actuators]]
    n, m = B.shape
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * dt)
    L = control.ss(E[:n, :n], E[:n, n:], d.gains["Kx"], np.zeros((m, m)), dt)
    for _ in range(delay):
        L = control.ss(np.zeros((m, m)), np.eye(m), np.eye(m), np.zeros((m, m)), dt) * L
    return L


#: ISO 8608's class C road, typed here: Gd(n0) [m³] at n0 [cycles/m]
ISO_C_GD, ISO_N0 = 256e-6, 0.1


def sensor_rows_by_hand(plant, names):
    """``(C, D)`` rows of measured sensors on ``plant``, typed here: a body
    accelerometer is the time derivative of the body velocity at its corner
    (``C_bv A``, ``C_bv B``; ``heave_acc`` on a quarter car), a travel or wheel
    accelerometer the plant's output of its name."""
    A, B = np.asarray(plant.A, dtype=float), np.asarray(plant.B, dtype=float)
    C, D = np.asarray(plant.C, dtype=float), np.asarray(plant.D, dtype=float)
    labels = list(plant.output_labels)
    rows_c, rows_d = [], []
    for s in names:
        if s == "body_acc":
            k = labels.index("heave_acc")
            rows_c.append(C[k])
            rows_d.append(D[k])
        elif s.startswith("body_acc_"):
            k = labels.index("body_vel_" + s[len("body_acc_"):])
            assert not np.any(D[k]), "a body velocity with feedthrough"
            rows_c.append(C[k] @ A)
            rows_d.append(C[k] @ B)
        else:
            k = labels.index(s)
            rows_c.append(C[k])
            rows_d.append(D[k])
    return np.array(rows_c), np.array(rows_d)


def preview_filter_by_hand(d, names, preview_error: float = 0.1, speed: float = 20.0):
    """The current-estimate Kalman filter of a preview design, from its stated model
    (issue 22's: the design's dt, slopes constant over each sample, unknown slopes of
    variance ``q / dt`` with ``q = 2π² Gd(n0) n0² v`` of an ISO 8608 class C road at
    ``speed``, previewed ones ``preview_error² q / dt``, sensor noise of density ``ρ``
    as variance ``ρ² / (2 dt)``; the heights of roads with no preview unknown, those
    combinations of them the sensors see statically random walks in the state), sampled
    by scipy's expm and solved by scipy's DARE.

    Returns
    -------
    dict
        ``Ad, Bd, Gam`` (``ζ(k+1) = Ad ζ + Bd F + Gam v``, ``ζ = [x̃, ρ]``), ``n``,
        ``G`` (``x̃ = x + G r``), ``Cm, Dr, Du`` (``y = Cm x + Dr r + Du F_held`` on the
        car's own state), ``Ca`` (``y`` from ``ζ``), ``M`` the current-estimate gain,
        ``known`` the roads with previewed slopes, ``seen`` those with known heights.
    """
    from suspctl.implement import DEFAULT_NOISE
    from suspctl.signals import base_of

    plant, pm = d.plant, d.model
    dt = pm.dt
    A, B = np.asarray(plant.A, dtype=float), np.asarray(plant.B, dtype=float)
    ri = [plant.input_labels.index(r) for r in pm.roads]
    fi = [plant.input_labels.index(f) for f in pm.forces]
    n, m, nr = A.shape[0], len(fi), len(ri)
    G = np.linalg.solve(A, B[:, ri])
    blk = np.zeros((n + m + nr, n + m + nr))
    blk[:n, :n], blk[:n, n:n + m], blk[:n, n + m:] = A, B[:, fi], G
    E = scipy.linalg.expm(blk * dt)
    Cy, Dy = sensor_rows_by_hand(plant, names)
    Cm, Dr, Du = Cy, Dy[:, ri], Dy[:, fi]
    G0 = Dr - Cm @ G  # the sensors' static response to the heights
    G0[np.abs(G0) < 1e-9 * max(1.0, np.abs(G0).max())] = 0.0  # round-off of a zero
    known = [c for c, r in enumerate(pm.roads) if pm.samples[r] > 0]
    seen = list(range(nr)) if pm.mode == "wheelbase" else known
    hidden = [c for c in range(nr) if c not in seen]
    Qh = (scipy.linalg.orth(G0[:, hidden].T) if hidden and np.any(G0[:, hidden])
          else np.zeros((len(hidden), 0)))
    k = Qh.shape[1]
    Ad = scipy.linalg.block_diag(E[:n, :n], np.eye(k))
    Bd = np.vstack([E[:n, n:n + m], np.zeros((k, m))])
    Gam = np.zeros((n + k, nr))
    Gam[:n] = E[:n, n + m:]
    Gam[n:, hidden] = dt * Qh.T
    Ca = np.hstack([Cm, G0[:, hidden] @ Qh])
    q = 2 * np.pi ** 2 * ISO_C_GD * ISO_N0 ** 2 * speed
    var = np.array([(preview_error ** 2 if c in known else 1.0) * q / dt for c in range(nr)])
    Qd = Gam @ np.diag(var) @ Gam.T
    Rd = np.diag([DEFAULT_NOISE[base_of(s)] ** 2 / 2 for s in names]) / dt
    P = scipy.linalg.solve_discrete_are(Ad.T, Ca.T, Qd, Rd)
    M = P @ Ca.T @ np.linalg.inv(Ca @ P @ Ca.T + Rd)
    return {"Ad": Ad, "Bd": Bd, "Gam": Gam, "n": n, "G": G, "G0": G0, "Cm": Cm, "Dr": Dr,
            "Du": Du, "Ca": Ca, "M": M, "known": known, "seen": seen, "road_states": k}


def preview_estimate_step(f, zp, y, r, h, v):
    """One sample of the filter ``f`` (:func:`preview_filter_by_hand`): the corrected
    estimate ``ζ`` from the a-priori ``zp``, the sensors ``y``, the heights under the
    wheels ``r`` (those it knows used) and the force held until now ``h``; and the
    function that predicts the next a-priori estimate from the force computed and the
    slopes ``v`` of this sample (the previewed ones used)."""
    seen = f["seen"]
    zf = zp + f["M"] @ (y - f["Ca"] @ zp - f["G0"][:, seen] @ r[seen] - f["Du"] @ h)
    v_known = np.zeros_like(v)
    v_known[f["known"]] = v[f["known"]]

    def predict(force):
        return f["Ad"] @ zf + f["Bd"] @ force + f["Gam"] @ v_known
    return zf, predict
