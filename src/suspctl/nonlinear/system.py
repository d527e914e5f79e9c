"""The nonlinear car as a linear system plus a few nonlinear forces.

Every limit of :class:`~suspctl.nonlinear.Limits` is a force that the linear car does
not have, and each is a static function of signals the linear car already computes:

* tyre lift-off: a correction ``T_c = max(f_c - W_c, 0)`` on the wheel at its tyre
  contact point, where ``f_c = k_t e + c_t e'`` is the linear tyre element force
  (tension positive) and ``W_c`` the static tyre load -- so the total tyre force
  ``max(W_c - f_c, 0)`` never pulls;
* travel stops: a force along the strut, exactly where an actuator acts;
* actuator saturation and semi-active damper bounds: the applied force minus the
  (linear) commanded force, ``δ = F_applied - F_lin``;
* the force-rate limit: a correction ``ρ`` of the actuator's first-order lag.

So the nonlinear car is ``z' = A_z z + B_w w`` with exogenous inputs ``w = [road,
road slope, δ, ρ, stop forces, tyre corrections]`` and the deviations given by
``ν = φ(s)`` from the "switching signals" ``s = S_z z + S_w w`` (travel, travel rate,
tyre element force, actuator force and command).  :func:`assemble` builds these
matrices (batched over designs/cars) from the plant matrices of
:mod:`suspctl.plants` -- the same element list, no second copy of the physics -- and the
design's controller as designed, its sensors picked from the plant by name.
With every deviation zero the system *is* the linear closed loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..errors import unknown
from ..plants import SecondOrderModel, mechanics, static_tyre_load_array
from ..signals import signal_name
from .limits import Limits

__all__ = ["NonlinearSystem", "assemble", "car_model", "static_tyre_loads"]


def car_model(car) -> SecondOrderModel:
    """A batched :class:`SecondOrderModel` from a parameter set, a list of them or a
    (batched) model.

    Parameters
    ----------
    car : parameter set, list of parameter sets or SecondOrderModel
        The car(s); a single car gets a batch axis of length 1.
    """
    if isinstance(car, SecondOrderModel):
        model = car
    elif isinstance(car, (list, tuple)):
        if not car:
            raise ValueError("car: an empty list of parameter sets")
        model = SecondOrderModel.stack([car_model(c) if isinstance(c, SecondOrderModel)
                                        else mechanics(c) for c in car])
    else:
        model = mechanics(car)
    if not model.batch_shape:
        model = SecondOrderModel.stack([model])
    if len(model.batch_shape) != 1:
        raise ValueError(f"car model has batch shape {model.batch_shape}; one batch axis only")
    return model


def static_tyre_loads(model: SecondOrderModel) -> np.ndarray:
    """Static tyre load of every corner [N], shape (N, n_corners): the model's own
    equilibrium under gravity ``K q_s = -g M 1`` (translational DOFs), the one
    definition of :func:`suspctl.plants.static_tyre_load_array` (its docstring gives
    the formula).

    Parameters
    ----------
    model : SecondOrderModel
        The batched model (leading axis N).

    Raises
    ------
    suspctl.errors.LiftOffAtRestError
        A corner's load is not positive (that wheel would be off the ground at rest).
    """
    return static_tyre_load_array(model)


@dataclass
class NonlinearSystem:
    """Matrices of the nonlinear car (see module docstring); leading axis N.

    ``cols`` maps each exogenous block ("road", "slope", "delta", "rho", "stop",
    "tyre") to its slice of ``w``; ``srows`` maps each switching block ("travel",
    "travel_vel", "tyre_element", "f_lin", "command") to its slice of ``s``.

    Attributes
    ----------
    Az, Bw : numpy.ndarray
        ``z' = Az z + Bw w``: (N, nz, nz) and (N, nz, nw).
    Sz, Sw : numpy.ndarray
        Switching signals ``s = Sz z + Sw w``: (N, ns, nz) and (N, ns, nw).
    Yz, Yw : numpy.ndarray
        Outputs ``y = Yz z + Yw w``: (N, p, nz) and (N, p, nw).
    output_names : tuple of str
        Names of the p outputs.
    state_names : tuple of str
        Names of the nz states (plant, actuator and controller states).
    road_inputs : tuple of str
        The road inputs (``road_<c>`` or ``road_vel_<c>``).
    form : {"displacement", "velocity"}
        Road-input form of the plant.
    corners : tuple of str
        Corner suffixes of the car.
    actuators : tuple of str
        Actuator force inputs (``force_<c>``).
    actuator_corner : numpy.ndarray
        Index into ``corners`` of each actuator.
    cols : dict
        ``{exogenous block: slice of w}``.
    srows : dict
        ``{switching block: slice of s}``.
    loads : numpy.ndarray
        Static tyre loads (N, nc) [N].
    limits : Limits
        The nonlinearities.
    n_plant : int
        Number of plant states (the first of ``z``).
    """

    Az: np.ndarray
    Bw: np.ndarray
    Sz: np.ndarray
    Sw: np.ndarray
    Yz: np.ndarray
    Yw: np.ndarray
    output_names: tuple
    state_names: tuple
    road_inputs: tuple
    form: str
    corners: tuple
    actuators: tuple
    actuator_corner: np.ndarray
    cols: dict
    srows: dict
    loads: np.ndarray
    limits: Limits
    n_plant: int

    @property
    def N(self) -> int:
        return self.Az.shape[0]

    @property
    def nz(self) -> int:
        return self.Az.shape[1]

    @property
    def nw(self) -> int:
        return self.Bw.shape[2]

    @property
    def nu_slice(self) -> slice:
        """Slice of ``w`` holding the deviations ν = [δ, ρ, stop, tyre]."""
        return slice(self.cols["delta"].start, self.nw)


def _design_form(designs) -> str:
    if not designs:
        return "displacement"
    forms = {("velocity" if any(n.startswith("road_vel") for n in d.plant.input_labels)
              else "displacement") for d in designs}
    if len(forms) > 1:
        raise ValueError("designs mix displacement- and velocity-input plants; simulate "
                         "them separately")
    return forms.pop()


def _controller_of(design):
    c = design.controller
    if not isinstance(c, control.StateSpace):
        c = control.ss(c)
    return c


def assemble(car, limits: Limits, designs=None) -> NonlinearSystem:
    """Matrices of the nonlinear car, open loop (``designs=None``) or closed by one
    design or a list of designs of identical structure (same sensors, actuators and
    controller order).

    Parameters
    ----------
    car : parameter set, list of parameter sets or SecondOrderModel
        The car(s) (see :func:`car_model`).
    limits : Limits
        The nonlinearities that apply.
    designs : DesignResult, list of DesignResult or None
        One controller for all cars, one per car, or None (open loop).
    """
    if not isinstance(limits, Limits):
        raise TypeError(f"limits must be a suspctl.nonlinear.Limits, got {type(limits).__name__}")
    model = car_model(car)
    if designs is not None and not isinstance(designs, (list, tuple)):
        designs = [designs]
    designs = list(designs or [])
    form = _design_form(designs)
    m = model.matrices(form)
    Nc = model.batch_shape[0]
    corners = tuple(model.corners)
    nc = len(corners)
    nr = len(model.road_inputs)
    nx = m.A.shape[-1]
    A, B, C, D = m.A, m.B, m.C, m.D
    Br, Bf = B[..., :nr], B[..., nr:]
    Dr, Df = D[..., :nr], D[..., nr:]
    Minv = np.linalg.inv(model.mass)
    tyre_idx = [model.elements.index(signal_name("tyre_defl", c)) for c in corners]
    DtT = model.deflection_map[tyre_idx].T  # (n, nc): generalised force per unit T_c
    n = len(model.dofs)
    lead = (Nc,)
    Bt = np.concatenate([np.zeros(lead + (nx - n, nc)), Minv @ DtT], axis=-2)
    by_name = {o.name: o for o in model.outputs}
    out_names = list(m.outputs)
    Dt_rows = []
    for name in out_names:
        oa = model.output_coefficients(by_name[name])[2]
        Dt_rows.append(np.broadcast_to((oa[..., None, :] @ Minv @ DtT)[..., 0, :], lead + (nc,)))
    Dt = np.stack(Dt_rows, axis=-2)
    # plant outputs extended by state outputs (sensors of full-state feedback)
    ext_C, ext_names = [C], list(out_names)
    for d in designs:
        for s in d.sensors:
            if s in ext_names:
                continue
            st = s.removeprefix("state_")
            if st not in m.states:
                raise unknown(f"sensor of design {d.name!r} (a signal of the {form}-form car)",
                              s, ext_names + [f"state_{x}" for x in m.states])
            row = np.zeros(lead + (1, nx))
            row[..., 0, m.states.index(st)] = 1.0
            ext_C.append(row)
            ext_names.append(s)
    n_extra = len(ext_names) - len(out_names)
    Cp = np.concatenate(ext_C, axis=-2)
    Drp = np.concatenate([Dr, np.zeros(lead + (n_extra, nr))], axis=-2)
    Dfp = np.concatenate([Df, np.zeros(lead + (n_extra, nc))], axis=-2)
    Dtp = np.concatenate([Dt, np.zeros(lead + (n_extra, nc))], axis=-2)

    # ----------------------------------------------------------- controller
    if designs:
        ctrls = [_controller_of(d) for d in designs]
        first = ctrls[0]
        sensors, actuators = list(first.input_labels), list(first.output_labels)
        for d, c in zip(designs, ctrls):
            if list(c.input_labels) != sensors or list(c.output_labels) != actuators \
                    or c.nstates != first.nstates:
                raise ValueError(f"design {d.name!r} differs in structure from "
                                 f"{designs[0].name!r}; batch only designs with the same "
                                 "sensors, actuators and controller order")
            _check_plant(d, A, Bf, m, Nc)
        Ac = np.stack([np.asarray(c.A, float).reshape(c.nstates, c.nstates) for c in ctrls])
        Bc = np.stack([np.asarray(c.B, float).reshape(c.nstates, len(sensors)) for c in ctrls])
        Cc = np.stack([np.asarray(c.C, float).reshape(len(actuators), c.nstates) for c in ctrls])
        Dc = np.stack([np.asarray(c.D, float).reshape(len(actuators), len(sensors)) for c in ctrls])
    else:
        sensors, actuators = [], []
        Ac, Bc, Cc, Dc = (np.zeros((1, 0, 0)), np.zeros((1, 0, 0)), np.zeros((1, 0, 0)),
                          np.zeros((1, 0, 0)))
    N = max(Nc, Ac.shape[0])
    if Nc not in (1, N) or Ac.shape[0] not in (1, N):
        raise ValueError(f"{Nc} cars and {Ac.shape[0]} designs: give one car, one design or "
                         "equally many of both")
    force_names = list(model.force_inputs)
    for a in actuators:
        if a not in force_names:
            raise unknown("actuator (a force input of the car)", a, force_names)
    act_corner = np.array([force_names.index(a) for a in actuators], dtype=int)
    na, nq = len(actuators), Ac.shape[-1]
    Sa = np.zeros((nc, na))
    Sa[act_corner, np.arange(na)] = 1.0
    bw = limits.bandwidth_hz is not None and na > 0
    rate = limits.force_rate_limit is not None and na > 0
    omega = 2 * np.pi * limits.bandwidth_hz if bw else 0.0

    def bc(X):  # broadcast to the batch
        return np.broadcast_to(X, (N,) + X.shape[-2:]) if X.ndim == 2 else \
            np.broadcast_to(X, (N,) + X.shape[1:])

    A, Br, Bf, Bt = (bc(X) for X in (A, Br, Bf, Bt))
    Cp, Drp, Dfp, Dtp = (bc(X) for X in (Cp, Drp, Dfp, Dtp))
    Ac, Bc, Cc, Dc = (bc(X) for X in (Ac, Bc, Cc, Dc))

    # exogenous columns
    cols, k = {}, 0
    for name, width in (("road", nr), ("slope", nr if form == "displacement" else 0),
                        ("delta", na), ("rho", na if rate else 0), ("stop", nc),
                        ("tyre", nc)):
        cols[name] = slice(k, k + width)
        k += width
    nw = k
    na_z = na if bw else 0
    nz = nx + nq + na_z
    zx, zc, za = slice(0, nx), slice(nx, nx + nq), slice(nx + nq, nz)

    def Wm(rows, **blocks):
        out = np.zeros((N, rows, nw))
        for name, X in blocks.items():
            out[:, :, cols[name]] += X
        return out

    def Zm(rows, **blocks):
        out = np.zeros((N, rows, nz))
        sl = {"x": zx, "c": zc, "a": za}
        for name, X in blocks.items():
            out[:, :, sl[name]] += X
        return out

    iy = [ext_names.index(s) for s in sensors]
    Cs, Dsr, Dsf, Dst = Cp[:, iy], Drp[:, iy], Dfp[:, iy], Dtp[:, iy]
    DsfSa = Dsf @ Sa
    Yw0 = Wm(len(iy), road=Dsr, delta=DsfSa, stop=Dsf, tyre=Dst)
    eye_a = np.broadcast_to(np.eye(na), (N, na, na))
    if bw:
        Ysz = Zm(len(iy), x=Cs, a=DsfSa)
        Ysw = Yw0
        Uz = Dc @ Ysz + Zm(na, c=Cc)
        Uw = Dc @ Ysw
        Lz, Lw = Zm(na, a=eye_a), np.zeros((N, na, nw))
    else:
        Mi = np.linalg.inv(np.eye(na) - Dc @ DsfSa)
        Uz = Mi @ (Dc @ Zm(len(iy), x=Cs) + Zm(na, c=Cc))
        Uw = Mi @ Dc @ Yw0
        Ysz = Zm(len(iy), x=Cs) + DsfSa @ Uz
        Ysw = Yw0 + DsfSa @ Uw
        Lz, Lw = Uz, Uw
    Ew_delta = Wm(na, delta=eye_a)
    Pz = Sa @ Lz
    Pw = Sa @ (Lw + Ew_delta) + Wm(nc, stop=np.broadcast_to(np.eye(nc), (N, nc, nc)))

    Az = np.zeros((N, nz, nz))
    Bw = np.zeros((N, nz, nw))
    Az[:, zx] = Zm(nx, x=A) + Bf @ Pz
    Bw[:, zx] = Wm(nx, road=Br, tyre=Bt) + Bf @ Pw
    if nq:
        Az[:, zc] = Zm(nq, c=Ac) + Bc @ Ysz
        Bw[:, zc] = Bc @ Ysw
        if limits.anti_windup is not None:
            L_aw = limits.anti_windup * np.linalg.pinv(Cc)
            Bw[:, zc] += Wm(nq, delta=L_aw)
    if bw:
        Az[:, za] = omega * (Uz - Lz)
        Bw[:, za] = omega * Uw
        if rate:
            Bw[:, za] += Wm(na, rho=eye_a)

    # ------------------------------------------------------------ outputs
    Yz_p = Zm(len(ext_names), x=Cp) + Dfp @ Pz
    Yw_p = Wm(len(ext_names), road=Drp, tyre=Dtp) + Dfp @ Pw
    # tyre element force f = k_t e + c_t e' (tension +), from the element list
    kt = model.element_stiffness[:, tyre_idx]  # (Nc, nc)
    ct = model.element_damping[:, tyre_idx]
    Dm_t = model.deflection_map[tyre_idx]  # (nc, n)
    E_t = model.road_map[tyre_idx]  # (nc, nr)
    fz = np.zeros((Nc, nc, nz))
    fw = np.zeros((Nc, nc, nw))
    if form == "displacement":
        G = Minv @ model.road_damping  # (Nc, n, nr): q' = x_v + G r
        fz[:, :, :n] = kt[..., None] * Dm_t
        fz[:, :, n:2 * n] = ct[..., None] * Dm_t
        fw[:, :, cols["road"]] = -kt[..., None] * E_t + ct[..., None] * (Dm_t @ G)
        fw[:, :, cols["slope"]] = -ct[..., None] * E_t
    else:
        ne = len(model.elements)
        for j, e in enumerate(tyre_idx):
            fz[:, j, e] = kt[:, j]
        fz[:, :, ne:ne + n] = ct[..., None] * Dm_t
        fw[:, :, cols["road"]] = -ct[..., None] * E_t
    fz, fw = bc(fz), bc(fw)
    # every plant output, tyre_force_<c> as the dynamic part of the actual tyre force
    names = list(out_names)
    Yz, Yw = Yz_p[:, :len(out_names)].copy(), Yw_p[:, :len(out_names)].copy()
    tyre_z = -fz
    tyre_w = -fw + Wm(nc, tyre=np.broadcast_to(np.eye(nc), (N, nc, nc)))
    for j, c in enumerate(corners):
        name = signal_name("tyre_force", c)
        if name in names:
            i = names.index(name)
            Yz[:, i], Yw[:, i] = tyre_z[:, j], tyre_w[:, j]
        else:
            names.append(name)
            Yz = np.concatenate([Yz, tyre_z[:, j:j + 1]], axis=1)
            Yw = np.concatenate([Yw, tyre_w[:, j:j + 1]], axis=1)
    if na:
        names += list(actuators)
        Yz = np.concatenate([Yz, Lz], axis=1)
        Yw = np.concatenate([Yw, Lw + Ew_delta], axis=1)
    # switching signals
    i_tr = [ext_names.index(signal_name("travel", c)) for c in corners]
    i_tv = [ext_names.index(signal_name("travel_vel", c)) for c in corners]
    blocks = [("travel", Yz_p[:, i_tr], Yw_p[:, i_tr]), ("travel_vel", Yz_p[:, i_tv], Yw_p[:, i_tv]),
              ("tyre_element", fz, fw), ("f_lin", Lz, Lw), ("command", Uz, Uw)]
    srows, k = {}, 0
    for name, Z, _W in blocks:
        srows[name] = slice(k, k + Z.shape[1])
        k += Z.shape[1]
    Sz = np.concatenate([b[1] for b in blocks], axis=1)
    Sw = np.concatenate([b[2] for b in blocks], axis=1)
    loads = np.broadcast_to(static_tyre_loads(model), (N, nc)).copy()
    states = tuple(m.states) + tuple(f"controller_{i}" for i in range(nq)) + \
        tuple(f"actuator_{a}" for a in actuators[:na_z])
    return NonlinearSystem(Az=Az, Bw=Bw, Sz=Sz, Sw=Sw, Yz=np.ascontiguousarray(Yz),
                           Yw=np.ascontiguousarray(Yw), output_names=tuple(names),
                           state_names=states, road_inputs=tuple(m.inputs[:nr]), form=form,
                           corners=corners, actuators=tuple(actuators),
                           actuator_corner=act_corner, cols=cols, srows=srows, loads=loads,
                           limits=limits, n_plant=nx)


def _check_plant(design, A, Bf, m, Nc) -> None:
    """The design's plant must be this car (same states and matrices)."""
    p = design.plant
    if tuple(p.state_labels) != tuple(m.states):
        raise ValueError(f"design {design.name!r} was made for a plant with states "
                         f"{list(p.state_labels)}, the car has {list(m.states)}; design it "
                         "on this car")
    if Nc != 1:
        return  # a batch of cars: each design's own plant is not compared
    Ap = np.asarray(p.A, float)
    scale = max(1.0, float(np.abs(A[0]).max()))
    if Ap.shape != A[0].shape or np.abs(Ap - A[0]).max() > 1e-9 * scale:
        raise ValueError(f"design {design.name!r} was made for a different car (its plant's "
                         "state matrix differs from this car's); pass the parameter set it "
                         "was designed for")
