"""An independent reference for one binary contact: the two bodies' equations of motion
integrated by :func:`scipy.integrate.solve_ivp` with the forces of
:func:`~particle_erosion.contact.pair.pair_force`.

It shares with :func:`~particle_erosion.contact.pair.binary_collision` only the law (the
constants set at the onset and the force of Eqs. 12-14 on the contact plane fixed at the
onset), not the closed form, the reduced-mass reduction or the impulses: each body is
integrated with its own mass, ``m_a x_a'' = -F``, ``m_b x_b'' = +F``, from the onset (found
in closed form from the straight-line approach) until the overlap returns to zero (an event
of the integrator). With ``coulomb`` a second event stops the friction where the tangential
relative velocity vanishes, and the integration restarts at each kink of the forces (there
and where ``|F_n|`` turns). Time is scaled by the contact duration and lengths by
``R_a + R_b``, and the positions are integrated from their values at the onset, so that the
tolerances are relative and the overlap is resolved to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from particle_erosion.contact.pair import (
    PairContactLaw,
    contact_frame,
    onset_time,
    pair_force,
    relative_speeds,
)

REFERENCE_RTOL = 1e-12
"""Relative tolerance of the reference integration (1)."""

REFERENCE_METHOD = "DOP853"
"""The reference's Runge-Kutta method (8th order, Dormand-Prince)."""


@dataclass(frozen=True)
class ReferenceCollision:
    """Velocities after the contact and the recovered restitutions (SI units)."""

    v_a: np.ndarray
    v_b: np.ndarray
    e_n: float
    e_t: float
    contact_time: float
    max_overlap: float


def reference_collision(x_a: ArrayLike, v_a: ArrayLike, x_b: ArrayLike, v_b: ArrayLike,
                        diameter_a: float, diameter_b: float, mass_a: float, mass_b: float,
                        law: PairContactLaw, rtol: float = REFERENCE_RTOL) -> ReferenceCollision:
    """Integrate both bodies through their contact (see module docstring)."""
    xa0, va0, xb0, vb0 = (np.asarray(v, dtype=float).reshape(2) for v in (x_a, v_a, x_b, v_b))
    reach = 0.5 * (diameter_a + diameter_b)
    t_on = onset_time(xa0, va0, xb0, vb0, 0.5 * diameter_a, 0.5 * diameter_b)
    if t_on is None:
        raise ValueError("the two particles do not meet")
    xa, xb = xa0 + va0 * t_on, xb0 + vb0 * t_on
    n, t = contact_frame(xa, xb)
    v0n, v0t = (float(s) for s in relative_speeds(va0, vb0, n, t))
    c = {k: float(v) for k, v in law.constants(mass_a, mass_b, diameter_a, diameter_b,
                                               v0n, v0t).items()}
    r_onset = xb - xa
    scale_t, scale_x = c["duration"], reach
    scale_v = scale_x / scale_t
    y0 = np.concatenate([np.zeros(4), va0 / scale_v, vb0 / scale_v])   # x from onset
    coulomb = law.tangential == "coulomb"

    def rhs(_s, y, sticking):
        r = r_onset + (y[2:4] - y[0:2]) * scale_x
        w = (y[6:8] - y[4:6]) * scale_v
        f = pair_force(c, r, w, r_onset, n, t, law.tangential, sticking)
        acc = scale_t**2 / scale_x
        return np.concatenate([y[4:6], y[6:8], -f / mass_a * acc, f / mass_b * acc])

    def overlap(_s, y, *_):
        return -float((y[2:4] - y[0:2]) @ n)

    overlap.terminal = True
    overlap.direction = -1.0

    def slip(_s, y, *_):
        return float((y[6:8] - y[4:6]) @ t)

    slip.terminal = True
    slip.direction = -np.sign(v0t) if v0t != 0.0 else 0.0

    def normal_force(_s, y, *_):
        r = r_onset + (y[2:4] - y[0:2]) * scale_x
        w = (y[6:8] - y[4:6]) * scale_v
        return (c["k_n"] * float((r_onset - r) @ n) - c["eta_n"] * float(w @ n)) / (
            c["k_n"] * reach)

    normal_force.terminal = True
    normal_force.direction = -1.0

    # the integration restarts at each kink of the forces: where the friction stops (slip)
    # and where |F_n| of Eq. 14 turns (normal_force)
    kinks = [slip, normal_force] if coulomb and v0t != 0.0 else []
    s0, y, sticking, deepest = 0.0, y0, not coulomb or v0t == 0.0, 0.0
    while True:
        sol = solve_ivp(rhs, (s0, 2.0), y, method=REFERENCE_METHOD, rtol=rtol,
                        atol=rtol * 1e-3, events=[overlap, *kinks], args=(sticking,),
                        dense_output=True, first_step=1e-6)
        grid = np.linspace(sol.t[0], sol.t[-1], 2001)
        ys = sol.sol(grid)
        over = -(n @ (ys[2:4] - ys[0:2]))
        deepest = max(deepest, float(over.max()) * scale_x)
        if sol.t_events[0].size:
            s_end, y_end = float(sol.t_events[0][0]), sol.y_events[0][0]
            break
        hit = [k for k in range(len(kinks)) if sol.t_events[1 + k].size]
        if not hit:
            raise RuntimeError("the reference contact did not end within two durations")
        k = hit[0]
        s0, y = float(sol.t_events[1 + k][0]), sol.y_events[1 + k][0]
        sticking = sticking or kinks[k] is slip
        kinks = [e for i, e in enumerate(kinks) if i != k and not (sticking and e is slip)]
    va1, vb1 = y_end[4:6] * scale_v, y_end[6:8] * scale_v
    w1 = vb1 - va1
    return ReferenceCollision(
        v_a=va1, v_b=vb1, e_n=float(w1 @ n) / v0n,
        e_t=float(w1 @ t) / v0t if v0t != 0.0 else float("nan"),
        contact_time=s_end * scale_t, max_overlap=deepest)
