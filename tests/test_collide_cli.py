"""`particle-erosion collide`: two particles fired at each other."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from particle_erosion.cli import main

KEYS = ("e_n", "e_t", "e_n_target", "e_t_target", "momentum_before", "momentum_after",
        "energy_lost_J", "contact_time_s", "max_overlap_m")


def run_json(capsys, *args):
    assert main(["collide", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_has_the_keys_and_recovers_targets(capsys):
    out = run_json(capsys, "--diameters", "10e-6,30e-6", "--densities", "2650,7800",
                   "--restitution", "0.4,0.6", "--offset", "0.7", "--closure", "cd",
                   "--steps-per-contact", "0.5")
    assert all(k in out for k in KEYS)
    assert out["e_n"] == pytest.approx(0.4, abs=1e-14)
    assert out["e_t"] == pytest.approx(0.6, abs=1e-14)
    assert (out["e_n_target"], out["e_t_target"]) == (0.4, 0.6)
    p0, p1 = np.array(out["momentum_before"]), np.array(out["momentum_after"])
    assert p0.shape == (2,) and np.max(np.abs(p1 - p0)) <= 4e-16 * np.max(np.abs(p0))
    assert out["energy_lost_J"] == pytest.approx(out["energy_lost_closed_form_J"], rel=1e-12)
    assert 0 < out["max_overlap_m"] <= 0.1 * 10e-6


def test_a_tabled_target_is_taken_at_the_impact_angle(capsys, tmp_path):
    table = tmp_path / "pairs.csv"
    table.write_text("angle_deg,e_n,e_t\n0,0.95,0.9\n45,0.7,0.8\n90,0.5,0.6\n")
    for tangential in ([], ["--tangential", "coulomb", "--friction", "0.1"]):
        out = run_json(capsys, "--restitution", f"table:{table}", "--offset", "0.5",
                       *tangential)
        beta = out["impact_angle_deg"]   # offset 0.5: 60 deg
        assert beta == pytest.approx(60.0, abs=1e-12)
        en = float(np.interp(beta, [0.0, 45.0, 90.0], [0.95, 0.7, 0.5]))
        assert abs(out["e_n"] - en) <= 1e-14 and abs(out["e_n_target"] - en) <= 1e-14
        assert abs(out["e_t"] - out["e_t_target"]) <= 1e-14
        if not tangential:
            et = float(np.interp(beta, [0.0, 45.0, 90.0], [0.9, 0.8, 0.6]))
            assert abs(out["e_t_target"] - et) <= 1e-14


def test_head_on_has_null_e_t_and_text_output(capsys):
    out = run_json(capsys, "--offset", "0")
    assert out["e_t"] is None and out["e_t_target"] is None
    assert main(["collide", "--speed", "5"]) == 0
    text = capsys.readouterr().out
    assert "e_N" in text and "momentum after" in text and "energy lost" in text


def test_coulomb_and_substepped_forms(capsys):
    coul = run_json(capsys, "--tangential", "coulomb", "--friction", "0.1", "--offset", "0.8")
    assert coul["tangential"] == "coulomb" and coul["friction"] == 0.1
    assert 0 < coul["e_t"] < 1 and coul["e_t"] == pytest.approx(coul["e_t_target"], abs=1e-14)
    paper = run_json(capsys, "--integrator", "paper", "--steps-per-contact", "30")
    assert paper["e_n"] > paper["e_n_target"]       # the paper's first-order scheme gains
    assert main(["collide", "--integrator", "paper", "--steps-per-contact", "3"]) == 0
    assert "collide: warning: --steps-per-contact" in capsys.readouterr().err
    verlet = run_json(capsys, "--integrator", "verlet", "--steps-per-contact", "60")
    assert verlet["e_n"] == pytest.approx(0.9, abs=1e-3)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--diameters", "10e-6"], "--diameters"),
        (["--diameters", "10e-6,-1"], "--diameters"),
        (["--diameters", "a,b"], "--diameters"),
        (["--densities", "2650,0"], "--densities"),
        (["--densities", "2650,2650,2650"], "--densities"),
        (["--speed", "0"], "--speed"),
        (["--offset", "1"], "--offset"),
        (["--offset", "-0.1"], "--offset"),
        (["--closure", "hertz"], "--closure"),
        (["--restitution", "1.2"], "--restitution"),
        (["--restitution", "0.5,0"], "--restitution"),
        (["--tangential", "sticky"], "--tangential"),
        (["--tangential", "coulomb"], "--friction"),
        (["--tangential", "coulomb", "--friction", "-0.2"], "--friction"),
        (["--friction", "0.3"], "--friction"),
        (["--tangential", "coulomb", "--friction", "0.3", "--integrator", "verlet"],
         "--integrator"),
        (["--max-overlap", "0.5"], "--max-overlap"),
        (["--integrator", "rk4"], "--integrator"),
        (["--integrator", "paper", "--steps-per-contact", "2"], "--steps-per-contact"),
        (["--steps-per-contact", "0"], "--steps-per-contact"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, args, needle):
    assert main(["collide", *args]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert needle in lines[0] and "particle-erosion collide: error" in lines[0]
    assert "Traceback" not in err


def test_error_names_value_and_range(capsys):
    main(["collide", "--offset", "1.5"])
    err = capsys.readouterr().err
    assert "1.5" in err and "[0, 1)" in err


def test_console_script_exit_status():
    exe = [sys.executable, "-m", "particle_erosion.cli", "collide"]
    r = subprocess.run([*exe, "--diameters", "1,x"], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "--diameters" in r.stderr
