"""Issue 14, defects 5, 6, 7 and 9: erosion never lost, the injector across the inlet, the
comparison integrators' step limits, and the restitution columns against the onset normal.

Small cases (the plate of tests/cases, the cascade with 50-200 parcels) keep it fast.
"""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from particle_erosion.cli import main
from particle_erosion.config import (
    PAPER_MIN_STEPS_PER_CONTACT,
    VERLET_MIN_STEPS_PER_CONTACT,
    CaseError,
    energy_gain_limit,
    load_run_config,
)
from particle_erosion.contact.model import ContactModel
from particle_erosion.erosion.grant_tabakoff import K3, grant_tabakoff_erosion
from particle_erosion.erosion.maps import element_erosion
from particle_erosion.erosion.work_model import work_erosion
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, simulate_impact
from particle_erosion.injection import plan_injection
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.runner import summary_data
from particle_erosion.simulation import Simulation
from particle_erosion.units import FEET_PER_METRE

PLATE = Path(__file__).parent / "cases" / "plate.toml"
"""50 um quartz onto a 45-degree plate in vacuum, 8 parcels."""

OBLIQUE_30_DEG = "injection.velocity=[65.99,38.1]"
"""The cascade's 76.2 m/s injection turned 30 degrees upward."""


# -- defect 5: erosion never silently lost --------------------------------------------------------
def test_work_model_is_finite_at_target_e1():
    """A target e = 1 (no dissipation): the closure 0/0 takes its limit, the correlation's own
    erosion, finite (it was NaN)."""
    model = ContactModel(restitution=ConstantRestitution(1.0, 1.0))
    result = simulate_impact(ImpactSetup(model=model, angle_deg=30.0, gas=vacuum()))
    ev = result.event
    eps = work_erosion(ev)
    assert np.isfinite(eps)
    assert eps == pytest.approx(float(grant_tabakoff_erosion(ev.mass, ev.impact_speed,
                                                             ev.impact_angle)), rel=1e-12)


def test_run_with_target_e1_erodes_and_sums():
    """A run with targets e = 1: every event's erosion finite and > 0, and the summary's work
    total is their sum (it was 0 mg, the NaN summed as nothing, with no warning)."""
    cfg, _ = load_run_config(PLATE, ['contact.restitution="1.0"'])
    sim = Simulation(cfg)
    sim.run()
    ev = sim.events.columns()
    assert len(sim.events) >= 4
    assert np.all(np.isfinite(ev["erosion"])) and np.all(ev["erosion"] > 0.0)
    data = summary_data(sim, 0.0, "complete")
    assert data["models"]["work"]["erosion_kg"] == pytest.approx(ev["erosion"].sum(), rel=1e-12)
    assert data["models"]["work"]["impacts_left_out"] == 0


def test_fast_oblique_impacts_keep_the_normal_term_and_are_counted():
    """Above 190.5 m/s of normal speed (400 m/s onto the 45-degree plate: 283 m/s) the normal
    term K3 V_n^4 is kept, the tangential one (R_T < 0) left out, and each such impact counted
    in the summary's warnings (the erosion was NaN and dropped)."""
    cfg, _ = load_run_config(PLATE, ["injection.velocity=[400.0,0.0]"])
    sim = Simulation(cfg)
    sim.run()
    ev = sim.events.columns()
    n = len(sim.events)
    assert n >= 4
    v0n = -(ev["vx_in"] * ev["nx"] + ev["vy_in"] * ev["ny"])
    assert np.all(v0n > 190.5)
    normal = ev["weight"] * ev["mass"] * K3 * (v0n * FEET_PER_METRE) ** 4
    np.testing.assert_allclose(ev["erosion"], normal, rtol=1e-9, atol=0)
    assert sim.state.out_of_range == n
    data = summary_data(sim, 0.0, "complete")
    assert any(f"{n} oblique impact(s)" in w and "190.5" in w for w in data["warnings"])
    for name in ("work", "grant-tabakoff", "grant-tabakoff-original"):
        assert data["models"][name]["impacts_left_out"] == 0
        assert np.isfinite(data["models"][name]["erosion_kg"])
    assert data["models"]["grant-tabakoff"]["erosion_kg"] == pytest.approx(
        normal.sum(), rel=1e-9)


def test_normal_impact_beyond_the_range_has_its_erosion(capsys):
    """At 90 degrees the correlation has no tangential term: 500 m/s is not refused, and the
    erosion is K3 V^4 m (it was refused as out of range)."""
    assert main(["impact", "--speed", "500", "--angle", "90", "--json"]) == 0
    import json

    s = json.loads(capsys.readouterr().out)
    v_ft = s["impact_speed_m_s"] * FEET_PER_METRE
    expected_mg = 1e6 * s["particle_mass_kg"] * K3 * v_ft**4
    assert s["erosion_predicted_mg"] == pytest.approx(expected_mg, rel=1e-12)
    assert s["erosion_mg"] == pytest.approx(expected_mg, rel=1e-9)


def test_element_totals_count_what_they_leave_out():
    """A non-finite event erosion adds nothing to its element and is counted there (it was
    np.nan_to_num'ed away)."""
    ev = {"element": np.array([0, 0, 1, 2]), "weight": np.ones(4),
          "erosion": np.array([1e-9, np.nan, 2e-9, np.inf]),
          "angle": np.full(4, 0.5), "speed": np.full(4, 50.0)}
    el = element_erosion(ev, 3, np.full(3, 1e-5), 2780.0, 1.0, 1e-6, 1e-6)
    np.testing.assert_array_equal(el["erosion_kg"], [1e-9, 2e-9, 0.0])
    np.testing.assert_array_equal(el["impacts_left_out"], [1, 0, 1])


def test_summary_warns_of_a_model_leaving_impacts_out():
    """Every model's left-out impacts appear in summary.json's counts and its warnings."""
    cfg, _ = load_run_config(PLATE, [])
    sim = Simulation(cfg)
    sim.run()
    from particle_erosion.runner import elements_of

    el = elements_of(sim)
    assert int(el["impacts_left_out_finnie"].sum()) == 0
    el["impacts_left_out_finnie"] = el["impacts_left_out_finnie"].copy()
    el["impacts_left_out_finnie"][0] += 2
    data = summary_data(sim, 0.0, "complete", el)
    assert data["models"]["finnie"]["impacts_left_out"] == 2
    assert any(w.startswith("2 impact(s) with no finite finnie erosion")
               for w in data["warnings"])


# -- defect 6: the injector across the inlet ------------------------------------------------------
@pytest.mark.parametrize("fraction", [0.1, 0.5, 20.0])
def test_oblique_injection_loses_no_parcel(fraction):
    """A 30-degree injection in the cascade: the injector stays the vertical inlet line, every
    parcel starts in the domain, and none leaves by the inlet without a bounce, at any step
    (the line was perpendicular to the velocity, half outside: 49 % lost)."""
    cfg, _ = load_run_config("cascade", [OBLIQUE_30_DEG, "injection.parcels=50",
                                         f"run.diameter_fraction_per_step={fraction}"])
    sim = Simulation(cfg)
    x0, y0, y1 = cfg.domain.x[0], cfg.domain.y[0], cfg.domain.y[1]
    pos = sim.plan.position
    assert np.all(pos[:, 0] == x0)
    assert np.all((pos[:, 1] >= y0) & (pos[:, 1] <= y1))
    sim.run()
    p = sim.p
    led = sim.ledger()
    assert led.injected == 50 and led.error == 0
    left = np.flatnonzero(p.exit_side == 0)   # SIDES[0] is the left side, the inlet
    assert np.all(p.impacts[left] > 0), p.impacts[left]


def test_horizontal_injection_is_laid_as_before():
    """The default cascade's horizontal velocity gives the same vertical line as the old rule
    ``(-v_y, v_x) / |v|``, bit for bit (its events are unchanged)."""
    cfg, _ = load_run_config("cascade", ["injection.parcels=300"])
    plan = plan_injection(cfg.injection, cfg.particles, cfg.run.seed)
    inj = cfg.injection
    rng = np.random.default_rng(cfg.run.seed)
    vel = np.asarray(inj.velocity, dtype=float)
    along = np.array([-vel[1], vel[0]]) / float(np.hypot(*vel))
    offsets = (rng.random(inj.parcels) - 0.5) * inj.width
    old = np.asarray(inj.position)[None, :] + offsets[:, None] * along[None, :]
    np.testing.assert_array_equal(plan.position, old)


def test_injector_orientation_key():
    """``perpendicular`` keeps the old rule (refused where it leaves the domain, naming the
    key); ``horizontal`` and ``vertical`` lay the line as named."""
    with pytest.raises(CaseError, match="injection.orientation"):
        load_run_config("cascade", [OBLIQUE_30_DEG, 'injection.orientation="perpendicular"'])
    cfg, _ = load_run_config(PLATE, ["injection.position=[0.0,1.0e-3]",
                                     "injection.velocity=[10.0,-76.2]",
                                     'injection.orientation="horizontal"'])
    plan = plan_injection(cfg.injection, cfg.particles, cfg.run.seed)
    assert np.all(plan.position[:, 1] == 1.0e-3)
    cfg, _ = load_run_config(PLATE, ["injection.velocity=[10.0,-76.2]",
                                     'injection.orientation="vertical"'])
    plan = plan_injection(cfg.injection, cfg.particles, cfg.run.seed)
    assert np.all(plan.position[:, 0] == cfg.injection.position[0])


# -- defect 7: the comparison integrators' step limits --------------------------------------------
def _rebound(integrator: str, steps: float, e: float, angle: float, closure: str = "cd"):
    model = ContactModel(closure=closure, restitution=ConstantRestitution(e, e))
    s = simulate_impact(ImpactSetup(model=model, angle_deg=angle, integrator=integrator,
                                    steps_per_contact=steps)).summary()
    return s["e_n"], s["rebound_speed_m_s"] / s["impact_speed_m_s"]


def test_the_limits_are_where_the_integrators_gain():
    """Just below each refusal limit the flat plate rebounds faster than it hits; at the limit
    it does not, for the targets it was measured with (the constants' docstrings)."""
    e_n, _ = _rebound("paper", 2.5, 0.1, 20.0)
    assert e_n > 3.0
    for angle in (10.0, 20.0, 45.0, 90.0):
        assert _rebound("paper", PAPER_MIN_STEPS_PER_CONTACT, 0.1, angle)[0] < 1.0
    e_n, _ = _rebound("verlet", 2.0, 0.9, 20.0)
    assert e_n > 1.1
    for e in (0.5, 0.9, 0.95):
        for angle in (5.0, 20.0, 45.0, 90.0):
            e_n, ratio = _rebound("verlet", VERLET_MIN_STEPS_PER_CONTACT, e, angle)
            assert e_n < 1.0 and ratio < 1.0, (e, angle)


@pytest.mark.parametrize(("e", "gains_at"), [(0.5, 5.0), (0.8, 10.0), (0.9, 20.0)])
def test_paper_warning_limit_covers_the_gain(e, gains_at):
    """The paper scheme gains energy (e_N > 1) at a step count below its warning limit, and
    not at the limit (5-90 deg, MP and CD)."""
    limit = energy_gain_limit("paper", e)
    assert gains_at < limit
    cases = [(a, c) for a in (5.0, 20.0, 45.0, 60.0, 90.0) for c in ("mp", "cd")]
    assert max(_rebound("paper", gains_at, e, a, c)[0] for a, c in cases) > 1.0
    assert max(_rebound("paper", math.ceil(limit), e, a, c)[0] for a, c in cases) <= 1.0


@pytest.mark.parametrize(("integrator", "steps", "limit"), [
    ("paper", "1", "3"), ("paper", "2.9", "3"), ("verlet", "2", "2.5"), ("verlet", "1", "2.5")])
def test_impact_refuses_unstable_steps(capsys, integrator, steps, limit):
    """One line, exit 2, naming the option, the value and the measured limit."""
    assert main(["impact", "--integrator", integrator, "--steps-per-contact", steps]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "--steps-per-contact" in err and f"{float(steps)!r}" in err
    assert f">= {limit}" in err and integrator in err


def test_impact_warns_below_the_gain_limit(capsys):
    """Paper at 10 steps with a target of 0.9 runs, with a warning on stderr (its e_N is
    above the target's 1 / 0.9 - 1 margin)."""
    assert main(["impact", "--integrator", "paper", "--steps-per-contact", "10",
                 "--restitution", "0.9", "--angle", "30", "--json"]) == 0
    out = capsys.readouterr()
    assert "warning" in out.err and "--steps-per-contact" in out.err
    import json

    assert json.loads(out.out)["e_n"] > 1.0
    assert main(["impact", "--integrator", "verlet", "--steps-per-contact", "30"]) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize(("integrator", "steps", "limit"), [("paper", 2, "3"),
                                                            ("verlet", 2, "2.5")])
def test_case_file_refuses_unstable_steps(integrator, steps, limit):
    with pytest.raises(CaseError) as info:
        load_run_config(PLATE, [f'contact.integrator="{integrator}"',
                                f"contact.steps_per_contact={steps}"])
    msg = str(info.value)
    assert "contact.steps_per_contact" in msg and f">= {limit}" in msg and integrator in msg
    assert len(msg.splitlines()) == 1


def test_case_file_warns_in_the_summary():
    """Verlet at 5 steps per contact runs; its summary warns (the limit, 10, from the zigzag)."""
    cfg, _ = load_run_config(PLATE, ['contact.integrator="verlet"',
                                     "contact.steps_per_contact=5"])
    data = summary_data(Simulation(cfg), 0.0, "not started")
    assert any(w.startswith("contact.steps_per_contact: the verlet integrator")
               for w in data["warnings"])
    cfg, _ = load_run_config(PLATE, [])
    assert not any("steps_per_contact" in w
                   for w in summary_data(Simulation(cfg), 0.0, "not started")["warnings"])


# -- defect 9: restitution columns against the onset normal ---------------------------------------
def test_restitution_columns_are_against_the_onset_normal(tmp_path):
    """Small cascade: run.h5 names e_n and e_t for what they are, the columns obey the
    documented formulas (docs/events.md), some vertex events have e_n < 0 or e_t > 1, and the
    speed ratio |v_out| / |v_in| never exceeds 1."""
    out = tmp_path / "run"
    assert main(["run", "cascade", "--set", "injection.parcels=200", "--quiet",
                 "--no-figures", "--out", str(out)]) == 0
    with h5py.File(out / "run.h5", "r") as f:
        ev = {k: v[()] for k, v in f["events"].items()}
        attrs = {k: dict(f["events"][k].attrs) for k in ("e_n", "e_t")}
    for name in ("e_n", "e_t"):
        assert attrs[name]["normal"] == "onset"
        assert "against the onset normal" in attrs[name]["description"]
        assert "definition" in attrs[name]
    v_in = np.stack([ev["vx_in"], ev["vy_in"]], axis=1)
    v_out = np.stack([ev["vx_out"], ev["vy_out"]], axis=1)
    n = np.stack([ev["nx"], ev["ny"]], axis=1)
    vn = np.sum(v_in * n, axis=1)
    np.testing.assert_allclose(ev["e_n"], np.sum(v_out * n, axis=1) / -vn, rtol=1e-12, atol=0)
    vt = v_in - vn[:, None] * n
    vt_mag = np.linalg.norm(vt, axis=1)
    oblique = np.isfinite(ev["e_t"])
    t = vt[oblique] / vt_mag[oblique, None]
    np.testing.assert_allclose(ev["e_t"][oblique],
                               np.sum(v_out[oblique] * t, axis=1) / vt_mag[oblique],
                               rtol=1e-9, atol=1e-12)
    assert np.count_nonzero(ev["e_n"] < 0.0) + np.count_nonzero(ev["e_t"][oblique] > 1.0) > 0
    speed_ratio = np.linalg.norm(v_out, axis=1) / np.linalg.norm(v_in, axis=1)
    assert np.all(speed_ratio <= 1.0), speed_ratio.max()
