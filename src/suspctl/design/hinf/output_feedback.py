"""Full-order dynamic output-feedback H-infinity control by a change-of-variables LMI.

The LMI is that of Scherer, Gahinet & Chilali, IEEE TAC 42(7), 1997.

With the generalised plant (:mod:`.generalised`) and a strictly proper controller
(``D_K = 0``), the variables ``X, Y`` (symmetric), ``K̂, L, M`` enter linearly:

    [ AX + XA' + B2M + M'B2'    *                         *        *   ]
    [ K̂ + A'                   YA + A'Y + LC2 + C2'L'    *        *   ]
    [ B1'                       (YB1 + LD21)'             -γI      *   ]  < 0,
    [ C1X + D12M                C1                        D11     -γI  ]

    [ X  I ]
    [ I  Y ]  > 0.

With ``U = I`` and ``V = I - Y X`` (so that ``X Y + U V' = I``) the controller is
``C_K = M``, ``B_K = V⁻¹ L``, ``A_K = V⁻¹ (K̂ - L C2 X - Y B2 M - Y A X)``.  Near the
optimum ``V`` becomes singular, so the LMI is solved twice: first for the optimal γ,
then at ``γ (1 + 5e-4)`` maximising the smallest eigenvalue of ``[[X, I], [I, Y]]``
(a well-conditioned, barely suboptimal controller).  Near the optimum ``X`` and
``Y`` also spread over many decades and the interior-point solver stops short (a few
per cent above the optimum); the states are therefore rebalanced from the solution
(``T⁻¹ X T⁻ᵀ = Tᵀ Y T`` diagonal) and the LMI solved again, ``refine`` times, which
brings γ to within ~0.05 % of the optimum of the two-Riccati bisection
(:func:`~suspctl.design.hinf.checks.riccati_gamma_output`).  Every solve follows the
rule of :mod:`.lmi` (:func:`~.lmi.solve_verified`): an inaccurate pass is retried with
other solver settings, and when every setting fails the states are rebalanced from
its last iterate and the LMI solved again, so an inaccurate first solve on a badly
scaled problem becomes a result instead of an error.  Measured outputs with
feedthrough from the force (``D22``, e.g. ``heave_acc``) are handled exactly: the
design is made for ``y - D22 u`` and the controller closed around ``D22``.
Performance weights may be transfer functions (a Wk-shaped comfort weight, an
actuator-bandwidth weight).  The achieved norm is verified independently: below the
LMI bound is the expected case, above it by more than ``tol`` raises
:class:`~suspctl.errors.NormMismatchError`.
"""

from __future__ import annotations

import time

import control
import numpy as np

from ...analysis.norms import hinf_norm
from ...closedloop import close_loop
from ...errors import NormMismatchError, SolverError, UnstableSystemError
from ...model import as_plant
from .generalised import generalised_plant, remove_silent_integrators
from .lmi import (
    LMI_STRICTNESS,
    conditioning,
    scaled_matrices,
    scaling,
    solve_verified,
    symmetric,
)
from .state_feedback import HinfDesign

__all__ = ["hinf_output_feedback"]

_RESCUES = 3
"""Rebalancings from a failed solve's last iterate before the LMI is reported unsolved."""


def _problem(A, B1, B2, C1, D11, D12, C2, D21, gamma=None, tmin=None):
    import cvxpy as cp

    n, m, p = A.shape[0], B2.shape[1], C2.shape[0]
    nw, nz = B1.shape[1], C1.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Kh = cp.Variable((n, n))
    L = cp.Variable((n, p))
    M = cp.Variable((m, n))
    g = cp.Variable() if gamma is None else gamma
    I = np.eye(n)
    b11 = A @ X + X @ A.T + B2 @ M + M.T @ B2.T
    b21 = Kh + A.T
    b22 = Y @ A + A.T @ Y + L @ C2 + C2.T @ L.T
    b32 = (Y @ B1 + L @ D21).T
    b41 = C1 @ X + D12 @ M
    big = cp.bmat([
        [b11, b21.T, B1, b41.T],
        [b21, b22, b32.T, C1.T],
        [B1.T, b32, -g * np.eye(nw), D11.T],
        [b41, C1, D11, -g * np.eye(nz)],
    ])
    XY = cp.bmat([[X, I], [I, Y]])
    cons = [symmetric(big) << -LMI_STRICTNESS * np.eye(2 * n + nw + nz)]
    if tmin is None:
        cons.append(symmetric(XY) >> LMI_STRICTNESS * np.eye(2 * n))
        objective = cp.Minimize(g)
    else:
        t = cp.Variable()
        cons += [symmetric(XY) >> t * np.eye(2 * n), t <= tmin, cp.trace(X) + cp.trace(Y) <= 1e6 * n]
        objective = cp.Maximize(t)
    return cp.Problem(objective, cons), (X, Y, Kh, L, M, g)


def _balancing(X: np.ndarray, Y: np.ndarray) -> np.ndarray | None:
    """``T`` with ``T⁻¹ X T⁻ᵀ = Tᵀ Y T = Σ`` diagonal (``x = T x̃``), or ``None`` if
    ``X`` or ``Y`` is not numerically positive definite."""
    try:
        Lx = np.linalg.cholesky(0.5 * (X + X.T))
        Ly = np.linalg.cholesky(0.5 * (Y + Y.T))
    except np.linalg.LinAlgError:
        return None
    _, sv, Vt = np.linalg.svd(Ly.T @ Lx)
    if sv.min() <= 0:
        return None
    return Lx @ Vt.T @ np.diag(sv**-0.5)


def hinf_output_feedback(model, disturbances, performance: dict,
                         measurements, sensor_noise: dict, controls=None, scale: bool = True,
                         refine: int = 3, tol: float = 1e-3,
                         name: str = "hinf_of") -> HinfDesign:
    """Full-order H-infinity output-feedback controller by LMIs.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car model or named plant (:func:`suspctl.model.as_plant`), e.g. a
        :class:`~suspctl.design.WeightedProblem`'s plant with its weights' states.
    disturbances : list of str
        Plant disturbance inputs (e.g. ``["road_vel"]``).
    performance : dict
        ``{signal: weight}``; weights are floats or SISO ``control`` systems.
    measurements : list of str
        Plant outputs the controller reads (e.g. ``["travel", "heave_acc"]``).
    sensor_noise : dict
        ``{measurement: level}`` -- every measurement needs a noise channel (a regular
        problem: ``D21`` full row rank), in the measurement's unit per unit noise.
    controls : list of str, optional
        Actuators (default all ``force*`` inputs).
    scale : bool
        Balance the states and scale the forces before the first LMI (default True).
    refine : int
        Number of re-solves after rebalancing the states so that the LMI's ``X`` and
        ``Y`` are equal and diagonal (default 3); each brings γ closer to the optimum
        (on the weighted quarter-car benchmark from ~3 % to ~0.05 % above it).
    tol : float
        Relative tolerance of the verification: a controller whose achieved norm
        exceeds the LMI bound by more than ``tol`` is not trusted.
    name : str
        Name of the design (and of its controller and closed loop).

    Returns
    -------
    HinfDesign
        ``controller`` has the measurements as inputs and the forces as outputs;
        ``gains`` its matrices ``A_K, B_K, C_K, D_K``; ``timings`` [s]: ``build_s``, ``solve_s``, ``verify_s`` and
        ``wall_s`` (the whole design).

    Raises
    ------
    SolverError
        No pass gives a result by the rule of :mod:`.lmi` (optimal, or
        ``optimal_inaccurate`` with every constraint verified a posteriori), also after
        the states are rebalanced from a failed pass's last iterate; the message lists
        every attempt.
    UnstableSystemError
        The reconstructed controller does not stabilise the generalised plant.
    NormMismatchError
        The reconstructed loop's norm exceeds the LMI's bound by more than ``tol``.
    """
    t_start = time.perf_counter()
    plant = as_plant(model)
    missing = [m for m in measurements if m not in sensor_noise]
    if missing:
        raise ValueError(f"sensor_noise needs a level for every measurement; missing {missing}")
    timings = {}
    t0 = time.perf_counter()
    gp_full = generalised_plant(plant, disturbances, performance, controls,
                                measurements=measurements, sensor_noise=sensor_noise)
    gp, _P, notes = remove_silent_integrators(gp_full, gp_full.C2)
    D22 = gp.D22
    # design for y' = y - D22 u (D22 = 0), closed around D22 afterwards
    t, su = scaling(gp, scale)
    sc = scaled_matrices(gp, t, su)
    A, B1, B2, C1, D12, C2 = (sc[k] for k in ("A", "B1", "B2", "C1", "D12", "C2"))
    timings["build_s"] = time.perf_counter() - t0
    timings["solve_s"] = 0.0
    best, log, rescues = None, [], 0
    passes_left = refine + 1
    while passes_left > 0:
        prob, vars_ = _problem(A, B1, B2, C1, gp.D11, D12, C2, gp.D21)
        try:
            outcome = solve_verified(prob, "H-infinity output-feedback LMI")
        except SolverError as err:
            # every solver setting failed on this scaling: neither a result nor a verdict.
            # Rescale from the last iterate (its X and Y balance the states) and solve
            # again, a bounded number of times, before reporting a failure
            outcome = None
            log.append(f"pass {len(log) + 1}: {err}")
        else:
            log.append(f"pass {len(log) + 1}: " + "; ".join(outcome.attempts))
            timings["solve_s"] += outcome.seconds
            if outcome.verdict == "infeasible":
                raise SolverError(
                    "the output-feedback LMI is certified infeasible, which for a "
                    "stabilisable and detectable generalised plant cannot happen: check the "
                    "plant for uncontrollable or unobservable unstable modes (" +
                    "; ".join(log) + ")")
        if outcome is not None:
            passes_left -= 1
            gval = float(vars_[5].value)
            if best is None or gval < best[0]:
                best = (gval, (A, B1, B2, C1, C2), [v.value for v in vars_[:5]],
                        outcome.status)
            if passes_left == 0:
                break
        else:
            rescues += 1
            if rescues > _RESCUES:
                break
        # X and Y spread over many decades near the optimum and the solver stops short;
        # rebalance the states so that X and Y become equal and diagonal, and solve again
        values = [v.value for v in vars_[:2]]
        T = None if any(v is None for v in values) else _balancing(*values)
        if T is None:
            break
        Ti = np.linalg.inv(T)
        A, B1, B2, C1, C2 = Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, C2 @ T
    if best is None:
        raise SolverError(
            "the output-feedback LMI gave no result (optimal, or inaccurate with its "
            "constraints verified a posteriori) in any solver setting, also after "
            f"rebalancing the states from the last iterate {min(rescues, _RESCUES)} times ("
            + " | ".join(log) + "); rescale the weights or raise the sensor noise levels")
    gamma_opt, (A, B1, B2, C1, C2), values, status = best
    n = A.shape[0]
    Pg = control.ss(gp.A, np.hstack([gp.B1, gp.B2]), np.vstack([gp.C1, gp.C2]),
                    np.block([[gp.D11, gp.D12], [gp.D21, gp.D22]]))

    def reconstruct(values):
        Xv, Yv, Kv, Lv, Mv = values
        V = np.eye(n) - Yv @ Xv  # U = I
        Vi = np.linalg.inv(V)
        Bk = Vi @ Lv
        Ak = Vi @ (Kv - Lv @ C2 @ Xv - Yv @ B2 @ Mv - Yv @ A @ Xv)
        Ck = su[:, None] * Mv  # back to newtons
        K_tilde = control.ss(Ak, Bk, Ck, np.zeros((Ck.shape[0], Bk.shape[1])))
        if np.any(np.abs(D22) > 0):  # the design saw y - D22 u; close the loop on D22
            d22 = control.ss(np.zeros((0, 0)), np.zeros((0, D22.shape[1])),
                             np.zeros((D22.shape[0], 0)), D22)
            K_tilde = control.feedback(K_tilde, d22, sign=-1)
        ctrl = control.ss(K_tilde.A, K_tilde.B, K_tilde.C, K_tilde.D,
                          inputs=list(measurements), outputs=list(gp.controls), name=name)
        cl = Pg.lft(control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D), nu=gp.B2.shape[1],
                    ny=gp.C2.shape[0])
        if np.linalg.eigvals(np.asarray(cl.A)).real.max() >= 0:
            return ctrl, cl, np.inf, np.nan, np.linalg.cond(V)
        g_ach, w = hinf_norm(cl)
        return ctrl, cl, g_ach, w, np.linalg.cond(V)

    t1 = time.perf_counter()
    controller, cl, achieved, w_peak, cond_v = reconstruct(values)
    passes = 1
    if not achieved <= gamma_opt * (1 + tol):
        # I - YX too ill-conditioned at the optimum: a barely suboptimal, better
        # conditioned solution (gamma 0.05 % above the optimum)
        prob2, vars2 = _problem(A, B1, B2, C1, gp.D11, D12, C2, gp.D21,
                                gamma=gamma_opt * (1 + 5e-4), tmin=1.0)
        passes = 2
        try:
            second = solve_verified(prob2, "conditioning pass of the output-feedback LMI")
        except SolverError as err:  # a failed pass: keep the first solution
            second = None
            log.append(f"conditioning pass: {err}")
        else:
            timings["solve_s"] += second.seconds
            log.append("conditioning pass: " + "; ".join(second.attempts))
        if second is not None and second.is_result:
            gamma_opt *= 1 + 5e-4
            controller, cl, achieved, w_peak, cond_v = reconstruct([v.value for v in vars2[:5]])
    timings["verify_s"] = time.perf_counter() - t1
    gamma = gamma_opt
    if not np.isfinite(achieved):
        raise UnstableSystemError(
            f"the output-feedback controller reconstructed from the LMI (gamma {gamma:.6g}) "
            f"does not stabilise the generalised plant (cond(I - YX) = {cond_v:.3g}); "
            "rescale the weights or raise the sensor noise levels")
    # an achieved norm below the bound is the expected case; only above it is an error
    if not achieved <= gamma * (1 + tol):
        raise NormMismatchError(
            f"the LMI gives gamma = {gamma:.6g} but the reconstructed controller achieves "
            f"{achieved:.6g} (independent computation); not trusting the reconstruction")
    loop = close_loop(plant, controller, name=f"{name}_closed")
    info = {
        "disturbances": list(disturbances), "measurements": list(measurements),
        "sensor_noise": dict(sensor_noise),
        "performance": {k: (v if isinstance(v, (int, float)) else "transfer function")
                        for k, v in performance.items()},
        "gamma_optimal_lmi": gamma_opt, "controller_order": int(controller.nstates),
        "conditioning_raw": conditioning(gp.A, gp.B1, gp.B2, gp.C1, gp.D12),
        "conditioning_scaled": conditioning(A, B1, B2, C1, D12),
        "cond_I_minus_YX": float(cond_v), "lmi_passes": passes,
        "rebalancing_passes": refine, "solver_status": status, "solver_attempts": log,
        "notes": notes,
        "generalised_closed_loop": cl,
    }
    timings["wall_s"] = time.perf_counter() - t_start
    return HinfDesign(name=name, plant=plant, controller=controller, closed_loop=loop,
                      gains={"A_K": np.asarray(controller.A), "B_K": np.asarray(controller.B),
                             "C_K": np.asarray(controller.C), "D_K": np.asarray(controller.D)},
                      sensors=tuple(measurements), actuators=tuple(gp.controls), info=info,
                      gamma_lmi=gamma, gamma_achieved=achieved,
                      peak_frequency_hz=w_peak / (2 * np.pi), generalised=gp, timings=timings)
