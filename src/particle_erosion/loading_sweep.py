"""``particle-erosion loading-sweep``: a particle jet's erosion per kg of particles against
its loading, with particle-particle collisions off and on (the shielding effect).

The driver holds no physics: for each loading (the jet's area fraction, below) and each
collisions setting it builds the case (``dense_jet`` by default) with the mass flow rate of
that loading and ``collisions.enabled`` set, runs it through :func:`particle_erosion.api.
run_case` and collects, from the run's tables, the eroded mass per kg of particles injected
and per kg of the particles that reached the wall, the wall impacts and the pair contacts.
Every case is validated before the first run: a setting the engine refuses (collisions with
walls before the engine has them, a parcel weight other than one) stops the sweep with one
line before anything runs.

**Loading.** The jet's area fraction ``phi``: the fraction of the jet's plane the particles
(disks in the 2D engine, the bodies of its pair contacts) cover. ``N = mdot / m_p`` real
particles per second (``m_p = rho pi E[d^3] / 6``, ``mdot`` per ``erosion.span`` of depth)
sweep the area ``w U_n`` per second (``w`` the injector's width, ``U_n`` the injection
velocity across the injector line), so

    phi = N (pi E[d^2] / 4) / (w U_n),   mdot = phi rho w U_n (2 E[d^3]) / (3 E[d^2]),

``mdot = (2/3) phi rho d w U_n`` for one diameter ``d`` (:func:`mass_flow_rate_for_loading`,
:func:`jet_loading`). Each run injects the case's ``injection.parcels`` particles, so a
dilute run lasts longer in simulated time than a dense one; the jet reaches its steady state
when its duration is long against the flight to the wall and back.

Written into the output folder:

``loading_sweep.csv``
    one row per run (loading, collisions, mass flow rate, erosion per kg, counts);
``loading_sweep.json``
    the same rows and the case (:func:`sweep_data`; what ``loading-sweep --json`` prints);
``loading_sweep.png``
    erosion per kg of particles against loading (log x), a curve for collisions off and one
    for on, and below the wall impacts and pair contacts per particle;
``runs/<loading>_<off|on>/``
    each run's own outputs (``run.h5``, ``summary.json``, ...).
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from particle_erosion.config import (
    CaseConfig,
    ConstantDiameter,
    injector_direction,
    load_run_config,
)
from particle_erosion.errors import InputError
from particle_erosion.io.jsonout import write_json
from particle_erosion.units import MG_PER_KG

PathLike = str | os.PathLike[str]

DEFAULT_CASE = "dense_jet"
DEFAULT_LOADINGS = (1e-3, 3e-3, 1e-2, 3e-2, 7e-2)
"""Area fractions of the default sweep: dilute to dense."""

MAX_LOADING = 0.5
"""Largest area fraction a sweep accepts (1): well below the random close packing of disks
(about 0.82); the injector places the particles at random along its line, so a denser jet
would start with many of them overlapping."""

COLLISION_SETTINGS = ("off", "on")
"""Values of ``--collisions``."""

RING_OVERLAP_FACTOR = 2.0
"""The figure rings a run whose largest pair overlap exceeds this many times the case's
overlap limit (``collisions.max_overlap_fraction`` of the diameter), or with particles in
error: its contacts are not what the model says (1)."""

CSV_FILE = "loading_sweep.csv"
JSON_FILE = "loading_sweep.json"
FIGURE_FILE = "loading_sweep.png"
RUNS_FOLDER = "runs"


def _mean_square_and_cube(cfg: CaseConfig) -> tuple[float, float]:
    dist = cfg.particles.diameter
    if not isinstance(dist, ConstantDiameter):
        raise InputError("particles.diameter", dist.distribution,
                         "the loading sweep takes one diameter (distribution = 'constant')")
    return dist.value**2, dist.value**3


def _swept_area_rate(cfg: CaseConfig) -> float:
    """``w U_n`` (m^2/s): the jet's area swept per second."""
    inj = cfg.injection
    ax, ay = injector_direction(inj)
    vx, vy = inj.velocity
    u_n = abs(vx * ay - vy * ax)
    if u_n <= 0.0:
        raise InputError("injection.velocity", list(inj.velocity),
                         "the loading sweep needs a velocity across the injector line")
    return inj.width * u_n


def mass_flow_rate_for_loading(phi: float, cfg: CaseConfig) -> float:
    """Mass flow rate (kg/s per ``erosion.span``) of the case's jet at area fraction ``phi``:
    ``phi rho w U_n 2 E[d^3] / (3 E[d^2])``."""
    d2, d3 = _mean_square_and_cube(cfg)
    return phi * cfg.particles.density * _swept_area_rate(cfg) * 2.0 * d3 / (3.0 * d2)


def jet_loading(cfg: CaseConfig) -> float:
    """Area fraction ``phi`` (1) of the case's jet: the inverse of
    :func:`mass_flow_rate_for_loading`."""
    return cfg.injection.mass_flow_rate / mass_flow_rate_for_loading(1.0, cfg)


def overlap_free_loading(cfg: CaseConfig) -> float:
    """Largest area fraction (1) at which the case's injector starts no particle overlapping
    another: ``pi d / (4 w)``.

    The injector places the particles at evenly spaced times ``1 / N`` at random points of
    its line; two particles ``k / N`` apart are at least ``U_n k / N`` apart across the line,
    which is at least ``d`` for every ``k`` when ``phi = N (pi d^2 / 4) / (w U_n)`` is at most
    ``pi d / (4 w)``. Above it consecutive particles may enter overlapping, a state a
    soft-sphere contact does not start from.
    """
    d2, _ = _mean_square_and_cube(cfg)
    return math.pi * math.sqrt(d2) / (4.0 * cfg.injection.width)


def parse_loadings(text: str, field: str = "--loadings") -> tuple[float, ...]:
    """Loadings from a comma list ``'0.001,0.01,0.1'``, each in ``(0, MAX_LOADING]``."""
    allowed = (f"a comma list of area fractions in (0, {MAX_LOADING:g}], e.g. "
               "0.001,0.01,0.1")
    out = []
    for part in text.split(","):
        try:
            phi = float(part)
        except ValueError:
            raise InputError(field, text, allowed) from None
        if not math.isfinite(phi) or not 0.0 < phi <= MAX_LOADING:
            raise InputError(field, text, allowed)
        out.append(phi)
    if len(set(out)) != len(out):
        raise InputError(field, text, "each loading once: " + allowed)
    return tuple(sorted(out))


def parse_collisions(text: str, field: str = "--collisions") -> tuple[str, ...]:
    """``'off,on'``, ``'off'`` or ``'on'``: the collisions settings to run."""
    names = tuple(p.strip() for p in text.split(","))
    if not names or any(n not in COLLISION_SETTINGS for n in names) or (
            len(set(names)) != len(names)):
        raise InputError(field, text, "a comma list of off and on, each once (off,on)")
    return names


@dataclass(frozen=True)
class SweepRun:
    """One run of the sweep (SI units; counts are real particles)."""

    loading: float
    collisions: str
    mass_flow_rate_kg_s: float
    parcels: int
    particles_injected: float
    """Real particles injected (``parcels`` times the particles per parcel)."""
    status: str
    particles_kg: float
    """Mass of the particles injected."""
    reached_wall_kg: float
    """Mass of the particles that hit the wall at least once."""
    erosion_kg: float
    """Mass eroded from the walls (the work model)."""
    erosion_per_kg_injected: float
    erosion_per_kg_reached: float
    wall_impacts: float
    """Wall impacts of real particles (each parcel's impacts times its weight)."""
    particles_reached_wall: float
    mean_first_impact_speed_m_s: float
    """Mean speed of each particle's first wall impact."""
    pair_contacts: int
    pair_late_onsets: int
    """Pair contacts the engine found already overlapping (opened late)."""
    pair_near_wall: int
    """Binary pair contacts whose bodies could reach a wall before they end."""
    max_pair_overlap_m: float
    """Largest overlap of a pair contact (0 without any)."""
    wall_impacts_e_n_above_1: int
    """Wall impacts that left faster along their normal than they came (``e_n > 1``: a body
    pushed off the wall by another, or energy the numerics made)."""
    exited_left: int
    exited_right: int
    exited_bottom: int
    exited_top: int
    """Particles that left by each side of the domain (``dense_jet``: ``right`` lies behind
    the plate, which no particle should reach)."""
    particles_in_error: int
    simulated_time_s: float
    elapsed_s: float
    folder: str

    @property
    def wall_impacts_per_particle(self) -> float:
        return self.wall_impacts / self.particles_injected

    @property
    def pair_contacts_per_particle(self) -> float:
        return self.pair_contacts / self.particles_injected


@dataclass(frozen=True)
class LoadingSweep:
    """All runs of a sweep, in loading order, collisions off before on."""

    case: str
    diameter_m: float
    speed_m_s: float
    jet_width_m: float
    runs: tuple[SweepRun, ...]
    interrupted: bool = False
    """Ctrl-C stopped the sweep: ``runs`` holds the runs done, the last one stopped."""
    pair_overlap_limit_m: float = math.inf
    """The case's pair overlap limit (m): ``collisions.max_overlap_fraction`` of the diameter."""

    def curve(self, collisions: str, attr: str) -> tuple[np.ndarray, np.ndarray]:
        """``(loadings, values)`` of one collisions setting, its complete runs."""
        rows = [r for r in self.runs if r.collisions == collisions and r.status == "complete"]
        return (np.array([r.loading for r in rows]),
                np.array([float(getattr(r, attr)) for r in rows]))


def _overrides(cfg: CaseConfig, phi: float, collisions: str) -> list[str]:
    return [f"injection.mass_flow_rate={mass_flow_rate_for_loading(phi, cfg)!r}",
            f"collisions.enabled={'true' if collisions == 'on' else 'false'}"]


def _folder_name(phi: float, collisions: str) -> str:
    return f"phi_{phi:.6g}_{collisions}"


def plan_sweep(case: str, loadings: Sequence[float], collisions: Sequence[str],
               overrides: Sequence[str] = ()) -> list[tuple[float, str, list[str]]]:
    """Every run's ``(loading, collisions, overrides)``, each case validated first.

    Raises
    ------
    InputError
        The first case that is not allowed, with the setting that made it
        (``--collisions on``, a loading) and the case's own one-line reason; a loading above
        :func:`overlap_free_loading` with collisions on.
    """
    base, _ = load_run_config(case, list(overrides))
    plan = []
    limit = overlap_free_loading(base)
    dense = [phi for phi in loadings if phi > limit]
    if "on" in collisions and dense:
        raise InputError("--loadings", dense[0], (
            f"with --collisions on at most {limit:.4g}, pi d / (4 w) of this jet "
            f"(d = {math.sqrt(_mean_square_and_cube(base)[0]):g} m, "
            f"injection.width = {base.injection.width:g} m): denser, the injector "
            "starts particles overlapping; a narrower jet allows more"))
    for setting in collisions:
        for phi in loadings:
            items = [*overrides, *_overrides(base, phi, setting)]
            try:
                load_run_config(case, items)
            except InputError as err:
                raise InputError("--collisions", setting, f"case {case!r} at loading {phi:g} "
                                 f"is refused: {err}") from None
            plan.append((phi, setting, items))
    return sorted(plan, key=lambda p: (p[0], COLLISION_SETTINGS.index(p[1])))


def _summary(result) -> dict:
    return json.loads(Path(result.files["summary_json"]).read_text())


def _pair_counts(result) -> dict:
    """The engine's counts of approximate pair contacts (attributes of ``/pair_events``)."""
    import h5py

    with h5py.File(result.files["hdf5"], "r") as f:
        attrs = f["pair_events"].attrs if "pair_events" in f else {}
        return {f"pair_{k}": int(attrs.get(k, 0)) for k in ("late_onsets", "near_wall")}


def _collect(phi: float, setting: str, result) -> SweepRun:
    summary = _summary(result)
    ev = result.events
    particle = np.asarray(ev["particle"])
    weight = np.asarray(ev["weight"])
    mass = np.asarray(ev["mass"])
    first = np.unique(particle, return_index=True)[1]
    reached_kg = float(np.sum(mass[first] * weight[first]))
    erosion = float(np.sum(result.elements["erosion_kg"]))
    injected_kg = float(summary["exposure"]["particles_kg"])
    speed = np.asarray(ev["speed"])[first]
    pairs = result.pair_events.get("particle_a")
    overlaps = result.pair_events.get("max_overlap", np.zeros(0))
    e_n = np.asarray(ev["e_n"])
    return SweepRun(
        loading=phi, collisions=setting,
        mass_flow_rate_kg_s=result.config.injection.mass_flow_rate,
        parcels=result.config.injection.parcels,
        particles_injected=result.config.injection.parcels * summary["particles_per_parcel"],
        status=result.status,
        particles_kg=injected_kg, reached_wall_kg=reached_kg, erosion_kg=erosion,
        erosion_per_kg_injected=erosion / injected_kg,
        erosion_per_kg_reached=erosion / reached_kg if reached_kg > 0.0 else math.nan,
        wall_impacts=float(np.sum(weight)), particles_reached_wall=float(np.sum(weight[first])),
        mean_first_impact_speed_m_s=float(np.mean(speed)) if speed.size else math.nan,
        pair_contacts=0 if pairs is None else int(len(pairs)), **_pair_counts(result),
        max_pair_overlap_m=float(np.max(overlaps)) if len(overlaps) else 0.0,
        wall_impacts_e_n_above_1=int(np.sum(e_n > 1.0)),
        **{f"exited_{side}": int(n)
           for side, n in summary["ledger_parcels"]["exited_by_boundary"].items()},
        particles_in_error=int(summary["ledger_parcels"]["error"]),
        simulated_time_s=float(summary["time_s"]), elapsed_s=result.elapsed_s,
        folder=str(result.folder))


def run_loading_sweep(case: str = DEFAULT_CASE, loadings: Sequence[float] = DEFAULT_LOADINGS,
                      collisions: Sequence[str] = COLLISION_SETTINGS,
                      overrides: Sequence[str] = (), out: PathLike = "loading_sweep_out",
                      echo: Callable[[str], None] | None = None) -> LoadingSweep:
    """Run the case at each loading with each collisions setting (``'off'``, ``'on'``).

    Parameters
    ----------
    case : str
        A built-in case name or a ``.toml`` path; its jet is the injector.
    loadings : sequence of float
        Area fractions of the jet (1), each in ``(0, MAX_LOADING]``.
    collisions : sequence of str
        ``'off'`` and/or ``'on'``.
    overrides : sequence of str
        ``--set`` items applied to every run (e.g. ``'injection.parcels=200'``).
    out : path-like
        Folder; each run's outputs go into ``out/runs/<loading>_<setting>/``.
    echo : callable, optional
        Receives a progress line before and after each run.

    Returns
    -------
    LoadingSweep
        Ctrl-C during a run stops the sweep after it (``interrupted``).
    """
    from particle_erosion.api import run_case

    plan = plan_sweep(case, loadings, collisions, overrides)
    base, _ = load_run_config(case, list(overrides))
    runs = []
    for k, (phi, setting, items) in enumerate(plan, start=1):
        folder = Path(out) / RUNS_FOLDER / _folder_name(phi, setting)
        if echo is not None:
            echo(f"[{k}/{len(plan)}] loading {phi:g}, collisions {setting}: "
                 f"{base.injection.parcels} particles ...")
        result = run_case(case, items, out=folder, figures=False)
        row = _collect(phi, setting, result)
        runs.append(row)
        if echo is not None:
            echo(f"[{k}/{len(plan)}] loading {phi:g}, collisions {setting}: {row.status}, "
                 f"{row.erosion_per_kg_injected * MG_PER_KG:.4g} mg/kg, "
                 f"{row.pair_contacts} pair contacts, {row.elapsed_s:.1f} s")
        if row.status == "interrupted":
            break
    d2, _ = _mean_square_and_cube(base)
    return LoadingSweep(case=base.name, diameter_m=math.sqrt(d2),
                        speed_m_s=float(math.hypot(*base.injection.velocity)),
                        jet_width_m=base.injection.width, runs=tuple(runs),
                        interrupted=bool(runs) and runs[-1].status == "interrupted",
                        pair_overlap_limit_m=base.collisions.max_overlap_fraction
                        * math.sqrt(d2))


CSV_COLUMNS = ("loading", "collisions", "mass_flow_rate_kg_s", "parcels", "particles_injected",
               "status",
               "particles_kg", "reached_wall_kg", "erosion_kg", "erosion_per_kg_injected",
               "erosion_per_kg_reached", "wall_impacts", "wall_impacts_per_particle",
               "particles_reached_wall", "mean_first_impact_speed_m_s", "pair_contacts",
               "pair_contacts_per_particle", "pair_late_onsets", "pair_near_wall",
               "max_pair_overlap_m", "wall_impacts_e_n_above_1",
               "exited_left", "exited_right", "exited_bottom", "exited_top",
               "particles_in_error", "simulated_time_s", "elapsed_s")
"""Columns of ``loading_sweep.csv`` (SI units; erosion per kg in kg/kg)."""


def _row(r: SweepRun) -> dict:
    d = asdict(r)
    d["wall_impacts_per_particle"] = r.wall_impacts_per_particle
    d["pair_contacts_per_particle"] = r.pair_contacts_per_particle
    return d


def write_csv(res: LoadingSweep, path: PathLike) -> Path:
    """``loading_sweep.csv``: one header line, one row per run."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for r in res.runs:
            d = _row(r)
            w.writerow([f"{d[c]:.6g}" if isinstance(d[c], float) else d[c]
                        for c in CSV_COLUMNS])
    return path


def sweep_data(res: LoadingSweep) -> dict:
    """The sweep as one JSON-ready dict (SI units in the keys)."""
    return {"case": res.case, "diameter_m": res.diameter_m, "speed_m_s": res.speed_m_s,
            "jet_width_m": res.jet_width_m, "interrupted": res.interrupted,
            "pair_overlap_limit_m": (res.pair_overlap_limit_m
                                     if math.isfinite(res.pair_overlap_limit_m) else None),
            "loading": "area fraction of the jet: 3 mdot / (2 rho d w U)",
            "runs": [_row(r) for r in res.runs]}


def ringed(res: LoadingSweep, collisions: str) -> np.ndarray:
    """Which complete runs of one collisions setting (in :meth:`LoadingSweep.curve`'s order)
    the figure rings: a largest pair overlap above :data:`RING_OVERLAP_FACTOR` times the
    case's limit, or particles in error."""
    _, overlap = res.curve(collisions, "max_pair_overlap_m")
    _, bad = res.curve(collisions, "particles_in_error")
    return (overlap > RING_OVERLAP_FACTOR * res.pair_overlap_limit_m) | (bad > 0)


def plot_loading_sweep(res: LoadingSweep, path: PathLike) -> Path:
    """Erosion per kg of particles injected against loading (log x), collisions off and on;
    below, the wall impacts and the pair contacts per particle."""
    import matplotlib.pyplot as plt

    from particle_erosion.plot_run import _save

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 7.2), sharex=True)
    styles = {"off": {"color": "tab:blue", "marker": "o"},
              "on": {"color": "tab:red", "marker": "s"}}
    for setting in COLLISION_SETTINGS:
        phi, e = res.curve(setting, "erosion_per_kg_injected")
        if phi.size == 0:
            continue
        top.plot(phi, e * MG_PER_KG, label=f"collisions {setting}", **styles[setting])
        flagged = ringed(res, setting)
        if np.any(flagged):
            top.plot(phi[flagged], e[flagged] * MG_PER_KG, linestyle="none", marker="o",
                     markersize=13, markerfacecolor="none", markeredgecolor="black",
                     label=f"pair overlap > {RING_OVERLAP_FACTOR:g} x the limit")
        phi, n = res.curve(setting, "wall_impacts_per_particle")
        bottom.plot(phi, n, label=f"wall impacts, collisions {setting}", **styles[setting])
        if setting == "on":
            phi, p = res.curve(setting, "pair_contacts_per_particle")
            bottom.plot(phi, p, label="pair contacts, collisions on", linestyle="--",
                        color="tab:red", marker="^")
    top.set_ylabel("erosion per kg of particles (mg/kg)")
    top.set_ylim(bottom=0.0)
    bottom.set_ylabel("per particle injected")
    bottom.set_xlabel("jet loading: area fraction of the particles")
    for ax in (top, bottom):
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=9)
    top.set_title(f"{res.case}: {res.diameter_m * 1e6:g} um at {res.speed_m_s:g} m/s, jet "
                  f"{res.jet_width_m * 1e3:g} mm wide", fontsize=10)
    fig.tight_layout()
    return _save(fig, Path(path))


def write_sweep(res: LoadingSweep, out_dir: PathLike, figures: bool = True
                ) -> dict[str, Path]:
    """``loading_sweep.csv``, ``.json`` and (optionally) ``.png`` into ``out_dir``."""
    out = Path(out_dir)
    files = {"csv": write_csv(res, out / CSV_FILE),
             "json": write_json(out / JSON_FILE, sweep_data(res))}
    if figures:
        files["png"] = plot_loading_sweep(res, out / FIGURE_FILE)
    return files


def summary_text(res: LoadingSweep) -> str:
    """One line per run: loading, collisions, erosion per kg, counts per particle."""
    lines = [f"{res.case}: {res.diameter_m * 1e6:g} um at {res.speed_m_s:g} m/s, jet "
             f"{res.jet_width_m * 1e3:g} mm",
             f"{'loading':>9} {'collisions':>10} {'mg/kg injected':>15} {'mg/kg reached':>14} "
             f"{'impacts/particle':>17} {'pairs/particle':>15} {'status':>9}"]
    for r in res.runs:
        lines.append(f"{r.loading:>9g} {r.collisions:>10} "
                     f"{r.erosion_per_kg_injected * MG_PER_KG:>15.4g} "
                     f"{r.erosion_per_kg_reached * MG_PER_KG:>14.4g} "
                     f"{r.wall_impacts_per_particle:>17.3f} "
                     f"{r.pair_contacts_per_particle:>15.3f} {r.status:>9}")
    return "\n".join(lines)
