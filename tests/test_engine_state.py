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
