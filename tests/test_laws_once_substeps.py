"""The ``paper`` and ``verlet`` sub-steps and the free flight, each one compiled law (issue 13).

The engine (``engine.pieces._substep``, ``engine.particle_step``) and the single-impact paths
(``contact.integrators``, ``gas.coupling.exponential_step``) call the functions of
``contact.substep`` and ``engine.flight.free_flight``; each law is checked here against an
independent reference: the ODE solved by ``solve_ivp``, the scheme's defining equations, the
kinetic energy it removes, the analytic restitution of the linear spring-dashpot.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

pytest.importorskip("numba")

from particle_erosion.contact import substep as sub  # noqa: E402
from particle_erosion.contact.integrators import INTEGRATORS, WallFrameState  # noqa: E402
from particle_erosion.contact.model import ContactModel  # noqa: E402
from particle_erosion.engine.flight import free_flight  # noqa: E402
from particle_erosion.gas.carrier import AIR, Gas, vacuum  # noqa: E402
from particle_erosion.gas.coupling import exponential_step  # noqa: E402
from particle_erosion.particles import Particle  # noqa: E402

GRAVITY = (0.3, -9.81)
"""A gravity (m/s^2) with both components non-zero."""


def _flight_ode(rate, u, g):
    def rhs(_t, q):
        return [q[2], q[3], rate * (u[0] - q[2]) + g[0], rate * (u[1] - q[3]) + g[1]]
    return rhs


@pytest.mark.parametrize("rate", [0.0, 1e-3, 40.0, 3e3])
@pytest.mark.parametrize("g", [(0.0, 0.0), GRAVITY])
def test_free_flight_solves_the_drag_and_gravity_ode(rate, g):
    """``free_flight`` against ``solve_ivp`` of ``x' = v, v' = r (u - v) + g`` at a tight
    tolerance, for rates from none to 30 relaxation times in the flight."""
    x0, v0, u, h = (1e-3, -2e-3), (12.0, -3.0), (4.0, 1.5), 1e-2
    got = free_flight(x0[0], x0[1], v0[0], v0[1], u[0], u[1], g[0], g[1], rate, h)
    ref = solve_ivp(_flight_ode(rate, u, g), (0.0, h), [*x0, *v0], method="DOP853",
                    rtol=1e-13, atol=1e-16).y[:, -1]
    np.testing.assert_allclose(got[:4], ref, rtol=1e-10, atol=1e-15)
    reach = h if rate == 0.0 else -math.expm1(-rate * h) / rate
    assert got[4] == pytest.approx(reach, rel=1e-15)


def test_the_single_impact_flight_and_the_coupling_s_step_are_free_flight():
    """``IntegratorBase.fly`` and ``gas.coupling.exponential_step`` give free_flight's bits."""
    particle = Particle(20e-6)
    gas = Gas(AIR.density, AIR.viscosity, (3.0, -1.0))
    integ = INTEGRATORS["exact"](ContactModel(), particle, gas)
    st = WallFrameState(s=1e-4, z=5e-4, vs=20.0, vz=-7.0)
    rate = integ.drag_rate(st)
    want = free_flight(st.s, st.z, st.vs, st.vz, 3.0, -1.0, 0.0, 0.0, rate, 3e-5)
    integ.fly(st, 3e-5, rate)
    assert (st.s, st.z, st.vs, st.vz) == want[:4]

    rng = np.random.default_rng(3)
    x, v, u = rng.random((5, 2)), rng.standard_normal((5, 2)), rng.standard_normal((5, 2))
    r = rng.uniform(0.0, 50.0, 5)
    x1, v1 = exponential_step(x, v, u, r, 0.01, np.array(GRAVITY))
    for i in range(5):
        w = free_flight(x[i, 0], x[i, 1], v[i, 0], v[i, 1], u[i, 0], u[i, 1], *GRAVITY, r[i],
                        0.01)
        assert (x1[i, 0], x1[i, 1], v1[i, 0], v1[i, 1]) == w[:4]


def _random_contacts(rng, n):
    ang = rng.uniform(0.0, 2 * math.pi, n)
    return np.column_stack([np.cos(ang), np.sin(ang)])


def test_the_paper_substep_is_euler_and_trapezoid_and_its_work_the_energy_removed():
    """One ``paper`` sub-step meets its defining equations, and the contact's work over it is
    exactly the kinetic energy its force removes, ``-h F (v0 + v1) / 2`` (no drag, no
    gravity): ``m (|v1|^2 - |v0|^2) / 2`` to round-off."""
    rng = np.random.default_rng(7)
    m, h = 1.4e-12, 2e-9
    for _ in range(20):
        (nx, ny), = _random_contacts(rng, 1)
        tx, ty = -ny, nx
        vx, vy = rng.standard_normal(2) * 10.0
        kn_, en, kt, et = 5e3, 2e-5, 3e3, 1e-5
        y, w = 1e-7, -3e-8
        fn, ft = sub.contact_force(kn_, en, kt, et, y, w, vx * nx + vy * ny, vx * tx + vy * ty)
        assert fn == pytest.approx(kn_ * y - en * (vx * nx + vy * ny), rel=1e-14)
        fx, fy = sub.total_force(fn * nx + ft * tx, fn * ny + ft * ty, m, 0.0, 0.0, 0.0, 0.0,
                                 0.0, vx, vy)
        v1x, v1y, dx, dy = sub.paper_substep(h, m, fx, fy, vx, vy)
        np.testing.assert_allclose([v1x, v1y], [vx + h * fx / m, vy + h * fy / m], rtol=1e-14)
        np.testing.assert_allclose([dx, dy], [h * (vx + v1x) / 2, h * (vy + v1y) / 2],
                                   rtol=1e-14)
        work = (sub.paper_work(h, fn, vx * nx + vy * ny, v1x * nx + v1y * ny)
                + sub.paper_work(h, ft, vx * tx + vy * ty, v1x * tx + v1y * ty))
        de = 0.5 * m * ((v1x * v1x + v1y * v1y) - (vx * vx + vy * vy))
        assert -work == pytest.approx(de, rel=1e-9, abs=1e-14 * m * (vx * vx + vy * vy))


def test_the_verlet_kick_solves_its_implicit_equation_for_two_contacts():
    """The closed-form 2x2 solve of :func:`verlet_kick` satisfies
    ``m (v1 - v_h) = h/2 (S - C v1 + m r (u - v1) + m g)`` with ``C`` the two contacts'
    dashpots summed (:func:`damping_matrix`), to round-off."""
    rng = np.random.default_rng(11)
    m, h, mr = 2e-12, 1e-8, 3e-10
    u = np.array([2.0, -1.0])
    g = np.array(GRAVITY)
    for _ in range(20):
        normals = _random_contacts(rng, 2)
        c = np.zeros((2, 2))
        s = np.zeros(2)
        for (nx, ny), (en, et) in zip(normals, rng.uniform(1e-6, 1e-4, (2, 2)), strict=True):
            c00, c01, c11 = sub.damping_matrix(en, et, nx, ny)
            n, t = np.array([nx, ny]), np.array([-ny, nx])
            np.testing.assert_allclose([[c00, c01], [c01, c11]],
                                       en * np.outer(n, n) + et * np.outer(t, t), rtol=1e-13,
                                       atol=1e-20)
            c += [[c00, c01], [c01, c11]]
            y, w = rng.uniform(0.0, 1e-7), rng.uniform(-1e-8, 1e-8)
            sx, sy = sub.spring_force(5e3, 2e3, y, w, nx, ny)
            np.testing.assert_allclose([sx, sy], 5e3 * y * n - 2e3 * w * t, rtol=1e-13)
            s += (sx, sy)
        vh = rng.standard_normal(2) * 5.0
        v1 = np.array(sub.verlet_kick(h, m, mr, *u, *g, *vh, *s, c[0, 0], c[0, 1], c[1, 1]))
        residual = m * (v1 - vh) - 0.5 * h * (s - c @ v1 + mr * (u - v1) + m * g)
        assert np.abs(residual).max() <= 1e-14 * m * np.abs(vh).max()


def test_the_verlet_exit_time_is_the_drift_s_zero_overlap():
    """The overlap of the drift, ``y0 - h v_n0 - h^2 f_n / 2m``, vanishes at
    :func:`verlet_exit_time` (against the quadratic's roots by numpy)."""
    m = 1e-12
    for y0, vn0, fn in ((1e-8, 0.5, 2e-3), (3e-8, 0.1, -1e-7), (2e-9, 2.0, 0.0)):
        h = sub.verlet_exit_time(y0, vn0, fn, m)
        roots = np.roots([-0.5 * fn / m, -vn0, y0]) if fn != 0.0 else [y0 / vn0]
        want = min(r.real for r in np.atleast_1d(roots) if abs(r.imag) == 0 and r.real > 0)
        assert h == pytest.approx(want, rel=1e-12)


def _normal_impact(name, steps, model, gas):
    """``(e_n, work_n, kinetic energy lost)`` of a normal impact at 1 m/s by ``name``."""
    particle = Particle(10e-6)
    kw = {"steps_per_contact": steps} if name == "verlet" else {}
    integ = INTEGRATORS[name](model, particle, gas, **kw)
    st = WallFrameState(s=0.0, z=particle.radius + 1e-9, vs=0.0, vz=-1.0)
    t_col = model.constants_at_onset(particle.mass, particle.diameter, 1.0, 0.0).t_col
    for _ in range(100 * int(steps) + 1000):
        events = integ.step(st, t_col / steps)
        if events:
            ev = events[0]
            return ev.e_n, ev.work_normal, 0.5 * particle.mass * (ev.v_in_n**2 - ev.v_out_n**2)
    raise AssertionError("no rebound")


@pytest.mark.parametrize("name, order", [("paper", 1), ("verlet", 2)])
def test_the_single_impact_schemes_converge_to_the_spring_dashpot(name, order):
    """Through a normal impact in vacuum the schemes' restitution tends to the closed form's
    ``e_N`` at their order (the error ratio between ``N`` and ``4N`` sub-steps at least
    ``4^order / 2``), and the contact's work is the kinetic energy lost."""
    model = ContactModel()
    target = model.constants_at_onset(Particle(10e-6).mass, 10e-6, 1.0, 0.0).e_n
    errs = []
    for steps in (50.0, 200.0):
        e_n, work_n, lost = _normal_impact(name, steps, model, vacuum())
        errs.append(abs(e_n - target))
        assert work_n == pytest.approx(lost, rel=2.0 / steps**order)
    assert errs[0] / errs[1] >= 4.0**order / 2.0


def test_the_engine_cache_stamp_covers_the_sub_step_laws():
    """An edit of ``contact.substep`` (or of Eq. 14's ``contact.coulomb``) drops the engine's
    cached kernels (which compile their functions into themselves): the modules are in
    ``engine.onset.CONTACT_LAWS_STAMP``."""
    from particle_erosion import kernel_cache
    from particle_erosion.contact import (
        closures,
        collision_time,
        coulomb,
        face_pieces,
        onset_law,
        propagator,
        tangential,
    )
    from particle_erosion.engine import onset

    laws = (closures, collision_time, tangential, onset_law, propagator, face_pieces)
    assert onset.CONTACT_LAWS_STAMP == kernel_cache.kernels_fingerprint((*laws, sub, coulomb))


def test_the_single_impact_onset_is_the_flight_law_s_touch(monkeypatch):
    """``IntegratorBase.onset_time`` searches the gap of the one flight law (``free_flight``,
    as ``fly`` flies): the touch it finds is where ``free_flight`` puts the surface on the
    wall, and a test-only flight law swapped in for it (twice the drag rate) moves the touch
    to that law's, where a second copy of the formula would not follow."""
    from particle_erosion.contact.integrators import base

    particle = Particle(20e-6)
    gas = Gas(AIR.density, AIR.viscosity, (3.0, 12.0))  # a gas moving away from the wall
    integ = INTEGRATORS["exact"](ContactModel(), particle, gas)
    st = WallFrameState(s=1e-4, z=particle.radius + 2e-5, vs=20.0, vz=-30.0)
    rate, h = 5e3, 1e-4

    def touch(law):
        t = integ.onset_time(st, h, rate)
        assert t is not None and 0.0 < t < h
        z = law(st.s, st.z, st.vs, st.vz, 3.0, 12.0, 0.0, 0.0, rate, t)[1]
        # brentq's bracket (ROOT_RTOL t) at the approach speed, and z's round-off
        bound = 2.0 * abs(st.vz) * base.ROOT_RTOL * t + 8.0 * np.finfo(float).eps * st.z
        assert abs(z - particle.radius) <= bound
        return t

    t_law = touch(free_flight)

    def doubled(px, py, vx, vy, ux, uy, gvx, gvy, r, t):
        return free_flight(px, py, vx, vy, ux, uy, gvx, gvy, 2.0 * r, t)

    monkeypatch.setattr(base, "free_flight", doubled)
    t_doubled = touch(doubled)
    assert t_doubled > t_law * (1.0 + 1e-6)  # more drag toward a receding gas: later
