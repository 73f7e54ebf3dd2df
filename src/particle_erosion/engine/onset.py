"""Contact onset: the spring-dashpot constants of a new contact (Eqs. 12-13 closed by
:mod:`particle_erosion.contact.closures` from the restitution targets at the impact angle;
the tangential Eq. 27 by Halley's iteration from a fitted start, which agrees with Lambert W to
round-off), the concave stiffness floor (``docs/concave_contacts.md``) and the opening of a
contact slot.
"""

from __future__ import annotations

import math

from numba import njit

from particle_erosion import kernel_cache as _kernel_cache
from particle_erosion.contact import closures as _closures
from particle_erosion.contact import collision_time as _collision_time
from particle_erosion.contact import coulomb as _coulomb
from particle_erosion.contact import face_pieces as _face_pieces
from particle_erosion.contact import onset_law as _onset_law
from particle_erosion.contact import propagator as _propagator
from particle_erosion.contact import substep as _substep
from particle_erosion.contact import tangential as _tangential
from particle_erosion.contact.collision_time import CONCAVE_RADIUS_FLOOR, stiffness_factor
from particle_erosion.contact.coulomb import TANGENTIAL_COULOMB, coulomb_restitution_scalar
from particle_erosion.contact.onset_law import contact_constants
from particle_erosion.contact.tangential import damping_parameter_halley_scalar
from particle_erosion.engine.layout import (
    CF_DRAG_RATE,
    CF_E_N,
    CF_E_T,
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
    CF_T_ONSET,
    CF_WORK_N,
    CF_WORK_T,
    REST_ANGLE,
    REST_E_N,
    REST_E_T,
)
from particle_erosion.engine.numerics import NO_REFCOUNT, _interp
from particle_erosion.engine.tables import REST_POLYNOMIAL, REST_TABLE

CONTACT_LAWS_STAMP = _kernel_cache.kernels_fingerprint(
    (_closures, _collision_time, _tangential, _onset_law, _propagator, _face_pieces,
     _substep, _coulomb))
"""Fingerprint of the :mod:`particle_erosion.contact` modules whose compiled laws the kernels
call (a constant of this module, so that an edited law drops the cached kernels, as
``engine.flight.DRAG_LAWS_STAMP`` does for the drag laws)."""

DEG_PER_RAD = 180.0 / math.pi
"""Degrees per radian (a restitution table's angles are in degrees)."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def restitution_targets(rest_kind, rest_tab, beta):
    """``(e_N, e_T)`` at the impact angle ``beta`` (rad) of the restitution model packed as
    ``(rest_kind, rest_tab)`` (:func:`~particle_erosion.engine.tables.restitution_table`): the
    polynomial fits by Horner's scheme (as ``numpy.polynomial.polynomial.polyval``), a table
    linear in degrees (as ``np.interp``), or the constants. The models of
    :mod:`particle_erosion.restitution` evaluate their targets with it too."""
    if rest_kind == REST_POLYNOMIAL:
        e_n = 0.0
        e_t = 0.0
        for k in range(rest_tab.shape[1] - 1, -1, -1):
            e_n = e_n * beta + rest_tab[REST_E_N, k]
            e_t = e_t * beta + rest_tab[REST_E_T, k]
        return e_n, e_t
    if rest_kind == REST_TABLE:
        deg = beta * DEG_PER_RAD
        return (_interp(deg, rest_tab[REST_ANGLE], rest_tab[REST_E_N]),
                _interp(deg, rest_tab[REST_ANGLE], rest_tab[REST_E_T]))
    return rest_tab[REST_E_N, 0], rest_tab[REST_E_T, 0]


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _onset_constants(m, d, v0n, v0t, closure, rest_kind, rest_tab, overlap_frac,
                     t_col_fixed, rule):
    """The constants of a contact from its onset speeds: the restitution targets at the impact
    angle (:func:`restitution_targets`), then
    :func:`~particle_erosion.contact.onset_law.contact_constants` with the tangential root by
    Halley's iteration."""
    e_n, e_t = restitution_targets(rest_kind, rest_tab, math.atan2(v0n, v0t))
    t_col, k_n, eta_n, psi_n, omega_n, _, psi_t, k_t, eta_t = contact_constants(
        m, d, v0n, e_n, damping_parameter_halley_scalar(e_t), closure, overlap_frac,
        t_col_fixed, rule)
    return e_n, e_t, t_col, k_n, eta_n, k_t, eta_t, psi_n, omega_n, psi_t


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _set_constants(i, s, vx, vy, nx, ny, floor_frac, hold, parts, con, model):
    """Close slot ``s``'s contact constants (``con.cf[i, s]``) from the onset velocity (from
    the speed where ``floor_frac > 0``; the normal speed raised to ``hold`` at the impact
    angle), by the contact model ``model`` (:class:`~particle_erosion.engine.state.Model`)
    for particle ``i`` of ``parts``. Under Eq. (14) (``model.tangential``) the ``e_T`` target
    is Eq. (14)'s closed form (``contact.coulomb.coulomb_restitution_scalar``); the spring's
    constants are closed as ever but not used."""
    cf = con.cf
    vn = vx * nx + vy * ny
    tx, ty = vx - vn * nx, vy - vn * ny
    v0n = max(-vn, 0.0)
    v0t = math.hypot(tx, ty)
    if floor_frac > 0.0:
        speed = math.hypot(vx, vy)
        v0n = max(v0n, floor_frac * speed)
        lam = speed / v0n if v0n > 0.0 else 1.0
        v0n, v0t = lam * v0n, lam * v0t
    if hold > v0n and v0n > 0.0:
        v0t = v0t * (hold / v0n)
        v0n = hold
    (cf[i, s, CF_E_N], cf[i, s, CF_E_T], cf[i, s, CF_T_COL], cf[i, s, CF_K_N],
     cf[i, s, CF_ETA_N], cf[i, s, CF_K_T], cf[i, s, CF_ETA_T], cf[i, s, CF_PSI_N],
     cf[i, s, CF_OMEGA_N], cf[i, s, CF_PSI_T]) = _onset_constants(
        parts.mass[i], parts.diam[i], v0n, v0t, model.closure, model.rest_kind,
        model.rest_tab, model.overlap_frac, model.t_col_fixed, model.overlap_rule)
    if model.tangential == TANGENTIAL_COULOMB:
        cf[i, s, CF_E_T] = coulomb_restitution_scalar(v0n, v0t, cf[i, s, CF_PSI_N],
                                                      cf[i, s, CF_OMEGA_N], model.friction)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _concave_floor(i, k, nx, ny, v, mass, diam, cf, overlap_frac, tang, length, end_vertex,
                   v_in):
    """Raise slot 0's rates where its onset face ``k`` bends towards the particle (normal
    ``(nx, ny)``): ``contact.collision_time.curvature_stiffness_factor`` with the curvature of
    the centre's path at the face's more concave end (its turn over the mean length of the
    two segments, ``concave_path_curvature``); rates times ``lambda``, stiffnesses times
    ``lambda^2``, so the targets are kept (``docs/concave_contacts.md``)."""
    r = 0.5 * diam[i]
    side = 1.0 if -tang[k, 1] * nx + tang[k, 0] * ny >= 0.0 else -1.0
    kappa = 0.0
    for end in range(2):
        q = v_in[k] if end == 0 else end_vertex[k]
        if q < 0 or q >= tang.shape[0]:
            continue
        cross = tang[k, 0] * tang[q, 1] - tang[k, 1] * tang[q, 0]
        rise = side * cross if end == 1 else -side * cross
        if rise <= 0.0:
            continue
        turn = math.atan2(abs(cross), tang[k, 0] * tang[q, 0] + tang[k, 1] * tang[q, 1])
        bend = 0.5 * (length[k] + length[q]) / turn
        kappa = max(kappa, 1.0 / max(bend - r, CONCAVE_RADIUS_FLOOR * r))
    if kappa == 0.0:
        return
    vn = v[i, 0] * nx + v[i, 1] * ny
    vtx, vty = v[i, 0] - vn * nx, v[i, 1] - vn * ny
    lam = stiffness_factor(cf[i, 0, CF_E_N], vtx * vtx + vty * vty, kappa,
                           cf[i, 0, CF_K_N] / mass[i] * overlap_frac * diam[i])
    cf[i, 0, CF_T_COL] /= lam
    for c in (CF_K_N, CF_K_T):
        cf[i, 0, c] *= lam * lam
    for c in (CF_ETA_N, CF_ETA_T, CF_PSI_N, CF_OMEGA_N, CF_PSI_T):
        cf[i, 0, c] *= lam


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _open_slot(i, s, nx, ny, seg, rate, t_now, floor_frac, hold, parts, con, walls, model):
    """Open contact slot ``s`` of particle ``i`` on segment ``seg`` of ``walls``, normal
    ``(nx, ny)``, drag rate ``rate`` frozen, at time ``t_now``: the slot's fields of ``con``
    (:class:`~particle_erosion.engine.state.Contacts`) and its constants
    (:func:`_set_constants`: from flight with ``floor_frac = 0``, from the speed
    otherwise)."""
    v, x, cf = parts.v, parts.x, con.cf
    _set_constants(i, s, v[i, 0], v[i, 1], nx, ny, floor_frac, hold, parts, con, model)
    element = walls.element_of[seg]
    con.in_contact[i] = True
    con.slots[i] = s + 1
    con.element[i, s] = element
    con.wall[i, s] = walls.wall_of[element]
    con.normal[i, s, 0], con.normal[i, s, 1] = nx, ny
    con.n_in[i, s, 0], con.n_in[i, s, 1] = nx, ny
    con.v_in[i, s, 0], con.v_in[i, s, 1] = v[i, 0], v[i, 1]
    con.x_in[i, s, 0], con.x_in[i, s, 1] = x[i, 0], x[i, 1]
    con.stretch[i, s, 0] = 0.0
    con.stretch[i, s, 1] = 0.0
    con.steps[i, s] = 0
    cf[i, s, CF_DRAG_RATE] = rate
    cf[i, s, CF_T_ONSET] = t_now
    cf[i, s, CF_WORK_N] = 0.0
    cf[i, s, CF_WORK_T] = 0.0
    cf[i, s, CF_MAX_OVERLAP] = 0.0
    cf[i, s, CF_OVERLAP] = 0.0
    cf[i, s, CF_FACE] = -1.0
