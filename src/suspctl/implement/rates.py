"""How slow a sampled design may run, and the rate at which its loop goes unstable.

Its figures are set against the ideal design's, rate by rate (a grid from 10 kHz down,
or a bisection), and :func:`stability_limit` finds where the loop goes unstable."""

from __future__ import annotations

import itertools

import numpy as np

from ..errors import SampleTimeError
from ..signals import base_of
from ..sim import simulate, time_vector
from .sampled import METRICS, SampledDesign, road_table, sampled_design

__all__ = ["ideal_metrics", "sampled_metrics", "slowest_rate_within", "rate_grid",
           "slowest_rate_on_grid", "stability_limit"]



def _metrics(res) -> dict:
    def rms(x):
        return float(np.sqrt(np.mean(np.asarray(x) ** 2)))

    names = res.output_names
    out = {"rms_heave_acc": rms(res["heave_acc"])}
    for key, base in (("rms_travel", "travel"), ("rms_tyre_force", "tyre_force"),
                      ("rms_force", "force")):
        vals = [rms(res[n]) for n in names if base_of(n) == base]
        out[key] = max(vals) if vals else 0.0
    return out


def ideal_metrics(design, road, duration: float, dt: float = 1e-3, **road_kwargs) -> dict:
    """:data:`METRICS` of the continuous design's closed loop (sampled every ``dt``).

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    road : Profile or callable
        The road, or a :func:`road_table`.
    duration : float
        Length [s].
    dt : float
        Output spacing of the simulation [s].
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        RMS values in SI units (m/s², m, N, N).
    """
    t = time_vector(duration, dt)
    if callable(road):
        return _metrics(simulate(design.closed_loop, road(design.closed_loop, t), t))
    return _metrics(simulate(design.closed_loop, road, t, **road_kwargs))


def sampled_metrics(sampled: SampledDesign, road, duration: float, **road_kwargs) -> dict:
    """:data:`METRICS` of a sampled loop, from its samples.

    Parameters
    ----------
    sampled : SampledDesign
        The sampled design.
    road : Profile or callable
        The road, or a :func:`road_table`.
    duration : float
        Length [s].
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
    """
    return _metrics(sampled.simulate(road, duration, **road_kwargs))



def slowest_rate_within(design, road, duration: float, tolerance: float = 0.05,
                        delay: int = 0, anti_alias_hz: float | None = None,
                        method: str = "zoh", reference: dict | None = None,
                        dt_min: float = 1e-4, rtol: float = 0.02, **road_kwargs) -> dict:
    """The longest sample time at which no figure is more than ``tolerance`` worse
    (larger) than the ideal's.

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    road : Profile or callable
        The road the figures are measured on (or a :func:`road_table`).
    duration : float
        Its length [s].
    tolerance : float
        How much larger (worse) than the ideal's each figure of :data:`METRICS` may be
        (0.05: 5 %); a figure better than the ideal's is within.
    delay : int
        Computation delay [samples].
    anti_alias_hz : float, optional
        Anti-aliasing cut-off [Hz].
    method : {"zoh", "tustin"}
        Controller discretisation.
    reference : dict, optional
        The ideal figures (default :func:`ideal_metrics` at 1 ms).
    dt_min : float
        Shortest sample time tried [s] (must be within the tolerance).
    rtol : float
        Relative width of the final bracket.
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        ``dt_s`` (the longest sample time found within), ``rate_hz`` (1/dt_s),
        ``unstable_dt_s`` and ``unstable_rate_hz`` (:func:`stability_limit`),
        ``figures`` at ``dt_s`` and ``reference``.
    """
    if not callable(road):
        road = road_table(road, duration, **road_kwargs)
    ref = reference or ideal_metrics(design, road, duration)

    def within(dt):
        sd = sampled_design(design, dt, delay, anti_alias_hz, method, check_stable=False)
        if not sd.is_stable():
            return False, None
        m = sampled_metrics(sd, road, duration)
        return _within_band(m, ref, tolerance), m

    limit = stability_limit(design, delay, anti_alias_hz, method)
    ok, figs = within(dt_min)
    if not ok:
        raise SampleTimeError(f"{design.name} is not within {tolerance:.0%} of its ideal "
                              f"figures even at dt = {dt_min:g} s")
    lo, hi = dt_min, min(limit, 1.0)
    ok_hi, _ = within(hi * (1 - 1e-6)) if np.isfinite(hi) else (False, None)
    if ok_hi:
        lo = hi * (1 - 1e-6)
    while hi / lo - 1 > rtol and not ok_hi:
        mid = np.sqrt(lo * hi)
        ok, m = within(mid)
        if ok:
            lo, figs = mid, m
        else:
            hi = mid
    _, figs = within(lo)
    return {"dt_s": float(lo), "rate_hz": 1.0 / lo, "unstable_dt_s": limit,
            "unstable_rate_hz": 1.0 / limit if np.isfinite(limit) else 0.0,
            "figures": figs, "reference": ref}


def rate_grid(per_decade: int = 12, fastest_hz: float = 1e4,
              slowest_hz: float = 1.0) -> np.ndarray:
    """The sample rates of :func:`slowest_rate_on_grid`: ``10**(j / per_decade)`` Hz
    from ``fastest_hz`` down to ``slowest_hz``, fastest first.

    Parameters
    ----------
    per_decade : int
        Rates per decade (3: 1, 2.15, 4.64, 10 ... Hz; 12: steps of 21 %).
    fastest_hz : float
        Fastest rate [Hz] (rounded to the grid).
    slowest_hz : float
        Slowest rate [Hz] (rounded to the grid).

    Returns
    -------
    ndarray
        Rates [Hz], descending.

    Raises
    ------
    SampleTimeError
        ``per_decade`` not a whole number >= 1, or the rates not finite with
        ``fastest_hz > slowest_hz > 0``.
    """
    if isinstance(per_decade, bool) or not isinstance(per_decade, (int, np.integer)) \
            or per_decade < 1:
        raise SampleTimeError(f"per_decade = {per_decade!r}: must be a whole number >= 1")
    if not (np.isfinite(fastest_hz) and np.isfinite(slowest_hz) and fastest_hz > slowest_hz > 0):
        raise SampleTimeError(f"rates {fastest_hz!r} .. {slowest_hz!r} Hz: need finite "
                              "fastest > slowest > 0")
    top = round(float(per_decade * np.log10(fastest_hz)))
    bottom = round(float(per_decade * np.log10(slowest_hz)))
    return 10.0 ** (np.arange(top, bottom - 1, -1) / per_decade)


def slowest_rate_on_grid(design, road, duration: float, tolerance: float = 0.05,
                         delay: int = 0, rates=None, anti_alias_hz: float | None = None,
                         method: str = "zoh", reference: dict | None = None,
                         **road_kwargs) -> dict:
    """The slowest rate of a grid down to which no figure is more than ``tolerance``
    worse (larger) than the ideal's: the rates are tried fastest first, and the search
    stops at the first one that is unstable or outside the band.

    Unlike :func:`slowest_rate_within` (a bisection) the answer is a point of a stated
    grid, and it is checked at every faster rate of the grid; the next slower rate is
    the one that left the band (or was unstable).

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    road : Profile or callable
        The road the figures are measured on (or a :func:`road_table`).
    duration : float
        Its length [s].
    tolerance : float
        How much larger (worse) than the ideal's each figure of :data:`METRICS` may be
        (0.05: 5 %); a figure better than the ideal's is within.
    delay : int
        Computation delay [samples].
    rates : array_like, optional
        The grid [Hz], fastest first (default :func:`rate_grid`, 12 per decade,
        10 kHz to 1 Hz).
    anti_alias_hz : float, optional
        Anti-aliasing cut-off [Hz].
    method : {"zoh", "tustin"}
        Controller discretisation.
    reference : dict, optional
        The ideal figures (default :func:`ideal_metrics` at 1 ms).
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        ``rate_hz`` and ``dt_s`` (the slowest rate within), ``figures`` there,
        ``next_rate_hz`` (the grid's next slower rate, ``nan`` at the grid's end) and
        ``next_outcome`` (``"outside"``, ``"unstable"`` or ``"end of grid"``),
        ``next_figures`` (None unless outside), ``reference``, ``rates`` (the grid),
        ``unstable_rate_hz`` (the fastest rate of the grid at which the loop is
        unstable, by eigenvalues only below the band; 0 when stable down to the grid's
        end).

    Raises
    ------
    SampleTimeError
        Not within the band even at the grid's fastest rate, or ``rates`` not a
        descending grid.
    """
    if not callable(road):
        road = road_table(road, duration, **road_kwargs)
    ref = reference or ideal_metrics(design, road, duration)
    grid = rate_grid() if rates is None else np.asarray(rates, dtype=float)
    if grid.size == 0 or np.any(np.diff(grid) >= 0):
        raise SampleTimeError("rates must be a non-empty grid in descending order [Hz]")
    last, figs = None, None
    for i, rate in enumerate(grid):
        sd = sampled_design(design, 1.0 / rate, delay, anti_alias_hz, method,
                            check_stable=False)
        outcome, m = "unstable", None
        if sd.is_stable():
            m = sampled_metrics(sd, road, duration)
            outcome = "within" if _within_band(m, ref, tolerance) else "outside"
        if outcome != "within":
            if last is None:
                raise SampleTimeError(
                    f"{design.name} with {delay} sample(s) of delay is {outcome} "
                    f"{tolerance:.0%} of its ideal figures even at {rate:.4g} Hz, the "
                    "fastest rate of the grid")
            unstable = float(rate) if outcome == "unstable" else 0.0
            for slower in grid[i + 1:] if outcome != "unstable" else ():
                if not _stable_at(design, 1.0 / slower, delay, anti_alias_hz, method):
                    unstable = float(slower)
                    break
            return {"rate_hz": float(grid[last]), "dt_s": 1.0 / float(grid[last]),
                    "figures": figs, "next_rate_hz": float(rate), "next_outcome": outcome,
                    "next_figures": m, "reference": ref, "rates": grid,
                    "unstable_rate_hz": unstable}
        last, figs = i, m
    return {"rate_hz": float(grid[-1]), "dt_s": 1.0 / float(grid[-1]), "figures": figs,
            "next_rate_hz": float("nan"), "next_outcome": "end of grid", "next_figures": None,
            "reference": ref, "rates": grid, "unstable_rate_hz": 0.0}


def _within_band(figures: dict, reference: dict, tolerance: float) -> bool:
    """No figure of :data:`METRICS` more than ``tolerance`` above (worse than) the ideal
    one: each is an RMS, larger being worse, and a sampled loop that does better than
    the ideal on a figure keeps it (figures whose ideal value is 0, e.g. no force, are
    not compared)."""
    return all(figures[k] <= (1.0 + tolerance) * reference[k]
               for k in METRICS if reference[k] > 0)


def _stable_at(design, dt, delay, anti_alias_hz, method) -> bool:
    return sampled_design(design, dt, delay, anti_alias_hz, method,
                          check_stable=False).is_stable()


def stability_limit(design, delay: int = 0, anti_alias_hz: float | None = None,
                    method: str = "zoh", dt_min: float = 1e-5, dt_max: float = 1.0,
                    rtol: float = 1e-3, per_decade: int = 24) -> float:
    """The sample time at which the sampled loop goes unstable [s] (bisection).

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    delay : int
        Computation delay [samples].
    anti_alias_hz : float, optional
        Anti-aliasing cut-off [Hz].
    method : {"zoh", "tustin"}
        Controller discretisation.
    dt_min, dt_max : float
        Search range [s]; ``dt_min`` must be stable.
    rtol : float
        Relative width of the final bracket.
    per_decade : int
        Points per decade of the scan that brackets the first unstable sample time
        (a band of instability narrower than one step, ~10 %, can be missed).

    Returns
    -------
    float
        The shortest unstable sample time found (``inf`` if stable up to ``dt_max``).

    Raises
    ------
    SampleTimeError
        Already unstable at ``dt_min``.
    """
    if not _stable_at(design, dt_min, delay, anti_alias_hz, method):
        raise SampleTimeError(f"{design.name} is unstable even at dt = {dt_min:g} s")
    # a log grid, not doubling: a loop can be unstable in a band of sample times only
    grid = np.geomspace(dt_min, dt_max, int(np.ceil(per_decade * np.log10(dt_max / dt_min))) + 1)
    lo = hi = None
    for a, b in itertools.pairwise(grid):
        if not _stable_at(design, b, delay, anti_alias_hz, method):
            lo, hi = a, b
            break
    if hi is None:
        return float("inf")
    while hi / lo - 1 > rtol:
        mid = np.sqrt(lo * hi)
        if _stable_at(design, mid, delay, anti_alias_hz, method):
            lo = mid
        else:
            hi = mid
    return float(hi)
