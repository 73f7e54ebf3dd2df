"""The gas at a particle from a grid carrier's fields (``GridCarrier.kernel_fields``):
bilinear interpolation on a node grid, periodic or clamped per axis (:func:`sample_grid`).

The one bilinear sampler of a lattice: :func:`axis_weights` locates a coordinate among an
axis's nodes, :func:`_bilinear` blends the four corner values. The gas solver's coupling
(``gas.interpolate``) calls them too, with its own rule at a bounded edge (linear
extrapolation over the half cell beyond the outermost node, where a carrier holds the value).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from particle_erosion.engine.layout import (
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
)
from particle_erosion.engine.numerics import NO_REFCOUNT


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def axis_weights(coord, origin, step, offset, n_nodes, periodic, n_cells, extrapolate):
    """(lower node, upper node, upper weight) of a finite ``coord`` on the axis whose
    ``n_nodes`` nodes sit at ``origin + (k + offset) step``: periodic, the index wraps modulo
    ``n_cells``; else beyond the outermost nodes the value is held (the weight 0 on the
    nearest node) or, with ``extrapolate``, extended linearly from the outermost interval
    (weights outside [0, 1])."""
    f = (coord - origin) / step - offset
    fl = math.floor(f)
    w = f - fl
    i0 = int(fl)
    if periodic:
        return i0 % n_cells, (i0 + 1) % n_cells, w
    if extrapolate:
        i0 = min(max(i0, 0), n_nodes - 2)
        return i0, i0 + 1, f - i0
    if i0 < 0 or i0 >= n_nodes - 1:
        w = 0.0
    i0 = min(max(i0, 0), n_nodes - 1)
    return i0, min(i0 + 1, n_nodes - 1), w


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _axis(coord, origin, step, offset, n_nodes, periodic, n_cells):
    """:func:`axis_weights` of a carrier, which holds the value beyond the outermost nodes."""
    return axis_weights(coord, origin, step, offset, n_nodes, periodic, n_cells, np.bool_(False))


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _bilinear(arr, i0, i1, wx, j0, j1, wy):
    """The blend of ``arr``'s four corner values with the upper weights ``wx``, ``wy``."""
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
