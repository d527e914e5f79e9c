"""The batched H∞ norm of the robustness analysis (robustness.batch.hinf_norm_batch)
against a dense frequency sweep typed here, on systems of the sizes the studies use,
lightly damped, with feedthrough, and with a defective A (the modal form's weak spot)."""

import numpy as np
import pytest

from suspctl.robustness.batch import MODAL_COND_MAX, _frequency_response, hinf_norm_batch


def _dense_norm(A, B, C, D):
    """sup σ_max(G(jw)) by a dense frequency sweep (the poles' frequencies included)
    and a bounded scalar search around each local maximum, with dense solves."""
    import scipy.optimize

    n = A.shape[0]

    def sv(w):
        return np.linalg.svd(C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D,
                             compute_uv=False)[0]

    lam = np.linalg.eigvals(A)
    w = np.unique(np.concatenate([np.logspace(-3, 5, 3001), np.abs(lam), np.abs(lam.imag)]))
    w = w[w > 0]
    s = np.array([sv(x) for x in w])
    best = max(s[0], s[-1], sv(0.0).real if np.all(lam != 0) else 0.0)
    for k in np.flatnonzero((s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])) + 1:
        r = scipy.optimize.minimize_scalar(lambda x: -sv(np.exp(x)), method="bounded",
                                           bounds=(np.log(w[k - 1]), np.log(w[k + 1])),
                                           options={"xatol": 1e-12})
        best = max(best, s[k], -r.fun)
    return best


def _stable(rng, n, damping=None):
    if damping is None:
        A = rng.normal(size=(n, n)) * 5.0
        return A - (np.linalg.eigvals(A).real.max() + rng.uniform(0.5, 5.0)) * np.eye(n)
    blocks = []
    for _ in range(n // 2):  # lightly damped modes at 1-20 Hz
        w = 2 * np.pi * rng.uniform(1.0, 20.0)
        blocks.append(np.array([[0.0, 1.0], [-w * w, -2 * damping * w]]))
    A = -5.0 * np.eye(n)  # (a real pole left over when n is odd)
    for k, b in enumerate(blocks):
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = b
    T = np.eye(n) + 0.3 * rng.normal(size=(n, n))
    return T @ A @ np.linalg.inv(T)


@pytest.mark.parametrize("n,m,p,feedthrough", [(4, 1, 2, False), (5, 1, 2, True),
                                               (8, 2, 4, False), (10, 2, 4, True),
                                               (6, 3, 2, True)])
def test_batched_norm_is_the_bisection_norm(n, m, p, feedthrough):
    rng = np.random.default_rng(n * 10 + m)
    systems = []
    for k in range(6):
        A = _stable(rng, n, damping=None if k % 2 else 0.02)
        if k == 5:  # eigenvalues dropped on one another: a defective A
            A = -3.0 * np.eye(n) + np.diag(np.ones(n - 1), 1)
        B, C = rng.normal(size=(n, m)), rng.normal(size=(p, n))
        D = 0.3 * rng.normal(size=(p, m)) if feedthrough else np.zeros((p, m))
        systems.append((A, B, C, D))
    A, B, C, D = (np.stack(x) for x in zip(*systems))
    sigma, _ = _frequency_response(A, B, C, D)
    cond = np.linalg.cond(np.linalg.eig(A)[1])
    assert cond[5] > MODAL_COND_MAX and np.all(cond[:5] < MODAL_COND_MAX)  # both routes
    norm, omega, _ = hinf_norm_batch(A, B, C, D)
    for i, (a, b, c, d) in enumerate(systems):
        exact = _dense_norm(a, b, c, d)
        # certified: an achieved σ (never above the norm), and at most 10 rtol below it
        # (the Hamiltonian test at γ (1 + 10 rtol), rtol = 1e-6)
        assert exact / (1 + 1e-5) <= norm[i] <= exact * (1 + 1e-8), (i, norm[i], exact)
        # the frequency returned is where the system reaches it
        G = c @ np.linalg.solve(1j * omega[i] * np.eye(n) - a, b) + d
        assert np.linalg.svd(G, compute_uv=False)[0] == pytest.approx(norm[i], rel=1e-9)
        # the frequency response itself, at a few frequencies, is the dense solve's
        w = np.array([[0.3, 7.0, 90.0]])
        dense = [np.linalg.svd(c @ np.linalg.solve(1j * x * np.eye(n) - a, b) + d,
                               compute_uv=False)[0] for x in w[0]]
        ours = sigma(np.repeat(w, len(systems), axis=0))[i]
        np.testing.assert_allclose(ours, dense, rtol=1e-9)
