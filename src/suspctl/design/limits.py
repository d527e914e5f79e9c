"""One limit set for every design, and tuning a design family until it holds.

A comparison of controllers means something only when every design obeys the same
physical limits: the suspension stroke (peak |travel|), the tyre staying on the road
(peak dynamic tyre load below the static load: ratio < 1, else the wheel lifts off and
the linear tyre model no longer holds) and the actuator's peak force.

:class:`LimitSet` checks a closed loop against those limits on a scenario (a road at a
speed); :func:`tune_to_limits` scales one design family -- a function
``build(scale) -> closed loop`` whose aggressiveness grows with ``scale`` (gains, a
comfort weight, a design energy) -- and keeps the most comfortable design that meets
every limit, or reports that none does.  The search is a log-spaced grid over the
scale's bounds, refined by bisection next to the first infeasible grid point; the
returned design is one that was simulated and checked, never an interpolation.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..analysis.metrics import rms
from ..errors import unknown
from ..roads import road_inputs
from ..signals import base_of, corner_of
from ..sim import simulate, time_vector

__all__ = ["LimitSet", "LimitCheck", "TunedToLimits", "tune_to_limits", "simulate_scenario"]


def _loop_of(design):
    return getattr(design, "closed_loop", design)


_ROADS: dict = {}  # (scenario, road input names) -> (t, {input: samples}); a few entries


def simulate_scenario(design, scenario):
    """``scenario.run(closed loop)`` with the road samples computed once per scenario and
    set of road inputs (a tuning simulates the same road tens of times).

    Parameters
    ----------
    design : control.StateSpace or DesignResult
        A closed loop, or a result whose ``closed_loop`` is simulated.
    scenario : suspctl.specs.Scenario
        The road (profile, speed [m/s], duration [s], step [s], ...).

    Returns
    -------
    Response
    """
    loop = _loop_of(design)
    if scenario.nonlinear:
        raise ValueError(f"scenario {scenario.name!r} has travel limits (the nonlinear car); "
                         "check it with suspctl.nonlinear, not on the linear closed loop")
    names = tuple(n for n in loop.input_labels if n.startswith("road"))
    try:
        key = (scenario, names)
        hash(key)
    except TypeError:  # an unhashable road: no cache
        return scenario.run(loop)
    if key not in _ROADS:
        if len(_ROADS) >= 8:
            _ROADS.pop(next(iter(_ROADS)))
        t = time_vector(scenario.duration, scenario.dt)
        _ROADS[key] = (t, road_inputs(list(names), t, scenario.road, **scenario.road_kwargs()))
    t, u = _ROADS[key]
    return simulate(loop, u, t)


@dataclass(frozen=True)
class LimitCheck:
    """Peaks of one closed loop on one scenario against a :class:`LimitSet`.

    Attributes
    ----------
    peak_travel : float
        max |travel| over every corner [m].
    peak_tyre_load_ratio : float
        max |dynamic tyre force| / static load over every corner [-].
    peak_force : float
        max |actuator force| over every actuator [N] (0 for a passive car).
    rms_heave_acc : float
        RMS body acceleration [m/s²] (comfort), for ranking.
    within : bool
        Every limit holds (travel <= stroke, ratio < limit, force <= force limit).
    failing : tuple of str
        Names of the limits that fail (``"travel"``, ``"tyre_load_ratio"``, ``"force"``).
    worst : float
        Largest value/limit ratio over the three limits (< 1 or = 1 at the boundary
        when within).
    """

    peak_travel: float
    peak_tyre_load_ratio: float
    peak_force: float
    rms_heave_acc: float
    within: bool
    failing: tuple
    worst: float


@dataclass(frozen=True)
class LimitSet:
    """Stroke [m], actuator force [N] and tyre-load-ratio [-] limits.

    Attributes
    ----------
    stroke : float
        Allowed peak |travel| [m] (every corner).
    force : float
        Allowed peak |actuator force| [N] (every actuator).
    tyre_load_ratio : float
        Peak dynamic tyre load / static load must stay below this (1: lift-off).
    """

    stroke: float
    force: float
    tyre_load_ratio: float = 1.0

    def __post_init__(self):
        for name in ("stroke", "force", "tyre_load_ratio"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                    or not (np.isfinite(v) and v > 0):
                raise ValueError(f"LimitSet.{name} = {v!r}: must be finite and > 0")

    def check(self, design, scenario, static_loads: dict) -> LimitCheck:
        """Simulate ``design`` (closed loop or DesignResult) on ``scenario`` and check.

        Parameters
        ----------
        design : control.StateSpace or DesignResult
            A closed loop, or a result whose ``closed_loop`` is simulated.
        scenario : suspctl.specs.Scenario
            The road it is checked on.
        static_loads : dict
            Static tyre load per corner suffix [N] (``""`` for the quarter car).

        Returns
        -------
        LimitCheck
        """
        return self.check_response(simulate_scenario(design, scenario), static_loads)

    def check_response(self, res, static_loads: dict) -> LimitCheck:
        """Check an already simulated response (see :meth:`check`).

        Parameters
        ----------
        res : Response
            A closed-loop response with ``travel*``, ``tyre_force*`` (and ``force*``)
            outputs.
        static_loads : dict
            Static tyre load per corner suffix [N].

        Returns
        -------
        LimitCheck
        """
        names = res.output_names
        travel = [n for n in names if base_of(n) == "travel"]
        tyre = [n for n in names if base_of(n) == "tyre_force"]
        force = [n for n in names if base_of(n) == "force"]
        if not travel or not tyre:
            raise ValueError(f"the response has no travel or tyre_force outputs ({names}); "
                             "simulate a plant form that outputs them")
        ratios = []
        for n in tyre:
            corner = corner_of(n)
            if corner not in static_loads:
                raise unknown("corner of the static wheel loads (pass "
                              "suspctl.plants.static_tyre_loads(params))", corner, sorted(static_loads))
            ratios.append(float(np.abs(res[n]).max()) / float(static_loads[corner]))
        pt = max(float(np.abs(res[n]).max()) for n in travel)
        pr = max(ratios)
        pf = max((float(np.abs(res[n]).max()) for n in force), default=0.0)
        failing = tuple(k for k, bad in (("travel", pt > self.stroke),
                                         ("tyre_load_ratio", pr >= self.tyre_load_ratio),
                                         ("force", pf > self.force)) if bad)
        worst = max(pt / self.stroke, pr / self.tyre_load_ratio, pf / self.force)
        return LimitCheck(pt, pr, pf, rms(res.t, res["heave_acc"]), not failing, failing,
                          worst)


@dataclass(frozen=True)
class TunedToLimits:
    """Outcome of :func:`tune_to_limits`: the chosen member of a design family.

    ``controller``, ``closed_loop`` and ``close(plant)`` are those of :attr:`design`.

    Attributes
    ----------
    scale : float
        The chosen scale (the most comfortable feasible one; if none is feasible, the
        one closest to feasibility).
    design : Design
        ``build(scale)`` (a design result: ``controller``, ``closed_loop``,
        ``close``).
    check : LimitCheck
        Its peaks and whether every limit holds.
    within : bool
        ``check.within``.
    on_bound : bool
        The scale is within 1 % of a search bound: the limits did not decide it.
    history : list of (scale, LimitCheck or None)
        Every scale evaluated, in order (None where ``build`` raised one of the
        ``no_design`` errors).
    stopped_by : str
        What ended the search: ``"limit"`` (the nearest member tried beside the
        chosen one, the more aggressive side first, breaks :attr:`binding`: the
        limits decided it), ``"interior optimum"`` (the members
        on both sides are feasible and less comfortable: comfort itself has a
        minimum inside the limits), ``"upper bound"`` / ``"lower bound"`` (the best
        feasible member is at the end of the search range: the family's reach),
        ``"no feasible member"``.
    binding : tuple of str
        The limits broken by that nearest member when
        ``stopped_by == "limit"`` (``"travel"``, ``"tyre_load_ratio"``,
        ``"force"``, ``"no design"``); empty otherwise.
    timings : dict
        ``{"wall_s": seconds of the whole tuning}``.
    """

    scale: float
    design: object
    check: LimitCheck
    within: bool
    on_bound: bool
    history: list = field(default_factory=list)
    stopped_by: str = ""
    binding: tuple = ()
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def reason(self) -> str:
        """What stopped the search, in words (as a report prints it), e.g.
        ``"a limit binds: tyre load"`` or ``"interior comfort optimum (more gain is less
        comfortable before any limit binds)"``."""
        limits = ", ".join(_LIMIT_WORDS.get(b, b) for b in self.binding)
        return _STOP_WORDS.get(self.stopped_by, self.stopped_by).format(limits)

    @property
    def controller(self):
        """The chosen design's controller."""
        return self.design.controller

    @property
    def closed_loop(self):
        """The chosen design's closed loop."""
        return self.design.closed_loop

    def close(self, plant):
        """The chosen design's controller closed on another plant (same signals).

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            The other plant (e.g. a perturbed car).

        Returns
        -------
        control.StateSpace
        """
        return self.design.close(plant)


def tune_to_limits(build: Callable[[float], object], limits: LimitSet, scenario,
                   static_loads: dict, bounds: tuple = (1e-2, 1e2), grid: int = 9,
                   refine: int = 6, no_design: tuple = ()) -> TunedToLimits:
    """Scale a design family until ``limits`` hold on ``scenario``; keep the most
    comfortable (lowest RMS body acceleration) design that meets them.

    Parameters
    ----------
    build : callable
        ``build(scale)`` returns a design result (``controller``, ``closed_loop``,
        ``close``; e.g. a :class:`DesignResult`) for a scale > 0; larger scales should
        mean a more aggressive design.
    limits : LimitSet
        The limits every design must meet.
    scenario : suspctl.specs.Scenario
        The road the designs are compared on.
    static_loads : dict
        Static tyre load per corner [N].
    bounds : (float, float)
        Search range of the scale (log-spaced grid).
    grid : int
        Grid points (>= 2).
    refine : int
        Bisection steps between the best feasible grid point and its infeasible
        neighbour; then as many steps narrowing the bracket of its evaluated
        neighbours around the best member (an interior comfort optimum, also one just
        beside a limit).
    no_design : tuple of exception types
        Errors of ``build`` that mean "no design at this scale" (e.g.
        :class:`~suspctl.errors.InfeasibleDesignError`); such scales count as
        infeasible.  Any other error propagates.

    Returns
    -------
    TunedToLimits
        ``within=False`` when no scale in the range meets the limits: such a design
        must be shown as outside the limits and not ranked.

    Raises
    ------
    TypeError
        ``build`` returned something that is not a design result (a bare closed loop:
        return the result itself, whose ``close`` re-closes the controller).
    """
    start = time.perf_counter()
    lo, hi = (float(b) for b in bounds)
    if not (0 < lo < hi and np.isfinite(hi)):
        raise ValueError(f"bounds = {bounds!r}: need 0 < low < high")
    if grid < 2:
        raise ValueError(f"grid = {grid!r}: need at least 2 points")
    history: list = []
    designs: dict = {}

    def evaluate(scale: float) -> LimitCheck:
        try:
            d = build(scale)
        except no_design:
            history.append((scale, None))
            return _NO_DESIGN
        if not all(hasattr(d, a) for a in ("controller", "closed_loop", "close")):
            raise TypeError(f"build({scale:g}) returned a {type(d).__name__}; it must return "
                            "a design result (controller, closed_loop, close), e.g. "
                            "skyhook_design(...) rather than its .closed_loop")
        c = limits.check(d, scenario, static_loads)
        designs[scale] = d
        history.append((scale, c))
        return c

    scales = list(np.geomspace(lo, hi, grid))
    checks = [evaluate(s) for s in scales]
    feasible = [i for i, c in enumerate(checks) if c.within]
    if not feasible:
        if all(c is _NO_DESIGN for c in checks):
            raise ValueError(f"no design at any scale in {bounds} (build raised "
                             f"{[e.__name__ for e in no_design]} at every one)")
        i = int(np.argmin([c.worst for c in checks]))
        s = scales[i]
        return TunedToLimits(s, designs[s], checks[i], False, _near_bound(s, lo, hi), history,
                             "no feasible member", (), {"wall_s": time.perf_counter() - start})
    i = min(feasible, key=lambda k: checks[k].rms_heave_acc)
    best_s, best_c = scales[i], checks[i]
    for j in (i - 1, i + 1):  # refine towards an infeasible neighbour
        if 0 <= j < len(scales) and not checks[j].within:
            a, b = best_s, scales[j]
            for _ in range(refine):
                m = float(np.sqrt(a * b))
                c = evaluate(m)
                if c.within:
                    if c.rms_heave_acc < best_c.rms_heave_acc:
                        best_s, best_c = m, c
                    a = m
                else:
                    b = m
    near = _near_bound(best_s, lo, hi)
    # comfort may have its own minimum on either side of the best member, also beside an
    # infeasible neighbour (the optimum below a limit just above): narrow it down between
    # its evaluated neighbours; then the limits decided it when the chosen member's
    # nearest evaluated neighbour is infeasible (the more aggressive side first)
    if not near:
        best_s, best_c = _narrow_interior(evaluate, history, best_s, best_c, refine)
        near = _near_bound(best_s, lo, hi)
    against = _limits_against(history, best_s)
    if against:
        stopped, binding = "limit", tuple(against)
    elif near:
        stopped, binding = ("upper bound" if best_s >= hi / 1.01 else "lower bound"), ()
    else:
        stopped, binding = "interior optimum", ()
    return TunedToLimits(best_s, designs[best_s], best_c, True, near, history, stopped,
                         binding, {"wall_s": time.perf_counter() - start})


def _narrow_interior(evaluate, history, best_s, best_c, steps):
    """An interior comfort optimum located between its evaluated neighbours.

    The bracket is the nearest evaluated scale on each side of ``best_s`` (both less
    comfortable or infeasible); each step tries the geometric midpoint of the wider of
    its two halves (in log scale) and keeps the part that holds the best feasible member
    (one evaluation per step), so the optimum is found to the bracket's final width, not
    the grid's.  Beside a limit, the infeasible side is already bisected narrow, so the
    steps go to the feasible side first."""
    below = [s for s, _ in history if s < best_s]
    above = [s for s, _ in history if s > best_s]
    if not below or not above:
        return best_s, best_c
    a, b = max(below), min(above)
    for _ in range(steps):
        wide_up = np.log(b / best_s) >= np.log(best_s / a)
        m = float(np.sqrt(best_s * b) if wide_up else np.sqrt(a * best_s))
        c = evaluate(m)
        if c.within and c.rms_heave_acc < best_c.rms_heave_acc:
            if wide_up:
                a = best_s
            else:
                b = best_s
            best_s, best_c = m, c
        elif wide_up:
            b = m
        else:
            a = m
    return best_s, best_c


def _limits_against(history, best_s) -> tuple:
    """The limits failed by the nearest evaluated member on either side of ``best_s``
    (the more aggressive side first); empty when both are feasible or absent."""
    for side in (1, -1):
        others = [(s, c) for s, c in history if side * (s - best_s) > 0]
        if others:
            _, c = min(others, key=lambda sc: abs(sc[0] - best_s))
            c = _NO_DESIGN if c is None else c
            if not c.within:
                return tuple(c.failing)
    return ()


_STOP_WORDS = {"limit": "a limit binds: {}",
               "interior optimum": "interior comfort optimum (more gain is less "
                                   "comfortable before any limit binds)",
               "upper bound": "the family's reach (best at the top of its range)",
               "lower bound": "the family's reach (best at the bottom of its range)",
               "no feasible member": "no member inside the limits"}
_LIMIT_WORDS = {"travel": "travel", "tyre_load_ratio": "tyre load", "force": "force",
                "no design": "no design beyond"}

# internal stand-in for a scale without a design: never feasible, never the closest
_NO_DESIGN = LimitCheck(float("inf"), float("inf"), float("inf"), float("inf"), False,
                        ("no design",), float("inf"))


def _near_bound(s: float, lo: float, hi: float) -> bool:
    return bool(s <= lo * 1.01 or s >= hi / 1.01)
