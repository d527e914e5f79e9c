"""Job plumbing: designs made ready for workers, and the chunk tasks that run them.

A design is turned into what a worker needs (:class:`_Job`), and chunk tasks run it.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..executor import run_chunks
from ..signals import (
    base_of,
    force_inputs_of,
    is_velocity_road,
)
from ..uncertain import (
    UncertainCar,
    sample_rows,
)
from .batch import (
    close_batch,
    controller_arrays,
    sampled_plants,
)

__all__ = ["passive_design"]


from .metric_groups import _analyse_values
from .settings import Analysis


def passive_design(plant: control.StateSpace):
    """The passive car as a design (a zero-gain controller on the first actuator), so
    it runs through the same analysis as every active design.

    Parameters
    ----------
    plant : control.StateSpace
        The car's plant, with at least one ``force`` input and one ``travel`` output.
    """
    from ..design.result import finish, static_controller

    forces = force_inputs_of(plant.input_labels)
    sensor = next(n for n in plant.output_labels if base_of(n) == "travel")
    ctrl = static_controller(np.zeros((len(forces), 1)), [sensor], forces, "passive")
    return finish("passive", plant, ctrl, {})


@dataclass(frozen=True)
class _Job:
    """Everything a worker needs to analyse rows of samples (picklable, small)."""

    name: str
    car: UncertainCar
    controller: tuple
    road_form: str
    performance: dict
    analysis: Analysis
    schedule: tuple | None = None  # (K0, K1, column of the sprung mass): u = (K0 + K1/m) x


def _scheduled_job(design, car: UncertainCar, analysis: Analysis) -> _Job:
    """A load-scheduled state feedback ``u = (K0 + θ K1) x`` with θ = 1/sprung mass
    (:class:`suspctl.design.ScheduledHinfDesign`), evaluated at each sample's mass."""
    if "sprung_mass" not in car.names:
        raise ValueError(f"design {design.name!r} is scheduled on 1/sprung_mass, but the "
                         f"uncertain car does not vary it (quantities: {list(car.names)})")
    K0 = np.asarray(design.K0, float)
    m, p = K0.shape
    ctrl = (np.zeros((0, 0)), np.zeros((0, p)), np.zeros((m, 0)), K0, tuple(design.sensors),
            tuple(design.actuators))
    dist = list(design.info.get("disturbances", []))
    form = "velocity" if any(is_velocity_road(d) for d in dist) else "displacement"
    probe = sampled_plants(car, car.nominal_row()[None], form, ctrl[4])
    close_batch(probe, *ctrl)
    perf = analysis.performance
    if perf is None:
        perf = dict(design.info.get("performance") or {"heave_acc": 1.0})
    return _Job(design.name, car, ctrl, form, perf, analysis,
                schedule=(K0, np.asarray(design.K1, float), car.names.index("sprung_mass")))


def _job(design, car: UncertainCar, analysis: Analysis) -> _Job:
    if not isinstance(car, UncertainCar):
        raise TypeError(f"car must be an UncertainCar, got {type(car).__name__}")
    if hasattr(design, "gain_at") and hasattr(design, "K1"):
        return _scheduled_job(design, car, analysis)
    ctrl = controller_arrays(design.controller)
    form = "velocity" if any(is_velocity_road(n) for n in design.plant.input_labels) \
        else "displacement"
    # fail early, in this process, if the controller does not fit the sampled plants
    probe = sampled_plants(car, car.nominal_row()[None], form, ctrl[4])
    close_batch(probe, *ctrl)
    perf = analysis.performance
    if perf is None:
        perf = dict(design.info.get("performance") or {"heave_acc": 1.0})
    return _Job(design.name, car, ctrl, form, perf, analysis)



def _chunk_task(job: _Job, n, method, seed, levels, start, stop, values=None):
    if values is None:
        values = sample_rows(job.car, n, method, seed, start, stop, levels)
    res = _analyse_values(job, values)
    res["_values"] = values
    return res


def _run(job: _Job, tasks, executor, progress, label) -> tuple:
    parts = run_chunks(_chunk_task, tasks, executor=executor, progress=progress, label=label)
    values = np.concatenate([p.pop("_values") for p in parts])
    fallbacks = int(sum(int(p.pop("_fallbacks")[0]) for p in parts))
    metrics = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return values, metrics, fallbacks
