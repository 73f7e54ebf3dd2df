"""The `dense-jet` case and `particle-erosion loading-sweep` (issue 15: the shielding effect).

Small runs only (40 particles a run): the loading formula by hand, the built-in case found by
its hyphenated name, the sweep with collisions off on two loadings (no particle touches
another, so each particle erodes the same and the erosion per kg cannot depend on the
loading), and the one-line errors of bad options and of a setting the engine refuses.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from particle_erosion.cases import case_path, list_cases
from particle_erosion.cli import main
from particle_erosion.config import load_run_config
from particle_erosion.errors import InputError
from particle_erosion.injection import plan_injection
from particle_erosion.loading_sweep import (
    CSV_FILE,
    FIGURE_FILE,
    JSON_FILE,
    jet_loading,
    mass_flow_rate_for_loading,
    overlap_free_loading,
    parse_collisions,
    parse_loadings,
    ringed,
    run_loading_sweep,
)
from tests.test_run_cli import one_line_error

SMALL = ["injection.parcels=40"]


def test_dense_jet_is_a_built_in_case_by_either_name():
    assert "dense_jet" in list_cases()
    assert case_path("dense-jet") == case_path("dense_jet")
    cfg, path = load_run_config("dense-jet")
    assert path.name == "dense_jet.toml"
    assert cfg.collisions.enabled is False
    assert cfg.injection.parcel_rate is None   # one particle per parcel
    assert [w.name for w in cfg.walls] == ["plate"]


def test_loading_formula_by_hand():
    """phi = 3 mdot / (2 rho d w U): the case's 5.3e-5 kg/s of 100 um quartz (2650 kg/m^3)
    in a 1 mm jet at 30 m/s covers 1 % of the jet's plane."""
    cfg, _ = load_run_config("dense_jet")
    by_hand = 2.0 / 3.0 * 0.01 * 2650.0 * 100e-6 * 1e-3 * 30.0
    assert mass_flow_rate_for_loading(0.01, cfg) == pytest.approx(by_hand, rel=1e-14)
    assert jet_loading(cfg) == pytest.approx(0.01, rel=1e-12)
    # the same fraction from the particles counted: N (pi d^2 / 4) / (w U)
    n_per_s = cfg.injection.mass_flow_rate / (2650.0 * math.pi / 6.0 * 100e-6**3)
    assert n_per_s * math.pi / 4.0 * 100e-6**2 / (1e-3 * 30.0) == pytest.approx(0.01, rel=1e-12)


def test_loading_formula_takes_the_velocity_across_the_injector():
    """An oblique jet sweeps w |U_n|: at 60 deg from the injector's normal, half the speed."""
    cfg, _ = load_run_config("dense_jet", ["injection.velocity=[15.0, 25.980762113533157]",
                                           "injection.orientation='vertical'"])
    normal, _ = load_run_config("dense_jet", ["injection.velocity=[15.0, 0.0]"])
    assert mass_flow_rate_for_loading(0.02, cfg) == pytest.approx(
        mass_flow_rate_for_loading(0.02, normal), rel=1e-12)


def _closest_start(phi: float) -> float:
    """Smallest distance (m) between a particle at its injection and any particle injected
    before it (flown straight at the injection velocity), 400 particles of the case."""
    base, _ = load_run_config("dense_jet")
    cfg, _ = load_run_config("dense_jet", [
        f"injection.mass_flow_rate={mass_flow_rate_for_loading(phi, base)!r}"])
    plan = plan_injection(cfg.injection, cfg.particles, cfg.run.seed)
    t, x, v = plan.time, plan.position, plan.velocity
    gaps = [np.min(np.hypot(*(x[i] - x[:i] - v[:i] * (t[i] - t[:i])[:, None]).T))
            for i in range(1, t.size)]
    return float(np.min(gaps))


def test_overlap_free_loading_by_hand_and_from_the_injection():
    """pi d / (4 w) = 0.0785 for 100 um in 1 mm: at it no particle starts closer than one
    diameter to another; at 1.5 times it some do."""
    cfg, _ = load_run_config("dense_jet")
    assert overlap_free_loading(cfg) == pytest.approx(math.pi * 100e-6 / 4e-3, rel=1e-14)
    limit = overlap_free_loading(cfg)
    assert _closest_start(limit) >= 100e-6 * (1.0 - 1e-9)
    assert _closest_start(1.5 * limit) < 0.8 * 100e-6


def test_sweep_with_collisions_off_on_two_loadings(tmp_path, capsys):
    """No pair contacts with collisions off: every particle strikes the plate once at the
    same speed, so the erosion per kg is the same at both loadings, and the CSV, JSON and the
    figure hold both runs."""
    rc = main(["loading-sweep", "--loadings", "0.03,0.01", "--collisions", "off",
               "--set", SMALL[0], "--out", str(tmp_path), "--json"])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    data = json.loads(captured.out)
    runs = data["runs"]
    assert [r["loading"] for r in runs] == [0.01, 0.03]
    assert [r["collisions"] for r in runs] == ["off", "off"]
    assert "[2/2] loading 0.03, collisions off" in captured.err
    for r in runs:
        assert r["status"] == "complete"
        assert r["wall_impacts"] == 40 and r["particles_reached_wall"] == 40
        assert r["pair_contacts"] == 0 and r["particles_in_error"] == 0
        assert r["exited_right"] == 0   # behind the plate
        assert r["exited_left"] + r["exited_bottom"] + r["exited_top"] == 40
        assert r["erosion_kg"] > 0.0
        assert r["erosion_per_kg_reached"] == pytest.approx(r["erosion_per_kg_injected"],
                                                            rel=1e-12)
        assert 25.0 < r["mean_first_impact_speed_m_s"] < 30.0   # drag in still air
    assert runs[1]["mass_flow_rate_kg_s"] == pytest.approx(3.0 * runs[0]["mass_flow_rate_kg_s"])
    assert runs[1]["erosion_per_kg_injected"] == pytest.approx(
        runs[0]["erosion_per_kg_injected"], rel=1e-12)
    # the denser jet injects the same particles in a third of the time
    assert runs[1]["simulated_time_s"] < runs[0]["simulated_time_s"]
    with (tmp_path / CSV_FILE).open() as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["loading"]) for r in rows] == [0.01, 0.03]
    assert float(rows[0]["erosion_per_kg_injected"]) == pytest.approx(
        runs[0]["erosion_per_kg_injected"], rel=1e-5)
    assert json.loads((tmp_path / JSON_FILE).read_text())["runs"] == runs
    assert (tmp_path / FIGURE_FILE).stat().st_size > 10_000
    assert (tmp_path / "runs" / "phi_0.01_off" / "run.h5").is_file()


@pytest.mark.parametrize(("text", "ok"), [
    ("0.1,0.001", (0.001, 0.1)), ("0.5", (0.5,)),
    ("0", None), ("0.6", None), ("-0.1", None), ("abc", None), ("", None), ("nan", None),
    ("0.01,0.01", None)])
def test_parse_loadings(text, ok):
    if ok is None:
        with pytest.raises(InputError, match="--loadings"):
            parse_loadings(text)
    else:
        assert parse_loadings(text) == ok


@pytest.mark.parametrize(("argv", "words"), [
    (["--loadings", "0.7"], ["--loadings", "0.7", "(0, 0.5]"]),
    (["--loadings", "dense"], ["--loadings", "dense"]),
    (["--collisions", "maybe"], ["--collisions", "maybe", "off", "on"]),
    (["--collisions", "on,on"], ["--collisions", "each once"]),
    (["--case", "no_such_case"], ["CASE", "no_such_case", "dense_jet"]),
    (["--set", "injection.parcels=0"], ["injection.parcels", "0"]),
    (["--set", "particles.diameter={distribution='lognormal', median=1e-4, sigma=0.3}",
      "--collisions", "off"], ["particles.diameter", "constant"]),
])
def test_bad_options_are_one_line(capsys, tmp_path, argv, words):
    line = one_line_error(capsys, ["loading-sweep", *argv, "--out", str(tmp_path / "x")])
    for w in words:
        assert w in line, line
    assert not (tmp_path / "x").exists()


def test_collisions_on_above_the_overlap_free_loading_is_one_line(capsys, tmp_path):
    line = one_line_error(capsys, ["loading-sweep", "--loadings", "0.01,0.1", "--collisions",
                                   "on", "--out", str(tmp_path / "x")])
    assert "--loadings: 0.1 is not allowed" in line and "at most 0.07854" in line
    assert "injection.width" in line
    assert not (tmp_path / "x").exists()


def test_a_refused_setting_stops_the_sweep_before_any_run(capsys, tmp_path):
    """With collisions on, a parcel weight other than one is refused: the sweep says so in
    one line naming --collisions and the case's reason, and runs nothing (not even the
    collisions-off runs that come first)."""
    line = one_line_error(capsys, [
        "loading-sweep", "--loadings", "0.01", "--collisions", "off,on", "--set", SMALL[0],
        "--set", "injection.parcel_rate=1e3", "--out", str(tmp_path / "x")])
    assert "--collisions: 'on' is not allowed" in line
    assert "injection.parcel_rate" in line and "one particle per parcel" in line
    assert not (tmp_path / "x").exists()


def test_parse_collisions():
    assert parse_collisions("off,on") == ("off", "on")
    assert parse_collisions("on") == ("on",)
    with pytest.raises(InputError, match="--collisions"):
        parse_collisions("")


def test_run_loading_sweep_from_python(tmp_path):
    res = run_loading_sweep("dense_jet", [0.02], ["off"], SMALL, tmp_path)
    (run,) = res.runs
    assert run.parcels == 40 and run.wall_impacts_per_particle == 1.0
    assert res.diameter_m == pytest.approx(100e-6) and res.speed_m_s == 30.0


def test_a_particle_struck_toward_the_plate_does_not_pass_through_it():
    """A (20 um) 0.5 um above contact with the plate y = 0, B coming down onto it at 10 m/s:
    A must hit the plate and stay above it, and the kinetic energy must not grow (the pair
    contact has e = 0.9, the plate's e_N = 0.6). Failed with w7's a794542 (A passed through
    the plate and the energy grew 3.2-fold); passes with its wall members and late onsets
    opened at the onset they missed (b769222, 922c984)."""
    from tests.test_engine_pairs_walls import D, _plate, _run

    y_a = D / 2 + 0.5e-6
    x = np.array([[0.0, y_a], [0.0, y_a + D + 1e-6]])
    v = np.array([[0.0, 0.5], [0.0, -10.0]])
    sim = _run(_plate(True, parcels=2), x, v, 60e-6)
    energy = float(np.sum(v**2)), float(np.sum(sim.p.v**2))   # equal masses
    assert energy[1] <= energy[0]
    assert 0 in sim.events.columns()["particle"]
    assert sim.p.x[0, 1] > 0.0


def test_sweep_with_collisions_on_counts_the_pair_contacts_of_the_run(tmp_path):
    """Collisions on (walls with pairs, w7): the row counts the run's own /pair_events rows
    and the engine's counts of approximate contacts; particles rebounding from the plate meet
    the incoming jet, so a 3 % jet has pair contacts."""
    import h5py

    res = run_loading_sweep("dense_jet", [0.03], ["off", "on"], SMALL, tmp_path)
    off, on = res.runs
    assert (off.collisions, on.collisions) == ("off", "on")
    assert off.pair_contacts == 0 and on.pair_contacts > 0
    with h5py.File(tmp_path / "runs" / "phi_0.03_on" / "run.h5", "r") as f:
        g = f["pair_events"]
        assert on.pair_contacts == len(g["particle_a"])
        assert on.pair_late_onsets == int(g.attrs["late_onsets"])
        assert on.pair_near_wall == int(g.attrs["near_wall"])
        assert on.max_pair_overlap_m == float(np.max(g["max_overlap"][()])) > 0.0
        assert on.wall_impacts_e_n_above_1 == int(np.sum(f["events"]["e_n"][()] > 1.0))
    assert off.max_pair_overlap_m == 0.0 and off.wall_impacts_e_n_above_1 == 0
    assert on.exited_left + on.exited_right + on.exited_bottom + on.exited_top == 40


def test_counts_per_particle_are_per_real_particle(tmp_path):
    """With collisions off a parcel may stand for several particles: the impacts per
    particle stay one (each real particle strikes the plate once)."""
    (run,) = run_loading_sweep("dense_jet", [0.01], ["off"],
                               [*SMALL, "injection.parcel_rate=1e4"], tmp_path).runs
    real_rate = run.mass_flow_rate_kg_s / (2650.0 * math.pi / 6.0 * 100e-6**3)   # 38 197 1/s
    assert run.particles_injected == pytest.approx(40 * real_rate / 1e4, rel=1e-12)
    assert run.wall_impacts_per_particle == pytest.approx(1.0, rel=1e-9)


def test_ctrl_c_writes_the_runs_done_and_exits_130(tmp_path, capsys, monkeypatch):
    """A run that Ctrl-C stopped ends the sweep: the rows so far are written (the stopped
    one marked), the figure leaves it out, and the command exits 130."""
    import dataclasses

    from particle_erosion import api

    real = api.run_case
    calls = []

    def stopped_second(*args, **kwargs):
        result = real(*args, **kwargs)
        calls.append(1)
        return dataclasses.replace(result, status="interrupted") if len(calls) == 2 else result

    monkeypatch.setattr(api, "run_case", stopped_second)
    rc = main(["loading-sweep", "--loadings", "0.01,0.02,0.03", "--collisions", "off",
               "--set", SMALL[0], "--out", str(tmp_path), "--quiet"])
    captured = capsys.readouterr()
    assert rc == 130
    assert len(calls) == 2
    assert captured.err.strip().endswith(f"interrupted; the runs done are in {tmp_path}/")
    with (tmp_path / CSV_FILE).open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["loading"], r["status"]) for r in rows] == [("0.01", "complete"),
                                                           ("0.02", "interrupted")]
    assert json.loads((tmp_path / JSON_FILE).read_text())["interrupted"] is True


def test_the_dense_jet_closes_its_pair_contacts_from_its_jet_speed():
    cfg, _ = load_run_config("dense-jet", [])
    assert cfg.collisions.closing_speed == pytest.approx(math.hypot(*cfg.injection.velocity))


def test_the_densest_jet_keeps_its_pair_overlaps_near_the_limit_and_is_not_ringed(tmp_path):
    """200 particles at loading 0.07, collisions on: every pair contact closed from at least
    the jet's 30 m/s (``collisions.closing_speed`` of the case). Measured: largest pair
    overlap 0.113 d (limit 0.1 d); with ``collisions.closing_speed=0`` 2.36 d, ringed."""
    res = run_loading_sweep("dense_jet", [0.07], ["on"], ["injection.parcels=200"], tmp_path)
    (run,) = res.runs
    assert res.pair_overlap_limit_m == pytest.approx(0.1 * 100e-6, rel=1e-12)
    assert run.pair_contacts > 1000   # dense: 7 a particle
    assert run.max_pair_overlap_m <= 0.15 * 100e-6
    assert run.exited_right == 0 and run.particles_in_error == 0
    assert ringed(res, "on").tolist() == [False]
    soft = run_loading_sweep("dense_jet", [0.07], ["on"],
                             ["injection.parcels=200", "collisions.closing_speed=0"],
                             tmp_path / "soft")
    assert soft.runs[0].max_pair_overlap_m > 1.0 * 100e-6
    assert ringed(soft, "on").tolist() == [True]
