"""The discrete preview model: the preview-augmented model and its Riccati solve.

It also gives the sample counts and the register slots each road height fills; the
theory is :mod:`suspctl.design.preview.lq`'s."""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import control
import numpy as np
import scipy.linalg

from ...errors import InfeasibleDesignError, SampleTimeError
from ...model import as_plant
from ...signals import force_inputs_of, front_of, is_velocity_road
from ...sim import discretise
from ..lqr import (
    lqr_weights,
    road_displacement_inputs,
    static_road_followers,
)

__all__ = ["PreviewModel", "preview_model", "preview_samples", "check_sample_time",
           "solve_preview", "held_force_cost", "sample_cost", "SampleCost", "PREVIEW_MODES",
           "RegisterMaps", "register_maps"]

#: Where the preview comes from (see the module docstring).
PREVIEW_MODES = ("lookahead", "wheelbase")


def _require_number(name: str, value, unit: str, example: str) -> None:
    """Refuse a value that is not a real number (a string, None, a bool) by name."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} = {value!r} ({type(value).__name__}): must be a number "
                        f"[{unit}], e.g. {name}={example}")


def check_sample_time(plant: control.StateSpace, dt: float) -> None:
    """Refuse a sample time that cannot resolve the car's oscillatory modes.

    A mode ``λ = σ ± jω`` needs at least four samples per period (``ω dt < π/2``) to be
    controlled by a sampled force; a coarser ``dt`` aliases it.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant.
    dt : float
        Sample time [s].

    Raises
    ------
    ValueError
        ``dt`` not finite and positive.
    SampleTimeError
        ``dt`` too coarse (names the mode and the largest ``dt`` that resolves it; a
        ValueError too).
    """
    _require_number("dt", dt, "s", "0.01")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r}: must be finite and > 0 [s]")
    lam = np.linalg.eigvals(np.asarray(plant.A, float))
    w = float(np.abs(lam.imag).max()) if lam.size else 0.0
    if w * dt >= np.pi / 2:
        raise SampleTimeError(
            f"dt = {dt:g} s cannot resolve the car's {w / (2 * np.pi):.3g} Hz mode (fewer "
            f"than four samples per period); use dt < {np.pi / 2 / w:.3g} s")


@dataclass(frozen=True)
class PreviewModel:
    """The discrete, preview-augmented design model (see the module docstring).

    Attributes
    ----------
    plant : control.StateSpace
        The continuous displacement-form plant.
    dt : float
        Sample time [s].
    forces : tuple of str
        Actuator inputs, in the order of the force vector.
    roads : tuple of str
        Road-displacement inputs, in the order of ``G_d``'s columns.
    mode : str
        ``"lookahead"`` or ``"wheelbase"``.
    samples : dict
        ``{road: number of previewed slope samples}``.
    source : dict
        ``{road: road whose disturbance feeds its register}`` (itself for a look-ahead
        road; the front road for a wheelbase-previewed rear road).
    Ad, Bd, Gd : numpy.ndarray
        ``x̃(k+1) = Ad x̃ + Bd F + Gd v`` (n×n, n×m, n×nr).
    Q, R, N : numpy.ndarray
        Per-sample cost ``x̃ᵀQx̃ + 2x̃ᵀNF + FᵀRF``: the continuous cost over each
        sample with the force held (:func:`held_force_cost`).
    Q_xv, Q_vv, N_vF : numpy.ndarray
        The road slope's part of the same cost, ``2x̃ᵀQ_xv v + vᵀQ_vv v + 2vᵀN_vF F``
        (n×nr, nr×nr, nr×m; :func:`sample_cost`): in ``Q_aug``/``N_aug`` at each
        previewed road's current slot; for a road with no preview its slope is unknown
        when the force is chosen, so it adds only ``σ² Q_vv[c, c]`` to the expected cost.
    slots : tuple of (int, int)
        ``(road index, i)`` of each register entry: ``v_road(k + i)``.
    A_aug, B_aug, E_aug, Q_aug, N_aug : numpy.ndarray
        The augmented system ``z(k+1) = A_aug z + B_aug F + E_aug w`` with ``w`` the
        unknown slope of each road, and its cost.
    """

    plant: control.StateSpace
    dt: float
    forces: tuple
    roads: tuple
    mode: str
    samples: dict
    source: dict
    Ad: np.ndarray
    Bd: np.ndarray
    Gd: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    N: np.ndarray
    Q_xv: np.ndarray
    Q_vv: np.ndarray
    N_vF: np.ndarray
    slots: tuple
    A_aug: np.ndarray
    B_aug: np.ndarray
    E_aug: np.ndarray
    Q_aug: np.ndarray
    N_aug: np.ndarray

    @property
    def n(self) -> int:
        """Number of plant states."""
        return self.Ad.shape[0]

    def slot_values(self, R: np.ndarray, k: int) -> np.ndarray:
        """Register contents at sample ``k`` from the wheel roads ``R`` (nr, T) [m]:
        ``v_c(k + i) = (r_c(k+i+1) - r_c(k+i)) / dt``, the road level after its last
        sample.

        Parameters
        ----------
        R : numpy.ndarray
            Road heights under every wheel by sample (rows in the order of ``roads``) [m].
        k : int
            The current sample.
        """
        T = R.shape[1]
        c, i = self._slot_index
        a, b = np.minimum(k + i, T - 1), np.minimum(k + i + 1, T - 1)
        return (R[c, b] - R[c, a]) / self.dt

    @functools.cached_property
    def _slot_index(self) -> tuple[np.ndarray, np.ndarray]:
        s = np.array(self.slots, dtype=int).reshape(-1, 2)
        return s[:, 0], s[:, 1]


def _pairs_front(roads: list[str]) -> dict[str, str]:
    """``{rear road: front road}`` of a car with rear corners."""
    out = {}
    for r in roads:
        try:
            f = front_of(r)
        except ValueError:
            continue
        if f in roads:
            out[r] = f
    return out


def preview_samples(plant, mode: str, dt: float, preview_time=None, preview_distance=None,
                    speed=None, wheelbase=None) -> tuple[dict, dict, dict]:
    """Number of previewed samples of each road and where its register is fed from.

    Parameters
    ----------
    plant : control.StateSpace
        Displacement-form plant.
    mode : {"lookahead", "wheelbase"}
        Source of the preview.
    dt : float
        Sample time [s].
    preview_time : float, optional
        Look-ahead time [s] (``"lookahead"``).
    preview_distance : float, optional
        Look-ahead distance [m] with ``speed`` (``"lookahead"``).
    speed : float, optional
        Vehicle speed [m/s].
    wheelbase : float, optional
        Front-to-rear axle distance [m] (``"wheelbase"``).

    Returns
    -------
    samples : dict
        ``{road: N_c}``.
    source : dict
        ``{road: road feeding its register}``.
    info : dict
        The preview time actually used and its quantisation [s].
    """
    roads = [plant.input_labels[i] for i in road_displacement_inputs(plant)]
    if mode not in PREVIEW_MODES:
        raise ValueError(f"mode = {mode!r}: must be 'lookahead' (a sensor sees the road "
                         "ahead of every wheel) or 'wheelbase' (the rear wheels are "
                         "previewed by the front)")
    for name, value, unit, example in (("preview_time", preview_time, "s", "0.3"),
                                       ("preview_distance", preview_distance, "m", "5.0"),
                                       ("speed", speed, "m/s", "15.0"),
                                       ("wheelbase", wheelbase, "m", "2.7")):
        if value is not None:
            _require_number(name, value, unit, example)
    if mode == "lookahead":
        if (preview_time is None) == (preview_distance is None):
            raise ValueError("give exactly one of preview_time [s] or preview_distance [m] "
                             "(with speed [m/s]) for mode='lookahead'")
        if preview_distance is not None:
            if speed is None or not (np.isfinite(speed) and speed > 0):
                raise ValueError(f"preview_distance needs a finite speed > 0 [m/s], got "
                                 f"{speed!r}")
            if not (np.isfinite(preview_distance) and preview_distance >= 0):
                raise ValueError(f"preview_distance = {preview_distance!r}: must be finite "
                                 "and >= 0 [m]")
            preview_time = preview_distance / speed
        if not (np.isfinite(preview_time) and preview_time >= 0):
            raise ValueError(f"preview_time = {preview_time!r}: must be finite and >= 0 [s]")
        N = round(preview_time / dt)
        if N == 0 and preview_time > 0:
            raise ValueError(
                f"preview of {preview_time:.3g} s is under half a sample (dt = {dt:g} s): "
                "it would round to no preview at all; give a preview longer than "
                f"{dt / 2:g} s, a shorter dt, or preview_time=0 for the discrete LQR")
        return ({r: N for r in roads}, {r: r for r in roads},
                {"preview_time_s": N * dt, "requested_preview_s": float(preview_time)})
    if preview_time is not None or preview_distance is not None:
        raise ValueError("mode='wheelbase' takes its preview from the wheelbase and speed; "
                         "do not give preview_time or preview_distance")
    pairs = _pairs_front(roads)
    if not pairs:
        raise ValueError(f"mode='wheelbase' needs a car with front and rear wheels; this "
                         f"plant's roads are {roads} (use mode='lookahead')")
    if wheelbase is None or speed is None or not (np.isfinite(speed) and speed > 0) \
            or not (np.isfinite(wheelbase) and wheelbase > 0):
        raise ValueError(f"mode='wheelbase' needs wheelbase [m] and speed [m/s] (finite, "
                         f"> 0), got wheelbase={wheelbase!r}, speed={speed!r}")
    tau = wheelbase / speed
    D = round(tau / dt)
    if D < 1 or abs(D * dt - tau) > 0.25 * dt:
        raise SampleTimeError(
            f"the wheelbase delay {tau:.4g} s is not resolved by dt = {dt:g} s (nearest "
            f"{D} samples, off by {abs(D * dt - tau):.3g} s); choose dt dividing "
            f"wheelbase/speed, e.g. dt = {tau / max(1, round(tau / dt)):.6g} s")
    samples = {r: 0 for r in roads}
    source = {r: r for r in roads}
    for rear, front in pairs.items():
        samples[rear] = D
        source[rear] = front
    return samples, source, {"preview_time_s": D * dt, "wheelbase_delay_s": tau,
                             "delay_samples": D}


def preview_model(model, weights: dict, force_weight, dt: float, samples: dict,
                  source: dict | None = None, mode: str = "lookahead") -> PreviewModel:
    """The discrete preview-augmented model of a car (module docstring).

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, displacement road input.
    weights : dict
        ``{output: weight}`` [1/(unit)²], as :func:`~suspctl.design.lqr.lqr_weights`.
    force_weight : float or dict
        Weight on each actuator force [1/N²].
    dt : float
        Sample time [s].
    samples : dict
        ``{road: number of previewed slope samples}`` (roads not named: 0).
    source : dict, optional
        ``{road: road whose disturbance feeds its register}`` (default: itself).
    mode : str
        Recorded with the model.

    Returns
    -------
    PreviewModel
    """
    plant = as_plant(model)
    ridx = road_displacement_inputs(plant)
    if not ridx or any(is_velocity_road(n) for n in plant.input_labels):
        raise ValueError("preview design needs a displacement-input plant (inputs road_<c>); "
                         "build it with car_model(params) (road='displacement')")
    forces = force_inputs_of(plant.input_labels)
    if not forces:
        raise ValueError("preview design needs actuator force inputs (force_<c>)")
    check_sample_time(plant, dt)
    bad = static_road_followers(plant, [o for o, w in weights.items() if w > 0], ridx)
    if bad:
        raise ValueError(f"weights on {bad}: these outputs follow a road step statically "
                         "(absolute heights); weight deflections, velocities or "
                         "accelerations")
    roads = [plant.input_labels[i] for i in ridx]
    unknown_roads = set(samples) - set(roads)
    if unknown_roads:
        raise ValueError(f"samples names roads {sorted(unknown_roads)} the plant does not "
                         f"have (roads: {roads})")
    source = dict(source or {})
    fi = [plant.input_labels.index(f) for f in forces]
    A = np.asarray(plant.A, float)
    B = np.asarray(plant.B, float)
    G = np.linalg.solve(A, B[:, ridx])
    Ad, Bz, _ = discretise(A, np.hstack([B[:, fi], G]), dt, "zoh")
    m = len(forces)
    Bd, Gd = Bz[:, :m], Bz[:, m:]
    cost = sample_cost(A, B[:, fi], G, *lqr_weights(plant, weights, force_weight), dt)
    Q, R, N = cost.Q, cost.R, cost.N
    n, nr = A.shape[0], len(roads)
    slots = tuple((c, i) for c, r in enumerate(roads) for i in range(int(samples.get(r, 0))))
    ns = len(slots)
    pos = {s: n + j for j, s in enumerate(slots)}
    nz = n + ns
    A_aug = np.zeros((nz, nz))
    A_aug[:n, :n] = Ad
    E = np.zeros((nz, nr))
    for c, r in enumerate(roads):
        Nc = int(samples.get(r, 0))
        src = roads.index(source.get(r, r))
        if Nc == 0:
            E[:n, src] += Gd[:, c]
            continue
        A_aug[:n, pos[(c, 0)]] = Gd[:, c]
        for i in range(Nc - 1):
            A_aug[pos[(c, i)], pos[(c, i + 1)]] = 1.0
        E[pos[(c, Nc - 1)], src] = 1.0
    B_aug = np.vstack([Bd, np.zeros((ns, m))])
    Q_aug = np.zeros((nz, nz))
    Q_aug[:n, :n] = Q
    N_aug = np.vstack([N, np.zeros((ns, m))])
    # the slope within the current sample, known for a previewed road (its slot 0): its
    # cross terms with the state and the force and its own square
    now = {c: pos[(c, 0)] for c in range(nr) if (c, 0) in pos}
    for c, j in now.items():
        Q_aug[:n, j] = Q_aug[j, :n] = cost.Q_xv[:, c]
        N_aug[j] = cost.N_vF[c]
        for c2, j2 in now.items():
            Q_aug[j, j2] = cost.Q_vv[c, c2]
    return PreviewModel(plant=plant, dt=float(dt), forces=tuple(forces), roads=tuple(roads),
                        mode=mode, samples={r: int(samples.get(r, 0)) for r in roads},
                        source={r: source.get(r, r) for r in roads}, Ad=Ad, Bd=Bd, Gd=Gd,
                        Q=Q, R=R, N=N, Q_xv=cost.Q_xv, Q_vv=cost.Q_vv, N_vF=cost.N_vF,
                        slots=slots, A_aug=A_aug, B_aug=B_aug, E_aug=E, Q_aug=Q_aug,
                        N_aug=N_aug)


class SampleCost(NamedTuple):
    """Per-sample cost of :func:`sample_cost`: ``x̃ᵀQx̃ + 2x̃ᵀNF + FᵀRF + 2x̃ᵀQ_xv v +
    vᵀQ_vv v + 2vᵀN_vF F`` (state ``x̃``, force ``F`` [N], road slopes ``v`` [m/s]).

    Attributes
    ----------
    Q, R, N : numpy.ndarray
        State, force and state-force weights (n×n, m×m, n×m).
    Q_xv, Q_vv, N_vF : numpy.ndarray
        State-slope, slope and slope-force weights (n×nr, nr×nr, nr×m).
    """

    Q: np.ndarray
    R: np.ndarray
    N: np.ndarray
    Q_xv: np.ndarray
    Q_vv: np.ndarray
    N_vF: np.ndarray


def sample_cost(A, B, G, Q, R, N, dt: float) -> SampleCost:
    """The continuous cost over one sample, force held and road slope constant.

    ``(1/dt) ∫_0^dt [x; F]ᵀ [[Q, N], [Nᵀ, R]] [x; F] dt`` with ``x' = A x + B F + G v``
    and ``F`` and ``v`` (the road's slope, a road linear between samples) constant over
    the sample, by one matrix exponential (Van Loan, 1978; as MATLAB's ``lqrd``, which
    has no ``v``).  The cost a discrete design minimises is then the one the car feels
    between the samples too: weighting the outputs at the sample instants alone lets a
    design null a held force's body acceleration there and leave it large in between
    (the 001 full car at 20 ms and comfort scale 1e4, measured when this cost came in:
    0.001 m/s² RMS at the samples, 0.29 m/s² over time; ``tests/test_preview.py``
    holds the difference on a car of its own).  The road's slope within the sample
    drives the state between the samples, so it has cross terms with the state and
    the force: for a previewed road, whose slope is known, they shape the preview
    gains (not the state gain).

    Parameters
    ----------
    A, B : numpy.ndarray
        Continuous state and force matrices (n×n, n×m).
    G : numpy.ndarray
        Continuous road-slope matrix (n×nr; n×0 for none) [per m/s].
    Q, R, N : numpy.ndarray
        Continuous cost weights (n×n, m×m, n×m).
    dt : float
        Sample time [s].

    Returns
    -------
    SampleCost
        ``(Q, R, N, Q_xv, Q_vv, N_vF)``, the per-sample cost at the sample instants
        (n×n, m×m, n×m, n×nr, nr×nr, nr×m).
    """
    A, B, G = (np.asarray(x, float) for x in (A, B, G))
    n, m = B.shape
    if G.size == 0:
        G = G.reshape(n, 0)
    shapes = {"A": (A.shape, (n, n)), "G": (G.shape[:1], (n,)), "Q": (np.shape(Q), (n, n)),
              "R": (np.shape(R), (m, m)), "N": (np.shape(N), (n, m))}
    bad = {k: got for k, (got, want) in shapes.items() if tuple(got) != want}
    if bad or G.ndim != 2:
        raise ValueError(f"sample_cost: shapes {bad or {'G': G.shape}} do not fit B "
                         f"{B.shape} (n = {n} states, m = {m} forces): A n×n, G n×nr, Q "
                         "n×n, R m×m, N n×m")
    nr = G.shape[1]
    k = n + m + nr
    F = np.zeros((k, k))
    F[:n, :n], F[:n, n:n + m], F[:n, n + m:] = A, B, G
    W = np.zeros((k, k))
    W[:n + m, :n + m] = np.block([[Q, N], [N.T, R]])
    M = np.zeros((2 * k, 2 * k))
    M[:k, :k] = -F.T
    M[:k, k:] = W
    M[k:, k:] = F
    E = scipy.linalg.expm(M * dt)
    Wd = E[k:, k:].T @ E[:k, k:] / dt
    Wd = 0.5 * (Wd + Wd.T)
    x, f, v = slice(0, n), slice(n, n + m), slice(n + m, k)
    return SampleCost(Wd[x, x], Wd[f, f], Wd[x, f], Wd[x, v], Wd[v, v], Wd[v, f])


def held_force_cost(A, B, Q, R, N, dt: float) -> tuple:
    """The continuous cost over one sample with the force held, for a level road.

    :func:`sample_cost` without the road's slope.

    Parameters
    ----------
    A, B : numpy.ndarray
        Continuous state and force matrices (n×n, n×m).
    Q, R, N : numpy.ndarray
        Continuous cost weights (n×n, m×m, n×m).
    dt : float
        Sample time [s].

    Returns
    -------
    (Q_d, R_d, N_d) : tuple of numpy.ndarray
        The per-sample cost ``xᵀQ_d x + 2xᵀN_d F + FᵀR_d F`` at the sample instants.
    """
    n = np.asarray(B).shape[0]
    return tuple(sample_cost(A, B, np.zeros((n, 0)), Q, R, N, dt)[:3])


def solve_preview(pm: PreviewModel) -> tuple[np.ndarray, np.ndarray]:
    """Gain and Riccati solution of the augmented system.

    Parameters
    ----------
    pm : PreviewModel

    Returns
    -------
    K : numpy.ndarray
        ``F = -K z`` (m × (n + n_slots)).
    P : numpy.ndarray
        The stabilising solution of the discrete Riccati equation.

    Raises
    ------
    InfeasibleDesignError
        No stabilising solution.
    """
    A, B, Q, R, S = pm.A_aug, pm.B_aug, pm.Q_aug, pm.R, pm.N_aug
    try:
        P = scipy.linalg.solve_discrete_are(A, B, Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise InfeasibleDesignError(
            f"the preview Riccati equation has no stabilising solution ({err}); every "
            "unstable mode must be controllable by the forces and seen by a weighted "
            "output") from err
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + S.T)
    return K, P


def _height_map(pm: PreviewModel):
    """Channels of the implemented controller and the linear maps from their windows.

    Each channel is one measured road signal with a delay line: a look-ahead channel
    is the road ``N_c`` samples ahead of wheel ``c`` (window: heights ``k .. k+N_c``);
    a wheelbase channel is a front road measured at its wheel (window ``k-D .. k``).
    Returns the channel names, their line lengths, the window offset of each road's
    current height and a function giving the slot map on the stacked windows.
    """
    roads = list(pm.roads)
    if pm.mode == "lookahead":
        channels = [(f"preview_{r}", r, pm.samples[r]) for r in roads]
        # window of road r: heights r(k) ... r(k+N)
        wheel = {r: (roads.index(r), 0) for r in roads}

        def slot_heights(c, i):
            return (c, i), (c, i + 1)
    else:
        fronts = [r for r in roads if pm.source[r] == r]
        D = max(pm.samples.values())
        channels = [(r, r, D if any(pm.source[q] == r and q != r for q in roads) else 0)
                    for r in fronts]
        idx = {r: j for j, (_, r, _) in enumerate(channels)}
        wheel = {}
        for r in roads:
            f = pm.source[r]
            L = channels[idx[f]][2]
            wheel[r] = (idx[f], L if f == r else L - pm.samples[r])

        def slot_heights(c, i):
            r = roads[c]
            j, off = wheel[r]
            return (j, off + i), (j, off + i + 1)
    return channels, wheel, slot_heights


class RegisterMaps(NamedTuple):
    """The implemented controller's road delay lines as linear maps.

    Every map acts on ``[lines, channels]``: the delay lines' states (the stacked
    windows of road heights [m]) and the channel inputs at the sample.

    Attributes
    ----------
    channels : tuple of str
        The channel inputs (``preview_<road>``, or the front roads in wheelbase mode).
    states : tuple of str
        The delay lines' state names.
    heights : numpy.ndarray
        ``(n_roads, nh + n_ch)``: the heights under the wheels now, in ``pm.roads``'s
        order [m].
    slopes : numpy.ndarray
        ``(n_slots, nh + n_ch)``: the register's slopes ``v`` in ``pm.slots``'s order
        [m/s].
    shift : numpy.ndarray
        ``(nh, nh + n_ch)``: the lines' next state.
    """

    channels: tuple
    states: tuple
    heights: np.ndarray
    slopes: np.ndarray
    shift: np.ndarray


def register_maps(pm: PreviewModel) -> RegisterMaps:
    """The delay lines, wheel heights and previewed slopes of a preview design's
    controller as matrices (:class:`RegisterMaps`), for code that builds a controller
    around the same road record (an estimator in front of the state feedback).

    Parameters
    ----------
    pm : PreviewModel
        The design model (its roads, preview samples, mode and ``dt``).

    Returns
    -------
    RegisterMaps
    """
    channels, wheel, slot_heights = _height_map(pm)
    lens = [L for _, _, L in channels]
    nh, nch = sum(lens), len(channels)
    start = np.cumsum([0] + lens[:-1]).tolist()

    def height(j, pos):
        row = np.zeros(nh + nch)
        row[start[j] + pos if pos < lens[j] else nh + j] = 1.0
        return row

    slopes = np.zeros((len(pm.slots), nh + nch))
    for s, (c, i) in enumerate(pm.slots):
        a, b = slot_heights(c, i)
        slopes[s] = (height(*b) - height(*a)) / pm.dt
    shift = np.zeros((nh, nh + nch))
    for j, L in enumerate(lens):
        for p in range(L):
            shift[start[j] + p] = height(j, p + 1)
    return RegisterMaps(tuple(ch for ch, _, _ in channels),
                        tuple(f"line_{ch}_{p}" for (ch, _, L) in channels for p in range(L)),
                        np.array([height(*wheel[r]) for r in pm.roads]).reshape(
                            len(pm.roads), nh + nch), slopes, shift)
