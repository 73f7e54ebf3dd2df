"""The engine's named containers (``engine.state``): the Stepper's are its arrays themselves,
and the kernels that take them compile once per signature, with no literal arguments."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from numba.core import types  # noqa: E402

from particle_erosion import kernel_cache  # noqa: E402
from particle_erosion.config import load_run_config  # noqa: E402
from particle_erosion.engine import kernels as kn  # noqa: E402
from particle_erosion.engine import state as es  # noqa: E402
from particle_erosion.engine.driver import _heap_sort  # noqa: E402
from particle_erosion.simulation import Simulation  # noqa: E402


def _cascade(parcels: int = 40) -> Simulation:
    cfg, _ = load_run_config("cascade", [f"injection.parcels={parcels}"])
    return Simulation(cfg)


def test_the_stepper_s_containers_are_its_arrays():
    """Each container field is the array the Stepper and ``ParticleArrays`` hold (no copy): a
    kernel's write through it is the run's state."""
    sim = _cascade()
    stp, p = sim.stepper, sim.p
    assert isinstance(stp.parts_k, es.Particles) and isinstance(stp.con_k, es.Contacts)
    for field, arr in (("x", p.x), ("v", p.v), ("status", p.status), ("remaining", stp.remaining),
                       ("drag_k", stp.drag_k), ("t_inject", p.t_inject)):
        assert getattr(stp.parts_k, field) is arr, field
    for field, arr in (("cf", p.cf), ("normal", p.c_normal), ("slots", p.c_slots),
                       ("element", p.c_element)):
        assert getattr(stp.con_k, field) is arr, field
    assert stp.gas_k.u is p.u_gas and stp.gas_k.eps is p.eps_f
    assert stp.walls_k.a is stp.tables["a"] and stp.dist_k.values is stp.grid.distance
    assert stp.model_k.touch_tol > 0.0 and stp.model_k.bisections == 60


def test_gas_uniform_follows_the_stepper_s_flag():
    """``Gas.uniform`` (a scalar of an immutable tuple) is replaced where
    ``Stepper.uniform_sampled`` changes."""
    stp = _cascade().stepper
    assert stp.gas_k.uniform == 0
    stp.uniform_sampled = True
    assert stp.gas_k.uniform == 1 and stp.uniform_sampled is True
    stp.uniform_sampled = False
    assert stp.gas_k.uniform == 0


@pytest.mark.parametrize("n", [0, 1, 2, 7, 300])
def test_heap_sort_sorts_the_first_n(n):
    """``run_steps``' sort of the active ids (instead of ``np.sort``): ``a[:n]`` ascending, the
    rest untouched."""
    rng = np.random.default_rng(n)
    a = rng.permutation(1000).astype(np.int64)
    before = a.copy()
    _heap_sort(a, n)
    np.testing.assert_array_equal(a[:n], np.sort(before[:n]))
    np.testing.assert_array_equal(a[n:], before[n:])


def test_no_engine_kernel_is_compiled_for_a_literal_argument():
    """After both paths ran (one ``advance`` step and fused steps), no engine kernel in the
    cache has a signature with a literal argument: each would be a compile more (Numba
    specialises a call on its literal arguments)."""
    sim = _cascade()
    sim.step()
    sim.run(max_steps=60)
    seen = 0
    for module in kn.KERNEL_MODULES:
        for kernel in kernel_cache._own_kernels(module):
            index = kernel._cache._cache_file._load_index()
            for key in index:
                seen += 1
                literal = [t for t in key[0] if isinstance(t, types.Literal)]
                assert not literal, (kernel.__name__, key[0])
    assert seen > 20  # the callees were compiled into the cache (or loaded from it)


def test_the_wall_queries_take_walls_and_cells():
    """``_gather``, ``_features`` and ``_swept`` read the stepper's ``Cells`` and ``Walls`` by
    name: near the cascade's blade vertices, in the domain, they find the features of
    ``contact_features`` and the first hits of ``swept_contact_time`` (the same rules,
    one-sided closed walls)."""
    from particle_erosion.engine.layout import (
        FEAT_OVERLAP,
        FEAT_SEGMENT,
        FEAT_VERTEX,
        FEATURE_FIELDS,
    )
    from particle_erosion.engine.wall_query import MAX_FEATURES
    from particle_erosion.geometry.query import VERTEX, contact_features, swept_contact_time

    stp = _cascade().stepper
    walls, cells, ws = stp.walls_k, stp.cells_k, stp.walls.collision
    n_seg = walls.a.shape[0]
    buf = np.zeros(n_seg, dtype=np.int64)
    stamp = np.full(n_seg, -1, dtype=np.int64)
    fb = np.zeros((MAX_FEATURES, FEATURE_FIELDS))
    r = float(stp.p.radius.max())
    rng = np.random.default_rng(7)
    x = walls.vert[rng.integers(0, walls.vert.shape[0], 400)] + rng.uniform(-2 * r, 2 * r,
                                                                            (400, 2))
    inside = np.all((x > stp.grid.lower + 2 * r) & (x < stp.grid.upper - 2 * r), axis=1)
    x = x[inside]  # in the domain, as every particle is (the cells cover it only)
    ref = contact_features(x, r, ws)
    compared = 0
    for i in range(x.shape[0]):
        rows = ref.particle == i
        if np.any(ref.distance[rows] < 0.0):
            continue  # a centre inside a solid: contact_features' own rule, not _features'
        nc = kn._gather(cells, x[i, 0], x[i, 1], x[i, 0], x[i, 1], buf, stamp, i)
        nf = kn._features(x[i, 0], x[i, 1], r, buf, nc, walls, fb)
        got = sorted((int(fb[f, FEAT_VERTEX]), int(fb[f, FEAT_SEGMENT]), fb[f, FEAT_OVERLAP])
                     for f in range(nf))
        want = sorted((int(k == VERTEX), int(s), r - d) for k, s, d in
                      zip(ref.kind[rows], ref.segment[rows], ref.distance[rows], strict=True))
        assert [g[:2] for g in got] == [w[:2] for w in want], i
        np.testing.assert_allclose([g[2] for g in got], [w[2] for w in want], rtol=0,
                                   atol=1e-12 * r)
        compared += nf
    assert compared > 50
    free = np.setdiff1d(np.arange(x.shape[0]), ref.particle)  # no contact at the start
    ang = rng.uniform(0.0, 2.0 * np.pi, free.size)
    chord = 4.0 * r * np.column_stack([np.cos(ang), np.sin(ang)])
    hit = swept_contact_time(x[free], chord, r, ws, 1.0)
    for j, i in enumerate(free):
        q = 1000 + j
        nc = kn._gather(cells, x[i, 0], x[i, 1], x[i, 0] + chord[j, 0], x[i, 1] + chord[j, 1],
                        buf, stamp, q)
        t, seg, _, _, _ = kn._swept(x[i, 0], x[i, 1], chord[j, 0], chord[j, 1], r, 1.0, buf, nc,
                                    walls, stamp, q)
        if hit.t[j] == np.inf:
            assert t == np.inf, i
        else:
            assert seg == hit.segment[j] and abs(t - hit.t[j]) <= 1e-9, i
    assert np.isfinite(hit.t).sum() > 20
