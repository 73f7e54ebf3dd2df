"""The paper's work-based erosion model (Section VI, Eqs. 36-46).

Eroded mass is proportional to the work the contact forces do on the surface,

    eps = C_n W_n + C_t W_t                                           (Eq. 36)

with the correlation factors closed so that the analytic works reproduce Grant & Tabakoff's
correlation at the impact's speed, angle and target restitution:

    C_n = eps_n,exp / W_n = 2 K3 3.28084^4 v_0n^2 / (1 - e_N^2)        (Eq. 40; Eq. 41 as printed
                                                                       drops a 3.28084^2)
    C_t = eps_t,exp / W_t = 2 K1 f(beta) (1 - R_T^2) 3.28084^2 / (1 - e_T^2)   (Eq. 43)

(per unit particle mass, so that with ``W = 1/2 m v^2 (1 - e^2)`` the particle mass cancels).
The simulated works ``W_n``, ``W_t`` come from the integrator, so ``eps`` differs from the
correlation exactly by the integrator's error in the work.

Every impact's erosion is finite; the two edges of the closure are decided as follows.

``e = 1`` (a target with no dissipation)
    The analytic work is zero and the closure ``eps_exp / W_analytic`` is 0/0; the simulated
    work is then round-off. The model takes the closure's limit: ``C W`` equals ``eps_exp``
    whenever the simulated work equals the analytic one, so that component is the
    correlation's own, ``m K3 (3.28084 V_n)^4`` (normal) or ``m K1 f (3.28084 V cos beta)^2
    (1 - R_T^2)`` (tangential). Nothing is flagged: the value is the model's.
normal speed above :data:`~particle_erosion.erosion.grant_tabakoff.MAX_NORMAL_SPEED` (190.5 m/s)
    The normal term ``K3 V_n^4`` has no ``R_T`` and stays valid, so ``C_n W_n`` is kept. The
    tangential closure needs ``1 - R_T^2`` with ``R_T = 1 - 0.0016 V_n < 0``, outside the fit:
    the tangential component is left out (0) and the impact is flagged (``tangential_left_out``
    of :func:`work_erosion_columns`; a run counts it in its summary's warnings). A normal
    impact (no tangential velocity) loses nothing and is not flagged.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from particle_erosion.erosion.grant_tabakoff import (
    K1,
    K3,
    angle_function,
    tangential_erosion_per_mass,
    tangential_in_range,
    tangential_restitution_ratio,
)
from particle_erosion.events import ImpactEvent
from particle_erosion.units import FEET_PER_METRE


def normal_correlation_factor(v0n: ArrayLike, e_n: ArrayLike) -> np.ndarray:
    """``C_n`` (kg of target per J) for normal speed ``v0n`` (m/s) and target ``e_N``.

    Eq. (40) from the definition: ``2 K3 3.28084^4 v_0n^2 / (1 - e_N^2)``, with K3 in kg/kg per
    (ft/s)^4. Infinite for ``e_N = 1``.
    """
    v = np.asarray(v0n, dtype=float)
    with np.errstate(divide="ignore"):
        return 2.0 * K3 * FEET_PER_METRE**4 * v**2 / (1.0 - np.asarray(e_n, dtype=float) ** 2)


def tangential_correlation_factor(impact_speed: ArrayLike, beta: ArrayLike, e_t: ArrayLike,
                                  form: str = "paper") -> np.ndarray:
    """``C_t`` (kg of target per J), Eq. (43), with ``R_T`` of Eq. (45) at the impact."""
    rt = tangential_restitution_ratio(impact_speed, beta)
    with np.errstate(divide="ignore"):
        return (2.0 * K1 * angle_function(beta, form) * (1.0 - rt**2) * FEET_PER_METRE**2
                / (1.0 - np.asarray(e_t, dtype=float) ** 2))


def work_erosion_columns(v0n: ArrayLike, speed: ArrayLike, beta: ArrayLike,
                         tangential: ArrayLike, work_n: ArrayLike, work_t: ArrayLike,
                         e_n_target: ArrayLike, e_t_target: ArrayLike, mass: ArrayLike,
                         form: str = "paper") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eroded mass (kg per particle) of the work model for a set of impacts, Eq. (36).

    Parameters
    ----------
    v0n : array_like
        Normal impact speed (m/s, > 0 toward the wall).
    speed, beta : array_like
        Impact speed (m/s) and angle (rad).
    tangential : array_like of bool
        Whether the impact has a tangential velocity (else ``C_t W_t`` is 0).
    work_n, work_t : array_like
        Simulated works of the normal and tangential forces (J).
    e_n_target, e_t_target : array_like
        Target restitutions set at onset.
    mass : array_like
        Particle mass (kg), for the closure's limit at a target ``e = 1``.
    form : {'paper', 'original'}

    Returns
    -------
    eps_n, eps_t : ndarray
        ``C_n W_n`` and ``C_t W_t`` (kg), finite wherever the inputs are (module docstring:
        ``e = 1`` gives the closure's limit, the correlation's component).
    tangential_left_out : ndarray of bool
        Oblique impacts outside
        :func:`~particle_erosion.erosion.grant_tabakoff.tangential_in_range` (``R_T < 0``):
        their tangential component is left out (0).
    """
    v0n = np.asarray(v0n, dtype=float)
    speed = np.asarray(speed, dtype=float)
    beta = np.asarray(beta, dtype=float)
    tangential = np.asarray(tangential, dtype=bool)
    e_n = np.asarray(e_n_target, dtype=float)
    e_t = np.asarray(e_t_target, dtype=float)
    mass = np.asarray(mass, dtype=float)
    in_range = tangential_in_range(speed, beta)
    left_out = tangential & ~in_range
    with np.errstate(invalid="ignore", divide="ignore"):
        c_n = normal_correlation_factor(v0n, e_n)
        eps_n = np.where(e_n < 1.0, c_n * np.asarray(work_n, dtype=float),
                         mass * K3 * (v0n * FEET_PER_METRE) ** 4)
        t_ok = tangential & in_range
        s_ok = np.where(t_ok, speed, 0.0)   # R_T = 1 where no tangential term is wanted
        c_t = tangential_correlation_factor(s_ok, beta, e_t, form)
        limit_t = mass * tangential_erosion_per_mass(s_ok, beta, form)
        eps_t = np.where(t_ok, np.where(e_t < 1.0, c_t * np.asarray(work_t, dtype=float),
                                        limit_t), 0.0)
    return eps_n, eps_t, left_out


def work_erosion_components(event: ImpactEvent, form: str = "paper") -> tuple[float, float]:
    """``(C_n W_n, C_t W_t)`` in kg for one impact event (Eqs. 42 and 46), by
    :func:`work_erosion_columns` (the tangential one 0 beyond 190.5 m/s of normal speed)."""
    eps_n, eps_t, _ = work_erosion_columns(
        -event.v_in_n, event.impact_speed, event.impact_angle, event.v_in_t != 0.0,
        event.work_normal, event.work_tangential, event.e_n_target, event.e_t_target,
        event.mass, form)
    return float(eps_n), float(eps_t)


def work_erosion(event: ImpactEvent, form: str = "paper") -> float:
    """Eroded mass (kg) of one impact from the work model, Eq. (36)."""
    eps_n, eps_t = work_erosion_components(event, form)
    return eps_n + eps_t
