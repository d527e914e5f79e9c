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

import numpy as np
import scipy.linalg

from ..covariance import lyapunov_covariance
from ..signals import REAR_CORNERS, RIGHT_CORNERS, corner_of, is_velocity_road

__all__ = ["road_variances"]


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
    velocity = {is_velocity_road(nm) for nm in closed.inputs}
    if len(velocity) != 1:
        raise ValueError(f"mixed displacement and velocity road inputs {closed.inputs}")
    velocity = velocity.pop()
    rear = [k for k, nm in enumerate(closed.inputs) if corner_of(nm) in REAR_CORNERS]
    front = [k for k in range(len(closed.inputs)) if k not in rear]
    if rear and wheelbase is None:
        raise ValueError("the plant has rear wheels: give the wheelbase [m]")
    sign = np.array([right_sign if corner_of(nm) in RIGHT_CORNERS else 1.0
                     for nm in closed.inputs])
    a = 2 * np.pi * road_filter.n_c * speeds
    npf = 0 if prefilter is None else 1
    if prefilter is None:
        gain, wp, cp, dp = 1.0, np.zeros(N), np.zeros(N), 1.0
    else:
        gain, wp, cp, dp = prefilter
        wp, cp = (np.broadcast_to(np.asarray(x, float), (N,)) for x in (wp, cp))
    # the source signal (road height or velocity) on [z, p] and on the white noise w
    s_z = -a if velocity else np.ones(N)
    s_p = cp if velocity else np.zeros(N)
    s_w = np.full(N, float(dp)) if velocity else np.zeros(N)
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
