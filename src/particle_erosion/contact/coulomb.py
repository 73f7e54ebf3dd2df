"""Eq. (14), the static friction model ``F_t = -mu_f |F_n| t``, in closed form: the compiled
law that the engine's pair contacts (``engine.pairs``) and wall contacts
(``engine.onset``, ``engine.pieces``) both call.

Under Eq. (14) the friction acts against the tangential (relative) velocity until it
vanishes, then nothing acts along the contact plane. The normal motion does not depend on
the tangential one: from the onset (overlap 0, rate ``v0n``, damping ``psi``, damped
frequency ``Omega``, no drag) ``|F_n| / m = |delta''|``, which changes sign once, at
:func:`sign_change_time`, so the impulse of ``|F_n|`` (:func:`normal_impulse`), the
tangential speed ``v0t - mu_f normal_impulse`` and the time it stops (:func:`stick_time`)
are in closed form, and so is the tangential restitution of a whole contact
(:func:`coulomb_restitution_scalar`). The NumPy twins are
:mod:`particle_erosion.contact.pair`'s (``normal_impulse``, ``coulomb_stick_time``,
``coulomb_restitution``).
"""

from __future__ import annotations

import math

from numba import njit

from particle_erosion.contact.propagator import normal_prop

TANGENTIAL_SPRING_DASHPOT, TANGENTIAL_COULOMB = 0, 1
"""Codes of the tangential laws in the kernels (``engine.state.Model.tangential`` of the wall
contacts, ``engine.pairs.PairLaw.tangential`` of the pair contacts): Eq. (13), the seed's
spring-dashpot, or Eq. (14)."""

TANGENTIAL_CODES = {"spring-dashpot": TANGENTIAL_SPRING_DASHPOT, "coulomb": TANGENTIAL_COULOMB}
"""``contact.tangential``'s and ``collisions.tangential``'s choices by their kernel code."""

STICK_BISECTIONS = 200
"""Cap on the halvings of the bracket of an Eq. (14) contact's stick time (it stops at the
double's resolution, about 60)."""


@njit(cache=True, error_model="numpy")
def sign_change_time(psi, om):
    """Time (s) after the onset at which the normal force ``k_n delta + eta_n delta'`` changes
    sign, ``(pi - 2 atan(psi / Omega)) / Omega`` (``contact.pair._sign_change``)."""
    return (math.pi - 2.0 * math.atan2(psi, om)) / om


@njit(cache=True, error_model="numpy")
def normal_impulse(s, v0n, psi, om):
    """``int_0^s |F_n| dt / m`` (m/s) from the onset and its integral over ``[0, s]`` (m), in
    closed form (``contact.pair.normal_impulse``, ``_normal_impulse_integral``):
    ``|F_n| / m = |delta''|`` changes sign once, at :func:`sign_change_time`."""
    t_s = sign_change_time(psi, om)
    d, dd = normal_prop(s, 0.0, v0n, psi, om)
    if s <= t_s:
        return v0n - dd, v0n * s - d
    d_s, dd_s = normal_prop(t_s, 0.0, v0n, psi, om)
    return v0n - 2.0 * dd_s + dd, v0n * s - 2.0 * dd_s * (s - t_s) + d - 2.0 * d_s


@njit(cache=True, error_model="numpy")
def stick_time(speed, v0n, psi, om, mu):
    """Time (s) after the onset at which Eq. (14) brings the tangential speed ``speed`` to
    rest, ``mu_f normal_impulse = speed`` (bisection to the double's resolution; the impulse
    grows monotonically); inf where it slides through the contact."""
    duration = math.pi / om
    if mu * normal_impulse(duration, v0n, psi, om)[0] <= speed:
        return math.inf
    lo, hi = 0.0, duration
    for _ in range(STICK_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if mu * normal_impulse(mid, v0n, psi, om)[0] < speed:
            lo = mid
        else:
            hi = mid
    return hi


@njit(cache=True, error_model="numpy")
def coulomb_restitution_scalar(v0n, v0t, psi, om, mu):
    """Tangential restitution of Eq. (14) over a whole contact (1):
    ``max(0, 1 - mu_f normal_impulse(pi / Omega) / |v0t|)``, 1 where ``v0t = 0``
    (``contact.pair.coulomb_restitution``). With ``e_N = exp(-psi pi / Omega)`` and no tensile
    tail it is ``1 - mu_f (1 + e_N) v0n / |v0t|``."""
    if v0t == 0.0:
        return 1.0
    return max(0.0, 1.0 - mu * normal_impulse(math.pi / om, v0n, psi, om)[0] / abs(v0t))
