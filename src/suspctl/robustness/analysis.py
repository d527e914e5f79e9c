"""Monte Carlo and worst-case analysis of any design over an uncertain car.

:func:`analyse` closes the design's controller on every sampled plant (one batched
closed loop per chunk, :func:`~suspctl.robustness.batch.close_batch`) and computes per
sample

* ``stable`` (1/0), ``worst_damping`` (smallest damping ratio of the closed-loop
  poles), ``spectral_abscissa`` [1/s];
* on the ISO 8608 random road of the sample's class and speed, by one batched
  Lyapunov solve per chunk (:class:`~suspctl.robustness.batch.RoadFilter`; left and
  right tracks related by :attr:`Analysis.coherence`):
  ``rms_heave_acc`` [m/s²], ``rms_heave_acc_wk`` (ISO 2631-1 Wk weighted, by a
  Sylvester cascade through the weighting filter), ``rms_pitch_acc`` and
  ``rms_roll_acc`` [rad/s²] (NaN on a car without that motion), ``rms_travel`` [m]
  and ``rms_tyre_load_ratio`` [-] (worst corner), ``rms_force`` [N] (largest actuator);
* on a stated deterministic road (:attr:`Analysis.bump`, under the wheels of
  :attr:`Analysis.bump_side`, at :attr:`Analysis.speed` or else the sample's speed), by
  one :func:`suspctl.simulate_batch` per chunk: ``peak_tyre_load_ratio`` (largest
  dynamic tyre force over the static wheel load of the sample, worst corner),
  ``peak_tyre_force`` [N], ``peak_travel`` [m], ``peak_force`` [N],
  ``peak_heave_acc`` [m/s²], ``peak_pitch`` and ``peak_roll`` [rad];
* ``gamma``: the H-infinity norm of the performance channel -- every road velocity
  input, independently, to the design's weighted performance outputs -- by a batched
  certified search (:func:`~suspctl.robustness.batch.hinf_norm_batch`).  A
  displacement-form loop ``G(s)`` is taken from road velocity as
  ``(G(s) - G(0)) / s``: its dynamic response.  Its static part ``G(0)`` -- the
  weighted outputs per metre of constant road height, which a velocity norm would
  call infinite (a ramp road grows it without bound, a real road is bounded) -- is
  ``static_gain`` [1/m] (σ_max of ``G(0)``; 0 for a velocity-form loop).  A design
  whose static road-height gain is zero on the nominal car (an H-infinity design on
  deflection coordinates) keeps ``gamma`` = its achieved norm there; when a varied
  tyre stiffness makes ``G(0)`` nonzero, ``gamma`` stays the dynamic norm and
  ``static_gain`` says how large the static part has become.

Unstable samples get ``inf`` for every response metric (they fail every spec).

:func:`worst_case` finds the worst case like MATLAB's ``wcgain``: every vertex of the
uncertainty box, then a bounded pattern search from the worst vertex (each poll of
``±step`` along every continuous axis is one batch; the step halves when no poll is
worse); the result says which step found it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import operator
from dataclasses import dataclass, field

import control
import numpy as np

from ..covariance import lyapunov_covariance
from ..errors import InvalidRangeError, UnknownNameError, unknown
from ..plants.silent import silent_modes
from ..roads import HalfSineBump, Profile
from ..signals import (
    REAR_CORNERS,
    RIGHT_CORNERS,
    base_of,
    corner_of,
    force_inputs_of,
    is_velocity_road,
)
from ..uncertain import (
    Samples,
    UncertainCar,
    positive_count,
    sample_count,
    sample_rows,
    structured_rows,
)
from .batch import (
    COHERENCE_MODELS,
    Coherence,
    RoadFilter,
    close_batch,
    controller_arrays,
    hinf_norm_batch,
    road_shaping,
    sampled_plants,
)
from .executor import run_chunks
from .randomroad import road_variances

__all__ = [
    "Analysis",
    "Requirement",
    "RobustResult",
    "WorstCase",
    "analyse",
    "evaluate",
    "worst_case",
    "worst_versus",
    "passive_design",
    "METRICS",
    "GROUPS",
    "BUMP_SIDES",
    "analysis_bytes",
    "check_analysis_memory",
]

#: Metric groups and the metrics each computes.
GROUPS = {
    "stability": ("stable", "worst_damping", "spectral_abscissa"),
    "rms": ("rms_heave_acc", "rms_heave_acc_wk", "rms_pitch_acc", "rms_roll_acc",
            "rms_travel", "rms_tyre_load_ratio", "rms_force"),
    "peak": ("peak_tyre_load_ratio", "peak_tyre_force", "peak_travel", "peak_force",
             "peak_heave_acc", "peak_pitch", "peak_roll"),
    "hinf": ("gamma", "static_gain"),
}
#: Units of every metric.
METRICS = {
    "stable": "-", "worst_damping": "-", "spectral_abscissa": "1/s",
    "rms_heave_acc": "m/s²", "rms_heave_acc_wk": "m/s²", "rms_pitch_acc": "rad/s²",
    "rms_roll_acc": "rad/s²",
    "rms_travel": "m", "rms_tyre_load_ratio": "-", "rms_force": "N",
    "peak_tyre_load_ratio": "-", "peak_tyre_force": "N", "peak_travel": "m", "peak_force": "N",
    "peak_heave_acc": "m/s²", "peak_pitch": "rad", "peak_roll": "rad",
    "gamma": "-", "static_gain": "1/m",
}
#: Metrics of a motion the car may not have (NaN on a car without it).
_OPTIONAL = {"rms_pitch_acc": "pitch_acc", "rms_roll_acc": "roll_acc",
             "peak_pitch": "pitch", "peak_roll": "roll"}
#: Sides a bump can be under (:attr:`Analysis.bump_side`).
BUMP_SIDES = ("both", "left", "right")


@dataclass(frozen=True)
class Analysis:
    """What :func:`analyse` computes, and on which roads.

    Attributes
    ----------
    groups : tuple of str
        Metric groups (:data:`GROUPS`); ``"stability"`` is always computed.
    road_filter : RoadFilter
        The random road of the RMS metrics.
    bump : Profile
        The stated road of the peak metrics (default: half-sine bump 0.05 m high and
        2 m long starting 1 m ahead), at each sample's speed.
    duration, dt : float
        Simulation window and step of the peak metrics [s].
    performance : dict or None
        Weighted performance outputs of ``gamma`` (``{"heave_acc": 1.0, "force": 1e-4}``);
        default: the design's own H-infinity weights, or ``{"heave_acc": 1.0}``.
    bump_side : {"both", "left", "right"}
        Wheels the bump is under: every wheel, or one side only (left: the corners
        that are not right ones, ``fl``, ``rl``, ``left``; right: ``fr``, ``rr``,
        ``right``).
    speed : float or None
        Speed of this analysis' roads [m/s] (a scenario's own speed); None: each
        sample's speed (the car's ``"speed"`` range or nominal speed).
    coherence : Coherence
        How the random roads of the left and right tracks are related
        (:class:`~suspctl.robustness.batch.Coherence`; default one identical track).
    name : str
        The scenario's name in reports (default ``""``).
    """

    groups: tuple = ("stability", "rms", "peak", "hinf")
    road_filter: RoadFilter = field(default_factory=RoadFilter)
    bump: Profile = field(default_factory=lambda: HalfSineBump(0.05, 2.0, at=1.0))
    duration: float = 3.0
    dt: float = 0.002
    performance: dict | None = None
    bump_side: str = "both"
    speed: float | None = None
    coherence: Coherence = field(default_factory=Coherence)
    name: str = ""

    def __post_init__(self):
        groups = tuple(self.groups)
        for g in groups:
            if g not in GROUPS:
                raise unknown("metric group", g, GROUPS)
        if "stability" not in groups:
            groups = ("stability",) + groups
        object.__setattr__(self, "groups", groups)
        for label in ("duration", "dt"):
            v = getattr(self, label)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"Analysis.{label} = {v!r}: must be > 0 [s]")
        if self.bump_side not in BUMP_SIDES:
            raise unknown("bump side", self.bump_side, BUMP_SIDES)
        if self.speed is not None and not (math.isfinite(self.speed) and self.speed > 0):
            raise InvalidRangeError(f"Analysis.speed = {self.speed!r}: must be > 0 [m/s]")
        if isinstance(self.coherence, str):
            object.__setattr__(self, "coherence", Coherence(self.coherence))
        if not isinstance(self.coherence, Coherence):
            raise TypeError("Analysis.coherence must be a suspctl.robustness.Coherence or "
                            f"one of {list(COHERENCE_MODELS)}, got {self.coherence!r}")

    def speeds(self, car: UncertainCar, values) -> np.ndarray:
        """Speed of each sample row on this analysis' roads [m/s].

        Parameters
        ----------
        car : UncertainCar
            The uncertain car the rows sample.
        values : numpy.ndarray
            Sample rows (N, d).
        """
        v = car.speeds(values)
        return v if self.speed is None else np.full(v.shape, float(self.speed))


@dataclass(frozen=True)
class Requirement:
    """A spec on one metric: ``metric <= limit`` (``sense="<="``) or ``>=``.

    Attributes
    ----------
    metric : str
        A metric of :data:`METRICS`.
    limit : float
        The bound, in the metric's unit (:data:`METRICS`).
    sense : {"<=", ">="}
        How the metric must compare with ``limit``.
    label : str
        Text naming the requirement (default: ``"metric sense limit unit"``).
    """

    metric: str
    limit: float
    sense: str = "<="
    label: str = ""

    def __post_init__(self):
        if self.metric not in METRICS:
            raise unknown("metric", self.metric, METRICS)
        if self.sense not in ("<=", ">="):
            raise ValueError(f"Requirement.sense = {self.sense!r}: must be '<=' or '>='")

    def passes(self, values: np.ndarray) -> np.ndarray:
        """Boolean array: which ``values`` meet the requirement (NaN and inf fail).

        Parameters
        ----------
        values : array_like
            Values of the metric, in its unit.
        """
        v = np.asarray(values, float)
        ok = v <= self.limit if self.sense == "<=" else v >= self.limit
        return ok & np.isfinite(v)

    @property
    def text(self) -> str:
        return self.label or f"{self.metric} {self.sense} {self.limit:g} {METRICS[self.metric]}"


@dataclass(frozen=True)
class WorstCase:
    """The worst value of a metric over the uncertainty box and where it occurs.

    Attributes
    ----------
    metric : str
        The metric (:data:`METRICS`).
    value : float
        Its worst (largest) value, in the metric's unit.
    params : dict
        ``{uncertain quantity: value}`` where it occurs.
    how : str
        Which step found it (a vertex, or the local search from one).
    vertex_value : float
        The worst value over the vertices alone.
    evaluations : int
        Number of points evaluated.
    """

    metric: str
    value: float
    params: dict
    how: str
    vertex_value: float
    evaluations: int


@dataclass(frozen=True)
class RobustResult:
    """Per-sample metrics of one design over samples of an uncertain car.

    Attributes
    ----------
    design : str
        Name of the design analysed.
    car : UncertainCar
        The uncertain car sampled.
    values : numpy.ndarray
        Sample rows (N, d), one column per uncertain quantity (``car.names``).
    metrics : dict
        ``{metric: array (N,)}``, each in its unit (:data:`METRICS`).
    method : str
        Sampling method (``"random"``, ``"lhs"``, ``"vertices"``, ``"grid"``).
    seed : int or None
        Seed of random or Latin-hypercube samples.
    info : dict
        Diagnostics of the run (e.g. ``"road_form"``, ``"hinf_fallbacks"``).
    """

    design: str
    car: UncertainCar
    values: np.ndarray
    metrics: dict
    method: str
    seed: int | None
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.values.shape[0]

    def percentiles(self, metric: str, q=(5, 50, 95)) -> dict:
        """``{q: value}`` over the samples (unstable samples count as +inf); each
        percentile is a sample value (inverted CDF, no interpolation across inf).

        Parameters
        ----------
        metric : str
            A computed metric.
        q : sequence of float
            Percentiles [%].
        """
        v = self._metric(metric)
        return {p: float(np.percentile(v, p, method="inverted_cdf")) for p in q}

    def yield_of(self, requirements) -> dict:
        """Fraction of samples meeting each requirement, and ``"all"`` of them.

        Parameters
        ----------
        requirements : iterable of Requirement
            The specs; the result is keyed by each one's ``text``.
        """
        out, every = {}, np.ones(len(self), bool)
        for r in requirements:
            ok = r.passes(self._metric(r.metric))
            out[r.text] = float(ok.mean())
            every &= ok
        out["all"] = float(every.mean())
        return out

    def worst(self, metric: str, sense: str = "max") -> tuple:
        """(value, ``{quantity: value}``) of the worst sample.

        Parameters
        ----------
        metric : str
            A computed metric.
        sense : {"max", "min"}
            Whether the largest or the smallest value is the worst.
        """
        v = self._metric(metric)
        k = int(np.argmax(v) if sense == "max" else np.argmin(v))
        return float(v[k]), self.car.describe(self.values[k])

    def _metric(self, metric: str) -> np.ndarray:
        if metric not in self.metrics:
            raise unknown("computed metric", metric, self.metrics)
        v = self.metrics[metric]
        if v.size and np.all(np.isnan(v)):
            # a metric the car does not have (rms_pitch_acc of a quarter car): an error,
            # not a NaN that would fail every sample of a requirement in silence
            have = [m for m, x in self.metrics.items()
                    if not m.startswith("_") and not (x.size and np.all(np.isnan(x)))]
            raise UnknownNameError(
                f"metric {metric!r} does not exist on {self.car.name or 'this car'} (it has "
                f"no such signal, e.g. no pitch on a quarter car); use one of: "
                f"{', '.join(have)}")
        return v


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


def _static_loads(car: UncertainCar, values: np.ndarray) -> dict:
    """Static wheel load of each corner [N] per sample (linear in the masses)."""
    from ..plants.batch import replace_field

    base = car.params.static_wheel_loads()
    out = {c: np.full(values.shape[0], v) for c, v in base.items()}
    for f, v in car.fields_of(values).items():
        cur = float(operator.attrgetter(f)(car.params))
        bumped = replace_field(car.params, f, cur + 1.0).static_wheel_loads()
        for c in out:
            out[c] = out[c] + (v - cur) * (bumped[c] - base[c])
    return out


@functools.lru_cache(maxsize=1)
def _wk_matrices():
    from ..analysis.comfort import weighting

    W = control.ss(weighting("Wk"))
    return tuple(np.asarray(x, float) for x in (W.A, W.B, W.C, W.D))


def _wk_variance(A, B, C_acc, P11) -> np.ndarray:
    """Variance of the ISO 2631 Wk-weighted signal ``C_acc x`` (Sylvester cascade).

    With the weighting filter ``(Aw, Bw, Cw, Dw)`` driven by ``C_acc x``, the joint
    covariance has blocks ``P11`` (given), ``P12`` solving
    ``A P12 + P12 Aw' + P11 C' Bw' = 0`` and ``P22`` solving
    ``Aw P22 + P22 Aw' + Bw C P12 + (Bw C P12)' = 0``.  Both are solved in the
    eigenbases of ``A`` (per sample) and ``Aw`` (once): element-wise divisions by
    ``λ_i + μ_j``.  Samples whose eigenvector basis is ill-conditioned are solved by
    columns instead (one small linear solve per filter mode).
    """
    Aw, Bw, Cw, Dw = _wk_matrices()
    n = A.shape[1]
    mu, U = np.linalg.eig(Aw)
    Ui = np.linalg.inv(U)
    Q12 = (P11 @ np.swapaxes(C_acc, 1, 2)) @ Bw.T[None]  # (N, n, nw)
    # A X + X Aw' = -Q12 with A = V diag(lam) V^-1, Aw' = Ui' diag(mu) U'
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    cond = np.linalg.norm(V, axis=(1, 2)) * np.linalg.norm(Vi, axis=(1, 2))  # >= 2-norm cond
    good = np.isfinite(cond) & (cond < 1e8)
    P12 = np.empty(Q12.shape)
    if good.any():
        Qt = Vi[good] @ Q12[good] @ Ui.T[None]  # V^-1 Q12 Ui'
        Xt = -Qt / (lam[good][:, :, None] + mu[None, None, :])
        P12[good] = np.real(V[good] @ Xt @ U.T[None])
    if (~good).any():
        bad = ~good
        lam_w, Vw = np.linalg.eig(Aw.T)
        R = -(Q12[bad] @ Vw)
        M = A[bad][:, None] + lam_w[None, :, None, None] * np.eye(n)[None, None]
        Y = np.linalg.solve(M, np.swapaxes(R, 1, 2)[..., None])[..., 0]
        P12[bad] = np.real(np.swapaxes(Y, 1, 2) @ np.linalg.inv(Vw))
    Q22 = Bw[None] @ C_acc @ P12
    Q22 = Q22 + np.swapaxes(Q22, 1, 2)
    Qt = Ui[None] @ Q22 @ Ui.conj().T[None]
    Pt = -Qt / (mu[:, None] + mu.conj()[None, :])[None]
    P22 = np.real(U[None] @ Pt @ U.conj().T[None])
    var = (Cw[None] @ P22 @ Cw.T[None])[:, 0, 0]
    if np.any(Dw):
        var = var + 2 * Dw[0, 0] * (C_acc @ P12 @ Cw.T[None])[:, 0, 0] \
            + Dw[0, 0] ** 2 * (C_acc @ P11 @ np.swapaxes(C_acc, 1, 2))[:, 0, 0]
    return var


def _rms_metrics(job: _Job, closed, values, loads, out, ok):
    car = job.car
    speeds = job.analysis.speeds(car, values)[ok]
    classes = np.array(car.road_classes(values), dtype=object)[ok]
    scale = np.empty(speeds.size)
    for c in set(classes):
        sel = classes == c
        scale[sel] = np.sqrt(job.analysis.road_filter.intensity(c, speeds[sel]))
    names = list(closed.outputs)
    travel = [o for o in names if base_of(o) == "travel"]
    tyre = [o for o in names if o == "tyre_force" or o.startswith("tyre_force_")]
    force = [o for o in names[len(names) - len(job.controller[5]):]]
    extra = [o for o in ("pitch_acc", "roll_acc") if o in names]
    outputs = ["heave_acc"] + extra + travel + tyre + force
    wheelbase = getattr(car.params, "wheelbase", None)
    sub = _subset(closed, ok)
    var, var_wk = 0.0, 0.0
    rf = job.analysis.road_filter
    for prefilter, right_sign in job.analysis.coherence.parts(speeds):
        # independent parts of the two-track road: their variances add
        if rf.pade_order is None:  # the rear wheels' delay exact
            v, v_wk = road_variances(sub, speeds, scale, wheelbase, rf, outputs,
                                     right_sign=right_sign, prefilter=prefilter,
                                     weighting=_wk_matrices())
            var, var_wk = var + v, var_wk + v_wk
            continue
        A, B, C = road_shaping(sub, speeds, scale, wheelbase, rf,
                               outputs, right_sign=right_sign, prefilter=prefilter)
        P = lyapunov_covariance(A, B, np.eye(1))
        var = var + np.einsum("npi,nij,npj->np", C, P, C)
        var_wk = var_wk + _wk_variance(A, B, C[:, :1], P)
    sd = np.sqrt(np.maximum(var, 0.0))
    col = {o: sd[:, k] for k, o in enumerate(outputs)}
    out["rms_heave_acc"][ok] = col["heave_acc"]
    for o in extra:
        out[f"rms_{o}"][ok] = col[o]
    out["rms_travel"][ok] = np.max([col[o] for o in travel], axis=0)
    out["rms_tyre_load_ratio"][ok] = np.max(
        [col[o] / loads[corner_of(o)][ok] for o in tyre], axis=0)
    out["rms_force"][ok] = np.max([col[o] for o in force], axis=0) if force else 0.0
    out["rms_heave_acc_wk"][ok] = np.sqrt(np.maximum(var_wk, 0.0))


def _subset(b, ok):
    from ..plants.batch import PlantBatch

    return PlantBatch(b.A[ok], b.B[ok], b.C[ok], b.D[ok], b.states, b.inputs, b.outputs, b.name)


def _bump_inputs(job: _Job, closed, speeds, t):
    """Road inputs (N, m, T) of the stated bump at each sample's speed."""
    prof = job.analysis.bump
    side = job.analysis.bump_side
    wheelbase = getattr(job.car.params, "wheelbase", None)
    u = np.zeros((speeds.size, len(closed.inputs), t.size))
    for k, name in enumerate(closed.inputs):
        if side != "both" and (corner_of(name) in RIGHT_CORNERS) != (side == "right"):
            continue  # the bump is under the other side's wheels
        rear = corner_of(name) in REAR_CORNERS
        delay = (wheelbase / speeds) if rear else np.zeros_like(speeds)
        if prof.domain == "space":
            s = speeds[:, None] * (t[None, :] - delay[:, None])
            u[:, k] = prof.slope(s) * speeds[:, None] if is_velocity_road(name) \
                else prof.height(s)
        else:
            s = t[None, :] - delay[:, None]
            u[:, k] = prof.slope(s) if is_velocity_road(name) else prof.height(s)
    return u


def _peak_metrics(job: _Job, closed, values, loads, out, ok):
    from ..sim import simulate_batch, time_vector

    names = list(closed.outputs)
    travel = [o for o in names if base_of(o) == "travel"]
    tyre = [o for o in names if o == "tyre_force" or o.startswith("tyre_force_")]
    force = names[len(names) - len(job.controller[5]):]
    motion = [o for o in ("heave_acc", "pitch", "roll") if o in names]
    t = time_vector(job.analysis.duration, job.analysis.dt)
    speeds = job.analysis.speeds(job.car, values)[ok]
    u = _bump_inputs(job, closed, speeds, t)
    res = simulate_batch(_subset(closed, ok), t, u, outputs=travel + tyre + force + motion)
    pk = np.abs(res.outputs).max(axis=2)  # (N, p)
    col = {o: pk[:, k] for k, o in enumerate(res.output_names)}
    out["peak_travel"][ok] = np.max([col[o] for o in travel], axis=0)
    out["peak_tyre_force"][ok] = np.max([col[o] for o in tyre], axis=0)
    out["peak_tyre_load_ratio"][ok] = np.max(
        [col[o] / loads[corner_of(o)][ok] for o in tyre], axis=0)
    out["peak_force"][ok] = np.max([col[o] for o in force], axis=0) if force else 0.0
    for o in motion:
        out[f"peak_{o}"][ok] = col[o]


def _performance_rows(closed, perf: dict, actuators):
    rows, d_rows = [], []
    for sig, w in perf.items():
        names = list(actuators) if sig == "force" else [sig]
        for nm in names:
            k = closed.output_index(nm)
            rows.append(float(w) * closed.C[:, k])
            d_rows.append(float(w) * closed.D[:, k])
    return np.stack(rows, axis=1), np.stack(d_rows, axis=1)


def _hinf_metrics(job: _Job, closed, values, out, ok):
    b = _subset(closed, ok)
    Cz, Dz = _performance_rows(b, job.performance, job.controller[5])
    A, B = b.A, b.B
    static = np.zeros(len(b))
    if job.road_form == "displacement":
        # from road velocity: G(s)/s = Cz (sI - A)^-1 (A^-1 B) + G(0)/s.  The first term
        # is the dynamic response (exactly G(s)/s when G(0) = 0); the static part G(0)
        # (per metre of constant road height) is reported on its own, as static_gain
        AiB = np.linalg.solve(A, B)
        G0 = Dz - Cz @ AiB
        scale = np.abs(Cz) @ np.abs(AiB) + np.abs(Dz) + 1e-300  # round-off scale
        G0 = np.where(np.abs(G0) <= 1e-8 * scale, 0.0, G0)
        static = np.linalg.svd(G0, compute_uv=False)[:, 0]
        B, Dz = AiB, np.zeros_like(Dz)
    gamma, _, nfb = hinf_norm_batch(A, B, Cz, Dz)
    out["gamma"][ok] = gamma
    if "static_gain" in out:
        out["static_gain"][ok] = static
    return nfb


def _analyse_values(job: _Job, values: np.ndarray) -> dict:
    """Every metric of the job for sample rows ``values`` (N, d)."""
    values = np.atleast_2d(np.asarray(values, float))
    N = values.shape[0]
    wanted = [m for g in job.analysis.groups for m in GROUPS[g]]
    out = {m: np.full(N, np.inf) for m in wanted}
    Ac, Bc, Cc, Dc, sensors, actuators = job.controller
    if job.schedule is not None:  # the gain at each sample's measured sprung mass
        K0, K1, k = job.schedule
        Dc = K0[None] + (1.0 / values[:, k])[:, None, None] * K1[None]
    plants = sampled_plants(job.car, values, job.road_form, sensors)
    closed = close_batch(plants, Ac, Bc, Cc, Dc, sensors, actuators)
    lam = silent_modes(closed.A, states=closed.states).eigenvalues(closed.A)  # warp by structure
    absc = lam.real.max(axis=1)
    mag = np.abs(lam)
    zeta = np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 1.0).min(axis=1)
    ok = absc < 0
    out["stable"] = ok.astype(float)
    out["worst_damping"] = zeta
    out["spectral_abscissa"] = absc
    fallbacks = 0
    if ok.any():
        loads = _static_loads(job.car, values)
        if "rms" in job.analysis.groups:
            _rms_metrics(job, closed, values, loads, out, ok)
        if "peak" in job.analysis.groups:
            _peak_metrics(job, closed, values, loads, out, ok)
        if "hinf" in job.analysis.groups:
            fallbacks = _hinf_metrics(job, closed, values, out, ok)
    for metric, signal in _OPTIONAL.items():
        if metric in out and signal not in closed.outputs:
            out[metric][:] = np.nan  # the car has no such motion
    out["_fallbacks"] = np.array([fallbacks])
    return out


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


def analysis_bytes(car: UncertainCar, n: int, analysis: Analysis | None = None) -> int:
    """Memory of the result of :func:`analyse` on ``n`` samples [bytes]: the sample
    rows and one float64 per metric and sample, twice (the chunks and their
    concatenation).

    Parameters
    ----------
    car : UncertainCar
        The uncertain car (its number of quantities).
    n : int
        Number of samples.
    analysis : Analysis, optional
        The metric groups computed (default: every group).
    """
    analysis = analysis or Analysis()
    metrics = len({m for g in analysis.groups for m in GROUPS[g]} | set(GROUPS["stability"]))
    return 2 * 8 * int(n) * (len(car.dims) + metrics)


def check_analysis_memory(car: UncertainCar, n: int, analysis: Analysis | None = None,
                          designs: int = 1) -> None:
    """Refuse (:class:`suspctl.errors.TooLargeError`) an analysis whose results cannot
    fit in memory, before any work.

    Parameters
    ----------
    car : UncertainCar
        The uncertain car.
    n : int
        Samples per design.
    analysis : Analysis, optional
        The metric groups.
    designs : int
        Designs whose results are held together.
    """
    from ..memory import check_fits

    check_fits(designs * analysis_bytes(car, n, analysis),
               f"analysing {designs} design(s) over {n} samples",
               "Use fewer samples (the yield's standard error falls as 1/sqrt(n): 20 000 "
               "samples give +-0.35 %), fewer metric groups (Analysis(groups=...)), or analyse "
               "the samples in slices (samples=) and keep only what you need.")


def analyse(design, car: UncertainCar, n: int | None = None, method: str = "random",
            seed: int = 0, samples: Samples | None = None, analysis: Analysis | None = None,
            chunk_size: int = 2048, levels: int = 5, executor=None,
            progress: bool | None = None) -> RobustResult:
    """Metrics of ``design`` on every sample of ``car`` (see module docstring).

    Parameters
    ----------
    design : DesignResult
        Its controller is closed on each sampled plant (same signal names; plants in
        the design's road form, displacement or velocity).
    car : UncertainCar
        The uncertain car sampled.
    n, method, seed, levels :
        The samples, as :func:`suspctl.uncertain.sample` (ignored with ``samples``).
    samples : Samples, optional
        Given samples instead.
    analysis : Analysis, optional
        What to compute and on which roads (default: every metric group).
    chunk_size : int
        Samples per task; bounds the memory of a chunk (not of the result).
    executor : None, "local", scheduler address or dask.distributed.Client
        Where the chunks run (:func:`suspctl.robustness.run_chunks`).
    progress : bool, optional
        Show a progress bar (default: runs of at least
        :data:`suspctl.robustness.executor.PROGRESS_MIN_CHUNKS` chunks).


    Returns
    -------
    RobustResult

    Raises
    ------
    InvalidRangeError
        Zero samples.
    UnknownNameError
        The controller's sensors or actuators are not signals of the sampled plant.
    """
    analysis = analysis or Analysis()
    job = _job(design, car, analysis)
    chunk_size = positive_count(chunk_size, "samples per chunk")
    if samples is not None:
        if len(samples) == 0:
            raise InvalidRangeError("no samples to analyse")
        if samples.car.names != car.names:
            raise InvalidRangeError(f"the samples are of quantities {samples.car.names}, the "
                                    f"car's are {car.names}; sample this car")
        tasks = [(job, None, None, None, levels, a, a + chunk_size,
                  samples.values[a:a + chunk_size]) for a in range(0, len(samples), chunk_size)]
        method, seed = samples.method, samples.seed
    else:
        total = sample_count(car, n, method, levels)
        check_analysis_memory(car, total, analysis)
        tasks = [(job, total, method, seed, levels, a, min(a + chunk_size, total))
                 for a in range(0, total, chunk_size)]
    values, metrics, fb = _run(job, tasks, executor, progress, f"{design.name}: {method}")
    return RobustResult(design.name, car, values, metrics, method, seed,
                        info={"hinf_fallbacks": fb, "road_form": job.road_form,
                              "performance": job.performance})


def evaluate(design, car: UncertainCar, values, analysis: Analysis | None = None) -> dict:
    """Metrics of ``design`` at given sample rows ``values`` (N, d), in-process.

    Parameters
    ----------
    design : DesignResult
        The design whose controller is closed on each sampled plant.
    car : UncertainCar
        The uncertain car the rows sample.
    values : array_like
        Sample rows (N, d), one column per uncertain quantity (``car.names``).
    analysis : Analysis, optional
        What to compute (default: every metric group).

    Returns
    -------
    dict
        ``{metric: array (N,)}``.
    """
    job = _job(design, car, analysis or Analysis())
    res = _analyse_values(job, np.atleast_2d(np.asarray(values, float)))
    res.pop("_fallbacks")
    return res


def worst_case(design, car: UncertainCar, metric: str, analysis: Analysis | None = None,
               local_search: bool = True, maxfev: int = 80, executor=None,
               chunk_size: int = 256) -> WorstCase:
    """Worst (largest) value of ``metric`` over the uncertainty box.

    Every vertex of the box (and every road class) is evaluated -- on ``executor`` --
    then, from the worst vertex, a bounded pattern search over the continuous
    quantities (in-process; each poll is one batch of ``2 d`` points, at most
    ``maxfev`` evaluations) looks for a worse interior or edge point.  ``how`` says
    which step found the returned value.

    Parameters
    ----------
    design : DesignResult
        The design analysed.
    car : UncertainCar
        The uncertainty box.
    metric : str
        The metric to maximise (:data:`METRICS`).
    analysis : Analysis, optional
        Roads and settings of the metrics (only the metric's group is computed).
    local_search : bool
        Search from the worst vertex (False: vertices only).
    maxfev : int
        Largest number of local-search evaluations.
    executor : None, "local", scheduler address or dask.distributed.Client
        Where the vertices are evaluated (:func:`suspctl.robustness.run_chunks`).
    chunk_size : int
        Vertices per task.
    """
    if metric not in METRICS:
        raise unknown("metric", metric, METRICS)
    needed = tuple(g for g, ms in GROUPS.items() if metric in ms)
    if "stability" in GROUPS and "stability" not in needed:
        needed += ("stability",)  # to say why a worst value is infinite
    analysis = dataclasses.replace(analysis or Analysis(), groups=needed)
    res = analyse(design, car, method="vertices", analysis=analysis, executor=executor,
                  chunk_size=chunk_size, progress=False)
    v = np.where(np.isfinite(res.metrics[metric]), res.metrics[metric], np.inf)
    k = int(np.argmax(v))
    nv = len(res)
    best_row, best = res.values[k].copy(), float(v[k])
    how = f"vertex {k + 1} of {nv}"
    if not np.isfinite(best):
        stable = res.metrics.get("stable")
        if stable is not None and bool(np.asarray(stable)[k]):
            how += " (infinite there although the loop is stable; no local search)"
        else:
            how += " (infinite there: the closed loop is unstable; no local search)"
    evals = nv
    cont = [i for i, d in enumerate(car.dims) if not d.discrete and d.high > d.low]
    if local_search and cont and np.isfinite(best):
        job = _job(design, car, analysis)
        lo = np.array([car.dims[i].low for i in cont])
        hi = np.array([car.dims[i].high for i in cont])
        x = (best_row[cont] - lo) / (hi - lo)  # unit box
        step, polls, moved = 0.25, 0, False
        while step >= 1e-3 and polls < maxfev:
            # poll +-step along every continuous axis, all in one batch
            cand = np.repeat(x[None], 2 * len(cont), axis=0)
            for j in range(len(cont)):
                cand[2 * j, j] += step
                cand[2 * j + 1, j] -= step
            cand = np.unique(np.clip(cand, 0.0, 1.0), axis=0)
            cand = cand[np.any(np.abs(cand - x) > 0, axis=1)]
            rows = np.repeat(best_row[None], len(cand), axis=0)
            rows[:, cont] = lo + cand * (hi - lo)
            val = _analyse_values(job, rows)[metric]
            val = np.where(np.isfinite(val), val, np.inf)
            polls += len(cand)
            j = int(np.argmax(val))
            if val[j] > best * (1 + 1e-9):
                best, x, moved = float(val[j]), cand[j], True
                best_row = rows[j].copy()
            else:
                step /= 2
        evals += polls
        if moved:
            gain = best / float(v[k]) - 1 if v[k] > 0 else float("inf")
            how = (f"local search (batched pattern search, {polls} evaluations) from vertex "
                   f"{k + 1} of {nv}: {gain:+.2%} over the vertex")
        else:
            how += f"; a local search ({polls} evaluations) found nothing worse"
    return WorstCase(metric, best, car.describe(best_row), how, float(v[k]), evals)


def worst_versus(design, car: UncertainCar, quantity: str, metric: str, levels: int = 9,
                 analysis: Analysis | None = None, executor=None) -> tuple:
    """Worst ``metric`` over the vertices of the other quantities, at ``levels``
    values of ``quantity`` spanning its range.  Returns (values, worst) arrays.

    Parameters
    ----------
    design, car
        The design and the uncertainty box, as in :func:`worst_case`.
    quantity : str
        The uncertain quantity swept (one of ``car.names``).
    metric : str
        The metric whose worst (largest) value is taken (:data:`METRICS`).
    levels : int
        Number of evenly spaced values of ``quantity``.
    analysis : Analysis, optional
        Roads and settings of the metrics.
    executor : None, "local", scheduler address or dask.distributed.Client
        Where the batches run.
    """
    if quantity not in car.names:
        raise unknown("uncertain quantity", quantity, car.names)
    j = car.names.index(quantity)
    d = car.dims[j]
    xs = np.linspace(d.low, d.high, levels)
    verts = structured_rows(car, "vertices", 2)
    verts = np.unique(np.delete(verts, j, axis=1), axis=0)
    rows = np.concatenate([np.insert(verts, j, x, axis=1) for x in xs])
    needed = tuple(g for g, ms in GROUPS.items() if metric in ms)
    analysis = dataclasses.replace(analysis or Analysis(), groups=needed)
    res = analyse(design, car, samples=Samples(car, rows, "grid"), analysis=analysis,
                  executor=executor, progress=False)
    v = res.metrics[metric].reshape(levels, -1)
    return xs, v.max(axis=1)
