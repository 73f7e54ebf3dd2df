"""A jet of real particles onto a flat plate with pair contacts on: what the pair phase counts.

For each mass flow given (kg/s), a jet of 20 um quartz at 10 m/s, 0.2 mm wide, onto a plate
0.4 mm below the injector, in a vacuum, with ``collisions.enabled = true`` (pair ``e = 0.9``,
wall ``0.6,0.8``, overlap limit 0.1 of the diameter for both): prints the wall events, the
pair contacts (sub-stepped among them), the pairs found overlapping (``late_onsets``) and the
binary contacts that could reach the wall (``near_wall``), ``docs/pair_contacts.md``:

    python benchmarks/pairs_jet_plate.py --parcels 400 1e-6 1e-5
    python benchmarks/pairs_jet_plate.py --parcels 400 --closing-speed 10 1e-6 1e-5
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from particle_erosion.config import CaseConfig
from particle_erosion.simulation import Simulation

DIAMETER = 20e-6
"""Particle diameter (m)."""
DENSITY = 2650.0
"""Particle density (kg/m^3)."""
SPEED = 10.0
"""Jet speed (m/s)."""
WIDTH = 0.2e-3
"""Jet width (m)."""
ENERGY_GAIN_TOL = 1e-9
"""A pair contact whose relative speed leaves more than this fraction above its approach
speed made energy (every contact of the spring-dashpot loses it)."""


def jet_case(mass_flow: float, parcels: int, fraction: float = 0.25,
             closing_speed: float = 0.0) -> CaseConfig:
    """The jet onto the plate ``y = 0`` at ``mass_flow`` (kg/s), ``parcels`` particles, pair
    contacts closed from at least ``closing_speed`` (m/s, ``[collisions].closing_speed``)."""
    return CaseConfig.model_validate({
        "domain": {"x": [-1.0e-3, 1.0e-3], "y": [-0.2e-3, 1.0e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": DENSITY,
                      "diameter": {"distribution": "constant", "value": DIAMETER}},
        "injection": {"position": [0.0, 0.4e-3], "width": WIDTH, "velocity": [0.0, -SPEED],
                      "parcels": parcels, "mass_flow_rate": mass_flow},
        "contact": {"restitution": "0.6,0.8", "max_overlap_fraction": 0.1},
        "collisions": {"enabled": True, "restitution": "0.9", "max_overlap_fraction": 0.1,
                       "closing_speed": closing_speed},
        "run": {"diameter_fraction_per_step": fraction, "trajectories": 0},
        "walls": [{"type": "polyline", "name": "plate",
                   "points": [[-0.9e-3, 0.0], [0.9e-3, 0.0]]}],
    })


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mass_flow", type=float, nargs="+", help="mass flows (kg/s)")
    ap.add_argument("--parcels", type=int, default=400)
    ap.add_argument("--closing-speed", type=float, default=0.0,
                    help="collisions.closing_speed (m/s; 0: none)")
    args = ap.parse_args()
    mass = DENSITY * math.pi / 6.0 * DIAMETER**3
    for mdot in args.mass_flow:
        sim = Simulation(jet_case(mdot, args.parcels, closing_speed=args.closing_speed))
        t0 = time.perf_counter()
        sim.run()
        pp = sim.stepper.pairs
        tab = pp.table()
        fraction = mdot / mass / (WIDTH * SPEED) * math.pi * DIAMETER**2 / 4.0
        print(f"mass flow {mdot:g} kg/s, area fraction in the jet {fraction:.3g}: "
              f"{sim.state.step} steps, {len(sim.events)} wall events, "
              f"{len(tab['t_onset'])} pair contacts ({int(tab['sub_stepped'].sum())} "
              f"sub-stepped), late onsets {pp.late_onsets}, near a wall {pp.near_wall}, "
              f"errors {len(sim.state.errors)} ({time.perf_counter() - t0:.1f} s)")
        ev = sim.events.columns()
        speed_in = np.hypot(ev["vx_in"], ev["vy_in"]) if len(sim.events) else np.zeros(1)
        w_in = np.hypot(tab["w_in_x"], tab["w_in_y"])
        w_out = np.hypot(tab["w_out_x"], tab["w_out_y"])
        sub = tab["sub_stepped"] == 1
        gained = int(np.sum(w_out > w_in * (1.0 + ENERGY_GAIN_TOL)))
        print(f"  sanity: {sim.state.exits.get('bottom', 0)} particles through the plate (out "
              f"by the bottom side), fastest wall impact {speed_in.max():.3g} m/s (jet "
              f"{SPEED:g}), pair contacts leaving faster than they came {gained} "
              f"({int(np.sum(sub & (w_out > w_in * (1.0 + ENERGY_GAIN_TOL))))} sub-stepped), "
              f"largest pair overlap {tab['max_overlap'].max(initial=0.0) / DIAMETER:.3g} d")
        injected = sim.stepper.next_inject
        e_in = injected * 0.5 * mass * SPEED**2
        e_out = 0.5 * float(np.sum(sim.p.mass[:injected] * np.sum(sim.p.v[:injected] ** 2, 1)))
        worked = float(np.sum(ev["work_normal"]) + np.sum(ev["work_tangential"])
                       + np.sum(tab["work_normal"]) + np.sum(tab["work_tangential"]))
        print(f"  energy: kinetic in {e_in:.4e} J = out {e_out:.4e} J + contact works "
              f"{worked:.4e} J + ({(e_in - e_out - worked) / e_in:+.2e} of what came in)")
        made_p = tab["work_normal"] < 0.0
        made_w = ev["work_normal"] < 0.0
        print(f"  contacts that made energy (normal work < 0; a spring-dashpot contact from "
              f"zero overlap to zero overlap only takes it): {int(made_p.sum())} pair contacts "
              f"({float(-tab['work_normal'][made_p].sum()):.3e} J), {int(made_w.sum())} wall "
              f"events ({float(-ev['work_normal'][made_w].sum()):.3e} J)")


if __name__ == "__main__":
    main()
