"""The engine's named layout (``engine.layout``) is the one the event table, the particle
arrays and the parameter vectors use: each name indexes its own column, once."""

from __future__ import annotations

import numpy as np
import pytest

from particle_erosion.engine import layout as lay
from particle_erosion.events import DERIVED_COLUMNS, EVENT_COLUMNS, RECORDED_COLUMNS
from particle_erosion.particles import ParticleArrays


def _indices(prefix: str) -> dict[str, int]:
    return {k: v for k, v in vars(lay).items() if k.startswith(prefix) and isinstance(v, int)}


def test_event_row_fields_are_event_table_columns_in_row_order():
    """Each field of the event row is an event-table column, and ``EV_<FIELD>`` is its row."""
    dtypes = {name: dtype for name, dtype, *_ in EVENT_COLUMNS}
    assert len(lay.EVENT_ROW) == len(set(lay.EVENT_ROW)) == lay.EVENT_FIELDS
    for j, name in enumerate(lay.EVENT_ROW):
        assert name in dtypes
        assert getattr(lay, f"EV_{name.upper()}") == j
    assert {dtypes[n] for n in ("particle", "element", "wall", "steps")} == {"i8"}
    assert set(_indices("EV_").values()) == set(range(lay.EVENT_FIELDS))
    assert RECORDED_COLUMNS == lay.EVENT_ROW
    assert sorted((*RECORDED_COLUMNS, *DERIVED_COLUMNS)) == sorted(dtypes)


def test_contact_columns_are_the_particle_arrays_views():
    """``CF_<NAME>`` indexes the column ``ParticleArrays`` shows as ``c_<name>``, and a slot's
    row of the float block is ``SLOT_ROW_FLOATS`` long (what ``advance`` prefetches)."""
    p = ParticleArrays(3, np.full(3, 4e-5), 2650.0)
    assert ParticleArrays.CONSTANT_FIELDS == lay.CONTACT_FIELDS
    assert p.cf.shape[2] == len(lay.CONTACT_FIELDS)
    for j, name in enumerate(lay.CONTACT_FIELDS):
        assert getattr(lay, f"CF_{name.upper()}") == j
        p.cf[:] = 0.0
        getattr(p, f"c_{name}")[1, 0] = 7.0
        assert p.cf[1, 0, j] == 7.0 and np.count_nonzero(p.cf) == 1
    assert p.cf.strides[0] == 8 * lay.SLOT_ROW_FLOATS
    assert p.c_x_in.strides[0] == p.cf.strides[0]


LENGTHS = {"DT_PARAMS", "GRID_PARAMS", "KNOWN_FIELDS", "DRAG_K_FIELDS",
           "LOG_RE_FIELDS", "REST_ROWS", "ERROR_FIELDS"}
"""The names of the vectors' lengths (not indices)."""


@pytest.mark.parametrize(("prefix", "size"), [
    ("DT_", lay.DT_PARAMS),
    ("GRID_", lay.GRID_PARAMS), ("KNOWN_", lay.KNOWN_FIELDS), ("FEAT_", lay.FEATURE_FIELDS),
    ("DRAG_K_", lay.DRAG_K_FIELDS), ("LOG_RE", lay.LOG_RE_FIELDS), ("REST_", lay.REST_ROWS),
    ("ERROR_", lay.ERROR_FIELDS)])
def test_parameter_vectors_are_numbered_once(prefix, size):
    """Each packed vector's names number its entries ``0 .. size - 1``, each once."""
    idx = {k: v for k, v in _indices(prefix).items() if k not in LENGTHS}
    assert sorted(idx.values()) == list(range(size))


def test_run_state_entries_are_numbered_once():
    """``st_f`` and ``st_i`` entries: ``0 .. length - 1`` each once."""
    f = [lay.ST_TIME, lay.ST_DT]
    i = [lay.ST_STEP, lay.ST_PARTICLE_STEPS, lay.ST_NEXT_PARCEL, lay.ST_ACTIVE, lay.ST_EVENTS,
         lay.ST_ERRORS, lay.ST_MOVING]
    assert sorted(f) == list(range(lay.ST_FLOATS))
    assert sorted(i) == list(range(lay.ST_INTS))


def test_simulation_fills_the_named_columns():
    """The compiled path's inputs hold in each named entry what its name says: the drag
    factors (``Re`` per slip speed, the Stokes rate of ``gas.drag``) and the time step's
    parameters."""
    pytest.importorskip("numba")
    from particle_erosion.config import load_run_config
    from particle_erosion.gas.drag import particle_reynolds, stokes_relaxation_time
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("cascade", ["injection.parcels=40"])
    sim = Simulation(cfg)
    g, d = sim.gas, sim.p.diameter
    np.testing.assert_allclose(sim.stepper.drag_k[:, lay.DRAG_K_RE],
                               particle_reynolds(1.0, d, g.density, g.viscosity), rtol=1e-15)
    np.testing.assert_allclose(sim.stepper.drag_k[:, lay.DRAG_K_STOKES],
                               1.0 / stokes_relaxation_time(d, sim.plan.density, g.viscosity),
                               rtol=1e-15)
    dtp = sim.stepper.dt_params
    assert dtp[lay.DT_D_MIN] == sim.plan.diameter.min()
    assert dtp[lay.DT_RHO_P] == sim.plan.density and dtp[lay.DT_MU] == g.viscosity
    assert dtp[lay.DT_DIAMETER_FRACTION] == cfg.run.diameter_fraction_per_step


def test_restitution_table_rows_are_the_named_rows():
    """``restitution_table`` puts a constant, a polynomial's coefficients and a table's angles
    and targets in the rows ``REST_ANGLE``, ``REST_E_N``, ``REST_E_T``."""
    pytest.importorskip("numba")
    from particle_erosion import restitution as rs
    from particle_erosion.engine import kernels as kn

    kind, tab = kn.restitution_table(rs.ConstantRestitution(e_n=0.6, e_t=0.8))
    assert kind == kn.REST_CONSTANT and tab.shape == (lay.REST_ROWS, 1)
    assert (tab[lay.REST_E_N, 0], tab[lay.REST_E_T, 0]) == (0.6, 0.8)
    kind, tab = kn.restitution_table(rs.GrantTabakoffRestitution())
    assert kind == kn.REST_POLYNOMIAL
    np.testing.assert_array_equal(tab[lay.REST_E_N, :len(rs.GT_NORMAL_COEFFS)],
                                  rs.GT_NORMAL_COEFFS)
    np.testing.assert_array_equal(tab[lay.REST_E_T, :len(rs.GT_TANGENTIAL_COEFFS)],
                                  rs.GT_TANGENTIAL_COEFFS)
    table = rs.TableRestitution(angle_deg=(0.0, 45.0, 90.0), e_n=(0.9, 0.7, 0.5),
                                e_t=(0.95, 0.9, 0.85))
    kind, tab = kn.restitution_table(table)
    assert kind == kn.REST_TABLE and tab.flags.c_contiguous
    np.testing.assert_array_equal(tab[lay.REST_ANGLE], table.angle_deg)
    np.testing.assert_array_equal(tab[lay.REST_E_N], table.e_n)
    np.testing.assert_array_equal(tab[lay.REST_E_T], table.e_t)


@pytest.mark.parametrize("integrator, closure", [("exact", "mp"), ("paper", "cd"),
                                                 ("verlet", "mp")])
def test_the_model_s_codes_are_the_named_constants(integrator, closure):
    """The ``Model`` container's integrator, closure and overlap-rule codes are the named
    constants the kernels compare with (``engine.pieces.INTEGRATOR_*``,
    ``contact.closures.CLOSURE_CODES``, ``contact.collision_time.OVERLAP_RULE_CODES``), and
    every choice of ``contact.integrator`` has one."""
    from typing import get_args

    pytest.importorskip("numba")
    from particle_erosion.config import ContactConfig, load_run_config
    from particle_erosion.contact.closures import CLOSURE_CODES
    from particle_erosion.contact.collision_time import OVERLAP_RULE_CODES
    from particle_erosion.engine import kernels as kn
    from particle_erosion.simulation import Simulation

    choices = get_args(ContactConfig.model_fields["integrator"].annotation)
    assert set(kn.INTEGRATOR_CODES) == set(choices)
    assert (kn.INTEGRATOR_CODES["exact"], kn.INTEGRATOR_CODES["paper"],
            kn.INTEGRATOR_CODES["verlet"]) == (kn.INTEGRATOR_EXACT, kn.INTEGRATOR_PAPER,
                                               kn.INTEGRATOR_VERLET)
    cfg, _ = load_run_config("cascade", ["injection.parcels=20",
                                         f"contact.integrator={integrator}",
                                         f"contact.closure={closure}"])
    sim = Simulation(cfg)
    m = sim.stepper.model_k
    assert m.integrator == kn.INTEGRATOR_CODES[integrator]
    assert m.closure == CLOSURE_CODES[closure]
    assert m.overlap_rule == OVERLAP_RULE_CODES[sim.stepper.model.overlap_rule]
