"""The closed control loop compiled whole: the paper's studies at hundreds of times real time.

`rrr_pin.sim.simulation.simulate` runs its loop in Python: every control step costs a dozen numpy
calls on 3-vectors (~0.3-1 us each) besides four RK4 stages of the plant, so it tops out
near 20x real time however fast `Robot.terms` is. For the paper's controllers (a plain
`ComputedTorque`, `HybridSlidingMode` or `NeuralGainTuning`, zero-order hold) this module
runs the same loop in one numba kernel (`fast.closed_loop_kernel`, the law picked by an int
code with its gains in a small vector; all numba code lives in `fast`, one file for
numba's cache): the same FK warm starts, W and W-dot q-dot (`fast.assemble`), the same laws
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
    _W_Q,
    _W_SIZE,
    _W_V,
    LAW_CTC,
    LAW_NN,
    LAW_SMC,
    OK,
    assemble_kernel,
    closed_loop_kernel,
    geometry_vector,
    inertia_vector,
    tree_terms_kernel,
)


def tree_matches_pinocchio(robot, samples: int = 3, rel: float = 1e-12) -> bool:
    """True when the closed-form tree M and nle equal Pinocchio's at `samples` states."""
    work = np.zeros(_W_SIZE)
    work[: len(geometry_vector(robot.params))] = geometry_vector(robot.params)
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
        q, v = work[_W_Q:_W_Q + 9].copy(), work[_W_V:_W_V + 9].copy()
        tree_terms_kernel(work, dyn, M_tree, nle_tree)
        M = pin.crba(robot.model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        nle = pin.nonLinearEffects(robot.model, data, q, v)
        if np.abs(M - M_tree).max() > rel * np.abs(M).max():
            return False
        if np.abs(nle - nle_tree).max() > rel * max(np.abs(nle).max(), 1e-300) + 1e-15:
            return False
        q_active = q_active + rng.uniform(-0.02, 0.02, 3)
        pose = work[_W_Q:_W_Q + 3].copy()
    return True


def _loop_ready(robot) -> bool:
    """True when `robot`'s fast path exists and its closed-form tree is Pinocchio's (cached)."""
    fast = robot._fast_path() if hasattr(robot, "_fast_path") else None
    if fast is None or not hasattr(fast, "terms") or not hasattr(fast.terms, "work"):
        return False
    ready = getattr(fast, "tree_ok", None)
    if ready is None:
        ready = fast.tree_ok = tree_matches_pinocchio(robot)
    return ready


def law_vector(controller, dt_control):
    """Return (law code, gains vector) of `fast.closed_loop_kernel` for a plain
    ComputedTorque, HybridSlidingMode or NeuralGainTuning (not a subclass), else None.

    dt_control [s] is the control period (the NN update scale with ``per_second``)."""
    from ..control.ctc import ComputedTorque
    from ..control.nn_gain import NeuralGainTuning
    from ..control.smc import HybridSlidingMode

    codes = {ComputedTorque: LAW_CTC, HybridSlidingMode: LAW_SMC, NeuralGainTuning: LAW_NN}
    code = codes.get(type(controller))
    if code is None:
        return None
    gains = controller._law.copy()  # the layout the compiled laws read (control.base.Gain)
    if code == LAW_NN:
        gains[9] = dt_control if controller.per_second else 1.0
    return code, gains


def closed_loop(plant, controller, ref, q0, dq0, pose0, disturbance, dt, substeps,
                torque_limit=None, dt_control=None):
    """Run `simulate`'s zero-order-hold loop compiled, or return None when it does not apply.

    Applies to a plain `ComputedTorque`, `HybridSlidingMode` or `NeuralGainTuning` (not a
    subclass: its law may differ) whose model and the plant are Robots whose closed-form
    tree matches Pinocchio. Returns (q_a, dq_a, tau, pose, kp, kv), each (N, 3), for the N
    control instants of `ref` (kp, kv: the gains each tau was computed with), and leaves the
    controller as the Python loop does (model pose; the NN gains after the last update);
    None also when the run stopped early (singularity, lost assembly, divergence, torque
    limit, a non-finite NN gain update): the caller then runs its Python loop, which raises
    the error with its time.

    Args:
        plant, controller: as for `simulate.simulate` (the controller was just reset to
            pose0).
        ref: the `trajectory.Reference` at the control instants.
        q0, dq0: initial plant state [rad, rad/s]; pose0: its assembled pose.
        disturbance: (N, 3) torques [N m] held per control step.
        dt: RK4 step [s]; substeps: RK4 steps per control period.
        torque_limit: None or the |tau| bound [N m].
        dt_control: control period [s] (default dt x substeps).
    """
    law = law_vector(controller, dt * substeps if dt_control is None else dt_control)
    if law is None:
        return None
    code, gains = law
    gains = np.ascontiguousarray(gains, dtype=float)
    if not (_loop_ready(plant) and _loop_ready(controller.model)):
        return None
    n = len(ref.time)
    work_p = plant._fast_path().terms.work.copy()
    work_m = controller.model._fast_path().terms.work.copy()
    state = np.concatenate([q0, dq0, pose0, controller._pose]).astype(float)
    settings = np.array([dt, substeps, np.inf if torque_limit is None else torque_limit])
    out = [np.zeros((n, 3)) for _ in range(4)]
    gain_log = np.zeros((n, 6))
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (ref.q, ref.dq, ref.ddq,
                                                             disturbance)]
    status, done = closed_loop_kernel(
        work_p, inertia_vector(plant.params), work_m, inertia_vector(controller.model.params),
        state, *arrays, code, gains, settings, *out, gain_log,
    )  # fmt: skip
    if status != OK or done != n:
        return None
    controller._pose = work_m[_W_Q:_W_Q + 3].copy()
    if code == LAW_NN:
        controller.kp, controller.kv = gains[:3].copy(), gains[3:6].copy()
    return (*out, gain_log[:, :3].copy(), gain_log[:, 3:].copy())


def simulate_compiled(plant, controller, ref, q0, dq0, pose0, disturbance, dt, substeps,
                      torque_limit=None, dt_control=None):
    """`closed_loop` shaped for `simulate.simulate`: (out, gain_log) or None.

    out maps "q_a", "dq_a", "tau", "pose" to (N, 3) arrays; gain_log maps "kp", "kv" to
    (N, 3), the gains each tau was computed with. The kernel does not time the steps one by
    one; `simulate` re-times `controller.compute` at recorded states afterwards.
    """
    disturbance = np.asarray(disturbance, dtype=float)
    if disturbance.shape != (len(ref.time), 3) or not np.all(np.isfinite(disturbance)):
        # the kernel reads one row per control instant with no bounds check
        raise InvalidInput("disturbance", disturbance,
                           f"finite torques of shape ({len(ref.time)}, 3) [N m]")
    logs = closed_loop(plant, controller, ref, q0, dq0, pose0, disturbance, dt, substeps,
                       torque_limit, dt_control)
    if logs is None:
        return None
    out = dict(zip(("q_a", "dq_a", "tau", "pose"), logs[:4], strict=True))
    return out, {"kp": logs[4], "kv": logs[5]}
