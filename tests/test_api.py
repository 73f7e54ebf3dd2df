"""``particle_erosion.run_case``: a case from Python, by name, path or dict, with overrides as a
dict or as ``--set`` strings; its tables against ``run.h5`` read with h5py."""

from __future__ import annotations

import json
import re
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

import particle_erosion as pe
from particle_erosion import api
from particle_erosion.cases import case_path
from particle_erosion.errors import InputError

PARCELS = 300
"""Parcels of the small cascade runs (a second or two each)."""


@pytest.fixture(scope="module")
def by_name(tmp_path_factory) -> pe.CaseResult:
    """The cascade by its name, a dict override, no figures."""
    out = tmp_path_factory.mktemp("api") / "by_name"
    return pe.run_case("cascade", overrides={"injection.parcels": PARCELS}, out=out,
                       figures=False)


def test_run_case_is_exported():
    from particle_erosion import CaseResult, run_case

    assert run_case is api.run_case and CaseResult is api.CaseResult
    assert "run_case" in pe.__all__ and "run_case" in dir(pe)


def test_by_name_runs_the_case_with_its_override(by_name):
    assert by_name.status == "complete"
    assert by_name.config.injection.parcels == PARCELS
    assert by_name.summary.startswith("case cascade: complete")
    assert (by_name.folder / "summary.txt").read_text().strip() == by_name.summary
    assert by_name.files["hdf5"] == by_name.folder / "run.h5"
    assert not any(p.suffix == ".png" for p in by_name.files.values())


def test_events_and_elements_are_those_of_the_run_file(by_name):
    with h5py.File(by_name.files["hdf5"], "r") as f:
        events = {k: v[()] for k, v in f["events"].items()}
        elements = {k: v[()] for k, v in f["elements"].items()}
        units = {k: v.attrs["unit"] for k, v in f["events"].items()}
        n_segments = f["walls/length"].shape[0]
        side = f["walls/side"][()].astype(str)
    assert set(by_name.events) == set(events)
    for name, col in events.items():
        assert by_name.events[name].dtype == col.dtype
        np.testing.assert_array_equal(by_name.events[name], col, err_msg=name)
    assert by_name.event_units == units
    assert set(elements) < set(by_name.elements)
    for name, col in elements.items():
        np.testing.assert_array_equal(by_name.elements[name], col, err_msg=name)
    np.testing.assert_array_equal(by_name.elements["side"], side)
    assert all(col.shape == (n_segments,) for col in by_name.elements.values())
    # the tables agree with each other and with the summary
    n_impacts = int(re.search(r"impacts: (\d+)", by_name.summary).group(1))
    assert by_name.events["particle"].size == n_impacts > 0
    assert int(by_name.elements["impacts"].sum()) == n_impacts
    summary = json.loads(by_name.files["summary_json"].read_text())
    assert summary["impacts"]["parcels"] == n_impacts
    assert by_name.elements["erosion_kg"].sum() == pytest.approx(
        summary["headline"]["erosion_kg"], rel=1e-12, abs=0.0)


def test_a_path_with_list_overrides_gives_the_same_run(by_name, tmp_path):
    result = pe.run_case(case_path("cascade"), overrides=[f"injection.parcels={PARCELS}"],
                         out=tmp_path / "by_path", figures=False)
    assert result.status == "complete"
    for name, col in by_name.events.items():
        np.testing.assert_array_equal(result.events[name], col, err_msg=name)


def test_a_dict_case_gives_the_same_run_in_a_temporary_folder(by_name):
    with case_path("cascade").open("rb") as f:
        data = tomllib.load(f)
    result = pe.run_case(data, overrides={"injection.parcels": PARCELS})
    try:
        assert data["injection"]["parcels"] == 20000   # the caller's dict is left as it was
        assert result.folder.name.startswith(api.TEMP_PREFIX) and result.folder.is_dir()
        assert result.files["hdf5"].is_file()
        assert not any(p.suffix == ".png" for p in result.files.values())  # off without out
        for name, col in by_name.events.items():
            np.testing.assert_array_equal(result.events[name], col, err_msg=name)
    finally:
        import shutil

        shutil.rmtree(result.folder)


def test_max_steps_stops_the_run(tmp_path):
    result = pe.run_case("cascade", overrides={"injection.parcels": 200}, out=tmp_path,
                         figures=False, max_steps=5)
    assert result.status == "stopped at max_steps"
    assert "after 5 steps" in result.summary


@pytest.mark.parametrize("max_steps", [0, -3, 2.5, True, "10"])
def test_a_bad_max_steps_is_refused(max_steps, tmp_path):
    with pytest.raises(InputError, match="max_steps"):
        pe.run_case("cascade", out=tmp_path, max_steps=max_steps)


@pytest.mark.parametrize("overrides, key", [
    ({"injection.parcles": 10}, "injection.parcles"),
    ({"injection.parcels": -5}, "injection.parcels"),
    (["contact.integrator=leapfrog"], "contact.integrator"),
    (["injection.parcels"], "injection.parcels"),
    ({"gas.velocity": None}, "gas.velocity"),
])
@pytest.mark.parametrize("case", ["name", "dict"])
def test_a_bad_override_raises_input_error_naming_the_key(case, overrides, key, tmp_path):
    if case == "dict":
        with case_path("cascade").open("rb") as f:
            case = tomllib.load(f)
    else:
        case = "cascade"
    with pytest.raises(InputError) as err:
        pe.run_case(case, overrides=overrides, out=tmp_path / "never")
    assert key in str(err.value)
    assert not (tmp_path / "never").exists()   # refused before anything ran


def test_dict_override_values_become_case_values():
    """Numbers, strings, booleans, lists and NumPy values arrive as ``--set`` would give
    them."""
    cfg, base = api.load_case_config("cascade", {
        "injection.velocity": np.array([70.0, 0.0]), "injection.parcels": np.int64(7),
        "contact.restitution": "0.6,0.8", "walls.1.mirror": False, "name": 'say "hi"',
        "erosion.target": {"density": 2780.0, "vickers_hardness": 150,
                           "brinell_hardness": 140}})
    assert cfg.injection.velocity == (70.0, 0.0)
    assert cfg.injection.parcels == 7
    assert cfg.contact.restitution == "0.6,0.8"
    assert cfg.walls[1].mirror is False
    assert cfg.name == 'say "hi"'
    assert cfg.erosion.target.density == 2780.0 and cfg.erosion.target.vickers_hardness == 150
    assert base == case_path("cascade").parent


def test_bad_cases_are_refused():
    with pytest.raises(InputError, match="CASE"):
        pe.run_case("no-such-case")
    with pytest.raises(InputError, match="case"):
        pe.run_case(42)
    with pytest.raises(InputError, match="domain"):
        pe.run_case({"injection": {"position": [0, 0], "width": 1, "velocity": [1, 0]}})


def test_figures_default_to_on_with_a_folder_and_off_without(monkeypatch, tmp_path):
    seen = []

    def fake_run_case(cfg, out, **kwargs):
        seen.append((out, kwargs["figures"]))
        raise KeyboardInterrupt   # stop here: nothing to read back

    monkeypatch.setattr("particle_erosion.runner.run_case", fake_run_case)
    for kwargs in ({"out": tmp_path}, {"out": None}, {"out": tmp_path, "figures": False},
                   {"out": None, "figures": True}):
        with pytest.raises(KeyboardInterrupt):
            pe.run_case("cascade", **kwargs)
    assert [fig for _, fig in seen] == [True, False, False, True]
    assert seen[0][0] == tmp_path and seen[1][0].name.startswith(api.TEMP_PREFIX)
    assert not any(out.exists() for out, _ in seen[1::2])   # temporary folders removed


def test_frames_are_the_tables(by_name):
    pd = pytest.importorskip("pandas")
    ev = by_name.events_frame()
    el = by_name.elements_frame()
    assert isinstance(ev, pd.DataFrame) and isinstance(el, pd.DataFrame)
    assert list(ev.columns) == list(by_name.events)
    assert list(el.columns) == list(by_name.elements)
    assert len(ev) == by_name.events["particle"].size
    np.testing.assert_array_equal(ev["speed"].to_numpy(), by_name.events["speed"])
    np.testing.assert_array_equal(el["erosion_kg"].to_numpy(), by_name.elements["erosion_kg"])


def test_frames_without_pandas_say_so(by_name, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)   # import pandas now fails
    with pytest.raises(ImportError, match=r"events_frame\(\) needs pandas"):
        by_name.events_frame()
    with pytest.raises(ImportError, match=r"result\.elements as NumPy arrays"):
        by_name.elements_frame()


def test_quiet_false_prints_the_summary(tmp_path, capsys):
    result = pe.run_case("cascade", overrides={"injection.parcels": 200}, out=tmp_path,
                         figures=False, quiet=False)
    out = capsys.readouterr().out
    assert result.summary in out


def test_result_files_exist(by_name):
    assert all(Path(p).is_file() for p in by_name.files.values())
