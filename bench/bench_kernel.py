"""Step-kernel benchmark: what the compiled kernel (numba) buys over the numpy reference.

    python bench/bench_kernel.py [--steps 4000]

One fixed generalised-α step of the two-link thin arm (dt = 1 ms, torque-driven, the way the node
steps it: Simulator.update, outputs included) for {EB, Timoshenko} × {stiffened, un-stiffened} and
both bases, compiled and numpy; µs per step (median of 5 repeats) and the ratio. Single core; the
machine is shared, so the timings are indicative. Also: the model evaluation M(Q), h(Q, Q̇) alone.

    python bench/bench_kernel.py --bound [--steps 4000]

Instead: the step against what its arithmetic needs, on the calibrated Quanser preset (14 coordinates)
under the rig's LQR as the replays run it, and on the table's thin arm under a held torque. Printed: µs per step (kernel.advance, best of 5), Newton
iterations per step (counted step by step), the flops per step counted from the model's sizes along the
kernel's loops (step_flops: an add or a multiply is one, sin/cos/sqrt/divide one each), the scalar rate
this machine gives the kernel's dominant loop (the stiffening term's matrix-vector products, compiled with
the kernel's options: no fast-math, so no reordering into vector lanes), and the ratio of the time taken
to flops / rate.

    python bench/bench_kernel.py --shapes [--steps 4000]

Instead: what compiling the sweep for the links' shape buys (kernel.SHAPE, its per-point loops unrolled):
kernel.advance on the --bound cases' states, against kernel.py compiled a second time in this process with
no shape matching (its generic body), interleaved over 7 rounds (best of each); µs per step, the ratio,
and whether the two end in the same state and outputs bit for bit.

    python bench/bench_kernel.py --against REV [--steps 4000]

The same, against kernel.py of the git revision REV (a change to the step, measured in one process).

    python bench/bench_kernel.py --arms [--steps 4000]

Instead: B arms of the calibrated Quanser preset in one call, in lanes (kernel._advance_arms: a structure of
arrays, the loops over the arms innermost) against kernel.advance arm by arm, B = 1 … 256, under random
torques held 10 steps a call (no arm faults): µs per arm-step, the ratio and whether they end alike bit for bit.

    python bench/bench_kernel.py --arms --against REV [--steps 4000]

The same arms in lanes, against the lanes of kernel.py of the git revision REV (a change to the batched step,
in one process): the median ratio of 7 interleaved rounds, its range, and that both end alike bit for bit.
"""
from __future__ import annotations

import argparse
import contextlib
import inspect
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flexarm_ros.core.chain import ChainModel  # noqa: E402
from flexarm_ros.core.config import ChainParams, LinkParams  # noqa: E402
from flexarm_ros.core.simulator import SimSettings, Simulator  # noqa: E402


def thin(theory, basis):
    modes = 3 if basis == "eigen" else 2
    return (LinkParams(length=8.0, area=3.84e-4, inertia=1.5e-7, theory=theory, basis=basis, modes=modes),
            LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9, theory=theory, basis=basis, modes=modes))


def per_step(sim, n) -> float:
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            sim.update()
        times.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(times)


def per_eval(model, n) -> float:
    Q = np.zeros(model.n_dof)
    Q[0] = 0.3
    Qd = np.full(model.n_dof, 1e-3)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            model.dynamics(Q, Qd)
        times.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(times)


def sweep_flops(ic, nd: int, assemble: bool, gravity: bool) -> int:
    """Flops of one kernel._sweep, counted along its loops from the packed model's sizes."""
    from flexarm_ros.core import kernel

    N, stiff = int(ic[kernel.I_N]), bool(ic[kernel.I_STIFF])
    n = 4 * nd * nd if assemble else 0  # h = K Q + C Q̇
    for i in range(N):
        P, ns, nv, ne, o = (int(x) for x in ic[kernel.I_LINKS + kernel.LINK_INTS * i:][:5])
        nl = ns + nv
        point = 4 * ns + 4 * nv + 1 + 11 + ((nv * (4 * nv + 6) + 3) if stiff else 0)
        if assemble:
            point += (4 if gravity else 0) + 19 + 6 * ns + 6 * nv + ((nv * (6 + 2 * ns) + nv * (nv + 1)) if stiff else 0)
            pairs = o * (o + 1) // 2
            n += 11 * o + 7 * pairs - o + 7 * o * nl + 6 * o + ns * ns + nv * nv + nl * (nl + 1) + nl
        n += (P if assemble else 1) * point + 4 * nd + 3 + 4 * nd + 2 * nl
        if i + 1 < N:
            n += 2 * ne + 2 + 6 * nd + 6
    return n


def step_flops(ic, nd: int, iterations: float, gravity: bool = False, steps_per_call: int = 1) -> float:
    """Flops of one torque-driven kernel.step with `iterations` Newton iterations, in a kernel.advance of
    `steps_per_call` steps (whose last step alone computes the outputs)."""
    from flexarm_ros.core import kernel

    N = int(ic[kernel.I_N])
    cholesky = sum(2 * j + 1 + (nd - j - 1) * (2 * j + 1) for j in range(nd)) + 2 * nd * nd + 2 * nd
    newton = sweep_flops(ic, nd, True, gravity) + nd * nd + nd * (2 * nd + 1) + cholesky + 5 * nd + 2
    ne = sum(int(ic[kernel.I_LINKS + kernel.LINK_INTS * i + 3]) for i in range(N))
    outputs = 8 * ne + N * 10 + 2 * nd + 4 * nd + 8
    return (19 * nd + iterations * newton + 2 * nd + 2 * N * nd + 2 * nd
            + (sweep_flops(ic, nd, False, gravity) + outputs) / steps_per_call)


#: the rig's LQR's set-point step on the calibrated Quanser arm, rad (test_one_arm_paths')
RIG_STEP = [0.25, 0.1]


def _rig_lqr(sim, record):
    """The rig's LQR (control.registry's quanser_lqr) reset at sim's state: (command(k) for
    runs.closed_loop.drive, handing each answer u and the state it answers to record(sim, u); simulator steps
    per answer)."""
    from flexarm_ros.control.protocol import gauge_per_moment
    from flexarm_ros.control.registry import factory
    from flexarm_ros.runs.closed_loop import measure

    ctl, scale = factory("quanser_lqr")(), gauge_per_moment(sim.model)
    ctl.reset(measure(sim, RIG_STEP, scale))

    def command(k):
        u = ctl(measure(sim, RIG_STEP, scale))
        record(sim, u)
        return u

    return command, round(ctl.period / sim.settings.dt)


def _closed_loop_states(steps: int):
    """(label, model, its stepper, drive law, [(Q, Q̇, Q̈, a, τ)] at each command, steps per command): the calibrated
    Quanser preset under the rig's LQR (a 0.25 / 0.1 rad step, test_one_arm_paths'), and the thin arm of the
    table under τ = [20, 1] N m held, each as the replays and the node step it."""
    from flexarm_ros.core.arm import build_arm, shipped_config
    from flexarm_ros.runs.closed_loop import drive

    arm = build_arm(shipped_config("quanser_2dof_serial_flexible_link.yaml"))
    sim = arm.simulator(command_timeout=0.0, sensors={})
    states = []
    command, n = _rig_lqr(sim, lambda s, u: states.append((s.state.Q.copy(), s.state.Qd.copy(), s.state.Qdd.copy(),
                                                            s.state.a.copy(), u)))
    fault = drive(sim, command, n, steps)
    assert not fault, fault
    yield ("calibrated Quanser 2-DOF, the rig's LQR", arm.model, sim.stepper, sim.stepper.drive_law(sim.actuators),
           states, n)
    m = ChainModel(ChainParams(links=thin("euler_bernoulli", "eigen"), stiffening=True))
    sim = Simulator(m, SimSettings(command_timeout=0.0))
    tau, states = np.array([20.0, 1.0]), []
    for _ in range(steps // 10):
        st = sim.state
        states.append((st.Q.copy(), st.Qd.copy(), st.Qdd.copy(), st.a.copy(), tau))
        sim.command_torque(tau)
        assert sim.hold(10)
    yield "thin arm (the table's first row), τ = [20, 1] N m", m, sim.stepper, sim.stepper.drive_law(None), states, 10


def bound(steps: int) -> None:
    """--bound: the step against its arithmetic (see the module's docstring)."""
    from numba import njit

    from flexarm_ros.core import kernel

    @njit(cache=False, fastmath=False, boundscheck=False, nogil=True)
    def matvecs(H, q, reps):  # the stiffening term's loop: two nv×nv products per quadrature point
        acc = 0.0
        nv = q.size
        for _ in range(reps):
            for k in range(H.shape[0]):
                for j in range(nv):
                    s1 = 0.0
                    s2 = 0.0
                    for l in range(nv):
                        s1 += H[k, j, l] * q[l]
                        s2 += H[k, j, l] * q[(l + 1) % nv]
                    acc += s1 * q[j] + s2
        return acc

    print(f"dt 1 ms, {steps} steps a case, kernel.advance (best of 5), stiffening on")
    print("| case | coordinates, quadrature points per link | µs per step | Newton iterations per step | flops per step | scalar rate of the "
          "dominant loop | arithmetic bound | step / bound |")
    print("|---|---|---|---|---|---|---|---|")
    for label, model, stepper, law, states, n in _closed_loop_states(steps):
        p, nd = stepper.packed, model.n_dof  # the stepper's packing: its dt, α parameters, limits
        out = np.empty(p.layout["size"])
        iterations = 0
        for Q, Qd, Qdd, a, u in states:  # the iterations of each step, one step a call
            Q, Qd, Qdd, a = Q.copy(), Qd.copy(), Qdd.copy(), a.copy()
            for _ in range(n):
                assert kernel.advance(p.f, p.i, Q, Qd, Qdd, a, u, 1, out, *law)[0] == kernel.OK
                iterations += int(out[-1])
        best = np.inf
        for _ in range(5):
            t0 = time.perf_counter()
            for Q, Qd, Qdd, a, u in states:
                kernel.advance(p.f, p.i, Q.copy(), Qd.copy(), Qdd.copy(), a.copy(), u, n, out, *law)
            # (the copies are ~1 % of a step: 4 arrays of 14 per n steps)
            best = min(best, time.perf_counter() - t0)
        us, per_it = best / (len(states) * n) * 1e6, iterations / (len(states) * n)
        nv = int(p.i[kernel.I_LINKS + 2])
        H, q = np.random.default_rng(0).normal(size=(26, nv, nv)), np.random.default_rng(1).normal(size=nv)
        matvecs(H, q, 1)
        t0 = time.perf_counter()
        matvecs(H, q, 20000)
        rate = 20000 * 26 * nv * (4 * nv + 3) / (time.perf_counter() - t0)
        flops = step_flops(p.i, nd, per_it, model.gravity != 0.0, n)
        print(f"| {label} | {nd}, {int(p.i[kernel.I_LINKS])} | {us:.1f} | {per_it:.2f} | {flops:,.0f} | {rate / 1e9:.2f} GFLOP/s | "
              f"{flops / rate * 1e6:.1f} µs | {us / (flops / rate * 1e6):.2f} |")
    tolerances(steps)


@contextlib.contextmanager
def _other_kernel(rev: str | None):
    """(names, {name: kernel module}): this kernel and a second one compiled in this process from kernel.py of
    the git revision rev, or (rev None) from this kernel.py with no shape of its own (the generic body)."""
    import importlib.util
    import subprocess
    import tempfile

    from flexarm_ros.core import kernel

    src = Path(kernel.__file__).read_text(encoding="utf-8")
    if rev is None:
        shipped = f"SHAPE = {kernel.SHAPE!r}"
        assert shipped in src, shipped
        names, other = ("shape-compiled", "generic"), src.replace(shipped, "SHAPE = (-1, -1)")
    else:
        names = ("this checkout", rev)
        other = subprocess.run(["git", "show", f"{rev}:flexarm_ros/core/kernel.py"], cwd=Path(kernel.__file__).parents[2],
                               check=True, capture_output=True, text=True).stdout
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "kernel_other.py"
        path.write_text(other, encoding="utf-8")
        spec = importlib.util.spec_from_file_location("kernel_other", path)
        second = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(second)
        yield names, dict(zip(names, (kernel, second)))


def against(steps: int, rev: str | None = None) -> None:
    """--shapes / --against REV: this kernel against another source of kernel.py (see the module's docstring)."""
    from flexarm_ros.core import kernel

    with _other_kernel(rev) as (names, kernels):
        print(f"kernel.advance, best of 7 interleaved rounds; ratio: {names[1]} / {names[0]}")
        print(f"| case | links' (n_s, n_v) | steps a call | {names[0]} µs per step | {names[1]} µs per step | ratio | "
              "the same last state and outputs |")
        print("|---|---|---|---|---|---|---|")
        for label, model, stepper, law, states, n in _closed_loop_states(steps):
            p = stepper.packed
            shape = (int(p.i[kernel.I_LINKS + 1]), int(p.i[kernel.I_LINKS + 2]))
            best, ends = {k: np.inf for k in kernels}, {}
            physical = kernel.output_layout(model.layout.n_joints)["fault_link"].start
            for _ in range(7):
                for name, K in kernels.items():
                    out = np.empty(p.layout["size"])
                    t0 = time.perf_counter()
                    for Q, Qd, Qdd, a, u in states:
                        Q = Q.copy()
                        K.advance(p.f, p.i, Q, Qd.copy(), Qdd.copy(), a.copy(), u, n, out, *law)
                    best[name] = min(best[name], time.perf_counter() - t0)
                    ends[name] = (Q, out[:physical].copy())
            us = [best[k] / (len(states) * n) * 1e6 for k in names]
            same = all(np.array_equal(x, y) for x, y in zip(*ends.values()))
            print(f"| {label} | {shape} | {n} | {us[0]:.1f} | {us[1]:.1f} | {us[1] / us[0]:.2f} | {same} |", flush=True)


def _held_arms(K, p, law, st, taus, n, lanes=True):
    """Seconds to hold each of taus (B, N) for n steps on B arms from st, in K's lanes or one by one, and the
    end (Q, Q̇, the physical outputs, the statuses)."""
    B = taus[0].shape[0]
    Q, Qd, Qdd, a = (np.tile(x, (B, 1)) for x in (st.Q, st.Qd, st.Qdd, st.a))
    out = np.zeros((B, p.layout["size"]))
    status, done, unc = (np.zeros(B, dtype=np.int64) for _ in range(3))
    fn = K._advance_arms
    rows = (0, B) if "lo" in inspect.signature(getattr(fn, "py_func", fn)).parameters else ()  # older kernels took a row range
    t0 = time.perf_counter()
    for tau in taus:
        if lanes:
            fn(p.f, p.i, Q, Qd, Qdd, a, tau, n, out, *law, status, done, unc, *rows)
        else:
            for b in range(B):
                status[b] = K.advance(p.f, p.i, Q[b], Qd[b], Qdd[b], a[b], tau[b], n, out[b], *law)[0]
    return time.perf_counter() - t0, (Q, Qd, out[:, :p.layout["fault_link"].start], status)


def arms(steps: int, rev: str | None = None) -> None:
    """--arms [--against REV]: the arms in lanes against one by one, or against REV's lanes (see the module's
    docstring)."""
    from flexarm_ros.core import kernel
    from flexarm_ros.core.arm import build_arm, shipped_config

    arm = build_arm(shipped_config("quanser_2dof_serial_flexible_link.yaml"))
    sim = arm.simulator()
    g, st = sim.stepper, sim.state
    p, law, n = g.packed, g.drive_law(sim.actuators), 10
    if rev is not None:
        with _other_kernel(rev) as (names, kernels):
            print(f"the calibrated Quanser 2-DOF arm, its drives, uniform random torques (±1, ±0.1 N m) held {n} steps "
                  f"a call, {steps} steps an arm, in lanes (_advance_arms), 7 interleaved rounds; one thread; ratio: "
                  f"{names[1]} / {names[0]}, the median of the rounds' (their range)")
            print(f"| arms | {names[0]} µs per arm-step | {names[1]} µs per arm-step | ratio | the same states and "
                  "outputs |")
            print("|---|---|---|---|---|")
            for B in (16, 64, 256):
                rng = np.random.default_rng(B)
                taus = [rng.uniform(-1, 1, size=(B, 2)) * [1.0, 0.1] for _ in range(max(1, steps // n))]
                for K in kernels.values():  # compiles the second kernel's lanes before the clock
                    _held_arms(K, p, law, st, taus[:1], n)
                rounds = []
                for _ in range(7):
                    (t0, e0), (t1, e1) = (_held_arms(kernels[k], p, law, st, taus, n) for k in names)
                    assert all(np.array_equal(x, y) for x, y in zip(e0, e1)), "the two kernels' lanes differ"
                    rounds.append((t1 / t0, t0, t1))
                rounds.sort()
                r, t0, t1 = rounds[3]
                us = 1e6 / (len(taus) * n * B)
                print(f"| {B} | {t0 * us:.2f} | {t1 * us:.2f} | {r:.2f} ({rounds[0][0]:.2f}–{rounds[-1][0]:.2f}) | True |",
                      flush=True)
        return
    print(f"the calibrated Quanser 2-DOF arm, its drives, uniform random torques (±1, ±0.1 N m) held {n} steps a call "
          f"(the gym env's period), {steps} steps an arm, best of 5 interleaved rounds; one thread")
    print("| arms | one by one (kernel.advance), µs per arm-step | in lanes (kernel._advance_arms), µs per arm-step "
          "| ratio | the same states and outputs |")
    print("|---|---|---|---|---|")
    for B in (1, 4, 16, 64, 256):
        rng = np.random.default_rng(B)
        taus = [rng.uniform(-1, 1, size=(B, 2)) * [1.0, 0.1] for _ in range(max(1, steps // n))]
        best, ends = {}, {}
        for _ in range(5):
            for name in ("one by one", "lanes"):
                sec, ends[name] = _held_arms(kernel, p, law, st, taus, n, name == "lanes")
                best[name] = min(best.get(name, np.inf), sec)
                assert not ends[name][3].any(), "a fault: the torques are too large for the arm"
        us = {k: v / (len(taus) * n * B) * 1e6 for k, v in best.items()}
        same = all(np.array_equal(x, y) for x, y in zip(ends["one by one"], ends["lanes"]))
        print(f"| {B} | {us['one by one']:.2f} | {us['lanes']:.2f} | {us['one by one'] / us['lanes']:.2f} | {same} |",
              flush=True)


def tolerances(steps: int) -> None:
    """A looser Newton tolerance (the step stops at it): the Quanser closed loop's time and how far its
    joint angles move from a 1e-12 run, at the shipped 1e-9 and looser."""
    from flexarm_ros.core.arm import build_arm, shipped_config
    from flexarm_ros.core.integrators import GeneralizedAlpha
    from flexarm_ros.runs.closed_loop import drive

    arm = build_arm(shipped_config("quanser_2dof_serial_flexible_link.yaml"))
    sims = {}
    for tol in (1e-12, 1e-9, 1e-8, 1e-7):
        sim = sims[tol] = arm.simulator(command_timeout=0.0, sensors={})
        s = sim.settings
        sim.stepper = GeneralizedAlpha(arm.model, s.dt, s.rho_inf, s.max_iterations, tol=tol,
                                       divergence_limit=s.divergence_limit)
    runs = {tol: (np.inf, None) for tol in sims}
    for _ in range(5):  # the tolerances in turn, five rounds: a shared machine's drift hits each alike
        for tol, sim in sims.items():
            sim.reset()
            theta = []
            command, n = _rig_lqr(sim, lambda s, u: theta.append(s.state.Q[:2].copy()))
            t0 = time.perf_counter()
            assert not drive(sim, command, n, steps)
            runs[tol] = (min(runs[tol][0], time.perf_counter() - t0), np.array(theta))
    ref = runs[1e-12][1]
    print(f"\nthe Newton tolerance (the step stops once its correction is below it), the same closed loop, {steps} "
          "steps (best of 5 interleaved rounds, the controller's Python included)")
    print("| tolerance | s | ratio to 1e-9 | max \\|θ − θ(1e-12)\\|, rad |")
    print("|---|---|---|---|")
    for tol, (sec, th) in runs.items():
        print(f"| {tol:g}{' (shipped)' if tol == 1e-9 else ''} | {sec:.3f} | {sec / runs[1e-9][0]:.2f} | "
              f"{np.abs(th - ref).max():.1e} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=4000)
    p.add_argument("--bound", action="store_true", help="instead: the step against what its arithmetic needs")
    p.add_argument("--shapes", action="store_true", help="instead: the shape-compiled sweep against the generic one")
    p.add_argument("--against", metavar="REV", help="instead: this kernel against kernel.py of a git revision")
    p.add_argument("--arms", action="store_true", help="instead: many arms in lanes against one by one")
    a = p.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from machine import machine

    print(machine())
    if a.bound:
        return bound(a.steps)
    if a.arms:
        return arms(a.steps, a.against)
    if a.shapes or a.against:
        return against(a.steps, a.against)
    print("thin two-link arm, dt = 1 ms, torque-driven, Simulator.update (step + outputs)")
    print("| theory | stiffening | basis, modes | dof | compiled µs/step | numpy µs/step | ratio "
          "| compiled µs/eval | numpy µs/eval |")
    print("|---|---|---|---|---|---|---|---|---|")
    for basis in ("eigen", "eigen+static"):
        for theory in ("euler_bernoulli", "timoshenko"):
            for stiff in (True, False):
                row = {}
                for compiled in (True, False):
                    m = ChainModel(ChainParams(links=thin(theory, basis), stiffening=stiff), compiled=compiled)
                    sim = Simulator(m, SimSettings(command_timeout=0.0))
                    sim.command_torque(np.array([20.0, 1.0]))
                    for _ in range(20):
                        sim.update()  # compile / warm up
                    n = a.steps if compiled else a.steps // 20
                    row[compiled] = (per_step(sim, n), per_eval(m, n), m.n_dof)
                c, r = row[True], row[False]
                print(f"| {theory} | {'on' if stiff else 'off'} | {basis}, {3 if basis == 'eigen' else 2} "
                      f"| {c[2]} | {c[0]:.1f} | {r[0]:.0f} | {r[0] / c[0]:.0f}× | {c[1]:.1f} | {r[1]:.0f} |",
                      flush=True)


if __name__ == "__main__":
    main()
