"""The twin's normal curves: those of :mod:`gaitscope.gait.reference` (Schwartz et al. 2008)."""

from gaitscope.gait.reference import (
    COMPONENTS,
    SPEED_CLASSES,
    fourier_eval,
    normative_mean,
    normative_sd,
)

__all__ = ["COMPONENTS", "SPEED_CLASSES", "fourier_eval", "normative_mean", "normative_sd"]
