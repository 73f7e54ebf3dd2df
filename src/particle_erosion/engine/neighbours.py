"""Neighbour search for particle-particle contacts: a sorted cell list and a swept pair test.

The pair phase of a step (:mod:`particle_erosion.engine.pairs`, ``docs/pair_contacts.md``)
calls it; nothing in :mod:`particle_erosion.engine.kernels` imports it, so its kernels are
compiled and cached on their own, and only in runs with collisions on.

* :func:`candidate_pairs`: every pair of particles whose centres lie closer than ``reach``,
  in O(N): the particles are sorted by the cell of a uniform grid of cells at least ``reach``
  wide (a counting sort), and each particle is compared with those of its own and the 8
  neighbouring cells only. Either axis may be periodic (minimum image; the period must exceed
  twice ``reach`` for the nearest image to be the only one in reach).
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


def swept_reach(max_radius: float, max_speed: float, dt: float) -> float:
    """Centre distance (m) within which a pair may touch during a step of ``dt`` (s):
    ``2 R_max + 2 v_max dt``, the contact distance of the two largest particles plus the
    relative displacement of two particles at ``v_max`` (m/s) head-on."""
    return 2.0 * max_radius + 2.0 * max_speed * dt


@njit("int64(float64, float64, float64)", cache=True)
def _cells_along(lo, hi, reach):
    """Cells along one axis of ``[lo, hi]``: as many as fit at least ``reach`` wide."""
    n = int(math.floor((hi - lo) / reach))
    return min(max(n, 1), MAX_CELLS_PER_AXIS)


@njit("int64(float64, float64, float64, int64, boolean)", cache=True)
def _cell_of(x, lo, width, n, periodic):
    c = int(math.floor((x - lo) / width))
    if periodic:
        c %= n
    elif c < 0:
        c = 0
    elif c >= n:
        c = n - 1
    return c


@njit("float64(float64, float64, boolean)", cache=True)
def _image(d, length, periodic):
    """Minimum-image separation along one axis."""
    if periodic:
        d -= length * math.floor(d / length + 0.5)
    return d


@njit("Tuple((int64[:], int64[:], int64, int64))(float64[:, :], float64, float64[:], "
      "float64[:], boolean[:])", cache=True)
def cell_list(x, reach, lo, hi, periodic):
    """Sorted cell list of the positions ``x`` (``(n, 2)``, m) in the box ``[lo, hi]``.

    Returns
    -------
    start : int64 array
        ``start[c]:start[c+1]`` indexes ``order`` for the particles of cell ``c``
        (``c = cx + nx cy``), ``nx ny + 1`` entries.
    order : int64 array
        Particle indices sorted by cell (stable: increasing within a cell).
    nx, ny : int
        Cells along each axis, each at least ``reach`` wide (particles outside a
        non-periodic box count in its edge cells).
    """
    n = x.shape[0]
    nx = _cells_along(lo[0], hi[0], reach)
    ny = _cells_along(lo[1], hi[1], reach)
    wx = (hi[0] - lo[0]) / nx
    wy = (hi[1] - lo[1]) / ny
    cell = np.empty(n, np.int64)
    start = np.zeros(nx * ny + 1, np.int64)
    for i in range(n):
        c = (_cell_of(x[i, 0], lo[0], wx, nx, periodic[0])
             + nx * _cell_of(x[i, 1], lo[1], wy, ny, periodic[1]))
        cell[i] = c
        start[c + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return start, order, nx, ny


@njit("Tuple((int64[:], int64[:]))(float64[:, :], float64, float64[:], float64[:], "
      "boolean[:])", cache=True)
def candidate_pairs(x, reach, lo, hi, periodic):
    """All pairs ``(i, j)``, ``i < j``, whose centres are closer than ``reach`` (m).

    Parameters
    ----------
    x : float64 array, (n, 2)
        Centres (m).
    reach : float
        Centre distance (m), > 0.
    lo, hi : float64 arrays, (2,)
        The box (m); on a periodic axis, its period.
    periodic : bool array, (2,)
        Which axes are periodic.

    Returns
    -------
    first, second : int64 arrays
        The pairs, ``first < second``, in the order of the first particle's cell.
    """
    start, order, nx, ny = cell_list(x, reach, lo, hi, periodic)
    length_x = hi[0] - lo[0]
    length_y = hi[1] - lo[1]
    reach2 = reach * reach
    # the neighbour offsets along an axis, each distinct cell once (a periodic axis of one
    # or two cells wraps onto itself)
    ox = np.array([-1, 0, 1]) if (nx >= 3 or not periodic[0]) else np.arange(nx)
    oy = np.array([-1, 0, 1]) if (ny >= 3 or not periodic[1]) else np.arange(ny)
    count = 0
    for sweep in range(2):          # count, then fill
        if sweep == 1:
            first = np.empty(count, np.int64)
            second = np.empty(count, np.int64)
            count = 0
        for cy in range(ny):
            for cx in range(nx):
                for k in range(start[cx + nx * cy], start[cx + nx * cy + 1]):
                    i = order[k]
                    for dy in oy:
                        ey = cy + dy
                        if periodic[1]:
                            ey %= ny
                        elif ey < 0 or ey >= ny:
                            continue
                        for dx in ox:
                            ex = cx + dx
                            if periodic[0]:
                                ex %= nx
                            elif ex < 0 or ex >= nx:
                                continue
                            e = ex + nx * ey
                            for q in range(start[e], start[e + 1]):
                                j = order[q]
                                if j <= i:
                                    continue
                                ddx = _image(x[j, 0] - x[i, 0], length_x, periodic[0])
                                ddy = _image(x[j, 1] - x[i, 1], length_y, periodic[1])
                                if ddx * ddx + ddy * ddy < reach2:
                                    if sweep == 1:
                                        first[count] = i
                                        second[count] = j
                                    count += 1
    return first, second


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
