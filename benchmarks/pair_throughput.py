"""Pair contacts on: particle-steps per second beside LAMMPS's ``pair_style granular``.

Ours: the engine's pair phase (``engine/pairs.py``) on a periodic square box of N disks,
40 um quartz (2650 kg/m^3) at 76.2 m/s in random directions, at the peer's volume fraction as
an area fraction (1 % by default), pair restitution ``e_N = e_T`` = the peer's ``e_n`` (0.6),
overlap limit 0.1 of the diameter (the peer's ``t_col = 0.1 pi d / |v|``), no gas, no walls
(``--walls``: two flat walls, as the peer's), the engine's own step
(``run.diameter_fraction_per_step``, 0.5 by default). One warm-up step (kernels loaded), then
``--steps`` timed steps: wall and CPU time, particle-steps per second, pair contacts per
particle-step, the share of contacts sub-stepped in clusters, ``dt`` against ``t_col``, and
the recovered ``e_N`` of the run's ``/pair_events`` rows.

The peer, in the same sitting: ``../shared/peers/lammps/bench.py --pair gran --walls z``
(3D spheres between two walls, ``dt = t_col / 60``), same N, pinned to the CPU this process
runs on (``taskset``). Its ``bench.py`` times the wall clock of LAMMPS's ``run``; its CPU time
per step is measured here as the difference of the CPU time of two whole runs of
``bench.py`` (``--steps S`` and ``--steps S/10``, ``getrusage`` of the children).

Accuracy: the recovered ``e_N`` of a head-on pair contact for targets 0.005, 0.2 and 0.6,
ours inside the engine at its step (``granular.engine_binary_sweep``: offsets 0, 0.5, 0.9 at
76.2 m/s), the peer's from a two-sphere LAMMPS run with ``pair_style granular`` (the model of
``bench.py``) at ``t_col / N`` steps, ``t_col`` the pair's elastic contact time, over several
onset phases (this file run by the peer's Python, ``--peer-collide``). Then the simulated
time per CPU second (particle-seconds of simulated time per CPU second: particle-steps per
CPU second times ``dt``) of each side at its own step, and of the peer at the step it needs
for its ``e_N`` within 1 % of each target.

    taskset -c 0 .venv/bin/python benchmarks/pair_throughput.py [--n 10000] [--steps 300]
        [--phi 0.01] [--fraction 0.5] [--walls] [--no-peer] [--no-accuracy] [--phases]
        [--profile] [--json out.json]

Ours is 2D (disks in a plane), the peer's 3D (spheres): at the same volume (area) fraction a
disk meets fewer neighbours per unit of path (mean free path ``pi d / (8 phi sqrt 2)`` against
``d / (6 phi sqrt 2)``: 28 against 12 diameters at 1 %), each position and force has two
components instead of three, and our disks do not rotate (the peer integrates the spheres'
spin). The comparison is per particle-step on the same particles, speed and fraction, not of
the same physics.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

PEER = next((up / "shared" / "peers" / "lammps" for up in Path(__file__).resolve().parents[2:4]
             if (up / "shared" / "peers" / "lammps" / "bench.py").exists()),
            Path(__file__).resolve().parents[2] / "shared" / "peers" / "lammps")
"""The LAMMPS peer's scripts: ``../shared/peers/lammps`` from the project root (or from the
folder above it, for a worktree one level deeper)."""

DIAMETER = 40e-6
"""Particle diameter (m), the peer's ``bench.py``."""
DENSITY = 2650.0
"""Particle density (kg/m^3), the peer's."""
SPEED = 76.2
"""Particle speed (m/s), the peer's."""
OVERLAP_FRACTION = 0.1
"""Largest elastic overlap as a fraction of the diameter (1): the peer's
``t_col = 0.1 pi d / |v|``."""
TARGETS = (0.005, 0.2, 0.6)
"""Normal restitution targets of the accuracy part (1)."""
PEER_STEPS_PER_CONTACT = (15.0, 30.0, 60.0 / math.sqrt(2.0), 60.0, 120.0, 240.0, 480.0, 960.0,
                          1920.0, 3840.0)
"""``t_col / dt`` of the peer's two-sphere runs (1); ``60 / sqrt 2``: the pairs of ``bench.py``
(its ``dt = t_col / 60`` of a wall contact of mass ``m``, a pair's of mass ``m / 2`` lasting
``1 / sqrt 2`` of it)."""
PEER_PHASES = (0.1, 0.3, 0.5, 0.7, 0.9)
"""Onset phases of the peer's two-sphere runs: the gap at the start, in steps of approach."""
WALL_MARGIN = 0.02
"""``--walls``: the walls reach this fraction of the box beyond its periodic sides, and the
domain as far beyond the walls (1)."""
EQUAL_ACCURACY = 0.01
"""Relative error of ``e_N`` at which the peer's step is found for the equal-accuracy rate."""


# -- the machine -------------------------------------------------------------------------------
def machine() -> dict:
    """CPU model, SIMD flags of note, cores, the CPUs this process may run on, the load."""
    model, flags = "?", []
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name") and model == "?":
                model = line.split(":", 1)[1].strip()
            if line.startswith("flags") and not flags:
                have = set(line.split(":", 1)[1].split())
                flags = [f for f in ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq",
                                     "avx512vl") if f in have]
    except OSError:
        pass
    return {"cpu": model, "simd": flags, "cores": os.cpu_count(),
            "affinity": sorted(os.sched_getaffinity(0)), "load": os.getloadavg()}


# -- ours --------------------------------------------------------------------------------------
def box_side(n: int, phi: float) -> float:
    """Side (m) of the square box holding ``n`` disks at area fraction ``phi``."""
    return math.sqrt(n * math.pi * DIAMETER ** 2 / 4.0 / phi)


def build(n: int, phi: float, e_n: float, fraction: float, seed: int = 12345,
          walls: bool = False):
    """The benchmark's simulation: ``n`` disks at ``SPEED`` in random directions in a periodic
    box at area fraction ``phi`` (jittered lattice, none overlapping); ``walls``: between two
    flat walls at ``y = 0`` and ``y = side`` (as the peer's ``--walls z``), periodic in x."""
    import numpy as np

    from particle_erosion import granular as gr
    from particle_erosion.config import load_run_config

    side = box_side(n, phi)
    x, _ = gr.granular_gas_state(n, side, DIAMETER, 1.0, seed=seed)
    angle = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, n)
    v = SPEED * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    sets = [f"domain.x=[0.0, {side!r}]", f"domain.y=[0.0, {side!r}]",
            f"particles.diameter.value={DIAMETER!r}", f"particles.density={DENSITY!r}",
            f"collisions.restitution={e_n!r}",
            f"collisions.max_overlap_fraction={OVERLAP_FRACTION!r}",
            f"run.diameter_fraction_per_step={fraction!r}", "run.end_time=1.0"]
    if not walls:
        return gr.pair_simulation("granular_gas", x, v, sets)
    out = WALL_MARGIN * side
    sets += [f"domain.y=[{-out!r}, {side + out!r}]", "domain.bottom=outlet", "domain.top=outlet",
             f"contact.restitution='{e_n!r}'",
             f"contact.max_overlap_fraction={OVERLAP_FRACTION!r}"]
    cfg, _ = load_run_config("granular_gas", [f"injection.parcels={n}", *sets])
    plates = [{"type": "polyline", "name": name,
               "points": [[-out, y], [side + out, y]]} for name, y in (("bottom", 0.0),
                                                                       ("top", side))]
    cfg = cfg.model_validate({**cfg.model_dump(), "walls": plates})
    return gr.pair_simulation(cfg, x, v)


def recovered_e_n(table: dict) -> dict:
    """Recovered ``e_N = (w_out.n) / -(w_in.n)`` of ended contacts against their targets:
    largest, mean and median ``|e_N - target|``, binary and sub-stepped apart (in a cluster
    the other contacts change a pair's relative velocity too: not a restitution of the pair
    alone)."""
    import numpy as np

    w_in = table["w_in_x"] * table["normal_x"] + table["w_in_y"] * table["normal_y"]
    w_out = table["w_out_x"] * table["normal_x"] + table["w_out_y"] * table["normal_y"]
    err = np.abs(w_out / -w_in - table["e_n_target"])
    out = {}
    for name, sel in (("binary", table["sub_stepped"] == 0),
                      ("sub_stepped", table["sub_stepped"] == 1)):
        out[name] = {"contacts": int(sel.sum()),
                     "max_abs_error": float(err[sel].max()) if sel.any() else None,
                     "mean_abs_error": float(err[sel].mean()) if sel.any() else None,
                     "median_abs_error": float(np.median(err[sel])) if sel.any() else None}
    return out


PHASES = (("stepper", "adapt_dt"), ("stepper", "inject"), ("stepper", "sample_gas"),
          ("stepper.pairs", "step"), ("stepper.pairs.kept", "candidates"),
          ("pairs_module", "pair_step"), ("stepper", "_fly_clear"), ("stepper", "advance"),
          ("stepper", "boundaries"), ("stepper", "check"))
"""``--phases``: the parts of a step timed (CPU time): the stepper's phases, the pair phase
(``PairPhase.step``) and, inside it, the candidate search (``KeptPairs.candidates``: the kept
list's test, its builds and the step's pairs taken from it) and the compiled ``pair_step``;
the flight of the particles clear of walls (``Stepper._fly_clear``) and ``advance``'s of the
others."""


def time_phases(sim) -> dict:
    """Wrap the :data:`PHASES` of ``sim`` in CPU timers; returns the dict of their seconds
    (filled as the run goes)."""
    from particle_erosion.engine import pairs as pairs_module

    spent: dict[str, float] = {}
    owners = {"stepper": sim.stepper, "stepper.pairs": sim.stepper.pairs,
              "stepper.pairs.kept": sim.stepper.pairs.kept, "pairs_module": pairs_module}
    prefix = {"stepper.pairs": "PairPhase", "stepper.pairs.kept": "pairs",
              "pairs_module": "pairs"}
    for owner, name in PHASES:
        obj = owners[owner]
        inner = getattr(obj, name)
        key = f"{prefix.get(owner, owner)}.{name}"
        spent[key] = 0.0

        def timed(*a, _inner=inner, _key=key, **k):
            c0 = time.process_time()
            try:
                return _inner(*a, **k)
            finally:
                spent[_key] += time.process_time() - c0

        setattr(obj, name, timed)
    return spent


def measure(n: int, steps: int, phi: float, e_n: float, fraction: float,
            profile: bool = False, phases: bool = False, walls: bool = False) -> dict:
    """Our timed run (module docstring)."""
    import numpy as np

    sim = build(n, phi, e_n, fraction, walls=walls)
    sim.step()  # kernels compiled or loaded: not timed
    spent = time_phases(sim) if phases else None
    pairs = sim.stepper.pairs
    ev0 = len(pairs.events)
    ps0 = sim.state.particle_steps
    t_sim0 = sim.state.time
    prof = None
    if profile:
        import cProfile
        prof = cProfile.Profile()
        prof.enable()
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        sim.step()
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    if prof is not None:
        import io
        import pstats
        prof.disable()
        out = io.StringIO()
        pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(12)
        print("# where the time goes (cProfile, tottime)")
        print("\n".join(out.getvalue().splitlines()[4:24]))
    rows = np.concatenate(pairs.events[ev0:]) if len(pairs.events) > ev0 else None
    table = pairs.table()
    k0 = table["t_onset"].size - (0 if rows is None else rows.shape[0])
    timed = {k: col[k0:] for k, col in table.items()}
    psteps = sim.state.particle_steps - ps0
    dt = (sim.state.time - t_sim0) / steps
    t_col = math.pi * OVERLAP_FRACTION * DIAMETER / SPEED
    contacts = int(timed["t_onset"].size)
    return {"n": n, "steps": steps, "phi_area": phi, "box_m": box_side(n, phi), "walls": walls,
            "wall_events": len(sim.events),
            "dt_s": dt, "t_col_s": t_col, "dt_over_t_col": dt / t_col,
            "wall_s": wall, "cpu_s": cpu, "particle_steps": psteps,
            "particle_steps_per_s": psteps / wall, "particle_steps_per_cpu_s": psteps / cpu,
            "contacts": contacts, "contacts_per_particle_step": contacts / psteps,
            "sub_stepped_share": float(timed["sub_stepped"].mean()) if contacts else 0.0,
            "e_n": recovered_e_n(timed), "errors": len(sim.state.errors),
            "candidate_builds": pairs.kept.builds,
            "phases_cpu_s": spent}


def engine_accuracy(fraction: float) -> list[dict]:
    """Our recovered ``e_N`` inside the engine at its step, per target (module docstring)."""
    from particle_erosion import granular as gr

    out = []
    for e in TARGETS:
        worst = gr.engine_binary_sweep("mp", e, e, [((DIAMETER, DIAMETER), (DENSITY, DENSITY))],
                                       (0.0, 0.5, 0.9), fraction, speed=SPEED)
        out.append({"e_n_target": e, "max_abs_error": worst["e_n"],
                    "max_rel_error": worst["e_n"] / e, "collisions": int(worst["pairs"])})
    return out


# -- the peer ----------------------------------------------------------------------------------
def peer_env() -> tuple[Path, dict] | None:
    """The peer's Python and its environment, or None if its venv is not set up."""
    venv = Path(os.environ.get("VENV", Path.home() / ".cache" / "lammps-venv"))
    py = venv / "bin" / "python"
    if not py.exists() or not (PEER / "bench.py").exists():
        return None
    return py, dict(os.environ, LD_LIBRARY_PATH=str(venv / "lib"), OMP_NUM_THREADS="1")


def _pinned(cmd: list[str]) -> list[str]:
    """``cmd`` under ``taskset`` on this process's first allowed CPU, where there is one."""
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < (os.cpu_count() or 1) and subprocess.run(
            ["which", "taskset"], capture_output=True, check=False).returncode == 0:
        return ["taskset", "-c", str(cpus[0]), *cmd]
    return cmd


def _child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def peer_bench(n: int, steps: int) -> dict | None:
    """The peer's ``bench.py --pair gran`` at ``n`` spheres: its JSON, and the CPU time per
    step from two runs (``steps`` and ``steps // 10``)."""
    env = peer_env()
    if env is None:
        return None
    py, environ = env
    rows, cpus = [], []
    for s in (steps, max(steps // 10, 1)):
        cmd = _pinned([str(py), str(PEER / "bench.py"), "--n", str(n), "--steps", str(s),
                       "--walls", "z", "--pair", "gran"])
        c0 = _child_cpu()
        out = subprocess.run(cmd, capture_output=True, text=True, env=environ, check=False)
        cpus.append(_child_cpu() - c0)
        if out.returncode != 0:
            return {"error": out.stderr.strip().splitlines()[-1:]}
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    res = rows[0]
    cpu_per_step = (cpus[0] - cpus[1]) / (rows[0]["steps"] - rows[1]["steps"])
    res["cpu_s_per_step"] = cpu_per_step
    res["particle_steps_per_cpu_s"] = n / cpu_per_step
    res["whole_run_cpu_s"] = cpus
    return res


def peer_collide() -> dict | None:
    """The peer's recovered ``e_N`` (this file run by its Python with ``--peer-collide``)."""
    env = peer_env()
    if env is None:
        return None
    py, environ = env
    out = subprocess.run(_pinned([str(py), __file__, "--peer-collide"]), capture_output=True,
                         text=True, env=environ, check=False)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1:]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def _lammps_pair(e_target: float, steps_per_contact: float, phase: float) -> float:
    """Recovered ``e_N`` of one head-on two-sphere contact in LAMMPS (``pair_style granular``,
    ``hooke`` with ``damping coeff_restitution`` and ``tangential linear_history``, the model of
    the peer's ``bench.py``) at ``dt = t_col / steps_per_contact``, ``t_col`` the pair's
    elastic contact time (``k_n`` from an overlap of 0.1 d at the relative speed ``SPEED``)."""
    from lammps import lammps

    mass = DENSITY * math.pi / 6.0 * DIAMETER ** 3
    m_red = mass / 2.0
    t_col = math.pi * OVERLAP_FRACTION * DIAMETER / SPEED
    kn = m_red * math.pi ** 2 / t_col ** 2
    kt = 2.0 / 7.0 * kn
    dt = t_col / steps_per_contact
    gap = phase * SPEED * dt
    x0 = 0.5 * (DIAMETER + gap) + 1e-15
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    model = (f"hooke {kn!r} {e_target!r} damping coeff_restitution "
             f"tangential linear_history {kt!r} 0.0 0.3")
    side = 4.0 * DIAMETER
    lmp.commands_string(f"""
units si
atom_style sphere
dimension 3
boundary f f f
atom_modify map array
comm_modify vel yes
region box block {-side!r} {side!r} {-side!r} {side!r} {-side!r} {side!r} units box
create_box 1 box
create_atoms 1 single {-x0!r} 0.0 0.0 units box
create_atoms 1 single {x0!r} 0.0 0.0 units box
set group all diameter {DIAMETER!r} density {DENSITY!r}
group a id 1
group b id 2
velocity a set {0.5 * SPEED!r} 0.0 0.0 units box
velocity b set {-0.5 * SPEED!r} 0.0 0.0 units box
pair_style granular
pair_coeff * * {model}
neighbor {0.25 * DIAMETER!r} bin
neigh_modify every 1 delay 0 check yes
timestep {dt!r}
fix I all nve/sphere
thermo 0
run {math.ceil(2.5 * steps_per_contact + 4)} post no
""")
    v = lmp.numpy.extract_atom("v")
    ids = lmp.numpy.extract_atom("id")
    va = v[0, 0] if ids[0] == 1 else v[1, 0]
    vb = v[1, 0] if ids[0] == 1 else v[0, 0]
    lmp.close()
    return (vb - va) / SPEED


def peer_collide_main() -> None:
    """``--peer-collide``: the peer's recovered ``e_N`` over targets, steps and phases (one
    JSON line)."""
    rows = []
    for e in TARGETS:
        for nst in PEER_STEPS_PER_CONTACT:
            got = [_lammps_pair(e, nst, ph) for ph in PEER_PHASES]
            mean = sum(got) / len(got)
            rows.append({"e_n_target": e, "steps_per_contact": nst, "e_n_mean": mean,
                         "e_n_min": min(got), "e_n_max": max(got),
                         "rel_error_mean": mean / e - 1.0,
                         "rel_error_worst": max(abs(g / e - 1.0) for g in got)})
    print(json.dumps({"rows": rows}))


# -- the report --------------------------------------------------------------------------------
def equal_accuracy_steps(collide: dict, e: float) -> float | None:
    """The fewest of the peer's ``t_col / dt`` whose worst relative error of ``e_N`` over the
    phases is within :data:`EQUAL_ACCURACY` of target ``e``, None if none is."""
    ok = [r["steps_per_contact"] for r in collide["rows"]
          if r["e_n_target"] == e and r["rel_error_worst"] <= EQUAL_ACCURACY]
    return min(ok) if ok else None


def report(ours: dict, peer: dict | None, collide: dict | None, acc: list[dict]) -> None:
    m = ours
    box = ("between walls at y = 0 and y = L, periodic in x" if m["walls"] else "periodic box")
    print(f"# ours: {m['n']} disks (2D, {box}, L = {m['box_m'] * 1e3:.3f} mm, area fraction "
          f"{m['phi_area']:g}), {m['steps']} steps, dt = {m['dt_s']:.4g} s = "
          f"{m['dt_over_t_col']:.3f} t_col (t_col = {m['t_col_s']:.4g} s)")
    print(f"ours   wall {m['wall_s']:.3f} s  cpu {m['cpu_s']:.3f} s  "
          f"{m['particle_steps_per_s'] / 1e6:.3f} M psteps/s (wall)  "
          f"{m['particle_steps_per_cpu_s'] / 1e6:.3f} M psteps/cpu-s  "
          f"contacts/pstep {m['contacts_per_particle_step']:.3e}  sub-stepped "
          f"{100 * m['sub_stepped_share']:.1f} %  wall events {m['wall_events']}  errors "
          f"{m['errors']}  candidate lists built {m['candidate_builds']}")
    if m["phases_cpu_s"]:
        spent = dict(m["phases_cpu_s"])
        inner = spent["pairs.candidates"] + spent["pairs.pair_step"]
        spent["PairPhase.step (its Python side)"] = spent["PairPhase.step"] - inner
        spent["the rest of the step"] = m["cpu_s"] - sum(
            v for k, v in m["phases_cpu_s"].items() if not k.startswith("pairs."))
        print("# where our CPU time goes (ns per particle-step, share of the timed CPU time)")
        for key, sec in spent.items():
            print(f"ours   {key:<36}{1e9 * sec / m['particle_steps']:8.1f} ns "
                  f"{100 * sec / m['cpu_s']:6.1f} %")
    for kind, r in m["e_n"].items():
        if r["contacts"]:
            print(f"ours   recovered e_N, {kind}: {r['contacts']} contacts, largest |e - "
                  f"target| {r['max_abs_error']:.2e}, mean {r['mean_abs_error']:.2e}, median "
                  f"{r['median_abs_error']:.2e}")
    if peer is None:
        print("# LAMMPS peer skipped (set up ../shared/peers/lammps/setup_venv.sh, or --no-peer)")
    elif "error" in peer:
        print(f"# LAMMPS peer failed: {peer['error']}")
    else:
        print(f"# LAMMPS: {peer['n']} spheres (3D, walls at z, volume fraction {peer['phi']:g}), "
              f"{peer['steps']} steps, dt = {peer['dt']:.4g} s = t_col/60, "
              f"neighbour builds {peer['neigh_builds']}, breakdown {peer['breakdown_s']}")
        print(f"LAMMPS wall {peer['wall_s']:.3f} s  {peer['particle_steps_per_s'] / 1e6:.3f} "
              f"M psteps/s (wall)  {peer['particle_steps_per_cpu_s'] / 1e6:.3f} M psteps/cpu-s "
              f"(CPU by difference of runs of {peer['steps']} and {peer['steps'] // 10} steps)")
        print(f"ratio ours/LAMMPS per particle-step: wall "
              f"{m['particle_steps_per_s'] / peer['particle_steps_per_s']:.3f}, cpu "
              f"{m['particle_steps_per_cpu_s'] / peer['particle_steps_per_cpu_s']:.3f}")
    if acc:
        print("# recovered e_N: ours in the engine at its step (offsets 0, 0.5, 0.9)")
    for r in acc:
        print(f"ours   e = {r['e_n_target']:<6g} dt = {m['dt_over_t_col']:.3f} t_col  "
              f"largest |e_N - e| / e = {r['max_rel_error']:.1e} ({r['collisions']} collisions)")
    if collide is not None and "rows" in collide:
        print("# LAMMPS two spheres, pair_style granular, head-on, mean (min..max) over "
              f"{len(PEER_PHASES)} onset phases")
        for r in collide["rows"]:
            if r["steps_per_contact"] in (15.0, 60.0 / math.sqrt(2.0), 60.0):
                print(f"LAMMPS e = {r['e_n_target']:<6g} t_col/{r['steps_per_contact']:<5.3g}: "
                      f"e_N {r['e_n_mean']:.5f} ({r['e_n_min']:.5f}..{r['e_n_max']:.5f}), "
                      f"{100 * r['rel_error_mean']:+.1f} %")
    elif collide is not None:
        print(f"# LAMMPS two-sphere runs failed: {collide['error']}")
    # simulated time per CPU second (particle-seconds of simulated time per CPU second)
    ours_rate = m["particle_steps_per_cpu_s"] * m["dt_s"]
    print(f"# simulated time per CPU second (particle-s / cpu-s): ours {ours_rate:.3e} at dt = "
          f"{m['dt_over_t_col']:.3f} t_col, e_N exact")
    if peer is not None and "particle_steps_per_cpu_s" in peer:
        t_pair = peer["t_col"] / math.sqrt(2.0)  # a pair's contact in bench.py (mass m/2)
        peer_rate = peer["particle_steps_per_cpu_s"] * peer["dt"]
        print(f"LAMMPS {peer_rate:.3e} at its dt = t_col/60 (a pair's contact: "
              f"t_col/{t_pair / peer['dt']:.3g}): ours/LAMMPS {ours_rate / peer_rate:.0f}")
        if collide is not None and "rows" in collide:
            for e in TARGETS:
                nst = equal_accuracy_steps(collide, e)
                if nst is None:
                    print(f"LAMMPS e = {e:g}: not within {100 * EQUAL_ACCURACY:g} % up to "
                          f"t_col/{max(PEER_STEPS_PER_CONTACT):g}")
                    continue
                rate = peer["particle_steps_per_cpu_s"] * t_pair / nst
                print(f"LAMMPS e = {e:g}: within {100 * EQUAL_ACCURACY:g} % at t_col/{nst:.4g} "
                      f"of a pair: {rate:.3e} (same cost per step assumed): ours/LAMMPS "
                      f"{ours_rate / rate:.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000, help="particles, both sides")
    ap.add_argument("--steps", type=int, default=300, help="our timed steps")
    ap.add_argument("--peer-steps", type=int, default=1000, help="the peer's timed steps")
    ap.add_argument("--phi", type=float, default=0.01,
                    help="volume fraction (the peer's), our area fraction")
    ap.add_argument("--en", type=float, default=0.6, help="pair restitution (the peer's e_n)")
    ap.add_argument("--fraction", type=float, default=0.5,
                    help="our run.diameter_fraction_per_step")
    ap.add_argument("--walls", action="store_true",
                    help="ours between two walls (y = 0, L), periodic in x, as the peer's")
    ap.add_argument("--no-peer", action="store_true")
    ap.add_argument("--no-accuracy", action="store_true")
    ap.add_argument("--profile", action="store_true", help="cProfile of our timed steps")
    ap.add_argument("--phases", action="store_true",
                    help="CPU time of each phase of our steps (a timer around each)")
    ap.add_argument("--json")
    ap.add_argument("--peer-collide", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.peer_collide:
        peer_collide_main()
        return
    info = machine()
    print(f"# {info['cpu']}, SIMD {' '.join(info['simd'])}, {info['cores']} cores, this process "
          f"on CPUs {info['affinity']}, load {' '.join(f'{x:.2f}' for x in info['load'])}")
    ours = measure(args.n, args.steps, args.phi, args.en, args.fraction, args.profile,
                   args.phases, args.walls)
    peer = None if args.no_peer else peer_bench(args.n, args.peer_steps)
    acc = [] if args.no_accuracy else engine_accuracy(args.fraction)
    collide = None if (args.no_peer or args.no_accuracy) else peer_collide()
    report(ours, peer, collide, acc)
    info["load_after"] = os.getloadavg()
    print(f"# load after {' '.join(f'{x:.2f}' for x in info['load_after'])}")
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": info, "ours": ours, "lammps": peer,
                                               "lammps_collide": collide,
                                               "ours_accuracy": acc}, indent=2))


if __name__ == "__main__":
    sys.exit(main())
