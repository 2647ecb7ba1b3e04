"""Validation of incoming command messages: pure helpers, no Node.

Each parser takes a message and the configured joint names and returns plain
numpy data, or raises :class:`CommandError` whose message names the
offending field. The node rejects the command, keeps the last valid one and
counts the rejection.
"""
from __future__ import annotations

import math

import numpy as np


class CommandError(ValueError):
    """A command message is malformed; the message names the field."""


def short(value, limit: int = 40) -> str:
    """repr(value), cut to `limit` characters: a rejected 1 MB joint name must not be echoed whole."""
    r = repr(value)
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _finite(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise CommandError(f"{name}[{bad[0]}]: not finite ({arr[bad[0]]})")
    return arr


def parse_effort(msg, joint_names: list[str]) -> np.ndarray:
    """std_msgs/Float64MultiArray: one torque per joint in the configured order (N m)."""
    data = list(msg.data)
    if len(data) != len(joint_names):
        raise CommandError(f"data: expected {len(joint_names)} values (one per joint: "
                           f"{', '.join(joint_names)}), got {len(data)}")
    return _finite("data", data)


def _index(names, joint_names: list[str], field: str) -> list[int]:
    idx = []
    for k, n in enumerate(names):
        if n not in joint_names:
            raise CommandError(f"{field}[{k}]: unknown joint {short(n)} (known: {', '.join(joint_names)})")
        idx.append(joint_names.index(n))
    if len(set(idx)) != len(idx):
        raise CommandError(f"{field}: a joint is named twice")
    return idx


def parse_joint_state_command(msg, joint_names: list[str]):
    """sensor_msgs/JointState command: positions → servo set-points, efforts → torques.

    Joints may come in any order and a subset may be given; the others keep their last
    commanded value (Simulator.command_joints merges). Returns (index, positions or None,
    efforts or None), the value arrays ordered like index.
    """
    if not msg.name:
        raise CommandError("name: empty (the joints must be named)")
    idx = _index(msg.name, joint_names, "name")
    pos = eff = None
    if len(msg.position):
        if len(msg.position) != len(msg.name):
            raise CommandError(f"position: {len(msg.position)} values for {len(msg.name)} names")
        pos = _finite("position", msg.position)
    if len(msg.effort):
        if len(msg.effort) != len(msg.name):
            raise CommandError(f"effort: {len(msg.effort)} values for {len(msg.name)} names")
        eff = _finite("effort", msg.effort)
    if pos is None and eff is None:
        raise CommandError("position, effort: both empty (give set-points or torques)")
    return idx, pos, eff


def header_stamp_ns(stamp) -> int | None:
    """A builtin_interfaces/Time as integer ns; None for a zero stamp (lockstep counts it as stampless)."""
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    return ns or None


def duration_to_sec(d) -> float:
    return d.sec + d.nanosec * 1e-9


#: a trajectory longer than this is refused (its memory and build time would be unbounded)
MAX_POINTS = 100_000


def parse_trajectory(msg, joint_names: list[str]):
    """trajectory_msgs/JointTrajectory → (start stamp s or None for 'now', times (K,), P, V|None, A|None).

    Rules of joint_trajectory_controller: every configured joint named once,
    in any order; time_from_start strictly increasing; each point carries the
    same fields; positions only → linear, + velocities → cubic, + accelerations
    → quintic.
    """
    N = len(joint_names)
    if not msg.points:
        raise CommandError("points: empty trajectory")
    if len(msg.points) > MAX_POINTS:
        raise CommandError(f"points: {len(msg.points)} points, more than the {MAX_POINTS} accepted")
    idx = _index(msg.joint_names, joint_names, "joint_names")
    if len(idx) != N:
        missing = [j for j in joint_names if j not in msg.joint_names]
        raise CommandError(f"joint_names: missing {', '.join(missing)} (every joint must be given)")
    K = len(msg.points)
    times = np.empty(K)
    P = np.empty((K, N))
    has_v = len(msg.points[0].velocities) > 0
    has_a = len(msg.points[0].accelerations) > 0
    if has_a and not has_v:
        raise CommandError("points[0].velocities: accelerations given without velocities")
    V = np.empty((K, N)) if has_v else None
    A = np.empty((K, N)) if has_a else None
    for k, pt in enumerate(msg.points):
        if pt.time_from_start.nanosec >= 1_000_000_000:
            raise CommandError(f"points[{k}].time_from_start.nanosec: {pt.time_from_start.nanosec} is not below 1e9")
        times[k] = duration_to_sec(pt.time_from_start)
        if len(pt.positions) != N:
            raise CommandError(f"points[{k}].positions: expected {N} values, got {len(pt.positions)}")
        P[k, idx] = _finite(f"points[{k}].positions", pt.positions)
        for name, arr, want in (("velocities", V, has_v), ("accelerations", A, has_a)):
            vals = getattr(pt, name)
            if want != (len(vals) > 0):
                raise CommandError(f"points[{k}].{name}: every point must carry the same fields as points[0]")
            if want:
                if len(vals) != N:
                    raise CommandError(f"points[{k}].{name}: expected {N} values, got {len(vals)}")
                arr[k, idx] = _finite(f"points[{k}].{name}", vals)
        if k and times[k] <= times[k - 1]:
            raise CommandError(f"points[{k}].time_from_start: {times[k]:g} s is not after "
                               f"points[{k - 1}] ({times[k - 1]:g} s); times must strictly increase")
    if times[0] <= 0:
        raise CommandError("points[0].time_from_start: must be > 0 s (the current state is the start point)")
    if msg.header.stamp.nanosec >= 1_000_000_000:
        raise CommandError(f"header.stamp.nanosec: {msg.header.stamp.nanosec} is not below 1e9")
    stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    if not math.isfinite(stamp):
        raise CommandError("header.stamp: not finite")
    return (None if stamp == 0.0 else stamp), times, P, V, A
