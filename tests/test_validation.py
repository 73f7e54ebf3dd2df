"""The paper's validation suite: `reproduce` writes the tables, report and figures."""

from __future__ import annotations

import csv
import json

import pytest

from particle_erosion.cli import main
from particle_erosion.validation import load_validation_case


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "--out", str(out), "--quiet"]) == 0
    return out


def read(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_reproduce_writes_every_file(reproduced):
    """Tables 1-6 as CSV, the report and the four figures."""
    for i in range(1, 7):
        assert (reproduced / f"table{i}.csv").stat().st_size > 0
    for name in ("fig2_spring_damping", "fig4_collision_time", "restitution_vs_angle",
                 "erosion_vs_angle"):
        assert (reproduced / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (reproduced / "report.md").read_text()
    for i in range(1, 7):
        assert f"Table {i}" in report
    assert "ours, paper integrator" in report and "ours, exact" in report
    summary = json.loads((reproduced / "summary.json").read_text())
    assert sorted(summary["tables"]) == [f"table{i}" for i in range(1, 7)]
    worst = summary["tables"]["table1"]["max_abs_error_pct"]["exact_error_pct"]
    assert worst == pytest.approx(max(abs(float(r["exact_error_pct"]))
                                      for r in read(reproduced / "table1.csv")), rel=1e-9, abs=0)


def test_table1_paper_integrator_reproduces_paper(reproduced):
    """Table 1 at t_col/dt = 60: our paper integrator within 0.015 of the paper's e_N."""
    for row in read(reproduced / "table1.csv"):
        assert abs(float(row["paper_e_n"]) - float(row["published_e_n"])) < 0.015, row


def test_table6_paper_integrator_matches_paper(reproduced):
    """Table 6: the paper scheme's spurious energy gain at e = 1, close to the paper's."""
    tol = {15.0: 0.025, 30.0: 0.005, 45.0: 0.005, 60.0: 0.005}
    for row in read(reproduced / "table6.csv"):
        ratio = float(row["t_col_over_dt"])
        assert abs(float(row["paper_e_n"]) - float(row["published_e_n"])) < tol[ratio], row


def test_exact_integrator_in_air_is_close_to_targets(reproduced):
    """In stagnant air the exact integrator misses the target only by the drag during contact.

    Drag adds r/2 to the damping rate; with r about 4e3 1/s and contacts of 0.1-0.5 us this
    lowers e_N by at most 0.4 % (at e_N = 0.005, where the contact is longest), and by less
    than 0.1 % at the Grant & Tabakoff targets. The exact solution of the ODE with drag is
    tested in test_integrators.py.
    """
    for row in read(reproduced / "table1.csv"):
        assert -0.4 < float(row["exact_error_pct"]) < 0.0, row
    for row in read(reproduced / "table3.csv"):
        assert -0.1 < float(row["exact_error_pct"]) < 0.0, row


def test_table5_predicted_matches_paper(reproduced):
    """Table 5: Grant & Tabakoff at the injection speed reproduces the paper's column."""
    for row in read(reproduced / "table5.csv"):
        assert float(row["predicted_at_injection_mg"]) == pytest.approx(
            float(row["published_predicted_mg"]), rel=1e-4)
        # in air the contact forces do slightly less work (drag shares the damping)
        assert -0.1 < float(row["exact_error_pct"]) < 0.0, row


def test_case_file_rejects_unknown_keys(tmp_path):
    """The case schema forbids unknown keys."""
    from pydantic import ValidationError

    from particle_erosion.cases import load_case
    from particle_erosion.validation import ValidationCase

    data = load_case("paper_validation")
    data["particle"]["colour"] = "red"
    with pytest.raises(ValidationError, match="colour"):
        ValidationCase.model_validate(data)
    assert load_validation_case().particle.diameter == 10e-6
