"""Export (suspctl.implement.export): the C source compiled alone and the FMI 2.0 FMU
run by FMPy (an independent FMI simulator) both give suspctl's discrete controller on a
recorded sensor trace to 1e-12; bad targets, a missing compiler and the CLI."""

import shutil
import subprocess

import numpy as np
import pytest
from cars import QC

from suspctl import presets
from suspctl.cli import main as cli
from suspctl.design import lqr_design, rules, skyhook_design
from suspctl.design.preview import preview_lqr_design
from suspctl.errors import CompilerNotFoundError, ExportError
from suspctl.implement import (
    EstimatedPreviewDesign,
    estimated_design,
    estimated_preview_design,
    road_table,
    sampled_design,
    sensor_set,
)
from suspctl.implement.export import (
    discrete_controller_run,
    export_design,
    write_c,
    write_fmu,
)
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.roads import ISO8608
from suspctl.sim import time_vector

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (cc/gcc) on this machine")


def _designs():
    model = car_model(QC)
    lqr = lqr_design(model.plant, rules.bryson_weights(model, 0.08, comfort=1.0),
                     force_weight=1 / 2500.0**2)
    est = estimated_design(lqr, sensor_set(lqr.plant, "all"))
    sky = skyhook_design(plant(presets.get("study000").params, road="velocity"), 2000.0)
    preview = preview_lqr_design(model, {"heave_acc": 1.0, "travel": 1e3, "tyre_defl": 1e4},
                                 1e-6, 0.01, preview_time=0.05)
    return {"lqr": sampled_design(lqr, 1e-3, 0), "lqr_est": sampled_design(est, 1e-3, 1),
            "skyhook_full": sampled_design(sky, 2e-3, 1),
            "preview_est": estimated_preview_design(preview, ["body_acc", "travel"])}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    if CC is None:
        pytest.skip("no C compiler (cc/gcc) on this machine")
    return out, {k: (sd, export_design(sd, out, name=k)) for k, sd in _designs().items()}


def _trace(sd, seconds=1.0):
    """A recorded sensor trace: the sampled loop on an ISO 8608 road, its sensors (a
    preview design: its sensors from the car, then the road ahead, 5 samples on)."""
    if isinstance(sd, EstimatedPreviewDesign):
        t = time_vector(seconds, sd.dt)
        road = ISO8608("C", seed=3, fade_in=0.2)
        res = sd.simulate(road, t, speed=20.0)
        ahead = sd.ideal.road_samples(road, t, speed=20.0)[:, 5:5 + t.size]
        acc = np.asarray(res["heave_acc"])
        y = np.vstack([acc + np.gradient(acc), res["travel"], ahead])  # (not the loop's)
        assert y.shape[0] == sd.controller.ninputs and np.abs(y).max() > 0
        return y
    road = road_table(ISO8608("C", seed=3, fade_in=0.2), seconds, speed=20.0,
                      **({"wheelbase": presets.get("study000").params.wheelbase}
                         if sd.controller.ninputs == 4 and "body_vel_fl" in
                         sd.controller.input_labels else {}))
    res = sd.simulate(road, seconds, h_max=sd.dt)
    y = np.vstack([res[s] for s in sd.controller.input_labels])
    assert np.abs(y).max() > 0
    return y


@needs_cc
@pytest.mark.parametrize("which", ["lqr", "lqr_est", "skyhook_full", "preview_est"])
def test_c_compiled_alone_equals_suspctl(exported, which, tmp_path):
    out, files = exported
    sd, res = files[which]
    y = _trace(sd)
    ref = discrete_controller_run(sd, y)
    p, m = y.shape[0], ref.shape[0]
    (tmp_path / "trace.txt").write_text("\n".join(" ".join(f"{v:.17g}" for v in col)
                                                  for col in y.T))
    (tmp_path / "main.c").write_text(f"""
#include <stdio.h>
#include "{which}.h"
int main(void) {{
    {which}_state s; double y[{p}], u[{m}]; int i;
    FILE *f = fopen("{tmp_path / 'trace.txt'}", "r");
    {which}_reset(&s);
    while (1) {{
        for (i = 0; i < {p}; ++i) if (fscanf(f, "%lf", &y[i]) != 1) return 0;
        {which}_step(&s, y, u);
        for (i = 0; i < {m}; ++i) printf("%.17g ", u[i]);
        printf("\\n");
    }}
}}
""")
    exe = tmp_path / "run"
    subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Werror",
                    "-I", str(out), str(tmp_path / "main.c"), str(res["c"]), "-o", str(exe)],
                   check=True, capture_output=True)
    got = np.loadtxt(subprocess.run([str(exe)], check=True, capture_output=True,
                                    text=True).stdout.splitlines(), ndmin=2).T
    assert got.shape == ref.shape
    assert np.max(np.abs(got - ref)) <= 1e-12 * max(1.0, np.abs(ref).max())
    # the check can fail: a corrupted trace gives other forces
    assert np.max(np.abs(discrete_controller_run(sd, 1.01 * y) - ref)) > 1e-6 * np.abs(ref).max()


@needs_cc
@pytest.mark.parametrize("which", ["lqr", "lqr_est", "skyhook_full", "preview_est"])
def test_fmpy_validates_and_runs_the_fmu_like_suspctl(exported, which):
    fmpy = pytest.importorskip("fmpy", reason="FMPy (the test extra) runs the FMU")
    from fmpy.fmi2 import FMU2Slave
    from fmpy.validation import validate_fmu

    _out, files = exported
    sd, res = files[which]
    assert validate_fmu(str(res["fmu"])) == []
    md = fmpy.read_model_description(str(res["fmu"]))
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == which
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr[n] for n in sd.controller.input_labels]
    outs = [vr[n] for n in sd.controller.output_labels]
    y = _trace(sd)
    ref = discrete_controller_run(sd, y)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(res["fmu"])),
                    modelIdentifier=which, instanceName="check")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    got = np.empty_like(ref)
    for k in range(y.shape[1]):
        fmu.setReal(ins, list(y[:, k]))
        got[:, k] = fmu.getReal(outs)
        fmu.doStep(currentCommunicationPoint=k * sd.dt, communicationStepSize=sd.dt)
    fmu.terminate()
    fmu.freeInstance()
    assert np.max(np.abs(got - ref)) <= 1e-12 * max(1.0, np.abs(ref).max())


def test_the_header_names_sensors_actuators_and_units(tmp_path):
    sd = _designs()["lqr_est"]
    h, c = write_c(sd, tmp_path, name="ctl")
    text = h.read_text()
    for s in ("body_acc  [m/s^2]", "wheel_acc  [m/s^2]", "travel  [m]", "force  [N]",
              "dt = 0.001 s", "computation delay 1 sample"):
        assert s in text
    assert "#include <" not in c.read_text()  # dependency-free


def test_a_preview_design_exports_with_its_road_inputs_named(tmp_path):
    """A design made in discrete time exports as it is (no delay, not re-discretised);
    its road channels are named as roads in the header, the FMU as inputs in metres."""
    sd = _designs()["preview_est"]
    h, _c = write_c(sd, tmp_path, name="pv")
    text = h.read_text()
    for s in ("body_acc  [m/s^2]", "travel  [m]", "preview_road  [m]", "dt = 0.01 s",
              "computation delay 0 sample", "designed in discrete time",
              f"Design: {sd.name}"):
        assert s in text, s
    ideal, _c = write_c(sd.ideal, tmp_path, name="pv_ideal")  # it reads the car's states
    assert "tyre_defl  [m]  (signal no car measures: needs an estimator)" in ideal.read_text()
    continuous = lqr_design(car_model(QC).plant, {"heave_acc": 1.0}, force_weight=1e-6)
    with pytest.raises(TypeError, match="sampled_design"):
        write_c(continuous, tmp_path)


def test_bad_targets_are_named(tmp_path):
    sd = _designs()["lqr"]
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(ExportError, match="a_file"):
        write_c(sd, blocker / "sub")
    with pytest.raises(ExportError, match="C identifier"):
        write_c(sd, tmp_path, name="lqr.quarter")


def test_no_compiler_is_a_named_error(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(CompilerNotFoundError, match="no C compiler"):
        write_fmu(_designs()["lqr"], tmp_path)


def test_cli_names_an_unknown_design_and_a_study_without_the_hook(tmp_path, capsys):
    assert cli(["export", "comparison", "lqr.moon", "--dt", "1e-3", "--out",
                str(tmp_path), "--fast"]) == 2
    assert "lqr.quarter" in capsys.readouterr().err
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "s.py").write_text('"""A study without the hook."""\nSTUDY = "bare"\n'
                                         "def main(out_dir, fast=False):\n    pass\n")
    assert cli(["export", "bare", "x", "--dt", "1e-3", "--out", str(tmp_path),
                "--designs", str(tmp_path / "d")]) == 2
    assert "export_designs" in capsys.readouterr().err


@needs_cc
def test_cli_exports_the_comparisons_quarter_car_lqr(tmp_path, capsys):
    assert cli(["export", "comparison", "lqr.quarter", "--dt", "1e-3", "--delay", "1",
                "--out", str(tmp_path), "--fast"]) == 0
    out = capsys.readouterr().out
    assert "travel" in out and "[N]" in out
    for ext in ("c", "h", "fmu"):
        assert (tmp_path / f"lqr_quarter.{ext}").is_file()
    with pytest.raises(SystemExit) as info:  # refused by the parser, before any work
        cli(["export", "comparison", "lqr.quarter", "--dt", "-1", "--out", str(tmp_path),
             "--fast"])
    assert info.value.code == 2


def test_a_discrete_design_exports_with_its_delay_in_the_state(tmp_path):
    """delayed_discrete_design: the same gains acting ``delay`` samples late (suspctl's
    run of the export shifted by a sample); refused for a continuous design, a bad
    delay, and any delay on an estimated preview design (its filter would not know)."""
    from suspctl.errors import SampleTimeError
    from suspctl.implement import delayed_discrete_design

    sd = _designs()["preview_est"]
    ideal = sd.ideal
    y = np.random.default_rng(3).normal(size=(ideal.controller.ninputs, 40))
    now = discrete_controller_run(delayed_discrete_design(ideal, 0), y)
    late = delayed_discrete_design(ideal, 2)
    assert late.dt == ideal.dt and late.name == ideal.name
    np.testing.assert_allclose(discrete_controller_run(late, y)[:, 2:], now[:, :-2],
                               atol=1e-12 * np.abs(now).max())
    assert not np.any(discrete_controller_run(late, y)[:, :2])
    h, _c = write_c(late, tmp_path, name="late")
    assert "computation delay 2 sample" in h.read_text()
    # the delayed design's loop is the design's with the delay given to disk_margins
    from suspctl.implement import disk_margins

    m = disk_margins(late).all_loops["disk_margin"]
    assert m == pytest.approx(disk_margins(ideal, delay=2).all_loops["disk_margin"],
                              rel=1e-12)
    assert disk_margins(late).delay == 2
    with pytest.raises(SampleTimeError, match="filter"):
        delayed_discrete_design(sd, 1)
    for bad in (-1, 1.5, "1", None, True):
        with pytest.raises(SampleTimeError, match="whole number"):
            delayed_discrete_design(ideal, bad)
    with pytest.raises(TypeError, match="sampled_design"):
        delayed_discrete_design(_designs()["lqr"].design, 0)


@needs_cc
def test_cli_exports_the_preview_studys_estimated_design_at_its_own_rate(tmp_path, capsys):
    assert cli(["export", "preview", "quarter.preview.estimated", "--dt", "0.01",
                "--out", str(tmp_path), "--fast"]) == 0
    out = capsys.readouterr().out
    assert "body_acc" in out and "preview_road" in out and "[N]" in out
    for ext in ("c", "h", "fmu"):
        assert (tmp_path / f"quarter_preview_estimated.{ext}").is_file()
    # another rate is another design: refused with the design's own
    assert cli(["export", "preview", "quarter.lqr", "--dt", "0.02", "--out", str(tmp_path),
                "--fast"]) == 2
    assert "give --dt 0.01" in capsys.readouterr().err
