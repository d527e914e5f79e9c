"""Edge cases found in review: a peak beyond the window, too few samples, and bad
uncertainty or limit input, each with a named error or a failing spec."""

import numpy as np
import pytest

from suspctl import presets
from suspctl.analysis import step_metrics
from suspctl.design import LimitSet
from suspctl.errors import InvalidRangeError, UnknownNameError
from suspctl.uncertain import Range, UncertainCar


def test_a_response_still_above_its_final_value_at_the_window_end_has_no_overshoot():
    t = np.linspace(0.0, 3.0, 301)
    y = 1 - np.exp(-0.5 * t) * np.cos(0.8 * t)       # peaks at about 3.9 s, beyond the window
    m = step_metrics(t, y, final_value=1.0)
    assert np.isinf(m.overshoot_pct) and np.isnan(m.peak_time)
    longer = np.linspace(0.0, 12.0, 1201)
    full = step_metrics(longer, 1 - np.exp(-0.5 * longer) * np.cos(0.8 * longer), final_value=1.0)
    assert np.isfinite(full.overshoot_pct) and full.peak_time > 3.0


def test_step_metrics_needs_samples_after_the_step():
    t = np.linspace(0.0, 3.0, 301)
    with pytest.raises(ValueError, match="t_step"):
        step_metrics(t, 1 - np.exp(-2 * t), final_value=1.0, t_step=3.0)
    with pytest.raises(ValueError, match="at least 2"):
        step_metrics(t[:1], t[:1], final_value=1.0)


def test_bad_uncertainty_fields_are_named():
    car = presets.get("study002").params
    with pytest.raises(InvalidRangeError, match="nominal value is 0"):
        UncertainCar(car, [Range("tyre_damping", 0.0, 100.0, also=("damping",))])
    for path in ("sprung_mass.x", "nope.x"):
        with pytest.raises(UnknownNameError, match="QuarterCar"):
            UncertainCar(car, [Range(path, 1.0, 2.0)])


@pytest.mark.parametrize("stroke", ["a", np.array([0.1, 0.2]), -0.1, float("nan")])
def test_limit_set_refuses_non_numbers(stroke):
    with pytest.raises(ValueError, match="LimitSet.stroke"):
        LimitSet(stroke, 1000.0)


def test_simulate_batch_names_a_bad_initial_state():
    from suspctl.plants import plant
    from suspctl.sim import simulate_batch, time_vector

    p = plant(presets.get("study002").params)
    t = time_vector(0.2, 1e-3)
    u = np.zeros((p.ninputs, t.size))
    with pytest.raises(ValueError, match="x0 contains NaN"):
        simulate_batch([p], t, u, x0=np.full(p.nstates, np.nan))
    with pytest.raises(ValueError, match="x0 must have shape"):
        simulate_batch([p], t, u, x0=np.zeros(p.nstates + 1))
