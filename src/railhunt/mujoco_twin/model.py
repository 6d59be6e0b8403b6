"""Compile the MuJoCo twin of a vehicle for a parameter set: ``models/<vehicle>/<vehicle>.xml`` + ``MjSpec``.

The XML holds the topology (bodies, joints, sites, tendons, visuals) and the
default numbers; :func:`build_spec` writes every value of a
:class:`~railhunt.parameters.ParameterSet` into it (masses, inertias, body
and site positions, tendon stiffness, damping and rest length, visual sizes,
and the whole set as ``<numeric>`` fields that the wheel-rail callback reads),
in the way MuJoCo's own ``sysid`` code modifies an ``MjSpec``. So
``--set K_px=...`` changes both engines. A bundled vehicle (``truck``,
``car``, ``wheelset``) loads its file from ``models/``; a user's vehicle file
is turned into MJCF in memory by :func:`railhunt.mujoco_twin.mjcf.vehicle_mjcf`.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Mapping

import mujoco
import numpy as np

from ..errors import RailhuntError
from ..model.geometry import body_origin, coefficient, spring_elements
from ..parameters import ParameterSet
from ..resources import model_dir, model_file
from ..vehicles import Vehicle, Wheelset, load_vehicle, vehicle_parameters
from .mjcf import (
    maxwell_dynprm,
    BLOCK,
    TENDON_SEPARATION,
    axle_name,
    body_inertia,
    contact_sites,
    default_block,
    mujoco_body_names,
    site_positions,
    spin_marker_geoms,
    vehicle_mjcf,
    visual_geoms,
    wheelset_inertias,
)
from .passive import held_off

__all__ = ["MODEL_DIR", "TRUCK_XML", "SCENE_XML", "INTEGRATORS", "build_spec", "build_model", "params_from_model",
           "vehicle_xml", "model_parameters", "AXLE_SPINS", "SPIN_HOLD_FACTOR", "profile_info", "profile_section_of", "PROFILE_USERDATA"]

#: models/truck of the repository (the Menagerie-style folder of the twin), shipped in the wheel.
MODEL_DIR = model_dir("truck")
TRUCK_XML = model_file("truck", "truck.xml")
SCENE_XML = model_file("truck", "scene.xml")
#: Integrators the twin offers, by name.
INTEGRATORS = {
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
}
VARIANTS = ("geometric", "linear")
#: The axle spin models of the twin. ``"held"``: the spin rate stays at the rolling state's ``V / r_c0``, the
#: reference model's assumption (the paper's 12 DOF have no spin coordinate: its longitudinal creepages take the
#: axle at its nominal rate). ``"free"``: the torque-free axle of an unpowered wheelset, whose rate the
#: longitudinal creep torque changes. The default (``axle_spin=None``) is ``"held"`` on profiles and ``"free"`` on
#: the cone: on the cone the spin perturbation decouples from the lateral dynamics to first order (the creep
#: torques of the two wheels cancel; docs/crossval.md section 3) and the twin keeps the free hinge its cone
#: cross-validation measured; on profiles the flange's larger rolling radius gives the axle a creep torque of
#: first order (7.9 kN m at the flange, 185 km/h), and a free hinge there is a different model from the
#: reference's (its yaw moment 30 % larger at the flange: docs/crossval.md section 10).
AXLE_SPINS = ("held", "free")
#: A held spin is the limit of an infinite polar inertia: the spin hinge's armature is this many times ``I_wy``.
#: Armature is joint-space inertia only: it does not enter the gyroscopic moments, which MuJoCo computes from the
#: axle body's own ``I_wy`` and its rate. Under the largest creep torque measured on S1002 / 60E1 (7.9 kN m, the
#: flange engaged at 185 km/h) the rate of an axle of Table B-1's ``I_wy`` changes by 6e-9 of ``V / r_0`` a
#: second, against rolling-radius creepages of 1e-4 and more (tests/test_twin_axle_spin.py).
SPIN_HOLD_FACTOR = 1e8


def vehicle_xml(vehicle: "Vehicle | str | None" = None) -> Path | None:
    """``models/<vehicle>/<vehicle>.xml`` of a bundled vehicle; None for a user's vehicle file."""
    veh = load_vehicle(vehicle)
    if veh.source != "bundled":
        return None
    return model_file(veh.name, f"{veh.name}.xml")


def model_parameters(params: ParameterSet | None, vehicle: "Vehicle | str | None" = None) -> ParameterSet:
    """The parameter set of a twin run: ``params``, or the vehicle's default set; checked against the vehicle."""
    from ..model.statics import check_axle_load

    veh = load_vehicle(vehicle)
    p = vehicle_parameters(veh, params)
    check_axle_load(veh, p)
    return p


def build_spec(
    params: ParameterSet | None = None,
    dt: float = 1e-3,
    integrator: str = "rk4",
    variant: str = "geometric",
    separation: float = TENDON_SEPARATION,
    xml_path: str | Path | None = None,
    vehicle: "Vehicle | str | None" = None,
    axle_spin: str | None = None,
) -> mujoco.MjSpec:
    """Load a vehicle's model file (default the truck's ``truck.xml``) and write a parameter set into it.

    Parameters
    ----------
    params : ParameterSet, optional
        Parameters (default: the vehicle's set, ``table_b1_rule`` for the truck).
    dt : float
        Time step [s].
    integrator : {"rk4", "implicitfast", "euler"}
        MuJoCo integrator.
    variant : {"geometric", "linear"}
        ``"geometric"`` (default): spatial tendons between the sites, lever
        arms from positions. ``"linear"``: each spatial tendon replaced by a
        fixed tendon whose joint coefficients are its lever arms at q = 0,
        the exact linear model of the reference.
    separation : float
        Distance between the two sites of each tendon [m] (= rest length).
    xml_path : path, optional
        Model file (default ``models/<vehicle>/<vehicle>.xml`` of a bundled
        vehicle; for a user's vehicle file the MJCF is generated in memory).
        It must be a railhunt model of ``vehicle``.
    vehicle : Vehicle or str, optional
        The vehicle (:func:`railhunt.vehicles.load_vehicle`; default the truck).
    axle_spin : {"held", "free"}, optional
        The axle spin model (:data:`AXLE_SPINS`): held at the rolling state's rate (the reference model's), or
        free (torque-free, an unpowered wheelset). Default: held on profiles, free on the cone.

    Returns
    -------
    mujoco.MjSpec
    """
    veh = load_vehicle(vehicle)
    p = model_parameters(params, veh)
    if integrator not in INTEGRATORS:
        raise RailhuntError(f"integrator {integrator!r}: allowed {', '.join(INTEGRATORS)}")
    if variant not in VARIANTS:
        raise RailhuntError(f"variant {variant!r}: allowed {', '.join(VARIANTS)}")
    if axle_spin is None:
        axle_spin = "held" if veh.contact_setup() is not None else "free"
    if axle_spin not in AXLE_SPINS:
        raise RailhuntError(f"axle_spin {axle_spin!r}: allowed {', '.join(AXLE_SPINS)}")
    if not (np.isfinite(dt) and dt > 0):
        raise RailhuntError(f"dt = {dt!r} s: must be finite and > 0")
    if not (np.isfinite(separation) and separation > 0):
        raise RailhuntError(f"separation = {separation!r} m: must be finite and > 0")
    if xml_path is None:
        xml_path = vehicle_xml(veh)
    if xml_path is None:
        spec = _from_string(vehicle_mjcf(veh, p, separation), veh.source or veh.name)
    else:
        xml_path = Path(xml_path)
        if not xml_path.is_file():
            raise RailhuntError(f"MuJoCo model {str(xml_path)!r} not found")
        try:
            spec = mujoco.MjSpec.from_file(str(xml_path))
        except ValueError as exc:
            raise RailhuntError(f"MuJoCo model {str(xml_path)!r} cannot be read: {str(exc).strip().splitlines()[0]}") from None
        _check_railhunt_spec(spec, veh, str(xml_path))
    spec.option.timestep = float(dt)
    spec.option.integrator = INTEGRATORS[integrator]
    names = mujoco_body_names(veh)
    for member in veh.members:
        b = member.name
        body = spec.body(names[b])
        body.pos = body_origin(b, p, veh)
        if not isinstance(member, Wheelset):
            mass, inertia = body_inertia(b, p, veh)
        else:
            (mass, inertia), (m_ax, I_ax) = wheelset_inertias(p)
            axle = spec.body(axle_name(names[b]))
            axle.mass, axle.inertia, axle.ipos = m_ax, I_ax, (0.0, 0.0, 0.0)
            spec.joint(f"beta_{b}").armature = SPIN_HOLD_FACTOR * p["I_wy"] if axle_spin == "held" else 0.0
            for name, pos in contact_sites(b, p).items():
                spec.site(name).pos = pos
            for name, (_typ, size, pos, _rgba) in spin_marker_geoms(b, p, veh).items():
                g = spec.geom(name)
                g.size, g.pos = list(size), pos
            fl = spec.tendon(f"flange_{b}")
            fl.stiffness = [p["K_rail"], 0.0, 0.0]
            fl.springlength = [-p["delta"], p["delta"]]
        body.mass = mass
        body.inertia = inertia
        body.ipos = (0.0, 0.0, 0.0)
    for name, (_body, pos) in site_positions(p, separation, veh).items():
        spec.site(name).pos = pos
    for name, (_b, _typ, size, pos, _z, _rgba) in visual_geoms(p, veh).items():
        g = spec.geom(name)
        g.size = list(size) + [0.0] * (3 - len(size))
        g.pos = pos
    _write_numerics(spec, p, veh)
    for e in spring_elements(p, veh):
        t = spec.tendon(e.name)
        t.stiffness = [coefficient(p, e.stiffness_key), 0.0, 0.0]
        t.damping = [coefficient(p, e.parallel_damping_key), 0.0, 0.0]
        t.springlength = [0.0, 0.0] if e.torsional else [separation, separation]
        if e.series_key is not None:  # a damper with a series spring: its actuator's k and c
            a = spec.actuator(e.name)
            prm = list(a.dynprm)
            prm[:3] = maxwell_dynprm(p, e)
            a.dynprm = prm
        if e.bump_key is not None and e.dead_band_key is not None:  # bump stop: dead band of +-clearance about the rest length
            tb = spec.tendon(f"{e.name}_bump")
            c = p[e.dead_band_key]
            tb.stiffness = [p[e.bump_key], 0.0, 0.0]
            tb.springlength = [separation - c, separation + c]
    if variant == "linear":
        _make_linear(spec, p, veh)
    if veh.contact_setup() is not None:
        _make_profiles(spec, p, veh)
    return spec


#: Size of ``mjData.userdata`` of a profile model: the first derailment (flag, wheelset, Y [m], u [m], side).
PROFILE_USERDATA = 8


def profile_info(params: ParameterSet | None = None, vehicle: "Vehicle | str | None" = None):
    """What the twin's build derives for the vehicle's profile contact (:class:`.profile_setup.ProfileInfo`);
    None on the cone. Cached per set-up and the keys it reads."""
    veh = load_vehicle(vehicle)
    setup = veh.contact_setup()
    if setup is None:
        return None
    p = model_parameters(params, veh)
    return _section(setup, *_section_keys(p), len(veh.wheelsets))[1]


def profile_section_of(params: ParameterSet | None = None, vehicle: "Vehicle | str | None" = None):
    """``(section, info)``: the profile section of the vehicle's twin (a read-only array, the layout of
    :mod:`.profile_layout`, offsets from its first slot) and :func:`profile_info`'s record; None on the cone."""
    veh = load_vehicle(vehicle)
    setup = veh.contact_setup()
    if setup is None:
        return None
    p = model_parameters(params, veh)
    return _section(setup, *_section_keys(p), len(veh.wheelsets))


_SECTION_KEYS = ("r_0", "mu", "polach_kA", "polach_kS", "polach_A", "polach_B")


def _section_keys(p: Mapping[str, float]) -> tuple[float, ...]:
    return tuple(float(p.get(k, 0.0)) for k in _SECTION_KEYS)


@functools.lru_cache(maxsize=32)
def _section(setup, r_0, mu, kA, kS, A, B, n_wheelsets):
    from .profile_setup import profile_section

    keys = dict(zip(_SECTION_KEYS, (r_0, mu, kA, kS, A, B)))
    section, info = profile_section(setup, keys, n_wheelsets)
    section.setflags(write=False)
    return section, info


def _make_profiles(spec: mujoco.MjSpec, p: Mapping[str, float], veh: Vehicle) -> None:
    """The profile contact (issue 20): the profile section after the block, a contact site per region, no
    flange tendon (the flange is the flange region's contact), userdata for the derailment stop."""
    from .mjcf import SIDES
    from .profile_layout import PROFILE_MAGIC

    section, _info = _section(veh.contact_setup(), *_section_keys(p), len(veh.wheelsets))
    block = default_block(p, veh)
    block[0] = PROFILE_MAGIC
    num = spec.numeric(BLOCK)
    num.data = block + [float(x) for x in section]
    num.size = len(block) + section.size
    names = mujoco_body_names(veh)
    for w in veh.wheelsets:
        spec.delete(spec.tendon(f"flange_{w.name}"))
        body = spec.body(names[w.name])
        for side, sgn in SIDES:
            body.add_site(name=f"contact_{w.name}_{side}_flange", pos=[0.0, sgn * p["a"], -p["r_0"]], size=[0.03, 0, 0],
                          rgba=[0.1, 0.3, 0.95, 1.0], group=3)
    spec.nuserdata = max(int(spec.nuserdata), PROFILE_USERDATA)


def _from_string(xml: str, where: str) -> mujoco.MjSpec:
    try:
        return mujoco.MjSpec.from_string(xml)
    except ValueError as exc:  # pragma: no cover - the generator writes valid MJCF
        raise RailhuntError(f"MJCF of vehicle {where!r} does not load: {str(exc).strip().splitlines()[0]}") from None


def _check_railhunt_spec(spec: mujoco.MjSpec, veh: Vehicle, where: str) -> None:
    """One-line error if ``spec`` is not a railhunt model of ``veh`` (block, bodies, joints, tendons)."""
    if spec.numeric(BLOCK) is None:
        raise RailhuntError(f"MuJoCo model {where!r} has no <numeric name={BLOCK!r}>: not a railhunt model")
    names = mujoco_body_names(veh)
    need = [("body", names[m.name]) for m in veh.members]
    need += [("body", axle_name(names[w.name])) for w in veh.wheelsets]
    need += [("joint", n) for n in veh.dof_names] + [("joint", f"beta_{w.name}") for w in veh.wheelsets]
    need += [("tendon", f"flange_{w.name}") for w in veh.wheelsets]
    for kind, n in need:
        if getattr(spec, kind)(n) is None:
            raise RailhuntError(f"MuJoCo model {where!r} has no {kind} {n!r}: not a railhunt model of vehicle {veh.name!r}")


def _write_numerics(spec: mujoco.MjSpec, p: Mapping[str, float], veh: Vehicle | None = None) -> None:
    """The parameter set as ``<numeric>`` fields, after the callback block (added where missing)."""
    existing = {n.name for n in spec.numerics}
    spec.numeric(BLOCK).data = default_block(p, veh)
    for key, value in p.items():
        if key not in existing:  # a key the file does not have (e.g. a new parameter)
            spec.add_numeric(name=key, data=[float(value)])
        else:
            spec.numeric(key).data = [float(value)]
    # the block's parameter addresses follow the order of the compiled model, so
    # they are rewritten from names at install time (railhunt.mujoco_twin.callback)


def _make_linear(spec: mujoco.MjSpec, p: Mapping[str, float], veh: Vehicle) -> None:
    """Replace every spatial tendon by a fixed tendon with its q = 0 lever arms."""
    from ..model.geometry import elongation_jacobian

    names = veh.dof_names
    for e in spring_elements(p, veh):
        if e.torsional:  # already a fixed tendon on the joint angles, exact
            continue
        old = spec.tendon(e.name)
        k, c = old.stiffness[0], old.damping[0]
        spec.delete(old)
        g = elongation_jacobian(e, p, veh)
        t = spec.add_tendon()
        t.name = e.name
        t.stiffness = [k, 0.0, 0.0]
        t.damping = [c, 0.0, 0.0]
        t.springlength = [0.0, 0.0]
        for j, coef in enumerate(g):
            if coef != 0.0:
                t.wrap_joint(names[j], float(coef))
        if e.bump_key is not None and e.dead_band_key is not None:
            spec.delete(spec.tendon(f"{e.name}_bump"))
            tb = spec.add_tendon()
            tb.name = f"{e.name}_bump"
            tb.stiffness = [p[e.bump_key], 0.0, 0.0]
            c = p[e.dead_band_key]
            tb.springlength = [-c, c]
            for j, coef in enumerate(g):
                if coef != 0.0:
                    tb.wrap_joint(names[j], float(coef))


def build_model(params: ParameterSet | None = None, **kw) -> mujoco.MjModel:
    """Compiled ``MjModel`` of the twin for a parameter set (see :func:`build_spec`).

    The compiler evaluates the dynamics once; any ``mjcb_passive`` installed
    by someone else is held off (and restored) so that it cannot act on, or
    fail on, the model being compiled. railhunt's compiled callback stays
    (:func:`railhunt.mujoco_twin.passive.held_off`): twin runs on other
    threads keep their wheel-rail forces.
    """
    spec = build_spec(params, **kw)
    with held_off():
        try:
            return spec.compile()
        except ValueError as exc:  # MuJoCo compiler error
            raise RailhuntError(f"MuJoCo could not compile the model: {str(exc).strip().splitlines()[0]}") from None


def params_from_model(m: mujoco.MjModel) -> dict[str, float]:
    """The parameter values stored in a compiled model's ``<numeric>`` fields (plain floats)."""
    out = {}
    for i in range(m.nnumeric):
        adr = m.numeric_adr[i]
        out[m.numeric(i).name] = float(m.numeric_data[adr])
    return out
