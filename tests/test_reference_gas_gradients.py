"""Flight through a gas with gradients against an independent integration of the same field.

Particles fly (no walls in reach) through a :class:`~particle_erosion.gas.field.GridCarrier`
whose velocity varies over the domain by about its mean, with Schiller-Naumann drag. The
reference integrates the equation of motion on the *same* interpolated field,

    x' = v,    v' = a(x, v) = r(|u(x) - v|) (u(x) - v),

with ``u`` from ``GridCarrier.sample`` (the bilinear field the engine samples, in NumPy and in
the compiled ``sample_grid``) and ``r`` from :func:`~particle_erosion.gas.drag.drag_rate`, by
SciPy's DOP853 at ``rtol = 1e-10``: the difference is the engine's step error alone.

**The bound.** The engine samples the gas at the start of each step and holds it, and the drag
rate of that slip, frozen over the step of length ``h`` (the step the engine chooses:
``run.diameter_fraction_per_step`` diameters at the largest speed, here the gas's). Within a
step the true acceleration departs from the frozen one, ``r_0 (u_0 - v)``, by a defect
``d(tau)`` that vanishes at the step's start and grows as ``q tau``,

    q = r J v + r'(s) s' (u - v),    s' = (u - v) . (J v - a) / s,

with ``J = du/dx`` (the bilinear field's gradient along the path) and ``s = |u - v|`` (the
``- r v'`` terms are the same in both and cancel). A step thus adds ``q h^2 / 2`` to the
velocity, and the steps up to ``t`` add ``(h / 2) int_0^t |q|``. The errors ``e = (e_x,
e_v)`` obey ``e' = A e + (0, d)`` with ``A`` the Jacobian of ``(v, a)``: ``da/dv = -r I - r' s
s_hat s_hat^T`` is negative definite (drag damps; ``r' >= 0``) and ``|da/dx| <= b = (r + s
r') |J|``, so in the norm ``sqrt(b |e_x|^2 + |e_v|^2)`` the errors grow at most as ``G(t) =
exp(sqrt(b) t)`` (``b`` its largest value on the path), and, since ``e_x' = e_v`` (the engine's
position is the exact integral of its velocity),

    |v - v_ref| <= G (h / 2) int_0^t |q| dt',
    |x - x_ref| <= G (h / 2) int_0^t int_0^t' |q| dt'' dt',

to first order in ``h``. ``q``, ``J`` and ``r'`` are evaluated along the reference path
(``J`` and ``r'`` by central differences of the sampler and of the drag law). Measured on
both backends (the same to the digits quoted), the errors are 0.84-0.90 of the first-order
terms, ``G`` is 2.0-2.2, and halving the step halves them (ratios 1.994-2.000; asserted
within 2.5 %): a field or drag law differing from the reference's would leave an error that
does not vanish with the step. The errors' being near the first-order term (asserted above
half of it) shows the paths do cross the gradients; a second-order flight would fail that,
and the bound would then be restated.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, solve_ivp

from particle_erosion.config import CaseConfig
from particle_erosion.gas.drag import drag_rate
from particle_erosion.gas.field import GridCarrier
from particle_erosion.gas.grid import StaggeredGrid
from particle_erosion.particles import ACTIVE
from particle_erosion.simulation import Simulation

D = 10e-6
"""Particle diameter (m): drag relaxes the slip by about a third over the flight."""

RHO = 2650.0
MU = 1.81e-5
RHO_F = 1.225
LAW = "schiller-naumann"
X = (-1.5e-3, 3e-3)
Y = (-1.5e-3, 1.5e-3)
END_TIME = 1.2e-4
"""Flight time (s): the particles cross about 1 mm, two to three gas cells."""

FRACTIONS = (4.0, 2.0)
"""``run.diameter_fraction_per_step`` of the two runs: steps of 1.3 and 0.65 us."""

FIELD_LENGTH = 0.6e-3
"""Length scale (m) of the gas field's variation."""

PARCELS = 4


def carrier() -> GridCarrier:
    """A smooth field on a coarse grid (9 x 6 cells of 0.5 mm), so the interpolated field is
    piecewise bilinear on the particles' scale: ``|J|`` up to 2e4 1/s."""
    g = StaggeredGrid(9, 6, X[0], Y[0], X[1] - X[0], Y[1] - Y[0])
    xu, yu = g.u_points()
    xv, yv = g.v_points()
    L = FIELD_LENGTH
    return GridCarrier(g, 18.0 + 8.0 * np.sin(yu / L) + 4.0 * np.cos(xu / L),
                       -6.0 * np.sin(xv / L) + 3.0 * np.cos(yv / L + 0.3))


CARRIER = carrier()


def case(backend: str, fraction: float) -> CaseConfig:
    return CaseConfig.model_validate({
        "domain": {"x": list(X), "y": list(Y), "left": "outlet", "right": "outlet",
                   "bottom": "outlet", "top": "outlet"},
        "gas": {"viscosity": MU, "density": RHO_F, "drag_law": LAW},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": [-1.2e-3, 0.0], "width": 1.6e-3, "velocity": [5.0, 2.0],
                      "parcels": PARCELS, "parcel_rate": 1e9},
        "contact": {"restitution": "0.6,0.8"},
        "run": {"backend": backend, "trajectories": 0, "end_time": END_TIME,
                "diameter_fraction_per_step": fraction, "stall_speed": 0.0},
        "walls": [{"type": "polyline", "name": "far", "points": [[9e-3, -0.1e-3],
                                                                 [9e-3, 0.1e-3]]}],
    })


def acceleration(x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``a(x, v)`` of the module docstring at rows of positions and velocities."""
    u, eps = CARRIER.sample(x)
    slip = u - v
    return drag_rate(LAW, np.hypot(*slip.T), D, RHO, RHO_F, MU, eps)[:, None] * slip


@functools.cache
def reference():
    """The reference paths of the parcels, each from its injection (dense output in the time
    since injection); one system, so the field is sampled for all parcels at once."""
    sim = Simulation(case("numpy", FRACTIONS[0]), carrier=CARRIER)
    x0, v0 = sim.plan.position, sim.plan.velocity

    def rhs(_t, y):
        y = y.reshape(-1, 4)
        return np.column_stack([y[:, 2:], acceleration(y[:, :2], y[:, 2:])]).ravel()

    sol = solve_ivp(rhs, (0.0, 1.1 * END_TIME), np.column_stack([x0, v0]).ravel(),
                    method="DOP853", rtol=1e-10, atol=1e-14, dense_output=True)
    assert sol.status == 0, sol.message
    return sol


def first_order_terms(t_end: np.ndarray, h: float, samples: int = 400):
    """Per parcel: ``(h / 2) int int |q|``, ``(h / 2) int |q|`` and ``G`` up to ``t_end``
    (module docstring), along the reference path."""
    sol = reference()
    dx, ds = 1e-9, 1e-6  # central differences: m in the field, relative in the slip
    out = []
    for i, t in enumerate(t_end):
        ts = np.linspace(0.0, t, samples)
        y = sol.sol(ts)[4 * i:4 * i + 4].T
        x, v = y[:, :2], y[:, 2:]
        u, eps = CARRIER.sample(x)
        jac = np.stack([(CARRIER.sample(x + dx * e)[0] - CARRIER.sample(x - dx * e)[0])
                        / (2.0 * dx) for e in np.eye(2)], axis=2)  # du_i/dx_k
        slip = u - v
        s = np.hypot(*slip.T)
        r = drag_rate(LAW, s, D, RHO, RHO_F, MU, eps)
        dr = (drag_rate(LAW, s * (1 + ds), D, RHO, RHO_F, MU, eps)
              - drag_rate(LAW, s * (1 - ds), D, RHO, RHO_F, MU, eps)) / (2.0 * ds * s)
        jv = np.einsum("nik,nk->ni", jac, v)
        s_dot = np.sum(slip * (jv - r[:, None] * slip), axis=1) / s
        q = np.hypot(*(r[:, None] * jv + (dr * s_dot)[:, None] * slip).T)
        iv = cumulative_trapezoid(q, ts, initial=0.0)
        ix = cumulative_trapezoid(iv, ts, initial=0.0)
        b = np.max((r + dr * s) * np.linalg.norm(jac, ord=2, axis=(1, 2)))
        out.append((0.5 * h * ix[-1], 0.5 * h * iv[-1], math.exp(math.sqrt(b) * t)))
    return np.array(out)


@functools.cache
def engine_errors(backend: str, fraction: float):
    """Per parcel: position and velocity errors against the reference, and the first-order
    terms of the run's step."""
    sim = Simulation(case(backend, fraction), carrier=CARRIER)
    sim.run()
    p = sim.p
    assert np.all(p.status == ACTIVE)  # all still in flight, in the field
    # the step the engine chose: the flight rule at the gas's largest speed, every step
    h = fraction * D / CARRIER.max_speed()
    assert sim.dt == pytest.approx(h, rel=1e-12)
    t = sim.state.time - p.t_inject
    y = np.array([reference().sol(ti)[4 * i:4 * i + 4] for i, ti in enumerate(t)])
    ex = np.hypot(*(p.x - y[:, :2]).T)
    ev = np.hypot(*(p.v - y[:, 2:]).T)
    return ex, ev, first_order_terms(t, h)


@pytest.mark.parametrize("fraction", FRACTIONS)
def test_flight_in_a_gas_with_gradients_within_the_first_order_bound(backend, fraction):
    """Every parcel's position and velocity within ``G`` times the first-order terms."""
    ex, ev, terms = engine_errors(backend, fraction)
    bx, bv, g = terms.T
    assert np.all(ex <= g * bx), (ex / bx, g)
    assert np.all(ev <= g * bv), (ev / bv, g)
    # the field's gradients matter on these paths: the errors are near their first-order term
    assert np.all(ex > 0.5 * bx) and np.all(ev > 0.5 * bv), (ex / bx, ev / bv)


def test_flight_in_a_gas_with_gradients_converges_at_first_order(backend):
    """Halving the step halves the errors: the engine's only departure from the reference is
    the frozen gas of a step."""
    coarse, fine = (engine_errors(backend, f) for f in FRACTIONS)
    for k in (0, 1):  # position, velocity
        ratio = coarse[k] / fine[k]
        assert np.all(np.abs(ratio - 2.0) < 0.05), ratio
