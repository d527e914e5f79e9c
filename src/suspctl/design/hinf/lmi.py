"""LMI machinery of the H-infinity state-feedback synthesis (cvxpy + clarabel).

The bounded-real lemma in ``μ = γ²`` form with ``Q = P^-1``, ``Y = K Q``
(:func:`state_feedback_lmi`), the energy-to-peak rows of time-domain constraints on
the same ``Q`` (:func:`peak_constraint_rows`), the numerics around it (balancing of
the states and scaling of the forces, :func:`scaling` and :func:`scaled_matrices`;
the spread of the data, :func:`conditioning`), the solver call (:func:`solve`), the
a-posteriori check of an inaccurate solve (:func:`certificate_holds`) and the
diagnosis of infeasible constraints (:func:`diagnose_infeasibility`).  The
formulation is explained in :mod:`suspctl.design.hinf.state_feedback`; the output-feedback and
scheduled syntheses (:mod:`.output_feedback`, :mod:`.scheduled`) reuse the scaling,
the solver call and :data:`LMI_STRICTNESS`.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from ...errors import InfeasibleDesignError, MissingDependencyError, SolverError, unknown
from ...model import as_plant
from .generalised import GeneralisedPlant

__all__ = [
    "LMI_STRICTNESS",
    "INACCURATE_MARGIN",
    "vertex_plants",
    "scaling",
    "scaled_matrices",
    "conditioning",
    "solve",
    "symmetric",
    "state_feedback_lmi",
    "peak_constraint_rows",
    "certificate_holds",
    "constraints_hold",
    "SOLVER_ATTEMPTS",
    "SolveOutcome",
    "solve_verified",
    "diagnose_infeasibility",
]

LMI_STRICTNESS = 1e-7
"""Strictness margin of every LMI, in scaled units: ``M < 0`` is imposed as
``M <= -LMI_STRICTNESS · I``."""

INACCURATE_MARGIN = 1e-6
"""Relative γ inflation under which an ``optimal_inaccurate`` solve is re-verified
(:func:`certificate_holds`)."""


def vertex_plants(model) -> list:
    """One plant, or the vertices of a polytope: plants with identical signal names.

    Parameters
    ----------
    model : CarModel, control.StateSpace, or a sequence of them
        A car model or plant, or a non-empty sequence of them (the polytope's
        vertices; :func:`suspctl.model.as_plant` of each).

    Returns
    -------
    list of control.StateSpace

    Raises
    ------
    TypeError
        An element is neither a :class:`~suspctl.model.CarModel` nor a plant.
    ValueError
        The sequence is empty, or the plants' input, output or state names differ.
    """
    try:
        return [as_plant(model)]
    except TypeError:
        pass
    try:
        items = list(model)
    except TypeError:
        raise TypeError(f"model must be a CarModel, a control.StateSpace or a sequence of "
                        f"them, got {type(model).__name__}") from None
    if not items:
        raise ValueError("an empty sequence of plants: give at least one (the polytope's "
                         "vertices)")
    plants = []
    for k, p in enumerate(items):
        try:
            plants.append(as_plant(p))
        except TypeError:
            raise TypeError(f"plant {k} is a {type(p).__name__}, not a CarModel or a "
                            "control.StateSpace") from None
    for k, p in enumerate(plants):
        for what in ("input_labels", "output_labels", "state_labels"):
            if list(getattr(p, what)) != list(getattr(plants[0], what)):
                raise ValueError(f"plant {k} has {what} {list(getattr(p, what))}, plant 0 has "
                                 f"{list(getattr(plants[0], what))}: the vertices of a polytope "
                                 "must have identical signals")
    return plants


# --------------------------------------------------------------------- scaling
def scaling(gp: GeneralisedPlant, enabled: bool) -> tuple[np.ndarray, np.ndarray]:
    """State and force scale factors of the LMI data.

    Parameters
    ----------
    gp : GeneralisedPlant
        The (reduced) generalised plant.
    enabled : bool
        ``False`` returns unit factors (no scaling).

    Returns
    -------
    (t, su) : (ndarray, ndarray)
        ``x = diag(t) x_s`` (diagonal balancing of ``A`` by
        :func:`scipy.linalg.matrix_balance`) and ``u = diag(su) u_s`` (unit force
        columns of the balanced ``B2``).
    """
    n, m = gp.n, gp.B2.shape[1]
    if not enabled:
        return np.ones(n), np.ones(m)
    _, (t, _) = scipy.linalg.matrix_balance(gp.A, permute=False, separate=True)
    B2s = gp.B2 / t[:, None]
    su = 1.0 / np.maximum(np.linalg.norm(B2s, axis=0), 1e-300)
    return t, su


def scaled_matrices(gp: GeneralisedPlant, t: np.ndarray, su: np.ndarray) -> dict:
    """Generalised-plant matrices in scaled units.

    Parameters
    ----------
    gp : GeneralisedPlant
    t : ndarray
        State scale, ``x = diag(t) x_s`` (from :func:`scaling`).
    su : ndarray
        Force scale, ``u = diag(su) u_s``.

    Returns
    -------
    dict
        ``"A", "B1", "B2", "C1", "D12"`` (and ``"C2"`` for output feedback) in
        scaled units; disturbances and performance outputs keep their units, so γ is
        unchanged.
    """
    out = {"A": gp.A * (1 / t)[:, None] * t[None, :], "B1": gp.B1 / t[:, None],
           "B2": gp.B2 / t[:, None] * su[None, :], "C1": gp.C1 * t[None, :],
           "D12": gp.D12 * su[None, :]}
    if gp.C2 is not None:
        out["C2"] = gp.C2 * t[None, :]
    return out


def conditioning(A, B1, B2, C1, D12) -> float:
    """Spread of the non-zero magnitudes in the LMI data (max/min).

    Parameters
    ----------
    A, B1, B2, C1, D12 : ndarray
        Generalised-plant matrices (raw or scaled).

    Returns
    -------
    float
        Largest over smallest non-zero absolute entry (entries below ``1e-14`` of the
        largest count as zero).
    """
    vals = np.abs(np.concatenate([x.ravel() for x in (A, B1, B2, C1, D12)]))
    vals = vals[vals > 1e-14 * vals.max()]
    return float(vals.max() / vals.min())


# ---------------------------------------------------------------------- solver
def solve(problem, what: str) -> float:
    """Solve a cvxpy problem with clarabel.

    Parameters
    ----------
    problem : cvxpy.Problem
    what : str
        What the problem is, for the error message (e.g. ``"H-infinity LMI"``).

    Returns
    -------
    float
        Wall-clock seconds of the call; the status is ``problem.status``.

    Raises
    ------
    MissingDependencyError
        clarabel is not installed for cvxpy.
    SolverError
        clarabel failed (a status other than optimal is left to the caller).
    """
    import cvxpy as cp

    if "CLARABEL" not in cp.installed_solvers():
        raise MissingDependencyError("the clarabel solver is not installed for cvxpy: "
                                     "pip install clarabel")
    t0 = time.perf_counter()
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as err:
        raise SolverError(f"clarabel failed on the {what}: {err}") from err
    return time.perf_counter() - t0


SOLVER_ATTEMPTS = (
    {},
    {"max_iter": 400, "static_regularization_constant": 1e-7},
    {"max_iter": 400, "direct_solve_method": "qdldl", "iterative_refinement_max_iter": 50,
     "equilibrate_max_iter": 50},
)
"""Clarabel settings tried in turn by :func:`solve_verified` while a solve fails:
the defaults, then more iterations with a smaller static regularisation, then the
QDLDL factorisation with more iterative refinement and equilibration passes."""


@dataclass(frozen=True)
class SolveOutcome:
    """What :func:`solve_verified` made of a cvxpy problem.

    Attributes
    ----------
    verdict : {"optimal", "verified", "infeasible"}
        ``"optimal"``: the solver's own optimum; ``"verified"``: an
        ``optimal_inaccurate`` point whose constraints were checked a posteriori;
        ``"infeasible"``: clarabel's certificate of infeasibility.
    status : str
        The solver status of the accepted solve.
    attempts : tuple of str
        ``"<settings>: <status>"`` of every solve made, in order.
    seconds : float
        Wall-clock seconds of all the solves [s].
    """

    verdict: str
    status: str
    attempts: tuple
    seconds: float

    @property
    def is_result(self) -> bool:
        """``True`` for ``"optimal"`` and ``"verified"`` (the variables hold a point)."""
        return self.verdict in ("optimal", "verified")


def constraints_hold(problem, margin: float = 0.5 * LMI_STRICTNESS) -> bool:
    """A-posteriori check of a solved cvxpy problem: every constraint at the returned
    point.

    A semidefinite constraint ``S >> 0`` (cvxpy's form of ``M << -ε I`` is
    ``-ε I - M >> 0``) holds when the smallest eigenvalue of ``S`` is above
    ``-margin``; with ``margin < LMI_STRICTNESS`` every strict LMI ``M < 0`` then holds
    exactly.  Other constraints hold when their violation is at most ``margin``.

    Parameters
    ----------
    problem : cvxpy.Problem
        A problem after a solve.
    margin : float
        Tolerance, in the LMI's scaled units (default half of
        :data:`LMI_STRICTNESS`).

    Returns
    -------
    bool
        ``False`` also when a variable has no value.
    """
    import cvxpy as cp

    for con in problem.constraints:
        if isinstance(con, cp.constraints.PSD):
            val = con.args[0].value
            if val is None or not np.all(np.isfinite(val)):
                return False
            val = np.atleast_2d(np.asarray(val, dtype=float))
            if np.linalg.eigvalsh(0.5 * (val + val.T)).min() < -margin:
                return False
        else:
            viol = con.violation()
            if viol is None or not np.all(np.isfinite(viol)) or np.max(viol) > margin:
                return False
    return True


def solve_verified(problem, what: str, verify=None, attempts=SOLVER_ATTEMPTS) -> SolveOutcome:
    """Solve a cvxpy problem by the rule of this module (see the module docstring):
    retry until a result, a verdict or a diagnosed failure.

    Parameters
    ----------
    problem : cvxpy.Problem
    what : str
        What the problem is, for the error message.
    verify : callable, optional
        ``verify(problem) -> bool``, the a-posteriori check of an
        ``optimal_inaccurate`` point (default :func:`constraints_hold`).
    attempts : sequence of dict
        Clarabel settings tried in turn (default :data:`SOLVER_ATTEMPTS`).

    Returns
    -------
    SolveOutcome
        ``problem``'s variables hold the accepted point when ``is_result``.

    Raises
    ------
    MissingDependencyError
        clarabel is not installed for cvxpy.
    SolverError
        Every attempt failed (neither optimal, nor verified, nor infeasible); the
        message lists each attempt's status.
    """
    import cvxpy as cp

    if "CLARABEL" not in cp.installed_solvers():
        raise MissingDependencyError("the clarabel solver is not installed for cvxpy: "
                                     "pip install clarabel")
    check = constraints_hold if verify is None else verify
    log, total = [], 0.0
    for opts in attempts:
        label = ", ".join(f"{k}={v}" for k, v in opts.items()) or "defaults"
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():  # an inaccurate status is handled here
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                problem.solve(solver=cp.CLARABEL, **opts)
        except cp.error.SolverError as err:
            total += time.perf_counter() - t0
            log.append(f"{label}: solver error ({err})")
            continue
        total += time.perf_counter() - t0
        status = problem.status
        log.append(f"{label}: {status}")
        if status == "optimal":
            return SolveOutcome("optimal", status, tuple(log), total)
        if status == "infeasible":
            return SolveOutcome("infeasible", status, tuple(log), total)
        if status == "optimal_inaccurate" and check(problem):
            log[-1] += " (constraints verified a posteriori)"
            return SolveOutcome("verified", status, tuple(log), total)
    raise SolverError(
        f"the {what} did not solve to a result or a verdict in {len(log)} attempts "
        f"({'; '.join(log)}); an inaccurate solve is neither a solution nor a proof of "
        "infeasibility: rescale the weights or limits (a spread of many decades in the "
        "data), or loosen a constraint that sits at the edge of feasibility")


def symmetric(M):
    """Symmetric part ``(M + M') / 2`` of a matrix or cvxpy expression.

    Parameters
    ----------
    M : ndarray or cvxpy.Expression
        Square.

    Returns
    -------
    ndarray or cvxpy.Expression
    """
    return 0.5 * (M + M.T)


def state_feedback_lmi(vertices, D11, constraints_s, pole_region, gamma=None, which=None):
    """cvxpy problem of the state-feedback bounded-real lemma in ``μ = γ²`` form,
    with one ``Q`` and ``Y`` common to every vertex (:mod:`suspctl.design.hinf.state_feedback`).

    Parameters
    ----------
    vertices : list of tuple
        Scaled ``(A, B1, B2, C1, D12)`` of each vertex (:func:`scaled_matrices`).
    D11 : ndarray
        Disturbance feedthrough to the performance outputs (common to the vertices).
    constraints_s : list of list of tuple
        ``constraints_s[k]``: the scaled ``(c, d, bound)`` of peak constraint ``k`` at
        each vertex (from :func:`peak_constraint_rows`).
    pole_region : PoleRegion or None
        Decay rate [1/s] and damping cone of the closed-loop poles.
    gamma : float, optional
        Fix γ (a feasibility problem) instead of minimising ``μ``.
    which : sequence of int, optional
        Impose only these constraints (infeasibility diagnosis); default all.

    Returns
    -------
    (problem, Q, Y, mu)
        The cvxpy problem and its variables (``mu`` is the number ``gamma²`` when
        ``gamma`` is given); ``K = Y Q⁻¹`` in scaled units.
    """
    import cvxpy as cp

    As0, _, B2s0, _, _ = vertices[0]
    n, m = As0.shape[0], B2s0.shape[1]
    Q = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    mu = cp.Variable() if gamma is None else gamma**2
    eps = LMI_STRICTNESS
    cons = [Q >> eps * np.eye(n)]
    for As, B1s, B2s, C1s, D12s in vertices:
        nw, nz = B1s.shape[1], C1s.shape[0]
        AQ = As @ Q + B2s @ Y
        # Schur complement: A_cl Q + Q A_cl' + B1 B1' + (C Q)' (C Q) / μ < 0 (D11 = 0),
        # so Q bounds the reachable set of unit-energy disturbances: x' Q⁻¹ x <= ||w||₂²
        brl = cp.bmat([
            [AQ + AQ.T, B1s, Q @ C1s.T + Y.T @ D12s.T],
            [B1s.T, -np.eye(nw), D11.T],
            [C1s @ Q + D12s @ Y, D11, -mu * np.eye(nz)],
        ])
        cons.append(symmetric(brl) << -eps * np.eye(n + nw + nz))
        if pole_region is not None:
            if pole_region.decay > 0:
                cons.append(symmetric(AQ + AQ.T + 2 * pole_region.decay * Q) << -eps * np.eye(n))
            if pole_region.damping > 0:
                th = np.arccos(np.clip(pole_region.damping, 0.0, 1.0))
                sn, cs = np.sin(th), np.cos(th)
                cone = cp.bmat([[sn * (AQ + AQ.T), cs * (AQ - AQ.T)],
                                [cs * (AQ.T - AQ), sn * (AQ + AQ.T)]])
                cons.append(symmetric(cone) << -eps * np.eye(2 * n))
    chosen = range(len(constraints_s)) if which is None else which
    for k in chosen:
        for c, d, bound in constraints_s[k]:
            row = c[None, :] @ Q + d[None, :] @ Y
            cons.append(symmetric(cp.bmat([[np.array([[bound]]), row], [row.T, Q]])) >> 0)
    objective = cp.Minimize(mu) if gamma is None else cp.Minimize(0)
    return cp.Problem(objective, cons), Q, Y, mu


def peak_constraint_rows(plant: control.StateSpace, gp: GeneralisedPlant, constraints, P,
                         t, su) -> list:
    """Normalised, scaled rows of each peak constraint for :func:`state_feedback_lmi`.

    ``|s| <= s_max`` for every disturbance of energy ``E`` is
    ``[[1, r Q + q Y], [*, Q]] >= 0`` with ``(r, q) = sqrt(E) / s_max · (c, d)``, so
    every row is O(1) in the LMI.

    Parameters
    ----------
    plant : control.StateSpace
        The plant the generalised plant was built from (design coordinates).
    gp : GeneralisedPlant
        Its generalised plant, before the silent-integrator reduction.
    constraints : sequence of PeakConstraint
        ``signal`` a plant output without feedthrough from the disturbances, an
        actuator name, or ``"force"`` (every actuator).
    P : ndarray
        Projection onto the reduced states (``np.eye(gp.n)`` for none).
    t, su : ndarray
        State and force scales (:func:`scaling`; ones for physical units).

    Returns
    -------
    list of tuple
        ``(r, q, 1.0, name, constraint)`` per constrained signal (``"force"``
        expands to one row per actuator).

    Raises
    ------
    ValueError
        A constrained output feeds a disturbance straight through.
    UnknownNameError
        A constrained signal is neither a plant output nor an actuator.
    """
    out = []
    controls = list(gp.controls)
    iw = [plant.input_labels.index(n) for n in gp.disturbances if n in plant.input_labels]
    iu = [plant.input_labels.index(n) for n in controls]
    C, D = np.asarray(plant.C, float), np.asarray(plant.D, float)
    for con in constraints:
        names = controls if con.signal == "force" else [con.signal]
        for name in names:
            d = np.zeros(len(controls))
            if name in controls:
                d[controls.index(name)] = 1.0
                c = np.zeros(P.shape[1])
            elif name in plant.output_labels:
                k = plant.output_labels.index(name)
                if np.any(np.abs(D[k, iw]) > 0):
                    raise ValueError(
                        f"constraint on {name!r}: it feeds the disturbance straight through, "
                        "so its energy-to-peak gain is infinite; constrain a strictly proper "
                        "signal (e.g. tyre_defl instead of tyre_force with tyre damping)")
                c = np.zeros(P.shape[1])
                c[:C.shape[1]] = C[k]
                d = D[k, iu]
            else:
                raise unknown("constrained signal", name, list(plant.output_labels) + controls)
            k = np.sqrt(con.energy) / con.limit
            out.append(((c @ P.T) * t * k, d * su * k, 1.0, name, con))
    return out


def certificate_holds(vertices, D11, Q, Y, mu) -> bool:
    """A-posteriori check of the bounded-real inequality (``μ`` form) at every vertex,
    from the solver's ``Q, Y``, with ``μ`` inflated by ``(1 + INACCURATE_MARGIN)²``.

    Parameters
    ----------
    vertices : list of tuple
        Scaled ``(A, B1, B2, C1, D12)`` of each vertex.
    D11 : ndarray
    Q : ndarray
        Solver value of the Lyapunov variable (scaled units).
    Y : ndarray
        Solver value of ``Y = K Q``.
    mu : float
        Solver value of ``μ = γ²``.

    Returns
    -------
    bool
        ``True`` when ``Q > 0`` and the inequality holds strictly at every vertex
        (eigenvalues).
    """
    Q = 0.5 * (Q + Q.T)
    if np.linalg.eigvalsh(Q).min() <= 0:
        return False
    mu = mu * (1 + INACCURATE_MARGIN) ** 2
    for A, B1, B2, C1, D12 in vertices:
        AQ = A @ Q + B2 @ Y
        nw, nz = B1.shape[1], C1.shape[0]
        M = np.block([[AQ + AQ.T, B1, Q @ C1.T + Y.T @ D12.T],
                      [B1.T, -np.eye(nw), D11.T],
                      [C1 @ Q + D12 @ Y, D11, -mu * np.eye(nz)]])
        if np.linalg.eigvalsh(0.5 * (M + M.T)).max() >= 0:
            return False
    return True


def diagnose_infeasibility(vertices, D11, constraints_s, pole_region, labels):
    """Find which peak constraints are infeasible on their own, and raise naming them.

    Parameters
    ----------
    vertices, D11, constraints_s, pole_region
        As for :func:`state_feedback_lmi`.
    labels : list of str
        Name of each constraint, for the message.

    Raises
    ------
    InfeasibleDesignError
        Always: naming the constraints the solver certifies infeasible alone, or, when
        none is, all of them (infeasible together); constraints whose own solve failed
        in every attempt (:func:`solve_verified`) are named as undecided, not as
        infeasible.
    """
    alone, undetermined = [], []
    for k in range(len(constraints_s)):
        prob, *_ = state_feedback_lmi(vertices, D11, constraints_s, pole_region, which=[k])
        try:
            outcome = solve_verified(prob, f"feasibility check of {labels[k]}")
        except SolverError:
            undetermined.append(labels[k])
            continue
        if outcome.verdict == "infeasible":
            alone.append(labels[k])
    tail = "" if not undetermined else (
        f"; the solver could not decide {', '.join(undetermined)} on their own (inaccurate "
        "in every attempt: not counted as infeasible)")
    if alone:
        raise InfeasibleDesignError(
            "no controller meets these constraints for the stated disturbance energy; "
            f"infeasible on their own (certified by the solver): {', '.join(alone)} (raise "
            "the limits or lower the energy bound)" + tail)
    raise InfeasibleDesignError(
        "the constraints are infeasible together (certified by the solver) but "
        + ("feasible one at a time" if not undetermined else "none is certified infeasible "
           "on its own") + f": {', '.join(labels)} (relax one of them, or lower the energy "
        "bound)" + tail)
