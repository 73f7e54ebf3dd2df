"""The built-in ``granular_gas`` case is the cooling gas of ``verify --check haff-cooling``:
``injection.kind = 'fill'`` puts its particles in the domain at time 0, none overlapping,
with Gaussian velocities, and a run of it shows the pair contacts and the cooling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from particle_erosion import granular as gr
from particle_erosion.config import load_run_config
from particle_erosion.errors import InputError
from particle_erosion.injection import plan_injection
from particle_erosion.runner import format_summary, summary_data


def _plan(overrides=()):
    cfg, _ = load_run_config("granular_gas", list(overrides))
    return cfg, plan_injection(cfg.injection, cfg.particles, cfg.run.seed, cfg.domain)


def _min_image_gaps(x, box):
    d = x[None, :, :] - x[:, None, :]
    d -= box * np.floor(d / box + 0.5)
    r = np.sqrt((d ** 2).sum(axis=-1))
    return r[np.triu_indices(x.shape[0], k=1)]


def test_the_fill_puts_every_particle_in_the_box_at_time_zero_apart():
    cfg, plan = _plan()
    n, d, box = 400, 20e-6, 1e-3
    assert plan.count == n and np.all(plan.time == 0.0) and plan.weight == 1.0
    assert np.all((plan.position > 0.5 * d) & (plan.position < box - 0.5 * d))
    assert _min_image_gaps(plan.position, box).min() > d
    m = plan.mass
    assert np.abs((m[:, None] * plan.velocity).sum(axis=0)).max() <= 1e-12 * m[0] * n
    rms = math.sqrt((plan.velocity ** 2).sum(axis=1).mean() / 2.0)
    assert rms == pytest.approx(cfg.injection.rms_speed, rel=1e-14)
    # the velocities are Gaussian, not one velocity for all
    assert plan.velocity[:, 0].std() == pytest.approx(1.0, rel=0.1)
    assert np.unique(plan.velocity[:, 1]).size == n


def test_the_fill_is_drawn_from_the_seed():
    _, a = _plan()
    _, b = _plan()
    _, c = _plan(["run.seed=2"])
    assert np.array_equal(a.position, b.position) and np.array_equal(a.velocity, b.velocity)
    assert not np.array_equal(a.position, c.position)


def test_a_rectangle_with_open_sides_keeps_the_disks_inside():
    _, plan = _plan(["domain.x=[0.0, 2e-3]", "domain.left=outlet", "domain.right=outlet",
                     "injection.parcels=333", "injection.rms_speed=0.0"])
    x = plan.position
    assert plan.count == 333 and np.all(plan.velocity == 0.0)
    assert x[:, 0].min() > 10e-6 and x[:, 0].max() < 2e-3 - 10e-6
    d = np.sqrt(((x[None] - x[:, None]) ** 2).sum(axis=-1))
    assert d[np.triu_indices(333, k=1)].min() > 20e-6


def test_the_haff_check_starts_from_the_case_gas():
    cfg, plan = _plan(["run.seed=3"])
    sim = gr.filled_simulation(cfg)
    x, v = gr.granular_gas_state(400, 1e-3, 20e-6, 1.0, seed=3)
    assert np.array_equal(sim.p.x, plan.position) and np.array_equal(sim.p.x, x)
    assert np.array_equal(sim.p.v, v)


def test_a_run_of_the_case_collides_and_cools():
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("granular_gas", ["run.end_time=2e-4"])
    sim = Simulation(cfg)
    sim.run()
    data = summary_data(sim, 1.0, "complete")
    pc = data["pair_contacts"]
    assert pc["contacts"] > 100
    t = pc["granular_temperature_J"]
    assert t["start"] == pytest.approx(gr.granular_temperature(sim.plan.velocity, sim.p.mass))
    assert 0.5 < t["end"] / t["start"] < 0.95
    text = format_summary(data)
    assert "granular temperature" in text and "T / T0 = 0." in text
    assert "injection.kind = 'fill'" in text and "no particle injected" not in text


@pytest.mark.parametrize("sets, words", [
    (["injection.position=[0.0, 0.0]"], ["injection.position", "[0.0, 0.0]", "fill"]),
    (["injection.mass_flow_rate=1.0"], ["injection.mass_flow_rate", "not used"]),
    (["injection.kind=line"], ["injection.position", "needed with injection.kind = 'line'"]),
    (["injection.kind=spray"], ["injection.kind", "'line' or 'fill'"]),
    (["injection.rms_speed=-1"], ["injection.rms_speed", "-1"]),
])
def test_bad_fill_keys_are_named(sets, words):
    with pytest.raises(InputError) as err:
        load_run_config("granular_gas", sets)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_a_fill_without_its_speed_or_too_dense_is_refused():
    from particle_erosion.config import CaseConfig

    cfg, _ = load_run_config("granular_gas")
    data = cfg.model_dump()
    data["injection"] = {"kind": "fill", "parcels": 10}
    with pytest.raises(ValueError, match="injection.rms_speed: needed"):
        CaseConfig.model_validate(data)
    with pytest.raises(InputError, match="injection.parcels: 3000 .*do not fit"):
        _plan(["injection.parcels=3000"])


def test_a_line_case_refuses_rms_speed():
    with pytest.raises(InputError, match="injection.rms_speed: 1.0 m/s is used only"):
        load_run_config("cascade", ["injection.rms_speed=1.0"])


def test_a_filled_run_file_has_no_mass_flow_for_compare(tmp_path):
    import h5py

    from particle_erosion.cli import main
    from particle_erosion.compare import compare_run, summary_text

    out = tmp_path / "gas"
    assert main(["run", "granular_gas", "--out", str(out), "--quiet", "--no-figures", "--set",
                 "injection.parcels=30", "--set", "run.end_time=2e-5"]) == 0
    with h5py.File(out / "run.h5", "r") as f:
        assert math.isnan(f["injection"].attrs["mass_flow_rate"])
    text = summary_text(compare_run(out))
    assert "kg/s" not in text.splitlines()[0]


def test_a_fill_case_survives_its_model_dump():
    from particle_erosion.config import CaseConfig

    cfg, _ = load_run_config("granular_gas")
    assert CaseConfig.model_validate(cfg.model_dump()) == cfg
