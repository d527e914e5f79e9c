"""Stationary covariance and RMS of linear systems driven by white noise.

Both come from the Lyapunov equation, batched."""


from __future__ import annotations

import control
import numpy as np
import scipy.linalg

from ..errors import UnstableSystemError
from ..plants.batch import as_batch
from ..plants.silent import silent_modes

__all__ = ["lyapunov_covariance", "white_noise_rms"]



def lyapunov_covariance(A, B, W) -> np.ndarray:
    """Stationary covariance P of ``x' = A x + B w`` (batched over leading axes), any
    state count.

    ``A P + P A^T + B W B^T = 0`` is solved for all N systems at once: a Cayley
    transform ``Ac = (A - pI)^-1 (A + pI)`` (shift ``p = |det A|^(1/n)``, the geometric
    mean of the eigenvalue magnitudes) turns it into the Stein equation
    ``P = Ac P Ac^T + 2p S Q S^T`` with ``S = (A - pI)^-1``, which the squared Smith
    iteration ``P += Ak P Ak^T, Ak = Ak²`` sums in ~log2(1/(1 - ρ(Ac))) batched matrix
    products.  Designs that have not converged after 60 squarings (eigenvalues
    almost on the imaginary axis, or spread over many decades) are solved one by one
    with :func:`scipy.linalg.solve_continuous_lyapunov`.  Agrees with it to 1e-8
    relative (tested).

    Parameters
    ----------
    A : ndarray, shape (..., n, n)
        Must be Hurwitz (all eigenvalues with negative real part).
    B : ndarray, shape (..., n, k)
    W : ndarray, shape (k, k)
        Two-sided white-noise intensity.

    Raises
    ------
    suspctl.errors.UnstableSystemError
        If some A is not Hurwitz (the variance would be infinite).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    W = np.asarray(W, dtype=float)
    single = A.ndim == 2
    if single:
        A, B = A[None], B[None]
    lead = np.broadcast_shapes(A.shape[:-2], B.shape[:-2])
    n = A.shape[-1]
    A = np.broadcast_to(A, lead + (n, n)).reshape((-1, n, n))
    B = np.broadcast_to(B, lead + B.shape[-2:]).reshape((A.shape[0], n, -1))
    Q = B @ W @ np.swapaxes(B, -1, -2)
    P = _stein_smith(A, Q)
    P = 0.5 * (P + np.swapaxes(P, -1, -2))
    P = P.reshape(lead + (n, n))
    return P[0] if single else P


def _unstable_error(A, bad: np.ndarray):
    from ..errors import SolverError, UnstableSystemError

    eig_max = np.linalg.eigvals(A[bad]).real.max(axis=-1)
    worst = int(np.argmax(eig_max))
    if eig_max[worst] < 0:
        return SolverError(f"the Lyapunov iteration failed for system {int(bad[worst])} "
                           "although it is stable; please report this case")
    return UnstableSystemError(
        f"system {int(bad[worst])} has an eigenvalue with real part {eig_max[worst]:.3g} >= 0: "
        "a stationary variance exists only for asymptotically stable systems "
        "(for the full car in velocity form, remove the road-warp integrator first)"
    )


def _stein_smith(A, Q, max_squarings: int = 60) -> np.ndarray:
    """Batched ``A P + P A^T + Q = 0`` by Cayley transform and squared Smith iteration."""
    N, n = A.shape[:2]
    if n == 0:
        return np.zeros((N, 0, 0))
    sign, logdet = np.linalg.slogdet(A)
    if np.any(sign == 0) or not np.all(np.isfinite(logdet)):
        raise _unstable_error(A, np.flatnonzero((sign == 0) | ~np.isfinite(logdet)))
    shift = np.exp(logdet / n)[:, None, None]
    eye = np.eye(n)
    try:
        S = np.linalg.inv(A - shift * eye)
    except np.linalg.LinAlgError:  # an eigenvalue at +shift: not Hurwitz
        raise _unstable_error(A, np.arange(N)) from None
    Ak = S @ (A + shift * eye)
    P = (2.0 * shift) * (S @ Q @ np.swapaxes(S, -1, -2))
    todo = np.arange(N)
    failed = [np.zeros(0, dtype=int)]
    for _ in range(max_squarings):
        every = todo.size == N  # views while all designs still iterate, else copies
        Pa, Aa = (P, Ak) if every else (P[todo], Ak[todo])
        with np.errstate(over="ignore", invalid="ignore"):  # unstable designs diverge
            inc = Aa @ Pa @ np.swapaxes(Aa, -1, -2)
            Pa += inc
            size = np.abs(Pa).max(axis=(1, 2))
            step = np.abs(inc).max(axis=(1, 2))
            Aa = Aa @ Aa
        bad = ~(np.isfinite(size) & np.isfinite(step))
        done = ((step <= 1e-17 * size) | (size == 0)) & ~bad
        if every:
            Ak = Aa
        else:
            P[todo], Ak[todo] = Pa, Aa
        failed.append(todo[bad])
        todo = todo[~done & ~bad]
        if not todo.size:
            break
    todo = np.sort(np.concatenate(failed + [todo]))
    if todo.size:  # not converged: unstable, or too close to the axis for the iteration
        eig_max = np.linalg.eigvals(A[todo]).real.max(axis=-1)
        if np.any(eig_max >= 0):
            raise _unstable_error(A, todo)
        for i in todo:
            P[i] = scipy.linalg.solve_continuous_lyapunov(A[i], -Q[i])
    return P


def white_noise_rms(plants, intensity: dict, outputs: list[str] | None = None) -> dict:
    """Stationary RMS of outputs for independent white-noise inputs.

    Parameters
    ----------
    plants : control.StateSpace, list of them, or PlantBatch
    intensity : dict
        ``{input_name: two-sided intensity}``; other inputs are zero.  Inputs meant
        to be one shared noise (e.g. identical tracks) may be given as a tuple key
        ``("road_vel_left", "road_vel_right"): q``.
    outputs : list of str, optional
        Default: every output without feedthrough from the noise.

    Returns
    -------
    dict
        ``{output_name: rms}`` -- floats for one system, arrays of shape (N,) for many.

    Raises
    ------
    UnstableSystemError
        A named output sees the velocity-form full car's road-warp integrator while
        white noise drives it (its variance grows without bound); by default such
        outputs are left out.  A noise that does not move the warp (a road with a
        cut-on wavenumber) gives every output exactly, on the car without the warp
        mode (:mod:`suspctl.plants.silent`).
    """
    single = isinstance(plants, control.StateSpace)
    b = as_batch(plants)
    columns, weights = [], []
    for key, q in intensity.items():
        names = key if isinstance(key, tuple) else (key,)
        col = np.zeros(len(b.inputs))
        for name in names:
            col[b.input_index(name)] = 1.0
        if not (np.isfinite(q) and q >= 0):
            raise ValueError(f"intensity[{key!r}] = {q!r}: must be finite and >= 0")
        columns.append(col)
        weights.append(float(q))
    S = np.array(columns).T  # (m, k) input selection
    Bw = b.B @ S
    Dw = b.D @ S
    names = list(b.outputs) if outputs is None else list(outputs)
    idx = [b.output_index(o) for o in names]
    feed = np.abs(Dw[:, idx]).max(axis=(0, 2)) > 0
    if outputs is None:
        keep = [i for i, f in zip(idx, feed) if not f]
        names = [b.outputs[i] for i in keep]
        idx = keep
    elif np.any(feed):
        bad = [n for n, f in zip(names, feed) if f]
        raise ValueError(
            f"outputs {bad} feed white noise straight through (infinite variance); "
            "use a displacement/velocity form in which they are strictly proper"
        )
    A, Cs = b.A, b.C[:, idx]
    silent = silent_modes(A, states=b.states)
    if silent:
        # the velocity-form full car's road-warp integrator (suspctl.plants.silent):
        # with the road's warp driven by white velocity it wanders without bound, and so
        # does every output that sees it; on a road whose warp is stationary (a cut-on
        # wavenumber, iso8608_rms) the state stays in ker L and the projection is exact
        size = max(1.0, float(np.abs(Bw).max()))
        driven = np.abs(silent.left @ Bw).max() > 1e-9 * size
        if driven:
            V = silent.right
            seen = (np.abs(Cs @ V).max(axis=(0, 2)) >
                    1e-9 * max(1.0, float(np.abs(Cs).max())) * max(1.0, float(np.abs(V).max())))
            if outputs is not None and np.any(seen):
                bad = [n for n, f in zip(names, seen) if f]
                raise UnstableSystemError(
                    f"outputs {bad} see the road-warp integrator of the velocity-form full "
                    "car, which white road velocity drives without bound (infinite variance);"
                    " use a road with a lowest wavenumber (iso8608_rms's cut_on, ISO 8608's "
                    "0.011 cycles/m) or outputs that do not see the warp (accelerations, "
                    "velocities)")
            keep = [k for k, f in enumerate(seen) if not f]
            names, Cs = [names[k] for k in keep], Cs[:, keep]
            A, Bw, Cs = silent.reduce(A, Bw, Cs)
        else:
            P = silent.basis
            Pt = np.swapaxes(P, -1, -2)
            A, Bw, Cs = P @ A @ Pt, P @ Bw, Cs @ Pt
    P = lyapunov_covariance(A, Bw, np.diag(weights))
    var = np.einsum("npi,nij,npj->np", Cs, P, Cs)
    rms = np.sqrt(np.maximum(var, 0.0))
    return {n: (float(rms[0, k]) if single else rms[:, k]) for k, n in enumerate(names)}

