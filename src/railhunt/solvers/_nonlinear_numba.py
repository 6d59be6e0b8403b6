"""numba kernels of :mod:`railhunt.solvers.nonlinear_rk4` (imported only when numba is there).

Module-level functions with railhunt's cached ``njit`` (:mod:`railhunt._jit`: keyed on the source of this
module and of the kernels it compiles in), served from numba's on-disk cache across processes. The creep law
of each wheel is :func:`railhunt.solvers._creep_numba.contact_forces`, which the profile kernel shares.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

from ._creep_numba import contact_forces

__all__ = ["run"]


@njit(fastmath=False, error_model="numpy")
def law_forces(law, xi, N, V, lp, F, fg, work, buf):
    """Each wheel's creep forces by :func:`~railhunt.solvers._creep_numba.contact_forces` into ``F`` (``F_x`` of
    both wheels, then ``F_y``, then ``M_z``), the set's ellipse and flexibilities scaled by the wheel's load."""
    # lp: f11, f12, f22, f33, mu, kA, kS, A, B, a0, b0, N0, L1, L2, L3 (ellipse and flexibilities at N0)
    # fg: the FASTSIM grid (v, du, dv, uc, um, step, g)
    f11, f12, f22, f33 = lp[0], lp[1], lp[2], lp[3]
    K_S = 1.0 + 6.3 * (1.0 - math.exp(-lp[9] / lp[10]))
    for w in range(2):
        n = N[w] if N[w] > 0.0 else 0.0
        rr = (n / lp[11]) ** (1.0 / 3.0) if law >= 2 and n > 0.0 else 0.0
        contact_forces(law, xi[w], xi[2 + w], xi[4 + w], n, V, f11, f12, f22, f33, lp[9] * rr, lp[10] * rr, K_S,
                       lp[12] * rr, lp[13] * rr, lp[14] * rr, lp[4], lp[5], lp[6], lp[7], lp[8], fg, work, buf,
                       F[w::2])


@njit(fastmath=False)
def at_speed(V, A0, Ai, Al, Xi0, Xi1, A, Xi):
    """A(V) and Xi(V) into A, Xi."""
    iv = 1.0 / V
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            A[i, j] = A0[i, j] + Ai[i, j] * iv + Al[i, j] * V
    for i in range(Xi.shape[0]):
        for j in range(Xi.shape[1]):
            Xi[i, j] = Xi0[i, j] + Xi1[i, j] * iv

@njit(fastmath=False, error_model="numpy")
def wheelset_forces(z, V, Xi, Nz, GF, halfW, law, lp, xi, N, F, fg, work, buf, Q):
    """The four generalised contact forces ``Q`` of one wheelset (before the inverse mass) from its eight
    coordinates and rates ``z``: creepages ``xi = Xi z``, normal loads ``N = W/2 + Nz z``, the law's forces
    ``F`` and ``Q = GF F`` (``railhunt.model.vehicle._NonlinearParts``)."""
    for r in range(6):
        acc = 0.0
        for k in range(8):
            acc += Xi[r, k] * z[k]
        xi[r] = acc
    for r in range(2):
        acc = halfW
        for k in range(8):
            acc += Nz[r, k] * z[k]
        N[r] = acc
    law_forces(law, xi, N, V, lp, F, fg, work, buf)
    for r in range(4):
        acc = 0.0
        for k in range(6):
            acc += GF[r, k] * F[k]
        Q[r] = acc

@njit(fastmath=False)
def flange_force(Y, delta, krail, w_s):
    """Flange force [N] of eq. (15) at the lateral shift ``Y`` [m]: the dead band exact (``w_s = 0``) or
    rounded by a softplus of width ``w_s`` [m]."""
    if w_s == 0.0:
        if Y > delta:
            return krail * (Y - delta)
        if Y < -delta:
            return krail * (Y + delta)
        return 0.0
    a1 = (Y - delta) / w_s
    a2 = (-Y - delta) / w_s
    sp1 = max(a1, 0.0) + math.log1p(math.exp(-abs(a1)))
    sp2 = max(a2, 0.0) + math.log1p(math.exp(-abs(a2)))
    return krail * w_s * (sp1 - sp2)

@njit(fastmath=False)
def flange_stiffness(Y, delta, krail, w_s):
    """d(flange force)/dY [N/m] of :func:`flange_force`: ``krail`` outside the dead band (exact), or
    ``krail (sigma(a1) + sigma(a2))`` with the logistic ``sigma`` (the softplus's derivative)."""
    if w_s == 0.0:
        return krail if (Y > delta or Y < -delta) else 0.0
    a1 = (Y - delta) / w_s
    a2 = (-Y - delta) / w_s
    return krail * (_logistic(a1) + _logistic(a2))

@njit(fastmath=False)
def _logistic(a):
    if a >= 0.0:
        return 1.0 / (1.0 + math.exp(-a))
    e = math.exp(a)
    return e / (1.0 + e)

@njit(fastmath=False)
def rhs(x, V, A, Xi, Nz, GF, zidx, inv_m, flange_dofs, halfW, delta, krail, w_s, law, lp, out, xi, N, F, z,
        fg, work, buf, Q):
    n = x.shape[0]
    ndof = n // 2
    for i in range(ndof):  # dq/dt = qd (the identity block of A)
        out[i] = x[ndof + i]
    for i in range(ndof, n):
        acc = 0.0
        for j in range(n):
            acc += A[i, j] * x[j]
        out[i] = acc
    for wset in range(zidx.shape[0]):
        for k in range(8):
            z[k] = x[zidx[wset, k]]
        wheelset_forces(z, V, Xi, Nz, GF, halfW, law, lp, xi, N, F, fg, work, buf, Q)
        for r in range(4):
            a = zidx[wset, 4 + r]
            out[a] += Q[r] * inv_m[a - ndof]
    for k in range(flange_dofs.shape[0]):
        i = flange_dofs[k]
        out[ndof + i] -= flange_force(x[i], delta, krail, w_s) * inv_m[i]

@njit(fastmath=False)
def run(X0, T, nsteps, V0, rate, Vmin, A0, Ai, Al, Xi0, Xi1, Nz, GF, zidx, inv_m, flange_dofs, halfW, delta,
        krail, w_s, law, lp, iy, track, fg):
    runs, n = X0.shape
    h = T / nsteps
    out = X0.copy()
    peak = np.zeros(runs)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    xi = np.empty(6)
    N = np.empty(2)
    F = np.empty(6)
    z = np.empty(8)
    work = np.empty((7, fg[0].shape[0]))
    buf = np.empty(4)
    Q = np.empty(4)
    Aa = np.empty_like(A0)
    Ab = np.empty_like(A0)
    Ac = np.empty_like(A0)
    Xa = np.empty_like(Xi0)
    Xb = np.empty_like(Xi0)
    Xc = np.empty_like(Xi0)
    ramp = rate != 0.0
    at_speed(V0, A0, Ai, Al, Xi0, Xi1, Aa, Xa)
    at_speed(V0, A0, Ai, Al, Xi0, Xi1, Ab, Xb)
    at_speed(V0, A0, Ai, Al, Xi0, Xi1, Ac, Xc)
    for r in range(runs):
        x = out[r]
        pk = abs(x[iy])
        for s in range(nsteps):
            t = s * h
            Va = max(V0 - rate * t, Vmin)
            Vb = max(V0 - rate * (t + 0.5 * h), Vmin)
            Vc = max(V0 - rate * (t + h), Vmin)
            if ramp:
                at_speed(Va, A0, Ai, Al, Xi0, Xi1, Aa, Xa)
                at_speed(Vb, A0, Ai, Al, Xi0, Xi1, Ab, Xb)
                at_speed(Vc, A0, Ai, Al, Xi0, Xi1, Ac, Xc)
            rhs(x, Va, Aa, Xa, Nz, GF, zidx, inv_m, flange_dofs, halfW, delta, krail, w_s, law, lp,
                k1, xi, N, F, z, fg, work, buf, Q)
            for i in range(n):
                tmp[i] = x[i] + 0.5 * h * k1[i]
            rhs(tmp, Vb, Ab, Xb, Nz, GF, zidx, inv_m, flange_dofs, halfW, delta, krail, w_s, law,
                lp, k2, xi, N, F, z, fg, work, buf, Q)
            for i in range(n):
                tmp[i] = x[i] + 0.5 * h * k2[i]
            rhs(tmp, Vb, Ab, Xb, Nz, GF, zidx, inv_m, flange_dofs, halfW, delta, krail, w_s, law,
                lp, k3, xi, N, F, z, fg, work, buf, Q)
            for i in range(n):
                tmp[i] = x[i] + h * k3[i]
            rhs(tmp, Vc, Ac, Xc, Nz, GF, zidx, inv_m, flange_dofs, halfW, delta, krail, w_s, law,
                lp, k4, xi, N, F, z, fg, work, buf, Q)
            for i in range(n):
                x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if track:
                a = abs(x[iy])
                if a > pk:
                    pk = a
        peak[r] = pk
    return out, peak
