r"""Why Eq. 14 at the walls stalls cascade particles: the closed form's prediction against a run.

In the cascade's stagnant air, a wall impact that sticks under Eq. 14 (``e_T = 0`` where
``mu_f J >= v0t``, steeper than about 69 deg at ``mu_f = 0.3``) sends the particle back along
the wall's normal with ``e_N v0n`` and no tangential speed. Across a blade passage that
straight path meets the facing blade steeply again, so it sticks again: the particle bounces
between the two blades, losing ``1 - e_N`` (about 3/4) of its speed at each impact, until the
drag stops it in flight (Schiller-Naumann, about 0.25 mm from 0.02 m/s) short of the wall.

This script predicts that from a run's own event table without the engine: from each
particle's first impact whose Eq. 14 closed form sticks (``e_t_target == 0``), it takes the
impact's inbound velocity, normal and position, rebounds it with the closed forms (Grant &
Tabakoff's ``e_N`` and Eq. 14's ``e_T``, ``contact.coulomb.coulomb_restitution_scalar``) and
flies it in a straight line (stagnant gas, no gravity) with the drag's stopping distance,
casting the centre against the walls (segments widened by the radius, the periodic images
included) until it leaves through the inlet or outlet or stops in flight. It prints the
predicted and the run's stalled counts and their overlap:

    particle-erosion run cascade --set contact.tangential=coulomb \
        --set contact.friction_coefficient=0.3 --out /tmp/c --quiet --no-figures
    python benchmarks/coulomb_stalls.py /tmp/c/run.h5
"""

from __future__ import annotations

import argparse
import json
import math

import h5py
import numpy as np

from particle_erosion.contact.coulomb import coulomb_restitution_scalar
from particle_erosion.contact.model import ContactModel
from particle_erosion.gas.drag import drag_rate
from particle_erosion.restitution import grant_tabakoff_restitution

MAX_BOUNCES = 60
"""Most impacts followed per particle (a trapped one stops after about 6)."""
TOUCH_FLOOR = 1e-9
"""Shortest flight (m) to a touch: the wall just left is not touched again."""
SPEED_GRID = np.geomspace(1e-6, 200.0, 4000)
"""Speeds (m/s) of the stopping-distance table."""


def stopping_table(diameter: float, density: float, gas_density: float, viscosity: float,
                   law: str) -> np.ndarray:
    """Distance (m) a particle at each of :data:`SPEED_GRID` flies in still gas before it
    stops: ``int_0^v dv / rate(v)`` (``m dv/dt = -m rate v``, so ``dv/ds = -rate``)."""
    rate = np.array([drag_rate(law, float(s), diameter, density, gas_density, viscosity)
                     for s in SPEED_GRID])
    inv = 1.0 / rate
    dist = np.concatenate(([SPEED_GRID[0] * inv[0]],
                           0.5 * (inv[1:] + inv[:-1]) * np.diff(SPEED_GRID)))
    return np.cumsum(dist)


def speed_after(table: np.ndarray, speed: float, distance: float) -> float:
    """Speed (m/s) after ``distance`` (m) of straight flight in still gas (0: it stops)."""
    left = np.interp(speed, SPEED_GRID, table) - distance
    return 0.0 if left <= table[0] else float(np.interp(left, table, SPEED_GRID))


def first_hit(p: np.ndarray, u: np.ndarray, a: np.ndarray, b: np.ndarray, r: float):
    """First touch of a centre at ``p`` moving along the unit ``u`` with the segments
    ``(a, b)`` widened by ``r``: ``(s, normal)`` (distance, m, and the wall's outward normal
    at the touch), ``(inf, None)`` if none."""
    ab = b - a
    length = np.hypot(ab[:, 0], ab[:, 1])
    t = ab / length[:, None]
    n = np.stack([-t[:, 1], t[:, 0]], axis=1)
    rel = p - a
    h = rel[:, 0] * n[:, 0] + rel[:, 1] * n[:, 1]
    un = u[0] * n[:, 0] + u[1] * n[:, 1]
    best, normal = math.inf, None
    for side in (1.0, -1.0):  # the face at +-r from the segment, approached from its side
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (side * r - h) / un
        along = (rel[:, 0] + s * u[0]) * t[:, 0] + (rel[:, 1] + s * u[1]) * t[:, 1]
        ok = (s > TOUCH_FLOOR) & (side * un < 0.0) & (along >= 0.0) & (along <= length)
        if ok.any():
            k = np.argmin(np.where(ok, s, np.inf))
            if s[k] < best:
                best, normal = float(s[k]), side * n[k]
    for q in (a, b):  # the ends (vertices): circles of radius r
        w = p - q
        bq = w @ u
        disc = bq * bq - ((w * w).sum(axis=1) - r * r)
        with np.errstate(invalid="ignore"):
            s = -bq - np.sqrt(disc)
        ok = (disc > 0.0) & (s > TOUCH_FLOOR)
        if ok.any():
            k = np.argmin(np.where(ok, s, np.inf))
            if s[k] < best:
                c = p + s[k] * u - q[k]
                best, normal = float(s[k]), c / np.hypot(*c)
    return best, normal


def follow(p, vel, normal, mass, diameter, model, mu, table, a, b, x_lo, x_hi):
    """Rebound of an impact and the flight after, impact by impact: ``'exit'`` or
    ``'stall'`` and the number of impacts followed."""
    r = 0.5 * diameter
    for bounce in range(MAX_BOUNCES):
        v0n = -float(vel @ normal)
        tang = vel + v0n * normal
        v0t = float(np.hypot(*tang))
        if v0n <= 0.0:
            return "exit", bounce
        c = model.constants_arrays(mass, diameter, v0n, v0t)
        e_n = float(grant_tabakoff_restitution(math.atan2(v0n, v0t))[0])
        e_t = coulomb_restitution_scalar(v0n, v0t, float(c["psi_n"]), float(c["omega_n"]), mu)
        vel = e_n * v0n * normal + e_t * tang
        speed = float(np.hypot(*vel))
        u = vel / speed
        s_hit, n_hit = first_hit(p, u, a, b, r)
        s_out = math.inf
        if u[0] > 0.0:
            s_out = (x_hi - p[0]) / u[0]
        elif u[0] < 0.0:
            s_out = (x_lo - p[0]) / u[0]
        s_stop = float(np.interp(speed, SPEED_GRID, table))
        if s_stop < min(s_hit, s_out):
            return "stall", bounce + 1
        if s_out < s_hit:
            return "exit", bounce + 1
        p = p + s_hit * u
        vel = speed_after(table, speed, s_hit) * u
        normal = n_hit
    return "stall", MAX_BOUNCES


def main(argv: list[str] | None = None) -> int:
    """Predict the stalled particles of a run.h5 and compare them with the run's."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_h5")
    ap.add_argument("--list", type=int, default=0, metavar="N",
                    help="also print up to N particle numbers of each disagreement")
    args = ap.parse_args(argv)
    with h5py.File(args.run_h5, "r") as f:
        cfg = json.loads(f.attrs["config_json"])
        ev = {k: f["events"][k][:] for k in ("particle", "e_t_target", "vx_in", "vy_in", "nx",
                                              "ny", "x_onset", "y_onset")}
        status = f["particles/status"][:]
        speed = np.hypot(*f["particles/v"][:].T)
        mass, diam = f["particles/mass"][:], f["particles/diameter"][:]
        a, b = f["walls/a"][:], f["walls/b"][:]
    gas, dom, con = cfg["gas"], cfg["domain"], cfg["contact"]
    if gas["model"] != "stagnant" or any(gas["gravity"]) or con["tangential"] != "coulomb":
        raise SystemExit("the prediction takes a stagnant gas, no gravity and coulomb walls")
    mu = float(con["friction_coefficient"])
    model = ContactModel(closure=con["closure"],
                         max_overlap_fraction=con["max_overlap_fraction"])
    period = dom["y"][1] - dom["y"][0]
    a_all = np.concatenate([a + [0.0, k * period] for k in (-1, 0, 1)])
    b_all = np.concatenate([b + [0.0, k * period] for k in (-1, 0, 1)])
    stalled_run = set(np.flatnonzero((status == 1) & (speed < cfg["run"]["stall_speed"])))
    sticking = np.flatnonzero(ev["e_t_target"] == 0.0)
    first = {}
    for k in sticking:
        first.setdefault(int(ev["particle"][k]), int(k))
    tables = {}
    predicted, bounces = set(), []
    for i, k in first.items():
        d, m = float(diam[i]), float(mass[i])
        rho = m / (math.pi / 6.0 * d**3)
        key = (d, rho)
        if key not in tables:
            tables[key] = stopping_table(d, rho, gas["density"], gas["viscosity"],
                                         gas["drag_law"])
        p = np.array([ev["x_onset"][k], ev["y_onset"][k]])
        vel = np.array([ev["vx_in"][k], ev["vy_in"][k]])
        n = np.array([ev["nx"][k], ev["ny"][k]])
        fate, nb = follow(p, vel, n, m, d, model, mu, tables[key], a_all, b_all,
                          dom["x"][0], dom["x"][1])
        if fate == "stall":
            predicted.add(i)
            bounces.append(nb)
    both = predicted & stalled_run
    print(f"particles with a sticking impact (Eq. 14 closed form e_T = 0): {len(first)}")
    print(f"stalled in the run: {len(stalled_run)}; predicted: {len(predicted)}; both: "
          f"{len(both)}; run only: {len(stalled_run - predicted)}; predicted only: "
          f"{len(predicted - stalled_run)}")
    if args.list:
        print("run only:", sorted(map(int, stalled_run - predicted))[:args.list])
        print("predicted only:", sorted(predicted - stalled_run)[:args.list])
    if bounces:
        print(f"impacts followed to the stall: median {int(np.median(bounces))}, "
              f"max {max(bounces)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
