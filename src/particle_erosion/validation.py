"""The paper's validation suite (Tables 1-6) in its Fig. 3 set-up, and the report.

:func:`run_validation` simulates every case of ``cases/paper_validation.toml`` with the
``paper`` integrator (to reproduce the paper), the ``exact`` integrator (what the model can do)
and the ``verlet`` baseline, and :func:`write_outputs` writes the tables as CSV (one header line,
units in the column names), a markdown report that puts the paper's numbers beside ours, the
figures, and ``summary.json`` (each table's largest errors, :func:`tables_summary`).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from particle_erosion import __version__
from particle_erosion.cases import load_case
from particle_erosion.contact.collision_time import collision_time_elastic
from particle_erosion.contact.model import ContactModel
from particle_erosion.erosion.grant_tabakoff import grant_tabakoff_erosion
from particle_erosion.impact import ImpactResult, ImpactSetup, gas_by_name, simulate_impact
from particle_erosion.io.jsonout import write_json
from particle_erosion.particles import Particle
from particle_erosion.restitution import ConstantRestitution, GrantTabakoffRestitution

INTEGRATORS = ("paper", "exact", "verlet")
CLOSURES = ("mp", "cd")
KG_TO_MG = 1e6


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _ParticleCfg(_Strict):
    diameter: float = Field(gt=0)
    density: float = Field(gt=0)


class _InjectionCfg(_Strict):
    speed: float = Field(gt=0)
    distance: float = Field(gt=0)


class _GasCfg(_Strict):
    name: str
    drag_law: str = "schiller-naumann"


class _ContactCfg(_Strict):
    max_overlap_fraction: float = Field(gt=0)
    steps_per_contact: float = Field(ge=1)


class _SuiteCfg(_Strict):
    plate_angle_deg: float = Field(gt=0, le=90)
    targets: list[float]


class _GTCfg(_Strict):
    plate_angles_deg: list[float]
    figure_angles_deg: list[float]


class _TimestepCfg(_Strict):
    ratios: list[float]
    closure: str
    plate_angle_deg: float = Field(gt=0, le=90)


class ValidationCase(_Strict):
    """Schema of ``cases/paper_validation.toml``."""

    description: str = ""

    particle: _ParticleCfg
    injection: _InjectionCfg
    gas: _GasCfg
    contact: _ContactCfg
    restitution_suite: _SuiteCfg
    grant_tabakoff: _GTCfg
    timestep_study: _TimestepCfg
    paper: dict[str, dict[str, list[float]]]


def load_validation_case(name: str = "paper_validation") -> ValidationCase:
    """Read and validate the suite's case file."""
    return ValidationCase.model_validate(load_case(name))


@dataclass
class ValidationResults:
    """Every simulated impact of the suite, keyed by case."""

    case: ValidationCase
    suite: dict[tuple[str, str, float], ImpactResult] = field(default_factory=dict)
    """(integrator, closure, target) -> result, Tables 1-2."""
    angles: dict[tuple[str, str, float], ImpactResult] = field(default_factory=dict)
    """(integrator, closure, angle_deg) -> result, Tables 3-5 and the figures."""
    timestep: dict[tuple[str, float], ImpactResult] = field(default_factory=dict)
    """(integrator, t_col/dt) -> result, Table 6."""


def _setup(case: ValidationCase, *, closure: str, restitution, angle: float,
           integrator: str, steps: float) -> ImpactSetup:
    model = ContactModel(closure=closure, restitution=restitution,
                         max_overlap_fraction=case.contact.max_overlap_fraction)
    return ImpactSetup(
        particle=Particle(case.particle.diameter, case.particle.density),
        speed=case.injection.speed,
        angle_deg=angle,
        model=model,
        integrator=integrator,
        steps_per_contact=steps,
        gas=gas_by_name(case.gas.name, case.gas.drag_law),
        injection_distance=case.injection.distance,
    )


def run_validation(case: ValidationCase | None = None, progress=None) -> ValidationResults:
    """Simulate every impact of the suite.

    Parameters
    ----------
    case : ValidationCase, optional
        Default: the built-in ``paper_validation`` case.
    progress : callable, optional
        Called with no argument after each simulated impact (for a progress bar).
    """
    case = case or load_validation_case()
    res = ValidationResults(case)
    tick = progress or (lambda: None)
    n = case.contact.steps_per_contact
    for integ in INTEGRATORS:
        for cl in CLOSURES:
            for e in case.restitution_suite.targets:
                s = _setup(case, closure=cl, restitution=ConstantRestitution(e, e),
                           angle=case.restitution_suite.plate_angle_deg, integrator=integ,
                           steps=n)
                res.suite[(integ, cl, e)] = simulate_impact(s)
                tick()
            angles = sorted(set(case.grant_tabakoff.plate_angles_deg)
                            | set(case.grant_tabakoff.figure_angles_deg))
            for a in angles:
                s = _setup(case, closure=cl, restitution=GrantTabakoffRestitution(), angle=a,
                           integrator=integ, steps=n)
                res.angles[(integ, cl, a)] = simulate_impact(s)
                tick()
        ts = case.timestep_study
        for ratio in ts.ratios:
            s = _setup(case, closure=ts.closure, restitution=ConstantRestitution(1.0, 1.0),
                       angle=ts.plate_angle_deg, integrator=integ, steps=ratio)
            res.timestep[(integ, ratio)] = simulate_impact(s)
            tick()
    return res


def count_impacts(case: ValidationCase) -> int:
    """Number of impacts :func:`run_validation` simulates (for a progress bar)."""
    angles = set(case.grant_tabakoff.plate_angles_deg) | set(case.grant_tabakoff.figure_angles_deg)
    per_closure = len(case.restitution_suite.targets) + len(angles)
    return len(INTEGRATORS) * (len(CLOSURES) * per_closure + len(case.timestep_study.ratios))


def error_pct(value: float | None, reference: float) -> float | None:
    """Signed relative error ``100 (value - reference) / reference``."""
    if value is None or reference == 0:
        return None
    return 100.0 * (value - reference) / reference


# -- tables -------------------------------------------------------------------------------------
def _row_values(result: ImpactResult, key: str) -> float | None:
    s = result.summary()
    return s[key]


def table_rows(res: ValidationResults) -> dict[str, tuple[list[str], list[list]]]:
    """Tables 1-6 as (header, rows), our values beside the paper's.

    Columns ``published_*`` hold the paper's printed numbers; ``paper_*``, ``exact_*`` and
    ``verlet_*`` ours with those integrators."""
    case = res.case
    paper = case.paper
    out: dict[str, tuple[list[str], list[list]]] = {}

    # Tables 1-2: recovered e_N, e_T against the target
    for table, key, pkey in (("table1", "e_n", "e_n"), ("table2", "e_t", "e_t")):
        header = ["target", "closure", f"published_{pkey}", "published_error_pct"]
        for integ in INTEGRATORS:
            header += [f"{integ}_{pkey}", f"{integ}_error_pct"]
        rows = []
        for cl in CLOSURES:
            for i, e in enumerate(case.restitution_suite.targets):
                row = [e, cl, paper[table][f"{cl}_{pkey}"][i], paper[table][f"{cl}_error_pct"][i]]
                for integ in INTEGRATORS:
                    v = _row_values(res.suite[(integ, cl, e)], key)
                    row += [v, error_pct(v, e)]
                rows.append(row)
        out[table] = (header, rows)

    # Tables 3-4: Grant & Tabakoff targets at 20, 45, 90 deg
    for table, key, target_key in (("table3", "e_n", "e_n_target"),
                                   ("table4", "e_t", "e_t_target")):
        header = ["plate_angle_deg", "closure", f"published_predicted_{key}",
                  f"predicted_{key}", f"published_{key}", "published_error_pct"]
        for integ in INTEGRATORS:
            header += [f"{integ}_{key}", f"{integ}_error_pct"]
        rows = []
        p = paper[table]
        for cl in CLOSURES:
            for i, a in enumerate(case.grant_tabakoff.plate_angles_deg):
                if i >= len(p[f"predicted_{key}"]):
                    continue  # no tangential restitution at 90 deg
                target = res.angles[("exact", cl, a)].summary()[target_key]
                row = [a, cl, p[f"predicted_{key}"][i], target, p[f"{cl}_{key}"][i],
                       p[f"{cl}_error_pct"][i]]
                for integ in INTEGRATORS:
                    v = _row_values(res.angles[(integ, cl, a)], key)
                    row += [v, error_pct(v, target)]
                rows.append(row)
        out[table] = (header, rows)

    # Table 5: erosion
    header = ["plate_angle_deg", "closure", "published_predicted_mg",
              "predicted_at_injection_mg", "published_mg", "published_error_pct"]
    for integ in INTEGRATORS:
        header += [f"{integ}_impact_speed_m_s", f"{integ}_predicted_at_impact_mg",
                   f"{integ}_mg", f"{integ}_error_pct"]
    rows = []
    p = paper["table5"]
    mass = Particle(case.particle.diameter, case.particle.density).mass
    for cl in CLOSURES:
        for i, a in enumerate(case.grant_tabakoff.plate_angles_deg):
            at_injection = float(grant_tabakoff_erosion(mass, case.injection.speed,
                                                        math.radians(a))) * KG_TO_MG
            row = [a, cl, p["predicted_mg"][i], at_injection, p[f"{cl}_mg"][i],
                   p[f"{cl}_error_pct"][i]]
            for integ in INTEGRATORS:
                s = res.angles[(integ, cl, a)].summary()
                row += [s["impact_speed_m_s"], s["erosion_predicted_mg"], s["erosion_mg"],
                        error_pct(s["erosion_mg"], s["erosion_predicted_mg"])]
            rows.append(row)
    out["table5"] = (header, rows)

    # Table 6: time-step convergence at e = 1
    header = ["t_col_over_dt", "target_e_n", "published_e_n", "published_error_pct"]
    for integ in INTEGRATORS:
        header += [f"{integ}_e_n", f"{integ}_error_pct"]
    rows = []
    p = paper["table6"]
    for i, ratio in enumerate(case.timestep_study.ratios):
        row = [ratio, 1.0, p["e_n"][i], p["error_pct"][i]]
        for integ in INTEGRATORS:
            v = res.timestep[(integ, ratio)].summary()["e_n"]
            row += [v, error_pct(v, 1.0)]
        rows.append(row)
    out["table6"] = (header, rows)
    return out


def write_csv(path: Path, header: list[str], rows: list[list]) -> Path:
    """Write one table."""
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow(["" if v is None else (f"{v:.10g}" if isinstance(v, float) else v)
                        for v in r])
    return path


def tables_summary(tables: dict[str, tuple[list[str], list[list]]]) -> dict:
    """What ``reproduce``'s ``summary.json`` says of Tables 1-6 (:func:`table_rows`): per table
    its CSV file, row count, and the largest magnitude of every ``*_error_pct`` column."""
    out = {}
    for name, (header, rows) in tables.items():
        worst = {}
        for j, col in enumerate(header):
            if col.endswith("_error_pct"):
                vals = [abs(float(r[j])) for r in rows if r[j] is not None]
                worst[col] = max(vals) if vals else None
        out[name] = {"file": f"{name}.csv", "rows": len(rows), "max_abs_error_pct": worst}
    return out


# -- report -------------------------------------------------------------------------------------
def _fmt(v, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, str):
        return v
    if abs(v) != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
        return f"{v:.{digits}e}"
    return f"{v:.{digits}f}"


def _pct(v) -> str:
    return "-" if v is None else f"{v:+.3f} %"


TABLE_TITLES = {
    "table1": "Table 1: recovered normal restitution, e_N = e_T = target, plate at 20 deg",
    "table2": "Table 2: recovered tangential restitution, e_N = e_T = target, plate at 20 deg",
    "table3": "Table 3: normal restitution with Grant & Tabakoff targets",
    "table4": "Table 4: tangential restitution with Grant & Tabakoff targets",
    "table5": "Table 5: erosion per impact (mg)",
    "table6": "Table 6: time-step convergence, target e_N = 1 (MP, plate at 20 deg)",
}


def _markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def report_markdown(res: ValidationResults, tables: dict, figures: dict[str, str]) -> str:
    """The report: the paper's numbers beside ours, for the paper and exact integrators."""
    case = res.case
    n = case.contact.steps_per_contact
    part = [
        "# particle_erosion: the paper's validation, reproduced",
        "",
        f"particle_erosion {__version__}. Set-up of the paper's Fig. 3: a "
        f"{case.particle.diameter * 1e6:g} um particle of {case.particle.density:g} kg/m^3 "
        f"injected at {case.injection.speed:g} m/s, {case.injection.distance * 1e3:g} mm from "
        f"a flat plate, in stagnant {case.gas.name} ({case.gas.drag_law} drag); maximum overlap "
        f"{case.contact.max_overlap_fraction:g} d (Eq. 54, per impact); t_col/dt = {n:g} "
        "except in Table 6. Restitution is the ratio of the velocities just before and just "
        "after contact. Errors are signed, relative to the target of each impact.",
        "",
        "Columns: **paper** = the paper's printed value and error; **ours, paper integrator** = "
        "the paper's first-order scheme (Section VIII), which should reproduce the paper; "
        "**ours, exact** = the closed-form contact integrator, what the model itself gives; "
        "**verlet** = velocity Verlet at the same t_col/dt, the usual DEM practice.",
        "",
    ]
    for name in ("table1", "table2"):
        header, rows = tables[name]
        md_rows = []
        for r in rows:
            md_rows.append([_fmt(r[0], 3), r[1].upper(), _fmt(r[2]), f"{r[3]:.3f} %",
                            _fmt(r[4]), _pct(r[5]), _fmt(r[6]), _pct(r[7]), _fmt(r[8]),
                            _pct(r[9])])
        part += [f"## {TABLE_TITLES[name]}", "", _markdown_table(
            ["target", "closure", "paper", "paper error", "ours, paper integrator", "error",
             "ours, exact", "error", "verlet", "error"], md_rows), ""]
    for name in ("table3", "table4"):
        header, rows = tables[name]
        md_rows = []
        for r in rows:
            md_rows.append([_fmt(r[0], 0), r[1].upper(), _fmt(r[2]), _fmt(r[3]), _fmt(r[4]),
                            f"{r[5]:.3f} %", _fmt(r[6]), _pct(r[7]), _fmt(r[8]), _pct(r[9]),
                            _fmt(r[10]), _pct(r[11])])
        part += [f"## {TABLE_TITLES[name]}", "", _markdown_table(
            ["plate angle (deg)", "closure", "paper predicted", "our target", "paper",
             "paper error", "ours, paper integrator", "error", "ours, exact", "error",
             "verlet", "error"], md_rows), ""]
    header, rows = tables["table5"]
    md_rows = []
    for r in rows:
        md_rows.append([_fmt(r[0], 0), r[1].upper(), _fmt(r[2]), _fmt(r[3]), _fmt(r[4]),
                        f"{r[5]:.3f} %", _fmt(r[6], 2), _fmt(r[7]), _fmt(r[8]), _pct(r[9]),
                        _fmt(r[11]), _fmt(r[12]), _pct(r[13]), _fmt(r[16]), _pct(r[17])])
    part += [f"## {TABLE_TITLES['table5']}", "",
             "The paper's predicted column is Grant & Tabakoff's correlation at the injection "
             "speed (250 ft/s); ours reproduces it (\"G&T at injection\"). In stagnant air the "
             "particle arrives slower, so each of our errors is measured against the "
             "correlation at that impact's own speed and angle (\"G&T at impact\").", "",
             _markdown_table(
                 ["plate angle (deg)", "closure", "paper predicted", "G&T at injection",
                  "paper", "paper error", "impact speed (m/s)", "G&T at impact",
                  "ours, paper integrator", "error", "G&T at impact (exact)", "ours, exact",
                  "error", "verlet", "error"], md_rows), ""]
    header, rows = tables["table6"]
    md_rows = [[_fmt(r[0], 0), _fmt(r[1], 1), _fmt(r[2], 3), f"{r[3]:.1f} %", _fmt(r[4]),
                _pct(r[5]), _fmt(r[6]), _pct(r[7]), _fmt(r[8]), _pct(r[9])] for r in rows]
    part += [f"## {TABLE_TITLES['table6']}", "", _markdown_table(
        ["t_col/dt", "target", "paper", "paper error", "ours, paper integrator", "error",
         "ours, exact", "error", "verlet", "error"], md_rows), ""]
    part += [
        "## Notes",
        "",
        "- The paper integrator's result depends on where the first step inside the contact "
        "falls (the onset phase); with the injection distance above it is fixed, and over all "
        "phases the spread at t_col/dt = 60 is below 0.01 in e_N.",
        "- In air, the exact integrator's restitution is below the target by the drag during "
        "the contact, which adds r/2 to the damping rate (r = drag rate, about 4e3 1/s here): "
        "a few 1e-4 relative, up to 0.4 % at e_N = 0.005 whose contact is longest. Verlet "
        "includes the same drag. In vacuum the exact integrator recovers the targets to "
        "round-off at any step size (`particle-erosion impact --json`).",
        "- The work model divides by 1 - e^2: for a target e = 1 its erosion is undefined "
        "(shown as '-').",
        "",
        "## Figures",
        "",
    ]
    for title, fname in figures.items():
        part += [f"### {title}", "", f"![{title}]({fname})", ""]
    return "\n".join(part)


def angle_series(res: ValidationResults, integrator: str, closure: str) -> dict:
    """Simulated restitution and erosion against angle, for the figures."""
    keys = sorted(a for (i, c, a) in res.angles if i == integrator and c == closure)
    summ = [res.angles[(integrator, closure, a)].summary() for a in keys]
    return {
        "angle_deg": np.array(keys),
        "e_n": np.array([s["e_n"] for s in summ]),
        "e_t": np.array([np.nan if s["e_t"] is None else s["e_t"] for s in summ]),
        "erosion_mg": np.array([np.nan if s["erosion_mg"] is None else s["erosion_mg"]
                                for s in summ]),
    }


def mean_impact_speed(res: ValidationResults) -> float:
    """Mean impact speed (m/s) of the ``exact`` runs against angle (drag slows the particle
    from its injection speed before it arrives)."""
    speeds = [r.event.impact_speed for (i, _, _), r in res.angles.items() if i == "exact"]
    return float(np.mean(speeds))


def write_outputs(res: ValidationResults, out: Path) -> dict[str, Path]:
    """Write the CSV tables, the figures and ``report.md`` into ``out``."""
    from particle_erosion import plot

    out.mkdir(parents=True, exist_ok=True)
    case = res.case
    tables = table_rows(res)
    written: dict[str, Path] = {}
    for name, (header, rows) in tables.items():
        written[name] = write_csv(out / f"{name}.csv", header, rows)
    written["summary_json"] = write_json(out / "summary.json", {
        "package_version": __version__, "impacts": len(res.suite) + len(res.angles)
        + len(res.timestep), "tables": tables_summary(tables)})

    particle = Particle(case.particle.diameter, case.particle.density)
    simulated = {}
    for integ, cl in (("paper", "mp"), ("paper", "cd"), ("exact", "mp"), ("exact", "cd")):
        simulated[f"{cl.upper()}, {integ} integrator"] = angle_series(res, integ, cl)
    v0n = case.injection.speed * math.sin(math.radians(case.restitution_suite.plate_angle_deg))
    t_col = collision_time_elastic(case.contact.max_overlap_fraction * particle.diameter, v0n)
    fig = {
        "Fig. 2: spring and damping constants against e_N": plot.plot_spring_damping(
            out / "fig2_spring_damping.png", particle, float(t_col)),
        "Fig. 4: collision time against e_N for several overlap limits":
            plot.plot_collision_time(out / "fig4_collision_time.png", particle, v0n),
        "Restitution against impact angle": plot.plot_restitution_vs_angle(
            out / "restitution_vs_angle.png", simulated),
        "Erosion against impact angle (curves at the simulated impact speed)":
            plot.plot_erosion_vs_angle(out / "erosion_vs_angle.png", simulated, particle.mass,
                                       mean_impact_speed(res)),
    }
    written.update({Path(p).stem: Path(p) for p in fig.values()})
    report = out / "report.md"
    report.write_text(report_markdown(res, tables, {t: Path(p).name for t, p in fig.items()}))
    written["report"] = report
    return written
