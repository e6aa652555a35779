"""Torque disturbances at the actuated joints, one row per control instant [N m]."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import as_scalar, as_vector


@dataclass(frozen=True)
class GaussianDisturbance:
    """White Gaussian torque noise, clipped to |D| <= limit, redrawn every control step.

    Attributes:
        std: standard deviation [N m]. limit: clip bound [N m] (paper: 1 N m).
    """

    std: float = 1.0 / 3.0
    limit: float = 1.0
    name = "gaussian"

    def __post_init__(self):
        as_scalar("std", self.std, minimum=0.0, unit="N m")
        as_scalar("limit", self.limit, above=0.0, unit="N m")

    def sequence(self, times: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return np.clip(rng.normal(0.0, self.std, (len(times), 3)), -self.limit, self.limit)


@dataclass(frozen=True)
class ConstantDisturbance:
    """A constant torque at each actuated joint [N m]."""

    value: tuple[float, float, float] = (0.5, 0.5, 0.5)
    name = "constant"

    def __post_init__(self):
        as_vector("value", self.value, 3)

    def sequence(self, times, rng):
        return np.tile(np.asarray(self.value, dtype=float), (len(times), 1))


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """amplitude sin(2 pi frequency t + phase) per joint: [N m], [Hz], [rad]."""

    amplitude: tuple[float, float, float] = (0.5, 0.5, 0.5)
    frequency: float = 1.0
    phase: tuple[float, float, float] = (0.0, 2.0944, 4.1888)
    name = "sinusoidal"

    def __post_init__(self):
        as_vector("amplitude", self.amplitude, 3)
        as_scalar("frequency", self.frequency, minimum=0.0, unit="Hz")
        as_vector("phase", self.phase, 3)

    def sequence(self, times, rng):
        angle = 2 * math.pi * self.frequency * np.asarray(times)[:, None] + np.asarray(self.phase)
        return np.asarray(self.amplitude) * np.sin(angle)


DISTURBANCES = {"none": None, "gaussian": GaussianDisturbance(),
                "constant": ConstantDisturbance(), "sinusoidal": SinusoidalDisturbance()}
"""Disturbance models by their CLI name."""
