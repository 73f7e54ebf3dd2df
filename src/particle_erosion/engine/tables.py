"""The run's walls, cells and restitution model as the kernels' flat arrays (Python, run once
when a run is built): :func:`wall_tables` (one row per segment and vertex), :class:`CellGrid`
(the segments near each cell, CSR) and :func:`restitution_table`.
"""

from __future__ import annotations

import numpy as np

from particle_erosion.engine.layout import REST_ANGLE, REST_E_N, REST_E_T, REST_ROWS
from particle_erosion.geometry.walls import WallSet

EVENT_BLOCK = 8192
"""Events per block of the compiled path's event buffer ``ev[block, field, event]`` (each
block holds a row per field, 1.3 MiB; the kernels take the size from ``ev.shape[2]``): the
buffer is written in order from its start, and each block's rows are contiguous columns for
the event table."""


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
