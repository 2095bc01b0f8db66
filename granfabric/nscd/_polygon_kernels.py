"""Compiled hot loops of the polygon solver (numba): narrow-phase detection and the Gauss-Seidel sweeps.

Conventions (those of :mod:`granfabric.nscd._kernels`): contact ``k`` joins
body 1 = polygon ``c1[k]`` and body 2 = polygon ``c2[k] > c1[k]``, or wall
``-c2[k] - 1`` when ``c2[k] < 0``.  The normal ``n`` points from body 1 to
body 2, the tangent is ``t = (-n_y, n_x)`` and the impulse ``P`` (a global
vector) is exerted by body 1 on body 2.  Unlike disks, the lever arms are
vectors: ``a1[k]`` from the centre of body 1 to the contact point and
``a2[k]`` from the centre of body 2 (unused for a wall).

Polygons are given by their world vertices ``wv`` (counter-clockwise) in
compressed rows: the vertices of polygon ``p`` are
``wv[off[p]:off[p + 1]]``.
"""

from __future__ import annotations

import numpy as np

from .._numba import jit as njit
from ._kernels import N_STATS, STAT_CONVERGED, STAT_ITER, _accumulate, _converged

__all__ = ["apply_all", "gauss_seidel_polygons", "polygon_pairs", "polygon_walls"]


@njit(cache=True)
def _max_separation(wv, oa, na, ob, nb):
    """Largest separation of polygon B from the edge lines of polygon A: ``(s, edge)``.

    ``s = max_e min_{v in B} (v - a_e) . n_e`` over the edges ``e`` of A
    (outward unit normal ``n_e``): positive when the edge line separates
    the polygons (a lower bound of their distance), minus the penetration
    depth along that edge's normal otherwise.
    """
    best = -1e300
    be = 0
    for e in range(na):
        p0 = oa + e
        p1 = oa + (e + 1) % na
        dx = wv[p1, 0] - wv[p0, 0]
        dy = wv[p1, 1] - wv[p0, 1]
        ln = np.sqrt(dx * dx + dy * dy)
        nx = dy / ln
        ny = -dx / ln
        s = 1e300
        for q in range(ob, ob + nb):
            sq = (wv[q, 0] - wv[p0, 0]) * nx + (wv[q, 1] - wv[p0, 1]) * ny
            if sq < s:
                s = sq
        if s > best:
            best = s
            be = e
    return best, be


@njit(cache=True)
def polygon_pairs(pi, pj, wv, off, alert, bias, c1, c2, nrm, gap, point, slot):
    """Contact points of the polygon pairs ``(pi[q], pj[q])``, ``pi < pj``; returns how many were written.

    Separating axes: the edge of either polygon with the largest separation
    (:func:`_max_separation`) is the reference edge (polygon A's unless
    B's exceeds it by more than ``bias``, so that a side-to-side contact
    keeps its reference edge); the pair is dropped if that separation
    exceeds ``alert``.  The incident edge is the edge of the other polygon
    whose outward normal is most opposed to the reference normal; it is
    clipped to the reference edge's extent (Sutherland-Hodgman on the two
    side lines), which leaves at most two points.  Each clipped point ``p``
    (on the incident polygon's boundary) within ``alert`` of the reference
    line is a contact point: gap ``g = (p - r_0) . n_ref``, written at the
    midpoint ``p - g n_ref / 2`` (within ``|g|/2`` of both boundaries),
    normal ``n_ref`` turned from body 1 to body 2.  ``slot`` is 0 or 1, the
    point's rank along the tangent ``(-n_y, n_x)`` (for matching impulses
    between steps).  The outputs hold up to two rows per pair.
    """
    m = 0
    for q in range(pi.shape[0]):
        i = pi[q]
        j = pj[q]
        oa = off[i]
        na = off[i + 1] - oa
        ob = off[j]
        nb = off[j + 1] - ob
        sa, ea = _max_separation(wv, oa, na, ob, nb)
        sb, eb = _max_separation(wv, ob, nb, oa, na)
        if sa > alert and sb > alert:
            continue
        if sa >= sb - bias:
            ro, rn, re, io, inn, flip = oa, na, ea, ob, nb, 1.0
        else:
            ro, rn, re, io, inn, flip = ob, nb, eb, oa, na, -1.0
        r0 = ro + re
        r1 = ro + (re + 1) % rn
        tx = wv[r1, 0] - wv[r0, 0]
        ty = wv[r1, 1] - wv[r0, 1]
        ln = np.sqrt(tx * tx + ty * ty)
        tx /= ln
        ty /= ln
        nx = ty
        ny = -tx
        # incident edge: outward normal most opposed to n
        best = 1e300
        ie = 0
        for e in range(inn):
            p0 = io + e
            p1 = io + (e + 1) % inn
            dx = wv[p1, 0] - wv[p0, 0]
            dy = wv[p1, 1] - wv[p0, 1]
            le = np.sqrt(dx * dx + dy * dy)
            dd = (dy * nx - dx * ny) / le
            if dd < best:
                best = dd
                ie = e
        v0x = wv[io + ie, 0]
        v0y = wv[io + ie, 1]
        v1x = wv[io + (ie + 1) % inn, 0]
        v1y = wv[io + (ie + 1) % inn, 1]
        # clip to s = (p - r0) . t in [0, L]
        s0 = (v0x - wv[r0, 0]) * tx + (v0y - wv[r0, 1]) * ty
        s1 = (v1x - wv[r0, 0]) * tx + (v1y - wv[r0, 1]) * ty
        if s0 > s1:
            s0, s1 = s1, s0
            v0x, v1x = v1x, v0x
            v0y, v1y = v1y, v0y
        if s1 < 0.0 or s0 > ln:
            continue
        if s1 > s0:
            lo = max(0.0, -s0 / (s1 - s0))
            hi = min(1.0, (ln - s0) / (s1 - s0))
            ex = v1x - v0x
            ey = v1y - v0y
            v1x = v0x + hi * ex
            v1y = v0y + hi * ey
            v0x = v0x + lo * ex
            v0y = v0y + lo * ey
        npts = 0
        for c in range(2):
            px = v0x if c == 0 else v1x
            py = v0y if c == 0 else v1y
            g = (px - wv[r0, 0]) * nx + (py - wv[r0, 1]) * ny
            if g > alert:
                continue
            if c == 1 and npts == 1 and px == point[m - 1, 0] and py == point[m - 1, 1]:
                continue
            c1[m] = i
            c2[m] = j
            nrm[m, 0] = flip * nx
            nrm[m, 1] = flip * ny
            gap[m] = g
            point[m, 0] = px - 0.5 * g * nx
            point[m, 1] = py - 0.5 * g * ny
            slot[m] = c
            m += 1
            npts += 1
        if npts == 2 and flip < 0.0:
            # slots ranked along (-n_y, n_x) of the final normal: reversed when the normal was turned
            slot[m - 2] = 1
            slot[m - 1] = 0
        elif npts == 1:
            slot[m - 1] = 0
    return m


@njit(cache=True)
def polygon_walls(cand, wall, wv, off, wall_point, wall_normal, alert, c1, c2, nrm, gap, point, slot):
    """Contact points of polygon ``cand[q]`` with wall ``wall[q]`` (normal ``m`` into the sample); returns the count.

    The vertex of smallest gap ``g = (v - p) . m`` and the nearer of its two
    neighbours, each if its gap is at most ``alert`` (one point: vertex-wall;
    two: edge-wall), written at ``v - g m / 2`` with normal ``-m`` (from the
    polygon to the wall); ``slot`` ranks the points along ``(-n_y, n_x)``.
    """
    m = 0
    for q in range(cand.shape[0]):
        i = cand[q]
        w = wall[q]
        o = off[i]
        nv = off[i + 1] - o
        mx = wall_normal[w, 0]
        my = wall_normal[w, 1]
        kmin = 0
        gmin = 1e300
        for k in range(nv):
            g = (wv[o + k, 0] - wall_point[w, 0]) * mx + (wv[o + k, 1] - wall_point[w, 1]) * my
            if g < gmin:
                gmin = g
                kmin = k
        if gmin > alert:
            continue
        ka = (kmin + nv - 1) % nv
        kb = (kmin + 1) % nv
        ga = (wv[o + ka, 0] - wall_point[w, 0]) * mx + (wv[o + ka, 1] - wall_point[w, 1]) * my
        gb = (wv[o + kb, 0] - wall_point[w, 0]) * mx + (wv[o + kb, 1] - wall_point[w, 1]) * my
        k2 = ka if ga < gb else kb
        g2 = ga if ga < gb else gb
        npts = 2 if g2 <= alert else 1
        # tangent of the normal -m: (m_y, -m_x)
        ta = wv[o + kmin, 0] * my - wv[o + kmin, 1] * mx
        tb = wv[o + k2, 0] * my - wv[o + k2, 1] * mx
        for c in range(npts):
            k = kmin if c == 0 else k2
            g = gmin if c == 0 else g2
            c1[m] = i
            c2[m] = -w - 1
            nrm[m, 0] = -mx
            nrm[m, 1] = -my
            gap[m] = g
            point[m, 0] = wv[o + k, 0] - 0.5 * g * mx
            point[m, 1] = wv[o + k, 1] - 0.5 * g * my
            if npts == 1:
                slot[m] = 0
            elif c == 0:
                slot[m] = 0 if ta < tb else 1
            else:
                slot[m] = 1 if ta < tb else 0
            m += 1
    return m


@njit(cache=True)
def apply_all(c1, c2, a1, a2, v, w, vw, im, ii, imw, wall_normal, P):
    """Add every contact impulse ``P[k]`` to the body velocities (warm start): ``+P`` on body 2 at ``a2``, ``-P`` on body 1 at ``a1``."""
    for k in range(c1.shape[0]):
        i = c1[k]
        j = c2[k]
        dx = P[k, 0]
        dy = P[k, 1]
        v[i, 0] -= im[i] * dx
        v[i, 1] -= im[i] * dy
        w[i, 0] -= ii[i] * (a1[k, 0] * dy - a1[k, 1] * dx)
        if j >= 0:
            v[j, 0] += im[j] * dx
            v[j, 1] += im[j] * dy
            w[j, 0] += ii[j] * (a2[k, 0] * dy - a2[k, 1] * dx)
        else:
            wl = -j - 1
            vw[wl] += imw[wl] * (dx * wall_normal[wl, 0] + dy * wall_normal[wl, 1])


@njit(cache=True)
def local_solve(bn, bt, wnn, wnt, wtt, mu):
    """Exact solution ``(P_N, P_T)`` of one contact's 2D Signorini-Coulomb problem with a full 2x2 block.

    With ``U = b + W P`` (``b`` the contact's velocity without its own
    impulse, the Signorini offset included in ``b_N``): separation
    ``P = 0`` if ``b_N >= 0``; else sticking ``P = -W^-1 b`` if
    ``P_N > 0`` and ``|P_T| <= mu P_N``; else sliding ``P_T = -s mu P_N``,
    ``U_N = 0``, i.e. ``P_N = -b_N / (W_NN - s mu W_NT)``, with the slip
    ``U_T = b_T + (W_NT - s mu W_TT) P_N`` of sign ``s`` (the predicted
    sign ``s`` of ``b_T - W_NT b_N / W_NN`` tried first).  If no sliding
    branch is consistent (``mu |W_NT| >= W_NN``, Painlevé's paradox) the
    diagonal solve of the disk kernels is used (``W_NT`` dropped).
    """
    if bn >= 0.0:
        return 0.0, 0.0
    det = wnn * wtt - wnt * wnt
    pn = -(wtt * bn - wnt * bt) / det
    pt = -(wnn * bt - wnt * bn) / det
    if pn > 0.0 and abs(pt) <= mu * pn:
        return pn, pt
    s0 = 1.0 if bt - wnt * bn / wnn >= 0.0 else -1.0
    for r in range(2):
        s = s0 if r == 0 else -s0
        den = wnn - s * mu * wnt
        if den > 0.0:
            pn = -bn / den
            ut = bt + (wnt - s * mu * wtt) * pn
            if s * ut >= 0.0:
                return pn, -s * mu * pn
    pn = -bn / wnn
    pt = -bt / wtt
    lim = mu * pn
    if pt > lim:
        pt = lim
    elif pt < -lim:
        pt = -lim
    return pn, pt


@njit(cache=True)
def gauss_seidel_polygons(
    order,
    c1,
    c2,
    nrm,
    goff,
    a1,
    a2,
    wnn,
    wnt,
    wtt,
    mu,
    P,
    v,
    w,
    vw,
    im,
    ii,
    imw,
    wall_normal,
    relax,
    tol,
    min_iter,
    max_iter,
    check_every,
    norm,
):
    """Non-linear Gauss-Seidel over polygon contacts with the exact coupled local solve (:func:`local_solve`).

    The relative velocity at contact ``k`` is
    ``U = v_2 + w_2 perp(a_2) - v_1 - w_1 perp(a_1)``, ``perp(a) = (-a_y, a_x)``
    (a wall moves at ``vw m``), projected on ``(n, t)``, plus ``goff`` on the
    normal.  The block ``(wnn, wnt, wtt)`` is that of
    :func:`granfabric.nscd.polygons.delassus_blocks`.  Relaxation and the
    convergence test are those of :func:`granfabric.nscd._kernels.gauss_seidel`
    (the same sums, :func:`~granfabric.nscd._kernels._accumulate`, with the
    diagonal entries ``W_NN``, ``W_TT`` of the block, and the same LMGC90
    criteria, :func:`~granfabric.nscd._kernels._converged`).

    Returns an array of ``N_STATS`` floats (the ``STAT_*`` indices of
    :mod:`granfabric.nscd._kernels`).
    """
    stats = np.zeros(N_STATS)
    nc = c1.shape[0]
    if nc == 0:
        stats[STAT_CONVERGED] = 1.0
        return stats
    acc = np.zeros(8)
    it = 0
    while it < max_iter:
        it += 1
        check = (it % check_every == 0) and it >= min_iter
        acc[:] = 0.0
        for kk in range(nc):
            k = order[kk]
            i = c1[k]
            j = c2[k]
            nx = nrm[k, 0]
            ny = nrm[k, 1]
            ux = -v[i, 0] + w[i, 0] * a1[k, 1]
            uy = -v[i, 1] - w[i, 0] * a1[k, 0]
            if j >= 0:
                ux += v[j, 0] - w[j, 0] * a2[k, 1]
                uy += v[j, 1] + w[j, 0] * a2[k, 0]
            else:
                wl = -j - 1
                ux += vw[wl] * wall_normal[wl, 0]
                uy += vw[wl] * wall_normal[wl, 1]
            px = P[k, 0]
            py = P[k, 1]
            pn_old = px * nx + py * ny
            pt_old = py * nx - px * ny
            bn = ux * nx + uy * ny + goff[k] - wnn[k] * pn_old - wnt[k] * pt_old
            bt = uy * nx - ux * ny - wnt[k] * pn_old - wtt[k] * pt_old
            pn, pt = local_solve(bn, bt, wnn[k], wnt[k], wtt[k], mu[k])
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
            w[i, 0] -= ii[i] * (a1[k, 0] * dy - a1[k, 1] * dx)
            if j >= 0:
                v[j, 0] += im[j] * dx
                v[j, 1] += im[j] * dy
                w[j, 0] += ii[j] * (a2[k, 0] * dy - a2[k, 1] * dx)
            else:
                wl = -j - 1
                vw[wl] += imw[wl] * (dx * wall_normal[wl, 0] + dy * wall_normal[wl, 1])
            if check:
                rt = 0.5 * (pt + pt_old)
                _accumulate(acc, wnn[k], wtt[k], pn_old, pn, dpt * dpt, rt * rt, rt * dpt)
        if check:
            stats[STAT_ITER] = it
            if _converged(acc, tol, norm, stats):
                stats[STAT_CONVERGED] = 1.0
                return stats
    stats[STAT_ITER] = it
    return stats
