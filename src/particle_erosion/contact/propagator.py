"""Exact propagation of a contact's normal and tangential oscillators from any state.

Within a contact, with the contact normal frozen over an interval ``h``, the overlap ``y`` and
the tangential spring stretch ``w`` obey the linear equations (Eqs. 12-13 with drag at a rate
``r`` frozen at onset, which adds ``r/2`` to each damping rate)

    y'' + 2 psi y' + Omega_0^2 y = 0,         psi = psi_n + r/2,
    w'' + 2 a  w' + psi_t^2 w = 0,           a  = psi_t + r/2,

whose solutions from any ``(y0, y0')``, ``(w0, w0')`` are closed-form:

    y(t)  = exp(-psi t) [y0 cos(W t) + (y0' + psi y0) sin(W t) / W],   W = sqrt(Omega_0^2 - psi^2)
    w(t)  = exp(-a t)   [w0 C(t) + (w0' + a w0) S(t)],   C = cosh(g t), S = sinh(g t) / g,
                                                         g = sqrt(a^2 - psi_t^2)

(``S -> t`` as ``g -> 0``: the critically damped Eq. 25). The overlap returns to zero at
``t = (pi - phi) / W`` with ``phi = atan2(y0, (y0' + psi y0) / W)``; from the onset
(``y0 = 0``) that is ``pi / W``, the contact duration. On a flat wall, chaining these pieces is
exact for any ``h``; on a curved wall the normal is re-evaluated between pieces.

The two propagators are compiled scalar functions (:func:`normal_prop`, :func:`tangential_prop`),
which the engine's contact pieces (``engine.pieces``) call; :func:`normal_propagate` and
:func:`tangential_propagate` apply them over NumPy arrays (one entry per contact, broadcast).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SINHC_SERIES_LIMIT = 1e-4
"""Below this ``g t`` the ratio ``sinh(g t) / g`` is evaluated by its series."""


@njit(cache=True, error_model="numpy")
def normal_prop(t, y0, yd0, psi, om):
    """Overlap and its rate after ``t`` from ``(y0, yd0)``, damping rate ``psi`` and damped
    frequency ``om`` (:func:`normal_propagate`, one contact)."""
    dec = math.exp(-psi * t)
    c, s = math.cos(om * t), math.sin(om * t)
    b = (yd0 + psi * y0) / om
    return dec * (y0 * c + b * s), dec * (yd0 * c - (om * y0 + psi * b) * s)


@njit(cache=True, error_model="numpy")
def tangential_prop(t, w0, wd0, a, psi_t):
    """Tangential stretch and rate after ``t`` from ``(w0, wd0)`` (:func:`tangential_propagate`,
    one contact): ``cosh(g t)`` and ``sinh(g t) / g`` by their series below
    :data:`SINHC_SERIES_LIMIT`, else from one ``expm1`` (``e^gt = 1 + em``), to a few ulp."""
    g = math.sqrt(max(a * a - psi_t * psi_t, 0.0))
    gt = g * t
    if gt < SINHC_SERIES_LIMIT:
        ch = 1.0 + 0.5 * gt * gt
        sh = t * (1.0 + gt * gt / 6.0)
    else:
        em = math.expm1(gt)
        half = 0.5 / (1.0 + em)
        ch = 1.0 + em * em * half
        sh = em * (em + 2.0) * half / g
    dec = math.exp(-a * t)
    return dec * (w0 * ch + (wd0 + a * w0) * sh), dec * (wd0 * ch - (psi_t * psi_t * w0
                                                                     + a * wd0) * sh)


@njit(cache=True, error_model="numpy")
def normal_exit_phase(y0, yd0, psi, om):
    """``(phi, t_exit)`` of the normal oscillator's state ``(y0, yd0)``: its phase
    ``phi = atan2(y0, (yd0 + psi y0) / om)`` and the time ``(pi - phi) / om`` at which the
    overlap next returns to zero (:func:`normal_exit_time`)."""
    phi = math.atan2(y0, (yd0 + psi * y0) / om)
    return phi, (math.pi - phi) / om


@njit(cache=True, error_model="numpy")
def drag_damping(psi_n, omega_n, rate):
    """``(psi, W^2)`` of the normal oscillator with the drag rate ``rate`` frozen at onset:
    ``psi = psi_n + r/2`` and ``W^2 = Omega_n^2 + psi_n^2 - psi^2`` (:func:`damped_frequency`;
    not positive where drag over-damps the contact)."""
    psi = psi_n + 0.5 * rate
    return psi, omega_n * omega_n + psi_n * psi_n - psi * psi


def _pair(fn, *args):
    """``fn`` (a compiled scalar of two results) over broadcast arrays."""
    out = np.vectorize(fn, otypes=[float, float])(*(np.asarray(a, dtype=float) for a in args))
    return tuple(o[()] if o.ndim == 0 else o for o in out)


def normal_propagate(t, y0, yd0, psi, omega):
    """Overlap and its rate after ``t`` from ``(y0, yd0)`` (under-damped oscillator).

    Parameters
    ----------
    t : array_like
        Elapsed time (s).
    y0, yd0 : array_like
        Overlap (m) and its rate (m/s, positive while the overlap grows).
    psi, omega : array_like
        Damping rate (1/s) and damped frequency (rad/s).
    """
    return _pair(normal_prop, t, y0, yd0, psi, omega)


def normal_exit_time(y0, yd0, psi, omega):
    """Time (s) from state ``(y0 >= 0, yd0)`` at which the overlap next returns to zero."""
    return _pair(normal_exit_phase, y0, yd0, psi, omega)[1]


def tangential_propagate(t, w0, wd0, a, psi_t):
    """Tangential stretch and rate after ``t`` from ``(w0, wd0)``.

    ``a`` is the damping rate (``psi_t`` plus half the drag rate), ``psi_t`` the spring's
    natural frequency (``k_t = m psi_t^2``, Eq. 29).
    """
    return _pair(tangential_prop, t, w0, wd0, a, psi_t)


def damped_frequency(omega_n, psi_n, drag_rate):
    """``W = sqrt(Omega_0n^2 - (psi_n + r/2)^2)`` from the drag-free ``Omega_n``, ``psi_n``.

    NaN where drag over-damps the contact (``W^2 <= 0``).
    """
    _, w2 = _pair(drag_damping, psi_n, omega_n, drag_rate)
    return np.where(w2 > 0.0, np.sqrt(np.maximum(w2, 0.0)), np.nan)
