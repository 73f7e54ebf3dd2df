"""The ensemble time loop: streams of particles through a 2D domain with walls.

One time step ``dt`` is chosen from the flight (a fraction of the smallest diameter per step,
a fraction of the shortest drag time), not from the contact: with the ``exact`` contact
integrator a contact's result does not depend on the step. Within a step each particle's time
budget is spent in pieces, all particles at once (NumPy reference; every array operation is
over the particles that still have time left):

* **flight** under drag, in closed form; the swept test of
  :func:`~particle_erosion.geometry.query.swept_contact_time` finds the first moment the
  particle's *surface* touches a wall on the way, so nothing tunnels through a thin wall at
  any step size; the particle stops there and its contact begins.
* **contact**: the normal and tangential oscillators are propagated exactly
  (:mod:`particle_erosion.contact.propagator`) with the contact normal frozen over a piece of at
  most ``t_col / steps_per_contact``; between pieces the closest wall feature (face or vertex)
  is found again, so the normal turns with a curved wall. On a flat face the pieces chain to
  the exact solution. The contact ends when the overlap returns to zero; its event is
  recorded.

After every step the domain's sides act (periodic, symmetry, inlet/outlet), and particles in an
impossible state (centre inside a solid, non-finite) are flagged as errors with their ids.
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
from particle_erosion.contact.face_pieces import (
    NO_FACE,
    face_piece_time,
    face_rooms,
)
from particle_erosion.contact.model import HOLD_FACTOR, ContactModel
from particle_erosion.contact.propagator import (
    normal_exit_time,
    normal_propagate,
    tangential_propagate,
)
from particle_erosion.domain import SIDES, Domain
from particle_erosion.engine import layout as lay
from particle_erosion.erosion.work_model import work_erosion_columns
from particle_erosion.errors import InputError
from particle_erosion.events import EventTable
from particle_erosion.gas.carrier import Gas
from particle_erosion.gas.drag import drag_rate
from particle_erosion.gas.field import Carrier, GridCarrier, carrier_from_config
from particle_erosion.geometry.case_walls import CaseWalls, build_case_walls
from particle_erosion.geometry.distance_grid import DistanceGrid
from particle_erosion.geometry.query import FACE, VERTEX, contact_features, swept_contact_time
from particle_erosion.injection import InjectionPlan, plan_injection
from particle_erosion.particles import ACTIVE, ERROR, EXITED, K_SLOTS, PENDING, ParticleArrays
from particle_erosion.restitution import parse_restitution
from particle_erosion.tracks import TrackRecorder, polylines, track_ids

MAX_PIECES_PER_STEP = 100_000
"""Guard on the pieces (flights, contact pieces) one step may take."""

NORMAL_IMPACT_TOLERANCE = 1e-9
"""An impact whose tangential speed is below this fraction of its speed is normal (round-off
of a head-on hit): its e_T is undefined (NaN)."""

INSIDE_CHECK_EVERY = 16
"""Steps between two inside-solid checks of the particles near walls."""

FUSED_STEPS = 256
"""Most steps one compiled call of the Numba backend runs (without a progress callback):
Ctrl-C is seen between calls, so a call stays well under a second."""

EVENT_HANDOVER = 4
"""The compiled path's event buffer is handed to the event table (and a new one made) where a
call's events fill at least 1 / ``EVENT_HANDOVER`` of it; fewer are copied out of it. The
buffer is written from its start, so the part past its events is not mapped into memory
(``np.zeros``, whose pages the system maps as they are written)."""

GRID_SPACING_RADII = 0.5
"""Broad-phase grid spacing, in smallest particle radii."""

COS_SAME_CONTACT = math.cos(math.radians(30.0))
"""A feature whose normal is within 30 deg of a contact slot's normal continues that contact
(see :func:`_classify`)."""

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

PHI2_SERIES_BELOW = 1e-2
"""Below this ``r h`` the flight's gravity term ``phi2`` is summed as its Taylor series."""

INTEGRATOR_CODES = {"exact": 0, "paper": 1, "verlet": 2}
"""Contact integrators as the Numba kernel numbers them."""

KEEP, SINK = 1, 2
"""Roles of a slot in :meth:`Simulation._reevaluate`."""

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


def dashpot_work(m, k, eta, rate, y0, yd0, y1, yd1):
    """``eta int y'^2 dt`` over a piece of the oscillator ``m y'' + (eta + m r) y' + k y = 0``,
    from its energy balance (J); zero where there is no damping."""
    total = eta + m * rate
    de = 0.5 * m * (yd1**2 - yd0**2) + 0.5 * k * (y1**2 - y0**2)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0.0, -eta * de / np.where(total > 0.0, total, 1.0), 0.0)


def phi2(z: np.ndarray) -> np.ndarray:
    """``(z - 1 + e^{-z}) / z^2``, the gravity term of the flight: a body acceleration ``g``
    moves a particle of drag rate ``r`` by ``g h^2 phi2(r h)`` in a time ``h`` (``h^2 / 2`` in
    vacuum); Taylor series below :data:`PHI2_SERIES_BELOW` (no cancellation)."""
    z = np.asarray(z, dtype=float)
    small = z < PHI2_SERIES_BELOW
    zs = np.where(small, z, 0.0)
    series = 0.5 + zs * (-1.0 / 6.0 + zs * (1.0 / 24.0 + zs * (-1.0 / 120.0 + zs * (
        1.0 / 720.0 - zs / 5040.0))))
    zb = np.where(small, 1.0, z)
    return np.where(small, series, (zb + np.expm1(-zb)) / (zb * zb))


def expm_batch(m: np.ndarray) -> np.ndarray:
    """``exp`` of each matrix of a stack ``(n, k, k)``: a Taylor polynomial of degree
    :data:`EXPM_TAYLOR_DEGREE` of the matrix scaled by ``2^-s`` to an inf-norm of at most
    :data:`EXPM_SCALED_NORM`, squared ``s`` times (the same algorithm as the Numba kernel)."""
    n, k, _ = m.shape
    norm = np.abs(m).sum(axis=2).max(axis=1, initial=0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(norm > EXPM_SCALED_NORM, np.ceil(np.log2(norm / EXPM_SCALED_NORM)), 0.0)
    s = np.minimum(np.nan_to_num(s), EXPM_MAX_SQUARINGS).astype(np.int64)
    b = m / (2.0 ** s)[:, None, None]
    eye = np.eye(k)
    e = eye + b / EXPM_TAYLOR_DEGREE
    for j in range(EXPM_TAYLOR_DEGREE - 1, 0, -1):
        e = eye + (b @ e) / j
    for q in range(int(s.max(initial=0))):
        e = np.where((s > q)[:, None, None], e @ e, e)
    return e


def pair_system(mass, h, normal, y0, w0, k_n, eta_n, k_t, eta_t, rate, u, v0,
                gravity=(0.0, 0.0)):
    """Two contacts of one particle with their normals frozen over a piece ``h`` (s).

    With ``d = x - x0`` the displacement from the piece's start, each slot's overlap and
    stretch are ``y = y0 - d·n`` and ``w = w0 + d·t`` (``t`` the normal turned +90 deg), so
    the equation of motion ``m d'' = sum_slots [(k_n y + eta_n y') n - (k_t w + eta_t w') t]
    - m r (d' - u)`` is linear with constant coefficients: ``m d'' = -K d - C d' + f``. It is
    written for ``z = (d / (V h), d' / V, 1)`` in the time ``tau = t / h`` (``V`` a speed
    scale, so that every entry is of order one) as ``z' = A z``, ``z(tau) = exp(A tau) z(0)``:
    exact on flat walls.

    Parameters are per particle (leading axis), ``normal`` (m, 2 slots, 2) and the slot
    arrays (m, 2); ``rate`` is the drag rate, ``u`` (m, 2) the gas velocity and ``gravity``
    (2,) the body acceleration (constant forcing, exact). Returns ``A`` (m, 5, 5), ``z0``
    (m, 5) and ``V`` (m,).
    """
    t = np.stack([-normal[..., 1], normal[..., 0]], axis=-1)
    nn = normal[..., :, None] * normal[..., None, :]
    tt = t[..., :, None] * t[..., None, :]
    kk = k_n[..., None, None] * nn + k_t[..., None, None] * tt
    cc = eta_n[..., None, None] * nn + eta_t[..., None, None] * tt
    stiff = kk[:, 0] + kk[:, 1]
    damp = cc[:, 0] + cc[:, 1] + (mass * rate)[:, None, None] * np.eye(2)
    ff = (k_n * y0)[..., None] * normal - (k_t * w0)[..., None] * t
    g = ((ff[:, 0] + ff[:, 1]) / mass[:, None] + rate[:, None] * np.broadcast_to(u, v0.shape)
         + np.asarray(gravity, dtype=float)[None, :])
    scale = np.hypot(v0[:, 0], v0[:, 1]) + h * np.hypot(g[:, 0], g[:, 1])
    scale = np.where(scale > 0.0, scale, 1.0)
    a = np.zeros((mass.size, 5, 5))
    a[:, 0, 2] = a[:, 1, 3] = 1.0
    a[:, 2:4, 0:2] = -stiff * (h * h / mass)[:, None, None]
    a[:, 2:4, 2:4] = -damp * (h / mass)[:, None, None]
    a[:, 2:4, 4] = g * (h / scale)[:, None]
    z0 = np.zeros((mass.size, 5))
    z0[:, 2:4] = v0 / scale[:, None]
    z0[:, 4] = 1.0
    return a, z0, scale


def pair_state(a, z0, frac):
    """``z(frac) = exp(A frac) z0`` of :func:`pair_system` (``frac`` in pieces)."""
    e = expm_batch(a * frac[:, None, None])
    return np.einsum("mij,mj->mi", e, z0)


def pair_gram(a, z0, frac):
    """``z(frac)`` and the Gram integral ``int_0^frac z z^T dtau`` in one exponential of
    Van Loan's block matrix ``[[-A, z0 z0^T], [0, A^T]] frac``."""
    m = a.shape[0]
    big = np.zeros((m, 10, 10))
    f = frac[:, None, None]
    big[:, :5, :5] = -a * f
    big[:, :5, 5:] = z0[:, :, None] * z0[:, None, :] * f
    big[:, 5:, 5:] = np.transpose(a, (0, 2, 1)) * f
    e = expm_batch(big)
    e_a = np.transpose(e[:, 5:, 5:], (0, 2, 1))
    return np.einsum("mij,mj->mi", e_a, z0), e_a @ e[:, :5, 5:]


def _classify(x0, radius, feats, normals, part) -> dict[str, np.ndarray]:
    """Match contact features to a particle's contact slots by continuity of the normal.

    ``feats`` are the features of particles ``0..m-1`` (at the end of a piece), ``x0`` their
    positions at its start, ``normals`` (m, s, 2) the slots' normals and ``part`` (m, s) the
    slots taking part. Each feature goes to the slot whose normal is closest to its own
    (largest dot product; ties: the lower slot), and *continues* it if that dot product is at
    least :data:`COS_SAME_CONTACT` or if the particle already overlapped the feature at the
    piece's start (it slid into it while in contact, as across a shallow concave bend); any
    other feature is a *new touch*: the surface reached it during the piece.
    """
    loc = feats.particle
    nf = feats.normal
    r = radius[loc]
    over = r - feats.distance
    dots = np.where(part[loc], np.einsum("fsj,fj->fs", normals[loc], nf), -np.inf)
    best = np.argmax(dots, axis=1)
    closest = dots[np.arange(loc.size), best]
    cont = closest >= COS_SAME_CONTACT
    other = np.flatnonzero(~cont)
    if other.size:  # overlapped at the start?
        rel = x0[loc[other]] - np.column_stack([feats.point_x[other], feats.point_y[other]])
        dist0 = np.where(feats.kind[other] == VERTEX, np.hypot(rel[:, 0], rel[:, 1]),
                         np.sum(rel * nf[other], axis=1))
        cont[other] = r[other] - dist0 > TOUCH_TOLERANCE * r[other]
    return {"loc": loc, "over": over, "best": best, "cont": cont}


def _touch_times(q, x0, radius, feats, f, h, dx_of):
    """Time in ``[0, h]`` at which each particle's surface reaches feature ``f`` during its
    piece (``dx_of(q, tau)`` the displacement), by bisection: the distance to a face's line or
    to a vertex falls to the radius. Zero where it already touches at the start or within
    :data:`TOUCH_TOLERANCE` of the piece (a touch at the same moment)."""
    pt = np.column_stack([feats.point_x[f], feats.point_y[f]])
    nf = feats.normal[f]
    vert = feats.kind[f] == VERTEX

    def gap(x):
        rel = x - pt
        return np.where(vert, np.hypot(rel[:, 0], rel[:, 1]), np.sum(rel * nf, axis=1)) - radius

    lo, hi = np.zeros(h.size), h.copy()
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        outside = gap(x0 + dx_of(q, mid)) > 0.0
        lo = np.where(outside, mid, lo)
        hi = np.where(outside, hi, mid)
    return np.where((gap(x0) > 0.0) & (hi > TOUCH_TOLERANCE * h), hi, 0.0)


def _first_touch(q, x0, radius, feats, cls, h, dx_of):
    """Earliest new touch of each particle during its one-slot piece: the feature index (-1
    if none) and its time (ties: the first feature in ``contact_features`` order)."""
    m = x0.shape[0]
    touch, tau = np.full(m, -1, dtype=np.int64), np.full(m, np.inf)
    new = np.flatnonzero(~cls["cont"])
    if new.size == 0:
        return touch, tau
    loc = cls["loc"][new]
    t = _touch_times({k: v[loc] for k, v in q.items()}, x0[loc], radius[loc], feats, new,
                     h[loc], dx_of)
    order = np.lexsort((t, loc))
    first = order[np.unique(loc[order], return_index=True)[1]]
    touch[loc[first]] = new[first]
    tau[loc[first]] = t[first]
    return touch, tau


class Simulation:
    """An ensemble run of one case (see the module docstring).

    Parameters
    ----------
    cfg : CaseConfig
    base_dir : Path, optional
        Folder relative paths in the case (airfoil files) are read from.
    backend : {'numpy', 'numba'}, optional
        Default ``cfg.run.backend``.
    carrier : Carrier, optional
        The gas field (:mod:`particle_erosion.gas.field`): velocity and volume fraction at
        the particles, sampled at the start of each step and frozen over it. Default: the
        uniform gas of ``cfg.gas``. Its density, viscosity and drag law stay ``cfg.gas``'s.
    """

    def __init__(self, cfg: CaseConfig, base_dir: Path | None = None,
                 backend: str | None = None, carrier: Carrier | None = None) -> None:
        self.cfg = cfg
        self.backend = backend or cfg.run.backend
        if self.backend == "numpy" and cfg.contact.friction_coefficient is not None:
            raise InputError("contact.friction_coefficient", cfg.contact.friction_coefficient,
                             "the Coulomb cap is the numba engine's; unset it or use "
                             "run.backend = 'numba'")
        self.domain = Domain.from_config(cfg.domain)
        g = cfg.gas
        self.gas = Gas(0.0 if g.model == "vacuum" else g.density, g.viscosity, g.velocity,
                       g.drag_law)
        self.carrier: Carrier = carrier if carrier is not None else carrier_from_config(g)
        self.gravity = np.array(g.gravity, dtype=float)
        """Uniform body acceleration on the particles (m/s^2)."""
        c = cfg.contact
        self.model = ContactModel(closure=c.closure,
                                  restitution=parse_restitution(c.restitution,
                                                                "contact.restitution"),
                                  max_overlap_fraction=c.max_overlap_fraction)
        self.steps_per_contact = c.steps_per_contact
        self.integrator = c.integrator
        self.lead_steps = c.lead_steps if c.integrator == "exact" else 0.0
        """How far (in steps) a contact may run past its step's end (``contact.lead_steps``;
        0 for ``paper`` and ``verlet``)."""
        self.plan: InjectionPlan = plan_injection(cfg.injection, cfg.particles, cfg.run.seed)
        self.p = ParticleArrays(self.plan.count, self.plan.diameter, self.plan.density)
        self._lead = np.zeros(self.p.n)
        """This step's lead cap of each particle (s): ``lead_steps dt``, 0 where the gas moves
        or gravity acts (a forced contact stops at each step's end, where its forcing is
        sampled again)."""
        self.injection_speed = float(np.hypot(*self.plan.velocity.T).max())
        self.dt = self._choose_dt()
        r_max = float(self.p.radius.max())
        margin = 2.0 * r_max + cfg.run.diameter_fraction_per_step * float(
            self.plan.diameter.min())
        self.walls: CaseWalls = build_case_walls(cfg, self.domain, margin, base_dir)
        r_min = float(self.p.radius.min())
        pad = margin
        self.grid = DistanceGrid(
            self.walls.collision,
            (self.domain.xmin - pad, self.domain.ymin - pad),
            (self.domain.xmax + pad, self.domain.ymax + pad),
            GRID_SPACING_RADII * r_min)
        self.events = EventTable()
        self.state = RunState()
        self.remaining = np.zeros(self.p.n)
        """Time (s) each particle has left in the current step; after the step 0, or minus
        the lead of a particle whose contact ran past the step's end (``contact.lead_steps``)."""
        self._next_inject = 0
        self._active = np.zeros(0, dtype=np.int64)
        self._uniform_sampled = False
        self.stress: Carrier | None = None
        """Resolved-stress field ``div(tau)`` (N/m^3, Eq. 8) sampled like the gas velocity, or
        None: the force ``V_p div(tau)`` of Eq. (10) on the particles (:meth:`set_stress`)."""
        self.dt_cap: float | None = None
        """Upper bound on the next step (s), set while sub-cycling to a gas step's end."""
        self._moving: tuple[int, int] | None = None
        """(step, particles still moving after it), as the fused Numba steps count them."""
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
        self._log_re_restored: np.ndarray | None = None

    # -- set-up ----------------------------------------------------------------------------------
    def _choose_dt(self, speed: float | None = None) -> float:
        """``dt = min(f_d d_min / v_max, f_tau / r_max)``: a fraction of the smallest diameter
        per step at the largest speed, and a fraction of the shortest drag time."""
        r = self.cfg.run
        if speed is None:
            speed = self.injection_speed
        d_min = float(self.plan.diameter.min())
        dt = r.diameter_fraction_per_step * d_min / max(speed, 1e-30)
        if not self.gas.is_vacuum:
            slip = max(speed, self.carrier.max_speed())
            # the drag rate f(Re)/tau falls with the diameter: the smallest sets the limit
            rate = self._max_rate(slip, d_min)
            dt = min(dt, r.drag_time_fraction / rate)
        if r.end_time is not None:
            dt = min(dt, r.end_time)
        return dt

    def _max_rate(self, slip: float, d: float) -> float:
        g = self.gas
        re = g.density * slip * d / g.viscosity
        f = 1.0 if g.drag_law == "stokes" else (
            1.0 + 0.15 * re**0.687 if re < 1000.0 else 0.44 * re / 24.0)
        return f * 18.0 * g.viscosity / (self.plan.density * d * d)

    def _adapt_dt(self) -> None:
        """Re-choose ``dt`` from the fastest particle in the domain (and the injection speed
        while particles are still to come)."""
        p = self.p
        act = self.active_indices()
        speed = float(np.hypot(p.v[act, 0], p.v[act, 1]).max()) if act.size else 0.0
        if self._next_inject < p.n:
            speed = max(speed, self.injection_speed)
        gas = self.carrier.max_speed()
        self.dt = self._choose_dt(max(speed, gas, self.cfg.run.stall_speed))
        if self.dt_cap is not None:
            self.dt = min(self.dt, self.dt_cap)

    def set_carrier(self, carrier: Carrier) -> None:
        """Replace the gas field (a computed flow, or its next time level in a coupled run);
        it is sampled at the start of the next step."""
        self.carrier = carrier
        self._uniform_sampled = False
        self.dt = self._choose_dt(max(self.injection_speed, carrier.max_speed()))

    def set_stress(self, stress: Carrier | None) -> None:
        """Apply the resolved-stress force ``V_p div(tau)`` of Eq. (10): ``stress.sample(x)``
        gives ``div(tau)`` (N/m^3) at the particles, so their acceleration is
        ``div(tau) / rho_p``. Sampled with the gas at each step's start and frozen over it, it
        enters as a shift of the gas velocity the drag relaxes to, ``u + a / r`` (``r`` the
        drag rate of the unshifted slip): exact under Stokes drag, first order otherwise. The
        steps then run one at a time (not fused)."""
        self.stress = stress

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

    # -- helpers ---------------------------------------------------------------------------------
    def _drag(self, idx: np.ndarray) -> np.ndarray:
        if self.gas.is_vacuum or idx.size == 0:
            return np.zeros(idx.size)
        slip = np.hypot(*(self.p.u_gas[idx] - self.p.v[idx]).T)
        return drag_rate(self.gas.drag_law, slip, self.p.diameter[idx], self.plan.density,
                         self.gas.density, self.gas.viscosity, self.p.eps_f[idx])

    def _inject(self, t0: float, t1: float) -> None:
        i0 = self._next_inject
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
            self._flag(bad, "injected overlapping a wall")
        self._next_inject = i1
        self._active = np.concatenate([self._active, new[p.status[new] == ACTIVE]])

    def _sample_gas(self, idx: np.ndarray) -> None:
        """The carrier's gas velocity and volume fraction at particles ``idx``, frozen over
        the step; a particle where the field is not defined (NaN) is flagged."""
        if idx.size == 0:
            return
        p = self.p
        if self.carrier.uniform and self._uniform_sampled and self.stress is None:
            return
        u, eps = self.carrier.sample(p.x[idx])
        p.u_gas[idx] = u
        p.eps_f[idx] = eps
        if self.carrier.uniform and self.stress is None:  # the same everywhere: fill once
            p.u_gas[:] = u[0]
            p.eps_f[:] = eps[0]
            self._uniform_sampled = True
            return
        bad = ~(np.isfinite(u).all(axis=1) & np.isfinite(eps))
        if self.stress is not None and not self.gas.is_vacuum:
            a = self.stress.sample(p.x[idx])[0] / self.plan.density
            rate = self._drag(idx)
            ok = (rate > 0.0) & np.isfinite(a).all(axis=1)
            p.u_gas[idx[ok]] += a[ok] / rate[ok, None]
        if np.any(bad):
            self._flag(idx[bad], "outside the gas field")

    def _forced(self, idx) -> np.ndarray:
        """Whether the contacts of particles ``idx`` are forced: the gas moves at the particle
        or gravity acts (their impulse is first order in a piece)."""
        return np.any(self.p.u_gas[idx] != 0.0, axis=1) | bool(np.any(self.gravity != 0.0))

    def _has_time(self, idx) -> np.ndarray:
        """Whether particles ``idx`` (indices or a slice) move further in this step: time
        left, or a contact that may still run into its lead (``contact.lead_steps``)."""
        r = self.remaining[idx]
        return (r > 0.0) | (self.p.in_contact[idx] & (r > -self._lead[idx]))

    def _spend(self, idx: np.ndarray, h: np.ndarray, avail: np.ndarray) -> None:
        """A contact piece of ``h`` out of ``avail`` (time left plus the lead cap): a piece
        that took all of it ends exactly at the lead cap, ``-lead``, not at its round-off."""
        self.remaining[idx] = np.where(h >= avail, -self._lead[idx], self.remaining[idx] - h)

    def _flag(self, idx: np.ndarray, why: str) -> None:
        if idx.size == 0:
            return
        self.p.status[idx] = ERROR
        self.p.in_contact[idx] = False
        self.p.c_slots[idx] = 0
        self.remaining[idx] = 0.0
        self.state.errors.extend((int(i), why) for i in idx)

    # -- flight ----------------------------------------------------------------------------------
    def _flight(self, idx: np.ndarray) -> None:
        p = self.p
        h = self.remaining[idx]
        x0, v0 = p.x[idx], p.v[idx]
        u = p.u_gas[idx]
        g = self.gravity[None, :]
        r = self._drag(idx)
        rh = r * h
        reach = np.where(r > 0.0, -np.expm1(-rh) / np.where(r > 0.0, r, 1.0), h)
        x1 = x0 + u * h[:, None] + (v0 - u) * reach[:, None] + g * (h * h * phi2(rh))[:, None]
        v1 = u + (v0 - u) * np.exp(-rh)[:, None] + g * reach[:, None]
        chord = x1 - x0
        travel = np.hypot(*chord.T)
        near = self.grid.lower_bound(x0) <= p.radius[idx] + travel
        frac = np.full(idx.size, np.inf)
        seg = np.full(idx.size, -1, dtype=np.int64)
        face = np.full(idx.size, NO_FACE, dtype=np.int64)
        normal = np.zeros((idx.size, 2))
        if np.any(near):
            sw = swept_contact_time(x0[near], chord[near], p.radius[idx[near]],
                                    self.walls.collision, 1.0)
            frac[near] = sw.t
            seg[near] = sw.segment
            face[near] = np.where(sw.kind == FACE, sw.segment, NO_FACE)
            normal[near] = np.nan_to_num(sw.normal)
        hit = np.isfinite(frac)
        # no contact: whole remaining time in flight
        miss = ~hit
        p.x[idx[miss]] = x1[miss]
        p.v[idx[miss]] = v1[miss]
        self.remaining[idx[miss]] = 0.0
        if not np.any(hit):
            return
        f = frac[hit]
        rr = r[hit]
        uh = u[hit]
        # time at which the path reaches fraction f of the chord: exact in a stagnant gas
        # without gravity (a straight path), the chord's fraction of the step otherwise
        target = f * reach[hit]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_hit = np.where(rr > 0.0, -np.log1p(-rr * target) / np.where(rr > 0, rr, 1.0),
                             target)
        curved = np.any(uh != 0.0, axis=1) | bool(np.any(self.gravity != 0.0))
        t_hit = np.where(curved, f * h[hit], t_hit)
        t_hit = np.minimum(t_hit, h[hit])
        ih = idx[hit]
        p.x[ih] = x0[hit] + f[:, None] * chord[hit]
        reach_hit = np.where(rr > 0.0, -np.expm1(-rr * t_hit) / np.where(rr > 0.0, rr, 1.0),
                             t_hit)
        p.v[ih] = uh + (v0[hit] - uh) * np.exp(-rr * t_hit)[:, None] + g * reach_hit[:, None]
        self.remaining[ih] -= t_hit
        self._start_contact(ih, seg[hit], normal[hit], rr, hold=self._hold_speed(ih, rr, uh),
                            face=face[hit])
        if self.integrator != "exact":
            self._open_simultaneous(ih)

    def _open_simultaneous(self, idx: np.ndarray) -> None:
        """Sub-stepped integrators: a second feature touched at the same moment as the one
        found from flight (within :data:`TOUCH_TOLERANCE`, as in a concave corner hit on its
        bisector) opens slot 1 at once, with zero overlap; both contacts then take their
        constants from the speed (as the ``exact`` path does for a hit on two walls)."""
        p = self.p
        radius = p.radius[idx]
        feats = contact_features(p.x[idx], radius * (1.0 + TOUCH_TOLERANCE),
                                 self.walls.collision)
        if feats.particle.size == 0:
            return
        cls = _classify(p.x[idx], radius, feats, p.c_normal[idx][:, :1],
                        np.ones((idx.size, 1), bool))
        loc = cls["loc"]
        cand = np.flatnonzero(~cls["cont"])
        if cand.size == 0:
            return
        order = cand[np.lexsort((feats.distance[cand], loc[cand]))]
        first = order[np.unique(loc[order], return_index=True)[1]]
        both = idx[loc[first]]
        self._start_contact(both, feats.segment[first], feats.normal[first], self._drag(both),
                            slot=1, from_speed=True)
        self._set_constants(both, 0, p.c_v_in[both, 0], p.c_n_in[both, 0], True)

    def _hold_speed(self, idx: np.ndarray, rate: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Least normal speed (m/s) from which a contact's constants are set, so that the
        spring holds :data:`~particle_erosion.contact.model.HOLD_FACTOR` times the drag
        ``m r |u - v|`` at the overlap limit: ``sqrt(HOLD_FACTOR r delta_max |u - v|)``."""
        p = self.p
        frac = float(self.model.max_overlap_fraction or 0.0)
        slip = np.hypot(u[:, 0] - p.v[idx, 0], u[:, 1] - p.v[idx, 1])
        return np.sqrt(HOLD_FACTOR * rate * frac * p.diameter[idx] * slip)

    def _set_constants(self, idx: np.ndarray, slot: int, v: np.ndarray, normal: np.ndarray,
                       from_speed: bool, hold: np.ndarray | None = None) -> None:
        """Constants of contact ``slot`` of particles ``idx`` from the velocity ``v`` at its
        onset and its ``normal``.

        From the normal and tangential speeds, as for a hit from flight; ``from_speed`` (a
        contact in a corner, see :meth:`_single_piece`) sets the stiffness from the
        particle's speed instead: the normal speed is raised to at least
        :data:`ONSET_NORMAL_FLOOR` of the speed, then both are scaled to make it the speed,
        so that the restitution targets still follow the impact angle. ``hold`` (a hit from
        flight, :meth:`_hold_speed`) raises the normal speed to at least it, the tangential
        speed scaled with it (the impact angle kept).
        """
        p = self.p
        vn = np.sum(v * normal, axis=1)
        vt = v - vn[:, None] * normal
        v0n = np.maximum(-vn, 0.0)
        v0t = np.hypot(*vt.T)
        if from_speed:
            speed = np.hypot(*v.T)
            v0n = np.maximum(v0n, ONSET_NORMAL_FLOOR * speed)
            lam = np.where(v0n > 0.0, speed / np.where(v0n > 0.0, v0n, 1.0), 1.0)
            v0n, v0t = lam * v0n, lam * v0t
        if hold is not None:
            up = (hold > v0n) & (v0n > 0.0)
            v0t = np.where(up, v0t * (hold / np.where(v0n > 0.0, v0n, 1.0)), v0t)
            v0n = np.where(up, hold, v0n)
        k = self.model.constants_arrays(p.mass[idx], p.diameter[idx], v0n, v0t)
        for name in ("e_n", "e_t", "t_col", "k_n", "eta_n", "k_t", "eta_t", "psi_n",
                     "omega_n", "psi_t"):
            getattr(p, f"c_{name}")[idx, slot] = k[name]

    def _start_contact(self, idx: np.ndarray, seg: np.ndarray, normal: np.ndarray,
                       rate: np.ndarray, slot: int = 0, from_speed: bool = False,
                       hold: np.ndarray | None = None, face: np.ndarray | None = None
                       ) -> None:
        """Open contact ``slot`` of particles ``idx`` on collision segments ``seg`` with
        ``normal``, at the current position, velocity and time (constants: see
        :meth:`_set_constants`); ``face``: the segment of a face hit (``NO_FACE`` for a vertex
        or not known, the default)."""
        p = self.p
        v = p.v[idx]
        self._set_constants(idx, slot, v, normal, from_speed, hold)
        p.in_contact[idx] = True
        p.c_slots[idx] = slot + 1
        s = slot
        p.c_element[idx, s] = self.walls.element[seg]
        p.c_wall[idx, s] = self.walls.primary.wall_index[self.walls.element[seg]]
        p.c_normal[idx, s] = normal
        p.c_n_in[idx, s] = normal
        p.c_v_in[idx, s] = v
        p.c_x_in[idx, s] = p.x[idx]
        p.c_stretch[idx, s] = 0.0
        p.c_overlap[idx, s] = 0.0
        p.c_steps[idx, s] = 0
        p.c_drag_rate[idx, s] = rate
        p.c_t_onset[idx, s] = self.state.time + self.dt - self.remaining[idx]
        p.c_work_n[idx, s] = 0.0
        p.c_work_t[idx, s] = 0.0
        p.c_max_overlap[idx, s] = 0.0
        p.c_face[idx, s] = NO_FACE if face is None else face

    # -- contact ---------------------------------------------------------------------------------
    def _contact_piece(self, idx: np.ndarray) -> None:
        """One contact piece of particles ``idx``: closed form with one slot, the pair's
        exponential with two."""
        p = self.p
        two = p.c_slots[idx] == 2
        if np.any(~two):
            self._single_piece(idx[~two])
        if np.any(two):
            self._pair_piece(idx[two])

    def _single_params(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """Slot 0's oscillators at the start of a piece (see ``propagator``)."""
        p = self.p
        n = p.c_normal[idx, 0]
        tdir = np.column_stack([-n[:, 1], n[:, 0]])
        v = p.v[idx]
        r = p.c_drag_rate[idx, 0]
        psi_n, omega_n, psi_t = p.c_psi_n[idx, 0], p.c_omega_n[idx, 0], p.c_psi_t[idx, 0]
        psi = psi_n + 0.5 * r
        return {"n": n, "t": tdir, "y0": p.c_overlap[idx, 0], "yd0": -np.sum(v * n, axis=1),
                "w0": np.sum(p.c_stretch[idx, 0] * tdir, axis=1), "wd0": np.sum(v * tdir, axis=1),
                "r": r, "psi": psi, "w2": omega_n**2 + psi_n**2 - psi**2, "a": psi_t + 0.5 * r,
                "psi_t": psi_t}

    @staticmethod
    def _single_eval(q: dict[str, np.ndarray], h: np.ndarray) -> dict[str, np.ndarray]:
        """Slot 0's exact piece of at most ``h``, shortened to the overlap's return to zero
        (``ending``); with the largest overlap inside and the displacement."""
        y0, yd0, w0, wd0 = q["y0"], q["yd0"], q["w0"], q["wd0"]
        psi, om = q["psi"], q["om"]
        t_exit = normal_exit_time(y0, yd0, psi, om)
        ending = t_exit <= h
        h = np.where(ending, t_exit, h)
        y1, yd1 = normal_propagate(h, y0, yd0, psi, om)
        y1 = np.where(ending, 0.0, y1)
        w1, wd1 = tangential_propagate(h, w0, wd0, q["a"], q["psi_t"])
        phi = np.arctan2(y0, (yd0 + psi * y0) / om)
        t_star = (np.arctan2(om, psi) - phi) / om
        inside = (t_star > 0.0) & (t_star < h)
        y_star, _ = normal_propagate(np.where(inside, t_star, 0.0), y0, yd0, psi, om)
        dx = -(y1 - y0)[:, None] * q["n"] + (w1 - w0)[:, None] * q["t"]
        return {"h": h, "ending": ending, "y1": y1, "yd1": yd1, "w1": w1, "wd1": wd1,
                "peak": np.maximum(y1, np.where(inside, y_star, 0.0)), "dx": dx}

    @staticmethod
    def _single_dx(q: dict[str, np.ndarray], tau: np.ndarray) -> np.ndarray:
        """Displacement after ``tau`` of slot 0's exact piece."""
        y, _ = normal_propagate(tau, q["y0"], q["yd0"], q["psi"], q["om"])
        w, _ = tangential_propagate(tau, q["w0"], q["wd0"], q["a"], q["psi_t"])
        return -(y - q["y0"])[:, None] * q["n"] + (w - q["w0"])[:, None] * q["t"]

    def _piece_limit(self, idx: np.ndarray, q: dict[str, np.ndarray]) -> np.ndarray:
        """Longest single-contact piece: ``t_col / steps_per_contact``, plus, on a face, the
        time it surely stays the contact feature (``contact.face_pieces``)."""
        p = self.p
        limit = p.c_t_col[idx, 0] / self.steps_per_contact
        face = p.c_face[idx, 0].astype(np.int64)
        # the gas's and gravity's impulse is first order in the piece: not on longer pieces
        on = (face != NO_FACE) & ~self._forced(idx)
        if np.any(on):
            walls = self.walls.collision
            f = face[on]
            # the contact frame's tangent along the face's (+-1), then the motion's direction
            c = np.sign(np.sum(q["t"][on] * walls.tangent[f], axis=1))
            u0 = c * q["wd0"][on]
            ahead = np.where(u0 >= 0.0, 1.0, -1.0)
            room_ahead, room_behind = face_rooms(p.x[idx[on]], f, ahead, walls)
            limit[on] = limit[on] + face_piece_time(
                room_ahead, room_behind, ahead * c * q["w0"][on], np.abs(u0), q["a"][on],
                q["psi_t"][on])
        return limit

    def _single_piece(self, idx: np.ndarray) -> None:
        """A piece of particles with one contact: exact, the normal frozen over at most
        :meth:`_piece_limit`; cut short where the surface touches a second feature (which then
        opens slot 1)."""
        p = self.p
        q = self._single_params(idx)
        if np.any(q["w2"] <= 0.0):
            bad = q["w2"] <= 0.0
            self._flag(idx[bad], "drag over-damps the contact")
            idx = idx[~bad]
            q = {k: v[~bad] for k, v in q.items()}
            if idx.size == 0:
                return
        q["om"] = np.sqrt(q["w2"])
        radius = p.radius[idx]
        x0 = p.x[idx].copy()
        avail = self.remaining[idx] + self._lead[idx]
        res = self._single_eval(q, np.minimum(avail, self._piece_limit(idx, q)))
        feats = contact_features(x0 + res["dx"], radius, self.walls.collision)
        cls = _classify(x0, radius, feats, p.c_normal[idx][:, :1], np.ones((idx.size, 1), bool))
        touch, tau = _first_touch(q, x0, radius, feats, cls, res["h"], self._single_dx)
        trunc = touch >= 0
        if np.any(trunc):
            cut = self._single_eval({k: v[trunc] for k, v in q.items()}, tau[trunc])
            for k in res:
                res[k][trunc] = cut[k]
        h, y1, yd1, w1, wd1 = res["h"], res["y1"], res["yd1"], res["w1"], res["wd1"]
        y0, yd0, w0, wd0, r = q["y0"], q["yd0"], q["w0"], q["wd0"], q["r"]
        p.c_max_overlap[idx, 0] = np.maximum(p.c_max_overlap[idx, 0], res["peak"])
        # works of the contact forces over the piece: the spring's, plus the dashpot's share of
        # the oscillator's energy loss (dE/dt = -(eta + m r) y'^2, exact for the propagator)
        m = p.mass[idx]
        k_n, eta_n = p.c_k_n[idx, 0], p.c_eta_n[idx, 0]
        k_t, eta_t = p.c_k_t[idx, 0], p.c_eta_t[idx, 0]
        p.c_work_n[idx, 0] += 0.5 * k_n * (y1**2 - y0**2) + dashpot_work(m, k_n, eta_n, r, y0,
                                                                         yd0, y1, yd1)
        p.c_work_t[idx, 0] += 0.5 * k_t * (w1**2 - w0**2) + dashpot_work(m, k_t, eta_t, r, w0,
                                                                         wd0, w1, wd1)
        p.x[idx] = x0 + res["dx"]
        v_new = -yd1[:, None] * q["n"] + wd1[:, None] * q["t"]
        # constant forcing by a moving gas and gravity, an impulse (first order in h)
        v_new += (r * h)[:, None] * p.u_gas[idx] + h[:, None] * self.gravity[None, :]
        p.v[idx] = v_new
        p.c_stretch[idx, 0] = w1[:, None] * q["t"]
        p.c_overlap[idx, 0] = y1
        p.c_steps[idx, 0] += 1
        self._spend(idx, h, avail)
        ending = res["ending"]
        if np.any(trunc):  # the surface touched a second feature: slot 1 opens there
            it, ft = idx[trunc], touch[trunc]
            xt = p.x[it]
            pt = np.column_stack([feats.point_x[ft], feats.point_y[ft]])
            normal = feats.normal[ft]
            rel = xt - pt
            dist = np.hypot(*rel.T)
            vert = (feats.kind[ft] == VERTEX) & (dist > 0.0)
            normal = np.where(vert[:, None], rel / np.where(vert, dist, 1.0)[:, None], normal)
            self._start_contact(it, feats.segment[ft], normal, self._drag(it), slot=1,
                                from_speed=True)
            # touching it already where slot 0 began: a hit on two walls at once, whose
            # contacts both take their stiffness from the speed (slot 0's again, from its onset)
            rel0 = p.c_x_in[it, 0] - pt
            gap0 = np.where(feats.kind[ft] == VERTEX, np.hypot(*rel0.T),
                            np.sum(rel0 * feats.normal[ft], axis=1)) - p.radius[it]
            both = it[gap0 <= TOUCH_TOLERANCE * p.radius[it]]
            if both.size:
                self._set_constants(both, 0, p.c_v_in[both, 0], p.c_n_in[both, 0], True)
        roles = np.zeros((idx.size, K_SLOTS), dtype=np.int8)
        roles[:, 0] = np.where(ending | trunc, 0, KEEP)
        lost = self._reevaluate(idx, x0, feats, roles)
        # slot 0 re-evaluated where the piece was cut short (not if it did not move)
        again = trunc & ~ending & (h > 0.0)
        if np.any(again):
            ia = idx[again]
            roles = np.zeros((ia.size, K_SLOTS), dtype=np.int8)
            roles[:, 0], roles[:, 1] = KEEP, SINK
            f2 = contact_features(p.x[ia], p.radius[ia], self.walls.collision)
            lost[again] = self._reevaluate(ia, x0[again], f2, roles)
        lost[:, 0] |= ending
        self._end_slots(idx, lost)

    def _pair_piece(self, idx: np.ndarray) -> None:
        """A piece of particles with two contacts: the exact flow of the linear pair with both
        normals frozen (:func:`pair_system`), over at most the shorter ``t_col /
        steps_per_contact``, cut short where one overlap returns to zero (that slot ends)."""
        p = self.p
        m = p.mass[idx]
        n = p.c_normal[idx]
        tdir = np.stack([-n[..., 1], n[..., 0]], axis=-1)
        v0 = p.v[idx]
        y0 = p.c_overlap[idx]
        w0 = np.sum(p.c_stretch[idx] * tdir, axis=2)
        k_n, eta_n, k_t, eta_t = p.c_k_n[idx], p.c_eta_n[idx], p.c_k_t[idx], p.c_eta_t[idx]
        r = p.c_drag_rate[idx, 0]
        avail = self.remaining[idx] + self._lead[idx]
        h = np.minimum(avail, np.min(p.c_t_col[idx], axis=1) / self.steps_per_contact)
        a, z0, scale = pair_system(m, h, n, y0, w0, k_n, eta_n, k_t, eta_t, r, p.u_gas[idx], v0,
                                   self.gravity)
        span = scale * h

        def overlaps(z, sel):
            return y0[sel] - np.einsum("mj,msj->ms", span[sel, None] * z[:, 0:2], n[sel])

        frac = np.ones(idx.size)
        y_end = overlaps(pair_state(a, z0, frac), slice(None))
        out = np.any(y_end <= 0.0, axis=1)
        if np.any(out):  # first return of an overlap to zero, by bisection
            lo, hi = np.zeros(np.count_nonzero(out)), np.ones(np.count_nonzero(out))
            y_hi = y_end[out]
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                y_mid = overlaps(pair_state(a[out], z0[out], mid), out)
                pos = np.min(y_mid, axis=1) > 0.0
                lo = np.where(pos, mid, lo)
                hi = np.where(pos, hi, mid)
                y_hi = np.where(pos[:, None], y_hi, y_mid)
            frac[out] = hi
            y_end[out] = y_hi
        ended = out[:, None] & (y_end <= 0.0)
        z1, gram = pair_gram(a, z0, frac)
        d1 = span[:, None] * z1[:, 0:2]
        v1 = scale[:, None] * z1[:, 2:4]
        y1 = np.where(ended, 0.0, y0 - np.einsum("mj,msj->ms", d1, n))
        w1 = w0 + np.einsum("mj,msj->ms", d1, tdir)
        gv = gram[:, 2:4, 2:4] * (h * scale * scale)[:, None, None]  # int v v^T dt
        # largest overlap inside the piece: where its rate changes sign, by bisection
        yd0 = -np.einsum("mj,msj->ms", v0, n)
        yd1 = -np.einsum("mj,msj->ms", v1, n)
        peak = np.maximum(p.c_max_overlap[idx], y1)
        turn = (yd0 > 0.0) & (yd1 <= 0.0)
        for s in range(K_SLOTS):
            sel = turn[:, s]
            if not np.any(sel):
                continue
            lo, hi = np.zeros(np.count_nonzero(sel)), frac[sel].copy()
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                z = pair_state(a[sel], z0[sel], mid)
                rising = -np.sum(z[:, 2:4] * n[sel, s], axis=1) > 0.0
                lo = np.where(rising, mid, lo)
                hi = np.where(rising, hi, mid)
            y_top = overlaps(pair_state(a[sel], z0[sel], lo), sel)[:, s]
            peak[sel, s] = np.maximum(peak[sel, s], y_top)
        p.c_max_overlap[idx] = peak
        p.c_work_n[idx] += 0.5 * k_n * (y1**2 - y0**2) + eta_n * np.einsum(
            "msi,mij,msj->ms", n, gv, n)
        p.c_work_t[idx] += 0.5 * k_t * (w1**2 - w0**2) + eta_t * np.einsum(
            "msi,mij,msj->ms", tdir, gv, tdir)
        x0 = p.x[idx].copy()
        p.x[idx] = x0 + d1
        p.v[idx] = v1
        p.c_stretch[idx] = w1[..., None] * tdir
        p.c_overlap[idx] = y1
        p.c_steps[idx] += 1
        self._spend(idx, frac * h, avail)
        feats = contact_features(p.x[idx], p.radius[idx], self.walls.collision)
        roles = np.where(ended, SINK, KEEP).astype(np.int8)
        lost = self._reevaluate(idx, x0, feats, roles)
        self._end_slots(idx, lost | ended)

    # -- sub-stepped contacts: the paper's scheme and velocity Verlet ---------------------------
    def _paper_onset(self, idx: np.ndarray, act: np.ndarray) -> None:
        """``paper``: a slot takes its constants, onset velocity, position and time at its first
        sub-step with ``delta_n > 0`` (the scheme of Section VIII); a slot opened at its exact
        touch (no overlap yet) spends its first sub-step without contact force."""
        p = self.p
        onset = act & (p.c_steps[idx] == 0) & (p.c_overlap[idx] > 0.0)
        for s in range(K_SLOTS):
            for pair in (False, True):
                sel = onset[:, s] & ((p.c_slots[idx] == 2) == pair)
                if not np.any(sel):
                    continue
                i = idx[sel]
                self._set_constants(i, s, p.v[i], p.c_normal[i, s], pair)
                p.c_v_in[i, s] = p.v[i]
                p.c_n_in[i, s] = p.c_normal[i, s]
                p.c_x_in[i, s] = p.x[i]
                p.c_t_onset[i, s] = self.state.time + self.dt - self.remaining[i]
                p.c_stretch[i, s] = 0.0
                p.c_work_n[i, s] = 0.0
                p.c_work_t[i, s] = 0.0
                p.c_max_overlap[i, s] = 0.0

    def _substep_piece(self, idx: np.ndarray) -> None:
        """One contact sub-step ``h = min(time left, t_col / steps_per_contact)`` (the shortest
        ``t_col`` of the particle's slots) of the ``paper`` or ``verlet`` integrator, with the
        forces of every slot summed and each slot's normal frozen over the sub-step; then the
        closest features are found again (the normal turns on a curved wall), contacts whose
        overlap returned to zero end, and a feature touched during the sub-step opens a free
        slot.

        * ``paper`` (:mod:`~particle_erosion.contact.integrators.paper`): explicit Euler for the
          velocity, trapezoidal for the position, constants and ``v_0`` at the first sub-step
          with ``delta_n > 0``; a contact ends after the sub-step that leaves no overlap.
        * ``verlet`` (:mod:`~particle_erosion.contact.integrators.verlet`): velocity Verlet,
          the dashpots and drag at the end-of-step velocity (implicit, closed form: a 2x2
          system with two slots), the last sub-step shortened to end where the overlap is
          zero (a quadratic in the sub-step length along the frozen normal).

        Works: the trapezoidal rule of ``-F·v`` (``verlet``), ``-h F (v^n + v^{n+1})/2``
        (``paper``), as in the single-impact integrators.
        """
        p = self.p
        paper = self.integrator == "paper"
        act = np.arange(K_SLOTS)[None, :] < p.c_slots[idx][:, None]
        if paper:
            self._paper_onset(idx, act)
        m = p.mass[idx]
        n = p.c_normal[idx]
        tdir = np.stack([-n[..., 1], n[..., 0]], axis=-1)
        y0 = np.where(act, p.c_overlap[idx], 0.0)
        w0 = np.where(act, np.sum(p.c_stretch[idx] * tdir, axis=2), 0.0)
        forced = act & (y0 > 0.0) if paper else act
        kn = np.where(forced, p.c_k_n[idx], 0.0)
        en = np.where(forced, p.c_eta_n[idx], 0.0)
        kt = np.where(forced, p.c_k_t[idx], 0.0)
        et = np.where(forced, p.c_eta_t[idx], 0.0)
        v0 = p.v[idx]
        x0 = p.x[idx].copy()
        r = p.c_drag_rate[idx, 0]
        u = p.u_gas[idx]
        g = self.gravity[None, :]
        t_col = np.min(np.where(act, p.c_t_col[idx], np.inf), axis=1)
        h = np.minimum(self.remaining[idx], t_col / self.steps_per_contact)
        vn0 = v0[:, None, 0] * n[..., 0] + v0[:, None, 1] * n[..., 1]
        vt0 = v0[:, None, 0] * tdir[..., 0] + v0[:, None, 1] * tdir[..., 1]
        fn0 = kn * y0 - en * vn0
        ft0 = -kt * w0 - et * vt0
        fc = fn0[..., None] * n + ft0[..., None] * tdir
        f0 = (fc[:, 0] + fc[:, 1]) + (m * r)[:, None] * (u - v0) + m[:, None] * g
        ending = np.zeros_like(act)
        if paper:
            v1 = v0 + (h / m)[:, None] * f0
            dx = h[:, None] * (0.5 * (v0 + v1))
            y1 = y0 - (dx[:, None, 0] * n[..., 0] + dx[:, None, 1] * n[..., 1])
            w1 = w0 + (dx[:, None, 0] * tdir[..., 0] + dx[:, None, 1] * tdir[..., 1])
            vn1 = v1[:, None, 0] * n[..., 0] + v1[:, None, 1] * n[..., 1]
            vt1 = v1[:, None, 0] * tdir[..., 0] + v1[:, None, 1] * tdir[..., 1]
            dwn = -h[:, None] * fn0 * (0.5 * (vn0 + vn1))
            dwt = -h[:, None] * ft0 * (0.5 * (vt0 + vt1))
            peak = y0
            ending = act & (y1 <= 0.0)
        else:
            vh = v0 + (0.5 * h / m)[:, None] * f0
            dx = h[:, None] * vh
            y1 = y0 - (dx[:, None, 0] * n[..., 0] + dx[:, None, 1] * n[..., 1])
            # the overlap returns to zero within the sub-step: shorten it to that moment,
            # y0 - vn0 h - (F.n / 2m) h^2 = 0 (the smaller positive root, no cancellation)
            out = act & (y0 > 0.0) & (y1 <= 0.0)
            if np.any(out):
                fnt = f0[:, None, 0] * n[..., 0] + f0[:, None, 1] * n[..., 1]
                aa = 0.5 * fnt / m[:, None]
                disc = np.maximum(vn0 * vn0 + 4.0 * aa * y0, 0.0)
                with np.errstate(divide="ignore", invalid="ignore"):
                    root = np.where(out, 2.0 * y0 / (vn0 + np.sqrt(disc)), np.inf)
                root = np.where(np.isfinite(root) & (root >= 0.0), root, np.inf)
                cut = np.min(root, axis=1)
                short = np.isfinite(cut) & (cut < h)
                h = np.where(short, cut, h)
                ending = out & (root <= h[:, None])
                vh = v0 + (0.5 * h / m)[:, None] * f0
                dx = h[:, None] * vh
                y1 = y0 - (dx[:, None, 0] * n[..., 0] + dx[:, None, 1] * n[..., 1])
            y1 = np.where(ending, 0.0, y1)
            w1 = w0 + (dx[:, None, 0] * tdir[..., 0] + dx[:, None, 1] * tdir[..., 1])
            a = 0.5 * h / m
            mr = m * r
            c00 = (en * n[..., 0] * n[..., 0] + et * tdir[..., 0] * tdir[..., 0]).sum(axis=1)
            c01 = (en * n[..., 0] * n[..., 1] + et * tdir[..., 0] * tdir[..., 1]).sum(axis=1)
            c11 = (en * n[..., 1] * n[..., 1] + et * tdir[..., 1] * tdir[..., 1]).sum(axis=1)
            fs = (kn * y1)[..., None] * n - (kt * w1)[..., None] * tdir
            rhs = vh + a[:, None] * ((fs[:, 0] + fs[:, 1]) + mr[:, None] * u + m[:, None] * g)
            m00 = 1.0 + a * (c00 + mr)
            m01 = a * c01
            m11 = 1.0 + a * (c11 + mr)
            det = m00 * m11 - m01 * m01
            v1 = np.column_stack([(m11 * rhs[:, 0] - m01 * rhs[:, 1]) / det,
                                  (m00 * rhs[:, 1] - m01 * rhs[:, 0]) / det])
            vn1 = v1[:, None, 0] * n[..., 0] + v1[:, None, 1] * n[..., 1]
            vt1 = v1[:, None, 0] * tdir[..., 0] + v1[:, None, 1] * tdir[..., 1]
            fn1 = kn * y1 - en * vn1
            ft1 = -kt * w1 - et * vt1
            dwn = -0.5 * h[:, None] * (fn0 * vn0 + fn1 * vn1)
            dwt = -0.5 * h[:, None] * (ft0 * vt0 + ft1 * vt1)
            peak = y1
        p.c_work_n[idx] += np.where(forced, dwn, 0.0)
        p.c_work_t[idx] += np.where(forced, dwt, 0.0)
        p.c_max_overlap[idx] = np.maximum(p.c_max_overlap[idx], np.where(forced, peak, 0.0))
        p.c_steps[idx] += forced
        p.x[idx] = x0 + dx
        p.v[idx] = v1
        p.c_stretch[idx] = np.where(act[..., None], w1[..., None] * tdir, 0.0)
        p.c_overlap[idx] = np.where(act, y1, 0.0)
        self.remaining[idx] -= h
        radius = p.radius[idx]
        feats = contact_features(p.x[idx], radius, self.walls.collision)
        roles = np.where(act, np.where(ending, SINK, KEEP), 0).astype(np.int8)
        new_f = np.full(idx.size, -1, dtype=np.int64)
        if feats.particle.size:
            cls = _classify(x0, radius, feats, p.c_normal[idx], roles > 0)
            loc = cls["loc"]
            cand = np.flatnonzero(~cls["cont"] & (cls["over"] > TOUCH_TOLERANCE * radius[loc]))
            if cand.size:
                order = cand[np.lexsort((-cls["over"][cand], loc[cand]))]
                first = order[np.unique(loc[order], return_index=True)[1]]
                new_f[loc[first]] = first
        lost = self._reevaluate(idx, x0, feats, roles)
        self._end_slots(idx, (lost | ending) & act)
        opens = np.flatnonzero((new_f >= 0) & (p.c_slots[idx] < K_SLOTS)
                               & (p.status[idx] == ACTIVE))
        if opens.size:  # a feature touched during the sub-step: a new contact, already pressed
            f = new_f[opens]
            io = idx[opens]
            over = radius[opens] - feats.distance[f]
            for s in range(K_SLOTS):
                sel = p.c_slots[io] == s
                if np.any(sel):
                    ii = io[sel]
                    self._start_contact(ii, feats.segment[f[sel]], feats.normal[f[sel]],
                                        self._drag(ii), slot=s, from_speed=True)
                    p.c_overlap[ii, s] = over[sel]

    def _reevaluate(self, idx: np.ndarray, x0: np.ndarray, feats, roles: np.ndarray
                    ) -> np.ndarray:
        """Find each kept slot's feature again after a piece: new normal and overlap.

        ``feats`` are the contact features of particles ``idx`` (at their current positions),
        ``x0`` their positions at the piece's start, ``roles`` (m, K_SLOTS) :data:`KEEP` for a
        slot to re-evaluate, :data:`SINK` for one that takes part in the matching but is left
        as it is (ended in the piece, or just opened), 0 for none. Each feature goes to the
        taking-part slot of closest normal (:func:`_classify`); a kept slot takes the deepest
        of the features that continue it. Returns the kept slots left without a feature
        (their contact is over).
        """
        p = self.p
        lost = roles == KEEP
        part = roles > 0
        if not np.any(lost) or feats.particle.size == 0:
            return lost
        radius = p.radius[idx]
        cls = _classify(x0, radius, feats, p.c_normal[idx], part)
        loc, over, best, cont = cls["loc"], cls["over"], cls["best"], cls["cont"]
        for s in range(K_SLOTS):
            sel = np.flatnonzero(cont & (best == s) & (roles[loc, s] == KEEP))
            if sel.size == 0:
                continue
            order = sel[np.lexsort((-over[sel], loc[sel]))]
            first = order[np.unique(loc[order], return_index=True)[1]]
            who = loc[first]
            ik = idx[who]
            lost[who, s] = False
            p.c_overlap[ik, s] = over[first]
            n_new = feats.normal[first]
            st = p.c_stretch[ik, s]
            mag = np.hypot(*st.T)
            st = st - np.sum(st * n_new, axis=1)[:, None] * n_new
            smag = np.hypot(*st.T)
            p.c_stretch[ik, s] = np.where(smag[:, None] > 0.0,
                                          st * (mag / np.where(smag > 0.0, smag, 1.0))[:, None],
                                          0.0)
            p.c_normal[ik, s] = n_new
            p.c_face[ik, s] = np.where(feats.kind[first] == VERTEX, NO_FACE,
                                       feats.segment[first])
        return lost

    def _end_slots(self, idx: np.ndarray, ended: np.ndarray) -> None:
        """Record the events of the slots ``ended`` (m, K_SLOTS) of particles ``idx`` and
        close them; a remaining slot 1 moves to slot 0."""
        p = self.p
        for s in range(K_SLOTS):
            if np.any(ended[:, s]):
                i = idx[ended[:, s]]
                p.c_overlap[i, s] = 0.0
                self._end_contact(i, s)
        if not np.any(ended):
            return
        move = ended[:, 0] & ~ended[:, 1] & (p.c_slots[idx] == 2)
        if np.any(move):
            p.move_slot(idx[move], 1, 0)
        p.c_slots[idx] -= np.sum(ended, axis=1)
        p.in_contact[idx] = p.c_slots[idx] > 0

    def _end_contact(self, idx: np.ndarray, s: int = 0) -> None:
        p = self.p
        self._record_events(
            idx, element=p.c_element[idx, s], wall=p.c_wall[idx, s],
            t_onset=p.c_t_onset[idx, s], t_end=self.state.time + self.dt - self.remaining[idx],
            x_in=p.c_x_in[idx, s], v_in=p.c_v_in[idx, s], v_out=p.v[idx], n_in=p.c_n_in[idx, s],
            work_n=p.c_work_n[idx, s], work_t=p.c_work_t[idx, s],
            max_overlap=p.c_max_overlap[idx, s], steps=p.c_steps[idx, s],
            e_n_target=p.c_e_n[idx, s], e_t_target=p.c_e_t[idx, s])

    def _record_event_rows(self, n_ev: int) -> None:
        """Record the first ``n_ev`` events of the compiled path's event buffer
        (``ev[block, field, event]``, ``kernels_numba.EVENT_BLOCK`` events a block, a row for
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
                e_t_target=et[lay.EV_E_T_TARGET], owned=True, count=False)
        self._count_impacts(np.concatenate(ids))

    def _record_events(self, idx, *, element, wall, t_onset, t_end, x_in, v_in, v_out, n_in,
                       work_n, work_t, max_overlap, steps, e_n_target, e_t_target,
                       owned: bool = False, count: bool = True) -> None:
        """Append ended contacts to the event table, with their derived columns (recovered
        restitution against the onset normal, angle, speed, erosion of the work model).
        ``owned``: the arrays given are the caller's own, not to be changed later (the table
        keeps them without a copy). ``count``: add them to the particles' impact counts (else
        the caller does, :meth:`_count_impacts`)."""
        p = self.p
        n = idx.size
        speed, beta, e_n, e_t, eps = self._derive_events(v_in, v_out, n_in, work_n, work_t,
                                                         e_n_target, e_t_target, p.mass[idx])
        self.events.append(
            particle=idx, element=element, wall=wall, t_onset=t_onset, t_end=t_end,
            x_onset=x_in[:, 0], y_onset=x_in[:, 1],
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

    # -- the Numba fast path ---------------------------------------------------------------------
    def _numba_setup(self) -> None:
        from particle_erosion import kernels_numba as kn

        walls = self.walls.collision
        self._kn = kn
        self._tables = kn.wall_tables(walls)
        r_max = float(self.p.radius.max())
        cell = max(r_max, float(np.median(walls.length)))
        pad = self.grid.lower
        self._cells = kn.CellGrid(walls, pad, self.grid.upper, cell, r_max * 1.001)
        m = self.model
        self._model_args = (
            1 if m.closure == "mp" else 0,
            *kn.restitution_table(m.restitution),
            float(m.max_overlap_fraction or 0.0),
            float(m.collision_time or 0.0), 1 if m.overlap_rule == "general" else 0)
        self._wall_of = np.asarray(self.walls.primary.wall_index, dtype=np.int64)
        n_seg = self._tables["a"].shape[0]
        # the compiled calls' workspace, kept from one call to the next (advance's is its tail)
        self._run_ws = kn.run_workspace(self.p.n, n_seg)
        self._adv_ws = self._run_ws[-2:]
        # blocks of events, a row per field in each (the rows become the event table's columns)
        rows = kn.EVENTS_PER_PARTICLE * self.p.n + 128
        self._ev = np.zeros((-(-rows // kn.EVENT_BLOCK), lay.EVENT_FIELDS, kn.EVENT_BLOCK))
        n = self.p.n
        g = self.gas
        d = self.p.diameter
        self._drag_k = np.empty((n, lay.DRAG_K_FIELDS))  # the factors of the drag rate
        self._drag_k[:, lay.DRAG_K_RE] = g.density * d / g.viscosity
        self._drag_k[:, lay.DRAG_K_STOKES] = (kn.STOKES_RATE_FACTOR * g.viscosity
                                              / (self.plan.density * d * d))
        self._act_buf = np.zeros(n, dtype=np.int64)
        self._log_re = np.full((n, lay.LOG_RE_FIELDS), np.nan)  # run_steps' ln Re, kept
        if self._log_re_restored is not None:
            self._log_re[:] = self._log_re_restored
        self._err = np.zeros((n + 1, lay.ERROR_FIELDS), dtype=np.int64)
        self._plan_clear = (self.grid.lower_bound(self.plan.position)
                            >= self.p.radius).astype(np.int64)
        d = self.domain
        self._bounds = np.array([d.xmin, d.xmax, d.ymin, d.ymax], dtype=float)
        polys = [np.asarray(w.points, dtype=float) for w in self.walls.collision.walls
                 if w.closed]
        self._poly_pts = (np.ascontiguousarray(np.concatenate(polys)) if polys
                          else np.zeros((0, 2)))
        self._poly_start = np.concatenate([[0], np.cumsum([len(q) for q in polys])]
                                          ).astype(np.int64)
        codes = {"inlet": kn.SIDE_INLET, "outlet": kn.SIDE_OUTLET,
                 "symmetry": kn.SIDE_SYMMETRY, "periodic": kn.SIDE_PERIODIC,
                 "wall": kn.SIDE_WALL}
        self._sides = np.array([codes[getattr(d, s)] for s in SIDES], dtype=np.int64)
        r = self.cfg.run
        dtp = np.zeros(lay.DT_PARAMS)  # the compiled _choose_dt's inputs
        dtp[lay.DT_DIAMETER_FRACTION] = r.diameter_fraction_per_step
        dtp[lay.DT_D_MIN] = float(self.plan.diameter.min())
        dtp[lay.DT_VACUUM] = 1.0 if self.gas.is_vacuum else 0.0
        dtp[lay.DT_GAS_MAX_SPEED] = self.carrier.max_speed()
        dtp[lay.DT_RHO_F] = float(self.gas.density)
        dtp[lay.DT_MU] = float(self.gas.viscosity)
        dtp[lay.DT_DRAG] = 0.0 if self.gas.drag_law == "stokes" else 1.0
        dtp[lay.DT_RHO_P] = float(self.plan.density)
        dtp[lay.DT_DRAG_TIME_FRACTION] = r.drag_time_fraction
        dtp[lay.DT_END_TIME] = r.end_time if r.end_time is not None else 0.0
        self._dt_params = dtp
        rules = np.zeros(lay.RULES)  # the two-contact constants
        rules[lay.RULE_COS_SAME] = COS_SAME_CONTACT
        rules[lay.RULE_TOUCH_TOLERANCE] = TOUCH_TOLERANCE
        rules[lay.RULE_BISECTIONS] = BISECTIONS
        rules[lay.RULE_ONSET_FLOOR] = ONSET_NORMAL_FLOOR
        rules[lay.RULE_EXPM_DEGREE] = EXPM_TAYLOR_DEGREE
        rules[lay.RULE_EXPM_NORM] = EXPM_SCALED_NORM
        rules[lay.RULE_EXPM_SQUARINGS] = EXPM_MAX_SQUARINGS
        mu_f = self.cfg.contact.friction_coefficient
        rules[lay.RULE_FRICTION] = math.inf if mu_f is None else mu_f
        self._rules = rules

    def _advance_numba(self, idx: np.ndarray) -> None:
        if not hasattr(self, "_kn"):
            self._numba_setup()
        p, t, c = self.p, self._tables, self._cells
        law = self._kn.DRAG_LAW_CODES[self.gas.drag_law]
        n_ev = self._kn.advance(
            idx, self.state.time + self.dt, self.remaining, p.x, p.v, p.diameter, p.mass,
            float(self.plan.density), p.status, p.in_contact, p.c_slots, p.c_element,
            p.c_wall, p.c_normal, p.c_stretch, p.c_v_in, p.c_n_in, p.c_x_in, p.c_steps,
            p.cf, self.walls.element, self._wall_of,
            p.u_gas, p.eps_f, self.gravity, float(self.gas.density),
            float(self.gas.viscosity), law, self._drag_k, int(self._uniform_sampled),
            *self._model_args,
            float(self.steps_per_contact), INTEGRATOR_CODES[self.integrator], self._rules,
            t["a"], t["b"], t["tang"], t["normal"], t["length"], t["seg_closed"],
            t["end_vertex"],
            t["vert"], t["v_in"], t["v_out"], t["v_closed"], t["n_mid"],
            self.grid.distance, self.grid.lower, self.grid.spacing, c.lower, c.cell, c.nx,
            c.ny, c.start, c.items, self._ev, 0, MAX_PIECES_PER_STEP,
            np.empty((0, self._kn.KNOWN_FIELDS)), self.lead_steps * self.dt,
            *self._adv_ws)
        if n_ev > self._ev.shape[0] * self._ev.shape[2]:  # (advance writes no further)
            raise RuntimeError("event buffer overflow")  # pragma: no cover
        if n_ev < 0:
            bad = np.array([-1 - n_ev])
            self._flag(bad, f"more than {MAX_PIECES_PER_STEP} pieces in one step")
            return
        if n_ev:
            self._record_event_rows(n_ev)
        # (``advance`` sets ERROR only there; the lead may leave no time in the step)
        self._flag(idx[p.status[idx] == ERROR], "drag over-damps the contact")

    # -- the step --------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance every particle by one time step (re-chosen from the current speeds)."""
        self._adapt_dt()
        t0 = self.state.time
        t1 = t0 + self.dt
        p = self.p
        act = self.active_indices()
        # a particle whose contact ran past the last step's end waits out its lead
        self.remaining[act] = self.dt + np.minimum(self.remaining[act], 0.0)
        self._inject(t0, t1)
        active = self.active_indices()
        self._sample_gas(active)
        active = self.active_indices()
        if self.lead_steps > 0.0:
            self._lead = np.where(self._forced(slice(None)), 0.0, self.lead_steps * self.dt)
        self.state.particle_steps += int(active.size)
        if self.backend == "numba":
            live = active[self._has_time(active)]
            self._advance_numba(live.astype(np.int64))
            self._finish_step(t1)
            return
        for _ in range(MAX_PIECES_PER_STEP):
            moving = (p.status == ACTIVE) & self._has_time(slice(None))
            if not np.any(moving):
                break
            live = (p.status == ACTIVE) & (self.remaining > 0.0)
            fl = np.flatnonzero(live & ~p.in_contact)
            if fl.size:
                self._flight(fl)
            # time left is re-read: a flight may have ended exactly on its first touch
            ct = np.flatnonzero(p.in_contact & (p.status == ACTIVE)
                                & (self.remaining > -self._lead))
            if ct.size:
                if self.integrator == "exact":
                    self._contact_piece(ct)
                else:
                    self._substep_piece(ct)
        else:
            stuck = np.flatnonzero((p.status == ACTIVE) & self._has_time(slice(None)))
            self._flag(stuck, f"more than {MAX_PIECES_PER_STEP} pieces in one step")
        self._finish_step(t1)

    def _finish_step(self, t1: float) -> None:
        p = self.p
        self._boundaries()
        self._check()
        self.state.time = t1
        self.state.step += 1
        if self.trajectory_ids.size:
            self.trajectories.append(np.where(
                (p.status[self.trajectory_ids] == ACTIVE)[:, None], p.x[self.trajectory_ids],
                np.nan))
        if self.tracks.due(self.state.step):
            self.tracks.record(self.state.step, t1, p.x, p.v, p.status)

    def _boundaries(self) -> None:
        p = self.p
        act = self.active_indices()
        idx = act[~p.in_contact[act]]
        gone = self.domain.apply(p.x, p.v, idx)
        for side, sel in gone.items():
            p.status[sel] = EXITED
            p.exit_side[sel] = SIDES.index(side)
            self.state.exits[side] += int(sel.size)

    def _check(self) -> None:
        """Flag impossible states: non-finite values (every step), and centres inside a solid
        (every :data:`INSIDE_CHECK_EVERY` steps and at the end)."""
        p = self.p
        act = self.active_indices()
        finite = np.isfinite(p.x[act]).all(axis=1) & np.isfinite(p.v[act]).all(axis=1)
        if not finite.all():
            self._flag(act[~finite], "non-finite position or velocity")
        if self.state.step % INSIDE_CHECK_EVERY and not self.finished:
            return
        act = self.active_indices()
        near = act[self.grid.lower_bound(p.x[act]) < p.radius[act]]
        if near.size:
            inside = near[self.grid.inside_solid(p.x[near])]
            self._flag(inside, "centre inside a solid wall")

    # -- bookkeeping -----------------------------------------------------------------------------
    def ledger(self) -> Ledger:
        c = self.p.counts()
        injected = self.p.n - c["pending"]
        return Ledger(self.state.time, injected, c["active"], c["exited"], c["deposited"],
                      c["error"])

    def active_indices(self) -> np.ndarray:
        """Indices of the particles in the domain, kept up to date in O(active) per call."""
        act = self._active
        act = act[self.p.status[act] == ACTIVE]
        self._active = act
        return act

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
        out[act] = self._stalled_among(act)
        return out

    def _stalled_among(self, act: np.ndarray) -> np.ndarray:
        p = self.p
        return np.hypot(p.v[act, 0], p.v[act, 1]) < self.cfg.run.stall_speed

    def _fused_steps(self, k_max: int, next_out: float) -> int:
        """Up to ``k_max`` steps in one Numba call; returns the steps done (0: the next step
        must be the Python one, it injects a parcel near a wall)."""
        if not hasattr(self, "_kn"):
            self._numba_setup()
        kn = self._kn
        p, t, c = self.p, self._tables, self._cells
        if self.carrier.uniform and not self._uniform_sampled:
            self._sample_gas(np.arange(min(p.n, 1)))
        act = self.active_indices()
        self._act_buf[:act.size] = act
        st_f = np.zeros(lay.ST_FLOATS)
        st_f[lay.ST_TIME], st_f[lay.ST_DT] = self.state.time, self.dt
        st_i = np.zeros(lay.ST_INTS, dtype=np.int64)
        st_i[lay.ST_STEP] = self.state.step
        st_i[lay.ST_PARTICLE_STEPS] = self.state.particle_steps
        st_i[lay.ST_NEXT_PARCEL] = self._next_inject
        st_i[lay.ST_ACTIVE] = act.size
        st_i[lay.ST_MOVING] = -1
        run_p = np.zeros(lay.RUN_PARAMS)
        run_p[lay.RUN_INJECTION_SPEED] = self.injection_speed
        run_p[lay.RUN_STALL_SPEED] = self.cfg.run.stall_speed
        run_p[lay.RUN_NEXT_OUTPUT] = next_out
        run_p[lay.RUN_CHECK_EVERY] = INSIDE_CHECK_EVERY
        run_p[lay.RUN_BLOCK] = kn.HOT_BLOCK
        run_p[lay.RUN_LEAD_STEPS] = self.lead_steps
        exits = np.zeros(4, dtype=np.int64)
        traj = np.empty((k_max, self.trajectory_ids.size, 2))
        law = kn.DRAG_LAW_CODES[self.gas.drag_law]
        done, stop, self._ev = kn.run_steps(
            k_max, st_f, st_i, self._act_buf, self._dt_params, run_p,
            self.plan.time, self.plan.position, self.plan.velocity, self._plan_clear,
            self._bounds, self._sides, exits, p.t_inject, p.exit_side, self.trajectory_ids,
            traj, self._err, self.remaining, p.x, p.v, p.diameter, p.mass,
            float(self.plan.density), p.status, p.in_contact, p.c_slots, p.c_element, p.c_wall,
            p.c_normal, p.c_stretch, p.c_v_in, p.c_n_in, p.c_x_in, p.c_steps, p.cf,
            self.walls.element, self._wall_of, p.u_gas, self.gravity, float(self.gas.density),
            float(self.gas.viscosity), law, self._drag_k, int(self._uniform_sampled),
            *self._model_args,
            float(self.steps_per_contact),
            INTEGRATOR_CODES[self.integrator], self._rules, t["a"], t["b"], t["tang"],
            t["normal"], t["length"], t["seg_closed"], t["end_vertex"], t["vert"], t["v_in"],
            t["v_out"], t["v_closed"], t["n_mid"], self.grid.distance, self.grid.lower,
            self.grid.spacing, c.lower, c.cell, c.nx, c.ny, c.start, c.items, self._ev,
            MAX_PIECES_PER_STEP, self._poly_pts, self._poly_start, *self._gas_grid_args(),
            p.eps_f, self._log_re, self._run_ws)
        self.state.time, self.dt = float(st_f[lay.ST_TIME]), float(st_f[lay.ST_DT])
        self.state.step = int(st_i[lay.ST_STEP])
        self.state.particle_steps = int(st_i[lay.ST_PARTICLE_STEPS])
        self._next_inject = int(st_i[lay.ST_NEXT_PARCEL])
        self._active = self._act_buf[:st_i[lay.ST_ACTIVE]].copy()
        for side, count in zip(SIDES, exits, strict=True):
            self.state.exits[side] += int(count)
        n_err = int(st_i[lay.ST_ERRORS])
        if n_err:
            reasons = {kn.ERR_OVERDAMPED: "drag over-damps the contact",
                       kn.ERR_PIECES: f"more than {MAX_PIECES_PER_STEP} pieces in one step",
                       kn.ERR_NONFINITE: "non-finite position or velocity",
                       kn.ERR_INSIDE: "centre inside a solid wall",
                       kn.ERR_GAS: "outside the gas field"}
            err = self._err[:n_err]
            self.state.errors.extend(
                (int(i), reasons[int(code)]) for i, code in zip(
                    err[:, lay.ERROR_PARTICLE], err[:, lay.ERROR_CODE], strict=True))
        n_ev = int(st_i[lay.ST_EVENTS])
        if n_ev:
            self._record_event_rows(n_ev)
        self._moving = (self.state.step, int(st_i[lay.ST_MOVING]))
        if done and self.finished and (self.state.step - 1) % INSIDE_CHECK_EVERY:
            flagged = self._check_inside()  # and at the end (Simulation._check)
            if flagged.size:
                self._moving = None
                if self.trajectory_ids.size:
                    traj[done - 1][np.isin(self.trajectory_ids, flagged)] = np.nan
        if self.trajectory_ids.size:
            self.trajectories.extend(traj[:done].copy())
        if done and self.tracks.due(self.state.step):
            self.tracks.record(self.state.step, self.state.time, p.x, p.v, p.status)
        return int(done)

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
        ``errors`` (particle ids and reasons) and ``tracks``. The injection plan (its random
        draws included) and the walls are rebuilt from the configuration; a frozen gas flow is
        set again by the caller.
        """
        st = self.state
        p = self.p
        moving = self._moving if self._moving is not None else (-1, -1)
        scalars = {"time": st.time, "step": st.step, "dt": self.dt,
                   "next_output": self.next_output, "next_inject": self._next_inject,
                   "particle_steps": st.particle_steps, "out_of_range": st.out_of_range,
                   "uniform_sampled": self._uniform_sampled, "moving_step": moving[0],
                   "moving_count": moving[1], "output_ledgers": self.output_ledgers,
                   **{f"exits_{side}": n for side, n in st.exits.items()}}
        arrays = {f"p_{name}": np.array(getattr(p, name)) for name in PARTICLE_STATE}
        log_re = getattr(self, "_log_re", self._log_re_restored)
        arrays.update(
            remaining=self.remaining.copy(), lead=self._lead.copy(),
            active=self._active.copy(),
            log_re=np.array(log_re) if log_re is not None else np.full((p.n, 3), np.nan),
            trajectories=(np.array(self.trajectories, dtype=float) if self.trajectories
                          else np.zeros((0, self.trajectory_ids.size, 2))))
        led = st.ledgers[:self.output_ledgers]
        return {
            "scalars": scalars, "arrays": arrays,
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
        p = self.p
        for name in PARTICLE_STATE:
            getattr(p, name)[...] = ar[f"p_{name}"]
        self.remaining[:] = ar["remaining"]
        self._lead = np.array(ar["lead"], dtype=float)
        self._active = np.array(ar["active"], dtype=np.int64)
        self._log_re_restored = np.array(ar["log_re"], dtype=float)
        if hasattr(self, "_log_re"):
            self._log_re[:] = self._log_re_restored
        self.trajectories = list(np.array(ar["trajectories"], dtype=float))
        self.dt = float(sc["dt"])
        self.next_output = float(sc["next_output"])
        self._next_inject = int(sc["next_inject"])
        self._uniform_sampled = bool(sc["uniform_sampled"])
        self._moving = ((int(sc["moving_step"]), int(sc["moving_count"]))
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

    def _gas_grid_args(self) -> tuple:
        """``run_steps``'s gas-grid arguments: (flag, parameters, u, v, eps_f)."""
        car = self.carrier
        if not isinstance(car, GridCarrier):
            z = np.zeros((1, 1))
            return False, np.zeros(lay.GRID_PARAMS), z, z, z
        g = car.grid
        gp = np.zeros(lay.GRID_PARAMS)
        gp[lay.GRID_X0], gp[lay.GRID_Y0], gp[lay.GRID_DX], gp[lay.GRID_DY] = g.x0, g.y0, g.dx, g.dy
        gp[lay.GRID_NX], gp[lay.GRID_NY] = g.nx, g.ny
        gp[lay.GRID_PERIODIC_X] = float(car.periodic[0])
        gp[lay.GRID_PERIODIC_Y] = float(car.periodic[1])
        gp[lay.GRID_X1], gp[lay.GRID_Y1] = g.x0 + g.lx, g.y0 + g.ly
        return True, gp, car.u, car.v, car.eps_f

    def _check_inside(self) -> np.ndarray:
        """Flag the particles near a wall whose centre is inside a solid; returns them."""
        p = self.p
        act = self.active_indices()
        near = act[self.grid.lower_bound(p.x[act]) < p.radius[act]]
        inside = near[self.grid.inside_solid(p.x[near])] if near.size else near
        self._flag(inside, "centre inside a solid wall")
        return inside

    @property
    def finished(self) -> bool:
        """All parcels injected and none left moving in the domain (stalled particles stay
        and are counted as in the domain), or past ``run.end_time``."""
        if self.cfg.run.end_time is not None and self.state.time >= self.cfg.run.end_time:
            return True
        if self._next_inject < self.p.n:
            return False
        if self._moving is not None and self._moving[0] == self.state.step:
            return self._moving[1] == 0
        act = self.active_indices()
        return bool(np.all(self._stalled_among(act)))

    def estimated_steps(self) -> int:
        """Rough number of steps of the whole run (for a progress bar)."""
        lx, _ = self.domain.size
        transit = 1.5 * lx / max(self.injection_speed, 1e-30)
        total = float(self.plan.time[-1]) + transit
        if self.cfg.run.end_time is not None:
            total = min(total, self.cfg.run.end_time)
        return max(1, math.ceil(total / self._choose_dt()))

    def run(self, max_steps: int | None = None, progress=None, on_output=None,
            progress_every: int = 1) -> RunState:
        """Step until finished or ``max_steps``; ``progress(n)`` after every ``n`` steps (at
        most ``progress_every``), ``on_output(sim)`` at every output interval.

        With the Numba backend and a uniform gas or a ``GridCarrier``'s (not coupled to the
        particles: no ``stress``), whole steps run in one compiled call
        (:func:`~particle_erosion.kernels_numba.run_steps`): up to the next inside-solid check,
        output time, progress tick, recorded step of the tracks or full event buffer; the steps
        are those of :meth:`step`.
        """
        chunk = FUSED_STEPS if progress is None else max(1, int(progress_every))
        fused = self.backend == "numba" and self.stress is None and (
            self.carrier.uniform or isinstance(self.carrier, GridCarrier))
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
