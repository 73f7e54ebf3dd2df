"""Restitution of the ``exact`` contact integrator on a blade's leading edge, against a finely
sub-stepped velocity-Verlet reference.

On a curved wall the contact normal turns during the contact, so the closed-form pieces of the
``exact`` integrator (normal frozen over ``t_col / steps_per_contact``, re-evaluated between
pieces) are no longer exact. This script fires single 40 um quartz particles at 76.2 m/s
(vacuum, constant targets e_N = 0.6, e_T = 0.8) horizontally at the leading edge of the
cascade's rotor blade (NACA 6405, chord 1 mm, 101 points per side, angle of attack -42 deg) at
several heights around the nose, and compares the recovered restitution (against the onset
normal) and the works with the reference (:mod:`particle_erosion.contact.verlet_reference`),
whose own convergence is shown by two sub-step counts.

    .venv/bin/python benchmarks/leading_edge_restitution.py [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from particle_erosion.config import CaseConfig
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.verlet_reference import verlet_contact
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.simulation import Simulation

D = 40e-6
RHO = 2650.0
SPEED = 76.2
LE = (-0.75e-3, 0.0)
TARGETS = (0.6, 0.8)
OFFSETS = (-15e-6, -8e-6, -3e-6, 0.0, 3e-6, 8e-6, 15e-6, 25e-6)
"""Heights (m) of the paths above the leading edge (also tests/test_reference_curved_walls.py's)."""


def case(y0: float, steps_per_contact: float) -> CaseConfig:
    return CaseConfig.model_validate({
        "name": "le",
        "domain": {"x": [-1.0e-3, 0.5e-3], "y": [-0.5e-3, 1.0e-3], "left": "inlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": [-0.95e-3, y0], "width": 1e-12, "velocity": [SPEED, 0.0],
                      "parcels": 1, "mass_flow_rate": 1e-9},
        "contact": {"restitution": f"{TARGETS[0]},{TARGETS[1]}",
                    "steps_per_contact": steps_per_contact},
        "run": {"trajectories": 0, "stall_speed": 0.0},
        "walls": [{"type": "naca", "name": "rotor", "code": "6405", "chord": 1e-3,
                   "angle_deg": -42.0, "leading_edge": list(LE), "points": 101}],
    })


def exact_event(y0: float, n: float):
    sim = Simulation(case(y0, n))
    sim.run(max_steps=100_000)
    ev = sim.events.columns()
    out = {k: float(ev[k][0]) for k in ("e_n", "e_t", "work_normal", "work_tangential")}
    out["v_out"] = [float(ev["vx_out"][0]), float(ev["vy_out"][0])]
    return out, sim


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json")
    args = ap.parse_args()
    model = ContactModel(closure="mp", restitution=ConstantRestitution(*TARGETS))
    offsets = np.array(OFFSETS)
    rows = []
    t0 = time.perf_counter()
    print(f"# {D * 1e6:g} um at {SPEED} m/s into the LE of a NACA 6405 blade (chord 1 mm, "
          f"-42 deg), vacuum, targets e_N={TARGETS[0]}, e_T={TARGETS[1]}")
    print("# per N: relative error of e_n, of e_t, and |v_out - v_out,ref| / |v_in| (%)")
    print(f"{'y0 (um)':>8} {'ref e_n':>9} {'ref e_t':>9} {'ref drift':>10} "
          + " ".join(f"{'exact N=' + str(n):>30}" for n in (10, 30, 100)))
    for dy in offsets:
        y0 = LE[1] + dy
        sim = exact_event(y0, 30)[1]
        walls = sim.walls.collision
        refs = [verlet_contact(walls, (-0.95e-3, y0), (SPEED, 0.0), D, RHO, model, n_sub=n)
                for n in (4000, 8000)]
        ref = refs[1]
        drift = max(abs(refs[0].e_n - ref.e_n), abs(refs[0].e_t - ref.e_t))
        row = {"y0_m": float(y0), "ref_e_n": ref.e_n, "ref_e_t": ref.e_t, "ref_drift": drift,
               "ref_work_n": ref.work_normal, "ref_work_t": ref.work_tangential}
        cells = []
        for n in (10, 30, 100):
            ex, _ = exact_event(y0, n)
            err_n = (ex["e_n"] - ref.e_n) / ref.e_n
            err_t = (ex["e_t"] - ref.e_t) / ref.e_t
            err_v = float(np.hypot(*(np.array(ex["v_out"]) - ref.v_out))) / SPEED
            row[f"exact_{n}"] = ex | {"err_e_n": err_n, "err_e_t": err_t, "err_v": err_v}
            cells.append(f"{100 * err_n:+8.3f} {100 * err_t:+8.3f} {100 * err_v:8.4f}")
        rows.append(row)
        print(f"{dy * 1e6:8.1f} {ref.e_n:9.5f} {ref.e_t:9.5f} {drift:10.2e} " + " ".join(
            f"{c:>30}" for c in cells))
    worst = {n: max(max(abs(r[f"exact_{n}"]["err_e_n"]), abs(r[f"exact_{n}"]["err_e_t"]))
                    for r in rows) for n in (10, 30, 100)}
    print("# largest |error| of exact against the reference, e_n or e_t: " + ", ".join(
        f"N={n}: {100 * w:.3f} %" for n, w in worst.items()))
    worst_v = {n: max(r[f"exact_{n}"]["err_v"] for r in rows) for n in (10, 30, 100)}
    print("# largest rebound-velocity error / impact speed: " + ", ".join(
        f"N={n}: {100 * w:.4f} %" for n, w in worst_v.items()))
    print(f"# {time.perf_counter() - t0:.1f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "worst": worst, "worst_velocity": worst_v}, f, indent=2)


if __name__ == "__main__":
    main()
