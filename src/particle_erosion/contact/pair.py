"""Particle-particle contacts: the spring-dashpot of Eqs. (12)-(13) between two bodies a and b.

Section IV builds the soft-sphere model on two particles (Fig. 1): the normal force (Eq. 12)
``F_n = -k_n delta_n n_ab - eta_n v_n,ab`` and the tangential force (Eq. 13)
``F_t = -k_t delta_t t_ab - eta_t v_t,ab`` act on the relative motion of the two bodies, and a
wall is "the 2nd particle replaced by a surface". This module is the pair form:

* **Contact at the surfaces.** The overlap is ``delta_n = R_a + R_b - |x_b - x_a|`` (Eq. 15
  for two spheres); contact begins when it becomes positive with the bodies approaching.
* **Reduced mass.** With the force on b equal and opposite to that on a, the relative
  coordinate ``r = x_b - x_a`` obeys ``m* r'' = F`` with ``m* = m_a m_b / (m_a + m_b)``
  (Eq. 17, the effective mass ``m_ab``). The relative motion of a binary contact is therefore
  the wall problem of a body of mass ``m*`` whose "radius" is ``R_a + R_b``, and the closures
  are the wall's with ``m = m*``: CD or MP for ``k_n``, ``eta_n``
  (:mod:`~particle_erosion.contact.closures`), the critically damped tangential closure from
  ``e_T`` (:mod:`~particle_erosion.contact.tangential`), all through
  :meth:`~particle_erosion.contact.model.ContactModel.constants_arrays`.
* **Collision time per pair** from the overlap limit, Eq. (54) (``t_col = pi delta / v_0n``)
  or Eq. (53), with the pair's normal approach speed ``v_0n`` and
  ``delta = f min(d_a, d_b)`` (:func:`overlap_diameter`): the overlap stays below the
  fraction ``f`` of the smaller particle's diameter.
* **Contact plane.** As on a flat wall, the contact normal ``n_ab`` (from a to b) and tangent
  ``t_ab`` are those of the line of centres at the onset and are kept until the contact ends;
  the overlap during the contact is measured along that normal. This is what makes the binary
  contact the same linear spring-dashpot as a flat-wall contact, solvable in closed form; the
  line of centres turns during an oblique contact (:attr:`BinaryCollision.normal_turn` says
  by how much).
* **No rotation**, as in the wall model (Section V: "we do not account for the rotation of
  the particle"): the tangential relative velocity is that of the centres, no torque acts.
* **Static friction** (Eq. 14, ``F_t = -mu_f |F_n| t``, with ``t`` the direction of the
  tangential relative velocity), selectable instead of Eq. (13), as LAMMPS and NGA2 use it:
  the friction acts until the tangential relative velocity vanishes, after which the bodies
  slide no further along each other (nothing else acts along the contact plane, so
  ``F_t = 0`` holds them).

The exact binary collision (:func:`binary_collision`) reuses the wall integrators of
:mod:`~particle_erosion.contact.integrators` on the relative motion and returns to the bodies
by equal and opposite impulses ``J = m* (w - w_0)`` on the relative velocity ``w``: linear
momentum is conserved to round-off, and the ``exact`` integrator recovers ``e_N`` and ``e_T``
to round-off at any step. ``paper`` and ``verlet`` sub-step the same relative motion at
``t_col / steps_per_contact``, for comparison.

Not yet in the ensemble engine (``docs/pair_contacts.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from particle_erosion.contact.analytic import normal_overlap, normal_work, tangential_work
from particle_erosion.contact.closures import CLOSURES
from particle_erosion.contact.collision_time import DEFAULT_MAX_OVERLAP_FRACTION
from particle_erosion.contact.integrators import INTEGRATORS
from particle_erosion.contact.integrators.base import ROOT_RTOL, WallFrameState
from particle_erosion.contact.integrators.exact import ExactIntegrator
from particle_erosion.contact.model import OVERLAP_RULES, ContactModel
from particle_erosion.contact.substep import contact_force
from particle_erosion.contact.tangential import SOLVERS
from particle_erosion.errors import (
    InputError,
    require_choice,
    require_in_range,
    require_positive,
)
from particle_erosion.gas.carrier import vacuum
from particle_erosion.restitution import ConstantRestitution, RestitutionModel

TANGENTIAL_MODELS = ("spring-dashpot", "coulomb")
"""Tangential laws of a pair contact: Eq. (13) (the seed's) or Eq. (14) (static friction)."""

DEFAULT_PAIR_RESTITUTION = 0.9
"""Default constant ``e_N`` and ``e_T`` of a particle-particle contact (1; this package's
choice, of the order measured for sand and glass beads; separate from the wall's)."""

START_GAP_FRACTION = 0.1
"""Gap (1) between the surfaces, along the relative path, at which :func:`head_on_setup`
places the two bodies, as a fraction of ``R_a + R_b``."""

MAX_STEPS = 10_000_000
"""Cap on the time steps of one binary collision (1)."""


# -- geometry and kinematics of a pair ---------------------------------------------------------
def reduced_mass(mass_a: ArrayLike, mass_b: ArrayLike) -> np.ndarray:
    """Effective mass of a pair, ``m* = m_a m_b / (m_a + m_b)`` (kg, Eq. 17)."""
    ma = np.asarray(mass_a, dtype=float)
    mb = np.asarray(mass_b, dtype=float)
    return ma * mb / (ma + mb)


def overlap_diameter(diameter_a: ArrayLike, diameter_b: ArrayLike) -> np.ndarray:
    """Diameter (m) the overlap limit of a pair refers to: ``min(d_a, d_b)``, so that the
    largest overlap is at most the limit's fraction of either particle's diameter (the wall's
    ``d_p`` for equal sizes)."""
    return np.minimum(np.asarray(diameter_a, dtype=float), np.asarray(diameter_b, dtype=float))


def pair_overlap(x_a: ArrayLike, x_b: ArrayLike, radius_a: ArrayLike,
                 radius_b: ArrayLike) -> np.ndarray:
    """Overlap of two spheres at their surfaces, ``R_a + R_b - |x_b - x_a|`` (m; Eq. 15).

    Positions have the coordinates on the last axis (``(..., 2)``); positive in contact.
    """
    r = np.asarray(x_b, dtype=float) - np.asarray(x_a, dtype=float)
    return np.asarray(radius_a) + np.asarray(radius_b) - np.sqrt(np.sum(r * r, axis=-1))


def contact_frame(x_a: ArrayLike, x_b: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Unit normal ``n_ab`` (from a to b) and tangent ``t_ab`` (``n`` turned by +90 degrees)
    of the line of centres, each ``(..., 2)``."""
    r = np.asarray(x_b, dtype=float) - np.asarray(x_a, dtype=float)
    n = r / np.sqrt(np.sum(r * r, axis=-1))[..., None]
    t = np.stack([-n[..., 1], n[..., 0]], axis=-1)
    return n, t


def relative_speeds(v_a: ArrayLike, v_b: ArrayLike, normal: ArrayLike,
                    tangent: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Normal approach speed ``v_0n = -(v_b - v_a) . n_ab`` (> 0 approaching) and tangential
    relative velocity ``(v_b - v_a) . t_ab`` (signed), m/s."""
    w = np.asarray(v_b, dtype=float) - np.asarray(v_a, dtype=float)
    return -np.sum(w * normal, axis=-1), np.sum(w * tangent, axis=-1)


def onset_time(x_a: ArrayLike, v_a: ArrayLike, x_b: ArrayLike, v_b: ArrayLike,
               radius_a: float, radius_b: float) -> float | None:
    """Time (s) at which two spheres in straight-line motion first touch, or None.

    Solves ``|r0 + w t| = R_a + R_b`` for the earliest ``t >= 0`` (``r0 = x_b - x_a``,
    ``w = v_b - v_a``) in the form free of cancellation. None where they are separating,
    miss each other, or already overlap.
    """
    r0 = np.asarray(x_b, dtype=float) - np.asarray(x_a, dtype=float)
    w = np.asarray(v_b, dtype=float) - np.asarray(v_a, dtype=float)
    reach = radius_a + radius_b
    c = float(r0 @ r0) - reach * reach
    b = float(r0 @ w)
    a = float(w @ w)
    if c <= 0.0 or b >= 0.0:
        return None
    disc = b * b - a * c
    if disc < 0.0:
        return None
    return c / (-b + math.sqrt(disc))


# -- the contact law -------------------------------------------------------------------------
@dataclass(frozen=True)
class PairContactLaw:
    """The particle-particle contact model (SI units).

    Parameters
    ----------
    closure : {'mp', 'cd'}
        Normal closure: Miranda-Palmore (Eq. 24) or Capecelatro-Desjardins (Eq. 16), with
        ``m = m*``.
    restitution : RestitutionModel
        Targets ``e_N``, ``e_T`` of a pair contact as functions of the impact angle between
        the relative velocity and the contact plane (constant by default,
        :data:`DEFAULT_PAIR_RESTITUTION`); separate from the wall's.
    tangential : {'spring-dashpot', 'coulomb'}
        Eq. (13) closed from ``e_T`` (critically damped, Eqs. 25-29), or Eq. (14) with
        ``friction``; with ``coulomb`` the ``e_T`` target is not used.
    friction : float
        ``mu_f`` of Eq. (14), >= 0 (used by ``coulomb`` only).
    max_overlap_fraction : float
        Overlap limit as a fraction of :func:`overlap_diameter`; sets ``t_col`` per contact.
    overlap_rule : {'elastic', 'general'}
        Eq. (54) or Eq. (53).
    tangential_solver : {'lambertw', 'newton'}
        Inversion of Eq. (27).
    """

    closure: str = "mp"
    restitution: RestitutionModel = field(default_factory=lambda: ConstantRestitution(
        DEFAULT_PAIR_RESTITUTION, DEFAULT_PAIR_RESTITUTION))
    tangential: str = "spring-dashpot"
    friction: float = 0.0
    max_overlap_fraction: float = DEFAULT_MAX_OVERLAP_FRACTION
    overlap_rule: str = "elastic"
    tangential_solver: str = "lambertw"

    def __post_init__(self) -> None:
        require_choice("closure", self.closure, sorted(CLOSURES))
        require_choice("tangential", self.tangential, TANGENTIAL_MODELS)
        require_choice("overlap_rule", self.overlap_rule, OVERLAP_RULES)
        require_choice("tangential_solver", self.tangential_solver, sorted(SOLVERS))
        require_in_range("friction", self.friction, 0.0, math.inf, low_open=False,
                         high_open=True)
        require_positive("max_overlap_fraction", self.max_overlap_fraction)

    @property
    def relative_model(self) -> ContactModel:
        """The wall model the relative motion obeys (call it with ``m*`` and
        :func:`overlap_diameter`)."""
        return ContactModel(closure=self.closure, restitution=self.restitution,
                            max_overlap_fraction=self.max_overlap_fraction,
                            overlap_rule=self.overlap_rule,
                            tangential_solver=self.tangential_solver)

    def constants(self, mass_a: ArrayLike, mass_b: ArrayLike, diameter_a: ArrayLike,
                  diameter_b: ArrayLike, v0n: ArrayLike, v0t: ArrayLike) -> dict[str, np.ndarray]:
        """Constants of pair contacts beginning with normal approach speed ``v0n > 0`` and
        tangential speed ``|v0t|`` (m/s): :meth:`ContactModel.constants_arrays` with
        ``m = m*`` and the overlap limit of the smaller diameter, keyed as there, plus
        ``mass`` (``m*``), ``friction`` and, for ``coulomb``, ``e_t`` replaced by Eq. (14)'s
        closed form (:func:`coulomb_restitution`) and ``k_t = eta_t = psi_t = 0``."""
        m = reduced_mass(mass_a, mass_b)
        v0t = np.abs(np.asarray(v0t, dtype=float))
        c = self.relative_model.constants_arrays(m, overlap_diameter(diameter_a, diameter_b),
                                                 v0n, v0t)
        c["mass"] = m
        c["friction"] = np.full_like(m, self.friction)
        if self.tangential == "coulomb":
            c["e_t"] = coulomb_restitution(c["v0n"], v0t, c["psi_n"], c["omega_n"],
                                           self.friction)
            for k in ("k_t", "eta_t", "psi_t"):
                c[k] = np.zeros_like(c["k_t"])
        return c


def pair_force(c: dict, r: ArrayLike, w: ArrayLike, r_onset: ArrayLike,
               normal: ArrayLike, tangent: ArrayLike, tangential: str = "spring-dashpot",
               sticking: bool = False) -> np.ndarray:
    """Contact force on body b (N; ``-`` that on body a) of one pair contact, Eqs. (12)-(14).

    Parameters
    ----------
    c : dict
        The contact's constants (:meth:`PairContactLaw.constants`), scalars.
    r, w : array_like
        Relative position ``x_b - x_a`` (m) and velocity ``v_b - v_a`` (m/s), ``(2,)``.
    r_onset : array_like
        ``r`` at the onset (m): the tangential spring's rest point.
    normal, tangent : array_like
        The contact plane, fixed at the onset (module docstring).
    tangential : {'spring-dashpot', 'coulomb'}
    sticking : bool
        Coulomb only: the tangential relative velocity has vanished, the friction is off.

    Returns
    -------
    ndarray
        ``F_n + F_t``: ``(k_n delta_n - eta_n dz/dt) n_ab`` with ``delta_n = R_a + R_b - r.n``
        measured from the onset, ``dz/dt = w . n`` (Eq. 12), plus
        ``-(k_t delta_t + eta_t w.t) t_ab``, ``delta_t = (r - r_onset) . t`` (Eq. 13), or
        ``-mu_f |F_n| sign(w.t) t_ab`` (Eq. 14).
    """
    r = np.asarray(r, dtype=float)
    w = np.asarray(w, dtype=float)
    n = np.asarray(normal, dtype=float)
    t = np.asarray(tangent, dtype=float)
    delta = float((np.asarray(r_onset, dtype=float) - r) @ n)
    f_n = float(c["k_n"]) * delta - float(c["eta_n"]) * float(w @ n)
    if tangential == "coulomb":
        vt = float(w @ t)
        f_t = 0.0 if (sticking or vt == 0.0) else -float(c["friction"]) * abs(f_n) * math.copysign(
            1.0, vt)
    else:
        d_t = float((r - np.asarray(r_onset, dtype=float)) @ t)
        f_n, f_t = contact_force(float(c["k_n"]), float(c["eta_n"]), float(c["k_t"]),
                                 float(c["eta_t"]), delta, d_t, float(w @ n), float(w @ t))
    return f_n * n + f_t * t


# -- Eq. (14) in closed form -------------------------------------------------------------------
def _sign_change(psi: float, omega: float) -> float:
    """Time (s) after onset at which the normal force ``k_n delta + eta_n delta'`` of the
    under-damped contact changes sign: ``(pi - 2 atan(psi / Omega)) / Omega`` (the end of the
    contact, ``pi / Omega``, when undamped)."""
    return (math.pi - 2.0 * math.atan2(psi, omega)) / omega


def normal_impulse(s: ArrayLike, v0n: float, psi: float, omega: float) -> np.ndarray:
    """``int_0^s |F_n| dt / m*`` (m/s) of the normal contact from its onset.

    ``|F_n| / m* = |delta''|``: the normal force pushes the bodies apart until
    :func:`_sign_change` and pulls them (the dashpot) after it, so the integral is
    ``v0n - delta'(s)`` before and ``v0n - 2 delta'(t_s) + delta'(s)`` after ``t_s``.
    """
    s = np.asarray(s, dtype=float)
    t_s = _sign_change(psi, omega)
    _, rate = normal_overlap(s, v0n, psi, omega)
    _, rate_s = normal_overlap(t_s, v0n, psi, omega)
    return np.where(s <= t_s, v0n - rate, v0n - 2.0 * rate_s + rate)


def _normal_impulse_integral(s: float, v0n: float, psi: float, omega: float) -> float:
    """``int_0^s normal_impulse dt`` (m): the tangential displacement friction takes away."""
    t_s = _sign_change(psi, omega)
    delta, _ = normal_overlap(s, v0n, psi, omega)
    if s <= t_s:
        return v0n * s - float(delta)
    delta_s, rate_s = normal_overlap(t_s, v0n, psi, omega)
    return v0n * s - 2.0 * float(rate_s) * (s - t_s) + float(delta) - 2.0 * float(delta_s)


def coulomb_stick_time(v0n: float, v0t: float, psi: float, omega: float,
                       friction: float) -> float:
    """Time (s) after onset at which Eq. (14) brings the tangential relative speed ``v0t``
    to rest, ``mu_f normal_impulse = v0t``; ``inf`` if it slides through the contact."""
    duration = math.pi / omega
    if friction * float(normal_impulse(duration, v0n, psi, omega)) <= v0t:
        return math.inf
    return brentq(lambda s: friction * float(normal_impulse(s, v0n, psi, omega)) - v0t,
                  0.0, duration, xtol=1e-300, rtol=ROOT_RTOL)


def coulomb_restitution(v0n: ArrayLike, v0t: ArrayLike, psi_n: ArrayLike, omega_n: ArrayLike,
                        friction: float) -> np.ndarray:
    """Tangential restitution of Eq. (14) over a whole contact (1), in closed form:
    ``max(0, 1 - mu_f int |F_n| dt / (m* v0t))``; 1 where ``v0t = 0``."""
    v0n, v0t, psi, omega = np.broadcast_arrays(*(np.asarray(a, dtype=float)
                                                 for a in (v0n, v0t, psi_n, omega_n)))
    out = np.ones(v0n.shape)
    flat = out.reshape(-1)
    for i, (vn, vt, p, om) in enumerate(zip(v0n.ravel(), v0t.ravel(), psi.ravel(),
                                            omega.ravel(), strict=True)):
        if vt > 0.0:
            j = float(normal_impulse(math.pi / om, vn, p, om))
            flat[i] = max(0.0, 1.0 - friction * j / vt)
    return out if out.ndim else float(out)


class CoulombExactIntegrator(ExactIntegrator):
    """The ``exact`` integrator with Eq. (14) instead of Eq. (13) (vacuum only).

    The normal contact is the closed form of the wall's; the tangential velocity is
    ``v0t - mu_f normal_impulse(s)`` until :func:`coulomb_stick_time`, 0 after it.
    """

    def __init__(self, model, particle, gas, friction: float, **kw) -> None:
        super().__init__(model, particle, gas, **kw)
        if not gas.is_vacuum:
            raise ValueError("the coulomb pair contact is solved in vacuum only")
        self.friction = friction

    def _coulomb_tangential(self, s: float) -> tuple[float, float]:
        k = self.contact.constants
        t_stick = coulomb_stick_time(k.v0n, k.v0t, k.psi_n, k.omega_n, self.friction)
        s_eff = min(s, t_stick)
        disp = k.v0t * s_eff - self.friction * _normal_impulse_integral(
            s_eff, k.v0n, k.psi_n, k.omega_n)
        if s >= t_stick:
            return disp, 0.0
        return disp, k.v0t - self.friction * float(normal_impulse(s, k.v0n, k.psi_n,
                                                                  k.omega_n))

    def _place_in_contact(self, st: WallFrameState, elapsed: float) -> None:
        c = self.contact
        k = c.constants
        delta, rate = normal_overlap(elapsed, k.v0n, k.psi_n, k.omega_n)
        d_t, vt = self._coulomb_tangential(elapsed)
        st.z = self.radius - float(delta)
        st.vz = -float(rate)
        st.s = c.s_on + c.sign_t * d_t
        st.vs = c.sign_t * vt

    def _end_contact(self, st: WallFrameState) -> float:
        c = self.contact
        k = c.constants
        e_n = math.exp(-k.psi_n * k.duration)
        d_t, vt = self._coulomb_tangential(k.duration)
        e_t = vt / k.v0t if k.v0t > 0.0 else 1.0
        c.work_n = float(normal_work(self.mass, k.v0n, e_n))
        c.work_t = float(tangential_work(self.mass, k.v0t, e_t))
        st.s = c.s_on + c.sign_t * d_t
        st.z = self.radius
        st.vz = e_n * k.v0n
        st.vs = c.sign_t * vt
        return k.duration


# -- one binary collision ----------------------------------------------------------------------
@dataclass(frozen=True)
class _RelativeBody:
    """The body whose wall contact is the pair's relative motion: mass ``m*``, centre
    distance at contact ``R_a + R_b`` (the wall integrators' ``radius``), and the diameter the
    overlap limit refers to."""

    mass: float
    radius: float
    diameter: float
    density: float = 0.0


@dataclass(frozen=True)
class BinaryCollision:
    """The outcome of :func:`binary_collision` (SI units, 2D vectors as ``(2,)`` arrays).

    Attributes
    ----------
    x_a, v_a, x_b, v_b : ndarray
        Positions and velocities of the two bodies at time ``t``.
    t : float
        End of the time step in which the contact ended (s).
    t_onset, t_end : float
        Start and end of the contact (s).
    normal, tangent : ndarray
        Contact plane at the onset (``normal`` from a to b).
    v0n, v0t : float
        Normal approach speed (> 0) and tangential relative velocity (signed) at onset (m/s).
    e_n, e_t : float
        Recovered restitutions from the bodies' velocities:
        ``(w.n) / v0n`` and ``(w.t) / v0t`` (``e_t`` NaN for a head-on contact).
    e_n_target, e_t_target : float
        Targets (for ``coulomb``: Eq. 14's closed form).
    work_normal, work_tangential : float
        Work of the normal and tangential contact forces over the contact (J).
    max_overlap : float
        Largest overlap (m).
    mass : float
        Reduced mass ``m*`` (kg).
    t_col, duration : float
        Collision-time parameter and the closed-form contact duration (s).
    dt : float
        Time step (s).
    steps, steps_in_contact : int
        Time steps taken, and those with the contact open.
    normal_turn : float
        Angle (rad) by which the line of centres turned between onset and end of the contact.
    """

    x_a: np.ndarray
    v_a: np.ndarray
    x_b: np.ndarray
    v_b: np.ndarray
    t: float
    t_onset: float
    t_end: float
    normal: np.ndarray
    tangent: np.ndarray
    v0n: float
    v0t: float
    e_n: float
    e_t: float
    e_n_target: float
    e_t_target: float
    work_normal: float
    work_tangential: float
    max_overlap: float
    mass: float
    t_col: float
    duration: float
    dt: float
    steps: int
    steps_in_contact: int
    normal_turn: float


def binary_collision(x_a: ArrayLike, v_a: ArrayLike, x_b: ArrayLike, v_b: ArrayLike,
                     diameter_a: float, diameter_b: float, mass_a: float, mass_b: float,
                     law: PairContactLaw | None = None, integrator: str = "exact",
                     steps_per_contact: float = 60.0) -> BinaryCollision:
    """Two particles in vacuum from their exact onset through one contact (2D, no rotation).

    The relative motion ``r = x_b - x_a`` is the wall contact of a body of mass ``m*`` against
    the contact plane at the onset (module docstring), advanced by the wall integrator
    ``integrator`` in steps ``dt = t_col / steps_per_contact`` until the contact has ended
    (``exact``: closed form from the exact onset, so the result does not depend on the step;
    ``paper``, ``verlet``: sub-stepped). The bodies follow by equal and opposite impulses
    ``-J`` on a and ``+J`` on b, ``J = m* (w - w_0)``, and the centre of mass moves uniformly.

    Parameters
    ----------
    x_a, v_a, x_b, v_b : array_like
        ``(2,)`` positions (m) and velocities (m/s) before the contact (surfaces apart).
    diameter_a, diameter_b : float
        Diameters (m).
    mass_a, mass_b : float
        Masses (kg).
    law : PairContactLaw, optional
        Default :class:`PairContactLaw()`.
    integrator : {'exact', 'paper', 'verlet'}
        ``coulomb`` only with ``exact``.
    steps_per_contact : float
        ``t_col / dt``.

    Raises
    ------
    InputError
        If the two do not meet (already touching, separating, or missing each other), or the
        choices are not allowed.
    """
    law = PairContactLaw() if law is None else law
    for name, value, unit in (("diameter_a", diameter_a, "m"), ("diameter_b", diameter_b, "m"),
                              ("mass_a", mass_a, "kg"), ("mass_b", mass_b, "kg")):
        require_positive(name, value, unit)
    require_choice("integrator", integrator, sorted(INTEGRATORS))
    require_positive("steps_per_contact", steps_per_contact)
    if law.tangential == "coulomb" and integrator != "exact":
        raise InputError("integrator", integrator,
                         "the coulomb tangential law is solved with the exact integrator only")
    xa0, va0, xb0, vb0 = (np.asarray(v, dtype=float).reshape(2) for v in (x_a, v_a, x_b, v_b))
    ra, rb = 0.5 * diameter_a, 0.5 * diameter_b
    t_on = onset_time(xa0, va0, xb0, vb0, ra, rb)
    if t_on is None:
        raise InputError("positions/velocities", "(x_a, v_a, x_b, v_b)",
                         "the two particles must be apart and approaching on paths that meet")
    w0 = vb0 - va0
    r_on = (xb0 - xa0) + w0 * t_on
    n, t = contact_frame(np.zeros(2), r_on)
    v0n, v0t = (float(x) for x in relative_speeds(va0, vb0, n, t))
    m = float(reduced_mass(mass_a, mass_b))
    c = law.constants(mass_a, mass_b, diameter_a, diameter_b, v0n, v0t)
    dt = float(c["t_col"]) / steps_per_contact
    body = _RelativeBody(mass=m, radius=ra + rb, diameter=float(overlap_diameter(diameter_a,
                                                                                 diameter_b)))
    model = law.relative_model
    if law.tangential == "coulomb":
        integ = CoulombExactIntegrator(model, body, vacuum(), law.friction)
    elif integrator == "verlet":
        integ = INTEGRATORS[integrator](model, body, vacuum(), steps_per_contact=steps_per_contact)
    else:
        integ = INTEGRATORS[integrator](model, body, vacuum())
    r0 = xb0 - xa0
    st = WallFrameState(s=float(r0 @ t), z=float(r0 @ n), vs=float(w0 @ t), vz=float(w0 @ n))
    events = []
    steps = 0
    while not events:
        if steps >= MAX_STEPS:
            raise InputError("steps_per_contact", steps_per_contact,
                             f"the collision needs more than {MAX_STEPS} steps; lower it")
        events = integ.step(st, dt)
        steps += 1
    ev = events[0]
    r = st.s * t + st.z * n
    w = st.vs * t + st.vz * n
    j = m * (w - w0)
    va1 = va0 - j / mass_a
    vb1 = vb0 + j / mass_b
    total = mass_a + mass_b
    x_cm = (mass_a * xa0 + mass_b * xb0) / total + (mass_a * va0 + mass_b * vb0) / total * st.t
    xa1 = x_cm - (mass_b / total) * r
    xb1 = x_cm + (mass_a / total) * r
    w1 = vb1 - va1
    e_n = float(w1 @ n) / v0n
    e_t = float(w1 @ t) / v0t if v0t != 0.0 else math.nan
    r_end = r - w * (st.t - ev.t_end)   # in flight since the end of the contact
    turn = math.atan2(float(r_end @ t), float(r_end @ n))
    return BinaryCollision(
        x_a=xa1, v_a=va1, x_b=xb1, v_b=vb1, t=st.t, t_onset=ev.t_onset, t_end=ev.t_end,
        normal=n, tangent=t, v0n=v0n, v0t=v0t, e_n=e_n, e_t=e_t,
        e_n_target=float(c["e_n"]), e_t_target=float(c["e_t"]),
        work_normal=ev.work_normal, work_tangential=ev.work_tangential,
        max_overlap=ev.max_overlap, mass=m, t_col=float(c["t_col"]),
        duration=float(c["duration"]), dt=dt, steps=steps,
        steps_in_contact=ev.steps_in_contact, normal_turn=abs(turn))


def head_on_setup(diameter_a: float, diameter_b: float, speed: float, offset: float,
                  gap_fraction: float = START_GAP_FRACTION):
    """Positions and velocities of a fired at b, at rest: ``(x_a, v_a, x_b, v_b)``.

    Body a starts at the origin moving at ``speed`` along ``+x``; body b sits ahead with its
    centre ``offset (R_a + R_b)`` above a's path (the impact parameter), the surfaces
    ``gap_fraction (R_a + R_b)`` apart along the path.
    """
    require_positive("speed", speed, "m/s")
    require_in_range("offset", offset, 0.0, 1.0, low_open=False, high_open=True)
    reach = 0.5 * (diameter_a + diameter_b)
    along = reach * math.sqrt(1.0 - offset * offset) + gap_fraction * reach
    return (np.zeros(2), np.array([speed, 0.0]), np.array([along, offset * reach]),
            np.zeros(2))
