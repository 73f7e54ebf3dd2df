"""Two particles fired at each other: the work of ``particle-erosion collide``.

Particle a moves at the relative ``speed`` along ``+x`` towards particle b, at rest, whose
centre lies ``offset (R_a + R_b)`` off a's path (the impact parameter); they meet in vacuum
and separate after one contact (:func:`~particle_erosion.contact.pair.binary_collision`).
The summary gives the recovered restitutions against their targets, both bodies' momentum
before and after, and the kinetic energy lost against its closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from particle_erosion.contact.analytic import normal_work, tangential_work
from particle_erosion.contact.pair import (
    PairContactLaw,
    binary_collision,
    head_on_setup,
    overlap_diameter,
)
from particle_erosion.errors import require_in_range, require_positive
from particle_erosion.particles import QUARTZ_DENSITY

DEFAULT_DIAMETERS = (10e-6, 10e-6)
"""Default diameters of the two particles (m)."""

DEFAULT_SPEED = 10.0
"""Default relative speed (m/s)."""

DEFAULT_OFFSET = 0.5
"""Default impact parameter, as a fraction of ``R_a + R_b`` (1)."""

DEFAULT_STEPS_PER_CONTACT = 60.0
"""``t_col / dt`` by default (1), as for ``impact``."""


@dataclass(frozen=True)
class CollideSetup:
    """One binary collision (SI units).

    Attributes
    ----------
    diameters, densities : tuple of float
        Of particles a and b (m, kg/m^3).
    speed : float
        Relative speed (m/s).
    offset : float
        Impact parameter as a fraction of ``R_a + R_b``, in [0, 1).
    law : PairContactLaw
    integrator : {'exact', 'paper', 'verlet'}
    steps_per_contact : float
    """

    diameters: tuple[float, float] = DEFAULT_DIAMETERS
    densities: tuple[float, float] = (QUARTZ_DENSITY, QUARTZ_DENSITY)
    speed: float = DEFAULT_SPEED
    offset: float = DEFAULT_OFFSET
    law: PairContactLaw = field(default_factory=PairContactLaw)
    integrator: str = "exact"
    steps_per_contact: float = DEFAULT_STEPS_PER_CONTACT

    def __post_init__(self) -> None:
        for name, pair, unit in (("diameters", self.diameters, "m"),
                                 ("densities", self.densities, "kg/m^3")):
            for v in pair:
                require_positive(name, v, unit)
        require_positive("speed", self.speed, "m/s")
        require_in_range("offset", self.offset, 0.0, 1.0, low_open=False, high_open=True)
        require_positive("steps_per_contact", self.steps_per_contact)

    @property
    def masses(self) -> tuple[float, float]:
        """``rho pi d^3 / 6`` of each particle (kg)."""
        return tuple(rho * math.pi * d**3 / 6.0
                     for d, rho in zip(self.diameters, self.densities, strict=True))


def simulate_collision(setup: CollideSetup) -> dict:
    """Run the collision of ``setup``; return its JSON-ready summary (SI units, named)."""
    (d_a, d_b), (m_a, m_b) = setup.diameters, setup.masses
    x_a, v_a, x_b, v_b = head_on_setup(d_a, d_b, setup.speed, setup.offset)
    r = binary_collision(x_a, v_a, x_b, v_b, d_a, d_b, m_a, m_b, setup.law, setup.integrator,
                         setup.steps_per_contact)
    p0 = m_a * v_a + m_b * v_b
    p1 = m_a * r.v_a + m_b * r.v_b
    ke0 = 0.5 * (m_a * v_a @ v_a + m_b * v_b @ v_b)
    ke1 = 0.5 * (m_a * r.v_a @ r.v_a + m_b * r.v_b @ r.v_b)
    lost_closed = float(normal_work(r.mass, r.v0n, r.e_n_target)
                        + tangential_work(r.mass, r.v0t, r.e_t_target))
    head_on = r.v0t == 0.0
    d_min = float(overlap_diameter(d_a, d_b))
    law = setup.law
    return {
        "e_n": r.e_n,
        "e_t": None if head_on else r.e_t,
        "e_n_target": r.e_n_target,
        "e_t_target": None if head_on else r.e_t_target,
        "momentum_before": p0.tolist(),
        "momentum_after": p1.tolist(),
        "momentum_change_relative": float(np.max(np.abs(p1 - p0)) / np.max(np.abs(p0))),
        "kinetic_energy_before_J": float(ke0),
        "energy_lost_J": float(ke0 - ke1),
        "energy_lost_closed_form_J": lost_closed,
        "work_normal_J": r.work_normal,
        "work_tangential_J": r.work_tangential,
        "contact_time_s": r.t_end - r.t_onset,
        "collision_time_parameter_s": r.t_col,
        "max_overlap_m": r.max_overlap,
        "max_overlap_over_smaller_diameter": r.max_overlap / d_min,
        "normal_speed_m_s": r.v0n,
        "tangential_speed_m_s": abs(r.v0t),
        "impact_angle_deg": math.degrees(math.atan2(r.v0n, abs(r.v0t))),
        "normal_turn_deg": math.degrees(r.normal_turn),
        "velocity_a_after_m_s": r.v_a.tolist(),
        "velocity_b_after_m_s": r.v_b.tolist(),
        "reduced_mass_kg": r.mass,
        "masses_kg": [m_a, m_b],
        "diameters_m": list(setup.diameters),
        "densities_kg_m3": list(setup.densities),
        "speed_m_s": setup.speed,
        "offset": setup.offset,
        "time_step_s": r.dt,
        "steps": r.steps,
        "steps_in_contact": r.steps_in_contact,
        "integrator": setup.integrator,
        "closure": law.closure,
        "tangential": law.tangential,
        "friction": law.friction if law.tangential == "coulomb" else None,
        "restitution": law.restitution.describe(),
        "overlap_rule": law.overlap_rule,
        "max_overlap_fraction": law.max_overlap_fraction,
    }
