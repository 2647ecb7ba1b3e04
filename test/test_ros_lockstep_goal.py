"""A FollowJointTrajectory goal in lockstep (its own module: the action tests' module-wide sim would answer
too): the goal steps the run itself, and the same goal gives the same run, bit for bit."""
from action_msgs.msg import GoalStatus

from rosutil import start_sim, stamp_s
from helpers import THICK
from rosutil import EVENT_CAP, Client, goal


def lockstep_goal_run():
    """A servo-mode goal sent to a waiting lockstep sim: {stamp: position} of the run, and its diagnostics."""
    from rosutil import Probe

    probe = Probe("flexarm_lockstep_goal")
    proc = start_sim(probe, {"lockstep": True, "command_timeout": 0.0, "trajectory_mode": "servo",
                             "diagnostics_rate": 20.0, "link1.damping_ratio": 0.02, "link2.damping_ratio": 0.02},
                     params_file=THICK)
    try:
        client = Client(probe)
        h = client.send(goal([(0.4, [1.2, 0.3])]))
        status = client.result(h)
        probe.spin_until(lambda: int(probe.last_diag().get("steps", 0)) > 0 and "waiting" in
                         probe.last_diag().get("lockstep_state", ""), EVENT_CAP, "waiting again after the goal")
        run = {round(stamp_s(m) * 1000): tuple(m.position) for m in probe.states}
        return status, run, probe.last_diag()
    finally:
        proc.stop()
        probe.destroy_node()


def test_in_lockstep_a_goal_steps_the_run_itself_and_gives_the_same_run_every_time(ros_context):
    (status, code, _), first, diag = lockstep_goal_run()
    assert (status, code) == (GoalStatus.STATUS_SUCCEEDED, 0)
    assert int(diag["lockstep_timeouts"]) == 0 and int(diag["steps"]) >= 400  # no controller, no timeouts
    _, second, _ = lockstep_goal_run()
    common = sorted(set(first) & set(second))
    assert common[-1] >= 400 and max(first) == max(second)  # ended at the same step
    assert max(first) in common  # the paused end state, republished: both runs have it, whatever was dropped
    assert all(first[k] == second[k] for k in common)  # bit for bit, the end state included
