"""A sampled controller with its discrete Kalman filter, for state-feedback designs.

A state-feedback design is made implementable at a sample time, the estimator designed
at that rate."""

from __future__ import annotations

import time

import control
import numpy as np

from ..errors import SampleTimeError
from ..sim import discretise
from .sampled import SampledDesign, _closed, _discrete_controller

__all__ = ["sampled_estimated_design"]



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
