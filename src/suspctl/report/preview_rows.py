"""The comparison's preview rows: a preview LQR and a constrained preview MPC.

They are tuned to the comparison's limit set on its own road, as its continuous families
are.

Both are sampled designs (:mod:`suspctl.design.preview`, :mod:`suspctl.design.preview.mpc`)
with the comparison LQR's cost -- Bryson weights (``1/stroke²`` on travel,
``1/(static tyre deflection)²`` on tyre deflection, ``1/F_max²`` on force) and a
comfort weight, the family's scale, on every body acceleration -- and
:data:`PREVIEW` s of look-ahead at every wheel.  The MPC holds ``|F| <= F_max`` hard
and keeps travel and tyre load a margin inside the limits, soft.  Each is tuned by
:func:`~suspctl.design.tune_to_limits` on the ranking road: the car integrated at the
scenario's step on the road itself, the controller sampled at :data:`SAMPLE_TIME`.
"""

from __future__ import annotations

import numpy as np

from ..analysis import rms
from ..design import LimitCheck, tune_to_limits
from ..design.preview import preview_lqr_design
from ..design.preview.mpc import MpcLimits, PreviewMpc, preview_mpc
from ..design.rules import bryson_weights
from ..errors import InfeasibleDesignError, SolverError
from ..model import car_model
from ..signals import base_of, corner_of
from ..sim import time_vector

__all__ = ["SampledMember", "preview_families", "sampled_run", "add_preview_rows",
           "PREVIEW", "HORIZON", "SAMPLE_TIME", "BOUNDS", "REALTIME", "MARGINS"]

#: Look-ahead of both designs [s].
PREVIEW = 0.3
#: MPC prediction horizon [s].
HORIZON = 0.5
#: Controller sample time [s] per car ("quarter", "full").
SAMPLE_TIME = {"quarter": 0.01, "full": 0.02}
#: Search range of the comfort scale (the comparison LQR's).
BOUNDS = (1e-3, 1e2)
#: The MPC's real-time solver set-up (as benchmarks/bench_mpc.py).
REALTIME = {"eps": 1e-3, "soft_dense": 5, "soft_stride": 5, "max_iter": 200}
#: The MPC's soft limits as fractions of the limit set's (travel, tyre-load ratio).
MARGINS = (0.95, 0.9)
_IDS = {"preview": "preview LQR", "mpc": "preview MPC"}


class SampledMember:
    """A sampled design as :func:`~suspctl.design.tune_to_limits` takes it:
    ``controller``, ``closed_loop`` and ``close`` of the preview LQR (an MPC's: of its
    terminal preview LQR, which it equals with no limit active).

    Parameters
    ----------
    design : PreviewDesign or PreviewMpc
        The design the study runs (:attr:`design`).
    """

    def __init__(self, design):
        self.design = design
        base = design.design if isinstance(design, PreviewMpc) else design
        self.controller, self.closed_loop, self.close = (base.controller, base.closed_loop,
                                                         base.close)


def preview_families(params, label: str, limits) -> dict:
    """``{id: build(scale)}`` of the two sampled families on one car.

    Parameters
    ----------
    params : parameter set
        The car.
    label : {"quarter", "full"}
        Which sample time (:data:`SAMPLE_TIME`).
    limits : LimitSet
        The comparison's limits (stroke [m], force [N], tyre-load ratio [-]).

    Returns
    -------
    dict
        ``{"preview": build, "mpc": build}``, ``build(scale)`` a PreviewDesign or a
        PreviewMpc at comfort weight ``scale`` [1/(m/s²)²].
    """
    model = car_model(params)
    dt = SAMPLE_TIME[label]
    fw = 1.0 / limits.force ** 2
    mpc_limits = MpcLimits(force=limits.force, travel=MARGINS[0] * limits.stroke,
                           tyre_load_ratio=min(1.0, MARGINS[1] * limits.tyre_load_ratio))

    def preview(scale):
        return preview_lqr_design(model, bryson_weights(model, limits.stroke, comfort=scale),
                                  fw, dt, preview_time=PREVIEW)

    def mpc(scale):
        return preview_mpc(model, bryson_weights(model, limits.stroke, comfort=scale), fw, dt,
                           HORIZON, mpc_limits, preview_time=PREVIEW, **REALTIME)

    return {"preview": preview, "mpc": mpc}


def sampled_run(design, scenario):
    """One sampled design on a scenario: the car integrated at ``scenario.dt`` on the
    road itself, the controller at its own sample time.

    Parameters
    ----------
    design : PreviewDesign or PreviewMpc
        The design.
    scenario : suspctl.specs.Scenario
        The road; its ``dt`` [s] must divide the design's sample time.

    Returns
    -------
    MpcResponse
        At the scenario's steps (the times of ``time_vector(duration, dt)``).

    Raises
    ------
    ValueError
        ``scenario.dt`` does not divide the sample time.
    """
    dt = design.dt
    sub = round(dt / scenario.dt)
    if sub < 1 or abs(sub * scenario.dt - dt) > 1e-9 * dt:
        raise ValueError(f"the scenario's step {scenario.dt:g} s does not divide the "
                         f"design's sample time {dt:g} s; give the scenario dt = dt/n")
    kw = {k: v for k, v in scenario.road_kwargs().items() if v is not None}
    return design.simulate(scenario.road, time_vector(scenario.duration, dt), substeps=sub,
                           **kw)


class _OnScenario:
    def __init__(self, limits, loads):
        self.limits, self.loads = limits, loads

    def check(self, member, scenario, static_loads=None) -> LimitCheck:
        return self.limits.check_response(sampled_run(member.design, scenario), self.loads)


def _metrics(res, loads) -> dict:
    t = res.t
    names = res.output_names
    travel = [n for n in names if base_of(n) == "travel"]
    tyre = [n for n in names if base_of(n) == "tyre_force"]
    force = [n for n in names if base_of(n) == "force"]
    return {"rms_heave_acc": rms(t, res["heave_acc"]),
            "rms_travel": max(rms(t, res[n]) for n in travel),
            "rms_tyre_load_ratio": max(rms(t, res[n]) / loads[corner_of(n)] for n in tyre),
            "peak_force": max(float(np.abs(res[n]).max()) for n in force)}


def add_preview_rows(rep, label: str, params, scenario, limits, loads: dict,
                     fast: bool = False, ranked=()) -> list:
    """Tune the two sampled families to ``limits`` on ``scenario`` and add their rows
    (ids ``preview.<car>.<metric>`` and ``mpc.<car>.<metric>``, the comparison's
    metrics, ``within_limits`` and ``limit_scale``) and a table to ``rep``.

    Parameters
    ----------
    rep : Report
        The comparison's report (rows go into its current section).
    label : {"quarter", "full"}
        The car's label (in the ids).
    params : parameter set
        The car.
    scenario : suspctl.specs.Scenario
        The ranking road (its ``dt`` divides the sample time).
    limits : LimitSet
        The comparison's limit set.
    loads : dict
        Static tyre load per corner [N].
    fast : bool
        The comparison's fast mode (a coarser tuning grid, as its families').
    ranked : sequence of (float, str)
        The comparison's ranking, ``(RMS body acceleration [m/s²], family)`` best first:
        the text says where each sampled design inside the limits would take its place.

    Returns
    -------
    list of (float, str)
        ``(RMS body acceleration [m/s²], design name)`` of the sampled designs inside
        the limits.
    """
    grid, refine = (5, 3) if fast else (9, 6)
    ranked_here, rows = [], []
    for fid, build in preview_families(params, label, limits).items():
        tuned = tune_to_limits(lambda s, build=build: SampledMember(build(s)),
                               _OnScenario(limits, loads), scenario, loads, bounds=BOUNDS,
                               grid=grid, refine=refine,
                               no_design=(InfeasibleDesignError, SolverError))
        design, check = tuned.design.design, tuned.check
        res = sampled_run(design, scenario)
        m = _metrics(res, loads)
        name = _IDS[fid]
        for key, unit in (("rms_heave_acc", "m/s²"), ("rms_travel", "m"),
                          ("rms_tyre_load_ratio", "-"), ("peak_force", "N")):
            rep.compare(f"{fid}.{label}.{key}", f"{name} ({label} car): {key}", unit, m[key])
        rep.compare(f"{fid}.{label}.peak_tyre_load_ratio", f"{name} ({label} car): peak "
                    "dynamic tyre-load ratio", "-", check.peak_tyre_load_ratio)
        rep.compare(f"{fid}.{label}.peak_travel", f"{name} ({label} car): peak |travel|", "m",
                    check.peak_travel)
        rep.compare(f"{fid}.{label}.within_limits", f"{name} ({label} car): 1 if every limit "
                    "holds on the road, else 0", "-", 1.0 if check.within else 0.0,
                    note="" if check.within else "outside the limits ("
                    + ", ".join(check.failing) + "): not ranked")
        stopped = tuned.reason
        rep.compare(f"{fid}.{label}.limit_scale", f"{name} ({label} car): tuned comfort "
                    "scale of the family", "-", tuned.scale,
                    note=("on a search bound; " if tuned.on_bound else "")
                    + f"stopped by: {stopped}")
        events = len(getattr(res, "events", ()))
        rows.append((name, m["rms_heave_acc"], m["rms_travel"], m["rms_tyre_load_ratio"],
                     check.peak_tyre_load_ratio, check.peak_travel, m["peak_force"],
                     "within" if check.within else "outside: " + ", ".join(check.failing),
                     f"{tuned.scale:.3g}: {stopped}", events))
        if check.within:
            ranked_here.append((m["rms_heave_acc"], name))
    places = [f"{name} ({v:.3g} m/s²) would rank {1 + sum(r < v for r, _ in ranked)} of "
              f"{len(ranked) + 1}" for v, name in ranked_here]
    rep.text("Sampled designs with look-ahead (the same limit set, tuned on the same road): "
             + ("; ".join(places) if places else "none is inside the limits")
             + " among the families ranked above.")
    rep.table(["design", "RMS body acc [m/s²]", "RMS travel [m]", "RMS tyre-load ratio [-]",
               "peak tyre-load ratio [-]", "peak travel [m]", "peak force [N]", "limits",
               "tuned comfort scale: stopped by", "MPC steps unsolved"], rows,
              caption=f"Sampled designs with {PREVIEW:g} s of look-ahead at every wheel "
                      f"({SAMPLE_TIME[label] * 1e3:g} ms; the car integrated at "
                      f"{scenario.dt * 1e3:g} ms on the road itself), the comparison LQR's "
                      "Bryson cost (integrated over each sample with the force held) with the "
                      "comfort weight as the family's scale, each tuned "
                      "to the same limit set on this road. The MPC holds the force limit "
                      f"hard and travel and tyre load at {MARGINS[0]:.0%} and "
                      f"{MARGINS[1]:.0%} of the limits, soft.")
    return ranked_here
