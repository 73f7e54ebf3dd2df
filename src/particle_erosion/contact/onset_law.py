"""The constants of one contact from its onset, as one compiled scalar function.

:func:`contact_constants` composes the laws of :mod:`~particle_erosion.contact.collision_time`
(the collision-time parameter, Eqs. 53-54), :mod:`~particle_erosion.contact.closures` (the
normal closure and its oscillator, Eqs. 16-18, 24, 31-33) and
:mod:`~particle_erosion.contact.tangential` (Eqs. 27-29, from the root ``x`` of Eq. 27).
Both paths that set a contact's constants call it: the engine's contact onset
(``engine.onset._onset_constants``, with ``x`` by Halley's iteration) and
:meth:`~particle_erosion.contact.model.ContactModel.constants_arrays` (the single impact, with
``x`` by the model's tangential solver). The restitution targets ``e_N``, ``e_T`` at the
impact angle come from the case's restitution model before.
"""

from __future__ import annotations

import math

from numba import njit

from particle_erosion.contact.closures import normal_closure, oscillator_rates
from particle_erosion.contact.collision_time import collision_time
from particle_erosion.contact.tangential import tangential_from_root

CONSTANTS_FIELDS = ("t_col", "k_n", "eta_n", "psi_n", "omega_n", "duration", "psi_t", "k_t",
                    "eta_t")
"""What :func:`contact_constants` returns, in order (SI units)."""


@njit(cache=True, error_model="numpy")
def contact_constants(m, d, v0n, e_n, x_t, closure, overlap_frac, t_col_fixed, rule):
    """The constants (:data:`CONSTANTS_FIELDS`) of a contact of a particle of effective mass
    ``m`` (kg) and diameter ``d`` (m) beginning at normal speed ``v0n`` (m/s), with the
    normal restitution target ``e_N`` and the root ``x_t = psi_t t_c`` of Eq. (27) for its
    tangential target; closure code ``closure`` (``closures.CLOSURE_CODES``), overlap rule
    code ``rule`` (``collision_time.OVERLAP_RULE_CODES``) with the limit ``overlap_frac d``,
    or the fixed collision-time parameter ``t_col_fixed`` (s) where positive."""
    lg = math.log(e_n)
    t_col = collision_time(rule, closure, lg, overlap_frac, d, v0n, t_col_fixed)
    k_n, eta_n, duration = normal_closure(closure, m, t_col, lg)
    psi_n, omega_n = oscillator_rates(m, k_n, eta_n)
    psi_t, k_t, eta_t = tangential_from_root(m, x_t, duration)
    return t_col, k_n, eta_n, psi_n, omega_n, duration, psi_t, k_t, eta_t
