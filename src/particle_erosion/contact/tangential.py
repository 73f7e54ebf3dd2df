"""Tangential spring-dashpot closed from a target ``e_T`` (Eqs. 25-29).

The tangential contact is a critically damped spring-dashpot (``Omega_0t = psi_t``), so the
tangential displacement from the contact's onset is
``delta_t(t) = v_0t t exp(-psi_t t)`` (Eq. 25, with the sign of the exponent corrected) and the
tangential velocity ``v_t(t) = v_0t exp(-psi_t t) (1 - psi_t t)``. At the end of the contact,
``t = t_c``, the ratio of velocities is (Eq. 27)

    e_T = exp(-x) (1 - x),     x = psi_t t_c in [0, 1).

The inverse has the closed form ``x = 1 - W0(e e_T)`` with the principal branch of the Lambert W
function; the paper solves it by Newton-Raphson; the engine's contact onset by Halley's
iteration from a fitted start (:func:`damping_parameter_halley_scalar`, compiled), which agrees
with Lambert W to round-off. All three are provided. Then ``eta_t = 2 m psi_t`` (Eq. 28) and
``k_t = m psi_t^2`` (Eq. 29), :func:`tangential_from_root` (compiled, the engine's too).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike
from scipy.special import lambertw

NEWTON_TOLERANCE = 1e-15
"""Absolute tolerance on ``x`` for the Newton-Raphson solve (dimensionless)."""

NEWTON_MAX_ITERATIONS = 100
"""Iteration cap for the Newton-Raphson solve."""

HALLEY_ITERATIONS = 60
"""Cap on Halley's iterations for ``x`` (:func:`damping_parameter_halley_scalar`)."""

TANGENTIAL_GUESS = np.array([0.99055292, -2.34187659, 3.10559574, -2.73733758, 0.98700386])
"""Coefficients (ascending powers of ``e_t``) of a quartic within 0.01 of ``x = 1 - W0(e
e_t)`` on [0, 1]: the start of Halley's iteration."""


@njit(cache=True, error_model="numpy")
def damping_parameter_halley_scalar(e_t):
    """``x = 1 - W0(e e_T)``, the root of ``e^-x (1 - x) = e_T`` (Eq. 27), by Halley's
    iteration from a quartic fit of ``x(e_T)`` (within 0.01 on [0, 1]): three iterations
    instead of about six of Newton's from 0, to :data:`NEWTON_TOLERANCE`."""
    x = TANGENTIAL_GUESS[4]
    for k in range(3, -1, -1):
        x = x * e_t + TANGENTIAL_GUESS[k]
    for _ in range(HALLEY_ITERATIONS):
        ex = math.exp(-x)
        f = ex * (1.0 - x) - e_t
        fp = ex * (x - 2.0)
        step = 2.0 * f * fp / (2.0 * fp * fp - f * ex * (3.0 - x))
        x -= step
        if abs(step) <= NEWTON_TOLERANCE:
            break
    return x


@njit(cache=True, error_model="numpy")
def tangential_from_root(m, x, duration):
    """``(psi_t, k_t, eta_t)`` from the root ``x = psi_t t_c`` of Eq. (27), the effective
    mass ``m`` (kg) and the contact's duration ``t_c`` (s): ``x / t_c``, ``m psi_t^2``
    (Eq. 29), ``2 m psi_t`` (Eq. 28)."""
    psi_t = x / duration
    return psi_t, m * psi_t * psi_t, 2.0 * m * psi_t


def tangential_restitution(x: ArrayLike) -> np.ndarray:
    """``e_T = exp(-x) (1 - x)`` for ``x = psi_t t_c`` (Eq. 27)."""
    x = np.asarray(x, dtype=float)
    return np.exp(-x) * (1.0 - x)


def damping_parameter_lambertw(e_t: ArrayLike) -> np.ndarray:
    """Solve Eq. (27) for ``x = psi_t t_c`` exactly: ``x = 1 - W0(e * e_T)``.

    Parameters
    ----------
    e_t : array_like
        Target tangential restitution in (0, 1].
    """
    e_t = np.asarray(e_t, dtype=float)
    return 1.0 - np.real(lambertw(np.e * e_t, 0))


def damping_parameter_newton(
    e_t: ArrayLike,
    tol: float = NEWTON_TOLERANCE,
    max_iter: int = NEWTON_MAX_ITERATIONS,
) -> np.ndarray:
    """Solve Eq. (27) for ``x = psi_t t_c`` by Newton-Raphson, as the paper does.

    ``f(x) = exp(-x)(1 - x) - e_T`` is decreasing and convex on [0, 1), so Newton's iteration
    started from ``x = 0`` (where ``f >= 0``) increases monotonically to the root without
    overshooting.
    """
    e_t = np.asarray(e_t, dtype=float)
    x = np.zeros_like(e_t)
    for _ in range(max_iter):
        ex = np.exp(-x)
        f = ex * (1.0 - x) - e_t
        fp = ex * (x - 2.0)
        step = f / fp
        x = x - step
        if np.all(np.abs(step) <= tol):
            break
    return x


def damping_parameter_halley(e_t: ArrayLike) -> np.ndarray:
    """Solve Eq. (27) for ``x = psi_t t_c`` as the engine does:
    :func:`damping_parameter_halley_scalar` element by element."""
    x = np.vectorize(damping_parameter_halley_scalar, otypes=[float])(
        np.asarray(e_t, dtype=float))
    return x[()] if x.ndim == 0 else x


SOLVERS = {"lambertw": damping_parameter_lambertw, "newton": damping_parameter_newton,
           "halley": damping_parameter_halley}
"""Solvers of Eq. (27) by name."""


def tangential_constants(
    mass: ArrayLike, duration: ArrayLike, e_t: ArrayLike, solver: str = "lambertw"
):
    """Tangential constants of one contact.

    Parameters
    ----------
    mass : array_like
        Effective mass (kg).
    duration : array_like
        Contact duration ``t_c = pi / Omega_n`` (s), set by the normal contact.
    e_t : array_like
        Target tangential restitution, in (0, 1].
    solver : {'lambertw', 'newton', 'halley'}
        How Eq. (27) is inverted.

    Returns
    -------
    psi_t : ndarray
        Tangential damping rate (1/s), ``x / t_c``.
    k_t : ndarray
        Tangential spring constant (N/m), ``m psi_t^2`` (Eq. 29).
    eta_t : ndarray
        Tangential damping coefficient (kg/s), ``2 m psi_t`` (Eq. 28).
    """
    out = np.vectorize(tangential_from_root, otypes=[float, float, float])(
        np.asarray(mass, dtype=float), SOLVERS[solver](e_t), np.asarray(duration, dtype=float))
    return tuple(o[()] if o.ndim == 0 else o for o in out)
