"""Cold-cache detection for the engine's Numba kernels, and the notice run_case gives before a
compile."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import uuid
from pathlib import Path

import pytest
from numba import njit

from particle_erosion import kernel_cache
from particle_erosion.config import load_run_config
from particle_erosion.runner import run_case

TINY_KERNEL = """
from numba import njit


@njit(cache=True)
def twice(x):
    return {factor} * x
"""


def _load(path: Path):
    """Import ``path`` as a fresh module (its Numba cache goes beside it, or under
    NUMBA_CACHE_DIR when that is set)."""
    spec = importlib.util.spec_from_file_location(f"tiny_{uuid.uuid4().hex}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_function_is_cached_after_its_compile_and_not_after_an_edit(tmp_path):
    src = tmp_path / "tiny_kernel.py"
    src.write_text(TINY_KERNEL.format(factor=2.0))
    first = _load(src)
    assert not kernel_cache.is_cached(first.twice)  # a fresh folder: nothing cached
    assert first.twice(3.0) == 6.0
    assert kernel_cache.is_cached(first.twice)
    assert kernel_cache.is_cached(_load(src).twice)  # a new import finds it on disk
    # an edited source (new stamp): Numba recompiles, and is_cached says so
    src.write_text(TINY_KERNEL.format(factor=3.0))
    stat = src.stat()
    os.utime(src, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))
    edited = _load(src)
    assert not kernel_cache.is_cached(edited.twice)
    assert edited.twice(3.0) == 9.0
    assert kernel_cache.is_cached(edited.twice)


def test_a_function_without_a_disk_cache_is_not_cached():
    @njit
    def plain(x):
        return x + 1.0

    assert plain(1.0) == 2.0
    assert not kernel_cache.is_cached(plain)


def test_a_cold_cache_dir_needs_compiling(tmp_path):
    """A fresh NUMBA_CACHE_DIR (as on a new machine): the engine needs compiling, and the
    notice says so with the measured figure."""
    code = ("from particle_erosion import kernel_cache as k\n"
            "print(k.kernels_need_compiling())\n"
            "print(k.compile_notice())\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out == ["True", "compiling the engine's kernels, once: about "
                   f"{kernel_cache.ENGINE_COMPILE_S:.0f} s"]


def test_an_engine_kernel_is_cached_once_compiled():
    from particle_erosion import kernels_numba as kn

    kn.run_workspace(4, 3)  # compiles it, or loads it from the cache
    assert kernel_cache.is_cached(kn.run_workspace)
    assert kernel_cache.kernels_need_compiling(("run_workspace",)) is False


def test_no_notice_where_numba_internals_differ(monkeypatch):
    def changed(_dispatcher):
        raise AttributeError("'FunctionCache' object has no attribute '_cache_file'")

    monkeypatch.setattr(kernel_cache, "is_cached", changed)
    with pytest.raises(AttributeError):
        kernel_cache.kernels_need_compiling()
    assert kernel_cache.compile_notice() is None


class _Stop(Exception):
    """Raised in place of building the simulation: the test only wants what came before."""


@pytest.mark.parametrize(("cold", "backend", "expected"), [
    (True, "numba", ["compiling the engine's kernels, once: about "
                     f"{kernel_cache.ENGINE_COMPILE_S:.0f} s"]),
    (False, "numba", []),
    (True, "numpy", []),
])
def test_run_case_gives_the_notice_before_building_the_run(monkeypatch, tmp_path, cold, backend,
                                                           expected):
    lines: list[str] = []

    def no_simulation(*_args, **_kwargs):
        lines.append("<simulation built>")
        raise _Stop

    monkeypatch.setattr(kernel_cache, "kernels_need_compiling", lambda *a: cold)
    monkeypatch.setattr("particle_erosion.runner.Simulation", no_simulation)
    cfg, path = load_run_config("cascade", [f"run.backend={backend}"])
    with pytest.raises(_Stop):
        run_case(cfg, tmp_path / "out", base_dir=path.parent, log=lines.append)
    assert lines == [*expected, "<simulation built>"]
