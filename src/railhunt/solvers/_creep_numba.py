"""numba kernel of one contact's creep law, shared by the compiled RK4 kernels of the cone
(:mod:`railhunt.solvers._nonlinear_numba`) and of the profile tables (:mod:`railhunt.solvers._profile_numba`).

The arithmetic of :mod:`railhunt.wheel_rail.creep_laws` for one contact, on the coefficients, ellipse and
flexibilities its caller gives it (the cone scales the set's by the load, the profile tables carry each
contact's own); FASTSIM through :mod:`railhunt.wheel_rail.patch._fastsim_numba`. Module-level function with
railhunt's cached ``njit`` (:mod:`railhunt._jit`: a kernel that calls it is keyed on this module's source too).
"""

from __future__ import annotations

import math

from .._jit import njit

from ..wheel_rail.patch._fastsim_numba import integrals_one as fastsim_one

__all__ = ["contact_forces"]


@njit(fastmath=False, error_model="numpy")
def contact_forces(law, xx, yy, sp, Nn, V, f11, f12, f22, f33, a, b, K_S, l1, l2, l3, mu0, kA, kS, A, B, fg,
                   work, buf, F):
    """``(F_x, F_y, M_z)`` [N, N, N m] of one contact into ``F[0:3]``.

    ``law``: 0 Kalker's linear law, 1 Shen-Hedrick-Elkins, 2 Polach with spin, 3 FASTSIM. ``xx, yy, sp``: the
    longitudinal, lateral [-] and spin [1/m] creepages; ``Nn`` [N] the normal load (not negative); ``V`` [m/s];
    ``f11 .. f33`` Kalker's coefficients at that load; ``a, b`` [m] the ellipse's semi-axes; ``K_S`` Polach's
    spin factor ``1 + 6.3 (1 - exp(-a / b))``; ``l1, l2, l3`` FASTSIM's flexibilities [m/N] at that load;
    ``mu0`` the friction coefficient and Polach's ``kA, kS, A, B``; ``fg`` the FASTSIM grid, ``work, buf`` its
    scratch.
    """
    Fx = -f33 * xx
    Fy = -f11 * yy - f12 * sp
    Mz = f12 * yy - f22 * sp
    if law == 0:
        F[0] = Fx
        F[1] = Fy
        F[2] = Mz
    elif law == 1:  # Shen-Hedrick-Elkins: forces and moment times the ratio of the resultant
        m = math.sqrt(Fx * Fx + Fy * Fy)
        limit = mu0 * Nn
        if limit <= 0.0:
            r = 0.0
        else:
            beta = m / limit
            r = 1.0 - beta / 3.0 + beta * beta / 27.0 if beta <= 3.0 else 1.0 / beta
        F[0] = r * Fx
        F[1] = r * Fy
        F[2] = r * Mz
    elif law == 2:  # Polach with spin (creep_laws._polach_one)
        syc = yy + sp * a
        if not abs(syc) > abs(yy):
            syc = yy
        s = math.sqrt(xx * xx + yy * yy)
        sC = math.sqrt(xx * xx + syc * syc)
        mu = mu0 * ((1.0 - A) * math.exp(-B * V * sC) + A)
        limit = mu * Nn
        FKx = -f33 * xx
        FKy = -f11 * yy
        if not limit > 0.0:
            F[0] = 0.0
            F[1] = 0.0
            F[2] = 0.0
        else:
            if s > 0.0:
                stiff = math.sqrt(FKx * FKx + FKy * FKy) * sC / s
            else:
                stiff = f11 * sC
            eps = math.pi * stiff / (4.0 * limit)
            if eps > 0.0:
                r = (kA * eps / (1.0 + (kA * eps) ** 2) + math.atan(kS * eps)) / (2.0 * eps)
            else:
                r = 0.5 * (kA + kS)
            FyS = 0.0
            if sC > 0.0:
                eM = (8.0 / 3.0) * f12 * abs(syc) / (max(a, 1e-300) * limit * K_S)
                e2 = eM * eM
                FyS = -f12 * sp * (abs(syc) / sC) * (1.0 / ((1.0 + e2) * (1.0 + e2)))
            F[0] = r * FKx
            F[1] = r * FKy + FyS
            F[2] = r * (f12 * yy - f22 * sp)
    else:  # FASTSIM on the contact's ellipse (creep_laws.Fastsim, patch.fastsim._forces_one)
        if Nn > 0.0 and mu0 > 0.0:
            v_, du_, dv_, uc_, um_, st_, g_ = fg
            muN = mu0 * Nn
            c0 = math.pi * a * b / (2.0 * muN)
            fastsim_one(a * c0 * xx / l1, a * c0 * yy / l2, a * b * c0 * sp / l3, a * a * c0 * sp / l3,
                        v_, du_, dv_, uc_, um_, st_, g_, work, buf)
            sc = muN * (2.0 / math.pi)
            F[0] = sc * buf[0]
            F[1] = sc * buf[1]
            F[2] = sc * (a * buf[2] - b * buf[3])
        else:
            F[0] = 0.0 * xx
            F[1] = 0.0 * yy
            F[2] = 0.0 * sp
