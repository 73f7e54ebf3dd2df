"""``particle-erosion run``: a case from its file to its outputs.

Writes into the output folder: ``run.h5`` (everything, see :mod:`particle_erosion.io.hdf5`),
``walls.vtp`` and ``particles.vtp`` for ParaView, the PNG figures, ``summary.txt`` (the
terminal summary) and ``summary.json`` (the same summary as data, :func:`summary_data`).
A case with ``gas.inlet_velocity > 0`` first computes the gas flow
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

from particle_erosion import __version__
from particle_erosion.config import contact_warnings
from particle_erosion.erosion.catalogue import HEADLINE_ORDER, headline_model
from particle_erosion.erosion.evaluate import applicability, evaluate_models
from particle_erosion.erosion.maps import element_erosion, exposure_time, finite_sums
from particle_erosion.erosion.materials import erosion_materials
from particle_erosion.erosion.spread import WallChain, event_shares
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
from particle_erosion.geometry.case_walls import OUT_OF_REACH_WALL
from particle_erosion.io import checkpoint as ckpt
from particle_erosion.io import vtk
from particle_erosion.io.hdf5 import flow_fields, read_flow_group, write_run
from particle_erosion.io.jsonout import write_json
from particle_erosion.simulation import FUSED_STEPS, Simulation
from particle_erosion.units import MM_PER_M, SECONDS_PER_YEAR

KG_TO_MG = 1e6


@dataclass
class RunOutputs:
    folder: Path
    files: dict[str, Path]
    summary: str
    status: str
    elapsed_s: float
    particles_in_error: int = 0
    """Particles that ended in an impossible state (the ledger's ``error``)."""


def headline_of(sim: Simulation) -> tuple[str, dict[str, str]]:
    """The model of the run's headline erosion (the first of
    :data:`~particle_erosion.erosion.catalogue.HEADLINE_ORDER` that applies to the case's target
    and particle), and why each model before it does not apply."""
    return headline_model(*erosion_materials(sim.cfg.erosion))


def mass_flow_of(sim: Simulation) -> float | None:
    """The case's mass flow rate of particles (kg/s); ``None`` for a domain filled at time 0
    (``injection.kind = 'fill'``), which has no inflow."""
    inj = sim.cfg.injection
    return None if inj.kind == "fill" else inj.mass_flow_rate


def exposure_of(sim: Simulation) -> float:
    """Time (s) the run stands for: the particles injected over the case's mass flow rate
    (NaN for a filled domain: no inflow, no rates)."""
    return exposure_time(sim.injected_mass(), mass_flow_of(sim))


def elements_of(sim: Simulation) -> dict[str, np.ndarray]:
    """Per-element erosion of the run so far, of the headline model (:func:`headline_of`),
    with its rates at the case's mass flow rate, and every applicable model's eroded mass
    (``erosion_kg_<model>``) evaluated on the same impacts, with the number of impacts it has
    no finite value for and leaves out (``impacts_left_out_<model>``). Each impact's erosion
    is spread over its contact footprint (:mod:`particle_erosion.erosion.spread`)."""
    w = sim.walls.primary
    ev = sim.events.columns()
    per_event = evaluate_models(ev, *erosion_materials(sim.cfg.erosion))
    shares = event_shares(ev, WallChain.of(w), np.unique(sim.walls.shift, axis=0))
    out = element_erosion(ev, w.n_segments, np.asarray(w.length),
                          sim.cfg.erosion.target_density, sim.cfg.erosion.span,
                          sim.injected_mass(), mass_flow_of(sim),
                          erosion=per_event[headline_of(sim)[0]], shares=shares)
    el = np.asarray(ev["element"], dtype=np.int64)
    for name, eps in per_event.items():
        kg, left_out = finite_sums(el, eps, w.n_segments, shares)
        out[f"erosion_kg_{name}"] = kg
        out[f"impacts_left_out_{name}"] = left_out
    return out


def element_attrs_of(sim: Simulation) -> dict:
    """Attributes of the element table in ``run.h5``: the headline model and the exposure."""
    return {"headline_model": headline_of(sim)[0], "exposure_s": exposure_of(sim),
            "mass_flow_rate_kg_s": mass_flow_of(sim) or float("nan"),
            "span_m": sim.cfg.erosion.span, "target_density_kg_m3": sim.cfg.erosion.target_density}


def _flow_record(solver, attrs: dict) -> dict:
    return {"grid": solver.grid, "fields": flow_fields(solver),
            "attrs": {"time": solver.time, "steps": solver.steps, **attrs}}


def write_outputs(sim: Simulation, out: Path, status: str, figures: bool = True,
                  flow: dict | None = None) -> dict[str, Path]:
    """HDF5, VTK and (optionally) the figures; ``flow`` as in
    :func:`~particle_erosion.io.hdf5.write_run`."""
    out.mkdir(parents=True, exist_ok=True)
    el = elements_of(sim)
    files = {"hdf5": write_run(out / "run.h5", sim, el, status, flow=flow,
                               element_attrs=element_attrs_of(sim))}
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
         "erosion_rate_kg_per_m2_s": np.nan_to_num(el["erosion_rate_kg_per_m2_s"]),
         "recession_rate_mm_per_year": np.nan_to_num(el["recession_rate_mm_per_year"]),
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


def _max(values: np.ndarray) -> float:
    """Largest finite value (NaN if none)."""
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else float("nan")


def _wall_groups(sim: Simulation) -> dict[tuple[str, str], np.ndarray]:
    """Elements of each (wall family, side): the family is the wall's name before ``[``/``@``."""
    w = sim.walls.primary
    base = [n.split("[")[0].split("@")[0] for n in np.asarray(w.names)]
    groups: dict[tuple[str, str], list[int]] = {}
    for k in range(w.n_segments):
        groups.setdefault((base[w.wall_index[k]], str(w.side[k]) or "-"), []).append(k)
    return {key: np.array(ks) for key, ks in sorted(groups.items())}


def _rates(kg: np.ndarray, area: np.ndarray, exposure: float, density: float) -> dict:
    """Totals and largest rates of one model's per-element eroded mass ``kg``."""
    rate = kg / area / exposure
    return {"max_depth_m": _max(kg / (density * area)),
            "max_erosion_rate_kg_per_m2_s": _max(rate),
            "max_recession_rate_mm_per_year": _max(rate / density * SECONDS_PER_YEAR * MM_PER_M)}


def summary_data(sim: Simulation, elapsed: float, status: str,
                 el: dict[str, np.ndarray] | None = None) -> dict:
    """What a run's summary says, as one JSON-ready dict (``summary.json``; the text of
    ``summary.txt`` is :func:`format_summary` of it). SI units, named in the keys: ``case``,
    ``status``, ``steps``, ``time_s``, ``ledger_parcels``, ``exposure`` (``particles_kg``,
    ``mass_flow_rate_kg_s``, ``time_s``), ``impacts``, ``materials``, ``headline`` (the model
    of :func:`headline_of` and its totals and largest rates), ``models`` (the same for every
    applicable model), ``not_applicable``, ``walls`` (per wall family and side; not the
    stand-in wall of a case without walls), ``pair_contacts`` (``None`` with collisions off),
    ``warnings`` and ``errors``.

    ``el``: the run's element table (:func:`elements_of`), computed if not given.
    """
    el = elements_of(sim) if el is None else el
    cfg = sim.cfg
    w = sim.walls.primary
    led = sim.ledger()
    target, particle = erosion_materials(cfg.erosion)
    head, passed_over = headline_of(sim)
    mass = sim.injected_mass()
    exposure = exposure_of(sim)
    density, span = cfg.erosion.target_density, cfg.erosion.span
    area = np.asarray(w.length) * span
    per_kg = mass if mass > 0.0 else float("nan")
    models = {}
    for name in (k.removeprefix("erosion_kg_") for k in el if k.startswith("erosion_kg_")):
        kg = el[f"erosion_kg_{name}"]
        left_out = el.get(f"impacts_left_out_{name}")
        models[name] = {"erosion_kg": float(kg.sum()),
                        "impacts_left_out": 0 if left_out is None else int(left_out.sum()),
                        "erosion_kg_per_kg_particles": float(kg.sum()) / per_kg,
                        **_rates(kg, area, exposure, density)}
    groups = _wall_groups(sim)
    walls = []
    for (wall, side), ks in groups.items():
        if wall == OUT_OF_REACH_WALL:  # the engine's stand-in for a case without walls
            continue
        walls.append({"wall": wall, "side": side, "elements": int(ks.size),
                      "impacts": int(el["impacts"][ks].sum()),
                      "erosion_kg": float(el["erosion_kg"][ks].sum()),
                      **_rates(el["erosion_kg"][ks], area[ks], exposure, density)})
    rate = el["erosion_rate_kg_per_m2_s"]
    k_max = int(np.nanargmax(rate)) if np.any(np.isfinite(rate) & (rate > 0.0)) else None
    where = next(({"element": k_max, "wall": wall, "side": side}
                  for (wall, side), ks in groups.items() if k_max in ks), None)
    warnings = []
    if not led.balanced:
        warnings.append("the particle ledger does not balance: injected != active + exited + "
                        "deposited + error")
    if sim.state.out_of_range:
        warnings.append(f"{sim.state.out_of_range} oblique impact(s) with a normal speed above "
                        "190.5 m/s, beyond Grant & Tabakoff's R_T = 1 - 0.0016 V_n >= 0: the "
                        "work and Grant & Tabakoff models keep their normal term K3 V_n^4 and "
                        "leave the tangential one out")
    for name, row in models.items():
        if row["impacts_left_out"]:
            warnings.append(f"{row['impacts_left_out']} impact(s) with no finite {name} "
                            "erosion (outside the model's inputs): left out of its totals")
    errors = []
    if sim.state.errors:
        ids = ", ".join(str(i) for i, _ in sim.state.errors[:10])
        errors.append(f"{len(sim.state.errors)} particle(s) in an impossible state "
                      f"(ids {ids}{'...' if len(sim.state.errors) > 10 else ''}): "
                      f"{sim.state.errors[0][1]}")
    if not exposure > 0.0 and mass_flow_of(sim) is not None:
        warnings.append("no particle injected yet: no exposure time, so no rates")
    warnings += contact_warnings(cfg.contact)
    weights = np.asarray(sim.events.columns()["weight"], dtype=float)
    return {
        "case": cfg.name, "status": status, "package_version": __version__,
        "steps": int(sim.state.step), "time_s": float(sim.state.time),
        "wall_time_s": float(elapsed),
        "ledger_parcels": {
            "injected": led.injected, "active": led.active,
            "stalled": int(sim.stalled().sum()), "exited": led.exited,
            "exited_by_boundary": {k: int(v) for k, v in sim.state.exits.items()},
            "deposited": led.deposited, "error": led.error, "balanced": led.balanced},
        "particles_per_parcel": float(sim.plan.weight),
        "exposure": {"particles_kg": mass, "mass_flow_rate_kg_s": mass_flow_of(sim),
                     "time_s": exposure},
        "impacts": {"parcels": len(sim.events), "particles": float(weights.sum())},
        "materials": {"target": target.name, "particle": particle.name,
                      "target_density_kg_m3": density, "span_m": span},
        "headline": {"model": head, "order": list(HEADLINE_ORDER),
                     "passed_over": passed_over, **models[head], "largest_rate_at": where},
        "models": models,
        "not_applicable": {n: why for n, why in applicability(target, particle).items()
                           if why is not None},
        "walls": walls,
        "pair_contacts": _pair_contacts(sim),
        "warnings": warnings,
        "errors": errors,
    }


def _pair_contacts(sim: Simulation) -> dict | None:
    """The run's particle-particle contacts (``/pair_events``): ``contacts`` ended,
    ``sub_stepped`` of them in clusters of three or more bodies, ``dropped`` (open when a body
    left the domain), ``granular_temperature_J`` (``start``: of a filled domain at time 0,
    ``end``: of the particles in the domain, :func:`~particle_erosion.granular.
    granular_temperature`; ``None`` where not known); ``None`` with collisions off."""
    pairs = sim.stepper.pairs
    if pairs is None:
        return None
    from particle_erosion.granular import granular_temperature

    sub = pairs.table()["sub_stepped"]
    act = sim.active_indices()
    start = (granular_temperature(sim.plan.velocity, sim.p.mass)
             if sim.cfg.injection.kind == "fill" else None)
    end = granular_temperature(sim.p.v[act], sim.p.mass[act]) if act.size > 1 else None
    return {"contacts": int(sub.size), "sub_stepped": int(sub.sum()),
            "dropped": int(pairs.dropped),
            "granular_temperature_J": {"start": start, "end": end}}


def _mg(kg: float) -> str:
    return f"{kg * KG_TO_MG:.4e} mg"


def format_summary(data: dict) -> str:
    """The terminal summary (``summary.txt``) of :func:`summary_data`: the headline erosion and
    the exposure the run stands for first, then particles in and out, impacts and erosion per
    wall and side, and the warnings."""
    head, led, exp = data["headline"], data["ledger_parcels"], data["exposure"]
    mat = data["materials"]
    why = (f"; {', '.join(head['passed_over'])} not applicable to {mat['particle']} on "
           f"{mat['target']}" if head["passed_over"] else "")
    at = head["largest_rate_at"]
    filled = exp["mass_flow_rate_kg_s"] is None
    rate_line = ("no rate (a domain filled at time 0 has no inflow)" if filled
                 else "no rate (no particle injected)" if exp["time_s"] is None
                 or not exp["time_s"] > 0.0 else "no erosion" if at is None else
                 f"largest rate {head['max_erosion_rate_kg_per_m2_s']:.4e} kg/m^2/s = "
                 f"{head['max_recession_rate_mm_per_year']:.4e} mm/year of recession "
                 f"({at['wall']} {at['side']}, element {at['element']})")
    models = data["models"]
    others = ", ".join(f"{n} {_mg(models[n]['erosion_kg'])}"
                       for n in ("work", "grant-tabakoff", "grant-tabakoff-original")
                       if n in models and n != head["model"])
    lines = [f"case {data['case']}: {data['status']} after {data['steps']} steps, "
             f"t = {data['time_s']:.4e} s ({data['wall_time_s']:.1f} s wall)",
             f"erosion ({head['model']} model{why}): {_mg(head['erosion_kg'])} = "
             f"{head['erosion_kg_per_kg_particles'] * KG_TO_MG:.4e} mg per kg of particles; "
             + rate_line,
             (f"exposure: the domain filled at time 0 with {exp['particles_kg']:.4e} kg of "
              "particles (injection.kind = 'fill')" if filled else
              f"exposure: this run stands for {exp['time_s']:.4e} s of the case's "
              f"{exp['mass_flow_rate_kg_s']:g} kg/s ({exp['particles_kg']:.4e} kg of particles)"),
             f"particles: injected {led['injected']} parcels ({data['particles_per_parcel']:.4g}"
             f" particles each), in domain {led['active']} (stalled {led['stalled']}), "
             f"exited {led['exited']} (" + ", ".join(
                 f"{k} {v}" for k, v in led["exited_by_boundary"].items() if v) + "), "
             f"deposited {led['deposited']}, error {led['error']}"
             + ("" if led["balanced"] else "  LEDGER DOES NOT BALANCE"),
             f"impacts: {data['impacts']['parcels']}" + (
                 f"; on the same impacts: {others}" if others else "")
             + "; every model: particle-erosion compare RUN_DIR",
             ]
    pc = data.get("pair_contacts")
    if pc is not None:
        lines.append(f"pair contacts: {pc['contacts']} ({pc['sub_stepped']} sub-stepped in "
                     f"clusters of three or more bodies, {pc['dropped']} open when a body left "
                     "the domain); table /pair_events of run.h5")
        temp = pc.get("granular_temperature_J") or {}
        if temp.get("end") is not None:
            cooled = (f"{temp['start']:.4e} J at the start, " if temp.get("start") else "")
            ratio = (f" (T / T0 = {temp['end'] / temp['start']:.4f})" if temp.get("start")
                     else "")
            lines.append(f"granular temperature of the particles in the domain: {cooled}"
                         f"{temp['end']:.4e} J at the end{ratio}")
    if data["walls"]:
        lines.append(f"{'wall':<14}{'side':<15}{'impacts':>9}{'erosion (mg)':>15}"
                     f"{'max depth (um)':>16}{'max mm/year':>13}")
    for r in data["walls"]:
        lines.append(f"{r['wall']:<14}{r['side']:<15}{r['impacts']:>9}"
                     f"{r['erosion_kg'] * KG_TO_MG:>15.4e}{r['max_depth_m'] * 1e6:>16.4e}"
                     f"{r['max_recession_rate_mm_per_year']:>13.4e}")
    lines += [f"WARNING: {text}" for text in data["warnings"]]
    lines += [f"ERROR: {text}" for text in data["errors"]]
    return "\n".join(lines)


def summary_text(sim: Simulation, elapsed: float, status: str) -> str:
    """The terminal summary: :func:`format_summary` of :func:`summary_data`."""
    return format_summary(summary_data(sim, elapsed, status))


def _flow_bodies(sim: Simulation) -> list:
    """The closed walls of the case (the blades): the gas solver's immersed bodies."""
    return [w for w in sim.walls.primary.walls if w.closed]


def _resume_point(cfg, out: Path) -> tuple[dict, dict]:
    """The checkpoint in ``out/run.h5`` to resume ``cfg`` from, and the attributes of its
    frozen flow (``/flow``); :class:`~particle_erosion.io.checkpoint.ResumeError` if none."""
    path = out / "run.h5"
    if cfg.gas.inlet_velocity > 0.0 and cfg.gas.flow.coupling != "frozen":
        raise ckpt.ResumeError(path, f"gas.flow.coupling = {cfg.gas.flow.coupling!r}: a run "
                               "coupled to its gas flow cannot be resumed (the gas solver's "
                               "state is not checkpointed); start it again without --resume")
    snap, _ = ckpt.read_for_resume(path, cfg)
    flow_attrs: dict = {}
    if cfg.gas.inlet_velocity > 0.0:
        import h5py

        with h5py.File(path, "r") as f:
            if "flow" not in f:
                raise ckpt.ResumeError(path, "holds no gas flow (/flow) to resume in")
            flow_attrs = read_flow_group(f)[2]
    return snap, flow_attrs


def run_case(cfg, out: Path, *, base_dir: Path | None = None, max_steps: int | None = None,
             progress_factory=None, figures: bool = True, log=None,
             resume: bool = False, progress_every: int = FUSED_STEPS) -> RunOutputs:
    """Run a case and write its outputs; Ctrl-C stops it and keeps what was computed.

    ``log(line)`` receives progress lines (the gas flow's computation); default: none.
    ``progress_every``: the most steps between two updates of the progress bar (a compiled
    call of the engine ends at each update, so the default is the length of a quiet run's
    calls: the same steps, events in the same order, and no slower than a quiet run).
    ``resume``: go on from the checkpoint in ``out/run.h5`` of a run of the same case that
    stopped (:mod:`particle_erosion.io.checkpoint`; ``max_steps`` then counts the steps from
    there); the results are those of a run that never stopped. A frozen gas flow is reloaded
    from the run file; a coupled one is refused.
    """
    t0 = time.perf_counter()
    snap, saved_flow = _resume_point(cfg, out) if resume else (None, {})
    if log is not None:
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
    resumable = cfg.gas.inlet_velocity == 0.0 or cfg.gas.flow.coupling == "frozen"
    started = False

    def checkpoint(s: Simulation) -> None:
        rec = _flow_record(solver, flow_attrs) if solver is not None else None
        write_run(out / "run.h5", s, elements_of(s), "running", flow=rec,
                  element_attrs=element_attrs_of(s),
                  extra=(lambda f: ckpt.write_group(f, s.snapshot())) if resumable else None)

    try:
        if cfg.gas.inlet_velocity > 0.0:
            solver = build_solver(cfg, _flow_bodies(sim))
            flow_attrs = {"inlet_velocity": cfg.gas.inlet_velocity,
                          "coupling": cfg.gas.flow.coupling, "spinup_steps": 0,
                          "spinup_steady": False, "spinup_residual": float("nan"),
                          "cell_reynolds": float("nan"), "loaded_from": ""}
            if snap is not None:  # the frozen flow the run began in, as it was saved
                load_flow(solver, out / "run.h5", cfg.gas.inlet_velocity)
                flow_attrs = {k: saved_flow.get(k, v) for k, v in flow_attrs.items()}
                if log is not None:
                    log(f"gas flow reloaded from {out / 'run.h5'}")
            else:
                report = _prepare_flow(cfg, solver, base_dir, progress_factory)
                flow_attrs = {"inlet_velocity": cfg.gas.inlet_velocity,
                              "coupling": cfg.gas.flow.coupling, "spinup_steps": report.steps,
                              "spinup_steady": report.steady,
                              "spinup_residual": report.residual,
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
        if snap is not None:
            sim.restore(snap)
        started = True
        runner = coupled.run if coupled is not None else sim.run
        if progress_factory is None:
            runner(max_steps=max_steps, on_output=checkpoint)
        else:
            with progress_factory(sim.estimated_steps()) as bar:
                if hasattr(bar, "follow"):  # the fraction of the run done, not a step guess
                    bar.follow(sim.progress)
                if sim.state.step:  # a resumed run's bar starts where it stopped
                    bar.update(sim.state.step)
                if coupled is None:
                    runner(max_steps=max_steps, progress=bar.update, on_output=checkpoint,
                           progress_every=progress_every)
                else:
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
    if started and resumable and status != "complete":
        ckpt.add_to_file(files["hdf5"], sim.snapshot())
    if sim.tracks.on:
        files["tracks_vtp"] = vtk.write_tracks(out / "tracks.vtp", sim.track_lines())
    data = summary_data(sim, elapsed, status)
    text = format_summary(data)
    if solver is not None:
        text += "\n" + _flow_summary(solver, flow_attrs, coupled)
        data["gas"] = _flow_data(solver, flow_attrs)
    (out / "summary.txt").write_text(text + "\n")
    files["summary"] = out / "summary.txt"
    files["summary_json"] = write_json(out / "summary.json", data)
    return RunOutputs(out, files, text, status, elapsed, data["ledger_parcels"]["error"])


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


def _flow_data(solver, attrs: dict) -> dict:
    """The gas flow's part of ``summary.json``."""
    g = solver.grid
    return {"cells": [g.nx, g.ny], "cell_size_m": [g.dx, g.dy],
            "inlet_velocity_m_s": attrs["inlet_velocity"], "coupling": attrs["coupling"],
            "cell_reynolds": attrs["cell_reynolds"], "spinup_steps": attrs["spinup_steps"],
            "spinup_steady": attrs["spinup_steady"],
            "spinup_residual": attrs["spinup_residual"],
            "loaded_from": attrs.get("loaded_from") or None}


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
