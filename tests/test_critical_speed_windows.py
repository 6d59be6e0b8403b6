"""An unstable window narrower than the critical-speed search's grid is found, in every search path.

The car on S1002 / 60E1 linearised at the centred position (tangent conicity 0.024) has a car-body yaw
mode that is unstable over a window of about 46 to 58 km/h only, narrower than the geometric grid's ratio
(24 points over 1 to 200 m/s: 1.26); above it the car is stable again up to bogie hunting near 124 km/h.
The expectation comes from a dense scan of the eigenvalues (brute force, outside the search).
"""

import importlib

import numpy as np
import pytest

from railhunt.analysis import critical_speed, critical_speeds
from railhunt.model import VehicleModel
from railhunt.vehicles import load_vehicle
from railhunt.wheel_rail.contact_setup import ContactSetup

RANGE = (1.0, 200.0)
cs_mod = importlib.import_module("railhunt.analysis.critical_speed")  # the module (the package exports the function)


@pytest.fixture(scope="module")
def car():
    veh = load_vehicle("car").with_contact(ContactSetup(wheel="s1002", rail="60e1"))
    return VehicleModel(vehicle=veh, amplitude_m=0.0)


def _dense_onset(system, n=600):
    """The first speed of a dense geometric scan where the largest real part is >= 0, and the one before."""
    V = np.geomspace(*RANGE, n)
    g = np.array([np.linalg.eigvals(system.state_matrix(v)).real.max() for v in V])
    k = int(np.argmax(g >= 0.0))
    assert g[k] >= 0.0 and k > 0
    return V[k - 1], V[k], g


class _Opaque:
    """The car seen only through ``state_matrix`` (the path a MuJoCo twin takes)."""

    engine = "test"

    def __init__(self, model):
        self.m = model
        self.dof_names, self.state_names, self.n_dof = model.dof_names, model.state_names, model.n_dof
        self.params, self.law, self.vehicle = model.params, model.law, model.vehicle

    def state_matrix(self, V):
        return self.m.state_matrix(V)

    def modal_masses(self):
        return self.m.modal_masses()

    def replace(self, **changes):
        raise NotImplementedError


def _largest_real(system, V):
    return np.linalg.eigvals(system.state_matrix(V)).real.max()


@pytest.fixture(scope="module")
def missing_grids(car):
    """The grid sizes from 12 to 24 points (over 1 to 200 m/s) whose points all miss the window: a rule, not
    a hand-picked list (6 of the 13 miss it: 12, 14, 16, 18, 20, 22)."""
    lo, hi, _ = _dense_onset(car)
    out = []
    for n in range(12, 25):
        grid = np.geomspace(*RANGE, n)
        first = grid[np.argmax([_largest_real(car, v) >= 0.0 for v in grid])]
        if first > 2.0 * hi:
            out.append(n)
    assert len(out) >= 3  # the premise: grids that would report bogie hunting, far above the window
    return out


@pytest.mark.parametrize("path", ["model", "state_matrix"])
def test_the_search_finds_a_window_between_grid_points(car, missing_grids, path, monkeypatch):
    lo, hi, _ = _dense_onset(car)
    system = car if path == "model" else _Opaque(car)
    found = [critical_speed(system, speed_range=RANGE, grid_points=n).speed_m_s for n in missing_grids]
    for V in found:
        assert lo <= V <= hi
        assert abs(_largest_real(car, V)) < 1e-6
    assert np.ptp(found) < 1e-6 * hi  # every grid gives the same onset
    # mutation: without the probe between grid points the search misses the window on every such grid
    monkeypatch.setattr(cs_mod, "_window_probe", lambda *a, **k: None)
    for n in missing_grids:
        assert critical_speed(system, speed_range=RANGE, grid_points=n).speed_m_s > 2.0 * hi


def test_the_stacked_search_finds_the_window(car, missing_grids):
    """critical_speeds (the maps' path) finds it too."""
    lo, hi, _ = _dense_onset(car)
    for n in missing_grids:
        V = critical_speeds([car], speed_range=RANGE, grid_points=n)[0]
        assert lo <= V <= hi


def test_a_monotone_growth_rate_costs_no_probe(monkeypatch):
    """The truck on the cone: the probe is never run (its numbers and costs stay those of the grid)."""
    calls = []
    orig = cs_mod._window_probe

    def spy(g, speeds, values):
        out = orig(lambda V: calls.append(V) or g(V), speeds, values)
        return out

    monkeypatch.setattr(cs_mod, "_window_probe", spy)
    r = critical_speed(VehicleModel(), speed_range=RANGE)
    assert r.speed_m_s > 0 and calls == []
