"""Impact events: one record per particle-wall contact.

Every erosion model is evaluated from these records, so models can be compared on the same
trajectories. Velocities are in the frame of the wall at the point of contact: ``t`` along the
tangential direction of the incoming velocity, ``n`` along the wall's outward normal.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from particle_erosion.engine.layout import EVENT_ROW


@dataclass(frozen=True)
class ImpactEvent:
    """One contact, from its onset to its end (SI units).

    Attributes
    ----------
    particle : int
        Particle id.
    wall : int
        Wall element id.
    t_onset, t_end : float
        Times (s) at which the contact begins and ends, as the integrator detects them.
    v_in_t, v_in_n : float
        Velocity just before contact: tangential component and normal component (negative:
        toward the wall).
    v_out_t, v_out_n : float
        Velocity just after contact (normal positive: away from the wall).
    e_n_target, e_t_target : float
        Target restitutions set at onset.
    t_col : float
        The closure's collision-time parameter (s).
    work_normal, work_tangential : float
        Energy removed from the particle by the normal and tangential contact forces (J),
        ``-int F . v dt`` over the contact (Eq. 35).
    max_overlap : float
        Largest overlap reached (m).
    contact_time : float
        Duration of the contact (s).
    steps_in_contact : int
        Time steps (or contact sub-steps) the integrator spent in the contact.
    mass, diameter : float
        Particle mass (kg) and diameter (m).
    """

    particle: int
    wall: int
    t_onset: float
    t_end: float
    v_in_t: float
    v_in_n: float
    v_out_t: float
    v_out_n: float
    e_n_target: float
    e_t_target: float
    t_col: float
    work_normal: float
    work_tangential: float
    max_overlap: float
    contact_time: float
    steps_in_contact: int
    mass: float
    diameter: float

    @property
    def impact_speed(self) -> float:
        """Speed just before contact (m/s)."""
        return math.hypot(self.v_in_t, self.v_in_n)

    @property
    def impact_angle(self) -> float:
        """Angle between the incoming velocity and the wall (rad)."""
        return math.atan2(-self.v_in_n, abs(self.v_in_t))

    @property
    def e_n(self) -> float:
        """Recovered normal restitution, ``v_out_n / -v_in_n``."""
        return self.v_out_n / -self.v_in_n

    @property
    def e_t(self) -> float | None:
        """Recovered tangential restitution, ``v_out_t / v_in_t``; None for a normal impact."""
        if self.v_in_t == 0.0:
            return None
        return self.v_out_t / self.v_in_t

    def as_dict(self) -> dict:
        """Fields and derived quantities as a plain dict."""
        d = asdict(self)
        d.update(impact_speed=self.impact_speed, impact_angle=self.impact_angle,
                 e_n=self.e_n, e_t=self.e_t)
        return d


EVENT_COLUMNS = (
    ("particle", "i8", "", "parcel id"),
    ("element", "i8", "", "wall element (segment) the contact began on"),
    ("wall", "i8", "", "wall index"),
    ("t_onset", "f8", "s", "time contact began"),
    ("t_end", "f8", "s", "time contact ended"),
    ("x_onset", "f8", "m", "centre x at onset"),
    ("y_onset", "f8", "m", "centre y at onset"),
    ("x_end", "f8", "m", "centre x at the contact's end (NaN: not recorded)"),
    ("y_end", "f8", "m", "centre y at the contact's end"),
    ("vx_in", "f8", "m/s", "velocity just before contact, x"),
    ("vy_in", "f8", "m/s", "velocity just before contact, y"),
    ("vx_out", "f8", "m/s", "velocity just after contact, x"),
    ("vy_out", "f8", "m/s", "velocity just after contact, y"),
    ("nx", "f8", "", "contact normal at onset, x (wall to particle)"),
    ("ny", "f8", "", "contact normal at onset, y"),
    ("speed", "f8", "m/s", "impact speed"),
    ("angle", "f8", "rad", "impact angle between velocity and wall"),
    ("e_n_target", "f8", "", "target normal restitution"),
    ("e_t_target", "f8", "", "target tangential restitution"),
    ("e_n", "f8", "", "recovered normal restitution (onset normal)"),
    ("e_t", "f8", "", "recovered tangential restitution (NaN at normal impact)"),
    ("work_normal", "f8", "J", "work of the normal contact force"),
    ("work_tangential", "f8", "J", "work of the tangential contact force"),
    ("max_overlap", "f8", "m", "largest overlap"),
    ("steps", "i8", "", "contact pieces (sub-steps) integrated"),
    ("mass", "f8", "kg", "particle mass"),
    ("diameter", "f8", "m", "particle diameter"),
    ("weight", "f8", "", "real particles per parcel"),
    ("erosion", "f8", "kg", "eroded mass of the parcel (weight x per particle), work model"),
)
"""Columns of the impact event table: name, dtype, unit, meaning."""

RECORDED_COLUMNS = EVENT_ROW
"""The columns the engine records for each ended contact, in the order of its event row
(``engine.layout.EVENT_ROW``, whose ``EV_<NAME>`` index the compiled path's event buffer);
the other columns are derived from them (speed, angle, recovered restitution, erosion) or come
from the particle (mass, diameter, weight)."""

DERIVED_COLUMNS = tuple(name for name, *_ in EVENT_COLUMNS if name not in RECORDED_COLUMNS)
"""The columns of the event table that are not in the event row."""


class EventTable:
    """Append-only columnar table of impact events (one row per contact)."""

    def __init__(self) -> None:
        self._chunks: dict[str, list] = {name: [] for name, *_ in EVENT_COLUMNS}
        self._cache: dict | None = None

    def append(self, copy: bool = True, **columns) -> None:
        """Append rows; every column of :data:`EVENT_COLUMNS` must be given as an array.
        With ``copy=False`` the table keeps arrays of the right type as they are (the caller
        hands them over and does not change them later)."""
        missing = set(self._chunks) - set(columns)
        if missing:
            raise KeyError(f"event columns missing: {sorted(missing)}")
        for name, dtype, *_ in EVENT_COLUMNS:
            col = columns[name]
            keep = np.asarray(col, dtype=dtype) if not copy else np.array(col, dtype=dtype)
            self._chunks[name].append(keep.ravel())
        self._cache = None

    def columns(self) -> dict:
        """All rows as ``{name: array}``."""
        if self._cache is None:
            self._cache = {
                name: (np.concatenate(chunks) if chunks else np.empty(0, dtype=dtype))
                for (name, dtype, *_), chunks in zip(EVENT_COLUMNS, self._chunks.values(),
                                                     strict=True)}
        return self._cache

    def __len__(self) -> int:
        return int(sum(c.size for c in self._chunks["particle"]))
