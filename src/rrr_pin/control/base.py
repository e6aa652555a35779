"""The controller protocol shared by CTC, hybrid SMC and the NN gain-tuned controller."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInput, as_vector


def diagonal_gain(name: str, value, allow_zero: bool = False) -> np.ndarray:
    """Return a gain as a fresh (3,) array (a scalar is repeated), validated finite and > 0
    (>= 0 with `allow_zero`)."""
    try:
        gain = np.array(np.broadcast_to(np.asarray(value, dtype=float), (3,)))
    except (TypeError, ValueError):
        raise InvalidInput(name, value, "a finite scalar or 3 finite values") from None
    if not np.all(np.isfinite(gain)):
        raise InvalidInput(name, value, "a finite scalar or 3 finite values")
    if np.any(gain < 0) or (not allow_zero and np.any(gain == 0)):
        raise InvalidInput(name, value, "positive values" if not allow_zero else ">= 0")
    return gain


def scalar_gain(name: str, value, allow_zero: bool = False) -> float:
    """Return a scalar gain as a float, validated finite and > 0 (>= 0 with `allow_zero`);
    a vector is refused rather than cut to its first entry."""
    if np.ndim(value) != 0:
        raise InvalidInput(name, value, "a single finite number (one value for all joints)")
    return float(diagonal_gain(name, value, allow_zero)[0])


class Gain:
    """A controller gain stored in the controller's law vector `_law` (the layout the compiled
    laws read, `rrr_pin.fast.kernels.LAW_CTC`), so the fast path passes one array with no per-step
    copying. Reading gives a copy ((3,) array, or a float when `size` is 1); assigning
    validates (`diagonal_gain` / `scalar_gain`)."""

    def __init__(self, start: int, size: int = 3, allow_zero: bool = False):
        self.start, self.size, self.allow_zero = start, size, allow_zero

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        values = obj._law[self.start:self.start + self.size]
        return values.copy() if self.size == 3 else float(values[0])

    def __set__(self, obj, value):
        check = diagonal_gain if self.size == 3 else scalar_gain
        obj._law[self.start:self.start + self.size] = check(self.name, value, self.allow_zero)


class Controller:
    """A joint-space tracking controller built on the model it believes in.

    Subclasses implement `_command`; `compute` is the call the simulator makes once per
    control step (or at every integration stage in continuous mode), and `update` runs once
    per control step after it, for controllers that adapt (the NN tuner).

    Attributes:
        model: the `Robot` whose M_hat and h_hat the law uses (may differ from the plant).
        name: short label for reports ("ctc", "smc", "nn").
    """

    name = "controller"
    law_size = 0
    """Length of the gains vector `_law` of the compiled law (see `Gain`)."""

    def __init__(self, model):
        self.model = model
        self._pose = model.params.nominal_pose
        self._law = np.zeros(self.law_size)

    def reset(self, pose=None) -> None:
        """Forget internal state; `pose` is the warm start of the model's FK [m, m, rad]."""
        self._pose = self.model.params.nominal_pose if pose is None else as_vector("pose", pose, 3)

    def terms(self, q_active, dq_active):
        """Return the model's (M_hat (3, 3) [kg m^2], h_hat (3,) [N m]) at the measured state
        (q_active [rad], dq_active [rad/s]), its FK warm-started from the last pose."""
        M_hat, h_hat, self._pose = self.model.terms(q_active, dq_active, self._pose)
        return M_hat, h_hat

    def compute(self, q_active, dq_active, q_d, dq_d, ddq_d) -> np.ndarray:
        """Return the actuator torques (3,) [N m] for the measured state (q_active [rad],
        dq_active [rad/s]) and the reference (q_d [rad], dq_d [rad/s], ddq_d [rad/s^2]).

        Runs the law fused into the model's compiled fast path (`rrr_pin.fast.terms`), the
        same numbers as `generic_compute` to rounding; anything unusual there (lists,
        non-finite input, a singular state, overflow) goes to `generic_compute`, which
        validates and raises the proper error."""
        fast = getattr(self.model, "_fast_path", None) if self.law_size else None
        law = getattr(fast(), "control_law", None) if fast is not None else None
        if law is not None:
            result = law(self.name, self._law, q_active, dq_active, self._pose, q_d, dq_d,
                         ddq_d)
            if result is not None:
                tau, self._pose = result
                return tau
        return self.generic_compute(q_active, dq_active, q_d, dq_d, ddq_d)

    def generic_compute(self, q_active, dq_active, q_d, dq_d, ddq_d) -> np.ndarray:
        """Return the torques of `compute` through the readable numpy law: the model's
        `terms` and `_command`, tau = M_hat q'' + h_hat [N m]."""
        q_active = as_vector("q_active", q_active, 3)
        dq_active = as_vector("dq_active", dq_active, 3)
        e = as_vector("q_d", q_d, 3) - q_active
        de = as_vector("dq_d", dq_d, 3) - dq_active
        M_hat, h_hat = self.terms(q_active, dq_active)
        tau = M_hat @ self._command(e, de, as_vector("ddq_d", ddq_d, 3)) + h_hat
        if not np.all(np.isfinite(tau)):
            raise InvalidInput("tau", tau, "finite torques: the gains or the errors are too "
                               "large, the control law overflowed")
        return tau

    def _command(self, e, de, ddq_d) -> np.ndarray:
        """Return the commanded joint acceleration q'' [rad/s^2]."""
        raise NotImplementedError

    def update(self, q_active, dq_active, q_d, dq_d, dt: float) -> None:
        """Adapt internal gains after a control step of `dt` [s]; default: nothing."""

    @property
    def gains(self) -> dict[str, np.ndarray]:
        """Current K_p [1/s^2] and K_v [1/s], each (3,) (copies); every law vector starts
        with them. Empty for a controller without a law vector."""
        if not self.law_size:
            return {}
        return {"kp": self._law[0:3].copy(), "kv": self._law[3:6].copy()}
