"""Closing the loop between a plant and a controller, by signal name.

The controller's inputs are plant outputs (its sensors, e.g. ``travel_left``,
``roll_rate``) and its outputs are plant force inputs (``force_left`` ...).
:func:`close_loop` connects them with :func:`control.interconnect` by name; the closed
loop keeps the plant's road inputs as its inputs and has every plant output plus the
actuator forces as outputs.

:func:`closed_loop_batch` computes the same closed loop for many controllers at once
(stacked matrices, with any algebraic loop through sensor feedthrough solved exactly);
tuners and optimisers use it, and a test holds it equal to :func:`close_loop`.
"""

from __future__ import annotations

import control
import numpy as np

from .errors import UnstableSystemError, unknown
from .plants.batch import PlantBatch
from .plants.silent import silent_modes
from .signals import corner_of, is_velocity_road, road_input

__all__ = [
    "close_loop",
    "closed_loop_batch",
    "with_state_outputs",
    "is_stable",
    "require_stable",
    "loop_transfer",
    "displacement_form",
]


def _check_names(plant: control.StateSpace, controller) -> None:
    for name in controller.input_labels:
        if name not in plant.output_labels:
            raise unknown("sensor (plant output)", name, plant.output_labels)
    for name in controller.output_labels:
        if name not in plant.input_labels or not name.startswith("force"):
            forces = [n for n in plant.input_labels if n.startswith("force")]
            raise unknown("actuator (plant force input)", name, forces)


def close_loop(plant: control.StateSpace, controller, name: str | None = None,
               keep_unused_forces: bool = False) -> control.StateSpace:
    """Closed loop of ``plant`` and ``controller`` connected by signal name.

    Parameters
    ----------
    plant : control.StateSpace
        Named plant (from :mod:`suspctl.plants`).
    controller : control.StateSpace or TransferFunction
        Inputs named after plant outputs, outputs named after plant force inputs.
        Force inputs it does not drive stay zero.
    name : str, optional
        Name of the closed loop (default ``"<plant name>_closed"``).
    keep_unused_forces : bool
        Keep the force inputs the controller does not drive as inputs of the closed
        loop (after the road inputs) instead of fixing them at zero.

    Returns
    -------
    control.StateSpace
        Inputs: the plant's road inputs.  Outputs: every plant output, then the
        actuator forces the controller drives.
    """
    if not isinstance(plant, control.StateSpace):
        raise TypeError(f"plant must be a control.StateSpace, got {type(plant).__name__}")
    controller = control.ss(controller) if not isinstance(controller, control.StateSpace) else controller
    _check_names(plant, controller)
    roads = [n for n in plant.input_labels if n.startswith("road")]
    forces = list(controller.output_labels)
    undriven = [n for n in plant.input_labels if n.startswith("force") and n not in forces]
    inplist = roads + (undriven if keep_unused_forces else [])
    outlist = list(plant.output_labels) + forces
    if _has_algebraic_loop(plant, controller) and not keep_unused_forces:
        # interconnect cannot resolve a loop through feedthrough (e.g. acceleration
        # feedback); the explicit linear-fractional form solves it exactly
        c = controller
        b = closed_loop_batch(plant, np.asarray(c.A)[None], np.asarray(c.B)[None],
                              np.asarray(c.C)[None], np.asarray(c.D)[None],
                              list(c.input_labels), list(c.output_labels))
        return control.ss(b.A[0], b.B[0], b.C[0], b.D[0],
                          states=list(plant.state_labels) + [f"{c.name}_{s}" for s in c.state_labels],
                          inputs=list(b.inputs), outputs=list(b.outputs),
                          name=name or f"{plant.name}_closed")
    loop = control.interconnect(
        [plant, controller],
        inplist=inplist,
        outlist=outlist,
        inputs=inplist,
        outputs=outlist,
        name=name or f"{plant.name}_closed",
        check_unused=False,  # undriven force inputs stay zero
    )
    return loop


def _has_algebraic_loop(plant, controller) -> bool:
    D = np.asarray(plant.D)
    Dc = np.asarray(controller.D)
    iy = [plant.output_labels.index(n) for n in controller.input_labels]
    ia = [plant.input_labels.index(n) for n in controller.output_labels]
    Dyu = D[np.ix_(iy, ia)]
    # a numerical loop, or a structural one: a controller that reads a signal its own
    # force feeds through (an accelerometer into a filter state) while passing other
    # sensors straight through -- control.interconnect refuses both
    return bool(np.any(np.abs(Dc @ Dyu) > 0)
                or (np.any(Dyu != 0) and np.any(Dc != 0)))


def with_state_outputs(plant: control.StateSpace) -> control.StateSpace:
    """The plant with every state also available as an output.

    A state that already equals an output of the same name keeps that name; any other
    state (e.g. ``wheel_vel_fl_shifted``, ``axle_roll``) is added as an output named
    ``state_<name>``.  Returns the plant and leaves its dynamics unchanged.

    Parameters
    ----------
    plant : control.StateSpace
        A named plant.
    """
    A, B, C, D = (np.asarray(x) for x in (plant.A, plant.B, plant.C, plant.D))
    n = A.shape[0]
    rows_c, rows_d, names = [C], [D], list(plant.output_labels)
    for k, s in enumerate(plant.state_labels):
        e = np.zeros(n)
        e[k] = 1.0
        if s in plant.output_labels:
            i = plant.output_labels.index(s)
            if np.allclose(C[i], e) and np.allclose(D[i], 0.0):
                continue
        rows_c.append(e[None])
        rows_d.append(np.zeros((1, B.shape[1])))
        names.append(f"state_{s}")
    return control.ss(A, B, np.vstack(rows_c), np.vstack(rows_d), states=list(plant.state_labels),
                      inputs=list(plant.input_labels), outputs=names, name=plant.name)


def state_signal_names(plant: control.StateSpace) -> list[str]:
    """Output name under which each state of ``with_state_outputs(plant)`` appears."""
    full = with_state_outputs(plant)
    out = []
    C = np.asarray(full.C)
    for k, _s in enumerate(plant.state_labels):
        e = np.zeros(C.shape[1])
        e[k] = 1.0
        hits = [i for i, row in enumerate(C) if np.allclose(row, e) and
                np.allclose(np.asarray(full.D)[i], 0.0)]
        out.append(full.output_labels[hits[0]])
    return out


def is_stable(system, margin: float = 0.0) -> bool:
    """All eigenvalues of A with real part < -margin [1/s], the structural road-warp
    integrators of a velocity-form full car excepted.

    The warp mode (:mod:`suspctl.plants.silent`) sits at s = 0 exactly by the car's
    geometry, is moved by no force and follows the road's warp height: it is marginal
    by structure, so the verdict is on the rest of the system (``A`` on its invariant
    subspace ``ker L``), never on the sign of its round-off.

    Parameters
    ----------
    system : control.StateSpace or object with ``A``
        The system.
    margin : float
        Required decay rate [1/s], >= 0.
    """
    A = np.asarray(system.A)
    if A.size == 0:
        return True
    lam = silent_modes(system).eigenvalues(A)
    return lam.size == 0 or bool(lam.real.max() < -margin)


def require_stable(system, what: str = "closed loop") -> None:
    """Raise :class:`UnstableSystemError` naming the unstable modes if not stable
    (:func:`is_stable`: the structural road-warp integrator is not a verdict).

    Parameters
    ----------
    system : control.StateSpace or object with ``A``
        The system that must be stable.
    what : str
        How the message names it (``"closed loop"``, ``"plant"`` ...).
    """
    A = np.asarray(system.A)
    if A.size == 0:
        return
    lam = silent_modes(system).eigenvalues(A)  # the road-warp integrator by structure
    bad = lam[lam.real >= 0]
    if bad.size:
        shown = ", ".join(f"{z:.3g}" for z in bad[:4])
        raise UnstableSystemError(
            f"the {what} is unstable: eigenvalues {shown} have real part >= 0; lower the "
            "gains or check the sign convention (force_<c> pushes the body up)"
        )


def closed_loop_batch(plant: control.StateSpace, Ac, Bc, Cc, Dc, sensors: list[str],
                      actuators: list[str]) -> PlantBatch:
    """Closed loops of one plant with N controllers given as stacked matrices.

    Parameters
    ----------
    plant : control.StateSpace
    Ac, Bc, Cc, Dc : ndarray
        Controller matrices of shapes (N, q, q), (N, q, s), (N, a, q), (N, a, s) with
        ``s = len(sensors)`` inputs and ``a = len(actuators)`` outputs (q may be 0).
    sensors, actuators : list of str
        Plant output / force-input names.

    Returns
    -------
    PlantBatch
        Inputs: the plant's road inputs; outputs: plant outputs + actuator forces;
        states: plant states + ``ctrl_0 ...``.
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (plant.A, plant.B, plant.C, plant.D))
    roads = [i for i, n in enumerate(plant.input_labels) if n.startswith("road")]
    ia = [plant.input_labels.index(a) for a in actuators]
    iy = [plant.output_labels.index(s) for s in sensors]
    Ac, Bc, Cc, Dc = (np.asarray(x, dtype=float) for x in (Ac, Bc, Cc, Dc))
    N, q = Ac.shape[0], Ac.shape[1]
    n = A.shape[0]
    Bw, Bu = B[:, roads], B[:, ia]
    Cs, Dsw, Dsu = C[iy], D[iy][:, roads], D[iy][:, ia]
    # u = Cc xc + Dc (Cs x + Dsw w + Dsu u)  ->  (I - Dc Dsu) u = Cc xc + Dc Cs x + Dc Dsw w
    M = np.eye(len(ia)) - Dc @ Dsu
    Mi = np.linalg.inv(M)
    Ku_x = Mi @ Dc @ Cs  # (N, a, n)
    Ku_c = Mi @ Cc  # (N, a, q)
    Ku_w = Mi @ Dc @ Dsw  # (N, a, w)
    ys_x = Cs + Dsu @ Ku_x  # sensor values given the loop
    ys_c = Dsu @ Ku_c
    ys_w = Dsw + Dsu @ Ku_w
    Acl = np.zeros((N, n + q, n + q))
    Acl[:, :n, :n] = A + Bu @ Ku_x
    Acl[:, :n, n:] = Bu @ Ku_c
    Acl[:, n:, :n] = Bc @ ys_x
    Acl[:, n:, n:] = Ac + Bc @ ys_c
    Bcl = np.concatenate([Bw + Bu @ Ku_w, Bc @ ys_w], axis=1)
    Dfull_u = D[:, ia]
    Ccl = np.concatenate([
        np.concatenate([np.broadcast_to(C, (N,) + C.shape) + Dfull_u @ Ku_x, Dfull_u @ Ku_c], axis=2),
        np.concatenate([Ku_x, Ku_c], axis=2),
    ], axis=1)
    Dcl = np.concatenate([D[:, roads] + Dfull_u @ Ku_w, Ku_w], axis=1)
    return PlantBatch(Acl, Bcl, Ccl, Dcl,
                      states=tuple(plant.state_labels) + tuple(f"ctrl_{k}" for k in range(q)),
                      inputs=tuple(plant.input_labels[i] for i in roads),
                      outputs=tuple(plant.output_labels) + tuple(actuators),
                      name=f"{plant.name}_closed")


def loop_transfer(plant: control.StateSpace, controller: control.StateSpace,
                  actuator: str) -> control.StateSpace:
    """Loop transfer ``L(s)`` broken at one actuator, the other loops closed.

    The loop is cut at the plant input ``actuator``: ``L`` maps a signal injected
    there to minus the controller's command for it, so that ``1 + L`` is the return
    difference and :func:`control.stability_margins` applies (negative feedback).

    Parameters
    ----------
    plant : control.StateSpace
        Named plant.
    controller : control.StateSpace
        Controller with inputs named after plant outputs and outputs named after plant
        force inputs.
    actuator : str
        The controller output (plant force input) at which the loop is broken.

    Returns
    -------
    control.StateSpace
        ``L`` from ``inject`` to ``loop`` (the car's and the controller's states).

    Notes
    -----
    Built from the stacked matrices, so a controller fed by a sensor with feedthrough
    from the forces (a body accelerometer under an H∞ controller with a direct term)
    closes its algebraic loop exactly, where :func:`control.interconnect` refuses it.

    Raises
    ------
    UnknownNameError
        An actuator, sensor or force the plant or the controller does not have.
    UnstableSystemError
        The algebraic loop ``I - P D_c D_su`` is singular (an ill-posed loop).
    ValueError
        The plant and the controller run at different sample times.
    """
    if actuator not in controller.output_labels:
        raise unknown("actuator", actuator, controller.output_labels)
    outs, ins = list(plant.output_labels), list(plant.input_labels)
    for n in controller.input_labels:
        if n not in outs:
            raise unknown("plant output (controller input)", n, outs)
    for n in controller.output_labels:
        if n not in ins:
            raise unknown("plant input (controller output)", n, ins)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (plant.A, plant.B, plant.C, plant.D))
    Ac, Bc, Cc, Dc = (np.asarray(m, dtype=float)
                      for m in (controller.A, controller.B, controller.C, controller.D))
    rows = [outs.index(n) for n in controller.input_labels]
    cols = [ins.index(n) for n in controller.output_labels]
    Bu, Cs, Dsu = B[:, cols], C[rows], D[np.ix_(rows, cols)]
    m = len(cols)
    k = list(controller.output_labels).index(actuator)
    e = np.zeros((m, 1))
    e[k] = 1.0
    P = np.eye(m) - e @ e.T  # every command but the cut one reaches the car
    # u = P (Cc xc + Dc y) + e w,  y = Cs x + Dsu u: the algebraic loop solved exactly
    M = np.eye(m) - P @ Dc @ Dsu
    if np.linalg.cond(M) > 1e12:
        raise UnstableSystemError(
            f"loop at {actuator!r}: the sensor feedthrough closes an algebraic loop "
            "I - K D that is singular (an ill-posed loop); remove the direct feedthrough "
            "from the force to a sensor the controller feeds back")
    Mi = np.linalg.inv(M)
    Ux, Uc, Uw = Mi @ P @ Dc @ Cs, Mi @ P @ Cc, Mi @ e  # u = Ux x + Uc xc + Uw w
    Ys = (Cs + Dsu @ Ux, Dsu @ Uc, Dsu @ Uw)  # y = ...
    Acl = np.block([[A + Bu @ Ux, Bu @ Uc], [Bc @ Ys[0], Ac + Bc @ Ys[1]]])
    Bcl = np.vstack([Bu @ Uw, Bc @ Ys[2]])
    # the cut command: e' (Cc xc + Dc y); L = -command
    Ccl = -np.hstack([e.T @ Dc @ Ys[0], e.T @ (Cc + Dc @ Ys[1])])
    Dcl = -(e.T @ Dc @ Ys[2])
    states = list(plant.state_labels) + [f"ctrl_{s}" for s in controller.state_labels]
    return control.ss(Acl, Bcl, Ccl, Dcl, _common_dt(plant, controller), inputs=["inject"],
                      outputs=["loop"], states=states, name=f"L_{actuator}")


def _common_dt(plant, controller) -> float:
    """The loop's sample time: both continuous (0), or one ``dt`` (a static gain fits
    either)."""
    dts = {float(s.dt) for s in (plant, controller)
           if s.dt is not None and (s.dt != 0 or s.nstates)}
    if len(dts) > 1:
        raise ValueError(f"plant {plant.name!r} (dt = {plant.dt}) and controller "
                         f"{controller.name!r} (dt = {controller.dt}) run at different "
                         "sample times: sample the car at the controller's dt (or give "
                         "both continuous)")
    return dts.pop() if dts else 0


def displacement_form(system: control.StateSpace) -> control.StateSpace:
    """The same system driven by road displacements instead of road velocities.

    A velocity-input system ``x' = A x + B v``, ``y = C x + D v`` with ``v = dz/dt``
    (``road_vel_<c>`` inputs, e.g. a closed loop on a ``road="velocity"`` plant) is
    rewritten exactly with the state ``ξ = x - B_v z``::

        ξ' = A ξ + A B_v z,     y = C ξ + C B_v z + D_u u

    so a road with jumps (a step, a pulse, a square wave) drives it without an
    impulse: ``simulate`` does this itself when a velocity-form system meets a road
    whose slope has Dirac jumps.  The inputs become ``road_<c>`` [m]; outputs that
    feed the road velocity straight through (``D_v != 0``, e.g. a tyre-damper force)
    would hold a Dirac impulse and are left out.  The states keep their names but
    are ``ξ`` (they equal ``x`` wherever the road is flat at zero height).

    Parameters
    ----------
    system : control.StateSpace
        A system with ``road_vel_<c>`` inputs [m/s].
    """
    names = list(system.input_labels)
    vel = [i for i, n in enumerate(names) if is_velocity_road(n)]
    if not vel:
        raise ValueError(f"{system.name or 'the system'} has no road_vel inputs "
                         f"(inputs: {', '.join(names)}); it already takes displacements")
    A, B = np.asarray(system.A), np.asarray(system.B).copy()
    C, D = np.asarray(system.C), np.asarray(system.D).copy()
    Bv = B[:, vel]
    keep = [k for k in range(C.shape[0]) if not np.any(np.abs(D[k, vel]) > 0)]
    B[:, vel] = A @ Bv
    D[:, vel] = C @ Bv
    new_names = [road_input(corner_of(n)) if i in vel else n for i, n in enumerate(names)]
    outputs = [system.output_labels[k] for k in keep]
    return control.ss(A, B, C[keep], D[keep], inputs=new_names, outputs=outputs,
                      states=list(system.state_labels),
                      name=f"{system.name}_displacement" if system.name else "displacement")
