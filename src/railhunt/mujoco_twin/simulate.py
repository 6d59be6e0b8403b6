"""Time simulation, linearisation, critical speed and speed benchmark of the MuJoCo twin."""

from __future__ import annotations

import time
from typing import Any, Sequence

import mujoco
import numpy as np
from scipy.optimize import brentq

from ..analysis import DEFAULT_SPEED_RANGE, CriticalSpeed, Mode
from ..analysis.modes import modal_analysis
from ..errors import RailhuntError, StabilityError
from ..model import N_DOF
from ..parameters import ParameterSet, load
from ..simulation import TimeResponse
from ..wheel_rail import LINEAR_KALKER, CreepLaw
from .callback import WheelRailCallback
from .model import INTEGRATORS, build_model

__all__ = [
    "simulate_mujoco",
    "linearise_mujoco",
    "eigenvalues_mujoco",
    "critical_speed_mujoco",
    "benchmark",
    "warnings_of",
]


def warnings_of(d: mujoco.MjData) -> dict[str, int]:
    """MuJoCo warnings raised in ``d`` (name: count), empty if none."""
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(d.warning) if w.number > 0}


def _state_to_data(m, d, x0) -> None:
    x0 = np.asarray(x0, float).reshape(-1)
    if x0.shape != (2 * N_DOF,):
        raise RailhuntError(f"x0 must have shape ({2 * N_DOF},), got {x0.shape}")
    if m.nq != N_DOF or m.nv != N_DOF:
        raise RailhuntError(f"model has nq={m.nq}, nv={m.nv}; expected {N_DOF}")
    mujoco.mj_resetData(m, d)
    d.qpos[:] = x0[:N_DOF]
    d.qvel[:] = x0[N_DOF:]


def simulate_mujoco(
    params: ParameterSet | None,
    speed_m_s: float,
    duration: float,
    dt: float,
    x0,
    record_every: int = 1,
    integrator: str = "rk4",
    callback: str = "auto",
    variant: str = "geometric",
    law: CreepLaw = LINEAR_KALKER,
    model: mujoco.MjModel | None = None,
) -> TimeResponse:
    """Simulate the MuJoCo twin on tangent track, flange contact active.

    Parameters
    ----------
    params : ParameterSet or None
        Parameters (None: default set); ignored if ``model`` is given.
    speed_m_s : float
        Forward speed [m/s].
    duration : float
        Simulated time [s]; rounded to a whole number of steps.
    dt : float
        Time step [s].
    x0 : array (24,)
        Initial state: 12 coordinates [m, rad] then 12 rates [m/s, rad/s],
        in :data:`railhunt.model.STATE_NAMES` order (= MuJoCo qpos, qvel).
    record_every : int
        Keep every k-th step (the last one always).
    integrator : {"rk4", "implicitfast", "euler"}
        MuJoCo integrator.
    callback : {"auto", "python", "compiled"}
        Wheel-rail callback backend (:class:`WheelRailCallback`).
    variant : {"geometric", "linear"}
        Spring model (:func:`~railhunt.mujoco_twin.build_spec`).
    law : CreepLaw
        Creep law.
    model : mujoco.MjModel, optional
        A model from :func:`build_model` to reuse (its own dt and integrator
        are overridden by ``dt`` and ``integrator``).

    Returns
    -------
    TimeResponse
        ``engine="mujoco"``; ``info`` holds integrator, backend, variant,
        steps per second and MuJoCo warnings (empty if none).

    Raises
    ------
    StabilityError
        If the state becomes non-finite or MuJoCo reports a warning.
    """
    if integrator not in INTEGRATORS:
        raise RailhuntError(f"integrator {integrator!r}: allowed {', '.join(INTEGRATORS)}")
    p = load() if params is None else params
    V, T, h = float(speed_m_s), float(duration), float(dt)
    for name, v, unit in (("speed", V, "m/s"), ("duration", T, "s"), ("dt", h, "s")):
        if not (np.isfinite(v) and v > 0):
            raise RailhuntError(f"{name} = {v!r}: must be finite and > 0 {unit}")
    k = int(record_every)
    if k < 1:
        raise RailhuntError(f"record_every = {record_every!r}: must be >= 1")
    n = int(round(T / h))
    if n < 1:
        raise RailhuntError(f"dt = {h!r} s is longer than the duration {T!r} s")
    m = build_model(p, dt=h, integrator=integrator, variant=variant) if model is None else model
    m.opt.timestep = h
    m.opt.integrator = INTEGRATORS[integrator]
    d = mujoco.MjData(m)
    _state_to_data(m, d, x0)
    idx = list(range(0, n + 1, k))
    if idx[-1] != n:
        idx.append(n)
    out = np.empty((len(idx), 2 * N_DOF))
    out[0, :N_DOF] = d.qpos
    out[0, N_DOF:] = d.qvel
    cb = WheelRailCallback(m, V, law=law, backend=callback)
    t0 = time.perf_counter()
    with cb.installed():
        done = 0
        for j, target in enumerate(idx[1:], start=1):
            mujoco.mj_step(m, d, nstep=target - done)
            done = target
            out[j, :N_DOF] = d.qpos
            out[j, N_DOF:] = d.qvel
    wall = time.perf_counter() - t0
    warn = warnings_of(d)
    if warn or not np.all(np.isfinite(out)):
        raise StabilityError(
            f"MuJoCo run diverged or warned at V = {V:g} m/s with dt = {h:g} s ({integrator}): {warn or 'non-finite state'}"
        )
    info: dict[str, Any] = {
        "integrator": integrator,
        "callback": cb.backend,
        "variant": variant,
        "params": getattr(p, "name", "custom"),
        "steps": n,
        "steps_per_s": n / wall if wall > 0 else float("inf"),
        "mujoco_version": mujoco.__version__,
        "warnings": warn,
    }
    return TimeResponse(h * np.asarray(idx, float), out, V, h, "mujoco", info)


# ----------------------------------------------------------------- linearise
def linearise_mujoco(
    params: ParameterSet | None,
    speed_m_s: float,
    dt: float = 1e-3,
    eps: float = 1e-6,
    variant: str = "geometric",
    model: mujoco.MjModel | None = None,
) -> np.ndarray:
    """Continuous-time state matrix of the twin at ``q = 0`` from MuJoCo's own derivatives.

    ``mjd_transitionFD`` (centred differences, wheel-rail callback installed)
    of one step of MuJoCo's semi-implicit Euler integrator with its implicit
    damping disabled. That step updates the velocity as
    ``v+ = v + dt qacc(q, v)``, so its velocity rows give the continuous
    Jacobians exactly, for any ``dt``: ``d qacc/dq = A_d[v, q] / dt`` and
    ``d qacc/dv = (A_d[v, v] - I) / dt``. (``mjd_transitionFD`` does not
    support RK4 in MuJoCo 4.0, and ``log(z) / dt`` of the Euler map would be
    off by ``lambda dt / 2``.) The eigenvalues of the result are MuJoCo's
    continuous eigenvalues ``log(z) / dt`` in the limit of a small step.

    Returns
    -------
    A : ndarray (24, 24)
        ``x_d = A x`` with ``x = (qpos, qvel)`` [1/s, 1/s^2].
    """
    p = load() if params is None else params
    m = build_model(p, dt=dt, integrator="euler", variant=variant) if model is None else model
    saved = (m.opt.integrator, m.opt.timestep, m.opt.disableflags)
    nv = m.nv
    Ad = np.zeros((2 * nv + m.na, 2 * nv + m.na))
    try:
        m.opt.integrator = INTEGRATORS["euler"]
        m.opt.timestep = float(dt)
        m.opt.disableflags = m.opt.disableflags | int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)
        d = mujoco.MjData(m)
        with WheelRailCallback(m, speed_m_s, flange=False).installed():
            mujoco.mjd_transitionFD(m, d, eps, True, Ad, None, None, None)
    finally:
        m.opt.integrator, m.opt.timestep, m.opt.disableflags = saved
    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, :nv] = Ad[nv:, :nv] / dt
    A[nv:, nv:] = (Ad[nv:, nv:] - np.eye(nv)) / dt
    return A


def eigenvalues_mujoco(params: ParameterSet | None, speed_m_s: float, dt: float = 1e-3, **kw) -> np.ndarray:
    """Eigenvalues [1/s] of MuJoCo's linearisation (:func:`linearise_mujoco`), largest real part first."""
    lam = np.linalg.eigvals(linearise_mujoco(params, speed_m_s, dt=dt, **kw))
    return lam[np.argsort(-lam.real, kind="stable")]


def _least_damped_mode(A: np.ndarray, m: mujoco.MjModel, speed_m_s: float) -> Mode:
    """Least-damped mode of MuJoCo's linearisation, energy shares from MuJoCo's mass matrix."""
    M = np.zeros((m.nv, m.nv))
    dd = mujoco.MjData(m)
    mujoco.mj_forward(m, dd)
    mujoco.mj_fullM(m, dd, M)
    return modal_analysis(A, np.diag(M), speed_m_s).least_damped


def critical_speed_mujoco(
    params: ParameterSet | None = None,
    speed_range: Sequence[float] = DEFAULT_SPEED_RANGE,
    dt: float = 1e-3,
    grid_points: int = 40,
    xtol: float = 1e-7,
    variant: str = "geometric",
) -> CriticalSpeed:
    """Critical speed from MuJoCo's own linearisation.

    ``g(V)`` = largest real part of the eigenvalues of
    :func:`linearise_mujoco` (from ``mjd_transitionFD``), bracketed on the same
    geometric grid as :func:`railhunt.analysis.critical_speed` and refined by
    Brent's method.

    Returns
    -------
    CriticalSpeed
        With the least-damped mode at onset (shape from MuJoCo's eigenvectors).
    """
    lo, hi = (float(v) for v in speed_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise RailhuntError(f"speed range {speed_range!r} m/s: need 0 < low < high")
    p = load() if params is None else params
    m = build_model(p, dt=dt, variant=variant)
    count = [0]

    def g(V):
        count[0] += 1
        return float(np.linalg.eigvals(linearise_mujoco(p, V, dt=dt, model=m)).real.max())

    prev = None
    for v in np.geomspace(lo, hi, grid_points):
        if g(v) >= 0.0:
            root = v if prev is None else brentq(g, prev, v, xtol=xtol * prev, rtol=4 * np.finfo(float).eps)
            mode = _least_damped_mode(linearise_mujoco(p, root, dt=dt, model=m), m, root)
            return CriticalSpeed(float(root), mode.frequency_hz, mode, (lo, hi), count[0] + 1)
        prev = v
    return CriticalSpeed(None, None, None, (lo, hi), count[0])


# ----------------------------------------------------------------- benchmark
def benchmark(
    params: ParameterSet | None = None,
    speed_m_s: float = 30.0,
    dt: float = 1e-4,
    steps: int = 20000,
    integrator: str = "rk4",
    backends: Sequence[str] = ("python", "compiled"),
    repeats: int = 3,
) -> dict[str, Any]:
    """Steps per second of ``mj_step`` with the wheel-rail callback against bare ``mj_step``.

    Same compiled model, integrator and step for every run, all in this call;
    each rate is the best of ``repeats``. A backend that is not available
    here is reported as None.

    Returns
    -------
    dict
        ``bare_steps_per_s``, ``<backend>_steps_per_s``, ``<backend>_ratio``
        (callback rate / bare rate), ``ratio`` (best backend's ratio),
        ``target_ratio`` (0.5), ``meets_target`` and the run settings.
    """
    p = load() if params is None else params
    m = build_model(p, dt=dt, integrator=integrator)
    d = mujoco.MjData(m)

    def rate(cb):
        best = 0.0
        for _ in range(repeats):
            mujoco.mj_resetData(m, d)
            d.qpos[4] = 1e-3
            t = time.perf_counter()
            if cb is None:
                mujoco.mj_step(m, d, nstep=steps)
            else:
                with cb.installed():
                    mujoco.mj_step(m, d, nstep=steps)
            best = max(best, steps / (time.perf_counter() - t))
        return best

    out: dict[str, Any] = {
        "integrator": integrator, "dt": dt, "steps": steps, "speed_m_s": float(speed_m_s),
        "mujoco_version": mujoco.__version__, "target_ratio": 0.5,
    }
    bare = rate(None)
    out["bare_steps_per_s"] = bare
    ratios = []
    for b in backends:
        try:
            cb = WheelRailCallback(m, speed_m_s, backend=b)
        except RailhuntError:
            out[f"{b}_steps_per_s"] = None
            out[f"{b}_ratio"] = None
            continue
        r = rate(cb)
        out[f"{b}_steps_per_s"] = r
        out[f"{b}_ratio"] = r / bare
        ratios.append(r / bare)
    out["ratio"] = max(ratios) if ratios else None
    out["meets_target"] = bool(ratios) and max(ratios) >= 0.5
    return out
