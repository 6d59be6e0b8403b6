"""Write docs/twin-profiles.md: the MuJoCo twin on wheel and rail profiles, with its measured numbers.

Every number in the document is computed here; nothing is typed by hand.

    .venv/bin/python scripts/make_twin_profiles_doc.py [--out docs/twin-profiles.md] [--quick]

Sections 1-4 (the twin's build, its agreement with the geometry package, its
linear analysis) are cheap and deterministic: tests/test_twin_profiles_doc.py
checks that they are current. Sections 5-7 (the search against a brute
force, the Klingel and cone checks) take a few minutes and are checked by the
slow test; the speed section depends on the machine.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from railhunt import parameters  # noqa: E402
from railhunt.io import atomic_path  # noqa: E402
from railhunt.mujoco_twin import profile_search as ps  # noqa: E402
from railhunt.mujoco_twin.model import SPIN_HOLD_FACTOR, profile_info  # noqa: E402
from railhunt.mujoco_twin.profile_layout import (  # noqa: E402
    B_MIN_FACTOR, COARSE_NODES, CONTACT_MARGIN, REFINE_MARGIN, SLOTS)
from railhunt.mujoco_twin.profile_setup import BACK_FACE, GAUGE_HEIGHT, JUMP_MIN, RANGE_MAX, SWEEP_STEP  # noqa: E402
from railhunt.profiles import GRID_STEP  # noqa: E402
from railhunt.vehicles import load_vehicle  # noqa: E402
from railhunt.wheel_rail.contact_setup import ContactSetup  # noqa: E402

#: The armature factor of a held axle spin, as the docs write it (1e8).
HOLD = f"{SPIN_HOLD_FACTOR:.0e}".replace("e+0", "e")

HEAVY_BEGIN = "<!-- heavy: checked by the slow test -->"
SPEED_BEGIN = "<!-- speed: machine-dependent -->"
INCLINATIONS = (1 / 40, 1 / 20)


def _mm(x: float, digits: int = 3) -> str:
    return f"{1e3 * x:.{digits}f}"


def _g(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def _vehicle(inclination: float, name: str = "truck"):
    return load_vehicle(name).with_contact(ContactSetup(inclination=inclination))


def _literal_range(info) -> float:
    """The shift at which the contact angle first reaches the flange's largest slope (the rule read literally)."""
    sw = info.sweep
    left = sw["Y"] <= 0
    Y, tg = -sw["Y"][left][::-1], sw["tan_gamma"][left][::-1]
    k = np.flatnonzero(tg >= info.tan_max * (1 - 1e-9))
    return float(Y[k[0]]) if k.size else math.nan


def _geometry_agreement(info) -> dict:
    sw = info.sweep
    f = info.setup.geometry().functions(-sw["Y"])

    def jump_free(u, width=5):
        ok = np.ones(u.size, bool)
        for j in np.flatnonzero(np.abs(np.diff(u)) > 5e-4):
            ok[max(0, j - width):j + width + 2] = False
        return ok

    flank = (np.abs(np.tan(f.gamma_right)) > 1.5) | (np.abs(np.tan(f.gamma_left)) > 1.5) | (np.abs(sw["tan_gamma"]) > 1.5)
    ok = jump_free(sw["u"]) & jump_free(f.wheel_contact_right) & jump_free(f.wheel_contact_left) & ~flank
    du = np.abs(sw["u"] - f.wheel_contact_right)
    return {"n": int(sw["Y"].size), "kept": int(ok.sum()), "median_u": float(np.median(du)), "max_u": float(du[ok].max()),
            "max_roll": float(np.abs(sw["roll"] + f.roll)[ok].max()),
            "max_r": float(np.abs(sw["r_right"] - f.r_right)[ok].max()),
            "max_tan": float(np.abs(sw["tan_gamma"] - np.tan(f.gamma_right))[ok].max())}


def cheap_sections(p=None) -> list[str]:
    """Sections 1-4: deterministic and quick (a few seconds)."""
    from railhunt.analysis import critical_speed
    from railhunt.mujoco_twin import TwinSystem

    p = parameters.load() if p is None else p
    out: list[str] = []
    w = out.append
    w("# The MuJoCo twin on wheel and rail profiles\n")
    w(f"Written by `scripts/make_twin_profiles_doc.py` from the code's own numbers (parameter set `{p.name}`, the "
      "truck). The twin's side of the profile contact model (issue 20): the same definition the reference model "
      "implements with tables in the lateral shift, implemented again without them. Its wheel-rail callback "
      "finds, at every evaluation of MuJoCo's dynamics, each wheel's contact points on the profile curves "
      "themselves, from MuJoCo's pose of the wheelset; it reads no table and no function of the reference model. "
      "Only the creep law, the profile curves and the patch mechanics (Hertz's ellipse, Kalker's coefficients, "
      "tabulated from the library at model build) are shared.\n")
    w("## 1. What the twin computes\n")
    w("- **Placement** (`railhunt.mujoco_twin.profile_setup.placement`, from the definitions of "
      "docs/profiles.md): the rail profile turned by `atan(inclination)` with its top's normal towards the track "
      "centre, its highest point (where its slope is `-tan(atan(inclination))`) on the track plane, its gauge "
      f"face {_mm(GAUGE_HEIGHT, 0)} mm below that top at half the gauge (on the turned raw points, moved onto the "
      f"curve where the grid reaches it); the wheel's tape circle {_mm(BACK_FACE, 0)} mm beyond its back face, the "
      "back faces the flange-back distance apart. The placed rail is sampled once in its pair frame (its own "
      "Hermite curve turned and shifted).\n")
    w("- **Online search** (`railhunt.mujoco_twin.profile_search`): per wheel and region (tread and flange, split "
      "at `s*`), the least vertical gap between the wheel, a body of revolution about MuJoCo's axle of the "
      "wheelset (its silhouette seen along the track when yawed and rolled), and the rail: a coarse scan every "
      f"{COARSE_NODES} nodes of the wheel's {_mm(GRID_STEP, 1)} mm grid, each local minimum estimated by its "
      "parabola's vertex, "
      f"those within {_mm(REFINE_MARGIN, 1)} mm of the best that can carry load (estimate below the static "
      f"penetration plus {_mm(CONTACT_MARGIN, 1)} mm) refined by a safeguarded Newton iteration in the wheel "
      "coordinate and the angle round the axle, to 1e-13 m.\n")
    w("- **Forces** (`railhunt.mujoco_twin.profile_forces`): the profile contact model's sections 3-4, with the "
      "material velocity of the spinning axle at each contact from MuJoCo (the spin hinge in it), Hertz's ellipse "
      "and Kalker's coefficients of each contact at its own load, the creep law per contact, the wrench through "
      "MuJoCo's Jacobian at the contact point, the axle load at the centre; no flange tendon. Compiled (numba) "
      "for Kalker's linear law, Shen-Hedrick-Elkins and Polach; any law on the Python backend (the two agree to "
      "1e-12).\n")
    w("Decisions the model's note left to the implementation, and the twin's choices:\n")
    w(f"- The relative lateral curvature is raised to `B = max(B, {B_MIN_FACTOR:g} A)` (the lead's rule); where "
      "Hertz's ellipse is then narrower than Kalker's table (a/b outside 0.1 to 10), the coefficients are taken "
      "at the table's end (the library refuses such an ellipse; the reference must do the same).\n")
    w("- The wheel's rolling curvature is `cos(alpha_w) / r` with `alpha_w` the wheel profile's angle against "
      "the axle at the contact (the geometry package's definition).\n")
    w(f"- The range and `s*` come from the twin's own rigid sweep every {_mm(SWEEP_STEP, 2)} mm. The range ends "
      "where the contact first lies beyond the flange's steepest part (on the flange-tip side of the last grid "
      f"point with the wheel's largest slope), or at {_mm(RANGE_MAX, 0)} mm; the run stops (one line) when a "
      "loaded flange-region contact lies there or at the flange tip. Read literally (the contact *angle* reaching "
      "the largest slope), the rule ends the range at the flange contact itself on S1002 / 60E1 (table below: "
      "the rigid roll adds to the angle): a limit cycle with the flange engaged would then always stop. `s*` is "
      "the midpoint of the largest jump of the main contact's position between neighbouring shifts whose "
      f"midpoint lies on the flange side of the centred contact (none above {_mm(JUMP_MIN, 0)} mm: one region).\n")
    w("- The axles spin at `V / r_c0` (`r_c0` the twin's own centred rolling radius), held there as the reference "
      "holds them (the paper's model has no spin coordinate): `build_model(..., axle_spin=\"held\")`, the default on "
      f"profiles, puts an armature of {HOLD} `I_wy` on each spin hinge, joint-space inertia that leaves MuJoCo's "
      "gyroscopic moments to the axle's own `I_wy`. A free hinge (`axle_spin=\"free\"`, the torque-free axle of an "
      "unpowered wheelset) is a different model on profiles: the loaded flange's larger rolling radius gives the "
      "axle a creep torque of first order (docs/crossval.md section 10).\n")
    w("- The twin's linear "
      "analysis is the tangent at the centred state (`--amplitude-mm 0` only; its equivalent conicity is its own "
      "rigid search's tangent conicity).\n")

    w("## 2. The twin's build on S1002 / 60E1\n")
    std = ContactSetup()
    w(f"Gauge {_mm(std.gauge, 0)} mm, flange-back {_mm(std.flange_back, 0)} mm, the vehicle's `r_0` as the wheel "
      "radius. Beside the twin's numbers, "
      "the geometry package's (`railhunt.wheel_rail.geometry.ProfileGeometry`, its rigid search with the roll "
      "solved): a test-only comparison, the callback never calls it.\n")
    w("| inclination | rail shift s, twin / geometry [mm] | h_0 [mm] | r_c0, twin / geometry [mm] | centred contact on the "
      "wheel [mm] | s* [mm] | largest jump [mm] | range Y_max [mm] | angle reaches the largest slope at [mm] | "
      "tangent conicity, twin / geometry |")
    w("|---|---|---|---|---|---|---|---|---|---|")
    infos = {}
    for inc in INCLINATIONS:
        info = profile_info(p, _vehicle(inc))
        infos[inc] = info
        g = info.setup.geometry()
        eps = 1e-5
        f = g.functions(np.array([-eps, eps]))
        lam_g = (f.delta_r[1] - f.delta_r[0]) / (4 * eps)
        s_star = "one region" if info.s_star is None else _mm(info.s_star, 2)
        w(f"| 1:{1 / inc:.0f} | {_mm(info.placement.shift_s, 4)} / {_mm(g.right.rail.shift_s, 4)} | {_mm(info.h0, 4)} | "
          f"{_mm(info.r_c0, 4)} / {_mm(float(g.centred.r_right[0]), 4)} | {_mm(info.u0, 3)} | {s_star} | "
          f"{_mm(info.jump, 2)} | {_mm(info.y_max, 2)} | {_mm(_literal_range(info), 2)} | {info.conicity:.5f} / {lam_g:.5f} |")
    w("")
    w("## 3. The twin's rigid sweep against the geometry package\n")
    w("At every shift of the sweep (zero yaw, the roll that lets both wheels touch), the right wheel's contact "
      "position, the roll, the rolling radius and the contact slope: the median difference of the contact "
      "position over all shifts, and the largest differences away from the jumps of either contact (five "
      "samples each side) and from the flange's straight flank on either wheel (where the contact position and "
      "the roll are ill-conditioned):\n")
    w("| inclination | shifts (kept) | median |du| [m] | max |du| [m] | max |d roll| [rad] | max |dr| [m] | max |d tan(gamma)| |")
    w("|---|---|---|---|---|---|---|")
    for inc in INCLINATIONS:
        a = _geometry_agreement(infos[inc])
        w(f"| 1:{1 / inc:.0f} | {a['n']} ({a['kept']}) | {a['median_u']:.1e} | {a['max_u']:.1e} | {a['max_roll']:.1e} | "
          f"{a['max_r']:.1e} | {a['max_tan']:.1e} |")
    w("\nAt 1:20 the S1002 tread lies on the rail's R80 arc, nearly conformal: the contact position there "
      "magnifies the two implementations' interpolation differences. A rail turned the wrong way moves the "
      "contact by more than 0.1 mm (tests/test_twin_profiles.py, the mutation test).\n")

    w("## 4. The twin's linear analysis (tangent at the centred state)\n")
    w("`railhunt critical-speed --engine mujoco --wheel S1002 --rail 60E1 --amplitude-mm 0`: MuJoCo's own "
      "linearisation (finite differences of its dynamics with the callback) at the centred state, axles at "
      "`V / r_c0`.\n")
    w("| inclination | tangent conicity | critical speed [km/h] | frequency [Hz] |")
    w("|---|---|---|---|")
    for inc in INCLINATIONS:
        r = critical_speed(TwinSystem(p, vehicle=_vehicle(inc), amplitude_m=0.0))
        v = "none in range" if r.speed_m_s is None else f"{r.speed_km_h:.2f}"
        fr = "-" if r.frequency_hz is None else f"{r.frequency_hz:.3f}"
        w(f"| 1:{1 / inc:.0f} | {infos[inc].conicity:.5f} | {v} | {fr} |")
    w("")
    return out


# --------------------------------------------------------------------------- heavy sections
def _brute(b, centre, e, sigma, lo, hi, du=1e-5, theta=0.02, n_theta=401):
    from railhunt.profiles import hermite_eval

    def grid(name):
        g = SLOTS[name]
        y0, h, n, off = b[g], b[g + 1], int(b[g + 2]), int(b[g + 3])
        return y0, h, b[off:off + n], b[off + n:off + 2 * n], b[off + 2 * n:off + 3 * n]

    wy0, wh, wz, wdz, wd2 = grid("wheel_grid")
    ry0, rh, rz, rdz, rd2 = grid("rail_grid")
    down = np.array([0.0, 0.0, -1.0])
    d1 = down - np.dot(down, e) * e
    d1 /= np.linalg.norm(d1)
    d2 = np.cross(e, d1)
    u = np.unique(np.concatenate([np.arange(lo, hi, du), [lo, hi]]))
    r = b[SLOTS["wheel_radius"]] - hermite_eval(u, wy0, wh, wz, wdz, wd2)[0]
    th = np.linspace(-theta, theta, n_theta)
    best = np.inf
    for k in range(0, u.size, 500):
        uu, rr = u[k:k + 500, None], r[k:k + 500, None]
        off = sigma * (b[SLOTS["tape_offset"]] + uu)
        wv = [centre[i] + off * e[i] + rr * (np.cos(th) * d1[i] + np.sin(th) * d2[i]) for i in range(3)]
        g = wv[2] - hermite_eval(sigma * wv[1], ry0, rh, rz, rdz, rd2)[0]
        best = min(best, float(np.nanmin(np.where(np.isnan(g), np.inf, g))))
    return best


def search_accuracy(p, n_poses: int) -> dict:
    from railhunt.mujoco_twin.model import profile_section_of

    section, info = profile_section_of(p, _vehicle(1 / 40))
    b = np.array(section)
    rng = np.random.default_rng(2020)
    u_tip = b[SLOTS["wheel_grid"]]
    u_field = u_tip + b[SLOTS["wheel_grid"] + 1] * (b[SLOTS["wheel_grid"] + 2] - 1)
    below, above, count = 0.0, 0.0, 0
    cand = np.zeros(ps.N_SCRATCH)
    out = np.zeros(ps.N_OUT)
    for _ in range(n_poses):
        Y, Z, psi, phi = (rng.uniform(-6.5e-3, 6.5e-3), rng.uniform(-5e-4, 5e-4), rng.uniform(-4e-3, 4e-3),
                          rng.uniform(-3e-3, 3e-3))
        e = np.array([-math.sin(psi) * math.cos(phi), math.cos(psi) * math.cos(phi), math.sin(phi)])
        centre = np.array([0.0, Y, info.h0 + Z])
        for sigma in (-1.0, 1.0):
            for lo, hi in ((info.s_star, u_field), (u_tip, info.s_star)):
                Pq = (*centre, *e, *ps.pose_axes(*e))
                ps.region_search(b, 0, Pq, sigma, 0.0, 0.0, lo, hi, ps.BIG, cand, out, 0)
                g_b = _brute(b, centre, e, sigma, lo, hi)
                if not np.isfinite(g_b):
                    continue
                count += 1
                below = max(below, g_b - out[0])
                above = max(above, out[0] - g_b)
    return {"poses": n_poses, "regions": count, "below": below, "above": above}


FREE = """[vehicle]
name = "freewheelset"
description = "one wheelset without suspension"
parameters = "{set}"

[[wheelsets]]
name = "w1"
position = 0
body = "ground"
"""


def klingel(p, K_tz: float, folder: Path) -> dict:
    """The free wheelset of the twin at 5 m/s released at Y = 3 mm (resting on both rails there), against EN 15302."""
    from railhunt.mujoco_twin import build_model, simulate_mujoco
    from railhunt.wheel_rail.geometry.equivalent_conicity import equivalent_conicity

    path = folder / "free.toml"
    path.write_text(FREE.format(set=p.name))
    q = p.replace(K_tz=K_tz, C_tz=p["C_tz"] * math.sqrt(K_tz / p["K_tz"]))
    veh = load_vehicle(str(path)).with_contact(ContactSetup())
    V, dt = 5.0, 2e-4
    info = profile_info(q, veh)
    x0 = np.zeros(8)
    k = int(np.argmin(np.abs(info.sweep["Y"] - 3e-3)))
    x0[0], x0[2], x0[3] = info.sweep["Y"][k], info.sweep["height"][k] - info.h0, info.sweep["roll"][k]
    r = simulate_mujoco(q, V, 6.0, dt, x0, model=build_model(q, vehicle=veh, dt=dt, axle_spin="free"), vehicle=veh,
                       record_every=5)
    Y, t = r["Y_w1"], r.t
    z = np.flatnonzero(np.diff(np.sign(Y)) != 0)
    tz = t[z] - Y[z] * (t[z + 1] - t[z]) / (Y[z + 1] - Y[z])
    L = 2.0 * V * float(np.mean(np.diff(tz)))
    amp = float(np.mean([np.max(np.abs(Y[z[i]:z[i + 1] + 1])) for i in range(len(z) - 1)]))
    y = np.arange(-6e-3, 6e-3 + 1e-9, 1e-5)
    f = ContactSetup().resolved(p["r_0"]).geometry().functions(y)
    en = equivalent_conicity(y, f.delta_r, amplitudes=[amp], e=2.0 * (info.placement.tape_offset + info.u0),
                             r0=info.r_c0)
    lam_twin = (2 * math.pi / L) ** 2 * (info.placement.tape_offset + info.u0) * info.r_c0
    return {"K_tz": K_tz, "delta0": 0.5 * q["W"] / K_tz, "L": L, "amp": amp, "L_en": float(en.wavelength[0]),
            "lam_en": float(en.tan_gamma_e[0]), "lam_twin": lam_twin}


def boundary_load(p) -> tuple[float, float]:
    """At the rigid pose of Y = -3 mm: the right wheel's flange-region contact (at s*) and tread contact loads [N]."""
    import mujoco

    from railhunt.mujoco_twin import build_model
    from railhunt.mujoco_twin.profile_callback import profile_contacts
    from railhunt.mujoco_twin.simulate import state_to_data

    veh = _vehicle(1 / 40, "wheelset")
    info = profile_info(p, veh)
    m = build_model(p, vehicle=veh)
    k = int(np.argmin(np.abs(info.sweep["Y"] + 3e-3)))
    x0 = np.zeros(8)
    x0[0], x0[2], x0[3] = info.sweep["Y"][k], info.sweep["height"][k] - info.h0, info.sweep["roll"][k]
    d = mujoco.MjData(m)
    state_to_data(m, d, x0, 20.0, veh)
    mujoco.mj_forward(m, d)
    rows = [r for r in profile_contacts(m, d) if r["side"] == "right"]
    return rows[1]["N"], rows[0]["N"]


def cone_limit(p) -> list[tuple[float, float]]:
    """Eigenvalue differences of the profile twin (a 0.05 cone on round heads) from the cone twin, same constant
    creep coefficients, against the crown radius."""
    from railhunt.mujoco_twin import TwinSystem
    from railhunt.profiles.generators import BUILTIN, circular_rail, conical_wheel
    from railhunt.wheel_rail import LinearCreep

    slope = 0.05
    law = LinearCreep(p["f_33"], p["f_11"], 0.0, 0.0, 0.0)
    lam_c = np.linalg.eigvals(TwinSystem(p.replace(conicity=slope), law=law).state_matrix(30.0))
    BUILTIN["wheel"]["docs_cone"] = lambda: conical_wheel(slope)
    out = []
    for R in (0.01, 0.02, 0.04, 0.08):
        BUILTIN["rail"][f"docs_round{R}"] = (lambda R=R: circular_rail(R))
        a = p["a"]
        gauge = 2.0 * (a + R * slope / math.sqrt(1 + slope**2) - math.sqrt(R**2 - (R - 0.014) ** 2))
        setup = ContactSetup(wheel="docs_cone", rail=f"docs_round{R}", inclination=0.0, gauge=gauge,
                             flange_back=2.0 * (a - 0.070))
        lam = np.linalg.eigvals(TwinSystem(p, law=law, vehicle=load_vehicle("truck").with_contact(setup))
                                .state_matrix(30.0))
        lead = lam[np.argsort(-lam.real)][:6]
        out.append((R, max(float(np.min(np.abs(lam_c - x)) / abs(x)) for x in lead)))
    return out


def _vehicle_info(p, inclination: float = 1 / 40):
    return profile_info(p, _vehicle(inclination))


def _flange_contact(info) -> float:
    """The shift at which the rigid main contact's angle first reaches 60 degrees (the flange)."""
    sw = info.sweep
    left = sw["Y"] <= 0
    Y, tg = -sw["Y"][left][::-1], sw["tan_gamma"][left][::-1]
    k = np.flatnonzero(tg >= math.tan(math.radians(60.0)))
    return float(Y[k[0]]) if k.size else math.nan


def twin_steps(p) -> tuple:
    """The twin's steps method with Shen-Hedrick-Elkins on S1002 / 60E1 at 1:40 from 200 km/h, 5 km/h steps."""
    from railhunt.mujoco_twin import steps_method_mujoco
    from railhunt.wheel_rail import creep_law

    return steps_method_mujoco(p, (50 / 3.6, 200 / 3.6), vehicle=_vehicle(1 / 40), law=creep_law("she"),
                               disturbance_m=5e-3, step_m_s=5 / 3.6)


def linear_law_stop(p, V: float = 140 / 3.6) -> tuple[float, str]:
    """The twin with Kalker's linear law at ``V`` from a 5 mm start: the derailment stop's message (or "none")."""
    from railhunt.errors import RailhuntError
    from railhunt.mujoco_twin import simulate_mujoco

    veh = _vehicle(1 / 40)
    x0 = np.zeros(2 * veh.n_dof)
    x0[veh.state_names.index("Y_w1")] = 5e-3
    try:
        simulate_mujoco(p, V, 10.0, 1e-3, x0, vehicle=veh, record_every=100)
    except RailhuntError as exc:
        return V, str(exc)
    return V, "none (no stop in 10 s)"


def heavy_sections(p=None, quick: bool = False) -> list[str]:
    p = parameters.load() if p is None else p
    out: list[str] = [HEAVY_BEGIN]
    w = out.append
    w("## 5. The search against a dense brute force\n")
    acc = search_accuracy(p, 3 if quick else 12)
    w(f"{acc['poses']} random poses of a wheelset on S1002 / 60E1 at 1:40 (shift within 6.5 mm, height within "
      "0.5 mm, yaw within 4 mrad, roll within 3 mrad), both wheels and both regions ("
      f"{acc['regions']} region searches over the rail): the least gap of a dense grid of the same geometry "
      "(0.01 mm in the wheel coordinate, 1e-4 rad round the axle, numpy on the section's grids) against the "
      f"twin's search. The search is below the dense grid by at most {acc['below']:.1e} m (the grid's own "
      f"error at its step) and above it by at most {acc['above']:.1e} m. A coarse scan on every node (ten times "
      "finer) finds the same least gaps to 1e-12 m (tests/test_twin_profiles.py).\n")
    w("## 6. The free wheelset's kinematic oscillation against EN 15302\n")
    w("The twin's free wheelset (no suspension) at 5 m/s, released at Y = 3 mm resting on both rails: its "
      "wavelength against Klingel's for the EN 15302 equivalent conicity of `railhunt contact`'s rigid search at "
      "the same amplitude (an independent path), at two contact stiffnesses (the damping scaled with its square "
      "root), with the axle spinning freely (`axle_spin=\"free\"`: Klingel's pure rolling needs the spin to follow the "
      "mean rolling radius of the two wheels, which S1002 moves at 3 mm; the twin's default on profiles holds it at "
      "V / r_c0, the reference's model). `lambda_twin` is the conicity that Klingel's formula gives for the twin's "
      "wavelength.\n")
    w("| K_tz [N/m] | static penetration [mm] | amplitude [mm] | wavelength, twin [m] | EN 15302 [m] | "
      "difference | tan(gamma_e) EN 15302 | lambda_twin |")
    w("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for K in (p["K_tz"], 1e9):
            k = klingel(p, K, Path(tmp))
            w(f"| {K:.3g} | {_mm(k['delta0'], 3)} | {_mm(k['amp'], 2)} | {k['L']:.3f} | {k['L_en']:.3f} | "
              f"{100 * (k['L'] / k['L_en'] - 1):+.1f} % | {k['lam_en']:.4f} | {k['lam_twin']:.4f} |")
    n_f, n_t = boundary_load(p)
    w(f"\nWith the set's `K_tz` the static penetration `W / (2 K_tz)` exceeds the gap variation of the conformal "
      "S1002 / 60E1 tread band: the wheel sinks into the rail over a band several millimetres wide, the flange "
      f"region's least gap lies at its end `s*`, and that point carries load. At the rigid pose of Y = -3 mm the "
      f"right wheel's flange region carries {n_f / 1e3:.1f} kN at `s*` beside {n_t / 1e3:.1f} kN on its tread "
      "contact: a second contact of larger rolling radius, which shortens the wavelength. This is the model "
      "(section 3 of its note: the track support `K_tz` as each contact's stiffness), and the reference, "
      "implementing the same definition, has it too; a contact stiffness of Hertz's order (a penetration of "
      "tenths of a millimetre and less) gives the kinematic oscillation.\n")
    w("## 7. The cone limit\n")
    w("A flangeless cone of slope 0.05 on round rail heads of crown radius R, placed so that the contacts lie at "
      "+-a, against the cone twin (the paper's cone on knife-edge rails), both with the same constant creep "
      "coefficients (so that only the contact geometry differs): the largest relative difference of the six "
      "least-damped eigenvalues at 30 m/s.\n")
    w("| crown radius R [mm] | eigenvalue difference |")
    w("|---|---|")
    rows = cone_limit(p)
    for R, dlt in rows:
        w(f"| {1e3 * R:g} | {dlt:.2e} |")
    order = float(np.polyfit(np.log([r for r, _ in rows]), np.log([dd for _, dd in rows]), 1)[0])
    w(f"\nThe difference falls with R at order {order:.2f}: the knife edge (R -> 0) is the cone model's limit, "
      "where the contact stays at one point of the rail when the wheelset rolls; on a crown of radius R it moves "
      "by R times the roll.\n")
    w("## 8. The twin's nonlinear critical speed (steps method, Shen-Hedrick-Elkins)\n")
    st = twin_steps(p)
    sp, amp = st.detail["speed_km_h"], st.detail["amplitude_m"]
    w("`railhunt.mujoco_twin.steps_method_mujoco`: the reference's steps method (procedure, criterion, settings) "
      "run on the twin: the truck on S1002 / 60E1 at 1:40, hunting from a 5 mm start at 200 km/h, the speed "
      f"lowered by 5 km/h, each run from the last hunting state. The nonlinear critical speed: "
      f"**{3.6 * st.critical_speed_m_s:.1f} km/h** (resolution {st.detail['resolution_km_h']:.2f} km/h), against "
      "the twin's linear critical speed at the centred state of section 4. Peak |Y_w1| of each step's last window "
      f"[mm] (the rigid contact reaches the flange, 60 degrees, at {_mm(_flange_contact(_vehicle_info(p)), 2)} mm):\n")
    w("| speed [km/h] | " + " | ".join(f"{v:.0f}" for v in sp) + " |")
    w("|---|" + "---|" * len(sp))
    w("| peak Y_w1 [mm] | " + " | ".join(f"{1e3 * a:.2f}" for a in amp) + " |")
    V, msg = linear_law_stop(p)
    w(f"\nWith Kalker's linear law the creep forces at the flange contact are not bounded by friction: at "
      f"{3.6 * V:.0f} km/h from the same start the run stops with `{msg}`, where Shen-Hedrick-Elkins' saturation "
      "keeps the contact on the flange's steepest part.\n")
    return out


def speed_section() -> list[str]:
    sys.path.insert(0, str(ROOT / "scripts"))
    import benchmark_twin

    r = benchmark_twin.bench_profiles()
    return [SPEED_BEGIN, "## 9. Speed (this machine, varies)\n",
            f"`scripts/benchmark_twin.py` (`profile_step`): the truck on S1002 / 60E1, RK4 at {r['dt']:g} s, "
            f"{r['steps']} steps, medians of {r['repeats']} interleaved runs, the same model with and without the "
            "callback in the same process:\n",
            "| run | speed [steps/s] | ratio to bare [-] |", "|---|---|---|",
            f"| bare `mj_step` | {r['bare_steps_per_s']:.0f} | 1 |",
            f"| with the numba profile callback | {r['numba_steps_per_s']:.0f} | {r['numba_ratio']:.2f} |",
            f"\nTarget 0.3: {'met' if r['numba_ratio'] >= r['target_ratio'] else 'NOT met'}. The callback costs "
            f"{r['callback_us_per_evaluation']:.1f} us per evaluation (four per RK4 step: the coarse scans and "
            "refinements of four wheels and their forces).", "<!-- /speed -->"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "twin-profiles.md"))
    ap.add_argument("--quick", action="store_true", help="fewer random poses (for a trial)")
    a = ap.parse_args(argv)
    text = "\n".join(cheap_sections() + heavy_sections(quick=a.quick) + speed_section()) + "\n"
    with atomic_path(a.out) as tmp:
        Path(tmp).write_text(text)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
