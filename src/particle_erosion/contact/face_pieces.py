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
"""

from __future__ import annotations

import numpy as np

NO_FACE = -1
"""Slot code (``c_face``) of a contact whose feature is a vertex, or not yet known (from its
onset until the first piece's end)."""


def half_turn_tangent(t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    """``tan(alpha / 2)`` of the angle ``alpha`` between unit tangents (rows); ``inf`` where
    they are opposite (a turn of 180 degrees)."""
    cos = np.sum(t_from * t_to, axis=-1)
    sin = np.abs(t_from[..., 0] * t_to[..., 1] - t_from[..., 1] * t_to[..., 0])
    den = 1.0 + cos
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0.0, sin / np.where(den > 0.0, den, 1.0), np.inf)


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
        rise = away * side * (tq[:, 1] * t[:, 0] - tq[:, 0] * t[:, 1])
        concave = (nb >= 0) & (rise > 0.0)
        tan = np.zeros(seg.size)
        tan[concave] = half_turn_tangent(t[concave], tq[concave])
        with np.errstate(invalid="ignore"):
            rooms.append(np.where(np.isinf(tan), -np.inf, gap - height * tan))
    start, end = rooms
    forward = np.asarray(ahead) > 0.0
    return np.where(forward, end, start), np.where(forward, start, end)


def reversal_time(w0: np.ndarray, wd0: np.ndarray, a: np.ndarray, psi_t: np.ndarray
                  ) -> np.ndarray:
    """First time (s) the tangential oscillator's rate ``w'`` changes sign, from ``w0`` and
    ``wd0 >= 0`` (``propagator.tangential_propagate``, damping ``a >= psi_t``): ``w' = 0``
    where ``tanh(g t) / g = wd0 / B``, ``B = psi_t^2 w0 + a wd0``, ``g = sqrt(a^2 -
    psi_t^2)`` (``t = wd0 / B`` as ``g -> 0``); ``inf`` if never, 0 if it starts backwards."""
    b = psi_t * psi_t * w0 + a * wd0
    g = np.sqrt(np.maximum(a * a - psi_t * psi_t, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(b > 0.0, wd0 / np.where(b > 0.0, b, 1.0), np.inf)
        z = g * ratio
        t = np.where(g > 0.0, np.arctanh(np.minimum(z, 1.0)) / np.where(g > 0.0, g, 1.0),
                     ratio)
        t = np.where((g > 0.0) & (z >= 1.0), np.inf, t)
    return np.where((wd0 <= 0.0) & (b > 0.0), 0.0, t)


def face_piece_time(room_ahead: np.ndarray, room_behind: np.ndarray, w0: np.ndarray,
                    wd0: np.ndarray, a: np.ndarray, psi_t: np.ndarray) -> np.ndarray:
    """Longest exact piece (s) on a face with these rooms (m), from the tangential state
    ``w0`` (m, stretch counted positive ahead), ``wd0 >= 0`` (m/s, its rate), damping ``a``
    and ``psi_t`` (1/s): module docstring. ``inf`` where the centre cannot leave the room."""
    v_max = np.sqrt(wd0 * wd0 + psi_t * psi_t * w0 * w0)
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(psi_t > 0.0, v_max / np.where(psi_t > 0.0, psi_t, 1.0), np.inf)
        inv = np.where(v_max > 0.0, 1.0 / np.where(v_max > 0.0, v_max, 1.0), np.inf)
        t_ahead = np.maximum(room_ahead, 0.0) * inv
        t_behind = reversal_time(w0, wd0, a, psi_t) + np.maximum(room_behind, 0.0) * inv
        t_ahead = np.where(np.isnan(t_ahead), np.inf, t_ahead)
        t_behind = np.where(np.isnan(t_behind), np.inf, t_behind)
    return np.where(reach + w0 <= room_behind, t_ahead, np.minimum(t_ahead, t_behind))
