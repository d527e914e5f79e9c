"""Output variances on the random road with the rear wheels' delay exact.

The rear wheels of a car meet the front road ``τ = wheelbase / speed`` later.  A
rational model of that delay (a Padé approximant) is accurate only while ``ω τ`` stays
small over the band where the car responds: at 10 m/s the pitch-plane half car's heave
RMS was off by -6.3 % with order 4, and by -25 % for LQR, and raising the order does
not converge monotonically.  :func:`road_variances` needs no approximation.  The car is
linear, so its output is ``y(t) = y_f(t) + y_r(t - τ)``: ``y_f`` its response to the
road under the front wheels, ``y_r`` its response to the *same, undelayed* road under
the rear wheels.  Both are states of one stationary system ``X' = F X + G w`` (the road
filter, one copy of the closed loop per axle, one copy of an optional weighting filter
per copy), with ``y_f = E_f X`` and ``y_r = E_r X``, so

    var y = E_f P E_f' + E_r P E_r' + 2 E_f expm(F τ) P E_r',

with ``P`` the stationary covariance (``F P + P F' + G G' = 0``): the cross-covariance
of a stationary linear system at lag ``τ`` is ``expm(F τ) P``.  Exact at every speed,
batched over the samples.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from ..covariance import lyapunov_covariance
from ..signals import REAR_CORNERS, RIGHT_CORNERS, corner_of, is_velocity_road

__all__ = ["road_variances", "road_source", "RoadSource"]


class RoadSource(NamedTuple):
    """How the road filter's noise reaches a batch of closed loops (:func:`road_source`).

    Attributes
    ----------
    velocity : bool
        The road inputs are vertical velocities (``road_vel[_c]``), not heights.
    front, rear : list of int
        Road-input columns of the front (or only) and the rear wheels.
    sign : numpy.ndarray
        Sign of each road input (``right_sign`` under the right wheels, else 1).
    a : numpy.ndarray
        The road filter's pole ``2π n_c v`` of each sample [1/s].
    npf : int
        1 with a prefilter state, else 0.
    gain, wp, cp, dp
        Prefilter ``gain (dp + cp / (s + wp))`` (``wp``, ``cp`` per sample [1/s]).
    s_z, s_p, s_w : numpy.ndarray
        The source signal (height or velocity) as coefficients of the road-filter
        state, the prefilter state and the white noise, per sample.
    """

    velocity: bool
    front: list
    rear: list
    sign: np.ndarray
    a: np.ndarray
    npf: int
    gain: object
    wp: np.ndarray
    cp: np.ndarray
    dp: object
    s_z: np.ndarray
    s_p: np.ndarray
    s_w: np.ndarray


def road_source(closed, speeds, road_filter, right_sign: float = 1.0,
                prefilter=None) -> RoadSource:
    """The road inputs of ``closed`` and the terms by which the road filter drives them.

    Parameters
    ----------
    closed : PlantBatch
        Closed loops with road inputs ``road[_c]`` or ``road_vel[_c]``.
    speeds : ndarray (N,)
        Forward speed of each sample [m/s].
    road_filter : RoadFilter
        The road's shaping filter (its cut-on ``n_c``) [cycles/m].
    right_sign : float
        Sign of the road under the right wheels.
    prefilter : tuple or None
        ``(gain, omega, c, d)`` of ``gain (d + c / (s + omega))``; None: none.

    Returns
    -------
    RoadSource

    Raises
    ------
    ValueError
        Mixed displacement and velocity road inputs.
    """
    N = len(closed)
    speeds = np.asarray(speeds, float)
    velocity = {is_velocity_road(nm) for nm in closed.inputs}
    if len(velocity) != 1:
        raise ValueError(f"mixed displacement and velocity road inputs {closed.inputs}")
    velocity = velocity.pop()
    rear = [k for k, nm in enumerate(closed.inputs) if corner_of(nm) in REAR_CORNERS]
    front = [k for k in range(len(closed.inputs)) if k not in rear]
    sign = np.array([right_sign if corner_of(nm) in RIGHT_CORNERS else 1.0
                     for nm in closed.inputs])
    a = 2 * np.pi * road_filter.n_c * speeds
    if prefilter is None:
        gain, wp, cp, dp = 1.0, np.zeros(N), np.zeros(N), 1.0
    else:
        gain, wp, cp, dp = prefilter
        wp, cp = (np.broadcast_to(np.asarray(x, float), (N,)) for x in (wp, cp))
    # noise into the road filter: w_eff = cp p + dp w (p' = -wp p + w); the source
    # signal (road height or velocity) on [z, p] and on the white noise w
    s_z = -a if velocity else np.ones(N)
    s_p = cp if velocity else np.zeros(N)
    s_w = np.full(N, float(dp)) if velocity else np.zeros(N)
    return RoadSource(velocity, front, rear, sign, a, 0 if prefilter is None else 1, gain,
                      wp, cp, dp, s_z, s_p, s_w)


def road_variances(closed, speeds, scale, wheelbase: float | None, road_filter, outputs,
                   right_sign: float = 1.0, prefilter=None, weighting=None) -> tuple:
    """Stationary variances of ``outputs`` of N closed loops on the random road, the
    rear wheels' delay ``wheelbase / speed`` exact.

    Parameters
    ----------
    closed : PlantBatch
        Closed loops with road inputs ``road[_c]`` or ``road_vel[_c]``; front and rear
        on the same track (the rear delayed).
    speeds : ndarray (N,)
        Forward speed of each sample [m/s].
    scale : ndarray (N,)
        Multiplies the noise input (``sqrt(intensity)`` for unit-intensity noise).
    wheelbase : float or None
        Front-to-rear distance [m] when there are rear road inputs.
    road_filter : RoadFilter
        The road's shaping filter (its cut-on ``n_c``) [cycles/m].
    outputs : list of str
        Closed-loop outputs whose variances are returned.
    right_sign : float
        Sign of the road under the right wheels (``-1``: the difference part of a
        two-track road, :class:`~suspctl.robustness.batch.Coherence`).
    prefilter : tuple or None
        ``(gain, omega, c, d)``: the noise first passes ``gain (d + c / (s + omega))``
        (per-sample arrays ``omega``, ``c`` [1/s]); None: no prefilter.
    weighting : tuple or None
        ``(Aw, Bw, Cw, Dw)`` of a single-input filter applied to ``outputs[0]`` (the
        ISO 2631-1 Wk weighting of the heave acceleration); None: no weighted output.

    Returns
    -------
    (var, var_weighted) : ndarray (N, p), ndarray (N,) or None
        Variances of ``outputs`` in their units squared, and of the weighted
        ``outputs[0]``.

    Raises
    ------
    ValueError
        Mixed displacement and velocity road inputs, rear wheels without a wheelbase,
        or an output that feeds the white noise straight through (infinite variance).
    """
    N, n = len(closed), closed.nstates
    speeds = np.asarray(speeds, float)
    src = road_source(closed, speeds, road_filter, right_sign, prefilter)
    front, rear, sign, a = src.front, src.rear, src.sign, src.a
    npf, gain, wp, cp, dp = src.npf, src.gain, src.wp, src.cp, src.dp
    s_z, s_p, s_w = src.s_z, src.s_p, src.s_w
    if rear and wheelbase is None:
        raise ValueError("the plant has rear wheels: give the wheelbase [m]")
    groups = [front] + ([rear] if rear else [])
    nw = 0 if weighting is None else np.asarray(weighting[0]).shape[0]
    ns = 1 + npf
    size = ns + len(groups) * (n + nw)
    F = np.zeros((N, size, size))
    G = np.zeros((N, size, 1))
    F[:, 0, 0] = -a
    G[:, 0, 0] = dp
    if npf:
        F[:, 0, 1] = cp
        F[:, 1, 1] = -wp
        G[:, 1, 0] = 1.0
    idx = [closed.output_index(o) for o in outputs]
    E, Ew = [], []
    for g, cols in enumerate(groups):
        x = slice(ns + g * (n + nw), ns + g * (n + nw) + n)
        Bk = (closed.B[:, :, cols] * sign[cols]).sum(axis=2)  # (N, n)
        Dk = (closed.D[:, :, cols] * sign[cols]).sum(axis=2)[:, idx]  # (N, p)
        if np.any(np.abs(Dk * s_w[:, None]) > 0):
            bad = [outputs[k] for k in np.flatnonzero(np.abs(Dk * s_w[:, None]).max(axis=0))]
            raise ValueError(f"outputs {bad} feed the road's white noise straight through "
                             "(infinite variance)")
        F[:, x, x] = closed.A
        F[:, x, 0] = Bk * s_z[:, None]
        if npf:
            F[:, x, 1] = Bk * s_p[:, None]
        G[:, x, 0] = Bk * s_w[:, None]
        Ek = np.zeros((N, len(idx), size))
        Ek[:, :, x] = closed.C[:, idx]
        Ek[:, :, 0] = Dk * s_z[:, None]
        if npf:
            Ek[:, :, 1] = Dk * s_p[:, None]
        E.append(Ek)
        if nw:
            Aw, Bw, Cw, Dw = (np.asarray(m, float) for m in weighting)
            wsl = slice(x.stop, x.stop + nw)
            F[:, wsl, wsl] = Aw
            F[:, wsl, :] += Bw[None, :, 0:1] * Ek[:, 0:1, :]  # driven by outputs[0]
            e = np.zeros((N, 1, size))
            e[:, 0, wsl] = Cw[0]
            Ew.append(e + Dw[0, 0] * Ek[:, 0:1, :])
    G *= (gain * np.asarray(scale, float)).reshape(N, 1, 1)
    P = lyapunov_covariance(F, G, np.eye(1))
    if rear:
        tau = float(wheelbase) / speeds
        lagged = scipy.linalg.expm(F * tau[:, None, None]) @ P  # E[X(t) X(t - τ)']

    def var_of(rows):
        out = np.einsum("npi,nij,npj->np", rows[0], P, rows[0])
        if rear:
            out = out + np.einsum("npi,nij,npj->np", rows[1], P, rows[1]) \
                + 2 * np.einsum("npi,nij,npj->np", rows[0], lagged, rows[1])
        return out

    return var_of(E), (var_of(Ew)[:, 0] if nw else None)
