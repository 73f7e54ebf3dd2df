"""Names of the columns and rows of the ensemble engine's packed arrays.

The compiled kernels (:mod:`particle_erosion.engine.kernels`) take their state and parameters
as float64 and int64 arrays; this module says what each column or row holds and in which unit,
for the kernels, :class:`~particle_erosion.simulation.Simulation`,
:class:`~particle_erosion.particles.ParticleArrays`, the event table and the tests alike.
Every index is a plain module-level ``int``: Numba reads it as a compile-time constant, so a
name costs nothing against a number.

Numba freezes these indices into the kernels that read them, and keys its on-disk cache on
the kernels' own source file only: after an index here changes, the cached kernels are dropped
on the next import of the kernels (:func:`~particle_erosion.kernel_cache.drop_stale_kernels`)
and compiled again.
"""

from __future__ import annotations

# -- the event row ------------------------------------------------------------------------------
# ``ev[block, field, event]``: the kernels write one row per field of each ended contact; the
# rows become the event table's columns of the same name (``events.EVENT_COLUMNS``), the
# integer ones (particle, element, wall, steps) stored as floats.
EVENT_ROW = ("particle", "element", "wall", "t_onset", "t_end", "x_onset", "y_onset",
             "vx_in", "vy_in", "vx_out", "vy_out", "nx", "ny", "work_normal",
             "work_tangential", "max_overlap", "steps", "e_n_target", "e_t_target", "x_end",
             "y_end")
"""Fields of the compiled path's event row, in order (their units: ``events.EVENT_COLUMNS``):
particle id, wall element and wall, onset and end time (s), centre at onset (m), velocity
before and after the contact (m/s), normal at onset, normal and tangential work (J), largest
overlap (m), contact pieces, target restitutions, centre at the contact's end (m)."""

(EV_PARTICLE, EV_ELEMENT, EV_WALL, EV_T_ONSET, EV_T_END, EV_X_ONSET, EV_Y_ONSET, EV_VX_IN,
 EV_VY_IN, EV_VX_OUT, EV_VY_OUT, EV_NX, EV_NY, EV_WORK_NORMAL, EV_WORK_TANGENTIAL,
 EV_MAX_OVERLAP, EV_STEPS, EV_E_N_TARGET, EV_E_T_TARGET, EV_X_END, EV_Y_END) = range(21)
"""Row of each field of :data:`EVENT_ROW` (``EV_X_ONSET:EV_Y_ONSET + 1`` and the other x, y
pairs are adjacent)."""

EVENT_FIELDS = len(EVENT_ROW)
"""Floats per recorded event (21)."""

# -- the contact state ---------------------------------------------------------------------------
# ``cf[i, slot, column]``: the floats of a particle's contact slot (``ParticleArrays.cf``; its
# ``c_<name>`` views are the columns of the same name)
CONTACT_FIELDS = ("e_n", "e_t", "t_col", "k_n", "eta_n", "k_t", "eta_t", "psi_n", "omega_n",
                  "psi_t", "drag_rate", "t_onset", "work_n", "work_t", "max_overlap",
                  "overlap", "face")
"""Columns of the contact state ``cf``, in order."""

CF_E_N = 0
"""Target normal restitution set at onset (1)."""
CF_E_T = 1
"""Target tangential restitution set at onset (1)."""
CF_T_COL = 2
"""Collision-time parameter of the closure (s)."""
CF_K_N = 3
"""Normal spring stiffness (N/m)."""
CF_ETA_N = 4
"""Normal dashpot coefficient (kg/s)."""
CF_K_T = 5
"""Tangential spring stiffness (N/m)."""
CF_ETA_T = 6
"""Tangential dashpot coefficient (kg/s)."""
CF_PSI_N = 7
"""Normal damping rate ``eta_n / (2 m)`` (1/s)."""
CF_OMEGA_N = 8
"""Damped normal angular frequency (rad/s)."""
CF_PSI_T = 9
"""Tangential damping rate (1/s)."""
CF_DRAG_RATE = 10
"""Drag relaxation rate of the particle during the contact, frozen at onset (1/s)."""
CF_T_ONSET = 11
"""Time the contact began (s)."""
CF_WORK_N = 12
"""Work of the normal contact force so far (J)."""
CF_WORK_T = 13
"""Work of the tangential contact force so far (J)."""
CF_MAX_OVERLAP = 14
"""Largest overlap so far (m)."""
CF_OVERLAP = 15
"""Current overlap (m; 0 before the first piece)."""
CF_FACE = 16
"""Segment of the face the contact presses on, ``-1.0`` for a vertex or not yet known
(``contact.face_pieces``)."""

CF_ONSET_CONSTANTS = 10
"""The first ten columns, ``CF_E_N`` .. ``CF_PSI_T``, are the constants set at onset (in the
order ``engine.onset._onset_constants`` returns them)."""

SLOT_VECTORS = 5
"""2-vectors after the contact columns in a slot's row of ``ParticleArrays``' float block:
normal, stretch, velocity, normal and position at onset."""

SLOT_ROW_FLOATS = len(CONTACT_FIELDS) + 2 * SLOT_VECTORS
"""Floats of one contact slot's row in ``ParticleArrays``' float block (27)."""

# -- the time-step parameters -------------------------------------------------------------------
# ``dtp``: ``Simulation._choose_dt``'s inputs for the compiled ``_choose_dt``
(DT_DIAMETER_FRACTION, DT_D_MIN, DT_VACUUM, DT_GAS_MAX_SPEED, DT_RHO_F, DT_MU, DT_DRAG,
 DT_RHO_P, DT_DRAG_TIME_FRACTION, DT_END_TIME) = range(10)
"""Entries of ``dtp``: largest travel per step as a fraction of the diameter (1), smallest
diameter (m), vacuum flag (1.0: no gas), largest gas speed (m/s), gas density (kg/m^3), gas
viscosity (Pa s), drag law (its code in ``engine.flight.DRAG_LAW_CODES``), particle density
(kg/m^3), largest step as a fraction of the drag time (1), end time (s; 0.0: none)."""
DT_PARAMS = 10
"""Length of ``dtp``."""

# -- the fused run's state ---------------------------------------------------------------------
# (its parameters are the named tuple ``engine.state.RunParams``)
ST_TIME, ST_DT = range(2)
"""Entries of ``run_steps``' float state ``st_f``: time (s), time step (s)."""
ST_FLOATS = 2
"""Length of ``st_f``."""

(ST_STEP, ST_PARTICLE_STEPS, ST_NEXT_PARCEL, ST_ACTIVE, ST_EVENTS, ST_ERRORS,
 ST_MOVING) = range(7)
"""Entries of ``run_steps``' integer state ``st_i``: step, particle-steps so far, next parcel
of the injection plan, particles in the domain (``active[:st_i[ST_ACTIVE]]``), events in the
buffer, errors, particles moving at the stall speed or faster after the last step (-1 on
entry)."""
ST_INTS = 7
"""Length of ``st_i``."""

# -- the gas grid's parameters ------------------------------------------------------------------
(GRID_X0, GRID_Y0, GRID_DX, GRID_DY, GRID_NX, GRID_NY, GRID_PERIODIC_X, GRID_PERIODIC_Y,
 GRID_X1, GRID_Y1) = range(10)
"""Entries of ``sample_grid``'s ``gp``: lower corner (m), cell size (m), cells (as floats),
periodic flags (1.0: periodic), upper corner ``x0 + lx``, ``y0 + ly`` (m)."""
GRID_PARAMS = 10
"""Length of ``gp``."""

# -- the hot state ------------------------------------------------------------------------------
# ``hot[row, slot]``: one slot per particle in the domain, contiguous (``run_steps``)
(PX, PY, VX, VY, K0, K1, UX, UY, H, BUD, CON, OX, OY, OVX, OVY, TRAVEL, FAR, LRE) = range(18)
"""Rows of the hot state: position (m), velocity (m/s), drag factors ``rho_f d / mu`` (s/m:
``Re`` per slip speed) and ``18 mu / (rho_p d^2)`` (1/s: the Stokes rate), gas velocity (m/s),
time to fly this step (s), carried clearance (m), in contact (1.0; ``DEAD`` for a slot to
drop), the flight's results (end position, end velocity, travel (m), verdict), and ``ln Re``
carried on straight flights."""
HOT_ROWS = 18
"""Rows of the hot state."""

# -- a hit for advance ---------------------------------------------------------------------------
KNOWN_FRAC, KNOWN_SEGMENT, KNOWN_NX, KNOWN_NY, KNOWN_FACE = range(5)
"""Columns of a hit the swept test found (``settle_slots`` for ``advance``: ``known``):
fraction of the flight's chord, segment, contact normal, face (``-1.0``: a vertex)."""
KNOWN_FIELDS = 5
"""Columns of ``known``."""

# -- the contact features of a query ------------------------------------------------------------
# ``fb[feature, column]``: ``advance``'s buffer of the wall features a centre overlaps
(FEAT_OVERLAP, FEAT_NX, FEAT_NY, FEAT_PX, FEAT_PY, FEAT_VERTEX, FEAT_SEGMENT) = range(7)
"""Columns of a contact feature (``engine.wall_query._features``): overlap (m), contact normal
(from the wall to the centre), closest point on the wall (m), kind (0.0 face, 1.0 vertex),
segment (the face's, or the one a vertex is attributed to)."""
FEATURE_FIELDS = 7
"""Columns of a contact feature."""

# -- per-particle factors ------------------------------------------------------------------------
DRAG_K_RE, DRAG_K_STOKES = range(2)
"""Columns of ``drag_k[i]``: ``rho_f d / mu`` (s/m: ``Re`` per slip speed) and
``18 mu / (rho_p d^2)`` (1/s: the Stokes relaxation rate)."""
DRAG_K_FIELDS = 2
"""Columns of ``drag_k``."""

LOG_RE, LOG_RE_VX, LOG_RE_VY = range(3)
"""Columns of ``run_steps``' ``log_re[i]``: the ``ln Re`` carried on straight flights, and the
velocity (m/s) it belongs to (a particle whose velocity changed since gets it anew)."""
LOG_RE_FIELDS = 3
"""Columns of ``log_re``."""

# -- the restitution table and the error list ---------------------------------------------------
REST_ANGLE, REST_E_N, REST_E_T = range(3)
"""Rows of ``rest_tab`` (``engine.tables.restitution_table``): a table's impact angles (deg;
unused for the constant and polynomial kinds), then the normal and the tangential target
restitution: the constants (column 0), the polynomial coefficients in the impact angle (rad),
or the table's values."""
REST_ROWS = 3
"""Rows of ``rest_tab``."""

ERROR_PARTICLE, ERROR_CODE = range(2)
"""Columns of ``run_steps``' error list ``err``: the particle flagged and the reason's code
(``engine.kernels.ERR_*``)."""
ERROR_FIELDS = 2
"""Columns of ``err``."""
