"""Load-scheduled H-infinity state feedback: a gain affine in a measured quantity θ.

The gain comes with a parameter-dependent Lyapunov matrix (cvxpy + clarabel).

The plant's matrices must be affine in θ -- for a car whose sprung mass varies, take
``θ = 1 / sprung_mass`` (the body row of ``A``, the force column ``B2`` and the
``heave_acc`` output are then exactly affine in θ; they are not in the mass itself).
This is checked: plants given at interior values of θ must lie on the line through
the end plants.

Synthesis (dilated bounded-real lemma in ``μ = γ²`` form, after Apkarian, Tuan &
Bernussou, IEEE TAC 46(12), 2001): with ``A_cl = A + B2 K``, ``C_cl = C1 + D12 K``,
``W = K V`` and a scalar ``ε > 0``,

    [ A_cl V + V' A_cl'     Q - V' + ε A_cl V    B1     V' C_cl'  ]
    [ *                     -ε (V + V')          0      ε V' C_cl' ]  < 0
    [ *                     *                    -I     D11'      ]
    [ *                     *                    *      -μ I      ]

implies (projection lemma) ``||T_zw||∞ < sqrt(μ)`` with the Lyapunov matrix ``Q``.
``V`` (the slack) is common to all θ while ``Q(θ)`` is piecewise affine (one ``Q_k``
per grid point) and ``W(θ) = W0 + θ W1``, so the gain ``K(θ) = W(θ) V⁻¹ = K0 + θ K1``
is affine in θ.

Where the certificate holds: every term is affine in θ except ``B2(θ) W(θ)`` and
``D12(θ) W(θ)``, whose θ² coefficient ``F2`` is bounded by a slack ``N >= 0``,
``N + F2 >= 0``; the LMI is imposed as ``L(θ_k) + (h²/4) N < 0`` at the ends of every
segment of width ``h``.  Since ``L(λa + (1-λ)b) = λL(a) + (1-λ)L(b) - λ(1-λ)h² F2``,
this certifies the bound for **every θ in the range**, not only at the grid points --
provided the plant is affine in θ (exactly, for ``θ = 1/sprung_mass``).  For a plant
that is not (θ = the mass itself, a speed), the same design is certified at the grid
points only, and the range must be checked on a dense grid
(:meth:`ScheduledHinfDesign.norms_at`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np

from ...analysis.norms import hinf_norm
from ...closedloop import close_loop, state_signal_names, with_state_outputs
from ...errors import NormMismatchError, OutsideScheduleError, SolverError
from ...model import as_plant
from ..result import static_controller
from .checks import riccati_gamma
from .generalised import GeneralisedPlant, common_reduction, generalised_plant
from .lmi import (
    LMI_STRICTNESS,
    scaled_matrices,
    scaling,
    solve_verified,
    symmetric,
    vertex_plants,
)
from .state_feedback import StateFeedbackHinfDesign

__all__ = ["ScheduledHinfDesign", "hinf_scheduled"]

_KEYS = ("A", "B1", "B2", "C1", "D12")
_EPS_SEARCH = (3e-3, 1e-2, 3e-2)  # dilation parameters tried by default [s]


@dataclass(frozen=True, kw_only=True)
class ScheduledHinfDesign:
    """A gain-scheduled H-infinity state feedback ``u = (K0 + θ K1) x``.

    The law is bilinear in the measured θ and the states, so the design has no single
    LTI ``controller`` or ``closed_loop``: :meth:`close_at` freezes the gain at a θ,
    and :meth:`close` at the θ of the plant it is given.

    Attributes
    ----------
    name : str
        Name of the design.
    K0, K1 : ndarray
        Gains on the plant's states (``sensors``), N per state unit and N per state
        unit per unit of θ.
    theta_range : (float, float)
        The range of θ over which ``gamma_lmi`` is certified.
    gamma_lmi : float
        Certified bound on the H-infinity norm for every θ in the range.
    gamma_achieved : float
        Worst achieved norm at the design's grid points (independently computed).
    grid_theta, grid_gammas : tuple
        The grid points and the achieved norm at each.
    sensors, actuators : tuple of str
        The plant's state signals (``state_<s>``) and the actuator forces [N].
    plant_line : tuple of ndarray
        ``(AB0, AB1)``: the plants' ``[A B]`` is ``AB0 + θ AB1`` over the range (the
        scheduled family, fitted through the design's plants); :meth:`close` finds a
        plant's θ on it.
    timings : dict
        Seconds by phase: ``solve_s`` (every dilation tried) and ``wall_s`` (the
        whole design).
    info : dict
        Disturbances, performance weights, the dilation search, the bound and the
        optimum at each grid point, notes.
    """

    name: str
    K0: np.ndarray
    K1: np.ndarray
    theta_range: tuple
    gamma_lmi: float
    gamma_achieved: float
    grid_theta: tuple
    grid_gammas: tuple
    sensors: tuple
    actuators: tuple
    plant_line: tuple
    timings: dict
    info: dict = field(default_factory=dict)

    def gain_at(self, theta: float) -> np.ndarray:
        """The gain ``K0 + θ K1`` [N per state unit] at the measured ``theta``.

        Parameters
        ----------
        theta : float
            The scheduling quantity, in its unit (e.g. ``1/sprung_mass`` [1/kg]).

        Returns
        -------
        ndarray

        Raises
        ------
        OutsideScheduleError
            If ``theta`` is outside ``theta_range`` (the certificate does not hold).
        """
        lo, hi = self.theta_range
        span = hi - lo
        if not (lo - 1e-9 * span <= theta <= hi + 1e-9 * span):
            raise OutsideScheduleError(f"theta = {theta!r} is outside the scheduled range [{lo:.6g}, "
                             f"{hi:.6g}]; the gain is certified only inside it")
        return self.K0 + theta * self.K1

    def close_at(self, plant, theta: float) -> StateFeedbackHinfDesign:
        """The scheduled gain frozen at ``theta`` and closed on ``plant``.

        Parameters
        ----------
        plant : CarModel or control.StateSpace
            A plant with the design's states and actuators (any car: the gain is
            closed on it as given, e.g. a perturbed one).
        theta : float
            The measured scheduling quantity the gain is frozen at.

        Returns
        -------
        StateFeedbackHinfDesign
            ``gamma_achieved`` is the norm of that loop, ``gamma_lmi`` the design's
            certified bound, ``info["theta"]`` the θ.

        Raises
        ------
        ValueError
            The plant's states are not the design's.
        OutsideScheduleError
            ``theta`` is outside ``theta_range``.
        """
        t0 = time.perf_counter()
        plant = as_plant(plant)
        full = with_state_outputs(plant)
        sensors = state_signal_names(plant)
        if tuple(sensors) != self.sensors:
            raise ValueError(f"the plant's states {sensors} are not the design's "
                             f"{list(self.sensors)}")
        K = self.gain_at(theta)
        controller = static_controller(K, sensors, list(self.actuators), f"{self.name}_at")
        loop = close_loop(full, controller, name=f"{self.name}_closed")
        gp = generalised_plant(plant, self.info["disturbances"], self.info["performance"],
                               list(self.actuators))
        achieved, w = hinf_norm(gp.closed_loop_state_feedback(K))
        info = dict(self.info, theta=float(theta))
        return StateFeedbackHinfDesign(
            name=self.name, plant=plant, controller=controller, closed_loop=loop,
            gains={"K": K}, sensors=tuple(sensors), actuators=self.actuators, info=info,
            gamma_lmi=self.gamma_lmi, gamma_achieved=achieved,
            peak_frequency_hz=w / (2 * np.pi), generalised=gp, K_reduced=K, peaks={},
            vertex_gammas=(float(achieved),), timings={"wall_s": time.perf_counter() - t0})

    def theta_of(self, plant) -> float:
        """The θ at which ``plant`` lies on the scheduled family (:attr:`plant_line`).

        Parameters
        ----------
        plant : CarModel or control.StateSpace
            A plant with the design's states and inputs.

        Returns
        -------
        float
            The least-squares θ of ``[A B] = AB0 + θ AB1``.

        Raises
        ------
        OutsideScheduleError
            ``plant`` is not on the family (e.g. another tyre or damper than the
            design's plants): no θ describes it, so the gain to use is not defined by
            the plant; give the measured θ to :meth:`close_at`.
        """
        plant = as_plant(plant)
        AB = np.hstack([np.asarray(plant.A, float), np.asarray(plant.B, float)])
        AB0, AB1 = self.plant_line
        if AB.shape != AB0.shape:
            raise OutsideScheduleError(
                f"plant {plant.name!r} has [A B] of shape {AB.shape}, the design's plants "
                f"{AB0.shape}; close it with close_at(plant, theta) on a plant of the "
                "design's form")
        theta = float(np.sum((AB - AB0) * AB1) / np.sum(AB1 * AB1))
        _require_on_line(AB0, AB1, theta, AB, 1e-8, lambda err: OutsideScheduleError(
            f"plant {plant.name!r} is not on the design's scheduled family (off the "
            f"line through its plants by {err:.3g} in [A B]), so it has no theta of its "
            "own; close the gain at the measured theta with close_at(plant, theta)"))
        return theta

    def close(self, plant) -> control.StateSpace:
        """The scheduled gain closed on ``plant`` at the plant's own θ.

        Parameters
        ----------
        plant : CarModel or control.StateSpace
            A plant of the scheduled family (the design's plants or one between
            them, e.g. the car at another load): θ is found by :meth:`theta_of`.

        Returns
        -------
        control.StateSpace
            The closed loop (as :meth:`close_at` ``(plant, theta).closed_loop``).

        Raises
        ------
        OutsideScheduleError
            ``plant`` is off the family (use :meth:`close_at` with the measured θ)
            or its θ is outside ``theta_range``.
        """
        return self.close_at(plant, self.theta_of(plant)).closed_loop

    def norms_at(self, plants, thetas) -> np.ndarray:
        """Achieved norm of the scheduled loop on each ``plant`` at its ``theta``
        (a dense grid over the range is the check of the certificate).

        Parameters
        ----------
        plants : sequence of CarModel or control.StateSpace
            Plants with the design's states.
        thetas : sequence of float
            The θ each plant's gain is frozen at.

        Returns
        -------
        ndarray
            ``gamma_achieved`` of each :meth:`close_at`.
        """
        return np.array([self.close_at(p, th).gamma_achieved for p, th in zip(plants, thetas)])


def _dilated(A, B1, B2, C1, D11, D12, Q, V, W, eps, mu):
    """The dilated bounded-real LMI (module docstring) as a cvxpy expression."""
    import cvxpy as cp

    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    AV = A @ V + B2 @ W
    CV = C1 @ V + D12 @ W
    Z = np.zeros
    L = cp.bmat([
        [AV + AV.T, Q - V.T + eps * AV, B1, CV.T],
        [Q - V + eps * AV.T, -eps * (V + V.T), Z((n, nw)), eps * CV.T],
        [B1.T, Z((nw, n)), -np.eye(nw), D11.T],
        [CV, eps * CV, D11, -mu * np.eye(nz)],
    ])
    return symmetric(L)


def _curvature(B2_1, D12_1, W1, eps, n, nw, nz):
    """θ² coefficient of the dilated LMI: from ``B2(θ) W(θ)`` and ``D12(θ) W(θ)``."""
    import cvxpy as cp

    BW, DW = B2_1 @ W1, D12_1 @ W1
    Z = np.zeros
    E = cp.bmat([
        [BW, eps * BW, Z((n, nw)), Z((n, nz))],
        [Z((n, n)), Z((n, n)), Z((n, nw)), Z((n, nz))],
        [Z((nw, n)), Z((nw, n)), Z((nw, nw)), Z((nw, nz))],
        [DW, eps * DW, Z((nz, nw)), Z((nz, nz))],
    ])
    return symmetric(E + E.T)


def _require_on_line(M0, M1, theta: float, M, rtol: float, error) -> None:
    """Raise ``error(err)`` if ``M`` is off the line ``M0 + θ M1`` at ``theta`` by more
    than ``rtol`` times its largest entry (at least 1); ``err`` is the largest entry of
    ``|M0 + θ M1 - M|``."""
    err = np.abs(M0 + theta * M1 - M).max()
    if err > rtol * max(1.0, np.abs(M).max()):
        raise error(err)


def _affine_fit(mats, theta, what):
    """``(M0, M1)`` with ``M(θ) = M0 + θ M1`` through the end points, checked at all."""
    M1 = (mats[-1] - mats[0]) / (theta[-1] - theta[0])
    M0 = mats[0] - theta[0] * M1
    for k, (M, th) in enumerate(zip(mats, theta)):
        _require_on_line(M0, M1, th, M, 1e-9, lambda err, k=k: ValueError(
            f"the plants' {what} matrices are not affine in theta (point {k}, error "
            f"{err:.3g}); schedule on a quantity they are affine in, e.g. "
            "theta = 1/sprung_mass, not the mass"))
    return M0, M1


def hinf_scheduled(models, theta, disturbances, performance: dict, controls=None,
                   segments: int = 2, eps=None, objective: str = "relative",
                   scale: bool = True,
                   name: str = "hinf_scheduled") -> ScheduledHinfDesign:
    """Load-scheduled H-infinity state feedback ``u = (K0 + θ K1) x`` (module docstring).

    Parameters
    ----------
    models : sequence of CarModel or control.StateSpace
        The car model or plant at (at least) the two ends of the range of θ,
        identical signals; matrices affine in θ (checked).
    theta : sequence of float
        The measured scheduling quantity at each plant, strictly increasing (e.g.
        ``1/sprung_mass`` [1/kg]).
    disturbances : list of str
        Disturbance inputs (e.g. ``["road_vel"]``).
    performance : dict
        ``{signal: weight}``, static weights.
    controls : list of str, optional
        Actuators (default all ``force*`` inputs).
    segments : int
        Segments of the range with their own Lyapunov matrix at each end (default 2;
        more is less conservative and slower).
    eps : float or sequence of float, optional
        Dilation parameter(s) ε [s] to search (default 3e-3, 1e-2, 3e-2 s: around the
        time scale of a car's wheel-hop mode; smaller ε approaches the undilated lemma
        but the solver loses accuracy); the best is kept.
    objective : {"relative", "worst"}
        ``"worst"`` minimises the worst bound over the range; ``"relative"`` (default)
        minimises the worst ratio of the bound to each grid point's own optimal γ
        (:func:`~suspctl.design.riccati_gamma`), so the gain is near-optimal at every
        load and not only at the one that sets the worst case.
    scale : bool
        Balance the states and scale the forces (common to all θ).
    name : str
        Name of the design.

    Returns
    -------
    ScheduledHinfDesign
        ``gamma_lmi`` is the certified bound over the whole range (the largest of the
        piecewise-affine bound ``γ(θ)``, whose grid values are ``info["bound_at_grid"]``).
    """
    import cvxpy as cp

    t_start = time.perf_counter()
    plants = vertex_plants(models)
    theta = np.asarray(theta, dtype=float)
    if len(plants) < 2 or theta.shape != (len(plants),):
        raise ValueError(f"hinf_scheduled needs plants at two or more values of theta and "
                         f"one theta per plant (got {len(plants)} plants, theta {theta.shape})")
    if np.any(np.diff(theta) <= 0) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta must be finite and strictly increasing, got {theta.tolist()}")
    if int(segments) < 1:
        raise ValueError(f"segments = {segments!r}: must be >= 1")
    for w in performance.values():
        if not isinstance(w, (int, float, np.floating)):
            raise ValueError("hinf_scheduled takes static performance weights")
    gps_full = [generalised_plant(p, disturbances, performance, controls) for p in plants]
    gps, P, notes = common_reduction(gps_full, [None] * len(gps_full))
    mid = int(np.argmin(np.abs(theta - theta.mean())))
    t, su = scaling(gps[mid], scale)
    scaled = [scaled_matrices(g, t, su) for g in gps]
    # internally sigma = (theta - theta_0) / (theta_N - theta_0) in [0, 1]: well scaled
    span = theta[-1] - theta[0]
    sigma = (theta - theta[0]) / span
    fits = {k: _affine_fit([s[k] for s in scaled], sigma, k) for k in _KEYS}
    D11 = gps[0].D11
    grid = np.unique(np.concatenate([sigma, np.linspace(0.0, 1.0, int(segments) + 1)]))
    data = [{k: fits[k][0] + th * fits[k][1] for k in _KEYS} for th in grid]
    n, m = data[0]["A"].shape[0], data[0]["B2"].shape[1]
    nw, nz = data[0]["B1"].shape[1], data[0]["C1"].shape[0]
    size = 2 * n + nw + nz
    if objective == "worst":
        ref = np.ones(len(grid))
    elif objective == "relative":
        # each point's own optimum (Riccati): the gain is pushed towards it everywhere
        ref = np.array([riccati_gamma(GeneralisedPlant(
            d["A"], d["B1"], d["B2"], d["C1"], D11, d["D12"], states=gps[0].states,
            disturbances=gps[0].disturbances, controls=gps[0].controls,
            performance=gps[0].performance)) for d in data])
    else:
        raise ValueError(f"objective = {objective!r}: use 'relative' or 'worst'")
    eps_list = np.atleast_1d(_EPS_SEARCH if eps is None else eps).astype(float)
    best = None
    solve_s = 0.0
    tried = []
    for e in eps_list:
        V = cp.Variable((n, n))
        W0, W1 = cp.Variable((m, n)), cp.Variable((m, n))
        Qs = [cp.Variable((n, n), symmetric=True) for _ in grid]
        mus = cp.Variable(len(grid))  # mu(theta) piecewise affine: a bound at every theta
        level = cp.Variable()
        cons = [Qk >> LMI_STRICTNESS * np.eye(n) for Qk in Qs]
        cons += [mus <= level * ref**2]
        curv = _curvature(fits["B2"][1], fits["D12"][1], W1, e, n, nw, nz)
        for k in range(len(grid) - 1):
            h = grid[k + 1] - grid[k]
            Nk = cp.Variable((size, size), symmetric=True)
            cons += [Nk >> 0, Nk + curv >> 0]
            for j in (k, k + 1):
                d = data[j]
                L = _dilated(d["A"], d["B1"], d["B2"], d["C1"], D11, d["D12"], Qs[j], V,
                             W0 + grid[j] * W1, e, mus[j])
                cons.append(L + (h**2 / 4) * Nk << -LMI_STRICTNESS * np.eye(size))
        prob = cp.Problem(cp.Minimize(level), cons)
        # the rule of .lmi (solve_verified): optimal, or optimal_inaccurate with every
        # constraint verified at the returned point; other statuses are retried, and a
        # dilation whose every attempt fails (or that is certified infeasible) is skipped
        try:
            outcome = solve_verified(prob, f"scheduled H-infinity LMI (eps = {e:g} s)")
        except SolverError as err:
            tried.append(f"eps {e:g}: {err}")
            continue
        solve_s += outcome.seconds
        ok = outcome.is_result
        tried.append(f"eps {e:g}: {'; '.join(outcome.attempts)}" + (
            f", gamma {np.sqrt(np.max(mus.value)):.6g}" if ok else ""))
        if not ok:
            continue
        if best is None or level.value < best[0]:
            best = (float(level.value), e, V.value, W0.value, W1.value,
                    np.sqrt(np.maximum(mus.value, 0.0)))
    if best is None:
        raise SolverError("the scheduled H-infinity LMI gave no result (optimal, or verified "
                          "a posteriori) for any "
                          f"dilation eps tried ({'; '.join(tried)}); rescale the weights")
    _, e_best, Vv, W0v, W1v, bound_at = best
    gamma = float(np.max(bound_at))
    Vi = np.linalg.inv(Vv)
    K0s, K1s = W0v @ Vi, W1v @ Vi
    K0_red = (su[:, None] * K0s) / t[None, :]  # gain at sigma = 0 ...
    K1_red = (su[:, None] * K1s) / t[None, :]  # ... and per unit of sigma
    # K(theta) = K0 + theta K1 on the plant's states
    K1 = (K1_red @ P)[:, :gps_full[0].n_plant] / span
    K0 = (K0_red @ P)[:, :gps_full[0].n_plant] - theta[0] * K1
    # verify on the exact plants at the grid points (affine interpolation of the given ones)
    raw = {k: _affine_fit([getattr(g, k) for g in gps], sigma, k) for k in _KEYS}
    gammas = []
    for th in grid:
        gp_th = GeneralisedPlant(*(raw[k][0] + th * raw[k][1] for k in ("A", "B1", "B2", "C1")),
                                 D11, raw["D12"][0] + th * raw["D12"][1], states=gps[0].states,
                                 disturbances=gps[0].disturbances, controls=gps[0].controls,
                                 performance=gps[0].performance)
        gammas.append(hinf_norm(gp_th.closed_loop_state_feedback(K0_red + th * K1_red))[0])
    achieved = float(max(gammas))
    if achieved > gamma * (1 + 1e-3):
        raise NormMismatchError(
            f"the scheduled LMI certifies gamma = {gamma:.6g} but the loop achieves "
            f"{achieved:.6g} at a grid point; not trusting the LMI")
    info = {"disturbances": list(disturbances), "performance": dict(performance),
            "eps": float(e_best), "eps_search": tried, "objective": objective,
            "bound_at_grid": [float(x) for x in bound_at],
            "optimum_at_grid": [float(x) for x in ref] if objective == "relative" else None,
            "segments": int(segments), "notes": notes,
            "certificate": "every theta in the range (plant matrices affine in theta, "
                           "checked at the given plants)"}
    # the scheduled family, for close(plant): [A B](theta) through the given plants
    ABs = [np.hstack([np.asarray(p.A, float), np.asarray(p.B, float)]) for p in plants]
    AB1 = (ABs[-1] - ABs[0]) / (theta[-1] - theta[0])
    line = (ABs[0] - theta[0] * AB1, AB1)
    timings = {"solve_s": solve_s, "wall_s": time.perf_counter() - t_start}
    return ScheduledHinfDesign(
        name=name, K0=K0, K1=K1, theta_range=(float(theta[0]), float(theta[-1])),
        gamma_lmi=gamma, gamma_achieved=achieved,
        grid_theta=tuple(float(theta[0] + x * span) for x in grid),
        grid_gammas=tuple(float(x) for x in gammas),
        sensors=tuple(state_signal_names(plants[0])), actuators=tuple(gps[0].controls),
        plant_line=line, timings=timings, info=info)
