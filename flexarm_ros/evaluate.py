"""`evaluate`: run a controller against the simulator in lockstep and grade it — bag, plot, metrics.

    python -m flexarm_ros.evaluate --config config/thick_arm.yaml --target "[0.6, -0.8]" --duration 10 \\
        --set link1.damping_ratio=0.01 --set link2.damping_ratio=0.01 \\
        --controller "python -m flexarm_ros.pd_controller --ros-args -p target:='{target}' -p kp:='[5.0, 0.5]' -p kd:='[0.2, 0.02]'" \\
        --out eval_pd --max settling_time=4 --max residual_tip_rms=1e-4

A scenario (a YAML file, --scenario, and/or the options): initial joint angles, a target, a
duration in simulation time, torque disturbance pulses, a payload, extra sim parameters. The
controller is a command line that starts your node (or `ros2 launch your_pkg your.launch.xml`);
``{target}`` in it is replaced by the scenario's target (``{reference_topic}`` by the topic of its reference
trajectory, when it has one: see Scenario). The run: the sim in lockstep (so the
verdict is the same on every machine) with ``end_time`` = the duration, `record` writing every
topic of the sim to ``<out>/bag``, then the controller; when the simulation time reaches the
duration everything is stopped, ``<out>/run.png`` drawn (the settling band and time, the disturbance
pulses marked) and ``<out>/metrics.json`` written; ``<out>/sim_parameters.yaml`` holds the parameters the
scenario gave the sim (with the config file, what reproduces the run), the logs ``sim.log``,
``record.log`` and ``controller.log``; the metrics are printed as a table. Exit 0, or 1 when a metric
misses a ``--max`` / ``--min`` threshold (each named; ``faults`` ≤ 0 is one by default: a run that ended at a fault fails unless
``--max faults=N`` says otherwise), or 2 when the run itself failed (no start, a controller that exited).

Every process runs on a ROS_DOMAIN_ID of its own (reserved on this host: harness.domains), on
loopback: a sim you have running elsewhere is neither disturbed nor heard.

From pytest (see test/test_example_controller_evaluation.py)::

    from flexarm_ros.evaluate import Scenario, evaluate
    result = evaluate(Scenario(target=[0.6, -0.8], duration=6.0), "python -m my_pkg.my_controller",
                      config="config/thick_arm.yaml", out=tmp_path)
    assert result.metrics["settling_time"] < 3.0
"""
from __future__ import annotations

import argparse
import sys

from .core.arm import node_overrides
from .core.config import assignments
from .runs.metrics import METRICS, limits, run_metrics, table
from .runs.scenario import SETTLING_TOLERANCE, Scenario
from .ros.evaluation import Result, evaluate  # rclpy loads only once a run starts

#: the Python API (see above): a scenario, a run, its metrics
__all__ = ["METRICS", "Result", "Scenario", "evaluate", "main", "run_metrics"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="evaluate", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="metrics:\n" + "\n".join(f"  {k}: {v}" for k, v in METRICS.items()))
    p.add_argument("--controller", required=True, help="command line that starts the controller ({target} replaced)")
    p.add_argument("--config", default=None, help="sim parameter file (config/*.yaml)")
    p.add_argument("--scenario", default=None, help="scenario YAML (keys of Scenario: target, duration, ...)")
    p.add_argument("--target", default=None, help="target joint angles, rad, e.g. \"[0.6, -0.8]\"")
    p.add_argument("--duration", type=float, default=None, help="s of simulation time (default 10)")
    p.add_argument("--tolerance", type=float, default=None,
                   help=f"rad, settling band (default {SETTLING_TOLERANCE:g})")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="an extra sim parameter")
    p.add_argument("--out", default="evaluation", help="directory for bag/, run.png, metrics.json, "
                                                    "sim_parameters.yaml, the logs")
    p.add_argument("--max", action="append", default=[], metavar="METRIC=VALUE", help="fail above this")
    p.add_argument("--min", action="append", default=[], metavar="METRIC=VALUE", help="fail below this")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    import yaml

    try:
        maxima, minima = limits(a.max), limits(a.min)
        extra = assignments(a.set)
        target = yaml.safe_load(a.target) if a.target else None
        if a.scenario:
            sc = Scenario.from_yaml(a.scenario, target=target, duration=a.duration, tolerance=a.tolerance)
        elif target is None:
            raise ValueError("--target (or --scenario) is required")
        else:
            sc = Scenario(target=target, **{k: v for k, v in (("duration", a.duration), ("tolerance", a.tolerance))
                                            if v is not None})
        # the one grammar (core.arm): NAME[k] and scalars resolved, every value checked before a process starts
        sc.sim_params.update(node_overrides(a.config, {**sc.parameters(), **extra}) if extra else {})
        result = evaluate(sc, a.controller, a.config, a.out, maxima, minima, progress=not a.quiet)
    except (ValueError, OSError) as exc:  # ConfigError is a ValueError: it names the parameter
        print(f"evaluate: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        print(f"evaluate: the run failed: {exc}", file=sys.stderr)
        return 2
    print(table(result.metrics))
    print(f"\nwrote {result.out}/bag, {result.out}/run.png, {result.out}/metrics.json")
    if result.failed:
        print("FAILED: " + "; ".join(result.failed))
        return 1
    print("passed" + (f" ({len(maxima) + len(minima)} thresholds)" if maxima or minima else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
