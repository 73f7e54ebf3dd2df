"""Resuming a pair-contact run from a checkpoint that lacks part of the pair state (an earlier
layout: no wall members, no ``late_onsets``), has it in another shape, has none, or has one
where the case has collisions off: one line naming what is missing or different and exit 2,
never a traceback or a run that goes on from a wrong state."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

from particle_erosion.cli import main
from particle_erosion.io.checkpoint import pair_state_problem
from tests.test_run_cli import one_line_error

SETS = ["--set", "injection.parcels=100"]
ARGS = ["--quiet", "--no-figures", *SETS]


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    """A granular_gas run of 100 particles stopped after 40 steps, with open pair contacts."""
    out = tmp_path_factory.mktemp("pairs") / "base"
    assert main(["run", "granular_gas", "--out", str(out), *ARGS, "--max-steps", "40"]) == 0
    with h5py.File(out / "run.h5", "r") as f:
        assert "pairs" in f["checkpoint"] and f["checkpoint/pairs/ci"].shape[0] >= 1
    return out


def _copy(stopped, tmp_path, edit):
    out = tmp_path / "run"
    shutil.copytree(stopped, out)
    with h5py.File(out / "run.h5", "r+") as f:
        edit(f["checkpoint"])
    return out


def _drop(*keys):
    def edit(g):
        for k in keys:
            del g["pairs"][k]
    return edit


def _narrow_ci(g):
    ci = g["pairs/ci"][()]
    del g["pairs/ci"]
    g["pairs/ci"] = ci[:, :3]


def _fewer_cs_rows(g):
    cs = g["pairs/cs"][()]
    del g["pairs/cs"]
    g["pairs/cs"] = cs[:0]


@pytest.mark.parametrize("edit, words", [
    (_drop("wall_wi", "wall_ws", "late_onsets"),
     ["lacks late_onsets, wall_wi, wall_ws", "earlier layout"]),
    (_drop("ci", "near_wall"), ["lacks ci, near_wall"]),
    (lambda g: g.__delitem__("pairs"), ["holds no pair-contact state (/checkpoint/pairs)",
                                        "collisions.enabled = true"]),
    (_narrow_ci, ["ci of shape (", ", 3), not (rows, 4)"]),
    (_fewer_cs_rows, ["rows of ci and 0 of cs"]),
], ids=["before-wall-members", "no-ci", "no-pairs", "ci-columns", "cs-rows"])
def test_a_pair_checkpoint_of_another_layout_is_refused_in_one_line(stopped, tmp_path, capsys,
                                                                      edit, words):
    out = _copy(stopped, tmp_path, edit)
    line = one_line_error(capsys, ["run", "granular_gas", "--out", str(out), *ARGS,
                                   "--resume"])
    assert "--resume" in line and "without --resume" in line
    assert all(w in line for w in words), line


def test_a_pair_checkpoint_resumed_with_collisions_off_is_refused(stopped, tmp_path, capsys):
    out = _copy(stopped, tmp_path, lambda g: None)
    line = one_line_error(capsys, ["run", "granular_gas", "--out", str(out), *ARGS, "--set",
                                   "collisions.enabled=false", "--resume"])
    assert "collisions.enabled (false here, true in the run file)" in line


def test_pair_state_in_a_run_without_collisions_is_named():
    assert "collisions.enabled = false" in pair_state_problem({"ci": np.zeros((0, 4))}, False)
    assert pair_state_problem(None, False) is None


def test_restore_refuses_a_snapshot_without_the_pair_state():
    from particle_erosion.config import load_run_config
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("granular_gas", ["injection.parcels=20"])
    sim = Simulation(cfg)
    sim.run(max_steps=3)
    snap = sim.snapshot()
    del snap["pairs"]
    with pytest.raises(ValueError, match="holds no pair-contact state"):
        Simulation(cfg).restore(snap)


def test_a_whole_pair_checkpoint_still_resumes(stopped, tmp_path):
    out = _copy(stopped, tmp_path, lambda g: None)
    assert main(["run", "granular_gas", "--out", str(out), *ARGS, "--resume"]) == 0
    with h5py.File(out / "run.h5", "r") as f:
        assert f.attrs["status"] == "complete"
