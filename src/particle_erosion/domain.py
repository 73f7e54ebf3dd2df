"""The rectangular domain and what each side does to a particle whose centre crosses it.

``inlet`` and ``outlet``: the particle leaves and is counted (by side). ``symmetry``: specular
reflection of the position and of the normal velocity. ``periodic``: the particle re-enters on
the opposite side (a cascade's pitch). ``wall``: the side is a wall the particles collide with
(built as wall segments in :mod:`particle_erosion.geometry`), so its centre never reaches it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from particle_erosion.config import DomainConfig

SIDES = ("left", "right", "bottom", "top")


@dataclass(frozen=True)
class Domain:
    """Bounds (m) and side kinds."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float
    left: str
    right: str
    bottom: str
    top: str

    @classmethod
    def from_config(cls, cfg: DomainConfig) -> Domain:
        return cls(cfg.x[0], cfg.x[1], cfg.y[0], cfg.y[1], cfg.left, cfg.right, cfg.bottom,
                   cfg.top)

    @property
    def size(self) -> tuple[float, float]:
        return self.xmax - self.xmin, self.ymax - self.ymin

    def periods(self) -> list[np.ndarray]:
        """Shift vectors of the periodic directions."""
        out = []
        lx, ly = self.size
        if self.left == "periodic":
            out.append(np.array([lx, 0.0]))
        if self.bottom == "periodic":
            out.append(np.array([0.0, ly]))
        return out

    def apply(self, x: np.ndarray, v: np.ndarray, idx: np.ndarray,
              hold: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Apply the side conditions to particles ``idx`` (in place on ``x``, ``v``).
        ``hold`` (a flag per particle, or None): particles whose ``symmetry`` mirroring waits
        (bodies of an open pair contact, whose carried contact state the mirror would break;
        they are mirrored at the end of the first step after their contacts end).

        Returns, for each side whose kind removes particles (inlet/outlet), the indices of the
        particles that left through it.
        """
        left_through: dict[str, np.ndarray] = {}
        if idx.size == 0:
            return left_through
        gone = np.zeros(0, dtype=np.int64)
        for axis, (lo, hi, s_lo, s_hi) in enumerate(
                ((self.xmin, self.xmax, self.left, self.right),
                 (self.ymin, self.ymax, self.bottom, self.top))):
            idx = np.setdiff1d(idx, gone, assume_unique=True)  # a particle leaves once
            pos = x[idx, axis]
            below = pos < lo
            above = pos > hi
            if s_lo == "periodic":
                span = hi - lo
                x[idx[below], axis] += span * np.ceil((lo - pos[below]) / span)
                x[idx[above], axis] -= span * np.ceil((pos[above] - hi) / span)
                continue
            for mask, side, bound in ((below, s_lo, lo), (above, s_hi, hi)):
                sel = idx[mask]
                if sel.size == 0:
                    continue
                if side == "symmetry":
                    if hold is not None:
                        sel = sel[~hold[sel]]
                    x[sel, axis] = 2.0 * bound - x[sel, axis]
                    v[sel, axis] = -v[sel, axis]
                elif side in ("inlet", "outlet"):
                    name = SIDES[2 * axis + (0 if bound == lo else 1)]
                    left_through[name] = sel
                    gone = np.concatenate([gone, sel])
                # "wall": the side is a wall element; a centre beyond it is an error, flagged
                # by the simulation's consistency check
        return left_through
