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
``K_i`` of every previewed slope.  With ``H = R + B_dᵀPB_d`` and ``A_cl = A_d - B_d K_x``
they are ``K_0 = H⁻¹(B_dᵀPG_d + N_vFᵀ)`` and ``K_i = H⁻¹B_dᵀ(A_clᵀ)^(i-1) p`` with
``p = A_clᵀPG_d + Q_xv - K_xᵀN_vFᵀ`` (``Q_xv``, ``N_vF``: the cost's road-slope terms,
below), so they decay as ``ρ(A_cl)^i`` (``ρ`` the spectral radius of the closed loop).

Two sources of preview (``mode``):

* ``"lookahead"``: a sensor sees every wheel's road ``preview`` ahead (a time, or a
  distance at a speed); every road input is previewed by ``N = preview / dt`` samples;
* ``"wheelbase"``: no sensor; the rear wheels meet what the front wheels have just
  met, ``wheelbase / speed`` later (``D`` samples): the front roads are measured,
  not previewed, and each rear road is previewed ``D`` samples from the front's
  record (the controller keeps the last ``D`` front heights in a delay line).

Cost.  The continuous cost ``Σ_i w_i y_i² + Σ_j r_j F_j²``, in the same output weights
as :func:`~suspctl.design.lqr.lqr_weights`, integrated over each sample with the force
held and the road linear (:func:`~suspctl.design.preview.model.sample_cost`, Van
Loan's method, as MATLAB's ``lqrd``) and divided by ``dt``: the per-sample cost
``x̃ᵀQx̃ + 2x̃ᵀNF + FᵀRF`` (so zero preview is :func:`control.dlqr` of
``(A_d, B_d, Q, R, N)``).  Weighting the outputs at the sample instants alone would let
a comfort-weighted design null the held force's body acceleration at the samples and
leave it large between them.  The road's slope within each sample drives the car
between the samples too, so the cost has its cross terms with the state and the force
(``2x̃ᵀQ_xv v + 2vᵀN_vF F + vᵀQ_vv v``, same integral): for a previewed road the current
slope is known and they enter the preview gains.  Under the road
model "road slope white, constant between samples, variance ``σ²`` per sample and
road" the expected cost per sample is ``σ² tr(Eᵀ P E)``, plus ``σ² Q_vv`` of each road
with no preview (:meth:`PreviewDesign.expected_cost`):
every extra previewed sample ``i`` lowers it by ``σ² ‖(R + B_dᵀPB_d)^{1/2} K_i‖²``,
so it never rises with preview and levels off once ``ρ^{2i}`` is small, i.e. after a
few time constants of the slowest closed-loop mode.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np

from ...errors import InfeasibleDesignError
from ...model import as_plant
from ...sim import Response, check_time, discretise
from ..lqr import (
    road_invariant_sensors,
)
from .model import (
    PREVIEW_MODES,
    PreviewModel,
    _height_map,
    check_sample_time,
    preview_model,
    preview_samples,
    solve_preview,
)
from .simulate import _heights, simulate_closed_loop, simulate_sampled

__all__ = ["PreviewModel", "PreviewDesign", "preview_model", "preview_lqr_design",
           "check_sample_time", "simulate_sampled", "PREVIEW_MODES"]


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
        """Expected cost per sample under white road slope (see the module docstring),
        each road's slope independent of the others' (for two tracks that are the same
        road the left/right cross terms of ``Q_vv`` would add to it; the gains do not
        depend on the road model).

        Parameters
        ----------
        slope_variance : float
            Variance of each road's mean slope per sample ``v`` [m²/s²] (for a road
            whose vertical velocity is white with two-sided PSD ``S`` [m²/s]: ``S / dt``).

        Returns
        -------
        float
            ``σ² (tr(Eᵀ P E) + Σ Q_vv[c, c])``, the sum over the roads with no
            preview (whose slope in the current sample is unknown when the force is
            chosen: only its own square has a mean).
        """
        pm = self.model
        P, E = self.info["riccati"], pm.E_aug
        unseen = [c for c, r in enumerate(pm.roads) if pm.samples[r] == 0]
        return float(slope_variance * (np.trace(E.T @ P @ E)
                                       + sum(pm.Q_vv[c, c] for c in unseen)))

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

    def simulate(self, road, t, substeps: int = 1, computation_delay: int = 0,
                 **road_kwargs) -> Response:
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
        computation_delay : int
            Computation delay [samples]: the force computed at a sample acts that many
            samples later (zero force until the first one acts); the same gains, not a
            design for the delay.  With a delay the car is always integrated on the road
            itself (:func:`simulate_sampled`).
        **road_kwargs
            Road options (``speed`` [m/s], ``wheelbase`` [m], ``delay`` [s] of the rear
            road...).

        Returns
        -------
        Response
            Every plant output and force (the force acting); inputs the road channels
            (``substeps > 1`` or a delay: the road heights under the wheels at the
            plant's steps).

        Raises
        ------
        ValueError
            A computation delay that is no whole number of samples >= 0.
        """
        late = computation_delay
        if isinstance(late, bool) or not isinstance(late, (int, np.integer)) or late < 0:
            raise ValueError(f"computation_delay = {late!r}: give a whole number of samples "
                             ">= 0")
        if late or isinstance(substeps, bool) or substeps != 1:  # (bool: refused there)
            K = self.gains["K"]
            waiting = [np.zeros(len(self.actuators))] * int(late)

            def law(x, v, r):
                waiting.append(-K @ np.concatenate([x, v]))
                return waiting.pop(0), None

            return simulate_sampled(self, law, road, t, substeps, **road_kwargs)
        t = np.asarray(t, float)
        R = self.road_samples(road, t, **road_kwargs)
        return simulate_closed_loop(self, self.closed_loop, R, t)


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

