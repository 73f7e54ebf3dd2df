"""Every example case in ``examples/`` loads and runs, and the README's walk-through builds one.

Each example runs with few parcels through the command line's entry point, as a user would run
it, and must end complete, with impacts on its walls and no particle in error. The TOML blocks
of the README's "Your first own case", put together in an empty file, must give the same case
as ``examples/duct_airfoil.toml``, whose results the README quotes.
"""

from __future__ import annotations

import re
from pathlib import Path

import h5py
import pytest

from particle_erosion.cli import main
from particle_erosion.config import load_run_config

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
CASES = sorted(EXAMPLES.glob("*.toml"))
WALKTHROUGH = "## Your first own case"


def readme_case_text() -> str:
    """The ```toml blocks of the README's walk-through, in order, as one file."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index(WALKTHROUGH)
    end = text.index("\n## ", start + len(WALKTHROUGH))
    blocks = re.findall(r"```toml\n(.*?)```", text[start:end], flags=re.DOTALL)
    assert blocks, "the walk-through has no TOML blocks"
    return "".join(blocks)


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


def test_readme_walkthrough_builds_the_example(tmp_path: Path) -> None:
    mine = tmp_path / "my_duct.toml"
    mine.write_text(readme_case_text(), encoding="utf-8")
    built, _ = load_run_config(str(mine))
    example, _ = load_run_config(str(EXAMPLES / "duct_airfoil.toml"))
    assert (built.model_copy(update={"description": ""})
            == example.model_copy(update={"description": ""}))
