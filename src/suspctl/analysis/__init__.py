"""Analysis of plants and closed loops: modes, metrics, comfort, frequency response."""

from .modes import ModalAnalysis, Mode, modes

__all__ = ["Mode", "ModalAnalysis", "modes"]
