"""The MuJoCo twin on wheel and rail profiles (issue 20, item 3): its own placement, online search and forces.

Every expectation comes from outside the code under test: a brute-force
search of the same geometry written here (numpy on the section's grids),
the rigid search of railhunt.wheel_rail.geometry (a test-only comparison:
the callback never calls it), closed forms (statics, symmetry, energy), the
EN 15302 equivalent conicity of ``railhunt contact`` through Klingel's
formula, the cone twin, and the other backend.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from railhunt.errors import RailhuntError  # noqa: E402
from railhunt.mujoco_twin import profile_search as ps  # noqa: E402
from railhunt.mujoco_twin import profile_setup  # noqa: E402
from railhunt.mujoco_twin.model import _section, _section_keys  # noqa: E402
from railhunt.mujoco_twin.profile_layout import SLOTS  # noqa: E402
from railhunt.parameters import load  # noqa: E402
from railhunt.profiles import hermite_eval  # noqa: E402
from railhunt.vehicles import load_vehicle  # noqa: E402
from railhunt.wheel_rail.contact_setup import ContactSetup  # noqa: E402

P = load()
W_HALF = 0.5 * P["W"]


def section(setup=None):
    setup = ContactSetup() if setup is None else setup
    sec, info = _section(setup, *_section_keys(P), 2)
    return np.array(sec), info


def grid(b, name):
    g = SLOTS[name]
    y0, h, n, off = b[g], b[g + 1], int(b[g + 2]), int(b[g + 3])
    return y0, h, b[off:off + n], b[off + n:off + 2 * n], b[off + 2 * n:off + 3 * n]


def pose(Y, Z, psi, phi, h0):
    """The wheelset body's pose as MuJoCo builds it (joints Y, psi, Z, phi): centre and axle ``R_z(psi) R_x(phi) y``."""
    e = np.array([-math.sin(psi) * math.cos(phi), math.cos(psi) * math.cos(phi), math.sin(phi)])
    return np.array([0.0, Y, h0 + Z]), e


def brute_region(b, centre, e, sigma, lo, hi, du=1e-5, theta=0.02, n_theta=401):
    """Least vertical gap of wheel ``sigma`` over ``[lo, hi]`` on a dense (u, theta) grid: ``(gap, u)``.

    The test's own geometry: the wheel's circles about the axle ``e`` through the centre, the rail of the
    section's pair-frame grid, both evaluated with railhunt.profiles.hermite_eval.
    """
    wy0, wh, wz, wdz, wd2 = grid(b, "wheel_grid")
    ry0, rh, rz, rdz, rd2 = grid(b, "rail_grid")
    down = np.array([0.0, 0.0, -1.0])
    d1 = down - np.dot(down, e) * e
    d1 /= np.linalg.norm(d1)
    d2 = np.cross(e, d1)
    u = np.arange(lo, hi + 0.5 * du, du)
    u = np.unique(np.concatenate([u[(u >= lo) & (u <= hi)], [lo, hi]]))  # the region's ends belong to it
    r = b[SLOTS["wheel_radius"]] - hermite_eval(u, wy0, wh, wz, wdz, wd2)[0]
    th = np.linspace(-theta, theta, n_theta)
    best = (np.inf, np.nan)
    for k in range(0, u.size, 500):
        uu, rr = u[k:k + 500, None], r[k:k + 500, None]
        off = sigma * (b[SLOTS["tape_offset"]] + uu)
        w = [centre[i] + off * e[i] + rr * (np.cos(th) * d1[i] + np.sin(th) * d2[i]) for i in range(3)]
        Z = hermite_eval(sigma * w[1], ry0, rh, rz, rdz, rd2)[0]
        g = w[2] - Z
        j = np.nanargmin(np.where(np.isnan(g), np.inf, g))
        gj = g.flat[j]
        if gj < best[0]:
            best = (float(gj), float(uu.flat[j // th.size]))
    return best


def twin_region(b, centre, e, sigma, lo, hi):
    cand = np.zeros(ps.N_SCRATCH)
    out = np.zeros(ps.N_OUT)
    Pq = (*centre, *e, *ps.pose_axes(*e))
    ps.region_search(b, 0, Pq, sigma, 0.0, 0.0, lo, hi, ps.BIG, cand, out, 0)
    return out


# --------------------------------------------------------------------------- the online search
@pytest.mark.parametrize("seed", [1, 2])
def test_search_against_dense_brute_force(seed):
    """Random poses (shift, height, yaw, roll): each region's least gap as the dense search finds it.

    The dense grid's own error is its step's: 0.01 mm in u (the gap grows as G'' du^2 / 8, G'' up to ~1e4 1/m
    at the flange), 1e-4 rad in theta. The twin's search must never be above it, and at most that below.
    """
    b, info = section()
    rng = np.random.default_rng(seed)
    u_tip, u_field = b[SLOTS["wheel_grid"]], b[SLOTS["wheel_grid"]] + b[SLOTS["wheel_grid"] + 1] * (
        b[SLOTS["wheel_grid"] + 2] - 1)
    regions = ((info.s_star, u_field), (u_tip, info.s_star))
    for _ in range(4):
        Y = rng.uniform(-6.5e-3, 6.5e-3)
        centre, e = pose(Y, rng.uniform(-5e-4, 5e-4), rng.uniform(-4e-3, 4e-3), rng.uniform(-3e-3, 3e-3), info.h0)
        for sigma in (-1.0, 1.0):
            for lo, hi in regions:
                out = twin_region(b, centre, e, sigma, lo, hi)
                g_b, u_b = brute_region(b, centre, e, sigma, lo, hi)
                if not np.isfinite(g_b):
                    assert out[0] >= ps.BIG
                    continue
                assert out[ps.OUT["refined"]] == 1.0
                assert out[0] <= g_b + 1e-12, (Y, sigma, lo, out[0], g_b)
                assert g_b - out[0] < 3e-7, (Y, sigma, lo, out[0], g_b, out[1], u_b)


def test_search_converges_and_its_coarse_scan_misses_nothing():
    """The same least gaps with a coarse scan ten times finer (every node): the candidates of the 1 mm scan hold
    the minimum (to the refinement's tolerance); and the Newton iteration ends within a few steps."""
    b, info = section()
    fine = b.copy()
    fine[SLOTS["coarse"]] = 1.0
    rng = np.random.default_rng(7)
    cand = np.zeros(ps.N_SCRATCH)
    out = np.zeros(2 * ps.N_OUT)
    out_f = np.zeros(2 * ps.N_OUT)
    iters = []
    for _ in range(60):
        centre, e = pose(rng.uniform(-6.8e-3, 6.8e-3), rng.uniform(-8e-4, 3e-4), rng.uniform(-5e-3, 5e-3),
                         rng.uniform(-4e-3, 4e-3), info.h0)
        Pq = (*centre, *e, *ps.pose_axes(*e))
        for sigma in (-1.0, 1.0):
            ps.wheel_search(b, 0, Pq, sigma, 0.0, 0.0, ps.BIG, cand, out)
            ps.wheel_search(fine, 0, Pq, sigma, 0.0, 0.0, ps.BIG, cand, out_f)
            for k in (0, ps.N_OUT):
                if out_f[k] < ps.BIG:
                    assert out[k] == pytest.approx(out_f[k], abs=1e-12)
                    if out[k + ps.OUT["at_end"]] == 0.0:
                        iters.append(out[k + ps.OUT["iterations"]])
    assert len(iters) > 100
    # from the coarse parabola's vertex to 1e-13 m: Newton's few steps; a bisected bracket where the gap's
    # curvature jumps (the ends of the flange's straight flank) takes longer, never the iteration cap
    assert np.quantile(iters, 0.98) <= 6
    assert max(iters) < ps._MAXIT


# --------------------------------------------------------------------------- the twin's placement and rigid search
def _jump_free(u, width=5):
    """Shifts away (``width`` samples) from any jump of a contact position of more than 0.5 mm."""
    jump = np.flatnonzero(np.abs(np.diff(u)) > 5e-4)
    ok = np.ones(u.size, bool)
    for j in jump:
        ok[max(0, j - width):j + width + 2] = False
    return ok


def geometry_agreement(info):
    """The twin's rigid sweep against railhunt.wheel_rail.geometry at the same shifts (roll solved): the largest
    differences of contact position, roll, rolling radius and contact slope on the tread and flange root (away
    from jumps; the flange's straight flank, where the contact position is ill-conditioned, left out)."""
    sw = info.sweep
    g = info.setup.geometry()
    f = g.functions(-sw["Y"])  # the geometry's y points to the right: y = -Y
    # the flange's straight flank on either wheel makes the roll (both wheels touch) ill-conditioned
    flank = (np.abs(np.tan(f.gamma_right)) > 1.5) | (np.abs(np.tan(f.gamma_left)) > 1.5) | (np.abs(sw["tan_gamma"]) > 1.5)
    ok = _jump_free(sw["u"]) & _jump_free(f.wheel_contact_right) & _jump_free(f.wheel_contact_left) & ~flank
    return {"u": float(np.max(np.abs(sw["u"] - f.wheel_contact_right)[ok])),
            "roll": float(np.max(np.abs(sw["roll"] + f.roll)[ok])),
            "radius": float(np.max(np.abs(sw["r_right"] - f.r_right)[ok])),
            "tan_gamma": float(np.max(np.abs(sw["tan_gamma"] - np.tan(f.gamma_right))[ok])),
            "median_u": float(np.median(np.abs(sw["u"] - f.wheel_contact_right))),
            "centred_radius": abs(info.r_c0 - float(g.centred.r_right[0])),
            "centred_u": abs(info.u0 - float(g.centred.wheel_contact_right[0])),
            "shifts": int(ok.sum())}


#: Agreement with the geometry package (measured: at 1:40 the median contact position agrees to 4e-12 m, the
#: largest difference 6e-9 m; at 1:20 the S1002 tread on the R80 arc is nearly conformal, so the contact position
#: amplifies the two implementations' interpolation differences: median 1.7e-8 m, largest 4e-6 m). A rail turned
#: the wrong way moves the contact by more than 0.1 mm (the mutation test below).
GEOMETRY_TOLERANCE = {1 / 40: {"median_u": 1e-10, "u": 1e-7, "roll": 1e-9, "radius": 1e-8, "tan_gamma": 1e-6,
                               "centred_radius": 1e-12, "centred_u": 1e-10},
                      1 / 20: {"median_u": 1e-7, "u": 1e-5, "roll": 1e-7, "radius": 1e-6, "tan_gamma": 1e-4,
                               "centred_radius": 1e-9, "centred_u": 1e-7}}


@pytest.mark.parametrize("inclination", [1 / 40, 1 / 20])
def test_placement_and_search_against_the_geometry_package(inclination):
    """Centred yaw, rigid roll: the twin's own placement and search give the geometry package's contact."""
    _b, info = section(ContactSetup(inclination=inclination))
    a = geometry_agreement(info)
    assert a["shifts"] > 800
    for key, tol in GEOMETRY_TOLERANCE[inclination].items():
        assert a[key] < tol, (key, a)


def test_wrong_inclination_in_the_twin_is_caught(monkeypatch):
    """Mutation: the twin's placement turns the rail the wrong way (1/40 away from the track centre): its
    contact no longer agrees with the geometry package's, and the tangent conicity moves."""
    setup = ContactSetup(inclination=1 / 40).resolved(P["r_0"])
    _b, good = section(setup)
    original = profile_setup.placement

    class Flipped:
        def __init__(self, s):
            self.__dict__.update({k: getattr(s, k) for k in ("gauge", "flange_back", "wheel_radius")})
            self.inclination = -s.inclination

    monkeypatch.setattr(profile_setup, "placement", lambda s, w, r: original(Flipped(s), w, r))
    _b2, bad = profile_setup.profile_section(setup, P, 2)
    monkeypatch.undo()
    a = geometry_agreement(bad)
    assert a["median_u"] > 1e-4 and a["centred_u"] > 1e-4  # the comparison of the test above fails
    assert abs(bad.conicity / good.conicity - 1.0) > 0.1


def test_tangent_conicity_against_the_geometry_package():
    """The twin's own tangent conicity (``d(r_L - r_R)/dY / 2`` at the centre, its rigid search) against the
    geometry package's rolling radius difference at the same shifts."""
    for inc in (1 / 40, 1 / 20):
        setup = ContactSetup(inclination=inc).resolved(P["r_0"])
        _b, info = section(setup)
        eps = 1e-5
        f = setup.geometry().functions(np.array([-eps, eps]))
        lam = (f.delta_r[1] - f.delta_r[0]) / (4 * eps)
        assert info.conicity == pytest.approx(lam, rel=1e-5)


# --------------------------------------------------------------------------- the twin on profiles
VEHICLE = load_vehicle("truck").with_contact(ContactSetup())


@pytest.fixture(scope="module")
def model():
    from railhunt.mujoco_twin import build_model

    return build_model(P, vehicle=VEHICLE)


def _state(m, speed, q=None, qd=None):
    from railhunt.mujoco_twin.simulate import state_to_data

    d = mujoco.MjData(m)
    x = np.zeros(24)
    if q is not None:
        x[:12] = q
    if qd is not None:
        x[12:] = qd
    state_to_data(m, d, x, speed, VEHICLE)
    return d


def test_statics_each_wheel_carries_half_the_axle_load(model):
    """Centred at Z = 0: each wheel's tread contact has zero gap and carries W/2 vertically (N_n cos(gamma) = W/2),
    the flange regions nothing; with the creep forces off, the generalised wheel-rail forces vanish."""
    from railhunt.mujoco_twin import WheelRailCallback
    from railhunt.mujoco_twin.profile_callback import profile_contacts
    from railhunt.wheel_rail import ScaledKalker

    d = _state(model, 20.0)
    mujoco.mj_forward(model, d)
    rows = profile_contacts(model, d)
    tread = [r for r in rows if r["region"] == 0]
    assert len(tread) == 4
    for r in tread:
        assert abs(r["gap"]) < 1e-12
        assert r["N_n"] * math.cos(r["gamma"]) == pytest.approx(W_HALF, rel=1e-9)
    assert all(r["N"] == 0.0 for r in rows if r["region"] == 1)
    cb = WheelRailCallback(model, 20.0, law=ScaledKalker(0.0), backend="python")
    Q = cb.forces(d.qpos.copy(), d.qvel.copy())
    assert np.max(np.abs(Q)) < 1e-6 * P["W"]


@pytest.mark.parametrize("law_name", ["linear", "she", "polach"])
def test_backends_give_the_same_forces(model, law_name):
    """The compiled and the Python callback at random states (the Python one runs the law object on the
    contact's mapping): the same generalised forces to 1e-12."""
    from railhunt.mujoco_twin import WheelRailCallback
    from railhunt.wheel_rail import creep_law

    law = creep_law(law_name)
    rng = np.random.default_rng(3)
    for _ in range(4):
        q = np.zeros(12)
        qd = np.zeros(12)
        for j, name in enumerate(VEHICLE.dof_names):
            scale = {"Y": 4e-3, "psi": 3e-3, "Z": 3e-4, "phi": 2e-3}[name.split("_")[0]]
            q[j] = rng.uniform(-scale, scale)
            qd[j] = rng.uniform(-10 * scale, 10 * scale)
        d = _state(model, 25.0, q, qd)
        F = {}
        for backend in ("python", "numba"):
            F[backend] = WheelRailCallback(model, 25.0, law=law, backend=backend).forces(d.qpos.copy(), d.qvel.copy())
        assert np.max(np.abs(F["python"])) > 1e3
        np.testing.assert_allclose(F["numba"], F["python"], rtol=1e-12, atol=1e-12 * P["W"])


def test_backends_give_the_same_run(model):
    """50 steps of both backends: the same trajectory to the rounding of the two arithmetic orders (1e-10 of
    each signal's range; the forces agree to 1e-12, the test above)."""
    from railhunt.mujoco_twin import simulate_mujoco

    x0 = np.zeros(24)
    x0[4] = 3e-3
    r = {b: simulate_mujoco(P, 20.0, 0.05, 1e-3, x0, model=model, vehicle=VEHICLE, callback=b)
         for b in ("python", "numba")}
    scale = np.max(np.abs(r["python"].states), axis=0)
    assert np.all(np.abs(r["numba"].states - r["python"].states) <= 1e-10 * scale + 1e-300)
    assert r["numba"].info["contact"]["s_star_mm"] == pytest.approx(-23.13, abs=0.05)


def test_mirrored_start_gives_the_mirrored_run():
    """Y -> -Y, psi -> -psi, phi -> -phi (Z unchanged): the profiles, the placement and the search are mirror
    symmetric, the spinning axles' gyroscopic terms too. (On the exact-linear suspension: the geometric
    variant's spatial tendons run from body a's site to body b's along the element's axis on both sides, so
    their second-order geometry is not the mirror image, about 1e-2 of the forces at mm displacements, on the
    cone too.)"""
    from railhunt.mujoco_twin import build_model, simulate_mujoco

    model = build_model(P, vehicle=VEHICLE, variant="linear")
    names = VEHICLE.state_names
    x0 = np.zeros(24)
    x0[names.index("Y_w1")] = 3e-3
    x0[names.index("psi_w1")] = 1e-3
    x0[names.index("phi_t")] = 2e-4
    flip = np.array([-1.0 if n.split("_")[0] in ("Y", "psi", "phi", "Yd", "psid", "phid") else 1.0 for n in names])
    a = simulate_mujoco(P, 20.0, 1.0, 1e-3, x0, model=model, vehicle=VEHICLE)
    b = simulate_mujoco(P, 20.0, 1.0, 1e-3, flip * x0, model=model, vehicle=VEHICLE)
    scale = np.max(np.abs(a.states), axis=0) + 1e-30
    assert np.max(np.abs(b.states - flip * a.states) / scale) < 1e-8
    assert np.max(np.abs(a["Y_w1"])) > 1e-3  # it moved


def test_derailment_stops_the_run_in_one_line(model):
    """A wheelset started beyond the flange's steepest part (the twin's range ends at 6.73 mm on S1002/60E1 at
    1:40): the run stops naming the wheelset, its Y and the time."""
    from railhunt.mujoco_twin import simulate_mujoco

    _b, info = section()
    x0 = np.zeros(24)
    x0[4] = info.y_max + 1e-3
    with pytest.raises(RailhuntError, match=r"^wheelset w1 at Y = 7\.\d+ mm at t = 0\.00\d s: beyond the flange's "
                                            r"contact \(derailment"):
        simulate_mujoco(P, 20.0, 0.2, 1e-3, x0, model=model, vehicle=VEHICLE)
    x0[4] = info.y_max - 1e-3  # inside the range: runs
    r = simulate_mujoco(P, 20.0, 0.05, 1e-3, x0, model=model, vehicle=VEHICLE)
    assert r.t[-1] == pytest.approx(0.05)


def test_twin_system_on_profiles():
    from railhunt.mujoco_twin import TwinSystem

    with pytest.raises(RailhuntError, match="give --amplitude-mm 0"):
        TwinSystem(P, vehicle=VEHICLE, amplitude_m=0.003)
    s = TwinSystem(P, vehicle=VEHICLE, amplitude_m=0.0)
    _b, info = section()
    assert s.equivalent_conicity == info.conicity
    assert s.profile_info.s_star == info.s_star
    A = s.state_matrix(20.0)
    assert A.shape == (24, 24) and np.all(np.isfinite(A))


# --------------------------------------------------------------------------- independent paths
FREE_WHEELSET = """[vehicle]
name = "freewheelset"
description = "one wheelset without suspension: its kinematic oscillation"
parameters = "table_b1_checked"

[[wheelsets]]
name = "w1"
position = 0
body = "ground"
"""


def _wavelength(r, V):
    """Wavelength [m] (mean of the half periods between zero crossings) and mean amplitude [m] of ``Y_w1``."""
    Y, t = r["Y_w1"], r.t
    k = np.flatnonzero(np.diff(np.sign(Y)) != 0)
    tz = t[k] - Y[k] * (t[k + 1] - t[k]) / (Y[k + 1] - Y[k])
    peaks = [np.max(np.abs(Y[k[i]:k[i + 1] + 1])) for i in range(len(k) - 1)]
    return 2.0 * V * float(np.mean(np.diff(tz))), float(np.mean(peaks))


def _klingel_run(tmp_path, setup):
    """The free wheelset of the twin at 5 m/s from Y = 3 mm, and EN 15302's wavelength at its amplitude."""
    from railhunt.mujoco_twin import build_model, simulate_mujoco
    from railhunt.mujoco_twin.model import profile_info
    from railhunt.wheel_rail.geometry.equivalent_conicity import equivalent_conicity

    path = tmp_path / "free.toml"
    path.write_text(FREE_WHEELSET)
    # a contact stiff enough that its static penetration (W / (2 K_tz) = 78 um) stays below the gap variation of
    # the conformal S1002/60E1 tread band (see the module's note below); the damping ratio kept (C ~ sqrt(K))
    p = P.replace(K_tz=1e9, C_tz=P["C_tz"] * math.sqrt(10.0))
    veh = load_vehicle(str(path)).with_contact(setup)
    V, dt = 5.0, 2e-4
    # Klingel's motion is pure rolling of a torque-free wheelset: its spin follows the mean rolling radius of the
    # two wheels, which S1002 moves at 3 mm; the twin's default on profiles holds the spin at V / r_c0 (the
    # reference's model), which makes the wavelength 5 % longer (7.78 m against 7.39 m)
    m = build_model(p, vehicle=veh, dt=dt, axle_spin="free")
    info = profile_info(p, veh)
    x0 = np.zeros(8)  # released at Y = 3 mm, resting on both rails (the twin's own rigid height and roll there)
    k = int(np.argmin(np.abs(info.sweep["Y"] - 3e-3)))
    x0[0], x0[2], x0[3] = info.sweep["Y"][k], info.sweep["height"][k] - info.h0, info.sweep["roll"][k]
    r = simulate_mujoco(p, V, 6.0, dt, x0, model=m, vehicle=veh, record_every=5)
    L, amp = _wavelength(r, V)
    y = np.arange(-6e-3, 6e-3 + 1e-9, 1e-5)
    f = setup.resolved(P["r_0"]).geometry().functions(y)  # railhunt contact's path: the rigid search, EN 15302
    e = 2.0 * (info.placement.tape_offset + info.u0)  # the distance between the centred contacts
    en = equivalent_conicity(y, f.delta_r, amplitudes=[amp], e=e, r0=info.r_c0)
    return L, float(en.wavelength[0]), amp


def test_klingel_wavelength_against_en15302(tmp_path, monkeypatch):
    """The free wheelset of the twin at low speed follows the kinematic oscillation: its wavelength is
    Klingel's for the EN 15302 equivalent conicity of the same pair at the same amplitude (railhunt contact's
    rigid search, an independent path), within 2 % (measured 0.6 %). Mutation: the twin's rail turned the
    wrong way (1/40 away from the track centre) moves it by more than 5 %."""
    setup = ContactSetup()
    L, L_en, amp = _klingel_run(tmp_path, setup)
    assert 1.5e-3 < amp < 3.5e-3
    assert L == pytest.approx(L_en, rel=0.02)
    original = profile_setup.placement

    class Flipped:
        def __init__(self, s):
            self.__dict__.update({k: getattr(s, k) for k in ("gauge", "flange_back", "wheel_radius")})
            self.inclination = -s.inclination

    _section.cache_clear()
    monkeypatch.setattr(profile_setup, "placement", lambda s, w, r: original(Flipped(s), w, r))
    try:
        L_bad, L_en_bad, _amp = _klingel_run(tmp_path, setup)
    finally:
        monkeypatch.undo()
        _section.cache_clear()
    assert abs(L_bad / L_en_bad - 1.0) > 0.05


def _cone_pair(monkeypatch, slope, R):
    """A flangeless cone of ``slope`` on a rail head of crown radius ``R`` [m], placed so that the contacts lie
    at ``+-a``: the tape circles at ``a`` (``flange_back = 2 (a - 70 mm)``), the rails' gauge faces (14 mm below
    the top of the circle) where the cone's contact point on the crown, ``R slope / sqrt(1 + slope^2)`` inboard of
    the top, lies at ``a``."""
    from railhunt.profiles.generators import BUILTIN, circular_rail, conical_wheel

    monkeypatch.setitem(BUILTIN["wheel"], f"cone{slope}", lambda: conical_wheel(slope))
    monkeypatch.setitem(BUILTIN["rail"], f"round{R}", lambda: circular_rail(R))
    a = P["a"]
    y_gauge = math.sqrt(R**2 - (R - 0.014) ** 2)
    gauge = 2.0 * (a + R * slope / math.sqrt(1.0 + slope**2) - y_gauge)
    return ContactSetup(wheel=f"cone{slope}", rail=f"round{R}", inclination=0.0, gauge=gauge,
                        flange_back=2.0 * (a - 0.070))


def test_cone_limit(monkeypatch):
    """A cone of slope 0.05 on a round rail head, both twins with the same constant creep coefficients (so that
    only the contact geometry differs): the eigenvalues of the profile twin tend to the cone twin's as the
    crown radius falls towards the cone model's knife edge, at first order in R (the contact moves on the
    crown by R times the roll), measured, with its order asserted.

    (As the crown radius grows the contact wanders over the crown with the roll and the knife-edge cone is left
    behind: the limit is R -> 0, not R -> infinity.)"""
    from railhunt.mujoco_twin import TwinSystem
    from railhunt.wheel_rail import LinearCreep

    slope = 0.05
    law = LinearCreep(P["f_33"], P["f_11"], 0.0, 0.0, 0.0)
    cone = TwinSystem(P.replace(conicity=slope), law=law)
    lam_c = np.linalg.eigvals(cone.state_matrix(30.0))
    radii = (0.01, 0.02, 0.04)
    diff = []
    for R in radii:
        s = TwinSystem(P, law=law, vehicle=load_vehicle("truck").with_contact(_cone_pair(monkeypatch, slope, R)))
        assert s.profile_info.s_star is None  # a cone: the contact moves continuously, one region
        lam = np.linalg.eigvals(s.state_matrix(30.0))
        lead = lam[np.argsort(-lam.real)][:6]
        diff.append(max(np.min(np.abs(lam_c - x)) / abs(x) for x in lead))
    order = np.polyfit(np.log(radii), np.log(diff), 1)[0]
    assert 0.8 < order < 1.2, diff
    assert diff[0] < 5e-4, diff


def test_energy_is_conserved_without_creep_and_damping(tmp_path, monkeypatch):
    """C_tz = 0 and no creep forces: the free wheelset released at Y = 2 mm keeps its energy (kinetic, the
    contacts' elastic energy K_tz d^2 / 2, the axle load's W z) to the integrator's order: RK4's, measured by
    halving the step. (The normal force is the gradient of that elastic energy because the contact is the least
    gap: the envelope theorem.) On a pair whose contact moves smoothly, a cone on a round head: where the contact
    jumps (S1002 on 60E1) the force's gradient jumps with it, and RK4 keeps only second order across it
    (measured: the energy error falls 7 times, not 16, when the step halves)."""
    from railhunt.mujoco_twin import WheelRailCallback, build_model
    from railhunt.mujoco_twin.profile_callback import profile_contacts
    from railhunt.mujoco_twin.simulate import state_to_data
    from railhunt.wheel_rail import ScaledKalker

    path = tmp_path / "free.toml"
    path.write_text(FREE_WHEELSET)
    p = P.replace(C_tz=0.0)
    veh = load_vehicle(str(path)).with_contact(_cone_pair(monkeypatch, 0.05, 0.02))
    drift = []
    for dt in (2e-4, 1e-4):
        # the free axle: a held spin is a drive that does work (and its armature's kinetic energy swamps the rest)
        m = build_model(p, vehicle=veh, dt=dt, axle_spin="free")
        m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
        d = mujoco.MjData(m)
        x0 = np.zeros(8)
        x0[0] = 2e-3
        state_to_data(m, d, x0, 10.0, veh)
        body = m.body("wheelset1").id

        def energy():
            mujoco.mj_forward(m, d)
            rows = profile_contacts(m, d)
            Uc = sum(0.5 * p["K_tz"] * max(0.5 * p["W"] / p["K_tz"] - r["gap"], 0.0) ** 2 for r in rows)
            return float(d.energy[0] + d.energy[1]) + Uc + p["W"] * float(d.xpos[body, 2] - m.body_pos[body, 2])

        cb = WheelRailCallback(m, 10.0, law=ScaledKalker(0.0), backend="python")
        E0 = energy()
        E = [E0]
        with cb.installed():
            for _ in range(10):
                mujoco.mj_step(m, d, nstep=int(round(0.005 / dt)))
                E.append(energy())
        swing = 0.5 * p["m_w"] * float(np.max(np.abs(d.qvel[:4]))) ** 2  # a scale of the energy exchanged
        assert swing > 0.0
        drift.append(max(abs(e - E0) for e in E) / max(abs(E0 - energy()), swing, 1.0))
    assert drift[0] < 1e-6
    assert drift[0] / drift[1] > 8.0  # fourth order: 16 when the step halves


# --------------------------------------------------------------------------- the command line
PROFILE_ARGS = ["--wheel", "S1002", "--rail", "60E1"]


def test_cli_simulate_on_profiles_reads_back(tmp_path, capsys):
    import pandas as pd

    from railhunt.cli import main

    out = tmp_path / "run.csv"
    assert main(["simulate", "--engine", "mujoco", *PROFILE_ARGS, "--speed-kmh", "72", "--duration", "0.3",
                 "--initial", "Y_w1=0.003", "--out", str(out)]) == 0
    df = pd.read_csv(out, comment="#")
    assert df["Y_w1"].iloc[0] == pytest.approx(0.003)
    assert len(df) == 301 and df["t"].iloc[-1] == pytest.approx(0.3)
    assert np.all(np.isfinite(df.to_numpy())) and 0 < np.max(np.abs(df["Y_w1"].iloc[1:])) <= 0.0031


def test_cli_critical_speed_on_profiles(capsys):
    """The JSON's equivalent conicity is the twin's own tangent conicity: against railhunt contact's (the
    geometry package's rigid search, the vehicle's wheel radius), and the region split is reported."""
    import json

    from railhunt.cli import main

    assert main(["critical-speed", "--engine", "mujoco", *PROFILE_ARGS, "--amplitude-mm", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert main(["contact", *PROFILE_ARGS, "--wheel-radius-mm", str(1e3 * P["r_0"]), "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert d["amplitude_mm"] == 0.0 and d["contact"]["wheel"] == "S1002"
    y, dr = np.array(c["functions"]["y_mm"]), np.array(c["functions"]["delta_r_mm"])
    k = int(np.argmin(np.abs(y)))
    tangent = (dr[k + 1] - dr[k - 1]) / (y[k + 1] - y[k - 1]) / 2.0  # delta_r'(0) / 2 from contact's own table
    assert y[k] == 0.0 and d["equivalent_conicity"] == pytest.approx(tangent, rel=0.01)
    assert d["contact_model"]["regions"] == 2 and d["contact_model"]["s_star_mm"] == pytest.approx(-23.13, abs=0.05)
    assert 15.0 < d["critical_speed_m_s"] < 60.0


@pytest.mark.parametrize("argv, message", [
    (["critical-speed", "--engine", "mujoco", *PROFILE_ARGS], "give --amplitude-mm 0"),
    (["simulate", "--engine", "mujoco", *PROFILE_ARGS, "--speed-kmh", "72", "--duration", "0.2",
      "--initial", "Y_w1=0.008"], "wheelset w1 at Y = 8.0"),
])
def test_cli_refusals_on_profiles_one_line(tmp_path, capsys, argv, message):
    from railhunt.cli import main

    out = tmp_path / "x.csv"
    extra = ["--out", str(out)] if argv[0] == "simulate" else []
    assert main([*argv, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("railhunt: error: ") and message in err[0]
    assert not out.exists()


def test_refine_margin_covers_the_coarse_estimates():
    """Each coarse candidate's parabola estimate lies within half the refinement margin of the least gap its
    refinement finds (random poses over the whole range, both wheels and regions): a candidate that could hold a
    region's least gap is always refined."""
    from railhunt.mujoco_twin.profile_fast import compiled_search
    from railhunt.mujoco_twin.profile_layout import REFINE_MARGIN

    S = compiled_search()
    b, info = section()
    rng = np.random.default_rng(11)
    cand = np.zeros(ps.N_SCRATCH)
    out = np.zeros(ps.N_OUT)
    tmp = np.zeros(ps.N_OUT)
    u_tip = b[SLOTS["wheel_grid"]]
    u_field = u_tip + b[SLOTS["wheel_grid"] + 1] * (b[SLOTS["wheel_grid"] + 2] - 1)
    worst, count = 0.0, 0
    for _ in range(300):
        centre, e = pose(rng.uniform(-6.8e-3, 6.8e-3), rng.uniform(-8e-4, 3e-4), rng.uniform(-5e-3, 5e-3),
                         rng.uniform(-4e-3, 4e-3), info.h0)
        Pq = (*centre, *e, *ps.pose_axes(*e))
        for sigma in (-1.0, 1.0):
            for lo, hi in ((info.s_star, u_field), (u_tip, info.s_star)):
                cand[:] = ps.BIG
                S.region_search(b, 0, Pq, sigma, 0.0, 0.0, lo, hi, ps.BIG, cand, out, 0)
                for j in range(3):
                    if cand[5 * j] >= ps.BIG:
                        continue
                    S.refine(b, 0, Pq, sigma, 0.0, 0.0, lo, hi, cand[5 * j + 2], cand[5 * j + 3], cand[5 * j + 1],
                             cand[5 * j + 4], tmp, 0)
                    if tmp[0] < ps.BIG and abs(tmp[1] - cand[5 * j + 1]) < 1e-3:  # refined to its own minimum
                        worst = max(worst, abs(cand[5 * j] - tmp[0]))
                        count += 1
    assert count > 1000
    assert worst < 0.5 * REFINE_MARGIN, worst


def test_batch_runs_on_profiles_equal_single_runs(model):
    """mujoco.rollout on two threads with the compiled profile callback (stateless: each thread's data): every
    run equals simulate_mujoco bit for bit."""
    from railhunt.mujoco_twin import simulate_batch_mujoco, simulate_mujoco

    x0s = np.zeros((3, 24))
    x0s[:, 4] = (1e-3, 2e-3, -3e-3)
    runs = simulate_batch_mujoco(P, 20.0, 0.1, 1e-3, x0s, nthread=2, vehicle=VEHICLE)
    for x0, r in zip(x0s, runs):
        single = simulate_mujoco(P, 20.0, 0.1, 1e-3, x0, model=model, vehicle=VEHICLE)
        assert np.array_equal(r.states, single.states)


# --------------------------------------------------------------------------- the twin's steps method
def test_steps_method_of_the_twin_against_the_reference_on_the_cone():
    """The twin's nonlinear critical speed by the steps method (the reference's procedure and criterion, run on
    MuJoCo) against the reference model's, on the cone where both are established: the same speed to the
    method's resolution (measured 0.2 %; the issue's target between the engines on profiles: 3 %)."""
    from railhunt.analysis import critical_speed
    from railhunt.analysis.bifurcation import steps_method
    from railhunt.model import VehicleModel
    from railhunt.mujoco_twin import steps_method_mujoco

    vcr = critical_speed(P).speed_m_s
    rng = (0.7 * vcr, 1.1 * vcr)
    ref = steps_method(VehicleModel(P), rng)
    twin = steps_method_mujoco(P, rng)
    assert ref.critical_speed_m_s is not None and twin.critical_speed_m_s is not None
    assert twin.critical_speed_m_s == pytest.approx(ref.critical_speed_m_s, rel=0.01)
    assert twin.settings["engine"] == "mujoco" and twin.detail["amplitude_m"][0] > 5e-3


# --------------------------------------------------------------------------- renders on profiles
def test_render_draws_the_twins_contact_points(model):
    """The markers a render on profiles adds (a sphere and a pin per loaded contact) sit, with no exaggeration,
    at the twin's own contact points of the same state (its callback's search in the twin model), read back
    from the scene's geoms."""
    from railhunt.mujoco_twin.profile_callback import profile_contacts
    from railhunt.render.core import _ContactMarkers
    from railhunt.render.scene import ScenePoser, load_scene

    scene_model = load_scene(P, VEHICLE)
    poser = ScenePoser(scene_model, 1.0, VEHICLE.dof_names)
    q = np.zeros(12)
    q[VEHICLE.dof_names.index("Y_w1")] = -3e-3
    q[VEHICLE.dof_names.index("psi_w1")] = 2e-3
    poser.pose(q, 0.0)
    scn = mujoco.MjvScene(scene_model, maxgeom=2000)
    mujoco.mjv_updateScene(scene_model, poser.data, mujoco.MjvOption(), None, mujoco.MjvCamera(),
                           int(mujoco.mjtCatBit.mjCAT_ALL), scn)
    n0 = scn.ngeom
    _ContactMarkers(P, VEHICLE, scene_model).add(scn, poser.data, q)
    spheres = [scn.geoms[i] for i in range(n0, scn.ngeom) if scn.geoms[i].type == mujoco.mjtGeom.mjGEOM_SPHERE]
    drawn = np.array([g.pos for g in spheres])
    d = _state(model, 20.0, q)
    mujoco.mj_forward(model, d)
    expected = np.array([r["point"] for r in profile_contacts(model, d) if r["N"] > 0.0])
    assert len(drawn) == len(expected) >= 4
    for x in expected:  # the scene's bodies sit where the twin's do (same vehicle, same rules)
        assert np.min(np.linalg.norm(drawn - x, axis=1)) < 1e-6  # the scene holds float32


# --------------------------------------------------------------------------- the note's formulas, by hand
class _Spy:
    """A creep law that records what the twin's Python callback gives it (creepages, the contact's mapping,
    its load) and returns no force."""

    name = "spy"
    linear = False
    parameter_keys = ()

    def __init__(self):
        self.calls = []

    def forces(self, xi, p, normal=None, speed=None):
        from railhunt.wheel_rail import ContactForces

        self.calls.append((xi.xi_x[0], xi.xi_y[0], xi.xi_sp[0], dict(p), normal[0]))
        return ContactForces((0.0,), (0.0,), (0.0,))


@pytest.mark.parametrize("dof, value", [("psi_w1", 2e-5), ("Yd_w1", 0.01), ("phid_w1", 0.01), ("psid_w1", 0.01),
                                        ("Zd_w1", 0.005)])
def test_creepages_follow_the_model_note_to_first_order(model, dof, value):
    """The twin's creepages from MuJoCo's velocities of the spinning axle at its contact points against the
    profile contact model's first-order formulas (its section 4), evaluated by hand at the centred contact
    (``y_c = sigma (L + u_0)``, ``r_c = r_c0``, ``gamma_0`` from the centred contact's slope): one state
    variable at a time, the tread contacts of the leading wheelset."""
    from railhunt.mujoco_twin import WheelRailCallback

    _b, info = section()
    V = 20.0
    x = np.zeros(24)
    x[VEHICLE.state_names.index(dof)] = value
    spy = _Spy()
    d = _state(model, V, x[:12], x[12:])
    WheelRailCallback(model, V, law=spy, backend="python").forces(d.qpos.copy(), d.qvel.copy())
    w1 = spy.calls[:2]  # wheelset w1: right then left tread contacts (the flange regions carry nothing here)
    tg = info.sweep["tan_gamma"][np.argmin(np.abs(info.sweep["Y"]))]
    g0 = math.atan(tg)
    r0 = info.r_c0
    get = {n: x[VEHICLE.state_names.index(n)] for n in ("psi_w1", "Yd_w1", "phid_w1", "psid_w1", "Zd_w1")}
    for (xi_x, xi_y, xi_sp, _p, _N), sigma in zip(w1, (-1.0, 1.0)):
        y_c = sigma * (info.placement.tape_offset + info.u0)
        gam = g0  # both wheels +gamma_0 centred (the convention)
        ex = -get["psid_w1"] * y_c / V
        ey = ((math.cos(gam) * (get["Yd_w1"] + r0 * get["phid_w1"])
               + sigma * math.sin(gam) * (get["Zd_w1"] + y_c * get["phid_w1"])) / V - get["psi_w1"] / math.cos(gam))
        esp = -sigma * math.sin(gam) / r0 + get["psid_w1"] * math.cos(gam) / V
        scale = max(abs(ex), abs(ey), 1e-6)
        assert xi_x == pytest.approx(ex, abs=1e-3 * scale + 1e-12)
        assert xi_y == pytest.approx(ey, abs=1e-3 * scale + 1e-12)
        assert xi_sp == pytest.approx(esp, rel=1e-6, abs=1e-3 * abs(get["psid_w1"]) / V + 1e-12)


def test_yaw_lead_and_normal_damping_follow_the_model_note(model):
    """The contact point of the yawed wheelset leads by ``x_c = -psi (y_c - sigma r_c tan(gamma))`` (the lowest
    point of the yawed wheel's silhouette, the note's section 4), found by the twin's search from the pose; and
    a vertical rate ``Z'`` gives each tread contact ``N = W/2 - C_tz Z'`` (``d' = -(v . nbar)``)."""
    from railhunt.mujoco_twin import WheelRailCallback
    from railhunt.mujoco_twin.profile_callback import profile_contacts

    _b, info = section()
    tg = info.sweep["tan_gamma"][np.argmin(np.abs(info.sweep["Y"]))]
    psi = 2e-4
    q = np.zeros(12)
    q[VEHICLE.dof_names.index("psi_w1")] = psi
    d = _state(model, 20.0, q)
    mujoco.mj_forward(model, d)
    x_w1 = float(d.xpos[model.body("wheelset1").id, 0])
    rows = [r for r in profile_contacts(model, d) if r["wheelset"] == "w1" and r["region"] == 0]
    for r, sigma in zip(rows, (-1.0, 1.0)):
        y_c = sigma * (info.placement.tape_offset + info.u0)
        assert r["point"][0] - x_w1 == pytest.approx(-psi * (y_c - sigma * info.r_c0 * tg), rel=1e-3)
    Zd = 0.005
    qd = np.zeros(12)
    qd[VEHICLE.dof_names.index("Z_w1")] = Zd
    spy = _Spy()
    d = _state(model, 20.0, np.zeros(12), qd)
    WheelRailCallback(model, 20.0, law=spy, backend="python").forces(d.qpos.copy(), d.qvel.copy())
    for *_xi, p, N_n in spy.calls[:2]:
        assert N_n * math.cos(math.atan(tg)) == pytest.approx(W_HALF - P["C_tz"] * Zd, rel=1e-9)
        assert p["W"] == pytest.approx(2.0 * N_n) and p["contact_a"] > 0 and p["f_33"] > 0
