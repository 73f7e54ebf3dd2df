"""An independent reference for particles touching particles and flat walls at once (2D).

Every body's own equation of motion, ``m_i x_i'' = sum of its contact forces``, is integrated
by :func:`scipy.integrate.solve_ivp` (DOP853, :data:`REFERENCE_RTOL`), with terminal events at
each surface onset and at each contact's end, where the contact's constants are closed:

* **Pair contact** of bodies ``a < b``: onset where ``|x_b - x_a| = R_a + R_b`` with the bodies
  approaching; the contact plane (normal ``n_ab`` from a to b, tangent ``t_ab = (-n_y, n_x)``)
  fixed at the onset; the constants of
  :meth:`~particle_erosion.contact.pair.PairContactLaw.constants` (reduced mass, the overlap
  limit of ``min(d_a, d_b)``, the pair's targets and closure) from the normal approach speed
  ``v_0n = -(v_b - v_a) . n_ab`` (in a cluster at least the cluster's speed, below) and the
  tangential relative speed at the onset; the force of
  :func:`~particle_erosion.contact.pair.pair_force` (Eqs. 12-13, overlap along the onset normal,
  tangential stretch from the onset point); the end where that overlap is back to zero.
* **Wall contact** of body ``i`` with a flat wall (an infinite line, :class:`FlatWall`: a
  point and the unit normal out of the solid): onset where the distance of the centre to the
  line is ``R_i`` with the body approaching; the constants of
  :meth:`~particle_erosion.contact.model.ContactModel.constants_arrays` with the body's own
  mass and diameter, the wall's closure, overlap rule and restitution targets at the impact
  angle ``atan2(v_0n, |v_0t|)``, from the body's normal and tangential speed at the onset; the
  force of :func:`~particle_erosion.contact.substep.contact_force` along the wall normal and
  tangent ``t = (-n_y, n_x)``, with the overlap ``R_i - (x_i - p) . n`` and the tangential
  stretch ``(x_i - x_onset) . t``; the end where the overlap is back to zero.

* **In a cluster** (a contact opening where one of its bodies has an open contact, the
  cluster the open contacts linked to its bodies): the constants are closed from
  ``max(v_0n, v_c)``, ``v_c`` the largest normal speed the cluster's open contacts were closed
  from, so that a contact opening at ``v_0n ~ 0`` among stiffer ones is as stiff as they are.

This is the rule the engine's contacts follow (``docs/pair_contacts.md``,
``docs/integrators.md``), taken from the laws' definitions (``contact/pair.py``,
``contact/model.py``, ``contact/substep.py``) and nothing of ``engine/``. No gas, no gravity, no
rotation, no friction cap on the wall's tangential spring. Between events the integration
restarts with the positions measured from their values at the restart (in units of the
smallest radius) and time in units of that radius over the fastest initial speed, so that the
tolerances are relative and the overlaps are resolved far below the positions' magnitude. The
works of each contact, ``W_n = -int f_n (w . n) dt`` and ``W_t = -int f_t (w . t) dt`` (``w``
the relative velocity ``v_b - v_a`` of a pair, the body's velocity at a wall), are integrated
with the motion, so the kinetic energy lost equals their sum at any time.

Functions: :func:`integrate` (any bodies and walls), :func:`pressed_against_wall_case` (the
ready case of two bodies pressed onto a plate) and :func:`pressed_against_wall_reference`
(its final velocities).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.pair import PairContactLaw, pair_force
from particle_erosion.contact.substep import contact_force
from particle_erosion.restitution import ConstantRestitution

REFERENCE_RTOL = 1e-12
"""Relative tolerance of the integration (1)."""

REFERENCE_METHOD = "DOP853"
"""The Runge-Kutta method (8th order, Dormand-Prince)."""

ATOL_FACTOR = 1e-3
"""Absolute tolerance on the scaled state, as a fraction of the relative one (1)."""

TOUCH_TOLERANCE = 1e-12
"""A gap (in units of the smallest radius) at or below which a pair or a body and a wall found
approaching at an event are taken to touch at that event too (simultaneous onsets; 1)."""

MAX_EVENTS = 10_000
"""Cap on the onsets and ends of one integration (1)."""


@dataclass(frozen=True)
class FlatWall:
    """A flat wall: the infinite line through ``point`` (m), solid on the side ``-normal``.

    ``normal`` is turned to unit length; the wall's tangent is ``(-n_y, n_x)``.
    """

    point: np.ndarray
    normal: np.ndarray

    def __post_init__(self) -> None:
        p = np.asarray(self.point, dtype=float).reshape(2)
        n = np.asarray(self.normal, dtype=float).reshape(2)
        length = float(np.hypot(n[0], n[1]))
        if not length > 0.0:
            raise ValueError(f"FlatWall.normal: {n.tolist()} must not be zero")
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "normal", n / length)

    @property
    def tangent(self) -> np.ndarray:
        """The wall's unit tangent ``(-n_y, n_x)``."""
        return np.array([-self.normal[1], self.normal[0]])

    def distance(self, x: np.ndarray) -> np.ndarray:
        """Signed distance (m) of points ``x`` (``(..., 2)``) from the line, positive on the
        fluid's side."""
        return (np.asarray(x, dtype=float) - self.point) @ self.normal


@dataclass
class ContactRecord:
    """One contact of :func:`integrate` (SI units; 2D vectors as ``(2,)`` arrays).

    Attributes
    ----------
    kind : {'pair', 'wall'}
    body : int
        Body a of a pair (the smaller index), or the body at the wall.
    other : int
        Body b of a pair, or the wall's index.
    t_onset, t_end : float
        The surfaces meet; the overlap is back to zero (NaN: still open at the end).
    normal, tangent : ndarray
        Contact plane fixed at the onset: ``n_ab`` (a to b) or the wall's normal (out of it).
    w_in, w_out : ndarray
        Relative velocity ``v_b - v_a`` (pair) or the body's velocity (wall), at the onset and
        at the end (NaN while open).
    v0n, v0t : float
        ``-(w_in . n)`` (> 0) and ``w_in . t`` (signed), m/s.
    e_n_target, e_t_target : float
        The targets at the onset.
    constants : dict
        The contact's constants (floats), keyed as
        :meth:`~particle_erosion.contact.model.ContactModel.constants_arrays`.
    work_normal, work_tangential : float
        Energy (J) the normal and tangential forces removed from the (relative) motion.
    max_overlap : float
        Largest overlap (m) along the onset normal.
    """

    kind: str
    body: int
    other: int
    t_onset: float
    normal: np.ndarray
    tangent: np.ndarray
    w_in: np.ndarray
    v0n: float
    v0t: float
    e_n_target: float
    e_t_target: float
    constants: dict
    anchor: np.ndarray = field(repr=False)
    """``x_b - x_a`` (pair) or ``x_i`` (wall) at the onset (m): the tangential spring's rest
    point."""
    t_end: float = math.nan
    w_out: np.ndarray = field(default_factory=lambda: np.full(2, math.nan))
    work_normal: float = 0.0
    work_tangential: float = 0.0
    max_overlap: float = 0.0
    v_closed: float = math.nan
    """Normal speed (m/s) the constants were closed from: ``v0n``, or in a cluster at least
    the largest ``v_closed`` of its open contacts (:func:`_cluster_speed`)."""

    @property
    def e_n(self) -> float:
        """Recovered normal restitution ``(w_out . n) / v0n``."""
        return float(self.w_out @ self.normal) / self.v0n

    @property
    def e_t(self) -> float:
        """Recovered tangential restitution ``(w_out . t) / v0t`` (NaN where ``v0t = 0``)."""
        return float(self.w_out @ self.tangent) / self.v0t if self.v0t != 0.0 else math.nan


@dataclass(frozen=True)
class ClusterResult:
    """The outcome of :func:`integrate`: the bodies at ``t`` and every contact, in the order
    of their onsets."""

    t: float
    x: np.ndarray
    v: np.ndarray
    contacts: list[ContactRecord]

    def kinetic_energy(self, mass: ArrayLike) -> float:
        """``sum m |v|^2 / 2`` (J) at ``t``."""
        return kinetic_energy(mass, self.v)


def kinetic_energy(mass: ArrayLike, v: ArrayLike) -> float:
    """``sum m_i |v_i|^2 / 2`` (J) of bodies of masses ``mass`` (kg) and velocities ``v``
    (``(n, 2)``, m/s)."""
    v = np.asarray(v, dtype=float)
    return float(0.5 * np.sum(np.asarray(mass, dtype=float) * np.sum(v * v, axis=1)))


def _wall_constants(wall_law: ContactModel, mass: float, diameter: float, v0n: float,
                    v0t: float) -> dict:
    c = wall_law.constants_arrays(mass, diameter, v0n, abs(v0t))
    return {k: float(np.asarray(val)) for k, val in c.items()}


def _pair_constants(pair_law: PairContactLaw, m_a: float, m_b: float, d_a: float, d_b: float,
                    v0n: float, v0t: float) -> dict:
    c = pair_law.constants(m_a, m_b, d_a, d_b, v0n, v0t)
    return {k: float(np.asarray(val)) for k, val in c.items()}


def _cluster_speed(open_contacts: list[ContactRecord], bodies: tuple[int, ...]) -> float:
    """Largest ``v_closed`` (m/s) of the open contacts linked to ``bodies`` through open
    contacts (their cluster; 0 where none is open): a contact opening in a cluster is closed
    from at least this normal speed (the model's rule, ``docs/pair_contacts.md``), so that
    one opening at ``v0n ~ 0`` is not far softer than those pressing its bodies together."""
    members = set(bodies)
    linked: dict[int, ContactRecord] = {}
    grew = True
    while grew:
        grew = False
        for c in open_contacts:
            ends = {c.body, c.other} if c.kind == "pair" else {c.body}
            if id(c) not in linked and ends & members:
                linked[id(c)] = c
                members |= ends
                grew = True
    return max((c.v_closed for c in linked.values()), default=0.0)


def _wall_force(c: dict, wall: FlatWall, radius: float, x: np.ndarray, v: np.ndarray,
                anchor: np.ndarray) -> tuple[float, float]:
    """Normal and tangential force (N) of a wall contact along the wall's normal and tangent."""
    n, t = wall.normal, wall.tangent
    overlap = radius - float(wall.distance(x))
    stretch = float((x - anchor) @ t)
    return contact_force(c["k_n"], c["eta_n"], c["k_t"], c["eta_t"], overlap, stretch,
                         float(v @ n), float(v @ t))


def integrate(x0: ArrayLike, v0: ArrayLike, mass: ArrayLike, radius: ArrayLike,
              walls: list[FlatWall], pair_law: PairContactLaw, wall_law: ContactModel,
              t_end: float, rtol: float = REFERENCE_RTOL,
              closing_speed: float = 0.0) -> ClusterResult:
    """Integrate bodies with their pair and wall contacts from ``t = 0`` to ``t_end``.

    Parameters
    ----------
    x0, v0 : array_like
        ``(n, 2)`` positions (m) and velocities (m/s) at ``t = 0``, no surfaces touching.
    mass, radius : array_like
        ``(n,)`` masses (kg) and radii (m).
    walls : list of FlatWall
        The flat walls (may be empty).
    pair_law : PairContactLaw
        The particle-particle law (``tangential = 'spring-dashpot'``).
    wall_law : ContactModel
        The wall contact model (closure, restitution targets, overlap limit; its
        ``collision_time``, if set, is used as is).
    t_end : float
        End time (s).
    rtol : float
        Relative tolerance of :func:`scipy.integrate.solve_ivp`.
    closing_speed : float
        Least normal speed (m/s) a pair contact is closed from (``[collisions].closing_speed``;
        a wall contact linked to it through open contacts takes it as the cluster's speed).

    Returns
    -------
    ClusterResult
        Positions and velocities at ``t_end`` and a :class:`ContactRecord` per contact.

    Raises
    ------
    ValueError
        For shapes that do not match, a non-positive mass or radius, surfaces touching at
        ``t = 0``, all bodies at rest, the Coulomb pair law, or more than
        :data:`MAX_EVENTS` onsets and ends.
    """
    x = np.array(x0, dtype=float).reshape(-1, 2)
    v = np.array(v0, dtype=float).reshape(-1, 2)
    n_b = x.shape[0]
    m = np.asarray(mass, dtype=float).reshape(-1)
    rad = np.asarray(radius, dtype=float).reshape(-1)
    if v.shape != x.shape or m.shape != (n_b,) or rad.shape != (n_b,):
        raise ValueError(f"integrate: x0, v0 must be (n, 2) and mass, radius (n,); got "
                         f"{x.shape}, {v.shape}, {m.shape}, {rad.shape}")
    if not (np.all(m > 0.0) and np.all(rad > 0.0)):
        raise ValueError("integrate: mass and radius must be > 0")
    if pair_law.tangential != "spring-dashpot":
        raise ValueError(f"integrate: pair_law.tangential = {pair_law.tangential!r}; the "
                         "reference takes 'spring-dashpot' (Eq. 13)")
    if not t_end > 0.0:
        raise ValueError(f"integrate: t_end = {t_end!r} s must be > 0")
    pairs = [(i, j) for i in range(n_b) for j in range(i + 1, n_b)]
    for i, j in pairs:
        if np.hypot(*(x[j] - x[i])) <= rad[i] + rad[j]:
            raise ValueError(f"integrate: bodies {i} and {j} touch at t = 0")
    for k, wall in enumerate(walls):
        for i in range(n_b):
            if wall.distance(x[i]) <= rad[i]:
                raise ValueError(f"integrate: body {i} touches wall {k} at t = 0")
    speed = float(np.max(np.hypot(v[:, 0], v[:, 1])))
    if not speed > 0.0:
        raise ValueError("integrate: all bodies at rest, nothing happens")
    length = float(rad.min())
    scale_t = length / speed
    energy = 0.5 * float(m.sum()) * speed * speed
    diameter = 2.0 * rad

    records: list[ContactRecord] = []
    open_pair: dict[tuple[int, int], ContactRecord] = {}
    open_wall: dict[tuple[int, int], ContactRecord] = {}
    t = 0.0

    def gap_pair(xx: np.ndarray, i: int, j: int) -> float:
        c = open_pair.get((i, j))
        r = xx[j] - xx[i]
        if c is None:
            return float(np.hypot(r[0], r[1])) - (rad[i] + rad[j])
        return float(r @ c.normal) - (rad[i] + rad[j])

    def gap_wall(xx: np.ndarray, i: int, k: int) -> float:
        return float(walls[k].distance(xx[i])) - rad[i]

    def open_contact(kind: str, a: int, b: int, xx: np.ndarray, vv: np.ndarray) -> None:
        if kind == "pair":
            r = xx[b] - xx[a]
            n = r / np.hypot(r[0], r[1])
            w = vv[b] - vv[a]
            anchor = r.copy()
        else:
            n = walls[b].normal
            w = vv[a].copy()
            anchor = xx[a].copy()
        tang = np.array([-n[1], n[0]])
        v0n, v0t = -float(w @ n), float(w @ tang)
        if not v0n > 0.0:
            raise ValueError(f"integrate: a {kind} contact ({a}, {b}) at t = {t!r} s begins "
                             f"with normal speed {v0n!r} m/s; the closures need > 0")
        v_closed = max(v0n, _cluster_speed([*open_pair.values(), *open_wall.values()],
                                           (a, b) if kind == "pair" else (a,)))
        if kind == "pair":
            v_closed = max(v_closed, closing_speed)
        v_t = v0t * (v_closed / v0n)   # the targets at the true impact angle
        if kind == "pair":
            c = _pair_constants(pair_law, m[a], m[b], diameter[a], diameter[b], v_closed, v_t)
        else:
            c = _wall_constants(wall_law, m[a], diameter[a], v_closed, v_t)
        rec = ContactRecord(kind=kind, body=a, other=b, t_onset=t, normal=n, tangent=tang,
                            w_in=w.copy(), v0n=v0n, v0t=v0t, e_n_target=c["e_n"],
                            e_t_target=c["e_t"], constants=c, anchor=anchor,
                            v_closed=v_closed)
        records.append(rec)
        (open_pair if kind == "pair" else open_wall)[(a, b)] = rec

    for _ in range(MAX_EVENTS):
        active = [*open_pair.values(), *open_wall.values()]
        origin = x.copy()
        n_w = len(active)

        def unpack(y: np.ndarray, origin=origin) -> tuple[np.ndarray, np.ndarray]:
            xx = origin + y[: 2 * n_b].reshape(n_b, 2) * length
            vv = y[2 * n_b: 4 * n_b].reshape(n_b, 2) * speed
            return xx, vv

        def rhs(_s: float, y: np.ndarray, active=active, n_w=n_w) -> np.ndarray:
            xx, vv = unpack(y)
            force = np.zeros((n_b, 2))
            power = np.zeros(2 * n_w)
            for q, c in enumerate(active):
                n, tang = c.normal, c.tangent
                if c.kind == "pair":
                    a, b = c.body, c.other
                    r, w = xx[b] - xx[a], vv[b] - vv[a]
                    f = pair_force(c.constants, r, w, c.anchor, n, tang)
                    force[b] += f
                    force[a] -= f
                    f_n, f_t = float(f @ n), float(f @ tang)
                else:
                    a = c.body
                    w = vv[a]
                    f_n, f_t = _wall_force(c.constants, walls[c.other], rad[a], xx[a], w,
                                           c.anchor)
                    force[a] += f_n * n + f_t * tang
                power[2 * q] = -f_n * float(w @ n)
                power[2 * q + 1] = -f_t * float(w @ tang)
            acc = force / m[:, None]
            return np.concatenate([y[2 * n_b: 4 * n_b], (acc * (scale_t / speed)).ravel(),
                                   power * (scale_t / energy)])

        events, kinds = [], []
        for i, j in pairs:
            def ev(_s, y, i=i, j=j):
                return gap_pair(unpack(y)[0], i, j) / length
            ev.terminal = True
            ev.direction = 1.0 if (i, j) in open_pair else -1.0
            events.append(ev)
            kinds.append(("pair", i, j))
        for k in range(len(walls)):
            for i in range(n_b):
                def ev(_s, y, i=i, k=k):
                    return gap_wall(unpack(y)[0], i, k) / length
                ev.terminal = True
                ev.direction = 1.0 if (i, k) in open_wall else -1.0
                events.append(ev)
                kinds.append(("wall", i, k))
        for c in active:
            def deepest(_s, y, c=c):
                xx, vv = unpack(y)
                w = vv[c.other] - vv[c.body] if c.kind == "pair" else vv[c.body]
                return -float(w @ c.normal) / speed
            deepest.terminal = False
            deepest.direction = -1.0
            events.append(deepest)

        y0 = np.concatenate([np.zeros(2 * n_b), (v / speed).ravel(), np.zeros(2 * n_w)])
        sol = solve_ivp(rhs, (0.0, (t_end - t) / scale_t), y0, method=REFERENCE_METHOD,
                        rtol=rtol, atol=rtol * ATOL_FACTOR, events=events)
        if sol.status == -1:
            raise RuntimeError(f"integrate: solve_ivp failed: {sol.message}")
        y_end = sol.y[:, -1]
        xx, vv = unpack(y_end)
        t_new = t + float(sol.t[-1]) * scale_t
        for q, c in enumerate(active):
            c.work_normal += float(y_end[4 * n_b + 2 * q]) * energy
            c.work_tangential += float(y_end[4 * n_b + 2 * q + 1]) * energy
            samples = [y_end, *sol.y_events[len(kinds) + q]]
            for ys in samples:
                gap = (gap_pair(unpack(ys)[0], c.body, c.other) if c.kind == "pair"
                       else gap_wall(unpack(ys)[0], c.body, c.other))
                c.max_overlap = max(c.max_overlap, -gap)
        x, v, t = xx, vv, t_new
        if sol.status == 0:
            return ClusterResult(t=t, x=x, v=v, contacts=records)
        # a terminal event: end the contacts back at zero overlap, open those touching
        for kind, a, b in kinds:
            openings = open_pair if kind == "pair" else open_wall
            gap = gap_pair(x, a, b) if kind == "pair" else gap_wall(x, a, b)
            if (a, b) in openings:
                if gap >= -TOUCH_TOLERANCE * length:
                    c = openings.pop((a, b))
                    c.t_end = t
                    c.w_out = v[b] - v[a] if kind == "pair" else v[a].copy()
            elif gap <= TOUCH_TOLERANCE * length:
                if kind == "pair":
                    w = v[b] - v[a]
                    approaching = float(w @ (x[b] - x[a])) < 0.0
                else:
                    approaching = float(v[a] @ walls[b].normal) < 0.0
                if approaching:
                    open_contact(kind, a, b, x, v)
    raise ValueError(f"integrate: more than {MAX_EVENTS} contact onsets and ends")


# -- the ready case: a body pressed onto a plate by another ------------------------------------
PRESSED_DIAMETER = 20e-6
"""Diameter of both bodies of :func:`pressed_against_wall_case` (m)."""

PRESSED_DENSITY = 2650.0
"""Density of both bodies (kg/m^3, quartz)."""

PRESSED_SPEED_A = 6.0
"""Speed of body A toward the plate (m/s)."""

PRESSED_SPEED_B = 2.0
"""Speed of body B toward the plate (m/s)."""

PRESSED_PAIR_GAP = 0.02
"""Gap between A's and B's surfaces at ``t = 0``, as a fraction of the diameter (1)."""

PRESSED_WALL_GAP = 0.06
"""Gap between B's surface and the plate at ``t = 0``, as a fraction of the diameter (1)."""

PRESSED_PAIR_RESTITUTION = (0.9, 0.9)
"""Constant ``(e_N, e_T)`` of the pair contact (1)."""

PRESSED_WALL_RESTITUTION = (0.6, 0.8)
"""Constant ``(e_N, e_T)`` of the wall contact (1)."""

PRESSED_OVERLAP_FRACTION = 0.1
"""Overlap limit of both laws, Eq. (54): of ``min(d_a, d_b)`` for the pair, of ``d_B`` at the
wall (1)."""

PRESSED_END_TIME = 10e-6
"""End time of the case (s): every contact has ended and the bodies fly apart."""


@dataclass(frozen=True)
class WallClusterCase:
    """Initial state, laws and walls of a case for :func:`integrate` (SI units)."""

    x0: np.ndarray
    v0: np.ndarray
    mass: np.ndarray
    radius: np.ndarray
    density: float
    walls: list[FlatWall]
    pair_law: PairContactLaw
    wall_law: ContactModel
    t_end: float

    def integrate(self, rtol: float = REFERENCE_RTOL) -> ClusterResult:
        """:func:`integrate` of this case."""
        return integrate(self.x0, self.v0, self.mass, self.radius, self.walls, self.pair_law,
                         self.wall_law, self.t_end, rtol=rtol)


def pressed_against_wall_case(origin: ArrayLike = (0.0, 0.0), slide: float = 0.0,
                              offset: float = 0.0) -> WallClusterCase:
    """Body A at speed onto body B, B slowly onto a plate: B reaches the plate while A touches it.

    A flat plate, the line ``y = origin_y`` (solid below, normal ``+y``). Two quartz bodies
    (:data:`PRESSED_DIAMETER` 20 um, :data:`PRESSED_DENSITY` 2650 kg/m^3, mass ``rho pi d^3 / 6``)
    above it on the line ``x = origin_x``: B (index 1) with its surface
    :data:`PRESSED_WALL_GAP` ``d`` (1.2 um) above the plate, moving at
    :data:`PRESSED_SPEED_B` (2 m/s) toward it; A (index 0) above B, surfaces
    :data:`PRESSED_PAIR_GAP` ``d`` (0.4 um) apart, moving at :data:`PRESSED_SPEED_A` (6 m/s)
    toward the plate. Both may have a common velocity ``slide`` (m/s) along ``+x``, and A's
    centre may sit ``offset (R_a + R_b)`` along ``+x`` from B's line (the pair contact is then
    oblique).

    What happens (``slide = offset = 0``; :func:`integrate`): A reaches B at 0.100 us (pair
    ``v_0n`` 4 m/s) and pushes it on; B's surface meets the plate at 0.536 us, at 2.80 m/s,
    while A still presses on it, so B is in two contacts at once, squeezed between A and the
    plate until both contacts end, the pair's at 3.956 us and the plate's at 3.997 us. A
    leaves upward at 4.303 m/s, B at 2.002 m/s. The largest overlaps are 0.10 ``d`` (pair)
    and 0.185 ``d`` (plate: its spring, closed from B's speed at the onset, is pressed beyond
    the overlap limit by A). Run to :data:`PRESSED_END_TIME` (10 us), after the last contact.

    Settings (to build the same case in the engine: a case with this one wall, e.g. a
    polyline segment on ``y = origin_y`` far wider than the bodies, ``collisions.enabled =
    true``, vacuum, no gravity, the two particles placed by hand; built by
    :func:`particle_erosion.verification.pressed_case_dict`). SI units throughout: positions m,
    velocities m/s, masses kg, times s.

    * pair law ``[collisions]``: ``closure = "mp"`` (Eq. 24 with ``m*``), ``restitution =
      "0.9,0.9"`` (:data:`PRESSED_PAIR_RESTITUTION`), ``max_overlap_fraction = 0.1``
      (Eq. 54 of ``min(d_a, d_b)``), ``tangential = "spring-dashpot"``;
    * wall law ``[contact]``: ``closure = "mp"``, ``restitution = "0.6,0.8"``
      (:data:`PRESSED_WALL_RESTITUTION`, constant), ``max_overlap_fraction = 0.1``
      (Eq. 54 of ``d_B``), no ``friction_coefficient``;
    * the overlap rule ``elastic`` (Eq. 54) and the tangential closure from ``e_T`` for both.

    Parameters
    ----------
    origin : array_like
        ``(x, y)`` (m): the plate is ``y = origin[1]``, B's centre at ``x = origin[0]``.
    slide : float
        Common velocity of both bodies along the plate (m/s).
    offset : float
        A's centre along ``+x`` from B's, as a fraction of ``R_a + R_b``, in ``[0, 1)``.
    """
    if not 0.0 <= offset < 1.0:
        raise ValueError(f"pressed_against_wall_case: offset = {offset!r} must be in [0, 1)")
    o = np.asarray(origin, dtype=float).reshape(2)
    d = PRESSED_DIAMETER
    r = 0.5 * d
    y_b = r + PRESSED_WALL_GAP * d
    along = d * math.sqrt(1.0 - offset * offset) + PRESSED_PAIR_GAP * d
    x0 = o + np.array([[offset * d, y_b + along], [0.0, y_b]])
    v0 = np.array([[slide, -PRESSED_SPEED_A], [slide, -PRESSED_SPEED_B]])
    mass = np.full(2, PRESSED_DENSITY * math.pi / 6.0 * d**3)
    pair_law = PairContactLaw(closure="mp", restitution=ConstantRestitution(
        *PRESSED_PAIR_RESTITUTION), max_overlap_fraction=PRESSED_OVERLAP_FRACTION)
    wall_law = ContactModel(closure="mp", restitution=ConstantRestitution(
        *PRESSED_WALL_RESTITUTION), max_overlap_fraction=PRESSED_OVERLAP_FRACTION)
    return WallClusterCase(x0=x0, v0=v0, mass=mass, radius=np.full(2, r),
                           density=PRESSED_DENSITY,
                           walls=[FlatWall(point=o, normal=np.array([0.0, 1.0]))],
                           pair_law=pair_law, wall_law=wall_law, t_end=PRESSED_END_TIME)


def pressed_against_wall_reference(origin: ArrayLike = (0.0, 0.0), slide: float = 0.0,
                                   offset: float = 0.0,
                                   rtol: float = REFERENCE_RTOL) -> np.ndarray:
    """Velocities (m/s, ``(2, 2)``: A, B) at :data:`PRESSED_END_TIME` of
    :func:`pressed_against_wall_case` (same arguments)."""
    return pressed_against_wall_case(origin, slide, offset).integrate(rtol).v
