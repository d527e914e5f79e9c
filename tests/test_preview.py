"""Preview LQR (suspctl.design.preview): properties that can fail."""

import control
import numpy as np
import pytest

from suspctl.design import Design
from suspctl.design.preview import preview_lqr_design
from suspctl.model import car_model
from suspctl.roads import CosineBump
from suspctl.sim import discretise, time_vector
from tests.cars import P001, QC

QW = {"heave_acc": 1.0, "travel": 1e3, "tyre_defl": 1e4}
FULL = ("fl", "fr", "rl", "rr")
FW = {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
      **{f"travel_{c}": 1e3 for c in FULL}, **{f"tyre_defl_{c}": 1e4 for c in FULL}}


def _own_full_car():
    """A full car that is no preset: heavier, longer, stiffer at the rear."""
    return car_model(P001).replace(sprung_mass=1350.0, front_distance=1.25,
                                   rear_distance=1.45, rl__damping=1400.0,
                                   rr__spring_stiffness=41_000.0)


CARS = [("quarter", car_model(QC), QW, 0.005),
        ("quarter_heavy", car_model(QC).replace(sprung_mass=320.0, damping=900.0), QW, 0.01),
        ("full_own", _own_full_car(), FW, 0.02)]


@pytest.mark.parametrize("label,model,weights,dt", CARS, ids=[c[0] for c in CARS])
def test_zero_preview_is_the_discrete_lqr(label, model, weights, dt):
    d = preview_lqr_design(model, weights, 1e-6, dt, preview_time=0.0)
    pm = d.model
    K, _S, _E = control.dlqr(pm.Ad, pm.Bd, pm.Q, pm.R, pm.N)
    assert d.gains["K"].shape == K.shape
    assert np.abs(d.gains["K"] - K).max() <= 1e-8 * np.abs(K).max()
    assert isinstance(d, Design)


def _cost_sweep(model, weights, dt, n_max):
    return [preview_lqr_design(model, weights, 1e-6, dt, preview_time=N * dt)
            for N in range(n_max + 1)]


@pytest.mark.parametrize("label,model,weights,dt", CARS[:2], ids=[c[0] for c in CARS[:2]])
def test_expected_cost_never_rises_and_levels_off(label, model, weights, dt):
    # white road slope: the cost of sample N's information is K_Nᵀ (R + BᵀPB) K_N, which
    # decays as ρ^(2N) (ρ the closed loop's spectral radius); so the cost levels off
    # after a few slowest-mode time constants
    designs = _cost_sweep(model, weights, dt, 40)
    J = np.array([d.expected_cost() for d in designs])
    assert np.all(np.diff(J) <= 1e-10 * J[0])
    assert J[-1] < 0.9 * J[0]  # preview buys something
    d = designs[-1]
    pm, n = d.model, d.model.n
    P = d.info["riccati"][:n, :n]
    H = pm.R + pm.Bd.T @ P @ pm.Bd
    Kv = d.gains["Kv"]
    drop = np.array([Kv[:, i] @ H @ Kv[:, i] for i in range(Kv.shape[1])])
    np.testing.assert_allclose(-np.diff(J), drop, rtol=1e-6, atol=1e-9 * J[0])
    rho = d.info["spectral_radius"]
    # level: what more preview can still buy after N samples is bounded by ρ^(2N)
    tail = J - J[-1]
    V = np.linalg.eig(pm.Ad - pm.Bd @ d.gains["Kx"])[1]
    kappa = np.linalg.cond(V) ** 2
    for N in range(len(J)):
        assert tail[N] <= kappa * drop[0] * rho ** (2 * N) / (1 - rho ** 2) + 1e-9 * J[0]


@pytest.mark.parametrize("label,model,weights,dt", CARS, ids=[c[0] for c in CARS])
def test_feedforward_gains_decay_with_distance(label, model, weights, dt):
    d = preview_lqr_design(model, weights, 1e-6, dt, preview_distance=6.0, speed=15.0)
    pm, n = d.model, d.model.n
    assert d.info["preview_time_s"] == pytest.approx(round(0.4 / dt) * dt)
    P = d.info["riccati"][:n, :n]
    Kx = d.gains["Kx"]
    Acl = pm.Ad - pm.Bd @ Kx
    H = pm.R + pm.Bd.T @ P @ pm.Bd
    HB = np.linalg.solve(H, pm.Bd.T)
    lam, V = np.linalg.eig(Acl)
    rho = float(np.abs(lam).max())
    kappa = np.linalg.cond(V)
    for c, road in enumerate(pm.roads):
        N = pm.samples[road]
        cols = [pm.slots.index((c, i)) for i in range(N)]
        Kc = d.gains["Kv"][:, cols]
        # by hand from Bellman's equation (the lq module docstring): the current slope's
        # gain carries the cost's slope-force term, the later ones the closed loop's
        # propagation of p
        p = Acl.T @ P @ pm.Gd[:, c] + pm.Q_xv[:, c] - Kx.T @ pm.N_vF[c]
        K0 = np.linalg.solve(H, pm.Bd.T @ P @ pm.Gd[:, c] + pm.N_vF[c])
        closed = np.stack([K0] + [HB @ np.linalg.matrix_power(Acl.T, i - 1) @ p
                                  for i in range(1, N)], axis=1)
        np.testing.assert_allclose(Kc, closed, atol=1e-8 * np.abs(closed).max())
        norms = np.linalg.norm(Kc, axis=0)[1:]
        bound = kappa * np.linalg.norm(HB, 2) * np.linalg.norm(p) * rho ** np.arange(N - 1)
        assert np.all(norms <= bound * (1 + 1e-9))
        assert norms[-1] < 0.5 * norms.max()
        assert np.abs(pm.Q_xv[:, c]).max() > 0 and np.abs(pm.N_vF[c]).max() > 0


def _ideal_simulation(d, R, T):
    """Second route: the augmented state fed back from the true state and the road."""
    pm = d.model
    plant = d.plant
    A, B = np.asarray(plant.A), np.asarray(plant.B)
    ri = [plant.input_labels.index(r) for r in pm.roads]
    fi = [plant.input_labels.index(f) for f in pm.forces]
    G = np.linalg.solve(A, B[:, ri])
    Ad, Bd0, Bd1 = discretise(A, B[:, ri], pm.dt, "foh")
    _, Bf, _ = discretise(A, B[:, fi], pm.dt, "zoh")
    x = -G @ R[:, 0]
    F = np.zeros((len(fi), T))
    for k in range(T):
        z = np.concatenate([x + G @ R[:, k], pm.slot_values(R, k)])
        F[:, k] = -d.gains["K"] @ z
        x = Ad @ x + Bd0 @ R[:, k] + Bd1 @ R[:, k + 1] + Bf @ F[:, k]
    return F


@pytest.mark.parametrize("mode", ["lookahead", "wheelbase"])
def test_implemented_loop_equals_state_feedback_on_the_augmented_state(mode):
    model = _own_full_car()
    L = model.params.wheelbase
    speed = L / 0.16  # 8 samples of 20 ms
    kw = {"preview_time": 0.2} if mode == "lookahead" else {}
    d = preview_lqr_design(model, FW, 1e-6, 0.02, mode=mode, speed=speed, **kw)
    t = time_vector(2.0, 0.02)
    road = CosineBump(0.05, 2.0, at=3.0)
    r = d.simulate(road, t, speed=speed, wheelbase=L, right=None)
    R = d.road_samples(road, t, speed=speed, wheelbase=L, right=None)
    F = _ideal_simulation(d, R, t.size)
    for j, f in enumerate(d.actuators):
        np.testing.assert_allclose(r[f], F[j], atol=1e-6 * np.abs(F).max())
    assert np.abs(F).max() > 10.0
    # close() on the same plant gives the same loop
    other = d.close(model)
    np.testing.assert_allclose(np.asarray(other.A), np.asarray(d.closed_loop.A), atol=1e-12)


def test_preview_lowers_the_bump_peak_on_the_quarter_car():
    t = time_vector(2.0, 0.005)
    bump = CosineBump(0.05, 2.0, at=5.0)
    peaks = [np.abs(preview_lqr_design(car_model(QC), QW, 1e-6, 0.005, preview_time=Tp)
                    .simulate(bump, t, speed=15.0)["heave_acc"]).max() for Tp in (0.0, 0.3)]
    assert peaks[1] < 0.75 * peaks[0]


def test_bad_preview_input_is_refused():
    qc = car_model(QC)
    with pytest.raises(ValueError, match="front and rear"):
        preview_lqr_design(qc, QW, 1e-6, 0.01, mode="wheelbase", speed=10.0)
    with pytest.raises(TypeError, match="geometry"):
        preview_lqr_design(qc.plant, QW, 1e-6, 0.01, mode="wheelbase")
    with pytest.raises(ValueError, match="cannot resolve"):
        preview_lqr_design(qc, QW, 1e-6, 0.05, preview_time=0.1)
    with pytest.raises(ValueError, match="exactly one"):
        preview_lqr_design(qc, QW, 1e-6, 0.01, preview_time=0.1, preview_distance=1.0,
                           speed=10.0)
    with pytest.raises(ValueError, match="displacement-input"):
        preview_lqr_design(car_model(P001, road="velocity"), FW, 1e-6, 0.02, preview_time=0.1)
    with pytest.raises(ValueError, match="not resolved"):
        preview_lqr_design(car_model(P001), FW, 1e-6, 0.02, mode="wheelbase", speed=200.0)
    with pytest.raises(ValueError, match="statically"):
        preview_lqr_design(qc, {"heave": 1.0}, 1e-6, 0.01, preview_time=0.1)
    for dt in (None, "0.01", True):
        with pytest.raises(TypeError, match=r"dt = .*must be a number \[s\]"):
            preview_lqr_design(qc, QW, 1e-6, dt, preview_time=0.1)
    with pytest.raises(TypeError, match=r"preview_time = '0.1'.*\[s\]"):
        preview_lqr_design(qc, QW, 1e-6, 0.01, preview_time="0.1")
    with pytest.raises(TypeError, match=r"speed = '15'.*\[m/s\]"):
        preview_lqr_design(qc, QW, 1e-6, 0.01, preview_distance=3.0, speed="15")
    # a preview under half a sample would silently be no preview
    with pytest.raises(ValueError, match="under half a sample.*longer than 0.005 s"):
        preview_lqr_design(qc, QW, 1e-6, 0.01, preview_time=0.004)
    assert preview_lqr_design(qc, QW, 1e-6, 0.01, preview_time=0.006).info["samples"] == {
        "road": 1}


def test_sample_cost_is_the_continuous_cost_over_each_sample():
    """Second route for sample_cost: the trajectory over one sample (exact, by expm)
    with the force held and the road's slope constant, and the cost integrated by
    Simpson's rule, for a random stable system."""
    import scipy.integrate
    import scipy.linalg

    from suspctl.design.preview.model import held_force_cost, sample_cost

    rng = np.random.default_rng(3)
    n, m, nr, dt = 4, 2, 2, 0.02
    A = rng.normal(size=(n, n)) - 3.0 * np.eye(n)
    B, G = rng.normal(size=(n, m)), rng.normal(size=(n, nr))
    C, D = rng.normal(size=(3, n)), rng.normal(size=(3, m))
    Q, N, R = C.T @ C, C.T @ D, D.T @ D + 0.1 * np.eye(m)
    cost = sample_cost(A, B, G, Q, R, N, dt)
    x0, F, v = rng.normal(size=n), rng.normal(size=m), rng.normal(size=nr)
    s = np.linspace(0.0, dt, 2001)

    def integral(v):
        xs = [scipy.linalg.expm(A * t) @ x0 + np.linalg.solve(
            A, scipy.linalg.expm(A * t) - np.eye(n)) @ (B @ F + G @ v) for t in s]
        integrand = [x @ Q @ x + 2 * x @ N @ F + F @ R @ F for x in xs]
        return scipy.integrate.simpson(integrand, x=s) / dt

    level = x0 @ cost.Q @ x0 + 2 * x0 @ cost.N @ F + F @ cost.R @ F
    ours = level + 2 * x0 @ cost.Q_xv @ v + v @ cost.Q_vv @ v + 2 * v @ cost.N_vF @ F
    exact = integral(v)
    assert ours == pytest.approx(exact, rel=1e-9)
    assert level == pytest.approx(integral(np.zeros(nr)), rel=1e-9)
    # held_force_cost is the level-road part; leaving the slope out, or weighting the
    # sample instant alone, is another (wrong) number
    for a, b in zip(held_force_cost(A, B, Q, R, N, dt), cost[:3]):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14 * np.abs(b).max())
    assert abs(level - exact) > 1e-3 * abs(exact)
    assert abs(x0 @ Q @ x0 + 2 * x0 @ N @ F + F @ R @ F - exact) > 1e-3 * abs(exact)
    with pytest.raises(ValueError, match=r"'G': \(3,\)"):  # a road matrix of other rows
        sample_cost(A, B, G[:3], Q, R, N, dt)
    with pytest.raises(ValueError, match=r"'R': \(3, 3\)"):
        sample_cost(A, B, G, Q, np.eye(3), N, dt)


def _level_road_cost(sample_cost):
    """sample_cost with the road's slope left out (the cost before it came in)."""
    def level(A, B, G, Q, R, N, dt):
        c = sample_cost(A, B, G, Q, R, N, dt)
        return c._replace(Q_xv=0 * c.Q_xv, Q_vv=0 * c.Q_vv, N_vF=0 * c.N_vF)
    return level


def _integrated_cost(design, res, weights, force_weight):
    """The continuous cost's mean over a run at the plant's steps."""
    J = sum(w * res[o] ** 2 for o, w in weights.items())
    J = J + sum(force_weight * res[f] ** 2 for f in design.actuators)
    return float(np.mean(J[:-1]))


@pytest.mark.parametrize("label,model,weights,dt,mode",
                         [(*CARS[0], "lookahead"), (*CARS[2], "lookahead"),
                          (*CARS[2], "wheelbase")],
                         ids=[CARS[0][0], CARS[2][0], f"{CARS[2][0]}_wheelbase"])
@pytest.mark.parametrize("comfort", [1.0, 1e4])
def test_the_previewed_slope_in_the_cost_lowers_the_cost_the_car_feels(
        monkeypatch, label, model, weights, dt, mode, comfort):
    """A previewed road's slope within each sample is known: with its cross terms in the
    cost, the preview design's continuous cost over a run (at ten plant steps per
    sample, the road itself) is lower than with the cost of a level road, on a bump and
    a rough road, quarter car and a full car no preset has (look-ahead and the rear
    previewed by the front)."""
    from suspctl.design.preview import model as preview_model_module
    from suspctl.roads import ISO8608

    w = {k: (v * comfort if k.endswith("_acc") else v) for k, v in weights.items()}
    t = time_vector(6.0, dt)
    kw = {"speed": 15.0}
    if label.startswith("full"):
        kw = {"speed": model.params.wheelbase / (8 * dt),  # the rear 8 samples behind
              "wheelbase": model.params.wheelbase, "right": None}
    preview = {"preview_time": 0.3} if mode == "lookahead" else {"speed": kw["speed"]}
    roads = (ISO8608("C", seed=2, fade_in=1.0), CosineBump(0.05, 2.0, at=5.0))

    def costs():
        d = preview_lqr_design(model, w, 1e-6, dt, mode=mode, **preview)
        return [_integrated_cost(d, d.simulate(r, t, substeps=10, **kw), w, 1e-6)
                for r in roads]

    slope = costs()
    monkeypatch.setattr(preview_model_module, "sample_cost",
                        _level_road_cost(preview_model_module.sample_cost))
    level = costs()
    assert all(a < b for a, b in zip(slope, level)), (slope, level)


def test_a_comfort_weighted_design_does_not_hide_body_acceleration_between_samples(
        monkeypatch):
    """With the outputs weighted at the sample instants alone, a large comfort weight
    nulls the held force's body acceleration at the samples and leaves it between them;
    with the cost integrated over each sample (sample_cost) the design is the more
    comfortable one over time, on a car no preset has."""
    from suspctl.design.preview import model as preview_model_module
    from suspctl.roads import ISO8608

    model = _own_full_car()
    comfort = {k: (1e4 if k.endswith("_acc") else w) for k, w in FW.items()}
    t = time_vector(4.0, 0.02)

    def rms_of(design):
        res = design.simulate(ISO8608("B", seed=2, fade_in=1.0), t, substeps=10, speed=15.0,
                              wheelbase=model.params.wheelbase, right=None)
        a = res["heave_acc"]
        return np.sqrt(np.mean(a ** 2)), np.sqrt(np.mean(a[::10] ** 2))

    integrated = rms_of(preview_lqr_design(model, comfort, 1e-6, 0.02, preview_time=0.0))
    level = _level_road_cost(preview_model_module.sample_cost)
    monkeypatch.setattr(preview_model_module, "sample_cost",  # the samples alone
                        lambda A, B, G, Q, R, N, dt: level(A, B, G, Q, R, N, dt)._replace(
                            Q=Q, R=R, N=N))
    at_instants = rms_of(preview_lqr_design(model, comfort, 1e-6, 0.02, preview_time=0.0))
    assert at_instants[1] < 0.1 * at_instants[0]  # the hiding: small at the samples only
    assert integrated[0] < 0.9 * at_instants[0], (integrated, at_instants)


def test_a_computation_delay_holds_each_force_late():
    """With ``computation_delay=d`` the force acting over sample k is the one the same
    gains computed at sample k - d (zero before).  This checks the wiring only: the run
    equals the sampled car driven by a queue law written here, the first d forces are
    zero, and the delay changes the forces.  (The study's delayed figures have an
    independent second route: augmented-state feedback by hand with the forces late,
    tests/figure_checks.py.)"""
    from suspctl.design.preview.simulate import simulate_sampled

    d = preview_lqr_design(car_model(QC), QW, 1e-6, 0.01, preview_time=0.1)
    t = np.arange(121) * 0.01
    road = CosineBump(0.05, 2.0, at=0.3)
    K = d.gains["K"]
    for late in (1, 3):
        queue = [np.zeros(1)] * late

        def law(x, v, r, queue=queue):
            queue.append(-K @ np.concatenate([x, v]))
            return queue.pop(0), None

        res = d.simulate(road, t, substeps=4, computation_delay=late, speed=10.0)
        ref = simulate_sampled(d, law, road, t, 4, speed=10.0)
        assert np.array_equal(np.asarray(res["force"]), np.asarray(ref["force"]))
        acting = np.asarray(res["force"])[::4]
        assert np.all(acting[:late] == 0.0) and np.abs(acting).max() > 100.0
        undelayed = np.asarray(d.simulate(road, t, substeps=4, speed=10.0)["force"])[::4]
        assert np.abs(acting - undelayed).max() > 10.0
    for bad in (-1, 1.0, True, None):
        with pytest.raises(ValueError, match="computation_delay"):
            d.simulate(road, t, substeps=4, computation_delay=bad, speed=10.0)
