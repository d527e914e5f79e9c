"""Independent checks of H-infinity designs and bounds they cannot beat.

* :func:`riccati_gamma`, :func:`riccati_gamma_output`: the optimal state- and
  output-feedback γ by bisection on the H-infinity Riccati equations (no LMI solver);
* :func:`hinfsyn_check`: SLICOT's synthesis (slycot) on the full-information problem;
* :func:`worst_case_peaks`: the exact worst-case peak of a constrained signal from the
  closed-loop Gramian (energy-to-peak);
* :func:`invariant_point_bound`: the quarter car's invariant point, the γ no force
  between the masses can beat on road velocity -> body acceleration.
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg

from ...analysis.norms import hinf_norm
from ...docstrings import fill_doc
from ...errors import MissingDependencyError, SolverError
from .generalised import GeneralisedPlant
from .weights import weight_gain

__all__ = [
    "riccati_gamma",
    "riccati_gamma_output",
    "hinfsyn_check",
    "worst_case_peaks",
    "invariant_point_bound",
]


def worst_case_peaks(gp: GeneralisedPlant, K: np.ndarray, rows) -> dict:
    """Exact worst-case peak of each constrained signal of the loop ``u = K x``.

    For disturbances of energy ``||w||₂² <= E`` the largest ``|s(t)|`` of
    ``s = (c + d K) x`` is ``sqrt(E · (c + d K) W (c + d K)')`` with ``W`` the
    controllability Gramian of the closed loop (``A_cl W + W A_cl' + B1 B1' = 0``).

    Parameters
    ----------
    gp : GeneralisedPlant
        The (reduced) generalised plant the gain acts on.
    K : ndarray
        State-feedback gain on ``gp``'s states [N per state unit].
    rows : list of tuple
        The unscaled ``(r, q, _, name, constraint)`` of
        :func:`~suspctl.design.hinf.lmi.peak_constraint_rows` (``t``, ``su`` ones),
        normalised by ``sqrt(E) / limit``.

    Returns
    -------
    dict
        ``{signal: {"limit", "worst_case", "energy"}}``: the limit and the worst-case
        peak in the signal's SI unit, and the energy bound ``E``.
    """
    if not rows:
        return {}
    Acl = gp.A + gp.B2 @ K
    W = scipy.linalg.solve_continuous_lyapunov(Acl, -gp.B1 @ gp.B1.T)
    out = {}
    for r, q, _, name, con in rows:
        k = np.sqrt(con.energy) / con.limit
        c = (r + q @ K) / k
        out[name] = {"limit": float(con.limit),
                     "worst_case": float(np.sqrt(con.energy * max(c @ W @ c, 0.0))),
                     "energy": float(con.energy)}
    return out


def _stabilising_care(A, B, Qm, R, S):
    """Stabilising solution ``X >= 0`` of ``A'X + XA + Qm - (XB + S) R⁻¹ (B'X + S') = 0``
    (``R`` may be indefinite), or ``None`` when there is none."""
    try:
        X = scipy.linalg.solve_continuous_are(A, B, Qm, R, s=S)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(X)):
        return None
    X = 0.5 * (X + X.T)
    # below the optimum scipy may return a matrix that does not solve the equation
    res = A.T @ X + X @ A - (X @ B + S) @ np.linalg.solve(R, B.T @ X + S.T) + Qm
    if np.abs(res).max() > 1e-8 * max(1.0, np.abs(X).max(), np.abs(Qm).max()):
        return None
    if np.linalg.eigvalsh(X).min() < -1e-8 * max(1.0, np.abs(X).max()):
        return None
    F = np.linalg.solve(R, B.T @ X + S.T)
    if np.linalg.eigvals(A - B @ F).real.max() >= 0:
        return None
    return X


def _bisect(feasible, rtol, upper, what):
    hi = upper or 1.0
    while not feasible(hi):
        hi *= 2.0
        if hi > 1e12:
            raise SolverError(f"{what} found no feasible gamma below 1e12")
    lo = 0.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi


# What the two Riccati bisections share: the search and what it returns.
_bisection = fill_doc(bisection="""
    rtol : float
        Relative width at which the bisection stops.
    upper : float, optional
        A first guess of a feasible γ (default 1, doubled until feasible).

    Returns
    -------
    float
        The smallest feasible γ found (within ``rtol`` above the optimum).
    """)

@_bisection
def riccati_gamma(gp: GeneralisedPlant, rtol: float = 1e-6, upper: float | None = None) -> float:
    """Optimal state-feedback γ by bisection on the H-infinity Riccati equation
    (needs ``D11 = 0`` and ``D12' D12 > 0``).

    For γ above the optimum,
    ``A'X + XA + C1'C1 - (XB2 + C1'D12) R⁻¹ (B2'X + D12'C1) + γ⁻² X B1 B1' X = 0``
    has a stabilising solution ``X >= 0`` (:func:`scipy.linalg.solve_continuous_are`
    with the indefinite weight ``diag(D12'D12, -γ² I)``).  The same γ is the
    full-information optimum, so it is a lower bound for any output feedback.

    Parameters
    ----------
    gp : GeneralisedPlant
        State-feedback problem.
    {bisection}

    Raises
    ------
    ValueError
        ``D11 != 0`` or ``D12' D12`` is singular.
    SolverError
        No feasible γ below 1e12.
    """
    if np.any(np.abs(gp.D11) > 0):
        raise ValueError("riccati_gamma needs D11 = 0 (no direct disturbance feedthrough)")
    R1 = gp.D12.T @ gp.D12
    if np.linalg.eigvalsh(R1).min() <= 0:
        raise ValueError("riccati_gamma needs D12'D12 > 0 (a penalty on every force)")
    A, B1, B2, C1 = gp.A, gp.B1, gp.B2, gp.C1
    B = np.hstack([B2, B1])
    S = np.hstack([C1.T @ gp.D12, np.zeros((A.shape[0], B1.shape[1]))])
    Qm = C1.T @ C1

    def feasible(gamma):
        R = scipy.linalg.block_diag(R1, -gamma**2 * np.eye(B1.shape[1]))
        X = _stabilising_care(A, B, Qm, R, S)
        if X is None:
            return False
        K = -np.linalg.solve(R1, B2.T @ X + gp.D12.T @ C1)
        return np.linalg.eigvals(A + B2 @ K).real.max() < 0

    return _bisect(feasible, rtol, upper, "Riccati bisection")


@_bisection
def riccati_gamma_output(gp: GeneralisedPlant, rtol: float = 1e-6,
                         upper: float | None = None) -> float:
    """Optimal output-feedback γ by bisection on the two H-infinity Riccati
    equations (Doyle, Glover, Khargonekar & Francis 1989; needs ``D11 = 0``,
    ``D12' D12 > 0``, ``D21 D21' > 0``).

    γ is achievable exactly when the control Riccati equation (as in
    :func:`riccati_gamma`) and its dual, the filter equation
    ``AY + YA' + B1B1' - (YC' + S) R⁻¹ (CY + S') = 0`` with ``C = [C2; C1]``,
    ``R = diag(D21 D21', -γ² I)``, ``S = [B1 D21', 0]``, have stabilising solutions
    ``X, Y >= 0`` with spectral radius ``ρ(XY) < γ²``.  Independent of any LMI solver.

    Parameters
    ----------
    gp : GeneralisedPlant
        Output-feedback problem (``C2``, ``D21`` given).
    {bisection}

    Raises
    ------
    ValueError
        Not an output-feedback problem, ``D11 != 0``, or a singular ``D12' D12`` or
        ``D21 D21'``.
    SolverError
        No feasible γ below 1e12.
    """
    if gp.C2 is None:
        raise ValueError("riccati_gamma_output needs an output-feedback plant (C2, D21)")
    if np.any(np.abs(gp.D11) > 0):
        raise ValueError("riccati_gamma_output needs D11 = 0 (no direct disturbance feedthrough)")
    R1 = gp.D12.T @ gp.D12
    R2 = gp.D21 @ gp.D21.T
    if np.linalg.eigvalsh(R1).min() <= 0 or np.linalg.eigvalsh(R2).min() <= 0:
        raise ValueError("riccati_gamma_output needs D12'D12 > 0 and D21 D21' > 0 (a penalty "
                         "on every force, noise on every measurement)")
    A, B1, B2, C1, C2 = gp.A, gp.B1, gp.B2, gp.C1, gp.C2
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    Bx = np.hstack([B2, B1])
    Sx = np.hstack([C1.T @ gp.D12, np.zeros((n, nw))])
    Cy = np.vstack([C2, C1])
    Sy = np.hstack([B1 @ gp.D21.T, np.zeros((n, nz))])

    def feasible(gamma):
        X = _stabilising_care(A, Bx, C1.T @ C1, scipy.linalg.block_diag(R1, -gamma**2 * np.eye(nw)),
                              Sx)
        if X is None:
            return False
        Y = _stabilising_care(A.T, Cy.T, B1 @ B1.T,
                              scipy.linalg.block_diag(R2, -gamma**2 * np.eye(nz)), Sy)
        if Y is None:
            return False
        return np.abs(np.linalg.eigvals(X @ Y)).max() < gamma**2

    return _bisect(feasible, rtol, upper, "two-Riccati bisection")


def invariant_point_bound(params, weight: float = 1.0) -> dict:
    """Lowest γ any controller with a force between the masses could reach on the
    channel road velocity -> ``weight * heave_acc`` of a quarter car.

    At the wheel-hop frequency ``ω = sqrt(kt / mu)`` and without tyre damping the
    wheel's inertia and tyre spring cancel, so ``ms zs'' = kt zr`` whatever the
    suspension force: ``|heave_acc / road_vel| = kt / (ms ω)`` there.

    Parameters
    ----------
    params : QuarterCar
        The quarter car (SI units).
    weight : float or control.StateSpace
        Weight on ``heave_acc`` in the performance channel: a number, or a SISO
        frequency weight (e.g. :func:`~suspctl.design.hinf.weights.comfort_band` times
        a number), whose gain at the wheel-hop frequency scales the bound.

    Returns
    -------
    dict
        ``"bound"`` (the γ, [(m/s²)/(m/s)] times ``weight``), ``"frequency_hz"`` (the
        wheel-hop frequency [Hz]) and ``"tyre_damping_ignored"`` (the tyre damping
        [N·s/m] the bound leaves out).
    """
    kt, mu, ms = params.tyre_stiffness, params.unsprung_mass, params.sprung_mass
    w = np.sqrt(kt / mu)
    gain = weight_gain(weight, w / (2 * np.pi))
    return {"bound": float(gain * kt / (ms * w)), "frequency_hz": float(w / (2 * np.pi)),
            "tyre_damping_ignored": float(params.tyre_damping)}


def hinfsyn_check(gp: GeneralisedPlant, noise: float = 1e-4, gamma: float | None = None) -> dict:
    """Cross-check with SLICOT (slycot): the full-information problem
    ``y = x + noise·n`` (a regular D21 is needed).  Returns the γ reported and the
    norm the controller achieves (independently computed).

    With ``gamma=None``, ``control.hinfsyn`` searches for the optimal γ itself (its
    bisection stops on closed-loop stability and can end far from the optimum on
    badly scaled plants: compare the achieved norm, not the reported γ).  With a
    ``gamma`` (e.g. 1.001 × the LMI's), SLICOT's ``sb10ad`` computes a controller at
    that level (``job=4``), whose achieved norm must not exceed it.

    Parameters
    ----------
    gp : GeneralisedPlant
        State-feedback problem.
    noise : float
        Level of the measurement noise ``n`` on every state (a regular ``D21``).
    gamma : float, optional
        The γ to synthesise at; default: let ``control.hinfsyn`` search.

    Returns
    -------
    dict
        ``"gamma_reported"`` (SLICOT's γ), ``"gamma_achieved"`` (the norm the
        controller achieves on the noise-free loop, computed independently) and
        ``"controller_order"``.

    Raises
    ------
    MissingDependencyError
        If slycot is not installed.
    """
    try:
        import slycot
    except ImportError as err:
        raise MissingDependencyError("control.hinfsyn needs slycot: pip install slycot "
                                     "(part of pip install 'suspctl[test]')") from err
    n, nw = gp.A.shape[0], gp.B1.shape[1]
    m = gp.B2.shape[1]
    B = np.hstack([gp.B1, np.zeros((n, n)), gp.B2])
    C = np.vstack([gp.C1, np.eye(n)])
    D = np.block([[gp.D11, np.zeros((gp.C1.shape[0], n)), gp.D12],
                  [np.zeros((n, nw)), noise * np.eye(n), np.zeros((n, m))]])
    if gamma is None:
        K, _, gam, _ = control.hinfsyn(control.ss(gp.A, B, C, D), n, m)
        Kss = control.ss(K)
    else:
        out = slycot.sb10ad(n, B.shape[1], C.shape[0], m, n, float(gamma), gp.A, B, C, D, job=4)
        gam = float(gamma)
        Kss = control.ss(*out[1:5])
    # the loop the controller closes, on the real (noise-free) channels
    plant_fi = control.ss(gp.A, np.hstack([gp.B1, gp.B2]), np.vstack([gp.C1, np.eye(n)]),
                          np.block([[gp.D11, gp.D12], [np.zeros((n, nw)), np.zeros((n, m))]]))
    cl = plant_fi.lft(Kss, nu=m, ny=n)
    achieved = hinf_norm(cl)[0]
    return {"gamma_reported": float(gam), "gamma_achieved": float(achieved),
            "controller_order": int(Kss.nstates)}
