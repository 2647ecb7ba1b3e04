"""The real-time pacing of the sim's stepping loop (ros/sim/loop.PacedLoop) against a fake clock: what
real time guarantees, asserted exactly, without depending on the machine's speed."""
import pytest

from flexarm_ros.ros.sim.loop import PacedLoop  # noqa: E402

pytestmark = pytest.mark.physics  # no ROS process: the loop runs in this thread on a fake node


class FakeClock:
    def __init__(self):
        self.now = 100.0
        self.sleeps = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        assert s >= 0
        self.sleeps.append(s)
        self.now += s


class FakeNode:
    """Steps of dt simulation seconds, each costing cost(k) seconds of the fake wall clock."""

    class _Log:
        def info(self, *_a, **_k):
            pass

        warning = error = fatal = info

    class _Sim:
        t = 0.0

    def __init__(self, clock, dt, steps, cost):
        self.clock, self.dt, self.steps, self.cost = clock, dt, steps, cost
        self.sim = self._Sim()
        self.k = 0
        self.start_at_step = []  #: fake wall time at which each step began
        self.loop = None

    def get_logger(self):
        return self._Log()

    def running_text(self):
        return "running"

    def publish_now(self):
        pass

    def publish_diagnostics(self):
        pass

    def reached_end(self, t):
        pass

    def step_once(self, open_gate=None):
        self.start_at_step.append(self.clock.now)
        self.clock.now += self.cost(self.k)
        self.k += 1
        self.sim.t = self.k * self.dt
        if self.k >= self.steps:
            self.loop.stopping.set()
        return True, self.sim.t


def run(rtf, dt, steps, cost):
    clock = FakeClock()
    node = FakeNode(clock, dt, steps, cost)
    loop = PacedLoop(node, rtf, dt, 1.0, on_death=None, clock=clock, sleep=clock.sleep)
    node.loop = loop
    loop._run()
    return node, loop, clock


def test_a_loop_faster_than_real_time_waits_for_each_deadline():
    """Each step costs 0.3 ms of a 1 ms period: from the anchor (the end of the first step) step k starts
    exactly at its deadline, (k − 1)·dt/rtf later."""
    node, loop, clock = run(1.0, 1e-3, 200, lambda k: 3e-4)
    s = node.start_at_step
    for k in range(1, len(s)):
        assert s[k] - s[1] == pytest.approx((k - 1) * 1e-3, abs=1e-9)
    assert loop.overruns == 0 and loop.slips == 0 and loop.lag == 0.0
    assert all(x == pytest.approx(7e-4, abs=1e-9) for x in clock.sleeps[1:])  # the period less the step's cost


def test_the_real_time_factor_scales_the_deadlines():
    node, loop, _ = run(0.25, 1e-3, 50, lambda k: 1e-4)  # a quarter of real time: 4 ms per 1 ms step
    s = node.start_at_step
    assert s[-1] - s[1] == pytest.approx((len(s) - 2) * 4e-3, abs=1e-9)
    assert loop.overruns == 0


def test_a_slow_step_is_counted_late_and_the_loop_catches_up_without_sleeping():
    """Step 10 costs 5 ms (4 ms past its deadline): overruns counted, no sleep until the schedule is met
    again, and the run is back on its original schedule (no slip: 4 ms < SLIP_LAG)."""
    node, loop, _ = run(1.0, 1e-3, 40, lambda k: 5e-3 if k == 10 else 2e-4)
    assert loop.overruns >= 1 and loop.slips == 0 and loop.max_lag == pytest.approx(4e-3, abs=1e-9)
    s = node.start_at_step
    assert s[-1] - s[1] == pytest.approx((len(s) - 2) * 1e-3, abs=1e-9)


def test_a_stall_beyond_slip_lag_re_anchors_instead_of_bursting():
    """A 0.5 s stall (> SLIP_LAG): one slip, and the steps after it are paced from the new anchor, one
    period apart, not run back to back to make up the lost half second."""
    node, loop, _ = run(1.0, 1e-3, 40, lambda k: 0.5 if k == 10 else 2e-4)
    assert loop.slips == 1
    after = node.start_at_step[12:]
    gaps = [b - a for a, b in zip(after, after[1:])]
    assert min(gaps) == pytest.approx(1e-3, abs=1e-9) and max(gaps) == pytest.approx(1e-3, abs=1e-9)
