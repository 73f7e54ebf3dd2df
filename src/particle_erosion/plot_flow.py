"""Figure of a run's gas flow: speed, streamlines, walls and sample particle paths.

Reads the ``/flow`` group of ``run.h5`` (see :mod:`particle_erosion.io.hdf5`); the staggered
velocities are averaged to cell centres for the colour map and the streamlines.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from particle_erosion.gas.grid import centre_velocity  # noqa: E402
from particle_erosion.io.hdf5 import read_flow_group  # noqa: E402
from particle_erosion.plot_run import (  # noqa: E402
    MM_PER_M,
    _draw_domain,
    _periodic_shifts,
    _save,
    _set_limits,
    break_periodic_jumps,
    draw_wall,
    is_domain_wall,
    load_run,
    wall_vertices,
)

FLOW_FIGURE = "flow_streamlines.png"
"""File name of the flow figure in a run's output folder."""

STREAMLINE_DENSITY = 1.4
"""``density`` of :func:`matplotlib.pyplot.streamplot` (streamlines per axis span, about)."""


def plot_flow(h5_path: PathLike, path: PathLike) -> Path:
    """Gas speed (colour), streamlines, walls and the run's sample particle paths.

    Closed walls are filled grey, open polylines drawn as grey lines (see
    :func:`~particle_erosion.plot_run.draw_wall`).

    Parameters
    ----------
    h5_path : path-like
        Run file with a ``/flow`` group.
    path : path-like
        PNG file to write.

    Returns
    -------
    Path
    """
    data = load_run(h5_path)
    with h5py.File(h5_path, "r") as f:
        grid, fields, attrs = read_flow_group(f)
    uc, vc = centre_velocity(fields["u"], fields["v"])
    speed = np.hypot(uc, vc)
    solid = fields.get("solid_fraction")
    if solid is not None:
        speed = np.where(solid >= 0.5, np.nan, speed)
    fig, ax = plt.subplots(figsize=(8.5, 7.0))
    xe, ye = grid.xf * MM_PER_M, grid.yf * MM_PER_M
    mesh = ax.pcolormesh(xe, ye, speed.T, cmap="viridis", shading="flat", zorder=1)
    fig.colorbar(mesh, ax=ax, label="gas speed (m/s)", shrink=0.8)
    ax.streamplot(grid.xc * MM_PER_M, grid.yc * MM_PER_M, uc.T, vc.T, color="white",
                  linewidth=0.6, density=STREAMLINE_DENSITY, arrowsize=0.7, zorder=2)
    rect = _draw_domain(ax, data, labels=False)
    for name, (poly, closed) in zip(data.names, wall_vertices(data), strict=True):
        if len(poly) < 2 or is_domain_wall(name):
            continue
        draw_wall(ax, poly * MM_PER_M, closed, "0.75")
        for shift in _periodic_shifts(data):
            ghost = draw_wall(ax, (poly + shift) * MM_PER_M, closed, "0.75", linewidth=0.5)
            ghost.set_clip_path(rect)
    traj = data.trajectories
    for j in range(traj.shape[1]):
        p = break_periodic_jumps(traj[:, j, :], data.width, data.height) * MM_PER_M
        ax.plot(p[:, 0], p[:, 1], color="tab:red", linewidth=0.7, alpha=0.85, zorder=4)
    _set_limits(ax, data, margin=0.02)
    d_um = data.particle_diameter * 1e6
    ax.legend(handles=[Line2D([], [], color="white", linewidth=0.8, label="gas streamlines"),
                       Line2D([], [], color="tab:red", linewidth=0.8,
                              label=f"particle paths ({d_um:.3g} um)")],
              loc="upper left", fontsize=8, facecolor="0.3", labelcolor="white")
    inlet = attrs.get("inlet_velocity")
    title = f"Gas flow of the {data.case_name or 'run'} case"
    if inlet is not None:
        title += f" (inlet {np.atleast_1d(inlet)[0]:.4g} m/s)"
    ax.set_title(title, fontsize=10)
    return _save(fig, Path(path))
