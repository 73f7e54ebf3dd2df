"""Gas fields at particle positions: bilinear interpolation on the staggered grid.

Each field lives on its own lattice of the :class:`~particle_erosion.gas.grid.StaggeredGrid`:
``u`` at ``(xf[i], yc[j])``, ``v`` at ``(xc[i], yf[j])``, scalars at ``(xc[i], yc[j])``. A point
is located in its lattice cell and the four corner values are blended bilinearly, which is
exact for fields linear in ``x`` and ``y`` and second order for smooth fields.

Along a periodic direction the lattice wraps (a face array's last entry duplicates its first
and is skipped). Along a bounded direction the half cell between the outermost lattice line and
the boundary (for example between the wall and the first row of ``u`` values) is reached by
linear extrapolation from the outermost lattice cell, which keeps linear fields exact there
too; the solver's boundary values are not needed. Points outside the grid rectangle are first
moved onto its edge along bounded directions.

The arithmetic is the engine's one bilinear sampler (``engine.gas_sample``: ``axis_weights``
with linear extrapolation at a bounded edge, and ``_bilinear``), point by point in a compiled
loop; a :class:`~particle_erosion.gas.field.GridCarrier` calls the same functions, holding the
value at a bounded edge instead.
"""

from __future__ import annotations

import numpy as np

from particle_erosion.errors import InputError
from particle_erosion.gas.grid import StaggeredGrid

Periodic = tuple[bool, bool]

FACE_OFFSET = 0.0
"""Offset of face-located values from the grid's origin, in cells."""

CENTRE_OFFSET = 0.5
"""Offset of cell-centred values from the grid's origin, in cells."""

_SAMPLER: list = []
"""The compiled loop of :func:`_sample` (made on its first call)."""


def _points(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1 and pts.size == 2:
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError("points", pts.shape, "an (n, 2) array of positions (m)")
    return pts


def _sampler():
    """``out[k]`` = the bilinear value of a lattice at ``x[k]`` by the engine's
    ``axis_weights`` (extrapolating at a bounded edge, after moving the point onto the
    rectangle) and ``_bilinear``; NaN at a non-finite point. Compiled on first use."""
    if not _SAMPLER:
        from numba import njit

        from particle_erosion.engine.gas_sample import _bilinear, axis_weights

        def sample(values, x, gp, offset, out):
            # gp: x0, y0, dx, dy, x1, y1, cells x, cells y, periodic x, periodic y
            nxl, nyl = values.shape[0], values.shape[1]
            perx, pery = gp[8] != 0.0, gp[9] != 0.0
            for k in range(x.shape[0]):
                px, py = x[k, 0], x[k, 1]
                if not (np.isfinite(px) and np.isfinite(py)):
                    out[k] = np.nan
                    continue
                if not perx:
                    px = min(max(px, gp[0]), gp[4])
                if not pery:
                    py = min(max(py, gp[1]), gp[5])
                i0, i1, wx = axis_weights(px, gp[0], gp[2], offset[0], nxl, perx, int(gp[6]),
                                          np.bool_(True))
                j0, j1, wy = axis_weights(py, gp[1], gp[3], offset[1], nyl, pery, int(gp[7]),
                                          np.bool_(True))
                out[k] = _bilinear(values, i0, i1, wx, j0, j1, wy)

        _SAMPLER.append(njit(error_model="numpy")(sample))
    return _SAMPLER[0]


def _sample(values: np.ndarray, offset: tuple[float, float], grid: StaggeredGrid,
            points: np.ndarray, periodic: Periodic) -> np.ndarray:
    """Interpolate the lattice ``values[i, j]`` at ``(x0, y0) + ((i, j) + offset) (dx, dy)``
    (the whole array: along a periodic axis its index wraps modulo the cells, so a face
    array's duplicate last entry is not read) to ``points``; shape ``(n,)``."""
    pts = np.ascontiguousarray(_points(points))
    gp = np.array([grid.x0, grid.y0, grid.dx, grid.dy, grid.x0 + grid.lx, grid.y0 + grid.ly,
                   grid.nx, grid.ny, float(periodic[0]), float(periodic[1])])
    out = np.empty(pts.shape[0])
    _sampler()(np.ascontiguousarray(values, dtype=float), pts, gp,
               np.array(offset, dtype=float), out)
    return out


def _check(name: str, arr: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    if a.shape[:2] != shape:
        raise InputError(name, a.shape, f"an array of shape {shape} on this grid")
    return a


def interpolate_u(grid: StaggeredGrid, u: np.ndarray, points: np.ndarray,
                  periodic: Periodic = (False, False)) -> np.ndarray:
    """x-velocity (on x-faces, shape ``(nx + 1, ny)``) at ``points`` (n, 2); shape ``(n,)``."""
    u = _check("u", u, grid.u_shape)
    return _sample(u, (FACE_OFFSET, CENTRE_OFFSET), grid, points, periodic)


def interpolate_v(grid: StaggeredGrid, v: np.ndarray, points: np.ndarray,
                  periodic: Periodic = (False, False)) -> np.ndarray:
    """y-velocity (on y-faces, shape ``(nx, ny + 1)``) at ``points`` (n, 2); shape ``(n,)``."""
    v = _check("v", v, grid.v_shape)
    return _sample(v, (CENTRE_OFFSET, FACE_OFFSET), grid, points, periodic)


def interpolate_centres(grid: StaggeredGrid, c: np.ndarray, points: np.ndarray,
                        periodic: Periodic = (False, False)) -> np.ndarray:
    """A cell-centred field (shape ``(nx, ny)``) at ``points`` (n, 2); shape ``(n,)``."""
    c = _check("field", c, grid.shape)
    return _sample(c, (CENTRE_OFFSET, CENTRE_OFFSET), grid, points, periodic)


def interpolate_velocity(grid: StaggeredGrid, u: np.ndarray, v: np.ndarray, points: np.ndarray,
                         periodic: Periodic = (False, False)) -> np.ndarray:
    """Gas velocity ``(u, v)`` at ``points`` (n, 2); shape ``(n, 2)``."""
    return np.column_stack([interpolate_u(grid, u, points, periodic),
                            interpolate_v(grid, v, points, periodic)])
