"""How slow a design made in discrete time may run: redesigned at each rate.

A continuous design is sampled at another rate by :func:`~suspctl.implement.sampled_design`
(:mod:`.rates`).  A design made in discrete time (a preview LQR: its gains come from the
car sampled at its ``dt`` and the cost integrated over each sample) has no continuous
law to sample: at another rate it is another design, with the same weights.
:func:`slowest_redesigned_rate` walks a grid of sample times from the shortest, builds
the design at each and measures its figures, and gives the longest sample time down to
which no figure is worse than the reference's (the design's own figures, at the rate
it was made for) by more than a tolerance, and what stopped it at the next: a figure
worse than that, a loop that the run's computation delay makes unstable, or a design
refused at that rate (the preview LQR refuses a sample time with fewer than four
samples per period of the car's fastest mode).  Every figure is one where larger is
worse (an RMS, a peak); a rate whose figures are better than the reference's is within
however much better they are.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np

from ..errors import (
    InfeasibleDesignError,
    SampleTimeError,
    SimulationDivergedError,
    UnstableSystemError,
)

__all__ = ["slowest_redesigned_rate", "REFUSED", "UNSTABLE"]

#: What ``build`` raises for a sample time the design cannot take (any other error is
#: a fault, not a result, and propagates).
REFUSED = (SampleTimeError, InfeasibleDesignError)
#: What ``evaluate`` raises for a loop that does not settle.
UNSTABLE = (UnstableSystemError, SimulationDivergedError)


def _worst(figures: dict, reference: dict) -> tuple[str, float]:
    """The figure most above its reference, and how far above (relative; <= 0 when
    every figure is at or below its reference)."""
    worst, dev = "", -np.inf
    for k, ref in reference.items():
        if ref == 0:
            continue
        d = figures[k] / ref - 1.0
        if d > dev:
            worst, dev = k, d
    return worst, dev


def slowest_redesigned_rate(build: Callable, evaluate: Callable, dts: Sequence[float],
                            reference: dict, tolerance: float = 0.05) -> dict:
    """The longest sample time of ``dts`` down to which the design, redesigned at each,
    has no figure more than ``tolerance`` above ``reference`` (larger is worse).

    Parameters
    ----------
    build : callable
        ``build(dt) -> design`` [s]; raises one of :data:`REFUSED` for a sample time
        the design cannot take.
    evaluate : callable
        ``evaluate(design) -> {figure: value}`` (the keys of ``reference``); raises one
        of :data:`UNSTABLE` for a loop that diverges.
    dts : sequence of float
        Sample times [s], shortest first, at least one.
    reference : dict
        The figures every rate is held to (figures that are 0 there are not compared).
    tolerance : float
        How much worse (larger) than its reference a figure may be (0.05: 5 %).

    Returns
    -------
    dict
        ``dt_s`` and ``rate_hz`` of the slowest rate within (None when the shortest
        sample time is already worse), ``stopped_by`` (``{"dt_s", "reason"}`` at the
        next sample time of the grid: ``"worse"`` with the ``figure`` and how far above
        its reference it is, ``excess``; ``"unstable"``; ``"refused"`` with the
        ``message``; or ``"end of grid"``), ``rows`` (``(dt_s, figures or None,
        status)`` per sample time tried) and ``tolerance``.

    Raises
    ------
    ValueError
        No sample times, a grid that is not shortest first, a tolerance that is not
        finite and > 0, an empty reference, one with a figure that is not finite and
        >= 0 or with none > 0, or a rate whose figures are missing or not finite.
    """
    dts = [float(dt) for dt in dts]
    if not dts or any(not (np.isfinite(dt) and dt > 0) for dt in dts):
        raise ValueError(f"dts = {dts!r}: give sample times [s], finite and > 0")
    if any(b <= a for a, b in itertools.pairwise(dts)):
        raise ValueError("dts must run from the shortest sample time to the longest")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance = {tolerance!r}: must be finite and > 0")
    if not reference:
        raise ValueError("reference: give the figures every rate is held to")
    bad = {k: v for k, v in reference.items() if not (np.isfinite(v) and v >= 0)}
    if bad:
        raise ValueError(f"reference figures {bad}: each must be finite and >= 0 (an RMS "
                         "or a peak, larger being worse)")
    if not any(v > 0 for v in reference.values()):
        raise ValueError(f"reference {reference}: every figure is 0, so no rate could be "
                         "worse; give at least one figure > 0")
    rows, slowest = [], None
    stopped = {"dt_s": None, "reason": "end of grid"}
    for dt in dts:
        try:
            design = build(dt)
        except REFUSED as err:
            rows.append((dt, None, "refused"))
            stopped = {"dt_s": dt, "reason": "refused", "message": str(err)}
            break
        try:
            figures = evaluate(design)
        except UNSTABLE:
            rows.append((dt, None, "unstable"))
            stopped = {"dt_s": dt, "reason": "unstable"}
            break
        missing = [k for k in reference if k not in figures]
        if missing or not all(np.isfinite(figures[k]) for k in reference):
            raise ValueError(f"evaluate gave {figures!r} at dt = {dt:g} s: every figure of "
                             f"the reference ({', '.join(reference)}) must be finite")
        name, dev = _worst(figures, reference)
        if dev > tolerance:
            rows.append((dt, figures, "worse"))
            stopped = {"dt_s": dt, "reason": "worse", "figure": name, "excess": dev}
            break
        rows.append((dt, figures, "within"))
        slowest = dt
    return {"dt_s": slowest, "rate_hz": None if slowest is None else 1.0 / slowest,
            "stopped_by": stopped, "rows": rows, "tolerance": float(tolerance)}
