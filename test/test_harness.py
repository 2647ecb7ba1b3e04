"""harness: processes (start, wait, one stop escalation), parameters files, ROS domains in the safe range."""
import subprocess
import sys
import textwrap

import pytest
import yaml

from flexarm_ros.harness import domains
from flexarm_ros.harness.processes import Process, ProcessError, node_command, parameters_file

pytestmark = pytest.mark.physics  # no ROS process: runs with the physics


def test_a_parameters_file_carries_any_value_a_node_declares(tmp_path):
    """Strings and string lists included (evaluate's -p text called float() on every list element)."""
    params = {"joint_names": ["shoulder", "elbow"], "initial_positions": (0.5, -1.0), "lockstep": True,
              "end_time": 2.0, "command_delay_steps": 3, "frame_id": "base", "disturbance": []}
    f = parameters_file(params, tmp_path / "p.yaml")
    loaded = yaml.safe_load(f.read_text())["/**"]["ros__parameters"]
    assert loaded == {"joint_names": ["shoulder", "elbow"], "initial_positions": [0.5, -1.0], "lockstep": True,
                      "end_time": 2.0, "command_delay_steps": 3, "frame_id": "base"}  # [] has no ROS type: left out
    assert isinstance(loaded["end_time"], float) and isinstance(loaded["command_delay_steps"], int)
    cmd = node_command("flexarm_ros.sim", ["config/thin_arm.yaml"], params, workdir=tmp_path)
    assert cmd[3:] == ["--ros-args", "--params-file", "config/thin_arm.yaml", "--params-file", cmd[-1]]


def test_the_sim_reads_the_values_of_a_parameters_file(tmp_path, root):
    """arm_values is what the node runs with: the joint names of the file arrive as strings."""
    from flexarm_ros.core.arm import arm_values

    f = parameters_file({"joint_names": ["shoulder", "elbow"], "payload_mass": 0.25}, tmp_path / "p.yaml")
    values = arm_values(str(f))
    assert values["joint_names"] == ["shoulder", "elbow"] and values["payload_mass"] == 0.25


def test_domains_are_in_the_safe_range_and_distinct_across_processes():
    mine = {domains.reserve() for _ in range(5)}
    assert len(mine) == 5 and all(1 <= d <= 100 for d in mine)
    code = "from flexarm_ros.harness import domains; print(domains.reserve())"
    others = {int(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
              for _ in range(3)}
    assert not (others & mine), (mine, others)  # held by this process: never handed to another
    assert domains.reserve(avoid=42) != 42


def test_a_process_is_waited_for_by_its_output_and_stopped_by_the_escalation(tmp_path):
    """A child that ignores SIGINT is stopped by SIGTERM; one that exits early is reported with its log."""
    stubborn = textwrap.dedent("""
        import signal, sys, time
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        print("ready", flush=True)
        time.sleep(600)
    """)
    with Process([sys.executable, "-c", stubborn], tmp_path / "a.log") as p:
        p.wait_for_line("ready")
        assert p.alive()
    assert p.returncode == -15  # SIGTERM, after the ignored SIGINT
    early = Process([sys.executable, "-c", "print('bye'); raise SystemExit(3)"], tmp_path / "b.log")
    with pytest.raises(ProcessError, match="exited with 3 before 'never'(.|\\n)*bye"):
        early.wait_for_line("never")
    assert early.stop() == 3


def test_a_stop_reaches_what_the_child_started(tmp_path):
    """A shell command line (evaluate's controller, a launch file) is stopped with its children."""
    pidfile = tmp_path / "child.pid"
    with Process(f"{sys.executable} -c 'import os, time; open(\"{pidfile}\", \"w\").write(str(os.getpid())); "
                 f"print(\"up\", flush=True); time.sleep(600)' ; sleep 600", tmp_path / "c.log", shell=True) as p:
        p.wait_for_line("up")
        child = int(pidfile.read_text())

    def gone() -> bool:  # exited (a zombie not yet reaped by whoever inherited it has exited too)
        try:
            with open(f"/proc/{child}/stat") as fh:
                return fh.read().rsplit(")", 1)[1].split()[0] == "Z"
        except FileNotFoundError:
            return True

    import time

    end = time.monotonic() + 30.0  # an event (the exit), with a cap; never a speed verdict
    while not gone() and time.monotonic() < end:
        time.sleep(0.05)
    assert gone(), f"the shell's child {child} outlived the stop"


def test_a_node_process_removes_the_parameters_file_it_wrote_when_stopped(tmp_path, monkeypatch):
    """A NodeProcess started with `params` writes them to a file in the temporary directory; its stop removes it
    (one per process, every test run: they piled up in /tmp). A file written to a caller's workdir stays."""
    from flexarm_ros.harness.processes import NodeProcess

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    proc = NodeProcess("flexarm_ros.sim", params={"lockstep": True}, executable=[sys.executable, "-c", "pass"])
    assert proc.own_params is not None and proc.own_params.parent == tmp_path and proc.own_params.is_file()
    proc.stop()
    assert not proc.own_params.exists()
    (tmp_path / "run").mkdir()
    kept = NodeProcess("flexarm_ros.sim", params={"lockstep": True}, executable=[sys.executable, "-c", "pass"],
                       workdir=tmp_path / "run")
    kept.stop()
    assert kept.own_params is None and list((tmp_path / "run").glob("*.yaml"))
