"""LQR with weights on physical outputs.

The cost is ``J = ∫ Σ_i w_i y_i² + Σ_j r_j u_j² dt`` with ``y_i`` named plant outputs
(``heave_acc`` for comfort, ``travel``, ``tyre_defl`` or ``tyre_force``, ...) and
``u_j`` the actuator forces.  Since ``y = C x + D u`` (accelerations feed the force
through), this is the standard LQR with

    Q = C_w^T W C_w,   R = diag(r) + D_w^T W D_w,   N = C_w^T W D_w,

solved by :func:`control.lqr`.  The controller is full-state feedback ``u = -K x``.
"""

from __future__ import annotations

import control
import numpy as np

from ..closedloop import state_signal_names, with_state_outputs
from ..errors import unknown
from .result import DesignResult, finish, static_controller

__all__ = ["lqr_weights", "lqr_design"]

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
    """Q, R, N of the output-weighted cost (see module docstring)."""
    forces = [n for n in plant.input_labels if n.startswith("force")]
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


def lqr_design(plant: control.StateSpace, weights: dict, force_weight=1e-8,
               name: str = "lqr") -> DesignResult:
    """Full-state-feedback LQR from output weights.

    Parameters
    ----------
    plant : control.StateSpace
        Named plant; every state is fed back.
    weights : dict
        ``{output_name: weight}``, in 1/(unit of the output)² per s.
    force_weight : float or dict
        Weight on each actuator force [1/N²].

    Returns
    -------
    DesignResult
        ``gains["K"]`` is the gain matrix (actuators x states); ``info`` lists, per
        state, whether it could be measured on a car or needs an observer.
    """
    forces = [n for n in plant.input_labels if n.startswith("force")]
    if not forces:
        raise ValueError(
            f"lqr_design needs a plant with actuator force inputs (force, force_<corner>); "
            f"this one has only {', '.join(plant.input_labels)} -- build it with "
            "suspctl.plants (every plant has force inputs) or keep them when you select "
            "inputs")
    fi = [plant.input_labels.index(f) for f in forces]
    Q, R, N = lqr_weights(plant, weights, force_weight)
    A, B = np.asarray(plant.A), np.asarray(plant.B)[:, fi]
    try:
        K, S, E = control.lqr(A, B, Q, R, N)
    except Exception as err:  # slycot/scipy raise various types
        raise ValueError(
            f"LQR has no stabilising solution for these weights ({err}); every "
            "unstable or marginal mode must be controllable by the forces and seen by a "
            "weighted output"
        ) from err
    full = with_state_outputs(plant)
    sensors = state_signal_names(plant)
    controller = static_controller(-np.asarray(K), sensors, forces, name=name)
    info = {
        "weights": dict(weights), "force_weight": force_weight,
        "states": list(plant.state_labels),
        "measurability": {s: _measurability(s) for s in plant.state_labels},
        "closed_loop_eigenvalues": np.asarray(E).tolist(),
    }
    return finish(name, full, controller, {"K": np.asarray(K)}, info)
