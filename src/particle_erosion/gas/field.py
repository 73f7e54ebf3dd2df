"""Carrier-gas fields seen by the particles: the gas velocity and volume fraction at a point.

The ensemble engine (:mod:`particle_erosion.simulation`) asks its *carrier* once per time step
for the gas at each particle's position, ``sample(x) -> (u, eps_f)``, and keeps that value
frozen over the step (first order in the gas gradient along a step, see ``docs/ensemble.md``).

* :class:`UniformCarrier`: one velocity everywhere (stagnant air, a uniform stream);
* :class:`GridCarrier`: the velocity on the staggered (MAC) grid of
  :mod:`particle_erosion.gas.grid` (``u`` on x-faces, ``v`` on y-faces, ``eps_f`` at the
  centres), interpolated bilinearly; periodic directions wrap. A point outside the grid's
  rectangle (on a non-periodic direction) gets NaN, which the engine flags as an error for
  that particle: the field is not extrapolated.

A carrier decides how the engine samples it: one whose ``kernel_fields()`` gives its grid
arrays (:class:`KernelFields`) is sampled inside the compiled steps (whole steps in one call),
any other carrier in Python at the start of each step (:func:`kernel_fields`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from particle_erosion.engine import layout as lay
from particle_erosion.errors import InputError
from particle_erosion.gas.grid import StaggeredGrid


@dataclass(frozen=True)
class KernelFields:
    """A gas field as the compiled steps sample it (``engine.gas_sample.sample_grid``, bilinear
    on a staggered grid): the grid's parameters (``engine.layout.GRID_*``: origin, spacing,
    cells, periodic directions, far corner, in m) and its arrays ``u`` (nx + 1, ny), ``v``
    (nx, ny + 1) in m/s and ``eps_f`` (nx, ny)."""

    params: np.ndarray
    u: np.ndarray
    v: np.ndarray
    eps_f: np.ndarray


class Carrier(Protocol):
    """What the ensemble engine needs of a gas field."""

    uniform: bool
    """True when ``sample`` is the same everywhere (the engine may then skip sampling)."""

    def sample(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gas velocity ``u`` (m, 2) in m/s and volume fraction ``eps_f`` (m,) at points
        ``x`` (m, 2) in m; NaN where the field is not defined."""
        ...

    def max_speed(self) -> float:
        """An upper bound of the gas speed anywhere in the field (m/s), for the time step."""
        ...

    def kernel_fields(self) -> KernelFields | None:
        """The field's grid arrays for the compiled steps, whose sampler must give what
        ``sample`` gives; None (or no such method) to be sampled in Python each step."""
        ...


def kernel_fields(carrier) -> KernelFields | None:
    """``carrier.kernel_fields()``, or None for a carrier without that method: the engine
    then samples it with ``sample`` at the start of each step."""
    method = getattr(carrier, "kernel_fields", None)
    return method() if method is not None else None


@dataclass(frozen=True)
class UniformCarrier:
    """The same gas velocity (m/s) and volume fraction everywhere."""

    velocity: tuple[float, float] = (0.0, 0.0)
    eps_f: float = 1.0
    uniform: bool = field(default=True, init=False)

    def sample(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``velocity`` and ``eps_f`` at every point ``x`` (m, 2)."""
        m = np.asarray(x).shape[0]
        u = np.empty((m, 2))
        u[:, 0], u[:, 1] = self.velocity
        return u, np.full(m, float(self.eps_f))

    def max_speed(self) -> float:
        return float(np.hypot(*self.velocity))

    def kernel_fields(self) -> None:
        """None: a uniform gas is sampled once, not on a grid."""
        return None


_SAMPLE_POINTS: list = []
"""The compiled loop of :meth:`GridCarrier.sample` (made on its first call)."""


def _sample_points():
    """``out[k] = engine.gas_sample.sample_grid(x[k], ...)`` over points, compiled on first use: the
    engine's one bilinear sampler of a staggered grid, the one its fused steps call."""
    if not _SAMPLE_POINTS:
        from numba import njit

        from particle_erosion.engine.kernels import sample_grid

        def sample_points(x, gp, u, v, eps_f, out):
            for k in range(x.shape[0]):
                out[k, 0], out[k, 1], out[k, 2] = sample_grid(x[k, 0], x[k, 1], gp, u, v,
                                                              eps_f)

        _SAMPLE_POINTS.append(njit(error_model="numpy")(sample_points))
    return _SAMPLE_POINTS[0]


@dataclass
class GridCarrier:
    """A gas field on a :class:`~particle_erosion.gas.grid.StaggeredGrid`, bilinear.

    Attributes
    ----------
    grid : StaggeredGrid
    u : ndarray (nx + 1, ny)
        x-velocity on the x-faces (m/s).
    v : ndarray (nx, ny + 1)
        y-velocity on the y-faces (m/s).
    eps_f : ndarray (nx, ny), optional
        Gas volume fraction at the cell centres; default 1.
    periodic : (bool, bool)
        Whether x and y wrap (a cascade's pitch); a point outside the rectangle along a
        non-periodic direction samples as NaN.
    """

    grid: StaggeredGrid
    u: np.ndarray
    v: np.ndarray
    eps_f: np.ndarray | None = None
    periodic: tuple[bool, bool] = (False, False)
    uniform: bool = field(default=False, init=False)

    def __post_init__(self) -> None:
        g = self.grid
        self.u = np.ascontiguousarray(self.u, dtype=float)
        self.v = np.ascontiguousarray(self.v, dtype=float)
        if self.u.shape != g.u_shape:
            raise InputError("carrier.u", f"shape {self.u.shape}", f"shape {g.u_shape}")
        if self.v.shape != g.v_shape:
            raise InputError("carrier.v", f"shape {self.v.shape}", f"shape {g.v_shape}")
        if self.eps_f is None:
            self.eps_f = np.ones(g.shape)
        self.eps_f = np.ascontiguousarray(self.eps_f, dtype=float)
        if self.eps_f.shape != g.shape:
            raise InputError("carrier.eps_f", f"shape {self.eps_f.shape}", f"shape {g.shape}")
        for name in ("u", "v", "eps_f"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise InputError(f"carrier.{name}", "non-finite values", "finite values")
        self.periodic = (bool(self.periodic[0]), bool(self.periodic[1]))

    def sample(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bilinear ``u``, ``v`` and ``eps_f`` at points ``x`` (m, 2); NaN outside. The
        kernels' sampler (``engine.gas_sample.sample_grid``) point by point: the engine's two ways
        of stepping sample the gas with the same function.

        The nodes of each array sit at ``origin + (k + offset) step`` (offset 0 for faces,
        0.5 for centres). Periodic: the index wraps modulo the cells (a face array's last node
        duplicates its first). Not periodic: between the rectangle's edge and the first or
        last node (half a cell, for centre-located values) the value is held constant."""
        x = np.ascontiguousarray(np.atleast_2d(np.asarray(x, dtype=float)))
        kf = self.kernel_fields()
        out = np.empty((x.shape[0], 3))
        _sample_points()(x, kf.params, kf.u, kf.v, kf.eps_f, out)
        return out[:, :2].copy(), out[:, 2].copy()

    def max_speed(self) -> float:
        """``sqrt(max u^2 + max v^2)``: bilinear values never exceed the nodes' extremes."""
        return float(np.hypot(np.abs(self.u).max(), np.abs(self.v).max()))

    def kernel_fields(self) -> KernelFields:
        """The grid and its arrays, as the compiled sampler reads them (:meth:`sample`)."""
        g = self.grid
        gp = np.zeros(lay.GRID_PARAMS)
        gp[lay.GRID_X0], gp[lay.GRID_Y0], gp[lay.GRID_DX], gp[lay.GRID_DY] = g.x0, g.y0, g.dx, g.dy
        gp[lay.GRID_NX], gp[lay.GRID_NY] = g.nx, g.ny
        gp[lay.GRID_PERIODIC_X] = float(self.periodic[0])
        gp[lay.GRID_PERIODIC_Y] = float(self.periodic[1])
        gp[lay.GRID_X1], gp[lay.GRID_Y1] = g.x0 + g.lx, g.y0 + g.ly
        return KernelFields(gp, self.u, self.v, self.eps_f)


def carrier_from_config(gas_cfg) -> UniformCarrier:
    """The uniform carrier of a case's ``[gas]`` table (zero velocity in vacuum)."""
    if gas_cfg.model == "vacuum":
        return UniformCarrier((0.0, 0.0))
    return UniformCarrier((float(gas_cfg.velocity[0]), float(gas_cfg.velocity[1])))
