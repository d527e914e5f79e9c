"""Assembly of linear multibody suspension models from springs, dampers and masses.

Every model in :mod:`suspctl.plants` is written as a list of degrees of freedom (DOFs)
with their inertias and a list of *elements*: a spring and damper in parallel whose
deflection is a linear combination of the DOFs minus a combination of the road
inputs, ``e = D q - E r``.  From that single description

* ``K = D^T diag(k) D`` and ``C = D^T diag(c) D`` are symmetric by construction,
* the road enters as ``B_r = D^T diag(k) E`` (displacement) and
  ``B_rv = D^T diag(c) E`` (velocity), and
* the same element list gives the velocity-input state space whose states are the
  element deflections (travel, tyre deflection, ...) and the DOF velocities.

so a sign slip in one equation cannot hide: there is no second, hand-written copy of
the equations to disagree with.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

__all__ = ["SecondOrderModel", "Assembly", "OutputDef"]


@dataclass(frozen=True)
class OutputDef:
    """An output as a linear combination of positions q, velocities q', accelerations
    q'', road displacements r and road velocities r'."""

    name: str
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    r: np.ndarray
    rv: np.ndarray


@dataclass(frozen=True)
class SecondOrderModel:
    """Second-order form ``M q'' + C q' + K q = B_r r + B_rv r' + B_u u``.

    Attributes
    ----------
    name : str
        Model name (used as the ``StateSpace`` name).
    dofs : tuple of str
        DOF names, e.g. ``("heave", "pitch", "wheel_front", "wheel_rear")``.
    dof_units : tuple of str
        Unit of each DOF (``"m"`` or ``"rad"``).
    mass, damping, stiffness : ndarray, shape (n, n)
        M [kg, kg·m²], C [N·s/m], K [N/m] in DOF coordinates.
    road_stiffness, road_damping : ndarray, shape (n, n_road)
        B_r and B_rv: generalised force per unit road displacement / velocity.
    force_input : ndarray, shape (n, n_force)
        B_u: generalised force per unit actuator force [N].
    corners : tuple of str
        Corner suffixes, in road/force input order (``("",)`` for the quarter car).
    elements : tuple of str
        Element names (e.g. ``"travel_fl"``, ``"tyre_defl_fl"``, ``"seat_defl"``).
    deflection_map, road_map : ndarray
        D (n_e, n) and E (n_e, n_road): element deflection ``e = D q - E r``.
    element_stiffness, element_damping : ndarray, shape (n_e,)
    outputs : tuple of OutputDef
    """

    name: str
    dofs: tuple
    dof_units: tuple
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    road_stiffness: np.ndarray
    road_damping: np.ndarray
    force_input: np.ndarray
    corners: tuple
    elements: tuple
    deflection_map: np.ndarray
    road_map: np.ndarray
    element_stiffness: np.ndarray
    element_damping: np.ndarray
    outputs: tuple = field(default=())

    # ------------------------------------------------------------------ names
    @property
    def road_inputs(self) -> list[str]:
        return [_suffixed("road", c) for c in self.corners]

    @property
    def road_velocity_inputs(self) -> list[str]:
        return [_suffixed("road_vel", c) for c in self.corners]

    @property
    def force_inputs(self) -> list[str]:
        return [_suffixed("force", c) for c in self.corners]

    @property
    def velocity_names(self) -> list[str]:
        return [_velocity_name(d) for d in self.dofs]

    # ----------------------------------------------------------- state space
    def state_space(self, road: str = "displacement") -> control.StateSpace:
        """The model as a named :class:`control.StateSpace`.

        Parameters
        ----------
        road : {"displacement", "velocity"}
            ``"displacement"``: inputs ``road_<c>`` [m] and ``force_<c>`` [N]; states
            are the DOF positions and velocities.  ``"velocity"``: inputs
            ``road_vel_<c>`` [m/s] and ``force_<c>``; states are the element
            deflections and the DOF velocities (absolute positions are then not
            outputs: they are integrals of the road, not functions of the state).

        Notes
        -----
        With tyre damping and displacement input the wheel velocity states are shifted,
        ``v = q' - M^-1 B_rv r`` (state names end in ``_shifted``), and outputs that
        depend on the road *velocity* directly (wheel acceleration, tyre force) are
        improper and left out; use ``road="velocity"`` for them.
        """
        if road == "displacement":
            return self._displacement_form()
        if road == "velocity":
            return self._velocity_form()
        raise ValueError(
            f"road = {road!r}: must be 'displacement' (inputs road_<c> [m]) or "
            "'velocity' (inputs road_vel_<c> [m/s])"
        )

    def _displacement_form(self) -> control.StateSpace:
        n = len(self.dofs)
        Minv = np.linalg.inv(self.mass)
        G = Minv @ self.road_damping  # velocity shift per unit road displacement
        shifted = np.any(np.abs(G) > 0, axis=1)
        A = np.block(
            [
                [np.zeros((n, n)), np.eye(n)],
                [-Minv @ self.stiffness, -Minv @ self.damping],
            ]
        )
        Br = np.vstack([G, Minv @ (self.road_stiffness - self.damping @ G)])
        Bu = np.vstack([np.zeros_like(self.force_input), Minv @ self.force_input])
        B = np.hstack([Br, Bu])
        n_in = B.shape[1]
        n_road = Br.shape[1]
        rows_c, rows_d, names = [], [], []
        for o in self.outputs:
            # y = q.q + v.(x_v + G r) + a.Minv(-K q - C(x_v + G r) + (B_r) r + B_u u)
            #     + (a.G + rv) r' + r.r
            improper = o.a @ G + o.rv
            if np.any(np.abs(improper) > 1e-12 * max(1.0, np.abs(improper).max())):
                continue
            cq = o.q - o.a @ Minv @ self.stiffness
            cv = o.v - o.a @ Minv @ self.damping
            d_road = o.v @ G + o.a @ Minv @ (self.road_stiffness - self.damping @ G) + o.r
            d_force = o.a @ Minv @ self.force_input
            rows_c.append(np.concatenate([cq, cv]))
            rows_d.append(np.concatenate([d_road, d_force]))
            names.append(o.name)
        C = np.array(rows_c).reshape(len(names), 2 * n)
        D = np.array(rows_d).reshape(len(names), n_in)
        states = list(self.dofs) + [
            v + ("_shifted" if s else "") for v, s in zip(self.velocity_names, shifted)
        ]
        assert n_road == len(self.corners)
        return control.ss(
            A,
            B,
            C,
            D,
            states=states,
            inputs=self.road_inputs + self.force_inputs,
            outputs=names,
            name=self.name,
        )

    def _velocity_form(self) -> control.StateSpace:
        n = len(self.dofs)
        ne = len(self.elements)
        Dm, E = self.deflection_map, self.road_map
        Minv = np.linalg.inv(self.mass)
        Ke, Ce = np.diag(self.element_stiffness), np.diag(self.element_damping)
        # e' = D q' - E r';  M q'' = -D^T Ke e - C q' + B_rv r' + B_u u
        A = np.block(
            [
                [np.zeros((ne, ne)), Dm],
                [-Minv @ Dm.T @ Ke, -Minv @ self.damping],
            ]
        )
        Brv = np.vstack([-E, Minv @ self.road_damping])
        Bu = np.vstack([np.zeros((ne, self.force_input.shape[1])), Minv @ self.force_input])
        B = np.hstack([Brv, Bu])
        rows_c, rows_d, names = [], [], []
        pinv = np.linalg.pinv(np.hstack([Dm, -E]).T)
        for o in self.outputs:
            # position part must be a combination L of the deflections:
            # o.q q + o.r r = L (D q - E r)
            target = np.concatenate([o.q, o.r])
            L = pinv @ target
            L[np.abs(L) < 1e-9 * max(1.0, np.abs(L).max())] = 0.0
            if not np.allclose(np.hstack([Dm, -E]).T @ L, target, atol=1e-10):
                continue  # an absolute position: not a function of the state
            acc_e = -o.a @ Minv @ Dm.T @ Ke
            acc_v = -o.a @ Minv @ self.damping
            ce = L + acc_e
            cv = o.v + acc_v
            d_road = o.rv + o.a @ Minv @ self.road_damping
            d_force = o.a @ Minv @ self.force_input
            rows_c.append(np.concatenate([ce, cv]))
            rows_d.append(np.concatenate([d_road, d_force]))
            names.append(o.name)
        C = np.array(rows_c).reshape(len(names), ne + n)
        D = np.array(rows_d).reshape(len(names), B.shape[1])
        return control.ss(
            A + 0.0,
            B + 0.0,
            C + 0.0,
            D + 0.0,
            states=list(self.elements) + self.velocity_names,
            inputs=self.road_velocity_inputs + self.force_inputs,
            outputs=names,
            name=self.name,
        )


def _suffixed(base: str, corner: str) -> str:
    return f"{base}_{corner}" if corner else base


def _velocity_name(dof: str) -> str:
    """heave -> heave_vel, pitch -> pitch_rate, wheel_fl -> wheel_vel_fl, ..."""
    if dof in ("pitch", "roll", "axle_roll"):
        return f"{dof}_rate"
    if dof.startswith("wheel_"):
        return "wheel_vel_" + dof[len("wheel_"):]
    return f"{dof}_vel"


class Assembly:
    """Builder for a :class:`SecondOrderModel`.

    Points are given as ``{dof_name: coefficient}`` dictionaries, e.g. the front-left
    body corner of a full car is ``{"heave": 1, "pitch": -a, "roll": +l}``.
    """

    def __init__(self, name: str, corners: tuple[str, ...]):
        self.name = name
        self.corners = tuple(corners)
        self._dofs: list[str] = []
        self._units: list[str] = []
        self._inertia: list[float] = []
        self._elements: list[tuple[str, float, float, dict, dict]] = []
        self._forces: dict[str, tuple[dict, dict]] = {}
        self._outputs: list[tuple] = []

    # ---------------------------------------------------------------- building
    def dof(self, name: str, inertia: float, unit: str = "m") -> None:
        self._dofs.append(name)
        self._units.append(unit)
        self._inertia.append(float(inertia))

    def element(self, name, stiffness, damping, plus: dict, minus: dict | None = None,
                road: dict | None = None) -> None:
        """Spring k and damper c in parallel with deflection ``plus - minus - road``.

        ``road`` maps corner suffixes to coefficients of the road displacement.
        """
        combined = dict(plus)
        for k, v in (minus or {}).items():
            combined[k] = combined.get(k, 0.0) - v
        self._elements.append((name, float(stiffness), float(damping), combined, dict(road or {})))

    def force(self, corner: str, on_body: dict, on_wheel: dict) -> None:
        """Actuator of ``corner``: +F on the body point, -F on the wheel point."""
        self._forces[corner] = (dict(on_body), dict(on_wheel))

    def output(self, name, q=None, v=None, a=None, r=None, rv=None) -> None:
        """Output as combination of positions/velocities/accelerations (DOF dicts) and
        road displacement/velocity (corner dicts)."""
        self._outputs.append((name, q or {}, v or {}, a or {}, r or {}, rv or {}))

    # ------------------------------------------------------------------ result
    def _vec(self, coeffs: dict) -> np.ndarray:
        out = np.zeros(len(self._dofs))
        for k, v in coeffs.items():
            out[self._dofs.index(k)] += v
        return out

    def _road_vec(self, coeffs: dict) -> np.ndarray:
        out = np.zeros(len(self.corners))
        for k, v in coeffs.items():
            out[self.corners.index(k)] += v
        return out

    def build(self) -> SecondOrderModel:
        n = len(self._dofs)
        D = np.array([self._vec(e[3]) for e in self._elements]).reshape(-1, n)
        E = np.array([self._road_vec(e[4]) for e in self._elements]).reshape(-1, len(self.corners))
        ke = np.array([e[1] for e in self._elements])
        ce = np.array([e[2] for e in self._elements])
        K = D.T @ np.diag(ke) @ D
        C = D.T @ np.diag(ce) @ D
        Bu = np.zeros((n, len(self.corners)))
        for j, corner in enumerate(self.corners):
            body, wheel = self._forces[corner]
            Bu[:, j] = self._vec(body) - self._vec(wheel)
        outputs = tuple(
            OutputDef(
                name=o[0],
                q=self._vec(o[1]),
                v=self._vec(o[2]),
                a=self._vec(o[3]),
                r=self._road_vec(o[4]),
                rv=self._road_vec(o[5]),
            )
            for o in self._outputs
        )
        return SecondOrderModel(
            name=self.name,
            dofs=tuple(self._dofs),
            dof_units=tuple(self._units),
            mass=np.diag(self._inertia),
            damping=C,
            stiffness=K,
            road_stiffness=D.T @ np.diag(ke) @ E,
            road_damping=D.T @ np.diag(ce) @ E,
            force_input=Bu,
            corners=self.corners,
            elements=tuple(e[0] for e in self._elements),
            deflection_map=D,
            road_map=E,
            element_stiffness=ke,
            element_damping=ce,
            outputs=outputs,
        )
