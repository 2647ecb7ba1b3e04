"""`record`: the sim's topics into a rosbag2 directory (MCAP storage) without `ros2 bag`.

Subscribes raw (the serialized CDR bytes are written as they arrive, no Python message on the path)
with reliable, depth-1000 queues, and stamps every message with the latest /clock, as
`ros2 bag record --use-sim-time` does (wall time until a /clock arrives). A Python recorder keeps
up with a real-time run (every sample of the default topics, tested); a run several times faster
than real time outruns it (about 5 000 messages/s here): record those with `ros2 bag` or slow them. The bag's metadata.yaml
is what `ros2 bag info` / `play`, Foxglove and PlotJuggler read (rosbags' writer, version 9).
"""
from __future__ import annotations

import signal
import struct
import sys
import threading
import time
from pathlib import Path

from .dds import ensure_loopback

import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402


def get_message(typ: str):
    """The Python class of a ROS type name, e.g. 'sensor_msgs/msg/JointState'."""
    import importlib

    pkg, sub, name = typ.split("/")
    return getattr(importlib.import_module(f"{pkg}.{sub}"), name)


class Recorder(Node):
    def __init__(self, writer, topics: list[str] | None, discover_s: float):
        super().__init__("flexarm_record")
        from rosbags.typesys import Stores, get_typestore

        self.writer = writer
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.lock = threading.Lock()
        self.clock_ns: int | None = None
        self.counts: dict[str, int] = {}
        self.conns: dict = {}
        wanted = set(topics) if topics else None
        end = time.monotonic() + discover_s
        found: dict[str, str] = {}
        while time.monotonic() < end:
            for name, types in self.get_topic_names_and_types():
                if (wanted is None and (name.startswith("/flexarm_sim/") or name in ("/joint_states", "/clock",
                                                                                    "/diagnostics"))) \
                        or (wanted is not None and name in wanted):
                    found[name] = types[0]
            if (wanted is not None and set(found) >= wanted) or (wanted is None and "/joint_states" in found
                                                                  and len(found) > 5):
                break
            time.sleep(0.1)
        if wanted is not None and set(found) != wanted:
            missing = sorted(wanted - set(found))
            raise ValueError(f"topics: not published (yet): {', '.join(missing)}")
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for name, typ in sorted(found.items()):
            self.conns[name] = writer.add_connection(name, typ, typestore=self.typestore)
            self.counts[name] = 0
            cb = self._on_clock if name == "/clock" else (lambda raw, n=name: self._on(n, raw))
            self.create_subscription(get_message(typ), name, cb, qos, raw=True)
        self.get_logger().info(f"recording {len(found)} topics: {', '.join(sorted(found))}")

    def _on_clock(self, raw: bytes) -> None:
        # CDR of rosgraph_msgs/Clock: 4-byte encapsulation header, then int32 sec, uint32 nanosec
        sec, nanosec = struct.unpack_from("<iI" if raw[1] == 1 else ">iI", raw, 4)
        self.clock_ns = sec * 1_000_000_000 + nanosec
        self._on("/clock", raw)

    def _on(self, name: str, raw: bytes) -> None:
        stamp = self.clock_ns if self.clock_ns is not None else time.time_ns()
        with self.lock:
            self.writer.write(self.conns[name], stamp, raw)
            self.counts[name] += 1


def main(args=None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="record", description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", default=None, help="bag directory to create (default flexarm_<date-time>)")
    p.add_argument("--duration", type=float, default=0.0, help="stop after this many wall seconds (0: on Ctrl-C)")
    p.add_argument("--discover", type=float, default=3.0, help="seconds to wait for the topics to appear")
    p.add_argument("topics", nargs="*", help="topics to record (default: every topic of the sim)")
    a, ros_args = p.parse_known_args(args)
    from rosbags.rosbag2 import StoragePlugin, Writer

    out = Path(a.output or time.strftime("flexarm_%Y%m%d_%H%M%S"))
    if out.exists():
        print(f"record: --output: {out} exists already", file=sys.stderr)
        return 1
    ensure_loopback()
    rclpy.init(args=ros_args)
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    node = None
    rc = 0
    try:
        node = Recorder(writer, a.topics or None, a.discover)
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        if a.duration > 0:
            threading.Timer(a.duration, lambda: rclpy.try_shutdown()).start()
        signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f"record: {exc}", file=sys.stderr)
        rc = 1
    finally:
        if node is not None:
            with node.lock:
                writer.close()
            total = sum(node.counts.values())
            print(f"record: wrote {total} messages on {len(node.counts)} topics to {out}/", file=sys.stderr)
            node.destroy_node()
        else:
            writer.close()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":
    sys.exit(main())
