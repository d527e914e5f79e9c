"""Figures on a search bound or at a grid/window edge are flagged; report files are
readable by everyone."""

import json
import os
import stat

import numpy as np
import pytest

from suspctl.report import Report
from suspctl.report.document import atomic_write, edge_flags


def test_a_value_on_a_search_bound_is_flagged_and_an_interior_one_is_not():
    assert edge_flags(1.0e6, bounds=(1.0, 1.0e6))
    assert edge_flags(1.0 * 1.005, bounds=(1.0, 1.0e6))          # within 1 % of the lower
    assert not edge_flags(1.6e5, bounds=(1.0, 1.0e6))
    assert edge_flags(0.0, bounds=(0.0, 5.0))                     # a zero bound: width scale
    assert not edge_flags(0.2, bounds=(0.0, 5.0))
    with pytest.raises(ValueError, match="lower above upper"):
        edge_flags(1.0, bounds=(2.0, 1.0))


def test_a_peak_at_the_first_or_last_sample_of_its_grid_is_flagged():
    f = np.geomspace(0.1, 30.0, 400)
    assert "first sample" in edge_flags(-30.6, at=f[0], over=f)[0]
    assert "last sample" in edge_flags(1.0, at=5.0, over=(0.0, 5.0))[0]
    assert not edge_flags(1.0, at=f[200], over=f)
    assert not edge_flags(1.0, at=2.5, over=(0.0, 5.0))


def test_report_appends_the_flag_to_the_note_and_lists_it_in_results(tmp_path):
    rep = Report("x", "t", "s")
    rep.compare("pd.kp", "Kp", "N/m", 1e6, None, "tuned", bounds=(1.0, 1e6))
    rep.compare("pd.kd", "Kd", "N s/m", 5e5, None, bounds=(1.0, 1e6))
    data = rep.results()
    kp, kd = data["figures"]
    assert kp["note"].startswith("tuned On the upper search bound") and kp["flags"]
    assert kd["flags"] == [] and kd["note"] == ""
    folder = rep.write(tmp_path)
    assert json.loads((folder / "results.json").read_text())["figures"][0]["flags"]


def test_report_files_are_readable_by_everyone_whatever_mkstemp_does(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write(tmp_path / "a.html", "<p>x</p>")
        folder = Report("x", "t", "s").write(tmp_path)
    finally:
        os.umask(old)
    for path in (tmp_path / "a.html", folder / "index.html", folder / "results.json"):
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path
