"""Stationary RMS on an ISO 8608 road, with the rear wheels' wheelbase delay.

The module gives the road's white road velocity, the shaping filter of its heights and
the rear wheels' wheelbase delay."""


from __future__ import annotations

import control
import numpy as np

from ..errors import unknown
from ..plants.batch import PlantBatch, as_batch
from ..roads import ISO8608_CLASSES
from ..signals import (
    REAR_CORNERS,
    RIGHT_CORNERS,
    corner_of,
    front_of,
    is_velocity_road,
)
from .lyapunov import white_noise_rms

__all__ = ["iso8608_velocity_intensity", "ISO8608_CUT_ON", "iso8608_rms",
           "road_height_filter", "iso8608_sources", "delay_rear_inputs"]



def iso8608_velocity_intensity(road_class: str, speed: float, n0: float = 0.1) -> float:
    """Two-sided white-noise intensity of the road velocity of an ISO 8608 road
    (waviness 2) at ``speed`` [m/s]: ``q = 2π² Gd(n0) n0² v`` [m²/s].

    Parameters
    ----------
    road_class : str
        "A" ... "H".
    speed : float
        Vehicle speed [m/s].
    n0 : float
        Reference spatial frequency of the class's Gd(n0) [cycles/m] (0.1 in the
        standard).

    Returns
    -------
    float
        q [m²/s].
    """
    if road_class not in ISO8608_CLASSES:
        raise unknown("ISO 8608 road class", road_class, ISO8608_CLASSES)
    from ..roads import vehicle_speed

    speed = vehicle_speed(speed)  # validates; warns above 70 m/s (km/h given?)
    return 2.0 * np.pi**2 * ISO8608_CLASSES[road_class] * n0**2 * float(speed)


#: ISO 8608's lowest spatial frequency [cycles/m]: the cut-on of the closed-form road.
ISO8608_CUT_ON = 0.011


def iso8608_rms(plant, road_class: str, speed: float,
                outputs: list[str] | None = None, tracks: str = "identical",
                wheelbase: float | None = None, pade_order: int = 6,
                cut_on: float = ISO8608_CUT_ON) -> dict:
    """Stationary RMS of a velocity-input plant on an ISO 8608 road.

    Parameters
    ----------
    plant : control.StateSpace, list of them, or PlantBatch
        With ``road_vel_<c>`` inputs (``road="velocity"``), asymptotically stable but
        for the full car's structural road-warp integrator (:mod:`suspctl.plants.silent`).
        A batch is solved in one batched Lyapunov computation (delay included).
    road_class : str
        "A" ... "H".
    speed : float
        Vehicle speed [m/s].
    outputs : list of str, optional
    tracks : {"identical", "independent"}
        Left and right wheels on the same profile, or on independent profiles of the
        same class.
    wheelbase : float, optional
        Needed when the plant has rear wheels: they see the front track
        ``wheelbase / speed`` later (a Padé approximant of ``pade_order``) [m].
    pade_order : int
        Order of the Padé approximant of the rear delay.
    cut_on : float
        Lowest spatial frequency of the road [cycles/m] (default ISO 8608's 0.011):
        the road height is white noise through ``1 / (s + 2π n_c v)``, the same road as
        :class:`suspctl.robustness.RoadFilter`.  ``0`` gives the pure ``n^-2`` road
        (white road velocity), whose height -- and the full car's road warp with it --
        has no finite variance.

    Returns
    -------
    dict
        ``{output: rms}`` in SI units (floats for one system, arrays (N,) for a batch).

    Notes
    -----
    A waviness-2 ISO 8608 road, ``Gd(n) = Gd(n0) (n / n0)^-2`` with ``n0 = 0.1``
    cycles/m, driven at speed ``v`` has a white road *velocity* of two-sided
    intensity ``q = 2π² Gd(n0) n0² v`` [m²/s] (:func:`iso8608_velocity_intensity`).
    Below the standard's band (``n < n_c``) the road is given a finite height: its
    height is ``z' = -a z + w`` with ``a = 2π n_c v`` and ``w`` white of intensity
    ``q``, so its PSD is ``Gd(n0) n0² / (n² + n_c²)``.  The stationary output covariance
    is then ``C P Cᵀ`` with ``A P + P Aᵀ + q B Bᵀ = 0`` on the car plus that filter --
    exact for the linear model, no simulation and no seed.  On a full car in velocity
    form the road's warp (the tracks' difference, front against rear) reaches the
    car's warp integrator; the cut-on makes it stationary, so every output has a
    finite, exact RMS (the warp mode is projected out by structure).  It is also
    reachable as :func:`suspctl.analysis.iso8608_rms`; the tests hold it against long
    simulated :class:`suspctl.roads.ISO8608` roads.

    Examples
    --------
    >>> iso8608_rms(quarter_car(car, road="velocity"), "C", speed=20.0,
    ...             outputs=["heave_acc", "travel"])            # doctest: +SKIP
    """
    q = iso8608_velocity_intensity(road_class, speed)
    if not (np.isfinite(cut_on) and cut_on >= 0):
        raise ValueError(f"cut_on = {cut_on!r}: the road's lowest spatial frequency must be "
                         "finite and >= 0 [cycles/m] (ISO 8608: 0.011)")
    inputs = (list(plant.input_labels) if isinstance(plant, control.StateSpace)
              else list(as_batch(plant).inputs))
    roads = [n for n in inputs if is_velocity_road(n)]
    if not roads:
        raise ValueError("iso8608_rms needs a velocity-input plant (road='velocity'); "
                         f"inputs are {inputs}")
    if tracks not in ("identical", "independent"):
        raise ValueError(f"tracks = {tracks!r}: must be 'identical' or 'independent'")
    rear, sources = iso8608_sources(roads, tracks)
    sys = plant
    if rear:
        if wheelbase is None:
            raise ValueError("the plant has rear wheels: give the wheelbase [m] for the "
                             "front-to-rear delay")
        sys = delay_rear_inputs(plant, rear, float(wheelbase) / float(speed), pade_order)
        sources = {k: [n for n in v if n not in rear] for k, v in sources.items()}
    sources = {k: v for k, v in sources.items() if v}
    if cut_on > 0:
        sys = road_height_filter(sys, sources, 2.0 * np.pi * float(cut_on) * float(speed))
        return white_noise_rms(sys, {f"road_noise_{k}": q for k in sources}, outputs)
    intensity = {tuple(v): q for v in sources.values()}
    return white_noise_rms(sys, intensity, outputs)


def road_height_filter(plant, sources: dict, rate: float):
    """The plant driven through first-order road-height filters, one per track.

    Track ``k`` has the road height ``z_k' = -a z_k + w_k`` and feeds its road-velocity
    inputs with ``z_k' = -a z_k + w_k``; ``w_k`` becomes the input ``road_noise_<k>``.

    Parameters
    ----------
    plant : control.StateSpace or PlantBatch
        Velocity-input plant (rear inputs already delayed, see :func:`delay_rear_inputs`).
    sources : dict
        ``{track: [road-velocity inputs it drives]}`` (:func:`iso8608_sources`).
    rate : float
        ``a = 2π n_c v`` [1/s] (> 0).

    Returns
    -------
    control.StateSpace or PlantBatch
        States: the plant's, then ``road_height_<k>`` per track; inputs: the plant's
        non-road inputs, then ``road_noise_<k>``.
    """
    single = isinstance(plant, control.StateSpace)
    b = as_batch(plant)
    N, n = b.A.shape[:2]
    names = list(b.inputs)
    driven = [nm for v in sources.values() for nm in v]
    keep = [k for k, nm in enumerate(names) if nm not in driven]
    t = len(sources)
    A = np.zeros((N, n + t, n + t))
    A[:, :n, :n] = b.A
    B = np.zeros((N, n + t, len(keep) + t))
    B[:, :n, :len(keep)] = b.B[:, :, keep]
    C = np.concatenate([b.C, np.zeros((N, b.C.shape[1], t))], axis=2)
    D = np.zeros((N, b.D.shape[1], len(keep) + t))
    D[:, :, :len(keep)] = b.D[:, :, keep]
    for j, cols in enumerate(sources.values()):
        idx = [names.index(c) for c in cols]
        Bj, Dj = b.B[:, :, idx].sum(axis=2), b.D[:, :, idx].sum(axis=2)
        A[:, :n, n + j] = -rate * Bj
        A[:, n + j, n + j] = -rate
        B[:, :n, len(keep) + j] = Bj
        B[:, n + j, len(keep) + j] = 1.0
        C[:, :, n + j] = -rate * Dj
        D[:, :, len(keep) + j] = Dj
    states = list(b.states) + [f"road_height_{k}" for k in sources]
    inputs = [names[k] for k in keep] + [f"road_noise_{k}" for k in sources]
    out = PlantBatch(A, B, C, D, tuple(states), tuple(inputs), b.outputs, f"{b.name}_road")
    if single:
        return control.ss(out.A[0], out.B[0], out.C[0], out.D[0], states=states,
                          inputs=inputs, outputs=list(out.outputs), name=out.name)
    return out


def iso8608_sources(road_inputs: list[str], tracks: str = "identical"):
    """Rear road inputs, and the road inputs fed by each independent track noise
    (``{"left": [...], "right": [...]}``; one track for ``"identical"``).

    Parameters
    ----------
    road_inputs : list of str
        The plant's road inputs (``road_vel_<c>``).
    tracks : {"identical", "independent"}
        One profile under both tracks, or one per track.

    Returns
    -------
    rear : list of str
        Road inputs of rear corners.
    sources : dict
        ``{track: [road inputs driven by it]}``.
    """
    if tracks not in ("identical", "independent"):
        raise ValueError(f"tracks = {tracks!r}: must be 'identical' or 'independent'")
    rear = [n for n in road_inputs if corner_of(n) in REAR_CORNERS]
    sources: dict[str, list[str]] = {}
    for n in road_inputs:
        side = "right" if (tracks == "independent" and corner_of(n) in RIGHT_CORNERS) else "left"
        sources.setdefault(side, []).append(n)
    return rear, sources


def delay_rear_inputs(plant, rear: list[str], delay: float, order: int = 6):
    """The plant (StateSpace or PlantBatch) with each rear input driven by its front
    input through a Padé delay (batched: the delay is the same for every design).

    Parameters
    ----------
    plant : control.StateSpace or PlantBatch
        Plant with front and rear road inputs.
    rear : list of str
        The rear road inputs to replace (e.g. ``["road_vel_rl", "road_vel_rr"]``); each
        is then fed by its front input (:func:`suspctl.signals.front_of`).
    delay : float
        Front-to-rear delay, wheelbase / speed [s].
    order : int
        Order of the Padé approximant of the delay.

    Returns
    -------
    control.StateSpace or PlantBatch
        Same kind as ``plant``, without the rear inputs, with ``order`` delay states
        per rear input (``delay_<input>_<k>``).
    """
    num, den = control.pade(delay, order)
    d = control.ss(control.tf(num, den))
    Ad, Bd, Cd, Dd = (np.asarray(x) for x in (d.A, d.B, d.C, d.D))
    single = isinstance(plant, control.StateSpace)
    b = as_batch(plant)
    A, B, C, D = b.A, b.B, b.C, b.D
    N, n = A.shape[:2]
    names = list(b.inputs)
    keep = [k for k, nm in enumerate(names) if nm not in rear]
    nd = Ad.shape[0]
    A_aug, B_aug, C_aug, D_aug = A, B[:, :, keep].copy(), C, D[:, :, keep].copy()
    states = list(b.states)
    for nm in rear:
        j, i = names.index(nm), names.index(front_of(nm))
        col = keep.index(i)
        n0 = A_aug.shape[1]
        A_new = np.zeros((N, n0 + nd, n0 + nd))
        A_new[:, :n0, :n0] = A_aug
        A_new[:, :n, n0:] = B[:, :, [j]] @ Cd
        A_new[:, n0:, n0:] = Ad
        B_new = np.concatenate([B_aug, np.zeros((N, nd, len(keep)))], axis=1)
        B_new[:, :n, col] += B[:, :, j] * Dd[0, 0]
        B_new[:, n0:, col] = Bd[:, 0]
        C_new = np.concatenate([C_aug, D[:, :, [j]] @ Cd], axis=2)
        D_aug[:, :, col] += D[:, :, j] * Dd[0, 0]
        A_aug, B_aug, C_aug = A_new, B_new, C_new
        states += [f"delay_{nm}_{k}" for k in range(nd)]
    out = PlantBatch(A_aug, B_aug, C_aug, D_aug, tuple(states),
                     tuple(names[k] for k in keep), b.outputs, f"{b.name}_delayed")
    if single:
        return control.ss(out.A[0], out.B[0], out.C[0], out.D[0], states=states,
                          inputs=list(out.inputs), outputs=list(out.outputs), name=out.name)
    return out

