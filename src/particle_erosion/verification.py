"""Verification checks: measured against expected, with pass/fail (``particle-erosion verify``).

The checks form a registry (:data:`CHECKS`): each is a named function ``run(quick, out)``
returning a list of :class:`CheckResult` records (and writing its PNG figures into ``out``
when given). Add one with the :func:`register` decorator; :func:`verify` runs them all (or
the named ones), prints a line per record and returns the exit status (1 if any failed).

The physics functions (:func:`taylor_green`, :func:`poiseuille_periodic`,
:func:`poiseuille_channel`, :func:`cylinder_flow`) take the problem size as arguments, so
the tests run them small and the command runs them at full size.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from particle_erosion.errors import InputError
from particle_erosion.gas.boundaries import Boundaries, inlet, outlet, periodic_box, symmetry, wall
from particle_erosion.gas.grid import StaggeredGrid
from particle_erosion.gas.solver import FlowSolver, FluidProperties, TimeStepControl

# -- records and registry ------------------------------------------------------------------


@dataclass(frozen=True)
class CheckResult:
    """One measured quantity against its expected range.

    Attributes
    ----------
    check : str
        Name of the check that produced it.
    quantity : str
        What was measured.
    measured : float
    low, high : float
        Pass range (inclusive).
    expected : str
        Human-readable expected value and its source.
    unit : str
    note : str
        Extra context (grid, time taken).
    """

    check: str
    quantity: str
    measured: float
    low: float
    high: float
    expected: str
    unit: str = ""
    note: str = ""

    @property
    def passed(self) -> bool:
        """Measured within ``[low, high]`` (NaN fails)."""
        return bool(self.low <= self.measured <= self.high)

    def line(self) -> str:
        """One printable line."""
        status = "PASS" if self.passed else "FAIL"
        unit = f" {self.unit}" if self.unit else ""
        note = f"  ({self.note})" if self.note else ""
        return (f"[{status}] {self.check}: {self.quantity} = {self.measured:.5g}{unit}; "
                f"expected {self.expected}{note}")


@dataclass(frozen=True)
class Check:
    """A registered verification check."""

    name: str
    description: str
    run: Callable[[bool, Path | None], list[CheckResult]]


CHECKS: dict[str, Check] = {}
"""Registered checks by name, in registration order."""


def register(name: str, description: str):
    """Decorator adding ``run(quick: bool, out: Path | None) -> list[CheckResult]`` to
    :data:`CHECKS` under ``name``."""

    def deco(func: Callable[[bool, Path | None], list[CheckResult]]):
        if name in CHECKS:
            raise ValueError(f"check {name!r} is registered twice")
        CHECKS[name] = Check(name, description, func)
        return func

    return deco


def verify(out: Path | None = None, quick: bool = False, names: Sequence[str] | None = None,
           echo: Callable[[str], None] = print) -> int:
    """Run the checks, print measured against expected, return 0 if all pass, else 1.

    Parameters
    ----------
    out : Path, optional
        Folder for the PNG figures (created).
    quick : bool
        Small sizes (a minute or so) instead of full size.
    names : sequence of str, optional
        Only these checks (default: all, in registration order).
    echo : callable
        Where lines go.
    """
    names = list(CHECKS) if not names else list(names)
    for n in names:
        if n not in CHECKS:
            raise InputError("--check", n, "must be one of: " + ", ".join(CHECKS))
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
    results: list[CheckResult] = []
    for n in names:
        chk = CHECKS[n]
        echo(f"== {n}: {chk.description}{' (quick)' if quick else ''}")
        t0 = time.perf_counter()
        recs = chk.run(quick, out)
        for r in recs:
            echo("  " + r.line())
        echo(f"  ({time.perf_counter() - t0:.1f} s)")
        results.extend(recs)
    n_fail = sum(not r.passed for r in results)
    echo(f"{len(results) - n_fail} of {len(results)} passed"
         + (f"; figures in {out}" if out is not None else ""))
    return 1 if n_fail else 0


def observed_order(h: Sequence[float], err: Sequence[float]) -> float:
    """Least-squares slope of ``log(err)`` against ``log(h)`` (NaN for fewer than 2 grids)."""
    if len(h) < 2:
        return math.nan
    return float(np.polyfit(np.log(np.asarray(h)), np.log(np.asarray(err)), 1)[0])


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# -- Taylor-Green vortex ----------------------------------------------------------------------

def taylor_green(ns: Sequence[int] = (16, 32, 64), nu: float = 0.05, t_end: float = 1.0,
                 cfl: float = 0.5, eps_f: float = 1.0, advection: str = "central") -> dict:
    """Decaying Taylor-Green vortex in the periodic box ``[0, 2 pi]^2`` (m), density 1.

    Exact solution (of Eq. 7 with uniform ``eps_f``, whose unweighted viscous stress makes
    the decay rate ``2 nu / eps_f``): ``u = sin x cos y F``, ``v = -cos x sin y F``,
    ``F = exp(-2 nu t / eps_f)``.

    Returns
    -------
    dict
        ``n``, ``h``, ``error`` (RMS velocity error over both components, m/s), ``order``,
        ``steps``, ``seconds``.
    """
    errs, hs, steps, secs = [], [], [], []
    for n in ns:
        g = StaggeredGrid(n, n, 0.0, 0.0, 2 * np.pi, 2 * np.pi)
        xu, yu = g.u_points()
        xv, yv = g.v_points()
        s = FlowSolver(g, FluidProperties(1.0, nu), periodic_box(),
                       timestep=TimeStepControl(cfl=cfl),
                       u0=np.sin(xu) * np.cos(yu), v0=-np.cos(xv) * np.sin(yv), eps_f=eps_f,
                       advection=advection)
        t0 = time.perf_counter()
        s.run(t_end)
        secs.append(time.perf_counter() - t0)
        f = math.exp(-2.0 * nu * s.time / eps_f)
        eu = s.u - np.sin(xu) * np.cos(yu) * f
        ev = s.v + np.cos(xv) * np.sin(yv) * f
        errs.append(math.sqrt(0.5 * (np.mean(eu[:-1] ** 2) + np.mean(ev[:, :-1] ** 2))))
        hs.append(g.dx)
        steps.append(s.steps)
    return {"n": list(ns), "h": hs, "error": errs, "order": observed_order(hs, errs),
            "steps": steps, "seconds": secs}


@register("taylor-green", "Taylor-Green vortex decay, convergence on three grids")
def _check_taylor_green(quick: bool, out: Path | None) -> list[CheckResult]:
    ns = (16, 32, 64) if quick else (32, 64, 128)
    r = taylor_green(ns)
    recs = [CheckResult("taylor-green", "observed order of the velocity error", r["order"],
                        1.8, 2.5, "2 (second order in space; pass 1.8-2.5)",
                        note=f"grids {'/'.join(map(str, ns))}, errors "
                        + ", ".join(f"{e:.3g}" for e in r["error"]) + " m/s")]
    tvd = taylor_green(ns, advection="tvd")
    recs.append(CheckResult("taylor-green", "observed order, advection = tvd", tvd["order"],
                            1.8, 3.5, "at least 2 (limited upwind-biased; pass 1.8-3.5)",
                            note="errors " + ", ".join(f"{e:.3g}" for e in tvd["error"])
                            + " m/s"))
    rel = r["error"][-1] / (math.sqrt(0.5) * math.exp(-0.1))
    recs.append(CheckResult("taylor-green", f"relative RMS error on {ns[-1]}^2", rel, 0.0,
                            1e-3, "< 1e-3 (exact decay, nu = 0.05, t = 1)"))
    if out is not None:
        plt = _figure()
        fig, ax = plt.subplots(figsize=(4.5, 3.5))
        ax.loglog(r["h"], r["error"], "o-", label="measured")
        h = np.asarray(r["h"])
        ax.loglog(h, r["error"][0] * (h / h[0]) ** 2, "k--", label="slope 2")
        ax.set_xlabel("grid spacing h (m)")
        ax.set_ylabel("RMS velocity error (m/s)")
        ax.set_title(f"Taylor-Green vortex, order {r['order']:.2f}")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "taylor_green_convergence.png", dpi=120)
        plt.close(fig)
    return recs


# -- plane Poiseuille flow -------------------------------------------------------------------

def poiseuille_periodic(ny: int, height: float = 1.0, viscosity: float = 0.1,
                        gradient: float = 0.8, tol: float = 1e-9) -> dict:
    """Periodic channel between no-slip walls driven by a uniform pressure gradient ``G``
    (Pa/m, as a body force), run from rest to steady state.

    Exact: ``u(y) = G y (H - y) / (2 mu)``. Returns ``error`` (max |u - u_exact| / u_max),
    ``y``, ``u``, ``u_exact``, ``steps``, ``converged``.
    """
    g = StaggeredGrid(4, ny, 0.0, 0.0, 0.5 * height, height)
    s = FlowSolver(g, FluidProperties(1.0, viscosity, (gradient, 0.0)),
                   Boundaries("periodic", "periodic", wall(), wall()))
    res = s.run_to_steady(tol, 500_000)
    exact = gradient / (2 * viscosity) * g.yc * (height - g.yc)
    err = float(np.abs(s.u - exact[None, :]).max() / exact.max())
    return {"error": err, "y": g.yc, "u": s.u[0].copy(), "u_exact": exact, "steps": res.steps,
            "converged": res.converged}


def poiseuille_channel(ny: int, height: float = 1.0, viscosity: float = 0.1,
                       u_max: float = 1.0, length: float = 4.0, tol: float = 1e-9) -> dict:
    """Channel with a parabolic velocity inlet (left), a pressure outlet (right) and no-slip
    walls, run to steady state from the exact profile.

    Exact: ``u = 4 u_max y (H - y) / H^2``, ``v = 0``, ``dp/dx = -8 mu u_max / H^2``.
    Returns ``error`` (max |u - u_exact| / u_max over the whole channel), ``v_max``,
    ``dpdx``, ``dpdx_exact``.
    """
    nx = int(round(length / height * ny))
    g = StaggeredGrid(nx, ny, 0.0, 0.0, length, height)

    def profile(y):
        return 4.0 * u_max * y * (height - y) / height**2

    _, yu = g.u_points()
    s = FlowSolver(g, FluidProperties(1.0, viscosity),
                   Boundaries(inlet(profile, 0.0), outlet(), wall(), wall()), u0=profile(yu))
    res = s.run_to_steady(tol, 500_000)
    err = float(np.abs(s.u - profile(g.yc)[None, :]).max() / u_max)
    # pressure gradient in the middle half, away from the inlet and outlet rows
    i0, i1 = nx // 4, 3 * nx // 4
    dpdx = float((s.p[i1] - s.p[i0]).mean() / (g.xc[i1] - g.xc[i0]))
    return {"error": err, "v_max": float(np.abs(s.v).max()), "dpdx": dpdx,
            "dpdx_exact": -8.0 * viscosity * u_max / height**2, "steps": res.steps,
            "converged": res.converged, "y": g.yc, "u": s.u[nx // 2].copy(),
            "u_exact": profile(g.yc)}


@register("poiseuille", "plane Poiseuille flow against the exact parabola")
def _check_poiseuille(quick: bool, out: Path | None) -> list[CheckResult]:
    nys = (8, 16, 32) if quick else (16, 32, 64)
    per = [poiseuille_periodic(n) for n in nys]
    order = observed_order([1.0 / n for n in nys], [r["error"] for r in per])
    recs = [
        CheckResult("poiseuille", "periodic channel: order of the max profile error", order,
                    1.8, 2.5, "2 (second order)",
                    note=f"ny {'/'.join(map(str, nys))}, errors "
                    + ", ".join(f"{r['error']:.3g}" for r in per)),
        CheckResult("poiseuille", f"periodic channel: max |u - exact| / u_max, ny = {nys[-1]}",
                    per[-1]["error"], 0.0, 5e-3, "< 0.5 %"),
    ]
    ch = poiseuille_channel(nys[1])
    recs += [
        CheckResult("poiseuille", f"inlet/outlet channel: max |u - exact| / u_max, "
                    f"ny = {nys[1]}", ch["error"], 0.0, 1e-2, "< 1 %"),
        CheckResult("poiseuille", "inlet/outlet channel: dp/dx", ch["dpdx"],
                    1.01 * ch["dpdx_exact"], 0.99 * ch["dpdx_exact"],
                    f"{ch['dpdx_exact']:g} Pa/m +- 1 % (-8 mu u_max / H^2)", "Pa/m"),
    ]
    if out is not None:
        plt = _figure()
        fig, ax = plt.subplots(figsize=(4.5, 3.5))
        r = per[0]
        yy = np.linspace(0.0, 1.0, 101)
        ax.plot(4.0 * yy * (1.0 - yy), yy, "k-", label="exact")
        ax.plot(r["u"], r["y"], "o", label=f"periodic, ny = {nys[0]}")
        ax.plot(ch["u"], ch["y"], "x", label=f"inlet/outlet, ny = {nys[1]}")
        ax.set_xlabel("u (m/s)")
        ax.set_ylabel("y (m)")
        ax.set_title("Plane Poiseuille flow")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "poiseuille_profile.png", dpi=120)
        plt.close(fig)
    return recs


# -- flow past a circular cylinder -----------------------------------------------------------

CYLINDER_CD_RANGE = (1.30, 1.40)
"""Pass range of the mean drag coefficient of a circular cylinder at Re = 100 (the range of
issue 4). Body-fitted computations give about 1.33-1.37 (e.g. Braza, Chassaing & Ha Minh
1986, J. Fluid Mech. 165; Liu, Zheng & Sung 1998, J. Comput. Phys. 146); immersed-boundary
results run higher, up to about 1.45 (Lai & Peskin 2000, J. Comput. Phys. 160; Uhlmann
2005, J. Comput. Phys. 209)."""

CYLINDER_ST_RANGE = (0.160, 0.170)
"""Pass range of the Strouhal number at Re = 100 (issue 4): about 0.164 measured
(Williamson 1989, J. Fluid Mech. 206) and 0.16-0.17 computed (the references above)."""


CYLINDER_QUICK_CD_RANGE = (1.30, 1.45)
"""Pass range of Cd in the ``--quick`` run (10 cells per diameter, side planes at +-6 D):
the published range with its upper end raised by the coarse-grid and blockage excess."""

CYLINDER_QUICK_ST_RANGE = (0.160, 0.180)
"""Pass range of St in the ``--quick`` run (coarse grid, blockage 1/12; see above)."""


def cylinder_flow(cells_per_diameter: int = 16, upstream: float = 10.0,
                  downstream: float = 12.0, half_height: float = 16.0, t_end: float = 80.0,
                  reynolds: float = 100.0, cfl: float = 0.5, n_vertices: int = 256,
                  keep_field: bool = False) -> dict:
    """Flow past a circular cylinder (diameter 1 m, inflow 1 m/s, density 1) with the IBM.

    Defaults (the full-size check): 16 cells per diameter, inlet 10 D upstream, outlet 12 D
    downstream, symmetry planes at +-16 D (blockage 1/32), ``t U / D`` up to 80 (shedding is
    saturated by about 40). Measured sensitivities at 10 cells per D: moving the inlet from
    5 D to 10 D upstream lowers Cd by 3 %, the planes from +-6 D to +-12 D by 1 %, the
    outlet from 12 D to 24 D changes nothing; from 16 to 24 cells per D (8 D / 16 D / +-8 D
    domain) Cd rises 1 % and St is unchanged to 0.001.

    Inlet on the left, pressure outlet on the right, symmetry planes top and bottom, a
    small initial cross-flow bump behind the cylinder to start the shedding. The drag and
    lift coefficients are the force on the body over ``0.5 rho U^2 D``; their mean and the
    Strouhal number (from the up-crossings of the lift) are taken over the second half of
    the run.

    Returns
    -------
    dict
        ``cd``, ``st``, ``cl_amplitude``, ``t``, ``cd_history``, ``cl_history``, ``seconds``,
        ``steps``, ``grid`` (and ``vorticity`` if ``keep_field``).
    """
    d, speed = 1.0, 1.0
    nu = speed * d / reynolds
    h = d / cells_per_diameter
    nx = int(round((upstream + downstream) / h))
    ny = int(round(2 * half_height / h))
    g = StaggeredGrid(nx, ny, -upstream, -half_height, nx * h, ny * h)
    th = np.linspace(0.0, 2 * np.pi, n_vertices, endpoint=False)
    circle = np.column_stack([0.5 * d * np.cos(th), 0.5 * d * np.sin(th)])
    xv, yv = g.v_points()
    v0 = 0.2 * speed * np.exp(-((xv - 1.5 * d) ** 2 + yv**2) / d**2)
    s = FlowSolver(g, FluidProperties(1.0, nu),
                   Boundaries(inlet(speed, 0.0), outlet(), symmetry(), symmetry()),
                   bodies=[circle], timestep=TimeStepControl(cfl=cfl), u0=speed, v0=v0)
    ts, cd, cl = [], [], []

    def record(solver, info):
        ts.append(solver.time)
        f = solver.body_force[0]
        cd.append(2.0 * f[0] / (speed**2 * d))
        cl.append(2.0 * f[1] / (speed**2 * d))

    t0 = time.perf_counter()
    while s.time < t_end:   # adaptive steps only: a shortened last step would spike the force
        record(s, s.step())
    secs = time.perf_counter() - t0
    ts, cd, cl = np.array(ts), np.array(cd), np.array(cl)
    late = ts >= 0.5 * t_end
    up = np.flatnonzero((cl[:-1] < 0.0) & (cl[1:] >= 0.0) & late[1:])
    tc = ts[up] + (ts[up + 1] - ts[up]) * (-cl[up]) / (cl[up + 1] - cl[up])
    st = (tc.size - 1) / (tc[-1] - tc[0]) * d / speed if tc.size >= 3 else math.nan
    out = {"cd": float(cd[late].mean()), "st": float(st),
           "cl_amplitude": float(0.5 * (cl[late].max() - cl[late].min())), "t": ts,
           "cd_history": cd, "cl_history": cl, "seconds": secs, "steps": s.steps,
           "grid": g, "cells_per_second": g.nx * g.ny * s.steps / secs}
    if keep_field:
        out["vorticity"] = s.vorticity()
    return out


@register("cylinder", "flow past a circular cylinder at Re = 100 (immersed boundary)")
def _check_cylinder(quick: bool, out: Path | None) -> list[CheckResult]:
    if quick:
        r = cylinder_flow(cells_per_diameter=10, upstream=10.0, downstream=12.0,
                          half_height=6.0, t_end=60.0, keep_field=out is not None)
        cd_rng, st_rng = CYLINDER_QUICK_CD_RANGE, CYLINDER_QUICK_ST_RANGE
        label = "coarse smoke check: 10 cells per D, blockage 1/12"
    else:
        r = cylinder_flow(keep_field=out is not None)
        cd_rng, st_rng = CYLINDER_CD_RANGE, CYLINDER_ST_RANGE
        label = "published range"
    g = r["grid"]
    note = (f"grid {g.nx}x{g.ny}, {r['steps']} steps, {r['seconds']:.0f} s, "
            f"{r['cells_per_second']:.3g} cell-updates/s")
    recs = [
        CheckResult("cylinder", "mean drag coefficient Cd", r["cd"], *cd_rng,
                    f"{cd_rng[0]:g}-{cd_rng[1]:g} ({label})", note=note),
        CheckResult("cylinder", "Strouhal number St", r["st"], *st_rng,
                    f"{st_rng[0]:g}-{st_rng[1]:g} ({label})",
                    note=f"lift amplitude {r['cl_amplitude']:.3f}"),
    ]
    if out is not None:
        plt = _figure()
        fig, axes = plt.subplots(2, 1, figsize=(7, 6))
        ax = axes[0]
        xs = g.xf[1:-1]
        ys = g.yf[1:-1]
        w = r["vorticity"]
        lim = 3.0
        ax.pcolormesh(xs, ys, np.clip(w, -lim, lim).T, cmap="RdBu_r", vmin=-lim, vmax=lim,
                      shading="auto")
        ax.add_patch(plt.Circle((0, 0), 0.5, color="0.3"))
        ax.set_aspect("equal")
        ax.set_xlim(-3, min(15, g.x0 + g.lx))
        ax.set_ylim(-4, 4)
        ax.set_title("vorticity (1/s) at the end")
        ax = axes[1]
        ax.plot(r["t"], r["cd_history"], label="Cd")
        ax.plot(r["t"], r["cl_history"], label="Cl")
        ax.axhspan(*CYLINDER_CD_RANGE, color="0.85")
        ax.set_ylim(-1.0, 2.0)
        ax.set_xlabel("t U / D")
        ax.set_title(f"Cd = {r['cd']:.3f}, St = {r['st']:.4f}")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "cylinder_re100.png", dpi=120)
        plt.close(fig)
    return recs


# -- coupling checks (particles and gas) -----------------------------------------------------------
def _coupling_result(rec: dict) -> CheckResult:
    """A :data:`~particle_erosion.gas.coupling.COUPLING_CHECKS` record as a CheckResult: the
    measured value against ``expected`` within its tolerance (relative, or absolute when the
    expected value is 0)."""
    exp, tol = rec["expected"], rec["tolerance"]
    half = tol * abs(exp) if exp != 0.0 else tol
    return CheckResult(rec["name"], "measured", rec["measured"], exp - half, exp + half,
                       f"{exp:.6g} (+- {tol:g}{' relative' if exp != 0.0 else ''})")


def _register_coupling_checks() -> None:
    from particle_erosion.gas.coupling import COUPLING_CHECKS

    descriptions = {
        "stokes-relaxation": "a particle relaxing to the gas velocity (Stokes, closed form)",
        "stokes-settling": "a settling particle reaching its terminal velocity g tau",
        "filter-conservation": "the filter conserves what it spreads (walls and a solid)",
        "filter-width": "the filter kernel's second moment equals the requested width",
        "momentum-exchange": "drag exchange alone in a periodic box conserves momentum"}
    for name, func in COUPLING_CHECKS.items():
        def run(quick: bool, out: Path | None, func=func) -> list[CheckResult]:
            return [_coupling_result(func())]

        register(name, descriptions.get(name, name))(run)


_register_coupling_checks()


@register("two-way-box", "gas solver and particle engine, two-way coupled in a periodic box: "
          "total momentum conserved")
def _check_two_way_box(quick: bool, out: Path | None) -> list[CheckResult]:
    from particle_erosion.cases import case_path
    from particle_erosion.config import load_run_config
    from particle_erosion.gas import boundaries as gb
    from particle_erosion.gas.coupled_run import CoupledRun
    from particle_erosion.gas.coupling import gas_momentum
    from particle_erosion.gas.grid import StaggeredGrid
    from particle_erosion.gas.solver import FlowSolver, FluidProperties
    from particle_erosion.particles import ACTIVE
    from particle_erosion.simulation import Simulation

    cfg, path = load_run_config(str(case_path("periodic_box")))
    sim = Simulation(cfg, path.parent)
    grid = StaggeredGrid(16, 16, 0.0, 0.0, *np.diff([cfg.domain.x, cfg.domain.y]).ravel())
    rho = cfg.gas.density
    solver = FlowSolver(grid, FluidProperties(rho, cfg.gas.viscosity), gb.periodic_box())
    run = CoupledRun(sim, solver, "two-way")

    def total() -> tuple[float, float]:
        p = sim.p
        live = p.status == ACTIVE
        parts = float(((sim.plan.weight * p.mass) * p.v[:, 0])[live].sum())
        return parts, float(gas_momentum(grid, solver.u, solver.v, rho, solver.eps)[0])

    run.step()
    p0, g0 = total()
    for _ in range(10 if quick else 40):
        run.step()
    p1, g1 = total()
    drift = abs((p1 + g1) - (p0 + g0)) / abs(p0)
    return [CheckResult("two-way-box", "relative change of the total x-momentum", drift, 0.0,
                        1e-12, "0 (round-off; pass <= 1e-12)",
                        note=f"{abs(p1 - p0) / abs(p0):.1%} of the particles' momentum "
                             "went to the gas")]


# -- particle-particle contacts ------------------------------------------------------------------
PAIR_BODIES = (((10e-6, 10e-6), (2650.0, 2650.0)), ((10e-6, 40e-6), (2650.0, 7800.0)),
               ((30e-6, 12e-6), (1000.0, 2650.0)))
"""Diameters (m) and densities (kg/m^3) of the pairs of the binary-collision check: equal,
and unequal in size and density both ways round."""

PAIR_TARGETS = ((0.05, 0.2), (0.5, 0.8), (1.0, 1.0))
"""``(e_N, e_T)`` targets of the binary-collision check (1)."""

PAIR_SPEED = 10.0
"""Relative speed of the binary-collision check (m/s)."""


def binary_collision_sweep(offsets: Sequence[float], steps: Sequence[float],
                           reference_every: int = 1) -> dict[str, float]:
    """Largest departures of exact binary collisions over closures, bodies, targets, offsets
    and steps (and Eq. 14 at three friction coefficients), and against the solve_ivp
    reference of both bodies (every ``reference_every``-th case).

    Returns
    -------
    dict
        ``e_n``, ``e_t`` (largest ``|e - target|``), ``momentum`` (largest relative change),
        ``energy`` (largest ``|lost - closed form| / KE_before``), ``step`` (largest change
        of the velocities after the contact between steps, over the speed), ``reference``
        (largest ``|e - e_ref|`` of both restitutions), ``cases``, ``references``.
    """
    from particle_erosion.contact.analytic import normal_work, tangential_work
    from particle_erosion.contact.pair import PairContactLaw, binary_collision, head_on_setup
    from particle_erosion.contact.pair_reference import reference_collision
    from particle_erosion.restitution import ConstantRestitution

    laws = [PairContactLaw(closure=cl, restitution=ConstantRestitution(en, et))
            for cl in ("cd", "mp") for en, et in PAIR_TARGETS]
    laws += [PairContactLaw(tangential="coulomb", friction=mu) for mu in (0.0, 0.1, 0.5)]
    worst = dict.fromkeys(("e_n", "e_t", "momentum", "energy", "step", "reference"), 0.0)
    cases = refs = 0
    for law in laws:
        for (d_a, d_b), (rho_a, rho_b) in PAIR_BODIES:
            m_a, m_b = (rho * math.pi * d**3 / 6 for d, rho in ((d_a, rho_a), (d_b, rho_b)))
            for off in offsets:
                x_a, v_a, x_b, v_b = head_on_setup(d_a, d_b, PAIR_SPEED, off)
                first = None
                for n in steps:
                    r = binary_collision(x_a, v_a, x_b, v_b, d_a, d_b, m_a, m_b, law,
                                         "exact", n)
                    cases += 1
                    worst["e_n"] = max(worst["e_n"], abs(r.e_n - r.e_n_target))
                    if r.v0t != 0.0:
                        worst["e_t"] = max(worst["e_t"], abs(r.e_t - r.e_t_target))
                    p0 = m_a * v_a + m_b * v_b
                    p1 = m_a * r.v_a + m_b * r.v_b
                    worst["momentum"] = max(worst["momentum"],
                                            float(np.max(np.abs(p1 - p0)) / np.max(np.abs(p0))))
                    ke0 = 0.5 * m_a * float(v_a @ v_a)
                    ke1 = 0.5 * (m_a * float(r.v_a @ r.v_a) + m_b * float(r.v_b @ r.v_b))
                    lost = float(normal_work(r.mass, r.v0n, r.e_n_target)
                                 + tangential_work(r.mass, r.v0t, r.e_t_target))
                    worst["energy"] = max(worst["energy"], abs(ke0 - ke1 - lost) / ke0)
                    if first is None:
                        first = r
                    else:
                        dv = max(np.max(np.abs(r.v_a - first.v_a)),
                                 np.max(np.abs(r.v_b - first.v_b)))
                        worst["step"] = max(worst["step"], float(dv) / PAIR_SPEED)
                if cases % reference_every == 0 or refs == 0:
                    ref = reference_collision(x_a, v_a, x_b, v_b, d_a, d_b, m_a, m_b, law)
                    refs += 1
                    dev = abs(first.e_n - ref.e_n)
                    if first.v0t != 0.0:
                        dev = max(dev, abs(first.e_t - ref.e_t))
                    worst["reference"] = max(worst["reference"], dev)
    worst["cases"] = float(cases)
    worst["references"] = float(refs)
    return worst


@register("binary-collisions", "exact particle-particle contacts: e_N, e_T, momentum and "
          "energy to round-off at any step, against a solve_ivp integration of both bodies")
def _check_binary_collisions(quick: bool, out: Path | None) -> list[CheckResult]:
    offsets = (0.0, 0.45, 0.9) if quick else (0.0, 0.2, 0.45, 0.7, 0.9, 0.97)
    steps = (0.3, 7.5, 60.0) if quick else (0.1, 0.3, 1.0, 2.5, 7.5, 30.0, 60.0, 240.0)
    w = binary_collision_sweep(offsets, steps)
    note = (f"{int(w['cases'])} collisions: CD and MP, 3 target pairs, Eq. 14 at 3 mu_f, "
            f"3 pairs of bodies, offsets {list(offsets)}, steps per contact {list(steps)}")
    name = "binary-collisions"
    return [
        CheckResult(name, "largest |e_N - target|", w["e_n"], 0.0, 1e-13,
                    "0 (round-off; pass <= 1e-13)", note=note),
        CheckResult(name, "largest |e_T - target|", w["e_t"], 0.0, 1e-13,
                    "0 (round-off; pass <= 1e-13)"),
        CheckResult(name, "largest relative change of the momentum", w["momentum"], 0.0,
                    1e-15, "0 (round-off; pass <= 1e-15)"),
        CheckResult(name, "largest |energy lost - closed form| / kinetic energy", w["energy"],
                    0.0, 1e-13, "0 (round-off; pass <= 1e-13)"),
        CheckResult(name, "largest change of the velocities after with the step / speed",
                    w["step"], 0.0, 1e-13, "0 (round-off; pass <= 1e-13)"),
        CheckResult(name, "largest |e - e_ref| against solve_ivp (DOP853, rtol 1e-12)",
                    w["reference"], 0.0, 1e-10,
                    "0 (to the reference's tolerance; pass <= 1e-10)",
                    note=f"{int(w['references'])} reference integrations of both bodies"),
    ]


# -- Eq. (14) as the pure wall law (contact.tangential = "coulomb") --------------------------
@register("wall-coulomb", "Eq. 14 on a flat plate (contact.tangential = coulomb): e_T in "
          "impact and in the engine against the closed form at any step, and against "
          "solve_ivp (vacuum, stagnant and moving air)")
def _check_wall_coulomb(quick: bool, out: Path | None) -> list[CheckResult]:
    from particle_erosion.wall_coulomb import (
        SWEEP_LAWS,
        engine_in_moving_gas_error,
        engine_on_a_vertex_error,
        wall_coulomb_sweep,
    )

    steps = (0.5, 30.0) if quick else (0.3, 2.0, 7.5, 30.0, 240.0)
    w = wall_coulomb_sweep(steps)
    coarse, fine = engine_in_moving_gas_error(10.0), engine_in_moving_gas_error(40.0)
    v_coarse, v_fine = engine_on_a_vertex_error(10.0), engine_on_a_vertex_error(40.0)
    name = "wall-coulomb"
    note = (f"{int(w['cases'])} impacts of 40 um quartz at 20 m/s: (closure, e_N, angle, "
            f"mu_f) in {list(SWEEP_LAWS)}, steps per contact {list(steps)} (the engine's at "
            "least 1), in impact and in a one-particle engine run")
    return [
        CheckResult(name, "largest |e_T - Eq. 14's closed form|, impact", w["impact"], 0.0,
                    1e-13, "0 (round-off; pass <= 1e-13)", note=note),
        CheckResult(name, "largest |e_T - Eq. 14's closed form|, engine", w["engine"], 0.0,
                    1e-13, "0 (round-off; pass <= 1e-13)"),
        CheckResult(name, "largest |e_N - target|", w["e_n"], 0.0, 1e-13,
                    "0 (round-off; pass <= 1e-13)"),
        CheckResult(name, "largest |e_T,ref - closed form| (solve_ivp, DOP853, rtol 1e-13)",
                    w["reference"], 0.0, 1e-11,
                    "0 (to the reference's tolerance; pass <= 1e-11)"),
        CheckResult(name, "|e_T - e_T,ref| in stagnant air, the drag frozen at the onset",
                    w["air"], 0.0, 1e-9, "0 (to the reference's tolerance; pass <= 1e-9)",
                    note="engine, MP, e_N 0.8, 30 deg, mu_f 0.1"),
        CheckResult(name, "error ratio of e_T at 10 and 40 pieces per contact, a moving gas",
                    coarse / fine, 3.5, 4.5, "4 (first order: the gas's forcing at each "
                    "piece's end; pass 3.5 to 4.5)",
                    note=f"engine, air at (30, -5) m/s, MP, e_N 0.8, 30 deg, mu_f 0.05: "
                         f"|e_T - e_T,ref| {coarse:.2g} and {fine:.2g}"),
        CheckResult(name, "error ratio of the rebound at 10 and 40 pieces per contact, a "
                    "vertex", v_coarse / v_fine, 3.5, 4.5, "4 (first order: a vertex piece "
                    "freezes its normal; pass 3.5 to 4.5)",
                    note=f"engine, vacuum, normal at 70 deg, heading 190 deg, MP, e_N 0.8, "
                         f"mu_f 0.05, against solve_ivp with the turning normal: "
                         f"|v - v_ref| / speed {v_coarse:.2g} and {v_fine:.2g}"),
    ]


# -- particle-particle contacts inside the engine (engine/pairs.py) --------------------------
PAIR_TABLE = {"angle_deg": [0.0, 20.0, 45.0, 70.0, 90.0], "e_n": [0.95, 0.9, 0.7, 0.5, 0.4],
              "e_t": [0.95, 0.85, 0.8, 0.6, 0.5]}
"""A tabled pair target against the impact angle (deg; the angle between the relative velocity
and the contact plane at the onset) of the engine-binary-collisions check (1)."""

PAIR_FRICTIONS = (0.05, 0.3)
"""``mu_f`` of Eq. (14) in the engine-binary-collisions check (1): most contacts slide
through at the first, most stick at the second."""


@register("engine-binary-collisions", "binary collisions inside the ensemble engine: e_N, "
          "e_T and momentum to round-off at any step, against contact/pair.py's closed form "
          "and solve_ivp")
def _check_engine_binary_collisions(quick: bool, out: Path | None) -> list[CheckResult]:
    from particle_erosion.granular import engine_binary_sweep

    offsets = (0.0, 0.45, 0.9) if quick else (0.0, 0.2, 0.45, 0.7, 0.9, 0.97)
    fractions = (0.02, 3.0) if quick else (0.01, 0.05, 0.3, 1.0, 3.0)
    worst = dict.fromkeys(("e_n", "e_t", "closed", "momentum", "reference", "pairs"), 0.0)
    laws = [(e_n, e_t, None, None) for e_n, e_t in PAIR_TARGETS]
    laws += [(0.5, 0.5, None, mu) for mu in PAIR_FRICTIONS]
    laws += [(0.0, 0.0, PAIR_TABLE, None), (0.0, 0.0, PAIR_TABLE, PAIR_FRICTIONS[0])]
    for closure in ("cd", "mp"):
        for e_n, e_t, table, mu in laws:
            for k, fraction in enumerate(fractions):
                w = engine_binary_sweep(closure, e_n, e_t, PAIR_BODIES, offsets, fraction,
                                        PAIR_SPEED, reference=(k == 0), table=table,
                                        friction=mu)
                for key in worst:
                    worst[key] = worst[key] + w[key] if key == "pairs" else max(worst[key],
                                                                                w[key])
    name = "engine-binary-collisions"
    note = (f"{int(worst['pairs'])} collisions in the engine: CD and MP, 3 target pairs, "
            f"Eq. 14 at mu_f {list(PAIR_FRICTIONS)} (e = 0.5), a tabled target (Eq. 13 and "
            f"Eq. 14 at mu_f {PAIR_FRICTIONS[0]}), 3 pairs of bodies, offsets "
            f"{list(offsets)}, run.diameter_fraction_per_step {list(fractions)} (dt from "
            "t_col / 30 to 10 t_col of a head-on contact)")
    return [
        CheckResult(name, "largest |e_N - target|", worst["e_n"], 0.0, 1e-13,
                    "0 (round-off; pass <= 1e-13)", note=note),
        CheckResult(name, "largest |e_T - target|", worst["e_t"], 0.0, 1e-13,
                    "0 (round-off; pass <= 1e-13)"),
        CheckResult(name, "largest relative change of the momentum", worst["momentum"], 0.0,
                    1e-15, "0 (round-off; pass <= 1e-15)"),
        CheckResult(name, "largest |v - v of contact/pair.py's closed form| / speed",
                    worst["closed"], 0.0, 1e-13, "0 (round-off; pass <= 1e-13)"),
        CheckResult(name, "largest |e - e_ref| against solve_ivp (DOP853, rtol 1e-12)",
                    worst["reference"], 0.0, 1e-10,
                    "0 (to the reference's tolerance; pass <= 1e-10)"),
    ]


CRADLE_RESTITUTION = 0.9
"""``e_N`` of the Newton's cradle check (1)."""


@register("newtons-cradle", "a head-on chain of equal particles in the engine: the momentum "
          "passed along against the soft-sphere chain's closed form ((1 + e) / 2)^(n - 1)")
def _check_newtons_cradle(quick: bool, out: Path | None) -> list[CheckResult]:
    from particle_erosion.granular import cradle_closed_form, pair_simulation

    e, d = CRADLE_RESTITUTION, 20e-6
    n = 5 if quick else 12
    gap = 0.5 * d
    x = np.stack([1e-4 + np.arange(n) * (d + gap), np.full(n, 0.5e-3)], axis=1)
    v = np.zeros((n, 2))
    v[0, 0] = 1.0
    sim = pair_simulation("granular_gas", x, v, [
        "domain.left=outlet", "domain.right=outlet", "domain.bottom=outlet",
        "domain.top=outlet", f"collisions.restitution={e}",
        "collisions.max_overlap_fraction=0.01"])
    pairs = sim.stepper.pairs
    while not (pairs.events and pairs.table()["particle_b"].max() == n - 1):
        sim.step()
    t = pairs.table()
    passed = -t["w_in_x"] / ((1.0 + e) / 2.0) ** np.arange(t["w_in_x"].size)
    name = "newtons-cradle"
    return [
        CheckResult(name, "velocity of the last particle / closed form - 1",
                    float(sim.p.v[-1, 0] / cradle_closed_form(n, e) - 1.0), -1e-14, 1e-14,
                    "0 (round-off; pass within 1e-14)",
                    note=f"{n} particles of {d:g} m, gaps {gap:g} m, e_N = {e}, the first "
                         "particle at 1 m/s"),
        CheckResult(name, "largest |approach speed of collision k / ((1 + e) / 2)^k - 1|",
                    float(np.abs(passed - 1.0).max()), 0.0, 1e-14,
                    "0 (round-off; pass <= 1e-14)"),
        CheckResult(name, "collisions of the first pass, binary (exact)",
                    float(t["sub_stepped"].size - t["sub_stepped"].sum()), n - 1, n - 1,
                    f"{n - 1}"),
        CheckResult(name, "relative change of the momentum", abs(float(sim.p.v[:, 0].sum())
                                                                 - 1.0), 0.0, 1e-14,
                    "0 (round-off; pass <= 1e-14)"),
    ]


HAFF_RESTITUTION = 0.9
"""``e_N`` of the Haff's-law check (1; ``e_T = 1``, the case's)."""


def haff_cooling(n: int, box: float, periods: float, seed: int = 3) -> dict:
    """A granular gas of ``n`` disks (the ``granular_gas`` case, its diameter) in a periodic
    box of side ``box`` (m), run for ``periods`` Haff times: the temperatures against Haff's
    law, and the collision frequency and loss per collision against their kinetic-theory
    values (:mod:`particle_erosion.granular`). Returns ``t`` (in Haff times), ``ratio``
    (``T / T_Haff``), ``frequency`` (collisions counted / predicted from the measured ``T``),
    ``loss`` (energy lost per collision / ``(1 - e^2) T``), ``phi``, ``chi``, ``tau``,
    ``collisions``, ``sub_stepped``, ``errors``."""
    from particle_erosion import granular as gr
    from particle_erosion.config import load_run_config

    cfg, _ = load_run_config("granular_gas", [f"domain.x=[0.0, {box!r}]",
                                              f"domain.y=[0.0, {box!r}]",
                                              f"injection.parcels={n}", f"run.seed={seed}"])
    sim = gr.filled_simulation(cfg)  # the case's own gas (injection.kind = 'fill')
    m = sim.p.mass
    d = float(sim.p.diameter[0])
    phi = n * math.pi * d * d / 4.0 / box**2
    t0 = gr.granular_temperature(sim.p.v, m)
    tau = gr.haff_time_2d(HAFF_RESTITUTION, n / box**2, d, t0, float(m[0]), phi)
    recs = gr.run_to(sim, periods * tau, tau / 8.0,
                     lambda s: (s.state.time, gr.granular_temperature(s.p.v, m)))
    ts = np.array([r[0] for r in recs])
    temps = np.array([r[1] for r in recs])
    tab = sim.stepper.pairs.table()
    grid = np.linspace(0.0, ts[-1], 400)
    omega = np.array([gr.collision_frequency_2d(n / box**2, d, tt, float(m[0]), phi)
                      for tt in np.interp(grid, ts, temps)])
    ended = tab["t_end"] <= ts[-1]
    predicted = float(np.trapezoid(0.5 * n * omega, grid))
    t_onset = np.interp(tab["t_onset"][ended], ts, temps)
    loss = float(np.mean(tab["work_normal"][ended] / ((1.0 - HAFF_RESTITUTION**2) * t_onset)))
    return {"t": ts / tau, "ratio": temps / gr.haff_temperature(ts, t0, tau),
            "frequency": float(ended.sum()) / predicted, "loss": loss, "phi": phi,
            "chi": gr.enskog_factor_2d(phi), "tau": tau, "collisions": int(ended.sum()),
            "sub_stepped": int(tab["sub_stepped"].sum()), "errors": len(sim.state.errors)}


@register("haff-cooling", "a granular gas cooling in a periodic box (engine pair contacts, no "
          "gas, no walls) against Haff's law T0 / (1 + t / tau)^2")
def _check_haff_cooling(quick: bool, out: Path | None) -> list[CheckResult]:
    n, box, periods = (400, 1e-3, 1.0) if quick else (1600, 2e-3, 4.0)
    h = haff_cooling(n, box, periods)
    name = "haff-cooling"
    at_tau = float(np.interp(1.0, h["t"], h["ratio"]))
    note = (f"{n} disks of 20 um, area fraction {h['phi']:.3f}, Enskog factor {h['chi']:.3f} "
            f"(Henderson), e_N = {HAFF_RESTITUTION}, e_T = 1, tau = {h['tau']:.3g} s; "
            f"{h['collisions']} collisions, {h['sub_stepped']} sub-stepped")
    res = [
        CheckResult(name, "T / T_Haff at t = tau", at_tau, 0.9, 1.1,
                    "1 (pass within 10 %: finite N, the velocity distribution's departure "
                    "from Maxwell's, correlations; docs/pair_contacts.md)", note=note),
        CheckResult(name, "collisions / Enskog's count (measured T)", h["frequency"], 0.9,
                    1.1, "1 (pass within 10 %)"),
        CheckResult(name, "energy lost per collision / ((1 - e^2) T)", h["loss"], 0.9, 1.1,
                    "1 (pass within 10 %)"),
        CheckResult(name, "particles in error", float(h["errors"]), 0.0, 0.0, "0"),
    ]
    if periods > 1.0:
        res.append(CheckResult(
            name, f"T / T_Haff at t = {periods:g} tau", float(h["ratio"][-1]), 0.8, 1.25,
            "1; departs upward as the gas clusters and shears at late times (pass within "
            "0.8 to 1.25)"))
    return res


@register("cluster-order", "three bodies in contact at once in the engine (sub-stepped): "
          "velocity error against solve_ivp and its order in the sub-step")
def _check_cluster_order(quick: bool, out: Path | None) -> list[CheckResult]:
    from particle_erosion.contact.pair import PairContactLaw
    from particle_erosion.granular import pair_simulation, run_to, three_body_reference
    from particle_erosion.restitution import ConstantRestitution

    e, d = 0.8, 20e-6
    centre = np.array([0.5e-3, 0.5e-3])
    x = np.array([[0.0, 0.0], [1.05 * d, 0.0], [2.1 * d + 0.2e-6, 0.0]]) + centre
    v = np.array([[2.0, 0.0], [0.0, 0.0], [-1.0, 0.0]])
    t_end = 30e-6
    steps = (30.0, 60.0, 120.0) if quick else (15.0, 30.0, 60.0, 120.0, 240.0)
    errs = []
    ref = None
    for spc in steps:
        sim = pair_simulation("granular_gas", x, v, [
            "domain.left=outlet", "domain.right=outlet", "domain.bottom=outlet",
            "domain.top=outlet", f"collisions.restitution={e}",
            "collisions.max_overlap_fraction=0.1", f"contact.steps_per_contact={spc}"])
        run_to(sim, t_end, t_end)
        if ref is None:
            law = PairContactLaw(restitution=ConstantRestitution(e, e))
            ref = three_body_reference(x[:, 0] - centre[0], v[:, 0], d, float(sim.p.mass[0]),
                                       law, t_end)
        errs.append(float(np.abs(sim.p.v[:, 0] - ref).max() / np.abs(v).max()))
    order = observed_order([1.0 / s for s in steps], errs)
    name = "cluster-order"
    return [
        CheckResult(name, "observed order of the velocity error in h = t_col / N", order,
                    1.8, 2.2, "2 (velocity Verlet; pass 1.8 to 2.2)",
                    note=f"A at 2 m/s -> B at rest <- C at -1 m/s, e_N = {e}; N = "
                         f"{list(steps)}: errors {[f'{x:.2e}' for x in errs]}"),
        CheckResult(name, f"velocity error at N = {steps[-1]:g} / speed", errs[-1], 0.0,
                    1e-4, "0 (pass <= 1e-4)"),
    ]


def pressed_case_dict(steps_per_contact: float = 30.0,
                      origin: Sequence[float] = (0.5e-3, 0.1e-3)) -> dict:
    """The engine's case of :func:`~particle_erosion.wall_cluster_reference.
    pressed_against_wall_case` (its settings), as a case file's tables: a plate ``y = origin_y``
    (a polyline segment 0.4 mm long, centred on ``x = origin_x``) in a vacuum box with open
    sides, 20 um quartz, ``collisions.enabled`` with ``mp``, ``e = 0.9, 0.9``, overlap 0.1; the
    wall's ``mp``, ``e = 0.6, 0.8``, overlap 0.1; ``contact.steps_per_contact =
    steps_per_contact``. The two particles are placed by hand
    (:func:`~particle_erosion.granular.pair_simulation` with the case's ``x0``, ``v0``)."""
    from particle_erosion import wall_cluster_reference as wcr

    ox, oy = (float(c) for c in origin)
    pair_en, pair_et = wcr.PRESSED_PAIR_RESTITUTION
    wall_en, wall_et = wcr.PRESSED_WALL_RESTITUTION
    return {
        "name": "wall_cluster",
        "description": "Verification: a body pressed onto a plate by another (wall-cluster-order)",
        "run": {"end_time": wcr.PRESSED_END_TIME, "diameter_fraction_per_step": 0.25},
        "domain": {"x": [0.0, 1.0e-3], "y": [0.0, 1.0e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": wcr.PRESSED_DENSITY, "diameter": {
            "distribution": "constant", "value": wcr.PRESSED_DIAMETER}},
        "injection": {"mass_flow_rate": 1.0, "position": [ox, 0.5e-3], "width": 0.2e-3,
                      "velocity": [0.0, -wcr.PRESSED_SPEED_A], "parcels": 2},
        "contact": {"closure": "mp", "restitution": f"{wall_en!r},{wall_et!r}",
                    "max_overlap_fraction": wcr.PRESSED_OVERLAP_FRACTION,
                    "steps_per_contact": float(steps_per_contact)},
        "collisions": {"enabled": True, "closure": "mp",
                       "restitution": f"{pair_en!r},{pair_et!r}",
                       "max_overlap_fraction": wcr.PRESSED_OVERLAP_FRACTION},
        "walls": [{"type": "polyline", "name": "plate",
                   "points": [[ox - 0.2e-3, oy], [ox + 0.2e-3, oy]]}],
    }


def pressed_case_config(steps_per_contact: float = 30.0,
                        origin: Sequence[float] = (0.5e-3, 0.1e-3)):
    """:func:`pressed_case_dict` validated as a case file is (a
    :class:`~particle_erosion.config.CaseConfig`); raises ``ValueError`` (pydantic's
    ``ValidationError``) where the engine refuses walls with pair contacts."""
    from particle_erosion.config import CaseConfig

    return CaseConfig.model_validate(pressed_case_dict(steps_per_contact, origin))


def _first_error(err: Exception) -> str:
    """The message of an error on one line: a pydantic ``ValidationError``'s first message,
    else ``str(err)``."""
    errors = getattr(err, "errors", None)
    text = errors()[0]["msg"] if callable(errors) and errors() else str(err)
    return " ".join(str(text).split())


@register("wall-cluster-order", "a body pressed onto a plate by another in the engine (a "
          "cluster with a wall member): velocity error against solve_ivp and its order")
def _check_wall_cluster_order(quick: bool, out: Path | None) -> list[CheckResult]:
    """The engine on :func:`~particle_erosion.wall_cluster_reference.pressed_against_wall_case`
    (:func:`pressed_case_config`) at ``contact.steps_per_contact`` 15 to 240 against its
    ``solve_ivp`` reference: the largest velocity error at the end over the speed, and its
    order. Needs walls with pair contacts in the engine (issue 15, W7's branch): where the case
    is refused, one failed record says so."""
    from particle_erosion import wall_cluster_reference as wcr
    from particle_erosion.granular import pair_simulation, run_to

    name = "wall-cluster-order"
    origin = (0.5e-3, 0.1e-3)
    case = wcr.pressed_against_wall_case(origin=origin)
    steps = (15.0, 30.0, 60.0) if quick else (15.0, 30.0, 60.0, 120.0, 240.0)
    errs: list[float] = []
    ref = None
    for spc in steps:
        try:
            sim = pair_simulation(pressed_case_config(spc, origin), case.x0, case.v0)
            run_to(sim, case.t_end, case.t_end)
        except (ValueError, InputError) as err:
            return [CheckResult(name, "observed order of the velocity error in h = t_col / N",
                                math.nan, 1.8, 2.2, "2 (velocity Verlet)",
                                note=f"the engine refuses the case: {_first_error(err)}")]
        if ref is None:
            ref = case.integrate().v
        errs.append(float(np.abs(sim.p.v - ref).max() / wcr.PRESSED_SPEED_A))
    order = observed_order([1.0 / s for s in steps], errs)
    return [
        CheckResult(name, "observed order of the velocity error in h = t_col / N", order,
                    1.8, 2.2, "2 (velocity Verlet; pass 1.8 to 2.2)",
                    note=f"A at {wcr.PRESSED_SPEED_A:g} m/s onto B at {wcr.PRESSED_SPEED_B:g} "
                         f"m/s onto a plate, B pressed between them; N = {list(steps)}: "
                         f"errors {[f'{x:.2e}' for x in errs]}"),
        CheckResult(name, f"velocity error at N = {steps[-1]:g} / speed", errs[-1], 0.0,
                    1e-4, "0 (pass <= 1e-4)"),
    ]
