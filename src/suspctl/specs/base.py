"""What a spec is and what it gives back.

This module holds the :class:`Spec` protocol, the :class:`SpecRow` every evaluation
returns, and the context that simulates each of a closed loop's scenarios once for all
its specs.

Moved verbatim from the former ``specs.py`` (issue 25); :mod:`suspctl.specs`
re-exports the public names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from ..analysis.metrics import DEFAULT_TAIL_FRACTION
from ..closedloop import is_stable
from ..errors import unknown
from ..scenario import Scenario
from ..sim import Response

__all__ = ["Spec", "SpecRow"]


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
        from ..display import spec_rows_html

        return spec_rows_html([self])

    def __str__(self) -> str:
        unit = "" if self.unit in ("", "-") else f" {self.unit}"
        return (f"{'pass' if self.passed else 'FAIL'} {self.id}: {self.value:.5g}{unit} "
                f"(required {self.requirement()}) -- {self.description}")


class _Context:
    def __init__(self, target):
        from ..design.result import DesignResult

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
