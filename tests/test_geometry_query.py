"""Particle-wall queries against hand cases and scalar / densely sampled brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from particle_erosion.errors import InputError
from particle_erosion.geometry import (
    FACE,
    VERTEX,
    Wall,
    WallSet,
    closest_points,
    contact_features,
    naca4_polygon,
    swept_contact_time,
)
from particle_erosion.geometry import query as query_module

UNIT_SQUARE_CCW = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
"""Unit square, counter-clockwise (m)."""

L_SHAPE = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
"""An L-shaped solid whose inner (concave) corner is at (1, 1) (m)."""

PLATE = WallSet([Wall("plate", [[0.0, 0.0], [1.0, 0.0]], False)])
"""A unit plate along +x."""

SQUARE = WallSet([Wall("box", UNIT_SQUARE_CCW, True)])


# ---------------------------------------------------------------- closest points


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=1, max_size=6),
       st.integers(0, 2**32 - 1))
def test_closest_points_vs_dense_sampling(xs, seed):
    rng = np.random.default_rng(seed)
    x = np.array(xs)
    ws = _random_walls(rng)
    res = closest_points(x, ws)
    s = np.linspace(0.0, 1.0, 4001)
    pts = ws.a[None, :, :] + s[:, None, None] * (ws.b - ws.a)[None, :, :]  # (s, seg, 2)
    d = np.linalg.norm(x[:, None, None, :] - pts[None], axis=-1)  # (n, s, seg)
    brute = d.min(axis=1)
    spacing = ws.length / 4000
    assert np.all(res.distance <= brute + 1e-12)
    assert np.all(res.distance >= brute - spacing[None, :])
    assert np.all((res.t >= 0) & (res.t <= 1))
    np.testing.assert_allclose(res.point, ws.a + res.t[..., None] * (ws.b - ws.a), atol=1e-12)
    np.testing.assert_allclose(res.distance, np.linalg.norm(x[:, None] - res.point, axis=-1),
                               atol=1e-12)


def test_closest_points_candidate_lists():
    x = np.array([[0.5, 2.0], [3.0, 0.5]])
    full = closest_points(x, SQUARE)
    assert full.distance.shape == (2, 4)
    sub = closest_points(x, SQUARE, [2, 1])
    np.testing.assert_array_equal(sub.distance, full.distance[:, [2, 1]])
    per = closest_points(x, SQUARE, np.array([[2, -1], [1, 3]]))
    np.testing.assert_allclose(per.distance, [[1.0, np.inf], [2.0, 3.0]])
    assert np.isnan(per.t[0, 1]) and np.all(np.isnan(per.point[0, 1]))
    np.testing.assert_allclose(per.point[1, 0], [1.0, 0.5])
    with pytest.raises(InputError):
        closest_points(x, SQUARE, [4])
    with pytest.raises(InputError):
        closest_points(x, SQUARE, np.array([[0, 1]]))
    with pytest.raises(InputError):
        closest_points(np.zeros((2, 3)), SQUARE)


# ---------------------------------------------------------------- contact features


def test_face_contact_on_horizontal_segment():
    f = contact_features([[0.3, 0.05], [0.3, -0.02], [0.3, 0.5]], 0.1, PLATE)
    np.testing.assert_array_equal(f.particle, [0, 1])
    np.testing.assert_array_equal(f.kind, [FACE, FACE])
    np.testing.assert_array_equal(f.segment, [0, 0])
    np.testing.assert_allclose(f.distance, [0.05, 0.02])
    np.testing.assert_allclose(f.normal, [[0, 1], [0, -1]])
    np.testing.assert_allclose(np.column_stack([f.point_x, f.point_y]), [[0.3, 0], [0.3, 0]])
    assert list(f.kind_name) == ["face", "face"]


def test_centre_on_face_uses_outward_normal():
    f = contact_features([[0.5, 1.0]], 0.1, SQUARE)
    assert f.kind.tolist() == [FACE]
    np.testing.assert_allclose(f.normal, [[0, 1]])
    assert f.distance[0] == 0.0


def test_convex_corner_single_vertex_contact():
    f = contact_features([[1.03, 1.03]], 0.1, SQUARE)
    assert f.kind.tolist() == [VERTEX]
    np.testing.assert_allclose(f.normal, [[math.sqrt(0.5), math.sqrt(0.5)]])
    assert f.distance[0] == pytest.approx(0.03 * math.sqrt(2))
    assert f.segment[0] in (1, 2)  # the two faces meeting at (1, 1) tie
    # Off the diagonal the erosion goes to the face whose normal is closer.
    g = contact_features([[1.05, 1.02], [1.02, 1.05]], 0.1, SQUARE)
    assert g.kind.tolist() == [VERTEX, VERTEX]
    assert g.segment.tolist() == [1, 2]


def test_concave_corner_two_face_contacts():
    ws = WallSet([Wall("L", L_SHAPE, True)])
    f = contact_features([[1.05, 1.04]], 0.1, ws)
    assert f.kind.tolist() == [FACE, FACE]
    assert f.segment.tolist() == [2, 3]
    np.testing.assert_allclose(f.distance, [0.04, 0.05])
    np.testing.assert_allclose(f.normal, [[0, 1], [1, 0]])


def test_straight_joint_and_open_end():
    ws = WallSet([Wall("plate", [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], False)])
    f = contact_features([[1.0, 0.05], [1.0, 0.0], [2.05, 0.0], [-0.03, -0.04]], 0.1, ws)
    assert f.particle.tolist() == [0, 1, 2, 3]
    assert f.kind.tolist() == [VERTEX] * 4
    np.testing.assert_allclose(f.distance, [0.05, 0.0, 0.05, 0.05])
    np.testing.assert_allclose(f.normal, [[0, 1], [0, 1], [1, 0], [-0.6, -0.8]], atol=1e-15)
    assert f.segment.tolist()[2:] == [1, 0]


def test_thin_section_far_side_gives_no_contact():
    """A closed plate 0.01 thick under a particle of radius 0.1: one contact, from the top
    face; the two-sided definition also counts the bottom face seen through the solid."""
    ws = WallSet([Wall("thin", [[0, 0], [1, 0], [1, 0.01], [0, 0.01]], True)])
    one = contact_features([[0.5, 0.06]], 0.1, ws)
    assert one.kind.tolist() == [FACE] and one.segment.tolist() == [2]
    np.testing.assert_allclose(one.normal, [[0, 1]])
    both = contact_features([[0.5, 0.06]], 0.1, ws, one_sided=False)
    assert both.segment.tolist() == [0, 2]
    np.testing.assert_allclose(both.normal, [[0, 1], [0, 1]])
    # A NACA 6405 of the cascade's 1 mm chord is thinner than a 40 um particle over its last
    # part: particles resting on a face midpoint see that face only, never the far side.
    r = 20e-6
    blade = WallSet([Wall("rotor", naca4_polygon("6405", 101, 1e-3), True)])
    surface = blade.side != "trailing_edge"
    x = blade.midpoint[surface] + 0.5 * r * blade.normal[surface]
    f = contact_features(x, r, blade)
    np.testing.assert_array_equal(f.particle, np.arange(x.shape[0]))
    np.testing.assert_array_equal(f.segment, np.flatnonzero(surface))
    np.testing.assert_allclose(f.distance, 0.5 * r, rtol=1e-6)
    two_sided = contact_features(x, r, blade, one_sided=False)
    assert np.bincount(two_sided.particle).max() == 2


def test_centre_inside_solid_is_pushed_out():
    f = contact_features([[0.5, 0.9], [0.2, 0.5]], 0.05, SQUARE)
    assert f.particle.tolist() == [0, 1]
    assert f.segment.tolist() == [2, 3]
    np.testing.assert_allclose(f.distance, [-0.1, -0.2])
    np.testing.assert_allclose(f.normal, [[0, 1], [-1, 0]])
    np.testing.assert_allclose(np.column_stack([f.point_x, f.point_y]), [[0.5, 1], [0, 0.5]])


def test_no_contacts_gives_empty_arrays():
    f = contact_features(np.array([[5.0, 5.0]]), 0.1, SQUARE)
    assert f.particle.size == 0 and f.particle.dtype == np.int64
    assert f.normal.shape == (0, 2)


def _inside_scalar(xi: np.ndarray, poly: np.ndarray) -> bool:
    """Winding number of a closed polygon around a point (angle sum), independent of the
    package's crossing-number test."""
    d = poly - xi
    ang = np.arctan2(d[:, 1], d[:, 0])
    turn = np.diff(np.concatenate([ang, ang[:1]]))
    turn = (turn + np.pi) % (2 * np.pi) - np.pi
    return abs(turn.sum()) > np.pi


def _features_scalar(x: np.ndarray, r: np.ndarray, ws: WallSet, one_sided: bool) -> list[tuple]:
    """Scalar loops over segments and vertices with the clipped parameter t of each segment."""
    out = []
    for i, xi in enumerate(x):
        for w, wall in enumerate(ws.walls):
            off = int(ws.offsets[w])
            segs = range(off, int(ws.offsets[w + 1]))
            solid = one_sided and wall.closed
            if solid and _inside_scalar(xi, wall.points):
                best = None
                for k in segs:
                    a, d = ws.a[k], ws.b[k] - ws.a[k]
                    t = min(1.0, max(0.0, float((xi - a) @ d / (d @ d))))
                    p = a + t * d
                    dist = float(np.linalg.norm(xi - p))
                    if best is None or dist < best[3] - 1e-12:
                        best = (i, k, FACE if 0 < t < 1 else VERTEX, dist, *((p - xi) / dist))
                        if 0 < t < 1:
                            continue
                        # A vertex: attribute to the neighbour whose normal is closest.
                        nrm = (p - xi) / dist
                        pair = (k, int(ws.next[k])) if t == 1 else (int(ws.prev[k]), k)
                        seg = pair[1] if nrm @ ws.normal[pair[1]] >= nrm @ ws.normal[pair[0]] \
                            else pair[0]
                        best = (i, seg, VERTEX, dist, *nrm)
                out.append((*best[:3], -best[3], *best[4:]))
                continue
            for k in segs:
                a, b = ws.a[k], ws.b[k]
                d = b - a
                t = float((xi - a) @ d / (d @ d))
                if 0.0 < t < 1.0:
                    p = a + t * d
                    dist = float(np.linalg.norm(xi - p))
                    if dist < r[i] and (not solid or (xi - a) @ ws.normal[k] >= 0):
                        out.append((i, k, FACE, dist, *((xi - p) / dist)))
            n_pts = wall.points.shape[0]
            for m in range(n_pts):
                v = wall.points[m]
                adjacent = []
                if wall.closed:
                    adjacent = [(off + (m - 1) % n_pts, 1.0), (off + m, 0.0)]
                else:
                    if m > 0:
                        adjacent.append((off + m - 1, 1.0))
                    if m < n_pts - 1:
                        adjacent.append((off + m, 0.0))
                ok = True
                for k, end in adjacent:
                    a, b = ws.a[k], ws.b[k]
                    d = b - a
                    t = float((xi - a) @ d / (d @ d))
                    ok &= (t >= 1.0) if end == 1.0 else (t <= 0.0)
                if solid:  # a convex corner (or the outer side of a straight joint)
                    ok &= (xi - v) @ sum(ws.normal[k] for k, _ in adjacent) >= 0
                dist = float(np.linalg.norm(xi - v))
                if ok and dist < r[i]:
                    nrm = (xi - v) / dist
                    seg = max(adjacent, key=lambda ke: (nrm @ ws.normal[ke[0]], ke[1] == 0.0))[0]
                    out.append((i, seg, VERTEX, dist, *nrm))
    return sorted(out, key=lambda e: (e[0], e[2], e[1]))


def _star_polygon(rng: np.random.Generator, centre, n: int, convex: bool = False) -> np.ndarray:
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * np.pi]]))
    if gaps.min() < 0.2 or gaps.max() > np.pi - 0.2:
        ang = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(0, 1)
    rad = np.ones(n) if convex else rng.uniform(0.3, 1.0, n)
    return np.asarray(centre) + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])


def _random_walls(rng: np.random.Generator) -> WallSet:
    """A star-shaped polygon (convex and concave corners) and an x-monotone polyline."""
    poly = _star_polygon(rng, (0.0, 0.0), int(rng.integers(3, 9)))
    xs = np.sort(rng.uniform(-1.5, 1.5, int(rng.integers(2, 6))))
    xs = xs + np.arange(xs.size) * 0.05
    line = np.column_stack([xs, -1.4 + 0.3 * rng.uniform(-1, 1, xs.size)])
    return WallSet([Wall("star", poly, True), Wall("line", line, False)])


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_contact_features_vs_scalar_loops(seed, one_sided):
    rng = np.random.default_rng(seed)
    ws = _random_walls(rng)
    x = rng.uniform(-1.6, 1.6, (40, 2))
    r = rng.uniform(0.05, 0.5, 40)
    got = contact_features(x, r, ws, one_sided=one_sided)
    ref = _features_scalar(x, r, ws, one_sided)
    assert len(got.particle) == len(ref)
    if ref:
        ref_arr = np.array(ref)
        np.testing.assert_array_equal(got.particle, ref_arr[:, 0])
        np.testing.assert_array_equal(got.segment, ref_arr[:, 1])
        np.testing.assert_array_equal(got.kind, ref_arr[:, 2])
        np.testing.assert_allclose(got.distance, ref_arr[:, 3], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(got.normal, ref_arr[:, 4:6], atol=1e-9)
    # Every particle within reach has its global nearest point among its features.
    dmin = closest_points(x, ws).distance.min(axis=1)
    for i in np.flatnonzero(dmin < r):
        assert np.min(np.abs(got.distance[got.particle == i])) == pytest.approx(dmin[i],
                                                                                 abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_convex_polygon_one_contact_per_outside_particle(seed):
    rng = np.random.default_rng(seed)
    ws = WallSet([Wall("convex", _star_polygon(rng, (0.0, 0.0), int(rng.integers(3, 12)), True),
                       True)])
    x = rng.uniform(-1.5, 1.5, (200, 2))
    inside = np.all(np.einsum("nsk,sk->ns", x[:, None, :] - ws.a[None], ws.normal) < 0, axis=1)
    x = x[~inside]
    f = contact_features(x, 0.4, ws)
    dmin = closest_points(x, ws).distance.min(axis=1)
    np.testing.assert_array_equal(np.bincount(f.particle, minlength=x.shape[0]), dmin < 0.4)
    np.testing.assert_allclose(f.distance, dmin[f.particle], atol=1e-12)
    # Normal = direction from the nearest point to the centre, and outward-facing.
    p = np.column_stack([f.point_x, f.point_y])
    np.testing.assert_allclose(p + f.distance[:, None] * f.normal, x[f.particle], atol=1e-12)


def test_contact_features_blocks(monkeypatch):
    """Results do not depend on the block size; per-particle radii are honoured."""
    p = naca4_polygon("6405", 41)
    ws = WallSet([Wall("blade", p, True)])
    rng = np.random.default_rng(3)
    x = rng.uniform([-0.1, -0.1], [1.1, 0.2], (300, 2))
    r = rng.uniform(0.005, 0.05, 300)
    ref = contact_features(x, r, ws)
    monkeypatch.setattr(query_module, "BLOCK_ELEMENTS", 500)
    got = contact_features(x, r, ws)
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_array_equal(a, b)
    assert ref.particle.size > 20


# ---------------------------------------------------------------- swept contact


def test_swept_face_hit():
    res = swept_contact_time([[0.5, 1.0], [0.5, -1.0]], [[0.0, -10.0], [3.0, 10.0]], 0.1,
                             PLATE, 1.0)
    np.testing.assert_allclose(res.t, [0.09, 0.09])
    assert res.kind.tolist() == [FACE, FACE]
    assert res.segment.tolist() == [0, 0]
    np.testing.assert_allclose(res.normal, [[0, 1], [0, -1]])


def test_swept_hit_exactly_on_endpoint():
    res = swept_contact_time([[1.0, 1.0], [1.5, 0.0], [1.05, 1.0]],
                             [[0.0, -10.0], [-10.0, 0.0], [0.0, -10.0]], 0.1, PLATE, 1.0)
    y_touch = math.sqrt(0.1**2 - 0.05**2)
    np.testing.assert_allclose(res.t, [0.09, 0.04, (1.0 - y_touch) / 10.0], rtol=1e-12)
    np.testing.assert_allclose(res.normal, [[0, 1], [1, 0], [0.5, y_touch / 0.1]], atol=1e-12)
    assert res.kind.tolist()[1:] == [VERTEX, VERTEX]
    assert res.segment.tolist() == [0, 0, 0]


def test_swept_glancing_miss_and_graze():
    r = 0.1
    x0 = [[1.0 + r * (1 + 1e-9), 1.0], [1.0 + r * (1 - 1e-9), 1.0], [0.5, r * (1 + 1e-9)]]
    v = [[0.0, -10.0], [0.0, -10.0], [10.0, 0.0]]
    res = swept_contact_time(x0, v, r, PLATE, 1.0)
    assert math.isinf(res.t[0]) and res.segment[0] == -1 and res.kind[0] == -1
    assert res.t[1] == pytest.approx(0.1, abs=1e-4)
    assert math.isinf(res.t[2])  # parallel to the face, just clear of it


def test_swept_convex_corner():
    res = swept_contact_time([[2.0, 2.0]], [[-1.0, -1.0]], 0.1, SQUARE, 5.0)
    assert res.kind.tolist() == [VERTEX]
    assert res.t[0] == pytest.approx(1.0 - 0.1 / math.sqrt(2))
    np.testing.assert_allclose(res.normal, [[math.sqrt(0.5), math.sqrt(0.5)]])


def test_swept_thin_plate_at_high_speed():
    """A 10 um particle at 1e4 m/s onto a zero-thickness plate; the step is 1000 times the
    time to cross the plate's contact zone (2 r / v), so sampled positions jump over it."""
    r = 10e-6
    speed = 1e4
    plate = WallSet([Wall("thin", [[-1e-3, 0.0], [1e-3, 0.0]], False)])
    crossing = 2 * r / speed
    h = 1000 * crossing
    x0 = np.array([[0.0, 1e-4], [2e-4, -3e-4], [-9e-4, 5e-5]])
    v = np.array([[0.0, -speed], [-0.6 * speed, 0.8 * speed], [0.8 * speed, -0.6 * speed]])
    res = swept_contact_time(x0, v, r, plate, h)
    expected = np.array([(1e-4 - r) / speed, (3e-4 - r) / (0.8 * speed),
                         (5e-5 - r) / (0.6 * speed)])
    np.testing.assert_allclose(res.t, expected, rtol=1e-12)
    assert res.kind.tolist() == [FACE, FACE, FACE]
    np.testing.assert_allclose(res.normal, [[0, 1], [0, -1], [0, 1]])
    # The end position is far past the plate: a discrete overlap test would miss it.
    assert np.all(np.abs((x0 + v * h)[:, 1]) > 100 * r)


def test_swept_away_existing_overlap_and_step_limit():
    res = swept_contact_time(
        [[0.5, 0.5], [0.5, 0.05], [0.5, 0.05], [0.5, 0.5]],
        [[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [0.0, -1.0]], 0.1, PLATE,
        [1.0, 1.0, 1.0, 0.3])
    assert math.isinf(res.t[0])  # moving away
    assert math.isinf(res.t[1])  # already overlapping the face: not a new contact
    assert math.isinf(res.t[2])
    assert math.isinf(res.t[3])  # would hit at 0.4 > h
    # Beside the square's top-right corner, within reach of the top face's line but not of
    # the face itself: the first contact is the corner.
    res = swept_contact_time([[1.2, 1.05]], [[-1.0, 0.0]], 0.1, SQUARE, 1.0)
    assert res.kind.tolist() == [VERTEX]
    assert res.t[0] == pytest.approx(0.2 - math.sqrt(0.1**2 - 0.05**2))
    assert res.segment[0] == 1  # normal (0.87, 0.5) is closer to the right face's (1, 0)


def test_swept_one_sided_ignores_inner_faces():
    """A centre overlapping the top face of a solid square and moving down meets the bottom
    face from inside only if both sides count."""
    one = swept_contact_time([[0.5, 1.05]], [[0.0, -1.0]], 0.1, SQUARE, 2.0)
    assert math.isinf(one.t[0])
    both = swept_contact_time([[0.5, 1.05]], [[0.0, -1.0]], 0.1, SQUARE, 2.0, one_sided=False)
    assert both.t[0] == pytest.approx(0.95) and both.segment[0] == 0


def _segment_distance(x: np.ndarray, ws: WallSet) -> np.ndarray:
    return closest_points(x, ws).distance.min(axis=1)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_swept_vs_dense_sampling(seed):
    rng = np.random.default_rng(seed)
    ws = _random_walls(rng)
    n = 30
    x0 = rng.uniform(-1.8, 1.8, (n, 2))
    v = rng.normal(0.0, 2.0, (n, 2))
    r = rng.uniform(0.02, 0.2, n)
    d0 = _segment_distance(x0, ws)
    keep = d0 > r * 1.001
    assume(keep.sum() > 5)
    x0, v, r = x0[keep], v[keep], r[keep]
    h = 1.0
    res = swept_contact_time(x0, v, r, ws, h, one_sided=False)
    # Outside the solid the one-sided test finds the same first contacts.
    outside = ~np.array([_inside_scalar(p, ws.walls[0].points) for p in x0])
    one = swept_contact_time(x0[outside], v[outside], r[outside], ws, h)
    for field in ("t", "segment", "kind"):
        np.testing.assert_array_equal(getattr(one, field), getattr(res, field)[outside])
    ts = np.linspace(0.0, h, 2001)
    path = x0[:, None, :] + ts[None, :, None] * v[:, None, :]
    d_all = _segment_distance(path.reshape(-1, 2), ws).reshape(path.shape[:2])
    for i in range(x0.shape[0]):
        d = d_all[i]
        t_hit = res.t[i]
        if np.isinf(t_hit):
            assert np.all(d >= r[i] - 1e-9), "missed a contact that the samples see"
            continue
        assert 0.0 <= t_hit <= h
        xh = x0[i] + t_hit * v[i]
        cp = closest_points(xh[None], ws)
        assert cp.distance.min() == pytest.approx(r[i], abs=1e-9)
        assert cp.distance[0, res.segment[i]] == pytest.approx(r[i], abs=1e-9)
        assert np.all(d[ts < t_hit - 1e-9] >= r[i] - 1e-9), "an earlier contact was missed"
        # Approaching: the centre moves towards the wall along the contact normal.
        assert v[i] @ res.normal[i] < 0.0
        # The normal points from the contact point to the centre.
        np.testing.assert_allclose(xh - r[i] * res.normal[i], cp.point[0, res.segment[i]],
                                   atol=1e-9)
        # Bisection from the first sample inside contact brackets the same crossing.
        if np.any(d < r[i]):
            k = int(np.argmax(d < r[i]))
            lo, hi = ts[k - 1], ts[k]
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                if _segment_distance((x0[i] + mid * v[i])[None], ws)[0] < r[i]:
                    hi = mid
                else:
                    lo = mid
            assert t_hit <= hi + 1e-12


def test_swept_input_checks():
    with pytest.raises(InputError):
        swept_contact_time(np.zeros((2, 2)), np.zeros((3, 2)), 0.1, PLATE, 1.0)
    with pytest.raises(InputError):
        swept_contact_time(np.zeros((2, 2)), np.zeros((2, 2)), [0.1, 0.2, 0.3], PLATE, 1.0)
    with pytest.raises(InputError) as exc:
        swept_contact_time(np.zeros((1, 2)), np.zeros((1, 2)), 0.1, PLATE, -1.0)
    assert exc.value.field == "h"
    with pytest.raises(InputError) as exc:
        contact_features(np.zeros((1, 2)), [np.nan], PLATE)
    assert exc.value.field == "radius"
    zero_step = swept_contact_time([[0.5, 0.1]], [[0.0, -1.0]], 0.1, PLATE, 0.0)
    assert zero_step.t[0] == 0.0  # touching and approaching at t = 0


def test_distance_grid_is_a_lower_bound_within_one_spacing():
    """The broad-phase grid never overestimates the distance to the walls, is exact near them
    (the band where it decides which particles get the narrow phase), within one spacing of it
    farther up to the cap, and the cap beyond."""
    from particle_erosion.geometry.distance_grid import (
        CAP_SPACINGS,
        EXACT_BAND_SPACINGS,
        DistanceGrid,
        nearest_distance,
    )
    from particle_erosion.geometry.naca import naca4_airfoil
    from particle_erosion.geometry.walls import Wall, WallSet

    blade = Wall("blade", naca4_airfoil("6405", 61, chord=1e-3).points, closed=True)
    walls = WallSet([blade])
    h = 2e-6
    grid = DistanceGrid(walls, (-0.2e-3, -0.2e-3), (1.2e-3, 0.3e-3), h)
    gx, gy = np.meshgrid(grid.nodes_x, grid.nodes_y, indexing="ij")
    exact = nearest_distance(np.column_stack([gx.ravel(), gy.ravel()]), walls)
    bound = grid.distance.ravel()
    assert np.all(bound <= exact + 1e-15)
    near = exact < CAP_SPACINGS * h
    assert near.any() and (~near).any()
    assert np.all(exact[near] - bound[near] <= h)
    band = exact < (EXACT_BAND_SPACINGS - 1) * h
    assert band.sum() > 1000
    np.testing.assert_allclose(bound[band], exact[band], rtol=1e-11, atol=0)
    assert np.all(bound[~near] >= (CAP_SPACINGS - 1) * h)
    assert np.any(bound == CAP_SPACINGS * h)  # far nodes carry the cap
