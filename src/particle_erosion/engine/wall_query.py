"""Wall queries: the candidate segments of a chord from the cell grid (:func:`_gather`), the
swept surface test of a flight (:func:`_swept`: the first time the particle's *surface*, not its
centre, meets a segment or vertex), the features a particle overlaps (:func:`_features`) and
which contact slot each continues (:func:`_match`, :func:`_reevaluate`), and the clearance
to every wall from the distance grid (:func:`clearance`). The rules are those of
:mod:`particle_erosion.geometry.query` (one-sided closed walls, vertices as local minima).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from particle_erosion.engine.layout import (
    CF_FACE,
    CF_OVERLAP,
    FEAT_NX,
    FEAT_NY,
    FEAT_OVERLAP,
    FEAT_PX,
    FEAT_PY,
    FEAT_SEGMENT,
    FEAT_VERTEX,
)
from particle_erosion.engine.numerics import NO_REFCOUNT

MAX_FEATURES = 32
"""Contact features kept per query (a particle overlaps a handful at most)."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _attribute(nx, ny, s_in, s_out, normal):
    d_in = -np.inf if s_in < 0 else nx * normal[s_in, 0] + ny * normal[s_in, 1]
    d_out = -np.inf if s_out < 0 else nx * normal[s_out, 0] + ny * normal[s_out, 1]
    return s_out if d_out >= d_in else s_in


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _cells(cg_lower, cg_cell, nx, ny, x0, y0, x1, y1):
    ix0 = int(math.floor((min(x0, x1) - cg_lower[0]) / cg_cell))
    ix1 = int(math.floor((max(x0, x1) - cg_lower[0]) / cg_cell))
    iy0 = int(math.floor((min(y0, y1) - cg_lower[1]) / cg_cell))
    iy1 = int(math.floor((max(y0, y1) - cg_lower[1]) / cg_cell))
    return (max(ix0, 0), min(ix1, nx - 1), max(iy0, 0), min(iy1, ny - 1))


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _swept(x0, y0, vx, vy, r, h, cand, ncand, walls, stamp, query):
    """Earliest hit on the straight path ``x0 + v t``, ``t`` in [0, h]: (t, seg, nx, ny,
    face), ``face`` the segment of a face hit, -1 for a vertex (or no hit). ``cand[:ncand]``
    (segments of ``walls``, :class:`~particle_erosion.engine.state.Walls`) from
    :func:`_gather` with ``stamp``, ``query``: a vertex shared by two candidates is tested
    once, as the start of the second (vertex ``k`` starts segment ``k``)."""
    a, tang, length, normal = walls.a, walls.tang, walls.length, walls.normal
    seg_closed, end_vertex, vert = walls.seg_closed, walls.end_vertex, walls.vert
    v_in, v_out, v_closed, n_mid = walls.v_in, walls.v_out, walls.v_closed, walls.n_mid
    best = np.inf
    bseg = -1
    bface = -1
    bnx = 0.0
    bny = 0.0
    # faces
    for c in range(ncand):
        k = cand[c]
        lx, ly = -tang[k, 1], tang[k, 0]
        wx, wy = x0 - a[k, 0], y0 - a[k, 1]
        s0 = wx * lx + wy * ly
        vn = vx * lx + vy * ly
        side = 1.0 if s0 > 0.0 else (-1.0 if s0 < 0.0 else 0.0)
        gap = abs(s0) - r
        closing = -side * vn
        if side == 0.0 or gap < 0.0 or closing <= 0.0:
            continue
        if seg_closed[k] == 1:
            free = normal[k, 0] * lx + normal[k, 1] * ly
            fs = 1.0 if free > 0.0 else (-1.0 if free < 0.0 else 0.0)
            if side != fs:
                continue
        tf = gap / closing
        if tf > h:
            continue
        u = (wx + vx * tf) * tang[k, 0] + (wy + vy * tf) * tang[k, 1]
        if u < 0.0 or u > length[k]:
            continue
        if tf < best:
            best = tf
            bseg = k
            bface = k
            bnx, bny = side * lx, side * ly
    # vertices: start and end of every candidate segment
    vv = vx * vx + vy * vy
    reach = r + math.sqrt(vv) * h  # no vertex farther than this from x0 can be touched
    reach2 = reach * reach
    for c in range(ncand):
        k = cand[c]
        for end in range(2):
            j = k if end == 0 else end_vertex[k]
            if end == 1 and v_out[j] >= 0 and stamp[v_out[j]] == query:
                continue  # the start of a candidate: tested with it
            px, py = x0 - vert[j, 0], y0 - vert[j, 1]
            bq = px * vx + py * vy
            if bq >= 0.0 or px * px + py * py > reach2:
                continue
            wn = math.sqrt(px * px + py * py)
            cc = (wn - r) * (wn + r)
            disc = bq * bq - vv * cc
            if not (cc >= 0.0 and bq < 0.0 and disc > 0.0):
                continue
            tv = cc / (-bq + math.sqrt(disc))
            if tv > h or tv >= best:
                continue
            ok = True
            for s in (v_in[j], v_out[j]):
                if s >= 0:
                    # a corner of a segment already touched at t = 0 is no new contact
                    qx, qy = x0 - a[s, 0], y0 - a[s, 1]
                    u0 = qx * tang[s, 0] + qy * tang[s, 1]
                    if 0.0 <= u0 <= length[s]:
                        dist0 = abs(qx * -tang[s, 1] + qy * tang[s, 0])
                    else:
                        ex = x0 - (a[s, 0] + length[s] * tang[s, 0])
                        ey = y0 - (a[s, 1] + length[s] * tang[s, 1])
                        dist0 = min(math.hypot(qx, qy), math.hypot(ex, ey))
                    if dist0 < r:
                        ok = False
            if not ok:
                continue
            cx, cy = px + vx * tv, py + vy * tv
            if v_closed[j] == 1 and cx * n_mid[j, 0] + cy * n_mid[j, 1] < 0.0:
                continue
            if tv < best:
                cn = math.hypot(cx, cy)
                cn = cn if cn > 0.0 else 1.0
                best = tv
                bnx, bny = cx / cn, cy / cn
                bseg = _attribute(bnx, bny, v_in[j], v_out[j], normal)
                bface = -1
    return best, bseg, bnx, bny, bface


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _features(x, y, r, cand, ncand, walls, fb):
    """Every contact feature closer than ``r`` (the rules of ``contact_features``, without its
    contacts of a centre inside a solid) among the candidate segments ``cand[:ncand]`` of
    ``walls`` (:class:`~particle_erosion.engine.state.Walls`), as rows of ``fb`` (columns
    ``FEAT_OVERLAP`` .. ``FEAT_SEGMENT``): overlap, normal (2), closest point (2), kind (0
    face, 1 vertex), attributed segment. Returns their number (at most ``fb.shape[0]``). Each
    vertex is visited once: as the start of its outgoing segment, or as an open end."""
    a, tang, length, normal = walls.a, walls.tang, walls.length, walls.normal
    seg_closed, end_vertex, vert = walls.seg_closed, walls.end_vertex, walls.vert
    v_in, v_out, v_closed, n_mid = walls.v_in, walls.v_out, walls.v_closed, walls.n_mid
    nf = 0
    cap = fb.shape[0]
    n_seg = a.shape[0]
    for c in range(ncand):
        k = cand[c]
        lx, ly = -tang[k, 1], tang[k, 0]
        wx, wy = x - a[k, 0], y - a[k, 1]
        along = wx * tang[k, 0] + wy * tang[k, 1]
        if along > 0.0 and along - length[k] < 0.0:
            signed = wx * lx + wy * ly
            dist = abs(signed)
            if dist < r and nf < cap and not (seg_closed[k] == 1
                                              and wx * normal[k, 0] + wy * normal[k, 1] < 0.0):
                if signed > 0.0:
                    fnx, fny = lx, ly
                elif signed < 0.0:
                    fnx, fny = -lx, -ly
                else:
                    fnx, fny = normal[k, 0], normal[k, 1]
                fb[nf, FEAT_OVERLAP] = r - dist
                fb[nf, FEAT_NX], fb[nf, FEAT_NY] = fnx, fny
                fb[nf, FEAT_PX], fb[nf, FEAT_PY] = x - signed * lx, y - signed * ly
                fb[nf, FEAT_VERTEX] = 0.0
                fb[nf, FEAT_SEGMENT] = k
                nf += 1
        for end in range(2):
            j = k if end == 0 else end_vertex[k]
            if end == 1 and j < n_seg:
                continue  # an inner vertex: visited as the next segment's start
            vx, vy = x - vert[j, 0], y - vert[j, 1]
            dv2 = vx * vx + vy * vy
            if dv2 >= r * r or nf >= cap:
                continue
            dv = math.sqrt(dv2)
            if dv >= r:
                continue
            si, so = v_in[j], v_out[j]
            if si >= 0 and vx * tang[si, 0] + vy * tang[si, 1] < 0.0:
                continue
            if so >= 0 and vx * tang[so, 0] + vy * tang[so, 1] > 0.0:
                continue
            if v_closed[j] == 1 and vx * n_mid[j, 0] + vy * n_mid[j, 1] < 0.0:
                continue
            if dv > 0.0:
                fnx, fny = vx / dv, vy / dv
            else:
                m = math.hypot(n_mid[j, 0], n_mid[j, 1])
                fnx, fny = n_mid[j, 0] / m, n_mid[j, 1] / m
            fb[nf, FEAT_OVERLAP] = r - dv
            fb[nf, FEAT_NX], fb[nf, FEAT_NY] = fnx, fny
            fb[nf, FEAT_PX], fb[nf, FEAT_PY] = vert[j, 0], vert[j, 1]
            fb[nf, FEAT_VERTEX] = 1.0
            fb[nf, FEAT_SEGMENT] = _attribute(fnx, fny, si, so, normal)
            nf += 1
    return nf


@njit(cache=True, inline="always", error_model="numpy")
def _before(fb, f, g):
    """Feature ``f`` comes before ``g`` in ``contact_features`` order (kind, segment);
    inlined: its callers pass ``-1`` as a literal or a variable, each a compile of its own
    were it a call."""
    return fb[f, FEAT_VERTEX] < fb[g, FEAT_VERTEX] or (
        fb[f, FEAT_VERTEX] == fb[g, FEAT_VERTEX] and fb[f, FEAT_SEGMENT] < fb[g, FEAT_SEGMENT])


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest, fcont):
    """Each feature's slot of closest normal among those with ``roles > 0`` (``fbest``) and
    whether it continues that slot (``fcont``)."""
    for f in range(nf):
        best = -1
        bd = -np.inf
        for s in range(roles.shape[0]):
            if roles[s] == 0:
                continue
            d = c_normal[i, s, 0] * fb[f, FEAT_NX] + c_normal[i, s, 1] * fb[f, FEAT_NY]
            if d > bd:
                bd = d
                best = s
        fbest[f] = best
        if bd >= cos_same:
            fcont[f] = 1
            continue
        rx, ry = x0x - fb[f, FEAT_PX], x0y - fb[f, FEAT_PY]
        if fb[f, FEAT_VERTEX] == 1.0:
            dist0 = math.hypot(rx, ry)
        else:
            dist0 = rx * fb[f, FEAT_NX] + ry * fb[f, FEAT_NY]
        fcont[f] = 1 if r - dist0 > touch_tol * r else 0


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost):
    """Each kept slot (``roles == 1``) takes the deepest feature continuing it: new normal,
    overlap and the stretch turned into the new tangent; ``lost[s] = 1`` where none does."""
    for s in range(roles.shape[0]):
        lost[s] = 0
        if roles[s] != 1:
            continue
        bf = np.int64(-1)  # (a literal -1 would compile _before once more)
        for f in range(nf):
            if fcont[f] == 0 or fbest[f] != s:
                continue
            if bf < 0 or fb[f, FEAT_OVERLAP] > fb[bf, FEAT_OVERLAP] or (
                    fb[f, FEAT_OVERLAP] == fb[bf, FEAT_OVERLAP] and _before(fb, f, bf)):
                bf = f
        if bf < 0:
            lost[s] = 1
            continue
        cf[i, s, CF_OVERLAP] = fb[bf, FEAT_OVERLAP]
        mx, my = fb[bf, FEAT_NX], fb[bf, FEAT_NY]
        sx, sy = c_stretch[i, s, 0], c_stretch[i, s, 1]
        mag = math.sqrt(sx * sx + sy * sy)
        dot = sx * mx + sy * my
        sx, sy = sx - dot * mx, sy - dot * my
        smag = math.sqrt(sx * sx + sy * sy)
        if smag > 0.0:
            c_stretch[i, s, 0], c_stretch[i, s, 1] = sx * (mag / smag), sy * (mag / smag)
        else:
            c_stretch[i, s, 0], c_stretch[i, s, 1] = 0.0, 0.0
        c_normal[i, s, 0], c_normal[i, s, 1] = mx, my
        cf[i, s, CF_FACE] = -1.0 if fb[bf, FEAT_VERTEX] == 1.0 else fb[bf, FEAT_SEGMENT]


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _gather(cells, x0, y0, x1, y1, buf, stamp, query):
    """Candidate segments of the cells of ``cells`` (the cell grid,
    :class:`~particle_erosion.engine.state.Cells`) covering the box of ``(x0, y0)-(x1, y1)``,
    each once, into ``buf``; returns their number (``stamp[k] == query`` marks a segment
    already taken by this query)."""
    cny, cstart, citems = cells.ny, cells.start, cells.items
    ix0, ix1, iy0, iy1 = _cells(cells.lower, cells.cell, cells.nx, cny, x0, y0, x1, y1)
    n = 0
    for ix in range(ix0, ix1 + 1):
        for iy in range(iy0, iy1 + 1):
            c = ix * cny + iy
            for q in range(cstart[c], cstart[c + 1]):
                k = citems[q]
                if stamp[k] != query:
                    stamp[k] = query
                    buf[n] = k
                    n += 1
    return n


@njit(cache=True, inline="always", error_model="numpy")
def clearance(px, py, r, dg, dg_lower, dg_spacing):
    """Lower bound of the gap between a particle's surface and every wall: the distance grid's
    value at the nearest node less the offset from the node, less the radius
    (``DistanceGrid.lower_bound`` less ``r``; a tie between two nodes, at exactly half a
    spacing, may go to the other one, either being a valid bound). The flight's near-wall test
    (here and in :func:`advance`) and the inside-solid check's pre-filter."""
    fx = (px - dg_lower[0]) / dg_spacing
    fy = (py - dg_lower[1]) / dg_spacing
    gi = min(max(int(math.floor(fx + 0.5)), 0), dg.shape[0] - 1)
    gj = min(max(int(math.floor(fy + 0.5)), 0), dg.shape[1] - 1)
    offx = px - (dg_lower[0] + gi * dg_spacing)
    offy = py - (dg_lower[1] + gj * dg_spacing)
    return dg[gi, gj] - math.sqrt(offx * offx + offy * offy) - r


@njit(cache=True, inline="always", error_model="numpy")
def _chord_clearance(x1, y1, travel, c0, r, dg, dg_lower, dg_spacing):
    """A lower bound of the gap at the end ``(x1, y1)`` of a flight's chord of length
    ``travel`` whose start has the :func:`clearance` ``c0``, where the grid shows the whole
    chord clear of every wall, else ``-inf`` (a swept test decides). The gap is 1-Lipschitz
    along the chord, so at arc length ``s`` it is at least ``max(c0 - s, c1 - (travel - s))``
    with ``c1`` the end's clearance: the chord is clear where ``c0 > travel`` (``c0 - travel``
    carried) or ``c0 + c1 > travel`` (``c1`` carried); the end's is read only in the second
    case."""
    if travel < c0:
        return c0 - travel
    c1 = clearance(x1, y1, r, dg, dg_lower, dg_spacing)
    return c1 if travel < c0 + c1 else -np.inf


@njit(cache=True, inline="always", error_model="numpy")
def _near_chord(x0, y0, x1, y1, travel, r, dg, dg_lower, dg_spacing):
    """Whether a flight's chord of length ``travel`` from ``(x0, y0)`` to ``(x1, y1)`` may come
    within reach of a wall (:func:`_chord_clearance` finds no clearance)."""
    return _chord_clearance(x1, y1, travel, clearance(x0, y0, r, dg, dg_lower, dg_spacing), r,
                            dg, dg_lower, dg_spacing) < 0.0


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _inside_polygon(px, py, pts, lo, hi):
    """Even-odd ray casting: whether ``(px, py)`` lies inside the polygon ``pts[lo:hi]``
    (implicitly closed)."""
    inside = False
    j = hi - 1
    for k in range(lo, hi):
        xk, yk = pts[k, 0], pts[k, 1]
        xj, yj = pts[j, 0], pts[j, 1]
        if (yk > py) != (yj > py):
            xc = xk + (py - yk) * (xj - xk) / (yj - yk)
            if px < xc:
                inside = not inside
        j = k
    return inside
