"""Compiled helpers of the one-step path (``Stepper.step``): one pass over the particles in
the domain each, allocating nothing, in place of the fancy-indexed NumPy of every step.

Each gives what the NumPy expression it replaces gives (``tests/test_step_helpers.py``):

* :func:`count_inactive`: how many of ``act`` are no longer ``ACTIVE``;
* :func:`all_finite`: whether every position and velocity of ``act`` is finite;
* :func:`largest_speed_hypot`: ``np.hypot(v[act, 0], v[act, 1]).max()``;
* :func:`all_slower`: ``np.all(np.hypot(v[act, 0], v[act, 1]) < stall)``;
* :func:`outside`: the particles of ``act`` out of contact whose centre is outside the
  domain's box (the only ones ``Domain.apply`` changes);
* :func:`start_step`: ``remaining[act] = dt + np.minimum(remaining[act], 0)``;
* :func:`set_lead`: ``np.where(forced, 0, lead_steps dt)`` of every particle (the lead cap);
* :func:`fly_clear`: the free flight of the particles whose flight cannot reach a wall, by
  a clearance carried from step to step, and the list of the others for ``advance``.

:func:`fly_clear` takes, for a particle out of contact with time left, the flight
``advance`` (``engine.particle_step``) takes: the same compiled
:func:`~particle_erosion.engine.flight.free_flight` at the same drag rate over its time left,
to the same bits. ``advance`` takes that flight wherever no wall touches the chord: where its
distance-grid test shows the chord clear, or where its swept test finds no hit. Here a chord
is taken where it is shorter than the particle's *carried clearance*, a lower bound of the
gap between its surface and every wall at the position it was carried to (the grid's
:func:`~particle_erosion.engine.wall_query.clearance` where it was read, less the chords
flown since: the gap is 1-Lipschitz), so no wall touches it and ``advance``'s outcome is the
same. The bound is kept with the position it holds for (``cx``, ``cy``): a particle moved by
anything else (a contact, the pair phase, a periodic side) is at another position and has its
grid read again.
"""

from __future__ import annotations

import math

from numba import njit

from particle_erosion.engine.flight import _drag_rate, free_flight
from particle_erosion.engine.layout import DRAG_K_RE, DRAG_K_STOKES
from particle_erosion.engine.numerics import NO_REFCOUNT
from particle_erosion.engine.wall_query import clearance
from particle_erosion.particles import ACTIVE

CLEAR_MARGIN = 1e-6
"""Margin (in diameters) by which a carried clearance must exceed a flight's chord for
:func:`fly_clear` to take it (a swept test's rounding on a chord that clears a wall by less
is ``advance``'s to decide)."""

HYPOT_WINDOW = 1e-12
"""Relative window below the largest ``vx^2 + vy^2`` in which :func:`largest_speed_hypot`
evaluates ``hypot`` (the two differ by a few ulp: the largest ``hypot`` lies within it)."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def count_inactive(act, status):
    """How many of the particles ``act`` have a ``status`` other than ``ACTIVE``."""
    n = 0
    for k in range(act.shape[0]):
        if status[act[k]] != ACTIVE:
            n += 1
    return n


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def all_finite(act, x, v):
    """Whether every position ``x`` and velocity ``v`` ((n, 2)) of the particles ``act`` is
    finite."""
    for k in range(act.shape[0]):
        i = act[k]
        if not (math.isfinite(x[i, 0]) and math.isfinite(x[i, 1])
                and math.isfinite(v[i, 0]) and math.isfinite(v[i, 1])):
            return False
    return True


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def largest_speed_hypot(act, v):
    """The largest ``hypot(v[i, 0], v[i, 1])`` (m/s) of the particles ``act`` (NaN if one is
    NaN, as NumPy's ``max``); 0 for none. ``hypot`` only where ``vx^2 + vy^2`` is within
    :data:`HYPOT_WINDOW` of its largest (inf, NaN: always)."""
    top2 = 0.0
    for k in range(act.shape[0]):
        i = act[k]
        s2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
        if not s2 <= top2:
            top2 = s2
    top = 0.0
    low2 = top2 * (1.0 - HYPOT_WINDOW)
    for k in range(act.shape[0]):
        i = act[k]
        s2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
        if not (s2 < low2 and math.isfinite(s2)):
            s = math.hypot(v[i, 0], v[i, 1])
            if s != s:
                return s
            if s > top:
                top = s
    return top


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def all_slower(act, v, stall):
    """Whether every particle of ``act`` has ``hypot(v[i, 0], v[i, 1]) < stall`` (m/s)."""
    for k in range(act.shape[0]):
        i = act[k]
        if not math.hypot(v[i, 0], v[i, 1]) < stall:
            return False
    return True


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def outside(act, in_contact, x, bounds, out):
    """The particles of ``act`` out of contact whose ``x`` is below or above the box
    ``bounds`` = (xmin, xmax, ymin, ymax) on an axis (a NaN is neither), into ``out`` in the
    order of ``act``; returns how many."""
    n = 0
    for k in range(act.shape[0]):
        i = act[k]
        if in_contact[i]:
            continue
        if (x[i, 0] < bounds[0] or x[i, 0] > bounds[1] or x[i, 1] < bounds[2]
                or x[i, 1] > bounds[3]):
            out[n] = i
            n += 1
    return n


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def start_step(act, remaining, dt):
    """``remaining[act] = dt + min(remaining[act], 0)`` (NaN kept): a particle whose contact
    ran past the last step's end waits out its lead."""
    for k in range(act.shape[0]):
        i = act[k]
        r = remaining[i]
        remaining[i] = dt + (r if not r >= 0.0 else 0.0)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def set_lead(u_gas, grav, lead_dt, lead):
    """``lead = np.where(forced, 0, lead_dt)`` over all particles: 0 where the gas moves at
    the particle (``u_gas`` row not zero) or gravity acts, else ``lead_dt`` (s)."""
    gravity = grav[0] != 0.0 or grav[1] != 0.0
    for i in range(lead.shape[0]):
        forced = gravity or u_gas[i, 0] != 0.0 or u_gas[i, 1] != 0.0
        lead[i] = 0.0 if forced else lead_dt


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def fly_clear(act, x, v, remaining, in_contact, lead, drag_k, gas_u, gas_eps, gas_uniform,
              grav, rho_f, drag_law, diam, dg, dg_lower, dg_spacing, cx, cy, clear, live):
    """The particles ``act`` with time left in the step (``remaining > 0``, or a contact
    with ``remaining > -lead``): the free ones whose flight over ``remaining`` is shorter
    than their carried clearance flown (``x``, ``v`` to the flight's end, ``remaining`` 0,
    the clearance carried to it), the others listed in ``live`` for ``advance``; returns how
    many are listed (module docstring). ``cx``, ``cy``, ``clear``: the carried clearance (m)
    of each particle and the position it holds for (NaN: none)."""
    n_live = 0
    gvx, gvy = grav[0], grav[1]
    for k in range(act.shape[0]):
        i = act[k]
        r_i = remaining[i]
        if in_contact[i]:
            if r_i > -lead[i]:
                live[n_live] = i
                n_live += 1
            continue
        if not r_i > 0.0:
            continue
        g = 0 if gas_uniform else i
        ux, uy = gas_u[g, 0], gas_u[g, 1]
        rate = _drag_rate(ux - v[i, 0], uy - v[i, 1], drag_k[i, DRAG_K_RE],
                          drag_k[i, DRAG_K_STOKES], rho_f, gas_eps[g], drag_law)
        x0, y0 = x[i, 0], x[i, 1]
        x1, y1, v1x, v1y, _ = free_flight(x0, y0, v[i, 0], v[i, 1], ux, uy, gvx, gvy, rate,
                                          r_i)
        chx, chy = x1 - x0, y1 - y0
        travel = math.sqrt(chx * chx + chy * chy)
        if not (cx[i] == x0 and cy[i] == y0):
            cx[i], cy[i] = x0, y0
            clear[i] = clearance(x0, y0, 0.5 * diam[i], dg, dg_lower, dg_spacing)
        if travel < clear[i] - CLEAR_MARGIN * diam[i]:
            x[i, 0], x[i, 1] = x1, y1
            v[i, 0], v[i, 1] = v1x, v1y
            remaining[i] = 0.0
            cx[i], cy[i] = x1, y1
            clear[i] -= travel
        else:
            live[n_live] = i
            n_live += 1
    return n_live


def _drop_stale_step_kernels() -> bool:
    """Empty this module's kernel cache if the modules it compiles into itself changed since
    it was filled (:func:`~particle_erosion.kernel_cache.drop_stale_kernels`). True if it
    did."""
    import sys

    from particle_erosion import kernel_cache as kc
    from particle_erosion.engine import flight, layout, numerics, wall_query

    return kc.drop_stale_kernels((sys.modules[__name__],),
                                 depends_on=(flight, layout, numerics, wall_query))


_drop_stale_step_kernels()
