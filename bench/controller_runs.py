"""The README's controller-in-the-loop recipes, exactly as written, N times: how many hold the target.

    python bench/controller_runs.py [--runs 10] [--seconds 10] [--move-time T]   # real time (the machine's delay)
    python bench/controller_runs.py --lockstep [--runs 10] [--delay-steps D]     # lockstep (a delay you choose)
    python bench/controller_runs.py --recipe direct                              # the lockstep recipe in real time
    python bench/controller_runs.py --load 2                                     # beside two busy neighbours

Two recipes (RECIPES), both the thick arm (thick_arm.yaml, 1 % modal damping on both links, 1 kHz) and
`pd_controller` to the target [0.6, -0.8] rad, each started as its own process as the README shows:
``direct`` (the lockstep recipe: the joints driven directly, kp [5.0, 0.5], kd [0.2, 0.02]; tolerates
20 ms of loop delay) and ``geared`` (the real-time recipe: geared motors at the joints, hub_inertia
0.05 / 0.005 kg m², kp [1.0, 0.1], kd [0.3, 0.03]; tolerates 133 ms). Real-time runs take the geared
recipe, lockstep runs the direct one, unless --recipe says otherwise; with --move-time T the
controller makes a minimum-jerk move of T s; with --load N, N more processes keep a core busy each
(a loaded machine: the loop delay's tail grows). A third process watches /joint_states and /diagnostics
for the **whole run** (--seconds of
simulation time after the controller's first answer). A run succeeds when no fault is reported, the
arm ends within 5e-3 rad of the target and at rest (|θ̇| < 1e-2 rad/s), and once there it never left
that band. Each run's line gives the worst state it went through (the largest |θ − target| after
the first second, the fastest joint rate, the largest |θ2|) and, in real time, the commands' age
p50 / p99 / max from /diagnostics (the loop delay the controller's process added). Then the count.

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
sys.path.insert(0, str(ROOT / "bench"))

from flexarm_ros.harness.loopback import ensure_loopback  # noqa: E402

ensure_loopback()
from flexarm_ros.harness.domains import reserve_into_environment  # noqa: E402

reserve_into_environment()  # its own, reserved on this host: no cross-talk with a sim you run

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from recipes import RECIPES, TARGET as RECIPE_TARGET  # noqa: E402
from flexarm_ros.runs.scenario import SETTLING_TOLERANCE, at_target  # noqa: E402
from rosutil import SimProcess, spin_in_thread  # noqa: E402

TARGET = np.array(RECIPE_TARGET)  #: rad, the recipes' (bench/recipes.py)


class Watch(Node):
    """Every /joint_states sample and /diagnostics of a run: when it first settled, whether it left the band
    after, its worst state, the last diagnostics."""

    def __init__(self):
        super().__init__("flexarm_controller_watch")
        self.reset()
        self.create_subscription(JointState, "/joint_states", self._js, 1000)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10)

    def reset(self, t_start: float | None = None):
        self.last, self.fault, self.t, self.settled_at, self.left_at = None, "", 0.0, None, None
        self.t_start = t_start  #: simulation time of the controller's start (None: not yet)
        self.worst_err = self.worst_rate = self.worst_theta2 = 0.0
        self.diag: dict = {}

    def _js(self, m):
        self.last = (np.array(m.position), np.array(m.velocity))
        self.t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        th, thd = self.last
        if self.t_start is None:
            return
        inside = at_target(th, thd, TARGET)
        if self.settled_at is None and inside:
            self.settled_at = self.t
        elif self.settled_at is not None and self.left_at is None and np.abs(th - TARGET).max() >= SETTLING_TOLERANCE:
            self.left_at = self.t
        self.worst_rate = max(self.worst_rate, float(np.abs(thd).max()))
        self.worst_theta2 = max(self.worst_theta2, float(abs(th[1])))
        if self.t - self.t_start > 1.0:
            self.worst_err = max(self.worst_err, float(np.abs(th - TARGET).max()))

    def _diag(self, m):
        st = m.status[0]
        level = st.level if isinstance(st.level, int) else ord(st.level)
        self.diag = {kv.key: kv.value for kv in st.values}
        if level == 2:
            self.fault = st.message

    def worst(self) -> str:
        return (f"worst after 1 s: |θ − target| {self.worst_err:.3g} rad; fastest joint {self.worst_rate:.3g} rad/s; "
                f"largest |θ2| {self.worst_theta2:.3g} rad")


LOCKSTEP_END = 10.0  #: s of simulation time of a lockstep run


def one_lockstep_run(watch: Watch, sim_params: dict, pd_params: dict, delay_steps: int = 0, wall_cap: float = 600.0,
                     end: float = LOCKSTEP_END) -> tuple[bool, str, tuple]:
    """(success, why, final (θ, θ̇)) of a recipe in lockstep to `end` s of simulation time."""
    watch.reset(t_start=0.0)
    sim = SimProcess(params_file=ROOT / "config" / "thick_arm.yaml",
                     params={**sim_params, "lockstep": True, "end_time": end, "command_delay_steps": delay_steps})
    pd = None
    try:
        t0 = time.monotonic()
        while watch.last is None and time.monotonic() - t0 < 120:
            time.sleep(0.05)
        if watch.last is None:
            return False, f"no joint states from the sim within 120 s:\n{sim.output()[-2000:]}", ()
        pd = SimProcess(params=pd_params, module="flexarm_ros.pd_controller")
        t0 = time.monotonic()
        while time.monotonic() - t0 < wall_cap and watch.t < end - 1e-9 and not watch.fault:
            time.sleep(0.05)
        wall = time.monotonic() - t0
        final = tuple(watch.last[0]) + tuple(watch.last[1])
        if watch.fault:
            return False, f"fault at t = {watch.t:.3f} s: {watch.fault}", final
        if watch.t < end - 1e-9:
            return False, f"only t = {watch.t:.3f} s after {wall_cap:g} s of wall time", final
        th, thd = watch.last
        if watch.left_at is not None:
            return False, f"left the target at t = {watch.left_at:.3f} s; {watch.worst()}", final
        if watch.settled_at is None or not at_target(th, thd, TARGET):
            return False, f"not at the target at t = {end:g} s (error {np.abs(th - TARGET).max():.3g} rad)", final
        return True, (f"at the target at t = {watch.settled_at:.3f} s and held (simulation time; "
                      f"{end / wall:.2f}x real time); {watch.worst()}"), final
    finally:
        if pd is not None:
            pd.stop()
        sim.stop()


def one_run(watch: Watch, seconds: float, sim_params: dict, pd_params: dict) -> tuple[bool, str]:
    """(success, why) of one real-time run watched for `seconds` of simulation time after the controller starts."""
    watch.reset()
    sim = SimProcess(params_file=ROOT / "config" / "thick_arm.yaml", params=sim_params)
    pd = None
    try:
        t0 = time.monotonic()
        while watch.last is None and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        if watch.last is None:
            return False, f"no joint states from the sim within 60 s:\n{sim.output()[-2000:]}"
        pd = SimProcess(params=pd_params, module="flexarm_ros.pd_controller")
        while "first answer" not in pd.output() and time.monotonic() - t0 < 120:
            time.sleep(0.02)
        watch.t_start = watch.t
        end = watch.t_start + seconds
        t_wall = time.monotonic()
        while watch.t < end and not watch.fault and time.monotonic() - t_wall < 3 * seconds + 30:
            time.sleep(0.05)
        time.sleep(1.5)  # one more /diagnostics period (2 Hz) with this run's command ages
        d = watch.diag
        ages = (f"; command age p50 / p99 / max {d.get('command_age_ms_p50')} / {d.get('command_age_ms_p99')} / "
                f"{d.get('command_age_ms_max')} ms")
        th, thd = watch.last
        if watch.fault:
            return False, f"fault at t = {watch.t - watch.t_start:.3f} s: {watch.fault}; {watch.worst()}{ages}"
        if watch.left_at is not None:
            return False, (f"left the target at {watch.left_at - watch.t_start:.3f} s after settling at "
                           f"{watch.settled_at - watch.t_start:.3f} s; {watch.worst()}{ages}")
        if not at_target(th, thd, TARGET):
            return False, f"not at the target at the end (error {np.abs(th - TARGET).max():.3g} rad); {watch.worst()}{ages}"
        return True, f"at the target at {watch.settled_at - watch.t_start:.3f} s and held; {watch.worst()}{ages}"
    finally:
        if pd is not None:
            pd.stop()
        sim.stop()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--seconds", type=float, default=10.0, help="real time: s of simulation time watched per run")
    p.add_argument("--move-time", type=float, default=0.0, help="pd_controller move_time, s (0: a step)")
    p.add_argument("--lockstep", action="store_true", help="lockstep runs (10 s of simulation time each)")
    p.add_argument("--delay-steps", type=int, default=0, help="lockstep: command_delay_steps")
    p.add_argument("--sim-seconds", type=float, default=LOCKSTEP_END, help="lockstep: simulated seconds per run")
    p.add_argument("--load", type=int, default=0, help="processes that keep a core busy each beside the runs")
    p.add_argument("--recipe", choices=sorted(RECIPES), default=None,
                   help="the README's recipe to run (default: geared in real time, direct in lockstep)")
    a = p.parse_args()
    recipe = a.recipe or ("direct" if a.lockstep else "geared")
    sim_params, pd_params, what = RECIPES[recipe]
    pd_params = {**pd_params, "move_time": a.move_time}
    from machine import machine, start_load

    print(machine(), flush=True)
    load = start_load(a.load) if a.load else None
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
                success, why, final = one_lockstep_run(watch, sim_params, pd_params, a.delay_steps, end=a.sim_seconds)
                finals.add(final)
            else:
                success, why = one_run(watch, a.seconds, sim_params, pd_params)
            ok += success
            print(f"run {k + 1}: {'ok' if success else 'FAILED'} ({why})", flush=True)
    finally:
        if load is not None:
            load.set()
        rclpy.try_shutdown()
        spinner.join(5.0)
        ex.shutdown()
        watch.destroy_node()
    how = (f"lockstep, command_delay_steps {a.delay_steps}" if a.lockstep else "real time")
    how += f", {a.load} busy processes beside it" if a.load else ""
    print(f"{ok} of {a.runs} runs held the target without a fault (recipe {recipe}: thick arm, {what}, "
          f"1 % damping, {how}, 1 kHz; pd_controller kp {pd_params['kp']}, kd {pd_params['kd']}, "
          f"move_time {a.move_time:g} s)")
    print("at the target: the first sample within 5e-3 rad of it and at rest (|θ̇| < 1e-2 rad/s); evaluate's "
          "settling_time asks only that the angles stay in the band, so it is earlier")
    if a.lockstep:
        print(f"final states at t = {a.sim_seconds:g} s: {len(finals)} distinct over {a.runs} runs "
              f"({'identical' if len(finals) == 1 else 'NOT identical'})")


if __name__ == "__main__":
    main()
