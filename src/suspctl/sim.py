"""Exact time simulation of linear plants, one at a time or whole batches at once.

Discretisation is exact for an input that is linear between samples (first-order
hold, ``method="foh"``, the default and what :func:`control.forced_response` does):
with ``dt`` the sample time,

    [x(k+1)]         [A dt  B dt  0] [   x(k)      ]
    [u(k+1)]  =  exp [ 0     0    I] [   u(k)      ]
    [  Δu  ]         [ 0     0    0] [u(k+1) - u(k)]

gives ``x(k+1) = Ad x(k) + Bd0 u(k) + Bd1 u(k+1)``.  ``method="zoh"`` holds the input
constant over each step instead (``x(k+1) = Ad x(k) + Bd u(k)``), as a sampled
controller would.

:func:`simulate_batch` discretises N plants with one stacked matrix exponential and
runs the recursion for all of them together.  The recursion is done in the modal
coordinates of ``Ad`` (diagonal, so each step is one element-wise multiply-add over
all designs and states); where an eigenvector basis is ill-conditioned it falls back
to dense batched products.  Either way the result agrees with
``control.forced_response`` to rounding (tested to 1e-9 relative).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from .errors import unknown
from .plants.batch import PlantBatch, as_batch
from .roads import Profile, road_inputs

__all__ = [
    "discretise",
    "simulate",
    "simulate_batch",
    "Response",
    "BatchResponse",
    "time_vector",
]

_MODAL_COND_LIMIT = 1e8
_BLOCK_BYTES = 16 * 2**20


def time_vector(duration: float, dt: float, start: float = 0.0) -> np.ndarray:
    """Evenly spaced times ``start, start + dt, ..., start + duration`` [s]."""
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: must be finite and > 0 [s]")
    if not (np.isfinite(dt) and 0 < dt <= duration):
        raise ValueError(f"dt = {dt!r}: must be finite, > 0 and <= duration [s]")
    n = int(round(duration / dt))
    return start + dt * np.arange(n + 1)


def _check_time(t) -> tuple[np.ndarray, float]:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"t must be a 1-D array of at least 2 times, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t contains NaN or infinite times")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if dt <= 0 or not np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12 * abs(t).max()):
        raise ValueError("t must be strictly increasing and evenly spaced "
                         "(use suspctl.sim.time_vector)")
    return t, float(dt)


def discretise(A, B, dt: float, method: str = "foh"):
    """Exact discretisation of (batched) ``x' = A x + B u``.

    Parameters
    ----------
    A : ndarray, shape (..., n, n)
    B : ndarray, shape (..., n, m)
    dt : float
        Sample time [s].
    method : {"foh", "zoh"}
        Input linear between samples (first-order hold) or held constant.

    Returns
    -------
    Ad, Bd0, Bd1 : ndarray
        ``x(k+1) = Ad x(k) + Bd0 u(k) + Bd1 u(k+1)`` (``Bd1 = 0`` for ZOH).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = A.shape[-1], B.shape[-1]
    lead = A.shape[:-2]
    if method == "foh":
        M = np.zeros(lead + (n + 2 * m, n + 2 * m))
        M[..., :n, :n] = A * dt
        M[..., :n, n:n + m] = B * dt
        M[..., n:n + m, n + m:] = np.eye(m)
        E = scipy.linalg.expm(M)
        Ad = E[..., :n, :n]
        Bd1 = E[..., :n, n + m:]
        Bd0 = E[..., :n, n:n + m] - Bd1
        return Ad, Bd0, Bd1
    if method == "zoh":
        M = np.zeros(lead + (n + m, n + m))
        M[..., :n, :n] = A * dt
        M[..., :n, n:] = B * dt
        E = scipy.linalg.expm(M)
        return E[..., :n, :n], E[..., :n, n:], np.zeros(lead + (n, m))
    raise ValueError(f"method = {method!r}: must be 'foh' (first-order hold, as "
                     "control.forced_response) or 'zoh' (zero-order hold)")


def _pairs(pattern: np.ndarray) -> np.ndarray:
    """Indices of one eigenvalue per conjugate pair (LAPACK lists a pair
    consecutively) and of every real eigenvalue."""
    keep, k = [], 0
    while k < pattern.size:
        keep.append(k)
        k += 1 if pattern[k] else 2
    return np.array(keep, dtype=int)


def _propagate(Ad, Bd0, Bd1, C, D, u, x0) -> tuple[np.ndarray, np.ndarray]:
    """Outputs (N, p, T) and final states (N, n) of ``x+ = Ad x + Bd0 u + Bd1 u+``,
    ``y = C x + D u``.

    Designs are grouped by the real/complex pattern of their eigenvalues; in each group
    the recursion runs on one modal coordinate per conjugate pair (the other is its
    conjugate), one element-wise multiply-add per time step for the whole group.  The
    outputs of a block of steps are then one batched real matrix product
    ``[2 Re(CV), -2 Im(CV), D] @ [Re z; Im z; u]``.  Groups whose eigenvector basis is
    ill-conditioned use dense batched products instead.
    """
    N, n = Ad.shape[:2]
    shared = u.ndim == 2
    if shared:  # inputs that stay zero contribute nothing: drop them (exact)
        active = np.flatnonzero(np.any(u != 0, axis=1))
        if active.size < u.shape[0]:
            u, Bd0, Bd1, D = u[active], Bd0[..., active], Bd1[..., active], D[..., active]
    p, m, T = C.shape[1], u.shape[-2], u.shape[-1]
    # time-major storage: each block is written to one contiguous stretch of fresh
    # memory (first-touch page faults in sequence); returned as an (N, p, T) view
    Y_tm = np.empty((T, N, p))
    Y = np.moveaxis(Y_tm, 0, -1)
    x_final = np.empty((N, n))
    lam, V = np.linalg.eig(Ad)
    cond = np.linalg.cond(V)
    well = np.isfinite(cond) & (cond < _MODAL_COND_LIMIT)
    groups: dict[bytes, list[int]] = {}
    for i in range(N):
        key = (lam[i].imag == 0).tobytes() if well[i] else b"dense"
        groups.setdefault(key, []).append(i)
    for key, members in groups.items():
        idx = np.array(members)
        sel = slice(None) if idx.size == N else idx
        ug = u if shared else u[sel]
        if key == b"dense":
            Y[sel], x_final[sel] = _propagate_dense(Ad[sel], Bd0[sel], Bd1[sel], C[sel],
                                                     D[sel], ug, x0[sel])
            continue
        keep = _pairs(lam[idx[0]].imag == 0)
        weight = np.where(lam[idx[0], keep].imag == 0, 1.0, 2.0)
        Vg = V[sel]
        Vi = np.linalg.inv(Vg)[:, keep]
        l = lam[sel][:, keep]
        G0, G1 = Vi @ Bd0[sel], Vi @ Bd1[sel]  # (Ng, r, m)
        CV = (C[sel] @ Vg[:, :, keep]) * weight  # (Ng, p, r)
        # output map on the interleaved real view [Re z0, Im z0, Re z1, ...] of z:
        # Re(c z) = Re(c) Re(z) - Im(c) Im(z)
        Ng, r = idx.size, keep.size
        W = np.empty((Ng, 2 * r, p))
        W[:, 0::2, :] = CV.real.transpose(0, 2, 1)
        W[:, 1::2, :] = -CV.imag.transpose(0, 2, 1)
        DT = np.ascontiguousarray(np.swapaxes(D[sel], -1, -2))  # (Ng, m, p)
        z = (Vi @ x0[sel][..., None])[..., 0].astype(complex)
        L = int(max(16, min(T, _BLOCK_BYTES // max(1, Ng * (2 * r + p) * 8))))
        # every per-block buffer is allocated once: repeated large temporaries would
        # be returned to the OS and page-faulted back in on every block
        Zt = np.empty((L, Ng, r), dtype=complex)
        g_buf = np.empty((L, Ng, r), dtype=complex)
        Yb = np.empty((Ng, L, p))
        if shared:  # input projection of a block as one GEMM: [u(k-1), u(k)] @ [G0; G1]
            G01 = np.concatenate([G0.reshape(Ng * r, m).T, G1.reshape(Ng * r, m).T])
            U2 = np.empty((L, 2 * m), dtype=complex)
        for s in range(0, T, L):
            e = min(T, s + L)
            nb = e - s
            j0 = 0
            if s == 0:
                Zt[0] = z
                j0 = 1
            n_new = nb - j0
            if n_new:
                g = g_buf[:n_new]
                if shared:
                    U2[:n_new, :m] = ug[:, s + j0 - 1:e - 1].T
                    U2[:n_new, m:] = ug[:, s + j0:e].T
                    np.matmul(U2[:n_new], G01, out=g.reshape(n_new, Ng * r))
                else:
                    g[:] = np.moveaxis(G0 @ ug[..., s + j0 - 1:e - 1] + G1 @ ug[..., s + j0:e],
                                       -1, 0)
                for j in range(n_new):
                    np.multiply(l, z, out=z)
                    z += g[j]
                    Zt[j0 + j] = z
            Zv = Zt[:nb].view(float)  # (nb, Ng, 2r), no copy
            np.matmul(Zv.transpose(1, 0, 2), W, out=Yb[:, :nb])
            if m:
                if shared:
                    Yb[:, :nb] += ug[:, s:e].T @ DT
                else:
                    Yb[:, :nb] += np.swapaxes(ug[..., s:e], -1, -2) @ DT
            if idx.size == N:
                Y_tm[s:e] = Yb[:, :nb].transpose(1, 0, 2)
            else:
                Y_tm[s:e, idx] = Yb[:, :nb].transpose(1, 0, 2)
        # final state x = V z (conjugate pairs: x = 2 Re(v z) summed over kept modes)
        x_final[sel] = ((Vg[:, :, keep] * weight) @ z[..., None])[..., 0].real
    return Y, x_final


def _propagate_dense(Ad, Bd0, Bd1, C, D, u, x0):
    """Dense batched recursion (used where the eigenvector basis is ill-conditioned)."""
    N, n = Ad.shape[:2]
    T = u.shape[-1]
    X = np.empty((N, n, T))
    x = x0.copy()
    X[:, :, 0] = x
    g_all = Bd0 @ u[..., :-1] + Bd1 @ u[..., 1:]  # (N, n, T-1)
    for k in range(1, T):
        x = (Ad @ x[..., None])[..., 0] + g_all[..., k - 1]
        X[:, :, k] = x
    return C @ X + D @ u, x


@dataclass(frozen=True)
class Response:
    """Time response of one system: every output (and input) by name.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Times [s].
    outputs : ndarray, shape (p, T)
    output_names : tuple of str
    inputs : ndarray, shape (m, T)
    input_names : tuple of str
    name : str
    final_state : ndarray
    """

    t: np.ndarray
    outputs: np.ndarray
    output_names: tuple
    inputs: np.ndarray
    input_names: tuple
    name: str = ""
    final_state: np.ndarray | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.output_names:
            return self.outputs[self.output_names.index(name)]
        if name in self.input_names:
            return self.inputs[self.input_names.index(name)]
        raise unknown("signal", name, self.output_names + self.input_names)

    def __contains__(self, name: str) -> bool:
        return name in self.output_names or name in self.input_names

    def __repr__(self) -> str:
        from .display import response_repr

        return response_repr(self)

    def _repr_html_(self) -> str:
        from .display import response_html

        return response_html(self)

    def plot(self, *outputs: str, ax=None, **kwargs):
        """Time histories of the named outputs (default: every output), one axis
        each (:func:`suspctl.plotting.plot_responses`); returns the Figure."""
        from .plotting import plot_response

        names = list(outputs) or list(self.output_names)
        return plot_response(self, names, ax=ax, **kwargs)

    def to_dataframe(self, inputs: bool = False):
        """Every output (and input if ``inputs``) as a column, indexed by ``t`` [s]
        (pandas is an optional extra)."""
        from .display import require_pandas

        pd = require_pandas()
        data = {n: self.outputs[k] for k, n in enumerate(self.output_names)}
        if inputs:
            data.update({n: self.inputs[k] for k, n in enumerate(self.input_names)})
        return pd.DataFrame(data, index=pd.Index(self.t, name="t"))

    def window(self, t0: float | None = None, t1: float | None = None) -> "Response":
        """The part of the response with ``t0 <= t <= t1``."""
        keep = np.ones(self.t.shape, bool)
        if t0 is not None:
            keep &= self.t >= t0 - 1e-12
        if t1 is not None:
            keep &= self.t <= t1 + 1e-12
        return Response(self.t[keep], self.outputs[:, keep], self.output_names,
                        self.inputs[:, keep], self.input_names, self.name, None)


@dataclass(frozen=True)
class BatchResponse:
    """Time responses of N systems: ``outputs`` has shape (N, p, T).

    ``np.asarray(response)`` is ``outputs``; ``response["heave_acc"]`` is (N, T).
    """

    t: np.ndarray
    outputs: np.ndarray
    output_names: tuple
    final_state: np.ndarray | None = None

    def __array__(self, dtype=None, copy=None):
        return self.outputs if dtype is None else self.outputs.astype(dtype)

    def __len__(self) -> int:
        return self.outputs.shape[0]

    @property
    def shape(self) -> tuple:
        return self.outputs.shape

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.outputs[:, self.output_names.index(name)]
        except ValueError:
            raise unknown("output", name, self.output_names) from None


def simulate_batch(plants, t, u, x0=None, method: str = "foh",
                   outputs: list[str] | None = None) -> BatchResponse:
    """Simulate N plants of identical structure in one vectorised pass.

    Parameters
    ----------
    plants : PlantBatch or list of control.StateSpace
        Same inputs, outputs and number of states.
    t : array_like, shape (T,)
        Evenly spaced times [s].
    u : array_like, shape (m, T) or (N, m, T)
        Inputs in the plants' input order, shared by all or one set per plant.
    x0 : array_like, shape (n,) or (N, n), optional
        Initial states (default zero).
    method : {"foh", "zoh"}
        Input interpolation between samples (``"foh"`` as ``forced_response``).
    outputs : list of str, optional
        Compute only these outputs (saves memory on large batches).

    Returns
    -------
    BatchResponse
        ``outputs`` of shape (N, p, T).
    """
    batch = as_batch(plants)
    t, dt = _check_time(t)
    N, n = len(batch), batch.nstates
    m = len(batch.inputs)
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[None, :]
    if u.shape not in ((m, t.size), (N, m, t.size)):
        raise ValueError(
            f"u must have shape ({m}, {t.size}) or ({N}, {m}, {t.size}) for inputs "
            f"{list(batch.inputs)}, got {u.shape}"
        )
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or infinite values")
    if x0 is None:
        x0 = np.zeros((N, n))
    else:
        x0 = np.broadcast_to(np.asarray(x0, dtype=float), (N, n)).copy()
    C, D, names = batch.C, batch.D, batch.outputs
    if outputs is not None:
        idx = [batch.output_index(o) for o in outputs]
        C, D, names = C[:, idx], D[:, idx], tuple(outputs)
    Ad, Bd0, Bd1 = discretise(batch.A, batch.B, dt, method)
    Y, xf = _propagate(Ad, Bd0, Bd1, np.asarray(C), np.asarray(D), u, x0)
    return BatchResponse(t, Y, tuple(names), xf)


def _input_array(system, road_or_inputs, t, road_kwargs) -> np.ndarray:
    names = list(system.input_labels)
    u = np.zeros((len(names), t.size))
    if isinstance(road_or_inputs, Profile):
        road_or_inputs = road_inputs(system, t, road_or_inputs, **road_kwargs)
    elif road_kwargs:
        raise TypeError(f"road options {sorted(road_kwargs)} need a road Profile")
    if isinstance(road_or_inputs, dict):
        for k, v in road_or_inputs.items():
            if k not in names:
                raise unknown("input", k, names)
            u[names.index(k)] = np.broadcast_to(np.asarray(v, dtype=float), t.shape)
        return u
    arr = np.asarray(road_or_inputs, dtype=float)
    if arr.ndim == 1 and len(names) == 1:
        arr = arr[None]
    if arr.shape != u.shape:
        raise ValueError(f"inputs must have shape {u.shape} for {names}, got {arr.shape}")
    return arr


def _has_jumps(profile: Profile, road_kwargs: dict) -> bool:
    right = road_kwargs.get("right", "same")
    return not profile.smooth or (isinstance(right, Profile) and not right.smooth)


def simulate(plant, road_or_inputs, t, *, x0=None, method: str = "foh",
             **road_kwargs) -> Response:
    """Simulate one system on a road profile or on given inputs.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time, with named inputs (a plant or a closed loop).
    road_or_inputs : Profile, dict or array_like
        A road :class:`~suspctl.roads.Profile` (mapped onto every road input by
        :func:`suspctl.roads.road_inputs` with ``road_kwargs``: ``speed``,
        ``wheelbase``, ``right``, ``delay``), a dict ``{input_name: samples}``
        (missing inputs are zero), or an array of shape (m, T).  A road with jumps
        (a :class:`~suspctl.roads.Step`, pulses, a square wave) on a velocity-form
        system (``road_vel`` inputs) is simulated on its exact displacement form
        (:func:`suspctl.closedloop.displacement_form`).
    t : array_like
        Evenly spaced times [s].
    x0 : array_like, optional
        Initial state (default zero: static equilibrium).
    method : {"foh", "zoh"}

    Returns
    -------
    Response
    """
    if not isinstance(plant, control.StateSpace):
        raise TypeError(f"plant must be a control.StateSpace, got {type(plant).__name__}")
    t, _ = _check_time(t)
    if isinstance(road_or_inputs, Profile) and _has_jumps(road_or_inputs, road_kwargs) and any(
            n.startswith("road_vel") for n in plant.input_labels):
        from .closedloop import displacement_form

        plant = displacement_form(plant)  # exact: a step needs no velocity impulse
    u = _input_array(plant, road_or_inputs, t, road_kwargs)
    res = simulate_batch([plant], t, u, x0=None if x0 is None else np.asarray(x0)[None],
                         method=method)
    return Response(t, res.outputs[0], res.output_names, u, tuple(plant.input_labels),
                    plant.name, res.final_state[0])
