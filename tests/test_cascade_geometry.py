"""The built-in cascade is the paper's (Section IX): leading edges at x = -0.75 mm (rotor) and
x = 0.1 mm (stator), 0.9 mm apart, the stator row raised by ``row_offset``; 0 gives the rows
level with each other (the cascade before issue 14), and few particles hit the stator."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import particle_erosion as pe
from particle_erosion.config import load_run_config
from particle_erosion.domain import Domain
from particle_erosion.errors import InputError
from particle_erosion.geometry.case_walls import build_case_walls
from particle_erosion.geometry.naca import naca4_airfoil

MM = 1e-3
"""m per mm."""
LE_DISTANCE = 0.9 * MM
"""The paper's distance between the rotor's and the stator's leading edges (m)."""
ROTOR_LE_X, STATOR_LE_X = -0.75 * MM, 0.1 * MM
"""The paper's leading-edge positions in x (m)."""
PITCH = 0.8 * MM
"""Vertical distance between the blades of a row (m)."""
GEOMETRY_RTOL = 1e-12
"""Round-off of the geometry: a few ulps of a millimetre-sized coordinate (relative)."""


def _walls(overrides=()):
    cfg, _ = load_run_config("cascade", list(overrides))
    walls = build_case_walls(cfg, Domain.from_config(cfg.domain), margin=0.0).primary
    specs = {spec.name: spec for spec in cfg.walls}
    return cfg, {w.name: w for w in walls.walls}, specs


def _leading_edges(overrides=()):
    """Leading edge (m) of each blade, by name (``rotor[k]``, ``stator[k]``)."""
    _, walls, specs = _walls(overrides)
    out = {}
    for name, wall in walls.items():
        spec = specs[name.split("[")[0]]
        out[name] = wall.points[spec.points - 1]   # NACA layout: LE at n_points - 1
    return out


def test_leading_edges_are_the_papers_distance_apart():
    le = _leading_edges()
    for k in range(3):
        rotor, stator = le[f"rotor[{k}]"], le[f"stator[{k}]"]
        assert np.linalg.norm(stator - rotor) == pytest.approx(LE_DISTANCE, rel=GEOMETRY_RTOL)
        assert rotor[0] == pytest.approx(ROTOR_LE_X, rel=GEOMETRY_RTOL)
        assert stator[0] == pytest.approx(STATOR_LE_X, rel=GEOMETRY_RTOL)
        # the stator row is raised (docs/cascade.md), by sqrt(0.9^2 - 0.85^2) mm
        offset = math.sqrt(LE_DISTANCE**2 - (STATOR_LE_X - ROTOR_LE_X) ** 2)
        assert stator[1] - rotor[1] == pytest.approx(offset, rel=GEOMETRY_RTOL)
        assert rotor[1] == pytest.approx(-PITCH + k * PITCH, abs=GEOMETRY_RTOL * MM)


def test_row_offset_zero_gives_the_aligned_rows_exactly():
    cfg, walls, _ = _walls(["walls.1.row_offset=0"])
    for k in range(3):
        old = naca4_airfoil("6405", 101, 0.7 * MM, -20.0, (0.1e-3, -0.8e-3 + k * 0.8e-3),
                            mirror=True)
        np.testing.assert_array_equal(walls[f"stator[{k}]"].points, old.points)
    le = _leading_edges(["walls.1.row_offset=0"])
    assert np.linalg.norm(le["stator[0]"] - le["rotor[0]"]) == pytest.approx(0.85 * MM,
                                                                             rel=GEOMETRY_RTOL)


def test_default_rotor_is_unchanged_by_the_offset():
    _, new, _ = _walls()
    _, old, _ = _walls(["walls.1.row_offset=0"])
    for k in range(3):
        np.testing.assert_array_equal(new[f"rotor[{k}]"].points, old[f"rotor[{k}]"].points)


@pytest.mark.parametrize("value", ["0.8e-3", "-1e-3"])
def test_row_offset_of_a_pitch_or_more_is_refused(value):
    with pytest.raises(InputError, match=r"row_offset: .* is not allowed for wall 'stator'"):
        load_run_config("cascade", [f"walls.1.row_offset={value}"])


def test_row_offset_must_be_finite():
    with pytest.raises(InputError, match="row_offset"):
        load_run_config("cascade", ["walls.1.row_offset=nan"])


PARCELS = 1000
"""A reduced cascade (the default has 20 000 parcels): about a second of run time."""
STATOR_EROSION_SHARE_MAX = 0.05
"""The paper's "few hit the stator": at most 5 % of the erosion on the stator (the seed's
geometry gives 1.6-2.1 % over seeds 1-4 at 500-2000 parcels, the aligned rows 14-17 %)."""
STATOR_IMPACT_SHARE_MAX = 0.35
"""At most 35 % of the impacts on the stator (seed's geometry 26-30 %, aligned rows 43-44 %)."""


def _shares(tmp_path, overrides):
    result = pe.run_case("cascade", {"injection.parcels": PARCELS, **overrides},
                         out=tmp_path, figures=False)
    rows = json.loads((result.folder / "summary.json").read_text())["walls"]
    impacts = {r["wall"]: 0 for r in rows}
    erosion = dict(impacts)
    for r in rows:
        impacts[r["wall"]] += r["impacts"]
        erosion[r["wall"]] += r["erosion_kg"]
    suction = {r["wall"]: r for r in rows if r["side"] == "suction"}
    return ({w: v / sum(impacts.values()) for w, v in impacts.items()},
            {w: v / sum(erosion.values()) for w, v in erosion.items()},
            suction["rotor"]["erosion_kg"] / sum(erosion.values()))


def test_few_particles_hit_the_stator(tmp_path):
    impacts, erosion, rotor_suction = _shares(tmp_path, {})
    assert 0.0 < erosion["stator"] < STATOR_EROSION_SHARE_MAX
    assert 0.0 < impacts["stator"] < STATOR_IMPACT_SHARE_MAX
    assert rotor_suction > 0.5   # most erosion on the rotor's suction side, as in the paper


def test_aligned_rows_fail_the_papers_few_on_the_stator(tmp_path):
    """The bound above separates the geometries: the aligned rows put the stator's leading
    edges in the rotor row's straight-through gaps."""
    impacts, erosion, _ = _shares(tmp_path, {"walls.1.row_offset": 0.0})
    assert erosion["stator"] > 2 * STATOR_EROSION_SHARE_MAX
    assert impacts["stator"] > STATOR_IMPACT_SHARE_MAX
