"""The two engines' wheel-rail forces on profiles at identical states of the leading wheelset (a diagnostic).

Both engines are put in the same state of wheelset ``w1`` (``Y, psi, Z, phi`` and their rates; the frame and
the other wheelset at rest; speed ``V``) and their generalised wheel-rail forces on ``w1`` (``Q_Y, Q_psi, Q_Z,
Q_phi`` [N, N m, N, N m]) are compared, with each contact's normal load, contact angle, position, rolling
radius, creepages, Kalker coefficients and creep forces:

- the reference: :class:`railhunt.wheel_rail.profile_contact.forces.ProfileContact` of
  :class:`railhunt.model.profile_model.ProfileVehicleModel` (``forces(..., detail=True)``);
- the twin: the Python backend of its wheel-rail callback (:class:`railhunt.mujoco_twin.WheelRailCallback`
  ``forces``) on a MuJoCo model built for the same vehicle, with a creep law that records what each contact
  gives it, and :func:`railhunt.mujoco_twin.profile_callback.profile_contacts` for the geometry.

The reference's ``Z`` and ``phi`` are free coordinates (its gap is linearised about the rigid pose of its tables),
the twin's are free joints: each engine's own static pose at a shift ``Y`` (:func:`static_pose`: ``Z, phi`` where
the contact's vertical force balances the axle load and its roll moment vanishes, creep off) is found first; then
both engines are compared at the reference's pose, at the twin's pose and in motion.

What it shows on S1002 / 60E1 (184.94 km/h, Shen-Hedrick-Elkins; tests/test_profile_engine_forces.py holds it):

- with the twin's axle at the reference's spin ``V / r_c0``, ``Q_Y`` and ``Q_psi`` agree within 1 % (most within
  0.5 %) at every shift from 0.1 mm to 6 mm, at rest, yawed and in motion; what differs beyond that is the flange
  region's load from 0.3 mm to 4 mm (450 N more in the twin: its region split ``s*``, docs/crossval.md section 10),
  which moves ``Q_Z`` by up to 480 N and ``Q_phi`` by up to 300 N m;
- the twin's spin hinge then takes the torque ``-sum(r_c F_x)`` (up to 7.9 kN m at 6 mm): the reference's fixed
  spin holds the axle against it, i.e. drives it, while a free hinge settles within milliseconds to the spin
  where it vanishes (:func:`torque_free_spin`, 0.6 % slower at 6 mm); there the twin's yaw moment is 30 % larger
  and its lateral force 30 % smaller than at ``V / r_c0``. The two spins agree on the cone and to first order at
  the centre, not on the flange, where the mean rolling radius of the axle departs from ``r_c0``. This is why the
  twin on profiles holds its spin by default (``build_model(..., axle_spin="held")``, the reference's model);
  :func:`free_spin_forces` (the reference at its torque-free spin) and :func:`crossval_with_spin` (the twin with
  free hinges) measure the other choice.

Usage: ``python scripts/compare_profile_forces.py [--speed-kmh 184.94] [--detail]`` (about a minute). No doc is
written.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

#: Shifts of the leading wheelset [m]: the centre to the flange.
SHIFTS = (0.0, 1e-4, 2e-4, 3e-4, 5e-4, 1e-3, 2e-3, 4e-3, 5e-3, 5.5e-3, 6e-3)
#: Contact labels of the reference's tables (right tread, right flange, left tread, left flange).
LABELS = ("R tread", "R flange", "L tread", "L flange")


class Recorder:
    """A creep law that runs ``law`` and records each call's creepages, mapping, load and forces (the twin)."""

    def __init__(self, law):
        self.law = law
        self.calls: list[dict] = []

    def __getattr__(self, name):
        return getattr(self.law, name)

    def forces(self, xi, p, normal=None, speed=None):
        F = self.law.forces(xi, p, normal=normal, speed=speed)
        self.calls.append({"xi": (xi.xi_x[0], xi.xi_y[0], xi.xi_sp[0]), "N_n": normal[0],
                           "f": tuple(p[k] for k in ("f_11", "f_12", "f_22", "f_33")),
                           "ab": (p["contact_a"], p["contact_b"]), "F": (F.F_x[0], F.F_y[0], F.M_z[0])})
        return F


def engines(speed_m_s: float, law_name: str = "she"):
    """``(reference model, twin model, vehicle, law)`` of the truck on S1002 / 60E1 (the crossval's set-up)."""
    from railhunt.model import VehicleModel
    from railhunt.mujoco_twin import build_model
    from railhunt.mujoco_twin.model import model_parameters
    from railhunt.vehicles import load_vehicle
    from railhunt.wheel_rail import creep_law
    from railhunt.wheel_rail.contact_setup import ContactSetup

    veh = load_vehicle("truck").with_contact(ContactSetup())
    p = model_parameters(None, veh)
    law = creep_law(law_name)
    return VehicleModel(p, law, veh), build_model(p, vehicle=veh), veh, law


def reference_forces(ref, q, qd, V, law):
    """``(Q (4,), rows)`` of the reference at the wheelset state ``q, qd``: rows per contact (:data:`LABELS`)."""
    Q, det = ref.wheel_rail.forces([np.array(v, float) for v in q], [np.array(v, float) for v in qd], V, law,
                                   detail=True)
    T = ref.contact_tables
    N = np.asarray(det.N)
    coef = ref.wheel_rail.coefficients(np.asarray(det.normal), T.at(np.asarray(q[0], float))[2])
    rows = []
    for k, lab in enumerate(LABELS):
        rows.append({"contact": lab, "N": float(N[k]), "N_n": float(det.normal[k]), "gap": float(det.gap[k]),
                     "tan_gamma": float(det.tan_gamma[k]), "y_c": float(det.y_c[k]), "r_c": float(det.r_c[k]),
                     "xi": tuple(float(x[k]) for x in det.creepages), "F": tuple(float(f[k]) for f in det.forces),
                     "f": tuple(float(coef[c][k]) for c in ("f_11", "f_12", "f_22", "f_33"))})
    return np.array([float(x) for x in Q]), rows


def twin_forces(m, veh, q, qd, V, law, spin_rate=None):
    """``(Q (4,), rows, spin torque)`` of the twin (Python backend) at the state of ``w1`` (``q, qd``), the rest at
    rest; the axles at ``V / r_c0`` unless ``spin_rate`` [rad/s] is given."""
    import mujoco

    from railhunt.mujoco_twin import WheelRailCallback
    from railhunt.mujoco_twin.callback import spin_joint_addresses
    from railhunt.mujoco_twin.profile_callback import profile_contacts
    from railhunt.mujoco_twin.simulate import reference_addresses, state_to_data

    n = veh.n_dof
    x = np.zeros(2 * n + len(veh.state_names) - 2 * n)
    lo = veh.dof_names.index("Y_w1")
    x[lo:lo + 4] = q
    x[n + lo:n + lo + 4] = qd
    d = mujoco.MjData(m)
    state_to_data(m, d, x, V, veh)
    _sq, sv = spin_joint_addresses(m)
    if spin_rate is not None:
        d.qvel[sv[0]] = spin_rate
    rec = Recorder(law)
    cb = WheelRailCallback(m, V, law=rec, backend="python")
    F = cb.forces(d.qpos.copy(), d.qvel.copy())
    _qa, va = reference_addresses(m, veh)
    Q = np.array([F[va[lo + k]] for k in range(4)])
    with cb.installed():  # the block's speed for profile_contacts' damping rate
        mujoco.mj_forward(m, d)
        contacts = profile_contacts(m, d)
    wb = m.body("wheelset1").id
    centre = d.xpos[wb].copy()
    loaded = [c for c in contacts if c["N"] > 0.0]
    calls = rec.calls[:len([c for c in loaded if c["wheelset"] == "w1"])]
    rows = []
    it = iter(calls)
    for c in contacts:
        if c["wheelset"] != "w1":
            continue
        lab = ("R " if c["side"] == "right" else "L ") + ("tread" if c["region"] == 0 else "flange")
        row = {"contact": lab, "N": c["N"], "N_n": c["N_n"], "gap": c["gap"], "tan_gamma": math.tan(c["gamma"]),
               "y_c": c["point"][1] - centre[1], "r_c": c["radius"], "x_c": c["point"][0] - centre[0],
               "xi": (0.0, 0.0, 0.0), "F": (0.0, 0.0, 0.0), "f": (0.0, 0.0, 0.0, 0.0)}
        if c["N"] > 0.0:
            call = next(it)
            row.update(xi=call["xi"], F=call["F"], f=call["f"])
        rows.append(row)
    return Q, rows, float(F[sv[0]])


def static_pose(forces, Y, guess=(0.0, 0.0)):
    """``(Z, phi)`` [m, rad] at which ``forces(q) -> Q`` gives ``Q_Z = Q_phi = 0`` at the shift ``Y`` (Newton)."""
    z = np.array(guess, float)
    h = np.array([1e-8, 1e-8])
    for _ in range(30):
        f0 = forces((Y, 0.0, z[0], z[1]))[[2, 3]]
        J = np.empty((2, 2))
        for k in range(2):
            dz = np.zeros(2)
            dz[k] = h[k]
            J[:, k] = (forces((Y, 0.0, z[0] + dz[0], z[1] + dz[1]))[[2, 3]] - f0) / h[k]
        step = np.linalg.solve(J, -f0)
        z += step
        if np.all(np.abs(step) < [1e-12, 1e-12]):
            break
    return z


def _fmt_rows(tag, rows):
    out = []
    for r in rows:
        if r["N"] <= 0.0 and r["gap"] > 1e-2:
            continue
        out.append(f"    {tag:<4} {r['contact']:<9} N={r['N']:10.1f} gap={r['gap'] * 1e3:8.4f}mm "
                   f"tg={r['tan_gamma']:8.5f} y_c={r['y_c'] * 1e3:9.3f} r_c={r['r_c'] * 1e3:8.4f} "
                   f"xi=({r['xi'][0]:+.3e},{r['xi'][1]:+.3e},{r['xi'][2]:+.3e}) "
                   f"F=({r['F'][0]:+9.1f},{r['F'][1]:+9.1f},{r['F'][2]:+8.2f}) f11={r['f'][0]:.4g} f33={r['f'][3]:.4g}")
    return out


def torque_free_spin(m, veh, q, qd, V, law):
    """The twin's spin rate [rad/s] at which its spin hinge takes no torque at the state ``q, qd`` (secant from
    ``V / r_c0``): where its free hinge settles (within milliseconds: ``I_wy V / (r^2 sum f_33)``)."""
    from railhunt.mujoco_twin.simulate import spin_rate

    a = spin_rate(m, V)
    fa = twin_forces(m, veh, q, qd, V, law)[2]
    b = a * (1.0 - 1e-4)
    fb = twin_forces(m, veh, q, qd, V, law, spin_rate=b)[2]
    for _ in range(40):
        if fb == fa:
            break
        a, fa, b = b, fb, b - fb * (b - a) / (fb - fa)
        fb = twin_forces(m, veh, q, qd, V, law, spin_rate=b)[2]
        if abs(fb) < 1e-6:
            break
    return b


#: The states compared at each shift: ``(name, psi [rad], rates (Y', psi', Z', phi'))``.
STATES = (("rest", 0.0, (0.0, 0.0, 0.0, 0.0)), ("psi=1mrad", 1e-3, (0.0, 0.0, 0.0, 0.0)),
          ("Yd=0.05", 0.0, (0.05, 0.0, 0.0, 0.0)), ("psid=0.05", 0.0, (0.0, 0.05, 0.0, 0.0)))


def main(argv=None):
    from railhunt.mujoco_twin.simulate import spin_rate
    from railhunt.wheel_rail import ScaledKalker

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed-kmh", type=float, default=184.94)
    ap.add_argument("--law", default="she")
    ap.add_argument("--detail", action="store_true", help="per-contact rows at every state")
    a = ap.parse_args(argv)
    V = a.speed_kmh / 3.6
    ref, m, veh, law = engines(V, a.law)
    off = ScaledKalker(0.0)
    zero = (0.0, 0.0, 0.0, 0.0)
    w0 = spin_rate(m, V)
    print(f"V = {V:.3f} m/s ({a.law}); reference r0 = {ref.contact_tables.r0 * 1e3:.4f} mm, s* = "
          f"{ref.contact_tables.s_star * 1e3:.4f} mm; twin spin V / r_c0 = {w0:.4f} rad/s")
    print("Q = (Q_Y [N], Q_psi [N m], Q_Z [N], Q_phi [N m]) on w1; 'twin' with its axle at V / r_c0 (the "
          "reference's spin), 'twin free' at its torque-free spin")
    for Y in SHIFTS:
        zr = static_pose(lambda q: reference_forces(ref, q, zero, V, off)[0], Y)
        zt = static_pose(lambda q: twin_forces(m, veh, q, zero, V, off)[0], Y)
        print(f"Y = {Y * 1e3:.2f} mm: static pose (creep off) reference Z = {zr[0] * 1e6:.3f} um, phi = "
              f"{zr[1] * 1e6:.3f} urad; twin Z = {zt[0] * 1e6:.3f} um, phi = {zt[1] * 1e6:.3f} urad")
        for pose_name, zz in (("ref pose", zr), ("twin pose", zt)):
            for state_name, psi, qd in STATES:
                q = (Y, psi, zz[0], zz[1])
                Qr, rr = reference_forces(ref, q, qd, V, law)
                Qt, rt, torque = twin_forces(m, veh, q, qd, V, law)
                w = torque_free_spin(m, veh, q, qd, V, law)
                Qf = twin_forces(m, veh, q, qd, V, law, spin_rate=w)[0]
                fl = [r["N"] for r in rr + rt if r["contact"] == "L flange"]
                print(f"  {pose_name:<9} {state_name:<9} ref ({Qr[0]:+9.1f},{Qr[1]:+9.1f},{Qr[2]:+8.1f},"
                      f"{Qr[3]:+8.1f})  twin ({Qt[0]:+9.1f},{Qt[1]:+9.1f},{Qt[2]:+8.1f},{Qt[3]:+8.1f}) "
                      f"torque {torque:+7.0f}  twin free ({Qf[0]:+9.1f},{Qf[1]:+9.1f}) spin {w / w0 - 1:+.2e}  "
                      f"N_Lflange {fl[0]:7.0f}/{fl[1]:7.0f}")
                if a.detail or (state_name == "rest" and pose_name == "ref pose"):
                    print("\n".join(_fmt_rows("ref", rr) + _fmt_rows("twin", rt)))




def crossval_with_spin(axle_spin: str = "free", split_at_reference_node: bool = False):
    """``railhunt crossval --wheel S1002 --rail 60E1``'s comparison with the twin's ``axle_spin`` model in every
    model the twin builds for it (default ``"free"``: the torque-free axle, not the default on profiles, which
    holds the spin at the reference's ``V / r_c0``): returns :meth:`ProfileCrossval.to_dict`.

    With ``split_at_reference_node`` the twin's region split is also put at the reference's effective one (the
    last node of the wheel's grid on the flange side of the reference's ``s*``, as scripts/make_crossval_doc.py's
    ``flange_region_loads`` does), through ``profile_setup.split_rule``."""
    from railhunt.crossval import profiles as cp
    from railhunt.mujoco_twin import nonlinear, profile_setup, simulate
    from railhunt.mujoco_twin import model as twin_model
    from railhunt.vehicles import load_vehicle
    from railhunt.wheel_rail.contact_setup import ContactSetup

    originals = {mod: mod.build_model for mod in (nonlinear, simulate)}

    def with_spin(original):
        def build(*args, **kwargs):
            kwargs["axle_spin"] = axle_spin
            return original(*args, **kwargs)
        return build

    veh = load_vehicle("truck").with_contact(ContactSetup())
    split = profile_setup.split_rule
    if split_at_reference_node:
        from railhunt.model import VehicleModel
        from railhunt.wheel_rail import creep_law

        ref = VehicleModel(None, creep_law("she"), veh)
        wy = ref.contact.geometry().right.wheel.profile.y
        node = float(wy[wy <= ref.contact_tables.s_star].max())
        profile_setup.split_rule = lambda u, u0: (node, split(u, u0)[1])
        twin_model._section.cache_clear()
    for mod, f in originals.items():
        mod.build_model = with_spin(f)
    try:
        return cp.crossval_profiles(vehicle=veh).to_dict()
    finally:
        for mod, f in originals.items():
            mod.build_model = f
        profile_setup.split_rule = split
        twin_model._section.cache_clear()


def free_spin_forces(contact, iterations: int = 8):
    """``contact.forces`` of a reference :class:`ProfileContact` with the axle at its torque-free spin (a diagnostic).

    At each state the spin ``V / r0'`` is the one at which the contact forces' moment about the axle,
    ``sum(-r_c F_x - x_c F_z - sigma sin(gamma) M_z)``, vanishes (secant in ``r0'``, per state of the batch): the
    twin's free hinge in its quasi-static limit (it settles within milliseconds), instead of the note's
    ``Omega = V / r_c0``. ``r0'`` replaces ``r_c0`` in every creepage, as the spin does.
    """
    base = type(contact).forces
    r0 = float(contact.r0)

    def torque(q, qd, V, law, r):
        contact.r0 = r
        try:
            Q, det = base(contact, q, qd, V, law, detail=True)
        finally:
            contact.r0 = r0
        s = contact.tables.sigma
        t = det.tan_gamma
        sin = t / np.sqrt(1.0 + t * t)
        Fx, Fy, Mz = det.forces
        psi = np.asarray(q[1], float)[..., None]
        xc = -psi * (det.y_c - s * det.r_c * t)
        Fz = det.N + s * sin * Fy
        return np.sum(-det.r_c * Fx - xc * Fz - s * sin * Mz, axis=-1)

    def forces(q, qd, V, law, tangent: bool = False, detail: bool = False):
        shape = np.broadcast(*[np.asarray(v) for v in q]).shape
        a = np.full(shape + (1,), r0)
        b = a * (1.0 + 1e-4)
        fa, fb = torque(q, qd, V, law, a), torque(q, qd, V, law, b)
        for _ in range(iterations):
            den = np.where(fb == fa, 1.0, fb - fa)
            c = np.where((fb == fa)[..., None], b, b - (fb / den)[..., None] * (b - a))
            a, fa, b = b, fb, c
            fb = torque(q, qd, V, law, b)
            if np.all(np.abs(fb) < 1e-2):  # [N m]: a spin error below 1e-9 relative
                break
        contact.r0 = b
        try:
            return base(contact, q, qd, V, law, tangent=tangent, detail=detail)
        finally:
            contact.r0 = r0

    return forces


def flange_run_free_spin(duration: float = 20.0, window: float = 5.0, dt: float = 1e-3):
    """The crossval's flange run (the steps' top speed, 184.94 km/h, from the flange clearance) of the reference
    with the torque-free spin (:func:`free_spin_forces`, numpy path) against the twin with free hinges:
    per target DOF the limit cycle's amplitude and frequency (:func:`railhunt.crossval.cone.dof_comparison`) over
    the last ``window`` [s]; ``(speed [m/s], rows)``. About 13 minutes (the numpy path, a secant per evaluation)."""
    from railhunt.analysis import critical_speed
    from railhunt.crossval.cone import dof_comparison, target_dofs
    from railhunt.crossval.profiles import STEPS_RANGE
    from railhunt.mujoco_twin.simulate import simulate_mujoco
    from railhunt.simulation import simulate

    ref, _m, veh, law = engines(1.0)
    V = STEPS_RANGE[1] * critical_speed(ref.centred_linearisation()).speed_m_s
    x0 = ref.disturbed_state(ref.flange_clearance_m)[:2 * veh.n_dof]
    free = ref.wheel_rail
    free.forces = free_spin_forces(free)
    r = simulate(ref, V, duration, dt, dict(zip(ref.state_names, x0)), backend="numpy")
    from railhunt.mujoco_twin import build_model

    mu = simulate_mujoco(ref.params, V, duration, dt, x0, vehicle=veh, law=law,
                         model=build_model(ref.params, dt=dt, vehicle=veh, axle_spin="free"))
    rows = {d: dof_comparison(r.t, r[d], mu[d], duration - window) for d in target_dofs(veh)}
    return V, rows


if __name__ == "__main__":
    main()
