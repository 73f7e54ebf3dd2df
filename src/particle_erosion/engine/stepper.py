"""The stepper: the particles' state between steps and the compiled engine that moves it.

A :class:`Stepper` owns what the steps change (positions, velocities, contacts in
:class:`~particle_erosion.particles.ParticleArrays`, the time left in a step, the particles in
the domain, the next parcel to inject, the step ``dt``) and the buffers of the compiled
kernels (:mod:`particle_erosion.engine.kernels`: wall tables, cell grid, workspaces, event
buffer, packed parameters), all made once in its constructor. It moves the run in two ways
that take the same steps:

* :meth:`Stepper.step`, one step: injection, the gas sampled at the particles (Python), the
  pieces of every particle in one ``advance`` call (with pairs on, the pair phase first, and
  the flights clear of every wall by :func:`~particle_erosion.engine.step_helpers.fly_clear`),
  the domain's sides and the checks (compiled helpers, ``engine/step_helpers.py``);
* :meth:`Stepper.run_steps`, up to ``k_max`` whole steps in one ``run_steps`` call, where the
  carrier can be sampled inside the kernels: a uniform gas, or a carrier whose
  ``kernel_fields()`` gives its grid (:func:`~particle_erosion.gas.field.kernel_fields`).

Ended contacts are handed to ``record_events(n)`` (the run loop's event table) as the kernels
wrote them into :attr:`Stepper.ev`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from particle_erosion.contact.closures import CLOSURE_CODES
from particle_erosion.contact.collision_time import OVERLAP_RULE_CODES
from particle_erosion.contact.coulomb import TANGENTIAL_CODES
from particle_erosion.domain import SIDES
from particle_erosion.engine import layout as lay
from particle_erosion.engine import state as es
from particle_erosion.engine import step_helpers as sh
from particle_erosion.engine.build import RunParts
from particle_erosion.gas.drag import drag_rate
from particle_erosion.gas.drag_laws import rate_factors
from particle_erosion.gas.field import Carrier, kernel_fields
from particle_erosion.geometry.query import contact_features
from particle_erosion.particles import ACTIVE, ERROR, EXITED, ParticleArrays

if TYPE_CHECKING:
    from particle_erosion.config import CaseConfig

MAX_PIECES_PER_STEP = 100_000
"""Guard on the pieces (flights, contact pieces) one step may take."""

INSIDE_CHECK_EVERY = 16
"""Steps between two inside-solid checks of the particles near walls."""

COS_SAME_CONTACT = math.cos(math.radians(30.0))
"""A feature whose normal is within 30 deg of a contact slot's normal continues that contact
(or one the particle already overlapped at the piece's start); any other is a new touch."""

TOUCH_TOLERANCE = 1e-9
"""Overlap (in radii) at a piece's start below which a feature counts as not yet touched."""

BISECTIONS = 60
"""Halvings of every bisection (second touch, an overlap's return to zero, largest overlap):
the time to ``2^-60`` of the piece."""

EXPM_TAYLOR_DEGREE = 16
"""Degree of the Taylor polynomial of the matrix exponential (error ~ 0.5^17 / 17!)."""

EXPM_SCALED_NORM = 0.5
"""Inf-norm the matrix is scaled down to before the Taylor polynomial."""

EXPM_MAX_SQUARINGS = 64
"""Guard on the squarings of the matrix exponential (non-finite input)."""

ONSET_NORMAL_FLOOR = 0.05
"""Least normal speed, as a fraction of the speed, from which the constants of a contact in a
corner are set (a grazing touch still gets a finite impact angle)."""

def corner_reason(kn) -> str:
    """The reason a particle the compiled engine ``kn`` (``engine.kernels``) found jammed is
    flagged with."""
    return (f"jammed in a corner: on two walls for more than {kn.CORNER_COLLISION_TIMES:g} "
            f"collision times of pieces, or {kn.NO_PROGRESS_PIECES} pieces of no length in a "
            "row")


def error_reasons(kn) -> dict[int, str]:
    """The kernels' error codes (``engine.kernels.ERR_*``) and the reasons the run records."""
    return {kn.ERR_OVERDAMPED: "drag over-damps the contact",
            kn.ERR_PIECES: f"more than {MAX_PIECES_PER_STEP} pieces in one step",
            kn.ERR_NONFINITE: "non-finite position or velocity",
            kn.ERR_INSIDE: "centre inside a solid wall",
            kn.ERR_GAS: "outside the gas field",
            kn.ERR_CORNER: corner_reason(kn)}


class Stepper:
    """The stepping state and the compiled engine's buffers of one run (module docstring).

    Parameters
    ----------
    cfg : CaseConfig
    parts : RunParts
        The built run (:func:`~particle_erosion.engine.build.build_run`).
    p : ParticleArrays
        The particles (changed in place).
    state : RunState
        The run's counters (time, step, errors, exits), changed in place.
    record_events : callable
        ``record_events(n)`` records the first ``n`` events of :attr:`ev`.
    """

    def __init__(self, cfg: CaseConfig, parts: RunParts, p: ParticleArrays, state,
                 record_events: Callable[[int], None]) -> None:
        from particle_erosion.engine import kernels as kn

        self.cfg = cfg
        self.kn = kn
        self.domain, self.gas, self.gravity = parts.domain, parts.gas, parts.gravity
        self.carrier: Carrier = parts.carrier
        self.model = parts.model
        self.steps_per_contact, self.integrator = parts.steps_per_contact, parts.integrator
        self.lead_steps = parts.lead_steps
        self.plan, self.injection_speed = parts.plan, parts.injection_speed
        self.walls, self.grid = parts.walls, parts.grid
        self.p = p
        self.state = state
        self.record_events = record_events
        self.lead = np.zeros(p.n)
        """This step's lead cap of each particle (s): ``lead_steps dt``, 0 where the gas moves
        or gravity acts (a forced contact stops at each step's end, where its forcing is
        sampled again)."""
        self.dt_params = self._time_step_params()
        """The time-step choice's inputs (``DT_*``), made anew where they change: a new case
        (:meth:`set_cfg`) or gas field (:meth:`set_carrier`)."""
        self.dt = self.choose_dt()
        self.remaining = np.zeros(p.n)
        """Time (s) each particle has left in the current step; after the step 0, or minus
        the lead of a particle whose contact ran past the step's end (``contact.lead_steps``)."""
        self.next_inject = 0
        self.active = np.zeros(0, dtype=np.int64)
        """The particles in the domain (kept up to date by :meth:`active_indices`)."""
        self._uniform_sampled = False
        self.stress: Carrier | None = None
        """Resolved-stress field ``div(tau)`` (N/m^3, Eq. 8) sampled like the gas velocity, or
        None: the force ``V_p div(tau)`` of Eq. (10) on the particles."""
        self.dt_cap: float | None = None
        """Upper bound on the next step (s), set while sub-cycling to a gas step's end."""
        self.moving: tuple[int, int] | None = None
        """(step, particles still moving after it), as the fused steps count them."""
        self._make_buffers()
        self.pairs = None
        self._clear: tuple[np.ndarray, ...] | None = None
        """The pair path's carried clearances (:meth:`_fly_clear`), made at its first step."""
        if cfg.collisions.enabled:  # (imported here: collisions off load none of it)
            from particle_erosion.engine.pairs import PairPhase

            self.pairs = PairPhase(cfg, p.n, self.domain, self.steps_per_contact)
        """The pair phase of each step (``engine/pairs.py``), with collisions on."""

    def _make_buffers(self) -> None:
        """The compiled calls' inputs and workspace, kept from one call to the next."""
        kn = self.kn
        walls = self.walls.collision
        self.tables = kn.wall_tables(walls)
        r_max = float(self.p.radius.max())
        cell = max(r_max, float(np.median(walls.length)))
        self.cells = kn.CellGrid(walls, self.grid.lower, self.grid.upper, cell, r_max * 1.001)
        t = self.tables
        self.wall_of = np.array(self.walls.primary.wall_index, dtype=np.int64)  # (writable:
        # a read-only array is another type, and the kernels another signature)
        n_seg = t["a"].shape[0]
        # (advance's workspace is the tail of run_steps')
        self.run_ws = kn.run_workspace(self.p.n, n_seg)
        self.adv_ws = self.run_ws[-2:]
        # blocks of events, a row per field in each (the rows become the event table's columns)
        rows = kn.EVENTS_PER_PARTICLE * self.p.n + 128
        self.ev = np.zeros((-(-rows // kn.EVENT_BLOCK), lay.EVENT_FIELDS, kn.EVENT_BLOCK))
        n = self.p.n
        g = self.gas
        d = self.p.diameter
        self.drag_k = np.empty((n, lay.DRAG_K_FIELDS))  # the factors of the drag rate
        rate_factors(float(g.density), float(g.viscosity), np.full(n, float(self.plan.density)),
                     np.ascontiguousarray(d, dtype=float), self.drag_k[:, lay.DRAG_K_RE],
                     self.drag_k[:, lay.DRAG_K_STOKES])
        self.act_buf = np.zeros(n, dtype=np.int64)
        self.side_buf = np.zeros(n, dtype=np.int64)  # the particles outside the box (boundaries)
        self.no_known = np.empty((0, lay.KNOWN_FIELDS))  # advance's hits: none (Stepper.step)
        self.no_grid = (np.zeros(lay.GRID_PARAMS), np.zeros((1, 1)))  # GasGrid off
        self.log_re = np.full((n, lay.LOG_RE_FIELDS), np.nan)  # run_steps' ln Re, kept
        self.err = np.zeros((n + 1, lay.ERROR_FIELDS), dtype=np.int64)
        self.plan_clear = (self.grid.lower_bound(self.plan.position)
                           >= self.p.radius).astype(np.int64)
        dm = self.domain
        self.bounds = np.array([dm.xmin, dm.xmax, dm.ymin, dm.ymax], dtype=float)
        polys = [np.asarray(w.points, dtype=float) for w in walls.walls if w.closed]
        self.poly_pts = (np.ascontiguousarray(np.concatenate(polys)) if polys
                         else np.zeros((0, 2)))
        self.poly_start = np.concatenate([[0], np.cumsum([len(q) for q in polys])]
                                         ).astype(np.int64)
        codes = {"inlet": kn.SIDE_INLET, "outlet": kn.SIDE_OUTLET,
                 "symmetry": kn.SIDE_SYMMETRY, "periodic": kn.SIDE_PERIODIC,
                 "wall": kn.SIDE_WALL}
        self.sides = np.array([codes[getattr(dm, s)] for s in SIDES], dtype=np.int64)
        self._make_containers()

    def _make_containers(self) -> None:
        """The kernels' named containers (:mod:`particle_erosion.engine.state`) of the buffers
        above and the particles' arrays, made once: the kernels change the arrays in place."""
        kn, p, t, c, m = self.kn, self.p, self.tables, self.cells, self.model
        self.walls_k = es.Walls(
            a=t["a"], b=t["b"], tang=t["tang"], normal=t["normal"], length=t["length"],
            seg_closed=t["seg_closed"], end_vertex=t["end_vertex"], vert=t["vert"],
            v_in=t["v_in"], v_out=t["v_out"], v_closed=t["v_closed"], n_mid=t["n_mid"],
            element_of=np.array(self.walls.element, dtype=np.int64), wall_of=self.wall_of)
        """The walls as the kernels read them."""
        self.dist_k = es.DistanceField(self.grid.distance, self.grid.lower,
                                       float(self.grid.spacing))
        """The walls' distance grid."""
        self.cells_k = es.Cells(c.lower, c.cell, c.nx, c.ny, c.start, c.items)
        """The cell grid of candidate segments."""
        self.parts_k = es.Particles(
            x=p.x, v=p.v, diam=p.diameter, mass=p.mass, density=float(self.plan.density),
            status=p.status, remaining=self.remaining, drag_k=self.drag_k,
            t_inject=p.t_inject, exit_side=p.exit_side)
        """The particles' state."""
        self.con_k = es.Contacts(
            in_contact=p.in_contact, slots=p.c_slots, element=p.c_element, wall=p.c_wall,
            normal=p.c_normal, stretch=p.c_stretch, v_in=p.c_v_in, n_in=p.c_n_in,
            x_in=p.c_x_in, steps=p.c_steps, cf=p.cf)
        """The particles' contact slots."""
        self.gas_k = es.Gas(
            u=p.u_gas, eps=p.eps_f, grav=self.gravity, density=float(self.gas.density),
            viscosity=float(self.gas.viscosity),
            drag_law=int(kn.DRAG_LAW_CODES[self.gas.drag_law]),
            uniform=int(self._uniform_sampled))
        """The gas at the particles (``uniform`` follows :attr:`uniform_sampled`)."""
        rest_kind, rest_tab = kn.restitution_table(m.restitution)
        mu_f = self.cfg.contact.friction_coefficient
        self.model_k = es.Model(
            closure=CLOSURE_CODES[m.closure], rest_kind=int(rest_kind), rest_tab=rest_tab,
            overlap_frac=float(m.max_overlap_fraction or 0.0),
            t_col_fixed=float(m.collision_time or 0.0),
            overlap_rule=OVERLAP_RULE_CODES[m.overlap_rule],
            steps_per_contact=float(self.steps_per_contact),
            integrator=kn.INTEGRATOR_CODES[self.integrator], cos_same=COS_SAME_CONTACT,
            touch_tol=TOUCH_TOLERANCE, bisections=BISECTIONS, onset_floor=ONSET_NORMAL_FLOOR,
            expm_degree=EXPM_TAYLOR_DEGREE, expm_norm=EXPM_SCALED_NORM,
            expm_squarings=EXPM_MAX_SQUARINGS,
            friction=math.inf if mu_f is None else float(mu_f),  # (no cap: inf)
            tangential=TANGENTIAL_CODES[self.cfg.contact.tangential])
        """The contact model and the rules of the pieces."""
        self.plan_k = es.Plan(self.plan.time, self.plan.position, self.plan.velocity,
                              self.plan_clear)
        """The injection plan."""
        self.sides_k = es.Sides(self.bounds, self.sides, self.poly_pts, self.poly_start)
        """The domain's sides and the closed walls' polygons."""

    @property
    def uniform_sampled(self) -> bool:
        """Whether the uniform gas has been sampled into every particle's row (then only row
        0 is read: ``Gas.uniform``)."""
        return self._uniform_sampled

    @uniform_sampled.setter
    def uniform_sampled(self, value: bool) -> None:
        self._uniform_sampled = bool(value)
        self.gas_k = self.gas_k._replace(uniform=int(self._uniform_sampled))

    # -- the time step ---------------------------------------------------------------------------
    def _time_step_params(self) -> np.ndarray:
        """The inputs ``dtp`` (``DT_*``) of the time-step choice (``engine.driver._choose_dt``)."""
        r = self.cfg.run
        dtp = np.zeros(lay.DT_PARAMS)
        dtp[lay.DT_DIAMETER_FRACTION] = r.diameter_fraction_per_step
        dtp[lay.DT_D_MIN] = float(self.plan.diameter.min())
        dtp[lay.DT_VACUUM] = 1.0 if self.gas.is_vacuum else 0.0
        dtp[lay.DT_GAS_MAX_SPEED] = self.carrier.max_speed()
        dtp[lay.DT_RHO_F] = float(self.gas.density)
        dtp[lay.DT_MU] = float(self.gas.viscosity)
        dtp[lay.DT_DRAG] = float(self.kn.DRAG_LAW_CODES[self.gas.drag_law])
        dtp[lay.DT_RHO_P] = float(self.plan.density)
        dtp[lay.DT_DRAG_TIME_FRACTION] = r.drag_time_fraction
        dtp[lay.DT_END_TIME] = r.end_time if r.end_time is not None else 0.0
        return dtp

    def choose_dt(self, speed: float | None = None) -> float:
        """``dt = min(f_d d_min / v_max, f_tau / r_max)``: a fraction of the smallest diameter
        per step at the largest speed, and a fraction of the shortest drag time (the drag law
        at ``eps_f = 1`` and the smallest diameter, at the larger of ``speed`` and the gas's
        largest speed). The compiled choice that the fused steps take, ``speed`` by default
        the injection speed."""
        if speed is None:
            speed = self.injection_speed
        return float(self.kn._choose_dt(float(speed), self.dt_params))

    def set_cfg(self, cfg: CaseConfig) -> None:
        """Replace the case (a changed ``run`` table reaches the next steps' time step)."""
        self.cfg = cfg
        self.dt_params[:] = self._time_step_params()

    def adapt_dt(self) -> None:
        """Re-choose ``dt`` from the fastest particle in the domain (and the injection speed
        while particles are still to come)."""
        p = self.p
        act = self.active_indices()
        speed = float(sh.largest_speed_hypot(act, p.v)) if act.size else 0.0
        if self.next_inject < p.n:
            speed = max(speed, self.injection_speed)
        gas = self.carrier.max_speed()
        self.dt = self.choose_dt(max(speed, gas, self.cfg.run.stall_speed))
        if self.dt_cap is not None:
            self.dt = min(self.dt, self.dt_cap)

    def set_carrier(self, carrier: Carrier) -> None:
        """Replace the gas field; it is sampled at the start of the next step (and its largest
        speed bounds the compiled steps' ``dt`` from then on)."""
        self.carrier = carrier
        self.uniform_sampled = False
        self.dt_params[:] = self._time_step_params()
        self.dt = self.choose_dt(max(self.injection_speed, carrier.max_speed()))

    @property
    def fused(self) -> bool:
        """Whether whole steps can run in one compiled call: no resolved stress, no pair
        contacts (their phase runs in :meth:`step`), and a gas the kernels sample themselves
        (uniform, or one that gives its ``kernel_fields``)."""
        return self.stress is None and self.pairs is None and (self.carrier.uniform
                                        or kernel_fields(self.carrier) is not None)

    # -- helpers ---------------------------------------------------------------------------------
    def _drag(self, idx: np.ndarray) -> np.ndarray:
        if self.gas.is_vacuum or idx.size == 0:
            return np.zeros(idx.size)
        slip = np.hypot(*(self.p.u_gas[idx] - self.p.v[idx]).T)
        return drag_rate(self.gas.drag_law, slip, self.p.diameter[idx], self.plan.density,
                         self.gas.density, self.gas.viscosity, self.p.eps_f[idx])

    def inject(self, t0: float, t1: float) -> None:
        """The parcels of the injection plan due in ``[t0, t1)`` enter the domain."""
        i0 = self.next_inject
        i1 = int(np.searchsorted(self.plan.time, t1, side="left"))
        if i1 <= i0:
            return
        new = np.arange(i0, i1)
        p = self.p
        p.status[new] = ACTIVE
        p.x[new] = self.plan.position[new]
        p.v[new] = self.plan.velocity[new]
        p.t_inject[new] = self.plan.time[new]
        self.remaining[new] = t1 - np.maximum(self.plan.time[new], t0)
        inside = self.grid.lower_bound(p.x[new]) < p.radius[new]
        if np.any(inside):
            cf = contact_features(p.x[new[inside]], p.radius[new[inside]],
                                  self.walls.collision)
            bad = new[inside][np.unique(cf.particle)]
            self.flag(bad, "injected overlapping a wall")
        self.next_inject = i1
        self.active = np.concatenate([self.active, new[p.status[new] == ACTIVE]])

    def sample_gas(self, idx: np.ndarray) -> None:
        """The carrier's gas velocity and volume fraction at particles ``idx``, frozen over
        the step; a particle where the field is not defined (NaN) is flagged."""
        if idx.size == 0:
            return
        p = self.p
        if self.carrier.uniform and self.uniform_sampled and self.stress is None:
            return
        u, eps = self.carrier.sample(p.x[idx])
        p.u_gas[idx] = u
        p.eps_f[idx] = eps
        if self.carrier.uniform and self.stress is None:  # the same everywhere: fill once
            p.u_gas[:] = u[0]
            p.eps_f[:] = eps[0]
            self.uniform_sampled = True
            return
        bad = ~(np.isfinite(u).all(axis=1) & np.isfinite(eps))
        if self.stress is not None and not self.gas.is_vacuum:
            a = self.stress.sample(p.x[idx])[0] / self.plan.density
            rate = self._drag(idx)
            ok = (rate > 0.0) & np.isfinite(a).all(axis=1)
            p.u_gas[idx[ok]] += a[ok] / rate[ok, None]
        if np.any(bad):
            self.flag(idx[bad], "outside the gas field")

    def forced(self, idx) -> np.ndarray:
        """Whether the contacts of particles ``idx`` are forced: the gas moves at the particle
        or gravity acts (their impulse is first order in a piece)."""
        return np.any(self.p.u_gas[idx] != 0.0, axis=1) | bool(np.any(self.gravity != 0.0))

    def has_time(self, idx) -> np.ndarray:
        """Whether particles ``idx`` (indices or a slice) move further in this step: time
        left, or a contact that may still run into its lead (``contact.lead_steps``)."""
        r = self.remaining[idx]
        return (r > 0.0) | (self.p.in_contact[idx] & (r > -self.lead[idx]))

    def flag(self, idx: np.ndarray, why: str) -> None:
        """Particles ``idx`` are in error (``why``): out of the run, their ids recorded."""
        if idx.size == 0:
            return
        self.p.status[idx] = ERROR
        self.p.in_contact[idx] = False
        self.p.c_slots[idx] = 0
        self.remaining[idx] = 0.0
        self.state.errors.extend((int(i), why) for i in idx)

    def active_indices(self) -> np.ndarray:
        """Indices of the particles in the domain, kept up to date in O(active) per call."""
        act = self.active
        if sh.count_inactive(act, self.p.status):
            act = act[self.p.status[act] == ACTIVE]
            self.active = act
        return act

    def stalled_among(self, act: np.ndarray) -> np.ndarray:
        """Which of particles ``act`` are slower than ``run.stall_speed``."""
        p = self.p
        return np.hypot(p.v[act, 0], p.v[act, 1]) < self.cfg.run.stall_speed

    @property
    def finished(self) -> bool:
        """All parcels injected and none left moving in the domain (stalled particles stay
        and are counted as in the domain), or past ``run.end_time``."""
        if self.cfg.run.end_time is not None and self.state.time >= self.cfg.run.end_time:
            return True
        if self.next_inject < self.p.n:
            return False
        if self.moving is not None and self.moving[0] == self.state.step:
            return self.moving[1] == 0
        act = self.active_indices()
        return bool(sh.all_slower(act, self.p.v, float(self.cfg.run.stall_speed)))

    # -- one step --------------------------------------------------------------------------------
    def _clearances(self) -> tuple[np.ndarray, ...]:
        """The carried clearances of :meth:`_fly_clear` (x, y of the position each holds for,
        NaN: none; the bound, m) and its list of the others, made at the first call."""
        if self._clear is None:
            n = self.p.n
            self._clear = (np.full(n, np.nan), np.full(n, np.nan), np.zeros(n),
                           np.zeros(n, dtype=np.int64))
        return self._clear

    def _fly_clear(self, active: np.ndarray) -> np.ndarray:
        """The particles ``active`` with time left in the step: the free flights that cannot
        reach a wall taken here (``engine.step_helpers.fly_clear``: ``advance``'s flight, to
        the same bits), the others returned for :meth:`advance` (in the order of
        ``active``)."""
        p, g = self.p, self.gas_k
        cx, cy, clear, live = self._clearances()
        d = self.dist_k
        n = sh.fly_clear(active, p.x, p.v, self.remaining, p.in_contact, self.lead,
                              self.drag_k, g.u, g.eps, g.uniform, g.grav, g.density,
                              g.drag_law, p.diameter, d.values, d.lower, d.spacing, cx, cy,
                              clear, live)
        return live[:n]

    def advance(self, idx: np.ndarray) -> None:
        """The pieces of particles ``idx`` to the end of the step (one ``advance`` call)."""
        p = self.p
        n_ev = self.kn.advance(
            idx, self.state.time + self.dt, self.parts_k, self.con_k, self.gas_k, self.model_k,
            self.walls_k, self.dist_k, self.cells_k, self.ev, 0, MAX_PIECES_PER_STEP,
            self.no_known, self.lead_steps * self.dt, *self.adv_ws)
        if n_ev > self.ev.shape[0] * self.ev.shape[2]:  # (advance writes no further)
            raise RuntimeError("event buffer overflow")  # pragma: no cover
        if n_ev < 0:
            bad = np.array([-1 - n_ev])
            self.flag(bad, f"more than {MAX_PIECES_PER_STEP} pieces in one step")
            return
        if n_ev:
            self.record_events(n_ev)
        # (``advance`` sets ERROR only there, and on a jam; the lead may leave no time in the
        # step)
        err = idx[p.status[idx] == ERROR]
        jammed = self.remaining[err] == self.kn.JAMMED
        self.flag(err[jammed], corner_reason(self.kn))
        self.flag(err[~jammed], "drag over-damps the contact")

    def step(self) -> None:
        """Advance every particle by one time step (re-chosen from the current speeds)."""
        self.adapt_dt()
        t0 = self.state.time
        t1 = t0 + self.dt
        act = self.active_indices()
        # a particle whose contact ran past the last step's end waits out its lead
        sh.start_step(act, self.remaining, float(self.dt))
        self.inject(t0, t1)
        active = self.active_indices()
        self.sample_gas(active)
        active = self.active_indices()
        if self.lead_steps > 0.0:  # (np.where(self.forced(slice(None)), 0, lead_steps dt))
            sh.set_lead(self.p.u_gas, self.gravity, self.lead_steps * self.dt, self.lead)
        self.state.particle_steps += int(active.size)
        if self.pairs is not None:
            rows = self.pairs.step(self.p, active, t0, self.dt, self.remaining, self.dist_k,
                                   self.walls_k, self.model_k, self._clearances())
            if rows is not None:  # wall members of pair contacts: wall impact events
                blk = self.ev.shape[2]
                for k, row in enumerate(rows):
                    self.ev[k // blk, :, k % blk] = row
                self.record_events(rows.shape[0])
        if self.pairs is None:
            live = active[self.has_time(active)].astype(np.int64)
        else:  # the free flights clear of every wall here, the others by advance
            live = self._fly_clear(active)
        self.advance(live)
        self.boundaries()
        self.check()
        self.state.time = t1
        self.state.step += 1

    def boundaries(self) -> None:
        """The domain's sides act on the particles in flight."""
        p = self.p
        act = self.active_indices()
        # only those outside the box: Domain.apply changes no other (each particle alone)
        idx = self.side_buf[:sh.outside(act, p.in_contact, p.x, self.bounds, self.side_buf)]
        hold = None if self.pairs is None or idx.size == 0 else self.pairs.open_bodies(p.n)
        gone = self.domain.apply(p.x, p.v, idx, hold)
        for side, sel in gone.items():
            p.status[sel] = EXITED
            p.exit_side[sel] = SIDES.index(side)
            self.state.exits[side] += int(sel.size)

    def check(self) -> None:
        """Flag impossible states: non-finite values (every step), and centres inside a solid
        (every :data:`INSIDE_CHECK_EVERY` steps and at the end)."""
        p = self.p
        act = self.active_indices()
        if not sh.all_finite(act, p.x, p.v):
            finite = np.isfinite(p.x[act]).all(axis=1) & np.isfinite(p.v[act]).all(axis=1)
            self.flag(act[~finite], "non-finite position or velocity")
        if self.state.step % INSIDE_CHECK_EVERY and not self.finished:
            return
        act = self.active_indices()
        near = act[self.grid.lower_bound(p.x[act]) < p.radius[act]]
        if near.size:
            inside = near[self.grid.inside_solid(p.x[near])]
            self.flag(inside, "centre inside a solid wall")

    def check_inside(self) -> np.ndarray:
        """Flag the particles near a wall whose centre is inside a solid; returns them."""
        p = self.p
        act = self.active_indices()
        near = act[self.grid.lower_bound(p.x[act]) < p.radius[act]]
        inside = near[self.grid.inside_solid(p.x[near])] if near.size else near
        self.flag(inside, "centre inside a solid wall")
        return inside

    # -- whole steps in one call -----------------------------------------------------------------
    def gas_grid(self) -> es.GasGrid:
        """``run_steps``' grid carrier (``GasGrid``), from the carrier's ``kernel_fields`` at
        this call (its arrays as they are now); off for a carrier without."""
        fields = kernel_fields(self.carrier)
        if fields is None:
            return es.GasGrid(0, self.no_grid[0], self.no_grid[1], self.no_grid[1],
                              self.no_grid[1])
        return es.GasGrid(1, fields.params, fields.u, fields.v, fields.eps_f)

    def run_steps(self, k_max: int, next_out: float, trajectory_ids: np.ndarray
                  ) -> tuple[int, np.ndarray]:
        """Up to ``k_max`` steps in one compiled call; returns the steps done (0: the next
        step must be :meth:`step`, it injects a parcel near a wall) and the positions of the
        particles ``trajectory_ids`` after each (NaN where not in the domain)."""
        kn = self.kn
        p = self.p
        if self.carrier.uniform and not self.uniform_sampled:
            self.sample_gas(np.arange(min(p.n, 1)))
        act = self.active_indices()
        self.act_buf[:act.size] = act
        st_f = np.zeros(lay.ST_FLOATS)
        st_f[lay.ST_TIME], st_f[lay.ST_DT] = self.state.time, self.dt
        st_i = np.zeros(lay.ST_INTS, dtype=np.int64)
        st_i[lay.ST_STEP] = self.state.step
        st_i[lay.ST_PARTICLE_STEPS] = self.state.particle_steps
        st_i[lay.ST_NEXT_PARCEL] = self.next_inject
        st_i[lay.ST_ACTIVE] = act.size
        st_i[lay.ST_MOVING] = -1
        run_p = es.RunParams(
            injection_speed=float(self.injection_speed),
            stall_speed=float(self.cfg.run.stall_speed), next_output=float(next_out),
            check_every=INSIDE_CHECK_EVERY, block=kn.HOT_BLOCK,
            lead_steps=float(self.lead_steps), max_pieces=MAX_PIECES_PER_STEP)
        exits = np.zeros(4, dtype=np.int64)
        traj = np.empty((k_max, trajectory_ids.size, 2))
        rec = es.Record(exits, np.asarray(trajectory_ids, dtype=np.int64), traj, self.err)
        done, stop, self.ev = kn.run_steps(
            k_max, st_f, st_i, self.act_buf, self.dt_params, run_p, self.plan_k, self.sides_k,
            rec, self.parts_k, self.con_k, self.gas_k, self.model_k, self.walls_k, self.dist_k,
            self.cells_k, self.gas_grid(), self.ev, self.log_re, self.run_ws)
        self.state.time, self.dt = float(st_f[lay.ST_TIME]), float(st_f[lay.ST_DT])
        self.state.step = int(st_i[lay.ST_STEP])
        self.state.particle_steps = int(st_i[lay.ST_PARTICLE_STEPS])
        self.next_inject = int(st_i[lay.ST_NEXT_PARCEL])
        self.active = self.act_buf[:st_i[lay.ST_ACTIVE]].copy()
        for side, count in zip(SIDES, exits, strict=True):
            self.state.exits[side] += int(count)
        n_err = int(st_i[lay.ST_ERRORS])
        if n_err:
            reasons = error_reasons(kn)
            err = self.err[:n_err]
            self.state.errors.extend(
                (int(i), reasons[int(code)]) for i, code in zip(
                    err[:, lay.ERROR_PARTICLE], err[:, lay.ERROR_CODE], strict=True))
        n_ev = int(st_i[lay.ST_EVENTS])
        if n_ev:
            self.record_events(n_ev)
        self.moving = (self.state.step, int(st_i[lay.ST_MOVING]))
        if done and self.finished and (self.state.step - 1) % INSIDE_CHECK_EVERY:
            flagged = self.check_inside()  # and at the end (as Stepper.check)
            if flagged.size:
                self.moving = None
                if trajectory_ids.size:
                    traj[done - 1][np.isin(trajectory_ids, flagged)] = np.nan
        return int(done), traj
