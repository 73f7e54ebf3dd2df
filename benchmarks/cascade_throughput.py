"""Throughput of the ensemble engine on the cascade: particle-steps and impacts per second.

Runs the built-in ``cascade`` case (NACA 6405 rotor-stator, 40 um quartz at 76.2 m/s,
stagnant air) with N parcels released at once (``injection.parcel_rate = 1e11``: all enter
within a few steps), and prints the engine's wall time,
time steps, particle-steps (the sum over steps of the particles in the domain), impacts, and
the two rates, with the contact pieces per impact (the events' ``steps``: each piece is one
pass of the scalar path's contact code). The Numba kernels are compiled (or loaded from the
cache) by one warm-up step (``run(max_steps=1)``, the path the timed run takes) that is not
timed. One process; pin it with ``taskset -c 0`` to measure one core. ``--profile`` prints
where the Numba run's time goes on the Python side (cProfile; the compiled call is one line
of it).

Optionally runs the LAMMPS peer (``../shared/peers/lammps/bench.py``: dilute spheres between
two planar walls, dt = t_col/60) in the same sitting, if its venv exists.

    taskset -c 0 .venv/bin/python benchmarks/cascade_throughput.py [--parcels 100000]
        [--no-peer] [--profile] [--no-blades | --flat-wall] [--set KEY=VALUE]
        [--json out.json]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import subprocess
import time
from pathlib import Path

from particle_erosion.config import load_run_config
from particle_erosion.simulation import Simulation

PEER = Path(__file__).resolve().parents[2] / "shared" / "peers" / "lammps"


FAR_WALL = {"type": "polyline", "name": "far", "points": [[5e-3, -0.1e-3], [5e-3, 0.1e-3]]}
"""``--no-blades``: the cascade's blades replaced by one wall outside the domain (a case needs a
wall): the same particles and flight, no wall within reach."""

FLAT_WALL = {"type": "polyline", "name": "plate", "points": [[0.0, -1.0e-3], [0.6e-3, 1.0e-3]]}
"""``--flat-wall``: the blades replaced by one straight plate across the stream (73 deg to it):
most particles hit its face once and leave through the inlet; no corner, no concave wall."""


def measure(parcels: int, profile: bool = False, blades: bool = True,
            sets: tuple[str, ...] = (), flat: bool = False) -> dict:
    cfg, _ = load_run_config("cascade", [f"injection.parcels={parcels}",
                                         "injection.parcel_rate=1e11", "run.trajectories=0",
                                         *sets])
    if not blades or flat:
        cfg = cfg.model_validate({**cfg.model_dump(), "walls": [FLAT_WALL if flat else FAR_WALL]})
    t0 = time.perf_counter()
    sim = Simulation(cfg)
    setup = time.perf_counter() - t0
    warm = time.perf_counter()
    sim.run(max_steps=1)
    warm = time.perf_counter() - warm
    ps0, ev0 = sim.state.particle_steps, len(sim.events)
    prof = cProfile.Profile() if profile else None
    t0, c0 = time.perf_counter(), time.process_time()
    if prof is not None:
        prof.enable()
    st = sim.run()
    if prof is not None:
        prof.disable()
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    if prof is not None:
        out = io.StringIO()
        pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(8)
        print("# where the time goes (cProfile, tottime)")
        print("\n".join(out.getvalue().splitlines()[4:22]))
    psteps = st.particle_steps - ps0
    impacts = len(sim.events) - ev0
    pieces = sim.events.columns()["steps"][ev0:]
    return {"backend": "numba", "parcels": parcels, "setup_s": setup, "warmup_s": warm,
            "wall_s": wall, "cpu_s": cpu, "steps": st.step, "particle_steps": psteps,
            "impacts": impacts,
            "particle_steps_per_s": psteps / wall, "impacts_per_s": impacts / wall,
            "particle_steps_per_cpu_s": psteps / max(cpu, 1e-12),
            "particle_steps_per_impact": psteps / max(impacts, 1),
            "contact_pieces_per_impact": float(pieces.mean()) if impacts else 0.0,
            "ledger_balanced": sim.ledger().balanced, "errors": len(st.errors)}


def peer(n: int) -> dict | None:
    venv = Path(os.environ.get("VENV", Path.home() / ".cache" / "lammps-venv"))
    py = venv / "bin" / "python"
    if not py.exists() or not (PEER / "bench.py").exists():
        return None
    env = dict(os.environ, LD_LIBRARY_PATH=str(venv / "lib"), OMP_NUM_THREADS="1")
    cmd = [str(py), str(PEER / "bench.py"), "--n", str(n), "--steps", "1000", "--walls", "z",
           "--pair", "none"]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1:]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parcels", type=int, default=100_000)
    ap.add_argument("--no-peer", action="store_true")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--no-blades", action="store_true",
                    help="blades removed (flight only, no wall within reach)")
    ap.add_argument("--flat-wall", action="store_true",
                    help="blades replaced by one flat plate (impacts on a face only)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a case key changed, as `run --set` (e.g. walls.1.row_offset=0: the "
                         "rows level, as before issue 14)")
    ap.add_argument("--json")
    args = ap.parse_args()
    blades = not args.no_blades
    rows = [measure(args.parcels, args.profile, blades, tuple(args.set), args.flat_wall)]
    print(f"{'backend':<8}{'parcels':>9}{'wall s':>9}{'steps':>8}{'particle-steps':>16}"
          f"{'impacts':>9}{'Mpsteps/s':>11}{'impacts/s':>11}{'psteps/impact':>15}"
          f"{'pieces/impact':>15}{'Mpsteps/cpu-s':>15}")
    for r in rows:
        print(f"{r['backend']:<8}{r['parcels']:>9}{r['wall_s']:>9.2f}{r['steps']:>8}"
              f"{r['particle_steps']:>16}{r['impacts']:>9}"
              f"{r['particle_steps_per_s'] / 1e6:>11.3f}{r['impacts_per_s']:>11.0f}"
              f"{r['particle_steps_per_impact']:>15.1f}"
              f"{r['contact_pieces_per_impact']:>15.2f}"
              f"{r['particle_steps_per_cpu_s'] / 1e6:>15.3f}")
    peer_row = None if args.no_peer else peer(args.parcels)
    if peer_row is None:
        print("# LAMMPS peer skipped (set up ../shared/peers/lammps/setup_venv.sh, or --no-peer)")
    else:
        print(f"# LAMMPS (two planar walls, dt = t_col/60, same sitting): {peer_row}")
        if "particle_steps_per_s" in peer_row:
            ratio = rows[0]["particle_steps_per_s"] / peer_row["particle_steps_per_s"]
            print(f"# numba / LAMMPS particle-steps per second: {ratio:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"ours": rows, "lammps": peer_row}, indent=2))


if __name__ == "__main__":
    main()
