"""The structure-of-arrays particle state (``particles.ParticleArrays``)."""

import numpy as np

from particle_erosion.particles import K_SLOTS, ParticleArrays


def _state(n=5):
    return ParticleArrays(n, np.full(n, 40e-6), 2650.0)


def test_each_particle_s_contact_state_is_one_row():
    """The per-slot contact arrays are views of two blocks, floats and integers: a contact
    reads a few adjacent cache lines, not one in each of nine arrays. The float block is
    slot-major: the rows of slot 0 of consecutive particles are adjacent, and those of slot 1
    (concave corners only) lie in a separate part that most runs never touch."""
    p = _state()
    floats = [p.cf, p.c_normal, p.c_stretch, p.c_v_in, p.c_n_in, p.c_x_in]
    ints = [p.c_element, p.c_wall, p.c_steps]
    for group in (floats, ints):
        base = group[0].base
        assert base is not None and base.flags.c_contiguous
        assert all(a.base is base for a in group)
        assert all(a.shape[:2] == (p.n, K_SLOTS) for a in group)
    # every float of a slot sits in its particle's row of that slot, and nowhere else
    fields = p.cf.shape[2] + sum(a.shape[2] for a in floats[1:])
    base = p.cf.base
    assert base.shape == (K_SLOTS, p.n, fields)
    assert p.cf.strides == (8 * fields, 8 * fields * p.n, 8)
    assert all(a.strides[:2] == p.cf.strides[:2] for a in floats)
    # the compiled path prefetches one slot's row of this block, a particle's row apart
    from particle_erosion.engine import kernels as kn

    assert kn.SLOT_ROW_BYTES == p.cf.strides[0] == 8 * fields


def test_views_start_as_no_contact_and_write_through():
    p = _state()
    assert np.all(p.c_element == -1) and np.all(p.c_wall == -1) and np.all(p.c_steps == 0)
    assert np.all(p.cf == 0.0) and np.all(p.c_normal == 0.0)
    p.c_normal[2, 1] = (0.6, 0.8)
    p.c_x_in[2, 1] = (1.0, 2.0)
    p.cf[2, 1, 3] = 7.0
    p.c_element[2, 1] = 11
    p.move_slot(np.array([2]), 1, 0)
    assert tuple(p.c_normal[2, 0]) == (0.6, 0.8) and tuple(p.c_x_in[2, 0]) == (1.0, 2.0)
    assert p.cf[2, 0, 3] == 7.0 and p.c_element[2, 0] == 11
    # the other particles and the other arrays are untouched
    assert np.all(p.c_normal[[0, 1, 3, 4]] == 0.0) and np.all(p.c_stretch == 0.0)
    assert p.c_k_n[2, 0] == 7.0  # the named views of cf follow it
