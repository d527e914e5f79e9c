"""The report section "From design to the car": sensors, sampling and disk margins.

It shows each active design fed by measured sensors (Kalman filter), sampled with
computation delay, and its disk margins.

One call per study script, after the designs are tuned::

    add_implementation_section(rep, {"lqr.quarter": lqr, ...}, road, duration,
                               speed=v)

For each design ``D`` it shows the sensors the design needs, its figures (RMS comfort,
travel, tyre force, force) ideal / estimated on each sensor set / sampled at ``dt``
with 0 and ``delay`` samples of delay, the slowest rate at which no figure is 5 % worse
than the ideal's and the rate of instability (both delays), and the disk margins at the plant input
(loop at a time, all loops at once; a design below
:data:`~suspctl.implement.margins.DISK_MARGIN_THRESHOLD_DB` is flagged).  With
``record=True`` it records the results.json ids ``D.estimated.rms_heave_acc`` (the
``default_set`` sensor set; designs whose controller reads signals a car does not
measure only), ``D.sampled.rms_heave_acc`` (at ``dt`` with ``delay``),
``D.slowest_rate_hz`` (with ``delay``) and ``D.disk_margin_db`` (all loops at once).
"""

from __future__ import annotations

from ..errors import SampleTimeError, UnknownNameError, UnobservableError, UnstableSystemError
from ..implement import (
    SENSOR_KINDS,
    SENSOR_SETS,
    disk_margins,
    estimated_design,
    ideal_metrics,
    rate_grid,
    road_table,
    sampled_design,
    sampled_metrics,
    sensor_set,
    slowest_rate_on_grid,
)
from ..signals import base_of
from .document import Report, fmt

__all__ = ["implementation_figures", "add_implementation_section"]

_NO = (UnobservableError, UnstableSystemError, SampleTimeError, UnknownNameError)


def _needs_estimation(design) -> bool:
    return any(base_of(s) not in SENSOR_KINDS for s in design.controller.input_labels)


def implementation_figures(design, road, duration: float, *, sets=tuple(SENSOR_SETS),
                           dt: float = 1e-3, delay: int = 1, tolerance: float = 0.05,
                           rates=None, **road_kwargs) -> dict:
    """Every figure of the section for one design.

    Parameters
    ----------
    design : DesignResult
        A linear design.
    road : Profile or callable
        The road (or a :func:`~suspctl.implement.sampled.road_table`).
    duration : float
        Its length [s].
    sets : iterable of str
        Sensor sets (keys of :data:`~suspctl.implement.sensors.SENSOR_SETS`).
    dt : float
        Sample time of the sampled figures [s].
    delay : int
        Computation delay of the delayed case [samples].
    tolerance : float
        Relative band of the slowest rate (0.05: 5 %).
    rates : array_like, optional
        The grid of the slowest-rate search [Hz], fastest first (default
        :func:`~suspctl.implement.rates.rate_grid`: 12 per decade, 10 kHz to 1 Hz).
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        ``ideal``, ``estimated`` ({set: figures or the reason none}), ``sampled``
        ({delay: figures}), ``slowest`` ({delay: :func:`slowest_rate_on_grid`'s dict
        or a reason}), ``margins`` (:class:`~suspctl.implement.margins.DiskMargins`),
        ``needs_estimation`` (bool).
    """
    if not callable(road):
        road = road_table(road, duration, **road_kwargs)
    ideal = ideal_metrics(design, road, duration)
    est = {}
    needs = _needs_estimation(design)
    for s in sets:
        if not needs:
            est[s] = "measured directly"
            continue
        try:
            e = estimated_design(design, sensor_set(design.plant, s))
            est[s] = ideal_metrics(e, road, duration)
        except _NO as err:
            est[s] = f"none: {err}"
    sampled, slowest = {}, {}
    for d in sorted({0, int(delay)}):
        try:
            sampled[d] = sampled_metrics(sampled_design(design, dt, d), road, duration)
        except _NO as err:
            sampled[d] = f"unstable: {err}"
        try:
            slowest[d] = slowest_rate_on_grid(design, road, duration, tolerance, delay=d,
                                              rates=rates, reference=ideal)
        except _NO as err:
            slowest[d] = f"none: {err}"
    return {"ideal": ideal, "estimated": est, "sampled": sampled, "slowest": slowest,
            "margins": disk_margins(design), "needs_estimation": needs}


def _cell(fig, key="rms_heave_acc"):
    return fmt(fig[key]) if isinstance(fig, dict) else str(fig).split(":")[0]


def add_implementation_section(report: Report, designs: dict, road, duration: float, *,
                               sets=tuple(SENSOR_SETS), default_set: str = "all",
                               dt: float = 1e-3, delay: int = 1, tolerance: float = 0.05,
                               record: bool = True, heading: str = "From design to the car",
                               per_decade: int = 12, road_step: float = 1e-3,
                               **road_kwargs) -> dict:
    """Add the section for every design and (``record``) its results.json ids.

    Parameters
    ----------
    report : Report
        The study's report.
    designs : dict
        ``{id prefix: design}`` (e.g. ``{"lqr.quarter": ...}``); linear designs only
        (others are skipped with a sentence).
    road : Profile
        The study's road.
    duration : float
        Its length [s].
    sets : iterable of str
        Sensor sets shown.
    default_set : str
        The set of the ``D.estimated.rms_heave_acc`` id.
    dt : float
        Sample time of ``D.sampled.*`` [s].
    delay : int
        Computation delay of ``D.sampled.*`` and ``D.slowest_rate_hz`` [samples].
    tolerance : float
        Band of the slowest rate (0.05: 5 %).
    record : bool
        Record the ids.
    heading : str
        The section's heading.
    per_decade : int
        Rates per decade of the slowest-rate search's grid
        (:func:`~suspctl.implement.rates.rate_grid`, 10 kHz down to 1 Hz; a fast
        report may take fewer).
    road_step : float
        Spacing of the road's samples, linear between them [s] (1 ms: the ideal's
        step, so the 1 kHz loop meets the road at its samples).
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        :func:`implementation_figures` by design id.
    """
    import control

    report.section(heading)
    table = road_table(road, duration, h=road_step, **road_kwargs)
    rates = rate_grid(per_decade)
    report.text(
        f"Each active design as a car would run it. Estimated: the design's controller fed by "
        f"a steady-state Kalman filter (python-control lqe) on a sensor set ({', '.join(sets)}; "
        "noise densities suspctl.implement.DEFAULT_NOISE, the road the filter expects ISO "
        "8608 class C at 20 m/s under every wheel). Sampled: the controller at "
        f"{1 / dt:g} Hz, zero-order hold, with 0 and {delay} sample(s) of computation delay, "
        "on the car discretised exactly at that rate. Slowest rate: the rates "
        f"10^(j/{per_decade}) Hz ({per_decade} per decade, {rates[0]:.4g} Hz down to "
        f"{rates[-1]:.4g} Hz) are tried fastest first; the slowest rate is the last one "
        f"down to which no figure (RMS body acceleration, travel, tyre force, force) "
        f"is more than {tolerance:.0%} worse (larger) than the ideal's (a figure better "
        "than the ideal's is within), the next slower rate of the grid being outside "
        "that band or unstable. Unstable: the fastest rate of the same grid "
        "at which the sampled loop is unstable (eigenvalues). The road: its samples every "
        f"{road_step * 1e3:g} ms, linear between them. Disk "
        "margins at the plant input, balanced disk (skew 0); all loops: every actuator "
        "perturbed at once (diagonal)."
        + (f" The estimated ids use the sensor set {default_set} "
           f"({', '.join(SENSOR_SETS[default_set])} at every corner)." if record else ""))
    out, rows, mrows, skipped = {}, [], [], []
    for did, design in designs.items():
        if not isinstance(getattr(design, "controller", None), control.StateSpace) or \
                design.controller.noutputs == 0:
            skipped.append(did)
            continue
        f = implementation_figures(design, table, duration, sets=sets, dt=dt, delay=delay,
                                   tolerance=tolerance, rates=rates)
        out[did] = f
        sl = {d: (fmt(v["rate_hz"]) if isinstance(v, dict) else "—")
              for d, v in f["slowest"].items()}
        un = {d: (fmt(v["unstable_rate_hz"]) if isinstance(v, dict) and v["unstable_rate_hz"]
                  else f"stable to {rates[-1]:.4g} Hz" if isinstance(v, dict) else "—")
              for d, v in f["slowest"].items()}
        rows.append([did, ", ".join(design.controller.input_labels), _cell(f["ideal"])]
                    + [_cell(f["estimated"][s]) for s in sets]
                    + [_cell(f["sampled"][d]) for d in sorted(f["sampled"])]
                    + [f"{sl[d]} / {un[d]}" for d in sorted(sl)])
        m = f["margins"]
        worst = min(m.loops.values(), key=lambda v: v["disk_margin"])
        mrows.append([did, fmt(m.all_loops["disk_margin"]), fmt(m.all_loops["gain_margin_db"]),
                      fmt(m.all_loops["phase_margin_deg"]), fmt(worst["gain_margin_db"]),
                      fmt(worst["classical_gain_margin_db"]),
                      fmt(worst["classical_phase_margin_deg"]),
                      "below threshold" if m.below_threshold else "ok"])
        if record:
            if f["needs_estimation"] and isinstance(f["estimated"].get(default_set), dict):
                report.record(f"{did}.estimated.rms_heave_acc",
                              f"{did}: RMS body acceleration, estimated ({default_set} sensors)",
                              "m/s²", f["estimated"][default_set]["rms_heave_acc"],
                              note=f"sensor set {default_set}: "
                                   + ", ".join(sensor_set(design.plant, default_set)))
            if isinstance(f["sampled"].get(delay), dict):
                report.record(f"{did}.sampled.rms_heave_acc",
                              f"{did}: RMS body acceleration sampled at {1 / dt:g} Hz, "
                              f"{delay} sample(s) of delay", "m/s²",
                              f["sampled"][delay]["rms_heave_acc"])
            if isinstance(f["slowest"].get(delay), dict):
                sl = f["slowest"][delay]
                report.record(f"{did}.slowest_rate_hz",
                              f"{did}: slowest rate within {tolerance:.0%} of the ideal "
                              f"figures ({delay} sample(s) of delay; grid 10^(j/{per_decade}) "
                              "Hz)", "Hz", sl["rate_hz"],
                              note=f"next slower rate of the grid {sl['next_rate_hz']:.4g} Hz: "
                                   f"{sl['next_outcome']}")
            report.record(f"{did}.disk_margin_db", f"{did}: all-loop disk-based gain margin "
                          "at the plant input", "dB", m.all_loops["gain_margin_db"],
                          note="below the threshold" if m.below_threshold else "")
    delays = sorted({0, int(delay)})
    report.table(["design", "sensors it needs", "ideal"] + [f"estimated: {s}" for s in sets]
                 + [f"sampled {1 / dt:g} Hz, delay {d}" for d in delays]
                 + [f"slowest rate within {tolerance:.0%} / unstable [Hz], delay {d}"
                    for d in delays], rows,
                 caption="RMS body acceleration [m/s²] on the study's road; 'measured "
                         "directly': the design reads only signals a car measures.")
    report.table(["design", "all-loop disk margin α", "all-loop gain margin [dB]",
                  "all-loop phase margin [deg]", "worst loop-at-a-time gain margin [dB]",
                  "classical gain margin [dB]", "classical phase margin [deg]", "flag"],
                 mrows, caption="Disk margins at the plant input (balanced disk).")
    if skipped:
        report.text("Not linear designs (no margins or sampling): " + ", ".join(skipped) + ".")
    return out
