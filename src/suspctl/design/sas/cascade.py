"""Cascade stability-augmentation system (SAS) with input decoupling (studies 003, 004).

Outer (attitude) loop: for each modal coordinate m of the body (heave, pitch, roll) a
spring and a skyhook damper on the body's absolute motion give the demanded modal
force or torque

    f_m = -(K_s,m q_m + K_sky,m q_m'),

which the input-decoupling transformation (:mod:`.idt`) turns into corner forces.
Inner (ride) loop: per corner a spring and a damper on the suspension travel,

    F_ride,c = -(K_s,c travel_c + C_s,c travel_vel_c).

The actuator force of each corner is the sum.  Variants: ``"attitude"`` (outer only),
``"ride"`` (inner only), ``"both"``.  Gains are positive for stabilising action (a
spring or damper), in N/m, N·s/m (heave, travel) and N·m/rad, N·m·s/rad (pitch,
roll).  Study 003's tables 4.1/4.3/4.5/4.7 are available as :data:`GAINS_003`.

Absolute-attitude springs (``K_s,m q_m``) are load levelling: after a road step they
hold the body at its old height with a static force for ever (DC gain from a road
step to travel ``-K/(k + K)`` per unit step for a quarter car).  ``washout=T`` [s]
passes the absolute positions through ``T s / (T s + 1)`` first -- what an
integrated accelerometer or gyro gives on a car -- so the springs act on motion
faster than ``1/(2π T)`` Hz and a road step leaves no static travel or force.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np

from ...errors import IncompatibleModelError, unknown
from ...model import require_model
from ...signals import signal_name
from ..result import DesignResult, combine_controllers, finish, static_controller
from .idt import IDT, idt_for

__all__ = ["SasGains", "GAINS_003", "sas_controller", "sas_design", "pd_cascade"]

_RATE = {"heave": "heave_vel", "pitch": "pitch_rate", "roll": "roll_rate"}


@dataclass(frozen=True)
class SasGains:
    """Gains of a cascade SAS.

    Attributes
    ----------
    attitude : dict
        ``{mode: (spring, skyhook)}`` for modes heave [N/m, N·s/m], pitch and roll
        [N·m/rad, N·m·s/rad].
    ride : dict
        ``{corner: (spring [N/m], damper [N·s/m])}`` on the suspension travel.
    source : str
        Where the numbers come from.
    """

    attitude: dict = field(default_factory=dict)
    ride: dict = field(default_factory=dict)
    source: str = ""

    def __post_init__(self):
        for group in (self.attitude, self.ride):
            for key, pair in group.items():
                if len(pair) != 2 or not all(np.isfinite(v) and v >= 0 for v in pair):
                    raise ValueError(f"SAS gain {key!r} = {pair!r}: need (spring, damper), "
                                     "each finite and >= 0")


def _table(ksz, kst, kskz, kskt, ksf, csf, ksr, csr, source):
    return SasGains(attitude={"heave": (ksz, kskz), "pitch": (kst, kskt)},
                    ride={"front": (ksf, csf), "rear": (ksr, csr)}, source=source)


def _gains_003() -> dict:
    """Tables 4.1, 4.3, 4.5, 4.7 of study 003, per variant (K_sz, K_sθ, K_skyz,
    K_skyθ, K_sf, C_sf, K_sr, C_sr)."""
    rows = {
        "step40": ("4.1", (130, 700, 11000, 10), (10, 10, 6000, 600), (130, 700, 11000, 10, 10, 80, 900, 20)),
        "step100": ("4.3", (130, 10000, 11000, 100), (10, 10, 20, 700), (130, 10000, 11000, 100, 10, 10, 3000, 10)),
        "sine40": ("4.5", (2000, 1800, 40000, 50), (10, 7000, 50, 10), (2000, 1800, 40000, 50, 20, 20, 10, 20)),
        "sine100": ("4.7", (7000, 2000, 40000, 200), (20, 3000, 10, 10), (7000, 2000, 40000, 200, 20, 10, 20, 10)),
    }
    out = {}
    for test, (table, att, ride, both) in rows.items():
        src = f"study 003, table {table}"
        out[test] = {
            "attitude": _table(*att, 0, 0, 0, 0, src + " (attitude)"),
            "ride": _table(0, 0, 0, 0, *ride, src + " (ride)"),
            "both": _table(*both, src + " (attitude + ride)"),
        }
    return out


#: Study 003's gain tables: ``GAINS_003[test][variant]`` with test in step40, step100,
#: sine40, sine100 and variant in attitude, ride, both.  Reading notes: the ride rows
#: of tables 4.3 and 4.5 carry a stray number (14, 10) under K_skyz; a ride controller
#: has no skyhook term, so it is ignored.
GAINS_003 = _gains_003()


def _check_washout(washout):
    if washout is None:
        return None
    if isinstance(washout, bool) or not (np.isfinite(washout) and washout > 0):
        raise ValueError(f"washout = {washout!r}: must be a time constant > 0 [s] or None")
    return float(washout)


def sas_controller(model, gains: SasGains, variant: str = "both",
                   idt: IDT | None = None, washout: float | None = None):
    """The SAS as a static gain from its sensors to the corner forces.

    Parameters
    ----------
    model : CarModel
        The car: its geometry gives the IDT, its plant's outputs are checked against
        the SAS's sensors.
    gains : SasGains
        Attitude and ride gains (SI units).
    variant : {"attitude", "ride", "both"}
        Which loops to build.
    idt : IDT, optional
        Override the model's IDT.
    washout : float, optional
        Time constant T [s] of a washout ``T s / (T s + 1)`` on the absolute
        positions (heave, pitch, roll) before their springs; None: none (as the seeds).
        On a velocity-form plant (no absolute positions) the same filter is built from
        the rate, ``T / (T s + 1)`` on ``heave_vel``/``pitch_rate``/``roll_rate``.

    Returns
    -------
    control.StateSpace
        Inputs: modal positions/rates and per-corner travel/travel rate (only those
        with non-zero gains); outputs: ``force_<c>`` for every corner.

    Raises
    ------
    TypeError
        ``model`` is not a :class:`~suspctl.model.CarModel` (wrap parameters with
        :func:`suspctl.model.car_model`).
    IncompatibleModelError
        An absolute-position spring on a velocity-form plant without ``washout``.
    """
    model = require_model(model, "sas_controller")
    plant = model.plant
    if variant not in ("attitude", "ride", "both"):
        raise ValueError(f"variant = {variant!r}: must be 'attitude', 'ride' or 'both'")
    idt = idt_for(model) if idt is None else idt
    actuators = idt.actuators
    sensors, columns = [], []
    if variant in ("attitude", "both"):
        for mode, (ks, ksky) in gains.attitude.items():
            if mode not in idt.modes:
                raise unknown("SAS attitude mode", mode, idt.modes)
            col = idt.T[:, idt.modes.index(mode)]
            for signal, k in ((mode, ks), (_RATE[mode], ksky)):
                if k:
                    sensors.append(signal)
                    columns.append(-k * col)
    if variant in ("ride", "both"):
        for corner, (ks, cs) in gains.ride.items():
            if corner not in idt.corners:
                raise unknown("SAS ride corner", corner, idt.corners)
            col = np.zeros(len(actuators))
            col[idt.corners.index(corner)] = 1.0
            for signal, k in ((signal_name("travel", corner), ks),
                              (signal_name("travel_vel", corner), cs)):
                if k:
                    sensors.append(signal)
                    columns.append(-k * col)
    if not sensors:
        raise ValueError(f"the {variant!r} SAS has no non-zero gains")
    # merge repeated sensors
    merged: dict[str, np.ndarray] = {}
    for s, c in zip(sensors, columns):
        merged[s] = merged.get(s, 0.0) + c
    T = _check_washout(washout)
    for s in merged:
        if s not in plant.output_labels and not (T is not None and s in _RATE
                                                 and _RATE[s] in plant.output_labels):
            raise IncompatibleModelError(
                f"the SAS needs sensor {s!r}, which the plant does not output (absolute "
                "positions exist only in the displacement form): pass washout=T (the "
                "springs then act on the high-passed position, built from the rate "
                f"{_RATE.get(s, s)!r} on a velocity-form plant) or use the displacement form "
                "(car_model(params, road='displacement'))")
    K = np.column_stack(list(merged.values()))
    names = list(merged)
    washed = [j for j, n in enumerate(names) if n in _RATE] if T is not None else []
    if not washed:
        return static_controller(K, names, actuators, name=f"sas_{variant}")
    # the spring acts on the high-passed position T s / (T s + 1) q.  From the position
    # (displacement form): q - x_w with x_w' = (q - x_w) / T.  Without it (velocity
    # form) the same filter is T / (T s + 1) q' on the rate: z' = -z / T + q', spring
    # on z -- the same transfer from q, so the same loop
    washed_names = [names[j] for j in washed]
    from_rate = [j for j in washed if names[j] not in plant.output_labels]
    for j in from_rate:
        rate = _RATE[names[j]]
        if rate not in names:
            names.append(rate)
            K = np.column_stack([K, np.zeros(K.shape[0])])
    q = len(washed)
    A = -np.eye(q) / T
    B = np.zeros((q, len(names)))
    C = np.zeros((len(actuators), q))
    D = K.copy()
    for i, j in enumerate(washed):
        C[:, i] = -K[:, j]
        if j in from_rate:
            B[i, names.index(_RATE[names[j]])] = 1.0
            C[:, i] = K[:, j]
            D[:, j] = 0.0
        else:
            B[i, j] = 1.0 / T
    keep = [j for j in range(len(names)) if j not in from_rate]
    B, D = B[:, keep], D[:, keep]
    names = [names[j] for j in keep]
    return control.ss(A, B, C, D, inputs=names, outputs=list(actuators),
                      states=[f"washout_{n}" for n in washed_names], name=f"sas_{variant}")


def sas_design(model, gains: SasGains, variant: str = "both",
               name: str | None = None, washout: float | None = None) -> DesignResult:
    """Cascade SAS closed loop (see :func:`sas_controller`).

    Parameters
    ----------
    model : CarModel
        The car (geometry for the IDT; the loop is closed on ``model.plant``).
    gains : SasGains
        Attitude and ride gains (SI units).
    variant : {"attitude", "ride", "both"}
        Which loops to build.
    name : str, optional
        The design's name (default ``"sas_<variant>"``).
    washout : float, optional
        Washout time constant [s] on the absolute positions (see module docstring).

    Returns
    -------
    DesignResult
        ``gains`` flattened (``K_s_<mode>``, ``K_sky_<mode>``, ``K_s_<corner>``,
        ``C_s_<corner>``); ``info`` the variant, the source, the IDT.

    Raises
    ------
    TypeError
        ``model`` is not a :class:`~suspctl.model.CarModel` (a bare parameter set or
        plant): pass ``suspctl.model.car_model(params)``.
    """
    start = time.perf_counter()
    model = require_model(model, "sas_design")
    controller = sas_controller(model, gains, variant, washout=washout)
    idt = idt_for(model)
    flat = {}
    if variant in ("attitude", "both"):
        for mode, (ks, ksky) in gains.attitude.items():
            flat[f"K_s_{mode}"], flat[f"K_sky_{mode}"] = ks, ksky
    if variant in ("ride", "both"):
        for corner, (ks, cs) in gains.ride.items():
            flat[f"K_s_{corner}"], flat[f"C_s_{corner}"] = ks, cs
    info = {"variant": variant, "source": gains.source, "washout_s": washout,
            "idt": idt.T.tolist(), "idt_modes": list(idt.modes)}
    return finish(name or f"sas_{variant}", model.plant, controller, flat, info, start=start)


def pd_cascade(model, attitude_pd: dict, tau: float = 0.005, ride: dict | None = None,
               name: str = "pd_cascade", washout: float | None = None) -> DesignResult:
    """Cascade SAS whose outer loop is a PD (filtered derivative) per attitude mode
    (study 004): the PD on roll (and pitch) commands a torque, the IDT turns it into
    corner forces; an optional inner ride loop per corner adds spring/damper forces.

    Parameters
    ----------
    model : CarModel
        The car (geometry for the IDT; the loop is closed on ``model.plant``).
    attitude_pd : dict
        ``{mode: (kp, kd)}`` with mode in the IDT's modes (e.g. ``"roll"``, ``"pitch"``)
        [N·m/rad, N·m·s/rad].
    tau : float
        Derivative filter time constant [s].
    ride : dict, optional
        ``{corner: (spring, damper)}`` on the travel [N/m, N·s/m].
    name : str
        The design's name.
    washout : float, optional
        Time constant T [s] of a washout ``T s / (T s + 1)`` on each measured attitude
        before its PD, so a road step leaves no static force (see module docstring).
        On a velocity-form plant (no absolute attitude) the same filter is built from
        the rate, ``T / (T s + 1)`` on ``heave_vel``/``pitch_rate``/``roll_rate``.

    Returns
    -------
    DesignResult
        ``gains`` ``kp_<mode>``, ``kd_<mode>``, ``tau`` (and ``washout``, ride gains).

    Raises
    ------
    TypeError
        ``model`` is not a :class:`~suspctl.model.CarModel`: pass
        ``suspctl.model.car_model(params)``.
    IncompatibleModelError
        A PD on an absolute attitude of a velocity-form plant without ``washout``.
    """
    from ..pid import pid_controller

    start = time.perf_counter()
    model = require_model(model, "pd_cascade")
    idt = idt_for(model)
    parts = []
    for mode, (kp, kd) in attitude_pd.items():
        if mode not in idt.modes:
            raise unknown("attitude mode", mode, idt.modes)
        pd = pid_controller(kp, 0.0, kd, tau, measurement=mode, actuators=idt.actuators,
                            output_map=idt.T[:, idt.modes.index(mode)], name=f"pd_{mode}")
        T = _check_washout(washout)
        sensor = mode
        if mode not in model.plant.output_labels:
            if T is None or _RATE[mode] not in model.plant.output_labels:
                raise IncompatibleModelError(
                    f"the PD on {mode!r} needs the absolute {mode}, which the plant does not "
                    "output (absolute positions exist only in the displacement form): pass "
                    f"washout=T (the PD then acts on the high-passed {mode}, built from "
                    f"{_RATE[mode]!r}) or use the displacement form (car_model(params, "
                    "road='displacement'))")
            sensor = _RATE[mode]
        if T is not None:
            # T s / (T s + 1) on the position, or the same filter T / (T s + 1) on the rate
            hp = control.ss([[-1.0 / T]], [[1.0 / T]], [[-1.0]], [[1.0]]) if sensor == mode \
                else control.ss([[-1.0 / T]], [[1.0]], [[1.0]], [[0.0]])
            series = control.ss(control.series(hp, control.ss(pd.A, pd.B, pd.C, pd.D)))
            pd = control.ss(series.A, series.B, series.C, series.D, inputs=[sensor],
                            outputs=list(idt.actuators),
                            states=[f"s{k}" for k in range(series.nstates)],
                            name=f"pd_{mode}")
        parts.append(pd)
    if ride:
        parts.append(sas_controller(model, SasGains(ride=ride), "ride"))
    controller = combine_controllers(parts, name=name)
    gains = {f"kp_{m}": kp for m, (kp, kd) in attitude_pd.items()}
    gains.update({f"kd_{m}": kd for m, (kp, kd) in attitude_pd.items()})
    gains["tau"] = tau
    if washout is not None:
        gains["washout"] = washout
    for corner, (ks, cs) in (ride or {}).items():
        gains[f"K_s_{corner}"], gains[f"C_s_{corner}"] = ks, cs
    info = {"idt": idt.T.tolist(), "idt_modes": list(idt.modes),
            "structure": "outer PD per attitude mode -> IDT -> corner forces"
                         + (" + inner ride loop" if ride else "")}
    return finish(name, model.plant, controller, gains, info, start=start)
