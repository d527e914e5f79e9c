"""LQR with weights on physical outputs.

The cost is ``J = ∫ Σ_i w_i y_i² + Σ_j r_j u_j² dt`` with ``y_i`` named plant outputs
(``heave_acc`` for comfort, ``travel``, ``tyre_defl`` or ``tyre_force``, ...) and
``u_j`` the actuator forces.  Since ``y = C x + D u`` (accelerations feed the force
through), this is the standard LQR with

    Q = C_w^T W C_w,   R = diag(r) + D_w^T W D_w,   N = C_w^T W D_w,

solved by :func:`control.lqr`.

Coordinates.  On a displacement-input plant (inputs ``road_<c>``) the states are
absolute positions, and a regulator on them pulls the body and wheels back to their
height *before* a road step: after a 5 cm step such a design ends with the body up,
the suspension compressed and the actuator holding a static force for ever, and a
weight on ``tyre_defl`` acts on the absolute wheel height.  So by default
(``coordinates="deflection"``) the design works on the deviation from the road's
static equilibrium, ``x̃ = x - x_eq(r)`` with ``A x_eq + B_r r = 0`` -- the
coordinates of the velocity-input form (element deflections and velocities), in which
every weight means what its name says -- and the law ``u = -K x̃`` is implemented on
the displacement-form loop from named plant outputs (``travel_*``, ``tyre_defl_*``,
velocities; :func:`road_invariant_sensors`): ``u = -K M y_s``.  After a road step
that loop returns to zero travel with zero static force (DC gains 0); every weighted
output is measured from the car's passive static state on the road (for a level
step, the same as the output itself).  ``coordinates="absolute"``
keeps the full-state law ``u = -K x`` on absolute positions (deliberate height
regulation).  Velocity-input plants need no change: their states already are
deflections.
"""

from __future__ import annotations

import time

import control
import numpy as np

from ...closedloop import state_signal_names, with_state_outputs
from ...errors import InfeasibleDesignError, unknown
from ...model import as_plant
from ...plants.silent import silent_modes
from ...signals import force_inputs_of, is_road_input, is_velocity_road
from ..result import DesignResult, finish, static_controller

__all__ = ["lqr_weights", "lqr_design", "road_invariant_sensors", "road_displacement_inputs",
           "road_dc_gain", "static_road_followers"]

# how each kind of state would be measured on a car
_MEASURABLE = {
    "travel": "measurable (suspension potentiometer/LVDT)",
    "heave_vel": "estimated (integrated body accelerometer)",
    "pitch_rate": "measurable (gyro)",
    "roll_rate": "measurable (gyro)",
    "tyre_defl": "not measurable; needs an observer",
    "wheel_vel": "estimated (integrated wheel accelerometer)",
    "heave": "not measurable directly (absolute height); needs an observer",
    "pitch": "estimated (integrated gyro / inclinometer)",
    "roll": "estimated (integrated gyro / inclinometer)",
    "wheel": "not measurable directly (absolute height)",
}


def _measurability(state: str) -> str:
    for key, text in _MEASURABLE.items():
        if state == key or state.startswith(key + "_") or state.startswith(key):
            return text
    return "needs an observer"


def lqr_weights(plant: control.StateSpace, weights: dict, force_weight) -> tuple:
    """Q, R, N of the output-weighted cost (see module docstring).

    Parameters
    ----------
    plant : control.StateSpace
        Named plant with ``force`` / ``force_<c>`` inputs.
    weights : dict
        ``{output_name: weight}``, in 1/(unit of the output)².
    force_weight : float or dict
        Weight on each actuator force [1/N²], one for all or ``{force_name: r}``.

    Returns
    -------
    Q : ndarray, shape (n_states, n_states)
    R : ndarray, shape (n_forces, n_forces)
    N : ndarray, shape (n_states, n_forces)
    """
    forces = force_inputs_of(plant.input_labels)
    _check_lqr_arguments(plant, weights, force_weight, forces)
    fi = [plant.input_labels.index(f) for f in forces]
    C, D = np.asarray(plant.C), np.asarray(plant.D)[:, fi]
    n = C.shape[1]
    Q = np.zeros((n, n))
    N = np.zeros((n, len(forces)))
    R = np.zeros((len(forces), len(forces)))
    for name, w in weights.items():
        if name not in plant.output_labels:
            raise unknown("output (LQR weight)", name, plant.output_labels)
        if not (np.isfinite(w) and w >= 0):
            raise ValueError(f"weights[{name!r}] = {w!r}: must be finite and >= 0")
        k = plant.output_labels.index(name)
        Q += w * np.outer(C[k], C[k])
        N += w * np.outer(C[k], D[k])
        R += w * np.outer(D[k], D[k])
    if isinstance(force_weight, dict):
        r = [float(force_weight[f]) for f in forces]
    else:
        r = [float(force_weight)] * len(forces)
    if not all(np.isfinite(v) and v > 0 for v in r):
        raise ValueError(f"force_weight = {force_weight!r}: must be finite and > 0 "
                         "(per N², the control penalty)")
    R += np.diag(r)
    return Q, R, N


def _is_real(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))


def _check_lqr_arguments(plant, weights, force_weight, forces) -> None:
    """Typed errors naming the argument (issue 21): not numpy's or a KeyError."""
    from ...errors import InvalidArgumentError

    if not isinstance(weights, dict):
        raise InvalidArgumentError(
            f"weights = {weights!r}: give a dict {{output_name: weight}} of numbers >= 0 "
            f"[1/unit²], e.g. {{'heave_acc': 1.0}}; outputs: {', '.join(plant.output_labels)}")
    for name, w in weights.items():
        if not _is_real(w):
            raise InvalidArgumentError(f"weights[{name!r}] = {w!r}: must be a number >= 0 "
                                       "(1/unit² of the output), not a string or a list")
    if isinstance(force_weight, dict):
        extra = [f for f in force_weight if f not in forces]
        if extra:
            raise unknown("force (force_weight key)", extra[0], forces)
        missing = [f for f in forces if f not in force_weight]
        if missing:
            raise InvalidArgumentError(f"force_weight = {force_weight!r}: no weight for "
                                       f"{', '.join(missing)}; give one per force "
                                       f"({', '.join(forces)}) or one number for all")
        values = list(force_weight.values())
    else:
        values = [force_weight]
    for v in values:
        if not _is_real(v):
            raise InvalidArgumentError(
                f"force_weight = {force_weight!r}: must be a number > 0 [1/N²] or a dict "
                f"{{force_name: number}} over {', '.join(forces)}")


def road_displacement_inputs(plant) -> list[int]:
    """Indices of road-displacement inputs (``road``/``road_<c>``, not ``road_vel``).

    Parameters
    ----------
    plant : control.StateSpace
        Named plant.

    Returns
    -------
    list of int
    """
    return [i for i, n in enumerate(plant.input_labels)
            if is_road_input(n) and not is_velocity_road(n)]


def static_road_followers(plant, names, road_idx=None, G0=None) -> list[str]:
    """The outputs among ``names`` that follow a level road step statically (an
    absolute height: the static response to the same step under every wheel is not
    zero); a regulator that keeps them small must hold a static force after a step.

    Parameters
    ----------
    plant : control.StateSpace
        Plant with road-displacement inputs.
    names : iterable of str
        Output names to check (names that are not plant outputs are ignored).
    road_idx : list of int, optional
        Road-input indices (:func:`road_displacement_inputs`), if already computed.
    G0 : ndarray, optional
        :func:`road_dc_gain` of those inputs, if already computed.

    Returns
    -------
    list of str
    """
    road_idx = road_displacement_inputs(plant) if road_idx is None else road_idx
    G0 = road_dc_gain(plant, road_idx) if G0 is None else G0
    level = G0.sum(axis=1)
    outputs = list(plant.output_labels)
    return [o for o in names if o in outputs and abs(level[outputs.index(o)]) > 1e-9]


def road_dc_gain(plant, road_idx: list[int]) -> np.ndarray:
    """DC gain from the road displacements to every output, ``D_r - C A⁻¹ B_r``.

    Parameters
    ----------
    plant : control.StateSpace
        Named plant with road-displacement inputs.
    road_idx : list of int
        Indices of those inputs.

    Returns
    -------
    ndarray, shape (n_outputs, len(road_idx))
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (plant.A, plant.B, plant.C, plant.D))
    try:
        X = np.linalg.solve(A, B[:, road_idx])
    except np.linalg.LinAlgError as err:
        raise ValueError(
            "the plant's state matrix is singular, so a road step has no static "
            "equilibrium to design about; use coordinates='absolute' or a plant whose "
            "every DOF is grounded through springs") from err
    return D[:, road_idx] - C @ X


_SENSOR_KINDS = ("travel", "tyre_defl", "seat_defl", "absorber_defl", "heave_vel",
                 "pitch_rate", "roll_rate", "wheel_vel", "axle_heave_vel", "axle_roll_rate",
                 "seat_vel", "absorber_vel")


def road_invariant_sensors(plant: control.StateSpace) -> tuple[list[str], np.ndarray]:
    """Named outputs from which the deviation from the road equilibrium is known.

    The state's deviation from the passive car's static equilibrium on the road,
    ``x̃ = x + A⁻¹ B_r r``, is a linear combination ``x̃ = M y_s`` of deflection and
    velocity outputs (``travel_*``, ``tyre_defl_*``, ``seat_defl``, ``heave_vel``,
    ``pitch_rate``, ``wheel_vel_*`` ...), without the road itself: ``M`` solves
    ``M C_s = I`` and ``M G0_s = 0`` (G0 the road-to-output DC gain), which holds
    because the elastic forces of any static road equilibrium balance (for a full
    car on a warped road the deflections are not zero but the generalised forces
    are).

    Parameters
    ----------
    plant : control.StateSpace
        Displacement-input plant with deflection and velocity outputs.

    Returns
    -------
    sensors : list of str
        The outputs used.
    M : ndarray, shape (n_states, len(sensors))
        ``x̃ = M y_s``.
    """
    A, _B, C, D = (np.asarray(x, dtype=float) for x in (plant.A, plant.B, plant.C, plant.D))
    n = A.shape[0]
    road_idx = road_displacement_inputs(plant)
    force_idx = [plant.input_labels.index(f) for f in force_inputs_of(plant.input_labels)]
    G0 = road_dc_gain(plant, road_idx)
    labels = list(plant.output_labels)
    scale = max(1.0, float(np.abs(C).max()))
    cand = [k for k, name in enumerate(labels)
            if any(name == kind or name.startswith(kind + "_") for kind in _SENSOR_KINDS)
            and not name.startswith("travel_vel")
            and np.all(np.abs(D[k, force_idx]) <= 1e-12 * scale)]
    S = np.hstack([C[cand], G0[cand]])  # rows: candidate outputs
    target = np.hstack([np.eye(n), np.zeros((n, len(road_idx)))])
    M = target @ np.linalg.pinv(S)
    if not np.allclose(M @ S, target, atol=1e-8 * max(1.0, float(np.abs(M).max()))):
        raise ValueError(
            "the plant's deflection and velocity outputs do not determine its state "
            f"(candidates {[labels[k] for k in cand]}); use a plant that outputs every "
            "deflection and velocity, or coordinates='absolute'")
    M = np.where(np.abs(M) < 1e-12 * float(np.abs(M).max()), 0.0, M)
    used = [j for j in range(len(cand)) if np.any(M[:, j])]
    return [labels[cand[j]] for j in used], M[:, used]


def lqr_design(model, weights: dict, force_weight=1e-8,
               name: str = "lqr", coordinates: str = "deflection") -> DesignResult:
    """Full-state-feedback LQR from output weights.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, or a bare named plant (displacement or velocity road input); every
        state is fed back.
    weights : dict
        ``{output_name: weight}``, in 1/(unit of the output)² per s.
    force_weight : float or dict
        Weight on each actuator force [1/N²].
    name : str
        The design's name.
    coordinates : {"deflection", "absolute"}
        ``"deflection"`` (default): regulate the deviation from the road's static
        equilibrium (element deflections and velocities, as the velocity form), so a
        road step leaves no static travel or force; weights on outputs that follow a
        road step statically (absolute heights ``heave``, ``wheel``...) are refused.
        ``"absolute"``: regulate the displacement form's absolute positions.

    Returns
    -------
    DesignResult
        ``gains["K"]`` is the gain matrix (actuators x states) on the design
        coordinates; ``info`` lists, per state, whether it could be measured on a car
        or needs an observer, and ``info["coordinates"]``.  With absolute
        coordinates the sensors are the states (``state_<s>``) and the loop is closed
        on :func:`~suspctl.closedloop.with_state_outputs` of the plant.

    Raises
    ------
    InfeasibleDesignError
        The Riccati equation has no stabilising solution for these weights.
    """
    start = time.perf_counter()
    plant = as_plant(model)
    if coordinates not in ("deflection", "absolute"):
        raise ValueError(f"coordinates = {coordinates!r}: must be 'deflection' (regulate "
                         "deflections; the default) or 'absolute' (absolute positions)")
    forces = force_inputs_of(plant.input_labels)
    if not forces:
        raise ValueError(
            f"lqr_design needs a plant with actuator force inputs (force, force_<corner>); "
            f"this one has only {', '.join(plant.input_labels)} -- build it with "
            "suspctl.plants (every plant has force inputs) or keep them when you select "
            "inputs")
    fi = [plant.input_labels.index(f) for f in forces]
    Q, R, N = lqr_weights(plant, weights, force_weight)
    road_idx = road_displacement_inputs(plant)
    deflection = coordinates == "deflection" and bool(road_idx)
    if deflection:
        bad = static_road_followers(plant, [o for o, w in weights.items() if w > 0],
                                    road_idx)
        if bad:
            raise ValueError(
                f"weights on {bad}: these outputs follow a road step statically (absolute "
                "heights), so a regulator on them must hold a static force after every "
                "step; weight deflections (travel, tyre_defl), velocities or "
                "accelerations instead, or pass coordinates='absolute' to regulate "
                "absolute height on purpose")
    A, B = np.asarray(plant.A), np.asarray(plant.B)[:, fi]
    # the velocity-form full car's road-warp integrator (uncontrollable, at s = 0 by
    # structure) is left out exactly: design on z = T x, T = P Π (suspctl.plants.silent)
    silent = silent_modes(plant)
    T = silent.projector()
    A_d, B_d = silent.reduce(A, B)
    P = silent.basis  # x = Pᵀ z + V σ: the cost on z (σ is the road's warp, not the car's)
    Q_d, N_d = P @ Q @ P.T, P @ N
    Q_d = 0.5 * (Q_d + Q_d.T)
    try:
        K, _, E = control.lqr(A_d, B_d, Q_d, R, N_d)
    except (ArithmeticError, ValueError) as err:
        # slycot's SlycotArithmeticError is an ArithmeticError; scipy's solver raises
        # LinAlgError / ValueError (LinAlgError is a ValueError)
        raise InfeasibleDesignError(
            f"LQR has no stabilising solution for these weights ({err}); every "
            "unstable or marginal mode must be controllable by the forces and seen by a "
            "weighted output"
        ) from err
    K = np.asarray(K) @ T  # on the plant's own states (K V = 0: blind to the warp)
    if deflection:
        sensors, M = road_invariant_sensors(plant)
        loop_plant = plant
        gain = -K @ M
    else:
        loop_plant = with_state_outputs(plant)
        sensors = state_signal_names(plant)
        gain = -K
    controller = static_controller(gain, sensors, forces, name=name)
    info = {
        "weights": dict(weights), "force_weight": force_weight,
        "coordinates": "deflection" if deflection else
        ("absolute" if road_idx else "deflection (velocity-input plant)"),
        "states": list(plant.state_labels),
        "sensors": list(sensors),
        "measurability": {s: _measurability(s) for s in sensors},
        "closed_loop_eigenvalues": np.asarray(E).tolist(),
    }
    if silent:
        info["structural_modes"] = silent.note
    return finish(name, plant, controller, {"K": K}, info, start=start,
                  loop_plant=loop_plant)
