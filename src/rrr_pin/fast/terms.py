"""`FastTerms`: the compiled `Robot.terms`, `Robot.forward_kinematics` and control laws.

Python glue around the kernels of `rrr_pin.fast.kernels` (which holds all numba code, so that
numba's per-file cache never mixes versions). On any kernel status but OK these functions
return the robot's reference result, which raises the reference error or is the reference
value.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InvalidInput, RrrPinError, as_vector
from .kernels import (
    BAD_INPUT,
    G_SIZE,
    IDX_ACTIVE,
    IDX_PASSIVE,
    IDX_POSE,
    OK,
    W_Q,
    W_SIZE,
    W_V,
    assemble_kernel,
    assemble_law_kernel,
    entry_point,
    forward_kinematics_into,
    geometry_vector,
    project_kernel,
    torque_kernel,
)


class FastTerms:
    """Compiled `terms`, `forward_kinematics` and `control_law` (any `layout.LAW_*`: CTC (9),
    SMC, NN, for the controllers' `compute`) of one `Robot`, built on its first call.

    Each holds its own Pinocchio data and work vector (not thread-safe, like `Robot.data`).
    On any kernel status but OK they return the robot's reference result, which raises the
    reference error (InvalidInput, ForwardKinematicsError, SingularConfiguration) or, near a
    parallel singularity but within `fast.SINGULARITY_MARGIN`, is the reference value
    (`control_law` returns None instead, for the caller's validating
    numpy law). A FastTerms pickles as None: the robot rebuilds it on first use.

    Args:
        robot: a `Robot` (its model must have the joint order of `urdf.urdf_string`) with
            the methods `terms(..., reference=True)` and `forward_kinematics(..., reference=True)`.
    """

    def __init__(self, robot):
        self.robot = robot
        self.work = _work_vector(robot)
        self.terms, self.control_law = _terms_function(robot, self.work)
        self.forward_kinematics = _forward_kinematics_function(robot, self.work)
        self.tree_ok = None  # set by `loop.loop_ready`: closed-form tree == Pinocchio's

    def __reduce__(self):
        # unpickles as None: the robot rebuilds its fast path on first use (the kernels'
        # work vector and Pinocchio data are not worth shipping)
        return (type(None), ())


def _forward_kinematics_function(robot, work):
    nominal_pose = np.array(robot.params.nominal_pose, dtype=float)
    kernel, empty = forward_kinematics_into, np.empty
    # the reference is looked up per call: the robot may be a subclass that overrides it

    def forward_kinematics(q_active, guess=None):
        pose = empty(3)
        try:
            status = kernel(work, q_active, nominal_pose if guess is None else guess, pose)
        except (TypeError, ValueError):  # lists ([]: ValueError), ints: the reference validates
            status = BAD_INPUT
        if status != OK:
            return robot.forward_kinematics(q_active, guess, reference=True)
        return pose

    return forward_kinematics


def _work_vector(robot) -> np.ndarray:
    """Return a fresh work vector (layout `kernels._W_*`) holding `robot`'s geometry."""
    expected = (IDX_POSE, IDX_ACTIVE, IDX_PASSIVE)
    found = tuple(
        tuple(int(i) for i in idx) for idx in (robot.idx_pose, robot.idx_active, robot.idx_passive)
    )
    if found != expected:
        raise RrrPinError(f"fast path needs the joint order {expected}, got {found}")
    work = np.zeros(W_SIZE)
    work[:G_SIZE] = geometry_vector(robot.params)
    return work


def _terms_function(robot, work):
    """Return the functions (terms, control_law) sharing the work vector `work`:

    - `terms(q_active, dq_active, pose=None) -> (M_hat, h_hat, pose_assembled)`, fresh
      arrays: M_hat (3, 3) [kg m^2], h_hat (3,) [N m], pose (3,) [m, m, rad];
    - `control_law(law, gains, q_active, dq_active, pose, q_d, dq_d, ddq_d) -> (tau [N m],
      pose_assembled)`: the torque of the law `law` (a `layout.LAW_*` code: CTC (9), SMC or
      NN) with its law vector (`layout`) from the same M_hat and h_hat, or None when an
      input is not a finite float64 3-vector, the state is singular or unassembled, or the
      torque overflowed: the caller's validating numpy law then raises the right error.
    """
    model = robot.model
    data = model.createData()
    nominal_pose = np.array(robot.params.nominal_pose, dtype=float)
    q, v = work[W_Q:W_Q + 9], work[W_V:W_V + 9]
    assemble = assemble_kernel  # the dispatcher: it type-checks the caller's arrays
    project = entry_point(project_kernel)
    crba, nle_of, empty = pin.crba, pin.nonLinearEffects, np.empty

    def terms(q_active, dq_active, pose=None):
        if pose is None:
            pose = nominal_pose
        try:
            status = assemble(work, q_active, dq_active, pose)
        except (TypeError, ValueError):  # lists ([] raises ValueError), ints, strided: retry
            status = assemble(
                work,
                as_vector("q_active", q_active, 3),
                as_vector("dq_active", dq_active, 3),
                as_vector("pose", pose, 3),
            )
        if status != OK:
            return robot.terms(q_active, dq_active, pose, reference=True)
        M = crba(model, data, q)
        nle = nle_of(model, data, q, v)
        M_hat, h_hat, pose_assembled = empty((3, 3)), empty(3), empty(3)
        if project(work, M, nle, M_hat, h_hat, pose_assembled) != OK:
            raise InvalidInput(
                "dq_active", dq_active, "rates small enough for finite Coriolis and "
                "centrifugal torques"
            )
        return M_hat, h_hat, pose_assembled

    torque = entry_point(torque_kernel)

    assemble_law = assemble_law_kernel  # the dispatcher: it type-checks the caller's arrays

    def control_law(law, gains, q_active, dq_active, pose, q_d, dq_d, ddq_d):
        try:
            status = assemble_law(work, q_active, dq_active,
                                  nominal_pose if pose is None else pose, q_d, dq_d, ddq_d,
                                  law, gains)  # fmt: skip
        except (TypeError, ValueError):
            return None
        if status != OK:
            return None
        M = crba(model, data, q)
        nle = nle_of(model, data, q, v)
        tau, pose_assembled = empty(3), empty(3)
        if torque(work, M, nle, tau, pose_assembled) != OK:
            return None
        return tau, pose_assembled

    return terms, control_law
