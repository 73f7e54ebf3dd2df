"""Flight through a gas with gradients against an independent integration of the same field.

Particles fly (no walls in reach) through a :class:`~particle_erosion.gas.field.GridCarrier`
whose velocity varies over the domain by about its mean: with Schiller-Naumann drag in a gas of
``eps_f = 1``, and with Wen-Yu drag in a gas whose volume fraction varies too. The reference
integrates the equation of motion on the *same* interpolated field,

    x' = v,    v' = a(x, v) = r(|u(x) - v|, eps_f(x)) (u(x) - v),

with ``u`` and ``eps_f`` from ``GridCarrier.sample`` (the bilinear field the engine samples,
in NumPy and in the compiled ``sample_grid``) and ``r`` from
:func:`~particle_erosion.gas.drag.drag_rate`, by SciPy's DOP853 at ``rtol = 1e-10``: the
difference is the engine's step error alone.

**The bound.** The engine samples the gas at the start of each step and holds it, and the drag
rate of that slip, frozen over the step of length ``h`` (the step the engine chooses:
``run.diameter_fraction_per_step`` diameters at the largest speed, here the gas's). Within a
step the true acceleration departs from the frozen one, ``r_0 (u_0 - v)``, by a defect
``d(tau)`` that vanishes at the step's start and grows as ``q tau``,

    q = r J v + r' (u - v),    r' = r_s s' + r_eps grad(eps_f) . v,
    s' = (u - v) . (J v - a) / s,

with ``J = du/dx`` (the bilinear field's gradient along the path), ``s = |u - v|`` and
``r_s``, ``r_eps`` the law's derivatives in the slip and the volume fraction (the ``- r v'``
terms are the same in both and cancel). A step thus adds ``q h^2 / 2`` to the velocity, and
the steps up to ``t`` add ``(h / 2) int_0^t |q|``. The errors ``e = (e_x, e_v)`` obey ``e' =
A e + (0, d)`` with ``A`` the Jacobian of ``(v, a)``: ``da/dv = -r I - r_s s s_hat s_hat^T``
is negative definite (drag damps; ``r_s >= 0``) and ``|da/dx| <= b = (r + s r_s) |J| + s
|r_eps| |grad(eps_f)|``, so in the norm ``sqrt(b |e_x|^2 + |e_v|^2)`` the errors grow at most
as ``G(t) = exp(sqrt(b) t)`` (``b`` its largest value on the path), and, since ``e_x' = e_v``
(the engine's position is the exact integral of its velocity),

    |v - v_ref| <= G (h / 2) int_0^t |q| dt',
    |x - x_ref| <= G (h / 2) int_0^t int_0^t' |q| dt'' dt',

to first order in ``h``. ``q``, ``J``, ``grad(eps_f)``, ``r_s`` and ``r_eps`` are evaluated
along the reference path by central differences of the sampler and of the drag law. Measured,
the errors are 0.84-0.90 (Schiller-Naumann)
and 0.66-0.85 (Wen-Yu) of the first-order terms, ``G`` is 2.0-2.2 and 2.7-3.2, and halving
the step halves them (ratios 1.994-2.002; asserted within 2.5 %): a field or drag law
differing from the reference's would leave an error that does not vanish with the step. The
errors' being near the first-order term (asserted above half of it) shows the paths do cross
the gradients; a second-order flight would fail that, and the bound would then be restated.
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
LAWS = ("schiller-naumann", "wen-yu")
"""Drag laws of the cases: Schiller-Naumann in a gas of ``eps_f = 1``, Wen-Yu in a gas whose
volume fraction varies too (0.75-0.95: the rate varies with it as ``eps_f^-2.65``)."""
X = (-1.5e-3, 3e-3)
Y = (-1.5e-3, 1.5e-3)
END_TIME = 1.2e-4
"""Flight time (s): the particles cross about 1 mm, two to three gas cells."""

FRACTIONS = (4.0, 2.0)
"""``run.diameter_fraction_per_step`` of the two runs: steps of 1.3 and 0.65 us."""

FIELD_LENGTH = 0.6e-3
"""Length scale (m) of the gas field's variation."""

PARCELS = 4


def carrier(law: str) -> GridCarrier:
    """A smooth field on a coarse grid (9 x 6 cells of 0.5 mm), so the interpolated field is
    piecewise bilinear on the particles' scale: ``|J|`` up to 2e4 1/s; for ``wen-yu`` with a
    varying volume fraction."""
    g = StaggeredGrid(9, 6, X[0], Y[0], X[1] - X[0], Y[1] - Y[0])
    xu, yu = g.u_points()
    xv, yv = g.v_points()
    L = FIELD_LENGTH
    eps = None
    if law == "wen-yu":
        xc, yc = np.meshgrid(g.xc, g.yc, indexing="ij")
        eps = 0.85 + 0.1 * np.sin(xc / L) * np.cos(yc / L)
    return GridCarrier(g, 18.0 + 8.0 * np.sin(yu / L) + 4.0 * np.cos(xu / L),
                       -6.0 * np.sin(xv / L) + 3.0 * np.cos(yv / L + 0.3), eps_f=eps)


CARRIERS = {law: carrier(law) for law in LAWS}


def case(law: str, fraction: float) -> CaseConfig:
    return CaseConfig.model_validate({
        "domain": {"x": list(X), "y": list(Y), "left": "outlet", "right": "outlet",
                   "bottom": "outlet", "top": "outlet"},
        "gas": {"viscosity": MU, "density": RHO_F, "drag_law": law},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": [-1.2e-3, 0.0], "width": 1.6e-3, "velocity": [5.0, 2.0],
                      "parcels": PARCELS, "parcel_rate": 1e9},
        "contact": {"restitution": "0.6,0.8"},
        "run": {"trajectories": 0, "end_time": END_TIME,
                "diameter_fraction_per_step": fraction, "stall_speed": 0.0},
        "walls": [{"type": "polyline", "name": "far", "points": [[9e-3, -0.1e-3],
                                                                 [9e-3, 0.1e-3]]}],
    })


def acceleration(law: str, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``a(x, v)`` of the module docstring at rows of positions and velocities."""
    u, eps = CARRIERS[law].sample(x)
    slip = u - v
    return drag_rate(law, np.hypot(*slip.T), D, RHO, RHO_F, MU, eps)[:, None] * slip


@functools.cache
def reference(law: str):
    """The reference paths of the parcels, each from its injection (dense output in the time
    since injection); one system, so the field is sampled for all parcels at once."""
    sim = Simulation(case(law, FRACTIONS[0]), carrier=CARRIERS[law])
    x0, v0 = sim.plan.position, sim.plan.velocity

    def rhs(_t, y):
        y = y.reshape(-1, 4)
        return np.column_stack([y[:, 2:], acceleration(law, y[:, :2], y[:, 2:])]).ravel()

    sol = solve_ivp(rhs, (0.0, 1.1 * END_TIME), np.column_stack([x0, v0]).ravel(),
                    method="DOP853", rtol=1e-10, atol=1e-14, dense_output=True)
    assert sol.status == 0, sol.message
    return sol


def first_order_terms(law: str, t_end: np.ndarray, h: float, samples: int = 400):
    """Per parcel: ``(h / 2) int int |q|``, ``(h / 2) int |q|`` and ``G`` up to ``t_end``
    (module docstring), along the reference path."""
    sol, car = reference(law), CARRIERS[law]
    dx, ds = 1e-9, 1e-6  # central differences: m in the field, relative in slip and eps_f

    def rate(s, eps):
        return drag_rate(law, s, D, RHO, RHO_F, MU, eps)

    out = []
    for i, t in enumerate(t_end):
        ts = np.linspace(0.0, t, samples)
        y = sol.sol(ts)[4 * i:4 * i + 4].T
        x, v = y[:, :2], y[:, 2:]
        u, eps = car.sample(x)
        ahead = [car.sample(x + dx * e) for e in np.eye(2)]
        behind = [car.sample(x - dx * e) for e in np.eye(2)]
        jac = np.stack([(a[0] - b[0]) / (2.0 * dx) for a, b in zip(ahead, behind, strict=True)],
                       axis=2)  # du_i/dx_k
        grad_eps = np.column_stack([(a[1] - b[1]) / (2.0 * dx)
                                    for a, b in zip(ahead, behind, strict=True)])
        slip = u - v
        s = np.hypot(*slip.T)
        r = rate(s, eps)
        r_s = (rate(s * (1 + ds), eps) - rate(s * (1 - ds), eps)) / (2.0 * ds * s)
        e_lo, e_hi = eps * (1 - ds), np.minimum(eps * (1 + ds), 1.0)
        r_eps = (rate(s, e_hi) - rate(s, e_lo)) / (e_hi - e_lo)
        jv = np.einsum("nik,nk->ni", jac, v)
        s_dot = np.sum(slip * (jv - r[:, None] * slip), axis=1) / s
        r_dot = r_s * s_dot + r_eps * np.sum(grad_eps * v, axis=1)
        q = np.hypot(*(r[:, None] * jv + r_dot[:, None] * slip).T)
        iv = cumulative_trapezoid(q, ts, initial=0.0)
        ix = cumulative_trapezoid(iv, ts, initial=0.0)
        b = np.max((r + r_s * s) * np.linalg.norm(jac, ord=2, axis=(1, 2))
                   + s * np.abs(r_eps) * np.hypot(*grad_eps.T))
        out.append((0.5 * h * ix[-1], 0.5 * h * iv[-1], math.exp(math.sqrt(b) * t)))
    return np.array(out)


@functools.cache
def engine_errors(law: str, fraction: float):
    """Per parcel: position and velocity errors against the reference, and the first-order
    terms of the run's step."""
    car = CARRIERS[law]
    sim = Simulation(case(law, fraction), carrier=car)
    sim.run()
    p = sim.p
    assert np.all(p.status == ACTIVE)  # all still in flight, in the field
    # the step the engine chose: the flight rule at the gas's largest speed, every step
    h = fraction * D / car.max_speed()
    assert sim.dt == pytest.approx(h, rel=1e-12)
    t = sim.state.time - p.t_inject
    y = np.array([reference(law).sol(ti)[4 * i:4 * i + 4] for i, ti in enumerate(t)])
    ex = np.hypot(*(p.x - y[:, :2]).T)
    ev = np.hypot(*(p.v - y[:, 2:]).T)
    return ex, ev, first_order_terms(law, t, h)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("fraction", FRACTIONS)
def test_flight_in_a_gas_with_gradients_within_the_first_order_bound(law, fraction):
    """Every parcel's position and velocity within ``G`` times the first-order terms."""
    ex, ev, terms = engine_errors(law, fraction)
    bx, bv, g = terms.T
    assert np.all(ex <= g * bx), (ex / bx, g)
    assert np.all(ev <= g * bv), (ev / bv, g)
    # the field's gradients matter on these paths: the errors are near their first-order term
    assert np.all(ex > 0.5 * bx) and np.all(ev > 0.5 * bv), (ex / bx, ev / bv)


@pytest.mark.parametrize("law", LAWS)
def test_flight_in_a_gas_with_gradients_converges_at_first_order(law):
    """Halving the step halves the errors: the engine's only departure from the reference is
    the frozen gas of a step."""
    coarse, fine = (engine_errors(law, f) for f in FRACTIONS)
    for k in (0, 1):  # position, velocity
        ratio = coarse[k] / fine[k]
        assert np.all(np.abs(ratio - 2.0) < 0.05), ratio
