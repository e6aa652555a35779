"""Tracking, torque and timing metrics of a `SimulationResult`."""

from __future__ import annotations

import numpy as np

from ..conventions import wrap_angle
from ..errors import as_scalar

SETTLING_TIME = 1.0
"""Default start [s] of the 'after settling' window for the max-error metric."""
CONVERGENCE_FRACTION = 0.05
"""`convergence_time_s` is when the largest joint error last exceeds this fraction of its
peak over the run [s]."""


def _rms(a, axis=None):
    return np.sqrt(np.mean(np.square(a), axis=axis))


def _json_ready(value):
    """NaN and inf become None (JSON null), in floats and in lists of floats."""
    if isinstance(value, list):
        return [_json_ready(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _nan_statistic(function, values, *args):
    """function(values[finite], *args) as a float; NaN when no value is finite."""
    finite = values[np.isfinite(values)]
    return float(function(finite, *args)) if len(finite) else float("nan")


def _convergence_time(time, e) -> float:
    """When the largest joint error last exceeds CONVERGENCE_FRACTION of its peak [s]."""
    worst = np.max(np.abs(e), axis=1)
    above = np.nonzero(worst > CONVERGENCE_FRACTION * worst.max())[0]
    return float(time[min(above[-1] + 1, len(time) - 1)]) if len(above) else 0.0


def metrics(result, settling_time: float = SETTLING_TIME, scenario: str = "") -> dict:
    """Return a flat dict of metrics (JSON-ready floats and lists; an undefined value,
    NaN, is None so that ``json.dumps(..., allow_nan=False)`` works).

    Joint errors are e = q_d - q_a [rad]; the pose error is the Euclidean distance of the
    platform centre from its desired position [m] (orientation error separately [rad],
    wrapped to [-pi, pi) so that a 2 pi offset is no error).
    The paper's "average percentage error" of joint i is read as
    100 mean_t |e_i| / mean_t |q_d,i| [%] (None if q_d,i is identically zero); that
    depends on where theta = 0 is, so `average_percentage_error_of_range` gives
    100 mean_t |e_i| / (max_t q_d,i - min_t q_d,i) [%] as well (None for a joint at rest).
    Step times [us] are the median and 99th percentile of the timed steps (NaN entries of
    `step_time` are steps that were not timed).
    """
    settling_time = as_scalar("settling_time", settling_time, minimum=0.0, unit="s")
    e = result.joint_error
    position_error = np.hypot(*(result.pose[:, :2] - result.pose_desired[:, :2]).T)
    orientation_error = np.abs(wrap_angle(result.pose[:, 2] - result.pose_desired[:, 2]))
    mean_abs_e = np.mean(np.abs(e), axis=0)
    mean_abs_q_d = np.mean(np.abs(result.q_d), axis=0)
    range_q_d = np.ptp(result.q_d, axis=0)
    settled = result.time >= settling_time
    if not np.any(settled):
        settled = np.ones_like(result.time, dtype=bool)
    converged_at = _convergence_time(result.time, e)
    step_us = np.asarray(result.step_time, dtype=float) * 1e6
    info = result.info
    values = {
        "controller": info.get("controller", ""),
        "scenario": scenario or info.get("scenario", ""),
        "profile": info.get("profile", ""),
        "duration_s": float(result.time[-1]),
        "rms_joint_error_rad": float(_rms(e)),
        "max_joint_error_rad": float(np.max(np.abs(e))),
        "rms_joint_error_per_joint_rad": _rms(e, axis=0).tolist(),
        "max_joint_error_per_joint_rad": np.max(np.abs(e), axis=0).tolist(),
        "settling_time_s": float(settling_time),
        "max_joint_error_after_settling_rad": float(np.max(np.abs(e[settled]))),
        "max_joint_error_after_settling_per_joint_rad": np.max(np.abs(e[settled]),
                                                               axis=0).tolist(),
        "convergence_time_s": float(converged_at),
        "average_percentage_error": np.divide(
            100 * mean_abs_e, mean_abs_q_d, out=np.full(3, np.nan),
            where=mean_abs_q_d > 0).tolist(),
        "average_percentage_error_of_range": np.divide(
            100 * mean_abs_e, range_q_d, out=np.full(3, np.nan), where=range_q_d > 0).tolist(),
        "rms_pose_error_m": float(_rms(position_error)),
        "max_pose_error_m": float(np.max(position_error)),
        "max_pose_error_after_settling_m": float(np.max(position_error[settled])),
        "max_orientation_error_rad": float(np.max(orientation_error)),
        "max_abs_torque_Nm": float(np.max(np.abs(result.tau))),
        "max_abs_torque_per_joint_Nm": np.max(np.abs(result.tau), axis=0).tolist(),
        "max_abs_torque_first_500ms_Nm": float(np.max(np.abs(result.tau[result.time <= 0.5]))),
        "rms_torque_Nm": float(_rms(result.tau)),
        "step_time_median_us": _nan_statistic(np.median, step_us),
        "step_time_p99_us": _nan_statistic(np.percentile, step_us, 99),
    }
    return {key: _json_ready(value) for key, value in values.items()}
