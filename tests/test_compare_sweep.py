"""`particle-erosion models`, `compare RUN_DIR` and `sweep`, and the erosion-rate units.

``compare`` is checked on a small cascade run (20 parcels) against the run's own records and
direct model calls; ``sweep`` against the closed forms it must reproduce on a flat plate in
vacuum (the work model equals Grant & Tabakoff's correlation there; DNV's speed exponent).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from particle_erosion.cli import main
from particle_erosion.compare import (
    ELEMENTS_FILE,
    SURFACE_FIGURE,
    TOTALS_FIGURE,
    TOTALS_FILE,
    compare_run,
    summary_text,
)
from particle_erosion.erosion import dnv, finnie
from particle_erosion.erosion.evaluate import MODELS
from particle_erosion.erosion.grant_tabakoff import erosion_per_mass
from particle_erosion.erosion.materials import ALUMINIUM_2024_T3 as AL
from particle_erosion.erosion.materials import PARTICLES, TARGETS
from particle_erosion.errors import InputError
from particle_erosion.io.hdf5 import read_run
from particle_erosion.sweep import CSV_FILE, FIGURE_FILE, parse_range, run_sweep
from particle_erosion.units import (
    SECONDS_PER_YEAR,
    depth_rate_mm_per_year,
    erosion_rate_mm_per_year,
)
from tests.test_run_cli import one_line_error

# --- units --------------------------------------------------------------------------------------

def test_erosion_rate_by_hand():
    """1e-4 kg/kg x 1 kg/m^2/s / 2780 kg/m^3 = 3.597e-8 m/s = 1135.2 mm per Julian year."""
    rate = float(erosion_rate_mm_per_year(1e-4, 1.0, 2780.0))
    assert rate == pytest.approx(1e-4 / 2780.0 * 31_557_600 * 1e3, rel=1e-14)
    assert rate == pytest.approx(1135.2, rel=1e-4)
    assert SECONDS_PER_YEAR == 31_557_600.0


def test_depth_rate_agrees_with_flux_rate():
    """A flux q on area A for T seconds erodes E q A T kg, a depth E q T / rho: the two rates
    agree."""
    e, q, rho, t = 2e-5, 0.3, 8000.0, 3600.0
    depth = e * q * t / rho
    assert float(depth_rate_mm_per_year(depth, t)) == pytest.approx(
        float(erosion_rate_mm_per_year(e, q, rho)), rel=1e-14)


@pytest.mark.parametrize(("args", "field"), [
    ((1e-4, -1.0, 2780.0), "particle mass flux"),
    ((-1e-4, 1.0, 2780.0), "erosion per kg of particles"),
    ((1e-4, 1.0, 0.0), "target density"),
])
def test_erosion_rate_bad_input(args, field):
    with pytest.raises(InputError) as err:
        erosion_rate_mm_per_year(*args)
    assert err.value.field == field


# --- models -------------------------------------------------------------------------------------

def test_models_command_lists_models_and_materials(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for name in (*MODELS, *TARGETS, *PARTICLES, "forder", "table:FILE.csv"):
        assert name in out, name
    assert "ti-6al-4v" in out and "DNV row" in out


# --- compare ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cascade_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cascade")
    rc = main(["run", "cascade", "--set", "injection.parcels=20", "--quiet", "--no-figures",
               "--out", str(out)])
    assert rc == 0
    return out


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def test_compare_cli_writes_tables_and_figures(cascade_run, capsys, tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", str(cascade_run), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "erosion_mg_per_kg" in text and "max_rate_mm_per_year" in text
    for name in (TOTALS_FILE, ELEMENTS_FILE, SURFACE_FIGURE, TOTALS_FIGURE):
        assert (out / name).stat().st_size > 0, name
    rows = _rows(out / TOTALS_FILE)
    assert set(rows[0]) == {"model", "wall", "side", "impacts", "impacts_left_out", "erosion_mg",
                            "erosion_mg_per_kg", "max_depth_um", "max_rate_mm_per_year",
                            "max_erosion_rate_kg_per_m2_s"}
    assert {r["model"] for r in rows} == set(MODELS)
    header = next(csv.reader(open(out / ELEMENTS_FILE)))
    assert "erosion_mg_finnie" in header and "depth_um_bitter" in header
    assert "surface_distance_mm" in header


def test_compare_against_the_run_and_direct_calls(cascade_run):
    """The work model's total is the run's recorded erosion; Finnie's is the sum of direct
    calls on the events; the walls' rows add up to 'all'; per kg and mm/year follow."""
    c = compare_run(cascade_run)
    run = read_run(cascade_run / "run.h5")
    ev = run["events"]
    assert c.n_events == ev["element"].size > 0
    assert c.element_kg["work"].sum() == pytest.approx(np.nansum(ev["erosion"]), rel=1e-12, abs=0.0)
    assert c.element_kg["work"].sum() == pytest.approx(run["elements"]["erosion_kg"].sum(),
                                                       rel=1e-12, abs=0.0)
    direct = ev["weight"] * finnie.finnie_erosion(ev["mass"], ev["speed"], ev["angle"],
                                                  AL.flow_stress_pa, AL.density)
    assert c.element_kg["finnie"].sum() == pytest.approx(direct.sum(), rel=1e-12, abs=0.0)
    inj = run["injection"]["attrs"]
    exposure = inj["injected_mass_kg"] / inj["mass_flow_rate"]
    for name in c.models:
        rows = [r for r in c.totals if r["model"] == name]
        whole = rows[0]
        assert (whole["wall"], whole["side"]) == ("all", "all")
        assert sum(r["erosion_mg"] for r in rows[1:]) == pytest.approx(whole["erosion_mg"],
                                                                       rel=1e-12, abs=0.0)
        assert whole["erosion_mg_per_kg"] == pytest.approx(
            whole["erosion_mg"] / inj["injected_mass_kg"], rel=1e-12, abs=0.0)
        assert whole["max_depth_um"] == pytest.approx(c.depth_m[name].max() * 1e6,
                                                      rel=1e-12, abs=0.0)
        assert whole["max_rate_mm_per_year"] == pytest.approx(
            c.depth_m[name].max() / exposure * SECONDS_PER_YEAR * 1e3, rel=1e-12, abs=0.0)
        assert all(r["erosion_mg"] >= 0.0 for r in rows)
    fams = {r["wall"] for r in c.totals}
    assert {"rotor", "stator"} <= fams


def test_compare_other_target_leaves_out_what_does_not_apply(cascade_run, tmp_path, capsys):
    assert main(["compare", str(cascade_run), "--target", "ti-6al-4v", "--out",
                 str(tmp_path), "--no-figures"]) == 0
    assert "dnv" in capsys.readouterr().out
    assert "#" not in (tmp_path / TOTALS_FILE).read_text()
    skipped = json.loads((tmp_path / "compare.json").read_text())["not_applicable"]
    assert "dnv" in skipped and "grant-tabakoff" in skipped
    assert {r["model"] for r in _rows(tmp_path / TOTALS_FILE)} == {"finnie", "oka", "ecrc",
                                                                   "archard"}
    assert not (tmp_path / SURFACE_FIGURE).exists()


def test_compare_run_without_impacts(tmp_path, capsys):
    """A run stopped before any impact compares to zeros (and still draws its figures)."""
    run = tmp_path / "empty"
    assert main(["run", "tests/cases/plate.toml", "--max-steps", "2", "--quiet", "--no-figures",
                 "--out", str(run)]) == 0
    assert main(["compare", str(run)]) == 0
    capsys.readouterr()
    rows = _rows(run / "compare" / TOTALS_FILE)
    assert rows and all(float(r["erosion_mg"]) == 0.0 for r in rows)
    assert (run / "compare" / TOTALS_FIGURE).stat().st_size > 0


def test_compare_counts_impacts_a_model_cannot_evaluate(tmp_path, capsys):
    """An impact a model gives no finite erosion for (here its angle made NaN in the run
    file) is left out of that model's totals and counted, in the table, the JSON and the
    summary: never summed as 0 in silence."""
    import h5py

    run = tmp_path / "plate"
    assert main(["run", "tests/cases/plate.toml", "--quiet", "--no-figures",
                 "--out", str(run)]) == 0
    before = compare_run(run)
    n = before.n_events
    assert n >= 2 and all(int(c.sum()) == 0 for c in before.left_out.values())
    with h5py.File(run / "run.h5", "r+") as f:
        angle = f["events/angle"][...]
        angle[0] = np.nan
        f["events/angle"][...] = angle
    after = compare_run(run)
    summary = summary_text(after)
    for name in after.models:
        left = int(after.left_out[name].sum())
        if name == "work":  # the run's own erosion column is still finite
            assert left == 0
            continue
        assert left == 1, name
        first = float(before.element_kg[name].sum()) - float(after.element_kg[name].sum())
        assert first > 0.0 and math.isfinite(float(after.element_kg[name].sum())), name
        assert f"{name:<25}1 of {n} impacts left out" in summary
    capsys.readouterr()
    assert main(["compare", str(run), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["totals"]["finnie"]["impacts_left_out"] == 1
    assert data["totals"]["work"]["impacts_left_out"] == 0
    rows = _rows(run / "compare" / TOTALS_FILE)
    assert {r["impacts_left_out"] for r in rows if r["wall"] == "all"} == {"0", "1"}


def test_compare_bad_input_is_one_line(cascade_run, capsys, tmp_path):
    line = one_line_error(capsys, ["compare", str(tmp_path / "nothing")])
    assert "RUN_DIR" in line and "run.h5" in line
    line = one_line_error(capsys, ["compare", str(cascade_run), "--models", "finnie,okka"])
    assert "--models" in line and "'okka'" in line
    line = one_line_error(capsys, ["compare", str(cascade_run), "--particle", "pebbles"])
    assert "--particle" in line and "quartz-sand" in line


# --- sweep --------------------------------------------------------------------------------------

def test_parse_range():
    np.testing.assert_allclose(parse_range("5:90:5", "--angles", 0, 90, "deg"),
                               np.arange(5, 91, 5))
    np.testing.assert_allclose(parse_range("50, 100,150", "--speeds", 0, 1e4, "m/s"),
                               [50, 100, 150])
    np.testing.assert_allclose(parse_range("10:40:15", "--angles", 0, 90, "deg"),
                               [10, 25, 40])
    for bad in ("5:95:5", "0:90:5", "90:5:5", "5:90:0", "5:90", "a,b", "", "5-90"):
        with pytest.raises(InputError) as err:
            parse_range(bad, "--angles", 0, 90, "deg")
        assert err.value.field == "--angles" and "(0, 90]" in err.value.allowed


@pytest.fixture(scope="module")
def small_sweep():
    return run_sweep([10.0, 30.0, 45.0, 90.0], [50.0, 100.0])


def test_sweep_reproduces_the_closed_forms(small_sweep):
    """In vacuum the exact integrator makes the work model equal Grant & Tabakoff's
    correlation; DNV is K U^n F; Finnie and Archard vanish at normal impact."""
    r = small_sweep
    np.testing.assert_allclose(r.erosion["work"], r.erosion["grant-tabakoff"], rtol=1e-9)
    for i, v in enumerate(r.speeds):
        gt = erosion_per_mass(v, np.radians(r.angles_deg))
        np.testing.assert_allclose(r.erosion["grant-tabakoff"][i], gt, rtol=1e-9)
        np.testing.assert_allclose(r.erosion["dnv"][i],
                                   dnv.erosion_ratio(v, np.radians(r.angles_deg)), rtol=1e-9)
    assert r.erosion["dnv"][1, 2] / r.erosion["dnv"][0, 2] == pytest.approx(2**2.3, rel=1e-9)
    assert r.erosion["finnie"][0, -1] == 0.0 and r.erosion["archard"][0, -1] == 0.0
    assert r.erosion["archard"][0, 0] > 0.0
    for name in r.erosion:
        assert np.all(r.erosion[name] >= 0.0), name
        np.testing.assert_allclose(np.nanmax(r.normalised(name), axis=1), 1.0)


def test_sweep_cli_writes_csv_and_figure(capsys, tmp_path):
    out = tmp_path / "sw"
    assert main(["sweep", "--angles", "20,60", "--speeds", "50:100:50", "--particle",
                 "volcanic-ash", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "oka" in text and "not applicable" in text
    rows = _rows(out / CSV_FILE)
    assert set(rows[0]) == {"model", "speed_m_s", "angle_deg", "erosion_mg_per_kg",
                            "normalised"}
    models = {r["model"] for r in rows}
    assert models == {"finnie", "ecrc", "archard"}
    assert len(rows) == 3 * 2 * 2
    assert (out / FIGURE_FILE).stat().st_size > 0


@pytest.mark.parametrize(("argv", "words"), [
    (["--angles", "5:95:5"], ["--angles", "'5:95:5'"]),
    (["--speeds", "fast"], ["--speeds", "'fast'"]),
    (["--target", "steel"], ["--target", "'steel'", "stainless-316"]),
    (["--models", "finnie,bitterr"], ["--models", "'bitterr'"]),
    (["--restitution", "table:none.csv"], ["--restitution"]),
])
def test_sweep_bad_input_is_one_line(capsys, tmp_path, argv, words):
    line = one_line_error(capsys, ["sweep", *argv, "--out", str(tmp_path / "x")])
    for w in words:
        assert w in line, line
    assert not (tmp_path / "x").exists()


def test_sweep_is_fast():
    """The README sweep (18 angles x 3 speeds) simulates 54 impacts in well under a second."""
    import time

    t0 = time.perf_counter()
    r = run_sweep(np.arange(5, 91, 5), [50.0, 100.0, 150.0])
    assert time.perf_counter() - t0 < 5.0
    assert r.erosion["bitter"].shape == (3, 18)
    assert math.isclose(float(np.nanmax(r.normalised("ecrc")[0])), 1.0)


# --- the case file's [erosion] section ----------------------------------------------------------

@pytest.mark.parametrize(("sets", "words"), [
    (['erosion.target="steel"'], ["erosion.target", "'steel'", "stainless-316"]),
    (['erosion.particle="pebbles"'], ["erosion.particle", "'pebbles'", "quartz-sand"]),
    (['erosion.target="stainless-316"', "erosion.target_density=2780"],
     ["target_density", "2780", "8000"]),
    (["erosion.target={density=4000, vickers_hardness=300, brinell_hardness=280, "
      'dnv_row="steel"}'], ["erosion.target", "dnv_row", "'steel'", "ss316"]),
    (["erosion.target={density=4000, vickers_hardness=300}"],
     ["erosion.target", "brinell_hardness", "missing"]),
    (['erosion.particle={density=2000, shape="round"}'], ["erosion.particle", "shape"]),
])
def test_case_erosion_section_errors_are_one_line(capsys, tmp_path, sets, words):
    argv = ["run", "tests/cases/plate.toml", "--quiet", "--no-figures", "--out",
            str(tmp_path / "o")]
    for s in sets:
        argv += ["--set", s]
    line = one_line_error(capsys, argv)
    for w in words:
        assert w in line, line


def test_compare_uses_the_run_s_materials(tmp_path, capsys):
    """A case naming 316 steel and an inline particle: the run's depth uses 8000 kg/m^3 and
    compare evaluates the models for that pair (no Oka or DNV for a non-silica particle)."""
    run = tmp_path / "steel"
    assert main(["run", "tests/cases/plate.toml", "--quiet", "--no-figures", "--out", str(run),
                 "--set", 'erosion.target="stainless-316"', "--set",
                 'erosion.particle={name="angular grit", density=2650, shape="sharp"}']) == 0
    c = compare_run(run)
    assert c.target is TARGETS["stainless-316"]
    assert c.particle.name == "angular grit" and not c.particle.silica
    assert set(c.models) == {"finnie", "ecrc", "archard"}
    assert "oka" in c.not_applicable and "dnv" in c.not_applicable
    assert c.n_events > 0 and c.element_kg["finnie"].sum() > 0.0
    run_file = read_run(run / "run.h5")
    el = run_file["elements"]
    hit = el["erosion_kg"] > 0
    np.testing.assert_allclose(el["depth_m"][hit] * 8000.0 * run_file["walls"]["length"][hit],
                               el["erosion_kg"][hit], rtol=1e-12)
