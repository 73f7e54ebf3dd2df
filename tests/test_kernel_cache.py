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
    from particle_erosion.engine import kernels as kn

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


@pytest.mark.parametrize(("cold", "expected"), [
    (True, ["compiling the engine's kernels, once: about "
            f"{kernel_cache.ENGINE_COMPILE_S:.0f} s"]),
    (False, []),
])
def test_run_case_gives_the_notice_before_building_the_run(monkeypatch, tmp_path, cold,
                                                           expected):
    lines: list[str] = []

    def no_simulation(*_args, **_kwargs):
        lines.append("<simulation built>")
        raise _Stop

    monkeypatch.setattr(kernel_cache, "kernels_need_compiling", lambda *a: cold)
    monkeypatch.setattr("particle_erosion.runner.Simulation", no_simulation)
    cfg, path = load_run_config("cascade")
    with pytest.raises(_Stop):
        run_case(cfg, tmp_path / "out", base_dir=path.parent, log=lines.append)
    assert lines == [*expected, "<simulation built>"]


CONSTANTS = "FACTOR = {factor}\n"
KERNEL_READING_AN_IMPORTED_CONSTANT = """
import sys

from numba import njit
from tiny_constants import FACTOR

from particle_erosion import kernel_cache


@njit(cache=True)
def scaled(x):
    return FACTOR * x


if {drop}:
    kernel_cache.drop_stale_kernels(sys.modules[__name__])
"""


def _scaled_after_editing_the_constant(tmp_path, monkeypatch, drop: bool) -> tuple:
    """``scaled(3)`` compiled with FACTOR = 2, then with FACTOR = 3 edited in its own module
    (the kernel's file untouched), each in a fresh import."""
    monkeypatch.syspath_prepend(str(tmp_path))
    kernel = tmp_path / "tiny_scaled.py"
    kernel.write_text(KERNEL_READING_AN_IMPORTED_CONSTANT.format(drop=drop))
    out = []
    for factor in (2.0, 3.0):
        (tmp_path / "tiny_constants.py").write_text(CONSTANTS.format(factor=factor))
        monkeypatch.delitem(sys.modules, "tiny_constants", raising=False)
        out.append(_load_registered(kernel, monkeypatch).scaled(3.0))
    return tuple(out)


def _load_registered(path: Path, monkeypatch):
    """As :func:`_load`, with the module in ``sys.modules`` while it runs (as an import
    leaves it), so that it can hand itself to drop_stale_kernels."""
    name = f"tiny_{uuid.uuid4().hex}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, name, module)
    spec.loader.exec_module(module)
    return module


def test_numba_alone_keeps_a_kernel_compiled_with_an_old_imported_constant(tmp_path,
                                                                            monkeypatch):
    """The hazard drop_stale_kernels is for: Numba's cache checks the kernel's own file only,
    so an edited constant in another module gives the old kernel back."""
    assert _scaled_after_editing_the_constant(tmp_path, monkeypatch, drop=False) == (6.0, 6.0)


def test_drop_stale_kernels_recompiles_after_an_imported_constant_changed(tmp_path,
                                                                          monkeypatch):
    assert _scaled_after_editing_the_constant(tmp_path, monkeypatch, drop=True) == (6.0, 9.0)


def test_drop_stale_kernels_keeps_kernels_of_the_same_constants(tmp_path, monkeypatch):
    """A second import with the same constants finds the stamp equal and keeps the cache."""
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "tiny_constants.py").write_text(CONSTANTS.format(factor=2.0))
    kernel = tmp_path / "tiny_scaled.py"
    kernel.write_text(KERNEL_READING_AN_IMPORTED_CONSTANT.format(drop=False))
    first = _load(kernel)
    assert kernel_cache.drop_stale_kernels(first)       # no stamp yet: dropped, stamp written
    assert first.scaled(3.0) == 6.0
    second = _load(kernel)
    assert not kernel_cache.drop_stale_kernels(second)  # same constants: kept
    assert kernel_cache.is_cached(second.scaled)


def test_the_engine_kernels_stamp_their_constants():
    from particle_erosion.engine import kernels as kn

    stamp = (Path(kn.run_steps._cache._cache_path)
             / ("numerics" + kernel_cache.CONSTANTS_STAMP_SUFFIX))
    assert stamp.read_text() == kernel_cache.kernels_fingerprint(kn.KERNEL_MODULES)
    assert not kernel_cache.drop_stale_kernels(kn.KERNEL_MODULES)


CALLEE = "from numba import njit\n\n\n@njit(cache=True)\ndef part(x):\n    return {factor} * x\n"
CALLER = """
import sys

from numba import njit
from tiny_callee import part

from particle_erosion import kernel_cache


@njit(cache=True)
def whole(x):
    return part(x) + 1.0


if {drop}:
    kernel_cache.drop_stale_kernels((sys.modules["tiny_callee"], sys.modules[__name__]))
"""


def _whole_after_editing_the_callee(tmp_path, monkeypatch, drop: bool) -> tuple:
    """``whole(3)`` compiled with a callee of another module returning ``2 x``, then with that
    callee's source edited to ``3 x`` (the caller's file untouched), each in a fresh import."""
    monkeypatch.syspath_prepend(str(tmp_path))
    caller = tmp_path / "tiny_whole.py"
    caller.write_text(CALLER.format(drop=drop))
    out = []
    for factor in ("2.0", "3.00"):  # (another size: Numba's own stamp of the callee changes)
        (tmp_path / "tiny_callee.py").write_text(CALLEE.format(factor=factor))
        monkeypatch.delitem(sys.modules, "tiny_callee", raising=False)
        out.append(_load_registered(caller, monkeypatch).whole(3.0))
    return tuple(out)


def test_numba_alone_keeps_a_caller_compiled_with_an_old_callee(tmp_path, monkeypatch):
    """Why the engine's phases are stamped together: Numba's cache of a kernel checks its own
    file only, not the file of a kernel it calls."""
    assert _whole_after_editing_the_callee(tmp_path, monkeypatch, drop=False) == (7.0, 7.0)


def test_drop_stale_kernels_recompiles_a_caller_after_its_callee_changed(tmp_path,
                                                                       monkeypatch):
    assert _whole_after_editing_the_callee(tmp_path, monkeypatch, drop=True) == (7.0, 10.0)
