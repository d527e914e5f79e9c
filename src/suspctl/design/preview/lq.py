"""Discrete LQ-optimal preview control: state feedback plus feed-forward of the road ahead.

Model.  The displacement-form plant ``x' = A x + B_r r + B_f F`` is written, as
:func:`~suspctl.design.lqr.lqr_design` does, in the deviation from the road's static
equilibrium ``x̃ = x + A⁻¹ B_r r`` (element deflections and velocities):

    x̃' = A x̃ + B_f F + G ṙ,   G = A⁻¹ B_r,

so the road enters through its vertical velocity.  With the force held over each
sample (zero-order hold) and the road linear between samples (so ``ṙ`` is constant
over each interval, ``v_k = (r_{k+1} - r_k) / dt``) the exact discretisation is

    x̃(k+1) = A_d x̃(k) + B_d F(k) + G_d v(k)      ([A_d, B_d, G_d] from one expm).

Preview.  A previewed road ``c`` with ``N_c`` samples of preview contributes the
known slopes ``v_c(k), ..., v_c(k + N_c - 1)`` -- the heights ``r_c(k) ... r_c(k + N_c)``
-- as a shift register appended to the state; the slope that enters the register's
last slot is the unknown, zero-mean disturbance (the road beyond the preview is
expected to stay level).  One discrete Riccati equation of the augmented system
(:func:`scipy.linalg.solve_discrete_are`) gives the state gain ``K_x`` (the discrete
LQR's: the register does not change the state block) and the feed-forward gains
``K_i`` of every previewed slope, which equal ``(R + B_dᵀPB_d)⁻¹ B_dᵀ (A_clᵀ)^i P G_d``
and decay as ``ρ(A_cl)^i`` (``ρ`` the spectral radius of the closed loop).

Two sources of preview (``mode``):

* ``"lookahead"``: a sensor sees every wheel's road ``preview`` ahead (a time, or a
  distance at a speed); every road input is previewed by ``N = preview / dt`` samples;
* ``"wheelbase"``: no sensor; the rear wheels meet what the front wheels have just
  met, ``wheelbase / speed`` later (``D`` samples): the front roads are measured,
  not previewed, and each rear road is previewed ``D`` samples from the front's
  record (the controller keeps the last ``D`` front heights in a delay line).

Cost.  Sampled: ``J = Σ_k Σ_i w_i y_i(k)² + Σ_j r_j F_j(k)²`` on the weighted outputs
at the samples, in the same output weights as :func:`~suspctl.design.lqr.lqr_weights`
(so zero preview is :func:`control.dlqr` of ``(A_d, B_d, Q, R, N)``).  Under the road
model "road slope white, constant between samples, variance ``σ²`` per sample and
road" the expected cost per sample is ``σ² tr(Eᵀ P E)`` (:meth:`PreviewDesign.expected_cost`):
every extra previewed sample ``i`` lowers it by ``σ² ‖(R + B_dᵀPB_d)^{1/2} K_i‖²``,
so it never rises with preview and levels off once ``ρ^{2i}`` is small, i.e. after a
few time constants of the slowest closed-loop mode.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg

from ...errors import InfeasibleDesignError
from ...model import as_plant
from ...signals import force_inputs_of, front_of, is_velocity_road
from ...sim import Response, check_time, discretise
from ..lqr import (
    lqr_weights,
    road_displacement_inputs,
    road_invariant_sensors,
    static_road_followers,
)
from .response import MpcResponse

__all__ = ["PreviewModel", "PreviewDesign", "preview_model", "preview_lqr_design",
           "check_sample_time", "simulate_sampled", "PREVIEW_MODES"]

#: Where the preview comes from (see the module docstring).
PREVIEW_MODES = ("lookahead", "wheelbase")


def check_sample_time(plant: control.StateSpace, dt: float) -> None:
    """Refuse a sample time that cannot resolve the car's oscillatory modes.

    A mode ``λ = σ ± jω`` needs at least four samples per period (``ω dt < π/2``) to be
    controlled by a sampled force; a coarser ``dt`` aliases it.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant.
    dt : float
        Sample time [s].

    Raises
    ------
    ValueError
        ``dt`` not finite and positive, or too coarse (names the mode and the largest
        ``dt`` that resolves it).
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r}: must be finite and > 0 [s]")
    lam = np.linalg.eigvals(np.asarray(plant.A, float))
    w = float(np.abs(lam.imag).max()) if lam.size else 0.0
    if w * dt >= np.pi / 2:
        raise ValueError(
            f"dt = {dt:g} s cannot resolve the car's {w / (2 * np.pi):.3g} Hz mode (fewer "
            f"than four samples per period); use dt < {np.pi / 2 / w:.3g} s")


@dataclass(frozen=True)
class PreviewModel:
    """The discrete, preview-augmented design model (see the module docstring).

    Attributes
    ----------
    plant : control.StateSpace
        The continuous displacement-form plant.
    dt : float
        Sample time [s].
    forces : tuple of str
        Actuator inputs, in the order of the force vector.
    roads : tuple of str
        Road-displacement inputs, in the order of ``G_d``'s columns.
    mode : str
        ``"lookahead"`` or ``"wheelbase"``.
    samples : dict
        ``{road: number of previewed slope samples}``.
    source : dict
        ``{road: road whose disturbance feeds its register}`` (itself for a look-ahead
        road; the front road for a wheelbase-previewed rear road).
    Ad, Bd, Gd : numpy.ndarray
        ``x̃(k+1) = Ad x̃ + Bd F + Gd v`` (n×n, n×m, n×nr).
    Q, R, N : numpy.ndarray
        Sampled cost ``x̃ᵀQx̃ + 2x̃ᵀNF + FᵀRF``.
    slots : tuple of (int, int)
        ``(road index, i)`` of each register entry: ``v_road(k + i)``.
    A_aug, B_aug, E_aug, Q_aug, N_aug : numpy.ndarray
        The augmented system ``z(k+1) = A_aug z + B_aug F + E_aug w`` with ``w`` the
        unknown slope of each road, and its cost.
    """

    plant: control.StateSpace
    dt: float
    forces: tuple
    roads: tuple
    mode: str
    samples: dict
    source: dict
    Ad: np.ndarray
    Bd: np.ndarray
    Gd: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    N: np.ndarray
    slots: tuple
    A_aug: np.ndarray
    B_aug: np.ndarray
    E_aug: np.ndarray
    Q_aug: np.ndarray
    N_aug: np.ndarray

    @property
    def n(self) -> int:
        """Number of plant states."""
        return self.Ad.shape[0]

    def slot_values(self, R: np.ndarray, k: int) -> np.ndarray:
        """Register contents at sample ``k`` from the wheel roads ``R`` (nr, T) [m]:
        ``v_c(k + i) = (r_c(k+i+1) - r_c(k+i)) / dt``, the road level after its last
        sample.

        Parameters
        ----------
        R : numpy.ndarray
            Road heights under every wheel by sample (rows in the order of ``roads``) [m].
        k : int
            The current sample.
        """
        T = R.shape[1]
        c, i = self._slot_index
        a, b = np.minimum(k + i, T - 1), np.minimum(k + i + 1, T - 1)
        return (R[c, b] - R[c, a]) / self.dt

    @functools.cached_property
    def _slot_index(self) -> tuple[np.ndarray, np.ndarray]:
        s = np.array(self.slots, dtype=int).reshape(-1, 2)
        return s[:, 0], s[:, 1]


def _pairs_front(roads: list[str]) -> dict[str, str]:
    """``{rear road: front road}`` of a car with rear corners."""
    out = {}
    for r in roads:
        try:
            f = front_of(r)
        except ValueError:
            continue
        if f in roads:
            out[r] = f
    return out


def preview_samples(plant, mode: str, dt: float, preview_time=None, preview_distance=None,
                    speed=None, wheelbase=None) -> tuple[dict, dict, dict]:
    """Number of previewed samples of each road and where its register is fed from.

    Parameters
    ----------
    plant : control.StateSpace
        Displacement-form plant.
    mode : {"lookahead", "wheelbase"}
        Source of the preview.
    dt : float
        Sample time [s].
    preview_time : float, optional
        Look-ahead time [s] (``"lookahead"``).
    preview_distance : float, optional
        Look-ahead distance [m] with ``speed`` (``"lookahead"``).
    speed : float, optional
        Vehicle speed [m/s].
    wheelbase : float, optional
        Front-to-rear axle distance [m] (``"wheelbase"``).

    Returns
    -------
    samples : dict
        ``{road: N_c}``.
    source : dict
        ``{road: road feeding its register}``.
    info : dict
        The preview time actually used and its quantisation [s].
    """
    roads = [plant.input_labels[i] for i in road_displacement_inputs(plant)]
    if mode not in PREVIEW_MODES:
        raise ValueError(f"mode = {mode!r}: must be 'lookahead' (a sensor sees the road "
                         "ahead of every wheel) or 'wheelbase' (the rear wheels are "
                         "previewed by the front)")
    if mode == "lookahead":
        if (preview_time is None) == (preview_distance is None):
            raise ValueError("give exactly one of preview_time [s] or preview_distance [m] "
                             "(with speed [m/s]) for mode='lookahead'")
        if preview_distance is not None:
            if speed is None or not (np.isfinite(speed) and speed > 0):
                raise ValueError(f"preview_distance needs a finite speed > 0 [m/s], got "
                                 f"{speed!r}")
            if not (np.isfinite(preview_distance) and preview_distance >= 0):
                raise ValueError(f"preview_distance = {preview_distance!r}: must be finite "
                                 "and >= 0 [m]")
            preview_time = preview_distance / speed
        if not (np.isfinite(preview_time) and preview_time >= 0):
            raise ValueError(f"preview_time = {preview_time!r}: must be finite and >= 0 [s]")
        N = round(preview_time / dt)
        return ({r: N for r in roads}, {r: r for r in roads},
                {"preview_time_s": N * dt, "requested_preview_s": float(preview_time)})
    if preview_time is not None or preview_distance is not None:
        raise ValueError("mode='wheelbase' takes its preview from the wheelbase and speed; "
                         "do not give preview_time or preview_distance")
    pairs = _pairs_front(roads)
    if not pairs:
        raise ValueError(f"mode='wheelbase' needs a car with front and rear wheels; this "
                         f"plant's roads are {roads} (use mode='lookahead')")
    if wheelbase is None or speed is None or not (np.isfinite(speed) and speed > 0) \
            or not (np.isfinite(wheelbase) and wheelbase > 0):
        raise ValueError(f"mode='wheelbase' needs wheelbase [m] and speed [m/s] (finite, "
                         f"> 0), got wheelbase={wheelbase!r}, speed={speed!r}")
    tau = wheelbase / speed
    D = round(tau / dt)
    if D < 1 or abs(D * dt - tau) > 0.25 * dt:
        raise ValueError(
            f"the wheelbase delay {tau:.4g} s is not resolved by dt = {dt:g} s (nearest "
            f"{D} samples, off by {abs(D * dt - tau):.3g} s); choose dt dividing "
            f"wheelbase/speed, e.g. dt = {tau / max(1, round(tau / dt)):.6g} s")
    samples = {r: 0 for r in roads}
    source = {r: r for r in roads}
    for rear, front in pairs.items():
        samples[rear] = D
        source[rear] = front
    return samples, source, {"preview_time_s": D * dt, "wheelbase_delay_s": tau,
                             "delay_samples": D}


def preview_model(model, weights: dict, force_weight, dt: float, samples: dict,
                  source: dict | None = None, mode: str = "lookahead") -> PreviewModel:
    """The discrete preview-augmented model of a car (module docstring).

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, displacement road input.
    weights : dict
        ``{output: weight}`` [1/(unit)²], as :func:`~suspctl.design.lqr.lqr_weights`.
    force_weight : float or dict
        Weight on each actuator force [1/N²].
    dt : float
        Sample time [s].
    samples : dict
        ``{road: number of previewed slope samples}`` (roads not named: 0).
    source : dict, optional
        ``{road: road whose disturbance feeds its register}`` (default: itself).
    mode : str
        Recorded with the model.

    Returns
    -------
    PreviewModel
    """
    plant = as_plant(model)
    ridx = road_displacement_inputs(plant)
    if not ridx or any(is_velocity_road(n) for n in plant.input_labels):
        raise ValueError("preview design needs a displacement-input plant (inputs road_<c>); "
                         "build it with car_model(params) (road='displacement')")
    forces = force_inputs_of(plant.input_labels)
    if not forces:
        raise ValueError("preview design needs actuator force inputs (force_<c>)")
    check_sample_time(plant, dt)
    bad = static_road_followers(plant, [o for o, w in weights.items() if w > 0], ridx)
    if bad:
        raise ValueError(f"weights on {bad}: these outputs follow a road step statically "
                         "(absolute heights); weight deflections, velocities or "
                         "accelerations")
    roads = [plant.input_labels[i] for i in ridx]
    unknown_roads = set(samples) - set(roads)
    if unknown_roads:
        raise ValueError(f"samples names roads {sorted(unknown_roads)} the plant does not "
                         f"have (roads: {roads})")
    source = dict(source or {})
    fi = [plant.input_labels.index(f) for f in forces]
    A = np.asarray(plant.A, float)
    B = np.asarray(plant.B, float)
    G = np.linalg.solve(A, B[:, ridx])
    Ad, Bz, _ = discretise(A, np.hstack([B[:, fi], G]), dt, "zoh")
    m = len(forces)
    Bd, Gd = Bz[:, :m], Bz[:, m:]
    Q, R, N = lqr_weights(plant, weights, force_weight)
    n, nr = A.shape[0], len(roads)
    slots = tuple((c, i) for c, r in enumerate(roads) for i in range(int(samples.get(r, 0))))
    ns = len(slots)
    pos = {s: n + j for j, s in enumerate(slots)}
    nz = n + ns
    A_aug = np.zeros((nz, nz))
    A_aug[:n, :n] = Ad
    E = np.zeros((nz, nr))
    for c, r in enumerate(roads):
        Nc = int(samples.get(r, 0))
        src = roads.index(source.get(r, r))
        if Nc == 0:
            E[:n, src] += Gd[:, c]
            continue
        A_aug[:n, pos[(c, 0)]] = Gd[:, c]
        for i in range(Nc - 1):
            A_aug[pos[(c, i)], pos[(c, i + 1)]] = 1.0
        E[pos[(c, Nc - 1)], src] = 1.0
    B_aug = np.vstack([Bd, np.zeros((ns, m))])
    Q_aug = np.zeros((nz, nz))
    Q_aug[:n, :n] = Q
    N_aug = np.vstack([N, np.zeros((ns, m))])
    return PreviewModel(plant=plant, dt=float(dt), forces=tuple(forces), roads=tuple(roads),
                        mode=mode, samples={r: int(samples.get(r, 0)) for r in roads},
                        source={r: source.get(r, r) for r in roads}, Ad=Ad, Bd=Bd, Gd=Gd,
                        Q=Q, R=R, N=N, slots=slots, A_aug=A_aug, B_aug=B_aug, E_aug=E,
                        Q_aug=Q_aug, N_aug=N_aug)


def solve_preview(pm: PreviewModel) -> tuple[np.ndarray, np.ndarray]:
    """Gain and Riccati solution of the augmented system.

    Parameters
    ----------
    pm : PreviewModel

    Returns
    -------
    K : numpy.ndarray
        ``F = -K z`` (m × (n + n_slots)).
    P : numpy.ndarray
        The stabilising solution of the discrete Riccati equation.

    Raises
    ------
    InfeasibleDesignError
        No stabilising solution.
    """
    A, B, Q, R, S = pm.A_aug, pm.B_aug, pm.Q_aug, pm.R, pm.N_aug
    try:
        P = scipy.linalg.solve_discrete_are(A, B, Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise InfeasibleDesignError(
            f"the preview Riccati equation has no stabilising solution ({err}); every "
            "unstable mode must be controllable by the forces and seen by a weighted "
            "output") from err
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + S.T)
    return K, P


def _height_map(pm: PreviewModel):
    """Channels of the implemented controller and the linear maps from their windows.

    Each channel is one measured road signal with a delay line: a look-ahead channel
    is the road ``N_c`` samples ahead of wheel ``c`` (window: heights ``k .. k+N_c``);
    a wheelbase channel is a front road measured at its wheel (window ``k-D .. k``).
    Returns the channel names, their line lengths, the window offset of each road's
    current height and a function giving the slot map on the stacked windows.
    """
    roads = list(pm.roads)
    if pm.mode == "lookahead":
        channels = [(f"preview_{r}", r, pm.samples[r]) for r in roads]
        # window of road r: heights r(k) ... r(k+N)
        wheel = {r: (roads.index(r), 0) for r in roads}

        def slot_heights(c, i):
            return (c, i), (c, i + 1)
    else:
        fronts = [r for r in roads if pm.source[r] == r]
        D = max(pm.samples.values())
        channels = [(r, r, D if any(pm.source[q] == r and q != r for q in roads) else 0)
                    for r in fronts]
        idx = {r: j for j, (_, r, _) in enumerate(channels)}
        wheel = {}
        for r in roads:
            f = pm.source[r]
            L = channels[idx[f]][2]
            wheel[r] = (idx[f], L if f == r else L - pm.samples[r])

        def slot_heights(c, i):
            r = roads[c]
            j, off = wheel[r]
            return (j, off + i), (j, off + i + 1)
    return channels, wheel, slot_heights


@dataclass(frozen=True)
class PreviewDesign:
    """A discrete preview LQR: state feedback and feed-forward of the road ahead.

    Attributes
    ----------
    name : str
        The design's name.
    plant : control.StateSpace
        The continuous plant it was designed on.
    model : PreviewModel
        The discrete augmented design model.
    controller : control.StateSpace
        Discrete (``dt``): inputs the sensors (plant outputs) and the measured road
        channels (``preview_road_<c>``, the road ``N`` samples ahead of wheel ``c``;
        or, wheelbase mode, the front roads at their wheels); states the delay lines
        of road heights; outputs the forces.
    closed_loop : control.StateSpace
        Discrete (``dt``) closed loop: inputs the measured road channels, outputs every
        plant output (at the samples) and the forces.
    gains : dict
        ``"K"`` on the augmented state, ``"Kx"`` on ``x̃``, ``"Kv"`` on the register
        (N·s/m per previewed slope), ``"Kv_norm"`` the norm of each sample's gains.
    sensors : tuple of str
        Plant outputs the controller reads.
    actuators : tuple of str
        Force inputs.
    channels : tuple of str
        The controller's road inputs.
    info : dict
        Preview samples, time, Riccati solution, closed-loop eigenvalues.
    timings : dict
        ``"wall_s"`` the whole design.
    """

    name: str
    plant: control.StateSpace
    model: PreviewModel
    controller: control.StateSpace
    closed_loop: control.StateSpace
    gains: dict
    sensors: tuple
    actuators: tuple
    channels: tuple
    info: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        """Sample time [s]."""
        return self.model.dt

    def expected_cost(self, slope_variance: float = 1.0) -> float:
        """Expected cost per sample under white road slope (see the module docstring).

        Parameters
        ----------
        slope_variance : float
            Variance of each road's mean slope per sample ``v`` [m²/s²] (for a road
            whose vertical velocity is white with two-sided PSD ``S`` [m²/s]: ``S / dt``).

        Returns
        -------
        float
            ``σ² tr(Eᵀ P E)``.
        """
        P, E = self.info["riccati"], self.model.E_aug
        return float(slope_variance * np.trace(E.T @ P @ E))

    def close(self, plant) -> control.StateSpace:
        """The same controller on another plant with the same signals (discretised at
        ``dt``, force held, road linear between samples).

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            Continuous displacement-form plant with the design's sensors and forces.

        Returns
        -------
        control.StateSpace
            Discrete closed loop (inputs the road channels).
        """
        return _closed_loop(as_plant(plant), self, name=f"{self.name}_closed")

    def road_samples(self, road, t, **road_kwargs) -> np.ndarray:
        """Heights under every wheel at ``t`` and ``N`` samples beyond (nr, T + N) [m].

        Parameters
        ----------
        road : Profile or dict
            Road profile (mapped with ``road_kwargs``) or ``{road: samples}`` at ``t``
            (held level beyond the last sample).
        t : numpy.ndarray
            Times [s], spaced by ``dt``.
        **road_kwargs
            ``speed``, ``wheelbase``... of :func:`suspctl.roads.road_inputs`.
        """
        from ...roads import Profile

        t, dt = check_time(t)
        if abs(dt - self.dt) > 1e-9 * self.dt:
            raise ValueError(f"t is spaced by {dt:g} s but the design samples at "
                             f"{self.dt:g} s; use suspctl.sim.time_vector(duration, {self.dt:g})")
        extra = max(self.model.samples.values()) + 1
        te = t[0] + self.dt * np.arange(t.size + extra)
        roads = list(self.model.roads)
        if isinstance(road, Profile):
            if self.model.mode == "wheelbase" and "wheelbase" not in road_kwargs \
                    and "delay" not in road_kwargs:
                road_kwargs = {**road_kwargs, "delay": self.info["preview_time_s"]}
            return _heights(roads, te, road, road_kwargs).copy()
        R = np.zeros((len(roads), te.size))
        for k, v in dict(road).items():
            if k not in roads:
                from ...errors import unknown

                raise unknown("road input", k, roads)
            v = np.broadcast_to(np.asarray(v, float), t.shape)
            R[roads.index(k), :t.size] = v
            R[roads.index(k), t.size:] = v[-1]
        return R

    def simulate(self, road, t, substeps: int = 1, **road_kwargs) -> Response:
        """Closed-loop response on a road, at the samples (or at ``substeps`` plant
        steps per sample, :func:`simulate_sampled`).

        Parameters
        ----------
        road : Profile or dict
            Road profile or ``{road: samples}`` under the wheels.
        t : numpy.ndarray
            Times [s], spaced by the design's ``dt``.
        substeps : int
            1: the discrete closed loop at the samples; more: the plant integrated
            at ``dt / substeps`` on the road itself, the controller sampled.
        **road_kwargs
            Road options (``speed`` [m/s], ``wheelbase`` [m]...).

        Returns
        -------
        Response
            Every plant output and force; inputs the road channels (``substeps >
            1``: the road heights under the wheels at the plant's steps).
        """
        if isinstance(substeps, bool) or substeps != 1:  # (simulate_sampled refuses a bool)
            K = self.gains["K"]
            return simulate_sampled(self, lambda x, v, r: (-K @ np.concatenate([x, v]), None),
                                    road, t, substeps, **road_kwargs)
        t = np.asarray(t, float)
        R = self.road_samples(road, t, **road_kwargs)
        return simulate_closed_loop(self, self.closed_loop, R, t)


def simulate_sampled(design: PreviewDesign, law, road, t, substeps: int = 1,
                     **road_kwargs) -> Response:
    """A sampled controller on the continuous car: the force is computed at the
    samples ``t`` (from the true state and the previewed road samples) and held, the
    plant integrated exactly at ``dt / substeps`` on the road heights at those finer
    steps (linear between them), so a road feature shorter than a few samples still
    reaches the wheels as it is.

    Parameters
    ----------
    design : PreviewDesign
        The design whose model (plant, roads, preview, ``dt``) the run uses.
    law : callable
        ``law(x_dev, slots, heights) -> (force, record)``: the force [N] at a sample
        from the state's deviation from the road's static equilibrium, the register
        (previewed slopes [m/s]) and the heights under the wheels [m]; ``record`` a dict
        (``solve_s``, ``cpu_s``, ``iterations``, ``fallback``, ``status``) or None.
    road : Profile or dict
        Road profile (with ``road_kwargs``) or ``{road: samples at t}`` (then linear
        between the samples for the plant too).
    t : numpy.ndarray
        Controller sample times [s], spaced by ``dt``.
    substeps : int
        Plant steps per sample (>= 1).
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``delay`` [s]... of
        :func:`suspctl.roads.road_inputs`.

    Returns
    -------
    MpcResponse
        Plant outputs and forces at every plant step (``(T - 1) substeps + 1`` times);
        ``solve_times``, ``cpu_times``, ``iterations`` per sample and ``events`` from
        the records; ``before_update`` the outputs at each sample with the force
        held until then (zero before the first sample).

    Raises
    ------
    ValueError
        ``substeps`` not an integer >= 1.
    """
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) \
            or substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be an integer >= 1")
    pm = design.model
    dt = pm.dt
    t = np.asarray(t, float)
    R = design.road_samples(road, t, **road_kwargs)
    T = t.size
    h = dt / substeps
    nf = (T - 1) * substeps + 1
    te, Rf = fine_road(design, road, t, substeps, R, **road_kwargs)
    roads = list(pm.roads)
    plant = design.plant
    A, B, C, Dm = (np.asarray(x, float) for x in (plant.A, plant.B, plant.C, plant.D))
    ri = [plant.input_labels.index(r) for r in roads]
    fi = [plant.input_labels.index(f) for f in pm.forces]
    G = np.linalg.solve(A, B[:, ri])
    Ad, Bd0, Bd1 = discretise(A, B[:, ri], h, "foh")
    _, Bf, _ = discretise(A, B[:, fi], h, "zoh")
    m = len(fi)
    Cr, Cf = Dm[:, ri], Dm[:, fi]
    n, S = A.shape[0], substeps
    # within sample k the force is held: after i steps the state is
    # Ad^i x_k + Σ_{l<i} Ad^(i-1-l) W_l + (Σ_{l<i} Ad^l) Bf F_k, W_l the road's part of
    # step l; the road's part is accumulated for every sample at once
    W = (Bd0 @ Rf[:, :T * S] + Bd1 @ Rf[:, 1:T * S + 1]).T.reshape(T, S, n)
    Pw = np.empty((S + 1, n, n))
    Qc = np.empty((S + 1, n, n))
    Pw[0], Qc[0] = np.eye(n), np.zeros((n, n))
    Yr = np.zeros((T, S + 1, n))
    for i in range(S):
        Pw[i + 1] = Ad @ Pw[i]
        Qc[i + 1] = Qc[i] + Pw[i]
        Yr[:, i + 1] = Yr[:, i] @ Ad.T + W[:, i]
    QB = Qc @ Bf  # (S + 1, n, m)
    x = -G @ Rf[:, 0]
    Xs = np.zeros((T, n))
    Fk = np.zeros((T, m))
    times, cpus, iters, events = np.zeros(T), np.zeros(T), np.zeros(T, int), []
    for k in range(T):
        F, rec = law(x + G @ Rf[:, k * S], pm.slot_values(R, k), R[:, k])
        F = np.asarray(F, float)
        if rec:
            times[k], cpus[k], iters[k] = rec["solve_s"], rec["cpu_s"], rec["iterations"]
            if rec["fallback"]:
                events.append({"t": float(t[k]), "status": rec["status"],
                               "applied": F.tolist(), "fallback": rec["fallback"]})
        Xs[k], Fk[k] = x, F
        x = Pw[S] @ x + Yr[k, S] + QB[S] @ F
    X = (np.einsum("ijk,tk->tij", Pw[:S], Xs) + Yr[:, :S]
         + np.einsum("ijk,tk->tij", QB[:S], Fk)).reshape(T * S, n)[:nf].T
    Fs = np.repeat(Fk, S, axis=0)[:nf].T
    Y = np.vstack([C @ X + Cr @ Rf[:, :nf] + Cf @ Fs, Fs])
    Fprev = np.vstack([np.zeros((1, m)), Fk[:-1]]).T  # the force held up to each sample
    Yb = np.vstack([C @ Xs.T + Cr @ Rf[:, :T * S:S] + Cf @ Fprev, Fprev])
    if not np.all(np.isfinite(Y)):
        from ...errors import SimulationDivergedError

        raise SimulationDivergedError(f"the sampled loop of {design.name!r} diverged")
    return MpcResponse(te[:nf], Y, tuple(plant.output_labels) + tuple(pm.forces),
                       Rf[:, :nf], tuple(roads), design.name, x, solve_times=times,
                       cpu_times=cpus, iterations=iters, events=events, before_update=Yb)


_HEIGHTS: dict = {}  # a few road evaluations (a tuning runs the same road many times)


def _heights(roads: list, te: np.ndarray, road, road_kwargs: dict) -> np.ndarray:
    """``road_inputs`` of ``roads`` at ``te`` as an (nr, te.size) read-only array, kept
    for the last few (road, times, options)."""
    from ...roads import road_inputs

    try:
        key = (tuple(roads), road, float(te[0]), float(te[-1]), te.size,
               tuple(sorted(road_kwargs.items())))
        hash(key)
    except TypeError:  # an unhashable road or option: no cache
        key = None
    if key is not None and key in _HEIGHTS:
        return _HEIGHTS[key]
    sig = road_inputs(roads, te, road, **road_kwargs)
    out = np.array([sig[r] for r in roads])
    out.flags.writeable = False
    if key is not None:
        if len(_HEIGHTS) >= 16:
            _HEIGHTS.pop(next(iter(_HEIGHTS)))
        _HEIGHTS[key] = out
    return out


def fine_road(design: PreviewDesign, road, t, substeps: int, R: np.ndarray,
              **road_kwargs) -> tuple[np.ndarray, np.ndarray]:
    """Road heights under the wheels at ``substeps`` steps per sample, up to one
    sample beyond the last: the profile itself, or the samples ``R`` linear between them.

    Parameters
    ----------
    design : PreviewDesign
        Its roads, ``dt`` and preview mode.
    road : Profile or dict
        The road (as :meth:`PreviewDesign.road_samples`).
    t : numpy.ndarray
        Sample times [s].
    substeps : int
        Steps per sample.
    R : numpy.ndarray
        ``design.road_samples(road, t, ...)`` (used when ``road`` is not a profile).
    **road_kwargs
        Road options of :func:`suspctl.roads.road_inputs`.

    Returns
    -------
    te : numpy.ndarray
        The times (T substeps + 1,) [s].
    Rf : numpy.ndarray
        Heights (nr, te.size) [m].
    """
    from ...roads import Profile

    pm = design.model
    h = pm.dt / substeps
    te = t[0] + h * np.arange(t.size * substeps + 1)
    roads = list(pm.roads)
    if isinstance(road, Profile):
        kw = dict(road_kwargs)
        if pm.mode == "wheelbase" and "wheelbase" not in kw and "delay" not in kw:
            kw["delay"] = design.info["preview_time_s"]
        return te, _heights(roads, te, road, kw)
    ts = t[0] + pm.dt * np.arange(R.shape[1])
    return te, np.array([np.interp(te, ts, row) for row in R])


def channel_inputs(design: PreviewDesign, R: np.ndarray, T: int) -> tuple[np.ndarray, np.ndarray]:
    """Road channel inputs (n_ch, T) and the delay lines' initial state from wheel roads.

    Parameters
    ----------
    design : PreviewDesign
    R : numpy.ndarray
        Heights under every wheel (nr, >= T + N) [m].
    T : int
        Number of samples.
    """
    pm = design.model
    roads = list(pm.roads)
    channels, _wheel, _ = _height_map(pm)
    U = np.zeros((len(channels), T))
    x0 = []
    for j, (_name, r, L) in enumerate(channels):
        c = roads.index(r)
        if pm.mode == "lookahead":
            U[j] = R[c, L:L + T]
            x0.extend(R[c, :L])
        else:  # front road at its wheel; the line holds its last L heights (level road before)
            U[j] = R[c, :T]
            x0.extend([R[c, 0]] * L)
    return U, np.array(x0)


def simulate_closed_loop(design: PreviewDesign, loop: control.StateSpace, R, t) -> Response:
    """Run a discrete preview closed loop from rest on the road's initial level.

    Parameters
    ----------
    design : PreviewDesign
    loop : control.StateSpace
        ``design.closed_loop`` or ``design.close(plant)``.
    R : numpy.ndarray
        Heights under every wheel (nr, >= T + N) [m].
    t : numpy.ndarray
        Times [s].
    """
    T = t.size
    U, h0 = channel_inputs(design, R, T)
    n = loop.nstates - h0.size
    plant = design.plant
    # start at the static equilibrium of the initial road: x = -A⁻¹ B_r r0, ξ = x - Bd1 r0
    ridx = road_displacement_inputs(plant)
    A, B = np.asarray(plant.A, float), np.asarray(plant.B, float)
    r0 = R[:, 0]
    x_eq = -np.linalg.solve(A, B[:, ridx] @ r0)
    _, _, Bd1 = discretise(A, B[:, ridx], design.dt, "foh")
    xi0 = x_eq - Bd1 @ r0
    X0 = np.concatenate([xi0, h0]) if n == xi0.size else np.zeros(loop.nstates)
    res = control.forced_response(loop, T=t - t[0], U=U, X0=X0)
    return Response(t, np.asarray(res.outputs).reshape(loop.noutputs, T),
                    tuple(loop.output_labels), U, tuple(loop.input_labels), loop.name,
                    np.asarray(res.states)[:, -1])


def _closed_loop(plant: control.StateSpace, design: PreviewDesign, name: str) -> control.StateSpace:
    """Discrete closed loop of ``design``'s controller on ``plant`` (module docstring):
    states ``[ξ, delay lines]`` with ``ξ = x - B_d1 r`` (first-order-hold road),
    inputs the road channels."""
    from ...errors import UnknownNameError

    pm = design.model
    missing = [s for s in design.sensors if s not in plant.output_labels]
    missing += [a for a in design.actuators if a not in plant.input_labels]
    missing += [r for r in pm.roads if r not in plant.input_labels]
    if missing:
        raise UnknownNameError(f"design {design.name!r} cannot be closed on plant "
                               f"{plant.name!r}: it lacks {missing}")
    dt = pm.dt
    A, B, C, D = (np.asarray(x, float) for x in (plant.A, plant.B, plant.C, plant.D))
    n = A.shape[0]
    ri = [plant.input_labels.index(r) for r in pm.roads]
    fi = [plant.input_labels.index(f) for f in pm.forces]
    Ad, Bd0, Bd1 = discretise(A, B[:, ri], dt, "foh")
    _, Bf, _ = discretise(A, B[:, fi], dt, "zoh")
    Gam = Ad @ Bd1 + Bd0
    channels, wheel, slot_heights = _height_map(pm)
    lens = [L for _, _, L in channels]
    nh = sum(lens)
    nch = len(channels)
    # signal vector σ = [ξ (n), lines (nh), channel inputs (nch)]
    ns = n + nh + nch
    line_start = np.cumsum([0] + lens[:-1]).tolist()

    def height(j, pos):  # row selecting window entry pos of channel j from σ
        row = np.zeros(ns)
        if pos < lens[j]:
            row[n + line_start[j] + pos] = 1.0
        else:
            row[n + nh + j] = 1.0
        return row

    Rk = np.array([height(*wheel[r]) for r in pm.roads])  # current wheel heights
    V = np.zeros((len(pm.slots), ns))
    for s, (c, i) in enumerate(pm.slots):
        a, b = slot_heights(c, i)
        V[s] = (height(*b) - height(*a)) / dt
    Xm = np.zeros((n, ns))
    Xm[:, :n] = np.eye(n)
    Xm += Bd1 @ Rk  # x = ξ + Bd1 r_k
    si = [plant.output_labels.index(s) for s in design.sensors]
    Ys = C[si] @ Xm + D[np.ix_(si, ri)] @ Rk
    M = design.info["sensor_map"]
    K = design.gains["K"]
    U = -K[:, :n] @ (M @ Ys) - K[:, n:] @ V  # force as a map of σ
    Y = C @ Xm + D[:, ri] @ Rk + D[:, fi] @ U
    nxt = np.zeros((n + nh, ns))
    nxt[:n] = Ad @ Xm[:, :] - Ad @ (Bd1 @ Rk) + Gam @ Rk + Bf @ U
    for j, L in enumerate(lens):
        for p in range(L):
            nxt[n + line_start[j] + p] = height(j, p + 1)
    Acl, Bcl = nxt[:, :n + nh], nxt[:, n + nh:]
    Ccl = np.vstack([Y, U])[:, :n + nh]
    Dcl = np.vstack([Y, U])[:, n + nh:]
    states = [f"xi_{s}" for s in plant.state_labels] + [
        f"line_{ch}_{p}" for (ch, _, L) in channels for p in range(L)]
    return control.ss(Acl, Bcl, Ccl, Dcl, dt, inputs=[ch for ch, _, _ in channels],
                      outputs=list(plant.output_labels) + list(pm.forces), states=states,
                      name=name)


def _controller(design_parts: dict, pm: PreviewModel, name: str) -> control.StateSpace:
    """Discrete controller: states the delay lines, inputs sensors + channels."""
    channels, _wheel, slot_heights = _height_map(pm)
    sensors, M, K = design_parts["sensors"], design_parts["M"], design_parts["K"]
    n = pm.n
    lens = [L for _, _, L in channels]
    nh, nch, nsens = sum(lens), len(channels), len(sensors)
    line_start = np.cumsum([0] + lens[:-1]).tolist()
    ns = nh + nsens + nch  # σ = [lines, sensors, channels]

    def height(j, pos):
        row = np.zeros(ns)
        if pos < lens[j]:
            row[line_start[j] + pos] = 1.0
        else:
            row[nh + nsens + j] = 1.0
        return row

    V = np.zeros((len(pm.slots), ns))
    for s, (c, i) in enumerate(pm.slots):
        a, b = slot_heights(c, i)
        V[s] = (height(*b) - height(*a)) / pm.dt
    Ysel = np.zeros((nsens, ns))
    Ysel[:, nh:nh + nsens] = np.eye(nsens)
    U = -K[:, :n] @ M @ Ysel - K[:, n:] @ V
    nxt = np.zeros((nh, ns))
    for j, L in enumerate(lens):
        for p in range(L):
            nxt[line_start[j] + p] = height(j, p + 1)
    return control.ss(nxt[:, :nh], nxt[:, nh:], U[:, :nh], U[:, nh:], pm.dt,
                      inputs=list(sensors) + [ch for ch, _, _ in channels],
                      outputs=list(pm.forces),
                      states=[f"line_{ch}_{p}" for (ch, _, L) in channels for p in range(L)],
                      name=name)


def preview_lqr_design(model, weights: dict, force_weight=1e-8, dt: float = 0.01, *,
                       preview_time: float | None = None,
                       preview_distance: float | None = None, speed: float | None = None,
                       mode: str = "lookahead", name: str | None = None) -> PreviewDesign:
    """Discrete LQ-optimal preview control of any car (module docstring).

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car (displacement road input); a bare plant needs no geometry unless
        ``mode="wheelbase"`` (then give a :class:`~suspctl.model.CarModel`).
    weights : dict
        ``{output: weight}`` [1/(unit of the output)²] on the sampled outputs.
    force_weight : float or dict
        Weight on each actuator force [1/N²].
    dt : float
        Sample time [s]; must resolve the car's modes (:func:`check_sample_time`).
    preview_time : float, optional
        Look-ahead time [s] (``mode="lookahead"``; 0 gives the discrete LQR).
    preview_distance : float, optional
        Look-ahead distance [m] (with ``speed``), instead of ``preview_time``.
    speed : float, optional
        Vehicle speed [m/s] (for ``preview_distance`` and ``mode="wheelbase"``).
    mode : {"lookahead", "wheelbase"}
        A sensor previewing every wheel, or the front wheels previewing the rear.
    name : str, optional
        Default ``"preview"`` / ``"wheelbase_preview"``.

    Returns
    -------
    PreviewDesign

    Raises
    ------
    InfeasibleDesignError
        The augmented Riccati equation has no stabilising solution.
    ValueError
        Bad preview, sample time or weights (each names the fix).
    """
    start = time.perf_counter()
    plant = as_plant(model)
    wheelbase = None
    if mode == "wheelbase":
        from ...model import CarModel

        params = model.params if isinstance(model, CarModel) else None
        wheelbase = getattr(params, "wheelbase", None)
        if params is not None and wheelbase is None:
            raise ValueError(f"mode='wheelbase' needs a car with front and rear wheels; "
                             f"{type(params).__name__} has none (use mode='lookahead')")
        if wheelbase is None:
            raise TypeError("mode='wheelbase' needs the car's geometry: pass "
                            "car_model(params) of a car with front and rear axles")
    check_sample_time(plant, dt)
    samples, source, pinfo = preview_samples(plant, mode, dt, preview_time, preview_distance,
                                             speed, wheelbase)
    pm = preview_model(plant, weights, force_weight, dt, samples, source, mode)
    t0 = time.perf_counter()
    K, P = solve_preview(pm)
    t_riccati = time.perf_counter() - t0
    sensors, M = road_invariant_sensors(plant)
    n = pm.n
    Acl = pm.Ad - pm.Bd @ K[:, :n]
    eig = np.linalg.eigvals(Acl)
    rho = float(np.abs(eig).max())
    if rho >= 1.0:
        raise InfeasibleDesignError(f"the preview LQR loop is not stable (spectral radius "
                                    f"{rho:.6g}); raise the force weight or change weights")
    Kv = K[:, n:]
    norms = []
    for c, r in enumerate(pm.roads):
        for i in range(pm.samples[r]):
            j = pm.slots.index((c, i))
            norms.append((r, i, float(np.linalg.norm(Kv[:, j]))))
    name = name or ("preview" if mode == "lookahead" else "wheelbase_preview")
    ctrl = _controller({"sensors": sensors, "M": M, "K": K}, pm, name)
    channels = tuple(ctrl.input_labels[len(sensors):])
    info = {"mode": mode, "samples": dict(pm.samples), "source": dict(pm.source), **pinfo,
            "weights": dict(weights), "force_weight": force_weight, "riccati": P,
            "sensor_map": M, "closed_loop_eigenvalues": eig.tolist(),
            "spectral_radius": rho,
            "slowest_time_constant_s": float(-dt / np.log(rho)) if rho > 0 else 0.0}
    gains = {"K": K, "Kx": K[:, :n], "Kv": Kv, "Kv_norm": norms}
    design = PreviewDesign(name=name, plant=plant, model=pm, controller=ctrl,
                           closed_loop=None, gains=gains, sensors=tuple(sensors),
                           actuators=tuple(pm.forces), channels=channels, info=info)
    loop = _closed_loop(plant, design, name=f"{name}_closed")
    object.__setattr__(design, "closed_loop", loop)
    object.__setattr__(design, "timings", {"riccati_s": t_riccati,
                                           "wall_s": time.perf_counter() - start})
    return design

