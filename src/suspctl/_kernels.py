"""Inner recursions of :mod:`suspctl.sim`, in pure numpy and (when installed) numba.

Both advance N discretised systems over one tile of ``nb`` samples and write the
tile's regressors ``Z[k, i, :] = [states of design i at sample k, inputs at sample
k]`` into a time-major buffer; the caller turns a whole tile into outputs with one
batched matrix product ``y = [C D] Z`` (the output products dominate, and BLAS does
them far better than any per-step code).

Modal form (eigenvalues ``lam`` of ``Ad``, one coordinate per conjugate pair)::

    z(k) = lam * z(k-1) + G0 u(k-1) + G1 u(k)

and the regressor row holds ``[Re z0, Im z0, Re z1, ..., u]``.  ``state`` holds the
state at the last computed sample: with ``has_prev`` the tile's first sample is one
step on from it (``u_prev`` is the input at that last sample); without, the tile's
first sample *is* ``state`` (the very first tile).  On return ``state`` holds the
state at the tile's last sample.  The numba kernel and the numpy loop do the same
arithmetic up to the order of the sums (tested equal to 1e-12).
"""

from __future__ import annotations

import numpy as np

try:  # optional compiled kernel: same recursion, no per-step interpreter overhead
    import numba
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None

__all__ = ["HAVE_NUMBA", "dense_numpy", "modal_numba", "modal_numpy"]

HAVE_NUMBA = numba is not None


def _previous_inputs(u, u_prev, has_prev, j0, nb):
    """``u(k-1)`` for the samples ``j0 .. nb-1`` of the tile, shape (Nu, m, nb - j0)."""
    if has_prev:
        return np.concatenate([u_prev[:, :, None], u[:, :, :nb - 1]], axis=2)
    return u[:, :, j0 - 1:nb - 1]


def modal_numpy(lam, G0, G1, G01T, u, u_prev, has_prev, state, Z, nb):
    """Modal recursion over one tile with numpy (one vector operation per sample).

    Parameters
    ----------
    lam : complex ndarray, shape (Nc, r)
    G0, G1 : complex ndarray, shape (Nc, r, m)
    G01T : complex ndarray, shape (2 m, Nc r) or None
        ``[G0; G1]`` arranged for one GEMM when the inputs are shared (``Nu == 1``).
    u : float ndarray, shape (Nu, m, nb)
        Inputs of the tile, shared by all designs (``Nu == 1``) or one set each.
    u_prev : float ndarray, shape (Nu, m)
    has_prev : bool
    state : complex ndarray, shape (Nc, r), updated in place
    Z : float ndarray, shape (L, Nc, 2 r + m) with ``L >= nb``, written in ``[:nb]``
    nb : int
    """
    Nc, r = lam.shape
    m = u.shape[1]
    Zc = Z[:nb, :, :2 * r].view(complex)  # (nb, Nc, r), a view
    if m:
        Z[:nb, :, 2 * r:] = u.transpose(2, 0, 1)
    j0 = 0 if has_prev else 1
    if not has_prev:
        Zc[0] = state
    n_new = nb - j0
    if n_new <= 0:
        return
    g = None
    if m:
        u_now = u[:, :, j0:nb]
        u_before = _previous_inputs(u, u_prev, has_prev, j0, nb)
        if u.shape[0] == 1:  # shared inputs: the forcing of the whole tile is one GEMM
            if G01T is None:
                G01T = np.concatenate([G0.reshape(Nc * r, m).T, G1.reshape(Nc * r, m).T])
            U2 = np.concatenate([u_before[0], u_now[0]]).T  # (n_new, 2m)
            g = (U2 @ G01T).reshape(n_new, Nc, r)
        else:
            g = np.moveaxis(G0 @ u_before + G1 @ u_now, -1, 0)
    prev = state if has_prev else Zc[0]
    for j in range(n_new):
        cur = Zc[j0 + j]
        np.multiply(lam, prev, out=cur)
        if g is not None:
            cur += g[j]
        prev = cur
    state[:] = Zc[nb - 1]


def dense_numpy(Ad, Bd0, Bd1, u, u_prev, has_prev, state, Z, nb):
    """Dense recursion ``x(k) = Ad x(k-1) + Bd0 u(k-1) + Bd1 u(k)`` over one tile
    (the fallback for ill-conditioned eigenvector bases).  Regressor rows are
    ``[x, u]``; shapes as :func:`modal_numpy` with ``state`` real (Nc, n)."""
    n = Ad.shape[-1]
    m = u.shape[1]
    X = Z[:nb, :, :n]
    if m:
        Z[:nb, :, n:] = u.transpose(2, 0, 1)
    j0 = 0 if has_prev else 1
    if not has_prev:
        X[0] = state
    n_new = nb - j0
    if n_new <= 0:
        return
    g = None
    if m:
        u_now = np.broadcast_to(u[:, :, j0:nb], (Ad.shape[0], m, n_new))
        u_before = np.broadcast_to(_previous_inputs(u, u_prev, has_prev, j0, nb),
                                   (Ad.shape[0], m, n_new))
        g = np.moveaxis(Bd0 @ u_before + Bd1 @ u_now, -1, 0)  # (n_new, Nc, n)
    prev = state if has_prev else X[0]
    for j in range(n_new):
        cur = (Ad @ prev[..., None])[..., 0]
        if g is not None:
            cur += g[j]
        X[j0 + j] = cur
        prev = cur
    state[:] = X[nb - 1]


if HAVE_NUMBA:

    @numba.njit(cache=True, nogil=True)
    def _modal_numba_kernel(lam, G0, G1, u, u_prev, has_prev, state, Z, nb):  # pragma: no cover
        Nc, r = lam.shape
        Nu, m = u.shape[0], u.shape[1]
        for k in range(nb):
            for i in range(Nc):
                iu = 0 if Nu == 1 else i
                if k > 0 or has_prev:
                    for j in range(r):
                        acc = lam[i, j] * state[i, j]
                        for q in range(m):
                            before = u_prev[iu, q] if k == 0 else u[iu, q, k - 1]
                            acc += G0[i, j, q] * before + G1[i, j, q] * u[iu, q, k]
                        state[i, j] = acc
                for j in range(r):
                    Z[k, i, 2 * j] = state[i, j].real
                    Z[k, i, 2 * j + 1] = state[i, j].imag
                for q in range(m):
                    Z[k, i, 2 * r + q] = u[iu, q, k]


def modal_numba(lam, G0, G1, G01T, u, u_prev, has_prev, state, Z, nb):
    """:func:`modal_numpy` as one compiled loop (numba); same arguments."""
    if u_prev is None:
        u_prev = np.zeros(u.shape[:2])
    _modal_numba_kernel(lam, G0, G1, np.ascontiguousarray(u), np.ascontiguousarray(u_prev),
                        bool(has_prev), state, Z, int(nb))
