"""Speed of railhunt, as ratios against baselines run in the same process.

    python scripts/benchmark.py            # full run, writes docs/benchmark.md
    python scripts/benchmark.py --quick    # small sizes, prints JSON only (used by the tests)

Targets (issues 2-4): critical speed >= 15x faster than a naive 600-point scan
plus bisection; 1,000 designs in < 3 s on one core; batched RK4 >= 20x faster
per run than a Python loop of single runs; MuJoCo with the wheel-rail callback
>= 50 % of bare mj_step; >= 30 rendered frames/s at 640x360.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # one core, as the targets say
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import railhunt  # noqa: E402
from railhunt.analysis import critical_speed, critical_speeds, max_real_part  # noqa: E402
from railhunt.solvers import integrate_fixed, integrate_scipy  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def best_of(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def naive_critical_speed(model, lo=1.0, hi=200.0, n=600, xtol=1e-7):
    """Baseline: a uniform 600-point eigenvalue scan of the speed range, then bisection in the
    first interval where the largest real part changes sign, to the same tolerance."""
    V = np.linspace(lo, hi, n)
    g = np.array([max_real_part(model, v) for v in V])
    k = int(np.argmax(g >= 0))
    if g[k] < 0:
        return None
    a, b = V[k - 1], V[k]
    while b - a > xtol * a:
        m = 0.5 * (a + b)
        if max_real_part(model, m) >= 0:
            b = m
        else:
            a = m
    return 0.5 * (a + b)


def bench_critical_speed(quick: bool) -> dict:
    model = railhunt.TruckModel()
    fast = best_of(lambda: critical_speed(model), 3 if quick else 10)
    naive = best_of(lambda: naive_critical_speed(model), 1 if quick else 3)
    v_fast = critical_speed(model).speed_m_s
    v_naive = naive_critical_speed(model)
    n = 100 if quick else 1000
    p = railhunt.load_params()
    lam = np.geomspace(0.02, 0.4, 40 if not quick else 10)
    r0 = np.linspace(0.3, 0.5, n // lam.size)
    designs = [p.replace(conicity=a, r_0=b) for a in lam for b in r0]
    t0 = time.perf_counter()
    v = critical_speeds(designs)
    t_batch = time.perf_counter() - t0
    return {
        "critical_speed_s": fast,
        "naive_scan_bisection_s": naive,
        "speedup": naive / fast,
        "agreement_m_s": abs(v_fast - v_naive),
        "batch_designs": len(designs),
        "batch_s": t_batch,
        "batch_unstable_found": int(np.isfinite(v).sum()),
    }


def bench_rk4(quick: bool) -> dict:
    model = railhunt.TruckModel()
    V = 2.0 * critical_speed(model).speed_m_s
    dt, T = 1e-3, (2.0 if quick else 10.0)
    n = int(round(T / dt))
    f = model.rhs_factory(V)
    rng = np.random.default_rng(0)
    X0 = np.zeros((64, 24))
    X0[:, 4] = rng.uniform(2e-3, 8e-3, 64)  # Y_w1: flange contact develops
    n_loop = 4 if quick else 8
    names = railhunt.STATE_NAMES

    def loop():  # what a user writes without the batch API: one simulate() per run
        for k in range(n_loop):
            railhunt.simulate(model, V, T, dt, {nm: X0[k, i] for i, nm in enumerate(names) if X0[k, i]})

    t_single = best_of(loop, 1 if quick else 2)
    per_run_single = t_single / n_loop
    t_batch = best_of(lambda: railhunt.simulate_batch(model, V, T, dt, X0), 1 if quick else 3)
    per_run_batch = t_batch / 64
    # accuracy-matched comparison with solve_ivp(RK45) on one flange-active run
    x0 = X0[0]
    t_ref = np.linspace(0, T, n + 1)
    _, y_ref, _ = integrate_scipy(f, x0, t_ref, method="DOP853", rtol=1e-12, atol=1e-15)
    t0 = time.perf_counter()
    _, y_rk4 = integrate_fixed(f, x0, dt, n)
    t_rk4 = time.perf_counter() - t0
    err_rk4 = float(np.abs(y_rk4[:, :12] - y_ref[:, :12]).max())
    rk45 = None
    for rtol in 10.0 ** -np.arange(4, 13):
        t0 = time.perf_counter()
        _, y45, nfev = integrate_scipy(f, x0, t_ref, method="RK45", rtol=rtol, atol=rtol * 1e-3)
        t45 = time.perf_counter() - t0
        err45 = float(np.abs(y45[:, :12] - y_ref[:, :12]).max())
        if err45 <= err_rk4:
            rk45 = {"rtol": float(rtol), "s": t45, "error": err45, "nfev": nfev}
            break
    return {
        "speed_m_s": V,
        "dt_s": dt,
        "duration_s": T,
        "single_steps_per_s": n / per_run_single,
        "batch64_run_steps_per_s": 64 * n / t_batch,
        "batch_speedup_per_run": per_run_single / per_run_batch,
        "rk4_s": t_rk4,
        "rk4_max_error": err_rk4,
        "rk45_matching": rk45,
        "rk45_over_rk4_time": None if rk45 is None else rk45["s"] / t_rk4,
    }


def bench_optional(module: str, quick: bool) -> dict | None:
    try:
        mod = __import__(f"railhunt.{module}", fromlist=["benchmark"])
        fn = getattr(mod, "benchmark")
    except (ImportError, AttributeError) as exc:
        return {"skipped": str(exc)}
    try:
        return fn(quick=quick)
    except TypeError:
        return fn()
    except Exception as exc:  # report, do not hide: the number is missing
        return {"error": f"{type(exc).__name__}: {exc}"}


def markdown(res: dict) -> str:
    c, r = res["critical_speed"], res["rk4"]
    L = [
        "# Benchmarks",
        "",
        "Written by `python scripts/benchmark.py`; do not edit by hand. Every ratio compares two runs in the same "
        "process on the same machine (" + res["machine"] + "), BLAS limited to one thread.",
        "",
        "## Critical speed (issue 2)",
        "",
        "| measure | value | target |",
        "|---|---|---|",
        f"| one design, bracketing + Brent | {c['critical_speed_s'] * 1e3:.2f} ms | |",
        f"| naive 600-point scan + bisection | {c['naive_scan_bisection_s'] * 1e3:.1f} ms | |",
        f"| speed-up | {c['speedup']:.1f}x | ≥ 15x |",
        f"| agreement of the two | {c['agreement_m_s']:.1e} m/s | |",
        f"| {c['batch_designs']} designs (conicity × r_0), stacked | {c['batch_s']:.2f} s | < 3 s |",
        "",
        "## RK4 (issue 2)",
        "",
        f"10 s flange-active run at {r['speed_m_s'] * 3.6:.0f} km/h, dt = {r['dt_s']:g} s.",
        "",
        "| measure | value | target |",
        "|---|---|---|",
        f"| single run | {r['single_steps_per_s']:.0f} steps/s | |",
        f"| batch of 64 runs | {r['batch64_run_steps_per_s']:.0f} run-steps/s | |",
        f"| batch speed-up per run over a Python loop of single runs | {r['batch_speedup_per_run']:.1f}x | ≥ 20x |",
        f"| RK4 time, max error vs DOP853 (rtol 1e-12) | {r['rk4_s']:.3f} s, {r['rk4_max_error']:.2e} | |",
    ]
    if r["rk45_matching"]:
        m = r["rk45_matching"]
        L.append(f"| solve_ivp(RK45) at the same accuracy (rtol {m['rtol']:.0e}, error {m['error']:.2e}, "
                 f"{m['nfev']} evaluations) | {m['s']:.3f} s = {r['rk45_over_rk4_time']:.1f}x RK4 | |")
    for key, title in (("mujoco", "MuJoCo twin (issue 3)"), ("render", "Rendering (issue 4)")):
        L += ["", f"## {title}", ""]
        d = res.get(key) or {}
        if "skipped" in d or "error" in d:
            L.append(f"not measured: {d.get('skipped') or d.get('error')}")
            continue
        L += ["| measure | value |", "|---|---|"]
        for k, v in d.items():
            L.append(f"| {k} | {v:.4g} |" if isinstance(v, float) else f"| {k} | {v} |")
    return "\n".join(L) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="railhunt benchmarks")
    ap.add_argument("--quick", action="store_true", help="small sizes; print JSON, do not write docs")
    ap.add_argument("--skip", nargs="*", default=[], choices=["mujoco", "render"], help="sections to skip")
    args = ap.parse_args(argv)
    res = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"}
    res["critical_speed"] = bench_critical_speed(args.quick)
    res["rk4"] = bench_rk4(args.quick)
    for key, mod in (("mujoco", "mujoco_twin"), ("render", "render")):
        res[key] = {"skipped": "--skip"} if key in args.skip else bench_optional(mod, args.quick)
    print(json.dumps(res, indent=2, default=float))
    if not args.quick:
        (ROOT / "docs" / "benchmark.md").write_text(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
