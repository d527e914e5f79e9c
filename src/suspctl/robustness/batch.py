"""Batched building blocks: sampled plants, closed loops, random road and norms.

They are sampled plants, one controller closed on all of them, the random road as a
shaping filter, and H-infinity norms of a whole batch.

Everything here works on stacked arrays (a leading sample axis) so one chunk of
samples costs a handful of vectorised linear-algebra calls, not a Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..covariance import ISO8608_CUT_ON
from ..errors import UnstableSystemError, unknown
from ..plants.batch import PlantBatch, plant_batch
from ..roads import ISO8608_CLASSES
from ..signals import (
    force_inputs_of,
    is_road_input,
)
from .randomroad import road_source

__all__ = [
    "sampled_plants",
    "close_batch",
    "RoadFilter",
    "Coherence",
    "COHERENCE_MODELS",
    "road_shaping",
    "hinf_norm_batch",
    "controller_arrays",
]


def controller_arrays(controller) -> tuple:
    """``(A, B, C, D, sensors, actuators)`` of a controller as plain arrays.

    Parameters
    ----------
    controller : control.StateSpace
        The controller; its input labels are the sensors, its output labels the
        actuator forces.
    """
    c = controller if isinstance(controller, control.StateSpace) else control.ss(controller)
    return (np.asarray(c.A, float).reshape(c.nstates, c.nstates),
            np.asarray(c.B, float).reshape(c.nstates, c.ninputs),
            np.asarray(c.C, float).reshape(c.noutputs, c.nstates),
            np.asarray(c.D, float).reshape(c.noutputs, c.ninputs),
            tuple(c.input_labels), tuple(c.output_labels))


def _add_state_outputs(b: PlantBatch, wanted) -> PlantBatch:
    """The batch with ``state_<s>`` (or bare state-name) outputs for missing sensors."""
    extra_C, names = [], []
    for s in wanted:
        if s in b.outputs:
            continue
        state = s.removeprefix("state_")
        if state not in b.states:
            raise unknown("sensor (output of the sampled plant)", s, b.outputs)
        row = np.zeros((len(b), 1, b.nstates))
        row[:, 0, b.states.index(state)] = 1.0
        extra_C.append(row)
        names.append(s)
    if not names:
        return b
    return PlantBatch(b.A, b.B, np.concatenate([b.C] + extra_C, axis=1),
                      np.concatenate([b.D, np.zeros((len(b), len(names), b.D.shape[2]))], axis=1),
                      b.states, b.inputs, b.outputs + tuple(names), b.name)


def sampled_plants(car, values, road: str, sensors=()) -> PlantBatch:
    """Open-loop plants of sample rows ``values`` (N, d) of an :class:`UncertainCar`.

    Parameters
    ----------
    car : UncertainCar
        The uncertain car.
    values : array_like
        Sample rows (N, d), one column per uncertain quantity (``car.names``).
    road : {"displacement", "velocity"}
        The plant form (that of the design).
    sensors : sequence of str
        Signals the controller reads; those that are states rather than outputs get
        state outputs.
    """
    fields = car.fields_of(values)
    N = np.atleast_2d(values).shape[0]
    if not fields:  # only speed / road class uncertain: the nominal plant N times
        one = plant_batch([car.params], road)
        b = PlantBatch(*(np.repeat(x, N, axis=0) for x in (one.A, one.B, one.C, one.D)),
                       one.states, one.inputs, one.outputs, one.name)
    else:
        b = plant_batch(car.params, road, fields)
    return _add_state_outputs(b, sensors)


def close_batch(plants: PlantBatch, Ac, Bc, Cc, Dc, sensors, actuators) -> PlantBatch:
    """One controller closed on N plants (exact, algebraic loops solved).

    ``Dc`` may also be (N, m, p): a static gain scheduled per plant (e.g. a
    load-scheduled H-infinity gain evaluated at each sample's sprung mass).

    Returns a batch with the plants' road inputs, outputs = plant outputs + actuator
    forces, states = plant states + controller states (as
    :func:`suspctl.closedloop.close_loop`).

    Parameters
    ----------
    plants : PlantBatch
        The N open-loop plants.
    Ac, Bc, Cc : numpy.ndarray
        Controller state matrices (q, q), (q, p), (m, q).
    Dc : numpy.ndarray
        Controller feedthrough (m, p), or (N, m, p) scheduled per plant.
    sensors : sequence of str
        The p plant outputs the controller reads.
    actuators : sequence of str
        The m plant force inputs it drives.
    """
    for s in sensors:
        if s not in plants.outputs:
            raise unknown("sensor (output of the sampled plant)", s, plants.outputs)
    for a in actuators:
        if a not in plants.inputs:
            forces = force_inputs_of(plants.inputs)
            raise unknown("actuator (force input of the sampled plant)", a, forces)
    A, B, C, D = plants.A, plants.B, plants.C, plants.D
    N, n = A.shape[:2]
    q = Ac.shape[0]
    roads = [i for i, nm in enumerate(plants.inputs) if is_road_input(nm)]
    ia = [plants.inputs.index(a) for a in actuators]
    iy = [plants.outputs.index(s) for s in sensors]
    Bw, Bu = B[:, :, roads], B[:, :, ia]
    Cs, Dsw, Dsu = C[:, iy], D[:, iy][:, :, roads], D[:, iy][:, :, ia]
    Dcb = Dc if Dc.ndim == 3 else Dc[None]  # (N, m, p): a gain scheduled per plant
    M = np.eye(len(ia))[None] - Dcb @ Dsu
    Mi = np.linalg.inv(M)
    Ku_x = Mi @ (Dcb @ Cs)
    Ku_c = Mi @ Cc[None]
    Ku_w = Mi @ (Dcb @ Dsw)
    ys_x = Cs + Dsu @ Ku_x
    ys_c = Dsu @ Ku_c
    ys_w = Dsw + Dsu @ Ku_w
    Acl = np.zeros((N, n + q, n + q))
    Acl[:, :n, :n] = A + Bu @ Ku_x
    Acl[:, :n, n:] = Bu @ Ku_c
    Acl[:, n:, :n] = Bc[None] @ ys_x
    Acl[:, n:, n:] = Ac[None] + Bc[None] @ ys_c
    Bcl = np.concatenate([Bw + Bu @ Ku_w, Bc[None] @ ys_w], axis=1)
    Du = D[:, :, ia]
    Ccl = np.concatenate([np.concatenate([C + Du @ Ku_x, Du @ Ku_c], axis=2),
                          np.concatenate([Ku_x, Ku_c], axis=2)], axis=1)
    Dcl = np.concatenate([D[:, :, roads] + Du @ Ku_w, Ku_w], axis=1)
    return PlantBatch(Acl, Bcl, Ccl, Dcl,
                      states=plants.states + tuple(f"ctrl_{k}" for k in range(q)),
                      inputs=tuple(plants.inputs[i] for i in roads),
                      outputs=plants.outputs + tuple(actuators), name=f"{plants.name}_closed")


class RoadFilter:
    """The ISO 8608 road (waviness 2) as white noise through a first-order filter.

    Road height under the front wheel: ``z' = -a z + w`` with ``a = 2π n_c v`` and
    ``w`` white of two-sided intensity ``q = 2π² Gd(n0) n0² v`` (the road-velocity
    intensity of :func:`suspctl.covariance.iso8608_velocity_intensity`), so the height PSD is
    ``Gd(n0) n0² / (n² + n_c²)``: ISO 8608's ``Gd(n0) (n/n0)^-2`` above the cut-on
    ``n_c`` (default 0.011 cycles/m, the standard's lower band edge and that of
    :class:`suspctl.roads.ISO8608`), finite below it: the same road as
    :func:`suspctl.covariance.iso8608_rms` (one definition, ``ISO8608_CUT_ON``).  The road velocity is
    ``z' = -a z + w``.  Rear wheels (``road_rear``) see the front road ``L / v`` later:
    exactly (:func:`suspctl.robustness.randomroad.road_variances`, the default), or,
    given ``pade_order``, through a Padé approximant of that order (all-pass: exact
    magnitude, but a phase that is wrong once ``ω L / v`` is large: order 4 put the
    half car's heave RMS 6 % low at 10 m/s, 25 % low under LQR).

    Parameters
    ----------
    n_c : float
        Cut-on spatial frequency [cycles/m].
    n0 : float
        Reference spatial frequency of ISO 8608's Gd(n0) [cycles/m].
    pade_order : int or None
        None (default): the rear-wheel delay exact; an int: the order of a Padé
        approximant of it (kept to compare with).
    """

    def __init__(self, n_c: float = ISO8608_CUT_ON, n0: float = 0.1,
                 pade_order: int | None = None):
        if not (np.isfinite(n_c) and n_c > 0):
            raise ValueError(f"n_c = {n_c!r}: the road filter's cut-on must be > 0 [cycles/m]")
        if pade_order is not None and int(pade_order) < 1:
            raise ValueError(f"pade_order = {pade_order!r}: must be a positive order, or None "
                             "for the exact delay")
        self.n_c, self.n0 = float(n_c), float(n0)
        self.pade_order = None if pade_order is None else int(pade_order)

    def intensity(self, road_class: str, speed) -> np.ndarray:
        """Two-sided intensity of w [m²/s] at ``speed`` [m/s].

        Parameters
        ----------
        road_class : str
            ISO 8608 road class, ``"A"`` to ``"H"``.
        speed : float or array_like
            Forward speed [m/s].
        """
        if road_class not in ISO8608_CLASSES:
            raise unknown("ISO 8608 road class", road_class, ISO8608_CLASSES)
        return 2.0 * np.pi**2 * ISO8608_CLASSES[road_class] * self.n0**2 * np.asarray(speed)


@dataclass(frozen=True)
class Coherence:
    """How the random roads of the left and right tracks are related.

    The two tracks are built from two independent parts: a common part ``c`` and a
    difference ``d``, left = ``c + d``, right = ``c - d``, with spectral densities
    ``S (1 + γ(n)) / 2`` and ``S (1 - γ(n)) / 2`` so that each track has the ISO 8608
    density ``S(n)`` and the two have the (real) coherence ``γ(n)``.  Named models:

    * ``"identical"`` -- one track under both sides, ``γ = 1`` (no roll input);
    * ``"independent"`` -- uncorrelated tracks, ``γ = 0``;
    * ``"rational"`` -- ``γ(n) = 1 / (1 + (n / n_half)²)``: full coherence on long
      waves, none on short ones, one half at ``n_half`` [cycles/m] (a rational
      coherence model, first-order so the RMS stays a Lyapunov equation; ``n_half``
      is the user's stated value, e.g. from measured profiles of their roads).

    On a car without left and right wheels every model gives the same RMS.

    Attributes
    ----------
    model : {"identical", "independent", "rational"}
        The coherence model.
    n_half : float
        Spatial frequency of coherence 1/2 of the ``"rational"`` model [cycles/m].
    """

    model: str = "identical"
    n_half: float = 0.1

    def __post_init__(self):
        if self.model not in COHERENCE_MODELS:
            raise unknown("coherence model", self.model, COHERENCE_MODELS)
        if not (np.isfinite(self.n_half) and self.n_half > 0):
            raise ValueError(f"Coherence.n_half = {self.n_half!r}: must be > 0 [cycles/m]")

    def parts(self, speeds) -> list:
        """The independent parts of the two-track road at ``speeds`` [m/s]:
        ``[(prefilter, right_sign), ...]``, ``prefilter`` None (unit gain) or
        ``(gain, omega, c, d)`` of ``gain (d + c / (s + omega))`` per sample.

        Parameters
        ----------
        speeds : array_like
            Forward speed of each sample [m/s].
        """
        v = np.asarray(speeds, float)
        r = 1 / np.sqrt(2.0)
        if self.model == "identical":
            return [(None, 1.0)]
        if self.model == "independent":
            one = (r, np.ones_like(v), np.zeros_like(v), 1.0)
            return [(one, 1.0), (one, -1.0)]
        wb = 2 * np.pi * self.n_half * v
        common = (r, wb, (np.sqrt(2.0) - 1) * wb, 1.0)  # (s + √2 ωb) / (√2 (s + ωb))
        diff = (r, wb, -wb, 1.0)  # s / (√2 (s + ωb))
        return [(common, 1.0), (diff, -1.0)]


#: Names of the left/right coherence models (:class:`Coherence`).
COHERENCE_MODELS = ("identical", "independent", "rational")


def road_shaping(closed: PlantBatch, speeds, scale, wheelbase: float | None,
                 road_filter: RoadFilter, outputs, right_sign: float = 1.0,
                 prefilter=None) -> tuple:
    """Closed loops driven by the road filter's white noise (for Lyapunov and norms).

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
        The road's shaping filter.
    outputs : list of str
        Closed-loop outputs kept (rows of C).
    right_sign : float
        Sign of the road under the right wheels (``-1``: the difference part of a
        two-track road, :class:`Coherence`).
    prefilter : tuple or None
        ``(gain, omega, c, d)``: the noise first passes ``gain (d + c / (s + omega))``
        (per-sample arrays ``omega``, ``c`` [1/s]); None: no prefilter.

    Returns
    -------
    (A, B, C) : arrays (N, n', n'), (N, n', 1), (N, p, n')
        Augmented state [closed-loop states, road height, prefilter, Padé states]; the
        outputs have no feedthrough of the noise (checked).
    """
    N, n = len(closed), closed.nstates
    speeds = np.asarray(speeds, float)
    src = road_source(closed, speeds, road_filter, right_sign, prefilter)
    front, rear, sign, a = src.front, src.rear, src.sign, src.a
    npf, gain, wp, cp, dp = src.npf, src.gain, src.wp, src.cp, src.dp
    s_z, s_p, s_w = src.s_z, src.s_p, src.s_w
    nd = road_filter.pade_order if rear else 0
    iz, ip = n, n + 1
    na = n + 1 + npf + nd
    A = np.zeros((N, na, na))
    Bn = np.zeros((N, na, 1))
    A[:, :n, :n] = closed.A
    A[:, iz, iz] = -a
    if npf:
        A[:, iz, ip] = cp
        A[:, ip, ip] = -wp
        Bn[:, ip, 0] = 1.0
    Bn[:, iz, 0] = dp

    def drive(Bk, rows_z, rows_p, rows_w):
        A[:, :n, iz] += Bk * rows_z[:, None]
        if npf:
            A[:, :n, ip] += Bk * rows_p[:, None]
        Bn[:, :n, 0] += Bk * rows_w[:, None]

    Bf = (closed.B[:, :, front] * sign[front]).sum(axis=2)  # (N, n)
    Df = (closed.D[:, :, front] * sign[front]).sum(axis=2)  # (N, p)
    drive(Bf, s_z, s_p, s_w)
    idx = [closed.output_index(o) for o in outputs]
    C = np.zeros((N, len(idx), na))
    C[:, :, :n] = closed.C[:, idx]
    C[:, :, iz] += Df[:, idx] * s_z[:, None]
    if npf:
        C[:, :, ip] += Df[:, idx] * s_p[:, None]
    Dn = Df[:, idx] * s_w[:, None]
    if rear:
        if wheelbase is None:
            raise ValueError("the plant has rear wheels: give the wheelbase [m]")
        num, den = control.pade(1.0, nd)
        d1 = control.ss(control.tf(num, den))
        Ap, Bp, Cp, Dp = (np.asarray(x, float) for x in (d1.A, d1.B, d1.C, d1.D))
        tau = float(wheelbase) / speeds  # Padé of delay tau: (A/tau, B/tau, C, D)
        Br = (closed.B[:, :, rear] * sign[rear]).sum(axis=2)
        Dr = (closed.D[:, :, rear] * sign[rear]).sum(axis=2)
        P = slice(n + 1 + npf, na)
        bp = Bp[:, 0][None] / tau[:, None]  # (N, nd)
        A[:, P, P] = Ap[None] / tau[:, None, None]
        A[:, P, iz] = bp * s_z[:, None]
        if npf:
            A[:, P, ip] = bp * s_p[:, None]
        Bn[:, P, 0] = bp * s_w[:, None]
        # rear input r = Cp xp + Dp s
        A[:, :n, P] += Br[:, :, None] * Cp[0][None, None, :]
        drive(Br * Dp[0, 0], s_z, s_p, s_w)
        C[:, :, P] += Dr[:, idx, None] * Cp[0][None, None, :]
        C[:, :, iz] += Dr[:, idx] * Dp[0, 0] * s_z[:, None]
        if npf:
            C[:, :, ip] += Dr[:, idx] * Dp[0, 0] * s_p[:, None]
        Dn = Dn + Dr[:, idx] * Dp[0, 0] * s_w[:, None]
    if np.any(np.abs(Dn) > 0):
        bad = [outputs[k] for k in np.flatnonzero(np.abs(Dn).max(axis=0) > 0)]
        raise ValueError(f"outputs {bad} feed the road's white noise straight through "
                         "(infinite variance)")
    Bn *= (gain * np.asarray(scale, float)).reshape(N, 1, 1)
    return A, Bn, C


#: Largest eigenvector condition number for which σ_max is evaluated in modal form
#: (its round-off grows with it: 1e8 keeps it near 1e-8 relative, far inside rtol).
MODAL_COND_MAX = 1e8


def _largest_singular_value(G):
    """σ_max of a batch of small complex matrices (..., p, m), from the smaller Gram
    matrix: a column norm (one input or output), the 2×2 closed form, else eigvalsh."""
    p, m = G.shape[-2:]
    if m > p:
        G, m = np.swapaxes(G, -1, -2).conj(), p
    if m == 1:
        return np.sqrt((G[..., 0].real ** 2 + G[..., 0].imag ** 2).sum(-1))
    H = np.swapaxes(G, -1, -2).conj() @ G
    if m == 2:
        a, d, b = H[..., 0, 0].real, H[..., 1, 1].real, H[..., 0, 1]
        return np.sqrt((a + d) / 2 + np.hypot((a - d) / 2, np.abs(b)))
    return np.sqrt(np.maximum(np.linalg.eigvalsh(H)[..., -1], 0.0))


def _frequency_response(A, B, C, D):
    """``sigma(w)``: σ_max of G(jw) for the batch at frequencies w (N, F) [rad/s].

    Each system is put in modal form once (``A = V Λ V⁻¹``), so that every frequency
    costs a diagonal, not an n×n solve; a system whose eigenvectors are
    ill-conditioned (cond > :data:`MODAL_COND_MAX`) is evaluated by the solve."""
    n = A.shape[1]
    lam, V = np.linalg.eig(A)
    cond = np.linalg.cond(V)
    modal = np.isfinite(cond) & (cond <= MODAL_COND_MAX)
    idx = np.flatnonzero(modal)
    rest = np.flatnonzero(~modal)
    CV = C[idx].astype(complex) @ V[idx]
    ViB = np.linalg.solve(V[idx], B[idx].astype(complex))
    Dc = D.astype(complex)

    def sigma(w):
        out = np.empty(w.shape)
        if idx.size:
            r = 1.0 / (1j * w[idx, :, None] - lam[idx, None, :])  # (N', F, n)
            G = (CV[:, None] * r[:, :, None, :]) @ ViB[:, None] + Dc[idx, None]
            out[idx] = _largest_singular_value(G)
        if rest.size:
            M = 1j * w[rest, :, None, None] * np.eye(n) - A[rest, None]
            X = np.linalg.solve(M, np.broadcast_to(B[rest, None], (rest.size, w.shape[1])
                                                   + B.shape[1:]).astype(complex))
            out[rest] = _largest_singular_value(C[rest, None] @ X + Dc[rest, None])
        return out

    return sigma, lam


def hinf_norm_batch(A, B, C, D, rtol: float = 1e-6, grid: int = 60) -> tuple:
    """H-infinity norms of N stable systems, certified.

    A frequency grid (log-spaced, plus each system's pole magnitudes) brackets the
    peak, a batched golden-section search in log-frequency refines it (each system in
    modal form, so a frequency costs no solve), and the
    Hamiltonian test certifies the result: at ``γ (1 + 10 rtol)`` no imaginary-axis
    eigenvalue may remain.  Systems that fail the certificate (a second, missed peak)
    are recomputed by :func:`suspctl.analysis.norms.hinf_norm` one by one.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        State-space matrices of the N systems, (N, n, n), (N, n, m), (N, p, n),
        (N, p, m).
    rtol : float
        Relative tolerance of the search.  The norm returned is an achieved σ_max
        (never above the true norm) and, by the certificate, at most ``10 rtol`` below
        it: a second peak within that band of the one found passes (a random 8-state
        system of the tests: 7.6e-6 below).
    grid : int
        Number of log-spaced frequencies of the initial bracket.


    Returns
    -------
    (norm, omega, n_fallback) : ndarray (N,), ndarray (N,), int
        Norms, peak frequencies [rad/s] and how many needed the fallback.
    """
    from ..analysis.norms import hinf_norm

    A, B, C, D = (np.asarray(x, float) for x in (A, B, C, D))
    N = A.shape[0]
    sigma, lam = _frequency_response(A, B, C, D)
    if np.any(lam.real.max(axis=1) >= 0):
        raise UnstableSystemError("H-infinity norm of an unstable system is infinite")
    base = np.logspace(-2, 4, grid)
    w = np.concatenate([np.broadcast_to(base, (N, grid)), np.abs(lam), np.abs(lam.imag)],
                       axis=1)
    w = np.maximum(w, 1e-3)
    sv = sigma(w)
    k = np.argmax(sv, axis=1)
    w0 = w[np.arange(N), k]
    lo, hi = np.log(w0 / 1.3), np.log(w0 * 1.3)
    g = (np.sqrt(5) - 1) / 2
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1 = sigma(np.exp(x1)[:, None])[:, 0]
    f2 = sigma(np.exp(x2)[:, None])[:, 0]
    for _ in range(40):
        left = f1 > f2
        hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
        x1, x2 = (np.where(left, hi - g * (hi - lo), x2), np.where(left, x1, lo + g * (hi - lo)))
        new = sigma(np.exp(np.where(left, x1, x2))[:, None])[:, 0]
        f1, f2 = np.where(left, new, f2), np.where(left, f1, new)
    fpk = np.maximum.reduce([f1, f2, sv.max(axis=1)])
    wpk = np.where(f1 >= f2, np.exp(x1), np.exp(x2))
    wpk = np.where(sv.max(axis=1) >= np.maximum(f1, f2), w0, wpk)
    norm = fpk
    # certificate: Hamiltonian at gamma*(1+10 rtol) has no imaginary-axis eigenvalue
    gam = norm * (1 + 10 * rtol)
    p, m = D.shape[1:]
    Dt = np.swapaxes(D, 1, 2)
    R = Dt @ D - gam[:, None, None] ** 2 * np.eye(m)
    S = D @ Dt - gam[:, None, None] ** 2 * np.eye(p)
    Ri, Si = np.linalg.inv(R), np.linalg.inv(S)
    Bt, Ct = np.swapaxes(B, 1, 2), np.swapaxes(C, 1, 2)
    H = np.concatenate([
        np.concatenate([A - B @ Ri @ Dt @ C, -gam[:, None, None] * B @ Ri @ Bt], axis=2),
        np.concatenate([gam[:, None, None] * Ct @ Si @ C,
                        -np.swapaxes(A, 1, 2) + Ct @ D @ Ri @ Bt], axis=2)], axis=1)
    ev = np.linalg.eigvals(H)
    scale = np.maximum(1.0, np.abs(ev).max(axis=1))
    bad = np.flatnonzero((np.abs(ev.real) < 1e-8 * scale[:, None]).any(axis=1))
    for i in bad:
        sys = control.ss(A[i], B[i], C[i], D[i])
        norm[i], wpk[i] = hinf_norm(sys, rtol=rtol)
    return norm, wpk, int(bad.size)
