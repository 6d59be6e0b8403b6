"""Time integrators: fixed-step Runge-Kutta (RK4 by default) and a scipy path for checks."""

from .runge_kutta import EULER, RK4, ButcherTableau, integrate_fixed, max_stable_step, rk_step, stability_function
from .scipy_ivp import integrate_scipy

__all__ = [
    "EULER",
    "RK4",
    "ButcherTableau",
    "integrate_fixed",
    "integrate_scipy",
    "max_stable_step",
    "rk_step",
    "stability_function",
]
