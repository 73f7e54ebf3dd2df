"""Figures of one simulation run, drawn from its HDF5 run file (Section IX, Fig. 5).

:func:`plot_all` reads a run file (layout: :mod:`particle_erosion.io.hdf5`) and writes

* ``domain.png`` -- the domain rectangle with each side labelled by its kind, the walls
  (closed ones filled, open polylines as lines; named) with their periodic images, and the
  sample trajectories.
* ``erosion_map.png`` -- the walls coloured by the eroded mass of each element (mg,
  logarithmic colour scale; elements with no erosion in grey).
* ``erosion_along_surface.png`` -- erosion depth (um) along each wall, one panel per wall
  family: for an airfoil against the distance from the leading edge along each side (each row
  of a cascade as a thin line, the mean over the rows in bold); for any other wall against
  the arc length from its first point.
* ``erosion_histogram.png`` -- histogram of the eroded mass per element (log-spaced bins,
  stacked by wall family),
  annotated with the measures of spot damage against even wear of
  :func:`erosion_concentration`.

For the paper's own case (the built-in ``cascade``, see :func:`is_paper_case`) the first two
are ``fig5a_domain.png`` and ``fig5b_erosion.png`` and carry the paper's figure labels; any
other case gets neutral titles with its name.

Everything is SI inside; lengths are shown in mm, eroded mass in mg and depth in um. The
non-interactive ``Agg`` backend is selected on import.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.colors import ListedColormap, LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Polygon, Rectangle  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from particle_erosion.io.hdf5 import read_run  # noqa: E402
from particle_erosion.units import MG_PER_KG  # noqa: E402

PathLike = str | os.PathLike[str]

MM_PER_M = 1.0e3
"""mm per m."""

UM_PER_M = 1.0e6
"""um per m."""

DPI = 150
"""Resolution of the written PNG files."""

TOP_FRACTION = 0.1
"""Share of the elements whose part of the total erosion :func:`erosion_concentration` gives."""

FIGURE_FILES = {
    "fig5a_domain": "fig5a_domain.png",
    "fig5b_erosion": "fig5b_erosion.png",
    "erosion_along_surface": "erosion_along_surface.png",
    "erosion_histogram": "erosion_histogram.png",
}
"""Key of :func:`plot_all`'s result -> file name of the figure, for the paper's cascade."""

CASE_FIGURE_FILES = {
    "domain": "domain.png",
    "erosion_map": "erosion_map.png",
    "erosion_along_surface": "erosion_along_surface.png",
    "erosion_histogram": "erosion_histogram.png",
}
"""Key of :func:`plot_all`'s result -> file name of the figure, for any other case."""

PAPER_CASE = "cascade"
"""Name of the built-in case that reproduces the paper's Fig. 5."""

DOMAIN_WALL_PREFIX = "domain-"
"""Name prefix of the walls made of the domain's sides of kind ``'wall'`` (the duct walls)."""

EROSION_CMAP = ListedColormap(plt.get_cmap("plasma")(np.linspace(0.0, 0.85, 256)),
                              name="erosion")
"""Colour map of the erosion map: dark blue (least) to orange (most eroded), never black or
grey, so that no element looks like a wall side (black) or an element without erosion."""

SIDE_STYLE = {
    "inlet": {"color": "tab:green", "linestyle": "-", "linewidth": 2.5},
    "outlet": {"color": "tab:red", "linestyle": "-", "linewidth": 2.5},
    "periodic": {"color": "tab:blue", "linestyle": "--", "linewidth": 1.5},
    "wall": {"color": "black", "linestyle": "-", "linewidth": 2.5},
}
"""Line style of a domain side per kind; other kinds are drawn grey."""

_OTHER_SIDE_STYLE = {"color": "tab:gray", "linestyle": "-.", "linewidth": 1.5}
_FAMILY_COLOURS = ("tab:orange", "tab:cyan", "tab:olive", "tab:pink", "tab:purple")
_SURFACE_SIDES = (("suction", "tab:red"), ("pressure", "tab:blue"))
_ZERO_COLOUR = "0.75"


# --------------------------------------------------------------------------------------------
# data
# --------------------------------------------------------------------------------------------


def _text(value) -> str:
    """A string stored by h5py (bytes or str) as ``str``."""
    return value.decode() if isinstance(value, bytes | np.bytes_) else str(value)


def family_of(name: str) -> str:
    """Blade family of a wall name: the part before ``'['`` (``'rotor[2]'`` -> ``'rotor'``)."""
    return name.split("[", 1)[0]


@dataclass(frozen=True)
class RunData:
    """What the figures need from a run file (SI units).

    Attributes
    ----------
    a, b : ndarray, shape (n, 2)
        Start and end of each wall element (m).
    normal : ndarray, shape (n, 2)
        Unit normal of each element, out of the solid.
    length, surface_distance : ndarray, shape (n,)
        Element length and arc length from the LE along the element's side (m).
    wall_index : ndarray, shape (n,)
        Wall of each element (index into ``names``).
    side : ndarray of str, shape (n,)
        ``'suction'``, ``'pressure'``, ``'trailing_edge'`` or another label.
    names : list of str
        Wall names, e.g. ``'rotor[0]'``.
    erosion_kg, depth_m, impacts : ndarray, shape (n,)
        Eroded mass (kg), erosion depth (m) and parcel impacts per element.
    impacts_real : ndarray, shape (n,)
        Real-particle impacts per element (parcel impacts times the parcel weight).
    trajectories : ndarray, shape (n_steps, n_sampled, 2)
        Sample trajectories (m), NaN where a particle is not in the domain.
    x_range, y_range : tuple of float
        Domain extent (m).
    sides : dict
        Kind of each domain side (``'left'``, ``'right'``, ``'bottom'``, ``'top'``).
    case_name, status : str
    n_events : int
        Number of impact events (parcels).
    injected_mass_kg : float
        Mass of real particles injected (kg).
    particle_diameter : float
        Median diameter of the injected parcels (m), NaN if none.
    closed : ndarray of bool, shape (n_walls,)
        Whether each wall is a closed polygon (else an open polyline).
    paper_case : bool
        Whether the run is the paper's cascade (:func:`is_paper_case`).
    """

    a: np.ndarray
    b: np.ndarray
    normal: np.ndarray
    length: np.ndarray
    surface_distance: np.ndarray
    wall_index: np.ndarray
    side: np.ndarray
    names: list[str]
    erosion_kg: np.ndarray
    depth_m: np.ndarray
    impacts: np.ndarray
    impacts_real: np.ndarray
    trajectories: np.ndarray
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    sides: dict[str, str]
    case_name: str
    status: str
    n_events: int
    injected_mass_kg: float
    particle_diameter: float
    closed: np.ndarray
    paper_case: bool

    @property
    def width(self) -> float:
        """Domain width (m)."""
        return self.x_range[1] - self.x_range[0]

    @property
    def height(self) -> float:
        """Domain height (m)."""
        return self.y_range[1] - self.y_range[0]

    @property
    def families(self) -> list[str]:
        """Blade families in order of first appearance."""
        return list(dict.fromkeys(family_of(n) for n in self.names))

    @property
    def element_family(self) -> np.ndarray:
        """Family name of each element."""
        fam = np.array([family_of(n) for n in self.names], dtype=object)
        return fam[self.wall_index]


def closed_walls(a: ArrayLike, b: ArrayLike, wall_index: ArrayLike, n_walls: int
                 ) -> np.ndarray:
    """Whether each wall is closed: its last segment ends where its first one starts.

    A run file keeps the segments, not the walls' ``closed`` flags. A closed wall's last
    segment ends exactly at its first vertex; an open polyline's cannot (its ends would touch,
    which :class:`~particle_erosion.geometry.walls.Wall` refuses).

    Parameters
    ----------
    a, b : array_like, shape (n, 2)
        Start and end of each segment (m), the segments of each wall in order.
    wall_index : array_like, shape (n,)
        Wall of each segment.
    n_walls : int
        Number of walls.

    Returns
    -------
    ndarray of bool, shape (n_walls,)
    """
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    wall_index = np.asarray(wall_index)
    out = np.zeros(n_walls, dtype=bool)
    for k in range(n_walls):
        m = np.flatnonzero(wall_index == k)
        out[k] = m.size >= 3 and bool(np.array_equal(b[m[-1]], a[m[0]]))
    return out


def is_paper_case(config: dict) -> bool:
    """Whether a run's configuration is the paper's cascade (Fig. 5).

    True when the case is named ``'cascade'`` and has the walls and the domain of the
    built-in ``cascade`` case; other settings (parcels, gas, backend) may differ. A copy of the
    case with other walls, or a user's own case, is not the paper's and gets neutral labels.

    Parameters
    ----------
    config : dict
        The case configuration as stored in a run file (``config_json``, parsed).

    Returns
    -------
    bool
    """
    if config.get("name") != PAPER_CASE:
        return False
    from pydantic import ValidationError

    from particle_erosion.config import CaseConfig, load_run_config

    try:  # with this version's defaults, as the reference gets them
        config = json.loads(CaseConfig.model_validate(config).model_dump_json())
    except (ValidationError, ValueError):
        return False
    reference = json.loads(load_run_config(PAPER_CASE)[0].model_dump_json())
    return all(config.get(key) == reference[key] for key in ("walls", "domain"))


def figure_files(paper_case: bool) -> dict[str, str]:
    """Key -> file name of the figures of :func:`plot_all` (:data:`FIGURE_FILES` for the
    paper's cascade, :data:`CASE_FIGURE_FILES` for any other case)."""
    return dict(FIGURE_FILES if paper_case else CASE_FIGURE_FILES)


def load_run(h5_path: PathLike) -> RunData:
    """Read the parts of a run file that the figures draw.

    Parameters
    ----------
    h5_path : path-like
        Run file written by :func:`particle_erosion.io.hdf5.write_run`.

    Returns
    -------
    RunData
    """
    run = read_run(Path(h5_path))
    w, el, dom = run["walls"], run["elements"], run["domain"]["attrs"]
    traj = np.asarray(run.get("trajectories", {}).get("xy", np.zeros((0, 0, 2))), dtype=float)
    if traj.ndim != 3:
        traj = np.zeros((0, 0, 2))
    events = run.get("events", {})
    n_events = int(np.asarray(events["element"]).size) if "element" in events else 0
    attrs = run.get("attrs", {})
    diameter = np.asarray(run.get("particles", {}).get("diameter", np.zeros(0)), dtype=float)
    diameter = diameter[np.isfinite(diameter) & (diameter > 0.0)]
    a = np.asarray(w["a"], dtype=float).reshape(-1, 2)
    b = np.asarray(w["b"], dtype=float).reshape(-1, 2)
    wall_index = np.asarray(w["wall_index"], dtype=np.int64)
    names = [_text(n) for n in np.atleast_1d(w["names"])]
    config = json.loads(_text(attrs["config_json"])) if "config_json" in attrs else {}
    return RunData(
        a=a,
        b=b,
        normal=np.asarray(w["normal"], dtype=float).reshape(-1, 2),
        length=np.asarray(w["length"], dtype=float),
        surface_distance=np.asarray(w["surface_distance"], dtype=float),
        wall_index=wall_index,
        side=np.array([_text(s) for s in np.atleast_1d(w["side"])], dtype=object),
        names=names,
        erosion_kg=np.asarray(el["erosion_kg"], dtype=float),
        depth_m=np.asarray(el["depth_m"], dtype=float),
        impacts=np.asarray(el["impacts"], dtype=np.int64),
        impacts_real=np.asarray(el["impacts_real"], dtype=float),
        trajectories=traj,
        x_range=(float(dom["x"][0]), float(dom["x"][1])),
        y_range=(float(dom["y"][0]), float(dom["y"][1])),
        sides={s: _text(dom.get(s, "?")) for s in ("left", "right", "bottom", "top")},
        case_name=_text(attrs.get("case_name", "")),
        status=_text(attrs.get("status", "")),
        n_events=n_events,
        injected_mass_kg=float(run.get("injection", {}).get("attrs", {}).get(
            "injected_mass_kg", math.nan)),
        particle_diameter=float(np.median(diameter)) if diameter.size else math.nan,
        closed=closed_walls(a, b, wall_index, len(names)),
        paper_case=is_paper_case(config),
    )


def break_periodic_jumps(xy: ArrayLike, width: float, height: float) -> np.ndarray:
    """Insert a NaN row wherever a path jumps by more than half the domain size.

    A particle that leaves through a periodic side re-enters at the opposite one; drawn as a
    plain line its path would cross the whole domain. Matplotlib breaks a line at NaN.

    Parameters
    ----------
    xy : array_like, shape (n, 2)
        Consecutive positions (NaN rows allowed).
    width, height : float
        Domain size in x and y (same unit as ``xy``).

    Returns
    -------
    ndarray, shape (n + number of jumps, 2)
        ``xy`` with a NaN row between the two points of every jump.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) < 2:
        return xy.copy()
    step = np.abs(np.diff(xy, axis=0))
    with np.errstate(invalid="ignore"):
        jump = (step[:, 0] > 0.5 * width) | (step[:, 1] > 0.5 * height)
    where = np.flatnonzero(jump) + 1
    return np.insert(xy, where, np.nan, axis=0)


def erosion_concentration(erosion: ArrayLike, top_fraction: float = TOP_FRACTION
                          ) -> dict[str, float]:
    """How concentrated the erosion is: spot damage (-> 1) against even wear (-> 0).

    Parameters
    ----------
    erosion : array_like
        Erosion per element (any unit), finite and >= 0. Pass all elements to measure the
        concentration over the whole surface, or only the eroded ones (``erosion > 0``) to
        measure it among the damaged elements.
    top_fraction : float
        Share of the elements, in (0, 1], whose part of the total is returned as
        ``'top_share'`` (10 % by default).

    Returns
    -------
    dict
        ``'n'``: number of elements; ``'n_eroded'``: those with erosion > 0;
        ``'top_share'``: fraction of the total carried by the ``top_fraction`` most eroded
        elements, read off the piecewise-linear Lorenz curve so that fractional elements count
        pro rata (uniform erosion gives exactly ``top_fraction``);
        ``'max_over_median'``: the largest value over the median of the eroded elements (the
        median over all elements is 0 as soon as fewer than half are hit);
        ``'gini'``: Gini coefficient, ``sum_ij |x_i - x_j| / (2 n^2 mean)``, 0 for uniform
        erosion and ``1 - 1/n`` when one element carries everything.
        Measures that are undefined (no erosion at all) are NaN.

    Raises
    ------
    ValueError
        If a value is negative or not finite, or ``top_fraction`` is outside (0, 1].
    """
    x = np.asarray(erosion, dtype=float).ravel()
    if not 0.0 < top_fraction <= 1.0:
        raise ValueError(f"top_fraction: {top_fraction!r} must be in (0, 1]")
    if not np.all(np.isfinite(x)):
        raise ValueError("erosion: values must be finite")
    if np.any(x < 0.0):
        raise ValueError(f"erosion: values must be >= 0 (min {x.min()!r})")
    n = x.size
    positive = x[x > 0.0]
    out = {"n": float(n), "n_eroded": float(positive.size), "top_share": math.nan,
           "max_over_median": math.nan, "gini": math.nan}
    total = float(x.sum())
    if n == 0 or total <= 0.0:
        return out
    xs = np.sort(x)
    lorenz = np.concatenate(([0.0], np.cumsum(xs) / total))
    out["top_share"] = float(1.0 - np.interp(1.0 - top_fraction, np.arange(n + 1) / n, lorenz))
    out["max_over_median"] = float(positive.max() / np.median(positive))
    rank = np.arange(1, n + 1)
    out["gini"] = float(2.0 * np.sum(rank * xs) / (n * total) - (n + 1.0) / n)
    return out


# --------------------------------------------------------------------------------------------
# drawing helpers
# --------------------------------------------------------------------------------------------


def wall_vertices(data: RunData) -> list[tuple[np.ndarray, bool]]:
    """Vertices (m) of each wall and whether it is closed.

    A closed wall's vertices are the start points of its segments (the polygon closes
    itself); an open polyline's are the start points and the end of its last segment, so that
    a line through them draws every segment.
    """
    out = []
    for k in range(len(data.names)):
        m = data.wall_index == k
        pts = data.a[m]
        if not data.closed[k] and pts.size:
            pts = np.vstack([pts, data.b[m][-1]])
        out.append((pts, bool(data.closed[k])))
    return out


def is_domain_wall(name: str) -> bool:
    """Whether a wall is one of the domain's sides of kind ``'wall'`` (a duct wall)."""
    return name.startswith(DOMAIN_WALL_PREFIX)


def draw_wall(ax: Axes, points_mm: np.ndarray, closed: bool, facecolor, edgecolor="black",
              linewidth: float = 0.8, zorder: float = 3, **kwargs):
    """Draw one wall: a closed one as a filled polygon, an open one as a line.

    Parameters
    ----------
    ax : Axes
    points_mm : ndarray, shape (n, 2)
        Vertices (mm), from :func:`wall_vertices`.
    closed : bool
        Polygon (filled with ``facecolor``, outlined with ``edgecolor``) or polyline (a line
        of colour ``facecolor``, three times ``linewidth`` wide, through all ``n`` vertices).
    **kwargs
        Passed on to the patch or the line (``alpha``, ``hatch`` for a polygon).

    Returns
    -------
    matplotlib.patches.Polygon or matplotlib.lines.Line2D
    """
    if closed:
        return ax.add_patch(Polygon(points_mm, closed=True, facecolor=facecolor,
                                    edgecolor=edgecolor, linewidth=linewidth, zorder=zorder,
                                    **kwargs))
    kwargs.pop("hatch", None)
    (line,) = ax.plot(points_mm[:, 0], points_mm[:, 1], color=facecolor,
                      linewidth=3.0 * linewidth, solid_capstyle="round",
                      solid_joinstyle="round", zorder=zorder, **kwargs)
    return line


def _family_colour(data: RunData) -> dict[str, str]:
    return {f: _FAMILY_COLOURS[i % len(_FAMILY_COLOURS)] for i, f in enumerate(data.families)}


def _periodic_shifts(data: RunData) -> list[np.ndarray]:
    """Translations (m) of the periodic images of the domain (without the zero shift)."""
    sx = [0.0]
    sy = [0.0]
    if data.sides["left"] == "periodic" or data.sides["right"] == "periodic":
        sx += [-data.width, data.width]
    if data.sides["bottom"] == "periodic" or data.sides["top"] == "periodic":
        sy += [-data.height, data.height]
    return [np.array([dx, dy]) for dx in sx for dy in sy if dx != 0.0 or dy != 0.0]


def _draw_domain(ax: Axes, data: RunData, labels: bool = True) -> Rectangle:
    """Draw the domain sides styled by kind; return the rectangle (for clipping)."""
    (x0, x1), (y0, y1) = (np.array(data.x_range) * MM_PER_M, np.array(data.y_range) * MM_PER_M)
    ends = {"left": ((x0, x0), (y0, y1)), "right": ((x1, x1), (y0, y1)),
            "bottom": ((x0, x1), (y0, y0)), "top": ((x0, x1), (y1, y1))}
    for side, (xs, ys) in ends.items():
        kind = data.sides[side]
        ax.plot(xs, ys, zorder=4, solid_capstyle="butt",
                **SIDE_STYLE.get(kind, _OTHER_SIDE_STYLE))
        if not labels:
            continue
        style = SIDE_STYLE.get(kind, _OTHER_SIDE_STYLE)
        box = {"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": style["color"],
               "alpha": 0.9}
        if side in ("left", "right"):
            ax.text(xs[0], 0.5 * (y0 + y1), f"{side}: {kind}", rotation=90, ha="center",
                    va="center", fontsize=8, color=style["color"], bbox=box, zorder=6)
        else:
            ax.text(x0 + 0.85 * (x1 - x0), ys[0], f"{side}: {kind}", ha="center", va="center",
                    fontsize=8, color=style["color"], bbox=box, zorder=6)
    rect = Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="none")
    ax.add_patch(rect)
    return rect


def _set_limits(ax: Axes, data: RunData, margin: float = 0.06) -> None:
    """Axis limits: the domain and every primary wall, with a margin."""
    pts = np.concatenate([data.a, data.b,
                          [[data.x_range[0], data.y_range[0]],
                           [data.x_range[1], data.y_range[1]]]]) * MM_PER_M
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = margin * (hi - lo).max()
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


# --------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------


def plot_domain(data: RunData, path: PathLike) -> Path:
    """Domain sides by kind, walls (and periodic images), sample trajectories (Fig. 5a).

    Closed walls are filled, open polylines drawn as lines; the domain's own sides of kind
    ``'wall'`` are drawn as sides. The title is the paper's for its cascade
    (:attr:`RunData.paper_case`), else neutral with the case's name.

    Parameters
    ----------
    data : RunData
        From :func:`load_run`.
    path : path-like
        PNG file to write.

    Returns
    -------
    Path
    """
    fig, ax = plt.subplots(figsize=(8.0, 7.0))
    rect = _draw_domain(ax, data)
    colours = _family_colour(data)
    shown: dict[str, bool] = {}
    for k, (name, (poly, closed)) in enumerate(zip(data.names, wall_vertices(data),
                                                     strict=True)):
        if len(poly) < 2 or is_domain_wall(name):
            continue
        colour = colours[family_of(name)]
        shown.setdefault(family_of(name), closed)
        poly_mm = poly * MM_PER_M
        draw_wall(ax, poly_mm, closed, colour)
        for shift in _periodic_shifts(data):
            ghost = draw_wall(ax, poly_mm + shift * MM_PER_M, closed, colour, linewidth=0.5,
                              alpha=0.35, hatch="///")
            ghost.set_clip_path(rect)
        centre = poly_mm.mean(axis=0)
        ax.annotate(name, centre, xytext=(0, -12 if k % 2 else 12),
                    textcoords="offset points", ha="center", va="center", fontsize=7,
                    zorder=7, bbox={"boxstyle": "round,pad=0.15", "facecolor": "white",
                                    "edgecolor": "none", "alpha": 0.75})
    traj = data.trajectories
    cmap = plt.get_cmap("tab10")
    n_drawn = 0
    for j in range(traj.shape[1]):
        path_mm = break_periodic_jumps(traj[:, j, :], data.width, data.height) * MM_PER_M
        if not np.any(np.isfinite(path_mm[:, 0])):
            continue
        ax.plot(path_mm[:, 0], path_mm[:, 1], color=cmap(j % 10), linewidth=0.7, alpha=0.8,
                zorder=2)
        n_drawn += 1
    _set_limits(ax, data, margin=0.08)
    handles = [Patch(facecolor=colours[f], edgecolor="black", label=f) if closed
               else Line2D([], [], color=colours[f], linewidth=2.4, label=f)
               for f, closed in shown.items()]
    if _periodic_shifts(data):
        handles.append(Patch(facecolor="0.8", edgecolor="black", hatch="///", alpha=0.5,
                             label="periodic image"))
    handles.append(Line2D([], [], color="0.3", linewidth=0.7,
                          label=f"sample trajectories ({n_drawn})"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
              frameon=False)
    if data.paper_case:
        ax.set_title(f"Fig. 5a: domain of the {data.case_name} case")
    else:
        ax.set_title(f"Domain of the {data.case_name or 'run'} case")
    return _save(fig, Path(path))


def plot_erosion_map(data: RunData, path: PathLike) -> Path:
    """Each wall element coloured by its eroded mass (mg, log scale; zero: grey) (Fig. 5b).

    The view is cropped to the walls. Each element is drawn as a thick line moved outward
    along its normal by about half the line width, so that the suction and pressure sides of
    a thin blade stay apart; a closed wall is filled light grey underneath. The colour map
    (:data:`EROSION_CMAP`) has no black, the colour of the domain's wall sides.

    Parameters
    ----------
    data : RunData
        From :func:`load_run`.
    path : path-like
        PNG file to write.

    Returns
    -------
    Path
    """
    pts = np.concatenate([data.a, data.b]) * MM_PER_M
    if pts.size == 0:
        pts = np.array([[data.x_range[0], data.y_range[0]],
                        [data.x_range[1], data.y_range[1]]]) * MM_PER_M
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float((hi - lo).max())
    pad = 0.06 * span
    lo, hi = lo - pad, hi + pad
    aspect = (hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-12)
    fig_w = 7.5
    fig, ax = plt.subplots(figsize=(fig_w, min(max(0.8 * fig_w * aspect, 4.0), 11.0)))
    _draw_domain(ax, data, labels=False)
    for poly, closed in wall_vertices(data):
        if closed:
            draw_wall(ax, poly * MM_PER_M, True, "0.9", edgecolor="0.6", linewidth=0.3,
                      zorder=2)
    offset = 0.003 * span  # mm, about half of the line width at this figure size
    seg = (np.stack([data.a, data.b], axis=1) * MM_PER_M
           + offset * data.normal[:, None, :])
    ero_mg = data.erosion_kg * MG_PER_KG
    hit = ero_mg > 0.0
    ax.add_collection(LineCollection(seg[~hit], colors=_ZERO_COLOUR, linewidths=2.5,
                                     zorder=3, capstyle="butt"))
    mappable = None
    if np.any(hit):
        vmin, vmax = float(ero_mg[hit].min()), float(ero_mg[hit].max())
        if vmax <= vmin:
            vmin, vmax = vmin / 2.0, vmax * 2.0
        order = np.argsort(ero_mg[hit])  # most eroded drawn last, on top
        lc = LineCollection(seg[hit][order], cmap=EROSION_CMAP,
                            norm=LogNorm(vmin=vmin, vmax=vmax), linewidths=2.5, zorder=4,
                            capstyle="butt")
        lc.set_array(ero_mg[hit][order])
        mappable = ax.add_collection(lc)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if mappable is not None:
        cbar = fig.colorbar(mappable, ax=ax, shrink=0.85, pad=0.03)
        cbar.set_label("erosion (mg)")
    handles = [Line2D([], [], color=_ZERO_COLOUR, linewidth=2.5, label="no erosion")]
    (x0, x1), (y0, y1) = (np.array(data.x_range) * MM_PER_M, np.array(data.y_range) * MM_PER_M)
    seen = {"left": lo[0] <= x0 <= hi[0], "right": lo[0] <= x1 <= hi[0],
            "bottom": lo[1] <= y0 <= hi[1], "top": lo[1] <= y1 <= hi[1]}
    kinds = dict.fromkeys(k for side, k in data.sides.items() if seen[side])
    handles += [Line2D([], [], label=f"domain side: {k}", **SIDE_STYLE.get(k, _OTHER_SIDE_STYLE))
                for k in kinds]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2,
              fontsize=8, frameon=False)
    total_mg = float(ero_mg.sum())
    head = ("Fig. 5b: erosion per wall element" if data.paper_case
            else f"Erosion per wall element, {data.case_name or 'run'} case")
    ax.set_title(f"{head}\n"
                 f"total {total_mg:.3g} mg from {data.n_events} parcel impacts "
                 f"({float(data.impacts_real.sum()):.3g} real-particle impacts)\n"
                 f"{int(hit.sum())} of {hit.size} elements eroded", fontsize=10)
    return _save(fig, Path(path))


def surface_profile(surface_distance: ArrayLike, length: ArrayLike, depth: ArrayLike,
                    edges: ArrayLike) -> np.ndarray:
    """Erosion depth averaged over surface-distance bins, weighted by the length of overlap.

    Element ``j`` covers ``[s_j - L_j / 2, s_j + L_j / 2]`` of its side; the value of bin ``i``
    is ``sum_j o_ij depth_j / sum_j o_ij`` with ``o_ij`` the length of overlap of element ``j``
    and bin ``i``, i.e. the eroded volume in the bin over the bin's surface. Eroded volume is
    conserved: ``sum_i value_i (edge_{i+1} - edge_i)`` equals ``sum_j depth_j L_j`` when the
    bins cover the elements.

    Parameters
    ----------
    surface_distance, length, depth : array_like, shape (n,)
        Midpoint surface distance (m), length (m) and erosion depth (any unit) per element.
    edges : array_like, shape (m + 1,)
        Increasing bin edges (m).

    Returns
    -------
    ndarray, shape (m,)
        Mean depth per bin (unit of ``depth``); NaN for a bin that no element overlaps.
    """
    s = np.asarray(surface_distance, dtype=float).ravel()
    half = 0.5 * np.asarray(length, dtype=float).ravel()
    d = np.asarray(depth, dtype=float).ravel()
    e = np.asarray(edges, dtype=float).ravel()
    if e.size < 2 or np.any(np.diff(e) <= 0.0):
        raise ValueError("edges: need at least two strictly increasing values")
    lo = np.maximum((s - half)[:, None], e[None, :-1])
    hi = np.minimum((s + half)[:, None], e[None, 1:])
    overlap = np.clip(hi - lo, 0.0, None)
    covered = overlap.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(covered > 0.0, (overlap * d[:, None]).sum(axis=0) / covered, np.nan)


def _profile_bin_width(data: RunData) -> float:
    """Bin width along the surface (m): half the particle diameter (about the contact patch).

    Without a particle diameter, 2 % of the longest blade side.
    """
    if math.isfinite(data.particle_diameter) and data.particle_diameter > 0.0:
        return 0.5 * data.particle_diameter
    top = data.surface_distance + 0.5 * data.length
    return 0.02 * float(top.max()) if top.size else 1.0e-5


def _side_rows(data: RunData, family: str, side: str | None
               ) -> list[tuple[str, np.ndarray]]:
    """Element indices of ``side`` (``None``: every element) for each row (wall) of
    ``family``, in order of surface distance (LE first on an airfoil)."""
    rows = []
    for k, name in enumerate(data.names):
        if family_of(name) != family:
            continue
        on = data.wall_index == k
        if side is not None:
            on &= data.side == side
        m = np.flatnonzero(on)
        if m.size:
            rows.append((name, m[np.argsort(data.surface_distance[m], kind="stable")]))
    return rows


def is_airfoil_family(data: RunData, family: str) -> bool:
    """Whether the walls of ``family`` are airfoils: elements labelled suction or pressure
    side, whose surface distance runs from the leading edge."""
    on = data.element_family == family
    return bool(np.any(np.isin(data.side[on], [side for side, _c in _SURFACE_SIDES])))


def _draw_rows(ax: Axes, data: RunData, rows: list[tuple[str, np.ndarray]], width: float,
               sign: float, colour: str, label: str, unit: str
               ) -> tuple[int, tuple[float, int] | None]:
    """Binned depth profile of each row (thin, when there are several) and their mean (bold).

    Returns the number of rows and ``(depth, element)`` of the deepest element."""
    if not rows:
        return 0, None
    end = max(float(np.max(data.surface_distance[m] + 0.5 * data.length[m]))
              for _n, m in rows)
    edges = np.arange(0.0, end + width, width)
    if edges.size < 2:
        edges = np.array([0.0, end])
    profiles = []
    peak: tuple[float, int] | None = None
    for i, (_name, m) in enumerate(rows):
        prof = surface_profile(data.surface_distance[m], data.length[m], data.depth_m[m], edges)
        profiles.append(prof)
        if len(rows) > 1:
            x, y = _signed_stairs(edges, prof, sign)
            ax.stairs(y * UM_PER_M, x * MM_PER_M, color=colour, linewidth=0.6, alpha=0.5,
                      baseline=None, label=f"{label}, each {unit}" if i == 0 else None)
        j = m[int(np.argmax(data.depth_m[m]))]
        if peak is None or data.depth_m[j] > peak[0]:
            peak = (float(data.depth_m[j]), int(j))
    with warnings.catch_warnings():  # bins that no row covers: NaN, no warning
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(np.vstack(profiles), axis=0)
    x, y = _signed_stairs(edges, mean, sign)
    ax.stairs(y * UM_PER_M, x * MM_PER_M, color=colour, linewidth=2.0, baseline=None,
              label=f"{label}, mean of {len(rows)} {unit}s" if len(rows) > 1 else label)
    return len(rows), peak


def plot_along_surface(data: RunData, path: PathLike, bin_width: float | None = None) -> Path:
    """Erosion depth (um) along every wall, one panel per wall family.

    On an airfoil (elements labelled suction and pressure side) the depth is drawn against
    the distance from the leading edge (LE): the suction side at positive and the pressure
    side at negative distance, so that the LE is at 0 and the trailing edge at either end;
    the TE base elements are left out (they are on neither side). On any other wall (an open
    polyline, a closed polygon without sides, a duct wall of the domain) it is drawn against
    the arc length from the wall's first point. The depth is averaged over bins of
    ``bin_width`` along the surface (:func:`surface_profile`): elements are much shorter at
    the LE and TE than at mid-chord, and a few impacts on a sub-micron element there would
    otherwise show as spikes of depth. Each row of a repeated wall (``name[0]``,
    ``name[1]``, ...) is a thin line and the mean over the rows a bold one; the largest
    per-element depth is given in the panel.

    Parameters
    ----------
    data : RunData
        From :func:`load_run`.
    path : path-like
        PNG file to write.
    bin_width : float, optional
        Bin width along the surface (m); default half the particle diameter.

    Returns
    -------
    Path
    """
    width = bin_width if bin_width is not None else _profile_bin_width(data)
    families = data.families or [""]
    unit = "row" if data.paper_case else "copy"
    fig, axes = plt.subplots(len(families), 1, figsize=(9.0, 3.6 * len(families) + 0.6),
                             squeeze=False)
    for ax, family in zip(axes[:, 0], families, strict=True):
        airfoil = is_airfoil_family(data, family)
        n_rows = 0
        peak: tuple[float, int] | None = None
        if airfoil:
            for side, colour in _SURFACE_SIDES:
                sign = 1.0 if side == "suction" else -1.0
                n, top = _draw_rows(ax, data, _side_rows(data, family, side), width, sign,
                                    colour, side, unit)
                n_rows = max(n_rows, n)
                if top is not None and (peak is None or top[0] > peak[0]):
                    peak = top
            ax.axvline(0.0, color="0.4", linewidth=0.8, linestyle=":")
            ax.text(0.0, 0.97, "LE", transform=ax.get_xaxis_transform(), ha="center",
                    va="top", fontsize=8, color="0.3",
                    bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0})
            ax.set_xlabel("distance from the LE along the surface (mm): "
                          "pressure side < 0 < suction side")
        else:
            rows = _side_rows(data, family, None)
            n_rows, peak = _draw_rows(ax, data, rows, width, 1.0, "tab:purple",
                                      "erosion depth", unit)
            start = data.a[rows[0][1][0]] * MM_PER_M if rows else np.zeros(2)
            ax.set_xlabel("distance along the wall (mm), from its first point at "
                          f"({start[0]:.4g}, {start[1]:.4g}) mm")
        fam_el = data.element_family == family
        ero_mg = float(data.erosion_kg[fam_el].sum() * MG_PER_KG)
        if peak is not None and peak[0] > 0.0:
            j = peak[1]
            where = data.names[data.wall_index[j]] + (f" {data.side[j]}" if airfoil else "")
            ax.text(0.99, 0.97, f"largest per-element depth {peak[0] * UM_PER_M:.3g} um\n"
                    f"({where}, s = {data.surface_distance[j] * MM_PER_M:.4f} mm, "
                    f"element {data.length[j] * UM_PER_M:.2f} um long)",
                    transform=ax.transAxes, ha="right", va="top", fontsize=7,
                    bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.9})
        if data.paper_case:
            head = f"{family}: {n_rows} rows"
        else:
            head = family + (f": {n_rows} copies" if n_rows > 1 else "")
        ax.set_title(f"{head}, {int(data.impacts[fam_el].sum())} parcel impacts, "
                     f"{ero_mg:.3g} mg eroded", fontsize=10)
        ax.set_ylabel("erosion depth (um)")
        ax.set_ylim(bottom=0.0)
        ax.margins(y=0.25)
        ax.set_ylim(bottom=0.0)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3), useMathText=True)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="upper left", ncol=2)
    if data.paper_case:
        fig.suptitle("Erosion depth along the blade surfaces, averaged over "
                     f"{width * MM_PER_M:.3g} mm of surface\n(thin: each row of the cascade, "
                     "bold: mean over the rows; TE base not shown)", fontsize=10)
    else:
        fig.suptitle(f"Erosion depth along the walls of the {data.case_name or 'run'} case, "
                     f"averaged over {width * MM_PER_M:.3g} mm of surface", fontsize=10)
    fig.tight_layout()
    return _save(fig, Path(path))


def _signed_stairs(edges: np.ndarray, values: np.ndarray, sign: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Edges and values of a profile mirrored to negative distance when ``sign < 0``."""
    if sign >= 0.0:
        return edges, values
    return -edges[::-1], values[::-1]


def plot_histogram(data: RunData, path: PathLike, n_bins: int = 30) -> Path:
    """Histogram of the eroded mass per element, stacked by blade family, log-spaced bins.

    Only elements with erosion > 0 are binned; the annotation gives the measures of
    :func:`erosion_concentration` among the eroded elements and over all elements.

    Parameters
    ----------
    data : RunData
        From :func:`load_run`.
    path : path-like
        PNG file to write.
    n_bins : int
        Number of bins.

    Returns
    -------
    Path
    """
    ero_mg = data.erosion_kg * MG_PER_KG
    hit = ero_mg > 0.0
    fig, ax = plt.subplots(figsize=(8.0, 5.0))
    if np.any(hit):
        lo, hi = float(ero_mg[hit].min()), float(ero_mg[hit].max())
        if hi <= lo:
            lo, hi = lo / 2.0, hi * 2.0
        bins = np.geomspace(lo, hi, n_bins + 1)
        fam = data.element_family
        colours = _family_colour(data)
        stack = [(f, ero_mg[hit & (fam == f)]) for f in data.families]
        stack = [(f, v) for f, v in stack if v.size]
        ax.hist([v for _f, v in stack], bins=bins, stacked=True, edgecolor="black",
                linewidth=0.4, color=[colours[f] for f, _v in stack],
                label=[f"{f} ({v.size} elements)" for f, v in stack])
        median = float(np.median(ero_mg[hit]))
        ax.axvline(median, color="black", linestyle="--", linewidth=1.0,
                   label=f"median {median:.2g} mg")
        ax.axvline(hi, color="black", linestyle=":", linewidth=1.0, label=f"max {hi:.2g} mg")
        ax.set_xscale("log")
        among = erosion_concentration(ero_mg[hit])
        overall = erosion_concentration(ero_mg)
        text = "\n".join([
            f"eroded elements: {int(hit.sum())} of {hit.size} "
            f"({100.0 * hit.mean():.0f} %)",
            f"top 10 % of eroded elements carry {100.0 * among['top_share']:.0f} % "
            "of the erosion",
            f"top 10 % of all elements carry {100.0 * overall['top_share']:.0f} %",
            f"max / median (eroded) = {among['max_over_median']:.3g}",
            f"Gini: {among['gini']:.2f} among eroded, {overall['gini']:.2f} over all "
            "elements",
            "(even wear: Gini 0, top 10 % carry 10 %)",
        ])
        ax.text(0.98, 0.97, text, transform=ax.transAxes, ha="right", va="top", fontsize=8,
                bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.9})
        ax.legend(fontsize=8, loc="upper left")
        ax.set_ylim(0.0, 1.6 * ax.get_ylim()[1])
    else:
        ax.text(0.5, 0.5, "no element eroded", transform=ax.transAxes, ha="center",
                va="center")
    ax.set_xlabel("erosion per element (mg)")
    ax.set_ylabel("number of elements")
    ax.set_title("Distribution of the erosion over the wall elements "
                 f"(total {float(ero_mg.sum()):.3g} mg)", fontsize=10)
    ax.grid(True, alpha=0.3)
    return _save(fig, Path(path))


def plot_all(h5_path: PathLike, out_dir: PathLike) -> dict[str, Path]:
    """Write every figure of a run into ``out_dir``.

    Parameters
    ----------
    h5_path : path-like
        Run file (``run.h5``).
    out_dir : path-like
        Folder for the PNG files (created if missing).

    Returns
    -------
    dict
        Short name -> PNG path (:func:`figure_files`): ``'fig5a_domain'``,
        ``'fig5b_erosion'`` for the paper's cascade, ``'domain'``, ``'erosion_map'`` for any
        other case, and ``'erosion_along_surface'``, ``'erosion_histogram'``.
    """
    data = load_run(h5_path)
    out = Path(out_dir)
    writers = {"fig5a_domain": plot_domain, "fig5b_erosion": plot_erosion_map,
               "domain": plot_domain, "erosion_map": plot_erosion_map,
               "erosion_along_surface": plot_along_surface,
               "erosion_histogram": plot_histogram}
    return {key: writers[key](data, out / name)
            for key, name in figure_files(data.paper_case).items()}
