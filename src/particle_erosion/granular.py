"""Granular gases and chains run by the ensemble engine's pair contacts, and their theory.

The checks of ``particle-erosion verify`` (``haff-cooling``, ``newtons-cradle``,
``engine-binary-collisions``, ``cluster-order``) and their tests build a run from a case,
place the particles as they need (:func:`pair_simulation`) and compare the engine with:

* **Haff's law** for a homogeneously cooling gas of smooth inelastic disks (2D, the engine's
  geometry): :func:`haff_time_2d`, :func:`enskog_factor_2d`;
* the **hard-rod sequence** of a head-on chain of particles with gaps (Newton's cradle), each
  collision the binary rule of restitution ``e`` (:func:`chain_reference`);
* an independent ``solve_ivp`` integration of a head-on three-body contact
  (:func:`three_body_reference`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.integrate import solve_ivp

from particle_erosion.config import CaseConfig, load_run_config
from particle_erosion.particles import ACTIVE

HENDERSON_SLOPE = 7.0 / 16.0
"""Henderson's contact value of the hard-disk pair function, ``g(sigma) = (1 - 7 phi / 16) /
(1 - phi)^2`` (1; Henderson 1975, Mol. Phys. 30, 971), the Enskog factor in 2D."""

REFERENCE_RTOL = 1e-12
"""Relative tolerance of the ``solve_ivp`` references (DOP853)."""


def enskog_factor_2d(area_fraction: float) -> float:
    """Enskog factor ``chi = g(sigma)`` of hard disks at area fraction ``phi`` (1), Henderson's
    form (:data:`HENDERSON_SLOPE`)."""
    phi = float(area_fraction)
    return (1.0 - HENDERSON_SLOPE * phi) / (1.0 - phi) ** 2


def collision_frequency_2d(number_density: float, diameter: float, temperature: float,
                           mass: float, area_fraction: float) -> float:
    """Enskog collision frequency of one disk (1/s): ``omega = 2 n sigma chi sqrt(pi T / m)``.

    ``T`` is the granular temperature per degree of freedom (``m <v_x^2>``, J), ``n`` the number
    of disks per unit area (1/m^2), ``sigma`` their diameter (m). A disk meets the others whose
    centres enter the band of width ``2 sigma`` it sweeps relative to them: per unit time
    ``n chi sigma <int_{w.k<0} |w.k| dk>`` over the unit circle's directions ``k``, that is
    ``2 n chi sigma <|w|>``, with ``<|w|> = sqrt(pi T / m)`` for the relative velocity ``w``
    (Rayleigh, each component of variance ``2 T / m``). Brilliantov & Poeschel (2004),
    *Kinetic Theory of Granular Gases*, Oxford, ch. 6 (the 3D form is
    ``4 n sigma^2 chi sqrt(pi T / m)``).
    """
    return (2.0 * number_density * diameter * enskog_factor_2d(area_fraction)
            * math.sqrt(math.pi * temperature / mass))


def haff_time_2d(e_n: float, number_density: float, diameter: float, temperature: float,
                 mass: float, area_fraction: float) -> float:
    """Haff's time ``tau`` (s) of smooth inelastic disks: ``T(t) = T0 / (1 + t / tau)^2``.

    Each collision removes ``(1 - e^2) m (w.n)^2 / 4`` with ``<(w.n)^2> = 4 T / m`` over the
    collisions (flux-weighted), ``N omega / 2`` collisions a unit time; with the kinetic energy
    ``N T`` of ``N`` disks (two degrees of freedom), ``dT/dt = -(1 - e^2) omega T / 2``, and
    ``omega`` of :func:`collision_frequency_2d` (``~ sqrt(T)``) integrates to Haff's law with
    ``1 / tau = (1 - e^2) omega_0 / 4`` (``d = 2`` of ``(1 - e^2) omega_0 / (2 d)``;
    Haff 1983, J. Fluid Mech. 134, 401; Brilliantov & Poeschel 2004, ch. 6).
    """
    omega = collision_frequency_2d(number_density, diameter, temperature, mass,
                                   area_fraction)
    return 4.0 / ((1.0 - e_n * e_n) * omega)


def haff_temperature(t: np.ndarray, t0: float, tau: float) -> np.ndarray:
    """Haff's law ``T0 / (1 + t / tau)^2``."""
    return t0 / (1.0 + np.asarray(t, dtype=float) / tau) ** 2


def granular_temperature(v: np.ndarray, mass: np.ndarray) -> float:
    """``T = sum m |v - v_cm|^2 / (2 N)`` (J): per degree of freedom, two of them."""
    vcm = (mass[:, None] * v).sum(axis=0) / mass.sum()
    return float((mass * ((v - vcm) ** 2).sum(axis=1)).sum() / (2.0 * v.shape[0]))


def pair_simulation(case: str | CaseConfig, x: np.ndarray, v: np.ndarray,
                    overrides: Sequence[str] = (), diameter: np.ndarray | None = None,
                    mass: np.ndarray | None = None):
    """A :class:`~particle_erosion.simulation.Simulation` of ``case`` with its particles all in
    the domain from time 0 at positions ``x`` and velocities ``v`` (``(n, 2)``; the case's
    ``injection.parcels`` is set to ``n``), and, if given, their own diameters (m) and masses
    (kg) in a vacuum (``gas.model = 'vacuum'``: the drag would read the case's)."""
    from particle_erosion.simulation import Simulation

    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if isinstance(case, CaseConfig):
        cfg = case.model_copy(update={"injection": case.injection.model_copy(
            update={"parcels": n})})
    else:
        cfg, _ = load_run_config(case, [f"injection.parcels={n}", *overrides])
    sim = Simulation(cfg)
    _start_at(sim, x, v, diameter, mass)
    return sim


def filled_simulation(cfg: CaseConfig):
    """A :class:`~particle_erosion.simulation.Simulation` of a case of ``injection.kind =
    'fill'`` with its particles already in the domain at time 0, where its plan puts them
    (:func:`~particle_erosion.injection.fill_state`): the state its first step would inject,
    there to be measured before that step."""
    from particle_erosion.simulation import Simulation

    if cfg.injection.kind != "fill":
        raise ValueError(f"filled_simulation: injection.kind is {cfg.injection.kind!r}, not "
                         "'fill'")
    sim = Simulation(cfg)
    _start_at(sim, sim.plan.position, sim.plan.velocity)
    return sim


def _start_at(sim, x: np.ndarray, v: np.ndarray, diameter: np.ndarray | None = None,
              mass: np.ndarray | None = None) -> None:
    """All particles of ``sim`` in the domain at time 0 at ``x``, ``v`` (and, in a vacuum,
    of the ``diameter`` and ``mass`` given)."""
    n = x.shape[0]
    p, stp = sim.p, sim.stepper
    p.status[:] = ACTIVE
    p.x[:] = x
    p.v[:] = np.asarray(v, dtype=float)
    p.t_inject[:] = 0.0
    if diameter is not None or mass is not None:
        if not sim.gas.is_vacuum:
            raise ValueError("pair_simulation: own diameters or masses only in a vacuum")
        if diameter is not None:
            p.diameter[:] = diameter
            p.radius[:] = 0.5 * p.diameter
        if mass is not None:
            p.mass[:] = mass
    stp.next_inject = n
    stp.active = np.arange(n, dtype=np.int64)
    stp.adapt_dt()


def granular_gas_state(n: int, box: float, diameter: float, rms_speed: float,
                       seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """``n`` disks in a periodic square box ``[0, box]^2`` (m), none overlapping, with Gaussian
    velocities of r.m.s. ``rms_speed`` per axis and no net momentum: the state an
    ``injection.kind = 'fill'`` case starts from (:func:`~particle_erosion.injection.
    fill_state` with ``run.seed = seed``)."""
    from particle_erosion.injection import fill_state

    return fill_state(n, (0.0, 0.0), (box, box), np.full(n, float(diameter)), rms_speed,
                      np.random.default_rng(seed))


def run_to(sim, t_end: float, every: float, record=None) -> list:
    """Step ``sim`` one step at a time to ``t_end`` (s); ``record(sim)`` every ``every`` s
    and at the start. Returns the records."""
    out = [record(sim)] if record else []
    next_rec = every
    while sim.state.time < t_end:
        sim.stepper.dt_cap = next_rec - sim.state.time if record else t_end - sim.state.time
        sim.step()
        if record and sim.state.time >= next_rec * (1.0 - 1e-12):
            out.append(record(sim))
            next_rec += every
    sim.stepper.dt_cap = None
    return out


# -- Newton's cradle ---------------------------------------------------------------------------
def chain_reference(x: np.ndarray, v: np.ndarray, e: float) -> tuple[np.ndarray, float]:
    """Final velocities of a head-on chain of equal hard rods (positions ``x`` of their centres,
    increasing, along one axis; velocities ``v``), each collision the binary rule
    ``v_a' = v_cm - e (v_b - v_a) / 2 ...`` (equal masses: the relative velocity reversed and
    scaled by ``e``), in the order the rods meet (event-driven, the rods' length taken out of
    the gaps): the soft-sphere chain's outcome where no contacts overlap in time. Returns the
    velocities once no two rods approach, and the time of the last collision (s)."""
    gap = np.diff(np.asarray(x, dtype=float))
    v = np.asarray(v, dtype=float).copy()
    pos = np.concatenate([[0.0], np.cumsum(gap)])  # rods of zero length: gaps only
    now = 0.0
    for _ in range(10_000):
        w = v[1:] - v[:-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(w < 0.0, (pos[1:] - pos[:-1]) / -w, np.inf)
        k = int(np.argmin(t))
        if not np.isfinite(t[k]):
            return v, now
        now += t[k]
        pos += v * t[k]
        pos[k + 1] = pos[k]
        vc = 0.5 * (v[k] + v[k + 1])
        rel = v[k + 1] - v[k]
        v[k], v[k + 1] = vc + 0.5 * e * rel, vc - 0.5 * e * rel
    raise RuntimeError("chain_reference: more than 10000 collisions")


def cradle_closed_form(n: int, e: float) -> float:
    """Velocity of the last of ``n`` equal particles after the first pass of a head-on chain
    with gaps, as a fraction of the first one's: each binary collision with a particle at rest
    passes on ``(1 + e) / 2`` of the velocity, ``((1 + e) / 2)^(n - 1)``."""
    return ((1.0 + e) / 2.0) ** (n - 1)


# -- three bodies at once ----------------------------------------------------------------------
def three_body_reference(x: np.ndarray, v: np.ndarray, diameter: float, mass: float, law,
                         t_end: float, closing_speed: float = 0.0) -> np.ndarray:
    """Velocities at ``t_end`` of three equal bodies on a line (``x``, ``v`` along it,
    increasing ``x``), each neighbouring pair in contact while its overlap is positive, by
    ``solve_ivp`` (DOP853, :data:`REFERENCE_RTOL`): the spring-dashpot of Eq. (12) with the
    constants of :meth:`~particle_erosion.contact.pair.PairContactLaw.constants` closed at each
    contact's onset from its approach speed ``v0n``, or, where it opens while the other
    contact is open (its bodies in a cluster), from ``max(v0n, v_c)`` with ``v_c`` the speed
    the open one was closed from (the model's rule, ``docs/pair_contacts.md``), and from at
    least ``closing_speed`` (m/s, ``[collisions].closing_speed``); onsets and ends as
    events."""
    y = np.concatenate([np.asarray(x, dtype=float), np.asarray(v, dtype=float)])
    t = 0.0
    consts: list[dict | None] = [None, None]

    def overlap(yy, k):
        return diameter - (yy[k + 1] - yy[k])

    def rhs(_t, yy):
        a = np.zeros(3)
        for k in range(2):
            c = consts[k]
            if c is None:
                continue
            f = float(c["k_n"]) * overlap(yy, k) - float(c["eta_n"]) * (yy[4 + k] - yy[3 + k])
            a[k] -= f / mass
            a[k + 1] += f / mass
        return np.concatenate([yy[3:], a])

    for _ in range(100):
        events = []
        for k in range(2):
            def ev(_t, yy, k=k):
                return overlap(yy, k)
            ev.terminal = True
            ev.direction = -1.0 if consts[k] is not None else 1.0
            events.append(ev)
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=REFERENCE_RTOL,
                        atol=1e-30, events=events)
        y, t = sol.y[:, -1], sol.t[-1]
        hit = [k for k in range(2) if sol.t_events[k].size]
        if not hit:
            return y[3:]
        for k in hit:
            if consts[k] is None:
                v0n = y[3 + k] - y[4 + k]
                other = consts[1 - k]
                if other is not None:  # in a cluster: at least the open contact's speed
                    v0n = max(v0n, other["v_closed"])
                v0n = max(v0n, closing_speed)
                consts[k] = law.constants(mass, mass, diameter, diameter, v0n, 0.0)
                consts[k] = {key: float(np.asarray(val)) for key, val in consts[k].items()}
                consts[k]["v_closed"] = v0n
            else:
                consts[k] = None
    raise RuntimeError("three_body_reference: too many contact changes")


# -- binary collisions inside the engine -------------------------------------------------------
BINARY_SPACING = 12.0
"""Distance between the pairs of :func:`engine_binary_sweep`, in largest diameters (1)."""


def engine_binary_sweep(closure: str, e_n: float, e_t: float, bodies, offsets: Sequence[float],
                        fraction: float, speed: float = 10.0,
                        reference: bool = False, table: dict | None = None,
                        friction: float | None = None) -> dict[str, float]:
    """Binary collisions inside the engine, all pairs of ``bodies`` (``((d_a, d_b), (rho_a,
    rho_b))``) at all ``offsets`` in one run far apart (:data:`BINARY_SPACING`), with the step
    ``run.diameter_fraction_per_step = fraction``, against the targets (those
    :func:`~particle_erosion.contact.pair.binary_collision` gives at the impact angle), its
    closed form and (``reference``)
    :func:`~particle_erosion.contact.pair_reference.reference_collision`.

    The targets are the constant ``(e_n, e_t)``, or ``table`` (``angle_deg``, ``e_n``,
    ``e_t`` lists) where given; ``friction``: Eq. (14) with that ``mu_f`` instead of Eq. (13).

    Returns
    -------
    dict
        Largest ``e_n``, ``e_t`` (``|e - target|``), ``closed`` (``|v - v_closed form|`` of both
        bodies after the contact / speed), ``momentum`` (relative change), ``reference``
        (``|e - e_ref|``, 0 without), ``pairs``.
    """
    from particle_erosion.contact.pair import PairContactLaw, binary_collision, head_on_setup
    from particle_erosion.contact.pair_reference import reference_collision
    from particle_erosion.restitution import ConstantRestitution, table_from_mapping

    model = (ConstantRestitution(e_n, e_t) if table is None
             else table_from_mapping(table, "table"))
    law = PairContactLaw(closure=closure, restitution=model,
                         tangential="spring-dashpot" if friction is None else "coulomb",
                         friction=0.0 if friction is None else friction)
    rest = (f"{e_n!r},{e_t!r}" if table is None else "{{angle_deg={}, e_n={}, e_t={}}}".format(
        *(list(map(float, table[k])) for k in ("angle_deg", "e_n", "e_t"))))
    coulomb = ([] if friction is None else ["collisions.tangential=coulomb",
                                            f"collisions.friction_coefficient={friction!r}"])
    setups = []
    d_max = max(max(d) for d, _ in bodies)
    pitch = BINARY_SPACING * d_max
    for (d_a, d_b), (rho_a, rho_b) in bodies:
        for off in offsets:
            setups.append(((d_a, d_b), tuple(rho * math.pi * d**3 / 6 for d, rho in
                                             ((d_a, rho_a), (d_b, rho_b))), off))
    k = len(setups)
    x = np.zeros((2 * k, 2))
    v = np.zeros((2 * k, 2))
    diam = np.zeros(2 * k)
    mass = np.zeros(2 * k)
    for q, ((d_a, d_b), (m_a, m_b), off) in enumerate(setups):
        xa, va, xb, vb = head_on_setup(d_a, d_b, speed, off)
        centre = np.array([pitch * (q + 1), pitch])
        x[2 * q], x[2 * q + 1] = xa + centre, xb + centre
        v[2 * q], v[2 * q + 1] = va, vb
        diam[2 * q: 2 * q + 2] = d_a, d_b
        mass[2 * q: 2 * q + 2] = m_a, m_b
    sets = ["domain.left=outlet", "domain.right=outlet", "domain.bottom=outlet",
            "domain.top=outlet", f"domain.x=[0.0, {pitch * (k + 2)!r}]",
            f"domain.y=[0.0, {2.0 * pitch!r}]",
            f"collisions.closure={closure}", f"collisions.restitution={rest}", *coulomb,
            "collisions.max_overlap_fraction=0.1",
            f"run.diameter_fraction_per_step={fraction!r}"]
    sim = pair_simulation("granular_gas", x, v, sets, diameter=diam, mass=mass)
    pairs = sim.stepper.pairs
    p0 = mass[::2, None] * v[::2] + mass[1::2, None] * v[1::2]
    while sum(len(e) for e in pairs.events) < k or pairs.n_c:
        sim.step()
    t = pairs.table()
    worst = dict.fromkeys(("e_n", "e_t", "closed", "momentum", "reference"), 0.0)
    for row in range(t["particle_a"].size):
        a, b = int(t["particle_a"][row]), int(t["particle_b"][row])
        q = min(a, b) // 2
        n = np.array([t["normal_x"][row], t["normal_y"][row]])
        tang = np.array([-n[1], n[0]])
        w_in = np.array([t["w_in_x"][row], t["w_in_y"][row]])
        w_out = np.array([t["w_out_x"][row], t["w_out_y"][row]])
        (d_a, d_b), (m_a, m_b), off = setups[q]
        xa, va, xb, vb = head_on_setup(d_a, d_b, speed, off)
        ref = binary_collision(xa, va, xb, vb, d_a, d_b, m_a, m_b, law)
        en_rec = float(w_out @ n) / -float(w_in @ n)
        worst["e_n"] = max(worst["e_n"], abs(en_rec - ref.e_n_target))
        et_rec = math.nan
        if abs(float(w_in @ tang)) > 0.0:
            et_rec = float(w_out @ tang) / float(w_in @ tang)
            worst["e_t"] = max(worst["e_t"], abs(et_rec - ref.e_t_target))
        dv = max(np.abs(sim.p.v[2 * q] - ref.v_a).max(), np.abs(sim.p.v[2 * q + 1]
                                                                - ref.v_b).max())
        worst["closed"] = max(worst["closed"], float(dv) / speed)
        p1 = m_a * sim.p.v[2 * q] + m_b * sim.p.v[2 * q + 1]
        worst["momentum"] = max(worst["momentum"],
                                float(np.abs(p1 - p0[q]).max() / np.abs(p0[q]).max()))
        if reference and row % 3 == 0:
            r = reference_collision(xa, va, xb, vb, d_a, d_b, m_a, m_b, law)
            dev = abs(en_rec - r.e_n)
            if math.isfinite(et_rec):
                dev = max(dev, abs(et_rec - r.e_t))
            worst["reference"] = max(worst["reference"], dev)
    worst["pairs"] = float(t["particle_a"].size)
    return worst
