"""The drag laws, each written once as a compiled scalar function, and their registry.

A law is the correction ``f(Re_p, eps_f)`` to Stokes drag (:mod:`particle_erosion.gas.drag`
describes the laws and their papers): the relaxation rate is ``f / tau_p``. Each law here is
one ``@njit`` function of two floats, ``(Re_p, eps_f) -> f``, and one entry of
:data:`DRAG_LAW_REGISTRY` (name, kernel code, function). Every path calls these functions:

* the engine's kernels (:mod:`particle_erosion.engine.kernels`) through :func:`drag_factor`,
  the dispatcher generated from the registry (the law's integer code picks the function),
  in flight, at a contact's onset and in the time-step choice;
* the time step of :class:`~particle_erosion.engine.stepper.Stepper` (the compiled choice);
* the NumPy API of :mod:`particle_erosion.gas.drag` (``drag_rate``, ``DRAG_LAWS``), which the
  gas solver's coupling and the single-impact model use, through :func:`factor_array`.

Adding a law is one function below and one :func:`register_drag_law` call (or, at run time,
a call before :mod:`particle_erosion.engine.kernels` is first imported: the kernels freeze the
dispatcher). ``stokes`` (code 0) and ``schiller-naumann`` (code 1) are also called by the
vectorised hot-slot flight (``engine.flight._flight``): Schiller-Naumann through
:func:`schiller_naumann_of_power`, the same formula given ``Re^0.687`` by polynomials (no
libm); every other law takes the engine's scalar path (``engine.particle_step.advance``).
"""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

LAW_OPTIONS = {"cache": True, "error_model": "numpy"}
"""Compile options of a law: cached on disk, NumPy's float semantics (a division by zero gives
``inf``, not an exception), as the kernels that call it."""

SCHILLER_NAUMANN_COEFF = 0.15
"""Schiller & Naumann (1933): ``f = 1 + 0.15 Re^0.687`` for ``Re < 1000``."""

SCHILLER_NAUMANN_EXPONENT = 0.687
"""Exponent of the Schiller & Naumann correction."""

NEWTON_REGIME_RE = 1000.0
"""Above this Reynolds number the drag coefficient is taken constant."""

NEWTON_DRAG_COEFF = 0.44
"""``C_D = 0.44`` in the Newton regime, so ``f = 0.44 Re / 24``."""

STOKES_CD_RE = 24.0
"""``C_D Re = 24`` of Stokes drag: the Newton regime's ``f = 0.44 Re / 24``."""

NEWTON_FACTOR = NEWTON_DRAG_COEFF / STOKES_CD_RE
"""``f / Re = 0.44 / 24`` in the Newton regime, as one factor (a multiplication, no division,
in the vectorised flight's loop)."""

STOKES_RATE_FACTOR = 18.0
"""``18`` of the Stokes relaxation rate ``1 / tau_p = 18 mu / (rho_p d^2)`` (1)."""

WEN_YU_EXPONENT = -2.65
"""Wen & Yu (1966) voidage exponent on ``beta`` (Gidaspow 1994): ``eps_f^-2.65``; the
per-particle force carries ``eps_f^-1.65``, the relaxation rate ``eps_f^-2.65``."""

TENNETI_A = 5.81
"""Tenneti et al. (2011): coefficient of ``phi / eps_f^3`` in ``F_phi``."""

TENNETI_B = 0.48
"""Tenneti et al. (2011): coefficient of ``phi^(1/3) / eps_f^4`` in ``F_phi``."""

TENNETI_C = 0.95
"""Tenneti et al. (2011): first coefficient of ``F_phi,Re = phi^3 Re (C + D phi^3/eps_f^2)``."""

TENNETI_D = 0.61
"""Tenneti et al. (2011): second coefficient of ``F_phi,Re``."""


# -- the laws: f(Re_p, eps_f) ------------------------------------------------------------------
@njit(**LAW_OPTIONS)
def stokes(re, eps):
    """Stokes drag: ``f = 1`` (whatever ``eps_f``)."""
    return 1.0


@njit(cache=True, inline="always", error_model="numpy")
def schiller_naumann_of_power(re, re_power):
    """Schiller-Naumann from ``Re`` and ``re_power = Re^0.687``: ``f = 1 + 0.15 Re^0.687``
    (``Re < 1000``), ``0.44 Re / 24`` above. The law's one formula: :func:`schiller_naumann`
    gives it ``Re^0.687`` by libm's power, the engine's vectorised flight
    (``engine.flight._flight``) by its libm-free ``exp(0.687 ln Re)``."""
    if re < NEWTON_REGIME_RE:
        return 1.0 + SCHILLER_NAUMANN_COEFF * re_power
    return NEWTON_FACTOR * re


@njit(**LAW_OPTIONS)
def schiller_naumann(re, eps):
    """Schiller-Naumann: ``f = 1 + 0.15 Re^0.687`` (``Re < 1000``), ``0.44 Re / 24`` above
    (:func:`schiller_naumann_of_power`); ``eps_f`` is not read."""
    return schiller_naumann_of_power(re, re**SCHILLER_NAUMANN_EXPONENT)


@njit(**LAW_OPTIONS)
def wen_yu(re, eps):
    """Wen & Yu (1966) as in Gidaspow (1994): ``f = eps_f^-2.65 f_SN(eps_f Re)``."""
    return eps**WEN_YU_EXPONENT * schiller_naumann(eps * re, 1.0)


@njit(**LAW_OPTIONS)
def tenneti(re, eps):
    """Tenneti, Garg & Subramaniam (2011): ``f = eps_f F(phi, eps_f Re)``
    (:mod:`particle_erosion.gas.drag`)."""
    re_eps = eps * re
    phi = 1.0 - eps
    f_phi = TENNETI_A * phi / eps**3 + TENNETI_B * np.cbrt(phi) / eps**4
    f_phi_re = phi**3 * re_eps * (TENNETI_C + TENNETI_D * phi**3 / eps**2)
    return eps * (schiller_naumann(re_eps, 1.0) / eps**3 + f_phi + f_phi_re)


# -- the relaxation rate f / tau_p, composed once -------------------------------------------
@njit(**LAW_OPTIONS)
def reynolds_per_speed(gas_density, viscosity, diameter):
    """``Re_p / |u - v| = rho_f d / mu`` (s/m): the particle Reynolds number is the slip speed
    times this (the engine keeps it per particle, ``DRAG_K_RE``)."""
    return gas_density * diameter / viscosity


@njit(**LAW_OPTIONS)
def stokes_rate(viscosity, density, diameter):
    """``1 / tau_p = 18 mu / (rho_p d^2)`` (1/s), the Stokes relaxation rate (the engine keeps
    it per particle, ``DRAG_K_STOKES``)."""
    return STOKES_RATE_FACTOR * viscosity / (density * diameter * diameter)


@njit(**LAW_OPTIONS)
def relaxation_rate(factor, stokes):
    """The drag relaxation rate ``f / tau_p`` (1/s) from a law's correction ``factor``
    (``f(Re_p, eps_f)``) and the Stokes rate ``stokes`` (:func:`stokes_rate`): the one
    composition, in the engine's flight (scalar and vectorised), its contact onsets and time
    step, and in :func:`particle_erosion.gas.drag.drag_rate`."""
    return factor * stokes


@njit(**LAW_OPTIONS)
def rate_factors(gas_density, viscosity, density, diameter, re_out, stokes_out):
    """``re_out[k]``, ``stokes_out[k]``: :func:`reynolds_per_speed` and :func:`stokes_rate`
    of particle ``k`` (the columns of the engine's ``drag_k``)."""
    for k in range(re_out.shape[0]):
        re_out[k] = reynolds_per_speed(gas_density, viscosity, diameter[k])
        stokes_out[k] = stokes_rate(viscosity, density[k], diameter[k])


# -- the registry ------------------------------------------------------------------------------
@dataclass(frozen=True)
class DragLaw:
    """One registered law: its name (``gas.drag_law``), integer code in the kernels, compiled
    ``f(Re, eps_f)``, and whether it reads ``eps_f`` (then ``eps_f`` must be in ``(0, 1]``)."""

    name: str
    code: int
    factor: object
    reads_eps: bool


DRAG_LAW_REGISTRY: dict[str, DragLaw] = {}
"""The drag laws by name, in the order of their codes."""

ENGINE_MODULE = "particle_erosion.engine.kernels"
"""The module whose kernels freeze :func:`drag_factor` when it is imported."""


def register_drag_law(name: str, factor, *, reads_eps: bool = False) -> DragLaw:
    """Add the law ``factor`` (an ``@njit(**LAW_OPTIONS)`` function ``(Re, eps_f) -> f``)
    under ``name``, with the next free code; regenerates :func:`drag_factor`.

    Raises
    ------
    ValueError
        If ``name`` is taken, or the engine's kernels were already imported (they hold the
        dispatcher of the laws registered before).
    """
    if name in DRAG_LAW_REGISTRY:
        raise ValueError(f"drag law {name!r} is already registered")
    if hasattr(sys.modules.get(ENGINE_MODULE), "DRAG_LAW_CODES"):  # (not while it imports)
        raise ValueError(f"drag law {name!r}: register it before {ENGINE_MODULE} is imported")
    law = DragLaw(name, len(DRAG_LAW_REGISTRY), factor, reads_eps)
    DRAG_LAW_REGISTRY[name] = law
    global drag_factor
    drag_factor = _make_dispatcher()
    return law


def _make_dispatcher():
    """The compiled ``drag_factor(re, eps, code)``: the registered law of that code (NaN for
    none), one ``if`` per law. Written as source so that it is a plain chain of branches and
    calls (as a hand-written dispatcher); not cached on disk itself, as its callers are."""
    names = {f"_law_{law.code}": law.factor for law in DRAG_LAW_REGISTRY.values()}
    lines = ["def drag_factor(re, eps, code):"]
    for law in DRAG_LAW_REGISTRY.values():
        lines += [f"    if code == {law.code}:", f"        return _law_{law.code}(re, eps)"]
    lines.append("    return math.nan")
    scope = {"math": math, **names}
    exec("\n".join(lines), scope)  # noqa: S102 (source built from the registry above)
    return njit(error_model="numpy")(scope["drag_factor"])


drag_factor = None
"""``f(Re, eps_f)`` of the law with code ``code`` (compiled, :func:`_make_dispatcher`)."""

register_drag_law("stokes", stokes)
register_drag_law("schiller-naumann", schiller_naumann)
register_drag_law("wen-yu", wen_yu, reads_eps=True)
register_drag_law("tenneti", tenneti, reads_eps=True)


def drag_law_codes() -> dict[str, int]:
    """``{name: code}`` of the registered laws (the kernels' ``DRAG_LAW_CODES``)."""
    return {name: law.code for name, law in DRAG_LAW_REGISTRY.items()}


def registry_stamp() -> str:
    """SHA-256 of this module's source and of the registered laws (name, code, function): the
    kernels keep it among their constants, so that a changed or added law drops their cache
    (:func:`~particle_erosion.kernel_cache.drop_stale_kernels`)."""
    h = hashlib.sha256(Path(__file__).read_bytes())
    for law in DRAG_LAW_REGISTRY.values():
        fn = getattr(law.factor, "py_func", law.factor)
        h.update(f"{law.name}={law.code}:{fn.__module__}.{fn.__qualname__}:{law.reads_eps}"
                 .encode())
        code = getattr(fn, "__code__", None)
        if code is not None:
            h.update(code.co_code)
            h.update(repr(code.co_consts).encode())
    return h.hexdigest()


def _fill(re, eps, code, out):
    """``out[k] = drag_factor(re[k], eps[k], code)`` (compiled by :func:`_filler`)."""
    for k in range(out.size):
        out[k] = drag_factor(re[k], eps[k], code)


_fillers: dict[int, object] = {}


def factor_array(name: str, reynolds, eps_f) -> np.ndarray:
    """``f(Re, eps_f)`` of the registered law ``name`` over arrays (broadcast together), by
    the law's compiled scalar function, element by element."""
    code = DRAG_LAW_REGISTRY[name].code
    re, eps = np.broadcast_arrays(np.asarray(reynolds, dtype=float),
                                  np.asarray(eps_f, dtype=float))
    out = np.empty(re.shape)
    _filler()(np.ascontiguousarray(re).reshape(-1), np.ascontiguousarray(eps).reshape(-1),
              code, out.reshape(-1))
    return out


def _fill_rates(slip, diameter, density, eps, gas_density, viscosity, code, out):
    """``out[k]``: the relaxation rate of particle ``k`` (compiled by :func:`_rate_filler`)."""
    for k in range(out.size):
        re = slip[k] * reynolds_per_speed(gas_density, viscosity, diameter[k])
        out[k] = relaxation_rate(drag_factor(re, eps[k], code),
                                 stokes_rate(viscosity, density[k], diameter[k]))


_rate_fillers: dict[int, object] = {}


def rate_array(name: str, slip, diameter, density, gas_density: float, viscosity: float,
               eps_f) -> np.ndarray:
    """The relaxation rate ``f(Re_p, eps_f) / tau_p`` (1/s) of the registered law ``name``
    over arrays (broadcast together), element by element by the compiled
    :func:`reynolds_per_speed`, the law, :func:`stokes_rate` and :func:`relaxation_rate`."""
    code = DRAG_LAW_REGISTRY[name].code
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float)
                                   for a in (slip, diameter, density, eps_f)))
    out = np.empty(arrays[0].shape)
    flat = [np.array(a, dtype=float).reshape(-1) for a in arrays]  # (writable copies)
    key = id(drag_factor)
    if key not in _rate_fillers:
        _rate_fillers.clear()
        _rate_fillers[key] = njit(error_model="numpy")(_fill_rates)
    _rate_fillers[key](*flat, float(gas_density), float(viscosity), code, out.reshape(-1))
    return out if out.ndim else out[()]


def _filler():
    """:func:`_fill` compiled against the current :func:`drag_factor` (a law registered after
    its first use gets a new one)."""
    key = id(drag_factor)
    if key not in _fillers:
        _fillers.clear()
        _fillers[key] = njit(error_model="numpy")(_fill)
    return _fillers[key]
