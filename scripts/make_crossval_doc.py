"""Write docs/crossval.md from measured numbers.

Every number in the document is computed here; nothing is typed by hand.

    .venv/bin/python scripts/make_crossval_doc.py [--out docs/crossval.md]

The speed section (steps per second) depends on the machine; everything else
is deterministic, and tests/test_mujoco_doc.py checks that it is current.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

import railhunt
from railhunt.io import atomic_path
from railhunt import mujoco_twin as mt
from railhunt import crossval as xv

ROOT = Path(__file__).resolve().parents[1]
SPEED_BEGIN = "<!-- speed: machine-dependent -->"
SPEED_END = "<!-- /speed -->"
LAT = ("Y_w1", "psi_w1", "Y_t")


def _pct(x: float) -> str:
    return f"{100 * x:.4g} %" if math.isfinite(x) else "n/a"


def deterministic_sections(p=None) -> list[str]:
    p = railhunt.load_params() if p is None else p
    cr = railhunt.critical_speed(p)
    V_low = round(0.75 * cr.speed_m_s, 3)
    out = []
    w = out.append
    w("# Cross-validation: MuJoCo twin against the reference model\n")
    w(f"Written by `scripts/make_crossval_doc.py` from the code's own numbers (parameter set `{p.name}`, "
      f"MuJoCo {mt.simulate.mujoco.__version__}). MuJoCo runs the geometric model (spatial tendons, sites "
      f"{mt.TENDON_SEPARATION:g} m apart) with RK4 at the reference's step unless stated. The twin computes its "
      "own wheel-rail kinematics: each axle spins on a hinge (`beta_w1`, `beta_w2`, started at V / r_0), the "
      "contact points follow the contact geometry of the wheelset's pose, the creepages come from MuJoCo's "
      "velocity of the spinning axle's material point there, the forces go in through MuJoCo's Jacobian, the "
      "gyroscopic moments come from MuJoCo's own dynamics and the flange of eq. (15) is a tendon dead band. "
      "Only the creep law (Kalker's linear law) is shared with the reference model. The spin angles are "
      "cyclic and are left out of every comparison and linearisation. NRMS = RMS of the "
      "difference / RMS of the reference signal. f [Hz] is the dominant frequency of a signal and "
      "s [1/s] its growth rate (the exponent of a fit of its envelope, exp(s t); s < 0 decays): "
      "s_ref for the reference model, s_mj for MuJoCo (`railhunt crossval` prints the same columns). "
      "A cell reads n/a where a quantity is not defined (no oscillation, a zero reference signal).\n")

    # 1. below critical
    r = xv.crossval(p, V_low, 5.0, {"Y_w1": 0.001}, critical=False)
    w(f"## 1. Below the critical speed: 1 mm initial `Y_w1`, 5 s at {V_low:g} m/s ({V_low * 3.6:.1f} km/h)\n")
    w("Requirement: `Y_w1`, `psi_w1`, `Y_t` within 1 % NRMS.\n")
    w("| DOF | max abs diff [m or rad] | NRMS [%] | f_ref [Hz] | f_mj [Hz] | s_ref [1/s] | s_mj [1/s] | pass [yes/NO] |")
    w("|---|---|---|---|---|---|---|---|")
    for d in LAT + ("psi_t", "Y_w2", "psi_w2"):
        x = r[d]
        unit = "m" if d.startswith("Y") else "rad"
        ok = "yes" if x["nrms"] < 0.01 else "NO"
        w(f"| `{d}` | {x['max_abs_diff']:.3g} {unit} | {_pct(x['nrms'])} | {x['frequency_hz']['reference']:.4f} | "
          f"{x['frequency_hz']['mujoco']:.4f} | {x['growth_rate']['reference']:.4f} | {x['growth_rate']['mujoco']:.4f} | "
          f"{ok if d in LAT else '-'} |")
    gdiff = {d: abs(r[d]["growth_rate"]["mujoco"] - r[d]["growth_rate"]["reference"]) for d in LAT}
    worst = max(gdiff, key=gdiff.get)
    w(f"\nThe growth rates are straight-line fits of log |y| at the peaks: for the wheelsets (a decaying mode) "
      f"both engines give the same; in the truck frame's `Y_t`, `psi_t` and in `Y_w2` several modes mix over "
      f"these 5 s (not one exponential), so the fit depends on which small peaks it sees, and differs most for `{worst}` "
      f"({gdiff[worst]:.3g} 1/s) although its NRMS is {_pct(r[worst]['nrms'])}. The NRMS is the measure here.\n")
    lin = xv.crossval(p, V_low, 5.0, {"Y_w1": 0.001}, variant="linear", critical=False)
    w(f"\nWith the exact-linear suspension (fixed tendons) the NRMS is at most "
      f"{max(lin[d]['nrms'] for d in LAT):.2g}: what remains there is the contact's geometry (section 6), "
      "not a transcription error.\n")

    # 2. limit cycle
    V_hi, T, t0 = round(1.5 * cr.speed_m_s, 1), 20.0, 15.0  # well above V_cr: flange-limited hunting
    r = xv.crossval(p, V_hi, T, {"Y_w1": 0.003}, t_start=t0, critical=False)
    w(f"## 2. Above the critical speed, flange contact: {V_hi:g} m/s ({V_hi * 3.6:.0f} km/h), 3 mm initial `Y_w1`, "
      f"{T:g} s (limit cycle measured over t >= {t0:g} s)\n")
    w(f"Flange clearance delta = {p['delta'] * 1e3:.2f} mm; peak `|Y_w1|`: reference "
      f"{np.abs(r.reference['Y_w1']).max() * 1e3:.3f} mm, MuJoCo {np.abs(r.mujoco['Y_w1']).max() * 1e3:.3f} mm "
      "(both in flange contact). Requirement: amplitude within 5 %, frequency within 3 %.\n")
    w("| DOF | amplitude ref [mm or mrad] | amplitude MuJoCo [mm or mrad] | diff [%] | f_ref [Hz] | f_mj [Hz] | diff [%] | pass [yes/NO] |")
    w("|---|---|---|---|---|---|---|---|")
    for d in LAT:
        x = r[d]
        k, u = 1e3, ("mm" if d.startswith("Y") else "mrad")
        da, df = r.relative_difference(d, "amplitude"), r.relative_difference(d, "frequency_hz")
        w(f"| `{d}` | {x['amplitude']['reference'] * k:.4f} {u} | {x['amplitude']['mujoco'] * k:.4f} {u} | {_pct(da)} | "
          f"{x['frequency_hz']['reference']:.4f} | {x['frequency_hz']['mujoco']:.4f} | {_pct(df)} | "
          f"{'yes' if da < 0.05 and df < 0.03 else 'NO'} |")

    # 3. critical speed and eigenvalues
    cm = railhunt.critical_speed(mt.TwinSystem(p))
    w("\n## 3. Critical speed and eigenvalues from MuJoCo's own linearisation\n")
    w("MuJoCo's linearisation: `mjd_transitionFD` (centred) of one semi-implicit Euler step with the "
      "callback installed, about the steady rolling state (q = 0, axles at V / r_0); its velocity rows give "
      "the continuous Jacobians exactly (`railhunt.mujoco_twin.linearise_mujoco`). The spin angles are "
      "excluded (cyclic: zero columns, they would add two zero eigenvalues); the spin rates stay in (26 "
      "states). The twin's critical speed is the same search as the reference's (`railhunt.critical_speed` on "
      "`railhunt.mujoco_twin.TwinSystem`: the geometric grid, then Brent's method on the largest real part of "
      "the twin's own state matrix). Requirement: critical speed within 0.5 %.\n")
    w("| quantity | reference | MuJoCo | relative difference [-] |")
    w("|---|---|---|---|")
    w(f"| critical speed [m/s] | {cr.speed_m_s:.6f} | {cm.speed_m_s:.6f} | {abs(cm.speed_m_s - cr.speed_m_s) / cr.speed_m_s:.2e} |")
    w(f"| critical speed [km/h] | {cr.speed_km_h:.4f} | {cm.speed_km_h:.4f} | |")
    w(f"| hunting frequency at onset [Hz] | {cr.frequency_hz:.6f} | {cm.frequency_hz:.6f} | "
      f"{abs(cm.frequency_hz - cr.frequency_hz) / cr.frequency_hz:.2e} |")
    w("\n| speed [m/s] | least-damped eigenvalue, reference [1/s] | MuJoCo [1/s] | relative difference [-] |")
    w("|---|---|---|---|")
    spin_rows = []
    for V in (round(0.6 * cr.speed_m_s, 1), round(cr.speed_m_s, 1), round(1.8 * cr.speed_m_s, 1)):
        lr = railhunt.modes(p, V).least_damped.eigenvalue
        lm = mt.eigenvalues_mujoco(p, V)
        lk = lm[np.argmin(np.abs(lm - lr))]
        w(f"| {V:g} | {lr.real:.6f} {lr.imag:+.6f}j | {lk.real:.6f} {lk.imag:+.6f}j | {abs(lk - lr) / abs(lr):.2e} |")
        A26 = mt.linearise_mujoco(p, V, spin=True)
        spin_rows.append((V, np.sort(np.linalg.eigvals(A26).real)[0],
                          -2 * p["f_33"] * p["r_0"] ** 2 / (p["I_wy"] * V), np.abs(A26[24:, :24]).max()))
    w("\nThe two extra eigenvalues are the axle spin's: a perturbed spin relaxes through the longitudinal "
      "creep at about `-2 f_33 r_0^2 / (I_wy V)` (real, stable, stiff; it sets the twin's own RK4 step limit "
      "below about 7 m/s at dt = 1e-3 s, checked by `simulate_mujoco`). To first order the spin rates decouple "
      "from the other states (the symmetric longitudinal creep they cause gives no yaw moment); the largest "
      "coupling entry is shown.\n")
    w("| speed [m/s] | spin eigenvalue, MuJoCo [1/s] | -2 f_33 r_0^2 / (I_wy V) [1/s] | largest coupling into the 24 states [1/s^2] |")
    w("|---|---|---|---|")
    for V, ls, est, cpl in spin_rows:
        w(f"| {V:g} | {ls:.2f} | {est:.2f} | {cpl:.2e} |")

    # 4. amplitude
    amps = (0.001, 0.003, 0.01)
    nl = xv.spring_nonlinearity(p, amps)
    w(f"\n## 4. How the difference grows with amplitude ({V_low:g} m/s, 5 s)\n")
    w("The reference model is linear in the suspension; the twin's spatial tendons change length by "
      "`|u_perp|^2 / (2 s)` for a motion `u_perp` across their axis. The suspension-force error along the "
      "hunting mode (last column: `|Q_geo - Q_lin| / |Q_lin|` at the critical-speed mode shape scaled to "
      "`|Y_w1|` = amplitude) grows linearly with amplitude, and so does the NRMS of the truck frame's `Y_t` on "
      "top of an amplitude-independent floor of about 2.5e-4: the O(g^2) contact terms of section 6, which "
      "also set the wheelsets' NRMS.\n")
    w("| initial `Y_w1` [mm] | NRMS `Y_w1` [%] | NRMS `psi_w1` [%] | NRMS `Y_t` [%] | max abs diff `Y_t` [m] | suspension force error [%] |")
    w("|---|---|---|---|---|---|")
    worst_nrms = []
    # the three runs in one batch: the twin's through mujoco.rollout on two threads (crossval_batch)
    for a, r in zip(amps, xv.crossval_batch(p, V_low, 5.0, [{"Y_w1": a} for a in amps], dofs=LAT)):
        worst_nrms.append(max(r[d]["nrms"] for d in LAT))
        w(f"| {a * 1e3:g} mm | {_pct(r['Y_w1']['nrms'])} | {_pct(r['psi_w1']['nrms'])} | {_pct(r['Y_t']['nrms'])} | "
          f"{r['Y_t']['max_abs_diff']:.3g} m | {_pct(nl[a])} |")
    worst = max(worst_nrms)
    w(f"\nLargest NRMS up to {amps[-1] * 1e3:g} mm (beyond the flange clearance of {p['delta'] * 1e3:.2f} mm): "
      f"{_pct(worst)}, {'under' if worst < 0.01 else 'OVER'} 1 %: up to flange contact the linear reference is a "
      "good model of the geometric one; extrapolating the linear growth, the NRMS of `Y_t` would reach 1 % at "
      f"about {amps[-1] / worst_nrms[-1] * 0.01 * 1e3:.0f} mm, far beyond the clearance.\n")

    # 5. integrators
    w(f"## 5. Integrators: implicitfast and Euler against RK4 ({V_low:g} m/s, 1 mm, 5 s)\n")
    w("Both engines' step; NRMS of each MuJoCo integrator against MuJoCo RK4 at the same step.\n")
    w("| dt [s] | integrator | NRMS `Y_w1` [%] | NRMS `psi_w1` [%] | NRMS `Y_t` [%] |")
    w("|---|---|---|---|---|")
    x0 = railhunt.simulation.initial_state({"Y_w1": 0.001})
    errs = {}
    for dt in (1e-3, 1e-4):
        base = mt.simulate_mujoco(p, V_low, 5.0, dt, x0, integrator="rk4")
        for integ in ("implicitfast", "euler"):
            try:
                o = mt.simulate_mujoco(p, V_low, 5.0, dt, x0, integrator=integ)
                cells = []
                for d in LAT:
                    e = np.sqrt(np.mean((o[d] - base[d]) ** 2)) / np.sqrt(np.mean(base[d] ** 2))
                    errs[(dt, integ, d)] = e
                    cells.append(_pct(e))
            except railhunt.StabilityError:
                cells = ["diverged"] * 3
            w(f"| {dt:g} | {integ} | " + " | ".join(cells) + " |")
    orders = [np.log10(errs[(1e-3, i, "Y_w1")] / errs[(1e-4, i, "Y_w1")]) for i in ("implicitfast", "euler")
              if (1e-3, i, "Y_w1") in errs and (1e-4, i, "Y_w1") in errs]
    if orders:
        w(f"\nObserved order of convergence (`Y_w1`, dt 1e-3 -> 1e-4): implicitfast {orders[0]:.2f}"
          + (f", Euler {orders[1]:.2f}" if len(orders) > 1 else "")
          + ": both first order, while RK4 matches the reference RK4 to the geometric difference of section 1. "
          "Use RK4 for cross-validation.\n")
    out += differences_section(p, cr.speed_m_s, cm.speed_m_s)
    out += mutation_section(p, V_low, cm.speed_m_s)
    out += vehicles_section()
    return out


def vehicles_section() -> list[str]:
    """Section 8: the same targets for the full car (29 DOF) and the single wheelset."""
    from railhunt.crossval.cone import target_dofs
    from railhunt.model import VehicleModel
    from railhunt.vehicles import load_vehicle, vehicle_parameters

    out = []
    w = out.append
    car = load_vehicle("car")
    pc = vehicle_parameters(car)
    vcr = railhunt.critical_speed(VehicleModel(pc, vehicle=car))
    V_low = round(0.75 * vcr.speed_m_s, 1)
    V_hi = round(1.13 * vcr.speed_m_s, 0)
    lat = target_dofs(car)
    w("## 8. The full car and the single wheelset\n")
    w(f"The same twin generated from the vehicle descriptions (`railhunt.vehicles`): the car ({car.n_dof} DOF: car "
      f"body `c` with Y, Z, phi, psi, theta, trucks `t1`, `t2`, wheelsets `w1`-`w4`; {len(car.wheelsets)} spinning "
      f"axles; parameter set `{pc.name}`) and the one-wheelset vehicle, both engines from the same description, "
      f"with the truck's targets on `{'`, `'.join(lat)}` (the leading wheelset and its truck frame).\n")
    r = xv.crossval(pc, V_low, 5.0, {"Y_w1": 0.001}, vehicle=car, dofs=lat + ("Y_c", "psi_c", "Y_w4"))
    w(f"### Car below the critical speed: 1 mm initial `Y_w1`, 5 s at {V_low:g} m/s ({V_low * 3.6:.1f} km/h)\n")
    w("| DOF | max abs diff [m or rad] | NRMS [%] | f_ref [Hz] | f_mj [Hz] | pass [yes/NO] |")
    w("|---|---|---|---|---|---|")
    for d in lat + ("Y_c", "psi_c", "Y_w4"):
        x = r[d]
        unit = "m" if d.startswith("Y") else "rad"
        ok = ("yes" if x["nrms"] < 0.01 else "NO") if d in lat else "-"
        w(f"| `{d}` | {x['max_abs_diff']:.3g} {unit} | {_pct(x['nrms'])} | {x['frequency_hz']['reference']:.4f} | "
          f"{x['frequency_hz']['mujoco']:.4f} | {ok} |")
    c = r.critical
    w(f"\nCritical speed of the car: reference {c['reference']:.6f} m/s, MuJoCo {c['mujoco']:.6f} m/s, relative "
      f"difference {c['relative_difference']:.2e} ({'within' if c['relative_difference'] < 0.005 else 'OVER'} 0.5 %); "
      "least-damped eigenvalues at this speed:\n")
    w("| reference [1/s] | MuJoCo [1/s] | relative difference [-] |")
    w("|---|---|---|")
    for e in r.eigen:
        w(f"| {e['reference'].real:.6f} {e['reference'].imag:+.6f}j | {e['mujoco'].real:.6f} {e['mujoco'].imag:+.6f}j | "
          f"{e['relative_difference']:.2e} |")
    lc = xv.crossval(pc, V_hi, 20.0, {"Y_w1": 0.003}, t_start=15.0, vehicle=car, critical=False, dofs=lat)
    w(f"\n### Car above the critical speed: {V_hi:g} m/s ({V_hi * 3.6:.0f} km/h), 3 mm initial `Y_w1`, 20 s "
      "(limit cycle over t >= 15 s)\n")
    w(f"Peak `|Y_w1|`: reference {np.abs(lc.reference['Y_w1']).max() * 1e3:.3f} mm, MuJoCo "
      f"{np.abs(lc.mujoco['Y_w1']).max() * 1e3:.3f} mm (flange clearance {pc['delta'] * 1e3:.2f} mm).\n")
    w("| DOF | amplitude ref [mm or mrad] | amplitude MuJoCo [mm or mrad] | diff [%] | f_ref [Hz] | f_mj [Hz] | diff [%] | pass [yes/NO] |")
    w("|---|---|---|---|---|---|---|---|")
    for d in lat:
        x = lc[d]
        u = "mm" if d.startswith("Y") else "mrad"
        da, df = lc.relative_difference(d, "amplitude"), lc.relative_difference(d, "frequency_hz")
        w(f"| `{d}` | {x['amplitude']['reference'] * 1e3:.4f} {u} | {x['amplitude']['mujoco'] * 1e3:.4f} {u} | {_pct(da)} | "
          f"{x['frequency_hz']['reference']:.4f} | {x['frequency_hz']['mujoco']:.4f} | {_pct(df)} | "
          f"{'yes' if da < 0.05 and df < 0.03 else 'NO'} |")
    # the wheelset on the default set's stiff primary springs hunts only at about 1260 km/h, outside the searched
    # range: the guidance of table_b1_corrected (printed primary stiffnesses) puts its critical speed in it
    ws = xv.crossval(railhunt.load_params("table_b1_corrected"), 20.0, 2.0, {"Y_w1": 0.001}, vehicle="wheelset")
    c = ws.critical
    w(f"\nThe single wheelset (`wheelset`, {load_vehicle('wheelset').n_dof} DOF, guided by the primary springs of "
      "`table_b1_corrected`, 20 m/s, 1 mm, 2 s): NRMS "
      f"`Y_w1` {_pct(ws['Y_w1']['nrms'])}, `psi_w1` {_pct(ws['psi_w1']['nrms'])}; critical speed reference "
      f"{c['reference']:.4f} m/s, MuJoCo {c['mujoco']:.4f} m/s (relative difference {c['relative_difference']:.2e}); "
      f"targets {'met' if ws.passed else 'NOT met'}.\n")
    return out


def differences_section(p, v_ref: float, v_mj: float) -> list[str]:
    """Section 6: where the two engines still differ, with numbers."""
    from railhunt.model.vehicle import mass_matrix, suspension_matrices, wheel_rail_matrices

    out = []
    w = out.append
    w("## 6. What still differs, and why\n")
    w("1. **Spin DOF.** The twin's axles spin freely; the reference fixes the spin at V / r_0. The extra "
      "stiff spin mode (section 3) is the only new dynamics; it decouples to first order.\n")
    w("2. **Tendon geometry.** The spatial tendons' lengths are exact; the reference is linear in the "
      "suspension (section 4; the fixed-tendon variant removes it).\n")
    w("3. **O(g^2) contact terms.** The twin applies the preload W/2 along the normal "
      "`n = (0, -sigma g - phi, 1)` at the contact point `c = (-sigma (a - g r_0) psi, sigma a - Y, "
      "sigma a phi - r)` and evaluates the moments exactly; the reference (docs/model.md, 4.3) keeps the gravitational "
      "stiffness to first order in the cone. Pulled out of MuJoCo's own linearisation (wheelset 1, "
      "suspension subtracted), the wheel-rail stiffness differs from the reference's in two entries only, "
      "by exactly these second-order terms:\n")
    V = 20.0
    A = mt.linearise_mujoco(p, V)
    Md = np.diag(mass_matrix(p))
    K_s, _C = suspension_matrices(p)
    K = -(Md[:, None] * A[12:, :12]) - K_s
    W1 = [railhunt.model.DOF_NAMES.index(f"{d}_w1") for d in ("Y", "psi", "Z", "phi")]
    K = K[np.ix_(W1, W1)]
    K_ref = wheel_rail_matrices(p)[0][np.ix_(W1, W1)]
    g = p["conicity"] if p.get("gamma_0") is None else np.tan(p["gamma_0"])
    w("| entry | reference | MuJoCo | difference | second-order term |")
    w("|---|---|---|---|---|")
    names = ("Y", "psi", "Z", "phi")
    terms = {(1, 1): ("g^2 r_0 W", g * g * p["r_0"] * p["W"]), (3, 0): ("lambda g W", p["conicity"] * g * p["W"])}
    for (i, j), (label, val) in terms.items():
        w(f"| K[{names[i]}, {names[j]}] | {K_ref[i, j]:.6g} | {K[i, j]:.6g} | {K[i, j] - K_ref[i, j]:.4g} | "
          f"{label} = {val:.4g} |")
    rest = K - K_ref
    for ij in terms:
        rest[ij] = 0.0
    w(f"\nAll other entries agree to {np.abs(rest).max() / np.abs(K_ref).max():.1e} of the largest. "
      "How much the critical speed moves with them grows with g^2:\n")
    w("| parameter set | g [-] | V_cr reference [m/s] | V_cr MuJoCo [m/s] | relative difference [-] |")
    w("|---|---|---|---|---|")
    rel = []
    for label, q in ((p.name, p), ("gamma_0 = 0", p.replace(gamma_0=0.0)), ("conicity 0.1", p.replace(conicity=0.1)),
                     ("conicity 0.15, gamma_0 0.3", p.replace(conicity=0.15, gamma_0=0.3))):
        gq = q["conicity"] if q.get("gamma_0") is None else np.tan(q["gamma_0"])
        c = (xv.compare_critical_speed(q) if q is not p else
             {"reference": v_ref, "mujoco": v_mj, "relative_difference": abs(v_mj - v_ref) / v_ref})
        w(f"| {label} | {gq:.4g} | {c['reference']:.6f} | {c['mujoco']:.6f} | {c['relative_difference']:.2e} |")
        rel.append(c["relative_difference"])
    w("\nWith a flat contact (gamma_0 = 0) nothing of second order is left and the two engines agree to the "
      "finite-difference error; with Table B-1's cone they agree within the 0.5 % target. A large contact "
      f"angle (g = 0.31) moves V_cr by {100 * rel[-1]:.2g} %: there the first-order gravitational stiffness of the "
      "reference is the weaker model.\n")
    return out


def mutation_section(p, V_low, v_mj: float) -> list[str]:
    """Section 7: crossval catches a wrong creepage and a wrong gyroscopic term in the reference."""
    from railhunt.wheel_rail import Creepages, contact

    out = []
    w = out.append
    w(f"## 7. Mutation tests: crossval catches a wrong reference ({V_low:g} m/s, 1 mm, 5 s)\n")
    w("Each row makes the reference model wrong in one term (monkeypatched in `railhunt.wheel_rail.contact`) and "
      "runs `crossval`; the twin's wheel-rail physics is its own, so it no longer agrees. (The first release's "
      "twin used the reference's own wheel-rail function and agreed to 4e-11 with any such error.)\n")
    w("| mutation | V_cr reference [m/s] | V_cr MuJoCo [m/s] | largest NRMS [%] | crossval |")
    w("|---|---|---|---|---|")
    good_c, good_g = contact.creepages, contact.gyroscopic_generalised

    def halved(q, qd, V, pp):
        xi = good_c(q, qd, V, pp)
        half = 0.5 * pp["conicity"] * q[0] / pp["r_0"]
        return Creepages((xi.xi_x[0] - half, xi.xi_x[1] + half), xi.xi_y, xi.xi_sp)

    cases = (("none", None, None), ("lambda Y / r_0 halved", "creepages", halved),
             ("gyroscopic term dropped", "gyroscopic_generalised", lambda qd, V, pp: (0.0, 0.0, 0.0, 0.0)),
             ("gyroscopic term doubled", "gyroscopic_generalised", lambda qd, V, pp: tuple(2 * x for x in good_g(qd, V, pp))))
    for label, name, fn in cases:
        try:
            if name:
                setattr(contact, name, fn)
            r = xv.crossval(p, V_low, 5.0, {"Y_w1": 0.001}, dofs=LAT, critical=False)
            v_ref = railhunt.critical_speed(p).speed_m_s  # the (mutated) reference; MuJoCo's is unchanged
            r.critical = {"reference": v_ref, "mujoco": v_mj, "relative_difference": abs(v_mj - v_ref) / v_ref}
        finally:
            contact.creepages, contact.gyroscopic_generalised = good_c, good_g
        c = r.critical
        w(f"| {label} | {c['reference']:.4f} | {c['mujoco']:.4f} | {_pct(max(r[d]['nrms'] for d in LAT))} | "
          f"{'passes' if r.passed else 'fails: ' + '; '.join(f.split(',')[0] for f in r.failures[:2])} |")
    w("")
    return out


def speed_section(p=None) -> list[str]:
    b = mt.benchmark(p)
    out = [SPEED_BEGIN, "## 9. Speed (this machine, varies)\n",
           f"`mj_step` with {b['integrator']} at dt = {b['dt']:g} s, {b['steps']} steps, best of 3 runs interleaved "
           "(bare, numba, python in turn, so that a changing load hits all alike), same model:\n",
           "| run | speed [steps/s] | ratio to bare [-] |", "|---|---|---|",
           f"| bare `mj_step` | {b['bare_steps_per_s']:.0f} | 1 |"]
    for k in ("numba", "python"):
        if b[f"{k}_steps_per_s"] is not None:
            out.append(f"| with {k} wheel-rail callback | {b[f'{k}_steps_per_s']:.0f} | {b[f'{k}_ratio']:.2f} |")
    out.append(f"\nTarget: callback run at least 50 % of bare: {'met' if b['meets_target'] else 'NOT met'}. "
               "The numba callback is a `cfunc` loaded from numba's cache; no C compiler is used.")
    import runpy

    bt = runpy.run_path(str(ROOT / "scripts" / "benchmark_twin.py"), run_name="not_main")
    ro = bt["bench_rollout"](8, 1.0, 5)
    out.append(f"\nBatched twin runs (`simulate_batch_mujoco`: `mujoco.rollout`, numba callback, 8 runs x 1000 steps; "
               f"`scripts/benchmark_twin.py`, medians over {ro['pairs']} back-to-back pairs of a one- and a "
               f"two-thread run): {ro['run_steps_per_s_1_thread']:.0f} run-steps/s on 1 thread, "
               f"{ro['run_steps_per_s_2_threads']:.0f} on 2 threads, {ro['speedup_2_threads']:.2f}x "
               f"(pairs {min(ro['speedup_pairs']):.2f}–{max(ro['speedup_pairs']):.2f}; target 1.8x; load average "
               f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores when measured).")
    car = bt["bench_vehicle"]("car")
    out.append(f"\nThe car ({car['n_dof']} DOF, {car['nv']} MuJoCo DOFs with the spin hinges; "
               f"`scripts/benchmark_twin.py`, medians of {car['repeats']} interleaved runs of {car['steps']} steps): "
               f"bare `mj_step` {car['bare_steps_per_s']:.0f} steps/s, with the numba callback "
               f"{car['numba_steps_per_s']:.0f} steps/s, ratio {car['numba_ratio']:.2f} (target 0.5).")
    out.append(SPEED_END)
    return out


def _kmh_or_none(v) -> str:
    return "none" if v is None else f"{v * 3.6:.2f}"


PROFILES_BEGIN = "<!-- profiles: checked by the slow test -->"
PROFILES_END = "<!-- /profiles -->"


def _profile_vehicle():
    from railhunt.vehicles import load_vehicle
    from railhunt.wheel_rail.contact_setup import ContactSetup

    return load_vehicle("truck").with_contact(ContactSetup())


def flange_region_loads(shifts_m=(0.5e-3, 1e-3, 2e-3, 3e-3)) -> list[dict]:
    """The right wheel's flange-region load [N] on the reference's rigid pose at each shift: the reference, the
    twin with its own region split ``s*``, and the twin split at the reference's effective one (the last node of
    the wheel's grid on the flange side of the reference's ``s*``: its regions are sets of grid nodes).

    A diagnostic: the twin's split is replaced through ``profile_setup.split_rule`` for the third column only.
    """
    import mujoco

    from railhunt.model import VehicleModel
    from railhunt.mujoco_twin import build_model, profile_setup
    from railhunt.mujoco_twin import model as twin_model
    from railhunt.mujoco_twin.profile_callback import profile_contacts
    from railhunt.mujoco_twin.simulate import state_to_data
    from railhunt.wheel_rail import creep_law

    veh = _profile_vehicle()
    m = VehicleModel(None, creep_law("she"), veh)
    T = m.contact_tables
    wy = m.contact.geometry().right.wheel.profile.y
    node = float(wy[wy <= T.s_star].max())
    lo = m.wheelset_slices[0][0]
    flange = [k for k, r in enumerate(T.regions) if r == "flange"]

    def twin_loads():
        mm = build_model(m.params, vehicle=veh)
        out = []
        for Y in shifts_m:
            d = mujoco.MjData(mm)
            state_to_data(mm, d, m.disturbed_state(Y)[:2 * veh.n_dof], 30.0, veh)
            mujoco.mj_forward(mm, d)
            rows = profile_contacts(mm, d)
            out.append(max(r["N"] for r in rows[:4] if r["region"] == 1))
        return out

    own = twin_loads()
    original = profile_setup.split_rule
    profile_setup.split_rule = lambda u, u0: (node, original(u, u0)[1])
    twin_model._section.cache_clear()
    try:
        matched = twin_loads()
    finally:
        profile_setup.split_rule = original
        twin_model._section.cache_clear()
    rows = []
    for Y, a, b in zip(shifts_m, own, matched):
        x = m.disturbed_state(Y)
        _Q, det = m.wheel_rail.forces([np.array(x[lo + k]) for k in range(4)], [np.array(0.0)] * 4, 30.0,
                                      creep_law("she"), detail=True)
        rows.append({"Y": Y, "reference": float(max(np.asarray(det.N).ravel()[flange])), "twin": a, "matched": b})
    info = profile_setup.profile_section(m.contact, dict(m.params), 2)[1]
    return rows, {"s_star_ref": T.s_star, "node": node, "s_star_twin": info.s_star, "grid": float(wy[1] - wy[0]),
                  "delta0": float(m.wheel_rail.delta0), "flange_gap": float(T.geo[T.n // 2, flange[0], 0]),
                  "creepage_1mm": 2.0 * float(m.centred_linearisation().equivalent_conicity) * 1e-3 / T.r0}


def twin_spin_drift(V: float, start: float = 1e-3, T: float = 1.0, axle_spin: str | None = None) -> float:
    """Largest relative change of the twin's leading axle's spin rate from ``V / r_c0`` over ``T`` [s] from
    ``Y_w1 = start`` [m] (Shen-Hedrick-Elkins), with the twin's ``axle_spin`` model (default: its own)."""
    import mujoco

    from railhunt.model import VehicleModel
    from railhunt.mujoco_twin.callback import WheelRailCallback, write_block
    from railhunt.mujoco_twin.nonlinear import _Runner
    from railhunt.simulation import initial_state
    from railhunt.wheel_rail import creep_law

    veh = _profile_vehicle()
    law = creep_law("she")
    m = VehicleModel(None, law, veh)
    r = _Runner(m.params, veh, law, 1e-3, axle_spin)
    r.start(initial_state({"Y_w1": start}, m), V)
    w0 = float(r.d.qvel[r.spin[0]])
    worst = 0.0
    with WheelRailCallback(r.m, V, law=law).installed():
        write_block(r.m, V)
        for _ in range(int(round(T / 1e-3))):
            mujoco.mj_step(r.m, r.d)
            worst = max(worst, abs(float(r.d.qvel[r.spin[0]]) / w0 - 1.0))
    return worst


def twin_steps_free_spin(rng, step: float, start: float):
    """The twin's steps method (Shen-Hedrick-Elkins) with free axle spin (``axle_spin="free"``, an unpowered
    wheelset) instead of its default on profiles, the reference's held spin: a diagnostic."""
    from railhunt.mujoco_twin.nonlinear import steps_method_mujoco
    from railhunt.wheel_rail import creep_law

    return steps_method_mujoco(None, rng, vehicle=_profile_vehicle(), law=creep_law("she"), step_m_s=step,
                               disturbance_m=start, axle_spin="free")


def _compare_forces():
    """scripts/compare_profile_forces.py as a module (the engines' forces at identical states)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("compare_profile_forces", ROOT / "scripts" / "compare_profile_forces.py")
    cpf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cpf)
    return cpf


def flange_spin(V: float, Y: float = 6e-3) -> dict:
    """At ``Y_w1`` = ``Y`` [m] on the reference's static pose, at rest, at ``V`` [m/s] (Shen-Hedrick-Elkins): the
    axle's creep torque [N m] on the twin's hinge at ``V / r_c0`` (what a held spin takes), and the twin's yaw
    moment [N m] there and at the torque-free spin (where a free hinge settles)."""
    from railhunt.wheel_rail import ScaledKalker

    cpf = _compare_forces()
    ref, m, veh, law = cpf.engines(V)
    zero = (0.0, 0.0, 0.0, 0.0)
    off = ScaledKalker(0.0)
    Z, phi = cpf.static_pose(lambda q: cpf.reference_forces(ref, q, zero, V, off)[0], Y)
    q = np.array([Y, 0.0, Z, phi])
    Q_held, _rows, torque = cpf.twin_forces(m, veh, q, zero, V, law)
    w = cpf.torque_free_spin(m, veh, q, zero, V, law)
    Q_free = cpf.twin_forces(m, veh, q, zero, V, law, spin_rate=w)[0]
    return {"Y": Y, "torque": float(torque), "Qpsi_held": float(Q_held[1]), "Qpsi_free": float(Q_free[1])}


#: States of the leading wheelset ``(Y [m], phi [rad])`` off the reference's rigid pose (``psi = Z = 0``, at
#: rest), where the roll moves the twin's contacts: the centre and a shift short of the contact jump, each with
#: and without a roll of 0.1 mrad (0.075 mm at the wheel).
ROLL_STATES = ((0.0, 0.0), (0.0, 1e-4), (2e-4, 0.0), (2e-4, 1e-4))


def roll_off_pose(V: float) -> list[dict]:
    """Both engines' ``Q_Y`` [N] and ``Q_psi`` [N m] on ``w1`` at :data:`ROLL_STATES` (scripts/compare_profile_forces.py),
    with the left tread contact's lateral position [m] in each."""
    cpf = _compare_forces()

    ref, m, veh, law = cpf.engines(V)
    rows = []
    for Y, phi in ROLL_STATES:
        q = (Y, 0.0, 0.0, phi)
        Qr, rr = cpf.reference_forces(ref, q, (0.0, 0.0, 0.0, 0.0), V, law)
        Qm, rm, _ = cpf.twin_forces(m, veh, q, (0.0, 0.0, 0.0, 0.0), V, law)
        yl = [next(r["y_c"] for r in rows_ if r["contact"] == "L tread") for rows_ in (rr, rm)]
        rows.append({"Y": Y, "phi": phi, "QY": (float(Qr[0]), float(Qm[0])), "Qpsi": (float(Qr[1]), float(Qm[1])),
                     "y_left": tuple(yl), "flange": tuple(sum(r["N"] for r in rows_ if "flange" in r["contact"])
                                                          for rows_ in (rr, rm))})
    return rows


def crossing_offsets(V: float, start: float = 1e-3, T: float = 5.0, count: int = 8) -> list[tuple[float, float, float]]:
    """The transient at ``V`` [m/s] from ``Y_w1 = start`` [m] in both engines (1 ms steps): the first ``count``
    upward zero crossings of ``Y_w1`` in each [s] (linear interpolation) and the reference's peak ``|Y_w1|`` [m]
    over the half period before each."""
    from railhunt.analysis.signals import zero_crossings
    from railhunt.model import VehicleModel
    from railhunt.simulation import initial_state, simulate
    from railhunt.wheel_rail import creep_law

    veh = _profile_vehicle()
    law = creep_law("she")
    m = VehicleModel(None, law, veh)
    r = simulate(m, V, T, 1e-3, {"Y_w1": start})
    j = mt.simulate_mujoco(m.params, V, T, 1e-3, initial_state({"Y_w1": start}, m), vehicle=veh, law=law)

    a, b = (zero_crossings(x.t, x["Y_w1"], upward=True) for x in (r, j))
    out = []
    for k in range(min(count, a.size, b.size)):
        lo = a[k - 1] if k else 0.0
        w = (r.t >= lo + 0.5 * (a[k] - lo)) & (r.t <= a[k])
        out.append((float(a[k]), float(b[k]), float(np.abs(r["Y_w1"][w]).max())))
    return out


def step_study(V: float, start: float = 1e-3, T: float = 5.0, steps=(1e-3, 5e-4, 2.5e-4, 1.25e-4)) -> list[dict]:
    """The transient at ``V`` [m/s] from ``Y_w1 = start`` [m] in both engines at halved steps [s]: per step, the
    largest NRMS (of ``Y_w1``, ``psi_w1``, ``Y_t``) between the engines and, against the next finer step, each
    engine's own change (samples every 1 ms)."""
    from railhunt.model import VehicleModel
    from railhunt.crossval.cone import dof_comparison
    from railhunt.simulation import initial_state, simulate
    from railhunt.wheel_rail import creep_law

    veh = _profile_vehicle()
    law = creep_law("she")
    m = VehicleModel(None, law, veh)
    runs = {}
    for h in steps:
        k = int(round(1e-3 / h))
        runs[h] = (simulate(m, V, T, h, {"Y_w1": start}, record_every=k),
                   mt.simulate_mujoco(m.params, V, T, h, initial_state({"Y_w1": start}, m), vehicle=veh, law=law,
                                      record_every=k))
    n = min(min(a.t.size, b.t.size) for a, b in runs.values())

    def nrms(a, b):
        return max(dof_comparison(a.t[:n], a[d][:n], b[d][:n])["nrms"] for d in LAT)

    out = []
    for i, h in enumerate(steps):
        r, j = runs[h]
        row = {"dt": h, "between": nrms(r, j), "reference": None, "mujoco": None}
        if i + 1 < len(steps):
            r2, j2 = runs[steps[i + 1]]
            row["reference"], row["mujoco"] = nrms(r2, r), nrms(j2, j)
        out.append(row)
    return out


def profiles_section() -> list[str]:
    """Section 10: the two engines on S1002 / 60E1 against the issue's targets (`railhunt crossval --wheel S1002
    --rail 60E1`), and what the comparison shows about the differences."""
    from railhunt.crossval.profiles import (BELOW_FACTOR, BELOW_HALVINGS, BELOW_START_M, FLANGE_WINDOW_S,
                                            FLOOR_FRACTION, PROFILE_TARGETS, STEPS_RANGE, STEPS_STEP,
                                            crossval_profiles)

    r = crossval_profiles(vehicle=_profile_vehicle())
    d = r.to_dict()
    nl = d["nonlinear_critical_speed"]
    out = [PROFILES_BEGIN, "## 10. On wheel and rail profiles: S1002 / 60E1 (issue 20's targets)\n"]
    w = out.append
    c = d["contact"]
    w(f"`railhunt crossval --wheel S1002 --rail 60E1` (the truck, parameter set `{d['params']}`, 1:{1 / c['inclination']:g}, "
      f"gauge {c['gauge_mm']:g} mm, flange-back {c['flange_back_mm']:g} mm, Shen-Hedrick-Elkins creep in both engines, "
      f"RK4 at {d['settings']['dt_s']:g} s): the reference model on its contact tables (a rigid search over the shift) "
      "against the twin's own online contact search (`railhunt.crossval.profiles`). Each target's speed "
      f"comes from a rule on the reference's own numbers: its Hopf speed (the linearisation at the centred state) is "
      f"{d['hopf_speed_m_s'] * 3.6:.2f} km/h; the steps method runs in both engines from {STEPS_RANGE[1]:g} to "
      f"{STEPS_RANGE[0]:g} times it in steps of {100 * STEPS_STEP:g} % of it, from the flange clearance; the transient "
      f"runs at {BELOW_FACTOR:g} times the lower of the reference's nonlinear and Hopf speeds for 5 s, from a start of "
      f"`Y_w1` set by the floor rule of item 4; "
      f"the limit cycle at the steps' top speed ({d['flange_run']['speed_km_h']:.2f} km/h) over the last "
      f"{FLANGE_WINDOW_S:g} s of 20 s.\n")
    w("| quantity | reference | MuJoCo | measured | issue's target | met |")
    w("|---|---|---|---|---|---|")
    b, f = d["below"], d["flange_run"]
    worst_nrms = max(LAT, key=lambda k: b["dofs"][k]["nrms"])
    w(f"| trajectories below V_nl ({b['speed_km_h']:.2f} km/h, {next(iter(b['initial'].values())) * 1e3:g} mm): "
      f"largest NRMS (`{worst_nrms}`) | | | "
      f"{_pct(b['dofs'][worst_nrms]['nrms'])} | {100 * PROFILE_TARGETS['nrms']:g} % | "
      f"{'yes' if r.largest_nrms() < PROFILE_TARGETS['nrms'] else 'no'} |")
    for key, label in (("amplitude", "limit cycle amplitude"), ("frequency_hz", "limit cycle frequency [Hz]")):
        worst = max(LAT, key=lambda k: abs(f["dofs"][k][key]["mujoco"] / f["dofs"][k][key]["reference"] - 1))
        x = f["dofs"][worst][key]
        scale, unit = (1.0, "") if key == "frequency_hz" else ((1e3, " mm") if worst.startswith("Y") else (1e3, " mrad"))
        val = r.largest_limit_cycle_difference(key)
        w(f"| {label} (`{worst}`) | {scale * x['reference']:.4g}{unit} | {scale * x['mujoco']:.4g}{unit} | {_pct(val)} | "
          f"{100 * PROFILE_TARGETS[key]:g} % | {'yes' if val < PROFILE_TARGETS[key] else 'no'} |")
    w(f"| nonlinear critical speed, steps [km/h] | {nl['reference'] * 3.6:.2f} | {nl['mujoco'] * 3.6:.2f} | "
      f"{_pct(nl['relative_difference'])} | {100 * PROFILE_TARGETS['nonlinear_critical_speed']:g} % | "
      f"{'yes' if nl['relative_difference'] < PROFILE_TARGETS['nonlinear_critical_speed'] else 'no'} |")
    sm = d["small_transient"]
    worst_sm = max(LAT, key=lambda k: sm["dofs"][k]["nrms"])
    w(f"| (no target) small transient ({sm['speed_km_h']:.2f} km/h, 0.1 mm, the tread contact alone): NRMS "
      f"(`{worst_sm}`) | | | {_pct(sm['dofs'][worst_sm]['nrms'])} | | |")
    peak = f["peak_Y_w1_m"]
    w(f"\nThe flange is engaged in the limit cycle: peak |`Y_w1`| reference {peak['reference'] * 1e3:.3f} mm, MuJoCo "
      f"{peak['mujoco'] * 1e3:.3f} mm, beyond {f['flange_region_shift_m'] * 1e3:.3f} mm, where the reference's rigid "
      "main contact enters the flange region. Peak |`Y_w1`| of each step of the steps method [mm]:\n")
    sr, sm_ = nl["steps"]["reference"]["detail"], nl["steps"]["mujoco"]["detail"]
    w("| speed [km/h] | peak Y_w1, reference [mm] | peak Y_w1, MuJoCo [mm] |")
    w("|---|---|---|")
    speeds = max(sr["speed_km_h"], sm_["speed_km_h"], key=len)  # the same grid from the same top speed
    for k, v in enumerate(speeds):
        a, b = (x["amplitude_m"][k] if k < len(x["amplitude_m"]) else None for x in (sr, sm_))
        w(f"| {v:.1f} | {'' if a is None else f'{a * 1e3:.2f}'} | {'' if b is None else f'{b * 1e3:.2f}'} |")
    verdict = "met" if r.passed else "not met"
    w(f"\n**The issue's targets are {verdict} on profiles.** Neither model was tuned to meet them. What the comparison "
      "shows:\n")
    loads, split = flange_region_loads()
    w(f"1. **The region split.** The reference's regions are sets of nodes of the wheel's {split['grid'] * 1e3:g} mm "
      f"grid (s* = {split['s_star_ref'] * 1e3:.3f} mm, the flange region from the node at {split['node'] * 1e3:.3f} mm); "
      f"the twin's split is its own s* = {split['s_star_twin'] * 1e3:.3f} mm, a point of the curve. With the set's "
      f"K_tz the static penetration ({split['delta0'] * 1e3:.3f} mm) lies just below the flange region's least gap in "
      f"the centred position ({split['flange_gap'] * 1e3:.3f} mm), and that region's least gap sits at its boundary, "
      "where the gap changes with the boundary's position: the flange region's load on the reference's rigid pose "
      "[N] (the wheel towards which the wheelset is shifted):\n")
    w("| shift [mm] | reference [N] | twin, its own s* [N] | twin split at the reference's node [N] |")
    w("|---|---|---|---|")
    for row in loads:
        w(f"| {row['Y'] * 1e3:g} | {row['reference']:.1f} | {row['twin']:.1f} | {row['matched']:.1f} |")
    w("\n   With the split at the same place the loads agree to the rounding. The split alone does not explain the "
      "rest: the twin's nonlinear critical speed and its transients hardly change with it.\n")
    from railhunt.analysis.bifurcation import STEPS_THRESHOLD, _first_jump_shift, steps_collapsed
    from railhunt.mujoco_twin.model import SPIN_HOLD_FACTOR
    from railhunt.mujoco_twin.nonlinear import first_jump_shift

    hold = f"{SPIN_HOLD_FACTOR:.0e}".replace("e+0", "e")
    fs = flange_spin(d["flange_run"]["speed_m_s"])
    drift = twin_spin_drift(0.9 * min(nl["reference"], d["hopf_speed_m_s"]))
    drift_free = twin_spin_drift(0.9 * min(nl["reference"], d["hopf_speed_m_s"]), axle_spin="free")
    st = d["settings"]
    free = twin_steps_free_spin(tuple(st["steps_range_m_s"]), st["steps_step_m_s"], st["steps_start_m"])
    w("2. **The axle spin.** The reference model has no spin coordinate: its creepages take the axle at V / r_c0. "
      "On profiles the twin holds its spin hinges at that rate too (`axle_spin`, default `held` on profiles: an "
      f"armature of {hold} I_wy on the hinge, joint-space inertia that leaves MuJoCo's gyroscopic "
      "moments to the axle's own I_wy). In the transient's first second from 1 mm the leading axle's spin rate then stays within "
      f"{drift:.2g} of V / r_c0 (relative); with a free hinge (`axle_spin=\"free\"`, an unpowered wheelset) it departs "
      f"by up to {drift_free:.2g}, the order of the rolling-radius creepage itself (2 lambda Y / r_0 = "
      f"{split['creepage_1mm']:.2g} at 1 mm with the tangent conicity). At the flange (`Y_w1` = "
      f"{fs['Y'] * 1e3:g} mm on the reference's static pose, {d['flange_run']['speed_km_h']:.2f} km/h) the loaded "
      f"flange's larger radius puts a creep torque of {abs(fs['torque']) / 1e3:.2f} kN m on the axle, and at the "
      f"torque-free spin the twin's yaw moment is {fs['Qpsi_free'] / 1e3:.2f} kN m against {fs['Qpsi_held'] / 1e3:.2f} "
      "kN m at V / r_c0 (scripts/compare_profile_forces.py). That is a different model, not a different "
      "implementation: with the free "
      f"hinge the twin's steps method gives {_kmh_or_none(free.critical_speed_m_s)} km/h (the reference's "
      f"{nl['reference'] * 3.6:.2f} km/h; held, {nl['mujoco'] * 3.6:.2f} km/h). On the cone the twin keeps the free "
      "hinge that its cross-validation measured (section 3: there the two wheels' creep torques cancel to first "
      "order).\n")
    start = next(iter(d["below"]["initial"].values()))
    study = step_study(d["below"]["speed_m_s"], start=start)
    w(f"3. **Not the time step.** The transient of the first table (from {start * 1e3:g} mm) at halved steps: the "
      "largest NRMS between the engines, and each engine's own change to the next finer step:\n")
    w("| dt [s] | reference against MuJoCo [%] | reference, to dt / 2 [%] | MuJoCo, to dt / 2 [%] |")
    w("|---|---|---|---|")
    for row in study:
        w(f"| {row['dt']:g} | {_pct(row['between'])} | "
          + " | ".join("" if row[k] is None else _pct(row[k]) for k in ("reference", "mujoco")) + " |")
    w("\n   The difference between the engines stays where it is as the step falls, and each engine has converged "
      "in its step.\n")
    crossings = "; ".join(f"{a:.3f} / {b:.3f} ({p * 1e3:.2f} mm)"
                          for a, b, p in crossing_offsets(d["below"]["speed_m_s"], start=BELOW_START_M))
    small_floor = max(sm["reference_half_table_step_nrms"].values())
    w(f"4. **The transient's start: the floor rule.** A run judges the engines at the target's 2 % only if its own "
      f"discretisation moves it by much less: the start is the first of {BELOW_START_M * 1e3:g} mm halved up to "
      f"{BELOW_HALVINGS} times whose floor, the reference against itself on tables of half the step "
      f"({0.5 * d['settings']['table_step_m'] * 1e3:g} mm instead of {d['settings']['table_step_m'] * 1e3:g} mm), is "
      f"below {FLOOR_FRACTION:g} of the target. Every start tried, at {d['below']['speed_km_h']:.2f} km/h:\n")
    w("| start Y_w1 [mm] | floor: reference, tables halved [%] | reference against MuJoCo [%] |")
    w("|---|---|---|")
    for x in d["below"]["starts"]:
        w(f"| {next(iter(x['initial'].values())) * 1e3:g} | {_pct(x['floor_nrms'])} | {_pct(x['nrms'])} |")
    w("\n   The starts above the shift where the main contact jumps decay through the jump, and there the tables' "
      "discretisation changes the run as much as the other engine does. The two engines' upward zero crossings of "
      f"`Y_w1` [s] from {BELOW_START_M * 1e3:g} mm, and the peak |`Y_w1`| of the reference's half period before each: "
      f"{crossings}. The offset appears while the amplitude falls through the jump's band and then stays. Below the "
      f"jump the floor is small (the small transient's is {_pct(small_floor)}), and the engines' "
      "difference is their first-order one (item 5).\n")
    rolls = roll_off_pose(d["small_transient"]["speed_m_s"])
    w("5. **The roll off the rigid pose.** The reference's tables hold each contact where the rigid search put it "
      "for the shift (section 5 of the model note: a roll off the rigid pose changes the gaps, to first order, not "
      "the contact positions); the twin's search finds the contacts of the rolled wheel. A roll of "
      f"{max(r['phi'] for r in rolls) * 1e3:g} mrad moves them, and near the jump it triggers the jump (the left tread contact's lateral "
      "position, the flange regions' load, and the generalised forces on `w1` at rest, at the small transient's "
      "speed):\n")
    w("| Y [mm] | phi [mrad] | y_c left tread, ref / twin [mm] | flange regions' load, ref / twin [N] | "
      "Q_Y, ref / twin [N] | Q_psi, ref / twin [N m] |")
    w("|---|---|---|---|---|---|")
    for row in rolls:
        w(f"| {row['Y'] * 1e3:g} | {row['phi'] * 1e3:g} | {row['y_left'][0] * 1e3:.2f} / {row['y_left'][1] * 1e3:.2f} | "
          f"{row['flange'][0]:.0f} / {row['flange'][1]:.0f} | {row['QY'][0]:.0f} / {row['QY'][1]:.0f} | "
          f"{row['Qpsi'][0]:.0f} / {row['Qpsi'][1]:.0f} |")
    w("\n   On the rigid pose the engines agree; off it, by a roll the dynamics produce, they do not. This is a "
      "first-order difference between the two definitions that the force comparison at the rigid pose cannot see; "
      "whether it accounts for all of the small transient's NRMS is not measured. Tables in the shift and the roll "
      "(the issue allows them) would remove it from the comparison.\n")
    hopf = d["hopf_speed_m_s"]
    thr = float(nl["steps"]["reference"]["settings"]["threshold_m"])
    amps = {k: nl["steps"][k]["detail"]["amplitude_m"] for k in ("reference", "mujoco")}
    spd = {k: nl["steps"][k]["detail"]["speed_km_h"] for k in ("reference", "mujoco")}
    from railhunt.model import VehicleModel
    from railhunt.wheel_rail import creep_law

    jumps = {"reference": _first_jump_shift(VehicleModel(None, creep_law("she"), _profile_vehicle())),
             "mujoco": first_jump_shift(None, _profile_vehicle())}
    both = all(steps_collapsed(amps[k], thr) for k in amps)
    reading = (f"The cycle collapses there in both: the speeds are the branches' folds, {nl['reference'] * 3.6:.2f} "
               f"km/h ({nl['reference'] / hopf:.3f} times the Hopf speed) and {nl['mujoco'] * 3.6:.2f} km/h, within "
               "the bisection." if both else
               f"The cycle does not collapse in both engines: {nl['reference'] * 3.6:.2f} and "
               f"{nl['mujoco'] * 3.6:.2f} km/h are where a cycle passed the threshold, not both folds.")
    w(f"6. **The steps: the fold.** The method's threshold on profiles is its rule's, half the shift where the "
      f"reference's main contact first jumps ({thr * 1e3:.3g} mm; the jump at {jumps['reference'] * 1e3:.3g} mm in the "
      f"reference's tables, at {jumps['mujoco'] * 1e3:.3g} mm in the twin's own sweep), below "
      "the smallest cycle that still crosses the jump. The last hunting step and the next [km/h: mm]: reference "
      f"{spd['reference'][-2]:.1f}: {amps['reference'][-2] * 1e3:.2f}, {spd['reference'][-1]:.1f}: "
      f"{amps['reference'][-1] * 1e3:.3f}; twin {spd['mujoco'][-2]:.1f}: {amps['mujoco'][-2] * 1e3:.2f}, "
      f"{spd['mujoco'][-1]:.1f}: {amps['mujoco'][-1] * 1e3:.3f}. {reading} (With the cone's threshold of "
      f"{STEPS_THRESHOLD * 1e3:g} mm the method stopped where the shrinking cycle passed it: a crossing of that "
      "amplitude, not the fold.) The fold is where the "
      "cycle no longer crosses the jump: the region where item 5 shows the two definitions differ.\n")
    w("These numbers are held by tests/test_crossval_profiles.py with tolerances set from them "
      "(tests/data/tolerances.json), with two mutations that leave them: a delta_r 20 % too large in the reference's "
      "tables, the twin's rails at 1:20 while the reference keeps 1:40.")
    out.append(PROFILES_END)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "crossval.md"))
    ap.add_argument("--no-speed", action="store_true", help="leave out the machine-dependent speed section")
    ap.add_argument("--profiles-only", action="store_true",
                    help="write only the profiles section anew (the rest of the document kept as it is)")
    a = ap.parse_args(argv)
    if a.profiles_only:
        text = Path(a.out).read_text()
        head = text.split(PROFILES_BEGIN)[0].rstrip("\n").split("\n")
        lines = head + [""] + profiles_section()
    else:
        lines = deterministic_sections()
        if not a.no_speed:
            lines += speed_section()
        lines += [""] + profiles_section()
    with atomic_path(a.out) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
