"""Neighbour search for particle-particle contacts: a sorted cell list and a swept pair test.

The pair phase of a step (:mod:`particle_erosion.engine.pairs`, ``docs/pair_contacts.md``)
calls it; nothing in :mod:`particle_erosion.engine.kernels` imports it, so its kernels are
compiled and cached on their own, and only in runs with collisions on.

* :func:`candidate_pairs_among` (and :func:`candidate_pairs`, all particles): every pair of
  particles whose centres lie closer than ``reach``, in O(N): the particles are sorted by the
  cell of a uniform grid of cells at least ``reach`` wide (a counting sort), and each is
  compared with the later ones of its own cell and those of 4 of its 8 neighbouring cells,
  each pair once. Either axis may be periodic (minimum image; the period must exceed twice
  ``reach`` for the nearest image to be the only one in reach).
* :class:`KeptPairs`: the candidate list kept over several steps (a Verlet list with a
  skin), built by :func:`candidate_pairs_among` at a larger reach and filtered each step
  (:func:`pairs_within`) to the pairs :func:`candidate_pairs_among` would give;
  :func:`pair_lists` the candidate pairs of each particle (CSR).
* :func:`swept_pair_times`: for candidate pairs moving linearly over a step ``dt``, the first
  time in ``[0, dt]`` at which their surfaces meet while approaching (the smaller root of
  ``|r + w t| = R_a + R_b``), ``inf`` where they do not. With ``reach`` from
  :func:`swept_reach` (twice the largest radius plus the relative displacement over the step
  at twice the largest particle speed) no approaching pair can pass through another within
  a step unseen, however long the step.

Compiled with Numba (``cache=True``), one signature each (float64 arrays, C order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_CELLS_PER_AXIS = 1 << 15
"""Most cells along one axis of the cell list (1): a reach far below the domain's size would
otherwise make a grid larger than the particles need."""

CELLS_PER_PARTICLE = 2.0
"""Most cells of the cell list per particle paired (1), about: cells narrower than the mean
spacing are mostly empty, and each costs a visit per neighbour."""

CELL_WIDTH_MARGIN = 1e-9
"""Relative margin on the cell width over ``reach`` (1): a centre within rounding of a cell's
edge may be counted in the next cell, and its pairs must still lie in the cells next to it."""

KEPT_REACH_FACTOR = 3.0
"""Reach of a kept candidate list (:class:`KeptPairs`) over the step's swept reach at its
build (1): a skin of twice that reach, the list serving while the particles move less than
the reach (5 steps of the pair benchmark's, ``benchmarks/README.md``)."""

KEPT_REACH_MARGIN = 1e-9
"""Relative margin on the kept list's reach in its test of validity (1): the distances of the
build and of the test are rounded."""

KEPT_PERIOD_SHARE = 0.49
"""Largest reach of a kept list as a share of a periodic side (1): below half of it, the
nearest image the only one in reach."""

HALF_STENCIL_X = (0, 1, -1, 0, 1)
"""Cell offsets along x of the half stencil (1): the own cell, then right and the three above."""
HALF_STENCIL_Y = (0, 0, 1, 1, 1)
"""Cell offsets along y of the half stencil (1)."""


def swept_reach(max_radius: float, max_speed: float, dt: float) -> float:
    """Centre distance (m) within which a pair may touch during a step of ``dt`` (s):
    ``2 R_max + 2 v_max dt``, the contact distance of the two largest particles plus the
    relative displacement of two particles at ``v_max`` (m/s) head-on."""
    return 2.0 * max_radius + 2.0 * max_speed * dt


@njit("int64(float64, float64)", cache=True)
def _cells_along(length, width):
    """Cells along an axis of ``length`` (m): as many as fit at least ``width`` (m) wide."""
    n = int(math.floor(length / width))
    return min(max(n, 1), MAX_CELLS_PER_AXIS)


@njit("int64(float64, float64, float64, int64, boolean)", cache=True)
def _cell_of(x, lo, inv_width, n, periodic):
    """Cell of coordinate ``x`` along an axis from ``lo`` of ``n`` cells ``1 / inv_width``
    wide: wrapped on a periodic axis, the edge cell beyond an open one's ends."""
    c = int(math.floor((x - lo) * inv_width))
    if c < 0 or c >= n:
        if periodic:
            c %= n
        elif c < 0:
            c = 0
        else:
            c = n - 1
    return c


@njit("float64(float64, float64, boolean)", cache=True)
def _image(d, length, periodic):
    """Minimum-image separation along one axis."""
    if periodic:
        d -= length * math.floor(d / length + 0.5)
    return d


@njit("int64(int64, int64, int64, boolean, int64, int64, boolean, boolean)", cache=True,
      inline="always")
def _stencil_cell(o, ax, ay, half, nx, ny, px, py):
    """The cell (``ex + nx ey``) that entry ``o`` of the stencil visits from cell ``(ax, ay)``
    of an ``nx`` by ``ny`` grid, -1 if it visits none: the half stencil (own cell, right, the
    three above) where ``half``, else all 9, each distinct cell once on a periodic axis of
    fewer than 3 cells; periodic axes (``px``, ``py``) wrap, others end."""
    if half:
        dx, dy = HALF_STENCIL_X[o], HALF_STENCIL_Y[o]
    else:
        dx, dy = o % 3 - 1, o // 3 - 1
        # a periodic axis of one or two cells: each distinct cell once
        if px and nx < 3 and dx != 0 and (nx == 1 or dx == 1):
            return -1
        if py and ny < 3 and dy != 0 and (ny == 1 or dy == 1):
            return -1
    ex, ey = ax + dx, ay + dy
    if ex < 0 or ex >= nx:
        if not px:
            return -1
        ex = ex + nx if ex < 0 else ex - nx
    if ey < 0 or ey >= ny:
        if not py:
            return -1
        ey = ey + ny if ey < 0 else ey - ny
    return ex + nx * ey


@njit("Tuple((int64, int64, int64[:], int64[:], int64[:], int64[:], int64[:]))(float64[:, :], "
      "int64[:], float64, float64[:], float64[:], boolean[:])", cache=True)
def _cell_sort(x, idx, reach, lo, hi, periodic):
    """The cell list of :func:`candidate_pairs_among`: a uniform grid of ``nx`` by ``ny``
    cells at least ``reach`` wide and at most about :data:`CELLS_PER_PARTICLE` per particle,
    and a counting sort of the particles ``idx`` into it. Returns ``(nx, ny, cx, cy, start,
    order, pos)``: each particle's cell (``cx[a]``, ``cy[a]``, ``a`` its position in
    ``idx``), each cell's first entry in the sorted order (``start``, ``nx ny + 1`` long), the
    particles by cell (``order``) and each particle's place in that order (``pos``, the
    inverse of ``order``)."""
    n = idx.shape[0]
    length_x = hi[0] - lo[0]
    length_y = hi[1] - lo[1]
    px, py = periodic[0], periodic[1]
    width = max(reach * (1.0 + CELL_WIDTH_MARGIN),
                math.sqrt(length_x * length_y / (CELLS_PER_PARTICLE * max(n, 1))))
    nx = _cells_along(length_x, width)
    ny = _cells_along(length_y, width)
    inv_x, inv_y = nx / length_x, ny / length_y
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    start = np.zeros(nx * ny + 1, np.int64)
    for a in range(n):
        i = idx[a]
        cx[a] = _cell_of(x[i, 0], lo[0], inv_x, nx, px)
        cy[a] = _cell_of(x[i, 1], lo[1], inv_y, ny, py)
        start[cx[a] + nx * cy[a] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    order = np.empty(n, np.int64)      # the particles (positions in idx) by cell
    pos = np.empty(n, np.int64)        # each particle's position in the cell order
    for a in range(n):
        c = cx[a] + nx * cy[a]
        order[start[c]] = a
        pos[a] = start[c]
        start[c] += 1
    for c in range(nx * ny, 0, -1):    # back to each cell's first entry
        start[c] = start[c - 1]
    start[0] = 0
    return nx, ny, cx, cy, start, order, pos


@njit("Tuple((int64[:], int64[:]))(float64[:, :], int64[:], float64, float64[:], float64[:], "
      "boolean[:])", cache=True)
def candidate_pairs_among(x, idx, reach, lo, hi, periodic):
    """All pairs of the particles ``idx`` whose centres are closer than ``reach`` (m).

    A sorted cell list: the particles ``idx`` are sorted by the cell of a uniform grid (a
    counting sort), their positions copied in that order, and each is compared with those
    after it in its own cell and with those of 4 of its 8 neighbouring cells (right, and the
    three above), so that each pair is met once; on a periodic axis of fewer than 3 cells,
    where neighbours coincide, with all 9 (each distinct cell once) and the later particle of
    the pair only. The cells are at least ``reach`` wide, and at most about
    :data:`CELLS_PER_PARTICLE` per particle (a dilute set would otherwise scan mostly empty
    cells).

    Parameters
    ----------
    x : float64 array, (n, 2)
        Centres (m) of all particles.
    idx : int64 array
        The particles to pair (indices into ``x``).
    reach : float
        Centre distance (m), > 0.
    lo, hi : float64 arrays, (2,)
        The box (m); on a periodic axis, its period (which must exceed twice ``reach``).
    periodic : bool array, (2,)
        Which axes are periodic.

    Returns
    -------
    first, second : int64 arrays
        The pairs as indices into ``x``, ``first`` the one earlier in ``idx``.
    """
    n = idx.shape[0]
    length_x = hi[0] - lo[0]
    length_y = hi[1] - lo[1]
    px, py = periodic[0], periodic[1]
    nx, ny, cx, cy, start, order, _ = _cell_sort(x, idx, reach, lo, hi, periodic)
    xs = np.empty(n)                   # positions in that order: the scans read in sequence
    ys = np.empty(n)
    for k in range(n):
        i = idx[order[k]]
        xs[k], ys[k] = x[i, 0], x[i, 1]
    reach2 = reach * reach
    inv_lx, inv_ly = 1.0 / length_x, 1.0 / length_y
    half = (nx >= 3 or not px) and (ny >= 3 or not py)
    first = np.empty(16 + n // 4, np.int64)
    second = np.empty(16 + n // 4, np.int64)
    count = 0
    for k in range(n):
        a = order[k]
        ax, ay = cx[a], cy[a]
        xi, yi = xs[k], ys[k]
        for o in range(5 if half else 9):
            e = _stencil_cell(o, ax, ay, half, nx, ny, px, py)
            if e < 0:
                continue
            q0 = k + 1 if (half and o == 0) else start[e]
            for q in range(q0, start[e + 1]):
                if not half and order[q] <= a:
                    continue
                ddx = xs[q] - xi
                if px:
                    ddx -= length_x * math.floor(ddx * inv_lx + 0.5)
                ddy = ys[q] - yi
                if py:
                    ddy -= length_y * math.floor(ddy * inv_ly + 0.5)
                if ddx * ddx + ddy * ddy < reach2:
                    if count == first.shape[0]:
                        grown = np.empty(2 * count, np.int64)
                        grown[:count] = first
                        first = grown
                        grown = np.empty(2 * count, np.int64)
                        grown[:count] = second
                        second = grown
                    b = order[q]
                    lo_ab, hi_ab = (a, b) if a < b else (b, a)
                    first[count] = idx[lo_ab]
                    second[count] = idx[hi_ab]
                    count += 1
    return first[:count].copy(), second[:count].copy()


@njit("Tuple((int64[:], int64[:]))(float64[:, :], float64, float64[:], float64[:], "
      "boolean[:])", cache=True)
def candidate_pairs(x, reach, lo, hi, periodic):
    """All pairs ``(i, j)``, ``i < j``, whose centres are closer than ``reach`` (m):
    :func:`candidate_pairs_among` of all the particles ``x`` (``(n, 2)``, m)."""
    return candidate_pairs_among(x, np.arange(x.shape[0]), reach, lo, hi, periodic)


@njit("float64(float64[:, :], int64[:], float64[:, :], float64[:], float64[:], boolean[:])",
      cache=True)
def largest_shift(x, idx, x0, lo, hi, periodic):
    """Largest distance (m) of the particles ``idx`` from ``x0`` (``x0[k]`` of ``idx[k]``),
    minimum image on a periodic axis of the box ``lo``, ``hi``."""
    top2 = 0.0
    lx, ly = hi[0] - lo[0], hi[1] - lo[1]
    for k in range(idx.shape[0]):
        i = idx[k]
        dx = _image(x[i, 0] - x0[k, 0], lx, periodic[0])
        dy = _image(x[i, 1] - x0[k, 1], ly, periodic[1])
        d2 = dx * dx + dy * dy
        if not d2 <= top2:  # (a NaN: the largest)
            top2 = d2
    return math.sqrt(top2)


@njit("int64(float64[:, :], int64[:], int64[:], float64, float64[:], float64[:], boolean[:], "
      "int64[:], int64[:])", cache=True)
def pairs_within(x, first_kept, second_kept, reach, lo, hi, periodic, first, second):
    """The pairs of ``first_kept``, ``second_kept`` whose centres are closer than ``reach``
    (m), as :func:`candidate_pairs_among` measures it (minimum image on a periodic axis),
    into ``first``, ``second`` in their order; returns how many."""
    length_x = hi[0] - lo[0]
    length_y = hi[1] - lo[1]
    inv_lx, inv_ly = 1.0 / length_x, 1.0 / length_y
    px, py = periodic[0], periodic[1]
    reach2 = reach * reach
    m = 0
    for k in range(first_kept.shape[0]):
        i, j = first_kept[k], second_kept[k]
        ddx = x[j, 0] - x[i, 0]
        if px:
            ddx -= length_x * math.floor(ddx * inv_lx + 0.5)
        ddy = x[j, 1] - x[i, 1]
        if py:
            ddy -= length_y * math.floor(ddy * inv_ly + 0.5)
        if ddx * ddx + ddy * ddy < reach2:
            first[m] = i
            second[m] = j
            m += 1
    return m


@njit("int64(int64, int64, int64, int64, boolean, int64, int64, boolean, boolean)", cache=True)
def _stencil_index(ax, ay, bx, by, half, nx, ny, px, py):
    """The stencil entry ``o`` by which :func:`candidate_pairs_among`'s scan of a particle in
    cell ``(ax, ay)`` visits cell ``(bx, by)`` first (its loop, its skips), -1 if none."""
    for o in range(5 if half else 9):
        if _stencil_cell(o, ax, ay, half, nx, ny, px, py) == bx + nx * by:
            return o
    return -1


@njit("int64(float64[:, :], int64[:], float64, float64[:], float64[:], boolean[:], int64[:], "
      "int64[:], int64, int64[:], int64[:], int64[:])", cache=True)
def in_cell_list_order(x, idx, reach, lo, hi, periodic, first, second, m, where, out_first,
                       out_second):
    """Pairs ``first[:m]``, ``second[:m]`` of the particles ``idx`` (``first`` the earlier in
    ``idx``) put into ``out_first``, ``out_second`` in the order in which
    :func:`candidate_pairs_among` at ``reach`` finds them: by the cell-sorted position of the
    particle whose scan meets the pair, then its stencil entry, then the other's position
    (the same cells, the same counting sort). ``where``: work array of ``len(x)`` (its values
    on entry do not matter). Returns ``m``; -1 if a pair is one that scan does not meet."""
    n = idx.shape[0]
    px, py = periodic[0], periodic[1]
    nx, ny, cx, cy, _, _, pos = _cell_sort(x, idx, reach, lo, hi, periodic)
    for a in range(n):
        where[idx[a]] = a
    half = (nx >= 3 or not px) and (ny >= 3 or not py)
    key = np.empty(m, np.int64)
    for k in range(m):
        a, b = where[first[k]], where[second[k]]
        if half and cx[a] == cx[b] and cy[a] == cy[b]:
            s, t, o = (a, b, 0) if pos[a] < pos[b] else (b, a, 0)
        elif half:
            s, t = a, b
            o = _stencil_index(cx[a], cy[a], cx[b], cy[b], half, nx, ny, px, py)
            if o < 0:
                s, t = b, a
                o = _stencil_index(cx[b], cy[b], cx[a], cy[a], half, nx, ny, px, py)
        else:  # the full stencil: met from the one earlier in idx
            s, t = a, b
            o = _stencil_index(cx[a], cy[a], cx[b], cy[b], half, nx, ny, px, py)
        if o < 0:
            return -1
        key[k] = (pos[s] * 9 + o) * n + pos[t]
    order = np.argsort(key)
    for k in range(m):
        out_first[k] = first[order[k]]
        out_second[k] = second[order[k]]
    return m


@njit("void(int64[:], int64[:], int64[:], int64[:])", cache=True)
def pair_lists(first, second, nb_start, nb_pair):
    """The candidate pairs of each particle (CSR): ``nb_pair[nb_start[i]:nb_start[i + 1]]``
    the pairs ``k`` with ``first[k] == i``, then those with ``second[k] == i``, each in
    increasing ``k`` (the stable ``argsort`` of ``concatenate([first, second])`` modulo the
    pairs). ``nb_start``: ``n + 1`` entries; ``nb_pair``: at least ``2 len(first)``."""
    m = first.shape[0]
    nb_start[:] = 0
    for k in range(m):
        nb_start[first[k] + 1] += 1
        nb_start[second[k] + 1] += 1
    for i in range(nb_start.shape[0] - 1):
        nb_start[i + 1] += nb_start[i]
    for k in range(m):  # (the first ends, then the second ends: the stable order)
        i = first[k]
        nb_pair[nb_start[i]] = k
        nb_start[i] += 1
    for k in range(m):
        i = second[k]
        nb_pair[nb_start[i]] = k
        nb_start[i] += 1
    for i in range(nb_start.shape[0] - 1, 0, -1):  # back to each particle's first entry
        nb_start[i] = nb_start[i - 1]
    nb_start[0] = 0


class KeptPairs:
    """A candidate list kept over several steps (a Verlet list with a skin).

    Built by :func:`candidate_pairs_among` at ``reach_factor`` times the step's reach, it
    holds every pair within ``reach`` while ``reach + 2 s <= reach_kept`` (``s``: the
    largest distance a particle has moved since the build, :func:`largest_shift`; two
    particles close by at most ``2 s``), and each step :func:`pairs_within` takes from it
    the pairs within the step's ``reach``: the same pairs as :func:`candidate_pairs_among`
    at ``reach``, put in its order (:func:`in_cell_list_order`: the pair phase breaks ties
    between events by it). Built again where that fails, where the particles paired are
    others, or every step with ``reach_factor = 1``.

    Parameters
    ----------
    reach_factor : float
        ``reach_kept / reach`` at a build (>= 1), capped below half a periodic side.
    """

    def __init__(self, reach_factor: float = KEPT_REACH_FACTOR) -> None:
        self.reach_factor = float(reach_factor)
        self.builds = 0
        """How many times the list was built."""
        self._act: np.ndarray | None = None
        self._x0 = np.zeros((0, 2))
        self._first = self._second = np.zeros(0, dtype=np.int64)
        self._reach = 0.0
        self._out = tuple(np.zeros(0, dtype=np.int64) for _ in range(4))
        self._where = np.zeros(0, dtype=np.int64)

    def candidates(self, x: np.ndarray, act: np.ndarray, reach: float, lo: np.ndarray,
                   hi: np.ndarray, periodic: np.ndarray, build=None
                   ) -> tuple[np.ndarray, np.ndarray]:
        """The pairs of the particles ``act`` (int64) whose centres ``x`` are closer than
        ``reach`` (m), ``first`` the earlier in ``act`` (:func:`candidate_pairs_among`'s
        arguments; ``build``: the function that builds the list, that one by default)."""
        same = (self._act is not None and self._act.shape == act.shape
                and np.array_equal(self._act, act))
        if not (same and reach + 2.0 * largest_shift(x, act, self._x0, lo, hi, periodic)
                <= self._reach * (1.0 - KEPT_REACH_MARGIN)):
            kept = reach * self.reach_factor
            sides = (hi - lo)[periodic]
            if sides.size:  # (a periodic side must exceed twice the list's reach)
                kept = min(kept, KEPT_PERIOD_SHARE * float(sides.min()))
            kept = max(kept, reach)
            self._first, self._second = (build or candidate_pairs_among)(
                x, act, kept, lo, hi, periodic)
            self._act, self._x0, self._reach = act.copy(), x[act], kept
            self.builds += 1
            if self._out[0].shape[0] < self._first.shape[0]:
                self._out = tuple(np.zeros(2 * self._first.shape[0], dtype=np.int64)
                                  for _ in range(4))
        first, second, out_first, out_second = self._out
        m = pairs_within(x, self._first, self._second, reach, lo, hi, periodic, first, second)
        if self._where.shape[0] != x.shape[0]:
            self._where = np.zeros(x.shape[0], dtype=np.int64)
        if in_cell_list_order(x, act, reach, lo, hi, periodic, first, second, m, self._where,
                              out_first, out_second) < 0:
            raise RuntimeError("KeptPairs: a pair the cell list does not meet")  # pragma: no cover
        return out_first[:m], out_second[:m]


@njit("float64(float64[:, :], int64[:])", cache=True)
def largest_speed(v, idx):
    """Largest ``|v|`` (m/s) of the particles ``idx`` (``v``: ``(n, 2)``, m/s); 0 for none."""
    top = 0.0
    for k in range(idx.shape[0]):
        i = idx[k]
        s = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
        if s > top:
            top = s
    return top


@njit("float64[:](float64[:, :], float64[:, :], float64[:], int64[:], int64[:], float64, "
      "float64[:], float64[:], boolean[:])", cache=True)
def swept_pair_times(x, v, radius, first, second, dt, lo, hi, periodic):
    """First time (s) within ``[0, dt]`` at which each candidate pair's surfaces meet.

    Linear motion over the step: with ``r = x_b - x_a`` (minimum image) and ``w = v_b - v_a``,
    the smaller root of ``|r + w t|^2 = (R_a + R_b)^2`` in the form free of cancellation,
    ``c / (-b + sqrt(b^2 - a c))``. 0 for a pair already overlapping and approaching;
    ``inf`` for one separating (``r . w >= 0``), missing, or meeting after ``dt``.
    """
    m = first.shape[0]
    out = np.empty(m)
    length_x = hi[0] - lo[0]
    length_y = hi[1] - lo[1]
    for k in range(m):
        i = first[k]
        j = second[k]
        rx = _image(x[j, 0] - x[i, 0], length_x, periodic[0])
        ry = _image(x[j, 1] - x[i, 1], length_y, periodic[1])
        wx = v[j, 0] - v[i, 0]
        wy = v[j, 1] - v[i, 1]
        reach = radius[i] + radius[j]
        b = rx * wx + ry * wy
        c = rx * rx + ry * ry - reach * reach
        t = math.inf
        if b < 0.0:
            if c <= 0.0:
                t = 0.0
            else:
                a = wx * wx + wy * wy
                disc = b * b - a * c
                if disc >= 0.0:
                    t = c / (-b + math.sqrt(disc))
                    if t > dt:
                        t = math.inf
        out[k] = t
    return out


def pairs_in_reach(x: np.ndarray, reach: float, lo, hi, periodic=(False, False)):
    """:func:`candidate_pairs` from any array-likes: ``(first, second)`` int64 arrays."""
    return candidate_pairs(np.ascontiguousarray(x, dtype=np.float64), float(reach),
                           np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64),
                           np.asarray(periodic, dtype=np.bool_))
