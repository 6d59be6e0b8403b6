"""Independent integration path through :func:`scipy.integrate.solve_ivp` (for checks)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["integrate_scipy"]


def integrate_scipy(f, y0, t_eval, method: str = "DOP853", rtol: float = 1e-10, atol: float = 1e-13, **kw):
    """Integrate ``y' = f(t, y)`` adaptively and return the states at ``t_eval``.

    Parameters
    ----------
    f : callable
        ``f(t, y)`` for a single state of shape (n,).
    y0 : array, (n,)
    t_eval : array
        Output times [s], increasing, starting at the initial time.
    method : str
        Any :func:`scipy.integrate.solve_ivp` method.
    rtol, atol : float
        Tolerances.

    Returns
    -------
    t : ndarray, (m,)
    y : ndarray, (m, n)
    nfev : int
        Right-hand-side evaluations used.
    """
    t_eval = np.asarray(t_eval, float)
    sol = solve_ivp(f, (t_eval[0], t_eval[-1]), np.asarray(y0, float), method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol, **kw)
    if not sol.success:  # pragma: no cover - depends on scipy internals
        raise RuntimeError(f"solve_ivp({method}) failed: {sol.message}")
    return sol.t, sol.y.T, int(sol.nfev)
