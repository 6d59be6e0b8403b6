"""Write docs/profile-model.md and its figure: the reference model on wheel and rail profiles, and its numbers.

    python scripts/make_profile_model_doc.py [--out docs]

Every number is computed here, for the paper's truck (its default set) on
S1002 / 60E1 at 1:40, gauge 1435 mm, flange-back 1360 mm, the wheels at the
set's r_0. It runs in seconds; tests/test_profile_model_doc.py writes it
again and compares (the numbers within one unit of their last digit).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the closed-form test pairs (a cone on a round rail)

from railhunt.analysis import critical_speed, modes  # noqa: E402
from railhunt.analysis.bifurcation import steps_collapsed, steps_method  # noqa: E402
from railhunt.model import VehicleModel  # noqa: E402
from railhunt.model.profile_model import ProfileVehicleModel  # noqa: E402
from railhunt.parameters import load  # noqa: E402
from railhunt.solvers.nonlinear_rk4 import trajectory  # noqa: E402
from railhunt.vehicles import load_vehicle  # noqa: E402
from railhunt.wheel_rail import creep_law  # noqa: E402
from railhunt.wheel_rail.contact_setup import ContactSetup  # noqa: E402
from railhunt.wheel_rail.geometry.equivalent_conicity import equivalent_conicity as en15302  # noqa: E402
from railhunt.wheel_rail.profile_contact import build_tables, contact_tables  # noqa: E402
from railhunt.wheel_rail.profile_contact.tables import B_MIN_RATIO, DEFAULT_STEP, MIN_JUMP  # noqa: E402

SETUP = ContactSetup()
FIGURE = "profile_model_tables.png"
AMPLITUDES_MM = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)
STEPS_MM = (0.16, 0.08, 0.04, 0.02, 0.01)


def _g(x: float, d: int = 4) -> str:
    x = float(x)
    return f"{0.0 if abs(x) < 1e-12 else x:.{d}g}"


def _kmh(v) -> str:
    return "n/a" if v is None else f"{v * 3.6:.2f}"


def _setting():
    p = load()
    truck = load_vehicle("truck").with_contact(SETUP)
    return p, truck, contact_tables(SETUP.resolved(p["r_0"]))


# --------------------------------------------------------------------------- the text
def section_model() -> str:
    return f"""# The reference model on wheel and rail profiles

`railhunt.model.profile_model.ProfileVehicleModel` is the reference model of a vehicle whose contact is a wheel
and rail profile pair (`--wheel S1002 --rail 60E1`, or a vehicle file's `[contact]` table):
`VehicleModel(params, law, vehicle)` returns it when the vehicle names profiles. Bodies, masses, suspension,
Maxwell elements and bump stops are the vehicle's, as on the cone; the wheel-rail forces come from contact tables
over the lateral shift (`railhunt.wheel_rail.profile_contact`). The cone stays the default contact and none of
its numbers changes. Numbers on this page are written by `scripts/make_profile_model_doc.py`; a test fails when
they are stale. The model's definition (both engines implement it) is the physics note of issue 20; this page
says how the reference implements it and what it decided where the note left a choice.

## 1. Tables over the lateral shift

The rigid contact search of `railhunt.wheel_rail.geometry` (zero yaw, the roll that lets both wheels touch) is
swept over the wheelset's shift `Y` on a uniform grid (`railhunt.wheel_rail.profile_contact.tables`), and for every
wheel and every region of its profile the table holds the region's least vertical gap to the rail at the rigid
pose, the lateral position `y_c` of that point from the wheelset centre, its rolling radius `r_c` and contact angle
`tan(gamma)`, the contact patch per unit load (below), and per wheelset the rigid pose's rise `z_r` and roll
`phi_r`. A `ContactSetup` mirrors the left side from the right, so only shifts towards the right rail are searched
and the other half is their mirror image: the tables are exactly symmetric.

- **Regions.** Each wheel profile is split at `s*`, the midpoint of the largest jump of the main contact's wheel
  position between neighbouring shifts of the sweep from the centre towards that wheel's flange, counting the jumps
  whose two positions lie on the flange side of the centred contact; no jump over {MIN_JUMP * 1e3:g} mm: one region.
  Each region contributes its point of least gap.
- **Range.** `Y_max` is the last shift before the main contact passes the tip-side end of the flange's steepest
  part (the points within 1 mrad of the profile's steepest slope): beyond it the contact angle falls as the wheel
  climbs. Where the rigid search finds the contact at a profile's edge first, or at 15 mm, the range ends there.
  A run whose wheelset leaves the range stops with one line, `wheelset w1 at Y = ... mm at t = ... s: beyond the
  flange's contact (derailment)`.
- **Step.** {DEFAULT_STEP * 1e3:g} mm, from the study of section 4. Columns are interpolated linearly; the gap
  potential and the rigid roll (below) as cubic Hermite curves on their nodal values and slopes.

## 2. Normal contact: a gap potential

At the pose `(Y, psi, Z, phi)` the gap of contact `k` (wheel `sigma`, a region) is, to first order in the
deviation from the rigid pose,

    g = H(Y) + Z + L(Y) (phi - phi_r(Y)) + psi^2 M(Y) / 2,    L = y_c - sigma r_c tan(gamma),   M = sigma tan(gamma) L,

with `H = gap - (z_r - z_r(0))` the gap on the rigid pose. By the rigid geometry the slope of `H` along the pose is
the contact angle's, `H' - L phi_r' = -sigma tan(gamma)` (a shift moves the wheel over a rail that rises towards
its field side); the nodal slopes of `H` are taken from this identity and those of `phi_r` by central differences
(a test checks the identity against the heights' own differences, an independent output of the search). The
`psi^2` term is the lowest point of the yawed wheel, led by `x_c = -psi L`.

The penetration is `d = delta_0 - g`, `delta_0 = W / (2 K_tz)`; `N = K_tz d + C_tz d'` for `d > 0`, clipped at
0, with `d' = -grad(g) . q'`. `K_tz` and `C_tz` are the parameter set's vertical support, here at each contact on
its own: a simplification (the paper's support is a track stiffness; section 9 shows what it does). **Decision:**
the normal force acts along `grad(g)`, `Q = N grad(g)`. Its lateral part is `-sigma tan(gamma) N` on the rigid pose,
the note's normal `(0, -sigma tan(gamma), 1)`, plus the tilt of that normal with the roll's deviation from the
rigid pose, `N L' (phi - phi_r)` (the cone model's `-W phi`); the roll moment is `N L = y_c F_z + r_c F_y` and the
yaw moment `x_c F_y`, as the note has them. So the support is conservative (the potential `K_tz d^2 / 2` per contact
and `W Z` of the axle load): with `C_tz = 0` and no creep the energy is conserved to RK4's order (section 9), where
the note's normal force alone is not (a test's mutation). The axle load `W` acts at the wheelset centre, the
contacts carrying it at the centred pose (the deviation form).

## 3. Creep and the contact patch

Per contact, the note's creepages to first order (`r_0` the centred contact's rolling radius; the axle spins at
`V / r_0`, whose gyroscopic moments `-+ I_wy V / r_0` enter the state matrix as on the cone):

    xi_x  = (1 - r_c / r_0) - psi' y_c / V
    xi_y  = [cos(gamma) (Y' + r_c phi') + sigma sin(gamma) (Z' + y_c phi')] / V - (r_c / r_0) psi / cos(gamma)
    xi_sp = -sigma sin(gamma) / r_0 + psi' cos(gamma) / V          (the steady spin is kept)

The contact patch is Hertz's ellipse (`railhunt.wheel_rail.patch.hertz`, steel) of the load `N_n = N / cos(gamma)`
on `A = (cos(alpha) / r_c) / 2` and `B = (kappa_wheel + kappa_rail) / 2`, raised to `B = {B_MIN_RATIO:g} A` where
it is not above it (the lead's rule, a conformal flange root); Kalker's coefficients of that ellipse
(`railhunt.wheel_rail.patch.kalker_coefficients`) at its axis ratio, **clipped into Kalker's table (0.1 to 10)**
where the ellipse is narrower (a decision: the table gives nothing beyond). Both are tabulated per unit load:
`a, b ~ N_n^(1/3)`, `f_11, f_33 ~ N_n^(2/3)`, `f_12 ~ N_n`, `f_22 ~ N_n^(4/3)`. The creep law gets a mapping of
the contact's own `f_ij`, `contact_a`, `contact_b` at its load and `W = 2 N_n`; its forces act at
`rho = (x_c, y_c, -r_c)` along `x`, `t = (0, cos, sigma sin)` and the normal. The parameter set's `a`,
`conicity`, `gamma_0`, `delta`, `K_rail` and creep coefficients `f_11 ... f_33` are not read on profiles: a sweep
of them is refused.

## 4. The linear analysis: a quasi-linearisation

`state_matrix(V)` is the Jacobian at the centred state, with the creep law's tangent at each contact, of the
model on quasi-linear tables (`railhunt.wheel_rail.profile_contact.quasi_linear`) at the amplitude
`--amplitude-mm A` (default 3 mm): every contact column `f(Y)` is replaced by `f(0) + K_A[f] Y`,
`K_A[f] = (1 / (pi A)) integral of f(A sin t) sin t dt` (its first harmonic), except the rolling radii of the two
centred contacts, whose difference gets `2 lambda_e(A)` (EN 15302's nonlinear method on the rigid search's
`delta_r`). **Decisions:** the rigid roll keeps its tangent (the one the centred contact angles imply), and the gap
potential is the integral of its slope `-sigma tan(gamma) + L phi_r'` on the straight columns, so that the straight
tables stay a consistent rigid geometry and the lateral stiffness on the rigid pose is the first harmonic of the
contact angles' (`W K_A[tan(gamma)]` a wheelset); the first harmonic of the roll itself would contradict the
centred contact angles. `A = 0` takes the tangents. This describes motions of about the amplitude `A`, no other:
it is exact for a cone (straight tables). The Jacobian is a central difference of the vectorised right-hand side
(even entries kept and odd ones zeroed by the pair's mirror symmetry), sampled at 1, 2 and 4 m/s and solved for
`A_0 + A_inv / V + A_lin V`, the form the stability search takes. The bifurcation diagram's Hopf point is the
crossing at `A = 0` (`centred_linearisation`).
"""


def section_tables(p, T, m) -> str:
    j = T.n // 2
    k_r, k_l = T.main
    jumps = T.info["main_contact_jumps"]
    fl = [k for k, r in enumerate(T.regions) if r == "flange"]
    lines = [
        "## 5. S1002 on 60E1 for the truck",
        "",
        f"1:40, gauge 1435 mm, flange-back 1360 mm, wheel radius the set's r_0 = {p['r_0'] * 1e3:g} mm "
        f"(`{p.name}`); table step {T.step * 1e3:g} mm, {T.n} nodes.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| jumps of the main contact over {MIN_JUMP * 1e3:g} mm, flange side of the right wheel (from, to) [mm] | "
        + "; ".join(f"{_g(x['from_m'] * 1e3)} to {_g(x['to_m'] * 1e3)}" for x in jumps) + " |",
        f"| s* (midpoint of the largest) [mm] | {_g(T.s_star * 1e3)} |",
        f"| range Y_max [mm] | {_g(T.y_max * 1e3)} ({T.info['range_reason']}) |",
        f"| flange contact (main contact at 60 degrees) [mm] | {_g(m.flange_clearance_m * 1e3)} |",
        f"| centred contact: y_c [m], tan(gamma), r_0 [mm] | {_g(T.geo[j, k_l, 1], 5)}, {_g(T.geo[j, k_l, 3])}, "
        f"{_g(T.r0 * 1e3, 6)} |",
        f"| the flange region's least gap in the centred position [mm] | {_g(T.geo[j, fl[0], 0] * 1e3)} |",
        f"| static penetration delta_0 = W / (2 K_tz) [mm] | {_g(m.wheel_rail.delta0 * 1e3)} |",
        "| centred contact's ellipse at W/2: a, b [mm]; f_11, f_33 [MN]; f_12 [kN m] | "
        + _patch_row(p, T, j, k_l) + " |",
        f"| Hertz: nodes with B raised to {B_MIN_RATIO:g} A; axis ratio clipped into Kalker's table | "
        f"{T.info['hertz']['B_raised']}; {T.info['hertz']['axis_ratio_clipped']} of {T.n * T.n_contacts} |",
        "",
        f"![Contact angle and gap of each region against the lateral shift](figures/{FIGURE})",
        "",
        "With the set's K_tz the static penetration is close to the flange region's least gap in the centred "
        "position: that region's point nearest the tread (its boundary s*) touches elastically already a fraction "
        "of a millimetre from the centre, where the rigid search has the contact on the tread (section 9).",
    ]
    return "\n".join(lines)


def _patch_row(p, T, j, k) -> str:
    Nn = 0.5 * p["W"] * math.sqrt(1 + T.geo[j, k, 3] ** 2)
    c = np.cbrt(Nn)
    P = T.patch[j, k]
    return (f"{_g(P[0] * c * 1e3)}, {_g(P[1] * c * 1e3)}; {_g(P[2] * c * c / 1e6)}, {_g(P[5] * c * c / 1e6)}; "
            f"{_g(P[3] * Nn / 1e3)}")


def linear_speeds(m) -> list[tuple[float, float, float | None, float | None]]:
    """``(A [m], lambda_e, V_cr [m/s], f [Hz])`` at each amplitude of :data:`AMPLITUDES_MM`."""
    out = []
    for a in AMPLITUDES_MM:
        mm = m.at_amplitude(a * 1e-3)
        cs = critical_speed(mm)
        out.append((a * 1e-3, mm.equivalent_conicity, cs.speed_m_s, cs.frequency_hz))
    return out


def section_linear(p, T, m) -> str:
    g = SETUP.resolved(p["r_0"]).geometry()
    f = g.functions(np.round(np.arange(-120, 121) * 1e-4, 10))
    ref = en15302(f.y, f.delta_r, amplitudes=[0.003], r0=T.r0).tan_gamma_e[0]
    rows = linear_speeds(m)
    L = ["## 6. Equivalent conicity and the linear critical speed", "",
         f"EN 15302's equivalent conicity at 3 mm: {_g(m.equivalent_conicity, 5)} from the tables' delta_r "
         f"({T.step * 1e3:g} mm), {_g(ref, 5)} from `railhunt contact`'s 0.1 mm grid. The truck's linear critical "
         "speed on the quasi-linear model at each amplitude (linear Kalker creep at each contact):", "",
         "| amplitude [mm] | tan(gamma_e) | linear critical speed [km/h] | frequency [Hz] |", "|---|---|---|---|"]
    for a, lam, v, fr in rows:
        L.append(f"| {_g(a * 1e3)} | {_g(lam, 4)} | {_kmh(v)} | {'n/a' if fr is None else f'{fr:.3f}'} |")
    L += ["", "Amplitude 0 is the tangent: the Jacobian of the full model at the centred state, the Hopf point of "
              "the bifurcation diagram."]
    return "\n".join(L)


def cone_limit(p) -> list[tuple[float, float, float, float]]:
    """``(R, lambda_e, relative eigenvalue difference, the same with the spin coefficients)`` of the cone test."""
    from profile_pairs import cone_tables

    truck = load_vehicle("truck").with_contact(SETUP)
    lam, a, V = 0.05, 0.716, 30.0
    out = []
    for R in (0.3, 0.1, 0.03, 0.01):
        T0 = cone_tables(lam, R)
        errs = []
        for spin in (False, True):
            T = T0
            if not spin:
                P = T0.patch.copy()
                P[..., 3:5] = 0.0
                T = T0.with_columns(patch=P)
            m = ProfileVehicleModel(p, vehicle=truck, amplitude_m=0.0, tables=T)
            j, k = T.n // 2, T.main[0]
            Nn = 0.5 * p["W"] * math.sqrt(1 + T.geo[j, k, 3] ** 2)
            c23 = np.cbrt(Nn) ** 2
            cone = VehicleModel(p.forced().replace(conicity=lam, r_0=T.r0, a=a, f_11=T.patch[j, k, 2] * c23,
                                                   f_33=T.patch[j, k, 5] * c23,
                                                   f_12=T.patch[j, k, 3] * Nn if spin else 0.0,
                                                   f_22=T.patch[j, k, 4] * Nn * np.cbrt(Nn) if spin else 0.0),
                                vehicle="truck")
            lp, lc = modes(m, V).least_damped.eigenvalue, modes(cone, V).least_damped.eigenvalue
            errs.append(abs(lp - lc) / abs(lc))
        out.append((R, m.equivalent_conicity, errs[0], errs[1]))
    return out


def section_cone(p) -> str:
    rows = cone_limit(p)
    L = ["## 7. The cone limit", "",
         "A cone of slope 0.05 without a flange on rails whose head is a circle of radius R, the centred contacts "
         "at +-0.716 m (`tests/profile_pairs.py`), against the cone model with the same creep coefficients, the "
         "least-damped eigenvalue at 30 m/s. The knife edge of the cone model is the limit R -> 0: with a crown "
         "of radius R a rolled wheelset's contact moves along the rail by R times the roll, and the equivalent "
         "conicity is lambda (1 + (r_0 + R) lambda / (a - lambda r_0)). (A large crown radius moves the contact "
         "further: the note's R -> infinity is the wrong end.) With the spin coefficients set to zero in both the "
         "difference falls with R to what second order leaves; with them, the profile model's steady spin (which "
         "the cone model leaves out) leaves a difference of order lambda.", "",
         "| R [mm] | tan(gamma_e) | eigenvalue difference, no spin | with the spin coefficients |",
         "|---|---|---|---|"]
    for R, lam, e0, e1 in rows:
        L.append(f"| {_g(R * 1e3)} | {_g(lam, 5)} | {e0:.2e} | {e1:.2e} |")
    return "\n".join(L)


# --------------------------------------------------------------------------- the expensive part
def step_study(p) -> list[tuple[float, float, float, float]]:
    """``(step [m], lambda_e(3 mm), V_cr(3 mm), V_cr(0))`` for the steps of :data:`STEPS_MM`."""
    g = SETUP.resolved(p["r_0"]).geometry()
    truck = load_vehicle("truck").with_contact(SETUP)
    out = []
    for h in STEPS_MM:
        m = ProfileVehicleModel(p, vehicle=truck, tables=build_tables(g, h * 1e-3))
        out.append((h * 1e-3, m.equivalent_conicity, critical_speed(m).speed_m_s,
                    critical_speed(m.at_amplitude(0.0)).speed_m_s))
    return out


def section_steps(p) -> str:
    rows = step_study(p)
    L = ["## 8. The table step", "",
         "The same quantities from tables of five steps, each step's change from the next finer and the order "
         "that the changes show (log2 of the ratio of successive changes):", "",
         "| step [mm] | tan(gamma_e) at 3 mm | V_cr at 3 mm [km/h] | V_cr at 0 [km/h] | change of V_cr at 3 mm [%] |",
         "|---|---|---|---|---|"]
    for k, (h, lam, v3, v0) in enumerate(rows):
        ch = "" if k == len(rows) - 1 else f"{100 * abs(v3 - rows[k + 1][2]) / rows[-1][2]:.3f}"
        L.append(f"| {_g(h * 1e3)} | {_g(lam, 6)} | {v3 * 3.6:.3f} | {v0 * 3.6:.3f} | {ch} |")
    def orders(col):
        d = [abs(rows[k][col] - rows[k + 1][col]) for k in range(len(rows) - 1)]
        return ", ".join(f"{math.log2(d[k] / d[k + 1]):.2f}" for k in range(len(d) - 1) if d[k + 1] > 0)

    kd = STEPS_MM.index(DEFAULT_STEP * 1e3)
    L += ["", f"Observed orders: V_cr at 0 (the tangents at Y = 0: central differences over one step) "
              f"{orders(3)}; V_cr at 3 mm {orders(2)} (its first harmonics integrate over the amplitude, and the "
              f"changes are below 0.01 % at every step). The default step {DEFAULT_STEP * 1e3:g} mm is within "
              f"{100 * abs(rows[kd][3] - rows[-1][3]) / rows[-1][3]:.3f} % (at 0) and "
              f"{100 * abs(rows[kd][2] - rows[-1][2]) / rows[-1][2]:.3f} % (at 3 mm) of the finest."]
    return "\n".join(L)


def klingel(p, K_tz: float, A: float = 0.003, V: float = 3.0) -> tuple[float, float]:
    """Free wheelset on S1002 / 60E1 at ``V``: ``(its wavelength / EN 15302's, its amplitude)``."""
    pp = p.forced().replace(K_px=1000.0, K_py=1000.0, C_px=0.0, C_py=0.0, K_tz=K_tz)
    m = VehicleModel(pp, vehicle=load_vehicle("wheelset").with_contact(SETUP))
    T = m.contact_tables
    f = SETUP.resolved(pp["r_0"]).geometry().functions(np.arange(-120, 121) * 5e-5)
    t, X = trajectory(m, m.disturbed_state(A), 1e-4, int(2.5 * 8.5 / V / 1e-4), V, record_every=5)
    Y, s = X[:, 0], V * t
    z = np.flatnonzero(np.sign(Y[1:]) != np.sign(Y[:-1]))
    xs = s[z] - Y[z] * (s[z + 1] - s[z]) / (Y[z + 1] - Y[z])
    amp = 0.5 * (Y.max() - Y.min())
    c = en15302(f.y, f.delta_r, amplitudes=[amp], e=2 * abs(T.geo[T.n // 2, T.main[0], 1]), r0=T.r0)
    return float(2 * np.mean(np.diff(xs)) / c.wavelength[0]), float(amp)


def energy_drift(p) -> list[tuple[float, float]]:
    """``(dt, largest |E - E0| / E_kin0)`` of the undamped, creep-free wheelset on a cone on a round rail."""
    from profile_pairs import cone_tables

    pp = p.forced().replace(C_tz=0.0, C_px=0.0, C_py=0.0)
    T = cone_tables(0.05, 0.1)
    P = T.patch.copy()
    P[..., 2:] = 0.0
    m = ProfileVehicleModel(pp, vehicle=load_vehicle("wheelset").with_contact(SETUP), amplitude_m=0.0,
                            tables=T.with_columns(patch=P))
    x0 = np.zeros(8)
    x0[0], x0[1], x0[5] = 0.002, 0.001, 0.01
    E0 = float(m.energy(x0))
    kin = 0.5 * pp["m_w"] * 0.01**2
    out = []
    for dt in (4e-4, 2e-4, 1e-4, 5e-5):
        n = int(round(0.5 / dt))
        _t, X = trajectory(m, x0, dt, n, 10.0, record_every=max(1, n // 200))
        out.append((dt, float(np.abs(m.energy(X) - E0).max()) / kin))
    return out


def section_time(p) -> str:
    en = energy_drift(p)
    rows = [(K, A, *klingel(p, K, A)) for K in (p["K_tz"], 1e10) for A in (0.001, 0.003)]
    L = ["## 9. Time domain: energy, the kinematic oscillation and the contact stiffness", "",
         "**Energy.** One wheelset on 1.84 MN/m springs, `C_tz = 0`, no dampers, no creep (zero coefficients), a "
         "cone of slope 0.05 on round rails of 100 mm (smooth tables), from Y = 2 mm, psi = 1 mrad, "
         "Y' = 0.01 m/s at 10 m/s, 0.5 s: the largest drift of the energy (kinetic, springs, `K_tz d^2 / 2` of "
         "every contact, `W Z`) over the initial kinetic energy, and the order between successive steps:", "",
         "| dt [s] | drift / initial kinetic energy | order |", "|---|---|---|"]
    for k, (dt, e) in enumerate(en):
        order = "" if k == 0 else f"{math.log2(en[k - 1][1] / e):.2f}"
        L.append(f"| {dt:g} | {e:.2e} | {order} |")
    L += ["", "RK4's fourth order where the steps are coarse; finer, the tables' joints (the potential is C1, its "
              "second derivative jumps at the nodes) take over. The model is conservative: the drift is RK4's.", "",
         "**The kinematic oscillation.** "
         "The free wheelset (1 kN/m springs, no dampers) at 3 m/s from a shift on its rigid pose: the wavelength "
         "of its lateral oscillation against EN 15302's `L = 2 pi sqrt(e r0 / (2 tan(gamma_e)))` at its amplitude "
         "(the rigid search's delta_r, computed apart from the tables):", "",
         "| K_tz [N/m] | start [mm] | amplitude [mm] | wavelength / EN 15302's |", "|---|---|---|---|"]
    for K, A, ratio, amp in rows:
        L.append(f"| {K:.0e} | {_g(A * 1e3)} | {amp * 1e3:.3f} | {ratio:.4f} |")
    L += ["", "With stiff contacts (the rigid-contact limit EN 15302's kinematics assumes) the two agree within "
              "the differences of the two kinematics (EN 15302 keeps the distance e between the contacts fixed). "
              "With the set's K_tz, a track stiffness, the static penetration exceeds the flange region's least "
              "gap a fraction of a millimetre from the centre: that region touches with its own, larger rolling "
              "radius, and the wheelset steers as on a much larger conicity. What the note's definition gives here "
              "depends on that choice of stiffness."]
    return "\n".join(L)


def section_nonlinear(p) -> str:
    truck = load_vehicle("truck").with_contact(SETUP)
    m = VehicleModel(p, creep_law("she"), vehicle=truck)
    Vc = critical_speed(m.centred_linearisation()).speed_m_s
    res = steps_method(m, (0.4 * Vc, 1.5 * Vc))
    amps = res.detail.get("amplitude_m", [])
    speeds = res.detail.get("speed_km_h", [])
    L = ["## 10. Nonlinear critical speed (Shen-Hedrick-Elkins creep, steps method)", "",
         f"Hopf point (the linearisation at the centred state): {_kmh(Vc)} km/h. The steps method with its default "
         f"settings (`railhunt.analysis.bifurcation.steps_method`, from the flange contact shift on the rigid pose "
         f"at 1.5 times that): {_kmh(res.critical_speed_m_s)} km/h. Its steps (speed [km/h]: peak |Y_w1| [mm]): "
         + ", ".join(f"{v:.1f}: {a * 1e3:.2f}" for v, a in zip(speeds, amps)) + ".", "",
         _steps_reading(res, Vc, speeds, amps)]
    return "\n".join(L)


def _steps_reading(res, Vc: float, speeds, amps) -> str:
    """What the steps say, from their numbers: where the last step fell below the threshold, or was not sustained."""
    thr = float(res.settings["threshold_m"])
    falling = all(b <= a * 1.02 for a, b in zip(amps, amps[1:]))
    shape = ("The amplitudes fall steadily with the speed" if falling else "The amplitudes do not fall steadily "
             "with the speed")
    below = sum(1 for v in speeds if v < Vc * 3.6)
    if steps_collapsed(amps, thr):
        return (f"{shape}, through the Hopf point and {below} steps below it: small cycles, kept by the contact's "
                "jump a fraction of a millimetre from the centre (sections 5 and 9). The threshold is the method's "
                f"rule on profiles, half the shift of the first jump ({thr * 1e3:.3g} mm), below the smallest cycle "
                f"that crosses the jump: the last hunting step keeps {amps[-2] * 1e3:.2f} mm at {speeds[-2]:.1f} km/h "
                f"and the next collapses to {amps[-1] * 1e3:.3f} mm at {speeds[-1]:.1f} km/h, so the method's number "
                "is the branch's fold, within its bisection. The continuation does not get past that jump "
                "(docs/benchmark.md).")
    if amps and amps[-1] < thr:
        return (f"{shape}, through the Hopf point and {below} steps below it: small cycles, kept by the contact's "
                "jump a fraction of a millimetre from the centre (sections 5 and 9). The method stops where the peak "
                f"falls below its threshold ({thr * 1e3:g} mm; {amps[-1] * 1e3:.2f} mm at {speeds[-1]:.1f} km/h), "
                "not at a fold: its number is the speed where the cycle shrinks below the threshold, and a smaller threshold "
                "gives a lower one. The continuation does not get past that jump (docs/benchmark.md).")
    return (f"{shape}; the last step kept a peak of {amps[-1] * 1e3:.2f} mm, above the threshold "
            f"({thr * 1e3:g} mm), that was not sustained after the method's runs: its number is where the cycle "
            "decays.")


def cheap_sections() -> list[str]:
    p, _truck, T = _setting()
    m = VehicleModel(p, vehicle=load_vehicle("truck").with_contact(SETUP))
    return [section_model(), section_tables(p, T, m), section_linear(p, T, m), section_cone(p)]


def slow_sections() -> list[str]:
    p, _truck, _T = _setting()
    return [section_steps(p), section_time(p), section_nonlinear(p)]


def figure(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p, _truck, T = _setting()
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for k, (s, r) in enumerate(zip(T.sigma, T.regions)):
        lab = f"{'left' if s > 0 else 'right'} {r}"
        ax[0].plot(T.y * 1e3, np.degrees(np.arctan(T.geo[:, k, 3])), lw=1, label=lab)
        ax[1].plot(T.y * 1e3, T.geo[:, k, 0] * 1e3, lw=1, label=lab)
    d0 = 0.5 * p["W"] / p["K_tz"]
    ax[1].axhline(d0 * 1e3, color="k", ls="--", lw=0.8, label="static penetration W / (2 K_tz)")
    ax[0].set_ylabel("contact angle [deg]")
    ax[1].set_ylabel("least gap at the rigid pose [mm]")
    ax[1].set_ylim(-0.1, 3.0)
    ax[1].set_xlabel("lateral shift Y of the wheelset (to the left) [mm]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("S1002 on 60E1, 1:40: the reference model's contact tables", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def document() -> str:
    return "\n\n".join(cheap_sections() + slow_sections()) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    figure(out / "figures" / FIGURE)
    (out / "profile-model.md").write_text(document())
    print(f"wrote {out / 'profile-model.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
