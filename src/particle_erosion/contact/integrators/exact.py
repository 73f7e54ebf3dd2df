"""The ``exact`` integrator: the closed-form contact solution with the exact onset time.

Within a time step the particle flies (closed form under frozen-rate drag) until the moment its
surface touches the wall, found from the flight solution; from there the contact follows the
analytic solution of the linear spring-dashpot (Eqs. 25, 30) until the overlap returns to zero
at ``t_c = pi / Omega_n``, where the velocity is exactly ``(e_T v_0t, e_N v_0n)``; the rest of
the step is flight again. A step may hold any number of these pieces, so the result does not
depend on the step size, including steps longer than the contact.

Drag during the contact, at the rate frozen at onset, enters the closed form as extra damping
``r / 2`` on both axes (``contact/analytic.py``), which is exact for a stagnant gas: the
recovered restitution is then that of the spring-dashpot plus drag, lower than the target by a
relative ``r t_c / 2`` or so (about 2.5e-4 for the paper's 10 um particle in air). A moving gas
adds its constant forcing ``r u`` as an impulse ``r u t_c`` at the end of the contact (first
order in ``r t_c``). Without gas the recovered ``e_N`` and ``e_T`` equal their targets to
round-off.
"""

from __future__ import annotations

import math

from particle_erosion.contact.analytic import (
    contact_works,
    normal_overlap,
    normal_work,
    tangential_displacement,
    tangential_work,
)
from particle_erosion.contact.collision_time import max_overlap
from particle_erosion.contact.integrators.base import IntegratorBase, WallFrameState
from particle_erosion.contact.propagator import drag_damping
from particle_erosion.events import ImpactEvent


class ExactIntegrator(IntegratorBase):
    """Closed-form contact integrator (see module docstring)."""

    name = "exact"

    def _contact_path(self):
        """``(psi_n, omega_n, duration)`` of the open contact, with the drag's damping."""
        c = self.contact
        k = c.constants
        if c.drag_rate == 0.0:
            return k.psi_n, k.omega_n, k.duration
        psi, omega2 = drag_damping(k.psi_n, k.omega_n, c.drag_rate)
        if omega2 <= 0.0:
            raise ValueError(
                f"drag rate {c.drag_rate:g} 1/s over-damps the contact (omega_n "
                f"{k.omega_n:g} rad/s): the time scales of drag and contact are not separated")
        omega = math.sqrt(omega2)
        return psi, omega, math.pi / omega

    def _place_in_contact(self, st: WallFrameState, elapsed: float) -> None:
        c = self.contact
        k = c.constants
        psi, omega, _ = self._contact_path()
        delta, rate = normal_overlap(elapsed, k.v0n, psi, omega)
        dt_t, vt = tangential_displacement(elapsed, k.v0t, k.psi_t, c.drag_rate)
        st.z = self.radius - float(delta)
        st.vz = -float(rate)
        st.s = c.s_on + c.sign_t * float(dt_t)
        st.vs = c.sign_t * float(vt)

    def _end_contact(self, st: WallFrameState) -> float:
        """Put ``st`` at the end of the open contact; return the contact's duration."""
        c = self.contact
        k = c.constants
        r = c.drag_rate
        psi, omega, duration = self._contact_path()
        if r == 0.0:
            e_n = math.exp(-k.psi_n * k.duration)
            x_t = k.psi_t * k.duration
            e_t = math.exp(-x_t) * (1.0 - x_t)
            d_t, _ = tangential_displacement(duration, k.v0t, k.psi_t)
            c.work_n = float(normal_work(self.mass, k.v0n, e_n))
            c.work_t = float(tangential_work(self.mass, k.v0t, e_t))
            vt = e_t * k.v0t
        else:
            e_n = math.exp(-psi * duration)
            d_t, vt = tangential_displacement(duration, k.v0t, k.psi_t, r)
            c.work_n, c.work_t = contact_works(duration, k.v0n, psi, omega, k.eta_n,
                                               k.v0t, k.psi_t, k.k_t, k.eta_t, r)
        st.s = c.s_on + c.sign_t * float(d_t)
        st.z = self.radius
        st.vz = e_n * k.v0n
        st.vs = c.sign_t * float(vt)
        if r > 0.0:  # forcing by a moving gas, as an impulse (module docstring)
            us, uz = self.gas.velocity
            st.vs += r * us * duration
            st.vz += r * uz * duration
        return duration

    def step(self, st: WallFrameState, dt: float) -> list[ImpactEvent]:
        """Advance ``st`` by ``dt`` seconds; return the events of contacts that ended."""
        events: list[ImpactEvent] = []
        remaining = dt
        counted = False
        while remaining > 0.0:
            c = self.contact
            if c is None:
                remaining = self.fly_to_contact(st, remaining)
                continue
            if not counted:
                c.steps += 1
                counted = True
            duration = self._contact_path()[2]
            left = duration - c.elapsed
            if remaining < left:
                c.elapsed += remaining
                st.t += remaining
                self._place_in_contact(st, c.elapsed)
                break
            psi, omega, _ = self._contact_path()
            self._end_contact(st)
            st.t += left
            remaining -= left
            events.append(self.finish_contact(
                st, max_overlap=float(max_overlap(c.constants.v0n, psi, omega))))
            counted = False
        return events
