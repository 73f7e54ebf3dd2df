"""Issue 14, defect 4: each impact's erosion spread over its contact footprint.

The footprint runs along the wall from the contact point at onset to the contact point at the
contact's end (the centres ``x_onset``, ``x_end`` projected onto the wall); the erosion is
shared uniformly along it (``erosion.spread``). On a flat plate the projection is the plate's
own coordinate, so the expected shares are computed here independently of the walk along the
elements that ``erosion.spread`` does.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from particle_erosion.config import load_run_config, load_run_config_from_dict
from particle_erosion.erosion.maps import element_erosion
from particle_erosion.erosion.spread import (
    FootprintShares,
    WallChain,
    event_shares,
    footprint_shares,
    periodic_shifts,
)
from particle_erosion.geometry.walls import Wall, WallSet
from particle_erosion.runner import elements_of
from particle_erosion.simulation import Simulation

PLATE = Path(__file__).parent / "cases" / "plate.toml"
"""50 um quartz at 76.2 m/s in vacuum (tests/cases); here onto a plate of our own."""

PLATE_ANGLE_DEG = 20.0
"""Inclination of the plate to the (horizontal) injection velocity: the impact angle (deg);
oblique, so the contact point slides 40 um along the plate."""

PLATE_START = np.array([-1.3e-3, -0.45e-3])
"""First point of the plate (m)."""

PLATE_LENGTH = 2.8e-3
"""Length of the plate (m)."""

PLATE_TANGENT = np.array([math.cos(math.radians(PLATE_ANGLE_DEG)),
                          math.sin(math.radians(PLATE_ANGLE_DEG))])

COARSEST_ELEMENTS = 100
"""Elements of the coarsest plate (28 um each, about the footprint); halved three times."""

SAMPLE_SPACING = 0.25e-6
"""Spacing (m) of the fixed arc-length grid the depth profiles are sampled on (finer than the
finest element, 3.5 um)."""


def _plate_case(cuts: np.ndarray | int, parcels: int = 8):
    """The plate case with the plate cut into ``cuts`` equal elements (an int), or at the arc
    lengths ``cuts`` (m, an array)."""
    data = tomllib.loads(PLATE.read_text())
    s = (np.linspace(0.0, PLATE_LENGTH, cuts + 1) if isinstance(cuts, int)
         else np.r_[0.0, np.asarray(cuts, dtype=float), PLATE_LENGTH])
    data["walls"][0]["points"] = (PLATE_START + s[:, None] * PLATE_TANGENT).tolist()
    data["injection"]["parcels"] = parcels
    return load_run_config_from_dict(data, [])


def _run(cfg) -> Simulation:
    sim = Simulation(cfg)
    sim.run()
    return sim


def _plate_s(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Arc length along the plate (m) of the centres' projections."""
    return (np.column_stack([x, y]) - PLATE_START) @ PLATE_TANGENT


def _profile(depth: np.ndarray) -> np.ndarray:
    """Per-element depth of equal elements sampled on the fixed grid."""
    s = (np.arange(int(PLATE_LENGTH / SAMPLE_SPACING)) + 0.5) * SAMPLE_SPACING
    return depth[np.minimum((s / (PLATE_LENGTH / depth.size)).astype(int), depth.size - 1)]


@pytest.fixture(scope="module")
def refined_plates():
    """The plate at 100, 200, 400 and 800 elements: each run's simulation."""
    return [_run(_plate_case(COARSEST_ELEMENTS * 2**k)) for k in range(4)]


def _successive_l1(profiles: list[np.ndarray]) -> np.ndarray:
    """L1 norms (m^2: depth times arc length) of the differences of successive profiles."""
    return np.array([np.sum(np.abs(q - p)) * SAMPLE_SPACING
                     for p, q in zip(profiles[:-1], profiles[1:], strict=True)])


def _footprint_profile(sim: Simulation) -> np.ndarray:
    """The limit profile on the fixed grid: each impact's erosion spread evenly between the
    projections of its centres at onset and end onto the plate (m of depth)."""
    ev = sim.events.columns()
    s = (np.arange(int(PLATE_LENGTH / SAMPLE_SPACING)) + 0.5) * SAMPLE_SPACING
    s0 = _plate_s(ev["x_onset"], ev["y_onset"])
    s1 = _plate_s(ev["x_end"], ev["y_end"])
    lo, hi = np.minimum(s0, s1), np.maximum(s0, s1)
    height = ev["erosion"] / (sim.cfg.erosion.target_density * (hi - lo) * sim.cfg.erosion.span)
    return np.sum(np.where((s >= lo[:, None]) & (s < hi[:, None]), height[:, None], 0.0), axis=0)


def test_depth_profile_converges_as_the_plate_is_refined(refined_plates):
    """Halving the elements three times (28 to 3.5 um against a 40 um footprint): the spread
    depth profile's successive differences shrink, and so does its distance to the limit
    profile of the footprints (about halving: only the elements at the footprints' ends are
    partly covered), its largest depth that of the limit; the onset assignment's differences
    do not shrink (each impact a spike one element wide, ever taller)."""
    spread, onset = [], []
    for sim in refined_plates:
        w = sim.walls.primary
        assert len(sim.events) == 8
        spread.append(_profile(elements_of(sim)["depth_m"]))
        ev = sim.events.columns()
        onset.append(_profile(element_erosion(
            ev, w.n_segments, np.asarray(w.length), sim.cfg.erosion.target_density,
            sim.cfg.erosion.span, sim.injected_mass())["depth_m"]))
    d_spread, d_onset = _successive_l1(spread), _successive_l1(onset)
    norm = np.sum(spread[0]) * SAMPLE_SPACING
    assert np.all(d_spread[1:] < 0.7 * d_spread[:-1]), d_spread / norm
    assert np.all(d_onset[1:] > 0.8 * d_onset[:-1]), d_onset / norm
    assert np.all(np.diff([p.max() for p in onset]) > 0.0)
    for sim in refined_plates[1:]:  # the impacts themselves do not depend on the elements
        np.testing.assert_allclose(sim.events.columns()["x_end"],
                                   refined_plates[0].events.columns()["x_end"], rtol=0,
                                   atol=1e-15)
    limit = _footprint_profile(refined_plates[0])
    error = np.array([np.sum(np.abs(p - limit)) * SAMPLE_SPACING for p in spread]) / norm
    assert np.all(error[1:] < 0.7 * error[:-1]) and error[-1] < 0.1, error
    assert spread[-1].max() == pytest.approx(limit.max(), rel=1e-9)


def test_spread_keeps_the_total_eroded_mass(refined_plates):
    """The shares of each event sum to one: the elements' total is the events' total to
    round-off, for every model."""
    sim = refined_plates[-1]
    ev = sim.events.columns()
    el = elements_of(sim)
    assert el["erosion_kg"].sum() == pytest.approx(ev["erosion"].sum(), rel=1e-13)
    assert el["erosion_kg_work"].sum() == pytest.approx(ev["erosion"].sum(), rel=1e-13)
    shares = event_shares(ev, WallChain.of(sim.walls.primary))
    np.testing.assert_allclose(np.bincount(shares.event, weights=shares.fraction), 1.0,
                               rtol=0, atol=1e-14)
    # the footprints are those of the centres' projections: 8 elements of 3.5 um or more
    width = np.abs(_plate_s(ev["x_end"], ev["y_end"]) - _plate_s(ev["x_onset"], ev["y_onset"]))
    assert np.all(width > 20e-6) and np.all(width < 60e-6)
    assert np.all(np.bincount(shares.event) >= 6)


def test_end_point_is_the_centre_where_the_contact_ends(refined_plates):
    """``x_end``, ``y_end`` (written by the engine where it closes a contact) are the centre
    where the overlap is back to zero: one radius from the plate, as the onset centre is, and
    downstream of it (the contact slides along the plate's direction)."""
    ev = refined_plates[-1].events.columns()
    normal = np.array([-PLATE_TANGENT[1], PLATE_TANGENT[0]])
    for at in ("onset", "end"):
        x = np.column_stack([ev[f"x_{at}"], ev[f"y_{at}"]])
        np.testing.assert_allclose((x - PLATE_START) @ normal, ev["diameter"] / 2, rtol=1e-12)
    slide = _plate_s(ev["x_end"], ev["y_end"]) - _plate_s(ev["x_onset"], ev["y_onset"])
    assert np.all(slide > 20e-6)


def test_footprint_across_a_vertex_is_shared_by_length():
    """A plate cut at 30 % of one impact's footprint: its erosion is shared 0.3 / 0.7 between
    the two elements (uniform along the footprint), the end point recorded by the engine."""
    one = _run(_plate_case(1, parcels=1)).events.columns()
    s0 = _plate_s(one["x_onset"], one["y_onset"])[0]
    s1 = _plate_s(one["x_end"], one["y_end"])[0]
    assert s1 - s0 > 20e-6  # slides forward along the plate
    sim = _run(_plate_case(np.array([s0 + 0.3 * (s1 - s0)]), parcels=1))
    ev = sim.events.columns()
    assert len(sim.events) == 1 and ev["element"][0] == 0
    s0, s1 = _plate_s(ev["x_onset"], ev["y_onset"])[0], _plate_s(ev["x_end"], ev["y_end"])[0]
    cut = np.asarray(sim.walls.primary.length)[0]
    share = (cut - s0) / (s1 - s0)
    assert share == pytest.approx(0.3, abs=1e-6)
    kg = elements_of(sim)["erosion_kg"]
    np.testing.assert_allclose(kg, ev["erosion"][0] * np.array([share, 1.0 - share]),
                               rtol=1e-12)


def _square() -> WallSet:
    """A 1 mm square (counter-clockwise: segment 0 the bottom side, 3 the left, which ends at
    vertex 0) and an open two-segment polyline."""
    return WallSet([Wall("square", np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) * 1e-3, True),
                    Wall("bend", np.array([[2, 0], [3, 0], [4, 0]]) * 1e-3, False)])


R = 20e-6
"""Particle radius of the synthetic events (m)."""


def test_footprint_wraps_round_vertex_zero_of_a_closed_wall():
    """Onset 0.1 mm along the square's bottom side, end beside its left side 0.05 mm above
    vertex 0: 2/3 on segment 0, 1/3 on segment 3 (the last), the short way round."""
    w = _square()
    x_on, x_end = np.array([[0.1e-3, -R]]), np.array([[-R, 0.05e-3]])
    for chain in (WallChain.of(w), WallChain.from_segments(w.a, w.b, w.wall_index)):
        sh = footprint_shares(np.array([0]), x_on, x_end, chain)
        got = dict(zip(sh.element.tolist(), sh.fraction.tolist(), strict=True))
        assert got == pytest.approx({0: 2.0 / 3.0, 3: 1.0 / 3.0}, rel=1e-12)
    # and backwards, from the left side onto the bottom one
    sh = footprint_shares(np.array([3]), x_end, x_on, WallChain.of(w))
    got = dict(zip(sh.element.tolist(), sh.fraction.tolist(), strict=True))
    assert got == pytest.approx({0: 2.0 / 3.0, 3: 1.0 / 3.0}, rel=1e-12)


def test_run_file_chain_finds_closed_and_open_walls():
    """The run file's ``/walls`` (a, b, wall index) give the same neighbours as the wall set."""
    w = _square()
    chain = WallChain.from_segments(w.a, w.b, w.wall_index)
    np.testing.assert_array_equal(chain.prev, w.prev)
    np.testing.assert_array_equal(chain.next, w.next)
    np.testing.assert_array_equal(chain.prev, [3, 0, 1, 2, -1, 4])


def test_footprint_on_an_open_wall_stops_at_its_end():
    """An open wall: a footprint from 0.8 mm along its last segment to past its end vertex is
    all on that segment; one across its middle vertex is shared by length."""
    chain = WallChain.of(_square())
    x_on = np.array([[3.8e-3, R], [2.9e-3, R]])
    x_end = np.array([[4.3e-3, 0.1e-3], [3.05e-3, R]])
    sh = footprint_shares(np.array([5, 4]), x_on, x_end, chain)
    np.testing.assert_allclose(sh.per_element(np.array([1.0, 0.0])), [0, 0, 0, 0, 0, 1])
    np.testing.assert_allclose(sh.per_element(np.array([0.0, 1.0])),
                               [0, 0, 0, 0, 0.1 / 0.15, 0.05 / 0.15], rtol=1e-12)


def _brute_force_shares(k0: int, x_on: np.ndarray, x_end: np.ndarray, a: np.ndarray,
                        b: np.ndarray) -> np.ndarray:
    """Shares of one footprint on an open polyline ``a``-``b``, by the global closest point
    of the whole polyline (not a walk) and the overlap of the footprint with each segment."""
    length = np.hypot(*(b - a).T)
    start = np.r_[0.0, np.cumsum(length)[:-1]]

    def arc(q: np.ndarray, only: int | None = None) -> float:
        d = b - a
        t = np.clip(np.einsum("ij,ij->i", q - a, d) / length**2, 0.0, 1.0)
        dist = np.hypot(*(q - a - t[:, None] * d).T)
        k = int(np.argmin(dist)) if only is None else only
        return start[k] + t[k] * length[k]

    lo, hi = sorted((arc(x_on, only=k0), arc(x_end)))
    over = np.clip(np.minimum(hi, start + length) - np.maximum(lo, start), 0.0, None)
    return over / over.sum()


@pytest.mark.parametrize("inside", [True, False])
def test_footprint_along_a_curved_wall_matches_the_closest_point(inside):
    """A particle sliding 30 degrees along a 90-degree arc of 1 mm radius in 40 segments, on its
    concave (inside) or convex side: the walk from the onset element finds the same end point
    as the closest point of the whole arc, and the shares are the footprint's length on each
    segment."""
    theta = np.linspace(0.0, 0.5 * np.pi, 41)
    pts = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
    w = WallSet([Wall("arc", pts, False)])
    rc = 1e-3 - R if inside else 1e-3 + R
    rng = np.random.default_rng(7)
    for _ in range(10):
        t0 = rng.uniform(0.05, 1.0)
        t1 = t0 + np.radians(30.0) * rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 1.0)
        t1 = float(np.clip(t1, 0.0, 0.5 * np.pi))
        x_on = rc * np.array([[np.cos(t0), np.sin(t0)]])
        x_end = rc * np.array([[np.cos(t1), np.sin(t1)]])
        k0 = int(np.searchsorted(theta, t0) - 1)
        sh = footprint_shares(np.array([k0]), x_on, x_end, WallChain.of(w))
        want = _brute_force_shares(k0, x_on[0], x_end[0], np.asarray(w.a), np.asarray(w.b))
        np.testing.assert_allclose(sh.per_element(np.ones(1)), want, rtol=1e-9, atol=1e-12)
        assert np.count_nonzero(want) >= 3


def test_footprint_on_a_ghost_copy_and_across_a_periodic_side():
    """A contact with a ghost copy (centres one period away from the primary wall), and one
    whose end was wrapped across the periodic side: the same shares as on the primary wall."""
    chain = WallChain.of(_square())
    period = np.array([0.0, 5e-3])
    x_on, x_end = np.array([[0.1e-3, -R]]), np.array([[-R, 0.05e-3]])
    want = footprint_shares(np.array([0]), x_on, x_end, chain)
    shifts = periodic_shifts([period])
    for d_on, d_end in ((period, period), (-period, -period), (np.zeros(2), period)):
        got = footprint_shares(np.array([0]), x_on + d_on, x_end + d_end, chain, shifts)
        np.testing.assert_array_equal(got.element, want.element)
        np.testing.assert_allclose(got.fraction, want.fraction, rtol=1e-12)


def test_no_end_point_keeps_the_onset_element():
    """Without an end point (NaN, or a table without ``x_end``) and for a normal impact (end
    where it began) the whole impact stays on its onset element."""
    chain = WallChain.of(_square())
    x_on = np.array([[0.5e-3, -R], [0.5e-3, -R]])
    x_end = np.array([[np.nan, np.nan], [0.5e-3, -R]])
    sh = footprint_shares(np.array([0, 0]), x_on, x_end, chain)
    np.testing.assert_array_equal(sh.per_element(np.array([1.0, 2.0])), [3, 0, 0, 0, 0, 0])
    ev = {"element": np.array([1]), "x_onset": np.array([1e-3 + R]),
          "y_onset": np.array([0.5e-3])}
    sh = event_shares(ev, chain)
    np.testing.assert_array_equal(sh.element, [1])
    base = FootprintShares.onset(np.array([2, 2, 5]), 6)
    np.testing.assert_array_equal(base.per_element(np.array([1.0, 2.0, 4.0])),
                                  [0, 0, 3, 0, 0, 4])


def test_cascade_footprints_stay_on_their_wall_and_keep_the_mass():
    """The cascade (closed blades, periodic ghosts), 50 parcels: every share on the wall of
    its event, footprints short (a wrong ghost shift would make them a pitch long), and the
    elements' total the events' total."""
    cfg, _ = load_run_config("cascade", ["injection.parcels=50"])
    sim = _run(cfg)
    ev = sim.events.columns()
    w = sim.walls.primary
    shares = event_shares(ev, WallChain.of(w), np.unique(sim.walls.shift, axis=0))
    assert len(sim.events) > 20
    np.testing.assert_array_equal(np.asarray(w.wall_index)[shares.element],
                                  np.asarray(ev["wall"])[shares.event])
    length = np.asarray(w.length)
    reach = np.bincount(shares.event, weights=length[shares.element])
    assert reach.max() < 0.3e-3
    el = elements_of(sim)
    assert el["erosion_kg"].sum() == pytest.approx(ev["erosion"].sum(), rel=1e-12)
