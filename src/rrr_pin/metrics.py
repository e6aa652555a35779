"""Tracking, torque and timing metrics of a `SimulationResult`."""

from __future__ import annotations

import numpy as np

SETTLING_TIME = 1.0
"""Default start [s] of the 'after settling' window for the max-error metric."""
CONVERGENCE_FRACTION = 0.05
"""`convergence_time_s` is when the largest joint error last exceeds this fraction of its
peak over the run [s]."""


def _rms(a, axis=None):
    return np.sqrt(np.mean(np.square(a), axis=axis))


def metrics(result, settling_time: float = SETTLING_TIME, scenario: str = "") -> dict:
    """Return a flat dict of metrics (JSON-ready floats and lists).

    Joint errors are e = q_d - q_a [rad]; the pose error is the Euclidean distance of the
    platform centre from its desired position [m] (orientation error separately [rad]).
    The paper's "average percentage error" of joint i is read as
    100 mean_t |e_i| / mean_t |q_d,i| [%] (NaN if q_d,i is identically zero).
    """
    e = result.joint_error
    position_error = np.hypot(*(result.pose[:, :2] - result.pose_desired[:, :2]).T)
    orientation_error = np.abs(result.pose[:, 2] - result.pose_desired[:, 2])
    settled = result.time >= settling_time
    if not np.any(settled):
        settled = np.ones_like(result.time, dtype=bool)
    worst = np.max(np.abs(e), axis=1)
    above = np.nonzero(worst > CONVERGENCE_FRACTION * worst.max())[0]
    converged_at = result.time[min(above[-1] + 1, len(result.time) - 1)] if len(above) else 0.0
    step_us = np.asarray(result.step_time) * 1e6
    info = result.info
    return {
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
        "convergence_time_s": float(converged_at),
        "average_percentage_error": np.divide(
            100 * np.mean(np.abs(e), axis=0), np.mean(np.abs(result.q_d), axis=0),
            out=np.full(3, np.nan), where=np.mean(np.abs(result.q_d), axis=0) > 0).tolist(),
        "rms_pose_error_m": float(_rms(position_error)),
        "max_pose_error_m": float(np.max(position_error)),
        "max_pose_error_after_settling_m": float(np.max(position_error[settled])),
        "max_orientation_error_rad": float(np.max(orientation_error)),
        "max_abs_torque_Nm": float(np.max(np.abs(result.tau))),
        "max_abs_torque_per_joint_Nm": np.max(np.abs(result.tau), axis=0).tolist(),
        "max_abs_torque_first_500ms_Nm": float(np.max(np.abs(result.tau[result.time <= 0.5]))),
        "rms_torque_Nm": float(_rms(result.tau)),
        "step_time_median_us": float(np.median(step_us)) if len(step_us) else float("nan"),
        "step_time_p99_us": float(np.percentile(step_us, 99)) if len(step_us) else float("nan"),
    }
