"""``particle-erosion compare RUN_DIR``: every applicable erosion model on a finished run's impacts.

The run file (``RUN_DIR/run.h5``, :mod:`particle_erosion.io.hdf5`) holds every impact event;
each model of :mod:`particle_erosion.erosion.evaluate` is evaluated on them without re-running
any trajectory, for the target and particle of the run's ``[erosion]`` section (or those given
on the command line). Written into the output folder:

``compare_totals.csv``
    one row per model and per wall family and side (and ``all``): parcel impacts,
    ``impacts_left_out`` (those the model gives no finite erosion for: outside its range, not
    in its totals), ``erosion_mg``, ``erosion_mg_per_kg`` (per kg of particles injected),
    ``max_depth_um`` and, when the run's mass flow rate is known, ``max_rate_mm_per_year``
    (the deepest element's recession rate at that flow rate) and
    ``max_erosion_rate_kg_per_m2_s`` (the largest element's erosion rate, per unit area of
    the wall of depth ``erosion.span``);
``compare_elements.csv``
    per wall element: wall, side, surface distance, and ``erosion_mg_<model>``,
    ``depth_um_<model>``, ``erosion_rate_kg_per_m2_s_<model>`` and
    ``recession_rate_mm_per_year_<model>`` for each model;
``compare.json``
    what the CSV files cannot say: the case, the materials, the exposure, the models that do
    not apply and why, the headline model, and the totals (:func:`comparison_data`; what
    ``compare --json`` prints);
``compare_along_surface.png``
    erosion depth (um) of each model along the blade surfaces (mean over the rows of each blade
    family; :func:`particle_erosion.plot_run.surface_profile`);
``compare_totals.png``
    each model's total erosion per kg of particles, and its split over the walls and sides.

Inside everything is SI (kg, m, s); the files show mg, um and mm/year, named in the headers.
Each CSV file has one header line and no comment lines (``pandas.read_csv(path)`` reads it).
"""

from __future__ import annotations

import csv
import json
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from particle_erosion.erosion.catalogue import headline_model, particle_data, target_data
from particle_erosion.erosion.evaluate import applicability, check_models, evaluate_models
from particle_erosion.erosion.maps import finite_sums
from particle_erosion.erosion.materials import (
    ParticleMaterial,
    TargetMaterial,
    erosion_materials,
    particle_from,
    target_from,
)
from particle_erosion.erosion.spread import run_file_shares
from particle_erosion.errors import InputError
from particle_erosion.io.hdf5 import read_run
from particle_erosion.io.jsonout import write_json
from particle_erosion.units import (
    MG_PER_KG,
    MM_PER_M,
    SECONDS_PER_YEAR,
    UM_PER_M,
    depth_rate_mm_per_year,
)

PathLike = str | os.PathLike[str]

TOTALS_FILE = "compare_totals.csv"
ELEMENTS_FILE = "compare_elements.csv"
JSON_FILE = "compare.json"
SURFACE_FIGURE = "compare_along_surface.png"
TOTALS_FIGURE = "compare_totals.png"

ALL = "all"
"""Wall family / side label of the rows summed over every wall / side."""


@dataclass
class Comparison:
    """Every applicable model on one run's impacts (SI units).

    Attributes
    ----------
    run_file : Path
    case_name : str
    target, particle
        The materials the models were evaluated for.
    models : tuple of str
        Models evaluated, in table order.
    not_applicable : dict
        Model -> why it does not apply to this pair.
    left_out : dict
        Model -> per element, the impacts that began there for which the model gives no
        finite erosion (outside its range): left out of its totals, and counted.
    element_kg : dict
        Model -> eroded mass per wall element (kg), each impact's spread over its contact
        footprint (:mod:`particle_erosion.erosion.spread`).
    depth_m : dict
        Model -> erosion depth per element (m): mass / (target density x length x span).
    impacts : ndarray
        Parcel impacts per element.
    family, side : ndarray of str
        Blade family (wall name before ``[``) and side of each element.
    injected_mass_kg : float
        Mass of real particles injected (kg).
    mass_flow_rate : float or None
        Particle mass flow rate of the run (kg/s); None if not recorded.
    n_events : int
    span : float
        Depth of the 2D walls (m), the run's ``erosion.span``.
    """

    run_file: Path
    case_name: str
    target: TargetMaterial
    particle: ParticleMaterial
    models: tuple[str, ...]
    not_applicable: dict[str, str]
    element_kg: dict[str, np.ndarray]
    depth_m: dict[str, np.ndarray]
    left_out: dict[str, np.ndarray]
    impacts: np.ndarray
    family: np.ndarray
    side: np.ndarray
    surface_distance: np.ndarray
    length: np.ndarray
    wall_names: list[str]
    wall_index: np.ndarray
    injected_mass_kg: float
    mass_flow_rate: float | None
    n_events: int
    span: float = 1.0
    totals: list[dict] = field(default_factory=list)

    def rate_kg_per_m2_s(self, name: str) -> np.ndarray:
        """Model ``name``'s erosion rate per element (kg/m^2/s) at the run's mass flow rate
        (NaN without one): eroded mass / (length x span) / exposure."""
        exposure = self.exposure_s or math.nan
        return self.element_kg[name] / (self.length * self.span) / exposure

    @property
    def exposure_s(self) -> float | None:
        """Time (s) the run's injected mass stands for at its mass flow rate."""
        if not self.mass_flow_rate or not self.injected_mass_kg > 0.0:
            return None
        return self.injected_mass_kg / self.mass_flow_rate


def _text(v) -> str:
    return v.decode() if isinstance(v, bytes | np.bytes_) else str(v)


def run_file_of(run_dir: PathLike) -> Path:
    """``RUN_DIR/run.h5`` (or ``run_dir`` itself if it is a file), else :class:`InputError`."""
    p = Path(run_dir)
    f = p if p.is_file() else p / "run.h5"
    if not f.is_file():
        raise InputError("RUN_DIR", str(run_dir),
                         "must be a folder holding run.h5 (written by 'particle-erosion run "
                         "CASE --out RUN_DIR') or the run.h5 file")
    return f


FINISHED_STATUSES = ("complete", "stopped at max_steps")
"""Run statuses ``compare`` takes as they are: the run ended, or stopped where it was asked to
(``--max-steps``); any other (``running``, ``interrupted``, a failure) needs
``allow_incomplete``."""


def check_run_status(run_file: Path, status: str, allow_incomplete: bool) -> None:
    """Refuse a run that did not finish (see :data:`FINISHED_STATUSES`)."""
    if status not in FINISHED_STATUSES and not allow_incomplete:
        raise InputError("RUN_DIR", str(run_file),
                         f"is an incomplete run (status {status!r}): its impacts stop where "
                         "it stopped; finish the run, or pass --allow-incomplete to compare "
                         "what it has")


def compare_run(run_dir: PathLike, target: str | TargetMaterial | None = None,
                particle: str | ParticleMaterial | None = None,
                models: tuple[str, ...] | None = None, *,
                allow_incomplete: bool = False) -> Comparison:
    """Evaluate every applicable model on the impact events of a finished run.

    Parameters
    ----------
    run_dir : path-like
        Run folder (or its ``run.h5``).
    target, particle : str or material, optional
        Preset names or materials; default those of the run's ``[erosion]`` section (2024-T3
        aluminium and quartz sand if it names none).
    models : tuple of str, optional
        Models to evaluate (default all; those without constants for the pair are left out).
    allow_incomplete : bool
        Also compare a run whose status is not one of :data:`FINISHED_STATUSES`.
    """
    f = run_file_of(run_dir)
    try:
        run = read_run(f)
    except OSError as err:
        raise InputError("RUN_DIR", str(f), f"is not a readable run file ({err})") from None
    for group in ("events", "walls"):
        if group not in run:
            raise InputError("RUN_DIR", str(f), f"is not a run file (no /{group})")
    attrs = run.get("attrs", {})
    check_run_status(f, _text(attrs.get("status", "unknown")), allow_incomplete)
    cfg = json.loads(_text(attrs.get("config_json", "{}")) or "{}")
    erosion_cfg = cfg.get("erosion", {}) or {}
    run_target, run_particle = erosion_materials(erosion_cfg)
    t = target_from(target, "--target") if target is not None else run_target
    p = particle_from(particle, "--particle") if particle is not None else run_particle
    wanted = check_models(models) if models is not None else None
    ok_for = applicability(t, p)
    ev = run["events"]
    w = run["walls"]
    n_el = int(np.asarray(w["length"]).size)
    el = np.asarray(ev["element"], dtype=np.int64)
    per_event = evaluate_models(ev, t, p, wanted)
    span = float(erosion_cfg.get("span", 1.0))
    length = np.asarray(w["length"], dtype=float)
    element_kg, depth, left_out = {}, {}, {}
    shares = run_file_shares(run)
    for name, eps in per_event.items():
        element_kg[name], left_out[name] = finite_sums(el, eps, n_el, shares)
        depth[name] = element_kg[name] / (t.density * length * span)
    names = [_text(n) for n in np.atleast_1d(w["names"])]
    wall_index = np.asarray(w["wall_index"], dtype=np.int64)
    family = np.array([n.split("[", 1)[0] for n in names], dtype=object)[wall_index]
    inj = run.get("injection", {}).get("attrs", {})
    mdot = inj.get("mass_flow_rate")
    out = Comparison(
        run_file=f, case_name=_text(attrs.get("case_name", "")), target=t, particle=p,
        models=tuple(per_event),
        not_applicable={n: why for n, why in ok_for.items()
                        if why is not None and (wanted is None or n in wanted)},
        element_kg=element_kg, depth_m=depth, left_out=left_out,
        impacts=np.bincount(el, minlength=n_el), family=family,
        side=np.array([_text(s) for s in np.atleast_1d(w["side"])], dtype=object),
        surface_distance=np.asarray(w["surface_distance"], dtype=float), length=length,
        wall_names=names, wall_index=wall_index,
        injected_mass_kg=float(inj.get("injected_mass_kg", math.nan)),
        mass_flow_rate=float(mdot) if mdot is not None and float(mdot) > 0.0 else None,
        n_events=int(el.size), span=span)
    out.totals = totals_rows(out)
    return out


def _groups(c: Comparison) -> list[tuple[str, str, np.ndarray]]:
    groups = [(ALL, ALL, np.ones(c.family.size, dtype=bool))]
    for fam in dict.fromkeys(c.family):
        in_fam = c.family == fam
        for side in dict.fromkeys(c.side[in_fam]):
            groups.append((str(fam), str(side) or "-", in_fam & (c.side == side)))
    return groups


def totals_rows(c: Comparison) -> list[dict]:
    """Rows of ``compare_totals.csv`` (units in the keys)."""
    rows = []
    exposure = c.exposure_s
    per_kg = c.injected_mass_kg if c.injected_mass_kg > 0.0 else math.nan
    for name in c.models:
        for fam, side, m in _groups(c):
            kg = float(c.element_kg[name][m].sum())
            deepest = float(c.depth_m[name][m].max()) if np.any(m) else 0.0
            row = {"model": name, "wall": fam, "side": side,
                   "impacts": int(c.impacts[m].sum()),
                   "impacts_left_out": int(c.left_out[name][m].sum()),
                   "erosion_mg": kg * MG_PER_KG,
                   "erosion_mg_per_kg": kg / per_kg * MG_PER_KG,
                   "max_depth_um": deepest * UM_PER_M}
            row["max_rate_mm_per_year"] = (float(depth_rate_mm_per_year(deepest, exposure))
                                           if exposure else math.nan)
            row["max_erosion_rate_kg_per_m2_s"] = (
                float(c.rate_kg_per_m2_s(name)[m].max()) if exposure and np.any(m)
                else math.nan)
            rows.append(row)
    return rows


def write_tables(c: Comparison, out_dir: PathLike) -> dict[str, Path]:
    """Write ``compare_totals.csv`` and ``compare_elements.csv``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    path = out / TOTALS_FILE
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(c.totals[0]) if c.totals else ["model"])
        writer.writeheader()
        for row in c.totals:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v)
                             for k, v in row.items()})
    files["totals_csv"] = path
    path = out / ELEMENTS_FILE
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["element", "wall", "side", "surface_distance_mm", "length_um",
                         "impacts"] + [f"erosion_mg_{n}" for n in c.models]
                        + [f"depth_um_{n}" for n in c.models]
                        + [f"erosion_rate_kg_per_m2_s_{n}" for n in c.models]
                        + [f"recession_rate_mm_per_year_{n}" for n in c.models])
        rate = {n: c.rate_kg_per_m2_s(n) for n in c.models}
        mm_per_year = {n: rate[n] / c.target.density * SECONDS_PER_YEAR * MM_PER_M
                       for n in c.models}
        for j in range(c.family.size):
            writer.writerow([j, c.wall_names[c.wall_index[j]], c.side[j],
                             f"{c.surface_distance[j] * MM_PER_M:.6g}",
                             f"{c.length[j] * UM_PER_M:.6g}", int(c.impacts[j])]
                            + [f"{c.element_kg[n][j] * MG_PER_KG:.6g}" for n in c.models]
                            + [f"{c.depth_m[n][j] * UM_PER_M:.6g}" for n in c.models]
                            + [f"{rate[n][j]:.6g}" for n in c.models]
                            + [f"{mm_per_year[n][j]:.6g}" for n in c.models])
    files["elements_csv"] = path
    files["json"] = write_json(out / JSON_FILE, comparison_data(c))
    return files


def comparison_data(c: Comparison) -> dict:
    """The comparison as one JSON-ready dict (``compare.json``, ``compare --json``): the case,
    the materials, the exposure, which models apply (and why the others do not), the model a
    run's headline comes from, and per model the totals over all walls and per wall and side
    (the rows of ``compare_totals.csv``, in SI units)."""
    head, _ = headline_model(c.target, c.particle)
    rows = []
    for r in c.totals:
        rows.append({"model": r["model"], "wall": r["wall"], "side": r["side"],
                     "impacts": r["impacts"], "impacts_left_out": r["impacts_left_out"],
                     "erosion_kg": r["erosion_mg"] / MG_PER_KG,
                     "erosion_kg_per_kg_particles": r["erosion_mg_per_kg"] / MG_PER_KG,
                     "max_depth_m": r["max_depth_um"] / UM_PER_M,
                     "max_erosion_rate_kg_per_m2_s": r["max_erosion_rate_kg_per_m2_s"],
                     "max_recession_rate_mm_per_year": r["max_rate_mm_per_year"]})
    return {"case": c.case_name, "run_file": str(c.run_file), "parcel_impacts": c.n_events,
            "target": target_data(c.target), "particle": particle_data(c.particle),
            "span_m": c.span,
            "exposure": {"particles_kg": c.injected_mass_kg,
                         "mass_flow_rate_kg_s": c.mass_flow_rate, "time_s": c.exposure_s},
            "models": list(c.models), "not_applicable": dict(c.not_applicable),
            "headline_model": head,
            "totals": {r["model"]: r for r in rows if r["wall"] == ALL},
            "walls": [r for r in rows if r["wall"] != ALL]}


def _model_colours(models) -> dict[str, str]:
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10")
    return {n: cmap(i % 10) for i, n in enumerate(models)}


def plot_along_surface(c: Comparison, path: PathLike, bin_width: float | None = None) -> Path:
    """Erosion depth (um, log scale) of every model along each blade family's surface.

    The suction side is at positive and the pressure side at negative distance from the LE
    (the convention of :func:`particle_erosion.plot_run.plot_along_surface`); walls without
    suction/pressure sides are drawn along their own surface distance. Depths are averaged over
    bins of ``bin_width`` (default 2 % of the longest side) and over the rows of the family.
    """
    import matplotlib.pyplot as plt

    from particle_erosion.plot_run import _save, _signed_stairs, surface_profile

    families = list(dict.fromkeys(c.family)) or [""]
    top = c.surface_distance + 0.5 * c.length
    width = bin_width or (0.02 * float(top.max()) if top.size else 1e-5)
    colours = _model_colours(c.models)
    fig, axes = plt.subplots(len(families), 1, figsize=(9.5, 3.8 * len(families) + 0.8),
                             squeeze=False)
    peak = 0.0
    for ax, fam in zip(axes[:, 0], families, strict=True):
        in_fam = c.family == fam
        sides = [s for s in ("suction", "pressure") if np.any(in_fam & (c.side == s))]
        layout = [(s, 1.0 if s == "suction" else -1.0) for s in sides] or [(None, 1.0)]
        for name in c.models:
            for k, (side, sign) in enumerate(layout):
                sel = in_fam if side is None else in_fam & (c.side == side)
                rows = [np.flatnonzero(sel & (c.wall_index == wi))
                        for wi in np.unique(c.wall_index[sel])]
                rows = [r for r in rows if r.size]
                if not rows:
                    continue
                end = max(float(top[r].max()) for r in rows)
                edges = np.arange(0.0, end + width, width)
                if edges.size < 2:
                    edges = np.array([0.0, end])
                prof = [surface_profile(c.surface_distance[r], c.length[r],
                                        c.depth_m[name][r], edges) for r in rows]
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    mean = np.nanmean(np.vstack(prof), axis=0)
                x, y = _signed_stairs(edges, mean * UM_PER_M, sign)
                if np.any(np.isfinite(y)):
                    peak = max(peak, float(np.nanmax(y)))
                ax.stairs(np.where(y > 0.0, y, np.nan), x * MM_PER_M, baseline=None,
                          color=colours[name], linewidth=1.3,
                          label=name if k == 0 else None)
        if layout[0][0] is not None:
            ax.axvline(0.0, color="0.4", linewidth=0.8, linestyle=":")
            ax.set_xlabel("distance from the LE along the surface (mm): pressure side < 0 < "
                          "suction side")
        else:
            ax.set_xlabel("distance along the wall (mm)")
        ax.set_ylabel("erosion depth (um)")
        ax.set_title(f"{fam or 'walls'}: {int(c.impacts[in_fam].sum())} parcel impacts",
                     fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
    for ax in axes[:, 0]:
        if peak > 0.0:
            ax.set_yscale("log")
            ax.set_ylim(peak * 1e-5, peak * 3.0)
        else:
            ax.text(0.5, 0.5, "no erosion", transform=ax.transAxes, ha="center", va="center")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.suptitle(f"{c.case_name}: erosion depth along the surfaces, every model on the same "
                 f"{c.n_events} impacts\n({c.particle.name} on {c.target.name}; "
                 f"mean over the rows and over {width * MM_PER_M:.3g} mm of surface)",
                 fontsize=10)
    fig.tight_layout(rect=(0.0, 0.06, 1.0, 1.0))
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5), fontsize=8,
                   frameon=False)
    return _save(fig, Path(path))


def plot_totals(c: Comparison, path: PathLike) -> Path:
    """Each model's total erosion per kg of particles (mg/kg, log scale) and its split over
    the walls and sides (% of that model's total)."""
    import matplotlib.pyplot as plt

    from particle_erosion.plot_run import _save

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12.0, 0.45 * len(c.models) + 2.5))
    names = list(c.models)
    allrows = {r["model"]: r for r in c.totals if r["wall"] == ALL}
    vals = [allrows[n]["erosion_mg_per_kg"] for n in names]
    colours = _model_colours(names)
    ypos = np.arange(len(names))
    ax.barh(ypos, [v if v > 0 else np.nan for v in vals], color=[colours[n] for n in names])
    for y, v in zip(ypos, vals, strict=True):
        if v > 0:
            ax.text(v, y, f" {v:.3g}", va="center", fontsize=8)
    ax.set_yticks(ypos, names)
    ax.invert_yaxis()
    if any(v > 0 for v in vals):
        from matplotlib.ticker import NullFormatter

        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
    else:
        ax.text(0.5, 0.5, "no erosion", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlabel("erosion per kg of particles injected (mg/kg)")
    ax.grid(True, axis="x", which="both", alpha=0.3)
    groups = [(f, s) for f, s, _m in _groups(c)[1:]]
    cmap = plt.get_cmap("tab20")
    left = np.zeros(len(names))
    for k, (fam, side) in enumerate(groups):
        share = []
        for n in names:
            tot = allrows[n]["erosion_mg"]
            row = next(r for r in c.totals if r["model"] == n and r["wall"] == fam
                       and r["side"] == side)
            share.append(100.0 * row["erosion_mg"] / tot if tot > 0 else 0.0)
        ax2.barh(ypos, share, left=left, color=cmap(k % 20), label=f"{fam} {side}")
        left += np.asarray(share)
    ax2.set_yticks(ypos, names)
    ax2.invert_yaxis()
    ax2.set_xlim(0.0, 100.0)
    ax2.set_xlabel("share of the model's erosion (%)")
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=4)
    missing = "; ".join(f"{n}: {why}" for n, why in c.not_applicable.items())
    fig.suptitle(f"{c.case_name}: total erosion by model ({c.particle.name} on "
                 f"{c.target.name}, {c.injected_mass_kg:.3g} kg of particles)"
                 + (f"\nnot applicable: {missing}" if missing else ""), fontsize=9)
    fig.tight_layout()
    return _save(fig, Path(path))


def write_comparison(c: Comparison, out_dir: PathLike, figures: bool = True) -> dict[str, Path]:
    """Tables and (optionally) figures of a comparison into ``out_dir``."""
    files = write_tables(c, out_dir)
    if figures:
        out = Path(out_dir)
        files["surface_png"] = plot_along_surface(c, out / SURFACE_FIGURE)
        files["totals_png"] = plot_totals(c, out / TOTALS_FIGURE)
    return files


def summary_text(c: Comparison) -> str:
    """The terminal summary: one line per model, totals over all walls."""
    lines = [f"case {c.case_name}: {c.n_events} parcel impacts, {c.particle.name} on "
             f"{c.target.name}, {c.injected_mass_kg:.4g} kg of particles injected"
             + (f" ({c.exposure_s:.4g} s at {c.mass_flow_rate:g} kg/s)" if c.exposure_s
                else ""),
             f"{'model':<25}{'erosion_mg':>13}{'erosion_mg_per_kg':>19}{'max_depth_um':>14}"
             + (f"{'max_rate_mm_per_year':>22}" if c.exposure_s else "")]
    for r in c.totals:
        if r["wall"] != ALL:
            continue
        lines.append(f"{r['model']:<25}{r['erosion_mg']:>13.4e}{r['erosion_mg_per_kg']:>19.4e}"
                     f"{r['max_depth_um']:>14.4e}"
                     + (f"{r['max_rate_mm_per_year']:>22.4e}" if c.exposure_s else ""))
    for name, why in c.not_applicable.items():
        lines.append(f"{name:<25}not applicable: {why}")
    for name, per_element in c.left_out.items():
        if per_element.sum():
            lines.append(f"{name:<25}{int(per_element.sum())} of {c.n_events} impacts left out "
                         "of its totals: no finite erosion (outside the model's range)")
    return "\n".join(lines)
