"""Grant & Tabakoff (1975) erosion correlation, Eqs. (43)-(45) and Section VI.

Eroded mass per unit mass of impacting particles, with the impact speed ``V`` in ft/s:

    eps = K1 f(beta) V^2 cos^2(beta) (1 - R_T^2) + K3 (V sin beta)^4,
    R_T = 1 - 0.0016 V sin(beta).

Two forms of the angle function ``f`` are in use (``shared/PAPER_NOTES.md``):

``paper``     as printed in the paper, Eq. (44): ``f = (1 + CK K12 sin(2 beta_0))^2`` with
              ``CK = 1`` for ``beta <= 2 rad``. It reproduces the paper's Table 5.
``original``  Grant & Tabakoff's: ``f = (1 + CK K12 sin(beta pi / (2 beta_0)))^2`` with
              ``CK = 1`` for ``beta <= 2 beta_0``, else 0.

Inside, speeds are m/s and masses kg; the constants below are the published ones in mg of
target per kg of particles, converted once here.

Range. ``R_T`` is a restitution ratio only for ``V sin(beta) <= 625 ft/s`` (190.5 m/s,
:data:`MAX_NORMAL_SPEED`); beyond, the fit gives ``R_T < 0``. Only the tangential term holds
``R_T``: the normal term ``K3 (V sin beta)^4`` is valid at any normal speed, and a normal impact
(``beta = pi/2``) has no tangential term, so it has an erosion at any speed. The strict
functions (:func:`tangential_restitution_ratio`, :func:`grant_tabakoff_erosion`) refuse an
oblique impact beyond the range (:class:`~particle_erosion.errors.InputError`); a run's table of
many impacts uses :func:`grant_tabakoff_erosion_split`, which keeps the normal term, leaves the
tangential one out (0) and flags those impacts, so that no impact's erosion is NaN and none is
lost without being counted.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from particle_erosion.errors import InputError
from particle_erosion.units import FEET_PER_METRE, MG_PER_KG

K1_MG_PER_KG = 3.67e-3
"""K1, mg of target per kg of particles per (ft/s)^2 (Grant & Tabakoff 1975; the paper's
3.67e-3, equal to 3.67e-6 mg/g)."""

K12 = 0.585
"""K12, dimensionless (Grant & Tabakoff 1975)."""

K3_MG_PER_KG = 6.0e-9
"""K3, mg of target per kg of particles per (ft/s)^4 (Grant & Tabakoff 1975)."""

RT_COEFF_S_PER_FT = 0.0016
"""Coefficient of ``R_T = 1 - 0.0016 V sin(beta)``, s/ft (Eq. 45, speed in ft/s)."""

BETA0 = np.radians(20.0)
"""Angle of maximum erosion for 2024 aluminium, ``beta_0 = 20 deg`` (rad)."""

PAPER_CK_LIMIT = 2.0
"""The paper's ``CK = 1`` for ``beta_1 <= 2`` rad (Eq. 44)."""

K1 = K1_MG_PER_KG / MG_PER_KG
"""K1 in kg/kg per (ft/s)^2."""

K3 = K3_MG_PER_KG / MG_PER_KG
"""K3 in kg/kg per (ft/s)^4."""

EROSION_FORMS = ("paper", "original")
"""Names of the two forms of the angle function."""


def angle_function(beta: ArrayLike, form: str = "paper") -> np.ndarray:
    """``f(beta)`` of Eq. (44) (``form='paper'``) or Grant & Tabakoff's original.

    Parameters
    ----------
    beta : array_like
        Impact angle (rad).
    form : {'paper', 'original'}
    """
    b = np.asarray(beta, dtype=float)
    if form == "paper":
        ck = (b <= PAPER_CK_LIMIT).astype(float)
        return (1.0 + ck * K12 * np.sin(2.0 * BETA0)) ** 2
    if form == "original":
        ck = (b <= 2.0 * BETA0).astype(float)
        return (1.0 + ck * K12 * np.sin(b * (np.pi / 2.0) / BETA0)) ** 2
    raise ValueError(f"form: {form!r} is not one of {EROSION_FORMS}")


MAX_NORMAL_SPEED = 1.0 / (RT_COEFF_S_PER_FT * FEET_PER_METRE)
"""Largest normal impact speed (m/s) for which ``R_T >= 0``: 625 ft/s = 190.5 m/s. Above it
the fit of Eq. (45) leaves its meaning (a restitution ratio in [0, 1]) and, past twice that,
gives a negative tangential term; the tangential term is refused (or, for a run's table, left
out and flagged) rather than clamped. The normal term holds beyond it."""


RT_ROUNDOFF = 1e-12
"""Round-off allowed below ``R_T = 0`` at the edge of the range (dimensionless)."""


def _rt(speed: ArrayLike, beta: ArrayLike) -> np.ndarray:
    """``R_T = 1 - 0.0016 V sin(beta)`` (Eq. 45, ``V`` in ft/s) unchecked; ``speed`` in m/s."""
    v_ft = np.asarray(speed, dtype=float) * FEET_PER_METRE
    return 1.0 - RT_COEFF_S_PER_FT * v_ft * np.sin(beta)


def tangential_in_range(speed: ArrayLike, beta: ArrayLike) -> np.ndarray:
    """True where Eq. 45's ``R_T`` is ``>= 0`` to round-off (:data:`RT_ROUNDOFF`), i.e. the
    normal speed is at most :data:`MAX_NORMAL_SPEED`: the tangential term's range. The one
    test of the range, for the strict functions and for a run's table alike."""
    return _rt(speed, beta) >= -RT_ROUNDOFF


def tangential_restitution_ratio(speed: ArrayLike, beta: ArrayLike) -> np.ndarray:
    """``R_T = 1 - 0.0016 V sin(beta)`` with ``V`` in ft/s (Eq. 45); ``speed`` in m/s.

    Raises
    ------
    InputError
        Where the normal speed exceeds :data:`MAX_NORMAL_SPEED` (``R_T < 0``).
    """
    rt = _rt(speed, beta)
    if np.any(rt < -RT_ROUNDOFF):
        vn = np.max(np.asarray(speed, dtype=float) * np.sin(beta))
        raise InputError("normal impact speed (m/s)", float(vn),
                         f"Grant & Tabakoff's correlation holds for V sin(beta) <= "
                         f"{MAX_NORMAL_SPEED:.1f} m/s "
                         "(R_T = 1 - 0.0016 V sin(beta) >= 0, V in ft/s)")
    return rt


def normal_erosion_per_mass(speed: ArrayLike, beta: ArrayLike) -> np.ndarray:
    """``K3 (V sin beta)^4``: erosion of the normal component, kg of target per kg of
    particles (``speed`` in m/s, ``beta`` in rad)."""
    v_ft = np.asarray(speed, dtype=float) * FEET_PER_METRE
    return K3 * (v_ft * np.sin(beta)) ** 4


NORMAL_IMPACT_ANGLE = np.pi / 2.0
"""Impact angle of a normal impact (rad): no tangential velocity, no tangential term."""


def tangential_erosion_per_mass(speed: ArrayLike, beta: ArrayLike,
                                form: str = "paper") -> np.ndarray:
    """``K1 f(beta) V^2 cos^2(beta) (1 - R_T^2)``: erosion of the tangential component, kg/kg;
    0 for a normal impact (``beta >= pi/2``, where ``cos`` is round-off), at any speed."""
    b = np.asarray(beta, dtype=float)
    oblique = b < NORMAL_IMPACT_ANGLE
    s = np.where(oblique, np.asarray(speed, dtype=float), 0.0)
    v_ft = s * FEET_PER_METRE
    rt = tangential_restitution_ratio(s, b)
    return np.where(oblique, K1 * angle_function(b, form) * (v_ft * np.cos(b)) ** 2
                    * (1.0 - rt**2), 0.0)


def tangential_left_out(speed: ArrayLike, beta: ArrayLike) -> np.ndarray:
    """True for the oblique impacts beyond the correlation's range (normal speed above
    :data:`MAX_NORMAL_SPEED`, ``R_T < 0``), whose tangential term has no value."""
    b = np.asarray(beta, dtype=float)
    return (b < NORMAL_IMPACT_ANGLE) & ~tangential_in_range(speed, b)


def grant_tabakoff_erosion_split(mass: ArrayLike, speed: ArrayLike, beta: ArrayLike,
                                 form: str = "paper") -> tuple[np.ndarray, np.ndarray]:
    """Eroded mass (kg) of many impacts, each finite: the normal term at any speed, the
    tangential one where it is in range (:func:`tangential_left_out`: left out, 0).

    Returns
    -------
    erosion : ndarray
        kg per particle of ``mass``.
    left_out : ndarray of bool
        The impacts whose tangential term was left out.
    """
    left_out = tangential_left_out(speed, beta)
    s = np.where(left_out, 0.0, np.asarray(speed, dtype=float))
    eps = (tangential_erosion_per_mass(s, beta, form)
           + normal_erosion_per_mass(speed, beta))
    return np.asarray(mass, dtype=float) * eps, left_out


def erosion_per_mass(speed: ArrayLike, beta: ArrayLike, form: str = "paper") -> np.ndarray:
    """Grant & Tabakoff erosion, kg of target per kg of particles."""
    return tangential_erosion_per_mass(speed, beta, form) + normal_erosion_per_mass(speed, beta)


def grant_tabakoff_erosion(mass: ArrayLike, speed: ArrayLike, beta: ArrayLike,
                           form: str = "paper") -> np.ndarray:
    """Eroded mass (kg) by one particle of ``mass`` (kg) at ``speed`` (m/s), angle ``beta``
    (rad)."""
    return np.asarray(mass, dtype=float) * erosion_per_mass(speed, beta, form)
