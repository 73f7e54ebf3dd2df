"""Instructions per particle-step of source trees on the same work, counted by Valgrind.

Wall-clock and CPU-time rates on a shared machine spread by +-15 % per run; the number of
instructions a run executes does not depend on the load. This script runs
``cascade_throughput.py --no-peer --json`` (``--no-blades`` flight only by default, or any of
its options after ``--``) for each tree (``PYTHONPATH`` on its ``src``) at two sizes,
``--parcels N1`` and ``N2``, under ``valgrind --tool=callgrind --instr-atstart=no``, and
counts the instructions of the timed ``Simulation.run`` call only: a small C library
(Callgrind's client requests, built here with ``cc``) starts the instrumentation as that call
begins and stops it as it returns, so the start-up (imports, the kernels' cache loads,
building the case, the warm-up step) is not counted, nor simulated. Per particle-step it
prints each run's count over its particle-steps (the rate ``cascade_throughput.py`` times,
in instructions) and the difference of the two sizes, ``(I(N2) - I(N1)) / (P(N2) - P(N1))``,
in which the work of a step that does not grow with the particles (the Python driver, the
step's set-up) drops out where both sizes take the same number of steps: ``--steps K``
stops both at step ``K`` (``run.max_steps``; take it below the steps the smaller size needs,
which the runs print).

Numba compiles for the host CPU and keys its cache by the CPU's name and features; under
Valgrind the CPU reads as another (a ``haswell`` without some of the host's features), so
the cache would miss and the kernels be compiled again for that CPU. The script reads the
host's name and features natively and passes them as ``NUMBA_CPU_NAME`` and
``NUMBA_CPU_FEATURES``: the cached machine code, the one a native run executes, is loaded and
counted. A run that compiled anyway (its warm-up step over ``--compile-limit`` seconds) is
flagged. ``PYTHONHASHSEED=0`` takes out one source of differences between runs.

``--cache-sim`` adds Callgrind's simulated caches (first level and last level, the host's
sizes): misses per particle-step, deterministic, of a model cache, not the hardware's.

    python benchmarks/instructions_per_step.py OUT_DIR TREE_A TREE_B [TREE ...]
        [--sizes N1 N2] [--steps K] [--repeat R] [--cache-sim]
        [-- cascade_throughput args, e.g. --flat-wall]

``TREE_A``, ``TREE_B``, ...: folders holding ``src/particle_erosion`` (e.g. git worktrees),
each counted in turn; the ratios printed are each tree's mean count over the last tree's.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().with_name("cascade_throughput.py")

HOST_CPU = ("from numba.core.codegen import JITCPUCodegen; "
            "t = JITCPUCodegen('host').magic_tuple(); print(t[1]); print(t[2])")
"""Prints the CPU name and features Numba compiles for (and keys its cache by)."""

TOGGLE_C = """#include <valgrind/callgrind.h>
void cg_start(void) { CALLGRIND_START_INSTRUMENTATION; }
void cg_stop(void) { CALLGRIND_STOP_INSTRUMENTATION; }
"""
"""Callgrind's client requests as two C functions (no-ops outside Valgrind)."""

DRIVER = """import ctypes, sys
lib = ctypes.CDLL(sys.argv[1])
sys.path.insert(0, sys.argv[2])
import cascade_throughput as ct
run = ct.Simulation.run
def timed(self, *args, **kwargs):
    if args or kwargs:  # the warm-up step: run(max_steps=1)
        return run(self, *args, **kwargs)
    lib.cg_start()
    try:
        return run(self)
    finally:
        lib.cg_stop()
ct.Simulation.run = timed
sys.argv = ["cascade_throughput.py", *sys.argv[3:]]
ct.main()
"""
"""Runs ``cascade_throughput.main`` with the instrumentation on only inside the timed
``Simulation.run()`` (argv: the library, the benchmarks folder, the script's arguments)."""


def cpu_model() -> str:
    """The host CPU's model name (``/proc/cpuinfo``)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def host_cpu() -> tuple[str, str]:
    """Numba's CPU name and features on this host, read without Valgrind."""
    out = subprocess.run([sys.executable, "-c", HOST_CPU], capture_output=True, text=True,
                         check=True).stdout.split()
    return out[0], out[1]


def toggle_library(out: Path) -> Path:
    """Build the start/stop library (:data:`TOGGLE_C`) in ``out``."""
    src, lib = out / "cg_toggle.c", out / "cg_toggle.so"
    src.write_text(TOGGLE_C)
    subprocess.run(["cc", "-shared", "-fPIC", "-O1", "-o", str(lib), str(src)], check=True)
    return lib


def counts(path: Path) -> dict[str, int]:
    """The event totals of a Callgrind output file (``events:`` and ``totals:`` lines; its
    ``summary:`` line reads 0 where the instrumentation started off)."""
    names: list[str] = []
    values: list[int] = []
    for line in path.read_text().splitlines():
        if line.startswith("events:"):
            names = line.split()[1:]
        elif line.startswith("totals:"):
            values = [int(v) for v in line.split()[1:]]
    return dict(zip(names, values + [0] * (len(names) - len(values)), strict=True))


def run_once(tree: Path, parcels: int, out: Path, lib: Path, cpu: tuple[str, str],
             cache_sim: bool, extra: list[str]) -> dict:
    """One ``cascade_throughput.py`` run of ``tree`` under Callgrind: its row and counts."""
    stem = out / f"{tree.name}-{parcels}"
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), NUMBA_CPU_NAME=cpu[0],
               NUMBA_CPU_FEATURES=cpu[1], PYTHONHASHSEED="0")
    cmd = ["valgrind", "--tool=callgrind", "--instr-atstart=no",
           f"--cache-sim={'yes' if cache_sim else 'no'}", f"--callgrind-out-file={stem}.cg",
           f"--log-file={stem}.log", sys.executable, "-c", DRIVER, str(lib), str(BENCH.parent),
           "--no-peer", "--parcels", str(parcels), "--json", f"{stem}.json", *extra]
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    row = json.loads(Path(f"{stem}.json").read_text())["ours"][0]
    row["counts"] = counts(Path(f"{stem}.cg"))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("trees", type=Path, nargs="+")
    ap.add_argument("--sizes", type=int, nargs=2, default=(20_000, 100_000),
                    metavar=("N1", "N2"))
    ap.add_argument("--steps", type=int, default=None,
                    help="stop every run at this step (run.max_steps): the same steps at both "
                         "sizes")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each tree and size")
    ap.add_argument("--cache-sim", action="store_true")
    ap.add_argument("--compile-limit", type=float, default=120.0,
                    help="a warm-up step longer than this (s, under Valgrind) is flagged")
    args, extra = ap.parse_known_args()
    if len(args.trees) < 2:
        ap.error(f"trees: {len(args.trees)} given, at least two needed")
    extra = [a for a in extra if a != "--"] or ["--no-blades"]
    if args.steps is not None:
        extra += ["--set", f"run.max_steps={args.steps}"]
    args.out.mkdir(parents=True, exist_ok=True)
    lib = toggle_library(args.out)
    cpu = host_cpu()
    print(f"# CPU: {cpu_model()} (Numba: {cpu[0]}); work: {' '.join(extra)}; sizes "
          f"{args.sizes[0]}, {args.sizes[1]} parcels; counted: the timed Simulation.run",
          flush=True)
    per_step: dict[str, list[dict[str, float]]] = {t.name: [] for t in args.trees}
    for k in range(args.repeat):
        for tree in args.trees:
            rows = [run_once(tree, n, args.out, lib, cpu, args.cache_sim, extra)
                    for n in args.sizes]
            for n, r in zip(args.sizes, rows, strict=True):
                flag = " (compiled?)" if r["warmup_s"] > args.compile_limit else ""
                print(f"{tree.name:10} run {k} parcels {n:>8} steps {r['steps']:>6} "
                      f"particle-steps {r['particle_steps']:>11} impacts {r['impacts']:>7} "
                      f"Ir {r['counts']['Ir']:>15,} "
                      f"({r['counts']['Ir'] / r['particle_steps']:.3f} a particle-step)"
                      f"{flag}", flush=True)
            dps = rows[1]["particle_steps"] - rows[0]["particle_steps"]
            diff = {e: (rows[1]["counts"][e] - rows[0]["counts"][e]) / dps
                    for e in rows[0]["counts"]}
            per_step[tree.name].append(diff)
            print(f"{tree.name:10} run {k} per particle-step (difference of the sizes): "
                  + ", ".join(f"{e} {v:.3f}" for e, v in diff.items()), flush=True)
    base = args.trees[-1].name
    for e in per_step[base][0]:
        vals = {n: [d[e] for d in per_step[n]] for n in per_step}
        mean = {n: sum(v) / len(v) for n, v in vals.items()}
        print(f"{e:6} per particle-step: " + "; ".join(
            f"{n} {', '.join(f'{x:.3f}' for x in v)}" for n, v in vals.items()))
        for n in list(per_step)[:-1]:
            ratio = mean[n] / mean[base] if mean[base] else float("nan")
            print(f"{e:6} ratio {n}/{base} {ratio:.4f}")


if __name__ == "__main__":
    main()
