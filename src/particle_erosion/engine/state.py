"""The compiled engine's state and inputs as named containers.

The entry kernels (:func:`~particle_erosion.engine.particle_step.advance`,
:func:`~particle_erosion.engine.driver.run_steps`,
:func:`~particle_erosion.engine.hot_slots.settle_slots`) take a few of these instead of their
arrays one by one: the walls, the distance grid, the cell grid, the particles, their contact
slots, the gas, the contact model, and for ``run_steps`` the injection plan, the domain's
sides, the run's parameters and what a call records. Each is a :class:`typing.NamedTuple` of
float64/int64 arrays and scalars (the particles' status ``int8`` and contact flag ``bool``, as
:class:`~particle_erosion.particles.ParticleArrays` holds them): Numba types it as a named
tuple, reads a field by name at no cost (the fields are the arrays themselves, not copies),
and caches the kernels that take it because the class is importable from here. The
:class:`~particle_erosion.engine.stepper.Stepper` makes them once, from its buffers; a field
that changes in a run is an array changed in place, or a scalar replaced with
``_replace`` where it changes (``Gas.uniform``). ``docs/engine_state.md`` says why named
tuples and what they cost.

Keep each field's type fixed (its dtype, dimensions and layout, ``int`` or ``float``): a kernel
is compiled once per signature, and a container with another field type is another signature.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Walls(NamedTuple):
    """The wall segments and vertices (``engine.tables.wall_tables``, one row per segment and
    per vertex: vertex ``k`` starts segment ``k``) and their owners."""

    a: np.ndarray
    """Start of each segment (m), (n_segments, 2)."""
    b: np.ndarray
    """End of each segment (m), (n_segments, 2)."""
    tang: np.ndarray
    """Unit tangent ``(b - a) / length``, (n_segments, 2)."""
    normal: np.ndarray
    """Unit normal of each segment (its free side for a closed wall), (n_segments, 2)."""
    length: np.ndarray
    """Length of each segment (m)."""
    seg_closed: np.ndarray
    """1 where the segment belongs to a closed wall (one-sided), int64."""
    end_vertex: np.ndarray
    """The vertex at each segment's end, int64."""
    vert: np.ndarray
    """Vertices (m), (n_vertices, 2)."""
    v_in: np.ndarray
    """Segment ending at each vertex (-1: none), int64."""
    v_out: np.ndarray
    """Segment starting at each vertex (-1: none), int64."""
    v_closed: np.ndarray
    """1 where the vertex belongs to a closed wall, int64."""
    n_mid: np.ndarray
    """Sum of the normals of a vertex's segments, (n_vertices, 2)."""
    element_of: np.ndarray
    """Wall element (the primary walls' segment) of each collision segment, int64."""
    wall_of: np.ndarray
    """Wall of each primary element, int64."""


class DistanceField(NamedTuple):
    """The walls' distance grid (``geometry.distance_grid.DistanceGrid``): the broad phase."""

    values: np.ndarray
    """Distance to the nearest wall at each node (m), (nx, ny)."""
    lower: np.ndarray
    """Position of node (0, 0) (m), (2,)."""
    spacing: float
    """Node spacing (m)."""


class Cells(NamedTuple):
    """The cell grid of candidate segments (``engine.tables.CellGrid``, CSR)."""

    lower: np.ndarray
    """Lower corner of cell (0, 0) (m), (2,)."""
    cell: float
    """Cell size (m)."""
    nx: int
    """Cells along x."""
    ny: int
    """Cells along y."""
    start: np.ndarray
    """``items[start[c]:start[c + 1]]`` are cell ``c``'s segments, int64."""
    items: np.ndarray
    """Segments of the cells, int64."""


class Particles(NamedTuple):
    """The particles' state (``ParticleArrays``, by id) that the kernels move."""

    x: np.ndarray
    """Centres (m), (n, 2)."""
    v: np.ndarray
    """Velocities (m/s), (n, 2)."""
    diam: np.ndarray
    """Diameters (m)."""
    mass: np.ndarray
    """Masses (kg)."""
    density: float
    """Particle material density (kg/m^3)."""
    status: np.ndarray
    """``particles.ACTIVE`` etc., int8."""
    remaining: np.ndarray
    """Time each has left in the step (s; minus a lead, ``Stepper.remaining``)."""
    drag_k: np.ndarray
    """Factors of the drag rate (columns ``DRAG_K_*`` of ``engine.layout``), (n, 2)."""
    t_inject: np.ndarray
    """Injection time (s)."""
    exit_side: np.ndarray
    """Side each left the domain by (``domain.SIDES`` index, -1: none), int8."""


class Contacts(NamedTuple):
    """The particles' contact slots (``ParticleArrays``: ``[i, slot, ...]``, two slots)."""

    in_contact: np.ndarray
    """Whether each particle has a contact slot open, bool."""
    slots: np.ndarray
    """Open slots of each particle (0, 1 or 2), int64."""
    element: np.ndarray
    """Wall element of each slot, int64 (n, 2)."""
    wall: np.ndarray
    """Wall of each slot, int64 (n, 2)."""
    normal: np.ndarray
    """Contact normal, (n, 2, 2)."""
    stretch: np.ndarray
    """Tangential spring stretch (m), (n, 2, 2)."""
    v_in: np.ndarray
    """Velocity at onset (m/s), (n, 2, 2)."""
    n_in: np.ndarray
    """Normal at onset, (n, 2, 2)."""
    x_in: np.ndarray
    """Centre at onset (m), (n, 2, 2)."""
    steps: np.ndarray
    """Pieces of each slot so far, int64 (n, 2)."""
    cf: np.ndarray
    """The slots' floats (columns ``CF_*`` of ``engine.layout``), (n, 2, CONTACT_FIELDS)."""


class Gas(NamedTuple):
    """The gas at the particles, its properties and gravity."""

    u: np.ndarray
    """Gas velocity at each particle (m/s), (n, 2), frozen over a step."""
    eps: np.ndarray
    """Gas volume fraction at each particle (1)."""
    grav: np.ndarray
    """Gravity (m/s^2), (2,)."""
    density: float
    """Gas density (kg/m^3; 0 in vacuum)."""
    viscosity: float
    """Dynamic viscosity (Pa s)."""
    drag_law: int
    """The drag law's code (``engine.flight.DRAG_LAW_CODES``)."""
    uniform: int
    """1 where every row of ``u`` is the same (only row 0 is read)."""


class GasGrid(NamedTuple):
    """A grid carrier's fields, sampled inside ``run_steps`` (``gas.field.kernel_fields``)."""

    on: int
    """1 where the gas is sampled from these fields at each step, 0 for none."""
    params: np.ndarray
    """``GRID_*`` of ``engine.layout``."""
    u: np.ndarray
    """Gas x velocity at the grid's points (m/s)."""
    v: np.ndarray
    """Gas y velocity (m/s)."""
    eps: np.ndarray
    """Gas volume fraction (1)."""


class Model(NamedTuple):
    """The contact model and the rules of the pieces."""

    closure: int
    """1 for the ``mp`` closure, 0 for the other."""
    rest_kind: int
    """Kind of restitution model (``engine.tables.REST_*``)."""
    rest_tab: np.ndarray
    """Its constants (``engine.tables.restitution_table``)."""
    overlap_frac: float
    """Largest overlap as a fraction of the diameter (0: not set)."""
    t_col_fixed: float
    """A fixed collision time (s; 0: from the closure)."""
    overlap_rule: int
    """1 for the ``general`` overlap rule, 0 for the other."""
    steps_per_contact: float
    """Pieces per collision time."""
    integrator: int
    """Contact integrator: 0 ``exact``, 1 ``paper``, 2 ``verlet``."""
    cos_same: float
    """A feature within this cosine of a slot's normal continues that slot (1)."""
    touch_tol: float
    """Touch tolerance (fraction of the radius)."""
    bisections: int
    """Halvings of each bisection."""
    onset_floor: float
    """Least onset normal speed as a fraction of the speed (1)."""
    expm_degree: int
    """Taylor degree of the matrix exponential."""
    expm_norm: float
    """Inf-norm the matrix is scaled to before its Taylor polynomial."""
    expm_squarings: int
    """Most squarings of the matrix exponential."""
    friction: float
    """Coulomb friction coefficient ``mu_f``: of Eq. (14) where ``tangential`` is 1, else the
    cap on the tangential spring (``inf``: no cap)."""
    tangential: int
    """Tangential law of a one-contact ``exact`` piece: 0 the spring-dashpot (Eq. 13), 1
    Eq. (14) (``contact.coulomb.TANGENTIAL_CODES``)."""


class Plan(NamedTuple):
    """The injection plan (``injection.InjectionPlan``), in injection order."""

    time: np.ndarray
    """Injection times (s), ascending."""
    position: np.ndarray
    """Injection positions (m), (n, 2)."""
    velocity: np.ndarray
    """Injection velocities (m/s), (n, 2)."""
    clear: np.ndarray
    """1 where a parcel enters clear of every wall (the fused steps inject it), int64."""


class Sides(NamedTuple):
    """The domain's box and sides, and the closed walls' polygons (the inside-solid check)."""

    bounds: np.ndarray
    """``xmin, xmax, ymin, ymax`` (m)."""
    kinds: np.ndarray
    """Kind of each side in ``domain.SIDES`` order (``engine.driver.SIDE_*``), int64."""
    poly_pts: np.ndarray
    """Points of the closed walls' polygons, one after the other (m), (k, 2)."""
    poly_start: np.ndarray
    """Polygon ``w`` is ``poly_pts[poly_start[w]:poly_start[w + 1]]``, int64."""


class RunParams(NamedTuple):
    """``run_steps``' parameters of one call."""

    injection_speed: float
    """Largest injection speed (m/s): the time step while parcels are to come."""
    stall_speed: float
    """Particles slower than this (m/s) count as stalled."""
    next_output: float
    """The call stops once the time reaches this (s)."""
    check_every: int
    """Steps between two inside-solid checks."""
    block: int
    """Hot slots taken through a step's phases together (``hot_slots.HOT_BLOCK``)."""
    lead_steps: float
    """How far (in steps) a contact may run past its step's end."""
    max_pieces: int
    """Guard on the pieces one particle may take in a step."""


class Record(NamedTuple):
    """What a ``run_steps`` call records besides the events."""

    exits: np.ndarray
    """Particles that left by each of the four sides, int64."""
    traj_ids: np.ndarray
    """The particles whose positions are kept after each step, int64."""
    traj: np.ndarray
    """Their positions after each step (m; NaN where not in the domain), (k_max, n, 2)."""
    err: np.ndarray
    """Errors (columns ``ERROR_*`` of ``engine.layout``), int64."""
