"""The node never dies silently: every event kind in every order, supervision, the fault state, and each
class of fault the fuzz harness found (each test failed on the main of 2026-12-13)."""
import math
import subprocess
import sys

import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger

from rosutil import ROOT, SimProcess, start_sim

THIN = ROOT / "config" / "thin_arm.yaml"
pytestmark = pytest.mark.usefixtures("ros_context")


def start(probe, params=None, env=None):
    return start_sim(probe, params, THIN, env)


def set_param(probe, name, value, type_=ParameterType.PARAMETER_DOUBLE_ARRAY):
    v = ParameterValue(type=type_)
    if type_ == ParameterType.PARAMETER_DOUBLE_ARRAY:
        v.double_array_value = value
    req = SetParameters.Request(parameters=[Parameter(name=name, value=v)])
    return probe.call(SetParameters, "set_parameters", req).results[0]


def get_param(probe, name):
    from rcl_interfaces.srv import GetParameters

    return list(probe.call(GetParameters, "get_parameters", GetParameters.Request(names=[name])).values[0]
                .double_array_value)


def finite_states(probe):
    return all(all(math.isfinite(x) for x in list(m.position) + list(m.velocity) + list(m.effort))
               for m in probe.states)


def test_every_event_kind_in_every_order_through_the_loop_and_step(probe):
    """watchdog (WARN) → fault (ERROR) → reset → watchdog → cleared (INFO) → fault through ~/step while paused:
    rclpy refuses a call site that changes severity, so each kind must log from its own."""
    proc = start(probe, {"command_timeout": 0.05, "effort_limit": [0.0, 0.0], "diagnostics_rate": 10.0})
    try:
        eff = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        eff.publish(Float64MultiArray(data=[1.0, 0.1]))
        probe.spin_until(lambda: probe.last_diag().get("watchdog_tripped") == "True", 20, "watchdog")
        eff.publish(Float64MultiArray(data=[1e300, -1e300]))  # finite, absurd: the state blows up
        probe.spin_until(lambda: probe.last_diag().get("state") == "fault", 20, "fault")
        assert probe.last_diag()["level"] == 2
        # in fault: the last valid state keeps coming (10 Hz), finite; commands are refused with the reason
        n = len(probe.states)
        probe.spin_until(lambda: len(probe.states) - n >= 3, 30, "three republications in fault")
        assert finite_states(probe)
        rejected = int(probe.last_diag()["rejected_commands"])
        eff.publish(Float64MultiArray(data=[1.0, 0.0]))
        probe.spin_until(lambda: int(probe.last_diag().get("rejected_commands", 0)) > rejected, 10, "refusal")
        assert "fault" in probe.last_diag()["last_rejection"]
        assert probe.call(Trigger, "reset", Trigger.Request()).success
        eff.publish(Float64MultiArray(data=[1.0, 0.1]))
        probe.spin_until(lambda: probe.last_diag().get("watchdog_tripped") == "True", 20, "watchdog again")
        pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.0)  # so that it stays cleared
        assert probe.call(SetParameters, "set_parameters", SetParameters.Request(
            parameters=[Parameter(name="command_timeout", value=pv)])).results[0].successful
        eff.publish(Float64MultiArray(data=[0.5, 0.0]))  # cleared (INFO)
        probe.spin_until(lambda: probe.last_diag().get("watchdog_tripped") == "False", 20, "cleared")
        assert probe.call(SetBool, "pause", SetBool.Request(data=True)).success
        probe.send(eff, Float64MultiArray(data=[1e300, 0.0]))
        r = probe.call(Trigger, "step", Trigger.Request())
        assert not r.success and ("non-finite" in r.message or "divergence" in r.message)
        assert probe.call(Trigger, "reset", Trigger.Request()).success
        probe.states.clear()
        probe.spin_until(lambda: len(probe.states) > 2, 10, "states after the second reset")
        assert proc.alive() and finite_states(probe)
    finally:
        out = proc.output()
        proc.stop()
    assert "Logger severity" not in out and "Traceback" not in out
    assert "no command for 0.05 s" in out and "watchdog cleared" in out and "fault:" in out


def test_the_loop_dying_ends_the_process_with_a_reason_and_code_1(probe):
    with SimProcess(params_file=THIN, env={"FLEXARM_INJECT_LOOP_FAULT": "300"}) as proc:
        proc.wait()  # it exits by itself (a cap, never a verdict: a cold numba cache compiles first)
    assert proc.proc.returncode == 1
    out = proc.output()
    assert "simulation loop died" in out and "injected fault" in out


@pytest.mark.parametrize("name,value,field", [("servo_kp", [math.nan, math.nan], "servo_kp[0]"),
                                              ("servo_kp", [math.inf, 1.0], "servo_kp[0]"),
                                              ("servo_kd", [-2000.0, -2000.0], "servo_kd[0]"),
                                              ("servo_kp", [2e9, 1.0], "servo_kp[0]"),
                                              ("effort_limit", [1.0], "effort_limit"),
                                              ("servo_kd", [1.0, math.nan], "servo_kd[1]")])
def test_run_time_parameter_arrays_are_validated_and_the_old_value_stays(probe, name, value, field):
    proc = start(probe)
    try:
        before = get_param(probe, name)
        res = set_param(probe, name, value)
        assert not res.successful and field in res.reason
        assert get_param(probe, name) == before
    finally:
        proc.stop()


def test_start_up_parameter_arrays_are_validated():
    with SimProcess(params_file=THIN, params={"servo_kp": [-2000.0, -2000.0]}) as proc:
        proc.wait()  # it exits by itself (a cap, never a verdict: a cold numba cache compiles first)
    assert proc.proc.returncode == 1 and "servo_kp[0]" in proc.output()


def test_reset_clears_every_held_command(probe):
    proc = start(probe, {"command_timeout": 0.0})
    try:
        eff = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        eff.publish(Float64MultiArray(data=[3.0, -0.3]))
        probe.spin_until(lambda: probe.states and probe.states[-1].effort[0] == 3.0, 10, "the torque")
        assert probe.call(Trigger, "reset", Trigger.Request()).success
        js = probe.publisher(JointState, "/flexarm_sim/joint_commands")
        js.publish(JointState(name=["joint2"], effort=[0.1]))
        probe.spin_until(lambda: probe.states and probe.states[-1].effort[1] == 0.1, 10, "the new torque")
        assert list(probe.states[-1].effort) == [0.0, 0.1]
    finally:
        proc.stop()


def test_a_malformed_parameter_request_is_answered_and_the_node_keeps_serving(probe):
    proc = start(probe)
    try:
        res = set_param(probe, "servo_kp", [], type_=42)
        assert not res.successful
        probe.states.clear()
        probe.spin_until(lambda: len(probe.states) > 10, 10, "joint states after the bad request")
        assert probe.call(Trigger, "reset", Trigger.Request()).success and proc.alive()
    finally:
        proc.stop()


def test_what_goes_into_diagnostics_is_bounded(probe):
    proc = start(probe)
    try:
        js = probe.publisher(JointState, "/flexarm_sim/joint_commands")
        js.publish(JointState(name=["x" * 1_000_000], position=[0.0]))
        probe.spin_until(lambda: int(probe.last_diag().get("rejected_commands", 0)) >= 1, 10, "the rejection")
        d = probe.last_diag()
        assert "unknown joint" in d["last_rejection"] and len(d["last_rejection"]) <= 300
    finally:
        proc.stop()


def sched_of_threads(pid: int) -> set[tuple[int, int]]:
    """{(policy, rt_priority)} of the process' threads (/proc/<pid>/task/*/stat fields 41 and 40)."""
    import os

    out = set()
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        out.add((int(fields[38]), int(fields[37])))
    return out


def test_thread_priority_puts_the_stepping_thread_at_sched_fifo_in_real_time_only(probe):
    import os

    proc = start_sim(probe, {"thread_priority": 10})
    try:
        probe.spin_until(lambda: probe.last_diag().get("thread_priority") is not None, 10, "diagnostics")
        applied = probe.last_diag()["thread_priority"]
        threads = sched_of_threads(proc.proc.pid)
    finally:
        assert proc.stop() == 0
    # what this machine permits, found independently of the sim: a child process asks for FIFO 10 itself
    permitted = subprocess.run([sys.executable, "-c", "import os; os.sched_setscheduler(0, os.SCHED_FIFO, "
                                "os.sched_param(10))"], capture_output=True).returncode == 0
    assert applied == ("10" if permitted else "0"), (applied, permitted)
    if permitted:
        assert (os.SCHED_FIFO, 10) in threads
        assert "stepping thread at SCHED_FIFO priority 10" in proc.output()
    else:  # a machine that refuses it: normal scheduling, and the reason in a warning
        assert applied == "0" and "thread_priority 10: not permitted" in proc.output()
        assert all(policy != os.SCHED_FIFO for policy, _ in threads)
    # as fast as possible the loop never sleeps: no FIFO priority, and it says why
    probe.spin_for(0.5)
    probe.states.clear()
    probe.diags.clear()
    proc = start_sim(probe, {"thread_priority": 10, "real_time_factor": 0.0})
    try:
        # this sim's diagnostics (a late sample of the first one may still be queued at the probe)
        probe.spin_until(lambda: probe.last_diag().get("target_real_time_factor") == "0", 10, "diagnostics")
        assert probe.last_diag()["thread_priority"] == "0"
        assert all(policy != os.SCHED_FIFO for policy, _ in sched_of_threads(proc.proc.pid))
    finally:
        assert proc.stop() == 0
    assert "not applied as fast as possible" in proc.output()


def test_a_refused_priority_is_reported_not_raised():
    from flexarm_ros.ros.sim.loop import set_fifo_priority

    def refuse(*_):
        raise PermissionError(1, "Operation not permitted")

    applied, text = set_fifo_priority(50, setter=refuse)
    assert not applied and "thread_priority 50: not permitted (Operation not permitted)" in text
    calls = []
    applied, text = set_fifo_priority(50, setter=lambda *a: calls.append(a))
    assert applied and calls and calls[0][2].sched_priority == 50
