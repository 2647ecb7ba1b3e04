"""The README's controller-in-the-loop recipe, exactly as written, N times: how many reach the target.

    python bench/controller_runs.py [--runs 10] [--seconds 12]              # real time (the machine's delay)
    python bench/controller_runs.py --lockstep [--runs 10] [--delay-steps D]  # lockstep (a delay you choose)

Each run starts `sim` (thick_arm.yaml, 1 % modal damping on both links, real time, 1 kHz) and
`pd_controller` (target [0.6, -0.8] rad, kp [5.0, 0.5], kd [0.2, 0.02]) as two processes, as the
README shows, and watches /joint_states and /diagnostics from a third. A run succeeds when both
joints are within 5e-3 rad of the target and at rest (|θ̇| < 1e-2 rad/s) before --seconds of wall
time, with no fault reported. Prints one line per run and the count.

--lockstep: the sim waits for pd_controller's answer to every state (lockstep: true, end_time 10 s);
success is judged in simulation time (settled within the 10 s), and the final states of the runs
are compared: in lockstep they must all be the same, bit for bit.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))

from flexarm_ros.harness.loopback import ensure_loopback  # noqa: E402

ensure_loopback()
from flexarm_ros.harness.domains import reserve_into_environment  # noqa: E402

reserve_into_environment()  # its own, reserved on this host: no cross-talk with a sim you run

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from rosutil import SimProcess, spin_in_thread  # noqa: E402

TARGET = np.array([0.6, -0.8])
SIM_PARAMS = {"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01}
PD_PARAMS = {"target": [0.6, -0.8], "kp": [5.0, 0.5], "kd": [0.2, 0.02]}


class Watch(Node):
    def __init__(self):
        super().__init__("flexarm_controller_watch")
        self.last = None
        self.fault = ""
        self.t = 0.0  #: simulation time of the last state
        self.settled_at = None  #: simulation time at which the arm first was at the target, at rest
        self.create_subscription(JointState, "/joint_states", self._js, 100)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10)

    def reset(self):
        self.last, self.fault, self.t, self.settled_at = None, "", 0.0, None

    def _js(self, m):
        self.last = (np.array(m.position), np.array(m.velocity))
        self.t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        th, thd = self.last
        if self.settled_at is None and np.abs(th - TARGET).max() < 5e-3 and np.abs(thd).max() < 1e-2:
            self.settled_at = self.t

    def _diag(self, m):
        st = m.status[0]
        level = st.level if isinstance(st.level, int) else ord(st.level)
        if level == 2:
            self.fault = st.message


LOCKSTEP_END = 10.0  #: s of simulation time of a lockstep run


def one_lockstep_run(watch: Watch, delay_steps: int = 0, wall_cap: float = 600.0,
                     end: float = LOCKSTEP_END) -> tuple[bool, str, tuple]:
    """(success, why, final (θ, θ̇)) of the recipe in lockstep to `end` s of simulation time."""
    watch.reset()
    sim = SimProcess(params_file=ROOT / "config" / "thick_arm.yaml",
                     params={**SIM_PARAMS, "lockstep": True, "end_time": end, "command_delay_steps": delay_steps})
    pd = None
    try:
        t0 = time.monotonic()
        while watch.last is None and time.monotonic() - t0 < 120:
            time.sleep(0.05)
        if watch.last is None:
            return False, f"no joint states from the sim within 120 s:\n{sim.output()[-2000:]}", ()
        pd = SimProcess(params=PD_PARAMS, module="flexarm_ros.pd_controller")
        t0 = time.monotonic()
        while time.monotonic() - t0 < wall_cap and watch.t < end - 1e-9 and not watch.fault:
            time.sleep(0.05)
        wall = time.monotonic() - t0
        final = tuple(watch.last[0]) + tuple(watch.last[1])
        if watch.fault:
            return False, f"fault at t = {watch.t:.3f} s: {watch.fault}", final
        if watch.t < end - 1e-9:
            return False, f"only t = {watch.t:.3f} s after {wall_cap:g} s of wall time", final
        if watch.settled_at is None:
            th, _ = watch.last
            return False, f"not at the target at t = {end:g} s (error {np.abs(th - TARGET).max():.3g} rad)", final
        return True, (f"at the target at t = {watch.settled_at:.3f} s (simulation time; "
                      f"{end / wall:.2f}x real time)"), final
    finally:
        if pd is not None:
            pd.stop()
        sim.stop()


def one_run(watch: Watch, seconds: float) -> tuple[bool, str]:
    watch.reset()
    sim = SimProcess(params_file=ROOT / "config" / "thick_arm.yaml", params=SIM_PARAMS)
    pd = None
    try:
        t0 = time.monotonic()
        while watch.last is None and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        if watch.last is None:
            return False, f"no joint states from the sim within 60 s:\n{sim.output()[-2000:]}"
        pd = SimProcess(params=PD_PARAMS, module="flexarm_ros.pd_controller")
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            time.sleep(0.05)
            if watch.fault:
                return False, f"fault: {watch.fault}"
            th, thd = watch.last
            if np.abs(th - TARGET).max() < 5e-3 and np.abs(thd).max() < 1e-2:
                return True, f"at the target after {time.monotonic() - t0:.1f} s"
        th, _ = watch.last
        return False, f"not at the target after {seconds:g} s (error {np.abs(th - TARGET).max():.3g} rad)"
    finally:
        if pd is not None:
            pd.stop()
        sim.stop()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--seconds", type=float, default=12.0)
    p.add_argument("--lockstep", action="store_true", help="lockstep runs (10 s of simulation time each)")
    p.add_argument("--delay-steps", type=int, default=0, help="lockstep: command_delay_steps")
    p.add_argument("--sim-seconds", type=float, default=LOCKSTEP_END, help="lockstep: simulated seconds per run")
    a = p.parse_args()
    from machine import machine

    print(machine(), flush=True)
    rclpy.init()
    watch = Watch()
    ex = SingleThreadedExecutor()
    ex.add_node(watch)
    spinner = spin_in_thread(ex)
    ok = 0
    finals = set()
    try:
        for k in range(a.runs):
            if a.lockstep:
                success, why, final = one_lockstep_run(watch, a.delay_steps, end=a.sim_seconds)
                finals.add(final)
            else:
                success, why = one_run(watch, a.seconds)
            ok += success
            print(f"run {k + 1}: {'ok' if success else 'FAILED'} ({why})", flush=True)
    finally:
        rclpy.try_shutdown()
        spinner.join(5.0)
        ex.shutdown()
        watch.destroy_node()
    how = (f"lockstep, command_delay_steps {a.delay_steps}" if a.lockstep else "real time")
    print(f"{ok} of {a.runs} runs reached the target without a fault (thick arm, 1 % damping, {how}, 1 kHz; "
          f"pd_controller kp {PD_PARAMS['kp']}, kd {PD_PARAMS['kd']})")
    print("at the target: the first sample within 5e-3 rad of it and at rest (|θ̇| < 1e-2 rad/s); evaluate's "
          "settling_time asks only that the angles stay in the band, so it is earlier (1.052 s on this recipe)")
    if a.lockstep:
        print(f"final states at t = {a.sim_seconds:g} s: {len(finals)} distinct over {a.runs} runs "
              f"({'identical' if len(finals) == 1 else 'NOT identical'})")


if __name__ == "__main__":
    main()
