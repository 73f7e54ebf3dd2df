"""The hot slots: the vectorised flight of the particles far from every wall (the section
comment below), and the moves of particles between the slots and the particle arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from particle_erosion.engine.flight import LOG_RE_FLOOR, MAX_DRAG_EXPONENT, _flight, set_log_re
from particle_erosion.engine.layout import (
    BUD,
    CON,
    DRAG_K_RE,
    DRAG_K_STOKES,
    FAR,
    HOT_ROWS,
    K0,
    K1,
    KNOWN_FACE,
    KNOWN_FRAC,
    KNOWN_NX,
    KNOWN_NY,
    KNOWN_SEGMENT,
    LOG_RE,
    LOG_RE_VX,
    LOG_RE_VY,
    LRE,
    OVX,
    OVY,
    OX,
    OY,
    PX,
    PY,
    SLOT_ROW_FLOATS,
    TRAVEL,
    UX,
    UY,
    VX,
    VY,
    H,
)
from particle_erosion.engine.numerics import NO_REFCOUNT, _prefetch, log_poly
from particle_erosion.engine.wall_query import _chord_clearance, _gather, _swept, clearance

# rows of the hot state (``hot[row, slot]``, one slot per particle in the domain, contiguous):
# ``PX`` .. ``LRE`` and ``HOT_ROWS`` of :mod:`particle_erosion.engine.layout`

HOT_BLOCK = 4096
"""Slots :func:`run_steps` takes through a step's phases together (flight, settling, the scalar
path, the sides scan; ``Simulation`` passes it in ``run_p``): 18 rows of 4096 slots, 576 KiB,
stay in the L2 cache from one phase to the next, and so does more of the scalar path's own
data (the measurements: ``benchmarks/README.md``)."""

DEAD = 2.0
"""Row ``CON`` of a slot whose particle left the domain or was flagged within the step (the
slot is dropped at the step's end)."""

FLOWN, REFRESH, SLOW = 1.0, 0.0, -1.0
"""Verdicts of :func:`flight_hot` (row ``FAR``): flown (result taken); the carried clearance
does not cover the travel (the grid is to be read again); left to the scalar path (in contact,
or the drag exponent beyond :data:`MAX_DRAG_EXPONENT`)."""


@njit(cache=True, inline="always", error_model="numpy")
def _verdict(px, py, vx, vy, ox, oy, ovx, ovy, travel, rh, bud, con):
    """A slot's state after :func:`_flight` (scalars only, as it): the flight's end where the
    carried clearance ``bud`` covers the travel, else the start; (position, velocity,
    clearance, verdict)."""
    able = (rh <= MAX_DRAG_EXPONENT) & (con == 0.0)
    far = able & ((travel < bud) | (travel == 0.0))  # (no time left: it waits out a lead)
    return (ox if far else px, oy if far else py, ovx if far else vx, ovy if far else vy,
            bud - travel if far else bud, FLOWN if far else (REFRESH if able else SLOW))


@njit(cache=True, error_model="numpy", fastmath={"contract"}, **NO_REFCOUNT)
def flight_hot(c, q0, nb, gvx, gvy, drag_law, rho_f, straight):
    """The closed-form flight of the hot slots ``q0..nb-1`` (no branches, no calls: LLVM
    vectorises it). Where the carried clearance ``BUD`` covers the travel, the slot takes the
    result at once (``FAR = FLOWN``, clearance less the travel); the others keep their state
    (``FAR = REFRESH`` or ``SLOW``) with the result in ``OX..TRAVEL``.

    With ``straight`` (no gravity, and a gas at rest or none: rows ``UX``, ``UY`` are not read)
    the slip speed of a flight decays exactly as ``e^-(rate h)``, so ``ln Re`` is carried in row
    ``LRE`` (``ln Re - rate h`` after the flight, in every slot: one the scalar path then moves
    gets it anew, :func:`set_log_re`) and ``Re^0.687`` takes no logarithm; else ``LRE`` is not
    used. (LLVM vectorises a loop only up to a number of run-time overlap checks between its
    rows: the straight loop reads no gas rows to stay under it.)"""
    drag = rho_f > 0.0
    if straight:  # the loop twice: a test inside would stop LLVM vectorising it
        # unsigned slots: no wraparound test on the index, which would stop vectorising
        for q in range(np.uint64(q0), np.uint64(nb)):  # no gas velocity or gravity: fewer rows
            px, py, vx, vy = c[PX, q], c[PY, q], c[VX, q], c[VY, q]
            re = math.sqrt(vx * vx + vy * vy) * c[K0, q]
            lre = c[LRE, q]
            ox, oy, ovx, ovy, travel, rh = _flight(px, py, vx, vy, 0.0, 0.0,
                                                   max(c[H, q], 0.0), c[K1, q], re, lre, 0.0,
                                                   0.0, drag_law, drag)
            c[LRE, q] = lre - rh
            c[OX, q], c[OY, q], c[OVX, q], c[OVY, q], c[TRAVEL, q] = ox, oy, ovx, ovy, travel
            (c[PX, q], c[PY, q], c[VX, q], c[VY, q], c[BUD, q],
             c[FAR, q]) = _verdict(px, py, vx, vy, ox, oy, ovx, ovy, travel, rh, c[BUD, q],
                                   c[CON, q])
    else:
        for q in range(np.uint64(q0), np.uint64(nb)):
            px, py, vx, vy = c[PX, q], c[PY, q], c[VX, q], c[VY, q]
            ux, uy = c[UX, q], c[UY, q]
            sx, sy = ux - vx, uy - vy
            re = math.sqrt(sx * sx + sy * sy) * c[K0, q]
            lre = log_poly(max(re, LOG_RE_FLOOR))
            ox, oy, ovx, ovy, travel, rh = _flight(px, py, vx, vy, ux, uy,
                                                   max(c[H, q], 0.0), c[K1, q], re, lre, gvx,
                                                   gvy, drag_law, drag)
            c[OX, q], c[OY, q], c[OVX, q], c[OVY, q], c[TRAVEL, q] = ox, oy, ovx, ovy, travel
            (c[PX, q], c[PY, q], c[VX, q], c[VY, q], c[BUD, q],
             c[FAR, q]) = _verdict(px, py, vx, vy, ox, oy, ovx, ovy, travel, rh, c[BUD, q],
                                   c[CON, q])


@njit(cache=True, error_model="numpy", fastmath=True, **NO_REFCOUNT)
def _row_max(c, row, q0, nb):
    """Largest of ``c[row, q0:nb]`` (-1 if empty); the row holds no NaN (``sides_scan``), so
    the reduction may be reordered and vectorised."""
    m = -1.0
    for q in range(np.uint64(q0), np.uint64(nb)):
        m = max(m, c[row, q])
    return m


@njit(cache=True, inline="always", error_model="numpy")
def _take_flight(hot, q, carried):
    """Slot ``q`` takes its flight's result (``OX..OVY``), carrying clearance ``carried``."""
    hot[PX, q], hot[PY, q] = hot[OX, q], hot[OY, q]
    hot[VX, q], hot[VY, q] = hot[OVX, q], hot[OVY, q]
    hot[BUD, q] = carried
    hot[FAR, q] = FLOWN


@njit(cache=True, inline="always", error_model="numpy")
def _prefetch_particle(i, mass, diam, status, drag_k, in_contact, c_slots, cf, c_element):
    """Prefetch what ``advance`` reads first of particle ``i`` that the hot slots do not hold:
    its mass, diameter, status, drag factors, contact flags, and slot 0 of its contact rows
    (``cf`` and the vectors after it, up to ``c_x_in``; the element, wall and pieces:
    ``ParticleArrays``). The scalar path's particles are scattered over arrays of every
    particle ever injected; issued for all of a step's at once, their cache misses overlap
    instead of each stalling ``advance`` in turn."""
    _prefetch(mass, i, 0)
    _prefetch(drag_k, i, 0)
    _prefetch(in_contact, i, 0)
    _prefetch(c_slots, i, 0)
    _prefetch(c_element, i, 0)
    _prefetch(c_element, i, 23)  # to c_steps of slot 0 (a row of 48 bytes may cross a line)
    _prefetch(diam, i, 0)
    _prefetch(status, i, 0)
    for off in range(0, SLOT_ROW_BYTES, 64):
        _prefetch(cf, i, off)
    _prefetch(cf, i, SLOT_ROW_BYTES - 1)


SLOT_ROW_BYTES = 8 * SLOT_ROW_FLOATS
"""Bytes of one contact slot in ``ParticleArrays``' float block (17 contact columns, 5
vectors: ``engine.layout.SLOT_ROW_FLOATS``)."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def settle_slots(hot, q0, n_hot, hid, parts, con, walls, dist, cells, gbuf, gstamp, query, slow,
                 slow_q, known, todo):
    """After :func:`flight_hot`, for slots ``q0..n_hot-1``: each slot whose carried clearance
    ran out (``REFRESH``) reads the distance grid's and takes its flight where the grid's bounds
    at its chord's ends clear it (:func:`_chord_clearance`, whose bound it carries on); if not,
    its chord gets the swept test, and with no hit it takes the flight too, with no clearance
    carried (``-inf``: the grid is read next step). The slots left (a hit, in contact,
    ``SLOW``) are written back to the particle arrays with their time to fly and listed, in
    slot order, in ``slow`` (particle ids) and ``slow_q`` (slots), with the hit of those the
    swept test sent there in ``known`` (``advance``'s; ``frac = -1`` for the others), and their
    contact state is prefetched (:func:`_prefetch_particle`). Returns (their number, the swept
    queries' counter). The slots not yet flown are first listed in ``todo`` (no branch: most
    slots are flown, and a test on each would be mispredicted on the others). ``parts``,
    ``con``, ``walls``, ``dist``, ``cells``: the containers of
    :mod:`particle_erosion.engine.state`."""
    x, v, remaining, diam, mass = parts.x, parts.v, parts.remaining, parts.diam, parts.mass
    status, drag_k = parts.status, parts.drag_k
    in_contact, c_slots, cf, c_element = con.in_contact, con.slots, con.cf, con.element
    dg, dg_lower, dg_spacing = dist.values, dist.lower, dist.spacing
    n_todo = 0
    for q in range(q0, n_hot):
        todo[n_todo] = q
        n_todo += 1 if hot[FAR, q] != FLOWN else 0
    n_slow = 0
    for t in range(n_todo):
        q = todo[t]
        verdict = hot[FAR, q]
        i = hid[q]
        if verdict == REFRESH:
            r_i = 0.5 * diam[i]
            px, py = hot[PX, q], hot[PY, q]
            # the grid's bounds at the chord's two ends (most flights leaving a wall at a low
            # angle are cleared by the end's)
            carried = _chord_clearance(hot[OX, q], hot[OY, q], hot[TRAVEL, q],
                                       clearance(px, py, r_i, dg, dg_lower, dg_spacing), r_i,
                                       dg, dg_lower, dg_spacing)
            if carried >= 0.0:
                _take_flight(hot, q, carried)
                continue
            # within reach of a wall: the swept test of this flight's chord; only a hit
            # takes the scalar path (which flies its libm flight to this touch: known)
            query += 1
            nc = _gather(cells, px, py, hot[OX, q], hot[OY, q], gbuf, gstamp, query)
            frac, seg, hnx, hny, face = _swept(px, py, hot[OX, q] - px, hot[OY, q] - py, r_i,
                                               1.0, gbuf, nc, walls, gstamp, query)
            if frac == np.inf:  # no clearance known: the grid is read next step
                _take_flight(hot, q, -np.inf)
                continue
            known[n_slow, KNOWN_FRAC], known[n_slow, KNOWN_SEGMENT] = frac, seg
            known[n_slow, KNOWN_NX], known[n_slow, KNOWN_NY] = hnx, hny
            known[n_slow, KNOWN_FACE] = face
        else:
            known[n_slow, KNOWN_FRAC] = -1.0
        _store_slot(hot, q, i, x, v)
        remaining[i] = hot[H, q]
        hot[BUD, q] = -np.inf
        _prefetch_particle(i, mass, diam, status, drag_k, in_contact, c_slots, cf, c_element)
        slow[n_slow] = i
        slow_q[n_slow] = q
        n_slow += 1
    return n_slow, query


@njit(cache=True, inline="always", error_model="numpy")
def _load_slot(hot, hid, slot_of, q, i, x, v, drag_k, gas_u, gas_uniform, in_contact, log_re):
    """Put particle ``i`` into hot slot ``q`` (the hot slots above), clearance unknown; its
    ``ln Re`` from ``log_re`` if it was kept there with the same velocity, else anew."""
    hid[q] = i
    slot_of[i] = q
    hot[PX, q], hot[PY, q] = x[i, 0], x[i, 1]
    hot[VX, q], hot[VY, q] = v[i, 0], v[i, 1]
    hot[K0, q], hot[K1, q] = drag_k[i, DRAG_K_RE], drag_k[i, DRAG_K_STOKES]
    g = 0 if gas_uniform else i
    hot[UX, q], hot[UY, q] = gas_u[g, 0], gas_u[g, 1]
    hot[BUD, q] = -np.inf
    hot[CON, q] = 1.0 if in_contact[i] else 0.0
    if log_re[i, LOG_RE_VX] == v[i, 0] and log_re[i, LOG_RE_VY] == v[i, 1]:
        hot[LRE, q] = log_re[i, LOG_RE]
    else:
        set_log_re(hot, q)


@njit(cache=True, inline="always", error_model="numpy")
def _store_slot(hot, q, i, x, v):
    """Hot slot ``q``'s position and velocity back to particle ``i``."""
    x[i, 0], x[i, 1] = hot[PX, q], hot[PY, q]
    v[i, 0], v[i, 1] = hot[VX, q], hot[VY, q]


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _drop_slots(hot, hid, slot_of, n_hot, dead, n_dead):
    """Remove hot slots ``dead[:n_dead]`` (ascending): each takes the last slot's contents.
    Returns the new slot count."""
    for r_ in range(n_dead - 1, -1, -1):
        q = dead[r_]
        slot_of[hid[q]] = -1
        last = n_hot - 1
        if q != last:
            for row in range(HOT_ROWS):
                hot[row, q] = hot[row, last]
            hid[q] = hid[last]
            slot_of[hid[q]] = q
        n_hot -= 1
    return n_hot


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _fastest(hot, n_hot, stall2):
    """(largest squared speed, that velocity, slots moving faster than the stall speed)."""
    s2 = -1.0
    fvx, fvy = 0.0, 0.0
    moving = 0
    for q in range(n_hot):
        w2 = hot[VX, q] * hot[VX, q] + hot[VY, q] * hot[VY, q]
        if w2 > s2:
            s2 = w2
            fvx, fvy = hot[VX, q], hot[VY, q]
        if w2 >= stall2:
            moving += 1
    return s2, fvx, fvy, moving
