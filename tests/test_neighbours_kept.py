"""The kept candidate list (``engine.neighbours.KeptPairs``, a Verlet list with a skin) against
brute force over many steps, and the candidate pairs of each particle (``pair_lists``) against
the NumPy they replace."""

from __future__ import annotations

import numpy as np
import pytest

from particle_erosion.engine.neighbours import (
    KeptPairs,
    candidate_pairs_among,
    largest_shift,
    pair_lists,
)

LO, HI = np.array([0.0, 0.0]), np.array([1.0, 0.8])


def _brute(x, act, reach, periodic):
    """Every pair of ``act`` closer than ``reach`` (minimum image), as sorted tuples of
    (earlier in act, later)."""
    out = set()
    size = HI - LO
    for a in range(act.size):
        for b in range(a + 1, act.size):
            d = x[act[b]] - x[act[a]]
            d = np.where(periodic, d - size * np.floor(d / size + 0.5), d)
            if d @ d < reach * reach:
                out.add((act[a], act[b]))
    return out


@pytest.mark.parametrize(("periodic", "scale"), [((True, True), 1.0), ((True, False), 1.0),
                                                 ((False, False), 1.0), ((True, True), 10.0),
                                                 ((False, True), 5.0)])
def test_kept_list_gives_every_pair_in_reach_over_many_steps(periodic, scale):
    """Particles moving (and wrapping on a periodic axis, rebounding from an open side), some
    entering and leaving, the reach changing: each step exactly brute force's pairs, in the
    order of the cell list built at that step (a few cells a side too), and the list built
    again only now and then."""
    rng = np.random.default_rng(11)
    per = np.array(periodic)
    n = 300
    x = rng.uniform(LO, HI, (n, 2))
    v = rng.normal(0.0, 1.0, (n, 2))
    kept = KeptPairs()
    act = np.arange(200, dtype=np.int64)
    dt = 2e-3
    steps = 150
    for step in range(steps):
        if step % 40 == 39:  # some leave, others enter
            act = np.sort(np.concatenate([act[5:], np.arange(act.max() + 1, act.max() + 6)]))
        reach = 0.03 * scale * (1.0 + 0.3 * np.sin(step / 7.0))
        first, second = kept.candidates(x, act, reach, LO, HI, per)
        got = set(zip(first.tolist(), second.tolist(), strict=True))
        assert len(got) == first.size
        assert got == _brute(x, act, reach, per)
        f0, s0 = candidate_pairs_among(x, act, reach, LO, HI, per)
        np.testing.assert_array_equal(first, f0)
        np.testing.assert_array_equal(second, s0)
        x += v * dt * rng.uniform(0.5, 1.5, (n, 1))
        for ax in range(2):
            if per[ax]:
                x[:, ax] = LO[ax] + np.mod(x[:, ax] - LO[ax], HI[ax] - LO[ax])
            else:
                out = (x[:, ax] < LO[ax]) | (x[:, ax] > HI[ax])
                v[out, ax] *= -1.0
    assert 5 < kept.builds < steps // 2


def test_kept_list_with_factor_one_is_the_cell_list_in_its_order():
    rng = np.random.default_rng(12)
    x = rng.uniform(LO, HI, (400, 2))
    act = np.arange(0, 400, 2, dtype=np.int64)
    kept = KeptPairs(1.0)
    per = np.array([True, False])
    for _ in range(3):
        first, second = kept.candidates(x, act, 0.05, LO, HI, per)
        f0, s0 = candidate_pairs_among(x, act, 0.05, LO, HI, per)
        np.testing.assert_array_equal(first, f0)
        np.testing.assert_array_equal(second, s0)
        x[act[0]] += 1e-3
    assert kept.builds == 3


def test_largest_shift_is_the_minimum_image_distance():
    rng = np.random.default_rng(13)
    x0 = rng.uniform(LO, HI, (50, 2))
    x = x0 + rng.normal(0.0, 0.01, (50, 2))
    x[3, 0] = x0[3, 0] + 0.9  # across a periodic side: 0.1 by the minimum image
    idx = np.arange(50, dtype=np.int64)
    d = x - x0
    d[:, 0] -= np.floor(d[:, 0] + 0.5)
    assert largest_shift(x, idx, x0, LO, HI, np.array([True, False])) == pytest.approx(
        np.sqrt((d * d).sum(axis=1)).max(), rel=1e-15)


def test_pair_lists_are_the_stable_argsort():
    rng = np.random.default_rng(14)
    for _ in range(30):
        n = int(rng.integers(2, 60))
        m = int(rng.integers(0, 80))
        first = rng.integers(0, n - 1, m)
        second = np.minimum(first + rng.integers(1, n, m), n - 1)
        ends = np.concatenate([first, second])
        want_pair = np.argsort(ends, kind="stable") % max(m, 1)
        want_start = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(ends, minlength=n), out=want_start[1:])
        nb_start = np.full(n + 1, -7, dtype=np.int64)
        nb_pair = np.full(2 * m + 3, -7, dtype=np.int64)
        pair_lists(first, second, nb_start, nb_pair)
        np.testing.assert_array_equal(nb_start, want_start)
        np.testing.assert_array_equal(nb_pair[:2 * m], want_pair)


@pytest.mark.parametrize(("n", "phi", "steps"), [(1000, 0.01, 120), (300, 0.15, 60)])
def test_a_run_with_the_kept_list_is_the_run_built_every_step(monkeypatch, n, phi, steps):
    """The pair phase with its kept list and with one built every step (``reach_factor``
    1): the same positions, velocities and pair records, bit for bit (dilute, and dense
    enough for clusters), the kept list built far less often."""
    from particle_erosion import granular as gr
    from particle_erosion.engine import neighbours
    from tests.test_engine_pairs import fast_box_gas

    x, v, sets = fast_box_gas(n, phi, seed=8)

    def run():
        sim = gr.pair_simulation("granular_gas", x, v, sets)
        for _ in range(steps):
            sim.step()
        return sim.p.x.copy(), sim.p.v.copy(), sim.stepper.pairs.table(), \
            sim.stepper.pairs.kept.builds

    x0, v0, t0, builds0 = run()
    monkeypatch.setattr(neighbours.KeptPairs.__init__, "__defaults__", (1.0,))
    x1, v1, t1, builds1 = run()
    assert t0["t_onset"].size > 20 and (phi < 0.1 or t0["sub_stepped"].sum() > 10)
    assert builds1 == steps and builds0 < steps / 2
    assert np.array_equal(x0, x1) and np.array_equal(v0, v1)
    assert all(np.array_equal(t0[k], t1[k]) for k in t0)
