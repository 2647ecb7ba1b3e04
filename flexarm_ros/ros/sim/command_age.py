"""How old a command is when the simulator applies it: the sensor-to-actuation delay a controller in
another process adds, measured by the sim in real time (pure; the node calls it under its lock).

A torque command carries no stamp (std_msgs/Float64MultiArray, as forward_command_controller takes), so
its age is taken from the state it can answer: the wall time from the publication of the newest
/joint_states sample before the command arrived to the start of the step that applies it. For a
controller that answers the newest state (pd_controller does) that is its whole loop delay; one that
answers an older sample is older still by the samples in between (this is then a lower bound).
Reported over the last WINDOW commands in /diagnostics: command_age_ms_p50 / _p99 / _max.
"""
from __future__ import annotations

import time
from collections import deque

import numpy as np

WINDOW = 1000


class CommandAge:
    def __init__(self, clock=time.monotonic, window: int = WINDOW):
        self.clock = clock
        self.ages: deque = deque(maxlen=window)  #: s
        self.t_published: float | None = None  #: wall time of the newest /joint_states publication
        self.pending: float | None = None  #: that time, for the command that arrived since the last step
        self.applied_count = 0

    def published(self) -> None:
        """A /joint_states sample went out."""
        self.t_published = self.clock()

    def arrived(self) -> None:
        """A command arrived (it answers the newest sample published before it)."""
        if self.t_published is not None:
            self.pending = self.t_published

    def applying(self) -> None:
        """A step starts: the command that arrived since the last one takes effect now."""
        if self.pending is not None:
            self.ages.append(self.clock() - self.pending)
            self.pending = None
            self.applied_count += 1

    def percentiles_ms(self) -> tuple[float, float, float]:
        """(p50, p99, max) of the window, ms; NaN before the first command."""
        if not self.ages:
            return float("nan"), float("nan"), float("nan")
        a = 1e3 * np.asarray(self.ages)
        return float(np.percentile(a, 50)), float(np.percentile(a, 99)), float(a.max())
