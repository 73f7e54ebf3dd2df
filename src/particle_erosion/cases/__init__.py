"""The paper's cases, as data (TOML files in this folder)."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path


def case_path(name: str) -> Path:
    """Path of the built-in case ``name`` (file name without ``.toml``; a ``-`` in the name
    stands for ``_``: ``dense-jet`` is ``dense_jet.toml``)."""
    file = name.replace("-", "_")
    return Path(str(resources.files(__package__).joinpath(f"{file}.toml")))


def load_case(name_or_path: str | Path) -> dict:
    """Read a case: a built-in name or a path to a TOML file."""
    p = Path(name_or_path)
    if not p.suffix:
        p = case_path(str(name_or_path))
    with p.open("rb") as f:
        return tomllib.load(f)


def list_cases() -> list[str]:
    """Names of the built-in cases."""
    folder = resources.files(__package__)
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir()
                  if p.name.endswith(".toml"))


def case_description(name: str) -> str:
    """A built-in case's ``description`` key, or else its first comment line."""
    data = load_case(name)
    if isinstance(data.get("description"), str):
        return data["description"]
    for line in case_path(name).read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""
