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
