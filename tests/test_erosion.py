"""Erosion: Grant & Tabakoff's correlation (Table 5), its restitution fits (Tables 3-4), the
contact works (Eq. 39) and the work-based model (Eq. 36)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import PAPER_DIAMETER, PAPER_MASS, PAPER_SPEED, integrate_spring_dashpot

from particle_erosion.contact import closures
from particle_erosion.contact.analytic import normal_work, tangential_work
from particle_erosion.contact.collision_time import collision_time_elastic
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.tangential import tangential_constants
from particle_erosion.erosion.grant_tabakoff import grant_tabakoff_erosion
from particle_erosion.erosion.work_model import work_erosion, work_erosion_components
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, simulate_impact
from particle_erosion.particles import Particle
from particle_erosion.restitution import (
    ConstantRestitution,
    GrantTabakoffRestitution,
    grant_tabakoff_restitution,
)

MG_PER_KG = 1e6
FT_PER_M = 3.28084


def gt_mg(angle_deg: float, form: str) -> float:
    """Grant & Tabakoff erosion (mg) of the paper's particle at 76.2 m/s."""
    return MG_PER_KG * float(grant_tabakoff_erosion(PAPER_MASS, PAPER_SPEED,
                                                    math.radians(angle_deg), form))


def test_paper_particle_mass():
    """The 10 um, 2650 kg/m^3 sphere weighs 1.3875e-12 kg (PAPER_NOTES)."""
    assert Particle(PAPER_DIAMETER).mass == pytest.approx(1.3875e-12, rel=5e-5)


@pytest.mark.parametrize(("angle", "paper_mg"),
                         [(20.0, 1.3608e-10), (45.0, 1.5447e-10), (90.0, 3.252e-11)])
def test_grant_tabakoff_table5_paper_form(angle, paper_mg):
    """The paper's form of f(beta) reproduces Table 5's predicted column to 4 digits."""
    assert gt_mg(angle, "paper") == pytest.approx(paper_mg, rel=5e-5)


@pytest.mark.parametrize(("angle", "expected_mg"), [(20.0, 1.804e-10), (45.0, 8.54e-11)])
def test_grant_tabakoff_original_form(angle, expected_mg):
    """Grant & Tabakoff's original f(beta) gives 1.804e-10 mg (20 deg), 8.54e-11 mg (45 deg)."""
    assert gt_mg(angle, "original") == pytest.approx(expected_mg, rel=5e-4)


def test_grant_tabakoff_normal_impact_by_hand():
    """At 90 deg only K3 (V sin b)^4 remains: 6e-12 mg/g * m * (250 ft/s)^4, both forms."""
    v_ft = PAPER_SPEED * FT_PER_M
    by_hand_mg = 6e-12 * (PAPER_MASS * 1e3) * v_ft**4  # mg per g of particles times grams
    for form in ("paper", "original"):
        assert gt_mg(90.0, form) == pytest.approx(by_hand_mg, rel=1e-12)


@pytest.mark.parametrize(("angle", "e_n", "e_t"),
                         [(20.0, 0.5479, 0.6372), (45.0, 0.3356, 0.6612), (90.0, 0.1784, None)])
def test_grant_tabakoff_restitution_tables_3_4(angle, e_n, e_t):
    """Eqs. (37)-(38) give Tables 3-4's predicted e_N, e_T to 4 digits."""
    en, et = grant_tabakoff_restitution(math.radians(angle))
    assert float(en) == pytest.approx(e_n, abs=5e-5)
    if e_t is not None:
        assert float(et) == pytest.approx(e_t, abs=5e-5)


@pytest.mark.parametrize("closure", ["cd", "mp"])
@pytest.mark.parametrize("e", [0.005, 0.2, 0.5, 0.8, 1.0])
def test_normal_work_equals_integrated_power(closure, e):
    """W_n = 1/2 m v0n^2 (1 - e_N^2) equals -int F_n v dt of the ODE contact."""
    v0n = PAPER_SPEED * math.sin(math.radians(20.0))
    t_col = float(collision_time_elastic(0.1 * PAPER_DIAMETER, v0n))
    k, eta = closures.normal_constants(closure, PAPER_MASS, t_col, e)
    sol = integrate_spring_dashpot(PAPER_MASS, float(k), float(eta), v0n)
    scale = 0.5 * PAPER_MASS * v0n**2
    expected = scale * (1.0 - e**2)
    assert sol.work == pytest.approx(expected, rel=1e-9, abs=1e-12 * scale)
    assert float(normal_work(PAPER_MASS, v0n, e)) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("e", [0.005, 0.2, 0.5, 0.8, 1.0])
def test_tangential_work_equals_integrated_power(e):
    """W_t = 1/2 m v0t^2 (1 - e_T^2) equals -int F_t v dt of the ODE over the contact."""
    v0t = PAPER_SPEED * math.cos(math.radians(20.0))
    duration = 1.25e-7
    _, k_t, eta_t = tangential_constants(PAPER_MASS, duration, e)
    sol = integrate_spring_dashpot(PAPER_MASS, float(k_t), float(eta_t), v0t, t_end=duration)
    scale = 0.5 * PAPER_MASS * v0t**2
    expected = scale * (1.0 - e**2)
    assert sol.work == pytest.approx(expected, rel=1e-9, abs=1e-12 * scale)
    assert float(tangential_work(PAPER_MASS, v0t, e)) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("form", ["paper", "original"])
@pytest.mark.parametrize("closure", ["mp", "cd"])
def test_work_model_exact_equals_grant_tabakoff(form, closure):
    """Work model + exact integrator (vacuum, G&T targets) gives G&T's erosion, 10..90 deg."""
    model = ContactModel(closure=closure, restitution=GrantTabakoffRestitution())
    for angle in [10.0, 20.0, 30.0, 40.0, 45.0, 50.0, 60.0, 70.0, 80.0, 90.0]:
        result = simulate_impact(ImpactSetup(model=model, angle_deg=angle, gas=vacuum(),
                                             erosion_form=form))
        ev = result.event
        expected = float(grant_tabakoff_erosion(PAPER_MASS, PAPER_SPEED, math.radians(angle),
                                                form))
        assert result.erosion == pytest.approx(expected, rel=1e-9), angle
        assert result.erosion_predicted == pytest.approx(expected, rel=1e-12), angle
        en, et = grant_tabakoff_restitution(math.radians(angle))
        assert ev.e_n == pytest.approx(float(en), rel=1e-9)
        if angle != 90.0:
            assert ev.e_t == pytest.approx(float(et), rel=1e-9)


def test_work_model_components_split_the_correlation():
    """C_n W_n is G&T's normal term K3 (V sin b)^4 m; C_t W_t the rest (exact, 30 deg)."""
    angle = 30.0
    model = ContactModel(restitution=GrantTabakoffRestitution())
    ev = simulate_impact(ImpactSetup(model=model, angle_deg=angle, gas=vacuum())).event
    eps_n, eps_t = work_erosion_components(ev)
    v_n_ft = PAPER_SPEED * math.sin(math.radians(angle)) * FT_PER_M
    assert eps_n == pytest.approx(6e-15 * PAPER_MASS * v_n_ft**4, rel=1e-9)
    total = float(grant_tabakoff_erosion(PAPER_MASS, PAPER_SPEED, math.radians(angle)))
    assert eps_t == pytest.approx(total - eps_n, rel=1e-9)
    assert work_erosion(ev) == pytest.approx(total, rel=1e-9)


def test_work_model_scales_with_simulated_work():
    """With a less accurate integrator the work model's error is the work's error (Eq. 36)."""
    model = ContactModel(restitution=GrantTabakoffRestitution())
    ev = simulate_impact(ImpactSetup(model=model, integrator="paper", steps_per_contact=15,
                                     gas=vacuum())).event
    eps_n, eps_t = work_erosion_components(ev)
    ref = simulate_impact(ImpactSetup(model=model, gas=vacuum())).event
    ref_n, ref_t = work_erosion_components(ref)
    # same onset speed: paper's v_0 is the velocity at the first overlapping step, in vacuum v0
    assert ev.v_in_n == pytest.approx(ref.v_in_n, rel=1e-12)
    assert eps_n / ref_n == pytest.approx(ev.work_normal / ref.work_normal, rel=1e-12)
    assert eps_t / ref_t == pytest.approx(ev.work_tangential / ref.work_tangential, rel=1e-12)


def test_work_model_normal_component_at_e1_is_the_closure_limit():
    """A target e_N = 1 does no normal work and C_n W_n is 0/0: the model takes the closure's
    limit, G&T's normal term K3 (V sin b)^4 m, finite (work_model's docstring)."""
    model = ContactModel(restitution=ConstantRestitution(1.0, 0.5))
    ev = simulate_impact(ImpactSetup(model=model, gas=vacuum())).event
    eps_n, eps_t = work_erosion_components(ev)
    v_n_ft = -ev.v_in_n * FT_PER_M
    assert eps_n == pytest.approx(6e-15 * ev.mass * v_n_ft**4, rel=1e-12)
    assert np.isfinite(eps_t) and eps_t > 0
