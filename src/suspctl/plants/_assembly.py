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

from dataclasses import dataclass, field, replace

import control
import numpy as np

from ..signals import base_of, corner_of, force_input, road_input, signal_name

__all__ = ["SecondOrderModel", "StateMatrices", "Assembly", "OutputDef", "vecmat"]


@dataclass(frozen=True)
class OutputDef:
    """An output as a linear combination of positions q, velocities q', accelerations
    q'', road displacements r and road velocities r', plus optionally ``scale`` times
    the force of element ``element`` (``k e + c e'``), so that outputs such as the
    tyre force follow the element's stiffness and damping in batched models."""

    name: str
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    r: np.ndarray
    rv: np.ndarray
    element: int | None = None
    scale: float = 0.0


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
        return [road_input(c) for c in self.corners]

    @property
    def road_velocity_inputs(self) -> list[str]:
        return [road_input(c, velocity=True) for c in self.corners]

    @property
    def force_inputs(self) -> list[str]:
        return [force_input(c) for c in self.corners]

    @property
    def velocity_names(self) -> list[str]:
        return [_velocity_name(d) for d in self.dofs]

    # ----------------------------------------------------------- state space
    @property
    def batch_shape(self) -> tuple:
        """Leading batch dimensions (``()`` for a single model)."""
        return self.mass.shape[:-2]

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
        if self.batch_shape:
            raise ValueError(
                "a batched model has no single StateSpace; use "
                "suspctl.plants.PlantBatch / model.matrices(road) instead"
            )
        m = self.matrices(road)
        return control.ss(m.A, m.B, m.C, m.D, states=list(m.states),
                          inputs=list(m.inputs), outputs=list(m.outputs), name=self.name)

    def matrices(self, road: str = "displacement") -> StateMatrices:
        """State-space matrices (batched when the model is) and signal names.

        Parameters
        ----------
        road : {"displacement", "velocity"}
            The road input: displacement ``road_<c>`` [m] or velocity ``road_vel_<c>``
            [m/s].

        Returns
        -------
        StateMatrices
        """
        if road == "displacement":
            return self._displacement_form()
        if road == "velocity":
            return self._velocity_form()
        raise ValueError(
            f"road = {road!r}: must be 'displacement' (inputs road_<c> [m]) or "
            "'velocity' (inputs road_vel_<c> [m/s])"
        )

    def output_coefficients(self, o: OutputDef):
        """Effective coefficients of an output on positions, velocities, accelerations,
        road displacements and road velocities (batched if the model is).

        Parameters
        ----------
        o : OutputDef
            One of :attr:`outputs`.

        Returns
        -------
        tuple of ndarray
            ``(q, v, a, r, rv)``; an element output (a spring or damper force) is
            expanded through the element's stiffness and damping.
        """
        if o.element is None:
            return o.q, o.v, o.a, o.r, o.rv
        e = o.element
        k = o.scale * self.element_stiffness[..., e, None]
        c = o.scale * self.element_damping[..., e, None]
        Dm, E = self.deflection_map[e], self.road_map[e]
        return o.q + k * Dm, o.v + c * Dm, o.a + 0 * k, o.r - k * E, o.rv - c * E

    def _displacement_form(self) -> StateMatrices:
        n = len(self.dofs)
        bs = self.batch_shape
        Minv = np.linalg.inv(self.mass)
        G = Minv @ self.road_damping  # velocity shift per unit road displacement
        shifted = np.any(np.abs(G) > 0, axis=tuple(range(len(bs))) + (-1,)) if bs else \
            np.any(np.abs(G) > 0, axis=-1)
        zeros = np.zeros(bs + (n, n))
        A = np.concatenate(
            [
                np.concatenate([zeros, np.broadcast_to(np.eye(n), bs + (n, n))], axis=-1),
                np.concatenate([-Minv @ self.stiffness, -Minv @ self.damping], axis=-1),
            ],
            axis=-2,
        )
        Br = np.concatenate([G, Minv @ (self.road_stiffness - self.damping @ G)], axis=-2)
        Bu = np.concatenate([np.zeros_like(Minv @ self.force_input),
                             Minv @ self.force_input], axis=-2)
        B = np.concatenate([Br, Bu], axis=-1)
        rows, names = [], []
        for o in self.outputs:
            # y = q.q + v.(x_v + G r) + a.Minv(-K q - C(x_v + G r) + B_r r + B_u u)
            #     + (a.G + rv) r' + r.r ; the r' term makes an output improper
            oq, ov, oa, orr, orv = self.output_coefficients(o)
            improper = vecmat(oa, G) + orv
            if np.any(np.abs(improper) > 1e-12 * max(1.0, float(np.abs(improper).max()))):
                continue
            cq = oq - vecmat(oa, Minv, self.stiffness)
            d_road = (vecmat(ov, G) + vecmat(oa, Minv, self.road_stiffness - self.damping @ G)
                      + orr)
            rows.append(self._output_rows(Minv, cq, ov, oa, d_road))
            names.append(o.name)
        C, D = (np.stack(part, axis=-2) for part in zip(*rows))
        states = list(self.dofs) + [
            v + ("_shifted" if s else "") for v, s in zip(self.velocity_names, shifted)
        ]
        return StateMatrices(A + 0.0, B + 0.0, C + 0.0, D + 0.0, tuple(states),
                             tuple(self.road_inputs + self.force_inputs), tuple(names))

    def _velocity_form(self) -> StateMatrices:
        n = len(self.dofs)
        ne = len(self.elements)
        bs = self.batch_shape
        Dm, E = self.deflection_map, self.road_map
        Minv = np.linalg.inv(self.mass)
        Ke = self.element_stiffness[..., :, None] * np.eye(ne)
        # e' = D q' - E r';  M q'' = -D^T Ke e - C q' + B_rv r' + B_u u
        A = np.concatenate(
            [
                np.concatenate([np.zeros(bs + (ne, ne)), np.broadcast_to(Dm, bs + (ne, n))],
                               axis=-1),
                np.concatenate([-Minv @ Dm.T @ Ke, -Minv @ self.damping], axis=-1),
            ],
            axis=-2,
        )
        Brv = np.concatenate([np.broadcast_to(-E, bs + E.shape), Minv @ self.road_damping],
                             axis=-2)
        Bu = np.concatenate([np.zeros(bs + (ne, len(self.corners))),
                             Minv @ self.force_input], axis=-2)
        B = np.concatenate([Brv, Bu], axis=-1)
        rows, names = [], []
        structure = np.hstack([Dm, -E]).T
        pinv = np.linalg.pinv(structure)
        for o in self.outputs:
            # position part must be a combination L of the deflections:
            # q.q + r.r = L (D q - E r)
            oq, ov, oa, orr, orv = self.output_coefficients(o)
            lead = np.broadcast_shapes(np.shape(oq)[:-1], np.shape(orr)[:-1])
            target = np.concatenate([np.broadcast_to(oq, lead + np.shape(oq)[-1:]),
                                     np.broadcast_to(orr, lead + np.shape(orr)[-1:])], axis=-1)
            L = target @ pinv.T
            scale = max(1.0, float(np.abs(L).max()))
            L = np.where(np.abs(L) < 1e-9 * scale, 0.0, L)
            if not np.allclose(L @ structure.T, target, atol=1e-10 * scale):
                continue  # an absolute position: not a function of the state
            ce = L - vecmat(oa, Minv, Dm.T @ Ke)
            d_road = orv + vecmat(oa, Minv, self.road_damping)
            rows.append(self._output_rows(Minv, ce, ov, oa, d_road))
            names.append(o.name)
        C, D = (np.stack(part, axis=-2) for part in zip(*rows))
        return StateMatrices(A + 0.0, B + 0.0, C + 0.0, D + 0.0,
                             tuple(self.elements) + tuple(self.velocity_names),
                             tuple(self.road_velocity_inputs + self.force_inputs), tuple(names))

    def _output_rows(self, Minv, c_state, ov, oa, d_road):
        """C and D rows of one output: ``c_state`` on the first states, the velocity
        part (with the acceleration's damping term) on the DOF velocities, and the
        acceleration's share of the actuator forces in D."""
        bs = self.batch_shape
        cv = ov - vecmat(oa, Minv, self.damping)
        d_force = vecmat(oa, Minv, self.force_input)
        return _row(bs, c_state, cv), _row(bs, d_road, d_force)

    # --------------------------------------------------------------- batching
    @staticmethod
    def stack(models: list[SecondOrderModel]) -> SecondOrderModel:
        """Stack models of identical structure into one batched model (leading axis).

        Parameters
        ----------
        models : list of SecondOrderModel
            Unbatched models with the same DOFs, elements and outputs (values may
            differ).

        Returns
        -------
        SecondOrderModel
            Batched along a new leading axis, in list order.
        """
        if not models:
            raise ValueError("stack needs at least one model")
        first = models[0]
        for m in models[1:]:
            if (m.dofs != first.dofs or m.elements != first.elements
                    or m.corners != first.corners
                    or [o.name for o in m.outputs] != [o.name for o in first.outputs]
                    or not np.array_equal(m.deflection_map, first.deflection_map)
                    or not np.array_equal(m.road_map, first.road_map)):
                raise ValueError(
                    f"cannot batch {m.name!r} with {first.name!r}: the models differ in "
                    "structure (DOFs, elements, geometry or outputs)"
                )
        return replace(
            first,
            mass=np.stack([m.mass for m in models]),
            damping=np.stack([m.damping for m in models]),
            stiffness=np.stack([m.stiffness for m in models]),
            road_stiffness=np.stack([m.road_stiffness for m in models]),
            road_damping=np.stack([m.road_damping for m in models]),
            element_stiffness=np.stack([m.element_stiffness for m in models]),
            element_damping=np.stack([m.element_damping for m in models]),
        )


@dataclass(frozen=True)
class StateMatrices:
    """A, B, C, D (with any leading batch dimensions) and the signal names.

    :class:`suspctl.plants.PlantBatch` is this with a name and exactly one leading
    (batch) dimension, validated.

    Attributes
    ----------
    A, B, C, D : ndarray
        Shapes (..., n, n), (..., n, m), (..., p, n), (..., p, m).
    states : tuple of str
        State names (n).
    inputs : tuple of str
        Input names (m): road inputs, then actuator forces.
    outputs : tuple of str
        Output names (p).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple
    inputs: tuple
    outputs: tuple


def _row(batch_shape: tuple, *parts: np.ndarray) -> np.ndarray:
    """One output row from its (possibly unbatched) parts, broadcast to the batch."""
    return np.concatenate([np.broadcast_to(p, batch_shape + np.shape(p)[-1:]) for p in parts],
                          axis=-1)


def vecmat(v: np.ndarray, *mats: np.ndarray) -> np.ndarray:
    """Row vector times matrices, batched over any leading dimensions of the matrices.

    Parameters
    ----------
    v : ndarray, shape (..., n)
        Row vector(s).
    *mats : ndarray, shape (..., n, k)
        Matrices multiplied in turn from the right.

    Returns
    -------
    ndarray, shape (..., k_last)
    """
    r = v[..., None, :]
    for m in mats:
        r = r @ m
    return r[..., 0, :]


def _velocity_name(dof: str) -> str:
    """heave -> heave_vel, pitch -> pitch_rate, wheel_fl -> wheel_vel_fl, ..."""
    base, corner = base_of(dof), corner_of(dof)
    rate = "_rate" if base in ("pitch", "roll", "axle_roll") else "_vel"
    return signal_name(base + rate, corner)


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

    def output(self, name, q=None, v=None, a=None, r=None, rv=None,
               element_force: tuple[str, float] | None = None) -> None:
        """Output as combination of positions/velocities/accelerations (DOF dicts) and
        road displacement/velocity (corner dicts), plus ``scale`` times the force of a
        named element when ``element_force = (element_name, scale)``."""
        self._outputs.append((name, q or {}, v or {}, a or {}, r or {}, rv or {},
                              element_force))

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
        element_names = [e[0] for e in self._elements]
        outputs = tuple(
            OutputDef(
                name=o[0],
                q=self._vec(o[1]),
                v=self._vec(o[2]),
                a=self._vec(o[3]),
                r=self._road_vec(o[4]),
                rv=self._road_vec(o[5]),
                element=None if o[6] is None else element_names.index(o[6][0]),
                scale=0.0 if o[6] is None else float(o[6][1]),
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
