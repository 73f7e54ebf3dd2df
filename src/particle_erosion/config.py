"""Validated configuration of an ensemble run (``particle-erosion run CASE.toml``).

A case file is TOML; its schema is the pydantic models below (unknown keys are errors). Every
quantity is SI. :func:`load_run_config` reads a built-in case name or a path, applies
``--set key=value`` overrides and turns validation failures into
:class:`~particle_erosion.errors.InputError` naming the key and the value;
:func:`load_run_config_from_dict` does the same for a case given as a dict.
"""

from __future__ import annotations

import copy
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from particle_erosion.cases import case_path
from particle_erosion.errors import InputError
from particle_erosion.gas.drag_laws import DRAG_LAW_REGISTRY

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec2 = tuple[float, float]


MAX_OVERLAP_FRACTION = 0.5
"""Upper bound (exclusive) of an overlap as a fraction of the diameter (dimensionless): at an
overlap of one radius the particle's centre reaches the wall, where the wall's normal at the
centre is undefined, and beyond it the centre is past the wall, so the contact would push the
particle through it. The soft-sphere model needs overlaps far smaller (the paper's 0.1)."""


class Strict(BaseModel):
    """Base of every table of a case: unknown keys are errors, and so is a non-finite number
    (``nan``, ``inf``: TOML literals, also through ``--set``) in any float key."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              use_attribute_docstrings=True)


# -- particles -----------------------------------------------------------------------------------
class ConstantDiameter(Strict):
    distribution: Literal["constant"] = "constant"
    """Every particle has the same diameter."""
    value: Positive = Field(40e-6, json_schema_extra={"unit": "m"})
    """The particles' diameter."""


class LogNormalDiameter(Strict):
    """Number distribution with ``ln d`` normal: count median ``median`` (m), standard
    deviation ``sigma`` of ``ln d``."""

    distribution: Literal["lognormal"]
    """``ln d`` normally distributed, by number."""
    median: Positive = Field(json_schema_extra={"unit": "m"})
    """Count median diameter."""
    sigma: Positive = Field(json_schema_extra={"unit": "1"})
    """Standard deviation of ``ln d``."""
    min: NonNegative = Field(0.0, json_schema_extra={"unit": "m"})
    """Smallest diameter drawn (the distribution is truncated there)."""
    max: Positive = Field(math.inf, json_schema_extra={"unit": "m"})
    """Largest diameter drawn (the distribution is truncated there)."""


class RosinRammlerDiameter(Strict):
    """Rosin-Rammler: the MASS fraction of particles larger than ``d`` is
    ``exp(-(d / mean)^spread)`` (as in Fluent's DPM). Parcels carry equal numbers of
    particles, so they are drawn from the number distribution, ``f_N ~ f_M / d^3``, which is
    normalisable down to ``d = 0`` only for ``spread > 3``: a smaller spread needs ``min``."""

    distribution: Literal["rosin-rammler"]
    """Rosin-Rammler by mass, as in Fluent's DPM."""
    mean: Positive = Field(json_schema_extra={"unit": "m"})
    """Size constant: the mass fraction larger than ``mean`` is ``exp(-1)``."""
    spread: Positive = Field(json_schema_extra={"unit": "1"})
    """Spread parameter ``n`` of ``exp(-(d / mean)^n)``; ``spread <= 3`` needs ``min > 0``."""
    min: NonNegative = Field(0.0, json_schema_extra={"unit": "m"})
    """Smallest diameter drawn (the distribution is truncated there)."""
    max: Positive = Field(math.inf, json_schema_extra={"unit": "m"})
    """Largest diameter drawn (the distribution is truncated there)."""

    @model_validator(mode="after")
    def _normalisable(self) -> RosinRammlerDiameter:
        if self.spread <= 3.0 and self.min <= 0.0:
            raise ValueError(
                f"spread {self.spread:g} <= 3 needs min > 0: the number of particles of a "
                "Rosin-Rammler mass distribution diverges at small sizes")
        return self


Diameter = Annotated[ConstantDiameter | LogNormalDiameter | RosinRammlerDiameter,
                     Field(discriminator="distribution")]


class ParticlesConfig(Strict):
    """The particles' material density and size distribution."""

    density: Positive = Field(2650.0, json_schema_extra={"unit": "kg/m^3"})
    """Particle material density (quartz sand: 2650)."""
    diameter: Diameter = ConstantDiameter()
    """Size distribution, chosen by ``distribution``."""


# -- injection -----------------------------------------------------------------------------------
InjectorOrientation = Literal["across", "vertical", "horizontal", "perpendicular"]
"""How the injector line is laid (:func:`injector_direction`)."""


InjectionKind = Literal["line", "fill"]
"""How the parcels enter (:class:`InjectionConfig`)."""

LINE_ONLY_KEYS = ("position", "width", "velocity", "orientation", "mass_flow_rate",
                  "parcel_rate")
"""Keys of ``[injection]`` that only the ``line`` kind uses."""

LINE_KIND = {"required_with": "`kind = 'line'`"}
"""The case reference's default column of a key the ``line`` kind needs."""


def _shown(value) -> str:
    """A key's value as a case file writes it (a pair as ``[x, y]``)."""
    return repr(list(value)) if isinstance(value, tuple) else repr(value)


class InjectionConfig(Strict):
    """How the particles enter. ``kind = 'line'`` (default): along a line segment of ``width``
    centred on ``position``, across the inlet side (``orientation``), with ``velocity``;
    ``mass_flow_rate`` (kg/s) sets how many real particles per second enter; ``parcels``
    computational particles are injected at ``parcel_rate`` per second (default: the real
    rate), each standing for ``weight`` real particles. ``kind = 'fill'``: ``parcels`` real
    particles fill the whole domain at time 0, at random and none overlapping (each in its own
    cell of a lattice over the domain, at a random place in it; the area fraction is ``parcels``
    times a disk's area over the domain's), with Gaussian (Maxwellian) velocities of
    ``rms_speed`` per axis and no net momentum, drawn with ``run.seed``: a granular gas
    (``granular_gas``)."""

    kind: InjectionKind = "line"
    """``line``: a stream through an injector line; ``fill``: the domain filled at time 0 (a
    granular gas)."""
    mass_flow_rate: Positive = Field(5e-6, json_schema_extra={"unit": "kg/s"})
    """Mass of real particles entering per second (per ``erosion.span`` of depth); ``line``
    only."""
    position: Vec2 | None = Field(None, json_schema_extra={"unit": "m",
                                                         **LINE_KIND})
    """Centre ``[x, y]`` of the injector line; the line must lie inside the domain. Needed with
    ``kind = 'line'``, not used with ``fill``."""
    width: Positive | None = Field(None, json_schema_extra={"unit": "m",
                                                         **LINE_KIND})
    """Length of the injector line (laid as ``orientation`` says). Needed with ``kind =
    'line'``."""
    orientation: InjectorOrientation = "across"
    """Direction of the injector line. ``across`` (default): across the inlet the velocity
    enters by, whatever its angle: vertical (along ``y``) when ``|vx| >= |vy|`` (an inlet on
    the left or right), horizontal (along ``x``) otherwise (top or bottom). ``vertical`` and
    ``horizontal`` name it; ``perpendicular`` lays it perpendicular to the velocity (it then
    leaves an inlet side for an oblique velocity)."""
    velocity: Vec2 | None = Field(None, json_schema_extra={"unit": "m/s",
                                                         **LINE_KIND})
    """Velocity ``[vx, vy]`` of the injected particles. Needed with ``kind = 'line'``."""
    parcels: Annotated[int, Field(gt=0)] = Field(2000, json_schema_extra={"unit": "1"})
    """Computational particles (parcels) injected over the run (``fill``: the particles
    filling the domain)."""
    parcel_rate: Positive | None = Field(None, json_schema_extra={"unit": "1/s"})
    """Parcels injected per second, uniformly in time; unset: the real particles' rate (one
    real particle per parcel). ``line`` only."""
    rms_speed: NonNegative | None = Field(None, json_schema_extra={
        "unit": "m/s", "required_with": "`kind = 'fill'`"})
    """Root mean square of each velocity component of the particles filling the domain
    (``granular temperature = m rms_speed^2``); needed with ``kind = 'fill'``, not used with
    ``line``."""

    @model_validator(mode="after")
    def _keys_of_the_kind(self) -> InjectionConfig:
        if self.kind == "line":
            missing = [k for k in ("position", "width", "velocity") if getattr(self, k) is None]
            if missing:
                raise ValueError(f"injection.{missing[0]}: needed with injection.kind = 'line' "
                                 "(the injector line's centre [x, y] in m, its width in m and "
                                 "the velocity [vx, vy] in m/s)")
            if self.rms_speed is not None:
                raise ValueError(f"injection.rms_speed: {self.rms_speed!r} m/s is used only "
                                 "with injection.kind = 'fill'")
            return self
        given = [k for k in LINE_ONLY_KEYS  # a default given (a model_dump) is not one
                 if getattr(self, k) != type(self).model_fields[k].default]
        if given:
            raise ValueError(f"injection.{given[0]}: {_shown(getattr(self, given[0]))} is not used "
                             "with injection.kind = 'fill' (the particles fill the domain at "
                             "time 0); allowed keys: kind, parcels, rms_speed")
        if self.rms_speed is None:
            raise ValueError("injection.rms_speed: needed with injection.kind = 'fill' (the "
                             "r.m.s. of each velocity component, m/s, >= 0)")
        return self


# -- domain --------------------------------------------------------------------------------------
SideKind = Literal["inlet", "outlet", "symmetry", "periodic", "wall"]


class DomainConfig(Strict):
    """The rectangular domain and the kind of each of its sides."""

    x: Vec2 = Field(json_schema_extra={"unit": "m"})
    """``[xmin, xmax]``, with ``xmin < xmax``."""
    y: Vec2 = Field(json_schema_extra={"unit": "m"})
    """``[ymin, ymax]``, with ``ymin < ymax``."""
    left: SideKind = "inlet"
    """Kind of the side ``x = xmin``; ``periodic`` sides come in pairs (left with right)."""
    right: SideKind = "outlet"
    """Kind of the side ``x = xmax``."""
    bottom: SideKind = "periodic"
    """Kind of the side ``y = ymin``; ``periodic`` sides come in pairs (bottom with top)."""
    top: SideKind = "periodic"
    """Kind of the side ``y = ymax``."""

    @model_validator(mode="after")
    def _check(self) -> DomainConfig:
        if not self.x[0] < self.x[1]:
            raise ValueError(f"domain.x: {list(self.x)} must be [xmin, xmax] with xmin < xmax")
        if not self.y[0] < self.y[1]:
            raise ValueError(f"domain.y: {list(self.y)} must be [ymin, ymax] with ymin < ymax")
        for a, b in (("left", "right"), ("bottom", "top")):
            if (getattr(self, a) == "periodic") != (getattr(self, b) == "periodic"):
                raise ValueError(f"domain.{a}/{b}: periodic sides come in pairs "
                                 f"(got {getattr(self, a)!r} and {getattr(self, b)!r})")
        return self


# -- walls ---------------------------------------------------------------------------------------
class Repeat(Strict):
    """Copies of a wall shifted by ``pitch`` (a cascade's rows)."""

    count: Annotated[int, Field(ge=1)] = Field(1, json_schema_extra={"unit": "1"})
    """Number of copies (1: the wall alone)."""
    pitch: Vec2 = Field((0.0, 0.0), json_schema_extra={"unit": "m"})
    """Shift ``[dx, dy]`` from one copy to the next."""
    start: Annotated[int, Field()] = Field(0, json_schema_extra={"unit": "1"})
    """Copy ``k`` (``k = 0 .. count - 1``) is shifted by ``(start + k) * pitch``."""


class NacaWall(Strict):
    """A NACA 4-digit airfoil (a closed wall), generated from its code."""

    type: Literal["naca"]
    """A NACA 4-digit airfoil."""
    name: str
    """The wall's name, unique among the walls (copies get ``name[k]``)."""
    code: str
    """Four digits ``MPTT``: camber (% chord), its position (tenths of chord), thickness
    (% chord), e.g. ``"6405"``."""
    chord: Positive = Field(json_schema_extra={"unit": "m"})
    """Chord length."""
    angle_deg: float = Field(0.0, json_schema_extra={"unit": "deg"})
    """Angle of attack about the leading edge; positive lowers the trailing edge (nose up
    for a flow in +x)."""
    leading_edge: Vec2 = Field((0.0, 0.0), json_schema_extra={"unit": "m"})
    """Where the leading edge is placed ``[x, y]``."""
    row_offset: float = Field(0.0, allow_inf_nan=False, json_schema_extra={"unit": "m"})
    """Shift in y of the wall and all its copies, added to ``leading_edge``'s y: a blade
    row's offset from the row it is drawn level with (the cascade's stator: the paper's
    0.9 mm between the leading edges, ``docs/cascade.md``; 0 gives the aligned rows). Less
    than one pitch in size where the copies are shifted in y (whole pitches are
    ``repeat.start``)."""
    mirror: bool = False
    """Mirror the section about its chord line before turning it (the side labels stay with
    their surfaces)."""
    points: Annotated[int, Field(ge=5)] = Field(101, json_schema_extra={"unit": "1"})
    """Points per surface, cosine-spaced along the chord."""
    closed_trailing_edge: bool = False
    """Close the trailing edge (thickness coefficient -0.1036); otherwise it is blunt."""
    repeat: Repeat = Repeat()
    """Copies of the wall (a cascade's rows)."""

    @model_validator(mode="after")
    def _offset_within_pitch(self) -> NacaWall:
        pitch_y = self.repeat.pitch[1]
        if self.repeat.count > 1 and pitch_y != 0.0 and abs(self.row_offset) >= abs(pitch_y):
            raise ValueError(
                f"row_offset: {self.row_offset:g} m is not allowed for wall {self.name!r}; "
                f"must be less than the repeat's pitch in y ({abs(pitch_y):g} m) in size "
                "(a shift by whole pitches is repeat.start)")
        return self


class FileWall(Strict):
    """A wall read from a file: an airfoil (Selig or Lednicer ``.dat``) or a CSV polyline."""

    type: Literal["file"]
    """A wall read from a file."""
    name: str
    """The wall's name, unique among the walls (copies get ``name[k]``)."""
    path: str
    """The file; a relative path is taken from the case file's folder."""
    scale: Positive = Field(1.0, json_schema_extra={"unit": "1"})
    """Factor on the file's coordinates (a unit-chord section with ``scale = 1e-3`` has a
    1 mm chord); the file's coordinates times ``scale`` are in m."""
    angle_deg: float = Field(0.0, json_schema_extra={"unit": "deg"})
    """Angle of attack of a closed airfoil about its leading edge, as ``naca``'s
    ``angle_deg``; not used for an open polyline."""
    offset: Vec2 = Field((0.0, 0.0), json_schema_extra={"unit": "m"})
    """Where a closed airfoil's leading edge is placed; an open polyline's shift."""
    closed: bool = True
    """``true``: an airfoil file (upper and lower surfaces, a closed wall); ``false``: a CSV
    polyline (``x,y`` per line, an open wall)."""
    repeat: Repeat = Repeat()
    """Copies of the wall."""


class PolylineWall(Strict):
    """A wall given by its points."""

    type: Literal["polyline"]
    """A wall given by its points."""
    name: str
    """The wall's name, unique among the walls (copies get ``name[k]``)."""
    points: list[Vec2] = Field(json_schema_extra={"unit": "m"})
    """Vertices ``[[x0, y0], [x1, y1], ...]``, in order."""
    closed: bool = False
    """Join the last point to the first (a solid body); otherwise an open wall."""
    repeat: Repeat = Repeat()
    """Copies of the wall."""

    @model_validator(mode="after")
    def _enough_points(self) -> PolylineWall:
        need = 3 if self.closed else 2
        if len(self.points) < need:
            raise ValueError(
                f"wall {self.name!r}: points has {len(self.points)} point(s); "
                f"{'a closed polygon' if self.closed else 'an open polyline'} needs at "
                f"least {need} [x, y] points")
        return self


Wall = Annotated[NacaWall | FileWall | PolylineWall, Field(discriminator="type")]


# -- physics -------------------------------------------------------------------------------------
class GasFlowConfig(Strict):
    """Numerics of a computed gas flow (used when ``gas.inlet_velocity > 0``; see
    :mod:`particle_erosion.gas.flow_case` and ``docs/gas_solver.md``)."""

    cells: tuple[Annotated[int, Field(ge=2)], Annotated[int, Field(ge=2)]] | None = Field(
        None, json_schema_extra={"unit": "1"})
    """Grid cells ``[nx, ny]``; default: square cells of ``cell_size``."""
    cell_size: Positive | None = Field(None, json_schema_extra={"unit": "m"})
    """Cell side (m); default: 1/120 of the domain's shorter side."""
    cfl: Positive = Field(0.5, json_schema_extra={"unit": "1"})
    """Target CFL number of the adaptive gas step."""
    cfl_limit: Positive = Field(1.0, json_schema_extra={"unit": "1"})
    """Largest CFL number allowed (at most sqrt(3), the stability limit of SSP-RK3)."""
    advection: Literal["central", "tvd"] = "central"
    """Advection scheme of the gas: ``central`` (second order, energy conserving; needs a
    cell Reynolds number below ~10-20) or ``tvd`` (limited, for coarser grids)."""
    max_cell_reynolds: Positive = Field(20.0, json_schema_extra={"unit": "1"})
    """Largest ``U h / nu`` accepted with ``central`` advection (it oscillates beyond
    ~10-20); not checked with ``tvd``."""
    spinup_flow_throughs: Positive = Field(3.0, json_schema_extra={"unit": "1"})
    """Flow-through times (domain length / inlet speed) the flow is advanced before the
    particles are released (less if it is steady sooner)."""
    steady_tol: Positive = Field(1e-4, json_schema_extra={"unit": "1"})
    """Residual ``max|du/dt| L / U^2`` under which the flow counts as steady."""
    max_steps: Annotated[int, Field(gt=0)] = Field(20_000, json_schema_extra={"unit": "1"})
    """Cap on the gas steps of the spin-up."""
    file: str | None = None
    """A run file (``run.h5`` with a ``/flow`` group) whose flow is loaded instead of computed
    (same grid); a relative path is taken from the current folder, else from the case
    file's."""
    coupling: Literal["frozen", "one-way", "two-way"] = "frozen"
    """``frozen``: the spun-up flow moves the particles and is not advanced; ``one-way``: gas
    and particles advance together, the particles do not act on the gas; ``two-way``: they
    do (drag and volume filtered back to the grid, Eqs. 2, 4, 9-11)."""
    filter_width: Positive | None = Field(None, json_schema_extra={"unit": "m"})
    """Full width at half maximum (m) of the coupling kernel; default 3 cells."""
    resolved_stress: bool = False
    """Apply the resolved-stress force ``V_p div(tau)`` of Eq. (10) (pressure gradient and
    viscous stress of the resolved flow) to the particles; about ``rho_f / rho_p`` of the drag
    for sand in air, and the particles then step one step per compiled call (slower)."""


DragLawName = Literal[tuple(DRAG_LAW_REGISTRY)]
"""A registered drag law's name (:data:`~particle_erosion.gas.drag_laws.DRAG_LAW_REGISTRY`)."""


class GasConfig(Strict):
    """The carrier gas: its properties, drag law and velocity (uniform or computed), and
    gravity."""

    model: Literal["stagnant", "vacuum"] = "stagnant"
    """``stagnant``: a uniform gas at ``velocity`` (or, with ``inlet_velocity > 0``, the gas
    flow computed through the domain); ``vacuum``: no gas."""
    inlet_velocity: NonNegative = Field(0.0, json_schema_extra={"unit": "m/s"})
    """Gas speed (m/s) through the domain's inlet side, along its inward normal; > 0 computes
    the flow (``[gas.flow]``) around the walls, 0 keeps the uniform gas."""
    flow: GasFlowConfig = GasFlowConfig()
    """Numerics of the computed gas flow."""
    density: NonNegative = Field(1.225, json_schema_extra={"unit": "kg/m^3"})
    """Gas density (air at 15 C: 1.225)."""
    viscosity: Positive = Field(1.81e-5, json_schema_extra={"unit": "Pa s"})
    """Dynamic viscosity of the gas (air at 15 C: 1.81e-5)."""
    velocity: Vec2 = Field((0.0, 0.0), json_schema_extra={"unit": "m/s"})
    """Velocity ``[ux, uy]`` of the uniform gas (``inlet_velocity = 0``)."""
    drag_law: DragLawName = "schiller-naumann"
    """Drag law (:mod:`particle_erosion.gas.drag`); ``wen-yu`` and ``tenneti`` use the gas
    volume fraction at the particle (1 outside two-way runs, where they equal
    Schiller-Naumann)."""
    gravity: Vec2 = Field((0.0, 0.0), json_schema_extra={"unit": "m/s^2"})
    """Uniform body acceleration on the particles (m/s^2), e.g. ``[0, -9.81]``; it acts in
    vacuum too (ballistic flight)."""


class RestitutionTableConfig(Strict):
    """Inline restitution table: targets against the impact angle, interpolated linearly."""

    angle_deg: list[float] = Field(json_schema_extra={"unit": "deg"})
    """Impact angles between the velocity and the wall (a pair's: between the relative
    velocity and the contact plane): at least two, strictly increasing, in [0, 90]."""
    e_n: list[float] = Field(json_schema_extra={"unit": "1"})
    """Normal restitution target at each angle, in (0, 1]."""
    e_t: list[float] = Field(json_schema_extra={"unit": "1"})
    """Tangential restitution target at each angle, in (0, 1]."""

    @model_validator(mode="after")
    def _valid(self) -> RestitutionTableConfig:
        from particle_erosion.restitution import table_from_mapping

        try:
            table_from_mapping(self.model_dump())
        except InputError as err:
            raise ValueError(_message(err)) from None
        return self


def _message(err: InputError) -> str:
    return f"{err.field}: {err.value!r} is not allowed; {err.allowed}"


def _inline(model: type[BaseModel], value):
    """Validate a TOML table given for a ``str | model`` key as ``model``, with the table's own
    error (not the union's 'Input should be a valid string')."""
    if not isinstance(value, dict):
        return value
    try:
        return model.model_validate(value)
    except ValidationError as err:
        e = err.errors()[0]
        where = ".".join(str(x) for x in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif e["type"] == "missing":
            msg = "required key is missing"
        got = e.get("input")
        if not isinstance(got, dict) and e["type"] != "missing":
            msg = f"{got!r} is not allowed; {msg}"
        raise ValueError(f"inline table, {where}: {msg}" if where else msg) from None


def _restitution_text(value: str, info: ValidationInfo, field: str = "contact.restitution"
                      ) -> str | RestitutionTableConfig:
    """Check a restitution string of ``field`` now (not when the run starts); a ``table:FILE``
    (relative to the case file) is read into the inline form, so the run's stored configuration
    holds it."""
    from particle_erosion.restitution import TableRestitution, parse_restitution

    text = value.strip()
    if text.startswith("table:"):
        base = (info.context or {}).get("base_dir")
        path = Path(text.removeprefix("table:").strip())
        if base is not None and not path.is_absolute():
            path = Path(base) / path
        text = f"table:{path}"
    try:
        model = parse_restitution(text, field)
    except InputError as err:
        if err.field == field:
            raise ValueError(err.allowed) from None
        raise ValueError(_message(err)) from None
    if isinstance(model, TableRestitution):
        return RestitutionTableConfig(**model.as_dict())
    return value



PAPER_MIN_STEPS_PER_CONTACT = 3.0
"""Fewest sub-steps per collision time (1) the ``paper`` integrator is allowed: below it its
rebound is faster than the impact for every target from 0.1 to 1 (flat plate, 10 um quartz at
76.2 m/s, 5-90 deg, MP and CD: ``e_N`` up to 16.4 at 1 step, 3.06 at 2.5 for a target of 0.1;
``particle-erosion impact --integrator paper --steps-per-contact N --restitution E``)."""

PAPER_GAIN_COEFF = 2.6
"""The ``paper`` integrator's first-order energy gain (1): its ``e_N`` exceeds the target by
about ``e (PAPER_GAIN_COEFF / N)`` (at a target of 1: 1.277, 1.131, 1.086, 1.025 at N = 10,
20, 30, 100, on the flat plate as for :data:`PAPER_MIN_STEPS_PER_CONTACT`)."""

PAPER_GAIN_OFFSET = 3.0
"""Steps per contact (1) added to ``PAPER_GAIN_COEFF e / (1 - e)`` for the ``paper``
integrator's warning limit, :func:`energy_gain_limit`: with it the limit lies above every
``N`` at which a target ``e`` was measured to gain energy (0.3: 3.2; 0.5: 5; 0.7: 6; 0.8: 10;
0.9: 20; 0.95: 40; Grant & Tabakoff's targets at 5-90 deg, at most 0.851: 15)."""

VERLET_MIN_STEPS_PER_CONTACT = 2.5
"""Fewest sub-steps per collision time (1) the ``verlet`` integrator is allowed: Verlet is
unstable for a spring of half-period ``t_col`` below ``pi / 2`` steps per contact
(``omega dt < 2``), and below 2.5 targets from 0.7 up rebound faster than they hit (flat
plate as for :data:`PAPER_MIN_STEPS_PER_CONTACT`: ``e_N`` up to 1.60 at 1.7, 1.17 at 2.0 and
1.02 at 2.2 for a target of 0.95)."""

VERLET_ACCURATE_STEPS_PER_CONTACT = 10.0
"""Steps per contact (1) below which ``verlet`` is warned about: on vertices (a zigzag wall of
45-degree teeth 40 um apart, 50 um quartz at 76.2 m/s, targets 0.9) its largest rebound speed
exceeds the ``exact`` integrator's by 20 % at 3 steps, 10 % at 5, 1 % at 10 and 0.4 % at 30,
and at a target of 1 on the flat plate it gains 3.4 % at 3, 0.4 % at 5, 0.02 % at 10."""


def min_steps_per_contact(integrator: str) -> float:
    """Fewest sub-steps per collision time allowed for ``integrator`` (0 for ``exact``, which
    any positive value suits)."""
    return {"paper": PAPER_MIN_STEPS_PER_CONTACT,
            "verlet": VERLET_MIN_STEPS_PER_CONTACT}.get(integrator, 0.0)


def energy_gain_limit(integrator: str, e_n_max: float) -> float:
    """Steps per contact below which ``integrator`` may rebound faster than a target of
    ``e_n_max`` asks (``inf`` for ``paper`` at 1: it always gains; 0 for ``exact``)."""
    if integrator == "paper":
        if e_n_max >= 1.0:
            return math.inf
        return PAPER_GAIN_OFFSET + PAPER_GAIN_COEFF * e_n_max / (1.0 - e_n_max)
    if integrator == "verlet":
        return VERLET_ACCURATE_STEPS_PER_CONTACT
    return 0.0


def check_steps_per_contact(field: str, integrator: str, steps: float) -> None:
    """Refuse (:class:`InputError` naming ``field``) fewer steps per contact than
    :func:`min_steps_per_contact` for ``paper`` and ``verlet``."""
    low = min_steps_per_contact(integrator)
    if integrator in ("paper", "verlet") and not steps >= low:
        raise InputError(field, steps, f"must be >= {low:g} for the {integrator} integrator "
                         "(below it the rebound is faster than the impact, measured on the "
                         "flat plate; the exact integrator takes any value)")


def steps_per_contact_warning(integrator: str, steps: float, e_n_max: float) -> str | None:
    """A warning where ``integrator`` at ``steps`` per contact may gain energy for targets up
    to ``e_n_max`` (:func:`energy_gain_limit`), else None."""
    limit = energy_gain_limit(integrator, e_n_max)
    if not steps < limit:
        return None
    if integrator == "paper":
        need = ("no steps_per_contact suffices at a target of 1" if math.isinf(limit)
                else f"it needs >= {limit:.3g} for targets e_N up to {e_n_max:.3g}")
        return (f"the paper integrator at steps_per_contact = {steps:g} may rebound faster "
                f"than the target asks (first order: e_N ~ e (1 + {PAPER_GAIN_COEFF:g} / N)); "
                f"{need}; the exact integrator has no such error")
    return (f"the verlet integrator at steps_per_contact = {steps:g} < {limit:g} may gain "
            "energy on vertices (up to 20 % of the rebound speed at 3, 10 % at 5, measured "
            "on a zigzag wall)")


RESTITUTION_SCAN_ANGLES = 181
"""Impact angles (1) at which :func:`largest_normal_target` evaluates a model (every 0.5
deg)."""


def largest_normal_target(restitution) -> float:
    """Largest normal restitution target of a restitution model (or its description) over
    impact angles 0 to 90 degrees."""
    from particle_erosion.restitution import parse_restitution

    beta = [0.5 * math.pi * k / (RESTITUTION_SCAN_ANGLES - 1)
            for k in range(RESTITUTION_SCAN_ANGLES)]
    e_n, _ = parse_restitution(restitution, "contact.restitution").targets(beta)
    return max(float(e) for e in e_n)


def contact_warnings(contact: ContactConfig) -> list[str]:
    """Warnings about the case's contact integration (a run's summary shows them)."""
    if contact.integrator == "exact":
        return []
    text = steps_per_contact_warning(contact.integrator, contact.steps_per_contact,
                                     largest_normal_target(contact.restitution))
    return [f"contact.steps_per_contact: {text}"] if text else []


class ContactConfig(Strict):
    """The wall-contact model: closure, restitution targets, collision time, integrator."""

    closure: Literal["mp", "cd"] = "mp"
    """Spring-dashpot closure of the normal contact: ``mp`` (Miranda-Palmore, Eq. 24) or
    ``cd`` (Capecelatro-Desjardins, Eq. 16)."""
    restitution: str | RestitutionTableConfig = "grant-tabakoff"
    """``'grant-tabakoff'``, ``'forder'``, ``'EN[,ET]'``, ``'table:FILE.csv'`` (relative to the
    case file) or an inline table ``{angle_deg = [...], e_n = [...], e_t = [...]}``."""
    max_overlap_fraction: Annotated[float, Field(gt=0, lt=MAX_OVERLAP_FRACTION)] = Field(
        0.1, json_schema_extra={"unit": "1"})
    """Largest overlap of a normal impact, as a fraction of the particle diameter, in
    ``(0, MAX_OVERLAP_FRACTION)``: it sets the collision time ``t_col = pi f d / v_0n`` of each
    impact (Eq. 54)."""
    tangential: Literal["spring-dashpot", "coulomb"] = "spring-dashpot"
    """Tangential force of a wall contact: ``spring-dashpot`` (Eq. 13 closed from the target
    ``e_T``, the seed's; capped where ``friction_coefficient`` is set) or ``coulomb`` (Eq. 14,
    ``F_t = -mu_f |F_n| t`` with ``friction_coefficient``: friction against the slip from the
    onset until it stops, then none; the ``e_T`` target is then Eq. 14's closed form, the
    restitution's ``e_T`` is not used). ``coulomb`` needs the ``exact`` integrator; in its
    two-contact pieces (a particle on two walls at once) the friction is applied at each
    piece's end, first order (``docs/impact.md``)."""
    friction_coefficient: Annotated[float, Field(ge=0)] | None = Field(
        None, json_schema_extra={"unit": "1"})
    """Coulomb friction coefficient ``mu_f`` of Eq. 14: of the pure law with ``tangential =
    'coulomb'`` (needed there), else a cap on the tangential spring-dashpot: where its force
    would exceed ``mu_f max(F_n, 0)`` the particle slides under ``-mu_f F_n`` against its slip
    (``docs/concave_contacts.md``). Unset: no cap, the seed's model (whose Grant & Tabakoff
    targets ``e_T`` imply more tangential loss than ``mu_f`` of quartz on steel, about
    0.3-0.5, allows at most angles). The cap is of the ``exact`` integrator's one-contact
    pieces; ``paper``, ``verlet`` and two-contact pieces keep the spring uncapped."""
    integrator: Literal["exact", "paper", "verlet"] = "exact"
    """``exact`` (closed-form pieces, any step) or, for comparison, ``paper`` (the first-order
    scheme of Section VIII) and ``verlet`` (velocity Verlet), both sub-stepped at
    ``t_col / steps_per_contact`` inside the flight step."""
    steps_per_contact: Annotated[float, Field(ge=1)] = Field(30.0,
                                                            json_schema_extra={"unit": "1"})
    """Sub-steps per collision time ``t_col``: of ``paper`` and ``verlet``; of ``exact`` on a
    vertex (whose normal turns) and under a moving gas or gravity; ``exact`` pieces on a face
    otherwise last as long as the face stays the contact feature
    (:mod:`particle_erosion.contact.face_pieces`). At least 3 for ``paper`` and 2.5 for
    ``verlet`` (below, their rebound is faster than the impact); a run's summary warns where
    they may still gain energy (``paper`` below ``3 + 2.6 e / (1 - e)`` for targets up to
    ``e``, ``verlet`` below 10)."""
    lead_steps: Annotated[float, Field(ge=0)] = Field(16.0, json_schema_extra={"unit": "1"})
    """How far an ``exact`` contact may run past the end of the step it is in, in steps of
    that step's length: the contact is resolved to its end (at most this far ahead) instead of
    being cut at each step's end, and the particle waits out its lead in the next steps
    (``docs/contact_lead.md``). 0 cuts every contact at each step's end. ``paper`` and
    ``verlet`` always stop at the step's end."""

    @field_validator("restitution", mode="before")
    @classmethod
    def _restitution_table(cls, value):
        return _inline(RestitutionTableConfig, value)

    @field_validator("restitution")
    @classmethod
    def _restitution(cls, value, info: ValidationInfo):
        if isinstance(value, str):
            return _restitution_text(value, info)
        return value

    @model_validator(mode="after")
    def _coulomb(self) -> ContactConfig:
        if self.tangential == "coulomb" and self.friction_coefficient is None:
            raise ValueError("friction_coefficient: needed with tangential = 'coulomb' (a "
                             "number >= 0)")
        if self.tangential == "coulomb" and self.integrator != "exact":
            raise ValueError(f"tangential: 'coulomb' is not allowed with integrator = "
                             f"{self.integrator!r}; Eq. 14 on walls is solved by the exact "
                             "integrator only")
        return self

    @model_validator(mode="after")
    def _integrator_steps(self) -> ContactConfig:
        try:
            check_steps_per_contact("contact.steps_per_contact", self.integrator,
                                    self.steps_per_contact)
        except InputError as err:
            raise ValueError(f"{_message(err)} (contact.integrator = "
                             f"{self.integrator!r})") from None
        return self


class TargetTable(Strict):
    """A user's target material (SI units; hardness numbers in kgf/mm^2, as tabulated)."""

    name: str = "user target"
    """The material's name, shown in the outputs."""
    density: Positive = Field(json_schema_extra={"unit": "kg/m^3"})
    """Density of the target."""
    vickers_hardness: Positive = Field(json_schema_extra={"unit": "kgf/mm^2"})
    """Vickers hardness HV."""
    brinell_hardness: Positive = Field(json_schema_extra={"unit": "kgf/mm^2"})
    """Brinell hardness HB (the E/CRC model's)."""
    yield_strength: Positive | None = Field(None, json_schema_extra={"unit": "Pa"})
    """Tensile yield strength (Bitter's elastic load limit); unset: Bitter does not apply."""
    youngs_modulus: Positive | None = Field(None, json_schema_extra={"unit": "Pa"})
    """Young's modulus (Bitter's elastic-limit terms)."""
    poisson_ratio: Annotated[float, Field(ge=0, lt=0.5)] | None = Field(
        None, json_schema_extra={"unit": "1"})
    """Poisson's ratio (Bitter's elastic-limit terms)."""
    dnv_row: str | None = None
    """Row of DNVGL-RP-O501 Table 3-1 that stands for the alloy; unset: DNV does not
    apply."""
    bitter_deformation_factor: Positive | None = Field(None, json_schema_extra={"unit": "J/m^3"})
    """Bitter's deformation wear factor ``epsilon``; unset: Bitter does not apply."""
    bitter_cutting_factor: Positive | None = Field(None, json_schema_extra={"unit": "J/m^3"})
    """Bitter's cutting wear factor ``Q``."""
    source: str = "case file"
    """Where the values come from, shown in the outputs."""

    @field_validator("dnv_row")
    @classmethod
    def _dnv_row(cls, value):
        from particle_erosion.erosion.dnv import MATERIALS

        if value is not None and value not in MATERIALS:
            raise ValueError("must be a row of DNVGL-RP-O501 Table 3-1: " + ", ".join(MATERIALS))
        return value


class ParticleTable(Strict):
    """A user's particle material (SI units)."""

    name: str = "user particle"
    """The material's name, shown in the outputs."""
    density: Positive = Field(json_schema_extra={"unit": "kg/m^3"})
    """Density of the particle material (the erosion models'; the trajectories use
    ``particles.density``)."""
    shape: Literal["sharp", "semi-rounded", "fully-rounded"]
    """Angularity class of the E/CRC model."""
    youngs_modulus: Positive | None = Field(None, json_schema_extra={"unit": "Pa"})
    """Young's modulus (Bitter's elastic-limit terms)."""
    poisson_ratio: Annotated[float, Field(ge=0, lt=0.5)] | None = Field(
        None, json_schema_extra={"unit": "1"})
    """Poisson's ratio (Bitter's elastic-limit terms)."""
    silica: bool = False
    """Crystalline SiO2 (quartz): the erodent of the constants of Grant & Tabakoff, DNV and
    Oka, which apply to no other particle."""
    source: str = "case file"
    """Where the values come from, shown in the outputs."""


def _preset(kind: str, value):
    from particle_erosion.erosion import materials

    names = materials.TARGETS if kind == "target" else materials.PARTICLES
    if isinstance(value, str) and value not in names:
        raise ValueError("must be a preset (" + ", ".join(names) + ") or an inline table")
    return value


class ErosionConfig(Strict):
    """Erosion target and particle materials of the models (``particle-erosion compare``).

    ``target`` and ``particle`` are preset names (``particle-erosion models`` lists them) or
    inline tables; unset, they are 2024-T3 aluminium and quartz sand (Grant & Tabakoff's pair).
    ``target_density`` (the depth of erosion) defaults to the target's density.
    """

    form: Literal["paper", "original"] = "paper"
    """Angle function of Grant & Tabakoff's correlation: the paper's (Eq. 44) or Grant &
    Tabakoff's original."""
    target_density: Positive = Field(2780.0, json_schema_extra={"unit": "kg/m^3"})
    """Density of the target, which turns eroded mass into depth; default the target's
    density (2024 aluminium: 2780); given with ``target``, the two must agree."""
    span: Positive = Field(1.0, json_schema_extra={"unit": "m"})
    """Depth of the 2D case (wall span) the mass flow rate stands for: an element's area is
    its length times ``span``."""
    target: str | TargetTable | None = None
    """The eroded wall material: a preset name or an inline table; unset: 2024-T3
    aluminium."""
    particle: str | ParticleTable | None = None
    """The erodent's material for the models: a preset name or an inline table; unset:
    quartz sand."""

    @field_validator("target", mode="before")
    @classmethod
    def _target_table(cls, value):
        return _inline(TargetTable, value)

    @field_validator("particle", mode="before")
    @classmethod
    def _particle_table(cls, value):
        return _inline(ParticleTable, value)

    @field_validator("target")
    @classmethod
    def _target(cls, value):
        return _preset("target", value)

    @field_validator("particle")
    @classmethod
    def _particle(cls, value):
        return _preset("particle", value)

    @model_validator(mode="before")
    @classmethod
    def _density_of_target(cls, data):
        """Without ``target_density``, the target's; with both, they must agree."""
        if not isinstance(data, dict) or data.get("target") is None:
            return data
        spec = data["target"]
        if isinstance(spec, str):
            from particle_erosion.erosion.materials import TARGETS

            if spec not in TARGETS:
                return data   # the field check reports it
            rho = TARGETS[spec].density
        elif isinstance(spec, dict) and isinstance(spec.get("density"), int | float):
            rho = float(spec["density"])
        else:
            return data
        given = data.get("target_density")
        if given is None:
            return {**data, "target_density": rho}
        if isinstance(given, int | float) and not math.isclose(float(given), rho, rel_tol=1e-9):
            raise ValueError(f"erosion.target_density {given!r} disagrees with the density "
                             f"{rho:g} kg/m^3 of erosion.target; give one of them")
        return data


class RunConfig(Strict):
    """When the run ends, its time step, its outputs and its engine."""

    end_time: Positive | None = Field(None, json_schema_extra={"unit": "s"})
    """Simulated time at which the run stops; unset: when every parcel has been injected and
    none is left moving in the domain."""
    max_steps: Annotated[int, Field(gt=0)] = Field(2_000_000, json_schema_extra={"unit": "1"})
    """Cap on the time steps (the run then stops with status ``stopped at max_steps``)."""
    diameter_fraction_per_step: Positive = Field(0.5, json_schema_extra={"unit": "1"})
    """Largest travel in one step at the largest speed, in smallest particle diameters."""
    drag_time_fraction: Positive = Field(0.2, json_schema_extra={"unit": "1"})
    """The step is at most this fraction of the shortest drag relaxation time."""
    seed: int = Field(1, json_schema_extra={"unit": "1"})
    """Seed of the random generator of the injection (positions and diameters): the same seed
    gives the same particles."""
    backend: Literal["numba"] = "numba"
    """The engine: ``numba``, the compiled one (the only one; the NumPy ensemble path was
    retired, ``docs/architecture.md``)."""
    output_interval: Positive | None = Field(None, json_schema_extra={"unit": "s"})
    """Simulated time between checkpoints (the particle ledger and ``run.h5`` rewritten);
    unset: only at the end."""
    trajectories: Annotated[int, Field(ge=0)] = Field(40, json_schema_extra={"unit": "1"})
    """Parcels whose paths are kept (the first ones injected) for the figures."""
    stall_speed: NonNegative = Field(0.01, json_schema_extra={"unit": "m/s"})
    """Particles slower than this are stalled (at rest in a stagnant gas): counted in the
    domain and not waited for."""

    @field_validator("backend", mode="before")
    @classmethod
    def _only_numba(cls, value):
        if value != "numba":
            why = "the NumPy ensemble path was retired" if value == "numpy" else "no such engine"
            raise ValueError(f'{why}: only "numba" exists now')
        return value


class TracksConfig(Strict):
    """Full trajectories of some parcels, written as VTK polylines (``tracks.vtp``): every
    ``every``-th time step, for ``sample`` parcels spread evenly over the injection order and
    the parcel ids ``particles`` (:mod:`particle_erosion.tracks`). Off by default."""

    every: Annotated[int, Field(gt=0)] = Field(10, json_schema_extra={"unit": "1"})
    """A track point every this many time steps."""
    sample: Annotated[int, Field(ge=0)] = Field(0, json_schema_extra={"unit": "1"})
    """Parcels tracked, spread evenly over the injection order (0: none)."""
    particles: list[Annotated[int, Field(ge=0)]] = Field([], json_schema_extra={"unit": "1"})
    """Parcel ids (injection order, from 0) tracked besides the sample."""


class OutputConfig(Strict):
    """Outputs beyond the standard ones."""

    tracks: TracksConfig = TracksConfig()
    """Full trajectories of chosen or sampled parcels (``tracks.vtp``)."""


PARCEL_WEIGHT_TOL = 1e-9
"""Largest relative departure of the parcel weight from one (1) a case with particle-particle
collisions accepts (round-off of ``real_rate / parcel_rate``)."""


class CollisionsConfig(Strict):
    """Particle-particle contacts (the seed's Eq. 2 ``F_p^C``, Section IV): the spring-dashpot
    of Eqs. 12-13 between two particles, with the reduced mass ``m* = m_a m_b / (m_a + m_b)``
    in the closures (``contact/pair.py``, ``docs/pair_contacts.md``). Off by default. Soft-sphere
    contacts are between real particles: a case with collisions needs one particle per parcel
    (``injection.parcel_rate`` unset). In the ensemble engine with or without ``[[walls]]``
    (``engine/pairs.py``), sides of every kind: a ``wall`` side is a wall as ``[[walls]]``
    are; a ``symmetry`` side mirrors a centre that crossed it after the step, once the
    body's pair contacts have ended (``docs/pair_contacts.md``)."""

    enabled: bool = False
    """Particle-particle contacts on or off."""
    closure: Literal["mp", "cd"] = "mp"
    """Normal closure of a pair contact, with ``m = m*``: ``mp`` (Eq. 24) or ``cd``
    (Eq. 16)."""
    restitution: str | RestitutionTableConfig = "0.9"
    """Targets of a pair contact, separate from the wall's ``contact.restitution`` and given as
    it is: constant ``'EN[,ET]'`` in (0, 1] (``e_T = e_N`` when one is given), ``'grant-tabakoff'``,
    ``'forder'``, ``'table:FILE.csv'`` (relative to the case file) or an inline table
    ``{angle_deg = [...], e_n = [...], e_t = [...]}``. A pair's impact angle is that between the
    relative velocity ``v_b - v_a`` and the contact plane at the onset (90 deg head-on)."""
    tangential: Literal["spring-dashpot", "coulomb"] = "spring-dashpot"
    """Tangential force of a pair contact: ``spring-dashpot`` (Eq. 13, closed from ``e_T``) or
    ``coulomb`` (Eq. 14, ``F_t = -mu_f |F_n| t`` with ``friction_coefficient``: friction
    against the tangential relative velocity until it vanishes, then none; ``e_T`` is then
    Eq. 14's, the target's ``e_T`` is not used). Binary contacts in closed form from the onset;
    clusters sub-stepped (``docs/pair_contacts.md``)."""
    friction_coefficient: Annotated[float, Field(ge=0)] | None = Field(
        None, json_schema_extra={"unit": "1"})
    """``mu_f`` of Eq. 14; needed with ``tangential = 'coulomb'``, not allowed otherwise."""
    max_overlap_fraction: Annotated[float, Field(gt=0, lt=MAX_OVERLAP_FRACTION)] = Field(
        0.1, json_schema_extra={"unit": "1"})
    """Largest overlap of an elastic pair contact, as a fraction of the smaller diameter of the
    two: it sets each pair's collision time ``t_col = pi f min(d_a, d_b) / v_0n`` from its
    normal approach speed (Eq. 54)."""
    closing_speed: NonNegative = Field(0.0, json_schema_extra={"unit": "m/s"})
    """Least normal speed a pair contact's spring-dashpot is closed from (Eqs. 53/54 with
    ``max(v_0n, v_cluster, closing_speed)``; wall members of a cluster take the cluster's):
    as DEM codes fix a stiffness from the largest expected impact speed, so that slow
    contacts pressed by a dense stream are not soft. ``e_N`` of a linear spring-dashpot does
    not depend on it; it makes contacts stiffer and shorter (more sub-steps in clusters).
    0: each contact from its own speed (``docs/pair_contacts.md``)."""

    @field_validator("restitution", mode="before")
    @classmethod
    def _number_as_text(cls, value):
        if isinstance(value, int | float) and not isinstance(value, bool):
            return str(value)
        return _inline(RestitutionTableConfig, value)

    @field_validator("restitution")
    @classmethod
    def _restitution(cls, value, info: ValidationInfo):
        if isinstance(value, str):
            return _restitution_text(value, info, "collisions.restitution")
        return value

    @model_validator(mode="after")
    def _friction(self) -> CollisionsConfig:
        mu = self.friction_coefficient
        if self.tangential == "coulomb" and mu is None:
            raise ValueError("friction_coefficient: needed with tangential = 'coulomb' (a "
                             "number >= 0)")
        if self.tangential != "coulomb" and mu is not None:
            raise ValueError(f"friction_coefficient: {mu!r} is used only with tangential = "
                             "'coulomb'")
        return self


class CaseConfig(Strict):
    """A whole ensemble case."""

    name: str = "case"
    """The case's name: the default output folder is ``results/<name>``; the summary and
    the figures show it."""
    description: str = ""
    """One line about the case (``particle-erosion cases`` shows it)."""
    run: RunConfig = RunConfig()
    domain: DomainConfig
    gas: GasConfig = GasConfig()
    particles: ParticlesConfig = ParticlesConfig()
    injection: InjectionConfig
    contact: ContactConfig = ContactConfig()
    erosion: ErosionConfig = ErosionConfig()
    walls: list[Wall] = []
    """The walls the particles hit (``[[walls]]``, one table per wall); their segments are
    the erosion elements."""
    output: OutputConfig = OutputConfig()
    """Optional outputs beyond the standard ones: full trajectories (``[output.tracks]``)."""
    collisions: CollisionsConfig = CollisionsConfig()
    """Particle-particle contacts (``[collisions]``); off by default."""

    @model_validator(mode="after")
    def _collisions_need_real_particles(self) -> CaseConfig:
        if not self.collisions.enabled:
            return self
        from particle_erosion.injection import mean_cube

        inj = self.injection
        mean_mass = self.particles.density * math.pi / 6.0 * mean_cube(self.particles.diameter)
        real_rate = inj.mass_flow_rate / mean_mass
        weight = real_rate / (inj.parcel_rate if inj.parcel_rate is not None else real_rate)
        if abs(weight - 1.0) > PARCEL_WEIGHT_TOL:
            raise ValueError(
                f"injection: a parcel weight of {weight:.10g} real particles per parcel "
                f"(injection.parcel_rate = {inj.parcel_rate:g} 1/s, real rate "
                f"{real_rate:.6g} 1/s) is not allowed with collisions.enabled = true; "
                "soft-sphere contacts are between real particles: leave "
                "injection.parcel_rate unset (one particle per parcel)")
        return self

    @model_validator(mode="after")
    def _gas_flow(self) -> CaseConfig:
        g = self.gas
        if g.inlet_velocity > 0.0:
            if g.model == "vacuum":
                raise ValueError(f"gas.inlet_velocity: {g.inlet_velocity:g} m/s needs a gas; "
                                 "gas.model is 'vacuum'")
            if g.density <= 0.0:
                raise ValueError("gas.density: a computed flow needs a density > 0")
            if tuple(g.velocity) != (0.0, 0.0):
                raise ValueError("gas.velocity/inlet_velocity: give one of them, the uniform "
                                 f"velocity {list(g.velocity)} or the computed flow's inlet "
                                 "velocity")
            if not any(getattr(self.domain, s) == "inlet"
                       for s in ("left", "right", "bottom", "top")):
                raise ValueError("gas.inlet_velocity: a computed flow needs a domain side of "
                                 "kind 'inlet'")
            open_walls = [w.name for w in self.walls
                          if isinstance(w, PolylineWall | FileWall) and not w.closed]
            if open_walls:
                raise ValueError(
                    f"gas.inlet_velocity: {g.inlet_velocity:g} m/s computes a gas flow, whose "
                    "solver holds only closed walls (polygons) at rest, and the gas would "
                    f"flow through the open wall(s) {open_walls}: make them closed walls "
                    "(closed = true, a polygon with some thickness), make the duct's walls "
                    "domain sides of kind 'wall', or set gas.inlet_velocity = 0")
        return self

    @model_validator(mode="after")
    def _injector_inside(self) -> CaseConfig:
        check_injector_inside(self.injection, self.domain)
        names = [w.name for w in self.walls]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"walls.name: {sorted(dup)} used more than once")
        return self


INSIDE_TOL_REL = 1e-12
"""An injector's end may lie this far (times the domain's larger side) outside a bound and
still count as on it (round-off of ``position +- width / 2``; dimensionless)."""


def injector_direction(inj: InjectionConfig) -> tuple[float, float]:
    """Unit vector along the injector line, as ``inj.orientation`` says: ``(0, 1)`` vertical,
    ``(1, 0)`` horizontal, ``across`` the one of them across the velocity's dominant axis
    (vertical when ``|vx| >= |vy|``, so for a zero velocity too), ``perpendicular``
    ``(-v_y, v_x) / |v|`` (``(0, 1)`` for a zero velocity)."""
    vx, vy = inj.velocity
    kind = inj.orientation
    if kind == "across":
        kind = "vertical" if abs(vx) >= abs(vy) else "horizontal"
    if kind == "vertical":
        return 0.0, 1.0
    if kind == "horizontal":
        return 1.0, 0.0
    speed = math.hypot(vx, vy)
    return (-vy / speed, vx / speed) if speed > 0.0 else (0.0, 1.0)


def injector_ends(inj: InjectionConfig) -> tuple[tuple[float, float], tuple[float, float]]:
    """The two ends (m) of the injector line: ``position -+ width / 2`` along
    :func:`injector_direction`, the direction :func:`particle_erosion.injection.plan_injection`
    lays it."""
    ax, ay = injector_direction(inj)
    h = 0.5 * inj.width
    px, py = inj.position
    return (px - h * ax, py - h * ay), (px + h * ax, py + h * ay)


def check_injector_inside(inj: InjectionConfig, dom: DomainConfig) -> None:
    """Raise ``ValueError`` naming the end and the bound where the injector line leaves the
    domain; a line on the domain's boundary (an inlet side) is inside. A ``fill`` injection
    has no line: nothing to check."""
    if inj.kind == "fill":
        return
    (x0, x1), (y0, y1) = dom.x, dom.y
    tol = INSIDE_TOL_REL * max(x1 - x0, y1 - y0)
    for which, (ex, ey) in zip(("first", "second"), injector_ends(inj), strict=True):
        for coord, value, bound, name, outside in (
                ("x", ex, x0, "xmin", ex < x0 - tol), ("x", ex, x1, "xmax", ex > x1 + tol),
                ("y", ey, y0, "ymin", ey < y0 - tol), ("y", ey, y1, "ymax", ey > y1 + tol)):
            if outside:
                ax, ay = injector_direction(inj)
                raise ValueError(
                    f"injection.position/width: the injector line from position "
                    f"{list(inj.position)} with width {inj.width:g} m, laid along "
                    f"({ax:.6g}, {ay:.6g}) (orientation {inj.orientation!r}, velocity "
                    f"{list(inj.velocity)}), has its {which} end at "
                    f"({ex:.6g}, {ey:.6g}), {coord} = {value:.6g} beyond the domain's {name} "
                    f"= {bound:g}; both ends must lie in x = {list(dom.x)}, y = {list(dom.y)} "
                    "(the boundary included; injection.orientation sets the line's direction)")


def _set_nested(data: dict, dotted: str, raw: str) -> None:
    keys = dotted.split(".")
    if not all(keys):
        raise InputError("--set", f"{dotted}={raw}", "must be key=value with a dotted key, "
                         "e.g. injection.parcels=500")
    node = data

    def child_index(node: list, k: str) -> int:
        if not k.isdigit() or int(k) >= len(node):
            raise InputError(f"--set {dotted}", raw, f"{k!r} must index the {len(node)} "
                             f"entries of the list (0 to {len(node) - 1})")
        return int(k)

    for k in keys[:-1]:
        if isinstance(node, list):
            node = node[child_index(node, k)]
        else:
            node = node.setdefault(k, {})
        if not isinstance(node, dict | list):
            raise InputError(f"--set {dotted}", raw, f"{k!r} is not a table")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare string
    last = keys[-1]
    if isinstance(node, list) and last == str(len(node)):
        node.append(value)   # walls.N = {...} adds a wall
    elif isinstance(node, list):
        node[child_index(node, last)] = value
    else:
        node[last] = value


UNION_TAGS = {"constant", "lognormal", "rosin-rammler", "naca", "file", "polyline"}
"""Discriminator values pydantic puts in an error's location; not keys of the file."""


class CaseError(InputError):
    """A case-file error whose message already names the key and the value."""

    def __init__(self, source: str, message: str) -> None:
        super().__init__(source, None, message)
        self.message = f"{source}: {message}"

    def __str__(self) -> str:
        return self.message


def _error_from_validation(err: ValidationError, source: str) -> InputError:
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first["loc"]
                   if not str(p).startswith("function-") and str(p) not in UNION_TAGS)
    msg = first["msg"].removeprefix("Value error, ")
    value = first.get("input")
    if first["type"] == "extra_forbidden":
        return InputError(f"{source}: {loc}", value, "unknown key")
    if first["type"] == "missing":
        return InputError(f"{source}: {loc}", None, "required key is missing")
    if first["type"] == "value_error" and isinstance(value, dict):
        # a check across keys: its message names them and their values
        return CaseError(f"{source}: {loc}" if loc else source, msg)
    if isinstance(value, dict):
        value = "{...}"
    return InputError(f"{source}: {loc}" if loc else source, value, msg)


def resolve_case_path(name_or_path: str) -> Path:
    """A built-in case name (``cascade``) or a path to a TOML file."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.is_file():
        if not p.is_file():
            raise InputError("CASE", name_or_path, "no such file")
        return p
    builtin = case_path(name_or_path)
    if not builtin.is_file():  # a folder of that name (a run's --out) is not a case either
        from particle_erosion.cases import list_cases

        raise InputError("CASE", name_or_path,
                         "must be a .toml file or a built-in case: " + ", ".join(list_cases()))
    return builtin


def load_run_config(name_or_path: str, overrides: list[str] | tuple[str, ...] = ()
                    ) -> tuple[CaseConfig, Path]:
    """Read, override and validate a case. Returns the config and the file it came from."""
    path = resolve_case_path(name_or_path)
    try:
        with path.open("rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as err:
        raise InputError(str(path), "TOML", f"is not valid TOML: {err}") from None
    except UnicodeDecodeError as err:
        raise CaseError(str(path), f"is not a text file (byte {err.start} is not UTF-8): a "
                        "case file is TOML text") from None
    cfg = load_run_config_from_dict(data, overrides, base_dir=path.parent, source=path.name)
    return cfg, path


def load_run_config_from_dict(data: Mapping, overrides: list[str] | tuple[str, ...] = (), *,
                              base_dir: Path | None = None, source: str = "case"
                              ) -> CaseConfig:
    """Override and validate a case given as the content of a case file (a dict of tables,
    as ``tomllib.load`` returns it).

    Parameters
    ----------
    data : Mapping
        The case's tables; not changed (the overrides go into a copy).
    overrides : sequence of str
        ``"key=value"`` items, as ``--set`` takes them.
    base_dir : Path, optional
        Folder that relative paths of the case (``table:FILE``) are taken from; default the
        current folder.
    source : str
        Name of the case in error messages.

    Raises
    ------
    InputError
        A key that is unknown, missing or out of range, named with its value.
    """
    if not isinstance(data, Mapping):
        raise InputError(source, type(data).__name__,
                         "must be a dict of the case file's tables")
    data = copy.deepcopy(dict(data))
    if "paper" in data and "domain" not in data:
        raise CaseError(source, "is the paper's single-impact validation suite, not an "
                        "ensemble case: run it with `particle-erosion reproduce`")
    for item in overrides:
        if "=" not in item:
            raise InputError("--set", item, "must be key=value, e.g. injection.parcels=500")
        key, raw = item.split("=", 1)
        _set_nested(data, key.strip(), raw.strip())
    context = {"base_dir": Path.cwd() if base_dir is None else Path(base_dir)}
    try:
        cfg = CaseConfig.model_validate(data, context=context)
    except ValidationError as err:
        raise _error_from_validation(err, source) from None
    check_walls_reach_domain(cfg, context["base_dir"])
    return cfg


def check_walls_reach_domain(cfg: CaseConfig, base_dir: Path) -> None:
    """Refuse, naming it, a wall (or a repeat of one) wholly outside the domain: the
    particles never reach it. (Checked for case files; a ``CaseConfig`` built in code may
    hold such a wall, as tests do to have a wall that nothing hits.)"""
    from particle_erosion.geometry.case_walls import _body_walls

    (x0, x1), (y0, y1) = cfg.domain.x, cfg.domain.y
    for spec in cfg.walls:
        for w in _body_walls(spec, base_dir):
            lo, hi = w.points.min(axis=0), w.points.max(axis=0)
            if hi[0] < x0 or lo[0] > x1 or hi[1] < y0 or lo[1] > y1:
                raise InputError(f"walls[{w.name!r}]", f"[{lo[0]:g}, {hi[0]:g}] x "
                                 f"[{lo[1]:g}, {hi[1]:g}] m", "lies wholly outside the domain "
                                 f"x = {list(cfg.domain.x)}, y = {list(cfg.domain.y)}: a wall "
                                 "must reach into it")
