"""H-infinity synthesis by LMIs (cvxpy + clarabel), with the time-domain constraints
real suspensions have, and every result checked independently.

State feedback (:func:`hinf_state_feedback`), bounded-real lemma in ``μ = γ²`` form
with ``Q = P^-1``, ``Y = K Q``::

    [ A Q + Q A' + B2 Y + Y' B2'   B1     Q C1' + Y' D12' ]
    [ B1'                         -I      D11'            ]  < 0,   Q > 0,
    [ C1 Q + D12 Y                 D11   -μ I             ]

minimise μ; ``γ = sqrt(μ)``, ``K = Y Q^-1``.  Its Schur complement (``D11 = 0``) is
``A_cl Q + Q A_cl' + B1 B1' + Q C_cl' C_cl Q / μ < 0``, so ``Q`` is larger than the
closed loop's controllability Gramian ``W`` and bounds the set reached by disturbances
of energy ``||w||₂² <= E``: ``x' Q^-1 x <= E`` along every trajectory from rest.
(Written with γ instead, ``Q`` would be that bound divided by γ, and a peak
constraint on it would be conservative by about γ.)  Time-domain constraints
(multi-objective design with a common Lyapunov matrix, as in the suspension LMI
literature) are put on that same ``Q``: a signal ``s = c x + d u`` stays below
``s_max`` if

    [ s_max² / E    c Q + d Y ]
    [ (c Q + d Y)'  Q         ]  >= 0        (generalised H2, energy-to-peak)

-- used for the suspension stroke, the dynamic tyre load (< static load) and the
actuator force.  Optional pole region: decay rate ``A_cl Q + Q A_cl' + 2α Q < 0`` and
a damping cone (Chilali-Gahinet).

Coordinates.  On a displacement-input plant (inputs ``road_<c>``) a state feedback on
the absolute positions pulls the car back to its height before a road step and holds
a static force for ever.  By default (``coordinates="deflection"``) the design is
made on the deviation from the passive car's static state on the road,
``x̃ = x + A⁻¹ B_r r`` (element deflections and velocities, the velocity-input form's
coordinates without its road-warp integrator), where the road enters through its
velocity; the law ``u = K x̃`` is implemented from travel, tyre deflection and
velocity outputs (:func:`~suspctl.design.lqr.road_invariant_sensors`), so after any
road step the loop returns to zero travel with zero static force, as
:func:`~suspctl.design.lqr_design` does.

Robust design: given a sequence of plants (the vertices of a polytope), one ``Q``
and ``Y`` satisfy the lemma and every constraint at each vertex; the bound then holds
for every plant in the convex hull of the vertices' matrices (see
:func:`hinf_state_feedback`).  A gain scheduled on a measured load is in
:mod:`.hinf_scheduled`.

Numerics: states are balanced (diagonal similarity from
:func:`scipy.linalg.matrix_balance`) and forces scaled to unit input columns before
the LMI is built; results are mapped back to SI units.  A solver status other than
``optimal`` raises :class:`~suspctl.errors.SolverError`; infeasible constraints raise
:class:`~suspctl.errors.InfeasibleDesignError` naming the constraints that cannot be
met.  The γ of every design is compared with the H-infinity norm its closed loop
actually achieves, computed independently (:func:`suspctl.analysis.norms.hinf_norm`);
an achieved norm above the bound by more than 1e-3 relative raises
:class:`~suspctl.errors.NormMismatchError` (below it is the expected case).  The exact
worst-case peak of each constrained signal, ``sqrt(E · c_cl W c_cl')`` with the
closed-loop Gramian ``W``, is reported beside its limit (``HinfDesign.peaks``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg

from ..analysis.norms import hinf_norm
from ..closedloop import close_loop, state_signal_names, with_state_outputs
from ..errors import (
    InfeasibleDesignError,
    MissingDependencyError,
    NormMismatchError,
    SolverError,
    unknown,
)
from .generalized import GeneralizedPlant, generalized_plant, remove_silent_integrators
from .lqr import (
    road_dc_gain,
    road_displacement_inputs,
    road_invariant_sensors,
    static_road_followers,
)
from .result import DesignResult, static_controller

__all__ = [
    "PeakConstraint",
    "PoleRegion",
    "HinfDesign",
    "hinf_state_feedback",
    "riccati_gamma",
    "riccati_gamma_output",
    "invariant_point_bound",
    "hinfsyn_check",
    "worst_case_peaks",
]

_EPS = 1e-7  # strictness margin of the LMIs (scaled units)


@dataclass(frozen=True)
class PeakConstraint:
    """``|signal(t)| <= limit`` for every disturbance of energy ``<= energy``.

    ``signal`` is a plant output without feedthrough from the disturbances (e.g.
    ``travel``, ``tyre_defl``) or an actuator (``force``); ``limit`` in its SI unit;
    ``energy`` is the bound on ``||w||₂²`` (for road velocity in m²/s).
    """

    signal: str
    limit: float
    energy: float
    label: str = ""

    def __post_init__(self):
        for name, v in (("limit", self.limit), ("energy", self.energy)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"PeakConstraint.{name} = {v!r}: must be finite and > 0")


@dataclass(frozen=True)
class PoleRegion:
    """Closed-loop poles with ``Re(s) <= -decay`` [1/s] and damping ratio
    ``>= damping`` (a cone around the negative real axis)."""

    decay: float = 0.0
    damping: float = 0.0


@dataclass(frozen=True)
class HinfDesign(DesignResult):
    """An H-infinity design; ``gamma_lmi`` is the LMI bound and ``gamma_achieved`` the
    norm the closed loop actually has (independently computed).

    ``peaks`` maps each constrained signal to ``{"limit", "worst_case", "energy"}``:
    its limit, its exact worst-case peak over every disturbance of energy ``<= energy``
    (``sqrt(E · c_cl W c_cl')``, ``W`` the closed loop's controllability Gramian) in
    the signal's SI unit, and that energy bound.  ``vertex_gammas``: the achieved
    norm on each plant of a robust (polytopic) design.
    """

    gamma_lmi: float = float("nan")
    gamma_achieved: float = float("nan")
    peak_frequency_hz: float = float("nan")
    generalized: GeneralizedPlant | None = None
    K_reduced: np.ndarray | None = None
    timings: dict = field(default_factory=dict)
    peaks: dict = field(default_factory=dict)
    vertex_gammas: tuple = ()


# --------------------------------------------------------------------- scaling
def _scaling(gp: GeneralizedPlant, enabled: bool):
    n, m = gp.n, gp.B2.shape[1]
    if not enabled:
        return np.ones(n), np.ones(m)
    _, (t, _) = scipy.linalg.matrix_balance(gp.A, permute=False, separate=True)
    B2s = gp.B2 / t[:, None]
    su = 1.0 / np.maximum(np.linalg.norm(B2s, axis=0), 1e-300)
    return t, su


def _scaled(gp: GeneralizedPlant, t: np.ndarray, su: np.ndarray) -> dict:
    """Generalised-plant matrices in scaled units: ``x = diag(t) x_s``,
    ``u = diag(su) u_s`` (disturbances and performance outputs keep their units, so
    γ is unchanged)."""
    out = {"A": gp.A * (1 / t)[:, None] * t[None, :], "B1": gp.B1 / t[:, None],
           "B2": gp.B2 / t[:, None] * su[None, :], "C1": gp.C1 * t[None, :],
           "D12": gp.D12 * su[None, :]}
    if gp.C2 is not None:
        out["C2"] = gp.C2 * t[None, :]
    return out


def _conditioning(A, B1, B2, C1, D12) -> float:
    """Spread of the non-zero magnitudes in the LMI data (max/min)."""
    vals = np.abs(np.concatenate([x.ravel() for x in (A, B1, B2, C1, D12)]))
    vals = vals[vals > 1e-14 * vals.max()]
    return float(vals.max() / vals.min())


# ---------------------------------------------------------------------- solver
def _solve(problem, what: str):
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


def _sym(M):
    return 0.5 * (M + M.T)


def _lmi_problem(vertices, D11, constraints_s, pole_region, gamma=None, which=None):
    """cvxpy problem for the scaled data, bounded-real lemma in ``μ = γ²`` form, with
    one ``Q`` and ``Y`` common to every vertex.

    ``vertices`` is a list of ``(A, B1, B2, C1, D12)`` (scaled); ``constraints_s[k]``
    the list over vertices of the scaled ``(c, d, bound)`` of constraint ``k``.
    ``which`` selects a subset of constraints (for infeasibility diagnosis); ``gamma``
    fixes γ (feasibility).  Returns ``(problem, Q, Y, μ)``.
    """
    import cvxpy as cp

    As0, _, B2s0, _, _ = vertices[0]
    n, m = As0.shape[0], B2s0.shape[1]
    Q = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    mu = cp.Variable() if gamma is None else gamma**2
    cons = [Q >> _EPS * np.eye(n)]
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
        cons.append(_sym(brl) << -_EPS * np.eye(n + nw + nz))
        if pole_region is not None:
            if pole_region.decay > 0:
                cons.append(_sym(AQ + AQ.T + 2 * pole_region.decay * Q) << -_EPS * np.eye(n))
            if pole_region.damping > 0:
                th = np.arccos(np.clip(pole_region.damping, 0.0, 1.0))
                sn, cs = np.sin(th), np.cos(th)
                cone = cp.bmat([[sn * (AQ + AQ.T), cs * (AQ - AQ.T)],
                                [cs * (AQ.T - AQ), sn * (AQ + AQ.T)]])
                cons.append(_sym(cone) << -_EPS * np.eye(2 * n))
    chosen = range(len(constraints_s)) if which is None else which
    for k in chosen:
        for c, d, bound in constraints_s[k]:
            row = c[None, :] @ Q + d[None, :] @ Y
            cons.append(_sym(cp.bmat([[np.array([[bound]]), row], [row.T, Q]])) >> 0)
    objective = cp.Minimize(mu) if gamma is None else cp.Minimize(0)
    return cp.Problem(objective, cons), Q, Y, mu


def _constraint_rows(plant, gp, constraints, P, t, su):
    """Scaled (c, d, s_max²/E) of each peak constraint."""
    out = []
    controls = list(gp.controls)
    iw = [plant.input_labels.index(n) for n in gp.disturbances if n in plant.input_labels]
    iu = [plant.input_labels.index(n) for n in controls]
    C, D = np.asarray(plant.C, float), np.asarray(plant.D, float)
    for con in constraints:
        names = controls if con.signal == "force" else [con.signal]
        for name in names:
            c = np.zeros(gp.n_plant + (gp.n - gp.n_plant))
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
            # normalised: |s| <= s_max  <=>  [[1, r Q + q Y], [*, Q]] >= 0 with
            # (r, q) = sqrt(E) / s_max * (c, d): every row is O(1) in the LMI
            k = np.sqrt(con.energy) / con.limit
            out.append(((c @ P.T) * t * k, d * su * k, 1.0, name, con))
    return out



# ----------------------------------------------------- deflection coordinates
def _road_vel_name(name: str) -> str:
    """``road`` -> ``road_vel``, ``road_fl`` -> ``road_vel_fl``."""
    return "road_vel" if name == "road" else "road_vel_" + name[len("road_"):]


def _deflection_form(p: control.StateSpace, disturbances, watched) -> control.StateSpace:
    """The displacement-input plant in deflection coordinates.

    With ``x̃ = x + A⁻¹ B_r r`` (the deviation from the passive car's static state on
    the road), ``dx̃/dt = A x̃ + B_u u + A⁻¹ B_r ṙ`` and every output is
    ``y = C x̃ + G0 r + D_u u`` (``G0`` the road-to-output DC gain): the road enters
    through its velocity, named ``road_vel_<c>``, as in the velocity-input form.  The
    ``G0 r`` term (zero for accelerations and forces, and for travel and tyre
    deflection on a level road) is the static state on a warped road; outputs are
    measured from it.  ``watched`` (performance and constrained outputs) that follow
    a level road step statically (absolute heights) are refused.
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (p.A, p.B, p.C, p.D))
    road_idx = road_displacement_inputs(p)
    G0 = road_dc_gain(p, road_idx)
    bad = static_road_followers(p, watched, road_idx, G0)
    if bad:
        raise ValueError(
            f"performance/constraint signals {bad} follow a road step statically (absolute "
            "heights), so a controller that keeps them small must hold a static force "
            "after every step; use deflections (travel, tyre_defl), velocities or "
            "accelerations instead, or pass coordinates='absolute' to regulate absolute "
            "height on purpose")
    Bn, names = B.copy(), list(p.input_labels)
    for i in road_idx:
        Bn[:, i] = np.linalg.solve(A, B[:, i])
        names[i] = _road_vel_name(names[i])
    Dn = D.copy()
    Dn[:, road_idx] = 0.0
    return control.ss(A, Bn, C, Dn, inputs=names, outputs=list(p.output_labels),
                      states=list(p.state_labels), name=f"{p.name}_deflection")


# ---------------------------------------------------------------- public API
def _plant_list(plant) -> list:
    """One plant, or a non-empty sequence of plants with identical signal names."""
    if isinstance(plant, control.StateSpace):
        return [plant]
    try:
        plants = list(plant)
    except TypeError:
        raise TypeError(f"plant must be a control.StateSpace or a sequence of them, got "
                        f"{type(plant).__name__}") from None
    if not plants:
        raise ValueError("an empty sequence of plants: give at least one (the polytope's "
                         "vertices)")
    for k, p in enumerate(plants):
        if not isinstance(p, control.StateSpace):
            raise TypeError(f"plant {k} is a {type(p).__name__}, not a control.StateSpace")
        for what in ("input_labels", "output_labels", "state_labels"):
            if list(getattr(p, what)) != list(getattr(plants[0], what)):
                raise ValueError(f"plant {k} has {what} {list(getattr(p, what))}, plant 0 has "
                                 f"{list(getattr(plants[0], what))}: the vertices of a polytope "
                                 "must have identical signals")
    return plants


def _common_reduction(gps_full, extras):
    """Silent-integrator projection of the first vertex, checked to be exact at all."""
    gp0, P, notes = remove_silent_integrators(gps_full[0], extras[0])
    gps = [gp0]
    if P.shape[0] == P.shape[1]:
        return list(gps_full), P, notes
    removed = np.eye(P.shape[1]) - P.T @ P
    for k, g in enumerate(gps_full[1:], start=1):
        outs = g.C1 if extras[k] is None else np.vstack([g.C1, extras[k]])
        if np.abs(g.A @ removed).max() > 1e-9 * max(1.0, np.abs(g.A).max()) or \
                np.abs(outs @ removed).max() > 1e-7 * max(1.0, np.abs(outs).max()):
            raise InfeasibleDesignError(
                f"vertex {k} does not share vertex 0's silent mode at s = 0, so no common "
                "reduced model exists; use displacement-input plants")
        gps.append(GeneralizedPlant(
            P @ g.A @ P.T, P @ g.B1, P @ g.B2, g.C1 @ P.T, g.D11, g.D12, states=gp0.states,
            disturbances=g.disturbances, controls=g.controls, performance=g.performance,
            n_plant=gp0.n_plant, notes=g.notes))
    return gps, P, notes


def hinf_state_feedback(plant, disturbances, performance: dict,
                        controls=None, constraints=None, pole_region: PoleRegion | None = None,
                        scale: bool = True, name: str = "hinf",
                        coordinates: str = "deflection") -> HinfDesign:
    """H-infinity state feedback by LMIs (see module docstring), for one plant or,
    robustly, for a polytope of plants.

    Parameters
    ----------
    plant : control.StateSpace or sequence of control.StateSpace
        Named plant; usually the velocity form (``road="velocity"``) with tyre
        deflection as a state.  A sequence of plants with identical signals (the
        vertices of a polytope, e.g. the car at curb and at gross mass) gives a
        robust design: one gain ``K`` and one Lyapunov matrix ``Q`` satisfy the
        bounded-real lemma (and every constraint and pole region) at every vertex.
        The LMI is affine in ``(A, B1, B2, C1, D12)``, so the certificate holds for
        every plant in the convex hull of the vertices' matrices: for every value
        between the vertices when the matrices are affine (or multi-affine, over a
        box) in the uncertain quantities -- e.g. masses through their reciprocals
        (``1/sprung_mass``), stiffness and damping directly.  When they are not (a
        mass inside a non-diagonal mass matrix, a speed-dependent delay) the bound is
        certified at the vertices only and must be checked on a grid
        (:func:`suspctl.robust.worst_norm`).
    disturbances : list of str
        Disturbance inputs (e.g. ``["road_vel"]``).
    performance : dict
        ``{signal: weight}``, static weights (e.g. ``{"heave_acc": 1.0, "force": 1e-3}``).
    controls : list of str, optional
        Actuators (default all ``force*`` inputs).
    constraints : list of PeakConstraint, optional
        Imposed at every vertex.
    pole_region : PoleRegion, optional
    scale : bool
        Scale states and forces before building the LMI (default True; one common
        scaling, from the first vertex).
    coordinates : {"deflection", "absolute"}
        Only matters for displacement-input plants (inputs ``road``/``road_<c>``).
        ``"deflection"`` (default): design on the deviation from the passive car's
        static state on the road, ``x̃ = x + A⁻¹ B_r r`` -- the coordinates of the
        velocity-input form, without its road-warp integrator -- with the road
        disturbances entering as their velocities (``road_<c>`` is designed as
        ``road_vel_<c>``: γ is a road-velocity-to-performance norm and a
        constraint's ``energy`` bounds ``||ṙ||₂²`` [m²/s], as on the velocity
        form).  The law ``u = K x̃`` is built from named outputs (travel, tyre
        deflection, velocities; :func:`~suspctl.design.lqr.road_invariant_sensors`),
        so after any road step the loop returns to zero travel with zero static force
        (on a warped road, to the passive car's static deflections).  Signals that
        follow a level road step statically (absolute heights) are refused.
        ``"absolute"``: state feedback on the absolute positions with the road
        displacements as disturbances (γ a road-displacement norm); the loop then
        holds a static force after a road step.

    Returns
    -------
    HinfDesign
        ``gamma_lmi`` is the certified bound (worst case over the vertices),
        ``gamma_achieved`` the worst achieved norm over the given plants,
        ``vertex_gammas`` each plant's achieved norm; ``plant``/``closed_loop`` are of
        the first plant, ``peaks`` the worst case over the vertices.
    """
    if coordinates not in ("deflection", "absolute"):
        raise ValueError(f"coordinates = {coordinates!r}: must be 'deflection' (design on "
                         "deflections; the default) or 'absolute' (absolute positions)")
    originals = _plant_list(plant)
    disturbances = [disturbances] if isinstance(disturbances, str) else list(disturbances)
    road_names = [originals[0].input_labels[i] for i in road_displacement_inputs(originals[0])]
    deflection = coordinates == "deflection" and bool(road_names)
    if deflection:
        watched = list(performance) + [c.signal for c in (constraints or [])]
        plants = [_deflection_form(p, disturbances, watched) for p in originals]
        design_disturbances = [_road_vel_name(d) if d in road_names else d
                               for d in disturbances]
    else:
        plants, design_disturbances = originals, disturbances
    for w in performance.values():
        if not isinstance(w, (int, float, np.floating)):
            raise ValueError("state feedback takes static performance weights; use "
                             "hinf_output_feedback for transfer-function weights")
    timings = {}
    t0 = time.perf_counter()
    gps_full = [generalized_plant(p, design_disturbances, performance, controls)
                for p in plants]
    gp_full = gps_full[0]
    constraints = list(constraints or [])
    # constraint outputs must not see a silent integrator either
    extras = []
    for p, g in zip(plants, gps_full):
        probe = _constraint_rows(p, g, constraints, np.eye(g.n), np.ones(g.n),
                                 np.ones(len(g.controls)))
        extras.append(np.array([c for c, *_ in probe]).reshape(-1, g.n) if probe else None)
    gps, P, notes = _common_reduction(gps_full, extras)
    gp = gps[0]
    t, su = _scaling(gp, scale)
    scaled = [_scaled(g, t, su) for g in gps]
    vertices = [(sc["A"], sc["B1"], sc["B2"], sc["C1"], sc["D12"]) for sc in scaled]
    rows_s = [_constraint_rows(p, g, constraints, P, t, su) for p, g in zip(plants, gps_full)]
    cons_s = [[rows[k][:3] for rows in rows_s] for k in range(len(rows_s[0]))]
    labels = [lab for *_, lab, _ in rows_s[0]]
    prob, Q, Y, g = _lmi_problem(vertices, gp.D11, cons_s, pole_region)
    timings["build_s"] = time.perf_counter() - t0
    what = "H-infinity state-feedback LMI" + (f" ({len(plants)} vertices)" if len(plants) > 1
                                              else "")
    total = _solve(prob, what)
    # cvxpy's own split of the call: canonicalisation ("compile") and the solver's time
    timings["compile_s"] = float(getattr(prob, "compilation_time", None) or float("nan"))
    stats = getattr(prob, "solver_stats", None)
    timings["solve_s"] = float(stats.solve_time) if stats is not None and stats.solve_time \
        is not None else total
    status = prob.status
    if status in ("infeasible", "infeasible_inaccurate") and constraints:
        _diagnose(vertices, gp.D11, cons_s, pole_region, labels)
    checked = status == "optimal_inaccurate" and Q.value is not None and \
        _certificate_holds(vertices, gp.D11, Q.value, Y.value, float(g.value))
    if status != "optimal" and not checked:
        raise SolverError(
            f"the H-infinity LMI solved to status {status!r}, which is not a result; "
            "check the plant for uncontrollable unstable modes or rescale the weights")
    if checked:
        notes = notes + ["the solver reported 'optimal_inaccurate'; the bounded-real "
                         "inequality was verified a posteriori at every vertex (eigenvalues) "
                         "and the peaks from the closed-loop Gramian"]
    Qv, Yv = Q.value, Y.value
    gamma = float(np.sqrt(g.value)) * (1 + _INACCURATE_MARGIN if checked else 1.0)
    K_scaled = Yv @ np.linalg.inv(Qv)
    K_red = (su[:, None] * K_scaled) / t[None, :]
    K_phys = K_red @ P  # on the plant's (and weights') states
    t3 = time.perf_counter()
    norms = [hinf_norm(gi.closed_loop_state_feedback(K_red)) for gi in gps]
    timings["verify_s"] = time.perf_counter() - t3
    worst = int(np.argmax([a for a, _ in norms]))
    achieved, w_peak = norms[worst]
    exact = not constraints and pole_region is None and len(plants) == 1
    if achieved > gamma * (1 + 1e-3):
        raise NormMismatchError(
            f"the LMI claims gamma = {gamma:.6g} but the closed loop achieves "
            f"{achieved:.6g}" + (f" on vertex {worst}" if len(plants) > 1 else "") +
            " (independent Hamiltonian computation); not trusting the LMI")
    peaks = {}
    for p, g_full, gi in zip(plants, gps_full, gps):
        rows = _constraint_rows(p, g_full, constraints, P, np.ones(gi.n),
                                np.ones(len(gi.controls)))
        for sig, pk in worst_case_peaks(gi, K_red, rows).items():
            if sig not in peaks or pk["worst_case"] > peaks[sig]["worst_case"]:
                peaks[sig] = pk
    over = [sig for sig, pk in peaks.items() if pk["worst_case"] > pk["limit"] * (1 + 1e-6)]
    if over:
        raise SolverError(f"the LMI's controller exceeds the limit of {', '.join(over)} "
                          "(exact worst-case peak from the closed-loop Gramian); the solve "
                          f"({status}) is not trusted")
    K_plant = K_phys[:, :gp_full.n_plant]
    if deflection:
        # u = K x̃ = K M y_s from travel, tyre deflection and velocities (road-invariant)
        full = originals[0]
        sensors, M = road_invariant_sensors(full)
        for k, p in enumerate(originals[1:], start=1):
            s_k, M_k = road_invariant_sensors(p)
            if s_k != sensors or not np.allclose(M_k, M, rtol=1e-9,
                                                 atol=1e-12 * float(np.abs(M).max())):
                raise InfeasibleDesignError(
                    f"vertex {k} maps its sensors to deflection coordinates differently "
                    "from vertex 0, so one gain on x̃ is not one controller; use "
                    "velocity-input plants (road='velocity') or coordinates='absolute'")
        controller = static_controller(K_plant @ M, sensors, list(gp.controls), name)
    else:
        # the physical controller: static gain on the plant's states
        full = with_state_outputs(plants[0])
        sensors = state_signal_names(plants[0])
        controller = static_controller(K_plant, sensors, list(gp.controls), name)
    loop = close_loop(full, controller, name=f"{name}_closed")
    lam = np.linalg.eigvals(np.asarray(loop.A))
    if lam.real.max() > 1e-9 * max(1.0, np.abs(lam).max()):
        raise SolverError(f"the H-infinity closed loop is unstable (pole {lam[np.argmax(lam.real)]:.4g})")
    # the loop built from named signals has the poles the LMI designed (second route)
    designed = np.linalg.eigvals(gp.A + gp.B2 @ K_red)
    gap = max(np.abs(lam - z).min() / max(1.0, abs(z)) for z in designed)
    if gap > 1e-6:
        raise SolverError(f"the controller built from {', '.join(sensors[:4])}... does not "
                          f"close the loop the LMI designed (pole mismatch {gap:.3g})")
    robust_note = [] if len(plants) == 1 else [
        f"robust design over {len(plants)} vertices (one gain, one Lyapunov matrix): "
        f"certified gamma {gamma:.4g} for every plant in the convex hull of the vertices' "
        f"matrices; worst achieved at a vertex {achieved:.4g} (vertex {worst})"]
    info = {
        "disturbances": list(disturbances), "design_disturbances": design_disturbances,
        "coordinates": "deflection" if deflection else
        ("absolute" if road_names else "deflection (velocity-input plant)"),
        "performance": dict(performance),
        "constraints": [c.__dict__ for c in constraints],
        "pole_region": None if pole_region is None else pole_region.__dict__,
        "conditioning_raw": _conditioning(gp.A, gp.B1, gp.B2, gp.C1, gp.D12),
        "conditioning_scaled": _conditioning(*vertices[0]),
        "cond_Q": float(np.linalg.cond(Qv)),
        "solver_status": status, "vertices": len(plants),
        "notes": notes + robust_note + ([] if exact or len(plants) > 1 else [
            f"multi-objective design (common Lyapunov matrix): the LMI's gamma "
            f"{gamma:.4g} is a guaranteed bound, the closed loop achieves {achieved:.4g} "
            f"(conservatism x{gamma / achieved:.2f})"]),
        "measurability": "full-state feedback: every plant state must be measured or "
                         "estimated (tyre deflection needs an observer)",
    }
    if deflection:
        info["notes"] = info["notes"] + [
            f"designed on deflection coordinates: disturbances {', '.join(disturbances)} "
            f"enter as their velocities ({', '.join(design_disturbances)}), so gamma is a "
            "road-velocity norm and the constraint energies bound ||road velocity||^2 "
            "[m^2/s]; the controller acts on travel, tyre deflection and velocities, "
            "so a road step leaves no static travel or force"]
        info["measurability"] = ("static gain on " + ", ".join(sensors) + " (tyre "
                                 "deflection needs an observer)")
    return HinfDesign(
        name=name, plant=full, controller=controller, closed_loop=loop,
        gains={"K": K_phys[:, :gp_full.n_plant]}, sensors=tuple(sensors),
        actuators=tuple(gp.controls), info=info, gamma_lmi=gamma, gamma_achieved=achieved,
        peak_frequency_hz=w_peak / (2 * np.pi), generalized=gp, K_reduced=K_red,
        timings=timings, peaks=peaks, vertex_gammas=tuple(float(a) for a, _ in norms),
    )


def worst_case_peaks(gp: GeneralizedPlant, K: np.ndarray, rows) -> dict:
    """Exact worst-case peak of each constrained signal of the loop ``u = K x``.

    For disturbances of energy ``||w||₂² <= E`` the largest ``|s(t)|`` of
    ``s = (c + d K) x`` is ``sqrt(E · (c + d K) W (c + d K)')`` with ``W`` the
    controllability Gramian of the closed loop (``A_cl W + W A_cl' + B1 B1' = 0``).
    ``rows`` are the unscaled ``(r, q, _, name, constraint)`` of
    :func:`_constraint_rows`, normalised by ``sqrt(E) / limit``.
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


_INACCURATE_MARGIN = 1e-6  # γ inflation under which an inaccurate solve is re-verified


def _certificate_holds(vertices, D11, Q, Y, mu) -> bool:
    """A-posteriori check of the bounded-real inequality (μ form) at every vertex,
    with ``μ`` inflated by ``2·_INACCURATE_MARGIN``, from the solver's ``Q, Y``."""
    Q = 0.5 * (Q + Q.T)
    if np.linalg.eigvalsh(Q).min() <= 0:
        return False
    mu = mu * (1 + _INACCURATE_MARGIN) ** 2
    for A, B1, B2, C1, D12 in vertices:
        AQ = A @ Q + B2 @ Y
        nw, nz = B1.shape[1], C1.shape[0]
        M = np.block([[AQ + AQ.T, B1, Q @ C1.T + Y.T @ D12.T],
                      [B1.T, -np.eye(nw), D11.T],
                      [C1 @ Q + D12 @ Y, D11, -mu * np.eye(nz)]])
        if np.linalg.eigvalsh(0.5 * (M + M.T)).max() >= 0:
            return False
    return True


def _diagnose(vertices, D11, cons_s, pole_region, labels):
    """Which constraints are infeasible on their own; raise naming them."""
    alone = []
    for k in range(len(cons_s)):
        prob, *_ = _lmi_problem(vertices, D11, cons_s, pole_region, which=[k])
        try:
            _solve(prob, "feasibility check")
        except SolverError:
            alone.append(labels[k])
            continue
        if prob.status != "optimal":
            alone.append(labels[k])
    if alone:
        raise InfeasibleDesignError(
            "no controller meets these constraints for the stated disturbance energy; "
            f"infeasible on their own: {', '.join(alone)} (raise the limits or lower the "
            "energy bound)")
    raise InfeasibleDesignError(
        "the constraints are feasible one at a time but not together: "
        f"{', '.join(labels)} (relax one of them)")


# ---------------------------------------------------------------- cross-checks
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


def riccati_gamma(gp: GeneralizedPlant, rtol: float = 1e-6, upper: float | None = None) -> float:
    """Optimal state-feedback γ by bisection on the H-infinity Riccati equation
    (needs ``D11 = 0`` and ``D12' D12 > 0``).

    For γ above the optimum,
    ``A'X + XA + C1'C1 - (XB2 + C1'D12) R⁻¹ (B2'X + D12'C1) + γ⁻² X B1 B1' X = 0``
    has a stabilising solution ``X >= 0`` (:func:`scipy.linalg.solve_continuous_are`
    with the indefinite weight ``diag(D12'D12, -γ² I)``).  The same γ is the
    full-information optimum, so it is a lower bound for any output feedback.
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


def riccati_gamma_output(gp: GeneralizedPlant, rtol: float = 1e-6,
                         upper: float | None = None) -> float:
    """Optimal output-feedback γ by bisection on the two H-infinity Riccati
    equations (Doyle, Glover, Khargonekar & Francis 1989; needs ``D11 = 0``,
    ``D12' D12 > 0``, ``D21 D21' > 0``).

    γ is achievable exactly when the control Riccati equation (as in
    :func:`riccati_gamma`) and its dual, the filter equation
    ``AY + YA' + B1B1' - (YC' + S) R⁻¹ (CY + S') = 0`` with ``C = [C2; C1]``,
    ``R = diag(D21 D21', -γ² I)``, ``S = [B1 D21', 0]``, have stabilising solutions
    ``X, Y >= 0`` with spectral radius ``ρ(XY) < γ²``.  Independent of any LMI solver.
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

    Returns ``{"bound", "frequency_hz", "tyre_damping_ignored"}``.
    """
    kt, mu, ms = params.tyre_stiffness, params.unsprung_mass, params.sprung_mass
    w = np.sqrt(kt / mu)
    return {"bound": float(weight * kt / (ms * w)), "frequency_hz": float(w / (2 * np.pi)),
            "tyre_damping_ignored": float(params.tyre_damping)}


def hinfsyn_check(gp: GeneralizedPlant, noise: float = 1e-4, gamma: float | None = None) -> dict:
    """Cross-check with SLICOT (slycot): the full-information problem
    ``y = x + noise·n`` (a regular D21 is needed).  Returns the γ reported and the
    norm the controller achieves (independently computed).

    With ``gamma=None``, ``control.hinfsyn`` searches for the optimal γ itself (its
    bisection stops on closed-loop stability and can end far from the optimum on
    badly scaled plants: compare the achieved norm, not the reported γ).  With a
    ``gamma`` (e.g. 1.001 × the LMI's), SLICOT's ``sb10ad`` computes a controller at
    that level (``job=4``), whose achieved norm must not exceed it.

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
