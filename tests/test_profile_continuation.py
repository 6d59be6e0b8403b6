"""The continuation on wheel and rail profiles: its start is the Hopf point of the flow it integrates, and a
branch that fails before its fold gives no nonlinear critical speed (never its last orbit as an answer)."""

import json

import numpy as np
import pytest

from railhunt.analysis import bifurcation as bif
from railhunt.analysis import critical_speed
from railhunt.cli import main
from railhunt.model import VehicleModel
from railhunt.vehicles import load_vehicle
from railhunt.wheel_rail.contact_setup import ContactSetup
from railhunt.wheel_rail.creep_laws import creep_law

PROFILES = ["--wheel", "s1002", "--rail", "60e1"]


@pytest.fixture(scope="module")
def model():
    veh = load_vehicle("truck").with_contact(ContactSetup(wheel="s1002", rail="60e1"))
    return VehicleModel(None, creep_law("she"), veh, amplitude_m=0.0)


def _rhs_jacobian(model, V, smoothing, h=1e-8):
    """Central differences of the right-hand side the shooting integrates, at the centred state."""
    f = model.rhs_nonlinear(V, flange_smoothing=smoothing)
    n = model.n_states
    return np.array([(f(0.0, h * e) - f(0.0, -h * e)) / (2 * h) for e in np.eye(n)]).T


def _rightmost(A):
    w = np.linalg.eigvals(A)
    return w[np.argmax(w.real)]


@pytest.mark.parametrize("smoothing", [0.0, "default"])
def test_the_start_is_the_hopf_point_of_the_integrated_flow(model, smoothing):
    """At the Hopf speed the start uses, the rightmost eigenvalue of the integrated flow's own Jacobian (finite
    differences of rhs_nonlinear, an independent path) lies on the imaginary axis at the start's frequency."""
    w = bif.default_smoothing(model) if smoothing == "default" else smoothing
    lin = model.centred_linearisation(w)
    cs = critical_speed(lin)
    lam = _rightmost(_rhs_jacobian(model, cs.speed_m_s, w))
    assert abs(lam.real) < 0.02 * abs(lam.imag)  # on the axis to the Jacobians' fit (0.4 % of the matrix)
    assert abs(abs(lam.imag) / (2 * np.pi) - cs.frequency_hz) < 0.01 * cs.frequency_hz


def test_a_wide_rounding_moves_the_hopf_point_so_the_start_follows_it(model):
    """Mutation of the old start: the tables rounded over the cone's 0.5 mm put the integrated flow's Hopf point
    far from the unrounded tangent's; a start from the unrounded tangent is not an orbit of that flow."""
    wide = bif.CONE_SMOOTHING
    V0 = critical_speed(model.centred_linearisation(0.0)).speed_m_s
    lam = _rightmost(_rhs_jacobian(model, V0, wide))
    assert lam.real > 0.05 * abs(lam.imag)  # unstable there: the unrounded Hopf point is not the flow's
    Vw = critical_speed(model.centred_linearisation(wide)).speed_m_s
    assert Vw > 1.2 * V0
    assert bif.default_smoothing(model) < 0.2 * 0.25e-3  # the default stays well inside the 0.25 mm jump


def test_the_start_amplitude_lies_below_the_first_jump(model):
    T = model.contact_tables
    first = min(int(j["index"]) for j in T.info["main_contact_jumps"]) * T.step
    a = bif.default_start_amplitude(model)
    assert 0 < a <= 0.25 * first + 1e-15
    assert bif.default_start_amplitude(VehicleModel()) == bif.CONE_START_AMPLITUDE


def _branch(speeds):
    orbits = [bif.PeriodicOrbit(v, 0.3, np.zeros(24), 1e-3, np.ones(24)) for v in speeds]
    return bif.Branch(orbits, 5e-4, 6e-3)


@pytest.mark.parametrize("speeds, converged, expected", [
    ([34.0, 33.0, 32.0], False, None),  # failed while still falling: no fold reached
    ([34.0, 33.0, 32.0, 33.5], False, 32.0),  # the speed turned before the failure: the fold stands
    ([34.0, 33.0, 32.0, 40.0], True, 32.0),
    ([34.0, 35.0], False, 34.0),  # rising from the Hopf point (supercritical): the Hopf point
])
def test_a_fold_only_where_the_branch_turned(speeds, converged, expected):
    assert bif._fold_of(_branch(speeds), {"converged": converged}) == expected


def test_the_command_gives_no_number_for_a_failed_branch(tmp_path, capsys):
    """On S1002 / 60E1 the small orbits' branch meets the contact jump at 0.25 mm and its Newton iteration
    fails before a fold: the JSON says so, with no speed."""
    rc = main(["bifurcation", "--creep", "she", "--method", "continuation", "--out", str(tmp_path / "b"), "--json"]
              + PROFILES)
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    c = out["methods"]["continuation"]
    if c["converged"]:  # a later continuation that gets round the fold: then its speed must be below the Hopf's
        assert c["critical_speed_km_h"] < out["linear_critical_speed_km_h"]
    else:
        assert c["critical_speed_km_h"] is None and "failed" in c["failure"]
    saved = json.loads((tmp_path / "b" / "bifurcation.json").read_text())
    assert saved["methods"]["continuation"]["critical_speed_km_h"] == c["critical_speed_km_h"]


def _steps(model, **kw):
    lin = model.centred_linearisation()
    Vc = critical_speed(lin).speed_m_s
    return bif.steps_method(lin, (0.4 * Vc, 1.5 * Vc), **kw), Vc


def test_the_steps_method_waits_for_a_relaxing_cycle(model, monkeypatch):
    """On profiles the cycle's amplitude falls with the speed and the new cycle takes longer than a window to
    settle: the default steps find hunting far below the Hopf point (a subcritical window); without running a
    relaxing step on (mutation), the first step down counts as quiet and the top speed comes out."""
    r, Vc = _steps(model)
    assert r.critical_speed_m_s is not None and r.critical_speed_m_s < 0.9 * Vc
    monkeypatch.setattr(bif, "_EXTEND_RUNS", 0)
    r0, _ = _steps(model)
    assert r0.critical_speed_m_s is not None and r0.critical_speed_m_s > 1.4 * Vc


@pytest.mark.slow
def test_the_steps_method_agrees_with_long_runs(model):
    """Runs three times as long give the same speed within 2 %: the number does not depend on the run's length.
    (Without the extension the long runs stop at the top speed: the flange cycle's window peaks there wander by
    0.3 % (measured after 72 s), more than the sustain ratio allows.)"""
    r, _ = _steps(model)
    long, _ = _steps(model, run_s=36.0)
    assert long.critical_speed_m_s == pytest.approx(r.critical_speed_m_s, rel=0.02)


# --------------------------------------------------------------------------- the threshold of the steps and the ramp
def test_the_threshold_rule_on_profiles_from_two_searches(model):
    """The steps' threshold on profiles is half the shift where the main contact first jumps: from the reference's
    tables, and the same shift from the twin's own rigid sweep (an independent search, to its 0.01 mm step); on the
    cone it stays 0.5 mm."""
    from railhunt.mujoco_twin.nonlinear import first_jump_shift

    first = bif._first_jump_shift(model)
    assert 1e-4 < first < 1e-3  # S1002 / 60E1 at 1:40: a fraction of a millimetre from the centre
    assert bif.default_threshold(model) == pytest.approx(bif.JUMP_THRESHOLD_FRACTION * first, rel=1e-12)
    twin = first_jump_shift(model.params, model.vehicle)
    assert twin == pytest.approx(first, abs=2.5e-5)
    cone = VehicleModel(None, creep_law("she"), load_vehicle("truck"))
    assert bif.default_threshold(cone) == bif.STEPS_THRESHOLD == 5e-4


def test_the_steps_method_on_profiles_stops_at_the_fold(model, monkeypatch):
    """With the rule's threshold the last hunting step keeps a cycle far above it and the next collapses far below
    it: the cycle does not shrink through the threshold, so the number is the branch's fold. Mutation: the cone's
    0.5 mm threshold stops where the shrinking cycle passes 0.5 mm, well above the fold, with no collapse."""
    r, Vc = _steps(model)
    thr = r.settings["threshold_m"]
    amps = r.detail["amplitude_m"]
    assert thr == pytest.approx(bif.default_threshold(model))
    assert amps[-2] > 2.0 * thr and amps[-1] < 0.5 * thr, amps[-3:]
    crossing, _ = _steps(model, threshold_m=bif.STEPS_THRESHOLD)
    a = crossing.detail["amplitude_m"]
    assert 0.5 * bif.STEPS_THRESHOLD < a[-1] < bif.STEPS_THRESHOLD < a[-2] < 2.0 * bif.STEPS_THRESHOLD, a[-3:]
    assert crossing.critical_speed_m_s > 1.05 * r.critical_speed_m_s


def test_steps_and_ramp_agree_on_profiles(model):
    """Two time-domain methods on the same rule: the steps (speed lowered in steps, each run settled) and the ramp
    (the speed falling at 1, 0.5 and 0.25 km/h/s, extrapolated to rate zero) give the fold within 2 % (the issue's
    target; measured 1.1 %)."""
    r, Vc = _steps(model)
    ramp = bif.ramp_method(model.centred_linearisation(), (0.4 * Vc, 1.5 * Vc))
    assert ramp.settings["threshold_m"] == pytest.approx(r.settings["threshold_m"])
    assert ramp.critical_speed_m_s == pytest.approx(r.critical_speed_m_s, rel=0.02)
