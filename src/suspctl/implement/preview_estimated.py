"""A preview design fed by what a car measures: a discrete Kalman filter at its rate.

A preview LQR (:func:`suspctl.design.preview.preview_lqr_design`) feeds back the car's
deviation from the road's static equilibrium ``x̃`` (deflections and velocities, of
which a car measures the travel only) and feeds forward the road ahead.
:func:`estimated_preview_design` puts a discrete steady-state Kalman filter in front
of its state feedback, designed at the design's own sample time on its own model:

    x̃(k+1) = A_d x̃(k) + B_d F(k) + G_d v(k),        (the design's model)
    y(k)   = C_m x̃(k) + G0_m r(k) + D_mu F(k-1) + noise,

with ``y`` the measured sensors (:mod:`~suspctl.implement.sensors`) at the sample,
read with the force held until then, ``r(k)`` the heights under the wheels and
``G0_m`` the sensors' static response to them (a full car's travel sees the road warp
statically).  The controller already knows, from its delay lines, the height under a
wheel and its current slope wherever it has preview (in ``"wheelbase"`` mode the
front heights are measured at their wheels, so every height is known): the filter
takes them as *known inputs*.  Unknown to it are

* the current slope of every road the design does not preview (the front roads in
  ``"wheelbase"`` mode, every road of an LQR without preview): white, of variance
  ``q / dt`` per sample, ``q`` the ISO 8608 road-velocity intensity of
  :class:`~suspctl.implement.RoadModel` (the design's own road model: slope constant
  over each sample);
* the height under a wheel with no preview (an LQR without preview): where the sensors
  see it statically (a full car's travel sees the warp) its seen combinations
  ``ρ = Qᵀ r`` are added to the filter's state as random walks driven by the same
  slopes, ``ρ(k+1) = ρ(k) + dt Qᵀ v(k)`` (as :func:`~suspctl.implement.estimated_design`
  does in continuous time); the rest no sensor sees and the state feedback does not
  need (it feeds back ``x̃``);
* the error of each previewed slope: white, of variance ``preview_error² q / dt``
  (an assumption, default 10 % of the road's slope in RMS: a preview sensor's and the
  model's error).  Its static effect on travel is not modelled.

Each sensor's white noise of intensity ``V`` is read as variance ``V / dt`` (as
:func:`~suspctl.implement.sampled_estimated_design`).  :func:`control.dlqe` gives the
a-priori covariance; the estimate is corrected by the sample of ``t_k`` (current
estimator, gain ``M = P C_mᵀ (C_m P C_mᵀ + R_d)⁻¹``) before the force is computed
from it, and predicted with the force computed and the known slopes.

The result keeps the design's protocol for the discrete designs of suspctl: its
``controller`` (discrete, ``dt``) reads the sensors and the design's road channels and
is what :func:`~suspctl.implement.disk_margins` breaks and
:func:`~suspctl.implement.export_design` exports; :meth:`EstimatedPreviewDesign.simulate`
runs it on the continuous car.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np

from ..design.lqr import road_dc_gain, road_displacement_inputs
from ..design.preview.model import register_maps
from ..design.preview.simulate import channel_inputs, simulate_sampled
from ..errors import InvalidNoiseError, UnknownNameError, UnobservableError
from ..sim import Response
from .estimator import RoadModel, checked_road_model
from .sensors import sensors_of, with_sensor_outputs

__all__ = ["EstimatedPreviewDesign", "estimated_preview_design", "DEFAULT_PREVIEW_ERROR"]

#: Default RMS error of a previewed road slope, as a fraction of the road's (an
#: assumption: stated in the report).
DEFAULT_PREVIEW_ERROR = 0.1


@dataclass(frozen=True)
class EstimatedPreviewDesign:
    """A preview design's controller fed by a discrete Kalman filter on sensors.

    Attributes
    ----------
    name : str
        The design's name (``"<ideal>_est"`` by default).
    ideal : PreviewDesign
        The design whose state feedback and road feed-forward are fed the estimate.
    plant : control.StateSpace
        The continuous car (the ideal's).
    controller : control.StateSpace
        Discrete (``dt``): inputs the measured sensors, then the ideal's road
        channels; outputs the forces [N]; states the a-priori estimate
        ``est_<state>_dev`` of ``x̃`` and ``est_road_static_<j>`` of the unknown road
        heights' seen combinations, the force it computed last (``held_<force>``) and
        the ideal's road delay lines.
    sensors : tuple of str
        The measured sensors.
    actuators : tuple of str
        Force inputs.
    channels : tuple of str
        The road channels (the ideal's), from outside the loop.
    gains : dict
        ``"M"`` the current-estimate gain, ``"P"`` the a-priori error covariance,
        and the ideal's ``"K"``, ``"Kx"``, ``"Kv"``.
    info : dict
        ``"estimator"`` (method, road, preview error, known and unknown slopes, known
        heights, number of road states, the filter's eigenvalues and spectral radius,
        notes), ``"measurement"`` (the filter's model of the sensors: ``Cm``, ``G0m``,
        ``Dmu``, ``Q``), ``"sensors"`` (name, unit, noise density), ``"ideal"``,
        ``"ideal_sensors"``.
    timings : dict
        ``"wall_s"`` the whole design.
    """

    name: str
    ideal: object
    plant: control.StateSpace
    controller: control.StateSpace
    sensors: tuple
    actuators: tuple
    channels: tuple
    gains: dict
    info: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        """Sample time [s]."""
        return self.ideal.dt

    def simulate(self, road, t, substeps: int = 1, **road_kwargs) -> Response:
        """The estimated controller on the continuous car, noise-free sensors (the
        estimator's dynamics are what it costs here, not its noise).

        The sensors are read at each sample from the car's state, the road under the
        wheels and the force held until then; the controller (:attr:`controller`)
        computes the force, held until the next sample
        (:func:`~suspctl.design.preview.simulate_sampled`).

        Parameters
        ----------
        road : Profile or dict
            Road profile or ``{road: samples}`` under the wheels (as
            :meth:`PreviewDesign.simulate`).
        t : numpy.ndarray
            Times [s], spaced by ``dt``.
        substeps : int
            Plant steps per sample (the car integrated on the road itself).
        **road_kwargs
            ``speed`` [m/s], ``wheelbase`` [m], ``delay`` [s] of the rear road...

        Returns
        -------
        Response
            Every plant output and force, as :meth:`PreviewDesign.simulate` with
            ``substeps``.
        """
        ideal = self.ideal
        t = np.asarray(t, float)
        R = ideal.road_samples(road, t, **road_kwargs)
        U, lines0 = channel_inputs(ideal, R, t.size)
        ctrl = self.controller
        A, B, C, D = (np.asarray(x, float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
        # the sensors from the car's own state (x = x̃ - A⁻¹ B_r r), not the filter's model
        plant, pm = self.plant, ideal.model
        meas = with_sensor_outputs(plant, self.sensors)
        rows = [list(meas.output_labels).index(s) for s in self.sensors]
        ri = [list(plant.input_labels).index(r) for r in pm.roads]
        fi = [list(plant.input_labels).index(f) for f in pm.forces]
        Cy = np.asarray(meas.C, float)[rows]
        Dr = np.asarray(meas.D, float)[np.ix_(rows, ri)]
        Du = np.asarray(meas.D, float)[np.ix_(rows, fi)]
        G = np.linalg.solve(np.asarray(plant.A, float), np.asarray(plant.B, float)[:, ri])
        labels = list(ctrl.state_labels)
        held = slice(labels.index(f"held_{self.actuators[0]}"),
                     labels.index(f"held_{self.actuators[-1]}") + 1)
        z = np.zeros(A.shape[0])
        z[A.shape[0] - lines0.size:] = lines0
        step = iter(range(t.size))

        def law(x_dev, _slots, heights):
            k = next(step)
            y = Cy @ (x_dev - G @ heights) + Dr @ heights + Du @ z[held]
            inp = np.concatenate([y, U[:, k]])
            force = C @ z + D @ inp
            z[:] = A @ z + B @ inp
            return force, None

        return simulate_sampled(ideal, law, road, t, substeps, **road_kwargs)


def _row_space(M, tol: float = 1e-9) -> np.ndarray:
    """Orthonormal columns spanning the row space of ``M``."""
    if M.size == 0:
        return np.zeros((M.shape[1], 0))
    _u, sv, vt = np.linalg.svd(M, full_matrices=False)
    return vt[sv > tol * max(1.0, sv.max())].T


def _check_ratio(preview_error) -> float:
    if isinstance(preview_error, (bool, np.bool_)) or not isinstance(
            preview_error, (int, float, np.integer, np.floating)) \
            or not np.isfinite(preview_error) or preview_error <= 0:
        raise InvalidNoiseError(f"preview_error = {preview_error!r}: give the previewed "
                                "slope's RMS error as a fraction > 0 of the road's (default "
                                f"{DEFAULT_PREVIEW_ERROR}; 0 would leave a look-ahead "
                                "design's filter no process noise, so it would ignore its "
                                "sensors and run the model open loop)")
    return float(preview_error)


def estimated_preview_design(design, sensors, noise=None, road_model: RoadModel | None = None,
                             preview_error: float = DEFAULT_PREVIEW_ERROR,
                             name: str | None = None) -> EstimatedPreviewDesign:
    """A preview design's state feedback fed by a discrete Kalman filter on sensors
    (module docstring), the road record and feed-forward unchanged.

    Parameters
    ----------
    design : PreviewDesign
        A preview LQR (look-ahead or wheelbase).
    sensors : iterable of str
        Measured sensors (:mod:`~suspctl.implement.sensors` names, e.g. from
        :func:`~suspctl.implement.sensor_set`).
    noise : float or dict, optional
        Noise densities [unit/√Hz] by sensor or kind (default
        :data:`~suspctl.implement.DEFAULT_NOISE`).
    road_model : RoadModel, optional
        The road whose unknown slopes the filter expects (default ISO 8608 class C at
        20 m/s).
    preview_error : float
        RMS error of a previewed slope as a fraction (> 0) of the road's (default 0.1).
    name : str, optional
        Default ``"<design>_est"``.

    Returns
    -------
    EstimatedPreviewDesign

    Raises
    ------
    TypeError
        ``design`` is not a preview design (a continuous design: use
        :func:`~suspctl.implement.estimated_design`).
    UnknownNameError
        A sensor outside the vocabulary or not measurable on this car.
    InvalidNoiseError
        A noise density, road intensity or preview error that is not finite and > 0.
    UnobservableError
        The filter's Riccati equation has no stabilising solution.
    """
    start = time.perf_counter()
    pm = getattr(design, "model", None)
    if pm is None or not hasattr(pm, "slots") or not hasattr(design, "channels"):
        raise TypeError(f"estimated_preview_design takes a preview design "
                        f"(preview_lqr_design); got {type(design).__name__}: for a "
                        "continuous design use suspctl.implement.estimated_design")
    ratio = _check_ratio(preview_error)
    road_model, q = checked_road_model(road_model)
    plant, dt = design.plant, pm.dt
    measured = sensors_of(plant, sensors, noise)
    names = [s.name for s in measured]  # (sensors_of refuses an empty set)
    meas = with_sensor_outputs(plant, names)
    labels = list(meas.output_labels)
    rows = [labels.index(s) for s in names]
    fi = [list(plant.input_labels).index(f) for f in pm.forces]
    Cm = np.asarray(meas.C, float)[rows]
    Dmu = np.asarray(meas.D, float)[np.ix_(rows, fi)]
    ridx = road_displacement_inputs(plant)
    road_names = [plant.input_labels[i] for i in ridx]
    if road_names != list(pm.roads):
        raise UnknownNameError(f"the design's roads {list(pm.roads)} are not the plant's "
                               f"road inputs {road_names}")
    G0m = road_dc_gain(meas, ridx)[rows]
    n, m, p, nr = pm.n, len(pm.forces), len(names), len(pm.roads)
    maps = register_maps(pm)
    # the slopes the controller knows now (slot (c, 0) of a previewed road), and the
    # heights it knows (a previewed road's; every road's in wheelbase mode, where the
    # front roads are measured at their wheels and the rear ones are their record)
    known = [c for c, r in enumerate(pm.roads) if pm.samples[r] > 0]
    unknown = [c for c in range(nr) if c not in known]
    seen = list(range(nr)) if pm.mode == "wheelbase" else known
    hidden = [c for c in range(nr) if c not in seen]
    # the unknown heights' combinations the sensors see statically (a full car's travel:
    # the warp), estimated as random walks ρ = Qᵀ r_hidden driven by the same slopes
    Q = _row_space(G0m[:, hidden])
    k = Q.shape[1]
    na = n + k
    variance = np.array([(ratio ** 2 if c in known else 1.0) * q / dt for c in range(nr)])
    Gam = np.zeros((na, nr))  # ζ(k+1) = Ad_a ζ + Bd_a F + Gam v
    Gam[:n] = pm.Gd
    Gam[n:, hidden] = dt * Q.T
    Ad = np.block([[pm.Ad, np.zeros((n, k))], [np.zeros((k, n)), np.eye(k)]])
    Bd = np.vstack([pm.Bd, np.zeros((k, m))])
    Ca = np.hstack([Cm, G0m[:, hidden] @ Q])
    Qd = Gam @ np.diag(variance) @ Gam.T
    Qd = 0.5 * (Qd + Qd.T)
    Rd = np.diag([s.intensity for s in measured]) / dt
    try:
        _L, P, _E = control.dlqe(Ad, np.eye(na), Ca, Qd, Rd)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as err:
        raise UnobservableError(f"no discrete Kalman filter on sensors {names} at dt = "
                                f"{dt:g} s ({err})") from err
    P = np.asarray(P)
    Mk = P @ Ca.T @ np.linalg.inv(Ca @ P @ Ca.T + Rd)
    # signals σ = [ζp (na), h (m), lines (nh), y (p), channels (nch)]
    nh, nch = maps.shift.shape[0], len(maps.channels)
    nz = na + m + nh
    ns = nz + p + nch
    zp, hs, ls = slice(0, na), slice(na, na + m), slice(na + m, nz)
    ys, road_part = slice(nz, nz + p), np.r_[na + m:nz, nz + p:ns]

    def on_road(M):  # a map of [lines, channels] as a map of σ
        out = np.zeros((M.shape[0], ns))
        out[:, road_part] = M
        return out

    heights, slopes = on_road(maps.heights), on_road(maps.slopes)
    # innovation e = y - Ca ζp - G0m r_seen - Dmu h;  ζf = ζp + Mk e
    innov = -G0m[:, seen] @ heights[seen]
    innov[:, zp] -= Ca
    innov[:, hs] -= Dmu
    innov[:, ys] += np.eye(p)
    Zf = Mk @ innov
    Zf[:, zp] += np.eye(na)
    K = design.gains["K"]
    F = -K[:, :n] @ Zf[:n] - K[:, n:] @ slopes
    current = np.zeros((nr, ns))
    for c in known:
        current[c] = slopes[pm.slots.index((c, 0))]
    nxt = np.zeros((nz, ns))
    nxt[zp] = Ad @ Zf + Bd @ F + Gam @ current
    nxt[hs] = F
    nxt[ls] = on_road(maps.shift)
    dname = name or f"{design.name}_est"
    ctrl = control.ss(nxt[:, :nz], nxt[:, nz:], F[:, :nz], F[:, nz:], dt,
                      inputs=names + list(maps.channels), outputs=list(pm.forces),
                      states=[f"est_{s}_dev" for s in plant.state_labels]
                      + [f"est_road_static_{j}" for j in range(k)]
                      + [f"held_{f}" for f in pm.forces] + list(maps.states), name=dname)
    eig = np.linalg.eigvals(Ad - Ad @ Mk @ Ca)
    info = {
        "ideal": design.name,
        "ideal_sensors": list(design.sensors),
        "estimator": {
            "method": "steady-state discrete Kalman filter, control.dlqe at the design's "
                      f"dt = {dt:g} s, current estimate",
            "road": f"ISO 8608 class {road_model.road_class} at {road_model.speed:g} m/s "
                    f"(road-velocity intensity {q:.4g} m²/s)",
            "preview_error": ratio,
            "known_slopes": [pm.roads[c] for c in known],
            "unknown_slopes": [pm.roads[c] for c in unknown],
            "known_heights": [pm.roads[c] for c in seen],
            "road_states": k,
            "eigenvalues": eig.tolist(),
            "spectral_radius": float(np.abs(eig).max()),
            "notes": (["the previewed road heights and slopes are the design's own road "
                       "record, taken as known inputs"] if seen else
                      ["the design knows no road: every slope and height is unknown to "
                       "the filter"])
            + ([f"{k} static combination(s) of the unknown road heights seen by the "
                "sensors (a full car's travel: the road warp) estimated as random walks"]
               if k else [])
            + (["the previewed slopes' error is white in the filter's model; its static "
                "effect on travel (the warp) is not modelled"] if known else []),
        },
        "sensors": [{"name": s.name, "unit": s.unit, "noise_density": s.noise_density,
                     "kind": s.kind} for s in measured],
        "measurement": {"Cm": Cm, "G0m": G0m, "Dmu": Dmu, "Q": Q},  # the filter's y
    }
    gains = {"M": Mk, "P": P, **{k: design.gains[k] for k in ("K", "Kx", "Kv")}}
    return EstimatedPreviewDesign(
        name=dname, ideal=design, plant=plant, controller=ctrl, sensors=tuple(names),
        actuators=tuple(pm.forces), channels=tuple(maps.channels), gains=gains, info=info,
        timings={"wall_s": time.perf_counter() - start})
