"""`railhunt crossval` on wheel and rail profiles (issue 20, item 3): the two engines on S1002 / 60E1.

The reference model reads contact tables made by a rigid search; the twin searches its own contacts on the
profile curves at every evaluation. The tests read the command's JSON back and hold each measured agreement
to the tolerance set from its measurement (tests/data/tolerances.json, scripts/measure_tolerances.py), check
that the command's pass/fail per target follows its numbers and the issue's targets, and break one engine at
a time (a wrong table in the reference, a wrong inclination in the twin alone) to show that the comparison
then fails. docs/crossval.md section 9 has the numbers and why the issue's targets are not met.
"""

from __future__ import annotations

import dataclasses
import json

import pytest

mujoco = pytest.importorskip("mujoco")

from railhunt.cli import main  # noqa: E402
from railhunt.mujoco_twin import profile_setup  # noqa: E402
from railhunt.mujoco_twin import model as twin_model  # noqa: E402
from railhunt.crossval.profiles import (BELOW_START_M, FLOOR_FRACTION, PROFILE_TARGETS,  # noqa: E402
                                        small_transient)
from railhunt.wheel_rail import profile_contact  # noqa: E402

import agreements  # noqa: E402
from tolerances import assert_within, tolerance  # noqa: E402

LAT = agreements.LAT


# --------------------------------------------------------------------------- mutations
#: Mutation 1: the reference's tables' rolling radii moved from the centred one by this factor, so that the
#: rolling radius difference delta_r (and the equivalent conicity) is 20 % too large.
DELTA_R_SCALE = 1.2


def _scaled_delta_r(original, scale: float = DELTA_R_SCALE):
    """``contact_tables`` whose rolling radii are ``r0 + scale (r_c - r0)``: delta_r scaled, the rest as built."""

    def wrong(setup, *args, **kwargs):
        T = original(setup, *args, **kwargs)
        geo = T.geo.copy()
        geo[..., 2] = T.r0 + scale * (geo[..., 2] - T.r0)
        return dataclasses.replace(T, geo=geo, delta_r=scale * T.delta_r, potential=None, _slopes={})

    return wrong


@pytest.fixture
def wrong_reference_table(monkeypatch):
    """The reference model builds its wheel-rail forces from tables with a 20 % larger delta_r (the twin reads no
    table: it is unchanged)."""
    monkeypatch.setattr(profile_contact, "contact_tables", _scaled_delta_r(profile_contact.contact_tables))


@pytest.fixture
def wrong_twin_inclination(monkeypatch):
    """The twin's placement turns its rails at 1:20 while the set-up (and the reference's tables) say 1:40 (the
    monkeypatch point of tests/test_twin_profiles.py::test_wrong_inclination_in_the_twin_is_caught)."""
    original = profile_setup.placement

    class Steeper:
        def __init__(self, s):
            self.__dict__.update({k: getattr(s, k) for k in ("gauge", "flange_back", "wheel_radius")})
            self.inclination = 1 / 20

    monkeypatch.setattr(profile_setup, "placement", lambda s, w, r: original(Steeper(s), w, r))
    twin_model._section.cache_clear()  # the twin's sections are built once per set-up: build them again
    yield
    monkeypatch.undo()
    twin_model._section.cache_clear()


def _small_nrms() -> float:
    r = small_transient(vehicle=agreements.profile_vehicle())
    return max(r["dofs"][d]["nrms"] for d in LAT)


# --------------------------------------------------------------------------- default: the small transient
def test_small_transient_against_its_measured_tolerance():
    """Both engines at 0.9 x the reference's Hopf speed from Y_w1 = 0.1 mm (the tread contact alone): the
    agreement measured when the tolerance table was written, within its tolerance."""
    values, run = agreements.profile_small_transient()
    assert run["speed_m_s"] > 0 and run["initial"] == {"Y_w1": 1e-4}
    for d in LAT:  # both engines moved: a comparison of two signals, not of zeros
        assert run["dofs"][d]["rms_reference"] > 1e-6 * (1e-4 if d.startswith("Y") else 1.0)
    assert_within("profile_small_transient_nrms", values["profile_small_transient_nrms"])
    # the run's floor: the reference on tables of half the step changes it by far less than the engines differ
    # (measured 0.23 % against 7 %): the tables have converged where the motion does not cross the contact jump
    floor = run["reference_half_table_step_nrms"]
    assert set(floor) == set(LAT) and max(floor.values()) < 0.01, floor
    assert max(floor.values()) < 0.2 * values["profile_small_transient_nrms"], floor


def test_wrong_reference_table_fails_the_small_transient(wrong_reference_table):
    """Mutation 1: a delta_r 20 % too large in the reference's tables takes the NRMS beyond its tolerance."""
    n = _small_nrms()
    assert n > tolerance("profile_small_transient_nrms"), n


def test_wrong_twin_inclination_fails_the_small_transient(wrong_twin_inclination):
    """Mutation 2: the twin's rails at 1:20 (tangent conicity 0.009 instead of 0.110), the reference at 1:40."""
    n = _small_nrms()
    assert n > tolerance("profile_small_transient_nrms"), n


def test_crossval_refuses_what_it_cannot_do(capsys):
    """On the cone the speed and the duration are required; on profiles the flange run cannot be skipped (it is
    one of the targets): one line each, exit status 2, before any work."""
    assert main(["crossval", "--duration", "5"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("railhunt: error: --speed-kmh is required on the cone") and err.count("\n") == 1
    assert main(["crossval", "--wheel", "S1002", "--rail", "60E1", "--no-flange-run"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("railhunt: error: --no-flange-run") and err.count("\n") == 1


# --------------------------------------------------------------------------- slow: the full cross-validation
@pytest.fixture(scope="module")
def crossval_json(tmp_path_factory):
    """``railhunt crossval --wheel S1002 --rail 60E1 --out DIR`` (about a minute): its crossval.json and status."""
    out = tmp_path_factory.mktemp("xval") / "xval"
    status = main(["crossval", "--wheel", "S1002", "--rail", "60E1", "--inclination", "1/40", "--out", str(out)])
    return json.loads((out / "crossval.json").read_text()), status


@pytest.mark.slow
def test_crossval_on_profiles_reads_back_its_measured_agreement(crossval_json):
    """The four agreements of the issue's targets, read back from the JSON: each within the tolerance set from
    its measurement; the per-target verdicts follow the numbers and the issue's targets, and the exit status
    follows the verdicts."""
    doc, status = crossval_json
    values = agreements.profile_crossval_values(doc)
    for name, v in values.items():
        assert_within(name, v)
    assert doc["targets"] == PROFILE_TARGETS == {"nrms": 0.02, "amplitude": 0.05, "frequency_hz": 0.03,
                                                 "nonlinear_critical_speed": 0.03}  # the numbers
    for c in doc["checks"]:
        if c["name"] == "flange_engaged":
            assert c["passed"] == (c["measured"] >= c["target"])
        else:
            assert c["passed"] == (c["measured"] < PROFILE_TARGETS[c["name"]])
    assert doc["passed"] == all(c["passed"] for c in doc["checks"]) and status == (0 if doc["passed"] else 1)
    # the rules that pick the speeds, from the JSON's own numbers
    nl = doc["nonlinear_critical_speed"]
    hopf = doc["hopf_speed_m_s"]
    assert doc["below"]["speed_m_s"] == pytest.approx(0.9 * min(nl["reference"], hopf), rel=1e-12)
    assert doc["flange_run"]["speed_m_s"] == pytest.approx(1.5 * hopf, rel=1e-12)
    # the transient's start: 1 mm halved until the run's floor (the reference on tables of half the step) is below
    # a tenth of the target; every start tried is reported, and the one used is the first that meets it
    starts = doc["below"]["starts"]
    for k, x in enumerate(starts):
        assert x["initial"] == {"Y_w1": pytest.approx(BELOW_START_M * 0.5 ** k, rel=1e-12)}
        assert 0.0 <= x["floor_nrms"] and 0.0 < x["nrms"]
    limit = FLOOR_FRACTION * PROFILE_TARGETS["nrms"]
    assert all(x["floor_nrms"] >= limit for x in starts[:-1])
    assert doc["below"]["floor_met"] == (starts[-1]["floor_nrms"] < limit)
    assert doc["below"]["initial"] == starts[-1]["initial"]
    assert max(doc["below"]["dofs"][d]["nrms"] for d in LAT) == pytest.approx(starts[-1]["nrms"], rel=1e-12)
    assert max(doc["below"]["reference_half_table_step_nrms"].values()) == pytest.approx(starts[-1]["floor_nrms"])
    assert nl["relative_difference"] == pytest.approx(abs(nl["mujoco"] - nl["reference"]) / nl["reference"])
    # the flange is engaged in the reference's limit cycle (the rule's speed is high enough)
    assert doc["flange_engaged"] and doc["flange_run"]["peak_Y_w1_m"]["reference"] >= \
        doc["flange_run"]["flange_region_shift_m"]


@pytest.mark.slow
def test_crossval_on_profiles_catches_a_wrong_reference_table(wrong_reference_table):
    """Mutation 1 on the whole command: its agreements leave their tolerances."""
    _assert_some_agreement_leaves_its_tolerance()


@pytest.mark.slow
def test_crossval_on_profiles_catches_a_wrong_twin_inclination(wrong_twin_inclination):
    """Mutation 2 on the whole command."""
    _assert_some_agreement_leaves_its_tolerance()


def _assert_some_agreement_leaves_its_tolerance():
    from railhunt.crossval.profiles import crossval_profiles

    doc = crossval_profiles(vehicle=agreements.profile_vehicle()).to_dict()
    values = agreements.profile_crossval_values(doc)
    # None: not finite (e.g. one engine finds no nonlinear critical speed: an infinite relative difference)
    out = {k: v for k, v in values.items() if v is None or not v <= tolerance(k)}
    assert out, values
    assert not doc["passed"]
    assert "profile_small_transient_nrms" in out  # the first-order check catches it too


def test_a_missing_nonlinear_critical_speed_fails_its_target():
    """Where an engine's steps method finds no nonlinear critical speed (as the car's on its default set: no
    hunting at the range's top), the target is missed and the failure says why, even where neither finds one
    (two Nones are no agreement)."""
    from railhunt.analysis.bifurcation import MethodResult
    from railhunt.crossval.profiles import ProfileCrossval

    found = MethodResult("steps", 40.0, {}, 0.0)
    none = MethodResult("steps", None, {}, 0.0, {"failure": "no hunting at the highest speed 69 km/h"})
    for ref, muj in ((found, none), (none, none)):
        r = ProfileCrossval("truck", "p", "she", {}, 30.0, {"reference": ref, "mujoco": muj}, None, None, LAT)
        assert r.nonlinear_critical_speed["relative_difference"] == float("inf")
        assert not r.passed
        assert any(f.startswith("steps method of the mujoco: no hunting") for f in r.failures)
        assert r.to_dict()["nonlinear_critical_speed"]["relative_difference"] is None  # JSON: not a number
