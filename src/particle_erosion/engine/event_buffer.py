"""Ended contacts written as event rows (``ev[block, field, event]``, the fields of
:data:`~particle_erosion.engine.layout.EVENT_ROW`), and their contact slots freed.
"""

from __future__ import annotations

from numba import njit

from particle_erosion.engine.layout import (
    CF_E_N,
    CF_E_T,
    CF_MAX_OVERLAP,
    CF_OVERLAP,
    CF_T_ONSET,
    CF_WORK_N,
    CF_WORK_T,
    EV_E_N_TARGET,
    EV_E_T_TARGET,
    EV_ELEMENT,
    EV_MAX_OVERLAP,
    EV_NX,
    EV_NY,
    EV_PARTICLE,
    EV_STEPS,
    EV_T_END,
    EV_T_ONSET,
    EV_VX_IN,
    EV_VX_OUT,
    EV_VY_IN,
    EV_VY_OUT,
    EV_WALL,
    EV_WORK_NORMAL,
    EV_WORK_TANGENTIAL,
    EV_X_END,
    EV_X_ONSET,
    EV_Y_END,
    EV_Y_ONSET,
)
from particle_erosion.engine.numerics import NO_REFCOUNT


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _end_slots(i, ended, t_now, parts, con, ev, n_ev):
    """Write the events of particle ``i``'s slots (of ``con``, the
    :class:`~particle_erosion.engine.state.Contacts`) with ``ended[s] == 1`` and close them;
    a remaining slot 1 moves to slot 0. Event ``k`` is ``ev[k // B, :, k % B]`` (``B`` =
    ``ev.shape[2]``, :data:`EVENT_BLOCK`: blocks of events, a row per field in each);
    ``parts.x[i]`` is the centre at the contact's end (``EV_X_END``), ``parts.v[i]`` the
    velocity. Returns the new event count."""
    x, v = parts.x, parts.v
    in_contact, c_slots, c_element, c_wall = con.in_contact, con.slots, con.element, con.wall
    c_normal, c_stretch, c_v_in, c_n_in = con.normal, con.stretch, con.v_in, con.n_in
    c_x_in, c_steps, cf = con.x_in, con.steps, con.cf
    n_end = 0
    for s in range(ended.shape[0]):
        if ended[s] == 0:
            continue
        n_end += 1
        if n_ev < ev.shape[0] * ev.shape[2]:
            e = ev[n_ev // ev.shape[2]]
            k = n_ev % ev.shape[2]
            e[EV_PARTICLE, k] = i
            e[EV_ELEMENT, k] = c_element[i, s]
            e[EV_WALL, k] = c_wall[i, s]
            e[EV_T_ONSET, k] = cf[i, s, CF_T_ONSET]
            e[EV_T_END, k] = t_now
            e[EV_X_ONSET, k], e[EV_Y_ONSET, k] = c_x_in[i, s, 0], c_x_in[i, s, 1]
            e[EV_VX_IN, k], e[EV_VY_IN, k] = c_v_in[i, s, 0], c_v_in[i, s, 1]
            e[EV_VX_OUT, k], e[EV_VY_OUT, k] = v[i, 0], v[i, 1]
            e[EV_NX, k], e[EV_NY, k] = c_n_in[i, s, 0], c_n_in[i, s, 1]
            e[EV_WORK_NORMAL, k] = cf[i, s, CF_WORK_N]
            e[EV_WORK_TANGENTIAL, k] = cf[i, s, CF_WORK_T]
            e[EV_MAX_OVERLAP, k] = cf[i, s, CF_MAX_OVERLAP]
            e[EV_STEPS, k] = c_steps[i, s]
            e[EV_E_N_TARGET, k], e[EV_E_T_TARGET, k] = cf[i, s, CF_E_N], cf[i, s, CF_E_T]
            e[EV_X_END, k], e[EV_Y_END, k] = x[i, 0], x[i, 1]
        n_ev += 1
        cf[i, s, CF_OVERLAP] = 0.0
    if n_end == 0:
        return n_ev
    if ended[0] == 1 and ended[1] == 0 and c_slots[i] == 2:
        c_element[i, 0] = c_element[i, 1]
        c_wall[i, 0] = c_wall[i, 1]
        c_steps[i, 0] = c_steps[i, 1]
        for q in range(2):
            c_normal[i, 0, q] = c_normal[i, 1, q]
            c_stretch[i, 0, q] = c_stretch[i, 1, q]
            c_v_in[i, 0, q] = c_v_in[i, 1, q]
            c_n_in[i, 0, q] = c_n_in[i, 1, q]
            c_x_in[i, 0, q] = c_x_in[i, 1, q]
        for q in range(cf.shape[2]):
            cf[i, 0, q] = cf[i, 1, q]
    c_slots[i] -= n_end
    in_contact[i] = c_slots[i] > 0
    return n_ev
