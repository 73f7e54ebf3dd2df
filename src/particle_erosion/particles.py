"""Particle properties.

For the single-impact model a particle is one sphere; the structure-of-arrays ensemble state of
later work will build on the same properties.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from particle_erosion.engine.layout import CONTACT_FIELDS
from particle_erosion.errors import require_positive

QUARTZ_DENSITY = 2650.0
"""Density of quartz sand (kg/m^3), the paper's particle (Section V)."""


@dataclass(frozen=True)
class Particle:
    """A spherical particle.

    Attributes
    ----------
    diameter : float
        m.
    density : float
        kg/m^3.
    """

    diameter: float
    density: float = QUARTZ_DENSITY

    def __post_init__(self) -> None:
        require_positive("diameter", self.diameter, "m")
        require_positive("density", self.density, "kg/m^3")

    @property
    def radius(self) -> float:
        """m."""
        return 0.5 * self.diameter

    @property
    def mass(self) -> float:
        """``rho pi d^3 / 6`` (kg)."""
        return self.density * math.pi * self.diameter**3 / 6.0


# -- the ensemble: structure of arrays -------------------------------------------------------------
PENDING = 0
"""Status: not yet injected."""
ACTIVE = 1
"""Status: in the domain."""
EXITED = 2
"""Status: left through an inlet or outlet side."""
DEPOSITED = 3
"""Status: stuck to a wall (no model deposits yet; kept for the ledger)."""
ERROR = 4
"""Status: impossible state (inside a wall, not finite); flagged with its id."""

STATUS_NAMES = {PENDING: "pending", ACTIVE: "active", EXITED: "exited",
                DEPOSITED: "deposited", ERROR: "error"}


K_SLOTS = 2
"""Contact slots per particle: a particle may press on two wall features at once (a concave
corner), each with its own spring-dashpot contact."""


class ParticleArrays:
    """Structure-of-arrays state of every parcel of a run (SI units, 2D).

    Per particle: ``x``, ``v`` (n, 2); ``diameter``, ``mass``; ``status``; ``t_inject``;
    ``in_contact`` (any contact slot active) and ``c_slots``, the number of active slots (0, 1
    or 2; active slots are always the first ``c_slots``). Per particle and slot (leading axes
    ``(n, K_SLOTS)``), the contact state set at onset and kept until that contact ends: the
    wall element ``c_element`` (erosion attribution) and wall ``c_wall``, the contact normal
    ``c_normal`` (from the wall to the centre), the tangential spring stretch ``c_stretch``
    (vector), the velocity, normal and position at onset ``c_v_in``, ``c_n_in``, ``c_x_in``,
    the pieces ``c_steps``, and the floats of ``CONSTANT_FIELDS`` (the constants of
    :class:`~particle_erosion.contact.model.ContactConstants`, the drag rate and onset time,
    the accumulated works, the largest and the current overlap, and the segment of the face the
    contact presses on, ``-1`` for a vertex or not yet known: ``contact.face_pieces``) as views
    ``c_<name>`` of ``cf``.

    The per-slot arrays are views of two blocks, one of floats and one of integers, with one
    row per particle and slot: the scalar path of a contact reads a few adjacent cache lines of
    its particle instead of one line in each of nine arrays of 10^5 rows
    (``benchmarks/README.md``). The float block is slot-major in memory, so slot 1's rows
    (concave corners only) lie apart from slot 0's.
    """

    CONSTANT_FIELDS = CONTACT_FIELDS
    """Columns of ``cf`` (``engine.layout``, whose ``CF_<NAME>`` index them)."""

    SLOT_ARRAYS = ("c_element", "c_wall", "c_normal", "c_stretch", "c_v_in", "c_n_in",
                   "c_x_in", "c_steps", "cf")
    """Per-slot arrays (second axis: the slot)."""

    def __init__(self, n: int, diameter: np.ndarray, density: float) -> None:
        k = K_SLOTS
        self.n = n
        self.x = np.zeros((n, 2))
        self.v = np.zeros((n, 2))
        self.diameter = np.asarray(diameter, dtype=float).copy()
        self.radius = 0.5 * self.diameter
        self.mass = density * math.pi / 6.0 * self.diameter**3
        self.status = np.full(n, PENDING, dtype=np.int8)
        self.t_inject = np.zeros(n)
        self.exit_side = np.full(n, -1, dtype=np.int8)
        self.in_contact = np.zeros(n, dtype=bool)
        self.c_slots = np.zeros(n, dtype=np.int64)
        # one row per particle and slot holding the slot's contact state (views below): a
        # contact touches a few adjacent cache lines instead of one line in each of nine arrays
        ints = np.zeros((n, k, 3), dtype=np.int64)
        ints[:, :, :2] = -1
        self.c_element = ints[:, :, 0]
        self.c_wall = ints[:, :, 1]
        self.c_steps = ints[:, :, 2]
        nc = len(self.CONSTANT_FIELDS)
        # slot-major in memory (a slot's rows of all particles together), seen as (n, k, ...):
        # a particle's slot 0 is one row, and the rows of slot 1, used only at concave
        # corners, stay untouched (fresh memory costs a page fault at its first write)
        block = np.zeros((k, n, nc + 10)).transpose(1, 0, 2)
        self.c_normal = block[:, :, nc:nc + 2]
        self.c_stretch = block[:, :, nc + 2:nc + 4]
        self.c_v_in = block[:, :, nc + 4:nc + 6]
        self.c_n_in = block[:, :, nc + 6:nc + 8]
        self.c_x_in = block[:, :, nc + 8:nc + 10]
        self.impacts = np.zeros(n, dtype=np.int64)
        self.u_gas = np.zeros((n, 2))
        """Gas velocity at the particle (m/s), sampled from the carrier at the start of each
        step and frozen over it."""
        self.eps_f = np.ones(n)
        """Gas volume fraction at the particle, sampled with ``u_gas``."""
        self.cf = block[:, :, :nc]
        """Per-contact floats, ``cf[i, slot, j]`` for the name ``CONSTANT_FIELDS[j]``
        (``c_<name>`` are (n, K_SLOTS) views)."""
        for j, f in enumerate(self.CONSTANT_FIELDS):
            setattr(self, f"c_{f}", self.cf[:, :, j])

    def move_slot(self, idx: np.ndarray, src: int, dst: int) -> None:
        """Copy contact slot ``src`` of particles ``idx`` into slot ``dst``."""
        for name in self.SLOT_ARRAYS:
            arr = getattr(self, name)
            arr[idx, dst] = arr[idx, src]

    def counts(self) -> dict[str, int]:
        """Number of particles in each status."""
        return {name: int(np.count_nonzero(self.status == code))
                for code, name in STATUS_NAMES.items()}
