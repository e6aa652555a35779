"""The closed control loop compiled whole: the paper's studies at hundreds of times real time.

`rrr_pin.sim.simulate` runs its loop in Python: every control step costs a dozen numpy
calls on 3-vectors (~0.3-1 us each) besides four RK4 stages of the plant, so it tops out
near 20x real time however fast `Robot.terms` is. For the paper's controllers (a class whose
`compiled_law` is set, zero-order hold) this module runs the same loop in one numba kernel
(`kernels.closed_loop_kernel`, the law picked by its code with its gains in the law vector
of `layout`; all numba code lives in `kernels`, one file for numba's cache): the same FK warm
starts, W and W-dot q-dot (`kernels.assemble`), the same laws
(9), (10)-(12) or (13)-(20) with the NN gain update once per control step, the same RK4 on
M_hat q'' + h_hat = tau + D. The tree's M and nle come from the closed form of
this URDF (uniform rods with the centre of mass mid-link, platform centre of mass at P)
instead of Pinocchio, which numba cannot call; `tree_matches_pinocchio` checks that closed
form against `pin.crba` / `pin.nonLinearEffects` for every robot before it is used.

.. math::

    M_{\\theta\\theta} = I_1 + m_1 l_{c1}^2 + I_2 + m_2 (l_1^2 + l_{c2}^2 + 2 l_1 l_{c2}
    \\cos\\beta), \\quad M_{\\theta\\beta} = I_2 + m_2 (l_{c2}^2 + l_1 l_{c2} \\cos\\beta),
    \\quad M_{\\beta\\beta} = I_2 + m_2 l_{c2}^2,

    nle_\\theta = -H (2 \\dot\\theta \\dot\\beta + \\dot\\beta^2) + G_\\theta, \\quad
    nle_\\beta = H \\dot\\theta^2 + G_\\beta, \\quad H = m_2 l_1 l_{c2} \\sin\\beta,

platform block diag(m_p, m_p, I_p) with nle = (-m_p g_x, -m_p g_y, 0); G the gradient of
the potential -sum m g^T p_com. Units SI throughout.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InvalidInput
from .kernels import (
    BAD_INPUT,
    OK,
    W_Q,
    W_V,
    assemble_kernel,
    closed_loop_kernel,
    inertia_vector,
    tree_terms_kernel,
)


def tree_matches_pinocchio(robot, fast, samples: int = 3, rel: float = 1e-12) -> bool:
    """True when the closed-form tree M and nle equal Pinocchio's at `samples` states of
    `robot` (its `model`, `params`, `inverse_kinematics`), `fast` its `FastTerms`."""
    work = fast.work.copy()
    dyn = inertia_vector(robot.params)
    data = robot.model.createData()
    rng = np.random.default_rng(0)
    M_tree, nle_tree = np.zeros((9, 9)), np.zeros(9)
    pose = robot.params.nominal_pose
    q_active = robot.inverse_kinematics(pose)
    for _ in range(samples):
        dq_active = rng.uniform(-2, 2, 3)
        if assemble_kernel(work, q_active, dq_active, pose) != OK:
            return False
        q, v = work[W_Q:W_Q + 9].copy(), work[W_V:W_V + 9].copy()
        tree_terms_kernel(work, dyn, M_tree, nle_tree)
        M = pin.crba(robot.model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        nle = pin.nonLinearEffects(robot.model, data, q, v)
        if np.abs(M - M_tree).max() > rel * np.abs(M).max():
            return False
        if np.abs(nle - nle_tree).max() > rel * max(np.abs(nle).max(), 1e-300) + 1e-15:
            return False
        q_active = q_active + rng.uniform(-0.02, 0.02, 3)
        pose = work[W_Q:W_Q + 3].copy()
    return True


def loop_ready(robot, fast) -> bool:
    """True when `fast` (the `FastTerms` of `robot`, or None) can serve the compiled loop: its
    closed-form tree equals Pinocchio's (checked once, cached on `fast.tree_ok`)."""
    if fast is None:
        return False
    if fast.tree_ok is None:
        fast.tree_ok = tree_matches_pinocchio(robot, fast)
    return fast.tree_ok


def closed_loop(plant, plant_fast, model, model_fast, law, law_vector, ref, state, disturbance,
                dt, substeps, torque_limit=None):
    """Run the zero-order-hold closed loop compiled; return (status, logs, model_pose).

    Args:
        plant, model: the plant's and the controller model's `Robot` (their `params`), with
            `plant_fast`, `model_fast` their `FastTerms` (both `loop_ready`).
        law, law_vector: the `layout` code and the law vector (a fresh copy: for LAW_NN the
            kernel leaves the gains after the last update in it).
        ref: the `trajectory.Reference` at the N control instants.
        state: q0 [rad], dq0 [rad/s], plant pose, model pose [m, m, rad] (12,).
        disturbance: (N, 3) torques [N m] held per control step.
        dt: RK4 step [s]; substeps: RK4 steps per control period.
        torque_limit: None or the |tau| bound [N m].

    Returns:
        status: `kernels.OK` when all N steps ran; otherwise the run stopped early (the
            caller reruns its Python loop, which raises the error with its time).
        logs: q_a, dq_a, tau, pose, kp, kv, each (N, 3) (kp, kv: the gains each tau was
            computed with).
        model_pose: the model's last assembled pose (3,).
    """
    n = len(ref.time)
    disturbance = np.asarray(disturbance, dtype=float)
    if disturbance.shape != (n, 3) or not np.all(np.isfinite(disturbance)):
        # the kernel reads one row per control instant with no bounds check
        raise InvalidInput("disturbance", disturbance, f"finite torques of shape ({n}, 3) [N m]")
    work_p, work_m = plant_fast.work.copy(), model_fast.work.copy()
    settings = np.array([dt, substeps, np.inf if torque_limit is None else torque_limit])
    out = [np.zeros((n, 3)) for _ in range(4)]
    gain_log = np.zeros((n, 6))
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (ref.q, ref.dq, ref.ddq,
                                                             disturbance)]
    status, done = closed_loop_kernel(
        work_p, inertia_vector(plant.params), work_m, inertia_vector(model.params),
        np.ascontiguousarray(state, dtype=float), *arrays, law, law_vector, settings, *out,
        gain_log,
    )  # fmt: skip
    if status == OK and done != n:
        status = BAD_INPUT
    logs = (*out, gain_log[:, :3].copy(), gain_log[:, 3:].copy())
    return status, logs, work_m[W_Q:W_Q + 3].copy()
