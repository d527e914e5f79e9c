"""Report sections every study shares: parameters and assumptions, the model (modes
table and pole map), time responses and Bode plots."""

from __future__ import annotations

import numpy as np

from ..analysis import frequency_response, modes, resonance
from ..plotting import plot_frequency_responses, plot_poles, plot_responses
from .document import Report, parameters_rows

__all__ = ["add_parameters", "add_model", "add_responses", "add_bode"]


def add_parameters(report: Report, preset, heading: str | None = None) -> None:
    """Parameter table of a preset, how its table was read, and its assumptions."""
    report.section(heading or f"Parameters: {preset.name}")
    report.text(f"{preset.description}. Source: {preset.source}.")
    report.table(["field", "value", "unit"], parameters_rows(preset.params))
    if preset.notes:
        report.text("How the source's table was read:")
        report.bullets(preset.notes)
    if preset.assumptions:
        report.text("Values the source does not give (also listed under Assumptions):")
        report.bullets(preset.assumptions)
        report.add_assumptions(preset.assumptions)


def add_model(report: Report, params, label: str, closed_loops: dict | None = None):
    """Modes table (damped and undamped) and pole map; returns the ModalAnalysis."""
    from ..plants import mechanics

    an = modes(params)
    report.section(f"Model: {label}")
    report.text("Modes named by the motion holding most of their kinetic energy; f_n is "
                "|λ|/2π of the damped system, ζ its damping ratio, and the undamped "
                "frequency comes from K φ = ω² M φ.")
    report.table(["mode", "dominant DOF", "f_n [Hz]", "ζ [-]", "f_d [Hz]", "undamped f [Hz]"],
                 [(r["mode"], r["dominant_dof"], r["f_n_hz"], r["zeta"], r["f_d_hz"],
                   r["f_undamped_hz"]) for r in an.rows()])
    maps = {"passive": an}
    for name, loop in (closed_loops or {}).items():
        maps[name] = modes(loop, mechanics_model=mechanics(params))
    report.figure(plot_poles(maps, title=f"Pole map: {label}"),
                  "Poles in the s-plane (rad/s), modes named on the passive car.")
    return an


def add_responses(report: Report, responses: dict, outputs: list[str], caption: str,
                  title: str | None = None, t_range=None) -> None:
    report.figure(plot_responses(responses, outputs, title=title, t_range=t_range), caption)


def add_bode(report: Report, systems: dict, input: str, output: str, caption: str,
             f=None, title: str | None = None) -> dict:
    """Bode plot of ``input -> output`` for several systems; returns the responses.

    The caption gains, per curve, what :func:`suspctl.analysis.resonance` finds (the
    interior peak, or "no resonance" and the DC gain), so no reader takes the edge of
    the plotted range for a resonance."""
    f = np.logspace(-1, 1.7, 500) if f is None else f
    curves = {label: frequency_response(sys, input, output, f) for label, sys in systems.items()}
    found = "; ".join(f"{label}: {resonance(sys, input, output, f=f).describe()}"
                      for label, sys in systems.items())
    report.figure(plot_frequency_responses(curves, title=title), f"{caption} {found}.")
    return curves
