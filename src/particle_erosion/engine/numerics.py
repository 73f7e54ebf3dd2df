"""Numerical helpers of the engine's kernels, no physics: the libm-free polynomials of the
vectorised flight (``exp``, ``ln``, ``phi2``, ``expm1``; accurate to a few units in the last
place over the ranges used, ``tests/test_kernels_flight.py``), the matrix exponential of the
two-contact pieces (scaling and squaring), linear interpolation, a small sort, and the
intrinsics (bit casts, prefetch) that LLVM has no Python spelling for.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

NO_REFCOUNT = {"_nrt": False}
"""Option of the helpers that only read and write arrays their caller holds, making and
returning none: compiled without Numba's reference counting (``_nrt``, the flag Numba's own
string helpers use), a call does not pay two atomic operations per array argument
(``benchmarks/README.md``, ``docs/ensemble.md``). ``advance`` is one of them: its
workspace comes from its caller (:func:`advance_workspace`), and so does that of the
two-contact helpers (``_pair_system``, ``_expm``). Only :func:`run_steps` and the workspace
makers allocate. Numba compiles a callee with its caller's option."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _interp(x, xp, fp):
    """``np.interp(x, xp, fp)`` for a scalar ``x`` and increasing ``xp``, with NumPy's
    arithmetic (``compiled_base.c``: the end values outside, ``fp[j]`` on a node, else
    ``slope (x - xp[j]) + fp[j]``), allocating nothing (Numba's makes a result array)."""
    n = xp.shape[0]
    if n == 1 or x != x:
        return fp[0] if n == 1 else x
    if x < xp[0]:
        return fp[0]
    if x > xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n  # the largest j with xp[j] <= x, as NumPy's binary search
    while lo < hi:
        mid = lo + (hi - lo) // 2
        if x >= xp[mid]:
            lo = mid + 1
        else:
            hi = mid
    j = lo - 1
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    y = slope * (x - xp[j]) + fp[j]
    if y != y:  # NumPy: try from the other end, then a flat interval's value
        y = slope * (x - xp[j + 1]) + fp[j + 1]
        if y != y and fp[j] == fp[j + 1]:
            y = fp[j]
    return y


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _expm(m, out, b, t, degree, norm_max, max_sq):
    """``out = exp(m)`` of one matrix, by scaling and squaring of a Taylor polynomial (``b``,
    ``t`` scratch)."""
    k = m.shape[0]
    norm = 0.0
    for i in range(k):
        row = 0.0
        for j in range(k):
            row += abs(m[i, j])
        if row > norm:
            norm = row
    s = 0
    if norm > norm_max:
        lg = math.log2(norm / norm_max)
        s = max_sq if lg > max_sq else int(math.ceil(lg))
    sc = 2.0**s
    for i in range(k):
        for j in range(k):
            b[i, j] = m[i, j] / sc
            out[i, j] = (1.0 if i == j else 0.0) + b[i, j] / degree
    for jj in range(degree - 1, 0, -1):
        _matmul(b, out, t)
        for i in range(k):
            for j in range(k):
                out[i, j] = (1.0 if i == j else 0.0) + t[i, j] / jj
    for _ in range(s):
        _matmul(out, out, t)
        for i in range(k):
            for j in range(k):
                out[i, j] = t[i, j]


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _matmul(p, q, out):
    k = p.shape[0]
    for i in range(k):
        for j in range(k):
            acc = 0.0
            for m in range(k):
                acc += p[i, m] * q[m, j]
            out[i, j] = acc

LN2_HI = 6.93147180369123816490e-01
LN2_LO = 1.90821492927058770002e-10
"""``ln 2`` split so that ``k * LN2_HI`` is exact for the exponents used (fdlibm)."""
INV_LN2 = 1.4426950408889634
SQRT2 = 1.4142135623730951
LN2 = 0.6931471805599453
EXP_MIN = -700.0
"""Below this the argument of :func:`exp_poly` is clamped (``e^-700`` ~ 1e-304)."""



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


@intrinsic
def _prefetch(typingctx, arr, i, offset):
    """Hint the CPU to bring the cache line at byte ``offset`` of row ``i`` of ``arr`` in
    (``llvm.prefetch``, for reading, kept in every cache level): no effect on results."""
    if not isinstance(arr, types.Array):
        return None
    sig = types.void(arr, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        stride = cgutils.unpack_tuple(builder, ary.strides, aryty.ndim)[0]
        base = builder.ptrtoint(ary.data, ir.IntType(64))
        addr = builder.add(base, builder.add(builder.mul(args[1], stride), args[2]))
        ptr_t = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = builder.module.declare_intrinsic(
            "llvm.prefetch", [ptr_t], ir.FunctionType(ir.VoidType(), [ptr_t, i32, i32, i32]))
        builder.call(fn, [builder.inttoptr(addr, ptr_t), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, inline="always", error_model="numpy")
def exp_poly(x):
    """``e^x`` for ``EXP_MIN <= x <= 700``: ``2^k e^r`` with ``|r| <= ln 2 / 2`` and the
    Taylor series of ``e^r`` to degree 13 (remainder below 1e-17), by Estrin's scheme (pairs,
    then powers ``r^2``, ``r^4``, ``r^8``: a chain of four multiply-adds instead of Horner's
    thirteen, so the vectorised loop waits less on each slot)."""
    x = max(x, EXP_MIN)
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    a0 = 1.0 + r
    a1 = 0.5 + r * (1.0 / 6.0)
    a2 = 1.0 / 24.0 + r * (1.0 / 120.0)
    a3 = 1.0 / 720.0 + r * (1.0 / 5040.0)
    a4 = 1.0 / 40320.0 + r * (1.0 / 362880.0)
    a5 = 1.0 / 3628800.0 + r * (1.0 / 39916800.0)
    a6 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0)
    b0 = a0 + r2 * a1
    b1 = a2 + r2 * a3
    b2 = a4 + r2 * a5
    p = (b0 + r4 * b1) + r8 * (b2 + r4 * a6)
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
def phi2_series(x):
    """``(x - 1 + e^-x) / x^2`` for ``0 <= x <= MAX_DRAG_EXPONENT``:
    ``sum (-x)^k / (k + 2)!`` to degree 15 (remainder below 1e-20 relative), by Estrin's
    scheme as :func:`exp_poly`."""
    x2 = x * x
    x4 = x2 * x2
    x8 = x4 * x4
    a0 = 0.5 - x * (1.0 / 6.0)
    a1 = 1.0 / 24.0 - x * (1.0 / 120.0)
    a2 = 1.0 / 720.0 - x * (1.0 / 5040.0)
    a3 = 1.0 / 40320.0 - x * (1.0 / 362880.0)
    a4 = 1.0 / 3628800.0 - x * (1.0 / 39916800.0)
    a5 = 1.0 / 479001600.0 - x * (1.0 / 6227020800.0)
    a6 = 1.0 / 87178291200.0 - x * (1.0 / 1307674368000.0)
    a7 = 1.0 / 20922789888000.0 - x * (1.0 / 355687428096000.0)
    b0 = a0 + x2 * a1
    b1 = a2 + x2 * a3
    b2 = a4 + x2 * a5
    b3 = a6 + x2 * a7
    return (b0 + x4 * b1) + x8 * (b2 + x4 * b3)


@njit(cache=True, inline="always", error_model="numpy")
def expm1_neg(x):
    """``e^-x - 1 = x (x phi2(x) - 1)`` for ``0 <= x <= MAX_DRAG_EXPONENT``, from
    :func:`phi2_series` (no cancellation: ``x phi2(x) <= x / 2 < 1``)."""
    return x * (x * phi2_series(x) - 1.0)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _sort_ints(a, n):
    """Sort ``a[:n]`` in place (insertion sort: a handful of slots per step)."""
    for k in range(1, n):
        key = a[k]
        j = k - 1
        while j >= 0 and a[j] > key:
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = key
