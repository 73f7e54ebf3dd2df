"""The run summary of a case with particle-particle contacts: a line for the pair contacts,
and no row for the engine's stand-in wall of a case without walls."""

from __future__ import annotations

from particle_erosion.geometry.case_walls import OUT_OF_REACH_WALL
from particle_erosion.runner import format_summary, summary_data
from tests.test_engine_pairs import RHO, _binary_in_engine


def test_summary_counts_the_pair_contacts_and_hides_the_stand_in_wall():
    sim, *_ = _binary_in_engine(0.25, 20e-6, 20e-6, RHO, 0.3, 0.9, 0.9)
    data = summary_data(sim, 1.0, "complete")
    temp = data["pair_contacts"].pop("granular_temperature_J")
    assert data["pair_contacts"] == {"contacts": 1, "sub_stepped": 0, "dropped": 0}
    assert temp["end"] > 0.0
    assert all(row["wall"] != OUT_OF_REACH_WALL for row in data["walls"])
    text = format_summary(data)
    assert "pair contacts: 1 (0 sub-stepped" in text
    assert OUT_OF_REACH_WALL not in text and "max depth" not in text


def test_summary_of_a_run_without_collisions_has_no_pair_line():
    from particle_erosion.config import load_run_config
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("cascade", ["injection.parcels=5"])
    sim = Simulation(cfg)
    sim.run(max_steps=3)
    data = summary_data(sim, 1.0, "stopped at max_steps")
    assert data["pair_contacts"] is None
    text = format_summary(data)
    assert "pair contacts" not in text and "max depth (um)" in text
