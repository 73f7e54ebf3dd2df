"""How long an exact contact piece on a wall face may last.

The ``exact`` integrator freezes the contact normal over a piece. On a face (a segment's flat
side) the normal cannot turn, so the piece is exact for as long as that face stays the contact
feature: the deepest one of its wall, which ``engine.wall_query._reevaluate`` would pick at the
piece's end. It stays so while the centre's projection on the segment stays within the
segment: up to a convex end (the neighbour bends away from the centre's side; past the end the
vertex is the nearest feature), and up to ``h_c tan(alpha / 2)`` short of a concave end, where
``h_c`` is the centre's distance to the segment's line and ``alpha`` the turn to the
neighbouring segment (the bisector of the two lines bounds the face's region there). That
clearance is the face's *room*.

Within a piece the centre moves along the face by the tangential oscillator's displacement
``w(t) - w0`` (the spring's stretch ``w`` is the displacement from its anchor). Its energy
``(w'^2 + psi_t^2 w^2) / 2`` never grows (damping ``2 a >= 0``), so the speed stays below
``v_max = sqrt(w0'^2 + psi_t^2 w0^2)`` and the stretch within ``+-W``, ``W = v_max / psi_t``.
Ahead (the direction of ``w0'``) the centre moves at most ``v_max t``. It moves back only
after its tangential velocity reverses, at ``t_rev`` (closed form below; never, for a stretch
that rebounds with ``e_t > 0``), and then by at most ``v_max (t - t_rev)`` and at most
``W + w0`` in all (stretch counted positive ahead). A piece on a face may therefore last until
the first of ``room_ahead / v_max`` and ``t_rev + room_behind / v_max``, the latter only where
``W + w0`` exceeds the room behind. The integrators take this time *plus* the ``t_col /
steps_per_contact`` of a vertex contact (whose normal does turn): until this time the frozen
normal is exact; past it the piece freezes the face's normal for at most the time a vertex
piece freezes its own (from where it is exact, as a vertex piece does), so a piece that leaves
its face at a convex end also crosses the vertex's narrow region of a finely sampled curve
instead of ending there and starting a vertex piece. Pieces never shrink below that rule. Other
walls approaching within the piece are found at its end, as for any piece (a concave end's
neighbour is then touched, and the piece cut at that touch).
A gas moving at the particle, or gravity, adds its impulse at a piece's end (first order in
the piece's length), so pieces under such forcing keep the ``t_col / steps_per_contact`` rule.

The laws are compiled scalar functions (:func:`half_turn_tan`, :func:`end_room`,
:func:`reversal_time_scalar`, :func:`face_piece_time_scalar`), which the engine's contact pieces
(``engine.pieces._face_time``) call; the NumPy functions below apply them element by element.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NO_FACE = -1
"""Slot code (``c_face``) of a contact whose feature is a vertex, or not yet known (from its
onset until the first piece's end)."""


@njit(cache=True, error_model="numpy")
def half_turn_tan(fx, fy, tx, ty):
    """``tan(alpha / 2)`` of the angle ``alpha`` between the unit tangents ``(fx, fy)`` and
    ``(tx, ty)``; ``inf`` where they are opposite (a turn of 180 degrees)."""
    cos = fx * tx + fy * ty
    sin = abs(fx * ty - fy * tx)
    den = 1.0 + cos
    return sin / den if den > 0.0 else np.inf


@njit(cache=True, error_model="numpy")
def end_room(gap, height, rise, fx, fy, tx, ty):
    """The room (m) at one end of a face of unit tangent ``(fx, fy)``, ``gap`` (m) from the
    centre's projection: ``gap`` less ``height tan(alpha / 2)`` where the neighbour (tangent
    ``(tx, ty)``) bends towards the centre's side (``rise > 0``, a concave end; ``-inf`` for a
    turn of 180 degrees), else ``gap``; ``height`` is the centre's distance to the face's
    line (module docstring)."""
    if rise > 0.0:
        t2 = half_turn_tan(fx, fy, tx, ty)
        return -np.inf if t2 == np.inf else gap - height * t2
    return gap


@njit(cache=True, error_model="numpy")
def reversal_time_scalar(w0, wd0, a, psi_t):
    """:func:`reversal_time` of one contact."""
    b = psi_t * psi_t * w0 + a * wd0
    g = math.sqrt(max(a * a - psi_t * psi_t, 0.0))
    if b <= 0.0:
        return np.inf
    if wd0 <= 0.0:
        return 0.0
    if g > 0.0:
        z = g * (wd0 / b)
        return math.atanh(z) / g if z < 1.0 else np.inf
    return wd0 / b


@njit(cache=True, error_model="numpy")
def face_piece_time_scalar(room_ahead, room_behind, w0, wd0, a, psi_t):
    """:func:`face_piece_time` of one contact."""
    v_max = math.sqrt(wd0 * wd0 + psi_t * psi_t * w0 * w0)
    if v_max <= 0.0:
        return np.inf
    t_ahead = max(room_ahead, 0.0) / v_max
    reach = v_max / psi_t if psi_t > 0.0 else np.inf
    if reach + w0 <= room_behind:
        return t_ahead
    return min(t_ahead, reversal_time_scalar(w0, wd0, a, psi_t) + max(room_behind, 0.0) / v_max)


def half_turn_tangent(t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    """``tan(alpha / 2)`` of the angle ``alpha`` between unit tangents (rows); ``inf`` where
    they are opposite (a turn of 180 degrees): :func:`half_turn_tan` row by row."""
    t_from, t_to = np.asarray(t_from, dtype=float), np.asarray(t_to, dtype=float)
    return np.vectorize(half_turn_tan, otypes=[float])(t_from[..., 0], t_from[..., 1],
                                                       t_to[..., 0], t_to[..., 1])


def face_rooms(x: np.ndarray, seg: np.ndarray, ahead: np.ndarray, walls
               ) -> tuple[np.ndarray, np.ndarray]:
    """Distances (m) the centres ``x`` (n, 2) may move along their contact faces ``seg`` (n,),
    ahead and behind, before another feature of the same wall could become the deepest (module
    docstring); ``ahead`` (n,) is +1 where the centre moves along the segment's tangent, -1
    against it.

    ``walls`` is a :class:`~particle_erosion.geometry.walls.WallSet` (``a``, ``tangent``,
    ``length``, ``prev``, ``next``; ``-1`` for an open end). Negative where the centre is
    already past that margin.
    """
    seg = np.asarray(seg, dtype=np.int64)
    t = walls.tangent[seg]
    rel = x - walls.a[seg]
    along = np.sum(rel * t, axis=1)
    signed = rel[:, 0] * -t[:, 1] + rel[:, 1] * t[:, 0]
    height = np.abs(signed)
    side = np.where(signed >= 0.0, 1.0, -1.0)
    rooms = []
    for nb, gap, away in ((walls.prev[seg], along, -1.0),
                          (walls.next[seg], walls.length[seg] - along, 1.0)):
        # the neighbour leaves the shared vertex along away * t_q; concave where that bends
        # towards the centre's side
        tq = walls.tangent[np.where(nb >= 0, nb, 0)]
        rise = np.where(nb >= 0, away * side * (tq[:, 1] * t[:, 0] - tq[:, 0] * t[:, 1]), 0.0)
        rooms.append(np.vectorize(end_room, otypes=[float])(
            gap, height, rise, t[:, 0], t[:, 1], tq[:, 0], tq[:, 1]))
    start, end = rooms
    forward = np.asarray(ahead) > 0.0
    return np.where(forward, end, start), np.where(forward, start, end)


def reversal_time(w0: np.ndarray, wd0: np.ndarray, a: np.ndarray, psi_t: np.ndarray
                  ) -> np.ndarray:
    """First time (s) the tangential oscillator's rate ``w'`` changes sign, from ``w0`` and
    ``wd0 >= 0`` (``propagator.tangential_propagate``, damping ``a >= psi_t``): ``w' = 0``
    where ``tanh(g t) / g = wd0 / B``, ``B = psi_t^2 w0 + a wd0``, ``g = sqrt(a^2 -
    psi_t^2)`` (``t = wd0 / B`` as ``g -> 0``); ``inf`` if never, 0 if it starts backwards."""
    return np.vectorize(reversal_time_scalar, otypes=[float])(w0, wd0, a, psi_t)


def face_piece_time(room_ahead: np.ndarray, room_behind: np.ndarray, w0: np.ndarray,
                    wd0: np.ndarray, a: np.ndarray, psi_t: np.ndarray) -> np.ndarray:
    """Longest exact piece (s) on a face with these rooms (m), from the tangential state
    ``w0`` (m, stretch counted positive ahead), ``wd0 >= 0`` (m/s, its rate), damping ``a``
    and ``psi_t`` (1/s): module docstring. ``inf`` where the centre cannot leave the room."""
    return np.vectorize(face_piece_time_scalar, otypes=[float])(
        room_ahead, room_behind, w0, wd0, a, psi_t)
