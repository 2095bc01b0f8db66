"""Compiled hot loops of the NSCD solver (numba, cached outside the package by :mod:`granfabric._numba`).

Every kernel takes the dimension ``d`` (2 or 3) as a runtime argument and
2D arrays of shape ``(n, d)`` / ``(n, rd)`` (``rd = 1`` in 2D, 3 in 3D), so
each kernel compiles to a single signature shared by disks and spheres.

Body convention (see :mod:`granfabric.nscd.solver`): contact ``k`` joins
body 1 = particle ``c1[k]`` and body 2 = particle ``c2[k]`` when
``c2[k] >= 0``, or wall ``-c2[k] - 1`` when ``c2[k] < 0``.  The impulse
``P[k]`` (a global vector) is exerted by body 1 on body 2.  The contact
normal ``n`` points from body 1 to body 2; the lever arms are ``r1 n`` on
body 1 and ``-r2 n`` on body 2.

One Gauss–Seidel kernel, :func:`gauss_seidel`, serves every path of the
solver: walls, the periodic cell (mean-flow offsets and the cell servo)
and the cohesive law (a per-contact shift of the normal impulse); a path's
extra terms are skipped or add exact zeros where they do not apply, so the
walled cohesionless solve is the same arithmetic as before they existed.
"""

from __future__ import annotations

import numpy as np

from .._numba import jit as njit

# indices of the convergence record returned by gauss_seidel
STAT_ITER = 0
STAT_CONVERGED = 1
STAT_MEAN_DVOR = 2
STAT_QUAD_DV = 3
STAT_QUAD_DVR = 4
STAT_MAXM_DV = 5
STAT_MAXM_DVR = 6
STAT_N_ACTIVE = 7
N_STATS = 8


@njit(cache=True)
def contact_geometry(d, c1, c2, x, r, wall_point, wall_normal, nrm, gap, r1, r2):
    """Normals, gaps and lever arms of candidate contacts (in place).

    Particle-particle: ``l = x2 - x1``, ``n = l/|l|``, ``g = |l| - R1 - R2``.
    Particle-wall (wall normal ``m`` into the sample through point ``p``):
    ``n = -m``, ``g = (x1 - p) . m - R1``.
    """
    for k in range(c1.shape[0]):
        i = c1[k]
        j = c2[k]
        if j >= 0:
            s = 0.0
            for a in range(d):
                la = x[j, a] - x[i, a]
                nrm[k, a] = la
                s += la * la
            s = np.sqrt(s)
            for a in range(d):
                nrm[k, a] /= s
            gap[k] = s - r[i] - r[j]
            r1[k] = r[i]
            r2[k] = r[j]
        else:
            w = -j - 1
            s = 0.0
            for a in range(d):
                nrm[k, a] = -wall_normal[w, a]
                s += (x[i, a] - wall_point[w, a]) * wall_normal[w, a]
            gap[k] = s - r[i]
            r1[k] = r[i]
            r2[k] = 0.0


@njit(cache=True)
def _apply_impulse(d, k, c1, c2, nrm, r1, r2, v, w, vw, im, ii, imw, wall_normal, dp, arm):
    """Add impulse ``dp`` to body 2 and ``-dp`` to body 1 (velocities in place)."""
    i = c1[k]
    j = c2[k]
    # body 1: arm r1 n, impulse -dp
    for a in range(d):
        v[i, a] -= im[i] * dp[a]
        arm[a] = r1[k] * nrm[k, a]
    if d == 2:
        w[i, 0] -= ii[i] * (arm[0] * dp[1] - arm[1] * dp[0])
    else:
        w[i, 0] -= ii[i] * (arm[1] * dp[2] - arm[2] * dp[1])
        w[i, 1] -= ii[i] * (arm[2] * dp[0] - arm[0] * dp[2])
        w[i, 2] -= ii[i] * (arm[0] * dp[1] - arm[1] * dp[0])
    if j >= 0:
        for a in range(d):
            v[j, a] += im[j] * dp[a]
            arm[a] = -r2[k] * nrm[k, a]
        if d == 2:
            w[j, 0] += ii[j] * (arm[0] * dp[1] - arm[1] * dp[0])
        else:
            w[j, 0] += ii[j] * (arm[1] * dp[2] - arm[2] * dp[1])
            w[j, 1] += ii[j] * (arm[2] * dp[0] - arm[0] * dp[2])
            w[j, 2] += ii[j] * (arm[0] * dp[1] - arm[1] * dp[0])
    else:
        wl = -j - 1
        s = 0.0
        for a in range(d):
            s += dp[a] * wall_normal[wl, a]
        vw[wl] += imw[wl] * s


@njit(cache=True)
def apply_all(d, c1, c2, nrm, r1, r2, v, w, vw, im, ii, imw, wall_normal, P):
    """Add every contact impulse ``P[k]`` to the body velocities (warm start)."""
    arm = np.empty(3)
    dp = np.empty(3)
    for k in range(c1.shape[0]):
        for a in range(d):
            dp[a] = P[k, a]
        _apply_impulse(d, k, c1, c2, nrm, r1, r2, v, w, vw, im, ii, imw, wall_normal, dp, arm)


@njit(cache=True)
def _accumulate(acc, wn_, wt_, pn_old, pn_new, dpt2, rt2, rdvt):
    """Add one contact's terms to the convergence sums ``acc``.

    The sums are [sum|dV|^2, sum|WR|^2, sum R.WR, sum|dV|^2|R|^2, sum R.dV,
    max|dV|^2, max|dV|^2|R|^2, N_active].
    """
    dpn = pn_new - pn_old
    rn = 0.5 * (pn_new + pn_old)
    dv2 = wn_ * wn_ * dpn * dpn + wt_ * wt_ * dpt2
    r2_ = rn * rn + rt2
    acc[0] += dv2
    acc[1] += wn_ * wn_ * rn * rn + wt_ * wt_ * rt2
    acc[2] += wn_ * rn * rn + wt_ * rt2
    acc[3] += dv2 * r2_
    acc[4] += wn_ * rn * dpn + wt_ * rdvt
    if dv2 > acc[5]:
        acc[5] = dv2
    if dv2 * r2_ > acc[6]:
        acc[6] = dv2 * r2_
    if pn_new > 0.0:
        acc[7] += 1.0


@njit(cache=True)
def _converged(acc, tol, norm, stats):
    """LMGC90 criteria from the sums of :func:`_accumulate`; fills ``stats``."""
    n_act = acc[7]
    stats[STAT_N_ACTIVE] = n_act
    if n_act == 0.0 or acc[2] <= 0.0:
        for q in range(STAT_MEAN_DVOR, STAT_MAXM_DVR + 1):
            stats[q] = 0.0
        return acc[0] == 0.0  # no force anywhere: converged iff nothing moved
    quad_wr = np.sqrt(acc[1] / n_act)
    mean_wrr = acc[2] / n_act
    mean_dvor = acc[4] / (acc[2] * tol)
    quad_dv = np.sqrt(acc[0] / n_act) / (quad_wr * tol)
    quad_dvr = np.sqrt(acc[3] / n_act) / (mean_wrr * tol)
    maxm_dv = np.sqrt(acc[5]) / (quad_wr * tol)
    maxm_dvr = np.sqrt(acc[6]) / (mean_wrr * tol)
    stats[STAT_MEAN_DVOR] = mean_dvor
    stats[STAT_QUAD_DV] = quad_dv
    stats[STAT_QUAD_DVR] = quad_dvr
    stats[STAT_MAXM_DV] = maxm_dv
    stats[STAT_MAXM_DVR] = maxm_dvr
    if norm == 0:
        return abs(mean_dvor) < 1.0 and quad_dv < 1.0 and quad_dvr < 1.0
    return abs(mean_dvor) < 1.0 and maxm_dv < 1.0 and maxm_dvr < 1.0


@njit(cache=True)
def _gs2(
    order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, wall_normal, relax, tol, min_iter,
    max_iter, check_every, norm, pc, cell, branch, L, imc, stats,
):  # fmt: skip
    """Gauss-Seidel sweeps in 2D (the local solve written out for speed; see :func:`gauss_seidel`)."""
    nc = c1.shape[0]
    iwnn = 1.0 / wnn  # the local solve multiplies by the reciprocals of the diagonal blocks
    iwtt = 1.0 / wtt
    acc = np.zeros(8)
    # the cell's velocity gradient, held in scalars during the sweeps (servo on the diagonal only)
    l00 = L[0, 0]
    l01 = L[0, 1]
    l10 = L[1, 0]
    l11 = L[1, 1]
    m00 = imc[0, 0]
    m11 = imc[1, 1]
    lx = 0.0
    ly = 0.0
    it = 0
    done = False
    while it < max_iter and not done:
        it += 1
        check = (it % check_every == 0) and it >= min_iter
        acc[:] = 0.0
        for kk in range(nc):
            k = order[kk]
            i = c1[k]
            j = c2[k]
            nx = nrm[k, 0]
            ny = nrm[k, 1]
            a1 = r1[k]
            a2 = r2[k]
            # u = v2 - r2 w2 t - v1 - r1 w1 t (+ L l in a cell)
            ux = -v[i, 0]
            uy = -v[i, 1]
            ut_rot = -a1 * w[i, 0]
            if j >= 0:
                ux += v[j, 0]
                uy += v[j, 1]
                ut_rot -= a2 * w[j, 0]
            else:
                wl = -j - 1
                ux += vw[wl] * wall_normal[wl, 0]
                uy += vw[wl] * wall_normal[wl, 1]
            if cell:
                lx = branch[k, 0]
                ly = branch[k, 1]
                ux += l00 * lx
                ux += l01 * ly
                uy += l10 * lx
                uy += l11 * ly
            px = P[k, 0]
            py = P[k, 1]
            pn_old = px * nx + py * ny
            pt_old = py * nx - px * ny
            # P_N = -b_N / W_NN and P_T = -b_T / W_TT with b = U - W_kk P_k (+ goff n), by the reciprocals
            pck = pc[k]
            pn = pn_old - (ux * nx + uy * ny + goff[k]) * iwnn[k]
            lo = 0.0 - pck
            if pn < lo:
                pn = lo
            pt = pt_old - (uy * nx - ux * ny + ut_rot) * iwtt[k]
            lim = mu[k] * (pn + pck)
            if pt > lim:
                pt = lim
            elif pt < -lim:
                pt = -lim
            pn = relax * pn + (1.0 - relax) * pn_old
            pt = relax * pt + (1.0 - relax) * pt_old
            dpn = pn - pn_old
            dpt = pt - pt_old
            dx = dpn * nx - dpt * ny
            dy = dpn * ny + dpt * nx
            P[k, 0] = px + dx
            P[k, 1] = py + dy
            v[i, 0] -= im[i] * dx
            v[i, 1] -= im[i] * dy
            w[i, 0] -= ii[i] * a1 * dpt
            if j >= 0:
                v[j, 0] += im[j] * dx
                v[j, 1] += im[j] * dy
                w[j, 0] -= ii[j] * a2 * dpt
            else:
                wl = -j - 1
                vw[wl] += imw[wl] * (dx * wall_normal[wl, 0] + dy * wall_normal[wl, 1])
            if cell:
                l00 += m00 * dx * lx
                l11 += m11 * dy * ly
            if check:
                rt = 0.5 * (pt + pt_old)
                _accumulate(acc, wnn[k], wtt[k], pn_old, pn, dpt * dpt, rt * rt, rt * dpt)
                if pn < 0.0:
                    acc[7] += 1.0  # a tensile (cohesive) contact carries force too
        if check:
            stats[STAT_ITER] = it
            if _converged(acc, tol, norm, stats):
                stats[STAT_CONVERGED] = 1.0
                done = True
    stats[STAT_ITER] = it
    if cell:
        L[0, 0] = l00
        L[1, 1] = l11


@njit(cache=True)
def _gs3(
    order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, wall_normal, relax, tol, min_iter,
    max_iter, check_every, norm, pc, cell, branch, L, imc, stats,
):  # fmt: skip
    """Gauss-Seidel sweeps in 3D (the local solve written out for speed; see :func:`gauss_seidel`)."""
    nc = c1.shape[0]
    iwnn = 1.0 / wnn  # the local solve multiplies by the reciprocals of the diagonal blocks
    iwtt = 1.0 / wtt
    acc = np.zeros(8)
    l00, l01, l02 = L[0, 0], L[0, 1], L[0, 2]
    l10, l11, l12 = L[1, 0], L[1, 1], L[1, 2]
    l20, l21, l22 = L[2, 0], L[2, 1], L[2, 2]
    m00, m11, m22 = imc[0, 0], imc[1, 1], imc[2, 2]
    lx = 0.0
    ly = 0.0
    lz = 0.0
    it = 0
    done = False
    while it < max_iter and not done:
        it += 1
        check = (it % check_every == 0) and it >= min_iter
        acc[:] = 0.0
        for kk in range(nc):
            k = order[kk]
            i = c1[k]
            j = c2[k]
            nx = nrm[k, 0]
            ny = nrm[k, 1]
            nz = nrm[k, 2]
            a1 = r1[k]
            a2 = r2[k]
            # u = v2 - r2 (w2 x n) - v1 - r1 (w1 x n) (+ L l in a cell)
            wx = w[i, 0]
            wy = w[i, 1]
            wz = w[i, 2]
            ux = -v[i, 0] - a1 * (wy * nz - wz * ny)
            uy = -v[i, 1] - a1 * (wz * nx - wx * nz)
            uz = -v[i, 2] - a1 * (wx * ny - wy * nx)
            if j >= 0:
                wx = w[j, 0]
                wy = w[j, 1]
                wz = w[j, 2]
                sx = v[j, 0] - a2 * (wy * nz - wz * ny)
                sy = v[j, 1] - a2 * (wz * nx - wx * nz)
                sz = v[j, 2] - a2 * (wx * ny - wy * nx)
                if cell:
                    lx = branch[k, 0]
                    ly = branch[k, 1]
                    lz = branch[k, 2]
                    sx = sx + l00 * lx + l01 * ly + l02 * lz
                    sy = sy + l10 * lx + l11 * ly + l12 * lz
                    sz = sz + l20 * lx + l21 * ly + l22 * lz
                ux += sx
                uy += sy
                uz += sz
            else:
                wl = -j - 1
                ux += vw[wl] * wall_normal[wl, 0]
                uy += vw[wl] * wall_normal[wl, 1]
                uz += vw[wl] * wall_normal[wl, 2]
            px = P[k, 0]
            py = P[k, 1]
            pz = P[k, 2]
            pn_old = px * nx + py * ny + pz * nz
            ptx = px - pn_old * nx
            pty = py - pn_old * ny
            ptz = pz - pn_old * nz
            un = ux * nx + uy * ny + uz * nz
            # P_T = -b_T / W_TT and P_N = -b_N / W_NN with b = U - W_kk P_k (+ goff n), by the reciprocals
            iw = iwtt[k]
            tx = ptx - (ux - un * nx) * iw
            ty = pty - (uy - un * ny) * iw
            tz = ptz - (uz - un * nz) * iw
            pck = pc[k]
            pn = pn_old - (un + goff[k]) * iwnn[k]
            lo = 0.0 - pck
            if pn < lo:
                pn = lo
            lim = mu[k] * (pn + pck)
            s2 = tx * tx + ty * ty + tz * tz
            if s2 > lim * lim:
                sc = lim / np.sqrt(s2)
                tx *= sc
                ty *= sc
                tz *= sc
            pn = relax * pn + (1.0 - relax) * pn_old
            tx = relax * tx + (1.0 - relax) * ptx
            ty = relax * ty + (1.0 - relax) * pty
            tz = relax * tz + (1.0 - relax) * ptz
            dpn = pn - pn_old
            dtx = tx - ptx
            dty = ty - pty
            dtz = tz - ptz
            dx = dpn * nx + dtx
            dy = dpn * ny + dty
            dz = dpn * nz + dtz
            P[k, 0] = px + dx
            P[k, 1] = py + dy
            P[k, 2] = pz + dz
            # n x dP (normal part drops out)
            cx = ny * dz - nz * dy
            cy = nz * dx - nx * dz
            cz = nx * dy - ny * dx
            v[i, 0] -= im[i] * dx
            v[i, 1] -= im[i] * dy
            v[i, 2] -= im[i] * dz
            f = ii[i] * a1
            w[i, 0] -= f * cx
            w[i, 1] -= f * cy
            w[i, 2] -= f * cz
            if j >= 0:
                v[j, 0] += im[j] * dx
                v[j, 1] += im[j] * dy
                v[j, 2] += im[j] * dz
                f = ii[j] * a2
                w[j, 0] -= f * cx
                w[j, 1] -= f * cy
                w[j, 2] -= f * cz
            else:
                wl = -j - 1
                vw[wl] += imw[wl] * (dx * wall_normal[wl, 0] + dy * wall_normal[wl, 1] + dz * wall_normal[wl, 2])
            if cell:
                l00 += m00 * dx * lx
                l11 += m11 * dy * ly
                l22 += m22 * dz * lz
            if check:
                rx = 0.5 * (tx + ptx)
                ry = 0.5 * (ty + pty)
                rz = 0.5 * (tz + ptz)
                _accumulate(
                    acc, wnn[k], wtt[k], pn_old, pn, dtx * dtx + dty * dty + dtz * dtz, rx * rx + ry * ry + rz * rz,
                    rx * dtx + ry * dty + rz * dtz,
                )  # fmt: skip
                if pn < 0.0:
                    acc[7] += 1.0  # a tensile (cohesive) contact carries force too
        if check:
            stats[STAT_ITER] = it
            if _converged(acc, tol, norm, stats):
                stats[STAT_CONVERGED] = 1.0
                done = True
    stats[STAT_ITER] = it
    if cell:
        L[0, 0] = l00
        L[1, 1] = l11
        L[2, 2] = l22


@njit(cache=True)
def gauss_seidel(
    d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, wall_normal, relax, tol, min_iter,
    max_iter, check_every, norm, pc, cell, branch, L, imc,
):  # fmt: skip
    r"""Non-linear Gauss-Seidel over contacts with the exact diagonal local solve: every law and cell of the solver.

    The one sweep of the solver (NLGS), for walls, a periodic cell and the
    cohesive law alike.

    **Local solve.**  For contact ``k`` with ``b = U_k - W_kk P_k + goff_k n``
    (``U_k`` the current relative velocity, which already contains
    ``W_kk P_k``) and the cohesion impulse ``P_c = pc[k] >= 0``:
    ``P_N = max(-P_c, -b_N / W_NN)``, ``P_T = -b_T / W_TT`` projected on the
    disk ``|P_T| <= mu (P_N + P_c)``, then
    ``P <- relax P_new + (1 - relax) P_old``.  With ``P_c = 0`` this is the
    plain Signorini-Coulomb law exactly (``P_N = max(0, .)``, the same
    operations); with ``P_c = h f_c > 0`` it is the cohesive law of
    :mod:`granfabric.nscd.laws` (LMGC90's IQS_WET_DS_CLB: Signorini and
    Coulomb act on the shifted impulse ``P_N + P_c``), exact for the
    diagonal block of a disk or sphere contact.

    **Periodic cell** (``cell`` True; particle-particle contacts only, see
    :mod:`granfabric.nscd.cell`).  The relative velocity includes the mean
    flow ``L l_k`` (``L`` the cell's velocity gradient, shape (d, d), and
    ``l_k = branch[k]`` the branch vector through the image), and the
    servoed normal components ``L[a, a]`` (where ``imc[a, a] = 1/M > 0``;
    ``imc`` zero where ``L`` is prescribed) are unknowns updated with every
    impulse change, ``L[a, a] += imc[a, a] dP_a l_a``, as a force-controlled
    wall is; they are written back into ``L``.  The local solve keeps the
    particles' diagonal blocks only: the cell's share of the block,
    ``l_a^2 / M``, is of relative order ``I_c / P`` and left to the
    iteration.  With ``cell`` False, ``branch``, ``L`` and ``imc`` are not
    read beyond their first (d, d) entries (pass zeros).

    **Convergence** (LMGC90 ``nlgs`` check, on sweeps that are multiples of
    ``check_every``): with ``dV = W dP``, ``R = (P_new + P_old)/2``,
    ``WR = W R`` and ``N`` the number of force-carrying contacts
    (``P_N != 0``: tensile contacts count),
    ``QuadWR = sqrt(sum |WR|^2 / N)``,
    ``QuadDV = sqrt(sum |dV|^2 / N) / (QuadWR tol)``,
    ``MeanWRR = sum R.WR / N``,
    ``QuadDVR = sqrt(sum |dV|^2 |R|^2 / N) / (MeanWRR tol)``,
    ``MeanDVoR = sum R.dV / (sum R.WR tol)``; "Quad" (``norm=0``) needs
    ``|MeanDVoR|, QuadDV, QuadDVR < 1``; "Maxm" (``norm=1``) uses
    ``MaxmDV = max|dV| / (QuadWR tol)`` and
    ``MaxmDVR = max(|dV||R|) / (MeanWRR tol)`` instead of the Quad norms.

    Returns an array of ``N_STATS`` floats (see the ``STAT_*`` indices).
    """
    stats = np.zeros(N_STATS)
    if c1.shape[0] == 0:
        stats[STAT_CONVERGED] = 1.0
        return stats
    if d == 2:
        _gs2(
            order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, wall_normal, relax, tol,
            min_iter, max_iter, check_every, norm, pc, cell, branch, L, imc, stats,
        )  # fmt: skip
    else:
        _gs3(
            order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, wall_normal, relax, tol,
            min_iter, max_iter, check_every, norm, pc, cell, branch, L, imc, stats,
        )  # fmt: skip
    return stats


@njit(cache=True)
def apply_cell_servo(d, P, branch, L, imc):
    """Add the impulses ``P`` to the servoed ``L[a, a]`` of a cell (warm start): ``L[a, a] += imc[a, a] P_a l_a``."""
    for k in range(P.shape[0]):
        for a in range(d):
            L[a, a] += imc[a, a] * P[k, a] * branch[k, a]
