"""The step driver: up to ``k_max`` whole steps in one compiled call (:func:`run_steps`): the
time step from the fastest particle (:func:`_choose_dt`), injection, the hot-slot flight,
:func:`~particle_erosion.engine.particle_step.advance` for particles near walls, the domain's sides
(:func:`sides_scan`), the checks, the trajectories, the error codes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from particle_erosion.engine.flight import FAST_DRAG_LAWS, set_log_re
from particle_erosion.engine.gas_sample import sample_grid
from particle_erosion.engine.hot_slots import (
    DEAD,
    SLOW,
    _drop_slots,
    _fastest,
    _load_slot,
    _row_max,
    _store_slot,
    flight_hot,
    settle_slots,
)
from particle_erosion.engine.layout import (
    BUD,
    CON,
    DT_D_MIN,
    DT_DIAMETER_FRACTION,
    DT_DRAG,
    DT_DRAG_TIME_FRACTION,
    DT_END_TIME,
    DT_GAS_MAX_SPEED,
    DT_MU,
    DT_RHO_F,
    DT_RHO_P,
    DT_VACUUM,
    ERROR_CODE,
    ERROR_PARTICLE,
    FAR,
    HOT_ROWS,
    KNOWN_FIELDS,
    LOG_RE,
    LOG_RE_VX,
    LOG_RE_VY,
    LRE,
    OX,
    PX,
    PY,
    ST_ACTIVE,
    ST_DT,
    ST_ERRORS,
    ST_EVENTS,
    ST_MOVING,
    ST_NEXT_PARCEL,
    ST_PARTICLE_STEPS,
    ST_STEP,
    ST_TIME,
    TRAVEL,
    UX,
    UY,
    VX,
    VY,
    H,
)
from particle_erosion.engine.numerics import NO_REFCOUNT, _sort_ints
from particle_erosion.engine.particle_step import JAMMED, advance, advance_workspace
from particle_erosion.engine.pieces import INTEGRATOR_EXACT
from particle_erosion.engine.wall_query import _inside_polygon, clearance
from particle_erosion.gas.drag_laws import (
    drag_factor,
    relaxation_rate,
    reynolds_per_speed,
    stokes_rate,
)
from particle_erosion.particles import ACTIVE, ERROR, EXITED

SPEED_FLOOR = 1e-30
"""Least speed (m/s) in the time-step choice: a run at rest gets a finite step
(:func:`_choose_dt`)."""


@njit(cache=True, error_model="numpy", fastmath={"contract"}, **NO_REFCOUNT)
def sides_scan(c, q0, nb, lo_x, hi_x, lo_y, hi_y, stall2):
    """Vectorised end-of-step scan of the hot slots ``q0..nb-1``: row ``TRAVEL`` <- 1.0 where a
    live slot needs the scalar sides and finite handling (a free centre outside the domain's
    box, or a non-finite state), 0.0 otherwise; row ``OX`` <- the squared speed of the other
    live slots (-1 for the flagged and dead). Returns (largest of those, how many of them move
    at the stall speed or faster)."""
    moving = 0
    for q in range(np.uint64(q0), np.uint64(nb)):
        px, py, vx, vy, con = c[PX, q], c[PY, q], c[VX, q], c[VY, q], c[CON, q]
        live = con != DEAD
        outside = (px < lo_x) | (px > hi_x) | (py < lo_y) | (py > hi_y)
        finite = ((px - px) == 0.0) & ((py - py) == 0.0) & ((vx - vx) == 0.0) \
            & ((vy - vy) == 0.0)
        flag = live & (((con == 0.0) & outside) | ~finite)
        w2 = vx * vx + vy * vy
        counted = live & ~flag
        c[OX, q] = w2 if counted else -1.0
        c[TRAVEL, q] = 1.0 if flag else 0.0
        moving += 1 if counted & (w2 >= stall2) else 0
    return _row_max(c, np.int64(OX), q0, nb), moving  # (not a literal: one signature)


# -- whole steps in one call -------------------------------------------------------------------
STOP_STEPS, STOP_FINISHED, STOP_PYTHON, STOP_OUTPUT, STOP_BUFFER = 0, 1, 2, 3, 4
"""Why :func:`run_steps` returned: its step count done, the run finished, the next step injects
a parcel close to a wall (done by the Python step), an output time was reached, the events of
the call fill half the event buffer it was given."""

EVENTS_PER_PARTICLE = 4
"""Room kept in the event buffer, per particle taking :func:`advance` in a step, before it is
called (the buffer grows if it has less; ``advance`` counts every event, and a step that
still overflows raises)."""

ERR_OVERDAMPED, ERR_PIECES, ERR_NONFINITE, ERR_INSIDE, ERR_GAS, ERR_CORNER = 1, 2, 3, 4, 5, 6
"""Error codes of :func:`run_steps` (reasons in ``simulation``)."""

SIDE_INLET, SIDE_OUTLET, SIDE_SYMMETRY, SIDE_PERIODIC, SIDE_WALL = 0, 1, 2, 3, 4


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _flag(i, code, status, in_contact, c_slots, remaining, err, n_err):
    status[i] = ERROR
    in_contact[i] = False
    c_slots[i] = 0
    remaining[i] = 0.0
    if n_err < err.shape[0]:
        err[n_err, ERROR_PARTICLE] = i
        err[n_err, ERROR_CODE] = code
    return n_err + 1


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _drop_slot(hot, q, dead, n_dead):
    """Mark hot slot ``q`` dead and list it in ``dead`` for :func:`_drop_slots` (at the step's
    end, or the gas sampling's); returns the new count of ``dead``."""
    hot[CON, q] = DEAD
    dead[n_dead] = q
    return n_dead + 1


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _flag_slot(q, i, code, hot, x, v, dead, n_dead, status, in_contact, c_slots, remaining,
               err, n_err):
    """Flag particle ``i`` of hot slot ``q`` with error ``code``: its state back to the
    particle arrays, the error listed (:func:`_flag`), the slot dropped (:func:`_drop_slot`).
    Returns the new counts of ``dead`` and of the errors."""
    _store_slot(hot, q, i, x, v)
    n_err = _flag(i, code, status, in_contact, c_slots, remaining, err, n_err)
    return _drop_slot(hot, q, dead, n_dead), n_err


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _choose_dt(speed, dtp):
    """The time step (``Stepper.choose_dt`` calls it); ``dtp``: diameter fraction, smallest
    diameter, vacuum flag,
    largest gas speed, gas density, viscosity, drag law (its code), particle density, drag
    time fraction, end time (0: none)."""
    d_min = dtp[DT_D_MIN]
    dt = dtp[DT_DIAMETER_FRACTION] * d_min / max(speed, SPEED_FLOOR)
    if dtp[DT_VACUUM] == 0.0:
        slip = max(speed, dtp[DT_GAS_MAX_SPEED])
        re = slip * reynolds_per_speed(dtp[DT_RHO_F], dtp[DT_MU], d_min)
        f = drag_factor(re, 1.0, int(dtp[DT_DRAG]))  # the law at eps_f = 1
        rate = relaxation_rate(f, stokes_rate(dtp[DT_MU], dtp[DT_RHO_P], d_min))
        dt = min(dt, dtp[DT_DRAG_TIME_FRACTION] / rate)
    if dtp[DT_END_TIME] > 0.0:
        dt = min(dt, dtp[DT_END_TIME])
    return dt


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _heap_sort(a, n):
    """Sort ``a[:n]`` in place (heap sort: ``n log n`` for any order, and no ``np.sort``,
    whose implementation costs seconds of compile)."""
    for start in range(n // 2 - 1, -1, -1):
        _sift_down(a, start, n)
    top = np.int64(0)  # (a literal 0 would compile _sift_down once more)
    for end in range(n - 1, 0, -1):
        a[0], a[end] = a[end], a[0]
        _sift_down(a, top, end)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _sift_down(a, root, n):
    """Move ``a[root]`` down the heap ``a[:n]`` (largest on top) to its place."""
    while True:
        child = 2 * root + 1
        if child >= n:
            return
        if child + 1 < n and a[child + 1] > a[child]:
            child += 1
        if a[root] >= a[child]:
            return
        a[root], a[child] = a[child], a[root]
        root = child


@njit(cache=True, error_model="numpy")
def run_workspace(n_particles, n_segments):
    """The workspace of :func:`run_steps` for ``n_particles`` particles (its ``active`` array's
    size) and ``n_segments`` wall segments: the hot state and its slot lists (the section
    above; ``settle_slots``' list of the slots it takes), ``settle_slots``' hits for
    ``advance`` (rows of :data:`KNOWN_FIELDS`), the swept test's candidate list and stamps,
    and :func:`advance_workspace`."""
    cap = max(n_particles, 1)
    wsf, wsi = advance_workspace(n_segments)
    return (np.empty((HOT_ROWS, cap)), np.empty(cap, dtype=np.int64),
            np.full(n_particles, -1, dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty((cap, KNOWN_FIELDS)),
            np.empty(max(n_segments, 1), dtype=np.int64),
            np.full(n_segments, -1, dtype=np.int64), wsf, wsi)


@njit(cache=True, error_model="numpy")
def run_steps(k_max, st_f, st_i, active, dtp, run_p, plan, dom, rec, parts, con, gas, model,
              walls, dist, cells, grid, ev, log_re, ws):
    """Up to ``k_max`` whole steps of ``Stepper.step`` (a uniform gas or a carrier's
    ``kernel_fields``): the
    time step from the fastest particle, injection, :func:`advance`, the domain's sides, the
    non-finite check, the trajectories, with the same arithmetic as the Python step.

    ``st_f`` (``ST_TIME``, ``ST_DT``) and ``st_i`` (``ST_STEP`` .. ``ST_MOVING``) are the run's
    state in and out, ``dtp`` the time step's inputs (:func:`_choose_dt`):
    :mod:`particle_erosion.engine.layout` names their entries. The other inputs are the
    containers of :mod:`particle_erosion.engine.state`: ``run_p`` the call's parameters
    (``RunParams``; the block size is :data:`HOT_BLOCK`), ``plan`` the injection plan,
    ``dom`` the domain's sides and the closed walls' polygons (``Sides``), ``rec`` what the
    call records besides events (``Record``), ``parts``, ``con``, ``gas``, ``model``,
    ``walls``, ``dist``, ``cells`` as :func:`advance` takes them, ``grid`` a grid carrier's
    fields (``GasGrid``). ``active[:st_i[ST_ACTIVE]]`` are the
    particles in the domain; events go to ``ev`` from event ``st_i[ST_EVENTS]`` on (blocks,
    :func:`_end_slots`), errors (particle, code) to ``rec.err``, trajectory rows to
    ``rec.traj[k]``. Every ``run_p.check_every``-th step (``DistanceGrid.inside_solid`` of the
    Python check) the particles near a wall whose centre lies inside a closed wall (polygons
    ``poly_pts[poly_start[w]:poly_start[w + 1]]``) are flagged. Returns (steps done, stop reason,
    the event buffer: ``ev``, or a larger copy holding its rows if the call's events needed more
    room). With ``grid.on`` the gas is sampled from the grid field (``sample_grid``) at each
    particle at the start of each step; a particle outside it is
    flagged. ``log_re`` (a row per particle: ``ln Re``, and the velocity it goes with) carries
    :func:`flight_hot`'s ``ln Re`` from one call to the next, so that where a run's calls end does
    not change its results. ``ws``: the call's workspace, from :func:`run_workspace` (kept by the
    caller from one call to the next; its values on entry do not matter).

    Within the call the particles in the domain live in hot slots (the section above):
    :func:`flight_hot` flies them all, :func:`settle_slots` decides the rest near walls,
    ``advance`` takes hits and contacts, :func:`sides_scan` ends the step. The particle arrays
    are written back for the scalar path's particles and, for all, at the end of the call;
    ``active`` then lists the particles in the domain in id order. The results match the
    per-step Python path to round-off (the flight's polynomials), not bit for bit.
    """
    plan_time, plan_pos, plan_vel, plan_clear = plan.time, plan.position, plan.velocity, \
        plan.clear
    bounds, sides, poly_pts, poly_start = dom.bounds, dom.kinds, dom.poly_pts, dom.poly_start
    exits, traj_ids, traj, err = rec.exits, rec.traj_ids, rec.traj, rec.err
    x, v, diam, status, remaining = parts.x, parts.v, parts.diam, parts.status, parts.remaining
    drag_k, t_inject, exit_side = parts.drag_k, parts.t_inject, parts.exit_side
    in_contact, c_slots = con.in_contact, con.slots
    gas_u, eps_f, grav, rho_f, drag_law = gas.u, gas.eps, gas.grav, gas.density, gas.drag_law
    gas_uniform = gas.uniform
    gas_grid, gp, gu, gv, ge = grid.on != 0, grid.params, grid.u, grid.v, grid.eps
    integ = model.integrator
    a = walls.a
    dg, dg_lower, dg_spacing = dist.values, dist.lower, dist.spacing
    max_pieces = run_p.max_pieces
    n = plan_time.size
    inj_speed, stall = run_p.injection_speed, run_p.stall_speed
    next_out = run_p.next_output
    check_every = run_p.check_every
    block = max(run_p.block, 1)
    lead_steps = run_p.lead_steps if integ == INTEGRATOR_EXACT else 0.0
    stall2 = stall * stall
    end_time = dtp[DT_END_TIME]
    time = st_f[ST_TIME]
    step = st_i[ST_STEP]
    p_steps = st_i[ST_PARTICLE_STEPS]
    nxt = st_i[ST_NEXT_PARCEL]
    n_act = st_i[ST_ACTIVE]
    n_ev = st_i[ST_EVENTS]
    n_err = st_i[ST_ERRORS]
    stop = STOP_STEPS
    done = 0
    fast_flight = rho_f == 0.0 or drag_law <= FAST_DRAG_LAWS
    # straight flights (no gravity; a gas at rest, or none): ln Re carried (flight_hot)
    straight = (grav[0] == 0.0 and grav[1] == 0.0 and not gas_grid
                and (rho_f == 0.0 or (gas_uniform != 0 and gas_u[0, 0] == 0.0
                                      and gas_u[0, 1] == 0.0)))
    gvx, gvy = grav[0], grav[1]
    poly_box = np.empty((max(poly_start.size - 1, 0), 4))  # x and y ranges of each polygon
    for w in range(poly_start.size - 1):
        lo, hi = poly_start[w], poly_start[w + 1]
        poly_box[w, 0], poly_box[w, 1] = np.inf, -np.inf
        poly_box[w, 2], poly_box[w, 3] = np.inf, -np.inf
        for k in range(lo, hi):
            poly_box[w, 0] = min(poly_box[w, 0], poly_pts[k, 0])
            poly_box[w, 1] = max(poly_box[w, 1], poly_pts[k, 0])
            poly_box[w, 2] = min(poly_box[w, 2], poly_pts[k, 1])
            poly_box[w, 3] = max(poly_box[w, 3], poly_pts[k, 1])
    # the hot state: one contiguous slot per particle in the domain (the hot slots above); the
    # particle arrays (by id) are up to date only for the slots in the scalar path, and for
    # all at the end of the call
    # (the workspace: kept between calls, so that a call writes no memory new to the process)
    hot, hid, slot_of, slow, slow_q, dead, todo, known, gbuf, gstamp, wsf, wsi = ws
    if hot.shape[1] < max(active.size, 1) or slot_of.size != x.shape[0] or (
            gstamp.size != a.shape[0]):
        raise ValueError("run_steps: workspace too small (run_workspace)")
    slot_of[:] = -1
    gstamp[:] = -1  # swept-test candidates (_gather), stamped by query
    # counters as run-time values: a literal 0 reaching a callee before type inference has
    # unified it with its later values compiles that callee once more
    query = np.int64(0)
    m = np.int64(0)
    for q in range(n_act):
        i = active[q]
        if status[i] != ACTIVE:
            continue
        _load_slot(hot, hid, slot_of, m, i, x, v, drag_k, gas_u, gas_uniform, in_contact,
                   log_re)
        hot[H, m] = min(remaining[i], 0.0)  # minus the lead of a contact run ahead
        m += 1
    n_hot = m
    s2, fvx, fvy, moving = _fastest(hot, n_hot, stall2)
    for k in range(k_max):
        # finished? (Simulation.finished)
        if end_time > 0.0 and time >= end_time:
            stop = STOP_FINISHED
            break
        if nxt >= n and moving == 0:
            stop = STOP_FINISHED
            break
        # the time step (Stepper.adapt_dt): the fastest particle by its squared speed,
        # then its speed as NumPy computes it
        speed = np.hypot(fvx, fvy) if s2 >= 0.0 else 0.0
        if nxt < n:
            speed = max(speed, inj_speed)
        dt = _choose_dt(max(max(speed, dtp[DT_GAS_MAX_SPEED]), stall), dtp)
        t0 = time
        t1 = t0 + dt
        i1 = np.searchsorted(plan_time, t1)
        if k > 0 and n_ev > ev.shape[0] * ev.shape[2] // 2:
            stop = STOP_BUFFER
            break
        clear = True
        for j in range(nxt, i1):
            if plan_clear[j] == 0:
                clear = False
        if not clear:
            stop = STOP_PYTHON
            break
        st_f[ST_DT] = dt
        lead = lead_steps * dt
        for q in range(n_hot):  # a slot whose contact ran past the last step's end (H < 0)
            hot[H, q] = dt + min(hot[H, q], 0.0)  # waits out its lead
        for j in range(nxt, i1):
            status[j] = ACTIVE
            x[j, 0], x[j, 1] = plan_pos[j, 0], plan_pos[j, 1]
            v[j, 0], v[j, 1] = plan_vel[j, 0], plan_vel[j, 1]
            t_inject[j] = plan_time[j]
            remaining[j] = t1 - max(plan_time[j], t0)
            _load_slot(hot, hid, slot_of, n_hot, j, x, v, drag_k, gas_u, gas_uniform,
                       in_contact, log_re)
            hot[H, n_hot] = remaining[j]
            n_hot += 1
        nxt = max(nxt, i1)
        if gas_grid:  # the gas at each particle, frozen over the step
            n_dead = np.int64(0)
            for q in range(n_hot):
                i = hid[q]
                gas_u[i, 0], gas_u[i, 1], eps_f[i] = sample_grid(hot[PX, q], hot[PY, q], gp, gu,
                                                                 gv, ge)
                hot[UX, q], hot[UY, q] = gas_u[i, 0], gas_u[i, 1]
                if not (math.isfinite(gas_u[i, 0]) and math.isfinite(gas_u[i, 1])
                        and math.isfinite(eps_f[i])):
                    n_dead, n_err = _flag_slot(q, i, np.int64(ERR_GAS), hot, x, v, dead, n_dead,
                                               status, in_contact, c_slots, remaining, err,
                                               n_err)
            n_hot = _drop_slots(hot, hid, slot_of, n_hot, dead, n_dead)
        p_steps += n_hot
        # every particle in the domain has time left (dt > 0; a parcel due before t1): those
        # whose clearance covers the flight fly in one vectorised pass; where it does not, the
        # distance grid is read again; the others (near a wall, in contact) take ``advance``
        # the slots are taken in blocks (run_p.block, HOT_BLOCK), each through every phase
        # before the next (its rows stay in the cache); slot order, and so every result, is the same
        n_dead = np.int64(0)
        s2, moving = -1.0, 0
        s2_q0 = 0  # the first block holding the largest squared speed (the fastest's search)
        for q0 in range(0, n_hot, block):
            q1 = min(q0 + block, n_hot)
            if fast_flight:
                flight_hot(hot, q0, q1, gvx, gvy, drag_law, rho_f, straight)
            else:
                hot[FAR, q0:q1] = SLOW
            n_slow, query = settle_slots(hot, q0, q1, hid, parts, con, walls, dist, cells, gbuf,
                                         gstamp, query, slow, slow_q, known, todo)
            need = n_ev + EVENTS_PER_PARTICLE * n_slow + 64  # (only these end contacts)
            if ev.shape[0] * ev.shape[2] < need:
                grown = np.empty((max(2 * ev.shape[0], -(-need // ev.shape[2])), ev.shape[1],
                                  ev.shape[2]))
                for blk in range(ev.shape[0]):  # (a loop: an array slice assignment
                    for f in range(ev.shape[1]):  # compiles Numba's shape-error messages)
                        for k_ in range(ev.shape[2]):
                            grown[blk, f, k_] = ev[blk, f, k_]
                ev = grown
            # (a block with no slot for the scalar path skips advance and its workspace)
            got = 0 if n_slow == 0 else advance(slow[:n_slow], t1, parts, con, gas, model, walls,
                                                 dist, cells, ev, n_ev, max_pieces, known, lead,
                                                 wsf, wsi)
            ok = got >= 0
            if not ok:
                n_err = _flag(-1 - got, np.int64(ERR_PIECES), status, in_contact, c_slots,
                              remaining, err, n_err)
            else:
                if got > ev.shape[0] * ev.shape[2] - n_ev:
                    raise RuntimeError("event buffer overflow")
                n_ev += got
            for r_ in range(n_slow):  # the scalar path's particles back into their slots
                i, q = slow[r_], slow_q[r_]
                if status[i] != ACTIVE:
                    if ok and status[i] == ERROR:  # advance's over-damped contact, or a jam
                        code = ERR_CORNER if remaining[i] == JAMMED else ERR_OVERDAMPED
                        n_err = _flag(i, np.int64(code), status, in_contact, c_slots,
                                      remaining, err, n_err)
                    n_dead = _drop_slot(hot, q, dead, n_dead)
                    continue
                hot[PX, q], hot[PY, q] = x[i, 0], x[i, 1]
                hot[VX, q], hot[VY, q] = v[i, 0], v[i, 1]
                hot[CON, q] = 1.0 if in_contact[i] else 0.0
                hot[H, q] = remaining[i]  # 0, or minus a lead
                if straight:
                    set_log_re(hot, q)
            # the domain's sides (Domain.apply), the non-finite check, and what the next step
            # needs (the fastest, who still moves): a vectorised scan, then (after the blocks) the
            # few slots outside the domain's box or not finite one by one
            sb, mb = sides_scan(hot, q0, q1, bounds[0], bounds[1], bounds[2], bounds[3], stall2)
            if sb > s2:
                s2, s2_q0 = sb, q0
            moving += mb
        best = -1.0
        bvx, bvy = 0.0, 0.0
        for q in range(n_hot):
            if hot[TRAVEL, q] != 1.0:
                continue
            i = hid[q]
            if hot[CON, q] == 0.0:
                for axis in range(2):
                    lo, hi = bounds[2 * axis], bounds[2 * axis + 1]
                    row = PX + axis
                    pos = hot[row, q]
                    if sides[2 * axis] == SIDE_PERIODIC:
                        span = hi - lo
                        if pos < lo:
                            hot[row, q] += span * math.ceil((lo - pos) / span)
                            hot[BUD, q] = -np.inf
                        elif pos > hi:
                            hot[row, q] -= span * math.ceil((pos - hi) / span)
                            hot[BUD, q] = -np.inf
                        continue
                    if pos < lo:
                        kind, bound, side = sides[2 * axis], lo, 2 * axis
                    elif pos > hi:
                        kind, bound, side = sides[2 * axis + 1], hi, 2 * axis + 1
                    else:
                        continue
                    if kind == SIDE_SYMMETRY:
                        hot[row, q] = 2.0 * bound - hot[row, q]
                        hot[VX + axis, q] = -hot[VX + axis, q]
                        hot[BUD, q] = -np.inf
                    elif kind == SIDE_INLET or kind == SIDE_OUTLET:
                        status[i] = EXITED
                        exit_side[i] = side
                        exits[side] += 1
                        break
                if status[i] != ACTIVE:
                    _store_slot(hot, q, i, x, v)
                    n_dead = _drop_slot(hot, q, dead, n_dead)
                    continue
            if not (math.isfinite(hot[PX, q]) and math.isfinite(hot[PY, q])
                    and math.isfinite(hot[VX, q]) and math.isfinite(hot[VY, q])):
                n_dead, n_err = _flag_slot(q, i, np.int64(ERR_NONFINITE), hot, x, v, dead,
                                           n_dead, status, in_contact, c_slots, remaining, err,
                                           n_err)
                continue
            w2 = hot[VX, q] * hot[VX, q] + hot[VY, q] * hot[VY, q]
            if w2 >= stall2:
                moving += 1
            if w2 > best:
                best = w2
                bvx, bvy = hot[VX, q], hot[VY, q]
        if best > s2:
            s2 = best
            fvx, fvy = bvx, bvy
        elif s2 >= 0.0:
            for q in range(s2_q0, n_hot):  # (no earlier block holds it)
                if hot[OX, q] == s2:
                    fvx, fvy = hot[VX, q], hot[VY, q]
                    break
        for q in range(traj_ids.size):
            j = traj_ids[q]
            if status[j] == ACTIVE:
                sl = slot_of[j]
                traj[k, q, 0], traj[k, q, 1] = hot[PX, sl], hot[PY, sl]
            else:
                traj[k, q, 0], traj[k, q, 1] = np.nan, np.nan
        if step % check_every == 0:  # centres inside a solid (Stepper.check)
            for q in range(n_hot):
                # a slot carrying a clearance >= 0 (a lower bound of its gap) has its centre
                # at least a radius from every wall, where the grid's bound would send none
                # to the polygon test either
                if hot[BUD, q] >= 0.0:
                    continue
                i = hid[q]
                if status[i] != ACTIVE:
                    continue
                px, py = hot[PX, q], hot[PY, q]
                bad = False
                if clearance(px, py, 0.5 * diam[i], dg, dg_lower, dg_spacing) < 0.0:
                    for w in range(poly_start.size - 1):
                        if not (poly_box[w, 0] <= px <= poly_box[w, 1]
                                and poly_box[w, 2] <= py <= poly_box[w, 3]):
                            continue
                        if _inside_polygon(px, py, poly_pts, poly_start[w], poly_start[w + 1]):
                            bad = True
                            break
                if bad:
                    if hot[VX, q] * hot[VX, q] + hot[VY, q] * hot[VY, q] >= stall2:
                        moving -= 1
                    n_dead, n_err = _flag_slot(q, i, np.int64(ERR_INSIDE), hot, x, v, dead,
                                               n_dead, status, in_contact, c_slots, remaining,
                                               err, n_err)
                    if traj_ids.size:
                        for q2 in range(traj_ids.size):
                            if traj_ids[q2] == i:
                                traj[k, q2, 0], traj[k, q2, 1] = np.nan, np.nan
        _sort_ints(dead, n_dead)
        n_hot = _drop_slots(hot, hid, slot_of, n_hot, dead, n_dead)
        time = t1
        step += 1
        done += 1
        st_i[ST_MOVING] = moving
        if time >= next_out:
            stop = STOP_OUTPUT
            break
    # back to the particle arrays, in id order
    for q in range(n_hot):
        i = hid[q]
        _store_slot(hot, q, i, x, v)
        remaining[i] = min(hot[H, q], 0.0)
        log_re[i, LOG_RE] = hot[LRE, q]
        log_re[i, LOG_RE_VX], log_re[i, LOG_RE_VY] = hot[VX, q], hot[VY, q]
    if 16 * n_hot >= slot_of.size:  # most particles in the domain: one pass over the ids
        m = 0
        for i in range(slot_of.size):
            if slot_of[i] >= 0:
                active[m] = i
                m += 1
    else:
        for q in range(n_hot):
            active[q] = hid[q]
        _heap_sort(active, n_hot)
    st_f[ST_TIME] = time
    st_i[ST_STEP] = step
    st_i[ST_PARTICLE_STEPS] = p_steps
    st_i[ST_NEXT_PARCEL] = nxt
    st_i[ST_ACTIVE] = n_hot
    st_i[ST_EVENTS] = n_ev
    st_i[ST_ERRORS] = n_err
    return done, stop, ev
