"""Recording benchmark: `record` against an as-fast-as-possible `sim`, and the executor-based
recorder it replaced, on the same run.

    python bench/bench_record.py [--seconds 10] [--repeat 3] [--recorders drain,executor]

For each recorder and repetition: the sim (thin arm, real_time_factor 0) starts paused, the
recorder subscribes to every topic of the sim, the sim runs `--seconds` of simulated time and
pauses, the recorder stops (SIGINT) and the bag is read back with mcap-ros2-support. Prints a
markdown table: simulated seconds per wall second of the run; messages the sim published per wall
second (every message of every topic in the bag's time span, counted from the grid of stamps the
sim publishes on: joint_states and /clock at each 1 ms step, the sensors at every 10th); joint
states in the bag out of those published since the first one recorded; messages in the bag; the recorder's CPU use while the
sim ran (user + system time over wall time, 100 % = one core). The ratio row compares the kept
fractions. DDS stays on loopback (config/fastdds_loopback.xml).

`--as executor -o DIR` is the baseline recorder itself: rclpy's SingleThreadedExecutor calling one
callback per message (raw bytes, the same bag writer), as flexarm_ros' recorder did before.
"""
from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))

from flexarm_ros.harness.loopback import ensure_loopback  # noqa: E402

ensure_loopback()
if "--as" not in sys.argv:  # the baseline recorder it starts inherits the bench's domain
    from flexarm_ros.harness.domains import reserve_into_environment  # noqa: E402

    reserve_into_environment()  # its own, reserved on this host: no cross-talk with a sim you run

from bench_node import cpu_seconds  # noqa: E402


def executor_recorder(out: str) -> int:
    """The baseline: one executor callback per message."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from flexarm_ros.ros.recorder import clock_ns, get_message, register_type, sim_topics

    rclpy.init()
    node = rclpy.create_node("flexarm_record_executor")
    writer = Writer(Path(out), version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    ts = get_typestore(Stores.ROS2_JAZZY)
    found = {}
    end = time.monotonic() + 5
    while time.monotonic() < end and len(found) < 6:
        found = sim_topics(node.get_topic_names_and_types(), None)
        time.sleep(0.1)
    clock = [None]

    def callback(name, conn):
        def on(raw):
            if name == "/clock":
                clock[0] = clock_ns(raw)
            writer.write(conn, clock[0] if clock[0] is not None else time.time_ns(), raw)
        return on

    for name, typ in sorted(found.items()):
        if not register_type(ts, typ):  # as `record`: a type without a definition here is left out
            continue
        conn = writer.add_connection(name, typ, typestore=ts)
        node.create_subscription(get_message(typ), name, callback(name, conn),
                                 QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
    time.sleep(2.0)
    print("recording", flush=True)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    writer.close()
    rclpy.try_shutdown()
    return 0


def one_run(kind: str, seconds: float, work: Path) -> dict:
    from mcap_ros2.reader import read_ros2_messages
    from std_srvs.srv import SetBool

    from rosutil import Probe, SimProcess, stamp_s, wait_for_line

    probe = Probe("flexarm_bench_record_probe")
    sim = SimProcess(params_file=ROOT / "config" / "thin_arm.yaml",
                     params={"start_paused": True, "real_time_factor": 0.0, "command_timeout": 0.0,
                             "end_time": seconds})  # it pauses itself there, however far behind the probe
    bag = work / f"{kind}_{time.time_ns()}"
    log = work / f"{bag.name}.log"
    cmd = [sys.executable, "-m", "flexarm_ros.record", "-o", str(bag)] if kind == "drain" else \
        [sys.executable, __file__, "--as", "executor", "-o", str(bag)]
    try:
        probe.wait_for_sim(sim)
        with open(log, "w") as f:
            rec = subprocess.Popen(cmd, cwd=ROOT, stdout=f, stderr=subprocess.STDOUT, text=True)
        wait_for_line(log, "recording", 30)
        cpu0, t0 = cpu_seconds(rec.pid), time.monotonic()
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= seconds - 1e-9, 300, "the run")
        wall = time.monotonic() - t0
        final = round(probe.paused_stamp() * 1e3)
        cpu = cpu_seconds(rec.pid) - cpu0
        rec.send_signal(signal.SIGINT)
        rec.wait(60)
    finally:
        sim.stop()
        probe.destroy_node()
    counts: dict[str, int] = {}
    js_stamps = set()
    (mcap,) = bag.glob("*.mcap")
    for m in read_ros2_messages(str(mcap)):
        counts[m.channel.topic] = counts.get(m.channel.topic, 0) + 1
        if m.channel.topic == "/joint_states":
            h = m.ros_msg.header.stamp
            js_stamps.add(round((h.sec + h.nanosec * 1e-9) * 1e3))
    n_sensor_topics = sum(1 for t in counts if t.startswith("/flexarm_sim/") and not t.endswith(
        ("markers", "_commands", "joint_trajectory")))
    # the grid the sim published on while running: 2 per step, the sensors every 10th step
    published = 2 * final + n_sensor_topics * (final // 10)
    text = log.read_text()
    own = text.rsplit(";", 1)[1].strip() if "record: wrote" in text else "-"
    # from the first sample recorded: a paused sim republishes t = 0 at 10 Hz, and the run may
    # start before the first republication reached a recorder that had just subscribed
    first = min(js_stamps)
    missing = sorted(set(range(first, final + 1)) - js_stamps)
    return {"rtf": final * 1e-3 / wall, "rate": published / wall, "js": (len(js_stamps), final + 1 - first),
            "total": sum(counts.values()), "cpu": 100 * cpu / wall, "us": 1e6 * cpu / sum(counts.values()),
            "own": own, "missing": missing[:5]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--recorders", default="drain,executor")
    ap.add_argument("--as", dest="as_", default=None, help=argparse.SUPPRESS)
    ap.add_argument("-o", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.as_ == "executor":
        return executor_recorder(a.o)
    import rclpy

    rclpy.init()
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for kind in a.recorders.split(","):
            rows[kind] = [one_run(kind, a.seconds, Path(tmp)) for _ in range(a.repeat)]
    rclpy.try_shutdown()
    print(f"thin arm, real_time_factor 0, {a.seconds:g} s of simulated time per run, {a.repeat} runs each\n")
    names = {"drain": "`record` (drain loop)", "executor": "executor callbacks (before)"}
    print("| recorder | run | sim s / wall s | published msg/s | joint states kept | messages in bag | "
          "recorder's own count | recorder CPU | CPU per message |")
    print("|---|---|---|---|---|---|---|---|---|")
    kept = {}
    for kind, runs in rows.items():
        for i, r in enumerate(runs):
            gaps = f" (missing {r['missing']})" if r["missing"] else ""
            print(f"| {names[kind]} | {i + 1} | {r['rtf']:.1f} | {r['rate']:.0f} | {r['js'][0]} of {r['js'][1]}{gaps} | "
                  f"{r['total']} | {r['own']} | {r['cpu']:.0f} % | {r['us']:.0f} µs |")
        kept[kind] = (min(r["js"][0] / r["js"][1] for r in runs), sorted(r["us"] for r in runs)[len(runs) // 2])
    if {"drain", "executor"} <= set(kept):
        (kd, ud), (ke, ue) = kept["drain"], kept["executor"]
        print(f"\nworst kept fraction of joint states: drain {kd:.4f}, executor {ke:.4f}; median CPU per "
              f"message: executor / drain = {ue / ud:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
