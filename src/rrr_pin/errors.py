"""One exception hierarchy for rrr_pin; every error carries the data that caused it."""

from __future__ import annotations

import numpy as np


class RrrPinError(Exception):
    """Base class of every error raised on purpose by rrr_pin."""


class InvalidInput(RrrPinError, ValueError):
    """An argument has the wrong shape, type or a non-finite value.

    Attributes:
        name: name of the offending argument.
        value: what was given.
    """

    def __init__(self, name: str, value, expected: str):
        self.name = name
        self.value = value
        super().__init__(f"{name}: expected {expected}, got {_short(value)}")


class UnreachablePose(RrrPinError, ValueError):
    """A platform pose that a limb cannot reach.

    Attributes:
        pose: the requested pose (x [m], y [m], phi [rad]).
        limb: limb index, 1-based as in the paper.
        distance: distance from the base joint A_i to the platform vertex B_i [m].
        allowed: closed interval [|l1 - l2|, l1 + l2] of reachable distances [m].
    """

    def __init__(self, pose, limb: int, distance: float, allowed: tuple[float, float], hint=""):
        self.pose = np.array(pose, dtype=float)
        self.limb = limb
        self.distance = float(distance)
        self.allowed = (float(allowed[0]), float(allowed[1]))
        lo, hi = self.allowed
        by = lo - distance if distance < lo else distance - hi
        super().__init__(
            f"pose {_short(self.pose)} is unreachable: limb {limb} needs |A{limb}B{limb}| = "
            f"{distance:.6g} m, outside the allowed interval [{lo:.6g}, {hi:.6g}] m "
            f"(by {by:.3g} m){hint}"
        )


class SingularConfiguration(RrrPinError, RuntimeError):
    """The mechanism is at (or numerically too close to) a singularity.

    Attributes:
        kind: "parallel" (platform gains a freedom with the actuators locked: the
            passive-coordinate Jacobian J_u is singular) or "serial" (a limb is
            stretched or folded: the actuated joints lose a direction).
        measure: the dimensionless measure that fell below the threshold.
        threshold: the threshold it was compared with.
        q_active: actuated angles [rad] where it happened.
    """

    def __init__(self, kind: str, measure: float, threshold: float, q_active=None, where=""):
        self.kind = kind
        self.measure = float(measure)
        self.threshold = float(threshold)
        self.q_active = None if q_active is None else np.array(q_active, dtype=float)
        at = "" if q_active is None else f" at q_active = {_short(self.q_active)} rad"
        super().__init__(
            f"{kind} singularity{at}{where}: measure {self.measure:.3g} is below the "
            f"threshold {self.threshold:.3g}"
        )


class ForwardKinematicsError(RrrPinError, RuntimeError):
    """Newton's forward kinematics did not converge.

    Attributes:
        q_active: actuated angles [rad].
        guess: the starting pose.
        iterations: iterations done.
        residual: closure residual at the last iterate [m^2].
    """

    def __init__(self, q_active, guess, iterations: int, residual: float):
        self.q_active = np.array(q_active, dtype=float)
        self.guess = np.array(guess, dtype=float)
        self.iterations = iterations
        self.residual = float(residual)
        super().__init__(
            f"forward kinematics did not converge for q_active = {_short(self.q_active)} rad "
            f"from guess {_short(self.guess)} after {iterations} iterations (residual "
            f"{self.residual:.3g}); the angles may admit no assembly, or give a pose hint "
            f"closer to the intended assembly mode"
        )


class GainOverflow(RrrPinError, RuntimeError):
    """An adaptive controller's gain update overflowed (non-finite gains).

    Attributes:
        controller: the controller's name ("nn").
        kp, kv: the gains before the update (3,) [1/s^2], [1/s].
        e, de: the tracking error and its rate at the step (3,) [rad], [rad/s].
    """

    def __init__(self, controller: str, kp, kv, e, de):
        self.controller = controller
        self.kp, self.kv = np.array(kp, dtype=float), np.array(kv, dtype=float)
        self.e, self.de = np.array(e, dtype=float), np.array(de, dtype=float)
        super().__init__(
            f"{controller} gain update overflowed from kp = {_short(self.kp)}, kv = "
            f"{_short(self.kv)} with e = {_short(self.e)} rad, de = {_short(self.de)} rad/s: "
            f"lower mu_p / mu_v or the tracking error"
        )


def _short(value) -> str:
    if value is None or isinstance(value, (str, bytes)):
        return repr(value)[:80]
    try:
        return np.array2string(np.asarray(value, dtype=float), precision=6, separator=", ")
    except (TypeError, ValueError):
        return repr(value)[:80]


def as_vector(name: str, value, size: int) -> np.ndarray:
    """Return `value` as a fresh finite float vector of length `size`, or raise InvalidInput."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(name, value, f"{size} finite numbers") from None
    if array.shape != (size,):
        raise InvalidInput(name, value, f"shape ({size},), not {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInput(name, value, f"{size} finite numbers (no NaN or inf)")
    return array
