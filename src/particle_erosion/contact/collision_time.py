"""Collision time from a limit on the maximum overlap (Section VIII, Eqs. 47-54).

The overlap of the normal contact, Eq. (30), is ``delta_n(t) = v_0n / Omega_n exp(-psi_n t)
sin(Omega_n t)``; its maximum is at ``t_max = atan(Omega_n / psi_n) / Omega_n`` (Eq. 49).
Choosing the collision-time parameter so that this maximum equals a given overlap gives Eq. (53)
for the MP closure; its elastic limit is Eq. (54), ``t_col = pi delta_max / v_0n``, which the
paper uses with ``delta_max = 0.1 d_p``.

The laws the engine's contact onset also uses are compiled scalar functions
(:func:`collision_time`, :func:`stiffness_factor`), which the NumPy functions here apply
element by element.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from particle_erosion.contact.closures import CLOSURE_CODES, CLOSURE_MP

OVERLAP_RULE_CODES = {"elastic": 0, "general": 1}
"""The overlap rules' integer codes in :func:`collision_time` and the engine's kernels."""

OVERLAP_RULE_GENERAL = OVERLAP_RULE_CODES["general"]
"""Code of the general rule, Eq. (53) (any other code is the elastic Eq. 54)."""


@njit(cache=True, error_model="numpy")
def collision_time(rule, closure, lg, overlap_frac, d, v0n, t_col_fixed):
    """The closure's collision-time parameter (s) of an impact at normal speed ``v0n`` (m/s)
    with ``lg = ln e_N``, for a particle of diameter ``d`` (m) and the overlap limit
    ``overlap_frac d``: ``t_col_fixed`` where it is positive, else Eq. (54) (``rule`` 0,
    ``pi delta_max / v_0n``) or Eq. (53) (``rule`` :data:`OVERLAP_RULE_GENERAL`, reaching
    ``delta_max`` exactly for closure code ``closure``, :func:`collision_time_for_overlap`)."""
    if t_col_fixed > 0.0:
        return t_col_fixed
    if rule == OVERLAP_RULE_GENERAL:
        theta = math.atan2(math.pi, -lg)
        shape = math.exp(lg * theta / math.pi) * math.sin(theta)
        delta = overlap_frac * d
        if closure == CLOSURE_MP:
            return delta * math.pi**3 / (v0n * (math.pi * math.pi + lg * lg)) / shape
        return delta * math.pi / v0n / shape
    return math.pi * overlap_frac * d / v0n


@njit(cache=True, error_model="numpy")
def stiffness_factor(e_n, vt2, curvature, stiffness_overlap):
    """``lambda = (1 + sqrt(1 + 4 b)) / 2``, ``b = (1 + e_N) v_t^2 kappa / (k_n / m
    delta_max)``, of :func:`curvature_stiffness_factor` from ``vt2 = v_t^2`` (m^2/s^2), the
    curvature ``kappa`` (1/m) and ``stiffness_overlap = k_n / m delta_max`` (m/s^2)."""
    b = (1.0 + e_n) * vt2 * curvature / stiffness_overlap
    return 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * b))

DEFAULT_MAX_OVERLAP_FRACTION = 0.1
"""Maximum overlap as a fraction of the particle diameter chosen by the paper (Section VIII)."""


def collision_time_elastic(max_overlap: ArrayLike, v0n: ArrayLike) -> np.ndarray:
    """Eq. (54): ``t_col = pi delta_max / v_0n``, the elastic collision time (s).

    Parameters
    ----------
    max_overlap : array_like
        Allowed maximum overlap (m).
    v0n : array_like
        Normal impact speed (m/s), > 0.
    """
    return _scalar_or_array(np.vectorize(
        lambda delta, v: collision_time(0, 0, 0.0, delta, 1.0, v, 0.0), otypes=[float])(
        np.asarray(max_overlap, dtype=float), np.asarray(v0n, dtype=float)))


def _scalar_or_array(a: np.ndarray):
    """A 0-d result as a NumPy scalar (as NumPy's arithmetic gives), else the array."""
    return a[()] if a.ndim == 0 else a


def collision_time_for_overlap(
    max_overlap: ArrayLike, v0n: ArrayLike, e_n: ArrayLike, closure: str = "mp"
) -> np.ndarray:
    """Collision-time parameter whose contact reaches exactly ``max_overlap`` (s).

    For ``closure='mp'`` this is Eq. (53) and returns ``t_col,min``; for ``'cd'`` the same
    derivation with Eqs. (16) and (18) gives ``t_col = pi delta / v_0n * exp(-ln(e) theta / pi) /
    sin(theta)``. Both reduce to Eq. (54) for ``e_N = 1``.
    """
    if closure not in CLOSURE_CODES:
        raise ValueError(f"closure: {closure!r} is not one of ['cd', 'mp']")
    code = CLOSURE_CODES[closure]
    return _scalar_or_array(np.vectorize(
        lambda delta, v, lg: collision_time(OVERLAP_RULE_GENERAL, code, lg, delta, 1.0, v, 0.0),
        otypes=[float])(np.asarray(max_overlap, dtype=float), np.asarray(v0n, dtype=float),
                        np.log(np.asarray(e_n, dtype=float))))


def time_of_max_overlap(psi_n: ArrayLike, omega_n: ArrayLike) -> np.ndarray:
    """Eq. (49): ``t_max = atan(Omega_n / psi_n) / Omega_n`` (s); ``pi / (2 Omega_n)`` if
    ``psi_n = 0``."""
    omega = np.asarray(omega_n, dtype=float)
    return np.arctan2(omega, np.asarray(psi_n, dtype=float)) / omega


def max_overlap(v0n: ArrayLike, psi_n: ArrayLike, omega_n: ArrayLike) -> np.ndarray:
    """Maximum overlap of the contact, Eq. (30) at Eq. (49) (m)."""
    t = time_of_max_overlap(psi_n, omega_n)
    psi = np.asarray(psi_n, dtype=float)
    omega = np.asarray(omega_n, dtype=float)
    return np.asarray(v0n, dtype=float) / omega * np.exp(-psi * t) * np.sin(omega * t)


def curvature_stiffness_factor(
    max_overlap: ArrayLike, k_n_per_mass: ArrayLike, e_n: ArrayLike, v0t: ArrayLike,
    curvature: ArrayLike,
) -> np.ndarray:
    """Factor ``lambda >= 1`` by which a contact's rates are raised on a concave wall (1).

    On a wall curving towards the particle, the centre of a particle sliding along it at
    tangential speed ``v_t`` must follow a path of curvature ``kappa``: the wall has to supply
    the centripetal force ``m v_t^2 kappa``, a load that appears at the contact's onset and
    lasts while it slides. The spring of the impact closure (``k_n``, from the normal speed
    alone) may be far too soft for it (``docs/concave_contacts.md``). The largest overlap is
    bounded by the sum of two peaks of the linear spring-dashpot: the impact's, at most
    ``max_overlap`` (the overlap rule's limit), and the overshoot of a step load,
    ``(1 + e_N) m v_t^2 kappa / k_n`` (a damped oscillator overshoots its static deflection by
    ``e_N``). Raising the stiffness ``k_n -> lambda^2 k_n`` and the dampings
    ``eta -> lambda eta`` (so the damping ratios, and with them ``e_N`` and ``e_T``, are kept)
    divides the first by ``lambda`` and the second by ``lambda^2``; the least ``lambda`` that
    keeps the sum at ``max_overlap`` is

        lambda = (1 + sqrt(1 + 4 b)) / 2,   b = (1 + e_N) v_t^2 kappa / (k_n / m max_overlap).

    Parameters
    ----------
    max_overlap : array_like
        The overlap limit ``delta_max`` (m).
    k_n_per_mass : array_like
        The impact closure's ``k_n / m`` (1/s^2).
    e_n : array_like
        Target normal restitution of the impact.
    v0t : array_like
        Tangential speed at onset (m/s).
    curvature : array_like
        Curvature of the centre's path along the wall (1/m; 0 on a flat or convex wall).

    Returns
    -------
    ndarray
        ``lambda``: the collision time is divided by it, the stiffnesses multiplied by its
        square and the dashpots by it (1 on a flat wall).
    """
    v = np.asarray(v0t, dtype=float)
    return _scalar_or_array(np.vectorize(stiffness_factor, otypes=[float])(
        np.asarray(e_n, dtype=float), v * v, np.asarray(curvature, dtype=float),
        np.asarray(k_n_per_mass, dtype=float) * np.asarray(max_overlap, dtype=float)))


CONCAVE_RADIUS_FLOOR = 0.5
"""Least radius of a concave centre path, in particle radii (1): on a bend of radius ``R``
the centre of a particle of radius ``r`` follows ``R - r``; below ``R = 1.5 r`` the particle
spans the bend like a corner (two contacts) and the curvature is taken as ``1 / (0.5 r)``."""


def concave_path_curvature(wall_radius: ArrayLike, radius: ArrayLike) -> np.ndarray:
    """Curvature (1/m) of the centre's path inside a concave bend of radius ``wall_radius``
    (m) for a particle of ``radius`` (m): ``1 / max(R - r, CONCAVE_RADIUS_FLOOR r)``."""
    wall = np.asarray(wall_radius, dtype=float)
    r = np.asarray(radius, dtype=float)
    return 1.0 / np.maximum(wall - r, CONCAVE_RADIUS_FLOOR * r)
