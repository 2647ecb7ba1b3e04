"""Bags without `ros2 bag`: `record` from the live node, `offline --out run.mcap`, read back independently.

Written with rosbags, read with mcap-ros2-support (another library), so that a bag is checked by a
reader that shares no code with the writer.
"""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool

from flexarm_ros.runs import run_data as records
from flexarm_ros.ros import recorder

from helpers import read_independently
from rosutil import EVENT_CAP, ROOT, Probe, SimProcess, stamp_s, wait_for_line

pytestmark = pytest.mark.usefixtures("ros_context")


def ms(stamp) -> int:
    return round((stamp.sec + stamp.nanosec * 1e-9) * 1e3)


def test_record_keeps_every_message_of_an_as_fast_as_possible_run(tmp_path):
    """10 s of simulated time as fast as possible (~10x real time here, ~30 000 messages/s)."""
    probe = Probe("flexarm_record_probe")
    sim = SimProcess(params_file=ROOT / "config" / "thin_arm.yaml",
                     params={"start_paused": True, "real_time_factor": 0.0, "command_timeout": 0.0,
                             "end_time": 10.0})  # the sim pauses itself at t = 10 s, however slow the probe
    bag = tmp_path / "run"
    log = tmp_path / "record.log"
    rec = None
    try:
        probe.wait_for_sim(sim)
        with open(log, "w") as f:
            rec = subprocess.Popen([sys.executable, "-m", "flexarm_ros.record", "-o", str(bag)], cwd=ROOT,
                                   stdout=f, stderr=subprocess.STDOUT, text=True)
        wait_for_line(log, "recording", 30)  # said once every subscription has met its publisher
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        probe.send(pub, Float64MultiArray(data=[40.0, -3.0]))
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= 10.0 - 1e-9, 120, "10 s of sim time")
        final = round(probe.paused_stamp() * 1e3)  # republished while paused: where the run stopped
    finally:
        if rec is not None:
            rec.send_signal(signal.SIGINT)
            rec.wait(timeout=EVENT_CAP)
        sim.stop()
        probe.destroy_node()
    out = log.read_text()
    assert rec.returncode == 0, out
    # the recorder's own count: no gap in any topic's DDS publication sequence numbers
    assert "; 0 missed" in out, out
    assert (bag / "metadata.yaml").exists()
    got = read_independently(bag)
    js = got["/joint_states"]
    stamps = sorted({ms(m.header.stamp) for _, m in js})
    # every step's sample, from the paused start to where the run stopped (1 ms steps)
    assert final >= 10_000 and stamps == list(range(0, final + 1)), "samples missing from the bag"
    clock = sorted({ms(m.clock) for _, m in got["/clock"]})
    assert clock == stamps  # /clock goes out with every joint_states sample
    # the sensors at every 10th step (sensor_rate 100 Hz), plus the republished final state
    grid = set(range(0, final + 1, 10)) | {final}
    for topic in ("/flexarm_sim/link1/tip_deflection", "/flexarm_sim/link2/root_wrench",
                  "/flexarm_sim/end_effector_pose", "/flexarm_sim/deflection_joint_states"):
        assert {ms(m.header.stamp) for _, m in got[topic]} == grid, topic
    # logged at the simulation time, as ros2 bag record --use-sim-time: a sample at the /clock of its step
    bad = [(t_ns, ms(m.header.stamp)) for t_ns, m in js if t_ns != m.header.stamp.sec * 10**9 + m.header.stamp.nanosec]
    assert not bad, (len(bad), bad[:5], bad[-5:])
    # and rosbags (the writer's library) reads the same run back to the CSV columns
    cols, data = records.read_bag(str(bag))
    assert len(data) == len(js)


def test_record_adapts_its_qos_to_the_publishers_as_ros2_bag_does(tmp_path):
    """A best-effort stream (a reliable reader would not match it) and a latched sample published
    before the recorder started (transient local: kept, as /tf_static or a description is)."""
    probe = Probe("flexarm_record_qos_probe")
    fast = probe.create_publisher(Float64MultiArray, "/qos_test/best_effort",
                                  QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    latched = probe.create_publisher(Float64MultiArray, "/qos_test/latched",
                                     QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    latched.publish(Float64MultiArray(data=[7.0]))
    bag = tmp_path / "qos"
    log = tmp_path / "record.log"
    try:
        with open(log, "w") as f:
            rec = subprocess.Popen([sys.executable, "-m", "flexarm_ros.record", "-o", str(bag),
                                    "/qos_test/best_effort", "/qos_test/latched"], cwd=ROOT, stdout=f,
                                   stderr=subprocess.STDOUT, text=True)
        wait_for_line(log, "recording", 60)  # every subscription has met its publisher
        for k in range(50):
            fast.publish(Float64MultiArray(data=[float(k)]))
            time.sleep(0.002)
        # events, not seconds: a reliable sample sent after the 50 and acknowledged by the recorder's
        # reader, then Ctrl-C (what has arrived is written)
        latched.publish(Float64MultiArray(data=[8.0]))
        assert latched.wait_for_all_acked(Duration(seconds=30)), "the recorder did not acknowledge"
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=EVENT_CAP) == 0, log.read_text()
    finally:
        if rec.poll() is None:
            rec.kill()
        probe.destroy_node()
    got = read_independently(bag)
    assert [m.data[0] for _, m in got["/qos_test/latched"]] == [7.0, 8.0]
    assert [m.data[0] for _, m in got["/qos_test/best_effort"]] == [float(k) for k in range(50)]
    # metadata.yaml carries the offered QoS, for ros2 bag play to offer again
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    offered = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
               for t in meta["topics_with_message_count"]}
    assert offered["/qos_test/best_effort"][0]["reliability"] == "best_effort"
    assert offered["/qos_test/latched"][0]["durability"] == "transient_local"


def test_subscription_qos_follows_the_offers():
    rel, be = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
    vol, tl = DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL
    q = lambda r, d: QoSProfile(depth=1, reliability=r, durability=d)  # noqa: E731
    cases = [([q(rel, vol)], rel, vol), ([q(rel, vol), q(be, vol)], be, vol), ([q(rel, tl)], rel, tl),
             ([q(rel, tl), q(rel, vol)], rel, vol), ([], be, vol)]
    for offered, reliability, durability in cases:
        got = recorder.subscription_qos(offered)
        assert (got.reliability, got.durability, got.depth) == (reliability, durability, recorder.DEPTH)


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


def test_plot_marks_the_settling_band_and_time_the_pulses_and_draws_a_window(tmp_path):
    """What evaluate's and a sweep replay's figure mark (runs.plots.plot_run): the target's ±tolerance band, the
    settling time, the disturbance pulses; `plot --window T0:T1` draws that part only, a bad window exits 2
    naming the option."""
    from flexarm_ros.runs.offline import OfflineOptions, run
    from flexarm_ros.runs.plots import plot_run

    cols, data, _ = run(OfflineOptions(t_end=1.0, no_estimate=True))
    drawn = plot_run(cols, data, str(tmp_path / "a.png"), "a run", target=[0.1, 0.2], tolerance=0.005,
                     settling_time=0.42, disturbances=[(0.3, 0.35)], window=(0.2, 0.8))
    assert {"±0.005 rad", "settled, 0.420 s", "disturbance", "target1"} <= set(drawn["legends"][0])
    assert "disturbance" in drawn["legends"][2] and drawn["xlim"] == pytest.approx((0.2, 0.8), abs=0.011)  # a sample
    plain = plot_run(cols, data, str(tmp_path / "b.png"))
    assert not any("settled" in x or "±" in x or "disturbance" in x for x in plain["legends"][0])
    assert plain["xlim"][1] > 0.99
    csv = tmp_path / "run.csv"
    np.savetxt(csv, data, delimiter=",", header=",".join(cols), comments="")
    res = subprocess.run([sys.executable, "-m", "flexarm_ros.plot", str(csv), "--out", str(tmp_path / "w.png"),
                          "--window", "0.25:0.5"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "drawn 0.25 … 0.5 s" in res.stderr, res.stderr
    for bad in ("0.5:0.25", "x", "5:6"):
        res = subprocess.run([sys.executable, "-m", "flexarm_ros.plot", str(csv), "--window", bad], cwd=ROOT,
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 2 and "--window" in res.stderr, (bad, res.stderr)
