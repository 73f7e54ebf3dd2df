"""Eq. (14) as the pure wall law (issue 15: "selectable for pairs and walls").

``contact.tangential = "coulomb"`` (engine) and ``impact --tangential coulomb`` (the NumPy
contact path): friction ``-mu_f |F_n| sgn(w')`` from the onset until the slip stops, then no
tangential force. The recovered ``e_T`` against Eq. (14)'s closed form (sliding throughout:
``1 - mu_f J / v0t`` with ``J`` the impulse of ``|F_n|`` per unit mass, ``(1 + e_N) v0n`` plus
twice the dashpot's tensile tail; sticking: 0) to round-off, and against an independent
``scipy.integrate.solve_ivp`` integration of the particle under the same forces.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from particle_erosion.config import CaseConfig, ContactConfig
from particle_erosion.contact.coulomb import coulomb_restitution_scalar, stick_time
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.pair import coulomb_restitution
from particle_erosion.errors import InputError
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, gas_by_name, simulate_impact
from particle_erosion.particles import Particle
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.simulation import Simulation

D = 40e-6
"""Particle diameter (m): the brief's 40 um quartz."""
RHO = 2650.0
"""Quartz density (kg/m^3)."""
SPEED = 20.0
"""Impact speed (m/s)."""
ROUND_OFF = 1e-12
"""Agreement of the closed-form paths with Eq. (14)'s closed form (1)."""
REFERENCE_TOL = 1e-11
"""Agreement with the solve_ivp reference at rtol 1e-13 (1)."""


def constants(closure: str, e_n: float, e_t: float, beta_deg: float) -> dict:
    """The contact constants of the flat-plate impact (the law's, ``ContactModel``)."""
    b = math.radians(beta_deg)
    m = RHO * math.pi / 6.0 * D**3
    model = ContactModel(closure=closure, restitution=ConstantRestitution(e_n, e_t))
    c = model.constants_arrays(m, D, SPEED * math.sin(b), SPEED * math.cos(b))
    return {k: float(v) for k, v in c.items()} | {"mass": m}


def closed_form(closure: str, e_n: float, beta_deg: float, mu: float) -> float:
    """Eq. (14)'s ``e_T`` from the compiled home of the law."""
    c = constants(closure, e_n, 0.5, beta_deg)
    return coulomb_restitution_scalar(c["v0n"], c["v0t"], c["psi_n"], c["omega_n"], mu)


def reference_e_t(closure: str, e_n: float, beta_deg: float, mu: float) -> float:
    """``e_T`` of a ``solve_ivp`` (DOP853) integration of the particle under ``F_n = k_n y +
    eta_n y'`` and ``F_t = -mu |F_n| sgn(v_t)`` until the slip stops, then no tangential
    force, until the overlap returns to zero; restarted at each kink of the forces (the slip's
    stop, the normal force's change of sign: events)."""
    c = constants(closure, e_n, 0.5, beta_deg)
    m, kn, en = c["mass"], c["k_n"], c["eta_n"]

    def rhs(_t, s, slipping, _kinked):
        y, yd, _vt = s
        fn = kn * y + en * yd
        return [yd, -fn / m, -mu * abs(fn) / m if slipping else 0.0]

    def out(_t, s, *_):
        return s[0]

    def stop(_t, s, slipping, _kinked):
        return s[2] if slipping else 1.0

    def kink(_t, s, _slipping, kinked):
        return 1.0 if kinked or en == 0.0 else kn * s[0] + en * s[1]

    for ev in (out, stop, kink):
        ev.terminal = True
    out.direction, stop.direction = -1.0, -1.0
    t, state, slipping, kinked = 0.0, np.array([0.0, c["v0n"], c["v0t"]]), True, False
    horizon = 2.0 * c["duration"]
    for _ in range(4):
        sol = solve_ivp(rhs, (t, horizon), state, method="DOP853", rtol=1e-13,
                        atol=[1e-22, 1e-15, 1e-15], events=(out, stop, kink),
                        args=(slipping, kinked))
        hits = [(float(te[0]), k) for k, te in enumerate(sol.t_events)
                if te.size and te[0] > t]
        assert hits, "the reference contact did not end"
        t, k = min(hits)
        state = sol.y_events[k][0].copy()
        if k == 0:
            return float(state[2]) / c["v0t"]
        if k == 1:
            state[2], slipping = 0.0, False
        kinked = kinked or k == 2
    raise AssertionError("the reference contact did not end")


def test_the_closed_form_is_the_sliding_formula_and_its_stick():
    # e_N = 1, no dashpot: J = 2 v0n, e_T = 1 - 2 mu tan(beta) (the brief's 0.8845 at 30 deg)
    assert closed_form("mp", 1.0, 30.0, 0.1) == pytest.approx(
        1.0 - 0.2 * math.tan(math.radians(30.0)), rel=ROUND_OFF)
    assert closed_form("mp", 1.0, 30.0, 0.1) == pytest.approx(0.8845299, abs=1e-7)
    # the NumPy twin agrees with the compiled home
    c = constants("cd", 0.6, 0.5, 40.0)
    assert closed_form("cd", 0.6, 40.0, 0.2) == pytest.approx(float(coulomb_restitution(
        c["v0n"], c["v0t"], c["psi_n"], c["omega_n"], 0.2)), rel=ROUND_OFF)
    # sticking: mu J > v0t
    assert closed_form("mp", 0.8, 70.0, 0.5) == 0.0
    assert math.isfinite(stick_time(c["v0t"], c["v0n"], c["psi_n"], c["omega_n"], 2.0))


@pytest.mark.parametrize("closure,e_n,beta,mu", [
    ("mp", 1.0, 30.0, 0.1), ("mp", 0.5, 10.0, 0.1), ("cd", 0.7, 45.0, 0.3),
    ("mp", 0.8, 70.0, 0.5)])
def test_closed_form_matches_solve_ivp(closure, e_n, beta, mu):
    assert reference_e_t(closure, e_n, beta, mu) == pytest.approx(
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


def plate_case(beta_deg: float, mu: float, e_n: float, closure: str = "mp",
               steps: float = 30.0, gas: str = "vacuum") -> CaseConfig:
    """One 40 um quartz particle at 20 m/s onto a flat plate at ``beta_deg``."""
    b = math.radians(beta_deg)
    x0 = [-2e-4 * math.cos(b), 0.5 * D + 2e-4 * math.sin(b)]
    v0 = [SPEED * math.cos(b), -SPEED * math.sin(b)]
    return CaseConfig.model_validate({
        "name": "plate",
        "domain": {"x": [-1e-3, 1e-3], "y": [-1e-4, 1e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": gas},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": x0, "width": 1e-12, "velocity": v0, "parcels": 1,
                      "mass_flow_rate": 1e-9},
        "contact": {"restitution": f"{e_n},0.5", "closure": closure,
                    "steps_per_contact": steps, "tangential": "coulomb",
                    "friction_coefficient": mu},
        "run": {"trajectories": 0, "stall_speed": 0.0},
        "walls": [{"type": "polyline", "name": "plate", "closed": False,
                   "points": [[-9e-4, 0.0], [9e-4, 0.0]]}],
    })


def engine_event(cfg: CaseConfig) -> dict:
    sim = Simulation(cfg)
    sim.run(max_steps=100_000)
    ev = sim.events.columns()
    assert len(ev["e_t"]) == 1, "one impact on the plate"
    return {k: float(v[0]) for k, v in ev.items() if np.asarray(v).dtype.kind == "f"}


@pytest.mark.parametrize("closure,e_n,beta,mu,steps", [
    ("mp", 1.0, 30.0, 0.1, 30.0), ("mp", 0.5, 10.0, 0.02, 2.0), ("cd", 0.7, 45.0, 0.3, 7.0),
    ("mp", 0.8, 70.0, 0.5, 30.0), ("cd", 0.9, 20.0, 0.1, 100.0)])
def test_engine_recovers_eq14_on_a_flat_plate(closure, e_n, beta, mu, steps):
    ev = engine_event(plate_case(beta, mu, e_n, closure, steps))
    target = closed_form(closure, e_n, beta, mu)
    assert ev["e_t_target"] == pytest.approx(target, rel=ROUND_OFF, abs=ROUND_OFF)
    assert ev["e_t"] == pytest.approx(target, rel=ROUND_OFF, abs=ROUND_OFF)
    assert ev["e_n"] == pytest.approx(e_n, rel=ROUND_OFF)
    # the works: the kinetic energy lost, tangential part m/2 v0t^2 (1 - e_T^2)
    m = RHO * math.pi / 6.0 * D**3
    v0t = SPEED * math.cos(math.radians(beta))
    assert ev["work_tangential"] == pytest.approx(0.5 * m * v0t**2 * (1.0 - target**2),
                                                  rel=1e-9, abs=1e-9 * m * v0t**2)

