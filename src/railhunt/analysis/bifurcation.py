"""Nonlinear hunting: periodic orbits, the bifurcation diagram and the nonlinear critical speed.

Three methods, as peers use them:

``continuation``
    Periodic orbits by single shooting (fixed-step RK4 over one period, the
    period an unknown, phase fixed by ``Yd_w1 = 0``), continued in speed by
    pseudo-arclength from the Hopf point of the linear analysis, round the
    fold and up to the highest speed. The shooting Jacobian is the exact
    derivative of the discrete RK4 map, integrated along the orbit in the
    compiled kernel (:func:`railhunt.solvers.nonlinear_rk4.flow_variational`);
    stability from the Floquet multipliers (the eigenvalues of the monodromy
    matrix, which the Jacobian holds); the fold is located between the
    orbits stepped on (:func:`continue_periodic_orbits`). The flange dead
    band of eq. (15) is rounded by a softplus of width ``flange_smoothing``
    so that the shooting map is smooth; its effect on the fold is measured by
    continuing once more at half the width.
``steps``
    The DTU way: from a hunting state at the highest speed, the speed is
    lowered in steps, each run starting from the end state of the previous
    one; the nonlinear critical speed is the lowest speed at which the
    hunting survives (refined by bisection between the last two steps).
``ramp``
    The GENSYS way: after a large disturbance the speed falls linearly in
    time; the speed at which the hunting dies out is recorded. Its bias
    grows with the ramp rate; two rates give the bias and a linear
    extrapolation to rate zero.

The amplitude of an orbit is the peak of ``|Y_w1|`` over one period [m].
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import RailhuntError
from ..model import TruckModel
from ..simulation import safe_time_step
from ..solvers.nonlinear_rk4 import flow, flow_variational
from .critical_speed import critical_speed
from .modes import modes

__all__ = [
    "PeriodicOrbit",
    "Branch",
    "MethodResult",
    "Bifurcation",
    "continue_periodic_orbits",
    "steps_method",
    "ramp_method",
    "bifurcation",
    "METHODS",
]

METHODS = ("continuation", "steps", "ramp")


def _iy(model: TruckModel) -> int:
    """State index of ``Y`` of the leading wheelset (``Y_w1``): the amplitude of an orbit."""
    return int(model.flange_dofs[0])


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class PeriodicOrbit:
    """One periodic orbit: speed [m/s], period [s], initial state, peak |Y_w1| [m], Floquet multipliers."""

    speed_m_s: float
    period_s: float
    x0: np.ndarray = field(repr=False)
    amplitude_m: float
    multipliers: np.ndarray = field(repr=False)

    @property
    def stable(self) -> bool:
        """All multipliers but the trivial one (closest to 1) inside the unit circle."""
        mu = np.asarray(self.multipliers)
        k = int(np.argmin(np.abs(mu - 1.0)))
        rest = np.delete(mu, k)
        return bool(np.all(np.abs(rest) < 1.0))


@dataclass
class Branch:
    """A branch of periodic orbits, in continuation order."""

    orbits: list[PeriodicOrbit]
    flange_smoothing_m: float
    clearance_m: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "speed_km_h": [o.speed_m_s * 3.6 for o in self.orbits],
            "amplitude_m": [o.amplitude_m for o in self.orbits],
            "frequency_hz": [1.0 / o.period_s for o in self.orbits],
            "stable": [o.stable for o in self.orbits],
            "flange_smoothing_m": self.flange_smoothing_m,
        }

    @property
    def fold_speed_m_s(self) -> float:
        """Lowest speed on the branch [m/s]."""
        return min(o.speed_m_s for o in self.orbits)


@dataclass
class MethodResult:
    """What one method found: its nonlinear critical speed [m/s] (None: not found), settings, cost."""

    name: str
    critical_speed_m_s: float | None
    settings: dict[str, Any]
    seconds: float
    detail: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        v = self.critical_speed_m_s
        return {"critical_speed_km_h": None if v is None else v * 3.6, "settings": self.settings,
                "seconds": self.seconds, **self.detail}


@dataclass
class Bifurcation:
    """The bifurcation diagram of one vehicle and creep law."""

    law: str
    linear_critical_speed_m_s: float
    hopf_frequency_hz: float
    hopf_type: str
    branches: list[Branch]
    methods: dict[str, MethodResult]
    speed_range_m_s: tuple[float, float]

    @property
    def nonlinear_critical_speed_m_s(self) -> float | None:
        """Lowest speed with a periodic orbit: the fold of continuation, else the lowest a method found."""
        c = self.methods.get("continuation")
        if c is not None and c.critical_speed_m_s is not None:
            return c.critical_speed_m_s
        found = [m.critical_speed_m_s for m in self.methods.values() if m.critical_speed_m_s is not None]
        return min(found) if found else None

    def to_dict(self) -> dict[str, Any]:
        nl = self.nonlinear_critical_speed_m_s
        return {
            "creep_law": self.law,
            "linear_critical_speed_km_h": self.linear_critical_speed_m_s * 3.6,
            "nonlinear_critical_speed_km_h": None if nl is None else nl * 3.6,
            "hopf": {"speed_km_h": self.linear_critical_speed_m_s * 3.6, "frequency_hz": self.hopf_frequency_hz,
                     "type": self.hopf_type},
            "branches": [b.to_dict() for b in self.branches],
            "methods": {k: m.to_dict() for k, m in self.methods.items()},
            "speed_range_km_h": [v * 3.6 for v in self.speed_range_m_s],
        }


# --------------------------------------------------------------------------- integration
def _dt_for(model: TruckModel, V: float, dt_max: float) -> float:
    """RK4 step [s]: at most ``dt_max``, and within 0.7 of the stability limit at V (free and flange engaged)."""
    return min(dt_max, 0.7 * safe_time_step(model, V))


def _steps_for(model: TruckModel, V: float, T: float, dt_max: float) -> int:
    """Steps per period ``T`` [s] with a step of :func:`_dt_for`."""
    return int(np.ceil(T / _dt_for(model, V, dt_max)))


# --------------------------------------------------------------------------- continuation
class _Shooting:
    """Residual and Jacobian of the shooting problem in scaled unknowns ``u = (x0 / s, T, V)``."""

    def __init__(self, model: TruckModel, smoothing: float, dt_max: float, scale: np.ndarray):
        self.model = model
        self.smoothing = smoothing
        self.dt_max = dt_max
        self.s = scale
        self.iyd = model.n_dof + _iy(model)  # Yd_w1: the phase condition
        self._rhs_cache: dict[float, Callable] = {}
        self.evaluations = 0

    def rhs(self, V: float):
        f = self._rhs_cache.get(V)
        if f is None:
            if len(self._rhs_cache) > 8:
                self._rhs_cache.clear()
            f = self.model.rhs_nonlinear(V, flange_smoothing=self.smoothing)
            self._rhs_cache[V] = f
        return f

    def unpack(self, u):
        return u[:-2] * self.s, float(u[-2]), float(u[-1])

    def flow(self, X, T, n, V):
        return flow(self.model, X, T, n, V, flange_smoothing=self.smoothing)

    def residual(self, u, n: int):
        x0, T, V = self.unpack(u)
        self.evaluations += 1
        xT, _ = self.flow(x0, T, n, V)
        return np.r_[(xT - x0) / self.s, x0[self.iyd] / self.s[self.iyd]]

    def jacobian(self, u, n: int):
        """``(r, J, M)``: residual, its Jacobian (25 x 26), the monodromy matrix (24 x 24)."""
        x0, T, V = self.unpack(u)
        m = x0.size
        hx = 1e-6 * self.s
        X = np.vstack([x0, x0 + np.diag(hx)])
        self.evaluations += 2
        XT, _ = self.flow(X, T, n, V)
        xT = XT[0]
        M = ((XT[1:] - xT) / hx[:, None]).T  # d xT / d x0
        hV = 1e-6 * max(V, 1.0)
        xTV, _ = self.flow(x0, T, n, V + hV)
        dV = (xTV - xT) / hV
        dT = self.rhs(V)(T, xT)  # d xT / d T: the vector field at the end (fixed number of steps)
        J = np.zeros((m + 1, m + 2))
        J[:m, :m] = (M - np.eye(m)) * (self.s[None, :] / self.s[:, None])
        J[:m, m] = dT / self.s
        J[:m, m + 1] = dV / self.s
        J[m, self.iyd] = 1.0
        r = np.r_[(xT - x0) / self.s, x0[self.iyd] / self.s[self.iyd]]
        return r, J, M


def _tangent(J: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    """Unit null vector of ``J`` (25 x 26), oriented along ``previous``."""
    _, _, vt = np.linalg.svd(J)
    t = vt[-1]
    if previous is not None and t @ previous < 0:
        t = -t
    return t / np.linalg.norm(t)


def _metric(u_len: int, V_scale: float) -> np.ndarray:
    """Weights of the arclength inner product: states (already scaled) 1, period 0, speed 1 / V_scale^2."""
    w = np.ones(u_len)
    w[-2] = 0.0
    w[-1] = 1.0 / V_scale**2
    return w


METHODS_CONTINUATION = ("variational", "finite-difference")


def continue_periodic_orbits(
    model: TruckModel,
    speed_range_m_s: tuple[float, float],
    flange_smoothing: float | None = None,
    dt_max: float = 2.5e-3,
    step: float = 0.15,
    max_points: int = 120,
    newton_tol: float = 1e-7,
    start_amplitude: float | None = None,
    on_orbit: Callable[[float, int], None] | None = None,
    method: str = "variational",
) -> tuple[Branch, dict[str, Any]]:
    """Continue the periodic orbits born at the Hopf point, round the fold, to the highest speed.

    Single shooting: the unknowns are the initial state, the period and the speed; the residual is the
    return ``x(T) - x(0)`` of a fixed-step RK4 run (``ceil(T / dt)`` steps) and the phase ``Yd_w1 = 0``;
    pseudo-arclength steps in the scaled unknowns. With ``method="variational"`` (the default) the
    Jacobian of the residual and the monodromy matrix are exact derivatives of the discrete RK4 map,
    integrated along the orbit by :func:`railhunt.solvers.nonlinear_rk4.flow_variational` (finite
    differences of whole trajectories where that kernel cannot run the model); the corrector is Broyden's
    quasi-Newton from the previous orbit's exact Jacobian, tightened to a residual of :data:`_RESIDUAL`
    where a multiplier besides the trivial one is near 1; the steps adapt to the Newton effort and to the
    turning of the tangent, with a second-order predictor where the branch bends gently; a turning point
    of the speed (the fold) found between two orbits is located by regula falsi on the speed component of
    the tangent and added to the branch, so that the fold speed is that of an orbit on the fold, not the
    lowest of the orbits stepped past it (docs/nonlinear.md: a step-refinement study).
    ``method="finite-difference"`` is the continuation before the variational kernel (the baseline of
    ``scripts/benchmark.py``): Jacobians from 26 trajectories, chord Newton, the fold the lowest orbit.

    Nothing of the cone's contact is in the continuation: it sees the model through ``flow`` and
    ``flow_variational``. The variational kernel differentiates each wheelset's contact forces through the
    creep law's partial derivatives and the model's creepage and normal-load maps (constant on the cone);
    its second way, ``jacobian="wheelset"``, differences the wheelset's forces in its eight coordinates and
    needs nothing but the compiled ``wheelset_forces``, as a contact from tables in the lateral shift would
    give it.

    Parameters
    ----------
    model : TruckModel
        The vehicle with its creep law.
    speed_range_m_s : (float, float)
        Speeds [m/s]; the branch is followed while it stays inside.
    flange_smoothing : float
        Width [m] of the rounding of the flange dead band (of the contact tables on profiles); None:
        :func:`default_smoothing`.
    dt_max : float
        Largest RK4 step [s] of the shooting.
    step : float
        First arclength step (scaled: states over the flange clearance, speed over
        5 % of the linear critical speed); adapted to the Newton effort and the
        turning of the branch, up to :data:`_STEP_GROWTH` times this.
    max_points, newton_tol, start_amplitude
        Caps and tolerances; the start is an orbit of this peak |Y_w1| [m] (None: :func:`default_start_amplitude`).
    on_orbit : callable, optional
        Called as ``on_orbit(speed_m_s, orbits_so_far)`` after each orbit (progress display).
    method : {"variational", "finite-difference"}
        How the shooting is linearised and continued (above).

    Returns
    -------
    Branch, dict
        The branch and a report (``converged``, ``reason``, counts).
    """
    if method not in METHODS_CONTINUATION:
        raise RailhuntError(f"continuation method {method!r}: allowed {', '.join(METHODS_CONTINUATION)}")
    flange_smoothing = default_smoothing(model) if flange_smoothing is None else float(flange_smoothing)
    start_amplitude = default_start_amplitude(model) if start_amplitude is None else float(start_amplitude)
    args = (model, speed_range_m_s, flange_smoothing, dt_max, step, max_points, newton_tol, start_amplitude,
            on_orbit)
    if method == "finite-difference":
        return _continue_finite_difference(*args)
    return _continue_variational(*args)


#: The cone's rounding of the flange dead band for the shooting [m] (its effect on the fold is measured at
#: half the width: docs/nonlinear.md).
CONE_SMOOTHING = 5e-4
#: On profiles the rounding applies to the whole contact tables, the centre included; it is this many table
#: steps (S1002 / 60E1's main contact jumps at a shift of 0.25 mm: a rounding of 0.5 mm moves the Hopf point
#: from 123 to 168 km/h, one of 0.04 mm by 0.03 km/h).
PROFILE_SMOOTHING_STEPS = 2.0


def default_smoothing(model: TruckModel) -> float:
    """The shooting's rounding width [m]: :data:`CONE_SMOOTHING` on the cone, :data:`PROFILE_SMOOTHING_STEPS`
    table steps on profiles."""
    tables = getattr(model, "contact_tables", None)
    return CONE_SMOOTHING if tables is None else PROFILE_SMOOTHING_STEPS * float(tables.step)


#: The start orbit's peak |Y_w1| [m] on the cone; on profiles at most :data:`START_JUMP_FRACTION` of the
#: shift where the main contact first jumps (the small orbits' own regime: beyond the jump the tangent no
#: longer describes the flow).
CONE_START_AMPLITUDE = 2e-4
START_JUMP_FRACTION = 0.25


def default_start_amplitude(model: TruckModel) -> float:
    """The continuation's start amplitude [m] (:data:`CONE_START_AMPLITUDE`, lowered on profiles below the
    first jump of the main contact: S1002 / 60E1 at 1:40 jumps at 0.25 mm, so 0.06 mm)."""
    first = _first_jump_shift(model)
    if first is None:
        return CONE_START_AMPLITUDE
    return min(CONE_START_AMPLITUDE, START_JUMP_FRACTION * first)


#: The steps method's threshold on the cone [m]: a limit cycle's peak |Y_w1| above it counts as hunting.
STEPS_THRESHOLD = 5e-4
#: On profiles the threshold is at most this fraction of the shift where the main contact first jumps. The cycles
#: that survive below the Hopf speed on S1002 / 60E1 are those that cross the jump (0.25 mm): the smallest of the
#: steps' branch keeps 0.34 mm at 81.4 km/h and the next step collapses to 0.03 mm (its fold, 79.8 km/h). The cone's
#: 0.5 mm would cut that branch where it shrinks through 0.5 mm (90.9 km/h), a threshold's crossing, not the fold.
JUMP_THRESHOLD_FRACTION = 0.5


def _first_jump_shift(model: TruckModel) -> float | None:
    """The shift [m] where the main contact of the model's tables first jumps (None: the cone, or no jump)."""
    tables = getattr(model, "contact_tables", None)
    if tables is None:
        return None
    jumps = tables.info.get("main_contact_jumps") or []
    if not jumps:
        return None
    return max(min(int(j["index"]) for j in jumps), 1) * float(tables.step)


def threshold_for_jump(first_jump_m: float | None) -> float:
    """The steps method's threshold [m] for a contact whose main contact first jumps at the shift
    ``first_jump_m`` [m]: :data:`STEPS_THRESHOLD`, at most :data:`JUMP_THRESHOLD_FRACTION` of that shift (None:
    the cone, or no jump). The rule both engines apply, each to its own contact search."""
    return STEPS_THRESHOLD if first_jump_m is None else min(STEPS_THRESHOLD, JUMP_THRESHOLD_FRACTION * first_jump_m)


def default_threshold(model: TruckModel) -> float:
    """The threshold [m] of the steps method (and of the ramp on profiles): :func:`threshold_for_jump` of the
    model's tables (0.11 mm on S1002 / 60E1 at 1:40)."""
    return threshold_for_jump(_first_jump_shift(model))


def _hopf_start(model: TruckModel, lo: float, hi: float, start_amplitude: float, smoothing: float = 0.0):
    """The Hopf point in ``(lo, hi)`` and a small orbit guess: ``(Vc, omega, scale, x0, T)``.

    ``x0``: the critical mode at the Hopf point, phase where ``Yd_w1 = 0``, peak ``Y_w1 = start_amplitude``;
    ``scale``: the flange clearance for coordinates, times ``omega`` for rates. The Hopf point is that of the
    flow the shooting integrates: the Jacobian at the centred state of the model rounded over ``smoothing``.
    """
    model = model.centred_linearisation(smoothing)
    cs = critical_speed(model, speed_range=(lo, hi))
    if cs.status == "unstable_at_lowest_speed" or (cs.speed_m_s is not None and cs.speed_m_s <= lo * (1 + 1e-9)):
        raise RailhuntError(f"unstable at the lowest speed searched ({lo * 3.6:g} km/h): the range does not bracket the Hopf point")
    if cs.speed_m_s is None:
        raise RailhuntError(f"no Hopf point between {lo * 3.6:g} and {hi * 3.6:g} km/h: the truck is stable there")
    Vc = cs.speed_m_s
    mode = modes(model, Vc).least_damped
    omega = abs(mode.imag)
    delta = model.flange_clearance_m  # the cone's delta; on profiles where the contact reaches the flange
    nd = model.n_dof
    scale = np.r_[np.full(nd, delta), np.full(nd, delta * omega)]
    w, v = np.linalg.eig(model.state_matrix(Vc))
    k = int(np.argmin(np.abs(w - 1j * omega)))
    vec = v[:, k]
    vec = vec / vec[_iy(model)]  # Y_w1 real and 1: then Yd_w1 = i omega is imaginary, zero real part
    x0 = start_amplitude * vec.real
    T = 2 * np.pi / omega
    return Vc, omega, scale, x0, T


def _continue_finite_difference(
    model: TruckModel,
    speed_range_m_s: tuple[float, float],
    flange_smoothing: float = 5e-4,
    dt_max: float = 2.5e-3,
    step: float = 0.15,
    max_points: int = 120,
    newton_tol: float = 1e-7,
    start_amplitude: float = 2e-4,
    on_orbit: Callable[[float, int], None] | None = None,
) -> tuple[Branch, dict[str, Any]]:
    """The continuation before the variational kernel (``method="finite-difference"``), kept as the baseline.

    Every Jacobian is a finite difference of whole trajectories (one batched :func:`flow` of 25 states, one
    more for the speed), Newton chord iterations from the Jacobian at the predictor, the fold the lowest
    orbit of the branch. Arguments as :func:`continue_periodic_orbits`.
    """
    lo, hi = speed_range_m_s
    Vc, omega, scale, x0, T = _hopf_start(model, lo, hi, start_amplitude, flange_smoothing)
    nd = model.n_dof
    delta = model.flange_clearance_m
    sh = _Shooting(model, flange_smoothing, dt_max, scale)
    u = np.r_[x0 / scale, T, Vc]
    wts = _metric(u.size, 0.05 * Vc)
    n = _steps_for(model, Vc, T, dt_max)
    # correct the start at fixed amplitude Y_w1(0) (at the Hopf point the speed is the degenerate direction)
    u, J, M, ok = _newton(sh, u, n, fix_index=_iy(model), tol=newton_tol)
    if not ok:
        raise RailhuntError("continuation failed to converge at its start (the Hopf point)")
    tangent = np.zeros(u.size)
    tangent[:nd * 2] = x0 / scale / np.linalg.norm(x0 / scale)
    orbits = [_orbit(sh, u, n, M)]
    reason = "reached the highest speed"
    ds = step
    for _ in range(max_points):
        tangent = _tangent(J, tangent)
        for _attempt in range(6):
            pred = u + ds * tangent / np.sqrt(np.sum(wts * tangent**2) + 1e-300)
            n = _steps_for(model, float(pred[-1]), float(pred[-2]), dt_max)
            new, Jn, Mn, ok, iters = _newton_arclength(sh, pred, tangent, wts, n, newton_tol)
            if ok:
                break
            ds *= 0.5
        else:
            reason = f"Newton failed to converge near {pred[-1] * 3.6:.2f} km/h"
            break
        u, J, M = new, Jn, Mn
        orbits.append(_orbit(sh, u, n, M))
        ds = min(ds * (1.4 if iters <= 3 else 0.8), 4 * step)
        V = float(u[-1])
        if on_orbit is not None:
            on_orbit(V, len(orbits))
        if V > hi:
            break
        if V < lo:
            reason = f"branch left the speed range below {lo * 3.6:g} km/h"
            break
    else:
        reason = f"stopped after {max_points} points"
    report = {"reason": reason, "points": len(orbits), "shooting_evaluations": sh.evaluations,
              "converged": reason == "reached the highest speed", "linear_critical_speed_m_s": Vc,
              "hopf_frequency_hz": omega / (2 * np.pi)}
    return Branch(orbits, flange_smoothing, delta), report


def _newton(sh: _Shooting, u, n, fix_index: int, tol: float, max_iter: int = 12):
    """Newton with the unknown ``u[fix_index]`` held (the start); returns ``(u, J, M, ok)``."""
    u = u.copy()
    held = u[fix_index]
    for _ in range(max_iter):
        r, J, M = sh.jacobian(u, n)
        A = np.vstack([J, np.eye(u.size)[fix_index]])
        du = np.linalg.solve(A, -np.r_[r, u[fix_index] - held])
        u = u + du
        if np.linalg.norm(du[:-2]) < tol * max(1.0, float(np.linalg.norm(u[:-2]))):
            r, J, M = sh.jacobian(u, n)
            return u, J, M, True
    return u, J, M, False


def _newton_arclength(sh: _Shooting, pred, tangent, wts, n, tol, max_iter: int = 8):
    """Chord-Newton on the shooting residual plus the pseudo-arclength condition."""
    u = pred.copy()
    r, J, M = sh.jacobian(u, n)
    A = np.vstack([J, tangent * wts])
    for it in range(1, max_iter + 1):
        rhs = np.r_[r, (tangent * wts) @ (u - pred)]
        du = np.linalg.solve(A, -rhs)
        u = u + du
        if not np.all(np.isfinite(u)) or u[-2] <= 0:
            return u, J, M, False, it
        if np.linalg.norm(du[:-2]) < tol * max(1.0, float(np.linalg.norm(u[:-2]))) and abs(du[-1]) < tol * u[-1]:
            r, J, M = sh.jacobian(u, n)
            return u, J, M, True, it
        r = sh.residual(u, n)
    return u, J, M, False, max_iter


def _orbit(sh: _Shooting, u, n, M) -> PeriodicOrbit:
    x0, T, V = sh.unpack(u)
    _, peak = sh.flow(x0, T, n, V)
    return PeriodicOrbit(V, T, x0, float(peak), np.linalg.eigvals(M))


# --------------------------------------------------------------------------- continuation, variational
class _StepRule:
    """RK4 steps per period for the variational continuation: the step of :func:`_dt_for` with the stability
    limit taken on a grid of speeds.

    :func:`_dt_for` at every trial speed costs two eigenvalue problems and a stability scan each (about
    4 ms, as much as the rest of an orbit). Here the limit :func:`~railhunt.simulation.safe_time_step` is
    evaluated once per node of a geometric grid ``V_ref * RATIO**k`` and the lower of the two nodes around a
    speed is used: the limit changes slowly with the speed (like ``V`` where creep damping sets it), and
    0.7 of it leaves the margin. Where ``dt_max`` is the smaller (the default on the branches here) the
    steps are those of :func:`_steps_for` exactly.
    """

    RATIO = 1.1

    def __init__(self, model: TruckModel, V_ref: float, dt_max: float):
        self.model = model
        self.V_ref = V_ref
        self.dt_max = dt_max
        self._limit: dict[int, float] = {}

    def _node(self, k: int) -> float:
        if k not in self._limit:
            self._limit[k] = safe_time_step(self.model, self.V_ref * self.RATIO**k)
        return self._limit[k]

    def dt(self, V: float) -> float:
        """RK4 step [s] at speed ``V`` [m/s]."""
        k = int(np.floor(np.log(V / self.V_ref) / np.log(self.RATIO)))
        return min(self.dt_max, 0.7 * min(self._node(k), self._node(k + 1)))

    def steps(self, V: float, T: float) -> int:
        """Steps per period ``T`` [s] at speed ``V``."""
        return int(np.ceil(T / self.dt(V)))


class _VariationalShooting:
    """The shooting problem of :class:`_Shooting` linearised exactly: the Jacobian of the residual from the
    derivative of the discrete RK4 map (:func:`railhunt.solvers.nonlinear_rk4.flow_variational`), or the
    finite differences of :class:`_Shooting` where that kernel cannot run the model."""

    def __init__(self, model: TruckModel, smoothing: float, dt_max: float, scale: np.ndarray):
        self.fd = _Shooting(model, smoothing, dt_max, scale)
        self.model = model
        self.smoothing = smoothing
        self.s = scale
        self.iyd = self.fd.iyd
        self.evaluations = 0  # shooting runs: one period of RK4 each, with or without the variational part

    def unpack(self, u):
        return self.fd.unpack(u)

    def residual(self, u, n: int) -> np.ndarray:
        x0, T, V = self.unpack(u)
        self.evaluations += 1
        xT, _ = flow(self.model, x0, T, n, V, flange_smoothing=self.smoothing)
        return np.r_[(xT - x0) / self.s, x0[self.iyd] / self.s[self.iyd]]

    def linearise(self, u, n: int):
        """``(r, J, M, peak)``: residual, its Jacobian (m + 1, m + 2), the monodromy (m, m), peak |Y_w1| [m]."""
        x0, T, V = self.unpack(u)
        self.evaluations += 1
        out = flow_variational(self.model, x0, T, n, V, flange_smoothing=self.smoothing, scale=self.s)
        if out is None:
            r, J, M = self.fd.jacobian(u, n)
            _, peak = flow(self.model, x0, T, n, V, flange_smoothing=self.smoothing)
            return r, J, M, float(peak)
        xT, S, peak = out
        return (*_shooting_jacobian(x0, xT, S, self.s, self.iyd), peak)


def _shooting_jacobian(x0, xT, S, s, iyd: int):
    """Residual ``r`` and Jacobian ``J`` in the scaled unknowns ``u = (x0 / s, T, V)`` from the sensitivities
    ``S = d xT / d(x0, T, V)`` of one period; and the monodromy ``M = d xT / d x0``."""
    m = x0.size
    M = S[:, :m]
    J = np.zeros((m + 1, m + 2))
    J[:m, :m] = (M - np.eye(m)) * (s[None, :] / s[:, None])
    J[:m, m] = S[:, m] / s
    J[:m, m + 1] = S[:, m + 1] / s
    J[m, iyd] = 1.0
    r = np.r_[(xT - x0) / s, x0[iyd] / s[iyd]]
    return r, J, M


def _converged(du, u, tol: float) -> bool:
    """Newton's test: the state update below ``tol`` (relative, at least absolute) and the speed's too."""
    return bool(np.linalg.norm(du[:-2]) < tol * max(1.0, float(np.linalg.norm(u[:-2])))
                and abs(du[-1]) < tol * abs(u[-1]))


def _newton_start(sh: _VariationalShooting, u, n, fix_index: int, tol: float):
    """The start corrected with the unknown ``u[fix_index]`` held: :func:`_chord` from the exact Jacobian
    at the guess, then the exact linearisation at the orbit: ``(u, J, M, peak, ok)``."""
    _, J, _, _ = sh.linearise(u, n)
    u, ok, _, _ = _chord(sh, u, np.eye(u.size)[fix_index], n, J, tol, strict=True, max_iter=20)
    if ok:
        _, J, M, peak = sh.linearise(u, n)
        return u, J, M, peak, True
    return u, J, None, 0.0, False


#: Where a non-trivial Floquet multiplier lies within :data:`_NEAR_ONE` of 1 (near the Hopf point and the
#: fold), an orbit is accepted only when its shooting residual (the return ``x(T) - x(0)`` over the state
#: scales) is below :data:`_RESIDUAL` too: there the trivial multiplier is off by about the orbit's error
#: over that distance (measured: an orbit converged to ``newton_tol`` alone has it 2e-4 off at 0.9 mm, the
#: critical multiplier 6e-4 from 1), and the stability of an orbit is told by the multipliers but that one.
_RESIDUAL = 1e-10
_NEAR_ONE = 0.05


def _critical_gap(multipliers) -> float:
    """Distance from 1 of the multiplier next closest to 1 after the trivial one."""
    return float(np.sort(np.abs(np.asarray(multipliers) - 1.0))[1])


def _chord(sh: _VariationalShooting, pred, row, n: int, J, tol: float, strict: bool = False,
           max_iter: int = 12):
    """Quasi-Newton on the shooting residual and one linear condition ``row . (u - pred) = 0`` (the
    pseudo-arclength condition, ``row = t w``, or a held unknown): ``(u, ok, residuals evaluated, size of
    the first update)``.

    The first step solves with ``J``; each later one with its Broyden update ("good" Broyden, on the
    inverse: Sherman-Morrison), which needs no more shooting runs than the chord on ``J`` and converges
    faster. Accepts an iterate after an update below ``tol`` (:func:`_converged`); with ``strict``, only
    once the residual evaluated at the iterate is below :data:`_RESIDUAL`, or an update is a thousand times
    below ``tol`` (the residual's rounding floor). Gives up when an update above ``tol`` is larger than the
    one before.
    """
    H = np.linalg.inv(np.vstack([J, row]))
    u = pred.copy()
    last = np.inf
    first = np.nan
    F = np.r_[sh.residual(u, n), 0.0]
    for it in range(1, max_iter + 1):
        du = -H @ F
        u = u + du
        size = float(np.linalg.norm(du))
        if it == 1:
            first = size
        if not np.all(np.isfinite(u)) or u[-2] <= 0 or (size > last and not _converged(du, u, tol)):
            return u, False, it, first
        last = size
        if not strict and _converged(du, u, tol):
            return u, True, it, first
        F_new = np.r_[sh.residual(u, n), row @ (u - pred)]
        if strict and _converged(du, u, tol) and (np.linalg.norm(F_new[:-1]) < _RESIDUAL
                                                  or _converged(du, u, 1e-3 * tol)):
            return u, True, it + 1, first
        dF = F_new - F
        Hd = H @ dF
        den = float(du @ Hd)
        if den != 0.0:
            H = H + np.outer(du - Hd, du @ H) / den
        F = F_new
    return u, False, max_iter + (1 if strict else 0), first


def _correct(sh: _VariationalShooting, pred, row, n: int, J, tol: float, ds: float, strict: bool = False):
    """:func:`_chord` on ``J`` (the previous orbit's); where that fails with a first update small against
    the step ``ds`` (the predictor was good, the Jacobian not: near the Hopf point, where the speed's
    column is small), once more on the exact Jacobian at the predictor. ``(u, ok, shooting runs)``."""
    u, ok, its, first = _chord(sh, pred, row, n, J, tol, strict)
    if ok or not first < 0.5 * ds:
        return u, ok, its
    _, Jp, _, _ = sh.linearise(pred, n)
    u, ok, more, _ = _chord(sh, pred, row, n, Jp, tol, strict)
    return u, ok, its + more + 1


def _wnorm(v, wts) -> float:
    return float(np.sqrt(np.sum(wts * v**2) + 1e-300))


def _speed_slope(t, wts) -> float:
    """dV/ds along the tangent ``t``: the speed (over its scale) per unit of scaled arclength, in [-1, 1]."""
    return float(t[-1] * np.sqrt(wts[-1])) / _wnorm(t, wts)


#: A turning point of the speed is located until its speed is known to this (relative). Near the turning
#: point ``V(s) = V* + k (s - s*)^2 / 2``, so ``V - V* = g (s - s*) / 2`` with the slope ``g = dV/ds``
#: (:func:`_speed_slope`); ``|s - s*|`` is at most the width of the bracket of the root, so
#: ``|g| width / 2`` bounds the error whatever the curvature (a flat fold, the speed changing by 1e-5 of
#: itself over the whole unstable part, needs a smaller slope than a sharp one) and the noise of the slope
#: (FASTSIM's, piecewise smooth).
_TURN_DV = 1e-8
#: Slopes below this are a speed flat to rounding (the linear law's branch below flange contact, at the
#: Hopf speed): a change of their sign is no turning point to locate.
_FLAT = 1e-6


def _turning_point(sh, n_of, a, b, wts, tol: float, max_iter: int = 6):
    """The orbit between ``a`` and ``b`` (each ``(u, J, t)``) where the speed turns, or None.

    ``dV/ds`` changes sign from ``a`` to ``b``. The orbits on the way lie on the hyperplanes
    ``(t_a w) . (u - u_a) = sigma`` (pseudo-arclength from ``a``), each predicted along the tangent of the
    nearest orbit found so far and corrected from that orbit's exact Jacobian (:func:`_correct`, strict);
    ``g(sigma) = dV/ds`` is driven to zero by regula falsi (Illinois) until :data:`_TURN_DV`, or for
    ``max_iter`` orbits (FASTSIM's slope is noisy at 1e-3 near the fold). Returns ``(u, J, M, peak, n, t)``
    of the orbit of the lowest speed found (the highest, at a turning point from rising to falling).
    """
    ua, Ja, ta = a
    ub, Jb, tb = b
    unit = ta / _wnorm(ta, wts)
    row = unit * wts
    s0, g0 = 0.0, _speed_slope(ta, wts)
    s1, g1 = float(row @ (ub - ua)), _speed_slope(tb, wts)
    lowest = g0 < 0.0  # the speed falls, then rises: a fold of lowest speed
    known = [(s0, ua, Ja, ta), (s1, ub, Jb, tb)]
    found = []
    side = 0
    V_scale = 1.0 / np.sqrt(wts[-1])
    for _ in range(max_iter):
        sig = (s0 * g1 - s1 * g0) / (g1 - g0)
        s_near, u_near, J_near, t_near = min(known, key=lambda k: abs(k[0] - sig))
        pred = u_near + (sig - s_near) * t_near / float(row @ t_near)  # on the hyperplane of sig
        n = n_of(pred)
        u, ok, _it = _correct(sh, pred, row, n, J_near, tol, abs(sig - s_near), strict=True)
        if not ok:
            break
        r, J, M, peak = sh.linearise(u, n)
        t = _tangent(J, ta)
        g = _speed_slope(t, wts)
        found.append((u, J, M, peak, n, t))
        known.append((sig, u, J, t))
        if np.sign(g) == np.sign(g0):
            s0, g0 = sig, g
            if side == -1:
                g1 *= 0.5
            side = -1
        else:
            s1, g1 = sig, g
            if side == 1:
                g0 *= 0.5
            side = 1
        if abs(g) * abs(s1 - s0) / 2.0 * V_scale < _TURN_DV * abs(u[-1]):
            break
    if not found:
        return None
    return (min if lowest else max)(found, key=lambda f: f[0][-1])


#: Largest turn of the tangent per step [rad] (the steps shrink where the branch bends), and the Newton
#: effort (shooting runs of the corrector) above which a step does not grow, and shrinks.
_MAX_TURN = 0.3
_EFFORT = 6
#: The longest arclength step, in multiples of the first (``step``).
_STEP_GROWTH = 16


#: A step whose tangent turned by more than this many times :data:`_MAX_TURN` is taken again, shorter.
_REJECT_TURN = 3.0


def _turn(t, tn, wts) -> float:
    """Angle [rad] between two tangents in the arclength metric."""
    cos = float(np.sum(wts * t * tn)) / (_wnorm(t, wts) * _wnorm(tn, wts))
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def _next_step(ds: float, effort: int, turn: float, ds_max: float) -> float:
    """The next arclength step: scaled so that the tangent turns by about :data:`_MAX_TURN` (by a factor
    between 0.25 and 2), not grown after more than :data:`_EFFORT` shooting runs of the corrector (shrunk
    after more than 1.5 times that), at most ``ds_max``."""
    factor = 2.0 if turn <= 0 else min(2.0, _MAX_TURN / turn)
    if effort > _EFFORT:
        factor = min(factor, 1.0 if effort <= 1.5 * _EFFORT else 0.7)
    return float(min(ds * max(factor, 0.25), ds_max))


def _continue_variational(
    model: TruckModel,
    speed_range_m_s: tuple[float, float],
    flange_smoothing: float,
    dt_max: float,
    step: float,
    max_points: int,
    newton_tol: float,
    start_amplitude: float,
    on_orbit: Callable[[float, int], None] | None,
) -> tuple[Branch, dict[str, Any]]:
    """:func:`continue_periodic_orbits` with exact linearisations (``method="variational"``)."""
    lo, hi = speed_range_m_s
    Vc, omega, scale, x0, T = _hopf_start(model, lo, hi, start_amplitude, flange_smoothing)
    nd = model.n_dof
    delta = model.flange_clearance_m
    sh = _VariationalShooting(model, flange_smoothing, dt_max, scale)
    u = np.r_[x0 / scale, T, Vc]
    wts = _metric(u.size, 0.05 * Vc)

    steps = _StepRule(model, Vc, dt_max)

    def n_of(v) -> int:
        return steps.steps(float(v[-1]), float(v[-2]))

    n = n_of(u)
    u, J, M, peak, ok = _newton_start(sh, u, n, fix_index=_iy(model), tol=newton_tol)
    if not ok:
        raise RailhuntError("continuation failed to converge at its start (the Hopf point)")
    start = np.zeros(u.size)
    start[:nd * 2] = x0 / scale / np.linalg.norm(x0 / scale)
    t = _tangent(J, start)
    orbits = [_orbit_of(sh, u, M, peak)]
    reason = "reached the highest speed"
    ds = step
    ds_max = _STEP_GROWTH * step
    bend = np.zeros(u.size)  # d(unit tangent)/ds from the last step: the predictor's second-order term
    while True:
        if len(orbits) >= max_points:
            reason = f"stopped after {max_points} points"
            break
        failed = False
        strict = _critical_gap(orbits[-1].multipliers) < _NEAR_ONE
        for _attempt in range(6):
            pred = u + ds * t / _wnorm(t, wts) + 0.5 * ds**2 * bend
            n = n_of(pred)
            new, ok, effort = _correct(sh, pred, t * wts, n, J, newton_tol, ds, strict)
            if ok:
                break
            ds *= 0.5
            failed = True
        else:
            reason = f"Newton failed to converge near {pred[-1] * 3.6:.2f} km/h"
            break
        _, Jn, Mn, peak = sh.linearise(new, n)
        tn = _tangent(Jn, t)
        turn = _turn(t, tn, wts)
        if turn > _REJECT_TURN * _MAX_TURN and ds > 1e-3 * step:  # bent too far within one step: retry shorter
            ds *= max(0.25, _MAX_TURN / turn)
            continue
        ga, gb = _speed_slope(t, wts), _speed_slope(tn, wts)
        if ga * gb < 0 and max(abs(ga), abs(gb)) > _FLAT:
            fold = _turning_point(sh, n_of, (u, J, t), (new, Jn, tn), wts, newton_tol)
            if fold is not None:
                orbits.append(_orbit_of(sh, fold[0], fold[2], fold[3]))
        orbits.append(_orbit_of(sh, new, Mn, peak))
        # the second-order term only where the branch bends gently (a sharp bend's estimate overshoots)
        bend = (tn / _wnorm(tn, wts) - t / _wnorm(t, wts)) / ds if turn <= _MAX_TURN else 0.0 * bend
        ds = ds if failed else _next_step(ds, effort, turn, ds_max)  # no growth right after a failed try
        u, J, t = new, Jn, tn
        V = float(u[-1])
        if on_orbit is not None:
            on_orbit(V, len(orbits))
        if V > hi:
            break
        if V < lo:
            reason = f"branch left the speed range below {lo * 3.6:g} km/h"
            break
    report = {"reason": reason, "points": len(orbits), "shooting_evaluations": sh.evaluations,
              "converged": reason == "reached the highest speed", "linear_critical_speed_m_s": Vc,
              "hopf_frequency_hz": omega / (2 * np.pi)}
    return Branch(orbits, flange_smoothing, delta), report


def _orbit_of(sh: _VariationalShooting, u, M, peak: float) -> PeriodicOrbit:
    x0, T, V = sh.unpack(u)
    return PeriodicOrbit(V, T, x0, float(peak), np.linalg.eigvals(M))


def _fold_of(branch: Branch, report: dict[str, Any]) -> float | None:
    """The branch's nonlinear critical speed [m/s]: its lowest orbit, unless the continuation failed while the
    speed was still falling (its lowest orbit is then its last, and no fold was reached): None."""
    speeds = [o.speed_m_s for o in branch.orbits]
    if not report["converged"] and len(speeds) > 1 and int(np.argmin(speeds)) == len(speeds) - 1:
        return None
    return min(speeds)


def hopf_type(branch: Branch, Vc: float, rel: float = 1e-6, amplitude_m: float | None = None) -> str:
    """``subcritical`` if the small orbits near the Hopf point exist below the linear critical speed.

    Small means a peak |Y_w1| below ``amplitude_m`` (default half the flange
    clearance), where only the creep law bends the branch; ``rel`` is the
    relative speed difference that counts.
    """
    limit = amplitude_m if amplitude_m is not None else 0.5 * branch.clearance_m
    small = [o for o in branch.orbits if o.amplitude_m <= limit] or branch.orbits[:2]
    return "subcritical" if min(o.speed_m_s for o in small) < Vc * (1 - rel) else "supercritical"


# --------------------------------------------------------------------------- steps and ramp
def _hunting_amplitude(model: TruckModel, V: float, x, T_run: float, dt: float, window: float):
    """Run ``T_run`` [s] at speed V: peaks of |Y_w1| in the last two windows of ``window`` s, and the end state.

    Returns ``(peak_last, ratio, x_end)`` with ``ratio = peak_last / peak_before``: about 1 on a periodic
    orbit, below 1 while the motion decays (slowly, near the critical speed).
    """
    n_w = int(np.ceil(window / dt))
    n = max(int(np.ceil(T_run / dt)) - 2 * n_w, 0)
    if n:
        x, _ = flow(model, x, n * dt, n, V)
    x, before = flow(model, x, n_w * dt, n_w, V)
    x, last = flow(model, x, n_w * dt, n_w, V)
    if not np.all(np.isfinite(x)):
        raise RailhuntError("the simulation diverged; lower dt")
    return float(last), float(last) / max(float(before), 1e-300), x


def _disturbance(model: TruckModel, given: float | None) -> float:
    """The start's lateral disturbance of ``Y_w1`` [m]: as given, else 8 mm on the cone (beyond its clearance) and
    the flange clearance on profiles (whose tables end a little beyond it)."""
    if given is not None:
        return float(given)
    return 8e-3 if model.linear_wheel_rail else model.flange_clearance_m


def _is_hunting(peak: float, ratio: float, threshold: float, sustain: float) -> bool:
    return peak >= threshold and ratio >= sustain


#: A step still above the threshold whose peak is not yet sustained is run on, up to this many more runs, before
#: it counts as quiet: a cycle that relaxes onto a smaller one (on profiles the cycle's amplitude falls with the
#: speed, and the new one takes longer than a window to settle) is not a decaying transient.
_EXTEND_RUNS = 4


def run_until_settled(run: Callable[[], tuple], threshold: float, sustain: float, first: tuple | None = None) -> tuple:
    """``run()`` (one run from where the last ended: ``(peak, ratio, ...)``), run again while the motion stays
    above ``threshold`` and is not yet sustained (:data:`_EXTEND_RUNS` more runs at most); its last result.
    ``first``: the result of a first run made otherwise (the top speed's longer run), then only the runs on.
    The steps method's rule for a step, in both engines."""
    out = run() if first is None else first
    for _ in range(_EXTEND_RUNS):
        if not (out[0] >= threshold and out[1] < sustain):
            break
        out = run()
    return out


def _settled_step(model: TruckModel, V: float, x, run_s: float, dt: float, window_s: float, threshold: float,
                  sustain: float, first: tuple | None = None):
    """:func:`_hunting_amplitude` at V under :func:`run_until_settled`: ``(peak, ratio, x_end)``. With ``first``
    (a result ``(peak, ratio, x_end)`` of a run made otherwise) the runs go on from its end state, not from ``x``."""
    state = [x if first is None else first[2]]

    def run():
        amp, ratio, state[0] = _hunting_amplitude(model, V, state[0], run_s, dt, window_s)
        return amp, ratio, state[0]

    return run_until_settled(run, threshold, sustain, first)


def steps_method(
    model: TruckModel,
    speed_range_m_s: tuple[float, float],
    step_m_s: float = 0.5,
    run_s: float = 12.0,
    window_s: float = 4.0,
    threshold_m: float | None = None,
    disturbance_m: float | None = None,
    dt_max: float = 2.5e-3,
    refine: int = 3,
    sustain: float = 0.998,
) -> MethodResult:
    """Lower the speed in steps from a hunting state; the lowest speed where hunting survives.

    A step is "hunting" when the peak |Y_w1| over its last ``window_s``
    is above ``threshold_m`` and at least ``sustain`` times the peak of
    the window before: a limit cycle, not a slowly decaying transient (the
    truck is lightly damped below its critical speed, so a transient can
    stay large for a minute). A step above the threshold whose peak is not
    yet sustained runs on for up to :data:`_EXTEND_RUNS` more runs of
    ``run_s`` (:func:`_settled_step`) before it counts as quiet; the top speed's first run is ``2 run_s`` long,
    under the same rule. Between the last hunting and the first quiet
    step the speed is bisected ``refine`` times, each trial starting from
    the last hunting state. ``threshold_m`` [m]: None, :func:`default_threshold`.
    """
    t0 = time.perf_counter()
    lo, hi = speed_range_m_s
    threshold_m = default_threshold(model) if threshold_m is None else float(threshold_m)
    disturbance_m = _disturbance(model, disturbance_m)
    x = model.disturbed_state(disturbance_m)
    V = hi
    dt_hi = _dt_for(model, V, dt_max)
    # the top speed: a run twice as long from the disturbance, then the rule of every step (a cycle whose window
    # peaks still wander by more than the sustain ratio runs on)
    amp, ratio, x = _settled_step(model, V, x, run_s, dt_hi, window_s, threshold_m, sustain,
                                  first=_hunting_amplitude(model, V, x, 2 * run_s, dt_hi, window_s))
    if not _is_hunting(amp, ratio, threshold_m, sustain):
        return MethodResult("steps", None, _steps_settings(step_m_s, run_s, window_s, threshold_m, disturbance_m),
                            time.perf_counter() - t0, {"failure": f"no hunting at the highest speed {hi * 3.6:g} km/h"})
    speeds, amps = [V], [amp]
    last_hunting = (V, x)
    quiet_at = None
    while V - step_m_s >= lo:
        V = V - step_m_s
        amp, ratio, x_new = _settled_step(model, V, last_hunting[1], run_s, _dt_for(model, V, dt_max), window_s,
                                             threshold_m, sustain)
        speeds.append(V)
        amps.append(amp)
        if not _is_hunting(amp, ratio, threshold_m, sustain):
            quiet_at = V
            break
        last_hunting = (V, x_new)
    if quiet_at is None:
        return MethodResult("steps", None, _steps_settings(step_m_s, run_s, window_s, threshold_m, disturbance_m),
                            time.perf_counter() - t0,
                            {"failure": f"still hunting at the lowest speed {lo * 3.6:g} km/h",
                             "speed_km_h": [s * 3.6 for s in speeds], "amplitude_m": amps})
    a, b = quiet_at, last_hunting[0]
    xb = last_hunting[1]
    for _ in range(refine):
        mid = 0.5 * (a + b)
        amp, ratio, x_new = _settled_step(model, mid, xb, run_s, _dt_for(model, mid, dt_max), window_s,
                                             threshold_m, sustain)
        if not _is_hunting(amp, ratio, threshold_m, sustain):
            a = mid
        else:
            b, xb = mid, x_new
    return MethodResult("steps", b, _steps_settings(step_m_s, run_s, window_s, threshold_m, disturbance_m),
                        time.perf_counter() - t0, {"speed_km_h": [s * 3.6 for s in speeds], "amplitude_m": amps,
                                                   "resolution_km_h": (b - a) * 3.6})


def steps_collapsed(amplitudes_m, threshold_m: float) -> bool:
    """Whether the steps method's last two steps (peak |Y_w1| [m] of each) show a cycle that collapses: the last
    hunting one at least twice the threshold, the next at most half of it. Then the method stopped at the branch's
    fold, not where a shrinking cycle passed the threshold."""
    a = list(amplitudes_m)
    return len(a) >= 2 and a[-2] >= 2.0 * threshold_m and a[-1] <= 0.5 * threshold_m


def _steps_settings(step, run, window, threshold, disturbance, sustain=0.998):
    return {"step_km_h": step * 3.6, "run_s": run, "window_s": window, "threshold_m": threshold,
            "sustain_ratio": sustain, "disturbance": {"Y_w1_m": disturbance}}


def ramp_method(
    model: TruckModel,
    speed_range_m_s: tuple[float, float],
    rates_km_h_per_s: tuple[float, ...] = (1.0, 0.5, 0.25),
    settle_s: float = 10.0,
    threshold_m: float | None = None,
    disturbance_m: float | None = None,
    dt_max: float = 2.5e-3,
) -> MethodResult:
    """Speed falling linearly after a large disturbance: where the hunting dies out, per ramp rate.

    The hunting has died out when the peak |Y_w1| over the last 1.5 s (longer
    than a hunting period) stays below ``threshold_m``, by default half the
    flange clearance on the cone (the wheelset has left flange contact and its
    motion spirals in) and the steps method's :func:`default_threshold` on
    profiles (there the cycle shrinks through the flange clearance without a
    fold, down to the one where it no longer crosses the contact's jump).
    With two or more rates the result is extrapolated linearly to rate zero,
    and the bias of each rate (its speed minus the extrapolation) is reported.
    """
    if threshold_m is None:
        first = _first_jump_shift(model)
        threshold_m = 0.5 * model.flange_clearance_m if first is None else threshold_for_jump(first)
    t0 = time.perf_counter()
    lo, hi = speed_range_m_s
    disturbance_m = _disturbance(model, disturbance_m)
    dt = _dt_for(model, lo, dt_max)  # the lowest speed needs the smallest step
    runs: list[dict[str, Any]] = []
    for rate in rates_km_h_per_s:
        r = rate / 3.6
        x = model.disturbed_state(disturbance_m)
        amp, _ratio, x = _hunting_amplitude(model, hi, x, settle_s, _dt_for(model, hi, dt_max), 2.0)
        if amp < threshold_m:
            runs.append({"rate_km_h_per_s": rate, "critical_speed_km_h": None,
                         "failure": f"no hunting at the highest speed {hi * 3.6:g} km/h"})
            continue
        chunk = 0.1  # [s] the resolution in time; in speed rate * chunk
        n_chunk = max(int(round(chunk / dt)), 1)
        per_window = int(np.ceil(1.5 / chunk))  # a window longer than one hunting period
        peaks: list[float] = []
        died = None
        t = 0.0
        while hi - r * t > lo:
            x, pk = flow(model, x, chunk, n_chunk, hi - r * t, rate=r, v_min=lo)
            peaks.append(float(pk))
            t += chunk
            if len(peaks) > per_window and max(peaks[-per_window:]) < threshold_m:
                died = hi - r * (t - per_window * chunk)  # the speed of the last large swing
                break
        runs.append({"rate_km_h_per_s": rate, "critical_speed_km_h": None if died is None else died * 3.6,
                     **({} if died is not None else {"failure": f"still hunting at {lo * 3.6:g} km/h"})})
    found: list[tuple[float, float]] = [(float(r["rate_km_h_per_s"]), float(r["critical_speed_km_h"]))
                                        for r in runs if r["critical_speed_km_h"] is not None]
    detail: dict[str, Any] = {"runs": runs, "rate_km_h_per_s": list(rates_km_h_per_s),
                              "disturbance": {"Y_w1_m": disturbance_m}}
    if len(found) >= 2:
        rates, vs = np.array(found).T
        slope, icpt = np.polyfit(rates, vs, 1)
        detail["extrapolated_to_zero_rate_km_h"] = float(icpt)
        detail["bias_km_h"] = {f"{r:g}": float(v - icpt) for r, v in zip(rates, vs)}
        best = float(icpt) / 3.6
    elif found:
        best = found[-1][1] / 3.6
    else:
        best = None
    return MethodResult("ramp", best, {"rates_km_h_per_s": list(rates_km_h_per_s), "settle_s": settle_s,
                                       "threshold_m": threshold_m, "disturbance": {"Y_w1_m": disturbance_m}},
                        time.perf_counter() - t0, detail)


# --------------------------------------------------------------------------- all together
def _progress_bar(total: int, show: bool):
    """A tqdm bar on stderr (``disable=None``: none when stderr is not a terminal), or a silent stand-in."""
    from tqdm import tqdm

    return tqdm(total=total, unit="method", leave=False, disable=None if show else True)


def bifurcation(
    model: TruckModel,
    speed_range_m_s: tuple[float, float] | None = None,
    methods: tuple[str, ...] = ("continuation",),
    flange_smoothing: float | None = None,
    measure_smoothing: bool = False,
    progress: bool = False,
) -> Bifurcation:
    """The bifurcation diagram of ``model`` (with its creep law) by the chosen methods.

    Parameters
    ----------
    model : TruckModel
    speed_range_m_s : (float, float), optional
        Default: 0.4 to 1.5 times the linear critical speed.
    methods : tuple of str
        Any of :data:`METHODS`.
    flange_smoothing : float
        Rounding width of the flange dead band for continuation [m]; None: :func:`default_smoothing`.
    measure_smoothing : bool
        Continue once more at half the width and report the change of the fold.
    progress : bool
        Show a progress bar (tqdm, on stderr; none when stderr is not a terminal): one step per method, the
        continuation's current speed and orbit count beside it. The numbers do not depend on it.
    """
    for m in methods:
        if m not in METHODS:
            raise RailhuntError(f"method {m!r}: allowed {', '.join(METHODS)}, all")
    flange_smoothing = default_smoothing(model) if flange_smoothing is None else float(flange_smoothing)
    model = model.centred_linearisation()  # the Hopf point: the Jacobian at the centred state (profiles: A = 0)
    cs = critical_speed(model)
    if cs.speed_m_s is None:
        raise RailhuntError("the truck is stable at every speed searched: no Hopf point")
    Vc = cs.speed_m_s
    rng = (0.4 * Vc, 1.5 * Vc) if speed_range_m_s is None else tuple(float(v) for v in speed_range_m_s)
    lo, hi = rng
    if lo >= Vc:
        raise RailhuntError(
            f"unstable at the lowest speed searched ({lo * 3.6:g} km/h): the speed range {lo * 3.6:g}-{hi * 3.6:g} "
            f"km/h does not bracket the Hopf point (linear critical speed {Vc * 3.6:.2f} km/h)")
    if not (0 < lo < Vc < hi):
        raise RailhuntError(
            f"speed range {lo * 3.6:g}-{hi * 3.6:g} km/h does not bracket the Hopf point "
            f"(linear critical speed {Vc * 3.6:.2f} km/h)")
    results: dict[str, MethodResult] = {}
    branches: list[Branch] = []
    kind = "supercritical"
    bar = _progress_bar(len(methods), progress)

    def on_orbit(V: float, count: int) -> None:
        bar.set_postfix_str(f"{count} orbits, V = {V * 3.6:.1f} km/h", refresh=True)

    if "continuation" in methods:
        t0 = time.perf_counter()
        bar.set_description("continuation")
        branch, report = continue_periodic_orbits(model, (lo, hi), flange_smoothing=flange_smoothing,
                                                  on_orbit=on_orbit)
        branches.append(branch)
        kind = hopf_type(branch, Vc)
        detail = {k: v for k, v in report.items() if k not in ("linear_critical_speed_m_s", "hopf_frequency_hz")}
        fold = _fold_of(branch, report)
        if measure_smoothing and fold is not None:
            half, half_report = continue_periodic_orbits(model, (lo, hi), flange_smoothing=0.5 * flange_smoothing)
            half_fold = _fold_of(half, half_report)
            if half_fold is not None:
                detail["fold_km_h_at_half_smoothing"] = half_fold * 3.6
                detail["smoothing_effect_km_h"] = (fold - half_fold) * 3.6
        if not report["converged"]:
            detail["failure"] = report["reason"]
        results["continuation"] = MethodResult(
            "continuation", fold, {"flange_smoothing_m": flange_smoothing, "method": "shooting + pseudo-arclength"},
            time.perf_counter() - t0, detail)
        bar.update(1)
    if "steps" in methods:
        bar.set_description("steps")
        results["steps"] = steps_method(model, (lo, hi))
        bar.update(1)
    if "ramp" in methods:
        bar.set_description("ramp")
        results["ramp"] = ramp_method(model, (lo, hi))
        bar.update(1)
    bar.close()
    return Bifurcation(model.law.name, Vc, float(cs.frequency_hz or 0.0), kind, branches, results, (lo, hi))
