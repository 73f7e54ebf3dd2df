"""Drag laws for a sphere in a gas, written as a relaxation rate.

Every law here gives the drag force on one particle of mass ``m`` as

    f_drag = m * rate * (u - v),        rate = f(Re_p, eps_f) / tau_p,

with the Stokes relaxation time ``tau_p = rho_p d^2 / (18 mu)``, the particle Reynolds number
``Re_p = rho_f |u - v| d / mu`` built on the *interstitial* slip ``u - v`` (``u`` the gas
velocity at the particle, ``v`` the particle's), and the local gas volume fraction ``eps_f``.
This is the ``f_drag`` of the paper's Eq. (10); the resolved-stress part ``V_p div(tau)``
(pressure gradient and viscous stress of the filtered flow) is separate
(:func:`particle_erosion.gas.coupling.resolved_stress_force`).

The laws (``f`` is the correction to Stokes drag; ``Re_eps = eps_f Re_p``):

* ``stokes``: ``f = 1`` (Stokes 1851). Independent of ``eps_f``.
* ``schiller-naumann``: ``f = 1 + 0.15 Re^0.687`` for ``Re < 1000``, ``f = 0.44 Re / 24``
  (``C_D = 0.44``) above (Schiller & Naumann 1933). Independent of ``eps_f``.
* ``wen-yu``: Wen & Yu (1966), in Gidaspow's form (Gidaspow 1994, *Multiphase Flow and
  Fluidization*, ch. 5): interphase momentum coefficient per unit mixture volume
  ``beta = (3/4) C_D eps_s eps_f rho_f |u - v| eps_f^-2.65 / d`` with
  ``C_D = 24 / Re_eps (1 + 0.15 Re_eps^0.687)`` (``Re_eps < 1000``), ``0.44`` above. Per
  particle (``n = eps_s / V_p``) this is ``f_drag = (pi d^2 / 8) C_D rho_f eps_f^-1.65
  |u - v| (u - v)``: the isolated-sphere drag at ``Re_eps`` times the voidage function
  ``eps_f^-1.65``. As a relaxation rate: ``f = eps_f^-2.65 f_SN(Re_eps)``.
* ``tenneti``: Tenneti, Garg & Subramaniam (2011), Int. J. Multiphase Flow 37, 1072-1092,
  fitted to particle-resolved simulations of fixed assemblies for ``phi = 1 - eps_f`` up to
  0.5 and ``Re_eps`` up to 300. Normalised drag ``F = |f_drag| / (3 pi mu d eps_f |u - v|)``,

      F = F_isol(Re_eps) / eps_f^3 + F_phi + F_phi,Re,
      F_isol = 1 + 0.15 Re_eps^0.687,
      F_phi = 5.81 phi / eps_f^3 + 0.48 phi^(1/3) / eps_f^4,
      F_phi,Re = phi^3 Re_eps (0.95 + 0.61 phi^3 / eps_f^2),

  so ``f = eps_f F``. ``F_isol`` is the Schiller-Naumann correction; like the
  ``schiller-naumann`` law it is given ``C_D = 0.44`` above ``Re_eps = 1000`` (outside the
  fit's range), so that at ``eps_f = 1`` the law *is* Schiller-Naumann.

At ``eps_f = 1`` the ``wen-yu`` and ``tenneti`` laws equal ``schiller-naumann`` exactly, and
as ``Re -> 0`` all four tend to Stokes drag ``f = 1`` at ``eps_f = 1``. The uniform-gas particle
simulation (``eps_f = 1`` everywhere) therefore treats every law other than ``stokes`` as
Schiller-Naumann, as its Numba kernel does.

Each law is computed by its one compiled scalar function in
:mod:`particle_erosion.gas.drag_laws` (the registry of laws, which the engine's kernels call
too); this module is their NumPy API. The rate ``f / tau_p`` is composed by that module's
compiled ``reynolds_per_speed``, ``stokes_rate`` and ``relaxation_rate`` (the engine's
kernels compose it by the same functions: the same bits).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from particle_erosion.errors import InputError, require_choice
from particle_erosion.gas.drag_laws import (
    DRAG_LAW_REGISTRY,
    NEWTON_DRAG_COEFF,
    NEWTON_REGIME_RE,
    SCHILLER_NAUMANN_COEFF,
    SCHILLER_NAUMANN_EXPONENT,
    STOKES_RATE_FACTOR,
    TENNETI_A,
    TENNETI_B,
    TENNETI_C,
    TENNETI_D,
    WEN_YU_EXPONENT,
    factor_array,
    rate_array,
    relaxation_rate,
    reynolds_per_speed,
    stokes_rate,
)

__all__ = [
    "DRAG_LAWS", "NEWTON_DRAG_COEFF", "NEWTON_REGIME_RE", "SCHILLER_NAUMANN_COEFF",
    "SCHILLER_NAUMANN_EXPONENT", "TENNETI_A", "TENNETI_B", "TENNETI_C", "TENNETI_D",
    "WEN_YU_EXPONENT", "drag_rate", "particle_reynolds", "schiller_naumann_correction",
    "stokes_correction", "stokes_relaxation_time", "tenneti_correction", "wen_yu_correction",
]


def stokes_relaxation_time(diameter: ArrayLike, density: ArrayLike, viscosity: float):
    """``tau_p = rho_p d^2 / (18 mu)`` (s; ``18`` is ``STOKES_RATE_FACTOR``)."""
    return np.asarray(density) * np.asarray(diameter) ** 2 / (STOKES_RATE_FACTOR * viscosity)


def particle_reynolds(slip_speed: ArrayLike, diameter: ArrayLike, gas_density: float,
                      viscosity: float):
    """``Re_p = rho_f |u - v| d / mu``."""
    return gas_density * np.asarray(slip_speed) * np.asarray(diameter) / viscosity


def _volume_fraction(eps_f: ArrayLike) -> np.ndarray:
    eps = np.asarray(eps_f, dtype=float)
    if np.any(~np.isfinite(eps)) or np.any(eps <= 0.0) or np.any(eps > 1.0):
        bad = eps[~(np.isfinite(eps) & (eps > 0.0) & (eps <= 1.0))].ravel()[0]
        raise InputError("eps_f", float(bad), "the gas volume fraction must be in (0, 1]")
    return eps


class _ArrayLaws(Mapping):
    """The registered laws (:data:`~particle_erosion.gas.drag_laws.DRAG_LAW_REGISTRY`) by
    name, each as ``f(Re_p, eps_f=1)`` over arrays: the law's compiled scalar function applied
    element by element (:func:`~particle_erosion.gas.drag_laws.factor_array`)."""

    def __getitem__(self, name: str) -> Callable[..., np.ndarray]:
        law = DRAG_LAW_REGISTRY[name]

        def correction(reynolds: ArrayLike, eps_f: ArrayLike = 1.0) -> np.ndarray:
            eps = _volume_fraction(eps_f) if law.reads_eps else eps_f
            return factor_array(name, reynolds, eps)

        correction.__name__ = f"{name}_correction"
        return correction

    def __iter__(self):
        return iter(DRAG_LAW_REGISTRY)

    def __len__(self) -> int:
        return len(DRAG_LAW_REGISTRY)


DRAG_LAWS: Mapping[str, Callable[..., np.ndarray]] = _ArrayLaws()
"""Drag corrections ``f(Re_p, eps_f=1)`` by name: ``rate = f / tau_p`` (module docstring)."""

stokes_correction = DRAG_LAWS["stokes"]
schiller_naumann_correction = DRAG_LAWS["schiller-naumann"]
wen_yu_correction = DRAG_LAWS["wen-yu"]
tenneti_correction = DRAG_LAWS["tenneti"]


def drag_rate(law: str, slip_speed, diameter, density, gas_density: float, viscosity: float,
              eps_f: ArrayLike = 1.0):
    """Relaxation rate ``f(Re_p, eps_f) / tau_p`` (1/s) of the named drag law.

    Parameters
    ----------
    law : str
        A key of :data:`DRAG_LAWS`.
    slip_speed : array_like
        ``|u - v|`` (m/s), interstitial gas velocity minus particle velocity.
    diameter, density : array_like
        Particle diameter (m) and material density (kg/m^3).
    gas_density, viscosity : float
        ``rho_f`` (kg/m^3) and ``mu`` (Pa s).
    eps_f : array_like, optional
        Gas volume fraction at the particle, in ``(0, 1]``; 1 (dilute) by default.

    Returns
    -------
    ndarray or float
        ``rate`` such that ``f_drag = m * rate * (u - v)``; a float when every argument is a
        Python float (or int), through :func:`_scalar_drag_rate`, which gives the same bits.
    """
    if law in DRAG_LAWS and _SCALAR_TYPES.issuperset(
            map(type, (slip_speed, diameter, density, gas_density, viscosity, eps_f))):
        return _scalar_drag_rate(law, float(slip_speed), float(diameter), float(density),
                                 float(gas_density), float(viscosity), float(eps_f))
    require_choice("drag_law", law, sorted(DRAG_LAWS))
    if DRAG_LAW_REGISTRY[law].reads_eps:
        eps_f = _volume_fraction(eps_f)
    return rate_array(law, slip_speed, diameter, density, gas_density, viscosity, eps_f)


_SCALAR_TYPES = frozenset((float, int, np.float64))
"""Argument types for which :func:`drag_rate` takes the scalar path (no arrays built)."""


def _scalar_drag_rate(law: str, slip: float, diameter: float, density: float,
                      gas_density: float, viscosity: float, eps: float) -> float:
    """:func:`drag_rate` of floats: the same compiled functions, without arrays.

    One particle at a time (the single-impact integrators call this ~10^5 times per table),
    where building 0-d arrays and broadcasting them cost 100 times the arithmetic.
    """
    entry = DRAG_LAW_REGISTRY[law]
    if entry.reads_eps and not (math.isfinite(eps) and 0.0 < eps <= 1.0):
        _volume_fraction(eps)  # raises the InputError naming eps_f
    re = slip * reynolds_per_speed(gas_density, viscosity, diameter)
    return relaxation_rate(entry.factor(re, eps), stokes_rate(viscosity, density, diameter))
