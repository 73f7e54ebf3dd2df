"""Eq. (14) as the pure wall law on a flat plate: the closed form, an independent reference and
the sweep of ``particle-erosion verify``'s ``wall-coulomb`` check.

With ``contact.tangential = "coulomb"`` (the engine) or ``impact --tangential coulomb`` (the
NumPy contact path) a wall contact feels ``F_t = -mu_f |F_n| sgn(w')`` from its onset until the
slip stops, then no tangential force. Its ``e_T`` over a contact is in closed form
(:func:`~particle_erosion.contact.coulomb.coulomb_restitution_scalar`): sliding throughout,
``1 - mu_f J / v0t`` with ``J`` the impulse of ``|F_n|`` per unit mass (``(1 + e_N) v0n`` plus
twice the dashpot's tensile tail), 0 where it sticks. :func:`reference_e_t` integrates the
particle under the same forces with :func:`scipy.integrate.solve_ivp`, sharing only the
constants; :func:`plate_case` is the engine's one-particle case.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from particle_erosion.config import CaseConfig
from particle_erosion.contact.coulomb import coulomb_restitution_scalar
from particle_erosion.contact.model import ContactModel
from particle_erosion.restitution import ConstantRestitution

PLATE_DIAMETER = 40e-6
"""Particle diameter (m) of the flat-plate cases: 40 um quartz."""
PLATE_DENSITY = 2650.0
"""Particle density (kg/m^3): quartz."""
PLATE_SPEED = 20.0
"""Impact speed (m/s)."""
PLATE_E_T = 0.5
"""The restitution's ``e_T`` (1) of the cases: Eq. (14) does not use it."""
START_DISTANCE = 2e-4
"""Path length (m) from the injection point to the plate in :func:`plate_case`."""
REFERENCE_RTOL = 1e-13
"""Relative tolerance of :func:`reference_e_t` (1)."""
REFERENCE_ATOL = (1e-22, 1e-15, 1e-15)
"""Absolute tolerances of :func:`reference_e_t` on the overlap (m), its rate and the slip
(m/s)."""


def plate_mass(diameter: float = PLATE_DIAMETER, density: float = PLATE_DENSITY) -> float:
    """Mass (kg) of a sphere."""
    return density * math.pi / 6.0 * diameter**3


def plate_constants(closure: str, e_n: float, beta_deg: float, speed: float = PLATE_SPEED,
                    diameter: float = PLATE_DIAMETER, density: float = PLATE_DENSITY) -> dict:
    """The contact constants (``ContactModel.constants_arrays``, as floats, plus ``mass``) of
    an impact at ``speed`` and ``beta_deg`` with the constant targets ``(e_n, PLATE_E_T)``."""
    b = math.radians(beta_deg)
    m = plate_mass(diameter, density)
    model = ContactModel(closure=closure, restitution=ConstantRestitution(e_n, PLATE_E_T))
    c = model.constants_arrays(m, diameter, speed * math.sin(b), speed * math.cos(b))
    return {k: float(v) for k, v in c.items()} | {"mass": m}


def closed_form_e_t(closure: str, e_n: float, beta_deg: float, mu: float,
                    speed: float = PLATE_SPEED) -> float:
    """Eq. (14)'s ``e_T`` of that impact, in vacuum."""
    c = plate_constants(closure, e_n, beta_deg, speed)
    return coulomb_restitution_scalar(c["v0n"], c["v0t"], c["psi_n"], c["omega_n"], mu)


def reference_e_t(mass: float, k_n: float, eta_n: float, v0n: float, v0t: float, mu: float,
                  drag_rate: float = 0.0, gas_velocity: tuple[float, float] = (0.0, 0.0)
                  ) -> float:
    """``e_T`` (1) of a ``solve_ivp`` (DOP853) integration of the particle in the wall's
    frame: ``y'' = -F_n / m - r (y' + u_n)``, ``v_t' = -mu |F_n| / m + r (u_t - v_t)`` while it
    slips, ``r (u_t - v_t)`` after (``F_n = k_n y + eta_n y'``, ``y`` the overlap, ``r`` the
    drag rate, ``(u_t, u_n)`` the gas velocity along the wall and its normal), from ``y = 0,
    y' = v0n, v_t = v0t > 0`` until the overlap returns to zero; restarted at each kink of the
    forces (the slip's stop, the normal force's change of sign), found as events. With a
    moving gas only contacts that slide throughout (a stop raises ``ValueError``)."""
    ut, un = gas_velocity

    def rhs(_t, s, slipping, _kinked):
        y, yd, vt = s
        fn = k_n * y + eta_n * yd
        friction = mu * abs(fn) / mass if slipping else 0.0
        return [yd, -fn / mass - drag_rate * (yd + un), -friction + drag_rate * (ut - vt)]

    def out(_t, s, *_):
        return s[0]

    def stop(_t, s, slipping, _kinked):
        return s[2] if slipping else 1.0

    def kink(_t, s, _slipping, kinked):
        return 1.0 if kinked or eta_n == 0.0 else k_n * s[0] + eta_n * s[1]

    for ev in (out, stop, kink):
        ev.terminal = True
    out.direction, stop.direction = -1.0, -1.0
    duration = math.pi / math.sqrt(k_n / mass)
    t, state, slipping, kinked = 0.0, np.array([0.0, v0n, v0t]), v0t > 0.0, False
    for _ in range(4):
        sol = solve_ivp(rhs, (t, 10.0 * duration), state, method="DOP853",
                        rtol=REFERENCE_RTOL, atol=REFERENCE_ATOL, events=(out, stop, kink),
                        args=(slipping, kinked))
        hits = [(float(te[0]), k) for k, te in enumerate(sol.t_events)
                if te.size and te[0] > t]
        if not hits:
            break
        t, k = min(hits)
        state = sol.y_events[k][0].copy()
        if k == 0:
            return float(state[2]) / v0t
        if k == 1:
            if ut != 0.0:
                raise ValueError("the slip stopped under a moving gas: the reference takes "
                                 "contacts that slide throughout")
            state[2], slipping = 0.0, False
        kinked = kinked or k == 2
    raise RuntimeError("the reference contact did not end")


def plate_case(beta_deg: float, mu: float, e_n: float, closure: str = "mp",
               steps: float = 30.0, gas: str = "vacuum") -> CaseConfig:
    """One particle (:data:`PLATE_DIAMETER`, :data:`PLATE_DENSITY`) at :data:`PLATE_SPEED`
    onto a flat plate along ``y = 0`` at ``beta_deg``, Eq. (14) with ``mu`` on the wall,
    ``gas`` ``vacuum`` or ``stagnant`` (air at rest)."""
    b = math.radians(beta_deg)
    d = PLATE_DIAMETER
    x0 = [-START_DISTANCE * math.cos(b), 0.5 * d + START_DISTANCE * math.sin(b)]
    v0 = [PLATE_SPEED * math.cos(b), -PLATE_SPEED * math.sin(b)]
    return CaseConfig.model_validate({
        "name": "coulomb-plate",
        "domain": {"x": [-1e-3, 1e-3], "y": [-1e-4, 1e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": gas},
        "particles": {"density": PLATE_DENSITY,
                      "diameter": {"distribution": "constant", "value": d}},
        "injection": {"position": x0, "width": 1e-12, "velocity": v0, "parcels": 1,
                      "mass_flow_rate": 1e-9},
        "contact": {"restitution": f"{e_n!r},{PLATE_E_T!r}", "closure": closure,
                    "steps_per_contact": steps, "tangential": "coulomb",
                    "friction_coefficient": mu},
        "run": {"trajectories": 0, "stall_speed": 0.0},
        "walls": [{"type": "polyline", "name": "plate", "closed": False,
                   "points": [[-9e-4, 0.0], [9e-4, 0.0]]}],
    })


def engine_plate_event(cfg: CaseConfig) -> dict[str, float]:
    """The float columns of the one impact of :func:`plate_case`'s run."""
    from particle_erosion.simulation import Simulation

    sim = Simulation(cfg)
    sim.run(max_steps=100_000)
    ev = sim.events.columns()
    if len(ev["e_t"]) != 1:
        raise RuntimeError(f"{len(ev['e_t'])} impacts on the plate, expected 1")
    return {k: float(v[0]) for k, v in ev.items() if np.asarray(v).dtype.kind == "f"}


SWEEP_LAWS = (("mp", 1.0, 30.0, 0.1), ("mp", 0.5, 10.0, 0.02), ("cd", 0.7, 45.0, 0.3),
              ("mp", 0.8, 70.0, 0.5), ("cd", 0.9, 20.0, 0.1), ("cd", 0.5, 5.0, 0.0))
"""``(closure, e_N, angle in deg, mu_f)`` of :func:`wall_coulomb_sweep`: sliding throughout
(the brief's 30 deg case among them), sticking (70 deg, ``mu_f = 0.5``) and no friction."""


def wall_coulomb_sweep(steps: tuple[float, ...]) -> dict[str, float]:
    """Largest ``|e_T - Eq. 14's closed form|`` of ``impact`` (``impact``) and of the engine's
    one-particle runs in vacuum (``engine``), and of the solve_ivp reference (``reference``),
    over :data:`SWEEP_LAWS` and ``steps`` per contact; the engine in stagnant air against the
    reference with its drag (``air``); ``cases``: the runs."""
    from particle_erosion.impact import ImpactSetup, simulate_impact
    from particle_erosion.particles import Particle

    worst = dict.fromkeys(("impact", "engine", "reference", "air", "e_n"), 0.0)
    cases = 0
    for closure, e_n, beta, mu in SWEEP_LAWS:
        target = closed_form_e_t(closure, e_n, beta, mu)
        c = plate_constants(closure, e_n, beta)
        ref = reference_e_t(c["mass"], c["k_n"], c["eta_n"], c["v0n"], c["v0t"], mu)
        worst["reference"] = max(worst["reference"], abs(ref - target))
        for n in steps:
            setup = ImpactSetup(
                particle=Particle(PLATE_DIAMETER, PLATE_DENSITY), speed=PLATE_SPEED,
                angle_deg=beta, model=ContactModel(
                    closure=closure, restitution=ConstantRestitution(e_n, PLATE_E_T)),
                steps_per_contact=n, tangential="coulomb", friction=mu)
            ev = simulate_impact(setup).event
            worst["impact"] = max(worst["impact"], abs(ev.e_t - target),
                                  abs(ev.e_t_target - target))
            run = engine_plate_event(plate_case(beta, mu, e_n, closure, max(n, 1.0)))
            worst["engine"] = max(worst["engine"], abs(run["e_t"] - target),
                                  abs(run["e_t_target"] - target))
            worst["e_n"] = max(worst["e_n"], abs(ev.e_n - e_n), abs(run["e_n"] - e_n))
            cases += 2
    worst["air"] = engine_in_air_error()
    worst["cases"] = float(cases + 1)
    return worst


def engine_in_air_error(beta_deg: float = 30.0, mu: float = 0.1, e_n: float = 0.8) -> float:
    """``|e_T - e_T,ref|`` of the engine's impact in stagnant air: the reference with the
    engine's drag rate frozen at the onset (Schiller-Naumann at the impact velocity)."""
    from particle_erosion.gas.carrier import AIR, Gas

    run = engine_plate_event(plate_case(beta_deg, mu, e_n, gas="stagnant"))
    vn, vt = -run["vy_in"], run["vx_in"]
    rate = Gas(AIR.density, AIR.viscosity, AIR.velocity).rate(
        vt, -vn, PLATE_DIAMETER, PLATE_DENSITY)
    m = plate_mass()
    model = ContactModel(closure="mp", restitution=ConstantRestitution(e_n, PLATE_E_T))
    c = model.constants_arrays(m, PLATE_DIAMETER, vn, vt)
    ref = reference_e_t(m, float(c["k_n"]), float(c["eta_n"]), vn, vt, mu, float(rate))
    return abs(run["e_t"] - ref)


def engine_in_moving_gas_error(steps: float, beta_deg: float = 30.0, mu: float = 0.05,
                               e_n: float = 0.8,
                               gas_velocity: tuple[float, float] = (30.0, -5.0)) -> float:
    """``|e_T - e_T,ref|`` of the engine's impact in air moving at ``gas_velocity`` (along
    the plate, normal) at ``steps`` pieces per contact: the gas's forcing is added at each
    piece's end (first order in the piece), the reference integrates it with the drag rate
    frozen at the onset. The contact slides throughout."""
    from particle_erosion.gas.carrier import AIR, Gas

    cfg = plate_case(beta_deg, mu, e_n, steps=steps, gas="stagnant")
    cfg = cfg.model_copy(update={"gas": cfg.gas.model_copy(update={"velocity": gas_velocity})})
    run = engine_plate_event(cfg)
    vt, vy = run["vx_in"], run["vy_in"]
    rate = Gas(AIR.density, AIR.viscosity, gas_velocity).rate(vt, vy, PLATE_DIAMETER,
                                                             PLATE_DENSITY)
    m = plate_mass()
    model = ContactModel(closure="mp", restitution=ConstantRestitution(e_n, PLATE_E_T))
    c = model.constants_arrays(m, PLATE_DIAMETER, -vy, vt)
    ref = reference_e_t(m, float(c["k_n"]), float(c["eta_n"]), -vy, vt, mu, float(rate),
                        gas_velocity)
    return abs(run["e_t"] - ref)


VERTEX_WALL = ((-9e-4, 0.0), (0.0, 0.0))
"""The one segment (m) of :func:`vertex_case`; its end ``(0, 0)`` is the vertex hit."""


def vertex_case(normal_deg: float, heading_deg: float, mu: float, e_n: float,
                steps: float) -> tuple[CaseConfig, np.ndarray, np.ndarray]:
    """One particle at :data:`PLATE_SPEED` heading at ``heading_deg`` onto the end vertex of
    :data:`VERTEX_WALL`, touching it with the normal at ``normal_deg`` from ``+x`` (vacuum,
    Eq. 14 with ``mu``): the case, the centre and the velocity at the onset."""
    r = 0.5 * PLATE_DIAMETER
    n = np.array([math.cos(math.radians(normal_deg)), math.sin(math.radians(normal_deg))])
    u = np.array([math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))])
    x_on = r * n
    cfg = plate_case(30.0, mu, e_n, steps=steps)
    injection = cfg.injection.model_copy(update={
        "position": tuple(x_on - START_DISTANCE * u), "velocity": tuple(PLATE_SPEED * u)})
    walls = [cfg.walls[0].model_copy(update={"points": [list(p) for p in VERTEX_WALL]})]
    return (cfg.model_copy(update={"injection": injection, "walls": walls}), x_on,
            PLATE_SPEED * u)


def vertex_reference_velocity(x_on: np.ndarray, v_on: np.ndarray, mu: float,
                              e_n: float) -> np.ndarray:
    """Velocity (m/s) after the contact of :func:`vertex_case`, by ``solve_ivp`` (DOP853) of
    the particle with the normal from the nearest point of the segment (the vertex, then the
    face if it gets there), the overlap ``r - distance``, ``F_n = k_n delta + eta_n delta'``
    and ``F_t = -mu |F_n| sgn(v_t)`` along the turning tangent, the constants closed at the
    onset. For contacts that slide throughout (a stop raises ``ValueError``)."""
    r = 0.5 * PLATE_DIAMETER
    m = plate_mass()
    a, b = (np.array(p) for p in VERTEX_WALL)
    n0 = x_on / np.linalg.norm(x_on)
    t0 = np.array([-n0[1], n0[0]])
    model = ContactModel(closure="mp", restitution=ConstantRestitution(e_n, PLATE_E_T))
    c = model.constants_arrays(m, PLATE_DIAMETER, -float(v_on @ n0), abs(float(v_on @ t0)))
    k_n, eta_n = float(c["k_n"]), float(c["eta_n"])

    def frame(x):
        s = min(max(float((x - a) @ (b - a)) / float((b - a) @ (b - a)), 0.0), 1.0)
        d = x - (a + s * (b - a))
        dist = math.hypot(d[0], d[1])
        n = d / dist
        return n, np.array([-n[1], n[0]]), r - dist

    def rhs(_t, s):
        n, t, delta = frame(s[:2])
        fn = k_n * delta - eta_n * float(s[2:] @ n)
        f = fn * n - mu * abs(fn) * math.copysign(1.0, float(s[2:] @ t)) * t
        return [s[2], s[3], f[0] / m, f[1] / m]

    def out(_t, s):
        return frame(s[:2])[2]

    def stop(_t, s):
        return float(s[2:] @ frame(s[:2])[1])

    out.terminal, out.direction, stop.terminal = True, -1.0, True
    sol = solve_ivp(rhs, (0.0, 10.0 * float(c["duration"])), np.r_[x_on, v_on],
                    method="DOP853", rtol=1e-12, atol=[1e-20, 1e-20, 1e-13, 1e-13],
                    events=(out, stop), first_step=1e-6 * float(c["duration"]))
    if not sol.t_events[0].size:
        raise ValueError("the slip stopped in the reference's vertex contact")
    return sol.y_events[0][0][2:]


def engine_on_a_vertex_error(steps: float, normal_deg: float = 70.0,
                             heading_deg: float = 190.0, mu: float = 0.05,
                             e_n: float = 0.8) -> float:
    """``|v - v_ref| / speed`` after the engine's vertex contact (:func:`vertex_case`) at
    ``steps`` pieces per contact: a vertex piece freezes its normal (first order in the
    piece)."""
    cfg, x_on, v_on = vertex_case(normal_deg, heading_deg, mu, e_n, steps)
    run = engine_plate_event(cfg)
    ref = vertex_reference_velocity(x_on, v_on, mu, e_n)
    return float(np.hypot(run["vx_out"] - ref[0], run["vy_out"] - ref[1])) / PLATE_SPEED
