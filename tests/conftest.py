import matplotlib

matplotlib.use("Agg")

import pytest

from suspctl import presets


@pytest.fixture(params=presets.names())
def preset(request):
    return presets.get(request.param)
