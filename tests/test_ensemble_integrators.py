"""The ``paper`` and ``verlet`` contact integrators in the ensemble engine.

On a flat plate in vacuum, with the ensemble's flight step equal to the single-impact step
``t_col / N``, the ensemble's sub-stepped contact is the single-impact integrator of the same
name (:func:`particle_erosion.impact.simulate_impact`): same onset phase, same sub-steps, same
update formulas. With a long flight step the sub-steps are cut differently at the step's end,
and the result stays within the scheme's own discretisation error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import E_N, E_T, N_STEPS, RHO, START, D, R, V, plate_case

from particle_erosion.contact.model import ContactModel
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, simulate_impact, time_step
from particle_erosion.particles import Particle
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.simulation import Simulation


def single(name: str, angle: float):
    setup = ImpactSetup(particle=Particle(D, RHO), speed=V, angle_deg=angle,
                        model=ContactModel(restitution=ConstantRestitution(E_N, E_T)),
                        integrator=name, steps_per_contact=N_STEPS, gas=vacuum(),
                        injection_distance=START)
    return simulate_impact(setup), time_step(setup)


def event_in_wall_frame(sim):
    ev = sim.events.columns()
    assert len(sim.events) == 1
    return {"v_out_t": ev["vx_out"][0], "v_out_n": ev["vy_out"][0], "e_n": ev["e_n"][0],
            "work_normal": ev["work_normal"][0], "work_tangential": ev["work_tangential"][0],
            "max_overlap": ev["max_overlap"][0], "steps": ev["steps"][0],
            "contact_time": ev["t_end"][0] - ev["t_onset"][0]}


@pytest.mark.parametrize("name", ["paper", "verlet"])
@pytest.mark.parametrize("angle", [20.0, 45.0, 90.0])
def test_flat_plate_same_as_single_impact(name, angle):
    """Flight step = the single-impact step: the same contact to round-off. A second parcel,
    due after the run's end, keeps the step at the injection speed's (fixed) value."""
    res, dt = single(name, angle)
    ref = res.event
    sim = Simulation(plate_case(name, angle, dt * V / D, parcels=2, parcel_rate=1e4,
                                end_time=3e-5))
    sim.run(max_steps=50_000)
    assert not sim.state.errors
    assert sim.dt == pytest.approx(dt, rel=1e-14)
    got = event_in_wall_frame(sim)
    assert got["steps"] == ref.steps_in_contact
    assert got["v_out_n"] == pytest.approx(ref.v_out_n, rel=1e-9)
    assert got["v_out_t"] == pytest.approx(ref.v_out_t, rel=1e-9, abs=1e-9 * V)
    assert got["e_n"] == pytest.approx(ref.e_n, rel=1e-9)
    for k in ("work_normal", "max_overlap", "contact_time"):
        assert got[k] == pytest.approx(getattr(ref, k), rel=1e-8), k
    assert got["work_tangential"] == pytest.approx(ref.work_tangential, rel=1e-8,
                                                   abs=1e-9 * ref.work_normal)
    # the scheme's own error is visible: not the exact targets
    if name == "paper":
        assert abs(got["e_n"] - E_N) > 1e-3


@pytest.mark.parametrize("name,margin", [("paper", 1e-3), ("verlet", 1e-4)])
def test_flat_plate_long_flight_step_within_scheme_error(name, margin):
    """A flight step 20 diameters long: the contact is still sub-stepped at t_col/N. The
    sub-steps are cut where the flight steps end, so e_n is that of the single-impact scheme
    at some onset phase: within the range it spans over phases at N = 30."""
    sim = Simulation(plate_case(name, 45.0, 20.0))
    sim.run(max_steps=50_000)
    got = event_in_wall_frame(sim)
    assert sim.dt > 50 * got["contact_time"]
    _, dt = single(name, 45.0)
    phases = []
    for k in np.linspace(0.0, 1.0, 11):
        setup = ImpactSetup(particle=Particle(D, RHO), speed=V, angle_deg=45.0,
                            model=ContactModel(restitution=ConstantRestitution(E_N, E_T)),
                            integrator=name, steps_per_contact=N_STEPS, gas=vacuum(),
                            injection_distance=START + k * dt * V)
        phases.append(simulate_impact(setup).event.e_n)
    assert min(phases) - margin <= got["e_n"] <= max(phases) + margin
    assert got["steps"] >= N_STEPS * 0.8


CORNER = [{"type": "polyline", "name": "corner",
           "points": [[-1.4e-3, 0.0], [0.0, 0.0], [0.0, 1.4e-3]]}]


@pytest.mark.parametrize("name", ["paper", "verlet"])
def test_concave_corner_two_contacts_sum_forces(name):
    """A particle driven into a concave corner along its bisector presses on both walls at
    once; it leaves along the bisector, outside both walls, with two impacts recorded."""
    c = np.array([-1.0, 1.0]) / math.sqrt(2.0)
    start = np.array([-R, R]) - 0.6e-3 * (-c)
    cfg = plate_case(name, 90.0, 0.5, walls=CORNER, start=start, velocity=-V * c)
    sim = Simulation(cfg)
    sim.run(max_steps=50_000)
    assert sim.finished and not sim.state.errors
    ev = sim.events.columns()
    assert len(sim.events) == 2
    assert sorted(ev["element"]) == [0, 1]
    v = sim.p.v[0]
    assert v @ c > 0.0
    assert abs(v[0] + v[1]) < 1e-6 * V  # symmetric rebound
    assert np.all(ev["max_overlap"] < 0.2 * D)
