"""Nonlinear PD computed torque with one-neuron online gain tuning, paper eqs. (13)-(20)."""

from __future__ import annotations

import numpy as np

from ..errors import GainOverflow, as_vector
from .base import Controller, Gain, diagonal_gain


def sigmoid_output(x: np.ndarray, yg: float) -> np.ndarray:
    """Return f(x) of eq. (15): Psi (1 - e^-Z) / (1 + e^-Z), Psi = 2 / Y_g, Z = 2 x Y_g.

    Equal to (2 / Y_g) tanh(Y_g x), written that way so that large |x| cannot overflow; its
    magnitude is below Psi = 2 / Y_g and its slope at 0 is 2.
    """
    return (2.0 / yg) * np.tanh(yg * x)


def sigmoid_slope_factor(x: np.ndarray, yg: float) -> np.ndarray:
    """Return 4 e^-Z / (1 + e^-Z)^2 of eq. (20), i.e. 1 / cosh(Y_g x)^2, in (0, 1]."""
    return 1.0 / np.cosh(np.clip(yg * x, -350.0, 350.0)) ** 2


PAPER_INITIAL_GAINS = {False: {"kp0": 800.0, "kv0": 50.0}, True: {"kp0": 500.0, "kv0": 50.0}}
"""The paper's initial K_p [1/s^2], K_v [1/s] of the NN controller, by whether the run is
disturbed (section 4: 800 / 50 without disturbance, 500 / 50 with)."""


def paper_initial_gains(disturbed: bool) -> dict[str, float]:
    """Return the paper's {"kp0", "kv0"} for an undisturbed or a disturbed run (a copy)."""
    return dict(PAPER_INITIAL_GAINS[bool(disturbed)])


class NeuralGainTuning(Controller):
    """The paper's proposed controller: tau = M_hat (ddq_d + f(x)) + h_hat with
    x_i = K_pi e_i + K_vi de_i and gains tuned online by one neuron per joint.

    .. math::

        K_{p,i} \\leftarrow K_{p,i} + \\mu_p e_i^2 \\sigma_i, \\qquad
        K_{v,i} \\leftarrow K_{v,i} + \\mu_v e_i \\dot e_i \\sigma_i, \\qquad
        \\sigma_i = \\frac{4 e^{-Z_i}}{(1 + e^{-Z_i})^2}

    How we read the paper where it is ambiguous:

    - (13)-(14): the neuron's input is x_i = K_pi e_i + K_vi e'_i (the PD part of (13)); its
      output f(x_i) replaces that PD part, and q''_d is added outside: q'' = q''_d + f(x).
    - (15) as printed: Z = 2 x Y_g, so f(x) = (2/Y_g) tanh(Y_g x) has slope 2 at the origin
      (the small-error gains act doubled) and saturates at Psi = 2 / Y_g.
    - (18)-(20) are discrete: the gains change by Delta K once per control step, with no dt
      (so the adaptation speed is tied to the control rate; the paper's mu were tuned with
      that reading). Set `per_second=True` to use mu as rates [1/s] instead (Delta K x dt).
    - The update uses the error measured at the step, after the torque has been computed.

    Args:
        model: the `Robot` the law believes in.
        kp0, kv0: initial gains (paper 800 and 50 without disturbance, 500 and 50 with).
        mu_p, mu_v: tuning speeds, scalars (paper 50000, 100).
        yg: sigmoid shape Y_g, a scalar (paper 0.01).

    Raises:
        GainOverflow (from `update`): the gain update (18)-(20) overflowed.
        per_second: see above.
    """

    name = "nn"
    law_size = 10
    kp, kv = Gain(0), Gain(3)
    mu_p, mu_v = Gain(6, size=1, allow_zero=True), Gain(7, size=1, allow_zero=True)
    yg = Gain(8, size=1)

    def __init__(self, model, kp0=800.0, kv0=50.0, mu_p=50000.0, mu_v=100.0, yg=0.01,
                 per_second=False):
        super().__init__(model)
        self.kp0 = diagonal_gain("kp0", kp0)
        self.kv0 = diagonal_gain("kv0", kv0)
        self.mu_p, self.mu_v, self.yg = mu_p, mu_v, yg
        self._law[9] = 1.0  # the compiled law's update scale (unused by compute)
        self.per_second = bool(per_second)
        self.kp, self.kv = self.kp0, self.kv0

    def reset(self, pose=None):
        super().reset(pose)
        self.kp, self.kv = self.kp0, self.kv0

    def _command(self, e, de, ddq_d):
        return ddq_d + sigmoid_output(self.kp * e + self.kv * de, self.yg)

    def update(self, q_active, dq_active, q_d, dq_d, dt):
        e = as_vector("q_d", q_d, 3) - as_vector("q_active", q_active, 3)
        de = as_vector("dq_d", dq_d, 3) - as_vector("dq_active", dq_active, 3)
        slope = sigmoid_slope_factor(self.kp * e + self.kv * de, self.yg)
        scale = dt if self.per_second else 1.0
        kp = self.kp + scale * self.mu_p * e * e * slope
        kv = self.kv + scale * self.mu_v * e * de * slope
        if not (np.all(np.isfinite(kp)) and np.all(np.isfinite(kv))):
            raise GainOverflow(self.name, self.kp, self.kv, e, de)
        # written as they come: (19) may shrink K_v, which assignment would refuse below 0
        self._law[0:3], self._law[3:6] = kp, kv
