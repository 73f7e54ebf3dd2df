"""Alternating ``cascade_throughput.py`` runs of two source trees, pinned to one core.

Runs ``cascade_throughput.py --no-peer --json`` with ``PYTHONPATH`` on each tree's ``src`` in
turn (the order swapped every pair), ``taskset -c CORE``, and prints each run (with the load
at its start), then each tree's sorted rates by CPU time, their medians, the ratio of the
medians and the pair ratios, first tree over second:

    python benchmarks/throughput_pairs.py OUT_DIR RUNS TREE_A TREE_B [-- cascade_throughput args]

``TREE_A``, ``TREE_B``: folders holding ``src/particle_erosion`` (e.g. two git worktrees).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().with_name("cascade_throughput.py")


def run_once(tree: Path, out: Path, core: int, extra: list[str]) -> dict:
    """One ``cascade_throughput.py`` run of ``tree``; its row, with the load at its start."""
    load = os.getloadavg()[0]
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    subprocess.run(["taskset", "-c", str(core), sys.executable, str(BENCH), "--no-peer",
                    "--json", str(out), *extra], env=env, check=True, capture_output=True)
    row = json.loads(out.read_text())["ours"][0]
    row["load"] = load
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("runs", type=int)
    ap.add_argument("trees", type=Path, nargs=2)
    ap.add_argument("--core", type=int, default=1)
    args, extra = ap.parse_known_args()
    extra = [a for a in extra if a != "--"]
    args.out.mkdir(parents=True, exist_ok=True)
    names = [t.name for t in args.trees]
    rates: dict[str, list[float]] = {n: [] for n in names}
    for k in range(args.runs):
        order = list(zip(names, args.trees, strict=True))
        for name, tree in order if k % 2 == 0 else order[::-1]:
            r = run_once(tree, args.out / f"{name}-{k}.json", args.core, extra)
            rate = r["particle_steps_per_cpu_s"] / 1e6
            rates[name].append(rate)
            print(f"{name:10} run {k} load {r['load']:4.2f} steps {r['steps']} particle-steps "
                  f"{r['particle_steps']} impacts {r['impacts']} cpu {r['cpu_s']:.3f} s "
                  f"{rate:.2f} M/cpu-s", flush=True)
    med = {n: statistics.median(v) for n, v in rates.items()}
    for n, v in rates.items():
        print(f"{n}: {', '.join(f'{x:.2f}' for x in sorted(v))}; median {med[n]:.2f}")
    pairs = [a / b for a, b in zip(rates[names[0]], rates[names[1]], strict=True)]
    print(f"ratio of medians {med[names[0]] / med[names[1]]:.3f}; pair ratios "
          f"{min(pairs):.3f}-{max(pairs):.3f}, median {statistics.median(pairs):.3f}")


if __name__ == "__main__":
    main()
