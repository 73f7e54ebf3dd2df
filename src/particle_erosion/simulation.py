"""The ensemble time loop: streams of particles through a 2D domain with walls.

One time step ``dt`` is chosen from the flight (a fraction of the smallest diameter per step,
a fraction of the shortest drag time), not from the contact: with the ``exact`` contact
integrator a contact's result does not depend on the step. Within a step each particle's time
budget is spent in pieces by the compiled engine (:mod:`particle_erosion.engine.kernels`):

* **flight** under drag, in closed form; the swept test finds the first moment the particle's
  *surface* touches a wall on the way, so nothing tunnels through a thin wall at any step
  size; the particle stops there and its contact begins.
* **contact**: the normal and tangential oscillators are propagated exactly (or sub-stepped by
  the ``paper`` and ``verlet`` integrators) with the contact normal frozen over a piece of at
  most ``t_col / steps_per_contact``; between pieces the closest wall feature (face or vertex)
  is found again, so the normal turns with a curved wall. The contact ends when the overlap
  returns to zero; its event is recorded.

After every step the domain's sides act (periodic, symmetry, inlet/outlet), and particles in an
impossible state (centre inside a solid, non-finite) are flagged as errors with their ids.
The engine is checked against independent references (closed forms, the single-impact model,
``contact.verlet_reference``, ``scipy.integrate.solve_ivp``): ``docs/architecture.md``.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from particle_erosion.config import CaseConfig
from particle_erosion.domain import SIDES
from particle_erosion.engine import layout as lay
from particle_erosion.engine.build import build_run
from particle_erosion.engine.stepper import Stepper
from particle_erosion.erosion.work_model import work_erosion_columns
from particle_erosion.events import EventTable
from particle_erosion.gas.field import Carrier
from particle_erosion.geometry.case_walls import CaseWalls
from particle_erosion.injection import InjectionPlan
from particle_erosion.particles import ACTIVE, PENDING, ParticleArrays
from particle_erosion.tracks import TrackRecorder, polylines, track_ids

NORMAL_IMPACT_TOLERANCE = 1e-9
"""An impact whose tangential speed is below this fraction of its speed is normal (round-off
of a head-on hit): its e_T is undefined (NaN)."""

FUSED_STEPS = 256
"""Most steps one compiled call runs (without a progress callback): Ctrl-C is seen between
calls, so a call stays well under a second."""

EVENT_HANDOVER = 4
"""The compiled path's event buffer is handed to the event table (and a new one made) where a
call's events fill at least 1 / ``EVENT_HANDOVER`` of it; fewer are copied out of it. The
buffer is written from its start, so the part past its events is not mapped into memory
(``np.zeros``, whose pages the system maps as they are written)."""

PARTICLE_STATE = ("x", "v", "status", "t_inject", "exit_side", "in_contact", "c_slots",
                  "c_element", "c_wall", "c_steps", "cf", "c_normal", "c_stretch", "c_v_in",
                  "c_n_in", "c_x_in", "impacts", "u_gas", "eps_f")
"""The :class:`~particle_erosion.particles.ParticleArrays` a checkpoint keeps (the diameters
and masses come again from the injection plan)."""

LEDGER_FIELDS = ("time", "injected", "active", "exited", "deposited", "error")


@contextlib.contextmanager
def deferred_interrupt():
    """Hold back Ctrl-C (SIGINT) until the block is done, then raise KeyboardInterrupt: a
    compiled call and the bookkeeping after it are never cut apart (outside the main thread,
    or with a non-default handler, nothing is changed)."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    hit = []
    old = signal.signal(signal.SIGINT, lambda *_: hit.append(True))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if hit:
        raise KeyboardInterrupt


@dataclass
class Ledger:
    """Particle counts at one output time: injected = active + exited + deposited + error."""

    time: float
    injected: int
    active: int
    exited: int
    deposited: int
    error: int

    @property
    def balanced(self) -> bool:
        return self.injected == self.active + self.exited + self.deposited + self.error


@dataclass
class RunState:
    """What a run has done so far."""

    step: int = 0
    time: float = 0.0
    ledgers: list[Ledger] = field(default_factory=list)
    errors: list[tuple[int, str]] = field(default_factory=list)
    exits: dict[str, int] = field(default_factory=lambda: dict.fromkeys(SIDES, 0))
    out_of_range: int = 0
    """Oblique impacts beyond Grant & Tabakoff's range (normal speed > 190.5 m/s): their
    tangential erosion is left out (the normal term kept)."""
    particle_steps: int = 0
    """Sum over steps of the particles in the domain (the throughput measure)."""


class Simulation:
    """An ensemble run of one case (see the module docstring): the run loop and its outputs.

    The run is built from its case by :func:`~particle_erosion.engine.build.build_run` and
    stepped by its :class:`~particle_erosion.engine.stepper.Stepper` (:attr:`stepper`); this
    class keeps what a run writes (the event table, ledgers, trajectories, tracks) and its
    checkpoint (:meth:`snapshot`, :meth:`restore`).

    Parameters
    ----------
    cfg : CaseConfig
    base_dir : Path, optional
        Folder relative paths in the case (airfoil files) are read from.
    carrier : Carrier, optional
        The gas field (:mod:`particle_erosion.gas.field`): velocity and volume fraction at
        the particles, sampled at the start of each step and frozen over it. Default: the
        uniform gas of ``cfg.gas``. Its density, viscosity and drag law stay ``cfg.gas``'s.
    """

    def __init__(self, cfg: CaseConfig, base_dir: Path | None = None,
                 carrier: Carrier | None = None) -> None:
        self._cfg = cfg
        parts = build_run(cfg, base_dir, carrier)
        self.parts = parts
        self.domain, self.gas, self.gravity = parts.domain, parts.gas, parts.gravity
        self.model = parts.model
        self.steps_per_contact, self.integrator = parts.steps_per_contact, parts.integrator
        self.lead_steps = parts.lead_steps
        self.plan: InjectionPlan = parts.plan
        self.injection_speed = parts.injection_speed
        self.walls: CaseWalls = parts.walls
        self.grid = parts.grid
        self.p = ParticleArrays(self.plan.count, self.plan.diameter, self.plan.density)
        self.events = EventTable()
        self.stepper = Stepper(cfg, parts, self.p, RunState(), self._record_event_rows)
        """The stepping state and the compiled engine's buffers."""
        self.trajectory_ids = np.arange(min(cfg.run.trajectories, self.p.n))
        self.trajectories: list[np.ndarray] = []
        tr = cfg.output.tracks
        self.tracks = TrackRecorder(track_ids(tr.every, tr.sample, tr.particles, self.p.n),
                                    tr.every)
        """The tracks (``output.tracks``), recorded between steps."""
        self.next_output = cfg.run.output_interval or math.inf
        """Time (s) of the next output of :meth:`drive` (a ledger and ``on_output``)."""
        self.output_ledgers = 0
        """How many of ``state.ledgers`` were taken at output times (the others: at the ends
        of runs that stopped, which a resumed run leaves out)."""

    # -- the stepper's state, by its old names -------------------------------------------------
    @property
    def cfg(self) -> CaseConfig:
        """The case (the stepper's: a change of its ``run`` table reaches the next steps)."""
        return self._cfg

    @cfg.setter
    def cfg(self, value: CaseConfig) -> None:
        self._cfg = value
        self.stepper.set_cfg(value)

    @property
    def state(self) -> RunState:
        """What the run has done so far (the stepper's counters)."""
        return self.stepper.state

    @state.setter
    def state(self, value: RunState) -> None:
        self.stepper.state = value

    @property
    def dt(self) -> float:
        """The current time step (s)."""
        return self.stepper.dt

    @dt.setter
    def dt(self, value: float) -> None:
        self.stepper.dt = value

    @property
    def dt_cap(self) -> float | None:
        """Upper bound on the next step (s), set while sub-cycling to a gas step's end."""
        return self.stepper.dt_cap

    @dt_cap.setter
    def dt_cap(self, value: float | None) -> None:
        self.stepper.dt_cap = value

    @property
    def remaining(self) -> np.ndarray:
        """Time (s) each particle has left in the current step (:class:`Stepper`)."""
        return self.stepper.remaining

    @property
    def carrier(self) -> Carrier:
        return self.stepper.carrier

    @property
    def stress(self) -> Carrier | None:
        return self.stepper.stress

    @property
    def _ev(self) -> np.ndarray:
        """The compiled path's event buffer (the stepper's)."""
        return self.stepper.ev

    @_ev.setter
    def _ev(self, value: np.ndarray) -> None:
        self.stepper.ev = value

    # -- set-up ----------------------------------------------------------------------------------
    def set_carrier(self, carrier: Carrier) -> None:
        """Replace the gas field (a computed flow, or its next time level in a coupled run);
        it is sampled at the start of the next step."""
        self.stepper.set_carrier(carrier)

    def set_stress(self, stress: Carrier | None) -> None:
        """Apply the resolved-stress force ``V_p div(tau)`` of Eq. (10): ``stress.sample(x)``
        gives ``div(tau)`` (N/m^3) at the particles, so their acceleration is
        ``div(tau) / rho_p``. Sampled with the gas at each step's start and frozen over it, it
        enters as a shift of the gas velocity the drag relaxes to, ``u + a / r`` (``r`` the
        drag rate of the unshifted slip): exact under Stokes drag, first order otherwise. The
        steps then run one at a time (not fused)."""
        self.stepper.stress = stress

    def run_until(self, t_end: float, max_steps: int | None = None) -> int:
        """Step until the time reaches ``t_end`` (s), the last step shortened to land on it,
        or the run is finished; returns the number of steps. The sub-cycling of the particles
        inside one gas step of a coupled run (:mod:`particle_erosion.gas.coupled_run`)."""
        n = 0
        limit = max_steps if max_steps is not None else self.cfg.run.max_steps
        while self.state.time < t_end * (1.0 - 1e-14) and n < limit and not self.finished:
            self.dt_cap = t_end - self.state.time
            try:
                self.step()
            finally:
                self.dt_cap = None
            n += 1
        return n

    # -- events ----------------------------------------------------------------------------------
    def _record_event_rows(self, n_ev: int) -> None:
        """Record the first ``n_ev`` events of the compiled path's event buffer
        (``ev[block, field, event]``, ``engine.tables.EVENT_BLOCK`` events a block, a row for
        each field of ``engine.layout.EVENT_ROW``), a block at a time. Where they fill at least
        1 / :data:`EVENT_HANDOVER` of it, the table keeps the buffer's rows as they are and
        the next call gets a new buffer (each event is written to memory once); else their
        rows are copied and the buffer is reused."""
        ev = self._ev
        size = ev.shape[2]
        keep = n_ev * EVENT_HANDOVER >= ev.shape[0] * size
        if keep:
            self._ev = np.zeros(ev.shape)  # (calloc: mapped as the next call writes it)
        ids = []
        for b in range(-(-n_ev // size)):
            et = ev[b, :, :min(size, n_ev - b * size)]
            if not keep:
                et = et.copy()
            ids.append(et[lay.EV_PARTICLE].astype(np.int64))
            self._record_events(
                ids[-1], element=et[lay.EV_ELEMENT].astype(np.int64),
                wall=et[lay.EV_WALL].astype(np.int64), t_onset=et[lay.EV_T_ONSET],
                t_end=et[lay.EV_T_END], x_in=et[lay.EV_X_ONSET:lay.EV_Y_ONSET + 1].T,
                v_in=et[lay.EV_VX_IN:lay.EV_VY_IN + 1].T,
                v_out=et[lay.EV_VX_OUT:lay.EV_VY_OUT + 1].T,
                n_in=et[lay.EV_NX:lay.EV_NY + 1].T, work_n=et[lay.EV_WORK_NORMAL],
                work_t=et[lay.EV_WORK_TANGENTIAL], max_overlap=et[lay.EV_MAX_OVERLAP],
                steps=et[lay.EV_STEPS].astype(np.int64), e_n_target=et[lay.EV_E_N_TARGET],
                e_t_target=et[lay.EV_E_T_TARGET],
                x_end=et[lay.EV_X_END:lay.EV_Y_END + 1].T, owned=True, count=False)
        self._count_impacts(np.concatenate(ids))

    def _record_events(self, idx, *, element, wall, t_onset, t_end, x_in, v_in, v_out, n_in,
                       work_n, work_t, max_overlap, steps, e_n_target, e_t_target,
                       x_end=None, owned: bool = False, count: bool = True) -> None:
        """Append ended contacts to the event table, with their derived columns (recovered
        restitution against the onset normal, angle, speed, erosion of the work model).
        ``x_end``: the centres at the contacts' ends (the compiled path's; NaN if not given).
        ``owned``: the arrays given are the caller's own, not to be changed later (the table
        keeps them without a copy). ``count``: add them to the particles' impact counts (else
        the caller does, :meth:`_count_impacts`)."""
        p = self.p
        n = idx.size
        speed, beta, e_n, e_t, eps = self._derive_events(v_in, v_out, n_in, work_n, work_t,
                                                         e_n_target, e_t_target, p.mass[idx])
        if x_end is None:
            x_end = np.full((n, 2), np.nan)
        self.events.append(
            particle=idx, element=element, wall=wall, t_onset=t_onset, t_end=t_end,
            x_onset=x_in[:, 0], y_onset=x_in[:, 1], x_end=x_end[:, 0], y_end=x_end[:, 1],
            vx_in=v_in[:, 0], vy_in=v_in[:, 1], vx_out=v_out[:, 0], vy_out=v_out[:, 1],
            nx=n_in[:, 0], ny=n_in[:, 1], speed=speed, angle=beta,
            e_n_target=e_n_target, e_t_target=e_t_target, e_n=e_n, e_t=e_t,
            work_normal=work_n, work_tangential=work_t, max_overlap=max_overlap, steps=steps,
            mass=p.mass[idx], diameter=p.diameter[idx],
            weight=np.full(n, self.plan.weight), erosion=eps,
            copy=not owned)
        if count:
            self._count_impacts(idx)

    def _count_impacts(self, idx: np.ndarray) -> None:
        """One more impact for each particle of ``idx`` (repeats counted)."""
        p = self.p
        if 8 * idx.size < p.n:
            np.add.at(p.impacts, idx, 1)
        else:  # (np.add.at is slow per event: benchmarks/README.md)
            p.impacts += np.bincount(idx, minlength=p.n)

    def _derive_events(self, v_in, v_out, n_in, work_n, work_t, e_n_target, e_t_target, mass):
        """The derived columns of some events (:meth:`_record_events`): impact speed, angle,
        recovered restitution against the onset normal, and the parcel's eroded mass of the
        work model (:func:`~particle_erosion.erosion.work_model.work_erosion_columns`: finite;
        the oblique impacts above 190.5 m/s of normal speed, whose tangential term is left out,
        are counted in ``state.out_of_range``)."""
        # by components (a column each: the (n, 2) products and sums cost more than the rest)
        vix, viy, vox, voy = v_in[:, 0], v_in[:, 1], v_out[:, 0], v_out[:, 1]
        nx, ny = n_in[:, 0], n_in[:, 1]
        vn_in = vix * nx + viy * ny
        vtx, vty = vix - vn_in * nx, viy - vn_in * ny
        speed = np.hypot(vix, viy)
        vt_mag = np.hypot(vtx, vty)
        tangential = vt_mag > NORMAL_IMPACT_TOLERANCE * speed
        v0n = -vn_in
        beta = np.arctan2(v0n, np.where(tangential, vt_mag, 0.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            e_n = (vox * nx + voy * ny) / v0n
            den = np.where(tangential, vt_mag, 1.0)
            thx, thy = vtx / den, vty / den
            e_t = np.where(tangential, (vox * thx + voy * thy) / vt_mag, np.nan)
        eps_n, eps_t, left_out = work_erosion_columns(
            v0n, speed, beta, tangential, work_n, work_t, e_n_target, e_t_target, mass,
            self.cfg.erosion.form)
        if np.any(left_out):
            self.state.out_of_range += int(np.count_nonzero(left_out))
        return speed, beta, e_n, e_t, (eps_n + eps_t) * self.plan.weight

    # -- the steps -------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance every particle by one time step (re-chosen from the current speeds)."""
        self.stepper.step()
        p = self.p
        if self.trajectory_ids.size:
            self.trajectories.append(np.where(
                (p.status[self.trajectory_ids] == ACTIVE)[:, None], p.x[self.trajectory_ids],
                np.nan))
        if self.tracks.due(self.state.step):
            self.tracks.record(self.state.step, self.state.time, p.x, p.v, p.status)

    def _fused_steps(self, k_max: int, next_out: float) -> int:
        """Up to ``k_max`` steps in one compiled call; returns the steps done (0: the next step
        must be :meth:`step`, it injects a parcel near a wall)."""
        done, traj = self.stepper.run_steps(k_max, next_out, self.trajectory_ids)
        if self.trajectory_ids.size:
            self.trajectories.extend(traj[:done].copy())
        p = self.p
        if done and self.tracks.due(self.state.step):
            self.tracks.record(self.state.step, self.state.time, p.x, p.v, p.status)
        return done

    # -- bookkeeping -----------------------------------------------------------------------------
    def ledger(self) -> Ledger:
        c = self.p.counts()
        injected = self.p.n - c["pending"]
        return Ledger(self.state.time, injected, c["active"], c["exited"], c["deposited"],
                      c["error"])

    def active_indices(self) -> np.ndarray:
        """Indices of the particles in the domain, kept up to date in O(active) per call."""
        return self.stepper.active_indices()

    def injected_mass(self) -> float:
        """Mass of real particles injected so far (kg): parcels' masses times their weight."""
        injected = self.p.status != PENDING
        return float(self.plan.weight * self.p.mass[injected].sum())

    def stalled(self) -> np.ndarray:
        """Active particles slower than ``run.stall_speed`` (m/s): in a stagnant gas drag
        brings them to rest and they never leave; in a flow, they rest in a dead-water zone
        or pressed on a wall by the gas (resting contact is not modelled: such a particle
        would otherwise bounce at ever smaller speeds for ever)."""
        p = self.p
        out = np.zeros(p.n, dtype=bool)
        act = self.active_indices()
        out[act] = self.stepper.stalled_among(act)
        return out

    def track_lines(self) -> list[dict]:
        """The recorded tracks and the parcels' state now (the run's last step, if not a
        recorded one) as polylines (:func:`~particle_erosion.tracks.polylines`)."""
        d = self.domain
        period = (d.xmax - d.xmin if d.left == "periodic" else None,
                  d.ymax - d.ymin if d.bottom == "periodic" else None)
        rec = self.tracks
        if rec.on and (not rec.step or rec.step[-1] != self.state.step):
            rec = TrackRecorder(rec.ids, rec.every)
            rec.load(self.tracks.arrays())
            rec.record(self.state.step, self.state.time, self.p.x, self.p.v, self.p.status)
        return polylines(rec, self.plan.time, self.plan.position, self.plan.velocity, period)

    # -- restart ---------------------------------------------------------------------------------
    def snapshot(self) -> dict:
        """The complete state of the run between two steps, as plain arrays and scalars
        (copies): what :meth:`restore` needs to go on exactly as this run would.

        Keys: ``scalars`` (time, step, dt, next output time, next parcel to inject, particle
        steps, impacts out of range, exits per side, the fused path's count of moving
        particles, whether the uniform gas was sampled, the output ledgers' count); ``arrays``
        (the particle arrays of :data:`PARTICLE_STATE`, the time left in the step and the
        contacts' lead, the particles in the domain in their order, the compiled path's
        carried ``ln Re``, the sample trajectories); ``events`` (every column), ``ledgers``,
        ``errors`` (particle ids and reasons) and ``tracks``; with collisions on, ``pairs``
        (:meth:`~particle_erosion.engine.pairs.PairPhase.snapshot`). The injection plan (its random
        draws included) and the walls are rebuilt from the configuration; a frozen gas flow is
        set again by the caller.
        """
        st = self.state
        p = self.p
        stp = self.stepper
        moving = stp.moving if stp.moving is not None else (-1, -1)
        scalars = {"time": st.time, "step": st.step, "dt": self.dt,
                   "next_output": self.next_output, "next_inject": stp.next_inject,
                   "particle_steps": st.particle_steps, "out_of_range": st.out_of_range,
                   "uniform_sampled": stp.uniform_sampled, "moving_step": moving[0],
                   "moving_count": moving[1], "output_ledgers": self.output_ledgers,
                   **{f"exits_{side}": n for side, n in st.exits.items()}}
        arrays = {f"p_{name}": np.array(getattr(p, name)) for name in PARTICLE_STATE}
        arrays.update(
            remaining=stp.remaining.copy(), lead=stp.lead.copy(), active=stp.active.copy(),
            log_re=np.array(stp.log_re),
            trajectories=(np.array(self.trajectories, dtype=float) if self.trajectories
                          else np.zeros((0, self.trajectory_ids.size, 2))))
        led = st.ledgers[:self.output_ledgers]
        pairs = {"pairs": stp.pairs.snapshot()} if stp.pairs is not None else {}
        return {
            **pairs, "scalars": scalars, "arrays": arrays,
            "events": {k: v.copy() for k, v in self.events.columns().items()},
            "ledgers": {f: np.array([getattr(x, f) for x in led],
                                    dtype=float if f == "time" else np.int64)
                        for f in LEDGER_FIELDS},
            "errors": {"particle": np.array([e[0] for e in st.errors], dtype=np.int64),
                       "reason": np.array([e[1] for e in st.errors], dtype=object)},
            "tracks": self.tracks.arrays()}

    def restore(self, snap: dict) -> None:
        """Go on from a :meth:`snapshot` (of a run of the same configuration): afterwards
        the run continues exactly as the one it was taken from. Set a computed gas flow
        (:meth:`set_carrier`, :meth:`set_stress`) before."""
        sc, ar = snap["scalars"], snap["arrays"]
        p, stp = self.p, self.stepper
        for name in PARTICLE_STATE:
            getattr(p, name)[...] = ar[f"p_{name}"]
        stp.remaining[:] = ar["remaining"]
        stp.lead = np.array(ar["lead"], dtype=float)
        stp.active = np.array(ar["active"], dtype=np.int64)
        stp.log_re[:] = ar["log_re"]
        self.trajectories = list(np.array(ar["trajectories"], dtype=float))
        stp.dt = float(sc["dt"])
        self.next_output = float(sc["next_output"])
        stp.next_inject = int(sc["next_inject"])
        stp.uniform_sampled = bool(sc["uniform_sampled"])
        stp.moving = ((int(sc["moving_step"]), int(sc["moving_count"]))
                      if int(sc["moving_step"]) >= 0 else None)
        self.output_ledgers = int(sc["output_ledgers"])
        ev = snap["events"]
        self.events = EventTable()
        if len(ev["particle"]):
            self.events.append(**ev)
        led = snap["ledgers"]
        self.state = RunState(
            step=int(sc["step"]), time=float(sc["time"]),
            ledgers=[Ledger(float(led["time"][i]), *(int(led[f][i]) for f in LEDGER_FIELDS[1:]))
                     for i in range(len(led["time"]))],
            errors=[(int(i), str(r)) for i, r in zip(snap["errors"]["particle"],
                                                      snap["errors"]["reason"], strict=True)],
            exits={side: int(sc[f"exits_{side}"]) for side in SIDES},
            out_of_range=int(sc["out_of_range"]), particle_steps=int(sc["particle_steps"]))
        self.tracks.load(snap["tracks"])
        from particle_erosion.io.checkpoint import pair_state_problem

        problem = pair_state_problem(snap.get("pairs"), stp.pairs is not None)
        if problem is not None:  # a run file's checkpoint is checked on reading it
            raise ValueError(f"Simulation.restore: the snapshot {problem}")
        if stp.pairs is not None:
            stp.pairs.load(snap["pairs"])

    @property
    def finished(self) -> bool:
        """All parcels injected and none left moving in the domain (stalled particles stay
        and are counted as in the domain), or past ``run.end_time``."""
        return self.stepper.finished

    def progress(self) -> tuple[float, str]:
        """How much of the run is done, in ``[0, 1]``, from what is known of its end, and what
        is left, in words: the parcels no longer moving in the domain (exited, deposited, in
        error or stalled) of all parcels, the simulated time of ``run.end_time``, the steps of
        ``run.max_steps``, whichever is furthest; 1 when the run is :attr:`finished` or at
        ``max_steps``. (The number of steps itself is not known beforehand: a few slow
        particles rebounding near the walls can take most of them.)"""
        stp = self.stepper
        act = self.active_indices()
        moving = int(np.count_nonzero(~stp.stalled_among(act))) if act.size else 0
        pending = self.p.n - stp.next_inject
        done = [(self.p.n - pending - moving) / self.p.n,
                self.state.step / self.cfg.run.max_steps]
        if self.cfg.run.end_time is not None:
            done.append(self.state.time / self.cfg.run.end_time)
        left = f"{moving} parcels moving" + (f", {pending} to come" if pending else "")
        return float(min(max(done), 1.0)), left

    def estimated_steps(self) -> int:
        """Rough number of steps of the whole run (an initial total for a progress bar;
        :meth:`progress` is what is known as the run goes)."""
        lx, _ = self.domain.size
        transit = 1.5 * lx / max(self.injection_speed, 1e-30)
        total = float(self.plan.time[-1]) + transit
        if self.cfg.run.end_time is not None:
            total = min(total, self.cfg.run.end_time)
        return max(1, math.ceil(total / self.stepper.choose_dt()))

    def run(self, max_steps: int | None = None, progress=None, on_output=None,
            progress_every: int = 1) -> RunState:
        """Step until finished or ``max_steps``; ``progress(n)`` after every ``n`` steps (at
        most ``progress_every``), ``on_output(sim)`` at every output interval.

        With a uniform gas or a carrier that gives its ``kernel_fields()`` (not coupled to the
        particles: no ``stress``; :attr:`Stepper.fused
        <particle_erosion.engine.stepper.Stepper.fused>`), whole steps run in one compiled
        call (:func:`~particle_erosion.engine.kernels.run_steps`): up to the next inside-solid
        check, output time, progress tick, recorded step of the tracks or full event buffer;
        the steps are those of :meth:`step`.
        """
        chunk = FUSED_STEPS if progress is None else max(1, int(progress_every))
        fused = self.stepper.fused
        every = self.tracks.every if self.tracks.on else 0

        def advance(budget: int, next_out: float) -> int:
            if fused:
                k_max = min(chunk, budget)
                if every:  # the call ends on the next recorded step
                    k_max = min(k_max, every - self.state.step % every)
                with deferred_interrupt():
                    k = self._fused_steps(k_max, next_out)
                if k:
                    return k
            self.step()
            return 1

        return self.drive(advance, max_steps, progress, on_output)

    def drive(self, advance, max_steps: int | None = None, progress=None,
              on_output=None) -> RunState:
        """The output loop of a run: ``advance(budget, next_output_time)`` moves the run by
        some steps (at most ``budget``) and returns how many, until finished or ``max_steps``;
        ``progress(n)`` after each advance, a ledger and ``on_output(sim)`` at every output
        interval, and a last ledger. :meth:`run` and the coupled runs
        (:class:`~particle_erosion.gas.coupled_run.CoupledRun`) share it.

        ``max_steps`` counts the steps of this call; ``run.max_steps`` those of the whole run
        (a resumed run included). Ctrl-C is held back over an advance and its output
        bookkeeping, so that an interrupted run stops between two steps with its outputs done:
        its state is a checkpoint (:meth:`snapshot`).
        """
        limit = (max_steps if max_steps is not None
                 else max(self.cfg.run.max_steps - self.state.step, 0))
        every = self.cfg.run.output_interval
        done = 0
        while done < limit and not self.finished:
            with deferred_interrupt():
                k = advance(limit - done, self.next_output)
                done += k
                output = self.state.time >= self.next_output
                if output:
                    self.state.ledgers.append(self.ledger())
                    self.output_ledgers = len(self.state.ledgers)
                    self.next_output += every
            if progress is not None:
                progress(k)
            if output and on_output is not None:
                on_output(self)
        self.state.ledgers.append(self.ledger())
        return self.state
