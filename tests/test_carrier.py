"""Carrier-gas fields (gas/field.py) and gravity in the ensemble engine, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from particle_erosion.config import CaseConfig
from particle_erosion.errors import InputError
from particle_erosion.gas.field import GridCarrier, UniformCarrier
from particle_erosion.gas.grid import StaggeredGrid
from particle_erosion.particles import ACTIVE, ERROR
from particle_erosion.simulation import Simulation

D = 50e-6
RHO = 2650.0
FAR_WALL = [{"type": "polyline", "name": "far", "points": [[9e-3, -0.1e-3], [9e-3, 0.1e-3]]}]
PLATE = [{"type": "polyline", "name": "plate", "points": [[-1.4e-3, 0.0], [2.9e-3, 0.0]]}]


def case(*, position, velocity, gas, walls=FAR_WALL, parcels=1, width=1e-30,
         sides=("outlet",) * 4, run=None, x=(-1.5e-3, 3e-3), y=(-1.5e-3, 1.5e-3)):
    return CaseConfig.model_validate({
        "domain": {"x": list(x), "y": list(y), "left": sides[0], "right": sides[1],
                   "bottom": sides[2], "top": sides[3]},
        "gas": gas,
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": list(position), "width": width, "velocity": list(velocity),
                      "parcels": parcels, "parcel_rate": 1e9},
        "contact": {"restitution": "0.6,0.8"},
        "run": {"trajectories": 0, **(run or {})},
        "walls": walls,
    })


def tau(mu: float) -> float:
    """Stokes relaxation time (s) of the test particle."""
    return RHO * D * D / (18.0 * mu)


# -- the fields ---------------------------------------------------------------------------------
GRID = StaggeredGrid(8, 6, -1.0, 0.5, 4.0, 3.0)


def linear_field(grid, a=(1.5, 2.0, -0.7), b=(-0.3, 0.4, 1.1)):
    xu, yu = grid.u_points()
    xv, yv = grid.v_points()
    return a[0] + a[1] * xu + a[2] * yu, b[0] + b[1] * xv + b[2] * yv


def test_grid_carrier_reproduces_a_linear_field():
    """Bilinear interpolation is exact for a linear field away from the half-cell borders."""
    u, v = linear_field(GRID)
    car = GridCarrier(GRID, u, v)
    rng = np.random.default_rng(3)
    x = np.column_stack([rng.uniform(-1.0, 3.0, 200),
                         rng.uniform(0.5 + 0.5 * GRID.dy, 3.5 - 0.5 * GRID.dy, 200)])
    vel, eps = car.sample(x)
    np.testing.assert_allclose(vel[:, 0], 1.5 + 2.0 * x[:, 0] - 0.7 * x[:, 1], atol=1e-12)
    xin = x[(x[:, 0] > -1.0 + 0.5 * GRID.dx) & (x[:, 0] < 3.0 - 0.5 * GRID.dx)]
    vel, _ = car.sample(xin)
    np.testing.assert_allclose(vel[:, 1], -0.3 + 0.4 * xin[:, 0] + 1.1 * xin[:, 1], atol=1e-12)
    np.testing.assert_array_equal(eps, 1.0)
    # at the nodes themselves: the stored values
    xu, yu = GRID.u_points()
    pts = np.column_stack([xu[:, 1:-1].ravel(), yu[:, 1:-1].ravel()])
    np.testing.assert_allclose(car.sample(pts)[0][:, 0], u[:, 1:-1].ravel(), atol=1e-12)


def test_grid_carrier_outside_is_nan_and_periodic_wraps():
    u, v = linear_field(GRID)
    car = GridCarrier(GRID, u, v)
    vel, eps = car.sample(np.array([[3.01, 1.0], [0.0, 0.49], [0.0, 1.0]]))
    assert np.isnan(vel[:2]).all() and np.isnan(eps[:2]).all()
    assert np.isfinite(vel[2]).all()
    rng = np.random.default_rng(4)
    uu = rng.normal(size=GRID.u_shape)
    uu[-1] = uu[0]  # a periodic face array repeats its first face
    vv = rng.normal(size=GRID.v_shape)
    vv[:, -1] = vv[:, 0]
    per = GridCarrier(GRID, uu, vv, eps_f=rng.uniform(0.5, 1.0, GRID.shape),
                      periodic=(True, True))
    x = np.column_stack([rng.uniform(-1.0, 3.0, 50), rng.uniform(0.5, 3.5, 50)])
    a = per.sample(x)
    b = per.sample(x + np.array([4.0, -6.0]))
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)
    np.testing.assert_allclose(a[1], b[1], atol=1e-12)
    # across the periodic seam the field is continuous
    seam = per.sample(np.array([[-1.0 + 1e-12, 2.0], [3.0 - 1e-12, 2.0]]))[0]
    np.testing.assert_allclose(seam[0], seam[1], atol=1e-9)


def test_grid_carrier_checks_shapes_and_bounds_speed():
    u, v = linear_field(GRID)
    with pytest.raises(InputError, match="carrier.u"):
        GridCarrier(GRID, u[:-1], v)
    with pytest.raises(InputError, match="carrier.eps_f"):
        GridCarrier(GRID, u, v, eps_f=np.ones((3, 3)))
    car = GridCarrier(GRID, u, v)
    rng = np.random.default_rng(5)
    x = np.column_stack([rng.uniform(-1.0, 3.0, 500), rng.uniform(0.5, 3.5, 500)])
    assert np.hypot(*car.sample(x)[0].T).max() <= car.max_speed()
    assert UniformCarrier((3.0, 4.0)).max_speed() == 5.0


def test_phi2_is_the_hot_flights_series_then_the_closed_form():
    """The engine's scalar-path ``phi2`` (``engine.flight._phi2``) is the hot flight's
    ``phi2_series`` up to ``MAX_DRAG_EXPONENT`` and the closed form above, both within a few
    units in the last place of ``(z - 1 + e^{-z}) / z^2`` (its series summed in long double),
    and the two meet at the switch."""
    pytest.importorskip("numba")
    from particle_erosion.engine.kernels import MAX_DRAG_EXPONENT, _phi2, phi2_series

    z = np.concatenate([[0.0, 1e-12, 1e-8], np.linspace(1e-3, 2.0, 2001), [40.0]])
    zl = z.astype(np.longdouble)
    ref = np.zeros_like(zl)
    term = np.full_like(zl, 0.5)
    for k in range(80):
        ref += term
        term *= -zl / (k + 3)
    ref[-1] = (np.longdouble(40.0) - 1 + np.exp(np.longdouble(-40.0))) / 1600
    got = np.array([_phi2(v) for v in z])
    low = z <= MAX_DRAG_EXPONENT
    np.testing.assert_array_equal(got[low], [phi2_series(v) for v in z[low]])
    assert float(np.max(np.abs(got - ref) / ref)) < 8 * np.finfo(float).eps
    above = np.nextafter(MAX_DRAG_EXPONENT, 1.0)
    assert _phi2(above) == pytest.approx(_phi2(MAX_DRAG_EXPONENT), rel=1e-14)


def final_state(sim):
    p = sim.p
    return p.x[0].copy(), p.v[0].copy(), sim.state.time - p.t_inject[0]


def test_particle_relaxes_to_a_uniform_moving_gas():
    """Stokes drag in a uniform stream: v = u + (v0 - u) e^{-t/tau}, x in closed form."""
    mu = 1e-2
    u, v0, x0 = np.array([10.0, -2.0]), np.array([-5.0, 3.0]), np.array([-1.0e-3, 0.5e-3])
    tp = tau(mu)
    cfg = case(position=x0, velocity=v0, run={"end_time": 4.0 * tp},
               gas={"viscosity": mu, "velocity": list(u), "drag_law": "stokes"})
    sim = Simulation(cfg)
    sim.run()
    x, v, t = final_state(sim)
    assert sim.p.status[0] == ACTIVE and sim.state.step > 20
    dec = math.exp(-t / tp)
    np.testing.assert_allclose(v, u + (v0 - u) * dec, rtol=0, atol=1e-12 * 10)
    np.testing.assert_allclose(x, x0 + u * t + (v0 - u) * tp * (1 - dec), rtol=0, atol=1e-15)


def test_settling_reaches_terminal_velocity():
    """Under gravity and Stokes drag from rest: v = g tau (1 - e^{-t/tau}) -> g tau."""
    g = np.array([0.0, -9.81])
    tp = tau(1.81e-5)
    cfg = case(position=(0.0, 0.0), velocity=(0.0, 0.0),
               sides=("outlet", "outlet", "periodic", "periodic"),
               run={"end_time": 12.0 * tp, "stall_speed": 0.0, "diameter_fraction_per_step": 20},
               gas={"drag_law": "stokes", "gravity": list(g)})
    sim = Simulation(cfg)
    sim.run()
    x, v, t = final_state(sim)
    assert sim.p.status[0] == ACTIVE
    dec = math.exp(-t / tp)
    np.testing.assert_allclose(v, g * tp * (1 - dec), rtol=1e-12, atol=1e-15)
    assert v[1] == pytest.approx(g[1] * tp, rel=1e-5)  # terminal: within e^-12
    drop = g[1] * tp * (t - tp * (1 - dec))
    ly = 3e-3
    assert x[0] == 0.0
    wrapped = (drop + 1.5e-3) % ly - 1.5e-3
    assert x[1] == pytest.approx(wrapped, abs=1e-12)


def test_ballistic_flight_in_vacuum():
    g = np.array([3e3, -9.81e4])
    x0, v0 = np.array([-1.4e-3, 0.0]), np.array([20.0, 10.0])
    cfg = case(position=x0, velocity=v0, run={"end_time": 1e-4},
               gas={"model": "vacuum", "gravity": list(g)})
    sim = Simulation(cfg)
    sim.run()
    x, v, t = final_state(sim)
    np.testing.assert_allclose(v, v0 + g * t, rtol=1e-13)
    np.testing.assert_allclose(x, x0 + v0 * t + 0.5 * g * t * t, rtol=0, atol=1e-16)


# -- through a contact --------------------------------------------------------------------------
def plate_case(parcels=1, width=1e-30, velocity=(-3.0, 0.5)):
    return case(position=(-0.5e-3, 0.6e-3), velocity=(30.0, -40.0), parcels=parcels,
                width=width, walls=PLATE, run={"end_time": 1.2e-4},
                gas={"viscosity": 1e-3, "velocity": list(velocity),
                     "gravity": [0.0, -9.81e3]})


def constant_grid_carrier(cfg, u):
    grid = StaggeredGrid(20, 16, cfg.domain.x[0] - 1e-3, cfg.domain.y[0] - 1e-3,
                         cfg.domain.x[1] - cfg.domain.x[0] + 2e-3,
                         cfg.domain.y[1] - cfg.domain.y[0] + 2e-3)
    return GridCarrier(grid, np.full(grid.u_shape, u[0]), np.full(grid.v_shape, u[1]))


def test_constant_grid_field_equals_uniform_gas():
    """A GridCarrier holding a constant field gives the uniform gas's run to round-off."""
    cfg = plate_case(parcels=6, width=0.8e-3)
    a = Simulation(cfg)
    a.run()
    b = Simulation(cfg, carrier=constant_grid_carrier(cfg, (-3.0, 0.5)))
    b.run()
    assert len(a.events) == len(b.events) == 6
    ea, eb = a.events.columns(), b.events.columns()
    for c in ("t_onset", "vx_in", "vy_in", "vx_out", "vy_out", "work_normal", "erosion"):
        np.testing.assert_allclose(ea[c], eb[c], rtol=1e-12, atol=0, err_msg=c)
    np.testing.assert_allclose(a.p.x, b.p.x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.p.v, b.p.v, rtol=1e-12)


def test_gravity_changes_rebound_by_its_impulse():
    """Gravity in vacuum: the rebound differs from no gravity by g times the time between."""
    runs = {}
    for g in (0.0, -9.81e3):
        cfg = case(position=(-0.5e-3, 0.6e-3), velocity=(30.0, -40.0), walls=PLATE,
                   run={"end_time": 1.2e-4}, gas={"model": "vacuum", "gravity": [0.0, g]})
        sim = Simulation(cfg)
        sim.run()
        runs[g] = sim
    e0, e1 = runs[0.0].events.columns(), runs[-9.81e3].events.columns()
    assert len(e0["t_onset"]) == len(e1["t_onset"]) == 1
    # arrival: v_in differs by g t_onset; the contact itself lasts ~t_col, so the rebound
    # normal speed differs by about e_n g t_onset plus g t_contact
    dvy_in = e1["vy_in"][0] - e0["vy_in"][0]
    assert dvy_in == pytest.approx(-9.81e3 * e1["t_onset"][0], rel=1e-9)
    v0 = runs[-9.81e3].p.v[0]
    t_end = runs[-9.81e3].state.time
    assert v0[1] == pytest.approx(e1["vy_out"][0] - 9.81e3 * (t_end - e1["t_end"][0]),
                                  rel=1e-12)


def shear_carrier(cfg):
    grid = StaggeredGrid(30, 24, cfg.domain.x[0] - 0.5e-3, cfg.domain.y[0] - 0.5e-3,
                         cfg.domain.x[1] - cfg.domain.x[0] + 1e-3,
                         cfg.domain.y[1] - cfg.domain.y[0] + 1e-3)
    xu, yu = grid.u_points()
    xv, yv = grid.v_points()
    return GridCarrier(grid, 20.0 + 3e4 * yu, -15.0 * np.sin(xv / 0.7e-3))


@pytest.fixture(scope="module")
def shear_run():
    cfg = plate_case(parcels=12, width=1.0e-3)
    sim = Simulation(cfg, carrier=shear_carrier(cfg))
    sim.run()
    return sim


def test_outside_the_gas_grid_is_an_error():
    cfg = plate_case()
    grid = StaggeredGrid(4, 4, -1.5e-3, 0.3e-3, 3e-3, 1.2e-3)  # ends below the particle
    car = GridCarrier(grid, np.zeros(grid.u_shape), np.zeros(grid.v_shape))
    sim = Simulation(cfg, carrier=car)
    sim.run()
    assert sim.p.status[0] == ERROR
    assert sim.state.errors and sim.state.errors[0][1] == "outside the gas field"
    assert sim.ledger().balanced


def _numpy_axis(coord, origin, step, offset, n_nodes, periodic, n_cells):
    """Reference: lower node, upper node and upper weight along one axis, in NumPy."""
    f = (coord - origin) / step - offset
    i0 = np.floor(f)
    w = f - i0
    i0 = i0.astype(np.int64)
    if periodic:
        return i0 % n_cells, (i0 + 1) % n_cells, w
    w = np.where((i0 < 0) | (i0 >= n_nodes - 1), 0.0, w)
    i0 = np.clip(i0, 0, n_nodes - 1)
    return i0, np.minimum(i0 + 1, n_nodes - 1), w


def _numpy_bilinear(arr, ax, ay):
    (i0, i1, wx), (j0, j1, wy) = ax, ay
    return ((1.0 - wx) * ((1.0 - wy) * arr[i0, j0] + wy * arr[i0, j1])
            + wx * ((1.0 - wy) * arr[i1, j0] + wy * arr[i1, j1]))


def _numpy_sample(car, x):
    """Reference: the staggered grid's bilinear sample in NumPy, NaN outside."""
    g, (px, py) = car.grid, car.periodic
    outside = ~np.isfinite(x).all(axis=1)
    if not px:
        outside |= (x[:, 0] < g.x0) | (x[:, 0] > g.x0 + g.lx)
    if not py:
        outside |= (x[:, 1] < g.y0) | (x[:, 1] > g.y0 + g.ly)
    xs = np.where(outside[:, None], np.array([g.x0, g.y0]), x)
    fx = _numpy_axis(xs[:, 0], g.x0, g.dx, 0.0, g.nx + 1, px, g.nx)
    cx = _numpy_axis(xs[:, 0], g.x0, g.dx, 0.5, g.nx, px, g.nx)
    fy = _numpy_axis(xs[:, 1], g.y0, g.dy, 0.0, g.ny + 1, py, g.ny)
    cy = _numpy_axis(xs[:, 1], g.y0, g.dy, 0.5, g.ny, py, g.ny)
    out = np.column_stack([_numpy_bilinear(car.u, fx, cy), _numpy_bilinear(car.v, cx, fy),
                           _numpy_bilinear(car.eps_f, cx, cy)])
    out[outside] = np.nan
    return out


def test_grid_sampler_equals_a_numpy_bilinear_reference():
    """GridCarrier.sample (the kernels' compiled sampler, ``sample_grid``, which the fused
    steps call too) against bilinear interpolation written in NumPy, periodic and not,
    inside, on the edges and outside."""
    rng = np.random.default_rng(7)
    for per in ((False, False), (True, False), (False, True), (True, True)):
        uu = rng.normal(size=GRID.u_shape)
        vv = rng.normal(size=GRID.v_shape)
        if per[0]:
            uu[-1] = uu[0]
        if per[1]:
            vv[:, -1] = vv[:, 0]
        car = GridCarrier(GRID, uu, vv, eps_f=rng.uniform(0.5, 1.0, GRID.shape), periodic=per)
        x = np.column_stack([rng.uniform(-1.5, 3.5, 400), rng.uniform(0.0, 4.0, 400)])
        x[:4] = [[-1.0, 0.5], [3.0, 3.5], [-1.0, 3.5], [3.0, 0.5]]
        u, eps = car.sample(x)
        ref = _numpy_sample(car, x)
        np.testing.assert_array_equal(np.isnan(ref[:, 0]), np.isnan(u[:, 0]))
        assert np.isnan(u[:, 0]).any() == (not all(per))
        np.testing.assert_allclose(u, ref[:, :2], rtol=0, atol=1e-14)
        np.testing.assert_allclose(eps, ref[:, 2], rtol=0, atol=1e-14)


def test_fused_numba_steps_in_a_grid_field_equal_python_steps(shear_run):
    """The Numba run in the shear field (fused steps, gas sampled in the kernel) equals the
    per-step Python loop with the NumPy sampler."""
    cfg = plate_case(parcels=12, width=1.0e-3)
    sim = Simulation(cfg, carrier=shear_carrier(cfg))
    while not sim.finished:
        sim.step()
    fused = shear_run
    assert fused.state.step == sim.state.step
    assert fused.state.particle_steps == sim.state.particle_steps
    np.testing.assert_allclose(fused.p.x, sim.p.x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fused.p.u_gas, sim.p.u_gas, rtol=0, atol=1e-12)
    ea, eb = fused.events.columns(), sim.events.columns()
    np.testing.assert_allclose(ea["vx_out"], eb["vx_out"], rtol=1e-12)


class _WrappedField:
    """A carrier that is no ``GridCarrier``: it counts its ``sample`` calls and gives the
    compiled steps its inner grid's ``kernel_fields`` only if ``fused``."""

    uniform = False

    def __init__(self, inner: GridCarrier, fused: bool) -> None:
        self.inner, self.samples = inner, 0
        if fused:
            self.kernel_fields = inner.kernel_fields

    def sample(self, x):
        self.samples += 1
        return self.inner.sample(x)

    def max_speed(self) -> float:
        return self.inner.max_speed()


def test_a_carrier_giving_kernel_fields_takes_the_fused_path(shear_run):
    """The carrier protocol decides the path, not the carrier's class: any carrier that gives
    ``kernel_fields()`` is sampled inside the compiled steps (its ``sample`` never called) and
    runs bit for bit as the ``GridCarrier`` it wraps; one without it is sampled in Python at
    every step, and takes the per-step path."""
    cfg = plate_case(parcels=12, width=1.0e-3)
    runs = {}
    for fused in (True, False):
        car = _WrappedField(shear_carrier(cfg), fused)
        sim = Simulation(cfg, carrier=car)
        assert sim.stepper.fused == fused
        sim.run()
        runs[fused] = (sim, car.samples)
    sim, samples = runs[True]
    assert samples == 0
    assert sim.state.step == shear_run.state.step
    a, b = sim.events.columns(), shear_run.events.columns()
    assert len(a["t_end"]) >= 12
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    np.testing.assert_array_equal(sim.p.x, shear_run.p.x)
    slow, samples = runs[False]
    assert samples >= slow.state.step > 100
    np.testing.assert_allclose(slow.p.x, shear_run.p.x, rtol=0, atol=1e-13)


def test_dense_drag_laws_relax_at_their_rate_in_a_crowded_gas():
    """Wen-Yu in a gas of volume fraction 0.7 at vanishing Reynolds number: the slip decays
    as exp(-eps^-2.65 t / tau), the closed form of its Stokes limit; at eps_f = 1 Wen-Yu and
    Tenneti give the Schiller-Naumann run."""
    mu = 1e-2   # Re ~ 1e-4: the Schiller-Naumann factor is 1 + 3e-4, folded in below
    u, v0, x0 = np.array([0.02, 0.0]), np.array([0.0, 0.0]), np.array([-1.0e-3, 0.5e-3])
    tp = tau(mu)
    eps = 0.7
    cfg = case(position=x0, velocity=v0, run={"end_time": 3.0 * tp, "stall_speed": 0.0},
               gas={"viscosity": mu, "velocity": list(u), "drag_law": "wen-yu"})
    sim = Simulation(cfg, carrier=UniformCarrier(tuple(u), eps))
    sim.run()
    _, v, t = final_state(sim)
    from particle_erosion.gas.drag import drag_rate

    re_eps = 1.225 * eps * np.abs(u[0] - v[0]) * D / mu
    assert re_eps < 1e-3
    slow = eps**-2.65 / tp
    fast = float(drag_rate("wen-yu", abs(u[0]), D, RHO, 1.225, mu, eps))
    # the rate lies between its values at the final and the initial slip
    lo = np.exp(-fast * t)
    hi = np.exp(-slow * t)
    slip = (u[0] - v[0]) / u[0]
    assert lo * (1 - 1e-9) <= slip <= hi * (1 + 1e-9)
    assert slip < 0.5 * math.exp(-t / tp)      # much faster than the dilute Stokes decay
    runs = {}
    for law in ("schiller-naumann", "wen-yu", "tenneti"):
        c = case(position=x0, velocity=(5.0, 1.0), run={"end_time": 2.0 * tp},
                 gas={"viscosity": 1.8e-5, "velocity": [1.0, 0.0], "drag_law": law})
        s = Simulation(c)
        s.run()
        runs[law] = s.p.v[0].copy()
    np.testing.assert_allclose(runs["wen-yu"], runs["schiller-naumann"], rtol=1e-12)
    np.testing.assert_allclose(runs["tenneti"], runs["schiller-naumann"], rtol=1e-12)


def test_resolved_stress_force_drives_a_particle_down_a_pressure_gradient():
    """V_p div(tau) of Eq. (10) with a uniform pressure gradient G in gas at rest, Stokes drag:
    v(t) = -(G / rho_p) tau (1 - e^{-t/tau}), the closed form."""
    mu = 1e-2
    grad_p = 4.0e5                                   # Pa/m along x
    tp = tau(mu)
    x0 = np.array([-1.0e-3, 0.5e-3])
    cfg = case(position=x0, velocity=(0.0, 0.0),
               run={"end_time": 2.0 * tp, "stall_speed": 0.0},
               gas={"viscosity": mu, "drag_law": "stokes"})
    sim = Simulation(cfg)
    sim.set_stress(UniformCarrier((-grad_p, 0.0)))   # div(tau) = -grad p (N/m^3)
    sim.run()
    _, v, t = final_state(sim)
    expected = -(grad_p / RHO) * tp * (1.0 - math.exp(-t / tp))
    assert sim.state.step >= 10 and abs(expected) > 1e-3
    np.testing.assert_allclose(v[0], expected, rtol=1e-9)
    assert abs(v[1]) < 1e-15
