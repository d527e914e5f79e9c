"""Exact RMS over a bump: the energy of a linear response to a finite road event.

The energy is computed by Van Loan's matrix exponential."""


from __future__ import annotations

import numpy as np
import scipy.linalg

from ..plants.batch import as_batch
from ..signals import (
    REAR_CORNERS,
    corner_of,
    is_road_input,
    is_velocity_road,
)

__all__ = ["bump_energy"]



def _van_loan(A, Qm, T):
    """``G = ∫_0^T e^{A't} Q e^{At} dt`` and ``Φ = e^{AT}`` (batched).

    Van Loan's block exponential is evaluated on a short step ``h = T / 2^k`` (where
    ``e^{-A'h}`` cannot overflow for stiff, fast-decaying modes) and doubled ``k`` times
    with ``G(2h) = G(h) + Φ(h)' G(h) Φ(h)``, ``Φ(2h) = Φ(h)²`` -- exact to rounding.
    """
    n = A.shape[-1]
    lead = A.shape[:-2]
    norm = float(np.abs(A).sum(axis=-1).max()) if A.size else 0.0
    k = int(max(0, np.ceil(np.log2(max(T * norm / 0.5, 1.0)))))
    h = T / 2**k
    M = np.zeros(lead + (2 * n, 2 * n))
    M[..., :n, :n] = -np.swapaxes(A, -1, -2) * h
    M[..., :n, n:] = Qm * h
    M[..., n:, n:] = A * h
    E = scipy.linalg.expm(M)
    F12, Phi = E[..., :n, n:], E[..., n:, n:]
    G = np.swapaxes(Phi, -1, -2) @ F12
    for _ in range(k):
        G = G + np.swapaxes(Phi, -1, -2) @ G @ Phi
        Phi = Phi @ Phi
    return 0.5 * (G + np.swapaxes(G, -1, -2)), Phi


def bump_energy(plants, profile, outputs: list[str], t_end: float, speed: float | None = None) -> np.ndarray:
    """Exact ``∫_0^t_end y(t)² dt`` of outputs after a bump, for a batch of plants.

    Every road input of the plants is driven by ``profile`` at the same time (single
    track, no delay); velocity inputs get the road's vertical velocity.  Over the bump
    the road is the output of a small autonomous system (:meth:`Profile.exosystem`),
    so the plant plus road is autonomous and the integral is one matrix exponential
    (Van Loan's method); after the bump the free decay adds ``x' W(τ) x`` with the
    finite-horizon observability Gramian, again by Van Loan.  Exact to rounding;
    ``rms = sqrt(energy / t_end)``.

    Parameters
    ----------
    plants : PlantBatch, control.StateSpace or list
    profile : roads.HalfSineBump or roads.CosineBump (anything with ``exosystem``)
    outputs : list of str
    t_end : float
        End of the integration window [s] (from t = 0).
    speed : float, optional
        [m/s], for space profiles.

    Returns
    -------
    ndarray, shape (N, len(outputs))
    """
    b = as_batch(plants)
    exo = profile.exosystem(speed)
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r}: must be finite and > 0 [s]")
    roads_in = [k for k, n in enumerate(b.inputs) if is_road_input(n)]
    if not roads_in:
        raise ValueError(f"the plants have no road inputs ({b.inputs})")
    rear = [b.inputs[k] for k in roads_in if corner_of(b.inputs[k]) in REAR_CORNERS]
    if rear:
        raise ValueError(
            f"bump_energy drives every road input at once, but {rear} are rear wheels that "
            "meet the bump a wheelbase later; use a time simulation (suspctl.scenario.Scenario "
            "or suspctl.simulate_batch with wheelbase and speed) for such plants")
    velocity = [is_velocity_road(b.inputs[k]) for k in roads_in]
    if len(set(velocity)) != 1:
        raise ValueError("mixed displacement and velocity road inputs")
    c_in = exo.velocity if velocity[0] else exo.height
    N, n = len(b), b.nstates
    q = exo.S.shape[0]
    Br = b.B[:, :, roads_in].sum(axis=2)  # (N, n): all road inputs together
    idx = [b.output_index(o) for o in outputs]
    Dr = b.D[:, :, roads_in].sum(axis=2)  # (N, p)
    Aa = np.zeros((N, n + q, n + q))
    Aa[:, :n, :n] = b.A
    Aa[:, :n, n:] = Br[:, :, None] * c_in[None, None, :]
    Aa[:, n:, n:] = exo.S
    xa0 = np.concatenate([np.zeros(n), exo.xi0])
    t_bump = min(exo.duration, max(t_end - exo.start, 0.0))
    t_free = max(t_end - exo.start - exo.duration, 0.0)
    energy = np.zeros((N, len(idx)))
    if t_bump <= 0:
        return energy
    # all outputs at once: stack them on a leading axis of the batch
    Ca = np.concatenate([b.C[:, idx, :], Dr[:, idx, None] * c_in[None, None, :]], axis=2)
    Qa = Ca[:, :, :, None] * Ca[:, :, None, :]  # (N, p, n+q, n+q)
    Aa_p = np.broadcast_to(Aa[:, None], Qa.shape)
    G, F22 = _van_loan(Aa_p, Qa, t_bump)
    energy += np.einsum("i,npij,j->np", xa0, G, xa0)
    if t_free > 0:
        xb = (F22[:, 0] @ xa0)[:, :n]  # state at the end of the bump
        Cx = b.C[:, idx, :]
        Qx = Cx[:, :, :, None] * Cx[:, :, None, :]
        A_p = np.broadcast_to(b.A[:, None], Qx.shape)
        W, _ = _van_loan(A_p, Qx, t_free)
        energy += np.einsum("ni,npij,nj->np", xb, W, xb)
    return energy
