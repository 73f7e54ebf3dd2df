"""``particle-erosion run``: a case from its file to its outputs.

Writes into the output folder: ``run.h5`` (everything, see :mod:`particle_erosion.io.hdf5`),
``walls.vtp`` and ``particles.vtp`` for ParaView, the PNG figures, and ``summary.txt`` (the
terminal summary). A case with ``gas.inlet_velocity > 0`` first computes the gas flow
(:mod:`particle_erosion.gas.flow_case`), or loads it (``gas.flow.file``), then runs the
particles in it: frozen, or advanced together with it (:mod:`particle_erosion.gas.coupled_run`);
the flow goes into ``run.h5`` (``/flow``), ``flow.vti`` and ``flow_streamlines.png``.
``run.h5`` is rewritten at every output interval and when the run is
interrupted (Ctrl-C), so what was computed is never lost.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from particle_erosion.erosion.evaluate import evaluate_models
from particle_erosion.erosion.maps import element_erosion
from particle_erosion.erosion.materials import erosion_materials
from particle_erosion.gas.coupled_run import (
    CoupledRun,
    carrier_of,
    domain_periodic,
    stress_of,
)
from particle_erosion.gas.flow_case import (
    build_solver,
    load_flow,
    spin_up,
    spinup_steps_estimate,
)
from particle_erosion.gas.grid import centre_velocity
from particle_erosion.gas.solver import SolverDivergedError
from particle_erosion.io import vtk
from particle_erosion.io.hdf5 import flow_fields, write_run
from particle_erosion.simulation import Simulation

KG_TO_MG = 1e6


@dataclass
class RunOutputs:
    folder: Path
    files: dict[str, Path]
    summary: str
    status: str
    elapsed_s: float


def elements_of(sim: Simulation) -> dict[str, np.ndarray]:
    """Per-element erosion of the run so far, with every model's eroded mass
    (``erosion_kg_<model>``) evaluated on the same impacts."""
    w = sim.walls.primary
    ev = sim.events.columns()
    out = element_erosion(ev, w.n_segments, np.asarray(w.length),
                          sim.cfg.erosion.target_density, sim.cfg.erosion.span,
                          sim.injected_mass())
    el = np.asarray(ev["element"], dtype=np.int64)
    for name, eps in evaluate_models(ev, *erosion_materials(sim.cfg.erosion)).items():
        out[f"erosion_kg_{name}"] = np.bincount(el, weights=np.nan_to_num(eps),
                                                minlength=w.n_segments)
    return out


def _flow_record(solver, attrs: dict) -> dict:
    return {"grid": solver.grid, "fields": flow_fields(solver),
            "attrs": {"time": solver.time, "steps": solver.steps, **attrs}}


def write_outputs(sim: Simulation, out: Path, status: str, figures: bool = True,
                  flow: dict | None = None) -> dict[str, Path]:
    """HDF5, VTK and (optionally) the figures; ``flow`` as in
    :func:`~particle_erosion.io.hdf5.write_run`."""
    out.mkdir(parents=True, exist_ok=True)
    el = elements_of(sim)
    files = {"hdf5": write_run(out / "run.h5", sim, el, status, flow=flow)}
    if flow is not None:
        g, fl = flow["grid"], flow["fields"]
        uc, vc = centre_velocity(fl["u"], fl["v"])
        files["flow_vti"] = vtk.write_image_data(
            out / "flow.vti", (g.x0, g.y0), (g.dx, g.dy), g.shape,
            {"velocity_m_s": np.stack([uc, vc], axis=-1), "pressure_Pa": fl["p"],
             "eps_f": fl["eps_f"], "solid_fraction": fl["solid_fraction"]})
    w = sim.walls.primary
    files["walls_vtp"] = vtk.write_walls(
        out / "walls.vtp", np.asarray(w.a), np.asarray(w.b),
        {"erosion_mg": el["erosion_kg"] * KG_TO_MG, "depth_um": el["depth_m"] * 1e6,
         "impacts": el["impacts"], "mean_angle_deg": np.degrees(np.nan_to_num(
             el["mean_angle_rad"])), "mean_speed_m_s": np.nan_to_num(el["mean_speed_m_s"]),
         "erosion_per_kg_mg_per_kg": el["erosion_per_kg_particles"] * KG_TO_MG,
         "wall_index": np.asarray(w.wall_index)})
    p = sim.p
    here = p.status != 0
    files["particles_vtp"] = vtk.write_particles(
        out / "particles.vtp", p.x[here],
        {"velocity_m_s": p.v[here], "diameter_m": p.diameter[here],
         "status": p.status[here].astype(np.int64), "impacts": p.impacts[here],
         "id": np.flatnonzero(here)})
    if figures:
        from particle_erosion import plot_run

        files.update(plot_run.plot_all(out / "run.h5", out))
        if flow is not None:
            from particle_erosion.plot_flow import FLOW_FIGURE, plot_flow

            files["flow_png"] = plot_flow(out / "run.h5", out / FLOW_FIGURE)
    return files


def _grant_tabakoff_note(el: dict) -> str:
    """Grant & Tabakoff's totals on the same impacts, where the materials allow the model."""
    if "erosion_kg_grant-tabakoff" not in el:
        return "; Grant & Tabakoff not applicable to this target and particle"
    return ("; Grant & Tabakoff on the same impacts: "
            f"{el['erosion_kg_grant-tabakoff'].sum() * KG_TO_MG:.4e} mg, original form "
            f"{el['erosion_kg_grant-tabakoff-original'].sum() * KG_TO_MG:.4e} mg")


def summary_text(sim: Simulation, elapsed: float, status: str) -> str:
    """The terminal summary: particles in and out, impacts and erosion per blade and side."""
    el = elements_of(sim)
    w = sim.walls.primary
    led = sim.ledger()
    lines = [f"case {sim.cfg.name}: {status} after {sim.state.step} steps, "
             f"t = {sim.state.time:.4e} s ({elapsed:.1f} s wall)",
             f"particles: injected {led.injected} parcels ({sim.plan.weight:.4g} particles "
             f"each), in domain {led.active} (stalled {int(sim.stalled().sum())}), "
             f"exited {led.exited} " + "(" + ", ".join(
                 f"{k} {v}" for k, v in sim.state.exits.items() if v) + f"), deposited "
             f"{led.deposited}, error {led.error}"
             + ("" if led.balanced else "  LEDGER DOES NOT BALANCE"),
             f"exposure: {sim.injected_mass():.4e} kg of particles "
             f"({sim.injected_mass() / sim.cfg.injection.mass_flow_rate:.4e} s at "
             f"{sim.cfg.injection.mass_flow_rate:g} kg/s)",
             f"impacts: {len(sim.events)}; erosion {el['erosion_kg'].sum() * KG_TO_MG:.4e} mg"
             f" = {el['erosion_kg'].sum() / max(sim.injected_mass(), 1e-300) * KG_TO_MG:.4e}"
             " mg per kg of particles (work model" + _grant_tabakoff_note(el) + ")",
             f"{'wall':<14}{'side':<15}{'impacts':>9}{'erosion (mg)':>15}{'max depth (um)':>16}"]
    names = np.asarray(w.names)
    base = np.array([n.split("[")[0].split("@")[0] for n in names])
    groups = {}
    for k in range(w.n_segments):
        key = (base[w.wall_index[k]], str(w.side[k]) or "-")
        groups.setdefault(key, []).append(k)
    for (wall, side), ks in sorted(groups.items()):
        ks = np.array(ks)
        lines.append(f"{wall:<14}{side:<15}{int(el['impacts'][ks].sum()):>9}"
                     f"{el['erosion_kg'][ks].sum() * KG_TO_MG:>15.4e}"
                     f"{el['depth_m'][ks].max() * 1e6:>16.4e}")
    if sim.state.out_of_range:
        lines.append(f"WARNING: {sim.state.out_of_range} impact(s) with a normal speed above "
                     "190.5 m/s, beyond Grant & Tabakoff's correlation: their erosion is NaN "
                     "and left out of the totals")
    if sim.state.errors:
        ids = ", ".join(str(i) for i, _ in sim.state.errors[:10])
        lines.append(f"ERROR: {len(sim.state.errors)} particle(s) in an impossible state "
                     f"(ids {ids}{'...' if len(sim.state.errors) > 10 else ''}): "
                     f"{sim.state.errors[0][1]}")
    return "\n".join(lines)


def _flow_bodies(sim: Simulation) -> list:
    """The closed walls of the case (the blades): the gas solver's immersed bodies."""
    return [w for w in sim.walls.primary.walls if w.closed]


def run_case(cfg, out: Path, *, base_dir: Path | None = None, max_steps: int | None = None,
             progress_factory=None, figures: bool = True, log=None) -> RunOutputs:
    """Run a case and write its outputs; Ctrl-C stops it and keeps what was computed.

    ``log(line)`` receives progress lines (the gas flow's computation); default: none.
    """
    t0 = time.perf_counter()
    if log is not None and cfg.run.backend == "numba":
        from particle_erosion.kernel_cache import compile_notice

        if notice := compile_notice():
            log(notice)  # before a compile of a minute or more, so that it does not look hung
    sim = Simulation(cfg, base_dir)
    out.mkdir(parents=True, exist_ok=True)
    status = "complete"
    flow = None
    solver = None
    flow_attrs: dict = {}
    coupled = None

    def checkpoint(s: Simulation) -> None:
        rec = _flow_record(solver, flow_attrs) if solver is not None else None
        write_run(out / "run.h5", s, elements_of(s), "running", flow=rec)

    try:
        if cfg.gas.inlet_velocity > 0.0:
            solver = build_solver(cfg, _flow_bodies(sim))
            flow_attrs = {"inlet_velocity": cfg.gas.inlet_velocity,
                          "coupling": cfg.gas.flow.coupling, "spinup_steps": 0,
                          "spinup_steady": False, "spinup_residual": float("nan"),
                          "cell_reynolds": float("nan"), "loaded_from": ""}
            report = _prepare_flow(cfg, solver, base_dir, progress_factory)
            flow_attrs = {"inlet_velocity": cfg.gas.inlet_velocity,
                          "coupling": cfg.gas.flow.coupling, "spinup_steps": report.steps,
                          "spinup_steady": report.steady, "spinup_residual": report.residual,
                          "cell_reynolds": report.cell_reynolds,
                          "loaded_from": report.loaded_from or ""}
            if log is not None:
                log(report.line())
            periodic = domain_periodic(sim.domain)
            if cfg.gas.flow.coupling == "frozen":
                sim.set_carrier(carrier_of(solver, periodic))
                if cfg.gas.flow.resolved_stress:
                    sim.set_stress(stress_of(solver, periodic))
            else:
                coupled = CoupledRun(sim, solver, cfg.gas.flow.coupling,
                                     cfg.gas.flow.filter_width, cfg.erosion.span,
                                     cfg.gas.flow.resolved_stress)
        runner = coupled.run if coupled is not None else sim.run
        if progress_factory is None:
            runner(max_steps=max_steps, on_output=checkpoint)
        else:
            with progress_factory(sim.estimated_steps()) as bar:
                runner(max_steps=max_steps, progress=bar.update, on_output=checkpoint)
        if not sim.finished:
            status = "stopped at max_steps"
    except KeyboardInterrupt:
        status = "interrupted"
        sim.state.ledgers.append(sim.ledger())
    except SolverDivergedError as err:
        status = f"gas solver diverged: {err}"
        sim.state.ledgers.append(sim.ledger())
    if solver is not None:
        flow = _flow_record(solver, flow_attrs)
    elapsed = time.perf_counter() - t0
    files = write_outputs(sim, out, status, figures=figures and status != "interrupted",
                          flow=flow)
    text = summary_text(sim, elapsed, status)
    if solver is not None:
        text += "\n" + _flow_summary(solver, flow_attrs, coupled)
    (out / "summary.txt").write_text(text + "\n")
    files["summary"] = out / "summary.txt"
    return RunOutputs(out, files, text, status, elapsed)


def _prepare_flow(cfg, solver, base_dir: Path | None, progress_factory):
    """Spin the case's flow up in ``solver``, or load it (``gas.flow.file``)."""
    f = cfg.gas.flow
    if f.file:
        path = Path(f.file)
        if not path.is_absolute() and not path.exists() and base_dir is not None:
            path = base_dir / path  # relative to the current folder, else to the case
        return load_flow(solver, path, cfg.gas.inlet_velocity)
    if progress_factory is None:
        return spin_up(solver, cfg)
    with progress_factory(spinup_steps_estimate(solver, cfg), label="gas flow") as bar:
        return spin_up(solver, cfg, progress=bar.update)


def _flow_summary(solver, attrs: dict, coupled) -> str:
    """Lines of the terminal summary about the gas flow."""
    g = solver.grid
    uc = solver.cell_centre_velocity()
    speed = np.hypot(uc[..., 0], uc[..., 1])
    fluid = solver.solids.centre < 0.5
    lines = [f"gas: {g.nx} x {g.ny} cells of {g.dx:.3g} x {g.dy:.3g} m, inlet "
             f"{attrs['inlet_velocity']:g} m/s, largest speed {speed[fluid].max():.4g} m/s, "
             f"cell Reynolds number {attrs['cell_reynolds']:.3g}; coupling "
             f"{attrs['coupling']}" + (f" ({coupled.gas_steps} coupled gas steps)"
                                       if coupled is not None else "")]
    if attrs.get("loaded_from"):
        lines.append(f"gas flow loaded from {attrs['loaded_from']}")
    else:
        state = "steady" if attrs["spinup_steady"] else (
            f"unsteady (residual {attrs['spinup_residual']:.3g}, frozen as it was)"
            if attrs["coupling"] == "frozen" else
            f"unsteady (residual {attrs['spinup_residual']:.3g})")
        lines.append(f"gas spin-up: {attrs['spinup_steps']} steps, {state}")
    if coupled is not None and coupled.mode.feeds_back:
        lines.append(f"momentum given to the gas: ({coupled.impulse_to_gas[0]:.4g}, "
                     f"{coupled.impulse_to_gas[1]:.4g}) N s; smallest eps_f over the run "
                     f"{coupled.min_eps_f:.6f}")
    return "\n".join(lines)
