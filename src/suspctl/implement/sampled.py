"""Sampled controllers with computation delay, closed exactly on the continuous car.

:func:`sampled_design` discretises any linear design's controller at a sample time
``dt`` (:func:`control.c2d`, zero-order hold by default, or Tustin) with a computation
delay of 0 or more samples, and closes it on the car discretised *exactly* at the same
rate (:func:`suspctl.sim.discretise`: the forces held over each sample, the road
linear between samples as :func:`suspctl.simulate` drives it).  Timing at sample k:

* the sensors are read at ``t_k``; the force acting until then is ``u(k-1)``, so an
  output with feedthrough from the force (an accelerometer) reads
  ``C x(k) + D_r r(k) + D_u u(k-1)``;
* with no delay the new force ``u(k)`` acts from ``t_k`` (computation takes no
  time); with ``delay = d`` the force computed at ``t_k`` acts from ``t_{k+d}``;
* optionally every sensor passes an analog first-order anti-aliasing low-pass (cut-off
  ``anti_alias_hz``) before the sampler; it is part of the car's continuous dynamics.

The closed loop is a discrete ``control.StateSpace`` (sample time ``dt``; inputs the
roads, outputs every plant output then the forces); its outputs are exact at the
sample instants (between them it says nothing), so figures are computed from those
samples.  :func:`stability_limit` bisects the sample time at which the loop goes
unstable; :func:`slowest_rate_within` the longest sample time at which every figure
stays within a tolerance (5 %) of the continuous design's (a bisection: it assumes the
figures leave the band once, which it checks at the end points only).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import control
import numpy as np

from ..closedloop import with_state_outputs
from ..errors import SampleTimeError, UnknownNameError, UnstableSystemError
from ..model import CarModel
from ..signals import base_of, is_road_input
from ..sim import Response, discretise, input_array, simulate, time_vector
from .sensors import SENSOR_KINDS, with_sensor_outputs
from .structure import silent_integrators, unstable_modes

__all__ = ["SampledDesign", "sampled_design", "simulate_discrete", "road_table",
           "sampled_metrics",
           "ideal_metrics",
           "stability_limit", "slowest_rate_within", "sensor_plant", "METRICS",
           "rate_grid", "slowest_rate_on_grid"]

#: The figures compared between the ideal and the sampled loop: RMS body acceleration
#: (comfort), the largest RMS travel and RMS dynamic tyre force over the corners, and
#: the largest RMS actuator force.
METRICS = ("rms_heave_acc", "rms_travel", "rms_tyre_force", "rms_force")


def sensor_plant(plant, names) -> control.StateSpace:
    """``plant`` with every signal a controller reads among its outputs: sensors of the
    :mod:`~suspctl.implement.sensors` vocabulary and ``state_<s>`` states added.

    Parameters
    ----------
    plant : control.StateSpace
        The car.
    names : iterable of str
        The controller's inputs.

    Returns
    -------
    control.StateSpace
    """
    names = list(names)
    vocab = [n for n in names if n not in plant.output_labels and base_of(n) in SENSOR_KINDS]
    p = with_sensor_outputs(plant, vocab) if vocab else plant
    if any(n not in p.output_labels for n in names):
        p = with_state_outputs(p)
    missing = [n for n in names if n not in p.output_labels]
    if missing:
        raise UnknownNameError(f"the controller reads {missing}, which plant {plant.name!r} "
                               f"does not give (outputs: {', '.join(plant.output_labels)})")
    return p


def _discrete_controller(ctrl, dt, delay, method, name):
    """The controller at ``dt`` with ``delay`` samples of computation delay, as one
    discrete system (inputs sensors, outputs forces)."""
    if ctrl.nstates:
        cd = control.c2d(control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D), dt, method=method)
        A, B, C, D = (np.asarray(x, dtype=float) for x in (cd.A, cd.B, cd.C, cd.D))
    else:
        A, B = np.zeros((0, 0)), np.zeros((0, ctrl.ninputs))
        C, D = np.zeros((ctrl.noutputs, 0)), np.asarray(ctrl.D, dtype=float)
    states = [f"{ctrl.name}_{s}" for s in ctrl.state_labels]
    m = ctrl.noutputs
    for j in range(delay):
        # shift register: q_j(k+1) = (output of the stage before)(k); the force is the last
        n = A.shape[0]
        A2 = np.zeros((n + m, n + m))
        A2[:n, :n] = A
        A2[n:, :n] = C
        B2 = np.vstack([B, D])
        C2 = np.zeros((m, n + m))
        C2[:, n:] = np.eye(m)
        A, B, C, D = A2, B2, C2, np.zeros_like(D)
        states += [f"delay{j + 1}_{a}" for a in ctrl.output_labels]
    return control.ss(A, B, C, D, dt, inputs=list(ctrl.input_labels),
                      outputs=list(ctrl.output_labels), states=states, name=name)


def _pieces(plant, ctrl_d, anti_alias_hz):
    """The continuous car (with its anti-aliasing filters) split by road, force and
    sensor: ``(sp, A, B_r, B_u, C, D_r, D_u, Cs, Dsr, Dsu, road_names, aa_states)``."""
    sp = sensor_plant(plant, ctrl_d.input_labels)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sp.A, sp.B, sp.C, sp.D))
    labels, inputs = list(sp.output_labels), list(sp.input_labels)
    roads = [i for i, n in enumerate(inputs) if is_road_input(n)]
    forces = [inputs.index(a) for a in ctrl_d.output_labels]
    iy = [labels.index(s) for s in ctrl_d.input_labels]
    n, p, m = A.shape[0], len(iy), len(forces)
    Cs, Dsr, Dsu = C[iy], D[iy][:, roads], D[iy][:, forces]
    aa = []
    if anti_alias_hz is not None:
        # analog first-order low-pass on every sensor: f' = wc (y_s - f); sampled: f
        wc = 2 * np.pi * float(anti_alias_hz)
        A = np.block([[A, np.zeros((n, p))], [wc * Cs, -wc * np.eye(p)]])
        B = np.vstack([B, wc * D[iy]])
        Cs = np.hstack([np.zeros((p, n)), np.eye(p)])
        Dsr, Dsu = np.zeros((p, len(roads))), np.zeros((p, m))
        C = np.hstack([C, np.zeros((C.shape[0], p))])
        aa = [f"antialias_{s}" for s in ctrl_d.input_labels]
    return (sp, A, B[:, roads], B[:, forces], C, D[:, roads], D[:, forces], Cs, Dsr, Dsu,
            [inputs[i] for i in roads], aa)


def _closed(plant, ctrl_d, dt, anti_alias_hz, name):
    """The exact discrete closed loop of the continuous ``plant`` and ``ctrl_d``."""
    sp, A, B_r, B_u, C, D_r, D_u, Cs, Dsr, Dsu, road_names, aa = _pieces(
        plant, ctrl_d, anti_alias_hz)
    n, m = A.shape[0], B_u.shape[1]
    Ad, Br0, Br1 = discretise(A, B_r, dt, "foh")
    _, Bu, _ = discretise(A, B_u, dt, "zoh")
    Ak, Bk, Ck, Dk = (np.asarray(x, dtype=float) for x in
                      (ctrl_d.A, ctrl_d.B, ctrl_d.C, ctrl_d.D))
    q = Ak.shape[0]
    # state s = [x, h, xk]; h(k) = u(k-1)
    # y_s = Cs x + Dsr r + Dsu h;  u = Ck xk + Dk y_s
    Ux = Dk @ Cs
    Uh = Dk @ Dsu
    Uk = Ck
    Ur = Dk @ Dsr
    N = n + m + q
    Phi = np.zeros((N, N))
    G0 = np.zeros((N, len(road_names)))
    G1 = np.zeros((N, len(road_names)))
    Phi[:n, :n] = Ad + Bu @ Ux
    Phi[:n, n:n + m] = Bu @ Uh
    Phi[:n, n + m:] = Bu @ Uk
    G0[:n] = Br0 + Bu @ Ur
    G1[:n] = Br1
    Phi[n:n + m, :n] = Ux
    Phi[n:n + m, n:n + m] = Uh
    Phi[n:n + m, n + m:] = Uk
    G0[n:n + m] = Ur
    Phi[n + m:, :n] = Bk @ Cs
    Phi[n + m:, n:n + m] = Bk @ Dsu
    Phi[n + m:, n + m:] = Ak
    G0[n + m:] = Bk @ Dsr
    # outputs: plant outputs with the force u(k), then the forces
    Du = D_u
    Cy = np.vstack([np.hstack([C + Du @ Ux, Du @ Uh, Du @ Uk]), np.hstack([Ux, Uh, Uk])])
    Dy = np.vstack([D_r + Du @ Ur, Ur])
    # FOH on the road: xi = s - G1 r(k)
    Gam = Phi @ G1 + G0
    Dxi = Cy @ G1 + Dy
    states = ([f"plant_{s}" for s in sp.state_labels] + aa
              + [f"held_{a}" for a in ctrl_d.output_labels] + list(ctrl_d.state_labels))
    return control.ss(Phi, Gam, Cy, Dxi, dt, inputs=road_names,
                      outputs=list(sp.output_labels) + list(ctrl_d.output_labels),
                      states=states, name=name)


@dataclass(frozen=True)
class SampledDesign:
    """A design's controller sampled at ``dt`` with a computation delay, and its exact
    discrete closed loop on the continuous car.

    Attributes
    ----------
    design : object
        The continuous design (its ``controller`` and ``plant``).
    dt : float
        Sample time [s].
    delay : int
        Computation delay [samples].
    anti_alias_hz : float or None
        Cut-off of the analog first-order low-pass on every sensor [Hz] (None: none).
    method : str
        :func:`control.c2d` method of the controller (``"zoh"`` or ``"tustin"``).
    controller : control.StateSpace
        The discrete controller (sample time ``dt``; inputs the sensors, outputs the
        forces; the delay line among its states).
    closed_loop : control.StateSpace
        The discrete closed loop (inputs the roads; outputs every plant output, then
        the forces).
    timings : dict
        ``{"wall_s": ...}`` [s].
    """

    design: object
    dt: float
    delay: int
    anti_alias_hz: float | None
    method: str
    controller: control.StateSpace
    closed_loop: control.StateSpace
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def name(self) -> str:
        """``<design>_dt<µs>us_d<delay>`` (the sample time in whole microseconds)."""
        return self.controller.name

    def close(self, plant) -> control.StateSpace:
        """The same sampled controller closed exactly on another car.

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            A car with the design's signals.

        Returns
        -------
        control.StateSpace
            Discrete, sample time ``dt``.
        """
        if isinstance(plant, CarModel):
            plant = plant.plant
        return _closed(plant, self.controller, self.dt, self.anti_alias_hz,
                       f"{self.name}_closed_{plant.name}")

    def is_stable(self) -> bool:
        """Every mode inside the unit circle (apart from a velocity-form full car's
        road-warp integrator at z = 1)."""
        n0 = silent_integrators(self.design.plant)
        return unstable_modes(self.closed_loop.A, n0, self.dt).size == 0

    def simulate(self, road, duration: float, h_max: float = 1e-3, **road_kwargs) -> Response:
        """The sampled loop's response, the car stepped at ``h = dt / m <= h_max``.

        The car is discretised exactly at ``h`` (road linear between its samples, as
        :func:`suspctl.simulate` drives it on that grid; force held), the controller
        acts every ``m`` steps.  At ``m = 1`` this is the :attr:`closed_loop` driven
        by the road's samples (a test holds the two equal).

        Parameters
        ----------
        road : Profile or callable
            The road (as :func:`suspctl.simulate` takes it), or a function
            ``f(system, t) -> inputs`` (a recorded table, see :func:`road_table`).
        duration : float
            Length [s].
        h_max : float
            Longest step of the car's simulation [s] (default 1 ms, the ideal's).
        **road_kwargs
            ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

        Returns
        -------
        Response
            Every plant output then the forces, at every step ``h``.
        """
        m = max(1, int(np.ceil(self.dt / h_max - 1e-9)))
        h = self.dt / m
        t = time_vector(duration, h)
        sp, A, B_r, B_u, C, D_r, D_u, Cs, Dsr, Dsu, road_names, _ = _pieces(
            self.design.plant, self.controller, self.anti_alias_hz)
        probe = control.ss(np.zeros((0, 0)), np.zeros((0, len(road_names))),
                           np.zeros((0, 0)), np.zeros((0, len(road_names))),
                           inputs=road_names, name="roads")
        r = road(probe, t) if callable(road) else input_array(probe, road, t, **road_kwargs)
        Ad, Br0, Br1 = discretise(A, B_r, h, "foh")
        _, Bu, _ = discretise(A, B_u, h, "zoh")
        Ak, Bk, Ck, Dk = (np.asarray(x, dtype=float) for x in (
            self.controller.A, self.controller.B, self.controller.C, self.controller.D))
        # one state z = [x, xk, u]: a controller update z -> S z + Sr r(k), then the
        # car's step z -> P z + drive(k) (u held)
        n, q, na = A.shape[0], Ak.shape[0], Bu.shape[1]
        N = n + q + na
        Sr = np.zeros((N, r.shape[0]))
        Sr[n:n + q] = Bk @ Dsr
        Sr[n + q:] = Dk @ Dsr
        S = _update_matrix(n, q, na, Ak, Bk, Ck, Dk, Cs, Dsu)
        P = np.eye(N)
        P[:n, :n] = Ad
        P[:n, n + q:] = Bu
        drive = np.zeros((N, t.size))
        drive[:n] = Br0 @ r
        drive[:n, :-1] += Br1 @ r[:, 1:]
        Sr_r = (Sr @ r).T.copy()
        drive = drive.T.copy()
        Z, z = _multirate(S, P, Sr_r, drive, m)
        X, U, x = Z[:n], Z[n + q:], z[:n]
        Y = np.vstack([C @ X + D_r @ r + D_u @ U, U])
        if not np.all(np.isfinite(Y)):
            raise UnstableSystemError(f"the sampled loop {self.name!r} diverged")
        return Response(t, Y, tuple(sp.output_labels) + tuple(self.controller.output_labels),
                        r, tuple(road_names), self.name, x)


def _multirate_rows(S, P, Sr_r, drive, m):  # pragma: no cover - compiled by numba
    """``z <- S z + Sr_r[k]`` every ``m`` steps, record, ``z <- P z + drive[k]``."""
    T, N = drive.shape
    Z = np.empty((T, N))
    z = np.zeros(N)
    w = np.empty(N)
    for k in range(T):
        if k % m == 0:
            for i in range(N):
                acc = Sr_r[k, i]
                for j in range(N):
                    acc += S[i, j] * z[j]
                w[i] = acc
            z[:] = w
        Z[k] = z
        for i in range(N):
            acc = drive[k, i]
            for j in range(N):
                acc += P[i, j] * z[j]
            w[i] = acc
        z[:] = w
    return Z, z


_COMPILED = []


def _multirate(S, P, Sr_r, drive, m):
    """:func:`_multirate_rows`, compiled by numba when it is installed; returns the
    recorded states (N, T) and the final state."""
    if not _COMPILED:
        try:
            import numba

            _COMPILED.append(numba.njit(cache=True, nogil=True)(_multirate_rows))
        except ImportError:  # pure Python: slow but the same arithmetic
            _COMPILED.append(_multirate_rows)
    Z, z = _COMPILED[0](np.ascontiguousarray(S), np.ascontiguousarray(P),
                        np.ascontiguousarray(Sr_r), np.ascontiguousarray(drive), int(m))
    return Z.T, z


def _update_matrix(n, q, na, Ak, Bk, Ck, Dk, Cs, Dsu):
    """The controller update of ``z = [x, xk, u]``: x kept, ``xk <- Ak xk + Bk ys``,
    ``u <- Ck xk + Dk ys`` with ``ys = Cs x + Dsu u`` (the road's part apart)."""
    N = n + q + na
    S = np.zeros((N, N))
    S[:n, :n] = np.eye(n)
    S[n:n + q, :n] = Bk @ Cs
    S[n:n + q, n:n + q] = Ak
    S[n:n + q, n + q:] = Bk @ Dsu
    S[n + q:, :n] = Dk @ Cs
    S[n + q:, n:n + q] = Ck
    S[n + q:, n + q:] = Dk @ Dsu
    return S


def road_table(road, duration: float, h: float = 1e-4, **road_kwargs):
    """A road sampled once on a fine grid and interpolated linearly after (so that many
    sampled loops can be driven by it without synthesising it again).

    Parameters
    ----------
    road : Profile
        The road.
    duration : float
        Length [s].
    h : float
        Spacing of the table [s] (default 0.1 ms).
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    callable
        ``f(system, t) -> ndarray (n_inputs, len(t))`` for
        :meth:`SampledDesign.simulate`.
    """
    t_fine = time_vector(duration, h)
    cache = {}

    def table(system, t):
        key = tuple(system.input_labels)
        if key not in cache:
            cache[key] = input_array(system, road, t_fine, **road_kwargs)
        u = cache[key]
        return np.vstack([np.interp(t, t_fine, row) for row in u])

    return table


def simulate_discrete(system, road, t, **road_kwargs) -> Response:
    """A discrete system driven at its sample instants ``t`` (spacing its ``dt``).

    Parameters
    ----------
    system : control.StateSpace
        Discrete, named inputs.
    road : Profile or dict or ndarray
        Inputs (as :func:`suspctl.sim.input_array` takes them).
    t : ndarray
        Times [s], spaced by the system's sample time.
    **road_kwargs
        Road options (``speed`` [m/s] ...).

    Returns
    -------
    Response
    """
    u = input_array(system, road, t, **road_kwargs)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (system.A, system.B, system.C, system.D))
    x = np.zeros(A.shape[0])
    X = np.empty((A.shape[0], t.size))
    Bu = B @ u
    for k in range(t.size):
        X[:, k] = x
        x = A @ x + Bu[:, k]
    Y = C @ X + D @ u
    if not np.all(np.isfinite(Y)):
        raise UnstableSystemError(f"the sampled loop {system.name!r} diverged")
    return Response(t, Y, tuple(system.output_labels), u, tuple(system.input_labels),
                    system.name, x)


def sampled_design(design, dt: float, delay: int = 0, anti_alias_hz: float | None = None,
                   method: str = "zoh", check_stable: bool = True) -> SampledDesign:
    """Any linear design's controller sampled at ``dt`` with a computation delay.

    Parameters
    ----------
    design : DesignResult
        A linear design (``controller`` a continuous ``control.StateSpace``, ``plant``
        the car).
    dt : float
        Sample time [s], finite and > 0.
    delay : int
        Computation delay [samples], >= 0.
    anti_alias_hz : float, optional
        Cut-off of an analog first-order low-pass on every sensor [Hz].
    method : {"zoh", "tustin"}
        How the controller's dynamics are discretised (:func:`control.c2d`).
    check_stable : bool
        Raise :class:`~suspctl.errors.SampleTimeError` for an unstable sampled loop.

    Returns
    -------
    SampledDesign

    Raises
    ------
    SampleTimeError
        ``dt`` not finite and > 0, a negative or non-integer delay, or (with
        ``check_stable``) a sample time at or beyond the loop's stability limit.
    """
    start = time.perf_counter()
    ctrl, plant = getattr(design, "controller", None), getattr(design, "plant", None)
    if not isinstance(ctrl, control.StateSpace) or not isinstance(plant, control.StateSpace):
        raise TypeError(f"sampled_design needs a linear design (controller and plant "
                        f"control.StateSpace); got {type(design).__name__}")
    if ctrl.dt not in (0, None):
        raise TypeError(f"the controller of {design.name!r} is already discrete")
    try:
        dt = float(dt)
    except (TypeError, ValueError) as err:
        raise SampleTimeError(f"dt = {dt!r}: must be a number of seconds") from err
    if not (np.isfinite(dt) and dt > 0):
        raise SampleTimeError(f"dt = {dt!r}: must be finite and > 0 [s]")
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
        raise SampleTimeError(f"delay = {delay!r}: must be a whole number of samples >= 0")
    if anti_alias_hz is not None and not (np.isfinite(anti_alias_hz) and anti_alias_hz > 0):
        raise SampleTimeError(f"anti_alias_hz = {anti_alias_hz!r}: must be finite and > 0 [Hz] "
                              "or None")
    if method not in ("zoh", "tustin"):
        raise ValueError(f"method = {method!r}: must be 'zoh' or 'tustin'")
    name = f"{design.name}_dt{dt * 1e6:.0f}us_d{delay}"
    ctrl_d = _discrete_controller(ctrl, dt, int(delay), method, name)
    loop = _closed(plant, ctrl_d, dt, anti_alias_hz, f"{name}_closed")
    result = SampledDesign(design, dt, int(delay), anti_alias_hz, method, ctrl_d, loop,
                           {"wall_s": time.perf_counter() - start})
    if check_stable and not result.is_stable():
        bad = unstable_modes(loop.A, silent_integrators(plant), dt)
        raise SampleTimeError(
            f"{design.name} sampled at dt = {dt:g} s ({1 / dt:.4g} Hz) with {delay} sample(s) "
            f"of delay is unstable (|z| = {np.abs(bad).max():.4g} >= 1): dt is at or beyond "
            "the design's stability limit (suspctl.implement.stability_limit); sample faster")
    return result


def _metrics(res) -> dict:
    def rms(x):
        return float(np.sqrt(np.mean(np.asarray(x) ** 2)))

    names = res.output_names
    out = {"rms_heave_acc": rms(res["heave_acc"])}
    for key, base in (("rms_travel", "travel"), ("rms_tyre_force", "tyre_force"),
                      ("rms_force", "force")):
        vals = [rms(res[n]) for n in names if base_of(n) == base]
        out[key] = max(vals) if vals else 0.0
    return out


def ideal_metrics(design, road, duration: float, dt: float = 1e-3, **road_kwargs) -> dict:
    """:data:`METRICS` of the continuous design's closed loop (sampled every ``dt``).

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    road : Profile or callable
        The road, or a :func:`road_table`.
    duration : float
        Length [s].
    dt : float
        Output spacing of the simulation [s].
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        RMS values in SI units (m/s², m, N, N).
    """
    t = time_vector(duration, dt)
    if callable(road):
        return _metrics(simulate(design.closed_loop, road(design.closed_loop, t), t))
    return _metrics(simulate(design.closed_loop, road, t, **road_kwargs))


def sampled_metrics(sampled: SampledDesign, road, duration: float, **road_kwargs) -> dict:
    """:data:`METRICS` of a sampled loop, from its samples.

    Parameters
    ----------
    sampled : SampledDesign
        The sampled design.
    road : Profile or callable
        The road, or a :func:`road_table`.
    duration : float
        Length [s].
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
    """
    return _metrics(sampled.simulate(road, duration, **road_kwargs))


def _stable_at(design, dt, delay, anti_alias_hz, method) -> bool:
    return sampled_design(design, dt, delay, anti_alias_hz, method,
                          check_stable=False).is_stable()


def stability_limit(design, delay: int = 0, anti_alias_hz: float | None = None,
                    method: str = "zoh", dt_min: float = 1e-5, dt_max: float = 1.0,
                    rtol: float = 1e-3, per_decade: int = 24) -> float:
    """The sample time at which the sampled loop goes unstable [s] (bisection).

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    delay : int
        Computation delay [samples].
    anti_alias_hz : float, optional
        Anti-aliasing cut-off [Hz].
    method : {"zoh", "tustin"}
        Controller discretisation.
    dt_min, dt_max : float
        Search range [s]; ``dt_min`` must be stable.
    rtol : float
        Relative width of the final bracket.
    per_decade : int
        Points per decade of the scan that brackets the first unstable sample time
        (a band of instability narrower than one step, ~10 %, can be missed).

    Returns
    -------
    float
        The shortest unstable sample time found (``inf`` if stable up to ``dt_max``).

    Raises
    ------
    SampleTimeError
        Already unstable at ``dt_min``.
    """
    if not _stable_at(design, dt_min, delay, anti_alias_hz, method):
        raise SampleTimeError(f"{design.name} is unstable even at dt = {dt_min:g} s")
    # a log grid, not doubling: a loop can be unstable in a band of sample times only
    grid = np.geomspace(dt_min, dt_max, int(np.ceil(per_decade * np.log10(dt_max / dt_min))) + 1)
    lo = hi = None
    for a, b in itertools.pairwise(grid):
        if not _stable_at(design, b, delay, anti_alias_hz, method):
            lo, hi = a, b
            break
    if hi is None:
        return float("inf")
    while hi / lo - 1 > rtol:
        mid = np.sqrt(lo * hi)
        if _stable_at(design, mid, delay, anti_alias_hz, method):
            lo = mid
        else:
            hi = mid
    return float(hi)


def slowest_rate_within(design, road, duration: float, tolerance: float = 0.05,
                        delay: int = 0, anti_alias_hz: float | None = None,
                        method: str = "zoh", reference: dict | None = None,
                        dt_min: float = 1e-4, rtol: float = 0.02, **road_kwargs) -> dict:
    """The longest sample time whose figures are all within ``tolerance`` of the ideal.

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    road : Profile or callable
        The road the figures are measured on (or a :func:`road_table`).
    duration : float
        Its length [s].
    tolerance : float
        Allowed relative change of every figure of :data:`METRICS` (0.05: 5 %).
    delay : int
        Computation delay [samples].
    anti_alias_hz : float, optional
        Anti-aliasing cut-off [Hz].
    method : {"zoh", "tustin"}
        Controller discretisation.
    reference : dict, optional
        The ideal figures (default :func:`ideal_metrics` at 1 ms).
    dt_min : float
        Shortest sample time tried [s] (must be within the tolerance).
    rtol : float
        Relative width of the final bracket.
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        ``dt_s`` (the longest sample time found within), ``rate_hz`` (1/dt_s),
        ``unstable_dt_s`` and ``unstable_rate_hz`` (:func:`stability_limit`),
        ``figures`` at ``dt_s`` and ``reference``.
    """
    if not callable(road):
        road = road_table(road, duration, **road_kwargs)
    ref = reference or ideal_metrics(design, road, duration)

    def within(dt):
        sd = sampled_design(design, dt, delay, anti_alias_hz, method, check_stable=False)
        if not sd.is_stable():
            return False, None
        m = sampled_metrics(sd, road, duration)
        ok = all(abs(m[k] - ref[k]) <= tolerance * abs(ref[k]) for k in METRICS if ref[k] > 0)
        return ok, m

    limit = stability_limit(design, delay, anti_alias_hz, method)
    ok, figs = within(dt_min)
    if not ok:
        raise SampleTimeError(f"{design.name} is not within {tolerance:.0%} of its ideal "
                              f"figures even at dt = {dt_min:g} s")
    lo, hi = dt_min, min(limit, 1.0)
    ok_hi, _ = within(hi * (1 - 1e-6)) if np.isfinite(hi) else (False, None)
    if ok_hi:
        lo = hi * (1 - 1e-6)
    while hi / lo - 1 > rtol and not ok_hi:
        mid = np.sqrt(lo * hi)
        ok, m = within(mid)
        if ok:
            lo, figs = mid, m
        else:
            hi = mid
    _, figs = within(lo)
    return {"dt_s": float(lo), "rate_hz": 1.0 / lo, "unstable_dt_s": limit,
            "unstable_rate_hz": 1.0 / limit if np.isfinite(limit) else 0.0,
            "figures": figs, "reference": ref}


def rate_grid(per_decade: int = 12, fastest_hz: float = 1e4,
              slowest_hz: float = 1.0) -> np.ndarray:
    """The sample rates of :func:`slowest_rate_on_grid`: ``10**(j / per_decade)`` Hz
    from ``fastest_hz`` down to ``slowest_hz``, fastest first.

    Parameters
    ----------
    per_decade : int
        Rates per decade (3: 1, 2.15, 4.64, 10 ... Hz; 12: steps of 21 %).
    fastest_hz : float
        Fastest rate [Hz] (rounded to the grid).
    slowest_hz : float
        Slowest rate [Hz] (rounded to the grid).

    Returns
    -------
    ndarray
        Rates [Hz], descending.

    Raises
    ------
    SampleTimeError
        ``per_decade`` not a whole number >= 1, or the rates not finite with
        ``fastest_hz > slowest_hz > 0``.
    """
    if isinstance(per_decade, bool) or not isinstance(per_decade, (int, np.integer)) \
            or per_decade < 1:
        raise SampleTimeError(f"per_decade = {per_decade!r}: must be a whole number >= 1")
    if not (np.isfinite(fastest_hz) and np.isfinite(slowest_hz) and fastest_hz > slowest_hz > 0):
        raise SampleTimeError(f"rates {fastest_hz!r} .. {slowest_hz!r} Hz: need finite "
                              "fastest > slowest > 0")
    top = round(float(per_decade * np.log10(fastest_hz)))
    bottom = round(float(per_decade * np.log10(slowest_hz)))
    return 10.0 ** (np.arange(top, bottom - 1, -1) / per_decade)


def slowest_rate_on_grid(design, road, duration: float, tolerance: float = 0.05,
                         delay: int = 0, rates=None, anti_alias_hz: float | None = None,
                         method: str = "zoh", reference: dict | None = None,
                         **road_kwargs) -> dict:
    """The slowest rate of a grid down to which every figure stays within ``tolerance``
    of the ideal: the rates are tried fastest first, and the search stops at the first
    one that is unstable or outside the band.

    Unlike :func:`slowest_rate_within` (a bisection) the answer is a point of a stated
    grid, and it is checked at every faster rate of the grid; the next slower rate is
    the one that left the band (or was unstable).

    Parameters
    ----------
    design : DesignResult
        The continuous design.
    road : Profile or callable
        The road the figures are measured on (or a :func:`road_table`).
    duration : float
        Its length [s].
    tolerance : float
        Allowed relative change of every figure of :data:`METRICS` (0.05: 5 %).
    delay : int
        Computation delay [samples].
    rates : array_like, optional
        The grid [Hz], fastest first (default :func:`rate_grid`, 12 per decade,
        10 kHz to 1 Hz).
    anti_alias_hz : float, optional
        Anti-aliasing cut-off [Hz].
    method : {"zoh", "tustin"}
        Controller discretisation.
    reference : dict, optional
        The ideal figures (default :func:`ideal_metrics` at 1 ms).
    **road_kwargs
        ``speed`` [m/s], ``wheelbase`` [m], ``right`` ...

    Returns
    -------
    dict
        ``rate_hz`` and ``dt_s`` (the slowest rate within), ``figures`` there,
        ``next_rate_hz`` (the grid's next slower rate, ``nan`` at the grid's end) and
        ``next_outcome`` (``"outside"``, ``"unstable"`` or ``"end of grid"``),
        ``next_figures`` (None unless outside), ``reference``, ``rates`` (the grid),
        ``unstable_rate_hz`` (the fastest rate of the grid at which the loop is
        unstable, by eigenvalues only below the band; 0 when stable down to the grid's
        end).

    Raises
    ------
    SampleTimeError
        Not within the band even at the grid's fastest rate, or ``rates`` not a
        descending grid.
    """
    if not callable(road):
        road = road_table(road, duration, **road_kwargs)
    ref = reference or ideal_metrics(design, road, duration)
    grid = rate_grid() if rates is None else np.asarray(rates, dtype=float)
    if grid.size == 0 or np.any(np.diff(grid) >= 0):
        raise SampleTimeError("rates must be a non-empty grid in descending order [Hz]")
    last, figs = None, None
    for i, rate in enumerate(grid):
        sd = sampled_design(design, 1.0 / rate, delay, anti_alias_hz, method,
                            check_stable=False)
        outcome, m = "unstable", None
        if sd.is_stable():
            m = sampled_metrics(sd, road, duration)
            ok = all(abs(m[k] - ref[k]) <= tolerance * abs(ref[k])
                     for k in METRICS if ref[k] > 0)
            outcome = "within" if ok else "outside"
        if outcome != "within":
            if last is None:
                raise SampleTimeError(
                    f"{design.name} with {delay} sample(s) of delay is {outcome} "
                    f"{tolerance:.0%} of its ideal figures even at {rate:.4g} Hz, the "
                    "fastest rate of the grid")
            unstable = float(rate) if outcome == "unstable" else 0.0
            for slower in grid[i + 1:] if outcome != "unstable" else ():
                if not sampled_design(design, 1.0 / slower, delay, anti_alias_hz, method,
                                      check_stable=False).is_stable():
                    unstable = float(slower)
                    break
            return {"rate_hz": float(grid[last]), "dt_s": 1.0 / float(grid[last]),
                    "figures": figs, "next_rate_hz": float(rate), "next_outcome": outcome,
                    "next_figures": m, "reference": ref, "rates": grid,
                    "unstable_rate_hz": unstable}
        last, figs = i, m
    return {"rate_hz": float(grid[-1]), "dt_s": 1.0 / float(grid[-1]), "figures": figs,
            "next_rate_hz": float("nan"), "next_outcome": "end of grid", "next_figures": None,
            "reference": ref, "rates": grid, "unstable_rate_hz": 0.0}


def _process_covariance(A, G, W, dt):
    """``Qd = ∫_0^dt e^{Aτ} G W Gᵀ e^{Aᵀτ} dτ`` (Van Loan's block exponential)."""
    import scipy.linalg

    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A * dt
    M[:n, n:] = G @ W @ G.T * dt
    M[n:, n:] = A.T * dt
    E = scipy.linalg.expm(M)
    Phi_T = E[n:, n:]
    Qd = Phi_T.T @ E[:n, n:]
    return 0.5 * (Qd + Qd.T)


def sampled_estimated_design(design, sensors, dt: float, delay: int = 0, noise=None,
                             road_model=None, anti_alias_hz: float | None = None,
                             check_stable: bool = True) -> SampledDesign:
    """A design's controller fed by a *discrete-time* Kalman filter at the sample rate
    (:func:`control.dlqe`), sampled with 0 or 1 sample of computation delay.

    The continuous estimator of :func:`~suspctl.implement.estimator.estimated_design`,
    discretised by :func:`sampled_design`, ignores that the car between samples is
    driven by held forces: at rates near its fast poles the loop goes unstable (the
    full car's estimate on body accelerometers and travel already at 5 kHz).  Here the
    filter's model is the car discretised exactly at ``dt`` (forces held, the road
    velocity's white noise integrated over the step by Van Loan's formula, each sensor's
    white noise of intensity ``V`` read as variance ``V / dt``), measured at ``t_k``
    with the force held until then; the estimate is corrected by the sample of ``t_k``
    (current estimator), the design's controller (discretised, :func:`control.c2d`)
    reads the estimated sensors, and the filter predicts with the force actually
    applied (the delayed one when ``delay = 1``).

    Parameters
    ----------
    design : DesignResult
        A linear design.
    sensors : iterable of str
        Measured sensors (:mod:`~suspctl.implement.sensors`).
    dt : float
        Sample time [s].
    delay : {0, 1}
        Computation delay [samples].
    noise : float or dict, optional
        Noise densities [unit/√Hz].
    road_model : RoadModel, optional
        The road the filter expects.
    anti_alias_hz : float, optional
        Analog anti-aliasing cut-off [Hz] (on the car's side, not in the filter's model).
    check_stable : bool
        Raise :class:`~suspctl.errors.SampleTimeError` for an unstable loop.

    Returns
    -------
    SampledDesign
        ``method`` is ``"dlqe"``; ``controller`` reads the sensors.
    """
    from .estimator import estimator_model

    start = time.perf_counter()
    if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
        raise SampleTimeError(f"dt = {dt!r}: must be finite and > 0 [s]")
    if delay not in (0, 1) or isinstance(delay, bool):
        raise SampleTimeError(f"delay = {delay!r}: the discrete estimator takes 0 or 1 sample")
    m = estimator_model(design, sensors, noise, road_model)
    A, Bw, Bu, Cm, Dmu, Cs, Dsu = (m[k] for k in ("A", "Bw", "Bu", "Cm", "Dmu", "Cs", "Dsu"))
    n, na, p = A.shape[0], Bu.shape[1], Cm.shape[0]
    Ad, Bud, _ = discretise(A, Bu, dt, "zoh")
    Qd = _process_covariance(A, Bw, m["W"], dt)
    Rd = m["V"] / dt
    try:
        _L, P, _E = control.dlqe(Ad, np.eye(n), Cm, Qd, Rd)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as err:
        raise SampleTimeError(f"no discrete Kalman filter at dt = {dt:g} s ({err})") from err
    P = np.asarray(P)
    Mk = P @ Cm.T @ np.linalg.inv(Cm @ P @ Cm.T + Rd)  # current-estimate gain
    ctrl = m["controller"]
    kd = _discrete_controller(ctrl, dt, 0, "zoh", "ideal")
    Ak, Bk, Ck, Dk = (np.asarray(x, dtype=float) for x in (kd.A, kd.B, kd.C, kd.D))
    q = Ak.shape[0]
    # state z = [xp (a priori estimate), xk (ideal controller), h (force held until t_k),
    #            r (force computed at t_k-1; delay 1 only)]
    nz = n + q + na + (na if delay else 0)
    iz = {"xp": slice(0, n), "xk": slice(n, n + q), "h": slice(n + q, n + q + na)}
    if delay:
        iz["r"] = slice(n + q + na, nz)
    # innovation e = y - Cm xp - Dmu h;  xf = xp + Mk e
    Xf_z = np.zeros((n, nz))
    Xf_z[:, iz["xp"]] = np.eye(n) - Mk @ Cm
    Xf_z[:, iz["h"]] = -Mk @ Dmu
    Xf_y = Mk
    # estimated sensors ys = Cs xf + Dsu h; v = Ck xk + Dk ys
    Ys_z = Cs @ Xf_z
    Ys_z[:, iz["h"]] += Dsu
    Ys_y = Cs @ Xf_y
    V_z = Dk @ Ys_z
    V_z[:, iz["xk"]] += Ck
    V_y = Dk @ Ys_y
    # applied force from t_k: v (delay 0) or r (delay 1)
    if delay:
        U_z = np.zeros((na, nz))
        U_z[:, iz["r"]] = np.eye(na)
        U_y = np.zeros((na, p))
    else:
        U_z, U_y = V_z, V_y
    Az = np.zeros((nz, nz))
    Bz = np.zeros((nz, p))
    Az[iz["xp"]] = Ad @ Xf_z + Bud @ U_z
    Bz[iz["xp"]] = Ad @ Xf_y + Bud @ U_y
    Az[iz["xk"]] = Bk @ Ys_z
    Az[iz["xk"], iz["xk"]] += Ak
    Bz[iz["xk"]] = Bk @ Ys_y
    Az[iz["h"]] = U_z
    Bz[iz["h"]] = U_y
    if delay:
        Az[iz["r"]] = V_z
        Bz[iz["r"]] = V_y
    name = f"{design.name}_dlqe_dt{dt * 1e6:.0f}us_d{delay}"
    states = ([f"est_{s}" for s in m["states"]] + [f"ideal_{s}" for s in kd.state_labels]
              + [f"held_{a}" for a in ctrl.output_labels]
              + ([f"delay1_{a}" for a in ctrl.output_labels] if delay else []))
    ctrl_d = control.ss(Az, Bz, U_z, U_y, dt, inputs=m["names"],
                        outputs=list(ctrl.output_labels), states=states, name=name)
    plant = design.plant
    loop = _closed(plant, ctrl_d, dt, anti_alias_hz, f"{name}_closed")
    result = SampledDesign(design, float(dt), int(delay), anti_alias_hz, "dlqe", ctrl_d, loop,
                           {"wall_s": time.perf_counter() - start})
    if check_stable and not result.is_stable():
        raise SampleTimeError(f"{name}: the sampled loop with the discrete estimator is "
                              f"unstable at dt = {dt:g} s; sample faster")
    return result


__all__ += ["sampled_estimated_design"]
