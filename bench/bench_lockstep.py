"""Lockstep benchmark: closed-loop steps per wall second with pd_controller in another process, the round
trip, where the time goes, and the loop delay the README recipe tolerates.

    python bench/bench_lockstep.py [--seconds 5] [--runs 3]      # throughput (simulated seconds per run)
    python bench/bench_lockstep.py --sweep-delay [--max 64]       # largest command_delay_steps that still settles
    python bench/bench_lockstep.py --sweep-delay --recipe geared --max 256   # the same for the real-time recipe

Throughput: the sim (thick arm, 1 % damping, lockstep, 1 kHz) and pd_controller (the README recipe)
as two processes, nothing else on the loop: every figure comes from the sim's /diagnostics (10 Hz).
Printed per run: steps per wall second (the step count between two /diagnostics samples against
their arrival times), the round trip as the sim measures it (p50 / p99 of the last 1 000: from the
gate's opening, before the state is published, to the answer taken), and the sim's split:
stepping + publishing (loop_busy_s) against waiting for the answer (lockstep_wait_s: DDS both ways
and the controller's computation); then the floor: the round trip of a bare message between two
Python processes on the same DDS profile. --tip-feedback has pd_controller read the two tip
topics too (as it did at every step before it subscribed them only with tip feedback on).
--listener adds a third process on the loop, a
subscriber to every /joint_states sample (as a recorder is), and prints the step period it sees:
what an observer costs on a 2-core machine.

Sweep: a recipe (bench/recipes.py; default the lockstep one, `direct`) with command_delay_steps d
(each answer applied d steps after the state it answers), 10 s of simulation time (--sim-seconds); d
doubles until two in a row fail, then the gap is bisected; prints the largest d that settles — "stable up to d ms of loop delay" at dt = 1 ms.
Every figure says which machine it came from (the speed of a 10⁷-iteration Python loop).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))
sys.path.insert(0, str(ROOT / "bench"))

from flexarm_ros.harness.loopback import ensure_loopback  # noqa: E402

ensure_loopback()
# its own domain, reserved on this host (the echo child of the floor run is given its parent's)
from flexarm_ros.harness.domains import reserve  # noqa: E402

DOMAIN = os.environ.get("FLEXARM_BENCH_DOMAIN") or str(reserve(avoid=os.environ.get("ROS_DOMAIN_ID")))
os.environ["ROS_DOMAIN_ID"] = DOMAIN

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from controller_runs import RECIPES, Watch, one_lockstep_run  # noqa: E402
from machine import machine  # noqa: E402

SIM_PARAMS, PD_PARAMS, _ = RECIPES["direct"]  #: throughput: the README's lockstep recipe

# controller_runs reserved a domain of its own on import: ours (and the echo child's) wins
os.environ["ROS_DOMAIN_ID"] = DOMAIN
from rosutil import SimProcess, spin_in_thread  # noqa: E402


class Listener(Node):
    """The sim's /diagnostics with their arrival times; with joint_states, every /joint_states arrival too."""

    def __init__(self, joint_states: bool = False):
        super().__init__("flexarm_bench_lockstep")
        self.arrivals: list = []
        self.diag: dict = {}
        self.diags: list = []  #: (arrival s, the key values) of every /diagnostics sample
        if joint_states:
            self.create_subscription(JointState, "/joint_states", self._js, 10000)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 100)

    def _js(self, m, info):
        self.arrivals.append((info["received_timestamp"] * 1e-9, m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))

    def _diag(self, m, info):
        self.diag = {kv.key: kv.value for kv in m.status[0].values}
        self.diags.append((info["received_timestamp"] * 1e-9, self.diag))


def echo() -> None:
    """--echo: answer every /flexarm_bench/ping with the same message on /flexarm_bench/pong (the floor run)."""
    from std_msgs.msg import Float64MultiArray

    from flexarm_ros.ros.direct import DirectReader, NeverExecuted

    rclpy.init()
    n = rclpy.create_node("flexarm_bench_echo")
    pub = n.create_publisher(Float64MultiArray, "/flexarm_bench/pong", 10)
    sub = n.create_subscription(Float64MultiArray, "/flexarm_bench/ping", lambda m: None, 10,
                                callback_group=NeverExecuted())
    reader = DirectReader(n.context, [(sub, None)])
    try:
        while rclpy.ok():
            reader.wait(0.5)
            reader.take_all(lambda _d, m, _i: pub.publish(m))
    except KeyboardInterrupt:
        pass


def floor(n_trips: int = 2000) -> tuple[float, float]:
    """Round trip p50 / p99 (ms) of a bare message between two Python processes over the same DDS
    profile, no executor on either side and nothing computed: what any lockstep step costs at least."""
    import subprocess

    from std_msgs.msg import Float64MultiArray

    from flexarm_ros.ros.direct import DirectReader, NeverExecuted

    proc = subprocess.Popen([sys.executable, __file__, "--echo"],
                            env={**os.environ, "FLEXARM_BENCH_DOMAIN": os.environ["ROS_DOMAIN_ID"]})
    n = rclpy.create_node("flexarm_bench_ping")
    try:
        pub = n.create_publisher(Float64MultiArray, "/flexarm_bench/ping", 10)
        sub = n.create_subscription(Float64MultiArray, "/flexarm_bench/pong", lambda m: None, 10,
                                    callback_group=NeverExecuted())
        reader = DirectReader(n.context, [(sub, None)])
        end = time.monotonic() + 120
        while pub.get_subscription_count() == 0 or sub.get_publisher_count() == 0:
            if time.monotonic() > end or proc.poll() is not None:
                return math.nan, math.nan  # the echo process never matched: no floor, said in the output
            time.sleep(0.05)
        time.sleep(0.5)
        msg, trips = Float64MultiArray(data=[0.0, 0.0]), []
        for _ in range(n_trips):
            t0 = time.perf_counter()
            pub.publish(msg)
            while reader.take_all(lambda *_: None) == 0:
                reader.wait(1.0)
            trips.append(time.perf_counter() - t0)
    finally:
        proc.terminate()
        proc.wait(10)
        n.destroy_node()
    rt = 1e3 * np.array(trips[n_trips // 10:])
    return float(np.percentile(rt, 50)), float(np.percentile(rt, 99))


def throughput(node: Listener, seconds: float, pd_params: dict = PD_PARAMS) -> dict:
    node.arrivals, node.diag, node.diags = [], {}, []
    sim = SimProcess(params_file=ROOT / "config" / "thick_arm.yaml",
                     params={**SIM_PARAMS, "lockstep": True, "end_time": seconds, "diagnostics_rate": 10.0})
    pd = None
    try:
        while not node.diag:
            time.sleep(0.05)
        pd = SimProcess(params=pd_params, module="flexarm_ros.pd_controller")
        while not (node.diag.get("state") == "paused" and int(node.diag.get("steps", 0)) > 0):
            time.sleep(0.05)
        diag = dict(node.diag)
    finally:
        if pd is not None:
            pd.stop()
        sim.stop()
    steps = int(diag["steps"])
    # the steady part of the run: from the first sample past 0.2 s of simulation time (the controller's
    # first callbacks, caches) to the last one still running
    samples = [(t, int(d["steps"]), d.get("state")) for t, d in node.diags]
    running = [(t, s) for t, s, state in samples if state == "running" and s > 200]
    if len(running) < 2:  # a run too short for two steady samples (a smoke run): its first step to its end
        end = next(i for i, (_, s, state) in enumerate(samples) if state == "paused" and s > 0)
        running = [(t, s) for t, s, _ in samples[:end + 1] if s > 0]
    (t0, s0), (t1, s1) = (running[0], running[-1]) if running else ((0.0, 0), (0.0, 0))
    r = {"steps_per_s": (s1 - s0) / (t1 - t0) if t1 > t0 else math.nan,
         "rt50": float(diag["lockstep_round_trip_ms_p50"]), "rt99": float(diag["lockstep_round_trip_ms_p99"]),
         "busy_ms": 1e3 * float(diag["loop_busy_s"]) / steps, "wait_ms": 1e3 * float(diag["lockstep_wait_s"]) / steps,
         "steps": steps, "timeouts": diag["lockstep_timeouts"], "stale": diag["lockstep_stale_commands"]}
    if node.arrivals:  # --listener: the step period it saw
        seen, steady = set(), []
        for a in node.arrivals:
            if a[1] >= 0.2 and a[1] not in seen:
                seen.add(a[1])
                steady.append(a[0])
        period = np.diff(steady) * 1e3
        r["period"] = f"{np.percentile(period, 50):.3f} / {np.percentile(period, 99):.3f} ms"
    return r


def sweep(watch: Watch, d_max: int, end: float, recipe: str = "direct") -> None:
    results: dict[int, bool] = {}
    sim_params, pd_params, what = RECIPES[recipe]
    print(f"recipe {recipe}: thick arm, {what}, pd_controller kp {pd_params['kp']}, kd {pd_params['kd']}")

    def trial(d: int) -> bool:
        if d not in results:
            ok, why, _ = one_lockstep_run(watch, sim_params, pd_params, d, end=end)
            results[d] = ok
            print(f"| {d} | {d} ms | {'settles' if ok else 'FAILS'} | {why} |", flush=True)
        return results[d]

    print("| command_delay_steps | loop delay (dt 1 ms) | result | detail |\n|---|---|---|---|")
    d, fails, last_ok = 0, 0, None
    while d <= d_max and fails < 2:
        if trial(d):
            last_ok, fails = d, 0
        else:
            fails += 1
        d = 1 if d == 0 else 2 * d
    if last_ok is None:
        print("the recipe does not settle even without delay")
        return
    first_fail = min((k for k, ok in results.items() if not ok and k > last_ok), default=None)
    lo, hi = last_ok, first_fail
    while hi is not None and hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if trial(mid) else (lo, mid)
    best = lo  # the largest delay that settles below the first one that fails
    print(f"\nthe README recipe {recipe} settles with up to {best} steps = {best} ms of loop delay "
          f"(lockstep, deterministic; first failure tried: {hi if hi is not None else f'none up to {d_max}'})")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per throughput run")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--tip-feedback", action="store_true",
                   help="throughput: pd_controller with tip feedback on (k_tip 1e-12: the tip topics subscribed, "
                        "published by the sim and read at every step, their effect nil)")
    p.add_argument("--listener", action="store_true",
                   help="throughput: a third process on the loop, subscribed to every /joint_states sample")
    p.add_argument("--sweep-delay", action="store_true")
    p.add_argument("--max", type=int, default=64, help="sweep: largest command_delay_steps tried")
    p.add_argument("--sim-seconds", type=float, default=10.0, help="sweep: simulated seconds per trial")
    p.add_argument("--recipe", choices=sorted(RECIPES), default="direct", help="sweep: the README recipe")
    p.add_argument("--echo", action="store_true", help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.echo:
        return echo()
    print(machine(), flush=True)
    rclpy.init()
    node = Watch() if a.sweep_delay else Listener(joint_states=a.listener)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    spinner = spin_in_thread(ex)
    try:
        if a.sweep_delay:
            sweep(node, a.max, a.sim_seconds, a.recipe)
            return
        print(f"thick arm, 1 % damping, lockstep at every 1 ms step, pd_controller in another process, "
              f"{a.seconds:g} s of simulation time per run"
              + (", a listener on every /joint_states sample" if a.listener else ", nothing else on the loop")
              + (", pd_controller reading the tip topics (k_tip 1e-12)" if a.tip_feedback else ""))
        extra = " step period at the listener p50 / p99 |" if a.listener else ""
        print("| run | closed-loop steps per wall s | round trip (sim) p50 / p99 | sim: stepping + publishing per step "
              f"| sim: waiting for the answer per step | timeouts / stale |{extra}")
        print("|---|---|---|---|---|---|" + ("---|" if a.listener else ""))
        for k in range(a.runs):
            r = throughput(node, a.seconds, {**PD_PARAMS, "k_tip": [1e-12, 1e-12]} if a.tip_feedback else PD_PARAMS)
            print(f"| {k + 1} | {r['steps_per_s']:.0f} | {r['rt50']:.3f} / {r['rt99']:.3f} ms | {r['busy_ms']:.3f} ms | "
                  f"{r['wait_ms']:.3f} ms | {r['timeouts']} / {r['stale']} |" + (f" {r['period']} |" if a.listener else ""),
                  flush=True)
        f50, f99 = floor(500 if a.seconds < 1 else 2000)
        print(f"\nfloor: a bare message's round trip between two Python processes (same DDS profile, no executor, "
              f"nothing computed) p50 / p99 {f50:.3f} / {f99:.3f} ms = at most {1e3 / f50:.0f} round trips per s")
    finally:
        rclpy.try_shutdown()
        spinner.join(5.0)
        ex.shutdown()
        node.destroy_node()


if __name__ == "__main__":
    main()
