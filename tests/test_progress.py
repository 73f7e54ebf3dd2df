"""The run's progress bar: its time estimate leaves out the start-up (the kernels' load or
compile, all in the first update), and the total it is given is the order of the steps that
it then receives (issue 16, defect 8)."""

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
ESTIMATE_FACTOR = 3.0
"""The bar's total (Simulation.estimated_steps) is within this factor of the steps of the
test case (a rough estimate: particles that rebound stay longer than one crossing)."""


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


def test_cli_bar_total_matches_its_updates(tmp_path, monkeypatch):
    """`run` on a user's case: the bar is a RunProgress, its estimate after a 50 s start-up is
    the time of the steps left (not the start-up times the steps), and its total is within
    ESTIMATE_FACTOR of the steps it receives."""
    clock = FakeClock()
    monkeypatch.setattr(progress, "time", SimpleNamespace(monotonic=clock))
    seen = []
    update = RunProgress.update

    def record(self, n):
        clock.step(n)
        update(self, n)
        seen.append((self.total, self.done, self.seconds_left()))

    monkeypatch.setattr(RunProgress, "update", record)
    out = tmp_path / "duct"
    assert main(["run", str(CASE), "--no-figures", "--out", str(out)]) == 0
    with h5py.File(out / "run.h5", "r") as f:
        steps = int(f.attrs["steps"])
    total = seen[0][0]
    assert seen[-1][1] == steps
    assert 1.0 / ESTIMATE_FACTOR < steps / total < ESTIMATE_FACTOR
    for _total, done, left in seen[1:]:
        if left is not None:
            assert left == pytest.approx((total - done) * STEP_S, rel=1e-6)
