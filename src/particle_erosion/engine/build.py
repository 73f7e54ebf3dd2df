"""Building a run from its case: the domain, the gas and its carrier, the contact model, the
injection plan, the walls and their distance grid.

:func:`build_run` is everything a case file decides before the first step; the stepper
(:mod:`particle_erosion.engine.stepper`) and the run loop
(:class:`~particle_erosion.simulation.Simulation`) take it as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from particle_erosion.config import CaseConfig
from particle_erosion.contact.model import ContactModel
from particle_erosion.domain import Domain
from particle_erosion.errors import InputError
from particle_erosion.gas.carrier import Gas
from particle_erosion.gas.field import Carrier, carrier_from_config
from particle_erosion.geometry.case_walls import CaseWalls, build_case_walls
from particle_erosion.geometry.distance_grid import DistanceGrid
from particle_erosion.injection import InjectionPlan, plan_injection
from particle_erosion.restitution import parse_restitution

GRID_SPACING_RADII = 0.5
"""Spacing of the walls' distance grid, in smallest particle radii."""


@dataclass
class RunParts:
    """What a case builds before its first step (SI units)."""

    domain: Domain
    gas: Gas
    """Density, viscosity and drag law of the gas (``cfg.gas``; density 0 in vacuum)."""
    carrier: Carrier
    """The gas field sampled at the particles (the uniform gas of ``cfg.gas`` by default)."""
    gravity: np.ndarray
    """Uniform body acceleration on the particles (m/s^2)."""
    model: ContactModel
    steps_per_contact: float
    integrator: str
    lead_steps: float
    """How far (in steps) a contact may run past its step's end (``contact.lead_steps``; 0
    for ``paper`` and ``verlet``)."""
    plan: InjectionPlan
    injection_speed: float
    """Largest injection speed (m/s)."""
    walls: CaseWalls
    grid: DistanceGrid
    """Distance to the walls on a grid over the domain and a margin (the broad phase)."""


def gas_of(cfg: CaseConfig) -> Gas:
    """The gas's properties of ``cfg.gas`` (a vacuum has density 0)."""
    g = cfg.gas
    return Gas(0.0 if g.model == "vacuum" else g.density, g.viscosity, g.velocity, g.drag_law)


def contact_model_of(cfg: CaseConfig) -> ContactModel:
    """The contact model of ``cfg.contact`` (closure, restitution, overlap limit)."""
    c = cfg.contact
    return ContactModel(closure=c.closure,
                        restitution=parse_restitution(c.restitution, "contact.restitution"),
                        max_overlap_fraction=c.max_overlap_fraction)


def build_run(cfg: CaseConfig, base_dir: Path | None = None,
              carrier: Carrier | None = None) -> RunParts:
    """Build the parts of a run of ``cfg``.

    Parameters
    ----------
    cfg : CaseConfig
    base_dir : Path, optional
        Folder relative paths in the case (airfoil files) are read from.
    carrier : Carrier, optional
        The gas field; default the uniform gas of ``cfg.gas``.
    """
    domain = Domain.from_config(cfg.domain)
    c = cfg.contact
    plan = plan_injection(cfg.injection, cfg.particles, cfg.run.seed, cfg.domain)
    radius = 0.5 * plan.diameter
    margin = 2.0 * float(radius.max()) + cfg.run.diameter_fraction_per_step * float(
        plan.diameter.min())
    walls = build_case_walls(cfg, domain, margin, base_dir)
    grid = DistanceGrid(walls.collision, (domain.xmin - margin, domain.ymin - margin),
                        (domain.xmax + margin, domain.ymax + margin),
                        GRID_SPACING_RADII * float(radius.min()))
    check_injection_outside_walls(cfg, plan, grid)
    return RunParts(
        domain=domain, gas=gas_of(cfg),
        carrier=carrier if carrier is not None else carrier_from_config(cfg.gas),
        gravity=np.array(cfg.gas.gravity, dtype=float), model=contact_model_of(cfg),
        steps_per_contact=c.steps_per_contact, integrator=c.integrator,
        lead_steps=c.lead_steps if c.integrator == "exact" else 0.0, plan=plan,
        injection_speed=float(np.hypot(*plan.velocity.T).max()), walls=walls, grid=grid)


def check_injection_outside_walls(cfg: CaseConfig, plan: InjectionPlan,
                                  grid: DistanceGrid) -> None:
    """Refuse a case whose parcels would start with their centre inside a closed wall: the
    swept test sees a closed wall from outside only (``geometry.query``), so they would fly
    through it unseen. Checked for every run built (case files and a ``CaseConfig`` made in
    code alike)."""
    inside = grid.inside_solid(plan.position)
    if inside.any():
        first = plan.position[int(np.flatnonzero(inside)[0])]
        inj = cfg.injection
        where = (f"(the first at ({first[0]:.6g}, {first[1]:.6g}) m), where no wall stops "
                 "them: ")
        if inj.kind == "fill":
            raise InputError("injection.kind", "fill", f"{int(inside.sum())} of {inside.size} "
                             f"parcels would start inside a closed wall {where}a domain "
                             "filled with particles must hold no closed wall")
        raise InputError(
            "injection.position", f"{list(inj.position)} with width {inj.width:g} m",
            f"{int(inside.sum())} of {inside.size} parcels would start inside a closed wall "
            f"{where}the injector line must lie outside every closed wall")
