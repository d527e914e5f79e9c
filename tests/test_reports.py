"""Design scripts in fast mode, reports, results.json contract, CLI, safe writing."""

import json

import pytest
from conftest import DESIGNS, ROOT

from suspctl.cli import main as cli
from suspctl.report import Report, write_index
from suspctl.report.runner import load_study
from suspctl.studies import find_studies, select_studies

REQUIRED = {
    "002": ["modal.f_body_hz", "modal.f_wheel_hz", "modal.zeta_body", "modal.zeta_wheel",
            "bump.first_peak_heave_acc", "bump.peak_heave_acc", "bump.rms_heave_acc",
            "bump.peak_travel", "bump.peak_heave_vel", "bump.peak_heave", "bump.peak_wheel_acc",
            "case3.first_peak_heave_acc", "case3.rms_heave_acc", "ga.knee.rms_heave_acc",
            "ga.front_size", "ga.evaluations", "ga.wall_s"],
    "003": [f"{d}.{t}.{m}" for t in ("step40", "step100", "sine40", "sine100")
            for d, m in (("passive", "first_peak_heave_acc"), ("passive", "peak_heave"),
                         ("sas_both", "peak_heave_acc"), ("sas_both", "peak_heave"))]
           + [f"{d}.{t}.{m}" for t in ("sine40", "sine100") for d in ("passive", "sas_both")
              for m in ("steady_heave_acc_amplitude", "steady_heave_amplitude")]
           + ["modal.f_heave_hz", "modal.f_pitch_hz", "sine.literal_readings",
              "sine.closest_reading_worst_error_pct"],
    "004": ["passive.rms_roll_deg", "passive.rms_roll_rate_degs", "active.rms_roll_deg",
            "active.rms_roll_rate_degs", "pd.kp", "pd.kd", "pd.overshoot_pct", "pd.settling_s",
            "pd.on_bound", "bode.has_resonance", "bode.dc_gain_db"],
    # bode.peak_db is published only when the curve has a resonance (an interior maximum),
    # so it is not always required: see test_004_publishes_a_peak_only_for_a_resonance
    "001": ["modal.f_heave_hz", "modal.f_pitch_hz", "modal.f_roll_hz", "modal.f_seat_hz"]
           + [f"{i}.{m}" for i in ("step", "pulse", "square", "triangle", "gaussian", "sine")
              for m in ("peak_heave", "peak_pitch_deg", "peak_roll_deg", "peak_seat")],
    "000": ["modal.f_roll_hz", "absorber.mass", "absorber.stiffness", "absorber.damping"]
           + [f"{p}.{m}" for p in ("passive", "absorber")
              for m in ("rms_heave_acc", "rms_pitch_acc", "rms_roll_acc", "rms_seat_acc",
                        "peak_roll_deg")],
    "comparison": [f"{d}.{car}.{m}" for d in ("passive", "skyhook", "pd", "sas", "lqr", "hinf")
                   for car in ("quarter", "full")
                   for m in ("rms_heave_acc", "rms_travel", "rms_tyre_load_ratio", "peak_force",
                             "within_limits", "peak_tyre_load_ratio")]
                  + [f"hinf.{car}.{m}" for car in ("quarter", "full")
                     for m in ("gamma_lmi", "gamma_achieved")],
    "robustness": [f"{d}.{car}.{m}" for d in ("passive", "skyhook", "pd", "sas", "lqr",
                                              "hinf_nominal")
                   for car in ("quarter", "half")
                   for m in ("worst_rms_heave_acc", "yield", "worst_peak_tyre_load_ratio")]
                  + [f"hinf_nominal.{car}.worst_gamma" for car in ("quarter", "half")],
}


def test_every_study_has_a_design_script_with_docstring_and_main():
    studies = find_studies(DESIGNS)
    assert [s.id for s in studies] == ["000", "001", "002", "003", "004", "comparison",
                                       "preview", "robustness"]
    for s in studies:
        module = load_study(s)
        assert module.__doc__ and len(module.__doc__) > 200
        assert callable(module.main)


@pytest.mark.parametrize("study", sorted(REQUIRED))
def test_results_json_follows_the_contract(fast_reports, study):
    data = json.loads((fast_reports / study / "results.json").read_text())
    assert set(data) >= {"study", "title", "source", "figures", "specs", "assumptions",
                         "versions", "seed"}
    assert data["study"] == study
    ids = [f["id"] for f in data["figures"]]
    assert len(ids) == len(set(ids))
    for needed in REQUIRED[study]:
        assert needed in ids, needed
    for f in data["figures"]:
        assert set(f) == {"id", "label", "units", "ours", "paper", "note", "flags"}
        assert f["ours"] is None or isinstance(f["ours"], float)
        assert all(flag in f["note"] for flag in f["flags"])
        if f["paper"] is not None and f["ours"] is not None and f["paper"] != 0:
            if abs(f["ours"] - f["paper"]) > 0.05 * abs(f["paper"]):
                assert f["note"].strip(), f"{f['id']} differs by > 5 % without a note"
    for s in data["specs"]:
        assert set(s) == {"id", "description", "value", "limit", "passed", "unit", "relation"}
        assert isinstance(s["passed"], bool)
        assert s["relation"] in ("<", "<=", ">=") and isinstance(s["unit"], str)
    html = (fast_reports / study / "index.html").read_text()
    for f in data["figures"]:
        assert f["id"] in html  # every figure appears in the report
    assert "<svg" in html
    for fetch in ('src="http', "src='http", 'href="http', "url(http", "@import", "<link"):
        assert fetch not in html, fetch  # nothing fetched from a network
    assert "<script" not in html


def test_004_publishes_a_peak_only_for_a_resonance(fast_reports):
    figures = {f["id"]: f for f in
               json.loads((fast_reports / "004" / "results.json").read_text())["figures"]}
    has = figures["bode.has_resonance"]["ours"]
    assert has in (0.0, 1.0)
    assert ("bode.peak_db" in figures) == (has == 1.0)
    if has:  # an interior maximum is never the left edge of the plotted grid (0.1 Hz)
        assert figures["bode.peak_hz"]["ours"] > 0.1 * 1.01
    # on_bound says whether a tuned gain ended within 1 % of the search range [1, 1e6]
    on_bound = any(abs(figures[g]["ours"] - b) <= 0.01 * b
                   for g in ("pd.kp", "pd.kd") for b in (1.0, 1e6))
    assert figures["pd.on_bound"]["ours"] == float(on_bound)


def test_index_links_every_study(fast_reports):
    html = (fast_reports / "index.html").read_text()
    for study in REQUIRED:
        assert f'href="{study}/index.html"' in html


def test_same_seed_gives_identical_results_json(tmp_path, fast_reports):
    # one run here against the session's run of the same studies in a spawned worker
    # (another process, another BLAS start-up, nothing remembered between them): two
    # runs each, of the slowest studies, were 4 study runs of the suite's time (issue 24)
    a = tmp_path / "a"
    (study,) = select_studies(find_studies(DESIGNS), ["003"])
    load_study(study).main(a, fast=True)
    assert (a / "003" / "results.json").read_text() == \
        (fast_reports / "003" / "results.json").read_text()
    (study,) = select_studies(find_studies(DESIGNS), ["002"])
    load_study(study).main(a, fast=True)

    def without_timing(path):
        data = json.loads(path.read_text())
        for f in data["figures"]:
            if f["id"].endswith("wall_s"):  # the only run-dependent value
                f["ours"] = None
        return data

    assert without_timing(a / "002" / "results.json") == \
        without_timing(fast_reports / "002" / "results.json")


def test_html_is_autoescaped(tmp_path):
    rep = Report("xss", "<script>alert(1)</script> title", "<b>source</b>")
    rep.section("A <script> section").text("<img src=x onerror=alert(1)>")
    rep.table(["<th>"], [("<td>",)])
    rep.compare("x.y", "<i>label</i>", "m", 1.0, 1.0)
    folder = rep.write(tmp_path)
    html = (folder / "index.html").read_text()
    assert "<script>" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "<img src=x" not in html and "<b>source</b>" not in html
    index = write_index(tmp_path).read_text()
    assert "<script>" not in index


def test_interrupted_write_leaves_the_previous_report(tmp_path, monkeypatch):
    rep = Report("safe", "first", "source")
    rep.compare("a", "a", "m", 1.0)
    folder = rep.write(tmp_path)
    before = (folder / "index.html").read_text()
    broken = Report("safe", "second", "source")
    monkeypatch.setattr(Report, "html", lambda self: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        broken.write(tmp_path)
    assert (folder / "index.html").read_text() == before
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no temp files left


def test_large_differences_need_a_note():
    rep = Report("n", "t", "s")
    with pytest.raises(ValueError, match="give a note"):
        rep.compare("f", "f", "m", 2.0, 1.0)
    assert rep.compare("g", "g", "m", 2.0, 1.0, note="ours differs by {pct}") == pytest.approx(1.0)
    assert rep.figures[-1]["note"] == "ours differs by +100.0 %"


def test_cli_report_and_unknown_names(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert cli(["report", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown study 'nope'" in err and "comparison" in err and "Traceback" not in err
    assert cli(["list"]) == 0
    assert "comparison" in capsys.readouterr().out
    assert cli(["report", "001", "--fast", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "001" / "index.html").exists() and (tmp_path / "index.html").exists()
    assert cli(["report", "--designs", str(tmp_path / "missing")]) == 2


def test_cli_show_prints_the_comparison_table(fast_reports, capsys):
    assert cli(["show", "002", "--out", str(fast_reports)]) == 0
    out = capsys.readouterr().out
    assert "bump.first_peak_heave_acc" in out and "6.894" in out and "specs:" in out
    assert cli(["show", "999", "--out", str(fast_reports)]) == 2
    assert "available: 000, 001" in capsys.readouterr().err


def test_studies_run_with_one_blas_thread(tmp_path):
    # A short search can end elsewhere when a threaded BLAS sums in another order, so
    # the runner pins BLAS to one thread: the report is the same on every machine.
    from suspctl.report.runner import run_studies
    from suspctl.studies import Study

    script = tmp_path / "probe.py"
    script.write_text(
        '"""Probe."""\nSTUDY = "probe"\n'
        "def main(out_dir, fast=False):\n"
        "    import json, pathlib\n"
        "    from threadpoolctl import threadpool_info\n"
        "    blas = [p['num_threads'] for p in threadpool_info() if p['user_api'] == 'blas']\n"
        "    pathlib.Path(out_dir).mkdir(parents=True, exist_ok=True)\n"
        "    pathlib.Path(out_dir, 'blas.json').write_text(json.dumps(blas))\n")
    from threadpoolctl import threadpool_info, threadpool_limits

    with threadpool_limits(limits=2, user_api="blas"):  # a machine with threaded BLAS
        # (a single-threaded BLAS another package loads stays at 1)
        assert 2 in {p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"}
        failures = run_studies([Study("probe", "Probe.", script)], out_dir=tmp_path / "out")
    assert failures == 0
    blas = json.loads((tmp_path / "out" / "blas.json").read_text())
    assert blas and set(blas) == {1}


def test_every_blas_a_study_loads_runs_on_one_thread_in_parallel_runs(tmp_path,
                                                                      monkeypatch):
    """numpy, scipy and the solvers each bring an OpenBLAS; in a fresh worker a limit set
    before a study's imports left the ones they load at two threads, and two parallel
    studies spun on each other (each nearly twice as slow).  Every BLAS a study has
    loaded by the time its main runs, at import or inside main, is on one thread."""
    from suspctl.report.runner import run_studies

    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.delenv(var, raising=False)  # as a user's shell has it (conftest sets it)
    for sid in ("p1", "p2"):
        (tmp_path / f"{sid}.py").write_text(
            f'"""Probe {sid}."""\nSTUDY = "{sid}"\nimport scipy.linalg\n'
            "def main(out_dir, fast=False):\n"
            "    import json, pathlib\n"
            "    import cvxpy  # a solver's own BLAS, loaded inside main\n"
            "    from threadpoolctl import threadpool_info\n"
            "    blas = {p['filepath']: p['num_threads'] for p in threadpool_info()\n"
            "            if p['user_api'] == 'blas'}\n"
            "    pathlib.Path(out_dir).mkdir(parents=True, exist_ok=True)\n"
            f"    pathlib.Path(out_dir, '{sid}.json').write_text(json.dumps(blas))\n")
    assert run_studies(find_studies(tmp_path), out_dir=tmp_path / "out", workers=2) == 0
    for sid in ("p1", "p2"):
        blas = json.loads((tmp_path / "out" / f"{sid}.json").read_text())
        assert len(blas) >= 2 and set(blas.values()) == {1}, blas


def test_parallel_runs_start_the_longest_studies_first(tmp_path):
    """A study's RUN_SECONDS hint orders the parallel start (longest first, those
    without a hint last, in their order): the long study does not start last and run
    alone at the end.  A hint that is not a number of seconds is named and ignored."""
    import warnings

    from suspctl.errors import SkippedFileWarning
    from suspctl.report.runner import longest_first, run_studies

    for sid, hint in (("a", None), ("b", 50), ("c", 100.5), ("d", None)):
        (tmp_path / f"{sid}.py").write_text(
            f'"""Probe {sid}."""\nSTUDY = "{sid}"\n'
            + (f"RUN_SECONDS = {hint}\n" if hint else "")
            + "def main(out_dir, fast=False):\n"
            "    import pathlib, time\n"
            f"    pathlib.Path(out_dir).mkdir(parents=True, exist_ok=True)\n"
            f"    pathlib.Path(out_dir, '{sid}.start').write_text(repr(time.time()))\n"
            "    time.sleep(0.5)\n")
    studies = find_studies(tmp_path)
    assert [s.run_seconds for s in studies] == [None, 50.0, 100.5, None]
    assert [s.id for s in longest_first(studies)] == ["c", "b", "a", "d"]
    assert run_studies(studies, out_dir=tmp_path / "out", workers=2) == 0
    start = {s: float((tmp_path / "out" / f"{s}.start").read_text()) for s in "abcd"}
    assert max(start["b"], start["c"]) < min(start["a"], start["d"])
    for bad in ("-3", "'long'", "True", "float('inf')"):
        (tmp_path / "e.py").write_text(f'"""E."""\nSTUDY = "e"\nRUN_SECONDS = {bad}\n'
                                       "def main(out_dir, fast=False):\n    pass\n")
        with pytest.warns(SkippedFileWarning, match=r"e\.py: RUN_SECONDS = .*ignored"):
            found = {s.id: s for s in find_studies(tmp_path)}
        assert found["e"].run_seconds is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert find_studies(DESIGNS)[0] is not None
