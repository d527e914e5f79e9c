"""State-feedback H-infinity synthesis by LMIs, every result checked independently.

The synthesis (cvxpy + clarabel) takes the time-domain constraints real suspensions
have.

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
:mod:`.scheduled`.

Numerics (:mod:`.lmi`): states are balanced (diagonal similarity from
:func:`scipy.linalg.matrix_balance`) and forces scaled to unit input columns before
the LMI is built; results are mapped back to SI units.  The solver's status is read
by the one rule of :mod:`.lmi` (:func:`~.lmi.solve_verified`): an inaccurate solve is
retried with other settings until it is a result (optimal, or ``optimal_inaccurate``
with the inequality verified a posteriori) or a certified verdict, else it raises
:class:`~suspctl.errors.SolverError`; certified infeasible constraints raise
:class:`~suspctl.errors.InfeasibleDesignError` naming the constraints that cannot be
met.  The γ of every design is compared with the H-infinity norm its closed loop
actually achieves, computed independently (:func:`suspctl.analysis.norms.hinf_norm`);
an achieved norm above the bound by more than 1e-3 relative raises
:class:`~suspctl.errors.NormMismatchError` (below it is the expected case).  The exact
worst-case peak of each constrained signal, ``sqrt(E · c_cl W c_cl')`` with the
closed-loop Gramian ``W``, is reported beside its limit (``StateFeedbackHinfDesign.peaks``).
An unstable closed loop raises :class:`~suspctl.errors.UnstableSystemError`.  The
independent cross-checks (Riccati bisections, SLICOT, the quarter car's invariant
point) are in :mod:`.checks`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import control
import numpy as np

from ...analysis.norms import hinf_norm
from ...closedloop import close_loop, state_signal_names, with_state_outputs
from ...errors import (
    InfeasibleDesignError,
    NormMismatchError,
    SolverError,
    UnstableSystemError,
    unknown,
)
from ...plants.silent import silent_modes
from ..lqr import (
    road_dc_gain,
    road_displacement_inputs,
    road_invariant_sensors,
    static_road_followers,
)
from ..result import DesignResult, static_controller
from .checks import worst_case_peaks
from .generalised import GeneralisedPlant, common_reduction, generalised_plant
from .lmi import (
    INACCURATE_MARGIN,
    certificate_holds,
    conditioning,
    diagnose_infeasibility,
    peak_constraint_rows,
    scaled_matrices,
    scaling,
    solve_verified,
    state_feedback_lmi,
    vertex_plants,
)

__all__ = ["PeakConstraint", "PoleRegion", "HinfDesign", "StateFeedbackHinfDesign",
           "hinf_state_feedback"]


@dataclass(frozen=True)
class PeakConstraint:
    """``|signal(t)| <= limit`` for every disturbance of energy ``<= energy``.

    Attributes
    ----------
    signal : str
        A plant output without feedthrough from the disturbances (e.g. ``travel``,
        ``tyre_defl``), an actuator, or ``"force"`` (every actuator).
    limit : float
        The bound on ``|signal|``, in the signal's SI unit (m, N, ...).
    energy : float
        The bound on the disturbances' energy ``||w||₂²`` (for road velocity [m²/s]).
    label : str
        Optional name for reports.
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
    """Region the closed-loop poles must lie in.

    Attributes
    ----------
    decay : float
        Minimum decay rate [1/s]: ``Re(s) <= -decay`` (0: no constraint).
    damping : float
        Minimum damping ratio, a cone around the negative real axis (0: none).
    """

    decay: float = 0.0
    damping: float = 0.0


@dataclass(frozen=True, kw_only=True)
class HinfDesign(DesignResult):
    """An H-infinity design (state or output feedback).

    Attributes
    ----------
    name, plant, controller, closed_loop, gains, sensors, actuators, info, timings
        As in :class:`~suspctl.design.DesignResult`; ``timings["wall_s"]`` is the
        whole design [s].
    gamma_lmi : float
        The LMI's certified bound on the H-infinity norm ``w -> z`` (the worst case
        over the vertices of a robust design).
    gamma_achieved : float
        The norm the closed loop actually has (independently computed; the worst
        over the vertices).
    peak_frequency_hz : float
        Frequency [Hz] at which ``gamma_achieved`` is reached.
    generalised : GeneralisedPlant
        The generalised plant the LMI was solved on (after the silent-integrator
        reduction).
    """

    gamma_lmi: float
    gamma_achieved: float
    peak_frequency_hz: float
    generalised: GeneralisedPlant


@dataclass(frozen=True, kw_only=True)
class StateFeedbackHinfDesign(HinfDesign):
    """An H-infinity state feedback (:func:`hinf_state_feedback`): a static gain.

    Attributes
    ----------
    name, plant, controller, closed_loop, gains, sensors, actuators, info, timings
        As in :class:`~suspctl.design.DesignResult`; ``gains["K"]`` acts on the
        ``sensors``.
    gamma_lmi, gamma_achieved, peak_frequency_hz, generalised
        As in :class:`HinfDesign`.
    K_reduced : ndarray
        The gain on the states of ``generalised`` [N per state unit] (the LMI's
        ``Y Q⁻¹`` in physical units).
    peaks : dict
        ``{signal: {"limit", "worst_case", "energy"}}`` of each constrained signal:
        its limit, its exact worst-case peak over every disturbance of energy
        ``<= energy`` (``sqrt(E · c_cl W c_cl')``, ``W`` the closed loop's
        controllability Gramian) in the signal's SI unit, and that energy bound;
        empty without constraints.
    vertex_gammas : tuple of float
        The achieved norm on each plant of the design (one for a single plant).
    """

    K_reduced: np.ndarray
    peaks: dict
    vertex_gammas: tuple


def _central_controller(matrices, gp: GeneralisedPlant, margin: float):
    """The central H-infinity state feedback at ``(1 + margin)`` times the Riccati
    optimum, on the scaled ``(A, B1, B2, C1, D12)``: ``(K_scaled, gamma, status)``."""
    import dataclasses

    import scipy.linalg

    from .checks import _stabilising_care, riccati_gamma

    A, B1, B2, C1, D12 = matrices
    gs = dataclasses.replace(gp, A=A, B1=B1, B2=B2, C1=C1, D12=D12)
    try:
        g_opt = riccati_gamma(gs, rtol=1e-3)
    except ValueError as err:
        raise InfeasibleDesignError(f"method='riccati': {err}") from err
    g_opt = _refined_optimum(A, B1, B2, C1, D12, g_opt)
    gamma = g_opt * (1 + margin)
    R1 = D12.T @ D12
    R = scipy.linalg.block_diag(R1, -gamma**2 * np.eye(B1.shape[1]))
    S = np.hstack([C1.T @ D12, np.zeros((A.shape[0], B1.shape[1]))])
    X = _stabilising_care(A, np.hstack([B2, B1]), C1.T @ C1, R, S)
    if X is None:
        raise SolverError(f"no stabilising H-infinity Riccati solution at gamma = {gamma:.6g} "
                          f"(1 + {margin:g} times the bisection's {g_opt:.6g}); raise "
                          "gamma_margin")
    return -np.linalg.solve(R1, B2.T @ X + D12.T @ C1), float(gamma), "riccati"


def _refined_optimum(A, B1, B2, C1, D12, g0: float) -> float:
    """The Riccati optimum to round-off: the root of the smallest eigenvalue of
    ``U1'U2`` (``[U1; U2]`` an orthonormal basis of the Hamiltonian's stable subspace,
    ``X = U2 U1⁻¹``), which crosses zero where ``X`` stops being positive.

    The bisection's feasibility test (a Riccati solve, residual and sign checks)
    flips within ~1e-5 of the optimum wherever round-off lands; this function is
    smooth there, so Brent's method finds one γ*.  Where the Hamiltonian has
    eigenvalues on the imaginary axis (below the optimum; also those round-off sorts
    into the left half, seen by a stable subspace that is not Lagrangian) the function
    is -1, so an optimum where eigenvalues reach the axis is found as that step.  Returns
    ``g0`` when no sign change is bracketed near it."""
    import scipy.linalg
    import scipy.optimize

    n = A.shape[0]
    R1i = np.linalg.inv(D12.T @ D12)
    Ah = A - B2 @ R1i @ D12.T @ C1
    Qh = C1.T @ (np.eye(C1.shape[0]) - D12 @ R1i @ D12.T) @ C1

    def lowest(g):
        H = np.block([[Ah, -(B2 @ R1i @ B2.T - B1 @ B1.T / g**2)], [-Qh, -Ah.T]])
        try:
            T, Z, sdim = scipy.linalg.schur(H, sort="lhp")
        except np.linalg.LinAlgError:  # eigenvalues on the imaginary axis (sorting fails)
            return -1.0
        if sdim != n:  # eigenvalues on the imaginary axis: below the optimum
            return -1.0
        lam = np.linalg.eigvals(T)
        M = Z[:n, :n].T @ Z[n:, :n]
        # eigenvalues on the imaginary axis that round-off sorted into the left half (a
        # frequency-weighted channel's optimum is where they reach the axis): the
        # subspace is then not Lagrangian (U1'U2 not symmetric) and gives no X
        if np.abs(lam.real).min() <= 1e-8 * np.abs(lam).max() or \
                np.abs(M - M.T).max() > 1e-8 * max(np.abs(M).max(), 1e-300):
            return -1.0
        return float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())

    for width in (2e-3, 1e-2, 5e-2):
        a, b = g0 * (1 - width), g0 * (1 + width)
        fa, fb = lowest(a), lowest(b)
        if fa < 0 < fb:
            return float(scipy.optimize.brentq(lowest, a, b, xtol=1e-15 * g0, rtol=1e-15))
    return g0


def _weighted_signals(p: control.StateSpace, performance: dict):
    """``[(signal, weight B column)]`` of the frequency-weighted performance signals
    (plant outputs), in the order :func:`~.generalised.generalised_plant` gives their
    weights' states."""
    out = []
    for sig, w in performance.items():
        if isinstance(w, (int, float, np.floating)):
            continue
        if sig not in p.output_labels:
            raise ValueError(f"a frequency weight on {sig!r}: weight plant outputs only "
                             "(an accelerometer's signal, say), not control inputs")
        out.append((sig, np.asarray(control.ss(w).B, dtype=float)[:, 0]))
    return out


def _weighted_controller(K: np.ndarray, gp: GeneralisedPlant, weighted, M: np.ndarray,
                         sensors, name: str) -> control.StateSpace:
    """The physical controller of a state feedback ``u = K [x; x_w]`` on the plant's
    states ``x = M y`` (``y`` the ``sensors``) and the frequency weights' states ``x_w``.

    Without weight states it is the static gain ``K M``.  With them the controller
    carries the weights as its own states, each driven by its measured signal (the
    plant output it weights, e.g. ``heave_acc`` from an accelerometer), as in the
    generalised plant: ``x_w' = A_w x_w + B_w s``, so ``u = K_x M y + K_w x_w`` closes
    exactly the loop ``A + B2 K`` of the generalised plant, the controller's own
    dynamics are the (stable) weights, and on a car whose force differs from the
    command (lag, saturation) the weights see the real signal.  ``weighted`` is
    ``[(signal, B_w)]`` in the order of the weights' states.
    """
    n = gp.n_plant
    Kx, Kw = K[:, :n], K[:, n:]
    if gp.n == n:
        return static_controller(Kx @ M, list(sensors), list(gp.controls), name)
    Aww = gp.A[n:, n:]
    Bs = np.zeros((Aww.shape[0], len(weighted)))
    start = 0
    for k, (_sig, bw) in enumerate(weighted):
        Bs[start:start + len(bw), k] = bw
        start += len(bw)
    inputs = list(sensors) + [sig for sig, _ in weighted]
    B = np.hstack([np.zeros((Aww.shape[0], len(sensors))), Bs])
    D = np.hstack([Kx @ M, np.zeros((Kx.shape[0], len(weighted)))])
    return control.ss(Aww, B, Kw, D, inputs=inputs, outputs=list(gp.controls),
                      states=list(gp.states[n:]), name=name)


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


def _lmi_setup(model, disturbances, performance, controls, constraints, scale, coordinates,
               dynamic_weights=False):
    """The data of the state-feedback LMI (shared by :func:`hinf_state_feedback` and
    :mod:`.limited`): the plants in design coordinates, their generalised plants
    before and after the common silent-integrator reduction, the scaling, the scaled
    vertices and the scaled constraint rows."""
    from types import SimpleNamespace

    originals = vertex_plants(model)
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
    dynamic = [k for k, w in performance.items() if not isinstance(w, (int, float, np.floating))]
    if dynamic and not dynamic_weights:
        raise ValueError(
            f"frequency weights on {dynamic} need the central Riccati controller "
            "(hinf_state_feedback(..., method='riccati')) or hinf_output_feedback: the "
            "minimum-gamma LMI's optimum on weight states is reached only by unbounded "
            "gains; use static weights here")
    gps_full = [generalised_plant(p, design_disturbances, performance, controls)
                for p in plants]
    gp_full = gps_full[0]
    for g in gps_full:
        # a weight's states must be rebuilt by the controller from what it measures
        # (the plant's states and its own force), so the disturbances must not reach them
        if g.n > g.n_plant and np.abs(g.B1[g.n_plant:]).max() > 0.0:
            raise ValueError(
                f"the frequency-weighted signals {dynamic} feed the disturbances straight "
                "through, so a state feedback cannot rebuild their weights' states; weight "
                "a strictly proper signal (e.g. an acceleration on a velocity-input or "
                "deflection-coordinate plant) or use hinf_output_feedback")
    constraints = list(constraints or [])
    # constraint outputs must not see a silent integrator either
    extras = []
    for p, g in zip(plants, gps_full):
        probe = peak_constraint_rows(p, g, constraints, np.eye(g.n), np.ones(g.n),
                                 np.ones(len(g.controls)))
        extras.append(np.array([c for c, *_ in probe]).reshape(-1, g.n) if probe else None)
    gps, P, notes = common_reduction(gps_full, extras)
    gp = gps[0]
    t, su = scaling(gp, scale)
    scaled = [scaled_matrices(g, t, su) for g in gps]
    vertices = [(sc["A"], sc["B1"], sc["B2"], sc["C1"], sc["D12"]) for sc in scaled]
    rows_s = [peak_constraint_rows(p, g, constraints, P, t, su) for p, g in zip(plants, gps_full)]
    cons_s = [[rows[k][:3] for rows in rows_s] for k in range(len(rows_s[0]))]
    labels = [lab for *_, lab, _ in rows_s[0]]
    return SimpleNamespace(
        originals=originals, disturbances=disturbances, deflection=deflection,
        road_names=road_names, plants=plants, design_disturbances=design_disturbances, gps_full=gps_full,
        gp_full=gp_full, constraints=constraints, gps=gps, P=P, notes=notes, gp=gp, t=t,
        su=su, vertices=vertices, cons_s=cons_s, labels=labels)


def hinf_state_feedback(model, disturbances, performance: dict,
                        controls=None, constraints=None, pole_region: PoleRegion | None = None,
                        scale: bool = True, name: str = "hinf",
                        coordinates: str = "deflection", method: str = "lmi",
                        gamma_margin: float = 0.05) -> StateFeedbackHinfDesign:
    """H-infinity state feedback by LMIs (see module docstring), for one plant or,
    robustly, for a polytope of plants.

    Parameters
    ----------
    model : CarModel, control.StateSpace, or a sequence of them
        The car model or named plant (:func:`suspctl.model.as_plant`); usually the
        velocity form (``road="velocity"``) with tyre deflection as a state.  A
        sequence of models or plants with identical signals (the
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
        ``{signal: weight}`` (e.g. ``{"heave_acc": 1.0, "force": 1e-3}``).  A weight is
        a number or a stable SISO ``control`` system (a frequency weight, e.g. a
        comfort band-pass); a frequency-weighted signal must not feed the disturbances
        straight through (accelerations of a velocity-input or deflection-coordinate
        plant do not), and the controller then carries the weight's states as its own
        (``gains["K_weights"]`` acts on them).  Frequency weights need
        ``method="riccati"`` (the minimum-γ LMI reaches its optimum on weight states
        only by unbounded gains).
    controls : list of str, optional
        Actuators (default all ``force*`` inputs).
    constraints : list of PeakConstraint, optional
        Imposed at every vertex.
    pole_region : PoleRegion, optional
        Decay rate and damping cone imposed on the closed-loop poles at every vertex.
    scale : bool
        Scale states and forces before building the LMI (default True; one common
        scaling, from the first vertex).
    name : str
        Name of the design (and of its controller and closed loop).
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
    method : {"lmi", "riccati"}
        ``"lmi"`` (default): minimise γ over the LMIs above.  The minimum is a flat
        set of gains (only the worst frequency is pinned), so the solver's point in
        it can move with round-off.  ``"riccati"``: the optimal γ* by bisection on
        the H-infinity Riccati equation (:func:`~suspctl.design.hinf.checks.riccati_gamma`,
        to 1e-10 relative), then the *central* controller
        ``K = -(D12'D12)⁻¹ (B2'X + D12'C1)`` of the Riccati solution ``X`` at
        ``γ = (1 + gamma_margin) γ*`` -- one controller, a smooth function of the
        problem (no constraints, pole region or vertices; needs ``D12'D12 > 0``).
    gamma_margin : float
        Relative margin above γ* of the ``"riccati"`` design (> 0; default 0.05).

    Returns
    -------
    StateFeedbackHinfDesign
        ``gamma_lmi`` is the certified bound (worst case over the vertices),
        ``gamma_achieved`` the worst achieved norm over the given plants,
        ``vertex_gammas`` each plant's achieved norm; ``plant``/``closed_loop`` are of
        the first plant, ``peaks`` the worst case over the vertices; ``timings``
        [s]: ``build_s``, ``compile_s`` (when cvxpy reports it), ``solve_s``, ``verify_s`` and ``wall_s``
        (the whole design).

    Raises
    ------
    InfeasibleDesignError
        The constraints cannot be met (naming them).
    SolverError
        Every solve attempt fails: neither optimal, nor verified a posteriori, nor
        certified infeasible (the rule of :mod:`.lmi`; the message lists the attempts).
    NormMismatchError
        The closed loop's norm exceeds the LMI's bound.
    UnstableSystemError
        The closed loop built from named signals is unstable.
    """
    t_start = time.perf_counter()
    if method not in ("lmi", "riccati"):
        raise unknown("method (minimum-gamma LMI, or the central Riccati controller)", method,
                      ("lmi", "riccati"))
    if not (np.isfinite(gamma_margin) and gamma_margin > 0):
        raise ValueError(f"gamma_margin = {gamma_margin!r}: must be finite and > 0 (e.g. 0.05)")
    if coordinates not in ("deflection", "absolute"):
        raise unknown("coordinates (design on deflections, the default, or on absolute "
                      "positions)", coordinates, ("deflection", "absolute"))
    timings = {}
    t0 = time.perf_counter()
    d = _lmi_setup(model, disturbances, performance, controls, constraints, scale,
                   coordinates, dynamic_weights=method == "riccati")
    (originals, disturbances, deflection, plants, design_disturbances, gps_full, gp_full,
     constraints, gps, P, notes, gp, t, su, vertices, cons_s, labels) = (
        d.originals, d.disturbances, d.deflection, d.plants, d.design_disturbances,
        d.gps_full, d.gp_full, d.constraints, d.gps, d.P, d.notes, d.gp, d.t, d.su,
        d.vertices, d.cons_s, d.labels)
    road_names = d.road_names
    if method == "riccati":
        if constraints or pole_region is not None or len(plants) > 1:
            raise ValueError("method='riccati' designs one plant without peak constraints "
                             "or pole region; use method='lmi' for those")
        timings["build_s"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        K_scaled, gamma, status = _central_controller(vertices[0], gp, gamma_margin)
        timings["solve_s"] = time.perf_counter() - t1
        gamma_optimal, checked, Qv = gamma / (1 + gamma_margin), False, None
        notes = notes + [f"central H-infinity controller of the Riccati solution at gamma "
                         f"= (1 + {gamma_margin:g}) x the optimum {gamma_optimal:.6g} "
                         "(bisection on the Riccati equation)"]
    else:
        prob, Q, Y, g = state_feedback_lmi(vertices, gp.D11, cons_s, pole_region)
        timings["build_s"] = time.perf_counter() - t0
        what = "H-infinity state-feedback LMI" + (f" ({len(plants)} vertices)" if len(plants) > 1
                                                  else "")
        # the module's one rule (lmi.solve_verified): optimal is a result, infeasible a
        # verdict, optimal_inaccurate a result only when the bounded-real inequality holds
        # at the returned point; anything else is retried, then a SolverError
        # (the peaks of an accepted point are checked exactly from the closed-loop Gramian)
        outcome = solve_verified(
            prob, what, verify=lambda pr: Q.value is not None and certificate_holds(
                vertices, gp.D11, Q.value, Y.value, float(g.value)))
        total = outcome.seconds
        # cvxpy's own split of the call: canonicalisation ("compile") and the solver's time
        if getattr(prob, "compilation_time", None) is not None:  # cvxpy may not report it
            timings["compile_s"] = float(prob.compilation_time)
        stats = getattr(prob, "solver_stats", None)
        timings["solve_s"] = float(stats.solve_time) if stats is not None and stats.solve_time \
            is not None and len(outcome.attempts) == 1 else total
        status = outcome.status
        if outcome.verdict == "infeasible":
            if constraints:
                diagnose_infeasibility(vertices, gp.D11, cons_s, pole_region, labels)
            raise InfeasibleDesignError(
                "the H-infinity LMI is infeasible (certified by the solver): no state feedback "
                "makes the closed loop stable with a finite norm" +
                (" inside the pole region" if pole_region is not None else "") +
                "; check the plant for uncontrollable unstable modes, or relax the pole region")
        checked = outcome.verdict == "verified"
        if checked:
            notes = notes + ["the solver reported 'optimal_inaccurate'; the bounded-real "
                             "inequality was verified a posteriori at every vertex (eigenvalues) "
                             "and the peaks from the closed-loop Gramian"]
        if len(outcome.attempts) > 1:
            notes = notes + ["LMI solve attempts: " + "; ".join(outcome.attempts)]
        Qv, Yv = Q.value, Y.value
        gamma = float(np.sqrt(g.value)) * (1 + INACCURATE_MARGIN if checked else 1.0)
        K_scaled = Yv @ np.linalg.inv(Qv)
        gamma_optimal = gamma
    K_red = (su[:, None] * K_scaled) / t[None, :]
    K_phys = K_red @ P  # on the plant's (and weights') states
    t3 = time.perf_counter()
    norms = [hinf_norm(gi.closed_loop_state_feedback(K_red)) for gi in gps]
    timings["verify_s"] = time.perf_counter() - t3
    worst = int(np.argmax([a for a, _ in norms]))
    achieved, w_peak = norms[worst]
    exact = (not constraints and pole_region is None and len(plants) == 1) or \
        method == "riccati"
    if achieved > gamma * (1 + 1e-3):
        raise NormMismatchError(
            f"the LMI claims gamma = {gamma:.6g} but the closed loop achieves "
            f"{achieved:.6g}" + (f" on vertex {worst}" if len(plants) > 1 else "") +
            " (independent Hamiltonian computation); not trusting the LMI")
    peaks = {}
    for p, g_full, gi in zip(plants, gps_full, gps):
        rows = peak_constraint_rows(p, g_full, constraints, P, np.ones(gi.n),
                                np.ones(len(gi.controls)))
        for sig, pk in worst_case_peaks(gi, K_red, rows).items():
            if sig not in peaks or pk["worst_case"] > peaks[sig]["worst_case"]:
                peaks[sig] = pk
    over = [sig for sig, pk in peaks.items() if pk["worst_case"] > pk["limit"] * (1 + 1e-6)]
    if over:
        raise SolverError(f"the LMI's controller exceeds the limit of {', '.join(over)} "
                          "(exact worst-case peak from the closed-loop Gramian); the solve "
                          f"({status}) is not trusted")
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
    else:
        # the physical controller: static gain on the plant's states (closed on the
        # plant with state outputs; the result keeps the plant the caller passed)
        full = with_state_outputs(plants[0])
        sensors = state_signal_names(plants[0])
        M = np.eye(gp_full.n_plant)
    weighted = _weighted_signals(plants[0], performance)
    controller = _weighted_controller(K_phys, gp_full, weighted, M, sensors, name)
    loop = close_loop(full, controller, name=f"{name}_closed")
    lam = silent_modes(loop).eigenvalues(loop.A)  # the road-warp integrator by structure
    if lam.real.max() > 1e-9 * max(1.0, np.abs(lam).max()):
        raise UnstableSystemError(
            f"the H-infinity closed loop is unstable (pole {lam[np.argmax(lam.real)]:.4g}): "
            "the LMI's gain does not stabilise the plant it was closed on; check the plant "
            "for uncontrollable unstable modes or rescale the weights")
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
        "conditioning_raw": conditioning(gp.A, gp.B1, gp.B2, gp.C1, gp.D12),
        "conditioning_scaled": conditioning(*vertices[0]),
        "cond_Q": None if Qv is None else float(np.linalg.cond(Qv)),
        "solver_status": status, "vertices": len(plants), "method": method,
        "gamma_optimal": gamma_optimal,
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
    timings["wall_s"] = time.perf_counter() - t_start
    return StateFeedbackHinfDesign(
        name=name, plant=full if deflection else plants[0],
        controller=controller, closed_loop=loop,
        gains={"K": K_phys[:, :gp_full.n_plant]} | (
            {"K_weights": K_phys[:, gp_full.n_plant:]} if gp_full.n > gp_full.n_plant else {}),
        sensors=tuple(sensors),
        actuators=tuple(gp.controls), info=info, gamma_lmi=gamma, gamma_achieved=achieved,
        peak_frequency_hz=w_peak / (2 * np.pi), generalised=gp, K_reduced=K_red,
        timings=timings, peaks=peaks, vertex_gammas=tuple(float(a) for a, _ in norms),
    )

