"""A jet of real particles onto a flat plate with pair contacts on: what the pair phase counts.

For each mass flow given (kg/s), a jet of 20 um quartz at 10 m/s, 0.2 mm wide, onto a plate
0.4 mm below the injector, in a vacuum, with ``collisions.enabled = true`` (pair ``e = 0.9``,
wall ``0.6,0.8``, overlap limit 0.1 of the diameter for both): prints the wall events, the
pair contacts (sub-stepped among them), the pairs found overlapping (``late_onsets``) and the
binary contacts that could reach the wall (``near_wall``), ``docs/pair_contacts.md``:

    python benchmarks/pairs_jet_plate.py --parcels 400 1e-6 1e-5
"""

from __future__ import annotations

import argparse
import math
import time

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


def jet_case(mass_flow: float, parcels: int, fraction: float = 0.25) -> CaseConfig:
    """The jet onto the plate ``y = 0`` at ``mass_flow`` (kg/s), ``parcels`` particles."""
    return CaseConfig.model_validate({
        "domain": {"x": [-1.0e-3, 1.0e-3], "y": [-0.2e-3, 1.0e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": DENSITY,
                      "diameter": {"distribution": "constant", "value": DIAMETER}},
        "injection": {"position": [0.0, 0.4e-3], "width": WIDTH, "velocity": [0.0, -SPEED],
                      "parcels": parcels, "mass_flow_rate": mass_flow},
        "contact": {"restitution": "0.6,0.8", "max_overlap_fraction": 0.1},
        "collisions": {"enabled": True, "restitution": "0.9", "max_overlap_fraction": 0.1},
        "run": {"diameter_fraction_per_step": fraction, "trajectories": 0},
        "walls": [{"type": "polyline", "name": "plate",
                   "points": [[-0.9e-3, 0.0], [0.9e-3, 0.0]]}],
    })


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mass_flow", type=float, nargs="+", help="mass flows (kg/s)")
    ap.add_argument("--parcels", type=int, default=400)
    args = ap.parse_args()
    mass = DENSITY * math.pi / 6.0 * DIAMETER**3
    for mdot in args.mass_flow:
        sim = Simulation(jet_case(mdot, args.parcels))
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


if __name__ == "__main__":
    main()
