"""Tests of the run figures: every PNG is written from a real (tiny) run file, and the
measures of erosion concentration and the helpers behave on hand cases."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from particle_erosion import plot_run
from particle_erosion.config import load_run_config
from particle_erosion.runner import run_case

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MIN_PNG_BYTES = 5 * 1024
FIGURE_KEYS = {"fig5a_domain", "fig5b_erosion", "erosion_along_surface", "erosion_histogram"}


def assert_png(path: Path, min_bytes: int = MIN_PNG_BYTES) -> None:
    """``path`` exists, starts with the PNG signature and is larger than ``min_bytes``."""
    assert path.is_file()
    with open(path, "rb") as fh:
        assert fh.read(len(PNG_SIGNATURE)) == PNG_SIGNATURE
    assert path.stat().st_size > min_bytes


@pytest.fixture(scope="module")
def run_file(tmp_path_factory) -> Path:
    """A run file of the cascade case with 40 parcels (a few seconds)."""
    out = tmp_path_factory.mktemp("cascade")
    cfg, _ = load_run_config("cascade", ["injection.parcels=40"])
    run_case(cfg, out, figures=False)
    path = out / "run.h5"
    assert path.is_file()
    return path


def test_plot_all_writes_every_png(run_file, tmp_path):
    out = tmp_path / "figs"
    files = plot_run.plot_all(run_file, out)
    assert set(files) == FIGURE_KEYS
    for key, path in files.items():
        assert path == out / plot_run.FIGURE_FILES[key]
        assert_png(path)


def test_load_run_reads_the_tiny_run(run_file):
    data = plot_run.load_run(run_file)
    n = data.a.shape[0]
    assert data.erosion_kg.shape == (n,) and data.depth_m.shape == (n,)
    assert data.families == ["rotor", "stator"]
    assert set(data.side) <= {"suction", "pressure", "trailing_edge"}
    assert data.n_events == int(data.impacts.sum()) > 0
    assert data.erosion_kg.sum() > 0.0
    assert data.trajectories.ndim == 3 and data.trajectories.shape[2] == 2
    assert data.particle_diameter == pytest.approx(40e-6)


def test_cascade_keeps_the_papers_labels(run_file, tmp_path, monkeypatch):
    """The paper's cascade: Fig. 5a/5b titles and file names, LE marks, rows."""
    titles = []

    def keep_titles(fig, path):
        titles.append("\n".join([ax.get_title() for ax in fig.axes]
                                + ([fig._suptitle.get_text()] if fig._suptitle else [])))
        return path

    monkeypatch.setattr(plot_run, "_save", keep_titles)
    assert plot_run.load_run(run_file).paper_case
    files = plot_run.plot_all(run_file, tmp_path)
    assert files["fig5a_domain"].name == "fig5a_domain.png"
    assert files["fig5b_erosion"].name == "fig5b_erosion.png"
    assert titles[0].startswith("Fig. 5a: domain of the cascade case")
    assert titles[1].startswith("Fig. 5b: erosion per wall element")
    assert "rotor: 3 rows" in titles[2] and "each row of the cascade" in titles[2]


def test_plot_all_with_almost_no_impacts(tmp_path):
    """A run stopped after a few steps (no erosion yet) still gives every figure."""
    cfg, _ = load_run_config("cascade", ["injection.parcels=40"])
    result = run_case(cfg, tmp_path, max_steps=3, figures=True)
    assert FIGURE_KEYS <= set(result.files)
    for key in FIGURE_KEYS:
        assert_png(result.files[key], min_bytes=0)


# --------------------------------------------------------------------------------------------
# erosion_concentration
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 7, 10, 1206])
def test_concentration_uniform_is_even_wear(n):
    c = plot_run.erosion_concentration(np.full(n, 3.0e-12))
    assert c["gini"] == pytest.approx(0.0, abs=1e-12)
    assert c["top_share"] == pytest.approx(0.1, rel=1e-12)
    assert c["max_over_median"] == pytest.approx(1.0)
    assert c["n"] == n and c["n_eroded"] == n


@pytest.mark.parametrize("n", [10, 100, 10_000])
def test_concentration_one_element_has_everything(n):
    x = np.zeros(n)
    x[n // 3] = 5.0
    c = plot_run.erosion_concentration(x)
    assert c["gini"] == pytest.approx(1.0 - 1.0 / n, rel=1e-12)
    assert c["top_share"] == pytest.approx(1.0)
    assert c["n_eroded"] == 1
    assert c["max_over_median"] == pytest.approx(1.0)  # median over the eroded elements


def test_concentration_gini_tends_to_one():
    ginis = [plot_run.erosion_concentration(np.r_[np.zeros(n - 1), 1.0])["gini"]
             for n in (10, 100, 1000)]
    assert ginis == sorted(ginis)
    assert ginis[-1] > 0.998


def test_concentration_hand_case():
    """Values 1, 2, 3, 4 (total 10): Gini 0.25; top 10 % = 0.4 of the largest element."""
    c = plot_run.erosion_concentration([3.0, 1.0, 4.0, 2.0])
    # sum_ij |x_i - x_j| = 20 over 2 n^2 mean = 2 * 16 * 2.5 = 80
    assert c["gini"] == pytest.approx(20.0 / 80.0)
    assert c["top_share"] == pytest.approx(0.4 * 4.0 / 10.0)
    assert c["max_over_median"] == pytest.approx(4.0 / 2.5)


def test_concentration_matches_pairwise_gini():
    rng = np.random.default_rng(3)
    x = rng.lognormal(size=200) * (rng.random(200) < 0.6)
    c = plot_run.erosion_concentration(x)
    pairwise = np.abs(x[:, None] - x[None, :]).sum() / (2.0 * x.size**2 * x.mean())
    assert c["gini"] == pytest.approx(pairwise, rel=1e-10)
    assert c["top_share"] == pytest.approx(np.sort(x)[-20:].sum() / x.sum(), rel=1e-12)


def test_concentration_undefined_without_erosion():
    c = plot_run.erosion_concentration(np.zeros(5))
    assert c["n_eroded"] == 0
    assert all(math.isnan(c[k]) for k in ("gini", "top_share", "max_over_median"))
    assert math.isnan(plot_run.erosion_concentration([])["gini"])


@pytest.mark.parametrize("bad", [[1.0, -1e-30], [1.0, np.nan], [np.inf]])
def test_concentration_rejects_bad_values(bad):
    with pytest.raises(ValueError):
        plot_run.erosion_concentration(bad)


def test_concentration_rejects_bad_fraction():
    with pytest.raises(ValueError):
        plot_run.erosion_concentration([1.0], top_fraction=0.0)


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def test_break_periodic_jumps_splits_wrapped_paths():
    xy = np.array([[0.0, 0.9], [0.1, 0.99], [0.2, -0.99], [0.3, -0.9], [np.nan, np.nan],
                   [0.4, -0.8]])
    out = plot_run.break_periodic_jumps(xy, width=3.0, height=2.0)
    assert out.shape == (7, 2)
    assert np.all(np.isnan(out[2]))  # inserted between the two sides of the wrap
    np.testing.assert_array_equal(out[[0, 1, 3, 4, 6]], xy[[0, 1, 2, 3, 5]])
    steps = np.abs(np.diff(out, axis=0))
    assert not np.any(steps[np.isfinite(steps)] > 1.0)


def test_break_periodic_jumps_keeps_smooth_paths():
    xy = np.column_stack([np.linspace(-1.0, 1.0, 50), np.linspace(0.0, 0.5, 50)])
    np.testing.assert_array_equal(plot_run.break_periodic_jumps(xy, 3.0, 2.0), xy)
    assert plot_run.break_periodic_jumps(np.zeros((0, 2)), 3.0, 2.0).shape == (0, 2)


def test_surface_profile_conserves_eroded_volume():
    rng = np.random.default_rng(7)
    length = rng.uniform(0.2, 3.0, 40)
    s = np.cumsum(length) - 0.5 * length
    depth = rng.random(40) * (rng.random(40) < 0.5)
    edges = np.linspace(0.0, length.sum(), 9)
    prof = plot_run.surface_profile(s, length, depth, edges)
    assert np.all(np.isfinite(prof))
    assert np.sum(prof * np.diff(edges)) == pytest.approx(np.sum(depth * length), rel=1e-12)


def test_surface_profile_uniform_depth_and_empty_bins():
    length = np.full(10, 1.0)
    s = np.arange(10) + 0.5
    prof = plot_run.surface_profile(s, length, np.full(10, 2.0), [0.0, 2.5, 10.0, 12.0])
    np.testing.assert_allclose(prof[:2], 2.0)
    assert math.isnan(prof[2])  # no element beyond s = 10
    with pytest.raises(ValueError):
        plot_run.surface_profile(s, length, s, [1.0, 1.0])


def test_family_of():
    assert plot_run.family_of("rotor[2]") == "rotor"
    assert plot_run.family_of("stator") == "stator"
