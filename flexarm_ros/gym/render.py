"""The bent arm drawn with matplotlib: an RGB frame (rgb_array) or a window (human)."""
from __future__ import annotations

import numpy as np


class ArmRenderer:
    """Draws model.centerline(Q) (the deformed links, world frame, m), the goal point and the time."""

    def __init__(self, model, human: bool = False, size_px: int = 400):
        import matplotlib

        if not human:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        self.plt, self.model, self.human = plt, model, human
        reach = float(np.sum(model.link_lengths)) * 1.1
        self.fig, self.ax = plt.subplots(figsize=(size_px / 100, size_px / 100), dpi=100)
        self.ax.set_xlim(-reach, reach)
        self.ax.set_ylim(-reach, reach)
        self.ax.set_aspect("equal")
        self.ax.grid(True, lw=0.3)
        (self.line,) = self.ax.plot([], [], "-", color="tab:blue", lw=3)
        (self.joints,) = self.ax.plot([], [], "o", color="k", ms=5)
        (self.goal,) = self.ax.plot([], [], "x", color="tab:red", ms=10, mew=2)
        self.text = self.ax.text(0.02, 0.95, "", transform=self.ax.transAxes, va="top")
        if human:
            plt.ion()
            self.fig.show()

    def draw(self, Q: np.ndarray, goal: np.ndarray, t: float):
        per = 11
        pts = self.model.centerline(Q, per)
        self.line.set_data(pts[:, 0], pts[:, 1])
        roots = np.vstack([[0.0, 0.0], pts[per - 1:-1:per]])  # the joints: the base, then every link's tip but the last
        self.joints.set_data(roots[:, 0], roots[:, 1])
        self.goal.set_data([goal[0]], [goal[1]])
        self.text.set_text(f"t = {t:.2f} s")
        self.fig.canvas.draw()
        if self.human:
            self.fig.canvas.flush_events()
            self.plt.pause(0.001)
            return None
        return np.asarray(self.fig.canvas.buffer_rgba())[:, :, :3].copy()

    def close(self):
        self.plt.close(self.fig)
