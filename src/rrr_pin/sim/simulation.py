"""Closed-loop simulation: a plant `Robot`, a controller at a fixed rate, disturbances.

The controller runs every 1/control_rate seconds and its torque is held (zero-order hold)
while the plant's reduced dynamics M_hat q'' + h_hat = tau + D(t) are integrated with RK4 in
`substeps` equal steps. With ``zero_order_hold=False`` the control law is instead evaluated
at every RK4 stage (a continuous-time controller), which is what the closed-form CTC error
dynamics describe. Disturbances D(t) act at the actuated joints and are held per control step.
"""

from __future__ import annotations

import json
import math
import time as _time
import zipfile
from dataclasses import dataclass, field, fields
from numbers import Integral, Real
from pathlib import Path

import numpy as np

from ..errors import (
    ForwardKinematicsError,
    InvalidInput,
    RrrPinError,
    SingularConfiguration,
    as_vector,
)
from .trajectory import sample, time_grid


class SimulationError(RrrPinError, RuntimeError):
    """The simulation could not go on (state diverged, torque limit exceeded).

    Attributes:
        time: simulated time of the failure [s].
        reason: short machine-readable reason ("diverged", "torque_limit").
    """

    def __init__(self, message: str, time: float, reason: str):
        self.time = float(time)
        self.reason = reason
        super().__init__(f"{message} at t = {time:.4f} s")


def _check_number(name, value, expected, zero=False):
    """Raise InvalidInput unless `value` is a finite real > 0 (>= 0 with `zero`)."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) \
            or value < 0 or (value == 0 and not zero):
        raise InvalidInput(name, value, expected)


@dataclass(frozen=True)
class GaussianDisturbance:
    """White Gaussian torque noise, clipped to |D| <= limit, redrawn every control step.

    Attributes:
        std: standard deviation [N m]. limit: clip bound [N m] (paper: 1 N m).
    """

    std: float = 1.0 / 3.0
    limit: float = 1.0
    name = "gaussian"

    def __post_init__(self):
        _check_number("std", self.std, "a finite standard deviation >= 0 [N m]", zero=True)
        _check_number("limit", self.limit, "a finite clip bound > 0 [N m]")

    def sequence(self, times: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return np.clip(rng.normal(0.0, self.std, (len(times), 3)), -self.limit, self.limit)


@dataclass(frozen=True)
class ConstantDisturbance:
    """A constant torque at each actuated joint [N m]."""

    value: tuple[float, float, float] = (0.5, 0.5, 0.5)
    name = "constant"

    def __post_init__(self):
        as_vector("value", self.value, 3)

    def sequence(self, times, rng):
        return np.tile(np.asarray(self.value, dtype=float), (len(times), 1))


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """amplitude sin(2 pi frequency t + phase) per joint: [N m], [Hz], [rad]."""

    amplitude: tuple[float, float, float] = (0.5, 0.5, 0.5)
    frequency: float = 1.0
    phase: tuple[float, float, float] = (0.0, 2.0944, 4.1888)
    name = "sinusoidal"

    def __post_init__(self):
        as_vector("amplitude", self.amplitude, 3)
        _check_number("frequency", self.frequency, "a finite frequency >= 0 [Hz]", zero=True)
        as_vector("phase", self.phase, 3)

    def sequence(self, times, rng):
        angle = 2 * math.pi * self.frequency * np.asarray(times)[:, None] + np.asarray(self.phase)
        return np.asarray(self.amplitude) * np.sin(angle)


DISTURBANCES = {"none": None, "gaussian": GaussianDisturbance(),
                "constant": ConstantDisturbance(), "sinusoidal": SinusoidalDisturbance()}
"""Disturbance models by their CLI name."""


@dataclass(frozen=True)
class SimulationResult:
    """Sampled closed-loop run; arrays are (N,) or (N, 3), one row per control instant.

    Attributes:
        time [s]; q_a, dq_a: plant state [rad, rad/s]; q_d, dq_d: reference; pose,
        pose_desired: actual and desired platform pose [m, m, rad]; tau: commanded torque
        [N m]; disturbance [N m]; gains: name -> (N, 3); step_time: controller compute time
        per step [s] (compute and update). With the compiled loop the steps are not timed
        one by one: `controller.compute` is re-run and timed afterwards at up to
        `TIMED_STEPS` recorded states, spread over the run, and step_time is NaN at the
        other steps (use np.nanmedian); info: scenario description (controller, profile,
        seed, rates, ...).
    """

    time: np.ndarray
    q_a: np.ndarray
    dq_a: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    pose: np.ndarray
    pose_desired: np.ndarray
    tau: np.ndarray
    disturbance: np.ndarray
    gains: dict = field(default_factory=dict)
    step_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
        for value in self.gains.values():
            value.setflags(write=False)

    @property
    def joint_error(self) -> np.ndarray:
        """e = q_d - q_a (N, 3) [rad]."""
        return self.q_d - self.q_a

    def save(self, path: str | Path) -> Path:
        """Write to an .npz file (arrays plus JSON `info`) and return its path."""
        path = Path(path)
        arrays = {f.name: getattr(self, f.name) for f in fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray)}
        arrays.update({f"gain_{k}": v for k, v in self.gains.items()})
        np.savez_compressed(path, info=np.array(json.dumps(self.info)), **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a file written by `save`."""
        try:
            with np.load(path, allow_pickle=False) as data:
                gains = {k[5:]: data[k] for k in data.files if k.startswith("gain_")}
                kwargs = {f.name: data[f.name] for f in fields(cls)
                          if f.name not in ("gains", "info")}
                info = json.loads(str(data["info"]))
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise InvalidInput("result file", str(path), f"an .npz written by "
                               f"SimulationResult.save ({exc})") from None
        return cls(gains=gains, info=info, **kwargs)


def _rk4(f, q, dq, dt):
    k1q, k1v = f(0.0, q, dq)
    k2q, k2v = f(dt / 2, q + dt / 2 * k1q, dq + dt / 2 * k1v)
    k3q, k3v = f(dt / 2, q + dt / 2 * k2q, dq + dt / 2 * k2v)
    k4q, k4v = f(dt, q + dt * k3q, dq + dt * k3v)
    return (q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q),
            dq + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))


TIMED_STEPS = 100
"""Recorded states at which `controller.compute` is re-timed after a compiled run."""


def _time_compiled_steps(controller, out, ref):
    """Return step_time (N,) [s]: `controller.compute` timed at up to TIMED_STEPS recorded
    states of a compiled run (fresh writable inputs, warm start from the recorded pose),
    NaN elsewhere; the controller's pose warm start is restored afterwards."""
    n = len(ref.time)
    step_time = np.full(n, np.nan)
    saved_pose = np.array(controller._pose, dtype=float)
    try:
        for k in np.unique(np.linspace(0, n - 1, min(n, TIMED_STEPS)).astype(int)):
            args = [np.array(a[k], dtype=float) for a in (out["q_a"], out["dq_a"], ref.q,
                                                          ref.dq, ref.ddq)]
            controller._pose = np.array(out["pose"][k], dtype=float)
            started = _time.perf_counter()
            controller.compute(*args)
            step_time[k] = _time.perf_counter() - started
    except RrrPinError:  # a state the compiled loop passed; leave the rest untimed
        pass
    finally:
        controller._pose = saved_pose
    return step_time


class _ModelFailure(Exception):
    """Carries an error of the controller's own model out of the integration loop."""

    def __init__(self, error):
        super().__init__(str(error))
        self.error = error


def _command(controller, q_, dq_, q_d, dq_d, ddq_d):
    """controller.compute, with errors of the controller's model told apart from the plant's."""
    try:
        return controller.compute(q_, dq_, q_d, dq_d, ddq_d)
    except (SingularConfiguration, ForwardKinematicsError) as exc:
        raise _ModelFailure(exc) from exc


def simulate(plant, controller, trajectory, *, duration=None, control_rate=1000.0,
             substeps=1, disturbance=None, seed=0, initial_error=0.0, zero_order_hold=True,
             torque_limit=None, progress=None) -> SimulationResult:
    """Run `controller` on `plant` along `trajectory` and return the sampled result.

    Args:
        plant: the `Robot` that moves (its parameters may differ from the controller's).
        controller: a `rrr_pin.control.Controller`; it is reset first.
        trajectory: a pose-space trajectory (`rrr_pin.sim.trajectory`).
        duration: simulated time [s]; default the trajectory's duration.
        control_rate: controller rate [Hz] (default 1 kHz).
        substeps: RK4 steps per control period (>= 1).
        disturbance: None or a disturbance model (`GaussianDisturbance`, ...).
        seed: seed of the disturbance's random generator (an integer >= 0).
        initial_error: q_a(0) - q_d(0) [rad], scalar or (3,).
        zero_order_hold: False evaluates the control law at every RK4 stage.
        torque_limit: if set, |tau| above it [N m] stops the run with `SimulationError`.
        progress: optional callable(fraction) called about 20 times.

    Raises:
        SingularConfiguration: the plant, or the controller's model, reached a singularity
            (the message says which, and the time).
        SimulationError: the state diverged, the plant or the model lost its assembly, or
            the torque limit was exceeded.
        UnreachablePose: the trajectory leaves the plant's workspace.
    """
    duration = trajectory.duration if duration is None else duration
    times = time_grid(duration, control_rate)
    if not (isinstance(substeps, int) and substeps >= 1):
        raise InvalidInput("substeps", substeps, "an integer >= 1")
    if torque_limit is not None and not torque_limit > 0:
        raise InvalidInput("torque_limit", torque_limit, "None or a positive torque [N m]")
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise InvalidInput("seed", seed, "an integer >= 0")
    ref = sample(plant, trajectory, times)
    initial = as_vector("initial_error", np.full(3, initial_error) if np.ndim(initial_error) == 0
                        else initial_error, 3)
    d_seq = (np.zeros((len(times), 3)) if disturbance is None
             else disturbance.sequence(times, np.random.default_rng(seed)))
    d_seq = np.array(d_seq, dtype=float)  # our own writable copy
    if d_seq.shape != (len(times), 3) or not np.all(np.isfinite(d_seq)):
        raise InvalidInput("disturbance", d_seq, f"a model whose sequence gives finite "
                           f"torques of shape ({len(times)}, 3) [N m], one row per control "
                           f"instant, not {d_seq.shape}")
    dt_control = 1.0 / control_rate
    dt = dt_control / substeps

    q, dq = ref.q[0] + initial, ref.dq[0].copy()
    pose = plant.forward_kinematics(q, guess=ref.pose[0])
    controller.reset(pose)
    n = len(times)
    out = {k: np.zeros((n, 3)) for k in ("q_a", "dq_a", "pose", "tau")}
    gain_log = {k: np.zeros((n, 3)) for k in controller.gains}
    step_time = np.zeros(n)
    plant_pose = [pose]

    def accel(q_, dq_, tau_):
        M_hat, h_hat, plant_pose[0] = plant.terms(q_, dq_, plant_pose[0])
        return np.linalg.solve(M_hat, tau_ - h_hat)

    def held(tau_total):
        return lambda _, q_, dq_: (dq_, accel(q_, dq_, tau_total))

    def continuous(t0, d, q_grid):
        def f(offset, q_, dq_):
            r = sample(plant, trajectory, [t0 + offset])
            # a single sample is wrapped to [-pi, pi): bring it to the branch of the
            # (unwrapped) grid reference it lies next to
            q_d = q_grid + (r.q[0] - q_grid + math.pi) % (2 * math.pi) - math.pi
            return dq_, accel(q_, dq_, _command(controller, q_, dq_, q_d, r.dq[0], r.ddq[0])
                              + d)
        return f

    report_every = max(1, n // 20)
    t = 0.0
    # Fast path (issue 6, rrr_pin.fast.loop): this whole loop compiled, for a plain
    # ComputedTorque, HybridSlidingMode or NeuralGainTuning with zero-order hold; it equals
    # the loop below to rounding. None when it does not apply or stops early: the loop below
    # then runs (and raises) as before.
    compiled = None
    if zero_order_hold:
        try:
            from ..fast.loop import simulate_compiled
        except ImportError:  # numba missing
            pass
        else:
            compiled = simulate_compiled(plant, controller, ref, q, dq, pose, d_seq, dt,
                                         substeps, torque_limit, dt_control)
    if compiled is not None:
        out, gain_log = compiled
        step_time = _time_compiled_steps(controller, out, ref)
    try:
        for k in range(n if compiled is None else 0):
            t = times[k]
            started = _time.perf_counter()
            tau = _command(controller, q, dq, ref.q[k], ref.dq[k], ref.ddq[k])
            gains = controller.gains  # the gains tau was computed with
            controller.update(q, dq, ref.q[k], ref.dq[k], dt_control)
            step_time[k] = _time.perf_counter() - started
            out["q_a"][k], out["dq_a"][k], out["tau"][k] = q, dq, tau
            plant_pose[0] = plant.forward_kinematics(q, guess=plant_pose[0])
            out["pose"][k] = plant_pose[0]
            for name, value in gains.items():
                gain_log[name][k] = value
            if torque_limit is not None and np.max(np.abs(tau)) > torque_limit:
                raise SimulationError(f"torque {np.round(tau, 3)} N m exceeds the limit "
                                      f"{torque_limit:g} N m", t, "torque_limit")
            if progress is not None and k % report_every == 0 and k < n - 1:
                progress(k / (n - 1))
            if k == n - 1:
                break
            d = d_seq[k]
            for j in range(substeps):
                f = held(tau + d) if zero_order_hold else continuous(t + j * dt, d, ref.q[k])
                q, dq = _rk4(f, q, dq, dt)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
                raise SimulationError("the state diverged (non-finite)", t, "diverged")
    except _ModelFailure as failure:
        exc = failure.error
        if isinstance(exc, SingularConfiguration):
            raise SingularConfiguration(exc.kind, exc.measure, exc.threshold, q,
                                        f" in the controller's model at t = {t:.4f} s"
                                        ) from exc
        raise SimulationError(f"the controller's model lost its assembly ({exc})", t,
                              "diverged") from exc
    except (SingularConfiguration, ForwardKinematicsError) as exc:
        if isinstance(exc, SingularConfiguration):
            raise SingularConfiguration(exc.kind, exc.measure, exc.threshold, q,
                                        f" in the plant at t = {t:.4f} s") from exc
        raise SimulationError(f"the plant lost its assembly ({exc})", t, "diverged") from exc
    if progress is not None:
        progress(1.0)
    info = {
        "controller": controller.name,
        "profile": plant.params.name,
        "model_profile": controller.model.params.name,
        "trajectory": type(trajectory).__name__.lower(),
        "disturbance": "none" if disturbance is None else disturbance.name,
        "seed": int(seed),
        "control_rate_hz": float(control_rate),
        "substeps": substeps,
        "zero_order_hold": bool(zero_order_hold),
        "compiled_loop": compiled is not None,
        "initial_error_rad": initial.tolist(),
    }
    return SimulationResult(
        time=times, q_a=out["q_a"], dq_a=out["dq_a"], q_d=ref.q, dq_d=ref.dq, pose=out["pose"],
        pose_desired=ref.pose, tau=out["tau"], disturbance=d_seq, gains=gain_log,
        step_time=step_time, info=info,
    )
