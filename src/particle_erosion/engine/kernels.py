"""The ensemble engine's compiled kernels, in one namespace (``docs/architecture.md``).

The kernels live in one module per phase of a step, each importing only the phases below it:

- :mod:`~particle_erosion.engine.numerics`: polynomials of the vectorised flight, the matrix
  exponential, interpolation, the compile-time helpers;
- :mod:`~particle_erosion.engine.tables`: the walls, cells and restitution models as the
  kernels' arrays (Python);
- :mod:`~particle_erosion.engine.flight`: the drag rate and the closed-form free flight;
- :mod:`~particle_erosion.engine.gas_sample`: the gas sampled from a grid carrier;
- :mod:`~particle_erosion.engine.wall_query`: candidate segments, the swept surface test, the
  features a particle touches, the clearance to the walls;
- :mod:`~particle_erosion.engine.onset`: a contact's constants at onset (closures,
  restitution, the concave stiffness floor);
- :mod:`~particle_erosion.engine.pieces`: contact pieces (exact propagators, friction, touch
  and face times, two-contact pieces, the paper and verlet sub-steps);
- :mod:`~particle_erosion.engine.event_buffer`: ended contacts written as event rows;
- :mod:`~particle_erosion.engine.particle_step`: one particle's flight and contact pieces to the end
  of its step (:func:`advance`);
- :mod:`~particle_erosion.engine.hot_slots`: the vectorised flight of particles far from walls;
- :mod:`~particle_erosion.engine.driver`: whole steps in one call (:func:`run_steps`).

Kernels are compiled once and cached on disk (``cache=True``). Numba keys each module's cache
on that module's source alone and freezes the globals a kernel reads: importing this module
drops every phase's cached kernels when any phase's source or constants changed
(:func:`~particle_erosion.kernel_cache.drop_stale_kernels`).
"""

from __future__ import annotations

from particle_erosion import kernel_cache as _kernel_cache
from particle_erosion.engine import driver as driver_module
from particle_erosion.engine import event_buffer as event_buffer_module
from particle_erosion.engine import flight as flight_module
from particle_erosion.engine import gas_sample as gas_sample_module
from particle_erosion.engine import hot_slots as hot_slots_module
from particle_erosion.engine import numerics as numerics_module
from particle_erosion.engine import onset as onset_module
from particle_erosion.engine import particle_step as particle_step_module
from particle_erosion.engine import pieces as pieces_module
from particle_erosion.engine import state as state_module
from particle_erosion.engine import wall_query as wall_query_module
from particle_erosion.engine.driver import (  # noqa: F401
    ERR_CORNER,
    ERR_GAS,
    ERR_INSIDE,
    ERR_NONFINITE,
    ERR_OVERDAMPED,
    ERR_PIECES,
    EVENTS_PER_PARTICLE,
    SIDE_INLET,
    SIDE_OUTLET,
    SIDE_PERIODIC,
    SIDE_SYMMETRY,
    SIDE_WALL,
    SPEED_FLOOR,
    STOP_BUFFER,
    STOP_FINISHED,
    STOP_OUTPUT,
    STOP_PYTHON,
    STOP_STEPS,
    _choose_dt,
    _flag,
    run_steps,
    run_workspace,
    sides_scan,
)
from particle_erosion.engine.event_buffer import (  # noqa: F401
    _end_slots,
)
from particle_erosion.engine.flight import (  # noqa: F401
    DRAG_LAW_CODES,
    DRAG_LAWS_STAMP,
    FAST_DRAG_LAWS,
    LOG_RE_FLOOR,
    MAX_DRAG_EXPONENT,
    NEWTON_FACTOR,
    _drag_rate,
    _flight,
    _phi2,
    free_flight,
    relaxation_rate,
    reynolds_per_speed,
    set_log_re,
    stokes_rate,
)
from particle_erosion.engine.gas_sample import (  # noqa: F401
    _axis,
    _bilinear,
    sample_grid,
)
from particle_erosion.engine.hot_slots import (  # noqa: F401
    DEAD,
    FLOWN,
    HOT_BLOCK,
    REFRESH,
    SLOT_ROW_BYTES,
    SLOW,
    _drop_slots,
    _fastest,
    _load_slot,
    _prefetch_particle,
    _row_max,
    _store_slot,
    _take_flight,
    _verdict,
    flight_hot,
    settle_slots,
)
from particle_erosion.engine.layout import EVENT_FIELDS, HOT_ROWS, KNOWN_FIELDS  # noqa: F401
from particle_erosion.engine.numerics import (  # noqa: F401
    EXP_MIN,
    INV_LN2,
    LN2,
    LN2_HI,
    LN2_LO,
    NO_REFCOUNT,
    SQRT2,
    _as_float,
    _as_int,
    _expm,
    _interp,
    _matmul,
    _prefetch,
    _sort_ints,
    exp_poly,
    expm1_neg,
    log_poly,
    phi2_series,
)
from particle_erosion.engine.onset import (  # noqa: F401
    CONTACT_LAWS_STAMP,
    DEG_PER_RAD,
    _concave_floor,
    _onset_constants,
    _open_slot,
    _set_constants,
    restitution_targets,
)
from particle_erosion.engine.particle_step import (  # noqa: F401
    ADVANCE_WS_FLOATS,
    ADVANCE_WS_INTS,
    CORNER_COLLISION_TIMES,
    JAMMED,
    NO_PROGRESS_PIECES,
    advance,
    advance_workspace,
)
from particle_erosion.engine.pieces import (  # noqa: F401
    FRICTION_MIN_PIECE,
    FRICTION_SAMPLES,
    FRICTION_SLIP_TOLERANCE,
    INTEGRATOR_CODES,
    INTEGRATOR_EXACT,
    INTEGRATOR_PAPER,
    INTEGRATOR_VERLET,
    _best_new,
    _capped_stretch,
    _dissipation,
    _face_time,
    _friction_cut,
    _gap,
    _gap_rate,
    _half_turn_tan,
    _keep_energy,
    _normal_prop,
    _pair_gram,
    _pair_state,
    _pair_system,
    _single_eval,
    _slide_mode,
    _slip_rate,
    _substep,
    _switched,
    _tang_prop,
    _tang_state,
    _touch_time,
)
from particle_erosion.engine.tables import (  # noqa: F401
    EVENT_BLOCK,
    REST_CONSTANT,
    REST_POLYNOMIAL,
    REST_TABLE,
    WALL_ROW_FLOATS,
    WALL_ROW_INTS,
    CellGrid,
    restitution_table,
    wall_tables,
)
from particle_erosion.engine.wall_query import (  # noqa: F401
    MAX_FEATURES,
    _attribute,
    _before,
    _cells,
    _chord_clearance,
    _features,
    _gather,
    _inside_polygon,
    _match,
    _near_chord,
    _reevaluate,
    _swept,
    clearance,
)

KERNEL_MODULES = (
    numerics_module,
    state_module,
    onset_module,
    wall_query_module,
    flight_module,
    event_buffer_module,
    pieces_module,
    particle_step_module,
    gas_sample_module,
    hot_slots_module,
    driver_module,
)
"""The engine's modules of compiled kernels, in the order they import each other (and
:mod:`~particle_erosion.engine.state`, whose named tuples the kernels take: a change of them
drops the cached kernels too)."""

_kernel_cache.drop_stale_kernels(KERNEL_MODULES)
