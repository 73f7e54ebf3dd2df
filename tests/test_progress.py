"""The run's progress bar: its time estimate leaves out the start-up (the kernels' load or
compile, all in the first update), and a run's bar follows the fraction of the run done
(issue 16, defect 8; the step estimate was 2 to 5 times low)."""

from __future__ import annotations

import io
from pathlib import Path
from types import SimpleNamespace

import h5py
import pytest

from particle_erosion import progress
from particle_erosion.cli import main
from particle_erosion.progress import RunProgress, format_seconds

CASE = Path(__file__).parent / "cases" / "duct_airfoil.toml"
START_UP_S = 50.0
"""Seconds the fake clock loses before the first update (a kernel compile)."""
STEP_S = 1.0e-3
"""Seconds per step on the fake clock."""


class FakeClock:
    """A clock that moves on only by :meth:`step`: ``START_UP_S`` at the first step, then
    ``STEP_S`` a step."""

    def __init__(self) -> None:
        self.t = 0.0
        self.steps = 0

    def __call__(self) -> float:
        return self.t

    def step(self, n: int = 1) -> None:
        self.t += (START_UP_S + (n - 1) * STEP_S) if self.steps == 0 else n * STEP_S
        self.steps += n


def _updated(bar: RunProgress, clock: FakeClock, n: int) -> None:
    clock.step(n)
    bar.update(n)


def test_estimate_leaves_the_start_up_out():
    total = 1000
    clock = FakeClock()
    bar = RunProgress(total, "test", file=io.StringIO(), clock=clock)
    with bar:
        for k in range(1, 500):
            _updated(bar, clock, 1)
            if k >= 2:
                true_left = (total - k) * STEP_S
                assert bar.seconds_left() == pytest.approx(true_left, rel=1e-6)
    # what click's own estimate was: the start-up over the first step, times the steps left
    assert START_UP_S * (total - 1) > 1000 * total * STEP_S


def test_no_estimate_before_a_rate_or_past_the_total():
    clock = FakeClock()
    bar = RunProgress(10, "test", file=io.StringIO(), clock=clock)
    with bar:
        assert bar.seconds_left() is None
        _updated(bar, clock, 1)
        assert bar.seconds_left() is None and bar.text() == ""
        _updated(bar, clock, 4)
        assert bar.text() == "00:00:01 left"  # 5 steps left at 1 ms: 5 ms, rounded up
        _updated(bar, clock, 9)
        assert bar.seconds_left() is None
        assert bar.text() == "14 steps, more than the 10 estimated"


def test_format_seconds():
    assert format_seconds(0.0) == "00:00:00"
    assert format_seconds(0.2) == "00:00:01"
    assert format_seconds(3725.0) == "01:02:05"


def test_cli_bar_follows_the_fraction_of_the_run_done(tmp_path, monkeypatch):
    """`run` on a user's case: the bar is a RunProgress that follows the fraction of the run
    done (Simulation.progress), not a guess of the steps (which was 2 to 5 times low, so that
    the bar sat full for most of a run): the fraction never falls, is below 1 until the last
    update and 1 at the end, the steps are counted, and no time left is claimed."""
    clock = FakeClock()
    monkeypatch.setattr(progress, "time", SimpleNamespace(monotonic=clock))
    seen = []
    update = RunProgress.update

    def record(self, n):
        clock.step(n)
        update(self, n)
        f, words = self._fraction()
        seen.append((self.total, self.done, f, words, self.seconds_left(), self.text()))

    monkeypatch.setattr(RunProgress, "update", record)
    out = tmp_path / "duct"
    assert main(["run", str(CASE), "--no-figures", "--out", str(out)]) == 0
    with h5py.File(out / "run.h5", "r") as f:
        steps = int(f.attrs["steps"])
    assert seen[-1][1] == steps and seen[-1][2] == 1.0
    fractions = [f for _, _, f, *_ in seen]
    assert all(b >= a for a, b in zip(fractions, fractions[1:], strict=False))
    assert all(f < 1.0 for f in fractions[:-1]) and fractions[0] < 0.1
    assert {total for total, *_ in seen} == {progress.FRACTION_UNITS}
    assert all(left is None for *_, left, _ in seen)
    assert "parcels moving" in seen[len(seen) // 2][3]
    assert seen[-1][5] == f"{steps} steps, 0 parcels moving"


def test_progress_of_a_run_with_an_end_time_follows_the_time():
    from particle_erosion.config import load_run_config
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("granular_gas", ["injection.parcels=50", "run.end_time=1e-4"])
    sim = Simulation(cfg)
    assert sim.progress() == (0.0, "0 parcels moving, 50 to come")
    sim.run(max_steps=20)
    f, words = sim.progress()
    assert f == pytest.approx(sim.state.time / 1e-4) and words == "50 parcels moving"
    sim.run()
    assert sim.progress()[0] == 1.0
