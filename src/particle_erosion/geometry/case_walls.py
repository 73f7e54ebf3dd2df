"""Walls of an ensemble case: the configured bodies, the domain's wall sides, and periodic
ghost copies.

Near a periodic side a particle can touch the image of a body on the far side; the wall set
the particles collide with therefore holds, besides the bodies themselves (the *primary*
walls, whose segments are the erosion elements), shifted copies of every primary wall that
comes within ``margin`` of the domain. :attr:`CaseWalls.element` maps each collision segment
to its primary segment, so erosion on a ghost lands on the element it copies.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from particle_erosion.config import CaseConfig, FileWall, NacaWall, PolylineWall
from particle_erosion.domain import Domain
from particle_erosion.errors import InputError
from particle_erosion.geometry.airfoil import airfoil_polygon
from particle_erosion.geometry.airfoil_files import read_airfoil_surfaces, read_csv_polyline
from particle_erosion.geometry.naca import naca4_airfoil
from particle_erosion.geometry.walls import Wall, WallSet


@dataclass(frozen=True)
class CaseWalls:
    """Primary walls (the erosion elements) and the collision set (primary + ghosts)."""

    primary: WallSet
    collision: WallSet
    element: np.ndarray
    """Primary segment of each collision segment."""
    shift: np.ndarray
    """Translation (m) of each collision segment's wall from its primary, shape (n, 2)."""


def _body_walls(spec, base_dir: Path) -> list[Wall]:
    """The Wall objects of one configured body, with its repeats; errors name the wall."""
    try:
        return _make_body_walls(spec, base_dir)
    except InputError as err:
        if err.field.startswith("walls"):
            raise
        raise InputError(f"walls[{spec.name!r}].{err.field}", err.value, err.allowed) from None


def _make_body_walls(spec, base_dir: Path) -> list[Wall]:
    out = []
    rep = spec.repeat
    for k in range(rep.count):
        dx, dy = (rep.start + k) * rep.pitch[0], (rep.start + k) * rep.pitch[1]
        name = spec.name if rep.count == 1 else f"{spec.name}[{k}]"
        if isinstance(spec, NacaWall):
            af = naca4_airfoil(spec.code, spec.points, spec.chord, -spec.angle_deg,
                               (spec.leading_edge[0] + dx,
                                spec.leading_edge[1] + spec.row_offset + dy),
                               spec.mirror, spec.closed_trailing_edge)
            out.append(Wall(name, af.points, True, af.side, af.surface_distance))
        elif isinstance(spec, FileWall):
            path = Path(spec.path)
            if not path.is_absolute():
                path = base_dir / path
            if spec.closed:
                upper, lower = read_airfoil_surfaces(path)
                af = airfoil_polygon(upper, lower, scale=spec.scale,
                                     stagger_deg=-spec.angle_deg,
                                     leading_edge=(spec.offset[0] + dx, spec.offset[1] + dy))
                out.append(Wall(name, af.points, True, af.side, af.surface_distance))
            else:
                pts = read_csv_polyline(path) * spec.scale + np.array(spec.offset)
                out.append(Wall(name, pts + np.array([dx, dy]), False))
        elif isinstance(spec, PolylineWall):
            pts = np.asarray(spec.points, dtype=float) + np.array([dx, dy])
            out.append(Wall(name, pts, spec.closed))
    return out


def _side_walls(domain: Domain) -> list[Wall]:
    x0, x1, y0, y1 = domain.xmin, domain.xmax, domain.ymin, domain.ymax
    lines = {"left": [(x0, y1), (x0, y0)], "right": [(x1, y0), (x1, y1)],
             "bottom": [(x0, y0), (x1, y0)], "top": [(x1, y1), (x0, y1)]}
    return [Wall(f"domain-{side}", np.array(pts), False)
            for side, pts in lines.items() if getattr(domain, side) == "wall"]


OUT_OF_REACH_WALL = "no-wall"
"""Name of the one-segment wall a case without walls gets when its particles collide with
each other (the engine's tables need a segment): three domain sizes beyond the domain's
upper corner, so that neither it nor a periodic copy comes within reach of a particle."""


def _out_of_reach_wall(domain: Domain) -> Wall:
    lx, ly = domain.size
    x0, y0 = domain.xmax + 3.0 * lx, domain.ymax + 3.0 * ly
    return Wall(OUT_OF_REACH_WALL, np.array([[x0, y0], [x0 + 0.01 * lx, y0]]), False)


def _bbox_overlaps(points: np.ndarray, domain: Domain, margin: float) -> bool:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return bool(lo[0] <= domain.xmax + margin and hi[0] >= domain.xmin - margin
                and lo[1] <= domain.ymax + margin and hi[1] >= domain.ymin - margin)


def build_case_walls(cfg: CaseConfig, domain: Domain, margin: float,
                     base_dir: Path | None = None) -> CaseWalls:
    """Build the walls of ``cfg``.

    Parameters
    ----------
    margin : float
        Ghost copies are kept if they come within this distance (m) of the domain: at least
        the largest particle radius plus the largest travel in one step.
    """
    base_dir = base_dir or Path.cwd()
    walls = [w for spec in cfg.walls for w in _body_walls(spec, base_dir)]
    walls += _side_walls(domain)
    if not walls and cfg.collisions.enabled:
        walls = [_out_of_reach_wall(domain)]
    if not walls:
        raise InputError("walls", "none", "a case needs at least one wall or a domain side "
                         "of kind 'wall' (the particles have nothing to hit)")
    primary = WallSet(walls)
    shifts = [np.zeros(2)]
    periods = domain.periods()
    for p in periods:
        shifts += [s + k * p for s in list(shifts) for k in (-1, 1)]
    coll_walls, element, shift = [], [], []
    for w_index, w in enumerate(walls):
        seg0 = primary.offsets[w_index]
        nseg = primary.offsets[w_index + 1] - seg0
        for s in shifts:
            ghost = bool(np.any(s != 0.0))
            pts = w.points + s
            if ghost and not _bbox_overlaps(pts, domain, margin):
                continue
            name = w.name if not ghost else f"{w.name}@({s[0]:+.6g},{s[1]:+.6g})"
            coll_walls.append(Wall(name, pts, w.closed, w.side, w.surface_distance))
            element.append(np.arange(seg0, seg0 + nseg))
            shift.append(np.tile(s, (nseg, 1)))
    collision = WallSet(coll_walls, check_crossings=False) if len(coll_walls) > len(walls) \
        else primary
    return CaseWalls(primary, collision, np.concatenate(element).astype(np.int64),
                     np.vstack(shift))
