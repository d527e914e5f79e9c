"""Running a preview design, on the continuous car or on the road's samples.

A design runs either as its sampled controller on the continuous car (the force held
between samples, the car integrated on the road itself) or as its discrete closed loop
on the road's samples."""
from __future__ import annotations

import control
import numpy as np

from ...sim import Response, discretise
from ..lqr import (
    road_displacement_inputs,
)
from .model import _height_map
from .response import MpcResponse

__all__ = ["simulate_sampled", "simulate_closed_loop", "fine_road", "channel_inputs"]



def simulate_sampled(design, law, road, t, substeps: int = 1,
                     **road_kwargs) -> Response:
    """A sampled controller on the continuous car: the force is computed at the
    samples ``t`` (from the true state and the previewed road samples) and held, the
    plant integrated exactly at ``dt / substeps`` on the road heights at those finer
    steps (linear between them), so a road feature shorter than a few samples still
    reaches the wheels as it is.

    Parameters
    ----------
    design : PreviewDesign
        The design whose model (plant, roads, preview, ``dt``) the run uses.
    law : callable
        ``law(x_dev, slots, heights) -> (force, record)``: the force [N] at a sample
        from the state's deviation from the road's static equilibrium, the register
        (previewed slopes [m/s]) and the heights under the wheels [m]; ``record`` a dict
        (``solve_s``, ``cpu_s``, ``iterations``, ``fallback``, ``status``) or None.
    road : Profile or dict
        Road profile (with ``road_kwargs``) or ``{road: samples at t}`` (then linear
        between the samples for the plant too).
    t : numpy.ndarray
        Controller sample times [s], spaced by ``dt``.
    substeps : int
        Plant steps per sample (>= 1).
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``delay`` [s]... of
        :func:`suspctl.roads.road_inputs`.

    Returns
    -------
    MpcResponse
        Plant outputs and forces at every plant step (``(T - 1) substeps + 1`` times);
        ``solve_times``, ``cpu_times``, ``iterations`` per sample and ``events`` from
        the records; ``before_update`` the outputs at each sample with the force
        held until then (zero before the first sample).

    Raises
    ------
    ValueError
        ``substeps`` not an integer >= 1.
    """
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) \
            or substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be an integer >= 1")
    pm = design.model
    dt = pm.dt
    t = np.asarray(t, float)
    R = design.road_samples(road, t, **road_kwargs)
    T = t.size
    h = dt / substeps
    nf = (T - 1) * substeps + 1
    te, Rf = fine_road(design, road, t, substeps, R, **road_kwargs)
    roads = list(pm.roads)
    plant = design.plant
    A, B, C, Dm = (np.asarray(x, float) for x in (plant.A, plant.B, plant.C, plant.D))
    ri = [plant.input_labels.index(r) for r in roads]
    fi = [plant.input_labels.index(f) for f in pm.forces]
    G = np.linalg.solve(A, B[:, ri])
    Ad, Bd0, Bd1 = discretise(A, B[:, ri], h, "foh")
    _, Bf, _ = discretise(A, B[:, fi], h, "zoh")
    m = len(fi)
    Cr, Cf = Dm[:, ri], Dm[:, fi]
    n, S = A.shape[0], substeps
    # within sample k the force is held: after i steps the state is
    # Ad^i x_k + Σ_{l<i} Ad^(i-1-l) W_l + (Σ_{l<i} Ad^l) Bf F_k, W_l the road's part of
    # step l; the road's part is accumulated for every sample at once
    W = (Bd0 @ Rf[:, :T * S] + Bd1 @ Rf[:, 1:T * S + 1]).T.reshape(T, S, n)
    Pw = np.empty((S + 1, n, n))
    Qc = np.empty((S + 1, n, n))
    Pw[0], Qc[0] = np.eye(n), np.zeros((n, n))
    Yr = np.zeros((T, S + 1, n))
    for i in range(S):
        Pw[i + 1] = Ad @ Pw[i]
        Qc[i + 1] = Qc[i] + Pw[i]
        Yr[:, i + 1] = Yr[:, i] @ Ad.T + W[:, i]
    QB = Qc @ Bf  # (S + 1, n, m)
    x = -G @ Rf[:, 0]
    Xs = np.zeros((T, n))
    Fk = np.zeros((T, m))
    times, cpus, iters, events = np.zeros(T), np.zeros(T), np.zeros(T, int), []
    for k in range(T):
        F, rec = law(x + G @ Rf[:, k * S], pm.slot_values(R, k), R[:, k])
        F = np.asarray(F, float)
        if rec:
            times[k], cpus[k], iters[k] = rec["solve_s"], rec["cpu_s"], rec["iterations"]
            if rec["fallback"]:
                events.append({"t": float(t[k]), "status": rec["status"],
                               "applied": F.tolist(), "fallback": rec["fallback"]})
        Xs[k], Fk[k] = x, F
        x = Pw[S] @ x + Yr[k, S] + QB[S] @ F
    X = (np.einsum("ijk,tk->tij", Pw[:S], Xs) + Yr[:, :S]
         + np.einsum("ijk,tk->tij", QB[:S], Fk)).reshape(T * S, n)[:nf].T
    Fs = np.repeat(Fk, S, axis=0)[:nf].T
    Y = np.vstack([C @ X + Cr @ Rf[:, :nf] + Cf @ Fs, Fs])
    Fprev = np.vstack([np.zeros((1, m)), Fk[:-1]]).T  # the force held up to each sample
    Yb = np.vstack([C @ Xs.T + Cr @ Rf[:, :T * S:S] + Cf @ Fprev, Fprev])
    if not np.all(np.isfinite(Y)):
        from ...errors import SimulationDivergedError

        raise SimulationDivergedError(f"the sampled loop of {design.name!r} diverged")
    return MpcResponse(te[:nf], Y, tuple(plant.output_labels) + tuple(pm.forces),
                       Rf[:, :nf], tuple(roads), design.name, x, solve_times=times,
                       cpu_times=cpus, iterations=iters, events=events, before_update=Yb)


_HEIGHTS: dict = {}  # a few road evaluations (a tuning runs the same road many times)


def _heights(roads: list, te: np.ndarray, road, road_kwargs: dict) -> np.ndarray:
    """``road_inputs`` of ``roads`` at ``te`` as an (nr, te.size) read-only array, kept
    for the last few (road, times, options)."""
    from ...roads import road_inputs

    try:
        key = (tuple(roads), road, float(te[0]), float(te[-1]), te.size,
               tuple(sorted(road_kwargs.items())))
        hash(key)
    except TypeError:  # an unhashable road or option: no cache
        key = None
    if key is not None and key in _HEIGHTS:
        return _HEIGHTS[key]
    sig = road_inputs(roads, te, road, **road_kwargs)
    out = np.array([sig[r] for r in roads])
    out.flags.writeable = False
    if key is not None:
        if len(_HEIGHTS) >= 16:
            _HEIGHTS.pop(next(iter(_HEIGHTS)))
        _HEIGHTS[key] = out
    return out


def fine_road(design, road, t, substeps: int, R: np.ndarray,
              **road_kwargs) -> tuple[np.ndarray, np.ndarray]:
    """Road heights under the wheels at ``substeps`` steps per sample, up to one
    sample beyond the last: the profile itself, or the samples ``R`` linear between them.

    Parameters
    ----------
    design : PreviewDesign
        Its roads, ``dt`` and preview mode.
    road : Profile or dict
        The road (as :meth:`PreviewDesign.road_samples`).
    t : numpy.ndarray
        Sample times [s].
    substeps : int
        Steps per sample.
    R : numpy.ndarray
        ``design.road_samples(road, t, ...)`` (used when ``road`` is not a profile).
    **road_kwargs
        Road options of :func:`suspctl.roads.road_inputs`.

    Returns
    -------
    te : numpy.ndarray
        The times (T substeps + 1,) [s].
    Rf : numpy.ndarray
        Heights (nr, te.size) [m].
    """
    from ...roads import Profile

    pm = design.model
    h = pm.dt / substeps
    te = t[0] + h * np.arange(t.size * substeps + 1)
    roads = list(pm.roads)
    if isinstance(road, Profile):
        kw = dict(road_kwargs)
        if pm.mode == "wheelbase" and "wheelbase" not in kw and "delay" not in kw:
            kw["delay"] = design.info["preview_time_s"]
        return te, _heights(roads, te, road, kw)
    ts = t[0] + pm.dt * np.arange(R.shape[1])
    return te, np.array([np.interp(te, ts, row) for row in R])


def channel_inputs(design, R: np.ndarray, T: int) -> tuple[np.ndarray, np.ndarray]:
    """Road channel inputs (n_ch, T) and the delay lines' initial state from wheel roads.

    Parameters
    ----------
    design : PreviewDesign
    R : numpy.ndarray
        Heights under every wheel (nr, >= T + N) [m].
    T : int
        Number of samples.
    """
    pm = design.model
    roads = list(pm.roads)
    channels, _wheel, _ = _height_map(pm)
    U = np.zeros((len(channels), T))
    x0 = []
    for j, (_name, r, L) in enumerate(channels):
        c = roads.index(r)
        if pm.mode == "lookahead":
            U[j] = R[c, L:L + T]
            x0.extend(R[c, :L])
        else:  # front road at its wheel; the line holds its last L heights (level road before)
            U[j] = R[c, :T]
            x0.extend([R[c, 0]] * L)
    return U, np.array(x0)


def simulate_closed_loop(design, loop: control.StateSpace, R, t) -> Response:
    """Run a discrete preview closed loop from rest on the road's initial level.

    Parameters
    ----------
    design : PreviewDesign
    loop : control.StateSpace
        ``design.closed_loop`` or ``design.close(plant)``.
    R : numpy.ndarray
        Heights under every wheel (nr, >= T + N) [m].
    t : numpy.ndarray
        Times [s].
    """
    T = t.size
    U, h0 = channel_inputs(design, R, T)
    n = loop.nstates - h0.size
    plant = design.plant
    # start at the static equilibrium of the initial road: x = -A⁻¹ B_r r0, ξ = x - Bd1 r0
    ridx = road_displacement_inputs(plant)
    A, B = np.asarray(plant.A, float), np.asarray(plant.B, float)
    r0 = R[:, 0]
    x_eq = -np.linalg.solve(A, B[:, ridx] @ r0)
    _, _, Bd1 = discretise(A, B[:, ridx], design.dt, "foh")
    xi0 = x_eq - Bd1 @ r0
    X0 = np.concatenate([xi0, h0]) if n == xi0.size else np.zeros(loop.nstates)
    res = control.forced_response(loop, T=t - t[0], U=U, X0=X0)
    return Response(t, np.asarray(res.outputs).reshape(loop.noutputs, T),
                    tuple(loop.output_labels), U, tuple(loop.input_labels), loop.name,
                    np.asarray(res.states)[:, -1])

