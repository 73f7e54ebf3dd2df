"""Small defects a user meets walking through the README: a folder named like a built-in case
(a run's ``--out``) does not hide the case."""

from __future__ import annotations

import pytest

from particle_erosion.cases import case_path
from particle_erosion.config import resolve_case_path
from particle_erosion.errors import InputError


def test_a_folder_named_like_a_built_in_case_does_not_hide_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cascade").mkdir()  # e.g. left by `run cascade --out cascade`
    assert resolve_case_path("cascade") == case_path("cascade")


def test_a_folder_that_is_no_case_is_refused_naming_the_cases(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs").mkdir()
    with pytest.raises(InputError, match="must be a .toml file or a built-in case: cascade"):
        resolve_case_path("runs")
    with pytest.raises(InputError, match="no such file"):
        resolve_case_path("missing.toml")


def test_an_unknown_verify_check_names_the_option(capsys):
    from tests.test_run_cli import one_line_error

    line = one_line_error(capsys, ["verify", "--check", "nosuch"])
    assert "--check: 'nosuch' is not allowed; must be one of: taylor-green" in line
