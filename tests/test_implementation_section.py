"""The report helper add_implementation_section: it records the four ids per design
from the same computations the implement modules give, and shows both tables."""

import numpy as np
import pytest
from cars import QC

from suspctl.design import lqr_design, rules, skyhook_design
from suspctl.implement import (
    disk_margins,
    estimated_design,
    road_table,
    sampled_design,
    sampled_metrics,
    sensor_set,
)
from suspctl.model import car_model
from suspctl.report import Report
from suspctl.report.implementation_section import add_implementation_section
from suspctl.roads import ISO8608


def test_section_records_the_ids_and_they_match_the_modules(tmp_path):
    model = car_model(QC)
    lqr = lqr_design(model.plant, rules.bryson_weights(model, 0.08, comfort=1.0),
                     force_weight=1 / 2500.0**2)
    sky = skyhook_design(model.plant, 2000.0)
    road = ISO8608("C", seed=7, fade_in=1.0)
    rep = Report("t", "t", "t")
    add_implementation_section(rep, {"lqr.quarter": lqr, "skyhook.quarter": sky,
                                     "passive.quarter": None}, road, 3.0,
                               sets=("all",), speed=20.0)
    ids = {f["id"]: f["ours"] for f in rep.results()["figures"]}
    assert "skyhook.quarter.estimated.rms_heave_acc" in ids  # it reads heave_vel: estimated
    assert not any(i.startswith("passive.") for i in ids)
    for key in ("estimated.rms_heave_acc", "sampled.rms_heave_acc", "slowest_rate_hz",
                "disk_margin_db"):
        assert f"lqr.quarter.{key}" in ids
    table = road_table(road, 3.0, speed=20.0)
    e = estimated_design(lqr, sensor_set(lqr.plant, "all"))
    from suspctl.implement import ideal_metrics

    assert np.isclose(ids["lqr.quarter.estimated.rms_heave_acc"],
                      ideal_metrics(e, table, 3.0)["rms_heave_acc"], rtol=1e-9)
    assert np.isclose(ids["lqr.quarter.sampled.rms_heave_acc"],
                      sampled_metrics(sampled_design(lqr, 1e-3, 1), table, 3.0)["rms_heave_acc"],
                      rtol=1e-9)
    assert np.isclose(ids["lqr.quarter.disk_margin_db"],
                      disk_margins(lqr).all_loops["gain_margin_db"], rtol=1e-9)
    html = rep.html()
    assert "From design to the car" in html and "passive.quarter" in html


@pytest.mark.parametrize("study", ["comparison", "003", "004", "robustness"])
def test_every_study_with_linear_active_designs_shows_design_to_the_car(fast_reports, study):
    """Issue 22 §5: the comparison, 003 (SAS), 004 (cascade PD) and the robustness study
    (every family on its nominal cars) take each active design through sensors, sampling
    and margins on their pages."""
    page = (fast_reports / study / "index.html").read_text(encoding="utf-8")
    assert "From design to the car" in page
    assert "all-loop disk margin" in page
    assert "slowest rate within 5%" in page
