"""Broad phase: a grid of distances to the nearest wall, and inside-solid tests.

The distance from a point to the walls is 1-Lipschitz, so a lower bound of the distance at the
nearest grid node minus that node's distance to the point is a lower bound on a particle's
distance to every wall. A particle whose bound exceeds its radius plus its travel over a step
cannot touch anything during that step, and the narrow phase
(:mod:`particle_erosion.geometry.query`) is skipped for it.

The node values are lower bounds: the walls are sampled every ``h`` (the grid spacing) and a
k-d tree (:class:`scipy.spatial.cKDTree`) gives the distance ``d_s`` to the nearest sample, so
the true distance is at least ``d_s - h/2``; nodes farther than ``cap`` from every sample get
``cap``. That keeps the set-up to seconds on grids of millions of nodes (small particles need
fine grids), where the exact pass over every segment (:func:`nearest_distance`) took minutes.
Near the walls, where the bound decides which particles get the narrow phase, the nodes get
the exact distance instead: the segment nearest a node owns a sample within ``d_s + h/2`` of
it, so the segments of those samples hold it (:data:`EXACT_BAND_SPACINGS`).
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.path import Path as MplPath
from scipy.spatial import cKDTree

from particle_erosion.geometry.walls import WallSet


def _segment_distance(wx, wy, dx, dy, length):
    """Distance from points at ``(wx, wy)`` from a segment's start to the segment along
    ``(dx, dy)`` of that ``length`` (arrays that broadcast)."""
    t = np.clip((wx * dx + wy * dy) / (length * length), 0.0, 1.0)
    return np.hypot(wx - t * dx, wy - t * dy)


def nearest_distance(points: np.ndarray, walls: WallSet) -> np.ndarray:
    """Distance (m) from each point to the nearest segment (one pass per segment, so memory
    stays O(points))."""
    best = np.full(points.shape[0], np.inf)
    px, py = points[:, 0], points[:, 1]
    for a, d, length in zip(walls.a, walls.b - walls.a, walls.length, strict=True):
        np.minimum(best, _segment_distance(px - a[0], py - a[1], d[0], d[1], length), out=best)
    return best


MAX_NODES = 8_000_000
"""Largest number of grid nodes (about 64 MB of float64): the spacing is widened beyond the
requested one if the box would need more."""

CAP_SPACINGS = 64
"""Distances are resolved up to this many grid spacings; beyond, the bound is that distance."""


EXACT_BAND_SPACINGS = 8
"""Nodes nearer the walls than this many spacings (by their nearest sample) get the exact
distance (:func:`distance_lower_bound`)."""

EXACT_SAMPLES = (32, 256)
"""Nearest wall samples whose segments are searched for a node's exact distance, in turn; a
node whose last sample found is nearer than ``d_s + h/2`` (the search may have missed its
nearest segment: many short segments near it) tries the next count, and after the last keeps
the bound ``d_s - h/2``."""

EXACT_CHUNK = 1 << 20
"""Node-sample pairs handled at once by the exact pass (a few tens of MB)."""

EXACT_SLACK = 1e-12
"""Relative amount taken off an exact node distance, so that its rounding never makes it
exceed the true one."""


def _exact_distance(points, d_s, tree, owner, walls, h, k):
    """Exact distance from each point to the walls, from the segments of its ``k`` nearest
    samples, and whether those hold its nearest segment (every sample within ``d_s + h/2``
    was found)."""
    k = min(k, tree.n)
    dk, ik = tree.query(points, k=k)
    dk, ik = dk.reshape(points.shape[0], k), ik.reshape(points.shape[0], k)
    complete = (dk[:, -1] > d_s + 0.5 * h) | (k == tree.n)
    seg = owner[ik]
    a = walls.a[seg]
    ab = walls.b[seg] - a
    dist = _segment_distance(points[:, 0, None] - a[..., 0], points[:, 1, None] - a[..., 1],
                             ab[..., 0], ab[..., 1], walls.length[seg])
    return np.min(dist, axis=1), complete


def distance_lower_bound(points: np.ndarray, walls: WallSet, h: float, cap: float
                         ) -> np.ndarray:
    """A lower bound (m) on the distance from each point to the walls: exact (to
    :data:`EXACT_SLACK`) within :data:`EXACT_BAND_SPACINGS` spacings of them, within ``h/2``
    of it farther up to ``cap``, and ``cap`` beyond (see the module docstring)."""
    pieces = []
    owners = []
    for k, (a, b, length) in enumerate(zip(walls.a, walls.b, walls.length, strict=True)):
        n = max(2, math.ceil(length / h) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        pieces.append(a + t * (b - a))
        owners.append(np.full(n, k))
    samples = np.concatenate(pieces)  # gaps of at most h along every segment
    owner = np.concatenate(owners)
    tree = cKDTree(samples)
    d, _ = tree.query(points, distance_upper_bound=cap + h)
    out = np.where(np.isfinite(d), np.maximum(d - 0.5 * h, 0.0), cap)
    todo = np.flatnonzero(d < EXACT_BAND_SPACINGS * h)
    for k in EXACT_SAMPLES:
        left = []
        for lo in range(0, todo.size, EXACT_CHUNK // k):  # bounded memory: (chunk, k, 2)
            part = todo[lo:lo + EXACT_CHUNK // k]
            exact, complete = _exact_distance(points[part], d[part], tree, owner, walls, h, k)
            done = part[complete]
            out[done] = np.maximum(np.minimum(exact[complete] * (1.0 - EXACT_SLACK), cap),
                                   out[done])
            left.append(part[~complete])
        todo = np.concatenate(left) if left else todo
    return out


class DistanceGrid:
    """Unsigned distance (m) to the nearest segment of ``walls`` on a uniform grid.

    Parameters
    ----------
    walls : WallSet
    lower, upper : (float, float)
        Corners of the covered box (m); points outside are clamped to it (their bound is then
        still valid because it subtracts the distance to the clamped node).
    spacing : float
        Grid spacing (m), widened if the box would need more than :data:`MAX_NODES` nodes.

    Attributes
    ----------
    distance : ndarray
        At each node a lower bound of the distance to the walls (m): exact near them
        (:data:`EXACT_BAND_SPACINGS`), within half a spacing of it farther up to
        :data:`CAP_SPACINGS` spacings.
    """

    def __init__(self, walls: WallSet, lower, upper, spacing: float) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        area = float(np.prod(self.upper - self.lower))
        spacing = max(float(spacing), math.sqrt(area / MAX_NODES))
        self.spacing = spacing
        shape = np.maximum(np.ceil((self.upper - self.lower) / spacing).astype(int) + 1, 2)
        self.shape = (int(shape[0]), int(shape[1]))
        gx = self.lower[0] + spacing * np.arange(self.shape[0])
        gy = self.lower[1] + spacing * np.arange(self.shape[1])
        nodes = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 2)
        self.distance = distance_lower_bound(nodes, walls, spacing,
                                             CAP_SPACINGS * spacing).reshape(self.shape)
        self.nodes_x, self.nodes_y = gx, gy
        self._polygons = [MplPath(w.points) for w in walls.walls if w.closed]

    def lower_bound(self, x: np.ndarray) -> np.ndarray:
        """A lower bound (m) on the distance from each point of ``x`` (n, 2) to every wall."""
        f = (x - self.lower) / self.spacing
        i = np.clip(np.rint(f[:, 0]).astype(np.int64), 0, self.shape[0] - 1)
        j = np.clip(np.rint(f[:, 1]).astype(np.int64), 0, self.shape[1] - 1)
        node = np.column_stack([self.nodes_x[i], self.nodes_y[j]])
        off = np.hypot(*(x - node).T)
        return self.distance[i, j] - off

    def inside_solid(self, x: np.ndarray) -> np.ndarray:
        """True where a point lies inside a closed wall."""
        inside = np.zeros(x.shape[0], dtype=bool)
        for poly in self._polygons:
            inside |= poly.contains_points(x)
        return inside
