"""Node benchmark: `sim` in real time, measured from a second process (an executor spinning in a thread).

    python bench/bench_node.py [--seconds 10] [--config config/thin_arm.yaml] [--load]
                               [-p dt:=0.0002 -p publish_rate:=5000.0 ...] [--startup]

Prints a markdown table: joint states received per wall second; samples lost; the simulator's
own achieved real-time factor, lag and overrun / slip counters (from /diagnostics); inter-arrival
period at the subscriber (p50, p99, max), both at its Python callback and at DDS reception (the
reception timestamp Fast DDS' receive thread gives each sample: the callback's figure minus the
listener's own scheduling, which on a shared 2-core machine is most of the jitter); CPU use of the sim process (user + system time over wall
time, 100 % = one core); latency from publishing a torque command to the first joint state whose
effort carries it (p50, p99, max, and how many commands were seen at all), at the callback and
at DDS reception. --load runs a CPU-bound
process beside the sim for the whole measurement (the machine has 2 cores). --startup instead
measures seconds from launch to the first /joint_states with a cold and a warm compiled-code cache.
DDS stays on loopback (config/fastdds_loopback.xml).
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))

from flexarm_ros.harness.loopback import ensure_loopback  # noqa: E402

ensure_loopback()

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from machine import burn  # noqa: E402 (bench/)
from rosutil import SimProcess, spin_in_thread, stamp_s  # noqa: E402


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Listener(Node):
    def __init__(self):
        super().__init__("flexarm_bench")
        self.arrivals: list = []
        self.diag: dict = {}
        self.create_subscription(JointState, "/joint_states", self._js, 10000)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10)
        self.pub = self.create_publisher(Float64MultiArray, "/flexarm_sim/effort_commands", 10)

    def _js(self, m, info):
        # the Python callback's time, and the DDS reception time (the subscriber's receive thread,
        # system clock ns): the difference is the listener's own scheduling
        self.arrivals.append((time.perf_counter(), stamp_s(m), m.effort[0], info["received_timestamp"]))

    def _diag(self, m):
        st = m.status[0]
        self.diag = {kv.key: kv.value for kv in st.values}


def parse_params(items) -> dict:
    out = {}
    for it in items or []:
        k, v = it.split(":=", 1)
        # as ros2 run reads `-p name:=value`: 50 is an integer, 50.0 a double, anything else a string
        if v.lstrip("-").isdigit():
            out[k] = int(v)
        elif v.replace(".", "", 1).replace("e-", "", 1).replace("e", "", 1).isdigit():
            out[k] = float(v)
        else:
            out[k] = v
    return out


def measure(a) -> dict:
    node = Listener()
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    spin = spin_in_thread(ex)
    params = {"command_timeout": 0.0, **parse_params(a.param)}
    sim = SimProcess(params_file=a.config, params=params)
    stop = multiprocessing.Event()
    hog = None
    try:
        end = time.monotonic() + 60
        while not node.arrivals and time.monotonic() < end:
            if not sim.alive():
                raise SystemExit(f"sim exited:\n{sim.output()}")
            time.sleep(0.05)
        if a.load:
            hog = multiprocessing.Process(target=burn, args=(stop,), daemon=True)
            hog.start()
        time.sleep(2.0)  # settle
        n0 = len(node.arrivals)
        c0, w0 = cpu_seconds(sim.proc.pid), time.perf_counter()
        # torque commands every 20 ms through the window: latency, and the load a controller adds
        sent = []
        k = 0
        while time.perf_counter() - w0 < a.seconds:
            k += 1
            value = 1e-6 * k
            t_pub, t_pub_ns = time.perf_counter(), time.time_ns()
            node.pub.publish(Float64MultiArray(data=[value, 0.0] + [0.0] * (a.joints - 2)))
            sent.append((t_pub, value, t_pub_ns))
            time.sleep(0.02)
        time.sleep(0.3)
        c1, w1 = cpu_seconds(sim.proc.pid), time.perf_counter()
        window = [x for x in node.arrivals[n0:] if w0 <= x[0] <= w1]
        diag = dict(node.diag)
    finally:
        stop.set()
        if hog is not None:
            hog.join(2)
        sim.stop()
        ex.shutdown()
        spin.join(5.0)
        node.destroy_node()
    arr = np.array([w[:3] for w in window])
    t, stamps = arr[:, 0], arr[:, 1]
    received_ns = np.array([w[3] for w in window], dtype=np.int64)
    first, first_dds = {}, {}
    for tw, _, e, rx in window:
        first.setdefault(round(e * 1e6), tw)
        first_dds.setdefault(round(e * 1e6), rx)
    lat = np.array([first[round(v * 1e6)] - tp for tp, v, _ in sent if round(v * 1e6) in first]) * 1e3
    lat_dds = np.array([first_dds[round(v * 1e6)] - tn for _, v, tn in sent if round(v * 1e6) in first_dds]) * 1e-6
    period = np.median(np.diff(stamps))
    gaps = np.diff(t) * 1e3
    gaps_dds = np.diff(received_ns) * 1e-6
    return dict(rate=len(window) / (w1 - w0), sim_per_wall=(stamps[-1] - stamps[0]) / (t[-1] - t[0]),
                lost=int(np.sum(np.round(np.diff(stamps) / period) - 1)), n=len(window), diag=diag,
                gaps=gaps, cpu=100 * (c1 - c0) / (w1 - w0), lat=lat, sent=len(sent), period=period,
                gaps_dds=gaps_dds, lat_dds=lat_dds)


def startup(a) -> None:
    """Seconds from launch to the first /joint_states, cold and warm numba cache (a fresh cache directory).

    A fresh listener per launch, as a user's controller would be.
    """
    cache = tempfile.mkdtemp(prefix="flexarm_numba_")
    rows = []
    try:
        for label in ("cold cache", "warm cache", "warm cache"):
            node = Listener()
            ex = SingleThreadedExecutor()
            ex.add_node(node)
            spin = spin_in_thread(ex)
            t0 = time.perf_counter()
            sim = SimProcess(params_file=a.config, env={"NUMBA_CACHE_DIR": cache})
            while not node.arrivals and time.perf_counter() - t0 < 120:
                time.sleep(0.01)
            rows.append((label, node.arrivals[0][0] - t0 if node.arrivals else float("nan")))
            sim.stop()
            ex.shutdown()
            spin.join(5.0)
            node.destroy_node()
            time.sleep(1.0)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    from machine import machine

    print(machine())
    print(f"config: {Path(a.config).name}; NUMBA_CACHE_DIR a new empty directory, then reused")
    print("| start | seconds from launch to the first /joint_states at a listener |")
    print("|---|---|")
    for label, s in rows:
        print(f"| {label} | {s:.2f} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--config", default=str(ROOT / "config" / "thin_arm.yaml"))
    p.add_argument("--load", action="store_true", help="run a CPU-bound process beside the sim")
    p.add_argument("-p", "--param", action="append", help="extra sim parameter, name:=value")
    p.add_argument("--joints", type=int, default=2)
    p.add_argument("--startup", action="store_true")
    a = p.parse_args()
    sys.setswitchinterval(1e-4)  # the receiving thread must not wait on the publishing one for the GIL
    from flexarm_ros.harness.domains import reserve_into_environment  # noqa: E402

    reserve_into_environment()  # its own, reserved on this host: no cross-talk with a sim you run
    rclpy.init()
    try:
        if a.startup:
            return startup(a)
        r = measure(a)
    finally:
        rclpy.try_shutdown()
    d, gaps, lat = r["diag"], r["gaps"], r["lat"]
    extra = " ".join(a.param or [])
    from machine import machine

    print(machine())
    print(f"config: {Path(a.config).name} {extra}, real time, {a.seconds:g} s window"
          f"{', beside a CPU-bound process' if a.load else ''}")
    print("| metric | value |")
    print("|---|---|")
    print(f"| joint states received per wall second | {r['rate']:.1f} Hz |")
    print(f"| simulated time per wall time, at the subscriber | {r['sim_per_wall']:.4f} |")
    print(f"| samples lost (stamp gaps) | {r['lost']} of {r['n']} |")
    print(f"| achieved real-time factor (sim, /diagnostics) | {d.get('achieved_real_time_factor')} |")
    print(f"| lag now / max since start (sim) | {d.get('lag_ms')} / {d.get('max_lag_ms')} ms |")
    print(f"| step overruns / deadline slips since start (sim) | {d.get('step_overruns')} / {d.get('deadline_slips')}"
          f" of {d.get('steps')} steps |")
    gd = r["gaps_dds"]
    print(f"| inter-arrival period p50 / p99 / max, at the listener's callback | {np.percentile(gaps, 50):.3f} / "
          f"{np.percentile(gaps, 99):.3f} / {gaps.max():.3f} ms |")
    print(f"| inter-arrival period p50 / p99 / max, at DDS reception | {np.percentile(gd, 50):.3f} / "
          f"{np.percentile(gd, 99):.3f} / {gd.max():.3f} ms |")
    print(f"| sim CPU use (user + system) | {r['cpu']:.0f} % of one core |")
    if lat.size:
        print(f"| torque command → first joint state carrying it, p50 / p99 / max | "
              f"{np.percentile(lat, 50):.2f} / {np.percentile(lat, 99):.2f} / {lat.max():.2f} ms "
              f"({lat.size} of {r['sent']} commands seen) |")
        ld = r["lat_dds"]
        print(f"| … to its DDS reception at the listener, p50 / p99 / max | {np.percentile(ld, 50):.2f} / "
              f"{np.percentile(ld, 99):.2f} / {ld.max():.2f} ms |")
        # compare with bench_lockstep.py --sweep-delay: the delay the recipe tolerates, in steps
        dt_ms = 1e3 * r["period"]
        print(f"| loop delay this machine gave in real time (command → state at DDS reception) | "
              f"p50 {np.percentile(ld, 50) / dt_ms:.1f} / p99 {np.percentile(ld, 99) / dt_ms:.1f} / max "
              f"{ld.max() / dt_ms:.1f} steps of {dt_ms:g} ms (lockstep's command_delay_steps to compare) |")


if __name__ == "__main__":
    main()
