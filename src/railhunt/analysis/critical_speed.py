"""Critical hunting speed: where the least-damped mode crosses into instability.

``g(V) = max Re eig A(V)`` is continuous in V. The search

1. splits ``A(V)`` into the blocks that do not couple
   (:func:`railhunt.model.batch.decoupled_blocks`, found from ``A`` at two
   speeds, not named by hand; for the truck an 18-state lateral block and a
   6-state vertical block). A block whose matrix does not depend on V is
   solved once; only the speed-dependent blocks enter the search;
2. brackets the first sign change of ``g`` on a coarse geometric grid of
   speeds (the only place a narrow instability window could hide: its
   density is a parameter, and tests compare the result with a fine scan);
3. refines the root on the Hopf condition ``Re lambda_c(V) = 0`` of the
   critical eigenvalue. For one design (:func:`critical_speed`) by Newton's
   method on the Hopf system ``(A(V) - i omega I) v = 0`` (a linear solve
   per step instead of an eigenvalue problem; the eigenvalues at the answer
   then confirm that the eigenvalue found is the rightmost), for stacks of
   designs (:func:`onset`) and wherever that check fails by a secant
   iteration kept inside the bracket (false position where the secant
   leaves it), vectorised over designs.

For sweeps and maps a design can start from a neighbour's answer
(``guess``): the bracket is then sought around that speed, which skips the
grid below it (so a window of instability below the neighbour's critical
speed that the neighbour did not have would be missed; tests compare maps
with the cold search point by point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import RailhuntError
from ..model import TruckModel
from ..model.batch import StackedParts, decoupled_blocks, stacked_parts
from ..parameters import ParameterSet
from .modes import Mode, _mode, least_damped_mode, modes
from .system import STATUSES, System, as_system

__all__ = [
    "CriticalSpeed",
    "critical_speed",
    "critical_speeds",
    "max_real_part",
    "DEFAULT_SPEED_RANGE",
    "StabilitySearch",
    "OnsetResult",
    "onset",
    "onset_path",
    "MAX_HUNTING_WAVELENGTH_M",
    "classify_onset",
    "STATUSES",
]

#: Speed range searched by default [m/s]: 1 m/s to 200 m/s (720 km/h).
DEFAULT_SPEED_RANGE = (1.0, 200.0)
_GRID_POINTS = 24
#: The Newton refinement's answer stands if the rightmost eigenvalue there has a real part below this
#: fraction of its modulus (else the secant on the largest real part is run instead).
_HOPF_CHECK = 1e-6


#: Levels of the probe between grid points (:func:`_window_probe`): each halves the (geometric) spacing around
#: a local maximum, so a window down to ``ratio ** (1 / 2 ** levels)`` wide is found (3 % on the default grid).
_PROBE_LEVELS = 4


def _window_probe(g: Callable[[np.ndarray], np.ndarray], speeds, values):
    """An unstable window narrower than the grid, between its points: ``(a, g(a), b, g(b))`` or None.

    The grid brackets the first speed where the largest real part ``g``
    [1/s] is >= 0; a mode that is unstable over a window shorter than the
    grid's ratio (the car body's yaw on a low conicity, for example) can lie
    between two stable grid points. Where the grid's values have an interior
    local maximum (``values[i]`` above both neighbours), the two cells
    around it are halved (geometric midpoints) and the probe moves to the
    highest of the three middle points, :data:`_PROBE_LEVELS` times; the
    first speed found unstable closes a bracket with the stable point below
    it. ``g`` takes an array of speeds (the two midpoints of a level in one
    call); a monotone ``g`` (the usual truck) costs nothing. ``speeds`` and ``values``: the grid's stable
    points in increasing speed. The caller refines the bracket.
    """
    for i in range(1, len(values) - 1):
        if not (values[i] > values[i - 1] and values[i] >= values[i + 1]):
            continue
        (a, ga), (m, gm), (b, gb) = ((float(speeds[k]), float(values[k])) for k in (i - 1, i, i + 1))
        for _ in range(_PROBE_LEVELS):
            left, right = math.sqrt(a * m), math.sqrt(m * b)
            gl, gr = (float(v) for v in g(np.array([left, right])))
            if gl >= 0.0:
                return a, ga, left, gl
            if gr >= 0.0:
                return m, gm, right, gr
            pts = [(a, ga), (left, gl), (m, gm), (right, gr), (b, gb)]
            k = 1 + int(np.argmax([gl, gm, gr]))
            (a, ga), (m, gm), (b, gb) = pts[k - 1], pts[k], pts[k + 1]
    return None
#: Longest travel per cycle [m] that counts as hunting. Hunting is the kinematic
#: oscillation of wheelsets on coned treads; its wavelength is Klingel's
#: ``2 pi sqrt(r_0 a / lambda)`` for a free wheelset (15 m for the default truck,
#: 336 m for the default geometry at conicity 1e-4) and longer for a truck.
#: A mode that crosses zero with a longer wavelength (or with no frequency at all)
#: is a near-neutral lateral drift of a truck with (almost) no tread restoring
#: force, e.g. conicity 1e-9 (0.005 Hz, 35 km per cycle at 686 km/h): not hunting.
MAX_HUNTING_WAVELENGTH_M = 1000.0


def classify_onset(speed_m_s: float, frequency_hz: float, max_wavelength_m: float = MAX_HUNTING_WAVELENGTH_M) -> str:
    """``"hunting"`` or ``"drift"`` for the mode that loses stability at ``speed_m_s``.

    Parameters
    ----------
    speed_m_s : float
        Onset speed [m/s].
    frequency_hz : float
        Frequency of the mode at onset [Hz].
    max_wavelength_m : float
        Longest hunting wavelength [m], see :data:`MAX_HUNTING_WAVELENGTH_M`.
    """
    if frequency_hz <= 0.0 or speed_m_s / frequency_hz > max_wavelength_m:
        return "drift"
    return "hunting"


def max_real_part(model: TruckModel, V: float) -> float:
    """Largest real part of the eigenvalues of ``A(V)`` [1/s]."""
    return float(np.linalg.eigvals(model.state_matrix(V)).real.max())


@dataclass(frozen=True)
class CriticalSpeed:
    """Result of a critical-speed search.

    Attributes
    ----------
    speed_m_s : float or None
        Critical speed [m/s]; None if the truck is stable over the whole range.
    frequency_hz : float or None
        Frequency of the mode that goes unstable, at onset [Hz].
    mode : Mode or None
        That mode (shape and energy shares) at onset.
    speed_range : tuple
        Range searched [m/s].
    evaluations : int
        Number of eigenvalue problems solved (a Newton step on the Hopf
        condition counts as one).
    status : {"hunting", "stable", "unstable_at_lowest_speed", "drift"}
        ``"hunting"``: ``speed_m_s`` is the critical speed. ``"stable"``: no
        mode loses stability in the range. ``"unstable_at_lowest_speed"``: a
        mode is already unstable at the lowest speed searched, so the range
        holds no critical speed (``speed_m_s`` is None). ``"drift"``: the only
        mode that crosses is a near-neutral drift (see
        :data:`MAX_HUNTING_WAVELENGTH_M`), not hunting (``speed_m_s`` is None).
    onset_speed_m_s : float or None
        Where the least-damped mode crosses zero (or the lowest speed for
        ``"unstable_at_lowest_speed"``) [m/s], whatever the status.
    """

    speed_m_s: float | None
    frequency_hz: float | None
    mode: Mode | None = field(repr=False)
    speed_range: tuple[float, float]
    evaluations: int
    status: str = "hunting"
    onset_speed_m_s: float | None = None

    @property
    def speed_km_h(self) -> float | None:
        return None if self.speed_m_s is None else self.speed_m_s * 3.6

    @property
    def wavelength_m(self) -> float | None:
        """Hunting wavelength at onset, ``V / f`` [m]."""
        if self.speed_m_s is None or not self.frequency_hz:
            return None
        return self.speed_m_s / self.frequency_hz

    @property
    def message(self) -> str:
        """What :attr:`status` means (:data:`railhunt.analysis.system.STATUSES`)."""
        return STATUSES[self.status]

    def to_dict(self) -> dict[str, Any]:
        return {
            "critical_speed_m_s": self.speed_m_s,
            "critical_speed_km_h": self.speed_km_h,
            "frequency_hz": self.frequency_hz,
            "wavelength_m": self.wavelength_m,
            "dominant_dofs": None if self.mode is None else self.mode.dominant_dofs,
            "mode_shape": None if self.mode is None else self.mode.shape_table(),
            "speed_range_m_s": list(self.speed_range),
            "evaluations": self.evaluations,
            "status": self.status,
            "message": self.message,
            "onset_speed_m_s": self.onset_speed_m_s,
        }

    def summary(self) -> str:
        lo, hi = self.speed_range
        if self.status == "unstable_at_lowest_speed":
            return f"unstable at the lowest speed searched ({lo * 3.6:.4g} km/h): no critical speed in the range"
        if self.status == "drift" and self.onset_speed_m_s is not None and self.mode is not None:
            return (
                f"no hunting between {lo * 3.6:g} and {hi * 3.6:g} km/h: only a near-neutral drift mode "
                f"({self.mode.frequency_hz:.3g} Hz, {self.onset_speed_m_s / max(self.mode.frequency_hz, 1e-300):.3g} m "
                f"per cycle) loses stability, at {self.onset_speed_m_s * 3.6:.4g} km/h"
            )
        if self.speed_m_s is None or self.mode is None:
            return f"no hunting instability between {lo:g} and {hi:g} m/s ({lo * 3.6:g}-{hi * 3.6:g} km/h)"
        return (
            f"critical speed {self.speed_m_s:.3f} m/s = {self.speed_km_h:.2f} km/h, "
            f"hunting frequency {self.frequency_hz:.3f} Hz (wavelength {self.wavelength_m:.2f} m), "
            f"mode dominated by {', '.join(self.mode.dominant_dofs)}"
        )


def _check_range(speed_range: Sequence[float]) -> tuple[float, float]:
    lo, hi = (float(v) for v in speed_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise RailhuntError(f"speed range {speed_range!r} m/s: need 0 < low < high")
    return lo, hi


def dissipative_for_every_speed(parts: StackedParts, mass: np.ndarray, states: np.ndarray, rtol: float = 1e-9) -> bool:
    """True if a block ``A(V) = A_0 + A_inv / V + A_lin V`` is a mechanical system whose speed enters only as
    damping: then it is asymptotically stable at every speed V > 0 if it is at one.

    The block must read ``M q'' + (C_0 + C_inv / V + C_lin V) q' + K q = 0``
    with ``M`` and ``K`` symmetric positive definite and every ``C``
    symmetric positive semi-definite (``M`` the block of the mass matrix,
    coupled to no coordinate outside the block). Proof (Lyapunov's direct
    method): the energy ``q'^T M q' / 2 + q^T K q / 2`` is positive definite
    and decays at the rate ``q'^T C(V) q'`` >= 0, so no eigenvalue has a
    positive real part; one on the imaginary axis, ``i omega``, needs
    ``K v = omega^2 M v`` and ``C(V) v = 0``, that is ``C_0 v = C_inv v =
    C_lin v = 0`` (a sum of semi-definite matrices), whatever V. So the
    undamped modes, if any, are the same at every speed: stable at one speed
    means stable at all. Speed-dependent stiffness (creep and gravitational
    terms of the lateral block, which make it circulatory) fails the test.

    Parameters
    ----------
    parts : StackedParts
        The block's parts, one design.
    mass : ndarray, (n_dof, n_dof)
        The vehicle's mass matrix.
    states : ndarray of int
        The block's states (coordinates, then their rates).
    rtol : float
        Relative tolerance of the symmetry and definiteness checks.
    """
    n_dof = mass.shape[0]
    d = states[: states.size // 2]
    if not (np.array_equal(states[states.size // 2:], d + n_dof) and len(parts) == 1):
        return False
    outside = np.setdiff1d(np.arange(n_dof), d)
    if np.any(mass[np.ix_(d, outside)] != 0):
        return False
    Mb = mass[np.ix_(d, d)]
    m = d.size
    A0, Ai, Al = parts.A0[0], parts.A_inv[0], parts.A_lin[0]
    if not (np.array_equal(A0[:m, :m], np.zeros((m, m))) and np.array_equal(A0[:m, m:], np.eye(m))
            and not Ai[:m].any() and not Al[:m].any() and not Ai[m:, :m].any() and not Al[m:, :m].any()):
        return False

    def sym(X):
        return np.abs(X - X.T).max() <= rtol * max(np.abs(X).max(), 1e-300)

    def psd(X, strict=False):
        """Positive (semi-)definite: a Cholesky factor of ``X`` (of ``X + rtol |X| I`` for semi-definite)."""
        shift = 0.0 if strict else rtol * max(np.abs(X).max(), 1e-300)
        try:
            np.linalg.cholesky(0.5 * (X + X.T) + shift * np.eye(X.shape[0]))
        except np.linalg.LinAlgError:
            return False
        return True

    K = -Mb @ A0[m:, :m]
    if not sym(K):  # the cheap test first: circulatory (creep) stiffness fails here
        return False
    dampers = [-Mb @ X[m:, m:] for X in (A0, Ai, Al)]
    return all(sym(C) for C in dampers) and psd(Mb, strict=True) and psd(K, strict=True) and all(
        psd(C) for C in dampers)


class StabilitySearch:
    """Largest real part of the eigenvalues of ``A(V)`` for a stack of designs, block by block.

    Parameters
    ----------
    parts : StackedParts
        ``A(V)`` of ``n`` designs (:func:`railhunt.model.batch.stacked_parts`).

    mass : ndarray, (n_dof, n_dof), optional
        The mass matrix of a single design: a speed-dependent block that
        :func:`dissipative_for_every_speed` proves stable at every speed once
        it is stable at one is then solved once, like a constant block (for
        the truck and the car: the vertical block, whose speed dependence is
        the creep damping on bounce).

    Attributes
    ----------
    blocks : list of Block
        The decoupled blocks of the stack.
    certified : list of Block
        The speed-dependent blocks proven stable at every speed.
    const_real : ndarray, (n,)
        Largest real part over the speed-independent and certified blocks [1/s]
        (``-inf`` if none; for a certified block its value at 1 m/s: only its
        sign holds at every speed).
    evaluations : ndarray of int, (n,)
        Eigenvalue problems of the speed-dependent blocks solved so far, per design.
    """

    def __init__(self, parts: StackedParts, mass: np.ndarray | None = None):
        self.n = len(parts)
        V_a, V_b = 1.0, 2.0  # any two distinct speeds reveal the pattern and the V dependence
        self.blocks = decoupled_blocks(parts.state_matrices(V_a), parts.state_matrices(V_b))
        self._var = []
        self.varying: list = []  # the blocks of _var
        self.certified: list = []  # speed-dependent blocks proven stable at every speed (one design with its mass)
        const = np.full(self.n, -np.inf)
        self._const_eig = np.full(self.n, np.nan + 0j)
        for b in self.blocks:
            ix = np.ix_(b.states, b.states)
            sub = StackedParts(parts.A0[:, ix[0], ix[1]], parts.A_inv[:, ix[0], ix[1]], parts.A_lin[:, ix[0], ix[1]])
            w = None
            if b.speed_dependent:
                if mass is None or self.n != 1 or not dissipative_for_every_speed(sub, mass, b.states):
                    self._var.append(sub)
                    self.varying.append(b)
                    continue
                w = np.linalg.eigvals(sub.state_matrices(V_a))
                if not np.all(w.real < 0):  # stable at every speed or at none: here not stable
                    self._var.append(sub)
                    self.varying.append(b)
                    continue
                self.certified.append(b)
            if w is None:
                w = np.linalg.eigvals(sub.state_matrices(V_a))
            k = np.argmax(w.real, axis=1)
            wk = w[np.arange(self.n), k]
            better = wk.real > const
            self._const_eig[better] = wk[better]
            const = np.maximum(const, wk.real)
        self.const_real = const
        self.evaluations = np.zeros(self.n, int)

    def critical_eigenvalue(self, idx: np.ndarray, V: np.ndarray, include_constant: bool = False) -> np.ndarray:
        """Eigenvalue of largest real part of the speed-dependent blocks (complex, (m,)).

        ``idx`` selects designs, ``V`` [m/s] gives one speed per selected design
        (designs may repeat, to evaluate several speeds in one call).
        """
        idx = np.asarray(idx, int)
        V = np.asarray(V, float)
        best = np.full(idx.size, -np.inf + 0j)
        for sub in self._var:
            A = sub.A0[idx] + sub.A_inv[idx] / V[:, None, None] + sub.A_lin[idx] * V[:, None, None]
            w = np.linalg.eigvals(A)
            wk = w[np.arange(idx.size), np.argmax(w.real, axis=1)]
            best = np.where(wk.real > best.real, wk, best)
        self.evaluations += np.bincount(idx, minlength=self.n)
        if include_constant:
            c = self._const_eig[idx]
            best = np.where(self.const_real[idx] > best.real, c, best)
        return best

    def g(self, idx, V) -> np.ndarray:
        """Largest real part of the speed-dependent blocks [1/s] at speeds ``V`` of designs ``idx``."""
        return self.critical_eigenvalue(idx, V).real


@dataclass(frozen=True)
class OnsetResult:
    """Critical speeds of a stack of designs.

    Attributes
    ----------
    speed_m_s : ndarray, (n,)
        Critical speed [m/s]; NaN where stable over the range; the lowest
        speed of the range where unstable there already.
    eigenvalue : ndarray of complex, (n,)
        Critical eigenvalue at that speed [1/s] (NaN where stable).
    evaluations : ndarray of int, (n,)
        Eigenvalue problems solved per design.
    """

    speed_m_s: np.ndarray
    eigenvalue: np.ndarray
    evaluations: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        return np.abs(self.eigenvalue.imag) / (2 * np.pi)


def _cold_brackets(search: StabilitySearch, idx: np.ndarray, grid: np.ndarray):
    """First grid cell with a sign change of ``g`` for designs ``idx``: returns (k, g_grid) with k = -1 if none."""
    m = idx.size
    g_grid = np.full((grid.size, m), np.nan)
    first = np.full(m, -1)
    todo = np.ones(m, bool)
    # several grid speeds per eigenvalue call when there are few designs (less Python overhead)
    per_call = max(1, min(4, 16 // max(m, 1)))
    k = 0
    while k < grid.size and todo.any():
        ks = np.arange(k, min(k + per_call, grid.size))
        j = np.flatnonzero(todo)
        jj = np.repeat(j, ks.size)
        vv = np.tile(grid[ks], j.size)
        g_grid[np.tile(ks, j.size), jj] = search.g(idx[jj], vv)
        for kk in ks:
            hit = todo & (g_grid[kk] >= 0.0)
            first[hit] = kk
            todo &= ~hit
        k += per_call
    return first, g_grid


def _probe_windows(search: StabilitySearch, idx, first, g_grid, grid, a, b, ga, gb) -> None:
    """:func:`_window_probe` for each design of ``idx`` whose grid values below its first unstable point
    have an interior local maximum; a window found replaces that design's bracket (in place)."""
    for col, design in enumerate(idx):
        if first[col] == 0:
            continue
        stop = int(first[col]) if first[col] > 0 else grid.size
        vals = g_grid[:stop, col]
        if vals.size < 3 or not np.any((vals[1:-1] > vals[:-2]) & (vals[1:-1] >= vals[2:])):
            continue
        one = np.array([design])
        window = _window_probe(lambda V: search.g(np.repeat(one, V.size), V), grid[:stop], list(vals))
        if window is not None:
            a[design], ga[design], b[design], gb[design] = window


def _refine(search: StabilitySearch, idx, a, b, ga, gb, xtol: float, max_iter: int):
    """Safeguarded secant on the Hopf condition ``g(V) = Re lambda_c(V) = 0`` in ``[a, b]`` per design.

    The next speed is the secant through the last two iterates (starting
    from the bracket's ends); where it leaves the bracket, the false-position
    point of the bracket is taken instead, so the root stays enclosed. The
    iteration stops when the next secant correction is below half the
    tolerance (the secant converges superlinearly, so this bounds the error
    of the iterate near a simple root) or the bracket is below ``xtol``.
    Returns the last iterate and its critical eigenvalue.
    """
    a, b, ga, gb = (np.array(x, float) for x in (a, b, ga, gb))
    x0, g0, x1, g1 = a.copy(), ga.copy(), b.copy(), gb.copy()  # the last two iterates
    active = (b - a) > xtol * a
    c = np.where(np.abs(ga) < np.abs(gb), a, b)
    eig = np.full(idx.size, np.nan + 0j)
    for _ in range(max_iter):
        if not active.any():
            break
        act = np.flatnonzero(active)
        with np.errstate(divide="ignore", invalid="ignore"):
            sec = x1[act] - g1[act] * (x1[act] - x0[act]) / (g1[act] - g0[act])
        fp = (a[act] * gb[act] - b[act] * ga[act]) / (gb[act] - ga[act])
        lo_, hi_ = a[act], b[act]
        cc = np.where(np.isfinite(sec) & (sec > lo_) & (sec < hi_), sec, fp)
        ec = search.critical_eigenvalue(idx[act], cc)
        gc = ec.real
        c[act] = cc
        eig[act] = ec
        x0[act], g0[act] = x1[act], g1[act]
        x1[act], g1[act] = cc, gc
        pos = gc >= 0.0
        b[act[pos]], gb[act[pos]] = cc[pos], gc[pos]
        a[act[~pos]], ga[act[~pos]] = cc[~pos], gc[~pos]
        with np.errstate(divide="ignore", invalid="ignore"):
            correction = np.abs(gc * (x1[act] - x0[act]) / (g1[act] - g0[act]))
        converged = ((b[act] - a[act]) <= xtol * a[act]) | (correction <= 0.5 * xtol * cc) | (gc == 0.0)
        active[act[converged]] = False
    return c, eig


def _warm_brackets(search: StabilitySearch, idx, guess, lo: float, hi: float, width: float = 0.003, tries: int = 5):
    """Brackets around guessed speeds, widened geometrically; ``ok`` False where none was found."""
    m = idx.size
    a = np.clip(guess * (1 - width), lo, hi)
    b = np.clip(guess * (1 + width), lo, hi)
    both = search.g(np.concatenate([idx, idx]), np.concatenate([a, b]))
    ga, gb = both[:m], both[m:]
    ok = (ga < 0) & (gb >= 0)
    w = width
    for _ in range(tries):
        bad = np.flatnonzero(~ok & np.isfinite(ga))
        if bad.size == 0:
            break
        w *= 4.0
        up = gb[bad] < 0  # stable at both ends: the root is above
        new = np.where(up, np.minimum(b[bad] * (1 + w), hi), np.maximum(a[bad] * (1 - w), lo))
        gn = search.g(idx[bad], new)
        # shift the bracket: going up, old b becomes a and the new point b; going down, the reverse
        a_old, ga_old, b_old, gb_old = a[bad], ga[bad], b[bad], gb[bad]
        a[bad] = np.where(up, b_old, new)
        ga[bad] = np.where(up, gb_old, gn)
        b[bad] = np.where(up, new, a_old)
        gb[bad] = np.where(up, gn, ga_old)
        ok[bad] = (ga[bad] < 0) & (gb[bad] >= 0)
    return ok, a, b, ga, gb


def onset(
    parts: StackedParts,
    speed_range: Sequence[float] = DEFAULT_SPEED_RANGE,
    grid_points: int = _GRID_POINTS,
    xtol: float = 1e-7,
    max_iter: int = 60,
    guess: np.ndarray | None = None,
) -> OnsetResult:
    """Critical speeds and critical eigenvalues of a stack of designs.

    Parameters
    ----------
    parts : StackedParts
        The designs' state-space parts.
    speed_range : (float, float)
        Speeds searched [m/s].
    grid_points : int
        Points of the geometric bracketing grid.
    xtol : float
        Relative tolerance on the speed [-].
    max_iter : int
        Iteration cap of the refinement.
    guess : ndarray, (n,), optional
        Starting speeds [m/s] (a neighbouring design's answer); NaN: cold start.

    Returns
    -------
    OnsetResult
    """
    lo, hi = _check_range(speed_range)
    search = StabilitySearch(parts)
    n = search.n
    out = np.full(n, np.nan)
    a = np.full(n, np.nan)
    b = np.full(n, np.nan)
    ga = np.full(n, np.nan)
    gb = np.full(n, np.nan)
    unstable_always = search.const_real >= 0.0
    out[unstable_always] = lo
    cold = ~unstable_always
    if guess is not None:
        guess = np.asarray(guess, float).reshape(n)
        w = np.flatnonzero(~unstable_always & np.isfinite(guess) & (guess > lo) & (guess < hi))
        if w.size:
            ok, wa, wb, wga, wgb = _warm_brackets(search, w, guess[w], lo, hi)
            j = w[ok]
            a[j], b[j], ga[j], gb[j] = wa[ok], wb[ok], wga[ok], wgb[ok]
            cold[j] = False
    c = np.flatnonzero(cold)
    if c.size:
        grid = np.geomspace(lo, hi, grid_points)
        first, g_grid = _cold_brackets(search, c, grid)
        out[c[first == 0]] = lo
        sel = first > 0
        j, k = c[sel], first[sel]
        a[j], b[j] = grid[k - 1], grid[k]
        ga[j], gb[j] = g_grid[k - 1, np.flatnonzero(sel)], g_grid[k, np.flatnonzero(sel)]
        _probe_windows(search, c, first, g_grid, grid, a, b, ga, gb)
    eig = np.full(n, np.nan + 0j)
    todo = np.flatnonzero(np.isfinite(a))
    if todo.size:
        out[todo], eig[todo] = _refine(search, todo, a[todo], b[todo], ga[todo], gb[todo], xtol, max_iter)
    # the rest: unstable at the lowest speed (or refined in no step): eigenvalue there
    rest = np.flatnonzero(np.isfinite(out) & ~np.isfinite(eig.real))
    if rest.size:
        eig[rest] = search.critical_eigenvalue(rest, out[rest], include_constant=True)
    return OnsetResult(out, eig, search.evaluations.copy())


def _check_resolved(system: System, V: float, mode: Mode) -> None:
    """Refuse a verdict of instability that floating point cannot make.

    An eigenvalue of ``A`` computed in double precision is off by up to about
    ``n eps ||A||_1`` (the backward error of the QR algorithm, ``n`` the
    order); a growth rate below that bound is noise, not instability. It
    happens only with absurd values accepted by ``--force`` (a stiffness of
    1e300 N/m).
    """
    A = system.state_matrix(V)
    norm = float(np.abs(A).sum(axis=0).max()) if np.all(np.isfinite(A)) else math.inf
    noise = A.shape[0] * np.finfo(float).eps * norm
    if not mode.eigenvalue.real > noise:
        raise RailhuntError(f"the stability at {V * 3.6:.4g} km/h cannot be decided in floating point: the state "
                            f"matrix's norm is {norm:.3g}, so its eigenvalues are uncertain by {noise:.3g} 1/s, more "
                            f"than the growth rate {mode.eigenvalue.real:.3g} 1/s (check the parameter values, e.g. "
                            "those given with --force)")


def critical_speed(
    system: "System | ParameterSet | None" = None,
    speed_range: Sequence[float] = DEFAULT_SPEED_RANGE,
    grid_points: int = _GRID_POINTS,
    xtol: float = 1e-7,
    progress: bool = False,
) -> CriticalSpeed:
    """Lowest speed at which the linearised vehicle loses stability, for either engine.

    Parameters
    ----------
    system : System or ParameterSet or None
        A system (:class:`railhunt.analysis.system.System`: the reference
        model or the MuJoCo twin) or a parameter set (None: default set) of
        the reference model.
    speed_range : (float, float)
        Speeds searched [m/s].
    grid_points : int
        Points of the geometric bracketing grid.
    xtol : float
        Relative tolerance on the speed [-].
    progress : bool
        A progress bar on stderr of the eigenvalue problems solved, for a
        system searched through its state matrix alone (each one a MuJoCo
        linearisation).

    Returns
    -------
    CriticalSpeed
        With the status (:data:`STATUSES`) and the mode at onset.
    """
    system = as_system(system)
    lo, hi = _check_range(speed_range)
    if isinstance(system, TruckModel):
        root, count, m = _onset_of_model(system, lo, hi, grid_points, xtol)
    else:
        root, count, m = _onset_of_system(system, lo, hi, grid_points, xtol, progress)
    if root is None:
        return CriticalSpeed(None, None, None, (lo, hi), count, "stable")
    if root <= lo:  # unstable already at the lowest speed: no critical speed in the range
        _check_resolved(system, lo, m)
        return CriticalSpeed(None, None, m, (lo, hi), count + 1, "unstable_at_lowest_speed", float(lo))
    if classify_onset(root, m.frequency_hz) == "drift":
        return CriticalSpeed(None, None, m, (lo, hi), count + 1, "drift", float(root))
    return CriticalSpeed(root, m.frequency_hz, m, (lo, hi), count + 1, "hunting", float(root))


def _onset_of_model(model: TruckModel, lo: float, hi: float, grid_points: int, xtol: float):
    """The reference model's onset: its parts, blocks and Newton's Hopf point; ``(speed or None, count, mode)``."""
    P = model.parts
    blocks: list = []
    one = StackedParts(P.A0[None], P.A_inv[None], P.A_lin[None])
    hopf: list = []
    root, count, method = _onset_one(one, lo, hi, grid_points, xtol, blocks_out=blocks, newton_out=hopf, mass=model.M)
    if root is None:
        return None, count, None
    m = _hopf_mode(model, root, *hopf) if method == "newton" else None
    if method == "newton" and m is None:
        # Newton found the crossing of an eigenvalue that is not the rightmost there: the secant on the bracket
        root, more, _ = _onset_one(one, lo, hi, grid_points, xtol, newton=False, mass=model.M)
        count += more + 1
    if m is None:
        m = _least_damped_mode_by_blocks(model, root, blocks)  # = modes(model, root).least_damped
    return root, count, m


def _onset_of_system(system: System, lo: float, hi: float, grid_points: int, xtol: float, progress: bool):
    """The onset of a system known through ``state_matrix(V)`` alone: the same geometric grid, then Brent's
    method on the largest real part; ``(speed or None, count, mode)``."""
    from scipy.optimize import brentq
    from tqdm import tqdm

    count = 0
    bar = tqdm(desc="linearisations", unit="eig", leave=False, disable=None if progress else True)

    def g(V: float) -> float:
        nonlocal count
        count += 1
        bar.update(1)
        bar.set_postfix_str(f"V = {V * 3.6:.2f} km/h", refresh=False)
        return float(np.linalg.eigvals(system.state_matrix(V)).real.max())

    root = None
    grid = np.geomspace(lo, hi, grid_points)
    seen: list[float] = []  # g at the grid's stable points, in order
    bracket = None
    with bar:
        for V in grid:
            gv = g(float(V))
            if gv >= 0.0:
                if not seen:
                    root = lo
                bracket = (float(grid[len(seen) - 1]), seen[-1], float(V), gv) if seen else None
                break
            seen.append(gv)
        if root is None:
            window = _window_probe(lambda V: np.array([g(float(v)) for v in V]), grid[:len(seen)], seen)
            bracket = window if window is not None else bracket
            if bracket is not None:
                a, _, b, _ = bracket
                root = float(brentq(g, a, b, xtol=xtol * a, rtol=4 * np.finfo(float).eps))
    if root is None:
        return None, count, None
    return root, count, modes(system, root).least_damped


def _least_damped_mode_by_blocks(model: TruckModel, V: float, blocks: list | None = None) -> Mode:
    """The least-damped mode of ``A(V)`` from its decoupled blocks: the same eigenvalues as the full matrix
    (the blocks do not couple), the eigenvector zero outside its block, for a fraction of the work (the car's
    lateral block is 42 of its 58 states)."""
    A = model.state_matrix(V)
    if not blocks:
        blocks = decoupled_blocks(A, model.state_matrix(2.0 * V if V != 0 else 1.0))
    if len(blocks) == 1:
        return least_damped_mode(A, np.diag(model.M), model.dof_names)
    best = None
    for b in blocks:
        w, vecs = np.linalg.eig(A[np.ix_(b.states, b.states)])
        for k in np.argsort(-w.real, kind="stable"):
            if w[k].imag >= 0:
                if best is None or w[k].real > best[0].real:
                    vec = np.zeros(A.shape[0], complex)
                    vec[b.states] = vecs[:, k]
                    best = (complex(w[k]), vec)
                break
    assert best is not None
    return _mode(best[0], best[1], np.diag(model.M), model.dof_names)


def _hopf_mode(model: TruckModel, V: float, searched: list, states: np.ndarray, omega: float,
               vec: np.ndarray) -> Mode | None:
    """The mode at Newton's Hopf point, or None if its eigenvalue ``i omega`` is not the rightmost there.

    The eigenvalues of every block the search solves (``searched``) at ``V``
    are computed (the others are known to be stable at every speed); the
    rightmost one must lie on the imaginary axis (real part below
    :data:`_HOPF_CHECK` of its modulus) and be Newton's ``i omega``. The mode
    takes that eigenvalue and Newton's eigenvector (on ``states``, zero
    elsewhere).
    """
    A = model.state_matrix(V)
    best = None
    for b in searched:
        w = np.linalg.eigvals(A[np.ix_(b.states, b.states)])
        k = int(np.argmax(w.real))
        if best is None or w[k].real > best.real:
            best = complex(w[k])
    assert best is not None
    lam = complex(best.real, abs(best.imag))
    scale = max(1.0, abs(lam))
    if abs(lam.real) > _HOPF_CHECK * scale or abs(lam - 1j * omega) > 1e3 * _HOPF_CHECK * scale:
        return None
    full = np.zeros(A.shape[0], complex)
    full[states] = vec
    return _mode(lam, full, np.diag(model.M), model.dof_names)


def _onset_one(parts: StackedParts, lo: float, hi: float, grid_points: int, xtol: float, max_iter: int = 60,
               blocks_out: list | None = None, newton: bool = True, newton_out: list | None = None,
               mass: np.ndarray | None = None):
    """:func:`onset` for one design with Python scalars (less overhead than the stacked bookkeeping).

    The same steps: blocks, the bracketing grid (four speeds per eigenvalue
    call for small blocks, one for large ones, so that no solve is spent
    above the first unstable speed), then the refinement. With ``newton``
    the refinement is Newton's method on the Hopf condition of the critical
    eigenvalue (:func:`_hopf_newton`: a linear solve per step, no eigenvalue
    problem); where it fails, and without ``newton``, the secant kept inside
    the bracket with :func:`_refine`'s stopping rule. Returns
    ``(speed or None, evaluations, method)``, ``method`` one of ``"grid"``,
    ``"newton"``, ``"secant"``; ``blocks_out`` (a list) receives the decoupled blocks and
    ``newton_out`` (a list) Newton's ``[searched blocks, block states, omega, eigenvector]``
    (the blocks the search solved, the states of the one that crosses, [rad/s], on those states).
    """
    search = StabilitySearch(parts, mass)
    if blocks_out is not None:
        blocks_out.extend(search.blocks)
    if search.const_real[0] >= 0.0:
        return lo, 0, "grid"
    subs = [(s.A0[0], s.A_inv[0], s.A_lin[0]) for s in search._var]
    count = 0

    def rightmost(V: np.ndarray):
        """Largest real part over the blocks at each speed, with that eigenvalue and its block."""
        nonlocal count
        count += V.size
        Vc = V[:, None, None]
        best_g = np.full(V.size, -np.inf)
        best_lam = np.zeros(V.size, complex)
        best_blk = np.zeros(V.size, int)
        for kb, (A0, Ai, Al) in enumerate(subs):
            w = np.linalg.eigvals(A0 + Ai / Vc + Al * Vc)
            k = np.argmax(w.real, axis=1)
            wk = w[np.arange(V.size), k]
            better = wk.real > best_g
            best_g[better], best_lam[better], best_blk[better] = wk.real[better], wk[better], kb
        return best_g, best_lam, best_blk

    grid = np.geomspace(lo, hi, grid_points)
    per_call = 4 if sum(A0.shape[0] for A0, _, _ in subs) <= 24 else 1
    seen: list[float] = []  # g at the grid's stable points, in order
    bracket = None
    for k0 in range(0, grid.size, per_call):
        vals, lams, blks = rightmost(grid[k0:k0 + per_call])
        hit = np.flatnonzero(vals >= 0.0)
        if hit.size:
            k = k0 + int(hit[0])
            if k == 0:
                return lo, count, "grid"
            seen.extend(float(v) for v in vals[:hit[0]])
            bracket = (float(grid[k - 1]), seen[-1], float(grid[k]), float(vals[hit[0]]))
            lam_b, blk_b = complex(lams[hit[0]]), int(blks[hit[0]])
            break
        seen.extend(float(v) for v in vals)
    window = _window_probe(lambda V: rightmost(V)[0], grid[:len(seen)], seen)
    if window is not None:
        bracket = window
        _, lam_at_b, blk_at_b = rightmost(np.array([window[2]]))
        lam_b, blk_b = complex(lam_at_b[0]), int(blk_at_b[0])
    if bracket is None:
        return None, count, "grid"
    a, ga, b, gb = bracket
    if newton:
        root = _hopf_newton(subs[blk_b], a, b, ga, gb, lam_b, xtol)
        if root is not None:
            if newton_out is not None:
                newton_out.extend([search.varying, search.varying[blk_b].states, root[2], root[3]])
            return root[0], count + root[1], "newton"
    x0, g0, x1, g1 = a, ga, b, gb
    c = b
    for _ in range(max_iter):
        sec = x1 - g1 * (x1 - x0) / (g1 - g0) if g1 != g0 else np.nan
        c = sec if (np.isfinite(sec) and a < sec < b) else (a * gb - b * ga) / (gb - ga)
        gc = float(rightmost(np.array([c]))[0][0])
        x0, g0, x1, g1 = x1, g1, c, gc
        if gc >= 0.0:
            b, gb = c, gc
        else:
            a, ga = c, gc
        correction = abs(gc * (x1 - x0) / (g1 - g0)) if g1 != g0 else 0.0
        if b - a <= xtol * a or correction <= 0.5 * xtol * c or gc == 0.0:
            break
    return float(c), count, "secant"


def _hopf_newton(block, a: float, b: float, ga: float, gb: float, lam_b: complex, xtol: float, max_iter: int = 20):
    """Newton's method on the Hopf condition of one block, from the bracket ``[a, b]``; None where it fails.

    The unknowns are the speed ``V`` [m/s], the frequency ``omega`` [rad/s]
    and the eigenvector ``v`` of the eigenvalue ``i omega`` on the imaginary
    axis; the equations ``(A(V) - i omega I) v = 0`` and ``c^H v = 1`` (``c``
    the starting vector), with ``A(V) = A_0 + A_inv / V + A_lin V``, so
    ``dA/dV = A_lin - A_inv / V^2``. Written in real and imaginary parts this
    is a square system of ``2 n + 2`` equations, solved by Newton's method
    (quadratic convergence). It starts from the false-position speed of the
    bracket, the frequency of the rightmost eigenvalue at ``b`` and its
    eigenvector there (two steps of inverse iteration). The result must lie
    in the bracket, and the caller checks that the eigenvalue it found is the
    rightmost at that speed (:func:`critical_speed`).

    Returns
    -------
    (float, int, float, ndarray) or None
        The speed [m/s], the linear solves spent, ``omega >= 0`` [rad/s] and
        the eigenvector of ``i omega`` (the block's states).
    """
    A0, Ai, Al = block
    n = A0.shape[0]
    Ab = A0 + Ai / b + Al * b
    shift = lam_b + 1e-9 * max(1.0, abs(lam_b))  # inverse iteration next to the eigenvalue
    try:
        v = np.linalg.solve(Ab - shift * np.eye(n), np.ones(n, complex))
        v = np.linalg.solve(Ab - shift * np.eye(n), v / np.linalg.norm(v))
    except np.linalg.LinAlgError:
        return None
    v = v / np.linalg.norm(v)
    c = v.copy()
    V = a - ga * (b - a) / (gb - ga)
    omega = abs(lam_b.imag)
    if lam_b.imag < 0:
        v, c = v.conj(), c.conj()
    solves = 2
    eye = np.eye(n)
    J = np.zeros((2 * n + 2, 2 * n + 2))
    J[2 * n, :n], J[2 * n, n:2 * n] = c.real, c.imag
    J[2 * n + 1, :n], J[2 * n + 1, n:2 * n] = -c.imag, c.real
    for _ in range(max_iter):
        A = A0 + Ai / V + Al * V
        dA = Al - Ai / V**2
        r = A @ v - 1j * omega * v
        cv = np.vdot(c, v)
        J[:n, :n], J[:n, n:2 * n] = A, omega * eye
        J[n:2 * n, :n], J[n:2 * n, n:2 * n] = -omega * eye, A
        J[:n, 2 * n], J[n:2 * n, 2 * n] = v.imag, -v.real
        dAv = dA @ v
        J[:n, 2 * n + 1], J[n:2 * n, 2 * n + 1] = dAv.real, dAv.imag
        rhs = -np.concatenate([r.real, r.imag, [cv.real - 1.0, cv.imag]])
        try:
            d = np.linalg.solve(J, rhs)
        except np.linalg.LinAlgError:
            return None
        solves += 1
        v = v + d[:n] + 1j * d[n:2 * n]
        omega += d[2 * n]
        V += d[2 * n + 1]
        if not (np.isfinite(V) and 0.5 * a < V < 2.0 * b):
            return None
        if abs(d[2 * n + 1]) <= 0.5 * xtol * V:
            if not a <= V <= b:
                return None
            return (float(V), solves, float(omega), v) if omega >= 0 else (float(V), solves, -float(omega), v.conj())
    return None


def critical_speeds(
    systems: Sequence[TruckModel | ParameterSet],
    speed_range: Sequence[float] = DEFAULT_SPEED_RANGE,
    grid_points: int = _GRID_POINTS,
    xtol: float = 1e-7,
    max_iter: int = 60,
    warm_start: bool = False,
    with_frequency: bool = False,
    vehicle=None,
):
    """Critical speeds [m/s] of many designs at once (NaN where stable, -inf where unstable at the lowest speed).

    With ``with_frequency`` also the frequency [Hz] of the critical eigenvalue at onset, per design.

    The matrices of all designs are built in one vectorised pass
    (:func:`railhunt.model.batch.stacked_parts`) and their eigenvalue
    problems solved as stacked arrays (:func:`onset`).

    Parameters
    ----------
    systems : sequence of TruckModel or ParameterSet
        The designs.
    speed_range, grid_points, xtol
        As for :func:`critical_speed`.
    max_iter : int
        Iteration cap of the refinement.
    warm_start : bool
        Treat the sequence as a path through design space: every 16th design
        is searched cold, the others start from the two around them.
    vehicle : Vehicle or str, optional
        The vehicle of designs given as parameter sets (default the truck).

    Returns
    -------
    ndarray, shape (n,)
        Onset speeds [m/s]: NaN where stable over the range, ``-inf`` where a
        mode is unstable already at the lowest speed (no critical speed in
        the range). Whether an onset is hunting or a near-neutral drift is
        decided by the caller (:func:`classify_onset`; :func:`~railhunt.sweep`
        does it).
    """
    models = [s for s in systems if isinstance(s, TruckModel)]
    if len(models) != len(systems) and vehicle is not None:
        from ..vehicles import load_vehicle

        if load_vehicle(vehicle).contact_setup() is not None:  # on profiles: each design's own model
            models = [s if isinstance(s, TruckModel) else TruckModel(s, vehicle=vehicle) for s in systems]
            systems = models
    if len(models) == len(systems):
        parts = StackedParts(*(np.stack(x) for x in zip(*((m.parts.A0, m.parts.A_inv, m.parts.A_lin) for m in models))))
    else:
        parts = stacked_parts([s.params if isinstance(s, TruckModel) else s for s in systems], vehicle)
    search = onset if not warm_start else onset_path
    res = search(parts, speed_range, grid_points, xtol, max_iter)
    v = np.where(res.speed_m_s <= float(speed_range[0]), -np.inf, res.speed_m_s)  # unstable at the lowest speed
    if with_frequency:  # of the critical eigenvalue at onset [Hz]: what tells hunting from drift
        return v, np.abs(np.asarray(res.eigenvalue).imag) / (2 * np.pi)
    return v


def onset_path(parts: StackedParts, speed_range=DEFAULT_SPEED_RANGE, grid_points: int = _GRID_POINTS,
               xtol: float = 1e-7, max_iter: int = 60, stride: int = 16, row_length: int | None = None) -> OnsetResult:
    """:func:`onset` for designs that form paths (neighbours are similar): warm starts.

    The designs are ``n / row_length`` paths of ``row_length`` designs each,
    one after the other (a C-ordered grid whose last axis is the path; one
    path of all designs by default). On each path every ``stride``-th design
    (and the last) is searched cold; each other design starts from the
    linear interpolation of the two around it (NaN, hence a cold start, if
    either is stable over the range).
    """
    n = len(parts)
    L = n if row_length is None else int(row_length)
    if L < 1 or n % L:
        raise ValueError(f"{n} designs do not form paths of length {L}")
    local = np.unique(np.r_[np.arange(0, L, stride), L - 1])
    rows = np.arange(n // L)[:, None] * L
    anchors = (rows + local[None, :]).reshape(-1)
    first = onset(parts.take(anchors), speed_range, grid_points, xtol, max_iter)
    speed = np.full(n, np.nan)
    eig = np.full(n, np.nan + 0j)
    evals = np.zeros(n, int)
    speed[anchors], eig[anchors], evals[anchors] = first.speed_m_s, first.eigenvalue, first.evaluations
    others = np.setdiff1d(np.arange(L), local)
    if others.size:
        rest = (rows + others[None, :]).reshape(-1)
        # guess: linear interpolation between the two anchors around each design (on its own path)
        anchor_speeds = speed[anchors].reshape(-1, local.size)
        guess = np.concatenate([np.interp(others, local, a) for a in anchor_speeds])
        second = onset(parts.take(rest), speed_range, grid_points, xtol, max_iter, guess=guess)
        speed[rest], eig[rest], evals[rest] = second.speed_m_s, second.eigenvalue, second.evaluations
    return OnsetResult(speed, eig, evals)
