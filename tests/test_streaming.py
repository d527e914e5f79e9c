"""Streaming metrics (simulate_batch(..., reduce=...)) equal the same metrics of the
full response, and stay in bounded memory."""

import tracemalloc

import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.analysis.comfort import weighted_rms
from suspctl.analysis.metrics import first_peak, peak, rms
from suspctl.plants import plant_batch
from suspctl.sim import simulate_batch, time_vector
from suspctl.streaming import FirstPeak, Peak, Rms, TyreLoadRatio, WeightedRms


def _rel(a, ref):
    return np.abs(a - ref).max() / np.abs(ref).max()


def _full_car_batch(n, duration):
    car = presets.get("study001").params
    b = plant_batch(car, fields={"fl.damping": car.fl.damping * np.linspace(0.3, 3.0, n)})
    t = time_vector(duration, 1e-3)
    u = np.zeros((len(b.inputs), t.size))
    u[0] = roads.HalfSineBump(0.05, 1.0, at=5.0).height(10.0 * t)
    u[1] = 0.5 * u[0]
    return b, t, u


@pytest.mark.parametrize("engine,chunk,tile", [("numpy", 5, 7000), ("auto", 128, None)])
def test_streamed_metrics_equal_the_unreduced_ones(monkeypatch, engine, chunk, tile):
    from suspctl.sim import batch as sim

    if tile:  # many time tiles and design chunks: every carry across a boundary is used
        monkeypatch.setattr(sim, "_TILE_BYTES", {"numba": tile, "numpy": tile})
    b, t, u = _full_car_batch(12, 2.5)
    metrics = [Rms("heave_acc"), Rms("travel_fl", window=(0.5, 2.0), name="rms_win"),
               Peak("seat_acc"), Peak("travel_fl", window=(1.0, None), name="peak_late"),
               FirstPeak("heave_acc"), FirstPeak("travel_fl", 0.3, name="fp30"),
               WeightedRms("seat_acc"), TyreLoadRatio("tyre_defl_fl", 0.02)]
    r = simulate_batch(b, t, u, reduce=metrics, engine=engine, chunk=chunk)
    names = ["heave_acc", "travel_fl", "seat_acc", "tyre_defl_fl"]
    y = simulate_batch(b, t, u, outputs=names).outputs
    tol = 1e-12
    assert _rel(r["rms_heave_acc"], rms(t, y[:, 0])) < tol
    assert _rel(r["rms_win"], rms(t, y[:, 1], (0.5, 2.0))) < tol
    pk, pt = peak(t, y[:, 2])
    assert _rel(r["peak_seat_acc"], pk) < tol
    np.testing.assert_array_equal(r["peak_seat_acc_time"], pt)
    pk, pt = peak(t, y[:, 1], (1.0, None))
    assert _rel(r["peak_late"], pk) < tol and np.array_equal(r["peak_late_time"], pt)
    for key, k, thr in (("first_peak_heave_acc", 0, 0.01), ("fp30", 1, 0.3)):
        ref = np.array([first_peak(t, y[i, k], thr) for i in range(len(b))])
        assert _rel(r[key], ref[:, 0]) < tol
        np.testing.assert_array_equal(r[f"{key}_time"], ref[:, 1])
    ref = np.array([weighted_rms(t, y[i, 2]) for i in range(len(b))])
    assert _rel(r["weighted_rms_seat_acc"], ref) < tol
    assert _rel(r["tyre_load_ratio_tyre_defl_fl"], peak(t, y[:, 3])[0] / 0.02) < tol
    # the first peak is a genuine interior extremum, not the window's edge
    assert np.all(r["fp30_time"] > t[0]) and np.all(r["fp30_time"] < t[-1])


@pytest.mark.parametrize("engine,chunk", [("auto", None), ("numpy", 100)])
def test_streaming_memory_stays_bounded(engine, chunk):
    """N = 800 designs x 3 outputs x 5001 samples would be 92 MiB of outputs; the
    streamed path allocates a bounded working set however many designs there are."""
    car = presets.get("study002").params
    t = time_vector(5.0, 1e-3)
    u = np.zeros((2, t.size))
    u[0] = roads.HalfSineBump(0.05, 1.0, at=5.0).height(10.0 * t)
    outs = ["heave_acc", "travel", "tyre_force"]
    metrics = [Rms(o) for o in outs] + [Peak(o) for o in outs]
    peaks = {}
    for n in (200, 800):
        b = plant_batch(car, fields={"damping": np.linspace(500.0, 4000.0, n)})
        simulate_batch(b, t[:50], u[:, :50], reduce=metrics, engine=engine)  # compile
        tracemalloc.start()
        simulate_batch(b, t, u, reduce=metrics, engine=engine, chunk=chunk)
        peaks[n] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    full = 800 * len(outs) * t.size * 8
    assert peaks[800] < 0.4 * full
    assert peaks[800] < 1.5 * peaks[200] + 2**20  # does not grow with N


def test_reduce_errors_are_clear():
    b, t, u = _full_car_batch(2, 0.5)
    with pytest.raises(KeyError, match="unknown output 'nope'"):
        simulate_batch(b, t, u, reduce=[Rms("nope")])
    with pytest.raises(ValueError, match="named"):
        simulate_batch(b, t, u, reduce=[Rms("heave"), Rms("heave")])
    with pytest.raises(ValueError, match="no out= or outputs="):
        simulate_batch(b, t, u, reduce=[Rms("heave")], outputs=["heave"])
    with pytest.raises(TypeError, match="streaming metrics"):
        simulate_batch(b, t, u, reduce=["rms"])
    with pytest.raises(ValueError, match="static_load"):
        TyreLoadRatio("tyre_defl_fl", -1.0)
    with pytest.raises(ValueError, match="fewer than 2 samples"):
        simulate_batch(b, t, u, reduce=[Rms("heave", window=(0.2, 0.2))])
