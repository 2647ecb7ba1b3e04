"""evaluate's run: the sim in lockstep, `record`, the user's controller, evaluate's observer node, on a
ROS domain of their own; then the metrics (runs.metrics) and the plot (runs.plots) of what was recorded.

The processes go through harness.processes (one start / wait / stop for evaluate, the tests and the
benchmarks); the scenario's sim parameters are a parameters file, as launch_ros passes them.
"""
from __future__ import annotations

import os
import re
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..harness.domains import reserve
from ..harness.processes import EVENT_CAP, Process, ProcessError, child_environment, node_command
from ..runs.metrics import check, run_metrics, write_metrics
from ..runs.scenario import Scenario


@dataclass
class Result:
    metrics: dict
    failed: list  #: the thresholds missed, each with its value
    out: Path
    log: str = ""
    fault_time: float | None = None  #: s of simulation time at which the run faulted (None: it did not)


#: the sim's fault line: "fault: <kind> at t = <s> s: ..."
FAULT_LINE = re.compile(r"\]: fault: \w+ at t = ([0-9.eE+-]+) s")


def diagnostics_of(bag: Path, sim_log: str = "") -> tuple[int, int, float | None]:
    """(samples at ERROR, last lockstep_timeouts, when the run faulted) from one read of a bag's /diagnostics.

    The fault time is the first sample at ERROR's stamp, else the sim's fault line in `sim_log` (a run
    that ends at the fault can end before the next /diagnostics says so); None: no fault."""
    from ..runs.run_data import diagnostics

    errors, timeouts, t_fault = 0, 0, None
    for t, level, kv in diagnostics(bag):
        if level == 2:
            errors += 1
            t_fault = t if t_fault is None else t_fault
        timeouts = int(kv.get("lockstep_timeouts", timeouts))
    if t_fault is None:
        m = FAULT_LINE.search(sim_log)
        t_fault = float(m.group(1)) if m else None
    return errors, timeouts, t_fault


def evaluate(scenario: Scenario, controller: str, config: str | None = None, out: str | Path = "evaluation",
             maxima: dict | None = None, minima: dict | None = None, progress: bool = False,
             start_timeout: float = EVENT_CAP) -> Result:
    """Run `controller` (a command line) against the sim in lockstep on `scenario`; the Result's metrics
    and the thresholds missed (``faults`` ≤ 0 among them unless `maxima` sets its own). Raises
    RuntimeError when the run itself fails (the reason and the logs)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "bag"
    if bag.exists():
        raise ValueError(f"out: {bag} exists already (choose another --out)")
    # a domain of its own (not the shell's): a sim running elsewhere is neither disturbed nor heard
    domain = reserve(avoid=os.environ.get("ROS_DOMAIN_ID"))
    env = child_environment({"ROS_DOMAIN_ID": str(domain)})
    sim_cmd = node_command("flexarm_ros.sim", [config] if config else [], scenario.parameters(), workdir=out)
    target_text = "[" + ", ".join(repr(float(x)) for x in scenario.target) + "]"
    ctl_cmd = controller.replace("{target}", target_text).replace("{reference_topic}", scenario.reference_topic)
    t_end = float(scenario.duration)
    started: list[Process] = []
    observer = None
    try:
        sim = Process(sim_cmd, out / "sim.log", env, name="sim")
        started.append(sim)
        sim.wait_for_line("waiting for the first command", start_timeout)
        rec = Process([sys.executable, "-m", "flexarm_ros.record", "-o", str(bag), "--discover", "10"],
                      out / "record.log", env, name="record")
        started.append(rec)
        rec.wait_for_line("recording", start_timeout)
        from .observer import Observer, reference_message

        observer = Observer(domain, (scenario.reference_topic, reference_message(scenario))
                            if scenario.trajectory else None)
        ctl = Process(ctl_cmd, out / "controller.log", env, shell=True, name="controller")
        started.append(ctl)
        observer.follow(sim, ctl, t_end, progress)
    except ProcessError as exc:
        raise RuntimeError(str(exc)) from None
    finally:
        for proc in reversed(started):  # controller, record, sim
            proc.stop()
        if observer is not None:
            observer.close()
    from ..runs.plots import plot_run
    from ..runs.run_data import read_run

    cols, data = read_run(str(bag))
    N = len(scenario.target)
    i_th, i_thd = cols.index("theta1"), cols.index("theta_dot1")
    reference = scenario.reference(data[0, i_th:i_th + N], data[0, i_thd:i_thd + N]) if scenario.trajectory else None
    metrics = run_metrics(cols, data, scenario.target, scenario.initial_positions, scenario.tolerance, reference)
    metrics["faults"], metrics["lockstep_timeouts"], t_fault = diagnostics_of(bag, sim.output())
    if t_fault is not None:  # the run ended at the fault, maybe before /diagnostics said so
        metrics["faults"] = max(metrics["faults"], 1)
    # a run that ended at a fault fails unless the caller set its own faults threshold
    failed = check(metrics, {"faults": 0, **(maxima or {})}, minima or {})
    ref_curve = None
    if reference is not None:
        t_ref = np.linspace(0.0, min(float(data[-1, 0]), reference.t1), 400)  # the reference ends at its last point
        ref_curve = (t_ref, np.array([reference(tk)[0] for tk in t_ref]))
    plot_run(cols, data, str(out / "run.png"), f"evaluate: {Path(config).name if config else 'default arm'}, "
             + (f"trajectory to {target_text}" if reference is not None else f"target {target_text}"), ref_curve,
             target=scenario.target, fault_time=t_fault, tolerance=scenario.tolerance,
             settling_time=metrics.get("settling_time"), disturbances=scenario.pulse_windows())
    write_metrics(out / "metrics.json", {"scenario": asdict(scenario), "controller": ctl_cmd, "config": config,
                                         "metrics": metrics, "failed": failed})
    return Result(metrics, failed, out, fault_time=t_fault)
