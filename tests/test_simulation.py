"""The ensemble engine against closed-form physics.

Every case is small: a domain of a few millimetres, 50 um quartz parcels in vacuum with constant
restitution targets, so that a rebound has an analytic answer (the single-impact model of
:mod:`particle_erosion.impact` on an analytic plane, or ``e_N`` times the normal speed).
Each :class:`Simulation` builds a distance grid of the domain, so domains stay small.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from particle_erosion.config import (
    CaseConfig,
    InjectionConfig,
    LogNormalDiameter,
    ParticlesConfig,
    RosinRammlerDiameter,
    load_run_config,
)
from particle_erosion.contact.model import ContactModel
from particle_erosion.errors import InputError
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, simulate_impact
from particle_erosion.injection import mean_cube, plan_injection
from particle_erosion.particles import ACTIVE, ERROR, EXITED, PENDING, Particle
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.runner import run_case
from particle_erosion.simulation import Simulation

D = 50e-6
"""Particle diameter (m)."""
R = 0.5 * D
RHO = 2650.0
V = 76.2
"""Impact speed (m/s), the paper's 250 ft/s."""
E_N, E_T = 0.6, 0.8
"""Constant restitution targets of every case here."""
MASS = Particle(D, RHO).mass
ALL_OUT = ("outlet", "outlet", "outlet", "outlet")
FAR_WALL = [{"type": "polyline", "name": "far", "points": [[5e-3, -0.1e-3], [5e-3, 0.1e-3]]}]
"""A wall well outside the domain (a case needs one), never reached."""

def make_case(walls, position, velocity, *, parcels=1, width=1e-30, x=(-1.5e-3, 1.5e-3),
              y=(-1.5e-3, 1.5e-3), sides=ALL_OUT, run=None, parcel_rate=None,
              particles=None) -> CaseConfig:
    """A vacuum case with constant restitution (0.6, 0.8); ``width=1e-30`` puts every parcel
    exactly at ``position``."""
    injection = {"position": list(position), "width": width, "velocity": list(velocity),
                 "parcels": parcels}
    if parcel_rate is not None:
        injection["parcel_rate"] = parcel_rate
    run = dict(run or {})
    return CaseConfig.model_validate({
        "domain": {"x": list(x), "y": list(y), "left": sides[0], "right": sides[1],
                   "bottom": sides[2], "top": sides[3]},
        "gas": {"model": "vacuum"},
        "particles": particles or {"density": RHO,
                                   "diameter": {"distribution": "constant", "value": D}},
        "injection": injection,
        "contact": {"restitution": f"{E_N},{E_T}"},
        "run": run,
        "walls": walls,
    })


def run_to_end(cfg: CaseConfig, max_steps: int = 20_000) -> Simulation:
    sim = Simulation(cfg)
    sim.run(max_steps=max_steps)
    assert sim.finished
    return sim


def out_velocity(ev, k=0) -> np.ndarray:
    return np.array([ev["vx_out"][k], ev["vy_out"][k]])


def reference_impact(angle_deg: float):
    """The single-impact model: analytic plane, same particle, speed, targets, vacuum."""
    setup = ImpactSetup(particle=Particle(D, RHO), speed=V, angle_deg=angle_deg,
                        model=ContactModel(restitution=ConstantRestitution(E_N, E_T)),
                        integrator="exact", gas=vacuum())
    return simulate_impact(setup).event


def assert_clean(sim: Simulation, exits: bool = True) -> None:
    """No error particles, every parcel accounted for, exits by side add up."""
    led = sim.ledger()
    assert led.balanced and led.error == 0, sim.state.errors
    assert not sim.state.errors
    if exits:
        assert sum(sim.state.exits.values()) == led.exited, sim.state.exits


# ---------------------------------------------------------------------------------------------
# 1. A face: rebound equals the analytic plane, at any time step
# ---------------------------------------------------------------------------------------------
START_DISTANCE = 0.93e-3
"""Path length (m) from injection to the touch: not a multiple of any step travel used here."""


def face_case(kind: str, angle: float, fraction: float):
    """A hit at ``angle`` touching the origin: ``kind='polyline'`` is a horizontal open plate
    approached obliquely, ``'rectangle'`` a closed plate inclined at ``angle`` approached
    horizontally (the paper's Fig. 3). Returns the case, tangent and outward normal."""
    b = math.radians(angle)
    if kind == "polyline":
        t, n = np.array([1.0, 0.0]), np.array([0.0, 1.0])
        vhat = np.array([0.0, -1.0]) if angle == 90 else np.array([math.cos(b), -math.sin(b)])
        walls = [{"type": "polyline", "name": "plate", "points": [[-1.4e-3, 0.0], [1.4e-3, 0.0]]}]
    else:
        if angle == 90:
            t, n = np.array([0.0, 1.0]), np.array([-1.0, 0.0])
        else:
            t, n = np.array([math.cos(b), math.sin(b)]), np.array([-math.sin(b), math.cos(b)])
        vhat = np.array([1.0, 0.0])
        half, thick = 0.8e-3, 0.2e-3
        corners = [-half * t, half * t, half * t - thick * n, -half * t - thick * n]
        walls = [{"type": "polyline", "name": "plate", "closed": True,
                  "points": [c.tolist() for c in corners]}]
    start = R * n - START_DISTANCE * vhat
    cfg = make_case(walls, start, V * vhat, run={"diameter_fraction_per_step": fraction})
    return cfg, t, n


@pytest.mark.parametrize("fraction", [0.5, 20.0], ids=["dt-small", "dt-20d"])
@pytest.mark.parametrize("kind", ["polyline", "rectangle"])
@pytest.mark.parametrize("angle", [20.0, 45.0, 90.0])
def test_face_bounce_matches_analytic_plane(angle, kind, fraction):
    """A face hit recovers the targets and the analytic plane's rebound and works, at any dt."""
    cfg, t, n = face_case(kind, angle, fraction)
    sim = run_to_end(cfg)
    ev = sim.events.columns()
    assert len(sim.events) == 1
    ref = reference_impact(angle)
    b = math.radians(angle)
    vn, vt = V * math.sin(b), (0.0 if angle == 90 else V * math.cos(b))
    assert ev["e_n"][0] == pytest.approx(E_N, abs=1e-9)
    if angle == 90:
        assert math.isnan(ev["e_t"][0])
    else:
        assert ev["e_t"][0] == pytest.approx(E_T, abs=1e-9)
    assert ev["speed"][0] == pytest.approx(V, rel=1e-12, abs=0)
    assert ev["angle"][0] == pytest.approx(b, abs=1e-12)
    np.testing.assert_allclose([ev["nx"][0], ev["ny"][0]], n, rtol=0, atol=1e-12)
    expected = ref.v_out_t * t + ref.v_out_n * n
    np.testing.assert_allclose(out_velocity(ev), expected, rtol=0, atol=1e-9 * V)
    assert ref.v_out_n == pytest.approx(E_N * vn, rel=1e-12, abs=0)
    w_n = 0.5 * MASS * vn**2 * (1 - E_N**2)
    w_t = 0.5 * MASS * vt**2 * (1 - E_T**2)
    assert ev["work_normal"][0] == pytest.approx(w_n, rel=1e-9, abs=0)
    assert ev["work_tangential"][0] == pytest.approx(w_t, rel=1e-9, abs=1e-9 * w_n)
    assert ev["t_end"][0] - ev["t_onset"][0] == pytest.approx(ref.contact_time, rel=1e-9, abs=0)
    np.testing.assert_allclose(sim.walls.primary.normal[ev["element"][0]], n, rtol=0, atol=1e-12)
    if fraction > 1:  # the step really is much longer than the contact
        assert sim.dt > 20 * ref.contact_time
    assert_clean(sim)


def test_contact_starting_at_the_end_of_a_step_gives_one_event():
    """A drop whose touch falls exactly on a step boundary records one event, e_n = target."""
    walls = [{"type": "polyline", "name": "plate", "points": [[-1.4e-3, 0.0], [1.4e-3, 0.0]]}]
    cfg = make_case(walls, (0.0, R + 20 * D), (0.0, -V),
                    run={"diameter_fraction_per_step": 20.0})
    sim = run_to_end(cfg)
    ev = sim.events.columns()
    assert len(sim.events) == 1, ev["e_n"]
    assert ev["e_n"][0] == pytest.approx(E_N, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# 2. Vertices: convex corner and polyline end
# ---------------------------------------------------------------------------------------------
HALF = 0.3e-3
SQUARE = [{"type": "polyline", "name": "square", "closed": True,
           "points": [[-HALF, -HALF], [HALF, -HALF], [HALF, HALF], [-HALF, HALF]]}]
"""A solid square; its corner (HALF, HALF) is convex."""


def diagonal_hit() -> Simulation:
    c = -V * math.sqrt(0.5)  # identical components: the path is exactly the diagonal
    return run_to_end(make_case(SQUARE, (0.9e-3, 0.9e-3), (c, c)))


def test_convex_corner_head_on_rebounds_along_the_bisector():
    """A hit along a square's diagonal: vertex normal, rebound along it at e_n * v."""
    sim = diagonal_hit()
    ev = sim.events.columns()
    assert len(sim.events) == 1
    corner = np.array([HALF, HALF])
    onset = np.array([ev["x_onset"][0], ev["y_onset"][0]])
    assert np.hypot(*(onset - corner)) == pytest.approx(R, rel=1e-9, abs=0)
    normal = np.array([ev["nx"][0], ev["ny"][0]])
    np.testing.assert_allclose(normal, (onset - corner) / R, rtol=0, atol=1e-9)
    np.testing.assert_allclose(normal, [math.sqrt(0.5)] * 2, rtol=0, atol=1e-12)
    v_out = out_velocity(ev)
    np.testing.assert_allclose(v_out, E_N * V * normal, rtol=0, atol=1e-9 * V)
    assert ev["e_n"][0] == pytest.approx(E_N, abs=1e-9)
    assert ev["angle"][0] == pytest.approx(math.pi / 2, abs=1e-12)
    assert ev["element"][0] in (1, 2)  # a segment adjacent to the corner
    assert ev["work_normal"][0] == pytest.approx(0.5 * MASS * V**2 * (1 - E_N**2), rel=1e-9, abs=0)
    assert sim.ledger().error == 0


def test_convex_corner_head_on_has_no_tangential_restitution():
    """A head-on vertex hit is a normal impact: e_t is NaN, not a round-off ratio."""
    ev = diagonal_hit().events.columns()
    assert math.isnan(ev["e_t"][0]), ev["e_t"][0]


PLATE_END = [{"type": "polyline", "name": "plate", "points": [[-1.0e-3, 0.0], [0.0, 0.0]]}]
"""An open plate ending at the origin."""


@pytest.mark.parametrize("offset", [0.0, 0.4, 0.9])
def test_polyline_end_vertex_normal_and_energy(offset):
    """A drop onto a plate's end: normal from the vertex to the centre; energy = works."""
    sim = run_to_end(make_case(PLATE_END, (offset * R, 1.0e-3), (0.0, -V)))
    ev = sim.events.columns()
    assert len(sim.events) == 1
    onset = np.array([ev["x_onset"][0], ev["y_onset"][0]])
    assert np.hypot(*onset) == pytest.approx(R, rel=1e-9, abs=0)
    np.testing.assert_allclose([ev["nx"][0], ev["ny"][0]], onset / R, rtol=0, atol=1e-9)
    assert ev["element"][0] == 0
    v_out = out_velocity(ev)
    lost = 0.5 * MASS * (V**2 - v_out @ v_out)
    assert ev["work_normal"][0] + ev["work_tangential"][0] == pytest.approx(lost, rel=1e-9, abs=0)
    if offset == 0.0:  # head-on onto the end point
        np.testing.assert_allclose(v_out, [0.0, E_N * V], rtol=0, atol=1e-9 * V)
        assert math.isnan(ev["e_t"][0])
    assert_clean(sim)


# ---------------------------------------------------------------------------------------------
# 3. Concave corner
# ---------------------------------------------------------------------------------------------
CORNER = [{"type": "polyline", "name": "corner",
           "points": [[-1.2e-3, 0.0], [0.0, 0.0], [0.0, 1.2e-3]]}]
"""A floor (y = 0, x < 0) and a wall (x = 0, y > 0): the free region x < 0, y > 0 has a
90 deg concave corner at the origin."""


def corner_case(angle: float, fraction: float) -> CaseConfig:
    """Aimed so the particle touches both walls at once, at ``angle`` below horizontal."""
    b = math.radians(angle)
    vhat = np.array([math.cos(b), -math.sin(b)])
    start = np.array([-R, R]) - 0.3e-3 * vhat
    return make_case(CORNER, start, V * vhat, x=(-1e-3, 0.5e-3), y=(-0.5e-3, 1e-3),
                     run={"diameter_fraction_per_step": fraction})


def step_through(sim: Simulation, max_steps: int = 100_000):
    """Step until finished, yielding after each step."""
    while not sim.finished:
        assert sim.state.step < max_steps
        sim.step()
        yield sim


@pytest.mark.parametrize("fraction", [0.5, 20.0])
@pytest.mark.parametrize("angle", [30.0, 45.0, 60.0])
def test_concave_corner_particle_stays_out_and_leaves(angle, fraction):
    """Driven into a 90 deg corner: centre never crosses a wall, leaves, energy balanced."""
    sim = Simulation(corner_case(angle, fraction))
    p = sim.p
    for _ in step_through(sim):
        if p.status[0] != PENDING:
            assert p.x[0, 0] < 0.0 and p.x[0, 1] > 0.0, p.x[0]
    assert p.status[0] == EXITED
    assert len(sim.events) >= 1
    ev = sim.events.columns()
    lost = 0.5 * MASS * (V**2 - p.v[0] @ p.v[0])
    assert lost > 0.0
    works = ev["work_normal"].sum() + ev["work_tangential"].sum()
    assert works == pytest.approx(lost, rel=1e-9, abs=0)
    assert p.v[0, 0] < 0.0 and p.v[0, 1] > 0.0  # thrown back out of the corner
    assert_clean(sim)


def test_concave_corner_overlap_within_face_limit():
    """In a concave corner the overlap with each wall stays within max_overlap_fraction * d."""
    sim = Simulation(corner_case(30.0, 0.5))
    p = sim.p
    deepest = np.zeros(2)
    for _ in step_through(sim):
        if p.status[0] == ACTIVE:
            deepest = np.maximum(deepest, [R - p.x[0, 1], R + p.x[0, 0]])
    assert np.all(deepest <= 0.1 * D * (1 + 1e-9)), deepest / D


def test_concave_corner_symmetric_hit_rebounds_symmetrically():
    """A 45 deg hit into a 90 deg corner rebounds mirror-symmetrically, whatever dt."""
    results = []
    for fraction in (0.05, 0.5, 20.0):
        sim = run_to_end(corner_case(45.0, fraction), max_steps=100_000)
        results.append(sim.p.v[0].copy())
    for v in results:
        assert -v[0] == pytest.approx(v[1], rel=1e-6, abs=0), results
        np.testing.assert_allclose(v, results[0], rtol=1e-6)


# ---------------------------------------------------------------------------------------------
# 4. No tunnelling through a thin plate
# ---------------------------------------------------------------------------------------------
LONG_PLATE = [{"type": "polyline", "name": "plate", "points": [[-1.0, 0.0], [1.0, 0.0]]}]
"""An open plate of two points along y = 0, 2 m long: every position of a run lies over it."""


@pytest.mark.parametrize("speed,angle", [(1e4, 1.0), (150.0, 90.0), (200.0, 45.0)])
def test_thin_plate_is_never_tunnelled(speed, angle):
    """With a step 1000 diameters long, no parcel is ever beyond a thin plate after a step."""
    b = math.radians(angle)
    vhat = np.array([0.0, -1.0]) if angle == 90 else np.array([math.cos(b), -math.sin(b)])
    start = (-1.4e-3, 0.15e-3) if angle < 10 else tuple(-0.5e-3 * vhat)
    step_travel = 1000.0 * D
    cfg = make_case(LONG_PLATE, start, speed * vhat, parcels=30, width=0.1e-3,
                    parcel_rate=3.0 * speed / step_travel,  # three parcels per step
                    run={"diameter_fraction_per_step": 100.0})
    sim = Simulation(cfg)
    # The grid is padded by the step travel (8 x fraction nodes a side): built at 100, the
    # step is then raised to 1000 diameters; the plate has no periodic ghosts, so the padding
    # only sizes the broad phase, whose bound stays valid outside the grid.
    sim.cfg = cfg.model_copy(update={"run": cfg.run.model_copy(
        update={"diameter_fraction_per_step": 1000.0})})
    p = sim.p
    for _ in step_through(sim, 1000):
        assert sim.dt * speed == pytest.approx(step_travel, rel=1e-9, abs=0)
        here = p.status != PENDING
        assert np.all(p.x[here, 1] > 0.0), p.x[here, 1].min()
        free = here & ~p.in_contact
        assert np.all(p.x[free, 1] >= R * (1 - 1e-9))
    ev = sim.events.columns()
    assert np.all(p.impacts == 1)
    np.testing.assert_allclose(ev["e_n"], E_N, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ev["vy_out"], -E_N * ev["vy_in"], rtol=1e-9)
    assert_clean(sim)


def test_fast_normal_impact_does_not_crash_the_run():
    """A 1e4 m/s normal impact is refused up front or completes, never raises mid-run."""
    try:
        cfg = make_case(LONG_PLATE, (0.0, 0.5e-3), (0.0, -1e4))
        sim = Simulation(cfg)
    except (InputError, ValueError):
        return  # refused when the case is read: acceptable
    sim.run(max_steps=1000)
    assert len(sim.events) == 1


# ---------------------------------------------------------------------------------------------
# 5. The ledger
# ---------------------------------------------------------------------------------------------
GATE = [{"type": "polyline", "name": "gate", "points": [[0.0, -0.25e-3], [0.0, 0.25e-3]]}]
"""A vertical plate across the middle half of the channel."""


def gate_case(seed: int = 1) -> CaseConfig:
    """30 parcels across a 1 mm inlet towards the gate; symmetry top and bottom."""
    return make_case(GATE, (-1.5e-3, 0.0), (V, 0.0), parcels=30, width=1.0e-3,
                     x=(-1.5e-3, 1.5e-3), y=(-0.5e-3, 0.5e-3),
                     sides=("inlet", "outlet", "symmetry", "symmetry"), parcel_rate=2e6,
                     run={"output_interval": 2e-6, "seed": seed})


def test_ledger_at_every_output_and_exits_by_side():
    """At each output the counts match the plan and positions; exits are counted by side."""
    sim = Simulation(gate_case())
    seen = []

    def check(s: Simulation) -> None:
        led = s.state.ledgers[-1]
        p = s.p
        assert led.time == s.state.time
        assert led.injected == np.searchsorted(s.plan.time, led.time, side="left")
        assert led.balanced and led.error == led.deposited == 0
        assert led.exited == sum(s.state.exits.values())
        act = p.status == ACTIVE
        assert led.active == act.sum()
        assert np.all((p.x[act, 0] >= -1.5e-3) & (p.x[act, 0] <= 1.5e-3))
        gone = p.status == EXITED
        assert np.all((p.x[gone, 0] < -1.5e-3) | (p.x[gone, 0] > 1.5e-3))
        seen.append(led.injected)

    sim.run(on_output=check)
    assert sim.finished and len(seen) >= 10
    assert seen[0] < seen[-1] == 30  # outputs while parcels were still coming
    p = sim.p
    y0 = sim.plan.position[:, 1]
    back = np.abs(y0) < 0.25e-3  # onto the gate's face: back through the inlet
    past = np.abs(y0) > 0.25e-3 + R  # clear of the gate: through the outlet
    assert back.sum() >= 5 and past.sum() >= 5
    assert np.all(p.exit_side[back] == 0) and np.all(p.exit_side[past] == 1)
    assert np.all(p.impacts[back] == 1) and np.all(p.impacts[past] == 0)
    np.testing.assert_allclose(p.v[back], [[-E_N * V, 0.0]] * back.sum(), rtol=0, atol=1e-9 * V)
    assert sim.state.exits["left"] == np.count_nonzero(p.exit_side == 0)
    assert sim.state.exits["right"] == np.count_nonzero(p.exit_side == 1)
    assert sim.state.exits["left"] + sim.state.exits["right"] == 30
    assert sim.state.ledgers[-1].exited == 30
    assert_clean(sim)


def test_corner_exit_counted_once():
    """A parcel leaving through the domain's corner is counted under one side only."""
    c = V * math.sqrt(0.5)
    sim = run_to_end(make_case(FAR_WALL, (0.0, 0.0), (c, c)))
    assert sim.ledger().exited == 1
    assert sum(sim.state.exits.values()) == 1, sim.state.exits


# ---------------------------------------------------------------------------------------------
# 6. Periodic and symmetry sides
# ---------------------------------------------------------------------------------------------
CHANNEL = (-0.5e-3, 0.5e-3)
LY = CHANNEL[1] - CHANNEL[0]


@pytest.mark.parametrize("kind", ["periodic", "symmetry"])
def test_periodic_wraps_and_symmetry_reflects(kind):
    """Periodic: position wraps, velocity kept; symmetry: mirrored path, vertical speed flips."""
    start, vel = np.array([-1.5e-3, 0.3e-3]), np.array([30.0, 40.0])
    cfg = make_case(FAR_WALL, start, vel, y=CHANNEL, sides=("inlet", "outlet", kind, kind))
    sim = Simulation(cfg)
    p = sim.p
    flips = 0
    for _ in step_through(sim):
        if p.status[0] != ACTIVE:
            continue
        straight = start + vel * sim.state.time
        u = straight[1] - CHANNEL[0]
        assert p.x[0, 0] == pytest.approx(straight[0], abs=1e-12)
        assert CHANNEL[0] <= p.x[0, 1] <= CHANNEL[1]
        if kind == "periodic":
            gap = (p.x[0, 1] - CHANNEL[0] - u) % LY
            assert min(gap, LY - gap) < 1e-12
            np.testing.assert_array_equal(p.v[0], vel)
        else:
            fold = u % (2 * LY)
            mirrored = fold > LY
            expect = CHANNEL[0] + (2 * LY - fold if mirrored else fold)
            assert p.x[0, 1] == pytest.approx(expect, abs=1e-12)
            np.testing.assert_array_equal(p.v[0], [vel[0], -vel[1] if mirrored else vel[1]])
            flips += mirrored
    assert p.exit_side[0] == 1  # through the outlet after crossing the channel several times
    assert vel[1] * sim.state.time > 3 * LY
    assert len(sim.events) == 0
    if kind == "symmetry":
        assert flips > 0
    assert_clean(sim)


BLADE = [{"type": "polyline", "name": "blade",
          "points": [[0.0, 0.2e-3], [0.0, 0.5e-3], [0.0, 0.8e-3]]}]
"""A vertical plate across the top periodic line: segment 1 (y 0.5..0.8 mm) lies outside the
domain and is met through its ghost at y -0.5..-0.2 mm."""


@pytest.mark.parametrize("y0,element", [(0.35e-3, 0), (-0.35e-3, 1), (-0.45e-3, 1)])
def test_blade_across_periodic_line_hit_through_ghost(y0, element):
    """A hit on a ghost copy is a normal bounce attributed to the primary element."""
    cfg = make_case(BLADE, (-1.0e-3, y0), (V, 0.0), y=CHANNEL,
                    sides=("inlet", "outlet", "periodic", "periodic"))
    sim = run_to_end(cfg)
    assert sim.walls.collision.n_segments > sim.walls.primary.n_segments  # ghosts exist
    ev = sim.events.columns()
    assert len(sim.events) == 1
    assert ev["element"][0] == element and ev["wall"][0] == 0
    assert ev["y_onset"][0] == pytest.approx(y0, abs=1e-15)
    assert ev["x_onset"][0] == pytest.approx(-R, rel=1e-9, abs=0)
    np.testing.assert_allclose([ev["nx"][0], ev["ny"][0]], [-1.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out_velocity(ev), [-E_N * V, 0.0], rtol=0, atol=1e-9 * V)
    assert sim.p.exit_side[0] == 0
    assert_clean(sim)


# ---------------------------------------------------------------------------------------------
# 7. Determinism and the injection plan
# ---------------------------------------------------------------------------------------------
def test_same_seed_same_run_different_seed_different_parcels():
    """Same seed: identical events and positions; another seed: other injection positions."""
    a, b, c = (run_to_end(gate_case(seed)) for seed in (1, 1, 2))
    ea, eb, ec = (s.events.columns() for s in (a, b, c))
    assert len(a.events) > 5
    for name in ea:
        np.testing.assert_array_equal(ea[name], eb[name], err_msg=name)
    np.testing.assert_array_equal(a.p.x, b.p.x)
    np.testing.assert_array_equal(a.p.v, b.p.v)
    assert not np.allclose(a.plan.position[:, 1], c.plan.position[:, 1])
    assert len(ea["particle"]) != len(ec["particle"]) or not np.array_equal(
        ea["y_onset"], ec["y_onset"])


N_SAMPLE = 200_000
DISTRIBUTIONS = {
    # E[d^6] / E[d^3]^2 of each: exp(9 sigma^2), Gamma(1 + 3/k) Gamma(1 - 3/k)
    "lognormal": (LogNormalDiameter(distribution="lognormal", median=30e-6, sigma=0.3),
                  math.exp(9 * 0.3**2)),
    # number distribution of a Rosin-Rammler MASS distribution: u = (d/mean)^n ~ Gamma(1 - 3/n)
    "rosin-rammler": (RosinRammlerDiameter(distribution="rosin-rammler", mean=30e-6, spread=3.5),
                      math.gamma(1 + 3 / 3.5) * math.gamma(1 - 3 / 3.5)),
}


def plan_of(dist, parcels=N_SAMPLE, parcel_rate=1e7, mdot=5e-6):
    inj = InjectionConfig(mass_flow_rate=mdot, position=(0.0, 0.0), width=1e-3,
                          velocity=(V, 0.0), parcels=parcels, parcel_rate=parcel_rate)
    return plan_injection(inj, ParticlesConfig(density=RHO, diameter=dist), seed=7)


@pytest.mark.parametrize("name", sorted(DISTRIBUTIONS))
def test_size_distribution_mean_cube(name):
    """Sample mean of d^3 within 5 standard errors of mean_cube (error from E[d^6])."""
    dist, ratio = DISTRIBUTIONS[name]
    d = plan_of(dist).diameter
    rel_se = math.sqrt((ratio - 1.0) / N_SAMPLE)  # relative standard error of mean(d^3)
    assert np.mean(d**3) == pytest.approx(mean_cube(dist), rel=5 * rel_se, abs=0)
    assert np.std(d**3) / np.mean(d**3) == pytest.approx(math.sqrt(ratio - 1), rel=0.1, abs=0)


@pytest.mark.parametrize("name", sorted(DISTRIBUTIONS))
@pytest.mark.parametrize("parcel_rate", [1e7, None])
def test_plan_weight_carries_the_mass_flow(name, parcel_rate):
    """weight * parcel_rate * mean particle mass equals the mass flow rate."""
    dist, _ = DISTRIBUTIONS[name]
    mdot = 5e-6
    plan = plan_of(dist, parcels=1000, parcel_rate=parcel_rate, mdot=mdot)
    mean_mass = RHO * math.pi / 6 * mean_cube(dist)
    rate = parcel_rate if parcel_rate is not None else plan.real_rate
    assert plan.weight * rate * mean_mass == pytest.approx(mdot, rel=1e-12, abs=0)
    assert np.diff(plan.time) == pytest.approx(1.0 / rate, rel=1e-9, abs=0)
    if parcel_rate is None:
        assert plan.weight == pytest.approx(1.0, rel=1e-12, abs=0)


def test_rosin_rammler_is_a_mass_fraction():
    """The sampled mass fraction above d follows exp(-(d/mean)^n), as documented."""
    dist, _ = DISTRIBUTIONS["rosin-rammler"]
    d = plan_of(dist).diameter
    m = d**3
    for q in (0.7, 1.0, 1.3):
        above = m[d > q * dist.mean].sum() / m.sum()
        assert above == pytest.approx(math.exp(-(q**dist.spread)), abs=0.01), q


# ---------------------------------------------------------------------------------------------
# 8. The cascade end to end
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cascade_run(tmp_path_factory):
    cfg, _ = load_run_config("cascade", ["injection.parcels=60"])
    out = tmp_path_factory.mktemp("cascade")
    result = run_case(cfg, out, figures=False)
    return cfg, out, result


def test_cascade_outputs_consistent(cascade_run):
    """Cascade: run.h5 erosion per element from events, depth, ledger, suction-side wear."""
    cfg, out, result = cascade_run
    assert result.status == "complete"
    with h5py.File(out / "run.h5", "r") as f:
        assert f.attrs["status"] == "complete"
        ev = {k: v[()] for k, v in f["events"].items()}
        el = {k: v[()] for k, v in f["elements"].items()}
        walls = {k: v[()] for k, v in f["walls"].items()}
        led = {k: v[()] for k, v in f["ledger"].items()}
        status = f["particles/status"][()]
        n_errors = f["errors/particle"].shape[0]
    n_el = walls["length"].size
    assert ev["particle"].size > 20
    ero = np.nan_to_num(ev["erosion"])
    assert np.all(ero >= 0.0) and ero.sum() > 0.0
    from particle_erosion.erosion.spread import run_file_shares
    from particle_erosion.io.hdf5 import read_run

    per_element = run_file_shares(read_run(out / "run.h5")).per_element(ero)  # footprints
    np.testing.assert_allclose(el["erosion_kg"], per_element, rtol=1e-12, atol=0)
    assert el["erosion_kg"].sum() == pytest.approx(ero.sum(), rel=1e-12, abs=0)
    np.testing.assert_array_equal(el["impacts"], np.bincount(ev["element"], minlength=n_el))
    depth = el["erosion_kg"] / (cfg.erosion.target_density * walls["length"] * cfg.erosion.span)
    np.testing.assert_allclose(el["depth_m"], depth, rtol=1e-12, atol=0)
    names = [n.decode() for n in walls["names"]]
    side = np.array([s.decode() for s in walls["side"]])
    rotor = np.array([names[w].startswith("rotor") for w in walls["wall_index"]])
    hit = ev["element"]
    suction = np.count_nonzero(rotor[hit] & (side[hit] == "suction"))
    pressure = np.count_nonzero(rotor[hit] & (side[hit] == "pressure"))
    assert suction > pressure, (suction, pressure)
    assert np.all(led["injected"] == led["active"] + led["exited"] + led["deposited"]
                  + led["error"])
    assert led["injected"][-1] == 60 and led["error"][-1] == 0
    assert n_errors == 0 and not np.any(status == ERROR)


def test_cascade_walls_vtp(cascade_run):
    """walls.vtp: one line cell per element with its erosion in mg as cell data."""
    _, out, _ = cascade_run
    with h5py.File(out / "run.h5", "r") as f:
        erosion_kg = f["elements/erosion_kg"][()]
    root = ET.parse(out / "walls.vtp").getroot()
    assert root.tag == "VTKFile" and root.attrib["type"] == "PolyData"
    piece = root.find("PolyData/Piece")
    assert int(piece.attrib["NumberOfLines"]) == erosion_kg.size
    arrays = {a.attrib["Name"]: a for a in piece.find("CellData")}
    values = np.array(arrays["erosion_mg"].text.split(), dtype=float)
    assert values.size == erosion_kg.size
    np.testing.assert_allclose(values, erosion_kg * 1e6, rtol=1e-12, atol=0)
    assert np.array(piece.find("Lines/DataArray[@Name='offsets']").text.split(),
                    dtype=int).size == erosion_kg.size


def test_rosin_rammler_spread_at_most_3_needs_a_minimum():
    """A Rosin-Rammler spread <= 3 without a minimum diameter is refused, naming the key."""
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="needs min > 0"):
        RosinRammlerDiameter(distribution="rosin-rammler", mean=30e-6, spread=2.5)
    dist = RosinRammlerDiameter(distribution="rosin-rammler", mean=30e-6, spread=2.5, min=5e-6)
    d = plan_of(dist).diameter
    assert d.min() >= 5e-6
    m = d**3
    # mass fraction above the mean, renormalised for the mass cut off below min
    cut = math.exp(-((5e-6 / 30e-6) ** 2.5))
    assert m[d > 30e-6].sum() / m.sum() == pytest.approx(math.exp(-1.0) / cut, abs=0.01)


def test_fast_normal_impact_keeps_its_normal_erosion():
    """Beyond Grant & Tabakoff's R_T range a normal impact loses nothing: its erosion is the
    normal term (work model's closure), finite, and nothing is counted as left out."""
    from particle_erosion.erosion.grant_tabakoff import K3
    from particle_erosion.units import FEET_PER_METRE

    cfg = make_case(LONG_PLATE, (0.0, 0.5e-3), (0.0, -1e4))
    sim = Simulation(cfg)
    sim.run(max_steps=1000)
    ev = sim.events.columns()
    assert len(sim.events) == 1 and np.isfinite(ev["erosion"][0])
    expected = ev["weight"][0] * ev["mass"][0] * K3 * (-ev["vy_in"][0] * FEET_PER_METRE) ** 4
    assert ev["erosion"][0] == pytest.approx(expected, rel=1e-12, abs=0.0)
    assert sim.state.out_of_range == 0


def test_parcels_injected_onto_a_wall_are_flagged():
    """Parcels whose injection point overlaps a wall are errors with their ids; the others
    fly (the whole-step calls hand such a step to the per-step path)."""
    plate = [{"type": "polyline", "name": "plate", "points": [[-1.4e-3, 0.0], [1.4e-3, 0.0]]}]
    cfg = make_case(plate, (-1.0e-3, 0.0), (V, 0.0), parcels=12, width=0.6e-3,
                    parcel_rate=1e6)
    sim = Simulation(cfg)
    y = sim.plan.position[:, 1]
    expected = set(np.flatnonzero(np.abs(y) < R).tolist())
    assert 0 < len(expected) < 12
    sim.run(max_steps=20_000)
    flagged = {i for i, why in sim.state.errors if why == "injected overlapping a wall"}
    assert flagged == expected
    assert sim.ledger().balanced and sim.ledger().error == len(expected)
    assert sim.ledger().exited == 12 - len(expected)


PRESSED = str(Path(__file__).parent / "cases" / "pressed_block.toml")


def test_gas_pressing_small_particles_on_a_wall_does_not_push_them_through():
    """5 um parcels carried onto a block by a 2 m/s gas bounce, then rest on its face: the
    spring set from a slow re-contact holds the drag (contact.model.HOLD_FACTOR)."""
    cfg, path = load_run_config(PRESSED)
    sim = Simulation(cfg, path.parent)
    sim.run()
    led = sim.ledger()
    assert led.error == 0 and not sim.state.errors
    assert led.active == 30 and sim.stalled().sum() == 30      # resting on the face
    assert np.all(sim.p.x[:, 0] < 0.1e-3)                      # upstream of the block
    assert len(sim.events) >= 30
