"""What the sim's /diagnostics says: its level, message and key values, from a snapshot of its state.

Pure (no rclpy): the node takes the snapshot under its lock and publishes the result.
"""
from __future__ import annotations

from dataclasses import dataclass

from .guards import bounded


@dataclass
class Snapshot:
    """The simulator's status as /diagnostics reports it (taken under the node's lock)."""

    t: float
    state: str
    fault: str
    mode: str
    watchdog_tripped: bool
    steps: int
    unconverged_steps: int
    rejected_commands: int
    last_rejection: str
    callback_errors: int


def report(s: Snapshot, loop, gate, target_rtf: float, command_age_ms=(float("nan"),) * 3) -> tuple[str, str, dict]:
    """(level ok / warn / error, message, {key: value}) of a snapshot, the stepping loop's counters (loop.PacedLoop),
    in lockstep the gate's (lockstep.LockstepGate; None in real time), and in real time the commands' ages
    (command_age.CommandAge: p50, p99, max ms)."""
    if s.state == "fault":
        level, msg = "error", bounded(f"fault: {s.fault}; call ~/reset")
    elif s.watchdog_tripped:
        level, msg = "warn", "running (command watchdog tripped: no command within command_timeout)"
    elif gate is not None and s.state == "running":
        level, msg = "ok", f"running in lockstep ({gate.state})"
    elif s.state == "running" and target_rtf > 0 and loop.achieved_rtf < 0.95 * target_rtf and s.steps > 0:
        level, msg = "warn", f"running behind real time (achieved {loop.achieved_rtf:.3f})"
    else:
        level, msg = "ok", s.state
    kv = {"state": s.state, "mode": s.mode, "sim_time": f"{s.t:.6f}", "steps": str(s.steps),
          "achieved_real_time_factor": f"{loop.achieved_rtf:.3f}", "target_real_time_factor": f"{target_rtf:g}",
          "loop_busy_s": f"{loop.busy:.3f}", "lag_ms": f"{1e3 * loop.lag:.3f}", "max_lag_ms": f"{1e3 * loop.max_lag:.3f}",
          "step_overruns": str(loop.overruns), "deadline_slips": str(loop.slips),
          "thread_priority": str(loop.priority if loop.fifo else 0),
          "rejected_commands": str(s.rejected_commands), "last_rejection": s.last_rejection,
          "callback_errors": str(s.callback_errors),
          "watchdog_tripped": str(s.watchdog_tripped), "unconverged_steps": str(s.unconverged_steps),
          "fault": bounded(s.fault)}
    if gate is None:
        kv.update({f"command_age_ms_{k}": f"{v:.3f}" for k, v in zip(("p50", "p99", "max"), command_age_ms)})
    else:
        rt50, rt99 = gate.round_trip_ms()
        kv["target_real_time_factor"] = "lockstep"
        kv.update({"lockstep_state": gate.state, "lockstep_answers": str(gate.answers),
                   "lockstep_timeouts": str(gate.timeouts), "lockstep_stale_commands": str(gate.stale),
                   "lockstep_wait_s": f"{gate.wait_s:.3f}", "command_delay_steps": str(gate.delay_steps),
                   "lockstep_round_trip_ms_p50": f"{rt50:.3f}", "lockstep_round_trip_ms_p99": f"{rt99:.3f}"})
    return level, msg, kv
