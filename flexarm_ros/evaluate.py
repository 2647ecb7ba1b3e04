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
duration everything is stopped, ``<out>/run.png`` drawn and ``<out>/metrics.json`` written; the
metrics are printed as a table. Exit 0, or 1 when a metric misses a ``--max`` / ``--min``
threshold (each named; ``faults`` ≤ 0 is one by default: a run that ended at a fault fails unless
``--max faults=N`` says otherwise), or 2 when the run itself failed (no start, a controller that exited).

Every process runs on a ROS_DOMAIN_ID of its own (derived from this process), on loopback: a sim
you have running elsewhere is neither disturbed nor heard.

From pytest (see test/test_example_controller_evaluation.py)::

    from flexarm_ros.evaluate import Scenario, evaluate
    result = evaluate(Scenario(target=[0.6, -0.8], duration=6.0), "python -m my_pkg.my_controller",
                      config="config/thick_arm.yaml", out=tmp_path)
    assert result.metrics["settling_time"] < 3.0
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .core.config import assignments

#: metrics (name → what), in the order printed; per-joint / per-link ones are the worst over joints / links
METRICS = {
    "rise_time": "s, 10 % → 90 % of the move, slowest joint",
    "settling_time": "s, from which every joint angle stays within tolerance of the target, whatever its rate "
                     "(inf: never; bench/controller_runs.py's 'at the target' also asks |θ̇| < 1e-2 rad/s)",
    "overshoot": "fraction of the move beyond the target, worst joint",
    "steady_state_error": "rad, |θ − target| averaged over the last 10 % of the run, worst joint",
    "residual_tip_rms": "m, RMS tip deflection v(L) after settling (the last 25 % if never settled), worst link",
    "residual_tip_peak": "m, peak |v(L)| after settling, worst link",
    "peak_root_moment": "N m, peak |root bending moment| over the run, worst link",
    "peak_torque": "N m, peak |joint effort| over the run (disturbance pulses included), worst joint",
    "tracking_rms": "rad, RMS of θ − θ_ref while the scenario's trajectory runs (nan without one), worst joint",
    "tracking_peak": "rad, peak |θ − θ_ref| while the scenario's trajectory runs (nan without one), worst joint",
    "faults": "count of /diagnostics samples at ERROR (at least 1 when the run ended at a fault)",
    "lockstep_timeouts": "count, from the sim's last /diagnostics",
}


@dataclass
class Scenario:
    """What to run: all times in simulation time (s), angles rad, torques N m.

    A trajectory to track instead of a step to a target: ``trajectory`` is a list of points
    ``{time_from_start: s, positions: [rad, ...], velocities: [rad/s, ...] (optional)}``, as a
    trajectory_msgs/JointTrajectory's; the initial state is its first point and time counts from the
    start of the run (t = 0), joint_trajectory_controller's rule. evaluate publishes it (reliable,
    transient local, header stamp 0) on ``reference_topic`` before it starts the controller, whose
    command line gets ``{reference_topic}`` replaced; target defaults to its last point, and the
    tracking metrics compare the run with it.
    """
    target: list | None = None  #: None: the trajectory's last point
    duration: float = 10.0
    initial_positions: list | None = None  #: None: the configuration's
    tolerance: float = 5e-3  #: rad, for settling
    disturbances: list = field(default_factory=list)  #: [{start, end, torque: [...]}, ...]
    payload_mass: float | None = None
    payload_inertia: float | None = None
    sim_params: dict = field(default_factory=dict)  #: extra sim parameters (name: value)
    trajectory: list = field(default_factory=list)  #: [{time_from_start, positions, velocities?}, ...]
    joint_names: list | None = None  #: of the reference trajectory; None: joint1 … jointN
    reference_topic: str = "/flexarm_eval/reference_trajectory"

    def __post_init__(self):
        if self.trajectory:
            times, P, V = self.reference_points()
            if self.target is None:
                self.target = [float(x) for x in P[-1]]
        elif self.target is None:
            raise ValueError("target: required (or a trajectory to track)")

    def reference_points(self):
        """(times (K,) s, positions (K, N) rad, velocities (K, N) rad/s or None) of the trajectory, validated."""
        from .core.trajectories import PreparedTrajectory, TrajectoryError

        times, P, V = [], [], []
        for k, pt in enumerate(self.trajectory):
            if not isinstance(pt, dict) or "time_from_start" not in pt or "positions" not in pt:
                raise ValueError(f"trajectory[{k}]: need time_from_start and positions")
            unknown = set(pt) - {"time_from_start", "positions", "velocities"}
            if unknown:
                raise ValueError(f"trajectory[{k}]: unknown key {sorted(unknown)[0]!r}")
            times.append(pt["time_from_start"])
            P.append(pt["positions"])
            V.append(pt.get("velocities"))
        if any(v is None for v in V) and not all(v is None for v in V):
            raise ValueError("trajectory: velocities on every point or on none")
        try:
            times = np.asarray(times, dtype=float)
            P = np.asarray(P, dtype=float)
            V = None if V[0] is None else np.asarray(V, dtype=float)
            PreparedTrajectory(times, P, V)
        except (TrajectoryError, ValueError) as exc:
            raise ValueError(f"trajectory: {exc}") from None
        return times, P, V

    def reference(self, theta0, theta_dot0):
        """The trajectory as the controller tracks it from the initial state (core.trajectories.JointTrajectory)."""
        from .core.trajectories import from_waypoints

        times, P, V = self.reference_points()
        return from_waypoints(0.0, theta0, theta_dot0, times, P, V)

    def reference_message(self):
        """The trajectory as a trajectory_msgs/JointTrajectory (header stamp 0: from the first state)."""
        from builtin_interfaces.msg import Duration
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        times, P, V = self.reference_points()
        msg = JointTrajectory()
        msg.joint_names = list(self.joint_names or [f"joint{i + 1}" for i in range(P.shape[1])])
        for k, tk in enumerate(times):
            ns = int(round(tk * 1e9))
            pt = JointTrajectoryPoint(positions=P[k].tolist(),
                                      time_from_start=Duration(sec=ns // 10**9, nanosec=ns % 10**9))
            if V is not None:
                pt.velocities = V[k].tolist()
            msg.points.append(pt)
        return msg

    @classmethod
    def from_yaml(cls, path: str, **overrides) -> "Scenario":
        import yaml

        data = yaml.safe_load(Path(path).read_text()) or {}
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"{path}: unknown scenario key {sorted(unknown)[0]!r} "
                             f"(known: {', '.join(cls.__dataclass_fields__)})")
        data.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**data)

    def parameters(self) -> dict:
        """The sim parameters this scenario sets (besides the configuration file)."""
        p = {"lockstep": True, "end_time": float(self.duration), "command_timeout": 0.0, **self.sim_params}
        if self.initial_positions is not None:
            p["initial_positions"] = [float(x) for x in self.initial_positions]
        if self.payload_mass is not None:
            p["payload_mass"] = float(self.payload_mass)
        if self.payload_inertia is not None:
            p["payload_inertia"] = float(self.payload_inertia)
        if self.disturbances:
            flat = []
            for k, d in enumerate(self.disturbances):
                try:
                    flat += [float(d["start"]), float(d["end"])] + [float(x) for x in d["torque"]]
                except (KeyError, TypeError, ValueError) as exc:
                    raise ValueError(f"disturbances[{k}]: need start, end and torque (one per joint): {exc}") from None
            p["disturbance"] = flat
        return p


@dataclass
class Result:
    metrics: dict
    failed: list  #: names of the thresholds missed, with the value
    out: Path
    log: str = ""


# ---------------------------------------------------------------------------------------------- metrics
def run_metrics(cols: list[str], data: np.ndarray, target, theta0, tolerance: float, reference=None) -> dict:
    """The metrics of METRICS (but faults and timeouts) from a run's columns (records.read_run).

    reference: a callable t → (θ_ref, θ̇_ref, θ̈_ref) with t0 / t1 (core.trajectories.JointTrajectory), or
    None; the tracking metrics cover the samples with t0 ≤ t ≤ t1."""
    t = data[:, 0]
    keep = np.r_[True, np.diff(t) > 0]  # a paused sim republishes its last state: one row per step
    t, data = t[keep], data[keep]
    N = len(target)
    target = np.asarray(target, dtype=float)
    theta = np.column_stack([data[:, cols.index(f"theta{i + 1}")] for i in range(N)])
    th0 = np.asarray(theta0, dtype=float) if theta0 is not None else theta[0]
    err = np.abs(theta - target)
    inside = np.all(err <= tolerance, axis=1)
    outside = np.flatnonzero(~inside)
    if inside[-1]:
        settle_idx = outside[-1] + 1 if outside.size else 0
        settling = float(t[settle_idx])
    else:
        settle_idx, settling = None, math.inf
    rise, over = 0.0, 0.0
    for i in range(N):
        move = target[i] - th0[i]
        if abs(move) < 1e-12:
            continue
        frac = (theta[:, i] - th0[i]) / move
        k10 = np.flatnonzero(frac >= 0.1)
        k90 = np.flatnonzero(frac >= 0.9)
        rise = max(rise, float(t[k90[0]] - t[k10[0]]) if k10.size and k90.size else math.inf)
        over = max(over, float(max(0.0, frac.max() - 1.0)))
    tail = t >= t[-1] - 0.1 * (t[-1] - t[0])
    sse = float(np.max(np.mean(err[tail], axis=0)))
    after = slice(settle_idx, None) if settle_idx is not None else (t >= t[-1] - 0.25 * (t[-1] - t[0]))
    tips = [data[:, cols.index(f"tip_v{i + 1}")] for i in range(N)]
    moments = [data[:, cols.index(f"root_moment{i + 1}")] for i in range(N)]
    res_rms = max(float(np.sqrt(np.nanmean(v[after] ** 2))) if np.isfinite(v[after]).any() else math.nan
                  for v in tips)
    res_peak = max(float(np.nanmax(np.abs(v[after]))) if np.isfinite(v[after]).any() else math.nan for v in tips)
    peak_m = max(float(np.nanmax(np.abs(m))) if np.isfinite(m).any() else math.nan for m in moments)
    tau = np.column_stack([data[:, cols.index(f"tau{i + 1}")] for i in range(N)])
    track_rms = track_peak = math.nan
    if reference is not None:
        during = (t >= reference.t0) & (t <= reference.t1)
        if during.any():
            dev = theta[during] - np.array([reference(tk)[0] for tk in t[during]])
            track_rms = float(np.max(np.sqrt(np.mean(dev ** 2, axis=0))))
            track_peak = float(np.max(np.abs(dev)))
    return {"tracking_rms": track_rms, "tracking_peak": track_peak, "rise_time": rise, "settling_time": settling, "overshoot": over, "steady_state_error": sse,
            "residual_tip_rms": res_rms, "residual_tip_peak": res_peak, "peak_root_moment": peak_m,
            "peak_torque": float(np.max(np.abs(tau)))}


def diagnostics_of(bag: Path) -> tuple[int, int]:
    """(samples at ERROR, last lockstep_timeouts) from the /diagnostics of a bag."""
    from .records import diagnostics

    errors, timeouts = 0, 0
    for _, level, kv in diagnostics(bag):
        errors += level == 2
        timeouts = int(kv.get("lockstep_timeouts", timeouts))
    return errors, timeouts


def check(metrics: dict, maxima: dict, minima: dict) -> list[str]:
    failed = []
    for name, limit in maxima.items():
        v = metrics[name]
        if not (v <= limit):  # NaN fails too
            failed.append(f"{name} = {v:.6g} > {limit:g}")
    for name, limit in minima.items():
        v = metrics[name]
        if not (v >= limit):
            failed.append(f"{name} = {v:.6g} < {limit:g}")
    return failed


def table(metrics: dict) -> str:
    rows = ["| metric | value | what |", "|---|---|---|"]
    rows += [f"| {k} | {metrics[k]:.6g} | {METRICS[k]} |" for k in METRICS]
    return "\n".join(rows)


# ---------------------------------------------------------------------------------------------- the run
def _env() -> dict:
    from .ros.dds import ensure_loopback

    env = ensure_loopback(dict(os.environ))
    env["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 80)  # its own: a sim running elsewhere is not heard
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _ros_value(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


def _wait_line(path: Path, text: str, proc, timeout: float) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in path.read_text():
            return
        if proc.poll() is not None:
            raise RuntimeError(f"{path.stem} exited with {proc.returncode} before '{text}':\n{path.read_text()[-2000:]}")
        time.sleep(0.05)
    raise RuntimeError(f"no '{text}' from {path.stem} within {timeout:g} s:\n{path.read_text()[-2000:]}")


def _stop(proc, name: str, logs: list) -> None:
    if proc is None:
        return
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGINT)
        except ProcessLookupError:
            pass
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5)
    logs.append(name)


def evaluate(scenario: Scenario, controller: str, config: str | None = None, out: str | Path = "evaluation",
             maxima: dict | None = None, minima: dict | None = None, progress: bool = False,
             start_timeout: float = 300.0) -> Result:
    """Run `controller` (a command line) against the sim in lockstep on `scenario`; the Result's metrics
    and the thresholds missed. Raises RuntimeError when the run itself fails (the reason and the logs)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "bag"
    if bag.exists():
        raise ValueError(f"out: {bag} exists already (choose another --out)")
    env = _env()
    cmd = [sys.executable, "-m", "flexarm_ros.sim", "--ros-args"]
    if config:
        cmd += ["--params-file", str(config)]
    for k, v in scenario.parameters().items():
        cmd += ["-p", f"{k}:={_ros_value(v)}"]
    sim_log, rec_log, ctl_log = out / "sim.log", out / "record.log", out / "controller.log"
    target_text = "[" + ", ".join(repr(float(x)) for x in scenario.target) + "]"
    ctl_cmd = controller.replace("{target}", target_text).replace("{reference_topic}", scenario.reference_topic)
    sim = rec = ctl = None
    stopped: list = []
    t_end = float(scenario.duration)
    observer = None
    try:
        # each child in its own process group: Ctrl-C of a launch file reaches all it started
        sim = subprocess.Popen(cmd, stdout=sim_log.open("w"), stderr=subprocess.STDOUT, env=env,
                               start_new_session=True)
        _wait_line(sim_log, "waiting for the first command", sim, start_timeout)
        rec = subprocess.Popen([sys.executable, "-m", "flexarm_ros.record", "-o", str(bag), "--discover", "10"],
                               stdout=rec_log.open("w"), stderr=subprocess.STDOUT, env=env, start_new_session=True)
        _wait_line(rec_log, "recording", rec, start_timeout)
        observer = _Observer(int(env["ROS_DOMAIN_ID"]),
                             (scenario.reference_topic, scenario.reference_message()) if scenario.trajectory else None)
        ctl = subprocess.Popen(ctl_cmd, shell=True, stdout=ctl_log.open("w"), stderr=subprocess.STDOUT, env=env,
                               start_new_session=True)
        observer.follow(sim_log, sim, ctl, t_end, progress)
    finally:
        for proc, name in ((ctl, "controller"), (rec, "record"), (sim, "sim")):
            _stop(proc, name, stopped)
        if observer is not None:
            observer.close()
    from .plot import plot_run
    from .records import read_run

    cols, data = read_run(str(bag))
    theta0 = scenario.initial_positions
    N = len(scenario.target)
    reference = scenario.reference(data[0, cols.index("theta1"):cols.index("theta1") + N],
                                   data[0, cols.index("theta_dot1"):cols.index("theta_dot1") + N]) \
        if scenario.trajectory else None
    metrics = run_metrics(cols, data, scenario.target, theta0 if theta0 is not None else None, scenario.tolerance,
                          reference)
    metrics["faults"], metrics["lockstep_timeouts"] = diagnostics_of(bag)
    if "]: fault: " in sim_log.read_text():  # the run ended at the fault, maybe before /diagnostics said so
        metrics["faults"] = max(metrics["faults"], 1)
    # a run that ended at a fault fails unless the caller set its own faults threshold
    failed = check(metrics, {"faults": 0, **(maxima or {})}, minima or {})
    ref_curve = None
    if reference is not None:
        t_ref = np.linspace(0.0, min(float(data[-1, 0]), reference.t1 + 0.5), 400)
        ref_curve = (t_ref, np.array([reference(tk)[0] for tk in t_ref]))
    from .records import fault_time

    plot_run(cols, data, str(out / "run.png"), f"evaluate: {Path(config).name if config else 'default arm'}, "
             + (f"trajectory to {target_text}" if reference is not None else f"target {target_text}"), ref_curve,
             target=scenario.target, fault_time=fault_time(str(bag)))
    write_metrics(out / "metrics.json", {"scenario": asdict(scenario), "controller": ctl_cmd, "config": config,
                                         "metrics": metrics, "failed": failed})
    return Result(metrics, failed, out)


def strict_json(value):
    """value with every non-finite float replaced by None (JSON has no NaN or Infinity: a strict parser,
    e.g. JavaScript's JSON.parse, refuses the bare tokens Python writes by default)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value


def write_metrics(path: Path, document: dict) -> None:
    """metrics.json: strict JSON. A metric that does not apply (NaN: tracking_* without a trajectory) or
    was never reached (inf: settling_time, rise_time) is null there; ``nonfinite`` says which was which."""
    metrics = document.get("metrics", {})
    nonfinite = {k: ("inf" if v > 0 else "-inf") if math.isinf(v) else "nan"
                 for k, v in metrics.items() if isinstance(v, float) and not math.isfinite(v)}
    path.write_text(json.dumps(strict_json({**document, "nonfinite": nonfinite}), indent=2, default=str,
                               allow_nan=False))


class _Observer:
    """evaluate's own node (on the run's domain): the scenario's reference trajectory published (reliable,
    transient local) before the controller starts, and /clock for the progress bar."""

    def __init__(self, domain_id: int, reference=None):
        from .ros.dds import ensure_loopback

        ensure_loopback()
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile
        from rosgraph_msgs.msg import Clock

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("flexarm_evaluate", context=self.context)
        self.now = 0.0
        self.node.create_subscription(Clock, "/clock", self._clock, 10)
        if reference is not None:
            topic, msg = reference
            pub = self.node.create_publisher(type(msg), topic, QoSProfile(depth=1,
                                                                          durability=DurabilityPolicy.TRANSIENT_LOCAL))
            pub.publish(msg)  # kept by the publisher for a controller that subscribes later
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _clock(self, m) -> None:
        self.now = m.clock.sec + m.clock.nanosec * 1e-9

    def follow(self, sim_log: Path, sim, ctl, t_end: float, progress: bool) -> None:
        """Until the sim logs that it reached end_time (lockstep: at exactly t_end) or a fault (it then holds
        its last state for ever: the run ends there, the fault counted in the metrics), with a progress bar
        of simulation time read from /clock."""
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=t_end, unit="s sim", bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s sim [{elapsed}]")
        try:
            while not any(mark in (text := sim_log.read_text()) for mark in ("end_time reached", "]: fault: ")):
                self.executor.spin_once(timeout_sec=0.1)
                if bar is not None:
                    bar.n = min(self.now, t_end)
                    bar.refresh()
                if sim.poll() is not None:
                    raise RuntimeError(f"the sim exited with {sim.returncode}:\n{sim_log.read_text()[-2000:]}")
                if ctl.poll() is not None and ctl.returncode != 0:
                    raise RuntimeError(f"the controller exited with {ctl.returncode} at t = {self.now:.3f} s "
                                       "(its log: controller.log)")
            if bar is not None:
                bar.n = t_end if "end_time reached" in text else min(self.now, t_end)
                bar.refresh()
            time.sleep(0.3)  # the recorder holds samples 0.2 s to order them
        finally:
            if bar is not None:
                bar.close()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def _limits(items) -> dict:
    out = {}
    for item in items or []:
        name, _, value = item.partition("=")
        if name not in METRICS:
            raise ValueError(f"threshold {item!r}: unknown metric {name!r} (known: {', '.join(METRICS)})")
        out[name] = float(value)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="evaluate", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="metrics:\n" + "\n".join(f"  {k}: {v}" for k, v in METRICS.items()))
    p.add_argument("--controller", required=True, help="command line that starts the controller ({target} replaced)")
    p.add_argument("--config", default=None, help="sim parameter file (config/*.yaml)")
    p.add_argument("--scenario", default=None, help="scenario YAML (keys of Scenario: target, duration, ...)")
    p.add_argument("--target", default=None, help="target joint angles, rad, e.g. \"[0.6, -0.8]\"")
    p.add_argument("--duration", type=float, default=None, help="s of simulation time (default 10)")
    p.add_argument("--tolerance", type=float, default=None, help="rad, settling band (default 5e-3)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="an extra sim parameter")
    p.add_argument("--out", default="evaluation", help="directory for bag/, run.png, metrics.json")
    p.add_argument("--max", action="append", default=[], metavar="METRIC=VALUE", help="fail above this")
    p.add_argument("--min", action="append", default=[], metavar="METRIC=VALUE", help="fail below this")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    import yaml

    try:
        maxima, minima = _limits(a.max), _limits(a.min)
        extra = assignments(a.set)
        target = yaml.safe_load(a.target) if a.target else None
        if a.scenario:
            sc = Scenario.from_yaml(a.scenario, target=target, duration=a.duration, tolerance=a.tolerance)
        elif target is None:
            raise ValueError("--target (or --scenario) is required")
        else:
            sc = Scenario(target=target, **{k: v for k, v in (("duration", a.duration), ("tolerance", a.tolerance))
                                            if v is not None})
        sc.sim_params.update(extra)
        result = evaluate(sc, a.controller, a.config, a.out, maxima, minima, progress=not a.quiet)
    except (ValueError, OSError) as exc:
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
