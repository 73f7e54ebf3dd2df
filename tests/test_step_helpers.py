"""The one-step path's compiled helpers (``engine/step_helpers.py``) against the NumPy they
replace, and the pair path's flight of the particles clear of walls against ``advance``."""

from __future__ import annotations

import numpy as np
import pytest

from particle_erosion.engine import step_helpers as sh
from particle_erosion.particles import ACTIVE, ERROR, EXITED


def _velocities(rng, n):
    v = rng.normal(0.0, 30.0, (n, 2)) * rng.choice([1e-6, 1.0, 1e6], (n, 1))
    v[rng.random(n) < 0.05] = 0.0
    return v


def test_count_inactive_and_all_finite_match_numpy():
    rng = np.random.default_rng(1)
    for trial in range(50):
        n = int(rng.integers(1, 300))
        status = rng.choice(np.array([ACTIVE, ERROR, EXITED], dtype=np.int8), n,
                            p=[0.9, 0.05, 0.05])
        act = rng.choice(n, int(rng.integers(0, n + 1)), replace=False).astype(np.int64)
        assert sh.count_inactive(act, status) == int(np.sum(status[act] != ACTIVE))
        x, v = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
        if trial % 3:
            bad = rng.integers(0, n)
            (x if trial % 2 else v)[bad, int(rng.integers(0, 2))] = rng.choice(
                [np.nan, np.inf, -np.inf])
        want = bool((np.isfinite(x[act]).all(axis=1) & np.isfinite(v[act]).all(axis=1)).all())
        assert sh.all_finite(act, x, v) == want


def test_speeds_match_numpy_hypot_to_the_bit():
    rng = np.random.default_rng(2)
    for _ in range(50):
        n = int(rng.integers(1, 400))
        v = _velocities(rng, n)
        act = rng.permutation(n)[:int(rng.integers(1, n + 1))].astype(np.int64)
        speed = np.hypot(v[act, 0], v[act, 1])
        assert sh.largest_speed_hypot(act, v) == speed.max()
        stall = float(rng.choice(speed)) * rng.choice([0.999999, 1.0, 1.000001])
        assert sh.all_slower(act, v, stall) == bool(np.all(speed < stall))
        assert sh.all_slower(act, v, 2.0 * speed.max() + 1.0)
    for _ in range(200):  # speeds within a few ulp of each other, in all directions
        angle = rng.uniform(0.0, 2.0 * np.pi, 64)
        speed = 76.2 * (1.0 + rng.integers(-4, 5, 64) * np.finfo(float).eps)
        v = np.stack([speed * np.cos(angle), speed * np.sin(angle)], axis=1)
        act = np.arange(64, dtype=np.int64)
        assert sh.largest_speed_hypot(act, v) == np.hypot(v[:, 0], v[:, 1]).max()
    v = np.array([[1e200, 3e199], [2e-200, 0.0], [np.inf, 1.0], [5.0, 5.0]])
    for sel in ([0, 1, 3], [1, 3], [0, 2, 3], [1]):
        act = np.array(sel, dtype=np.int64)
        assert sh.largest_speed_hypot(act, v) == np.hypot(v[act, 0], v[act, 1]).max()
    assert sh.largest_speed_hypot(np.zeros(0, dtype=np.int64), np.zeros((1, 2))) == 0.0
    v = np.array([[1.0, 0.0], [np.nan, 0.0], [3.0, 0.0]])
    assert np.isnan(sh.largest_speed_hypot(np.arange(3), v))


def test_outside_and_start_step_match_numpy():
    rng = np.random.default_rng(3)
    bounds = np.array([-1.0, 2.0, 0.5, 1.5])
    for _ in range(50):
        n = int(rng.integers(1, 200))
        x = np.stack([rng.uniform(-0.9, 1.9, n), rng.uniform(0.6, 1.4, n)], axis=1)
        if rng.random() < 0.6:
            x[rng.integers(0, n), rng.integers(0, 2)] = rng.choice([-5.0, 5.0])
        in_contact = rng.random(n) < 0.3
        act = np.arange(n, dtype=np.int64)
        idx = act[~in_contact]
        out = ((x[idx, 0] < bounds[0]) | (x[idx, 0] > bounds[1]) | (x[idx, 1] < bounds[2])
               | (x[idx, 1] > bounds[3]))
        buf = np.zeros(n, dtype=np.int64)
        np.testing.assert_array_equal(buf[:sh.outside(act, in_contact, x, bounds, buf)],
                                      idx[out])
        rem = rng.normal(size=n)
        rem[rng.random(n) < 0.1] = 0.0
        rem[rng.random(n) < 0.05] = np.nan
        want = rem.copy()
        want[act] = 0.3 + np.minimum(rem[act], 0.0)
        sh.start_step(act, rem, 0.3)
        np.testing.assert_array_equal(rem, want)


def _wall_sim(gas: bool):
    """60 free disks between two walls (periodic in x), some near them, a few in contact."""
    from particle_erosion import granular as gr
    from particle_erosion.config import load_run_config

    n, side = 60, 2e-3
    rng = np.random.default_rng(7)
    x = np.stack([rng.uniform(0.1, 0.9, n) * side, rng.uniform(0.02, 0.98, n) * side], axis=1)
    v = rng.normal(0.0, 20.0, (n, 2))
    sets = [f"injection.parcels={n}", f"domain.x=[0.0, {side!r}]",
            f"domain.y=[{-0.1 * side!r}, {1.1 * side!r}]", "domain.bottom=outlet",
            "domain.top=outlet", "particles.diameter.value=4e-5", "run.end_time=1.0",
            "collisions.restitution=0.6"]
    if gas:  # a uniform gas with drag and gravity: curved flights
        sets += ["gas.model=stagnant", "gas.velocity=[3.0, -1.0]", "gas.gravity=[0.0, -9.81]"]
    cfg, _ = load_run_config("granular_gas", sets)
    plates = [{"type": "polyline", "name": name,
               "points": [[-0.1 * side, y], [1.1 * side, y]]} for name, y in (("bottom", 0.0),
                                                                              ("top", side))]
    cfg = cfg.model_validate({**cfg.model_dump(), "walls": plates})
    return gr.pair_simulation(cfg, x, v)


@pytest.mark.parametrize("gas", [False, True])
def test_fly_clear_gives_advance_s_flight_to_the_bit(gas):
    """Each step, the particles the clear flight takes, flown by ``advance`` instead from the
    same state, end at the same bits; over many steps (wall rebounds, periodic wraps)."""
    sim = _wall_sim(gas)
    st = sim.stepper
    p = st.p
    taken = 0
    for _ in range(200):
        st.adapt_dt()
        t0 = sim.state.time
        act = st.active_indices()
        sh.start_step(act, st.remaining, float(st.dt))
        st.inject(t0, t0 + st.dt)
        active = st.active_indices()
        st.sample_gas(active)
        before = (p.x.copy(), p.v.copy(), st.remaining.copy())
        live = st._fly_clear(active)
        free = active[(before[2][active] > 0.0) & ~p.in_contact[active]]
        flown = np.setdiff1d(free, live)
        taken += flown.size
        mine = (p.x[flown].copy(), p.v[flown].copy(), st.remaining[flown].copy())
        x_live, v_live = p.x.copy(), p.v.copy()
        p.x[:], p.v[:] = before[0], before[1]
        st.remaining[:] = before[2]
        st.advance(np.sort(flown).astype(np.int64))  # advance's own flight of the same
        np.testing.assert_array_equal(p.x[flown], mine[0])
        np.testing.assert_array_equal(p.v[flown], mine[1])
        np.testing.assert_array_equal(st.remaining[flown], mine[2])
        assert not p.in_contact[flown].any()
        p.x[:], p.v[:] = x_live, v_live  # then the step as Stepper.step goes on
        st.advance(live)
        st.boundaries()
        st.check()
        sim.state.time = t0 + st.dt
        sim.state.step += 1
    assert taken > 100 * 40  # most flights are clear of the walls
    assert len(sim.events) > 0  # and some particles met a wall (the others' path)


@pytest.mark.parametrize("sides", [("periodic", "periodic", "outlet", "inlet"),
                                   ("outlet", "symmetry", "periodic", "periodic"),
                                   ("symmetry", "outlet", "wall", "symmetry")])
def test_domain_sides_on_those_outside_only_are_the_same(sides):
    """``Stepper.boundaries`` hands ``Domain.apply`` only the particles outside the box
    (:func:`outside`): the same positions, velocities and leavers as all of them."""
    from particle_erosion.domain import Domain

    dom = Domain(-1.0, 2.0, 0.5, 1.5, *sides)
    bounds = np.array([dom.xmin, dom.xmax, dom.ymin, dom.ymax])
    rng = np.random.default_rng(4)
    for _ in range(30):
        n = int(rng.integers(1, 200))
        x = np.stack([rng.uniform(-1.5, 2.5, n), rng.uniform(0.2, 1.8, n)], axis=1)
        v = rng.normal(size=(n, 2))
        in_contact = rng.random(n) < 0.2
        act = rng.permutation(n).astype(np.int64)
        x1, v1, x2, v2 = x.copy(), v.copy(), x.copy(), v.copy()
        want = dom.apply(x1, v1, act[~in_contact[act]])
        buf = np.zeros(n, dtype=np.int64)
        got = dom.apply(x2, v2, buf[:sh.outside(act, in_contact, x2, bounds, buf)])
        np.testing.assert_array_equal(x2, x1)
        np.testing.assert_array_equal(v2, v1)
        assert list(got) == list(want)
        for side in want:
            np.testing.assert_array_equal(got[side], want[side])


def test_set_lead_matches_numpy_where():
    rng = np.random.default_rng(5)
    for grav in (np.zeros(2), np.array([0.0, -9.81])):
        u = rng.normal(size=(100, 2))
        u[rng.random(100) < 0.5] = 0.0
        u[rng.random(100) < 0.1, 0] = 0.0
        lead = np.full(100, np.nan)
        sh.set_lead(u, grav, 3.5e-6, lead)
        forced = np.any(u != 0.0, axis=1) | bool(np.any(grav != 0.0))
        np.testing.assert_array_equal(lead, np.where(forced, 0.0, 3.5e-6))
