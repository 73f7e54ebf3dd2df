"""`particle-erosion run` and `cases`: one-line errors for bad cases, outputs, Ctrl-C."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from particle_erosion.cli import main
from particle_erosion.config import load_run_config
from particle_erosion.runner import run_case

CASES = Path(__file__).parent / "cases"
PLATE = str(CASES / "plate.toml")


def one_line_error(capsys, argv: list[str], status: int = 2) -> str:
    """Run the CLI expecting ``status`` (2: a user's mistake) and exactly one line on stderr,
    with no traceback; return the line."""
    rc = main(argv)
    captured = capsys.readouterr()
    assert rc == status, captured
    assert "Traceback" not in captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("particle-erosion")
    return lines[0]


BAD = {
    "unknown key": ([str(CASES / "bad_unknown_key.toml")], ["spread_deg", "5.0", "unknown key"]),
    "string for a number": ([str(CASES / "bad_type.toml")],
                            ["injection.mass_flow_rate", "'fast'"]),
    "negative size": ([PLATE, "--set", "particles.diameter.value=-1"],
                      ["diameter", "value", "-1"]),
    "negative mass flow rate": ([PLATE, "--set", "injection.mass_flow_rate=-5e-6"],
                                ["injection.mass_flow_rate", "-5e-06"]),
    "negative parcel rate": ([PLATE, "--set", "injection.parcel_rate=-2e6"],
                             ["injection.parcel_rate", "-2000000.0"]),
    "injector outside": ([PLATE, "--set", "injection.position=[5e-3, 0.0]"],
                         ["injection.position", "0.005"]),
    "self-intersecting wall": ([str(CASES / "bad_bowtie.toml")], ["bowtie", "intersect"]),
    "airfoil code 640": (["cascade", "--set", 'walls.0.code="640"'], ["code", "'640'"]),
    "unknown case": (["no-such-case"], ["CASE", "no-such-case", "cascade"]),
    "the validation suite": (["paper_validation"], ["paper_validation", "reproduce"]),
    "set without =": ([PLATE, "--set", "injection.parcels"], ["--set", "injection.parcels"]),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input_is_one_line_naming_key_and_value(name, capsys, tmp_path):
    """A bad case or override exits 2 with one stderr line naming the key and the value."""
    args, words = BAD[name]
    line = one_line_error(capsys, ["run", *args, "--quiet", "--no-figures",
                                   "--out", str(tmp_path / "out")])
    for w in words:
        assert w in line, line
    assert not (tmp_path / "out" / "run.h5").exists()


def test_cases_lists_cascade(capsys):
    """`particle-erosion cases` lists the built-in cascade."""
    assert main(["cases"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()
             if line and not line[0].isspace()]
    assert "cascade" in names


def test_run_cascade_writes_outputs(capsys, tmp_path):
    """`run cascade` (20 parcels, quiet, no figures) exits 0 and writes its four outputs."""
    out = tmp_path / "cascade"
    rc = main(["run", "cascade", "--set", "injection.parcels=20", "--quiet", "--no-figures",
               "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert captured.out == ""
    for name in ("run.h5", "walls.vtp", "particles.vtp", "summary.txt"):
        assert (out / name).is_file(), name
    assert not list(out.glob("*.png"))
    with h5py.File(out / "run.h5", "r") as f:
        assert f.attrs["status"] == "complete"
        assert f["ledger/injected"][-1] == 20
    assert "complete" in (out / "summary.txt").read_text()


class InterruptAfter:
    """A progress bar whose ``update`` raises KeyboardInterrupt at the ``n``-th step (never
    for ``n = inf``); it counts the steps and the updates it got."""

    def __init__(self, n: float) -> None:
        self.n = n
        self.steps = 0
        self.updates = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> bool:
        return False

    def update(self, k: int) -> None:
        self.steps += k
        self.updates += 1
        if self.steps >= self.n:
            raise KeyboardInterrupt


def read_events(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        return {k: v[()] for k, v in f["events"].items()}


def test_ctrl_c_keeps_a_readable_run_file(tmp_path):
    """Interrupted after N steps: run.h5 says 'interrupted' and holds the events so far."""
    cfg, _ = load_run_config(PLATE)
    n = 75  # the 8 impacts of this case end between steps 66 and 86
    bars = []

    def factory(total):
        bars.append(InterruptAfter(n))
        return bars[-1]

    result = run_case(cfg, tmp_path / "cut", progress_factory=factory, figures=False,
                      progress_every=1)
    assert result.status == "interrupted" and bars[0].steps == n
    with h5py.File(tmp_path / "cut" / "run.h5", "r") as f:
        assert f.attrs["status"] == "interrupted"
        assert f.attrs["steps"] == n
        led = {k: f["ledger"][k][()] for k in f["ledger"]}
        assert led["injected"][-1] == led["active"][-1] + led["exited"][-1] + led["error"][-1]
    cut = read_events(tmp_path / "cut" / "run.h5")
    assert 0 < cut["particle"].size < cfg.injection.parcels  # some impacts, not all
    ref = run_case(cfg, tmp_path / "ref", max_steps=n, figures=False)
    assert ref.status == "stopped at max_steps"
    same = read_events(tmp_path / "ref" / "run.h5")
    for name in same:
        np.testing.assert_array_equal(cut[name], same[name], err_msg=name)
    assert "interrupted" in (tmp_path / "cut" / "summary.txt").read_text()
    full = run_case(cfg, tmp_path / "full", figures=False)
    assert full.status == "complete"
    assert read_events(tmp_path / "full" / "run.h5")["particle"].size == cfg.injection.parcels


def test_a_progress_bar_changes_nothing_and_keeps_the_calls_long(tmp_path):
    """With a progress bar the run is the quiet run: the same events in the same order (a bar
    used to end every compiled call after one step, which reordered the events of a step and
    made the run several times slower), with far fewer updates than steps."""
    cfg, _ = load_run_config("cascade", ["injection.parcels=300"])
    quiet = run_case(cfg, tmp_path / "quiet", figures=False)
    bars = []

    def factory(total):
        bars.append(InterruptAfter(math.inf))
        return bars[-1]

    shown = run_case(cfg, tmp_path / "shown", figures=False, progress_factory=factory)
    a, b = read_events(quiet.files["hdf5"]), read_events(shown.files["hdf5"])
    assert a["particle"].size > 0
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    with h5py.File(shown.files["hdf5"], "r") as f:
        steps = int(f.attrs["steps"])
    assert bars[0].updates * 16 < steps
