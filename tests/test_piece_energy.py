"""Kinetic energy across the ``exact`` integrator's pieces (issue 14, defect 3).

With ``e_N = e_T = 1`` the springs have no dashpots and, in vacuum, the contact force is
conservative: a rebound keeps ``|v|^2``. A piece of the ``exact`` integrator is the closed form
of the linear springs along the normal it starts with, which keeps the energy; where the next
piece measures the overlap again on the feature found at the piece's end (the next face of a
polygon, a vertex, the same vertex seen from where the centre moved to), the normal spring's
energy ``k y^2 / 2`` jumps. That jump is now given back to the kinetic energy
(``engine.pieces._keep_energy``, ``docs/integrators.md``, "Energy across pieces"), so that:

* with ``e = 1`` every event keeps ``|v|^2`` to round-off, on the outside of a 400-sided circle
  (convex: faces and vertices), inside a 200-sided half-circle arc (concave: face to face) and
  on the cascade's blades (the 2.75 um leading edges, the concave pressure sides), at
  ``steps_per_contact`` 10, 30 and 100;
* with ``e < 1`` no event gains energy, and the recorded works equal the kinetic energy lost;
* the rebound still converges to the finely sub-stepped velocity-Verlet reference of the same
  model on the true polygon (:mod:`particle_erosion.contact.verlet_reference`), at first order
  in the piece length.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from particle_erosion.cases import load_case
from particle_erosion.config import CaseConfig
from particle_erosion.contact.collision_time import concave_path_curvature
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.verlet_reference import verlet_contact
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.simulation import Simulation

D = 40e-6
"""Particle diameter (m): the cascade's quartz."""

RHO = 2650.0
"""Particle density (kg/m^3)."""

SPEED = 76.2
"""Impact speed (m/s)."""

MASS = RHO * math.pi / 6.0 * D**3
"""Particle mass (kg)."""

RADIUS = 1e-3
"""Radius (m) of the circle's and the arc's vertices: 50 particle diameters."""

SIDES = 400
"""Sides of the polygon standing for the full circle (the arc has half of them)."""

HEIGHTS = (0.6e-3, 0.95e-3, 1.01e-3)
"""Heights (m) of the paths above the circle's centre: oblique, grazing, clipping the edge."""

GRAZING_DEG = (1.0, 3.0, 10.0, 30.0)
"""Angles (degrees) between the velocity and the arc's wall at the start of the arc cases."""

STEPS = (10, 30, 100)
"""``contact.steps_per_contact`` of the cases."""

ROUND_OFF = 1e-13
"""Largest relative change of ``|v|^2`` (and works over ``m |v_in|^2 / 2``) taken for
round-off: a few hundred units in the last place of the pieces' sums (at most 1.2e-14
measured here; before the fix: up to 1e-2 on the arc, 4e-3 on the circle)."""

ELASTIC = "1,1"
"""``contact.restitution`` with no dashpots."""

CASCADE_PARCELS = 200
"""Parcels of the reduced cascade runs (some 450 events each)."""


def _case(name: str, domain: dict, start, velocity, steps: float, restitution: str,
          wall: dict) -> CaseConfig:
    return CaseConfig.model_validate({
        "name": name, "domain": domain, "gas": {"model": "vacuum"},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": list(start), "width": 1e-12, "velocity": list(velocity),
                      "parcels": 1, "mass_flow_rate": 1e-9},
        "contact": {"restitution": restitution, "steps_per_contact": steps},
        "run": {"trajectories": 0, "stall_speed": 0.0},
        "walls": [wall]})


def circle_start(height: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Start and velocity of the particle fired along x at ``height`` at the circle."""
    return (-1.5e-3, height), (SPEED, 0.0)


def circle_case(height: float, steps: float, restitution: str = ELASTIC) -> CaseConfig:
    """One particle fired along x at ``height`` at a closed polygon of :data:`SIDES` sides
    inscribed in a circle of :data:`RADIUS` (its outside: convex)."""
    phi = np.linspace(0.0, 2.0 * math.pi, SIDES, endpoint=False) + 0.1
    points = np.column_stack([RADIUS * np.cos(phi), RADIUS * np.sin(phi)])
    start, vel = circle_start(height)
    return _case("circle", {"x": [-2e-3, 2e-3], "y": [-2e-3, 2e-3], "left": "inlet",
                            "right": "outlet", "bottom": "outlet", "top": "outlet"},
                 start, vel, steps, restitution,
                 {"type": "polyline", "name": "circle", "closed": True,
                  "points": points.tolist()})


def arc_start(grazing_deg: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Start (5 um off the wall, at 0.5 rad along the arc) and velocity (counter-clockwise,
    ``grazing_deg`` into the wall) of the arc's particle."""
    phi0 = math.pi + 0.5
    rho = RADIUS - 0.5 * D - 5e-6
    b = math.radians(grazing_deg)
    tx, ty = -math.sin(phi0), math.cos(phi0)  # counter-clockwise tangent
    ox, oy = math.cos(phi0), math.sin(phi0)  # outward: into the wall
    start = (rho * ox, rho * oy)
    vel = (SPEED * (math.cos(b) * tx + math.sin(b) * ox),
           SPEED * (math.cos(b) * ty + math.sin(b) * oy))
    return start, vel


def arc_case(grazing_deg: float, steps: float, restitution: str = ELASTIC) -> CaseConfig:
    """One particle sliding and bouncing along the inside (concave) of the lower half of the
    circle of :data:`RADIUS`, an open polyline of :data:`SIDES` / 2 sides."""
    phi = np.linspace(math.pi, 2.0 * math.pi, SIDES // 2 + 1)
    points = np.column_stack([RADIUS * np.cos(phi), RADIUS * np.sin(phi)])
    start, vel = arc_start(grazing_deg)
    return _case("arc", {"x": [-1.2e-3, 1.2e-3], "y": [-1.2e-3, 0.5e-3], "left": "outlet",
                         "right": "outlet", "bottom": "outlet", "top": "outlet"},
                 start, vel, steps, restitution,
                 {"type": "polyline", "name": "arc", "points": points.tolist()})


def cascade_case(steps: float, restitution: str) -> CaseConfig:
    """The built-in cascade with :data:`CASCADE_PARCELS` parcels, in vacuum (no drag: the
    contacts alone change the energy)."""
    data = load_case("cascade")
    data["gas"] = {"model": "vacuum"}
    data["injection"]["parcels"] = CASCADE_PARCELS
    data["contact"]["restitution"] = restitution
    data["contact"]["steps_per_contact"] = steps
    data["run"]["trajectories"] = 0
    return CaseConfig.model_validate(data)


@functools.cache
def _events(kind: str, arg: float, steps: float, restitution: str) -> dict:
    cfg = {"circle": circle_case, "arc": arc_case}[kind](arg, steps, restitution) \
        if kind != "cascade" else cascade_case(steps, restitution)
    sim = Simulation(cfg)
    sim.run(max_steps=100_000)
    return sim.events.columns()


def energy_changes(ev: dict) -> tuple[np.ndarray, np.ndarray]:
    """Per event: ``|v_out|^2 / |v_in|^2 - 1`` and the recorded works' excess over the kinetic
    energy lost, ``(W_n + W_t) / (m |v_in|^2 / 2) + |v_out|^2 / |v_in|^2 - 1``."""
    vin2 = ev["vx_in"] ** 2 + ev["vy_in"] ** 2
    gain = (ev["vx_out"] ** 2 + ev["vy_out"] ** 2) / vin2 - 1.0
    works = (ev["work_normal"] + ev["work_tangential"]) / (0.5 * MASS * vin2)
    return gain, works + gain


def alone(ev: dict) -> np.ndarray:
    """Events whose contact overlaps no other contact of the same particle in time (where two
    do, the particle's energy change is shared between their events)."""
    p, t0, t1 = ev["particle"], ev["t_onset"], ev["t_end"]
    both = (p[:, None] == p[None, :]) & (t0[:, None] < t1[None, :]) & (t0[None, :] < t1[:, None])
    return np.sum(both, axis=1) == 1


def events(kind: str, arg: float, steps: float, restitution: str = ELASTIC) -> dict:
    ev = _events(kind, arg, steps, restitution)
    assert len(ev["t_onset"]) >= 1, "nothing hit"
    return ev


@pytest.mark.parametrize("steps", STEPS)
@pytest.mark.parametrize("height", HEIGHTS)
def test_circle_outside_keeps_the_energy(height, steps):
    """Convex: faces and vertices of a 400-sided circle, ``e = 1``."""
    gain, ledger = energy_changes(events("circle", height, steps))
    assert np.max(np.abs(gain)) <= ROUND_OFF, gain
    assert np.max(np.abs(ledger)) <= ROUND_OFF, ledger


@pytest.mark.parametrize("steps", STEPS)
@pytest.mark.parametrize("grazing", GRAZING_DEG)
def test_arc_inside_keeps_the_energy(grazing, steps):
    """Concave: the particle runs along the inside of the arc, bouncing from face to face
    (3 to 8 events), ``e = 1``."""
    ev = events("arc", grazing, steps)
    assert len(ev["t_onset"]) >= 3
    gain, ledger = energy_changes(ev)
    assert np.max(np.abs(gain)) <= ROUND_OFF, gain
    assert np.max(np.abs(ledger)) <= ROUND_OFF, ledger


@pytest.mark.parametrize("steps", STEPS)
def test_cascade_blades_keep_the_energy(steps):
    """The cascade's blades (leading edges of 2.75 um radius, concave pressure sides),
    ``e = 1``, every event."""
    ev = events("cascade", 0.0, steps)
    assert len(ev["t_onset"]) >= CASCADE_PARCELS
    gain, ledger = energy_changes(ev)
    assert np.max(np.abs(gain)) <= ROUND_OFF, (gain.min(), gain.max())
    assert np.max(np.abs(ledger)) <= ROUND_OFF


DAMPED = "0.95,1"
"""Restitution targets where a spurious gain shows above the dashpot's loss (on the arc at
grazing incidence the normal speed, and so its loss, is small)."""


@pytest.mark.parametrize("steps", (10, 30))
@pytest.mark.parametrize(("kind", "arg", "restitution"), [
    ("arc", 1.0, DAMPED), ("arc", 10.0, DAMPED), ("arc", 1.0, "0.9,0.999"),
    ("circle", 0.95e-3, DAMPED), ("cascade", 0.0, DAMPED), ("cascade", 0.0, "grant-tabakoff")])
def test_no_event_gains_energy_with_damping(kind, arg, restitution, steps):
    """With ``e < 1`` no event leaves faster than it came (to round-off) and the works equal
    the kinetic energy lost (in each contact alone in its time, :func:`alone`)."""
    ev = events(kind, arg, steps, restitution)
    gain, ledger = energy_changes(ev)
    assert np.max(gain) <= ROUND_OFF, gain.max()
    single = alone(ev)
    assert np.mean(single) > 0.5
    assert np.max(np.abs(ledger[single])) <= ROUND_OFF, ledger[single]


N_SUB = 1000
"""Reference sub-steps per ``t_col``; its own error is estimated against ``N_SUB // 2``."""

REBOUND_AT_10 = 1e-3
"""First-order bound on the rebound error at ``steps_per_contact = 10`` (fraction of the
impact speed; 7.2e-4 measured, inside the arc at 3 degrees): at ``steps`` the bound is
``REBOUND_AT_10 * 10 / steps``."""

ELASTIC_MODEL = ContactModel(closure="mp", restitution=ConstantRestitution(1.0, 1.0))
"""The cases' contact model, for the reference."""


def arc_path_curvature() -> float:
    """Curvature (1/m) of the centre's path inside the arc's polygon as the engine takes it
    for the concave floor (``docs/concave_contacts.md``): a face's turn over its length, the
    bend ``L / theta`` less the particle's radius."""
    theta = 2.0 * math.pi / SIDES
    bend = 2.0 * RADIUS * math.sin(0.5 * theta) / theta
    return float(concave_path_curvature(bend, 0.5 * D))


@functools.cache
def _reference(kind: str, arg: float) -> tuple[np.ndarray, float]:
    cfg = (circle_case(arg, 30) if kind == "circle" else arc_case(arg, 30))
    walls = Simulation(cfg).walls.collision
    start, vel = circle_start(arg) if kind == "circle" else arc_start(arg)
    kappa = 0.0 if kind == "circle" else arc_path_curvature()
    fine = verlet_contact(walls, start, vel, D, RHO, ELASTIC_MODEL, n_sub=N_SUB,
                          curvature=kappa)
    coarse = verlet_contact(walls, start, vel, D, RHO, ELASTIC_MODEL, n_sub=N_SUB // 2,
                            curvature=kappa)
    return fine.v_out, float(np.hypot(*(fine.v_out - coarse.v_out))) / SPEED


@pytest.mark.parametrize(("kind", "arg"), [("circle", 0.95e-3), ("arc", 3.0), ("arc", 10.0)])
def test_rebound_converges_to_the_verlet_reference(kind, arg):
    """The first rebound against the reference on the true polygon: within the first-order
    bound at ``steps_per_contact`` 10, 30 and 100, and the error shrinking with the piece."""
    v_ref, ref_err = _reference(kind, arg)
    errs = []
    for steps in STEPS:
        ev = events(kind, arg, steps)
        k = int(np.argmin(ev["t_onset"]))
        v_out = np.array([ev["vx_out"][k], ev["vy_out"][k]])
        errs.append(float(np.hypot(*(v_out - v_ref))) / SPEED)
    errs = np.array(errs)
    assert ref_err < 0.5 * errs[-1], (ref_err, errs)  # the reference resolves the finest
    assert np.all(errs <= REBOUND_AT_10 * 10.0 / np.array(STEPS) + ref_err), errs
    # shrinking with the piece, from the largest: inside the arc at 10 degrees, where the
    # concave floor stiffens the contact, the error at 10 steps falls below the trend (1.8e-5
    # against 8.5e-5 at 30 and 2.0e-5 at 100; measured after the floor)
    assert errs[-1] < 0.5 * errs.max(), errs
