"""The command line: JSON output, help, and one-line errors for bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from particle_erosion.cli import main

REQUIRED_KEYS = {
    "e_n", "e_t", "e_n_target", "e_t_target", "impact_speed_m_s", "impact_angle_deg",
    "contact_time_s", "max_overlap_m", "work_normal_J", "work_tangential_J", "erosion_mg",
    "erosion_predicted_mg", "steps_in_contact",
}


def run_json(capsys, *args: str) -> dict:
    assert main(["impact", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_impact_json_has_required_keys_and_recovers_targets(capsys):
    """`impact --json` prints one object with the documented keys; exact recovers targets."""
    out = run_json(capsys)
    assert REQUIRED_KEYS <= out.keys()
    assert out["e_n"] == pytest.approx(out["e_n_target"], rel=1e-12)
    assert out["e_t"] == pytest.approx(out["e_t_target"], rel=1e-12)
    assert out["impact_speed_m_s"] == pytest.approx(76.2)
    assert out["erosion_mg"] == pytest.approx(out["erosion_predicted_mg"], rel=1e-9)
    assert out["erosion_predicted_mg"] == pytest.approx(1.3608e-10, rel=1e-4)


def test_impact_normal_angle_has_null_e_t(capsys):
    """At 90 deg there is no tangential restitution: e_t and its target are null."""
    out = run_json(capsys, "--angle", "90")
    assert out["e_t"] is None and out["e_t_target"] is None
    assert out["work_tangential_J"] == 0.0


def test_impact_options_change_the_physics(capsys):
    """Closure, restitution, integrator, gas and overlap options reach the simulation."""
    base = run_json(capsys, "--restitution", "0.5,0.7")
    assert base["e_n_target"] == 0.5 and base["e_t_target"] == 0.7
    paper = run_json(capsys, "--restitution", "0.5,0.7", "--integrator", "paper")
    assert abs(paper["e_n"] - 0.5) > 1e-3  # first-order scheme has a visible error
    air = run_json(capsys, "--gas", "air")
    assert air["impact_speed_m_s"] < 76.2
    small = run_json(capsys, "--max-overlap", "0.01")
    assert small["max_overlap_m"] < base["max_overlap_m"]
    cd = run_json(capsys, "--closure", "cd", "--collision-time", "1e-7")
    assert cd["contact_time_s"] == pytest.approx(1e-7, rel=1e-12)
    original = run_json(capsys, "--erosion-form", "original")
    assert original["erosion_predicted_mg"] == pytest.approx(1.804e-10, rel=1e-3)
    long_step = run_json(capsys, "--steps-per-contact", "0.05")
    assert long_step["e_n"] == pytest.approx(long_step["e_n_target"], rel=1e-12)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--diameter", "-1"], "--diameter"),
        (["--diameter", "0"], "--diameter"),
        (["--density", "0"], "--density"),
        (["--speed", "-3"], "--speed"),
        (["--angle", "0"], "--angle"),
        (["--angle", "90.5"], "--angle"),
        (["--restitution", "1.2"], "--restitution"),
        (["--restitution", "0"], "--restitution"),
        (["--restitution", "0.5,-1"], "--restitution"),
        (["--restitution", "bouncy"], "--restitution"),
        (["--max-overlap", "0"], "--max-overlap"),
        (["--collision-time", "-1e-7"], "--collision-time"),
        (["--integrator", "paper", "--steps-per-contact", "0.5"], "--steps-per-contact"),
        (["--integrator", "verlet", "--steps-per-contact", "0.9"], "--steps-per-contact"),
        (["--steps-per-contact", "0"], "--steps-per-contact"),
        (["--closure", "hertz"], "--closure"),
        (["--integrator", "rk4"], "--integrator"),
        (["--gas", "water"], "--gas"),
        (["--erosion-form", "finnie"], "--erosion-form"),
        (["--max-overlap", "0.1", "--collision-time", "1e-7"], "--collision-time"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, args, needle):
    """Bad input: exit status 2, one line on stderr naming the option, no traceback."""
    assert main(["impact", *args]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert needle in lines[0]
    assert "Traceback" not in err


def test_error_names_value_and_range(capsys):
    """The message names the value and the allowed range."""
    main(["impact", "--angle", "95"])
    err = capsys.readouterr().err
    assert "95" in err and "(0, 90]" in err


def test_console_script_help_and_exit_status():
    """The installed script answers --help for each command and exits 2 on bad input."""
    exe = [sys.executable, "-m", "particle_erosion.cli"]
    for cmd in ([], ["impact"], ["reproduce"]):
        r = subprocess.run([*exe, *cmd, "--help"], capture_output=True, text=True)
        assert r.returncode == 0 and "Usage" in r.stdout
    r = subprocess.run([*exe, "impact", "--speed", "-1"], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "--speed" in r.stderr


def test_correlation_range_is_reported(capsys):
    """An oblique impact beyond Grant & Tabakoff's range (R_T < 0) is refused in one line (a
    normal one has no tangential term and is not: tests/test_concave_issue_defects.py)."""
    assert main(["impact", "--speed", "500", "--angle", "45"]) == 2
    err = capsys.readouterr().err
    assert "normal impact speed" in err and "190.5" in err and len(err.strip().splitlines()) == 1
