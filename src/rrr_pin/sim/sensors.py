"""Joint sensors as they are: noisy, quantised encoders and velocities taken from them.

The controller sees the measured state, never the plant's: theta_meas = Q_B(theta + n) with
n ~ N(0, measurement_noise^2) drawn from the sensor's own seeded generator and Q_B the
rounding to the encoder grid 2 pi / 2^B [rad]. The velocity is either the plant's own
("raw", an ideal tachometer), the difference (theta_meas,k - theta_meas,k-1) / dt of the
measured angles, or that difference through a first-order low-pass filter of cutoff f_c,

.. math::

    v_k = v_{k-1} + \\alpha (d_k - v_{k-1}), \\qquad
    \\alpha = \\frac{dt}{dt + 1 / (2 \\pi f_c)}.

Difference and filter start from the true initial velocity (the run starts from a known
state), so the first difference is not the jump from nothing to theta_meas,0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput, as_scalar

VELOCITY_SOURCES = ("raw", "difference", "filtered")
"""Where the measured joint velocity comes from (see the module docstring)."""
DEFAULT_CUTOFF = 50.0
"""Default cutoff of the "filtered" velocity [Hz]."""


def encoder_step(bits: int) -> float:
    """Return the grid step 2 pi / 2^bits [rad] of a `bits`-bit absolute encoder."""
    return 2.0 * math.pi / 2.0**bits


def quantise(theta: np.ndarray, bits: int | None) -> np.ndarray:
    """Return theta [rad] rounded to the nearest point of the grid 2 pi / 2^bits (unchanged
    for bits=None); the grid goes on past +-pi, as an encoder that counts turns does."""
    if bits is None:
        return np.asarray(theta, dtype=float)
    step = encoder_step(bits)
    return np.round(np.asarray(theta, dtype=float) / step) * step


@dataclass(frozen=True)
class SensorModel:
    """How the joint angles and velocities the controller sees are measured.

    Attributes:
        measurement_noise: standard deviation of Gaussian noise on each measured theta [rad].
        encoder_bits: None (a continuous reading) or B, theta quantised on 2 pi / 2^B [rad].
        velocity: "raw", "difference" or "filtered" (`VELOCITY_SOURCES`).
        cutoff: cutoff of the "filtered" velocity's low-pass [Hz].
    """

    measurement_noise: float = 0.0
    encoder_bits: int | None = None
    velocity: str = "raw"
    cutoff: float = DEFAULT_CUTOFF

    def __post_init__(self):
        as_scalar("measurement_noise", self.measurement_noise, minimum=0.0, unit="rad")
        if self.encoder_bits is not None:
            as_scalar("encoder_bits", self.encoder_bits, minimum=1, maximum=52, integer=True)
        if self.velocity not in VELOCITY_SOURCES:
            raise InvalidInput("velocity", self.velocity, f"one of {', '.join(VELOCITY_SOURCES)}")
        as_scalar("cutoff", self.cutoff, above=0.0, unit="Hz")

    @property
    def ideal(self) -> bool:
        """True when the controller sees exactly the plant's state."""
        return (self.measurement_noise == 0 and self.encoder_bits is None
                and self.velocity == "raw")

    def sensor(self, dt: float, seed: int) -> JointSensor:
        """Return the running sensor of one run: control period `dt` [s], noise `seed`."""
        return JointSensor(self, dt, seed)


class JointSensor:
    """The state of one run's sensors: its noise generator and the last measurement."""

    def __init__(self, model: SensorModel, dt: float, seed: int):
        self.model, self.dt = model, float(dt)
        # a generator of its own, so that noise on the sensors leaves the disturbance draw
        # (np.random.default_rng(seed)) of the same seed unchanged
        self.rng = np.random.default_rng([int(seed), 0x5E45])
        self.previous: np.ndarray | None = None
        self.velocity: np.ndarray | None = None
        self.alpha = dt / (dt + 1.0 / (2.0 * math.pi * model.cutoff))

    def angles(self, theta: np.ndarray) -> np.ndarray:
        """Return the measured angles [rad] of the plant's theta [rad]."""
        noisy = np.asarray(theta, dtype=float)
        if self.model.measurement_noise > 0:
            noisy = noisy + self.rng.normal(0.0, self.model.measurement_noise, noisy.shape)
        return quantise(noisy, self.model.encoder_bits)

    def measure(self, theta: np.ndarray, dtheta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (theta_meas [rad], dtheta_meas [rad/s]) at one control instant, from the
        plant's theta [rad] and dtheta [rad/s]; call once per control step, in order."""
        measured = self.angles(theta)
        source = self.model.velocity
        if source == "raw":
            velocity = np.array(dtheta, dtype=float)
        elif self.previous is None:
            velocity = np.array(dtheta, dtype=float)
        else:
            difference = (measured - self.previous) / self.dt
            velocity = difference if source == "difference" else (
                self.velocity + self.alpha * (difference - self.velocity))
        self.previous, self.velocity = measured, velocity
        return measured, velocity.copy()
