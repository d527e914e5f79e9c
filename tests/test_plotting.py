import numpy as np

from suspctl import presets, roads
from suspctl.analysis import modes, transmissibility
from suspctl.plants import plant
from suspctl.plotting import (
    figure_png,
    figure_svg,
    plot_frequency_responses,
    plot_poles,
    plot_responses,
)
from suspctl.sim import simulate, time_vector


def _labels(fig):
    return [ax.get_xlabel() for ax in fig.axes] + [ax.get_ylabel() for ax in fig.axes]


def test_every_axis_has_a_unit_and_figures_render():
    car = presets.get("study003").params
    sys = plant(car)
    res = simulate(sys, roads.Step(0.05, at=0.5), time_vector(3.0, 1e-3), speed=11.1,
                   wheelbase=car.wheelbase)
    figs = [
        plot_responses({"passive": res}, ["heave", "heave_acc", "pitch"]),
        plot_frequency_responses({"passive": transmissibility(sys, "road_front", "heave_acc")}),
        plot_poles({"passive": modes(car)}),
    ]
    for fig in figs:
        for text in _labels(fig):
            if text:
                assert "[" in text and "]" in text, text
        svg = figure_svg(fig)
        assert svg.startswith("<svg") and "http://" not in svg.split("xmlns", 1)[0]
        assert figure_png(fig).startswith("data:image/png;base64,")
    # angles are shown in degrees
    assert "[deg]" in figs[0].axes[2].get_ylabel()


def test_library_never_uses_pyplot():
    import pathlib

    import suspctl

    src = pathlib.Path(suspctl.__file__).parent
    for path in src.rglob("*.py"):
        text = path.read_text()
        for banned in ("import matplotlib.pyplot", "from matplotlib import pyplot", "plt.show"):
            assert banned not in text, (path, banned)


def test_limit_and_robustness_plots_draw_on_a_given_axes():
    from matplotlib.figure import Figure

    from suspctl.plotting import plot_limits
    from suspctl.robustness.plots import plot_histograms, plot_worst_versus

    fig = Figure()
    ax = fig.subplots()
    assert plot_limits({"lqr": (1.0, 0.9, True)}, "comfort", ax=ax) is fig
    assert plot_histograms({"lqr": np.array([1.0, 2.0, np.inf])}, "x", ax=ax) is fig
    assert plot_worst_versus([210.0, 320.0], {"lqr": [1.0, 1.2]}, "m", "y", ax=ax) is fig
    assert len(fig.axes) == 1
