"""Bags without `ros2 bag`: `record` from the live node, `offline --out run.mcap`, read back independently.

Written with rosbags, read with mcap-ros2-support (another library), so that a bag is checked by a
reader that shares no code with the writer.
"""
import collections
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool

from flexarm_ros import records

from rosutil import ROOT, Probe, SimProcess, stamp_s

mcap_reader = pytest.importorskip("mcap_ros2.reader")
pytestmark = pytest.mark.usefixtures("ros_context")


def read_independently(bag_dir):
    """{topic: [(log time ns, message)]} with mcap-ros2-support."""
    out = collections.defaultdict(list)
    (mcap,) = bag_dir.glob("*.mcap")
    for m in mcap_reader.read_ros2_messages(str(mcap)):
        out[m.channel.topic].append((m.log_time_ns, m.ros_msg))
    return out


def test_record_keeps_every_message_of_a_run_with_sim_time_stamps(tmp_path):
    """10 s of a real-time run (the recorder is Python: about 5 000 messages/s, fewer than an
    as-fast-as-possible run publishes)."""
    probe = Probe("flexarm_record_probe")
    sim = SimProcess(params_file=ROOT / "config" / "thin_arm.yaml",
                     params={"start_paused": True, "real_time_factor": 1.0, "command_timeout": 0.0})
    bag = tmp_path / "run"
    rec = None
    try:
        probe.wait_for_sim(sim)
        rec = subprocess.Popen([sys.executable, "-m", "flexarm_ros.record", "-o", str(bag)], cwd=ROOT,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        time.sleep(6.0)  # discovery (3 s) and the subscriptions matched
        assert rec.poll() is None
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        pub.publish(Float64MultiArray(data=[40.0, -3.0]))
        probe.spin_for(0.2)
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= 10.0, 120, "10 s of sim time")
        assert probe.call(SetBool, "pause", SetBool.Request(data=True)).success
        probe.spin_for(1.0)
    finally:
        if rec is not None:
            rec.send_signal(signal.SIGINT)
            out, _ = rec.communicate(timeout=30)
        sim.stop()
        probe.destroy_node()
    assert rec.returncode == 0, out
    assert (bag / "metadata.yaml").exists()
    got = read_independently(bag)
    js = got["/joint_states"]
    stamps = sorted({round((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) * 1e3) for _, m in js})
    last = stamps[-1]
    assert last >= 10_000
    # every step's sample is there (the node publishes joint_states at every 1 ms step while running)
    assert stamps == list(range(stamps[0], last + 1)), "samples missing from the bag"
    # recorded with the simulation time, as ros2 bag record --use-sim-time
    for t_ns, m in js[-50:]:
        assert abs(t_ns - (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)) <= 2_000_000
    assert {"/clock", "/flexarm_sim/link1/tip_deflection", "/flexarm_sim/end_effector_pose",
            "/flexarm_sim/deflection_joint_states"} <= set(got)
    # and rosbags (the writer's library) reads the same run back to the CSV columns
    cols, data = records.read_bag(str(bag))
    assert len(data) == len(js)


def test_offline_bag_equals_the_csv_of_the_same_run(tmp_path):
    args = ["--t-end", "3", "--quiet", "--no-estimate"]
    for out in ("run.csv", "run.mcap"):
        res = subprocess.run([sys.executable, "-m", "flexarm_ros.offline", *args, "--out", str(tmp_path / out)],
                             cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
    cols, csv_data = records.read_csv(str(tmp_path / "run.csv"))
    got = read_independently(tmp_path / "run")
    assert set(got) == set(records.recorded_topics(["link1", "link2"]))
    js = got["/joint_states"]
    assert len(js) == len(csv_data)
    t = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in js])
    np.testing.assert_allclose(t, csv_data[:, 0], atol=1e-9)
    np.testing.assert_allclose([list(m.position) for _, m in js], csv_data[:, [cols.index("theta1"),
                                                                             cols.index("theta2")]], rtol=1e-9)
    np.testing.assert_allclose([list(m.effort) for _, m in js], csv_data[:, [cols.index("tau1"),
                                                                           cols.index("tau2")]], rtol=1e-9,
                               atol=1e-12)
    tip2 = [m.point.y for _, m in got["/flexarm_sim/link2/tip_deflection"]]
    np.testing.assert_allclose(tip2, csv_data[:, cols.index("tip_v2")], rtol=1e-9, atol=1e-15)
    bag_cols, bag_data = records.read_run(str(tmp_path / "run"))
    assert bag_cols == cols
    np.testing.assert_allclose(bag_data, csv_data, rtol=1e-9, atol=1e-12)


def test_plot_draws_a_bag_and_a_csv(tmp_path):
    subprocess.run([sys.executable, "-m", "flexarm_ros.offline", "--t-end", "1", "--quiet", "--no-estimate",
                    "--out", str(tmp_path / "run.mcap")], cwd=ROOT, check=True, timeout=300)
    for src in (tmp_path / "run", tmp_path / "run" / "run.mcap"):
        png = tmp_path / f"{src.name}.png"
        res = subprocess.run([sys.executable, "-m", "flexarm_ros.plot", str(src), "--out", str(png)], cwd=ROOT,
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 0, res.stderr
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    res = subprocess.run([sys.executable, "-m", "flexarm_ros.plot", str(tmp_path / "nothing.csv")], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 1 and "nothing.csv" in res.stderr
