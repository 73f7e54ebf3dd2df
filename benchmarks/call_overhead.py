"""Cost of one compiled call from Python: ``Stepper.advance`` with no particle and
``Stepper.run_steps`` of no step (the containers' typing at each call, ``docs/engine_state.md``).

    .venv/bin/python benchmarks/call_overhead.py

Prints the best of 5 x 2000 calls of each, in microseconds (a small cascade; its kernels
compiled, or loaded from the cache, by a first call that is not timed).
"""

from __future__ import annotations

import time

import numpy as np

from particle_erosion.config import load_run_config
from particle_erosion.simulation import Simulation

CALLS = 2000
REPEATS = 5


def best_us(fn) -> float:
    """Best of :data:`REPEATS` mean times (us) of :data:`CALLS` calls of ``fn``."""
    best = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(CALLS):
            fn()
        best.append((time.perf_counter() - t0) / CALLS * 1e6)
    return min(best)


def main() -> None:
    cfg, _ = load_run_config("cascade", ["injection.parcels=200"])
    stp = Simulation(cfg).stepper
    idx = np.empty(0, dtype=np.int64)
    ids = np.zeros(0, dtype=np.int64)
    stp.advance(idx)
    stp.run_steps(0, 1.0, ids)
    print(f"advance {best_us(lambda: stp.advance(idx)):.1f} us, "
          f"run_steps {best_us(lambda: stp.run_steps(0, 1.0, ids)):.1f} us")


if __name__ == "__main__":
    main()
