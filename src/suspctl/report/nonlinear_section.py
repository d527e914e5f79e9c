"""The report section "Beyond the linear model": each design on the nonlinear car.

Every design of a study runs on the nonlinear car (tyre lift-off, travel stops, actuator
limits), against its linear self, with a verdict per design.

One call per study script::

    add_nonlinear_section(rep, {"passive": None, "lqr": lqr}, car, road, t,
                          limits=typical_limits(car), speed=v)

records, for each design ``D``, the results.json ids ``D.nonlinear.airborne_s``
(longest airborne time of any wheel [s]), ``D.nonlinear.stop_contacts`` (times a
stop closed, all corners), ``D.nonlinear.saturated_fraction`` (fraction of the time
an actuator limit is active), ``D.nonlinear.peak_heave_acc`` (on the nonlinear car
[m/s²]) and ``D.nonlinear.linear_holds`` (1 if no limit is reached and the headline
figure moves by less than :data:`HOLD_TOLERANCE`, else 0).
"""

from __future__ import annotations

import numpy as np

from ..nonlinear import Limits, Stop, simulate
from ..plotting import plot_responses
from .document import Report

__all__ = ["HOLD_TOLERANCE", "add_nonlinear_section", "typical_limits", "verdict"]

#: Relative change of the headline figure below which the linear figures "hold".
HOLD_TOLERANCE = 0.02


def _springs(car) -> float:
    if hasattr(car, "corners"):
        return float(np.mean([c.wheel_rate for c in car.corners.values()]))
    return float(car.wheel_rate)


def typical_limits(car, compression: float = 0.07, rebound: float = 0.09,
                   force_limit: float | None = 2500.0, bandwidth_hz: float | None = 20.0,
                   force_rate_limit: float | None = 6e4) -> Limits:
    """Typical passenger-car limits (assumptions, stated in the report): the tyre lifts
    off; bump stop 70 mm and rebound stop 90 mm of travel from static, each 10 times
    the (mean) suspension spring rate; actuators of 2500 N, 20 Hz bandwidth and
    60 kN/s force rate.  Passive designs have no actuator, so only the first two apply.

    Parameters
    ----------
    car : parameter set
        The car; its (mean) suspension spring rate sets the stops' stiffness.
    compression : float
        Bump-stop clearance from static [m].
    rebound : float
        Rebound-stop clearance from static [m].
    force_limit : float or None
        Actuator force limit [N] (None: unlimited).
    bandwidth_hz : float or None
        Actuator bandwidth [Hz] (None: ideal actuator, and then no rate limit).
    force_rate_limit : float or None
        Actuator force-rate limit [N/s].
    """
    k = 10 * _springs(car)
    return Limits(lift_off=True, compression_stop=Stop(compression, k),
                  rebound_stop=Stop(rebound, k), force_limit=force_limit,
                  bandwidth_hz=bandwidth_hz,
                  force_rate_limit=force_rate_limit if bandwidth_hz is not None else None)


def _lag_stable(car, bandwidth_hz: float, design) -> bool:
    """Is the linear closed loop with only the actuator lag stable?"""
    from ..nonlinear import assemble

    A = assemble(car, Limits(bandwidth_hz=bandwidth_hz), design).Az[0]
    return bool(np.linalg.eigvals(A).real.max() < 0)


class _Difference:
    """``a - b`` of two responses on the same time grid, for the signals given (a
    Response-like object for :func:`~suspctl.plotting.plot_responses`)."""

    def __init__(self, a, b, signals):
        self.t = a.t
        self._y = {n: np.asarray(a[n]) - np.asarray(b[n]) for n in signals}

    def __contains__(self, name):
        return name in self._y

    def __getitem__(self, name):
        return self._y[name]


_HEADLINE_UNITS = {"heave_acc": ("m/s²", 1.0), "heave": ("m", 1.0),
                   "roll": ("deg", float(np.degrees(1.0))),
                   "pitch": ("deg", float(np.degrees(1.0))),
                   "roll_acc": ("deg/s²", float(np.degrees(1.0))),
                   "pitch_acc": ("deg/s²", float(np.degrees(1.0)))}


def _corner_label(c: str) -> str:
    return c or "wheel"


def verdict(airborne: dict, contacts: int, saturated: float, change: float,
            headline_label: str) -> tuple[bool, str]:
    """(linear figures hold?, sentence) for one design on the nonlinear car.

    Parameters
    ----------
    airborne : dict
        ``{corner: time with the tyre off the road [s]}``.
    contacts : int
        Number of travel-stop contacts.
    saturated : float
        Fraction of the time an actuator limit is active (0..1).
    change : float
        Relative change of the headline figure, nonlinear against linear.
    headline_label : str
        What the headline figure is, for the sentence.
    """
    broken = []
    air = {c: a for c, a in airborne.items() if a > 0}
    if air:
        broken.append("tyre lift-off (" + ", ".join(f"{_corner_label(c)} {1e3 * a:.0f} ms"
                                                     for c, a in air.items()) + " airborne)")
    if contacts:
        broken.append(f"travel stops ({contacts} contact{'s' if contacts != 1 else ''})")
    if saturated > 0:
        broken.append(f"actuator limits (active {100 * saturated:.1f} % of the time)")
    if not broken and abs(change) < HOLD_TOLERANCE:
        return True, "the linear figures hold"
    if not broken:
        broken.append("the actuator's lag")
    if abs(change) < HOLD_TOLERANCE:
        return False, (f"limits reached ({', '.join(broken)}), but the {headline_label} "
                       f"changes by only {100 * change:+.1f} %")
    return False, (f"broken by {', '.join(broken)}: the {headline_label} changes by "
                   f"{100 * change:+.1f} %")


def add_nonlinear_section(report: Report, designs: dict, car, road, t, *, limits: Limits,
                          speed=None, wheelbase=None, right="same", delay=None,
                          headline: str = "heave_acc",
                          traces: int = 3, road_label: str = "the study's road",
                          heading: str = "Beyond the linear model") -> dict:
    """Add "Beyond the linear model" to ``report`` and record its results.json ids.

    Parameters
    ----------
    report : Report
        The report the section is added to.
    designs : dict
        ``{id: design}``; ``id`` is the ``D`` of the results ids (e.g. ``"passive"``,
        ``"lqr.quarter"``).  A design is ``None`` (the passive ``car``), a
        DesignResult (closed loop on ``car``), a parameter set (a passive design: that
        car), or ``(design, Limits)`` to simulate it under its own limits (e.g. a
        semi-active version with damper bounds).
    car : parameter set
        The passive car every design is closed on.
    road, speed, wheelbase, right, delay
        The road and how a profile maps onto time, as in
        :func:`suspctl.nonlinear.simulate`.
    t : array_like
        Times [s], evenly spaced.
    limits : Limits
        The limits that apply (stated as assumptions).
    headline : str
        The output whose peak is the headline figure (default body acceleration).
    road_label : str
        How the text names the road.
    heading : str
        Section heading (a report with two cars has two sections).
    traces : int
        Linear/nonlinear traces are drawn for up to this many designs (those whose
        headline figure changes most).

    Returns
    -------
    dict
        ``{id: {"airborne_s", "stop_contacts", "saturated_fraction", "peak_heave_acc",
        "linear_holds", "verdict", "linear": Response, "nonlinear": Response}}``.
    """
    report.section(heading)
    report.add_assumptions([f"Nonlinear check: {s}" for s in limits.describe()])
    report.text(
        f"Each design on {road_label} again, now on the nonlinear car "
        "(suspctl.nonlinear.simulate: the same plant matrices, plus the limits below; "
        "exact discretisation between samples, limit forces second-order across a "
        "switch, held to solve_ivp with event-located switching in the tests). The "
        "limits are typical values, not the study's: "
        + " ".join(limits.describe()))
    kw = {"speed": speed, "wheelbase": wheelbase, "right": right, "delay": delay}
    out, rows = {}, []
    headline_label = f"peak |{headline}|"
    # the table shows angles in degrees, as every other table and plot of the reports
    unit, to_unit = _HEADLINE_UNITS.get(headline, ("", 1.0))
    for key, entry in designs.items():
        design, lim = entry if isinstance(entry, tuple) else (entry, limits)
        own_car = car
        if design is not None and not hasattr(design, "controller"):
            own_car, design = design, None  # a passive design: its own parameter set
        lin = simulate(own_car, road, t, limits=Limits(), design=design, **kw)
        res = simulate(own_car, road, t, limits=lim, design=design, **kw)
        corners = res.corners
        airborne = {c: res.airborne_s(c) if lim.lift_off else 0.0 for c in corners}
        contacts = sum(res.stop_contacts(c) for c in corners)
        sat = res.saturated_fraction()
        p_lin = float(np.abs(lin[headline]).max())
        p_nl = float(np.abs(res[headline]).max())
        change = (p_nl - p_lin) / p_lin if p_lin > 0 else 0.0
        holds, text = verdict(airborne, contacts, sat, change, headline_label)
        if design is not None and lim.bandwidth_hz is not None and not _lag_stable(
                own_car, lim.bandwidth_hz, design):
            text += (f"; with the actuator's {lim.bandwidth_hz:g} Hz lag alone the closed loop "
                     "is unstable (it oscillates, bounded only by the limits)")
        worst_air = max(airborne.values()) if airborne else 0.0
        out[key] = {"airborne_s": worst_air, "stop_contacts": contacts,
                    "saturated_fraction": sat, "peak_heave_acc": float(np.abs(res["heave_acc"]).max()),
                    "linear_holds": int(holds), "verdict": text, "linear": lin, "nonlinear": res,
                    "change": change}
        rows.append((key, " / ".join(f"{_corner_label(c)} {1e3 * a:.1f}" for c, a in airborne.items()),
                     contacts, 100 * sat, to_unit * p_lin, to_unit * p_nl, 100 * change, text))
        report.compare(f"{key}.nonlinear.airborne_s", f"{key}: longest airborne time of a wheel",
                       "s", worst_air)
        report.compare(f"{key}.nonlinear.stop_contacts", f"{key}: travel-stop contacts", "-",
                       contacts)
        report.compare(f"{key}.nonlinear.saturated_fraction",
                       f"{key}: fraction of time an actuator limit is active", "-", sat)
        report.compare(f"{key}.nonlinear.peak_heave_acc",
                       f"{key}: peak body acceleration on the nonlinear car", "m/s²",
                       out[key]["peak_heave_acc"], None,
                       f"linear model: {float(np.abs(lin['heave_acc']).max()):.4g} m/s²; {text}")
        report.compare(f"{key}.nonlinear.linear_holds", f"{key}: linear figures hold (1/0)", "-",
                       int(holds), None, text)
    report.table(["design", "airborne per wheel [ms]", "stop contacts", "actuator limit active [%]",
                  f"{headline_label} linear" + (f" [{unit}]" if unit else ""),
                  "nonlinear" + (f" [{unit}]" if unit else ""), "change [%]", "verdict"], rows,
                 caption="Airborne time: the tyre would have to pull (linear) / does not "
                         "touch the road (nonlinear), crossings interpolated between samples.")
    shown = sorted(out, key=lambda k: -abs(out[k]["change"]))[:traces]
    if shown:
        first = out[shown[0]]["nonlinear"]
        signals = [headline]
        for base in ("travel", "tyre_force_total"):
            names = [n for n in first.output_names if n == base or n.startswith(base + "_")]
            names = [n for n in names if not (base == "travel" and n.startswith("travel_vel"))]
            if names:
                signals.append(max(names, key=lambda n: np.abs(first[n]).max()))
        responses, diffs = {}, {}
        for k in shown:
            responses[f"{k} linear"] = out[k]["linear"]
            responses[f"{k} nonlinear"] = out[k]["nonlinear"]
            diffs[k] = _Difference(out[k]["nonlinear"], out[k]["linear"], signals)
        # the window where they differ most: 3 s around the largest headline difference
        tt = first.t
        worst = max(shown, key=lambda k: np.abs(diffs[k][headline]).max())
        t_star = float(tt[int(np.argmax(np.abs(diffs[worst][headline])))])
        lo = max(float(tt[0]), min(t_star - 1.5, float(tt[-1]) - 3.0))
        window = (lo, min(float(tt[-1]), lo + 3.0))
        report.figure(plot_responses(responses, signals, t_range=window,
                                     title="Linear against nonlinear car"),
                      "The designs whose headline figure the limits change most: linear "
                      f"model against the nonlinear car (worst corner shown), {window[0]:.1f}-"
                      f"{window[1]:.1f} s: the window around the largest difference.")
        report.figure(plot_responses(diffs, signals, title="Nonlinear minus linear"),
                      "The same designs over the whole run: nonlinear car minus linear "
                      "model (zero where the linear figures hold), which the overlaid "
                      "traces hide where they coincide.")
    return out
