"""Side by side with the engine users would pick instead: flexarm_ros and MuJoCo on the spin-up beam.

    pip install -r bench/requirements-bench.txt     # mujoco, bench only (never a runtime dependency)
    python bench/bench_peers.py [--quick]

The classic one-link spin-up beam (Kane, Ryan & Banerjee 1987): L = 10 m, EI = 14 000 N m²,
ρA = 1.2 kg/m (E = 70 GPa, A = 4e-4 m², I = 2e-7 m⁴, ρ = 3000 kg/m³), hub driven as prescribed
motion θ(t) = spin-up to ω_s = 6 rad/s over T_s = 15 s, 15 s run. Both engines run in this process
against the same reference: flexarm_ros's adaptive Radau run (rtol 1e-10) with eigen+static, 8
modes, checked converged against 6 modes. Error = max over the run of |v_tip − v_ref| / max |v_ref|
(tip transverse deflection in the rotating hub frame, sampled at every step of the run), in %.

MuJoCo model: a hinge chain of N rigid segments (mass ρA·l, rod inertia ρA·l³/12 about the
centre) with joint stiffness EI/l, the root joint 2EI/l (the usual lumped-beam rule); the hub is a
hinge with a large armature J_a driven by u = J_a (θ_d(t + h) − θ − h θ̇)/h², so that the step lands on
the prescribed angle (to ~1e-7, the beam's share of the hub inertia), at one mj_step per step. Integrator `discrete`
(MuJoCo 4; `implicitfast` with this hub drive did not track the hub here, so it is left out).

flexarm_ros runs the manoeuvre through GeneralizedAlpha.run (the loop over steps in the compiled
kernel, the manoeuvre tabulated first), MuJoCo one mj_step per step from a table of hub angles made
before its clock starts; each configuration is timed REPEATS times or more (0.5 s of runs at least), the fastest kept.

Printed: every configuration with its error and real-time factor (simulated s per wall s, stepping
loop only, one core), flexarm_ros's compiled loop against a Python call per step, then the ratio of flexarm_ros's
best real-time factor to MuJoCo's at equal or lower error, paired: each MuJoCo configuration and flexarm_ros's
likeliest best at its error timed again in turn (ROUNDS), since the machine's speed drifts within minutes.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flexarm_ros.core.chain import ChainModel  # noqa: E402
from flexarm_ros.core.config import ChainParams, LinkParams  # noqa: E402
from flexarm_ros.core.integrators import GeneralizedAlpha, reference_prescribed  # noqa: E402
from flexarm_ros.core.trajectories import spin_up, spinup_maneuver  # noqa: E402

L, EI, RHOA = 10.0, 14000.0, 1.2
TS, OMEGA, T_END = 15.0, 6.0, 15.0
GRID = 0.001  # s: every step size below is a multiple of it, so each run is compared at its own steps
#: s: the steps both engines are run at, the same for each. The largest, 0.1 s, is 16 steps a period of the beam's
#: first bending mode (0.60 Hz with the hub held); past it neither engine resolves the beam's motion, and the
#: error, sampled at the steps only, stops saying how well it is followed. (MuJoCo once ran to 20 ms only, while
#: flexarm_ros ran to 100 ms: MuJoCo is stable at 50 and 100 ms too, and is fast there at errors above 1.5 %.)
DTS, DTS_QUICK = (0.001, 0.005, 0.01, 0.02, 0.05, 0.1), (0.01, 0.05)


def beam(modes: int, basis: str = "eigen+static") -> ChainParams:
    return ChainParams(links=(LinkParams(length=L, density=3000.0, area=4e-4, inertia=2e-7, youngs_modulus=7e10,
                                         modes=modes, basis=basis),))


def reference(modes: int) -> np.ndarray:
    m = ChainModel(beam(modes))
    t = np.arange(0.0, T_END + 1e-9, GRID)
    _, Q, _, _ = reference_prescribed(m, t, spinup_maneuver(1, TS, OMEGA), rtol=1e-10, atol=1e-12)
    return Q @ m.tip_deflection_rows[0]


#: each configuration is timed at least REPEATS times and on until MIN_SECONDS have passed (at most MAX_REPEATS
#: times), the fastest kept: the machines are shared and noisy, and a run of a few ms fits inside one burst of a
#: neighbour's load, so a fixed few repeats can all land in one (runs before the budget: ratios 2.5–3.1 a day)
REPEATS, MIN_SECONDS, MAX_REPEATS = 3, 0.5, 200
#: the paired ratios: rounds of timing in turn, and which of flexarm_ros's configurations take part (those within
#: this factor of the best real-time factor at the error, so that the first pass's noise cannot pick the wrong one)
ROUNDS, CANDIDATES = 3, 1.5


def repeats():
    """The repetitions of one configuration's timed run (see REPEATS)."""
    t0 = time.perf_counter()
    for k in range(MAX_REPEATS):
        if k >= REPEATS and time.perf_counter() - t0 >= MIN_SECONDS:
            return
        yield k


def flexarm(dt: float, modes: int, loop: str = "compiled"):
    """Tip deflection (n + 1,) and real-time factor; loop "compiled" (GeneralizedAlpha.run: the loop over
    steps in kernel.run, the manoeuvre tabulated) or "python" (one GeneralizedAlpha.step call per step)."""
    m = ChainModel(beam(modes))
    motion = spinup_maneuver(1, TS, OMEGA)
    n = int(round(T_END / dt))
    row = m.tip_deflection_rows[0]
    best = float("inf")
    for _ in repeats():
        ga = GeneralizedAlpha(m, dt)
        st = ga.initial_state(np.zeros(m.n_dof), motion=motion)
        v = np.empty(n + 1)
        v[0] = 0.0
        w0 = time.perf_counter()
        if loop == "compiled":
            _, Q, _, _, _ = ga.run(st, n, motion=motion)
            v[1:] = Q @ row
        else:
            for k in range(n):
                ga.step(st, motion=motion)
                v[k + 1] = row @ st.Q
        best = min(best, time.perf_counter() - w0)
    return v, T_END / best


def mujoco_xml(N: int, dt: float, integrator: str) -> str:
    l = L / N
    m = RHOA * l
    J = m * l * l / 12.0
    body = ""
    for k in reversed(range(N)):
        stiff = (2.0 if k == 0 else 1.0) * EI / l
        site = f'<site name="tip" pos="{l} 0 0"/>' if k == N - 1 else ""
        body = (f'<body name="s{k}" pos="{0.0 if k == 0 else l} 0 0">'
                f'<joint name="j{k}" type="hinge" axis="0 0 1" stiffness="{stiff}"/>'
                f'<inertial pos="{l / 2} 0 0" mass="{m}" diaginertia="{1e-9 * J} {J} {J}"/>'
                f'{body}{site}</body>')
    return (f'<mujoco><option timestep="{dt}" integrator="{integrator}" gravity="0 0 0"/>'
            f'<worldbody><body name="hub"><joint name="hub" type="hinge" axis="0 0 1" armature="1e7"/>'
            f'<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>{body}</body></worldbody></mujoco>')


def mujoco_run(N: int, dt: float, integrator: str):
    import mujoco

    model = mujoco.MjModel.from_xml_string(mujoco_xml(N, dt, integrator))
    Ja = 1e7 + 1.0
    n = int(round(T_END / dt))
    tip = model.site("tip").id
    # the hub angle at every step's end, tabulated before the clock starts, as flexarm_ros's run does
    th_next = spin_up((np.arange(n) + 1) * dt, TS, OMEGA)[0].tolist()
    best = float("inf")
    for _ in repeats():
        data = mujoco.MjData(model)
        v = np.empty(n + 1)
        w0 = time.perf_counter()
        for k in range(n):
            # deadbeat: the semi-implicit step q' = q + h(q̇ + h a) lands on θ(t + h) exactly
            a = data.qpos[0]
            data.qfrc_applied[0] = Ja * (th_next[k] - a - dt * data.qvel[0]) / (dt * dt)
            mujoco.mj_step(model, data)
            # mj_step's kinematics are those of the state it started from (time k·dt)
            x, y = data.site_xpos[tip][:2]
            v[k] = -np.sin(a) * x + np.cos(a) * y
        best = min(best, time.perf_counter() - w0)
    mujoco.mj_kinematics(model, data)
    x, y = data.site_xpos[tip][:2]
    v[n] = -np.sin(data.qpos[0]) * x + np.cos(data.qpos[0]) * y
    return v, T_END / best


def error(v: np.ndarray, dt: float, ref: np.ndarray) -> float:
    step = int(round(dt / GRID))
    r = ref[::step][: v.size]
    return 100.0 * np.abs(v[: r.size] - r).max() / np.abs(ref).max()


def main() -> None:
    # MuJoCo writes its warnings ("simulation is unstable" at the large steps tried here) to
    # MUJOCO_LOG.TXT in the working directory: keep them out of the checkout
    import os
    import tempfile

    os.chdir(tempfile.mkdtemp(prefix="bench_peers_"))
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer configurations")
    a = p.parse_args()
    w0 = time.perf_counter()
    ref = reference(8)
    ref6 = reference(6)
    conv = 100 * np.abs(ref - ref6).max() / np.abs(ref).max()
    from machine import machine

    print(machine())
    print(f"spin-up beam L = {L:g} m, EI = {EI:g} N m², ρA = {RHOA:g} kg/m, ω_s = {OMEGA:g} rad/s, T_s = {TS:g} s, "
          f"{T_END:g} s; reference: Radau, eigen+static, 8 modes (6 modes differ by {conv:.4f} % of peak; "
          f"{time.perf_counter() - w0:.0f} s), peak tip deflection {np.abs(ref).max():.4f} m")
    print("| engine | model | dt [ms] | time-series error [% of peak] | real-time factor |")
    print("|---|---|---|---|---|")
    rows = []
    dts = DTS if not a.quick else DTS_QUICK
    # each row: (engine, model, dt, error, real-time factor, a call that times it again, for the paired ratios)
    python_loop = []
    for modes in (1, 2, 3):
        for dt in dts:
            v, rtf = flexarm(dt, modes)
            rows.append(("flexarm_ros", f"eigen+static, {modes} modes", dt, error(v, dt, ref), rtf,
                         lambda dt=dt, modes=modes: flexarm(dt, modes)[1]))
            python_loop.append((modes, dt, rtf, flexarm(dt, modes, loop="python")[1]))
    Ns = (10, 20, 40) if not a.quick else (20,)
    for integ in ("discrete",):
        for N in Ns:
            for dt in dts:
                try:
                    v, rtf = mujoco_run(N, dt, integ)
                except Exception as exc:  # noqa: BLE001 - a configuration MuJoCo refuses
                    print(f"| MuJoCo | {integ}, N = {N} | {1000 * dt:g} | failed: {exc} | – |")
                    continue
                err = error(v, dt, ref) if np.all(np.isfinite(v)) else float("inf")
                rows.append(("MuJoCo " + __import__("mujoco").__version__, f"{integ}, N = {N}", dt, err, rtf,
                             lambda N=N, dt=dt, integ=integ: mujoco_run(N, dt, integ)[1]))
    for eng, model, dt, err, rtf, _ in rows:
        print(f"| {eng} | {model} | {1000 * dt:g} | {err:.3f} | {rtf:.0f} |", flush=True)
    print("\n| flexarm_ros model | dt [ms] | RTF, compiled loop | RTF, a Python call per step | ratio |")
    print("|---|---|---|---|---|")
    for modes, dt, rtf_c, rtf_p in python_loop:
        print(f"| eigen+static, {modes} modes | {1000 * dt:g} | {rtf_c:.0f} | {rtf_p:.0f} | {rtf_c / rtf_p:.1f} |")
    ours = [r for r in rows if r[0] == "flexarm_ros"]
    theirs = [r for r in rows if r[0] != "flexarm_ros"]
    print(f"\nthe ratios, paired: each MuJoCo configuration against flexarm_ros's configurations at equal or lower "
          f"error whose RTF above is within {CANDIDATES:g}x of the best of them, timed again in turn, {ROUNDS} rounds, "
          f"the best of each kept (a machine's speed drifts by more than these ratios within minutes: figures "
          f"from different minutes do not compare)")
    print("| MuJoCo configuration | its error [%] | its RTF | best flexarm_ros at ≤ that error | its error [%] "
          "| its RTF | ratio |")
    print("|---|---|---|---|---|---|---|")
    ratios = []
    for eng, model, dt, err, _, again in sorted(theirs, key=lambda r: -r[4]):
        ok = [r for r in ours if r[3] <= err]
        if not ok:
            print(f"| {model}, dt {1000 * dt:g} ms | {err:.3f} | – | none | – | – | – |")
            continue
        top = max(r[4] for r in ok)
        cands = [r for r in ok if r[4] * CANDIDATES >= top]
        mj, fx = 0.0, [0.0] * len(cands)
        for _ in range(ROUNDS):
            mj = max(mj, again())
            for i, c in enumerate(cands):
                fx[i] = max(fx[i], c[5]())
        i = int(np.argmax(fx))
        best = cands[i]
        ratios.append((fx[i] / mj, model, dt, err))
        print(f"| {model}, dt {1000 * dt:g} ms | {err:.3f} | {mj:.0f} | {best[1]}, dt {1000 * best[2]:g} ms "
              f"| {best[3]:.3f} | {fx[i]:.0f} | {fx[i] / mj:.1f} |", flush=True)
    if ratios:
        worst = min(ratios)
        within = [r for r in ratios if r[3] <= 1.0]
        print(f"\nratio of flexarm_ros's best real-time factor to MuJoCo's at equal or lower error, paired: at least "
              f"{worst[0]:.1f} over every MuJoCo configuration (the worst: {worst[1]}, dt {1000 * worst[2]:g} ms, "
              f"{worst[3]:.3f} %)" + (f"; at least {min(within)[0]:.1f} over those within 1 % of peak, median "
                                      f"{np.median([r[0] for r in within]):.1f}" if within else ""))


if __name__ == "__main__":
    main()
