"""Shared helpers: an independent numerical solution of the linear spring-dashpot contact and
one particle hitting a plate in vacuum (``plate_case``).

The reference solutions here use only SciPy's ODE integrator on the equation of motion, never
the package's closed forms, so that the package is checked against the physics.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import settings
from scipy.integrate import solve_ivp

from particle_erosion.config import CaseConfig
from particle_erosion.particles import Particle

settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
"""The property tests draw the same examples on every run (``ci``, the default: a CI run
passes or fails the same way each time, and writes no example database into the clone);
``HYPOTHESIS_PROFILE=explore`` draws new ones, to look for failures by hand."""

PAPER_DIAMETER = 10e-6
"""The paper's particle: 10 um quartz (m)."""

PAPER_SPEED = 76.2
"""250 ft/s in m/s."""

PAPER_MASS = Particle(PAPER_DIAMETER).mass
"""Mass of the paper's particle (kg), 2650 kg/m^3 sphere."""


@dataclass(frozen=True)
class ContactSolution:
    """What the ODE solution of one contact gives."""

    t_end: float
    v_end: float
    x_end: float
    x_max: float
    t_max: float
    work: float


def integrate_spring_dashpot(mass: float, k: float, eta: float, v0: float,
                             t_end: float | None = None,
                             drag_rate: float = 0.0) -> ContactSolution:
    """Integrate ``m x'' = -k x - eta x' - m r x'`` from ``x = 0``, ``x' = v0`` with DOP853.

    With ``t_end=None`` the integration stops when ``x`` returns to zero (the end of a normal
    contact); otherwise it runs to ``t_end`` (the tangential contact, whose duration is set by
    the normal one). A third component accumulates ``-int F x' dt = int (k x + eta x') x' dt``,
    the energy the contact force removes from the particle. ``drag_rate`` ``r`` (1/s) adds the
    drag of a stagnant gas, ``-m r x'``, which is not counted in that work. The maximum of ``x``
    is located with an event on ``x' = 0``.

    The equation is integrated in the time ``tau = t / T`` (``T = sqrt(m / k)``, or ``t_end``
    without a spring) with ``x = v0 T y``: SciPy locates events to an absolute 4 eps in its
    time variable, which in seconds (contacts of ~1e-7 s) would be a relative 1e-8.
    """
    scale = math.sqrt(mass / k) if k > 0 else float(t_end)
    a_spring = k * scale**2 / mass
    a_damp = eta * scale / mass
    a_drag = drag_rate * scale

    def rhs(_tau, y):
        x, v, _w = y
        f = -a_spring * x - a_damp * v
        return [v, f - a_drag * v, -f * v]

    def returns_to_zero(_tau, y):
        return y[0]

    returns_to_zero.terminal = True
    returns_to_zero.direction = -1

    def turns(_tau, y):
        return y[1]

    turns.direction = -1

    if t_end is None:
        horizon = 20.0 * math.pi
        events = [returns_to_zero, turns]
    else:
        horizon = t_end / scale
        events = [turns]
    sol = solve_ivp(rhs, (0.0, horizon), [0.0, 1.0, 0.0], method="DOP853", rtol=1e-12,
                    atol=1e-16, events=events)
    assert sol.status in (0, 1), sol.message
    if t_end is None:
        assert sol.status == 1, "the overlap did not return to zero"
        tau_stop = float(sol.t_events[0][0])
        y_stop = sol.y_events[0][0]
        turn_t, turn_y = sol.t_events[1], sol.y_events[1]
    else:
        tau_stop = float(sol.t[-1])
        y_stop = sol.y[:, -1]
        turn_t, turn_y = sol.t_events[0], sol.y_events[0]
    if len(turn_t):
        tau_max, y_max = float(turn_t[0]), float(turn_y[0][0])
    else:
        tau_max, y_max = float("nan"), float("nan")
    return ContactSolution(
        t_end=tau_stop * scale, v_end=float(y_stop[1]) * v0, x_end=float(y_stop[0]) * v0 * scale,
        x_max=y_max * v0 * scale, t_max=tau_max * scale, work=float(y_stop[2]) * mass * v0**2)


@pytest.fixture
def paper_mass() -> float:
    """Mass of the paper's 10 um quartz particle (kg)."""
    return PAPER_MASS


# one parcel hitting a horizontal plate in vacuum (``plate_case``)
D = 50e-6
"""Particle diameter (m)."""
R = 0.5 * D
RHO = 2650.0
V = 76.2
"""Impact speed (m/s)."""
E_N, E_T = 0.6, 0.8
"""Constant restitution targets."""
START = 0.93e-3
"""Path length (m) from injection to the touch."""
N_STEPS = 30.0
"""``contact.steps_per_contact``."""


def plate_case(name: str, angle: float, fraction: float, walls=None,
               start=None, velocity=None, parcels=1, width=1e-30, end_time=None,
               parcel_rate=1e9, gravity=(0.0, 0.0), lead_steps=None) -> CaseConfig:
    """A parcel of ``D`` quartz at ``V`` hitting a horizontal plate at ``angle`` (deg), touching
    it at the origin, with integrator ``name`` and ``fraction`` diameters of travel per step;
    ``lead_steps``: ``contact.lead_steps`` (its default if None)."""
    b = math.radians(angle)
    vhat = np.array([0.0, -1.0]) if angle == 90 else np.array([math.cos(b), -math.sin(b)])
    if start is None:
        start = np.array([0.0, R]) - START * vhat
    run = {"diameter_fraction_per_step": fraction, "trajectories": 0}
    if end_time is not None:
        run["end_time"] = end_time
    contact = {"restitution": f"{E_N},{E_T}", "integrator": name, "steps_per_contact": N_STEPS}
    if lead_steps is not None:
        contact["lead_steps"] = lead_steps
    return CaseConfig.model_validate({
        "domain": {"x": [-1.5e-3, 1.5e-3], "y": [-1.5e-3, 1.5e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum", "gravity": list(gravity)},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": list(start), "width": width,
                      "velocity": list(V * vhat if velocity is None else velocity),
                      "parcels": parcels, "parcel_rate": parcel_rate},
        "contact": contact,
        "run": run,
        "walls": walls or [{"type": "polyline", "name": "plate",
                            "points": [[-1.4e-3, 0.0], [1.4e-3, 0.0]]}],
    })
