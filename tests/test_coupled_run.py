"""Gas and particles advanced together: momentum conservation (two-way), no feedback (one-way)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from particle_erosion.config import load_run_config
from particle_erosion.gas import boundaries as gb
from particle_erosion.gas.coupled_run import CoupledRun
from particle_erosion.gas.coupling import gas_momentum
from particle_erosion.gas.grid import StaggeredGrid
from particle_erosion.gas.solver import FlowSolver, FluidProperties
from particle_erosion.particles import ACTIVE
from particle_erosion.simulation import Simulation

BOX = str(Path(__file__).parent / "cases" / "periodic_box.toml")
RHO, MU = 1.2, 1.8e-5


def box_run(mode: str, overrides=()):
    cfg, path = load_run_config(BOX, list(overrides))
    sim = Simulation(cfg, path.parent)
    grid = StaggeredGrid(16, 16, 0.0, 0.0, 1e-3, 1e-3)
    solver = FlowSolver(grid, FluidProperties(RHO, MU), gb.periodic_box())
    return sim, solver, CoupledRun(sim, solver, mode)


def momenta(sim, solver) -> tuple[np.ndarray, np.ndarray]:
    p = sim.p
    live = p.status == ACTIVE
    parts = ((sim.plan.weight * p.mass)[:, None] * p.v)[live].sum(axis=0)
    return parts, gas_momentum(solver.grid, solver.u, solver.v, RHO, solver.eps)


def test_two_way_box_conserves_total_momentum():
    """Gas plus particles in a periodic box: the total momentum is conserved to round-off
    while a large share of the particles' momentum goes to the gas."""
    sim, solver, run = box_run("two-way")
    run.step()  # injects every parcel (their momentum enters from outside)
    p0, g0 = momenta(sim, solver)
    for _ in range(20):
        run.step()
    p1, g1 = momenta(sim, solver)
    exchanged = abs(p1[0] - p0[0])
    assert exchanged > 0.2 * abs(p0[0])
    assert np.all(np.abs((p1 + g1) - (p0 + g0)) <= 1e-12 * abs(p0[0]))
    assert sim.ledger().balanced and sim.ledger().active == 200
    # the gas was pushed where the particles are, and the particles took some volume
    assert solver.eps.min() < 1.0
    assert np.all(np.abs(solver.eps - 1.0) < 1e-6)


def test_one_way_gas_ignores_the_particles():
    """One-way: the gas evolves exactly as without particles, and the particles feel it."""
    sim, solver, run = box_run("one-way")
    grid = solver.grid
    alone = FlowSolver(grid, FluidProperties(RHO, MU), gb.periodic_box())
    # a shear layer to make the gas move
    _, uy = grid.u_points()
    for s in (solver, alone):
        s.u[:] = 2.0 * np.sin(2 * np.pi * uy / 1e-3)
    run.sim.set_carrier(run.sim.carrier.__class__(grid, solver.u, solver.v, solver.eps,
                                                  (True, True)))
    for _ in range(5):
        dt = solver.stable_dt()
        run.step()
        alone.step(dt)
    np.testing.assert_array_equal(solver.u, alone.u)
    assert np.all(solver.eps == 1.0)
    p = sim.p
    assert np.ptp(p.v[p.status == ACTIVE, 0]) > 1e-3  # parcels at different y feel the shear


def test_sub_cycling_lands_on_the_gas_step():
    """The particles' time equals the gas time after every coupled step."""
    sim, solver, run = box_run("two-way")
    t0 = solver.time
    for _ in range(3):
        run.step()
        assert sim.state.time == pytest.approx(solver.time - t0, rel=1e-12, abs=1e-18)


def test_one_pass_feedback_equals_the_two_separate_spreads():
    """Coupling.feedback (volume and force in one filter pass) equals volume_fraction and
    force_density called separately."""
    from particle_erosion.gas.coupling import Coupling, CouplingSettings, sphere_volume

    grid = StaggeredGrid(24, 16, 0.0, 0.0, 2e-3, 1e-3)
    c = Coupling(grid, CouplingSettings(), (True, False))
    rng = np.random.default_rng(3)
    x = rng.uniform([0, 0], [2e-3, 1e-3], size=(300, 2))
    d = np.full(300, 20e-6)
    w = np.full(300, 50.0)
    f = rng.normal(size=(300, 2)) * 1e-9
    eps, fu, fv = c.feedback(x, w * sphere_volume(d), w[:, None] * f)
    np.testing.assert_allclose(eps, c.volume_fraction(x, d, w), rtol=0, atol=1e-15)
    fu2, fv2 = c.force_density(x, w, f)
    np.testing.assert_allclose(fu, fu2, rtol=1e-12, atol=1e-30)
    np.testing.assert_allclose(fv, fv2, rtol=1e-12, atol=1e-30)
    assert eps.min() < 1.0
