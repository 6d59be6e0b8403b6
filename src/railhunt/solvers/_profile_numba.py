"""numba kernel of :mod:`railhunt.solvers.profile_rk4`: RK4 of a vehicle on its profile contact tables.

The arithmetic of :class:`railhunt.wheel_rail.profile_contact.forces.ProfileContact` (the numpy path it is
tested against to 1e-12), one contact at a time; the creep laws of :mod:`railhunt.wheel_rail.creep_laws` per
contact on its own coefficients and ellipse (:func:`railhunt.solvers._creep_numba.contact_forces`, which the
cone's kernel shares; Shen-Hedrick-Elkins is written out in :func:`one_run`'s loop, as the rest of its
right-hand side is). Module-level functions with railhunt's cached ``njit``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .._jit import njit

from ._creep_numba import contact_forces

__all__ = ["run", "run_parallel", "one_run"]


@njit(fastmath=False, error_model="numpy")
def contact_law(law, xx, yy, sp, Nn, V, f11, f12, f22, f33, a, b, lp, fg, work, buf, F):
    """``(F_x, F_y, M_z)`` of one contact into ``F[0:3]`` (lp: mu, kA, kS, A, B), on its own coefficients and
    ellipse (:func:`~railhunt.solvers._creep_numba.contact_forces`; FASTSIM's flexibilities from them)."""
    K_S = 1.0 + 6.3 * (1.0 - math.exp(-a / b)) if law == 2 else 0.0
    if law == 3:
        l1 = 8.0 * a * a * b / (3.0 * f33)
        l2 = 8.0 * a * a * b / (3.0 * f11)
        l3 = math.pi * a ** 3 * b / (4.0 * f12)
    else:
        l1 = l2 = l3 = 0.0
    contact_forces(law, xx, yy, sp, Nn, V, f11, f12, f22, f33, a, b, K_S, l1, l2, l3, lp[0], lp[1], lp[2], lp[3],
                   lp[4], fg, work, buf, F)


@njit(fastmath=False, error_model="numpy")
def one_run(x, T, nsteps, V0, rate, Vmin, A0, Ai, Al, los, inv_m, tab, cells, pose, sigma, con, law, lp, iy, fg,
            trk, k0, record, rec, stop):
    """RK4 of one run from ``x`` (overwritten with its end state); the arguments as :func:`run`, ``stop`` its
    three numbers (left at -1 unless it derails), ``record`` and ``rec`` its recorded steps (empty: none).
    Returns the peak ``|x[iy]|``. Its scratch arrays are its own: runs go on in parallel (:func:`run_parallel`).

    The stages' right-hand side is written out here, not called (a call per wheelset would count references to
    every array it takes, a third of the time).
    """
    n = x.shape[0]
    ndof = n // 2
    nw = los.shape[0]
    nc = sigma.shape[0]
    h = T / nsteps
    K = np.empty((4, n))
    xs = np.empty(n)
    work = np.empty((7, fg[0].shape[0]))
    buf = np.empty(4)
    F = np.empty(3)
    scr = np.empty((nc, 15))
    Ast = np.empty((3,) + A0.shape)
    ramp = rate != 0.0
    y0 = tab[0]
    hy = tab[1]
    ih = 1.0 / hy
    ncell = int(tab[2]) - 1
    ymax = tab[3]
    delta0, Ktz, Ctz, W, ir0 = con[0], con[1], con[2], con[3], con[4]
    tracked = trk.shape[0] > 1
    cstage = (0.0, 0.5, 0.5, 1.0)
    for q in range(3):
        iv = 1.0 / V0
        for j in range(A0.shape[0]):
            for r_ in range(A0.shape[1]):
                Ast[q, j, r_] = A0[j, r_] + Ai[j, r_] * iv + Al[j, r_] * V0
    pk = abs(x[iy])
    nr = 0
    for s in range(nsteps):
        t = s * h
        bad = -1
        ks = 0
        for stage in range(4):
            cst = cstage[stage]
            V = max(V0 - rate * (t + cst * h), Vmin)
            q = 0 if stage == 0 else (1 if stage < 3 else 2)
            if ramp:
                iv = 1.0 / V
                for j in range(A0.shape[0]):
                    for r_ in range(A0.shape[1]):
                        Ast[q, j, r_] = A0[j, r_] + Ai[j, r_] * iv + Al[j, r_] * V
            if stage == 0:
                for i in range(n):
                    xs[i] = x[i]
            else:
                for i in range(n):
                    xs[i] = x[i] + cst * h * K[stage - 1, i]
            ks = (k0 + 2 * s + (0 if stage == 0 else (1 if stage < 3 else 2))) if tracked else 0
            # the suspension, masses and gyroscopic moments
            for i in range(ndof):
                K[stage, i] = xs[ndof + i]
                K[stage, ndof + i] = 0.0
            for j in range(n):
                xj = xs[j]
                if xj != 0.0:
                    for r_ in range(ndof):
                        K[stage, ndof + r_] += Ast[q, j, r_] * xj
            iV = 1.0 / V
            # the wheel-rail forces of every wheelset (ProfileContact.forces)
            for w in range(nw):
                lo = los[w]
                Y = xs[lo] - trk[ks, w, 0]
                if not abs(Y) <= ymax:
                    bad = w
                    break
                psi = xs[lo + 1] - trk[ks, w, 1]
                Z = xs[lo + 2]
                ph = xs[lo + 3]
                Yd = xs[ndof + lo] - V * trk[ks, w, 1]
                psid = xs[ndof + lo + 1] - V * trk[ks, w, 2]
                Zd = xs[ndof + lo + 2]
                phid = xs[ndof + lo + 3]
                i = int(math.floor((Y - y0) / hy))  # as the numpy path (at a node: the same cell)
                if i < 0:
                    i = 0
                elif i > ncell - 1:
                    i = ncell - 1
                d = Y - (y0 + hy * i)
                u = d * ih
                u2 = u * u
                b00 = 2 * u2 * u - 3 * u2 + 1
                b10 = u2 * u - 2 * u2 + u
                b01 = -2 * u2 * u + 3 * u2
                b11 = u2 * u - u2
                c00 = (6 * u2 - 6 * u) * ih
                c10 = (3 * u2 - 4 * u + 1) * ih
                c01 = (6 * u - 6 * u2) * ih
                c11 = (3 * u2 - 2 * u) * ih
                phr = b00 * pose[i, 0] + b10 * pose[i, 1] + b01 * pose[i, 2] + b11 * pose[i, 3]
                dphr = c00 * pose[i, 0] + c10 * pose[i, 1] + c01 * pose[i, 2] + c11 * pose[i, 3]
                dev = ph - phr
                hpsi2 = 0.5 * psi * psi
                QY = 0.0
                Qpsi = 0.0
                QZ = 0.0
                Qphi = 0.0
                nheavy = 0
                for k in range(nc):
                    # a bound first: the least gap the cell allows rules out most contacts that do not touch
                    if cells[i, k, 22] + Z - cells[i, k, 23] * abs(dev) - hpsi2 * cells[i, k, 24] >= delta0:
                        continue
                    sg = sigma[k]
                    yc = cells[i, k, 0] + cells[i, k, 3] * d
                    rc = cells[i, k, 1] + cells[i, k, 4] * d
                    tg = cells[i, k, 2] + cells[i, k, 5] * d
                    L = yc - sg * rc * tg
                    M = sg * tg * L
                    g = (b00 * cells[i, k, 6] + b10 * cells[i, k, 7] + b01 * cells[i, k, 8] + b11 * cells[i, k, 9]
                         + Z + L * dev + hpsi2 * M)
                    if not delta0 - g > 0.0:
                        continue
                    dL = cells[i, k, 3] - sg * (cells[i, k, 4] * tg + rc * cells[i, k, 5])
                    dM = sg * (cells[i, k, 5] * L + tg * dL)
                    gY = (c00 * cells[i, k, 6] + c10 * cells[i, k, 7] + c01 * cells[i, k, 8] + c11 * cells[i, k, 9]
                          - L * dphr + dL * dev + hpsi2 * dM)
                    gpsi = psi * M
                    N = Ktz * (delta0 - g) - Ctz * (gY * Yd + gpsi * psid + Zd + L * phid)
                    if not N > 0.0:
                        continue
                    QY += N * gY
                    Qpsi += N * gpsi
                    QZ += N
                    Qphi += N * L
                    sec = math.sqrt(1.0 + tg * tg)
                    cs = 1.0 / sec
                    sn = tg * cs
                    Nn = N * sec
                    xx = (1.0 - rc * ir0) - psid * yc * iV
                    yy = (cs * (Yd + rc * phid) + sg * sn * (Zd + yc * phid)) * iV - (rc * ir0) * psi * sec
                    spn = -sg * sn * ir0 + psid * cs * iV
                    c13 = np.cbrt(Nn)
                    c23 = c13 * c13
                    f11 = (cells[i, k, 12] + cells[i, k, 18] * d) * c23
                    f12 = (cells[i, k, 13] + cells[i, k, 19] * d) * Nn
                    f22 = (cells[i, k, 14] + cells[i, k, 20] * d) * Nn * c13
                    f33 = (cells[i, k, 15] + cells[i, k, 21] * d) * c23
                    Fx = -f33 * xx
                    Fy = -f11 * yy - f12 * spn
                    Mz = f12 * yy - f22 * spn
                    if law == 1:  # Shen-Hedrick-Elkins: forces and moment times the ratio of the resultant
                        mres = math.sqrt(Fx * Fx + Fy * Fy)
                        limit = lp[0] * Nn
                        if limit <= 0.0:
                            ratio = 0.0
                        else:
                            beta = mres / limit
                            ratio = 1.0 - beta / 3.0 + beta * beta / 27.0 if beta <= 3.0 else 1.0 / beta
                        Fx = ratio * Fx
                        Fy = ratio * Fy
                        Mz = ratio * Mz
                    elif law >= 2:  # the laws with a call: after this loop
                        m_ = nheavy
                        scr[m_, 0] = xx
                        scr[m_, 1] = yy
                        scr[m_, 2] = spn
                        scr[m_, 3] = Nn
                        scr[m_, 4] = f11
                        scr[m_, 5] = f12
                        scr[m_, 6] = f22
                        scr[m_, 7] = f33
                        scr[m_, 8] = (cells[i, k, 10] + cells[i, k, 16] * d) * c13
                        scr[m_, 9] = (cells[i, k, 11] + cells[i, k, 17] * d) * c13
                        scr[m_, 10] = cs
                        scr[m_, 11] = sg * sn
                        scr[m_, 12] = yc
                        scr[m_, 13] = rc
                        scr[m_, 14] = L
                        nheavy += 1
                        continue
                    Fyw = Fy * cs
                    Fzw = sg * sn * Fy
                    QY += Fyw
                    QZ += Fzw
                    Qphi += yc * Fzw + rc * Fyw
                    Qpsi += -psi * L * Fyw - yc * Fx + Mz * cs
                for m_ in range(nheavy):
                    contact_law(law, scr[m_, 0], scr[m_, 1], scr[m_, 2], scr[m_, 3], V, scr[m_, 4], scr[m_, 5],
                                scr[m_, 6], scr[m_, 7], scr[m_, 8], scr[m_, 9], lp, fg, work, buf, F)
                    cs = scr[m_, 10]
                    Fyw = F[1] * cs
                    Fzw = scr[m_, 11] * F[1]
                    yc = scr[m_, 12]
                    QY += Fyw
                    QZ += Fzw
                    Qphi += yc * Fzw + scr[m_, 13] * Fyw
                    Qpsi += -psi * scr[m_, 14] * Fyw - yc * F[0] + F[2] * cs
                K[stage, ndof + lo] += QY * inv_m[lo]
                K[stage, ndof + lo + 1] += Qpsi * inv_m[lo + 1]
                K[stage, ndof + lo + 2] += (QZ - W) * inv_m[lo + 2]
                K[stage, ndof + lo + 3] += Qphi * inv_m[lo + 3]
            if bad >= 0:
                break
        if bad >= 0:  # the stage beyond the tables: its wheelset, the step's time, its Y relative to the rails
            stop[0] = bad
            stop[1] = t
            stop[2] = xs[los[bad]] - trk[ks, bad, 0]
            break
        for i in range(n):
            x[i] = x[i] + h / 6.0 * (K[0, i] + 2.0 * K[1, i] + 2.0 * K[2, i] + K[3, i])
        a = abs(x[iy])
        if a > pk:
            pk = a
        if nr < record.shape[0] and record[nr] == s + 1:
            for i in range(n):
                rec[nr, i] = x[i]
            nr += 1
    return pk


@njit(fastmath=False, error_model="numpy")
def run(X0, T, nsteps, V0, rate, Vmin, A0, Ai, Al, los, inv_m, tab, cells, pose, sigma, con, law, lp, iy, fg, trk,
        k0, record, rec):
    """RK4 of every row of ``X0`` over ``T`` in ``nsteps`` steps at ``V(t) = max(V0 - rate t, Vmin)``.

    ``A0, Ai, Al`` (2 n_dof, n_dof): the rate rows of ``A(V) = A0 + Ai / V + Al V`` without the wheel-rail forces,
    transposed; ``los``: each wheelset's first coordinate; tab: y0, step, n, y_max; con: delta0, K_tz, C_tz, W,
    1 / r0; ``cells`` (n - 1, n_contacts, 25) per cell and contact: y_c, r_c, tan_gamma at the left node and their
    slopes, ``H_i, h H'_i, H_i+1, h H'_i+1``, the six patch columns at the left node and their slopes, and bounds
    on the cell (the least ``H``, the largest ``|L|`` and ``|M|``); ``pose`` (n - 1, 4): ``phi_i, h phi'_i,
    phi_i+1, h phi'_i+1``; ``trk`` (samples, n_wheelsets, 3): the rails' lateral position and its first two
    derivatives in the distance at every half step from sample ``k0`` (one sample of zeros: perfect track; the
    contact takes the coordinates relative to the rails, ``Y - y``, ``psi - y'``, ``Y' - V y'``, ``psi' - V y''``);
    ``record``: steps after which run 0's state goes into ``rec``.

    Each run is :func:`one_run`. Returns ``(X, peak, stop)``: end states, the peak ``|x[iy]|``
    of each run, and per run ``(wheelset, t, Y)`` of a derailment (wheelset -1: none; the run is left at the
    start of that step).
    """
    runs = X0.shape[0]
    out = X0.copy()
    peak = np.zeros(runs)
    stop = np.full((runs, 3), -1.0)
    none = np.zeros(0, np.int64)
    for r in range(runs):
        peak[r] = one_run(out[r], T, nsteps, V0, rate, Vmin, A0, Ai, Al, los, inv_m, tab, cells, pose, sigma, con,
                          law, lp, iy, fg, trk, k0, record if r == 0 else none, rec, stop[r])
    return out, peak, stop


@njit(fastmath=False, error_model="numpy", parallel=True)
def run_parallel(X0, T, nsteps, V0, rate, Vmin, A0, Ai, Al, los, inv_m, tab, cells, pose, sigma, con, law, lp, iy, fg,
                 trk, k0, record, rec):
    """:func:`run` with the runs shared among numba's threads (``prange``): each run's arithmetic is that of
    :func:`one_run`, in the same order, so the end states are those of :func:`run` bit for bit."""
    runs = X0.shape[0]
    out = X0.copy()
    peak = np.zeros(runs)
    stop = np.full((runs, 3), -1.0)
    none = np.zeros(0, np.int64)
    for r in prange(runs):
        peak[r] = one_run(out[r], T, nsteps, V0, rate, Vmin, A0, Ai, Al, los, inv_m, tab, cells, pose, sigma, con,
                          law, lp, iy, fg, trk, k0, record if r == 0 else none, rec, stop[r])
    return out, peak, stop
