"""A design fed by what a car measures: a Kalman filter in front of its controller.

:func:`estimated_design` takes any linear design of the protocol (LQR, H∞ state
feedback, skyhook and the other velocity-feedback laws, PD/SAS ...) whose controller
reads signals no car measures (tyre deflection, absolute velocities), and puts a
steady-state Kalman filter (:func:`control.lqe`) in front of it: the filter estimates
the car's state from the :mod:`~suspctl.implement.sensors` and the forces, and the
design's own controller is fed the *estimates* of its sensors.  The result is an
ordinary :class:`~suspctl.design.DesignResult` whose controller's inputs are the sensor
names and whose outputs are the same forces.

The estimator's model.  The disturbance the filter expects is the road: under every
wheel an independent ISO 8608 road (class and speed, :class:`RoadModel`), whose height
is a random walk -- its velocity is white with intensity ``q = 2π² Gd(n0) n0² v``
(:func:`suspctl.covariance.iso8608_velocity_intensity`).  (The rear wheels' road is
the front's, a wheelbase later; the filter does not use that: stated in
``info["estimator"]``.)

* On a displacement-input plant (``road_<c>``), the filter works on the deviation
  from the road's static equilibrium, ``x̃ = x + A⁻¹ B_r r`` (the coordinates of
  :func:`~suspctl.design.lqr.road_invariant_sensors`), driven by the road velocity:
  ``x̃' = A x̃ + B_u u + A⁻¹ B_r ṙ``, ``y = C x̃ + G0 r + D_u u`` with ``G0`` the
  road-to-output DC gain.  Accelerations have ``G0 = 0``; a full car's travel sees
  the road *warp* ``(r_fl - r_fr - r_rl + r_rr)`` statically (the car stands on a
  warped road with static travel).  The components of the road height the sensors
  or the controller see statically (the row space of ``G0``, here the warp) are
  added to the filter's state as random walks; the others are not modelled, which is
  exact for a controller that does not respond to them (the LQR's ``M G0 = 0``).
* On a velocity-input plant (``road_vel_<c>``) the states already are deflections;
  the full car has the road-warp integrator (eigenvalue 0, uncontrollable from the
  forces).  It is kept where a sensor sees it (travel sensors: then it is
  observable), and otherwise projected out exactly (the quotient by its eigenvector,
  ``x_r = P x`` with ``P v = 0``) when the controller does not respond to it
  either.  This is done here by the eigenvector (the structural helper issue 16 §1
  plans in :mod:`suspctl.closedloop` was not on main when this was written).
* A mode at or right of the imaginary axis that no sensor sees but the controller
  needs (absolute height, a warp the controller reads) makes the estimation
  impossible: :class:`~suspctl.errors.UnobservableError` names it.

python-control's :func:`control.lqe` gives the gain (continuous time).  A sampled
controller should not discretise that continuous filter: between samples the car is
driven by held forces, which the continuous filter does not know, and at rates near
its fast poles the loop goes unstable (the full car's LQR on body accelerometers and
travel at 1 kHz).  :func:`~suspctl.implement.sampled_estimated.sampled_estimated_design` designs
the filter at the sample rate instead (:func:`control.dlqe` on the exactly discretised
car, from :func:`estimator_model`).  :func:`control.create_estimator_iosystem` is not
used: it builds a nonlinear I/O system, not the ``control.StateSpace`` every design of
suspctl is.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import control
import numpy as np

from ..closedloop import close_loop, with_state_outputs
from ..covariance import iso8608_velocity_intensity
from ..design.lqr import road_dc_gain, road_displacement_inputs
from ..design.result import DesignResult
from ..errors import InvalidNoiseError, UnknownNameError, UnobservableError
from ..model import CarModel
from ..signals import force_inputs_of, is_velocity_road
from .sensors import sensors_of, with_sensor_outputs
from .structure import require_stable_modulo, silent_integrators

__all__ = ["RoadModel", "EstimatedDesign", "estimated_design", "estimator_model"]

_TOL = 1e-9


@dataclass(frozen=True)
class RoadModel:
    """The road the estimator expects under every wheel: ISO 8608, independent tracks.

    Attributes
    ----------
    road_class : str
        ISO 8608 class ``"A"`` ... ``"H"`` (default ``"C"``).
    speed : float
        Vehicle speed [m/s] (default 20 m/s, 72 km/h).
    """

    road_class: str = "C"
    speed: float = 20.0

    @property
    def intensity(self) -> float:
        """Two-sided intensity of each wheel's road velocity [m²/s]."""
        return iso8608_velocity_intensity(self.road_class, self.speed)


@dataclass(frozen=True)
class EstimatedDesign(DesignResult):
    """A design's controller fed by a Kalman filter on measured sensors.

    Attributes
    ----------
    name, plant, controller, closed_loop, gains, sensors, actuators, info, timings
        As in :class:`~suspctl.design.DesignResult`: ``sensors`` are the measured
        sensors (:mod:`~suspctl.implement.sensors` names), ``gains["L"]`` the Kalman
        gain, ``info["estimator"]`` the model, road and notes, ``info["ideal"]`` the
        ideal design's name.
    ideal : DesignResult
        The design whose controller is fed the estimates.
    """

    ideal: DesignResult = None

    def close(self, plant) -> control.StateSpace:
        """The estimated controller closed on ``plant`` (its sensor outputs added).

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            A car with the design's force inputs and the signals the sensors derive
            from (``body_vel_<c>``, ``wheel_acc_<c>``, ``travel_<c>``).

        Returns
        -------
        control.StateSpace
            Inputs: the roads; outputs: every plant output, the sensors, the forces.
        """
        if isinstance(plant, CarModel):
            plant = plant.plant
        if not isinstance(plant, control.StateSpace):
            raise TypeError(f"plant must be a control.StateSpace or a CarModel, got "
                            f"{type(plant).__name__}")
        return close_loop(with_sensor_outputs(plant, self.sensors), self.controller,
                          name=f"{self.name}_closed_{plant.name}")


def checked_road_model(road_model) -> tuple[RoadModel, float]:
    """The road model (default :class:`RoadModel`) and its road-velocity intensity.

    Parameters
    ----------
    road_model : RoadModel or None
        The road the filter expects.

    Returns
    -------
    (RoadModel, float)
        The model and its intensity [m²/s].

    Raises
    ------
    TypeError
        Not a RoadModel.
    InvalidNoiseError
        An intensity that is not finite and > 0.
    """
    road_model = RoadModel() if road_model is None else road_model
    if not isinstance(road_model, RoadModel):
        raise TypeError(f"road_model must be a RoadModel, got {type(road_model).__name__}")
    q = road_model.intensity
    if not (np.isfinite(q) and q > 0):
        raise InvalidNoiseError(f"road model {road_model} gives intensity {q!r} m²/s")
    return road_model, q


def _rows(system, names):
    labels = list(system.output_labels)
    for n in names:
        if n not in labels:
            raise UnknownNameError(f"signal {n!r} is not an output of {system.name!r}")
    idx = [labels.index(n) for n in names]
    return np.asarray(system.C, dtype=float)[idx], np.asarray(system.D, dtype=float)[idx]


def _controller_sight(ctrl) -> np.ndarray:
    """Rows spanning the input directions a controller responds to: ``[D; C B; C A B; ...]``
    (an input direction ``d`` with ``O d = 0`` never moves its output)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    blocks = [D]
    if A.size:
        AkB = B
        for _ in range(A.shape[0]):
            blocks.append(C @ AkB)
            AkB = A @ AkB
    return np.vstack(blocks)


def _orth_rows(M, tol=1e-9) -> np.ndarray:
    """Orthonormal basis (columns) of the row space of ``M``."""
    if M.size == 0:
        return np.zeros((M.shape[1], 0))
    _u, s, vt = np.linalg.svd(M, full_matrices=False)
    keep = s > tol * max(1.0, s.max(initial=0.0))
    return vt[keep].T


def _describe(vec, states, lam) -> str:
    v = np.abs(vec)
    order = np.argsort(v)[::-1]
    top = [states[k] for k in order[:4] if v[k] > 0.2 * v.max()]
    kind = "static (s = 0)" if abs(lam) < 1e-6 else f"s = {lam:.3g}"
    return f"mode at {kind} moving {', '.join(top)}"


def _check_detectable(A, C, states, sensors) -> None:
    """PBH: every eigenvalue with Re >= -tol seen by the measurements."""
    lam, V = np.linalg.eig(A)
    scale = max(1.0, float(np.abs(lam).max(initial=0.0)))
    n = A.shape[0]
    for k, z in enumerate(lam):
        if z.real < -1e-7 * scale:
            continue
        M = np.vstack([A - z * np.eye(n), C])
        s = np.linalg.svd(M, compute_uv=False)
        if s.min() < 1e-9 * max(1.0, s.max()):
            raise UnobservableError(
                f"the states the controller needs cannot be estimated from sensors "
                f"{list(sensors)}: the {_describe(V[:, k], states, z)} is not seen by any "
                "of them; add a sensor that sees it (a travel sensor at each corner sees "
                "static deflections and the warp) or use a design that does not need it")


def _model(plant, design_sensor_system, ctrl, measured, q):
    """The filter's model: (A, Bw, Bu, Cm, Dmu, Cs, Dsu, states, notes)."""
    forces = list(ctrl.output_labels)
    fi = [list(plant.input_labels).index(f) for f in forces]
    A, B = np.asarray(plant.A, dtype=float), np.asarray(plant.B, dtype=float)
    Bu = B[:, fi]
    meas_sys = with_sensor_outputs(plant, measured)
    Cm, Dm = _rows(meas_sys, measured)
    Cs, Ds = _rows(design_sensor_system, ctrl.input_labels)
    states = list(plant.state_labels)
    sight = _controller_sight(ctrl)
    notes = []
    road_idx = road_displacement_inputs(plant)
    vel_idx = [i for i, n in enumerate(plant.input_labels) if is_velocity_road(n)]
    if road_idx:
        if vel_idx:
            raise ValueError("a plant with both road displacement and velocity inputs")
        # deviation from the road's static equilibrium, driven by the road velocity
        try:
            Bw = np.linalg.solve(A, B[:, road_idx])
        except np.linalg.LinAlgError as err:
            raise UnobservableError(
                "the plant's state matrix is singular (an ungrounded degree of freedom), "
                "so it has no static equilibrium on the road to estimate about") from err
        G0 = road_dc_gain(meas_sys, road_idx)
        labels = list(meas_sys.output_labels)
        G0m = G0[[labels.index(n) for n in measured]]
        slabels = list(design_sensor_system.output_labels)
        G0s = (road_dc_gain(design_sensor_system, road_idx)
               [[slabels.index(n) for n in ctrl.input_labels]])
        Q = _orth_rows(np.vstack([G0m, sight @ G0s]))
        k = Q.shape[1]
        if k:
            notes.append(f"{k} static road-height combination(s) seen by the sensors or "
                         "the controller (a full car's travel: the road warp) estimated as "
                         "random walks")
        n = A.shape[0]
        A_e = np.zeros((n + k, n + k))
        A_e[:n, :n] = A
        Bw_e = np.vstack([Bw, Q.T])
        Bu_e = np.vstack([Bu, np.zeros((k, len(fi)))])
        Cm_e = np.hstack([Cm, G0m @ Q])
        Cs_e = np.hstack([Cs, G0s @ Q])
        states = [f"{s}_dev" for s in states] + [f"road_static_{j}" for j in range(k)]
        notes.append("displacement-input plant: estimated on the deviation from the road's "
                     "static equilibrium, driven by the road velocity")
        return A_e, Bw_e, Bu_e, Cm_e, Dm[:, fi], Cs_e, Ds[:, fi], states, notes, Q.shape
    if not vel_idx:
        raise ValueError(f"plant {plant.name!r} has no road inputs: no disturbance model")
    Bw = B[:, vel_idx]
    Ds_v = Ds[:, vel_idx]
    if np.any(Ds_v != 0):
        raise UnknownNameError(
            "the controller reads an output fed through by the road velocity (tyre "
            "damping); estimate it on the displacement-input plant")
    # the road-warp integrator (and any other mode at s = 0 uncontrollable by the forces)
    lam, V = np.linalg.eig(A)
    scale = max(1.0, float(np.abs(lam).max()))
    zero = np.flatnonzero(np.abs(lam) < _TOL * scale)
    if zero.size:
        Vz, _ = np.linalg.qr(np.real(V[:, zero]))
        seen_m = np.abs(Cm @ Vz).max() > 1e-7 * max(1.0, np.abs(Cm).max())
        seen_c = np.abs(sight @ Cs @ Vz).max() > 1e-7 * max(1.0, np.abs(sight @ Cs).max())
        if not seen_m and not seen_c:
            U, _, _ = np.linalg.svd(Vz, full_matrices=True)
            P = U[:, Vz.shape[1]:].T  # P Vz = 0, rows orthonormal
            notes.append(f"velocity-input plant: {Vz.shape[1]} mode(s) at s = 0 (the road-warp "
                         "integrator) seen by neither the sensors nor the controller, "
                         "projected out exactly")
            return (P @ A @ P.T, P @ Bw, P @ Bu, Cm @ P.T, Dm[:, fi], Cs @ P.T, Ds[:, fi],
                    [f"reduced_{j}" for j in range(P.shape[0])], notes, (0, 0))
        if seen_m:
            notes.append("velocity-input plant: the road-warp integrator is seen by the "
                         "travel sensors and estimated")
    return A, Bw, Bu, Cm, Dm[:, fi], Cs, Ds[:, fi], states, notes, (0, 0)


def estimator_model(design, sensors, noise=None, road_model: RoadModel | None = None) -> dict:
    """The Kalman filter's model of a design's car on measured sensors (see the module
    docstring), checked for detectability.

    Parameters
    ----------
    design : DesignResult
        A linear design (``controller`` and ``plant`` ``control.StateSpace``).
    sensors : iterable of str
        Measured sensors.
    noise : float or dict, optional
        Noise densities [unit/√Hz].
    road_model : RoadModel, optional
        The road the filter expects (default ISO 8608 class C at 20 m/s).

    Returns
    -------
    dict
        ``A, Bw, Bu, Cm, Dmu`` (the model: ``x' = A x + Bw w + Bu u``,
        ``y = Cm x + Dmu u + v``), ``Cs, Dsu`` (the controller's sensors from it),
        ``W, V`` (process and measurement noise intensities), ``states``, ``notes``,
        ``sensors`` (:class:`~suspctl.implement.sensors.Sensor`), ``names``,
        ``controller``, ``q`` (road-velocity intensity [m²/s]), ``road_model``.

    Raises
    ------
    UnknownNameError, InvalidNoiseError, UnobservableError
        As :func:`estimated_design`.
    """
    ctrl = getattr(design, "controller", None)
    plant = getattr(design, "plant", None)
    if not isinstance(ctrl, control.StateSpace) or not isinstance(plant, control.StateSpace):
        raise TypeError(f"estimated_design needs a linear design (a controller and a plant, "
                        f"both control.StateSpace); got {type(design).__name__}")
    if ctrl.ninputs == 0:
        raise TypeError(f"design {getattr(design, 'name', '?')!r} has no sensors (a passive "
                        "car): nothing to estimate")
    if ctrl.isdtime(strict=True) or ctrl.dt is True:
        raise TypeError(f"design {getattr(design, 'name', '?')!r} has a discrete controller: "
                        "estimate the continuous design and sample it "
                        "(sampled_estimated_design(design, sensors, dt)), or, for a preview "
                        "design, use estimated_preview_design")
    road_model, q = checked_road_model(road_model)
    measured = sensors_of(plant, sensors, noise)
    names = [s.name for s in measured]
    missing = [s for s in ctrl.input_labels if s not in plant.output_labels]
    sensor_system = with_state_outputs(plant) if missing else plant
    A, Bw, Bu, Cm, Dmu, Cs, Dsu, states, notes, _ = _model(plant, sensor_system, ctrl, names, q)
    _check_detectable(A, Cm, states, names)
    return {"A": A, "Bw": Bw, "Bu": Bu, "Cm": Cm, "Dmu": Dmu, "Cs": Cs, "Dsu": Dsu,
            "W": q * np.eye(Bw.shape[1]), "V": np.diag([s.intensity for s in measured]),
            "states": states, "notes": notes, "sensors": measured, "names": names,
            "controller": ctrl, "q": q, "road_model": road_model}


def estimated_design(design, sensors, noise=None, road_model: RoadModel | None = None,
                     name: str | None = None) -> EstimatedDesign:
    """The design's controller fed by a Kalman filter on measured sensors.

    Parameters
    ----------
    design : DesignResult
        A linear design of the protocol (its ``controller`` a ``control.StateSpace``
        reading plant outputs or states, its ``plant`` the car).
    sensors : iterable of str
        Measured sensors (:mod:`~suspctl.implement.sensors` names, e.g. from
        :func:`~suspctl.implement.sensors.sensor_set`).
    noise : float or dict, optional
        Noise densities [unit/√Hz] by sensor or kind
        (:func:`~suspctl.implement.sensors.noise_densities`; defaults
        :data:`~suspctl.implement.sensors.DEFAULT_NOISE`).
    road_model : RoadModel, optional
        The road the filter expects (default ISO 8608 class C at 20 m/s).
    name : str, optional
        The design's name (default ``"<design>_est"``).

    Returns
    -------
    EstimatedDesign

    Raises
    ------
    UnknownNameError
        A sensor outside the vocabulary or not measurable on this plant.
    InvalidNoiseError
        A noise density that is not finite and > 0.
    UnobservableError
        A mode the controller needs that no sensor sees (named).
    UnstableSystemError
        The estimated design's closed loop is unstable.
    """
    start = time.perf_counter()
    m = estimator_model(design, sensors, noise, road_model)
    ctrl, plant, measured, names = m["controller"], design.plant, m["sensors"], m["names"]
    A, Bw, Bu, Cm, Dmu, Cs, Dsu = (m[k] for k in ("A", "Bw", "Bu", "Cm", "Dmu", "Cs", "Dsu"))
    states, notes, q, road_model = m["states"], m["notes"], m["q"], m["road_model"]
    try:
        L, _P, E = control.lqe(A, Bw, Cm, m["W"], m["V"])
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as err:
        raise UnobservableError(f"the Kalman filter on sensors {names} has no stabilising "
                                f"solution ({err})") from err
    L = np.asarray(L)
    # estimator x̂' = (A - L Cm) x̂ + L y + (Bu - L Dmu) u;  ŷ_s = Cs x̂ + Dsu u
    Ac, Bc, Cc, Dc = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    Mi = np.linalg.inv(np.eye(Dc.shape[0]) - Dc @ Dsu)
    # u = Mi (Cc xc + Dc Cs x̂)
    Ku_e, Ku_c = Mi @ Dc @ Cs, Mi @ Cc
    Ae = A - L @ Cm
    Beu = Bu - L @ Dmu
    n, qn = A.shape[0], Ac.shape[0]
    AA = np.zeros((n + qn, n + qn))
    AA[:n, :n] = Ae + Beu @ Ku_e
    AA[:n, n:] = Beu @ Ku_c
    ys_e, ys_c = Cs + Dsu @ Ku_e, Dsu @ Ku_c
    AA[n:, :n] = Bc @ ys_e
    AA[n:, n:] = Ac + Bc @ ys_c
    BB = np.vstack([L, np.zeros((qn, len(names)))])
    CC = np.hstack([Ku_e, Ku_c])
    DD = np.zeros((CC.shape[0], len(names)))
    dname = name or f"{design.name}_est"
    est_ctrl = control.ss(AA, BB, CC, DD, inputs=names, outputs=list(ctrl.output_labels),
                          states=[f"est_{s}" for s in states]
                          + [f"{ctrl.name}_{s}" for s in ctrl.state_labels], name=dname)
    target = with_sensor_outputs(plant, names)
    loop = close_loop(target, est_ctrl, name=f"{dname}_closed")
    require_stable_modulo(loop.A, silent_integrators(plant), f"{dname} closed loop (estimated)")
    info = {
        "ideal": design.name,
        "estimator": {
            "method": "steady-state Kalman filter, control.lqe (continuous time)",
            "road": f"ISO 8608 class {road_model.road_class} at {road_model.speed:g} m/s under "
                    f"every wheel, independent (road-velocity intensity {q:.4g} m²/s)",
            "notes": notes,
            "estimator_poles": np.asarray(E).tolist(),
        },
        "sensors": [{"name": s.name, "unit": s.unit, "noise_density": s.noise_density,
                     "kind": s.kind} for s in measured],
        "ideal_sensors": list(ctrl.input_labels),
    }
    return EstimatedDesign(
        name=dname, plant=plant, controller=est_ctrl, closed_loop=loop,
        gains={"L": L, **{k: v for k, v in getattr(design, "gains", {}).items()}},
        sensors=tuple(names), actuators=tuple(force_inputs_of(est_ctrl.output_labels)),
        info=info, timings={"wall_s": time.perf_counter() - start}, ideal=design)

