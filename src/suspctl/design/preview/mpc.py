"""Constrained linear MPC with road preview, solved as a QP by OSQP (sparse storage).

Model and cost are those of :mod:`suspctl.design.preview`: the discrete deviation
state ``x̃`` (exact zero-order-hold force, road linear between samples), the previewed
road slopes in a shift register, the output-weighted cost integrated over each sample
(its road-slope terms ``Q_xv``, ``Q_vv``, ``N_vF`` included:
:func:`~suspctl.design.preview.model.sample_cost`).  Over a horizon of
``Np`` samples (``Np >= `` the preview, so the register is empty at its end) the QP is

    min  Σ_{j<Np} ℓ(x̃_j, F_j, v_j) + x̃_Npᵀ P x̃_Np + Σ (ρ₁ s + ρ₂ s²),
         ℓ = x̃ᵀQx̃ + 2x̃ᵀN F + FᵀR F + 2x̃ᵀQ_xv v + vᵀQ_vv v + 2vᵀN_vF F
    s.t. x̃_{j+1} = A_d x̃_j + B_d F_j + G_d v_j             (v_j: previewed slopes, 0 after)
         |F_j| <= F_max,  |F_j - F_{j-1}| <= Ḟ_max dt          (hard; F_{-1} the last force)
         |travel_j| <= t_max (1 + s),  |tyre force_j| <= λ W (1 + s),  s >= 0   (soft)

with ``P`` the state block of the preview-augmented Riccati solution (the rest of
it multiplies the register, empty at the horizon's end), so with no limit active the
first move *is* the preview LQR's (dynamic programming; tested to 1e-6).  The soft
limits are normalised (``s`` is the fraction by which a limit is exceeded) and carry
a quadratic penalty ``ρ₂`` (default 1e6 per unit fraction squared, in the cost's
units) and an optional exact linear one ``ρ₁`` (default 0: ADMM converges slowly on
the LP-like problem a linear penalty makes): the QP stays feasible when a limit cannot
be met, and an active soft limit is exceeded by about ``multiplier / (2 ρ₂)``.  ``travel`` and the tyre force are measured from the road's static
equilibrium (as the LQR's weights are); the tyre force is ``-k_t tyre_defl - c_t
(wheel_vel - road slope)``, the tyre-load ratio that force over the static load.

The QP is written in the force corrections ``c_j = F_j + K z_j`` about the preview
LQR ``K`` (a "pre-stabilised" prediction), with the predicted states eliminated: by the
Riccati equation the horizon cost is ``z_0ᵀPz_0 + Σ c_jᵀ(R + B_dᵀPB_d)c_j``, so the
Hessian is block-diagonal and constant, the linear term constant, ``c = 0`` the
unconstrained optimum, and only the constraint bounds change from one sample to the
next: OSQP factorises once and every solve is warm-started from the last.  Matrices are
passed sparse (the Hessian is block-diagonal, the constraint rows block
lower-triangular).  The form that keeps the states as variables (banded, sparser) was
tried first: on the 002 quarter car's bump with the soft limits active OSQP needed up
to its 4000-iteration limit there, against a p99 of about 600 iterations here (``eps
= 1e-4``) and 50 with hard force limits only.

A solve that does not finish (OSQP's "solved" is the only accepted status) is recorded
as an event (time, status, the force applied instead and why): the previous plan's
next move, or the preview LQR's force, each clipped to the hard force and rate limits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from ...errors import MissingDependencyError
from ...signals import signal_name
from ...sim import discretise
from ..lqr import road_dc_gain
from .lq import PreviewDesign, preview_lqr_design
from .model import _require_number
from .response import MpcResponse
from .simulate import simulate_sampled

__all__ = ["MpcLimits", "PreviewMpc", "MpcResponse", "preview_mpc"]


def _osqp():
    try:
        import osqp
    except ImportError as err:  # pragma: no cover - declared dependency
        raise MissingDependencyError("the MPC needs the osqp package: pip install osqp") from err
    return osqp


@dataclass(frozen=True)
class MpcLimits:
    """Limits the MPC holds: hard on the actuator, soft on the car.

    Attributes
    ----------
    force : float
        Hard actuator force limit |F| <= force [N], > 0 (every actuator).
    force_rate : float or None
        Hard force-rate limit |ΔF| <= force_rate·dt [N/s], > 0.
    travel : float or None
        Soft suspension-travel limit [m], > 0 (from the road's static equilibrium).
    tyre_load_ratio : float or None
        Soft limit on dynamic tyre force over static load [-], in (0, 1] keeps the
        tyre on the road.
    penalty_linear : float
        Exact penalty ρ₁ per unit normalised excess (cost units; the weights' scale).
    penalty_quadratic : float
        Quadratic penalty ρ₂ per unit normalised excess squared.
    """

    force: float
    force_rate: float | None = None
    travel: float | None = None
    tyre_load_ratio: float | None = None
    penalty_linear: float = 0.0
    penalty_quadratic: float = 1e6

    def __post_init__(self):
        for name in ("force", "force_rate", "travel", "tyre_load_ratio", "penalty_linear",
                     "penalty_quadratic"):
            v = getattr(self, name)
            if v is None and name not in ("force", "penalty_linear", "penalty_quadratic"):
                continue
            ok = v is not None and np.isfinite(v) and v > 0
            if name.startswith("penalty"):
                ok = v is not None and np.isfinite(v) and v >= 0
            if not ok:
                raise ValueError(f"MpcLimits.{name} = {v!r}: must be finite and > 0"
                                 + (" (>= 0 for a penalty)" if name.startswith("penalty") else ""))
        if self.tyre_load_ratio is not None and self.tyre_load_ratio > 1.0:
            raise ValueError(f"MpcLimits.tyre_load_ratio = {self.tyre_load_ratio!r}: above 1 "
                             "the limit allows lift-off; give a value in (0, 1]")


class PreviewMpc:
    """The MPC of the module docstring on one car; :meth:`step` is one sample.

    Parameters
    ----------
    design : PreviewDesign
        The preview LQR whose model, cost and Riccati solution the MPC uses.
    horizon : float
        Prediction horizon [s]; at least the preview.
    limits : MpcLimits
        Hard and soft limits.
    params : parameter set, optional
        The car's parameters (needed for a tyre-load-ratio limit: tyre stiffness,
        damping and static loads).
    eps : float
        OSQP absolute and relative tolerance.
    max_iter : int
        OSQP iteration limit per step.
    soft_dense : int, optional
        Soft limits at every predicted step up to this one (default: the whole horizon).
    soft_stride : int
        After ``soft_dense``, soft limits at every ``soft_stride``-th step (and the last).

    Raises
    ------
    ValueError
        A preview longer than the horizon, a horizon shorter than one sample, an
        ``eps`` or ``max_iter`` that is no tolerance or count, or a tyre-load limit
        without the car's parameters.
    TypeError
        A design, limits, horizon or ``eps`` of the wrong kind.
    """

    def __init__(self, design: PreviewDesign, horizon: float, limits: MpcLimits, params=None,
                 eps: float = 1e-4, max_iter: int = 4000, soft_dense: int | None = None,
                 soft_stride: int = 1):
        if not isinstance(design, PreviewDesign):
            raise TypeError(f"design must be a PreviewDesign, got {type(design).__name__}")
        if not isinstance(limits, MpcLimits):
            raise TypeError(f"limits must be an MpcLimits, got {type(limits).__name__}")
        pm = design.model
        dt = pm.dt
        _require_number("horizon", horizon, "s", "0.5")
        _require_number("eps", eps, "-", "1e-4")
        if not (np.isfinite(horizon) and np.isfinite(eps) and eps > 0):
            raise ValueError(f"horizon = {horizon!r} s and eps = {eps!r} must be finite, "
                             "eps > 0")
        if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
                or max_iter < 1:
            raise ValueError(f"max_iter = {max_iter!r}: give a whole number of OSQP "
                             "iterations >= 1, e.g. max_iter=4000")
        Np = round(horizon / dt)
        if Np < 1:
            raise ValueError(f"horizon = {horizon!r} s is shorter than one sample ({dt:g} s)")
        Nprev = max(pm.samples.values())
        if Nprev > Np:
            raise ValueError(f"the preview ({Nprev} samples, {Nprev * dt:g} s) is longer "
                             f"than the horizon ({Np} samples, {Np * dt:g} s); the MPC "
                             "would drop the road it sees: lengthen the horizon to at "
                             f"least {Nprev * dt:g} s or shorten the preview")
        self.design, self.limits, self.dt, self.Np = design, limits, dt, Np
        self.eps, self.max_iter = float(eps), int(max_iter)
        plant = design.plant
        n, m, nr = pm.n, len(pm.forces), len(pm.roads)
        self.n, self.m, self.nr = n, m, nr
        K, Paug = design.gains["K"], design.info["riccati"]
        self.K = K
        Pt = Paug[:n, :n]
        # ---- soft-limit rows: y = Cx x̃ + Cv v_j + Cg r_j, each with a normalising scale
        ridx = [plant.input_labels.index(r) for r in pm.roads]
        C = np.asarray(plant.C, float)
        G0 = road_dc_gain(plant, ridx)
        outs = list(plant.output_labels)
        rows_x, rows_v, rows_g, scale, labels = [], [], [], [], []
        corners = [r.removeprefix("road").removeprefix("_") for r in pm.roads]
        if limits.travel is not None:
            for c in corners:
                k = outs.index(signal_name("travel", c))
                rows_x.append(C[k])
                rows_v.append(np.zeros(nr))
                rows_g.append(G0[k])
                scale.append(limits.travel)
                labels.append(signal_name("travel", c))
        if limits.tyre_load_ratio is not None:
            if params is None:
                raise ValueError("a tyre_load_ratio limit needs the car's parameters "
                                 "(tyre stiffness, damping, static loads): pass params=")
            from ...nonlinear import static_tyre_loads
            from ...plants import mechanics

            mech = mechanics(params)
            loads = static_tyre_loads(mech)[0] if mech.batch_shape else \
                static_tyre_loads(type(mech).stack([mech]))[0]
            if np.any(loads <= 0):
                raise ValueError(f"static tyre loads {loads} N: the car cannot meet a "
                                 "tyre-load limit even at rest")
            for j, c in enumerate(corners):
                corner = params.corners[c]
                kt, ct = corner.tyre_stiffness, corner.tyre_damping
                kd = outs.index(signal_name("tyre_defl", c))
                kv = outs.index(signal_name("wheel_vel", c))
                rows_x.append(-kt * C[kd] - ct * C[kv])
                rv = np.zeros(nr)
                rv[j] = ct
                rows_v.append(rv)
                rows_g.append(-kt * G0[kd] - ct * G0[kv])
                scale.append(limits.tyre_load_ratio * loads[j])
                labels.append(signal_name("tyre_load_ratio", c))
        ns = len(scale)
        self.soft_labels = labels
        Cx = np.array(rows_x).reshape(ns, n) / np.array(scale)[:, None] if ns else np.zeros((0, n))
        Cv = np.array(rows_v).reshape(ns, nr) / np.array(scale)[:, None] if ns else np.zeros((0, nr))
        Cg = np.array(rows_g).reshape(ns, nr) / np.array(scale)[:, None] if ns else np.zeros((0, nr))
        self.Cx, self.Cv, self.Cg = Cx, Cv, Cg
        # ---- pre-stabilised, condensed: F_j = -K z_j + c_j (K the preview LQR's) and the
        # predicted augmented states z_j = Φ^j z_0 + Σ_i Φ^(j-1-i) B c_i (Φ = A - BK) are
        # eliminated.  With the terminal cost P the horizon cost is z_0ᵀPz_0 +
        # Σ c_jᵀ(R + BᵀPB)c_j (the Riccati equation completes the square): a constant,
        # block-diagonal Hessian, a constant linear term, and c = 0 the unconstrained
        # optimum.  Variables: [ĉ_0..ĉ_{Np-1} (c / F_max), s_1..s_Np].
        fs = limits.force
        self.fs = fs
        nz = n + len(pm.slots)
        # the predicted steps (1..Np) at which the soft limits are imposed: every step up
        # to soft_dense, then every soft_stride-th (fewer rows: a cheaper KKT system)
        if soft_stride < 1 or (soft_dense is not None and soft_dense < 0):
            raise ValueError(f"soft_stride = {soft_stride!r} must be >= 1 and soft_dense = "
                             f"{soft_dense!r} >= 0")
        dense = Np if soft_dense is None else min(int(soft_dense), Np)
        steps = list(range(1, dense + 1)) + list(range(dense + soft_stride, Np + 1, soft_stride))
        if steps and steps[-1] != Np:
            steps.append(Np)
        self.soft_steps = np.array(steps if ns else [], dtype=int)
        nc, nsl = m * Np, ns * len(self.soft_steps)
        self.nc, self.nsl = nc, nsl
        I, Z = sp.identity, sp.csc_matrix
        Phi = pm.A_aug - pm.B_aug @ K
        Psi = np.zeros((Np + 1, nz, nz))
        Psi[0] = np.eye(nz)
        for j in range(1, Np + 1):
            Psi[j] = Phi @ Psi[j - 1]
        PB = Psi[:Np] @ pm.B_aug * fs  # Φ^i B fs, i = 0..Np-1
        Gam = np.zeros((Np + 1, nz, nc))
        for j in range(1, Np + 1):
            for i in range(j):
                Gam[j, :, i * m:(i + 1) * m] = PB[j - 1 - i]
        Kb = np.kron(np.eye(Np), K)
        self.Fz = -Kb @ Psi[:Np].reshape(Np * nz, nz) / fs
        Fc = np.eye(nc) - Kb @ Gam[:Np].reshape(Np * nz, nc) / fs
        self.Fc = Fc
        H = pm.R + pm.Bd.T @ Pt @ pm.Bd
        self._Hqp = sp.block_diag([sp.kron(I(Np), Z(2 * H * fs * fs)),
                                   I(nsl) * 2 * limits.penalty_quadratic], format="csc")
        self.q0 = np.concatenate([np.zeros(nc), np.full(nsl, limits.penalty_linear)])
        blocks = [sp.hstack([Z(Fc), Z((nc, nsl))])]
        self._rows = {"force": (0, nc)}
        r0 = nc
        self._Dm = None
        if limits.force_rate is not None:
            self._Dm = np.eye(nc) - np.eye(nc, k=-m)
            blocks.append(sp.hstack([Z(self._Dm @ Fc), Z((nc, nsl))]))
            self._rows["rate"] = (r0, r0 + nc)
            r0 += nc
        if ns:
            Cz = np.hstack([Cx, np.zeros((ns, nz - n))])
            kk = self.soft_steps
            self.Sz = np.einsum("ij,kjl->kil", Cz, Psi[kk]).reshape(nsl, nz)
            Sc = np.einsum("ij,kjl->kil", Cz, Gam[kk]).reshape(nsl, nc)
            blocks.append(sp.hstack([Z(Sc), -I(nsl)]))  # <= 1 - g
            self._rows["soft_hi"] = (r0, r0 + nsl)
            r0 += nsl
            blocks.append(sp.hstack([Z(Sc), I(nsl)]))  # >= -1 - g
            self._rows["soft_lo"] = (r0, r0 + nsl)
            r0 += nsl
            blocks.append(sp.hstack([Z((nsl, nc)), I(nsl)]))  # s >= 0
            self._rows["slack"] = (r0, r0 + nsl)
            r0 += nsl
        A = sp.vstack(blocks, format="csc")
        A.data[np.abs(A.data) < 1e-14 * np.abs(A.data).max()] = 0.0
        A.eliminate_zeros()
        self._A = A
        self.n_rows = r0
        self.l = np.full(r0, -np.inf)
        self.u = np.full(r0, np.inf)
        # bound types at setup as every step has them (OSQP sizes its steps on them)
        a, b = self._rows["force"]
        self.l[a:b], self.u[a:b] = -1.0, 1.0
        if self._Dm is not None:
            a, b = self._rows["rate"]
            d = limits.force_rate * self.dt / fs
            self.l[a:b], self.u[a:b] = -d, d
        if ns:
            a, b = self._rows["soft_hi"]
            self.u[a:b] = 1.0
            a, b = self._rows["soft_lo"]
            self.l[a:b] = -1.0
            a, b = self._rows["slack"]
            self.l[a:b] = 0.0
        self._nprev = max(pm.samples.values())
        self._solver = None
        self.reset()

    # ------------------------------------------------------------------ QP
    def reset(self, force=None) -> None:
        """Start again: a fresh solver (factorised once) and the last force ``force``.

        Parameters
        ----------
        force : array_like, optional
            Force applied before the first step [N] (default zero).
        """
        osqp = _osqp()
        s = osqp.OSQP()
        s.setup(self._Hqp, self.q0.copy(), self._A, self.l.copy(), self.u.copy(),
                verbose=False, eps_abs=self.eps, eps_rel=self.eps, max_iter=self.max_iter,
                polishing=False, warm_starting=True,
                # termination checked at every iteration: a warm-started step with no limit
                # active stops after one (every fifth: never before five)
                check_termination=1,
                adaptive_rho_interval=25)  # fixed, not timing-based: reproducible runs
        self._solver = s
        # the bounds' infinities as OSQP's (what its update() would clip them to every step)
        inf = float(s.constant("OSQP_INFTY"))
        np.clip(self.l, -inf, inf, out=self.l)
        np.clip(self.u, -inf, inf, out=self.u)
        # every step: the compiled solver's own vector update and solve (osqp's Python
        # solve() also copies its whole info record into a namespace, about as long as
        # the solve itself here); the public calls where the extension is not there
        ext = getattr(s, "_solver", None)
        self._ext = ext if all(hasattr(ext, a) for a in ("update_data_vec", "solve", "info",
                                                          "solution")) else None
        self.last_force = np.zeros(self.m) if force is None else np.asarray(force, float)
        self._plan = None
        self._osqp_solved = osqp.SolverStatus.OSQP_SOLVED

    def step(self, x_dev: np.ndarray, slots: np.ndarray, heights: np.ndarray):
        """One sample: the force to apply now.

        Parameters
        ----------
        x_dev : numpy.ndarray
            ``x̃``: the plant state's deviation from the road's static equilibrium (n,).
        slots : numpy.ndarray
            Register contents (previewed slopes) [m/s], as
            :meth:`~suspctl.design.preview.PreviewModel.slot_values`.
        heights : numpy.ndarray
            Road heights under the wheels now (nr,) [m].

        Returns
        -------
        force : numpy.ndarray
            The force to apply (m,) [N].
        record : dict
            ``solve_s`` (wall seconds of the bounds' update and the solve), ``cpu_s``
            (the same in this thread's CPU seconds: what a loaded machine does not
            inflate), ``iterations``, ``status``, and ``fallback`` (None, or what was applied
            instead and why).
        """
        m, Np, fs = self.m, self.Np, self.fs
        pm = self.design.model
        lim = self.limits
        t0, c0 = time.perf_counter(), time.thread_time()
        z0 = np.concatenate([x_dev, slots])
        fz = self.Fz @ z0  # the LQR's forces along the prediction, / fs
        l, u = self.l, self.u
        a, b = self._rows["force"]
        l[a:b], u[a:b] = -1.0 - fz, 1.0 - fz
        if self._Dm is not None:
            a, b = self._rows["rate"]
            dk = fz.copy()  # = Dm @ fz: each move less the one before
            dk[m:] -= fz[:-m]
            dk[:m] -= self.last_force / fs
            d = lim.force_rate * self.dt / fs
            l[a:b], u[a:b] = -d - dk, d - dk
        if "soft_hi" in self._rows:
            V = np.zeros((Np + 1, self.nr))
            c, i = pm._slot_index
            V[i, c] = slots  # the preview is at most the horizon (checked at set-up)
            r = heights + self.dt * np.cumsum(V[:Np], axis=0)  # r_{j}, j = 1..Np
            kk = self.soft_steps
            g = (r[kk - 1] @ self.Cg.T + V[kk] @ self.Cv.T).reshape(-1) + self.Sz @ z0
            a, b = self._rows["soft_hi"]
            u[a:b] = 1.0 - g
            a, b = self._rows["soft_lo"]
            l[a:b] = -1.0 - g
        if self._ext is not None:
            self._ext.update_data_vec(q=None, l=l, u=u)
            self._ext.solve()
            info, x = self._ext.info, self._ext.solution.x
        else:
            self._solver.update(l=l, u=u)
            res = self._solver.solve(raise_error=False)
            info, x = res.info, res.x
        dt_solve = time.perf_counter() - t0
        cpu_solve = time.thread_time() - c0
        status = info.status
        record = {"solve_s": dt_solve, "cpu_s": cpu_solve, "iterations": int(info.iter),
                  "status": status, "fallback": None}
        if info.status_val == self._osqp_solved and x is not None and np.all(np.isfinite(x)):
            plan = ((self.Fc @ x[:self.nc] + fz) * fs).reshape(Np, m)
            force = plan[0]
            self._plan = plan
        else:
            if self._plan is not None and len(self._plan) > 1:
                force = self._plan[1]
                self._plan = self._plan[1:]
                record["fallback"] = "previous plan's next move"
            else:
                force = fz[:m] * fs
                if lim.force_rate is not None:
                    d = lim.force_rate * self.dt
                    force = np.clip(force, self.last_force - d, self.last_force + d)
                self._plan = None
                record["fallback"] = "preview LQR clipped to the hard limits"
        if lim.force_rate is not None:  # a fallback keeps the hard limits too
            d = lim.force_rate * self.dt
            force = np.clip(force, self.last_force - d, self.last_force + d)
        force = np.clip(force, -lim.force, lim.force)
        self.last_force = force
        return force, record

    # ------------------------------------------------------------ simulation
    def simulate(self, road, t, substeps: int = 1, **road_kwargs) -> MpcResponse:
        """Closed loop on the linear car: the exact discrete plant at ``dt``, or at
        ``dt / substeps`` on the road itself with the MPC sampled
        (:func:`~suspctl.design.preview.simulate_sampled`).

        Parameters
        ----------
        road : Profile or dict
            Road profile (with ``road_kwargs``) or ``{road: samples}`` under the wheels.
        t : numpy.ndarray
            Times [s], spaced by ``dt``.
        substeps : int
            Plant steps per controller sample (outputs at every plant step).
        **road_kwargs
            ``speed`` [m/s], ``wheelbase`` [m]... of :func:`suspctl.roads.road_inputs`.

        Returns
        -------
        MpcResponse
        """
        self.reset()
        res = simulate_sampled(self.design, self.step, road, t, substeps, **road_kwargs)
        return replace(res, name="mpc")

    def simulate_nonlinear(self, params, road, t, limits, substeps: int = 10,
                           fine: bool = False, **road_kwargs) -> MpcResponse:
        """Closed loop on the nonlinear car of :mod:`suspctl.nonlinear` (tyre lift-off,
        travel stops): the MPC sees the true plant state at each sample and its force is
        held over the sample, integrated in ``substeps`` exact steps per sample.

        Parameters
        ----------
        params : parameter set
            The car the design was made for.
        road : Profile or dict
            Road profile (with ``road_kwargs``) or ``{road: samples}``.
        t : numpy.ndarray
            Times [s], spaced by ``dt``.
        limits : suspctl.nonlinear.Limits
            Lift-off and stops; the actuator limits are the MPC's own (``force_limit``,
            ``force_rate_limit``, ``bandwidth_hz`` and damper bounds are refused).
        substeps : int
            Integration steps per controller sample.
        fine : bool
            Record the outputs at every integration step (``(T - 1) substeps + 1``
            times), not only at the samples.
        **road_kwargs
            ``speed`` [m/s], ``wheelbase`` [m]...

        Returns
        -------
        MpcResponse
            The nonlinear car's outputs (``tyre_force_total_<c>``, ``contact_<c>``...)
            at the samples (``fine``: at every integration step, on the road profile itself
            there, not linear between the samples; ``inputs`` those heights;
            ``before_update`` the outputs at each sample with the force held until then,
            its first column zero: nothing was held before the first sample).
        """
        from ...errors import SolverError
        from ...nonlinear import assemble
        from ...nonlinear.forces import force_law
        from ..result import finish, static_controller

        if limits.force_limit is not None or limits.force_rate_limit is not None \
                or limits.bandwidth_hz is not None or limits.damper_bounds is not None:
            raise ValueError("the MPC holds the actuator limits itself (MpcLimits); give the "
                             "nonlinear car only lift-off and stops (Limits(lift_off=..., "
                             "compression_stop=..., rebound_stop=...))")
        d = self.design
        pm = d.model
        plant = d.plant
        sensor = d.sensors[0]
        dummy = finish("mpc_force", plant,
                       static_controller(np.zeros((self.m, 1)), [sensor], list(pm.forces),
                                         "mpc_force"), {})
        sysm = assemble(params, limits, dummy)
        law = force_law(sysm)
        t = np.asarray(t, float)
        R = d.road_samples(road, t, **road_kwargs)
        T = t.size
        h = self.dt / substeps
        if fine:
            from .simulate import fine_road

            Rf = fine_road(d, road, t, substeps, R, **road_kwargs)[1]
        Az, Bw = sysm.Az[0], sysm.Bw[0]
        Ad, Bd0, Bd1 = discretise(Az, Bw, h, "foh")
        cols, nsl = sysm.cols, sysm.nu_slice
        rd = sysm.road_inputs
        order = [list(pm.roads).index(r) for r in rd]
        Sz, Sw = sysm.Sz[0], sysm.Sw[0]
        Gn = Sz @ Bd1[:, nsl] + Sw[:, nsl]
        off = nsl.start
        dl = slice(cols["delta"].start - off, cols["delta"].stop - off)
        A, B = np.asarray(plant.A, float), np.asarray(plant.B, float)
        ri = [plant.input_labels.index(r) for r in pm.roads]
        G = np.linalg.solve(A, B[:, ri])
        nxp = sysm.n_plant
        z = np.zeros(sysm.nz)
        z[:nxp] = -G @ R[:, 0]
        nu = np.zeros(nsl.stop - nsl.start)
        self.reset()
        names = list(sysm.output_names)
        corners = sysm.corners
        extra = [signal_name("tyre_force_total", c) for c in corners] + \
            [signal_name("contact", c) for c in corners]
        every = substeps if fine else 1
        nrec = (T - 1) * every + 1
        Y = np.zeros((len(names) + len(extra), nrec))
        Rrec = np.zeros((len(pm.roads), nrec))
        Yb = np.zeros((Y.shape[0], T if fine else 0))  # fine: outputs before each update
        times, cpus, iters, events = np.zeros(T), np.zeros(T), np.zeros(T, int), []
        tyre_rows = sysm.srows["tyre_element"]

        def w_of(r_node, slope, nu_):
            w = np.zeros(sysm.nw)
            w[cols["road"]] = r_node[order]
            if cols["slope"].stop > cols["slope"].start:
                w[cols["slope"]] = slope[order]
            w[nsl] = nu_
            return w

        def solve(s0, guess, F, when, Gm=Gn):
            cur = guess
            for _ in range(60):
                new = law((s0 + Gm @ cur)[None])[0]
                new[dl] = F
                err = np.abs(new - cur).max()
                cur = new
                if err <= 1e-9 * (1.0 + np.abs(cur).max()):
                    return cur
            raise SolverError(f"the limit forces did not converge at t = {when:.6g} s; use "
                              "more substeps")

        def record(j, z_, w_, r_, Y=Y, Rrec=Rrec):
            Y[:len(names), j] = sysm.Yz[0] @ z_ + sysm.Yw[0] @ w_
            f_e = (Sz @ z_ + Sw @ w_)[tyre_rows]
            total = sysm.loads[0] - f_e
            if limits.lift_off:
                total = np.maximum(total, 0.0)
            nc = len(corners)
            Y[len(names):len(names) + nc, j] = total
            Y[len(names) + nc:, j] = (sysm.loads[0] - f_e > 0).astype(float)
            if Rrec is not None:
                Rrec[:, j] = r_

        for k in range(T):
            x = z[:nxp]
            F, rec = self.step(x + G @ R[:, k], pm.slot_values(R, k), R[:, k])
            times[k], cpus[k], iters[k] = rec["solve_s"], rec["cpu_s"], rec["iterations"]
            if rec["fallback"]:
                events.append({"t": float(t[k]), "status": rec["status"],
                               "applied": F.tolist(), "fallback": rec["fallback"]})
            nu[dl] = F
            slope = (R[:, k + 1] - R[:, k]) / self.dt
            if fine:
                slope = (Rf[:, k * substeps + 1] - Rf[:, k * substeps]) / h
            w_now = w_of(R[:, k], slope, nu)
            # the road slope changes at the sample: the tyre (damping) and stop forces
            # start from the state and the new slope
            w0 = w_of(R[:, k], slope, 0 * nu)
            nu = solve(Sz @ z + Sw @ w0, nu, F, t[k], Sw[:, nsl])
            # outputs at the sample (force held from now)
            w_now = w_of(R[:, k], slope, nu)
            record(k * every, z, w_now, R[:, k])
            for i in range(substeps):
                if fine:  # the road itself at the steps: its slope changes at each
                    ra, rb = Rf[:, k * substeps + i], Rf[:, k * substeps + i + 1]
                    slope = (rb - ra) / h
                    nu = solve(Sz @ z + Sw @ w_of(ra, slope, 0 * nu), nu, F, t[k],
                               Sw[:, nsl])
                else:
                    ra = R[:, k] + (i / substeps) * (R[:, k + 1] - R[:, k])
                    rb = R[:, k] + ((i + 1) / substeps) * (R[:, k + 1] - R[:, k])
                wa, wb = w_of(ra, slope, nu), w_of(rb, slope, 0 * nu)
                base = Ad @ z + Bd0 @ wa + Bd1 @ wb
                nu_end = solve(Sz @ base + Sw @ wb, nu, F, t[k] + (i + 1) * h)
                z = base + Bd1[:, nsl] @ nu_end
                nu = nu_end
                if fine and i < substeps - 1 and k < T - 1:
                    record(k * every + i + 1, z, w_of(rb, slope, nu), rb)
                elif fine and k < T - 1:  # the next sample's left limit (force still held)
                    record(k + 1, z, w_of(rb, slope, nu), rb, Y=Yb, Rrec=None)
            if not np.all(np.isfinite(z)) or np.abs(z[:nxp]).max() > 1e3:
                from ...errors import SimulationDivergedError

                raise SimulationDivergedError(f"the MPC on the nonlinear car diverged at "
                                              f"t = {t[k]:.6g} s")
        tr = t[0] + (self.dt / every) * np.arange(nrec) if fine else t
        return MpcResponse(tr, Y, tuple(names) + tuple(extra), Rrec, tuple(pm.roads),
                           "mpc_nonlinear", z[:nxp], solve_times=times, cpu_times=cpus, iterations=iters,
                           events=events, before_update=Yb)


def preview_mpc(model, weights: dict, force_weight, dt: float, horizon: float,
                limits: MpcLimits, *, preview_time: float | None = None,
                preview_distance: float | None = None, speed: float | None = None,
                mode: str = "lookahead", eps: float = 1e-4, max_iter: int = 4000,
                soft_dense: int | None = None, soft_stride: int = 1) -> PreviewMpc:
    """A constrained preview MPC of a car (module docstring).

    Parameters
    ----------
    model : CarModel
        The car (displacement road input).
    weights : dict
        ``{output: weight}`` [1/(unit)²] (as the preview LQR).
    force_weight : float or dict
        Weight on each actuator force [1/N²].
    dt : float
        Sample time [s].
    horizon : float
        Prediction horizon [s], at least the preview.
    limits : MpcLimits
        Hard actuator and soft car limits.
    preview_time, preview_distance, speed, mode
        The preview, as :func:`~suspctl.design.preview.preview_lqr_design`.
    eps : float
        OSQP tolerance.
    max_iter : int
        OSQP iteration limit per step.
    soft_dense, soft_stride : int
        Where the soft limits are imposed along the horizon (see :class:`PreviewMpc`).

    Returns
    -------
    PreviewMpc
        Its ``design`` is the preview LQR it reduces to with no limit active.
    """
    start = time.perf_counter()
    design = preview_lqr_design(model, weights, force_weight, dt, preview_time=preview_time,
                                preview_distance=preview_distance, speed=speed, mode=mode,
                                name="mpc_terminal")
    params = getattr(model, "params", None) if not hasattr(model, "A") else None
    mpc = PreviewMpc(design, horizon, limits, params=params, eps=eps, max_iter=max_iter,
                     soft_dense=soft_dense, soft_stride=soft_stride)
    mpc.timings = {"wall_s": time.perf_counter() - start}
    return mpc
