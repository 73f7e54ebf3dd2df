"""Command line: ``particle-erosion impact``, ``collide``, ``reproduce``, ``run``, ``cases``,
``models``, ``compare`` and ``sweep`` (each command's work lives in its own module; this file
wires them).

The same functions are importable: :func:`particle_erosion.impact.simulate_impact` and
:func:`particle_erosion.validation.run_validation`. A user's mistake prints one line naming the
option, the value and what is allowed, and exits with status 2.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import click

from particle_erosion import startup_guard  # the guard first: Ctrl-C on loading
from particle_erosion.config import (
    MAX_OVERLAP_FRACTION,
    check_steps_per_contact,
    steps_per_contact_warning,
)
from particle_erosion.contact.integrators import INTEGRATORS
from particle_erosion.contact.model import ContactModel
from particle_erosion.erosion.grant_tabakoff import EROSION_FORMS
from particle_erosion.errors import InputError, require_in_range, require_positive
from particle_erosion.gas.drag import DRAG_LAWS
from particle_erosion.impact import (
    DEFAULT_STEPS_PER_CONTACT,
    GAS_CHOICES,
    ImpactSetup,
    gas_by_name,
    simulate_impact,
)
from particle_erosion.particles import Particle
from particle_erosion.restitution import parse_restitution

startup_guard.release()   # the imports are done: Ctrl-C is KeyboardInterrupt again

PROG = "particle-erosion"


def _checked(check):
    """Click callback running ``check(field, value)`` and turning InputError into a usage
    error on the option."""

    def callback(ctx, param, value):
        if value is None:
            return None
        try:
            return check(param.opts[0], value)
        except InputError as err:
            raise click.BadParameter(f"{value!r} is not allowed; {err.allowed}") from None

    return callback


def _positive(unit: str):
    return _checked(lambda field, v: require_positive(field, v, unit))


def _angle(field, v):
    return require_in_range(field, v, 0.0, 90.0, unit="deg")


def _restitution(field, v):
    return parse_restitution(v, field)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="particle-erosion", prog_name=PROG)
def cli() -> None:
    """Erosion from airborne particles with a soft-sphere wall-contact model.

    Miranda & Palmore's spring-dashpot impact model, closed from measured coefficients of
    restitution, with erosion from the work of the contact force.
    """


@cli.command()
@click.option("--diameter", type=float, default=10e-6, show_default=True,
              callback=_positive("m"), help="Particle diameter (m).")
@click.option("--density", type=float, default=2650.0, show_default=True,
              callback=_positive("kg/m^3"), help="Particle density (kg/m^3).")
@click.option("--speed", type=float, default=76.2, show_default=True,
              callback=_positive("m/s"), help="Injection speed (m/s).")
@click.option("--angle", type=float, default=20.0, show_default=True, callback=_checked(_angle),
              help="Impact angle between the velocity and the plate (deg), in (0, 90].")
@click.option("--closure", type=click.Choice(["mp", "cd"]), default="mp", show_default=True,
              help="Normal closure: Miranda-Palmore (Eq. 24) or Capecelatro-Desjardins (Eq. 16).")
@click.option("--restitution", default="grant-tabakoff", show_default=True,
              callback=_checked(_restitution),
              help="Targets: 'grant-tabakoff' (Eqs. 37-38), 'forder' (Forder et al. 1998), "
                   "'table:FILE.csv' (angle_deg,e_n,e_t, interpolated) or constant 'EN[,ET]' "
                   "in (0, 1].")
@click.option("--max-overlap", type=float, default=None,
              callback=_checked(lambda f, v: require_in_range(
                  f, v, 0.0, MAX_OVERLAP_FRACTION, high_open=True, unit="of the diameter")),
              help="Maximum overlap as a fraction of the diameter, in (0, 0.5): at 0.5 the "
                   "centre reaches the wall; t_col = pi*f*d/v_0n per impact (Eq. 54). "
                   "Default 0.1.")
@click.option("--overlap-rule", type=click.Choice(["elastic", "general"]), default="elastic",
              show_default=True,
              help="How the overlap limit sets t_col: Eq. 54 (elastic) or Eq. 53 (general).")
@click.option("--collision-time", type=float, default=None, callback=_positive("s"),
              help="A fixed collision-time parameter (s) instead of --max-overlap.")
@click.option("--integrator", type=click.Choice(sorted(INTEGRATORS)), default="exact",
              show_default=True, help="Contact time integration.")
@click.option("--steps-per-contact", type=float, default=DEFAULT_STEPS_PER_CONTACT,
              show_default=True, callback=_positive(""),
              help="N: time step = t_col/N (t_col for CD, t_col,min for MP). At least 1 for "
                   "paper and verlet; any value > 0 for exact.")
@click.option("--gas", type=click.Choice(GAS_CHOICES), default="none", show_default=True,
              help="Carrier gas: none (vacuum) or stagnant air (1.225 kg/m^3).")
@click.option("--drag", type=click.Choice(sorted(DRAG_LAWS)), default="schiller-naumann",
              show_default=True, help="Drag law in air.")
@click.option("--erosion-form", type=click.Choice(EROSION_FORMS), default="paper",
              show_default=True, help="Grant & Tabakoff angle function: the paper's or original.")
@click.option("--tangential", type=click.Choice(["spring-dashpot", "coulomb"]),
              default="spring-dashpot", show_default=True,
              help="Tangential force: Eq. 13 closed from e_T, or Eq. 14 with --friction "
                   "(exact integrator, no gas).")
@click.option("--friction", type=float, default=None,
              callback=_checked(lambda f, v: require_in_range(f, v, 0.0, math.inf,
                                                              low_open=False, high_open=True)),
              help="Friction coefficient mu_f of Eq. 14 (>= 0); needs --tangential coulomb.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def impact(diameter, density, speed, angle, closure, restitution, max_overlap, overlap_rule,
           collision_time, integrator, steps_per_contact, gas, drag, erosion_form,
           tangential, friction, as_json) -> None:
    """Simulate one particle hitting a flat plate and print what happened."""
    if max_overlap is not None and collision_time is not None:
        raise click.UsageError("--max-overlap and --collision-time exclude each other; "
                               "give one")
    _check_tangential(tangential, friction, integrator)
    if tangential == "coulomb" and gas != "none":
        raise click.BadParameter(f"{gas!r} is not allowed with --tangential coulomb; impact "
                                 "solves Eq. 14 in vacuum only (a case file's run takes a "
                                 "gas)", param_hint="'--gas'")
    _check_steps_per_contact("impact", integrator, steps_per_contact,
                             float(restitution.targets(math.radians(angle))[0]))
    model = ContactModel(
        closure=closure,
        restitution=restitution,
        max_overlap_fraction=0.1 if max_overlap is None else max_overlap,
        collision_time=collision_time,
        overlap_rule=overlap_rule,
    )
    setup = ImpactSetup(
        particle=Particle(diameter, density),
        speed=speed,
        angle_deg=angle,
        model=model,
        integrator=integrator,
        steps_per_contact=steps_per_contact,
        gas=gas_by_name(gas, drag),
        erosion_form=erosion_form,
        tangential=tangential,
        friction=friction,
    )
    result = simulate_impact(setup)
    summary = result.summary()
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    _print_impact(summary)


def _check_tangential(tangential: str, friction: float | None, integrator: str) -> None:
    """``--tangential``, ``--friction`` and ``--integrator`` of ``impact`` and ``collide``:
    Eq. 14 (``coulomb``) needs a friction coefficient and the exact integrator; the
    spring-dashpot takes none."""
    if tangential == "coulomb" and friction is None:
        raise click.BadParameter("is needed with --tangential coulomb (a number >= 0)",
                                 param_hint="'--friction'")
    if tangential != "coulomb" and friction is not None:
        raise click.BadParameter(f"{friction!r} is not allowed; it is used by --tangential "
                                 "coulomb only", param_hint="'--friction'")
    if tangential == "coulomb" and integrator != "exact":
        raise click.BadParameter(f"{integrator!r} is not allowed with --tangential coulomb; "
                                 "coulomb is solved by the exact integrator only",
                                 param_hint="'--integrator'")


def _check_steps_per_contact(command: str, integrator: str, steps_per_contact: float,
                             e_n_target: float) -> None:
    """``--steps-per-contact`` of ``impact`` and ``collide``: refused (a usage error) where
    the integrator does not allow it; a warning line where it is allowed but coarse for the
    target ``e_n_target``."""
    try:
        check_steps_per_contact("--steps-per-contact", integrator, steps_per_contact)
    except InputError as err:
        raise click.BadParameter(f"{err.value!r} is not allowed; {err.allowed}",
                                 param_hint="'--steps-per-contact'") from None
    warning = steps_per_contact_warning(integrator, steps_per_contact, e_n_target)
    if warning:
        click.echo(f"{PROG} {command}: warning: --steps-per-contact: {warning}", err=True)


def _print_impact(s: dict) -> None:
    def num(v, fmt):
        return "-" if v is None else format(v, fmt)

    lines = [
        f"impact of a {s['diameter_m'] * 1e6:g} um, {s['density_kg_m3']:g} kg/m^3 particle "
        f"({s['closure'].upper()} closure, {s['integrator']} integrator, gas: {s['gas']})",
        f"  impact speed        {s['impact_speed_m_s']:.4f} m/s at "
        f"{s['impact_angle_deg']:.3f} deg",
        f"  rebound speed       {s['rebound_speed_m_s']:.4f} m/s at "
        f"{s['rebound_angle_deg']:.3f} deg",
        f"  e_N                 {s['e_n']:.6f}   (target {s['e_n_target']:.6f})",
        f"  e_T                 {num(s['e_t'], '.6f')}   (target {num(s['e_t_target'], '.6f')})",
        f"  contact time        {s['contact_time_s']:.4e} s in {s['steps_in_contact']} steps "
        f"of {s['time_step_s']:.4e} s",
        f"  max overlap         {s['max_overlap_m']:.4e} m "
        f"({100 * s['max_overlap_over_diameter']:.3f} % of d)",
        f"  work normal         {s['work_normal_J']:.4e} J",
        f"  work tangential     {s['work_tangential_J']:.4e} J",
        f"  erosion (work)      {num(s['erosion_mg'], '.4e')} mg",
        f"  erosion (G&T)       {s['erosion_predicted_mg']:.4e} mg",
    ]
    click.echo("\n".join(lines))


def _two_positive(unit: str):
    """Callback for ``A,B``: two finite numbers > 0 in ``unit``."""

    def check(field, text):
        allowed = f"must be two numbers > 0 ({unit}) as 'A,B'"
        parts = [p.strip() for p in str(text).split(",")]
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise InputError(field, text, allowed) from None
        if len(values) != 2 or not all(math.isfinite(v) and v > 0 for v in values):
            raise InputError(field, text, allowed)
        return tuple(values)

    return _checked(check)


@cli.command()
@click.option("--diameters", default="10e-6,10e-6", show_default=True, metavar="D1,D2",
              callback=_two_positive("m"), help="Diameters of particles a and b (m).")
@click.option("--densities", default="2650,2650", show_default=True, metavar="R1,R2",
              callback=_two_positive("kg/m^3"), help="Densities of a and b (kg/m^3).")
@click.option("--speed", type=float, default=10.0, show_default=True, callback=_positive("m/s"),
              help="Relative speed (m/s): a is fired at b, at rest.")
@click.option("--offset", type=float, default=0.5, show_default=True,
              callback=_checked(lambda f, v: require_in_range(f, v, 0.0, 1.0, low_open=False,
                                                              high_open=True)),
              help="Impact parameter as a fraction of R_a + R_b, in [0, 1) (0: head-on).")
@click.option("--closure", type=click.Choice(["mp", "cd"]), default="mp", show_default=True,
              help="Normal closure with the reduced mass: MP (Eq. 24) or CD (Eq. 16).")
@click.option("--restitution", default="0.9", show_default=True,
              callback=_checked(_restitution),
              help="Pair targets: constant 'EN[,ET]' in (0, 1] (or a correlation or "
                   "'table:FILE.csv' of the impact angle, as for walls).")
@click.option("--tangential", type=click.Choice(["spring-dashpot", "coulomb"]),
              default="spring-dashpot", show_default=True,
              help="Tangential force: Eq. 13 closed from e_T, or Eq. 14 with --friction.")
@click.option("--friction", type=float, default=None,
              callback=_checked(lambda f, v: require_in_range(f, v, 0.0, math.inf,
                                                              low_open=False, high_open=True)),
              help="Friction coefficient mu_f of Eq. 14 (>= 0); needs --tangential coulomb.")
@click.option("--max-overlap", type=float, default=0.1, show_default=True,
              callback=_checked(lambda f, v: require_in_range(
                  f, v, 0.0, MAX_OVERLAP_FRACTION, high_open=True,
                  unit="of the smaller diameter")),
              help="Overlap limit as a fraction of the smaller diameter: t_col per pair "
                   "(Eq. 54 or 53).")
@click.option("--overlap-rule", type=click.Choice(["elastic", "general"]), default="elastic",
              show_default=True,
              help="How the overlap limit sets t_col: Eq. 54 (elastic) or Eq. 53 (general).")
@click.option("--integrator", type=click.Choice(sorted(INTEGRATORS)), default="exact",
              show_default=True,
              help="exact (closed form, any step) or, for comparison, paper / verlet.")
@click.option("--steps-per-contact", type=float, default=60.0, show_default=True,
              callback=_positive(""),
              help="N: time step = t_col/N. At least 3 for paper, 2.5 for verlet; any "
                   "value > 0 for exact.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def collide(diameters, densities, speed, offset, closure, restitution, tangential, friction,
            max_overlap, overlap_rule, integrator, steps_per_contact, as_json) -> None:
    """Fire two particles at each other (vacuum) and print what happened."""
    from particle_erosion.collide import CollideSetup, simulate_collision
    from particle_erosion.contact.pair import PairContactLaw

    _check_tangential(tangential, friction, integrator)
    # the impact angle between the relative velocity and the contact plane is acos(offset)
    _check_steps_per_contact("collide", integrator, steps_per_contact,
                             float(restitution.targets(math.acos(offset))[0]))
    law = PairContactLaw(closure=closure, restitution=restitution, tangential=tangential,
                         friction=0.0 if friction is None else friction,
                         max_overlap_fraction=max_overlap, overlap_rule=overlap_rule)
    setup = CollideSetup(diameters=diameters, densities=densities, speed=speed, offset=offset,
                         law=law, integrator=integrator, steps_per_contact=steps_per_contact)
    s = simulate_collision(setup)
    if as_json:
        click.echo(json.dumps(s, indent=2))
        return
    _print_collision(s)


def _print_collision(s: dict) -> None:
    def num(v, fmt):
        return "-" if v is None else format(v, fmt)

    (da, db), (ra, rb) = s["diameters_m"], s["densities_kg_m3"]
    p0, p1 = s["momentum_before"], s["momentum_after"]
    lines = [
        f"collision of a {da * 1e6:g} um, {ra:g} kg/m^3 particle with a {db * 1e6:g} um, "
        f"{rb:g} kg/m^3 one ({s['closure'].upper()} closure, {s['tangential']}, "
        f"{s['integrator']} integrator)",
        f"  relative speed      {s['speed_m_s']:.4f} m/s, offset {s['offset']:g} "
        f"(impact angle {s['impact_angle_deg']:.3f} deg)",
        f"  e_N                 {s['e_n']:.6f}   (target {s['e_n_target']:.6f})",
        f"  e_T                 {num(s['e_t'], '.6f')}   (target {num(s['e_t_target'], '.6f')})",
        f"  momentum before     ({p0[0]:.6e}, {p0[1]:.6e}) kg m/s",
        f"  momentum after      ({p1[0]:.6e}, {p1[1]:.6e}) kg m/s",
        f"  energy lost         {s['energy_lost_J']:.6e} J   (closed form "
        f"{s['energy_lost_closed_form_J']:.6e} J)",
        f"  contact time        {s['contact_time_s']:.4e} s in {s['steps_in_contact']} steps "
        f"of {s['time_step_s']:.4e} s",
        f"  max overlap         {s['max_overlap_m']:.4e} m "
        f"({100 * s['max_overlap_over_smaller_diameter']:.3f} % of the smaller d)",
        f"  line of centres     turned {s['normal_turn_deg']:.3f} deg during the contact",
    ]
    click.echo("\n".join(lines))


@cli.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("reproduce_out"), show_default=True,
              help="Folder for the tables, report and figures.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def reproduce(out: Path, quiet: bool) -> None:
    """Run the paper's validation suite (Tables 1-6, Fig. 3 set-up) and write a report.

    Writes Tables 1-6 as CSV, report.md (the paper's numbers beside ours for the paper and
    exact integrators) and PNG figures (Figs. 2 and 4, restitution and erosion against angle).
    """
    from particle_erosion.validation import (
        count_impacts,
        load_validation_case,
        run_validation,
        write_outputs,
    )

    case = load_validation_case()
    t0 = time.perf_counter()
    if quiet:
        res = run_validation(case)
    else:
        with click.progressbar(length=count_impacts(case), label="simulating impacts",
                               file=sys.stderr) as bar:
            res = run_validation(case, progress=lambda: bar.update(1))
    written = write_outputs(res, out)
    elapsed = time.perf_counter() - t0
    click.echo(f"validation suite: {len(res.suite) + len(res.angles) + len(res.timestep)} "
               f"impacts in {elapsed:.1f} s")
    click.echo(f"report:  {written['report']}")
    for name in sorted(written):
        if name != "report":
            click.echo(f"  {written[name]}")


def creatable_folder(field: str, path: Path) -> Path:
    """``path`` if it is a folder or one can be made there (tried, then removed again), else
    :class:`InputError` saying why (an existing file on the way, no permission, ...)."""
    missing = [q for q in (path, *path.parents) if not q.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        on_way = next((q for q in path.parents if q.is_file()), None)
        why = f"{on_way} is a file" if on_way is not None else (err.strerror or str(err))
        raise InputError(field, str(path), f"must be a folder that can be created ({why})"
                         ) from None
    for q in missing:   # deepest first: leave nothing behind before the case is checked
        q.rmdir()
    return path


@cli.command("run")
@click.argument("case")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              callback=_checked(creatable_folder),
              help="Output folder (default: results/<case name>).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Override a case value, e.g. --set injection.parcels=500 (repeatable).")
@click.option("--max-steps", type=int, default=None, callback=_checked(
    lambda f, v: int(require_positive(f, v))), help="Stop after this many time steps.")
@click.option("--quiet", is_flag=True, help="No progress bar and no summary.")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figures.")
@click.option("--resume", is_flag=True,
              help="Continue the stopped run in --out (Ctrl-C, --max-steps, a crash) from the "
                   "checkpoint in its run.h5, with the same CASE and --set options; the "
                   "results equal those of a run that never stopped.")
def run_command(case: str, out: Path | None, overrides: tuple[str, ...], max_steps: int | None,
        quiet: bool, no_figures: bool, resume: bool) -> None:
    """Run CASE (a built-in name, see `particle-erosion cases`, or a .toml file).

    Writes run.h5 (particles, impact events, per-element erosion, configuration), walls.vtp
    and particles.vtp for ParaView, PNG figures and summary.txt into the output folder, and
    tracks.vtp where the case asks for tracks (``[output.tracks]``, e.g. ``--set
    output.tracks.sample=50``). A run that stops keeps a checkpoint in run.h5: ``--resume``
    continues it (a run coupled to its gas flow cannot be resumed).
    """
    from particle_erosion.config import load_run_config
    from particle_erosion.progress import RunProgress
    from particle_erosion.runner import run_case

    cfg, path = load_run_config(case, overrides)
    out = out or Path("results") / cfg.name

    def bar(total: int, label: str = "particle steps"):
        # its time estimate starts at the first step, after the kernels' one-off load
        return RunProgress(total, f"{cfg.name}: {label}", file=sys.stderr)

    def log(line: str) -> None:
        click.echo(line, err=True)

    result = run_case(cfg, out, base_dir=path.parent, max_steps=max_steps,
                      progress_factory=None if quiet else bar, figures=not no_figures,
                      log=None if quiet else log, resume=resume)
    if not quiet:
        click.echo(result.summary)
        click.echo(f"outputs in {result.folder}/: " + ", ".join(
            sorted(p.name for p in result.files.values())))
    if result.status == "interrupted":
        raise SystemExit(130)
    if result.status.startswith("gas solver diverged"):
        click.echo(f"{PROG}: {result.status}; what was computed is in {result.folder}/",
                   err=True)
        raise SystemExit(1)
    in_error = result.particles_in_error
    if in_error:
        click.echo(f"{PROG}: {in_error} particle(s) ended in error (an impossible state, "
                   f"see {result.folder / 'summary.txt'}); the results are incomplete", err=True)
        raise SystemExit(1)


@cli.command("verify")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("results") / "verify", show_default=True,
              help="Folder for the PNG figures.")
@click.option("--quick", is_flag=True, help="Small sizes (about a minute) instead of full size.")
@click.option("--check", "names", multiple=True, metavar="NAME",
              help="Run only this check (repeatable); default all.")
def verify_command(out: Path, quick: bool, names: tuple[str, ...]) -> None:
    """Run the verification checks: measured against expected, PASS/FAIL; exit 1 on a FAIL."""
    from particle_erosion.verification import verify

    raise SystemExit(verify(out, quick, names, echo=click.echo))


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def models(as_json: bool) -> None:
    """List the erosion models, their constants, the rebound correlations and the materials."""
    from particle_erosion.erosion.catalogue import models_data, models_text

    if as_json:
        from particle_erosion.io.jsonout import dumps

        click.echo(dumps(models_data()))
        return
    click.echo(models_text())


def _names(text: str | None) -> tuple[str, ...] | None:
    return None if text is None else tuple(n.strip() for n in text.split(",") if n.strip())


@cli.command()
@click.argument("run_dir", type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output folder (default: RUN_DIR/compare).")
@click.option("--target", default=None,
              help="Target preset (see `particle-erosion models`); default the run's.")
@click.option("--particle", default=None, help="Particle preset; default the run's.")
@click.option("--models", "model_names", default=None, metavar="A,B,...",
              help="Models to evaluate (default: every applicable one).")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figures.")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (compare.json and the files written).")
@click.option("--allow-incomplete", is_flag=True,
              help="Compare a run that was interrupted, is still running or failed.")
def compare(run_dir: Path, out: Path | None, target: str | None, particle: str | None,
            model_names: str | None, no_figures: bool, as_json: bool,
            allow_incomplete: bool) -> None:
    """Evaluate every applicable erosion model on a finished run's impacts (RUN_DIR/run.h5).

    Writes compare_totals.csv, compare_elements.csv, compare.json, compare_along_surface.png
    and compare_totals.png; no trajectory is re-run.
    """
    from particle_erosion.compare import (
        compare_run,
        comparison_data,
        run_file_of,
        summary_text,
        write_comparison,
    )

    c = compare_run(run_dir, target, particle, _names(model_names),
                    allow_incomplete=allow_incomplete)
    folder = out or run_file_of(run_dir).parent / "compare"
    files = write_comparison(c, folder, figures=not no_figures)
    if as_json:
        from particle_erosion.io.jsonout import dumps

        click.echo(dumps({**comparison_data(c), "outputs": {k: str(p) for k, p in
                                                            files.items()}}))
        return
    click.echo(summary_text(c))
    click.echo(f"outputs in {folder}/: " + ", ".join(sorted(p.name for p in files.values())))


@cli.command()
@click.option("--angles", default="5:90:5", show_default=True,
              help="Impact angles (deg): START:STOP:STEP or a comma list, in (0, 90].")
@click.option("--speeds", default="50,100,150", show_default=True,
              help="Impact speeds (m/s): a comma list or START:STOP:STEP.")
@click.option("--target", default="aluminium-2024-t3", show_default=True,
              help="Target preset (see `particle-erosion models`).")
@click.option("--particle", default="quartz-sand", show_default=True, help="Particle preset.")
@click.option("--diameter", type=float, default=40e-6, show_default=True,
              callback=_positive("m"), help="Particle diameter (m).")
@click.option("--restitution", default="grant-tabakoff", show_default=True,
              callback=_checked(_restitution),
              help="Rebound targets of the simulated impacts (as for `impact`).")
@click.option("--models", "model_names", default=None, metavar="A,B,...",
              help="Models to sweep (default: every applicable one).")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("sweep_out"), show_default=True, help="Output folder.")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figure.")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (sweep.json and the files written).")
def sweep(angles: str, speeds: str, target: str, particle: str, diameter: float, restitution,
          model_names: str | None, out: Path, no_figures: bool, as_json: bool) -> None:
    """Flat-plate sweep: every model's erosion per kg of particles against angle and speed.

    Writes sweep.csv, sweep.json and sweep.png (absolute and normalised, one column per speed).
    """
    from particle_erosion.sweep import parse_range, run_sweep, summary_text, sweep_data, write_sweep

    a = parse_range(angles, "--angles", 0.0, 90.0, "deg")
    v = parse_range(speeds, "--speeds", 0.0, 1.0e4, "m/s")
    res = run_sweep(a, v, target, particle, diameter, restitution, _names(model_names))
    files = write_sweep(res, out, figures=not no_figures)
    if as_json:
        from particle_erosion.io.jsonout import dumps

        click.echo(dumps({**sweep_data(res), "outputs": {k: str(p) for k, p in files.items()}}))
        return
    click.echo(summary_text(res))
    click.echo(f"outputs in {out}/: " + ", ".join(sorted(p.name for p in files.values())))


@cli.command("loading-sweep")
@click.option("--case", default="dense-jet", show_default=True,
              help="The jet's case: a built-in name or a .toml file.")
@click.option("--loadings", default="0.001,0.003,0.01,0.03,0.07", show_default=True,
              help="Jet loadings, the particles' area fraction in the jet: a comma list in "
                   "(0, 0.5]; with collisions on at most pi d / (4 w).")
@click.option("--collisions", "settings", default="off,on", show_default=True,
              help="Particle-particle collisions: off, on or off,on.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Override a case value in every run, e.g. --set injection.parcels=200.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("loading_sweep_out"), show_default=True,
              callback=_checked(creatable_folder), help="Output folder.")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figure.")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (loading_sweep.json and the files written).")
@click.option("--quiet", is_flag=True, help="No progress lines.")
def loading_sweep(case: str, loadings: str, settings: str, overrides: tuple[str, ...],
                  out: Path, no_figures: bool, as_json: bool, quiet: bool) -> None:
    """A jet's erosion per kg of particles against its loading, collisions off and on.

    Runs the jet of --case (default the built-in dense-jet: sand onto a flat plate) at each
    loading with each collisions setting; the mass flow rate of area fraction phi is
    (2/3) phi rho d w U. Writes loading_sweep.csv, loading_sweep.json, loading_sweep.png and
    each run's outputs under runs/; Ctrl-C writes the runs done and exits 130.
    """
    from particle_erosion.loading_sweep import (
        parse_collisions,
        parse_loadings,
        run_loading_sweep,
        summary_text,
        sweep_data,
        write_sweep,
    )

    phis = parse_loadings(loadings)
    modes = parse_collisions(settings)
    res = run_loading_sweep(case, phis, modes, overrides, out,
                            echo=None if quiet else (lambda line: click.echo(line, err=True)))
    files = write_sweep(res, out, figures=not no_figures)
    if as_json:
        from particle_erosion.io.jsonout import dumps

        click.echo(dumps({**sweep_data(res), "outputs": {k: str(p) for k, p in files.items()}}))
    else:
        click.echo(summary_text(res))
        click.echo(f"outputs in {out}/: " + ", ".join(sorted(p.name for p in files.values())))
    if res.interrupted:
        click.echo(f"{PROG}: interrupted; the runs done are in {out}/", err=True)
        raise SystemExit(startup_guard.EXIT_INTERRUPTED)


@cli.command()
def cases() -> None:
    """List the built-in cases."""
    from particle_erosion.cases import case_description, case_path, list_cases

    for name in list_cases():
        click.echo(f"{name:<20} {case_description(name)}")
        click.echo(f"{'':<20} {case_path(name)}")


@cli.command("case-reference")
def case_reference_command() -> None:
    """Print the case-file reference (Markdown): every key of a case file with its type, unit,
    default, allowed values and meaning (docs/case_file.md is this output)."""
    from particle_erosion.case_reference import reference_markdown

    click.echo(reference_markdown(), nl=False)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``particle-erosion`` script; returns the exit status."""
    try:
        rv = cli.main(args=argv, prog_name=PROG, standalone_mode=False)
    except click.exceptions.UsageError as err:
        cmd = f"{PROG} {err.ctx.info_name}" if err.ctx and err.ctx.parent else PROG
        click.echo(f"{cmd}: error: {err.format_message()}", err=True)
        return 2
    except InputError as err:
        click.echo(f"{PROG}: error: {err}", err=True)
        return 2
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo(f"{PROG}: interrupted", err=True)
        return startup_guard.EXIT_INTERRUPTED
    except OSError as err:   # a path that cannot be read or written
        where = f"{err.filename}: " if err.filename else ""
        click.echo(f"{PROG}: error: {where}{err.strerror or err}", err=True)
        return 2
    except SystemExit as err:
        return int(err.code or 0)
    except click.ClickException as err:
        click.echo(f"{PROG}: error: {err.format_message()}", err=True)
        return err.exit_code
    if isinstance(rv, int) and not isinstance(rv, bool):
        return rv
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


def run() -> None:
    """Console-script wrapper: exit with :func:`main`'s status."""
    sys.exit(main())
