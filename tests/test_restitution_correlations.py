"""Rebound correlations selectable by name: Forder et al. (1998), a user's table (CSV or
inline), Grant & Tabakoff and constants; the guard against targets leaving (0, 1]; their use from
``particle-erosion impact --restitution`` and from a case file's ``contact.restitution``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from particle_erosion.cli import main
from particle_erosion.config import load_run_config
from particle_erosion.contact.model import ContactModel
from particle_erosion.errors import InputError
from particle_erosion.restitution import (
    ConstantRestitution,
    ForderRestitution,
    GrantTabakoffRestitution,
    TableRestitution,
    parse_restitution,
    read_restitution_table,
)

PLATE = "tests/cases/plate.toml"


def test_forder_by_hand():
    """e_N = 0.988 - 0.78 b + 0.19 b^2 - 0.024 b^3 + 0.027 b^4, e_T = 1 - 0.78 b + 0.84 b^2
    - 0.21 b^3 + 0.028 b^4 - 0.022 b^5 at b = 0.5 rad: 0.988 - 0.39 + 0.0475 - 0.003 + 0.0016875
    and 1 - 0.39 + 0.21 - 0.02625 + 0.00175 - 0.0006875."""
    b = 0.5
    e_n = 0.988 - 0.78 * b + 0.19 * b**2 - 0.024 * b**3 + 0.027 * b**4
    e_t = 1 - 0.78 * b + 0.84 * b**2 - 0.21 * b**3 + 0.028 * b**4 - 0.022 * b**5
    assert (e_n, e_t) == pytest.approx((0.6441875, 0.7948125), rel=1e-12)
    got = ForderRestitution().targets(b)
    assert (float(got[0]), float(got[1])) == pytest.approx((e_n, e_t), rel=1e-14)
    en0, et0 = ForderRestitution().targets(0.0)
    assert (float(en0), float(et0)) == (0.988, 1.0)
    en90, _ = ForderRestitution().targets(math.pi / 2)
    assert float(en90) == pytest.approx(0.30294, abs=1e-5)


def test_table_interpolates_linearly_and_holds_the_ends():
    t = TableRestitution((10.0, 40.0, 90.0), (0.9, 0.6, 0.3), (0.95, 0.8, 0.85))
    e_n, e_t = t.targets(np.radians([0.0, 10.0, 25.0, 65.0, 90.0]))
    np.testing.assert_allclose(e_n, [0.9, 0.9, 0.75, 0.45, 0.3], rtol=1e-13)
    np.testing.assert_allclose(e_t, [0.95, 0.95, 0.875, 0.825, 0.85], rtol=1e-13)


def test_table_from_csv_file(tmp_path):
    f = tmp_path / "rebound.csv"
    f.write_text("# sand on steel\nangle_deg,e_n,e_t\n0,0.9,0.95\n90,0.5,0.7\n")
    t = read_restitution_table(f)
    assert t.angle_deg == (0.0, 90.0) and t.source == "rebound.csv"
    assert parse_restitution(f"table:{f}") == t
    assert float(t.targets(math.pi / 4)[0]) == pytest.approx(0.7)


@pytest.mark.parametrize(("text", "field_part", "allowed_part"), [
    ("angle_deg,e_n\n0,0.9\n", "--restitution", "header"),
    ("angle_deg,e_n,e_t\n0,0.9,x\n", "row 2", "numbers"),
    ("angle_deg,e_n,e_t\n0,0.9\n", "row 2", "three values"),
    ("angle_deg,e_n,e_t\n40,0.9,0.9\n20,0.8,0.8\n", "angle_deg", "increasing"),
    ("angle_deg,e_n,e_t\n0,0.9,0.9\n60,0.8,0.0\n", "e_T at impact angle 60.00 deg", "(0, 1]"),
    ("angle_deg,e_n,e_t\n0,1.1,0.9\n60,0.8,0.7\n", "e_N at impact angle 0.00 deg", "(0, 1]"),
])
def test_bad_tables_name_the_row_or_angle(tmp_path, text, field_part, allowed_part):
    """A table leaving (0, 1] is refused, naming the angle; bad files name the row."""
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(InputError) as err:
        parse_restitution(f"table:{f}")
    assert field_part in err.value.field and allowed_part in err.value.allowed


def test_parse_names_and_constants():
    assert isinstance(parse_restitution("forder"), ForderRestitution)
    assert isinstance(parse_restitution(" grant-tabakoff "), GrantTabakoffRestitution)
    assert parse_restitution("0.5,0.7") == ConstantRestitution(0.5, 0.7)
    inline = parse_restitution({"angle_deg": [0, 90], "e_n": [0.9, 0.5], "e_t": [0.9, 0.8]})
    assert isinstance(inline, TableRestitution)
    with pytest.raises(InputError) as err:
        parse_restitution("fordr")
    assert "forder" in err.value.allowed
    with pytest.raises(InputError):
        parse_restitution("table:/no/such/file.csv")


def test_runtime_guard_names_the_angle():
    """ContactModel refuses a target outside (0, 1] at the impact angle it occurs at."""
    class Leaky:
        name = "leaky"

        def targets(self, beta):
            b = np.asarray(beta, dtype=float)
            return 1.2 - b, np.full_like(b, 0.8)

    with pytest.raises(InputError) as err:
        ContactModel(restitution=Leaky()).targets(np.radians([5.0, 30.0]))
    assert "5.000 deg" in err.value.field


def run_json(capsys, *args):
    assert main(["impact", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_impact_command_takes_the_new_correlations(capsys, tmp_path):
    """--restitution forder and table:FILE set the targets the impact reports."""
    s = run_json(capsys, "--restitution", "forder", "--angle", "30")
    e_n, e_t = ForderRestitution().targets(math.radians(s["impact_angle_deg"]))
    assert s["e_n_target"] == pytest.approx(float(e_n), rel=1e-12)
    assert s["e_t_target"] == pytest.approx(float(e_t), rel=1e-12)
    assert s["restitution"] == "forder"
    f = tmp_path / "t.csv"
    f.write_text("angle_deg,e_n,e_t\n0,0.8,0.9\n90,0.4,0.9\n")
    s = run_json(capsys, "--restitution", f"table:{f}", "--angle", "45")
    assert s["e_n_target"] == pytest.approx(0.6, rel=1e-9)
    assert s["e_n"] == pytest.approx(0.6, rel=1e-6)   # the exact integrator recovers it


def test_impact_command_bad_table_is_one_line(capsys, tmp_path):
    rc = main(["impact", "--restitution", f"table:{tmp_path / 'none.csv'}"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--restitution" in err


def test_case_file_restitution_forms(tmp_path):
    """A case takes 'forder', an inline table and a table file next to the case file, which is
    stored inline in the resolved configuration."""
    cfg, _ = load_run_config(PLATE, ['contact.restitution="forder"'])
    assert cfg.contact.restitution == "forder"
    cfg, _ = load_run_config(PLATE, ["contact.restitution={angle_deg=[0, 90], e_n=[0.9, 0.5], "
                                     "e_t=[0.9, 0.8]}"])
    assert isinstance(parse_restitution(cfg.contact.restitution), TableRestitution)
    (tmp_path / "rebound.csv").write_text("angle_deg,e_n,e_t\n0,0.9,0.95\n90,0.5,0.7\n")
    case = tmp_path / "case.toml"
    case.write_text(open(PLATE).read().replace('restitution = "0.6,0.8"',
                                              'restitution = "table:rebound.csv"')
                    + '\n[erosion]\ntarget = "stainless-316"\n')
    cfg, _ = load_run_config(str(case))
    assert cfg.contact.restitution.e_n == [0.9, 0.5]
    assert "rebound.csv" not in cfg.model_dump_json() and "0.95" in cfg.model_dump_json()
    assert cfg.erosion.target_density == 8000.0
    cfg, _ = load_run_config(PLATE)          # the existing string form is unchanged
    assert cfg.contact.restitution == "0.6,0.8" and cfg.erosion.target_density == 2780.0
    assert cfg.erosion.target is None


@pytest.mark.parametrize("spec", ['"forder"', "{angle_deg=[0, 30, 90], e_n=[0.95, 0.7, 0.4], "
                                  "e_t=[0.99, 0.8, 0.7]}"])
def test_the_engine_gives_the_models_targets(spec):
    """The Numba kernels evaluate Forder's polynomials and a user's table as the restitution
    model does (``restitution.py``, NumPy): each impact's targets at its recorded angle."""
    from particle_erosion.simulation import Simulation

    cfg, path = load_run_config(PLATE, [f"contact.restitution={spec}", "injection.parcels=40"])
    sim = Simulation(cfg, path.parent)
    sim.run()
    b = sim.events.columns()
    assert len(b["e_n_target"]) > 20
    model = parse_restitution(cfg.contact.restitution)
    e_n, e_t = model.targets(np.asarray(b["angle"]))
    np.testing.assert_allclose(b["e_n_target"], e_n, rtol=1e-9)
    np.testing.assert_allclose(b["e_t_target"], e_t, rtol=1e-9)
