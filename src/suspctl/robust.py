"""The worst H-infinity norm of a design over a set of plants (:func:`worst_norm`).

This module is also the one import path of the robustness tools.

:func:`worst_norm` closes a design's controller on every plant of a list (e.g. a
dense grid over a sprung-mass range, or samples of an uncertain car) and returns the
worst H-infinity norm of the design's performance channel.  The Monte Carlo and
worst-case analysis of any design over an uncertain car (batched, in-process or on
Dask) lives in :mod:`suspctl.robustness` and :mod:`suspctl.uncertain`; every public
name of :mod:`suspctl.robustness` and the uncertain car's main names are re-exported
here so that ``from suspctl import robust`` reaches all of it.
"""

from __future__ import annotations

import numpy as np

from .analysis.norms import hinf_norm
from .closedloop import with_state_outputs
from .design.hinf.generalised import generalised_plant
from .design.hinf.state_feedback import _deflection_form
from .robustness import *  # noqa: F403 -- robust reaches all of suspctl.robustness
from .robustness import __all__ as _robustness_names
from .uncertain import Choice, Range, UncertainCar, sample

__all__ = ["worst_norm", "norms_over", *_robustness_names, "Range", "Choice", "UncertainCar",
           "sample"]


def _channel(design, disturbances, performance):
    info = getattr(design, "info", {}) or {}
    disturbances = list(disturbances if disturbances is not None
                        else info.get("disturbances", []))
    performance = performance if performance is not None else info.get("performance")
    if not disturbances or not performance or any(
            isinstance(v, str) for v in dict(performance).values()):
        raise ValueError(
            f"design {getattr(design, 'name', '?')!r} does not record its performance "
            "channel (numeric weights); pass disturbances= and performance= explicitly")
    return disturbances, dict(performance)


def norms_over(design, plants, disturbances=None, performance=None) -> np.ndarray:
    """H-infinity norm of ``disturbances -> weighted performance`` of ``design``'s
    controller closed on each plant.

    Parameters
    ----------
    design : DesignResult
        Any design whose ``controller`` reads plant outputs (or, for state feedback,
        the plant's states) and drives plant inputs by name.
    plants : sequence of control.StateSpace
        Plants with the signals the controller needs.
    disturbances : list of str, optional
        Default: the design's ``info["disturbances"]`` (H-infinity designs).  A design
        made on deflection coordinates from road-height inputs states its γ per unit
        road velocity; by default its norm is then taken the same way,
        ``(G(s) - G(0)) / s`` (``inf`` if the loop holds a static output after a
        road step).  Plants in the other road form are measured on the same channel:
        a velocity-form plant through ``road_vel_*``, a displacement plant of a
        velocity-form design through the road heights, per road velocity.
    performance : dict, optional
        ``{signal: weight}`` with numeric weights; default the design's
        ``info["performance"]``.  Sensor noise channels of an output-feedback design
        (``info["sensor_noise"]``) are included, so the norm matches its γ.

    Returns
    -------
    ndarray
        One norm per plant (``inf`` where the closed loop is unstable).
    """
    info = getattr(design, "info", {}) or {}
    # a design on deflection coordinates states its γ per unit road velocity while
    # its plants take road heights (info["design_disturbances"] names road_vel_*)
    by_velocity = (disturbances is None and info.get("design_disturbances") is not None
                   and list(info["design_disturbances"]) != list(info.get("disturbances", [])))
    design_velocity = list(info.get("design_disturbances") or [])
    disturbances, performance = _channel(design, disturbances, performance)
    controller = design.controller
    noise = dict((getattr(design, "info", {}) or {}).get("sensor_noise", {}) or {})
    out = []
    for k, p in enumerate(plants):
        dist_k, per_velocity = _disturbances_on(p, disturbances, design_velocity, by_velocity)
        sensors = list(controller.input_labels)
        if per_velocity:
            # exact and well-conditioned: the plant's own deflection form (the road enters
            # as its velocity) when neither the sensors nor the performance outputs
            # follow a road step statically; else (G(s) - G(0)) / s of the loop below
            try:
                p = _deflection_form(p, dist_k, list(performance) + sensors)
            except ValueError:
                pass
            else:
                dist_k, per_velocity = [_velocity_name(d) for d in dist_k], False
        full = with_state_outputs(p)
        missing = [s for s in sensors if s not in full.output_labels]
        if missing:
            raise ValueError(f"plant {k} has no output {missing[0]!r} that the controller of "
                             f"{design.name!r} reads; its outputs: {list(full.output_labels)}")
        gp = generalised_plant(full, dist_k, performance, list(controller.output_labels),
                               measurements=sensors,
                               sensor_noise={m: v for m, v in noise.items() if m in sensors})
        cl = _closed_loop(gp, controller)
        A = np.asarray(cl.A)
        if A.size and np.linalg.eigvals(A).real.max() >= 0:
            out.append(np.inf)
            continue
        if per_velocity:
            cl = _per_road_velocity(cl)
            if cl is None:  # a static weighted output after a road step: unbounded
                out.append(np.inf)
                continue
        out.append(hinf_norm(cl)[0])
    return np.array(out, dtype=float)


def _velocity_name(name: str) -> str:
    return "road_vel" if name == "road" else "road_vel_" + name[len("road_"):]


def _disturbances_on(plant, disturbances, design_velocity, by_velocity):
    """The disturbance inputs of ``plant`` that carry the design's channel, and whether
    its norm must be taken per road velocity (``(G(s) - G(0)) / s``).

    A design whose γ is per road velocity (deflection coordinates, or a velocity-form
    plant) is measured on a displacement plant through the road heights, per
    velocity, and on a velocity-form plant through ``road_vel_*`` directly."""
    inputs = list(plant.input_labels)
    if all(d in inputs for d in disturbances):
        return list(disturbances), by_velocity
    if by_velocity and design_velocity and all(d in inputs for d in design_velocity):
        return list(design_velocity), False  # a velocity-form plant: the design's channel
    heights = {d: d.replace("road_vel", "road") for d in disturbances
               if d == "road_vel" or d.startswith("road_vel_")}
    if heights and all(heights.get(d, d) in inputs for d in disturbances):
        # a design on road velocity measured on a displacement plant
        return [heights.get(d, d) for d in disturbances], True
    missing = [d for d in disturbances if d not in inputs]
    raise ValueError(
        f"the plant has no disturbance input {missing[0]!r} of the design's channel, nor "
        f"its road-height or road-velocity counterpart; its inputs: {inputs} (pass "
        "disturbances= naming this plant's inputs)")


def _per_road_velocity(cl):
    """``(G(s) - G(0)) / s`` of a road-displacement loop ``G`` whose static gain is
    zero: the same channel driven by the road *velocity* (how an H-infinity design on
    deflection coordinates states its γ); None when ``G(0) != 0``."""
    import control

    A, B, C, D = (np.asarray(x, dtype=float) for x in (cl.A, cl.B, cl.C, cl.D))
    AiB = np.linalg.solve(A, B)
    static = D - C @ AiB
    if np.abs(static).max() > 1e-9 * max(1.0, np.abs(D).max(), np.abs(C @ AiB).max()):
        return None
    return control.ss(A, AiB, C, np.zeros_like(D))


def worst_norm(design, plants, disturbances=None, performance=None) -> float:
    """Worst achieved H-infinity norm of ``design`` over ``plants`` (see
    :func:`norms_over`); ``inf`` if any closed loop is unstable.

    Parameters
    ----------
    design : DesignResult
        The design whose controller is closed on each plant.
    plants : sequence of control.StateSpace
        Plants with the signals the controller needs; at least one.
    disturbances : list of str, optional
        Disturbance inputs (default: those the design records).
    performance : dict, optional
        ``{output: weight}`` of the performance channel (default: the design's).
    """
    plants = list(plants)
    if not plants:
        raise ValueError("worst_norm needs at least one plant")
    return float(np.max(norms_over(design, plants, disturbances, performance)))


def _closed_loop(gp, controller):
    """The loop ``w -> z`` of a generalised plant closed by ``controller`` (the lower
    LFT), computed directly.

    :meth:`control.StateSpace.lft` tests well-posedness by the numerical rank of
    ``[[I, -D22], [-D_K, I]]``, which fails for a large static gain (an H-infinity
    state feedback near a singular optimum has gains of 1e11 and more) even when
    ``D22 = 0`` and the loop is exactly well-posed.  Here the loop equation
    ``(I - D_K D22) u = C_K x_K + D_K (C2 x + D21 w)`` is solved with ``I - D_K D22``
    itself, which is the identity when ``D22 = 0``; a singular one raises.
    """
    import control

    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(x, float)) for x in
                      (controller.A, controller.B, controller.C, controller.D))
    nk = np.asarray(controller.A).shape[0]
    if nk == 0:
        Ak, Bk, Ck = (np.zeros((0, 0)), np.zeros((0, Dk.shape[1])), np.zeros((Dk.shape[0], 0)))
    A, B1, B2, C1, D11, D12 = gp.A, gp.B1, gp.B2, gp.C1, gp.D11, gp.D12
    C2, D21, D22 = gp.C2, gp.D21, gp.D22
    R = np.eye(B2.shape[1]) - Dk @ D22
    if np.any(D22):
        if np.linalg.cond(R) > 1e12:
            raise ValueError(
                "the loop of the controller with the plant's feedthrough D22 is not "
                f"well-posed (cond(I - D_K D22) = {np.linalg.cond(R):.3g}): the controller "
                "cancels the plant's direct force-to-measurement path")
        Ri = np.linalg.inv(R)
    else:
        Ri = np.eye(B2.shape[1])
    # u = Ri (Dk C2 x + Ck xk + Dk D21 w)
    Ux, Uk, Uw = Ri @ Dk @ C2, Ri @ Ck, Ri @ Dk @ D21
    # y = C2 x + D21 w + D22 u
    Yx, Yk, Yw = C2 + D22 @ Ux, D22 @ Uk, D21 + D22 @ Uw
    Acl = np.block([[A + B2 @ Ux, B2 @ Uk], [Bk @ Yx, Ak + Bk @ Yk]])
    Bcl = np.vstack([B1 + B2 @ Uw, Bk @ Yw])
    Ccl = np.hstack([C1 + D12 @ Ux, D12 @ Uk])
    Dcl = D11 + D12 @ Uw
    return control.ss(Acl, Bcl, Ccl, Dcl)
