"""`particle-erosion run --resume`: a run stopped by --max-steps, Ctrl-C or a crash, resumed
from its checkpoint in run.h5, ends bit for bit as the run that never stopped; what cannot be
resumed is refused in one line."""

from __future__ import annotations

import math
import signal
from pathlib import Path

import h5py
import numpy as np
import pytest

from particle_erosion import __version__, runner
from particle_erosion.cli import main
from particle_erosion.config import load_run_config
from particle_erosion.runner import run_case
from particle_erosion.simulation import Simulation
from tests.test_run_cli import InterruptAfter, one_line_error

CASES = Path(__file__).parent / "cases"
PLATE = str(CASES / "plate.toml")
QUIET = ["--quiet", "--no-figures"]
SMALL_FLOW = ["gas.inlet_velocity=5", "gas.flow.cells=[60, 48]",
              "gas.flow.spinup_flow_throughs=0.1", "injection.velocity=[5.0, 0.0]",
              "injection.parcels=30", "run.trajectories=5", "run.output_interval=2e-4"]


def run_file(path: Path) -> dict:
    """Every dataset of a run file but its checkpoint, by path, and the root attributes."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and not name.startswith("checkpoint"):
                out[name] = obj[()]
        f.visititems(visit)
        out["attrs"] = dict(f.attrs)
        out["has_checkpoint"] = "checkpoint" in f
    return out


def assert_same_run(a: Path, b: Path) -> None:
    """Every event column, particle array, element table, ledger, error, trajectory, wall and
    flow dataset of two run files equal (np.array_equal; NaN equal to NaN)."""
    ra, rb = run_file(a), run_file(b)
    names = {k for k in ra if k not in ("attrs", "has_checkpoint")}
    assert names == {k for k in rb if k not in ("attrs", "has_checkpoint")}
    assert {"events/particle", "events/erosion", "particles/x", "elements/erosion_kg",
            "ledger/injected", "trajectories/xy"} <= names
    for k in sorted(names):
        x, y = ra[k], rb[k]
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), k
    for key in ("status", "steps", "time_s", "config_json"):
        assert ra["attrs"][key] == rb["attrs"][key], key
    assert ra["attrs"]["status"] == "complete" and not rb["has_checkpoint"]


def checkpoint_step(path: Path) -> int:
    with h5py.File(path, "r") as f:
        return int(f["checkpoint"].attrs["step"])


def cli_run(case: str, out: Path, *args: str) -> int:
    return main(["run", case, *QUIET, "--out", str(out), *args])


@pytest.mark.parametrize("setting", [
    "run.seed=3", "contact.lead_steps=0", 'contact.integrator="verlet"'])
def test_max_steps_then_resume_equals_the_whole_run(setting, tmp_path):
    """Stopped at step 37 and at 37 + 33 = 70 (where a contact's lead, or with
    ``lead_steps = 0`` and ``verlet`` a contact itself, runs across the step's end), resumed
    twice: the same run file as the whole run (events, particles, elements, ledger,
    trajectories), and the same tracks."""
    sets = ["--set", setting,
            "--set", "output.tracks.sample=3", "--set", "output.tracks.every=4"]
    assert cli_run(PLATE, tmp_path / "whole", *sets) == 0
    assert cli_run(PLATE, tmp_path / "cut", *sets, "--max-steps", "37") == 0
    assert checkpoint_step(tmp_path / "cut" / "run.h5") == 37
    assert cli_run(PLATE, tmp_path / "cut", *sets, "--resume", "--max-steps", "33") == 0
    assert checkpoint_step(tmp_path / "cut" / "run.h5") == 70
    assert cli_run(PLATE, tmp_path / "cut", *sets, "--resume") == 0
    assert_same_run(tmp_path / "whole" / "run.h5", tmp_path / "cut" / "run.h5")
    assert ((tmp_path / "whole" / "tracks.vtp").read_text()
            == (tmp_path / "cut" / "tracks.vtp").read_text())


def test_resume_after_a_crash_at_the_kth_checkpoint(tmp_path, monkeypatch):
    """A crash (an exception from the output callback) right after the 3rd checkpoint: the
    run resumed from that checkpoint ends as the whole run, output ledgers included."""
    cfg, _ = load_run_config(PLATE, ["run.output_interval=4e-6"])
    whole = run_case(cfg, tmp_path / "whole", figures=False)
    write_run = runner.write_run
    calls = []

    def crashing(path, sim, *args, **kwargs):
        out = write_run(path, sim, *args, **kwargs)
        if kwargs.get("extra") is not None:  # a checkpoint (the periodic write)
            calls.append(sim.state.step)
            if len(calls) == 3:
                raise RuntimeError("simulated crash")
        return out

    monkeypatch.setattr(runner, "write_run", crashing)
    with pytest.raises(RuntimeError, match="simulated crash"):
        run_case(cfg, tmp_path / "cut", figures=False)
    monkeypatch.setattr(runner, "write_run", write_run)
    path = tmp_path / "cut" / "run.h5"
    with h5py.File(path, "r") as f:
        assert f.attrs["status"] == "running"
        assert f["checkpoint"].attrs["step"] == calls[-1] > 0
    resumed = run_case(cfg, tmp_path / "cut", figures=False, resume=True)
    assert resumed.status == whole.status == "complete"
    assert_same_run(whole.files["hdf5"], resumed.files["hdf5"])
    with h5py.File(whole.files["hdf5"], "r") as f:
        assert f["ledger/time"].size > 4  # the output ledgers and the last


def test_resume_after_ctrl_c(tmp_path):
    """Ctrl-C at step 71 (with output times; a contact's lead runs across that step's end):
    resumed, the same file as the whole run."""
    cfg, _ = load_run_config(PLATE, ["run.output_interval=3e-6"])
    whole = run_case(cfg, tmp_path / "whole", figures=False)
    cut = run_case(cfg, tmp_path / "cut", figures=False,
                   progress_factory=lambda total: InterruptAfter(71), progress_every=1)
    assert cut.status == "interrupted"
    assert checkpoint_step(cut.files["hdf5"]) == 71
    resumed = run_case(cfg, tmp_path / "cut", figures=False, resume=True)
    assert_same_run(whole.files["hdf5"], resumed.files["hdf5"])


def test_a_resumed_run_s_bar_starts_where_it_stopped(tmp_path):
    """The progress bar of a resumed run is first moved to the checkpoint's step, and ends on
    the whole run's step count."""
    cfg, _ = load_run_config(PLATE, [])
    whole = InterruptAfter(math.inf)
    run_case(cfg, tmp_path / "whole", figures=False, progress_factory=lambda total: whole,
             progress_every=1)
    run_case(cfg, tmp_path / "cut", figures=False,
             progress_factory=lambda total: InterruptAfter(40), progress_every=1)
    bar = InterruptAfter(math.inf)
    first = []
    update = bar.update
    bar.update = lambda k: (first.append(k) if not first else None, update(k))
    run_case(cfg, tmp_path / "cut", figures=False, resume=True,
             progress_factory=lambda total: bar, progress_every=1)
    assert first[0] == 40  # (the interrupted run's checkpoint step)
    assert bar.steps == whole.steps


def test_the_checkpoint_links_to_the_event_table_instead_of_a_copy(tmp_path):
    """The checkpoint's event columns are the run file's ``/events`` datasets themselves
    (hard links, the table stored once), and the run resumes from them bit for bit."""
    cfg, _ = load_run_config(PLATE, ["run.output_interval=3e-6"])
    whole = run_case(cfg, tmp_path / "whole", figures=False)
    cut = run_case(cfg, tmp_path / "cut", figures=False, max_steps=71)
    with h5py.File(cut.files["hdf5"], "r") as f:
        columns = list(f["checkpoint/events"])
        assert f["events/t_onset"].shape[0] > 0
        assert columns and all(f[f"checkpoint/events/{k}"] == f[f"events/{k}"]
                               for k in columns)
    resumed = run_case(cfg, tmp_path / "cut", figures=False, resume=True)
    assert_same_run(whole.files["hdf5"], resumed.files["hdf5"])


def test_ctrl_c_inside_a_compiled_call_stops_between_steps(tmp_path, monkeypatch):
    """SIGINT arriving during the 50th compiled call is held back until the call and its
    bookkeeping are done: the run stops at step 50 with a checkpoint that resumes to the
    whole run."""
    cfg, _ = load_run_config(PLATE)
    whole = run_case(cfg, tmp_path / "whole", figures=False)
    fused = Simulation._fused_steps
    calls = []

    def hit(self, k_max, next_out):
        calls.append(k_max)
        if len(calls) == 50:
            signal.raise_signal(signal.SIGINT)
        return fused(self, k_max, next_out)

    monkeypatch.setattr(Simulation, "_fused_steps", hit)
    cut = run_case(cfg, tmp_path / "cut", figures=False,
                   progress_factory=lambda total: InterruptAfter(math.inf), progress_every=1)
    monkeypatch.setattr(Simulation, "_fused_steps", fused)
    assert cut.status == "interrupted" and calls == [1] * 50
    assert checkpoint_step(cut.files["hdf5"]) == 50
    resumed = run_case(cfg, tmp_path / "cut", figures=False, resume=True)
    assert_same_run(whole.files["hdf5"], resumed.files["hdf5"])


def test_cascade_resume_periodic_sides_and_drag(tmp_path):
    """The cascade (periodic sides, drag in stagnant air, the compiled path's carried ln Re):
    stopped at step 311 and resumed, bit for bit the whole run."""
    sets = ["--set", "injection.parcels=20", "--set", "run.output_interval=3e-5"]
    assert cli_run("cascade", tmp_path / "whole", *sets) == 0
    assert cli_run("cascade", tmp_path / "cut", *sets, "--max-steps", "311") == 0
    assert cli_run("cascade", tmp_path / "cut", *sets, "--resume") == 0
    assert_same_run(tmp_path / "whole" / "run.h5", tmp_path / "cut" / "run.h5")


@pytest.mark.parametrize("stress", ["false", "true"])
def test_frozen_flow_run_resumes_in_the_saved_flow(stress, tmp_path):
    """A run in a frozen computed flow (with the resolved stress: the per-step compiled path):
    the flow is reloaded from run.h5 (no spin-up), and the resumed run ends as the whole one;
    the summary still reports the original spin-up."""
    cfg, path = load_run_config("cascade", SMALL_FLOW + [f"gas.flow.resolved_stress={stress}"])
    whole = run_case(cfg, tmp_path / "whole", base_dir=path.parent, figures=False)
    cut = run_case(cfg, tmp_path / "cut", base_dir=path.parent, figures=False, max_steps=90)
    assert cut.status == "stopped at max_steps"
    lines = []
    resumed = run_case(cfg, tmp_path / "cut", base_dir=path.parent, figures=False,
                       resume=True, log=lines.append)
    assert lines == [f"gas flow reloaded from {tmp_path / 'cut' / 'run.h5'}"]
    assert_same_run(whole.files["hdf5"], resumed.files["hdf5"])
    spin = [ln for ln in whole.summary.splitlines() if ln.startswith("gas spin-up")]
    assert spin and spin == [ln for ln in resumed.summary.splitlines()
                             if ln.startswith("gas spin-up")]


def test_resume_is_refused_in_one_line(tmp_path, capsys):
    """No run.h5; a complete run; another case setting; another package version; a coupled
    gas run: exit 2 with one line saying why, and the run file left as it was."""
    out = tmp_path / "run"
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(out), "--resume"])
    assert "--resume" in line and "run.h5" in line and "no such file" in line
    assert cli_run(PLATE, out) == 0
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(out), "--resume"])
    assert "complete" in line
    assert cli_run(PLATE, out, "--max-steps", "30") == 0
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(out), "--resume",
                                   "--set", "run.seed=4"])
    assert "run.seed" in line and "4" in line and "3" in line
    with h5py.File(out / "run.h5", "r+") as f:
        f.attrs["package_version"] = "0.0.1-other"
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(out), "--resume"])
    assert "0.0.1-other" in line and "version" in line
    with h5py.File(out / "run.h5", "r+") as f:
        f.attrs["package_version"] = __version__
        del f["checkpoint"]
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(out), "--resume"])
    assert "no checkpoint" in line
    for coupling in ("one-way", "two-way"):
        line = one_line_error(capsys, ["run", "cascade", *QUIET, "--out", str(tmp_path / "c"),
                                       "--resume", "--set", "gas.inlet_velocity=5", "--set",
                                       "injection.velocity=[5.0, 0.0]", "--set",
                                       f'gas.flow.coupling="{coupling}"'])
        assert coupling in line and "cannot be resumed" in line
