"""The vectorised flight of the Numba path (``kernels_numba``, hot slots): its polynomials
against NumPy, and its flights against the closed form of the NumPy reference."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from particle_erosion import kernels_numba as kf  # noqa: E402
from particle_erosion.simulation import phi2  # noqa: E402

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
    powed = np.array([kf.exp_poly(kf.SN_EXPONENT * kf.log_poly(t)) for t in re])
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


def _flight_reference(x0, v0, u, k0, k1, h, g, law):
    """``Simulation._flight``'s closed form (NumPy)."""
    slip = np.hypot(*(u - v0).T)
    re = slip * k0
    f = np.where(re < 1000.0, 1.0 + 0.15 * re**0.687, 0.44 * re / 24.0) if law else 1.0
    r = f * k1
    rh = r * h
    reach = -np.expm1(-rh) / r
    x1 = x0 + u * h[:, None] + (v0 - u) * reach[:, None] + g * (h * h * phi2(rh))[:, None]
    v1 = u + (v0 - u) * np.exp(-rh)[:, None] + g * reach[:, None]
    return x1, v1


def _hot_slots(n, rng, law_rh_large=0):
    """Hot slots of random particles (SI), in the layout of ``kernels_numba.run_steps``."""
    c = np.zeros((kf.HOT_ROWS, n))
    c[kf.PX], c[kf.PY] = rng.uniform(-1e-3, 1e-3, (2, n))
    c[kf.VX], c[kf.VY] = rng.uniform(-80, 80, (2, n))
    d = rng.uniform(10e-6, 60e-6, n)
    c[kf.K0], c[kf.K1] = 1.225 * d / 1.81e-5, 18 * 1.81e-5 / (2650 * d * d)
    c[kf.UX], c[kf.UY] = rng.uniform(-5, 5, (2, n))
    c[kf.H] = rng.uniform(0.0, 2e-7, n)
    c[kf.BUD] = rng.choice([-np.inf, 1e-6, 1.0], n)
    c[kf.CON] = (rng.random(n) < 0.1).astype(float)
    return c, d


@pytest.mark.parametrize("law", [0, 1])
def test_flight_hot_against_the_closed_form(law):
    rng = np.random.default_rng(3)
    n = 701
    c, _ = _hot_slots(n, rng)
    c[kf.H, :20] = 1.0  # drag exponents beyond the polynomials' range
    before = c.copy()
    grav = (0.0, -9.81)
    kf.flight_hot(c, n, grav[0], grav[1], law, 1.225)
    x0 = before[[kf.PX, kf.PY]].T
    v0 = before[[kf.VX, kf.VY]].T
    u = before[[kf.UX, kf.UY]].T
    x1, v1 = _flight_reference(x0, v0, u, before[kf.K0], before[kf.K1], before[kf.H],
                               np.array(grav), law)
    travel = np.hypot(*(x1 - x0).T)
    verdict = c[kf.FAR]
    flown = verdict == kf.FLOWN
    slow = verdict == kf.SLOW
    refresh = verdict == kf.REFRESH
    assert flown.sum() > 100 and slow.sum() > 40 and refresh.sum() > 100
    # the verdicts: in contact or a large exponent -> scalar path; else the clearance decides
    assert np.all(slow[:20]) and np.all(slow[before[kf.CON] == 1.0])
    able = ~slow
    np.testing.assert_array_equal(flown[able], (travel < before[kf.BUD])[able])
    # flown slots take the closed form, the others keep their state and get it in OX..TRAVEL
    np.testing.assert_allclose(c[[kf.PX, kf.PY]].T[flown], x1[flown], rtol=0, atol=1e-16)
    np.testing.assert_allclose(c[[kf.VX, kf.VY]].T[flown], v1[flown], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(c[kf.BUD, flown], before[kf.BUD, flown] - travel[flown],
                               rtol=1e-12, atol=1e-18)
    for row in (kf.PX, kf.PY, kf.VX, kf.VY, kf.BUD):
        np.testing.assert_array_equal(c[row, ~flown], before[row, ~flown])
    np.testing.assert_allclose(c[[kf.OX, kf.OY]].T[refresh], x1[refresh], rtol=0, atol=1e-16)
    np.testing.assert_allclose(c[kf.TRAVEL, refresh], travel[refresh], rtol=1e-12, atol=1e-18)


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


def test_sides_scan_flags_the_slots_outside_or_not_finite():
    rng = np.random.default_rng(8)
    n = 300
    c, _ = _hot_slots(n, rng)
    c[kf.CON, :15] = 0.0
    c[kf.PX, :10] = 2e-3  # outside the box
    c[kf.VY, 10:15] = np.nan
    c[kf.CON, 15:20] = kf.DEAD
    c[kf.CON, 20:25] = 1.0
    c[kf.PX, 20:25] = -2e-3  # outside but in contact: sides do not apply
    stall2 = 10.0**2
    s2, moving = kf.sides_scan(c, n, -1.5e-3, 1.5e-3, -1.5e-3, 1.5e-3, stall2)
    flag = c[kf.TRAVEL] == 1.0
    assert np.all(flag[:15]) and not np.any(flag[15:])
    w2 = c[kf.VX] ** 2 + c[kf.VY] ** 2
    counted = np.ones(n, bool)
    counted[:20] = False
    np.testing.assert_allclose(c[kf.OX, counted], w2[counted], rtol=1e-15)  # FMA
    assert np.all(c[kf.OX, ~counted] == -1.0)
    assert s2 == np.max(c[kf.OX, counted])
    assert moving == np.count_nonzero(w2[counted] >= stall2)
