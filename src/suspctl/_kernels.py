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


def _start_tile(Z, X, width, u, has_prev, state, nb):
    """Write the tile's inputs into the regressor columns ``Z[:nb, :, width:]`` and, on
    the very first tile, ``state`` into its first sample ``X[0]`` (``X`` the state
    columns of ``Z``, as a view).  Returns ``(j0, n_new)``: the first sample the
    recursion computes and how many it computes."""
    if u.shape[1]:
        Z[:nb, :, width:] = u.transpose(2, 0, 1)
    j0 = 0 if has_prev else 1
    if not has_prev:
        X[0] = state
    return j0, nb - j0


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
    j0, n_new = _start_tile(Z, Zc, 2 * r, u, has_prev, state, nb)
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
    j0, n_new = _start_tile(Z, X, n, u, has_prev, state, nb)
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


def _modal_rows(lam, G0, G1, u, u_prev, has_prev, state, Z, nb):  # pragma: no cover
    """The modal recursion as plain loops, compiled by numba (:func:`modal_numba`).

    Design by design, the conjugate-pair coordinates advance four at a time over the
    whole tile, held in scalars (registers): four independent recursions hide each
    other's latency, and nothing but the regressors goes to memory.  The rows are
    written design-major, time innermost: ``Z[i, 2 j, k] = Re z_j(k)``, ``Z[i, 2 j + 1,
    k] = Im z_j(k)``, ``Z[i, 2 r + q, k] = u_q(k)``, so each design's block
    ``Z[i, :, :nb]`` is one contiguous operand of one BLAS product.  With r not a
    multiple of four the last block overlaps the one before (or repeats a mode): it
    recomputes those modes from the same start, so the same numbers are written twice.
    Each step is ``z = lam z + (G0 u(k-1) + G1 u(k))``, the sums in :func:`modal_numpy`'s
    order up to the order of the forcing terms."""
    Nc, r = lam.shape
    Nu, m = u.shape[0], u.shape[1]
    nblk = (r + 3) // 4
    end = np.empty(r, dtype=np.complex128)
    for i in range(Nc):
        iu = 0 if Nu == 1 else i
        for blk in range(nblk):
            j0 = min(4 * blk, r - 4) if r >= 4 else 0
            ja = j0
            jb = min(j0 + 1, r - 1)
            jc = min(j0 + 2, r - 1)
            jd = min(j0 + 3, r - 1)
            lra, lia = lam[i, ja].real, lam[i, ja].imag
            lrb, lib = lam[i, jb].real, lam[i, jb].imag
            lrc, lic = lam[i, jc].real, lam[i, jc].imag
            lrd, lid = lam[i, jd].real, lam[i, jd].imag
            ar, ai = state[i, ja].real, state[i, ja].imag
            br, bi = state[i, jb].real, state[i, jb].imag
            cr, ci = state[i, jc].real, state[i, jc].imag
            dr, di = state[i, jd].real, state[i, jd].imag
            for k in range(nb):
                if k > 0 or has_prev:
                    far = fai = fbr = fbi = fcr = fci = fdr = fdi = 0.0
                    for q in range(m):
                        ub = u_prev[iu, q] if k == 0 else u[iu, q, k - 1]
                        un = u[iu, q, k]
                        far += G0[i, ja, q].real * ub + G1[i, ja, q].real * un
                        fai += G0[i, ja, q].imag * ub + G1[i, ja, q].imag * un
                        fbr += G0[i, jb, q].real * ub + G1[i, jb, q].real * un
                        fbi += G0[i, jb, q].imag * ub + G1[i, jb, q].imag * un
                        fcr += G0[i, jc, q].real * ub + G1[i, jc, q].real * un
                        fci += G0[i, jc, q].imag * ub + G1[i, jc, q].imag * un
                        fdr += G0[i, jd, q].real * ub + G1[i, jd, q].real * un
                        fdi += G0[i, jd, q].imag * ub + G1[i, jd, q].imag * un
                    ar, ai = (lra * ar - lia * ai) + far, (lra * ai + lia * ar) + fai
                    br, bi = (lrb * br - lib * bi) + fbr, (lrb * bi + lib * br) + fbi
                    cr, ci = (lrc * cr - lic * ci) + fcr, (lrc * ci + lic * cr) + fci
                    dr, di = (lrd * dr - lid * di) + fdr, (lrd * di + lid * dr) + fdi
                Z[i, 2 * ja, k] = ar
                Z[i, 2 * ja + 1, k] = ai
                Z[i, 2 * jb, k] = br
                Z[i, 2 * jb + 1, k] = bi
                Z[i, 2 * jc, k] = cr
                Z[i, 2 * jc + 1, k] = ci
                Z[i, 2 * jd, k] = dr
                Z[i, 2 * jd + 1, k] = di
            end[ja] = complex(ar, ai)
            end[jb] = complex(br, bi)
            end[jc] = complex(cr, ci)
            end[jd] = complex(dr, di)
        for j in range(r):
            state[i, j] = end[j]
        for q in range(m):
            for k in range(nb):
                Z[i, 2 * r + q, k] = u[iu, q, k]


def modal_numba(lam, G0, G1, u, u_prev, has_prev, state, Z, nb):
    """The recursion of :func:`modal_numpy` as one compiled loop (numba), writing the
    regressors design-major (Nc, 2 r + m, L), time innermost (see
    :func:`_modal_rows`); other arguments as :func:`modal_numpy`."""
    global _compiled
    if _compiled is None:
        import numba

        _compiled = numba.njit(cache=True, nogil=True, fastmath=False)(_modal_rows)
    if u_prev is None:
        u_prev = np.zeros(u.shape[:2])
    _compiled(lam, G0, G1, np.ascontiguousarray(u), np.ascontiguousarray(u_prev),
              bool(has_prev), state, Z, int(nb))
