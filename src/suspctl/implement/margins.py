"""Disk margins at the plant input: loop at a time and all actuators at once.

The loop is broken at the actuators (the plant input): ``L(s) = -K(s) P_u(s)``, with
``P_u`` the car from its forces to the controller's sensors and ``K`` the controller
(suspctl's controllers command ``u = K y``, so ``-K P`` is the negative-feedback loop
:func:`control.disk_margins` expects).  A perturbation ``u -> f_i u_i`` on every
actuator at once (diagonal, complex, each ``f_i`` in the disk of skew σ) keeps the
loop stable while ``f_i`` stays inside the disk of size α, the disk margin:

    α = 1 / max_ω μ( S(jω) + (σ - 1)/2 I ),   S = (I + L)⁻¹,

μ the structured singular value for a diagonal complex perturbation.  The skew is
``σ = 0`` by default (the balanced disk, symmetric in dB: gain ``1/γ ... γ``); ``σ = 1``
is the disk of the sensitivity, ``σ = -1`` of the complementary sensitivity.

* Loop at a time: each actuator's SISO loop (the others closed,
  :func:`suspctl.closedloop.loop_transfer`), its peak ``|S + (σ - 1)/2|`` as
  :func:`control.disk_margins` computes it, with the classical gain and phase margins
  (:func:`control.stability_margins`) beside it.
* Both on the frequency grid, then zoomed on the peak between its grid neighbours, so
  a lightly damped peak narrower than the grid's spacing is not missed (the tests hold
  the result against :func:`control.disk_margins` on a dense grid).
* All loops at once: the μ upper bound by diagonal scaling,
  ``min_D σ̄(D M D⁻¹)``, computed here frequency by frequency (scipy's minimiser over
  log D, started from Osborne's balancing), so slycot (which
  :func:`control.disk_margins` needs for a MIMO loop, through ``ab13md``) is not a
  dependency; the tests hold the two equal where slycot is installed.  A single
  actuator's all-loop margin is its loop-at-a-time one.

A design whose all-loop disk-based gain margin is below
:data:`DISK_MARGIN_THRESHOLD_DB` is flagged (``below_threshold``).

A discrete controller (a sample time ``dt`` > 0: the preview LQR of
:mod:`suspctl.design.preview`) is broken at the same place in discrete time: the car
sampled at ``dt`` with the force held (exact, :func:`suspctl.sim.discretise`), so the
perturbation acts on the held force sequence, ``L(z) = -K(z) P_u(z) z^-d`` with ``d``
samples of computation delay, and the frequencies run up to the Nyquist frequency
``π/dt``.  The controller's road channels (its ``channels``: the previewed road) are
inputs from outside the loop and are left out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
from scipy.optimize import minimize

from ..closedloop import loop_transfer
from ..errors import UnknownNameError
from ..sim import discretise
from .sampled import anti_aliased_sensor_plant, sensor_plant, with_output_delay
from .structure import require_stable_modulo, silent_integrators

__all__ = ["DISK_MARGIN_THRESHOLD_DB", "DiskMargins", "input_loop", "disk_margins",
           "mu_upper", "disk_from_alpha"]

#: All-loop disk-based gain margin below which a design is flagged [dB] (the classical
#: ±6 dB rule for a gain margin; α = 0.67 with the balanced disk).
DISK_MARGIN_THRESHOLD_DB = 6.0

_OMEGA = np.logspace(-3, 4.5, 500)  # rad/s: 0.16 mHz .. 5 kHz (an estimator can be slow)


def _loop_parts(design, plant, delay: int):
    """(sensor plant, controller) whose series is the loop at the plant input.

    A continuous controller: the car with the signals it reads (``delay`` must be 0).
    A discrete one: its inputs from outside the loop (``design.channels``) left out, the
    car sampled at its ``dt`` with the force held, a sensor with feedthrough from the
    force (an accelerometer) reading the force held until the sample (``u(k-1)``, the
    convention of :mod:`~suspctl.implement.sampled`), and ``delay`` samples of
    computation delay on the controller's outputs.
    """
    ctrl = design.controller
    plant = design.plant if plant is None else plant
    name = getattr(design, "name", "?")
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
        raise ValueError(f"delay = {delay!r}: give a whole number of samples >= 0")
    if plant.isdtime(strict=True):
        raise ValueError(f"plant {plant.name!r} is discrete (dt = {plant.dt}): give the "
                         "continuous car; a discrete controller's loop samples it at the "
                         "controller's dt")
    if ctrl.dt is True:
        raise ValueError(f"the controller of {name!r} is discrete with an unspecified sample "
                         "time (dt=True): give it its sample time in seconds")
    if not ctrl.isdtime(strict=True):
        if delay:
            raise ValueError(f"delay = {delay!r} samples on the continuous controller of "
                             f"{name!r}: a computation delay belongs to a discrete "
                             "controller; give delay=0, or sample it first "
                             "(suspctl.implement.sampled_design(design, dt, delay))")
        return sensor_plant(plant, ctrl.input_labels), ctrl
    outside = set(getattr(design, "channels", ()))
    inputs = list(ctrl.input_labels)
    fb = [n for n in inputs if n not in outside]
    idx = [inputs.index(n) for n in fb]
    A, B, C, D = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    if ctrl.nstates == 0 or not np.any(B[:, idx]):
        # the states (the preview's road registers) are driven from outside the loop
        # only: the loop sees the static gain
        K = control.ss(np.zeros((0, 0)), np.zeros((0, len(fb))),
                       np.zeros((ctrl.noutputs, 0)), D[:, idx], ctrl.dt, inputs=fb,
                       outputs=list(ctrl.output_labels), name=ctrl.name)
    else:
        K = control.ss(A, B[:, idx], C, D[:, idx], ctrl.dt, inputs=fb,
                       outputs=list(ctrl.output_labels), states=list(ctrl.state_labels),
                       name=ctrl.name)
    aa_hz = getattr(design, "anti_alias_hz", None)  # a SampledDesign's analog filters
    sp = (sensor_plant(plant, fb) if aa_hz is None
          else anti_aliased_sensor_plant(plant, K, aa_hz))
    forces = list(ctrl.output_labels)
    fi = [list(sp.input_labels).index(f) for f in forces]
    Ad, Bd, _ = discretise(np.asarray(sp.A, dtype=float), np.asarray(sp.B, dtype=float)[:, fi],
                           ctrl.dt, "zoh")
    Cs, Df = np.asarray(sp.C, dtype=float), np.asarray(sp.D, dtype=float)[:, fi]
    states = list(sp.state_labels)
    rows = [list(sp.output_labels).index(n) for n in fb]
    if np.any(Df[rows]):  # y(k) = C x(k) + D u(k-1): the held force as a state
        n, m = Ad.shape[0], len(forces)
        Ad = np.block([[Ad, np.zeros((n, m))], [np.zeros((m, n + m))]])
        Bd = np.vstack([Bd, np.eye(m)])
        Cs, Df = np.hstack([Cs, Df]), np.zeros_like(Df)
        states += [f"held_{f}" for f in forces]
    spd = control.ss(Ad, Bd, Cs, Df, ctrl.dt, inputs=forces, outputs=list(sp.output_labels),
                     states=states, name=f"{sp.name}_sampled")
    return spd, with_output_delay(K, int(delay))


def input_loop(design, plant=None, delay: int = 0) -> control.StateSpace:
    """The loop ``L = -K P_u`` broken at every actuator at once.

    Parameters
    ----------
    design : DesignResult or PreviewDesign
        A linear design (``controller`` reads plant outputs, states or sensors;
        continuous, or discrete with the car sampled at its rate).
    plant : control.StateSpace, optional
        The car (default the design's).
    delay : int
        Computation delay [samples] of a discrete controller (0 for a continuous one).

    Returns
    -------
    control.StateSpace
        Inputs and outputs: the actuator forces (discrete at the controller's ``dt``
        for a discrete controller).
    """
    sp, ctrl = _loop_parts(design, plant, delay)
    return _input_loop(sp, ctrl, getattr(design, "name", "design"))


def _input_loop(sp, ctrl, name) -> control.StateSpace:
    forces = list(ctrl.output_labels)
    fi = [list(sp.input_labels).index(f) for f in forces]
    yi = [list(sp.output_labels).index(s) for s in ctrl.input_labels]
    dt = ctrl.dt if ctrl.isdtime(strict=True) else 0
    P = control.ss(sp.A, np.asarray(sp.B)[:, fi], np.asarray(sp.C)[yi],
                   np.asarray(sp.D)[np.ix_(yi, fi)], dt)
    K = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, dt) if ctrl.nstates else control.ss(
        np.zeros((0, 0)), np.zeros((0, ctrl.ninputs)), np.zeros((ctrl.noutputs, 0)),
        np.asarray(ctrl.D), dt)
    L = -control.series(P, K)
    return control.ss(L.A, L.B, L.C, L.D, dt, inputs=forces,
                      outputs=[f"{f}_loop" for f in forces], name=f"L_{name}")


def _osborne(M: np.ndarray) -> tuple[np.ndarray, float]:
    """Osborne's balancing of ``|M|``: the scaling's logs and its bound σ̄(D M D⁻¹)."""
    x, bound = _osborne_batch(np.asarray(M)[None])
    return x[0], float(bound[0])


def _osborne_batch(Ms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_osborne` of every ``Ms[k]`` at once: the logs (K, m - 1) and the bounds
    (K,)."""
    K, m = Ms.shape[:2]
    d = np.ones((K, m))
    absM = np.abs(Ms) + 1e-300
    diag = np.einsum("kii->ki", absM)
    for _ in range(20):
        for i in range(m):
            row = np.sum(absM[:, i, :] * d[:, [i]] / d, axis=1) - diag[:, i]
            col = np.sum(absM[:, :, i] * d / d[:, [i]], axis=1) - diag[:, i]
            ok = (row > 0) & (col > 0)
            d[ok, i] *= np.sqrt(col[ok] / row[ok])
    x = np.log(d[:, 1:] / d[:, :1])
    dd = np.exp(np.concatenate([np.zeros((K, 1)), x], axis=1))
    bounds = np.linalg.norm(dd[:, :, None] * Ms / dd[:, None, :], 2, axis=(1, 2))
    return x, bounds


def _scaled_norm(M, x) -> float:
    dd = np.exp(np.concatenate([[0.0], x]))
    return float(np.linalg.norm((dd[:, None] * M) / dd[None, :], 2))


def _scaled_norm_and_gradient(M, x) -> tuple[float, np.ndarray]:
    """σ̄(D M D⁻¹) with ``D = diag(1, exp(x))`` and its gradient in ``x``: with ``u``,
    ``v`` the top singular vectors, ``∂σ̄/∂x_i = σ̄ (|u_i|² - |v_i|²)`` (where σ̄ is
    simple)."""
    dd = np.exp(np.concatenate([[0.0], x]))
    U, sv, Vh = np.linalg.svd((dd[:, None] * M) / dd[None, :])
    g = sv[0] * (np.abs(U[:, 0]) ** 2 - np.abs(Vh[0]) ** 2)
    return float(sv[0]), g[1:]


def mu_upper(M: np.ndarray) -> float:
    """Upper bound of μ of a square complex matrix for a diagonal complex perturbation:
    ``min_D σ̄(D M D⁻¹)`` over positive diagonal D.

    The bound is convex in ``log D``; it is minimised by BFGS with its gradient in
    closed form (:func:`_scaled_norm_and_gradient`) from Osborne's balancing, and by
    Nelder-Mead from there where the gradient does not vanish at the end (a repeated
    largest singular value, where σ̄ has a kink).

    Parameters
    ----------
    M : ndarray, shape (m, m)
        Complex matrix.

    Returns
    -------
    float
    """
    M = np.asarray(M, dtype=complex)
    if M.shape[0] == 1:
        return float(abs(M[0, 0]))
    x0, start = _osborne(M)
    res = minimize(lambda x: _scaled_norm_and_gradient(M, x), x0, jac=True, method="BFGS",
                   options={"gtol": 1e-10, "maxiter": 200})
    best = float(res.fun)
    if np.abs(_scaled_norm_and_gradient(M, res.x)[1]).max() > 1e-6 * best:
        nm = minimize(lambda x: _scaled_norm(M, x), res.x, method="Nelder-Mead",
                      options={"xatol": 1e-9, "fatol": 1e-13, "maxiter": 4000})
        best = min(best, float(nm.fun))
    return float(min(best, start, np.linalg.norm(M, 2)))


#: Relative accuracy of the peak of μ over frequency: a frequency whose Osborne bound
#: is within this of the best minimum found is not minimised (it cannot raise the
#: peak by more); 1e-7 is far below any printed digit of a margin, and spares the
#: minimisations on a flat peak (a peak at DC, where the zoom's points all agree).
MU_PEAK_RTOL = 1e-7


def _peak_mu(Ms: np.ndarray) -> tuple[float, int]:
    """max over k of :func:`mu_upper` of ``Ms[k]`` to :data:`MU_PEAK_RTOL`: the cheap
    Osborne bound everywhere, the minimisation only where that bound exceeds the best
    value found by more (it is an upper bound of each frequency's minimum, so the
    others cannot raise the peak by more)."""
    if Ms.shape[1] == 1:
        v = np.abs(Ms[:, 0, 0])
        return float(v.max()), int(np.argmax(v))
    bounds = _osborne_batch(Ms)[1]
    best, where = -np.inf, 0
    for k in np.argsort(bounds)[::-1]:
        if bounds[k] <= best * (1 + MU_PEAK_RTOL):
            break
        v = mu_upper(Ms[k])
        if v > best:
            best, where = v, int(k)
    return float(best), where


def disk_from_alpha(alpha: float, skew: float = 0.0) -> tuple[float, float]:
    """The disk-based gain margin [dB] and phase margin [deg] of a disk margin α.

    Parameters
    ----------
    alpha : float
        Disk margin (size of the disk), >= 0.
    skew : float
        The disk's skew σ.

    Returns
    -------
    gain_margin_db : float
        ``min(1/γ_min, γ_max)`` in dB (``inf`` for an unbounded disk).
    phase_margin_deg : float
        The disk's phase margin [deg].
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        gmin = (1 - 0.5 * alpha * (1 - skew)) / (1 + 0.5 * alpha * (1 + skew))
        gmax = (1 + 0.5 * alpha * (1 - skew)) / (1 - 0.5 * alpha * (1 + skew))
        if gmax <= 0 or not np.isfinite(gmax):
            gmax = np.inf
        gm = 20 * np.log10(min(1 / gmin if gmin > 0 else np.inf, gmax))
        if not np.isfinite(gmax):
            pm = 90.0
        else:
            c = (1 + gmin * gmax) / (gmin + gmax)
            pm = float(np.degrees(np.arccos(c))) if abs(c) < 1 else float("inf")
    return float(gm), pm


@dataclass(frozen=True)
class DiskMargins:
    """Disk margins of a design at the plant input.

    Attributes
    ----------
    design : str
        The design's name.
    skew : float
        The disk's skew σ (0: balanced).
    loops : dict
        Per actuator: ``{"disk_margin", "gain_margin_db", "phase_margin_deg"`` (disk
        based), ``"classical_gain_margin_db", "classical_phase_margin_deg"}``
        (:func:`control.stability_margins`; ``inf`` where the loop never crosses; NaN
        for a discrete loop, where its polynomial route is unreliable at the loop
        orders of a sampled car).
    all_loops : dict
        ``{"disk_margin", "gain_margin_db", "phase_margin_deg", "frequency_hz"}`` for
        every actuator perturbed at once (diagonal).
    threshold_db : float
        The flag's threshold [dB].
    omega : ndarray
        The frequencies the margins were computed on [rad/s].
    dt : float
        Sample time of the loop [s] (0: continuous).
    delay : int
        Computation delay in the loop [samples].
    """

    design: str
    skew: float
    loops: dict
    all_loops: dict
    threshold_db: float = DISK_MARGIN_THRESHOLD_DB
    omega: np.ndarray = field(default=None, repr=False, compare=False)
    dt: float = 0.0
    delay: int = 0

    @property
    def below_threshold(self) -> bool:
        """The all-loop disk-based gain margin is below :attr:`threshold_db`."""
        return self.all_loops["gain_margin_db"] < self.threshold_db


def _db(x):
    if x is not None and np.isnan(x):
        return float("nan")
    return float(20 * np.log10(x)) if x is not None and np.isfinite(x) and x > 0 else float("inf")


def disk_margins(design, skew: float = 0.0, omega=None, plant=None,
                 threshold_db: float = DISK_MARGIN_THRESHOLD_DB,
                 delay: int = 0, static: bool = True) -> DiskMargins:
    """Disk margins at the plant input, loop at a time and all loops at once.

    Parameters
    ----------
    design : DesignResult, PreviewDesign, SampledDesign ...
        A linear design: a continuous controller, or a discrete one (the loop is then
        broken in discrete time on the car sampled at its ``dt``, force held; a
        :class:`~suspctl.implement.SampledDesign`'s own computation delay and
        anti-aliasing filters are in its loop).
    skew : float
        Skew σ of the disk (0 balanced, 1 sensitivity, -1 complementary sensitivity).
    omega : array_like, optional
        Frequencies [rad/s] (default 1e-3 ... 3e4 rad/s, 500 points; a discrete loop's
        stop at its Nyquist frequency ``π/dt``, which is added); the all-loop peak is
        then zoomed on between its grid neighbours (4 rounds of 41 points).
    plant : control.StateSpace, optional
        The car (default the design's).
    threshold_db : float
        All-loop gain margin below which the design is flagged [dB].
    delay : int
        Computation delay of a discrete controller [samples]: the force computed at a
        sample acts ``delay`` samples later (0 for a continuous controller); added to
        a delay the controller already has (a SampledDesign's).
    static : bool
        Also evaluate the static loop (ω = 0) when ``omega`` starts above it (default);
        False gives the margins over ``omega`` alone, e.g. a band away from a peak at DC.

    Returns
    -------
    DiskMargins

    Raises
    ------
    UnknownNameError
        The design has no actuators (a passive car).
    ValueError
        A non-finite skew, a delay that is no whole number >= 0, a delay on a continuous
        controller, or frequencies beyond a discrete loop's Nyquist frequency.
    UnstableSystemError
        A discrete loop that its delay makes unstable (apart from the car's silent
        road-warp integrator).
    """
    ctrl = getattr(design, "controller", None)
    if not isinstance(ctrl, control.StateSpace) or ctrl.noutputs == 0:
        raise UnknownNameError(f"design {getattr(design, 'name', '?')!r} has no actuators: no "
                               "loop to break at the plant input")
    if not np.isfinite(skew):
        raise ValueError(f"skew = {skew!r}: must be finite")
    sp, ctrl = _loop_parts(design, plant, delay)
    dt = float(ctrl.dt) if ctrl.isdtime(strict=True) else 0.0
    if omega is None:
        omega = _OMEGA
        if dt:
            nyquist = np.pi / dt
            omega = np.append(omega[omega < nyquist], nyquist)
    else:
        omega = np.asarray(omega, dtype=float)
        if omega.size == 0 or not np.all(np.isfinite(omega)) or omega.min() < 0:
            raise ValueError("omega: give finite frequencies >= 0 [rad/s]")
        if dt and omega.max() > np.pi / dt * (1 + 1e-12):
            raise ValueError(f"omega up to {omega.max():.6g} rad/s: a loop sampled at dt = "
                             f"{dt:g} s has no frequencies beyond its Nyquist frequency "
                             f"π/dt = {np.pi / dt:.6g} rad/s")
    loops = {}
    for a in ctrl.output_labels:
        Li = loop_transfer(sp, ctrl, a)
        dm = 1.0 / _refined_peak(Li, omega, skew, static=static)[0]
        dgm, dpm = disk_from_alpha(dm, skew)
        gm = pm = float("nan")  # a discrete loop: not given (see DiskMargins.loops)
        if not dt:
            with np.errstate(over="ignore", invalid="ignore"):  # its polynomial route overflows
                gm, pm = control.stability_margins(Li)[:2]
        loops[a] = {"disk_margin": float(dm), "gain_margin_db": float(dgm),
                    "phase_margin_deg": float(dpm), "classical_gain_margin_db": _db(gm),
                    "classical_phase_margin_deg": (float(pm) if np.isfinite(pm) or np.isnan(pm)
                                                   else float("inf"))}
    name = getattr(design, "name", "design")
    total = int(delay) + int(getattr(design, "delay", 0) or 0)  # with a SampledDesign's own
    L = _input_loop(sp, ctrl, name)
    if dt:  # a delay can destabilise a discrete loop: no margin then
        car = design.plant if plant is None else plant
        require_stable_modulo(
            control.feedback(L, np.eye(L.ninputs)).A, silent_integrators(car),
            f"loop of {name!r} at dt = {dt:g} s with {total} sample(s) of computation delay "
            "(it has no margin: sample faster, or design for the delay)", dt)
    peak, w_peak = _refined_peak(L, omega, skew, static=static)
    alpha = 1.0 / peak
    gm, pm = disk_from_alpha(alpha, skew)
    return DiskMargins(name, float(skew), loops,
                       {"disk_margin": float(alpha), "gain_margin_db": gm,
                        "phase_margin_deg": pm, "frequency_hz": float(w_peak / (2 * np.pi))},
                       threshold_db, omega, dt, total)


def _loop_response(L, omega) -> np.ndarray:
    """``C (sI - A)⁻¹ B + D`` at ``s = jω`` (``z = e^{jω dt}`` for a discrete loop), shape
    (len(omega), p, m), by one LU solve per frequency: a delayed discrete loop's
    realisation (shift registers fed by a gain of 1e5 N/m) leaves ``zI - A`` with a
    condition near 1e12 at z = 1, where python-control's evaluation lost 4e-7 of the
    static loop; a solve keeps it to round-off."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (L.A, L.B, L.C, L.D))
    omega = np.asarray(omega, dtype=float)
    if A.size == 0:
        return np.broadcast_to(D.astype(complex), (omega.size,) + D.shape).copy()
    dt = L.dt if L.isdtime(strict=True) else 0
    s = np.exp(1j * omega * dt) if dt else 1j * omega
    M = s[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    out = np.full((omega.size,) + D.shape, np.nan, dtype=complex)
    for k in range(omega.size):
        try:
            out[k] = C @ np.linalg.solve(M[k], B) + D
        except np.linalg.LinAlgError:  # a pole right on the frequency: no value there
            pass
    return out


def _skewed_sensitivities(L, omega, skew):
    """``(I + L(jω))⁻¹ + (σ - 1)/2 I`` at every ω, shape (len(omega), m, m)."""
    m = L.ninputs
    G = _loop_response(L, omega)
    eye = np.eye(m)
    return np.linalg.inv(eye[None] + G) + 0.5 * (skew - 1) * eye[None]


def _refined_peak(L, omega, skew, rounds: int = 4, points: int = 41, static: bool = True):
    """The peak of μ over ``omega`` and at ω = 0 (the static loop: μ can rise towards
    DC, below any log grid), then zoomed ``rounds`` times on ``points`` frequencies
    between the grid peak's neighbours: a lightly damped peak narrower than the grid's
    spacing (3.5 % on the default grid) is not missed.  Returns (peak, ω [rad/s])."""
    peak, k = _peak_mu(_skewed_sensitivities(L, omega, skew))
    w_peak, grid = float(omega[k]), omega
    for _ in range(rounds):
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        if hi <= lo:
            break
        grid = np.geomspace(lo, hi, points) if lo > 0 else np.linspace(lo, hi, points)
        p, k = _peak_mu(_skewed_sensitivities(L, grid, skew))
        if p > peak:
            peak, w_peak = p, float(grid[k])
    if static and omega.min() > 0:
        with np.errstate(all="ignore"):
            M0 = _skewed_sensitivities(L, np.zeros(1), skew)
        if np.all(np.isfinite(M0)):
            p0, _ = _peak_mu(M0)
            if p0 > peak:
                peak, w_peak = p0, 0.0
    return peak, w_peak
