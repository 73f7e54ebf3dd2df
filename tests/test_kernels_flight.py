"""The vectorised flight of the Numba path (``kernels_flight``): its polynomial functions against
NumPy, and its flights against the closed form of the NumPy reference."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from particle_erosion import kernels_flight as kf  # noqa: E402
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


@pytest.mark.parametrize("law", [0, 1])
@pytest.mark.parametrize("uniform", [True, False])
def test_flight_far_against_the_closed_form(law, uniform):
    rng = np.random.default_rng(3)
    n = 700  # a few blocks
    x = rng.uniform(-1e-3, 1e-3, (n, 2))
    v = np.column_stack([rng.uniform(-80, 80, n), rng.uniform(-80, 80, n)])
    d = rng.uniform(10e-6, 60e-6, n)
    k0, k1 = 1.225 * d / 1.81e-5, 18 * 1.81e-5 / (2650 * d * d)
    drag_k = np.column_stack([k0, k1])
    gas_u = np.array([[3.0, -1.0]]) if uniform else rng.uniform(-5, 5, (n, 2))
    grav = np.array([0.0, -9.81])
    dt = 2e-7
    remaining = np.full(n, dt)
    n_old = 600
    remaining[n_old:] = rng.uniform(0.0, dt, n - n_old)  # injected within the step
    in_contact = rng.random(n) < 0.05
    # distance grid: walls far away, except a band at y > 0.8 mm
    lower = np.array([-1.2e-3, -1.2e-3])
    sp = 1e-5
    gx = lower[0] + sp * np.arange(241)
    gy = lower[1] + sp * np.arange(241)
    dg = np.broadcast_to(np.maximum(0.8e-3 + 3e-5 - gy, 0.0)[None, :], (gx.size, gy.size)).copy()
    budget = np.full(n, -np.inf)
    budget[:50] = 1.0  # carried over: far whatever the grid says
    active = np.arange(n, dtype=np.int64)[::-1].copy()
    cols = np.empty((16, kf.BLOCK))
    slow = np.empty(n, dtype=np.int64)
    x0, v0 = x.copy(), v.copy()
    h_of = np.where(np.isin(np.arange(n), active[:n_old]), dt, remaining)
    n_slow = kf.flight_far(active, n, n_old, dt, x, v, remaining, in_contact, d, drag_k, gas_u,
                           uniform, grav, 1.225, law, dg, lower, sp, budget, cols, slow)
    slow = slow[:n_slow]
    # order kept, every particle in contact is slow, slow ones keep their state and time
    order = {i: k for k, i in enumerate(active)}
    assert np.all(np.diff([order[i] for i in slow]) > 0)
    assert set(np.flatnonzero(in_contact)) <= set(slow)
    np.testing.assert_array_equal(x[slow], x0[slow])
    np.testing.assert_array_equal(remaining[slow], h_of[slow])
    assert np.all(np.isneginf(budget[slow]))
    far = np.setdiff1d(np.arange(n), slow)
    assert far.size > n // 2 and n_slow > 40
    u = gas_u[np.zeros(n, int)] if uniform else gas_u
    x1, v1 = _flight_reference(x0, v0, u, k0, k1, h_of, grav, law)
    np.testing.assert_allclose(x[far], x1[far], rtol=0, atol=1e-13 * 1e-3)
    np.testing.assert_allclose(v[far], v1[far], rtol=1e-13, atol=1e-12)
    assert np.all(remaining[far] == 0.0)
    # the carried clearance shrinks by the travel; the grid's covers the travel
    travel = np.hypot(*(x1 - x0).T)
    np.testing.assert_allclose(budget[far[far < 50]], 1.0 - travel[far[far < 50]], rtol=1e-12)
    assert np.all(budget[far] >= 0.0)
    # a slow particle not in contact really is within reach of the wall band (or carried
    # nothing and was near): its grid clearance does not cover its travel
    free = np.setdiff1d(slow, np.flatnonzero(in_contact))
    gap = 0.8e-3 - x0[free, 1] - 0.5 * d[free]
    assert np.all(gap < travel[free] + 2 * sp)
