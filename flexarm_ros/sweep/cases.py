"""One case of a sweep: the arm with the case's values, the scenario, the controller, graded as `evaluate`
grades a run — one row of the results table.

In process (``controller: {in_process: pd | lqg}``): the sim's own configuration builder
(core.arm: the arm `sim` runs for the same file and ``-p`` overrides), a
core Simulator and runs.closed_loop — the run lockstep gives, without processes. The LQG is designed
on the *nominal* arm (the file and the scenario, none of the case's values): a robustness sweep asks
how a controller designed for one arm does on the arms it may meet. Across processes (``command``):
`evaluate` itself (its own ROS domain, lockstep over DDS, a directory per case with its bag and plot).
"""
from __future__ import annotations

import copy
import math
import socket
import time
import traceback
from dataclasses import replace
from pathlib import Path

from ..core.config import ConfigError
from ..runs.metrics import METRICS, check, run_metrics
from .spec import SCENARIO_AXES, SweepSpec, case_arm

#: the columns of the table besides the axes and the metrics
#: the columns that say where and how long a case ran, not what it gave (differ between two runs of one sweep)
VOLATILE = ("wall_s", "host", "node")


def case_scenario(spec: SweepSpec, case: dict):
    """The scenario with the case's scenario axes applied (disturbance_scale)."""
    sc = copy.deepcopy(spec.scenario)
    scale = case.get("disturbance_scale")
    if scale is not None:
        sc.disturbances = [{**d, "torque": [float(x) * float(scale) for x in d["torque"]]} for d in sc.disturbances]
    return sc


def sim_overrides(case: dict) -> dict:
    """The case's sim parameters (every axis but the scenario axes, and its seed)."""
    return {k: v for k, v in case.items() if k not in ("case", *SCENARIO_AXES)}


def in_process_controller(spec: SweepSpec, period: float, effort_limit, scenario):
    """The spec's in-process controller (control.registry) for a run sampled every `period` s; an LQG is
    designed on the nominal arm (the file and the scenario, none of the case's values)."""
    from ..control.registry import Context, factory

    nominal = case_arm(spec, {}, scenario) if spec.controller.get("in_process") == "lqg" else None
    return factory(spec.controller, Context(period, effort_limit, nominal, list(scenario.target)))()


def run_in_process(spec: SweepSpec, case: dict):
    """(metrics, failed, columns, rows) of one in-process case."""
    from ..runs import closed_loop

    sc = case_scenario(spec, case)
    if sc.trajectory:
        raise ConfigError("scenario.trajectory: in-process controllers take a target; use a command for a "
                          "trajectory scenario")
    arm = case_arm(spec, sim_overrides(case), sc)
    sim, settings, node = arm.simulator(), arm.settings, arm.host
    period = node["every"]["lockstep"] * settings.dt
    ctl = in_process_controller(spec, period, settings.effort_limit, sc)
    cols, data, fault = closed_loop.run(sim, ctl, float(sc.duration), setpoint=sc.target,
                                        delay_steps=int(node["command_delay_steps"]),
                                        every=node["every"]["joint_states"])
    metrics = run_metrics(cols, data, sc.target, sc.initial_positions, sc.tolerance)
    metrics["faults"], metrics["lockstep_timeouts"] = (1 if fault else 0), 0
    return metrics, check(metrics, {"faults": 0, **spec.maxima}, spec.minima), cols, data


def run_across_processes(spec: SweepSpec, case: dict, out: Path):
    """(metrics, failed) of one case run by `evaluate` (lockstep over DDS, its own ROS domain) into out."""
    from ..ros.evaluation import evaluate

    sc = case_scenario(spec, case)
    sc = replace(sc, sim_params={**sc.sim_params, **sim_overrides(case)})
    res = evaluate(sc, spec.controller["command"], config=spec.config, out=out, maxima=spec.maxima,
                   minima=spec.minima, start_timeout=spec.timeout)
    return res.metrics, res.failed


def run_case(spec: SweepSpec, case: dict, out_dir: str | None = None, attempt: int = 1) -> dict:
    """One row of the table: the case's values, every metric, verdict (pass / fail / error), the thresholds
    missed, the error (the traceback's last 2 000 characters) if it raised, attempt number, wall time s,
    host. An across-process case's logs (sim, controller, record) are in <out_dir>/cases/."""
    row = {**case, **{m: math.nan for m in METRICS}, "verdict": "error", "failed": "", "error": "",
           "attempts": attempt, "host": socket.gethostname()}
    w0 = time.perf_counter()
    try:
        if spec.in_process:
            metrics, failed, _, _ = run_in_process(spec, case)
        else:
            out = Path(out_dir or "sweep_out") / "cases" / f"case_{case['case']:05d}_try{attempt}"
            metrics, failed = run_across_processes(spec, case, out)
        row.update({m: float(v) for m, v in metrics.items()})
        row["verdict"] = "fail" if failed else "pass"
        row["failed"] = "; ".join(failed)
    except Exception as exc:  # noqa: BLE001 - a case that raises is recorded, never dropped
        # its log: the exception and where it was raised (the last 2 000 characters of the traceback)
        row["error"] = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)).strip()[-2000:]
    row["wall_s"] = time.perf_counter() - w0
    return row


def run_batch(spec: SweepSpec, cases: list[dict], out_dir: str | None = None, attempt: int = 1) -> list[dict]:
    """run_case over several cases (one Ray task)."""
    return [run_case(spec, c, out_dir, attempt) for c in cases]
