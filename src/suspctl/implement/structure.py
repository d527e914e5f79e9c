"""Stability checks of :mod:`suspctl.implement` that set aside the road-warp integrator.

The integrator set aside is the road-warp integrator of a velocity-input full car.

A velocity-input full car has a mode at s = 0 that the forces cannot move (the wheels'
warp integrates the road warp; see
:func:`suspctl.design.hinf.generalised.remove_silent_integrators`).  It stays at s = 0 in
every closed loop (z = 1 in a sampled one), so "stable" here means: every other mode
decays.  Issue 16 §1 plans a structural helper for this in :mod:`suspctl.closedloop`;
until it is on main this module does it by the eigenvectors.
"""

from __future__ import annotations

import numpy as np

from ..errors import UnstableSystemError
from ..signals import force_inputs_of

__all__ = ["silent_integrators", "unstable_modes", "require_stable_modulo"]


def silent_integrators(plant, tol: float = 1e-9) -> int:
    """Number of modes at s = 0 of ``plant`` that its force inputs cannot move.

    Parameters
    ----------
    plant : control.StateSpace
        A named plant.
    tol : float
        Relative size of an eigenvalue counted as zero.

    Returns
    -------
    int
    """
    A = np.asarray(plant.A, dtype=float)
    if A.size == 0:
        return 0
    fi = [list(plant.input_labels).index(f) for f in force_inputs_of(plant.input_labels)]
    B = np.asarray(plant.B, dtype=float)[:, fi]
    lam, W = np.linalg.eig(A.T)
    scale = max(1.0, float(np.abs(lam).max()))
    Wz = np.real(W[:, np.abs(lam) < tol * scale])
    if Wz.size == 0:
        return 0
    Wz, _ = np.linalg.qr(Wz)
    if B.size and np.abs(Wz.T @ B).max() > 1e-7 * max(1.0, np.abs(B).max()):
        return 0
    return Wz.shape[1]


def unstable_modes(A, n_silent: int, dt: float | None = None) -> np.ndarray:
    """Eigenvalues of ``A`` that do not decay, apart from ``n_silent`` at s = 0 (z = 1).

    Parameters
    ----------
    A : ndarray
        State matrix (continuous, or discrete when ``dt`` is given).
    n_silent : int
        Modes at s = 0 allowed (the plant's :func:`silent_integrators`).
    dt : float, optional
        Sample time [s] of a discrete ``A``.

    Returns
    -------
    ndarray
        The offending eigenvalues (empty when stable).
    """
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return np.zeros(0)
    lam = np.linalg.eigvals(A)
    # distance from the silent integrator's place: s = 0, or z = 1 when sampled
    gap = np.abs(lam - (1.0 if dt is not None else 0.0))
    decays = np.abs(lam) < 1.0 if dt is not None else lam.real < 0
    scale = 1.0 if dt is not None else max(1.0, float(np.abs(lam).max()))
    order = np.argsort(gap)[:n_silent]
    allowed = {int(k) for k in order if gap[k] < 1e-6 * scale}
    bad = [k for k in range(lam.size) if k not in allowed and not decays[k]]
    return lam[bad]


def require_stable_modulo(A, n_silent: int, what: str, dt: float | None = None) -> None:
    """Raise :class:`~suspctl.errors.UnstableSystemError` unless every mode but the
    ``n_silent`` silent integrators decays.

    Parameters
    ----------
    A : ndarray
        State matrix.
    n_silent : int
        Silent integrators allowed.
    what : str
        The system's description for the message.
    dt : float, optional
        Sample time [s] of a discrete ``A``.
    """
    bad = unstable_modes(A, n_silent, dt)
    if bad.size:
        shown = ", ".join(f"{z:.4g}" for z in bad[:4])
        where = "on or outside the unit circle" if dt is not None else "with real part >= 0"
        raise UnstableSystemError(f"the {what} is unstable: eigenvalues {shown} {where}")
