"""Contacts that run past the end of their step (``contact.lead_steps``).

The ``exact`` integrator's pieces are closed-form, so where a contact ends does not depend on
where the steps end: a contact may be resolved to its end within the step it starts in, the
particle then being ahead of the step's end by its *lead* (``-remaining``), which it waits out
in the next steps. These tests check that this changes no impact (against the contact cut at
every step's end, and against the single-impact model), that the particle's time is kept
(ahead, then caught up), that the cap holds exactly, that forced contacts (a moving gas,
gravity) still stop at each step's end.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import E_N, E_T, RHO, D, V, plate_case

from particle_erosion.config import CaseConfig, load_run_config
from particle_erosion.contact.model import ContactModel
from particle_erosion.errors import InputError
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, simulate_impact
from particle_erosion.particles import ACTIVE, Particle
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.simulation import Simulation

FRACTION = 0.1
"""Step travel in diameters: 5 um steps, so a contact (about 40 um of sliding at 20 degrees)
spans tens of steps."""
COMPARED = ("t_onset", "t_end", "vx_out", "vy_out", "e_n", "e_t", "work_normal",
            "work_tangential", "max_overlap")


def plate(angle: float, lead: float, gravity=(0.0, 0.0),
          fraction: float = FRACTION, integrator: str = "exact") -> CaseConfig:
    """One parcel hitting a horizontal plate at ``angle`` (deg), touching it at the origin
    (``conftest.plate_case``), with ``contact.lead_steps = lead``."""
    return plate_case(integrator, angle, fraction, gravity=gravity, lead_steps=lead)


def run(cfg: CaseConfig) -> Simulation:
    sim = Simulation(cfg)
    sim.run(max_steps=50_000)
    assert sim.finished and not sim.state.errors
    return sim


def steps_through_contact(sim: Simulation, max_steps: int = 50_000):
    """Step one at a time; yields after each step (the state between steps)."""
    for _ in range(max_steps):
        if sim.finished:
            return
        sim.step()
        yield sim


@pytest.mark.parametrize("angle", [20.0, 60.0])
def test_the_lead_changes_no_impact(angle):
    """The same hit with contacts cut at every step's end (``lead_steps = 0``), capped at half
    a step, and run to their end (the default): the same impact to round-off, that of the
    single-impact model on an analytic plane, in fewer pieces."""
    sims = {lead: run(plate(angle, lead)) for lead in (0.0, 0.5, 16.0)}
    cols = {lead: s.events.columns() for lead, s in sims.items()}
    for c in cols.values():
        assert c["t_end"].size == 1
    ref = cols[0.0]
    for lead in (0.5, 16.0):
        for name in COMPARED:
            scale = abs(ref[name][0]) if ref[name][0] != 0.0 else 1.0
            assert cols[lead][name][0] == pytest.approx(ref[name][0], rel=1e-9,
                                                        abs=1e-12 * scale), (lead, name)
        # it leaves the domain on the same straight line (at another step's end: the steps,
        # chosen from its speed, fall differently while it is in contact)
        d = sims[lead].p.x[0] - sims[0.0].p.x[0]
        v = np.array([ref["vx_out"][0], ref["vy_out"][0]])
        assert abs(d[0] * v[1] - d[1] * v[0]) <= 1e-9 * np.hypot(*d) * np.hypot(*v) + 1e-18
    single = simulate_impact(ImpactSetup(
        particle=Particle(D, RHO), speed=V, angle_deg=angle,
        model=ContactModel(restitution=ConstantRestitution(E_N, E_T)), integrator="exact",
        gas=vacuum())).event
    dt = FRACTION * D / V  # the step while it comes in at V
    c16 = cols[16.0]
    assert c16["t_end"][0] - c16["t_onset"][0] == pytest.approx(single.contact_time, rel=1e-9)
    assert single.contact_time > 3 * dt  # the contact really spans several steps
    assert c16["e_n"][0] == pytest.approx(E_N, abs=1e-9)
    # one closed-form piece on the face; cut at every step's end, a piece per step it spans
    assert c16["steps"][0] == 1 and ref["steps"][0] >= 3
    assert cols[0.5]["steps"][0] > c16["steps"][0]


def test_a_particle_ahead_waits_out_its_lead():
    """After the step its contact started in, the particle has left the wall although the
    contact lasts several steps: it is ahead of the step's end by ``t_end - time``
    (``remaining = -lead``), stays put while the steps catch up, then flies on from ``t_end``
    with the rebound velocity."""
    sim = Simulation(plate(20.0, 16.0))
    seen = None
    for s in steps_through_contact(sim):
        if len(s.events):
            seen = s
            break
    assert seen is not None
    ev = sim.events.columns()
    t_end = ev["t_end"][0]
    dt = sim.dt
    assert not sim.p.in_contact[0] and sim.p.status[0] == ACTIVE
    assert t_end > sim.state.time + dt  # ended more than a step past this step's end
    assert sim.remaining[0] == pytest.approx(sim.state.time - t_end, rel=1e-12)
    x_end = sim.p.x[0].copy()
    v_out = np.array([ev["vx_out"][0], ev["vy_out"][0]])
    np.testing.assert_allclose(sim.p.v[0], v_out, rtol=0, atol=1e-12 * V)
    waited = 0
    while True:
        sim.step()
        if sim.state.time < t_end:  # the steps catch up: it waits
            np.testing.assert_array_equal(sim.p.x[0], x_end)
            assert sim.remaining[0] == pytest.approx(sim.state.time - t_end, rel=1e-12)
            waited += 1
            continue
        # then it flies (vacuum: a straight line) from t_end to the step's end
        np.testing.assert_allclose(sim.p.x[0], x_end + v_out * (sim.state.time - t_end),
                                   rtol=0, atol=1e-12)
        assert sim.remaining[0] == 0.0
        break
    assert waited >= 2


def test_the_cap_holds_exactly():
    """With ``lead_steps = 0.5`` a long contact is cut half a step past each step's end:
    between steps the particle is in contact with ``remaining = -dt / 2`` exactly, and the
    next step's time left is ``dt / 2`` (so no round-off accumulates)."""
    sim = Simulation(plate(20.0, 0.5))
    cut = 0
    for s in steps_through_contact(sim):
        if s.p.in_contact[0]:
            assert s.remaining[0] == -0.5 * s.dt
            cut += 1
        elif len(s.events):
            break
    assert cut >= 3


def test_forced_contacts_stop_at_each_step_end():
    """Under gravity the contact's forcing is first order in a piece: it is not run ahead,
    every step ends with no lead, and a step ends with the particle still in contact."""
    sim = Simulation(plate(20.0, 16.0, gravity=(0.0, -9.81)))
    in_contact = 0
    for s in steps_through_contact(sim):
        assert s.remaining[0] == 0.0 or s.p.status[0] != ACTIVE
        in_contact += int(s.p.in_contact[0])
        if len(s.events):
            break
    assert in_contact >= 3
    assert len(sim.events) == 1


def test_paper_and_verlet_take_no_lead():
    """The sub-stepped integrators stop at each step's end whatever ``lead_steps`` says."""
    for name in ("paper", "verlet"):
        sim = Simulation(plate(20.0, 16.0, integrator=name))
        assert sim.lead_steps == 0.0
        for s in steps_through_contact(sim, 2000):
            assert s.remaining[0] >= 0.0 or s.p.status[0] != ACTIVE
            if len(s.events):
                break
        assert len(sim.events) == 1


def test_a_negative_lead_is_refused():
    """``contact.lead_steps`` below 0 is an input error naming the key."""
    with pytest.raises(InputError, match="contact.lead_steps"):
        load_run_config("cascade", ["contact.lead_steps=-1"])
