"""Issue 14, defect 1: grazing contacts inside concave arcs, against a ``solve_ivp`` reference
of the same contact law on the true circle.

**The set-up.** A 40 um quartz particle at 76.2 m/s inside the lower half of a circle of
radius ``R`` (an open polyline of ``n`` equal segments, its vertices on the circle), its centre
starting at the middle of the chord that meets the circle of radius ``R - r`` at the grazing
angle ``beta`` at the bottom. In vacuum; Grant & Tabakoff's targets. The particle must not
cross the wall: every contact's largest overlap stays below the overlap limit
(``contact.max_overlap_fraction`` = 0.1 of the diameter) and the particle leaves the half
circle through its open top.

**The reference** integrates the particle's centre through its first contact on the true
circle: overlap ``delta = |x| - (R - r)``, normal ``n = -x / |x|``, the spring-dashpot of the
impact's onset constants (``ContactModel.constants_arrays`` from the onset speeds against the
true normal, raised by ``curvature_stiffness_factor`` with the centre's curvature ``1 / (R -
r)``), the tangential spring's stretch ``w`` carried with the turning tangent (``w' = v . t``)
as the engine carries it from face to face. ``solve_ivp`` (DOP853, tight tolerances) runs to the
overlap's return to zero. With ``mu`` (``contact.friction_coefficient``) the tangential force
is capped at ``mu max(F_n, 0)`` by the engine's rules, integrated mode by mode with events at
the switches: sticking until ``|F_t|`` reaches the cap; sliding (``F_t = -mu F_n sgn(v_t)``,
the stretch at the cap) until the slip stops or the cap outgrows the spring's trial force.

**The bound from the piece lengths.** Two first-order errors, one per kind of piece:

- *The wall's segments.* They turn by ``theta = pi / n`` at each vertex, so the face the
  particle first touches has a normal within ``theta / 2`` of the true circle's: the engine
  closes the contact from an onset angle within ``theta / 2`` of ``beta``. The onset constants
  (targets, stiffness) depend on that angle, and at grazing angles strongly; the reference's
  own spread over ``beta -+ theta / 2`` (two more reference runs) bounds this part.
- *The contact's pieces.* An ``exact`` piece freezes its face's normal for ``h = t_col /
  steps_per_contact`` beyond the time the face surely stays the contact
  (``contact/face_pieces.py``); inside the arc the true normal turns at ``omega <= |v_in| / (R -
  r)``, so the contact force is misdirected by at most ``omega h`` and its impulse by
  ``|F| omega h^2 / 2`` per piece: the rebound is off by at most ``(h / 2) omega J``, ``J =
  int |F| dt / m`` the contact's impulse per unit mass (from the reference), as in
  ``tests/test_reference_curved_walls.py``.

The measured ratio of the error to the sum of the two is 0.65-1.13 over the cases here at
``steps_per_contact`` 10, 30 and 90, and 0.73-0.87 with the Coulomb cap (the error falls
as ``1 / steps_per_contact`` where the pieces dominate: first order); ``C``
(:data:`C_BOUND`) is about twice the largest ratio. The
polyline's sagitta ``R theta^2 / 8`` (kept a sixteenth of the start's gap to the wall) is of
second order.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from particle_erosion.config import CaseConfig
from particle_erosion.contact.collision_time import (
    concave_path_curvature,
    curvature_stiffness_factor,
)
from particle_erosion.contact.model import ContactModel
from particle_erosion.particles import EXITED
from particle_erosion.simulation import Simulation

D = 40e-6
"""Particle diameter (m)."""
RHO = 2650.0
"""Quartz density (kg/m^3)."""
SPEED = 76.2
"""Impact speed (m/s)."""
OVERLAP_FRACTION = 0.1
"""The default overlap limit (fraction of the diameter)."""
C_BOUND = 2.0
"""The constant ``C`` of the module docstring's bound."""
STEPS_PER_CONTACT = 30.0
"""The default ``contact.steps_per_contact``."""
REFERENCE_RTOL = 1e-10
"""Relative tolerance of the reference's ``solve_ivp``."""

MODEL = ContactModel()
"""The default contact model (MP closure, Grant & Tabakoff targets, overlap limit 0.1 d)."""


def segments(radius: float, beta_deg: float) -> int:
    """Segments of the half circle: the sagitta ``R theta^2 / 8`` a sixteenth of the start's
    gap ``(R - r) beta^2 / 2``, ``theta`` at most ``beta / 4``, and at least 400."""
    r = 0.5 * D
    theta = math.radians(beta_deg) * math.sqrt((radius - r) / radius) / 2.0
    return max(400, math.ceil(math.pi / min(theta, 0.25 * math.radians(beta_deg))))


def start(radius: float, beta_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Start position and velocity: the middle of the chord meeting the circle of radius
    ``R - r`` at ``beta`` at its bottom point, aimed at it."""
    rc = radius - 0.5 * D
    b = math.radians(beta_deg)
    half = rc * math.sin(b)
    x0 = np.array([-half * math.cos(b), -rc + half * math.sin(b)])
    return x0, SPEED * np.array([math.cos(b), -math.sin(b)])


def arc_case(radius: float, beta_deg: float, n_seg: int, steps: float = 30.0) -> CaseConfig:
    """The engine's case (module docstring)."""
    x0, v0 = start(radius, beta_deg)
    phi = np.linspace(math.pi, 2.0 * math.pi, n_seg + 1)
    points = np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])
    span = 1.2 * radius
    return CaseConfig.model_validate({
        "name": "concave-arc",
        "domain": {"x": [-span, span], "y": [-span, span], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": x0.tolist(), "width": 1e-12, "velocity": v0.tolist(),
                      "parcels": 1, "mass_flow_rate": 1e-9},
        "contact": {"steps_per_contact": steps},
        "run": {"trajectories": 0, "stall_speed": 0.0},
        "walls": [{"type": "polyline", "name": "arc", "closed": False,
                   "points": points.tolist()}],
    })


@functools.cache
def engine(radius_d: float, beta_deg: float, steps: float = 30.0,
           mu: float | None = None) -> dict:
    """The engine's contacts in the arc of radius ``radius_d`` diameters (``mu``:
    ``contact.friction_coefficient``)."""
    radius = radius_d * D
    n_seg = segments(radius, beta_deg)
    cfg = arc_case(radius, beta_deg, n_seg, steps)
    cfg = cfg.model_copy(update={"contact": cfg.contact.model_copy(
        update={"friction_coefficient": mu})})
    sim = Simulation(cfg)
    sim.run(max_steps=200_000)
    ev = sim.events.columns()
    assert len(ev["t_onset"]) >= 1, "the particle hit nothing"
    k = int(np.argmin(ev["t_onset"]))
    return {"v_out": np.array([ev["vx_out"][k], ev["vy_out"][k]]),
            "max_overlap": np.asarray(ev["max_overlap"]), "x_end": sim.p.x[0].copy(),
            "status": int(sim.p.status[0]), "theta": math.pi / n_seg}


@functools.cache
def reference(radius_d: float, beta_deg: float, mu: float | None = None) -> dict:
    """The first contact on the true circle (module docstring): rebound velocity, largest
    overlap, impulse per unit mass and the raised collision time. ``mu``: the Coulomb cap."""
    radius = radius_d * D
    r = 0.5 * D
    rc = radius - r
    m = RHO * math.pi / 6.0 * D**3
    x0, v0 = start(radius, beta_deg)
    # free flight to |x| = R - r
    bq = float(x0 @ v0)
    cq = float(x0 @ x0) - rc * rc
    t_hit = (-bq + math.sqrt(bq * bq - float(v0 @ v0) * cq)) / float(v0 @ v0)
    xa = x0 + v0 * t_hit
    n = -xa / np.linalg.norm(xa)
    v0n = -float(v0 @ n)
    v0t = float(np.hypot(*(v0 + v0n * n)))
    c = MODEL.constants_arrays(m, D, v0n, v0t)
    lam = float(curvature_stiffness_factor(OVERLAP_FRACTION * D, c["k_n"] / m, c["e_n"], v0t,
                                           concave_path_curvature(radius, r)))
    kn, en = float(c["k_n"]) * lam**2, float(c["eta_n"]) * lam
    kt, et = float(c["k_t"]) * lam**2, float(c["eta_t"]) * lam
    t_c = float(c["duration"]) / lam

    def frame(s):
        x, v = s[0:2], s[2:4]
        dist = math.hypot(x[0], x[1])
        nrm = -x / dist
        tng = np.array([-nrm[1], nrm[0]])
        fn = kn * (dist - rc) + en * (-(v @ nrm))
        return nrm, tng, fn, float(v @ tng)

    def forces(s, slide):
        """Normal and tangential force; sliding (``slide`` = the slip's sign), Coulomb's."""
        nrm, tng, fn, vt = frame(s)
        ft = -slide * mu * max(fn, 0.0) if slide else -kt * s[4] - et * vt
        return nrm, tng, fn, ft, vt

    def rhs_of(slide):
        def rhs(_t, s):
            nrm, tng, fn, ft, vt = forces(s, slide)
            acc = (fn * nrm + ft * tng) / m
            return [s[2], s[3], acc[0], acc[1], vt, math.hypot(fn, ft) / m]
        return rhs

    def out(_t, s):
        return math.hypot(s[0], s[1]) - rc

    out.terminal, out.direction = True, -1

    def cap_exceeded(_t, s):  # sticking: |F_t| reaches mu max(F_n, 0)
        _, _, fn, ft, _ = forces(s, 0)
        return abs(ft) - mu * max(fn, 0.0)

    cap_exceeded.terminal, cap_exceeded.direction = True, 1

    def slip_rate(s):
        """``kt |w'| - eta_t mu F_n / m - mu dF_n/dt``: the slide goes on while >= 0."""
        x, v = s[0:2], s[2:4]
        nrm, tng, fn, vt = frame(s)
        if fn <= 0.0:
            return kt * abs(vt)
        dist = math.hypot(x[0], x[1])
        _, _, _, ft, _ = forces(s, int(np.sign(vt)))
        acc = (fn * nrm + ft * tng) / m
        # overlap rate -(v . n) and its derivative with n = -x / |x| turning
        yd = -float(v @ nrm)
        ydd = -float(acc @ nrm) + (float(v @ v) - yd * yd) / dist
        return kt * abs(vt) - et * mu * fn / m - mu * (kn * yd + en * ydd)

    def slip_stops(_t, s):
        return frame(s)[3]

    slip_stops.terminal = True

    def slide_ends(_t, s):
        return slip_rate(s)

    slide_ends.terminal, slide_ends.direction = True, -1
    tol = dict(method="DOP853", rtol=REFERENCE_RTOL, dense_output=True, max_step=t_c / 50.0,
               atol=[1e-12 * D] * 2 + [1e-12 * SPEED] * 2 + [1e-12 * D, 1e-12 * SPEED])
    s0 = np.array([xa[0], xa[1], v0[0], v0[1], 0.0, 0.0])
    t0 = 0.0
    slide = 0
    if mu is not None:  # the engine's rule at onset: slipping with the force at the cap
        _, _, fn, ft, vt = forces(s0, 0)
        if abs(ft) >= mu * max(fn, 0.0):  # the dashpot alone beyond the cap
            if slip_rate(s0) >= 0.0:
                slide = int(np.sign(vt))
            else:  # a slide of no duration: the stretch reset to the cap
                s0[4] = (np.sign(vt) * mu * max(fn, 0.0) - et * vt) / kt
    peaks = []
    while True:
        events = ([out] if mu is None else [out, slip_stops, slide_ends] if slide
                  else [out, cap_exceeded])
        sol = solve_ivp(rhs_of(slide), (t0, t0 + 50.0 * t_c), s0, events=events, **tol)
        assert sol.status == 1, "the reference contact did not end"
        hit = [k for k, te in enumerate(sol.t_events) if len(te)]
        t1 = float(min(sol.t_events[k][0] for k in hit))
        ts = np.linspace(t0, t1, 2001)
        xs = sol.sol(ts)
        peaks.append(float((np.hypot(xs[0], xs[1]) - rc).max()))
        s0 = sol.sol(t1)
        t0 = t1
        if math.hypot(s0[0], s0[1]) - rc <= 0.0 or 0 in [k for k in hit
                                                         if sol.t_events[k][0] == t1]:
            break
        nrm, tng, fn, ft, vt = forces(s0, slide)
        if slide:  # the slide ends: the spring takes the force at the cap
            s0[4] = (slide * mu * max(fn, 0.0) - et * vt) / kt
            slide = 0
        else:
            slide = int(np.sign(vt))
            s0[4] = (slide * mu * max(fn, 0.0) - et * vt) / kt
    return {"v_out": np.array([s0[2], s0[3]]), "max_overlap": max(peaks),
            "impulse": float(s0[5]), "t_col": float(c["t_col"]) / lam}


CASES = [(25.0, 1.0), (25.0, 0.1), (100.0, 0.1), (1.0, 0.1), (3.0, 10.0), (25.0, 30.0)]
"""(arc radius in diameters, grazing angle in degrees) of the tests."""


@pytest.mark.parametrize("radius_d, beta_deg", CASES)
def test_no_crossing_inside_concave_arcs(radius_d, beta_deg):
    """Every contact stays under the overlap limit and the particle leaves through the open
    top of the half circle (at 1 degree in an arc of 25 diameters it crossed the wall, its
    overlap 0.52 d)."""
    got = engine(radius_d, beta_deg)
    assert got["status"] == EXITED
    assert np.all(got["max_overlap"] < OVERLAP_FRACTION * D), got["max_overlap"] / D
    assert got["x_end"][1] > 0.0, got["x_end"]


def spread(radius_d: float, beta_deg: float, theta: float, mu: float | None = None) -> float:
    """The reference's largest change of rebound velocity (m/s) for onset angles ``beta -+
    theta / 2`` (module docstring)."""
    ref = reference(radius_d, beta_deg, mu)["v_out"]
    half = math.degrees(0.5 * theta)
    return max(float(np.hypot(*(reference(radius_d, beta_deg + s * half, mu)["v_out"] - ref)))
               for s in (-1.0, 1.0))


@pytest.mark.parametrize("radius_d, beta_deg, steps", [c + (STEPS_PER_CONTACT,) for c in CASES]
                         + [(1.0, 0.1, 10.0)])
def test_first_rebound_matches_the_true_circle(radius_d, beta_deg, steps):
    """The first contact's rebound is the reference's within ``C`` times the two first-order
    terms, and its largest overlap is under the limit in the reference too (the floor holds
    the law, not only its integration)."""
    check_rebound(radius_d, beta_deg, steps, None)


def check_rebound(radius_d: float, beta_deg: float, steps: float, mu: float | None) -> float:
    """The first rebound within the module docstring's bound of the reference's; returns the
    bound (m/s)."""
    got = engine(radius_d, beta_deg, steps, mu)
    ref = reference(radius_d, beta_deg, mu)
    assert ref["max_overlap"] < OVERLAP_FRACTION * D
    err = float(np.hypot(*(got["v_out"] - ref["v_out"])))
    omega = SPEED / ((radius_d - 0.5) * D)
    pieces = 0.5 * ref["t_col"] / steps * omega * ref["impulse"]
    bound = C_BOUND * (pieces + spread(radius_d, beta_deg, got["theta"], mu))
    assert err <= bound, (err / SPEED, bound / SPEED, got["v_out"], ref["v_out"])
    return bound


FRICTION = 0.4
"""A sliding coefficient of quartz on steel (``docs/concave_contacts.md``)."""

CAPPED_CASES = [(100.0, 1.0), (3.0, 10.0), (25.0, 30.0)]
"""Cases of the Coulomb cap whose first contact, and the reference's at ``beta -+ theta / 2``,
end inside the arc (at 0.1 degree in 25 diameters, and at 0.875 degree, the capped particle
slides on to the arc's end, which the reference does not model)."""


@pytest.mark.parametrize("radius_d, beta_deg", CAPPED_CASES)
def test_coulomb_cap_inside_concave_arcs(radius_d, beta_deg):
    """With ``contact.friction_coefficient`` the contacts stay under the overlap limit, the
    particle leaves through the top, and the first rebound is the capped reference's within the
    same bound, far from the uncapped law's (whose tangential spring takes 5-25 % of the speed
    more)."""
    got = engine(radius_d, beta_deg, STEPS_PER_CONTACT, FRICTION)
    assert got["status"] == EXITED
    assert np.all(got["max_overlap"] < OVERLAP_FRACTION * D), got["max_overlap"] / D
    assert got["x_end"][1] > 0.0, got["x_end"]
    bound = check_rebound(radius_d, beta_deg, STEPS_PER_CONTACT, FRICTION)
    uncapped = reference(radius_d, beta_deg)["v_out"]
    assert float(np.hypot(*(got["v_out"] - uncapped))) > bound  # the uncapped law fails it


@pytest.mark.parametrize("radius_d, beta_deg", [(3.0, 30.0), (10.0, 10.0), (10.0, 30.0),
                                                (25.0, 10.0), (25.0, 0.1), (1.0, 0.1)])
def test_coulomb_cap_neither_crosses_nor_loops(radius_d, beta_deg):
    """With the cap, no contact beyond the limit and no particle flagged (stick and slide
    handing a state to each other at once cut pieces of no length until the piece limit)."""
    got = engine(radius_d, beta_deg, STEPS_PER_CONTACT, FRICTION)
    assert got["status"] == EXITED
    assert np.all(got["max_overlap"] < OVERLAP_FRACTION * D), got["max_overlap"] / D
    assert got["x_end"][1] > 0.0, got["x_end"]
