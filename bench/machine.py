"""Which machine a figure came from (machines of the same kind differ by up to 5x run to run), and a load
to put on it."""
import multiprocessing
import os
import time


def machine() -> str:
    """One line naming this machine's speed: the time of a 10⁷-iteration `s += i` loop, and its cores."""
    t0 = time.perf_counter()
    s = 0
    for i in range(10_000_000):
        s += i
    return f"this machine: a 10^7-iteration `s += i` loop takes {time.perf_counter() - t0:.2f} s, {os.cpu_count()} cores"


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
