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
    Acl = pm.Ad - pm.Bd @ d.gains["Kx"]
    Hinv = np.linalg.solve(pm.R + pm.Bd.T @ P @ pm.Bd, pm.Bd.T)
    lam, V = np.linalg.eig(Acl)
    rho = float(np.abs(lam).max())
    kappa = np.linalg.cond(V)
    for c, road in enumerate(pm.roads):
        N = pm.samples[road]
        cols = [pm.slots.index((c, i)) for i in range(N)]
        Kc = d.gains["Kv"][:, cols]
        closed = np.stack([Hinv @ np.linalg.matrix_power(Acl.T, i) @ P @ pm.Gd[:, c]
                           for i in range(N)], axis=1)
        np.testing.assert_allclose(Kc, closed, atol=1e-8 * np.abs(closed).max())
        norms = np.linalg.norm(Kc, axis=0)
        bound = kappa * np.linalg.norm(Hinv, 2) * np.linalg.norm(P @ pm.Gd[:, c]) * rho ** np.arange(N)
        assert np.all(norms <= bound * (1 + 1e-9))
        assert norms[-1] < 0.5 * norms.max()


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


def test_held_force_cost_is_the_continuous_cost_over_each_sample():
    """Second route for held_force_cost: the trajectory over one sample (exact, by expm)
    and the cost integrated by Simpson's rule, for a random stable system."""
    import scipy.integrate
    import scipy.linalg

    from suspctl.design.preview.model import held_force_cost

    rng = np.random.default_rng(3)
    n, m, dt = 4, 2, 0.02
    A = rng.normal(size=(n, n)) - 3.0 * np.eye(n)
    B = rng.normal(size=(n, m))
    C, D = rng.normal(size=(3, n)), rng.normal(size=(3, m))
    Q, N, R = C.T @ C, C.T @ D, D.T @ D + 0.1 * np.eye(m)
    Qd, Rd, Nd = held_force_cost(A, B, Q, R, N, dt)
    x0, F = rng.normal(size=n), rng.normal(size=m)
    s = np.linspace(0.0, dt, 2001)
    xs = [scipy.linalg.expm(A * t) @ x0 + np.linalg.solve(A, scipy.linalg.expm(A * t)
                                                          - np.eye(n)) @ B @ F for t in s]
    integrand = [x @ Q @ x + 2 * x @ N @ F + F @ R @ F for x in xs]
    exact = scipy.integrate.simpson(integrand, x=s) / dt
    ours = x0 @ Qd @ x0 + 2 * x0 @ Nd @ F + F @ Rd @ F
    assert ours == pytest.approx(exact, rel=1e-9)
    # weighting the sample instant alone is another (wrong) number
    assert abs(x0 @ Q @ x0 + 2 * x0 @ N @ F + F @ R @ F - exact) > 1e-3 * abs(exact)


def test_a_comfort_weighted_design_does_not_hide_body_acceleration_between_samples(
        monkeypatch):
    """With the outputs weighted at the sample instants alone, a large comfort weight
    nulls the held force's body acceleration at the samples and leaves it between them;
    with the cost integrated over each sample (held_force_cost) the design is the more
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
    monkeypatch.setattr(preview_model_module, "held_force_cost",
                        lambda A, B, Q, R, N, dt: (Q, R, N))  # the samples alone
    at_instants = rms_of(preview_lqr_design(model, comfort, 1e-6, 0.02, preview_time=0.0))
    assert at_instants[1] < 0.1 * at_instants[0]  # the hiding: small at the samples only
    assert integrated[0] < 0.9 * at_instants[0], (integrated, at_instants)
