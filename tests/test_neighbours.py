"""Neighbour search of particle-particle contacts (engine/neighbours.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from particle_erosion.engine.neighbours import (
    candidate_pairs_among,
    largest_speed,
    pairs_in_reach,
    swept_pair_times,
    swept_reach,
)

LO, HI = np.array([0.0, 0.0]), np.array([1.0, 0.6])


def _as_set(first, second):
    assert np.all(first < second)
    pairs = set(zip(first.tolist(), second.tolist(), strict=True))
    assert len(pairs) == first.size          # each pair once
    return pairs


def _brute(x, reach, periodic):
    d = x[None, :, :] - x[:, None, :]
    for ax in range(2):
        if periodic[ax]:
            length = HI[ax] - LO[ax]
            d[..., ax] -= length * np.round(d[..., ax] / length)
    i, j = np.nonzero(np.triu(np.sum(d * d, axis=-1) < reach * reach, k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


@pytest.mark.parametrize("periodic", [(False, False), (True, False), (True, True)])
@pytest.mark.parametrize("n, reach", [(400, 0.05), (2000, 0.021), (60, 0.25), (30, 0.7)])
def test_candidate_pairs_match_brute_force_and_kdtree(periodic, n, reach):
    rng = np.random.default_rng(n)
    x = LO + rng.random((n, 2)) * (HI - LO)
    got = _as_set(*pairs_in_reach(x, reach, LO, HI, periodic))
    assert got == _brute(x, reach, periodic)
    if all(periodic) or not any(periodic):
        assert got == _kdtree(x, reach, periodic)


def _kdtree(x, reach, periodic):
    """Pairs closer than ``reach`` by SciPy's k-d tree (periodic in both axes or none)."""
    box = HI - LO if all(periodic) else None
    pairs = cKDTree(x - LO, boxsize=box).query_pairs(reach, output_type="ndarray")
    d = x[pairs[:, 1]] - x[pairs[:, 0]]
    if box is not None:
        d -= box * np.round(d / box)
    keep = np.sum(d * d, axis=1) < reach * reach       # query_pairs keeps distance == reach
    return set(map(tuple, pairs[keep].tolist()))


def test_particles_outside_an_open_box_still_pair():
    x = np.array([[-0.3, 0.1], [-0.29, 0.1], [1.5, 0.7], [1.49, 0.69], [0.5, 0.3]])
    got = _as_set(*pairs_in_reach(x, 0.05, LO, HI, (False, False)))
    assert got == {(0, 1), (2, 3)}


def _touching_within(x, v, radius, dt):
    """Pairs apart at the step's start whose surfaces meet within it, by brute force: the
    least distance of every pair over ``[0, dt]`` (linear motion), at
    ``clip(-r.w / |w|^2, 0, dt)``."""
    r = x[None, :, :] - x[:, None, :]
    w = v[None, :, :] - v[:, None, :]
    ww = np.maximum(np.sum(w * w, axis=-1), 1e-300)
    t = np.clip(-np.sum(r * w, axis=-1) / ww, 0.0, dt)
    least = np.sqrt(np.sum((r + w * t[..., None]) ** 2, axis=-1))
    start = np.sqrt(np.sum(r * r, axis=-1))
    contact = radius[None, :] + radius[:, None]
    i, j = np.nonzero(np.triu((least < contact) & (start >= contact), k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_swept_test_misses_no_pair_passing_through_in_one_step(seed):
    rng = np.random.default_rng(seed)
    n, r_max, v_max = 800, 0.004, 1.0
    x = LO + rng.random((n, 2)) * (HI - LO)
    radius = r_max * (0.5 + 0.5 * rng.random(n))
    angle = rng.random(n) * 2 * np.pi
    speed = v_max * rng.random(n)
    v = speed[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    dt = 0.03          # relative displacement up to 0.06 = 7.5 largest radii: tunnelling
    reach = swept_reach(r_max, v_max, dt)
    first, second = pairs_in_reach(x, reach, LO, HI, (False, False))
    t = swept_pair_times(x, v, radius, first, second, dt, LO, HI, np.zeros(2, np.bool_))
    seen = {(int(i), int(j)) for i, j, tt in zip(first, second, t, strict=True)
            if np.isfinite(tt)}
    touched = _touching_within(x, v, radius, dt)
    assert len(touched) > 20 and touched <= seen
    # an end-of-step overlap test would have missed pairs that passed through each other
    x1 = x + v * dt
    at_end = {(i, j) for i, j in touched
              if np.hypot(*(x1[j] - x1[i])) < radius[i] + radius[j]}
    assert len(at_end) < len(touched)
    for (i, j), tt in zip(zip(first, second, strict=True), t, strict=True):
        if np.isfinite(tt) and tt > 0:     # the surfaces touch at the returned time
            r = (x[j] - x[i]) + (v[j] - v[i]) * tt
            assert np.hypot(*r) == pytest.approx(radius[i] + radius[j], rel=1e-12)


def test_swept_times_head_on_separating_overlapping_periodic():
    x = np.array([[0.0, 0.3], [0.45, 0.3], [0.98, 0.1], [0.02, 0.1], [0.4, 0.5], [0.41, 0.5]])
    v = np.array([[1.0, 0.0], [-1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    radius = np.full(6, 0.05)
    first, second = np.array([0, 2, 4]), np.array([1, 3, 5])
    per = np.array([True, False])
    t = swept_pair_times(x, v, radius, first, second, 1.0, LO, HI, per)
    assert t[0] == pytest.approx(0.175)     # 0.45 - 0.1 apart, closing at 2 m/s
    assert t[1] == np.inf                    # across the periodic side, moving apart
    assert t[2] == 0.0                       # overlapping and approaching
    t_short = swept_pair_times(x, v, radius, first, second, 0.1, LO, HI, per)
    assert t_short[0] == np.inf
    assert swept_reach(0.05, 1.0, 0.1) == pytest.approx(0.3)


@pytest.mark.parametrize("periodic", [(False, False), (True, False), (False, True),
                                      (True, True)])
@pytest.mark.parametrize("n, reach", [(3000, 0.004), (500, 0.05), (200, 0.25), (40, 0.35)])
def test_pairs_among_a_subset_match_brute_force(periodic, n, reach):
    """The particles ``idx`` (shuffled, a subset of ``x``) paired as brute force pairs
    ``x[idx]``, each pair once, ``first`` the one earlier in ``idx``: dilute sets (more cells
    than particles otherwise: the cap), and periodic axes of 1, 2 and 3 cells."""
    rng = np.random.default_rng(n + 7)
    x = LO + rng.random((n + 50, 2)) * (HI - LO)
    idx = rng.permutation(n + 50)[:n].astype(np.int64)
    first, second = candidate_pairs_among(x, idx, reach, LO, HI, np.array(periodic))
    where = np.empty(n + 50, np.int64)
    where[idx] = np.arange(n)
    assert np.all(where[first] < where[second])
    got = set(zip(where[first].tolist(), where[second].tolist(), strict=True))
    assert len(got) == first.size
    assert got == _brute(np.ascontiguousarray(x[idx]), reach, periodic)


def test_largest_speed_of_a_subset():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(100, 2))
    idx = rng.permutation(100)[:37].astype(np.int64)
    assert largest_speed(v, idx) == float(np.sqrt((v[idx] ** 2).sum(axis=1)).max())
    assert largest_speed(v, idx[:0]) == 0.0
