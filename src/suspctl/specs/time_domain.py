"""The specs measured on a closed loop's poles and simulated responses.

They are stability, step overshoot and settling, RMS and peak limits, ISO 2631 comfort,
worst peaks over corners (travel, actuator force) and the tyre-load ratio.

Moved verbatim from the former ``specs.py`` (issue 25); :mod:`suspctl.specs`
re-exports every spec.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..analysis.metrics import peak, rms, step_metrics
from ..errors import unknown
from ..plants.silent import silent_modes
from ..scenario import Scenario
from ..signals import base_of, check_signal, corner_of
from ..signals import unit as signal_unit
from .base import Spec, SpecRow

__all__ = ["ComfortLimit", "ForceLimit", "OutputLimit", "Overshoot", "PeakLimit", "PeakTravel",
           "RmsLimit", "SettlingTime", "Stable", "TyreLoadRatio", "WorstPeak"]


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
        from ..analysis.comfort import weighted_rms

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
