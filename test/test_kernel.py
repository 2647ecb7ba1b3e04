"""The compiled kernel (core/kernel.py) against the numpy reference (chain.py, integrators.py) on random states.

Every model variant the kernel can meet: both theories × stiffened or not × both bases, N = 1, 2, 3
links, payload, hubs, gravity, damping, joint friction; M and h to 1e-12 relative, one step of each
kind (torque, prescribed motion, servo, clamped servo, torque and servo with the joints' friction) and
every output to 1e-10 relative. The numbers differ only by the order of floating-point sums (~1e-16),
so these bounds leave a wide margin and still catch any wrong term (which shows at ≥ 1e-6).
"""
import dataclasses

import numpy as np
import pytest

from flexarm_ros.core import kernel
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, LinkParams
from flexarm_ros.core.integrators import GeneralizedAlpha, JointFriction, Servo, SimulationFault

from helpers import random_state


def test_the_compiled_kernel_is_available():
    """numba is a runtime dependency: without it (or with FLEXARM_KERNEL=0) these tests fail, never skip."""
    assert kernel.AVAILABLE, "the numba kernel is unavailable (numba missing, or FLEXARM_KERNEL=0 set)"


OUTPUT_FIELDS = ("theta", "theta_dot", "tip_u", "tip_v", "tip_slope", "root_axial", "root_moment", "root_shear",
                 "tip_position", "tip_angle", "tip_acceleration")


def chain(n_links, theory, stiff, basis, extras):
    lengths = (8.0, 6.0, 4.0)[:n_links]
    areas = (3.84e-4, 7.3e-5, 5e-5)
    inertias = (1.5e-7, 8.218e-9, 4e-9)
    kw = dict(theory=theory, basis=basis, modes=3 if basis == "eigen" else 2)
    if extras:
        kw.update(hub_mass=1.5, hub_inertia=0.05, tip_inertia=0.03, damping_ratio=0.02, joint_friction=0.3)
    links = tuple(LinkParams(length=lengths[i], area=areas[i], inertia=inertias[i], **kw) for i in range(n_links))
    return ChainParams(links=links, stiffening=stiff, gravity=9.81 if extras else 0.0,
                       payload_mass=2.0 if extras else 0.0, payload_inertia=0.1 if extras else 0.0)


CASES = [(n, th, st, b, ex) for n in (1, 2, 3) for th in ("euler_bernoulli", "timoshenko") for st in (True, False)
         for b in ("eigen", "eigen+static") for ex in (False, True) if not (n == 3 and ex is False and b == "eigen")]


def rel(a, b, scale=0.0):
    """max |a − b| over max(|b|, scale): joint angles and rates are compared on the scale of the whole state."""
    scale = max(np.abs(b).max(), scale, 1e-300)
    return np.abs(np.asarray(a) - np.asarray(b)).max() / scale


def copy_state(st):
    return dataclasses.replace(st, **{k: getattr(st, k).copy() for k in ("Q", "Qd", "Qdd", "a", "tau")})


def outputs_close(oc, orf, m, Q, Qd, Qdd):
    """Every output to 1e-10 relative to its conditioning scale: a joint angle or rate on that of the whole
    state; a quantity linear in a link's elastic coordinates e (tip deflection and slope, root strain
    gauges) on Σ|row|·|e|, since it is a sum of terms that may cancel (u(L) = s(L) − h(L) on |e|); the
    tip acceleration J·Q̈ + a_vp on (ΣL + 2)·|Q̈| (a bound of Σ|J|·|Q̈|: the stiff modes' Q̈ cancel in it)."""
    N = m.layout.n_joints
    E = [np.abs(Q[m.layout.link(i)]) for i in range(N)]

    def linear(rows):
        return max(float(np.abs(r) @ e) for r, e in zip(rows, E))

    lk = m.links
    scales = {"theta": np.abs(Q).max(), "theta_dot": np.abs(Qd).max(), "tip_u": max(e.max() for e in E),
              "tip_v": linear([m.tip_deflection_rows[i][m.layout.link(i)] for i in range(N)]),
              "tip_slope": linear([k.slope for k in lk]), "root_axial": linear([k.root_axial for k in lk]),
              "root_moment": linear([k.root_moment for k in lk]), "root_shear": linear([k.root_shear for k in lk]),
              "tip_acceleration": (m.link_lengths.sum() + 2.0) * np.abs(Qdd).max()}
    for f in OUTPUT_FIELDS:
        assert rel(getattr(oc, f), getattr(orf, f), scales.get(f, 0.0)) < 1e-10, f


@pytest.mark.parametrize("n,theory,stiff,basis,extras", CASES)
def test_kernel_equals_numpy_reference(n, theory, stiff, basis, extras):
    p = chain(n, theory, stiff, basis, extras)
    mc, mr = ChainModel(p, compiled=True), ChainModel(p, compiled=False)
    rng = np.random.default_rng(n * 7 + len(basis))
    N = n
    for _ in range(3):
        Q, Qd = random_state(mr, rng)
        Mc, hc = mc.dynamics(Q, Qd)
        Mr, hr = mr.dynamics(Q, Qd)
        assert rel(Mc, Mr) < 1e-12
        assert rel(hc, hr) < 1e-12
        Qdd = rng.normal(0, 1.0, mr.n_dof)
        outputs_close(mc.outputs(0.0, Q, Qd, Qdd), mr.outputs(0.0, Q, Qd, Qdd), mr, Q, Qd, Qdd)

        # one step of every kind, from the same consistent start; the stiff axial and shear modes start
        # quiet (as in any real run) so that the implicit solve does not amplify rounding into the test
        Q, Qd = random_state(mr, rng, scale=1e-4, bending_only=True)
        tau = rng.normal(0, 5.0, N)
        th_d = Q[:N] + rng.normal(0, 0.2, N)

        def motion(t):
            return Q[:N] + 0.1 * t, np.full(N, 0.1), np.zeros(N)

        kinds = [dict(tau=tau), dict(motion=motion),
                 dict(servo=Servo(th_d, np.zeros(N), tau, np.full(N, 300.0), np.full(N, 30.0))),
                 dict(servo=Servo(th_d, np.zeros(N), tau, np.full(N, 300.0), np.full(N, 30.0), limit=2.0))]
        # friction on every joint but the first, zones wide and narrow (rates start at ~0.1 rad/s)
        friction = JointFriction(np.where(np.arange(N) == 0, 0.0, 3.0), np.geomspace(1.0, 1e-4, N))
        kinds += [dict(tau=tau, friction=friction),
                  dict(servo=Servo(th_d, np.zeros(N), tau, np.full(N, 300.0), np.full(N, 30.0)), friction=friction)]
        for kind in kinds:
            gc, gr = GeneralizedAlpha(mc, 1e-3), GeneralizedAlpha(mr, 1e-3)  # the defaults the node uses
            # the same start for both (initial_state solves M Q̈ = τ − h, whose rounding the stiff
            # shear modes amplify to ~1e-10: that is the start's conditioning, not the step's)
            sr = (gr.initial_state(Q, Qd * 0.1, motion=motion) if "motion" in kind
                  else gr.initial_state(Q, Qd * 0.1, tau0=tau))
            sc, sp = copy_state(sr), copy_state(sr)
            sp.Q = sp.Q * (1 + 1e-15)
            gc.step(sc, **kind)
            gr.step(sr, **kind)
            gr.step(sp, **kind)
            for name in ("Q", "Qd", "Qdd", "a", "tau"):
                # 1e-10, or 10× the reference's own sensitivity to a 1e-15 change of Q where the
                # stiff shear modes of a 3-link Timoshenko chain make that larger
                bound = max(1e-10, 10 * rel(getattr(sp, name), getattr(sr, name)))
                assert rel(getattr(sc, name), getattr(sr, name)) < bound, (name, kind.keys())
            assert gc.last_iterations == gr.last_iterations
            o_c = mc.outputs_from_buffer(sc.t, sc.Q, sc.Qd, gc.last_outputs)
            # the outputs the compiled step returns are the reference's outputs at the state it reached
            # (the two states differ by the step's rounding, checked above)
            outputs_close(o_c, mr.outputs(sc.t, sc.Q, sc.Qd, sc.Qdd), mr, sc.Q, sc.Qd, sc.Qdd)


@pytest.mark.parametrize("compiled", [False, True])
def test_friction_that_stops_a_joint_within_a_step_brings_it_to_rest_in_the_zone(compiled, monkeypatch):
    """A hub at 0.05 rad/s under 5 N m of Coulomb friction, zone ±1e-5 rad/s: the friction would reverse it
    within one 1 ms step, so the step ends at rest in the zone (converged, in 2 iterations), having applied
    the friction the hub's equation of motion takes to stop it, short of the full level. The Newton update
    that would reverse the sliding joint is cut at rest: without that cut the simplified iteration cycles
    between the law's saturated sides (20 iterations unconverged, and the hub at 0.3 rad/s, faster than it
    started)."""
    p = ChainParams(links=(LinkParams(length=0.5, area=3e-5, inertia=2e-12, hub_inertia=0.01, modes=2),))
    m = ChainModel(p, compiled=compiled)
    friction = JointFriction(np.array([5.0]), np.array([1e-5]))

    def one_step(max_iterations=4):
        g = GeneralizedAlpha(m, 1e-3, max_iterations=max_iterations)
        Qd0 = np.zeros(m.n_dof)
        Qd0[0] = 0.05
        st = g.initial_state(np.zeros(m.n_dof), Qd0)
        g.step(st, tau=np.zeros(1), friction=friction)
        return st, g

    st, g = one_step()
    assert abs(st.Qd[0]) < 1e-5 and g.unconverged_steps == 0 and g.last_iterations == 2
    M, h = m.dynamics(st.Q, st.Qd)  # the friction applied is what the hub's equation of motion took
    assert -5.0 < st.tau[0] < 0.0 and st.tau[0] == pytest.approx((M @ st.Qdd + h)[0], rel=1e-6)
    if not compiled:
        monkeypatch.setattr(JointFriction, "crossing_scale", lambda self, v0, v1: 1.0)
        st, g = one_step(max_iterations=20)
        assert g.unconverged_steps == 1 and abs(st.Qd[0]) > 0.1


def test_kernel_fault_codes_match_reference():
    """Divergence and non-finite states raise the same SimulationFault, the state left as it was."""
    p = chain(2, "euler_bernoulli", True, "eigen", False)
    for compiled in (True, False):
        m = ChainModel(p, compiled=compiled)
        g = GeneralizedAlpha(m, 1e-3, divergence_limit=1e-6)
        st = g.initial_state(np.zeros(m.n_dof))
        Q0 = st.Q.copy()
        with pytest.raises(SimulationFault) as exc:
            g.step(st, tau=np.array([500.0, 50.0]))
        assert exc.value.kind == "divergence" and "link" in str(exc.value)
        np.testing.assert_array_equal(st.Q, Q0)
        g = GeneralizedAlpha(m, 1e-3)
        with pytest.raises(SimulationFault) as exc, np.errstate(invalid="ignore"):
            g.step(st, tau=np.array([np.inf, 0.0]))
        assert exc.value.kind in ("non-finite state", "divergence")
        np.testing.assert_array_equal(st.Q, Q0)


@pytest.mark.parametrize("every", [1, 3])
def test_the_compiled_run_loop_equals_step_by_step(every, monkeypatch):
    """GeneralizedAlpha.run (the loop over steps in kernel.run) against the same steps one call each: a
    prescribed manoeuvre over several chunks (CHUNK shrunk to 64 so the chunk seams are crossed) and a
    held torque, bit for bit in Q, Q̇, t and every kept output."""
    from flexarm_ros.core.trajectories import paper_maneuver

    monkeypatch.setattr(GeneralizedAlpha, "CHUNK", 64)
    m = ChainModel(chain(2, "timoshenko", True, "eigen+static", True))
    motion = paper_maneuver(2, Ts=2.0, omega_s=0.5)
    for drive in ({"motion": motion}, {"tau": np.array([0.4, -0.1])}):
        a = GeneralizedAlpha(m, 2e-3)
        sa = a.initial_state(np.zeros(m.n_dof), **({"motion": motion} if "motion" in drive else {}))
        sb = copy_state(sa)
        b = GeneralizedAlpha(m, 2e-3)
        t, Q, Qd, out, fault = b.run(sb, 200, every=every, **drive)
        assert fault is None and Q.shape == (200 // every, m.n_dof)
        for k in range(1, 201):
            a.step(sa, **drive)
            if k % every == 0:
                r = k // every - 1
                assert t[r] == sa.t
                np.testing.assert_array_equal(Q[r], sa.Q)
                np.testing.assert_array_equal(Qd[r], sa.Qd)
                np.testing.assert_array_equal(out[r], a.last_outputs)
        for name in ("Q", "Qd", "Qdd", "a", "tau"):
            np.testing.assert_array_equal(getattr(sb, name), getattr(sa, name), err_msg=name)
        assert sb.t == sa.t


def _mixed_chain():
    """Two links of different shapes (eigen+static, 2 modes; eigen, 3 modes): the sweep's generic body."""
    p = chain(2, "euler_bernoulli", True, "eigen+static", True)
    return dataclasses.replace(p, links=(p.links[0], dataclasses.replace(p.links[1], basis="eigen", modes=3)))


@pytest.mark.parametrize("params,shapes", [
    (lambda: chain(2, "euler_bernoulli", True, "eigen+static", True), [(2, 4), (2, 4)]),  # kernel.SHAPE
    (lambda: chain(2, "timoshenko", True, "eigen", True), [(3, 3), (3, 3)]),               # generic
    (_mixed_chain, [(2, 4), (3, 3)])])                                                     # generic: mixed
def test_the_sweep_compiled_for_a_shape_is_the_generic_sweep_bit_for_bit(params, shapes):
    """kernel._sweep takes a body compiled with the links' sizes known (kernel.SHAPE: its loops unrolled)
    where every link has that shape, the generic body otherwise: the same sums in the same order,
    so M, h and the tips agree to the bit, assembled or tip-only, on random states."""
    m = ChainModel(params())
    ic = m.packed.i
    assert [(int(ic[kernel.I_LINKS + kernel.LINK_INTS * i + 1]), int(ic[kernel.I_LINKS + kernel.LINK_INTS * i + 2]))
            for i in range(2)] == shapes
    rng = np.random.default_rng(3)
    nd, N = m.n_dof, m.layout.n_joints
    for _ in range(3):
        Q, Qd = random_state(m, rng)
        for assemble in (True, False):
            got = [np.zeros((nd, nd)), np.zeros(nd), np.zeros((N, 6 + 2 * nd))]
            generic = [np.zeros((nd, nd)), np.zeros(nd), np.zeros((N, 6 + 2 * nd))]
            kernel._sweep(m.packed.f, ic, Q, Qd, assemble, *got)
            kernel._sweep_links(m.packed.f, ic, Q, Qd, assemble, *generic, -1, -1)
            for a, b in zip(got, generic):
                np.testing.assert_array_equal(a, b, err_msg=f"{shapes} assemble={assemble}")
        # and the M, h of the model's own (numpy) statement to 1e-12, as for every variant above
        Mr, hr = ChainModel(params(), compiled=False).dynamics(Q, Qd)
        Mc, hc = m.dynamics(Q, Qd)
        assert rel(Mc, Mr) < 1e-12 and rel(hc, hr) < 1e-12


def test_the_engine_s_run_without_the_kernel_is_the_numpy_step_and_the_compiled_run():
    """GeneralizedAlpha.run on an uncompiled model (offline's path without numba): step by step bit for bit,
    its output rows the model's outputs in the kernel's layout (ChainModel.output_row); against the compiled
    run to 1e-10 (the two implementations of the step agree there, test above); a fault stops it as step()."""
    from flexarm_ros.core.trajectories import paper_maneuver

    p = chain(2, "timoshenko", True, "eigen+static", True)
    mn, mc = ChainModel(p, compiled=False), ChainModel(p, compiled=True)
    motion = paper_maneuver(2, Ts=2.0, omega_s=0.5)
    a, b, c = GeneralizedAlpha(mn, 2e-3), GeneralizedAlpha(mn, 2e-3), GeneralizedAlpha(mc, 2e-3)
    sa = a.initial_state(np.zeros(mn.n_dof), motion=motion)
    sb, sc = copy_state(sa), copy_state(sa)
    t, Q, Qd, out, fault = b.run(sb, 60, motion=motion, every=3)
    tc, Qc, _, outc, _ = c.run(sc, 60, motion=motion, every=3)
    assert fault is None and Q.shape == (20, mn.n_dof)
    for k in range(1, 61):
        a.step(sa, motion=motion)
        if k % 3 == 0:
            r = k // 3 - 1
            assert t[r] == sa.t
            np.testing.assert_array_equal(Q[r], sa.Q)
            o = mn.outputs(sa.t, sa.Q, sa.Qd, sa.Qdd)
            np.testing.assert_array_equal(out[r, kernel.output_layout(2)["tip_v"]], o.tip_v)
            np.testing.assert_array_equal(out[r, :2], sa.tau)
    np.testing.assert_array_equal(t, tc)
    np.testing.assert_allclose(Q, Qc, rtol=0, atol=1e-10)
    size = kernel.output_layout(2)["fault_link"].start  # the physical outputs (not the fault/iteration fields)
    np.testing.assert_allclose(out[:, :size], outc[:, :size], rtol=1e-8, atol=1e-10)
    d = GeneralizedAlpha(mn, 1e-3, divergence_limit=0.01)
    sd = d.initial_state(np.zeros(mn.n_dof))
    t, Q, _, _, fault = d.run(sd, 5000, tau=np.array([200.0, 20.0]))
    assert fault is not None and fault.kind == "divergence" and 0 < len(t) < 5000 and sd.t == t[-1]


def test_the_compiled_run_loop_stops_at_a_fault_with_the_last_valid_state():
    """A divergence mid-run: run returns the steps taken, the state of the last valid one, its outputs (which
    the loop's own step skipped: every=3 keeps every third) and the fault step() raises (same kind, same
    instant, same text)."""
    m = ChainModel(chain(2, "euler_bernoulli", True, "eigen", False))
    tau = np.array([200.0, 20.0])
    a = GeneralizedAlpha(m, 1e-3, divergence_limit=0.01)
    sa = a.initial_state(np.zeros(m.n_dof))
    sb = copy_state(sa)
    with pytest.raises(SimulationFault) as exc:
        for _ in range(5000):
            a.step(sa, tau=tau)
    b = GeneralizedAlpha(m, 1e-3, divergence_limit=0.01)
    t, Q, Qd, out, fault = b.run(sb, 5000, tau=tau, every=3)
    assert fault is not None and 0 < len(t) < 5000 // 3
    assert (fault.kind, fault.t, str(fault)) == (exc.value.kind, exc.value.t, str(exc.value))
    np.testing.assert_array_equal(sb.Q, sa.Q)
    assert round(sb.t / 1e-3) % 3 != 0 and sb.t == sa.t  # the last valid step is not one the loop kept
    physical = kernel.output_layout(2)["fault_link"].start
    np.testing.assert_array_equal(b.last_outputs[:physical], a.last_outputs[:physical])


def test_compiled_false_is_the_numpy_path_and_compiled_outputs_carry_their_time():
    """ChainModel(compiled=False) never takes the kernel (what every kernel-against-reference test relies
    on); the compiled stepper's outputs are those of the reference at the step's time t."""
    p = chain(2, "euler_bernoulli", True, "eigen", True)
    assert ChainModel(p, compiled=False).compiled is False and ChainModel(p, compiled=True).compiled is True
    m = ChainModel(p, compiled=True)
    g = GeneralizedAlpha(m, 1e-3)
    st = g.initial_state(np.zeros(m.n_dof), t0=0.5)
    g.step(st, tau=np.array([0.2, -0.1]))
    out = m.outputs_from_buffer(st.t, st.Q, st.Qd, g.last_outputs)
    assert out.t == st.t == 0.5 + 1e-3
    outputs_close(out, ChainModel(p, compiled=False).outputs(st.t, st.Q, st.Qd, st.Qdd), m, st.Q, st.Qd, st.Qdd)


@pytest.mark.parametrize("compiled", [False, True])
def test_hold_is_n_steps_with_the_friction_and_stops_at_a_fault_like_them(compiled):
    """GeneralizedAlpha.hold (kernel.advance: one call) against n calls of step with Actuators'
    drive_torque and friction_over_step — a Coulomb joint and a breakaway one, under gravity, joint 1
    through a current-mode drive whose supply caps it — bit for bit; a divergence stops both at the same
    last valid state with the same fault."""
    from flexarm_ros.core.actuators import ActuatorParams, Actuators

    m = ChainModel(chain(2, "euler_bernoulli", True, "eigen+static", True), compiled=compiled)
    drives = Actuators(ActuatorParams.make(2, coulomb_friction=(0.3, 0.2), static_friction=(0.0, 0.5),
                                           stribeck_velocity=(0.1, 0.05), coulomb_velocity=(1e-3, 1e-5),
                                           torque_constant=(0.1, 0.0), back_emf_constant=(0.1, 0.0),
                                           gear_ratio=(20.0, 1.0), resistance=(1.0, 1.0), voltage_limit=(2.0, 0.0)),
                       1e-3)
    for tau, limit, n in ((np.array([2.0, 0.4]), 0.5, 300), (np.array([400.0, 40.0]), 0.01, 5000)):
        a, b = GeneralizedAlpha(m, 1e-3, divergence_limit=limit), GeneralizedAlpha(m, 1e-3, divergence_limit=limit)
        sa = a.initial_state(np.zeros(m.n_dof))
        sb = copy_state(sa)
        fault_a = fault_b = None
        try:
            for _ in range(n):
                a.step(sa, tau=drives.drive_torque(sa.Qd[:2], tau), friction=drives.friction_over_step(sa.Qd[:2]))
        except SimulationFault as exc:
            fault_a = exc
        try:
            b.hold(sb, tau, n, drives)
        except SimulationFault as exc:
            fault_b = exc
        for name in ("Q", "Qd", "Qdd", "a", "tau"):
            np.testing.assert_array_equal(getattr(sb, name), getattr(sa, name), err_msg=name)
        assert sb.t == sa.t and a.unconverged_steps == b.unconverged_steps
        if compiled:  # the last valid step's outputs (advance skips every step's but the last's, and a fault's)
            physical = kernel.output_layout(2)["fault_link"].start
            np.testing.assert_array_equal(b.last_outputs[:physical], a.last_outputs[:physical])
        if limit < 0.5:  # the second drive diverges
            assert fault_a is not None and (fault_b.kind, fault_b.t, str(fault_b)) == (fault_a.kind, fault_a.t,
                                                                                      str(fault_a))
            assert 0 < sa.t < n * 1e-3
        else:
            assert fault_a is None and fault_b is None
            assert np.all(sa.tau != tau)  # the friction acted on both joints (st.tau includes it)


def test_arms_in_lanes_are_advance_arm_by_arm_bit_for_bit():
    """kernel.advance_many from LANES_FROM arms on steps them in lanes (a structure of arrays): each arm's state,
    outputs, iterations, status, steps done and unconverged count equal kernel.advance run on it alone, bit for
    bit — through a current-mode drive at its supply's ceiling, Coulomb and breakaway friction, under gravity,
    with two arms diverging mid-call while the others go on — and so do the threaded calls, whatever the
    number of blocks."""
    from flexarm_ros.core.actuators import ActuatorParams, Actuators

    m = ChainModel(chain(2, "euler_bernoulli", True, "eigen+static", True))
    drives = Actuators(ActuatorParams.make(2, coulomb_friction=(0.3, 0.2), static_friction=(0.0, 0.5),
                                           stribeck_velocity=(0.1, 0.05), coulomb_velocity=(1e-3, 1e-5),
                                           torque_constant=(0.1, 0.0), back_emf_constant=(0.1, 0.0),
                                           gear_ratio=(20.0, 1.0), resistance=(1.0, 1.0), voltage_limit=(2.0, 0.0)),
                       1e-3)
    g = GeneralizedAlpha(m, 1e-3, divergence_limit=0.05)
    law, p = g.drive_law(drives), g.packed
    B = kernel.LANES_FROM + 3
    st = g.initial_state(np.zeros(m.n_dof))
    rng = np.random.default_rng(5)
    taus = [rng.uniform(-3.0, 3.0, size=(B, 2)) * [1.0, 0.2] for _ in range(12)]
    for tau in taus:
        tau[4], tau[9] = [400.0, 40.0], [-300.0, 30.0]  # these two diverge
    kept = np.r_[np.arange(p.layout["fault_link"].start), p.layout["size"] - 1]

    def run(call):
        arrays = [np.tile(x, (B, 1)) for x in (st.Q, st.Qd, st.Qdd, st.a)]
        out = np.zeros((B, p.layout["size"]))
        counts = [np.zeros(B, dtype=np.int64) for _ in range(3)]
        history = []
        for tau in taus:
            call(*arrays, tau, out, *counts)
            history.append([c.copy() for c in counts] + [out[:, kept].copy()])
        return arrays, history

    def alone(Q, Qd, Qdd, a, tau, out, status, done, unc):
        for b in range(B):
            status[b], done[b], unc[b] = kernel.advance(p.f, p.i, Q[b], Qd[b], Qdd[b], a[b], tau[b], 7, out[b], *law)

    reference = run(alone)
    final = reference[1][-1][0]
    assert set(np.flatnonzero(final != kernel.OK)) == {4, 9} and np.all(final[[4, 9]] == kernel.DIVERGED)
    assert any(0 < h[1][4] < 7 for h in reference[1])  # a call that stopped one arm mid-way
    calls = {"lanes": lambda *x: kernel.advance_many(p.f, p.i, *x[:4], x[4], 7, x[5], *law, *x[6:])}
    calls.update({f"{k} blocks": (lambda k: lambda *x: kernel.advance_many_threads(p.f, p.i, *x[:4], x[4], 7, x[5],
                                                                                   *law, *x[6:], k))(k)
                  for k in (2, 3)})
    for name, call in calls.items():
        arrays, history = run(call)
        for x, y in zip(arrays, reference[0]):
            np.testing.assert_array_equal(x, y, err_msg=name)
        for h, r in zip(history, reference[1]):
            for x, y in zip(h, r):
                np.testing.assert_array_equal(x, y, err_msg=name)


def test_threaded_arms_run_in_a_forked_child_too():
    """kernel.advance_many_threads' pool of threads is made at its first call; a process forked after it (a
    multiprocessing or AsyncVectorEnv worker on Linux) has none of those threads, and a call there must make
    its own pool rather than queue its blocks for threads that do not exist: the child's arms equal the
    parent's, bit for bit, within a minute (a hang fails the test, it does not stall the suite)."""
    import multiprocessing

    m = ChainModel(chain(2, "euler_bernoulli", True, "eigen+static", False))
    g = GeneralizedAlpha(m, 1e-3)
    p, law = g.packed, g.drive_law(None)
    st = g.initial_state(np.zeros(m.n_dof))
    B = 6
    tau = np.random.default_rng(2).uniform(-1.0, 1.0, size=(B, 2))

    def stepped():
        arrays = [np.tile(x, (B, 1)) for x in (st.Q, st.Qd, st.Qdd, st.a)]
        out = np.zeros((B, p.layout["size"]))
        counts = [np.zeros(B, dtype=np.int64) for _ in range(3)]
        kernel.advance_many_threads(p.f, p.i, *arrays, tau, 20, out, *law, *counts, 2)
        return np.concatenate([arrays[0], out], axis=1)

    parent = stepped()  # the pool exists from here on
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=lambda: queue.put(stepped()))
    child.start()
    try:
        got = queue.get(timeout=60)
    finally:
        child.join(timeout=10)
        if child.is_alive():
            child.kill()
    assert child.exitcode == 0
    np.testing.assert_array_equal(got, parent)
