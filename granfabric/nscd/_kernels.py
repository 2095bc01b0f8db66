"""Compiled hot loops of the NSCD solver (numba, ``cache=True``).

Every kernel takes the dimension ``d`` (2 or 3) as a runtime argument and
2D arrays of shape ``(n, d)`` / ``(n, rd)`` (``rd = 1`` in 2D, 3 in 3D), so
each kernel compiles to a single signature shared by disks and spheres.

Body convention (see :mod:`granfabric.nscd.solver`): contact ``k`` joins
body 1 = particle ``c1[k]`` and body 2 = particle ``c2[k]`` when
``c2[k] >= 0``, or wall ``-c2[k] - 1`` when ``c2[k] < 0``.  The impulse
``P[k]`` (a global vector) is exerted by body 1 on body 2.  The contact
normal ``n`` points from body 1 to body 2; the lever arms are ``r1 n`` on
body 1 and ``-r2 n`` on body 2.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
def _cross_into(d, w, b, a, out):
    """``out = w[b] x a`` (2D: ``w`` scalar, result ``w (-a_y, a_x)``)."""
    if d == 2:
        out[0] = -w[b, 0] * a[1]
        out[1] = w[b, 0] * a[0]
    else:
        out[0] = w[b, 1] * a[2] - w[b, 2] * a[1]
        out[1] = w[b, 2] * a[0] - w[b, 0] * a[2]
        out[2] = w[b, 0] * a[1] - w[b, 1] * a[0]


@njit(cache=True)
def _relative_velocity(d, k, c1, c2, nrm, r1, r2, v, w, vw, wall_normal, u, arm, tmp):
    """``u`` = velocity of body 2 minus velocity of body 1 at the contact point."""
    i = c1[k]
    j = c2[k]
    for a in range(d):
        arm[a] = r1[k] * nrm[k, a]
    _cross_into(d, w, i, arm, tmp)
    for a in range(d):
        u[a] = -(v[i, a] + tmp[a])
    if j >= 0:
        for a in range(d):
            arm[a] = -r2[k] * nrm[k, a]
        _cross_into(d, w, j, arm, tmp)
        for a in range(d):
            u[a] += v[j, a] + tmp[a]
    else:
        wl = -j - 1
        for a in range(d):
            u[a] += vw[wl] * wall_normal[wl, a]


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
def gauss_seidel(
    d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P,
    v, w, vw, im, ii, imw, wall_normal,
    relax, tol, min_iter, max_iter, check_every, norm,
):
    """Non-linear Gauss-Seidel over contacts with the exact diagonal local solve.

    For contact ``k`` with ``b = U_k - W_kk P_k + goff_k n`` (``U_k`` the
    current relative velocity, which already contains ``W_kk P_k``):
    ``P_N = max(0, -b_N / W_NN)``, ``P_T = -b_T / W_TT`` projected on the
    disk ``|P_T| <= mu P_N``, then ``P <- relax P_new + (1 - relax) P_old``.

    Convergence (LMGC90 ``nlgs`` check, on sweeps that are multiples of
    ``check_every``): with ``dV = W dP``, ``R = (P_new + P_old)/2``,
    ``WR = W R`` and ``N`` the number of force-carrying contacts,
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
    nc = c1.shape[0]
    stats = np.zeros(N_STATS)
    u = np.empty(3)
    arm = np.empty(3)
    tmp = np.empty(3)
    pt = np.empty(3)
    dp = np.empty(3)
    if nc == 0:
        stats[STAT_CONVERGED] = 1.0
        return stats
    it = 0
    while it < max_iter:
        it += 1
        check = (it % check_every == 0) and it >= min_iter
        s_dv2 = 0.0
        s_wr2 = 0.0
        s_rwr = 0.0
        s_dv2r2 = 0.0
        s_rdv = 0.0
        m_dv = 0.0
        m_dvr = 0.0
        n_act = 0
        for kk in range(nc):
            k = order[kk]
            _relative_velocity(d, k, c1, c2, nrm, r1, r2, v, w, vw, wall_normal, u, arm, tmp)
            # old impulse in the local frame
            pn_old = 0.0
            for a in range(d):
                pn_old += P[k, a] * nrm[k, a]
            bn = goff[k]
            for a in range(d):
                bn += u[a] * nrm[k, a]
            bn -= wnn[k] * pn_old
            pn = -bn / wnn[k]
            if pn < 0.0:
                pn = 0.0
            # tangential: b_T = u_T - W_TT P_T,old
            ut_n = 0.0
            for a in range(d):
                ut_n += u[a] * nrm[k, a]
            s2 = 0.0
            for a in range(d):
                pto = P[k, a] - pn_old * nrm[k, a]
                bt = (u[a] - ut_n * nrm[k, a]) - wtt[k] * pto
                pt[a] = -bt / wtt[k]
                s2 += pt[a] * pt[a]
            lim = mu[k] * pn
            if s2 > lim * lim:
                sc = lim / np.sqrt(s2) if s2 > 0.0 else 0.0
                for a in range(d):
                    pt[a] *= sc
            # new global impulse, relaxed
            dpn = 0.0
            dpt2 = 0.0
            rn = 0.0
            rt2 = 0.0
            rdvt = 0.0
            for a in range(d):
                pnew = pn * nrm[k, a] + pt[a]
                pnew = relax * pnew + (1.0 - relax) * P[k, a]
                dp[a] = pnew - P[k, a]
                P[k, a] = pnew
            if check:
                pn_new = 0.0
                for a in range(d):
                    pn_new += P[k, a] * nrm[k, a]
                dpn = pn_new - pn_old
                rn = 0.5 * (pn_new + pn_old)
                for a in range(d):
                    dta = dp[a] - dpn * nrm[k, a]
                    rta = 0.5 * (P[k, a] - pn_new * nrm[k, a] + P[k, a] - dp[a] - pn_old * nrm[k, a])
                    dpt2 += dta * dta
                    rt2 += rta * rta
                    rdvt += rta * dta
                dv2 = wnn[k] * wnn[k] * dpn * dpn + wtt[k] * wtt[k] * dpt2
                r2_ = rn * rn + rt2
                s_dv2 += dv2
                s_wr2 += wnn[k] * wnn[k] * rn * rn + wtt[k] * wtt[k] * rt2
                s_rwr += wnn[k] * rn * rn + wtt[k] * rt2
                s_dv2r2 += dv2 * r2_
                s_rdv += wnn[k] * rn * dpn + wtt[k] * rdvt
                if dv2 > m_dv:
                    m_dv = dv2
                if dv2 * r2_ > m_dvr:
                    m_dvr = dv2 * r2_
                if pn_new > 0.0:
                    n_act += 1
            _apply_impulse(d, k, c1, c2, nrm, r1, r2, v, w, vw, im, ii, imw, wall_normal, dp, arm)
        if check:
            stats[STAT_ITER] = it
            stats[STAT_N_ACTIVE] = n_act
            if n_act == 0 or s_rwr <= 0.0:
                # no force anywhere: converged iff nothing moved
                stats[STAT_MEAN_DVOR] = 0.0
                stats[STAT_QUAD_DV] = 0.0
                stats[STAT_QUAD_DVR] = 0.0
                stats[STAT_MAXM_DV] = 0.0
                stats[STAT_MAXM_DVR] = 0.0
                if s_dv2 == 0.0:
                    stats[STAT_CONVERGED] = 1.0
                    return stats
                continue
            nn = float(n_act)
            quad_wr = np.sqrt(s_wr2 / nn)
            mean_wrr = s_rwr / nn
            mean_dvor = s_rdv / (s_rwr * tol)
            quad_dv = np.sqrt(s_dv2 / nn) / (quad_wr * tol)
            quad_dvr = np.sqrt(s_dv2r2 / nn) / (mean_wrr * tol)
            maxm_dv = np.sqrt(m_dv) / (quad_wr * tol)
            maxm_dvr = np.sqrt(m_dvr) / (mean_wrr * tol)
            stats[STAT_MEAN_DVOR] = mean_dvor
            stats[STAT_QUAD_DV] = quad_dv
            stats[STAT_QUAD_DVR] = quad_dvr
            stats[STAT_MAXM_DV] = maxm_dv
            stats[STAT_MAXM_DVR] = maxm_dvr
            if norm == 0:
                ok = abs(mean_dvor) < 1.0 and quad_dv < 1.0 and quad_dvr < 1.0
            else:
                ok = abs(mean_dvor) < 1.0 and maxm_dv < 1.0 and maxm_dvr < 1.0
            if ok:
                stats[STAT_CONVERGED] = 1.0
                return stats
    stats[STAT_ITER] = it
    return stats
