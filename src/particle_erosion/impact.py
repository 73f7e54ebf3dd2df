"""One particle hitting a flat plate: the paper's Fig. 3 set-up.

The particle is injected horizontally from the left and hits a plate through the centre of the
domain, inclined at ``angle`` to the horizontal, so the impact angle equals the plate angle. In
the frame of the plate (normal ``+z``) the particle starts at ``injection_distance`` from the
plate's centre along its path. In stagnant air the drag only slows it, so the impact angle is
the plate angle and the impact speed is below the injection speed; restitution is measured from
the velocities just before and just after contact (the event's).

The time step is ``t_col / N`` with ``t_col`` the closure's collision-time parameter of the
impact (``t_col`` for CD, ``t_col,min`` for MP). When ``t_col`` depends on the impact speed (the
overlap rule), that speed is found first by a flight with the ``exact`` integrator, whose result
does not depend on the step.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from particle_erosion.contact.integrators import INTEGRATORS, WallFrameState
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.pair import (
    TANGENTIAL_MODELS,
    CoulombExactIntegrator,
    coulomb_restitution,
)
from particle_erosion.erosion.grant_tabakoff import EROSION_FORMS, grant_tabakoff_erosion
from particle_erosion.erosion.work_model import work_erosion
from particle_erosion.errors import (
    InputError,
    require_choice,
    require_in_range,
    require_positive,
)
from particle_erosion.events import ImpactEvent
from particle_erosion.gas.carrier import AIR, Gas, vacuum
from particle_erosion.particles import Particle

DEFAULT_INJECTION_DISTANCE = 0.5e-3
"""Distance (m) from the injection point to the plate's centre in the Fig. 3 domain (the
paper does not give the domain's size; 0.5 mm lets drag slow a 10 um particle by a few %)."""

DEFAULT_STEPS_PER_CONTACT = 60.0
"""``t_col / dt`` of the paper's Tables 1-5 (Section VIII: the largest acceptable step)."""

MAX_STEPS = 20_000_000
"""Cap on the number of time steps of one impact simulation."""

GAS_CHOICES = ("none", "air")


@dataclass(frozen=True)
class ImpactSetup:
    """Everything that defines one flat-plate impact (SI units, angles in degrees).

    Attributes
    ----------
    particle : Particle
    speed : float
        Injection speed (m/s).
    angle_deg : float
        Plate angle = impact angle (deg), in (0, 90].
    model : ContactModel
    integrator : {'exact', 'paper', 'verlet'}
    steps_per_contact : float
        ``N = t_col / dt``; at least 1 for ``paper`` and ``verlet``, any positive value for
        ``exact``.
    gas : Gas
    injection_distance : float
        Path length (m) from injection to the first touch (in vacuum).
    erosion_form : {'paper', 'original'}
        Form of Grant & Tabakoff's angle function.
    tangential : {'spring-dashpot', 'coulomb'}
        Eq. (13) closed from the target ``e_T``, or Eq. (14) (``F_t = -mu_f |F_n| t`` until
        the slip stops, then none) with ``friction``: ``exact`` integrator, vacuum; the
        ``e_T`` target is then Eq. (14)'s closed form.
    friction : float, optional
        ``mu_f`` of Eq. (14), >= 0; needed with ``coulomb``, not allowed otherwise.
    """

    particle: Particle = field(default_factory=lambda: Particle(10e-6))
    speed: float = 76.2
    angle_deg: float = 20.0
    model: ContactModel = field(default_factory=ContactModel)
    integrator: str = "exact"
    steps_per_contact: float = DEFAULT_STEPS_PER_CONTACT
    gas: Gas = field(default_factory=vacuum)
    injection_distance: float = DEFAULT_INJECTION_DISTANCE
    erosion_form: str = "paper"
    tangential: str = "spring-dashpot"
    friction: float | None = None

    def __post_init__(self) -> None:
        require_choice("tangential", self.tangential, TANGENTIAL_MODELS)
        if self.tangential == "coulomb":
            if self.friction is None:
                raise InputError("friction", None, "is needed with tangential = coulomb "
                                 "(a number >= 0)")
            require_in_range("friction", self.friction, 0.0, math.inf, low_open=False,
                             high_open=True)
            if self.integrator != "exact":
                raise InputError("integrator", self.integrator, "coulomb is solved by the "
                                 "exact integrator only")
            if not self.gas.is_vacuum:
                raise InputError("gas", "air", "coulomb is solved in vacuum only here (the "
                                 "engine's run takes a gas)")
        elif self.friction is not None:
            raise InputError("friction", self.friction, "is used by tangential = coulomb "
                             "only")
        require_positive("speed", self.speed, "m/s")
        require_in_range("angle", self.angle_deg, 0.0, 90.0, unit="deg")
        require_choice("integrator", self.integrator, sorted(INTEGRATORS))
        require_choice("erosion_form", self.erosion_form, EROSION_FORMS)
        require_positive("injection_distance", self.injection_distance, "m")
        if self.integrator in ("paper", "verlet"):
            require_in_range("steps_per_contact", self.steps_per_contact, 1.0, math.inf,
                             low_open=False, high_open=True)
        else:
            require_positive("steps_per_contact", self.steps_per_contact)


def gas_by_name(name: str, drag_law: str = "schiller-naumann") -> Gas:
    """``'none'`` (vacuum) or ``'air'`` (stagnant air at 1.225 kg/m^3)."""
    require_choice("gas", name, GAS_CHOICES)
    if name == "none":
        return vacuum()
    return Gas(AIR.density, AIR.viscosity, AIR.velocity, drag_law)


def initial_state(setup: ImpactSetup) -> WallFrameState:
    """State at injection in the plate's frame: ``injection_distance`` along the path before
    the particle's surface first touches the plate at ``s = 0``, so it always starts clear."""
    beta = math.radians(setup.angle_deg)
    d = setup.injection_distance
    cos_b = 0.0 if setup.angle_deg == 90.0 else math.cos(beta)
    return WallFrameState(s=-d * cos_b, z=setup.particle.radius + d * math.sin(beta),
                          vs=setup.speed * cos_b, vz=-setup.speed * math.sin(beta))


class WallCoulombIntegrator(CoulombExactIntegrator):
    """The ``exact`` integrator with Eq. (14) instead of Eq. (13) on the wall (vacuum): the
    pairs' closed form (:class:`~particle_erosion.contact.pair.CoulombExactIntegrator`) with
    the particle's mass; its events' ``e_t_target`` is Eq. (14)'s
    (:func:`~particle_erosion.contact.pair.coulomb_restitution`)."""

    def finish_contact(self, st: WallFrameState, max_overlap: float | None = None):
        k = self.contact.constants
        event = super().finish_contact(st, max_overlap)
        target = float(coulomb_restitution(k.v0n, k.v0t, k.psi_n, k.omega_n, self.friction))
        return dataclasses.replace(event, e_t_target=target)


def _make_integrator(setup: ImpactSetup, name: str):
    if setup.tangential == "coulomb" and name == "exact":
        return WallCoulombIntegrator(setup.model, setup.particle, setup.gas, setup.friction)
    cls = INTEGRATORS[name]
    if name == "verlet":
        return cls(setup.model, setup.particle, setup.gas,
                   steps_per_contact=setup.steps_per_contact)
    return cls(setup.model, setup.particle, setup.gas)


def _run(setup: ImpactSetup, name: str, dt: float, max_steps: int) -> tuple[ImpactEvent, int]:
    integ = _make_integrator(setup, name)
    st = initial_state(setup)
    for n in range(max_steps):
        events = integ.step(st, dt)
        if events:
            return events[0], n + 1
    raise RuntimeError(f"no impact within {max_steps} steps of {dt:g} s")  # pragma: no cover


def arrival(setup: ImpactSetup) -> ImpactEvent:
    """The impact as the ``exact`` integrator finds it, in one step (independent of ``dt``)."""
    flight = 4.0 * setup.injection_distance / setup.speed
    if not setup.gas.is_vacuum:
        flight = 100.0 * flight
    return _run(setup, "exact", flight, 10)[0]


def time_step(setup: ImpactSetup) -> float:
    """``dt = t_col / N`` for the impact of ``setup`` (s)."""
    if setup.model.collision_time is not None:
        t_col = setup.model.collision_time
    else:
        t_col = arrival(setup).t_col
    return t_col / setup.steps_per_contact


@dataclass(frozen=True)
class ImpactResult:
    """What happened in one flat-plate impact."""

    setup: ImpactSetup
    event: ImpactEvent
    dt: float
    steps: int

    @property
    def erosion(self) -> float:
        """Eroded mass from the work model (kg), Eq. (36)."""
        return work_erosion(self.event, self.setup.erosion_form)

    @property
    def erosion_predicted(self) -> float:
        """Grant & Tabakoff's correlation at the impact speed and angle (kg)."""
        ev = self.event
        return float(grant_tabakoff_erosion(ev.mass, ev.impact_speed, ev.impact_angle,
                                            self.setup.erosion_form))

    def summary(self) -> dict:
        """The result as a JSON-ready dict (SI units; erosion in mg, named)."""
        ev = self.event
        s = self.setup
        m = s.model
        normal_impact = ev.v_in_t == 0.0

        def finite(x: float) -> float | None:
            return None if math.isnan(x) else x

        return {
            "e_n": ev.e_n,
            "e_t": ev.e_t,
            "e_n_target": ev.e_n_target,
            "e_t_target": None if normal_impact else ev.e_t_target,
            "impact_speed_m_s": ev.impact_speed,
            "impact_angle_deg": math.degrees(ev.impact_angle),
            "rebound_speed_m_s": math.hypot(ev.v_out_t, ev.v_out_n),
            "rebound_angle_deg": math.degrees(math.atan2(ev.v_out_n, ev.v_out_t)),
            "contact_time_s": ev.contact_time,
            "collision_time_parameter_s": ev.t_col,
            "max_overlap_m": ev.max_overlap,
            "max_overlap_over_diameter": ev.max_overlap / s.particle.diameter,
            "work_normal_J": ev.work_normal,
            "work_tangential_J": ev.work_tangential,
            "erosion_mg": finite(self.erosion * 1e6),
            "erosion_predicted_mg": self.erosion_predicted * 1e6,
            "steps_in_contact": ev.steps_in_contact,
            "time_step_s": self.dt,
            "steps": self.steps,
            "integrator": s.integrator,
            "closure": m.closure,
            "restitution": m.restitution.describe(),
            "gas": "none" if s.gas.is_vacuum else "air",
            "drag_law": None if s.gas.is_vacuum else s.gas.drag_law,
            "erosion_form": s.erosion_form,
            "tangential": s.tangential,
            "friction": s.friction,
            "diameter_m": s.particle.diameter,
            "density_kg_m3": s.particle.density,
            "injection_speed_m_s": s.speed,
            "particle_mass_kg": s.particle.mass,
        }


def simulate_impact(setup: ImpactSetup, dt: float | None = None) -> ImpactResult:
    """Simulate one flat-plate impact with ``setup.integrator``.

    Parameters
    ----------
    setup : ImpactSetup
    dt : float, optional
        Time step (s); default :func:`time_step`.
    """
    if dt is None:
        dt = time_step(setup)
    require_positive("dt", dt, "s")
    flight = setup.injection_distance / setup.speed
    needed = flight / dt
    if setup.integrator != "exact" and needed > MAX_STEPS:
        raise InputError("steps_per_contact", setup.steps_per_contact,
                         f"needs about {needed:.3g} time steps for the flight; at most "
                         f"{MAX_STEPS:g} are allowed (lower it or the injection distance)")
    max_steps = int(min(MAX_STEPS, 10.0 * needed)) + 10 * int(setup.steps_per_contact) + 1000
    event, steps = _run(setup, setup.integrator, dt, max_steps)
    return ImpactResult(setup, event, dt, steps)
