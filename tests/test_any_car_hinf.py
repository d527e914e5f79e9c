"""H-infinity on cars and problems the studies never meet (issue 19, section 2).

* the solver-status rule of :mod:`suspctl.design.hinf.lmi` (inaccurate is a failed solve,
  never a result unless verified, never a verdict), on stub problems that return each
  status, and its a-posteriori check on a real SDP whose point is corrupted;
* MATLAB's "Robust Control of an Active Suspension" benchmark solved at beta = 0.01,
  0.5 and 0.99, its γ checked against the two-Riccati bisection (a second route);
* ``robust.worst_norm`` over a 41-mass grid of a robust design with gains of ~1e11;
* ``hinf_limited`` on a mid-size SUV full car that is not a preset (both road forms,
  with seat and absorber, a left-side-only bump), its limits checked by the exact
  Gramian peaks and by a time simulation of a bump of the certified energy.
"""

from __future__ import annotations

import numpy as np
import pytest

from suspctl import robust
from suspctl.design import (
    active_suspension_benchmark,
    hinf_limited,
    hinf_output_feedback,
    hinf_state_feedback,
    limited_energy_max,
)
from suspctl.design.hinf.checks import riccati_gamma_output
from suspctl.design.hinf.lmi import SOLVER_ATTEMPTS, constraints_hold, solve_verified
from suspctl.errors import InfeasibleDesignError, SolverError
from suspctl.model import car_model
from suspctl.params import Absorber, Corner, FullCar, QuarterCar, Seat


def suv(seat: bool = False, absorber: bool = False) -> FullCar:
    """A mid-size SUV (2100 kg), own inertias and corners: not a preset."""
    f = Corner(unsprung_mass=55.0, spring_stiffness=38e3, damping=3.2e3, tyre_stiffness=260e3)
    r = Corner(unsprung_mass=62.0, spring_stiffness=45e3, damping=3.5e3, tyre_stiffness=260e3)
    return FullCar(
        sprung_mass=2100.0, pitch_inertia=3900.0, roll_inertia=950.0, front_distance=1.35,
        rear_distance=1.55, left_distance=0.82, right_distance=0.82, fl=f, fr=f, rl=r, rr=r,
        seat=Seat(mass=90.0, stiffness=2e3, damping=600.0, x=0.3, y=0.4) if seat else None,
        absorber=Absorber(mass=20.0, stiffness=8e3, damping=200.0, x=0.0, y=0.3)
        if absorber else None)


# ------------------------------------------------------------------ the rule
class _Stub:
    """A cvxpy-like problem whose solves return the given statuses in turn."""

    def __init__(self, statuses):
        self.statuses, self.calls, self.constraints = list(statuses), [], []

    def solve(self, solver=None, **opts):
        self.calls.append(opts)
        self.status = self.statuses[min(len(self.calls), len(self.statuses)) - 1]


@pytest.mark.parametrize("statuses, verdict, calls", [
    (["optimal"], "optimal", 1),
    (["infeasible"], "infeasible", 1),
    (["infeasible_inaccurate", "infeasible"], "infeasible", 2),
    (["optimal_inaccurate", "optimal"], "optimal", 2),     # unverified: retried
    (["user_limit", "infeasible_inaccurate", "optimal"], "optimal", 3),
])
def test_the_rule_retries_until_a_result_or_a_verdict(statuses, verdict, calls):
    stub = _Stub(statuses)
    out = solve_verified(stub, "stub", verify=lambda p: False)
    assert (out.verdict, len(stub.calls), len(out.attempts)) == (verdict, calls, calls)
    assert stub.calls == [dict(a) for a in SOLVER_ATTEMPTS[:calls]]


def test_inaccuracy_is_never_a_verdict():
    with pytest.raises(SolverError, match="neither a solution nor a proof of infeasibility"):
        solve_verified(_Stub(["infeasible_inaccurate"]), "stub")
    with pytest.raises(SolverError, match="optimal_inaccurate"):
        solve_verified(_Stub(["optimal_inaccurate"]), "stub", verify=lambda p: False)
    out = solve_verified(_Stub(["optimal_inaccurate"]), "stub", verify=lambda p: True)
    assert out.verdict == "verified" and out.is_result


def test_the_a_posteriori_check_sees_a_corrupted_point():
    import cvxpy as cp

    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    Q = cp.Variable((2, 2), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.trace(Q)),
                      [Q >> 1e-3 * np.eye(2), A @ Q + Q @ A.T << -np.eye(2)])
    assert solve_verified(prob, "Lyapunov").verdict == "optimal"
    assert constraints_hold(prob)
    Q.value = Q.value - 2 * np.eye(2)  # no longer positive definite
    assert not constraints_hold(prob)


# ------------------------------------------------- MATLAB's active suspension
def _benchmark(beta):
    problem = active_suspension_benchmark(beta)
    d = hinf_output_feedback(**problem.kwargs())
    ric = riccati_gamma_output(problem.generalised())
    return d, ric


@pytest.mark.parametrize("beta", [
    pytest.param(0.01, marks=pytest.mark.slow), 0.5, pytest.param(0.99, marks=pytest.mark.slow)])
def test_the_matlab_active_suspension_benchmark_solves(beta):
    d, ric = _benchmark(beta)
    # the LMI optimum is the two-Riccati optimum (second route), the loop achieves it
    assert d.gamma_lmi == pytest.approx(ric, rel=2e-3)
    assert d.gamma_achieved <= d.gamma_lmi * (1 + 1e-3)
    assert np.linalg.eigvals(np.asarray(d.closed_loop.A)).real.max() < 0


# ------------------------------------------------------- worst_norm on a grid
def test_worst_norm_measures_a_high_gain_robust_design_on_a_mass_grid():
    m = car_model(QuarterCar(sprung_mass=973.0, unsprung_mass=114.0, spring_stiffness=42e3,
                             damping=3e3, tyre_stiffness=380e3))
    vertices = [m.replace(sprung_mass=x).plant for x in (800.0, 1300.0)]
    d = hinf_state_feedback(vertices, ["road"], {"heave_acc": 1.0, "force": 1e-3})
    grid = [m.replace(sprung_mass=x).plant for x in np.linspace(800.0, 1300.0, 41)]
    norms = robust.norms_over(d, grid)
    assert np.all(np.isfinite(norms))
    # the certified bound holds on the whole grid, and the grid reaches the vertices
    assert norms.max() <= d.gamma_lmi * (1 + 1e-3)
    assert norms[[0, -1]] == pytest.approx(d.vertex_gammas, rel=1e-6)
    assert robust.worst_norm(d, grid) == norms.max()


# --------------------------------------------------- full-car H-inf, any car
def _limits_hold_in_time(d, energy, roads):
    """A half-sine road-velocity pulse of the design energy under ``roads``: every
    limited signal stays below its limit (the certificate is for every such input)."""
    import control

    loop = d.closed_loop
    T, dt = 0.2, 1e-3
    t = np.arange(0.0, 3.0, dt)
    v = np.where(t < T, np.sin(np.pi * t / T), 0.0)
    v *= np.sqrt(energy / (len(roads) * np.sum(v**2) * dt))  # ||ṙ||² = energy in total
    height = np.cumsum(v) * dt
    u = np.zeros((loop.ninputs, t.size))
    for r in roads:
        u[loop.input_labels.index(r)] = height
    res = control.forced_response(loop, t, u)
    worst = {}
    for sig, pk in d.peaks.items():
        y = res.outputs[list(loop.output_labels).index(sig)]
        worst[sig] = float(np.abs(np.asarray(y)).max()) / pk["limit"]
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("road", ["displacement", "velocity"])
def test_hinf_limited_on_a_suv_it_has_not_seen(road):
    m = car_model(suv(), road=road)
    d = hinf_limited(m, stroke=0.08, force_max=2500.0)
    assert d.info["energy"] == pytest.approx(0.5 * d.info["energy_max"])
    assert d.gamma_achieved <= d.gamma_lmi * (1 + 1e-3)
    assert set(d.peaks) >= {f"{k}_{c}" for k in ("travel", "tyre_defl", "force")
                            for c in ("fl", "fr", "rl", "rr")}
    assert all(p["worst_case"] <= p["limit"] * (1 + 1e-6) for p in d.peaks.values())
    sim = _limits_hold_in_time(d, d.info["energy"], ["road_fl", "road_fr", "road_rl",
                                                     "road_rr"])
    assert max(sim.values()) < 1.0
    # above the certified energy the call refuses, naming E_max (a number, not a failure)
    with pytest.raises(InfeasibleDesignError, match="E_max"):
        hinf_limited(m, stroke=0.08, force_max=2500.0, energy=1.5 * d.info["energy_max"])


@pytest.mark.slow
def test_hinf_limited_on_a_left_side_bump_with_seat_and_absorber():
    m = car_model(suv(seat=True, absorber=True), road="velocity")
    left = ["road_vel_fl", "road_vel_rl"]
    e_max = limited_energy_max(m, 0.08, 2500.0, disturbances=left)
    d = hinf_limited(m, stroke=0.08, force_max=2500.0, disturbances=left, energy=0.9 * e_max)
    assert d.info["disturbances"] == ["road_fl", "road_rl"]
    # every corner's travel is limited, the right side's too (its load comes through roll)
    assert d.peaks["travel_fr"]["worst_case"] <= d.peaks["travel_fr"]["limit"] * (1 + 1e-6)
    assert "seat_acc" in d.info["performance"]
    assert max(_limits_hold_in_time(d, 0.9 * e_max, ["road_fl", "road_rl"]).values()) < 1.0


def test_hinf_limited_on_a_quarter_car_and_its_energy_bound():
    m = car_model(QuarterCar(sprung_mass=600.0, unsprung_mass=70.0, spring_stiffness=40e3,
                             damping=3e3, tyre_stiffness=300e3), road="velocity")
    e_max = limited_energy_max(m, 0.08, 2500.0)
    d = hinf_limited(m, stroke=0.08, force_max=2500.0, energy=0.99 * e_max)
    assert d.info["energy_max"] == pytest.approx(e_max, rel=1e-6)
    # at the edge some limit is (nearly) active: E_max is the supremum, not a loose bound
    assert max(p["worst_case"] / p["limit"] for p in d.peaks.values()) > 0.9
    # a tighter stroke lowers E_max by the square of the ratio at most
    assert limited_energy_max(m, 0.04, 2500.0) < e_max
    with pytest.raises(TypeError, match="car_model"):
        hinf_limited(m.plant, stroke=0.08, force_max=2500.0)
