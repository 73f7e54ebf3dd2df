"""Vectorised flight of the particles far from every wall (Numba fast path).

Most particle-steps of a dilute run are a free flight under drag, far from any wall: the
closed-form flight of ``Simulation._flight`` (exponential relaxation to the gas velocity at a
drag rate frozen over the step, plus gravity) with the distance-grid bound showing that no wall
is within reach. :func:`flight_far` does those in three passes over the particles in the
domain:

1. *gather* (scalar): each particle's position, velocity, drag factors, gas velocity and time
   left into contiguous columns, with its clearance ``dg - offset - r`` from the distance grid
   (``-inf`` for a particle in contact);
2. *flight* (SIMD): the closed form for every particle at once. LLVM vectorises this loop only
   without calls into libm, so ``Re^0.687``, ``expm1`` and ``phi2`` are evaluated here by
   polynomials (:func:`exp_poly`, :func:`log_poly`, :func:`expm1_neg`, :func:`phi2_series`),
   accurate to a few units in the last place over the ranges used (``tests/test_kernels_flight``);
   a particle whose drag exponent ``rate h`` exceeds :data:`MAX_DRAG_EXPONENT` is left to the
   scalar path;
3. *commit* (scalar): a particle whose travel is within its clearance takes the result; the
   others (near a wall, in contact, large exponent) are listed for
   :func:`particle_erosion.kernels_numba.advance`, which also handles their flight.

The results agree with the scalar path (libm) to round-off; the NumPy reference is matched to
round-off as before (``tests/test_backends.py``).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

MAX_DRAG_EXPONENT = 0.5
"""Largest ``rate h`` the polynomial ``expm1`` and ``phi2`` cover here (a step is at most a
fifth of the drag time, ``run.drag_time_fraction``, so flights stay well below it)."""

LN2_HI = 6.93147180369123816490e-01
LN2_LO = 1.90821492927058770002e-10
"""``ln 2`` split so that ``k * LN2_HI`` is exact for the exponents used (fdlibm)."""
INV_LN2 = 1.4426950408889634
SQRT2 = 1.4142135623730951
LN2 = 0.6931471805599453
EXP_MIN = -700.0
"""Below this the argument of :func:`exp_poly` is clamped (``e^-700`` ~ 1e-304)."""

BLOCK = 256
"""Particles per block of :func:`flight_far` (its 16 scratch columns, 32 KiB, stay in L1/L2)."""

SN_EXPONENT = 0.687
SN_COEFFICIENT = 0.15
SN_RE_LIMIT = 1000.0
"""Schiller-Naumann ``f = 1 + 0.15 Re^0.687`` below ``Re = 1000``, ``0.44 Re / 24`` above
(``gas.drag``)."""


@intrinsic
def _as_int(typingctx, x):
    """The bits of a float64 as an int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _as_float(typingctx, x):
    """An int64's bits as a float64."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@njit(cache=True, inline="always", error_model="numpy")
def exp_poly(x):
    """``e^x`` for ``EXP_MIN <= x <= 700``: ``2^k e^r`` with ``|r| <= ln 2 / 2`` and the
    Taylor series of ``e^r`` to degree 13 (remainder below 1e-17)."""
    x = max(x, EXP_MIN)
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    p = 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    return p * _as_float((np.int64(k) + 1023) << 52)


@njit(cache=True, inline="always", error_model="numpy")
def log_poly(x):
    """``ln x`` for finite ``x > 0`` (normal numbers): ``x = 2^e m``, ``m`` in ``[1/sqrt 2,
    sqrt 2)``, and ``ln m = 2 atanh(s)``, ``s = (m - 1) / (m + 1)``, by its series to
    ``s^23`` (``|s| <= 0.172``: remainder below 1e-18)."""
    b = _as_int(x)
    e = ((b >> 52) & 0x7FF) - 1023
    m = _as_float((b & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)
    big = m > SQRT2
    m = m * 0.5 if big else m
    e = e + 1 if big else e
    s = (m - 1.0) / (m + 1.0)
    z = s * s
    p = 1.0 / 23.0
    p = p * z + 1.0 / 21.0
    p = p * z + 1.0 / 19.0
    p = p * z + 1.0 / 17.0
    p = p * z + 1.0 / 15.0
    p = p * z + 1.0 / 13.0
    p = p * z + 1.0 / 11.0
    p = p * z + 1.0 / 9.0
    p = p * z + 1.0 / 7.0
    p = p * z + 1.0 / 5.0
    p = p * z + 1.0 / 3.0
    p = p * z + 1.0
    return 2.0 * s * p + e * LN2


@njit(cache=True, inline="always", error_model="numpy")
def expm1_neg(x):
    """``e^-x - 1`` for ``0 <= x <= MAX_DRAG_EXPONENT``: Taylor series to degree 17 (remainder
    below 1e-20 relative)."""
    p = -1.0 / 355687428096000.0
    p = p * x + 1.0 / 20922789888000.0
    p = p * x - 1.0 / 1307674368000.0
    p = p * x + 1.0 / 87178291200.0
    p = p * x - 1.0 / 6227020800.0
    p = p * x + 1.0 / 479001600.0
    p = p * x - 1.0 / 39916800.0
    p = p * x + 1.0 / 3628800.0
    p = p * x - 1.0 / 362880.0
    p = p * x + 1.0 / 40320.0
    p = p * x - 1.0 / 5040.0
    p = p * x + 1.0 / 720.0
    p = p * x - 1.0 / 120.0
    p = p * x + 1.0 / 24.0
    p = p * x - 1.0 / 6.0
    p = p * x + 0.5
    p = p * x - 1.0
    return p * x


@njit(cache=True, inline="always", error_model="numpy")
def phi2_series(x):
    """``(x - 1 + e^-x) / x^2`` (``simulation.phi2``) for ``0 <= x <= MAX_DRAG_EXPONENT``:
    ``sum (-x)^k / (k + 2)!`` to degree 15 (remainder below 1e-20 relative)."""
    p = -1.0 / 355687428096000.0
    p = p * x + 1.0 / 20922789888000.0
    p = p * x - 1.0 / 1307674368000.0
    p = p * x + 1.0 / 87178291200.0
    p = p * x - 1.0 / 6227020800.0
    p = p * x + 1.0 / 479001600.0
    p = p * x - 1.0 / 39916800.0
    p = p * x + 1.0 / 3628800.0
    p = p * x - 1.0 / 362880.0
    p = p * x + 1.0 / 40320.0
    p = p * x - 1.0 / 5040.0
    p = p * x + 1.0 / 720.0
    p = p * x - 1.0 / 120.0
    p = p * x + 1.0 / 24.0
    p = p * x - 1.0 / 6.0
    return p * x + 0.5


# rows of the scratch columns of flight_far
PX, PY, VX, VY, K0, K1, UX, UY, H, CLEAR, OX, OY, OVX, OVY, TRAVEL, OK = range(16)


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _flight_columns(c, nb, gvx, gvy, drag_law, rho_f):
    """Pass 2 of :func:`flight_far` on the first ``nb`` scratch columns ``c``: the closed-form
    flight of every gathered particle, no branches (selects) and no calls, so that LLVM
    vectorises it."""
    drag = rho_f > 0.0
    for q in range(nb):
        vx, vy, ux, uy, hq = c[VX, q], c[VY, q], c[UX, q], c[UY, q], c[H, q]
        sx, sy = ux - vx, uy - vy
        re = math.sqrt(sx * sx + sy * sy) * c[K0, q]
        low = 1.0 + SN_COEFFICIENT * exp_poly(SN_EXPONENT * log_poly(max(re, 1e-300)))
        f = low if re < SN_RE_LIMIT else (0.44 / 24.0) * re
        f = 1.0 if drag_law == 0 else f
        rate = f * c[K1, q] if drag else 0.0
        rh = rate * hq
        em = expm1_neg(rh)
        reach = -em / rate if rate > 0.0 else hq
        dec = 1.0 + em
        p2 = hq * hq * phi2_series(rh)
        dx = ux * hq + (vx - ux) * reach + gvx * p2
        dy = uy * hq + (vy - uy) * reach + gvy * p2
        c[OX, q] = c[PX, q] + dx
        c[OY, q] = c[PY, q] + dy
        c[OVX, q] = ux + (vx - ux) * dec + gvx * reach
        c[OVY, q] = uy + (vy - uy) * dec + gvy * reach
        c[TRAVEL, q] = math.sqrt(dx * dx + dy * dy)
        c[OK, q] = 1.0 if rh <= MAX_DRAG_EXPONENT else 0.0


@njit(cache=True, error_model="numpy")
def _clearance(px, py, r, dg, dg_lower, dg_spacing):
    """Lower bound of the gap between a particle's surface and every wall: the distance grid's
    node value less the offset from the node, less the radius (``DistanceGrid``)."""
    fx = (px - dg_lower[0]) / dg_spacing
    fy = (py - dg_lower[1]) / dg_spacing
    gi = min(max(int(math.floor(fx + 0.5)), 0), dg.shape[0] - 1)
    gj = min(max(int(math.floor(fy + 0.5)), 0), dg.shape[1] - 1)
    offx = px - (dg_lower[0] + gi * dg_spacing)
    offy = py - (dg_lower[1] + gj * dg_spacing)
    return dg[gi, gj] - math.sqrt(offx * offx + offy * offy) - r


@njit(cache=True, error_model="numpy")
def flight_far(active, n_act, n_old, dt, x, v, remaining, in_contact, diam, drag_k, gas_u,
               gas_uniform, grav, rho_f, drag_law, dg, dg_lower, dg_spacing, budget, cols,
               slow):
    """Fly the particles ``active[:n_act]`` that are far from every wall (module docstring);
    write the others, in order, to ``slow`` (with ``remaining`` set) and return their number.
    ``active[:n_old]`` have the whole step ``dt`` to go, the others ``remaining``.

    ``budget[i]`` carries particle ``i``'s clearance from step to step: the distance-grid
    bound where it was last taken, less the travel since (a valid lower bound, as the surface
    moves at most its travel); ``-inf`` where unknown (after a contact, a wrap or a
    reflection). Only where it no longer covers the step is the grid read again. ``cols``
    (16, :data:`BLOCK`) is scratch: the passes run block by block so that it stays in cache;
    ``drag_law`` 0 (Stokes) or 1 (Schiller-Naumann)."""
    u0x, u0y = gas_u[0, 0], gas_u[0, 1]
    gvx, gvy = grav[0], grav[1]
    n_slow = 0
    c = cols
    for b0 in range(0, n_act, BLOCK):
        nb = min(BLOCK, n_act - b0)
        for q in range(nb):
            i = active[b0 + q]
            c[PX, q], c[PY, q] = x[i, 0], x[i, 1]
            c[VX, q], c[VY, q] = v[i, 0], v[i, 1]
            c[K0, q], c[K1, q] = drag_k[i, 0], drag_k[i, 1]
            if not gas_uniform:
                c[UX, q], c[UY, q] = gas_u[i, 0], gas_u[i, 1]
            c[H, q] = dt if b0 + q < n_old else remaining[i]
            c[CLEAR, q] = -np.inf if in_contact[i] else budget[i]
        if gas_uniform:
            for q in range(nb):
                c[UX, q], c[UY, q] = u0x, u0y
        _flight_columns(c, nb, gvx, gvy, drag_law, rho_f)
        for q in range(nb):
            i = active[b0 + q]
            far = c[OK, q] == 1.0 and c[TRAVEL, q] < c[CLEAR, q]
            if not far and c[OK, q] == 1.0 and not in_contact[i]:
                # the carried clearance ran out: the grid's, where the particle is now
                c[CLEAR, q] = _clearance(c[PX, q], c[PY, q], 0.5 * diam[i], dg, dg_lower,
                                         dg_spacing)
                far = c[TRAVEL, q] < c[CLEAR, q]
            if far:
                x[i, 0], x[i, 1] = c[OX, q], c[OY, q]
                v[i, 0], v[i, 1] = c[OVX, q], c[OVY, q]
                remaining[i] = 0.0
                budget[i] = c[CLEAR, q] - c[TRAVEL, q]
            else:
                remaining[i] = c[H, q]
                budget[i] = -np.inf
                slow[n_slow] = i
                n_slow += 1
    return n_slow
