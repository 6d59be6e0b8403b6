"""Hunting on real profiles: S1002 on 60E1 against the rail inclination and the track gauge (issue 20, item 4).

For a vehicle of :mod:`railhunt.vehicles` (the truck, the car) on S1002 wheels and 60E1 rails, over the
inclinations 1:40 and 1:20 and the gauges of :func:`study_gauges_mm` (a rule, not a list), every case gives

- the equivalent conicity at 3 mm, EN 15302's nonlinear method on the reference model's tables
  (:attr:`railhunt.model.profile_model.ProfileVehicleModel.equivalent_conicity`);
- the linear critical speed of the quasi-linearisation at that amplitude
  (:func:`railhunt.analysis.critical_speed` on the :class:`~railhunt.model.profile_model.ProfileVehicleModel`
  at ``amplitude_m = 3 mm``), and the Hopf point (the tangent at the centred state, amplitude 0), where the
  bifurcation's periodic orbits are born;
- the nonlinear critical speed by the steps method (:func:`railhunt.analysis.bifurcation.steps_method`), the
  method of ``railhunt bifurcation --method steps`` on the command's speed range (0.4 to 1.5 times the Hopf
  speed), with the settings of :data:`PROFILES_HUNTING_STUDY` (longer runs than the command's default: a step
  down from a flange-engaged cycle relaxes for longer than 12 s). The command's default method, the
  continuation, is tried on the diagram case and its outcome recorded (:func:`continuation_attempt`).

Creep: Shen-Hedrick-Elkins (bounded by friction at the flange, as docs/twin-profiles.md explains). The paper's
cone (the vehicle's parameter set, its conicity) is computed alongside for comparison (:func:`cone_result`).
No number of docs/profiles-hunting.md is typed: :func:`profiles_hunting_markdown` writes it from the summary.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..errors import RailhuntError

__all__ = ["PROFILES_HUNTING_STUDY", "study_gauges_mm", "study_cases", "diagram_case", "case_model", "linear_case",
           "nonlinear_case", "cone_result", "continuation_attempt", "default_steps_attempt", "compute_profiles_hunting",
           "linear_markdown", "nonlinear_markdown", "profiles_hunting_markdown", "diagram_figure"]

#: Settings of the study (nothing here is tuned towards a result).
PROFILES_HUNTING_STUDY: dict[str, Any] = {
    "wheel": "S1002",
    "rail": "60E1",
    "flange_back_mm": 1360.0,
    "inclinations": (1.0 / 40.0, 1.0 / 20.0),
    # gauges: from 1430 to 1440 mm every 2.5 mm (study_gauges_mm), so that the nominal 1435 mm is one of them
    "gauge_range_mm": (1430.0, 1440.0, 2.5),
    "amplitude_mm": 3.0,
    "creep": "she",
    # the steps method: steps of this fraction of the Hopf speed, each run this long [s] (the command's
    # default: 0.5 m/s and 12 s), on the command's range of 0.4 to 1.5 times the Hopf speed
    "steps_fraction": 0.025,
    "steps_run_s": 30.0,
    "range_factors": (0.4, 1.5),
    # a start that leaves the tables' range (the flange climbs: the run stops, "derailment") is tried again from a
    # top speed this factor lower, at most this many times
    "derailment_factor": 0.9,
    "derailment_retries": 5,
}


def study_gauges_mm() -> tuple[float, ...]:
    """The gauges of the study [mm]: ``numpy.arange(lo, hi + step, step)`` of ``gauge_range_mm`` (1430 to 1440
    mm every 2.5 mm)."""
    lo, hi, step = PROFILES_HUNTING_STUDY["gauge_range_mm"]
    return tuple(float(g) for g in np.arange(lo, hi + step / 2, step))


def diagram_case() -> dict[str, float]:
    """The case of the bifurcation diagram and of the comparisons in words: the first inclination (1:40) and the
    middle gauge of :func:`study_gauges_mm` (1435 mm)."""
    g = study_gauges_mm()
    return {"inclination": PROFILES_HUNTING_STUDY["inclinations"][0], "gauge_mm": g[len(g) // 2]}


def study_cases() -> list[tuple[float, float]]:
    """``(inclination [-], gauge [mm])`` of every case: each inclination with each gauge."""
    return [(inc, g) for inc in PROFILES_HUNTING_STUDY["inclinations"] for g in study_gauges_mm()]


def _setup(inclination: float, gauge_mm: float):
    from ..wheel_rail.contact_setup import ContactSetup

    s = PROFILES_HUNTING_STUDY
    return ContactSetup(wheel=s["wheel"], rail=s["rail"], inclination=float(inclination), gauge=gauge_mm / 1e3,
                        flange_back=s["flange_back_mm"] / 1e3)


def case_model(vehicle: str, inclination: float, gauge_mm: float, params=None):
    """The reference model of ``vehicle`` on S1002 / 60E1 at this inclination [-] and gauge [mm], quasi-linearised
    at the study's amplitude (3 mm), with the study's creep law."""
    from ..model import VehicleModel
    from ..vehicles import load_vehicle
    from ..wheel_rail import creep_law

    veh = load_vehicle(vehicle).with_contact(_setup(inclination, gauge_mm))
    return VehicleModel(params, creep_law(PROFILES_HUNTING_STUDY["creep"]), vehicle=veh,
                        amplitude_m=PROFILES_HUNTING_STUDY["amplitude_mm"] / 1e3)


def _speed(cs) -> tuple[float | None, float | None]:
    return cs.speed_m_s, (None if cs.speed_m_s is None else cs.frequency_hz)


def linear_case(model) -> dict[str, Any]:
    """The linear columns of one case: the equivalent conicity at the model's amplitude, the critical speed [m/s]
    and frequency [Hz] of the quasi-linearisation there, and the Hopf point (amplitude 0)."""
    from ..analysis import critical_speed

    v, f = _speed(critical_speed(model))
    centred = model.centred_linearisation()
    v0, f0 = _speed(critical_speed(centred))
    return {"equivalent_conicity": float(model.equivalent_conicity), "tangent_conicity":
            float(centred.equivalent_conicity), "linear_critical_speed_m_s": v, "frequency_hz": f,
            "hopf_speed_m_s": v0, "hopf_frequency_hz": f0, "flange_clearance_mm": model.flange_clearance_m * 1e3,
            "range_mm": model.derailment_shift_m * 1e3}


def nonlinear_case(model, hopf_m_s: float | None) -> dict[str, Any]:
    """The steps method on one case (settings of :data:`PROFILES_HUNTING_STUDY`): the nonlinear critical speed
    [m/s], or None with the method's reason (a run that leaves the tables' range stops with its derailment
    line), and the steps' speeds [km/h] and peak |Y_w1| [m]."""
    from ..analysis.bifurcation import steps_method

    s = PROFILES_HUNTING_STUDY
    if hopf_m_s is None:
        return {"critical_speed_m_s": None, "failure": "no Hopf point", "speed_km_h": [], "amplitude_m": [],
                "seconds": 0.0}
    lo, hi = (f * hopf_m_s for f in s["range_factors"])
    t0 = time.perf_counter()
    derailed: list[dict[str, Any]] = []
    for _ in range(s["derailment_retries"] + 1):
        try:
            r = steps_method(model, (lo, hi), step_m_s=s["steps_fraction"] * hopf_m_s, run_s=s["steps_run_s"])
            break
        except RailhuntError as exc:  # the tables' range left: the flange climbed (the run's own line)
            derailed.append({"top_speed_km_h": hi * 3.6, "message": str(exc)})
            hi *= s["derailment_factor"]
            if hi <= lo:
                break
    else:
        r = None
    out: dict[str, Any] = {"derailed": derailed, "top_speed_km_h": hi * 3.6, "seconds": 0.0}
    if r is None or hi <= lo:
        out["top_speed_km_h"] = derailed[-1]["top_speed_km_h"] if derailed else hi * 3.6
        out.update(critical_speed_m_s=None, failure=f"derailed from every top speed down to "
                   f"{derailed[-1]['top_speed_km_h']:.1f} km/h" if derailed else "no run", speed_km_h=[], amplitude_m=[])
    else:
        out.update(critical_speed_m_s=r.critical_speed_m_s, failure=r.detail.get("failure"),
                   speed_km_h=list(r.detail.get("speed_km_h", [])), amplitude_m=list(r.detail.get("amplitude_m", [])),
                   resolution_km_h=r.detail.get("resolution_km_h"), threshold_m=float(r.settings["threshold_m"]))
    if out["failure"] and out["failure"].startswith("no hunting"):
        from ..analysis import modes

        # the centred state at the top speed: the largest real part of the tangent linearisation's eigenvalues
        out["centred_real_at_top"] = modes(model.centred_linearisation(), hi).least_damped.real
    out["seconds"] = time.perf_counter() - t0
    return out


def cone_result(vehicle: str, params=None) -> dict[str, Any]:
    """The vehicle on the paper's cone (its parameter set's conicity): the linear critical speed [m/s]."""
    from ..analysis import critical_speed
    from ..model import VehicleModel

    m = VehicleModel(params, vehicle=vehicle)
    v, f = _speed(critical_speed(m))
    return {"conicity": float(m.params["conicity"]), "linear_critical_speed_m_s": v, "frequency_hz": f,
            "params": m.params.name}


def continuation_attempt(model) -> dict[str, Any]:
    """What the continuation (``railhunt bifurcation``'s default method) gives on this model: its fold [m/s] or
    its error line, and its cost [s]."""
    from ..analysis.bifurcation import bifurcation

    t0 = time.perf_counter()
    try:
        b = bifurcation(model, methods=("continuation",))
    except RailhuntError as exc:
        return {"fold_m_s": None, "failure": str(exc), "seconds": time.perf_counter() - t0}
    m = b.methods["continuation"]
    return {"fold_m_s": m.critical_speed_m_s, "failure": m.detail.get("failure"), "seconds": time.perf_counter() - t0}


def default_steps_attempt(model) -> dict[str, Any]:
    """The steps method as ``railhunt bifurcation --method steps`` runs it (its default settings and range): its
    speed [m/s] or failure, and its steps' speeds [km/h] and peaks [m]."""
    from ..analysis.bifurcation import bifurcation

    try:
        m = bifurcation(model, methods=("steps",)).methods["steps"]
    except RailhuntError as exc:
        return {"critical_speed_m_s": None, "failure": str(exc), "speed_km_h": [], "amplitude_m": []}
    return {"critical_speed_m_s": m.critical_speed_m_s, "failure": m.detail.get("failure"),
            "speed_km_h": list(m.detail.get("speed_km_h", [])), "amplitude_m": list(m.detail.get("amplitude_m", [])),
            "step_km_h": m.settings["step_km_h"], "run_s": m.settings["run_s"],
            "threshold_m": float(m.settings["threshold_m"])}


def compute_profiles_hunting(vehicle: str = "truck", nonlinear: bool = True, params=None) -> dict[str, Any]:
    """The study of one vehicle: every case's linear columns and (with ``nonlinear``) its steps method, the cone,
    and on the diagram case the continuation's attempt. Speeds in m/s, lengths as named."""
    cases = []
    for inc, g in study_cases():
        m = case_model(vehicle, inc, g, params)
        row: dict[str, Any] = {"inclination": inc, "gauge_mm": g, **linear_case(m)}
        if nonlinear:
            row["steps"] = nonlinear_case(m, row["hopf_speed_m_s"])
        cases.append(row)
    out: dict[str, Any] = {"vehicle": vehicle, "cases": cases, "cone": cone_result(vehicle, params),
                           "settings": {k: v for k, v in PROFILES_HUNTING_STUDY.items()},
                           "gauges_mm": list(study_gauges_mm())}
    if nonlinear:
        d = diagram_case()
        dm = case_model(vehicle, d["inclination"], d["gauge_mm"], params)
        out["continuation"] = continuation_attempt(dm)
        out["default_steps"] = default_steps_attempt(dm)
    return out


# --------------------------------------------------------------------------- the document
def _kmh(v) -> str:
    return "n/a" if v is None else f"{v * 3.6:.1f}"


def _inc(inc: float) -> str:
    return f"1:{1.0 / inc:.0f}"


def _find(summary, inclination: float, gauge_mm: float) -> dict[str, Any]:
    return next(c for c in summary["cases"] if c["inclination"] == inclination and c["gauge_mm"] == gauge_mm)


def linear_markdown(summary: dict[str, Any]) -> str:
    """The linear table of one vehicle and the comparison with the cone (the cheap, deterministic part)."""
    veh = summary["vehicle"]
    s = PROFILES_HUNTING_STUDY
    L = [f"### The {veh}: linear", "",
         f"| inclination | gauge [mm] | tan(gamma_e) at {s['amplitude_mm']:g} mm | linear V_cr at {s['amplitude_mm']:g} "
         f"mm [km/h] | frequency [Hz] | tangent conicity | Hopf point (tangent) [km/h] | flange contact at [mm] |",
         "|---|---|---|---|---|---|---|---|"]
    for c in summary["cases"]:
        f = "n/a" if c["frequency_hz"] is None else f"{c['frequency_hz']:.3f}"
        L.append(f"| {_inc(c['inclination'])} | {c['gauge_mm']:g} | {c['equivalent_conicity']:.4f} | "
                 f"{_kmh(c['linear_critical_speed_m_s'])} | {f} | {c['tangent_conicity']:.4f} | "
                 f"{_kmh(c['hopf_speed_m_s'])} | {c['flange_clearance_mm']:.2f} |")
    cone = summary["cone"]
    lams = [c["equivalent_conicity"] for c in summary["cases"]]
    by_inc = {inc: [c for c in summary["cases"] if c["inclination"] == inc] for inc in s["inclinations"]}
    trend = []
    for inc, rows in by_inc.items():
        narrow, wide = rows[0], rows[-1]
        trend.append(f"at {_inc(inc)} the equivalent conicity goes from {narrow['equivalent_conicity']:.4f} "
                     f"({narrow['gauge_mm']:g} mm) to {wide['equivalent_conicity']:.4f} ({wide['gauge_mm']:g} mm)")
    d = diagram_case()
    nominal = _find(summary, d["inclination"], d["gauge_mm"])
    for inc, rows in by_inc.items():
        lam = [c["equivalent_conicity"] for c in rows]
        falls = all(b < a for a, b in zip(lam, lam[1:]))
        trend.append(f"at {_inc(inc)} it {'falls' if falls else 'does not fall'} at every wider gauge")
    cv = cone["linear_critical_speed_m_s"]
    nv = nominal["linear_critical_speed_m_s"]
    rel = "" if cv is None or nv is None else f", {100 * (nv / cv - 1):+.0f} % against the cone"
    L += ["", f"The paper's cone (the {veh}'s set `{cone['params']}`, conicity {cone['conicity']:g}): linear "
              f"critical speed {_kmh(cv)} km/h. On S1002 / 60E1 the equivalent conicity at "
              f"{s['amplitude_mm']:g} mm spans {min(lams):.4f} to {max(lams):.4f} over the cases; "
              + "; ".join(trend) + f". At {_inc(nominal['inclination'])}, {nominal['gauge_mm']:g} mm the linear "
              f"critical speed at {s['amplitude_mm']:g} mm is {_kmh(nv)} km/h{rel}."]
    return "\n".join(L)


def nonlinear_markdown(summary: dict[str, Any]) -> str:
    """The nonlinear table of one vehicle (steps method) beside the linear speeds, and the continuation's attempt."""
    veh = summary["vehicle"]
    s = PROFILES_HUNTING_STUDY
    L = [f"### The {veh}: nonlinear", "",
         f"| inclination | gauge [mm] | tan(gamma_e) at {s['amplitude_mm']:g} mm | linear V_cr at {s['amplitude_mm']:g} "
         "mm [km/h] | Hopf point [km/h] | top speed of the steps [km/h] | peak Y_w1 there [mm] | nonlinear V_cr, "
         "steps [km/h] | nonlinear / Hopf | notes |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for c in summary["cases"]:
        st = c.get("steps") or {}
        top = f"{st['amplitude_m'][0] * 1e3:.2f}" if st.get("amplitude_m") else "n/a"
        notes = [f"derailed from {d['top_speed_km_h']:.1f} km/h ({d['message']})" for d in st.get("derailed", [])]
        if st.get("failure"):
            notes.append(st["failure"])
        if "centred_real_at_top" in st:
            notes.append(f"the centred state's least damped eigenvalue there: real part {st['centred_real_at_top']:+.3f} 1/s")
        v, h = st.get("critical_speed_m_s"), c["hopf_speed_m_s"]
        ratio = "n/a" if v is None or h is None else f"{v / h:.3f}"
        L.append(f"| {_inc(c['inclination'])} | {c['gauge_mm']:g} | {c['equivalent_conicity']:.4f} | "
                 f"{_kmh(c['linear_critical_speed_m_s'])} | {_kmh(h)} | {st.get('top_speed_km_h', 0.0):.1f} | {top} | "
                 f"{_kmh(v)} | {ratio} | {'; '.join(notes)} |")
    found = [c for c in summary["cases"] if (c.get("steps") or {}).get("critical_speed_m_s") is not None]
    below = [c for c in found if c["steps"]["critical_speed_m_s"] < c["hopf_speed_m_s"]]
    L += ["", f"The steps method finds a nonlinear critical speed in {len(found)} of {len(summary['cases'])} cases; "
              f"in {len(below)} of them it lies below the Hopf point (a subcritical window: hunting that a large "
              "disturbance starts and a small one does not). Where it lies above, the flange-engaged cycle stops "
              "being sustained there (the criterion, 0.998 of the peak, fails as well while a cycle relaxes onto a "
              "smaller one): that number is an upper bound. \"no hunting at the highest speed\": the start at the "
              "flange contact decays at the top speed; the note gives the real part of the centred state's least "
              "damped eigenvalue there (negative: the centred running is stable again at that speed, above the "
              "Hopf point's crossing; positive: it is unstable there, and the start's motion had not settled onto "
              "a sustained cycle within the run)."]
    cont = summary.get("continuation")
    if cont is not None:
        d = diagram_case()
        what = (f"its fold at {_kmh(cont['fold_m_s'])} km/h" if cont["fold_m_s"] is not None
                else f"`{cont['failure']}`")
        L += ["", f"The continuation (`railhunt bifurcation`'s default method) on {_inc(d['inclination'])}, "
                  f"{d['gauge_mm']:g} mm: {what}. The nonlinear column is therefore the steps method's."]
    ds = summary.get("default_steps")
    if ds is not None:
        d = diagram_case()
        steps = ", ".join(f"{v:.1f}: {a * 1e3:.2f}" for v, a in zip(ds["speed_km_h"], ds["amplitude_m"]))
        res = f"{_kmh(ds['critical_speed_m_s'])} km/h" if ds["critical_speed_m_s"] is not None else f"`{ds['failure']}`"
        study = _find(summary, d["inclination"], d["gauge_mm"]).get("steps", {}).get("critical_speed_m_s")
        mine = "none" if study is None else f"{_kmh(study)} km/h"
        why = ""
        # the step where it stopped kept a peak above the threshold: it failed the sustain ratio
        stopped_large = bool(ds["amplitude_m"]) and ds["amplitude_m"][-1] >= ds["threshold_m"]
        if study is not None and ds["critical_speed_m_s"] is not None and stopped_large and \
                abs(study - ds["critical_speed_m_s"]) > 0.01 * study:
            why = (" The two differ by more than 1 %: a step's cycle judged after the shorter run has not settled "
                   "(its last window's peak below 0.998 of the one before), and the method stops there.")
        L += ["", f"With the command's own settings (`railhunt bifurcation --method steps`: steps of "
                  f"{ds.get('step_km_h', float('nan')):.2f} km/h, runs of {ds.get('run_s', float('nan')):g} s) the "
                  f"same case gives {res} (with the study's settings: {mine}); its steps (speed [km/h]: peak "
                  f"|Y_w1| [mm]): {steps or 'none'}.{why}"]
    return "\n".join(L)


def _steps_defaults() -> dict[str, float]:
    """The steps method's own defaults that the study keeps (window [s], threshold [m], sustain ratio, bisections)."""
    import inspect

    from ..analysis.bifurcation import steps_method

    p = inspect.signature(steps_method).parameters
    return {k: p[k].default for k in ("window_s", "sustain", "refine", "run_s")}


def _thresholds(summaries) -> str:
    """The spread of the steps' thresholds over the study's cases [mm] (each case's own rule)."""
    thr = [c["steps"]["threshold_m"] for x in summaries for c in x["cases"] if "threshold_m" in c.get("steps", {})]
    if not thr:
        return "its rule's"
    lo, hi = min(thr) * 1e3, max(thr) * 1e3
    return f"{lo:.3g} mm" if abs(hi - lo) < 1e-9 else f"{lo:.3g} to {hi:.3g} mm over the cases"


def _intro(summaries) -> str:
    from ..analysis.bifurcation import STEPS_THRESHOLD

    s = PROFILES_HUNTING_STUDY
    dft = _steps_defaults()
    gl, gh, gs = s["gauge_range_mm"]
    return f"""# Hunting on real profiles: S1002 on 60E1

Written by `scripts/make_profiles_hunting_doc.py` (`railhunt.studies.profiles_hunting`); every number is
computed there. The {' and the '.join(x['vehicle'] for x in summaries)} of `railhunt.vehicles` on {s['wheel']}
wheels and {s['rail']} rails (the reference model on profiles, docs/profile-model.md), flange-back
{s['flange_back_mm']:g} mm, the wheels at the vehicle set's `r_0`, Shen-Hedrick-Elkins creep, over

- the rail inclinations {' and '.join(_inc(i) for i in s['inclinations'])};
- the gauges from {gl:g} to {gh:g} mm every {gs:g} mm (`numpy.arange({gl:g}, {gh:g} + {gs:g}, {gs:g})`): a narrow
  gauge brings the flange root nearer the rail, and raises the equivalent conicity.

Columns: EN 15302's equivalent conicity at {s['amplitude_mm']:g} mm from the tables' rigid `delta_r`; the linear
critical speed of the quasi-linearisation at that amplitude (`critical_speed` of the `ProfileVehicleModel` at
`amplitude_m = {s['amplitude_mm'] / 1e3:g}`, the default of `railhunt critical-speed --wheel S1002 --rail 60E1`);
the Hopf point, the linearisation at the centred state (amplitude 0), where the periodic orbits are born; the
flange contact, the shift at which the main contact reaches 60 degrees on the rigid pose; and the nonlinear
critical speed by the steps method (`railhunt.analysis.bifurcation.steps_method`, the method of
`railhunt bifurcation --method steps`): from a start at the flange contact at {s['range_factors'][1]:g} times the
Hopf speed, the speed lowered in steps of {100 * s['steps_fraction']:g} % of the Hopf speed, each run
{s['steps_run_s']:g} s from the last hunting state (the command's default runs {dft['run_s']:g} s), a step hunting while the peak
|Y_w1| of its last {dft['window_s']:g} s is at least the threshold and {dft['sustain']:g} of the peak of the
{dft['window_s']:g} s before, the last interval bisected {dft['refine']} times; down to
{s['range_factors'][0]:g} times the Hopf speed. A run that leaves the tables' range stops with its derailment line.
The threshold is the method's rule on profiles (`railhunt.analysis.bifurcation.default_threshold`: half the shift
at which the main contact first jumps, at most the cone's {STEPS_THRESHOLD * 1e3:g} mm): {_thresholds(summaries)}. Where the contact jumps
near the centre, the cycles that survive below the Hopf speed are those that cross the jump, so the last step above
the threshold is the fold of the branch, not the speed where a shrinking cycle passes a fixed amplitude."""


def profiles_hunting_markdown(summaries: list[dict[str, Any]], figure_dir: str = "figures",
                              figure: str | None = None) -> str:
    """docs/profiles-hunting.md from the summaries of :func:`compute_profiles_hunting` (one per vehicle)."""
    parts = [_intro(summaries), "## Linear: the equivalent conicity and the quasi-linear critical speed"]
    parts += [linear_markdown(s) for s in summaries]
    parts.append("<!-- heavy: checked by the slow test -->\n## Nonlinear: the steps method")
    parts += [nonlinear_markdown(s) for s in summaries if s["cases"] and "steps" in s["cases"][0]]
    if figure is not None:
        d = diagram_case()
        parts.append(f"## A bifurcation diagram\n\n![The {summaries[0]['vehicle']} on S1002 / 60E1, "
                     f"{_inc(d['inclination'])}, gauge {d['gauge_mm']:g} mm: the steps method's peak |Y_w1| "
                     f"against the speed, the Hopf point and the linear critical speed at 3 mm]({figure_dir}/{figure})"
                     f"\n\nEach point is one step's peak |Y_w1| over its last {_steps_defaults()['window_s']:g} s; the "
                     "hunting state at each speed is the previous step's end.")
    parts.append(_video_note())
    return "\n\n".join(parts) + "\n"


def _video_note() -> str:
    return ("## On video and live\n\n`videos/profiles_hunting.mp4` (written by the script): the truck on S1002 / 60E1 "
            "at 1:40, gauge 1435 mm (the diagram's case), the reference model at the top speed of its steps from a "
            "start at the flange contact, Shen-Hedrick-Elkins creep, through `railhunt render`'s own path "
            "(`railhunt.render.render_simulation`, as `railhunt render --wheel S1002 --rail 60E1` runs it): the "
            "loaded contact points drawn (tread red, flange blue, found by the twin's own search at each frame's "
            "state).\n\nLive: `railhunt view --wheel S1002 --rail 60E1` runs the MuJoCo twin on the profiles (its own contact "
            "search at every evaluation), Shen-Hedrick-Elkins creep by default there (Kalker's linear law is not "
            "bounded by friction at the flange: the hunting twin climbs it), at 1.25 times the reference model's "
            "linear critical speed at 3 mm, the loaded contact points drawn as pins (tread red, flange blue); a run "
            "that leaves the flange's contact starts again. The screenshot (`python scripts/make_view_screenshot.py "
            "--out videos/view_profiles.png -- --wheel S1002 --rail 60E1`, headless Chromium):\n\n"
            "![railhunt view on S1002 / 60E1](../videos/view_profiles.png)")


def diagram_figure(summary: dict[str, Any], path) -> None:
    """The bifurcation diagram of the diagram case (steps method): peak |Y_w1| [mm] against the speed [km/h]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = diagram_case()
    c = _find(summary, d["inclination"], d["gauge_mm"])
    st = c["steps"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(st["speed_km_h"], np.asarray(st["amplitude_m"]) * 1e3, "o-", ms=3, label="steps method: peak |Y_w1|")
    for v, lab, ls in ((c["hopf_speed_m_s"], "Hopf point (tangent)", "--"),
                       (c["linear_critical_speed_m_s"], "linear V_cr at 3 mm", ":"),
                       (st["critical_speed_m_s"], "nonlinear V_cr (steps)", "-.")):
        if v is not None:
            ax.axvline(v * 3.6, color="k", ls=ls, lw=0.9, label=f"{lab}: {v * 3.6:.1f} km/h")
    ax.axhline(c["flange_clearance_mm"], color="r", lw=0.8, label="flange contact (60 degrees)")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("peak |Y_w1| [mm]")
    ax.set_title(f"{summary['vehicle']} on S1002 / 60E1, {_inc(d['inclination'])}, gauge {d['gauge_mm']:g} mm, "
                 "Shen-Hedrick-Elkins", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
