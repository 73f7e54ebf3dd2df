"""The constants of one contact, set at its onset (Sections V and VIII).

:class:`ContactModel` gathers the user's choices (closure, restitution targets, collision-time
rule, tangential solver). :meth:`ContactModel.constants_at_onset` turns the impact's normal and
tangential speeds into a :class:`ContactConstants`, which the integrators keep unchanged until
the contact ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from particle_erosion.contact.closures import CLOSURE_CODES, CLOSURES
from particle_erosion.contact.collision_time import (
    DEFAULT_MAX_OVERLAP_FRACTION,
    OVERLAP_RULE_CODES,
    collision_time,
    max_overlap,
)
from particle_erosion.contact.onset_law import CONSTANTS_FIELDS, contact_constants
from particle_erosion.contact.tangential import SOLVERS
from particle_erosion.errors import require_choice, require_in_range, require_positive
from particle_erosion.restitution import GrantTabakoffRestitution, RestitutionModel

HOLD_FACTOR = 10.0
"""How many times the drag on a particle at contact onset the spring must be able to hold at
the overlap limit (dimensionless; this package's choice). The stiffness closed from a slow
impact (Eq. 54: ``t_col = 0.1 pi d / v_0n``, so ``k_n ~ m v_0n^2 / delta_max^2``) is too soft
to resist the gas when a small particle is pressed onto a wall: its largest spring force
``~ m v_0n^2 / delta_max`` is then no larger than the drag ``m r |u - v|`` and the gas pushes it
through the wall. The ensemble raises the normal speed from which the constants are set to
``v_hold = sqrt(HOLD_FACTOR r |u - v| delta_max)`` (``delta_max`` = the overlap limit times
the diameter), scaling the tangential speed with it so that the impact angle, and with it the
restitution targets, are kept. For sand in air this matters only below about 1 m/s.
"""

OVERLAP_RULES = ("elastic", "general")
"""How a maximum-overlap limit becomes a collision time: Eq. (54) or Eq. (53)."""


@dataclass(frozen=True)
class ContactConstants:
    """Constants of one particle-wall contact (SI units).

    Attributes
    ----------
    e_n, e_t : float
        Target restitutions of this impact.
    beta : float
        Impact angle (rad) at onset.
    v0n, v0t : float
        Normal and tangential impact speeds at onset (m/s), ``v0n > 0``.
    t_col : float
        The closure's collision-time parameter (s): ``t_col`` for CD, ``t_col,min`` for MP.
    k_n, eta_n, k_t, eta_t : float
        Spring (N/m) and damping (kg/s) constants, Eqs. (16)/(24), (18), (28), (29).
    psi_n, omega_n, psi_t : float
        Normal damping rate (1/s), damped frequency (rad/s), tangential damping rate (1/s).
    duration : float
        Contact duration ``pi / omega_n`` (s).
    max_overlap : float
        Analytic maximum overlap (m).
    """

    e_n: float
    e_t: float
    beta: float
    v0n: float
    v0t: float
    t_col: float
    k_n: float
    eta_n: float
    k_t: float
    eta_t: float
    psi_n: float
    omega_n: float
    psi_t: float
    duration: float
    max_overlap: float

    @property
    def restitution_normal(self) -> float:
        """``exp(-psi_n * duration)``: the continuous problem's normal restitution."""
        return float(np.exp(-self.psi_n * self.duration))


@dataclass(frozen=True)
class ContactModel:
    """The user's choice of contact model.

    Parameters
    ----------
    closure : {'mp', 'cd'}
        Normal closure.
    restitution : RestitutionModel
        Targets as a function of the impact angle.
    max_overlap_fraction : float or None
        Maximum overlap as a fraction of the diameter; sets ``t_col`` per impact from the normal
        impact speed. Ignored when ``collision_time`` is given. Default 0.1 (the paper's).
    collision_time : float or None
        A fixed collision-time parameter (s) instead of the overlap rule.
    overlap_rule : {'elastic', 'general'}
        ``'elastic'``: Eq. (54), ``t_col = pi delta / v_0n`` (the paper's default);
        ``'general'``: Eq. (53), which reaches exactly ``delta`` for the impact's ``e_N``.
    tangential_solver : {'lambertw', 'newton', 'halley'}
        Inversion of Eq. (27) (``'halley'``: the engine's).
    """

    closure: str = "mp"
    restitution: RestitutionModel = GrantTabakoffRestitution()
    max_overlap_fraction: float | None = DEFAULT_MAX_OVERLAP_FRACTION
    collision_time: float | None = None
    overlap_rule: str = "elastic"
    tangential_solver: str = "lambertw"

    def __post_init__(self) -> None:
        require_choice("closure", self.closure, sorted(CLOSURES))
        require_choice("overlap_rule", self.overlap_rule, OVERLAP_RULES)
        require_choice("tangential_solver", self.tangential_solver, sorted(SOLVERS))
        if self.collision_time is not None:
            require_positive("collision_time", self.collision_time, "s")
        elif self.max_overlap_fraction is None:
            raise ValueError("max_overlap_fraction or collision_time must be given")
        else:
            require_positive("max_overlap_fraction", self.max_overlap_fraction)

    def collision_time_parameter(self, diameter, v0n, e_n):
        """The closure's collision-time parameter (s) for impacts at normal speed ``v0n``
        (arrays broadcast)."""
        rule, closure, frac, fixed = self._codes()
        t = np.vectorize(lambda d, v, e: collision_time(rule, closure, np.log(e), frac, d, v,
                                                        fixed), otypes=[float])(
            np.asarray(diameter, dtype=float), np.asarray(v0n, dtype=float),
            np.asarray(e_n, dtype=float))
        return t[()] if t.ndim == 0 else t

    def _codes(self) -> tuple[int, int, float, float]:
        """The overlap rule's and the closure's codes, the overlap fraction and the fixed
        collision time (0 for none), as the compiled laws take them
        (:func:`~particle_erosion.contact.onset_law.contact_constants`)."""
        fixed = float(self.collision_time) if self.collision_time is not None else 0.0
        frac = float(self.max_overlap_fraction) if self.max_overlap_fraction else 0.0
        return (OVERLAP_RULE_CODES[self.overlap_rule], CLOSURE_CODES[self.closure], frac,
                fixed)

    def targets(self, beta):
        """Target ``(e_N, e_T)`` for impact angles ``beta`` (rad), checked to lie in (0, 1].

        Raises :class:`~particle_erosion.errors.InputError` naming the first angle whose target
        leaves (0, 1].
        """
        beta = np.asarray(beta, dtype=float)
        e_n, e_t = self.restitution.targets(beta)
        for name, e in (("e_N", e_n), ("e_T", e_t)):
            bad = ~((e > 0.0) & (e <= 1.0))
            if np.any(bad):
                i = np.flatnonzero(np.ravel(bad))[0]
                deg = float(np.degrees(np.ravel(beta)[i]))
                require_in_range(f"{name} target at impact angle {deg:.3f} deg",
                                 float(np.ravel(e)[i]), 0.0, 1.0)
        return e_n, e_t

    def constants_arrays(self, mass, diameter, v0n, v0t) -> dict[str, np.ndarray]:
        """Constants of contacts beginning with normal speeds ``v0n > 0`` and tangential
        speeds ``v0t >= 0`` (m/s), as arrays keyed like :class:`ContactConstants`."""
        mass = np.asarray(mass, dtype=float)
        v0n = np.asarray(v0n, dtype=float)
        v0t = np.asarray(v0t, dtype=float)
        beta = np.arctan2(v0n, v0t)
        e_n, e_t = self.targets(beta)
        rule, closure, frac, fixed = self._codes()
        x_t = SOLVERS[self.tangential_solver](e_t)
        values = np.vectorize(
            lambda m, d, v, e, x: contact_constants(m, d, v, e, x, closure, frac, fixed, rule),
            otypes=[float] * len(CONSTANTS_FIELDS))(
            mass, np.asarray(diameter, dtype=float), v0n, e_n, x_t)
        c = {k: v[()] if v.ndim == 0 else v for k, v in zip(CONSTANTS_FIELDS, values, strict=True)}
        return {"e_n": e_n, "e_t": e_t, "beta": beta, "v0n": v0n, "v0t": v0t, **c,
                "max_overlap": max_overlap(v0n, c["psi_n"], c["omega_n"])}

    def constants_at_onset(
        self, mass: float, diameter: float, v0n: float, v0t: float
    ) -> ContactConstants:
        """Constants of a contact that begins with normal speed ``v0n > 0`` and tangential
        speed ``v0t >= 0`` (m/s)."""
        c = self.constants_arrays(mass, diameter, v0n, v0t)
        return ContactConstants(**{k: float(v) for k, v in c.items()})
