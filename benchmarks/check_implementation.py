"""Issue 22's closing figures: the comparison's quarter-car and full-car LQR (tuned as
the comparison tunes them) ideal / estimated (three sensor sets) / sampled at 1 kHz
with one sample of delay / at the slowest rate within 5 %, the all-loop disk margins,
and the FMPy-against-suspctl difference of the exported FMU.

    PYTHONPATH=src python3 benchmarks/check_implementation.py [--fast]
"""

from __future__ import annotations

import importlib.util
import sys
import tempfile
from pathlib import Path

import numpy as np

from suspctl import presets
from suspctl.errors import SampleTimeError
from suspctl.implement import (
    SENSOR_SETS,
    rate_grid,
    road_table,
    sampled_design,
    sampled_estimated_design,
    sampled_metrics,
    sensor_set,
)
from suspctl.implement.export import discrete_controller_run, export_design
from suspctl.report.implementation_section import implementation_figures

ROOT = Path(__file__).resolve().parents[1]


def _comparison():
    spec = importlib.util.spec_from_file_location("comparison", ROOT / "designs" / "comparison.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def fmpy_difference(sd, y, out_dir) -> float:
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    res = export_design(sd, out_dir, name="check")
    md = fmpy.read_model_description(str(res["fmu"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr[n] for n in sd.controller.input_labels]
    outs = [vr[n] for n in sd.controller.output_labels]
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(res["fmu"])),
                    modelIdentifier="check", instanceName="check")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    ref = discrete_controller_run(sd, y)
    got = np.empty_like(ref)
    for k in range(y.shape[1]):
        fmu.setReal(ins, list(y[:, k]))
        got[:, k] = fmu.getReal(outs)
        fmu.doStep(currentCommunicationPoint=k * sd.dt, communicationStepSize=sd.dt)
    fmu.terminate()
    fmu.freeInstance()
    return float(np.max(np.abs(got - ref))), float(np.max(np.abs(ref)))


def main(fast: bool) -> None:
    cmp_ = _comparison()
    designs = cmp_.export_designs(fast=fast, names=["lqr.quarter", "lqr.full"])
    duration = 8.0 if fast else 20.0
    per_decade = 3 if fast else 12  # the comparison's grid of the slowest-rate search
    for did, d in designs.items():
        label = did.split(".")[1]
        params = presets.get("study002" if label == "quarter" else "study000").params
        sc = cmp_.scenario_for(params, label, cmp_.ROAD_CLASS[label], duration)
        # the comparison's road, sampled every 1 ms and linear between (as its report)
        table = road_table(sc.road, duration, h=1e-3, speed=sc.speed, wheelbase=sc.wheelbase,
                           right=sc.right)
        f = implementation_figures(d, table, duration, dt=1e-3, delay=1,
                                   rates=rate_grid(per_decade))
        print(f"== {did} on {sc.name} (controller reads "
              f"{', '.join(d.controller.input_labels)})")
        def row(label, m, keys=("rms_heave_acc", "rms_travel", "rms_tyre_force", "rms_force")):
            if isinstance(m, dict):
                print(f"  {label:<34}" + "".join(f"{m[k]:>12.5g}" for k in keys))
            else:
                print(f"  {label:<34}{m}")

        print(f"  {'':<34}" + "".join(f"{k:>12}" for k in ("acc m/s2", "travel m",
                                                         "tyre N", "force N")))
        row("ideal", f["ideal"])
        for s, m in f["estimated"].items():
            row(f"estimated ({s})", m)
        for dl, m in f["sampled"].items():
            row(f"sampled 1 kHz, delay {dl}", m)
        for dl, sl in f["slowest"].items():
            if isinstance(sl, dict):
                row(f"at slowest rate {sl['rate_hz']:.4g} Hz, delay {dl}", sl["figures"])
                print(f"    next slower rate of the grid {sl['next_rate_hz']:.4g} Hz: "
                      f"{sl['next_outcome']}; "
                      + (f"unstable from {sl['unstable_rate_hz']:.4g} Hz (grid)"
                         if sl["unstable_rate_hz"] else "stable at every grid rate"))
            else:
                row(f"slowest rate, delay {dl}", sl)
        for s in SENSOR_SETS:
            try:
                sd = sampled_estimated_design(d, sensor_set(d.plant, s), 1e-3, 1)
                row(f"dlqe ({s}) 1 kHz, delay 1", sampled_metrics(sd, table, duration))
            except SampleTimeError as err:
                row(f"dlqe ({s}) 1 kHz, delay 1", f"unstable: {err}")
        m = f["margins"]
        print(f"  all-loop disk margin {m.all_loops['disk_margin']:.4g} "
              f"({m.all_loops['gain_margin_db']:.3g} dB, {m.all_loops['phase_margin_deg']:.3g} deg "
              f"at {m.all_loops['frequency_hz']:.3g} Hz){'  BELOW 6 dB' if m.below_threshold else ''}")
        for a, v in m.loops.items():
            print(f"    loop {a}: disk {v['gain_margin_db']:.3g} dB / {v['phase_margin_deg']:.3g} deg; "
                  f"classical {v['classical_gain_margin_db']:.3g} dB / "
                  f"{v['classical_phase_margin_deg']:.3g} deg")
        sd = sampled_design(d, 1e-3, 1)
        res = sd.simulate(table, duration, h_max=1e-3)
        y = np.vstack([res[s] for s in sd.controller.input_labels])
        with tempfile.TemporaryDirectory() as tmp:
            diff, size = fmpy_difference(sd, y, tmp)
        print(f"  FMU (1 kHz, delay 1) by FMPy vs suspctl on the recorded sensor trace "
              f"({y.shape[1]} samples): max |diff| {diff:.3g} N (forces up to {size:.4g} N)")


if __name__ == "__main__":
    main("--fast" in sys.argv)
