"""State, flight and bookkeeping shared by the contact integrators.

The wall is the plane ``z = 0`` with outward normal ``+z``; the particle centre is at
``(s, z)``, so the overlap is ``delta_n = R - z`` (Eq. 15) and contact forces act while it is
positive. Between contacts the particle flies under drag toward the gas velocity ``u`` with a
relaxation rate frozen over each flight interval (exact for Stokes drag), which gives the
trajectory in closed form:

    v(t) = u + (v0 - u) exp(-r t),   x(t) = x0 + u t + (v0 - u) (1 - exp(-r t)) / r.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from scipy.optimize import brentq

from particle_erosion.contact.model import ContactConstants, ContactModel
from particle_erosion.engine.flight import free_flight
from particle_erosion.events import ImpactEvent
from particle_erosion.gas.carrier import Gas
from particle_erosion.particles import Particle

ROOT_RTOL = 4 * 2.220446049250313e-16
"""Relative tolerance of the onset and exit root searches (the smallest brentq accepts)."""


@dataclass
class WallFrameState:
    """Position ``(s, z)`` (m), velocity ``(vs, vz)`` (m/s) and time ``t`` (s) of a particle
    in the frame of a plane wall at ``z = 0``."""

    s: float
    z: float
    vs: float
    vz: float
    t: float = 0.0


@dataclass
class ActiveContact:
    """A contact in progress: its constants and what has been accumulated so far."""

    constants: ContactConstants
    t_onset: float
    s_on: float
    vs_in: float
    vz_in: float
    sign_t: float
    drag_rate: float
    elapsed: float = 0.0
    work_n: float = 0.0
    work_t: float = 0.0
    steps: int = 0
    max_overlap: float = 0.0
    force: tuple | None = field(default=None)


class IntegratorBase:
    """Shared set-up of the integrators.

    Parameters
    ----------
    model : ContactModel
        Closure and restitution targets.
    particle : Particle
    gas : Gas
        Carrier gas (density 0 for vacuum).
    particle_id, wall_id : int
        Ids written into the events.
    """

    name = "base"

    def __init__(self, model: ContactModel, particle: Particle, gas: Gas,
                 particle_id: int = 0, wall_id: int = 0) -> None:
        self.model = model
        self.particle = particle
        self.gas = gas
        self.mass = particle.mass
        self.radius = particle.radius
        self.particle_id = particle_id
        self.wall_id = wall_id
        self.contact: ActiveContact | None = None

    # -- gas -------------------------------------------------------------------------------
    def drag_rate(self, st: WallFrameState) -> float:
        """Drag relaxation rate (1/s) at the state's velocity."""
        return self.gas.rate(st.vs, st.vz, self.particle.diameter, self.particle.density)

    def fly(self, st: WallFrameState, h: float, rate: float) -> None:
        """Advance ``st`` by ``h`` seconds of contact-free flight (closed form: the engine's
        law, :func:`particle_erosion.engine.flight.free_flight`)."""
        us, uz = self.gas.velocity
        st.s, st.z, st.vs, st.vz, _ = free_flight(st.s, st.z, st.vs, st.vz, us, uz, 0.0, 0.0,
                                                  rate, h)
        st.t += h

    def onset_time(self, st: WallFrameState, h: float, rate: float) -> float | None:
        """Time within ``[0, h]`` at which the surface first touches the wall, or None.

        The gap is that of :func:`~particle_erosion.engine.flight.free_flight` (as
        :meth:`fly` flies): a root search on it where the gas has a normal velocity, its
        inverse in closed form where not (no drag: a straight line; a gas with no normal
        velocity: ``z(t) = z0 + v_z (1 - e^{-r t}) / r``)."""
        gap0 = st.z - self.radius
        if gap0 <= 0.0:
            return 0.0 if st.vz < 0.0 else None
        uz = self.gas.velocity[1]
        if rate == 0.0:
            if st.vz >= 0.0:
                return None
            t = gap0 / -st.vz
            return t if t <= h else None
        if uz == 0.0:
            if st.vz >= 0.0:
                return None
            q = gap0 * rate / -st.vz
            if q >= 1.0:
                return None
            t = -math.log1p(-q) / rate
            return t if t <= h else None

        us = self.gas.velocity[0]

        def gap(t: float) -> float:  # the gap after a flight of t: the one flight law's
            return free_flight(st.s, st.z, st.vs, st.vz, us, uz, 0.0, 0.0, rate, t)[1] - (
                self.radius)

        end = h
        # the normal velocity changes sign at most once: look for the minimum of the gap
        if (st.vz - uz) * uz < 0.0 and st.vz < 0.0:
            t_min = math.log((st.vz - uz) / -uz) / rate
            if 0.0 < t_min < h:
                end = t_min
        if gap(end) > 0.0:
            return None
        return brentq(gap, 0.0, end, xtol=1e-300, rtol=ROOT_RTOL)

    def fly_to_contact(self, st: WallFrameState, remaining: float) -> float:
        """Fly ``st`` for up to ``remaining`` seconds, stopping where the surface touches the
        wall (the contact is then opened). Returns the time left: 0 if no contact began."""
        rate = self.drag_rate(st)
        t_on = self.onset_time(st, remaining, rate)
        if t_on is None:
            self.fly(st, remaining, rate)
            return 0.0
        self.fly(st, t_on, rate)
        st.z = self.radius
        self.start_contact(st)
        return remaining - t_on

    # -- contacts --------------------------------------------------------------------------
    def start_contact(self, st: WallFrameState) -> ActiveContact:
        """Set the contact constants from the velocity at onset and open the contact."""
        v0n = -st.vz
        v0t = abs(st.vs)
        k = self.model.constants_at_onset(self.mass, self.particle.diameter, v0n, v0t)
        self.contact = ActiveContact(
            constants=k,
            t_onset=st.t,
            s_on=st.s,
            vs_in=st.vs,
            vz_in=st.vz,
            sign_t=1.0 if st.vs >= 0.0 else -1.0,
            drag_rate=self.drag_rate(st),
        )
        return self.contact

    def finish_contact(self, st: WallFrameState, max_overlap: float | None = None) -> ImpactEvent:
        """Close the open contact, with ``st`` the state just after it, and return its event."""
        c = self.contact
        assert c is not None
        k = c.constants
        self.contact = None
        return ImpactEvent(
            particle=self.particle_id,
            wall=self.wall_id,
            t_onset=c.t_onset,
            t_end=st.t,
            v_in_t=c.vs_in * c.sign_t,
            v_in_n=c.vz_in,
            v_out_t=st.vs * c.sign_t,
            v_out_n=st.vz,
            e_n_target=k.e_n,
            e_t_target=k.e_t,
            t_col=k.t_col,
            work_normal=c.work_n,
            work_tangential=c.work_t,
            max_overlap=c.max_overlap if max_overlap is None else max_overlap,
            contact_time=st.t - c.t_onset,
            steps_in_contact=c.steps,
            mass=self.mass,
            diameter=self.particle.diameter,
        )

    def step(self, st: WallFrameState, dt: float) -> list[ImpactEvent]:  # pragma: no cover
        raise NotImplementedError
