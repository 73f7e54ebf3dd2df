"""The ``verlet`` integrator: velocity Verlet sub-stepping through the contact.

This is the usual DEM practice, kept as a baseline. The contact is sub-stepped with
``h = t_col / N`` (``N`` steps per contact). Two details make it second order rather than
first: the onset is located exactly in the flight solution (as in ``exact``), and the last
sub-step is shortened so that it ends where the overlap returns to zero (a root search on the
sub-step length). The velocity-dependent dashpot and drag are evaluated at the end-of-step
velocity, which for a linear dashpot has a closed form, instead of the half-step velocity
(the cause of LAMMPS's restitution error at low ``e``, see ``shared/peers/lammps``).

Work is the trapezoidal rule of ``-F . v`` over the sub-steps.

The sub-step is the law of :mod:`particle_erosion.contact.substep` (:func:`verlet_drift`,
:func:`verlet_kick`, :func:`verlet_work`), the one the engine's sub-step calls; this driver's
own choices are the drag rate frozen at onset (as the engine's), the overlap measured from the
position (``R - z``) and the last sub-step found by a root search on the sub-step's length.
"""

from __future__ import annotations

from scipy.optimize import brentq

from particle_erosion.contact.integrators.base import (
    ROOT_RTOL,
    ActiveContact,
    IntegratorBase,
    WallFrameState,
)
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.substep import (
    contact_force,
    damping_matrix,
    spring_force,
    total_force,
    verlet_drift,
    verlet_kick,
    verlet_work,
)
from particle_erosion.errors import require_in_range
from particle_erosion.events import ImpactEvent
from particle_erosion.gas.carrier import Gas
from particle_erosion.particles import Particle


class VerletIntegrator(IntegratorBase):
    """Velocity Verlet through the contact (see module docstring).

    Parameters
    ----------
    steps_per_contact : float
        ``N``: the contact sub-step is ``t_col / N`` (``t_col`` the closure's collision-time
        parameter), at least 1.
    """

    name = "verlet"

    def __init__(self, model: ContactModel, particle: Particle, gas: Gas,
                 particle_id: int = 0, wall_id: int = 0, steps_per_contact: float = 60.0):
        super().__init__(model, particle, gas, particle_id, wall_id)
        self.steps_per_contact = require_in_range(
            "steps_per_contact", steps_per_contact, 1.0, float("inf"), low_open=False,
            high_open=True)

    def _contact_force(self, c: ActiveContact, s: float, z: float, vs: float, vz: float):
        """The contact force ``(F_s, F_z)`` and its components ``(f_n, f_t)`` in the law's
        frame (:mod:`particle_erosion.contact.substep`: normal ``(0, 1)``, tangent
        ``(-1, 0)``, stretch ``-(s - s_on)``)."""
        k = c.constants
        fn, ft = contact_force(k.k_n, k.eta_n, k.k_t, k.eta_t, self.radius - z, -(s - c.s_on),
                               vz, -vs)
        return (-ft, fn), (fn, ft)

    def _substep(self, c: ActiveContact, st: WallFrameState, h: float):
        """One velocity-Verlet sub-step of length ``h`` from ``st`` (the law of
        :mod:`particle_erosion.contact.substep`, the engine's); returns the new state, the new
        contact force and the work increments. Does not modify ``st``."""
        k = c.constants
        m = self.mass
        mr = m * c.drag_rate
        us, uz = self.gas.velocity
        (fcs0, fcz0), (fn0, ft0) = c.force
        fs0, fz0 = total_force(fcs0, fcz0, m, mr, us, uz, 0.0, 0.0, st.vs, st.vz)
        vs_h, vz_h, ds, dz = verlet_drift(h, m, fs0, fz0, st.vs, st.vz)
        s1 = st.s + ds
        z1 = st.z + dz
        c00, c01, c11 = damping_matrix(k.eta_n, k.eta_t, 0.0, 1.0)
        ss, sz = spring_force(k.k_n, k.k_t, self.radius - z1, -(s1 - c.s_on), 0.0, 1.0)
        vs1, vz1 = verlet_kick(h, m, mr, us, uz, 0.0, 0.0, vs_h, vz_h, ss, sz, c00, c01, c11)
        force = self._contact_force(c, s1, z1, vs1, vz1)
        fn1, ft1 = force[1]
        dwn = verlet_work(h, fn0, st.vz, fn1, vz1)
        dwt = verlet_work(h, ft0, -st.vs, ft1, -vs1)
        return (s1, z1, vs1, vz1), force, dwn, dwt

    def _commit(self, c: ActiveContact, st: WallFrameState, h: float, result) -> None:
        (st.s, st.z, st.vs, st.vz), c.force, dwn, dwt = result
        c.work_n += dwn
        c.work_t += dwt
        c.steps += 1
        c.elapsed += h
        c.max_overlap = max(c.max_overlap, self.radius - st.z)
        st.t += h

    def _exit_substep(self, c: ActiveContact, st: WallFrameState, h: float) -> float:
        """Length of the sub-step from ``st`` that ends where the overlap is zero."""

        def overlap_after(hh: float) -> float:
            return self.radius - self._substep(c, st, hh)[0][1]

        return brentq(overlap_after, 0.0, h, xtol=1e-300, rtol=ROOT_RTOL)

    def step(self, st: WallFrameState, dt: float) -> list[ImpactEvent]:
        """Advance ``st`` by ``dt`` seconds; return the events of contacts that ended."""
        events: list[ImpactEvent] = []
        remaining = dt
        while remaining > 0.0:
            c = self.contact
            if c is None:
                remaining = self.fly_to_contact(st, remaining)
                c = self.contact
                if c is not None:
                    c.force = self._contact_force(c, st.s, st.z, st.vs, st.vz)
                continue
            h = min(c.constants.t_col / self.steps_per_contact, remaining)
            result = self._substep(c, st, h)
            z1 = result[0][1]
            if z1 < self.radius:
                self._commit(c, st, h, result)
                remaining -= h
                continue
            # the overlap returns to zero within this sub-step
            if c.steps > 0 and st.z < self.radius:
                h = self._exit_substep(c, st, h)
                result = self._substep(c, st, h)
            self._commit(c, st, h, result)
            st.z = self.radius
            remaining -= h
            events.append(self.finish_contact(st))
        return events
