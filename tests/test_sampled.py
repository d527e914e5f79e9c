"""Sampled preview controllers on a car integrated at a finer step (the preview study's
and the comparison's sampled rows): the fine run agrees with the discrete loop at the
samples when the road is linear between them, sees a short bump the samples miss, and
refuses what it cannot do."""

import numpy as np
import pytest

from suspctl.design.preview import preview_lqr_design, simulate_sampled
from suspctl.design.preview.mpc import MpcLimits, PreviewMpc
from suspctl.model import car_model
from suspctl.nonlinear import Limits
from suspctl.report.preview_rows import sampled_run
from suspctl.roads import CosineBump
from suspctl.sim import time_vector
from suspctl.specs import Scenario
from tests.cars import QC, suv
from tests.test_preview import QW

POTHOLE = CosineBump(-0.05, 1.0, at=5.0)  # 67 ms at 15 m/s: under 7 samples of 10 ms


def _full_weights():
    corners = ("fl", "fr", "rl", "rr")
    return {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
            **{f"travel_{c}": 1e3 for c in corners}, **{f"tyre_defl_{c}": 1e4 for c in corners}}


def test_fine_run_on_the_sampled_road_is_the_discrete_loop_at_the_samples():
    d = preview_lqr_design(car_model(QC), QW, 1e-6, 0.01, preview_time=0.2)
    t = time_vector(2.0, 0.01)
    coarse = d.simulate(POTHOLE, t, speed=15.0)
    R = d.road_samples(POTHOLE, t, speed=15.0)
    heights = {"road": R[0, :t.size]}  # samples: the plant sees them linear in between
    K = d.gains["K"]
    fine = simulate_sampled(d, lambda x, v, r: (-K @ np.concatenate([x, v]), None), heights,
                            t, 8)
    assert fine.t.size == (t.size - 1) * 8 + 1
    np.testing.assert_allclose(fine.t[::8], t, atol=1e-12)
    for name in ("heave_acc", "travel", "force"):
        scale = np.abs(coarse[name]).max()
        assert np.abs(fine[name][::8] - coarse[name]).max() <= 1e-9 * scale, name


def test_the_fine_run_sees_the_pothole_the_samples_miss():
    d = preview_lqr_design(car_model(QC), QW, 1e-6, 0.01, preview_time=0.2)
    t = time_vector(2.0, 0.01)
    at_samples = np.abs(d.simulate(POTHOLE, t, speed=15.0)["heave_acc"]).max()
    runs = [d.simulate(POTHOLE, t, substeps=n, speed=15.0) for n in (5, 80)]
    i = runs[0].output_names.index("heave_acc")
    steps = [np.abs(r["heave_acc"]).max() for r in runs]
    peaks = [max(p, np.abs(r.before_update[i, 1:]).max()) for p, r in zip(steps, runs)]
    # the road between the samples is not linear: the same fine run on the samples joined
    # by straight lines misses 7 % of the pothole's peak (9.07 against 8.42 m/s², whose
    # peak is at a sample: the discrete loop's to round-off)
    R = d.road_samples(POTHOLE, t, speed=15.0)
    K = d.gains["K"]
    on_lines = simulate_sampled(d, lambda x, v, r: (-K @ np.concatenate([x, v]), None),
                                {"road": R[0, :t.size]}, t, 80)
    line_peak = max(np.abs(on_lines["heave_acc"]).max(),
                    np.abs(on_lines.before_update[i, 1:]).max())
    assert peaks[1] > 1.05 * line_peak and line_peak >= at_samples * (1 - 1e-12)
    # the held force steps at each sample (by up to 8.9 m/s² here): the left limits
    # before each update are the fine run's values just before the sample (extrapolated
    # from its two steps before it), not those after the update
    S, y = 80, runs[1]["heave_acc"]
    k = np.arange(1, t.size)
    left = 2 * y[k * S - 1] - y[k * S - 2]
    jump = np.abs(y[k * S] - left).max()
    assert jump > 0.5 * peaks[1]
    assert np.abs(runs[1].before_update[i, 1:] - left).max() <= 2e-3 * jump
    # with them the peak at 2 ms is within 0.5 % of 0.125 ms
    assert abs(peaks[0] - peaks[1]) <= 5e-3 * peaks[1]


def test_mpc_on_the_nonlinear_car_with_no_limit_is_the_fine_linear_run_of_an_own_car():
    model = car_model(suv(seat=False))
    d = preview_lqr_design(model, _full_weights(), 1e-6, 0.02, preview_time=0.1)
    mpc = PreviewMpc(d, 0.3, MpcLimits(force=1e9))
    t = time_vector(1.0, 0.02)
    kw = {"speed": 12.0, "wheelbase": model.params.wheelbase}
    road = CosineBump(0.03, 0.8, at=4.0)
    lin = mpc.simulate(road, t, substeps=10, **kw)
    nl = mpc.simulate_nonlinear(model.params, road, t, Limits(), substeps=10, fine=True, **kw)
    lq = d.simulate(road, t, substeps=10, **kw)
    assert nl.t.size == lin.t.size == (t.size - 1) * 10 + 1
    for name in ("heave_acc", "travel_rl", "force_fr"):
        scale = np.abs(lq[name]).max()
        assert scale > 0
        assert np.abs(lin[name] - lq[name]).max() <= 1e-6 * scale, name
        assert np.abs(nl[name] - lin[name]).max() <= 1e-6 * scale, name


def test_bad_substeps_and_a_step_that_does_not_divide_the_sample_time_are_refused():
    d = preview_lqr_design(car_model(QC), QW, 1e-6, 0.01, preview_time=0.1)
    t = time_vector(0.5, 0.01)
    for bad in (0, -2, 2.5, True):
        with pytest.raises(ValueError, match="substeps"):
            d.simulate(POTHOLE, t, substeps=bad, speed=15.0)
    sc = Scenario("pothole", POTHOLE, duration=0.5, dt=0.003, speed=15.0)
    with pytest.raises(ValueError, match="does not divide"):
        sampled_run(d, sc)
