"""RK4: tableau, measured order, agreement with scipy, batching, the time-step limit."""

import numpy as np
import pytest
from scipy.linalg import expm

import railhunt
from railhunt.simulation import safe_time_step
from railhunt.solvers import EULER, RK4, integrate_fixed, integrate_scipy, max_stable_step, stability_function


def test_rk4_tableau_order_conditions():
    A, b, c = RK4.A, RK4.b, RK4.c
    np.testing.assert_allclose(A.sum(axis=1), c)
    assert np.allclose(np.triu(A), 0)  # explicit
    assert b.sum() == pytest.approx(1)
    assert b @ c == pytest.approx(1 / 2)
    assert b @ c**2 == pytest.approx(1 / 3)
    assert b @ (A @ c) == pytest.approx(1 / 6)
    assert b @ c**3 == pytest.approx(1 / 4)
    assert b @ (c * (A @ c)) == pytest.approx(1 / 8)
    assert b @ (A @ c**2) == pytest.approx(1 / 12)
    assert b @ (A @ (A @ c)) == pytest.approx(1 / 24)
    z = np.array([0.3 + 0.2j, -1.5, 2j])
    np.testing.assert_allclose(stability_function(RK4, z), 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def _linear_errors(model, tableau, dts, T=1.0, V=30.0):
    A = model.state_matrix(V)
    x0 = np.zeros(24)
    x0[4], x0[16] = 1e-4, 1e-3  # small: flange far away, exactly linear
    exact = expm(A * T) @ x0
    f = model.rhs_factory(V)
    errs = []
    for dt in dts:
        _, y = integrate_fixed(f, x0, dt, int(round(T / dt)), tableau=tableau, record_every=10**9)
        errs.append(np.abs(y[-1] - exact)[:12].max())
    return np.array(errs)


def test_rk4_measured_order_is_four(model):
    errs = _linear_errors(model, RK4, [4e-3, 2e-3, 1e-3, 5e-4])
    order = np.log2(errs[:-1] / errs[1:])
    assert np.all(order > 3.85) and np.all(order < 4.3), order


def test_euler_measured_order_is_one(model):
    errs = _linear_errors(model, EULER, [2e-4, 1e-4, 5e-5])
    order = np.log2(errs[:-1] / errs[1:])
    assert np.all(np.abs(order - 1) < 0.1), order


def test_rk4_against_dop853_with_flange_contact(model, vcr):
    V = 2.0 * vcr
    x0 = np.zeros(24)
    x0[4] = 8e-3
    f = model.rhs_factory(V)
    # RK4 loses its order at each kink of the flange dead band, so its error grows with the number and speed of
    # the flange contacts: at 2 V_cr of table_b1_checked (97 m/s, 3 Hz hunting) 2.5e-4 s keeps it below 1e-7,
    # 5e-4 s gives 4e-7 (it gave 2e-8 at the 33 m/s, 1.1 Hz of table_b1_corrected)
    t, y = integrate_fixed(f, x0, 2.5e-4, 16000)
    ts, ys, _ = integrate_scipy(f, x0, t, method="DOP853", rtol=1e-11, atol=1e-14)
    assert np.abs(y[:, 4]).max() > model.params.delta  # flange contact happened
    err = np.abs(y[:, :12] - ys[:, :12]).max()
    assert err < 1e-7  # m or rad, amplitude ~ 1e-2


def test_batched_runs_equal_single_runs(model):
    rng = np.random.default_rng(7)
    X0 = rng.normal(size=(5, 24)) * 3e-3
    f = model.rhs_factory(25.0)
    _, yb = integrate_fixed(f, X0, 1e-3, 1500)
    for k in range(5):
        _, ys = integrate_fixed(f, X0[k], 1e-3, 1500)
        np.testing.assert_allclose(yb[:, k], ys, rtol=1e-11, atol=1e-16)
    br = railhunt.simulate_batch(model, 25.0, 1.5, 1e-3, X0)
    np.testing.assert_allclose(br.run(2).states, railhunt.simulate(model, 25.0, 1.5, 1e-3, {
        n: X0[2, i] for i, n in enumerate(railhunt.STATE_NAMES)}).states, rtol=1e-11, atol=1e-16)


def test_time_step_limit_is_real(model):
    """Just below the computed limit the linear run stays bounded, just above it blows up."""
    V = 1.0
    h = safe_time_step(model, V)
    assert h < 1e-3 < safe_time_step(model, 40.0)
    x0 = np.zeros(24)
    x0[16] = 1e-3
    A = model.state_matrix(V)
    f = lambda t, x: A @ x  # noqa: E731
    _, ok = integrate_fixed(f, x0, 0.98 * h, 3000, record_every=3000)
    _, bad = integrate_fixed(f, x0, 1.05 * h, 3000, record_every=3000)
    assert np.abs(ok[-1]).max() < 1.0
    assert not np.isfinite(bad[-1]).all() or np.abs(bad[-1]).max() > 1e3
    with pytest.raises(railhunt.StabilityError, match="stability limit"):
        railhunt.simulate(model, V, 1.0, 1e-3)


def test_max_stable_step_matches_rk4_real_axis():
    # RK4's real-axis limit is 2.785...
    assert max_stable_step(np.array([-1.0])) == pytest.approx(2.785293563405, rel=1e-6)


def test_stability_function_is_the_series_of_the_tableau():
    # R(z) = 1 + z b^T (I - zA)^-1 1 summed as a geometric series of the tableau (independent of the stored
    # polynomial), for RK4 and Euler, at points inside and outside the stability region
    z = np.array([0.3 + 0.2j, -1.5, 2j, -2.7 + 0.4j, 1e-3, -4.0 - 3.0j])
    for tab in (RK4, EULER):
        s = tab.stages
        series = 1 + z * np.array([tab.b @ np.linalg.solve(np.eye(s) - zi * tab.A, np.ones(s)) for zi in z])
        np.testing.assert_allclose(stability_function(tab, z), series, rtol=1e-14)


def test_max_stable_step_is_conjugate_symmetric_and_bounded_by_the_imaginary_axis():
    lam = -0.05 + 1.0j  # a lightly damped mode: near RK4's imaginary-axis limit 2 sqrt(2)
    one = max_stable_step(np.array([lam]))
    assert max_stable_step(np.array([lam.conjugate()])) == one  # the lower one alone is not dropped
    assert max_stable_step(np.array([lam, lam.conjugate(), -1.0])) == min(one, max_stable_step(np.array([-1.0])))
    assert 2.0 < one < 2 * np.sqrt(2) + 0.2
    # the step found is the boundary: |R| <= 1 just inside, > 1 just outside
    assert abs(stability_function(RK4, 0.999 * one * lam)) <= 1.0
    assert abs(stability_function(RK4, 1.001 * one * lam)) > 1.0
