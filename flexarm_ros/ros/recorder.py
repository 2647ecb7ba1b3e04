"""`record`: the sim's topics into a rosbag2 directory (MCAP storage) without `ros2 bag`.

Why not an executor: rclpy's executor costs ~200 µs per callback, so it kept ~5 000 messages/s —
fewer than an as-fast-as-possible run publishes (~20 000/s). Here one loop takes every queued
sample of every subscription directly (raw CDR bytes, ~6 µs each) and hands them to the bag
writer (~3 µs each); the DDS reader queues (depth 5 000 each, Fast DDS' default sample limit)
absorb the moments the loop is descheduled.

Stamps, in simulation time: the sim publishes each step's messages and then that step's /clock
(last, so that a node woken by the clock finds the state there), so a message is logged at the
first /clock published after it — the step it belongs to; a command answering the state of step
k is logged at step k + 1, the step it acts on (wall time until a /clock arrives; after the last
/clock, at that clock). Samples are held 0.2 s and taken in the order they were published (their
DDS source timestamps), so a sample that DDS had to resend still gets its own step's clock; the
bag is in time order.

Losses are counted, not guessed: a topic with one publisher numbers its samples 1, 2, 3, … (DDS
publication sequence numbers), and a gap between two samples recorded is a sample missed. The
summary line says how many, per topic; the exit code is 0 either way (a recording with a gap is
still a recording).

The bag's metadata.yaml is what ``ros2 bag info`` / ``play``, Foxglove and PlotJuggler read
(rosbags' writer, version 9).
"""
from __future__ import annotations

import heapq
import importlib
import itertools
import signal
import struct
import sys
import time
from pathlib import Path

from ..harness.loopback import ensure_loopback

import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402

#: per-topic reader queue (samples); Fast DDS caps a reader's history at 5 000 samples by default
DEPTH = 5000
#: sleep when a round found nothing (s): the queues hold DEPTH samples, far more than this
IDLE_S = 0.001
#: how long a sample is held to be put in publication order (ns of wall time): resent samples arrive
#: within milliseconds
HOLD_NS = 200_000_000


def get_message(typ: str):
    """The Python class of a ROS type name, e.g. 'sensor_msgs/msg/JointState'."""
    pkg, sub, name = typ.split("/")
    return getattr(importlib.import_module(f"{pkg}.{sub}"), name)


def sim_topics(names_and_types, wanted: set[str] | None) -> dict[str, str]:
    """{topic: type} to record from a graph listing: the named ones, else every topic of the sim."""
    found = {}
    for name, types in names_and_types:
        if wanted is not None:
            keep = name in wanted
        else:  # hidden topics (an action's /_action/...) are left out, as `ros2 bag record -a` does
            keep = (name.startswith("/flexarm_sim/") or name in ("/joint_states", "/clock", "/diagnostics")) and \
                not any(part.startswith("_") for part in name.split("/"))
        if keep:
            found[name] = types[0]
    return found


def register_type(typestore, typ: str) -> bool:
    """Teach the bag's typestore a message type it lacks (control_msgs, simulation_interfaces) from the
    package's installed .msg definition; False if the definition is not found."""
    if typ in typestore.fielddefs:
        return True
    pkg, kind, name = typ.split("/")
    try:
        mod = importlib.import_module(pkg)
    except ImportError:
        return False
    # <prefix>/lib/python3.x/site-packages/<pkg>/__init__.py → <prefix>/share/<pkg>/<kind>/<name>.msg
    path = Path(mod.__file__).resolve().parents[4] / "share" / pkg / kind / f"{name}.msg"
    if not path.exists():
        return False
    from rosbags.typesys import get_types_from_msg

    typestore.register(get_types_from_msg(path.read_text(), typ))
    return True


def subscription_qos(offered) -> QoSProfile:
    """The QoS to record a topic with, from its publishers' QoS profiles, as ``ros2 bag record`` adapts:
    reliable if every publisher offers reliable (else best effort, which matches both),
    transient local if every one offers it (a latched /tf_static or description is recorded),
    keep-last DEPTH."""
    offered = list(offered)
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(depth=DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def bag_qos(q):
    """An rclpy QoSProfile as the rosbags Qos of metadata.yaml's offered_qos_profiles (what
    ``ros2 bag play`` re-offers); an infinite duration is written as rosbag2 writes it."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def duration(d):
        ns = d.nanoseconds
        return QosTime(2147483647, 4294967295) if ns >= 2**63 - 1 else QosTime(ns // 10**9, ns % 10**9)

    return Qos(QosHistory(int(q.history)), q.depth, QosReliability(int(q.reliability)),
               QosDurability(int(q.durability)), duration(q.deadline), duration(q.lifespan),
               QosLiveliness(int(q.liveliness)), duration(q.liveliness_lease_duration),
               q.avoid_ros_namespace_conventions)


def clock_ns(raw: bytes) -> int:
    """Simulation time (ns) in the CDR of a rosgraph_msgs/Clock: 4-byte header, int32 sec, uint32 nanosec."""
    sec, nanosec = struct.unpack_from("<iI" if raw[1] == 1 else ">iI", raw, 4)
    return sec * 1_000_000_000 + nanosec


class Recorder(Node):
    """Raw subscriptions to the topics found in ``discover_s`` seconds; :meth:`drain` writes what arrived."""

    def __init__(self, writer, topics: list[str] | None, discover_s: float):
        super().__init__("flexarm_record")
        from rosbags.typesys import Stores, get_typestore

        self.writer = writer
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.clock: int | None = None
        self.counts: dict[str, int] = {}
        self.lost: dict[str, int] = {}
        self._last_seq: dict[str, int] = {}
        self._held: list = []  #: heap of samples not yet written, see drain()
        self._waiting: list = []  #: samples in publication order since the last /clock (their step's)
        self._order = itertools.count()  #: tie-break: never compare raw bytes
        wanted = set(topics) if topics else None
        end = time.monotonic() + discover_s
        found: dict[str, str] = {}
        while time.monotonic() < end:
            found = sim_topics(self.get_topic_names_and_types(), wanted)
            if (wanted is not None and set(found) >= wanted) or (wanted is None and "/joint_states" in found
                                                                  and len(found) > 5):
                break
            time.sleep(0.1)
        if wanted is not None and set(found) != wanted:
            missing = sorted(wanted - set(found))
            raise ValueError(f"topics: not published (yet): {', '.join(missing)}")
        self.subs = []  #: (topic, connection, subscription)
        published = []
        for name, typ in sorted(found.items()):
            if not register_type(self.typestore, typ):
                self.get_logger().warning(f"{name}: type {typ} has no definition here; not recorded")
                continue
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(name)]
            conn = writer.add_connection(name, typ, typestore=self.typestore,
                                         offered_qos_profiles=[bag_qos(q) for q in offered])
            qos = subscription_qos(offered)
            sub = self.create_subscription(get_message(typ), name, lambda _raw: None, qos, raw=True)
            self.subs.append((name, conn, sub))
            self.counts[name] = 0
            self.lost[name] = 0
            if offered:
                published.append(sub)
        # "recording" is said once every subscription to a published topic has met its publisher (a
        # sample sent before that is not ours to keep); a command topic nobody publishes yet is
        # subscribed best effort, which a later publisher of either reliability matches
        end = time.monotonic() + discover_s
        while time.monotonic() < end and any(sub.get_publisher_count() == 0 for sub in published):
            time.sleep(0.05)
        self.get_logger().info(f"recording {len(found)} topics: {', '.join(sorted(found))}")

    def drain(self, flush: bool = False) -> int:
        """Take every sample queued on every subscription; write those published more than HOLD_S ago.

        Samples wait HOLD_S in a heap ordered by publication time, so a sample resent by DDS after a
        lost datagram (it arrives after later ones) still goes to the bag in its place, stamped with
        its own step's /clock. flush: write everything held (at the end). Returns the samples taken.
        """
        held = self._held
        n = 0
        for name, conn, sub in self.subs:
            take = sub.handle.take_message
            typ = sub.msg_type
            is_clock = name == "/clock"
            with sub.handle:
                while (got := take(typ, True)) is not None:
                    raw, info = got
                    # a /clock and a message of its step can carry the same source timestamp: clock last
                    heapq.heappush(held, (info["source_timestamp"], is_clock, next(self._order), name, conn,
                                          raw, info["publication_sequence_number"]))
                    n += 1
        cutoff = float("inf") if flush else time.time_ns() - HOLD_NS
        waiting = self._waiting
        while held and held[0][0] < cutoff:
            _, is_clock, _, name, conn, raw, seq = heapq.heappop(held)
            waiting.append((name, conn, raw, seq))
            if is_clock:  # a /clock closes its step: what was published since the last one is of this step
                self.clock = clock_ns(raw)
                self._write_waiting(self.clock)
        if flush and waiting:  # after the last /clock: at that clock (or wall time if none ever came)
            self._write_waiting(self.clock if self.clock is not None else time.time_ns())
        return n

    def _write_waiting(self, t_ns: int) -> None:
        write = self.writer.write
        for name, conn, raw, seq in self._waiting:
            write(conn, t_ns, raw)
            self.counts[name] += 1
            self._count_gap(name, seq)
        self._waiting.clear()

    def _count_gap(self, name: str, seq: int | None) -> None:
        if seq is None:
            return
        last = self._last_seq.get(name)
        self._last_seq[name] = seq
        # sequence numbers are per publisher: only a topic with one publisher numbers its samples 1, 2, 3
        if last is not None and seq > last + 1 and self.count_publishers(name) == 1:
            self.lost[name] += seq - last - 1

    def summary(self, out: Path) -> str:
        total = sum(self.counts.values())
        text = f"record: wrote {total} messages on {len(self.counts)} topics to {out}/"
        lost = {n: k for n, k in self.lost.items() if k}
        if lost:
            text += "; MISSED (sequence gaps): " + ", ".join(f"{n} {k}" for n, k in sorted(lost.items()))
        else:
            text += "; 0 missed"
        return text


def main(args=None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="record", description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", default=None, help="bag directory to create (default flexarm_<date-time>)")
    p.add_argument("--duration", type=float, default=0.0,
                   help="stop this many wall seconds after 'recording' (every subscription matched; 0: on Ctrl-C)")
    p.add_argument("--discover", type=float, default=3.0, help="seconds to wait for the topics to appear")
    p.add_argument("topics", nargs="*", help="topics to record (default: every topic of the sim)")
    a, ros_args = p.parse_known_args(args)
    from rosbags.rosbag2 import StoragePlugin, Writer

    out = Path(a.output or time.strftime("flexarm_%Y%m%d_%H%M%S"))
    if out.exists():
        print(f"record: --output: {out} exists already", file=sys.stderr)
        return 1
    ensure_loopback()
    stop = []
    # our own handlers: Ctrl-C / SIGTERM end the loop, the queued samples are still written
    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    node = None
    rc = 0
    try:
        node = Recorder(writer, a.topics or None, a.discover)
        end = time.monotonic() + a.duration if a.duration > 0 else float("inf")
        while not stop and time.monotonic() < end:
            if node.drain() == 0:
                time.sleep(IDLE_S)
        node.drain(flush=True)
    except ValueError as exc:
        print(f"record: {exc}", file=sys.stderr)
        rc = 1
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C cannot cut the bag's index short
        writer.close()
        if node is not None:
            print(node.summary(out), file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":
    sys.exit(main())
