"""Recorded runs: the one table of what a run records, its bag (rosbag2, MCAP storage) and CSV forms.

A recording from the live node (`record`) and an offline run (`offline --out run.mcap`) carry the same
topics and message types, stamped with simulation time, so `plot` (and ros2 bag, Foxglove,
PlotJuggler) open both the same way. Pure Python (rosbags, no rclpy): offline runs write bags on a
machine without ROS.

    topic                           type                          CSV columns
    /joint_states                   sensor_msgs/msg/JointState    theta<i>, theta_dot<i>, tau<i>
    /flexarm_sim/<link>/tip_deflection  geometry_msgs/msg/PointStamped   tip_u<i> (x), tip_v<i> (y)
    /flexarm_sim/<link>/root_wrench     geometry_msgs/msg/WrenchStamped  root_shear<i> (force.y), root_moment<i> (torque.z)
    /flexarm_sim/end_effector_pose  geometry_msgs/msg/PoseStamped tip_x, tip_y (position)
    /clock                          rosgraph_msgs/msg/Clock       t
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

NODE = "/flexarm_sim"
TYPES = {"joint_states": "sensor_msgs/msg/JointState", "tip_deflection": "geometry_msgs/msg/PointStamped",
         "root_wrench": "geometry_msgs/msg/WrenchStamped", "end_effector_pose": "geometry_msgs/msg/PoseStamped",
         "clock": "rosgraph_msgs/msg/Clock"}


def recorded_topics(link_names) -> dict[str, str]:
    """{topic: message type} of a run, in the order written."""
    out = {"/clock": TYPES["clock"], "/joint_states": TYPES["joint_states"]}
    for n in link_names:
        out[f"{NODE}/{n}/tip_deflection"] = TYPES["tip_deflection"]
        out[f"{NODE}/{n}/root_wrench"] = TYPES["root_wrench"]
    out[f"{NODE}/end_effector_pose"] = TYPES["end_effector_pose"]
    return out


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _stamp(ts, t: float):
    ns = int(round(t * 1e9))
    return ts.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), ns


def write_bag(path: str, cols: list[str], data: np.ndarray, link_names, joint_names, storage: str = "mcap") -> int:
    """An offline run (columns as in offline.columns) as a rosbag2 directory; messages written.

    storage: "mcap" (rosbag2's default since Iron) or "sqlite3" (a .db3, as older `ros2 bag` wrote).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
    if storage not in plugins:
        raise ValueError(f"storage: must be one of {', '.join(plugins)}, got {storage!r}")

    ts = _typestore()
    T = ts.types
    N = len(joint_names)
    c = {name: k for k, name in enumerate(cols)}
    written = 0
    with Writer(Path(path), version=9, storage_plugin=plugins[storage]) as w:
        conns = {topic: w.add_connection(topic, typ, typestore=ts) for topic, typ in recorded_topics(link_names).items()}
        for r in data:
            stamp, ns = _stamp(ts, r[c["t"]])
            header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="")
            msgs = {"/clock": T["rosgraph_msgs/msg/Clock"](clock=stamp),
                    "/joint_states": T["sensor_msgs/msg/JointState"](
                        header=header, name=list(joint_names),
                        position=np.array([r[c[f"theta{i + 1}"]] for i in range(N)]),
                        velocity=np.array([r[c[f"theta_dot{i + 1}"]] for i in range(N)]),
                        effort=np.array([r[c[f"tau{i + 1}"]] for i in range(N)]))}
            for i, n in enumerate(link_names):
                h = T["std_msgs/msg/Header"](stamp=stamp, frame_id=n)
                msgs[f"{NODE}/{n}/tip_deflection"] = T["geometry_msgs/msg/PointStamped"](
                    header=h, point=T["geometry_msgs/msg/Point"](x=r[c[f"tip_u{i + 1}"]], y=r[c[f"tip_v{i + 1}"]], z=0.0))
                v3 = T["geometry_msgs/msg/Vector3"]
                msgs[f"{NODE}/{n}/root_wrench"] = T["geometry_msgs/msg/WrenchStamped"](
                    header=h, wrench=T["geometry_msgs/msg/Wrench"](
                        force=v3(x=0.0, y=r[c[f"root_shear{i + 1}"]], z=0.0),
                        torque=v3(x=0.0, y=0.0, z=r[c[f"root_moment{i + 1}"]])))
            msgs[f"{NODE}/end_effector_pose"] = T["geometry_msgs/msg/PoseStamped"](
                header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="world"),
                pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=r[c["tip_x"]], y=r[c["tip_y"]],
                                                                                       z=0.0),
                                                 orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0,
                                                                                               w=1.0)))
            for topic, msg in msgs.items():
                w.write(conns[topic], ns, ts.serialize_cdr(msg, conns[topic].msgtype))
                written += 1
    return written


def deserialized(ts, raw: bytes, conn, index: int, path):
    """ts.deserialize_cdr(raw, conn.msgtype), or a ValueError naming the bag, topic, type, sample and size
    (a sample that does not decode as its connection's type is a broken recording, said as such)."""
    try:
        return ts.deserialize_cdr(raw, conn.msgtype)
    except Exception as exc:  # noqa: BLE001 - rosbags raises several kinds for bytes of another type
        raise ValueError(f"{path}: sample {index} on {conn.topic} ({len(raw)} bytes) does not decode as "
                         f"{conn.msgtype}: {type(exc).__name__}: {exc}") from exc


def read_bag(path: str) -> tuple[list[str], np.ndarray]:
    """A bag of a run (live or offline) back to the CSV columns, one row per /joint_states sample.

    Sensor topics recorded at a lower rate are held at their last value (sample-and-hold), as a
    plot of a recording shows them.
    """
    from rosbags.rosbag2 import Reader

    ts = _typestore()
    js, per_topic = [], {}
    with Reader(Path(path)) as r:
        for k, (conn, _, raw) in enumerate(r.messages()):
            msg = deserialized(ts, raw, conn, k, path)
            if conn.topic == "/joint_states":
                t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                js.append((t, list(msg.name), np.asarray(msg.position), np.asarray(msg.velocity),
                           np.asarray(msg.effort)))
            elif hasattr(msg, "header"):
                t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                per_topic.setdefault(conn.topic, []).append((t, msg))
    if not js:
        raise ValueError(f"{path}: no /joint_states messages")
    names = js[0][1]
    links = sorted({t.split("/")[2] for t in per_topic if t.endswith("/tip_deflection")})
    N = len(names)
    cols = columns(N)
    data = np.full((len(js), len(cols)), np.nan)
    t = np.array([s[0] for s in js])
    data[:, 0] = t
    for k, (_, _, p, v, e) in enumerate(js):
        data[k, 1:1 + N], data[k, 1 + N:1 + 2 * N], data[k, 1 + 2 * N:1 + 3 * N] = p, v, e

    def hold(topic, get):
        rows = per_topic.get(topic, [])
        if not rows:
            return np.full(t.size, np.nan)
        tt = np.array([x[0] for x in rows])
        vv = np.array([get(x[1]) for x in rows])
        idx = np.searchsorted(tt, t + 1e-12, side="right") - 1
        return np.where(idx >= 0, vv[np.clip(idx, 0, None)], np.nan)

    for i, ln in enumerate(links[:N]):
        data[:, cols.index(f"tip_u{i + 1}")] = hold(f"{NODE}/{ln}/tip_deflection", lambda m: m.point.x)
        data[:, cols.index(f"tip_v{i + 1}")] = hold(f"{NODE}/{ln}/tip_deflection", lambda m: m.point.y)
        data[:, cols.index(f"root_moment{i + 1}")] = hold(f"{NODE}/{ln}/root_wrench", lambda m: m.wrench.torque.z)
        data[:, cols.index(f"root_shear{i + 1}")] = hold(f"{NODE}/{ln}/root_wrench", lambda m: m.wrench.force.y)
    data[:, cols.index("tip_x")] = hold(f"{NODE}/end_effector_pose", lambda m: m.pose.position.x)
    data[:, cols.index("tip_y")] = hold(f"{NODE}/end_effector_pose", lambda m: m.pose.position.y)
    return cols, data


def columns(N: int) -> list[str]:
    """CSV columns of a run with N joints (offline.py writes them, plot reads them)."""
    cols = ["t"]
    for name in ("theta", "theta_dot", "tau", "tip_u", "tip_v", "root_moment", "root_shear"):
        cols += [f"{name}{i + 1}" for i in range(N)]
    return cols + ["tip_x", "tip_y"]


def _after_t(theta, theta_dot, tau, o) -> tuple:
    """The values of :func:`columns` after t, in its order (o: a chain.Outputs or arrays like its fields)."""
    return theta, theta_dot, tau, o.tip_u, o.tip_v, o.root_moment, o.root_shear, o.tip_position


def row(t: float, theta, theta_dot, tau, o) -> np.ndarray:
    """One row of :func:`columns`: t s, θ, θ̇, τ (N,) and the state's outputs o (chain.Outputs)."""
    return np.concatenate([[t], *_after_t(theta, theta_dot, tau, o)])


def rows(t, theta, theta_dot, tau, o) -> np.ndarray:
    """Rows of :func:`columns` for k steps: t (k,) s, θ, θ̇, τ (k, N), o with tip_u, tip_v, root_moment,
    root_shear (k, N) and tip_position (k, 2)."""
    return np.column_stack([t, *_after_t(theta, theta_dot, tau, o)])


def diagnostics(path) -> list[tuple[float, int, dict]]:
    """[(stamp s of simulation time, level 0 OK / 1 WARN / 2 ERROR, {key: value})] of a bag's /diagnostics
    (the sim's status, first entry of each array), in order."""
    from rosbags.rosbag2 import Reader

    ts = _typestore()
    out = []
    with Reader(Path(path)) as r:
        conns = [c for c in r.connections if c.topic == "/diagnostics"]
        if not conns:  # (rosbags reads every topic for an empty list)
            return out
        for k, (conn, _, raw) in enumerate(r.messages(connections=conns)):
            msg = deserialized(ts, raw, conn, k, path)
            st = msg.status[0]
            level = st.level if isinstance(st.level, int) else ord(st.level)
            out.append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, level,
                        {v.key: v.value for v in st.values}))
    return out


def fault_time(path: str) -> float | None:
    """Simulation time s of a recorded run's first /diagnostics at ERROR (a fault); None for none, or a CSV."""
    p = _bag_path(path)
    if p is None:
        return None
    return next((t for t, level, _ in diagnostics(p) if level == 2), None)


def _bag_path(path: str) -> Path | None:
    """The bag directory a run's path names (see read_run); None for a CSV."""
    p = Path(path)
    if p.suffix == ".csv":
        return None
    if p.suffix in (".mcap", ".db3") and p.is_file() and (p.parent / "metadata.yaml").exists():
        return p.parent  # a bag's storage file names its directory
    if p.suffix == ".mcap" and not p.exists() and (p.with_suffix("") / "metadata.yaml").exists():
        return p.with_suffix("")  # `offline --out run.mcap` wrote the bag directory run/: the name given there
    return p


def read_csv(path: str) -> tuple[list[str], np.ndarray]:
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def read_run(path: str) -> tuple[list[str], np.ndarray]:
    """A CSV file, or a rosbag2 directory / its .mcap or .db3 file, as (columns, data)."""
    p = _bag_path(path)
    return read_csv(path) if p is None else read_bag(str(p))
