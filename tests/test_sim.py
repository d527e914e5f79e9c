import dataclasses

import control
import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.plants import PlantBatch, plant, plant_batch, quarter_car
from suspctl.sim import BatchResponse, discretise, simulate, simulate_batch, time_vector

QC = presets.get("study002").params


def _rel_err(y, ref):
    """Largest error of each output relative to that output's largest magnitude."""
    scale = np.maximum(np.abs(ref).max(axis=-1, keepdims=True), 1e-300)
    tiny = np.abs(ref).max(axis=-1) < 1e-14  # outputs that are exactly zero
    err = np.abs(y - ref) / scale
    err[tiny] = np.abs(y - ref)[tiny]
    return err.max()


@pytest.mark.parametrize("name", ["study002", "study003", "study004", "study001",
                                  "study000_absorber"])
@pytest.mark.parametrize("method", ["foh"])
def test_simulate_agrees_with_forced_response(name, method):
    car = presets.get(name).params
    sys = plant(car)
    t = time_vector(4.0, 1e-3)
    rng = np.random.default_rng(0)
    u = np.cumsum(rng.normal(size=(sys.ninputs, t.size)), axis=1) * 1e-3  # rough but FOH-exact
    u[len(u) // 2:] *= 100.0  # forces [N] on the scale of roads [mm]
    ours = simulate(sys, u, t, method=method)
    ref = control.forced_response(sys, t, u).outputs
    assert _rel_err(ours.outputs, ref) < 1e-9


def test_zero_order_hold_differs_from_foh_and_matches_a_sampled_system():
    sys = quarter_car(QC)
    t = time_vector(2.0, 2e-3)
    u = {"road": 0.05 * np.sin(2 * np.pi * 1.5 * t)}
    zoh = simulate(sys, u, t, method="zoh")
    dsys = control.c2d(sys, 2e-3, method="zoh")
    ref = control.forced_response(dsys, t, np.vstack([u["road"], 0 * t])).outputs
    assert _rel_err(zoh.outputs, ref) < 1e-9
    foh = simulate(sys, u, t)
    assert np.abs(foh["heave"] - zoh["heave"]).max() > 1e-6


def test_batch_of_different_quarter_cars_equals_single_simulations():
    cars = [dataclasses.replace(QC, damping=c, sprung_mass=m)
            for c, m in [(500.0, 180.0), (1400.0, 210.0), (3000.0, 260.0), (9000.0, 200.0)]]
    systems = [quarter_car(c) for c in cars]
    t = time_vector(3.0, 1e-3)
    u = np.zeros((2, t.size))
    u[0] = roads.HalfSineBump(0.1, 1.0).height(10.0 * t)
    batch = simulate_batch(systems, t, u)
    assert isinstance(batch, BatchResponse)
    assert batch.outputs.shape == (4, len(systems[0].output_labels), t.size)
    assert np.asarray(batch).shape == batch.outputs.shape
    for k, sys in enumerate(systems):
        ref = control.forced_response(sys, t, u).outputs
        assert _rel_err(batch.outputs[k], ref) < 1e-9


def test_batch_of_one_agrees_with_forced_response_and_per_design_inputs():
    car = presets.get("study001").params
    t = time_vector(2.0, 1e-3)
    batch = plant_batch(car, fields={"fl.damping": [600.0, 900.0, 1500.0]})
    rng = np.random.default_rng(1)
    u = rng.normal(size=(3, len(batch.inputs), t.size)) * 1e-3
    res = simulate_batch(batch, t, u)
    for k in range(3):
        ref = control.forced_response(batch.system(k), t, u[k]).outputs
        assert _rel_err(res.outputs[k], ref) < 1e-9


def test_parameter_field_batch_equals_rebuilt_plants():
    vals = np.array([15.0, 21.0, 40.0])
    batch = plant_batch(QC, fields={"unsprung_mass": vals, "tyre_stiffness": 12 * QC.spring_stiffness * vals / 21})
    for k, m in enumerate(vals):
        sys = quarter_car(dataclasses.replace(QC, unsprung_mass=m,
                                              tyre_stiffness=12 * QC.spring_stiffness * m / 21))
        np.testing.assert_allclose(batch.A[k], sys.A, rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(batch.C[k], sys.C, rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(batch.D[k], sys.D, rtol=1e-13, atol=1e-12)


def test_dense_fallback_is_exact_too(monkeypatch):
    from suspctl.sim import discrete

    monkeypatch.setattr(discrete, "_MODAL_COND_LIMIT", 0.0)  # force the dense path
    sys = quarter_car(QC)
    t = time_vector(1.0, 1e-3)
    u = np.vstack([0.05 * (t > 0.2), 0 * t])
    ref = control.forced_response(sys, t, u).outputs
    assert _rel_err(simulate(sys, u, t).outputs, ref) < 1e-9


def test_repeated_eigenvalues_of_a_symmetric_full_car():
    c = presets.get("study000").params  # identical front corners: repeated wheel-hop modes
    sys = plant(c)
    t = time_vector(2.0, 1e-3)
    u = np.zeros((8, t.size))
    u[0] = 0.02 * (t > 0.1)
    ref = control.forced_response(sys, t, u).outputs
    assert _rel_err(simulate(sys, u, t).outputs, ref) < 1e-9


def test_initial_state_free_response():
    sys = quarter_car(QC)
    t = time_vector(2.0, 1e-3)
    x0 = np.array([0.05, 0.0, 0.0, 0.0])
    ours = simulate(sys, {}, t, x0=x0)
    ref = control.forced_response(sys, t, 0.0, initial_state=x0).outputs
    assert _rel_err(ours.outputs, ref) < 1e-9
    np.testing.assert_allclose(ours.final_state[0], ref[0, -1], rtol=1e-9)


def test_simulate_on_a_road_profile_by_name():
    car = presets.get("study003").params
    res = simulate(plant(car), roads.Step(0.05, at=1.0), time_vector(3.0, 1e-3),
                   speed=roads.kmh(40), wheelbase=car.wheelbase)
    assert res["road_front"].max() == pytest.approx(0.05)
    assert res["heave"][-1] == pytest.approx(0.05, rel=0.05)
    window = res.window(1.0, 2.0)
    assert window.t[0] == pytest.approx(1.0) and window.t[-1] == pytest.approx(2.0)
    with pytest.raises(KeyError, match="unknown signal 'nope'"):
        res["nope"]


def test_bad_inputs_are_clear_errors():
    sys = quarter_car(QC)
    t = time_vector(1.0, 1e-3)
    with pytest.raises(ValueError, match="shape"):
        simulate(sys, np.zeros((3, t.size)), t)
    with pytest.raises(ValueError, match="evenly spaced"):
        simulate(sys, {}, np.array([0.0, 0.1, 0.3]))
    with pytest.raises(ValueError, match="NaN"):
        simulate(sys, {"road": np.full(t.size, np.nan)}, t)
    with pytest.raises(KeyError, match="unknown input 'roads'"):
        simulate(sys, {"roads": 0.0}, t)
    with pytest.raises(ValueError, match="method"):
        discretise(sys.A, sys.B, 1e-3, method="tustin")
    with pytest.raises(ValueError, match="differs in structure"):
        PlantBatch.from_systems([sys, plant(presets.get("study003").params)])


# --- issue 13: kernels, out= buffers, near-critical damping -------------------------

def _bump_batch(name, field, n, duration=1.0):
    car = presets.get(name).params
    obj = car
    for part in field.split("."):
        obj = getattr(obj, part)
    batch = plant_batch(car, fields={field: float(obj) * np.linspace(0.5, 1.5, n)})
    t = time_vector(duration, 1e-3)
    u = np.zeros((len(batch.inputs), t.size))
    u[0] = roads.HalfSineBump(0.05, 1.0, at=1.0).height(10.0 * t)
    u[-1] = 300.0 * np.sin(2 * np.pi * 3.0 * t)  # an actuator force too [N]
    return batch, t, u


@pytest.mark.parametrize("small_tiles", [False, True])
def test_numba_and_numpy_engines_agree_and_match_forced_response(monkeypatch, small_tiles):
    import suspctl._kernels as kernels
    from suspctl.sim import batch as sim

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    if small_tiles:  # many time tiles and design chunks: state carried across both
        monkeypatch.setattr(sim, "_TILE_BYTES", {"numba": 5000, "numpy": 7000})
        monkeypatch.setattr(sim, "_DESIGN_TILE_BYTES", 3000)  # one design's tiles too
    batch, t, u = _bump_batch("study001", "fl.damping", 7)
    a = simulate_batch(batch, t, u, engine="numba", chunk=3)
    b = simulate_batch(batch, t, u, engine="numpy", chunk=4)
    scale = np.abs(b.outputs).max(axis=-1, keepdims=True) + 1e-300
    assert (np.abs(a.outputs - b.outputs) / scale).max() < 1e-12
    np.testing.assert_allclose(a.final_state, b.final_state, rtol=1e-10, atol=1e-14)
    for k in (0, 6):
        ref = control.forced_response(batch.system(k), t, u).outputs
        assert _rel_err(a.outputs[k], ref) < 1e-9
        assert _rel_err(b.outputs[k], ref) < 1e-9
    # per-design inputs through both engines
    U = np.stack([u * (1 + 0.1 * k) for k in range(len(batch))])
    a = simulate_batch(batch, t, U, engine="numba", chunk=2)
    b = simulate_batch(batch, t, U, engine="numpy")
    ref = control.forced_response(batch.system(5), t, U[5]).outputs
    assert _rel_err(a.outputs[5], ref) < 1e-9 and _rel_err(b.outputs[5], ref) < 1e-9


def test_out_buffer_is_filled_in_place_and_checked():
    batch, t, u = _bump_batch("study002", "damping", 4)
    ref = simulate_batch(batch, t, u, outputs=["heave_acc", "travel"])
    buf = np.full((4, 2, t.size), np.nan)
    res = simulate_batch(batch, t, u, outputs=["heave_acc", "travel"], out=buf)
    assert res.outputs is buf
    np.testing.assert_array_equal(buf, ref.outputs)
    with pytest.raises(ValueError, match=r"out must be a writeable float64 array of shape \(4, 2"):
        simulate_batch(batch, t, u, outputs=["heave_acc", "travel"], out=np.empty((4, 3, t.size)))
    with pytest.raises(ValueError, match="engine"):
        simulate_batch(batch, t, u, engine="cuda")


def test_mixed_batch_scatters_modal_and_dense_groups(monkeypatch):

    # a design with an ill-conditioned basis amid well-conditioned ones: two groups,
    # written back to the right rows (the non-contiguous scatter path)
    cstar = _critical_damping()
    cars = [dataclasses.replace(QC, damping=c) for c in (1500.0, cstar * (1 - 1e-10), 800.0)]
    systems = [quarter_car(c) for c in cars]
    t = time_vector(1.0, 1e-3)
    u = np.vstack([0.05 * (t > 0.1), 100.0 * (t > 0.5)])
    res = simulate_batch(systems, t, u)
    for k, s in enumerate(systems):
        assert _rel_err(res.outputs[k], control.forced_response(s, t, u).outputs) < 1e-9


def _mode_turns_real(a_of, lo: float, hi: float) -> float:
    """Damping [N·s/m] in (lo, hi) at which the number of real eigenvalues of the
    state matrix ``a_of(c)`` changes: a mode turns from oscillatory to two real modes
    (bisection)."""
    def n_real(c):
        return int(np.sum(np.linalg.eigvals(a_of(c)).imag == 0))

    assert n_real(lo) != n_real(hi)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if n_real(mid) == n_real(lo) else (lo, mid)
    return lo


def _critical_damping() -> float:
    """Damping [N·s/m] at which the study-002 quarter car's body mode turns from
    oscillatory to two real modes."""
    return _mode_turns_real(
        lambda c: np.asarray(quarter_car(dataclasses.replace(QC, damping=c)).A), 2000.0, 5000.0)


@pytest.mark.parametrize("offset", [1e-4, 1e-6, 1e-8, 1e-10, 1e-12, -1e-6, -1e-10])
def test_near_critically_damped_cars_stay_exact(offset):
    """At critical damping the eigenvectors of a mode pair merge: cond(V) reaches 1e4
    to 1e8 here, where the modal recursion loses 1e-10 .. 1e-4 (measured); the dense
    fallback must take over and keep 1e-9."""
    c = _critical_damping() * (1 - offset)
    sys = quarter_car(dataclasses.replace(QC, damping=c))
    Ad, _, _ = discretise(np.asarray(sys.A), np.asarray(sys.B), 1e-3)
    cond = np.linalg.cond(np.linalg.eig(Ad)[1])
    assert cond > 5e3  # really near-defective
    t = time_vector(2.0, 1e-3)
    u = np.vstack([0.05 * (t > 0.1), 200.0 * np.sin(2 * np.pi * t)])
    ref = control.forced_response(sys, t, u).outputs
    for engine in ("numpy", "auto"):
        assert _rel_err(simulate_batch([sys], t, u, engine=engine).outputs[0], ref) < 1e-9


def _critical_seat_damping(car) -> float:
    """Seat damping [N·s/m] at which the full car's seat mode turns from oscillatory
    to two real modes (eigenvalues of the 16-state plant)."""
    def seat_damped(c):
        return dataclasses.replace(car, seat=dataclasses.replace(car.seat, damping=c))

    return _mode_turns_real(lambda c: np.asarray(plant(seat_damped(c)).A), 1000.0, 30000.0)


@pytest.mark.parametrize("offset", [1e-6, 1e-10, -1e-8])
def test_near_critically_damped_full_car_with_seat_stays_exact(offset):
    """The same near-defective seat mode inside the 16-state full car, batched with
    ordinary designs (modal and dense groups in one chunk), every output, both
    engines: within 1e-9 of forced_response, and the engines equal to 1e-12."""
    car = presets.get("study001").params
    c = _critical_seat_damping(car) * (1 - offset)
    cars = [dataclasses.replace(car, seat=dataclasses.replace(car.seat, damping=d))
            for d in (1000.0, c, 2500.0)]
    systems = [plant(x) for x in cars]
    Ad, _, _ = discretise(np.asarray(systems[1].A), np.asarray(systems[1].B), 1e-3)
    assert np.linalg.cond(np.linalg.eig(Ad)[1]) > 1e4  # really near-defective
    # and the routing sends that design (only) to the dense recursion
    from suspctl import sim
    from suspctl.plants import PlantBatch

    b = PlantBatch.from_systems(systems)
    Ads, Bd0, Bd1 = discretise(b.A, b.B, 1e-3)
    groups = sim.recursion_groups(b.A, 1e-3, Ads, Bd0, Bd1, b.C, b.D, np.zeros(b.A.shape[:2]))
    dense = [np.arange(3)[sel].tolist() for sel, g in groups if type(g).__name__ == "_DenseGroup"]
    assert dense == [[1]], dense
    t = time_vector(1.5, 1e-3)
    u = np.zeros((systems[0].ninputs, t.size))
    u[0] = roads.HalfSineBump(0.05, 1.0, at=2.0).height(10.0 * t)
    u[3] = 0.02 * np.sin(2 * np.pi * 3.0 * t)
    res = {e: simulate_batch(systems, t, u, engine=e).outputs for e in ("numpy", "auto")}
    for k, s in enumerate(systems):
        ref = control.forced_response(s, t, u).outputs
        for e in res:
            assert _rel_err(res[e][k], ref) < 1e-9
    scale = np.abs(res["numpy"]).max(axis=-1, keepdims=True) + 1e-300
    assert (np.abs(res["auto"] - res["numpy"]) / scale).max() < 1e-12
