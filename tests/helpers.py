"""Sampling and reference computations shared by the physics tests."""

import numpy as np

from rrr_pin import RrrPinError


def random_states(robot, n, seed=0, speed=2.0):
    """Yield n reachable, non-singular (q_active, dq_active, pose) around the nominal pose."""
    rng = np.random.default_rng(seed)
    nominal = robot.params.nominal_pose
    scale = robot.params.base_side / 0.5
    count = 0
    while count < n:
        pose = nominal + rng.uniform(-1, 1, 3) * np.array([0.04 * scale, 0.04 * scale, 0.3])
        try:
            q_active = robot.inverse_kinematics(pose)
            if robot.singularity(q_active, pose).is_singular:
                continue
        except RrrPinError:
            continue
        count += 1
        yield q_active, rng.uniform(-speed, speed, 3), pose


def constraint_dynamics_acceleration(robot, q_active, dq_active, tau, pose):
    """Full q-ddot from Pinocchio's own constrained dynamics on the same closures."""
    q = robot.configuration(q_active, pose)
    v = robot.velocity(q_active, dq_active, pose)
    tau_full = np.zeros(robot.model.nv)
    tau_full[robot.idx_active] = tau
    return robot.closures.constraint_dynamics()(q, v, tau_full)
