"""The pacing thread of `sim`: steps against absolute wall-clock deadlines, supervised.

One step per iteration: under the node's lock, advance the simulator and publish what is due;
then sleep until the wall time at which that state is current (deadline = anchor +
(t_sim − anchor_sim) / real_time_factor), or not at all when real_time_factor is 0 (as fast as
possible, with /clock). Paused or in fault, the last valid state is republished at 10 Hz so that
late subscribers and recordings see where the arm is.

Timing counters (in /diagnostics):
  lag         how far the loop is behind its deadline now (0 when on time), ms;
  overruns    steps that left the loop more than one period behind its deadline; the next steps
              catch up (absolute deadlines), so a few are harmless: they are jitter, not drift;
  slips       times the loop was more than 0.1 s behind and re-anchored instead of bursting
              (simulated time then lags wall time by that much: the machine could not keep up).

Priority: `thread_priority` > 0 puts the stepping thread at that SCHED_FIFO priority in real time
(the loop sleeps most of each period, so it wakes on time instead of queueing behind other work).

Lockstep (`lockstep: true`): the loop waits for the controller instead of the wall clock, at
every wait point (lockstep.py has the rules): it opens the gate, publishes the state (/clock
last), takes the first command that answers it, applies it `command_delay_steps` later and steps
on to the next wait point; on a timeout the policy applies. Until the first command after start
or reset it waits without a timeout, republishing the state at 10 Hz.

Supervision: the loop runs inside a guard; if it ends by an exception while the node is not
shutting down, the reason is logged (FATAL) and `on_death` is called (the node shuts the context
down and the process exits non-zero, so a launch file's respawn or a supervisor restarts it).
"""
from __future__ import annotations

import os
import threading
import time
import traceback

import numpy as np


def set_fifo_priority(priority: int, setter=None) -> tuple[bool, str]:
    """SCHED_FIFO at priority (1–99) for the calling thread; (applied, what to log).

    As ros2_control's controller_manager: a refusal (no CAP_SYS_NICE, no rtprio limit, not Linux)
    is not an error, the thread keeps normal scheduling and the reason is reported.
    """
    setter = setter or getattr(os, "sched_setscheduler", None)
    if setter is None or not hasattr(os, "SCHED_FIFO"):
        return False, f"thread_priority {priority}: SCHED_FIFO not available here; normal scheduling"
    try:
        setter(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return False, (f"thread_priority {priority}: not permitted ({exc.strerror or exc}); normal scheduling "
                       "(grant CAP_SYS_NICE or an rtprio limit, e.g. in /etc/security/limits.conf)")
    return True, f"stepping thread at SCHED_FIFO priority {priority}"


#: the lockstep state while a FollowJointTrajectory goal steps the run
FOLLOWING = "following a FollowJointTrajectory goal"


class PacedLoop:
    IDLE_PERIOD = 0.1  #: s, republishing period while paused or in fault
    SLIP_LAG = 0.1     #: s behind the deadline at which the loop re-anchors

    def __init__(self, node, real_time_factor: float, dt: float, diagnostics_period: float, on_death,
                 priority: int = 0, gate=None, lockstep_every: int = 1,
                 lockstep_timeout: float = 1.0, lockstep_timeout_action: str = "hold", end_time: float = 0.0,
                 clock=time.perf_counter, sleep=time.sleep):
        self.node = node
        #: the wall clock (s) of both loops and the sleep of the real-time pacing: a test drives them with fakes
        self.clock, self.sleep = clock, sleep
        self.gate = gate  #: lockstep when set
        self.lockstep_every = lockstep_every  #: steps between wait points
        self.lockstep_timeout = lockstep_timeout  #: s of wall time
        self.lockstep_timeout_action = lockstep_timeout_action  #: hold | zero | pause
        self.end_time = end_time  #: s of simulation time at which the run pauses (0: never)
        self.priority = priority  #: requested SCHED_FIFO priority (0: normal scheduling)
        self.fifo = False  #: whether the stepping thread runs at it
        self.rtf = real_time_factor
        self.dt = dt
        self.diag_period = diagnostics_period
        self.on_death = on_death
        self.overruns = 0
        self.slips = 0
        self.lag = 0.0
        self.max_lag = 0.0
        self.achieved_rtf = 0.0
        self.busy = 0.0  #: s of wall time spent stepping and publishing (the loop's own load)
        self.reanchor = True
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._guarded, name="flexarm_sim_loop", daemon=True)
        self.error: BaseException | None = None

    def start(self) -> None:
        self.thread.start()

    def stop(self, timeout: float = 2.0) -> None:
        self.stopping.set()
        if self.gate is not None:
            self.gate.poke()
        if self.thread.is_alive() and threading.current_thread() is not self.thread:
            self.thread.join(timeout=timeout)

    def _guarded(self) -> None:
        try:
            self._run()
        except BaseException as exc:  # noqa: BLE001 - anything that ends the loop is reported
            if self.stopping.is_set() or not self.node.context.ok():
                return  # shutting down (SIGINT/SIGTERM invalidated the context): end quietly
            self.error = exc
            self.node.get_logger().fatal(f"simulation loop died: {exc!r}\n{traceback.format_exc()}")
            self.on_death(exc)

    def _run(self) -> None:
        node = self.node
        if self.priority > 0:
            # as fast as possible the loop never sleeps: at FIFO priority it would take a core from
            # everything else, so the priority is for real time only
            if self.rtf > 0:
                self.fifo, text = set_fifo_priority(self.priority)
            else:
                text = f"thread_priority {self.priority}: not applied as fast as possible (real_time_factor 0)"
            if self.fifo:
                node.get_logger().info(text)
            else:
                node.get_logger().warning(text)
        node.get_logger().info(node.running_text())
        if self.gate is not None:
            self._run_lockstep()
            return
        perf = self.clock
        rtf, period = self.rtf, (self.dt / self.rtf if self.rtf > 0 else 0.0)
        next_idle = perf()
        win = {"next_diag": perf(), "win_wall": perf(), "win_sim": node.sim.t}
        anchor_wall, anchor_sim = win["win_wall"], win["win_sim"]
        node.publish_now()
        while not self.stopping.is_set():
            t_wake = perf()
            stepped, t_sim = node.step_once()
            now = perf()
            self.busy += now - t_wake
            if self.reanchor:
                self.reanchor = False
                anchor_wall, anchor_sim = now, t_sim
                win.update(win_wall=now, win_sim=t_sim)
            self._window(now, t_sim, win)
            if stepped:
                self._check_end(t_sim)
            if not stepped:  # paused or fault: keep the last state visible to late joiners
                if now >= next_idle:
                    node.publish_now()
                    next_idle = now + self.IDLE_PERIOD
                self.stopping.wait(0.002)
                anchor_wall, anchor_sim = perf(), node.sim.t
                self.lag = 0.0
                continue
            if rtf > 0:
                deadline = anchor_wall + (t_sim - anchor_sim) / rtf
                late = perf() - deadline
                if late < 0:
                    self.lag = 0.0
                    self.sleep(-late)
                else:
                    self.lag = late
                    self.max_lag = max(self.max_lag, late)
                    if late > period:
                        self.overruns += 1
                    if late > self.SLIP_LAG:  # far behind: give up catching up rather than burst
                        self.slips += 1
                        anchor_wall, anchor_sim = perf(), t_sim

    def _check_end(self, t_sim: float) -> None:
        if self.end_time > 0 and t_sim >= self.end_time - 1e-9:
            self.node.reached_end(t_sim)

    def _window(self, now: float, t_sim: float, state: dict) -> None:
        """The achieved real-time factor over the diagnostics period, and /diagnostics when due."""
        if now >= state["next_diag"]:
            span = now - state["win_wall"]
            self.achieved_rtf = (t_sim - state["win_sim"]) / span if span > 0 else 0.0
            state.update(win_wall=now, win_sim=t_sim, next_diag=now + self.diag_period)
            self.node.publish_diagnostics()

    def _run_lockstep(self) -> None:
        """Step when the controller has answered (lockstep.LockstepGate), never on the wall clock."""
        node, gate = self.node, self.gate
        perf = self.clock
        every, action = self.lockstep_every, self.lockstep_timeout_action
        win = {"next_diag": perf(), "win_wall": perf(), "win_sim": node.sim.t}
        next_idle = 0.0
        answered = None  #: step whose wait point has been answered (or timed out)
        generation = gate.generation
        log = node.get_logger()
        while not self.stopping.is_set():
            now = perf()
            sim = node.sim
            self._window(now, sim.t, win)
            if gate.generation != generation:  # reset: start over at the initial state
                generation, answered = gate.generation, None
            if sim.status.state != "running":  # paused or fault: as in real time
                steps = sim.status.steps
                if sim.status.state == "paused" and steps % every == 0 and answered != steps \
                        and gate.opened_step != steps:
                    # a wait point at the paused state (start_paused, end_time, ~/pause): an answer to it
                    # counts when the run resumes (else the controller, which answers a state once, and
                    # the sim, which re-announces it on resume, would wait for each other)
                    node.open_wait_point(gate)
                    next_idle = now + self.IDLE_PERIOD
                elif now >= next_idle:
                    node.publish_now()
                    next_idle = now + self.IDLE_PERIOD
                self.stopping.wait(0.002)
                continue
            steps = sim.status.steps
            if steps % every == 0 and answered != steps and node.following_goal():
                answered = steps  # an action goal is the command in force: it answers every wait point
                gate.state = FOLLOWING
            elif gate.state == FOLLOWING:
                gate.state = "waiting for the first command" if gate.first else "stepping"
            if steps % every == 0 and answered != steps:
                if gate.opened_step != steps:  # start, reset, resume after ~/step: announce this state
                    node.open_wait_point(gate)
                    next_idle = perf() + self.IDLE_PERIOD
                was_first = gate.first
                kind, apply, topic = gate.take(self.IDLE_PERIOD if gate.first else self.lockstep_timeout)
                if kind == gate.POKE:
                    continue
                if kind == gate.IDLE:  # no first command yet: keep the state visible, keep waiting
                    node.publish_now()
                    continue
                if kind == gate.ANSWER:
                    if was_first:
                        log.info(f"lockstep: first command on {topic} at t = {sim.t:.6f} s: stepping"
                                 + (f" until end_time = {self.end_time:g} s" if self.end_time else ""))
                    if gate.burst:
                        log.info(f"lockstep: the controller answers again after {gate.burst} timeouts")
                        gate.burst = 0
                    gate.schedule(steps, apply, topic)
                else:  # TIMEOUT
                    if gate.burst == 1:
                        log.warning(f"lockstep: no command within lockstep_timeout = {self.lockstep_timeout:g} s "
                                    f"(wall) of the state at t = {sim.t:.6f} s; "
                                    + {"hold": "holding the last command", "zero": "zero torque",
                                       "pause": "pausing (resume with ~/pause false)"}[action]
                                    + " (said once; counted in /diagnostics as lockstep_timeouts)")
                    if action == "pause":
                        node.pause()
                        continue
                    if action == "zero":
                        node.apply_command(lambda s: s.command_torque(np.zeros(s.N)), "lockstep_timeout")
                answered = steps
            for apply, topic in gate.due(steps):
                node.apply_command(apply, topic)
            t_wake = perf()
            stepped, t_sim = node.step_once(open_gate=gate if (steps + 1) % every == 0 else None)
            self.busy += perf() - t_wake
            if stepped:
                self._check_end(t_sim)
