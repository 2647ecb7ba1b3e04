"""Which machine, day and code a figure came from (machines of the same kind differ by up to 5x run to run),
and a load to put on it. Every bench prints :func:`machine` first, so a results file holding its output
says when, on which commit and on how fast a machine it was measured (test/test_claims.py checks that)."""
import datetime
import multiprocessing
import os
import subprocess
import time
from pathlib import Path


def commit() -> str:
    """The checkout's commit (12 hex digits), "+modified" when the tracked files differ from it; "unknown"
    outside a git checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "diff", "--quiet", "HEAD", "--", "flexarm_ros", "bench",
                                "config"]).returncode
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+modified" if dirty else "")


def machine() -> str:
    """One line: the date (UTC), the commit, and this machine's speed (the time of a 10⁷-iteration `s += i`
    loop) and cores."""
    t0 = time.perf_counter()
    s = 0
    for i in range(10_000_000):
        s += i
    loop = time.perf_counter() - t0
    day = datetime.datetime.now(datetime.timezone.utc).date().isoformat()
    return (f"measured {day}, commit {commit()}; this machine: a 10^7-iteration `s += i` loop takes {loop:.2f} s, "
            f"{os.cpu_count()} cores")


def burn(stop) -> None:
    """Keep one core busy with Python arithmetic until the event `stop` is set (a neighbour's load)."""
    x = 0.0
    while not stop.is_set():
        for k in range(100000):
            x += k * 1e-9


def start_load(n: int):
    """n processes that each keep a core busy; returns the event that stops them (set it, then they end)."""
    stop = multiprocessing.Event()
    for _ in range(n):
        multiprocessing.Process(target=burn, args=(stop,), daemon=True).start()
    return stop
