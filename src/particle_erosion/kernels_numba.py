"""The compiled ensemble engine (driven by :mod:`particle_erosion.engine.stepper`).

One compiled loop over the particles does, for each: flight pieces with the swept surface
test, contact pieces with the exact propagator and the re-evaluated closest feature, until the
step's time is spent. The rules are those of
:mod:`particle_erosion.geometry.query` (one-sided closed walls, vertices as local minima, corners of
an already touched segment give no new hit) and of :mod:`particle_erosion.contact.model` (constants
at onset; the tangential Eq. 27 by Halley's iteration from a fitted start, which agrees with Lambert
W to round-off). Candidates come from a uniform grid of cells listing the segments near them (CSR
arrays). :func:`advance` is that loop (the Python step calls it); :func:`run_steps` runs whole steps
in one call (injection, the flight of the particles far from walls in vectorised hot slots,
``advance`` for the rest, the domain's sides and checks). The events' derived columns stay in NumPy,
shared by both paths.

Kernels are compiled once and cached on disk (``cache=True``); every argument is a float64 or
int64 array or scalar, so there is one signature. The packed arrays' columns and rows are named
in :mod:`particle_erosion.engine.layout`, the physical constants in the modules that define
them (``gas.drag``, ``contact``, ``particles``, ``simulation``): Numba compiles these module
globals in as constants, and its cache is keyed on this file alone, so after changing one of
them elsewhere, clear the cache (``src/particle_erosion/__pycache__/kernels_numba.*``).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from particle_erosion import kernel_cache as _kernel_cache
from particle_erosion.contact.collision_time import CONCAVE_RADIUS_FLOOR
from particle_erosion.contact.model import HOLD_FACTOR
from particle_erosion.contact.propagator import SINHC_SERIES_LIMIT
from particle_erosion.contact.tangential import NEWTON_TOLERANCE
from particle_erosion.engine.layout import (
    BUD,
    CF_DRAG_RATE,
    CF_E_N,
    CF_E_T,
    CF_ETA_N,
    CF_ETA_T,
    CF_FACE,
    CF_K_N,
    CF_K_T,
    CF_MAX_OVERLAP,
    CF_OMEGA_N,
    CF_OVERLAP,
    CF_PSI_N,
    CF_PSI_T,
    CF_T_COL,
    CF_T_ONSET,
    CF_WORK_N,
    CF_WORK_T,
    CON,
    DRAG_K_RE,
    DRAG_K_STOKES,
    DT_D_MIN,
    DT_DIAMETER_FRACTION,
    DT_DRAG,
    DT_DRAG_TIME_FRACTION,
    DT_END_TIME,
    DT_GAS_MAX_SPEED,
    DT_MU,
    DT_RHO_F,
    DT_RHO_P,
    DT_VACUUM,
    ERROR_CODE,
    ERROR_PARTICLE,
    EV_E_N_TARGET,
    EV_E_T_TARGET,
    EV_ELEMENT,
    EV_MAX_OVERLAP,
    EV_NX,
    EV_NY,
    EV_PARTICLE,
    EV_STEPS,
    EV_T_END,
    EV_T_ONSET,
    EV_VX_IN,
    EV_VX_OUT,
    EV_VY_IN,
    EV_VY_OUT,
    EV_WALL,
    EV_WORK_NORMAL,
    EV_WORK_TANGENTIAL,
    EV_X_END,
    EV_X_ONSET,
    EV_Y_END,
    EV_Y_ONSET,
    EVENT_FIELDS,
    FAR,
    FEAT_NX,
    FEAT_NY,
    FEAT_OVERLAP,
    FEAT_PX,
    FEAT_PY,
    FEAT_SEGMENT,
    FEAT_VERTEX,
    FEATURE_FIELDS,
    GRID_DX,
    GRID_DY,
    GRID_NX,
    GRID_NY,
    GRID_PERIODIC_X,
    GRID_PERIODIC_Y,
    GRID_X0,
    GRID_X1,
    GRID_Y0,
    GRID_Y1,
    HOT_ROWS,
    K0,
    K1,
    KNOWN_FACE,
    KNOWN_FIELDS,
    KNOWN_FRAC,
    KNOWN_NX,
    KNOWN_NY,
    KNOWN_SEGMENT,
    LOG_RE,
    LOG_RE_VX,
    LOG_RE_VY,
    LRE,
    OVX,
    OVY,
    OX,
    OY,
    PX,
    PY,
    REST_ANGLE,
    REST_E_N,
    REST_E_T,
    REST_ROWS,
    RULE_BISECTIONS,
    RULE_COS_SAME,
    RULE_EXPM_DEGREE,
    RULE_EXPM_NORM,
    RULE_EXPM_SQUARINGS,
    RULE_FRICTION,
    RULE_ONSET_FLOOR,
    RULE_TOUCH_TOLERANCE,
    RUN_BLOCK,
    RUN_CHECK_EVERY,
    RUN_INJECTION_SPEED,
    RUN_LEAD_STEPS,
    RUN_NEXT_OUTPUT,
    RUN_STALL_SPEED,
    SLOT_ROW_FLOATS,
    ST_ACTIVE,
    ST_DT,
    ST_ERRORS,
    ST_EVENTS,
    ST_MOVING,
    ST_NEXT_PARCEL,
    ST_PARTICLE_STEPS,
    ST_STEP,
    ST_TIME,
    TRAVEL,
    UX,
    UY,
    VX,
    VY,
    H,
)
from particle_erosion.gas import drag_laws as _drag_laws
from particle_erosion.gas.drag_laws import (
    NEWTON_DRAG_COEFF,
    NEWTON_REGIME_RE,
    SCHILLER_NAUMANN_COEFF,
    SCHILLER_NAUMANN_EXPONENT,
    STOKES_CD_RE,
    drag_factor,
)
from particle_erosion.geometry.walls import WallSet
from particle_erosion.particles import ACTIVE, ERROR, EXITED

__all__ = ["EVENT_FIELDS", "HOT_ROWS", "KNOWN_FIELDS"]  # (from engine.layout, re-exported)

EVENT_BLOCK = 8192
"""Events per block of the compiled path's event buffer ``ev[block, field, event]`` (each
block holds a row per field, 1.3 MiB; the kernels take the size from ``ev.shape[2]``): the
buffer is written in order from its start, and each block's rows are contiguous columns for
the event table."""

NEWTON_ITERATIONS = 60
"""Cap on the iterations for the tangential damping parameter at a contact's onset."""

TANGENTIAL_GUESS = np.array([0.99055292, -2.34187659, 3.10559574, -2.73733758, 0.98700386])
"""Coefficients (ascending powers of ``e_t``) of a quartic within 0.01 of ``x = 1 - W0(e
e_t)`` on [0, 1] (``contact.tangential``'s damping parameter): Halley's start at an onset."""

MAX_FEATURES = 32
"""Contact features kept per query (a particle overlaps a handful at most)."""

CORNER_COLLISION_TIMES = 50.0
"""A particle pressed on two walls at once (two contact slots) for more than this many
collision times of pieces (``steps_per_contact`` each, the pieces of both slots) is wedged in
a corner: :func:`advance` flags it (``JAMMED``). A two-wall contact that lets the particle go
takes up to about 15 (V-notches of 1 to 45 degrees half-angle); a wedged one comes to rest
and never ends (the tangential springs hold it)."""

NO_PROGRESS_PIECES = 64
"""Consecutive pieces of one particle that each advance its time by less than
``RULE_TOUCH_TOLERANCE`` of the time it had at the step's start: :func:`advance` flags it
(``JAMMED``) at the next (a few pieces of no length are normal: a touch at once, a contact
that ends where it opens)."""

JAMMED = -np.inf
"""``remaining[i]`` of a particle :func:`advance` flagged (``status[i] = ERROR``) as jammed
(:data:`CORNER_COLLISION_TIMES`, :data:`NO_PROGRESS_PIECES`), its contacts ended there with
their events (works so far, the velocity then); its callers flag it ``ERR_CORNER`` (an
over-damped contact keeps its time)."""


class CellGrid:
    """Uniform grid of cells, each listing the segments whose bounding box, grown by
    ``reach``, overlaps it (CSR: ``start[c]:start[c+1]`` into ``items``)."""

    def __init__(self, walls: WallSet, lower, upper, cell: float, reach: float) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.cell = float(cell)
        n = np.maximum(np.ceil((np.asarray(upper) - self.lower) / cell).astype(int), 1)
        self.nx, self.ny = int(n[0]), int(n[1])
        lo = np.minimum(walls.a, walls.b) - reach
        hi = np.maximum(walls.a, walls.b) + reach
        i0 = np.clip(np.floor((lo - self.lower) / cell).astype(int), 0, [self.nx - 1,
                                                                         self.ny - 1])
        i1 = np.clip(np.floor((hi - self.lower) / cell).astype(int), 0, [self.nx - 1,
                                                                         self.ny - 1])
        lists: list[list[int]] = [[] for _ in range(self.nx * self.ny)]
        for k in range(walls.n_segments):
            for ix in range(i0[k, 0], i1[k, 0] + 1):
                for iy in range(i0[k, 1], i1[k, 1] + 1):
                    lists[ix * self.ny + iy].append(k)
        self.start = np.zeros(self.nx * self.ny + 1, dtype=np.int64)
        self.start[1:] = np.cumsum([len(c) for c in lists])
        self.items = np.array([k for c in lists for k in c], dtype=np.int64)


NO_REFCOUNT = {"_nrt": False}
"""Option of the helpers that only read and write arrays their caller holds, making and
returning none: compiled without Numba's reference counting (``_nrt``, the flag Numba's own
string helpers use), a call does not pay two atomic operations per array argument
(``benchmarks/README.md``, ``docs/ensemble.md``). ``advance`` is one of them: its
workspace comes from its caller (:func:`advance_workspace`), and so does that of the
two-contact helpers (``_pair_system``, ``_expm``). Only :func:`run_steps` and the workspace
makers allocate. Numba compiles a callee with its caller's option."""

DRAG_LAW_CODES = _drag_laws.drag_law_codes()
"""Integer codes of the registered drag laws (:mod:`particle_erosion.gas.drag_laws`) in the
kernels: :func:`~particle_erosion.gas.drag_laws.drag_factor` takes the code."""

DRAG_LAWS_STAMP = _drag_laws.registry_stamp()
"""Fingerprint of the drag-law registry the kernels were compiled with (a constant of this
module, so that a changed or added law drops the cached kernels)."""

FAST_DRAG_LAWS = 1
"""Codes ``0..FAST_DRAG_LAWS`` (Stokes, Schiller-Naumann) also have the vectorised form of
the hot-slot flight (:func:`_flight`); the other laws take the scalar path."""

STOKES_RATE_FACTOR = 18.0
"""``18`` of the Stokes relaxation rate ``18 mu / (rho_p d^2)`` (1/s; ``gas.drag``)."""

NEWTON_FACTOR = NEWTON_DRAG_COEFF / STOKES_CD_RE
"""``f / Re = 0.44 / 24`` in the Newton regime, one factor (the vectorised flight's)."""

DEG_PER_RAD = 180.0 / math.pi
"""Degrees per radian (a restitution table's angles are in degrees)."""

LOG_RE_FLOOR = 1e-300
"""Least argument of ``ln Re``: a particle at rest relative to the gas gets a finite
``ln Re`` (``Re`` itself is then 0 to round-off)."""

SPEED_FLOOR = 1e-30
"""Least speed (m/s) in the time-step choice: a run at rest gets a finite step
(:func:`_choose_dt`)."""

REST_CONSTANT, REST_POLYNOMIAL, REST_TABLE = 0, 1, 2
"""Kinds of restitution model the kernels evaluate at contact onset (``rest_kind``)."""


def restitution_table(model) -> tuple[int, np.ndarray]:
    """``(rest_kind, rest_tab)`` of a restitution model (:mod:`particle_erosion.restitution`):
    ``rest_tab`` (``REST_ROWS``, K; rows ``REST_ANGLE``, ``REST_E_N``, ``REST_E_T`` of
    :mod:`particle_erosion.engine.layout`) holds the constants (column 0), the polynomial
    coefficients in the impact angle (rad) of ``e_N`` and ``e_T`` (Grant & Tabakoff, Forder)
    or a table (the angles in degrees and the targets)."""
    from particle_erosion import restitution as rs

    if isinstance(model, rs.ConstantRestitution):
        tab = np.zeros((REST_ROWS, 1))
        tab[REST_E_N, 0], tab[REST_E_T, 0] = model.e_n, model.e_t
        return REST_CONSTANT, tab
    polys = {"grant-tabakoff": (rs.GT_NORMAL_COEFFS, rs.GT_TANGENTIAL_COEFFS),
             "forder": (rs.FORDER_NORMAL_COEFFS, rs.FORDER_TANGENTIAL_COEFFS)}
    if getattr(model, "name", None) in polys:
        cn, ct = polys[model.name]
        k = max(len(cn), len(ct))
        tab = np.zeros((REST_ROWS, k))
        tab[REST_E_N, :len(cn)] = cn
        tab[REST_E_T, :len(ct)] = ct
        return REST_POLYNOMIAL, tab
    if isinstance(model, rs.TableRestitution):
        angles = np.asarray(model.angle_deg, dtype=float)
        tab = np.zeros((REST_ROWS, angles.size))
        tab[REST_ANGLE] = angles
        tab[REST_E_N] = np.asarray(model.e_n, dtype=float)
        tab[REST_E_T] = np.asarray(model.e_t, dtype=float)
        return REST_TABLE, tab
    raise ValueError(f"no Numba form for restitution {model!r}")


def wall_tables(walls: WallSet) -> dict[str, np.ndarray]:
    """Flat float64/int64 arrays of ``walls`` for the kernels."""
    n_seg = walls.n_segments
    end_vertex = np.asarray(walls.next, dtype=np.int64).copy()
    for j in range(n_seg, walls.n_vertices):
        end_vertex[walls.vertex_in[j]] = j
    v_in, v_out = walls.vertex_in, walls.vertex_out
    any_seg = np.where(v_out >= 0, v_out, v_in)
    n_in = np.where((v_in >= 0)[:, None], walls.normal[np.where(v_in >= 0, v_in, 0)], 0.0)
    n_out = np.where((v_out >= 0)[:, None], walls.normal[np.where(v_out >= 0, v_out, 0)], 0.0)
    seg_closed = walls.closed[walls.wall_index].astype(np.int64)
    n_vert = walls.n_vertices
    rows = max(n_seg, n_vert, 1)
    # one row per segment (and per vertex: vertex k starts segment k), floats and integers:
    # a candidate's tests read one or two adjacent cache lines, not one in each of 12 arrays
    fl = np.zeros((rows, WALL_ROW_FLOATS))
    it = np.zeros((rows, WALL_ROW_INTS), dtype=np.int64)
    cols = {"a": (fl, 0, 2, n_seg, walls.a), "b": (fl, 2, 4, n_seg, walls.b),
            "tang": (fl, 4, 6, n_seg, walls.tangent), "normal": (fl, 6, 8, n_seg, walls.normal),
            "length": (fl, 8, None, n_seg, walls.length),
            "vert": (fl, 9, 11, n_vert, walls.vertices),
            "n_mid": (fl, 11, 13, n_vert, n_in + n_out),
            "seg_closed": (it, 0, None, n_seg, seg_closed),
            "end_vertex": (it, 1, None, n_seg, end_vertex),
            "v_in": (it, 2, None, n_vert, v_in), "v_out": (it, 3, None, n_vert, v_out),
            "v_closed": (it, 4, None, n_vert, walls.closed[walls.wall_index[any_seg]])}
    out = {}
    for name, (block, lo, hi, n, values) in cols.items():
        view = block[:n, lo] if hi is None else block[:n, lo:hi]
        view[...] = values
        out[name] = view
    return out


WALL_ROW_FLOATS = 16
"""Floats of one row of :func:`wall_tables`: a, b, tangent, normal, length (segment), vertex
and the sum of its segments' normals, three unused (a row of 128 bytes, two cache lines)."""
WALL_ROW_INTS = 8
"""Integers of one row of :func:`wall_tables` (five used: 64 bytes, one cache line)."""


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
def _swept(x0, y0, vx, vy, r, h, cand, ncand, a, tang, length, normal, seg_closed, end_vertex,
           vert, v_in, v_out, v_closed, n_mid, stamp, query):
    """Earliest hit on the straight path ``x0 + v t``, ``t`` in [0, h]: (t, seg, nx, ny,
    face), ``face`` the segment of a face hit, -1 for a vertex (or no hit). ``cand[:ncand]``
    from :func:`_gather` with ``stamp``, ``query``: a vertex shared by two candidates is tested
    once, as the start of the second (vertex ``k`` starts segment ``k``)."""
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
def _features(x, y, r, cand, ncand, a, tang, length, normal, seg_closed, end_vertex, vert,
              v_in, v_out, v_closed, n_mid, fb):
    """Every contact feature closer than ``r`` (the rules of ``contact_features``, without its
    contacts of a centre inside a solid), as rows of ``fb`` (columns ``FEAT_OVERLAP`` ..
    ``FEAT_SEGMENT``): overlap, normal (2), closest point (2), kind (0 face, 1 vertex),
    attributed segment. Returns their number (at most
    ``fb.shape[0]``). Each vertex is visited once: as the start of its outgoing segment, or as
    an open end."""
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


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _before(fb, f, g):
    """Feature ``f`` comes before ``g`` in ``contact_features`` order (kind, segment)."""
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
        bf = -1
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
def _keep_energy(i, s, y_old, y_new, v, mass, cf):
    """Slot ``s``'s normal spring energy change where its overlap is measured again on the
    contact feature (``y_old`` at the piece's end, ``y_new`` on the feature found there, 0
    where the contact is lost), given back to the kinetic energy by scaling the velocity and
    counted in the slot's normal work: a piece change makes and destroys no energy
    (``docs/integrators.md``, "Energy across pieces")."""
    jump = 0.5 * cf[i, s, CF_K_N] * (y_new * y_new - y_old * y_old)
    s2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
    if jump == 0.0 or not s2 > 0.0:
        return
    f = 1.0 - 2.0 * jump / (mass[i] * s2)
    if not f > 0.0:
        return
    g = math.sqrt(f)
    v[i, 0] *= g
    v[i, 1] *= g
    cf[i, s, CF_WORK_N] += jump


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _gather(cg_lower, cg_cell, cnx, cny, cstart, citems, x0, y0, x1, y1, buf, stamp, query):
    """Candidate segments of the cells covering the box of ``(x0, y0)-(x1, y1)``, each once
    (``stamp[k] == query`` marks a segment already taken by this query)."""
    ix0, ix1, iy0, iy1 = _cells(cg_lower, cg_cell, cnx, cny, x0, y0, x1, y1)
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


@njit(cache=True, error_model="numpy")
def _phi2(z):
    """``(z - 1 + e^{-z}) / z^2``: the hot flight's :func:`phi2_series` up to
    :data:`MAX_DRAG_EXPONENT`, the closed form above (where its cancellation costs at most a
    few units in the last place)."""
    if z <= MAX_DRAG_EXPONENT:
        return phi2_series(z)
    return (z + math.expm1(-z)) / (z * z)


@njit(cache=True, error_model="numpy")
def _drag_rate(speed, d, rho_p, rho_f, mu, law, eps):
    if rho_f == 0.0:
        return 0.0
    re = rho_f * speed * d / mu
    return drag_factor(re, eps, law) * STOKES_RATE_FACTOR * mu / (rho_p * d * d)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _interp(x, xp, fp):
    """``np.interp(x, xp, fp)`` for a scalar ``x`` and increasing ``xp``, with NumPy's
    arithmetic (``compiled_base.c``: the end values outside, ``fp[j]`` on a node, else
    ``slope (x - xp[j]) + fp[j]``), allocating nothing (Numba's makes a result array)."""
    n = xp.shape[0]
    if n == 1 or x != x:
        return fp[0] if n == 1 else x
    if x < xp[0]:
        return fp[0]
    if x > xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n  # the largest j with xp[j] <= x, as NumPy's binary search
    while lo < hi:
        mid = lo + (hi - lo) // 2
        if x >= xp[mid]:
            lo = mid + 1
        else:
            hi = mid
    j = lo - 1
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    y = slope * (x - xp[j]) + fp[j]
    if y != y:  # NumPy: try from the other end, then a flat interval's value
        y = slope * (x - xp[j + 1]) + fp[j + 1]
        if y != y and fp[j] == fp[j + 1]:
            y = fp[j]
    return y


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _onset_constants(m, d, v0n, v0t, closure, rest_kind, rest_tab, overlap_frac,
                     t_col_fixed, rule):
    beta = math.atan2(v0n, v0t)
    if rest_kind == REST_POLYNOMIAL:  # Horner, as numpy.polynomial.polynomial.polyval
        e_n = 0.0
        e_t = 0.0
        for k in range(rest_tab.shape[1] - 1, -1, -1):
            e_n = e_n * beta + rest_tab[REST_E_N, k]
            e_t = e_t * beta + rest_tab[REST_E_T, k]
    elif rest_kind == REST_TABLE:  # as TableRestitution: linear in degrees
        deg = beta * DEG_PER_RAD
        e_n = _interp(deg, rest_tab[REST_ANGLE], rest_tab[REST_E_N])
        e_t = _interp(deg, rest_tab[REST_ANGLE], rest_tab[REST_E_T])
    else:
        e_n, e_t = rest_tab[REST_E_N, 0], rest_tab[REST_E_T, 0]
    lg = math.log(e_n)
    pi2 = math.pi * math.pi
    if t_col_fixed > 0.0:
        t_col = t_col_fixed
    elif rule == 1:
        theta = math.atan2(math.pi, -lg)
        shape = math.exp(lg * theta / math.pi) * math.sin(theta)
        delta = overlap_frac * d
        if closure == 1:
            t_col = delta * math.pi**3 / (v0n * (pi2 + lg * lg)) / shape
        else:
            t_col = delta * math.pi / v0n / shape
    else:
        t_col = math.pi * overlap_frac * d / v0n
    if closure == 1:
        k_n = m * pi2 / t_col**2 * (pi2 / (pi2 + lg * lg))
        duration = t_col * (1.0 + lg * lg / pi2)
    else:
        k_n = m / t_col**2 * (pi2 + lg * lg)
        duration = t_col
    eta_n = -2.0 * lg * math.sqrt(m * k_n) / math.sqrt(pi2 + lg * lg)
    psi_n = eta_n / (2.0 * m)
    omega_n = math.sqrt(k_n / m - psi_n * psi_n)
    # x = 1 - W0(e e_t) solves e^-x (1 - x) = e_t (contact.tangential): Halley's iteration
    # from a quartic fit of x(e_t) (within 0.01 on [0, 1]): three iterations instead of about
    # six of Newton's from 0
    x = TANGENTIAL_GUESS[4]
    for k in range(3, -1, -1):
        x = x * e_t + TANGENTIAL_GUESS[k]
    for _ in range(NEWTON_ITERATIONS):
        ex = math.exp(-x)
        f = ex * (1.0 - x) - e_t
        fp = ex * (x - 2.0)
        step = 2.0 * f * fp / (2.0 * fp * fp - f * ex * (3.0 - x))
        x -= step
        if abs(step) <= NEWTON_TOLERANCE:
            break
    psi_t = x / duration
    return e_n, e_t, t_col, k_n, eta_n, m * psi_t * psi_t, 2.0 * m * psi_t, psi_n, omega_n, \
        psi_t


@njit(cache=True, error_model="numpy")
def _dissipation(m, k, eta, rate, y0, yd0, y1, yd1):
    """Dashpot work ``eta int y'^2 dt`` over a piece, from the oscillator's energy balance
    ``dE/dt = -(eta + m r) y'^2`` with ``E = m y'^2 / 2 + k y^2 / 2``."""
    total = eta + m * rate
    if total <= 0.0:
        return 0.0
    de = 0.5 * m * (yd1 * yd1 - yd0 * yd0) + 0.5 * k * (y1 * y1 - y0 * y0)
    return -eta * de / total


@njit(cache=True, error_model="numpy")
def _normal_prop(t, y0, yd0, psi, om):
    dec = math.exp(-psi * t)
    c, s = math.cos(om * t), math.sin(om * t)
    b = (yd0 + psi * y0) / om
    return dec * (y0 * c + b * s), dec * (yd0 * c - (om * y0 + psi * b) * s)


@njit(cache=True, error_model="numpy")
def _tang_prop(t, w0, wd0, a, psi_t):
    g = math.sqrt(max(a * a - psi_t * psi_t, 0.0))
    gt = g * t
    if gt < SINHC_SERIES_LIMIT:
        ch = 1.0 + 0.5 * gt * gt
        sh = t * (1.0 + gt * gt / 6.0)
    else:  # cosh and sinh from one expm1 (e^gt = 1 + em), to a few ulp
        em = math.expm1(gt)
        half = 0.5 / (1.0 + em)
        ch = 1.0 + em * em * half
        sh = em * (em + 2.0) * half / g
    dec = math.exp(-a * t)
    return dec * (w0 * ch + (wd0 + a * w0) * sh), dec * (wd0 * ch - (psi_t * psi_t * w0
                                                                     + a * wd0) * sh)


FRICTION_SLIP_TOLERANCE = 1e-9
"""Relative round-off within which a slipping particle's spring force counts as at the cap:
the slide goes on (the stretch left at the cap by the last slide, ``_capped_stretch``)."""

FRICTION_MIN_PIECE = 1e-2
"""Least fraction of a piece a mode of the Coulomb cap lasts once begun (1): where the
stick and slide rules each hand the state to the other at once (a switching point both
modes leave), the switch waits this long instead of cutting pieces of no length."""

FRICTION_SAMPLES = 16
"""Points per contact piece at which the Coulomb cap's switch (stick to slip, slip to stick,
the normal force's change of sign) is looked for before its bisection."""


@njit(cache=True, error_model="numpy")
def _tang_state(t, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd):
    """Tangential displacement and speed after ``t``: the spring-dashpot's (``ms`` NaN) or,
    sliding, ``w'' + rr w' = ms (y'' + rr y')`` (Coulomb's force ``-mu_f F_n sgn(w')`` with
    ``F_n = -m (y'' + rr y')``, ``ms = mu_f sgn(w')``), in closed form from the overlap's
    ``y``, ``yd`` at ``t``."""
    if ms != ms:
        return _tang_prop(t, w0, wd0, at, psi_t)
    amp = wd0 - ms * yd0
    if rr > 0.0:
        dec = math.exp(-rr * t)
        return w0 + amp * (-math.expm1(-rr * t) / rr) + ms * (y - y0), amp * dec + ms * yd
    return w0 + amp * t + ms * (y - y0), amp + ms * yd


@njit(cache=True, error_model="numpy")
def _friction_cut(hp, mu, kn, en, kt, et, mi, y0, yd0, w0, wd0, psi, om, at, psi_t, ms, sg, rr,
                  bisections):
    """First time in ``(0, hp]`` at which the Coulomb cap switches, else ``hp``: sticking
    (``ms`` NaN), when ``|F_t|`` exceeds ``mu max(F_n, 0)``; sliding (``ms = mu sg`` or 0
    while the normal force pulls, ``sg`` the slip's sign), when the slip stops or the normal
    force changes sign or the slip would no longer hold the spring at the cap (``_slip_rate``;
    ``docs/concave_contacts.md``)."""
    fn0 = kn * y0 + en * yd0
    lo = 0.0
    hi = -1.0
    for j in range(1, FRICTION_SAMPLES + 1):
        t = hp * j / FRICTION_SAMPLES
        y, yd = _normal_prop(t, y0, yd0, psi, om)
        w, wd = _tang_state(t, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        if _switched(mu, kn, en, kt, et, mi, psi, om, fn0, ms, sg, y, yd, w, wd):
            hi = t
            break
        lo = t
    if hi < 0.0:
        return hp
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        y, yd = _normal_prop(mid, y0, yd0, psi, om)
        w, wd = _tang_state(mid, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        if _switched(mu, kn, en, kt, et, mi, psi, om, fn0, ms, sg, y, yd, w, wd):
            hi = mid
        else:
            lo = mid
    return max(hi, FRICTION_MIN_PIECE * hp)


@njit(cache=True, error_model="numpy")
def _slide_mode(mu, kn, en, kt, et, mi, psi, om, y0, yd0, w0, wd0):
    """``(ms, sg, w0)`` of a piece starting at ``(y0, yd0, w0, wd0)``: sliding (``ms = mu
    sg``, 0 while the normal force pulls; ``sg`` the slip's sign) where the particle slips,
    the spring-dashpot's force is at the cap ``mu max(F_n, 0)`` or beyond and would outgrow
    it (``_slip_rate``); else sticking (NaN), the stretch ``w0`` reset to the cap where the
    force is beyond it (a slide of no duration: at onset, the dashpot's alone)."""
    fn = kn * y0 + en * yd0
    cap = mu * max(fn, 0.0)
    force = abs(kt * w0 + et * wd0)
    if wd0 == 0.0 or force < cap * (1.0 - FRICTION_SLIP_TOLERANCE):
        return np.nan, 0.0, w0
    sg = 1.0 if wd0 > 0.0 else -1.0
    if _slip_rate(mu, kn, en, kt, et, mi, psi, om, y0, yd0, wd0) < 0.0:
        # at or over the cap but the cap outgrows the trial force: a slide of no duration,
        # the stretch reset to the cap, then the spring
        return np.nan, 0.0, _capped_stretch(mu, sg, kn, en, kt, et, y0, yd0, wd0)
    return (mu * sg if fn > 0.0 else 0.0), sg, w0


@njit(cache=True, error_model="numpy")
def _capped_stretch(mu, sg, kn, en, kt, et, y, yd, wd):
    """The spring's stretch after a slide: its force with the dashpot's at the cap,
    ``-k_t w - eta_t w' = -sg mu max(F_n, 0)``."""
    return (sg * mu * max(kn * y + en * yd, 0.0) - et * wd) / kt


@njit(cache=True, error_model="numpy")
def _switched(mu, kn, en, kt, et, mi, psi, om, fn0, ms, sg, y, yd, w, wd):
    fn = kn * y + en * yd
    if ms != ms:
        return abs(kt * w + et * wd) > mu * max(fn, 0.0)
    return (sg * wd <= 0.0 or (fn > 0.0) != (fn0 > 0.0)
            or _slip_rate(mu, kn, en, kt, et, mi, psi, om, y, yd, wd) < 0.0)


@njit(cache=True, error_model="numpy")
def _slip_rate(mu, kn, en, kt, et, mi, psi, om, y, yd, wd):
    """How fast the spring-dashpot's force would outgrow the cap were the slide to stop now
    (N/s): ``k_t |w'| - eta_t mu F_n / m - mu dF_n/dt``; the particle slides while it is not
    negative (Cundall and Strack's trial force, in continuous time)."""
    fn = kn * y + en * yd
    if fn <= 0.0:
        return kt * abs(wd)
    ydd = -2.0 * psi * yd - (om * om + psi * psi) * y
    return kt * abs(wd) - et * mu * fn / mi - mu * (kn * yd + en * ydd)


@njit(cache=True, error_model="numpy")
def _single_eval(hmax, y0, yd0, w0, wd0, psi, om, at, psi_t):
    """Slot 0's exact piece of at most ``hmax``, shortened to the overlap's return to zero:
    (h, ending, y1, yd1, w1, wd1, largest overlap inside)."""
    phi = math.atan2(y0, (yd0 + psi * y0) / om)
    t_exit = (math.pi - phi) / om
    ending = t_exit <= hmax
    hp = t_exit if ending else hmax
    y1, yd1 = _normal_prop(hp, y0, yd0, psi, om)
    if ending:
        y1 = 0.0
    w1, wd1 = _tang_prop(hp, w0, wd0, at, psi_t)
    t_star = (math.atan2(om, psi) - phi) / om
    peak = max(y1, 0.0)
    if 0.0 < t_star < hp:
        ys, _ = _normal_prop(t_star, y0, yd0, psi, om)
        peak = max(peak, ys)
    return hp, ending, y1, yd1, w1, wd1, peak


@njit(cache=True, error_model="numpy")
def _gap(x, y, vertex, px, py, fnx, fny, r):
    rx, ry = x - px, y - py
    if vertex:
        return math.hypot(rx, ry) - r
    return rx * fnx + ry * fny - r


@njit(cache=True, error_model="numpy")
def _touch_time(x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t, vertex, px,
                py, fnx, fny, r, h, bisections, touch_tol, ms, rr):
    """When slot 0's piece brings the surface to a new feature (``_touch_times``; sliding
    where ``ms`` is not NaN, ``_tang_state``); ``inf`` where it does not: touching it already
    (within ``touch_tol``) but moving away, and still moving away at the piece's end.

    Touching it already at the start is a touch at once (0) only where the centre moves
    towards it; moving away (a slot just ended there, or a corner's second face grazed), the
    touch is its return: after the gap's largest value (where its rate turns negative, by
    bisection), where the gap closes again (a touch at once there would open a slot with
    no overlap, moving away, ended at once: a piece of no length, repeated)."""
    lo, hi = 0.0, h
    receding = False
    if _gap(x0x, x0y, vertex, px, py, fnx, fny, r) <= 0.0:
        if _gap_rate(0.0, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t,
                     vertex, px, py, fnx, fny, ms, rr) <= 0.0:
            return 0.0
        if _gap_rate(h, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t,
                     vertex, px, py, fnx, fny, ms, rr) > 0.0:
            return np.inf
        for _ in range(bisections):
            mid = 0.5 * (lo + hi)
            if _gap_rate(mid, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t,
                         vertex, px, py, fnx, fny, ms, rr) > 0.0:
                lo = mid
            else:
                hi = mid
        y, yd = _normal_prop(lo, y0, yd0, psi, om)
        w, _ = _tang_state(lo, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        if _gap(x0x + (-(y - y0) * nx + (w - w0) * tx), x0y + (-(y - y0) * ny + (w - w0) * ty),
                vertex, px, py, fnx, fny, r) <= 0.0:
            return hi  # never parted beyond round-off: the touch is where it turns back
        hi = h
        receding = True
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        y, yd = _normal_prop(mid, y0, yd0, psi, om)
        w, _ = _tang_state(mid, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        xx = x0x + (-(y - y0) * nx + (w - w0) * tx)
        yy = x0y + (-(y - y0) * ny + (w - w0) * ty)
        if _gap(xx, yy, vertex, px, py, fnx, fny, r) > 0.0:
            lo = mid
        else:
            hi = mid
    if receding or (_gap(x0x, x0y, vertex, px, py, fnx, fny, r) > 0.0 and hi > touch_tol * h):
        return hi
    return 0.0


@njit(cache=True, error_model="numpy")
def _gap_rate(t, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t, vertex, px,
              py, fnx, fny, ms, rr):
    """The rate of :func:`_gap` to a feature at time ``t`` of slot 0's piece (sliding where
    ``ms`` is not NaN, ``_tang_state``)."""
    y, yd = _normal_prop(t, y0, yd0, psi, om)
    w, wd = _tang_state(t, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
    vx, vy = -yd * nx + wd * tx, -yd * ny + wd * ty
    if not vertex:
        return vx * fnx + vy * fny
    rx = x0x + (-(y - y0) * nx + (w - w0) * tx) - px
    ry = x0y + (-(y - y0) * ny + (w - w0) * ty) - py
    d = math.hypot(rx, ry)
    return (vx * rx + vy * ry) / d if d > 0.0 else 0.0


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _expm(m, out, b, t, degree, norm_max, max_sq):
    """``out = exp(m)`` of one matrix, by scaling and squaring of a Taylor polynomial (``b``,
    ``t`` scratch)."""
    k = m.shape[0]
    norm = 0.0
    for i in range(k):
        row = 0.0
        for j in range(k):
            row += abs(m[i, j])
        if row > norm:
            norm = row
    s = 0
    if norm > norm_max:
        lg = math.log2(norm / norm_max)
        s = max_sq if lg > max_sq else int(math.ceil(lg))
    sc = 2.0**s
    for i in range(k):
        for j in range(k):
            b[i, j] = m[i, j] / sc
            out[i, j] = (1.0 if i == j else 0.0) + b[i, j] / degree
    for jj in range(degree - 1, 0, -1):
        _matmul(b, out, t)
        for i in range(k):
            for j in range(k):
                out[i, j] = (1.0 if i == j else 0.0) + t[i, j] / jj
    for _ in range(s):
        _matmul(out, out, t)
        for i in range(k):
            for j in range(k):
                out[i, j] = t[i, j]


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _matmul(p, q, out):
    k = p.shape[0]
    for i in range(k):
        for j in range(k):
            acc = 0.0
            for m in range(k):
                acc += p[i, m] * q[m, j]
            out[i, j] = acc


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _pair_system(mi, h, nrm, y0, w0, kn, en, kt, et, rate, ux, uy, gvx, gvy, v0x, v0y, am, z0):
    """The linear system of one particle's two-contact piece (both normals frozen): fills
    ``am`` (5, 5) and ``z0``; returns the speed scale."""
    # the 2 x 2 stiffness and damping, summed over the two contacts (entries as scalars:
    # this helper allocates nothing)
    s00 = s01 = s10 = s11 = 0.0
    d00 = d01 = d10 = d11 = 0.0
    gx = 0.0
    gy = 0.0
    for s in range(2):
        n0, n1 = nrm[s, 0], nrm[s, 1]
        t0, t1 = -n1, n0
        s00 += kn[s] * (n0 * n0) + kt[s] * (t0 * t0)
        s01 += kn[s] * (n0 * n1) + kt[s] * (t0 * t1)
        s10 += kn[s] * (n1 * n0) + kt[s] * (t1 * t0)
        s11 += kn[s] * (n1 * n1) + kt[s] * (t1 * t1)
        d00 += en[s] * (n0 * n0) + et[s] * (t0 * t0)
        d01 += en[s] * (n0 * n1) + et[s] * (t0 * t1)
        d10 += en[s] * (n1 * n0) + et[s] * (t1 * t0)
        d11 += en[s] * (n1 * n1) + et[s] * (t1 * t1)
        gx += (kn[s] * y0[s]) * n0 - (kt[s] * w0[s]) * t0
        gy += (kn[s] * y0[s]) * n1 - (kt[s] * w0[s]) * t1
    d00 += mi * rate
    d11 += mi * rate
    gx = gx / mi + rate * ux + gvx
    gy = gy / mi + rate * uy + gvy
    scale = math.hypot(v0x, v0y) + h * math.hypot(gx, gy)
    if not scale > 0.0:
        scale = 1.0
    am[:, :] = 0.0
    am[0, 2] = 1.0
    am[1, 3] = 1.0
    hh, h1 = h * h / mi, h / mi
    am[2, 0], am[2, 1], am[3, 0], am[3, 1] = -s00 * hh, -s01 * hh, -s10 * hh, -s11 * hh
    am[2, 2], am[2, 3], am[3, 2], am[3, 3] = -d00 * h1, -d01 * h1, -d10 * h1, -d11 * h1
    am[2, 4] = gx * (h / scale)
    am[3, 4] = gy * (h / scale)
    z0[0] = 0.0
    z0[1] = 0.0
    z0[2] = v0x / scale
    z0[3] = v0y / scale
    z0[4] = 1.0
    return scale


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _pair_state(am, z0, frac, z, w5, e5, b5, t5, degree, norm_max, max_sq):
    """``z = exp(A frac) z0``."""
    for p in range(5):
        for q in range(5):
            w5[p, q] = am[p, q] * frac
    _expm(w5, e5, b5, t5, degree, norm_max, max_sq)
    for p in range(5):
        acc = 0.0
        for q in range(5):
            acc += e5[p, q] * z0[q]
        z[p] = acc


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _pair_gram(am, z0, frac, z, gram, w10, e10, b10, t10, degree, norm_max, max_sq):
    """``z(frac)`` and ``int_0^frac z z^T dtau`` of the two-contact piece's linear flow."""
    w10[:, :] = 0.0
    for p in range(5):
        for q in range(5):
            w10[p, q] = -am[p, q] * frac
            w10[p, 5 + q] = z0[p] * z0[q] * frac
            w10[5 + p, 5 + q] = am[q, p] * frac
    _expm(w10, e10, b10, t10, degree, norm_max, max_sq)
    for p in range(5):
        acc = 0.0
        for q in range(5):
            acc += e10[5 + q, 5 + p] * z0[q]
        z[p] = acc
        for q in range(5):
            acc = 0.0
            for m in range(5):
                acc += e10[5 + m, 5 + p] * e10[m, 5 + q]
            gram[p, q] = acc


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _set_constants(i, s, vx, vy, nx, ny, floor_frac, mass, diam, cf, closure, rest_kind,
                   rest_tab, overlap_frac, t_col_fixed, rule, hold):
    """Close slot ``s``'s contact constants from the onset velocity (from the speed where
    ``floor_frac > 0``; the normal speed raised to ``hold`` at the impact angle)."""
    vn = vx * nx + vy * ny
    tx, ty = vx - vn * nx, vy - vn * ny
    v0n = max(-vn, 0.0)
    v0t = math.hypot(tx, ty)
    if floor_frac > 0.0:
        speed = math.hypot(vx, vy)
        v0n = max(v0n, floor_frac * speed)
        lam = speed / v0n if v0n > 0.0 else 1.0
        v0n, v0t = lam * v0n, lam * v0t
    if hold > v0n and v0n > 0.0:
        v0t = v0t * (hold / v0n)
        v0n = hold
    (cf[i, s, CF_E_N], cf[i, s, CF_E_T], cf[i, s, CF_T_COL], cf[i, s, CF_K_N],
     cf[i, s, CF_ETA_N], cf[i, s, CF_K_T], cf[i, s, CF_ETA_T], cf[i, s, CF_PSI_N],
     cf[i, s, CF_OMEGA_N], cf[i, s, CF_PSI_T]) = _onset_constants(
        mass[i], diam[i], v0n, v0t, closure, rest_kind, rest_tab, overlap_frac,
        t_col_fixed, rule)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _concave_floor(i, k, nx, ny, v, mass, diam, cf, overlap_frac, tang, length, end_vertex,
                   v_in):
    """Raise slot 0's rates where its onset face ``k`` bends towards the particle (normal
    ``(nx, ny)``): ``contact.collision_time.curvature_stiffness_factor`` with the curvature of
    the centre's path at the face's more concave end (its turn over the mean length of the
    two segments, ``concave_path_curvature``); rates times ``lambda``, stiffnesses times
    ``lambda^2``, so the targets are kept (``docs/concave_contacts.md``)."""
    r = 0.5 * diam[i]
    side = 1.0 if -tang[k, 1] * nx + tang[k, 0] * ny >= 0.0 else -1.0
    kappa = 0.0
    for end in range(2):
        q = v_in[k] if end == 0 else end_vertex[k]
        if q < 0 or q >= tang.shape[0]:
            continue
        cross = tang[k, 0] * tang[q, 1] - tang[k, 1] * tang[q, 0]
        rise = side * cross if end == 1 else -side * cross
        if rise <= 0.0:
            continue
        turn = math.atan2(abs(cross), tang[k, 0] * tang[q, 0] + tang[k, 1] * tang[q, 1])
        bend = 0.5 * (length[k] + length[q]) / turn
        kappa = max(kappa, 1.0 / max(bend - r, CONCAVE_RADIUS_FLOOR * r))
    if kappa == 0.0:
        return
    vn = v[i, 0] * nx + v[i, 1] * ny
    vtx, vty = v[i, 0] - vn * nx, v[i, 1] - vn * ny
    b = ((1.0 + cf[i, 0, CF_E_N]) * (vtx * vtx + vty * vty) * kappa
         / (cf[i, 0, CF_K_N] / mass[i] * overlap_frac * diam[i]))
    lam = 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * b))
    cf[i, 0, CF_T_COL] /= lam
    for c in (CF_K_N, CF_K_T):
        cf[i, 0, c] *= lam * lam
    for c in (CF_ETA_N, CF_ETA_T, CF_PSI_N, CF_OMEGA_N, CF_PSI_T):
        cf[i, 0, c] *= lam


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _open_slot(i, s, nx, ny, seg, rate, t_now, floor_frac, mass, diam, v, x, in_contact,
               c_slots, c_element, c_wall, c_normal, c_stretch, c_v_in, c_n_in, c_x_in, c_steps,
               cf, element_of, wall_of, closure, rest_kind, rest_tab, overlap_frac,
               t_col_fixed, rule, hold):
    """Open contact slot ``s`` of particle ``i`` (from flight
    with ``floor_frac = 0``, from the speed otherwise)."""
    _set_constants(i, s, v[i, 0], v[i, 1], nx, ny, floor_frac, mass, diam, cf, closure,
                   rest_kind, rest_tab, overlap_frac, t_col_fixed, rule, hold)
    in_contact[i] = True
    c_slots[i] = s + 1
    c_element[i, s] = element_of[seg]
    c_wall[i, s] = wall_of[element_of[seg]]
    c_normal[i, s, 0], c_normal[i, s, 1] = nx, ny
    c_n_in[i, s, 0], c_n_in[i, s, 1] = nx, ny
    c_v_in[i, s, 0], c_v_in[i, s, 1] = v[i, 0], v[i, 1]
    c_x_in[i, s, 0], c_x_in[i, s, 1] = x[i, 0], x[i, 1]
    c_stretch[i, s, 0] = 0.0
    c_stretch[i, s, 1] = 0.0
    c_steps[i, s] = 0
    cf[i, s, CF_DRAG_RATE] = rate
    cf[i, s, CF_T_ONSET] = t_now
    cf[i, s, CF_WORK_N] = 0.0
    cf[i, s, CF_WORK_T] = 0.0
    cf[i, s, CF_MAX_OVERLAP] = 0.0
    cf[i, s, CF_OVERLAP] = 0.0
    cf[i, s, CF_FACE] = -1.0


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _half_turn_tan(k, q, tang):
    """``face_pieces.half_turn_tangent`` of segments ``k`` and ``q``."""
    cos = tang[k, 0] * tang[q, 0] + tang[k, 1] * tang[q, 1]
    sin = abs(tang[k, 0] * tang[q, 1] - tang[k, 1] * tang[q, 0])
    den = 1.0 + cos
    return sin / den if den > 0.0 else np.inf


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _face_time(px, py, k, tx, ty, w0, wd0, at, psi_t, a, tang, length, end_vertex,
               v_in):
    """``face_pieces.face_piece_time(*face_rooms(...), ...)`` for the centre ``(px, py)`` on
    face ``k``, in the contact frame of tangent ``(tx, ty)``."""
    rx, ry = px - a[k, 0], py - a[k, 1]
    along = rx * tang[k, 0] + ry * tang[k, 1]
    signed = -rx * tang[k, 1] + ry * tang[k, 0]
    height = abs(signed)
    side = 1.0 if signed >= 0.0 else -1.0
    room_start = np.inf
    room_end = np.inf
    prev = v_in[k]
    nxt = end_vertex[k]
    for end in range(2):
        q = prev if end == 0 else (nxt if nxt < a.shape[0] else -1)
        gap = along if end == 0 else length[k] - along
        if q >= 0:
            # the neighbour leaves the shared vertex along +t_q (end) or -t_q (start); it
            # bends towards the centre's side (a concave end) where that has t . n_side > 0
            rise = side * (tang[q, 1] * tang[k, 0] - tang[q, 0] * tang[k, 1])
            if end == 0:
                rise = -rise
            if rise > 0.0:
                t2 = _half_turn_tan(k, q, tang)
                gap = -np.inf if t2 == np.inf else gap - height * t2
        if end == 0:
            room_start = gap
        else:
            room_end = gap
    c = 1.0 if tx * tang[k, 0] + ty * tang[k, 1] >= 0.0 else -1.0
    u0 = c * wd0
    ahead = 1.0 if u0 >= 0.0 else -1.0
    wf = ahead * c * w0
    speed = abs(u0)
    if ahead > 0.0:
        room_ahead, room_behind = room_end, room_start
    else:
        room_ahead, room_behind = room_start, room_end
    v_max = math.sqrt(speed * speed + psi_t * psi_t * wf * wf)
    if v_max <= 0.0:
        return np.inf
    t_ahead = max(room_ahead, 0.0) / v_max
    reach = v_max / psi_t if psi_t > 0.0 else np.inf
    if reach + wf <= room_behind:
        return t_ahead
    # face_pieces.reversal_time
    b = psi_t * psi_t * wf + at * speed
    g = math.sqrt(max(at * at - psi_t * psi_t, 0.0))
    if b <= 0.0:
        t_rev = np.inf
    elif speed <= 0.0:
        t_rev = 0.0
    elif g > 0.0:
        z = g * (speed / b)
        t_rev = math.atanh(z) / g if z < 1.0 else np.inf
    else:
        t_rev = speed / b
    return min(t_ahead, t_rev + max(room_behind, 0.0) / v_max)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _end_slots(i, ended, t_now, x, v, in_contact, c_slots, c_element, c_wall, c_normal,
               c_stretch, c_v_in, c_n_in, c_x_in, c_steps, cf, ev, n_ev):
    """Write the events of particle ``i``'s slots with ``ended[s] == 1`` and close them; a
    remaining slot 1 moves to slot 0. Event ``k`` is ``ev[k // B, :, k % B]`` (``B`` =
    ``ev.shape[2]``, :data:`EVENT_BLOCK`: blocks of events, a row per field in each); ``x[i]``
    is the centre at the contact's end (``EV_X_END``). Returns the new event count."""
    n_end = 0
    for s in range(ended.shape[0]):
        if ended[s] == 0:
            continue
        n_end += 1
        if n_ev < ev.shape[0] * ev.shape[2]:
            e = ev[n_ev // ev.shape[2]]
            k = n_ev % ev.shape[2]
            e[EV_PARTICLE, k] = i
            e[EV_ELEMENT, k] = c_element[i, s]
            e[EV_WALL, k] = c_wall[i, s]
            e[EV_T_ONSET, k] = cf[i, s, CF_T_ONSET]
            e[EV_T_END, k] = t_now
            e[EV_X_ONSET, k], e[EV_Y_ONSET, k] = c_x_in[i, s, 0], c_x_in[i, s, 1]
            e[EV_VX_IN, k], e[EV_VY_IN, k] = c_v_in[i, s, 0], c_v_in[i, s, 1]
            e[EV_VX_OUT, k], e[EV_VY_OUT, k] = v[i, 0], v[i, 1]
            e[EV_NX, k], e[EV_NY, k] = c_n_in[i, s, 0], c_n_in[i, s, 1]
            e[EV_WORK_NORMAL, k] = cf[i, s, CF_WORK_N]
            e[EV_WORK_TANGENTIAL, k] = cf[i, s, CF_WORK_T]
            e[EV_MAX_OVERLAP, k] = cf[i, s, CF_MAX_OVERLAP]
            e[EV_STEPS, k] = c_steps[i, s]
            e[EV_E_N_TARGET, k], e[EV_E_T_TARGET, k] = cf[i, s, CF_E_N], cf[i, s, CF_E_T]
            e[EV_X_END, k], e[EV_Y_END, k] = x[i, 0], x[i, 1]
        n_ev += 1
        cf[i, s, CF_OVERLAP] = 0.0
    if n_end == 0:
        return n_ev
    if ended[0] == 1 and ended[1] == 0 and c_slots[i] == 2:
        c_element[i, 0] = c_element[i, 1]
        c_wall[i, 0] = c_wall[i, 1]
        c_steps[i, 0] = c_steps[i, 1]
        for q in range(2):
            c_normal[i, 0, q] = c_normal[i, 1, q]
            c_stretch[i, 0, q] = c_stretch[i, 1, q]
            c_v_in[i, 0, q] = c_v_in[i, 1, q]
            c_n_in[i, 0, q] = c_n_in[i, 1, q]
            c_x_in[i, 0, q] = c_x_in[i, 1, q]
        for q in range(cf.shape[2]):
            cf[i, 0, q] = cf[i, 1, q]
    c_slots[i] -= n_end
    in_contact[i] = c_slots[i] > 0
    return n_ev


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _best_new(fb, nf, fcont, r, touch_tol, need_over):
    """The deepest feature that continues no slot (``fcont == 0``), with an overlap above
    ``touch_tol r`` where ``need_over``; ties: ``contact_features`` order. -1 if none."""
    bf = -1
    for f in range(nf):
        if fcont[f] == 1 or (need_over and not fb[f, FEAT_OVERLAP] > touch_tol * r):
            continue
        if bf < 0 or fb[f, FEAT_OVERLAP] > fb[bf, FEAT_OVERLAP] or (
                fb[f, FEAT_OVERLAP] == fb[bf, FEAT_OVERLAP] and _before(fb, f, bf)):
            bf = f
    return bf


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _substep(i, paper, h_left, t_now, steps_per_contact, r, ux, uy, gvx, gvy, x, v, mass,
             diam, c_slots, c_steps, c_normal, c_stretch, c_v_in, c_n_in, c_x_in, cf, nrm,
             act, forced, y0p, w0p, y1p, w1p, knp, enp, ktp, etp, vn0p, vt0p, fn0p, ft0p,
             endg, closure, rest_kind, rest_tab, overlap_frac, t_col_fixed, rule,
             floor_frac):
    """One sub-step of the ``paper`` or ``verlet`` contact of particle ``i``: moves it,
    updates its slots' works, overlaps and stretches, sets ``endg[s]`` for slots whose overlap
    returned to zero, returns the sub-step's length. The features are found again by the caller."""
    mi = mass[i]
    ns = c_slots[i]
    for s in range(2):
        act[s] = 1 if s < ns else 0
        endg[s] = 0
    if paper:  # constants and v_0 at the first sub-step with delta_n > 0
        for s in range(ns):
            if c_steps[i, s] == 0 and cf[i, s, CF_OVERLAP] > 0.0:
                _set_constants(i, s, v[i, 0], v[i, 1], c_normal[i, s, 0], c_normal[i, s, 1],
                               floor_frac if ns == 2 else 0.0, mass, diam, cf, closure,
                               rest_kind, rest_tab, overlap_frac, t_col_fixed, rule, 0.0)
                c_v_in[i, s, 0], c_v_in[i, s, 1] = v[i, 0], v[i, 1]
                c_n_in[i, s, 0], c_n_in[i, s, 1] = c_normal[i, s, 0], c_normal[i, s, 1]
                c_x_in[i, s, 0], c_x_in[i, s, 1] = x[i, 0], x[i, 1]
                cf[i, s, CF_T_ONSET] = t_now
                c_stretch[i, s, 0], c_stretch[i, s, 1] = 0.0, 0.0
                cf[i, s, CF_WORK_N], cf[i, s, CF_WORK_T] = 0.0, 0.0
                cf[i, s, CF_MAX_OVERLAP] = 0.0
    v0x, v0y = v[i, 0], v[i, 1]
    t_col = np.inf
    fcx0, fcy0, fcx1, fcy1 = 0.0, 0.0, 0.0, 0.0
    for s in range(2):
        nrm[s, 0], nrm[s, 1] = c_normal[i, s, 0], c_normal[i, s, 1]
        if act[s] == 0:
            y0p[s] = w0p[s] = knp[s] = enp[s] = ktp[s] = etp[s] = 0.0
            forced[s] = 0
            continue
        n0, n1 = nrm[s, 0], nrm[s, 1]
        t0, t1 = -n1, n0
        y0p[s] = cf[i, s, CF_OVERLAP]
        w0p[s] = c_stretch[i, s, 0] * t0 + c_stretch[i, s, 1] * t1
        forced[s] = 1 if (not paper or y0p[s] > 0.0) else 0
        if forced[s] == 1:
            knp[s], enp[s] = cf[i, s, CF_K_N], cf[i, s, CF_ETA_N]
            ktp[s], etp[s] = cf[i, s, CF_K_T], cf[i, s, CF_ETA_T]
        else:
            knp[s] = enp[s] = ktp[s] = etp[s] = 0.0
        t_col = min(t_col, cf[i, s, CF_T_COL])
        vn0p[s] = v0x * n0 + v0y * n1
        vt0p[s] = v0x * t0 + v0y * t1
        fn0p[s] = knp[s] * y0p[s] - enp[s] * vn0p[s]
        ft0p[s] = -ktp[s] * w0p[s] - etp[s] * vt0p[s]
        if s == 0:
            fcx0, fcy0 = fn0p[s] * n0 + ft0p[s] * t0, fn0p[s] * n1 + ft0p[s] * t1
        else:
            fcx1, fcy1 = fn0p[s] * n0 + ft0p[s] * t0, fn0p[s] * n1 + ft0p[s] * t1
    h = min(h_left, t_col / steps_per_contact)
    rr = cf[i, 0, CF_DRAG_RATE]
    mr = mi * rr
    f0x = (fcx0 + fcx1) + mr * (ux - v0x) + mi * gvx
    f0y = (fcy0 + fcy1) + mr * (uy - v0y) + mi * gvy
    if paper:
        v1x = v0x + (h / mi) * f0x
        v1y = v0y + (h / mi) * f0y
        dxx = h * (0.5 * (v0x + v1x))
        dxy = h * (0.5 * (v0y + v1y))
    else:
        vhx = v0x + (0.5 * h / mi) * f0x
        vhy = v0y + (0.5 * h / mi) * f0y
        dxx, dxy = h * vhx, h * vhy
        cut = np.inf
        for s in range(2):
            if act[s] == 0 or not y0p[s] > 0.0:
                continue
            n0, n1 = nrm[s, 0], nrm[s, 1]
            if y0p[s] - (dxx * n0 + dxy * n1) <= 0.0:
                aa = 0.5 * (f0x * n0 + f0y * n1) / mi
                disc = max(vn0p[s] * vn0p[s] + 4.0 * aa * y0p[s], 0.0)
                root = 2.0 * y0p[s] / (vn0p[s] + math.sqrt(disc))
                if root >= 0.0 and root < np.inf:
                    endg[s] = 1
                    y1p[s] = root
                    cut = min(cut, root)
        if cut < h:
            h = cut
        for s in range(2):
            if endg[s] == 1:
                endg[s] = 1 if y1p[s] <= h else 0
        vhx = v0x + (0.5 * h / mi) * f0x
        vhy = v0y + (0.5 * h / mi) * f0y
        dxx, dxy = h * vhx, h * vhy
    for s in range(2):
        if act[s] == 0:
            y1p[s] = w1p[s] = 0.0
            continue
        n0, n1 = nrm[s, 0], nrm[s, 1]
        y1p[s] = 0.0 if endg[s] == 1 else y0p[s] - (dxx * n0 + dxy * n1)
        w1p[s] = w0p[s] + (dxx * -n1 + dxy * n0)
    if paper:
        for s in range(2):
            if act[s] == 1 and y1p[s] <= 0.0:
                endg[s] = 1
    else:
        a = 0.5 * h / mi
        c00, c01, c11 = 0.0, 0.0, 0.0
        fsx0, fsy0, fsx1, fsy1 = 0.0, 0.0, 0.0, 0.0
        for s in range(2):
            if act[s] == 0:
                continue
            n0, n1 = nrm[s, 0], nrm[s, 1]
            t0, t1 = -n1, n0
            c00 += enp[s] * n0 * n0 + etp[s] * t0 * t0
            c01 += enp[s] * n0 * n1 + etp[s] * t0 * t1
            c11 += enp[s] * n1 * n1 + etp[s] * t1 * t1
            fx = (knp[s] * y1p[s]) * n0 - (ktp[s] * w1p[s]) * t0
            fy = (knp[s] * y1p[s]) * n1 - (ktp[s] * w1p[s]) * t1
            if s == 0:
                fsx0, fsy0 = fx, fy
            else:
                fsx1, fsy1 = fx, fy
        rhx = vhx + a * (((fsx0 + fsx1) + mr * ux) + mi * gvx)
        rhy = vhy + a * (((fsy0 + fsy1) + mr * uy) + mi * gvy)
        m00 = 1.0 + a * (c00 + mr)
        m01 = a * c01
        m11 = 1.0 + a * (c11 + mr)
        det = m00 * m11 - m01 * m01
        v1x = (m11 * rhx - m01 * rhy) / det
        v1y = (m00 * rhy - m01 * rhx) / det
    for s in range(2):
        if act[s] == 0:
            continue
        n0, n1 = nrm[s, 0], nrm[s, 1]
        t0, t1 = -n1, n0
        vn1 = v1x * n0 + v1y * n1
        vt1 = v1x * t0 + v1y * t1
        if forced[s] == 1:
            if paper:
                dwn = -h * fn0p[s] * (0.5 * (vn0p[s] + vn1))
                dwt = -h * ft0p[s] * (0.5 * (vt0p[s] + vt1))
                peak = y0p[s]
            else:
                fn1 = knp[s] * y1p[s] - enp[s] * vn1
                ft1 = -ktp[s] * w1p[s] - etp[s] * vt1
                dwn = -0.5 * h * (fn0p[s] * vn0p[s] + fn1 * vn1)
                dwt = -0.5 * h * (ft0p[s] * vt0p[s] + ft1 * vt1)
                peak = y1p[s]
            cf[i, s, CF_WORK_N] += dwn
            cf[i, s, CF_WORK_T] += dwt
            cf[i, s, CF_MAX_OVERLAP] = max(cf[i, s, CF_MAX_OVERLAP], peak)
            c_steps[i, s] += 1
        c_stretch[i, s, 0], c_stretch[i, s, 1] = w1p[s] * t0, w1p[s] * t1
        cf[i, s, CF_OVERLAP] = y1p[s]
    x[i, 0] += dxx
    x[i, 1] += dxy
    v[i, 0], v[i, 1] = v1x, v1y
    return h


ADVANCE_WS_FLOATS = (MAX_FEATURES * FEATURE_FIELDS + 2 * 2 + 12 * 2 + 6 * 5 * 5 + 2 * 5
                     + 4 * 10 * 10)
"""Floats of :func:`advance`'s workspace, in the order it carves them: the feature table
(``MAX_FEATURES`` x ``FEATURE_FIELDS``), two normals (2 x 2), twelve pairs of per-contact
scalars, six 5 x 5 and two 5-vectors, and four 10 x 10 matrices of the two-contact exponential."""
ADVANCE_WS_INTS = 2 * MAX_FEATURES + 6 * 2
"""Integers of :func:`advance`'s workspace besides two per wall segment (the candidate list
and its stamps): two feature flags each, and six pairs of per-contact flags."""


@njit(cache=True, error_model="numpy")
def advance_workspace(n_segments):
    """The workspace of :func:`advance` (floats, integers) for ``n_segments`` wall segments;
    made once by its caller, so that ``advance`` allocates nothing (and is compiled without
    reference counting)."""
    return (np.zeros(ADVANCE_WS_FLOATS),
            np.zeros(ADVANCE_WS_INTS + 2 * n_segments, dtype=np.int64))


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def advance(idx, t_end_step, remaining, x, v, diam, mass, rho_p, status, in_contact, c_slots,
            c_element, c_wall, c_normal, c_stretch, c_v_in, c_n_in, c_x_in, c_steps, cf,
            element_of, wall_of, gas_u, gas_eps, grav, rho_f, mu, drag_law, drag_k, gas_uniform,
            closure,
            rest_kind, rest_tab, overlap_frac, t_col_fixed, rule, steps_per_contact, integ,
            rules, a, b, tang, normal, length, seg_closed, end_vertex, vert, v_in, v_out, v_closed,
            n_mid, dg, dg_lower, dg_spacing, cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items,
            ev, ev0, max_pieces, known, lead, wsf, wsi):
    """Advance particles ``idx`` through their ``remaining`` time (see module docstring).

    The contact state has a slot axis (``c_slots[i]`` active, see ``ParticleArrays``); ``cf[i, s]``
    holds slot ``s``'s floats in the columns ``CF_E_N`` .. ``CF_FACE`` of
    :mod:`particle_erosion.engine.layout` (``CONTACT_FIELDS``: the onset constants, drag rate, onset
    time, works, largest and current overlap, face). ``rules`` are the two-contact constants
    and the friction cap (``RULE_*`` of :mod:`particle_erosion.engine.layout`). ``integ``: the
    contact integrator, 0
    ``exact``, 1 ``paper``, 2 ``verlet`` (sub-stepped, :func:`_substep`). Events go to ``ev`` from
    event ``ev0`` on (in blocks, :func:`_end_slots`); returns the number of events, or -1 - i if
    particle ``i`` needed more than ``max_pieces`` pieces. ``drag_k[i]`` = (``rho_f d / mu``, ``18
    mu / (rho_p d^2)``): the factors of the flight's drag rate; ``gas_uniform``: every row of
    ``gas_u`` is the same (only row 0 is read). ``known[ii]`` (columns ``KNOWN_FRAC`` ..
    ``KNOWN_FACE``, as many as ``idx`` or none) is the swept test's hit :func:`settle_slots` found
    on particle ``idx[ii]``'s flight this step (``frac < 0``: none): its first flight takes it
    instead of testing the same chord again. ``lead`` (s): how far past the step's end a contact may
    run (``contact.lead_steps`` times ``dt``; 0 for ``paper`` and ``verlet``; not where the gas
    moves or gravity acts): a contact piece has ``remaining + lead``, and a particle ends the step
    with ``remaining`` down to ``-lead``. ``wsf``, ``wsi``: the workspace,
    from :func:`advance_workspace` (its values on entry do not matter).
    """
    cos_same, touch_tol = rules[RULE_COS_SAME], rules[RULE_TOUCH_TOLERANCE]
    bisections = int(rules[RULE_BISECTIONS])
    floor_frac = rules[RULE_ONSET_FLOOR]
    degree = int(rules[RULE_EXPM_DEGREE])
    norm_max = rules[RULE_EXPM_NORM]
    max_sq = int(rules[RULE_EXPM_SQUARINGS])
    mu_f = rules[RULE_FRICTION]
    n_ev = ev0
    # the workspace (advance_workspace), cleared as new (the candidate list needs no
    # clearing, its stamps are set to -1 below): no allocation here
    n_seg = a.shape[0]
    if wsf.size != ADVANCE_WS_FLOATS or wsi.size != ADVANCE_WS_INTS + 2 * n_seg:
        raise ValueError("advance: workspace not made for these walls (advance_workspace)")
    wsf[:] = 0.0
    wsi[:ADVANCE_WS_INTS] = 0
    o = 0
    fb = wsf[o:o + MAX_FEATURES * FEATURE_FIELDS].reshape((MAX_FEATURES, FEATURE_FIELDS))
    o += MAX_FEATURES * FEATURE_FIELDS
    nrm = wsf[o:o + 4].reshape((2, 2))
    o += 4
    y0p, w0p, y1p, w1p = wsf[o:o + 2], wsf[o + 2:o + 4], wsf[o + 4:o + 6], wsf[o + 6:o + 8]
    o += 8
    knp, enp, ktp, etp = wsf[o:o + 2], wsf[o + 2:o + 4], wsf[o + 4:o + 6], wsf[o + 6:o + 8]
    o += 8
    vn0p, vt0p, fn0p, ft0p = wsf[o:o + 2], wsf[o + 2:o + 4], wsf[o + 4:o + 6], wsf[o + 6:o + 8]
    o += 8
    am = wsf[o:o + 25].reshape((5, 5))
    w5 = wsf[o + 25:o + 50].reshape((5, 5))
    e5 = wsf[o + 50:o + 75].reshape((5, 5))
    b5 = wsf[o + 75:o + 100].reshape((5, 5))
    t5 = wsf[o + 100:o + 125].reshape((5, 5))
    gram = wsf[o + 125:o + 150].reshape((5, 5))
    o += 150
    z0, z = wsf[o:o + 5], wsf[o + 5:o + 10]
    o += 10
    w10 = wsf[o:o + 100].reshape((10, 10))
    e10 = wsf[o + 100:o + 200].reshape((10, 10))
    b10 = wsf[o + 200:o + 300].reshape((10, 10))
    t10 = wsf[o + 300:o + 400].reshape((10, 10))
    fbest, fcont = wsi[0:MAX_FEATURES], wsi[MAX_FEATURES:2 * MAX_FEATURES]
    o = 2 * MAX_FEATURES
    roles, lost, ended = wsi[o:o + 2], wsi[o + 2:o + 4], wsi[o + 4:o + 6]
    act, forced, endg = wsi[o + 6:o + 8], wsi[o + 8:o + 10], wsi[o + 10:o + 12]
    o += 12
    buf = wsi[o:o + n_seg]
    stamp = wsi[o + n_seg:o + 2 * n_seg]
    stamp[:] = -1
    paper = integ == 1
    query = 0
    gvx, gvy = grav[0], grav[1]
    has_g = gvx != 0.0 or gvy != 0.0
    for ii in range(idx.size):
        i = idx[ii]
        r = 0.5 * diam[i]
        g = 0 if gas_uniform else i
        ux, uy = gas_u[g, 0], gas_u[g, 1]
        curved = ux != 0.0 or uy != 0.0 or gvx != 0.0 or gvy != 0.0
        lead_i = 0.0 if curved else lead  # a forced contact stops at the step's end
        pieces = 0
        still = 0  # consecutive pieces of no length (NO_PROGRESS_PIECES)
        jam = False
        t_last = remaining[i]
        tiny = touch_tol * (remaining[i] + lead_i)
        while status[i] == ACTIVE and (remaining[i] > 0.0
                                  or (in_contact[i] and remaining[i] > -lead_i)):
            pieces += 1
            if pieces > max_pieces:
                return -1 - i
            if pieces > 1:
                still = still + 1 if abs(t_last - remaining[i]) <= tiny else 0
                t_last = remaining[i]
                if still > NO_PROGRESS_PIECES:
                    jam = True
                    break
            h = remaining[i] + lead_i if in_contact[i] else remaining[i]
            if not in_contact[i]:
                # hot path: sqrt for hypot and one expm1 for both exponentials
                hit_known = (pieces == 1 and ii < known.shape[0]
                             and known[ii, KNOWN_FRAC] >= 0.0)
                if rho_f > 0.0:
                    sx, sy = ux - v[i, 0], uy - v[i, 1]
                    re = math.sqrt(sx * sx + sy * sy) * drag_k[i, DRAG_K_RE]
                    rate = drag_factor(re, gas_eps[g], drag_law) * drag_k[i, DRAG_K_STOKES]
                else:
                    rate = 0.0
                rh = rate * h
                if rate > 0.0:
                    em = math.expm1(-rh)
                    reach = -em / rate
                    dec = 1.0 + em
                else:
                    reach = h
                    dec = 1.0
                x1 = x[i, 0] + ux * h + (v[i, 0] - ux) * reach
                y1 = x[i, 1] + uy * h + (v[i, 1] - uy) * reach
                if has_g:
                    p2 = h * h * _phi2(rh)
                    x1 += gvx * p2
                    y1 += gvy * p2
                chx, chy = x1 - x[i, 0], y1 - x[i, 1]
                travel = math.sqrt(chx * chx + chy * chy)
                frac = np.inf
                seg = -1
                nx = 0.0
                ny = 0.0
                face = -1
                if hit_known:  # settle_slots' swept test of this chord (to round-off)
                    frac, seg = known[ii, KNOWN_FRAC], int(known[ii, KNOWN_SEGMENT])
                    nx, ny = known[ii, KNOWN_NX], known[ii, KNOWN_NY]
                    face = int(known[ii, KNOWN_FACE])
                elif _near_chord(x[i, 0], x[i, 1], x1, y1, travel, r, dg, dg_lower,
                                 dg_spacing):
                    query += 1
                    nc = _gather(cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items,
                                 x[i, 0], x[i, 1], x1, y1, buf, stamp, query)
                    frac, seg, nx, ny, face = _swept(x[i, 0], x[i, 1], chx, chy, r, 1.0, buf, nc, a,
                                               tang, length, normal, seg_closed, end_vertex,
                                               vert, v_in, v_out, v_closed, n_mid, stamp, query)
                if frac == np.inf:
                    x[i, 0], x[i, 1] = x1, y1
                    v[i, 0] = ux + (v[i, 0] - ux) * dec
                    v[i, 1] = uy + (v[i, 1] - uy) * dec
                    if has_g:
                        v[i, 0] += gvx * reach
                        v[i, 1] += gvy * reach
                    remaining[i] = 0.0
                    continue
                target = frac * reach
                if curved:
                    t_hit = frac * h
                elif rate > 0.0:
                    t_hit = -math.log1p(-rate * target) / rate
                else:
                    t_hit = target
                t_hit = min(t_hit, h)
                x[i, 0] += frac * chx
                x[i, 1] += frac * chy
                dh = math.exp(-rate * t_hit)
                rch = -math.expm1(-rate * t_hit) / rate if rate > 0.0 else t_hit
                v[i, 0] = ux + (v[i, 0] - ux) * dh + gvx * rch
                v[i, 1] = uy + (v[i, 1] - uy) * dh + gvy * rch
                remaining[i] -= t_hit
                hold = math.sqrt(HOLD_FACTOR * rate * overlap_frac * diam[i] * math.hypot(
                    ux - v[i, 0], uy - v[i, 1]))
                _open_slot(i, 0, nx, ny, seg, rate, t_end_step - remaining[i], 0.0, mass, diam,
                           v, x, in_contact, c_slots, c_element, c_wall, c_normal, c_stretch,
                           c_v_in, c_n_in, c_x_in, c_steps, cf, element_of, wall_of, closure,
                           rest_kind, rest_tab, overlap_frac, t_col_fixed, rule, hold)
                cf[i, 0, CF_FACE] = face
                if face >= 0 and t_col_fixed <= 0.0:  # a concave wall's stiffness floor
                    _concave_floor(i, face, nx, ny, v, mass, diam, cf, overlap_frac, tang,
                                   length, end_vertex, v_in)
                if integ != 0:  # a second feature touched at the same moment: slot 1 too
                    query += 1
                    ex, ey = x[i, 0], x[i, 1]
                    nc = _gather(cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items, ex, ey,
                                 ex, ey, buf, stamp, query)
                    nf = _features(ex, ey, r * (1.0 + touch_tol), buf, nc, a, tang, length,
                                   normal, seg_closed, end_vertex, vert, v_in, v_out, v_closed,
                                   n_mid, fb)
                    roles[0], roles[1] = 1, 0
                    _match(i, ex, ey, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest,
                           fcont)
                    bf = _best_new(fb, nf, fcont, r, touch_tol, False)
                    if bf >= 0:
                        rate = _drag_rate(math.hypot(ux - v[i, 0], uy - v[i, 1]), diam[i],
                                          rho_p, rho_f, mu, drag_law, gas_eps[g])
                        _open_slot(i, 1, fb[bf, FEAT_NX], fb[bf, FEAT_NY],
                                   int(fb[bf, FEAT_SEGMENT]), rate,
                                   t_end_step - remaining[i], floor_frac, mass, diam, v, x,
                                   in_contact, c_slots, c_element, c_wall, c_normal, c_stretch,
                                   c_v_in, c_n_in, c_x_in, c_steps, cf, element_of, wall_of,
                                   closure, rest_kind, rest_tab, overlap_frac, t_col_fixed,
                                   rule, 0.0)
                        _set_constants(i, 0, c_v_in[i, 0, 0], c_v_in[i, 0, 1], c_n_in[i, 0, 0],
                                       c_n_in[i, 0, 1], floor_frac, mass, diam, cf, closure,
                                       rest_kind, rest_tab, overlap_frac, t_col_fixed, rule, 0.0)
                continue
            x0x, x0y = x[i, 0], x[i, 1]
            mi = mass[i]
            if integ != 0:
                # -- paper / verlet: one sub-step with the forces of every slot summed -------
                if c_slots[i] == 2 and min(c_steps[i, 0], c_steps[i, 1]) > (
                        CORNER_COLLISION_TIMES * steps_per_contact):
                    jam = True
                    break
                hs = _substep(i, paper, h, t_end_step - remaining[i], steps_per_contact, r, ux,
                              uy, gvx, gvy, x, v, mass, diam, c_slots, c_steps, c_normal,
                              c_stretch, c_v_in, c_n_in, c_x_in, cf, nrm, act, forced, y0p, w0p,
                              y1p, w1p, knp, enp, ktp, etp, vn0p, vt0p, fn0p, ft0p, endg,
                              closure, rest_kind, rest_tab, overlap_frac, t_col_fixed, rule,
                              floor_frac)
                remaining[i] -= hs
                ex, ey = x[i, 0], x[i, 1]
                query += 1
                nc = _gather(cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items, ex, ey, ex,
                             ey, buf, stamp, query)
                nf = _features(ex, ey, r, buf, nc, a, tang, length, normal, seg_closed,
                               end_vertex, vert, v_in, v_out, v_closed, n_mid, fb)
                for s in range(2):
                    roles[s] = 0 if act[s] == 0 else (2 if endg[s] == 1 else 1)
                _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest,
                       fcont)
                bf = _best_new(fb, nf, fcont, r, touch_tol, True)
                _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
                for s in range(2):
                    ended[s] = 1 if (act[s] == 1 and (lost[s] == 1 or endg[s] == 1)) else 0
                n_ev = _end_slots(i, ended, t_end_step - remaining[i], x, v, in_contact, c_slots,
                                  c_element, c_wall, c_normal, c_stretch, c_v_in, c_n_in,
                                  c_x_in, c_steps, cf, ev, n_ev)
                if bf >= 0 and c_slots[i] < 2:  # touched during the sub-step: a new contact
                    rate = _drag_rate(math.hypot(ux - v[i, 0], uy - v[i, 1]), diam[i], rho_p,
                                      rho_f, mu, drag_law, gas_eps[g])
                    sn = c_slots[i]
                    _open_slot(i, sn, fb[bf, FEAT_NX], fb[bf, FEAT_NY],
                               int(fb[bf, FEAT_SEGMENT]), rate,
                               t_end_step - remaining[i], floor_frac, mass, diam, v, x,
                               in_contact, c_slots, c_element, c_wall, c_normal, c_stretch,
                               c_v_in, c_n_in, c_x_in, c_steps, cf, element_of, wall_of,
                               closure, rest_kind, rest_tab, overlap_frac, t_col_fixed,
                               rule, 0.0)
                    cf[i, sn, CF_OVERLAP] = fb[bf, FEAT_OVERLAP]
                continue
            if c_slots[i] == 1:
                # -- one contact: the exact piece, cut short at a second touch --------------
                nx, ny = c_normal[i, 0, 0], c_normal[i, 0, 1]
                tx, ty = -ny, nx
                y0 = cf[i, 0, CF_OVERLAP]
                yd0 = -(v[i, 0] * nx + v[i, 1] * ny)
                w0 = c_stretch[i, 0, 0] * tx + c_stretch[i, 0, 1] * ty
                wd0 = v[i, 0] * tx + v[i, 1] * ty
                rr = cf[i, 0, CF_DRAG_RATE]
                psi_n, omega_n = cf[i, 0, CF_PSI_N], cf[i, 0, CF_OMEGA_N]
                psi_t = cf[i, 0, CF_PSI_T]
                psi = psi_n + 0.5 * rr
                w2 = omega_n * omega_n + psi_n * psi_n - psi * psi
                if w2 <= 0.0:
                    status[i] = ERROR  # flagged with its reason by the caller
                    in_contact[i] = False
                    c_slots[i] = 0
                    break
                om = math.sqrt(w2)
                at = psi_t + 0.5 * rr
                hmax = cf[i, 0, CF_T_COL] / steps_per_contact
                if cf[i, 0, CF_FACE] >= 0.0 and not curved:  # on a face, with no forcing: the
                    # time it surely stays the contact feature, plus that rule
                    # (contact.face_pieces)
                    hmax = hmax + _face_time(x0x, x0y, int(cf[i, 0, CF_FACE]), tx, ty, w0,
                                             wd0, at, psi_t, a, tang, length, end_vertex, v_in)
                hp, ending, y1, yd1, w1, wd1, peak = _single_eval(
                    min(h, hmax), y0, yd0, w0, wd0, psi, om, at, psi_t)
                ms, sg = np.nan, 0.0  # sticking; sliding under the Coulomb cap: mu_f sgn(w')
                if mu_f < np.inf:
                    ms, sg, w0 = _slide_mode(mu_f, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N],
                                         cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], mi, psi, om, y0,
                                         yd0, w0, wd0)
                    t_f = _friction_cut(hp, mu_f, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N],
                                        cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], mi, y0, yd0, w0,
                                        wd0, psi, om, at, psi_t, ms, sg, rr, bisections)
                    if t_f < hp:
                        hp, ending, y1, yd1, w1, wd1, peak = _single_eval(
                            t_f, y0, yd0, w0, wd0, psi, om, at, psi_t)
                    w1, wd1 = _tang_state(hp, w0, wd0, at, psi_t, ms, rr, y0, yd0, y1, yd1)
                ex = x0x + (-(y1 - y0) * nx + (w1 - w0) * tx)
                ey = x0y + (-(y1 - y0) * ny + (w1 - w0) * ty)
                query += 1
                nc = _gather(cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items, ex, ey, ex,
                             ey, buf, stamp, query)
                nf = _features(ex, ey, r, buf, nc, a, tang, length, normal, seg_closed,
                               end_vertex, vert, v_in, v_out, v_closed, n_mid, fb)
                roles[0], roles[1] = 1, 0
                _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest,
                       fcont)
                bf = -1
                tau = np.inf
                for f in range(nf):
                    if fcont[f] == 1:
                        continue
                    tf = _touch_time(x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at,
                                     psi_t, fb[f, FEAT_VERTEX] == 1.0, fb[f, FEAT_PX],
                                     fb[f, FEAT_PY], fb[f, FEAT_NX], fb[f, FEAT_NY], r, hp,
                                     bisections, touch_tol, ms, rr)
                    if tf == np.inf:  # touching it, moving away all the piece: no touch
                        continue
                    if bf < 0 or tf < tau or (tf == tau and _before(fb, f, bf)):
                        bf = f
                        tau = tf
                trunc = bf >= 0
                if trunc:
                    t_vertex = fb[bf, FEAT_VERTEX] == 1.0
                    t_px, t_py = fb[bf, FEAT_PX], fb[bf, FEAT_PY]
                    t_nx, t_ny = fb[bf, FEAT_NX], fb[bf, FEAT_NY]
                    t_seg = int(fb[bf, FEAT_SEGMENT])
                    hp, ending, y1, yd1, w1, wd1, peak = _single_eval(
                        tau, y0, yd0, w0, wd0, psi, om, at, psi_t)
                    if ms == ms:
                        w1, wd1 = _tang_state(hp, w0, wd0, at, psi_t, ms, rr, y0, yd0, y1, yd1)
                    ex = x0x + (-(y1 - y0) * nx + (w1 - w0) * tx)
                    ey = x0y + (-(y1 - y0) * ny + (w1 - w0) * ty)
                cf[i, 0, CF_MAX_OVERLAP] = max(cf[i, 0, CF_MAX_OVERLAP], peak)
                dn = _dissipation(mi, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N], rr, y0, yd0, y1,
                                  yd1)
                dt_ = _dissipation(mi, cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], rr, w0, wd0, w1,
                                   wd1)
                cf[i, 0, CF_WORK_N] += 0.5 * cf[i, 0, CF_K_N] * (y1 * y1 - y0 * y0) + dn
                if ms == ms:  # sliding: the particle's loss (drag's share by the trapezoid)
                    cf[i, 0, CF_WORK_T] -= 0.5 * mi * ((wd1 * wd1 - wd0 * wd0)
                                                       + rr * hp * (wd0 * wd0 + wd1 * wd1))
                    w1 = _capped_stretch(mu_f, sg, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N],
                                         cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], y1, yd1, wd1)
                else:
                    cf[i, 0, CF_WORK_T] += 0.5 * cf[i, 0, CF_K_T] * (w1 * w1 - w0 * w0) + dt_
                x[i, 0], x[i, 1] = ex, ey
                v[i, 0] = -yd1 * nx + wd1 * tx
                v[i, 1] = -yd1 * ny + wd1 * ty
                v[i, 0] += rr * hp * ux + hp * gvx
                v[i, 1] += rr * hp * uy + hp * gvy
                c_stretch[i, 0, 0], c_stretch[i, 0, 1] = w1 * tx, w1 * ty
                cf[i, 0, CF_OVERLAP] = y1
                c_steps[i, 0] += 1
                remaining[i] = -lead_i if hp >= h else remaining[i] - hp
                if trunc:  # the surface touched a second feature: slot 1 opens there
                    snx, sny = t_nx, t_ny
                    if t_vertex:
                        rx, ry = ex - t_px, ey - t_py
                        dd = math.hypot(rx, ry)
                        if dd > 0.0:
                            snx, sny = rx / dd, ry / dd
                    sx, sy = ux - v[i, 0], uy - v[i, 1]
                    rate = _drag_rate(math.hypot(sx, sy), diam[i], rho_p, rho_f, mu, drag_law,
                                      gas_eps[g])
                    _open_slot(i, 1, snx, sny, t_seg, rate, t_end_step - remaining[i],
                               floor_frac, mass, diam, v, x, in_contact, c_slots, c_element,
                               c_wall, c_normal, c_stretch, c_v_in, c_n_in, c_x_in, c_steps, cf,
                               element_of, wall_of, closure, rest_kind, rest_tab,
                               overlap_frac, t_col_fixed, rule, 0.0)
                    # touching it already where slot 0 began: a hit on two walls at once
                    if _gap(c_x_in[i, 0, 0], c_x_in[i, 0, 1], t_vertex, t_px, t_py, t_nx, t_ny,
                            r) <= touch_tol * r:
                        _set_constants(i, 0, c_v_in[i, 0, 0], c_v_in[i, 0, 1], c_n_in[i, 0, 0],
                                       c_n_in[i, 0, 1], floor_frac, mass, diam, cf, closure,
                                       rest_kind, rest_tab, overlap_frac, t_col_fixed, rule, 0.0)
                ended[0], ended[1] = 0, 0
                if ending:
                    ended[0] = 1
                elif not trunc:
                    _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
                    ended[0] = lost[0]
                elif hp > 0.0:  # slot 0 found again where the piece was cut short
                    query += 1
                    nc = _gather(cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items, ex, ey,
                                 ex, ey, buf, stamp, query)
                    nf = _features(ex, ey, r, buf, nc, a, tang, length, normal, seg_closed,
                                   end_vertex, vert, v_in, v_out, v_closed, n_mid, fb)
                    roles[0], roles[1] = 1, 2
                    _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol,
                           fbest, fcont)
                    _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
                    ended[0] = lost[0]
                _keep_energy(i, 0, y1, 0.0 if ended[0] == 1 else cf[i, 0, CF_OVERLAP], v, mass,
                             cf)
                if ended[0] == 1:
                    n_ev = _end_slots(i, ended, t_end_step - remaining[i], x, v, in_contact,
                                      c_slots, c_element, c_wall, c_normal, c_stretch, c_v_in,
                                      c_n_in, c_x_in, c_steps, cf, ev, n_ev)
                continue
            # -- two contacts: the exact flow of the linear pair --------------------------
            if min(c_steps[i, 0], c_steps[i, 1]) > CORNER_COLLISION_TIMES * steps_per_contact:
                jam = True
                break
            for s in range(2):
                nrm[s, 0], nrm[s, 1] = c_normal[i, s, 0], c_normal[i, s, 1]
                y0p[s] = cf[i, s, CF_OVERLAP]
                w0p[s] = c_stretch[i, s, 0] * -nrm[s, 1] + c_stretch[i, s, 1] * nrm[s, 0]
                knp[s], enp[s] = cf[i, s, CF_K_N], cf[i, s, CF_ETA_N]
                ktp[s], etp[s] = cf[i, s, CF_K_T], cf[i, s, CF_ETA_T]
            rr = cf[i, 0, CF_DRAG_RATE]
            hp = min(h, min(cf[i, 0, CF_T_COL], cf[i, 1, CF_T_COL]) / steps_per_contact)
            v0x, v0y = v[i, 0], v[i, 1]
            scale = _pair_system(mi, hp, nrm, y0p, w0p, knp, enp, ktp, etp, rr, ux, uy, gvx,
                                 gvy, v0x, v0y, am, z0)
            span = scale * hp
            _pair_state(am, z0, 1.0, z, w5, e5, b5, t5, degree, norm_max, max_sq)
            out = False
            for s in range(2):
                y1p[s] = y0p[s] - ((span * z[0]) * nrm[s, 0] + (span * z[1]) * nrm[s, 1])
                if y1p[s] <= 0.0:
                    out = True
            fr = 1.0
            if out:  # first return of an overlap to zero, by bisection
                lo, hi = 0.0, 1.0
                for _ in range(bisections):
                    mid = 0.5 * (lo + hi)
                    _pair_state(am, z0, mid, z, w5, e5, b5, t5, degree, norm_max, max_sq)
                    ya = y0p[0] - ((span * z[0]) * nrm[0, 0] + (span * z[1]) * nrm[0, 1])
                    yb = y0p[1] - ((span * z[0]) * nrm[1, 0] + (span * z[1]) * nrm[1, 1])
                    if min(ya, yb) > 0.0:
                        lo = mid
                    else:
                        hi = mid
                        y1p[0], y1p[1] = ya, yb
                fr = hi
            for s in range(2):
                ended[s] = 1 if (out and y1p[s] <= 0.0) else 0
            _pair_gram(am, z0, fr, z, gram, w10, e10, b10, t10, degree, norm_max, max_sq)
            d1x, d1y = span * z[0], span * z[1]
            v1x, v1y = scale * z[2], scale * z[3]
            gs = hp * scale * scale
            g00, g01, g10, g11 = gram[2, 2] * gs, gram[2, 3] * gs, gram[3, 2] * gs, \
                gram[3, 3] * gs
            for s in range(2):
                n0, n1 = nrm[s, 0], nrm[s, 1]
                t0, t1 = -n1, n0
                y1s = 0.0 if ended[s] == 1 else y0p[s] - (d1x * n0 + d1y * n1)
                w1s = w0p[s] + (d1x * t0 + d1y * t1)
                y1p[s], w1p[s] = y1s, w1s
                cf[i, s, CF_MAX_OVERLAP] = max(cf[i, s, CF_MAX_OVERLAP], y1s)
                # largest overlap inside: where its rate changes sign, by bisection
                if -(v0x * n0 + v0y * n1) > 0.0 and -(v1x * n0 + v1y * n1) <= 0.0:
                    lo, hi = 0.0, fr
                    for _ in range(bisections):
                        mid = 0.5 * (lo + hi)
                        _pair_state(am, z0, mid, z, w5, e5, b5, t5, degree, norm_max, max_sq)
                        if -(z[2] * n0 + z[3] * n1) > 0.0:
                            lo = mid
                        else:
                            hi = mid
                    _pair_state(am, z0, lo, z, w5, e5, b5, t5, degree, norm_max, max_sq)
                    y_top = y0p[s] - ((span * z[0]) * n0 + (span * z[1]) * n1)
                    cf[i, s, CF_MAX_OVERLAP] = max(cf[i, s, CF_MAX_OVERLAP], y_top)
                qn = n0 * (g00 * n0 + g01 * n1) + n1 * (g10 * n0 + g11 * n1)
                qt = t0 * (g00 * t0 + g01 * t1) + t1 * (g10 * t0 + g11 * t1)
                cf[i, s, CF_WORK_N] += (0.5 * knp[s] * (y1s * y1s - y0p[s] * y0p[s])
                                        + enp[s] * qn)
                cf[i, s, CF_WORK_T] += (0.5 * ktp[s] * (w1s * w1s - w0p[s] * w0p[s])
                                        + etp[s] * qt)
            x[i, 0] = x0x + d1x
            x[i, 1] = x0y + d1y
            v[i, 0], v[i, 1] = v1x, v1y
            for s in range(2):
                c_stretch[i, s, 0] = w1p[s] * -nrm[s, 1]
                c_stretch[i, s, 1] = w1p[s] * nrm[s, 0]
                cf[i, s, CF_OVERLAP] = y1p[s]
                c_steps[i, s] += 1
            hs = fr * hp
            remaining[i] = -lead_i if hs >= h else remaining[i] - hs
            ex, ey = x[i, 0], x[i, 1]
            query += 1
            nc = _gather(cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items, ex, ey, ex, ey,
                         buf, stamp, query)
            nf = _features(ex, ey, r, buf, nc, a, tang, length, normal, seg_closed, end_vertex,
                           vert, v_in, v_out, v_closed, n_mid, fb)
            roles[0] = 2 if ended[0] == 1 else 1
            roles[1] = 2 if ended[1] == 1 else 1
            _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest, fcont)
            _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
            for s in range(2):
                ended[s] = 1 if (ended[s] == 1 or lost[s] == 1) else 0
                _keep_energy(i, s, y1p[s], 0.0 if ended[s] == 1 else cf[i, s, CF_OVERLAP], v,
                             mass, cf)
            n_ev = _end_slots(i, ended, t_end_step - remaining[i], x, v, in_contact, c_slots,
                              c_element, c_wall, c_normal, c_stretch, c_v_in, c_n_in, c_x_in,
                              c_steps, cf, ev, n_ev)
        if jam:  # its contacts end here, with their works so far; then it is flagged
            for s in range(2):
                ended[s] = 1 if s < c_slots[i] else 0
            n_ev = _end_slots(i, ended, t_end_step - remaining[i], x, v, in_contact, c_slots,
                              c_element, c_wall, c_normal, c_stretch, c_v_in, c_n_in, c_x_in,
                              c_steps, cf, ev, n_ev)
            status[i], in_contact[i], c_slots[i], remaining[i] = ERROR, False, 0, JAMMED
    return n_ev - ev0


# -- hot slots: the vectorised flight of particles far from every wall ---------------------
# Most particle-steps of a dilute run are a free flight under drag, far from any wall: the
# closed-form flight of :func:`advance` (exponential relaxation to the gas velocity at a
# drag rate frozen over the step, plus gravity) with a clearance showing that no wall is within
# reach. :func:`run_steps` keeps the state of the particles in the domain in *hot
# slots*: contiguous rows (:data:`HOT_ROWS`) of positions, velocities, drag factors, gas
# velocity, time to fly and carried clearance, one column per particle, in no particular order.
# Each step :func:`flight_hot` flies every slot at once:
#
# - LLVM vectorises that loop only without calls into libm, so ``Re^0.687``, ``expm1`` and
#   ``phi2`` are evaluated by polynomials (:func:`exp_poly`, :func:`log_poly`,
#   :func:`expm1_neg`, :func:`phi2_series`), accurate to a few units in the last place over the
#   ranges used (``tests/test_kernels_flight.py``);
# - a slot takes its result where its carried clearance covers the travel: the distance-grid
#   bound where it was last read (:func:`clearance`), less the travel since, a valid lower bound
#   on the gap to every wall as the surface moves at most its travel;
# - where the clearance ran out, ``run_steps`` reads the grid again; a slot still within reach
#   of a wall, in contact, or with a drag exponent beyond :data:`MAX_DRAG_EXPONENT` goes to the
#   scalar path (``kernels_numba.advance``, with libm) through the particle arrays.
#
# The results agree with the scalar path to round-off (``tests/test_backends.py``: the fused
# steps against the per-step calls).

MAX_DRAG_EXPONENT = 0.5
"""Largest ``rate h`` the polynomial ``expm1`` and ``phi2`` cover here (a step is at most a
fifth of the drag time, ``run.drag_time_fraction``, so flights stay well below it)."""

LN2_HI = 6.93147180369123816490e-01
LN2_LO = 1.90821492927058770002e-10
"""``ln 2`` split so that ``k * LN2_HI`` is exact for the exponents used (fdlibm)."""
INV_LN2 = 1.4426950408889634
SQRT2 = 1.4142135623730951
LN2 = 0.6931471805599453
EXP_MIN = -700.0
"""Below this the argument of :func:`exp_poly` is clamped (``e^-700`` ~ 1e-304)."""



@intrinsic
def _as_int(typingctx, x):
    """The bits of a float64 as an int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _as_float(typingctx, x):
    """An int64's bits as a float64."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@intrinsic
def _prefetch(typingctx, arr, i, offset):
    """Hint the CPU to bring the cache line at byte ``offset`` of row ``i`` of ``arr`` in
    (``llvm.prefetch``, for reading, kept in every cache level): no effect on results."""
    if not isinstance(arr, types.Array):
        return None
    sig = types.void(arr, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        stride = cgutils.unpack_tuple(builder, ary.strides, aryty.ndim)[0]
        base = builder.ptrtoint(ary.data, ir.IntType(64))
        addr = builder.add(base, builder.add(builder.mul(args[1], stride), args[2]))
        ptr_t = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = builder.module.declare_intrinsic(
            "llvm.prefetch", [ptr_t], ir.FunctionType(ir.VoidType(), [ptr_t, i32, i32, i32]))
        builder.call(fn, [builder.inttoptr(addr, ptr_t), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, inline="always", error_model="numpy")
def exp_poly(x):
    """``e^x`` for ``EXP_MIN <= x <= 700``: ``2^k e^r`` with ``|r| <= ln 2 / 2`` and the
    Taylor series of ``e^r`` to degree 13 (remainder below 1e-17), by Estrin's scheme (pairs,
    then powers ``r^2``, ``r^4``, ``r^8``: a chain of four multiply-adds instead of Horner's
    thirteen, so the vectorised loop waits less on each slot)."""
    x = max(x, EXP_MIN)
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    a0 = 1.0 + r
    a1 = 0.5 + r * (1.0 / 6.0)
    a2 = 1.0 / 24.0 + r * (1.0 / 120.0)
    a3 = 1.0 / 720.0 + r * (1.0 / 5040.0)
    a4 = 1.0 / 40320.0 + r * (1.0 / 362880.0)
    a5 = 1.0 / 3628800.0 + r * (1.0 / 39916800.0)
    a6 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0)
    b0 = a0 + r2 * a1
    b1 = a2 + r2 * a3
    b2 = a4 + r2 * a5
    p = (b0 + r4 * b1) + r8 * (b2 + r4 * a6)
    return p * _as_float((np.int64(k) + 1023) << 52)


@njit(cache=True, inline="always", error_model="numpy")
def log_poly(x):
    """``ln x`` for finite ``x > 0`` (normal numbers): ``x = 2^e m``, ``m`` in ``[1/sqrt 2,
    sqrt 2)``, and ``ln m = 2 atanh(s)``, ``s = (m - 1) / (m + 1)``, by its series to
    ``s^23`` (``|s| <= 0.172``: remainder below 1e-18)."""
    b = _as_int(x)
    e = ((b >> 52) & 0x7FF) - 1023
    m = _as_float((b & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)
    big = m > SQRT2
    m = m * 0.5 if big else m
    e = e + 1 if big else e
    s = (m - 1.0) / (m + 1.0)
    z = s * s
    p = 1.0 / 23.0
    p = p * z + 1.0 / 21.0
    p = p * z + 1.0 / 19.0
    p = p * z + 1.0 / 17.0
    p = p * z + 1.0 / 15.0
    p = p * z + 1.0 / 13.0
    p = p * z + 1.0 / 11.0
    p = p * z + 1.0 / 9.0
    p = p * z + 1.0 / 7.0
    p = p * z + 1.0 / 5.0
    p = p * z + 1.0 / 3.0
    p = p * z + 1.0
    return 2.0 * s * p + e * LN2


@njit(cache=True, inline="always", error_model="numpy")
def phi2_series(x):
    """``(x - 1 + e^-x) / x^2`` for ``0 <= x <= MAX_DRAG_EXPONENT``:
    ``sum (-x)^k / (k + 2)!`` to degree 15 (remainder below 1e-20 relative), by Estrin's
    scheme as :func:`exp_poly`."""
    x2 = x * x
    x4 = x2 * x2
    x8 = x4 * x4
    a0 = 0.5 - x * (1.0 / 6.0)
    a1 = 1.0 / 24.0 - x * (1.0 / 120.0)
    a2 = 1.0 / 720.0 - x * (1.0 / 5040.0)
    a3 = 1.0 / 40320.0 - x * (1.0 / 362880.0)
    a4 = 1.0 / 3628800.0 - x * (1.0 / 39916800.0)
    a5 = 1.0 / 479001600.0 - x * (1.0 / 6227020800.0)
    a6 = 1.0 / 87178291200.0 - x * (1.0 / 1307674368000.0)
    a7 = 1.0 / 20922789888000.0 - x * (1.0 / 355687428096000.0)
    b0 = a0 + x2 * a1
    b1 = a2 + x2 * a3
    b2 = a4 + x2 * a5
    b3 = a6 + x2 * a7
    return (b0 + x4 * b1) + x8 * (b2 + x4 * b3)


@njit(cache=True, inline="always", error_model="numpy")
def expm1_neg(x):
    """``e^-x - 1 = x (x phi2(x) - 1)`` for ``0 <= x <= MAX_DRAG_EXPONENT``, from
    :func:`phi2_series` (no cancellation: ``x phi2(x) <= x / 2 < 1``)."""
    return x * (x * phi2_series(x) - 1.0)


# rows of the hot state (``hot[row, slot]``, one slot per particle in the domain, contiguous):
# ``PX`` .. ``LRE`` and ``HOT_ROWS`` of :mod:`particle_erosion.engine.layout`

HOT_BLOCK = 4096
"""Slots :func:`run_steps` takes through a step's phases together (flight, settling, the scalar
path, the sides scan; ``Simulation`` passes it in ``run_p``): 18 rows of 4096 slots, 576 KiB,
stay in the L2 cache from one phase to the next, and so does more of the scalar path's own
data (the measurements: ``benchmarks/README.md``)."""

DEAD = 2.0
"""Row ``CON`` of a slot whose particle left the domain or was flagged within the step (the
slot is dropped at the step's end)."""

FLOWN, REFRESH, SLOW = 1.0, 0.0, -1.0
"""Verdicts of :func:`flight_hot` (row ``FAR``): flown (result taken); the carried clearance
does not cover the travel (the grid is to be read again); left to the scalar path (in contact,
or the drag exponent beyond :data:`MAX_DRAG_EXPONENT`)."""


@njit(cache=True, inline="always", error_model="numpy")
def _flight(px, py, vx, vy, ux, uy, hq, k1, re, lre, gvx, gvy, drag_law, drag):
    """The closed-form flight of one slot over ``hq`` (:func:`flight_hot`), with ``Re`` and
    ``ln Re`` given (scalars only, so that the loops calling it stay vectorised): (end
    position, end velocity, travel, ``rate h``)."""
    low = 1.0 + SCHILLER_NAUMANN_COEFF * exp_poly(SCHILLER_NAUMANN_EXPONENT * lre)
    f = low if re < NEWTON_REGIME_RE else NEWTON_FACTOR * re
    f = 1.0 if drag_law == 0 else f
    rate = f * k1 if drag else 0.0
    rh = rate * hq
    ph = phi2_series(rh)  # one series for both: expm1(-rh) = rh (rh phi2(rh) - 1)
    em = rh * (rh * ph - 1.0)
    reach = hq * (1.0 - rh * ph)  # -expm1(-rh) / rate, with no division
    dec = 1.0 + em
    p2 = hq * hq * ph
    dx = ux * hq + (vx - ux) * reach + gvx * p2
    dy = uy * hq + (vy - uy) * reach + gvy * p2
    ovx = ux + (vx - ux) * dec + gvx * reach
    ovy = uy + (vy - uy) * dec + gvy * reach
    return px + dx, py + dy, ovx, ovy, math.sqrt(dx * dx + dy * dy), rh


@njit(cache=True, inline="always", error_model="numpy")
def _verdict(px, py, vx, vy, ox, oy, ovx, ovy, travel, rh, bud, con):
    """A slot's state after :func:`_flight` (scalars only, as it): the flight's end where the
    carried clearance ``bud`` covers the travel, else the start; (position, velocity,
    clearance, verdict)."""
    able = (rh <= MAX_DRAG_EXPONENT) & (con == 0.0)
    far = able & ((travel < bud) | (travel == 0.0))  # (no time left: it waits out a lead)
    return (ox if far else px, oy if far else py, ovx if far else vx, ovy if far else vy,
            bud - travel if far else bud, FLOWN if far else (REFRESH if able else SLOW))


@njit(cache=True, error_model="numpy", fastmath={"contract"}, **NO_REFCOUNT)
def flight_hot(c, q0, nb, gvx, gvy, drag_law, rho_f, straight):
    """The closed-form flight of the hot slots ``q0..nb-1`` (no branches, no calls: LLVM
    vectorises it). Where the carried clearance ``BUD`` covers the travel, the slot takes the
    result at once (``FAR = FLOWN``, clearance less the travel); the others keep their state
    (``FAR = REFRESH`` or ``SLOW``) with the result in ``OX..TRAVEL``.

    With ``straight`` (no gravity, and a gas at rest or none: rows ``UX``, ``UY`` are not read)
    the slip speed of a flight decays exactly as ``e^-(rate h)``, so ``ln Re`` is carried in row
    ``LRE`` (``ln Re - rate h`` after the flight, in every slot: one the scalar path then moves
    gets it anew, :func:`set_log_re`) and ``Re^0.687`` takes no logarithm; else ``LRE`` is not
    used. (LLVM vectorises a loop only up to a number of run-time overlap checks between its
    rows: the straight loop reads no gas rows to stay under it.)"""
    drag = rho_f > 0.0
    if straight:  # the loop twice: a test inside would stop LLVM vectorising it
        # unsigned slots: no wraparound test on the index, which would stop vectorising
        for q in range(np.uint64(q0), np.uint64(nb)):  # no gas velocity or gravity: fewer rows
            px, py, vx, vy = c[PX, q], c[PY, q], c[VX, q], c[VY, q]
            re = math.sqrt(vx * vx + vy * vy) * c[K0, q]
            lre = c[LRE, q]
            ox, oy, ovx, ovy, travel, rh = _flight(px, py, vx, vy, 0.0, 0.0,
                                                   max(c[H, q], 0.0), c[K1, q], re, lre, 0.0,
                                                   0.0, drag_law, drag)
            c[LRE, q] = lre - rh
            c[OX, q], c[OY, q], c[OVX, q], c[OVY, q], c[TRAVEL, q] = ox, oy, ovx, ovy, travel
            (c[PX, q], c[PY, q], c[VX, q], c[VY, q], c[BUD, q],
             c[FAR, q]) = _verdict(px, py, vx, vy, ox, oy, ovx, ovy, travel, rh, c[BUD, q],
                                   c[CON, q])
    else:
        for q in range(np.uint64(q0), np.uint64(nb)):
            px, py, vx, vy = c[PX, q], c[PY, q], c[VX, q], c[VY, q]
            ux, uy = c[UX, q], c[UY, q]
            sx, sy = ux - vx, uy - vy
            re = math.sqrt(sx * sx + sy * sy) * c[K0, q]
            lre = log_poly(max(re, LOG_RE_FLOOR))
            ox, oy, ovx, ovy, travel, rh = _flight(px, py, vx, vy, ux, uy,
                                                   max(c[H, q], 0.0), c[K1, q], re, lre, gvx,
                                                   gvy, drag_law, drag)
            c[OX, q], c[OY, q], c[OVX, q], c[OVY, q], c[TRAVEL, q] = ox, oy, ovx, ovy, travel
            (c[PX, q], c[PY, q], c[VX, q], c[VY, q], c[BUD, q],
             c[FAR, q]) = _verdict(px, py, vx, vy, ox, oy, ovx, ovy, travel, rh, c[BUD, q],
                                   c[CON, q])


@njit(cache=True, inline="always", error_model="numpy")
def set_log_re(c, q):
    """Row ``LRE`` of slot ``q`` from its state: ``ln Re`` of its slip (libm)."""
    sx, sy = c[UX, q] - c[VX, q], c[UY, q] - c[VY, q]
    c[LRE, q] = math.log(max(math.sqrt(sx * sx + sy * sy) * c[K0, q], LOG_RE_FLOOR))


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


@njit(cache=True, error_model="numpy", fastmath={"contract"}, **NO_REFCOUNT)
def sides_scan(c, q0, nb, lo_x, hi_x, lo_y, hi_y, stall2):
    """Vectorised end-of-step scan of the hot slots ``q0..nb-1``: row ``TRAVEL`` <- 1.0 where a
    live slot needs the scalar sides and finite handling (a free centre outside the domain's
    box, or a non-finite state), 0.0 otherwise; row ``OX`` <- the squared speed of the other
    live slots (-1 for the flagged and dead). Returns (largest of those, how many of them move
    at the stall speed or faster)."""
    moving = 0
    for q in range(np.uint64(q0), np.uint64(nb)):
        px, py, vx, vy, con = c[PX, q], c[PY, q], c[VX, q], c[VY, q], c[CON, q]
        live = con != DEAD
        outside = (px < lo_x) | (px > hi_x) | (py < lo_y) | (py > hi_y)
        finite = ((px - px) == 0.0) & ((py - py) == 0.0) & ((vx - vx) == 0.0) \
            & ((vy - vy) == 0.0)
        flag = live & (((con == 0.0) & outside) | ~finite)
        w2 = vx * vx + vy * vy
        counted = live & ~flag
        c[OX, q] = w2 if counted else -1.0
        c[TRAVEL, q] = 1.0 if flag else 0.0
        moving += 1 if counted & (w2 >= stall2) else 0
    return _row_max(c, OX, q0, nb), moving


@njit(cache=True, error_model="numpy", fastmath=True, **NO_REFCOUNT)
def _row_max(c, row, q0, nb):
    """Largest of ``c[row, q0:nb]`` (-1 if empty); the row holds no NaN (``sides_scan``), so
    the reduction may be reordered and vectorised."""
    m = -1.0
    for q in range(np.uint64(q0), np.uint64(nb)):
        m = max(m, c[row, q])
    return m


@njit(cache=True, inline="always", error_model="numpy")
def _take_flight(hot, q, carried):
    """Slot ``q`` takes its flight's result (``OX..OVY``), carrying clearance ``carried``."""
    hot[PX, q], hot[PY, q] = hot[OX, q], hot[OY, q]
    hot[VX, q], hot[VY, q] = hot[OVX, q], hot[OVY, q]
    hot[BUD, q] = carried
    hot[FAR, q] = FLOWN


@njit(cache=True, inline="always", error_model="numpy")
def _prefetch_particle(i, mass, diam, status, drag_k, in_contact, c_slots, cf, c_element):
    """Prefetch what ``advance`` reads first of particle ``i`` that the hot slots do not hold:
    its mass, diameter, status, drag factors, contact flags, and slot 0 of its contact rows
    (``cf`` and the vectors after it, up to ``c_x_in``; the element, wall and pieces:
    ``ParticleArrays``). The scalar path's particles are scattered over arrays of every
    particle ever injected; issued for all of a step's at once, their cache misses overlap
    instead of each stalling ``advance`` in turn."""
    _prefetch(mass, i, 0)
    _prefetch(drag_k, i, 0)
    _prefetch(in_contact, i, 0)
    _prefetch(c_slots, i, 0)
    _prefetch(c_element, i, 0)
    _prefetch(c_element, i, 23)  # to c_steps of slot 0 (a row of 48 bytes may cross a line)
    _prefetch(diam, i, 0)
    _prefetch(status, i, 0)
    for off in range(0, SLOT_ROW_BYTES, 64):
        _prefetch(cf, i, off)
    _prefetch(cf, i, SLOT_ROW_BYTES - 1)


SLOT_ROW_BYTES = 8 * SLOT_ROW_FLOATS
"""Bytes of one contact slot in ``ParticleArrays``' float block (17 contact columns, 5
vectors: ``engine.layout.SLOT_ROW_FLOATS``)."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def settle_slots(hot, q0, n_hot, hid, x, v, remaining, diam, dg, dg_lower, dg_spacing, cg_lower,
                 cg_cell, cg_nx, cg_ny, cg_start, cg_items, a, tang, length, normal, seg_closed,
                 end_vertex, vert, v_in, v_out, v_closed, n_mid, gbuf, gstamp, query, slow,
                 slow_q, mass, status, drag_k, in_contact, c_slots, cf, c_element, known, todo):
    """After :func:`flight_hot`, for slots ``q0..n_hot-1``: each slot whose carried clearance
    ran out (``REFRESH``) reads the distance grid's and takes its flight where the grid's bounds
    at its chord's ends clear it (:func:`_chord_clearance`, whose bound it carries on); if not,
    its chord gets the swept test, and with no hit it takes the flight too, with no clearance
    carried (``-inf``: the grid is read next step). The slots left (a hit, in contact,
    ``SLOW``) are written back to the particle arrays with their time to fly and listed, in
    slot order, in ``slow`` (particle ids) and ``slow_q`` (slots), with the hit of those the
    swept test sent there in ``known`` (``advance``'s; ``frac = -1`` for the others), and their
    contact state is prefetched (:func:`_prefetch_particle`). Returns (their number, the swept
    queries' counter). The slots not yet flown are first listed in ``todo`` (no branch: most
    slots are flown, and a test on each would be mispredicted on the others)."""
    n_todo = 0
    for q in range(q0, n_hot):
        todo[n_todo] = q
        n_todo += 1 if hot[FAR, q] != FLOWN else 0
    n_slow = 0
    for t in range(n_todo):
        q = todo[t]
        verdict = hot[FAR, q]
        i = hid[q]
        if verdict == REFRESH:
            r_i = 0.5 * diam[i]
            px, py = hot[PX, q], hot[PY, q]
            # the grid's bounds at the chord's two ends (most flights leaving a wall at a low
            # angle are cleared by the end's)
            carried = _chord_clearance(hot[OX, q], hot[OY, q], hot[TRAVEL, q],
                                       clearance(px, py, r_i, dg, dg_lower, dg_spacing), r_i,
                                       dg, dg_lower, dg_spacing)
            if carried >= 0.0:
                _take_flight(hot, q, carried)
                continue
            # within reach of a wall: the swept test of this flight's chord; only a hit
            # takes the scalar path (which flies its libm flight to this touch: known)
            query += 1
            nc = _gather(cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items, px, py,
                         hot[OX, q], hot[OY, q], gbuf, gstamp, query)
            frac, seg, hnx, hny, face = _swept(px, py, hot[OX, q] - px, hot[OY, q] - py, r_i,
                                               1.0, gbuf, nc, a, tang, length, normal,
                                               seg_closed, end_vertex, vert, v_in, v_out,
                                               v_closed, n_mid, gstamp, query)
            if frac == np.inf:  # no clearance known: the grid is read next step
                _take_flight(hot, q, -np.inf)
                continue
            known[n_slow, KNOWN_FRAC], known[n_slow, KNOWN_SEGMENT] = frac, seg
            known[n_slow, KNOWN_NX], known[n_slow, KNOWN_NY] = hnx, hny
            known[n_slow, KNOWN_FACE] = face
        else:
            known[n_slow, KNOWN_FRAC] = -1.0
        _store_slot(hot, q, i, x, v)
        remaining[i] = hot[H, q]
        hot[BUD, q] = -np.inf
        _prefetch_particle(i, mass, diam, status, drag_k, in_contact, c_slots, cf, c_element)
        slow[n_slow] = i
        slow_q[n_slow] = q
        n_slow += 1
    return n_slow, query


# -- whole steps in one call -------------------------------------------------------------------
STOP_STEPS, STOP_FINISHED, STOP_PYTHON, STOP_OUTPUT, STOP_BUFFER = 0, 1, 2, 3, 4
"""Why :func:`run_steps` returned: its step count done, the run finished, the next step injects
a parcel close to a wall (done by the Python step), an output time was reached, the events of
the call fill half the event buffer it was given."""

EVENTS_PER_PARTICLE = 4
"""Room kept in the event buffer, per particle taking :func:`advance` in a step, before it is
called (the buffer grows if it has less; ``advance`` counts every event, and a step that
still overflows raises)."""

ERR_OVERDAMPED, ERR_PIECES, ERR_NONFINITE, ERR_INSIDE, ERR_GAS, ERR_CORNER = 1, 2, 3, 4, 5, 6
"""Error codes of :func:`run_steps` (reasons in ``simulation``)."""

SIDE_INLET, SIDE_OUTLET, SIDE_SYMMETRY, SIDE_PERIODIC, SIDE_WALL = 0, 1, 2, 3, 4


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _flag(i, code, status, in_contact, c_slots, remaining, err, n_err):
    status[i] = ERROR
    in_contact[i] = False
    c_slots[i] = 0
    remaining[i] = 0.0
    if n_err < err.shape[0]:
        err[n_err, ERROR_PARTICLE] = i
        err[n_err, ERROR_CODE] = code
    return n_err + 1


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _axis(coord, origin, step, offset, n_nodes, periodic, n_cells):
    """``gas.field._axis`` for one coordinate: (lower node, upper node, upper weight)."""
    f = (coord - origin) / step - offset
    fl = math.floor(f)
    w = f - fl
    i0 = int(fl)
    if periodic:
        return i0 % n_cells, (i0 + 1) % n_cells, w
    if i0 < 0 or i0 >= n_nodes - 1:
        w = 0.0
    i0 = min(max(i0, 0), n_nodes - 1)
    return i0, min(i0 + 1, n_nodes - 1), w


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _bilinear(arr, i0, i1, wx, j0, j1, wy):
    return ((1.0 - wx) * ((1.0 - wy) * arr[i0, j0] + wy * arr[i0, j1])
            + wx * ((1.0 - wy) * arr[i1, j0] + wy * arr[i1, j1]))


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def sample_grid(px, py, gp, gu, gv, ge):
    """``GridCarrier.sample`` at one point: (u, v, eps_f), NaN outside. ``gp`` = (x0, y0,
    dx, dy, nx, ny, periodic x, periodic y, x0 + lx, y0 + ly)."""
    x0, y0, dx, dy = gp[GRID_X0], gp[GRID_Y0], gp[GRID_DX], gp[GRID_DY]
    nx, ny = int(gp[GRID_NX]), int(gp[GRID_NY])
    perx, pery = gp[GRID_PERIODIC_X] != 0.0, gp[GRID_PERIODIC_Y] != 0.0
    if (not (math.isfinite(px) and math.isfinite(py))
            or (not perx and (px < x0 or px > gp[GRID_X1]))
            or (not pery and (py < y0 or py > gp[GRID_Y1]))):
        return np.nan, np.nan, np.nan
    fi0, fi1, fwx = _axis(px, x0, dx, 0.0, nx + 1, perx, nx)
    ci0, ci1, cwx = _axis(px, x0, dx, 0.5, nx, perx, nx)
    fj0, fj1, fwy = _axis(py, y0, dy, 0.0, ny + 1, pery, ny)
    cj0, cj1, cwy = _axis(py, y0, dy, 0.5, ny, pery, ny)
    return (_bilinear(gu, fi0, fi1, fwx, cj0, cj1, cwy),
            _bilinear(gv, ci0, ci1, cwx, fj0, fj1, fwy),
            _bilinear(ge, ci0, ci1, cwx, cj0, cj1, cwy))


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _choose_dt(speed, dtp):
    """The time step (``Stepper.choose_dt`` calls it); ``dtp``: diameter fraction, smallest
    diameter, vacuum flag,
    largest gas speed, gas density, viscosity, drag law (its code), particle density, drag
    time fraction, end time (0: none)."""
    d_min = dtp[DT_D_MIN]
    dt = dtp[DT_DIAMETER_FRACTION] * d_min / max(speed, SPEED_FLOOR)
    if dtp[DT_VACUUM] == 0.0:
        slip = max(speed, dtp[DT_GAS_MAX_SPEED])
        re = dtp[DT_RHO_F] * slip * d_min / dtp[DT_MU]
        f = drag_factor(re, 1.0, int(dtp[DT_DRAG]))  # the law at eps_f = 1
        rate = f * STOKES_RATE_FACTOR * dtp[DT_MU] / (dtp[DT_RHO_P] * d_min * d_min)
        dt = min(dt, dtp[DT_DRAG_TIME_FRACTION] / rate)
    if dtp[DT_END_TIME] > 0.0:
        dt = min(dt, dtp[DT_END_TIME])
    return dt


@njit(cache=True, error_model="numpy")
def run_workspace(n_particles, n_segments):
    """The workspace of :func:`run_steps` for ``n_particles`` particles (its ``active`` array's
    size) and ``n_segments`` wall segments: the hot state and its slot lists (the section
    above; ``settle_slots``' list of the slots it takes), ``settle_slots``' hits for
    ``advance`` (rows of :data:`KNOWN_FIELDS`), the swept test's candidate list and stamps,
    and :func:`advance_workspace`."""
    cap = max(n_particles, 1)
    wsf, wsi = advance_workspace(n_segments)
    return (np.empty((HOT_ROWS, cap)), np.empty(cap, dtype=np.int64),
            np.full(n_particles, -1, dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty((cap, KNOWN_FIELDS)),
            np.empty(max(n_segments, 1), dtype=np.int64),
            np.full(n_segments, -1, dtype=np.int64), wsf, wsi)


@njit(cache=True, error_model="numpy")
def run_steps(k_max, st_f, st_i, active, dtp, run_p, plan_time, plan_pos, plan_vel,
              plan_clear, bounds, sides, exits, t_inject, exit_side, traj_ids, traj, err,
              remaining, x, v, diam, mass, rho_p, status, in_contact, c_slots, c_element,
              c_wall, c_normal, c_stretch, c_v_in, c_n_in, c_x_in, c_steps, cf, element_of,
              wall_of, gas_u, grav, rho_f, mu, drag_law, drag_k, gas_uniform, closure, rest_kind,
              rest_tab, overlap_frac, t_col_fixed, rule, steps_per_contact, integ, rules, a, b,
              tang,
              normal, length, seg_closed, end_vertex, vert, v_in, v_out, v_closed, n_mid, dg,
              dg_lower, dg_spacing, cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items, ev,
              max_pieces, poly_pts, poly_start, gas_grid, gp, gu, gv, ge, eps_f, log_re, ws):
    """Up to ``k_max`` whole steps of ``Stepper.step`` (a uniform gas or a carrier's
    ``kernel_fields``): the
    time step from the fastest particle, injection, :func:`advance`, the domain's sides, the
    non-finite check, the trajectories, with the same arithmetic as the Python step.

    ``st_f`` (``ST_TIME``, ``ST_DT``) and ``st_i`` (``ST_STEP`` .. ``ST_MOVING``) are the run's
    state in and out, ``run_p`` its parameters (``RUN_INJECTION_SPEED`` .. ``RUN_LEAD_STEPS``; the
    block size is :data:`HOT_BLOCK`), ``dtp`` the time step's (:func:`_choose_dt`):
    :mod:`particle_erosion.engine.layout` names their entries. ``active[:st_i[ST_ACTIVE]]`` are the
    particles in the domain; events go to ``ev`` from event ``st_i[ST_EVENTS]`` on (blocks,
    :func:`_end_slots`), errors (particle, code) to ``err``, trajectory rows to ``traj[k]``. Every
    ``run_p[RUN_CHECK_EVERY]``-th step (``DistanceGrid.inside_solid`` of the Python check) the
    particles near a wall whose centre lies inside a closed wall (polygons
    ``poly_pts[poly_start[w]:poly_start[w + 1]]``) are flagged. Returns (steps done, stop reason,
    the event buffer: ``ev``, or a larger copy holding its rows if the call's events needed more
    room). With ``gas_grid`` the gas is sampled from the grid field (``sample_grid``) at each
    particle at the start of each step; a particle outside it is
    flagged. ``log_re`` (a row per particle: ``ln Re``, and the velocity it goes with) carries
    :func:`flight_hot`'s ``ln Re`` from one call to the next, so that where a run's calls end does
    not change its results. ``ws``: the call's workspace, from :func:`run_workspace` (kept by the
    caller from one call to the next; its values on entry do not matter).

    Within the call the particles in the domain live in hot slots (the section above):
    :func:`flight_hot` flies them all, :func:`settle_slots` decides the rest near walls,
    ``advance`` takes hits and contacts, :func:`sides_scan` ends the step. The particle arrays
    are written back for the scalar path's particles and, for all, at the end of the call;
    ``active`` then lists the particles in the domain in id order. The results match the
    per-step Python path to round-off (the flight's polynomials), not bit for bit.
    """
    n = plan_time.size
    inj_speed, stall = run_p[RUN_INJECTION_SPEED], run_p[RUN_STALL_SPEED]
    next_out = run_p[RUN_NEXT_OUTPUT]
    check_every = int(run_p[RUN_CHECK_EVERY])
    block = max(int(run_p[RUN_BLOCK]), 1)
    lead_steps = run_p[RUN_LEAD_STEPS] if integ == 0 else 0.0
    stall2 = stall * stall
    end_time = dtp[DT_END_TIME]
    time = st_f[ST_TIME]
    step = st_i[ST_STEP]
    p_steps = st_i[ST_PARTICLE_STEPS]
    nxt = st_i[ST_NEXT_PARCEL]
    n_act = st_i[ST_ACTIVE]
    n_ev = st_i[ST_EVENTS]
    n_err = st_i[ST_ERRORS]
    stop = STOP_STEPS
    done = 0
    fast_flight = rho_f == 0.0 or drag_law <= FAST_DRAG_LAWS
    # straight flights (no gravity; a gas at rest, or none): ln Re carried (flight_hot)
    straight = (grav[0] == 0.0 and grav[1] == 0.0 and not gas_grid
                and (rho_f == 0.0 or (gas_uniform != 0 and gas_u[0, 0] == 0.0
                                      and gas_u[0, 1] == 0.0)))
    gvx, gvy = grav[0], grav[1]
    poly_box = np.empty((max(poly_start.size - 1, 0), 4))  # x and y ranges of each polygon
    for w in range(poly_start.size - 1):
        lo, hi = poly_start[w], poly_start[w + 1]
        poly_box[w, 0], poly_box[w, 1] = np.inf, -np.inf
        poly_box[w, 2], poly_box[w, 3] = np.inf, -np.inf
        for k in range(lo, hi):
            poly_box[w, 0] = min(poly_box[w, 0], poly_pts[k, 0])
            poly_box[w, 1] = max(poly_box[w, 1], poly_pts[k, 0])
            poly_box[w, 2] = min(poly_box[w, 2], poly_pts[k, 1])
            poly_box[w, 3] = max(poly_box[w, 3], poly_pts[k, 1])
    # the hot state: one contiguous slot per particle in the domain (the hot slots above); the
    # particle arrays (by id) are up to date only for the slots in the scalar path, and for
    # all at the end of the call
    # (the workspace: kept between calls, so that a call writes no memory new to the process)
    hot, hid, slot_of, slow, slow_q, dead, todo, known, gbuf, gstamp, wsf, wsi = ws
    if hot.shape[1] < max(active.size, 1) or slot_of.size != x.shape[0] or (
            gstamp.size != a.shape[0]):
        raise ValueError("run_steps: workspace too small (run_workspace)")
    slot_of[:] = -1
    gstamp[:] = -1  # swept-test candidates (_gather), stamped by query
    query = 0
    m = 0
    for q in range(n_act):
        i = active[q]
        if status[i] != ACTIVE:
            continue
        _load_slot(hot, hid, slot_of, m, i, x, v, drag_k, gas_u, gas_uniform, in_contact,
                   log_re)
        hot[H, m] = min(remaining[i], 0.0)  # minus the lead of a contact run ahead
        m += 1
    n_hot = m
    s2, fvx, fvy, moving = _fastest(hot, n_hot, stall2)
    for k in range(k_max):
        # finished? (Simulation.finished)
        if end_time > 0.0 and time >= end_time:
            stop = STOP_FINISHED
            break
        if nxt >= n and moving == 0:
            stop = STOP_FINISHED
            break
        # the time step (Stepper.adapt_dt): the fastest particle by its squared speed,
        # then its speed as NumPy computes it
        speed = np.hypot(fvx, fvy) if s2 >= 0.0 else 0.0
        if nxt < n:
            speed = max(speed, inj_speed)
        dt = _choose_dt(max(max(speed, dtp[DT_GAS_MAX_SPEED]), stall), dtp)
        t0 = time
        t1 = t0 + dt
        i1 = np.searchsorted(plan_time, t1)
        if k > 0 and n_ev > ev.shape[0] * ev.shape[2] // 2:
            stop = STOP_BUFFER
            break
        clear = True
        for j in range(nxt, i1):
            if plan_clear[j] == 0:
                clear = False
        if not clear:
            stop = STOP_PYTHON
            break
        st_f[ST_DT] = dt
        lead = lead_steps * dt
        for q in range(n_hot):  # a slot whose contact ran past the last step's end (H < 0)
            hot[H, q] = dt + min(hot[H, q], 0.0)  # waits out its lead
        for j in range(nxt, i1):
            status[j] = ACTIVE
            x[j, 0], x[j, 1] = plan_pos[j, 0], plan_pos[j, 1]
            v[j, 0], v[j, 1] = plan_vel[j, 0], plan_vel[j, 1]
            t_inject[j] = plan_time[j]
            remaining[j] = t1 - max(plan_time[j], t0)
            _load_slot(hot, hid, slot_of, n_hot, j, x, v, drag_k, gas_u, gas_uniform,
                       in_contact, log_re)
            hot[H, n_hot] = remaining[j]
            n_hot += 1
        nxt = max(nxt, i1)
        if gas_grid:  # the gas at each particle, frozen over the step
            n_dead = 0
            for q in range(n_hot):
                i = hid[q]
                gas_u[i, 0], gas_u[i, 1], eps_f[i] = sample_grid(hot[PX, q], hot[PY, q], gp, gu,
                                                                 gv, ge)
                hot[UX, q], hot[UY, q] = gas_u[i, 0], gas_u[i, 1]
                if not (math.isfinite(gas_u[i, 0]) and math.isfinite(gas_u[i, 1])
                        and math.isfinite(eps_f[i])):
                    _store_slot(hot, q, i, x, v)
                    n_err = _flag(i, ERR_GAS, status, in_contact, c_slots, remaining, err,
                                  n_err)
                    dead[n_dead] = q
                    n_dead += 1
            n_hot = _drop_slots(hot, hid, slot_of, n_hot, dead, n_dead)
        p_steps += n_hot
        # every particle in the domain has time left (dt > 0; a parcel due before t1): those
        # whose clearance covers the flight fly in one vectorised pass; where it does not, the
        # distance grid is read again; the others (near a wall, in contact) take ``advance``
        # the slots are taken in blocks (run_p[RUN_BLOCK], HOT_BLOCK), each through every phase
        # before the next (its rows stay in the cache); slot order, and so every result, is the same
        n_dead = 0
        s2, moving = -1.0, 0
        s2_q0 = 0  # the first block holding the largest squared speed (the fastest's search)
        for q0 in range(0, n_hot, block):
            q1 = min(q0 + block, n_hot)
            if fast_flight:
                flight_hot(hot, q0, q1, gvx, gvy, drag_law, rho_f, straight)
            else:
                hot[FAR, q0:q1] = SLOW
            n_slow, query = settle_slots(hot, q0, q1, hid, x, v, remaining, diam, dg, dg_lower,
                                         dg_spacing, cg_lower, cg_cell, cg_nx, cg_ny, cg_start,
                                         cg_items, a, tang, length, normal, seg_closed, end_vertex,
                                         vert, v_in, v_out, v_closed, n_mid, gbuf, gstamp, query,
                                         slow, slow_q, mass, status, drag_k, in_contact, c_slots,
                                         cf, c_element, known, todo)
            need = n_ev + EVENTS_PER_PARTICLE * n_slow + 64  # (only these end contacts)
            if ev.shape[0] * ev.shape[2] < need:
                grown = np.empty((max(2 * ev.shape[0], -(-need // ev.shape[2])), ev.shape[1],
                                  ev.shape[2]))
                grown[:ev.shape[0]] = ev
                ev = grown
            # (a block with no slot for the scalar path skips advance and its workspace)
            got = 0 if n_slow == 0 else advance(
                          slow[:n_slow], t1, remaining, x, v, diam, mass, rho_p, status,
                          in_contact, c_slots, c_element, c_wall, c_normal, c_stretch, c_v_in,
                          c_n_in, c_x_in, c_steps, cf, element_of, wall_of, gas_u, eps_f, grav,
                          rho_f, mu,
                          drag_law, drag_k, gas_uniform, closure, rest_kind, rest_tab, overlap_frac,
                          t_col_fixed,
                          rule, steps_per_contact, integ, rules, a, b, tang, normal, length,
                          seg_closed, end_vertex, vert, v_in, v_out, v_closed, n_mid, dg, dg_lower,
                          dg_spacing, cg_lower, cg_cell, cg_nx, cg_ny, cg_start, cg_items,
                          ev, n_ev, max_pieces, known, lead, wsf, wsi)
            ok = got >= 0
            if not ok:
                n_err = _flag(-1 - got, ERR_PIECES, status, in_contact, c_slots, remaining, err,
                              n_err)
            else:
                if got > ev.shape[0] * ev.shape[2] - n_ev:
                    raise RuntimeError("event buffer overflow")
                n_ev += got
            for r_ in range(n_slow):  # the scalar path's particles back into their slots
                i, q = slow[r_], slow_q[r_]
                if status[i] != ACTIVE:
                    if ok and status[i] == ERROR:  # advance's over-damped contact, or a jam
                        n_err = _flag(i, ERR_CORNER if remaining[i] == JAMMED else ERR_OVERDAMPED,
                                      status, in_contact, c_slots, remaining, err, n_err)
                    hot[CON, q] = DEAD
                    dead[n_dead] = q
                    n_dead += 1
                    continue
                hot[PX, q], hot[PY, q] = x[i, 0], x[i, 1]
                hot[VX, q], hot[VY, q] = v[i, 0], v[i, 1]
                hot[CON, q] = 1.0 if in_contact[i] else 0.0
                hot[H, q] = remaining[i]  # 0, or minus a lead
                if straight:
                    set_log_re(hot, q)
            # the domain's sides (Domain.apply), the non-finite check, and what the next step
            # needs (the fastest, who still moves): a vectorised scan, then (after the blocks) the
            # few slots outside the domain's box or not finite one by one
            sb, mb = sides_scan(hot, q0, q1, bounds[0], bounds[1], bounds[2], bounds[3], stall2)
            if sb > s2:
                s2, s2_q0 = sb, q0
            moving += mb
        best = -1.0
        bvx, bvy = 0.0, 0.0
        for q in range(n_hot):
            if hot[TRAVEL, q] != 1.0:
                continue
            i = hid[q]
            if hot[CON, q] == 0.0:
                for axis in range(2):
                    lo, hi = bounds[2 * axis], bounds[2 * axis + 1]
                    row = PX + axis
                    pos = hot[row, q]
                    if sides[2 * axis] == SIDE_PERIODIC:
                        span = hi - lo
                        if pos < lo:
                            hot[row, q] += span * math.ceil((lo - pos) / span)
                            hot[BUD, q] = -np.inf
                        elif pos > hi:
                            hot[row, q] -= span * math.ceil((pos - hi) / span)
                            hot[BUD, q] = -np.inf
                        continue
                    if pos < lo:
                        kind, bound, side = sides[2 * axis], lo, 2 * axis
                    elif pos > hi:
                        kind, bound, side = sides[2 * axis + 1], hi, 2 * axis + 1
                    else:
                        continue
                    if kind == SIDE_SYMMETRY:
                        hot[row, q] = 2.0 * bound - hot[row, q]
                        hot[VX + axis, q] = -hot[VX + axis, q]
                        hot[BUD, q] = -np.inf
                    elif kind == SIDE_INLET or kind == SIDE_OUTLET:
                        status[i] = EXITED
                        exit_side[i] = side
                        exits[side] += 1
                        break
                if status[i] != ACTIVE:
                    _store_slot(hot, q, i, x, v)
                    hot[CON, q] = DEAD
                    dead[n_dead] = q
                    n_dead += 1
                    continue
            if not (math.isfinite(hot[PX, q]) and math.isfinite(hot[PY, q])
                    and math.isfinite(hot[VX, q]) and math.isfinite(hot[VY, q])):
                _store_slot(hot, q, i, x, v)
                n_err = _flag(i, ERR_NONFINITE, status, in_contact, c_slots, remaining, err,
                              n_err)
                hot[CON, q] = DEAD
                dead[n_dead] = q
                n_dead += 1
                continue
            w2 = hot[VX, q] * hot[VX, q] + hot[VY, q] * hot[VY, q]
            if w2 >= stall2:
                moving += 1
            if w2 > best:
                best = w2
                bvx, bvy = hot[VX, q], hot[VY, q]
        if best > s2:
            s2 = best
            fvx, fvy = bvx, bvy
        elif s2 >= 0.0:
            for q in range(s2_q0, n_hot):  # (no earlier block holds it)
                if hot[OX, q] == s2:
                    fvx, fvy = hot[VX, q], hot[VY, q]
                    break
        for q in range(traj_ids.size):
            j = traj_ids[q]
            if status[j] == ACTIVE:
                sl = slot_of[j]
                traj[k, q, 0], traj[k, q, 1] = hot[PX, sl], hot[PY, sl]
            else:
                traj[k, q, 0], traj[k, q, 1] = np.nan, np.nan
        if step % check_every == 0:  # centres inside a solid (Stepper.check)
            for q in range(n_hot):
                # a slot carrying a clearance >= 0 (a lower bound of its gap) has its centre
                # at least a radius from every wall, where the grid's bound would send none
                # to the polygon test either
                if hot[BUD, q] >= 0.0:
                    continue
                i = hid[q]
                if status[i] != ACTIVE:
                    continue
                px, py = hot[PX, q], hot[PY, q]
                bad = False
                if clearance(px, py, 0.5 * diam[i], dg, dg_lower, dg_spacing) < 0.0:
                    for w in range(poly_start.size - 1):
                        if not (poly_box[w, 0] <= px <= poly_box[w, 1]
                                and poly_box[w, 2] <= py <= poly_box[w, 3]):
                            continue
                        if _inside_polygon(px, py, poly_pts, poly_start[w], poly_start[w + 1]):
                            bad = True
                            break
                if bad:
                    if hot[VX, q] * hot[VX, q] + hot[VY, q] * hot[VY, q] >= stall2:
                        moving -= 1
                    _store_slot(hot, q, i, x, v)
                    n_err = _flag(i, ERR_INSIDE, status, in_contact, c_slots, remaining, err,
                                  n_err)
                    if traj_ids.size:
                        for q2 in range(traj_ids.size):
                            if traj_ids[q2] == i:
                                traj[k, q2, 0], traj[k, q2, 1] = np.nan, np.nan
                    hot[CON, q] = DEAD
                    dead[n_dead] = q
                    n_dead += 1
        _sort_ints(dead, n_dead)
        n_hot = _drop_slots(hot, hid, slot_of, n_hot, dead, n_dead)
        time = t1
        step += 1
        done += 1
        st_i[ST_MOVING] = moving
        if time >= next_out:
            stop = STOP_OUTPUT
            break
    # back to the particle arrays, in id order
    for q in range(n_hot):
        i = hid[q]
        _store_slot(hot, q, i, x, v)
        remaining[i] = min(hot[H, q], 0.0)
        log_re[i, LOG_RE] = hot[LRE, q]
        log_re[i, LOG_RE_VX], log_re[i, LOG_RE_VY] = hot[VX, q], hot[VY, q]
    if 16 * n_hot >= slot_of.size:  # most particles in the domain: one pass over the ids
        m = 0
        for i in range(slot_of.size):
            if slot_of[i] >= 0:
                active[m] = i
                m += 1
    else:
        active[:n_hot] = np.sort(hid[:n_hot])
    st_f[ST_TIME] = time
    st_i[ST_STEP] = step
    st_i[ST_PARTICLE_STEPS] = p_steps
    st_i[ST_NEXT_PARCEL] = nxt
    st_i[ST_ACTIVE] = n_hot
    st_i[ST_EVENTS] = n_ev
    st_i[ST_ERRORS] = n_err
    return done, stop, ev


@njit(cache=True, inline="always", error_model="numpy")
def _load_slot(hot, hid, slot_of, q, i, x, v, drag_k, gas_u, gas_uniform, in_contact, log_re):
    """Put particle ``i`` into hot slot ``q`` (the hot slots above), clearance unknown; its
    ``ln Re`` from ``log_re`` if it was kept there with the same velocity, else anew."""
    hid[q] = i
    slot_of[i] = q
    hot[PX, q], hot[PY, q] = x[i, 0], x[i, 1]
    hot[VX, q], hot[VY, q] = v[i, 0], v[i, 1]
    hot[K0, q], hot[K1, q] = drag_k[i, DRAG_K_RE], drag_k[i, DRAG_K_STOKES]
    g = 0 if gas_uniform else i
    hot[UX, q], hot[UY, q] = gas_u[g, 0], gas_u[g, 1]
    hot[BUD, q] = -np.inf
    hot[CON, q] = 1.0 if in_contact[i] else 0.0
    if log_re[i, LOG_RE_VX] == v[i, 0] and log_re[i, LOG_RE_VY] == v[i, 1]:
        hot[LRE, q] = log_re[i, LOG_RE]
    else:
        set_log_re(hot, q)


@njit(cache=True, inline="always", error_model="numpy")
def _store_slot(hot, q, i, x, v):
    """Hot slot ``q``'s position and velocity back to particle ``i``."""
    x[i, 0], x[i, 1] = hot[PX, q], hot[PY, q]
    v[i, 0], v[i, 1] = hot[VX, q], hot[VY, q]


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _drop_slots(hot, hid, slot_of, n_hot, dead, n_dead):
    """Remove hot slots ``dead[:n_dead]`` (ascending): each takes the last slot's contents.
    Returns the new slot count."""
    for r_ in range(n_dead - 1, -1, -1):
        q = dead[r_]
        slot_of[hid[q]] = -1
        last = n_hot - 1
        if q != last:
            for row in range(HOT_ROWS):
                hot[row, q] = hot[row, last]
            hid[q] = hid[last]
            slot_of[hid[q]] = q
        n_hot -= 1
    return n_hot


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _sort_ints(a, n):
    """Sort ``a[:n]`` in place (insertion sort: a handful of slots per step)."""
    for k in range(1, n):
        key = a[k]
        j = k - 1
        while j >= 0 and a[j] > key:
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = key


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _fastest(hot, n_hot, stall2):
    """(largest squared speed, that velocity, slots moving faster than the stall speed)."""
    s2 = -1.0
    fvx, fvy = 0.0, 0.0
    moving = 0
    for q in range(n_hot):
        w2 = hot[VX, q] * hot[VX, q] + hot[VY, q] * hot[VY, q]
        if w2 > s2:
            s2 = w2
            fvx, fvy = hot[VX, q], hot[VY, q]
        if w2 >= stall2:
            moving += 1
    return s2, fvx, fvy, moving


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


# Last: the cached kernels are dropped if the constants they froze have changed since
# (the cache itself only notices an edit of this file).
_kernel_cache.drop_stale_kernels(sys.modules[__name__])
