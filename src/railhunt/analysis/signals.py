"""Frequency and growth rate of a recorded oscillation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["OscillationMetrics", "oscillation_metrics", "zero_crossings"]


@dataclass(frozen=True)
class OscillationMetrics:
    """Dominant frequency [Hz], exponential growth rate [1/s] and amplitude [signal unit]."""

    frequency_hz: float
    growth_rate: float
    amplitude: float


def line_slope(x: np.ndarray, y: np.ndarray) -> float:
    """Slope of the least-squares line through ``(x, y)`` (what ``np.polyfit(x, y, 1)[0]`` gives, to rounding,
    at a tenth of its cost), from the centred sums ``sum(dx dy) / sum(dx^2)``."""
    dx = x - x.mean()
    return float(np.dot(dx, y - y.mean()) / np.dot(dx, dx))


def zero_crossings(t: np.ndarray, y: np.ndarray, upward: bool = False) -> np.ndarray:
    """Times [s] where ``y(t)`` changes sign (its sign bit), by linear interpolation between the samples; with
    ``upward``, only those from negative to not negative."""
    s = np.signbit(y)
    change = (s[:-1] & ~s[1:]) if upward else (s[1:] != s[:-1])
    idx = np.flatnonzero(change)
    return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])


def _peaks(y: np.ndarray) -> np.ndarray:
    a = np.abs(y)
    return np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1


def oscillation_metrics(t: np.ndarray, y: np.ndarray, t_start: float = 0.0) -> OscillationMetrics:
    """Estimate frequency, growth rate and final amplitude of ``y(t)``.

    The frequency comes from the mean spacing of zero crossings (linear
    interpolation), the growth rate from a straight-line fit of ``log |y|`` at
    the peaks of ``|y|`` (each half-period), the amplitude is the mean of the
    last two peaks of ``|y|`` (for a limit cycle, its amplitude).

    Parameters
    ----------
    t, y : arrays
        Time [s] and signal.
    t_start : float
        Ignore samples before this time [s] (transients).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.size and t[0] < t_start:
        keep = t >= t_start
        t, y = t[keep], y[keep]
    tz = zero_crossings(t, y)
    if tz.size >= 3:
        freq = 0.5 / float(np.mean(np.diff(tz)))
    else:
        freq = float("nan")
    pk = _peaks(y)
    if pk.size >= 3:
        growth = line_slope(t[pk], np.log(np.abs(y[pk])))
        amp = float(np.mean(np.abs(y[pk[-2:]])))
    else:
        growth = float("nan")
        amp = float(np.max(np.abs(y))) if y.size else float("nan")
    return OscillationMetrics(freq, growth, amp)
