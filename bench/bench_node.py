"""Node benchmark: `sim` publishing at 1 kHz in real time, measured from a second process.

    python bench/bench_node.py [--seconds 10] [--config config/thin_arm.yaml]

Prints: achieved joint-state rate at the subscriber (messages per wall
second) and the simulator's own achieved real-time factor and overrun count
(from /diagnostics); inter-arrival period jitter at the subscriber (p50, p99,
max, ms); CPU use of the sim process (user + system time over wall time,
100 % = one core); and the latency from publishing a torque command to the
first joint state whose effort reflects it (p50, p99, max over N commands).
DDS stays on loopback (config/fastdds_loopback.xml).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))

from flexarm_ros.ros.dds import ensure_loopback  # noqa: E402

ensure_loopback()
os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 200 + 1))

import rclpy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from rosutil import Probe, SimProcess, stamp_s  # noqa: E402


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--config", default=str(ROOT / "config" / "thin_arm.yaml"))
    p.add_argument("--commands", type=int, default=100)
    a = p.parse_args()
    rclpy.init()
    probe = Probe("flexarm_bench")
    arrivals = []
    probe.create_subscription(JointState, "/joint_states", lambda m: arrivals.append((time.perf_counter(), m)),
                              10000)
    sim = SimProcess(params_file=a.config, params={"command_timeout": 0.0, "diagnostics_rate": 1.0})
    try:
        probe.wait_for_sim(sim)
        probe.spin_for(2.0)  # settle
        arrivals.clear()
        c0, w0 = cpu_seconds(sim.proc.pid), time.perf_counter()
        probe.spin_for(a.seconds)
        c1, w1 = cpu_seconds(sim.proc.pid), time.perf_counter()
        window = list(arrivals)
        diag = probe.last_diag()

        # latency: a new torque value each time, until a joint state carries it
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        lat = []
        for k in range(a.commands):
            value = 0.001 * (k + 1)
            arrivals.clear()
            t_pub = time.perf_counter()
            pub.publish(Float64MultiArray(data=[value, 0.0]))
            end = t_pub + 1.0
            while time.perf_counter() < end:
                rclpy.spin_once(probe, timeout_sec=0.001)
                hit = [t for t, m in arrivals if abs(m.effort[0] - value) < 1e-12]
                if hit:
                    lat.append(hit[0] - t_pub)
                    break
            probe.spin_for(0.02)
    finally:
        sim.stop()
        probe.destroy_node()
        rclpy.shutdown()

    t = np.array([w for w, _ in window])
    stamps = np.array([stamp_s(m) for _, m in window])
    gaps = np.diff(t) * 1e3
    lat_ms = np.array(lat) * 1e3
    print(f"config: {Path(a.config).name}, publish_rate 1000 Hz, real_time_factor 1, {a.seconds:g} s window")
    print("| metric | value |")
    print("|---|---|")
    print(f"| joint states received per wall second | {len(window) / (w1 - w0):.1f} Hz |")
    print(f"| simulated time per wall time, at the subscriber | {(stamps[-1] - stamps[0]) / (t[-1] - t[0]):.4f} |")
    print(f"| samples lost (stamp gaps > 1 ms) | {int(np.sum(np.round(np.diff(stamps) * 1e3) - 1))} of "
          f"{int(round((stamps[-1] - stamps[0]) * 1e3))} |")
    print(f"| achieved real-time factor (sim, /diagnostics) | {diag.get('achieved_real_time_factor')} |")
    print(f"| step overruns / deadline slips since start (sim) | {diag.get('step_overruns')} / "
          f"{diag.get('deadline_slips')} over {float(diag.get('sim_time', 0)):.1f} s |")
    print(f"| inter-arrival period p50 / p99 / max | {np.percentile(gaps, 50):.3f} / {np.percentile(gaps, 99):.3f}"
          f" / {gaps.max():.3f} ms |")
    print(f"| sim CPU use (user + system) | {100 * (c1 - c0) / (w1 - w0):.0f} % of one core |")
    if lat_ms.size:
        print(f"| torque command → first joint state reflecting it, p50 / p99 / max | "
              f"{np.percentile(lat_ms, 50):.2f} / {np.percentile(lat_ms, 99):.2f} / {lat_ms.max():.2f} ms "
              f"({lat_ms.size} of {a.commands} commands) |")


if __name__ == "__main__":
    main()
