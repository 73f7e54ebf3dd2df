"""Particle tracks: full trajectories of chosen or sampled parcels, every N-th time step.

Set in the case file (as OpenFOAM's ``particleTracks`` samples a cloud every
``trackInterval`` steps, or Fluent draws a parcel track every N-th step)::

    [output.tracks]
    every = 10                 # time steps between two recorded points
    sample = 50                # parcels spread evenly over the injection order, or
    particles = [0, 7, 42]     # these parcel ids (both may be given: the union)

or on the command line, ``--set output.tracks.sample=50``. The tracks go to ``tracks.vtp``
(VTK polylines, one cell per parcel and stretch between periodic wraps) for ParaView, with the
time, velocity and speed at each point. A parcel's track starts at its injection point and
ends at its last position in the domain (where it left through a side, was flagged as an
error, or where the run stopped).

Recording does not change the physics: the positions are read between steps, never inside
one (:meth:`~particle_erosion.simulation.Simulation.run` ends its compiled calls on the
recorded steps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from particle_erosion.errors import InputError
from particle_erosion.particles import ACTIVE, ERROR


def track_ids(every: int, sample: int, particles: list[int] | tuple[int, ...], n: int
              ) -> np.ndarray:
    """The parcel ids to track (sorted): ``sample`` ids spread evenly over ``0 .. n - 1`` (the
    injection order, so over the injection time) and the ``particles`` given."""
    bad = [i for i in particles if not 0 <= i < n]
    if bad:
        raise InputError("output.tracks.particles", bad[0],
                         f"must be parcel ids in [0, {n - 1}] (injection.parcels = {n})")
    picked = np.unique(np.round(np.linspace(0, n - 1, min(sample, n))).astype(np.int64)) \
        if sample else np.zeros(0, dtype=np.int64)
    return np.union1d(picked, np.asarray(particles, dtype=np.int64)).astype(np.int64)


@dataclass
class TrackRecorder:
    """Positions, velocities and status of the parcels ``ids`` at every ``every``-th step."""

    ids: np.ndarray
    every: int

    def __post_init__(self) -> None:
        self.step: list[int] = []
        self.time: list[float] = []
        self.x: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.status: list[np.ndarray] = []

    @property
    def on(self) -> bool:
        return self.ids.size > 0

    def due(self, step: int) -> bool:
        """Whether the end of ``step`` is recorded (not twice)."""
        return (self.on and step % self.every == 0
                and (not self.step or self.step[-1] != step))

    def record(self, step: int, time: float, x: np.ndarray, v: np.ndarray,
               status: np.ndarray) -> None:
        """Record the parcels' state at the end of ``step`` (time ``time``, s)."""
        self.step.append(int(step))
        self.time.append(float(time))
        self.x.append(x[self.ids].copy())
        self.v.append(v[self.ids].copy())
        self.status.append(status[self.ids].copy())

    def arrays(self) -> dict[str, np.ndarray]:
        """The records as arrays: ``step``, ``time`` (rows); ``x``, ``v`` (rows, ids, 2);
        ``status`` (rows, ids)."""
        rows, k = len(self.step), self.ids.size
        return {"ids": self.ids.copy(), "step": np.asarray(self.step, dtype=np.int64),
                "time": np.asarray(self.time, dtype=float),
                "x": np.asarray(self.x, dtype=float).reshape(rows, k, 2),
                "v": np.asarray(self.v, dtype=float).reshape(rows, k, 2),
                "status": np.asarray(self.status, dtype=np.int8).reshape(rows, k)}

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        """Take the records of :meth:`arrays` (a restart)."""
        if not np.array_equal(arrays["ids"], self.ids):
            raise ValueError("tracks: the checkpoint tracks other parcels")
        self.step = [int(s) for s in arrays["step"]]
        self.time = [float(t) for t in arrays["time"]]
        self.x = list(np.array(arrays["x"], dtype=float))
        self.v = list(np.array(arrays["v"], dtype=float))
        self.status = list(np.array(arrays["status"], dtype=np.int8))


def polylines(rec: TrackRecorder, t_inject_plan: np.ndarray, x_inject: np.ndarray,
              v_inject: np.ndarray, period: tuple[float | None, float | None]) -> list[dict]:
    """The tracks as polylines, one dict a piece: ``id``, ``time`` (m,), ``x``, ``v`` (m, 2).

    A parcel's points: its injection (time ``t_inject_plan[id]``, position ``x_inject[id]``,
    velocity ``v_inject[id]``), its recorded points in the domain, and the first recorded point
    after it left through a side (its last position; not for a parcel flagged as an error).
    A jump of more than half the period across a periodic side (``period``: the domain's
    lengths in x and y where periodic, else None) starts a new piece.
    """
    a = rec.arrays()
    out = []
    for q, pid in enumerate(a["ids"]):
        st = a["status"][:, q]
        inside = np.flatnonzero(st == ACTIVE)
        if inside.size == 0:
            continue
        rows = inside
        after = inside[-1] + 1
        if after < st.size and st[after] != ERROR and np.isfinite(a["x"][after, q]).all():
            rows = np.append(rows, after)  # the last position, where it left
        t = np.concatenate([[t_inject_plan[pid]], a["time"][rows]])
        x = np.vstack([x_inject[pid][None, :], a["x"][rows, q]])
        v = np.vstack([v_inject[pid][None, :], a["v"][rows, q]])
        cut = np.zeros(t.size - 1, dtype=bool)
        for axis, length in enumerate(period):
            if length is not None:
                cut |= np.abs(np.diff(x[:, axis])) > 0.5 * length
        starts = np.concatenate([[0], np.flatnonzero(cut) + 1, [t.size]])
        for lo, hi in zip(starts[:-1], starts[1:], strict=True):
            out.append({"id": int(pid), "time": t[lo:hi], "x": x[lo:hi], "v": v[lo:hi]})
    return out
