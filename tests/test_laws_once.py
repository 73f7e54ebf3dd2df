"""Each law of a step is one compiled scalar function that every path calls (issue 13).

For each law made one: the engine's kernels and the NumPy paths (the single impact, the gas
solver's coupling) give the same bits where they call the same function, and both meet an
independent check: the law's closed form, the paper's equations, an ODE solver.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import lambertw

pytest.importorskip("numba")

from particle_erosion.contact import collision_time as ct  # noqa: E402
from particle_erosion.contact import propagator  # noqa: E402
from particle_erosion.contact.model import ContactModel  # noqa: E402
from particle_erosion.engine import kernels as kn  # noqa: E402
from particle_erosion.engine import layout as lay  # noqa: E402
from particle_erosion.engine.tables import restitution_table  # noqa: E402
from particle_erosion.gas import drag_laws  # noqa: E402
from particle_erosion.gas.field import GridCarrier  # noqa: E402
from particle_erosion.gas.grid import StaggeredGrid  # noqa: E402
from particle_erosion.gas.interpolate import (  # noqa: E402
    interpolate_centres,
    interpolate_u,
    interpolate_v,
)
from particle_erosion.particles import Particle  # noqa: E402
from particle_erosion.restitution import ConstantRestitution  # noqa: E402

RE = np.concatenate([10.0 ** np.linspace(-3, 5, 401), [999.999, 1000.0, 1000.001]])


def _schiller_naumann_closed_form(re):
    return np.where(re < 1000.0, 1.0 + 0.15 * re**0.687, 0.44 * re / 24.0)


def test_schiller_naumann_is_one_formula_in_the_scalar_and_the_vectorised_flight():
    """The registry's law (libm's power) and the hot flight's (``exp_poly(0.687 ln Re)``)
    are ``schiller_naumann_of_power``; both are the closed form, on both sides of Re = 1000."""
    ref = _schiller_naumann_closed_form(RE)
    scalar = np.array([drag_laws.schiller_naumann(r, 1.0) for r in RE])
    np.testing.assert_allclose(scalar, ref, rtol=4e-16, atol=0)
    hq, k1 = 1e-9, 1.0  # rate h = f 1e-9: the flight's rate is f to round-off
    for law, want in ((kn.DRAG_LAW_CODES["schiller-naumann"], ref),
                      (kn.DRAG_LAW_CODES["stokes"], np.ones_like(RE))):
        hot = np.array([kn._flight(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, hq, k1, r, math.log(r), 0.0,
                                   0.0, law, True)[5] for r in RE]) / hq
        np.testing.assert_allclose(hot, want, rtol=2e-15, atol=0)


def _engine_onset(model, m, d, v0n, v0t):
    kind, tab = restitution_table(model.restitution)
    rule, closure, frac, fixed = model._codes()
    e_n, e_t, t_col, k_n, eta_n, k_t, eta_t, psi_n, omega_n, psi_t = kn._onset_constants(
        m, d, v0n, v0t, closure, kind, tab, frac, fixed, rule)
    return dict(e_n=e_n, e_t=e_t, t_col=t_col, k_n=k_n, eta_n=eta_n, k_t=k_t, eta_t=eta_t,
                psi_n=psi_n, omega_n=omega_n, psi_t=psi_t)


@pytest.mark.parametrize("closure", ["mp", "cd"])
@pytest.mark.parametrize("rule", ["elastic", "general"])
def test_the_onset_constants_are_one_function_and_meet_the_paper_s_equations(closure, rule):
    """The engine's onset (``engine.onset._onset_constants``) and the single impact's
    (``ContactModel.constants_arrays`` with the engine's Halley root) call
    ``contact.onset_law.contact_constants``: the same bits. Both recover the targets of the
    continuous spring-dashpot (Eqs. 27, 30-33), the closure's duration (Eq. 52), the overlap
    limit (Eq. 54 elastic; Eq. 53 reaches it exactly) and Eqs. (28)-(29)."""
    d = 40e-6
    m = Particle(d).mass
    for e_n, e_t, v0n, v0t in ((0.7, 0.6, 30.0, 40.0), (0.95, 0.2, 3.0, 0.5),
                               (0.3, 0.9, 120.0, 0.0), (1.0, 1.0, 10.0, 10.0)):
        model = ContactModel(closure=closure, overlap_rule=rule, tangential_solver="halley",
                             restitution=ConstantRestitution(e_n, e_t))
        eng = _engine_onset(model, m, d, v0n, v0t)
        npy = model.constants_arrays(m, d, v0n, v0t)
        for k, v in eng.items():
            assert float(npy[k]) == v, k
        c = npy
        lg = math.log(e_n)
        duration = math.pi / c["omega_n"]
        assert c["duration"] == pytest.approx(
            c["t_col"] * (1.0 + lg * lg / math.pi**2) if closure == "mp" else c["t_col"],
            rel=1e-14)
        assert duration == pytest.approx(c["duration"], rel=1e-13)
        assert math.exp(-c["psi_n"] * duration) == pytest.approx(e_n, rel=1e-13)
        x = c["psi_t"] * c["duration"]
        assert x == pytest.approx(1.0 - float(np.real(lambertw(math.e * e_t))), rel=1e-12,
                                  abs=1e-15)
        assert math.exp(-x) * (1.0 - x) == pytest.approx(e_t, abs=1e-15)
        assert c["k_t"] == pytest.approx(m * c["psi_t"] ** 2, rel=1e-15)
        assert c["eta_t"] == pytest.approx(2.0 * m * c["psi_t"], rel=1e-15)
        delta = 0.1 * d
        t_max = math.atan2(c["omega_n"], c["psi_n"]) / c["omega_n"]  # Eq. (49)
        peak = v0n / c["omega_n"] * math.exp(-c["psi_n"] * t_max) * math.sin(
            c["omega_n"] * t_max)  # Eq. (30)
        if rule == "elastic":
            assert c["t_col"] == pytest.approx(math.pi * delta / v0n, rel=1e-15)
        else:
            assert peak == pytest.approx(delta, rel=1e-12)


def test_the_concave_floor_is_one_function_in_the_engine_and_numpy():
    """``engine.onset._concave_floor`` on a concave bend and ``curvature_stiffness_factor``
    both take ``collision_time.stiffness_factor``; its ``lambda`` is the positive root of the
    overlap bound ``delta / lambda + (1 + e_N) v_t^2 kappa / (k_n / m lambda^2) = delta``."""
    theta, seg = 0.2, 1e-4  # a bend turning left by 0.2 rad per segment of 0.1 mm
    tang = np.array([[math.cos(k * theta), math.sin(k * theta)] for k in range(3)])
    length = np.full(3, seg)
    end_vertex = np.array([1, 2, 3])
    v_in = np.array([-1, 0, 1])
    d, frac = 40e-6, 0.1
    m = Particle(d).mass
    mass, diam = np.array([m]), np.array([d])
    nx, ny = -tang[1, 1], tang[1, 0]  # the particle on the inside of the bend
    vt, vn = 25.0, 3.0
    v = np.array([[vt * tang[1, 0] - vn * nx, vt * tang[1, 1] - vn * ny]])
    cf = np.ones((1, 2, lay.CF_FACE + 1))
    e_n, k_n = 0.8, 20.0
    cf[0, 0, lay.CF_E_N], cf[0, 0, lay.CF_K_N] = e_n, k_n
    before = cf.copy()
    kn._concave_floor(0, 1, nx, ny, v, mass, diam, cf, frac, tang, length, end_vertex, v_in)
    kappa = 1.0 / max(seg / theta - 0.5 * d, 0.5 * 0.5 * d)
    b = (1.0 + e_n) * vt * vt * kappa / (k_n / m * frac * d)
    lam = max(np.roots([1.0, -1.0, -b]).real)  # lambda^2 - lambda - b = 0
    assert lam > 1.5
    assert cf[0, 0, lay.CF_K_N] == pytest.approx(k_n * lam * lam, rel=1e-14)
    assert cf[0, 0, lay.CF_T_COL] == pytest.approx(before[0, 0, lay.CF_T_COL] / lam, rel=1e-14)
    assert cf[0, 0, lay.CF_PSI_T] == pytest.approx(lam, rel=1e-14)
    numpy_lam = ct.curvature_stiffness_factor(frac * d, k_n / m, e_n, vt, kappa)
    assert numpy_lam == pytest.approx(lam, rel=1e-14)
    assert float(numpy_lam) == ct.stiffness_factor(e_n, vt * vt, kappa, k_n / m * (frac * d))


def test_the_propagators_are_one_function_and_solve_the_oscillators():
    """``engine.pieces``' propagators are ``contact.propagator``'s compiled ones (the NumPy
    functions apply them element by element: the same bits), and they solve
    ``y'' + 2 psi y' + (W^2 + psi^2) y = 0`` and ``w'' + 2 a w' + psi_t^2 w = 0``
    (``solve_ivp``, to its tolerance)."""
    assert kn._normal_prop is propagator.normal_prop
    assert kn._tang_prop is propagator.tangential_prop
    rng = np.random.default_rng(11)
    for _ in range(6):
        psi, om = rng.uniform(0.0, 2e6), rng.uniform(1e6, 1e7)
        a = rng.uniform(0.0, 3e6)
        psi_t = a * rng.uniform(0.0, 1.0)
        y0, yd0 = rng.uniform(0, 1e-6), rng.normal(0.0, 5.0)
        t = rng.uniform(0.1, 2.0) / om
        y, yd = propagator.normal_propagate(t, y0, yd0, psi, om)
        w, wd = propagator.tangential_propagate(t, y0, yd0, a, psi_t)
        assert (y, yd) == propagator.normal_prop(t, y0, yd0, psi, om)
        assert (w, wd) == propagator.tangential_prop(t, y0, yd0, a, psi_t)
        _, t_exit = propagator.normal_exit_phase(y0, yd0, psi, om)  # the overlap's next zero
        assert float(propagator.normal_exit_time(y0, yd0, psi, om)) == t_exit
        y_exit, yd_exit = propagator.normal_prop(t_exit, y0, yd0, psi, om)
        assert abs(y_exit) <= 1e-12 * (abs(y0) + abs(yd0) / om) and yd_exit < 0.0
        assert propagator.normal_exit_phase(0.0, 1.0, psi, om)[1] == pytest.approx(
            math.pi / om, rel=1e-15)
        for (k2, damp), (got, gotd) in (((om * om + psi * psi, psi), (y, yd)),
                                        ((psi_t * psi_t, a), (w, wd))):
            sol = solve_ivp(lambda _, s, k2=k2, damp=damp: [s[1], -2 * damp * s[1] - k2 * s[0]],
                            (0.0, t), [y0, yd0], rtol=1e-12, atol=1e-20, method="DOP853")
            assert got == pytest.approx(sol.y[0, -1], rel=1e-8, abs=1e-8 * abs(y0) + 1e-20)
            assert gotd == pytest.approx(sol.y[1, -1], rel=1e-8, abs=1e-8 * abs(yd0) + 1e-12)


def test_the_coupling_s_sampler_and_the_carrier_s_are_the_engine_s():
    """``gas.interpolate`` (the coupling) and ``GridCarrier.sample`` (the engine's
    ``sample_grid``) locate and blend by the same functions: the same bits inside the nodes'
    range; a linear field is exact (to round-off) in both, and across the bounded edges'
    half cells the coupling extrapolates it while the carrier holds its edge value."""
    g = StaggeredGrid(nx=12, ny=8, lx=3e-3, ly=2e-3, x0=-1.5e-3, y0=-1e-3)

    def lin(p):
        return 2.0 + 300.0 * p[:, 0] - 700.0 * p[:, 1]

    def on(points):
        return lin(np.column_stack([a.ravel() for a in points])).reshape(points[0].shape)

    u, v, c = on(g.u_points()), on(g.v_points()), on(g.centres())
    car = GridCarrier(g, u, v, c)
    rng = np.random.default_rng(2)
    inner = np.column_stack([rng.uniform(g.x0 + g.dx, g.x0 + g.lx - g.dx, 500),
                             rng.uniform(g.y0 + g.dy, g.y0 + g.ly - g.dy, 500)])
    uv, eps = car.sample(inner)
    np.testing.assert_array_equal(uv[:, 0], interpolate_u(g, u, inner))
    np.testing.assert_array_equal(uv[:, 1], interpolate_v(g, v, inner))
    np.testing.assert_array_equal(eps, interpolate_centres(g, c, inner))
    np.testing.assert_allclose(eps, lin(inner), rtol=0, atol=1e-13)
    edge = np.column_stack([rng.uniform(g.x0, g.x0 + 0.5 * g.dx, 200),
                            rng.uniform(g.y0, g.y0 + 0.5 * g.dy, 200)])
    np.testing.assert_allclose(interpolate_centres(g, c, edge), lin(edge), rtol=0, atol=1e-13)
    held = np.column_stack([np.full(200, g.x0 + 0.5 * g.dx), np.full(200, g.y0 + 0.5 * g.dy)])
    np.testing.assert_allclose(car.sample(edge)[1], lin(held), rtol=0, atol=1e-13)


def test_the_face_piece_time_is_one_function_in_the_engine_and_numpy():
    """``engine.pieces._face_time`` and ``face_pieces.face_piece_time(*face_rooms(...))`` call
    the same compiled rooms and time: the same bits on a bent polyline, for centres on both
    sides and either direction of slip. Where the centre cannot come back (``W + w0`` within
    the room behind) the time is the closed form ``room_ahead / v_max``."""
    from types import SimpleNamespace

    from particle_erosion.contact.face_pieces import face_piece_time, face_rooms

    b = math.radians(20.0)
    p = np.array([[-math.cos(b), math.sin(b)], [0.0, 0.0], [2.0, 0.0],
                  [2.0 + math.cos(b), -math.sin(b)]]) * 1e-4
    d = np.diff(p, axis=0)
    length = np.hypot(*d.T)
    tang = d / length[:, None]
    walls = SimpleNamespace(a=p[:-1], tangent=tang, length=length, prev=np.array([-1, 0, 1]),
                            next=np.array([1, 2, -1]))
    end_vertex, v_in = np.array([1, 2, 3]), np.array([-1, 0, 1])
    rng = np.random.default_rng(9)
    n = 400
    x = np.column_stack([rng.uniform(0.0, 2e-4, n), rng.choice([-1.0, 1.0], n) * 2e-5])
    w0, wd0 = rng.normal(0.0, 1e-6, n), rng.normal(0.0, 5.0, n)
    at = 10.0 ** rng.uniform(5, 7, n)
    psi_t = at * rng.uniform(0.0, 1.0, n)
    tsign = rng.choice([-1.0, 1.0], n)
    eng = np.array([kn._face_time(x[j, 0], x[j, 1], 1, tsign[j], 0.0, w0[j], wd0[j], at[j],
                                  psi_t[j], walls.a, tang, length, end_vertex, v_in)
                    for j in range(n)])
    u0 = tsign * wd0  # the slip along the segment's tangent
    ahead = np.where(u0 >= 0.0, 1.0, -1.0)
    wf, speed = ahead * tsign * w0, np.abs(u0)
    room_ahead, room_behind = face_rooms(x, np.ones(n, dtype=np.int64), ahead, walls)
    npy = face_piece_time(room_ahead, room_behind, wf, speed, at, psi_t)
    np.testing.assert_array_equal(eng, npy)
    v_max = np.sqrt(speed**2 + (psi_t * wf) ** 2)
    alone = v_max / psi_t + wf <= room_behind
    assert alone.sum() > 20
    np.testing.assert_allclose(eng[alone], np.maximum(room_ahead[alone], 0.0) / v_max[alone],
                               rtol=1e-15)


def test_the_restitution_targets_are_one_function_and_the_correlations():
    """The models of ``restitution`` evaluate ``engine.onset.restitution_targets`` (what a
    contact's onset calls): Grant & Tabakoff's Eqs. (37)-(38) and Forder's fits as written,
    and a table linear in degrees, held beyond its ends."""
    from particle_erosion import restitution as rs

    beta = np.linspace(0.0, math.pi / 2, 181)
    for model, cn, ctt in ((rs.GrantTabakoffRestitution(), rs.GT_NORMAL_COEFFS,
                            rs.GT_TANGENTIAL_COEFFS),
                           (rs.ForderRestitution(), rs.FORDER_NORMAL_COEFFS,
                            rs.FORDER_TANGENTIAL_COEFFS)):
        e_n, e_t = model.targets(beta)
        kind, tab = restitution_table(model)
        eng = np.array([kn.restitution_targets(kind, tab, b) for b in beta])
        np.testing.assert_array_equal(np.column_stack([e_n, e_t]), eng)
        for e, coeffs in ((e_n, cn), (e_t, ctt)):
            closed = [sum(c * b**k for k, c in enumerate(coeffs)) for b in beta]
            np.testing.assert_allclose(e, closed, rtol=1e-14, atol=1e-15)
    table = rs.TableRestitution((10.0, 40.0, 90.0), (0.9, 0.6, 0.5), (0.95, 0.8, 0.7))
    e_n, e_t = table.targets(np.radians([0.0, 10.0, 25.0, 65.0, 90.0]))
    np.testing.assert_allclose(e_n, [0.9, 0.9, 0.75, 0.55, 0.5], rtol=1e-14)
    np.testing.assert_allclose(e_t, [0.95, 0.95, 0.875, 0.75, 0.7], rtol=1e-14)


@pytest.mark.parametrize("law", ["stokes", "schiller-naumann", "wen-yu"])
def test_the_drag_relaxation_rate_is_composed_once(law):
    """``f / tau_p`` is one composition (``gas.drag_laws``' ``reynolds_per_speed``,
    ``stokes_rate``, ``relaxation_rate``): the engine's scalar-path rate
    (``engine.flight._drag_rate`` on the ``Stepper``'s ``drag_k`` row), the hot flight's
    (Stokes: ``f = 1`` in both), the time step's drag bound (``_choose_dt``) and
    ``gas.drag.drag_rate`` (floats and arrays) give the same bits, and the closed form
    ``18 mu f(Re) / (rho_p d^2)`` to round-off."""
    from particle_erosion.config import load_run_config
    from particle_erosion.gas.drag import drag_rate
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("cascade", ["injection.parcels=60", f"gas.drag_law={law}"])
    sizes = {"distribution": "lognormal", "median": 30e-6, "sigma": 0.5, "min": 5e-6}
    cfg = cfg.model_validate({**cfg.model_dump(),
                              "particles": {**cfg.particles.model_dump(), "diameter": sizes}})
    sim = Simulation(cfg)
    g, d, rho_p = sim.gas, sim.p.diameter, float(sim.plan.density)
    code = kn.DRAG_LAW_CODES[law]
    drag_k = sim.stepper.drag_k
    assert np.unique(d).size > 10  # a size distribution: many diameters
    rng = np.random.default_rng(5)
    slip = rng.uniform(-80.0, 80.0, (d.size, 2))
    speed = np.sqrt(slip[:, 0] ** 2 + slip[:, 1] ** 2)
    engine = np.array([kn._drag_rate(sx, sy, drag_k[i, lay.DRAG_K_RE],
                                     drag_k[i, lay.DRAG_K_STOKES], g.density, 1.0, code)
                       for i, (sx, sy) in enumerate(slip)])
    floats = np.array([drag_rate(law, float(s), float(di), rho_p, g.density, g.viscosity)
                       for s, di in zip(speed, d, strict=True)])
    arrays = drag_rate(law, speed, d, np.full(d.size, rho_p), g.density, g.viscosity)
    np.testing.assert_array_equal(engine, floats)
    np.testing.assert_array_equal(engine, arrays)
    re = g.density * speed * d / g.viscosity
    closed = 18.0 * g.viscosity * drag_laws.factor_array(law, re, 1.0) / (rho_p * d**2)
    np.testing.assert_allclose(engine, closed, rtol=4e-15)
    if law == "stokes":  # the hot flight: rate h at h = 1 is the rate
        hot = [kn._flight(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, drag_k[i, lay.DRAG_K_STOKES],
                          r, math.log(r), 0.0, 0.0, code, True)[5] for i, r in enumerate(re)]
        np.testing.assert_array_equal(hot, engine)
    dtp = sim.stepper.dt_params.copy()
    dtp[lay.DT_DIAMETER_FRACTION] = 1e300  # the drag bound decides the step
    dtp[lay.DT_END_TIME] = 0.0
    d_min = dtp[lay.DT_D_MIN]
    for s in speed[:20]:
        want = dtp[lay.DT_DRAG_TIME_FRACTION] / drag_rate(
            law, float(max(s, dtp[lay.DT_GAS_MAX_SPEED])), float(d_min), rho_p, g.density,
            g.viscosity)
        assert kn._choose_dt(float(s), dtp) == want
