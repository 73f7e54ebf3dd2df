"""Normal spring-dashpot closures: constants ``k_n``, ``eta_n`` from a target ``e_N``.

The normal force is the linear spring-dashpot of Eq. (12),
``F_n = -k_n delta_n n - eta_n v_n``. Its free solution during contact is the under-damped
oscillator of Eqs. (30)-(33): ``psi_n = eta_n / (2 m)``, ``Omega_0n = sqrt(k_n / m)``,
``Omega_n = sqrt(Omega_0n^2 - psi_n^2)``. The overlap returns to zero at
``t_c = pi / Omega_n`` and the normal restitution is ``e_N = exp(-psi_n pi / Omega_n)``.

Two closures choose ``k_n`` and ``eta_n`` so that the continuous problem recovers ``e_N``:

* ``cd`` (Capecelatro & Desjardins 2013): Eq. (16) for ``k_n`` and Eq. (18) for ``eta_n``,
  with the collision time ``t_col`` as parameter; the contact lasts exactly ``t_col``.
* ``mp`` (Miranda & Palmore): Eq. (24) for ``k_n`` and Eq. (18) for ``eta_n``, with the elastic
  collision time ``t_col,min`` as parameter; the contact lasts
  ``t_col,min (1 + (ln e_N / pi)^2)`` (Eq. 52; Eq. 23's square root is a printing slip, see
  ``shared/PAPER_NOTES.md``).

For a wall the effective mass is the particle mass, ``m_ab = m_p`` (Eq. 17 with ``m_b -> inf``).

Each law is one compiled scalar function (:func:`normal_closure`, :func:`oscillator_rates`),
which the engine's contact onset (``engine.onset``) calls; the NumPy functions below apply them
element by element, accept arrays and broadcast.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

PI2 = np.pi**2

CLOSURE_CODES = {"cd": 0, "mp": 1}
"""The closures' integer codes in the compiled laws and the engine's kernels."""

CLOSURE_MP = CLOSURE_CODES["mp"]
"""Code of the MP closure (any other code is CD)."""


@njit(cache=True, error_model="numpy")
def normal_closure(closure, m, t_col, lg):
    """``(k_n, eta_n, duration)`` of closure code ``closure`` (:data:`CLOSURE_CODES`) for the
    effective mass ``m`` (kg), collision-time parameter ``t_col`` (s) and ``lg = ln e_N``:
    CD, Eqs. (16) and (18), lasting ``t_col``; MP, Eqs. (24) and (18), lasting
    ``t_col (1 + (ln e_N / pi)^2)`` (Eq. 52)."""
    pi2 = math.pi * math.pi
    if closure == CLOSURE_MP:
        k_n = m * pi2 / t_col**2 * (pi2 / (pi2 + lg * lg))
        duration = t_col * (1.0 + lg * lg / pi2)
    else:
        k_n = m / t_col**2 * (pi2 + lg * lg)
        duration = t_col
    eta_n = -2.0 * lg * math.sqrt(m * k_n) / math.sqrt(pi2 + lg * lg)
    return k_n, eta_n, duration


@njit(cache=True, error_model="numpy")
def oscillator_rates(m, k_n, eta_n):
    """``(psi_n, Omega_n)`` of the normal contact: ``eta_n / (2 m)`` (Eq. 31) and
    ``sqrt(k_n / m - psi_n^2)`` (Eqs. 32-33)."""
    psi_n = eta_n / (2.0 * m)
    return psi_n, math.sqrt(k_n / m - psi_n * psi_n)


def _closure_arrays(closure: int, mass, t_col, e_n):
    """:func:`normal_closure` over broadcast arrays: ``(k_n, eta_n, duration)``."""
    m, t, lg = np.broadcast_arrays(np.asarray(mass, dtype=float),
                                   np.asarray(t_col, dtype=float), _log_e(e_n))
    out = np.vectorize(lambda a, b, c: normal_closure(closure, a, b, c),
                       otypes=[float, float, float])(m, t, lg)
    return tuple(o[()] if o.ndim == 0 else o for o in out)


def _log_e(e_n: ArrayLike) -> np.ndarray:
    """``ln(e_N)``; 0 for ``e_N = 1``."""
    return np.log(np.asarray(e_n, dtype=float))


def cd_normal_constants(mass: ArrayLike, t_col: ArrayLike, e_n: ArrayLike):
    """CD closure, Eqs. (16) and (18).

    Parameters
    ----------
    mass : array_like
        Effective mass ``m_ab`` (kg); the particle mass for a wall.
    t_col : array_like
        Collision time (s): the duration of the contact.
    e_n : array_like
        Target normal restitution, in (0, 1].

    Returns
    -------
    k_n : ndarray
        Normal spring constant (N/m), ``m (pi^2 + ln(e_N)^2) / t_col^2`` (Eq. 16).
    eta_n : ndarray
        Normal damping coefficient (kg/s), ``-2 ln(e_N) sqrt(m k_n) / sqrt(pi^2 + ln(e_N)^2)``
        (Eq. 18).
    """
    k_n, eta_n, _ = _closure_arrays(CLOSURE_CODES["cd"], mass, t_col, e_n)
    return k_n, eta_n


def mp_normal_constants(mass: ArrayLike, t_col_min: ArrayLike, e_n: ArrayLike):
    """MP closure, Eqs. (24) and (18).

    Parameters
    ----------
    mass : array_like
        Effective mass ``m_ab`` (kg).
    t_col_min : array_like
        Elastic (minimum) collision time ``t_col,min`` (s), Eq. (20).
    e_n : array_like
        Target normal restitution, in (0, 1].

    Returns
    -------
    k_n : ndarray
        ``m pi^2 / t_col,min^2 * pi^2 / (pi^2 + ln(e_N)^2)`` (Eq. 24), N/m.
    eta_n : ndarray
        Eq. (18) with this ``k_n``, kg/s.
    """
    k_n, eta_n, _ = _closure_arrays(CLOSURE_MP, mass, t_col_min, e_n)
    return k_n, eta_n


CLOSURES: dict[str, Callable] = {"cd": cd_normal_constants, "mp": mp_normal_constants}
"""Normal closures by name."""


def normal_constants(closure: str, mass: ArrayLike, t_col: ArrayLike, e_n: ArrayLike):
    """Return ``(k_n, eta_n)`` for the closure named ``closure`` (``'cd'`` or ``'mp'``)."""
    try:
        fn = CLOSURES[closure]
    except KeyError:
        raise ValueError(f"closure: {closure!r} is not one of {sorted(CLOSURES)}") from None
    return fn(mass, t_col, e_n)


def oscillator(mass: ArrayLike, k_n: ArrayLike, eta_n: ArrayLike):
    """Damping rate and frequencies of the normal contact, Eqs. (31)-(33).

    Returns
    -------
    psi_n : ndarray
        ``eta_n / (2 m)`` (1/s), Eq. (31).
    omega_0n : ndarray
        ``sqrt(k_n / m)`` (rad/s), Eq. (32).
    omega_n : ndarray
        ``sqrt(omega_0n^2 - psi_n^2)`` (rad/s), Eq. (33). Both closures are under-damped for
        every ``e_N`` in (0, 1].
    """
    m = np.asarray(mass, dtype=float)
    psi, omega = np.vectorize(oscillator_rates, otypes=[float, float])(m, k_n, eta_n)
    omega0 = np.sqrt(np.asarray(k_n, dtype=float) / m)
    return psi[()] if psi.ndim == 0 else psi, omega0, omega[()] if omega.ndim == 0 else omega


def contact_duration(closure: str, t_col: ArrayLike, e_n: ArrayLike) -> np.ndarray:
    """Duration ``t_c = pi / Omega_n`` of a contact, in closed form.

    ``cd``: ``t_c = t_col``. ``mp``: ``t_c = t_col,min (1 + (ln e_N / pi)^2)`` (from Eq. 52).
    """
    if closure not in CLOSURE_CODES:
        raise ValueError(f"closure: {closure!r} is not one of {sorted(CLOSURES)}")
    return _closure_arrays(CLOSURE_CODES[closure], 1.0, t_col, e_n)[2]


def restitution_of(mass: ArrayLike, k_n: ArrayLike, eta_n: ArrayLike) -> np.ndarray:
    """Normal restitution of the continuous linear spring-dashpot, ``exp(-psi_n pi / Omega_n)``."""
    psi, _, omega = oscillator(mass, k_n, eta_n)
    return np.exp(-psi * np.pi / omega)
