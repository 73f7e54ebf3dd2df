"""The ``paper`` integrator: the first-order scheme of Section VIII, kept to reproduce the
paper's Tables 1, 2 and 6.

The reading that reproduces the paper's numbers (``shared/PAPER_NOTES.md``): each step advances
the velocity with the force at the old position and velocity (explicit Euler) and the position
with the average of the old and new velocities (trapezoidal),

    v^{n+1} = v^n + dt F(x^n, v^n) / m,     x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2.

A contact begins at the first step with ``delta_n > 0``; its constants are set from the
velocity there (``v_0``), and it ends at the first step with ``delta_n <= 0``, whose velocity
is the rebound velocity. The tangential spring stretches with the tangential displacement since
onset. Work is ``-sum dt F . (v^n + v^{n+1}) / 2``, exactly the kinetic energy the scheme's
contact force removes.

The step is the law of :mod:`particle_erosion.contact.substep` (:func:`paper_substep`,
:func:`paper_work`), the one the engine's sub-step calls; this driver's own choices are the
drag rate taken again at every step, the contact opened and closed at whole steps, and the
steps in flight made by the same Euler step without contact force.
"""

from __future__ import annotations

from particle_erosion.contact.integrators.base import IntegratorBase, WallFrameState
from particle_erosion.contact.substep import contact_force, paper_substep, paper_work, total_force
from particle_erosion.events import ImpactEvent


class PaperIntegrator(IntegratorBase):
    """The paper's first-order contact scheme (see module docstring)."""

    name = "paper"

    def step(self, st: WallFrameState, dt: float) -> list[ImpactEvent]:
        """Advance ``st`` by one step ``dt``; return the event of a contact that ended."""
        events: list[ImpactEvent] = []
        overlap = self.radius - st.z
        c = self.contact
        if c is None and overlap > 0.0:
            c = self.start_contact(st)
        elif c is not None and overlap <= 0.0:
            events.append(self.finish_contact(st))
            c = None
        m = self.mass
        rate = self.drag_rate(st)  # this driver takes the drag rate again at every step
        us, uz = self.gas.velocity
        # the wall frame as the law's: normal (0, 1), tangent t = (-1, 0), stretch -(s - s_on)
        fn = ft = fcs = fcz = 0.0
        if c is not None:
            k = c.constants
            fn, ft = contact_force(k.k_n, k.eta_n, k.k_t, k.eta_t, overlap, -(st.s - c.s_on),
                                   st.vz, -st.vs)
            fcs, fcz = -ft, fn
        fs, fz = total_force(fcs, fcz, m, m * rate, us, uz, 0.0, 0.0, st.vs, st.vz)
        vs_new, vz_new, ds, dz = paper_substep(dt, m, fs, fz, st.vs, st.vz)
        if c is not None:
            c.work_n += paper_work(dt, fn, st.vz, vz_new)
            c.work_t += paper_work(dt, ft, -st.vs, -vs_new)
            c.steps += 1
            c.max_overlap = max(c.max_overlap, overlap)
        st.s += ds
        st.z += dz
        st.vs, st.vz = vs_new, vz_new
        st.t += dt
        return events
