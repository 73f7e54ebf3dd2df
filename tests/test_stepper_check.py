"""``Stepper.check``: a particle with a non-finite position or velocity is flagged, and only
it; finite values, however large, are not."""

from __future__ import annotations

import numpy as np
import pytest

from particle_erosion.config import load_run_config
from particle_erosion.particles import ACTIVE, ERROR
from particle_erosion.simulation import Simulation


def _sim() -> Simulation:
    cfg, _ = load_run_config("granular_gas", ["injection.parcels=10"])
    sim = Simulation(cfg)
    sim.run(max_steps=3)
    return sim


@pytest.mark.parametrize(("field", "value"), [("v", np.nan), ("x", np.inf), ("v", -np.inf)])
def test_a_non_finite_particle_is_flagged(field, value):
    sim = _sim()
    act = np.flatnonzero(sim.p.status == ACTIVE)
    i = int(act[3])
    getattr(sim.p, field)[i, 1] = value
    sim.stepper.check()
    assert sim.p.status[i] == ERROR
    assert np.count_nonzero(sim.p.status == ERROR) == 1
    assert any(j == i and "non-finite" in why for j, why in sim.state.errors)


def test_large_finite_values_are_not_flagged():
    sim = _sim()
    act = np.flatnonzero(sim.p.status == ACTIVE)
    sim.p.v[act[0], 0] = sim.p.v[act[1], 0] = 1.5e308  # finite, their sum is not
    with np.errstate(over="ignore"):
        sim.stepper.check()
    assert not np.any(sim.p.status == ERROR)
