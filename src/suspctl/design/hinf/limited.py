"""H-infinity state feedback with a suspension's limits, for any car, in one call.

:func:`hinf_limited` is the recipe the comparison study uses, made a library call:
the car's displacement-input plant designed on deflection coordinates (the velocity
form's coordinates without the full car's road-warp integrator, so every car form is
accepted), comfort on the body accelerations with a small weight on the forces, and
three energy-to-peak limits (:class:`~suspctl.design.PeakConstraint`) at every
corner -- suspension travel, dynamic tyre load (as tyre deflection against its static
value: the wheel stays on the road) and actuator force -- for every road-velocity
disturbance of energy ``||ṙ||₂² <= E`` [m²/s].

Which energy.  The limits can be guaranteed only up to an energy ``E_max`` that
depends on the car and the limits; :func:`hinf_limited` computes it first, by one
semidefinite program (minimise ``ν = 1/E`` over a common ``Q, Y`` with the Lyapunov
inequality ``A_cl Q + Q A_cl' + B1 B1' < 0`` and each limit's row
``[[ν s_max², c Q + d Y], [*, Q]] >= 0``; the reachable-set bound of
:mod:`.state_feedback` is then valid for every ``E < 1/ν``), solved by the rule of :mod:`.lmi`.
``energy=None`` designs at ``backoff · E_max`` (default half of it, so the limits do
not use up every degree of freedom and γ stays close to the unconstrained optimum);
an explicit ``energy`` above ``E_max`` is refused at once with
:class:`~suspctl.errors.InfeasibleDesignError` stating ``E_max`` (a certified number,
not a solver's failure).
"""

from __future__ import annotations

import numpy as np

from ...errors import InfeasibleDesignError, SolverError
from ...model import require_model
from ...plants import static_tyre_deflections
from ...signals import signal_name
from ..lqr import road_displacement_inputs
from .lmi import LMI_STRICTNESS, solve_verified, symmetric
from .state_feedback import PeakConstraint, StateFeedbackHinfDesign, _lmi_setup, hinf_state_feedback

__all__ = ["hinf_limited", "limited_energy_max"]

_BODY_ACCELERATIONS = ("heave_acc", "pitch_acc", "roll_acc", "seat_acc")


def _setup(model, stroke, force_max, tyre_load_ratio, disturbances, comfort, force_weight):
    m = require_model(model, "hinf_limited")
    for what, v in (("stroke", stroke), ("force_max", force_max),
                    ("tyre_load_ratio", tyre_load_ratio), ("force_weight", force_weight)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{what} = {v!r}: must be finite and > 0 (SI units)")
    disp = m.with_road("displacement")
    p = disp.plant
    roads = [p.input_labels[i] for i in road_displacement_inputs(p)]
    if disturbances is None:
        disturbances = roads
    else:
        disturbances = [disturbances] if isinstance(disturbances, str) else list(disturbances)
        # a velocity-form name (road_vel_fl) means the same road input
        disturbances = [d.replace("road_vel", "road") for d in disturbances]
        bad = [d for d in disturbances if d not in roads]
        if bad:
            from ...errors import unknown

            raise unknown("road input", bad[0], roads)
    if comfort is None:
        comfort = {n: 1.0 for n in _BODY_ACCELERATIONS if n in p.output_labels}
    performance = {**dict(comfort), "force": float(force_weight)}
    defl = static_tyre_deflections(disp.params)  # the car's own equilibrium
    limits = [("travel", c, stroke) for c in defl] + \
        [("tyre_defl", c, tyre_load_ratio * d) for c, d in defl.items()]
    return disp, p, disturbances, performance, limits


def _constraints(limits, force_max, energy):
    cons = [PeakConstraint(signal_name(kind, c), lim, energy) for kind, c, lim in limits]
    return cons + [PeakConstraint("force", force_max, energy)]


def _energy_max(p, disturbances, performance, limits, force_max):
    """``E_max`` [m²/s] by one SDP (module docstring) and the solver's attempts."""
    import cvxpy as cp

    d = _lmi_setup(p, disturbances, performance, None,
                   _constraints(limits, force_max, 1.0), True, "deflection")
    A, B1, B2 = d.vertices[0][0], d.vertices[0][1], d.vertices[0][2]
    n, m, nw = A.shape[0], B2.shape[1], B1.shape[1]
    Q = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    nu = cp.Variable()
    AQ = A @ Q + B2 @ Y
    cons = [Q >> LMI_STRICTNESS * np.eye(n),
            symmetric(cp.bmat([[AQ + AQ.T, B1], [B1.T, -np.eye(nw)]]))
            << -LMI_STRICTNESS * np.eye(n + nw)]
    for rows in d.cons_s:
        for r, q, _ in rows:
            row = r[None, :] @ Q + q[None, :] @ Y
            cons.append(symmetric(cp.bmat([[nu * np.ones((1, 1)), row], [row.T, Q]])) >> 0)
    prob = cp.Problem(cp.Minimize(nu), cons)
    outcome = solve_verified(prob, "energy bound of the limits (hinf_limited)")
    if not outcome.is_result or nu.value is None or not nu.value > 0:
        raise SolverError("the energy bound of the limits could not be computed "
                          f"({'; '.join(outcome.attempts)}); check the limits' units")
    return 1.0 / float(nu.value), outcome.attempts


def limited_energy_max(model, stroke: float, force_max: float, tyre_load_ratio: float = 1.0,
                       disturbances=None) -> float:
    """The largest road-velocity energy for which a state feedback can keep the limits.

    Parameters
    ----------
    model : CarModel
        Any car, either road form.
    stroke : float
        Peak suspension travel allowed at every corner [m].
    force_max : float
        Peak actuator force allowed at every corner [N].
    tyre_load_ratio : float
        Peak dynamic tyre load over static load allowed (1: the wheel stays on the
        road), imposed as tyre deflection <= ratio · static tyre deflection.
    disturbances : list of str, optional
        Road inputs the energy enters through (default every corner's;
        ``["road_fl", "road_rl"]`` for a bump under the left side only).

    Returns
    -------
    float
        ``E_max`` [m²/s]: for every ``E < E_max`` some state feedback keeps every
        limit for every road-velocity disturbance of energy ``<= E``.

    Raises
    ------
    SolverError
        The SDP gave no result by the rule of :mod:`.lmi`.
    """
    _, p, dist, perf, limits = _setup(model, stroke, force_max, tyre_load_ratio,
                                      disturbances, None, 1e-3)
    return _energy_max(p, dist, perf, limits, force_max)[0]


def hinf_limited(model, stroke: float, force_max: float, tyre_load_ratio: float = 1.0,
                 energy: float | None = None, backoff: float = 0.5, disturbances=None,
                 comfort: dict | None = None, force_weight: float = 1e-3,
                 name: str = "hinf_limited") -> StateFeedbackHinfDesign:
    """H-infinity state feedback with travel, tyre-load and force limits on any car.

    Parameters
    ----------
    model : CarModel
        Any car (quarter, pitch or roll half car, full car with or without seat and
        absorber), in either road form: the design is made on the displacement form
        in deflection coordinates (module docstring), whose controller reads
        travel, tyre deflection and velocities -- outputs of both forms.
    stroke : float
        Peak suspension travel allowed at every corner [m].
    force_max : float
        Peak actuator force allowed at every corner [N].
    tyre_load_ratio : float
        Peak dynamic tyre load over static load allowed (default 1: the wheel stays
        on the road), imposed on the tyre deflection (exact without tyre damping).
    energy : float, optional
        Road-velocity energy ``||ṙ||₂²`` [m²/s] for which the limits must hold.
        Default ``backoff · E_max``.
    backoff : float
        Share of ``E_max`` designed for when ``energy`` is not given, in (0, 1].
    disturbances : list of str, optional
        Road inputs (default every corner's); e.g. ``["road_fl", "road_rl"]`` for a
        bump under the left side only (``road_vel_*`` names are accepted).
    comfort : dict, optional
        ``{output: weight}`` of the comfort objective (default 1 on every body and seat
        acceleration the plant outputs: ``heave_acc``, ``pitch_acc``, ``roll_acc``,
        ``seat_acc``).
    force_weight : float
        Weight of every actuator force in the objective [1/N] (default 1e-3).
    name : str
        Name of the design.

    Returns
    -------
    StateFeedbackHinfDesign
        As :func:`~suspctl.design.hinf_state_feedback`; ``info`` adds ``energy`` and
        ``energy_max`` [m²/s], ``limits`` (stroke [m], force_max [N],
        tyre_load_ratio [-]) and a note; ``peaks`` holds each limited signal's exact
        worst case beside its limit.

    Raises
    ------
    InfeasibleDesignError
        ``energy`` exceeds ``E_max`` (the message states it).
    SolverError
        A solve gave no result by the rule of :mod:`.lmi`.
    TypeError
        ``model`` is not a :class:`~suspctl.model.CarModel`.

    Examples
    --------
    >>> from suspctl import presets
    >>> from suspctl.model import car_model
    >>> d = hinf_limited(car_model(presets.get("study002").params), stroke=0.08,
    ...                  force_max=2500.0)
    >>> d.gamma_achieved <= d.gamma_lmi * (1 + 1e-3)
    True
    """
    if not 0.0 < backoff <= 1.0:
        raise ValueError(f"backoff = {backoff!r}: must be in (0, 1]")
    _disp, p, dist, perf, limits = _setup(model, stroke, force_max, tyre_load_ratio,
                                         disturbances, comfort, force_weight)
    e_max, attempts = _energy_max(p, dist, perf, limits, force_max)
    if energy is None:
        energy = backoff * e_max
    elif not (np.isfinite(energy) and energy > 0):
        raise ValueError(f"energy = {energy!r}: must be finite and > 0 [m²/s]")
    elif energy > e_max * (1 + 1e-6):
        raise InfeasibleDesignError(
            f"no state feedback keeps travel <= {stroke:g} m, tyre load ratio <= "
            f"{tyre_load_ratio:g} and force <= {force_max:g} N for every road-velocity "
            f"disturbance of energy {energy:.4g} m²/s through {', '.join(dist)}: the largest "
            f"energy these limits can be guaranteed for is E_max = {e_max:.4g} m²/s (a "
            "certified bound); lower the energy or raise the limits")
    design = hinf_state_feedback(p, dist, perf, constraints=_constraints(limits, force_max,
                                                                         energy), name=name)
    design.info.update({
        "energy": float(energy), "energy_max": float(e_max),
        "limits": {"stroke": float(stroke), "force_max": float(force_max),
                   "tyre_load_ratio": float(tyre_load_ratio)},
        "energy_max_attempts": list(attempts),
    })
    design.info["notes"] = list(design.info["notes"]) + [
        f"limits guaranteed for every road-velocity disturbance of energy <= {energy:.4g} "
        f"m²/s through {', '.join(dist)} ({energy / e_max:.0%} of E_max = {e_max:.4g} m²/s, "
        "the largest energy any state feedback can keep these limits for); tyre load "
        "limited through the tyre deflection (static deflection x ratio)"]
    return design
