"""Properties of the wheel-rail module, for any state (hypothesis): the scalar and array paths agree,
the forces are mirror-symmetric, linear apart from the flange, and the support does no net work."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import railhunt
from railhunt.wheel_rail import LINEAR_KALKER, flange_force, gyroscopic_generalised, normal_generalised, wheelset_forces

P = railhunt.load_params()
coord = st.floats(-2e-2, 2e-2, allow_nan=False)
rate = st.floats(-0.5, 0.5, allow_nan=False)
speed = st.floats(0.5, 150.0)
state = st.tuples(st.tuples(coord, coord, coord, coord), st.tuples(rate, rate, rate, rate))


@settings(max_examples=200, deadline=None)
@given(state, speed)
def test_scalar_and_array_paths_agree(s, V):
    q, qd = s
    scalar = wheelset_forces(q, qd, V, P)
    arrays = wheelset_forces(tuple(np.array([v, 0.0]) for v in q), tuple(np.array([v, 0.0]) for v in qd), V, P)
    np.testing.assert_allclose(scalar, [a[0] for a in arrays], rtol=1e-12, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(state, speed)
def test_mirror_symmetry(s, V):
    """y -> -y: Y, psi, phi change sign, Z does not; so do the forces Q_Y, Q_psi, Q_phi and Q_Z."""
    (Y, psi, Z, phi), (Yd, psid, Zd, phid) = s
    a = wheelset_forces((Y, psi, Z, phi), (Yd, psid, Zd, phid), V, P)
    b = wheelset_forces((-Y, -psi, Z, -phi), (-Yd, -psid, Zd, -phid), V, P)
    np.testing.assert_allclose(b, [-a[0], -a[1], a[2], -a[3]], rtol=1e-12, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(state, state, speed)
def test_superposition_without_flange(s1, s2, V):
    f = lambda s: np.array(wheelset_forces(s[0], s[1], V, P, LINEAR_KALKER, flange=False))  # noqa: E731
    s12 = (tuple(a + b for a, b in zip(s1[0], s2[0])), tuple(a + b for a, b in zip(s1[1], s2[1])))
    np.testing.assert_allclose(f(s12), f(s1) + f(s2), rtol=1e-9, atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(coord, coord)
def test_flange_force_odd_monotone_zero_in_clearance(y1, y2):
    f1, f2 = flange_force(y1, P), flange_force(y2, P)
    assert flange_force(-y1, P) == -f1
    assert (f1 - f2) * (y1 - y2) >= 0
    if abs(y1) <= P.delta:
        assert f1 == 0.0
    assert np.isclose(flange_force(np.array([y1]), P)[0], f1, rtol=1e-12, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.tuples(rate, rate, rate, rate), speed)
def test_gyroscopic_moments_do_no_work(qd, V):
    Q = gyroscopic_generalised(qd, V, P)
    assert abs(sum(a * b for a, b in zip(Q, qd))) <= 1e-9 * (1 + max(map(abs, Q)))


@settings(max_examples=100, deadline=None)
@given(st.tuples(rate, rate, rate, rate))
def test_support_damping_dissipates(qd):
    """The rate part of the track support never feeds energy in: Q(qd) . qd <= 0."""
    Q = normal_generalised((0.0, 0.0, 0.0, 0.0), qd, P)
    assert sum(a * b for a, b in zip(Q, qd)) <= 1e-12
