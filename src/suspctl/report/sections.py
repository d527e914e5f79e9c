"""Report sections every study shares.

They are parameters and assumptions, the model (modes table and pole map), time
responses and Bode plots."""

from __future__ import annotations

import control
import numpy as np

from ..analysis import frequency_response, modes, resonance, subsystem
from ..plotting import plot_frequency_responses, plot_poles, plot_responses
from ..signals import road_inputs_of
from .document import Report, fmt, parameters_rows

__all__ = ["add_parameters", "add_model", "add_design_modes", "add_responses", "add_bode"]


def _as_preset(car):
    """A Preset for a preset, a preset name, a car file path or a bare parameter set."""
    import dataclasses

    from .. import presets

    if isinstance(car, presets.Preset):
        return car
    if dataclasses.is_dataclass(car) and not isinstance(car, type):
        return presets.Preset(name=type(car).__name__, study=None, source="given in the script",
                              description=f"{type(car).__name__} parameter set", params=car)
    return presets.load(car)


def _is_car_file(car) -> bool:
    import os
    from pathlib import Path

    return (isinstance(car, os.PathLike) or isinstance(car, str)) and (
        str(car).endswith(".toml") or Path(car).is_file())


def add_parameters(report: Report, car, heading: str | None = None) -> None:
    """Parameter table of a car, how its source was read, and its assumptions.

    Parameters
    ----------
    report : Report
        The report the section is added to.
    car : Preset, parameter set, preset name or car-file path
        A :class:`suspctl.presets.Preset`, a bare parameter set (``QuarterCar`` ...),
        a preset name or a TOML car file (:func:`suspctl.presets.load`).
    heading : str, optional
        Section heading (default ``"Parameters: <name>"``).

    A car whose fields mostly repeat one already listed in this report gets only the
    rows that differ (with the name of the full table); long tables are folded.
    """
    preset = _as_preset(car)
    if _is_car_file(car):
        report.add_input(car)
    report.section(heading or f"Parameters: {preset.name}")
    report.text(f"{preset.description}. Source: {preset.source}.")
    rows = parameters_rows(preset.params)
    listed = report.parameter_sets
    base = None
    for name, earlier in listed:
        same = {r[0] for r in rows} & set(earlier)
        shared = [r for r in rows if r[0] in same and earlier[r[0]] == r[1]]
        if len(rows) > 6 and len(shared) >= len(rows) / 2:
            base = (name, shared)
            break
    if base is not None:
        name, shared = base
        diff = [r for r in rows if r not in shared]
        report.text(f"{len(shared)} of {len(rows)} fields are as in {name} (listed above); "
                    + ("the others:" if diff else "no field differs."))
        if diff:
            report.table(["field", "value", "unit"], diff, title="Fields that differ")
    else:
        elsewhere = preset.study is not None and preset.study != report.study
        if elsewhere:
            report.text(f"The car of study {preset.study}; its report has the same table "
                        "with the reading of the source and the assumptions.")
        report.table(["field", "value", "unit"], rows,
                     title=f"{type(preset.params).__name__} fields of {preset.name}",
                     collapsed=True if elsewhere else None)
    listed.append((preset.name, {r[0]: r[1] for r in rows}))
    if preset.notes:
        report.text("How the source's table was read:")
        report.bullets(preset.notes)
    if preset.assumptions:
        n = len(preset.assumptions)
        report.text(f"The source does not give {n} value{'s' if n > 1 else ''} of this car; "
                    "what was assumed, and why, is listed under Assumptions.")
        report.add_assumptions(preset.assumptions)


def add_model(report: Report, params, label: str, closed_loops: dict | None = None):
    """Modes table (damped and undamped), a closed-loop modes table per design and
    the pole map; returns the ModalAnalysis of the passive car.

    Parameters
    ----------
    report : Report
        The report the section is added to.
    params : parameter set
        The passive car.
    label : str
        How the text and tables name the car.
    closed_loops : dict, optional
        ``{design label: closed-loop StateSpace or DesignResult}``.
    """
    from ..plants import mechanics

    an = modes(params)
    report.section(f"Model: {label}")
    report.text("Modes named by the motion holding most of their kinetic energy; f_n is "
                "|λ|/2π of the damped system, ζ its damping ratio, and the undamped "
                "frequency comes from K φ = ω² M φ.")
    report.table(["mode", "motion", "f_n [Hz]", "ζ [-]", "f_d [Hz]", "undamped f [Hz]"],
                 [(r["mode"], r["motion"], r["f_n_hz"], r["zeta"], r["f_d_hz"],
                   r["f_undamped_hz"]) for r in an.rows()], collapsed=False)
    maps = {"passive": an}
    for name, loop in (closed_loops or {}).items():
        system = getattr(loop, "closed_loop", loop)
        maps[name] = modes(system, mechanics_model=mechanics(params))
    if len(maps) > 1:
        add_design_modes(report, {k: v for k, v in maps.items() if k != "passive"},
                         passive=an)
    from ..plants import plant as build_plant

    p = build_plant(params)
    road = next(iter(road_inputs_of(p.input_labels)), None)
    zeros, caption_zeros = {}, ""
    if road is not None and "heave_acc" in p.output_labels:
        zeros[f"zeros {road} → heave_acc"] = control.zeros(subsystem(p, road, "heave_acc"))
        caption_zeros = (f"; circles without a fill are the transmission zeros of the "
                         f"passive car from {road} to body acceleration")
    report.figure(plot_poles(maps, title=f"Pole map: {label}", zeros=zeros),
                  "Poles in the s-plane (rad/s), modes named on the passive car; the "
                  "dotted rays are lines of constant damping ratio ζ" + caption_zeros + ".")
    return an


def add_design_modes(report: Report, analyses: dict, passive=None, params=None) -> None:
    """One table of closed-loop modes (f_n, ζ) with a column per design.

    Controller states that are not a vibration mode (real poles of filters) are
    listed by name and frequency like the others.

    Parameters
    ----------
    report : Report
        The report the table is added to.
    analyses : dict
        ``{design label: ModalAnalysis, closed-loop StateSpace or DesignResult}``; a
        system's states are named after the plant's DOFs (displacement or velocity
        form).
    passive : ModalAnalysis, optional
        The passive car's modes, as a first column ``"passive"``.
    params : parameter set, optional
        The car: names the modes by kinetic energy.
    """
    from ..plants import mechanics

    model = None if params is None else mechanics(params)

    def as_modes(x):
        if hasattr(x, "damped"):
            return x
        return modes(getattr(x, "closed_loop", x), mechanics_model=model)

    columns = {k: as_modes(v) for k, v in analyses.items()}
    if passive is not None:
        columns = {"passive": passive, **columns}
    by_mode: dict[tuple, dict] = {}
    for label, an in columns.items():
        seen: dict[str, int] = {}
        for m in an.damped:
            rank = seen.get(m.name, 0)
            seen[m.name] = rank + 1
            by_mode.setdefault((m.name, rank), {})[label] = m
    header = ["mode"] + [f"{k}: f_n [Hz] / ζ" for k in columns]
    rows = []
    for (name, rank), entry in sorted(by_mode.items(), key=lambda kv: min(
            m.frequency_hz for m in kv[1].values())):
        cells = [name if rank == 0 else f"{name} #{rank + 1}"]
        for label in columns:
            m = entry.get(label)
            cells.append("—" if m is None else f"{fmt(m.frequency_hz, 3)} / {fmt(m.damping_ratio, 3)}")
        rows.append(cells)
    report.table(header, rows, title="Closed-loop modes of each design",
                 caption="Natural frequency |λ|/2π and damping ratio of every closed-loop "
                 "pole pair, named by the motion holding most of its kinetic energy; "
                 "ζ = 1 marks a real (non-oscillating) pole.", collapsed=False)


def add_responses(report: Report, responses: dict, outputs: list[str], caption: str,
                  title: str | None = None, t_range=None) -> None:
    """A figure of time responses of several designs (:func:`suspctl.plotting.plot_responses`).

    Parameters
    ----------
    report : Report
        The report the figure is added to.
    responses : dict
        ``{label: Response}``, one curve each.
    outputs : list of str
        Signals to plot, one panel each.
    caption : str
        Text below the figure.
    title : str, optional
        Figure title.
    t_range : (float, float), optional
        Time window shown [s].
    """
    report.figure(plot_responses(responses, outputs, title=title, t_range=t_range), caption)


def add_bode(report: Report, systems: dict, input: str, output: str, caption: str,
             f=None, title: str | None = None) -> dict:
    """Bode plot of ``input -> output`` for several systems; returns the responses.

    The caption gains, per curve, what :func:`suspctl.analysis.resonance` finds (the
    interior peak, or "no resonance" and the DC gain), so no reader takes the edge of
    the plotted range for a resonance.

    Parameters
    ----------
    report : Report
        The report the figure is added to.
    systems : dict
        ``{label: StateSpace or DesignResult}``.
    input : str
        Input signal name (e.g. ``"road"``).
    output : str
        Output signal name (e.g. ``"heave_acc"``).
    caption : str
        Text below the figure.
    f : array_like, optional
        Frequencies [Hz] (default: 500 log-spaced from 0.1 to 50 Hz).
    title : str, optional
        Figure title.
    """
    f = np.logspace(-1, 1.7, 500) if f is None else f
    curves = {label: frequency_response(sys, input, output, f) for label, sys in systems.items()}
    found = "; ".join(f"{label}: {resonance(sys, input, output, f=f).describe()}"
                      for label, sys in systems.items())
    report.figure(plot_frequency_responses(curves, title=title), f"{caption} {found}.")
    return curves
