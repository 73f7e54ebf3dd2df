"""Rebounds on curved walls against an independent reference: the ``exact`` integrator's first
impacts on the cascade rotor's leading edge and on a many-sided circle, against the finely
sub-stepped velocity-Verlet contact of :mod:`particle_erosion.contact.verlet_reference` (the
same model and onset rules, brute force, no closed forms).

**The bound.** On a polyline the contact normal is a face's (which does not turn) or a
vertex's, ``n = (x - p) / |x - p|``, which turns at ``|dn/dt| = |v_perp| / |x - p| <=
omega = |v_in| / (r - delta_max)``: the speed never exceeds the impact speed in vacuum (the
contact only dissipates) and the centre stays at least ``r - delta_max`` from the vertex
(``delta_max`` the largest overlap). An ``exact`` piece freezes the normal it starts with; it
is exact until the normal begins to turn and then freezes it for at most ``h = t_col /
steps_per_contact`` (a vertex piece lasts at most ``h``; a face piece lasts the time the face
surely stays the contact feature plus ``h``, ``contact/face_pieces.py``). Within that time the
frozen normal is off by at most ``omega tau`` after ``tau``, so a piece misdirects the contact
force ``F`` by at most ``|F| omega h`` and its impulse by ``|F| omega h^2 / 2``; summed over the
contact the rebound velocity is off by at most

    |v_out - v_ref| <= C (h / 2) omega J,     J = int |F| dt / m,

to first order in ``h``. ``J`` is estimated by the flat-wall impulses per unit mass,
``(1 + e_N) |v_n| + (1 + e_T) |v_t|`` (onset components against the onset normal, the targets
``e_N``, ``e_T``). ``C`` covers that estimate (the dashpot's tensile tail, a tangential force
that changes sign), the feedback of the error on the rest of the contact, and how much of the
contact the normal actually turns at ``omega``: on a polygon it turns only in the vertices'
regions, a fraction ``(r - delta) / (R + r - delta)`` of a circle of radius ``R``'s contact.
The measured ratio of the error to ``(h / 2) omega J`` is at most 0.26 on the leading edge (a
nose radius of 2.75 um, far below the particle's radius: the normal turns at nearly ``omega``)
and 0.10 on the circle (radius three particle radii: the normal turns in the vertices' regions,
about a quarter of the contact), the same at ``steps_per_contact`` 10, 30 and 90 (first
order). ``C`` is set for each at about twice its largest ratio (:data:`C_BOUND`), so that
pieces 2.5 times as long as the rule fail.

**The reference's own error** converges at first order in its sub-step ``t_col / n_sub``
(the contact's end is found to a sub-step); it is estimated by the difference to the reference
at half the sub-steps, which bounds it whether its error shrinks monotonically or alternates in
sign (both seen). At :data:`N_SUB` it is at most 3e-4 of the impact speed, under a tenth of
every case's bound ``C (h / 2) omega J`` here; where an error is compared with a figure it is
allowed for.

**The README's figure**, "0.34 % at ``steps_per_contact = 30``" (largest rebound-velocity error
as a fraction of the impact speed over the eight heights of
``benchmarks/leading_edge_restitution.py``, whose set-up is reused here), is checked to its
printed digits, within the reference's error.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from benchmarks.leading_edge_restitution import LE, OFFSETS, RHO, SPEED, TARGETS, D
from benchmarks.leading_edge_restitution import case as leading_edge_case
from particle_erosion.config import CaseConfig
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.verlet_reference import ReferenceContact, verlet_contact
from particle_erosion.geometry.walls import WallSet
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.simulation import Simulation

N_SUB = 1000
"""Reference sub-steps per ``t_col``; its error is estimated against ``N_SUB // 2``."""

START_X = -0.95e-3
"""Injection abscissa of the leading-edge set-up (m), as in the benchmark."""

README_WORST = 0.0034
"""README: the largest rebound-velocity error at the leading edge, ``steps_per_contact = 30``,
as a fraction of the impact speed (printed to two digits of a per cent)."""

README_DIGITS = 0.5e-4
"""Half the last printed digit of :data:`README_WORST`."""

FINE_SUB = 4000
"""Reference sub-steps per ``t_col`` for the README's figure: a few times finer than
:data:`N_SUB`, which resolves the bounds but not a figure of 0.3 %."""

C_BOUND = {"leading_edge": 0.5, "circle": 0.2}
"""The constant ``C`` of the module docstring's bound, for each geometry."""

STEPS_PER_CONTACT = (10, 30)

CIRCLE_RADIUS = 60e-6
"""Radius (m) of the circle's vertices: three particle radii."""

CIRCLE_SIDES = 48
"""Sides of the polygon standing for the circle."""

CIRCLE_OFFSETS = (0.0, 30e-6, 55e-6)
"""Heights (m) of the particles' paths above the circle's centre: head-on, oblique, grazing."""

CIRCLE_START_X = -0.3e-3
"""Injection abscissa (m) of the circle's cases."""

MODEL = ContactModel(closure="mp", restitution=ConstantRestitution(*TARGETS))
"""The contact model of the cases (``contact.restitution`` constant, default closure)."""


def circle_case(y0: float, steps_per_contact: float) -> CaseConfig:
    """A particle of the leading-edge set-up fired along x at height ``y0`` at a closed
    polygon of :data:`CIRCLE_SIDES` sides inscribed in a circle of :data:`CIRCLE_RADIUS`."""
    phi = np.linspace(0.0, 2.0 * math.pi, CIRCLE_SIDES, endpoint=False) + 0.1
    points = np.column_stack([CIRCLE_RADIUS * np.cos(phi), CIRCLE_RADIUS * np.sin(phi)])
    return CaseConfig.model_validate({
        "name": "circle",
        "domain": {"x": [-0.4e-3, 0.4e-3], "y": [-0.4e-3, 0.4e-3], "left": "inlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": [CIRCLE_START_X, y0], "width": 1e-12, "velocity": [SPEED, 0.0],
                      "parcels": 1, "mass_flow_rate": 1e-9},
        "contact": {"restitution": f"{TARGETS[0]},{TARGETS[1]}",
                    "steps_per_contact": steps_per_contact},
        "run": {"trajectories": 0, "stall_speed": 0.0},
        "walls": [{"type": "polyline", "name": "circle", "closed": True,
                   "points": points.tolist()}],
    })


def leading_edge(k: int, steps_per_contact: float) -> CaseConfig:
    """The benchmark's case at its ``k``-th height."""
    return leading_edge_case(LE[1] + OFFSETS[k], steps_per_contact)


def circle(k: int, steps_per_contact: float) -> CaseConfig:
    return circle_case(CIRCLE_OFFSETS[k], steps_per_contact)


CASES = {"leading_edge": leading_edge, "circle": circle}
"""Case builders ``(k, steps_per_contact) -> CaseConfig`` of each geometry."""

STARTS = {"leading_edge": [(START_X, LE[1] + dy) for dy in OFFSETS],
          "circle": [(CIRCLE_START_X, y0) for y0 in CIRCLE_OFFSETS]}
"""Injection points (m) of each geometry's cases."""


def first_impact(cfg: CaseConfig) -> dict:
    """The engine's first impact: rebound velocity and largest overlap."""
    sim = Simulation(cfg)
    sim.run(max_steps=100_000)
    ev = sim.events.columns()
    assert len(ev["t_onset"]) >= 1, "the particle hit nothing"
    k = int(np.argmin(ev["t_onset"]))
    return {"v_out": np.array([ev["vx_out"][k], ev["vy_out"][k]]),
            "max_overlap": float(ev["max_overlap"][k])}


def first_order_term(ref: ReferenceContact, max_overlap: float, steps: float) -> float:
    """``(h / 2) omega J / |v_in|`` of the module docstring for this contact."""
    m = RHO * math.pi / 6.0 * D**3
    vn = -float(np.dot(ref.v_in, ref.n_in))
    vt = float(np.hypot(*(ref.v_in + vn * ref.n_in)))
    k = MODEL.constants_arrays(m, D, vn, vt)
    delta = max(max_overlap, float(k["max_overlap"]))
    h = float(k["t_col"]) / steps
    speed = float(np.hypot(*ref.v_in))
    omega = speed / (0.5 * D - delta)
    impulse = (1.0 + float(k["e_n"])) * vn + (1.0 + float(k["e_t"])) * vt
    return 0.5 * h * omega * impulse / speed


@functools.cache
def references(geometry: str) -> tuple[tuple[ReferenceContact, ...], WallSet]:
    """The reference contact of each case of ``geometry`` (``leading_edge``, ``circle``)."""
    walls = Simulation(CASES[geometry](0, 30)).walls.collision
    return tuple(verlet_contact(walls, start, (SPEED, 0.0), D, RHO, MODEL, n_sub=N_SUB)
                 for start in STARTS[geometry]), walls


@functools.cache
def engine_errors(geometry: str, steps: float) -> np.ndarray:
    """Per case of ``geometry``: the engine's rebound error and the first-order term (both
    fractions of the impact speed)."""
    refs, _ = references(geometry)
    out = []
    for k, ref in enumerate(refs):
        got = first_impact(CASES[geometry](k, steps))
        err = float(np.hypot(*(got["v_out"] - ref.v_out))) / SPEED
        out.append((err, first_order_term(ref, got["max_overlap"], steps)))
    return np.array(out)


def reference_error(geometry: str, k: int) -> float:
    """The reference's own error in case ``k`` (fraction of the impact speed), estimated by
    the reference at half the sub-steps (module docstring)."""
    refs, walls = references(geometry)
    coarse = verlet_contact(walls, STARTS[geometry][k], (SPEED, 0.0), D, RHO, MODEL,
                            n_sub=N_SUB // 2)
    return float(np.hypot(*(refs[k].v_out - coarse.v_out))) / SPEED


def test_leading_edge_worst_rebound_error_is_the_readme_figure():
    """At ``steps_per_contact = 30`` the largest rebound error over the benchmark's heights is
    the README's figure (to its digits, within the reference's error), against a reference at
    :data:`FINE_SUB` sub-steps (its error estimated from half as many)."""
    err = engine_errors("leading_edge", 30)[:, 0]
    k = int(np.argmax(err))
    _, walls = references("leading_edge")
    fine, half = (verlet_contact(walls, STARTS["leading_edge"][k], (SPEED, 0.0), D, RHO, MODEL,
                                 n_sub=n) for n in (FINE_SUB, FINE_SUB // 2))
    v_out = first_impact(CASES["leading_edge"](k, 30))["v_out"]
    worst = float(np.hypot(*(v_out - fine.v_out))) / SPEED
    ref_err = float(np.hypot(*(fine.v_out - half.v_out))) / SPEED
    assert ref_err < 0.05 * worst  # the reference resolves the error it measures
    assert abs(worst - README_WORST) <= README_DIGITS + ref_err, (worst, ref_err)


@pytest.mark.parametrize("geometry", ["leading_edge", "circle"])
@pytest.mark.parametrize("steps", STEPS_PER_CONTACT)
def test_curved_wall_rebounds_within_the_first_order_bound(geometry, steps):
    """Every rebound within ``C (h / 2) omega J`` of the reference (module docstring), at
    ``steps_per_contact`` 10 and 30 with the same ``C``."""
    e = engine_errors(geometry, steps)
    c = C_BOUND[geometry]
    assert np.all(e[:, 0] <= c * e[:, 1]), e[:, 0] / e[:, 1]
    assert np.max(e[:, 0] / e[:, 1]) > 0.2 * c  # not vacuous: the normals turn
