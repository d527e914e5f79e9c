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

import importlib.util

import numpy as np

__all__ = ["HAVE_NUMBA", "dense_numpy", "modal_numba", "modal_numpy"]

# numba is imported (and the kernel compiled, or loaded from its cache) on first use
# only: importing it costs about a second, which every CLI call would pay
HAVE_NUMBA = importlib.util.find_spec("numba") is not None
_compiled = None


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


def _modal_loop(lam, G0, G1, u, u_prev, has_prev, state, Z, nb):  # pragma: no cover
    """The modal recursion as plain loops, compiled by numba (:func:`modal_numba`).

    Real and imaginary parts are split into mode-major planes (r, Nc) so that the
    innermost loop runs over designs on contiguous memory (SIMD-friendly)."""
    Nc, r = lam.shape
    Nu, m = u.shape[0], u.shape[1]
    lr = np.empty((r, Nc))
    li = np.empty((r, Nc))
    sr = np.empty((r, Nc))
    si = np.empty((r, Nc))
    g0r = np.empty((m, r, Nc))
    g0i = np.empty((m, r, Nc))
    g1r = np.empty((m, r, Nc))
    g1i = np.empty((m, r, Nc))
    for i in range(Nc):
        for j in range(r):
            lr[j, i] = lam[i, j].real
            li[j, i] = lam[i, j].imag
            sr[j, i] = state[i, j].real
            si[j, i] = state[i, j].imag
            for q in range(m):
                g0r[q, j, i] = G0[i, j, q].real
                g0i[q, j, i] = G0[i, j, q].imag
                g1r[q, j, i] = G1[i, j, q].real
                g1i[q, j, i] = G1[i, j, q].imag
    ub = np.empty((m, Nc))
    un = np.empty((m, Nc))
    for k in range(nb):
        for q in range(m):
            for i in range(Nc):
                iu = 0 if Nu == 1 else i
                ub[q, i] = u_prev[iu, q] if k == 0 else u[iu, q, k - 1]
                un[q, i] = u[iu, q, k]
        step = k > 0 or has_prev
        for j in range(r):
            if step:
                for i in range(Nc):
                    a = sr[j, i]
                    b = si[j, i]
                    nr = lr[j, i] * a - li[j, i] * b
                    ni = lr[j, i] * b + li[j, i] * a
                    for q in range(m):
                        nr += g0r[q, j, i] * ub[q, i] + g1r[q, j, i] * un[q, i]
                        ni += g0i[q, j, i] * ub[q, i] + g1i[q, j, i] * un[q, i]
                    sr[j, i] = nr
                    si[j, i] = ni
            for i in range(Nc):
                Z[k, i, 2 * j] = sr[j, i]
                Z[k, i, 2 * j + 1] = si[j, i]
        for i in range(Nc):
            for q in range(m):
                Z[k, i, 2 * r + q] = un[q, i]
    for i in range(Nc):
        for j in range(r):
            state[i, j] = complex(sr[j, i], si[j, i])


def modal_numba(lam, G0, G1, G01T, u, u_prev, has_prev, state, Z, nb):
    """:func:`modal_numpy` as one compiled loop (numba); same arguments."""
    global _compiled
    if _compiled is None:
        import numba

        _compiled = numba.njit(cache=True, nogil=True, fastmath=False)(_modal_loop)
    if u_prev is None:
        u_prev = np.zeros(u.shape[:2])
    _compiled(lam, G0, G1, np.ascontiguousarray(u), np.ascontiguousarray(u_prev),
                        bool(has_prev), state, Z, int(nb))
