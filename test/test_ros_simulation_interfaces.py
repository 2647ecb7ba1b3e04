"""simulation_interfaces over DDS: features said truthfully, play / pause / stop, stepping by service and by
action (exactly n steps of dt), reset scopes, and a lockstep run's state."""
import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from simulation_interfaces.action import SimulateSteps
from simulation_interfaces.msg import Result, SimulationState, SimulatorFeatures
from simulation_interfaces.srv import (GetSimulationState, GetSimulatorFeatures, ResetSimulation,
                                       SetSimulationState, StepSimulation)

from rosutil import ROOT, start_sim, stamp_s

WAIT = 300
THICK = ROOT / "config" / "thick_arm.yaml"


def state(probe):
    r = probe.call(GetSimulationState, "get_simulation_state", GetSimulationState.Request())
    assert r.result.result == Result.RESULT_OK
    return r.state.state, r.result.error_message


def set_state(probe, s):
    return probe.call(SetSimulationState, "set_simulation_state",
                      SetSimulationState.Request(state=SimulationState(state=s))).result


def latest_t(probe, settle_on=None):
    """Simulation time of the newest joint_states sample (paused: republished at 10 Hz, stamp unchanged)."""
    n = len(probe.states)
    probe.spin_until(lambda: len(probe.states) > n + 1, WAIT, "a republication")
    return stamp_s(probe.states[-1])


def test_features_states_stepping_and_reset(probe):
    with start_sim(probe, {"command_timeout": 0.0}, params_file=THICK):
        f = probe.call(GetSimulatorFeatures, "get_simulator_features", GetSimulatorFeatures.Request()).features
        assert set(f.features) == {SimulatorFeatures.SIMULATION_RESET, SimulatorFeatures.SIMULATION_STATE_GETTING,
                                   SimulatorFeatures.SIMULATION_STATE_SETTING, SimulatorFeatures.SIMULATION_STATE_PAUSE,
                                   SimulatorFeatures.STEP_SIMULATION_SINGLE, SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
                                   SimulatorFeatures.STEP_SIMULATION_ACTION}
        assert "no entities" in f.custom_info
        assert state(probe)[0] == SimulationState.STATE_PLAYING
        assert set_state(probe, SimulationState.STATE_PLAYING).result == \
            SetSimulationState.Response.ALREADY_IN_TARGET_STATE
        r = probe.call(StepSimulation, "step_simulation", StepSimulation.Request(steps=3))
        assert r.result.result == Result.RESULT_OPERATION_FAILED and "not paused" in r.result.error_message
        assert set_state(probe, SimulationState.STATE_PAUSED).result == Result.RESULT_OK
        assert state(probe)[0] == SimulationState.STATE_PAUSED
        t0 = latest_t(probe)
        assert latest_t(probe) == t0  # paused: time stands
        assert probe.call(StepSimulation, "step_simulation",
                          StepSimulation.Request(steps=7)).result.result == Result.RESULT_OK
        assert latest_t(probe) == pytest.approx(t0 + 0.007, abs=1e-9)
        # the action: 250 steps with progress
        ac = ActionClient(probe, SimulateSteps, "/flexarm_sim/simulate_steps")
        assert ac.wait_for_server(timeout_sec=WAIT)
        feedback = []
        fut = ac.send_goal_async(SimulateSteps.Goal(steps=250), feedback_callback=feedback.append)
        probe.spin_until(fut.done, WAIT, "the goal response")
        res = fut.result().get_result_async()
        probe.spin_until(res.done, WAIT, "the result")
        assert res.result().status == GoalStatus.STATUS_SUCCEEDED
        assert res.result().result.result.result == Result.RESULT_OK
        # the last feedback can still be queued behind the result (the two travel apart): wait for it, an event
        probe.spin_until(lambda: feedback and feedback[-1].feedback.completed_steps == 250, WAIT, "the last feedback")
        done = [f.feedback.completed_steps for f in feedback]
        assert done == sorted(done) and done[-1] == 250 and feedback[-1].feedback.remaining_steps == 0
        assert latest_t(probe) == pytest.approx(t0 + 0.257, abs=1e-9)
        # stop: paused at the initial state
        assert set_state(probe, SimulationState.STATE_STOPPED).result == Result.RESULT_OK
        assert state(probe)[0] == SimulationState.STATE_STOPPED
        assert latest_t(probe) == 0.0
        assert set_state(probe, SimulationState.STATE_PAUSED).result == SetSimulationState.Response.INCORRECT_TRANSITION
        assert set_state(probe, SimulationState.STATE_QUITTING).result == Result.RESULT_FEATURE_UNSUPPORTED
        assert set_state(probe, SimulationState.STATE_PLAYING).result == Result.RESULT_OK
        probe.spin_until(lambda: stamp_s(probe.states[-1]) > 0.2, WAIT, "playing again")
        before, n = stamp_s(probe.states[-1]), len(probe.states)  # the newest time before the reset
        # reset: everything at once; a scope we cannot serve apart is said so
        r = probe.call(ResetSimulation, "reset_simulation", ResetSimulation.Request(scope=ResetSimulation.Request.SCOPE_SPAWNED))
        assert r.result.result == Result.RESULT_FEATURE_UNSUPPORTED
        r = probe.call(ResetSimulation, "reset_simulation", ResetSimulation.Request(scope=ResetSimulation.Request.SCOPE_ALL))
        assert r.result.result == Result.RESULT_OK
        # samples published before the reset may still be in flight: wait for one whose time went back
        probe.spin_until(lambda: any(stamp_s(m) < before for m in probe.states[n:]), WAIT, "a state after the reset")
        assert min(stamp_s(m) for m in probe.states[n:]) < 0.2
        assert state(probe)[0] == SimulationState.STATE_PLAYING


def test_a_lockstep_run_says_it_plays_while_it_waits(probe):
    with start_sim(probe, {"lockstep": True, "command_timeout": 0.0}, params_file=THICK):
        s, note = state(probe)
        assert s == SimulationState.STATE_PLAYING and note.startswith("lockstep: waiting for the first command")
