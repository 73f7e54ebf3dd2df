"""Machine-readable outputs: ``summary.json`` of a run, ``--json`` of ``models``, ``compare``
and ``sweep``, CSV files with one header line whose names carry the units, HDF5 datasets with a
``units`` attribute, the erosion rates per element (kg/m^2/s and mm/year at the case's mass
flow rate), and the headline erosion from a model that applies to the case's materials.

Small cascade runs (60 parcels) keep it fast.
"""

from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from particle_erosion.cli import main
from particle_erosion.compare import ELEMENTS_FILE, TOTALS_FILE, compare_run
from particle_erosion.erosion.catalogue import HEADLINE_ORDER, headline_model
from particle_erosion.erosion.evaluate import applicability
from particle_erosion.erosion.materials import PARTICLES, TARGETS
from particle_erosion.sweep import CSV_FILE
from particle_erosion.units import SECONDS_PER_YEAR
from particle_erosion.validation import tables_summary
from particle_erosion.validation import write_csv as write_validation_csv

PARCELS = "injection.parcels=60"
STEEL = ["--set", "erosion.target=carbon-steel-1018", "--set", "erosion.target_density=7870"]


def _run(out, *extra: str) -> None:
    rc = main(["run", "cascade", "--set", PARCELS, "--quiet", "--no-figures", "--out", str(out),
               *extra])
    assert rc == 0


@pytest.fixture(scope="module")
def alu_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("alu")
    _run(out)
    return out


@pytest.fixture(scope="module")
def steel_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("steel")
    _run(out, *STEEL)
    return out


def _strict_json(text: str):
    """JSON with no NaN or Infinity (which plain JSON does not allow)."""
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def _h5(path, group):
    with h5py.File(path, "r") as f:
        return {k: v[()] for k, v in f[group].items()}, dict(f[group].attrs)


# --- summary.json -------------------------------------------------------------------------------

def test_summary_json_of_a_run(alu_run):
    """summary.json: the ledger, the exposure, the impacts, the headline and per-model totals,
    per wall/side rows and warnings, all from the same data as run.h5 and summary.txt."""
    s = _strict_json((alu_run / "summary.json").read_text())
    for key in ("case", "status", "steps", "time_s", "ledger_parcels", "exposure", "impacts",
                "headline", "models", "walls", "warnings", "errors", "not_applicable"):
        assert key in s, key
    assert s["case"] == "cascade" and s["status"] == "complete"
    led, _ = _h5(alu_run / "run.h5", "ledger")
    lp = s["ledger_parcels"]
    assert lp["injected"] == led["injected"][-1] == 60
    assert lp["injected"] == lp["active"] + lp["exited"] + lp["deposited"] + lp["error"]
    assert sum(lp["exited_by_boundary"].values()) == lp["exited"]
    ev, _ = _h5(alu_run / "run.h5", "events")
    inj = _h5(alu_run / "run.h5", "injection")[1]
    exp = s["exposure"]
    assert exp["particles_kg"] == pytest.approx(inj["injected_mass_kg"], rel=1e-12, abs=0)
    assert exp["mass_flow_rate_kg_s"] == inj["mass_flow_rate"]
    assert exp["time_s"] == pytest.approx(exp["particles_kg"] / exp["mass_flow_rate_kg_s"],
                                          rel=1e-12, abs=0)
    assert s["impacts"]["parcels"] == ev["element"].size > 0
    assert s["impacts"]["particles"] == pytest.approx(ev["weight"].sum(), rel=1e-12, abs=0)
    head = s["headline"]
    assert head["model"] == "work" and head["passed_over"] == {}
    assert head["erosion_kg"] == pytest.approx(np.nansum(ev["erosion"]), rel=1e-12, abs=0)
    assert head["erosion_kg_per_kg_particles"] == pytest.approx(
        head["erosion_kg"] / exp["particles_kg"], rel=1e-12, abs=0)
    assert set(s["models"]) == set(applicability()) and s["not_applicable"] == {}
    c = compare_run(alu_run)
    for name, m in s["models"].items():
        assert m["erosion_kg"] == pytest.approx(c.element_kg[name].sum(), rel=1e-12, abs=0), name
    assert sum(r["erosion_kg"] for r in s["walls"]) == pytest.approx(head["erosion_kg"],
                                                                      rel=1e-12, abs=0)
    assert sum(r["impacts"] for r in s["walls"]) == s["impacts"]["parcels"]
    assert s["warnings"] == [] and s["errors"] == []


def test_summary_text_states_the_exposure_and_the_largest_rate(alu_run):
    """summary.txt's first lines: the headline model, its largest rate, and the exposure the
    run stands for at the case's mass flow rate."""
    s = json.loads((alu_run / "summary.json").read_text())
    lines = (alu_run / "summary.txt").read_text().splitlines()
    assert lines[1].startswith("erosion (work model)")
    assert f"{s['headline']['max_recession_rate_mm_per_year']:.4e} mm/year" in lines[1]
    assert f"{s['headline']['max_erosion_rate_kg_per_m2_s']:.4e} kg/m^2/s" in lines[1]
    assert (f"this run stands for {s['exposure']['time_s']:.4e} s of the case's "
            f"{s['exposure']['mass_flow_rate_kg_s']:g} kg/s") in lines[2]


def test_summary_text_is_the_json_formatted(alu_run):
    """summary.txt is format_summary of summary.json's data (wall time aside): the same numbers;
    its warnings and errors at the end."""
    from particle_erosion.runner import format_summary

    s = json.loads((alu_run / "summary.json").read_text())
    text = (alu_run / "summary.txt").read_text().rstrip("\n")
    assert format_summary(s) == text
    s["warnings"], s["errors"] = ["w1"], ["e1"]
    assert format_summary(s).splitlines()[-2:] == ["WARNING: w1", "ERROR: e1"]


def test_summary_json_without_rates_is_plain_json(tmp_path):
    """Before any particle is injected there is no exposure, so no rate: null in summary.json
    (never NaN, which JSON does not allow), a warning, and the text says so."""
    from particle_erosion.config import load_run_config
    from particle_erosion.io.jsonout import dumps
    from particle_erosion.runner import format_summary, summary_data
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("cascade", [PARCELS])
    data = summary_data(Simulation(cfg), 0.0, "not started")
    s = _strict_json(dumps(data))
    assert s["exposure"]["particles_kg"] == 0.0 and s["exposure"]["time_s"] is None
    assert s["headline"]["max_erosion_rate_kg_per_m2_s"] is None
    assert s["headline"]["largest_rate_at"] is None
    assert any("no rates" in w for w in s["warnings"])
    assert "no rate (no particle injected)" in format_summary(data).splitlines()[1]


def test_summary_of_a_run_without_erosion_names_no_element(tmp_path):
    """Stopped after one step (particles in, no impact yet): rates 0, no element named."""
    _run(tmp_path, "--max-steps", "1")
    s = _strict_json((tmp_path / "summary.json").read_text())
    assert s["status"] == "stopped at max_steps" and s["impacts"]["parcels"] == 0
    assert s["exposure"]["time_s"] > 0.0 and s["headline"]["largest_rate_at"] is None
    assert "no erosion" in (tmp_path / "summary.txt").read_text().splitlines()[1]


# --- the headline from a model that applies -----------------------------------------------------

def test_headline_model_order():
    """The work model on Grant & Tabakoff's pair; on a target it does not fit, the first model of
    the stated order that applies; every preset pair has one."""
    assert headline_model(TARGETS["aluminium-2024-t3"], PARTICLES["quartz-sand"]) == ("work", {})
    name, skipped = headline_model(TARGETS["carbon-steel-1018"], PARTICLES["quartz-sand"])
    assert name == "oka" and list(skipped) == ["work", "grant-tabakoff"]
    for t in TARGETS.values():
        for p in PARTICLES.values():
            name, skipped = headline_model(t, p)
            ok = applicability(t, p)
            assert ok[name] is None and all(ok[n] is not None for n in skipped)
            assert list(skipped) == list(HEADLINE_ORDER[:HEADLINE_ORDER.index(name)])


def test_headline_on_carbon_steel_is_a_model_that_applies(steel_run):
    """On carbon steel the work model does not apply: the headline of summary.txt, summary.json
    and the element table of run.h5 is Oka's, the model named, equal to compare's Oka total."""
    s = _strict_json((steel_run / "summary.json").read_text())
    head = s["headline"]
    assert head["model"] == "oka"
    assert set(head["passed_over"]) == {"work", "grant-tabakoff"}
    assert "work" not in s["models"] and "work" in s["not_applicable"]
    c = compare_run(steel_run)
    assert "work" in c.not_applicable
    assert head["erosion_kg"] == pytest.approx(c.element_kg["oka"].sum(), rel=1e-12, abs=0)
    el, attrs = _h5(steel_run / "run.h5", "elements")
    assert attrs["headline_model"] == "oka"
    np.testing.assert_allclose(el["erosion_kg"], el["erosion_kg_oka"], rtol=1e-12, atol=0)
    ev, _ = _h5(steel_run / "run.h5", "events")
    assert not np.isclose(el["erosion_kg"].sum(), np.nansum(ev["erosion"]), rtol=1e-6, atol=0)
    line = (steel_run / "summary.txt").read_text().splitlines()[1]
    assert line.startswith("erosion (oka model; work, grant-tabakoff not applicable")
    assert f"{head['erosion_kg'] * 1e6:.4e} mg" in line


# --- rates per element --------------------------------------------------------------------------

def test_rates_per_element(alu_run):
    """Erosion rate (kg/m^2/s per unit span) and recession rate (mm/year) per element at the
    case's mass flow rate, in run.h5, walls.vtp and summary.json; the largest mm/year equals
    compare's, computed through units.depth_rate_mm_per_year."""
    el, attrs = _h5(alu_run / "run.h5", "elements")
    walls, _ = _h5(alu_run / "run.h5", "walls")
    s = json.loads((alu_run / "summary.json").read_text())
    exposure = s["exposure"]["time_s"]
    assert attrs["exposure_s"] == pytest.approx(exposure, rel=1e-12, abs=0)
    area = walls["length"] * s["materials"]["span_m"]
    rate = el["erosion_kg"] / area / exposure
    np.testing.assert_allclose(el["erosion_rate_kg_per_m2_s"], rate, rtol=1e-12, atol=0)
    rho = s["materials"]["target_density_kg_m3"]
    np.testing.assert_allclose(el["recession_rate_m_s"], rate / rho, rtol=1e-12, atol=0)
    np.testing.assert_allclose(el["recession_rate_mm_per_year"],
                               rate / rho * SECONDS_PER_YEAR * 1e3, rtol=1e-12, atol=0)
    np.testing.assert_allclose(el["recession_rate_m_s"] * exposure, el["depth_m"], rtol=1e-12,
                               atol=0)
    head = s["headline"]
    assert head["max_erosion_rate_kg_per_m2_s"] == pytest.approx(rate.max(), rel=1e-12, abs=0)
    assert head["largest_rate_at"]["element"] == int(np.argmax(rate))
    c = compare_run(alu_run)
    total = next(r for r in c.totals if r["model"] == "work" and r["wall"] == "all")
    assert head["max_recession_rate_mm_per_year"] == pytest.approx(
        total["max_rate_mm_per_year"], rel=1e-12, abs=0)
    assert total["max_erosion_rate_kg_per_m2_s"] == pytest.approx(rate.max(), rel=1e-12, abs=0)
    piece = ET.parse(alu_run / "walls.vtp").getroot().find("PolyData/Piece")
    arrays = {a.attrib["Name"]: np.array(a.text.split(), dtype=float)
              for a in piece.find("CellData")}
    np.testing.assert_allclose(arrays["erosion_rate_kg_per_m2_s"], rate, rtol=1e-12, atol=0)
    np.testing.assert_allclose(arrays["recession_rate_mm_per_year"],
                               el["recession_rate_mm_per_year"], rtol=1e-12, atol=0)


# --- HDF5 units ---------------------------------------------------------------------------------

def test_every_hdf5_dataset_has_units(alu_run):
    """Every numeric dataset of the events, elements, particles, walls, ledger and trajectories
    carries a non-empty ``units`` attribute (SI; "1" for dimensionless)."""
    seen = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and obj.dtype.kind in "biuf":
            seen[name] = obj.attrs.get("units")

    with h5py.File(alu_run / "run.h5", "r") as f:
        for group in ("events", "elements", "particles", "walls", "ledger", "trajectories"):
            f[group].visititems(lambda n, o, g=group: visit(f"{g}/{n}", o))
    assert len(seen) > 60
    missing = [n for n, u in seen.items() if not isinstance(u, str) or not u]
    assert missing == []
    expected = {"events/speed": "m/s", "events/angle": "rad", "events/work_normal": "J",
                "events/mass": "kg", "events/weight": "1", "events/element": "1",
                "elements/erosion_kg": "kg", "elements/recession_rate_m_s": "m/s",
                "elements/erosion_rate_kg_per_m2_s": "kg/(m^2 s)", "elements/impacts": "1",
                "particles/x": "m", "particles/v": "m/s", "particles/mass": "kg",
                "particles/t_inject": "s", "walls/length": "m", "ledger/time": "s",
                "trajectories/xy": "m"}
    assert {k: seen[k] for k in expected} == expected


# --- CSV files ----------------------------------------------------------------------------------

UNIT_TOKENS = ("_mg", "_um", "_mm", "_kg", "_m_s", "_deg", "_pct", "_per_year", "_s")
"""Endings or parts of a column name that name its unit."""

DIMENSIONLESS_COLUMNS = {"impacts", "impacts_left_out", "element", "normalised"}


def check_csv(path, text_columns: set[str]) -> dict[str, np.ndarray]:
    """One header line, no comment lines, every row as long as the header, every column but
    ``text_columns`` numeric (what ``pandas.read_csv(path)`` needs with no options); the
    numeric columns as arrays."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    assert body, path
    assert not header[0].startswith("#") and len(set(header)) == len(header), header
    assert all(len(r) == len(header) for r in body), path
    assert not any(r and r[0].lstrip().startswith("#") for r in body), path
    out = {}
    for j, name in enumerate(header):
        if name in text_columns:
            continue
        out[name] = np.array([math.nan if r[j] == "" else float(r[j]) for r in body])
    table = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert table.size == len(body)
    return out


def _named_with_units(names) -> list[str]:
    return [n for n in names if n not in DIMENSIONLESS_COLUMNS
            and not any(tok in n for tok in UNIT_TOKENS)]


def test_compare_csv_files_read_with_no_options(alu_run, tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", str(alu_run), "--no-figures", "--out", str(out)]) == 0
    totals = check_csv(out / TOTALS_FILE, {"model", "wall", "side"})
    assert _named_with_units(totals) == []
    assert "max_erosion_rate_kg_per_m2_s" in totals
    elements = check_csv(out / ELEMENTS_FILE, {"wall", "side"})
    assert _named_with_units(elements) == []
    c = compare_run(alu_run)
    np.testing.assert_allclose(elements["erosion_rate_kg_per_m2_s_finnie"],
                               c.rate_kg_per_m2_s("finnie"), rtol=1e-5, atol=0)
    assert "recession_rate_mm_per_year_oka" in elements


def test_compare_csv_of_carbon_steel_has_no_comments(steel_run, tmp_path):
    """What the comment lines said (the models that do not apply) is in compare.json."""
    out = tmp_path / "cmp"
    assert main(["compare", str(steel_run), "--no-figures", "--out", str(out)]) == 0
    check_csv(out / TOTALS_FILE, {"model", "wall", "side"})
    data = _strict_json((out / "compare.json").read_text())
    assert "work" in data["not_applicable"] and data["headline_model"] == "oka"


def test_sweep_csv_reads_with_no_options(tmp_path):
    out = tmp_path / "sw"
    assert main(["sweep", "--angles", "30,90", "--speeds", "100", "--target",
                 "carbon-steel-1018", "--no-figures", "--out", str(out)]) == 0
    cols = check_csv(out / CSV_FILE, {"model"})
    assert _named_with_units(cols) == []
    np.testing.assert_array_equal(np.unique(cols["angle_deg"]), [30.0, 90.0])


def test_validation_csv_writer(tmp_path):
    """The reproduce tables: one header line, missing values as empty fields."""
    path = write_validation_csv(tmp_path / "t.csv", ["plate_angle_deg", "closure", "exact_mg"],
                                [[20.0, "mp", 1.5e-9], [45.0, "cd", None]])
    cols = check_csv(path, {"closure"})
    np.testing.assert_array_equal(cols["plate_angle_deg"], [20.0, 45.0])
    assert cols["exact_mg"][0] == 1.5e-9 and math.isnan(cols["exact_mg"][1])


def test_reproduce_summary_of_the_tables():
    """reproduce's summary.json: per table the file, the rows and each error column's largest
    magnitude (None where a column has no value)."""
    tables = {"table1": (["target", "paper_e_n", "paper_error_pct", "exact_error_pct"],
                         [[0.5, 0.49, -2.0, None], [0.9, 0.91, 1.5, None]])}
    assert tables_summary(tables) == {"table1": {
        "file": "table1.csv", "rows": 2,
        "max_abs_error_pct": {"paper_error_pct": 2.0, "exact_error_pct": None}}}


# --- --json of models, compare and sweep --------------------------------------------------------

def test_models_json(capsys):
    assert main(["models", "--json"]) == 0
    data = _strict_json(capsys.readouterr().out)
    assert list(data["headline_order"]) == list(HEADLINE_ORDER)
    assert set(data["models"]) == set(applicability())
    steel = data["applicable_per_target"]["carbon-steel-1018"]
    assert steel["headline"] == "oka" and "work" in steel["not_applicable"]
    assert data["applicable_per_target"]["aluminium-2024-t3"]["headline"] == "work"
    assert data["targets"]["carbon-steel-1018"]["density_kg_m3"] == 7870.0


def test_compare_json(steel_run, capsys, tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", str(steel_run), "--json", "--no-figures", "--out", str(out)]) == 0
    data = _strict_json(capsys.readouterr().out)
    assert data == {**_strict_json((out / "compare.json").read_text()),
                    "outputs": data["outputs"]}
    assert "work" not in data["totals"] and "oka" in data["totals"]
    s = json.loads((steel_run / "summary.json").read_text())
    assert data["totals"]["oka"]["erosion_kg"] == pytest.approx(s["headline"]["erosion_kg"],
                                                                rel=1e-5, abs=0)
    assert data["exposure"]["time_s"] == pytest.approx(s["exposure"]["time_s"], rel=1e-12, abs=0)


def test_sweep_json(capsys, tmp_path):
    out = tmp_path / "sw"
    assert main(["sweep", "--angles", "30,90", "--speeds", "100", "--json", "--no-figures",
                 "--out", str(out)]) == 0
    data = _strict_json(capsys.readouterr().out)
    assert data["angles_deg"] == [30.0, 90.0] and data["speeds_m_s"] == [100.0]
    work = data["models"]["work"]
    assert np.shape(work["erosion_kg_per_kg"]) == (1, 2)
    with open(out / CSV_FILE) as fh:
        rows = [r for r in csv.DictReader(fh) if r["model"] == "work"]
    assert [float(r["erosion_mg_per_kg"]) for r in rows] == pytest.approx(
        [v * 1e6 for v in work["erosion_kg_per_kg"][0]], rel=1e-5, abs=0)
    assert work["peaks"][0]["peak_angle_deg"] == 30.0
