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
    for a in range(n):
        c = cx[a] + nx * cy[a]
        order[start[c]] = a
        start[c] += 1
    for c in range(nx * ny, 0, -1):    # back to each cell's first entry
        start[c] = start[c - 1]
    start[0] = 0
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
            if half:
                dx, dy = HALF_STENCIL_X[o], HALF_STENCIL_Y[o]
            else:
                dx, dy = o % 3 - 1, o // 3 - 1
                # a periodic axis of one or two cells: each distinct cell once
                if px and nx < 3 and dx != 0 and (nx == 1 or dx == 1):
                    continue
                if py and ny < 3 and dy != 0 and (ny == 1 or dy == 1):
                    continue
            ex, ey = ax + dx, ay + dy
            if ex < 0 or ex >= nx:
                if not px:
                    continue
                ex = ex + nx if ex < 0 else ex - nx
            if ey < 0 or ey >= ny:
                if not py:
                    continue
                ey = ey + ny if ey < 0 else ey - ny
            e = ex + nx * ey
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
