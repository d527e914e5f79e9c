"""Cascade stability augmentation (SAS) with its input-decoupling transformations.

The input-decoupling transformations (IDT) turn modal forces into corner forces.
"""
from .cascade import (
    GAINS_003,
    SasGains,
    pd_cascade,
    sas_controller,
    sas_design,
)
from .idt import (
    IDT,
    idt_for,
    idt_full,
    idt_pitch,
    idt_roll,
)

__all__ = [
    "SasGains",
    "GAINS_003",
    "sas_controller",
    "sas_design",
    "pd_cascade",
    "IDT",
    "idt_pitch",
    "idt_roll",
    "idt_full",
    "idt_for",
]
