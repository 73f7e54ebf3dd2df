"""Two-way coupling of the particles and the gas (Eqs. 2, 4, 9-11).

One coupling step, :meth:`Coupling.step`, takes the parcels (positions, velocities, diameters,
masses, number weights) and the gas fields on the staggered grid and returns

(a) the gas velocity and volume fraction at each parcel (bilinear interpolation,
    :mod:`particle_erosion.gas.interpolate`);
(b) each parcel's drag relaxation rate for the chosen law (:mod:`particle_erosion.gas.drag`),
    the drag force per particle ``m rate (u - v)`` and the resolved-stress force
    ``V_p div(tau)`` of Eq. (10) (``tau`` of Eq. 8: pressure and viscous stress);
(c) for the gas, the filtered volume fraction ``eps_f`` at centres (Eq. 4) and ``F_inter``
    (Eq. 11) on the ``u`` and ``v`` faces (:mod:`particle_erosion.gas.filter`).

Sign convention (the paper's): ``F_inter = sum_p g(|x - x_p|) w_p f_p^inter`` is the density of
the force *on the particles*; the gas momentum equation (Eq. 7) gets ``-F_inter``. So
``sum(F_inter dV) = sum_p w_p f_p^inter`` exactly and the gas receives minus that.

A 2D domain stands for a slab of depth ``span`` (m): a parcel of weight ``w`` stands for ``w``
real spherical particles in that slab, and a cell's volume is ``dx dy span``.

Modes (:class:`CouplingMode`): ``one-way`` (the gas moves the particles, the particles do not
act on the gas: ``eps_f = 1``, ``F_inter = 0``), ``two-way`` (both), ``frozen`` (a stored flow
moves the particles and is not advanced; no feedback).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from particle_erosion.engine.flight import free_flight
from particle_erosion.errors import InputError, require_choice, require_positive
from particle_erosion.gas.drag import DRAG_LAWS, drag_rate, stokes_relaxation_time
from particle_erosion.gas.filter import DiffusionFilter, centres_to_faces
from particle_erosion.gas.grid import StaggeredGrid
from particle_erosion.gas.interpolate import (
    interpolate_centres,
    interpolate_u,
    interpolate_v,
    interpolate_velocity,
)

Periodic = tuple[bool, bool]

EPS_F_FLOOR = 0.4
"""Smallest gas volume fraction the coupling accepts by default (-): below it the particles
pack (random close packing of spheres leaves ``eps_f ~ 0.36``), which a dilute-flow erosion
model does not describe, and the drag closures leave their fitted range (Tenneti et al. 2011:
``phi <= 0.5``)."""


class CouplingMode(StrEnum):
    """How the particles and the gas act on each other."""

    ONE_WAY = "one-way"
    TWO_WAY = "two-way"
    FROZEN = "frozen"

    @property
    def feeds_back(self) -> bool:
        """Whether the particles' volume and force go to the gas."""
        return self is CouplingMode.TWO_WAY

    @property
    def advances_gas(self) -> bool:
        """Whether the gas solver steps the flow (not in ``frozen``)."""
        return self is not CouplingMode.FROZEN


def parse_mode(value: str | CouplingMode, field_name: str = "coupling.mode") -> CouplingMode:
    """The :class:`CouplingMode` named ``value``, else :class:`InputError`."""
    if isinstance(value, CouplingMode):
        return value
    require_choice(field_name, value, [m.value for m in CouplingMode])
    return CouplingMode(value)


@dataclass(frozen=True)
class CouplingSettings:
    """Options of the coupling.

    Attributes
    ----------
    mode : str
        ``one-way``, ``two-way`` or ``frozen``.
    drag_law : str
        A key of :data:`~particle_erosion.gas.drag.DRAG_LAWS`.
    filter_width : float or None
        Kernel full width at half maximum (m); None: 3 cells (``max(dx, dy)``).
    filter_substeps : int or None
        Backward-Euler steps of the diffusion filter; None: automatic
        (:data:`~particle_erosion.gas.filter.MAX_STEP_DIFFUSION_NUMBER`).
    resolved_stress : bool
        Include ``V_p div(tau)`` of Eq. (10) (pressure gradient and viscous stress).
    eps_f_floor : float
        Smallest allowed gas volume fraction (:data:`EPS_F_FLOOR`).
    span : float
        Depth (m) of the slab a 2D domain stands for.
    """

    mode: str = "two-way"
    drag_law: str = "schiller-naumann"
    filter_width: float | None = None
    filter_substeps: int | None = None
    resolved_stress: bool = True
    eps_f_floor: float = EPS_F_FLOOR
    span: float = 1.0

    def __post_init__(self) -> None:
        parse_mode(self.mode)
        require_choice("coupling.drag_law", self.drag_law, sorted(DRAG_LAWS))
        require_positive("coupling.span", self.span, "m")
        if not (0.0 < self.eps_f_floor < 1.0):
            raise InputError("coupling.eps_f_floor", self.eps_f_floor, "a fraction in (0, 1)")


@dataclass(frozen=True)
class GasFields:
    """The gas state on a :class:`StaggeredGrid` (SI units).

    Attributes
    ----------
    u, v : ndarray
        Velocity on x-faces ``(nx + 1, ny)`` and y-faces ``(nx, ny + 1)`` (m/s).
    density, viscosity : float
        ``rho_f`` (kg/m^3), ``mu`` (Pa s).
    p : ndarray or None
        Pressure at centres ``(nx, ny)`` (Pa, not kinematic); None: not used.
    eps_f : ndarray or None
        Gas volume fraction at centres; None: 1 everywhere.
    """

    u: np.ndarray
    v: np.ndarray
    density: float
    viscosity: float
    p: np.ndarray | None = None
    eps_f: np.ndarray | None = None


@dataclass
class CouplingResult:
    """What one coupling step gives (``n`` parcels).

    Attributes
    ----------
    gas_velocity : (n, 2)
        Gas velocity at each parcel (m/s).
    eps_at_particles : (n,)
        Gas volume fraction at each parcel.
    rate : (n,)
        Drag relaxation rate (1/s): ``f_drag = m rate (u - v)`` per real particle.
    f_drag, f_stress : (n, 2)
        Drag and resolved-stress force per real particle (N).
    eps_f : (nx, ny)
        Filtered gas volume fraction for the gas (ones unless two-way).
    f_inter_u, f_inter_v : ndarray
        ``F_inter`` (N/m^3) on x-faces and y-faces, force on the particles (Eq. 11); the gas
        gets ``-F_inter`` (Eq. 7). Zero unless two-way.
    """

    gas_velocity: np.ndarray
    eps_at_particles: np.ndarray
    rate: np.ndarray
    f_drag: np.ndarray
    f_stress: np.ndarray
    eps_f: np.ndarray
    f_inter_u: np.ndarray
    f_inter_v: np.ndarray

    @property
    def force(self) -> np.ndarray:
        """``f_p^inter = f_drag + V_p div(tau)`` per real particle (N), Eq. (10)."""
        return self.f_drag + self.f_stress


def sphere_volume(diameter: np.ndarray) -> np.ndarray:
    """``V_p = pi d^3 / 6`` (m^3)."""
    return math.pi * np.asarray(diameter, dtype=float) ** 3 / 6.0


# -- resolved stress, Eqs. (8) and (10) -----------------------------------------------------------
def _fd_weights(offsets: np.ndarray, order: int) -> np.ndarray:
    """Finite-difference weights at 0 from samples at ``offsets`` (in cells) for a derivative."""
    n = len(offsets)
    a = np.vander(np.asarray(offsets, dtype=float), n, increasing=True).T
    b = np.zeros(n)
    b[order] = math.factorial(order)
    return np.linalg.solve(a, b)


def _first_centres_to_faces(c: np.ndarray, h: float, axis: int, periodic: bool) -> np.ndarray:
    """d/d(axis) of a centred field at the faces along ``axis`` (n + 1 of them)."""
    a = np.moveaxis(c, axis, 0)
    n = a.shape[0]
    out = np.empty((n + 1, *a.shape[1:]))
    out[1:n] = (a[1:] - a[:-1]) / h
    if periodic:
        out[0] = (a[0] - a[-1]) / h
        out[n] = out[0]
    elif n >= 3:
        w = _fd_weights(np.array([0.5, 1.5, 2.5]), 1)
        out[0] = (w[0] * a[0] + w[1] * a[1] + w[2] * a[2]) / h
        out[n] = -(w[0] * a[n - 1] + w[1] * a[n - 2] + w[2] * a[n - 3]) / h
    else:
        out[0] = out[1]
        out[n] = out[n - 1]
    return np.moveaxis(out, 0, axis)


def _second(f: np.ndarray, h: float, axis: int, periodic: bool, duplicated: bool) -> np.ndarray:
    """d^2/d(axis)^2 at the samples themselves.

    ``duplicated``: on a periodic axis the last sample repeats the first (a face array).
    """
    a = np.moveaxis(f, axis, 0)
    if periodic:
        core = a[:-1] if duplicated else a
        d2 = (np.roll(core, -1, axis=0) - 2.0 * core + np.roll(core, 1, axis=0)) / h**2
        if duplicated:
            d2 = np.concatenate([d2, d2[:1]], axis=0)
        return np.moveaxis(d2, 0, axis)
    n = a.shape[0]
    d2 = np.empty_like(a)
    d2[1:-1] = (a[2:] - 2.0 * a[1:-1] + a[:-2]) / h**2
    if n >= 4:
        w = _fd_weights(np.arange(4.0), 2)
        d2[0] = sum(w[k] * a[k] for k in range(4)) / h**2
        d2[-1] = sum(w[k] * a[n - 1 - k] for k in range(4)) / h**2
    else:
        d2[0] = d2[1]
        d2[-1] = d2[-2]
    return np.moveaxis(d2, 0, axis)


def stress_divergence(grid: StaggeredGrid, u: np.ndarray, v: np.ndarray, viscosity: float,
                      p: np.ndarray | None = None,
                      periodic: Periodic = (False, False)) -> tuple[np.ndarray, np.ndarray]:
    """``div(tau)`` of Eq. (8), its x-part on x-faces and its y-part on y-faces (N/m^3).

    With a constant viscosity ``div(tau) = -grad p + mu (lap u + grad(div u) / 3)``; the
    divergence is kept because ``div u`` is not zero where ``eps_f`` varies (Eq. 6). Second-order
    central differences inside; at a bounded edge one-sided second-order stencils on the
    interior values (no boundary condition is needed, so this is second order for smooth fields
    but does not see a wall's ghost values).
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    if u.shape != grid.u_shape or v.shape != grid.v_shape:
        raise InputError("gas.velocity", (u.shape, v.shape),
                         f"u of shape {grid.u_shape} and v of shape {grid.v_shape}")
    px, py = periodic
    div = (u[1:] - u[:-1]) / grid.dx + (v[:, 1:] - v[:, :-1]) / grid.dy
    fx = viscosity * (_second(u, grid.dx, 0, px, True) + _second(u, grid.dy, 1, py, False)
                      + _first_centres_to_faces(div, grid.dx, 0, px) / 3.0)
    fy = viscosity * (_second(v, grid.dx, 0, px, False) + _second(v, grid.dy, 1, py, True)
                      + _first_centres_to_faces(div, grid.dy, 1, py) / 3.0)
    if p is not None:
        p = np.asarray(p, dtype=float)
        if p.shape != grid.shape:
            raise InputError("gas.p", p.shape, f"a cell-centred array of shape {grid.shape}")
        fx = fx - _first_centres_to_faces(p, grid.dx, 0, px)
        fy = fy - _first_centres_to_faces(p, grid.dy, 1, py)
    if px:
        fx[-1] = fx[0]  # the duplicate face, exactly
    if py:
        fy[:, -1] = fy[:, 0]
    return fx, fy


def resolved_stress_force(grid: StaggeredGrid, fields: GasFields, points: np.ndarray,
                          diameter: np.ndarray, periodic: Periodic = (False, False)) -> np.ndarray:
    """``V_p div(tau)`` of Eq. (10) at each particle (N, per real particle), shape ``(n, 2)``.

    ``tau`` is Eq. (8), so this is the pressure-gradient force ``-V_p grad p`` (when
    ``fields.p`` is given) plus the resolved viscous stress.
    """
    fx, fy = stress_divergence(grid, fields.u, fields.v, fields.viscosity, fields.p, periodic)
    vol = sphere_volume(diameter)
    return vol[:, None] * np.column_stack([interpolate_u(grid, fx, points, periodic),
                                           interpolate_v(grid, fy, points, periodic)])


# -- the coupling step ----------------------------------------------------------------------------
class Coupling:
    """The coupling operators of one grid: interpolation, drag, filter (factorised once).

    Parameters
    ----------
    grid : StaggeredGrid
        The gas grid.
    settings : CouplingSettings
        Mode, drag law, filter width, floor, span.
    periodic : (bool, bool)
        Periodic directions of the gas domain.
    solid : ndarray, optional
        ``(nx, ny)`` solid fraction (or booleans) of immersed bodies at centres.
    """

    def __init__(self, grid: StaggeredGrid, settings: CouplingSettings | None = None,
                 periodic: Periodic = (False, False), solid: np.ndarray | None = None) -> None:
        self.grid = grid
        self.settings = settings or CouplingSettings()
        self.mode = parse_mode(self.settings.mode)
        self.periodic = (bool(periodic[0]), bool(periodic[1]))
        self.filter = DiffusionFilter(grid, self.settings.filter_width, self.periodic, solid,
                                      self.settings.filter_substeps)

    @property
    def cell_volume(self) -> float:
        """``dx dy span`` (m^3)."""
        return self.grid.dx * self.grid.dy * self.settings.span

    # -- particles -> gas ------------------------------------------------------------------
    def _check_floor(self, eps: np.ndarray) -> None:
        """:class:`InputError` naming the cell where ``eps_f`` falls below the floor."""
        low = float(eps.min()) if eps.size else 1.0
        if low < self.settings.eps_f_floor:
            i, j = np.unravel_index(int(np.argmin(eps)), eps.shape)
            raise InputError("eps_f", round(low, 6),
                             f"the particles pack cell ({i}, {j}) below the floor "
                             f"coupling.eps_f_floor = {self.settings.eps_f_floor:g}; fewer or "
                             "lighter parcels, or a wider filter")

    def volume_fraction(self, x: np.ndarray, diameter: np.ndarray,
                        weight: np.ndarray) -> np.ndarray:
        """Filtered ``eps_f = 1 - sum_p w_p V_p g(|x - x_p|)`` at centres (Eq. 4).

        Raises :class:`InputError` where it would fall below the floor.
        """
        vol = np.asarray(weight, dtype=float) * sphere_volume(diameter)
        eps = 1.0 - self.filter.spread(x, vol) / self.settings.span
        self._check_floor(eps)
        return eps

    def force_density(self, x: np.ndarray, weight: np.ndarray,
                      force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``F_inter`` (N/m^3) on x- and y-faces from per-particle forces ``force`` (n, 2).

        ``sum(F_u dV) = sum(w f_x)`` and ``sum(F_v dV) = sum(w f_y)`` over distinct faces, to
        round-off. Pass the drag impulse over a step divided by the step when the particle
        integrator is not explicit, so that the gas gets exactly what the particles lost.
        """
        w = np.asarray(weight, dtype=float)[:, None] * np.asarray(force, dtype=float)
        c = self.filter.spread(x, w) / self.settings.span
        return centres_to_faces(self.grid, c[..., 0], c[..., 1], self.periodic)

    def feedback(self, x: np.ndarray, volume: np.ndarray, force: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``eps_f`` at centres and ``F_inter`` on the x- and y-faces in one filter pass.

        ``volume`` (n,) is each point's particle volume (m^3, weight included) and ``force``
        (n, 2) its force (N, weight included); the same conservation and floor as
        :meth:`volume_fraction` and :meth:`force_density`, for half their cost.
        """
        amounts = np.column_stack([np.asarray(volume, dtype=float),
                                   np.asarray(force, dtype=float).reshape(-1, 2)])
        c = self.filter.spread(x, amounts) / self.settings.span
        eps = 1.0 - c[..., 0]
        self._check_floor(eps)
        fu, fv = centres_to_faces(self.grid, c[..., 1], c[..., 2], self.periodic)
        return eps, fu, fv

    # -- gas -> particles ------------------------------------------------------------------
    def gas_at_particles(self, fields: GasFields,
                         x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gas velocity (n, 2) and volume fraction (n,) at the particles.

        The volume fraction is clipped to ``[eps_f_floor, 1]`` (linear extrapolation near a wall
        can leave that range).
        """
        up = interpolate_velocity(self.grid, fields.u, fields.v, x, self.periodic)
        if fields.eps_f is None:
            eps = np.ones(len(up))
        else:
            eps = np.clip(interpolate_centres(self.grid, fields.eps_f, x, self.periodic),
                          self.settings.eps_f_floor, 1.0)
        return up, eps

    def drag(self, fields: GasFields, gas_velocity: np.ndarray, eps: np.ndarray,
             v: np.ndarray, diameter: np.ndarray, mass: np.ndarray) -> np.ndarray:
        """Drag relaxation rate (1/s) of each particle for the chosen law."""
        d = np.asarray(diameter, dtype=float)
        rho_p = np.asarray(mass, dtype=float) / sphere_volume(d)
        slip = np.hypot(*(gas_velocity - np.asarray(v, dtype=float)).T)
        return drag_rate(self.settings.drag_law, slip, d, rho_p, fields.density,
                         fields.viscosity, eps)

    def step(self, fields: GasFields, x: np.ndarray, v: np.ndarray, diameter: np.ndarray,
             mass: np.ndarray, weight: np.ndarray) -> CouplingResult:
        """One coupling step (module docstring): (a) gas at particles, (b) drag, (c) feedback.

        In two-way mode the volume fraction is filtered first from the current positions and
        used both for the gas and, at the particles, for the drag law.
        """
        x = np.asarray(x, dtype=float).reshape(-1, 2)
        v = np.asarray(v, dtype=float).reshape(-1, 2)
        d = np.asarray(diameter, dtype=float)
        m = np.asarray(mass, dtype=float)
        w = np.asarray(weight, dtype=float)
        g = self.grid
        if self.mode.feeds_back:
            eps_grid = self.volume_fraction(x, d, w)
            fields = GasFields(fields.u, fields.v, fields.density, fields.viscosity, fields.p,
                               eps_grid)
        else:
            eps_grid = np.ones(g.shape)
        up, eps_p = self.gas_at_particles(fields, x)
        rate = self.drag(fields, up, eps_p, v, d, m)
        f_drag = (m * rate)[:, None] * (up - v)
        if self.settings.resolved_stress:
            f_stress = resolved_stress_force(g, fields, x, d, self.periodic)
        else:
            f_stress = np.zeros_like(f_drag)
        if self.mode.feeds_back:
            fu, fv = self.force_density(x, w, f_drag + f_stress)
        else:
            fu, fv = np.zeros(g.u_shape), np.zeros(g.v_shape)
        return CouplingResult(up, eps_p, rate, f_drag, f_stress, eps_grid, fu, fv)


# -- momentum bookkeeping -------------------------------------------------------------------------
def face_weights(n: int, periodic: bool) -> np.ndarray:
    """Control-volume fractions of ``n + 1`` faces along one axis: distinct periodic faces 1
    (the duplicate 0), bounded interior faces 1, boundary faces 1/2."""
    w = np.ones(n + 1)
    if periodic:
        w[n] = 0.0
    else:
        w[0] = w[n] = 0.5
    return w


def _face_eps(grid: StaggeredGrid, eps_f: np.ndarray | None, axis: int,
              periodic: bool) -> np.ndarray:
    shape = grid.u_shape if axis == 0 else grid.v_shape
    if eps_f is None:
        return np.ones(shape)
    a = np.moveaxis(np.asarray(eps_f, dtype=float), axis, 0)
    n = a.shape[0]
    f = np.empty((n + 1, *a.shape[1:]))
    f[1:n] = 0.5 * (a[1:] + a[:-1])
    if periodic:
        f[0] = f[n] = 0.5 * (a[0] + a[-1])
    else:
        f[0], f[n] = a[0], a[-1]
    return np.moveaxis(f, 0, axis)


def gas_momentum(grid: StaggeredGrid, u: np.ndarray, v: np.ndarray, density: float,
                 eps_f: np.ndarray | None = None, periodic: Periodic = (False, False),
                 span: float = 1.0) -> np.ndarray:
    """``sum over faces of rho_f eps_f u dV`` (kg m/s), shape ``(2,)``.

    ``eps_f`` (at centres) is averaged to the faces; ``dV = dx dy span`` times the face's
    control-volume fraction (:func:`face_weights`).
    """
    dv = grid.dx * grid.dy * span
    wu = face_weights(grid.nx, periodic[0])[:, None]
    wv = face_weights(grid.ny, periodic[1])[None, :]
    mx = density * np.sum(wu * _face_eps(grid, eps_f, 0, periodic[0]) * u) * dv
    my = density * np.sum(wv * _face_eps(grid, eps_f, 1, periodic[1]) * v) * dv
    return np.array([mx, my])


def particle_momentum(mass: np.ndarray, weight: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``sum_p w_p m_p v_p`` (kg m/s), shape ``(2,)``."""
    return np.sum((np.asarray(weight, dtype=float) * np.asarray(mass, dtype=float))[:, None]
                  * np.asarray(v, dtype=float), axis=0)


def impulse_to_gas(grid: StaggeredGrid, f_inter_u: np.ndarray, f_inter_v: np.ndarray, dt: float,
                   periodic: Periodic = (False, False), span: float = 1.0) -> np.ndarray:
    """Impulse the gas receives over ``dt`` from ``-F_inter`` (Eq. 7), kg m/s, shape ``(2,)``.

    Sums over the distinct faces (boundary faces carry no ``F_inter``,
    :func:`~particle_erosion.gas.filter.centres_to_faces`).
    """
    dv = grid.dx * grid.dy * span
    wu = face_weights(grid.nx, periodic[0])[:, None]
    wv = face_weights(grid.ny, periodic[1])[None, :]
    return -dt * dv * np.array([np.sum(wu * f_inter_u), np.sum(wv * f_inter_v)])


def momentum_budget(grid: StaggeredGrid, fields: GasFields, mass: np.ndarray, weight: np.ndarray,
                    v: np.ndarray, periodic: Periodic = (False, False),
                    span: float = 1.0) -> dict[str, np.ndarray]:
    """Gas, particle and total momentum (kg m/s), each shape ``(2,)``."""
    gas = gas_momentum(grid, fields.u, fields.v, fields.density, fields.eps_f, periodic, span)
    part = particle_momentum(mass, weight, v)
    return {"gas": gas, "particles": part, "total": gas + part}


# -- reference particle integrator and closed-form checks ----------------------------------------
def exponential_step(x: np.ndarray, v: np.ndarray, u: np.ndarray, rate: np.ndarray, dt: float,
                     gravity: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Advance ``dv/dt = rate (u - v) + g``, ``dx/dt = v`` over ``dt`` exactly for constant
    ``u``, ``rate`` and ``g``: the engine's free flight
    (:func:`particle_erosion.engine.flight.free_flight`) for each particle,

    ``v(dt) = u + (v - u) e^{-rate dt} + g (1 - e^{-rate dt}) / rate``,
    ``x(dt) = x + u dt + (v - u)(1 - e^{-rate dt}) / rate + g dt^2 phi2(rate dt)``.

    ``x``, ``v``: ``(n, 2)``; ``u``: ``(n, 2)`` or ``(2,)``; ``rate``: ``(n,)`` (1/s).
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    u = np.broadcast_to(np.asarray(u, dtype=float), x.shape)
    r = np.broadcast_to(np.asarray(rate, dtype=float), x.shape[:-1])
    g = np.zeros(2) if gravity is None else np.asarray(gravity, dtype=float)
    x_new = np.empty_like(x)
    v_new = np.empty_like(v)
    for i in np.ndindex(*x.shape[:-1]):
        x_new[i + (0,)], x_new[i + (1,)], v_new[i + (0,)], v_new[i + (1,)], _ = free_flight(
            x[i + (0,)], x[i + (1,)], v[i + (0,)], v[i + (1,)], u[i + (0,)], u[i + (1,)],
            g[0], g[1], float(r[i]), float(dt))
    return x_new, v_new


def _record(name: str, measured: float, expected: float, tolerance: float,
            relative: bool = True) -> dict:
    """A check record; ``tolerance`` is relative to ``expected`` unless ``relative`` is False."""
    err = abs(measured - expected)
    if relative:
        err /= max(abs(expected), 1e-300)
    return {"name": name, "measured": float(measured), "expected": float(expected),
            "tolerance": float(tolerance), "passed": bool(err <= tolerance)}


def _check_grid() -> tuple[StaggeredGrid, Periodic]:
    return StaggeredGrid(16, 16, 0.0, 0.0, 0.01, 0.01), (True, True)


def check_stokes_relaxation(diameter: float = 20e-6, density: float = 2650.0,
                            gas_velocity: tuple[float, float] = (10.0, -2.0),
                            v0: tuple[float, float] = (0.0, 5.0), steps: int = 50,
                            tolerance: float = 1e-9) -> dict:
    """A particle relaxing to a uniform gas under Stokes drag, against
    ``v(t) = u + (v0 - u) exp(-t / tau_p)`` at ``t = 3 tau_p``.

    The gas velocity is interpolated from a periodic staggered grid at the particle each step
    and the drag rate taken from :func:`~particle_erosion.gas.drag.drag_rate`; the reference
    integrator is :func:`exponential_step`. Record: ``name, measured, expected, tolerance``
    (relative, on the slip speed), ``passed``.
    """
    from particle_erosion.gas.carrier import AIR_DENSITY, AIR_VISCOSITY

    grid, per = _check_grid()
    uf = np.full(grid.u_shape, gas_velocity[0])
    vf = np.full(grid.v_shape, gas_velocity[1])
    tau = float(stokes_relaxation_time(diameter, density, AIR_VISCOSITY))
    t_end = 3.0 * tau
    dt = t_end / steps
    x = np.array([[0.3 * grid.lx, 0.6 * grid.ly]])
    v = np.array([v0], dtype=float)
    for _ in range(steps):
        up = interpolate_velocity(grid, uf, vf, x, per)
        rate = drag_rate("stokes", np.hypot(*(up - v).T), np.array([diameter]), density,
                         AIR_DENSITY, AIR_VISCOSITY)
        x, v = exponential_step(x, v, up, rate, dt)
    u = np.asarray(gas_velocity)
    expected = u + (np.asarray(v0) - u) * math.exp(-t_end / tau)
    slip_measured = float(np.hypot(*(v[0] - u)))
    slip_expected = float(np.hypot(*(expected - u)))
    return _record("particle relaxing to the gas (Stokes), |v - u| at t = 3 tau_p (m/s)",
                   slip_measured, slip_expected, tolerance)


def check_stokes_settling(diameter: float = 20e-6, density: float = 2650.0,
                          gravity: float = 9.81, steps: int = 60,
                          tolerance: float = 1e-9) -> dict:
    """A particle released at rest in still air under gravity, against the terminal velocity
    ``g tau_p`` of Stokes drag, at ``t = 30 tau_p`` (``e^-30`` below the tolerance).

    Same machinery as :func:`check_stokes_relaxation`, with the body force ``g`` of Eq. (2).
    """
    from particle_erosion.gas.carrier import AIR_DENSITY, AIR_VISCOSITY

    grid, per = _check_grid()
    uf = np.zeros(grid.u_shape)
    vf = np.zeros(grid.v_shape)
    tau = float(stokes_relaxation_time(diameter, density, AIR_VISCOSITY))
    dt = 30.0 * tau / steps
    g = np.array([0.0, -gravity])
    x = np.array([[0.5 * grid.lx, 0.5 * grid.ly]])
    v = np.zeros((1, 2))
    for _ in range(steps):
        up = interpolate_velocity(grid, uf, vf, x, per)
        rate = drag_rate("stokes", np.hypot(*(up - v).T), np.array([diameter]), density,
                         AIR_DENSITY, AIR_VISCOSITY)
        x, v = exponential_step(x, v, up, rate, dt, g)
    return _record("settling particle (Stokes), terminal speed g tau_p (m/s)",
                   float(-v[0, 1]), gravity * tau, tolerance)


def check_filter_conservation(n_particles: int = 2000, seed: int = 11,
                              tolerance: float = 1e-12) -> dict:
    """The filter on a walled box with an immersed disk: relative error of the spread integral
    (max over volume and two force components), and nothing inside the solid (added to the
    error as the largest fraction found in solid cells)."""
    rng = np.random.default_rng(seed)
    grid = StaggeredGrid(64, 48, 0.0, 0.0, 0.064, 0.048)
    xc, yc = grid.centres()
    solid = (xc - 0.03) ** 2 + (yc - 0.024) ** 2 < 0.01**2
    filt = DiffusionFilter(grid, periodic=(False, False), solid=solid)
    pts = np.column_stack([grid.lx * rng.random(n_particles), grid.ly * rng.random(n_particles)])
    amounts = rng.random((n_particles, 3)) - 0.3
    q = filt.spread(pts, amounts)
    sums = q.reshape(-1, 3).sum(axis=0) * grid.dx * grid.dy
    scale = np.abs(amounts).sum(axis=0)
    err = float(np.max(np.abs(sums - amounts.sum(axis=0)) / scale))
    inside = float(np.abs(q[solid]).sum() * grid.dx * grid.dy / scale.max())
    return _record("filter conserves what it spreads, nothing in solids (relative error)",
                   err + inside, 0.0, tolerance, relative=False)


def check_filter_width(width_cells: float = 3.0, tolerance: float = 1e-10) -> dict:
    """Second moment of the filter kernel of one particle, periodic box, against the requested
    Gaussian's ``sigma^2 = (FWHM / (2 sqrt(2 ln 2)))^2`` (per direction, mean of x and y)."""
    grid = StaggeredGrid(48, 48, 0.0, 0.0, 0.048, 0.048)
    filt = DiffusionFilter(grid, width=width_cells * grid.dx, periodic=(True, True))
    xp = np.array([0.0243, 0.0217])
    q = filt.spread(xp[None], np.array([1.0]))
    x, y = grid.centres()
    dv = grid.dx * grid.dy
    var = 0.5 * (np.sum(q * (x - xp[0]) ** 2) + np.sum(q * (y - xp[1]) ** 2)) * dv
    return _record(f"filter kernel variance, FWHM {width_cells:g} cells (m^2)", float(var),
                   filt.sigma**2, tolerance)


def check_momentum_exchange(steps: int = 50, tolerance: float = 1e-12) -> dict:
    """Gas (rho eps u dV on faces, changed by -F_inter dt only) plus particles (changed by
    their drag impulse) in a periodic box: relative change of the total momentum."""
    rng = np.random.default_rng(5)
    grid = StaggeredGrid(16, 16, 0.0, 0.0, 0.016, 0.016)
    per = (True, True)
    rho, mu, span = 1.2, 1.8e-5, 1e-3
    xu, yu = grid.u_points()
    u = 2.0 + np.sin(2 * math.pi * yu / grid.ly)
    u[-1] = u[0]
    v = np.zeros(grid.v_shape)
    n = 50
    x = np.column_stack([grid.lx * rng.random(n), grid.ly * rng.random(n)])
    vp = rng.standard_normal((n, 2))
    d = rng.uniform(20e-6, 60e-6, n)
    m = 2650.0 * sphere_volume(d)
    w = rng.uniform(1.0, 50.0, n)
    cpl = Coupling(grid, CouplingSettings(span=span, resolved_stress=False), periodic=per)
    eps = cpl.volume_fraction(x, d, w)
    mom_u = rho * _face_eps(grid, eps, 0, True) * u  # momentum per volume on the faces
    mom_v = rho * _face_eps(grid, eps, 1, True) * v
    fields = GasFields(u, v, rho, mu, eps_f=eps)
    total0 = gas_momentum(grid, u, v, rho, eps, per, span) + particle_momentum(m, w, vp)
    dt = 1e-4
    for _ in range(steps):
        r = cpl.step(fields, x, vp, d, m, w)
        x_new, v_new = exponential_step(x, vp, r.gas_velocity, r.rate, dt)
        fu, fv = cpl.force_density(x, w, m[:, None] * (v_new - vp) / dt)
        mom_u, mom_v = mom_u - dt * fu, mom_v - dt * fv
        x, vp = np.mod(x_new, [grid.lx, grid.ly]), v_new
        eps = cpl.volume_fraction(x, d, w)
        fields = GasFields(mom_u / (rho * _face_eps(grid, eps, 0, True)),
                           mom_v / (rho * _face_eps(grid, eps, 1, True)), rho, mu, eps_f=eps)
    total1 = gas_momentum(grid, fields.u, fields.v, rho, eps, per, span) + particle_momentum(
        m, w, vp)
    scale = float(np.abs(gas_momentum(grid, u, v, rho, None, per, span)).max())
    return _record("two-way momentum in a periodic box, |change of total| / |gas momentum|",
                   float(np.abs(total1 - total0).max()) / scale, 0.0, tolerance, relative=False)


COUPLING_CHECKS = {"stokes-relaxation": check_stokes_relaxation,
                   "stokes-settling": check_stokes_settling,
                   "filter-conservation": check_filter_conservation,
                   "filter-width": check_filter_width,
                   "momentum-exchange": check_momentum_exchange}
"""Closed-form and conservation checks by name, each returning a record for ``verify``."""
