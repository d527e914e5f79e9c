"""Skyhook damping: the ideal (active) law and the clipped semi-active damper.

Ideal skyhook: each corner's actuator pushes against the body's absolute vertical
velocity above it, ``F_c = -c_sky v_body,c`` -- a damper to an inertial "sky".  A
linear controller (:func:`skyhook_design`).

Clipped (semi-active) skyhook: a controllable damper replaces the passive one.  It
can only produce force against the relative velocity ``v_rel = travel_vel`` (it
dissipates), with a coefficient between ``c_min`` and ``c_max``:

    c = clip(c_sky v_body / v_rel, c_min, c_max)  if v_body v_rel > 0
    c = c_min                                      otherwise
    F = -c v_rel

so its power ``F v_rel = -c v_rel² <= 0`` at all times.  This is a nonlinear system;
:meth:`SemiActiveSkyhook.simulate` integrates it (``scipy.integrate.solve_ivp``) with
the road interpolated linearly between samples.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import control
import numpy as np
from scipy.integrate import solve_ivp

from ..params import FullCar, HalfCarPitch, HalfCarRoll, QuarterCar
from ..plants import plant as build_plant
from ..sim import Response, _check_time, _input_array
from .result import DesignResult, finish, static_controller

__all__ = ["skyhook_design", "SemiActiveSkyhook", "clipped_skyhook", "body_velocity_sensor"]


def _forces(plant) -> list[str]:
    return [n for n in plant.input_labels if n.startswith("force")]


def body_velocity_sensor(force: str) -> str:
    """Body velocity signal above an actuator (``heave_vel`` for the quarter car)."""
    return "heave_vel" if force == "force" else "body_vel_" + force[len("force_"):]


def skyhook_design(plant: control.StateSpace, c_sky: float | dict, name: str = "skyhook") -> DesignResult:
    """Ideal skyhook on every corner of a plant.

    Parameters
    ----------
    plant : control.StateSpace
        Displacement or velocity form (needs ``heave_vel`` or ``body_vel_<c>``).
    c_sky : float or dict
        Skyhook coefficient [N·s/m], one for all corners or ``{force_name: c}``.
    """
    actuators = _forces(plant)
    coeff = {a: float(c_sky[a] if isinstance(c_sky, dict) else c_sky) for a in actuators}
    for a, c in coeff.items():
        if not (np.isfinite(c) and c >= 0):
            raise ValueError(f"c_sky[{a!r}] = {c!r}: must be finite and >= 0 [N·s/m]")
    sensors = [body_velocity_sensor(a) for a in actuators]
    K = -np.diag([coeff[a] for a in actuators])
    controller = static_controller(K, sensors, actuators, name=name)
    return finish(name, plant, controller, {f"c_sky_{a}": c for a, c in coeff.items()},
                  {"law": "F_c = -c_sky * body velocity above corner c (ideal, active)"})


def _without_strut_damping(params):
    """The same car with its passive strut dampers removed (the semi-active damper
    replaces them)."""
    if isinstance(params, QuarterCar):
        return dataclasses.replace(params, damping=0.0)
    if isinstance(params, (HalfCarPitch, HalfCarRoll, FullCar)):
        changes = {name: dataclasses.replace(c, damping=0.0) for name, c in params.corners.items()}
        return dataclasses.replace(params, **changes)
    raise TypeError(f"no semi-active model for {type(params).__name__}")


@dataclass(frozen=True)
class SemiActiveSkyhook:
    """Clipped skyhook damper on every corner (see module docstring).

    Attributes
    ----------
    plant : control.StateSpace
        The car without its passive strut dampers, displacement form.
    c_sky, c_min, c_max : float
        Skyhook coefficient and the damper's bounds [N·s/m].
    """

    plant: control.StateSpace
    c_sky: float
    c_min: float
    c_max: float

    @property
    def actuators(self) -> list[str]:
        return _forces(self.plant)

    def damping(self, v_body: np.ndarray, v_rel: np.ndarray) -> np.ndarray:
        """Damper coefficient demanded by the clipped skyhook law [N·s/m]."""
        v_body, v_rel = np.asarray(v_body, float), np.asarray(v_rel, float)
        dissipative = v_body * v_rel > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(dissipative, self.c_sky * v_body / np.where(v_rel == 0, 1, v_rel), 0.0)
        return np.where(dissipative, np.clip(ratio, self.c_min, self.c_max), self.c_min)

    def simulate(self, road, t, rtol: float = 1e-8, **road_kwargs) -> Response:
        """Nonlinear simulation on a road.

        Returns a :class:`~suspctl.sim.Response` whose outputs are the plant outputs,
        the damper forces ``force_<c>`` [N], their coefficients ``damping_<c>``
        [N·s/m] and powers ``power_<c>`` = force · travel rate [W] (never positive).
        """
        p = self.plant
        t, _ = _check_time(t)
        u_all = _input_array(p, road, t, road_kwargs)
        A, B, C, D = (np.asarray(x) for x in (p.A, p.B, p.C, p.D))
        fi = [p.input_labels.index(a) for a in self.actuators]
        ri = [k for k in range(len(p.input_labels)) if k not in fi]
        iv = [p.output_labels.index(body_velocity_sensor(a)) for a in self.actuators]
        ir = [p.output_labels.index(a.replace("force", "travel_vel")) for a in self.actuators]
        if np.any(D[np.ix_(iv + ir, fi)]) or np.any(D[np.ix_(iv + ir, ri)]):
            raise ValueError("velocity sensors with feedthrough are not supported")
        road_u = u_all[ri]

        def road_at(tt):
            return np.array([np.interp(tt, t, r) for r in road_u])

        def force(x):
            vb, vr = C[iv] @ x, C[ir] @ x
            return -self.damping(vb, vr) * vr

        def rhs(tt, x):
            return A @ x + B[:, ri] @ road_at(tt) + B[:, fi] @ force(x)

        sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(A.shape[0]), t_eval=t, rtol=rtol,
                        atol=1e-10, max_step=float(t[1] - t[0]) * 4)
        if not sol.success:
            raise RuntimeError(f"semi-active simulation failed: {sol.message}")
        X = sol.y
        vb, vr = C[iv] @ X, C[ir] @ X
        c = self.damping(vb, vr)
        F = -c * vr
        U = u_all.copy()
        U[fi] = F
        Y = C @ X + D @ U
        names = list(p.output_labels)
        extra, extra_names = [], []
        for k, a in enumerate(self.actuators):
            corner = a[len("force"):]
            extra += [F[k], c[k], F[k] * vr[k]]
            extra_names += [a, "damping" + corner, "power" + corner]
        return Response(t, np.vstack([Y] + [np.atleast_2d(e) for e in extra]),
                        tuple(names + extra_names), U, tuple(p.input_labels),
                        f"{p.name}_semi_active", X[:, -1])


def clipped_skyhook(params, c_sky: float, c_min: float, c_max: float) -> SemiActiveSkyhook:
    """Semi-active clipped skyhook for a parameter set (dampers replaced).

    Parameters
    ----------
    params : QuarterCar, HalfCarPitch, HalfCarRoll or FullCar
    c_sky : float
        Skyhook coefficient [N·s/m].
    c_min, c_max : float
        Bounds of the controllable damper [N·s/m], ``0 <= c_min <= c_max``.
    """
    for name, v in (("c_sky", c_sky), ("c_min", c_min), ("c_max", c_max)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name} = {v!r}: must be finite and >= 0 [N·s/m]")
    if c_min > c_max:
        raise ValueError(f"c_min = {c_min} exceeds c_max = {c_max}")
    return SemiActiveSkyhook(build_plant(_without_strut_damping(params)), float(c_sky),
                             float(c_min), float(c_max))
