"""The flight phase: a particle's drag rate (the registered drag laws of
:mod:`particle_erosion.gas.drag_laws`, Eq. 3-5 of the seed paper) and the closed-form free
flight over a step (exponential relaxation to the gas velocity at a rate frozen over the step,
plus gravity), in the scalar form (:func:`_drag_rate`, :func:`_phi2`, :func:`free_flight`) and
the vectorised form of the hot slots (:func:`_flight`, no libm calls).
"""

from __future__ import annotations

import math

from numba import njit

from particle_erosion.engine.layout import K0, LRE, UX, UY, VX, VY
from particle_erosion.engine.numerics import exp_poly, phi2_series
from particle_erosion.gas import drag_laws as _drag_laws
from particle_erosion.gas.drag_laws import (
    NEWTON_FACTOR,  # noqa: F401 (the kernels' namespace, engine.kernels, has it from here)
    SCHILLER_NAUMANN_EXPONENT,
    drag_factor,
    relaxation_rate,
    reynolds_per_speed,  # noqa: F401 (for the kernels' namespace, engine.kernels)
    schiller_naumann_of_power,
    stokes,
    stokes_rate,  # noqa: F401 (as reynolds_per_speed)
)

DRAG_LAW_CODES = _drag_laws.drag_law_codes()
"""Integer codes of the registered drag laws (:mod:`particle_erosion.gas.drag_laws`) in the
kernels: :func:`~particle_erosion.gas.drag_laws.drag_factor` takes the code."""

STOKES_CODE = DRAG_LAW_CODES["stokes"]
"""Kernel code of the Stokes law (the vectorised flight's ``f = 1``)."""

DRAG_LAWS_STAMP = _drag_laws.registry_stamp()
"""Fingerprint of the drag-law registry the kernels were compiled with (a constant of this
module, so that a changed or added law drops the cached kernels)."""

FAST_DRAG_LAWS = 1
"""Codes ``0..FAST_DRAG_LAWS`` (Stokes, Schiller-Naumann) are also called by the vectorised
hot-slot flight (:func:`_flight`, the registry's functions); the other laws take the scalar
path. (``NEWTON_FACTOR``, ``reynolds_per_speed``, ``stokes_rate`` and ``relaxation_rate``
are ``gas.drag_laws``', imported here for the kernels.)"""

LOG_RE_FLOOR = 1e-300
"""Least argument of ``ln Re``: a particle at rest relative to the gas gets a finite
``ln Re`` (``Re`` itself is then 0 to round-off)."""


@njit(cache=True, error_model="numpy")
def _phi2(z):
    """``(z - 1 + e^{-z}) / z^2``: the hot flight's :func:`phi2_series` up to
    :data:`MAX_DRAG_EXPONENT`, the closed form above (where its cancellation costs at most a
    few units in the last place)."""
    if z <= MAX_DRAG_EXPONENT:
        return phi2_series(z)
    return (z + math.expm1(-z)) / (z * z)


@njit(cache=True, error_model="numpy")
def free_flight(px, py, vx, vy, ux, uy, gvx, gvy, rate, h):
    """The closed-form flight over ``h`` (s) from ``(px, py)``, ``(vx, vy)`` toward the gas
    velocity ``(ux, uy)`` at the drag rate ``rate`` (1/s, frozen over ``h``) under gravity
    ``(gvx, gvy)`` (m/s^2), the scalar path's law (with libm):

        v(h) = u + (v - u) e^{-r h} + g (1 - e^{-r h}) / r,
        x(h) = x + u h + (v - u) (1 - e^{-r h}) / r + g h^2 phi2(r h),

    one ``expm1`` for both exponentials (``rate = 0``: ``e^{-r h} = 1``, reach ``h``).
    Returns ``(x, y, vx, vy, reach)`` at the end, ``reach = (1 - e^{-r h}) / r`` (s)."""
    rh = rate * h
    if rate > 0.0:
        em = math.expm1(-rh)
        reach = -em / rate
        dec = 1.0 + em
    else:
        reach = h
        dec = 1.0
    x1 = px + ux * h + (vx - ux) * reach
    y1 = py + uy * h + (vy - uy) * reach
    ovx = ux + (vx - ux) * dec
    ovy = uy + (vy - uy) * dec
    if gvx != 0.0 or gvy != 0.0:
        p2 = h * h * _phi2(rh)
        x1 += gvx * p2
        y1 += gvy * p2
        ovx += gvx * reach
        ovy += gvy * reach
    return x1, y1, ovx, ovy, reach


@njit(cache=True, error_model="numpy")
def _drag_rate(sx, sy, re_per_speed, stokes, rho_f, eps, law):
    """The drag relaxation rate (1/s) of a particle at slip ``(sx, sy)`` (gas minus particle
    velocity, m/s), given its ``drag_k`` row (``Re`` per slip speed, the Stokes rate): the
    registered law ``law`` composed by :func:`~particle_erosion.gas.drag_laws.relaxation_rate`;
    0 in vacuum (``rho_f = 0``)."""
    if rho_f == 0.0:
        return 0.0
    re = math.sqrt(sx * sx + sy * sy) * re_per_speed
    return relaxation_rate(drag_factor(re, eps, law), stokes)


# -- hot slots: the vectorised flight of particles far from every wall ---------------------
# Most particle-steps of a dilute run are a free flight under drag, far from any wall: the
# closed-form flight of :func:`advance` (exponential relaxation to the gas velocity at a
# drag rate frozen over the step, plus gravity) with a clearance showing that no wall is within
# reach. :func:`run_steps` keeps the state of the particles in the domain in *hot
# slots*: contiguous rows (:data:`HOT_ROWS`) of positions, velocities, drag factors, gas
# velocity, time to fly and carried clearance, one column per particle, in no particular order.
# Each step :func:`flight_hot` flies every slot at once:
#
# - LLVM vectorises that loop only without calls into libm, so ``Re^0.687``, ``expm1`` and
#   ``phi2`` are evaluated by polynomials (:func:`exp_poly`, :func:`log_poly`,
#   :func:`expm1_neg`, :func:`phi2_series`), accurate to a few units in the last place over the
#   ranges used (``tests/test_kernels_flight.py``);
# - a slot takes its result where its carried clearance covers the travel: the distance-grid
#   bound where it was last read (:func:`clearance`), less the travel since, a valid lower bound
#   on the gap to every wall as the surface moves at most its travel;
# - where the clearance ran out, ``run_steps`` reads the grid again; a slot still within reach
#   of a wall, in contact, or with a drag exponent beyond :data:`MAX_DRAG_EXPONENT` goes to the
#   scalar path (``engine.particle_step.advance``, with libm) through the particle arrays.
#
# The results agree with the scalar path to round-off (``tests/test_backends.py``: the fused
# steps against the per-step calls).

MAX_DRAG_EXPONENT = 0.5
"""Largest ``rate h`` the polynomial ``expm1`` and ``phi2`` cover here (a step is at most a
fifth of the drag time, ``run.drag_time_fraction``, so flights stay well below it)."""


@njit(cache=True, inline="always", error_model="numpy")
def _flight(px, py, vx, vy, ux, uy, hq, k1, re, lre, gvx, gvy, drag_law, drag):
    """The closed-form flight of one slot over ``hq`` (:func:`flight_hot`), with ``Re`` and
    ``ln Re`` given (scalars only, so that the loops calling it stay vectorised): (end
    position, end velocity, travel, ``rate h``). The drag law is the registry's
    (``gas.drag_laws``): Schiller-Naumann's one formula given ``Re^0.687 = exp(0.687 ln Re)``
    by :func:`exp_poly` (no libm), Stokes' ``f = 1`` for :data:`STOKES_CODE`."""
    f = schiller_naumann_of_power(re, exp_poly(SCHILLER_NAUMANN_EXPONENT * lre))
    f = stokes(re, 1.0) if drag_law == STOKES_CODE else f
    rate = relaxation_rate(f, k1) if drag else 0.0
    rh = rate * hq
    ph = phi2_series(rh)  # one series for both: expm1(-rh) = rh (rh phi2(rh) - 1)
    em = rh * (rh * ph - 1.0)
    reach = hq * (1.0 - rh * ph)  # -expm1(-rh) / rate, with no division
    dec = 1.0 + em
    p2 = hq * hq * ph
    dx = ux * hq + (vx - ux) * reach + gvx * p2
    dy = uy * hq + (vy - uy) * reach + gvy * p2
    ovx = ux + (vx - ux) * dec + gvx * reach
    ovy = uy + (vy - uy) * dec + gvy * reach
    return px + dx, py + dy, ovx, ovy, math.sqrt(dx * dx + dy * dy), rh


@njit(cache=True, inline="always", error_model="numpy")
def set_log_re(c, q):
    """Row ``LRE`` of slot ``q`` from its state: ``ln Re`` of its slip (libm)."""
    sx, sy = c[UX, q] - c[VX, q], c[UY, q] - c[VY, q]
    c[LRE, q] = math.log(max(math.sqrt(sx * sx + sy * sy) * c[K0, q], LOG_RE_FLOOR))
