"""Eq. (14) as the pure wall law (issue 15: "selectable for pairs and walls").

``contact.tangential = "coulomb"`` (engine) and ``impact --tangential coulomb`` (the NumPy
contact path): friction ``-mu_f |F_n| sgn(w')`` from the onset until the slip stops, then no
tangential force. The recovered ``e_T`` against Eq. (14)'s closed form (sliding throughout:
``1 - mu_f J / v0t`` with ``J`` the impulse of ``|F_n|`` per unit mass, ``(1 + e_N) v0n`` plus
twice the dashpot's tensile tail; sticking: 0) to round-off, and against an independent
``scipy.integrate.solve_ivp`` integration of the particle under the same forces.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from particle_erosion.config import CaseConfig, ContactConfig
from particle_erosion.contact.coulomb import stick_time
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.pair import coulomb_restitution
from particle_erosion.errors import InputError
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, gas_by_name, simulate_impact
from particle_erosion.particles import Particle
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.simulation import Simulation
from particle_erosion.verification import verify
from particle_erosion.wall_coulomb import (
    PLATE_DENSITY,
    PLATE_DIAMETER,
    PLATE_SPEED,
    engine_in_air_error,
    engine_in_moving_gas_error,
    engine_on_a_vertex_error,
    engine_plate_event,
    plate_case,
    plate_constants,
    plate_mass,
    reference_e_t,
)
from particle_erosion.wall_coulomb import closed_form_e_t as closed_form

D, RHO, SPEED = PLATE_DIAMETER, PLATE_DENSITY, PLATE_SPEED
ROUND_OFF = 1e-12
"""Agreement of the closed-form paths with Eq. (14)'s closed form (1)."""
REFERENCE_TOL = 1e-11
"""Agreement with the solve_ivp reference at rtol 1e-13 (1)."""


def reference(closure: str, e_n: float, beta: float, mu: float) -> float:
    c = plate_constants(closure, e_n, beta)
    return reference_e_t(c["mass"], c["k_n"], c["eta_n"], c["v0n"], c["v0t"], mu)


def test_the_closed_form_is_the_sliding_formula_and_its_stick():
    # e_N = 1, no dashpot: J = 2 v0n, e_T = 1 - 2 mu tan(beta) (the brief's 0.8845 at 30 deg)
    assert closed_form("mp", 1.0, 30.0, 0.1) == pytest.approx(
        1.0 - 0.2 * math.tan(math.radians(30.0)), rel=ROUND_OFF)
    assert closed_form("mp", 1.0, 30.0, 0.1) == pytest.approx(0.8845299, abs=1e-7)
    # the NumPy twin agrees with the compiled home
    c = plate_constants("cd", 0.6, 40.0)
    assert closed_form("cd", 0.6, 40.0, 0.2) == pytest.approx(float(coulomb_restitution(
        c["v0n"], c["v0t"], c["psi_n"], c["omega_n"], 0.2)), rel=ROUND_OFF)
    # sticking: mu J > v0t
    assert closed_form("mp", 0.8, 70.0, 0.5) == 0.0
    assert math.isfinite(stick_time(c["v0t"], c["v0n"], c["psi_n"], c["omega_n"], 2.0))


@pytest.mark.parametrize("closure,e_n,beta,mu", [
    ("mp", 1.0, 30.0, 0.1), ("mp", 0.5, 10.0, 0.1), ("cd", 0.7, 45.0, 0.3),
    ("mp", 0.8, 70.0, 0.5)])
def test_closed_form_matches_solve_ivp(closure, e_n, beta, mu):
    assert reference(closure, e_n, beta, mu) == pytest.approx(
        closed_form(closure, e_n, beta, mu), abs=REFERENCE_TOL)


def impact_setup(closure="mp", e_n=1.0, beta=30.0, mu=0.1, steps=60.0, **kw) -> ImpactSetup:
    return ImpactSetup(particle=Particle(D, RHO), speed=SPEED, angle_deg=beta,
                       model=ContactModel(closure=closure,
                                          restitution=ConstantRestitution(e_n, 0.5)),
                       steps_per_contact=steps, tangential="coulomb", friction=mu, **kw)


@pytest.mark.parametrize("closure,e_n,beta,mu,steps", [
    ("mp", 1.0, 30.0, 0.1, 60.0), ("mp", 0.5, 10.0, 0.02, 0.7), ("cd", 0.7, 45.0, 0.3, 7.0),
    ("mp", 0.8, 70.0, 0.5, 30.0), ("cd", 0.9, 20.0, 0.0, 3.0)])
def test_impact_recovers_eq14(closure, e_n, beta, mu, steps):
    ev = simulate_impact(impact_setup(closure, e_n, beta, mu, steps)).event
    target = closed_form(closure, e_n, beta, mu)
    assert ev.e_t_target == pytest.approx(target, rel=ROUND_OFF, abs=ROUND_OFF)
    assert ev.e_t == pytest.approx(target, rel=ROUND_OFF, abs=ROUND_OFF)
    assert ev.e_n == pytest.approx(e_n, rel=ROUND_OFF)
    if target == 0.0:
        assert abs(ev.v_out_t) <= ROUND_OFF * SPEED


def test_impact_refuses_what_it_does_not_solve():
    with pytest.raises(InputError, match="friction"):
        impact_setup(mu=None)
    with pytest.raises(InputError, match="integrator"):
        impact_setup(integrator="verlet")
    with pytest.raises(InputError, match="gas"):
        impact_setup(gas=gas_by_name("air"))
    with pytest.raises(InputError, match="friction"):
        ImpactSetup(friction=0.1, gas=vacuum())


def test_contact_config_validates_the_key():
    with pytest.raises(ValueError, match="friction_coefficient: needed with tangential"):
        ContactConfig(tangential="coulomb")
    with pytest.raises(ValueError, match="tangential: 'coulomb' is not allowed with "
                                         "integrator = 'paper'"):
        ContactConfig(tangential="coulomb", friction_coefficient=0.1, integrator="paper")
    with pytest.raises(ValueError, match="tangential"):
        ContactConfig(tangential="eq14", friction_coefficient=0.1)
    assert ContactConfig().tangential == "spring-dashpot"


@pytest.mark.parametrize("closure,e_n,beta,mu,steps", [
    ("mp", 1.0, 30.0, 0.1, 30.0), ("mp", 0.5, 10.0, 0.02, 2.0), ("cd", 0.7, 45.0, 0.3, 7.0),
    ("mp", 0.8, 70.0, 0.5, 30.0), ("cd", 0.9, 20.0, 0.1, 100.0)])
def test_engine_recovers_eq14_on_a_flat_plate(closure, e_n, beta, mu, steps):
    ev = engine_plate_event(plate_case(beta, mu, e_n, closure, steps))
    target = closed_form(closure, e_n, beta, mu)
    assert ev["e_t_target"] == pytest.approx(target, rel=ROUND_OFF, abs=ROUND_OFF)
    assert ev["e_t"] == pytest.approx(target, rel=ROUND_OFF, abs=ROUND_OFF)
    assert ev["e_n"] == pytest.approx(e_n, rel=ROUND_OFF)
    # the works: the kinetic energy lost, tangential part m/2 v0t^2 (1 - e_T^2)
    m = plate_mass()
    v0t = SPEED * math.cos(math.radians(beta))
    assert ev["work_tangential"] == pytest.approx(0.5 * m * v0t**2 * (1.0 - target**2),
                                                  rel=1e-9, abs=1e-9 * m * v0t**2)



def test_engine_in_stagnant_air_against_solve_ivp_with_its_drag():
    """In air the contact's drag (its rate frozen at the onset) slows both axes: the engine's
    closed form (``_tang_state``) against ``solve_ivp`` with the same drag."""
    assert engine_in_air_error() <= 1e-9


def test_engine_under_a_moving_gas_is_first_order_in_the_piece():
    """A gas moving along the plate (and towards it) adds its forcing at each piece's end:
    the error of ``e_T`` against ``solve_ivp`` with the same drag falls as the piece,
    ``t_col / steps_per_contact`` (measured: 3.6e-7 at 10, 9.2e-8 at 40)."""
    coarse, fine = engine_in_moving_gas_error(10.0), engine_in_moving_gas_error(40.0)
    assert fine < 2e-7
    assert 3.5 < coarse / fine < 4.5


def test_engine_on_a_vertex_is_first_order_in_the_piece():
    """A vertex piece freezes its normal over ``t_col / steps_per_contact``: the velocity
    after the contact against ``solve_ivp`` with the turning normal falls as the piece
    (measured: 3.7e-3 of the speed at 10, 9.1e-4 at 40)."""
    coarse, fine = engine_on_a_vertex_error(10.0), engine_on_a_vertex_error(40.0)
    assert fine < 1.5e-3
    assert 3.5 < coarse / fine < 4.5


def test_engine_coulomb_differs_from_the_cap_where_the_spring_sticks():
    """The brief's case: 30 deg, mu_f 0.1, e_N = 1: the cap on the spring gives 0.9608, the
    pure law Eq. 14's 0.8845."""
    cfg = plate_case(30.0, 0.1, 1.0)
    cap = cfg.model_copy(update={"contact": cfg.contact.model_copy(
        update={"tangential": "spring-dashpot"})})
    assert engine_plate_event(cap)["e_t"] == pytest.approx(0.9608, abs=1e-4)
    assert engine_plate_event(cfg)["e_t"] == pytest.approx(0.8845299, abs=1e-7)


def test_verify_has_the_wall_coulomb_check():
    lines: list[str] = []
    assert verify(quick=True, names=["wall-coulomb"], echo=lines.append) == 0
    assert sum("[PASS] wall-coulomb" in line for line in lines) == 7


def test_impact_cli_coulomb_json(capsys):
    from particle_erosion.cli import main

    assert main(["impact", "--json", "--diameter", "40e-6", "--speed", "20", "--angle", "30",
                 "--restitution", "1,0.5", "--tangential", "coulomb", "--friction",
                 "0.1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["e_t_target"] == pytest.approx(1.0 - 0.2 * math.tan(math.radians(30.0)),
                                              rel=ROUND_OFF)
    assert out["e_t"] == pytest.approx(out["e_t_target"], rel=ROUND_OFF)
    assert out["tangential"] == "coulomb" and out["friction"] == 0.1


@pytest.mark.parametrize("args,needle", [
    (["--tangential", "coulomb"], "--friction"),
    (["--friction", "0.1"], "--friction"),
    (["--tangential", "coulomb", "--friction", "-1"], "--friction"),
    (["--tangential", "coulomb", "--friction", "0.1", "--integrator", "paper"],
     "--integrator"),
    (["--tangential", "coulomb", "--friction", "0.1", "--gas", "air"], "--gas"),
])
def test_impact_cli_coulomb_bad_input_is_one_line_exit_2(capsys, args, needle):
    from particle_erosion.cli import main

    assert main(["impact", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def notch_case(half_deg: float, mu: float, e_n: float, steps: float) -> CaseConfig:
    """A particle falling at 20 m/s onto the bottom of a symmetric V notch of half-angle
    ``half_deg``, touching both walls at once (two-contact pieces)."""
    cfg = plate_case(30.0, mu, e_n, steps=steps)
    rise = math.tan(math.radians(90.0 - half_deg))
    half_width = 5e-4
    points = [[-half_width, half_width * rise], [0.0, 0.0], [half_width, half_width * rise]]
    touch = 0.5 * D / math.sin(math.radians(half_deg))
    injection = cfg.injection.model_copy(update={"position": (0.0, touch + 2e-4),
                                                 "velocity": (0.0, -SPEED)})
    walls = [cfg.walls[0].model_copy(update={"points": points})]
    return cfg.model_copy(update={"injection": injection, "walls": walls})


def notch_rebound(steps: float) -> tuple[np.ndarray, float, float]:
    """Velocity after the notch, the tangential work and the energy the works miss (both
    over the impact's kinetic energy)."""
    sim = Simulation(notch_case(45.0, 0.3, 0.8, steps))
    sim.run(max_steps=100_000)
    ev = sim.events.columns()
    v = sim.p.v[0].copy()
    ke0 = 0.5 * plate_mass() * SPEED**2
    lost = ke0 - 0.5 * plate_mass() * float(v @ v)
    works = float(ev["work_normal"].sum() + ev["work_tangential"].sum())
    return v, float(ev["work_tangential"].sum()) / ke0, (lost - works) / ke0


def notch_reference_speed(mu: float, e_n: float) -> float:
    """Rebound speed (m/s) at the bottom of the 45 deg notch by ``solve_ivp``: by symmetry the
    centre moves along the axis by ``z`` (down), each wall's overlap is ``z / sqrt(2)`` and
    its slip ``-z' / sqrt(2)``, so ``m z'' = -sqrt(2) (F_n + mu |F_n| sgn(z'))`` with ``F_n =
    (k_n z + eta_n z') / sqrt(2)``, the constants closed at the onset (normal and tangential
    speeds ``20 / sqrt(2)`` on each wall); the friction opposes the slip whenever it slips
    (it reverses at the deepest point). Restarted at each kink (``z' = 0``, ``F_n = 0``)."""
    c = plate_constants("mp", e_n, 45.0)
    m, kn, en = c["mass"], c["k_n"], c["eta_n"]
    root2 = math.sqrt(2.0)

    def rhs(_t, s, sz, sf):
        fn = (kn * s[0] + en * s[1]) / root2
        return [s[1], -root2 * (fn + mu * sf * fn * sz) / m]

    def out(_t, s, *_):
        return s[0]

    def turn(_t, s, sz, _sf):
        return s[1] if sz > 0.0 else 1.0

    def kink(_t, s, _sz, sf):
        return kn * s[0] + en * s[1] if sf > 0.0 and en != 0.0 else 1.0

    for ev in (out, turn, kink):
        ev.terminal = True
    out.direction = -1.0
    t, state, sz, sf = 0.0, np.array([0.0, SPEED]), 1.0, 1.0
    for _ in range(6):
        sol = solve_ivp(rhs, (t, t + 10.0 * c["duration"]), state, method="DOP853",
                        rtol=1e-13, atol=[1e-22, 1e-15], events=(out, turn, kink),
                        args=(sz, sf))
        hits = [(float(te[0]), k) for k, te in enumerate(sol.t_events)
                if te.size and te[0] > t]
        t, k = min(hits)
        state = sol.y_events[k][0].copy()
        if k == 0:
            return -float(state[1])
        if k == 1:
            state[1], sz = 0.0, -1.0
        else:
            sf = -1.0
    raise AssertionError("the reference contact did not end")


def test_engine_two_contact_pieces_apply_eq14_to_first_order():
    """Two-contact pieces (the bottom of a V notch, both walls at once) solve the normal flow
    without tangential springs and give each contact its friction impulse ``mu |int F_n dt|``
    against its slip at the piece's end: the rebound converges to ``solve_ivp`` of the same
    law at first order in the piece (measured: 9.0e-3, 1.8e-3, 4.2e-4 and 1.1e-4 of the speed
    at 10, 40, 160 and 640 pieces per contact), the works account for the energy lost."""
    speed_ref = notch_reference_speed(0.3, 0.8)
    errs = []
    for steps in (10.0, 40.0, 160.0):
        v, work_t, gap = notch_rebound(steps)
        assert abs(gap) < 1e-12
        assert work_t > 0.3
        assert abs(v[0]) < 1e-6 * SPEED  # symmetric
        errs.append(abs(float(v[1]) - speed_ref) / SPEED)
    assert errs[1] < 2.5e-3 and errs[2] < 6e-4
    assert 3.0 < errs[0] / errs[1] < 6.0 and 3.0 < errs[1] / errs[2] < 6.0


PASSAGE_GAP = 5e-4
"""Height (m) of the passage between the two plates of :func:`passage_case` at ``x = 0``
(the cascade's blade passages: about 0.5 mm)."""
PASSAGE_TILT = 12.0
"""Angle (deg) between the two plates: the cascade's stalled particles hit the facing
blade at about 78 deg."""
PASSAGE_E_N = 0.25
"""``e_N`` of :func:`passage_case`: Grant & Tabakoff's near the normal."""


def passage_case(mu: float, beta: float = 79.0) -> CaseConfig:
    """One particle at 20 m/s and ``beta`` onto the lower of two plates facing each other
    across a passage (the upper one tilted by :data:`PASSAGE_TILT`), in stagnant air, Eq.
    (14) with ``mu`` on both, stalled below 0.01 m/s."""
    cfg = plate_case(beta, mu, PASSAGE_E_N, gas="stagnant")
    rise = 9e-4 * math.tan(math.radians(PASSAGE_TILT))
    upper = cfg.walls[0].model_copy(update={
        "name": "upper", "points": [[9e-4, PASSAGE_GAP + rise], [-9e-4, PASSAGE_GAP - rise]]})
    return cfg.model_copy(update={
        "walls": [cfg.walls[0], upper],
        "run": cfg.run.model_copy(update={"stall_speed": 0.01}),
        "domain": cfg.domain.model_copy(update={"y": (-1e-4, 1.5e-3)})})


def test_eq14_traps_a_particle_between_facing_walls_in_still_air():
    """Why ``coulomb`` at ``mu_f = 0.3`` stalls cascade particles (docs/impact.md): an impact
    steeper than Eq. (14)'s stick angle (``mu_f J >= v0t``, about 69 deg at ``e_N = 0.25``)
    leaves along the wall's normal with ``e_N v0n`` and no tangential speed; across a passage
    that straight path (still air) meets the facing wall as steeply, so it sticks again, and
    again, losing 3/4 of its speed each time, until the drag stops it inside the passage.
    Sliding (``mu_f = 0.05``) it keeps its tangential speed and leaves."""
    sim = Simulation(passage_case(0.3))
    sim.run(max_steps=100_000)
    ev = sim.events.columns()
    count = len(ev["e_t"])
    assert count >= 4
    assert list(ev["wall"]) == [k % 2 for k in range(count)]  # to and fro across the passage
    for k in range(count):
        beta = math.degrees(float(ev["angle"][k]))
        assert closed_form("mp", PASSAGE_E_N, beta, 0.3, float(ev["speed"][k])) == 0.0
        assert abs(ev["e_t"][k]) < ROUND_OFF
        out = np.array([ev["vx_out"][k], ev["vy_out"][k]])
        normal = np.array([ev["nx"][k], ev["ny"][k]])
        assert abs(out[0] * normal[1] - out[1] * normal[0]) < ROUND_OFF * np.hypot(*out)
        assert 0.23 < ev["e_n"][k] <= PASSAGE_E_N  # the drag in the contact lowers it a bit
        if k:
            assert abs(beta - (90.0 - PASSAGE_TILT)) < 1e-6
            assert ev["speed"][k] < 0.3 * ev["speed"][k - 1]
    assert sim.stalled()[0]
    assert abs(sim.p.x[0, 0]) < 9e-4 and 0.0 < sim.p.x[0, 1] < PASSAGE_GAP

    slide = Simulation(passage_case(0.05))
    slide.run(max_steps=100_000)
    assert not slide.stalled()[0] and slide.p.x[0, 0] > 9e-4
    assert slide.events.columns()["e_t"][0] > 0.6
