"""Issue 21, hardened edges: no escape from ``--out``, nothing half-written, no
traceback from a bad input, named errors instead of NaN, work that cannot fit refused
before it starts.  Each test fails without its fix (the probe that found the case is
the test's body)."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from suspctl.cli import main as cli
from suspctl.errors import (
    CarFileError,
    InvalidAddressError,
    InvalidStudyIdError,
    ReportWriteError,
    ResultsFileError,
    SchedulerUnreachableError,
    SkippedFileWarning,
)
from suspctl.report import Report, write_index
from suspctl.report.store import check_study_id, clean_leftovers, read_results

SRC = ROOT / "src"


def _design(folder: Path, name: str, study: str, body: str = "") -> Path:
    """A design script writing a one-figure report under ``STUDY = study``."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.py"
    path.write_text(textwrap.dedent(f'''\
        """Probe {name}."""
        STUDY = {study!r}
        {body}
        def main(out_dir, fast=False):
            from suspctl.report import Report
            rep = Report(STUDY, "probe", "probe")
            rep.record("x", "x", "m", 1.0)
            return rep.write(out_dir)
        '''), encoding="utf-8")
    return path


# --------------------------------------------------------------------- 1. security
@pytest.mark.parametrize("bad", ["../escaped_up", "/tmp/abs_study", "", "javascript:alert(1)",
                                 ".hidden", "a/b", "..", "a..b", "x" * 65, "tab\there",
                                 "é", None, 3])
def test_report_refuses_a_study_id_that_is_not_a_plain_name(tmp_path, bad):
    with pytest.raises(InvalidStudyIdError, match="plain folder name"):
        Report(bad, "t", "s")
    with pytest.raises(InvalidStudyIdError):
        check_study_id(bad)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("good", ["002", "comparison", "my_study", "a.b-c", "_x", "A" * 64])
def test_plain_study_ids_are_accepted(good):
    assert check_study_id(good) == good


@pytest.mark.parametrize("bad", ["../escaped_up", "/tmp/h21_abs", "", "javascript:alert(1)"])
def test_report_command_never_writes_outside_out(tmp_path, bad, capsys):
    designs = tmp_path / "designs"
    _design(designs, "evil", bad)
    _design(designs, "good", "good")
    out = tmp_path / "out" / "reports"
    with pytest.warns(SkippedFileWarning, match="evil.py"):
        assert cli(["report", "--designs", str(designs), "--out", str(out)]) == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["reports"]
    assert sorted(p.name for p in out.iterdir()) == ["good", "index.html"]
    assert not Path("/tmp/h21_abs").exists()
    index = (out / "index.html").read_text(encoding="utf-8")
    assert "javascript:" not in index and 'href="good/index.html"' in index


def test_the_index_links_only_relative_paths_of_valid_study_folders(tmp_path):
    Report("ok", "t", "s").write(tmp_path)
    evil = tmp_path / "javascript:alert(1)"  # a folder made by hand
    evil.mkdir()
    (evil / "results.json").write_text((tmp_path / "ok" / "results.json").read_text())
    (evil / "index.html").write_text("x")
    index = write_index(tmp_path).read_text(encoding="utf-8")
    hrefs = [h.split('"')[0] for h in index.split('href="')[1:]]
    assert hrefs == ["ok/index.html"]


def test_a_symlinked_study_folder_pointing_outside_is_refused(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "s").symlink_to(outside)
    with pytest.raises(InvalidStudyIdError, match="outside"):
        Report("s", "t", "s").write(out)
    assert list(outside.iterdir()) == []


def test_text_from_a_car_file_is_printed_without_control_characters(tmp_path, capsys):
    car = tmp_path / "evil.toml"
    car.write_text(
        'description = "nice\\u001b]0;pwned\\u0007 car \\u001b[31mred\\u009b2J\\u202eevil"\n'
        'source = "x\\u001b[2Jy"\n'
        "[quarter_car]\nsprung_mass = 300.0\nunsprung_mass = 40.0\n"
        "spring_stiffness = 20e3\ndamping = 1.5e3\ntyre_stiffness = 200e3\n", encoding="utf-8")
    assert cli(["modes", "--car", str(car)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out and "\x9b" not in out and "\u202e" not in out
    assert "nice]0;pwned car [31mred2Jevil" in out and "x[2Jy" in out


def test_show_prints_results_json_text_without_control_characters(tmp_path, capsys):
    rep = Report("esc", "title \x1b]0;pwned\x07", "s")
    rep.record("fig\x1b[31m", "x", "m\x1b[2J", 1.0)
    rep.write(tmp_path)
    assert cli(["show", "esc", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out and "title ]0;pwned" in out


def test_list_prints_design_titles_without_control_characters(tmp_path, capsys):
    designs = tmp_path / "designs"
    path = _design(designs, "t", "t")
    path.write_text(path.read_text().replace('"""Probe t."""', '"""Probe \x1b[31mred\x07."""'))
    assert cli(["list", "--designs", str(designs)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "Probe [31mred" in out


# ---------------------------------------------------------------- 2. files in, out
QC_TOML = ("[quarter_car]\nsprung_mass = 300.0\nunsprung_mass = 40.0\n"
           "spring_stiffness = 20e3\ndamping = 1.5e3\ntyre_stiffness = 200e3\n")


@pytest.mark.parametrize("kind", ["binary", "utf16", "latin1", "deep", "dir", "huge"])
def test_a_bad_car_file_is_a_car_file_error_naming_it(tmp_path, kind, capsys):
    from suspctl import carfile, presets

    path = tmp_path / f"{kind}.toml"
    if kind == "binary":
        path.write_bytes(bytes(range(256)) * 4)
    elif kind == "utf16":
        path.write_text(QC_TOML, encoding="utf-16")
    elif kind == "latin1":
        path.write_bytes(('description = "Citroën"\n' + QC_TOML).encode("latin-1"))
    elif kind == "deep":
        path.write_text("x = " + "[" * 200_000 + "]" * 200_000 + "\n" + QC_TOML)
    elif kind == "dir":
        path.mkdir()
    else:
        path.write_text(QC_TOML + "# " + "x" * (carfile.MAX_CAR_FILE_BYTES + 10) + "\n")
    for load in (carfile.load_car, presets.load):
        with pytest.raises(CarFileError, match=str(path)):
            load(path)
    assert cli(["modes", "--car", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "Traceback" not in err


def test_an_endless_device_is_not_read_without_limit():
    from suspctl import carfile, presets

    t0 = time.monotonic()
    for load in (carfile.load_car, presets.load):
        with pytest.raises(CarFileError, match="/dev/zero"):
            load(Path("/dev/zero"))
    assert time.monotonic() - t0 < 5


def test_a_car_file_of_ordinary_depth_still_loads(tmp_path):
    from suspctl import carfile

    path = tmp_path / "ok.toml"
    path.write_text('assumptions = ["a [b] {c}", "# not a comment"]\n' + QC_TOML)
    assert carfile.load_car(path).sprung_mass == 300.0


def test_save_car_into_a_missing_folder_names_the_target(tmp_path):
    from suspctl import carfile, presets

    target = tmp_path / "missing" / "x.toml"
    with pytest.raises(FileNotFoundError) as info:
        carfile.save_car(presets.get("study002").params, target)
    assert str(target) in str(info.value) and ".tmp" not in str(info.value)


_WRITER = """
import sys
sys.path.insert(0, {src!r})
from suspctl.report import Report
k = 0
while True:
    k += 1
    rep = Report("s", f"run {{k}}", "s")
    rep.record("x", "x", "m", float(k))
    rep.text("padding " * 20000)
    rep.write({out!r})
    print(k, flush=True)
"""


def test_a_kill_during_write_leaves_both_files_of_one_run_and_no_leftovers(tmp_path):
    out = tmp_path / "out"
    code = _WRITER.format(src=str(SRC), out=str(out))
    rng = np.random.default_rng(21)
    for trial in range(3):
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        proc.stdout.readline()  # at least one whole report is on disk
        time.sleep(float(rng.uniform(0.0, 0.3)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        folder = out / "s"
        assert sorted(p.name for p in folder.iterdir()) == ["index.html", "results.json"]
        run = json.loads((folder / "results.json").read_text())["figures"][0]["ours"]
        assert f"run {int(run)}" in (folder / "index.html").read_text(), trial
        Report("t", "t", "t").write(out)  # the next write removes what the kill left
        assert not [p for p in out.iterdir() if p.name.startswith(".")], trial


def test_leftovers_of_a_dead_process_are_removed_and_a_live_ones_kept(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (tmp_path / f".s.{dead}.abc123.tmp").mkdir()
    (tmp_path / f".s.{dead}.abc123.old").mkdir()
    live = tmp_path / f".s.{os.getpid()}.zzz.tmp"
    live.mkdir()
    removed = clean_leftovers(tmp_path)
    assert sorted(p.name for p in removed) == [f".s.{dead}.abc123.old", f".s.{dead}.abc123.tmp"]
    assert live.is_dir()


def test_a_full_disk_is_a_named_error_that_leaves_the_previous_report(tmp_path, monkeypatch):
    import builtins
    import errno

    first = Report("s", "first", "s")
    first.record("x", "x", "m", 1.0)
    folder = first.write(tmp_path)
    write_index(tmp_path)
    before = {p.name: p.read_text() for p in folder.iterdir()}
    real_open = builtins.open

    def full(file, mode="r", *args, **kwargs):
        if "w" in mode and str(file).endswith("index.html"):
            raise OSError(errno.ENOSPC, "No space left on device", str(file))
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", full)
    second = Report("s", "second", "s")
    second.record("x", "x", "m", 2.0)
    with pytest.raises(ReportWriteError, match="disk is full") as info:
        second.write(tmp_path)
    assert str(folder) in str(info.value)
    monkeypatch.undo()
    assert {p.name: p.read_text() for p in folder.iterdir()} == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_full_disk_in_the_runner_is_named_without_a_traceback(tmp_path, monkeypatch, capsys):
    import errno

    from suspctl.report import store

    designs = tmp_path / "designs"
    _design(designs, "a", "a")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store.os, "fsync", full)  # every write: the study's and the index
    assert cli(["report", "--designs", str(designs), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "disk is full" in err and "No space left" in err and "Traceback" not in err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == []


@pytest.mark.parametrize("content", ['{"study": "x", "tit', '{"study": "x"}', "[1, 2]",
                                     "\xff\xfe", '{"study": "x", "title": "t", "figures": '
                                     '[1], "specs": []}'])
def test_a_corrupt_results_json_is_named_and_skipped(tmp_path, content, capsys):
    ok = Report("ok", "fine", "s")
    ok.record("x", "x", "m", 1.0)
    ok.write(tmp_path)
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "index.html").write_text("old")
    (bad / "results.json").write_text(content, encoding="latin-1")
    with pytest.raises(ResultsFileError, match=str(bad / "results.json")):
        read_results(bad / "results.json")
    with pytest.warns(SkippedFileWarning, match="bad/results.json"):
        index = write_index(tmp_path).read_text()
    assert "ok/index.html" in index and "bad/index.html" not in index
    assert cli(["show", "bad", "ok", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert "bad/results.json" in captured.err and "Traceback" not in captured.err
    assert "ok: fine" in captured.out


def test_a_corrupt_results_json_of_another_study_does_not_stop_report(tmp_path, capsys):
    designs = tmp_path / "designs"
    _design(designs, "a", "a")
    out = tmp_path / "out"
    (out / "other").mkdir(parents=True)
    (out / "other" / "index.html").write_text("x")
    (out / "other" / "results.json").write_text('{"study": "other", "ti')
    with pytest.warns(SkippedFileWarning, match="other/results.json"):
        assert cli(["report", "--designs", str(designs), "--out", str(out)]) == 0
    assert "a/index.html" in (out / "index.html").read_text()


@pytest.mark.parametrize("kind", ["syntax", "latin1", "nul"])
def test_a_broken_design_script_is_named_and_the_others_go_on(tmp_path, kind, capsys):
    designs = tmp_path / "designs"
    _design(designs, "good", "good")
    broken = designs / "broken.py"
    if kind == "syntax":
        broken.write_text('"""Broken."""\nSTUDY = "broken"\ndef main(:\n')
    elif kind == "latin1":
        broken.write_bytes('"""Citroën."""\nSTUDY = "broken"\ndef main(o, fast=False): pass\n'
                           .encode("latin-1"))
    else:
        broken.write_bytes(b'STUDY = "broken"\x00\n')
    with pytest.warns(SkippedFileWarning, match="broken.py"):
        assert cli(["list", "--designs", str(designs)]) == 0
    assert "good" in capsys.readouterr().out
    with pytest.warns(SkippedFileWarning, match="broken.py"):
        assert cli(["report", "--designs", str(designs), "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "good" / "index.html").is_file()


# ------------------------------------------------------- 3. the CLI answers first
@pytest.mark.parametrize("kind", ["file", "below_file", "read_only"])
def test_a_bad_out_fails_with_exit_2_before_any_study_runs(tmp_path, kind, capsys,
                                                           monkeypatch):
    designs = tmp_path / "designs"
    marker = tmp_path / "ran"
    _design(designs, "a", "a", body=f"open({str(marker)!r}, 'w').close()")
    if kind == "file":
        out = tmp_path / "out"
        out.write_text("x")
    elif kind == "below_file":
        (tmp_path / "f").write_text("x")
        out = tmp_path / "f" / "out"
    else:
        import errno
        import tempfile

        out = tmp_path / "ro"
        out.mkdir()
        out.chmod(0o555)
        if os.geteuid() == 0:  # root writes anyway: a read-only file system, then

            def read_only(*args, **kwargs):
                raise OSError(errno.EROFS, "Read-only file system")

            monkeypatch.setattr(tempfile, "mkstemp", read_only)
    t0 = time.monotonic()
    assert cli(["report", "--designs", str(designs), "--out", str(out)]) == 2
    assert time.monotonic() - t0 < 1.0
    err = capsys.readouterr().err
    assert str(out) in err and "Traceback" not in err
    assert not marker.exists()  # the design script was not even imported


def test_a_bad_out_of_robust_fails_before_the_study_loads(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert cli(["robust", "robustness", "--samples", "8", "--out", str(tmp_path / "f"),
                "--designs", str(tmp_path / "none")]) == 2
    assert "is a file" in capsys.readouterr().err


@pytest.mark.parametrize("address", ["garbage", "tcp://", "http://127.0.0.1:9",
                                     "tcp://host:99999", "tcp://a b:1", ""])
def test_a_bad_scheduler_address_is_refused_up_front(address, capsys):
    from suspctl.executor import check_address, connect

    with pytest.raises(InvalidAddressError, match="tcp://10.0.0.5:8786"):
        check_address(address)
    t0 = time.monotonic()
    with pytest.raises(InvalidAddressError):
        connect(address, timeout=5)
    with pytest.raises(SystemExit) as info:
        cli(["robust", "robustness", "--samples", "8", "--scheduler", address])
    assert info.value.code == 2 and time.monotonic() - t0 < 1.0
    assert "scheduler address" in capsys.readouterr().err


@pytest.mark.parametrize("timeout", ["-1", "0", "nan", "inf", "abc"])
def test_a_bad_timeout_is_refused_up_front(timeout, capsys):
    from suspctl.executor import check_timeout

    with pytest.raises(InvalidAddressError, match="above 0"):
        check_timeout(timeout)
    with pytest.raises(SystemExit) as info:
        cli(["robust", "robustness", "--samples", "8", "--scheduler", "tcp://127.0.0.1:9",
             "--timeout", timeout])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "--timeout" in err and "above 0" in err and "KeyError" not in err


@pytest.mark.parametrize("samples", ["0", "-3", "x"])
def test_bad_samples_are_refused_up_front(samples, capsys):
    with pytest.raises(SystemExit) as info:
        cli(["robust", "robustness", "--samples", samples])
    assert info.value.code == 2 and "--samples" in capsys.readouterr().err


def test_a_closed_port_fails_at_once_and_shutdown_costs_nothing():
    from suspctl.executor import connect

    code = (f"import sys, time; sys.path.insert(0, {str(SRC)!r})\n"
            "from suspctl.executor import connect\n"
            "t0 = time.monotonic()\n"
            "try:\n    connect('tcp://127.0.0.1:9', timeout=10)\n"
            "except Exception as e:\n    print(type(e).__name__, time.monotonic() - t0)\n"
            "import os; print('exit', flush=True)\n")
    with pytest.raises(SchedulerUnreachableError, match="127.0.0.1:9"):
        connect("tcp://127.0.0.1:9", timeout=10)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    name, waited = proc.stdout.readline().split()
    assert name == "SchedulerUnreachableError" and float(waited) < 2.0
    assert proc.stdout.readline().strip() == "exit"
    t_exit = time.monotonic()
    proc.wait(timeout=60)
    assert time.monotonic() - t_exit < 3.0  # no Client.__del__ waiting 20 s


_GARBAGE_SERVER = """
import socket, sys, threading, time
sys.path.insert(0, {src!r})
from suspctl.executor import connect
server = socket.socket()
server.bind(("127.0.0.1", 0))
server.listen(8)
port = server.getsockname()[1]
conns = []

def serve():  # a port that answers, but not as a Dask scheduler (a proxy, a web server)
    while True:
        conn = server.accept()[0]
        conn.sendall(bytes([0x7f]) * 256)
        conns.append(conn)

threading.Thread(target=serve, daemon=True).start()
t0 = time.monotonic()
try:
    connect(f"tcp://127.0.0.1:{{port}}", timeout=5)
except Exception as err:
    print(type(err).__name__, time.monotonic() - t0, flush=True)
"""


def test_a_port_that_is_no_scheduler_is_named_and_shutdown_does_not_wait():
    proc = subprocess.Popen([sys.executable, "-c", _GARBAGE_SERVER.format(src=str(SRC))],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    name, waited = proc.stdout.readline().split()
    t_error = time.monotonic()
    proc.wait(timeout=60)
    assert name == "SchedulerUnreachableError" and float(waited) < 20.0
    # no Client.__del__ waiting 2 x timeout = 10 s at exit (what remains is the
    # interpreter's own shutdown, seconds on a loaded machine)
    assert time.monotonic() - t_error < 6.0
    assert "Client.__del__" not in proc.stderr.read()
    proc.stderr.close()
    proc.stdout.close()


def test_shutdown_loggers_are_silenced_only_after_the_run():
    import logging

    from suspctl.executor import SHUTDOWN_LOGGERS, quiet_shutdown

    comm = logging.getLogger("distributed.comm.tcp")
    with quiet_shutdown() as silence:
        assert comm.isEnabledFor(logging.ERROR)  # errors of the run still show
        silence()
        assert not comm.isEnabledFor(logging.CRITICAL)  # CommClosedError at shutdown
    assert comm.isEnabledFor(logging.ERROR)
    assert "distributed" in SHUTDOWN_LOGGERS


# ----------------------------------------------------------------- 4. bad numbers
@pytest.mark.parametrize("field, value", [("sprung_mass", 1e300), ("unsprung_mass", 1e-300),
                                          ("spring_stiffness", 5e-324),
                                          ("tyre_stiffness", 1e15), ("damping", 1e30)])
def test_parameters_are_bounded_to_what_a_machine_can_be(field, value):
    from dataclasses import replace

    from suspctl import presets

    car = presets.get("study002").params
    with pytest.raises(ValueError, match=f"{field}.*outside what any machine can be"):
        replace(car, **{field: value})


def test_a_full_car_position_and_a_seat_are_bounded_too():
    from dataclasses import replace

    from cars import P001

    with pytest.raises(ValueError, match="front_distance.*outside what any machine can be"):
        replace(P001, front_distance=1e6)
    with pytest.raises(ValueError, match="unsprung_mass.*outside"):
        replace(P001, fl=replace(P001.fl, unsprung_mass=1e-9))
    corner = replace(P001.fl, tyre_damping=0.0)
    assert corner.tyre_damping == 0.0  # 0 stays allowed


def test_bounded_cars_never_give_nan_modes_or_a_controller_mode():
    from dataclasses import replace

    from suspctl import presets
    from suspctl.analysis import modes

    car = presets.get("study002").params
    for changes in ({"sprung_mass": 1e8}, {"unsprung_mass": 1e-3}, {"spring_stiffness": 1e-3},
                    {"tyre_stiffness": 1e12, "unsprung_mass": 1e-3}):
        rows = modes(replace(car, **changes)).rows()
        assert all(np.isfinite(r["f_n_hz"]) for r in rows), changes
        assert not any(r["mode"] == "controller" for r in rows), changes


def test_simulate_never_returns_non_finite_outputs():
    import control

    from suspctl.errors import SimulationDivergedError
    from suspctl.sim import simulate, simulate_batch, time_vector

    unstable = control.ss([[400.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["road"],
                          outputs=["y"], states=["x"], name="unstable")
    t = time_vector(3.0, 1e-3)
    with pytest.raises(SimulationDivergedError, match="'y' is not finite from t ="):
        simulate(unstable, {"road": 1.0}, t)
    with pytest.raises(SimulationDivergedError, match="design 1 .of 2. output 'y'"):
        stable = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["road"],
                            outputs=["y"], states=["x"], name="stable")
        simulate_batch([stable, unstable], t, np.ones((1, t.size)))
    from suspctl.streaming import Peak

    with pytest.raises(SimulationDivergedError, match="state 'x'"):
        simulate_batch([unstable], t, np.ones((1, t.size)), reduce=[Peak("y")])


def test_a_relative_range_on_a_zero_nominal_is_an_error_naming_the_field():
    from suspctl import presets
    from suspctl.errors import InvalidRangeError
    from suspctl.uncertain import Range, UncertainCar

    car = presets.get("study002").params
    assert car.tyre_damping == 0
    with pytest.raises(InvalidRangeError, match="tyre_damping.*nominal value is 0"):
        UncertainCar(car, [Range.tolerance("tyre_damping", 0.2)])
    UncertainCar(car, [Range.tolerance("tyre_damping", 0.0)])  # an exact 0 stays fine


@pytest.mark.parametrize("weights, force_weight, match", [
    ({"heave_acc": "1"}, 1e-8, r"weights\['heave_acc'\] = '1'"),
    ([("heave_acc", 1.0)], 1e-8, "weights = .*give a dict"),
    ({"heave_acc": 1.0}, "abc", "force_weight = 'abc': must be a number"),
    ({"heave_acc": 1.0}, {"force_fl": 1e-8}, "force_fl"),
    ({"heave_acc": 1.0}, {}, "no weight for force"),
])
def test_lqr_arguments_of_the_wrong_kind_are_named(weights, force_weight, match):
    from suspctl import presets
    from suspctl.design import lqr_design
    from suspctl.errors import InvalidArgumentError, UnknownNameError
    from suspctl.model import car_model

    with pytest.raises((InvalidArgumentError, UnknownNameError), match=match):
        lqr_design(car_model(presets.get("study002").params), weights,
                   force_weight=force_weight)


def test_an_input_dict_of_the_wrong_length_is_named():
    from suspctl import presets
    from suspctl.errors import InvalidArgumentError
    from suspctl.plants import plant
    from suspctl.sim import simulate, time_vector

    p = plant(presets.get("study002").params)
    t = time_vector(0.5, 1e-3)
    road = p.input_labels[0]
    with pytest.raises(InvalidArgumentError, match=f"inputs\\['{road}'\\] has shape \\(10,\\)"):
        simulate(p, {road: np.zeros(10)}, t)
    with pytest.raises(InvalidArgumentError, match="give a number"):
        simulate(p, {road: "abc"}, t)


def test_a_bump_sampled_too_coarsely_warns_with_the_sample_count():
    from suspctl import presets, roads
    from suspctl.errors import CoarseSamplingWarning
    from suspctl.plants import plant
    from suspctl.sim import MIN_FEATURE_SAMPLES, simulate, time_vector

    p = plant(presets.get("study002").params)
    bump = roads.CosineBump(0.05, 0.2, at=0.31)
    with pytest.warns(CoarseSamplingWarning, match=r"6.67 ms = 0.67 time samples at dt = 10 ms"):
        simulate(p, bump, time_vector(1.0, 1e-2), speed=30.0)
    fine = 0.2 / 30.0 / MIN_FEATURE_SAMPLES
    with warnings.catch_warnings():
        warnings.simplefilter("error", CoarseSamplingWarning)
        simulate(p, bump, time_vector(1.0, fine * 0.99), speed=30.0)


# ---------------------------------------------------- 5. work that cannot fit
def test_sampling_that_cannot_fit_is_refused_at_once():
    from suspctl import presets
    from suspctl.errors import TooLargeError
    from suspctl.uncertain import Range, UncertainCar, sample, sample_count

    car = UncertainCar(presets.get("study002").params,
                       [Range.tolerance(f, 0.1) for f in ("sprung_mass", "unsprung_mass",
                                                          "spring_stiffness", "damping",
                                                          "tyre_stiffness")])
    t0 = time.monotonic()
    with pytest.raises(TooLargeError, match="GiB of memory.*refused before allocating"):
        sample(car, 10 ** 9)
    with pytest.raises(TooLargeError, match="grid"):
        sample(car, method="grid", levels=100)  # 1e10 rows
    assert sample_count(car, None, "grid", 100) == 10 ** 10
    assert time.monotonic() - t0 < 2.0


def test_the_grid_rows_keep_their_order():
    import itertools

    from suspctl import presets
    from suspctl.uncertain import Range, UncertainCar, structured_rows

    car = UncertainCar(presets.get("study002").params,
                       [Range.tolerance("damping", 0.1), Range.tolerance("sprung_mass", 0.2)])
    rows = structured_rows(car, "grid", 3)
    axes = [np.linspace(d.low, d.high, 3) for d in car.dims]
    assert np.array_equal(rows, np.array(list(itertools.product(*axes))))


def test_simulate_batch_without_reduce_refuses_what_cannot_fit(monkeypatch):
    from suspctl import presets
    from suspctl.errors import TooLargeError
    from suspctl.plants import plant
    from suspctl.sim import simulate_batch, time_vector

    p = plant(presets.get("study001").params, road="velocity")  # a full car, velocity form
    t = time_vector(1000.0, 1e-3)  # 20 000 x p x 1e6 samples: terabytes on any machine
    with pytest.raises(TooLargeError, match="reduce=.*outputs=.*chunks.*Dask") as info:
        simulate_batch([p] * 20_000, t, np.zeros((p.ninputs, t.size)))
    assert "GiB" in str(info.value)
    monkeypatch.setenv("SUSPCTL_MEMORY_LIMIT", str(2 ** 20))  # 1 MiB: 10 designs x 1 s do not
    with pytest.raises(TooLargeError, match="1 MiB allowed"):
        simulate_batch([p] * 10, time_vector(1.0, 1e-3), np.zeros((p.ninputs, 1001)))


def test_a_robustness_run_that_cannot_fit_is_refused_before_any_design(tmp_path, capsys):
    from conftest import DESIGNS

    t0 = time.monotonic()
    assert cli(["robust", "robustness", "--fast", "--samples", "1000000000",
                "--designs", str(DESIGNS), "--out", str(tmp_path)]) == 2
    assert time.monotonic() - t0 < 20.0
    err = capsys.readouterr().err
    assert "refused before allocating" in err and "Traceback" not in err


def test_a_closed_scheduler_port_is_named_before_the_study_loads(tmp_path, capsys):
    designs = tmp_path / "designs"
    marker = tmp_path / "loaded"
    _design(designs, "rob", "rob", body=f"open({str(marker)!r}, 'w').close()")
    t0 = time.monotonic()
    assert cli(["robust", "rob", "--samples", "8", "--scheduler", "tcp://127.0.0.1:9",
                "--timeout", "2", "--designs", str(designs), "--out", str(tmp_path / "o")]) == 2
    assert time.monotonic() - t0 < 1.0 and not marker.exists()
    assert "tcp://127.0.0.1:9" in capsys.readouterr().err


@pytest.mark.parametrize("extra", [["--dt", "nan"], ["--dt", "-1e-3"], ["--dt", "1e-3",
                                                                         "--delay", "-1"]])
def test_export_refuses_a_bad_sample_time_or_delay_before_any_work(tmp_path, capsys, extra):
    designs = tmp_path / "designs"
    marker = tmp_path / "loaded"
    _design(designs, "exp", "exp", body=f"open({str(marker)!r}, 'w').close()")
    with pytest.raises(SystemExit) as info:
        cli(["export", "exp", "d", *extra, "--out", str(tmp_path / "o"),
             "--designs", str(designs)])
    assert info.value.code == 2 and not marker.exists()
    assert "--dt" in capsys.readouterr().err or "--delay" in extra


def test_export_refuses_an_out_below_a_file_before_the_study_loads(tmp_path, capsys):
    designs = tmp_path / "designs"
    marker = tmp_path / "loaded"
    _design(designs, "exp", "exp", body=f"open({str(marker)!r}, 'w').close()")
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert cli(["export", "exp", "d", "--dt", "1e-3", "--out", str(afile / "sub"),
                "--designs", str(designs)]) == 2
    assert not marker.exists() and "below a file" in capsys.readouterr().err
