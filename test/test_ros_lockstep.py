"""Lockstep over DDS with real processes: the sim waits for the controller, and a run's states depend
on the commands alone — equal to the offline core, bit-identical from run to run, beside a CPU-bound
process too. Every wait here is for an event (a state with a given stamp, a log line); the caps on
those waits are generous and never the verdict."""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger

from helpers import LOCK, THICK, by_stamp, ns, offline_states, read_independently, torque
from rosutil import EVENT_CAP, ROOT, SimProcess, stamp_s, wait_for_line



def until_time(probe, t_end: float) -> None:
    probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= t_end - 1e-9, EVENT_CAP, f"t = {t_end} s")


def answer_each_state(probe, pub) -> dict:
    """The probe answers every new joint_states stamp once with torque(step), while flags["on"]."""
    answered = set()
    flags = {"on": True}

    def on_state(m):
        k = round(stamp_s(m) * 1000)
        if flags["on"] and k not in answered:
            answered.add(k)
            pub.publish(Float64MultiArray(data=torque(k)))
    probe.create_subscription(JointState, "/joint_states", on_state, 10000)
    return flags


@pytest.mark.parametrize("delay", [0, 3])
def test_an_open_loop_sequence_in_lockstep_equals_the_offline_core(probe, delay):
    """Each answer reaches the step it answers (+ command_delay_steps): 1e-12 rad against the core."""
    with SimProcess(params_file=THICK, params={**LOCK, "end_time": 0.3, "command_delay_steps": delay}) as proc:
        probe.wait_for_sim(proc)
        answer_each_state(probe, probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands"))
        until_time(probe, 0.3)
    got = by_stamp(probe.states)
    ref = offline_states(300, delay)
    for k in range(1, 301):
        m = got[k * 1_000_000]
        np.testing.assert_allclose(m.position, ref[k - 1][0], atol=1e-12, rtol=0, err_msg=f"step {k}")
        np.testing.assert_allclose(m.velocity, ref[k - 1][1], atol=1e-12, rtol=0, err_msg=f"step {k}")
    assert "end_time reached at t = 0.300000 s" in proc.output()


def test_no_step_before_the_first_command_and_reset_waits_again(probe):
    with SimProcess(params_file=THICK, params={**LOCK, "diagnostics_rate": 10.0}) as proc:
        probe.wait_for_sim(proc)
        probe.spin_until(lambda: len(probe.states) >= 3, EVENT_CAP, "three republications of the initial state")
        assert {ns(m) for m in probe.states} == {0}
        d = probe.last_diag()
        assert d["steps"] == "0" and d["lockstep_state"] == "waiting for the first command", d
        assert d["target_real_time_factor"] == "lockstep" and d["level"] == 0
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        answering = answer_each_state(probe, pub)
        until_time(probe, 0.05)
        # a stampless answer in flight across a reset would be taken for the first command of the next
        # run (nothing tells them apart): fall silent until the sim has taken them all and times out
        answering["on"] = False
        probe.spin_until(lambda: int(probe.last_diag().get("lockstep_timeouts", 0)) >= 1, EVENT_CAP, "a timeout")
        assert probe.call(Trigger, "reset", Trigger.Request()).success
        probe.spin_until(lambda: ns(probe.states[-1]) == 0, EVENT_CAP, "the reset state")
        probe.states.clear()
        # the probe has answered t = 0 already: the sim waits at step 0 again, republishing
        probe.spin_until(lambda: len(probe.states) >= 3, EVENT_CAP, "the reset state republished")
        assert {ns(m) for m in probe.states} == {0}


def test_timeouts_hold_the_last_command_stale_stamps_are_dropped_and_it_warns_once(probe):
    with SimProcess(params_file=THICK, params={**LOCK, "lockstep_timeout": 0.02, "diagnostics_rate": 10.0}) as proc:
        probe.wait_for_sim(proc)
        js = probe.publisher(JointState, "/flexarm_sim/joint_commands")
        js.publish(JointState(name=["joint1", "joint2"], effort=[0.2, 0.0]))  # the first (stamp 0: stampless)
        until_time(probe, 0.02)
        stale = JointState(name=["joint1", "joint2"], effort=[-5.0, 0.0])
        stale.header.stamp.nanosec = 1_000_000  # the state of t = 1 ms: long gone
        js.publish(stale)
        until_time(probe, 0.05)
        probe.spin_until(lambda: int(probe.last_diag().get("lockstep_stale_commands", 0)) >= 1, EVENT_CAP, "the stale one")
        d = probe.last_diag()
        assert int(d["lockstep_timeouts"]) >= 40 and d["lockstep_answers"] == "1", d
        assert all(m.effort[0] == pytest.approx(0.2) for m in probe.states if ns(m) > 0)  # held, never −5
    assert proc.output().count("lockstep: no command within") == 1


def test_an_answer_to_the_paused_start_state_counts_when_the_run_resumes(probe):
    """start_paused in lockstep: the controller answers the paused state once (as it must: docs/lockstep.md);
    ~/pause false must take that answer, not wait for a second one that never comes."""
    with SimProcess(params_file=THICK, params={**LOCK, "start_paused": True, "diagnostics_rate": 10.0}) as proc:
        probe.wait_for_sim(proc)
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        answer_each_state(probe, pub)
        probe.spin_until(lambda: len(probe.states) >= 3, EVENT_CAP, "the paused state republished")
        assert {ns(m) for m in probe.states} == {0} and probe.last_diag().get("state") == "paused"
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        until_time(probe, 0.05)  # stepped on: the first answer was taken
        assert int(probe.last_diag().get("lockstep_timeouts", 0)) == 0


def test_a_timeout_can_zero_the_torque(probe):
    """lockstep_timeout_action zero: one answer (0.1 N m at t = 0), then silence; every later wait point
    times out and the run goes on with zero torque (hold would keep 0.1 N m, pause would stop)."""
    with SimProcess(params_file=THICK, params={**LOCK, "lockstep_timeout": 0.05, "lockstep_timeout_action": "zero",
                                                 "diagnostics_rate": 10.0}) as proc:
        probe.wait_for_sim(proc)
        probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands").publish(Float64MultiArray(data=[0.1, 0.0]))
        until_time(probe, 0.005)
        probe.spin_until(lambda: int(probe.last_diag().get("lockstep_timeouts", 0)) >= 4, EVENT_CAP, "timeouts")
        efforts = {ns(m): m.effort[0] for m in probe.states}
        assert efforts[1_000_000] == pytest.approx(0.1)  # the answered step applied the command
        assert all(efforts[k * 1_000_000] == 0.0 for k in range(2, 6)), efforts  # then zero, not held
        assert probe.last_diag()["state"] == "running"


def test_a_timeout_can_pause_the_run(probe):
    with SimProcess(params_file=THICK, params={**LOCK, "lockstep_timeout": 0.05,
                                                 "lockstep_timeout_action": "pause", "diagnostics_rate": 10.0}) as proc:
        probe.wait_for_sim(proc)
        probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands").publish(Float64MultiArray(data=[0.1, 0.0]))
        probe.spin_until(lambda: probe.last_diag().get("state") == "paused", EVENT_CAP, "paused by the timeout")
        assert probe.last_diag()["steps"] == "1"  # stepped on the first command, paused at the next wait point
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        probe.spin_until(lambda: int(probe.last_diag().get("lockstep_timeouts", 0)) >= 2, EVENT_CAP, "second timeout")


def lockstep_run_recorded(tmp_path, name: str, burn: bool) -> list:
    """The README recipe in lockstep (thick arm, 1 % damping, pd_controller) to t = 2 s, recorded with
    `record`; the /joint_states of the bag (the paused final state's republications dropped)."""
    from rosutil import Probe

    probe = Probe(f"flexarm_lockstep_probe_{name}")
    # a CPU-bound process beside the run (this machine has 2 cores: the sim, pd and record share the rest)
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if burn else None
    sim = SimProcess(params_file=THICK, params={**LOCK, "end_time": 2.0})
    bag, log = tmp_path / name, tmp_path / f"{name}.log"
    rec = pd = None
    try:
        probe.wait_for_sim(sim)
        with open(log, "w") as f:
            rec = subprocess.Popen([sys.executable, "-m", "flexarm_ros.record", "-o", str(bag), "/joint_states"],
                                   cwd=ROOT, stdout=f, stderr=subprocess.STDOUT, text=True)
        wait_for_line(log, "recording", EVENT_CAP)
        pd = SimProcess(module="flexarm_ros.pd_controller",
                        params={"target": [0.6, -0.8], "kp": [5.0, 0.5], "kd": [0.2, 0.02]})
        until_time(probe, 2.0)
    finally:
        if rec is not None:
            rec.send_signal(signal.SIGINT)
            rec.wait(timeout=EVENT_CAP)
        for p in (pd, sim):
            if p is not None:
                p.stop()
        if burner is not None:
            burner.kill()
            burner.wait()
        probe.destroy_node()
    assert rec.returncode == 0 and "0 missed" in log.read_text(), log.read_text()
    states = [m for _, m in read_independently(bag)["/joint_states"]]
    out, seen = [], set()
    for m in states:
        if ns(m) not in seen:
            seen.add(ns(m))
            out.append((ns(m), tuple(m.position), tuple(m.velocity), tuple(m.effort)))
    assert [s[0] for s in out] == [k * 1_000_000 for k in range(2001)]  # every step from 0, in order
    return out


def test_the_pd_recipe_in_lockstep_is_bit_identical_run_to_run_and_beside_a_cpu_bound_process(tmp_path, ros_context):
    a = lockstep_run_recorded(tmp_path, "run_a", burn=False)
    b = lockstep_run_recorded(tmp_path, "run_b", burn=False)
    c = lockstep_run_recorded(tmp_path, "run_c", burn=True)
    assert a == b, next(k for k in range(len(a)) if a[k] != b[k])
    assert a == c, next(k for k in range(len(a)) if a[k] != c[k])
    assert a[-1][1] != a[0][1]  # it moved
    # the same law in process (control.pd.TrackingPD, the object the node hosts) on the core: the same run to 1e-12
    for k, (position, velocity) in enumerate(in_process_pd_run(2000)):
        np.testing.assert_allclose(a[k + 1][1], position, rtol=0, atol=1e-12, err_msg=f"step {k + 1}")
        np.testing.assert_allclose(a[k + 1][2], velocity, rtol=0, atol=1e-12, err_msg=f"step {k + 1}")


def in_process_pd_run(steps: int) -> list:
    """The README recipe's PD as an in-process controller (runs.closed_loop: each state answered with
    TrackingPD's torque — pd_controller's own law — applied over the next step, as lockstep does) on the node's
    arm (thick, 1 % damping, its effort limits); [(θ, θ̇)] of steps 1 … steps."""
    import math
    from dataclasses import replace

    from flexarm_ros.control.pd import TrackingPD
    from flexarm_ros.core.chain import ChainModel
    from flexarm_ros.core.arm import load_yaml
    from flexarm_ros.core.config import parameters_from_yaml
    from flexarm_ros.core.simulator import SimSettings, Simulator
    from flexarm_ros.runs import closed_loop

    chain = load_yaml(str(THICK))
    chain = replace(chain, links=tuple(replace(lk, damping_ratio=0.01) for lk in chain.links))
    limit = tuple(parameters_from_yaml(str(THICK))["effort_limit"])
    sim = Simulator(ChainModel(chain), SimSettings(initial_positions=(math.pi / 2, 0.0), command_timeout=0.0,
                                                   effort_limit=limit))
    cols, data, fault = closed_loop.run(sim, TrackingPD([5.0, 0.5], [0.2, 0.02], [0.6, -0.8], period=0.001),
                                        steps * 1e-3, setpoint=[0.6, -0.8])
    assert fault == "" and len(data) == steps + 1
    th = data[1:, [cols.index("theta1"), cols.index("theta2")]]
    thd = data[1:, [cols.index("theta_dot1"), cols.index("theta_dot2")]]
    return list(zip(th, thd))


def run_controller(kind: str, params: dict, args: list, t_end: float) -> dict:
    """A lockstep run to t_end with a controller of lockstep_controllers.py; its states by stamp, the last
    /diagnostics. A probe of its own per run: no sample of an earlier run can reach it."""
    from rosutil import Probe

    probe = Probe(f"flexarm_lockstep_{kind}_{time.monotonic_ns()}")
    proc = SimProcess(params_file=THICK, params={**LOCK, "end_time": t_end, **params})
    ctl = None
    try:
        probe.wait_for_sim(proc)
        ctl = subprocess.Popen([sys.executable, str(ROOT / "test" / "lockstep_controllers.py"), kind, *args],
                               cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        until_time(probe, t_end)
        probe.spin_until(lambda: probe.last_diag().get("state") == "paused", EVENT_CAP, "the paused end")
        diag = probe.last_diag()
    finally:
        if ctl is not None:
            ctl.send_signal(signal.SIGINT)
            ctl.wait(timeout=EVENT_CAP)
        proc.stop()
        probe.destroy_node()
    states = by_stamp(probe.states)
    return {"states": {k: (tuple(m.position), tuple(m.velocity), tuple(m.effort)) for k, m in states.items()},
            "diag": diag}


def test_a_sim_time_timer_controller_is_waited_for_at_its_own_period(ros_context):
    """A 250 Hz controller on /clock (like ros2_control_node) and lockstep_period 4 ms: each command
    holds for 4 steps, stamped with the clock of the state it answers; two runs are identical."""
    runs = [run_controller("timer", {"lockstep_period": 0.004, "diagnostics_rate": 10.0}, ["--period", "0.004"],
                           1.0) for _ in range(2)]
    assert runs[0]["states"] == runs[1]["states"]
    d = runs[0]["diag"]
    assert d["lockstep_answers"] == "250" and d["lockstep_timeouts"] == "0", d  # t = 0, 4 ms, …, 996 ms
    efforts = [runs[0]["states"][k * 1_000_000][2] for k in range(1, 1001)]
    for k in range(0, 1000, 4):  # zero-order hold over each controller period
        assert len({efforts[k + j] for j in range(4)}) == 1, k
    assert efforts[0] != efforts[4]


def test_a_client_that_publishes_only_changes_is_held_through_timeouts(ros_context):
    """Position set-points while they ramp (0.3 s), then silence: the sim holds the last set-point through
    lockstep timeouts and the arm settles there; two runs are identical."""
    # a 0.2 s wall deadline: far above any answer during the ramp on a loaded slow machine (lockstep round
    # trips p99 1-7 ms), so the runs' timeouts fall only in the silence after it: the same on every machine.
    # A state every 2 ms: 150 answers in the ramp, 75 timeouts (15 s of wall time) in the silence
    runs = [run_controller("changes", {"lockstep_timeout": 0.2, "trajectory_mode": "servo", "publish_rate": 500.0,
                                       "diagnostics_rate": 10.0}, ["--ramp", "0.3"], 0.45)
            for _ in range(2)]
    assert runs[0]["states"] == runs[1]["states"]
    d = runs[0]["diag"]
    assert int(d["lockstep_answers"]) >= 125 and int(d["lockstep_timeouts"]) >= 50, d
    final = runs[0]["states"][450_000_000][0]
    np.testing.assert_allclose(final, [1.2, -0.4], atol=0.05)
