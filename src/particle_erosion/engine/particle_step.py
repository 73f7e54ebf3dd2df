"""One particle's step (:func:`advance`): flight pieces with the swept surface test, contact
pieces with the exact propagator (or the sub-steps) and the re-evaluated closest feature,
until the particle's time in the step is spent; contacts that end are written as events. The
per-step Python path calls it for every particle, :func:`~particle_erosion.engine.driver.run_steps`
for the particles near walls.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from particle_erosion.contact.coulomb import TANGENTIAL_COULOMB
from particle_erosion.contact.model import HOLD_FACTOR
from particle_erosion.contact.propagator import drag_damping
from particle_erosion.engine.event_buffer import _end_slots
from particle_erosion.engine.flight import _drag_rate, free_flight
from particle_erosion.engine.layout import (
    CF_DRAG_RATE,
    CF_ETA_N,
    CF_ETA_T,
    CF_FACE,
    CF_K_N,
    CF_K_T,
    CF_MAX_OVERLAP,
    CF_OMEGA_N,
    CF_OVERLAP,
    CF_PSI_N,
    CF_PSI_T,
    CF_T_COL,
    CF_WORK_N,
    CF_WORK_T,
    DRAG_K_RE,
    DRAG_K_STOKES,
    FEAT_NX,
    FEAT_NY,
    FEAT_OVERLAP,
    FEAT_PX,
    FEAT_PY,
    FEAT_SEGMENT,
    FEAT_VERTEX,
    FEATURE_FIELDS,
    KNOWN_FACE,
    KNOWN_FRAC,
    KNOWN_NX,
    KNOWN_NY,
    KNOWN_SEGMENT,
)
from particle_erosion.engine.numerics import NO_REFCOUNT
from particle_erosion.engine.onset import _concave_floor, _open_slot, _set_constants
from particle_erosion.engine.pieces import (
    INTEGRATOR_EXACT,
    INTEGRATOR_PAPER,
    _best_new,
    _capped_stretch,
    _coulomb_corner,
    _coulomb_mode,
    _coulomb_stick,
    _coulomb_tang,
    _dissipation,
    _face_time,
    _friction_cut,
    _gap,
    _keep_energy,
    _pair_gram,
    _pair_state,
    _pair_system,
    _single_eval,
    _slide_mode,
    _substep,
    _tang_state,
    _touch_time,
)
from particle_erosion.engine.wall_query import (
    MAX_FEATURES,
    _before,
    _features,
    _gather,
    _match,
    _near_chord,
    _reevaluate,
    _swept,
)
from particle_erosion.particles import ACTIVE, ERROR

CORNER_COLLISION_TIMES = 50.0
"""A particle pressed on two walls at once (two contact slots) for more than this many
collision times of pieces (``steps_per_contact`` each, the pieces of both slots) is wedged in
a corner: :func:`advance` flags it (``JAMMED``). A two-wall contact that lets the particle go
takes up to about 15 (V-notches of 1 to 45 degrees half-angle); a wedged one comes to rest
and never ends (the tangential springs hold it)."""

NO_PROGRESS_PIECES = 64
"""Consecutive pieces of one particle that each advance its time by less than
``Model.touch_tol`` (:mod:`~particle_erosion.engine.state`) of the time it had at the step's
start: :func:`advance` flags it (``JAMMED``) at the next (a few pieces of no length are
normal: a touch at once, a contact that ends where it opens)."""

JAMMED = -np.inf
"""``remaining[i]`` of a particle :func:`advance` flagged (``status[i] = ERROR``) as jammed
(:data:`CORNER_COLLISION_TIMES`, :data:`NO_PROGRESS_PIECES`), its contacts ended there with
their events (works so far, the velocity then); its callers flag it ``ERR_CORNER`` (an
over-damped contact keeps its time)."""


ADVANCE_WS_FLOATS = (MAX_FEATURES * FEATURE_FIELDS + 2 * 2 + 12 * 2 + 6 * 5 * 5 + 2 * 5
                     + 4 * 10 * 10)
"""Floats of :func:`advance`'s workspace, in the order it carves them: the feature table
(``MAX_FEATURES`` x ``FEATURE_FIELDS``), two normals (2 x 2), twelve pairs of per-contact
scalars, six 5 x 5 and two 5-vectors, and four 10 x 10 matrices of the two-contact exponential."""
ADVANCE_WS_INTS = 2 * MAX_FEATURES + 6 * 2
"""Integers of :func:`advance`'s workspace besides two per wall segment (the candidate list
and its stamps): two feature flags each, and six pairs of per-contact flags."""


@njit(cache=True, error_model="numpy")
def advance_workspace(n_segments):
    """The workspace of :func:`advance` (floats, integers) for ``n_segments`` wall segments;
    made once by its caller, so that ``advance`` allocates nothing (and is compiled without
    reference counting)."""
    return (np.zeros(ADVANCE_WS_FLOATS),
            np.zeros(ADVANCE_WS_INTS + 2 * n_segments, dtype=np.int64))


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def advance(idx, t_end_step, parts, con, gas, model, walls, dist, cells, ev, ev0, max_pieces,
            known, lead, wsf, wsi):
    """Advance particles ``idx`` through their ``remaining`` time (see module docstring).

    The state and inputs are the containers of :mod:`particle_erosion.engine.state`:
    ``parts`` (:class:`~particle_erosion.engine.state.Particles`), ``con`` (``Contacts``: the
    contact slots, ``con.slots[i]`` active; ``con.cf[i, s]`` holds slot ``s``'s floats in the
    columns ``CF_E_N`` .. ``CF_FACE`` of :mod:`particle_erosion.engine.layout`: the onset
    constants, drag rate, onset time, works, largest and current overlap, face), ``gas``
    (``Gas``; ``gas.uniform``: every row of ``gas.u`` is the same, only row 0 is read),
    ``model`` (``Model``: the contact model, the integrator, 0 ``exact``, 1 ``paper``, 2
    ``verlet`` (sub-stepped, :func:`_substep`), the two-contact constants and the friction
    cap), ``walls``, ``dist`` (the distance grid) and ``cells``. ``parts.drag_k[i]`` =
    (``rho_f d / mu``, ``18 mu / (rho_p d^2)``): the factors of the flight's drag rate.
    Events go to ``ev`` from event ``ev0`` on (in blocks, :func:`_end_slots`); returns the
    number of events, or -1 - i if particle ``i`` needed more than ``max_pieces`` pieces.
    ``known[ii]`` (columns ``KNOWN_FRAC`` .. ``KNOWN_FACE``, as many as ``idx`` or none) is the
    swept test's hit :func:`settle_slots` found on particle ``idx[ii]``'s flight this step
    (``frac < 0``: none): its first flight takes it instead of testing the same chord again.
    ``lead`` (s): how far past the step's end a contact may run (``contact.lead_steps`` times
    ``dt``; 0 for ``paper`` and ``verlet``; not where the gas moves or gravity acts): a contact
    piece has ``remaining + lead``, and a particle ends the step with ``remaining`` down to
    ``-lead``. ``wsf``, ``wsi``: the workspace, from :func:`advance_workspace` (its values on
    entry do not matter).
    """
    x, v, diam, mass = parts.x, parts.v, parts.diam, parts.mass
    status, remaining, drag_k = parts.status, parts.remaining, parts.drag_k
    in_contact, c_slots = con.in_contact, con.slots
    c_normal, c_stretch, c_v_in, c_n_in = con.normal, con.stretch, con.v_in, con.n_in
    c_x_in, c_steps, cf = con.x_in, con.steps, con.cf
    gas_u, gas_eps, grav, rho_f = gas.u, gas.eps, gas.grav, gas.density
    drag_law, gas_uniform = gas.drag_law, gas.uniform
    overlap_frac, t_col_fixed = model.overlap_frac, model.t_col_fixed
    steps_per_contact, integ = model.steps_per_contact, model.integrator
    a, tang, length = walls.a, walls.tang, walls.length
    end_vertex, v_in = walls.end_vertex, walls.v_in
    dg, dg_lower, dg_spacing = dist.values, dist.lower, dist.spacing
    cos_same, touch_tol = model.cos_same, model.touch_tol
    bisections = model.bisections
    floor_frac = model.onset_floor
    degree = model.expm_degree
    norm_max = model.expm_norm
    max_sq = model.expm_squarings
    mu_f = model.friction
    coulomb = model.tangential == TANGENTIAL_COULOMB
    # slot numbers and flags as run-time values: a literal argument would compile a callee
    # once more for it (Numba specialises a call on its literal arguments)
    slot0, slot1 = np.int64(0), np.int64(1)
    no_over, need_over = np.bool_(False), np.bool_(True)
    n_ev = ev0
    # the workspace (advance_workspace), cleared as new (the candidate list needs no
    # clearing, its stamps are set to -1 below): no allocation here
    n_seg = a.shape[0]
    if wsf.size != ADVANCE_WS_FLOATS or wsi.size != ADVANCE_WS_INTS + 2 * n_seg:
        raise ValueError("advance: workspace not made for these walls (advance_workspace)")
    wsf[:] = 0.0
    wsi[:ADVANCE_WS_INTS] = 0
    o = 0
    fb = wsf[o:o + MAX_FEATURES * FEATURE_FIELDS].reshape((MAX_FEATURES, FEATURE_FIELDS))
    o += MAX_FEATURES * FEATURE_FIELDS
    nrm = wsf[o:o + 4].reshape((2, 2))
    o += 4
    y0p, w0p, y1p, w1p = wsf[o:o + 2], wsf[o + 2:o + 4], wsf[o + 4:o + 6], wsf[o + 6:o + 8]
    o += 8
    knp, enp, ktp, etp = wsf[o:o + 2], wsf[o + 2:o + 4], wsf[o + 4:o + 6], wsf[o + 6:o + 8]
    o += 8
    vn0p, vt0p, fn0p, ft0p = wsf[o:o + 2], wsf[o + 2:o + 4], wsf[o + 4:o + 6], wsf[o + 6:o + 8]
    o += 8
    am = wsf[o:o + 25].reshape((5, 5))
    w5 = wsf[o + 25:o + 50].reshape((5, 5))
    e5 = wsf[o + 50:o + 75].reshape((5, 5))
    b5 = wsf[o + 75:o + 100].reshape((5, 5))
    t5 = wsf[o + 100:o + 125].reshape((5, 5))
    gram = wsf[o + 125:o + 150].reshape((5, 5))
    o += 150
    z0, z = wsf[o:o + 5], wsf[o + 5:o + 10]
    o += 10
    w10 = wsf[o:o + 100].reshape((10, 10))
    e10 = wsf[o + 100:o + 200].reshape((10, 10))
    b10 = wsf[o + 200:o + 300].reshape((10, 10))
    t10 = wsf[o + 300:o + 400].reshape((10, 10))
    fbest, fcont = wsi[0:MAX_FEATURES], wsi[MAX_FEATURES:2 * MAX_FEATURES]
    o = 2 * MAX_FEATURES
    roles, lost, ended = wsi[o:o + 2], wsi[o + 2:o + 4], wsi[o + 4:o + 6]
    act, forced, endg = wsi[o + 6:o + 8], wsi[o + 8:o + 10], wsi[o + 10:o + 12]
    o += 12
    buf = wsi[o:o + n_seg]
    stamp = wsi[o + n_seg:o + 2 * n_seg]
    stamp[:] = -1
    sub_ws = (nrm, act, forced, y0p, w0p, y1p, w1p, knp, enp, ktp, etp, vn0p, vt0p, fn0p, ft0p,
              endg)  # _substep's scratch
    paper = integ == INTEGRATOR_PAPER
    query = 0
    gvx, gvy = grav[0], grav[1]
    for ii in range(idx.size):
        i = idx[ii]
        r = 0.5 * diam[i]
        g = 0 if gas_uniform else i
        ux, uy = gas_u[g, 0], gas_u[g, 1]
        curved = ux != 0.0 or uy != 0.0 or gvx != 0.0 or gvy != 0.0
        lead_i = 0.0 if curved else lead  # a forced contact stops at the step's end
        pieces = 0
        still = 0  # consecutive pieces of no length (NO_PROGRESS_PIECES)
        jam = False
        t_last = remaining[i]
        tiny = touch_tol * (remaining[i] + lead_i)
        while status[i] == ACTIVE and (remaining[i] > 0.0
                                  or (in_contact[i] and remaining[i] > -lead_i)):
            pieces += 1
            if pieces > max_pieces:
                return -1 - i
            if pieces > 1:
                still = still + 1 if abs(t_last - remaining[i]) <= tiny else 0
                t_last = remaining[i]
                if still > NO_PROGRESS_PIECES:
                    jam = True
                    break
            h = remaining[i] + lead_i if in_contact[i] else remaining[i]
            if not in_contact[i]:
                # hot path: sqrt for hypot and one expm1 for both exponentials
                hit_known = (pieces == 1 and ii < known.shape[0]
                             and known[ii, KNOWN_FRAC] >= 0.0)
                rate = _drag_rate(ux - v[i, 0], uy - v[i, 1], drag_k[i, DRAG_K_RE],
                                  drag_k[i, DRAG_K_STOKES], rho_f, gas_eps[g], drag_law)
                x1, y1, v1x, v1y, reach = free_flight(x[i, 0], x[i, 1], v[i, 0], v[i, 1], ux, uy,
                                                      gvx, gvy, rate, h)
                chx, chy = x1 - x[i, 0], y1 - x[i, 1]
                travel = math.sqrt(chx * chx + chy * chy)
                frac = np.inf
                seg = -1
                nx = 0.0
                ny = 0.0
                face = -1
                if hit_known:  # settle_slots' swept test of this chord (to round-off)
                    frac, seg = known[ii, KNOWN_FRAC], int(known[ii, KNOWN_SEGMENT])
                    nx, ny = known[ii, KNOWN_NX], known[ii, KNOWN_NY]
                    face = int(known[ii, KNOWN_FACE])
                elif _near_chord(x[i, 0], x[i, 1], x1, y1, travel, r, dg, dg_lower,
                                 dg_spacing):
                    query += 1
                    nc = _gather(cells, x[i, 0], x[i, 1], x1, y1, buf, stamp, query)
                    frac, seg, nx, ny, face = _swept(x[i, 0], x[i, 1], chx, chy, r, 1.0, buf,
                                                     nc, walls, stamp, query)
                if frac == np.inf:
                    x[i, 0], x[i, 1] = x1, y1
                    v[i, 0], v[i, 1] = v1x, v1y
                    remaining[i] = 0.0
                    continue
                target = frac * reach
                if curved:
                    t_hit = frac * h
                elif rate > 0.0:
                    t_hit = -math.log1p(-rate * target) / rate
                else:
                    t_hit = target
                t_hit = min(t_hit, h)
                x[i, 0] += frac * chx
                x[i, 1] += frac * chy
                dh = math.exp(-rate * t_hit)
                rch = -math.expm1(-rate * t_hit) / rate if rate > 0.0 else t_hit
                v[i, 0] = ux + (v[i, 0] - ux) * dh + gvx * rch
                v[i, 1] = uy + (v[i, 1] - uy) * dh + gvy * rch
                remaining[i] -= t_hit
                hold = math.sqrt(HOLD_FACTOR * rate * overlap_frac * diam[i] * math.hypot(
                    ux - v[i, 0], uy - v[i, 1]))
                _open_slot(i, slot0, nx, ny, seg, rate, t_end_step - remaining[i], 0.0, hold,
                           parts, con, walls, model)
                cf[i, 0, CF_FACE] = face
                if face >= 0 and t_col_fixed <= 0.0:  # a concave wall's stiffness floor
                    _concave_floor(i, face, nx, ny, v, mass, diam, cf, overlap_frac, tang,
                                   length, end_vertex, v_in)
                if integ != INTEGRATOR_EXACT:  # a second feature touched at once: slot 1 too
                    query += 1
                    ex, ey = x[i, 0], x[i, 1]
                    nc = _gather(cells, ex, ey, ex, ey, buf, stamp, query)
                    nf = _features(ex, ey, r * (1.0 + touch_tol), buf, nc, walls, fb)
                    roles[0], roles[1] = 1, 0
                    _match(i, ex, ey, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest,
                           fcont)
                    bf = _best_new(fb, nf, fcont, r, touch_tol, no_over)
                    if bf >= 0:
                        rate = _drag_rate(ux - v[i, 0], uy - v[i, 1], drag_k[i, DRAG_K_RE],
                                          drag_k[i, DRAG_K_STOKES], rho_f, gas_eps[g],
                                          drag_law)
                        _open_slot(i, slot1, fb[bf, FEAT_NX], fb[bf, FEAT_NY],
                                   int(fb[bf, FEAT_SEGMENT]), rate,
                                   t_end_step - remaining[i], floor_frac, 0.0, parts, con, walls,
                                   model)
                        _set_constants(i, slot0, c_v_in[i, 0, 0], c_v_in[i, 0, 1],
                                       c_n_in[i, 0, 0], c_n_in[i, 0, 1], floor_frac, 0.0, parts,
                                       con, model)
                continue
            x0x, x0y = x[i, 0], x[i, 1]
            mi = mass[i]
            if integ != INTEGRATOR_EXACT:
                # -- paper / verlet: one sub-step with the forces of every slot summed -------
                if c_slots[i] == 2 and min(c_steps[i, 0], c_steps[i, 1]) > (
                        CORNER_COLLISION_TIMES * steps_per_contact):
                    jam = True
                    break
                hs = _substep(i, paper, h, t_end_step - remaining[i], ux, uy, gvx, gvy, parts,
                              con, model, sub_ws)
                remaining[i] -= hs
                ex, ey = x[i, 0], x[i, 1]
                query += 1
                nc = _gather(cells, ex, ey, ex, ey, buf, stamp, query)
                nf = _features(ex, ey, r, buf, nc, walls, fb)
                for s in range(2):
                    roles[s] = 0 if act[s] == 0 else (2 if endg[s] == 1 else 1)
                _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest,
                       fcont)
                bf = _best_new(fb, nf, fcont, r, touch_tol, need_over)
                _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
                for s in range(2):
                    ended[s] = 1 if (act[s] == 1 and (lost[s] == 1 or endg[s] == 1)) else 0
                n_ev = _end_slots(i, ended, t_end_step - remaining[i], parts, con, ev, n_ev)
                if bf >= 0 and c_slots[i] < 2:  # touched during the sub-step: a new contact
                    rate = _drag_rate(ux - v[i, 0], uy - v[i, 1], drag_k[i, DRAG_K_RE],
                                      drag_k[i, DRAG_K_STOKES], rho_f, gas_eps[g], drag_law)
                    sn = c_slots[i]
                    _open_slot(i, sn, fb[bf, FEAT_NX], fb[bf, FEAT_NY],
                               int(fb[bf, FEAT_SEGMENT]), rate, t_end_step - remaining[i],
                               floor_frac, 0.0, parts, con, walls, model)
                    cf[i, sn, CF_OVERLAP] = fb[bf, FEAT_OVERLAP]
                continue
            if c_slots[i] == 1:
                # -- one contact: the exact piece, cut short at a second touch --------------
                nx, ny = c_normal[i, 0, 0], c_normal[i, 0, 1]
                tx, ty = -ny, nx
                y0 = cf[i, 0, CF_OVERLAP]
                yd0 = -(v[i, 0] * nx + v[i, 1] * ny)
                w0 = c_stretch[i, 0, 0] * tx + c_stretch[i, 0, 1] * ty
                wd0 = v[i, 0] * tx + v[i, 1] * ty
                rr = cf[i, 0, CF_DRAG_RATE]
                psi_n, omega_n = cf[i, 0, CF_PSI_N], cf[i, 0, CF_OMEGA_N]
                psi_t = cf[i, 0, CF_PSI_T]
                psi, w2 = drag_damping(psi_n, omega_n, rr)
                if w2 <= 0.0:
                    status[i] = ERROR  # flagged with its reason by the caller
                    in_contact[i] = False
                    c_slots[i] = 0
                    break
                om = math.sqrt(w2)
                at = psi_t + 0.5 * rr
                if coulomb:  # Eq. (14): no spring, so no stretch; drag alone damps w'
                    w0, at, psi_t = 0.0, 0.5 * rr, 0.0
                hmax = cf[i, 0, CF_T_COL] / steps_per_contact
                if cf[i, 0, CF_FACE] >= 0.0 and not curved:  # on a face, with no forcing: the
                    # time it surely stays the contact feature, plus that rule
                    # (contact.face_pieces)
                    hmax = hmax + _face_time(x0x, x0y, int(cf[i, 0, CF_FACE]), tx, ty, w0,
                                             wd0, at, psi_t, a, tang, length, end_vertex, v_in)
                hp, ending, y1, yd1, w1, wd1, peak = _single_eval(
                    min(h, hmax), y0, yd0, w0, wd0, psi, om, at, psi_t)
                ms, sg = np.nan, 0.0  # sticking; sliding under the Coulomb cap: mu_f sgn(w')
                t_stick = np.inf  # Eq. (14): when the slip stops in this piece
                if coulomb:  # cut where F_n changes sign; the slip stops inside, if at all
                    ms, sg, t_f = _coulomb_mode(mu_f, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N], y0,
                                                yd0, wd0, psi, om, hp)
                    if t_f < hp:
                        hp, ending, y1, yd1, w1, wd1, peak = _single_eval(
                            t_f, y0, yd0, w0, wd0, psi, om, at, psi_t)
                    t_stick = _coulomb_stick(hp, wd0, ms, sg, rr, y0, yd0, psi, om)
                    w1, wd1 = _coulomb_tang(hp, w0, wd0, ms, rr, y0, yd0, psi, om, t_stick)
                elif mu_f < np.inf:
                    ms, sg, w0 = _slide_mode(mu_f, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N],
                                         cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], mi, psi, om, y0,
                                         yd0, w0, wd0)
                    t_f = _friction_cut(hp, mu_f, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N],
                                        cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], mi, y0, yd0, w0,
                                        wd0, psi, om, at, psi_t, ms, sg, rr, bisections)
                    if t_f < hp:
                        hp, ending, y1, yd1, w1, wd1, peak = _single_eval(
                            t_f, y0, yd0, w0, wd0, psi, om, at, psi_t)
                    w1, wd1 = _tang_state(hp, w0, wd0, at, psi_t, ms, rr, y0, yd0, y1, yd1)
                ex = x0x + (-(y1 - y0) * nx + (w1 - w0) * tx)
                ey = x0y + (-(y1 - y0) * ny + (w1 - w0) * ty)
                query += 1
                nc = _gather(cells, ex, ey, ex, ey, buf, stamp, query)
                nf = _features(ex, ey, r, buf, nc, walls, fb)
                roles[0], roles[1] = 1, 0
                _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest,
                       fcont)
                bf = np.int64(-1)
                tau = np.inf
                for f in range(nf):
                    if fcont[f] == 1:
                        continue
                    tf = _touch_time(x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at,
                                     psi_t, fb[f, FEAT_VERTEX] == 1.0, fb[f, FEAT_PX],
                                     fb[f, FEAT_PY], fb[f, FEAT_NX], fb[f, FEAT_NY], r, hp,
                                     bisections, touch_tol, ms, rr)
                    if tf == np.inf:  # touching it, moving away all the piece: no touch
                        continue
                    if bf < 0 or tf < tau or (tf == tau and _before(fb, f, bf)):
                        bf = f
                        tau = tf
                trunc = bf >= 0
                if trunc:
                    t_vertex = fb[bf, FEAT_VERTEX] == 1.0
                    t_px, t_py = fb[bf, FEAT_PX], fb[bf, FEAT_PY]
                    t_nx, t_ny = fb[bf, FEAT_NX], fb[bf, FEAT_NY]
                    t_seg = int(fb[bf, FEAT_SEGMENT])
                    hp, ending, y1, yd1, w1, wd1, peak = _single_eval(
                        tau, y0, yd0, w0, wd0, psi, om, at, psi_t)
                    if coulomb:
                        w1, wd1 = _coulomb_tang(hp, w0, wd0, ms, rr, y0, yd0, psi, om, t_stick)
                    elif ms == ms:
                        w1, wd1 = _tang_state(hp, w0, wd0, at, psi_t, ms, rr, y0, yd0, y1, yd1)
                    ex = x0x + (-(y1 - y0) * nx + (w1 - w0) * tx)
                    ey = x0y + (-(y1 - y0) * ny + (w1 - w0) * ty)
                cf[i, 0, CF_MAX_OVERLAP] = max(cf[i, 0, CF_MAX_OVERLAP], peak)
                dn = _dissipation(mi, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N], rr, y0, yd0, y1,
                                  yd1)
                dt_ = _dissipation(mi, cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], rr, w0, wd0, w1,
                                   wd1)
                cf[i, 0, CF_WORK_N] += 0.5 * cf[i, 0, CF_K_N] * (y1 * y1 - y0 * y0) + dn
                if ms == ms:  # sliding: the particle's loss (drag's share by the trapezoid)
                    cf[i, 0, CF_WORK_T] -= 0.5 * mi * ((wd1 * wd1 - wd0 * wd0)
                                                       + rr * hp * (wd0 * wd0 + wd1 * wd1))
                    if coulomb:  # no spring: nothing is stretched
                        w1 = 0.0
                    else:
                        w1 = _capped_stretch(mu_f, sg, cf[i, 0, CF_K_N], cf[i, 0, CF_ETA_N],
                                             cf[i, 0, CF_K_T], cf[i, 0, CF_ETA_T], y1, yd1,
                                             wd1)
                else:
                    cf[i, 0, CF_WORK_T] += 0.5 * cf[i, 0, CF_K_T] * (w1 * w1 - w0 * w0) + dt_
                x[i, 0], x[i, 1] = ex, ey
                v[i, 0] = -yd1 * nx + wd1 * tx
                v[i, 1] = -yd1 * ny + wd1 * ty
                v[i, 0] += rr * hp * ux + hp * gvx
                v[i, 1] += rr * hp * uy + hp * gvy
                c_stretch[i, 0, 0], c_stretch[i, 0, 1] = w1 * tx, w1 * ty
                cf[i, 0, CF_OVERLAP] = y1
                c_steps[i, 0] += 1
                remaining[i] = -lead_i if hp >= h else remaining[i] - hp
                if trunc:  # the surface touched a second feature: slot 1 opens there
                    snx, sny = t_nx, t_ny
                    if t_vertex:
                        rx, ry = ex - t_px, ey - t_py
                        dd = math.hypot(rx, ry)
                        if dd > 0.0:
                            snx, sny = rx / dd, ry / dd
                    rate = _drag_rate(ux - v[i, 0], uy - v[i, 1], drag_k[i, DRAG_K_RE],
                                      drag_k[i, DRAG_K_STOKES], rho_f, gas_eps[g], drag_law)
                    _open_slot(i, slot1, snx, sny, t_seg, rate, t_end_step - remaining[i],
                               floor_frac, 0.0, parts, con, walls, model)
                    # touching it already where slot 0 began: a hit on two walls at once
                    if _gap(c_x_in[i, 0, 0], c_x_in[i, 0, 1], t_vertex, t_px, t_py, t_nx, t_ny,
                            r) <= touch_tol * r:
                        _set_constants(i, slot0, c_v_in[i, 0, 0], c_v_in[i, 0, 1],
                                       c_n_in[i, 0, 0], c_n_in[i, 0, 1], floor_frac, 0.0, parts,
                                       con, model)
                ended[0], ended[1] = 0, 0
                if ending:
                    ended[0] = 1
                elif not trunc:
                    _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
                    ended[0] = lost[0]
                elif hp > 0.0:  # slot 0 found again where the piece was cut short
                    query += 1
                    nc = _gather(cells, ex, ey, ex, ey, buf, stamp, query)
                    nf = _features(ex, ey, r, buf, nc, walls, fb)
                    roles[0], roles[1] = 1, 2
                    _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol,
                           fbest, fcont)
                    _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
                    ended[0] = lost[0]
                _keep_energy(i, slot0, y1, 0.0 if ended[0] == 1 else cf[i, 0, CF_OVERLAP], v, mass,
                             cf)
                if ended[0] == 1:
                    n_ev = _end_slots(i, ended, t_end_step - remaining[i], parts, con, ev, n_ev)
                continue
            # -- two contacts: the exact flow of the linear pair --------------------------
            if min(c_steps[i, 0], c_steps[i, 1]) > CORNER_COLLISION_TIMES * steps_per_contact:
                jam = True
                break
            for s in range(2):
                nrm[s, 0], nrm[s, 1] = c_normal[i, s, 0], c_normal[i, s, 1]
                y0p[s] = cf[i, s, CF_OVERLAP]
                w0p[s] = c_stretch[i, s, 0] * -nrm[s, 1] + c_stretch[i, s, 1] * nrm[s, 0]
                knp[s], enp[s] = cf[i, s, CF_K_N], cf[i, s, CF_ETA_N]
                ktp[s], etp[s] = cf[i, s, CF_K_T], cf[i, s, CF_ETA_T]
                if coulomb:  # Eq. (14): no tangential springs, the friction at the end
                    w0p[s], ktp[s], etp[s] = 0.0, 0.0, 0.0
            rr = cf[i, 0, CF_DRAG_RATE]
            hp = min(h, min(cf[i, 0, CF_T_COL], cf[i, 1, CF_T_COL]) / steps_per_contact)
            v0x, v0y = v[i, 0], v[i, 1]
            scale = _pair_system(mi, hp, nrm, y0p, w0p, knp, enp, ktp, etp, rr, ux, uy, gvx,
                                 gvy, v0x, v0y, am, z0)
            span = scale * hp
            _pair_state(am, z0, 1.0, z, w5, e5, b5, t5, degree, norm_max, max_sq)
            out = False
            for s in range(2):
                y1p[s] = y0p[s] - ((span * z[0]) * nrm[s, 0] + (span * z[1]) * nrm[s, 1])
                if y1p[s] <= 0.0:
                    out = True
            fr = 1.0
            if out:  # first return of an overlap to zero, by bisection
                lo, hi = 0.0, 1.0
                for _ in range(bisections):
                    mid = 0.5 * (lo + hi)
                    _pair_state(am, z0, mid, z, w5, e5, b5, t5, degree, norm_max, max_sq)
                    ya = y0p[0] - ((span * z[0]) * nrm[0, 0] + (span * z[1]) * nrm[0, 1])
                    yb = y0p[1] - ((span * z[0]) * nrm[1, 0] + (span * z[1]) * nrm[1, 1])
                    if min(ya, yb) > 0.0:
                        lo = mid
                    else:
                        hi = mid
                        y1p[0], y1p[1] = ya, yb
                fr = hi
            for s in range(2):
                ended[s] = 1 if (out and y1p[s] <= 0.0) else 0
            _pair_gram(am, z0, fr, z, gram, w10, e10, b10, t10, degree, norm_max, max_sq)
            d1x, d1y = span * z[0], span * z[1]
            v1x, v1y = scale * z[2], scale * z[3]
            gs = hp * scale * scale
            g00, g01, g10, g11 = gram[2, 2] * gs, gram[2, 3] * gs, gram[3, 2] * gs, \
                gram[3, 3] * gs
            for s in range(2):
                n0, n1 = nrm[s, 0], nrm[s, 1]
                t0, t1 = -n1, n0
                y1s = 0.0 if ended[s] == 1 else y0p[s] - (d1x * n0 + d1y * n1)
                w1s = w0p[s] + (d1x * t0 + d1y * t1)
                y1p[s], w1p[s] = y1s, w1s
                cf[i, s, CF_MAX_OVERLAP] = max(cf[i, s, CF_MAX_OVERLAP], y1s)
                # largest overlap inside: where its rate changes sign, by bisection
                if -(v0x * n0 + v0y * n1) > 0.0 and -(v1x * n0 + v1y * n1) <= 0.0:
                    lo, hi = 0.0, fr
                    for _ in range(bisections):
                        mid = 0.5 * (lo + hi)
                        _pair_state(am, z0, mid, z, w5, e5, b5, t5, degree, norm_max, max_sq)
                        if -(z[2] * n0 + z[3] * n1) > 0.0:
                            lo = mid
                        else:
                            hi = mid
                    _pair_state(am, z0, lo, z, w5, e5, b5, t5, degree, norm_max, max_sq)
                    y_top = y0p[s] - ((span * z[0]) * n0 + (span * z[1]) * n1)
                    cf[i, s, CF_MAX_OVERLAP] = max(cf[i, s, CF_MAX_OVERLAP], y_top)
                qn = n0 * (g00 * n0 + g01 * n1) + n1 * (g10 * n0 + g11 * n1)
                qt = t0 * (g00 * t0 + g01 * t1) + t1 * (g10 * t0 + g11 * t1)
                cf[i, s, CF_WORK_N] += (0.5 * knp[s] * (y1s * y1s - y0p[s] * y0p[s])
                                        + enp[s] * qn)
                cf[i, s, CF_WORK_T] += (0.5 * ktp[s] * (w1s * w1s - w0p[s] * w0p[s])
                                        + etp[s] * qt)
            if coulomb:
                v1x, v1y = _coulomb_corner(i, mi, mu_f, fr * hp, hp * span * gram[0, 4],
                                           hp * span * gram[1, 4], nrm, y0p, y1p, knp, enp,
                                           v1x, v1y, cf)
                w1p[0], w1p[1] = 0.0, 0.0
            x[i, 0] = x0x + d1x
            x[i, 1] = x0y + d1y
            v[i, 0], v[i, 1] = v1x, v1y
            for s in range(2):
                c_stretch[i, s, 0] = w1p[s] * -nrm[s, 1]
                c_stretch[i, s, 1] = w1p[s] * nrm[s, 0]
                cf[i, s, CF_OVERLAP] = y1p[s]
                c_steps[i, s] += 1
            hs = fr * hp
            remaining[i] = -lead_i if hs >= h else remaining[i] - hs
            ex, ey = x[i, 0], x[i, 1]
            query += 1
            nc = _gather(cells, ex, ey, ex, ey, buf, stamp, query)
            nf = _features(ex, ey, r, buf, nc, walls, fb)
            roles[0] = 2 if ended[0] == 1 else 1
            roles[1] = 2 if ended[1] == 1 else 1
            _match(i, x0x, x0y, r, fb, nf, c_normal, roles, cos_same, touch_tol, fbest, fcont)
            _reevaluate(i, fb, nf, fbest, fcont, roles, c_normal, c_stretch, cf, lost)
            for s in range(2):
                ended[s] = 1 if (ended[s] == 1 or lost[s] == 1) else 0
                _keep_energy(i, s, y1p[s], 0.0 if ended[s] == 1 else cf[i, s, CF_OVERLAP], v,
                             mass, cf)
            n_ev = _end_slots(i, ended, t_end_step - remaining[i], parts, con, ev, n_ev)
        if jam:  # its contacts end here, with their works so far; then it is flagged
            for s in range(2):
                ended[s] = 1 if s < c_slots[i] else 0
            n_ev = _end_slots(i, ended, t_end_step - remaining[i], parts, con, ev, n_ev)
            status[i], in_contact[i], c_slots[i], remaining[i] = ERROR, False, 0, JAMMED
    return n_ev - ev0
