"""The generalised plant of an H-infinity problem, built from named plant signals.

    x' = A x + B1 w + B2 u
    z  = C1 x + D11 w + D12 u          (performance, weighted)
    y  = C2 x + D21 w + D22 u          (measurements, output feedback only)

``w`` are plant inputs named as disturbances (e.g. ``road_vel_fl``) plus, for output
feedback, sensor-noise channels; ``u`` the actuator forces; ``z`` the weighted
performance signals: ``{"heave_acc": 1.0, "force": 1e-3}`` is
``z = [heave_acc; 1e-3 force]``.  A name is a plant output or a control input
(``"force"`` stands for every actuator of a multi-corner plant).  A weight may be a
number or a SISO ``control`` system (a shaping filter, e.g. an ISO 2631 Wk comfort
weight), whose states join the generalised plant.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from ...errors import InfeasibleDesignError, unknown
from ...plants.silent import silent_modes

__all__ = ["GeneralisedPlant", "generalised_plant", "remove_silent_integrators", "common_reduction"]


@dataclass(frozen=True)
class GeneralisedPlant:
    """Matrices of the generalised plant and the names of its signals.

    Attributes
    ----------
    A, B1, B2 : ndarray
        State matrix and the disturbance (``w``) and control (``u``) input matrices
        of the plant and weight states, in the plant's SI units.
    C1, D11, D12 : ndarray
        Weighted performance outputs ``z = C1 x + D11 w + D12 u``.
    states : tuple of str
        The plant's states followed by the weights' states.
    disturbances : tuple of str
        Names of ``w`` (plant inputs, then ``noise_<measurement>`` channels).
    controls : tuple of str
        Names of ``u`` (actuator forces [N]).
    performance : tuple of str
        Names of the rows of ``z``.
    C2, D21, D22 : ndarray or None
        Measurements ``y = C2 x + D21 w + D22 u``; ``None`` for state-feedback
        problems.
    measurements : tuple of str
        Names of ``y`` (empty for state feedback).
    n_plant : int
        Number of plant states (the first ``n_plant`` of ``states``).
    notes : tuple of str
        What was done to build or reduce it.
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    states: tuple
    disturbances: tuple
    controls: tuple
    performance: tuple
    C2: np.ndarray | None = None
    D21: np.ndarray | None = None
    D22: np.ndarray | None = None
    measurements: tuple = ()
    n_plant: int = 0
    notes: tuple = field(default=())

    @property
    def n(self) -> int:
        """Number of states (plant and weights)."""
        return self.A.shape[0]

    def performance_system(self) -> control.StateSpace:
        """Open-loop map ``[w; u] -> z``."""
        return control.ss(self.A, np.hstack([self.B1, self.B2]), self.C1,
                          np.hstack([self.D11, self.D12]))

    def closed_loop_state_feedback(self, K: np.ndarray) -> control.StateSpace:
        """``w -> z`` with ``u = K x``.

        Parameters
        ----------
        K : ndarray
            State-feedback gain, shape ``(len(controls), n)`` [N per state unit].

        Returns
        -------
        control.StateSpace
        """
        return control.ss(self.A + self.B2 @ K, self.B1, self.C1 + self.D12 @ K, self.D11)


def _signal_rows(plant, name, controls, iw, iu):
    """(c, dw, du) rows of a named signal: a plant output or a control input."""
    C, D = np.asarray(plant.C), np.asarray(plant.D)
    if name in plant.output_labels:
        k = plant.output_labels.index(name)
        return [(name, C[k], D[k, iw], D[k, iu])]
    if name in controls:
        du = np.zeros(len(controls))
        du[controls.index(name)] = 1.0
        return [(name, np.zeros(C.shape[1]), np.zeros(len(iw)), du)]
    if name == "force" and controls:
        return [r for c in controls for r in _signal_rows(plant, c, controls, iw, iu)]
    raise unknown("performance signal (plant output or control input)", name,
                  list(plant.output_labels) + list(controls))


def generalised_plant(plant: control.StateSpace, disturbances, performance: dict,
                      controls=None, measurements=None, sensor_noise=None) -> GeneralisedPlant:
    """Build the generalised plant from names.

    Parameters
    ----------
    plant : control.StateSpace
        Plant with named signals.
    disturbances : list of str
        Plant inputs acting as disturbances ``w``.
    performance : dict
        ``{signal: weight}``; weight a float or a SISO control system.
    controls : list of str, optional
        Actuator inputs ``u`` (default: every ``force*`` input).
    measurements : list of str, optional
        Plant outputs measured by an output-feedback controller.
    sensor_noise : dict, optional
        ``{measurement: noise level}``: adds a noise input per measurement with that
        gain to ``y`` (needed for a regular output-feedback problem, e.g. 1e-3 m on a
        travel sensor).

    Returns
    -------
    GeneralisedPlant
    """
    # one name given as a string: a list of one (not a list of its letters)
    disturbances = [disturbances] if isinstance(disturbances, str) else disturbances
    controls = [controls] if isinstance(controls, str) else controls
    if isinstance(measurements, str):
        measurements = [measurements]
    if not isinstance(performance, dict):
        raise TypeError(f"performance must be a dict {{signal: weight}}, got "
                        f"{type(performance).__name__} {performance!r}")
    # the documented default is every input whose name starts with "force" -- wider than
    # signals.force_inputs_of, so a weighted problem's command input (e.g. "force_cmd")
    # stays a default control
    controls = [n for n in plant.input_labels if n.startswith("force")] if controls is None \
        else list(controls)
    for n in list(disturbances) + controls:
        if n not in plant.input_labels:
            raise unknown("plant input", n, plant.input_labels)
    if not performance:
        raise ValueError("performance must name at least one signal")
    iw = [plant.input_labels.index(n) for n in disturbances]
    iu = [plant.input_labels.index(n) for n in controls]
    A, B = np.asarray(plant.A, float), np.asarray(plant.B, float)
    n = A.shape[0]
    rows_C, rows_Dw, rows_Du, znames = [], [], [], []
    extra_B = []  # weight states are driven by the weighted signal
    states = list(plant.state_labels)
    n_total = n
    pending = []
    for name, weight in performance.items():
        for sig, c, dw, du in _signal_rows(plant, name, controls, iw, iu):
            pending.append((sig, c, dw, du, weight))
    for sig, c, dw, du, weight in pending:
        if isinstance(weight, (int, float, np.floating)):
            w = float(weight)
            if not (np.isfinite(w) and w > 0):
                raise ValueError(f"performance weight of {sig!r} = {weight!r}: must be > 0")
            rows_C.append(("static", w * c, None))
            rows_Dw.append(w * dw)
            rows_Du.append(w * du)
            znames.append(sig)
            continue
        W = control.ss(weight)
        if W.ninputs != 1 or W.noutputs != 1:
            raise ValueError(f"the weight of {sig!r} must be SISO")
        Aw, Bw, Cw, Dw = (np.atleast_2d(np.asarray(x, float)) for x in (W.A, W.B, W.C, W.D))
        if Aw.size and np.linalg.eigvals(Aw).real.max() >= 0:
            raise ValueError(f"the weight of {sig!r} must be stable")
        q = Aw.shape[0]
        rows_C.append(("dynamic", (c, Cw, Dw, n_total, q), None))
        rows_Dw.append(float(Dw[0, 0]) * dw)
        rows_Du.append(float(Dw[0, 0]) * du)
        znames.append(sig)
        extra_B.append((n_total, q, Aw, Bw, c, dw, du))
        states += [f"weight_{sig}_{k}" for k in range(q)]
        n_total += q
    # assemble
    Ag = np.zeros((n_total, n_total))
    Ag[:n, :n] = A
    B1 = np.zeros((n_total, len(iw)))
    B2 = np.zeros((n_total, len(iu)))
    B1[:n] = B[:, iw]
    B2[:n] = B[:, iu]
    for start, q, Aw, Bw, c, dw, du in extra_B:
        Ag[start:start + q, start:start + q] = Aw
        Ag[start:start + q, :n] = Bw @ c[None, :]
        B1[start:start + q] = Bw @ dw[None, :]
        B2[start:start + q] = Bw @ du[None, :]
    C1 = np.zeros((len(znames), n_total))
    for k, (kind, data, _) in enumerate(rows_C):
        if kind == "static":
            C1[k, :n] = data
        else:
            c, Cw, Dw, start, q = data
            C1[k, :n] = float(Dw[0, 0]) * c
            C1[k, start:start + q] = Cw[0]
    D11 = np.array(rows_Dw).reshape(len(znames), len(iw))
    D12 = np.array(rows_Du).reshape(len(znames), len(iu))
    kw = dict(states=tuple(states), disturbances=tuple(disturbances), controls=tuple(controls),
              performance=tuple(znames), n_plant=n)
    if measurements is None:
        return GeneralisedPlant(Ag, B1, B2, C1, D11, D12, **kw)
    C, D = np.asarray(plant.C, float), np.asarray(plant.D, float)
    im = []
    for mname in measurements:
        if mname not in plant.output_labels:
            raise unknown("measurement (plant output)", mname, plant.output_labels)
        im.append(plant.output_labels.index(mname))
    C2 = np.zeros((len(im), n_total))
    C2[:, :n] = C[im]
    D21 = D[np.ix_(im, iw)]
    D22 = D[np.ix_(im, iu)]
    noise = dict(sensor_noise or {})
    for mname in noise:
        if mname not in measurements:
            raise unknown("noisy measurement", mname, measurements)
    if noise:
        N = np.zeros((len(im), len(noise)))
        for j, (mname, level) in enumerate(noise.items()):
            if not (np.isfinite(level) and level > 0):
                raise ValueError(f"sensor_noise[{mname!r}] = {level!r}: must be > 0")
            N[list(measurements).index(mname), j] = float(level)
        D21 = np.hstack([D21, N])
        B1 = np.hstack([B1, np.zeros((n_total, len(noise)))])
        D11 = np.hstack([D11, np.zeros((len(znames), len(noise)))])
        kw["disturbances"] = tuple(disturbances) + tuple(f"noise_{m}" for m in noise)
    return GeneralisedPlant(Ag, B1, B2, C1, D11, D12, C2=C2, D21=D21, D22=D22,
                            measurements=tuple(measurements), **kw)


def remove_silent_integrators(gp: GeneralisedPlant, extra_outputs: np.ndarray | None = None,
                              tol: float = 1e-9) -> tuple[GeneralisedPlant, np.ndarray, list]:
    """Project out modes at s = 0 that no control can move and no output sees.

    The velocity-input full car has one: the wheels' warp, which integrates the road
    warp.  It is uncontrollable from the actuators (forces between body and wheels
    cannot change it) and, for comfort/force/modal outputs, unobservable.  It is found
    by structure (:func:`suspctl.plants.silent.silent_modes`: the warp combination of
    the deflection states, from the car's geometry), not by an eigenvalue tolerance,
    so the same plant always gives the same reduction.  Such a mode
    ``v`` (``A v = 0``, ``C v = 0``) is removed exactly by the projection
    ``x_r = P x`` onto the complement of ``v``; a state feedback ``u = K_r x_r``
    becomes ``u = K_r P x`` on the physical states, and leaves ``v`` at s = 0,
    unobservable, in the real closed loop.

    Parameters
    ----------
    gp : GeneralisedPlant
    extra_outputs : ndarray, optional
        Further output rows (e.g. constraint outputs) that must not see a removed mode.
    tol : float
        Unused (kept for callers of the earlier, eigenvalue-based version): the modes
        are found by structure.

    Returns
    -------
    (reduced plant, P, notes)
        ``P`` has shape (n_reduced, n); ``P = I`` when nothing is removed.

    Raises
    ------
    InfeasibleDesignError
        If a mode at s = 0 is uncontrollable but *seen* by a performance or
        constraint output (no controller could keep that output finite).
    """
    A = gp.A
    n = A.shape[0]
    # by structure (suspctl.plants.silent): the warp combination of the deflection
    # states, from the car's geometry -- never an eigenvalue tolerance
    silent = silent_modes(A, states=gp.states)
    if not silent or np.abs(silent.left @ gp.B2).max() > 0.0:
        return gp, np.eye(n), []
    Vz, _ = np.linalg.qr(silent.right)
    outputs = gp.C1 if extra_outputs is None else np.vstack([gp.C1, extra_outputs])
    seen = np.abs(outputs @ Vz).max() > 1e-7 * max(1.0, np.abs(outputs).max())
    if seen:
        raise InfeasibleDesignError(
            "the plant has an uncontrollable mode at s = 0 (with road-velocity inputs on a "
            "full car: the wheels' warp, integrating the road warp) that the performance or "
            "constraint outputs see, so no controller keeps them finite: leave warp-sensitive "
            "outputs (per-corner travel, tyre deflection/force) out, use modal combinations, "
            "or use a displacement-input plant"
        )
    # orthonormal complement of the silent modes
    U, _, _ = np.linalg.svd(Vz, full_matrices=True)
    P = U[:, Vz.shape[1]:].T
    Ar = P @ A @ P.T
    reduced = GeneralisedPlant(
        Ar, P @ gp.B1, P @ gp.B2, gp.C1 @ P.T, gp.D11, gp.D12,
        states=tuple(f"reduced_{k}" for k in range(P.shape[0])),
        disturbances=gp.disturbances, controls=gp.controls, performance=gp.performance,
        C2=None if gp.C2 is None else gp.C2 @ P.T, D21=gp.D21, D22=gp.D22,
        measurements=gp.measurements, n_plant=gp.n_plant - Vz.shape[1],
        notes=gp.notes)
    note = (f"removed {Vz.shape[1]} uncontrollable mode(s) at s = 0 that no performance "
            "output sees (road-warp integrator) by exact projection; it stays, marginally "
            "stable and unobservable, in the physical closed loop")
    return reduced, P, [note]


def common_reduction(gps: list, extras: list) -> tuple[list, np.ndarray, list]:
    """:func:`remove_silent_integrators` of the first vertex of a polytope, checked to
    be exact at every vertex.

    Parameters
    ----------
    gps : list of GeneralisedPlant
        The vertices' generalised plants (identical signals).
    extras : list of (ndarray or None)
        Per vertex, extra output rows (constraint outputs) that must not see the
        removed mode either.

    Returns
    -------
    (reduced plants, P, notes)
        One reduced plant per vertex, the common projection ``P`` (``I`` when nothing
        is removed) and the notes of the reduction.

    Raises
    ------
    InfeasibleDesignError
        A vertex does not share the first vertex's silent mode.
    """
    gp0, P, notes = remove_silent_integrators(gps[0], extras[0])
    out = [gp0]
    if P.shape[0] == P.shape[1]:
        return list(gps), P, notes
    removed = np.eye(P.shape[1]) - P.T @ P
    for k, g in enumerate(gps[1:], start=1):
        outs = g.C1 if extras[k] is None else np.vstack([g.C1, extras[k]])
        if np.abs(g.A @ removed).max() > 1e-9 * max(1.0, np.abs(g.A).max()) or \
                np.abs(outs @ removed).max() > 1e-7 * max(1.0, np.abs(outs).max()):
            raise InfeasibleDesignError(
                f"vertex {k} does not share vertex 0's silent mode at s = 0, so no common "
                "reduced model exists; use displacement-input plants")
        out.append(GeneralisedPlant(
            P @ g.A @ P.T, P @ g.B1, P @ g.B2, g.C1 @ P.T, g.D11, g.D12, states=gp0.states,
            disturbances=g.disturbances, controls=g.controls, performance=g.performance,
            n_plant=gp0.n_plant, notes=g.notes))
    return out, P, notes
