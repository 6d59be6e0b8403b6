"""Cross-validation of the two engines on wheel and rail profiles (issue 20, item 3's targets).

The reference model (:class:`railhunt.model.profile_model.ProfileVehicleModel`: contact tables from a rigid
search over the lateral shift) and the twin (its own online contact search on the profile curves, no table)
are run on the same vehicle, parameters, profiles and creep law, and compared on the three targets of the
issue (:data:`PROFILE_TARGETS`), each at a speed chosen by a stated rule from the reference's own numbers:

1. **The nonlinear critical speed**, by the steps method in both engines with the same settings
   (:func:`railhunt.analysis.bifurcation.steps_method`, :func:`railhunt.mujoco_twin.steps_method_mujoco`):
   speeds from :data:`STEPS_RANGE` times the reference's Hopf speed (its linearisation at the centred state),
   steps of :data:`STEPS_STEP` times it, the leading wheelset started at the reference's flange clearance
   (the shift where its rigid main contact reaches 60 degrees), the threshold of
   :func:`railhunt.analysis.bifurcation.default_threshold` on the reference's tables (half the shift of the
   first jump of the main contact). Target: within 3 %.
2. **Trajectories below the nonlinear critical speed**: both engines at :data:`BELOW_FACTOR` times the lower of
   the reference's nonlinear critical speed and its Hopf speed (the steps method's criterion can stop above the
   Hopf speed where the reference's branch relaxes slowly, docs/profile-model.md section 10: there the centred
   state is already unstable), from ``Y_w1`` = :data:`BELOW_START_M`, :data:`BELOW_RUN_S`; the NRMS
   of :func:`railhunt.crossval.cone.dof_comparison` (RMS of the difference over the RMS of the
   reference's signal, the cone's definition) of the target DOFs. Target: within 2 %.
   The start is the first of ``Y_w1`` = :data:`BELOW_START_M` halved 0 to :data:`BELOW_HALVINGS` times whose
   floor, the reference against itself with its tables at half the step (:func:`table_step_floor`), is below
   :data:`FLOOR_FRACTION` of the target: on S1002 / 60E1 a transient that decays through the contact's jump is
   moved by the tables' discretisation as much as by the other engine, and cannot judge the engines at 2 %.
   Every start tried is reported with its floor and the engines' NRMS (``below["starts"]``).
   Beside it, not one of the issue's targets, the same at :data:`BELOW_FACTOR` times the Hopf speed from a
   start ten times smaller (:data:`SMALL_START_M`): a motion on the tread alone (the flange region carries
   nothing), the check of the two engines' first-order agreement that the mutation tests use.
3. **The limit cycle with the flange engaged**: both engines at the top of the steps range (the highest speed
   the steps method hunts at, where its limit cycle is the largest), from the same flange-clearance start,
   :data:`FLANGE_RUN_S`, compared over the last :data:`FLANGE_WINDOW_S`: amplitude (within 5 %) and
   frequency (within 3 %) of the target DOFs. The flange counts as engaged where the reference's peak
   ``|Y_w1|`` in the window reaches the shift at which the rigid main contact of the tables enters the
   flange region (the wheel's profile beyond ``s*``); a run where it does not is reported as a failure.

Only the creep law and the profile curves are shared; a wrong table in the reference or a wrong placement in
the twin shows up here (tests/test_crossval_profiles.py, by mutation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..errors import RailhuntError
from ..simulation import DEFAULT_DT, initial_state, simulate
from ..vehicles import Vehicle, load_vehicle
from .cone import dof_comparison, target_dofs

__all__ = ["PROFILE_TARGETS", "ProfileCrossval", "crossval_profiles", "flange_region_shift", "small_transient",
           "SMALL_START_M", "table_step_floor", "FLOOR_FRACTION", "BELOW_HALVINGS",
           "BELOW_FACTOR", "BELOW_START_M", "BELOW_RUN_S", "STEPS_RANGE", "STEPS_STEP", "FLANGE_RUN_S",
           "FLANGE_WINDOW_S"]

#: The issue's targets on S1002 / 60E1 (relative): trajectories' NRMS below the nonlinear critical speed, the
#: limit cycle's amplitude and frequency with the flange engaged, the nonlinear critical speeds by steps.
PROFILE_TARGETS = {"nrms": 0.02, "amplitude": 0.05, "frequency_hz": 0.03, "nonlinear_critical_speed": 0.03}
#: The transient's speed: this fraction of the lower of the reference's nonlinear critical speed (steps method)
#: and its Hopf speed.
BELOW_FACTOR = 0.9
#: The transient's first start, ``Y_w1`` [m] (the cone's cross-validation's default start) and length [s].
BELOW_START_M = 1e-3
BELOW_RUN_S = 5.0
#: The transient's start is halved (at most :data:`BELOW_HALVINGS` times) until the run's floor, the reference
#: against itself on tables of half the step (:func:`table_step_floor`), is below this fraction of the NRMS
#: target: a run whose own discretisation moves it by the target's size cannot judge the engines at that size.
FLOOR_FRACTION = 0.1
BELOW_HALVINGS = 6
#: The small transient's start, ``Y_w1`` [m]: the tread contact alone (at S1002 / 60E1's centred pose the flange
#: region's least gap, 0.80 mm, is above the static penetration, 0.78 mm, and a shift of 0.1 mm keeps it so).
SMALL_START_M = 1e-4
#: The steps method's range and step, in units of the reference's Hopf speed (the linearisation at the centred
#: state): the range of docs/profile-model.md's steps run, a step of 2 % of the Hopf speed.
STEPS_RANGE = (0.4, 1.5)
STEPS_STEP = 0.02
#: The flange run's length and the window of its limit cycle [s] (the cone's flange run's).
FLANGE_RUN_S = 20.0
FLANGE_WINDOW_S = 5.0


def flange_region_shift(model) -> float | None:
    """The shift [m] at which the rigid main contact of the reference's tables first lies in a flange region.

    Over the shifts towards the left wheel's flange (the right-hand half of the tables, left wheel's contacts),
    the contact of least gap on the rigid pose; the first shift where it is a ``"flange"`` region's (None: a
    wheel of one region, or the main contact stays on the tread up to the tables' range).
    """
    T = model.contact_tables
    j = T.n // 2
    left = np.flatnonzero(T.sigma > 0)
    main = left[np.argmin(T.geo[j:, left, 0], axis=1)]
    hit = np.flatnonzero(np.array([T.regions[k] == "flange" for k in main]))
    return float(T.y[j + hit[0]]) if hit.size else None


def _rel(a: float | None, b: float | None) -> float:
    if a is None or b is None:
        return 0.0 if a is None and b is None else math.inf
    return abs(a - b) / abs(b)


def _f(x):
    return float(x) if x is not None and math.isfinite(float(x)) else None


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return _f(x)
    return x


@dataclass
class ProfileCrossval:
    """Outcome of :func:`crossval_profiles` (speeds [m/s], times [s], amplitudes [m or rad]).

    Attributes
    ----------
    vehicle, params, law : str
        What was compared.
    contact : dict
        The profile set-up (wheel, rail, inclination, gauge, flange-back [mm]).
    hopf_speed_m_s : float
        The reference's linear critical speed at the centred state (the steps' unit).
    steps : dict
        ``{"reference": MethodResult, "mujoco": MethodResult}`` of the steps method.
    below, flange : dict
        Each run's ``speed_m_s``, ``duration_s``, ``initial``, ``t_start_s`` and ``dofs`` (per DOF
        :func:`~railhunt.crossval.cone.dof_comparison`); the flange run adds ``peak_Y_w1_m``
        (reference, MuJoCo) and ``flange_region_shift_m``.
    """

    vehicle: str
    params: str
    law: str
    contact: dict[str, Any]
    hopf_speed_m_s: float | None
    steps: dict[str, Any]
    below: dict[str, Any] | None
    flange: dict[str, Any] | None
    target_dofs: tuple[str, ...]
    settings: dict[str, Any] = field(default_factory=dict)
    small: dict[str, Any] | None = None

    def small_nrms(self) -> float:
        """Largest NRMS of the target DOFs in the small transient (tread contact alone; inf: no run)."""
        if self.small is None:
            return math.inf
        return max(self.small["dofs"][d]["nrms"] for d in self.target_dofs)

    # ------------------------------------------------------------------ the measured agreement
    @property
    def nonlinear_critical_speed(self) -> dict[str, Any]:
        """Both engines' nonlinear critical speeds by steps [m/s] and their relative difference."""
        r = self.steps["reference"].critical_speed_m_s
        m = self.steps["mujoco"].critical_speed_m_s
        # where an engine's steps method finds none, the target cannot be met (inf; the failure says why)
        rel = math.inf if r is None or m is None else _rel(m, r)
        return {"reference": r, "mujoco": m, "relative_difference": rel}

    def largest_nrms(self) -> float:
        """Largest NRMS of the target DOFs in the run below the nonlinear critical speed (inf: no run)."""
        if self.below is None:
            return math.inf
        return max(self.below["dofs"][d]["nrms"] for d in self.target_dofs)

    def largest_limit_cycle_difference(self, key: str) -> float:
        """Largest relative difference of ``"amplitude"`` or ``"frequency_hz"`` of the target DOFs in the flange
        run (inf: no run)."""
        if self.flange is None:
            return math.inf
        return max(_rel(self.flange["dofs"][d][key]["mujoco"], self.flange["dofs"][d][key]["reference"])
                   for d in self.target_dofs)

    @property
    def flange_engaged(self) -> bool:
        """True if the reference's limit cycle reaches the shift where the rigid contact enters the flange region."""
        if self.flange is None or self.flange["flange_region_shift_m"] is None:
            return False
        return self.flange["peak_Y_w1_m"]["reference"] >= self.flange["flange_region_shift_m"]

    def measured(self) -> dict[str, float]:
        """The four agreements the targets judge (relative): NRMS, amplitude, frequency, V_nl by steps."""
        return {"nrms": self.largest_nrms(), "amplitude": self.largest_limit_cycle_difference("amplitude"),
                "frequency_hz": self.largest_limit_cycle_difference("frequency_hz"),
                "nonlinear_critical_speed": self.nonlinear_critical_speed["relative_difference"]}

    def checks(self) -> list[dict[str, Any]]:
        """One row per target: ``name``, ``measured``, ``target``, ``passed`` (and why not, where it is not)."""
        rows = []
        for name, value in self.measured().items():
            target = PROFILE_TARGETS[name]
            rows.append({"name": name, "measured": value, "target": target, "passed": bool(value < target)})
        rows.append({"name": "flange_engaged", "measured": None if self.flange is None else
                     self.flange["peak_Y_w1_m"]["reference"], "target": None if self.flange is None else
                     self.flange["flange_region_shift_m"], "passed": self.flange_engaged})
        return rows

    @property
    def failures(self) -> list[str]:
        """The targets missed, one line each (empty: all met)."""
        out = []
        for c in self.checks():
            if c["passed"]:
                continue
            if c["name"] == "flange_engaged":
                out.append("flange not engaged: the reference's peak |Y_w1| "
                           f"{_mm(c['measured'])} mm below the flange region's shift {_mm(c['target'])} mm")
            else:
                out.append(f"{c['name']}: {_pct(c['measured'])} >= {100 * c['target']:g} %")
        if self.below is not None and not self.below.get("floor_met", True):
            out.append(f"the transient's floor stays at or above {100 * FLOOR_FRACTION * PROFILE_TARGETS['nrms']:g} % "
                       "at every start: its NRMS does not judge the engines")
        for engine, r in self.steps.items():
            if r.critical_speed_m_s is None:
                out.append(f"steps method of the {engine}: {r.detail.get('failure', 'no nonlinear critical speed')}")
        return out

    @property
    def passed(self) -> bool:
        return not self.failures

    # ------------------------------------------------------------------ output
    def to_dict(self) -> dict[str, Any]:
        def steps(r):
            return {"critical_speed_m_s": r.critical_speed_m_s,
                    "critical_speed_km_h": None if r.critical_speed_m_s is None else r.critical_speed_m_s * 3.6,
                    "seconds": r.seconds, "settings": r.settings, "detail": r.detail}

        nl = self.nonlinear_critical_speed
        return _clean({
            "contact_kind": "profiles", "vehicle": self.vehicle, "params": self.params, "creep": self.law,
            "contact": self.contact, "hopf_speed_m_s": self.hopf_speed_m_s, "settings": self.settings,
            "targets": dict(PROFILE_TARGETS),
            "nonlinear_critical_speed": {**nl, "steps": {k: steps(v) for k, v in self.steps.items()}},
            "below": self.below, "small_transient": self.small,
            "small_transient_nrms": self.small_nrms(), "flange_run": self.flange, "flange_engaged": self.flange_engaged,
            "checks": self.checks(), "passed": self.passed, "failures": self.failures})

    def summary(self) -> str:
        c = self.contact
        nl = self.nonlinear_critical_speed
        L = [f"cross-validation on profiles: {c.get('wheel')} / {c.get('rail')} at 1:{1 / c['inclination']:g}"
             if c.get("inclination") else f"cross-validation on profiles: {c.get('wheel')} / {c.get('rail')}",
             f"  vehicle {self.vehicle}, parameters {self.params}, creep {self.law}; reference Hopf speed "
             f"{_kmh(self.hopf_speed_m_s)} km/h",
             f"  nonlinear critical speed (steps): reference {_kmh(nl['reference'])} km/h, MuJoCo "
             f"{_kmh(nl['mujoco'])} km/h"]
        if self.below is not None:
            b = self.below
            init = ", ".join(f"{k}={v:g}" for k, v in b["initial"].items())
            L.append(f"  below: {_kmh(b['speed_m_s'])} km/h ({b['rule'] or 'as given'}), {init}, "
                     f"{b['duration_s']:g} s; NRMS " + ", ".join(
                         f"{d} {_pct(b['dofs'][d]['nrms'])}" for d in self.target_dofs))
            if b.get("reference_half_table_step_nrms"):
                L.append("    its floor, the reference against itself on tables of half the step: NRMS " + ", ".join(
                    f"{d} {_pct(b['reference_half_table_step_nrms'][d])}" for d in self.target_dofs))
            if len(b.get("starts", [])) > 1:
                L.append("    starts tried (Y_w1 [mm]: floor / engines' NRMS): " + "; ".join(
                    f"{_mm(next(iter(x['initial'].values())))}: {_pct(x['floor_nrms'])} / {_pct(x['nrms'])}"
                    for x in b["starts"]))
        if self.small is not None:
            b = self.small
            L.append(f"  small transient (no target): {_kmh(b['speed_m_s'])} km/h ({b['rule']}), Y_w1 = "
                     f"{_mm(SMALL_START_M)} mm, {b['duration_s']:g} s; NRMS " + ", ".join(
                         f"{d} {_pct(b['dofs'][d]['nrms'])}" for d in self.target_dofs))
        if self.flange is not None:
            f = self.flange
            L.append(f"  flange run: {_kmh(f['speed_m_s'])} km/h (the steps' top speed), last {FLANGE_WINDOW_S:g} s; "
                     f"peak |Y_w1| reference {_mm(f['peak_Y_w1_m']['reference'])} mm, MuJoCo "
                     f"{_mm(f['peak_Y_w1_m']['mujoco'])} mm (flange region from {_mm(f['flange_region_shift_m'])} mm)")
            for d in self.target_dofs:
                r = f["dofs"][d]
                L.append(f"    {d}: amplitude {r['amplitude']['reference']:.4g} / {r['amplitude']['mujoco']:.4g}, "
                         f"frequency {r['frequency_hz']['reference']:.4f} / {r['frequency_hz']['mujoco']:.4f} Hz")
        L.append(f"  {'target':<26} {'measured':>10} {'allowed':>9}  result")
        for row in self.checks():
            if row["name"] == "flange_engaged":
                L.append(f"  {'flange engaged':<26} {_mm(row['measured']):>7} mm {_mm(row['target']):>6} mm  "
                         f"{'pass' if row['passed'] else 'FAIL'}")
            else:
                L.append(f"  {row['name']:<26} {_pct(row['measured']):>10} {100 * row['target']:>7g} %  "
                         f"{'pass' if row['passed'] else 'FAIL'}")
        L.append("targets (profiles): met" if self.passed else "targets (profiles): FAILED: " + "; ".join(self.failures))
        return "\n".join(L)


def _kmh(v) -> str:
    return "none" if v is None else f"{v * 3.6:.2f}"


def _mm(v) -> str:
    return "none" if v is None else f"{v * 1e3:.3f}"


def _pct(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:.3g} %"


def _pair_run(model, p, veh, law, V: float, T: float, h: float, x0: np.ndarray, dofs, t_start: float,
              progress: bool) -> tuple[dict[str, Any], Any, Any]:
    """Both engines from the state ``x0`` at ``V`` [m/s] for ``T`` [s] with the step ``h`` [s]: the comparison by
    DOF (metrics over ``t >= t_start``) and the two responses."""
    from ..mujoco_twin.simulate import simulate_mujoco

    x0 = np.asarray(x0, float)[:2 * veh.n_dof]  # coordinates and rates (a Maxwell element's state starts at 0)
    ref = simulate(model, V, T, h, dict(zip(model.state_names, x0)), progress=progress)
    muj = simulate_mujoco(p, V, T, h, x0, vehicle=veh, law=law, progress=progress)
    rows = {d: dof_comparison(ref.t, ref[d], muj[d], t_start) for d in dofs}
    return rows, ref, muj


def table_step_floor(model, V: float, T: float, h: float, x0: np.ndarray, reference, dofs) -> dict[str, float]:
    """The reference's run from ``x0`` at ``V`` [m/s] for ``T`` [s] again on tables of half the step: per DOF the
    NRMS (:func:`~railhunt.crossval.cone.dof_comparison`) of that run against ``reference`` (the run on the
    model's own tables)."""
    from ..model.profile_model import ProfileVehicleModel
    from ..wheel_rail.profile_contact import contact_tables

    T0 = model.contact_tables
    fine = ProfileVehicleModel(model.params, model.law, model.vehicle, model.amplitude_m,
                               tables=contact_tables(model.contact, 0.5 * T0.step))
    run = simulate(fine, V, T, h, dict(zip(fine.state_names, np.asarray(x0, float))))
    return {d: float(dof_comparison(reference.t, reference[d], run[d], 0.0)["nrms"]) for d in dofs}


def _run_record(V: float, T: float, init: Mapping[str, float], t_start: float, rows, rule) -> dict[str, Any]:
    return {"speed_m_s": float(V), "speed_km_h": float(V) * 3.6, "duration_s": float(T),
            "initial": {k: float(v) for k, v in init.items()}, "t_start_s": float(t_start), "dofs": rows, "rule": rule}


def small_transient(params=None, vehicle: "Vehicle | str | None" = None, law=None, dt: float | None = None,
                    duration_s: float = BELOW_RUN_S, model=None, hopf_speed_m_s: float | None = None) -> dict[str, Any]:
    """Both engines at :data:`BELOW_FACTOR` times the reference's Hopf speed from ``Y_w1`` =
    :data:`SMALL_START_M` for ``duration_s`` [s]: the run record (``dofs``: the comparison by DOF;
    ``reference_half_table_step_nrms``: :func:`table_step_floor`) of :attr:`ProfileCrossval.small`.

    ``model`` and ``hopf_speed_m_s`` (the reference model on the vehicle's profiles, its Hopf speed [m/s]) are
    computed where not given.
    """
    from ..analysis import critical_speed
    from ..model import VehicleModel
    from ..wheel_rail import creep_law
    from ..mujoco_twin.model import model_parameters

    veh = load_vehicle(vehicle)
    law = creep_law("she") if law is None else law
    h = DEFAULT_DT if dt is None else float(dt)
    p = model_parameters(params, veh)
    model = VehicleModel(p, law, veh) if model is None else model
    hopf = critical_speed(model.centred_linearisation()).speed_m_s if hopf_speed_m_s is None else hopf_speed_m_s
    if hopf is None:
        raise RailhuntError("the reference has no linear critical speed at the centred state in the default range")
    init = {f"Y_{veh.wheelsets[0].name}": SMALL_START_M}
    V = BELOW_FACTOR * hopf
    x0 = initial_state(init, model)
    rows, ref, _m = _pair_run(model, p, veh, law, V, duration_s, h, x0, target_dofs(veh), 0.0, False)
    rec = _run_record(V, duration_s, init, 0.0, rows, f"{BELOW_FACTOR:g} x the reference's Hopf speed")
    rec["reference_half_table_step_nrms"] = table_step_floor(model, V, duration_s, h, x0[:2 * veh.n_dof], ref,
                                                             target_dofs(veh))
    return rec


def crossval_profiles(
    params=None,
    vehicle: "Vehicle | str | None" = None,
    law=None,
    dt: float | None = None,
    below_speed_m_s: float | None = None,
    below_initial: Mapping[str, float] | None = None,
    below_duration_s: float = BELOW_RUN_S,
    progress: bool = False,
) -> ProfileCrossval:
    """Both engines on the vehicle's profile contact, judged on the issue's targets (module docstring).

    Parameters
    ----------
    params : ParameterSet, optional
        Parameters (default the vehicle's set).
    vehicle : Vehicle or str
        A vehicle on profiles (``load_vehicle("truck").with_contact(ContactSetup())``, or ``--wheel``/``--rail``).
    law : CreepLaw, optional
        Creep law of both engines (default Shen-Hedrick-Elkins: with Kalker's linear law the flange forces are
        not bounded by friction and the limit cycles climb the flange, docs/twin-profiles.md).
    dt : float, optional
        Step of both engines' runs [s] (default 1e-3 s); the steps methods keep their own (the reference's
        adaptive step up to 2.5 ms, the twin's 1 ms).
    below_speed_m_s, below_initial, below_duration_s
        The transient's speed [m/s], start (by state name) and length [s], instead of the rule's
        (:data:`BELOW_FACTOR` times the reference's nonlinear critical speed, ``Y_w1`` = 1 mm, 5 s).

    Returns
    -------
    ProfileCrossval
    """
    from ..analysis import critical_speed
    from ..analysis.bifurcation import default_threshold, steps_method
    from ..model import VehicleModel
    from ..wheel_rail import creep_law
    from ..mujoco_twin.model import model_parameters
    from ..mujoco_twin.nonlinear import steps_method_mujoco

    veh = load_vehicle(vehicle)
    setup = veh.contact_setup()
    if setup is None:
        raise RailhuntError(f"vehicle {veh.name!r} runs on the cone: the profile cross-validation needs --wheel and "
                            "--rail")
    law = creep_law("she") if law is None else law
    h = DEFAULT_DT if dt is None else float(dt)
    p = model_parameters(params, veh)
    model = VehicleModel(p, law, veh)
    dofs = target_dofs(veh)
    hopf = critical_speed(model.centred_linearisation()).speed_m_s
    if hopf is None:
        raise RailhuntError("the reference has no linear critical speed at the centred state in the default range: "
                            "the steps method has no range to search")
    rng = (STEPS_RANGE[0] * hopf, STEPS_RANGE[1] * hopf)
    step = STEPS_STEP * hopf
    start = model.flange_clearance_m
    thr = default_threshold(model)
    steps = {"reference": steps_method(model, rng, step_m_s=step, disturbance_m=start, threshold_m=thr),
             "mujoco": steps_method_mujoco(p, rng, vehicle=veh, law=law, step_m_s=step, disturbance_m=start,
                                           threshold_m=thr)}
    vnl = steps["reference"].critical_speed_m_s
    below = None
    V_b = below_speed_m_s if below_speed_m_s is not None else BELOW_FACTOR * (hopf if vnl is None else min(vnl, hopf))
    if V_b is not None:
        yw = f"Y_{veh.wheelsets[0].name}"
        starts = ([dict(below_initial)] if below_initial is not None else
                  [{yw: BELOW_START_M * 0.5 ** k} for k in range(BELOW_HALVINGS + 1)])
        tried = []
        for init in starts:
            x0 = initial_state(init, model)
            rows, ref_b, _m = _pair_run(model, p, veh, law, V_b, below_duration_s, h, x0, dofs, 0.0, progress)
            floor = table_step_floor(model, V_b, below_duration_s, h, x0[:2 * veh.n_dof], ref_b, dofs)
            tried.append({"initial": {k: float(v) for k, v in init.items()}, "floor_nrms": max(floor.values()),
                          "nrms": max(r["nrms"] for r in rows.values())})
            if tried[-1]["floor_nrms"] < FLOOR_FRACTION * PROFILE_TARGETS["nrms"]:
                break
        below = {"speed_m_s": float(V_b), "speed_km_h": float(V_b) * 3.6, "duration_s": float(below_duration_s),
                 "initial": {k: float(v) for k, v in init.items()}, "t_start_s": 0.0, "dofs": rows,
                 "reference_half_table_step_nrms": floor, "starts": tried,
                 "floor_met": bool(tried[-1]["floor_nrms"] < FLOOR_FRACTION * PROFILE_TARGETS["nrms"]),
                 "rule": None if below_speed_m_s is not None else
                 f"{BELOW_FACTOR:g} x the lower of the reference's V_nl (steps) and its Hopf speed"}
    small = small_transient(p, veh, law, h, BELOW_RUN_S, model=model, hopf_speed_m_s=hopf)
    V_f = rng[1]
    x0 = model.disturbed_state(start)
    t0 = FLANGE_RUN_S - FLANGE_WINDOW_S
    rows, ref, muj = _pair_run(model, p, veh, law, V_f, FLANGE_RUN_S, h, x0, dofs, t0, progress)
    yw = f"Y_{veh.wheelsets[0].name}"
    win = ref.t >= t0
    flange = {"speed_m_s": float(V_f), "speed_km_h": float(V_f) * 3.6, "duration_s": FLANGE_RUN_S,
              "initial": {yw: float(start)}, "t_start_s": t0, "dofs": rows,
              "rule": f"the steps method's top speed, {STEPS_RANGE[1]:g} x the reference's Hopf speed",
              "peak_Y_w1_m": {"reference": float(np.abs(ref[yw][win]).max()),
                              "mujoco": float(np.abs(muj[yw][muj.t >= t0]).max())},
              "flange_region_shift_m": flange_region_shift(model)}
    c = setup
    contact = {"wheel": getattr(c, "wheel", None), "rail": getattr(c, "rail", None),
               "inclination": _f(getattr(c, "inclination", None)),
               "gauge_mm": None if getattr(c, "gauge", None) is None else float(c.gauge) * 1e3,
               "flange_back_mm": None if getattr(c, "flange_back", None) is None else float(c.flange_back) * 1e3}
    settings = {"dt_s": h, "table_step_m": float(getattr(model, "contact_tables").step), "steps_range_m_s": list(rng),
                "steps_step_m_s": step, "steps_start_m": float(start), "steps_threshold_m": float(thr),
                "below_factor": BELOW_FACTOR, "flange_run_s": FLANGE_RUN_S, "flange_window_s": FLANGE_WINDOW_S}
    return ProfileCrossval(veh.name, getattr(p, "name", "custom"), getattr(law, "name", str(law)), contact, hopf,
                           steps, below, flange, dofs, settings, small)
