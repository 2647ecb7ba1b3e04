"""Soak benchmark: `sim` in real time for N minutes with a valid torque command every 10 ms.

    python bench/soak_node.py [--minutes 10] [--config config/thin_arm.yaml]

Prints: simulated time against wall time at the end (drift), the largest gap between consecutive
/joint_states stamps (sim time) and between arrivals (wall time), samples lost, RSS of the sim
process at the start and the end, the sim's overrun / slip counters and its CPU use. DDS on loopback.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))

from flexarm_ros.harness.loopback import ensure_loopback  # noqa: E402

ensure_loopback()
from flexarm_ros.harness.domains import reserve_into_environment  # noqa: E402

reserve_into_environment()  # its own, reserved on this host: no cross-talk with a sim you run

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from bench_node import Listener, cpu_seconds  # noqa: E402
from rosutil import SimProcess, spin_in_thread  # noqa: E402
from flexarm_ros.harness.processes import rss_mb  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=10.0)
    p.add_argument("--config", default=str(ROOT / "config" / "thin_arm.yaml"))
    a = p.parse_args()
    sys.setswitchinterval(1e-4)
    rclpy.init()
    node = Listener()
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    spin = spin_in_thread(ex)
    sim = SimProcess(params_file=a.config, params={"diagnostics_rate": 1.0})
    stats = {"max_stamp_gap": 0.0, "max_wall_gap": 0.0, "lost": 0, "n": 0}
    try:
        while not node.arrivals:
            time.sleep(0.05)
        time.sleep(1.0)
        rss0 = rss_mb(sim.proc.pid)
        c0, w0 = cpu_seconds(sim.proc.pid), time.perf_counter()
        s0 = node.arrivals[-1][1]
        last = None
        k = 0

        def fold():  # the arrivals into the statistics, then dropped (bounded memory)
            nonlocal last
            batch, node.arrivals = node.arrivals, []
            for tw, ts, *_ in batch:
                if last is not None:
                    stats["max_stamp_gap"] = max(stats["max_stamp_gap"], ts - last[1])
                    stats["max_wall_gap"] = max(stats["max_wall_gap"], tw - last[0])
                    stats["lost"] += max(0, int(round((ts - last[1]) / 1e-3)) - 1)
                last = (tw, ts)
                stats["n"] += 1

        node.arrivals = []
        while time.perf_counter() - w0 < 60 * a.minutes:
            k += 1
            node.pub.publish(Float64MultiArray(data=[float(np.sin(0.01 * k)), 0.1 * float(np.cos(0.01 * k))]))
            time.sleep(0.01)
            if k % 100 == 0:
                fold()
        time.sleep(0.05)
        fold()
        w1 = time.perf_counter()
        c1 = cpu_seconds(sim.proc.pid)
        s1 = last[1]
        rss1 = rss_mb(sim.proc.pid)
        diag = dict(node.diag)
    finally:
        sim.stop()
        ex.shutdown()
        spin.join(5.0)  # the spinning thread ends before the interpreter does
        node.destroy_node()
        rclpy.try_shutdown()
    print(f"config: {Path(a.config).name}, real time, {a.minutes:g} min, a torque command every 10 ms")
    print("| metric | value |")
    print("|---|---|")
    print(f"| simulated − wall time over the run (last sample vs its arrival) | "
          f"{1e3 * ((s1 - s0) - (last[0] - w0)):.1f} ms of {w1 - w0:.0f} s |")
    print(f"| largest stamp gap / arrival gap | {1e3 * stats['max_stamp_gap']:.1f} / {1e3 * stats['max_wall_gap']:.1f} ms |")
    print(f"| samples lost | {stats['lost']} of {stats['n']} |")
    print(f"| sim RSS start → end | {rss0:.0f} → {rss1:.0f} MB |")
    print(f"| overruns / slips (sim) | {diag.get('step_overruns')} / {diag.get('deadline_slips')} of "
          f"{diag.get('steps')} steps; max lag {diag.get('max_lag_ms')} ms |")
    print(f"| rejected commands / callback errors | {diag.get('rejected_commands')} / {diag.get('callback_errors')} |")
    print(f"| sim CPU use | {100 * (c1 - c0) / (w1 - w0):.0f} % of one core |")


if __name__ == "__main__":
    main()
