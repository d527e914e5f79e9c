"""The PID/PD controller with a filtered derivative, as a named state-space system.

The controller acts on one measured signal ``e`` (regulated to zero):

    command = -(Kp e + Ki ∫e dt + Kd s/(τ s + 1) e)

and the command is distributed to the actuators by a fixed vector (``output_map``),
e.g. ``[1]`` for the quarter car's ``force`` or the roll column of the
input-decoupling transformation ``[1/T, -1/T]`` when the command is a roll torque.
The derivative is filtered by a first-order lag of time constant ``tau`` [s] (004's
lead-lag block), which also keeps the loop proper.
"""

from __future__ import annotations

import control
import numpy as np

__all__ = ["pid_controller", "pid_matrices"]


def _check_gain(name: str, value: float) -> float:
    v = float(value)
    if not (np.isfinite(v) and v >= 0):
        raise ValueError(f"{name} = {value!r}: must be finite and >= 0")
    return v


def pid_matrices(kp, ki, kd, tau: float):
    """Stacked state-space matrices of ``-(kp + ki/s + kd s/(tau s + 1))`` for arrays
    of gains (the same structure for all: an integrator state when any ki > 0, a
    filter state when any kd > 0).

    Parameters
    ----------
    kp : array_like
        Proportional gains (actuator unit per measurement unit, e.g. N/m).
    ki : array_like
        Integral gains (e.g. N/(m·s)).
    kd : array_like
        Derivative gains (e.g. N·s/m).
    tau : float
        Derivative filter time constant [s].

    Returns
    -------
    A, B, C, D : ndarray
        Shapes (N, q, q), (N, q, 1), (N, 1, q), (N, 1, 1).
    """
    kp, ki, kd = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (kp, ki, kd))
    N = max(kp.size, ki.size, kd.size)
    kp, ki, kd = (np.broadcast_to(x, (N,)) for x in (kp, ki, kd))
    has_i, has_d = bool(np.any(ki > 0)), bool(np.any(kd > 0))
    q = int(has_i) + int(has_d)
    A = np.zeros((N, q, q))
    B = np.zeros((N, q, 1))
    C = np.zeros((N, 1, q))
    D = np.zeros((N, 1, 1))
    D[:, 0, 0] = -kp
    k = 0
    if has_i:  # x_i' = e ; command -= ki x_i
        B[:, k, 0] = 1.0
        C[:, 0, k] = -ki
        k += 1
    if has_d:  # x_d' = (e - x_d)/tau ; derivative estimate (e - x_d)/tau
        A[:, k, k] = -1.0 / tau
        B[:, k, 0] = 1.0 / tau
        C[:, 0, k] = kd / tau
        D[:, 0, 0] -= kd / tau
    return A, B, C, D


def pid_controller(kp: float, ki: float = 0.0, kd: float = 0.0, tau: float = 0.005,
                   measurement: str = "travel", actuators=("force",), output_map=None,
                   name: str = "pid") -> control.StateSpace:
    """PID controller with filtered derivative as a named state space.

    Parameters
    ----------
    kp, ki, kd : float
        Gains in actuator units per measurement unit (e.g. N/m, N/(m·s), N·s/m for a
        travel measurement and a force, or N·m/rad ... for a roll-torque command).
    tau : float
        Derivative filter time constant [s].
    measurement : str
        Plant output regulated to zero.
    actuators : sequence of str
        Plant force inputs driven.
    output_map : array_like, optional
        Actuator force per unit command (default: 1 for each actuator).
    name : str
        The controller's system name.

    Returns
    -------
    control.StateSpace
        Input ``measurement``; outputs ``actuators``.
    """
    kp, ki, kd = (_check_gain(n, v) for n, v in (("kp", kp), ("ki", ki), ("kd", kd)))
    if not (np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau = {tau!r}: must be finite and > 0 [s]")
    actuators = list(actuators)
    m = np.ones(len(actuators)) if output_map is None else np.asarray(output_map, dtype=float)
    if m.shape != (len(actuators),):
        raise ValueError(f"output_map must have one entry per actuator {actuators}")
    A, B, C, D = (x[0] for x in pid_matrices(kp, ki, kd, tau))
    states = (["integral"] if ki > 0 else []) + (["derivative_filter"] if kd > 0 else [])
    return control.ss(A, B, m[:, None] @ C, m[:, None] @ D, inputs=[measurement],
                      outputs=actuators, states=states, name=name)
