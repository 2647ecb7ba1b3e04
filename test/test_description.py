"""Robot description (URDF of the bent arm), the launch file and the RViz view: parse, names, kinematics."""
import io
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.simulator import Simulator
from flexarm_ros.ros.description import ArmDescription
from flexarm_ros.core.arm import SPEC, build_configuration, arm_values

import yourdfpy  # noqa: E402  (a required test dependency: requirements.txt)


def describe(root, *args):
    res = subprocess.run([sys.executable, "-m", "flexarm_ros.describe", *args], capture_output=True, text=True,
                         cwd=root, timeout=120)
    return res


def bent_state(config, tau):
    values = arm_values(config)
    chain, settings, cfg = build_configuration(values)
    sim = Simulator(ChainModel(chain), settings)
    sim.command_torque(np.array(tau))  # a hard start: both links bend
    for _ in range(400):
        sim.update()
    return values, cfg, sim


@pytest.mark.parametrize("name,tau", [("thin_arm", [150.0, -15.0]), ("thick_arm", [5.0, -0.2])])
def test_urdf_loads_names_match_and_fk_of_the_segment_angles_reaches_the_modelled_tip(root, name, tau):
    config = str(root / "config" / f"{name}.yaml")
    res = describe(root, "--config", config)
    assert res.returncode == 0, res.stderr
    robot = yourdfpy.URDF.load(io.StringIO(res.stdout), load_meshes=False, load_collision_meshes=False)
    values, cfg, sim = bent_state(config, tau)
    desc = ArmDescription(sim.model, values["links"], cfg["joint_names"], values["description_segments"])
    assert robot.actuated_joint_names == desc.joint_names
    assert [j for j in robot.actuated_joint_names if not j.endswith(("_tip_joint",)) and "_defl_" not in j] \
        == cfg["joint_names"]
    q = desc.joint_positions(sim.state.Q)
    robot.update_cfg(q)
    tip = robot.get_transform(f"{values['links'][-1]}_tip", "world")
    out = sim.outputs
    bound = desc.tip_bound(sim.state.Q)
    assert np.abs(out.tip_v).max() > 1e-5 * sim.model.link_lengths.min()  # it is bent
    assert np.hypot(*(tip[:2, 3] - out.tip_position)) <= bound + 1e-12
    assert bound < 1e-3 * sim.model.link_lengths.sum()
    # the tip frame is turned as the model's tip section
    yaw = np.arctan2(tip[1, 0], tip[0, 0])
    assert abs(np.angle(np.exp(1j * (yaw - out.tip_angle)))) < 1e-9
    # every link's tip frame is where that link's tip is
    first_tip = robot.get_transform(f"{values['links'][0]}_tip", "world")[:2, 3]
    pts = sim.model.centerline(sim.state.Q, desc.K + 1)
    assert np.hypot(*(first_tip - pts[desc.K])) <= bound + 1e-12


def test_describe_rejects_a_bad_configuration(root, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    link1: {length: -1.0}\n")
    res = describe(root, "--config", str(bad))
    assert res.returncode == 1 and "link1.length" in res.stderr


def installed_files(root):
    """share/ files setup.py installs: {install path: source path}."""
    ns: dict = {}
    src = (root / "setup.py").read_text()
    files = {}
    for dest, pattern in (("config", "config/*"), ("launch", "launch/*.launch.xml"), ("rviz", "rviz/*.rviz")):
        assert f'"/{dest}", glob("{pattern}")' in src, dest
        for f in root.glob(pattern):
            files[f"{dest}/{f.name}"] = f
    return files, ns


def test_launch_file_names_installed_executables_files_and_declared_parameters(root):
    tree = ET.parse(root / "launch" / "sim.launch.xml").getroot()
    files, _ = installed_files(root)
    setup = (root / "setup.py").read_text()
    args = {a.get("name"): a.get("default") for a in tree.iter("arg")}
    assert {"config", "rviz", "controller", "use_sim_time"} <= set(args)
    assert args["config"] == "$(find-pkg-share flexarm_ros)/config/thin_arm.yaml"
    assert args["overrides"] == "$(var config)"  # unset: the config read twice, nothing changed
    assert "config/thin_arm.yaml" in files and "rviz/flexarm.rviz" in files
    rsp_documented = {"robot_description", "use_sim_time", "publish_frequency", "frame_prefix", "ignore_timestamp"}
    from flexarm_ros.ros.controllers.host import PARAMETERS as HOST_PARAMETERS
    from flexarm_ros.ros.controllers.lqr import PARAMETERS as LQG_PARAMETERS
    from flexarm_ros.ros.controllers.pd import PARAMETERS as PD_PARAMETERS

    declared = {exe: {name for name, _, _ in table} | {"use_sim_time"} for exe, table in
                (("pd_controller", PD_PARAMETERS), ("lqg_controller", LQG_PARAMETERS), ("controller", HOST_PARAMETERS))}
    package_xml = (root / "package.xml").read_text()
    for node in tree.iter("node"):
        pkg, exe = node.get("pkg"), node.get("exec")
        if pkg == "flexarm_ros":
            assert f'"{exe} = flexarm_ros.' in setup, exe
        else:
            assert f"<exec_depend>{pkg}</exec_depend>" in package_xml, pkg
        for p in node.iter("param"):
            if p.get("from"):
                assert p.get("from") in ("$(var config)", "$(var overrides)")
                continue
            name = p.get("name")
            if exe == "sim":
                assert name in SPEC or name == "use_sim_time"
            elif exe in declared:
                assert name in declared[exe], (exe, name)
            elif exe == "robot_state_publisher":
                assert name in rsp_documented, name
        for r in node.iter("remap"):
            assert r.get("to") == "/flexarm_sim/deflection_joint_states"
        if exe == "rviz2":
            assert "$(find-pkg-share flexarm_ros)/rviz/flexarm.rviz" in node.get("args")
    assert {n.get("exec") for n in tree.iter("node")} >= {"sim", "pd_controller", "lqg_controller", "controller"}
    for dep in ("launch_ros", "launch_xml", "robot_state_publisher", "rviz2"):
        assert f"<exec_depend>{dep}</exec_depend>" in package_xml
    # the description command the launch file runs is the installed describe executable
    rsp = next(n for n in tree.iter("node") if n.get("exec") == "robot_state_publisher")
    value = next(p for p in rsp.iter("param") if p.get("name") == "robot_description").get("value")
    assert "$(find-pkg-prefix flexarm_ros)/lib/flexarm_ros/describe --config $(var config)" in value


def test_rviz_config_parses_and_names_topics_the_node_publishes(root):
    from flexarm_ros.ros.sim.publishers import topic_names

    cfg = yaml.safe_load((root / "rviz" / "flexarm.rviz").read_text())
    vm = cfg["Visualization Manager"]
    assert vm["Global Options"]["Fixed Frame"] == "world"
    classes = {d["Class"] for d in vm["Displays"]}
    assert {"rviz_default_plugins/RobotModel", "rviz_default_plugins/TF",
            "rviz_default_plugins/MarkerArray"} <= classes
    published = {t.replace("~", "/flexarm_sim") for t in topic_names(["link1", "link2"])} | {"/robot_description"}
    for d in vm["Displays"]:
        for key in ("Topic", "Description Topic"):
            if key in d:
                assert d[key]["Value"] in published, d


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
@pytest.mark.usefixtures("ros_context")
def test_published_deflection_joints_put_the_urdf_tip_on_the_published_end_effector_pose(root):
    """Over DDS: the sim's ~/deflection_joint_states, through the URDF's forward kinematics, land the last
    tip frame on ~/end_effector_pose of the same stamp (lockstep, so both are of the same state)."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from std_srvs.srv import Trigger

    from rosutil import Probe, SimProcess, stamp_s

    config = root / "config" / "thin_arm.yaml"
    robot = yourdfpy.URDF.load(io.StringIO(describe(root, "--config", str(config)).stdout), load_meshes=False,
                               load_collision_meshes=False)
    probe = Probe("flexarm_fk_probe")
    defl, poses = {}, {}
    probe.create_subscription(JointState, "/flexarm_sim/deflection_joint_states",
                              lambda m: defl.__setitem__(round(stamp_s(m) * 1e6), m), 100)
    probe.create_subscription(PoseStamped, "/flexarm_sim/end_effector_pose",
                              lambda m: poses.__setitem__(round(stamp_s(m) * 1e6), m), 100)
    sim = SimProcess(params_file=config, params={"start_paused": True, "command_timeout": 0.0})
    try:
        probe.wait_for_sim(sim)
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        probe.send(pub, Float64MultiArray(data=[150.0, -15.0]))
        for _ in range(300):  # 0.3 s of a hard start: both links bend
            assert probe.call(Trigger, "step", Trigger.Request()).success
        probe.spin_until(lambda: round(0.3 * 1e6) in defl and round(0.3 * 1e6) in poses, 20, "the t = 0.3 s samples")
    finally:
        sim.stop()
        probe.destroy_node()
    key = round(0.3 * 1e6)
    js, pose = defl[key], poses[key]
    assert list(js.name) == robot.actuated_joint_names
    robot.update_cfg(np.array(js.position))
    tip = robot.get_transform("link2_tip", "world")[:3, 3]
    p = pose.pose.position
    assert np.abs(js.position[2:11]).max() > 1e-4  # the segments are turned: the link is bent
    assert np.hypot(tip[0] - p.x, tip[1] - p.y) < 1e-3 * 16.0  # the in-process test checks the exact bound


@pytest.mark.parametrize("interface", ["position", "effort"])
def test_the_ros2_control_description_is_joint_state_topic_system_on_the_sim_s_topics(root, interface):
    """`describe --ros2-control`: a <ros2_control> block of JointStateTopicSystem naming the actuated joints only,
    one command interface each, the three state interfaces, the sim's topics set explicitly (the plugin's
    defaults /robot_joint_commands and /robot_joint_states are not the sim's), and the effort variant
    publishing at every update (threshold −1); yourdfpy still reads the URDF."""
    from flexarm_ros.ros.description import ROS2_CONTROL_TOPICS

    res = describe(root, "--config", "config/thin_arm.yaml", "--ros2-control", interface)
    assert res.returncode == 0, res.stderr
    tree = ET.fromstring(res.stdout)
    (block,) = tree.findall("ros2_control")
    hw = block.find("hardware")
    assert hw.find("plugin").text == "joint_state_topic_hardware_interface/JointStateTopicSystem"
    params = {p.get("name"): p.text for p in hw.findall("param")}
    assert params["joint_commands_topic"] == ROS2_CONTROL_TOPICS["joint_commands_topic"] == "/flexarm_sim/joint_commands"
    assert params["joint_states_topic"] == ROS2_CONTROL_TOPICS["joint_states_topic"]
    assert float(params["trigger_joint_command_threshold"]) == (1e-5 if interface == "position" else -1.0)
    joints = block.findall("joint")
    assert [j.get("name") for j in joints] == ["joint1", "joint2"]  # the actuated joints, not the segments
    for j in joints:
        assert [c.get("name") for c in j.findall("command_interface")] == [interface]
        assert [s.get("name") for s in j.findall("state_interface")] == ["position", "velocity", "effort"]
    urdf_joints = {j.get("name") for j in tree.findall("joint")}
    assert {"joint1", "joint2"} <= urdf_joints
    yourdfpy.URDF.load(io.StringIO(res.stdout), build_scene_graph=False, load_meshes=False)
    bad = describe(root, "--config", "config/thin_arm.yaml", "--ros2-control", "velocity")
    assert bad.returncode == 2 and "--ros2-control" in bad.stderr


def test_the_ros2_control_launch_file_wires_the_sim_the_manager_and_the_controllers(root):
    """launch/ros2_control.launch.xml: the sim's joint_states remapped to the topic the description names (so
    /joint_states is joint_state_broadcaster's), the description with the chosen command interface, the
    controller_manager reading it from /robot_description, spawners for controllers config/ros2_controllers.yaml
    defines with the interfaces the description offers; every package an exec_depend."""
    from flexarm_ros.ros.description import ROS2_CONTROL_TOPICS

    tree = ET.parse(root / "launch" / "ros2_control.launch.xml").getroot()
    package_xml = (root / "package.xml").read_text()
    args = {a.get("name"): a.get("default") for a in tree.iter("arg")}
    assert args["command_interface"] == "position" and args["controller"] == "joint_trajectory_controller"
    nodes = {n.get("exec"): n for n in tree.iter("node") if n.get("exec") != "spawner"}
    sim = nodes["sim"]
    assert {r.get("from"): r.get("to") for r in sim.iter("remap")} == {
        "joint_states": ROS2_CONTROL_TOPICS["joint_states_topic"]}
    (let,) = [x for x in tree.iter("let") if x.get("name") == "robot_description"]
    assert "describe --config $(var config) --ros2-control $(var command_interface)" in let.get("value")
    cm = nodes["ros2_control_node"]
    assert {r.get("from"): r.get("to") for r in cm.iter("remap")} == {"~/robot_description": "/robot_description"}
    for n in tree.iter("node"):
        if n.get("pkg") != "flexarm_ros":
            assert f"<exec_depend>{n.get('pkg')}</exec_depend>" in package_xml, n.get("pkg")
    spawned = [n.get("args").split(" --")[0] for n in tree.iter("node") if n.get("exec") == "spawner"]
    assert spawned == ["joint_state_broadcaster", "$(var controller)"]
    cfg = yaml.safe_load((root / "config" / "ros2_controllers.yaml").read_text())
    manager = cfg["controller_manager"]["ros__parameters"]
    assert manager["use_sim_time"] is True and manager["update_rate"] > 0
    types = {k: v["type"] for k, v in manager.items() if isinstance(v, dict)}
    assert types["joint_state_broadcaster"] == "joint_state_broadcaster/JointStateBroadcaster"
    assert types["joint_trajectory_controller"] == types["effort_trajectory_controller"] == \
        "joint_trajectory_controller/JointTrajectoryController"
    for name, want in (("joint_trajectory_controller", ["position"]), ("effort_trajectory_controller", ["effort"])):
        p = cfg[name]["ros__parameters"]
        assert p["joints"] == ["joint1", "joint2"] and p["command_interfaces"] == want
        assert set(p["state_interfaces"]) <= {"position", "velocity", "effort"}
    assert all(g["p"] > 0 for g in cfg["effort_trajectory_controller"]["ros__parameters"]["gains"].values())
    for dep in ("controller_manager", "joint_state_topic_hardware_interface", "joint_state_broadcaster",
                "joint_trajectory_controller", "effort_controllers"):
        assert f"<exec_depend>{dep}</exec_depend>" in package_xml, dep
