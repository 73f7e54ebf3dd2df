"""The pair phase of a step: particle-particle contacts inside the ensemble engine.

Each step, before the flight of the other particles, :class:`PairPhase` finds the candidate
pairs of :mod:`particle_erosion.engine.neighbours` (centres within
:func:`~particle_erosion.engine.neighbours.swept_reach`) and :func:`pair_step` moves every
particle that is, or comes, in contact with another during the step, in the order of the
events (the onset of a contact, the end of a binary contact, a sub-step of a cluster):

* **Onset.** Between events the free bodies fly in straight lines; the onset of an
  approaching pair is the smaller root of ``|r + w t| = R_a + R_b`` (the form free of
  cancellation of :func:`~particle_erosion.engine.neighbours.swept_pair_times`), both bodies
  flown to it. There the contact plane is fixed (``n`` along the line of centres, from a to
  b, ``t`` turned by +90 deg) and the constants are closed from the relative velocity with the
  reduced mass ``m* = m_a m_b / (m_a + m_b)`` and ``min(d_a, d_b)`` by the engine's own
  :func:`~particle_erosion.engine.onset._onset_constants` (the wall's closures), as
  :mod:`particle_erosion.contact.pair` does, with the targets of ``[collisions].restitution``
  (constant, a correlation or a table) at the pair's impact angle ``atan2(v0n, |v0t|)``
  between the relative velocity and the contact plane (90 deg head-on). The law is one
  :class:`PairLaw`.
* **Binary contacts** (exactly two bodies in the contact cluster) follow the closed form from
  their exact onset, :func:`~particle_erosion.engine.pieces._normal_prop` and
  :func:`~particle_erosion.engine.pieces._tang_prop` of the relative coordinate, with the
  centre of mass in uniform motion and the bodies at ``x_cm -+ (m_b, m_a) / M r``: ``e_N``,
  ``e_T`` and the momentum come out to round-off whatever the step. The contact may run over
  several steps (its state is carried); it ends at ``pi / Omega_n`` after its onset. With
  Eq. (14) (``tangential = 'coulomb'``) the tangential relative velocity is
  ``v0t - sign(v0t) mu_f int |F_n| dt / m*`` (in closed form, :func:`_normal_impulse`) until
  it stops (:func:`_stick_time`), then constant at 0, as :mod:`particle_erosion.contact.pair`
  has it.
* **Clusters** (three or more bodies in contact at once: a body of a binary contact touched by
  a third) are sub-stepped at ``min t_col / steps_per_contact`` of their contacts by velocity
  Verlet on the pair forces of Eqs. (12)-(13) (:func:`_pair_force`; the dashpots at the
  predicted end velocity ``v + a h``, second order), each sub-step cut at the first
  overlap's return to zero, where that contact ends; a body touching a cluster body is found
  at the end of a cluster's sub-step. A cluster stays sub-stepped until its last contact ends.
  With Eq. (14), ``F_t = -mu_f |F_n| slip`` (``slip`` the sign of the tangential relative
  velocity at the onset) until the slip vanishes, found at the end of a sub-step and placed
  inside it linearly (:func:`_stick_test`: the friction after it is taken back), then 0:
  second order, measured (``tests/test_engine_pairs.py``).

**Walls** (:class:`PairWalls`). A particle starts the phase where the engine left it, at
``t1 - remaining``. A free body's straight line is good until its surface could touch a wall
(its *wall horizon*, :func:`_wall_horizon`, never late, from the distance grid); an onset
after either body's horizon is not taken in this step (the body goes to the engine's flight,
which resolves its wall contact; the pair is looked at again in the next step), and a particle
in a wall contact is left to the engine. A body whose contact ends in the step is **handed
back** there: its time left is ``t1 - t_release``, and the engine's flight does the rest of
its step (drag, gravity, its wall contacts); a body whose contact is open at ``t1`` has none
left (drag and gravity do not act in its contact, ``docs/pair_contacts.md``). A pair found
already overlapping (the engine's flight, e.g. a wall rebound, took a body into another
within a step, unseen) opens there with its overlap, sub-stepped, and is counted
(:attr:`PairPhase.late_onsets`). A wall is not a member of a pair contact yet: a binary
contact whose bodies could reach a wall before it ends is counted
(:attr:`PairPhase.near_wall`). Each ended contact is a row of :attr:`PairPhase.events`
(``PAIR_EVENT_COLUMNS``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from particle_erosion.contact.closures import CLOSURE_CODES
from particle_erosion.contact.collision_time import OVERLAP_RULE_CODES
from particle_erosion.contact.coulomb import (
    TANGENTIAL_CODES,
    TANGENTIAL_COULOMB,
    coulomb_restitution_scalar,
)
from particle_erosion.contact.coulomb import normal_impulse as _normal_impulse
from particle_erosion.contact.coulomb import stick_time as _stick_time
from particle_erosion.contact.substep import contact_force
from particle_erosion.engine.layout import (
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
    EVENT_FIELDS,
)
from particle_erosion.engine.neighbours import (
    KeptPairs,
    candidate_pairs_among,
    largest_speed,
    pair_lists,
    swept_reach,
)
from particle_erosion.engine.onset import _onset_constants
from particle_erosion.engine.pieces import _normal_prop, _tang_prop
from particle_erosion.engine.tables import restitution_table
from particle_erosion.engine.wall_query import clearance

if TYPE_CHECKING:
    from particle_erosion.config import CaseConfig

# -- contact state: floats ---------------------------------------------------------------------
(PC_T_ON, PC_T_PREV, PC_NX, PC_NY, PC_RON_X, PC_RON_Y, PC_RPREV_X, PC_RPREV_Y, PC_VCM_X,
 PC_VCM_Y, PC_WIN_X, PC_WIN_Y, PC_V0N, PC_V0T, PC_E_N, PC_E_T, PC_T_COL, PC_K_N, PC_ETA_N,
 PC_K_T, PC_ETA_T, PC_PSI_N, PC_OMEGA_N, PC_PSI_T, PC_MASS, PC_REACH, PC_WORK_N, PC_WORK_T,
 PC_MAX_OVERLAP, PC_FN, PC_FT, PC_COULOMB, PC_MU, PC_T_STICK, PC_SLIP,
 PC_SLIP_SAVE, PC_WT0, PC_V0N_CLOSED, PC_END_REACH, PC_FOUND) = range(40)
PC_FIELDS = 40
# -- contact state: ints ---------------------------------------------------------------------
PI_A, PI_B, PI_MODE, PI_CLUSTER = range(4)
PI_FIELDS = 4
MODE_BINARY = 1
MODE_CLUSTER = 2

PAIR_EVENT_COLUMNS = (
    ("particle_a", "1", "index of body a (its parcel id)"),
    ("particle_b", "1", "index of body b (its parcel id)"),
    ("t_onset", "s", "time the surfaces met"),
    ("t_end", "s", "time the contact ended (the overlap back to zero)"),
    ("w_in_x", "m/s", "relative velocity v_b - v_a at the onset, x"),
    ("w_in_y", "m/s", "relative velocity v_b - v_a at the onset, y"),
    ("w_out_x", "m/s", "relative velocity v_b - v_a at the end, x"),
    ("w_out_y", "m/s", "relative velocity v_b - v_a at the end, y"),
    ("normal_x", "1", "contact normal n_ab at the onset (from a to b), x"),
    ("normal_y", "1", "contact normal n_ab at the onset (from a to b), y"),
    ("work_normal", "J", "energy the normal contact force removed from the relative motion"),
    ("work_tangential", "J", "energy the tangential contact force removed from the relative "
                             "motion"),
    ("max_overlap", "m", "largest overlap R_a + R_b - r.n"),
    ("e_n_target", "1", "normal restitution target of the contact"),
    ("e_t_target", "1", "tangential restitution target of the contact"),
    ("sub_stepped", "1", "1: part of a cluster of three or more bodies, sub-stepped; "
                         "0: binary, exact"),
)
"""Columns of the ``pair_events`` table (name, unit, meaning), one row per ended contact."""
PAIR_EVENT_FIELDS = len(PAIR_EVENT_COLUMNS)
(PE_A, PE_B, PE_T_ON, PE_T_END, PE_WIN_X, PE_WIN_Y, PE_WOUT_X, PE_WOUT_Y, PE_NX, PE_NY,
 PE_WORK_N, PE_WORK_T, PE_MAX_OVERLAP, PE_E_N, PE_E_T, PE_SUB) = range(PAIR_EVENT_FIELDS)

GAP_TOLERANCE = 1e-10
"""Gap between the surfaces at a predicted onset, as a fraction of ``R_a + R_b``, below which
the pair counts as touching (the onset of a body in a binary contact is predicted from its
straight-line motion and refined at each try)."""

MAX_EVENTS_PER_PARTICLE = 100_000
"""Guard on the events of one step, per particle in the pair phase."""

CONTACTS_PER_PARTICLE = 4
"""Contact slots kept per particle (the table grows if more are open at once)."""


class PairLaw(NamedTuple):
    """The pair contact law as the kernels take it (:class:`PairPhase` makes it from
    ``[collisions]``; ``engine/state.py``'s style: a named tuple of scalars and arrays)."""

    closure: int
    """1 for the ``mp`` closure, 0 for ``cd``."""
    rest_kind: int
    """Kind of restitution model of the pair targets (``engine.tables.REST_*``)."""
    rest_tab: np.ndarray
    """Its constants (``engine.tables.restitution_table``), at the pair's impact angle."""
    overlap_frac: float
    """Largest overlap as a fraction of ``min(d_a, d_b)`` (1)."""
    rule: int
    """1 for the ``general`` overlap rule (Eq. 53), 0 for ``elastic`` (Eq. 54)."""
    tangential: int
    """0: Eq. (13), the spring-dashpot closed from ``e_T``; 1: Eq. (14), static friction."""
    friction: float
    """``mu_f`` of Eq. (14) (1; 0 with the spring-dashpot)."""
    closing_speed: float
    """Least normal speed (m/s) a pair contact's constants are closed from
    (``[collisions].closing_speed``; 0: none), :func:`_open`."""


ERR_EVENTS = 1
ERR_CONTACTS = 2
ERR_RECORDS = 3


@njit(cache=True, error_model="numpy")
def _image(d, length, periodic):
    if periodic:
        d -= length * math.floor(d / length + 0.5)
    return d


@njit(cache=True, error_model="numpy")
def _pair_force(ci, cs, c, x, v, vpred, lx, ly, px, py):
    """Force on body b (``-`` on a) of contact ``c`` (Eqs. 12-13 on the fixed contact plane,
    ``delta_n = R_a + R_b - r.n``, ``delta_t = (r - r_onset).t``), with the velocities
    ``vpred`` in the dashpots: ``(f_n, f_t, delta_n)`` along ``n``, ``t``. With Eq. (14),
    ``f_t = -mu_f |f_n| slip``, ``slip`` the sign of the tangential relative velocity at the
    onset until the contact sticks, then 0 (:func:`_stick_test`)."""
    a, b = ci[c, PI_A], ci[c, PI_B]
    nx, ny = cs[c, PC_NX], cs[c, PC_NY]
    rx = _image(x[b, 0] - x[a, 0], lx, px)
    ry = _image(x[b, 1] - x[a, 1], ly, py)
    wx = vpred[b, 0] - vpred[a, 0]
    wy = vpred[b, 1] - vpred[a, 1]
    delta = cs[c, PC_REACH] - (rx * nx + ry * ny)
    if cs[c, PC_FOUND] > 0.0 and delta < -GAP_TOLERANCE * cs[c, PC_REACH]:
        return 0.0, 0.0, delta   # slack: found overlapping, apart on its plane, not yet clear
    u = (rx - cs[c, PC_RON_X]) * (-ny) + (ry - cs[c, PC_RON_Y]) * nx
    f_n, f_t = contact_force(cs[c, PC_K_N], cs[c, PC_ETA_N], cs[c, PC_K_T], cs[c, PC_ETA_T],
                             delta, u, wx * nx + wy * ny, wx * (-ny) + wy * nx)
    if cs[c, PC_COULOMB] > 0.0:
        f_t = -cs[c, PC_MU] * abs(f_n) * cs[c, PC_SLIP]
    return f_n, f_t, delta


@njit(cache=True, error_model="numpy")
def _coulomb_tangential(cs, c, s):
    """Tangential displacement (m) and relative velocity (m/s) of Eq. (14) contact ``c`` at
    ``s`` after its onset: ``v0t - sign(v0t) mu_f _normal_impulse(s)`` until its stick time,
    0 after (``contact.pair.CoulombExactIntegrator``)."""
    v0t = cs[c, PC_V0T]
    speed = abs(v0t)
    sign = 1.0 if v0t >= 0.0 else -1.0
    mu = cs[c, PC_MU]
    t_stick = cs[c, PC_T_STICK]
    s_eff = min(s, t_stick)
    imp, disp = _normal_impulse(s_eff, cs[c, PC_V0N], cs[c, PC_PSI_N], cs[c, PC_OMEGA_N])
    u = sign * (speed * s_eff - mu * disp)
    if s >= t_stick:
        return u, 0.0
    return u, sign * (speed - mu * imp)


@njit(cache=True, error_model="numpy")
def _binary_state(cs, c, s):
    """Relative position and velocity of binary contact ``c`` at ``s`` after its onset (closed
    form: Eqs. 12-13, or Eq. 12 with Eq. 14)."""
    nx, ny = cs[c, PC_NX], cs[c, PC_NY]
    tx, ty = -ny, nx
    d, dd = _normal_prop(s, 0.0, cs[c, PC_V0N], cs[c, PC_PSI_N], cs[c, PC_OMEGA_N])
    if cs[c, PC_COULOMB] > 0.0:
        u, ud = _coulomb_tangential(cs, c, s)
    else:
        u, ud = _tang_prop(s, 0.0, cs[c, PC_V0T], cs[c, PC_PSI_T], cs[c, PC_PSI_T])
    rx = cs[c, PC_RON_X] - d * nx + u * tx
    ry = cs[c, PC_RON_Y] - d * ny + u * ty
    return rx, ry, -dd * nx + ud * tx, -dd * ny + ud * ty, d, dd, ud


@njit(cache=True, error_model="numpy")
def _place_binary(ci, cs, c, t, rx, ry, wx, wy, x, v, mass, tp):
    """Bodies of binary contact ``c`` at time ``t`` where the relative state is ``r``, ``w``:
    the centre of mass flown uniformly from the last placement, ``x_a -= m_b / M dr``,
    ``x_b += m_a / M dr``, ``v = v_cm -+ (m_b, m_a) / M w``."""
    a, b = ci[c, PI_A], ci[c, PI_B]
    big = mass[a] + mass[b]
    fa, fb = mass[b] / big, mass[a] / big
    h = t - cs[c, PC_T_PREV]
    drx, dry = rx - cs[c, PC_RPREV_X], ry - cs[c, PC_RPREV_Y]
    vcx, vcy = cs[c, PC_VCM_X], cs[c, PC_VCM_Y]
    x[a, 0] += vcx * h - fa * drx
    x[a, 1] += vcy * h - fa * dry
    x[b, 0] += vcx * h + fb * drx
    x[b, 1] += vcy * h + fb * dry
    v[a, 0], v[a, 1] = vcx - fa * wx, vcy - fa * wy
    v[b, 0], v[b, 1] = vcx + fb * wx, vcy + fb * wy
    cs[c, PC_RPREV_X], cs[c, PC_RPREV_Y] = rx, ry
    cs[c, PC_T_PREV] = t
    tp[a] = t
    tp[b] = t


@njit(cache=True, error_model="numpy")
def _sync_binary(ci, cs, c, t, x, v, mass, tp):
    """Binary contact ``c``'s bodies at time ``t`` (closed form from the onset)."""
    omega = cs[c, PC_OMEGA_N]
    s = min(max(t - cs[c, PC_T_ON], 0.0), math.pi / omega)
    rx, ry, wx, wy, _, _, _ = _binary_state(cs, c, s)
    _place_binary(ci, cs, c, t, rx, ry, wx, wy, x, v, mass, tp)


@njit(cache=True, error_model="numpy")
def _binary_peak(cs, c, s):
    """Largest overlap of binary contact ``c`` over ``[0, s]`` after its onset."""
    psi, om = cs[c, PC_PSI_N], cs[c, PC_OMEGA_N]
    t_star = math.atan2(om, psi) / om
    d, _ = _normal_prop(min(s, t_star), 0.0, cs[c, PC_V0N], psi, om)
    return max(d, 0.0)


@njit(cache=True, error_model="numpy")
def _record(pe, n_ev, ci, cs, c, t_end, wx, wy):
    """Row ``n_ev`` of the pair events from contact ``c`` ended at ``t_end`` with relative
    velocity ``w``; returns the next row (-1 when the table is full)."""
    if n_ev >= pe.shape[0]:
        return -1
    pe[n_ev, PE_A] = ci[c, PI_A]
    pe[n_ev, PE_B] = ci[c, PI_B]
    pe[n_ev, PE_T_ON] = cs[c, PC_T_ON]
    pe[n_ev, PE_T_END] = t_end
    pe[n_ev, PE_WIN_X] = cs[c, PC_WIN_X]
    pe[n_ev, PE_WIN_Y] = cs[c, PC_WIN_Y]
    pe[n_ev, PE_WOUT_X] = wx
    pe[n_ev, PE_WOUT_Y] = wy
    pe[n_ev, PE_NX] = cs[c, PC_NX]
    pe[n_ev, PE_NY] = cs[c, PC_NY]
    pe[n_ev, PE_WORK_N] = cs[c, PC_WORK_N]
    pe[n_ev, PE_WORK_T] = cs[c, PC_WORK_T]
    pe[n_ev, PE_MAX_OVERLAP] = cs[c, PC_MAX_OVERLAP]
    pe[n_ev, PE_E_N] = cs[c, PC_E_N]
    pe[n_ev, PE_E_T] = cs[c, PC_E_T]
    pe[n_ev, PE_SUB] = 1.0 if ci[c, PI_MODE] == MODE_CLUSTER else 0.0
    return n_ev + 1


@njit(cache=True, error_model="numpy")
def _remove(ci, cs, c, n_c, nc, bin_of):
    """Drop contact ``c`` (the last one takes its slot); returns the new count."""
    a, b = ci[c, PI_A], ci[c, PI_B]
    nc[a] -= 1
    nc[b] -= 1
    if ci[c, PI_MODE] == MODE_BINARY:
        bin_of[a] = -1
        bin_of[b] = -1
    last = n_c - 1
    if c != last:
        ci[c, :] = ci[last, :]
        cs[c, :] = cs[last, :]
        if ci[c, PI_MODE] == MODE_BINARY:
            bin_of[ci[c, PI_A]] = c
            bin_of[ci[c, PI_B]] = c
    return last


@njit(cache=True, error_model="numpy")
def _in_contact(ci, n_c, i, j):
    for c in range(n_c):
        a, b = ci[c, PI_A], ci[c, PI_B]
        if (a == i and b == j) or (a == j and b == i):
            return True
    return False


@njit(cache=True, error_model="numpy")
def _open(ci, cs, n_c, i, j, t, rx, ry, wx, wy, mode, cluster, x, v, mass, diameter, law,
          at_onset, v_floor):
    """A new contact of ``i`` (a) and ``j`` (b) at ``t``, relative state ``r``, ``w`` (the
    contact plane along ``r``) under ``law`` (:class:`PairLaw`; the targets at the impact
    angle ``atan2(v0n, |v0t|)`` between ``w`` and the contact plane); the overlap is
    measured from ``|r|`` there; ``at_onset``: the surfaces meet there, else they overlap
    already (found late): no spring energy it never had, and the contact ends where the
    surfaces are clear, ``|r.n| >= R_a + R_b``, with no force while ``r.n`` is between
    (``PC_FOUND``; a contact found, ended and found again would sink deeper each time).
    With Eq. (14) the tangential spring is off and the
    ``e_T`` target is Eq. (14)'s closed form over the contact,
    ``max(0, 1 - mu_f _normal_impulse(pi / Omega_n) / |v0t|)`` (1 head-on), as
    ``contact.pair.PairContactLaw.constants`` has it. Returns its slot, -1 where the table is
    full.

    The constants are closed at the normal speed ``v_c = max(v0n, v_floor,
    law.closing_speed)``, ``v_floor`` in a cluster the largest ``v_c`` of its open contacts
    and wall members (:func:`_cluster_speed`), 0 for a binary contact (exact at any
    stiffness): by the overlap limit the stiffness goes as ``v_c^2``, and a contact opened at
    ``v0n ~ 0`` among stiffer ones would let the cluster's other forces drive its bodies
    through each other (``docs/pair_contacts.md``). The targets are taken at the true impact
    angle where ``v0n > 0`` (``|v0t|`` scaled by ``v_c / v0n``, as the wall's onset floor
    does), at ``atan2(v_c, |v0t|)`` otherwise; the motion starts from the true ``w``. A linear
    spring-dashpot's ``e_N`` does not depend on its approach speed: the floor only shortens
    the contact and lowers its overlap."""
    if n_c >= ci.shape[0]:
        return -1
    c = n_c
    dist = math.sqrt(rx * rx + ry * ry)
    nx, ny = rx / dist, ry / dist
    v0n = -(wx * nx + wy * ny)
    v0t = wx * (-ny) + wy * nx
    m = mass[i] * mass[j] / (mass[i] + mass[j])
    d = min(diameter[i], diameter[j])
    v_c = max(v0n, v_floor, law.closing_speed)
    v_t = abs(v0t) * (v_c / v0n) if 0.0 < v0n < v_c else abs(v0t)   # the true impact angle
    e_n, e_t, t_col, k_n, eta_n, k_t, eta_t, psi_n, omega_n, psi_t = _onset_constants(
        m, d, v_c, v_t, law.closure, law.rest_kind, law.rest_tab, law.overlap_frac, 0.0,
        law.rule)
    coulomb = law.tangential == TANGENTIAL_COULOMB
    t_stick = math.inf
    if coulomb:
        k_t, eta_t, psi_t = 0.0, 0.0, 0.0
        t_stick = _stick_time(abs(v0t), v0n, psi_n, omega_n, law.friction)
        e_t = coulomb_restitution_scalar(v0n, v0t, psi_n, omega_n, law.friction)
    ci[c, PI_A], ci[c, PI_B], ci[c, PI_MODE], ci[c, PI_CLUSTER] = i, j, mode, cluster
    big = mass[i] + mass[j]
    cs[c, PC_T_ON] = t
    cs[c, PC_T_PREV] = t
    cs[c, PC_NX], cs[c, PC_NY] = nx, ny
    cs[c, PC_RON_X], cs[c, PC_RON_Y] = rx, ry
    cs[c, PC_RPREV_X], cs[c, PC_RPREV_Y] = rx, ry
    cs[c, PC_VCM_X] = (mass[i] * v[i, 0] + mass[j] * v[j, 0]) / big
    cs[c, PC_VCM_Y] = (mass[i] * v[i, 1] + mass[j] * v[j, 1]) / big
    cs[c, PC_WIN_X], cs[c, PC_WIN_Y] = wx, wy
    cs[c, PC_V0N], cs[c, PC_V0T] = v0n, v0t
    cs[c, PC_V0N_CLOSED] = v_c
    cs[c, PC_E_N], cs[c, PC_E_T], cs[c, PC_T_COL] = e_n, e_t, t_col
    cs[c, PC_K_N], cs[c, PC_ETA_N], cs[c, PC_K_T], cs[c, PC_ETA_T] = k_n, eta_n, k_t, eta_t
    cs[c, PC_PSI_N], cs[c, PC_OMEGA_N], cs[c, PC_PSI_T] = psi_n, omega_n, psi_t
    cs[c, PC_MASS] = m
    cs[c, PC_REACH] = dist
    cs[c, PC_END_REACH] = dist if at_onset else max(dist, 0.5 * (diameter[i] + diameter[j]))
    cs[c, PC_FOUND] = 0.0 if at_onset else 1.0
    cs[c, PC_WORK_N] = 0.0
    cs[c, PC_WORK_T] = 0.0
    cs[c, PC_MAX_OVERLAP] = max(cs[c, PC_REACH] - dist, 0.0)
    cs[c, PC_FN] = 0.0
    cs[c, PC_FT] = 0.0
    cs[c, PC_COULOMB] = 1.0 if coulomb else 0.0
    cs[c, PC_MU] = law.friction if coulomb else 0.0
    cs[c, PC_T_STICK] = t_stick
    cs[c, PC_SLIP] = 0.0 if (not coulomb or v0t == 0.0) else (1.0 if v0t > 0.0 else -1.0)
    return c


@njit(cache=True, error_model="numpy")
def _new_cluster(cl_t, cl_h, t):
    """A free cluster slot (``cl_h <= 0``) opened at ``t`` (its sub-step ``inf`` until its
    contacts set it); -1 where every slot is taken."""
    for q in range(cl_h.shape[0]):
        if cl_h[q] <= 0.0:
            cl_t[q] = t
            cl_h[q] = math.inf
            return q
    return -1


@njit(cache=True, error_model="numpy")
def _to_cluster(ci, cs, c, cluster, t, bin_of, cl_of, cl_h, steps_per_contact):
    """Binary contact ``c`` (its bodies placed at ``t``) goes on sub-stepped in ``cluster``:
    its works so far are the kinetic energy of the relative motion it removed (an Eq. 14
    contact past its stick time stays stuck); its bodies join the cluster, whose sub-step
    becomes no longer than ``c``'s."""
    s = min(max(t - cs[c, PC_T_ON], 0.0), math.pi / cs[c, PC_OMEGA_N])
    _, _, _, _, _, dd, ud = _binary_state(cs, c, s)
    m = cs[c, PC_MASS]
    v0n, v0t = cs[c, PC_V0N], cs[c, PC_V0T]
    cs[c, PC_WORK_N] = 0.5 * m * (v0n * v0n - dd * dd)
    cs[c, PC_WORK_T] = 0.5 * m * (v0t * v0t - ud * ud)
    cs[c, PC_MAX_OVERLAP] = _binary_peak(cs, c, s)
    if s >= cs[c, PC_T_STICK]:
        cs[c, PC_SLIP] = 0.0   # Eq. (14): stuck already
    ci[c, PI_MODE] = MODE_CLUSTER
    ci[c, PI_CLUSTER] = cluster
    bin_of[ci[c, PI_A]] = -1
    bin_of[ci[c, PI_B]] = -1
    cl_of[ci[c, PI_A]] = cluster
    cl_of[ci[c, PI_B]] = cluster
    cl_h[cluster] = min(cl_h[cluster], cs[c, PC_T_COL] / steps_per_contact)


@njit(cache=True, error_model="numpy")
def _body_at(i, t, x, v, tp, bin_of, nc, ci, cs, mass):
    """Position of body ``i`` at ``t``: a free body's straight line (not committed), a binary
    contact's bodies placed there; a cluster body where it is."""
    if nc[i] == 0:
        h = t - tp[i]
        return x[i, 0] + v[i, 0] * h, x[i, 1] + v[i, 1] * h
    if bin_of[i] >= 0:
        _sync_binary(ci, cs, bin_of[i], t, x, v, mass, tp)
    return x[i, 0], x[i, 1]


@njit(cache=True, error_model="numpy")
def _commit(i, t, x, v, tp, bin_of, nc, ci, cs, mass):
    """Body ``i``'s state at ``t`` (straight flight of a free body, closed form of a binary
    one)."""
    if nc[i] == 0:
        h = t - tp[i]
        x[i, 0] += v[i, 0] * h
        x[i, 1] += v[i, 1] * h
        tp[i] = t
    elif bin_of[i] >= 0:
        _sync_binary(ci, cs, bin_of[i], t, x, v, mass, tp)


@njit(cache=True, error_model="numpy")
def _position_at(i, t, x, v, tp, bin_of, ci, cs, mass):
    """Position of free or binary body ``i`` at ``t`` (not committed): the straight line, or
    the closed form of its binary contact."""
    c = bin_of[i]
    if c < 0:
        h = t - tp[i]
        return x[i, 0] + v[i, 0] * h, x[i, 1] + v[i, 1] * h
    a, b = ci[c, PI_A], ci[c, PI_B]
    s = min(max(t - cs[c, PC_T_ON], 0.0), math.pi / cs[c, PC_OMEGA_N])
    rx, ry, _, _, _, _, _ = _binary_state(cs, c, s)
    big = mass[a] + mass[b]
    f = -mass[b] / big if i == a else mass[a] / big
    h = t - cs[c, PC_T_PREV]
    return (x[i, 0] + cs[c, PC_VCM_X] * h + f * (rx - cs[c, PC_RPREV_X]),
            x[i, 1] + cs[c, PC_VCM_Y] * h + f * (ry - cs[c, PC_RPREV_Y]))


@njit(cache=True, error_model="numpy")
def _gap_at(i, j, t, x, v, radius, tp, bin_of, ci, cs, mass, lx, ly, px, py):
    """Gap between the surfaces of free or binary bodies ``i``, ``j`` at ``t`` (m)."""
    xi, yi = _position_at(i, t, x, v, tp, bin_of, ci, cs, mass)
    xj, yj = _position_at(j, t, x, v, tp, bin_of, ci, cs, mass)
    rx = _image(xj - xi, lx, px)
    ry = _image(yj - yi, ly, py)
    return math.sqrt(rx * rx + ry * ry) - radius[i] - radius[j]


ONSET_SAMPLES = 16
"""Points at which the gap of a pair with a body in a binary contact is sampled over that
contact's rest before the first touch is bisected."""

ONSET_BISECTIONS = 60
"""Halvings of the bracket of such a pair's onset."""


@njit(cache=True, error_model="numpy")
def _predict_curved(i, j, x, v, radius, tp, bin_of, ci, cs, mass, now, t1, lx, ly, px, py):
    """Onset of a pair with a body in a binary contact: the gap on the closed form, sampled
    to that contact's end (:data:`ONSET_SAMPLES`) and bisected; inf if it stays open (the pair
    is predicted again when the contact ends)."""
    tw = t1
    for body in (i, j):
        c = bin_of[body]
        if c >= 0:
            tw = min(tw, cs[c, PC_T_ON] + math.pi / cs[c, PC_OMEGA_N])
    if tw <= now:
        return math.inf
    lo = now
    if _gap_at(i, j, lo, x, v, radius, tp, bin_of, ci, cs, mass, lx, ly, px, py) <= 0.0:
        return math.inf  # (overlapping without a contact: the pair separates)
    for q in range(1, ONSET_SAMPLES + 1):
        hi = now + (tw - now) * q / ONSET_SAMPLES
        if _gap_at(i, j, hi, x, v, radius, tp, bin_of, ci, cs, mass, lx, ly, px, py) <= 0.0:
            for _ in range(ONSET_BISECTIONS):
                mid = 0.5 * (lo + hi)
                if _gap_at(i, j, mid, x, v, radius, tp, bin_of, ci, cs, mass, lx, ly, px,
                           py) <= 0.0:
                    hi = mid
                else:
                    lo = mid
            return hi
        lo = hi
    return math.inf


@njit(cache=True, error_model="numpy")
def _predict(k, first, second, x, v, radius, tp, nc, cl_of, bin_of, ci, cs, mass, now, t1, lx,
             ly, px, py):
    """Predicted onset (s, absolute) of candidate pair ``k``: from straight-line motion, or
    on the closed form of a body's binary contact (:func:`_predict_curved`); inf where they
    separate, miss, meet after ``t1``, are in contact with each other, or one is a cluster
    body (found at the cluster's sub-steps)."""
    i, j = first[k], second[k]
    if cl_of[i] >= 0 or cl_of[j] >= 0:
        return math.inf
    if bin_of[i] >= 0 or bin_of[j] >= 0:
        if bin_of[i] == bin_of[j]:
            return math.inf
        return _predict_curved(i, j, x, v, radius, tp, bin_of, ci, cs, mass, now, t1, lx, ly,
                               px, py)
    t0 = max(tp[i], tp[j])
    hi_, hj = t0 - tp[i], t0 - tp[j]
    rx = _image(x[j, 0] + v[j, 0] * hj - x[i, 0] - v[i, 0] * hi_, lx, px)
    ry = _image(x[j, 1] + v[j, 1] * hj - x[i, 1] - v[i, 1] * hi_, ly, py)
    wx = v[j, 0] - v[i, 0]
    wy = v[j, 1] - v[i, 1]
    reach = radius[i] + radius[j]
    b = rx * wx + ry * wy
    if b >= 0.0:
        return math.inf
    c = rx * rx + ry * ry - reach * reach
    if c <= 0.0:
        return max(t0, now)
    a = wx * wx + wy * wy
    disc = b * b - a * c
    if disc < 0.0:
        return math.inf
    t = t0 + c / (-b + math.sqrt(disc))
    if t >= t1:
        return math.inf
    return max(t, now)


@njit(cache=True, error_model="numpy")
def _cluster_forces(ci, cs, cc, n_cc, x, vpred, mass, acc, lx, ly, px, py, store):
    """Accelerations of the bodies of a cluster from its contacts ``cc[:n_cc]``
    (:func:`_cluster_contacts`; ``acc`` zeroed for them first); with ``store``, each
    contact's ``(f_n, f_t)`` kept in ``PC_FN``, ``PC_FT``."""
    for q in range(n_cc):
        c = cc[q]
        for body in (ci[c, PI_A], ci[c, PI_B]):
            acc[body, 0] = 0.0
            acc[body, 1] = 0.0
    for q in range(n_cc):
        c = cc[q]
        a, b = ci[c, PI_A], ci[c, PI_B]
        f_n, f_t, _ = _pair_force(ci, cs, c, x, vpred, vpred, lx, ly, px, py)
        nx, ny = cs[c, PC_NX], cs[c, PC_NY]
        fx = f_n * nx - f_t * ny
        fy = f_n * ny + f_t * nx
        acc[a, 0] -= fx / mass[a]
        acc[a, 1] -= fy / mass[a]
        acc[b, 0] += fx / mass[b]
        acc[b, 1] += fy / mass[b]
        if store:
            cs[c, PC_FN], cs[c, PC_FT] = f_n, f_t


@njit(cache=True, error_model="numpy")
def _verlet(ci, cs, cc, n_cc, cl, bodies, nb, h, x, v, mass, acc, vpred, lx, ly, px, py,
            radius, wl):
    """One velocity-Verlet sub-step ``h`` of cluster ``cl`` (bodies ``bodies[:nb]``, contacts
    ``cc[:n_cc]``, :func:`_cluster_contacts`), the dashpots at ``v + a h``; the contacts'
    works by the trapezoidal rule, their largest overlap; its wall members (``wl``) too;
    Eq. (14)'s stick rule at its end (:func:`_stick_test`)."""
    _slip_at_start(ci, cs, cc, n_cc, v)
    for q in range(nb):
        acc[bodies[q], 0] = 0.0
        acc[bodies[q], 1] = 0.0
    _cluster_forces(ci, cs, cc, n_cc, x, v, mass, acc, lx, ly, px, py, True)
    _add_wall_forces(cl, x, v, mass, radius, acc, wl, True)
    ws = wl.ws
    for w in range(wl.counts[COUNT_WALL_OPEN]):
        if wl.wi[w, WI_CLUSTER] == cl:
            ws[w, WS_XPREV_X] = x[wl.wi[w, WI_BODY], 0]
            ws[w, WS_XPREV_Y] = x[wl.wi[w, WI_BODY], 1]
    for q in range(nb):
        i = bodies[q]
        for k in range(2):
            vpred[i, k] = v[i, k] + acc[i, k] * h
            v[i, k] += 0.5 * acc[i, k] * h
    for q in range(n_cc):  # relative position before the move (for the works)
        c = cc[q]
        a, b = ci[c, PI_A], ci[c, PI_B]
        cs[c, PC_RPREV_X] = _image(x[b, 0] - x[a, 0], lx, px)
        cs[c, PC_RPREV_Y] = _image(x[b, 1] - x[a, 1], ly, py)
    for q in range(nb):
        i = bodies[q]
        x[i, 0] += v[i, 0] * h
        x[i, 1] += v[i, 1] * h
    for q in range(n_cc):
        c = cc[q]
        a, b = ci[c, PI_A], ci[c, PI_B]
        nx, ny = cs[c, PC_NX], cs[c, PC_NY]
        fn_old, ft_old = cs[c, PC_FN], cs[c, PC_FT]
        f_n, f_t, delta = _pair_force(ci, cs, c, x, vpred, vpred, lx, ly, px, py)
        rx = _image(x[b, 0] - x[a, 0], lx, px)
        ry = _image(x[b, 1] - x[a, 1], ly, py)
        dx, dy = rx - cs[c, PC_RPREV_X], ry - cs[c, PC_RPREV_Y]
        cs[c, PC_WORK_N] -= 0.5 * (fn_old + f_n) * (dx * nx + dy * ny)
        cs[c, PC_WORK_T] -= 0.5 * (ft_old + f_t) * (-dx * ny + dy * nx)
        cs[c, PC_MAX_OVERLAP] = max(cs[c, PC_MAX_OVERLAP], delta)
    for w in range(wl.counts[COUNT_WALL_OPEN]):
        if wl.wi[w, WI_CLUSTER] != cl:
            continue
        i = wl.wi[w, WI_BODY]
        nx, ny = ws[w, WS_NX], ws[w, WS_NY]
        f_n, f_t, delta = _wall_force(w, x, vpred, radius, wl)
        dx, dy = x[i, 0] - ws[w, WS_XPREV_X], x[i, 1] - ws[w, WS_XPREV_Y]
        ws[w, WS_WORK_N] -= 0.5 * (ws[w, WS_FN] + f_n) * (dx * nx + dy * ny)
        ws[w, WS_WORK_T] -= 0.5 * (ws[w, WS_FT] + f_t) * (-dx * ny + dy * nx)
        ws[w, WS_MAX_OVERLAP] = max(ws[w, WS_MAX_OVERLAP], delta)
        ws[w, WS_STEPS] += 1.0
    for q in range(nb):
        acc[bodies[q], 0] = 0.0
        acc[bodies[q], 1] = 0.0
    _cluster_forces(ci, cs, cc, n_cc, x, vpred, mass, acc, lx, ly, px, py, False)
    _add_wall_forces(cl, x, vpred, mass, radius, acc, wl, False)
    for q in range(nb):
        i = bodies[q]
        v[i, 0] += 0.5 * acc[i, 0] * h
        v[i, 1] += 0.5 * acc[i, 1] * h
    _stick_test(ci, cs, cc, n_cc, h, x, v, vpred, mass, lx, ly, px, py)


@njit(cache=True, error_model="numpy")
def _slip_at_start(ci, cs, cc, n_cc, v):
    """Tangential relative velocity of a cluster's sliding Eq. (14) contacts (of ``cc[:n_cc]``)
    at the start of a sub-step (``PC_WT0``, for :func:`_stick_test`)."""
    for q in range(n_cc):
        c = cc[q]
        if cs[c, PC_SLIP] != 0.0:
            a, b = ci[c, PI_A], ci[c, PI_B]
            cs[c, PC_WT0] = ((v[b, 0] - v[a, 0]) * -cs[c, PC_NY]
                             + (v[b, 1] - v[a, 1]) * cs[c, PC_NX])


@njit(cache=True, error_model="numpy")
def _stick_test(ci, cs, cc, n_cc, h, x, v, vpred, mass, lx, ly, px, py):
    """Eq. (14)'s stick rule at the end of a sub-step ``h`` of a cluster (its contacts
    ``cc[:n_cc]``): a sliding contact
    whose tangential relative velocity ``w_t`` has lost the sign of its slip sticks where it
    vanished, at ``f h`` into the sub-step with ``f = w_t0 / (w_t0 - w_t1)`` (linear between
    the sub-step's start and end). The friction it had after that is taken back, a pair
    impulse ``-+ J t`` on a and b of ``(1 - f)`` times the sub-step's friction impulse
    ``h mu_f (|F_n(start)| + |F_n(end)|) / 2`` (momentum unchanged), its work in proportion,
    and the contact's friction is off (``slip = 0``) until it ends, as in a binary contact.
    The stick time is second-order, the rest of the sub-step's motion after it free of the
    contact's friction to the same order."""
    for q in range(n_cc):
        c = cc[q]
        if cs[c, PC_SLIP] == 0.0:
            continue
        a, b = ci[c, PI_A], ci[c, PI_B]
        tx, ty = -cs[c, PC_NY], cs[c, PC_NX]
        slip = cs[c, PC_SLIP]
        wt1 = ((v[b, 0] - v[a, 0]) * tx + (v[b, 1] - v[a, 1]) * ty) * slip
        if wt1 > 0.0:
            continue
        wt0 = cs[c, PC_WT0] * slip
        f = wt0 / (wt0 - wt1) if wt0 > 0.0 else 0.0
        ft_old = cs[c, PC_FT]
        _, ft_new, _ = _pair_force(ci, cs, c, x, vpred, vpred, lx, ly, px, py)
        back = (1.0 - f) * 0.5 * h * (ft_old + ft_new)   # the friction after the stick
        v[a, 0] += back / mass[a] * tx
        v[a, 1] += back / mass[a] * ty
        v[b, 0] -= back / mass[b] * tx
        v[b, 1] -= back / mass[b] * ty
        rx = _image(x[b, 0] - x[a, 0], lx, px)
        ry = _image(x[b, 1] - x[a, 1], ly, py)
        du = (rx - cs[c, PC_RPREV_X]) * tx + (ry - cs[c, PC_RPREV_Y]) * ty
        cs[c, PC_WORK_T] += 0.5 * (ft_old + ft_new) * du * (1.0 - f)
        cs[c, PC_SLIP] = 0.0


@njit(cache=True, error_model="numpy")
def _cluster_contacts(ci, n_c, cl, cc):
    """The sub-stepped contacts of cluster ``cl`` (``PI_CLUSTER == cl``, ``MODE_CLUSTER``) into
    ``cc`` in increasing order; returns how many (good while no contact opens, ends or
    changes cluster)."""
    n_cc = 0
    for c in range(n_c):
        if ci[c, PI_CLUSTER] == cl and ci[c, PI_MODE] == MODE_CLUSTER:
            cc[n_cc] = c
            n_cc += 1
    return n_cc


@njit(cache=True, error_model="numpy")
def _cluster_bodies(ci, n_c, cl, bodies, mark, stamp):
    nb = 0
    for c in range(n_c):
        if ci[c, PI_CLUSTER] == cl and ci[c, PI_MODE] == MODE_CLUSTER:
            for body in (ci[c, PI_A], ci[c, PI_B]):
                if mark[body] != stamp:
                    mark[body] = stamp
                    bodies[nb] = body
                    nb += 1
    return nb


class PairWalls(NamedTuple):
    """What :func:`pair_step` knows of the walls and of the engine's time in the step."""

    values: np.ndarray
    """The walls' distance grid (``engine.state.DistanceField.values``, m), (nx, ny)."""
    lower: np.ndarray
    """Position of its node (0, 0) (m), (2,)."""
    spacing: float
    """Its node spacing (m)."""
    in_wall: np.ndarray
    """True for a particle in a wall contact (the engine's ``in_contact``): the engine moves
    it in this step, the pair phase leaves it alone (an onset with it waits for a later step)."""
    remaining: np.ndarray
    """Time (s) each particle has left in the step: it is at ``t1 - remaining`` when the pair
    phase begins; a particle the pair phase moves gets ``t1 -`` the time it is handed back
    (0 if its contact is open at ``t1``)."""
    horizon: np.ndarray
    """Work array: the first time (s, absolute) within the step at which each free body's
    surface could touch a wall on its straight line (inf: not in the step)."""
    counts: np.ndarray
    """int64 ``(COUNT_FIELDS,)``: ``COUNT_LATE`` pairs found overlapping, ``COUNT_NEAR_WALL``
    binary contacts whose bodies could reach a wall before they end (both added to),
    ``COUNT_WALL_OPEN`` the wall members open (carried), ``COUNT_WALL_EVENTS`` the wall
    members ended in this step (rows of ``wev``)."""
    seg_a: np.ndarray
    """Start of each wall segment (m), (n_segments, 2) (``engine.state.Walls.a``)."""
    seg_tang: np.ndarray
    """Unit tangent of each segment, (n_segments, 2)."""
    seg_length: np.ndarray
    """Length of each segment (m)."""
    element_of: np.ndarray
    """Wall element of each segment, int64."""
    wall_of: np.ndarray
    """Wall of each element, int64."""
    closure: int
    """The wall's normal closure (``engine.state.Model``: 0 CD, 1 MP)."""
    rest_kind: int
    """The wall's restitution kind (``engine.tables.restitution_table``)."""
    rest_tab: np.ndarray
    """The wall's restitution table."""
    overlap_frac: float
    """The wall's overlap limit (fraction of the diameter)."""
    t_col_fixed: float
    """The wall's fixed collision time (s; 0: from the overlap limit)."""
    rule: int
    """The wall's overlap rule (0 elastic, 1 general)."""
    onset_floor: float
    """Least normal speed at a wall member's onset, as a fraction of the body's speed
    (``engine.state.Model.onset_floor``: a grazing touch gets a finite impact angle)."""
    wi: np.ndarray
    """The wall members (int64, ``WI_FIELDS`` a row): body, cluster, segment."""
    ws: np.ndarray
    """The wall members' state (``WS_FIELDS`` a row)."""
    w_save: np.ndarray
    """Work array: the wall members' works at a sub-step's start, (rows, 2)."""
    wev: np.ndarray
    """The wall members ended in the step, rows of ``engine.layout.EVENT_ROW``."""
    t_wall: np.ndarray
    """Work array: the time (s) a body of a binary contact first touches a wall on the
    contact's closed form (inf: not before it ends)."""
    clear_x: np.ndarray
    """The engine's carried clearances (``engine.step_helpers.fly_clear``): the position
    (m, x) each holds for (NaN: none)."""
    clear_y: np.ndarray
    """Its y (m)."""
    clear: np.ndarray
    """A lower bound (m) of the gap between the particle's surface and every wall at
    ``(clear_x, clear_y)``."""


COUNT_LATE, COUNT_NEAR_WALL, COUNT_WALL_OPEN, COUNT_WALL_EVENTS = range(4)
COUNT_FIELDS = 4
# -- a wall member of a cluster: ints, floats --------------------------------------------------
WI_BODY, WI_CLUSTER, WI_SEG = range(3)
WI_FIELDS = 3
(WS_T_ON, WS_NX, WS_NY, WS_PX, WS_PY, WS_XON_X, WS_XON_Y, WS_VIN_X, WS_VIN_Y, WS_E_N, WS_E_T,
 WS_T_COL, WS_K_N, WS_ETA_N, WS_K_T, WS_ETA_T, WS_WORK_N, WS_WORK_T, WS_MAX_OVERLAP, WS_FN,
 WS_FT, WS_XPREV_X, WS_XPREV_Y, WS_STEPS, WS_V0N_CLOSED, WS_SHIFT) = range(26)
WS_FIELDS = 26
WALL_SAMPLES = 16
"""Points at which a binary contact's bodies are placed on its closed form, to its end, to
find a body's first touch of a wall (then bisected, :data:`ONSET_BISECTIONS` times)."""

HORIZON_ITERATIONS = 32
"""Steps of the sphere tracing along a free body's straight line (:func:`_wall_horizon`)."""

PK_BLOCK = 64
"""Candidate pairs per block of the predicted onsets whose minimum :func:`pair_step` keeps,
so that the next onset is found from the blocks' minima instead of a scan of every pair."""

CLEAR_MARGIN = 1e-6
"""Margin (in diameters) by which a carried clearance must exceed a straight line's length
for :func:`_wall_horizon` to take the line as clear of every wall without the grid."""


@njit(cache=True, error_model="numpy")
def _point_touch(px_, py_, vx, vy, r):
    """First time a circle of radius ``r`` at ``(px_, py_)`` (relative to a point), moving at
    ``v``, touches the point (inf: never, or already over it)."""
    b = px_ * vx + py_ * vy
    c = px_ * px_ + py_ * py_ - r * r
    if b >= 0.0 or c <= 0.0:
        return math.inf
    a = vx * vx + vy * vy
    disc = b * b - a * c
    if disc < 0.0:
        return math.inf
    return c / (-b + math.sqrt(disc))


@njit(cache=True, error_model="numpy")
def _swept_wall(px_, py_, vx, vy, r, wl):
    """First time (s from now) at which a surface of radius ``r`` at ``(px_, py_)`` moving at
    ``v`` touches a wall segment (its line within the segment, or an end); inf if never."""
    best = math.inf
    for k in range(wl.seg_length.shape[0]):
        ax, ay = wl.seg_a[k, 0], wl.seg_a[k, 1]
        tx, ty = wl.seg_tang[k, 0], wl.seg_tang[k, 1]
        length = wl.seg_length[k]
        qx, qy = px_ - ax, py_ - ay
        d0 = qx * (-ty) + qy * tx
        vd = vx * (-ty) + vy * tx
        t = math.inf
        if d0 > r and vd < 0.0:
            t = (d0 - r) / -vd
        elif d0 < -r and vd > 0.0:
            t = (-r - d0) / vd
        if t < best:
            s = (qx + vx * t) * tx + (qy + vy * t) * ty
            if 0.0 <= s <= length:
                best = t
        best = min(best, _point_touch(qx, qy, vx, vy, r),
                   _point_touch(qx - length * tx, qy - length * ty, vx, vy, r))
    return best


@njit(cache=True, error_model="numpy")
def _wall_horizon(i, t, t1, x, v, radius, tp, wl):
    """First time at or after ``t`` at which free body ``i``'s surface touches a wall on its
    straight line: sphere tracing on the distance grid's lower bound of the gap
    (:func:`~particle_erosion.engine.wall_query.clearance`, 1-Lipschitz), each step the gap
    over the speed, and where that reaches a wall within the step the swept test of the
    segments (:func:`_swept_wall`); inf where the line stays clear to ``t1``; ``t`` where
    the surface touches a wall there and does not leave it, or is in a wall contact. Inf
    at once where the engine's carried clearance at ``x[i]`` (``wl.clear``) exceeds the
    line's length from ``tp[i]`` to ``t1``: the gap stays positive on it, which the grid's
    trace and the swept test would find too."""
    if wl.in_wall[i]:
        return -math.inf
    vx, vy = v[i, 0], v[i, 1]
    speed = math.sqrt(vx * vx + vy * vy)
    if (t >= tp[i] and wl.clear_x[i] == x[i, 0] and wl.clear_y[i] == x[i, 1]
            and speed * (t1 - tp[i]) < wl.clear[i] - CLEAR_MARGIN * 2.0 * radius[i]):
        return math.inf  # the carried clearance covers the line from tp[i] to t1
    s = t
    h = t - tp[i]
    x0, y0 = x[i, 0] + vx * h, x[i, 1] + vy * h
    if _wall_gap(x0, y0, radius[i], wl) <= 0.0:  # touching: now, unless it leaves the wall
        _, qx, qy, _ = _nearest_wall(x0, y0, wl)
        if (x0 - qx) * vx + (y0 - qy) * vy <= 0.0:
            return t
    for _ in range(HORIZON_ITERATIONS):
        h = s - tp[i]
        gap = clearance(x[i, 0] + vx * h, x[i, 1] + vy * h, radius[i], wl.values, wl.lower,
                        wl.spacing)
        if gap <= 0.0:
            break
        if speed == 0.0:
            return math.inf
        s += gap / speed
        if s >= t1:
            return math.inf
    h = t - tp[i]
    s = t + _swept_wall(x[i, 0] + vx * h, x[i, 1] + vy * h, vx, vy, radius[i], wl)
    return s if s < t1 else math.inf


@njit(cache=True, error_model="numpy")
def _near_wall(ci, cs, c, x, radius, wl):
    """Whether a body of binary contact ``c`` (placed at its onset) could reach a wall before
    the contact ends: its speed is at most ``|v_cm| + |w_in|`` (the relative motion's energy
    only falls), over the contact's duration, against the distance grid's gap."""
    a, b = ci[c, PI_A], ci[c, PI_B]
    vcm = math.sqrt(cs[c, PC_VCM_X] ** 2 + cs[c, PC_VCM_Y] ** 2)
    w = math.sqrt(cs[c, PC_WIN_X] ** 2 + cs[c, PC_WIN_Y] ** 2)
    travel = (vcm + w) * math.pi / cs[c, PC_OMEGA_N]
    for body in (a, b):
        gap = clearance(x[body, 0], x[body, 1], radius[body], wl.values, wl.lower, wl.spacing)
        if gap <= travel:
            return True
    return False


@njit(cache=True, error_model="numpy")
def _missed_onset(rx, ry, wx, wy, reach):
    """Time (s) back along the straight lines to the onset of a pair found overlapping and
    approaching (relative position ``r``, velocity ``w``): the root ``s > 0`` of
    ``|r - w s| = reach``, in the form free of cancellation."""
    b = rx * wx + ry * wy
    c = rx * rx + ry * ry - reach * reach
    a = wx * wx + wy * wy
    return -c / (math.sqrt(max(b * b - a * c, 0.0)) - b)


@njit(cache=True, error_model="numpy")
def _nearest_wall(px_, py_, wl):
    """Distance (m) from ``(px_, py_)`` to the nearest point of the wall segments, that
    point, and its segment (all segments scanned)."""
    best, bx, by, bk = math.inf, 0.0, 0.0, -1
    for k in range(wl.seg_length.shape[0]):
        ax, ay = wl.seg_a[k, 0], wl.seg_a[k, 1]
        tx, ty = wl.seg_tang[k, 0], wl.seg_tang[k, 1]
        s = min(max((px_ - ax) * tx + (py_ - ay) * ty, 0.0), wl.seg_length[k])
        qx, qy = ax + s * tx, ay + s * ty
        d = math.sqrt((px_ - qx) ** 2 + (py_ - qy) ** 2)
        if d < best:
            best, bx, by, bk = d, qx, qy, k
    return best, bx, by, bk


@njit(cache=True, error_model="numpy")
def _wall_gap(px_, py_, r, wl):
    """Gap (m) between a surface of radius ``r`` at ``(px_, py_)`` and the nearest wall;
    the distance grid's lower bound where that is above ``r`` (far from every wall)."""
    low = clearance(px_, py_, r, wl.values, wl.lower, wl.spacing)
    if low > r:
        return low
    return _nearest_wall(px_, py_, wl)[0] - r


@njit(cache=True, error_model="numpy")
def _binary_wall_onset(ci, cs, c, now, x, v, radius, tp, bin_of, mass, wl):
    """First time after ``now`` at which a body of binary contact ``c`` touches a wall on
    the contact's closed form (sampled :data:`WALL_SAMPLES` times to its end, bisected), and
    that body; ``(inf, -1)`` if none."""
    t_end = cs[c, PC_T_ON] + math.pi / cs[c, PC_OMEGA_N]
    if t_end <= now:
        return math.inf, -1
    best, who = math.inf, -1
    a, b = ci[c, PI_A], ci[c, PI_B]
    for body in (a, b):
        xb, yb = _position_at(body, now, x, v, tp, bin_of, ci, cs, mass)
        if _wall_gap(xb, yb, radius[body], wl) <= 0.0:
            # touching already (e.g. just rebounded): a wall member now if the contact moves
            # it into the wall, else the samples below find where it comes back
            _, _, wx, wy, _, _, _ = _binary_state(
                cs, c, min(max(now - cs[c, PC_T_ON], 0.0), math.pi / cs[c, PC_OMEGA_N]))
            f = -mass[b] / (mass[a] + mass[b]) if body == a else mass[a] / (mass[a] + mass[b])
            _, qx, qy, _ = _nearest_wall(xb, yb, wl)
            if ((xb - qx) * (cs[c, PC_VCM_X] + f * wx)
                    + (yb - qy) * (cs[c, PC_VCM_Y] + f * wy)) < 0.0:
                if now < best:
                    best, who = now, body
                continue
        lo = now
        for q in range(1, WALL_SAMPLES + 1):
            hi = now + (t_end - now) * q / WALL_SAMPLES
            xb, yb = _position_at(body, hi, x, v, tp, bin_of, ci, cs, mass)
            if _wall_gap(xb, yb, radius[body], wl) <= 0.0:
                for _ in range(ONSET_BISECTIONS):
                    mid = 0.5 * (lo + hi)
                    xb, yb = _position_at(body, mid, x, v, tp, bin_of, ci, cs, mass)
                    if _wall_gap(xb, yb, radius[body], wl) <= 0.0:
                        hi = mid
                    else:
                        lo = mid
                if hi < best:
                    best, who = hi, body
                break
            lo = hi
    return best, who


@njit(cache=True, error_model="numpy")
def _cluster_speed(ci, cs, n_c, cl, wl):
    """The largest normal speed (m/s) from which the open contacts of cluster ``cl`` (pair
    contacts and wall members) were closed: the least one a contact opening in it is closed
    from (:func:`_open`, :func:`_open_wall`)."""
    speed = 0.0
    for q in range(n_c):
        if ci[q, PI_CLUSTER] == cl and ci[q, PI_MODE] == MODE_CLUSTER:
            speed = max(speed, cs[q, PC_V0N_CLOSED])
    for w in range(wl.counts[COUNT_WALL_OPEN]):
        if wl.wi[w, WI_CLUSTER] == cl:
            speed = max(speed, wl.ws[w, WS_V0N_CLOSED])
    return speed


@njit(cache=True, error_model="numpy")
def _open_wall(i, cl, t, x, v, mass, diameter, wl, v_floor, at_onset):
    """A wall member of cluster ``cl``: body ``i`` touching its nearest wall at ``t`` (the
    normal from the wall point to the centre, fixed; the constants of the wall's closure,
    overlap rule and targets at the onset angle, with the body's own mass and diameter,
    closed from ``max(-v.n, onset floor |v|, v_floor)``, ``v_floor`` the cluster's speed,
    :func:`_cluster_speed`, at least ``[collisions].closing_speed`` through its pair contacts;
    the targets at the true impact angle where ``-v.n > 0``, as the wall's own onset floor).
    ``at_onset``: its surface reaches the wall there (a sub-step cut at the crossing); else
    it may overlap already (found at the start of a sub-step, or a binary contact's body
    touching the wall at the contact's onset, where its bisected touch is within
    round-off): then its plane is put through its surface there (no spring
    energy it never had) and it ends where the body is clear of the wall, with no force on
    the way (``WS_SHIFT``). Returns its row, -1 where the table is full."""
    w = wl.counts[COUNT_WALL_OPEN]
    if w >= wl.wi.shape[0]:
        return -1
    dist, qx, qy, k = _nearest_wall(x[i, 0], x[i, 1], wl)
    nx, ny = (x[i, 0] - qx) / dist, (x[i, 1] - qy) / dist
    vn = v[i, 0] * nx + v[i, 1] * ny
    vt = v[i, 0] * (-ny) + v[i, 1] * nx
    v0n = max(-vn, wl.onset_floor * math.sqrt(vn * vn + vt * vt), v_floor)
    v_t = abs(vt) * (v0n / -vn) if 0.0 < -vn < v0n else abs(vt)   # the true impact angle
    e_n, e_t, t_col, k_n, eta_n, k_t, eta_t, _, _, _ = _onset_constants(
        mass[i], diameter[i], v0n, v_t, wl.closure, wl.rest_kind, wl.rest_tab,
        wl.overlap_frac, wl.t_col_fixed, wl.rule)
    wl.wi[w, WI_BODY], wl.wi[w, WI_CLUSTER], wl.wi[w, WI_SEG] = i, cl, k
    ws = wl.ws
    ws[w, :] = 0.0
    ws[w, WS_T_ON] = t
    ws[w, WS_NX], ws[w, WS_NY] = nx, ny
    # found overlapping the wall: the plane through its surface there, the overlap measured
    # from where it is found (no spring energy it never had); it ends clear of the wall
    shift = 0.5 * diameter[i] - dist
    if at_onset or shift <= GAP_TOLERANCE * diameter[i]:
        shift = 0.0
    ws[w, WS_PX], ws[w, WS_PY] = qx - shift * nx, qy - shift * ny
    ws[w, WS_SHIFT] = shift
    ws[w, WS_XON_X], ws[w, WS_XON_Y] = x[i, 0], x[i, 1]
    ws[w, WS_VIN_X], ws[w, WS_VIN_Y] = v[i, 0], v[i, 1]
    ws[w, WS_E_N], ws[w, WS_E_T], ws[w, WS_T_COL] = e_n, e_t, t_col
    ws[w, WS_K_N], ws[w, WS_ETA_N], ws[w, WS_K_T], ws[w, WS_ETA_T] = k_n, eta_n, k_t, eta_t
    ws[w, WS_MAX_OVERLAP] = max(0.5 * diameter[i] - dist - shift, 0.0)
    ws[w, WS_V0N_CLOSED] = v0n
    wl.counts[COUNT_WALL_OPEN] = w + 1
    return w


@njit(cache=True, error_model="numpy")
def _wall_overlap(w, x, radius, wl):
    """Overlap (m) of wall member ``w``: ``R - (x - p_onset) . n`` on its fixed plane."""
    i = wl.wi[w, WI_BODY]
    ws = wl.ws
    return radius[i] - ((x[i, 0] - ws[w, WS_PX]) * ws[w, WS_NX]
                        + (x[i, 1] - ws[w, WS_PY]) * ws[w, WS_NY])


@njit(cache=True, error_model="numpy")
def _wall_force(w, x, vpred, radius, wl):
    """Force of wall member ``w`` on its body (Eqs. 12-13 on the plane fixed at its onset,
    the stretch ``(x - x_onset) . t``, the dashpots at ``vpred``): ``(f_n, f_t, delta)``."""
    i = wl.wi[w, WI_BODY]
    ws = wl.ws
    nx, ny = ws[w, WS_NX], ws[w, WS_NY]
    delta = _wall_overlap(w, x, radius, wl)
    if ws[w, WS_SHIFT] > 0.0 and delta < -GAP_TOLERANCE * radius[i]:
        return 0.0, 0.0, delta   # slack: found overlapping, back on its plane, not yet clear
    u = (x[i, 0] - ws[w, WS_XON_X]) * (-ny) + (x[i, 1] - ws[w, WS_XON_Y]) * nx
    f_n, f_t = contact_force(ws[w, WS_K_N], ws[w, WS_ETA_N], ws[w, WS_K_T], ws[w, WS_ETA_T],
                             delta, u, vpred[i, 0] * nx + vpred[i, 1] * ny,
                             vpred[i, 0] * (-ny) + vpred[i, 1] * nx)
    return f_n, f_t, delta


@njit(cache=True, error_model="numpy")
def _add_wall_forces(cl, x, vpred, mass, radius, acc, wl, store):
    """Add the wall members' forces of cluster ``cl`` to its bodies' accelerations; with
    ``store``, each member's ``(f_n, f_t)`` kept."""
    ws = wl.ws
    for w in range(wl.counts[COUNT_WALL_OPEN]):
        if wl.wi[w, WI_CLUSTER] != cl:
            continue
        i = wl.wi[w, WI_BODY]
        f_n, f_t, _ = _wall_force(w, x, vpred, radius, wl)
        nx, ny = ws[w, WS_NX], ws[w, WS_NY]
        acc[i, 0] += (f_n * nx - f_t * ny) / mass[i]
        acc[i, 1] += (f_n * ny + f_t * nx) / mass[i]
        if store:
            ws[w, WS_FN], ws[w, WS_FT] = f_n, f_t


@njit(cache=True, error_model="numpy")
def _record_wall(w, t_end, x, v, wl):
    """Wall member ``w``, ended at ``t_end``, as an event row (``engine.layout.EVENT_ROW``:
    its sub-steps as the pieces); returns False where the rows are full."""
    n = wl.counts[COUNT_WALL_EVENTS]
    if n >= wl.wev.shape[0]:
        return False
    i, k = wl.wi[w, WI_BODY], wl.wi[w, WI_SEG]
    ws, row = wl.ws, wl.wev[n]
    el = wl.element_of[k]
    row[EV_PARTICLE], row[EV_ELEMENT], row[EV_WALL] = i, el, wl.wall_of[el]
    row[EV_T_ONSET], row[EV_T_END] = ws[w, WS_T_ON], t_end
    row[EV_X_ONSET], row[EV_Y_ONSET] = ws[w, WS_XON_X], ws[w, WS_XON_Y]
    row[EV_VX_IN], row[EV_VY_IN] = ws[w, WS_VIN_X], ws[w, WS_VIN_Y]
    row[EV_VX_OUT], row[EV_VY_OUT] = v[i, 0], v[i, 1]
    row[EV_NX], row[EV_NY] = ws[w, WS_NX], ws[w, WS_NY]
    row[EV_WORK_NORMAL], row[EV_WORK_TANGENTIAL] = ws[w, WS_WORK_N], ws[w, WS_WORK_T]
    row[EV_MAX_OVERLAP] = ws[w, WS_MAX_OVERLAP]
    row[EV_STEPS] = ws[w, WS_STEPS]
    row[EV_E_N_TARGET], row[EV_E_T_TARGET] = ws[w, WS_E_N], ws[w, WS_E_T]
    row[EV_X_END], row[EV_Y_END] = x[i, 0], x[i, 1]
    wl.counts[COUNT_WALL_EVENTS] = n + 1
    return True


@njit(cache=True, error_model="numpy")
def _remove_wall(w, nc, wl):
    """Drop wall member ``w`` (the last one takes its row)."""
    nc[wl.wi[w, WI_BODY]] -= 1
    last = wl.counts[COUNT_WALL_OPEN] - 1
    if w != last:
        wl.wi[w, :] = wl.wi[last, :]
        wl.ws[w, :] = wl.ws[last, :]
    wl.counts[COUNT_WALL_OPEN] = last


@njit(cache=True, error_model="numpy")
def _predict_clear(k, first, second, x, v, radius, tp, nc, cl_of, bin_of, ci, cs, mass, now,
                   t1, lx, ly, px, py, wl):
    """:func:`_predict`, inf where the onset comes after either body's wall horizon (the body
    goes to the engine's flight, which resolves its wall contact; the pair is looked at again
    in the next step)."""
    t = _predict(k, first, second, x, v, radius, tp, nc, cl_of, bin_of, ci, cs, mass, now, t1,
                 lx, ly, px, py)
    if t > wl.horizon[first[k]] or t > wl.horizon[second[k]]:
        return math.inf
    return t


@njit(cache=True, error_model="numpy")
def _pk_set(pk, bm, n_pairs, k, t):
    """``pk[k] = t``, the minimum of its block of :data:`PK_BLOCK` pairs (``bm``) kept."""
    b = k // PK_BLOCK
    old = pk[k]
    pk[k] = t
    if t < bm[b]:
        bm[b] = t
    elif old == bm[b] and not t == old:  # (the block's minimum may have risen)
        low = math.inf
        for q in range(b * PK_BLOCK, min((b + 1) * PK_BLOCK, n_pairs)):
            if pk[q] < low:
                low = pk[q]
        bm[b] = low


@njit(cache=True, error_model="numpy")
def _pk_first_min(pk, bm, n_pairs):
    """The first ``k`` with the smallest ``pk[k]`` below inf (the first block holding the
    smallest block minimum, then its first pair at that value) and that value; ``(-1, inf)``
    if none."""
    best = math.inf
    bb = -1
    for b in range(bm.shape[0] if n_pairs else 0):
        if b * PK_BLOCK >= n_pairs:
            break
        if bm[b] < best:
            best, bb = bm[b], b
    if bb < 0:
        return -1, math.inf
    for k in range(bb * PK_BLOCK, min((bb + 1) * PK_BLOCK, n_pairs)):
        if pk[k] == best:
            return k, best
    return -1, math.inf  # pragma: no cover (the block holds its minimum)


@njit(cache=True, error_model="numpy")
def pair_step(act, t0, t1, x, v, radius, diameter, mass, first, second, nb_start, nb_pair,
              ci, cs, n_c, cl_t, cl_h, n_cl, law,
              steps_per_contact, box, periodic, pe, tp, nc, bin_of, cl_of, touched, pk,
              acc, vpred, bodies, mark, xs, vs, wn_save, wt_save, wl, bm, cc):
    """The pair phase of the step ``[t0, t1]`` (module docstring).

    ``act``: the particles in the domain; ``first``, ``second``: candidate pairs (global
    indices), ``nb_start``/``nb_pair``: the candidate pairs of each particle (CSR); ``ci``,
    ``cs``: the open contacts (``n_c``), ``cl_t``, ``cl_h``: the clusters' times and
    sub-steps (``n_cl`` slots, ``cl_h <= 0``: free slot); ``law``: the contact law
    (:class:`PairLaw`); ``pe``: the event rows. The
    per-particle work arrays (``tp`` ... ``vs``) are the caller's, of length ``n``
    (``wn_save``, ``wt_save`` of the contact table's); ``wl``: the walls and the engine's
    time (:class:`PairWalls`); ``bm``: work array of the minima of ``pk``'s blocks of
    :data:`PK_BLOCK` pairs (the next onset found from them, :func:`_pk_first_min`, the
    first of the smallest as a scan of ``pk`` finds it); ``cc``: work array of a cluster's
    contacts (:func:`_cluster_contacts`). Returns ``(n_c, n_cl, events,
    error)``; ``touched[i]`` is 1 for the particles moved: those in a contact at ``t1``
    are there (no time left), the others where they were handed back (``wl.remaining``:
    the rest of their step is the engine's flight).
    """
    lx, ly = box[1] - box[0], box[3] - box[2]
    px, py = periodic[0], periodic[1]
    for q in range(act.shape[0]):
        i = act[q]
        tp[i] = t1 - wl.remaining[i]
        nc[i] = 0
        bin_of[i] = -1
        cl_of[i] = -1
        touched[i] = 0
        mark[i] = -1
    for c in range(n_c):
        a, b = ci[c, PI_A], ci[c, PI_B]
        nc[a] += 1
        nc[b] += 1
        touched[a] = 1
        touched[b] = 1
        if ci[c, PI_MODE] == MODE_BINARY:
            bin_of[a] = c
            bin_of[b] = c
        else:
            cl_of[a] = ci[c, PI_CLUSTER]
            cl_of[b] = ci[c, PI_CLUSTER]
    for w in range(wl.counts[COUNT_WALL_OPEN]):  # the wall members carried
        i = wl.wi[w, WI_BODY]
        nc[i] += 1
        touched[i] = 1
        cl_of[i] = wl.wi[w, WI_CLUSTER]
    for cl in range(n_cl):
        if cl_h[cl] > 0.0:
            cl_t[cl] = t0
    for q in range(act.shape[0]):
        i = act[q]
        wl.t_wall[i] = math.inf
        # only a body of a candidate pair is ever asked for its horizon
        wl.horizon[i] = (math.inf if nc[i] > 0 or nb_start[i + 1] == nb_start[i]
                         else _wall_horizon(i, tp[i], t1, x, v, radius, tp, wl))
    for c in range(n_c):  # the binary contacts carried: their bodies' first touch of a wall
        if ci[c, PI_MODE] == MODE_BINARY and _near_wall(ci, cs, c, x, radius, wl):
            tw, who = _binary_wall_onset(ci, cs, c, t0, x, v, radius, tp, bin_of, mass, wl)
            if who >= 0:
                wl.t_wall[who] = tw
    n_pairs = first.shape[0]
    for b in range(min(bm.shape[0], (n_pairs + PK_BLOCK - 1) // PK_BLOCK)):
        bm[b] = math.inf
    for k in range(n_pairs):
        pk[k] = math.inf
        _pk_set(pk, bm, n_pairs, k, _predict_clear(k, first, second, x, v, radius, tp, nc,
                                                   cl_of, bin_of, ci, cs, mass, t0, t1, lx, ly,
                                                   px, py, wl))
    n_ev = 0
    stamp = 0
    guard = MAX_EVENTS_PER_PARTICLE * (act.shape[0] + 1)
    for _ in range(guard):
        # the next event: 0 onset of pair kk, 1 end of binary contact cc, 2 sub-step of cl
        sel, t_next = _pk_first_min(pk, bm, n_pairs)
        kind = 0 if sel >= 0 else -1
        for c in range(n_c):
            if ci[c, PI_MODE] == MODE_BINARY:
                te = cs[c, PC_T_ON] + math.pi / cs[c, PC_OMEGA_N]
                if te < t_next:
                    t_next, kind, sel = te, 1, c
                tw = min(wl.t_wall[ci[c, PI_A]], wl.t_wall[ci[c, PI_B]])
                if tw < t_next:  # 3: a body of binary contact c touches a wall
                    t_next, kind, sel = tw, 3, c
        for cl in range(n_cl):
            if cl_h[cl] > 0.0 and cl_t[cl] < t1:
                tn = min(cl_t[cl] + cl_h[cl], t1)
                if tn < t_next:
                    t_next, kind, sel = tn, 2, cl
        if kind < 0 or t_next > t1 or (kind == 0 and t_next >= t1):
            break
        changed_a = -1
        changed_b = -1
        if kind == 0:
            k = sel
            i, j = first[k], second[k]
            _commit(i, t_next, x, v, tp, bin_of, nc, ci, cs, mass)
            _commit(j, t_next, x, v, tp, bin_of, nc, ci, cs, mass)
            rx = _image(x[j, 0] - x[i, 0], lx, px)
            ry = _image(x[j, 1] - x[i, 1], ly, py)
            wx, wy = v[j, 0] - v[i, 0], v[j, 1] - v[i, 1]
            reach = radius[i] + radius[j]
            gap = math.sqrt(rx * rx + ry * ry) - reach
            if rx * wx + ry * wy >= 0.0:
                _pk_set(pk, bm, n_pairs, k, math.inf)
                continue
            if gap > GAP_TOLERANCE * reach:  # a body of a binary contact: try again
                _pk_set(pk, bm, n_pairs, k, _predict_clear(
                    k, first, second, x, v, radius, tp, nc, cl_of, bin_of, ci, cs, mass,
                    t_next, t1, lx, ly, px, py, wl))
                continue
            _pk_set(pk, bm, n_pairs, k, math.inf)
            # found overlapping (the engine's flight took a body into the other unseen): two
            # free bodies at the onset they missed, else a cluster contact with its overlap
            # measured from where it is found (no spring energy it never had)
            late = gap < -GAP_TOLERANCE * reach
            if late:
                wl.counts[COUNT_LATE] += 1
            wl.horizon[i] = math.inf
            wl.horizon[j] = math.inf
            if nc[i] == 0 and nc[j] == 0:
                back = _missed_onset(rx, ry, wx, wy, reach) if late else 0.0
                c = _open(ci, cs, n_c, i, j, t_next - back, rx - wx * back, ry - wy * back,
                          wx, wy, MODE_BINARY, -1, x, v, mass, diameter, law, True, 0.0)
                if c < 0:
                    return n_c, n_cl, n_ev, ERR_CONTACTS
                n_c += 1
                bin_of[i] = c
                bin_of[j] = c
                if late:  # the closed form from the onset it missed (at most half its length)
                    cs[c, PC_T_ON] = t_next - min(back, 0.5 * math.pi / cs[c, PC_OMEGA_N])
                    cs[c, PC_T_PREV] = t_next
                    cs[c, PC_RPREV_X], cs[c, PC_RPREV_Y] = rx, ry
                    _sync_binary(ci, cs, c, t_next, x, v, mass, tp)
                wl.t_wall[i] = math.inf
                wl.t_wall[j] = math.inf
                if _near_wall(ci, cs, c, x, radius, wl):
                    wl.counts[COUNT_NEAR_WALL] += 1
                    tw, who = _binary_wall_onset(ci, cs, c, t_next, x, v, radius, tp, bin_of,
                                                 mass, wl)
                    if who >= 0:
                        wl.t_wall[who] = tw
            else:  # a third body (or a late onset): a cluster from here on
                cl = -1
                for body in (i, j):
                    if cl_of[body] >= 0:
                        cl = cl_of[body]
                if cl < 0:
                    cl = _new_cluster(cl_t, cl_h, t_next)
                    if cl < 0:
                        return n_c, n_cl, n_ev, ERR_CONTACTS
                    n_cl = max(n_cl, cl + 1)
                for body in (i, j):
                    cb = bin_of[body]
                    if cb >= 0:
                        _to_cluster(ci, cs, cb, cl, t_next, bin_of, cl_of, cl_h, steps_per_contact)
                c = _open(ci, cs, n_c, i, j, t_next, rx, ry, wx, wy, MODE_CLUSTER, cl, x, v,
                          mass, diameter, law, not late,
                          _cluster_speed(ci, cs, n_c, cl, wl))
                if c < 0:
                    return n_c, n_cl, n_ev, ERR_CONTACTS
                n_c += 1
                cl_of[i] = cl
                cl_of[j] = cl
                cl_h[cl] = min(cl_h[cl], cs[c, PC_T_COL] / steps_per_contact)
                cl_t[cl] = t_next
            nc[i] += 1
            nc[j] += 1
            touched[i] = 1
            touched[j] = 1
            changed_a, changed_b = i, j
        elif kind == 1:
            c = sel
            a, b = ci[c, PI_A], ci[c, PI_B]
            duration = math.pi / cs[c, PC_OMEGA_N]
            rx, ry, _, _, _, _, ud = _binary_state(cs, c, duration)
            nx, ny = cs[c, PC_NX], cs[c, PC_NY]
            v0n, v0t = cs[c, PC_V0N], cs[c, PC_V0T]
            wn = cs[c, PC_E_N] * v0n   # delta' = -e_N v0n at the end (closed form)
            wx, wy = wn * nx - ud * ny, wn * ny + ud * nx
            _place_binary(ci, cs, c, t_next, rx, ry, wx, wy, x, v, mass, tp)
            m = cs[c, PC_MASS]
            cs[c, PC_WORK_N] = 0.5 * m * (v0n * v0n - wn * wn)
            cs[c, PC_WORK_T] = 0.5 * m * (v0t * v0t - ud * ud)
            cs[c, PC_MAX_OVERLAP] = _binary_peak(cs, c, duration)
            n_ev = _record(pe, n_ev, ci, cs, c, t_next, wx, wy)
            if n_ev < 0:
                return n_c, n_cl, 0, ERR_RECORDS
            n_c = _remove(ci, cs, c, n_c, nc, bin_of)
            for body in (a, b):
                wl.t_wall[body] = math.inf
                if nc[body] == 0:
                    wl.horizon[body] = _wall_horizon(body, t_next, t1, x, v, radius, tp, wl)
            changed_a, changed_b = a, b
        elif kind == 3:  # a binary contact's body touches a wall: a cluster with a wall member
            c = sel
            a, b = ci[c, PI_A], ci[c, PI_B]
            body = a if wl.t_wall[a] <= wl.t_wall[b] else b
            wl.t_wall[a] = math.inf
            wl.t_wall[b] = math.inf
            _sync_binary(ci, cs, c, t_next, x, v, mass, tp)
            cl = _new_cluster(cl_t, cl_h, t_next)
            if cl < 0:
                return n_c, n_cl, n_ev, ERR_CONTACTS
            n_cl = max(n_cl, cl + 1)
            _to_cluster(ci, cs, c, cl, t_next, bin_of, cl_of, cl_h, steps_per_contact)
            w = _open_wall(body, cl, t_next, x, v, mass, diameter, wl,
                           _cluster_speed(ci, cs, n_c, cl, wl), False)
            if w < 0:
                return n_c, n_cl, n_ev, ERR_CONTACTS
            nc[body] += 1
            cl_h[cl] = min(cl_h[cl], wl.ws[w, WS_T_COL] / steps_per_contact)
            changed_a, changed_b = a, b
        else:
            cl = sel
            stamp += 1
            nb = _cluster_bodies(ci, n_c, cl, bodies, mark, stamp)
            n_w = wl.counts[COUNT_WALL_OPEN]
            for w in range(n_w):  # a body with only a wall member left
                i = wl.wi[w, WI_BODY]
                if wl.wi[w, WI_CLUSTER] == cl and mark[i] != stamp:
                    mark[i] = stamp
                    bodies[nb] = i
                    nb += 1
                wl.w_save[w, 0] = wl.ws[w, WS_WORK_N]
                wl.w_save[w, 1] = wl.ws[w, WS_WORK_T]
            h = t_next - cl_t[cl]
            for q in range(nb):
                i = bodies[q]
                xs[i, 0], xs[i, 1], vs[i, 0], vs[i, 1] = x[i, 0], x[i, 1], v[i, 0], v[i, 1]
            for c in range(n_c):  # the works, kept for a cut sub-step
                wn_save[c] = cs[c, PC_WORK_N]
                wt_save[c] = cs[c, PC_WORK_T]
                cs[c, PC_SLIP_SAVE] = cs[c, PC_SLIP]
            frac = 1.0
            ending = -1
            ti = -1
            tj = -1
            w_end = -1
            w_on = -1
            n_cc = _cluster_contacts(ci, n_c, cl, cc)
            for attempt in range(2):
                _verlet(ci, cs, cc, n_cc, cl, bodies, nb, h * frac, x, v, mass, acc, vpred, lx,
                        ly, px, py, radius, wl)
                if attempt == 1:
                    break
                low = 1.0
                for q_ in range(n_cc):
                    c = cc[q_]
                    a, b = ci[c, PI_A], ci[c, PI_B]
                    rx = _image(x[b, 0] - x[a, 0], lx, px)
                    ry = _image(x[b, 1] - x[a, 1], ly, py)
                    d1 = cs[c, PC_END_REACH] - (rx * cs[c, PC_NX] + ry * cs[c, PC_NY])
                    if d1 < 0.0:
                        ra = _image(xs[b, 0] - xs[a, 0], lx, px)
                        rb = _image(xs[b, 1] - xs[a, 1], ly, py)
                        d0 = cs[c, PC_END_REACH] - (ra * cs[c, PC_NX] + rb * cs[c, PC_NY])
                        f = d0 / (d0 - d1) if d0 > 0.0 else 0.0
                        if f < low:
                            low, ending = f, c
                for q in range(nb):  # a body the cluster's bodies meet within the sub-step
                    i = bodies[q]
                    for m_ in range(nb_start[i], nb_start[i + 1]):
                        k = nb_pair[m_]
                        j = second[k] if first[k] == i else first[k]
                        if ((cl_of[j] >= 0 and mark[j] != stamp) or wl.in_wall[j]
                                or _in_contact(ci, n_c, i, j)):
                            continue
                        reach = radius[i] + radius[j]
                        if mark[j] == stamp:
                            xj0, yj0, xj1, yj1 = xs[j, 0], xs[j, 1], x[j, 0], x[j, 1]
                        else:
                            xj0, yj0 = _position_at(j, cl_t[cl], x, v, tp, bin_of, ci, cs,
                                                    mass)
                            xj1, yj1 = _position_at(j, t_next, x, v, tp, bin_of, ci, cs, mass)
                        ra = _image(xj0 - xs[i, 0], lx, px)
                        rb = _image(yj0 - xs[i, 1], ly, py)
                        g0 = math.sqrt(ra * ra + rb * rb) - reach
                        ra = _image(xj1 - x[i, 0], lx, px)
                        rb = _image(yj1 - x[i, 1], ly, py)
                        g1 = math.sqrt(ra * ra + rb * rb) - reach
                        if g0 > 0.0 and g1 <= 0.0:
                            f = g0 / (g0 - g1)
                            if nc[j] == 0 and cl_t[cl] + h * f > wl.horizon[j]:
                                continue  # (j's straight line ends at a wall first)
                            if f < low:
                                low, ending, ti, tj = f, -1, i, j
                for w in range(n_w):  # a wall member's overlap back to zero
                    if wl.wi[w, WI_CLUSTER] != cl:
                        continue
                    d1 = _wall_overlap(w, x, radius, wl) + wl.ws[w, WS_SHIFT]
                    if d1 < 0.0:
                        d0 = _wall_overlap(w, xs, radius, wl) + wl.ws[w, WS_SHIFT]
                        f = d0 / (d0 - d1) if d0 > 0.0 else 0.0
                        if f < low:
                            low, ending, ti, tj, w_end, w_on = f, -1, -1, -1, w, -1
                for q in range(nb):  # a cluster body's surface reaching a wall
                    i = bodies[q]
                    has = False
                    for w in range(n_w):
                        if wl.wi[w, WI_BODY] == i:
                            has = True
                    if has or clearance(x[i, 0], x[i, 1], radius[i], wl.values, wl.lower,
                                        wl.spacing) > 0.0:
                        continue
                    d1, qx, qy, k = _nearest_wall(x[i, 0], x[i, 1], wl)
                    g1 = d1 - radius[i]
                    if g1 > 0.0 or (x[i, 0] - qx) * v[i, 0] + (x[i, 1] - qy) * v[i, 1] >= 0.0:
                        continue  # (clear, or not moving into the wall)
                    sx = min(max((xs[i, 0] - wl.seg_a[k, 0]) * wl.seg_tang[k, 0]
                                 + (xs[i, 1] - wl.seg_a[k, 1]) * wl.seg_tang[k, 1], 0.0),
                             wl.seg_length[k])
                    g0 = math.sqrt((xs[i, 0] - wl.seg_a[k, 0] - sx * wl.seg_tang[k, 0]) ** 2
                                   + (xs[i, 1] - wl.seg_a[k, 1] - sx * wl.seg_tang[k, 1]) ** 2
                                   ) - radius[i]
                    f = g0 / (g0 - g1) if g0 > 0.0 else 0.0
                    if f < low:
                        low, ending, ti, tj, w_end, w_on = f, -1, -1, -1, -1, i
                if low >= 1.0:
                    break
                frac = low
                for q in range(nb):  # back to the sub-step's start, cut at the crossing
                    i = bodies[q]
                    x[i, 0], x[i, 1], v[i, 0], v[i, 1] = xs[i, 0], xs[i, 1], vs[i, 0], vs[i, 1]
                for q_ in range(n_cc):
                    c = cc[q_]
                    cs[c, PC_WORK_N] = wn_save[c]
                    cs[c, PC_WORK_T] = wt_save[c]
                    cs[c, PC_SLIP] = cs[c, PC_SLIP_SAVE]
                for w in range(n_w):
                    if wl.wi[w, WI_CLUSTER] == cl:
                        wl.ws[w, WS_WORK_N] = wl.w_save[w, 0]
                        wl.ws[w, WS_WORK_T] = wl.w_save[w, 1]
                        wl.ws[w, WS_STEPS] -= 1.0
            t_now = cl_t[cl] + h * frac if frac < 1.0 else t_next
            cl_t[cl] = t_now
            for q in range(nb):
                tp[bodies[q]] = t_now
            # contacts that ended: the one the sub-step was cut at, and any overlap back to 0
            c = 0
            while c < n_c:
                if ci[c, PI_CLUSTER] == cl and ci[c, PI_MODE] == MODE_CLUSTER:
                    a, b = ci[c, PI_A], ci[c, PI_B]
                    rx = _image(x[b, 0] - x[a, 0], lx, px)
                    ry = _image(x[b, 1] - x[a, 1], ly, py)
                    d1 = cs[c, PC_END_REACH] - (rx * cs[c, PC_NX] + ry * cs[c, PC_NY])
                    if c == ending or d1 <= 0.0:
                        wx, wy = v[b, 0] - v[a, 0], v[b, 1] - v[a, 1]
                        n_ev = _record(pe, n_ev, ci, cs, c, t_now, wx, wy)
                        if n_ev < 0:
                            return n_c, n_cl, 0, ERR_RECORDS
                        if ending == c:
                            ending = -1
                        elif ending == n_c - 1:
                            ending = c
                        n_c = _remove(ci, cs, c, n_c, nc, bin_of)
                        continue
                c += 1
            w = 0
            while w < wl.counts[COUNT_WALL_OPEN]:  # wall members that ended
                if (wl.wi[w, WI_CLUSTER] == cl
                        and (w == w_end
                             or _wall_overlap(w, x, radius, wl) + wl.ws[w, WS_SHIFT] <= 0.0)):
                    if not _record_wall(w, t_now, x, v, wl):
                        return n_c, n_cl, 0, ERR_RECORDS
                    if w_end == wl.counts[COUNT_WALL_OPEN] - 1:
                        w_end = w
                    elif w_end == w:
                        w_end = -1
                    _remove_wall(w, nc, wl)
                    continue
                w += 1
            if w_on >= 0:  # a body reached a wall: a wall member from here on
                w = _open_wall(w_on, cl, t_now, x, v, mass, diameter, wl,
                               _cluster_speed(ci, cs, n_c, cl, wl), low > 0.0)
                if w < 0:
                    return n_c, n_cl, n_ev, ERR_CONTACTS
                nc[w_on] += 1
                cl_h[cl] = min(cl_h[cl], wl.ws[w, WS_T_COL] / steps_per_contact)
            alive = False
            for q in range(nb):
                i = bodies[q]
                if nc[i] == 0:
                    cl_of[i] = -1
                    wl.horizon[i] = _wall_horizon(i, t_now, t1, x, v, radius, tp, wl)
                else:
                    alive = True
            if not alive:
                cl_h[cl] = 0.0
            # bodies touching the cluster's bodies at its new time
            for q in range(nb):
                i = bodies[q]
                if cl_of[i] != cl:
                    continue
                for m_ in range(nb_start[i], nb_start[i + 1]):
                    k = nb_pair[m_]
                    j = second[k] if first[k] == i else first[k]
                    if (wl.in_wall[j] or (nc[j] == 0 and t_now > wl.horizon[j])
                            or _in_contact(ci, n_c, i, j)):
                        continue
                    xj, yj = _body_at(j, t_now, x, v, tp, bin_of, nc, ci, cs, mass)
                    rx = _image(xj - x[i, 0], lx, px)
                    ry = _image(yj - x[i, 1], ly, py)
                    wx, wy = v[j, 0] - v[i, 0], v[j, 1] - v[i, 1]
                    reach = radius[i] + radius[j]
                    onset = (i == ti and j == tj) or (i == tj and j == ti)
                    if rx * wx + ry * wy >= 0.0 or not (onset
                                                         or rx * rx + ry * ry < reach * reach):
                        continue
                    _commit(j, t_now, x, v, tp, bin_of, nc, ci, cs, mass)
                    cb = bin_of[j]
                    if cb >= 0:
                        _to_cluster(ci, cs, cb, cl, t_now, bin_of, cl_of, cl_h, steps_per_contact)
                    elif cl_of[j] >= 0 and cl_of[j] != cl:  # two clusters become one
                        other = cl_of[j]
                        for c2 in range(n_c):
                            if ci[c2, PI_CLUSTER] == other:
                                ci[c2, PI_CLUSTER] = cl
                                cl_of[ci[c2, PI_A]] = cl
                                cl_of[ci[c2, PI_B]] = cl
                        for w in range(wl.counts[COUNT_WALL_OPEN]):  # its wall members too
                            if wl.wi[w, WI_CLUSTER] == other:
                                wl.wi[w, WI_CLUSTER] = cl
                                cl_of[wl.wi[w, WI_BODY]] = cl
                        cl_h[cl] = min(cl_h[cl], cl_h[other])
                        cl_h[other] = 0.0
                    c = _open(ci, cs, n_c, i, j, t_now, rx, ry, wx, wy, MODE_CLUSTER, cl, x,
                              v, mass, diameter, law, onset,
                              _cluster_speed(ci, cs, n_c, cl, wl))
                    if c < 0:
                        return n_c, n_cl, n_ev, ERR_CONTACTS
                    n_c += 1
                    nc[i] += 1
                    nc[j] += 1
                    cl_of[j] = cl
                    touched[j] = 1
                    wl.horizon[j] = math.inf
                    cl_h[cl] = min(cl_h[cl], cs[c, PC_T_COL] / steps_per_contact)
            for q in range(nb):  # their pairs with bodies outside: predicted again
                i = bodies[q]
                for m_ in range(nb_start[i], nb_start[i + 1]):
                    k = nb_pair[m_]
                    _pk_set(pk, bm, n_pairs, k, _predict_clear(
                        k, first, second, x, v, radius, tp, nc, cl_of, bin_of, ci, cs, mass,
                        t_now, t1, lx, ly, px, py, wl))
            continue
        for body in (changed_a, changed_b):
            if body < 0:
                continue
            for m_ in range(nb_start[body], nb_start[body + 1]):
                k = nb_pair[m_]
                _pk_set(pk, bm, n_pairs, k, _predict_clear(
                    k, first, second, x, v, radius, tp, nc, cl_of, bin_of, ci, cs, mass,
                    t_next, t1, lx, ly, px, py, wl))
    else:
        return n_c, n_cl, n_ev, ERR_EVENTS
    # every moved body at the step's end
    for c in range(n_c):
        if ci[c, PI_MODE] == MODE_BINARY:
            _sync_binary(ci, cs, c, t1, x, v, mass, tp)
    for q in range(act.shape[0]):  # a free body goes back to the engine where it was freed
        i = act[q]
        if touched[i]:
            wl.remaining[i] = t1 - tp[i] if nc[i] == 0 else 0.0
    return n_c, n_cl, n_ev, 0


ERROR_MESSAGES = {
    ERR_EVENTS: f"more than {MAX_EVENTS_PER_PARTICLE} pair events per particle in one step",
    ERR_CONTACTS: "more open pair contacts than the table holds",
    ERR_RECORDS: "more ended pair contacts in one step than the record buffer holds",
}


class PairPhase:
    """The pair phase of a run's steps (module docstring): its contact table, carried from
    step to step, its work arrays, made once, and the ended contacts (:attr:`events`).

    Parameters
    ----------
    cfg : CaseConfig
        ``[collisions]`` gives the law (closure, targets, tangential law and ``mu_f``, overlap
        limit: :attr:`law`); ``contact``'s
        ``steps_per_contact`` the clusters' sub-step.
    n : int
        Particles of the run.
    domain : Domain
        Its box and periodic sides.
    steps_per_contact : float
        ``t_col / h`` of a cluster's sub-steps.
    """

    def __init__(self, cfg: CaseConfig, n: int, domain, steps_per_contact: float) -> None:
        from particle_erosion.restitution import parse_restitution

        col = cfg.collisions
        rest_kind, rest_tab = restitution_table(
            parse_restitution(col.restitution, "collisions.restitution"))
        self.law = PairLaw(closure=CLOSURE_CODES[col.closure], rest_kind=int(rest_kind),
                           rest_tab=np.ascontiguousarray(rest_tab, dtype=float),
                           overlap_frac=float(col.max_overlap_fraction),
                           rule=OVERLAP_RULE_CODES["elastic"],
                           tangential=TANGENTIAL_CODES[col.tangential],
                           friction=float(col.friction_coefficient or 0.0),
                           closing_speed=float(col.closing_speed))
        """The contact law the kernels take (:class:`PairLaw`)."""
        self.steps_per_contact = float(steps_per_contact)
        self.box = np.array([domain.xmin, domain.xmax, domain.ymin, domain.ymax])
        self.periodic = np.array([domain.left == "periodic", domain.bottom == "periodic"])
        self.lo, self.hi = self.box[::2].copy(), self.box[1::2].copy()
        self.size = self.hi - self.lo
        cap = CONTACTS_PER_PARTICLE * n + 16
        self.ci = np.zeros((cap, PI_FIELDS), dtype=np.int64)
        self.cs = np.zeros((cap, PC_FIELDS))
        self.n_c = 0
        self.cl_t = np.zeros(cap)
        self.cl_h = np.zeros(cap)
        self.n_cl = 0
        self.pe = np.zeros((cap, PAIR_EVENT_FIELDS))
        self.work = (np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64),
                     np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
        self.acc, self.vpred = np.zeros((n, 2)), np.zeros((n, 2))
        self.bodies = np.zeros(n, dtype=np.int64)
        self.mark = np.full(n, -1, dtype=np.int64)
        self.xs, self.vs = np.zeros((n, 2)), np.zeros((n, 2))
        self.wn_save, self.wt_save = np.zeros(cap), np.zeros(cap)
        self.cc = np.zeros(cap, dtype=np.int64)  # (a cluster's contacts, pair_step's work)
        self.kept = KeptPairs()
        """The candidate pairs, kept over several steps (``engine.neighbours.KeptPairs``)."""
        self.nb_start = np.zeros(n + 1, dtype=np.int64)
        self.nb_pair = np.zeros(0, dtype=np.int64)
        self.pk = np.zeros(0)
        self.pk_min = np.zeros(1)
        self.per_particle = (np.zeros(n), np.zeros(n))  # PairWalls' horizon and t_wall
        self.no_clear = (np.full(n, np.nan), np.full(n, np.nan), np.zeros(n))  # (none held)
        self.counts = np.zeros(COUNT_FIELDS, dtype=np.int64)
        self.events: list[np.ndarray] = []
        """Blocks of ended contacts, rows of ``PAIR_EVENT_COLUMNS``."""
        self.dropped = 0
        """Open contacts dropped because a body left the domain."""

    @property
    def touched(self) -> np.ndarray:
        """1 for the particles the last step's pair phase moved."""
        return self.work[4]

    def table(self) -> dict[str, np.ndarray]:
        """The ended contacts as columns (``PAIR_EVENT_COLUMNS``; the particles as int64)."""
        rows = (np.concatenate(self.events) if self.events
                else np.zeros((0, PAIR_EVENT_FIELDS)))
        out = {name: rows[:, k].copy() for k, (name, _, _) in enumerate(PAIR_EVENT_COLUMNS)}
        for name in ("particle_a", "particle_b", "sub_stepped"):
            out[name] = out[name].astype(np.int64)
        return out

    def snapshot(self) -> dict[str, np.ndarray]:
        """The open contacts, the clusters and the ended contacts as arrays (copies), for a
        checkpoint (:meth:`load`)."""
        rows = (np.concatenate(self.events) if self.events
                else np.zeros((0, PAIR_EVENT_FIELDS)))
        return {"ci": self.ci[:self.n_c].copy(), "cs": self.cs[:self.n_c].copy(),
                "cl_t": self.cl_t[:self.n_cl].copy(), "cl_h": self.cl_h[:self.n_cl].copy(),
                "events": rows, "dropped": np.array(self.dropped, dtype=np.int64),
                "late_onsets": np.array(self.late_onsets, dtype=np.int64),
                "near_wall": np.array(self.near_wall, dtype=np.int64),
                "wall_wi": self._wall_tables(self.work[0].size)[0][:self.n_w].copy(),
                "wall_ws": self._wall_tables(self.work[0].size)[1][:self.n_w].copy()}

    def load(self, snap: dict) -> None:
        """Go on from a :meth:`snapshot`."""
        self.n_c = int(np.asarray(snap["ci"]).shape[0])
        self.ci[:self.n_c] = snap["ci"]
        self.cs[:self.n_c] = snap["cs"]
        self.n_cl = int(np.asarray(snap["cl_t"]).shape[0])
        self.cl_t[:] = 0.0
        self.cl_h[:] = 0.0
        self.cl_t[:self.n_cl] = snap["cl_t"]
        self.cl_h[:self.n_cl] = snap["cl_h"]
        rows = np.asarray(snap["events"], dtype=float).reshape(-1, PAIR_EVENT_FIELDS)
        self.events = [rows.copy()] if rows.shape[0] else []
        self.dropped = int(snap["dropped"])
        self.late_onsets = int(snap.get("late_onsets", 0))
        self.near_wall = int(snap.get("near_wall", 0))
        wi, ws, _, _ = self._wall_tables(self.work[0].size)
        self.n_w = int(np.asarray(snap.get("wall_wi", np.zeros((0, WI_FIELDS)))).shape[0])
        if self.n_w:
            wi[:self.n_w] = snap["wall_wi"]
            ws[:self.n_w] = snap["wall_ws"]

    late_onsets = 0
    """Pairs found already overlapping at an onset (the engine's flight, e.g. a wall rebound,
    took a body into another unseen within a step): opened there with their overlap."""
    near_wall = 0
    """Binary contacts whose bodies could reach a wall before the contact ends (by the
    distance grid's bound): the wall is not a member of a pair contact yet."""

    n_w = 0
    """Wall members open (rows of the wall-member tables, made at the first step)."""

    def open_bodies(self, n: int) -> np.ndarray:
        """A flag per particle (``n``): in a pair contact or a wall member open now."""
        out = np.zeros(n, dtype=bool)
        out[self.ci[:self.n_c, PI_A]] = True
        out[self.ci[:self.n_c, PI_B]] = True
        if self.n_w:
            out[self._wall_tables(n)[0][:self.n_w, WI_BODY]] = True
        return out

    def _wall_tables(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The wall members' tables (ints, floats, works saved, ended rows), made once."""
        if getattr(self, "_wt", None) is None:
            cap = CONTACTS_PER_PARTICLE * n + 16
            self._wt = (np.zeros((cap, WI_FIELDS), dtype=np.int64), np.zeros((cap, WS_FIELDS)),
                        np.zeros((cap, 2)), np.zeros((cap, EVENT_FIELDS)))
        return self._wt

    def step(self, p, act: np.ndarray, t0: float, dt: float, remaining: np.ndarray,
             dist=None, walls=None, model=None, clear=None) -> np.ndarray | None:
        """The pair phase of the step ``[t0, t0 + dt]`` for the particles ``act`` in the
        domain (``p``: :class:`~particle_erosion.particles.ParticleArrays`, changed in place;
        ``dist``, ``walls``, ``model``: the engine's
        :class:`~particle_erosion.engine.state.DistanceField`, ``Walls`` and ``Model``,
        None: no walls). A particle is at ``t0 + dt - remaining`` when it begins; one it moves
        gets the time left after it was handed back in ``remaining`` (0 if its contact is
        open at the step's end), one in a wall contact (``p.in_contact``) is left to the
        engine. ``clear``: the engine's carried clearances (``Stepper._fly_clear``: positions
        x, y and bounds), None: none. Returns the wall members ended in the step as rows of
        ``engine.layout.EVENT_ROW`` (None if none), for the engine's event table."""
        from particle_erosion.particles import ACTIVE

        if self.n_c:  # a body left the domain: its contacts go, unrecorded
            keep = ((p.status[self.ci[:self.n_c, PI_A]] == ACTIVE)
                    & (p.status[self.ci[:self.n_c, PI_B]] == ACTIVE))
            if not keep.all():
                self.dropped += int((~keep).sum())
                self.ci[:keep.sum()] = self.ci[:self.n_c][keep]
                self.cs[:keep.sum()] = self.cs[:self.n_c][keep]
                self.n_c = int(keep.sum())
        if act.size < 2 and not self.n_w:
            return None
        act = np.ascontiguousarray(act, dtype=np.int64)
        reach = swept_reach(float(p.radius[act].max()), largest_speed(p.v, act), dt)
        if np.any(self.periodic & (self.size <= 2.0 * reach)):
            raise RuntimeError(f"pair contacts: a periodic side of the domain "
                               f"({self.size.min():g} m) is less than twice the pairs' reach "
                               f"({reach:g} m) in a step; lower run.diameter_fraction_per_step")
        first, second = self.kept.candidates(p.x, act, reach, self.lo, self.hi, self.periodic,
                                             build=candidate_pairs_among)
        m = first.size
        if self.pk.size < m:  # (the buffers grow, never shrink)
            self.pk, self.nb_pair = np.zeros(2 * m), np.zeros(4 * m, dtype=np.int64)
            self.pk_min = np.zeros(2 * m // PK_BLOCK + 1)
        nb_start, nb_pair, pk = self.nb_start, self.nb_pair, self.pk
        pair_lists(first, second, nb_start, nb_pair)
        tp, nc, bin_of, cl_of, touched = self.work
        if dist is None:  # no walls: every gap infinite
            dist = (np.full((1, 1), np.inf), np.zeros(2), 1.0)
        if walls is None or model is None:
            seg = (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0),
                   np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
            law = (0, 0, np.zeros((1, 1)), 0.1, 0.0, 0, 0.05)
        else:
            seg = (walls.a, walls.tang, walls.length, walls.element_of, walls.wall_of)
            law = (int(model.closure), int(model.rest_kind), model.rest_tab,
                   float(model.overlap_frac), float(model.t_col_fixed), int(model.overlap_rule),
                   float(model.onset_floor))
        counts = self.counts
        counts[:] = 0
        counts[COUNT_WALL_OPEN] = self.n_w
        wi, ws, w_save, wev = self._wall_tables(p.n)
        wl = PairWalls(np.ascontiguousarray(dist[0], dtype=float),
                       np.ascontiguousarray(dist[1], dtype=float), float(dist[2]),
                       p.in_contact, remaining, self.per_particle[0], counts, *seg, *law, wi,
                       ws, w_save, wev, self.per_particle[1],
                       *(self.no_clear if clear is None else clear[:3]))
        self.n_c, self.n_cl, n_ev, err = pair_step(
            act, t0, t0 + dt, p.x, p.v, p.radius, p.diameter, p.mass, first, second, nb_start,
            nb_pair, self.ci, self.cs, self.n_c, self.cl_t, self.cl_h, self.n_cl, self.law,
            self.steps_per_contact, self.box, self.periodic, self.pe, tp, nc, bin_of, cl_of,
            touched, pk, self.acc, self.vpred, self.bodies, self.mark, self.xs, self.vs,
            self.wn_save, self.wt_save, wl, self.pk_min, self.cc)
        if err:
            raise RuntimeError(f"pair contacts: {ERROR_MESSAGES[err]}")
        if n_ev:
            self.events.append(self.pe[:n_ev].copy())
        self.late_onsets += int(counts[COUNT_LATE])
        self.near_wall += int(counts[COUNT_NEAR_WALL])
        self.n_w = int(counts[COUNT_WALL_OPEN])
        n_wev = int(counts[COUNT_WALL_EVENTS])
        return wev[:n_wev].copy() if n_wev else None


def _drop_stale_pair_kernels() -> bool:
    """Empty this module's kernel cache if the engine modules it compiles into itself
    (``onset``, ``pieces``, ``numerics``, ``layout``, ``tables``, ``neighbours``) changed since
    it was filled: Numba keys the cache on this file alone
    (:func:`~particle_erosion.kernel_cache.drop_stale_kernels` does the same for the engine's
    own modules; their caches are left alone here). True if it did."""
    import sys

    from particle_erosion import kernel_cache as kc
    from particle_erosion.engine import layout, neighbours, numerics, onset, pieces, tables

    return kc.drop_stale_kernels((sys.modules[__name__],),
                                 depends_on=(onset, pieces, numerics, layout, tables, neighbours))


_drop_stale_pair_kernels()
