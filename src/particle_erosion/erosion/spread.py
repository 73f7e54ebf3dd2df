"""Each impact's erosion spread over its contact footprint on the wall.

A contact slides: the contact point (the wall point closest to the particle's centre, where the
contact force acts) moves along the wall from the onset to the contact's end, across as many
wall elements as the footprint covers. Giving the whole impact to the element of its onset
makes the per-element depth depend on the mesh (an element shorter than the footprint gets a
footprint's worth of erosion over its own short length); spreading it over the footprint makes
the depth profile converge as the wall is refined.

The footprint of an impact is the stretch of wall, along its arc length, from the contact point
at onset to the contact point at the contact's end:

* at onset, the centre ``x_onset`` projected onto the onset element (``element``; clamped to
  its ends, so a contact that began on a vertex starts at that vertex);
* at the end, the centre ``x_end`` (recorded by the engine when it closes the contact) projected
  onto the same wall, found by walking from the onset element to its neighbours (``next`` /
  ``prev``, across vertices, round a closed wall) while the distance to the centre decreases.
  The arc length is carried along the walk, so a footprint across vertex 0 of a closed wall is
  measured as it is, not the long way round.

The weight is **uniform along the footprint**: an element gets the share of the impact's
erosion that is the length of the footprint on it over the footprint's length (not in
proportion to the work done over each part, which the engine does not record). A footprint
shorter than :data:`POINT_FOOTPRINT_REL` times the onset element's length (a normal impact),
or an event without an end point (``x_end`` NaN: a run file written before it was recorded, or
the NumPy ensemble path), gives everything to the onset element. The shares of each event sum
to one to round-off: the total eroded mass is unchanged.

Periodic cases: an event's element is a primary element, but its contact may be with a ghost
copy of it, shifted by a period (:class:`~particle_erosion.geometry.case_walls.CaseWalls`);
the shift is the candidate that puts ``x_onset`` closest to the onset element, and the end's
the one that puts ``x_end`` closest to the onset centre (a particle wrapped across a periodic
side during the contact).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

POINT_FOOTPRINT_REL = 1e-9
"""A footprint shorter than this times its onset element's length is a point: the whole impact
on the onset element (dimensionless; far below any element, far above round-off)."""


@dataclass(frozen=True)
class WallChain:
    """The wall elements as chains of segments: what :func:`footprint_shares` walks along.

    Attributes
    ----------
    a, b : ndarray, shape (n, 2)
        Start and end of each element (m).
    length : ndarray, shape (n,)
        m.
    prev, next : ndarray of int, shape (n,)
        Element through the start / end vertex of each element on the same wall, -1 at the ends
        of an open wall.
    """

    a: np.ndarray
    b: np.ndarray
    length: np.ndarray
    prev: np.ndarray
    next: np.ndarray

    @classmethod
    def of(cls, walls) -> WallChain:
        """From a :class:`~particle_erosion.geometry.walls.WallSet`."""
        return cls(np.asarray(walls.a, dtype=float), np.asarray(walls.b, dtype=float),
                   np.asarray(walls.length, dtype=float),
                   np.asarray(walls.prev, dtype=np.int64), np.asarray(walls.next, dtype=np.int64))

    @classmethod
    def from_segments(cls, a: np.ndarray, b: np.ndarray, wall_index: np.ndarray) -> WallChain:
        """From the ``/walls`` arrays of a run file (``a``, ``b``, ``wall_index``): the
        elements of a wall follow each other, and a wall is closed where its last element ends
        exactly where its first begins (as a ``WallSet`` builds them; an open wall cannot, it
        would intersect itself)."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        wi = np.asarray(wall_index, dtype=np.int64)
        n = wi.size
        k = np.arange(n, dtype=np.int64)
        same_prev = np.r_[False, wi[1:] == wi[:-1]]
        prev = np.where(same_prev, k - 1, -1)
        nxt = np.where(np.r_[same_prev[1:], False], k + 1, -1)
        starts = np.flatnonzero(~same_prev)
        ends = np.r_[starts[1:], n] - 1
        closed = np.all(a[starts] == b[ends], axis=1)
        prev[starts[closed]] = ends[closed]
        nxt[ends[closed]] = starts[closed]
        d = b - a
        return cls(a, b, np.hypot(d[:, 0], d[:, 1]), prev, nxt)


@dataclass(frozen=True)
class FootprintShares:
    """How each event's erosion is shared among the elements: share ``j`` gives ``fraction[j]``
    of event ``event[j]``'s erosion to element ``element[j]``; each event's fractions sum to
    one.

    Attributes
    ----------
    event, element : ndarray of int
    fraction : ndarray
    n_events, n_elements : int
    """

    event: np.ndarray
    element: np.ndarray
    fraction: np.ndarray
    n_events: int
    n_elements: int

    @classmethod
    def onset(cls, element: np.ndarray, n_elements: int) -> FootprintShares:
        """Every event wholly on its onset element (the assignment before the spread)."""
        el = np.asarray(element, dtype=np.int64)
        return cls(np.arange(el.size), el, np.ones(el.size), el.size, n_elements)

    def per_element(self, values: np.ndarray) -> np.ndarray:
        """Per element, the sum of each event's ``values`` times its share there."""
        values = np.asarray(values, dtype=float)
        if values.shape != (self.n_events,):
            raise ValueError(f"{values.shape[0]} values for {self.n_events} events")
        return np.bincount(self.element, weights=values[self.event] * self.fraction,
                           minlength=self.n_elements)


def periodic_shifts(periods: list[np.ndarray] | tuple[np.ndarray, ...]) -> np.ndarray:
    """Every shift (m) of a ghost copy of a wall (``-1``, ``0`` or ``+1`` times each period, as
    ``geometry.case_walls.build_case_walls`` makes them), shape (m, 2), the zero shift first."""
    shifts = [np.zeros(2)]
    for p in periods:
        shifts += [s + k * np.asarray(p, dtype=float) for s in list(shifts) for k in (-1, 1)]
    return np.array(shifts)


def _project(q: np.ndarray, a: np.ndarray, b: np.ndarray, length: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """Fraction along each segment ``a``-``b`` of the point closest to ``q`` (clamped to
    [0, 1]) and its distance (m), row by row."""
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", q - a, d) / (length * length), 0.0, 1.0)
    r = q - a - t[:, None] * d
    return t, np.hypot(r[:, 0], r[:, 1])


def _choose_shift(q: np.ndarray, target: np.ndarray, shifts: np.ndarray, dist) -> np.ndarray:
    """``q`` minus, per row, the shift of ``shifts`` that makes ``dist(q - s, target)``
    smallest."""
    if shifts.shape[0] == 1:
        return q - shifts[0]
    best = np.full(q.shape[0], np.inf)
    out = q - shifts[0]
    for s in shifts:
        d = dist(q - s, target)
        better = d < best
        best = np.where(better, d, best)
        out[better] = (q - s)[better]
    return out


def _walk_end(q: np.ndarray, start: np.ndarray, chain: WallChain) -> np.ndarray:
    """Arc length (m), from the start of element ``start`` and signed along the wall's element
    order, of the wall point closest to ``q`` found by walking from ``start`` to neighbours
    while the distance strictly decreases (so the walk ends)."""
    c = start.copy()
    u = np.zeros(c.size)
    t, d = _project(q, chain.a[c], chain.b[c], chain.length[c])
    moving = np.flatnonzero(np.isfinite(d))
    while moving.size:
        cm, qm, dm = c[moving], q[moving], d[moving]
        steps = []
        for way in (chain.next, chain.prev):
            nb = way[cm]
            ok = nb >= 0
            nb = np.where(ok, nb, cm)
            tn, dn = _project(qm, chain.a[nb], chain.b[nb], chain.length[nb])
            steps.append((nb, tn, np.where(ok, dn, np.inf)))
        (n_el, n_t, n_d), (p_el, p_t, p_d) = steps
        go_next = (n_d < dm) & (n_d <= p_d)
        go_prev = (p_d < dm) & ~go_next
        i = moving[go_next]
        u[i] += chain.length[c[i]]
        c[i], t[i], d[i] = n_el[go_next], n_t[go_next], n_d[go_next]
        i = moving[go_prev]
        c[i], t[i], d[i] = p_el[go_prev], p_t[go_prev], p_d[go_prev]
        u[i] -= chain.length[c[i]]
        moving = moving[go_next | go_prev]
    return u + t * chain.length[c]


def footprint_shares(element: np.ndarray, x_onset: np.ndarray, x_end: np.ndarray,
                     chain: WallChain, shifts: np.ndarray | None = None) -> FootprintShares:
    """Each event's erosion shared among the elements its footprint covers, uniformly along
    the footprint (see the module docstring).

    Parameters
    ----------
    element : ndarray of int, shape (n,)
        Onset element of each event (the event table's ``element``).
    x_onset, x_end : ndarray, shape (n, 2)
        Particle centre at onset and at the contact's end (m); a NaN ``x_end``: no footprint,
        the whole event on its onset element.
    chain : WallChain
        The elements (the run's primary walls).
    shifts : ndarray, shape (m, 2), optional
        Shifts of the periodic ghost copies of the walls (:func:`periodic_shifts`); default
        none (no periodic side).
    """
    el = np.asarray(element, dtype=np.int64)
    n = el.size
    n_el = chain.length.size
    if n == 0:
        return FootprintShares.onset(el, n_el)
    shifts = np.zeros((1, 2)) if shifts is None else np.asarray(shifts, dtype=float)
    a, b, length = chain.a[el], chain.b[el], chain.length[el]
    q0 = _choose_shift(np.asarray(x_onset, dtype=float), el, shifts,
                       lambda q, _k: _project(q, a, b, length)[1])
    q1 = _choose_shift(np.asarray(x_end, dtype=float), q0, shifts,
                       lambda q, p: np.hypot(q[:, 0] - p[:, 0], q[:, 1] - p[:, 1]))
    s0 = _project(q0, a, b, length)[0] * length
    s1 = _walk_end(q1, el, chain)
    lo, hi = np.fmin(s0, s1), np.fmax(s0, s1)
    spread = hi - lo > POINT_FOOTPRINT_REL * length
    ev_parts, el_parts, part = [np.flatnonzero(~spread)], [el[~spread]], [np.ones(n - spread.sum())]
    idx = np.flatnonzero(spread)
    lo, hi = lo[idx], hi[idx]
    for way, forward in ((chain.next, True), (chain.prev, False)):
        # forward from the onset element's start (itself first), or back from it (its prev)
        c = el[idx] if forward else chain.prev[el[idx]]
        edge = np.zeros(idx.size)  # start of c going forward, end of c going back
        on = (c >= 0) & ((hi > 0.0) if forward else (lo < 0.0))
        while np.any(on):
            i = np.flatnonzero(on)
            ci = c[i]
            s_start = edge[i] if forward else edge[i] - chain.length[ci]
            s_stop = s_start + chain.length[ci]
            over = np.minimum(hi[i], s_stop) - np.maximum(lo[i], s_start)
            keep = over > 0.0
            ev_parts.append(idx[i[keep]])
            el_parts.append(ci[keep])
            part.append(over[keep])
            edge[i] = s_stop if forward else s_start
            c[i] = way[ci]
            on[i] = (c[i] >= 0) & ((edge[i] < hi[i]) if forward else (edge[i] > lo[i]))
    event = np.concatenate(ev_parts)
    fraction = np.concatenate(part)
    total = np.bincount(event, weights=fraction, minlength=n)
    return FootprintShares(event, np.concatenate(el_parts), fraction / total[event], n, n_el)


def event_shares(events: dict, chain: WallChain, shifts: np.ndarray | None = None
                 ) -> FootprintShares:
    """:func:`footprint_shares` of an event table's columns (``element``, ``x_onset``,
    ``y_onset``, ``x_end``, ``y_end``); a table without ``x_end`` (a run file written before it
    was recorded) gives every event wholly to its onset element."""
    el = np.asarray(events["element"], dtype=np.int64)
    x_on = np.column_stack([np.asarray(events["x_onset"], dtype=float),
                            np.asarray(events["y_onset"], dtype=float)])
    if "x_end" in events and "y_end" in events:
        x_end = np.column_stack([np.asarray(events["x_end"], dtype=float),
                                 np.asarray(events["y_end"], dtype=float)])
    else:
        x_end = np.full_like(x_on, np.nan)
    return footprint_shares(el, x_on, x_end, chain, shifts)


def run_file_shares(run: dict) -> FootprintShares:
    """:func:`event_shares` of a run file read by :func:`~particle_erosion.io.hdf5.read_run`:
    its ``/events``, its ``/walls`` (:meth:`WallChain.from_segments`) and the periods of its
    ``/domain`` (a side of kind ``periodic``: ``left`` for x, ``bottom`` for y)."""
    w = run["walls"]
    chain = WallChain.from_segments(w["a"], w["b"], w["wall_index"])
    attrs = run.get("domain", {}).get("attrs", {})
    periods = []
    for axis, (span, side) in enumerate((("x", "left"), ("y", "bottom"))):
        kind = attrs.get(side, "")
        kind = kind.decode() if isinstance(kind, bytes) else str(kind)
        if kind == "periodic":
            lo, hi = np.asarray(attrs[span], dtype=float)
            periods.append(np.eye(2)[axis] * (hi - lo))
    return event_shares(run["events"], chain, periodic_shifts(periods))
