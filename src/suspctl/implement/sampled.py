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
samples.  :mod:`suspctl.implement.rates` finds the slowest rate at which every figure
stays within a tolerance (5 %) of the continuous design's and
(:func:`~suspctl.implement.rates.stability_limit`) the sample time at which the loop
goes unstable, and
:mod:`suspctl.implement.sampled_estimated` adds a discrete Kalman filter.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field

import control
import numpy as np

from ..closedloop import with_state_outputs
from ..errors import SampleTimeError, UnknownNameError, UnstableSystemError
from ..model import CarModel
from ..signals import base_of, is_road_input
from ..sim import Response, discretise, input_array, time_vector
from .sensors import SENSOR_KINDS, with_sensor_outputs
from .structure import silent_integrators, unstable_modes

__all__ = ["SampledDesign", "sampled_design", "simulate_discrete", "road_table",
           "sensor_plant", "with_output_delay", "METRICS"]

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
    return with_output_delay(control.ss(A, B, C, D, dt, inputs=list(ctrl.input_labels),
                                        outputs=list(ctrl.output_labels), states=states,
                                        name=name), delay)


def with_output_delay(ctrl_d: control.StateSpace, delay: int) -> control.StateSpace:
    """A discrete controller whose outputs act ``delay`` samples after they are computed.

    Parameters
    ----------
    ctrl_d : control.StateSpace
        Discrete controller (sample time ``dt`` > 0).
    delay : int
        Computation delay [samples], >= 0.

    Returns
    -------
    control.StateSpace
        The same inputs and outputs, with ``delay`` shift registers of the outputs added
        as states ``delay<j>_<output>``.

    Raises
    ------
    SampleTimeError
        A continuous controller, or a delay that is no whole number of samples >= 0.
    """
    if not ctrl_d.isdtime(strict=True):
        raise SampleTimeError(f"controller {ctrl_d.name!r} is continuous: a computation delay "
                              "needs a discrete controller (dt > 0)")
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
        raise SampleTimeError(f"delay = {delay!r}: must be a whole number of samples >= 0")
    A, B, C, D = (np.asarray(x, dtype=float) for x in (ctrl_d.A, ctrl_d.B, ctrl_d.C, ctrl_d.D))
    if ctrl_d.nstates == 0:
        A, B, C = np.zeros((0, 0)), np.zeros((0, ctrl_d.ninputs)), np.zeros((ctrl_d.noutputs, 0))
    states = list(ctrl_d.state_labels)
    m = ctrl_d.noutputs
    # a controller with a delay already (a SampledDesign's) continues its stage numbers
    stages = [int(mt.group(1)) for st in states if (mt := re.match(r"delay(\d+)_", st))]
    first = max(stages, default=0)
    for j in range(first, first + delay):
        # shift register: q_j(k+1) = (output of the stage before)(k); the force is the last
        n = A.shape[0]
        A2 = np.zeros((n + m, n + m))
        A2[:n, :n] = A
        A2[n:, :n] = C
        B2 = np.vstack([B, D])
        C2 = np.zeros((m, n + m))
        C2[:, n:] = np.eye(m)
        A, B, C, D = A2, B2, C2, np.zeros_like(D)
        states += [f"delay{j + 1}_{a}" for a in ctrl_d.output_labels]
    return control.ss(A, B, C, D, ctrl_d.dt, inputs=list(ctrl_d.input_labels),
                      outputs=list(ctrl_d.output_labels), states=states, name=ctrl_d.name)


def anti_aliased_sensor_plant(plant, ctrl_d, anti_alias_hz) -> control.StateSpace:
    """The car from the forces to the sensors a discrete controller reads, through the
    analog first-order anti-aliasing filters on every sensor (none: ``None``); the
    roads left out.

    Parameters
    ----------
    plant : control.StateSpace
        The continuous car.
    ctrl_d : control.StateSpace
        The controller (its inputs the sensors, its outputs the forces).
    anti_alias_hz : float or None
        The filters' cut-off [Hz].

    Returns
    -------
    control.StateSpace
        Continuous: inputs the forces, outputs the (filtered) sensors.
    """
    sp, A, _B_r, B_u, _C, _D_r, _D_u, Cs, _Dsr, Dsu, _roads, aa = _pieces(
        plant, ctrl_d, anti_alias_hz)
    return control.ss(A, B_u, Cs, Dsu, inputs=list(ctrl_d.output_labels),
                      outputs=list(ctrl_d.input_labels),
                      states=list(sp.state_labels) + aa, name=f"{sp.name}_sensed")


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

    @property
    def plant(self) -> control.StateSpace:
        """The continuous car (the design's)."""
        return self.design.plant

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
