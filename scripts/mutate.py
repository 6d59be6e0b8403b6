"""Mutation check: small, plausible bugs put into a copy of the tree, one at a time; the tests named must fail.

Each :class:`Mutation` is one source edit (file, the text it replaces, the new
text) and the tests that must catch it. :func:`run_mutation` copies the
working tree (source, tests, docs, models, scripts; not ``.git`` or the
virtual environment) into a temporary folder, applies the edit there (never
to the working tree), and runs pytest on the named tests in the copy with
``PYTHONPATH`` pointing at the copy's ``src``. A mutation is

* ``caught`` when pytest reports failed tests (exit status 1),
* ``survived`` when they all pass,
* ``stale`` when its old text is no longer in the file (the list needs an
  update), ``error`` for any other pytest outcome (collection error, no test
  run), ``timeout`` past the time limit.

The tests named are physics and numerics tests, never the golden or
file-consistency tests (a stored document or model file compared with what
the code writes): those catch most changes of a number first, and they must
not be the only ones. :data:`GOLDEN` names them; they are
deselected in every run, so a mutation counts as caught only by the tests of
its physics.

Usage (from the repository root)::

    python scripts/mutate.py                 # every mutation; prints the table
    python scripts/mutate.py --fast          # only those the default test suite runs
    python scripts/mutate.py --only hopf_type_min_max twin_kernel_contact_slope
    python scripts/mutate.py --write-doc     # every mutation, then docs/testing.md and docs/mutations.json
    python scripts/mutate.py --write-doc --only NAME ...   # these again, merged into the stored results
    python scripts/mutate.py --doc-only      # docs/testing.md from the list and the last results

tests/test_mutations.py runs the ``fast`` ones in the default suite (and
every one with ``-m slow``) and checks that docs/testing.md is current.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "testing.md"
RESULTS = ROOT / "docs" / "mutations.json"

#: Top-level entries of the working tree not copied (history, environments, caches, outputs).
NOT_COPIED = {".git", ".venv", ".mypy_cache", ".pytest_cache", ".hypothesis", "results", "build", "dist"}

#: Golden and file-consistency tests (pytest -k expressions): deselected in every mutation run.
GOLDEN = ("is_current", "equal_the_generator", "test_mujoco_doc", "test_readme", "golden")

#: Time limit of one mutation's pytest run [s].
TIMEOUT_S = 1800


@dataclass(frozen=True)
class Mutation:
    """One plausible bug and the tests that must catch it.

    Attributes
    ----------
    name : str
        Short identifier.
    bug_class : str
        Key of :data:`CLASSES`.
    file : str
        Path relative to the repository root.
    old, new : str
        The text replaced (it must occur exactly once) and its replacement.
    tests : tuple of str
        pytest node ids (relative to the repository root) of which at least one must fail.
    fast : bool
        Run in the default test suite (a few seconds to half a minute each).
    what : str
        The bug in words.
    """

    name: str
    bug_class: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]
    what: str
    fast: bool = False

    def digest(self) -> str:
        """SHA-256 of the edit and its tests (a stored result belongs to this exact mutation)."""
        text = json.dumps([self.file, self.old, self.new, list(self.tests)])
        return hashlib.sha256(text.encode()).hexdigest()[:16]


#: The classes of bug the suite must catch, in the order of docs/testing.md.
CLASSES: dict[str, str] = {
    "contact_angle": "the twin at a contact angle other than the cone's (gamma_0 without its tangent, "
                     "in the numba kernel or the Python callback)",
    "normal_load": "the twin's normal loads without the support damping C_tz p_c_dot",
    "compiled_law": "the creep law compiled into the twin's kernel differs from the shared law",
    "analysis_value": "analysis outputs wrong in value, not in presence (Hopf type, units of the JSON, "
                      "assessment limits and band)",
    "parameter_range": "a parameter or consistency check with a wrong range",
    "map_chunks": "maps scrambled across the rows of a chunk",
    "car_twin": "the car's twin against the reference (a lever of a suspension element)",
    "self_comparison": "a bug shared by a study and the function its test compared it with",
    "tolerance": "a physics error smaller than a loose tolerance (tolerances at most 10x the measured agreement)",
    "reference_physics": "the reference model's physics (caught by physics tests, not only by golden documents)",
    "stale_cache": "numba's cache keeping a stale callee",
    "doc_check": "the document comparison of the doc tests too loose",
}

_TWIN = "tests/test_twin_contact_angle.py"
_TWIN_ENTRIES = f"{_TWIN}::test_twin_stiffness_and_damping_at_a_contact_angle_not_the_cones"

MUTATIONS: tuple[Mutation, ...] = (
    Mutation(
        "twin_kernel_contact_slope", "contact_angle", "src/railhunt/mujoco_twin/fast.py",
        "g = math.tan(num[ig]) if ig >= 0 else lam", "g = num[ig] if ig >= 0 else lam",
        (f"{_TWIN_ENTRIES}[numba]",),
        "the numba kernel takes gamma_0 for its tangent"),
    Mutation(
        "twin_callback_contact_slope", "contact_angle", "src/railhunt/mujoco_twin/callback.py",
        'return p["conicity"] if gamma is None else math.tan(gamma)', 'return p["conicity"] if gamma is None else gamma',
        (f"{_TWIN_ENTRIES}[python]",),
        "the Python callback takes gamma_0 for its tangent", fast=True),
    Mutation(
        "twin_contact_slope_is_conicity", "contact_angle", "src/railhunt/mujoco_twin/callback.py",
        'return p["conicity"] if gamma is None else math.tan(gamma)', 'return p["conicity"]',
        (f"{_TWIN_ENTRIES}[python]",),
        "the Python callback ignores gamma_0 (the cone's slope always)"),
    Mutation(
        "twin_wrench_without_support_damping", "normal_load", "src/railhunt/mujoco_twin/kinematics.py",
        "N = 0.5 * W + K_tz * pc + C_tz * pc_dot", "N = 0.5 * W + K_tz * pc",
        (f"{_TWIN}::test_normal_load_damping_at_a_large_bounce_rate",),
        "the contact wrench's normal load without C_tz p_c_dot (both backends)"),
    Mutation(
        "twin_law_normal_without_support_damping", "normal_load", "src/railhunt/mujoco_twin/callback.py",
        "normal = tuple(0.5 * W + K_tz * geo[k][3] + C_tz * rates[k] for k in range(2))",
        "normal = tuple(0.5 * W + K_tz * geo[k][3] for k in range(2))",
        (f"{_TWIN}::test_normal_loads_handed_to_a_nonlinear_law",),
        "the normal loads handed to a nonlinear creep law without C_tz p_c_dot", fast=True),
    Mutation(
        "twin_kernel_spin_coupling_sign", "compiled_law", "src/railhunt/mujoco_twin/fast.py",
        "Fy = -f11 * xi_y - f12 * xi_sp", "Fy = -f11 * xi_y + f12 * xi_sp",
        (f"{_TWIN}::test_compiled_kernel_applies_kalkers_linear_law",),
        "the kernel's Kalker law with the lateral-spin coupling of the wrong sign"),
    Mutation(
        "twin_kernel_spin_coefficient", "compiled_law", "src/railhunt/mujoco_twin/fast.py",
        "Mz = f12 * xi_y - f22 * xi_sp", "Mz = f12 * xi_y - f12 * xi_sp",
        (f"{_TWIN}::test_compiled_kernel_applies_kalkers_linear_law",),
        "the kernel's Kalker law with f_12 for f_22 in the spin moment"),
    Mutation(
        "hopf_type_min_max", "analysis_value", "src/railhunt/analysis/bifurcation.py",
        'return "subcritical" if min(o.speed_m_s for o in small)', 'return "subcritical" if max(o.speed_m_s for o in small)',
        ("tests/test_bifurcation.py::test_hopf_type_on_branches_with_small_orbits_on_both_sides",),
        "the Hopf type from the fastest small orbit instead of the slowest", fast=True),
    Mutation(
        "bifurcation_json_hopf_in_m_s", "analysis_value", "src/railhunt/analysis/bifurcation.py",
        '"hopf": {"speed_km_h": self.linear_critical_speed_m_s * 3.6,', '"hopf": {"speed_km_h": self.linear_critical_speed_m_s,',
        ("tests/test_bifurcation.py::test_bifurcation_cli_writes_the_named_keys",),
        "bifurcation.json's hopf.speed_km_h written in m/s"),
    Mutation(
        "bifurcation_json_branch_in_m_s", "analysis_value", "src/railhunt/analysis/bifurcation.py",
        '"speed_km_h": [o.speed_m_s * 3.6 for o in self.orbits],', '"speed_km_h": [o.speed_m_s for o in self.orbits],',
        ("tests/test_bifurcation.py::test_bifurcation_cli_writes_the_named_keys",),
        "bifurcation.json's branch speeds written in m/s"),
    Mutation(
        "assess_bogie_mass_without_wheelsets", "analysis_value", "src/railhunt/analysis/assessment.py",
        'return float(p[body.mass] + sum(p["m_w"] for w in model.vehicle.wheelsets if w.body == frame))',
        "return float(p[body.mass])",
        ("tests/test_assessment.py::test_a_decaying_run_below_the_critical_speed_is_stable",),
        "the frame-acceleration limit with the bogie mass of the frame alone"),
    Mutation(
        "assess_band_4_hz", "analysis_value", "src/railhunt/analysis/assessment.py",
        "BAND_HALF_WIDTH_HZ = 2.0", "BAND_HALF_WIDTH_HZ = 4.0",
        ("tests/test_assessment.py::test_band_pass_removes_a_component_just_outside_f0_plus_2_hz",),
        "the band-pass f0 +- 4 Hz instead of +- 2 Hz", fast=True),
    Mutation(
        "parameter_damping_ratio_up_to_2", "parameter_range", "src/railhunt/parameters/checks.py",
        '"primary_damping_ratio": (\n        0.0, 1.0,', '"primary_damping_ratio": (\n        0.0, 2.0,',
        ("tests/test_parameter_ranges.py::test_damping_checks_refuse_an_overdamped_element",),
        "the damping-ratio check allows up to 2 (an overdamped element passes)", fast=True),
    Mutation(
        "parameter_check_open_upper_end", "parameter_range", "src/railhunt/parameters/checks.py",
        "return bool(np.isfinite(self.value) and self.low <= self.value <= self.high)",
        "return bool(np.isfinite(self.value) and self.low <= self.value <= 1.01 * self.high)",
        ("tests/test_parameter_ranges.py::test_every_consistency_check_at_its_range_ends",),
        "a consistency check passes values 1 % above its range"),
    Mutation(
        "parameter_upper_bound_off", "parameter_range", "src/railhunt/parameters/core.py",
        "self.upper is not None and v > self.upper", "self.upper is not None and v > 1.001 * self.upper",
        ("tests/test_parameter_ranges.py::test_every_parameter_at_its_range_ends",),
        "a parameter's hard upper bound lets values just above through"),
    Mutation(
        "parameter_plausible_low_end", "parameter_range", "src/railhunt/parameters/core.py",
        "not (self.plausible[0] <= v <= self.plausible[1])", "not (0.99 * self.plausible[0] <= v <= self.plausible[1])",
        ("tests/test_parameter_ranges.py::test_every_parameter_at_its_range_ends",),
        "a parameter's plausible range lets values just below its low end through"),
    Mutation(
        "map_meshgrid_xy", "map_chunks", "src/railhunt/maps/spec.py",
        'indexing="ij")', 'indexing="xy")',
        ("tests/test_map.py::test_a_map_with_the_default_chunks_equals_the_pointwise_critical_speeds",),
        "a chunk's grid built with xy indexing (rows and columns of a chunk swapped)"),
    Mutation(
        "car_vertical_lever_sign", "car_twin", "src/railhunt/model/geometry.py",
        '2: {"Z": 1.0, "phi": r[1], "theta": -r[0]},', '2: {"Z": 1.0, "phi": r[1], "theta": r[0]},',
        ("tests/test_twin_vehicles.py::test_car_geometric_twin_stiffness_equals_the_reference",),
        "the pitch lever of the vertical elements' point Jacobian with the wrong sign", fast=True),
    Mutation(
        "car_vertical_roll_lever_sign", "car_twin", "src/railhunt/model/geometry.py",
        '2: {"Z": 1.0, "phi": r[1], "theta": -r[0]},', '2: {"Z": 1.0, "phi": -r[1], "theta": -r[0]},',
        ("tests/test_twin_vehicles.py::test_one_sided_element_geometric_twin_stiffness_equals_the_reference",),
        "the roll lever of the vertical elements' point Jacobian with the wrong sign (on both sides of a mirror-"
        "symmetric vehicle it cancels in K: a one-sided element shows it)"),
    Mutation(
        "critical_speed_coarse_search", "self_comparison", "src/railhunt/analysis/critical_speed.py",
        "    xtol: float = 1e-7,\n    progress: bool = False,\n) -> CriticalSpeed:",
        "    xtol: float = 1e-2,\n    progress: bool = False,\n) -> CriticalSpeed:",
        ("tests/test_car.py::test_study_critical_speeds_are_where_the_force_model_turns_unstable",),
        "critical_speed's search stops at 1 %: the car study and the function its old test compared it with "
        "share the error"),
    Mutation(
        "peak_decay_rate_whole_run", "self_comparison", "src/railhunt/studies/decay.py",
        "half = t >= t[-1] / 2", "half = t >= 0.0",
        ("tests/test_car.py::test_study_growth_check_against_its_own_run",),
        "the peak fit of the growth check over the whole run (the faster modes not yet died out), shared by the "
        "car study and the old test's own comparison"),
    Mutation(
        "twin_spin_creep_dropped", "tolerance", "src/railhunt/mujoco_twin/kinematics.py",
        "xi_sp = (w2 + ny * w1) / V + sigma * g / r0", "xi_sp = w2 / V",
        ("tests/test_twin_vehicles.py::test_car_crossval_meets_the_targets",),
        "the twin's spin creepage without the normal's tilt, seen by the car's cross-validation"),
    Mutation(
        "time_axis_off_by_one", "tolerance", "src/railhunt/solvers/runge_kutta.py",
        "t_out = t0 + dt * np.asarray(idx, float)", "t_out = np.linspace(t0, t0 + dt * idx[-1], len(idx) + 1)[:-1]",
        ("tests/test_stability.py::test_eigenvalue_matches_time_domain_growth",),
        "the recorded time axis of a fixed-step run one sample short (times 1/n too short)"),
    Mutation(
        "zero_crossings_not_interpolated", "tolerance", "src/railhunt/analysis/signals.py",
        "return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])", "return t[idx]",
        ("tests/test_stability.py::test_eigenvalue_matches_time_domain_growth",),
        "the frequency from zero crossings at the sample before each (not interpolated)"),
    Mutation(
        "reference_yaw_creep_factor", "reference_physics", "src/railhunt/wheel_rail/contact.py",
        "lat = (Yd + (r0 + a * g) * phid) / V - (1.0 + g * g) * psi",
        "lat = (Yd + (r0 + a * g) * phid) / V - psi",
        ("tests/test_mujoco_twin.py::test_crossval_below_critical_1mm",),
        "the reference's lateral creepage without the (1 + g^2) of the shifted contact"),
    Mutation(
        "reference_roll_lever", "reference_physics", "src/railhunt/wheel_rail/contact.py",
        "Q_phi = (r0 + a * g) * Q_Y", "Q_phi = r0 * Q_Y",
        ("tests/test_mujoco_twin.py::test_gyroscopic_moments_come_from_the_spinning_axle",),
        "the reference's roll lever of the lateral creep force without a g"),
    Mutation(
        "reference_gyroscopic_sign", "reference_physics", "src/railhunt/wheel_rail/contact.py",
        "return 0.0, -H * phid, 0.0, H * psid", "return 0.0, H * phid, 0.0, -H * psid",
        ("tests/test_mujoco_twin.py::test_critical_speed_of_the_twin",
         "tests/test_mujoco_twin.py::test_least_damped_eigenvalues_match"),
        "the reference's gyroscopic moments with the wrong sign (the twin's come from MuJoCo's spinning axles)"),
    Mutation(
        "reference_preload_yaw_sign", "reference_physics", "src/railhunt/wheel_rail/contact.py",
        "Q_psi = arm * g * W * psi", "Q_psi = -arm * g * W * psi",
        ("tests/test_mujoco_twin.py::test_wheel_rail_stiffness_differs_from_the_first_order_spec_only_by_second_order_terms",),
        "the reference's gravitational yaw stiffness with the wrong sign"),
    Mutation(
        "jit_cache_own_file_only", "stale_cache", "src/railhunt/_jit.py",
        "todo.extend(_imports(name, path) - set(seen))", "todo.extend(set())",
        ("tests/test_jit_cache.py::test_an_edited_callee_is_recompiled",
         "tests/test_jit_cache.py::test_the_twin_kernel_closure_holds_its_kinematics"),
        "numba's cache keyed on the kernel's own file only"),
    Mutation(
        "doccheck_ten_units", "doc_check", "tests/doccheck.py",
        "tol = max(digits * max(_last_digit(a), _last_digit(b)), atol)",
        "tol = max(10 * digits * max(_last_digit(a), _last_digit(b)), atol)",
        ("tests/test_doccheck.py::test_a_change_beyond_the_tolerance_fails",),
        "the doc tests accept ten units of the last digit", fast=True),
)


@dataclass
class Outcome:
    """What one mutation run gave."""

    name: str
    status: str  # caught | survived | stale | error | timeout
    seconds: float
    failed: list[str] = field(default_factory=list)
    detail: str = ""
    digest: str = ""


def copy_tree(dest: Path, root: Path = ROOT) -> Path:
    """Copy the working tree into ``dest`` (keeping ``__pycache__``, so numba's cache of unchanged kernels hits)."""
    dest.mkdir(parents=True, exist_ok=True)
    for entry in root.iterdir():
        if entry.name in NOT_COPIED:
            continue
        target = dest / entry.name
        if entry.is_dir() and not entry.is_symlink():
            shutil.copytree(entry, target, symlinks=True)
        else:
            shutil.copy2(entry, target, follow_symlinks=False)
    return dest


def apply(mutation: Mutation, tree: Path) -> bool:
    """Apply the edit in ``tree``; False if its old text does not occur exactly once."""
    path = tree / mutation.file
    text = path.read_text()
    if text.count(mutation.old) != 1:
        return False
    path.write_text(text.replace(mutation.old, mutation.new))
    return True


def _pytest(tree: Path, tests, timeout: float) -> tuple[int | None, str]:
    """pytest in ``tree`` on the node ids, golden tests deselected; (exit status or None on timeout, output)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tree / "src"), *filter(None, [os.environ.get("PYTHONPATH")])]))
    env.setdefault("MUJOCO_GL", "egl")
    env.pop("PYTEST_ADDOPTS", None)
    golden = " and ".join(f"not {g}" for g in GOLDEN)
    cmd = [sys.executable, "-m", "pytest", "-q", "-rf", "-p", "no:cacheprovider", "-m", "slow or not slow",
           "-k", golden, *tests]
    try:
        r = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        return None, out
    return r.returncode, r.stdout + r.stderr


def _failed(output: str) -> list[str]:
    return [ln.split()[1] for ln in output.splitlines() if ln.startswith("FAILED ")]


def run_mutation(mutation: Mutation, timeout: float = TIMEOUT_S) -> Outcome:
    """Apply one mutation to a temporary copy of the tree and run its tests there."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="railhunt_mutant_") as tmp:
        tree = copy_tree(Path(tmp) / "tree")
        if not apply(mutation, tree):
            return Outcome(mutation.name, "stale", 0.0, detail=f"the old text is not in {mutation.file} exactly once",
                           digest=mutation.digest())
        rc, out = _pytest(tree, mutation.tests, timeout)
    dt = time.perf_counter() - t0
    tail = "\n".join(out.strip().splitlines()[-3:])
    if rc is None:
        return Outcome(mutation.name, "timeout", dt, detail=tail, digest=mutation.digest())
    status = {0: "survived", 1: "caught"}.get(rc, "error")
    return Outcome(mutation.name, status, dt, _failed(out), tail if status != "caught" else "", mutation.digest())


def run_baseline(mutations, timeout: float = TIMEOUT_S) -> tuple[bool, str]:
    """The named tests of ``mutations`` on an unmutated copy: they must all pass (else 'caught' means nothing)."""
    tests = sorted({t for m in mutations for t in m.tests})
    with tempfile.TemporaryDirectory(prefix="railhunt_baseline_") as tmp:
        tree = copy_tree(Path(tmp) / "tree")
        rc, out = _pytest(tree, tests, timeout)
    return rc == 0, "\n".join(out.strip().splitlines()[-5:])


def select(names=None, fast: bool = False) -> list[Mutation]:
    """The mutations by name (all if none given), or the fast ones."""
    ms = [m for m in MUTATIONS if not fast or m.fast]
    if names:
        known = {m.name: m for m in MUTATIONS}
        unknown = [n for n in names if n not in known]
        if unknown:
            raise SystemExit(f"mutate: unknown mutation(s) {', '.join(unknown)} (known: {', '.join(known)})")
        ms = [known[n] for n in names]
    return ms


# ----------------------------------------------------------------------------- docs/testing.md
def _test_groups() -> dict[str, list[str]]:
    """Test file -> the classes of bug its tests are named to catch (from the mutation list)."""
    groups: dict[str, list[str]] = {}
    for m in MUTATIONS:
        for t in m.tests:
            f = t.split("::")[0]
            if m.bug_class not in groups.setdefault(f, []):
                groups[f].append(m.bug_class)
    return {f: sorted(c, key=list(CLASSES).index) for f, c in sorted(groups.items())}


def render_doc(results: dict) -> str:
    """docs/testing.md from :data:`MUTATIONS`, :data:`CLASSES` and the last full run's results."""
    lines = [
        "# Testing: which bugs the tests catch",
        "",
        "<!-- Written by scripts/mutate.py (--write-doc after a full run, --doc-only from the stored results);"
        " tests/test_mutations.py checks it is current. -->",
        "",
        "The default suite (`python -m pytest`) runs the physics and numerics tests; the slow studies run with"
        " `-m slow`. Small, plausible bugs are put into a temporary copy of the tree, one at a time, by"
        " `scripts/mutate.py`, and the tests named for each must fail there. Golden and file-consistency tests"
        f" (stored documents and model files; pytest -k {', '.join(GOLDEN)}) are deselected in those runs, so"
        " every bug below is caught by a test of its physics. The default suite runs the mutations marked"
        " *fast*; `python -m pytest -m slow tests/test_mutations.py` or `python scripts/mutate.py` runs all.",
        "",
        "## Classes of bug and the tests that guard against them",
        "",
        "| class | bug |",
        "|---|---|",
    ]
    lines += [f"| `{k}` | {v} |" for k, v in CLASSES.items()]
    lines += ["", "| tests | classes of bug |", "|---|---|"]
    lines += [f"| `{f}` | {', '.join(f'`{c}`' for c in cs)} |" for f, cs in _test_groups().items()]
    lines += _tolerance_lines()
    run = results.get("run", {})
    lines += ["", "## The last full run", ""]
    outcomes = results.get("outcomes", {})
    if run:
        counts = {s: sum(1 for o in outcomes.values() if o["status"] == s) for s in ("caught", "survived", "stale",
                                                                                      "error", "timeout")}
        lines += [f"{len(outcomes)} mutations: " + ", ".join(f"{n} {s}" for s, n in counts.items() if n)
                  + f"; baseline (the named tests on the unmutated tree) {'passed' if run.get('baseline') else 'FAILED'}.",
                  ""]
    lines += ["| mutation | class | fast | bug | tests that must fail | result |", "|---|---|---|---|---|---|"]
    for m in MUTATIONS:
        o = outcomes.get(m.name)
        res = "not run" if o is None else (o["status"] if o.get("digest") == m.digest() else f"{o['status']} (stale: "
                                                                                              "the mutation changed since)")
        tests = "<br>".join(f"`{t}`" for t in m.tests)
        lines.append(f"| `{m.name}` | `{m.bug_class}` | {'yes' if m.fast else ''} | {m.what} | {tests} | {res} |")
    return "\n".join(lines) + "\n"


def _tolerance_lines() -> list[str]:
    """The tolerances set from measured agreement (tests/data/tolerances.json, scripts/measure_tolerances.py)."""
    path = ROOT / "tests" / "data" / "tolerances.json"
    if not path.exists():
        return []
    t = json.loads(path.read_text())
    lines = ["", "## Tolerances from measured agreement", "",
             "Every cross-engine (MuJoCo twin against the reference model) and time-against-eigenvalue tolerance is"
             f" set from the agreement measured by `{t['written_by']}` ({t['rule']}); the tests read it from"
             " `tests/data/tolerances.json` and fail when the agreement leaves it or becomes ten times better. Two"
             " linearisations that carry the same terms agree to their finite differences: such an agreement is"
             " noise, and its tolerance is set from the comparison's numerical floor (the column floor;"
             " tests/agreements.py says why).", "",
             "| agreement | measured | floor | tolerance | checked by |", "|---|---|---|---|---|"]
    for name, e in t["tolerances"].items():
        floor = f"{e['floor']:.3g}" if "floor" in e else ""
        lines.append(f"| `{name}` | {e['measured']:.3g} | {floor} | {e['tolerance']:.3g} | `{e['test']}` |")
    return lines


def load_results() -> dict:
    return json.loads(RESULTS.read_text()) if RESULTS.exists() else {}


def write_doc(results: dict) -> None:
    from railhunt.io import atomic_path  # noqa: PLC0415 - the runner itself needs no railhunt

    for path, text in ((RESULTS, json.dumps(results, indent=1, sort_keys=True) + "\n"), (DOC, render_doc(results))):
        with atomic_path(path) as tmp:
            Path(tmp).write_text(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run these mutations only")
    ap.add_argument("--fast", action="store_true", help="only the mutations the default test suite runs")
    ap.add_argument("--write-doc", action="store_true", help="run every mutation, then write docs/testing.md")
    ap.add_argument("--doc-only", action="store_true", help="write docs/testing.md from the stored results")
    ap.add_argument("--no-baseline", action="store_true", help="skip the run of the named tests on the unmutated tree")
    ap.add_argument("--timeout", type=float, default=TIMEOUT_S, help="time limit of one pytest run [s]")
    args = ap.parse_args(argv)
    if args.doc_only:
        write_doc(load_results())
        print(f"mutate: wrote {DOC.relative_to(ROOT)}")
        return 0
    # --write-doc runs every mutation, or with --only those named, merged into the stored results
    ms = select(args.only, args.fast and not args.write_doc)
    baseline = True
    if not args.no_baseline:
        baseline, tail = run_baseline(ms, args.timeout)
        print(f"baseline: {'passed' if baseline else 'FAILED'}" + ("" if baseline else f"\n{tail}"), flush=True)
    outcomes = {}
    for m in ms:
        o = run_mutation(m, args.timeout)
        outcomes[m.name] = asdict(o)
        print(f"{o.status:9s} {o.seconds:7.1f} s  {m.name}" + (f"  ({o.detail})" if o.detail else ""), flush=True)
    n = {s: sum(1 for o in outcomes.values() if o["status"] == s) for s in ("caught", "survived", "stale", "error",
                                                                          "timeout")}
    print("mutate: " + ", ".join(f"{v} {k}" for k, v in n.items()))
    if args.write_doc:
        stored = load_results() if args.only else {}
        merged = {**stored.get("outcomes", {}), **outcomes}
        merged = {m.name: merged[m.name] for m in MUTATIONS if m.name in merged}
        write_doc({"run": {"baseline": baseline and stored.get("run", {}).get("baseline", True)}, "outcomes": merged})
        print(f"mutate: wrote {DOC.relative_to(ROOT)} and {RESULTS.relative_to(ROOT)}")
    return 0 if baseline and n["caught"] == len(ms) else 1


if __name__ == "__main__":
    sys.exit(main())
