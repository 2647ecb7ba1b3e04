"""Manoeuvres and trajectory interpolation against closed forms and finite differences."""
import math

import numpy as np
import pytest

from flexarm_ros.core.trajectories import (JointTrajectory, TrajectoryError, deploy, from_waypoints,
                                           paper_maneuver, spin_up)


@pytest.mark.parametrize("law", [lambda t: spin_up(t, 15.0, 1.0), lambda t: deploy(t, 15.0, math.pi / 2, 0.0)])
def test_manoeuvre_derivatives_are_consistent(law):
    h = 1e-5
    for t in np.linspace(0.3, 19.7, 23):
        p0, v0, a0 = law(t)
        pp, vp, _ = law(t + h)
        pm, vm, _ = law(t - h)
        assert (pp - pm) / (2 * h) == pytest.approx(v0, abs=1e-7)
        assert (vp - vm) / (2 * h) == pytest.approx(a0, abs=1e-6)


def test_paper_manoeuvre_end_points():
    m = paper_maneuver(2, Ts=15.0, omega_s=1.0)
    th, thd, thdd = m(0.0)
    np.testing.assert_allclose(th, [math.pi / 2, 0.0])
    np.testing.assert_allclose(thd, 0.0, atol=1e-15)
    th, thd, thdd = m(15.0)
    np.testing.assert_allclose(th, [0.0, 7.5], atol=1e-12)   # ω_s (t − T_s/2)
    np.testing.assert_allclose(thd, [0.0, 1.0], atol=1e-12)
    assert m(20.0)[0][1] == pytest.approx(12.5)


def test_interpolation_orders_hit_waypoints_and_derivatives():
    t = [0.0, 1.0, 2.5]
    P = [[0.0, 1.0], [1.0, -1.0], [0.5, 0.0]]
    V = [[0.0, 0.0], [0.3, 0.1], [0.0, 0.0]]
    A = [[0.0, 0.0], [0.0, 0.2], [0.0, 0.0]]
    lin = JointTrajectory(t, P)
    cub = JointTrajectory(t, P, V)
    qui = JointTrajectory(t, P, V, A)
    assert (lin.order, cub.order, qui.order) == ("linear", "cubic", "quintic")
    for k, tk in enumerate(t[:-1]):
        for tr in (lin, cub, qui):
            np.testing.assert_allclose(tr(tk)[0], P[k], atol=1e-12)
        np.testing.assert_allclose(cub(tk)[1], V[k], atol=1e-12)
        np.testing.assert_allclose(qui(tk)[2], A[k], atol=1e-12)
    np.testing.assert_allclose(lin(0.5)[0], [0.5, 0.0])                    # linear midpoint
    np.testing.assert_allclose(lin(0.5)[1], [1.0, -2.0])
    # after the end: hold the last point at rest
    p, v, a = qui(9.0)
    np.testing.assert_allclose(p, P[-1])
    np.testing.assert_allclose(v, 0.0)


@pytest.mark.parametrize("times,msg", [([0.0, 0.0], "strictly increasing"), ([0.0], "at least one point"),
                                       ([0.0, float("nan")], "strictly increasing")])
def test_bad_trajectories_are_rejected(times, msg):
    with pytest.raises(TrajectoryError, match=msg):
        JointTrajectory(times, np.zeros((len(times), 2)))


def test_from_waypoints_starts_at_the_current_state():
    tr = from_waypoints(3.0, [0.1, 0.2], [0.5, 0.0], [1.0], [[1.0, 1.0]], [[0.0, 0.0]])
    np.testing.assert_allclose(tr(3.0)[0], [0.1, 0.2])
    np.testing.assert_allclose(tr(3.0)[1], [0.5, 0.0])
    np.testing.assert_allclose(tr(4.0)[0], [1.0, 1.0])
    with pytest.raises(TrajectoryError, match=r"points\[0\].time_from_start"):
        from_waypoints(0.0, [0, 0], [0, 0], [0.0], [[1.0, 1.0]])


def test_closed_form_pieces_equal_scipy_from_derivatives():
    """The vectorised Hermite construction is scipy's BPoly.from_derivatives, for every order."""
    from scipy.interpolate import BPoly

    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.1, 1.0, 7))
    P, V, A = (rng.normal(size=(7, 3)) for _ in range(3))
    for derivs in ([P], [P, V], [P, V, A]):
        tr = JointTrajectory(t, *derivs)
        for j in range(3):
            ref = BPoly.from_derivatives(t, np.stack([d[:, j] for d in derivs], axis=1))
            x = np.linspace(t[0], t[-1] - 1e-9, 57)
            np.testing.assert_allclose([tr(xx)[0][j] for xx in x], ref(x), atol=1e-12)
            np.testing.assert_allclose([tr(xx)[1][j] for xx in x], ref.derivative(1)(x), atol=1e-9)


def test_long_trajectory_is_prepared_once_and_started_cheaply():
    from flexarm_ros.core.trajectories import PreparedTrajectory

    K = 2000
    times = np.linspace(0.01, 20.0, K)
    P = np.column_stack([np.sin(times), np.cos(times)])
    prep = PreparedTrajectory(times, P, np.column_stack([np.cos(times), -np.sin(times)]))
    tr = prep.start(5.0, [0.3, 0.1], [0.0, 0.2])
    np.testing.assert_allclose(tr(5.0)[0], [0.3, 0.1])
    np.testing.assert_allclose(tr(5.0)[1], [0.0, 0.2])
    np.testing.assert_allclose(tr(5.0 + times[1000])[0], P[1000], atol=1e-12)
    np.testing.assert_allclose(tr(25.0)[0], P[-1])


# ---------------------------------------------------------------- what mutation testing found unbacked
def test_the_minimum_jerk_move_against_its_closed_form():
    """θ = θ0 + Δ(10s³ − 15s⁴ + 6s⁵), s = t/T clamped to [0, 1]: rest to rest, half way at T/2 with the peak
    rate 15Δ/(8T), the acceleration's extremes ±10Δ/(√3 T²) at s = ½ ∓ √3/6, held before and after."""
    from flexarm_ros.core.trajectories import min_jerk_move

    th0, target, T = np.array([0.2, -1.0]), np.array([1.2, 0.5]), 2.0
    d = target - th0
    m = min_jerk_move(th0, target, T)
    for t, (p, v, a) in ((-1.0, (th0, 0 * d, 0 * d)), (0.0, (th0, 0 * d, 0 * d)), (T, (target, 0 * d, 0 * d)),
                         (5.0, (target, 0 * d, 0 * d)), (T / 2, (th0 + d / 2, 15 * d / (8 * T), 0 * d))):
        got = m(t)
        np.testing.assert_allclose(got[0], p, atol=1e-15)
        np.testing.assert_allclose(got[1], v, atol=1e-15)
        np.testing.assert_allclose(got[2], a, atol=1e-14)
    s = 0.5 - math.sqrt(3) / 6
    np.testing.assert_allclose(m(s * T)[2], 10 * d / (math.sqrt(3) * T * T), rtol=1e-12)
    np.testing.assert_allclose(m((1 - s) * T)[2], -10 * d / (math.sqrt(3) * T * T), rtol=1e-12)
    np.testing.assert_allclose(m(0.3 * T)[0], th0 + d * (10 * 0.3**3 - 15 * 0.3**4 + 6 * 0.3**5), rtol=1e-14)
    with pytest.raises(ValueError, match="duration: must be > 0 s"):
        min_jerk_move(th0, target, 0.0)


def test_the_laws_hold_before_and_after_and_take_arrays_as_scalars():
    """spin_up: 0 before t = 0, ω_s(t − T_s/2) at rate ω_s after T_s; deploy: θ0 before, θ_s after, at rest;
    an array of instants gives, element for element, the scalar values (the compiled run loop's table)."""
    Ts, w, th0, ths = 4.0, 3.0, 1.5, -0.5
    assert [float(x) for x in spin_up(-0.5, Ts, w)] == [0.0, 0.0, 0.0]
    np.testing.assert_allclose([float(x) for x in spin_up(6.0, Ts, w)], [w * (6.0 - Ts / 2), w, 0.0])
    np.testing.assert_allclose([float(x) for x in spin_up(Ts, Ts, w)], [w * Ts / 2, w, 0.0], atol=1e-15)
    np.testing.assert_allclose([float(x) for x in spin_up(Ts / 2, Ts, w)],        # half way: θ̈ peaks at 2ω_s/T_s
                               [w / Ts * (Ts * Ts / 8 - 2 * (Ts / (2 * math.pi)) ** 2), w / 2, 2 * w / Ts])
    assert [float(x) for x in deploy(-0.5, Ts, th0, ths)] == [th0, 0.0, 0.0]
    assert [float(x) for x in deploy(6.0, Ts, th0, ths)] == [ths, 0.0, 0.0]
    np.testing.assert_allclose([float(x) for x in deploy(Ts / 2, Ts, th0, ths)],
                               [(th0 + ths) / 2, -2 * (th0 - ths) / Ts, 0.0], atol=1e-15)
    np.testing.assert_allclose(float(deploy(Ts / 4, Ts, th0, ths)[2]), -(th0 - ths) / Ts * 2 * math.pi / Ts)
    t = np.array([-1.0, 0.0, 0.7, Ts / 2, Ts - 1e-9, Ts, 9.0])
    for law in (lambda x: spin_up(x, Ts, w), lambda x: deploy(x, Ts, th0, ths)):
        arr = np.stack(law(t))
        one = np.array([[float(v) for v in law(float(x))] for x in t]).T
        np.testing.assert_array_equal(arr, one)


def test_a_manoeuvres_table_is_its_motion_at_each_instant():
    from flexarm_ros.core.trajectories import spinup_maneuver

    t = np.linspace(-0.5, 20.0, 41)
    for m, N in ((paper_maneuver(3, 8.0, 2.0, theta0=1.0, theta_s=0.25), 3), (spinup_maneuver(2, 8.0, 2.0), 2)):
        tab = m.table(t)
        assert tab.shape == (t.size, 3, N)
        for k, tk in enumerate(t):
            np.testing.assert_array_equal(tab[k], np.stack(m(float(tk))))
    sp = spinup_maneuver(2, 8.0, 2.0)
    assert np.all(sp.table(t)[:, :, 1] == 0.0) and sp(9.0)[1][0] == 2.0      # joint 1 spins, joint 2 stays
    pm = paper_maneuver(3, 8.0, 2.0, theta0=1.0, theta_s=0.25)
    assert pm(0.0)[0][0] == 1.0 and pm(9.0)[0][0] == 0.25 and np.all(pm.table(t)[:, :, 2] == 0.0)
    with pytest.raises(ValueError, match="n_joints: the paper manoeuvre needs at least 2 joints"):
        paper_maneuver(1)
