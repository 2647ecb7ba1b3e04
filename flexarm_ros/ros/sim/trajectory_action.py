"""`~/follow_joint_trajectory` (control_msgs/action/FollowJointTrajectory) and `~/controller_state`,
with joint_trajectory_controller's Jazzy semantics; the tolerance logic is core/goals.py.

Threads: goals are validated and accepted by the executor (goal, cancel and accept callbacks); the
stepping thread checks the running goal after every step (:meth:`after_step_locked`, the node's lock
held) and ends it on a tolerance, a fault, a reset or another command; a wall timer
(`action_monitor_rate`, JTC's action_monitor_period) publishes feedback and hands ended goals to
their execute coroutines, which set the final status. Only the executor thread completes futures,
so a coroutine is always resumed by the executor it waits in.

Semantics (each tested over DDS in test_ros_trajectory_action.py):

* rejected at goal time, with the reason logged and counted in /diagnostics: unknown joints, missing
  joints (unless allow_partial_joints_goal: the others hold their position), no points, times not
  strictly increasing, a non-zero final velocity (unless allow_nonzero_velocity_at_trajectory_end),
  an end already in the past (header.stamp in simulation time; 0 = now), a multi-dof trajectory, a
  bad tolerance value;
* a new goal preempts the running one: ABORTED, INVALID_GOAL, "Current goal preempted by new
  incoming action." (JTC's words); cancel → CANCELED, the arm holding where it is;
* a path tolerance broken → ABORTED, PATH_TOLERANCE_VIOLATED, holding; the goal tolerances and the
  stopped-velocity tolerance met from the last point on → SUCCEEDED, SUCCESSFUL; not met within
  goal_time_tolerance → ABORTED, GOAL_TOLERANCE_VIOLATED, holding;
* a fault, ~/reset or a command on another topic ends a running goal: ABORTED, INVALID_GOAL, with
  the reason (JTC has no code for them).

Lockstep: a running goal answers every wait point itself (the sim steps as fast as it can while the
goal runs, then waits for a controller again); a goal accepted while the run waits starts at the
state it waits at, so a goal sent to a waiting lockstep sim gives the same run every time.
"""
from __future__ import annotations

import numpy as np
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointTrajectoryControllerState
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ...core.goals import INVALID_GOAL, GoalError, GoalMonitor, Tolerances, goal_tolerances
from ...core.simulator import CommandRefused
from ...core.trajectories import PreparedTrajectory, TrajectoryError
from . import commands as cmd
from .publishers import set_stamp


#: queue depth of the action's goal, cancel and result services
REQUEST_DEPTH = 1000


class GoalRejected(ValueError):
    """A goal that is not accepted; the message names the field."""


def fill_partial(traj: JointTrajectory, joint_names, held) -> JointTrajectory:
    """A copy naming every joint: the joints the goal leaves out hold `held` (rad), at rest."""
    missing = [j for j in joint_names if j not in traj.joint_names]
    if not missing:
        return traj
    out = JointTrajectory(header=traj.header, joint_names=list(traj.joint_names) + missing)
    extra = [float(held[list(joint_names).index(j)]) for j in missing]
    for pt in traj.points:
        out.points.append(JointTrajectoryPoint(
            positions=list(pt.positions) + extra,
            velocities=list(pt.velocities) + [0.0] * len(missing) if len(pt.velocities) else [],
            accelerations=list(pt.accelerations) + [0.0] * len(missing) if len(pt.accelerations) else [],
            time_from_start=pt.time_from_start))
    return out


def parse_goal(goal, joint_names, now: float, held, defaults: Tolerances, allow_partial: bool,
               allow_nonzero_end: bool):
    """A FollowJointTrajectory goal → (start s or None, PreparedTrajectory, Tolerances, duration s); GoalRejected."""
    try:
        if len(goal.multi_dof_trajectory.joint_names) or len(goal.multi_dof_trajectory.points):
            raise GoalRejected("multi_dof_trajectory: this arm has no multi-dof joints (leave it empty)")
        traj = goal.trajectory
        if not traj.joint_names:
            raise GoalRejected("trajectory.joint_names: empty")
        if allow_partial:
            cmd._index(traj.joint_names, list(joint_names), "trajectory.joint_names")  # unknown / twice
            traj = fill_partial(traj, joint_names, held)
        start, times, P, V, A = cmd.parse_trajectory(traj, list(joint_names))
        last = traj.points[-1]
        if not allow_nonzero_end and len(last.velocities) and np.max(np.abs(last.velocities)) > np.finfo(
                np.float32).eps:
            raise GoalRejected(f"trajectory.points[{len(traj.points) - 1}].velocities: the last point must be at "
                               "rest (allow_nonzero_velocity_at_trajectory_end is false)")
        if start is not None and start + times[-1] < now:
            raise GoalRejected(f"trajectory.header.stamp: the trajectory ends at t = {start + times[-1]:.6f} s, "
                               f"before now ({now:.6f} s, simulation time; 0 = start now)")
        tol = goal_tolerances(
            defaults, list(joint_names),
            [(t.name, t.position, t.velocity, t.acceleration) for t in goal.path_tolerance],
            [(t.name, t.position, t.velocity, t.acceleration) for t in goal.goal_tolerance],
            cmd.duration_to_sec(goal.goal_time_tolerance))
        if len(goal.component_path_tolerance) or len(goal.component_goal_tolerance):
            raise GoalRejected("component_path_tolerance, component_goal_tolerance: only for multi-dof joints")
        prepared = PreparedTrajectory(times, P, V, A)
    except (cmd.CommandError, TrajectoryError, GoalError) as exc:
        raise GoalRejected(f"{'' if str(exc).startswith(('trajectory', 'path_', 'goal_')) else 'trajectory.'}{exc}") \
            from None
    return start, prepared, tol, float(times[-1])


class ActiveGoal:
    """A goal the server accepted: its handle, monitor, trajectory and the future its coroutine awaits."""

    def __init__(self, handle, monitor: GoalMonitor, prepared):
        self.handle = handle
        self.monitor = monitor
        self.prepared = prepared
        self.future = Future()
        self.feedback = None  #: (t, desired (3, N), actual (3, N)) of the last step, for the timer


class TrajectoryActionServer:
    """The action server and the controller-state topic of a SimNode (node.lock guards everything here)."""

    def __init__(self, node, monitor_rate: float, defaults: Tolerances, allow_partial: bool,
                 allow_nonzero_end: bool):
        self.node = node
        self.defaults = defaults
        self.allow_partial = allow_partial
        self.allow_nonzero_end = allow_nonzero_end
        self.active: ActiveGoal | None = None
        self.ended: list[ActiveGoal] = []
        self.goals: dict[bytes, ActiveGoal] = {}
        # service queues deeper than the default 10: a storm of requests faster than the executor takes
        # them would otherwise lose the oldest (a client waiting for ever for its goal's response)
        deep = QoSProfile(depth=REQUEST_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.server = ActionServer(node, FollowJointTrajectory, "~/follow_joint_trajectory",
                                   execute_callback=self._execute, goal_callback=node.callback_guards.guarded(self._on_goal, GoalResponse.REJECT),
                                   handle_accepted_callback=self._on_accepted, cancel_callback=self._on_cancel,
                                   goal_service_qos_profile=deep, result_service_qos_profile=deep,
                                   cancel_service_qos_profile=deep)
        self.pub_state = node.create_publisher(JointTrajectoryControllerState, "~/controller_state", 10)
        self.state_msg = JointTrajectoryControllerState(joint_names=list(node.joint_names))
        self.timer = node.create_timer(1.0 / monitor_rate,
                                       node.callback_guards.guarded(self._on_timer, where="follow_joint_trajectory monitor"))
        self.accepted = self.rejected = 0

    # ------------------------------------------------------------------ executor: goals
    def _parse(self, goal):
        with self.node.lock:
            now, held = self.node.sim.t, self.node.sim.state.Q[: self.node.N].copy()
        return parse_goal(goal, self.node.joint_names, now, held, self.defaults, self.allow_partial,
                          self.allow_nonzero_end)

    def _on_goal(self, goal) -> GoalResponse:
        try:
            self._parse(goal)
        except GoalRejected as exc:
            self.rejected += 1
            self.node.reject("follow_joint_trajectory", exc)
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _on_accepted(self, handle) -> None:
        node = self.node
        try:
            start, prepared, tol, duration = self._parse(handle.request)
        except GoalRejected as exc:  # the state moved between goal and acceptance (an end now in the past)
            start = prepared = None
            reason = str(exc)
        a = None
        with node.lock:
            self._preempt_locked()
            if prepared is not None:
                t0 = node.sim.t if start is None else max(start, node.sim.t)
                a = ActiveGoal(handle, GoalMonitor(tol, t0 + duration, tuple(node.joint_names)), prepared)
                try:
                    node.sim.command_prepared(t0, prepared)
                    self.active = a
                except CommandRefused as exc:
                    a.monitor.end("aborted", INVALID_GOAL, str(exc))
                    self.ended.append(a)
            else:
                a = ActiveGoal(handle, GoalMonitor(self.defaults, 0.0, ()), None)
                a.monitor.end("aborted", INVALID_GOAL, reason)
                self.ended.append(a)
        self.goals[bytes(handle.goal_id.uuid)] = a
        self.accepted += 1
        if node.gate is not None:  # lockstep: a waiting run starts stepping on the goal
            node.gate.poke()
        handle.execute()

    def _preempt_locked(self) -> None:
        if self.active is not None:
            self.active.monitor.end("aborted", INVALID_GOAL, "Current goal preempted by new incoming action.")
            self.ended.append(self.active)
            self.active = None

    def _on_cancel(self, handle) -> CancelResponse:
        node = self.node
        with node.lock:
            a = self.active
            if a is not None and bytes(a.handle.goal_id.uuid) == bytes(handle.goal_id.uuid):
                a.monitor.end("canceled", 0, "Goal canceled: holding position")
                self.active = None
                self.ended.append(a)
                self._hold_locked()
        return CancelResponse.ACCEPT

    async def _execute(self, handle):
        a = self.goals.get(bytes(handle.goal_id.uuid))
        outcome = await a.future
        self.goals.pop(bytes(handle.goal_id.uuid), None)
        result = FollowJointTrajectory.Result(error_code=outcome.error_code, error_string=outcome.error_string)
        if outcome.status == "succeeded":
            handle.succeed()
        elif outcome.status == "canceled":
            handle.canceled()
        else:
            handle.abort()
        return result

    def _on_timer(self) -> None:
        """Hand ended goals to their coroutines; publish the running goal's feedback (executor thread)."""
        with self.node.lock:
            ended, self.ended = self.ended, []
            a = self.active
            snap = a.feedback if a is not None else None
        for e in ended:
            if not e.future.done():
                e.future.set_result(e.monitor.outcome)
        if snap is not None and a.handle.is_active:
            t, desired, actual = snap
            fb = FollowJointTrajectory.Feedback(joint_names=list(self.node.joint_names))
            set_stamp(fb.header.stamp, t)
            for point, values in ((fb.desired, desired), (fb.actual, actual), (fb.error, desired - actual)):
                point.positions, point.velocities, point.accelerations = (v.tolist() for v in values)
            a.handle.publish_feedback(fb)

    # ------------------------------------------------------------------ stepping thread (lock held)
    def _hold_locked(self) -> None:
        sim = self.node.sim
        if sim.status.state != "fault":
            try:
                sim.command_position(sim.state.Q[: self.node.N].copy())
            except CommandRefused:
                pass

    def end_active_locked(self, reason: str) -> None:
        """End the running goal from outside (~/reset, a fault): ABORTED with the reason."""
        if self.active is not None:
            self.active.monitor.end("aborted", INVALID_GOAL, reason)
            self.ended.append(self.active)
            self.active = None

    def after_step_locked(self, publish_state: bool) -> None:
        """Check the running goal at the state just reached; publish ~/controller_state when due."""
        sim = self.node.sim
        traj = sim.trajectory
        st = sim.state
        N = self.node.N
        sampled = []

        def sample():
            """(desired, actual): (3, N) each, position / velocity / acceleration; evaluated once per step."""
            if not sampled:
                sampled.append((np.array(traj(st.t)), np.array([st.Q[:N], st.Qd[:N], st.Qdd[:N]])))
            return sampled[0]

        if publish_state and traj is not None and self.pub_state.get_subscription_count():
            self._publish_state(st, *sample())
        a = self.active
        if a is None:
            return
        if sim.status.state == "fault":
            self.end_active_locked(f"fault: {sim.status.fault}; call ~/reset")
            return
        if sim.pending is not None and sim.pending[1] is a.prepared:
            return  # accepted, starts at its stamp
        if traj is None or sim.trajectory_source is not a.prepared:
            self.end_active_locked(f"the trajectory was replaced by a {sim.status.mode} command")
            return
        desired, actual = sample()
        a.feedback = (st.t, desired, actual)
        outcome = a.monitor.update(st.t, desired, actual)
        if outcome is not None:
            self.active = None
            self.ended.append(a)
            if outcome.status == "aborted":
                self._hold_locked()

    def _publish_state(self, st, desired, actual) -> None:
        m = self.state_msg
        set_stamp(m.header.stamp, st.t)
        for point, values in ((m.reference, desired), (m.feedback, actual), (m.error, desired - actual)):
            point.positions, point.velocities, point.accelerations = (v.tolist() for v in values)
        m.output.effort = st.tau.tolist()
        m.speed_scaling_factor = 1.0
        self.pub_state.publish(m)
