"""``particle-erosion sweep``: every erosion model on a flat plate, against impact angle and speed.

For each impact speed and angle one particle strikes a flat plate in vacuum
(:func:`particle_erosion.impact.simulate_impact`: the paper's Fig. 3 set-up, exact integrator,
Miranda-Palmore closure, the chosen restitution targets). Its impact event (speed, angle, mass,
diameter, the works of the contact forces and the work model's erosion) is handed to
:func:`particle_erosion.erosion.evaluate.evaluate_models`, so the sweep evaluates every model
exactly as ``compare`` does on a run's events. Results are erosion per kg of particles.

Written into the output folder:

``sweep.csv``
    ``model, speed_m_s, angle_deg, erosion_mg_per_kg, normalised`` (``normalised``: divided by
    the model's largest value at that speed, so the curves compare in shape);
``sweep.png``
    one column per speed: absolute (mg/kg, log scale) above, normalised below, every model on
    the same axes;
``sweep.json``
    the materials, the diameter, the restitution, the models that do not apply and why, and
    every model's erosion per kg of particles (:func:`sweep_data`; what ``sweep --json``
    prints).

``sweep.csv`` has one header line and no comment lines (``pandas.read_csv(path)`` reads it).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from particle_erosion.contact.model import ContactModel
from particle_erosion.erosion.catalogue import particle_data, target_data
from particle_erosion.erosion.evaluate import applicability, check_models, evaluate_models
from particle_erosion.erosion.materials import (
    ParticleMaterial,
    TargetMaterial,
    particle_from,
    target_from,
)
from particle_erosion.erosion.work_model import work_erosion
from particle_erosion.errors import InputError
from particle_erosion.impact import ImpactSetup, simulate_impact
from particle_erosion.io.jsonout import write_json
from particle_erosion.particles import Particle
from particle_erosion.restitution import RestitutionModel, parse_restitution
from particle_erosion.units import MG_PER_KG

PathLike = str | os.PathLike[str]

CSV_FILE = "sweep.csv"
FIGURE_FILE = "sweep.png"
JSON_FILE = "sweep.json"

DEFAULT_DIAMETER = 40e-6
"""m: the cascade's particle (the paper's Section IX); only Oka's model depends on it."""

RANGE_HELP = "START:STOP:STEP (inclusive) or a comma list"

MAX_RANGE_VALUES = 1000
"""Most values one range of a sweep may hold (each angle and speed pair is a simulated
impact: 1000 angles at 3 speeds took 43 s on 2 busy cores); counted before the values are
made."""

MAX_SWEEP_IMPACTS = 20_000
"""Most angle and speed pairs (each a simulated impact, a few ms each) one sweep may hold:
each range is capped by :data:`MAX_RANGE_VALUES`, and this caps their product (1000 angles at
1000 speeds would run for most of an hour before writing anything)."""


def parse_range(text: str, field: str, low: float, high: float, unit: str,
                low_open: bool = True) -> np.ndarray:
    """Values from ``'START:STOP:STEP'`` (STOP included when on the grid) or ``'A,B,C'``.

    Every value must lie in ``(low, high]`` (``[low, high]`` without ``low_open``).
    """
    spec = text.strip()
    allowed = (f"must be {RANGE_HELP} of numbers in {'(' if low_open else '['}{low:g}, "
               f"{high:g}] {unit}")
    try:
        if ":" in spec:
            parts = [float(p) for p in spec.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not (step > 0.0 and stop >= start) or not all(map(math.isfinite, parts)):
                raise InputError(field, text, allowed + " with STEP > 0 and STOP >= START")
            steps = (stop - start) / step   # a float: inf for a step that underflows
            if not math.isfinite(steps) or math.floor(steps + 1e-9) + 1 > MAX_RANGE_VALUES:
                raise InputError(field, text, f"holds {steps + 1:.4g} values, more than the "
                                 f"{MAX_RANGE_VALUES} a sweep allows: use a larger STEP")
            values = start + step * np.arange(math.floor(steps + 1e-9) + 1)
        else:
            values = np.array([float(p) for p in spec.split(",") if p.strip()], dtype=float)
            if values.size == 0:
                raise ValueError
            if values.size > MAX_RANGE_VALUES:
                raise InputError(field, f"{values.size} values", f"a sweep allows at most "
                                 f"{MAX_RANGE_VALUES} per range")
    except InputError:
        raise
    except ValueError:
        raise InputError(field, text, allowed) from None
    below = values <= low if low_open else values < low
    if np.any(~np.isfinite(values) | below | (values > high)):
        raise InputError(field, text, allowed)
    return values


@dataclass
class SweepResult:
    """Erosion per kg of particles (kg/kg) on a flat plate.

    Attributes
    ----------
    angles_deg, speeds : ndarray
        Impact angles (deg) and speeds (m/s) asked for.
    erosion : dict
        Model -> array (n_speeds, n_angles) of kg of target per kg of particles (NaN where the
        model's range ends, e.g. Grant & Tabakoff above 190.5 m/s normal speed).
    not_applicable : dict
        Model -> why it does not apply to the pair.
    target, particle, diameter, restitution
        What was swept.
    """

    angles_deg: np.ndarray
    speeds: np.ndarray
    erosion: dict[str, np.ndarray]
    not_applicable: dict[str, str]
    target: TargetMaterial
    particle: ParticleMaterial
    diameter: float
    restitution: str

    def normalised(self, name: str) -> np.ndarray:
        """``erosion[name]`` divided by its largest value at each speed (NaN if that is 0)."""
        e = self.erosion[name]
        with np.errstate(invalid="ignore", divide="ignore"):
            top = np.nanmax(np.where(np.isfinite(e), e, -np.inf), axis=1, keepdims=True)
            return np.where(top > 0.0, e / np.where(top > 0.0, top, 1.0), np.nan)


def _events(results: list, speeds: np.ndarray, angles: np.ndarray) -> dict:
    """The event columns :func:`evaluate_models` reads, one row per simulated impact."""
    ev = {k: [] for k in ("speed", "angle", "mass", "diameter", "weight", "erosion",
                          "work_tangential")}
    for r in results:
        e = r.event
        try:
            eps = work_erosion(e, r.setup.erosion_form)
        except InputError:     # beyond Grant & Tabakoff's range
            eps = math.nan
        for k, v in (("speed", e.impact_speed), ("angle", e.impact_angle), ("mass", e.mass),
                     ("diameter", e.diameter), ("weight", 1.0), ("erosion", eps),
                     ("work_tangential", e.work_tangential)):
            ev[k].append(v)
    return {k: np.asarray(v, dtype=float) for k, v in ev.items()}


def run_sweep(angles_deg, speeds, target: str | TargetMaterial | None = None,
              particle: str | ParticleMaterial | None = None,
              diameter: float = DEFAULT_DIAMETER,
              restitution: str | RestitutionModel = "grant-tabakoff",
              models: tuple[str, ...] | None = None) -> SweepResult:
    """Every applicable model's erosion per kg of particles on a flat plate.

    Parameters
    ----------
    angles_deg : array_like
        Impact angles (deg), in (0, 90].
    speeds : array_like
        Impact speeds (m/s), > 0.
    target, particle : str or material, optional
        Presets or materials (default 2024-T3 aluminium and quartz sand).
    diameter : float
        Particle diameter (m).
    restitution : str or model
        Restitution targets of the simulated impacts (default Grant & Tabakoff's).
    models : tuple of str, optional
        Models to sweep (default all applicable).
    """
    t = target_from(target, "--target")
    p = particle_from(particle, "--particle")
    wanted = check_models(models) if models is not None else None
    rest = parse_restitution(restitution, "--restitution")
    angles = np.asarray(angles_deg, dtype=float)
    v = np.asarray(speeds, dtype=float)
    if angles.size * v.size > MAX_SWEEP_IMPACTS:
        raise InputError("--angles x --speeds", f"{angles.size} x {v.size} impacts",
                         f"a sweep allows at most {MAX_SWEEP_IMPACTS} (angles times speeds): "
                         "use fewer angles or speeds")
    model = ContactModel(restitution=rest)
    part = Particle(diameter, p.density)
    results = [simulate_impact(ImpactSetup(particle=part, speed=float(s), angle_deg=float(a),
                                           model=model))
               for s in v for a in angles]
    per_event = evaluate_models(_events(results, v, angles), t, p, wanted)
    mass = part.mass
    erosion = {n: (e / mass).reshape(v.size, angles.size) for n, e in per_event.items()}
    ok_for = applicability(t, p)
    return SweepResult(angles, v, erosion,
                       {n: why for n, why in ok_for.items()
                        if why is not None and (wanted is None or n in wanted)},
                       t, p, float(diameter), rest.describe())


def write_csv(res: SweepResult, path: PathLike) -> Path:
    """``sweep.csv``: one row per model, speed and angle."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "speed_m_s", "angle_deg", "erosion_mg_per_kg", "normalised"])
        for name, e in res.erosion.items():
            norm = res.normalised(name)
            for i, s in enumerate(res.speeds):
                for j, a in enumerate(res.angles_deg):
                    w.writerow([name, f"{s:g}", f"{a:g}", f"{e[i, j] * MG_PER_KG:.6g}",
                                f"{norm[i, j]:.6g}"])
    return path


def plot_sweep(res: SweepResult, path: PathLike) -> Path:
    """One figure: a column per speed, absolute erosion (mg/kg, log) above and each model
    normalised by its maximum at that speed below."""
    import matplotlib.pyplot as plt

    from particle_erosion.plot_run import _save

    n = res.speeds.size
    fig, axes = plt.subplots(2, n, figsize=(4.6 * n + 0.6, 8.4), squeeze=False,
                             sharex=True)
    cmap = plt.get_cmap("tab10")
    styles = ("-", "--", "-.", ":")
    for k, name in enumerate(res.erosion):
        style = {"color": cmap(k % 10), "linestyle": styles[(k // 10) % 4], "linewidth": 1.6,
                 "marker": "o", "markersize": 2.5}
        if name == "work":   # on top of Grant & Tabakoff's curve, which it reproduces
            style.update(linestyle="--", marker="x", markersize=6, linewidth=1.2, zorder=5)
        norm = res.normalised(name)
        for i in range(n):
            e = res.erosion[name][i] * MG_PER_KG
            axes[0, i].plot(res.angles_deg, np.where(e > 0.0, e, np.nan), label=name, **style)
            axes[1, i].plot(res.angles_deg, norm[i], label=name, **style)
    for i, s in enumerate(res.speeds):
        axes[0, i].set_title(f"{s:g} m/s", fontsize=10)
        axes[0, i].set_yscale("log")
        peak = max((float(np.nanmax(e[i])) for e in res.erosion.values()
                    if np.any(np.isfinite(e[i]) & (e[i] > 0))), default=0.0) * MG_PER_KG
        if peak > 0.0:
            axes[0, i].set_ylim(peak * 1e-3, peak * 2.0)
        axes[1, i].set_ylim(0.0, 1.05)
        axes[1, i].set_xlabel("impact angle (deg)")
        for ax in axes[:, i]:
            ax.grid(True, which="both", alpha=0.25)
            ax.set_xlim(0.0, 90.0)
            ax.set_xticks(np.arange(0, 91, 15))
    axes[0, 0].set_ylabel("erosion per kg of particles (mg/kg)")
    axes[1, 0].set_ylabel("erosion / model's maximum at that speed")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    missing = "; ".join(f"{m}: {why}" for m, why in res.not_applicable.items())
    fig.suptitle(f"Every erosion model on a flat plate: {res.particle.name} "
                 f"({res.diameter * 1e6:g} um) on {res.target.name}, restitution "
                 f"{res.restitution}" + (f"\nnot applicable: {missing}" if missing else ""),
                 fontsize=10)
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5), fontsize=9,
               frameon=False)
    return _save(fig, Path(path))


def write_sweep(res: SweepResult, out_dir: PathLike, figures: bool = True) -> dict[str, Path]:
    """``sweep.csv`` and (optionally) ``sweep.png`` into ``out_dir``."""
    out = Path(out_dir)
    files = {"csv": write_csv(res, out / CSV_FILE),
             "json": write_json(out / JSON_FILE, sweep_data(res))}
    if figures:
        files["png"] = plot_sweep(res, out / FIGURE_FILE)
    return files


def sweep_data(res: SweepResult) -> dict:
    """The sweep as one JSON-ready dict (``sweep.json``, ``sweep --json``), SI units in the
    keys: per model, the erosion per kg of particles (kg/kg) at every speed (rows) and angle
    (columns), and at each speed the angle of the largest erosion."""
    models = {}
    for name, e in res.erosion.items():
        peaks = []
        for i, s in enumerate(res.speeds):
            row = e[i]
            j = int(np.nanargmax(row)) if np.any(np.isfinite(row)) else None
            peaks.append({"speed_m_s": float(s),
                          "peak_angle_deg": None if j is None else float(res.angles_deg[j]),
                          "peak_kg_per_kg": None if j is None else float(row[j])})
        models[name] = {"erosion_kg_per_kg": e, "normalised": res.normalised(name),
                        "peaks": peaks}
    return {"target": target_data(res.target), "particle": particle_data(res.particle),
            "diameter_m": res.diameter, "restitution": res.restitution,
            "angles_deg": res.angles_deg, "speeds_m_s": res.speeds,
            "not_applicable": dict(res.not_applicable), "models": models}


def summary_text(res: SweepResult) -> str:
    """Per model and speed: the angle of the largest erosion and that erosion (mg/kg)."""
    lines = [f"flat plate, {res.particle.name} ({res.diameter * 1e6:g} um) on {res.target.name}"
             f", restitution {res.restitution}: {res.angles_deg.size} angles x "
             f"{res.speeds.size} speeds",
             f"{'model':<25}{'speed_m_s':>10}{'peak_angle_deg':>15}{'peak_mg_per_kg':>16}"
             f"{'at_90deg_mg_per_kg':>20}"]
    for name, e in res.erosion.items():
        for i, s in enumerate(res.speeds):
            row = e[i]
            if np.all(~np.isfinite(row)):
                lines.append(f"{name:<25}{s:>10g}{'-':>15}{'nan':>16}{'nan':>20}")
                continue
            j = int(np.nanargmax(row))
            lines.append(f"{name:<25}{s:>10g}{res.angles_deg[j]:>15g}"
                         f"{row[j] * MG_PER_KG:>16.4g}{row[-1] * MG_PER_KG:>20.4g}")
    for name, why in res.not_applicable.items():
        lines.append(f"{name:<25}not applicable: {why}")
    return "\n".join(lines)
