"""Issue 14, defect 2: narrow concave corners. Particles fired into V-notches of 1 to 45 degrees
half-angle: no loop of pieces of no length (a feature touched at a piece's start while the
centre moves away from it is no touch at once), a particle wedged between the two faces
flagged as jammed in a corner within a bounded number of pieces, the kinetic energy never
gained (targets ``e < 1``), no centre across a face, and the symmetric two-face rebound on the
bisector against a ``solve_ivp`` of the two-face contact.

The cost is counted, not timed: the pieces of every contact (the events' ``steps`` column) and
the particle-steps of the run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from particle_erosion.config import CaseConfig
from particle_erosion.engine import kernels as kn
from particle_erosion.engine.stepper import ONSET_NORMAL_FLOOR, corner_reason
from particle_erosion.simulation import Simulation

D = 40e-6
"""Particle diameter (m)."""

R = 0.5 * D
RHO = 2650.0
SPEED = 76.2
"""Injection speed (m/s), along +x, the notch's bisector."""

TARGETS = (0.6, 0.8)
"""Constant restitution targets ``e_N``, ``e_T``."""

STEPS_PER_CONTACT = 30

HALF_ANGLES = (1.0, 5.0, 10.0, 20.0, 45.0)
"""Half-angles (degrees) of the notches."""

PARCELS = 8

MAX_PARTICLE_STEPS = 4000
"""Particle-steps of a whole notch run (six parcels, a few hundred steps each at most)."""

MAX_PIECES_PER_CONTACT = int(kn.CORNER_COLLISION_TIMES * STEPS_PER_CONTACT) + 200
"""Pieces of one contact: a rebound takes about ``steps_per_contact``; a wedged particle is
flagged after :data:`~particle_erosion.engine.kernels.CORNER_COLLISION_TIMES` collision times
of pieces on both walls (plus those on one wall before the second touch)."""

ENERGY_ROUND_OFF = 1e-9
"""Relative tolerance of the kinetic energy's never growing (round-off of the pieces)."""


def notch(half_deg: float) -> tuple[float, float]:
    """Depth ``L`` (m, apex at the origin, mouth at ``x = -L``) and the mouth's half-width: 1 mm,
    or deeper where a particle would wedge (at ``r / sin(alpha)`` from the apex) near the
    mouth."""
    al = math.radians(half_deg)
    depth = max(1e-3, 2.0 * R / math.sin(al))
    return depth, depth * math.tan(al)


def notch_case(half_deg: float, parcels: int = PARCELS, width_frac: float = 0.8,
               trajectories: int = PARCELS, stall_speed: float = 0.01) -> CaseConfig:
    """Particles fired along +x into a V-notch of ``half_deg`` degrees half-angle, vacuum,
    from ``0.2 mm`` before its mouth, spread over ``width_frac`` of the mouth's half-width
    (one on the bisector for ``width_frac = 0``); the run ends when none moves faster than
    ``stall_speed`` (m/s). At 10 degrees, the set-up where 3 of 8 particles looped."""
    depth, half = notch(half_deg)
    x0 = -depth - 0.2e-3
    y_span = 1.5 * max(half, 1e-4)
    width = max(width_frac * half, 1e-30)
    return CaseConfig.model_validate({
        "name": "notch",
        "domain": {"x": [x0, 0.2e-3], "y": [-y_span, y_span], "left": "inlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": [x0 + 1e-6, 0.0], "width": width, "velocity": [SPEED, 0.0],
                      "parcels": parcels, "mass_flow_rate": 1e-9, "parcel_rate": 2e6},
        "contact": {"restitution": f"{TARGETS[0]},{TARGETS[1]}",
                    "steps_per_contact": STEPS_PER_CONTACT},
        "run": {"trajectories": trajectories, "stall_speed": stall_speed,
                "max_steps": 20_000},
        "walls": [{"type": "polyline", "name": "notch",
                   "points": [[-depth, half], [0.0, 0.0], [-depth, -half]]}],
    })


def free_speeds(ev: dict, particle: int) -> np.ndarray:
    """The particle's speed at the end of each of its contacts after which it touches
    nothing (no other contact of it open then), in order, with the injection speed first."""
    own = ev["particle"] == particle
    t0, t1 = ev["t_onset"][own], ev["t_end"][own]
    speed = np.hypot(ev["vx_out"][own], ev["vy_out"][own])
    order = np.argsort(t1, kind="stable")
    out = [SPEED]
    for k in order:
        if not np.any((t0 < t1[k]) & (t1 > t1[k])):
            out.append(speed[k])
    return np.array(out)


@pytest.fixture(scope="module", params=HALF_ANGLES, ids=lambda a: f"{a:g}deg")
def notch_run(request):
    half_deg = request.param
    sim = Simulation(notch_case(half_deg))
    sim.run()
    return half_deg, sim


def test_notch_runs_and_flags_only_jams(notch_run):
    """Every particle ends outside the domain, stalled, or flagged as jammed in a corner:
    none with too many pieces in a step (they looped on a piece of no length at 10 degrees
    and wedged for 100 000 pieces a step at 5)."""
    _, sim = notch_run
    assert sim.finished
    reasons = {why for _, why in sim.state.errors}
    assert reasons <= {corner_reason(kn)}, reasons
    led = sim.ledger()
    assert led.injected == PARCELS
    assert led.exited + led.error + led.active == PARCELS


def test_notch_cost_is_bounded_in_pieces(notch_run):
    """The run's particle-steps and each contact's pieces stay bounded (counted, not timed)."""
    _, sim = notch_run
    ev = sim.events.columns()
    assert sim.state.particle_steps <= MAX_PARTICLE_STEPS
    assert len(ev["steps"]) >= 1
    assert int(ev["steps"].max()) <= MAX_PIECES_PER_CONTACT


def test_notch_never_gains_kinetic_energy(notch_run):
    """With ``e < 1`` the speed between contacts never grows (vacuum: constant in flight)."""
    _, sim = notch_run
    ev = sim.events.columns()
    for i in np.unique(ev["particle"]):
        s = free_speeds(ev, int(i))
        assert np.all(s[1:] ** 2 <= s[:-1] ** 2 * (1.0 + ENERGY_ROUND_OFF)), (i, s)


def test_notch_no_centre_across_a_face(notch_run):
    """No recorded centre (every step of every particle) on the solid side of a face."""
    half_deg, sim = notch_run
    al = math.radians(half_deg)
    depth, _ = notch(half_deg)
    pts = np.concatenate([t.reshape(-1, 2) for t in sim.trajectories])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    assert pts.shape[0] > 0
    inside = pts[pts[:, 0] >= -depth]
    # distance to each face's line, positive on the fluid side (the wedge's inside)
    dist = -inside[:, 0] * math.sin(al) - np.abs(inside[:, 1]) * math.cos(al)
    assert np.all(dist > 0.0), float(dist.min())


@pytest.mark.parametrize(("half_deg", "integrator"),
                         [(1.0, "exact"), (5.0, "exact"), (5.0, "verlet"), (5.0, "paper")])
def test_wedged_particle_is_flagged_within_the_bound(half_deg, integrator):
    """A particle on the bisector of a narrow notch wedges between the faces and comes to
    rest there; with no stall speed to end the run it is flagged as jammed in a corner, its
    two contacts ended with their works (events of at most :data:`MAX_PIECES_PER_CONTACT`
    pieces), in a bounded number of steps (it wedged for 100 000 pieces a step)."""
    cfg = notch_case(half_deg, parcels=1, trajectories=0, stall_speed=0.0)
    cfg = cfg.model_copy(update={"contact": cfg.contact.model_copy(
        update={"integrator": integrator})})
    sim = Simulation(cfg)
    sim.run()
    assert sim.finished
    assert sim.state.errors == [(0, corner_reason(kn))]
    assert sim.state.particle_steps <= MAX_PARTICLE_STEPS
    ev = sim.events.columns()
    assert len(ev["steps"]) >= 2
    assert int(ev["steps"].max()) <= MAX_PIECES_PER_CONTACT
    assert np.all(ev["work_normal"] > 0.0)
    s = free_speeds(ev, 0)
    assert np.all(s[1:] ** 2 <= s[:-1] ** 2 * (1.0 + ENERGY_ROUND_OFF)), s


# -- the symmetric two-face rebound against solve_ivp --------------------------------------------
def two_face_reference(half_deg: float, sim: Simulation) -> np.ndarray:
    """Rebound velocity of a particle hitting both faces of the notch at once on its bisector:
    the linear spring-dashpot on each face (normal overlap, tangential stretch along the face,
    both with dashpots), the constants of a hit on two walls at once (from the speed, at the
    impact angle: ``ONSET_NORMAL_FLOOR``), integrated by ``solve_ivp`` until the overlaps
    return to zero."""
    al = math.radians(half_deg)
    m = RHO * math.pi / 6.0 * D**3
    vn, vt = SPEED * math.sin(al), SPEED * math.cos(al)
    vn_f = max(vn, ONSET_NORMAL_FLOOR * SPEED)
    lam = SPEED / vn_f
    k = sim.model.constants_arrays(m, D, lam * vn_f, lam * vt)
    kn_, en_, kt_, et_ = (float(k[q]) for q in ("k_n", "eta_n", "k_t", "eta_t"))
    # faces through the apex at angles +-alpha about -x; fluid-side normals and tangents
    normals = [np.array([-math.sin(al), -math.cos(al)]), np.array([-math.sin(al), math.cos(al)])]
    tangents = [np.array([-n[1], n[0]]) for n in normals]
    x_touch = -R / math.sin(al)  # the centre on the bisector touching both faces

    def rhs(_t, z):
        x, v = z[:2], z[2:4]
        f = np.zeros(2)
        for s in range(2):
            n, t = normals[s], tangents[s]
            y = R - float(np.dot(x, n))  # overlap (the face's line passes through the apex)
            w = z[4 + s]
            f += (kn_ * y - en_ * float(np.dot(v, n))) * n + (-kt_ * w - et_ * float(
                np.dot(v, t))) * t
        return [v[0], v[1], f[0] / m, f[1] / m, float(np.dot(v, tangents[0])),
                float(np.dot(v, tangents[1]))]

    def out(_t, z):
        return R - float(np.dot(z[:2], normals[0]))

    out.terminal, out.direction = True, -1
    t_end = 20 * float(k["t_col"])
    z0 = [x_touch, 0.0, SPEED, 0.0, 0.0, 0.0]
    sol = solve_ivp(rhs, (0.0, t_end), z0, events=out, rtol=1e-11, atol=1e-20,
                    first_step=float(k["t_col"]) * 1e-6, method="DOP853")
    assert sol.status == 1, "the reference contact did not end"
    return sol.y_events[0][0][2:4]


@pytest.mark.parametrize("half_deg", [20.0, 45.0])
def test_bisector_rebound_matches_two_face_reference(half_deg):
    """A particle on the bisector hits both faces at once: both springs act together (two
    slots, the exact pair flow) and the rebound is the reference's, to 1e-6 of the speed."""
    sim = Simulation(notch_case(half_deg, parcels=1, width_frac=0.0, trajectories=0))
    sim.run()
    assert not sim.state.errors
    ev = sim.events.columns()
    assert len(ev["t_onset"]) == 2  # one event per face, together
    first = np.argsort(ev["t_onset"])[:2]
    assert abs(ev["t_onset"][first[0]] - ev["t_onset"][first[1]]) <= 1e-15
    k = first[np.argmax(ev["t_end"][first])]  # the velocity when both have let go
    got = np.array([ev["vx_out"][k], ev["vy_out"][k]])
    ref = two_face_reference(half_deg, sim)
    assert np.hypot(*(got - ref)) <= 1e-6 * SPEED, (got, ref)
    assert np.hypot(*sim.p.v[0]) <= SPEED
