"""Which machine a figure came from: machines of the same kind differ by up to 5x run to run."""
import os
import time


def machine() -> str:
    """One line naming this machine's speed: the time of a 10⁷-iteration `s += i` loop, and its cores."""
    t0 = time.perf_counter()
    s = 0
    for i in range(10_000_000):
        s += i
    return f"this machine: a 10^7-iteration `s += i` loop takes {time.perf_counter() - t0:.2f} s, {os.cpu_count()} cores"
