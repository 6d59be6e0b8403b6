"""The twin's axle spin model (``axle_spin``): held at the rolling state's rate (the reference's model, the default
on profiles) or free (the torque-free axle, the default on the cone).

A held spin is the limit of an infinite polar inertia: an armature of ``SPIN_HOLD_FACTOR`` times ``I_wy`` on the
spin hinge. The tests check what that must and must not change: the rate stays put under the flange's creep
torque (and a free hinge's does not: the mutation), the first-order dynamics on the cone and MuJoCo's gyroscopic
moments stay those of the axle's own ``I_wy`` (armature is joint-space inertia only), and each contact gets its
default.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from railhunt.errors import RailhuntError
from railhunt.model import VehicleModel
from railhunt.mujoco_twin import build_model, linearise_mujoco
from railhunt.mujoco_twin.callback import WheelRailCallback, spin_joint_addresses, write_block
from railhunt.mujoco_twin.model import SPIN_HOLD_FACTOR, model_parameters
from railhunt.mujoco_twin.simulate import state_to_data
from railhunt.vehicles import load_vehicle
from railhunt.wheel_rail import LINEAR_KALKER, creep_law
from railhunt.wheel_rail.contact_setup import ContactSetup

CONE = load_vehicle("truck")
PROFILES = CONE.with_contact(ContactSetup())
P = model_parameters(None, CONE)


def _spin_inertia(m: mujoco.MjModel) -> np.ndarray:
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return np.diag(M)[spin_joint_addresses(m)[1]]


def test_each_contact_gets_its_default_spin_model():
    """Profiles: held (the hinge's inertia I_wy + SPIN_HOLD_FACTOR I_wy); the cone: free (I_wy alone)."""
    np.testing.assert_allclose(_spin_inertia(build_model(P, vehicle=CONE)), P["I_wy"], rtol=1e-15)
    np.testing.assert_allclose(_spin_inertia(build_model(P, vehicle=PROFILES)), P["I_wy"] * (1 + SPIN_HOLD_FACTOR),
                               rtol=1e-12)
    np.testing.assert_allclose(_spin_inertia(build_model(P, vehicle=PROFILES, axle_spin="free")), P["I_wy"],
                               rtol=1e-15)


def test_a_bad_spin_model_is_refused():
    with pytest.raises(RailhuntError, match=r"axle_spin 'locked': allowed held, free"):
        build_model(P, vehicle=CONE, axle_spin="locked")


def _largest_spin_change(axle_spin: str, V: float = 51.37, T: float = 1.0) -> float:
    """Largest relative change of the leading axle's spin rate over ``T`` [s] of a run with the flange engaged
    (``Y_w1`` = 6 mm at 185 km/h, Shen-Hedrick-Elkins)."""
    law = creep_law("she")
    m = build_model(P, vehicle=PROFILES, axle_spin=axle_spin)
    d = mujoco.MjData(m)
    x0 = np.zeros(len(PROFILES.state_names))
    x0[PROFILES.state_names.index("Y_w1")] = 6e-3
    state_to_data(m, d, x0, V, PROFILES)
    sv = spin_joint_addresses(m)[1][0]
    w0 = float(d.qvel[sv])
    worst = 0.0
    with WheelRailCallback(m, V, law=law).installed():
        write_block(m, V)
        for _ in range(int(round(T / m.opt.timestep))):
            mujoco.mj_step(m, d)
            worst = max(worst, abs(float(d.qvel[sv]) / w0 - 1.0))
    return worst


def test_held_spin_stays_at_its_rate_under_the_flange_torque():
    """Held: the rate moves by less than 1e-7 (relative) in a second with the flange engaged (the bound of the
    armature: 7.9 kN m / (1e8 I_wy) / (V / r_c0) = 5e-9 a second); free, the mutation: by more than 1e-4, the
    order of the rolling-radius creepages."""
    held = _largest_spin_change("held")
    assert held < 1e-7, held
    free = _largest_spin_change("free")
    assert free > 1e-4, free


@pytest.mark.parametrize("V", [16.7, 30.0])
def test_holding_the_spin_changes_nothing_at_first_order_on_the_cone(V):
    """On the cone the spin decouples from the lateral dynamics to first order (the two wheels' creep torques
    cancel): the twin's state matrix without the spin rows is the same held or free, to the finite differences'
    rounding, gyroscopic terms included (they come from the axle body's I_wy, which the armature leaves alone).
    The yaw row's roll-rate entry (the gyroscopic moment, with the creep's part) is checked against the reference
    model's."""
    A_free = linearise_mujoco(None, V, model=build_model(P, vehicle=CONE, integrator="euler"), vehicle=CONE)
    A_held = linearise_mujoco(None, V, model=build_model(P, vehicle=CONE, integrator="euler", axle_spin="held"),
                              vehicle=CONE)
    scale = np.abs(A_free).max()
    assert np.abs(A_held - A_free).max() < 1e-7 * scale
    n = CONE.n_dof
    names = CONE.dof_names
    i, j = names.index("psi_w1"), names.index("phi_w1")
    expected = VehicleModel(P, LINEAR_KALKER, CONE).state_matrix(V)[n + i, n + j]
    assert A_held[n + i, n + j] == pytest.approx(expected, rel=1e-6)
