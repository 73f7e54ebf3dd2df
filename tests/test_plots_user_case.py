"""The run figures of a user's own case (tests/cases/duct_airfoil.toml: an elbow duct of open
polylines, a duct floor made of the domain's bottom side and a NACA 0012 airfoil), checked on
the matplotlib artists of each figure rather than on pixels."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon, StepPatch

from particle_erosion import plot_flow, plot_run
from particle_erosion.config import load_run_config
from particle_erosion.gas.grid import StaggeredGrid
from particle_erosion.io.hdf5 import write_flow_group
from particle_erosion.runner import run_case

CASE = Path(__file__).parent / "cases" / "duct_airfoil.toml"
OPEN_WALLS = {"elbow_outer": 5, "elbow_inner": 4}
"""Open polylines of the case -> number of points in the case file."""
MIN_COLOUR_DISTANCE = 0.3
"""Smallest RGB distance (0 to sqrt(3)) at which two line colours count as distinct."""


@pytest.fixture(scope="module")
def user_run(tmp_path_factory) -> Path:
    """Run file of the duct case with 200 parcels (a few seconds)."""
    out = tmp_path_factory.mktemp("duct")
    cfg, path = load_run_config(str(CASE))
    run_case(cfg, out, base_dir=path.parent, figures=False)
    return out / "run.h5"


@pytest.fixture
def figures(monkeypatch) -> list:
    """The figures the plot functions write, kept open for inspection (not closed)."""
    kept = []

    def keep(fig, path):
        kept.append(fig)
        return Path(path)

    monkeypatch.setattr(plot_run, "_save", keep)
    monkeypatch.setattr(plot_flow, "_save", keep)
    yield kept
    import matplotlib.pyplot as plt

    for fig in kept:
        plt.close(fig)


def _case_points(name: str) -> np.ndarray:
    cfg, _ = load_run_config(str(CASE))
    (wall,) = [w for w in cfg.walls if w.name == name]
    return np.asarray(wall.points, dtype=float)


def _lines_through(ax, points_mm: np.ndarray) -> list[Line2D]:
    """The Line2D artists of ``ax`` whose vertices are ``points_mm``."""
    return [ln for ln in ax.get_lines() if np.asarray(ln.get_xydata()).shape == points_mm.shape
            and np.allclose(ln.get_xydata(), points_mm)]


def _polygons(ax) -> list[Polygon]:
    return [p for p in ax.patches if isinstance(p, Polygon)]


def _titles(fig) -> str:
    text = [ax.get_title() for ax in fig.axes]
    if fig._suptitle is not None:
        text.append(fig._suptitle.get_text())
    return "\n".join(text)


# --------------------------------------------------------------------------------------------
# 7a: open walls are lines, closed walls filled
# --------------------------------------------------------------------------------------------


def test_load_run_tells_open_from_closed_walls(user_run):
    data = plot_run.load_run(user_run)
    closed = dict(zip(data.names, data.closed, strict=True))
    assert closed == {"elbow_outer": False, "elbow_inner": False, "vane": True,
                      "domain-bottom": False}
    verts = dict(zip(data.names, plot_run.wall_vertices(data), strict=True))
    for name, n in OPEN_WALLS.items():
        pts, is_closed = verts[name]
        assert not is_closed
        np.testing.assert_allclose(pts, _case_points(name), rtol=0, atol=1e-15)
        assert len(pts) == n
    assert len(verts["vane"][0]) == int(np.sum(data.wall_index == data.names.index("vane")))


def test_domain_figure_draws_open_walls_as_lines(user_run, figures):
    data = plot_run.load_run(user_run)
    plot_run.plot_domain(data, "unused.png")
    (ax,) = [a for a in figures[0].axes if a.get_title()]
    assert len(_polygons(ax)) == 1  # the airfoil only, not the open polylines
    for name, n in OPEN_WALLS.items():
        lines = _lines_through(ax, _case_points(name) * plot_run.MM_PER_M)
        assert len(lines) == 1, name
        assert len(lines[0].get_xydata()) == n


def test_erosion_map_fills_closed_walls_only(user_run, figures):
    data = plot_run.load_run(user_run)
    plot_run.plot_erosion_map(data, "unused.png")
    ax = figures[0].axes[0]
    polys = _polygons(ax)
    assert len(polys) == 1
    vane = plot_run.wall_vertices(data)[data.names.index("vane")][0] * plot_run.MM_PER_M
    np.testing.assert_allclose(polys[0].get_xy()[:-1], vane)
    # every element, the last segment of each polyline included, is drawn
    drawn = sum(len(c.get_segments()) for c in ax.collections
                if isinstance(c, LineCollection))
    assert drawn == data.a.shape[0]


def test_flow_figure_draws_open_walls_as_lines(user_run, figures, tmp_path):
    """On a run file with a (uniform, made-up) gas flow."""
    h5 = tmp_path / "run.h5"
    shutil.copy(user_run, h5)
    grid = StaggeredGrid(12, 10, -3.0e-3, -2.0e-3, 6.0e-3, 5.0e-3)
    fields = {"u": np.full((13, 10), 5.0), "v": np.zeros((12, 11)), "p": np.zeros((12, 10)),
              "eps_f": np.ones((12, 10)), "solid_fraction": np.zeros((12, 10))}
    with h5py.File(h5, "a") as f:
        write_flow_group(f, grid, fields, {"inlet_velocity": 5.0})
    plot_flow.plot_flow(h5, tmp_path / "flow.png")
    ax = figures[0].axes[0]
    assert len(_polygons(ax)) == 1
    for name, n in OPEN_WALLS.items():
        lines = _lines_through(ax, _case_points(name) * plot_run.MM_PER_M)
        assert len(lines) == 1 and len(lines[0].get_xydata()) == n, name


# --------------------------------------------------------------------------------------------
# 7b: erosion along every wall
# --------------------------------------------------------------------------------------------


def test_erosion_along_surface_has_a_profile_for_every_eroded_wall(user_run, figures):
    data = plot_run.load_run(user_run)
    plot_run.plot_along_surface(data, "unused.png")
    panels = {ax.get_title().split(",")[0].split(":")[0]: ax for ax in figures[0].axes}
    assert set(panels) == set(data.families)
    for family, ax in panels.items():
        on = data.element_family == family
        steps = [p for p in ax.patches if isinstance(p, StepPatch)]
        assert steps, family
        if data.erosion_kg[on].sum() > 0.0:
            assert max(np.nanmax(p.get_data().values) for p in steps) > 0.0, family
        labels = [t.get_text() for t in ax.texts]
        if plot_run.is_airfoil_family(data, family):
            assert "LE" in labels
        else:
            assert "LE" not in labels and "LE" not in ax.get_xlabel()
            # against the arc length from the wall's first point: 0 to the wall's length
            edges = steps[0].get_data().edges / plot_run.MM_PER_M
            assert edges[0] == 0.0
            assert edges[-1] == pytest.approx(data.length[on].sum(),
                                              abs=plot_run._profile_bin_width(data))


def test_depth_along_a_polyline_matches_its_elements(user_run, figures):
    """The profile of an open wall conserves its eroded volume (depth x length)."""
    data = plot_run.load_run(user_run)
    plot_run.plot_along_surface(data, "unused.png")
    (ax,) = [a for a in figures[0].axes if a.get_title().startswith("elbow_outer")]
    (step,) = [p for p in ax.patches if isinstance(p, StepPatch)]
    values = np.nan_to_num(step.get_data().values) / plot_run.UM_PER_M
    edges = step.get_data().edges / plot_run.MM_PER_M
    on = data.wall_index == data.names.index("elbow_outer")
    assert data.depth_m[on].sum() > 0.0
    assert np.sum(values * np.diff(edges)) == pytest.approx(
        np.sum(data.depth_m[on] * data.length[on]), rel=1e-9)


# --------------------------------------------------------------------------------------------
# 7c: the most eroded elements do not look like the duct walls
# --------------------------------------------------------------------------------------------


def test_most_eroded_element_is_not_drawn_in_the_wall_colour(user_run, figures):
    data = plot_run.load_run(user_run)
    plot_run.plot_erosion_map(data, "unused.png")
    ax = figures[0].axes[0]
    (lc,) = [c for c in ax.collections if isinstance(c, LineCollection)
             and c.get_array() is not None]
    colours = lc.to_rgba(lc.get_array())[:, :3]
    top = colours[int(np.argmax(lc.get_array()))]
    wall = np.array(to_rgba(plot_run.SIDE_STYLE["wall"]["color"])[:3])
    none = np.array(to_rgba(plot_run._ZERO_COLOUR)[:3])
    assert np.linalg.norm(top - wall) > MIN_COLOUR_DISTANCE
    assert np.all(np.linalg.norm(colours - wall, axis=1) > MIN_COLOUR_DISTANCE)
    assert np.all(np.linalg.norm(colours - none, axis=1) > MIN_COLOUR_DISTANCE)


# --------------------------------------------------------------------------------------------
# 7d: the paper's labels only on the paper's case
# --------------------------------------------------------------------------------------------


def test_user_case_gets_neutral_titles_and_file_names(user_run, figures, tmp_path):
    files = plot_run.plot_all(user_run, tmp_path)
    assert set(files) == set(plot_run.CASE_FIGURE_FILES)
    assert {p.name for p in files.values()} == {"domain.png", "erosion_map.png",
                                                "erosion_along_surface.png",
                                                "erosion_histogram.png"}
    for fig in figures:
        text = _titles(fig)
        for paper_word in ("Fig.", "cascade", "blade", "rows"):
            assert paper_word not in text, (paper_word, text)
    assert "duct_airfoil" in _titles(figures[0])


def _cascade_config(overrides=()) -> dict:
    cfg, _ = load_run_config("cascade", list(overrides))
    return json.loads(cfg.model_dump_json())


def test_is_paper_case():
    assert plot_run.is_paper_case(_cascade_config())
    assert plot_run.is_paper_case(_cascade_config(["injection.parcels=40"]))
    older = _cascade_config()
    del older["walls"][0]["points"]  # a run file from before a key with a default
    assert plot_run.is_paper_case(older)
    renamed = _cascade_config()
    renamed["name"] = "my_cascade"
    assert not plot_run.is_paper_case(renamed)
    moved = _cascade_config()
    moved["walls"][0]["chord"] = 2.0e-3
    assert not plot_run.is_paper_case(moved)
    cfg, _ = load_run_config(str(CASE), ['name="cascade"'])
    assert not plot_run.is_paper_case(json.loads(cfg.model_dump_json()))
    assert not plot_run.is_paper_case({})
