"""The README's quick start, timed: ``reproduce``, a cold and a warm ``run cascade``.

Each command runs as the user runs it, in a subprocess (``python -m particle_erosion.cli``),
and the script prints its wall time and the CPU time (user + system) of the subprocess:

(a) ``particle-erosion reproduce --quiet`` (the paper's validation tables and figures);
(b) ``particle-erosion run cascade`` with a fresh, empty ``NUMBA_CACHE_DIR``, so that the
    engine's kernels are really compiled (the first run on a new machine);
(c) the same again with that cache now filled (every later run).

For (b) and (c) it also says whether the run printed the compile notice
(:func:`particle_erosion.kernel_cache.compile_notice`): it should for (b) only.

The compile is (b) minus (c); ``particle_erosion.kernel_cache.ENGINE_COMPILE_S``, the figure
the first ``run`` announces, comes from it. The script prints the processor (model, SIMD flags,
cores) and the load average first: on a shared machine the wall times grow with the load and
the CPU times much less. Outputs go to a temporary folder, removed at the end.

    .venv/bin/python benchmarks/quickstart.py [--skip-cold] [--set KEY=VALUE ...]
        [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl")
"""The processor flags that decide NumPy's and LLVM's vector code, printed when present."""


NOTICE = "compiling the engine's kernels"
"""The start of :func:`particle_erosion.kernel_cache.compile_notice`'s line."""


CACHED_AFTER = """
from particle_erosion import kernel_cache as kc
from particle_erosion.engine import kernels as kn
print({n: kc.is_cached(getattr(kn, n)) for n in kc.ENGINE_ENTRY_POINTS})
"""
"""Which of the engine's entry kernels Numba would load from the cache (run in a subprocess)."""


def cpu_description() -> dict:
    """Processor model, its SIMD flags, core count and load average (Linux ``/proc``)."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and model in ("", platform.machine(), "x86_64"):
                model = value.strip()
            elif key.strip() == "flags" and not flags:
                flags = set(value.split())
    except OSError:
        pass
    import llvmlite.binding as llvm

    return {"model": model, "simd": [f for f in SIMD_FLAGS if f in flags],
            "llvm_cpu": llvm.get_host_cpu_name(), "cores": os.cpu_count(),
            "load_average": [round(x, 2) for x in os.getloadavg()]}


def timed(args: list[str], env: dict | None = None) -> dict:
    """Run ``python -m particle_erosion.cli ARGS``; its wall and CPU seconds and its stderr."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "particle_erosion.cli", *args],
                          env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({proc.returncode}):\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"command": "particle-erosion " + " ".join(args), "wall_s": wall, "cpu_s": cpu,
            "stderr": proc.stderr.strip()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-cold", action="store_true",
                    help="Skip (b), the cold compile (about 1.5 minutes); (c) then uses the "
                         "package's own cache.")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="Passed to `run cascade` (repeatable).")
    ap.add_argument("--json", type=Path, help="Also write the figures as JSON.")
    a = ap.parse_args()
    import numba
    import numpy

    cpu = cpu_description()
    print(f"# cpu: {cpu['model']} ({cpu['llvm_cpu']}), {cpu['cores']} cores, "
          f"SIMD {' '.join(cpu['simd']) or '-'}; load average {cpu['load_average']}")
    print(f"# python {platform.python_version()}, numpy {numpy.__version__}, "
          f"numba {numba.__version__}")
    sets = [x for kv in a.overrides for x in ("--set", kv)]
    results = {}
    with tempfile.TemporaryDirectory(prefix="quickstart-") as tmp:
        results["reproduce"] = timed(["reproduce", "--quiet", "--out", f"{tmp}/reproduce"])
        run = ["run", "cascade", "--out", f"{tmp}/cascade", *sets]
        env = None
        if not a.skip_cold:
            env = {**os.environ, "NUMBA_CACHE_DIR": f"{tmp}/numba-cache"}
            results["cascade_cold"] = timed(run, env)
            cached = subprocess.run([sys.executable, "-c", CACHED_AFTER], env=env,
                                    capture_output=True, text=True, check=True).stdout
            print(f"# entry kernels in the cache after the cold run: {cached.strip()}")
        results["cascade_warm"] = timed(run, env)
    print(f"{'command':<36} {'cache':<6} {'wall (s)':>9} {'cpu (s)':>9}  compile notice")
    labels = {"reproduce": "", "cascade_cold": "cold", "cascade_warm": "warm"}
    for key, r in results.items():
        notice = ("" if key == "reproduce" else
                  "printed" if NOTICE in r["stderr"] else "none")
        print(f"{r['command'].split(' --out')[0]:<36} {labels[key]:<6} {r['wall_s']:>9.1f} "
              f"{r['cpu_s']:>9.1f}  {notice}")
    cold_err = results.get("cascade_cold", {}).get("stderr", "")
    for line in cold_err.splitlines():
        if line.startswith(NOTICE):
            print(f"# the cold run said: {line}")
    if "cascade_cold" in results:
        compile_s = results["cascade_cold"]["wall_s"] - results["cascade_warm"]["wall_s"]
        print(f"compile (cold - warm): {compile_s:.1f} s wall")
    print(f"# load average at the end {[round(x, 2) for x in os.getloadavg()]}")
    if a.json:
        a.json.write_text(json.dumps({"cpu": cpu, "results": results}, indent=2))


if __name__ == "__main__":
    main()
