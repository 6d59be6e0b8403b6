"""Explicit Runge-Kutta integration with the Butcher tableau as data (Appendix A).

One state ``y`` of shape (n_state,) or a batch of shape (n_runs, n_state)
is advanced with the same code: the right-hand side ``f(t, y)`` only has to
accept both shapes, which :meth:`railhunt.TruckModel.rhs_factory` does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["ButcherTableau", "RK4", "EULER", "rk_step", "integrate_fixed", "stability_function", "max_stable_step"]


def stability_polynomial(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Coefficients ``c_0 .. c_s`` of an explicit method's ``R(z) = sum_k c_k z^k``.

    ``R(z) = 1 + z b^T (I - z A)^{-1} 1`` and, ``A`` being strictly lower
    triangular, ``(I - z A)^{-1} = sum_{k < s} (z A)^k``: so ``c_0 = 1`` and
    ``c_k = b^T A^(k-1) 1``. For RK4: ``1, 1, 1/2, 1/6, 1/24``.
    """
    s = len(b)
    c = [1.0]
    Ak_ones = np.ones(s)
    for _ in range(s):
        c.append(float(b @ Ak_ones))
        Ak_ones = A @ Ak_ones
    return np.array(c)


@dataclass(frozen=True)
class ButcherTableau:
    """Coefficients of an explicit Runge-Kutta method.

    Parameters
    ----------
    A : (s, s) array
        Stage coefficients, strictly lower triangular.
    b : (s,) array
        Weights.
    c : (s,) array
        Nodes (``c_i = sum_j A_ij``).
    order : int
        Classical order of accuracy.
    name : str
    """

    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    order: int
    name: str
    # the nonzero coefficients by stage, set in __post_init__ (the stepping loop skips the zeros)
    _rows: tuple = field(init=False, repr=False, compare=False)
    _weights: tuple = field(init=False, repr=False, compare=False)
    # coefficients of the stability polynomial R(z), highest power first (stability_function's Horner scheme)
    _poly: tuple = field(init=False, repr=False, compare=False)

    @property
    def stages(self) -> int:
        return len(self.b)

    def __post_init__(self):
        # nonzero entries per stage, so that rk_step skips the zeros of A and b
        rows = tuple(tuple((j, float(self.A[i, j])) for j in range(i) if self.A[i, j] != 0.0) for i in range(len(self.b)))
        weights = tuple((i, float(bi)) for i, bi in enumerate(self.b) if bi != 0.0)
        object.__setattr__(self, "_rows", rows)
        object.__setattr__(self, "_weights", weights)
        object.__setattr__(self, "_poly", tuple(reversed(stability_polynomial(self.A, self.b))))


#: The classical fourth-order Runge-Kutta method of Appendix A.
RK4 = ButcherTableau(
    A=np.array([[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]),
    b=np.array([1.0, 2.0, 2.0, 1.0]) / 6.0,
    c=np.array([0.0, 0.5, 0.5, 1.0]),
    order=4,
    name="rk4",
)

#: Forward Euler, for order comparisons.
EULER = ButcherTableau(A=np.zeros((1, 1)), b=np.ones(1), c=np.zeros(1), order=1, name="euler")


def rk_step(f: Callable, t: float, y: np.ndarray, h: float, tableau: ButcherTableau = RK4) -> np.ndarray:
    """One step of an explicit Runge-Kutta method.

    ``k_i = f(t + c_i h, y + h sum_j A_ij k_j)``, ``y_new = y + h sum_i b_i k_i``.
    Zero tableau entries are skipped.
    """
    ks: list[np.ndarray] = []
    c = tableau.c
    for i, row in enumerate(tableau._rows):
        yi = y
        for j, aij in row:
            yi = yi + (h * aij) * ks[j]
        ks.append(f(t + c[i] * h, yi))
    out = y
    for i, bi in tableau._weights:
        out = out + (h * bi) * ks[i]
    return out


def integrate_fixed(
    f: Callable,
    y0: np.ndarray,
    dt: float,
    n_steps: int,
    t0: float = 0.0,
    tableau: ButcherTableau = RK4,
    record_every: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate with a fixed step.

    Parameters
    ----------
    f : callable
        ``f(t, y)``, right-hand side.
    y0 : ndarray, (n_state,) or (n_runs, n_state)
        Initial state(s).
    dt : float
        Step [s].
    n_steps : int
        Number of steps.
    t0 : float
        Initial time [s].
    tableau : ButcherTableau
        Method (default RK4).
    record_every : int
        Store every k-th step (the last step is always stored).

    Returns
    -------
    t : ndarray, (n_out,)
    y : ndarray, (n_out, *y0.shape)
    """
    y = np.array(y0, dtype=float)
    idx = list(range(0, n_steps + 1, record_every))
    if idx[-1] != n_steps:
        idx.append(n_steps)
    out = np.empty((len(idx),) + y.shape)
    t_out = t0 + dt * np.asarray(idx, float)
    out[0] = y
    j = 1
    for n in range(1, n_steps + 1):
        y = rk_step(f, t0 + (n - 1) * dt, y, dt, tableau)
        if j < len(idx) and n == idx[j]:
            out[j] = y
            j += 1
    return t_out, out


def stability_function(tableau: ButcherTableau, z: np.ndarray) -> np.ndarray:
    """``R(z) = 1 + z b^T (I - z A)^{-1} 1`` evaluated for an explicit method.

    For RK4 this is ``1 + z + z^2/2 + z^3/6 + z^4/24``. The polynomial's
    coefficients (:func:`stability_polynomial`) are computed once per
    tableau; ``R`` is evaluated by Horner's scheme.
    """
    z = np.asarray(z, complex)
    coef = tableau._poly
    out = np.full_like(z, coef[0])
    for c in coef[1:]:
        out *= z
        out += c
    return out


def max_stable_step(eigenvalues: np.ndarray, tableau: ButcherTableau = RK4, growth_tol: float = 1e-9) -> float:
    """Largest step for which every decaying mode stays decaying under the method.

    For each eigenvalue with negative real part the smallest ``h`` with
    ``|R(h lambda)| > 1`` is found (scan then bisection); the minimum over
    eigenvalues is returned [s]. Growing modes (physical instability) are
    ignored. ``inf`` if there is no decaying mode.
    """
    lam = np.asarray(eigenvalues, complex)
    lam = lam[lam.real < 0]
    # R has real coefficients, so |R(conj z)| = |R(z)| (exactly, in floating point too): fold onto the upper
    # half-plane, and a conjugate pair (a real matrix's eigenvalues come in exact pairs) is checked once
    lam = np.unique(np.where(lam.imag < 0, lam.conj(), lam))
    if lam.size == 0:
        return float("inf")
    # dimensionless ray parameter r = h |lambda|; RK methods' regions lie within |z| < 10
    r = np.linspace(1e-3, 10.0, 4001)
    dirs = lam / np.abs(lam)
    bad = np.abs(stability_function(tableau, r[None, :] * dirs[:, None])) > 1.0 + growth_tol
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), len(r) - 1)
    r_hi = r[first]
    r_lo = r[np.maximum(first - 1, 0)]
    for _ in range(40):
        mid = 0.5 * (r_lo + r_hi)
        out = np.abs(stability_function(tableau, mid * dirs)) > 1.0 + growth_tol
        r_hi = np.where(out, mid, r_hi)
        r_lo = np.where(out, r_lo, mid)
    return float(np.min(r_lo / np.abs(lam)))
