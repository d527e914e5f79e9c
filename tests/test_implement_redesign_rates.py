"""slowest_redesigned_rate: the walk down a grid of redesigns, on designs whose figures
are known functions of the sample time, and on a preview LQR of a user's SUV."""

import numpy as np
import pytest

from suspctl.errors import InfeasibleDesignError, SampleTimeError, UnstableSystemError
from suspctl.implement import slowest_redesigned_rate

DTS = [0.01, 0.02, 0.03, 0.04, 0.05]


def _walk(figure, refuse_from=None, unstable_from=None, tol=0.05):
    def build(dt):
        if refuse_from is not None and dt >= refuse_from:
            raise SampleTimeError(f"dt = {dt:g} s cannot resolve the mode")
        return dt

    def evaluate(dt):
        if unstable_from is not None and dt >= unstable_from:
            raise UnstableSystemError("diverges")
        return {"rms": figure(dt), "peak": 1.0, "zero": 0.0}
    return slowest_redesigned_rate(build, evaluate, DTS, {"rms": 1.0, "peak": 1.0,
                                                          "zero": 0.0}, tol)


def test_the_walk_stops_at_the_first_rate_worse_than_the_band():
    r = _walk(lambda dt: 1.0 + 2.0 * (dt - 0.01))  # 2 % worse per 10 ms
    assert r["dt_s"] == 0.03 and r["rate_hz"] == pytest.approx(1 / 0.03)
    assert r["stopped_by"]["dt_s"] == 0.04 and r["stopped_by"]["reason"] == "worse"
    assert r["stopped_by"]["figure"] == "rms"
    assert r["stopped_by"]["excess"] == pytest.approx(0.06)
    assert [st for _dt, _f, st in r["rows"]] == ["within", "within", "within", "worse"]


def test_better_figures_are_within_however_much_better():
    r = _walk(lambda dt: 0.1)  # 90 % better everywhere
    assert r["dt_s"] == DTS[-1] and r["stopped_by"]["reason"] == "end of grid"


def test_a_refused_rate_and_an_unstable_loop_stop_the_walk_with_their_cause():
    r = _walk(lambda dt: 1.0, refuse_from=0.035)
    assert r["dt_s"] == 0.03 and r["stopped_by"]["reason"] == "refused"
    assert "cannot resolve" in r["stopped_by"]["message"]
    r = _walk(lambda dt: 1.0, unstable_from=0.02)
    assert r["dt_s"] == 0.01 and r["stopped_by"] == {"dt_s": 0.02, "reason": "unstable"}


def test_worse_already_at_the_first_rate_gives_none():
    r = _walk(lambda dt: 1.2)
    assert r["dt_s"] is None and r["rate_hz"] is None
    assert r["stopped_by"]["dt_s"] == 0.01


def test_bad_grids_and_tolerances_are_refused():
    for dts in ([], [0.02, 0.01], [0.01, float("nan")], [0.0, 0.01]):
        with pytest.raises(ValueError):
            slowest_redesigned_rate(lambda dt: dt, lambda d: {}, dts, {})
    for tol in (0.0, -0.1, float("inf")):
        with pytest.raises(ValueError, match="tolerance"):
            slowest_redesigned_rate(lambda dt: dt, lambda d: {}, DTS, {}, tol)
    with pytest.raises(ZeroDivisionError):  # an error that is no refusal is not swallowed
        slowest_redesigned_rate(lambda dt: 1 / 0, lambda d: {}, DTS, {"a": 1.0})


def test_a_fault_is_not_a_result():
    """A bare ValueError in build (a shape bug, not the design's refusal), a figure that
    is missing or not finite, and a reference that is empty, negative or not finite are
    errors, not a slowest rate."""
    def shape_bug(dt):
        raise ValueError("matmul: Input operand 1 has a mismatch")
    with pytest.raises(ValueError, match="matmul"):
        slowest_redesigned_rate(shape_bug, lambda d: {"a": 1.0}, DTS, {"a": 1.0})
    for figures in ({"a": float("nan")}, {"b": 1.0}):
        with pytest.raises(ValueError, match="finite"):
            slowest_redesigned_rate(lambda dt: dt, lambda d, f=figures: f, DTS, {"a": 1.0})
    for ref in ({}, {"a": -1.0}, {"a": float("nan")}, {"a": float("inf")}, {"a": 0.0}):
        with pytest.raises(ValueError, match="reference"):
            slowest_redesigned_rate(lambda dt: dt, lambda d: {"a": 1.0}, DTS, ref)


def test_a_preview_lqr_of_a_users_suv_is_refused_below_four_samples_per_mode():
    """The preview LQR's own rule stops the walk: the SUV's wheel hop (about 10 Hz)
    needs more than four samples per period."""
    from suspctl.design.preview import preview_lqr_design
    from suspctl.model import car_model
    from tests.cars import suv

    model = car_model(suv(seat=False, tyre_damping=0.0))
    w = {"heave_acc": 1.0, **{f"travel_{c}": 1e3 for c in ("fl", "fr", "rl", "rr")}}
    lam = np.linalg.eigvals(np.asarray(model.plant.A))
    dt_max = np.pi / 2 / np.abs(lam.imag).max()
    dts = [0.5 * dt_max, 0.9 * dt_max, 1.1 * dt_max, 1.5 * dt_max]
    r = slowest_redesigned_rate(
        lambda dt: preview_lqr_design(model, w, 1e-6, dt, preview_time=0.1),
        lambda d: {"cost": d.expected_cost()}, dts, {"cost": 1e9})
    assert r["dt_s"] == dts[1] and r["stopped_by"]["reason"] == "refused"
    assert "four samples per period" in r["stopped_by"]["message"]


def test_an_infeasible_design_is_a_refusal():
    def build(dt):
        if dt > 0.02:
            raise InfeasibleDesignError("no stabilising solution")
        return dt
    r = slowest_redesigned_rate(build, lambda d: {"a": 1.0}, DTS, {"a": 1.0})
    assert r["dt_s"] == 0.02 and r["stopped_by"]["reason"] == "refused"
