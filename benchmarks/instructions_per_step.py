"""Instructions per particle-step of two source trees on the same work, counted by Valgrind.

Wall-clock and CPU-time rates on a shared machine spread by +-15 % per run; the number of
instructions a run executes does not depend on the load. This script runs
``cascade_throughput.py --no-peer --json`` (``--no-blades`` flight only by default, or any of
its options after ``--``) under ``valgrind --tool=cachegrind`` for each tree (``PYTHONPATH`` on
its ``src``) at two sizes, ``--parcels N1`` and ``N2``, and takes the difference: the
start-up (imports, the kernels' cache loads, building the case) is the same at both sizes and
drops out, leaving the instructions of ``N2 - N1`` parcels' particle-steps
(``(I(N2) - I(N1)) / (P(N2) - P(N1))``, ``P`` the run's particle-steps). The work of a step
that does not grow with the particles (the Python driver, the step's set-up) drops out too
where both sizes take the same number of steps: ``--steps K`` stops both at step ``K``
(``run.max_steps``; take it below the steps the smaller size needs, which the runs print),
else the larger size's extra steps (its last, slow particles) count in.

Numba compiles for the host CPU and keys its cache by the CPU's name and features; under
Valgrind the CPU reads as another (a ``haswell`` without some of the host's features), so
the cache would miss and the kernels be compiled again for that CPU. The script reads the
host's name and features natively and passes them as ``NUMBA_CPU_NAME`` and
``NUMBA_CPU_FEATURES``: the cached machine code, the one a native run executes, is loaded and
counted. A run that compiled anyway (its warm-up step over ``--compile-limit`` seconds) is
flagged. ``PYTHONHASHSEED=0`` takes out one source of start-up differences between runs (the
order of sets and dicts of strings).

``--cache-sim`` adds Cachegrind's simulated caches (first level and last level, the host's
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


def counts(path: Path) -> dict[str, int]:
    """The event totals of a Cachegrind output file (``events:`` and ``summary:`` lines)."""
    names: list[str] = []
    values: list[int] = []
    for line in path.read_text().splitlines():
        if line.startswith("events:"):
            names = line.split()[1:]
        elif line.startswith("summary:"):
            values = [int(v) for v in line.split()[1:]]
    return dict(zip(names, values, strict=True))


def run_once(tree: Path, parcels: int, out: Path, cpu: tuple[str, str], cache_sim: bool,
             extra: list[str]) -> dict:
    """One ``cascade_throughput.py`` run of ``tree`` under Cachegrind: its row and counts."""
    stem = out / f"{tree.name}-{parcels}"
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), NUMBA_CPU_NAME=cpu[0],
               NUMBA_CPU_FEATURES=cpu[1], PYTHONHASHSEED="0")
    cmd = ["valgrind", "--tool=cachegrind", f"--cache-sim={'yes' if cache_sim else 'no'}",
           f"--cachegrind-out-file={stem}.cg", f"--log-file={stem}.log", sys.executable,
           str(BENCH), "--no-peer", "--parcels", str(parcels), "--json", f"{stem}.json", *extra]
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
    cpu = host_cpu()
    print(f"# CPU: {cpu_model()} (Numba: {cpu[0]}); work: {' '.join(extra)}; sizes "
          f"{args.sizes[0]}, {args.sizes[1]} parcels", flush=True)
    per_step: dict[str, list[dict[str, float]]] = {t.name: [] for t in args.trees}
    for k in range(args.repeat):
        for tree in args.trees:
            rows = [run_once(tree, n, args.out, cpu, args.cache_sim, extra) for n in args.sizes]
            for n, r in zip(args.sizes, rows, strict=True):
                flag = " (compiled?)" if r["warmup_s"] > args.compile_limit else ""
                print(f"{tree.name:10} run {k} parcels {n:>8} steps {r['steps']:>6} "
                      f"particle-steps {r['particle_steps']:>11} impacts {r['impacts']:>7} "
                      f"Ir {r['counts']['Ir']:>15,}{flag}", flush=True)
            dps = rows[1]["particle_steps"] - rows[0]["particle_steps"]
            diff = {e: (rows[1]["counts"][e] - rows[0]["counts"][e]) / dps
                    for e in rows[0]["counts"]}
            per_step[tree.name].append(diff)
            print(f"{tree.name:10} run {k} per particle-step: "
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
