"""A case's gas flow: the solver set up from the case's domain, walls and ``[gas]`` table.

The particles' domain is the gas's domain; each side's kind maps to a gas boundary condition:

=========  ==============================================================================
particles  gas
=========  ==============================================================================
inlet      velocity inlet, ``gas.inlet_velocity`` (m/s) along the side's inward normal
outlet     pressure outlet (``p = 0``)
periodic   periodic
symmetry   symmetry (slip)
wall       no-slip wall
=========  ==============================================================================

The blades (every closed wall of the case) are immersed bodies held at rest by the solver's
direct forcing (:mod:`particle_erosion.gas.ibm`). The grid is uniform: ``gas.flow.cells``, or
square cells of ``gas.flow.cell_size``, or :data:`DEFAULT_CELLS_ACROSS` cells across the
domain's shorter side.

The flow is started from the inlet velocity everywhere and advanced for
``gas.flow.spinup_flow_throughs`` flow-through times (domain length over inlet speed), or until
it is steady to ``gas.flow.steady_tol``; a flow saved by an earlier run (``gas.flow.file``)
can be loaded instead and reused (frozen-flow runs of many particle sets on one flow).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import h5py

from particle_erosion.errors import InputError, require_fits_in_memory
from particle_erosion.gas import boundaries as gb
from particle_erosion.gas.grid import StaggeredGrid
from particle_erosion.gas.solver import FlowSolver, FluidProperties, TimeStepControl

DEFAULT_CELLS_ACROSS = 120
"""Cells across the shorter side of the domain when neither ``cells`` nor ``cell_size`` is
given."""

BYTES_PER_CELL = 640
"""Memory a computed flow takes per grid cell (bytes), for the size check made before the
solver is built: a solver's set-up and steps peak at about 320 B per cell (its fields, the
Runge-Kutta stages and the pressure solve; measured with ``tracemalloc``), doubled for the
coupling's fields and the copies written to the outputs."""

INWARD = {"left": (1.0, 0.0), "right": (-1.0, 0.0), "bottom": (0.0, 1.0), "top": (0.0, -1.0)}
"""Inward unit normal of each side."""


@dataclass
class FlowReport:
    """What the flow computation did (for the log and the run file)."""

    steps: int
    time_s: float
    wall_s: float
    steady: bool
    residual: float
    cell_reynolds: float
    loaded_from: str | None = None

    def line(self) -> str:
        """One line for the terminal."""
        if self.loaded_from:
            return f"gas flow loaded from {self.loaded_from}"
        state = "steady" if self.steady else f"not steady (residual {self.residual:.2e})"
        return (f"gas flow: {self.steps} steps to t = {self.time_s:.3e} s in "
                f"{self.wall_s:.1f} s, {state}; cell Reynolds number {self.cell_reynolds:.3g}")


def inlet_side(domain_cfg) -> str | None:
    """The first domain side of kind ``inlet`` (in :data:`~particle_erosion.gas.boundaries.SIDES`
    order), or None."""
    return next((s for s in gb.SIDES if getattr(domain_cfg, s) == "inlet"), None)


def spinup_time(cfg, grid: StaggeredGrid) -> float:
    """``spinup_flow_throughs`` times the flow-through time: the domain's length across the
    inlet side over the inlet speed (s)."""
    length = grid.lx if inlet_side(cfg.domain) in ("left", "right") else grid.ly
    return cfg.gas.flow.spinup_flow_throughs * length / cfg.gas.inlet_velocity


def flow_grid(domain_cfg, flow_cfg) -> StaggeredGrid:
    """The gas grid over the case's domain (see the module docstring)."""
    (x0, x1), (y0, y1) = domain_cfg.x, domain_cfg.y
    lx, ly = x1 - x0, y1 - y0
    if flow_cfg.cells is not None:
        nx, ny = flow_cfg.cells
    else:
        h = flow_cfg.cell_size if flow_cfg.cell_size is not None \
            else min(lx, ly) / DEFAULT_CELLS_ACROSS
        nx, ny = max(2, round(lx / h)), max(2, round(ly / h))
    return StaggeredGrid(int(nx), int(ny), float(x0), float(y0), float(lx), float(ly))


def flow_boundaries(domain_cfg, inlet_velocity: float) -> gb.Boundaries:
    """Gas boundary conditions from the particles' side kinds (table in the module docstring)."""
    sides = {}
    for name in gb.SIDES:
        kind = getattr(domain_cfg, name)
        if kind == "inlet":
            n = INWARD[name]
            sides[name] = gb.inlet(inlet_velocity * n[0], inlet_velocity * n[1])
        elif kind == "wall":
            sides[name] = gb.wall()
        else:
            sides[name] = kind
    return gb.Boundaries(**sides)


def cell_reynolds(grid: StaggeredGrid, speed: float, density: float, viscosity: float) -> float:
    """``U h / nu`` with ``h`` the larger cell side: central advection wants it below ~10-20."""
    return speed * max(grid.dx, grid.dy) * density / viscosity


def build_solver(cfg, bodies) -> FlowSolver:
    """The :class:`~particle_erosion.gas.solver.FlowSolver` of a case with a computed flow.

    Raises
    ------
    InputError
        Naming ``gas.flow.cells`` when the cell Reynolds number at the inlet speed exceeds
        ``gas.flow.max_cell_reynolds`` (the central scheme would oscillate), or
        ``gas.inlet_velocity`` when no side is an inlet.
    """
    g, f = cfg.gas, cfg.gas.flow
    inlet = inlet_side(cfg.domain)
    if inlet is None:
        raise InputError("gas.inlet_velocity", g.inlet_velocity,
                         "needs a domain side of kind 'inlet'")
    grid = flow_grid(cfg.domain, f)
    key, given = (("gas.flow.cells", list(f.cells)) if f.cells is not None else
                  ("gas.flow.cell_size", f.cell_size if f.cell_size is not None else
                   f"the default, 1/{DEFAULT_CELLS_ACROSS} of the shorter side"))
    require_fits_in_memory(key, given, grid.nx * grid.ny, BYTES_PER_CELL, "cell")
    re_h = cell_reynolds(grid, g.inlet_velocity, g.density, g.viscosity)
    if f.advection == "central" and re_h > f.max_cell_reynolds:
        h_max = f.max_cell_reynolds * g.viscosity / (g.density * g.inlet_velocity)
        raise InputError(
            "gas.flow.cells", f"{grid.nx}x{grid.ny} ({max(grid.dx, grid.dy):.3g} m cells)",
            f"gives a cell Reynolds number {re_h:.3g} at {g.inlet_velocity:g} m/s, above "
            f"gas.flow.max_cell_reynolds = {f.max_cell_reynolds:g}: use cells of at most "
            f"{h_max:.3g} m, a lower inlet velocity, or gas.flow.advection = 'tvd'")
    props = FluidProperties(g.density, g.viscosity)
    try:
        control = TimeStepControl(cfl=f.cfl, cfl_limit=f.cfl_limit)
    except InputError as err:  # name the case key
        raise InputError(f"gas.flow.{err.field}", err.value, err.allowed) from None
    inward = INWARD[inlet]
    u0, v0 = g.inlet_velocity * inward[0], g.inlet_velocity * inward[1]
    return FlowSolver(grid, props, flow_boundaries(cfg.domain, g.inlet_velocity),
                      bodies=bodies, timestep=control, u0=u0, v0=v0, advection=f.advection)


def spinup_steps_estimate(solver: FlowSolver, cfg) -> int:
    """About how many gas steps the spin-up takes (for a progress bar)."""
    t_end = spinup_time(cfg, solver.grid)
    return max(1, min(cfg.gas.flow.max_steps, math.ceil(t_end / solver.stable_dt())))


def spin_up(solver: FlowSolver, cfg, progress: Callable[[int], None] | None = None
            ) -> FlowReport:
    """Advance the flow for ``spinup_flow_throughs`` flow-through times, stopping early
    once steady to ``steady_tol`` (residual of
    :meth:`~particle_erosion.gas.solver.FlowSolver.run_to_steady`)."""
    g, f = cfg.gas, cfg.gas.flow
    grid = solver.grid
    t_end = spinup_time(cfg, grid)
    check_every = 10
    steps, steady, residual = 0, False, math.inf
    while solver.time < t_end and steps < f.max_steps:
        n = min(check_every, f.max_steps - steps)
        res = solver.run_to_steady(tol=f.steady_tol, max_steps=n, check_every=n)
        steps += res.steps
        residual = res.residual
        if progress is not None:
            progress(res.steps)
        if res.converged:
            steady = True
            break
    return FlowReport(steps, solver.time, solver.wall_seconds, steady, residual,
                      cell_reynolds(grid, g.inlet_velocity, g.density, g.viscosity))


def load_flow(solver: FlowSolver, path: Path, inlet_velocity: float) -> FlowReport:
    """Load a flow saved in a run file's ``/flow`` group (or a solver's own save) into
    ``solver``; the grid must match."""
    path = Path(path)
    if not path.is_file():
        raise InputError("gas.flow.file", str(path), "no such file")
    with h5py.File(path, "r") as h5:
        group = h5["flow"] if "flow" in h5 else h5
        if "u" not in group:
            raise InputError("gas.flow.file", str(path), "holds no flow (no /flow/u)")
        solver.load(group)
    re_h = cell_reynolds(solver.grid, inlet_velocity, solver.props.density,
                         solver.props.viscosity)
    return FlowReport(0, solver.time, 0.0, True, 0.0, re_h, loaded_from=str(path))
