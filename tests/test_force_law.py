"""The compiled force law of the nonlinear car is the numpy one, to the last bit."""

import numpy as np
import pytest

from suspctl import presets
from suspctl.design import rules, skyhook_design
from suspctl.model import car_model
from suspctl.nonlinear.forces import _kernel, force_law
from suspctl.nonlinear.system import assemble
from suspctl.report.nonlinear_section import typical_limits

pytestmark = pytest.mark.skipif(_kernel() is None, reason="numba not installed")


def _laws():
    """Every limit on, semi-active and not, on a quarter and a full car."""
    for name in ("study002", "study000"):
        params = presets.get(name).params
        model = car_model(params)
        c = rules.skyhook_coefficients(model, 0.7)
        sky = skyhook_design(model.plant, {a: 3 * v for a, v in c.items()})
        lim = typical_limits(params)
        for limits in (lim, lim.semi_active(*rules.semi_active_damper_range(params))):
            yield force_law(assemble(params, limits, sky))


@pytest.mark.parametrize("law", list(_laws()))
def test_compiled_law_is_the_numpy_law(law):
    rng = np.random.default_rng(3)
    ns = sum(sl.stop - sl.start for sl in law.sys.srows.values())
    # signals from small to far past every limit (travel 0.1 m, forces 1e4 N), both signs
    s = rng.standard_normal((40, ns)) * rng.choice([1e-3, 0.1, 1e4, 1e5], size=(40, ns))
    ref = law._numpy(s, None)
    got = law(s)
    assert np.array_equal(got, ref)
    assert np.count_nonzero(ref) > ref.size // 4  # the limits act on these signals
    prev = ref + rng.standard_normal(ref.shape)
    new, err, size = law.update(s, prev)
    assert np.array_equal(new, ref)
    assert err == np.abs(ref - prev).max() and size == np.abs(ref).max()
    rows = np.array([0])
    assert np.array_equal(law(s[:1], rows), law._numpy(s[:1], rows))


def test_a_nan_never_converges():
    law = next(iter(_laws()))
    ns = sum(sl.stop - sl.start for sl in law.sys.srows.values())
    s = np.zeros((1, ns))
    nu = law(s)
    nu_nan = nu.copy()
    nu_nan[0, 0] = np.nan
    _, err, _ = law.update(s, nu_nan)
    assert np.isnan(err)
