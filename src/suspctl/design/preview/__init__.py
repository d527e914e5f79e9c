"""Designs that see the road ahead: a preview LQR and a constrained preview MPC.

They are the discrete preview LQR (:mod:`.lq`) and the constrained preview MPC on the
same model (:mod:`.mpc`).
"""
from .lq import (
    PREVIEW_MODES,
    PreviewDesign,
    PreviewModel,
    check_sample_time,
    preview_lqr_design,
    preview_model,
    simulate_sampled,
)
from .mpc import (
    MpcLimits,
    MpcResponse,
    PreviewMpc,
    preview_mpc,
)

__all__ = [
    "PreviewModel",
    "PreviewDesign",
    "preview_model",
    "preview_lqr_design",
    "check_sample_time",
    "PREVIEW_MODES",
    "simulate_sampled",
    "MpcLimits",
    "PreviewMpc",
    "MpcResponse",
    "preview_mpc",
]
