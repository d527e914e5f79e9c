"""The time grid, the exact discretisation of linear plants, and their recursions.

The recursions that advance them are modal, or dense where the eigenvectors are
ill-conditioned.

Moved verbatim from the former ``sim.py`` (issue 25); :mod:`suspctl.sim` re-exports
the public names.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .. import _kernels

__all__ = ["check_time", "discretise", "recursion_groups", "time_vector"]

# largest eigenvector condition number (1-norm, from the inverse the modal route needs
# anyway) the modal recursion accepts: its error grows with cond(V) (near critical
# damping 2e-7 at 2e6); from this on the dense recursion runs
_MODAL_COND_LIMIT = 1e4

def time_vector(duration: float, dt: float, start: float = 0.0) -> np.ndarray:
    """Evenly spaced times ``start, start + dt, ..., start + duration`` [s].

    Parameters
    ----------
    duration : float
        Length of the time span [s], > 0.
    dt : float
        Sample time [s], 0 < dt <= duration.
    start : float
        First time [s].
    """
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: must be finite and > 0 [s]")
    if not (np.isfinite(dt) and 0 < dt <= duration):
        raise ValueError(f"dt = {dt!r}: must be finite, > 0 and <= duration [s]")
    n = round(duration / dt)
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


class _ModalGroup:
    """Designs that share one real/complex eigenvalue pattern, in modal coordinates.

    ``W`` (Ng, p, 2r + m) maps a regressor row ``[Re z0, Im z0, ..., u]`` to the
    outputs: conjugate pairs count twice (``x = Σ 2 Re(v z)``), and ``Re(c z) =
    Re(c) Re(z) - Im(c) Im(z)``; the last m columns are D.
    """

    dense = False

    def __init__(self, lam, V, Vi, Bd0, Bd1, C, D, x0):
        keep = _pairs(lam[0].imag == 0)
        weight = np.where(lam[0, keep].imag == 0, 1.0, 2.0)
        Vi = Vi[:, keep]
        self.lam = np.ascontiguousarray(lam[:, keep])
        self.G0 = np.ascontiguousarray(Vi @ Bd0)
        self.G1 = np.ascontiguousarray(Vi @ Bd1)
        Ng, r, m = self.G0.shape
        self.G01T = None  # built by the numpy kernel on first use
        self.Vw = V[:, :, keep] * weight
        p = C.shape[1]
        self.W = np.empty((Ng, p, 2 * r + m))
        self.W[:, :, 0:2 * r:2] = C @ self.Vw.real  # two real products: cheaper than one complex
        self.W[:, :, 1:2 * r:2] = -(C @ self.Vw.imag)
        self.W[:, :, 2 * r:] = D
        self.state = np.ascontiguousarray((Vi @ x0[..., None])[..., 0].astype(complex))

    def advance(self, engine, u, u_prev, has_prev, Z, L, nb):
        """Advance one tile; returns the regressors as a (Ng, 2r + m, nb) operand."""
        Ng, K = self.W.shape[0], self.W.shape[2]
        if engine == "numba":  # design-major: each design's block is contiguous
            Zt = Z[:Ng * K * L].reshape(Ng, K, L)
            _kernels.modal_numba(self.lam, self.G0, self.G1, u, u_prev, has_prev,
                                 self.state, Zt, nb)
            return Zt[:, :, :nb]
        if self.G01T is None:
            r, m = self.G0.shape[1:]
            self.G01T = np.concatenate([self.G0.reshape(Ng * r, m).T,
                                        self.G1.reshape(Ng * r, m).T])
        Zt = Z[:L * Ng * K].reshape(L, Ng, K)
        _kernels.modal_numpy(self.lam, self.G0, self.G1, self.G01T, u, u_prev, has_prev,
                             self.state, Zt, nb)
        return Zt[:nb].transpose(1, 2, 0)

    def final_state(self):
        return (self.Vw @ self.state[..., None])[..., 0].real


class _DenseGroup:
    """Designs whose eigenvector basis is ill-conditioned: dense recursion, ``W = [C D]``."""

    dense = True

    def __init__(self, Ad, Bd0, Bd1, C, D, x0):
        self.Ad, self.Bd0, self.Bd1 = Ad, Bd0, Bd1
        self.W = np.concatenate([C, D], axis=2)
        self.state = x0.copy()

    def advance(self, engine, u, u_prev, has_prev, Z, L, nb):
        """Advance one tile; returns the regressors as a (Ng, n + m, nb) operand."""
        Ng, K = self.W.shape[0], self.W.shape[2]
        Zt = Z[:L * Ng * K].reshape(L, Ng, K)
        _kernels.dense_numpy(self.Ad, self.Bd0, self.Bd1, u, u_prev, has_prev, self.state,
                             Zt, nb)
        return Zt[:nb].transpose(1, 2, 0)

    def final_state(self):
        return self.state


def recursion_groups(A, dt, Ad, Bd0, Bd1, C, D, x0):
    """Split N discretised designs into groups that share one recursion.

    The modal basis comes from the continuous ``A`` (same eigenvectors as ``Ad =
    exp(A dt)``, eigenvalues ``exp(lam dt)``; 20 % cheaper than decomposing ``Ad``).
    A design whose eigenvector matrix has a 1-norm condition number of 1e4 or more
    goes to the dense recursion.

    Parameters
    ----------
    A : ndarray, shape (N, n, n)
        Continuous-time state matrices [1/s].
    dt : float
        Sample step [s].
    Ad, Bd0, Bd1 : ndarray
        The exact first-order-hold discretisation (:func:`discretise`).
    C, D : ndarray, shape (N, p, n) and (N, p, m)
        Output matrices.
    x0 : ndarray, shape (N, n)
        Initial states.

    Returns
    -------
    list of (slice or ndarray, object)
        ``[(positions, group), ...]``: the designs of each group (a slice when the
        group is all of them) and the recursion that advances them.
    """
    N = Ad.shape[0]
    lam, V = np.linalg.eig(A)
    lam = np.exp(lam * dt)  # a real eigenvalue stays exactly real, a pair stays conjugate
    try:  # the inverse is needed anyway; with it the 1-norm condition costs nothing
        Vi = np.linalg.inv(V)
        cond = np.abs(V).sum(axis=1).max(axis=-1) * np.abs(Vi).sum(axis=1).max(axis=-1)
    except np.linalg.LinAlgError:  # an exactly singular basis somewhere: one by one
        cond = np.linalg.cond(V, 1)
        Vi = np.empty_like(V)
        for i in np.flatnonzero(np.isfinite(cond) & (cond < _MODAL_COND_LIMIT)):
            Vi[i] = np.linalg.inv(V[i])
    well = np.isfinite(cond) & (cond < _MODAL_COND_LIMIT)
    members: dict[bytes, list[int]] = {}
    for i in range(N):
        key = (lam[i].imag == 0).tobytes() if well[i] else b"dense"
        members.setdefault(key, []).append(i)
    out = []
    for key, idx in members.items():
        sel = slice(0, N) if len(idx) == N else np.array(idx)
        if key == b"dense":
            grp = _DenseGroup(Ad[sel], Bd0[sel], Bd1[sel], C[sel], D[sel], x0[sel])
        else:
            grp = _ModalGroup(lam[sel], V[sel], Vi[sel], Bd0[sel], Bd1[sel], C[sel], D[sel], x0[sel])
        out.append((sel, grp))
    return out


# Public forms of the time and input checks, for modules that integrate a system of
# their own (the semi-active skyhook); added for issue 11 (no private cross-module
# imports).
def check_time(t) -> tuple[np.ndarray, float]:
    """A validated time vector and its step.

    Parameters
    ----------
    t : array_like
        Times [s]: 1-D, at least 2, finite, strictly increasing, evenly spaced.

    Returns
    -------
    t : ndarray
        The times as floats [s].
    dt : float
        The step [s].

    Raises
    ------
    ValueError
        ``t`` breaks one of the rules above (use :func:`time_vector`).
    """
    return _check_time(t)


