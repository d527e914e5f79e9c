"""The batched metric groups of one chunk of samples.

The groups are stability, random-road RMS, bump peaks and H-infinity norm (the module
docstring of :mod:`.analysis` defines each).
"""

from __future__ import annotations

import functools

import control
import numpy as np

from ..covariance import lyapunov_covariance
from ..plants.silent import silent_modes
from ..signals import (
    REAR_CORNERS,
    RIGHT_CORNERS,
    base_of,
    corner_of,
    is_velocity_road,
)
from ..uncertain import (
    UncertainCar,
)
from .batch import (
    close_batch,
    hinf_norm_batch,
    road_shaping,
    sampled_plants,
)
from .randomroad import road_variances

__all__ = []


from .requirements import _OPTIONAL, GROUPS


def _static_loads(car: UncertainCar, values: np.ndarray) -> dict:
    """Static tyre load of each corner [N] per sample: each sampled car's own
    equilibrium under gravity (:func:`suspctl.plants.static_tyre_load_array`), so a
    sampled stiffness moves the split between the corners of a full car as well as a
    sampled mass."""
    from ..plants.batch import mechanics_batch
    from ..plants.statics import static_tyre_load_array

    fields = car.fields_of(values)
    N = np.atleast_2d(values).shape[0]
    model = mechanics_batch(car.params, fields) if fields else mechanics_batch([car.params])
    loads = np.broadcast_to(static_tyre_load_array(model), (N, len(model.corners)))
    return {c: loads[:, j].copy() for j, c in enumerate(model.corners)}


@functools.lru_cache(maxsize=1)
def _wk_matrices():
    from ..analysis.comfort import weighting

    W = control.ss(weighting("Wk"))
    return tuple(np.asarray(x, float) for x in (W.A, W.B, W.C, W.D))


def _wk_variance(A, B, C_acc, P11) -> np.ndarray:
    """Variance of the ISO 2631 Wk-weighted signal ``C_acc x`` (Sylvester cascade).

    With the weighting filter ``(Aw, Bw, Cw, Dw)`` driven by ``C_acc x``, the joint
    covariance has blocks ``P11`` (given), ``P12`` solving
    ``A P12 + P12 Aw' + P11 C' Bw' = 0`` and ``P22`` solving
    ``Aw P22 + P22 Aw' + Bw C P12 + (Bw C P12)' = 0``.  Both are solved in the
    eigenbases of ``A`` (per sample) and ``Aw`` (once): element-wise divisions by
    ``λ_i + μ_j``.  Samples whose eigenvector basis is ill-conditioned are solved by
    columns instead (one small linear solve per filter mode).
    """
    Aw, Bw, Cw, Dw = _wk_matrices()
    n = A.shape[1]
    mu, U = np.linalg.eig(Aw)
    Ui = np.linalg.inv(U)
    Q12 = (P11 @ np.swapaxes(C_acc, 1, 2)) @ Bw.T[None]  # (N, n, nw)
    # A X + X Aw' = -Q12 with A = V diag(lam) V^-1, Aw' = Ui' diag(mu) U'
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    cond = np.linalg.norm(V, axis=(1, 2)) * np.linalg.norm(Vi, axis=(1, 2))  # >= 2-norm cond
    good = np.isfinite(cond) & (cond < 1e8)
    P12 = np.empty(Q12.shape)
    if good.any():
        Qt = Vi[good] @ Q12[good] @ Ui.T[None]  # V^-1 Q12 Ui'
        Xt = -Qt / (lam[good][:, :, None] + mu[None, None, :])
        P12[good] = np.real(V[good] @ Xt @ U.T[None])
    if (~good).any():
        bad = ~good
        lam_w, Vw = np.linalg.eig(Aw.T)
        R = -(Q12[bad] @ Vw)
        M = A[bad][:, None] + lam_w[None, :, None, None] * np.eye(n)[None, None]
        Y = np.linalg.solve(M, np.swapaxes(R, 1, 2)[..., None])[..., 0]
        P12[bad] = np.real(np.swapaxes(Y, 1, 2) @ np.linalg.inv(Vw))
    Q22 = Bw[None] @ C_acc @ P12
    Q22 = Q22 + np.swapaxes(Q22, 1, 2)
    Qt = Ui[None] @ Q22 @ Ui.conj().T[None]
    Pt = -Qt / (mu[:, None] + mu.conj()[None, :])[None]
    P22 = np.real(U[None] @ Pt @ U.conj().T[None])
    var = (Cw[None] @ P22 @ Cw.T[None])[:, 0, 0]
    if np.any(Dw):
        var = var + 2 * Dw[0, 0] * (C_acc @ P12 @ Cw.T[None])[:, 0, 0] \
            + Dw[0, 0] ** 2 * (C_acc @ P11 @ np.swapaxes(C_acc, 1, 2))[:, 0, 0]
    return var


def _rms_metrics(job, closed, values, loads, out, ok):
    car = job.car
    speeds = job.analysis.speeds(car, values)[ok]
    classes = np.array(car.road_classes(values), dtype=object)[ok]
    scale = np.empty(speeds.size)
    for c in set(classes):
        sel = classes == c
        scale[sel] = np.sqrt(job.analysis.road_filter.intensity(c, speeds[sel]))
    names = list(closed.outputs)
    travel = [o for o in names if base_of(o) == "travel"]
    tyre = [o for o in names if o == "tyre_force" or o.startswith("tyre_force_")]
    force = [o for o in names[len(names) - len(job.controller[5]):]]
    extra = [o for o in ("pitch_acc", "roll_acc") if o in names]
    outputs = ["heave_acc"] + extra + travel + tyre + force
    wheelbase = getattr(car.params, "wheelbase", None)
    sub = _subset(closed, ok)
    var, var_wk = 0.0, 0.0
    rf = job.analysis.road_filter
    for prefilter, right_sign in job.analysis.coherence.parts(speeds):
        # independent parts of the two-track road: their variances add
        if rf.pade_order is None:  # the rear wheels' delay exact
            v, v_wk = road_variances(sub, speeds, scale, wheelbase, rf, outputs,
                                     right_sign=right_sign, prefilter=prefilter,
                                     weighting=_wk_matrices())
            var, var_wk = var + v, var_wk + v_wk
            continue
        A, B, C = road_shaping(sub, speeds, scale, wheelbase, rf,
                               outputs, right_sign=right_sign, prefilter=prefilter)
        P = lyapunov_covariance(A, B, np.eye(1))
        var = var + np.einsum("npi,nij,npj->np", C, P, C)
        var_wk = var_wk + _wk_variance(A, B, C[:, :1], P)
    sd = np.sqrt(np.maximum(var, 0.0))
    col = {o: sd[:, k] for k, o in enumerate(outputs)}
    out["rms_heave_acc"][ok] = col["heave_acc"]
    for o in extra:
        out[f"rms_{o}"][ok] = col[o]
    out["rms_travel"][ok] = np.max([col[o] for o in travel], axis=0)
    out["rms_tyre_load_ratio"][ok] = np.max(
        [col[o] / loads[corner_of(o)][ok] for o in tyre], axis=0)
    out["rms_force"][ok] = np.max([col[o] for o in force], axis=0) if force else 0.0
    out["rms_heave_acc_wk"][ok] = np.sqrt(np.maximum(var_wk, 0.0))


def _subset(b, ok):
    from ..plants.batch import PlantBatch

    return PlantBatch(b.A[ok], b.B[ok], b.C[ok], b.D[ok], b.states, b.inputs, b.outputs, b.name)


def _bump_inputs(job, closed, speeds, t):
    """Road inputs (N, m, T) of the stated bump at each sample's speed."""
    prof = job.analysis.bump
    side = job.analysis.bump_side
    wheelbase = getattr(job.car.params, "wheelbase", None)
    u = np.zeros((speeds.size, len(closed.inputs), t.size))
    for k, name in enumerate(closed.inputs):
        if side != "both" and (corner_of(name) in RIGHT_CORNERS) != (side == "right"):
            continue  # the bump is under the other side's wheels
        rear = corner_of(name) in REAR_CORNERS
        delay = (wheelbase / speeds) if rear else np.zeros_like(speeds)
        if prof.domain == "space":
            s = speeds[:, None] * (t[None, :] - delay[:, None])
            u[:, k] = prof.slope(s) * speeds[:, None] if is_velocity_road(name) \
                else prof.height(s)
        else:
            s = t[None, :] - delay[:, None]
            u[:, k] = prof.slope(s) if is_velocity_road(name) else prof.height(s)
    return u


def _peak_metrics(job, closed, values, loads, out, ok):
    from ..sim import simulate_batch, time_vector
    from ..streaming import Peak

    names = list(closed.outputs)
    travel = [o for o in names if base_of(o) == "travel"]
    tyre = [o for o in names if o == "tyre_force" or o.startswith("tyre_force_")]
    force = names[len(names) - len(job.controller[5]):]
    motion = [o for o in ("heave_acc", "pitch", "roll") if o in names]
    t = time_vector(job.analysis.duration, job.analysis.dt)
    speeds = job.analysis.speeds(job.car, values)[ok]
    u = _bump_inputs(job, closed, speeds, t)
    # peaks streamed tile by tile: never the N x p x T outputs (hundreds of MB a chunk)
    wanted = travel + tyre + force + motion
    res = simulate_batch(_subset(closed, ok), t, u, reduce=[Peak(o) for o in wanted])
    col = {o: res.metrics[f"peak_{o}"] for o in wanted}
    out["peak_travel"][ok] = np.max([col[o] for o in travel], axis=0)
    out["peak_tyre_force"][ok] = np.max([col[o] for o in tyre], axis=0)
    out["peak_tyre_load_ratio"][ok] = np.max(
        [col[o] / loads[corner_of(o)][ok] for o in tyre], axis=0)
    out["peak_force"][ok] = np.max([col[o] for o in force], axis=0) if force else 0.0
    for o in motion:
        out[f"peak_{o}"][ok] = col[o]


def _performance_rows(closed, perf: dict, actuators):
    rows, d_rows = [], []
    for sig, w in perf.items():
        names = list(actuators) if sig == "force" else [sig]
        for nm in names:
            k = closed.output_index(nm)
            rows.append(float(w) * closed.C[:, k])
            d_rows.append(float(w) * closed.D[:, k])
    return np.stack(rows, axis=1), np.stack(d_rows, axis=1)


def _hinf_metrics(job, closed, values, out, ok):
    b = _subset(closed, ok)
    Cz, Dz = _performance_rows(b, job.performance, job.controller[5])
    A, B = b.A, b.B
    static = np.zeros(len(b))
    if job.road_form == "displacement":
        # from road velocity: G(s)/s = Cz (sI - A)^-1 (A^-1 B) + G(0)/s.  The first term
        # is the dynamic response (exactly G(s)/s when G(0) = 0); the static part G(0)
        # (per metre of constant road height) is reported on its own, as static_gain
        AiB = np.linalg.solve(A, B)
        G0 = Dz - Cz @ AiB
        scale = np.abs(Cz) @ np.abs(AiB) + np.abs(Dz) + 1e-300  # round-off scale
        G0 = np.where(np.abs(G0) <= 1e-8 * scale, 0.0, G0)
        static = np.linalg.svd(G0, compute_uv=False)[:, 0]
        B, Dz = AiB, np.zeros_like(Dz)
    gamma, _, nfb = hinf_norm_batch(A, B, Cz, Dz)
    out["gamma"][ok] = gamma
    if "static_gain" in out:
        out["static_gain"][ok] = static
    return nfb


def _analyse_values(job, values: np.ndarray) -> dict:
    """Every metric of the job for sample rows ``values`` (N, d)."""
    values = np.atleast_2d(np.asarray(values, float))
    N = values.shape[0]
    wanted = [m for g in job.analysis.groups for m in GROUPS[g]]
    out = {m: np.full(N, np.inf) for m in wanted}
    Ac, Bc, Cc, Dc, sensors, actuators = job.controller
    if job.schedule is not None:  # the gain at each sample's measured sprung mass
        K0, K1, k = job.schedule
        Dc = K0[None] + (1.0 / values[:, k])[:, None, None] * K1[None]
    plants = sampled_plants(job.car, values, job.road_form, sensors)
    closed = close_batch(plants, Ac, Bc, Cc, Dc, sensors, actuators)
    lam = silent_modes(closed.A, states=closed.states).eigenvalues(closed.A)  # warp by structure
    absc = lam.real.max(axis=1)
    mag = np.abs(lam)
    zeta = np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 1.0).min(axis=1)
    ok = absc < 0
    out["stable"] = ok.astype(float)
    out["worst_damping"] = zeta
    out["spectral_abscissa"] = absc
    fallbacks = 0
    if ok.any():
        loads = _static_loads(job.car, values)
        if "rms" in job.analysis.groups:
            _rms_metrics(job, closed, values, loads, out, ok)
        if "peak" in job.analysis.groups:
            _peak_metrics(job, closed, values, loads, out, ok)
        if "hinf" in job.analysis.groups:
            fallbacks = _hinf_metrics(job, closed, values, out, ok)
    for metric, signal in _OPTIONAL.items():
        if metric in out and signal not in closed.outputs:
            out[metric][:] = np.nan  # the car has no such motion
    out["_fallbacks"] = np.array([fallbacks])
    return out
