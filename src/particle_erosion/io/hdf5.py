"""The run file: HDF5 with particles, impact events, per-element erosion, walls, the ledger,
sample trajectories, and the resolved configuration and package version.

Layout (SI units; every numeric dataset's ``units`` attribute names its unit, ``"1"`` for a
dimensionless number or a count; ``unit`` is the same, the name earlier files used)::

    /                 attrs: package_version, case_name, status ('complete' | 'interrupted'
                      | 'running'), time_s, steps, config_json
    /walls            a, b, normal (n, 2); length, surface_distance; wall_index; side; names
    /elements         attrs: headline_model (the model of erosion_kg and of the columns
                      after it, see particle_erosion.erosion.catalogue.headline_model),
                      exposure_s, mass_flow_rate_kg_s; erosion_kg, depth_m, impacts,
                      impacts_real, mean_angle_rad, mean_speed_m_s, erosion_per_kg_particles,
                      erosion_rate_kg_per_m2_s, recession_rate_m_s,
                      recession_rate_mm_per_year (see particle_erosion.erosion.maps), and
                      erosion_kg_<model> for every model of particle_erosion.erosion.evaluate
                      that applies, on the same impacts
    /events/<column>  one dataset per column of the event table
    /particles        x, v, diameter, mass, status, t_inject, impacts, exit_side
    /ledger           time, injected, active, exited, deposited, error
    /trajectories     xy (n_steps, n_sampled, 2), NaN where a particle is not in the domain
    /domain           attrs: x, y, left, right, bottom, top
    /injection        attrs: weight, real_rate, mass_flow_rate (NaN for injection.kind =
                      'fill'), injected_mass_kg
    /flow             (runs with a computed gas flow) attrs: grid_n, grid_origin, grid_size,
                      time, steps and the flow's scalars; u (nx + 1, ny) and v (nx, ny + 1)
                      on the staggered faces, p, eps_f, solid_fraction (nx, ny) at cell
                      centres (see :mod:`particle_erosion.gas.grid`); the layout of
                      FlowSolver.save, so gas.flow.file can reuse it

The file is written to a temporary name and renamed, so a reader (or an interrupted run)
always sees a complete file.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from particle_erosion import __version__
from particle_erosion.events import EVENT_COLUMNS

DIMENSIONLESS = "1"
"""The ``units`` of a dimensionless number or a count."""

ELEMENT_UNITS = {"erosion_kg": "kg", "depth_m": "m", "impacts": DIMENSIONLESS,
                 "impacts_real": DIMENSIONLESS, "mean_angle_rad": "rad", "mean_speed_m_s": "m/s",
                 "erosion_per_kg_particles": "kg/kg", "erosion_rate_kg_per_m2_s": "kg/(m^2 s)",
                 "recession_rate_m_s": "m/s", "recession_rate_mm_per_year": "mm/year"}
"""Units of the element table's columns (``erosion_kg_<model>``: kg)."""

FLOW_UNITS = {"u": "m/s", "v": "m/s", "p": "Pa", "eps_f": DIMENSIONLESS,
              "solid_fraction": DIMENSIONLESS}

WALL_UNITS = {"a": "m", "b": "m", "normal": DIMENSIONLESS, "length": "m",
              "surface_distance": "m", "wall_index": DIMENSIONLESS}

PARTICLE_UNITS = {"x": "m", "v": "m/s", "diameter": "m", "mass": "kg", "status": DIMENSIONLESS,
                  "t_inject": "s", "impacts": DIMENSIONLESS, "exit_side": DIMENSIONLESS}

EVENT_DESCRIPTIONS = {
    "e_n": ("normal restitution against the onset normal (nx, ny): (v_out . n) / (-v_in . n); "
            "on a vertex or a curved wall the normal turns during the contact, so it can be < 0 "
            "or > 1 there (docs/events.md); |v_out| / |v_in| (from vx_in, vy_in, vx_out, vy_out) "
            "is the rebound's speed ratio, at most 1 for targets <= 1"),
    "e_t": ("tangential restitution against the onset normal: (v_out . t) / |v_in,t| with t "
            "the unit tangential part of v_in (perpendicular to (nx, ny)); NaN at a normal "
            "impact; > 1 or < 0 possible where the normal turns during the contact "
            "(docs/events.md)"),
}
"""``description`` of the event datasets that need more than their column's meaning (the
restitution columns, defined against the normal at the contact's onset)."""

EVENT_DEFINITIONS = {
    "e_n": "(vx_out*nx + vy_out*ny) / -(vx_in*nx + vy_in*ny)",
    "e_t": "(v_out . t) / |v_in - (v_in . n) n|, t = (v_in - (v_in . n) n) / |...|, n = (nx, ny)",
}
"""``definition`` attribute of the restitution event datasets: the formula, in the columns."""

LEDGER_UNITS = {"time": "s", "injected": DIMENSIONLESS, "active": DIMENSIONLESS,
                "exited": DIMENSIONLESS, "deposited": DIMENSIONLESS, "error": DIMENSIONLESS}


def set_units(dataset: h5py.Dataset, unit: str) -> h5py.Dataset:
    """Name ``dataset``'s unit in its ``units`` (and ``unit``) attribute; ``""`` becomes
    ``"1"`` (dimensionless)."""
    dataset.attrs["units"] = dataset.attrs["unit"] = unit or DIMENSIONLESS
    return dataset


def write_flow_group(f: h5py.File | h5py.Group, grid, fields: dict, attrs: dict | None = None
                     ) -> h5py.Group:
    """Write a gas flow on its staggered ``grid`` (a
    :class:`~particle_erosion.gas.grid.StaggeredGrid`) into group ``flow`` of ``f``, in the
    layout of :meth:`particle_erosion.gas.solver.FlowSolver.save` (so that a later run can
    load it: ``gas.flow.file``): attrs ``grid_n``, ``grid_origin``, ``grid_size``, ``time``,
    ``steps`` and the ``attrs`` given; datasets ``u``, ``v``, ``p``, ``eps_f`` and any other
    field (``solid_fraction``)."""
    g = f.require_group("flow")
    g.attrs.update(grid.attrs())
    g.attrs.setdefault("time", 0.0)
    g.attrs.setdefault("steps", 0)
    for key, val in (attrs or {}).items():
        g.attrs[key] = val
    for name, arr in fields.items():
        if name in g:
            del g[name]
        d = g.create_dataset(name, data=np.asarray(arr, dtype=float))
        set_units(d, FLOW_UNITS.get(name, ""))
    return g


def flow_fields(solver) -> dict:
    """The fields of a :class:`~particle_erosion.gas.solver.FlowSolver` that a run file keeps."""
    return {"u": solver.u, "v": solver.v, "p": solver.p, "eps_f": solver.eps,
            "solid_fraction": solver.solids.centre}


def read_flow_group(f: h5py.File | h5py.Group) -> tuple[object, dict, dict]:
    """``(grid, fields, attrs)`` of the group ``flow`` written by :func:`write_flow_group`."""
    from particle_erosion.gas.grid import StaggeredGrid

    g = f["flow"]
    return StaggeredGrid.from_attrs(g.attrs), {k: v[()] for k, v in g.items()}, dict(g.attrs)


def write_pair_events(f: h5py.File, pairs) -> None:
    """The ended particle-particle contacts of a run (``pairs``: its
    :class:`~particle_erosion.engine.pairs.PairPhase`) as the group ``/pair_events``, one
    dataset per column of ``PAIR_EVENT_COLUMNS`` (``docs/pair_contacts.md``)."""
    from particle_erosion.engine.pairs import PAIR_EVENT_COLUMNS

    g = f.create_group("pair_events")
    g.attrs["dropped"] = pairs.dropped
    g.attrs["late_onsets"] = pairs.late_onsets
    g.attrs["near_wall"] = pairs.near_wall
    cols = pairs.table()
    for name, unit, meaning in PAIR_EVENT_COLUMNS:
        d = set_units(g.create_dataset(name, data=cols[name]), unit)
        d.attrs["description"] = meaning


def write_run(path: Path, sim, elements: dict, status: str, flow: dict | None = None,
              element_attrs: dict | None = None, extra=None) -> Path:
    """Write the whole state of ``sim`` (a :class:`~particle_erosion.simulation.Simulation`).

    ``flow``, for a run in a computed gas flow: ``{"grid": StaggeredGrid, "fields": {name:
    array}, "attrs": {...}}`` (see :func:`flow_fields`) written as the group ``/flow``.
    ``element_attrs``: attributes of ``/elements`` (``headline_model``, ``exposure_s``...).
    ``extra(f)``, if given, writes more into the open file (the checkpoint)."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    p = sim.p
    walls = sim.walls.primary
    with h5py.File(tmp, "w") as f:
        f.attrs["package_version"] = __version__
        f.attrs["case_name"] = sim.cfg.name
        f.attrs["status"] = status
        f.attrs["time_s"] = sim.state.time
        f.attrs["steps"] = sim.state.step
        f.attrs["config_json"] = sim.cfg.model_dump_json()
        g = f.create_group("walls")
        for name in ("a", "b", "normal", "length", "surface_distance", "wall_index"):
            set_units(g.create_dataset(name, data=np.asarray(getattr(walls, name))),
                      WALL_UNITS[name])
        g.create_dataset("side", data=np.asarray(walls.side, dtype="S"))
        g.create_dataset("names", data=np.asarray(walls.names, dtype="S"))
        g = f.create_group("elements")
        for key, val in (element_attrs or {}).items():
            g.attrs[key] = val
        for name, arr in elements.items():
            d = g.create_dataset(name, data=arr)
            set_units(d, ELEMENT_UNITS.get(name, "kg" if name.startswith("erosion_kg")
                                           else ""))
        g = f.create_group("events")
        cols = sim.events.columns()
        for name, _dtype, unit, meaning in EVENT_COLUMNS:
            d = set_units(g.create_dataset(name, data=cols[name]), unit)
            d.attrs["description"] = EVENT_DESCRIPTIONS.get(name, meaning)
            if name in EVENT_DEFINITIONS:
                d.attrs["definition"] = EVENT_DEFINITIONS[name]
                d.attrs["normal"] = "onset"
        pairs = getattr(getattr(sim, "stepper", None), "pairs", None)
        if pairs is not None:
            write_pair_events(f, pairs)
        g = f.create_group("particles")
        for name in ("x", "v", "diameter", "mass", "status", "t_inject", "impacts",
                     "exit_side"):
            set_units(g.create_dataset(name, data=getattr(p, name)), PARTICLE_UNITS[name])
        g = f.create_group("ledger")
        led = sim.state.ledgers or [sim.ledger()]
        for name in ("time", "injected", "active", "exited", "deposited", "error"):
            set_units(g.create_dataset(name, data=np.array([getattr(x, name) for x in led])),
                      LEDGER_UNITS[name])
        traj = (np.stack(sim.trajectories) if sim.trajectories
                else np.zeros((0, sim.trajectory_ids.size, 2)))
        set_units(f.create_dataset("trajectories/xy", data=traj.astype(np.float32),
                                   compression="gzip"), "m")
        g = f.create_group("domain")
        d = sim.domain
        g.attrs["x"] = (d.xmin, d.xmax)
        g.attrs["y"] = (d.ymin, d.ymax)
        for side in ("left", "right", "bottom", "top"):
            g.attrs[side] = getattr(d, side)
        g = f.create_group("injection")
        g.attrs["weight"] = sim.plan.weight
        g.attrs["real_rate"] = sim.plan.real_rate
        inj = sim.cfg.injection  # a domain filled at time 0 has no inflow: NaN
        g.attrs["mass_flow_rate"] = inj.mass_flow_rate if inj.kind == "line" else float("nan")
        g.attrs["injected_mass_kg"] = sim.injected_mass()
        g = f.create_group("errors")
        set_units(g.create_dataset("particle", data=np.array([e[0] for e in sim.state.errors],
                                                              dtype=np.int64)), DIMENSIONLESS)
        g.create_dataset("reason", data=np.array([e[1] for e in sim.state.errors], dtype="S"))
        if flow is not None:
            write_flow_group(f, flow["grid"], flow["fields"], flow.get("attrs"))
        if extra is not None:
            extra(f)
    os.replace(tmp, path)
    return path


def read_run(path: Path) -> dict:
    """Read a run file back into nested dicts of arrays (and ``attrs``): its results, not the
    restart state of ``/checkpoint`` (:mod:`particle_erosion.io.checkpoint` reads that)."""
    out: dict = {}
    with h5py.File(path, "r") as f:
        out["attrs"] = dict(f.attrs)
        for gname, g in f.items():
            if isinstance(g, h5py.Group) and gname != "checkpoint":
                out[gname] = {k: v[()] for k, v in g.items() if isinstance(v, h5py.Dataset)}
                out[gname]["attrs"] = dict(g.attrs)
    return out
