"""Particle-particle contact law and the exact binary collision (contact/pair.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from particle_erosion.config import PAPER_GAIN_COEFF
from particle_erosion.contact.closures import cd_normal_constants, mp_normal_constants
from particle_erosion.contact.pair import (
    PairContactLaw,
    binary_collision,
    contact_frame,
    coulomb_restitution,
    head_on_setup,
    onset_time,
    overlap_diameter,
    pair_force,
    pair_overlap,
    reduced_mass,
)
from particle_erosion.contact.pair_reference import reference_collision
from particle_erosion.contact.tangential import tangential_constants
from particle_erosion.errors import InputError
from particle_erosion.restitution import ConstantRestitution

D_A, D_B = 10e-6, 25e-6
RHO_A, RHO_B = 2650.0, 8000.0
M_A = RHO_A * math.pi / 6 * D_A**3
M_B = RHO_B * math.pi / 6 * D_B**3
SPEED = 10.0


def _law(closure="mp", e_n=0.3, e_t=0.7, **kw):
    return PairContactLaw(closure=closure, restitution=ConstantRestitution(e_n, e_t), **kw)


def _collide(law, offset, integrator="exact", steps=60.0, d=(D_A, D_B), m=(M_A, M_B)):
    xa, va, xb, vb = head_on_setup(d[0], d[1], SPEED, offset)
    return binary_collision(xa, va, xb, vb, d[0], d[1], m[0], m[1], law, integrator, steps)


def test_pair_geometry():
    assert reduced_mass(2.0, 2.0) == pytest.approx(1.0)
    assert reduced_mass(3.0, 6.0) == pytest.approx(2.0)
    assert overlap_diameter(3.0, 2.0) == 2.0
    xa, xb = np.array([0.0, 0.0]), np.array([3.0, 4.0])
    assert pair_overlap(xa, xb, 2.0, 4.0) == pytest.approx(1.0)
    n, t = contact_frame(xa, xb)
    np.testing.assert_allclose(n, [0.6, 0.8])
    np.testing.assert_allclose(t, [-0.8, 0.6])
    # touching after 1 s: |(-2 + 0 t, 0) - ...|
    assert onset_time([0, 0], [1, 0], [4, 0], [0, 0], 1.0, 1.0) == pytest.approx(2.0)
    assert onset_time([0, 0], [-1, 0], [4, 0], [0, 0], 1.0, 1.0) is None   # separating
    assert onset_time([0, 0], [1, 0], [4, 3], [0, 0], 1.0, 1.0) is None    # miss


@pytest.mark.parametrize("closure, fn", [("cd", cd_normal_constants), ("mp", mp_normal_constants)])
def test_constants_are_the_wall_closures_with_the_reduced_mass(closure, fn):
    law = _law(closure)
    v0n, v0t = 7.0, 3.0
    c = law.constants(M_A, M_B, D_A, D_B, v0n, v0t)
    m = M_A * M_B / (M_A + M_B)
    t_col = math.pi * 0.1 * D_A / v0n           # Eq. 54 with the smaller diameter
    assert c["t_col"] == pytest.approx(t_col, rel=1e-15)
    k_n, eta_n = fn(m, t_col, 0.3)
    assert c["k_n"] == pytest.approx(float(k_n), rel=1e-15)
    assert c["eta_n"] == pytest.approx(float(eta_n), rel=1e-15)
    psi_t, k_t, eta_t = tangential_constants(m, c["duration"], 0.7)
    assert c["k_t"] == pytest.approx(float(k_t), rel=1e-15)
    assert c["eta_t"] == pytest.approx(float(eta_t), rel=1e-15)


def test_pair_force_at_onset_and_in_compression():
    law = _law("cd", 0.5, 0.5)
    c = {k: float(v) for k, v in law.constants(M_A, M_B, D_A, D_B, 5.0, 0.0).items()}
    n, t = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    r_on = n * 0.5 * (D_A + D_B)
    assert np.all(pair_force(c, r_on, np.zeros(2), r_on, n, t) == 0.0)
    f = pair_force(c, r_on - 1e-7 * n, np.zeros(2), r_on, n, t)   # overlapping, at rest
    assert f[0] == pytest.approx(c["k_n"] * 1e-7) and f[1] == 0.0   # pushes b away from a


@pytest.mark.parametrize("closure", ["cd", "mp"])
@pytest.mark.parametrize("offset", [0.0, 0.35, 0.9])
@pytest.mark.parametrize("steps", [0.3, 1.0, 7.5, 60.0])
@pytest.mark.parametrize("bodies", ["unequal", "equal"])
def test_exact_recovers_targets_and_momentum_at_any_step(closure, offset, steps, bodies):
    d, m = ((D_A, D_B), (M_A, M_B)) if bodies == "unequal" else ((D_A, D_A), (M_A, M_A))
    r = _collide(_law(closure, 0.3, 0.7), offset, steps=steps, d=d, m=m)
    assert abs(r.e_n - 0.3) < 1e-14
    if offset > 0:
        assert abs(r.e_t - 0.7) < 1e-14
    p0 = m[0] * np.array([SPEED, 0.0])
    p1 = m[0] * r.v_a + m[1] * r.v_b
    assert np.max(np.abs(p1 - p0)) <= 4e-16 * np.max(np.abs(p0))
    ke0 = 0.5 * m[0] * SPEED**2
    ke1 = 0.5 * m[0] * r.v_a @ r.v_a + 0.5 * m[1] * r.v_b @ r.v_b
    mstar = m[0] * m[1] / (m[0] + m[1])
    lost = 0.5 * mstar * (r.v0n**2 * (1 - 0.3**2) + r.v0t**2 * (1 - 0.7**2))
    assert (ke0 - ke1) == pytest.approx(lost, rel=1e-12)
    assert (r.work_normal + r.work_tangential) == pytest.approx(lost, rel=1e-13)


def test_exact_result_does_not_depend_on_the_step():
    law = _law("mp", 0.2, 0.5)
    out = [_collide(law, 0.6, steps=s) for s in (0.25, 3.0, 60.0)]
    for r in out[1:]:
        np.testing.assert_allclose(r.v_a, out[0].v_a, rtol=0, atol=1e-14 * SPEED)
        np.testing.assert_allclose(r.v_b, out[0].v_b, rtol=0, atol=1e-14 * SPEED)
        assert r.t_end == pytest.approx(out[0].t_end, rel=1e-13)


@pytest.mark.parametrize("rule", ["elastic", "general"])
def test_overlap_limit_is_per_pair_and_of_the_smaller_diameter(rule):
    e = 1.0 if rule == "elastic" else 0.3
    r = _collide(_law("mp", e, e, overlap_rule=rule), 0.5)
    assert r.max_overlap == pytest.approx(0.1 * D_A, rel=1e-13)


@pytest.mark.parametrize("law", [_law("cd", 0.3, 0.7), _law("mp", 0.05, 0.2),
                                 PairContactLaw(tangential="coulomb", friction=0.3)],
                         ids=["cd", "mp-low-e", "coulomb"])
@pytest.mark.parametrize("offset", [0.0, 0.4, 0.9])
def test_exact_agrees_with_an_integration_of_both_bodies(law, offset):
    xa, va, xb, vb = head_on_setup(D_A, D_B, SPEED, offset)
    r = binary_collision(xa, va, xb, vb, D_A, D_B, M_A, M_B, law, "exact", 5.0)
    ref = reference_collision(xa, va, xb, vb, D_A, D_B, M_A, M_B, law)
    assert r.e_n == pytest.approx(ref.e_n, abs=1e-10)
    if offset > 0:
        assert r.e_t == pytest.approx(ref.e_t, abs=1e-10)
    np.testing.assert_allclose(r.v_b, ref.v_b, rtol=0, atol=1e-10 * SPEED)
    assert r.t_end - r.t_onset == pytest.approx(ref.contact_time, rel=1e-10)
    assert r.max_overlap == pytest.approx(ref.max_overlap, rel=1e-6)


def test_coulomb_closed_form_slides_and_sticks():
    law = PairContactLaw(tangential="coulomb", friction=0.3)
    glancing = _collide(law, 0.9)
    assert 0.0 < glancing.e_t < 1.0
    assert glancing.e_t == pytest.approx(glancing.e_t_target, abs=1e-14)
    # undamped normal: int |F_n| dt = 2 m* v0n, so e_T = 1 - 2 mu v0n / v0t
    elastic = PairContactLaw(restitution=ConstantRestitution(1.0, 1.0), tangential="coulomb",
                             friction=0.1)
    r = _collide(elastic, 0.9)
    assert r.e_t == pytest.approx(1 - 2 * 0.1 * r.v0n / r.v0t, abs=1e-14)
    stuck = _collide(law, 0.2)          # friction stops the sliding within the contact
    assert stuck.e_t_target == 0.0 and abs(stuck.e_t) < 1e-14
    free = _collide(PairContactLaw(tangential="coulomb", friction=0.0), 0.5)
    assert free.e_t == pytest.approx(1.0, abs=1e-14)
    assert float(coulomb_restitution(3.0, 0.0, 1.0, 2.0, 0.3)) == 1.0


@pytest.mark.parametrize("integrator", ["paper", "verlet"])
def test_substepped_forms_converge_and_conserve_momentum(integrator):
    law = _law("cd", 0.5, 0.8)
    coarse = _collide(law, 0.5, integrator, 7.5)
    fine = _collide(law, 0.5, integrator, 120.0)
    assert abs(fine.e_n - 0.5) < abs(coarse.e_n - 0.5)
    # first order for paper (e_N ~ e (1 + 2.6 / N), config.PAPER_GAIN_COEFF), verlet closer
    assert abs(fine.e_n - 0.5) < (0.5 * PAPER_GAIN_COEFF / 120 if integrator == "paper" else 1e-3)
    p1 = M_A * fine.v_a + M_B * fine.v_b
    assert np.max(np.abs(p1 - [M_A * SPEED, 0.0])) <= 4e-16 * M_A * SPEED


def test_refusals():
    xa, va, xb, vb = head_on_setup(D_A, D_B, SPEED, 0.5)
    with pytest.raises(InputError, match="approaching"):
        binary_collision(xa, -va, xb, vb, D_A, D_B, M_A, M_B)
    with pytest.raises(InputError, match="integrator"):
        binary_collision(xa, va, xb, vb, D_A, D_B, M_A, M_B,
                         PairContactLaw(tangential="coulomb", friction=0.2), "verlet", 60)
    with pytest.raises(InputError, match="tangential"):
        PairContactLaw(tangential="sticky")
    with pytest.raises(InputError, match="friction"):
        PairContactLaw(friction=-0.1)
    with pytest.raises(InputError, match="offset"):
        head_on_setup(D_A, D_B, SPEED, 1.0)
    with pytest.raises(InputError, match="mass_b"):
        binary_collision(xa, va, xb, vb, D_A, D_B, M_A, 0.0)


def test_verify_check_binary_collisions_passes():
    from particle_erosion.verification import CHECKS, binary_collision_sweep

    assert "binary-collisions" in CHECKS
    w = binary_collision_sweep((0.0, 0.6), (0.5, 60.0), reference_every=8)
    assert w["e_n"] <= 1e-13 and w["e_t"] <= 1e-13
    assert w["momentum"] <= 1e-15 and w["energy"] <= 1e-13 and w["step"] <= 1e-13
    assert w["reference"] <= 1e-10 and w["references"] >= 10


# -- the [collisions] section of a case file ---------------------------------------------------
def _case(**injection):
    import tomllib

    from particle_erosion.cases import case_path

    data = tomllib.loads(case_path("periodic_box").read_text())
    data["injection"].pop("parcel_rate")
    data["injection"].update(injection)
    return data


def test_collisions_section_defaults_and_choices():
    from particle_erosion.config import load_run_config_from_dict

    cfg = load_run_config_from_dict(_case())
    c = cfg.collisions
    assert (c.enabled, c.closure, c.restitution, c.tangential) == (False, "mp", "0.9",
                                                                   "spring-dashpot")
    assert c.friction_coefficient is None and c.max_overlap_fraction == 0.1
    cfg = load_run_config_from_dict(_case(), ["collisions.tangential=coulomb",
                                              "collisions.friction_coefficient=0.3",
                                              "collisions.restitution=0.5,0.7",
                                              "collisions.closure=cd"])
    assert cfg.collisions.friction_coefficient == 0.3


@pytest.mark.parametrize(("sets", "needle"), [
    (["collisions.restitution=1.5"], "collisions.restitution: 1.5"),
    (["collisions.restitution=grant-tabakof"], "collisions.restitution: 'grant-tabakof'"),
    (["collisions.restitution={angle_deg=[0, 90], e_n=[0.5, 1.2], e_t=[0.9, 0.9]}"],
     "collisions.restitution"),
    (["collisions.tangential=coulomb"], "friction_coefficient: needed"),
    (["collisions.friction_coefficient=0.2"], "only with tangential = 'coulomb'"),
    (["collisions.max_overlap_fraction=0.7"], "collisions.max_overlap_fraction"),
    (["collisions.closure=hertz"], "collisions.closure"),
    (["collisions.closing_speed=-1"], "collisions.closing_speed: -1 is not allowed"),
    (["collisions.closing_speed=inf"], "collisions.closing_speed"),
    (["collisions.closing_speed=fast"], "collisions.closing_speed: 'fast'"),
    (["collisions.enabled=true", "injection.parcel_rate=1e12"], "injection: a parcel weight of"),
])
def test_collisions_section_refusals(sets, needle):
    from particle_erosion.config import load_run_config_from_dict

    with pytest.raises(InputError) as err:
        load_run_config_from_dict(_case(), sets)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_collisions_without_walls_are_accepted():
    from particle_erosion.config import load_run_config_from_dict

    cfg = load_run_config_from_dict(_case(), ["collisions.enabled=true", "walls=[]"])
    assert cfg.collisions.enabled and cfg.walls == []


@pytest.mark.parametrize("kind", ["wall", "symmetry"])
def test_collisions_with_wall_and_symmetry_sides_are_accepted(kind):
    from particle_erosion.config import load_run_config_from_dict

    cfg = load_run_config_from_dict(_case(), ["collisions.enabled=true", "walls=[]",
                                              f"domain.top={kind}", f"domain.bottom={kind}"])
    assert cfg.domain.top == kind and cfg.domain.bottom == kind


def test_pair_targets_take_what_the_wall_targets_take_and_coulomb_runs_in_the_engine(tmp_path):
    from particle_erosion.config import RestitutionTableConfig, load_run_config_from_dict
    from particle_erosion.restitution import TableRestitution, parse_restitution

    on = ["collisions.enabled=true", "walls=[]"]
    cfg = load_run_config_from_dict(_case(), [*on, "collisions.tangential=coulomb",
                                              "collisions.friction_coefficient=0.3"])
    assert cfg.collisions.tangential == "coulomb"
    cfg = load_run_config_from_dict(_case(), [*on, "collisions.restitution=grant-tabakoff"])
    assert cfg.collisions.restitution == "grant-tabakoff"
    inline = "{angle_deg=[0, 45, 90], e_n=[0.9, 0.7, 0.5], e_t=[0.95, 0.8, 0.6]}"
    cfg = load_run_config_from_dict(_case(), [*on, f"collisions.restitution={inline}"])
    assert isinstance(cfg.collisions.restitution, RestitutionTableConfig)
    (tmp_path / "pairs.csv").write_text("angle_deg,e_n,e_t\n0,0.9,0.95\n90,0.5,0.6\n")
    cfg = load_run_config_from_dict(_case(), [*on, "collisions.restitution=table:pairs.csv"],
                                    base_dir=tmp_path)
    model = parse_restitution(cfg.collisions.restitution, "collisions.restitution")
    assert isinstance(model, TableRestitution)
    assert model.targets(np.radians(90.0)) == pytest.approx((0.5, 0.6), rel=1e-15)


def test_collisions_with_walls_are_accepted():
    from particle_erosion.config import load_run_config_from_dict

    cfg = load_run_config_from_dict(_case(), ["collisions.enabled=true"])
    assert cfg.collisions.enabled and len(cfg.walls) == 1


def test_parcel_weight_is_checked_before_the_engine_refusal(capsys):
    from particle_erosion.cli import main

    assert main(["run", "periodic_box", "--set", "collisions.enabled=true"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "injection" in err and "9.00877" in err
    assert "weight of 9.00877" in err and "Traceback" not in err
