"""Passive-parameter GA problems ready to run, defined once for scripts and tests.

Each holds the car, its design variables, ties and objectives in one object, so a design
script, its tests and its benchmark solve the same problem (the bounds themselves live
with the seed data in :mod:`suspctl.presets`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ... import presets
from ...errors import unknown
from ...model import car_model
from ...roads import HalfSineBump
from .ga import optimise_passive
from .objectives import Bump, Objective

__all__ = ["GaProblem", "study002_ga"]


@dataclass(frozen=True)
class GaProblem:
    """A passive-parameter GA problem, as :func:`suspctl.design.optimise_passive` takes it.

    Attributes
    ----------
    template : parameter set
        The car; fields not varied or tied keep its values.
    variables : dict
        ``{field path: (lower, upper)}`` in SI units.
    objectives : tuple of suspctl.design.Objective
        What is minimised (two or more: a Pareto front).
    ties : dict
        ``{field: (variable, factor)}``.
    """

    template: object
    variables: dict
    objectives: tuple
    ties: dict = field(default_factory=dict)

    def optimise(self, **options):
        """Run the GA (:func:`suspctl.design.optimise_passive`) on this problem.

        Parameters
        ----------
        **options
            ``pop_size``, ``generations``, ``seed``, ``progress``, ``constraints``,
            ``algorithm`` as :func:`suspctl.design.optimise_passive` takes them.

        Returns
        -------
        suspctl.design.PassiveResult
        """
        return optimise_passive(car_model(self.template), dict(self.variables), list(self.objectives),
                                ties=dict(self.ties), **options)


def study002_ga(relative: dict | None = None) -> GaProblem:
    """Study 002's GA: ride comfort against a relative displacement on the thesis bump.

    Variables m2, k1, c1 within :func:`suspctl.presets.ga_space` ``("002")``, tied m1 = 10 m2 and
    k2 = 12 k1, on the initial design; objectives RMS body acceleration (``"RC"``) and
    RMS relative displacement (``"RH"``) over 0-2 s after the bump of
    :data:`suspctl.presets.THESIS_BUMP_002`, both computed exactly.

    Parameters
    ----------
    relative : dict, optional
        The relative displacement as ``{output: coefficient}``; default the thesis
        code's body minus road, ``{"travel": 1.0, "tyre_defl": 1.0}``.

    Returns
    -------
    GaProblem

    Raises
    ------
    UnknownNameError
        A key of ``relative`` is not an output of the quarter car.
    """
    bump = Bump(HalfSineBump(presets.THESIS_BUMP_002["height"], presets.THESIS_BUMP_002["length"]),
                t_end=2.0, speed=presets.THESIS_BUMP_002["speed"])
    relative = {"travel": 1.0, "tyre_defl": 1.0} if relative is None else relative
    car = presets.get("study002").params
    outputs = car_model(car).plant.output_labels
    for name in relative:  # a wrong name would otherwise fail only once the GA runs
        if name not in outputs:
            raise unknown("output of the quarter car (study002_ga relative=)", name, outputs)
    variables, ties = presets.ga_space("002")
    return GaProblem(car, variables,
                     (Objective("RC", "heave_acc", bump), Objective("RH", relative, bump)), ties)
