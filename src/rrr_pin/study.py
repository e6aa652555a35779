"""The paper's simulation study, reproduced and extended: scenarios x controllers ->
figures (analogues of the paper's figures 4-11) and a REPORT.md table.

Scenarios: the paper's two (no disturbance; Gaussian disturbance |D| <= 1 N m) and three it
skipped (plant masses and inertias +20 % and -20 % off the model; 0.01 rad initial error on
every joint). The NN controller starts from the paper's gains: K_p = 800, K_v = 50, or
K_p = 500, K_v = 50 in the disturbed case.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import plots
from .scenario import Scenario, build, run

TIMED_STEPS = 500
"""States of each run at which the controller's compute is re-timed for the report."""

PAPER_FIGURES = {
    ("nominal", "xy"): 4, ("nominal", "errors"): 5, ("nominal", "gains"): 6,
    ("nominal", "torques"): 7, ("gaussian", "xy"): 8, ("gaussian", "errors"): 9,
    ("gaussian", "gains"): 10, ("gaussian", "torques"): 11,
}
"""Which paper figure each of our figures reproduces."""

CONTROLLER_ORDER = ("ctc", "smc", "nn")


def scenarios(duration: float | None = None) -> dict[str, list[Scenario]]:
    """Return the study's scenarios by name, one Scenario per controller."""
    cases = {
        "nominal": Scenario(),
        "gaussian": Scenario(disturbance="gaussian", seed=0),
        "model_error_+20": Scenario(model_error=0.2),
        "model_error_-20": Scenario(model_error=-0.2),
        "initial_error": Scenario(initial_error=0.01),
    }
    out = {}
    for name, base in cases.items():
        runs = []
        for controller in CONTROLLER_ORDER:
            gains = {}
            if controller == "nn":
                gains = {"kp0": 500.0 if base.disturbance != "none" else 800.0, "kv0": 50.0}
            runs.append(replace(base, controller=controller, gains=gains, duration=duration,
                                name=name))
        out[name] = runs
    return out


def _ranking(rows: dict, key: str, tolerance: float = 0.01) -> str:
    """Controllers by a metric, smallest first, '=' joining those within `tolerance`."""
    ordered = sorted(rows, key=lambda c: rows[c][key])
    text = ordered[0].upper()
    for previous, current in zip(ordered, ordered[1:], strict=False):
        a, b = rows[previous][key], rows[current][key]
        text += (" = " if b <= a * (1 + tolerance) + 1e-300 else " < ") + current.upper()
    return text


def controller_step_time(scenario: Scenario, result) -> tuple[float, float]:
    """Return (median, p99) [us] of the scenario's controller `compute` replayed at
    TIMED_STEPS recorded states of `result`: the same measurement for every law, which the
    simulator's step times are not (its compiled loop times controller and plant together)."""
    controller = build(scenario)[1]
    controller.reset(result.pose[0])
    picks = np.linspace(0, len(result.time) - 1, min(TIMED_STEPS, len(result.time))).astype(int)
    times = np.empty(len(picks))
    zero = np.zeros(3)
    for j, k in enumerate(picks):
        # fresh writable arrays, as a control loop has: the result's arrays are read-only,
        # which numba's typed kernels refuse (the fallback would time the slow path)
        state = tuple(np.array(a[k]) for a in (result.q_a, result.dq_a, result.q_d,
                                               result.dq_d)) + (zero,)
        started = time.perf_counter()
        controller.compute(*state)
        times[j] = time.perf_counter() - started
    return 1e6 * float(np.median(times)), 1e6 * float(np.percentile(times, 99))


def _verdict(holds: list[bool]) -> str:
    return "supported" if all(holds) else "contradicted" if not any(holds) else "partly"


def _claims(table: dict) -> list[str]:
    """The paper's four claims checked against the metrics, with the numbers behind them."""
    smallest = {name: _ranking(rows, "rms_joint_error_rad") for name, rows in table.items()}
    nn_best = [order.startswith("NN <") for order in smallest.values()]
    lines = [f"1. *The proposed (NN) controller has the smallest tracking error* — "
             f"**{_verdict(nn_best)}**. RMS joint error, smallest first: "
             + "; ".join(f"{name}: {order}" for name, order in smallest.items()) + "."]
    if "initial_error" in table:
        rows = table["initial_error"]
        order = _ranking(rows, "convergence_time_s")
        times = ", ".join(f"{c.upper()} {1e3 * m['convergence_time_s']:.0f} ms"
                          for c, m in rows.items())
        beats = [rows["nn"]["convergence_time_s"] < rows[c]["convergence_time_s"]
                 for c in ("ctc", "smc")]
        lines.append(f"2. *Quicker convergence than CTC and SMC* — **{_verdict(beats)}** "
                     f"(0.01 rad initial error; time until the error stays below 5 % of its "
                     f"peak: {times}; order {order}).")
    if "gaussian" in table:
        rows = table["gaussian"]
        order = _ranking(rows, "max_abs_torque_first_500ms_Nm")
        peaks = ", ".join(f"{c.upper()} {m['max_abs_torque_first_500ms_Nm']:.3g} N m"
                          for c, m in rows.items())
        key = "max_abs_torque_first_500ms_Nm"
        beats = [rows["nn"][key] < rows[c][key] for c in ("ctc", "smc")]
        lines.append(f"3. *Lower peak torques than CTC and SMC under disturbance* — "
                     f"**{_verdict(beats)}** (max |tau| over the first "
                     f"0.5 s: {peaks}; order {order}).")
    percent = {name: max(rows["nn"]["average_percentage_error"]) for name, rows in table.items()}
    lines.append(f"4. *NN average percentage error below 1 %* — "
                 f"**{_verdict([p < 1 for p in percent.values()])}** (max over joints: "
                 + ", ".join(f"{name} {p:.3g} %" for name, p in percent.items()) + ").")
    return lines


def _report(table: dict, figures: dict, seconds: float) -> str:
    head = ("| scenario | controller | RMS e [mrad] | max e [mrad] | max e after 1 s [mrad] | "
            "avg % error (max joint) | RMS pose err [um] | max |tau| [N m] | RMS tau [N m] | "
            "controller step median / p99 [us] |")
    lines = ["# rrr_pin: the paper's study, reproduced", "",
             "Produced by `rrr-pin reproduce`; every number comes from the simulations of this "
             f"run ({seconds:.1f} s). Plant and model are the paper profile (Table 1); "
             "1 kHz control with zero-order hold, RK4. Errors e = q_d - q_a. Controller step: "
             "one `compute` call (model terms + law), re-timed at 500 recorded states of "
             "each run.", "",
             head, "|" + "---|" * 10]
    for scenario, rows in table.items():
        for controller, m in rows.items():
            lines.append(
                f"| {scenario} | {controller.upper()} | {1e3 * m['rms_joint_error_rad']:.4g} | "
                f"{1e3 * m['max_joint_error_rad']:.4g} | "
                f"{1e3 * m['max_joint_error_after_settling_rad']:.4g} | "
                f"{max(m['average_percentage_error']):.3g} | {1e6 * m['rms_pose_error_m']:.4g} | "
                f"{m['max_abs_torque_Nm']:.4g} | {m['rms_torque_Nm']:.4g} | "
                f"{m['controller_step_median_us']:.1f} / {m['controller_step_p99_us']:.1f} |")
    lines += ["", "## The paper's claims against these numbers", ""] + _claims(table)
    lines += ["", "## Figures", ""]
    for (scenario, quantity), path in figures.items():
        paper = PAPER_FIGURES.get((scenario, quantity))
        note = f" (paper figure {paper})" if paper else ""
        lines.append(f"- {scenario} / {quantity}{note}: ![]({path.name})")
    return "\n".join(lines) + "\n"


def reproduce(out_dir: str | Path, duration: float | None = None, log=print) -> dict:
    """Run the whole study; write figures, metrics.json and REPORT.md into `out_dir`.

    Args:
        out_dir: output folder (created).
        duration: simulated time per run [s]; None for the paper's 6.3 s.
        log: progress printer (None for silence).

    Returns:
        metrics by scenario then controller.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log = log or (lambda *_: None)
    cases = scenarios(duration)
    total = sum(len(runs) for runs in cases.values())
    started = time.perf_counter()
    table, figures, done = {}, {}, 0
    for name, runs in cases.items():
        results, table[name] = {}, {}
        for scenario in runs:
            done += 1
            t0 = time.perf_counter()
            result, metric = run(scenario)
            metric["controller_step_median_us"], metric["controller_step_p99_us"] = (
                controller_step_time(scenario, result))
            results[scenario.controller] = result
            table[name][scenario.controller] = metric
            log(f"[{done:2d}/{total}] {name:16s} {scenario.controller:3s}  "
                f"RMS e {1e3 * metric['rms_joint_error_rad']:.4f} mrad  "
                f"max |tau| {metric['max_abs_torque_Nm']:.3f} N m  "
                f"({time.perf_counter() - t0:.1f} s)")
        for quantity, make in plots.FIGURES.items():
            path = out / f"{name}_{quantity}.png"
            figures[(name, quantity)] = plots.save(make(results, f"{name}: {quantity}"), path)
    seconds = time.perf_counter() - started
    (out / "metrics.json").write_text(json.dumps(table, indent=2) + "\n")
    (out / "REPORT.md").write_text(_report(table, figures, seconds))
    log(f"wrote {out / 'REPORT.md'}, metrics.json and {len(figures)} figures in {seconds:.1f} s")
    return table


def finite_metrics(table: dict) -> bool:
    """True when every number in the study's metrics is finite."""
    values = [v for rows in table.values() for m in rows.values() for v in m.values()
              if isinstance(v, (int, float, list))]
    return bool(np.all(np.isfinite(np.hstack([np.ravel(v) for v in values]))))
