"""Declarative closed-loop specifications, evaluated on any closed loop.

A spec names what is measured, on which test (:class:`Scenario`: a road, a duration,
a speed), and the limit.  :func:`evaluate_specs` returns one :class:`SpecRow`
``(id, description, value, limit, passed)`` per spec -- the same rows a report prints
and a test asserts with :func:`assert_specs`, whose failure message lists every
failing row.  Scenarios are simulated once per closed loop and shared by the specs
that use them.

>>> from suspctl import plants, presets, roads
>>> from suspctl.specs import PeakTravel, Scenario, Stable, evaluate_specs
>>> car = plants.plant(presets.get("study002").params)
>>> bump = Scenario("bump", roads.HalfSineBump(0.05, 1.0), duration=3.0, speed=10.0)
>>> rows = evaluate_specs(car, [Stable(), PeakTravel(0.08, bump)])
>>> [(r.id, r.passed) for r in rows]
[('stable', True), ('peak.travel', True)]
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass, field

import control
import numpy as np

from .analysis.frequency import loop_margins
from .analysis.metrics import DEFAULT_TAIL_FRACTION, peak, rms, step_metrics
from .closedloop import is_stable
from .errors import unknown
from .plants.silent import silent_modes
from .scenario import Scenario
from .signals import base_of, check_signal, corner_of
from .signals import unit as signal_unit
from .sim import Response

__all__ = [
    "Scenario",
    "SpecRow",
    "Spec",
    "Stable",
    "Overshoot",
    "SettlingTime",
    "OutputLimit",
    "RmsLimit",
    "PeakLimit",
    "WorstPeak",
    "PeakTravel",
    "TyreLoadRatio",
    "ForceLimit",
    "GainMargin",
    "PhaseMargin",
    "ComfortLimit",
    "SpecResults",
    "evaluate_specs",
    "planned_ids",
    "assert_specs",
    "format_rows",
]


@dataclass(frozen=True)
class SpecRow:
    """Outcome of one spec: ``passed`` is ``value <relation> limit``.

    Attributes
    ----------
    id, description : str
    value, limit : float
        In ``unit``.
    passed : bool
    unit : str
        Unit of ``value`` and ``limit`` (``"-"`` for ratios).
    relation : str
        How ``value`` must compare with ``limit``: ``"<="``, ``"<"`` or ``">="``.
    design : str
        The design the row measures (the ``prefix`` of :func:`evaluate_specs`; ``""``
        without one): reports group rows by it, for a verdict per design and the
        passive car's baseline value.
    """

    id: str
    description: str
    value: float
    limit: float
    passed: bool
    unit: str = ""
    relation: str = "<="
    design: str = ""

    def as_dict(self) -> dict:
        """The row as a plain dict (results.json keeps all but ``design``)."""
        return {"id": self.id, "description": self.description, "value": self.value,
                "limit": self.limit, "passed": self.passed, "unit": self.unit,
                "relation": self.relation, "design": self.design}

    def requirement(self) -> str:
        """The requirement in words and units, e.g. ``"<= 0.08 m"``."""
        unit = "" if self.unit in ("", "-") else f" {self.unit}"
        return f"{self.relation} {self.limit:.5g}{unit}"

    def _repr_html_(self) -> str:
        from .display import spec_rows_html

        return spec_rows_html([self])

    def __str__(self) -> str:
        unit = "" if self.unit in ("", "-") else f" {self.unit}"
        return (f"{'pass' if self.passed else 'FAIL'} {self.id}: {self.value:.5g}{unit} "
                f"(required {self.requirement()}) -- {self.description}")


class _Context:
    def __init__(self, target):
        from .design.result import DesignResult

        self.design = target if isinstance(target, DesignResult) else None
        self.system = target.closed_loop if self.design is not None else target
        if not isinstance(self.system, control.StateSpace):
            raise TypeError("specs evaluate a DesignResult or a closed-loop StateSpace, "
                            f"got {type(target).__name__}")
        self._runs: dict[int, Response] = {}
        self._dcgain = None

    def run(self, scenario: Scenario) -> Response:
        key = id(scenario)
        if key not in self._runs:
            self._runs[key] = scenario.run(self.system)
        return self._runs[key]

    def signal(self, scenario, name):
        res = self.run(scenario)
        if name not in res:
            raise unknown("output", name, res.output_names)
        return res.t, res[name]

    def stable(self) -> bool:
        return is_stable(self.system)

    def step_final(self, scenario: Scenario, name: str, t_step: float) -> float:
        """Final value of output ``name`` after the scenario's road has come to rest:
        the stable loop's DC gain times the inputs' final values (from the model,
        never the window's last sample of the output)."""
        res = self.run(scenario)
        if name not in self.system.output_labels:
            raise unknown("output", name, self.system.output_labels)
        if self._dcgain is None:  # outputs x inputs (the loop is known to be stable)
            self._dcgain = np.asarray(control.dcgain(self.system), dtype=float).reshape(
                self.system.noutputs, self.system.ninputs)
        u = res.inputs
        tail = res.t >= t_step + (1 - DEFAULT_TAIL_FRACTION) * (res.t[-1] - t_step) - 1e-12
        scale = max(float(np.abs(u).max()), 1e-300)
        if np.abs(u[:, tail] - u[:, -1:]).max() > 1e-9 * scale:
            raise ValueError(
                f"scenario {scenario.name!r}: the road is still changing over the last "
                f"{100 * DEFAULT_TAIL_FRACTION:g} % of the window, so there is no final value "
                "for overshoot or settling; use a step-like road (roads.Step) or a longer "
                "duration")
        return float(self._dcgain[self.system.output_labels.index(name)] @ u[:, -1])


@dataclass(frozen=True)
class Spec:
    """Base class; subclasses implement :meth:`evaluate` (and :meth:`default_id`).

    Every spec takes a keyword ``id``: the row's id.  Without it the row gets the
    spec's default id (``"peak.force"``, ``"rms.heave_acc"`` ...); when one list holds
    the same kind of spec more than once (a :class:`ForceLimit` on a bump and on a
    rough road), :func:`evaluate_specs` appends each one's scenario name
    (``"peak.force.bump"``, ``"peak.force.rough"``), and ids that would still clash
    are refused before anything is simulated.

    Attributes
    ----------
    id : str, optional
        The row's id (keyword only); default :meth:`default_id`.
    """

    id: str | None = field(default=None, kw_only=True)

    def default_id(self) -> str | None:
        """The row id when the spec is given no ``id`` (None: the id its
        :meth:`evaluate` gives, for a user's own spec class).

        Returns
        -------
        str or None
        """
        return None

    def evaluate(self, ctx: _Context) -> SpecRow:  # pragma: no cover - abstract
        """Measure the spec on one closed loop and compare it with its limit.

        Called by :func:`evaluate_specs` (use that, not this, from a script or a
        test).  ``ctx`` holds the target: ``ctx.system`` (the closed-loop
        StateSpace), ``ctx.design`` (the DesignResult, or None when only a closed
        loop was given) and ``ctx.signal(scenario, output)`` -> ``(t, y)``, which
        simulates each scenario once per closed loop and shares the run between
        specs.  Returns one :class:`SpecRow` whose ``value`` and ``limit`` are in
        ``unit`` and whose ``passed`` is ``value <relation> limit``.  A subclass
        writes its own ``evaluate`` the same way.

        Parameters
        ----------
        ctx : _Context
            The closed loop under test and its shared simulations.

        Returns
        -------
        SpecRow
        """
        raise NotImplementedError


@dataclass(frozen=True)
class Stable(Spec):
    """All closed-loop poles have real part < -``margin`` [1/s]; value: max real part.

    Attributes
    ----------
    margin : float
        Required stability margin [1/s] (0: asymptotically stable).
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    margin: float = 0.0

    def default_id(self):
        return "stable"

    def evaluate(self, ctx):
        A = np.asarray(ctx.system.A)
        # the velocity-form full car's road-warp integrator is marginal by structure
        # (suspctl.plants.silent): the verdict is on the rest of the loop
        lam = silent_modes(ctx.system).eigenvalues(A) if A.size else np.zeros(0)
        worst = float(lam.real.max()) if lam.size else -np.inf
        limit = -self.margin if self.margin else 0.0
        return SpecRow("stable", "closed loop asymptotically stable (max Re(pole))",
                       worst, limit, worst < limit, "1/s", "<")


def _step_of(ctx, scenario, output, threshold, t_step, tail):
    """Step metrics of ``output`` in a step scenario, final value from the model;
    None if the loop is unstable (no final value)."""
    if not ctx.stable():
        return None
    t, y = ctx.signal(scenario, output)
    final = ctx.step_final(scenario, output, t_step)
    return step_metrics(t, y, final_value=final, settling_threshold=threshold, t_step=t_step,
                        tail=tail)


@dataclass(frozen=True)
class Overshoot(Spec):
    """Classical overshoot [%] of ``output`` in a step scenario <= ``limit``; the final
    value is the loop's DC gain times the road's final height (fails if unstable).

    Attributes
    ----------
    output : str
        Output name.
    limit : float
        Largest allowed overshoot [%].
    scenario : Scenario
        The test drive (simulated once per closed loop).
    t_step : float
        Time of the step [s].
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    output: str
    limit: float
    scenario: Scenario
    t_step: float = 0.0

    def __post_init__(self):
        check_signal(self.output, "output of Overshoot")

    def default_id(self):
        return f"overshoot.{self.output}"

    def evaluate(self, ctx):
        m = _step_of(ctx, self.scenario, self.output, 0.02, self.t_step, None)
        what = f"overshoot of {self.output} on {self.scenario.name}"
        if m is None:
            return SpecRow(f"overshoot.{self.output}", what + ": closed loop unstable",
                           float("inf"), self.limit, False, "%")
        value = m.overshoot_pct
        if not np.isfinite(value):
            what += ": still above its final value at the window's end (peak not reached)"
        else:
            what += " (final value from the DC gain)"
        return SpecRow(f"overshoot.{self.output}", what, value, self.limit,
                       bool(value <= self.limit), "%")


@dataclass(frozen=True)
class SettlingTime(Spec):
    """Settling time [s] (band ``threshold`` of the final value) of ``output`` <
    ``limit``, by :func:`suspctl.analysis.metrics.settling`: the final value is the
    loop's DC gain times the road's final height, and a response that has not stayed
    in the band for ``tail`` seconds (default: the last 10 % of the window after the
    step) before the scenario ends fails as "not settled within T".

    Attributes
    ----------
    output : str
        Output name.
    limit : float
        Largest allowed settling time [s].
    scenario : Scenario
        The test drive (simulated once per closed loop).
    threshold : float
        Half-width of the settling band, as a fraction of the final value.
    t_step : float
        Time of the step [s].
    tail : float, optional
        How long the response must stay in the band before the end [s].
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    output: str
    limit: float
    scenario: Scenario
    threshold: float = 0.02
    t_step: float = 0.0
    tail: float | None = None

    def __post_init__(self):
        check_signal(self.output, "output of SettlingTime")

    def default_id(self):
        return f"settling.{self.output}"

    def evaluate(self, ctx):
        m = _step_of(ctx, self.scenario, self.output, self.threshold, self.t_step, self.tail)
        what = (f"{100 * self.threshold:g} % settling time of {self.output} on "
                f"{self.scenario.name}")
        if m is None:
            return SpecRow(f"settling.{self.output}", what + ": closed loop unstable",
                           float("inf"), self.limit, False, "s", "<")
        if not m.settled:
            what += (f": not settled within {m.horizon:.4g} s (it must stay inside the band "
                     f"for the last {m.tail:.3g} s)")
        else:
            what += " (final value from the DC gain)"
        value = m.settling_time
        return SpecRow(f"settling.{self.output}", what, value, self.limit,
                       bool(m.settled and value < self.limit), "s", "<")


@dataclass(frozen=True)
class OutputLimit(Spec):
    """A metric of ``output`` over ``window`` of a scenario <= ``limit`` (output unit,
    SI; an angle's row is shown in degrees): the shape of :class:`RmsLimit` and
    :class:`PeakLimit`.

    Attributes
    ----------
    output : str
        Output name.
    limit : float
        Largest allowed value, in the output's SI unit.
    scenario : Scenario
        The test drive (simulated once per closed loop).
    window : tuple of float, optional
        ``(t_start, t_end)`` [s]; default the whole run.
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    output: str
    limit: float
    scenario: Scenario
    window: tuple | None = None
    kind = ""  # row id prefix, set by each subclass
    label = ""  # the metric in words, "{}" standing for the output; set by each subclass

    def __post_init__(self):
        check_signal(self.output, f"output of {type(self).__name__}")

    def default_id(self):
        return f"{self.kind}.{self.output}"

    def measure(self, t, y) -> float:  # pragma: no cover - abstract
        """The metric of samples ``y`` at times ``t`` over the window.

        Parameters
        ----------
        t : ndarray
            Sample times [s].
        y : ndarray
            The output's samples (SI unit).
        """
        raise NotImplementedError

    def describe(self) -> str:
        """What the row measures, in words (``label`` with the output's name)."""
        return self.label.format(self.output)

    def evaluate(self, ctx):
        t, y = ctx.signal(self.scenario, self.output)
        value = self.measure(t, y)
        return _in_degrees(SpecRow(f"{self.kind}.{self.output}",
                                   f"{self.describe()} on {self.scenario.name}",
                                   value, self.limit, value <= self.limit, _unit(self.output)))


@dataclass(frozen=True)
class RmsLimit(OutputLimit):
    """RMS of ``output`` over ``window`` of a scenario <= ``limit``.

    Attributes
    ----------
    output, limit, scenario, window
        As :class:`OutputLimit`: the output, its largest allowed RMS (SI unit), the
        test drive and the time window [s].
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    kind, label = "rms", "RMS {}"

    def measure(self, t, y) -> float:
        return rms(t, y, self.window)


@dataclass(frozen=True)
class PeakLimit(OutputLimit):
    """``max |output|`` in a scenario <= ``limit``.

    Attributes
    ----------
    output, limit, scenario, window
        As :class:`OutputLimit`, ``limit`` being the largest allowed peak (SI unit).
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    kind, label = "peak", "peak |{}|"

    def measure(self, t, y) -> float:
        return peak(t, y, self.window)[0]


_DEGREES = {"rad": "deg", "rad/s": "deg/s", "rad/s²": "deg/s²"}


def _in_degrees(row: SpecRow) -> SpecRow:
    """An angle row shown in degrees (value and limit scaled alike; the limit is
    given in SI): spec tables hold angles in one unit, the unit of the plots and of
    the phase margin."""
    if row.unit not in _DEGREES:
        return row
    k = float(np.degrees(1.0))
    return dataclasses.replace(row, value=k * row.value, limit=k * row.limit,
                               unit=_DEGREES[row.unit])


def _unit(output: str) -> str:
    u = signal_unit(output)
    return "" if u == "?" else u


@dataclass(frozen=True)
class ComfortLimit(Spec):
    """ISO 2631-1 frequency-weighted RMS acceleration of ``output`` <= ``limit``
    [m/s²] (``kind="Wk"`` vertical, ``"Wd"`` horizontal; see
    :func:`suspctl.analysis.weighted_rms`).  ISO 2631-1 annex C reads a weighted RMS
    below 0.315 m/s² as "not uncomfortable" and 0.315-0.63 m/s² as "a little
    uncomfortable".

    Attributes
    ----------
    limit : float
        Largest allowed weighted RMS [m/s²].
    scenario : Scenario
        The test drive (simulated once per closed loop).
    output : str
        Acceleration output [m/s²].
    kind : {"Wk", "Wd"}
        ISO 2631-1 frequency weighting.
    window : tuple of float, optional
        ``(t_start, t_end)`` [s]; default the whole run.
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    limit: float
    scenario: Scenario
    output: str = "heave_acc"
    kind: str = "Wk"
    window: tuple | None = None

    def __post_init__(self):
        check_signal(self.output, "output of ComfortLimit")

    def default_id(self):
        return f"comfort_{self.kind}.{self.output}"

    def evaluate(self, ctx):
        from .analysis.comfort import weighted_rms

        t, y = ctx.signal(self.scenario, self.output)
        value = weighted_rms(t, y, self.kind, self.window)
        return SpecRow(f"comfort_{self.kind}.{self.output}",
                       f"ISO 2631 {self.kind}-weighted RMS {self.output} on "
                       f"{self.scenario.name}", value, self.limit, value <= self.limit,
                       "m/s²")


def _all_outputs(ctx, scenario, prefix):
    res = ctx.run(scenario)
    names = [n for n in res.output_names if base_of(n) == prefix]
    if not names:
        raise ValueError(f"the closed loop has no {prefix!r} outputs ({res.output_names})")
    return res, names


def _worst_peak(ctx, scenario, prefix: str) -> float:
    """max |signal| over every output of a kind (every corner or actuator)."""
    res, names = _all_outputs(ctx, scenario, prefix)
    return max(float(np.abs(res[n]).max()) for n in names)


@dataclass(frozen=True)
class WorstPeak(Spec):
    """Peak |signal| over every output of one kind (every corner, every actuator) <=
    ``limit``; subclasses name the kind.

    Attributes
    ----------
    limit : float
        Largest allowed peak, in the signal's SI unit.
    scenario : Scenario
        The test drive.
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    limit: float
    scenario: Scenario
    signal = ""  # signal kind (base name), set by each subclass
    what = ""  # how the row describes it

    def default_id(self):
        return f"peak.{self.signal}"

    def evaluate(self, ctx):
        """The worst peak of every ``signal`` output against the limit.

        Parameters
        ----------
        ctx : _Context
            See :meth:`Spec.evaluate`.
        """
        value = _worst_peak(ctx, self.scenario, self.signal)
        return SpecRow(f"peak.{self.signal}", f"peak {self.what} on {self.scenario.name}",
                       value, self.limit, value <= self.limit, signal_unit(self.signal))


@dataclass(frozen=True)
class PeakTravel(WorstPeak):
    """Peak |suspension travel| of every corner <= ``limit`` [m] (stroke limit).

    Attributes
    ----------
    limit, scenario
        The stroke limit [m] and the test drive.
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    signal = "travel"
    what = "|travel| (all corners)"

@dataclass(frozen=True)
class TyreLoadRatio(Spec):
    """Peak dynamic tyre load / static load of every corner < ``limit`` (1: the wheel
    would lift off).  ``static_loads`` maps corner suffixes ("" for the quarter car)
    to static tyre loads [N] (the car's equilibrium,
    :func:`suspctl.plants.static_tyre_loads`).

    Attributes
    ----------
    static_loads : dict
        ``{corner: static tyre load [N]}``.
    scenario : Scenario
        The test drive (simulated once per closed loop).
    limit : float
        Largest allowed ratio (dimensionless).
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    static_loads: dict
    scenario: Scenario
    limit: float = 1.0

    def default_id(self):
        return "tyre_load_ratio"

    def evaluate(self, ctx):
        res, names = _all_outputs(ctx, self.scenario, "tyre_force")
        ratios = []
        for n in names:
            corner = corner_of(n)
            if corner not in self.static_loads:
                raise unknown("corner (static load)", corner, self.static_loads)
            ratios.append(float(np.abs(res[n]).max()) / float(self.static_loads[corner]))
        value = max(ratios)
        return SpecRow("tyre_load_ratio", f"peak dynamic/static tyre load on {self.scenario.name}",
                       value, self.limit, value < self.limit, "-", "<")


@dataclass(frozen=True)
class ForceLimit(WorstPeak):
    """Peak |actuator force| of every actuator <= ``limit`` [N].

    Attributes
    ----------
    limit, scenario
        The largest allowed force [N] and the test drive.
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    signal = "force"
    what = "|actuator force|"


def _check_actuator(actuator, owner: str) -> None:
    """Refuse, when the spec is built, an actuator that is no ``force`` input."""
    check_signal(actuator, f"actuator of {owner}")
    if base_of(actuator) != "force":
        raise unknown(f"actuator of {owner} (an actuator input is force or force_<corner>)",
                      actuator, ["force", "force_front", "force_rear", "force_left",
                                 "force_right", "force_fl", "force_fr", "force_rl",
                                 "force_rr"])


def _margin(ctx, actuator: str, key: str) -> float:
    """Margin ``key`` of :func:`loop_margins` for the loop broken at ``actuator``."""
    if ctx.design is None:
        raise ValueError("margins need the DesignResult (plant and controller), not "
                         "just the closed loop")
    return loop_margins(ctx.design.loop(actuator))[key]


@dataclass(frozen=True)
class GainMargin(Spec):
    """Gain margin [dB] of the loop broken at ``actuator`` >= ``limit`` (needs a
    DesignResult).

    Attributes
    ----------
    actuator : str
        Actuator input where the loop is broken, e.g. ``"force_fl"``.
    limit : float
        Smallest allowed gain margin [dB].
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    actuator: str
    limit: float

    def __post_init__(self):
        _check_actuator(self.actuator, "GainMargin")

    def default_id(self):
        return f"gain_margin.{self.actuator}"

    def evaluate(self, ctx):
        value = _margin(ctx, self.actuator, "gain_margin_db")
        return SpecRow(f"gain_margin.{self.actuator}", f"gain margin at {self.actuator}",
                       value, self.limit, value >= self.limit, "dB", ">=")


@dataclass(frozen=True)
class PhaseMargin(Spec):
    """Phase margin [deg] of the loop broken at ``actuator`` >= ``limit``.

    Attributes
    ----------
    actuator, limit
        Actuator input where the loop is broken (as for :class:`GainMargin`) and the
        smallest allowed phase margin [deg].
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    actuator: str
    limit: float

    def __post_init__(self):
        _check_actuator(self.actuator, "PhaseMargin")

    def default_id(self):
        return f"phase_margin.{self.actuator}"

    def evaluate(self, ctx):
        value = _margin(ctx, self.actuator, "phase_margin_deg")
        if not np.isfinite(value):
            value = float("inf")  # the loop gain never crosses 1: no phase limit
        return SpecRow(f"phase_margin.{self.actuator}", f"phase margin at {self.actuator}",
                       value, self.limit, value >= self.limit, "deg", ">=")


class SpecResults(list):
    """The :class:`SpecRow` list :func:`evaluate_specs` returns, shown as a table
    (pass/fail, value, requirement with its unit) in the console and in Jupyter.

    Parameters
    ----------
    iterable : iterable of SpecRow
        The rows.
    """

    def __repr__(self) -> str:
        from .display import spec_rows_repr

        return spec_rows_repr(self)

    def _repr_html_(self) -> str:
        from .display import spec_rows_html

        return spec_rows_html(self)

    @property
    def passed(self) -> bool:
        """True if every spec passed."""
        return all(r.passed for r in self)

    def to_dataframe(self):
        """The rows as a pandas DataFrame (one column per :class:`SpecRow` field)."""
        from .display import require_pandas

        return require_pandas().DataFrame([r.as_dict() for r in self])


def evaluate_specs(target, specs, prefix: str | None = None) -> list[SpecRow]:
    """Evaluate specs on a DesignResult or a closed-loop StateSpace.

    ``prefix`` (e.g. ``"lqr.full"``) is prepended to every row's id and description,
    so one report can hold the same specs for several designs.

    Parameters
    ----------
    target : DesignResult or control.StateSpace
        The design (margins need it) or a closed loop.
    specs : list of Spec
        What to measure.
    prefix : str, optional
        Prepended to every row's id and description.

    Returns
    -------
    SpecResults
    """
    specs = list(specs)
    ids = planned_ids(specs)
    ctx = _Context(target)
    rows = []
    for spec, planned in zip(specs, ids):
        row = spec.evaluate(ctx)
        rows.append(row if planned is None else dataclasses.replace(row, id=planned))
    _refuse_duplicates([r.id for r in rows], specs)
    if prefix:
        rows = [dataclasses.replace(r, id=f"{prefix}.{r.id}",
                                    description=f"{prefix}: {r.description}", design=prefix)
                for r in rows]
    return SpecResults(rows)


def planned_ids(specs) -> list[str | None]:
    """The row id each spec will get (see :class:`Spec`), checked before anything is
    simulated: an explicit ``id``, else the default id, with ``.<scenario name>``
    appended where the list holds that default more than once.

    Parameters
    ----------
    specs : list of Spec
        The specs of one :func:`evaluate_specs` call.

    Returns
    -------
    list of str or None
        None for a spec whose id only its :meth:`Spec.evaluate` knows.

    Raises
    ------
    ValueError
        Two specs that would give the same id, naming them and the fix (``id=``).
    """
    specs = list(specs)
    for s in specs:
        if not isinstance(s, Spec):
            raise TypeError(f"specs must be suspctl.specs.Spec instances, got "
                            f"{type(s).__name__} {s!r}")
    defaults = [s.default_id() for s in specs]
    repeated = Counter(d for s, d in zip(specs, defaults) if s.id is None and d is not None)
    ids = []
    for s, d in zip(specs, defaults):
        if s.id is not None:
            ids.append(str(s.id))
        elif d is not None and repeated[d] > 1 and getattr(s, "scenario", None) is not None:
            ids.append(f"{d}.{'_'.join(str(s.scenario.name).split())}")
        else:
            ids.append(d)
    _refuse_duplicates(ids, specs)
    return ids


def _refuse_duplicates(ids, specs) -> None:
    seen: dict = {}
    for i, (row_id, spec) in enumerate(zip(ids, specs)):
        if row_id is None:
            continue
        if row_id in seen:
            first = specs[seen[row_id]]
            raise ValueError(
                f"two specs give the row id {row_id!r} ({type(first).__name__} and "
                f"{type(spec).__name__}, items {seen[row_id]} and {i} of the list): give "
                f"one its own id, e.g. {type(spec).__name__}(..., id={row_id + '.2'!r})")
        seen[row_id] = i


def format_rows(rows: list[SpecRow]) -> str:
    """Plain-text table of spec rows.

    Parameters
    ----------
    rows : list of SpecRow
        The rows to print.

    Returns
    -------
    str
    """
    lines = [f"{'spec':<28}{'value':>14}  {'required':<18}{'unit':<7} result  description"]
    for r in rows:
        lines.append(f"{r.id:<28}{r.value:>14.5g}  {r.relation + ' ' + format(r.limit, '.5g'):<18}"
                     f"{r.unit:<7} {'pass' if r.passed else 'FAIL':<6}  {r.description}")
    return "\n".join(lines)


def assert_specs(target, specs) -> list[SpecRow]:
    """Evaluate specs and raise ``AssertionError`` listing every failing row.

    Parameters
    ----------
    target : DesignResult or control.StateSpace
        The design or a closed loop.
    specs : list of Spec
        What to measure.

    Returns
    -------
    SpecResults
        Every row, when all passed.
    """
    rows = evaluate_specs(target, specs)
    failing = [r for r in rows if not r.passed]
    if failing:
        raise AssertionError(f"{len(failing)} of {len(rows)} specs failed:\n"
                             + format_rows(failing))
    return rows
