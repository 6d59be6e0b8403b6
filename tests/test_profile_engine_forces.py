"""The two engines' wheel-rail forces on S1002 / 60E1 at identical states of the leading wheelset (issue 20).

The reference (its contact tables) and the twin (its online search, Python backend of its callback) are put in
the same state, flange engaged (``Y_w1`` = 6 mm: the left flange region carries about 52 kN inside the flange),
and their generalised wheel-rail forces are compared (scripts/compare_profile_forces.py prints the whole table
from the centre to the flange). The expectation of each engine is the other engine: a second, independent
implementation of the same definition (docs/profile-model.md, docs/twin-profiles.md).

Measured (184.94 km/h, Shen-Hedrick-Elkins): with the twin's axles at the reference's spin ``V / r_c0``, ``Q_Y``
and ``Q_psi`` agree within 0.3 % at every shift from 0.1 mm to 6 mm; the twin's spin hinge then takes a torque
``-sum(r_c F_x)`` of up to 7.9 kN m (the drive torque the reference's fixed spin implies), and at its torque-free
spin (what its free hinge settles to within milliseconds) ``Q_psi`` is 30 % larger and ``Q_Y`` 30 % smaller at
6 mm, while at 0.1 mm (the tread alone) both change by less than 1 %. The twin on profiles therefore holds its
spin at ``V / r_c0`` by default (tests/test_twin_axle_spin.py); these tests set the spin rate explicitly.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

ROOT = Path(__file__).resolve().parents[1]
V = 184.94 / 3.6  # the crossval's limit-cycle speed [m/s]
ZERO = (0.0, 0.0, 0.0, 0.0)


def _load_script():
    path = ROOT / "scripts" / "compare_profile_forces.py"
    spec = importlib.util.spec_from_file_location("railhunt_compare_forces", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


CF = _load_script()


@pytest.fixture(scope="module")
def pair():
    """``(reference model, twin model, vehicle, law)`` on S1002 / 60E1 (the crossval's set-up)."""
    return CF.engines(V)


def _pose(ref, Y):
    """The reference's own static pose at the shift ``Y`` (creep off), ``(Y, 0, Z, phi)``."""
    from railhunt.wheel_rail import ScaledKalker

    off = ScaledKalker(0.0)
    Z, phi = CF.static_pose(lambda q: CF.reference_forces(ref, q, ZERO, V, off)[0], Y)
    return np.array([Y, 0.0, Z, phi])


STATES = {"at rest": (0.0, ZERO), "yawed 1 mrad": (1e-3, ZERO), "Y' = 0.05 m/s": (0.0, (0.05, 0.0, 0.0, 0.0)),
          "psi' = 0.05 rad/s": (0.0, (0.0, 0.05, 0.0, 0.0))}


@pytest.mark.parametrize("state", list(STATES))
def test_forces_agree_at_a_flange_engaged_state_with_the_same_spin(pair, state):
    """Y_w1 = 6 mm on the reference's static pose, the twin's axle at the reference's spin V / r_c0: Q_Y and Q_psi
    within 1 %, Q_Z within 0.1 % of W and Q_phi within 0.5 % of W times the half track (the per-contact loads
    differ by the region split, docs/crossval.md section 10)."""
    ref, m, veh, law = pair
    psi, qd = STATES[state]
    q = _pose(ref, 6e-3)
    q[1] = psi
    Qr, rows = CF.reference_forces(ref, q, qd, V, law)
    Qt, _rows, _tq = CF.twin_forces(m, veh, q, qd, V, law)
    flange = next(r for r in rows if r["contact"] == "L flange")
    assert flange["N"] > 0.3 * ref.params["W"]  # flange engaged: the flange region carries a third of the load
    W = float(ref.params["W"])
    np.testing.assert_allclose(Qt[[0, 1]], Qr[[0, 1]], rtol=1e-2)
    assert abs(Qt[2] - Qr[2]) < 1e-3 * W
    assert abs(Qt[3] - Qr[3]) < 5e-3 * W * 0.75


def test_a_wrong_spin_in_one_engine_breaks_the_agreement(pair):
    """Mutation: the reference's centred rolling radius 0.1 % too large (its axle 0.1 % slower) moves its yaw
    moment at the flange by more than the 1 % the agreement allows."""
    ref, m, veh, law = pair
    q = _pose(ref, 6e-3)
    Qt = CF.twin_forces(m, veh, q, ZERO, V, law)[0]
    c = ref.wheel_rail
    r0 = c.r0
    try:
        c.r0 = r0 * 1.001
        Qr = CF.reference_forces(ref, q, ZERO, V, law)[0]
    finally:
        c.r0 = r0
    assert abs(Qt[1] - Qr[1]) > 1e-2 * abs(Qr[1])


def test_twin_spin_torque_is_the_drive_torque_of_the_reference_fixed_spin(pair):
    """The twin's hinge torque at V / r_c0 equals -sum(r_c F_x) of the reference's contacts (within 2 %): the
    moment the reference's fixed spin needs and no force of its model supplies; 7.8 kN m at 6 mm, nothing
    centred. At the twin's torque-free spin the yaw moment at 6 mm is more than 20 % larger, at 0.1 mm within 1 %:
    the spin model, not the contact, separates the engines at the flange."""
    ref, m, veh, law = pair
    out = {}
    for Y in (1e-4, 6e-3):
        q = _pose(ref, Y)
        _Qr, rows = CF.reference_forces(ref, q, ZERO, V, law)
        drive = -sum(r["r_c"] * r["F"][0] for r in rows)
        Qt, _r, torque = CF.twin_forces(m, veh, q, ZERO, V, law)
        w = CF.torque_free_spin(m, veh, q, ZERO, V, law)
        Qf = CF.twin_forces(m, veh, q, ZERO, V, law, spin_rate=w)[0]
        out[Y] = (drive, torque, Qt, Qf)
    drive, torque, Qt, Qf = out[6e-3]
    assert torque == pytest.approx(drive, rel=2e-2)
    assert abs(torque) > 5e3
    assert abs(Qf[1]) > 1.2 * abs(Qt[1])
    drive, torque, Qt, Qf = out[1e-4]
    assert abs(Qf[1] - Qt[1]) < 1e-2 * abs(Qt[1])
    assert abs(Qf[0] - Qt[0]) < 1e-2 * abs(Qt[0]) + 5.0


@pytest.mark.parametrize("Y", [2e-3, 6e-3])
def test_forces_agree_with_both_axles_at_their_torque_free_spin(pair, Y):
    """The other choice of spin: the reference's contact with its axle at the spin where the contact's moment about
    the axle vanishes (scripts/compare_profile_forces.py's ``free_spin_forces``, a diagnostic) against the twin at
    its own torque-free spin: Q_Y and Q_psi within 1 % again, yawed 1 mrad, on the flange."""
    ref, m, veh, law = pair
    q = _pose(ref, Y)
    q[1] = 1e-3
    qa = [np.array(v) for v in q]
    Qr = np.array([float(x) for x in CF.free_spin_forces(ref.wheel_rail)(qa, [np.array(0.0)] * 4, V, law)])
    w = CF.torque_free_spin(m, veh, q, ZERO, V, law)
    Qt = CF.twin_forces(m, veh, q, ZERO, V, law, spin_rate=w)[0]
    Q0 = CF.reference_forces(ref, q, ZERO, V, law)[0]
    assert abs(Qr[1] - Q0[1]) > 0.15 * abs(Q0[1])  # the spin moves the yaw moment ...
    np.testing.assert_allclose(Qt[[0, 1]], Qr[[0, 1]], rtol=1e-2)  # ... by the same in both engines
