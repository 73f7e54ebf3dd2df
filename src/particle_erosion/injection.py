"""Injection of particles: mass flow rate, injector line, velocity, size distribution, seed.

The injector is a line segment of ``width`` centred on ``position``, laid across the inlet
(:func:`~particle_erosion.config.injector_direction`): by default perpendicular to the injection
velocity's dominant axis, so vertical for an inlet on the left or right side whatever the
velocity's angle (an oblique velocity does not tilt it out of the domain), or as
``injection.orientation`` names it.
``mass_flow_rate`` (kg/s) is turned into real particles per second with the mean particle mass
of the size distribution; ``parcels`` computational particles enter at ``parcel_rate`` per
second, uniformly in time, each standing for ``weight`` real particles (the usual parcel
approach of DPM codes). Positions along the injector and diameters come from one seeded
random generator: the same seed gives the same particles.

``injection.kind = 'fill'`` instead puts all ``parcels`` particles in the domain at time 0,
one particle per parcel, none overlapping, with Gaussian velocities (:func:`fill_state`): a
granular gas.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.special import gamma

from particle_erosion.config import (
    ConstantDiameter,
    DomainConfig,
    InjectionConfig,
    LogNormalDiameter,
    ParticlesConfig,
    injector_direction,
)
from particle_erosion.errors import InputError, require_fits_in_memory

BYTES_PER_PARCEL = 2048
"""Memory a run takes per parcel (bytes), for the size check made before anything is
allocated: a run's set-up allocates about 1.6 kB per parcel (the injection plan, the particle
arrays and their contact slots, the compiled path's workspace and event buffer, all made by the
``Simulation`` constructor; measured with ``tracemalloc``, tested in
``tests/test_input_guards.py``), and the rest leaves room for the impact events the run
records."""

def check_parcel_memory(parcels: int, available: int | None = None) -> None:
    """Refuse, naming ``injection.parcels``, a parcel count whose memory
    (:data:`BYTES_PER_PARCEL` each) does not fit (:func:`~particle_erosion.errors.
    require_fits_in_memory`)."""
    require_fits_in_memory("injection.parcels", parcels, parcels, BYTES_PER_PARCEL, "parcel",
                           available)


def _number_pdf(dist, d: np.ndarray) -> np.ndarray:
    """Unnormalised number density of diameters ``d`` (m)."""
    if isinstance(dist, LogNormalDiameter):
        return np.exp(-0.5 * ((np.log(d) - math.log(dist.median)) / dist.sigma) ** 2) / d
    # Rosin-Rammler mass density (Weibull) divided by the particle volume ~ d^3
    u = d / dist.mean
    return dist.spread * u ** (dist.spread - 1.0) * np.exp(-(u**dist.spread)) / d**3


def mean_cube(dist) -> float:
    """``E[d^3]`` (m^3) over the number distribution of diameters (truncated to its
    ``[min, max]``)."""
    if isinstance(dist, ConstantDiameter):
        return dist.value**3
    lo, hi = dist.min, dist.max
    if lo <= 0.0 and math.isinf(hi):
        if isinstance(dist, LogNormalDiameter):
            return math.exp(3.0 * math.log(dist.median) + 4.5 * dist.sigma**2)
        # u = (d/mean)^n ~ Gamma(1 - 3/n): E[d^3] = mean^3 / Gamma(1 - 3/n)
        return dist.mean**3 / float(gamma(1.0 - 3.0 / dist.spread))
    scale = dist.median if isinstance(dist, LogNormalDiameter) else dist.mean
    a = max(lo, 1e-6 * scale) / scale
    b = min(hi, 1e3 * scale) / scale

    def moment(k: int) -> float:
        return quad(lambda t: t**k * float(_number_pdf(dist, np.array([t * scale]))[0]),
                    a, b, limit=200, points=[1.0] if a < 1.0 < b else None)[0]

    return scale**3 * moment(3) / moment(0)


def sample_diameters(dist, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` diameters (m) from the number distribution, truncated to ``[min, max]``.

    Log-normal: drawn directly. Rosin-Rammler: from ``u = (d/mean)^n ~ Gamma(1 - 3/n)`` when
    ``spread > 3``; otherwise from the mass distribution (Weibull) accepted with probability
    ``(min/d)^3``, which turns mass into number. Truncation by rejection.
    """
    if isinstance(dist, ConstantDiameter):
        return np.full(n, dist.value)
    out = np.empty(0)
    while out.size < n:
        m = 2 * (n - out.size) + 16
        if isinstance(dist, LogNormalDiameter):
            d = rng.lognormal(math.log(dist.median), dist.sigma, m)
        elif dist.spread > 3.0:
            d = dist.mean * rng.gamma(1.0 - 3.0 / dist.spread, 1.0, m) ** (1.0 / dist.spread)
        else:
            d = dist.mean * rng.weibull(dist.spread, m)
            d = d[(d >= dist.min) & (rng.random(d.size) < (dist.min / np.maximum(d, dist.min))
                                     ** 3)]
        d = d[(d >= dist.min) & (d <= dist.max) & (d > 0)]
        out = np.concatenate([out, d])
    return out[:n]


@dataclass(frozen=True)
class InjectionPlan:
    """All parcels of a run, in injection order (SI units)."""

    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    diameter: np.ndarray
    density: float
    weight: float
    """Real particles per parcel."""
    real_rate: float
    """Real particles injected per second."""

    @property
    def count(self) -> int:
        return self.time.size

    @property
    def mass(self) -> np.ndarray:
        return self.density * math.pi / 6.0 * self.diameter**3


def fill_state(n: int, lower: tuple[float, float], upper: tuple[float, float],
               diameter: np.ndarray, rms_speed: float, rng: np.random.Generator
               ) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities of ``n`` disks filling the rectangle ``lower``-``upper`` (m),
    none overlapping: a lattice of ``kx`` by ``ky`` cells (``kx ky >= n``, cells as square as
    the rectangle allows) of which ``n`` are drawn at random, each disk at a random place in
    its cell with all of it inside the cell (so inside the rectangle, and apart from the
    others across periodic sides too); velocities Gaussian of r.m.s. ``rms_speed`` (m/s) per
    axis, with no mean velocity (no net momentum for equal masses), scaled to that r.m.s.
    exactly.

    Raises
    ------
    InputError
        Naming ``injection.parcels`` when a cell is not wider than the largest ``diameter``.
    """
    lx, ly = upper[0] - lower[0], upper[1] - lower[1]
    kx = math.ceil(math.sqrt(n * lx / ly))
    ky = math.ceil(math.sqrt(n * ly / lx))
    pitch = np.array([lx / kx, ly / ky])
    d_max = float(np.max(diameter))
    if pitch.min() <= d_max:
        raise InputError("injection.parcels", n, f"{n} disks of up to {d_max:g} m do not fit "
                         f"apart in a {kx} x {ky} lattice over the domain ({lx:g} x {ly:g} m; "
                         f"area fraction {n * math.pi * d_max**2 / 4.0 / (lx * ly):.3g}): "
                         "fewer parcels, a larger domain or smaller particles")
    cells = rng.permutation(kx * ky)[:n]
    jitter = (pitch - d_max) * 0.5
    x = np.stack([(cells % kx + 0.5) * pitch[0], (cells // kx + 0.5) * pitch[1]], axis=1)
    x += rng.uniform(-jitter, jitter, size=(n, 2)) * 0.999
    x += np.asarray(lower, dtype=float)
    v = rng.normal(0.0, rms_speed, size=(n, 2))
    v -= v.mean(axis=0)
    if rms_speed > 0.0:
        v *= rms_speed / math.sqrt((v ** 2).sum(axis=1).mean() / 2.0)
    return x, v


def plan_injection(inj: InjectionConfig, parts: ParticlesConfig, seed: int,
                   domain: DomainConfig | None = None) -> InjectionPlan:
    """Times, positions, velocities and diameters of every parcel (``domain``: needed for
    ``inj.kind = 'fill'``, whose particles fill it at time 0, :func:`fill_state`).

    Raises
    ------
    InputError
        Naming ``injection.parcels`` when the run would not fit in memory
        (:func:`check_parcel_memory`), before anything is allocated, or the particles do not
        fit apart in the domain (``fill``).
    """
    n = inj.parcels
    check_parcel_memory(n)
    rng = np.random.default_rng(seed)
    mean_mass = parts.density * math.pi / 6.0 * mean_cube(parts.diameter)
    if inj.kind == "fill":
        if domain is None:
            raise ValueError("plan_injection: injection.kind = 'fill' needs the domain")
        diam = sample_diameters(parts.diameter, n, rng)
        pos, vel = fill_state(n, (domain.x[0], domain.y[0]), (domain.x[1], domain.y[1]),
                              diam, float(inj.rms_speed), rng)
        return InjectionPlan(time=np.zeros(n), position=pos, velocity=vel, diameter=diam,
                             density=parts.density, weight=1.0, real_rate=0.0)
    real_rate = inj.mass_flow_rate / mean_mass
    rate = inj.parcel_rate if inj.parcel_rate is not None else real_rate
    weight = real_rate / rate
    times = np.arange(n) / rate
    vel = np.asarray(inj.velocity, dtype=float)
    along = np.array(injector_direction(inj), dtype=float)
    offsets = (rng.random(n) - 0.5) * inj.width
    pos = np.asarray(inj.position, dtype=float)[None, :] + offsets[:, None] * along[None, :]
    diam = sample_diameters(parts.diameter, n, rng)
    return InjectionPlan(time=times, position=pos, velocity=np.tile(vel, (n, 1)),
                         diameter=diam, density=parts.density, weight=weight,
                         real_rate=real_rate)
