"""The vectorised flight of the Numba path (``engine.kernels``, hot slots): its polynomials
against NumPy, and its flights against the closed form of the flight under drag."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from particle_erosion.engine import kernels as kf  # noqa: E402
from particle_erosion.engine import layout as lay  # noqa: E402
from particle_erosion.gas.drag import SCHILLER_NAUMANN_EXPONENT  # noqa: E402

ULP = np.finfo(float).eps


def _rel(a, b):
    return np.max(np.abs(a / b - 1.0))


def test_exp_and_log_polynomials_to_a_few_ulp():
    """Against long-double references. ``exp(0.687 ln Re)`` carries ``ln Re``'s rounding
    times ``0.687 |ln Re|`` (up to ~10 at Re = 1e-6): a few ulp more."""
    x = np.linspace(-30.0, 30.0, 20001)
    assert _rel(np.array([kf.exp_poly(t) for t in x]), np.exp(x.astype(np.longdouble))) \
        < 4 * ULP
    z = np.geomspace(1e-300, 1e300, 20001)
    got = np.array([kf.log_poly(t) for t in z])
    ref = np.log(z.astype(np.longdouble))
    assert np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1.0)) < 4 * ULP
    re = np.geomspace(1e-6, 1e3, 20001)
    powed = np.array([kf.exp_poly(SCHILLER_NAUMANN_EXPONENT * kf.log_poly(t)) for t in re])
    exact = re.astype(np.longdouble) ** np.longdouble("0.687")
    assert _rel(powed, exact) < 16 * ULP


def test_expm1_and_phi2_series_over_the_drag_exponents_used():
    x = np.linspace(1e-12, kf.MAX_DRAG_EXPONENT, 20001)
    xl = x.astype(np.longdouble)
    assert _rel(np.array([kf.expm1_neg(t) for t in x]), np.expm1(-xl)) < 4 * ULP
    # phi2 = sum (-x)^k / (k + 2)!, summed in long double
    ref = np.zeros_like(xl)
    term = np.full_like(xl, 0.5)
    for k in range(30):
        ref += term
        term *= -xl / (k + 3)
    assert _rel(np.array([kf.phi2_series(t) for t in x]), ref) < 4 * ULP
    assert kf.expm1_neg(0.0) == 0.0 and kf.phi2_series(0.0) == 0.5


def _phi2_reference(z):
    """``(z - 1 + e^{-z}) / z^2`` in long double: its Taylor series below 1, else the closed
    form."""
    zl = np.asarray(z, dtype=np.longdouble)
    series = np.zeros_like(zl)
    term = np.full_like(zl, 0.5)
    for k in range(40):
        series += term
        term *= -zl / (k + 3)
    big = np.where(zl < 1.0, 1.0, zl)
    closed = (big - 1.0 + np.exp(-big)) / (big * big)
    return np.where(zl < 1.0, series, closed).astype(float)


def _flight_reference(x0, v0, u, k0, k1, h, g, law):
    """The closed form of a flight under drag of rate ``r`` (frozen over ``h``), a uniform gas
    ``u`` and gravity ``g``."""
    slip = np.hypot(*(u - v0).T)
    re = slip * k0
    f = np.where(re < 1000.0, 1.0 + 0.15 * re**0.687, 0.44 * re / 24.0) if law else 1.0
    r = f * k1
    rh = r * h
    reach = -np.expm1(-rh) / r
    gravity = g * (h * h * _phi2_reference(rh))[:, None]
    x1 = x0 + u * h[:, None] + (v0 - u) * reach[:, None] + gravity
    v1 = u + (v0 - u) * np.exp(-rh)[:, None] + g * reach[:, None]
    return x1, v1


def _hot_slots(n, rng, law_rh_large=0):
    """Hot slots of random particles (SI), in the layout of ``engine.driver.run_steps``."""
    c = np.zeros((kf.HOT_ROWS, n))
    c[lay.PX], c[lay.PY] = rng.uniform(-1e-3, 1e-3, (2, n))
    c[lay.VX], c[lay.VY] = rng.uniform(-80, 80, (2, n))
    d = rng.uniform(10e-6, 60e-6, n)
    c[lay.K0], c[lay.K1] = 1.225 * d / 1.81e-5, 18 * 1.81e-5 / (2650 * d * d)
    c[lay.UX], c[lay.UY] = rng.uniform(-5, 5, (2, n))
    c[lay.H] = rng.uniform(0.0, 2e-7, n)
    c[lay.BUD] = rng.choice([-np.inf, 1e-6, 1.0], n)
    c[lay.CON] = (rng.random(n) < 0.1).astype(float)
    return c, d


@pytest.mark.parametrize(("law", "straight"), [(0, False), (1, False), (1, True)])
def test_flight_hot_against_the_closed_form(law, straight):
    """Both loops of ``flight_hot``: the general one (gravity, a moving gas), and the straight
    one (neither), which carries ``ln Re`` instead of taking its logarithm."""
    rng = np.random.default_rng(3)
    n = 701
    c, _ = _hot_slots(n, rng)
    c[lay.H, :20] = 1.0  # drag exponents beyond the polynomials' range
    grav = (0.0, -9.81)
    if straight:
        grav = (0.0, 0.0)
        c[lay.UX], c[lay.UY] = 0.0, 0.0
        for q in range(n):
            kf.set_log_re(c, q)
    before = c.copy()
    kf.flight_hot(c, 0, n, grav[0], grav[1], law, 1.225, straight)
    x0 = before[[lay.PX, lay.PY]].T
    v0 = before[[lay.VX, lay.VY]].T
    u = before[[lay.UX, lay.UY]].T
    x1, v1 = _flight_reference(x0, v0, u, before[lay.K0], before[lay.K1], before[lay.H],
                               np.array(grav), law)
    travel = np.hypot(*(x1 - x0).T)
    verdict = c[lay.FAR]
    flown = verdict == kf.FLOWN
    slow = verdict == kf.SLOW
    refresh = verdict == kf.REFRESH
    assert flown.sum() > 100 and slow.sum() > 40 and refresh.sum() > 100
    # the verdicts: in contact or a large exponent -> scalar path; else the clearance decides
    assert np.all(slow[:20]) and np.all(slow[before[lay.CON] == 1.0])
    able = ~slow
    np.testing.assert_array_equal(flown[able], (travel < before[lay.BUD])[able])
    # flown slots take the closed form, the others keep their state and get it in OX..TRAVEL
    np.testing.assert_allclose(c[[lay.PX, lay.PY]].T[flown], x1[flown], rtol=0, atol=1e-16)
    np.testing.assert_allclose(c[[lay.VX, lay.VY]].T[flown], v1[flown], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(c[lay.BUD, flown], before[lay.BUD, flown] - travel[flown],
                               rtol=1e-12, atol=1e-18)
    for row in (lay.PX, lay.PY, lay.VX, lay.VY, lay.BUD):
        np.testing.assert_array_equal(c[row, ~flown], before[row, ~flown])
    np.testing.assert_allclose(c[[lay.OX, lay.OY]].T[refresh], x1[refresh], rtol=0, atol=1e-16)
    np.testing.assert_allclose(c[lay.TRAVEL, refresh], travel[refresh], rtol=1e-12, atol=1e-18)
    if straight:  # the carried ln Re is that of the new velocity (the slip decays as e^-rh)
        re1 = np.hypot(*v1.T) * before[lay.K0]
        np.testing.assert_allclose(c[lay.LRE, flown], np.log(re1[flown]), rtol=0, atol=1e-13)


def test_clearance_is_the_distance_grid_bound_less_the_radius():
    from particle_erosion.geometry.distance_grid import DistanceGrid
    from particle_erosion.geometry.walls import Wall, WallSet

    walls = WallSet([Wall("plate", np.array([[-1e-3, 0.0], [1e-3, 0.2e-3]]), False)])
    grid = DistanceGrid(walls, (-1.5e-3, -1.5e-3), (1.5e-3, 1.5e-3), 1e-5)
    rng = np.random.default_rng(5)
    pts = rng.uniform(-1.4e-3, 1.4e-3, (300, 2))
    got = np.array([kf.clearance(px, py, 2e-5, grid.distance, grid.lower, grid.spacing)
                    for px, py in pts])
    np.testing.assert_allclose(got, grid.lower_bound(pts) - 2e-5, rtol=0, atol=1e-18)
    # and it is a lower bound of the true gap
    a, b = np.array([-1e-3, 0.0]), np.array([1e-3, 0.2e-3])
    t = np.clip((pts - a) @ (b - a) / np.sum((b - a) ** 2), 0.0, 1.0)
    d = np.hypot(*(pts - (a + t[:, None] * (b - a))).T)
    assert np.all(got <= d - 2e-5 + 1e-12)


def test_a_chord_is_clear_where_the_clearances_at_its_ends_add_up_to_its_length():
    """``_near_chord``: a flight's chord beside a plate (y = 0) is declared clear only where it
    is (the exact gap along it stays positive), and the bound at its end clears chords that the
    start's bound alone does not (such as those leaving the wall)."""
    from particle_erosion.geometry.distance_grid import DistanceGrid
    from particle_erosion.geometry.walls import Wall, WallSet

    walls = WallSet([Wall("plate", np.array([[-1e-3, 0.0], [1e-3, 0.0]]), False)])
    grid = DistanceGrid(walls, (-1.5e-3, -1.5e-3), (1.5e-3, 1.5e-3), 1e-5)
    g = (grid.distance, grid.lower, grid.spacing)
    r = 20e-6
    rng = np.random.default_rng(3)
    n = 4000
    y0 = rng.uniform(r, r + 60e-6, n)
    ang = rng.uniform(-np.pi, np.pi, n)
    travel = rng.uniform(5e-6, 40e-6, n)
    x0 = rng.uniform(-0.3e-3, 0.3e-3, n)
    x1, y1 = x0 + travel * np.cos(ang), y0 + travel * np.sin(ang)
    near = np.array([kf._near_chord(x0[k], y0[k], x1[k], y1[k], travel[k], r, *g)
                     for k in range(n)])
    start_near = np.array([kf.clearance(x0[k], y0[k], r, *g) <= travel[k] for k in range(n)])
    gap = np.minimum(y0, y1) - r  # the plate's line: the chord's lowest point
    assert np.all(gap[~near] > 0.0)
    assert np.all(near <= start_near)  # never nearer than the start's bound says
    cleared = start_near & ~near
    assert np.count_nonzero(cleared) > 0.1 * np.count_nonzero(start_near)
    # on a node the start's bound is exact: 10 um of gap, 20 um of travel away from the wall
    assert kf.clearance(0.0, 3e-5, r, *g) == pytest.approx(1e-5, abs=1e-15)
    assert not kf._near_chord(0.0, 3e-5, 12e-6, 3e-5 + 16e-6, 20e-6, r, *g)
    assert kf._near_chord(0.0, 3e-5, 20e-6, 3e-5, 20e-6, r, *g)  # parallel: tested


def test_sides_scan_flags_the_slots_outside_or_not_finite():
    rng = np.random.default_rng(8)
    n = 300
    c, _ = _hot_slots(n, rng)
    c[lay.CON, :15] = 0.0
    c[lay.PX, :10] = 2e-3  # outside the box
    c[lay.VY, 10:15] = np.nan
    c[lay.CON, 15:20] = kf.DEAD
    c[lay.CON, 20:25] = 1.0
    c[lay.PX, 20:25] = -2e-3  # outside but in contact: sides do not apply
    stall2 = 10.0**2
    s2, moving = kf.sides_scan(c, 0, n, -1.5e-3, 1.5e-3, -1.5e-3, 1.5e-3, stall2)
    flag = c[lay.TRAVEL] == 1.0
    assert np.all(flag[:15]) and not np.any(flag[15:])
    w2 = c[lay.VX] ** 2 + c[lay.VY] ** 2
    counted = np.ones(n, bool)
    counted[:20] = False
    np.testing.assert_allclose(c[lay.OX, counted], w2[counted], rtol=1e-15)  # FMA
    assert np.all(c[lay.OX, ~counted] == -1.0)
    assert s2 == np.max(c[lay.OX, counted])
    assert moving == np.count_nonzero(w2[counted] >= stall2)


def _settle_inputs(x, v, remaining, diam, p, t, grid, cells):
    """``settle_slots``' containers (``engine.state``) of a small case: particles ``x``, ``v``,
    ``remaining``, ``diam`` with the contact state of ``ParticleArrays`` ``p``, wall tables
    ``t``, distance grid ``grid`` and cell grid ``cells``."""
    from particle_erosion.engine import state as es

    n = x.shape[0]
    parts = es.Particles(x, v, diam, p.mass, 2650.0, p.status, remaining, np.zeros((n, 2)),
                         p.t_inject, p.exit_side)
    con = es.Contacts(p.in_contact, p.c_slots, p.c_element, p.c_wall, p.c_normal, p.c_stretch,
                      p.c_v_in, p.c_n_in, p.c_x_in, p.c_steps, p.cf)
    walls = es.Walls(t["a"], t["b"], t["tang"], t["normal"], t["length"], t["seg_closed"],
                     t["end_vertex"], t["vert"], t["v_in"], t["v_out"], t["v_closed"],
                     t["n_mid"], np.zeros(t["a"].shape[0], dtype=np.int64),
                     np.zeros(1, dtype=np.int64))
    dist = es.DistanceField(grid.distance, grid.lower, float(grid.spacing))
    cg = es.Cells(cells.lower, cells.cell, cells.nx, cells.ny, cells.start, cells.items)
    return parts, con, walls, dist, cg


def test_settle_slots_never_carries_a_clearance_it_does_not_have():
    """Slots whose carried clearance ran out, beside a plate (y = 0): far from it (the grid's
    clearance covers the flight: carried on, less the travel), within reach but flying
    parallel to it (swept test, no hit: flown, and no clearance carried, whatever it carried
    before; once it kept its old one, and a later, shorter step let it into the wall), and on
    a collision course (left to the scalar path, state written back)."""
    from particle_erosion.geometry.distance_grid import DistanceGrid
    from particle_erosion.geometry.walls import Wall, WallSet
    from particle_erosion.particles import ParticleArrays

    walls = WallSet([Wall("plate", np.array([[-1e-3, 0.0], [1e-3, 0.0]]), False)])
    grid = DistanceGrid(walls, (-1.5e-3, -1.5e-3), (1.5e-3, 1.5e-3), 1e-5)
    t = kf.wall_tables(walls)
    cells = kf.CellGrid(walls, grid.lower, grid.upper, 2e-5, 2e-5 * 1.001)
    r = 20e-6
    n = 3
    c = np.zeros((kf.HOT_ROWS, n))
    c[lay.PX] = [0.0, 0.0, 0.0]
    c[lay.PY] = [0.5e-3, r + 5e-6, r + 15e-6]  # far; 5 um gap; 15 um gap
    c[lay.VX] = [50.0, 50.0, 0.0]
    c[lay.VY] = [0.0, 0.0, -50.0]
    c[lay.H] = 4e-7  # 20 um of travel
    c[lay.BUD] = 15e-6  # carried from before: less than the travel
    kf.flight_hot(c, 0, n, 0.0, 0.0, 0, 0.0, False)  # vacuum
    assert np.all(c[lay.FAR] == kf.REFRESH)
    before = c.copy()
    hid = np.arange(n, dtype=np.int64)
    x = np.zeros((n, 2))
    v = np.zeros((n, 2))
    remaining = np.zeros(n)
    diam = np.full(n, 2 * r)
    p = ParticleArrays(n, diam, 2650.0)  # the contact state settle_slots prefetches
    gbuf = np.empty(t["a"].shape[0], dtype=np.int64)
    gstamp = np.full(t["a"].shape[0], -1, dtype=np.int64)
    slow = np.empty(n, dtype=np.int64)
    slow_q = np.empty(n, dtype=np.int64)
    known = np.full((n, kf.KNOWN_FIELDS), np.nan)
    parts, con, ws, dist, cg = _settle_inputs(x, v, remaining, diam, p, t, grid, cells)
    n_slow, _ = kf.settle_slots(c, 0, n, hid, parts, con, ws, dist, cg, gbuf, gstamp, 0, slow,
                                slow_q, known, np.empty(n, dtype=np.int64))
    assert list(slow[:n_slow]) == [2] and list(slow_q[:n_slow]) == [2]
    # its hit, for advance: three quarters of the chord (its 15 um gap of 20 um), on the
    # plate's face, whose normal faces the particle
    frac, seg, nx, ny, face = known[0]
    assert frac == pytest.approx(0.75, rel=1e-12) and seg == 0 and face == 0
    assert (nx, ny) == pytest.approx((0.0, 1.0), abs=1e-15)
    np.testing.assert_array_equal(x[2], before[[lay.PX, lay.PY], 2])
    assert remaining[2] == 4e-7
    # far: flown, carrying the grid's clearance less the travel (a true lower bound)
    assert c[lay.FAR, 0] == kf.FLOWN
    assert c[lay.PX, 0] == pytest.approx(20e-6, abs=1e-18)
    assert 0.0 < c[lay.BUD, 0] <= (0.5e-3 - r) - 20e-6
    # within reach, no hit: flown, and nothing carried
    assert c[lay.FAR, 1] == kf.FLOWN and c[lay.PX, 1] == pytest.approx(20e-6, abs=1e-18)
    assert c[lay.BUD, 1] == -np.inf


def test_settle_slots_flies_a_slot_leaving_the_wall_with_its_end_s_clearance():
    """A slot 10 um from a plate, 20 um of travel away from it (the start's clearance alone
    does not cover it): flown without a swept test, carrying the clearance at the chord's end,
    a lower bound of the gap there (26 um)."""
    from particle_erosion.geometry.distance_grid import DistanceGrid
    from particle_erosion.geometry.walls import Wall, WallSet
    from particle_erosion.particles import ParticleArrays

    walls = WallSet([Wall("plate", np.array([[-1e-3, 0.0], [1e-3, 0.0]]), False)])
    grid = DistanceGrid(walls, (-1.5e-3, -1.5e-3), (1.5e-3, 1.5e-3), 1e-5)
    t = kf.wall_tables(walls)
    cells = kf.CellGrid(walls, grid.lower, grid.upper, 2e-5, 2e-5 * 1.001)
    r = 20e-6
    c = np.zeros((kf.HOT_ROWS, 1))
    c[lay.PX], c[lay.PY] = 0.0, 3e-5
    c[lay.VX], c[lay.VY] = 30.0, 40.0
    c[lay.H] = 4e-7  # 20 um of travel
    c[lay.BUD] = -np.inf
    kf.flight_hot(c, 0, 1, 0.0, 0.0, 0, 0.0, False)  # vacuum
    assert c[lay.FAR, 0] == kf.REFRESH
    ox, oy = c[lay.OX, 0], c[lay.OY, 0]
    p = ParticleArrays(1, np.full(1, 2 * r), 2650.0)
    gstamp = np.full(t["a"].shape[0], -1, dtype=np.int64)
    parts, con, ws, dist, cg = _settle_inputs(np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1),
                                              np.full(1, 2 * r), p, t, grid, cells)
    n_slow, query = kf.settle_slots(
        c, 0, 1, np.zeros(1, dtype=np.int64), parts, con, ws, dist, cg,
        np.empty(t["a"].shape[0], dtype=np.int64), gstamp, 0, np.empty(1, dtype=np.int64),
        np.empty(1, dtype=np.int64), np.zeros((1, kf.KNOWN_FIELDS)), np.empty(1, dtype=np.int64))
    assert n_slow == 0 and query == 0  # no swept test
    assert c[lay.FAR, 0] == kf.FLOWN
    assert (c[lay.PX, 0], c[lay.PY, 0]) == (ox, oy)
    assert c[lay.BUD, 0] == kf.clearance(ox, oy, r, grid.distance, grid.lower, grid.spacing)
    assert 10e-6 < c[lay.BUD, 0] <= oy - r


def test_a_slowing_step_does_not_let_a_particle_through_a_wall():
    """End to end, with the step cut twelvefold just before a hit: particle 0 flies slowly into
    a block, within reach of it for several steps, when a fast parcel enters (the step follows
    the fastest particle). Particle 0 hits the block once, at the target restitution."""
    from particle_erosion.config import CaseConfig
    from particle_erosion.simulation import Simulation

    cfg = CaseConfig.model_validate({
        "domain": {"x": [-1.5e-3, 1.5e-3], "y": [-1.5e-3, 1.5e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": 2650.0, "diameter": {"distribution": "constant",
                                                      "value": 50e-6}},
        "injection": {"position": [-1.0e-3, 0.25e-3], "width": 1e-30,
                      "velocity": [5.0, -1.0], "parcels": 2},
        "contact": {"restitution": "0.6,0.8"},
        "walls": [{"type": "polyline", "name": "block", "closed": True,
                   "points": [[-0.6e-3, -0.4e-3], [0.6e-3, -0.4e-3], [0.6e-3, 0.0],
                              [-0.6e-3, 0.0]]}],
    })
    sim = Simulation(cfg)
    # parcel 1: fast, far from the block, injected when parcel 0 is about 3 steps from its hit
    # (touch at y = r after (0.25 mm - r) / 1 m/s = 0.225 ms)
    sim.plan.time[:] = [0.0, 0.21e-3]
    sim.plan.position[1] = [-1.4e-3, 1.4e-3]
    sim.plan.velocity[1] = [60.0, 0.0]
    sim.injection_speed = float(np.hypot(5.0, 1.0))  # the step follows parcel 0 until 1 enters
    sim.run()
    ev = sim.events.columns()
    led = sim.ledger()
    assert led.error == 0, sim.state.errors
    assert list(ev["particle"]) == [0]
    assert ev["e_n"][0] == pytest.approx(0.6, abs=1e-6)


def test_wall_tables_are_rows_per_segment_with_the_walls_values():
    """``wall_tables``: every array is a view of one float or one integer block with a row per
    segment and vertex (a candidate's tests read adjacent cache lines), holding the same values
    as the ``WallSet`` (an open polyline: more vertices than segments)."""
    from particle_erosion.geometry.walls import Wall, WallSet

    walls = WallSet([Wall("line", np.array([[0.0, 0.0], [1e-3, 0.0], [2e-3, 1e-3]]), False),
                     Wall("box", np.array([[0.0, 1e-3], [1e-3, 1e-3], [1e-3, 2e-3],
                                           [0.0, 2e-3]]), True)])
    t = kf.wall_tables(walls)
    assert walls.n_vertices > walls.n_segments
    floats = {k: v for k, v in t.items() if v.dtype == np.float64}
    ints = {k: v for k, v in t.items() if v.dtype == np.int64}
    assert len(floats) + len(ints) == len(t)
    for group, width in ((floats, kf.WALL_ROW_FLOATS), (ints, kf.WALL_ROW_INTS)):
        base = next(iter(group.values())).base
        assert base.shape[1] == width and base.flags.c_contiguous
        assert all(v.base is base for v in group.values())
    np.testing.assert_array_equal(t["a"], walls.a)
    np.testing.assert_array_equal(t["b"], walls.b)
    np.testing.assert_array_equal(t["tang"], walls.tangent)
    np.testing.assert_array_equal(t["normal"], walls.normal)
    np.testing.assert_array_equal(t["length"], walls.length)
    np.testing.assert_array_equal(t["vert"], walls.vertices)
    np.testing.assert_array_equal(t["v_in"], walls.vertex_in)
    np.testing.assert_array_equal(t["v_out"], walls.vertex_out)
    np.testing.assert_array_equal(t["seg_closed"], walls.closed[walls.wall_index])
    assert t["a"].shape[0] == walls.n_segments and t["vert"].shape[0] == walls.n_vertices


def test_prefetch_is_emitted_and_changes_nothing():
    """``_prefetch`` compiles to a prefetch instruction on arrays of any layout and leaves every
    value as it was."""
    import numba

    from particle_erosion.particles import ParticleArrays

    @numba.njit
    def touch(cf, mass, flags, n):
        s = 0.0
        for i in range(n):
            kf._prefetch(cf, i, 0)
            kf._prefetch(cf, i, 200)
            kf._prefetch(mass, i, 0)
            kf._prefetch(flags, i, 0)
            s += cf[i, 0, 1] + mass[i]
        return s

    p = ParticleArrays(8, np.full(8, 40e-6), 2650.0)
    p.cf[:, 0, 1] = np.arange(8.0)
    before = (p.cf.base.copy(), p.mass.copy(), p.in_contact.copy())
    assert touch(p.cf, p.mass, p.in_contact, 8) == pytest.approx(28.0 + p.mass.sum())
    np.testing.assert_array_equal(p.cf.base, before[0])
    np.testing.assert_array_equal(p.mass, before[1])
    np.testing.assert_array_equal(p.in_contact, before[2])
    asm = "".join(touch.inspect_asm().values())
    assert "prefetch" in asm


def test_interp_is_numpy_s():
    """``_interp`` (the table restitution's, allocating nothing) gives ``np.interp``'s values
    bit for bit: between nodes, on them, at and beyond both ends, and NaN."""
    rng = np.random.default_rng(1)
    xp = np.sort(rng.uniform(0.0, 90.0, 7))
    fp = rng.uniform(0.2, 1.0, 7)
    xs = np.concatenate([rng.uniform(-10.0, 100.0, 2000), xp, [-1e300, 1e300, np.nan]])
    got = np.array([kf._interp(x, xp, fp) for x in xs])
    np.testing.assert_array_equal(got, np.interp(xs, xp, fp))
    one = np.array([3.0])
    assert kf._interp(-5.0, one, np.array([0.7])) == 0.7 == np.interp(-5.0, one, [0.7])


def test_the_scalar_path_helpers_are_compiled_without_reference_counting():
    """The per-piece helpers take ``NO_REFCOUNT``: none allocates, and a call does not pay two
    atomic operations per array argument."""
    for f in (kf._swept, kf._features, kf._gather, kf._match, kf._reevaluate, kf._open_slot,
              kf._set_constants, kf._end_slots, kf._face_time, kf.settle_slots, kf._interp):
        assert f.targetoptions.get("_nrt") is False, f.__name__


def test_the_onset_s_tangential_damping_matches_lambertw():
    """``_onset_constants``' tangential damping (Halley's iteration from a quartic start):
    ``psi_t t`` is ``1 - W0(e e_t)`` of ``contact.tangential`` to round-off, for e_t across
    (0, 1), and the equation it solves holds to machine precision."""
    from scipy.special import lambertw

    et = np.linspace(0.001, 0.999, 999)
    lg = np.log(0.7)  # e_n = 0.7; the ``mp`` closure's duration t_col (1 + ln^2 e_n / pi^2)
    x = np.empty(et.size)
    for k, e in enumerate(et):
        out = kf._onset_constants(1e-9, 4e-5, 30.0, 40.0, 1, 0,
                                  np.array([[0.0], [0.7], [e]]), 0.1, 0.0, 0)
        x[k] = out[9] * out[2] * (1.0 + lg * lg / np.pi**2)
    ref = 1.0 - np.real(lambertw(np.e * et))
    np.testing.assert_allclose(x, ref, rtol=1e-12, atol=0)
    assert np.max(np.abs(np.exp(-x) * (1.0 - x) - et)) <= 4e-16


def test_the_compiled_tangential_propagator_is_the_closed_form():
    """``_tang_prop`` (cosh and sinh from one ``expm1``; ``contact.propagator``'s, which its
    NumPy form ``tangential_propagate`` applies too) against the closed form with NumPy's cosh
    and sinh, over the stiffnesses, dampings and times of contacts: within a few units in the
    last place of the terms' size."""
    from particle_erosion.contact.propagator import tangential_propagate

    rng = np.random.default_rng(4)
    n = 20000
    t = 10.0 ** rng.uniform(-10, -6, n)
    a = 10.0 ** rng.uniform(4, 8, n)
    psi_t = a * rng.uniform(0.0, 1.0, n)
    w0, wd0 = rng.normal(0.0, 1e-6, n), rng.normal(0.0, 10.0, n)
    got = np.array([kf._tang_prop(t[k], w0[k], wd0[k], a[k], psi_t[k]) for k in range(n)])
    np.testing.assert_array_equal(np.column_stack(tangential_propagate(t, w0, wd0, a, psi_t)),
                                  got)
    g = np.sqrt(a * a - psi_t * psi_t)
    ch, sh = np.cosh(g * t), np.where(g > 0, np.sinh(g * t) / np.where(g > 0, g, 1.0), t)
    dec = np.exp(-a * t)
    ref_w = dec * (w0 * ch + (wd0 + a * w0) * sh)
    ref_wd = dec * (wd0 * ch - (psi_t * psi_t * w0 + a * wd0) * sh)
    size_w = dec * (np.abs(w0) * ch + np.abs(wd0 + a * w0) * sh)
    size_wd = dec * (np.abs(wd0) * ch + np.abs(psi_t**2 * w0 + a * wd0) * sh)
    assert np.max(np.abs(got[:, 0] - ref_w) / size_w) < 8e-16
    assert np.max(np.abs(got[:, 1] - ref_wd) / size_wd) < 8e-16
