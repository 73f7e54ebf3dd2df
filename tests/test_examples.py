"""Every example case in ``examples/`` (the README's "Your first own case") loads and runs.

Each runs with few parcels through the command line's entry point, as a user would run it, and
must end complete, with impacts on its walls and no particle in error.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import pytest

from particle_erosion.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CASES = sorted(EXAMPLES.glob("*.toml"))


def test_there_are_examples() -> None:
    assert any(p.name == "duct_airfoil.toml" for p in CASES)


@pytest.mark.parametrize("case", CASES, ids=[p.stem for p in CASES])
def test_example_runs(case: Path, tmp_path: Path) -> None:
    out = tmp_path / case.stem
    rc = main(["run", str(case), "--set", "injection.parcels=200", "--no-figures", "--quiet",
               "--out", str(out)])
    assert rc == 0
    with h5py.File(out / "run.h5", "r") as f:
        assert f.attrs["status"] == "complete"
        assert f["events/element"].shape[0] > 0
        assert f["errors/particle"].shape[0] == 0
        assert int(f["ledger/error"][-1]) == 0
        assert int(f["ledger/injected"][-1]) == 200
