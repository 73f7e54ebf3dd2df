"""The drag-law registry (gas/drag_laws.py): each law one compiled function, every path calls it.

A test-only law, twice the Stokes drag (``f = 2``), is registered in a fresh interpreter with
its own Numba cache (the kernels freeze the registry when they are compiled) and run through
every path: the NumPy API of ``gas.drag`` (the gas solver's coupling and the single impact use
it), the time-step choice, and a particle relaxing in a uniform stream by the fused steps
(``run_steps``) and one step per call (``advance``), both against the closed form
``v = u + (v0 - u) e^{-2 t / tau}``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from particle_erosion.config import GasConfig
from particle_erosion.gas import drag_laws
from particle_erosion.gas.drag import DRAG_LAWS, drag_rate

MU = 1e-2
RHO = 2650.0
D = 50e-6


def test_the_kernels_codes_and_the_numpy_laws_come_from_the_registry():
    from particle_erosion.engine import kernels as kn

    assert kn.DRAG_LAW_CODES == drag_laws.drag_law_codes()
    assert list(DRAG_LAWS) == list(drag_laws.DRAG_LAW_REGISTRY)
    assert sorted(kn.DRAG_LAW_CODES.values()) == list(range(len(kn.DRAG_LAW_CODES)))
    assert GasConfig(drag_law="tenneti").drag_law == "tenneti"
    # the hot-slot flight's vectorised form (engine.flight._flight) is Stokes for code 0 and
    # Schiller-Naumann for the codes up to FAST_DRAG_LAWS
    assert kn.FAST_DRAG_LAWS == 1
    assert (kn.DRAG_LAW_CODES["stokes"], kn.DRAG_LAW_CODES["schiller-naumann"]) == (0, 1)


@pytest.mark.parametrize("name", list(drag_laws.DRAG_LAW_REGISTRY))
def test_every_path_of_a_law_is_its_one_function(name):
    """The NumPy API (arrays and floats) and the kernels' dispatcher give the law's own
    function's bits."""
    law = drag_laws.DRAG_LAW_REGISTRY[name]
    rng = np.random.default_rng(law.code)
    re = 10 ** rng.uniform(-3, 4, 200)
    eps = rng.uniform(0.4, 1.0, 200)
    own = np.array([law.factor(a, b) for a, b in zip(re, eps, strict=True)])
    np.testing.assert_array_equal(DRAG_LAWS[name](re, eps), own)
    np.testing.assert_array_equal(
        [drag_laws.drag_factor(a, b, law.code) for a, b in zip(re, eps, strict=True)], own)
    slip = re[0] * MU / (1.225 * D)
    f = law.factor(slip * (1.225 * D / MU), eps[0])  # Re = slip rho_f d / mu
    want = f * (18.0 * MU / (RHO * D * D))  # f / tau_p (drag_laws.relaxation_rate)
    assert drag_rate(name, float(slip), D, RHO, 1.225, MU, float(eps[0])) == want
    assert drag_rate(name, np.array([slip]), D, RHO, 1.225, MU, eps[:1])[0] == want


def test_a_law_cannot_be_registered_twice_or_after_the_kernels_are_compiled():
    import particle_erosion.engine.kernels  # noqa: F401

    with pytest.raises(ValueError, match="already registered"):
        drag_laws.register_drag_law("stokes", drag_laws.stokes)
    with pytest.raises(ValueError, match="before particle_erosion.engine.kernels"):
        drag_laws.register_drag_law("twice-stokes", drag_laws.stokes)


TWICE_STOKES_RUN = textwrap.dedent('''
    import json, math, sys
    import numpy as np
    from numba import njit
    from particle_erosion.gas import drag_laws

    @njit(**drag_laws.LAW_OPTIONS)
    def twice_stokes(re, eps):
        """A test-only law: twice the Stokes drag."""
        return 2.0

    drag_laws.register_drag_law("twice-stokes", twice_stokes)   # the one registry entry

    from particle_erosion.engine import kernels as kn
    from particle_erosion.config import CaseConfig
    from particle_erosion.gas.drag import DRAG_LAWS, drag_rate
    from particle_erosion.simulation import Simulation

    MU, RHO, D = {MU!r}, {RHO!r}, {D!r}
    TAU = RHO * D * D / (18.0 * MU)
    U, V0, X0 = [10.0, -2.0], [-5.0, 3.0], [-1.0e-3, 0.5e-3]
    cfg = CaseConfig.model_validate({{
        "domain": {{"x": [-1.5e-3, 3e-3], "y": [-1.5e-3, 1.5e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"}},
        "gas": {{"viscosity": MU, "velocity": U, "drag_law": "twice-stokes"}},
        "particles": {{"density": RHO, "diameter": {{"distribution": "constant", "value": D}}}},
        "injection": {{"position": X0, "width": 1e-30, "velocity": V0, "parcels": 1,
                      "parcel_rate": 1e9}},
        "contact": {{"restitution": "0.6,0.8"}},
        "run": {{"trajectories": 0, "end_time": 2.0 * TAU}},
        "walls": [{{"type": "polyline", "name": "far",
                    "points": [[9e-3, -0.1e-3], [9e-3, 0.1e-3]]}}],
    }})
    out = {{"code": kn.DRAG_LAW_CODES["twice-stokes"], "tau": TAU,
           "rate": drag_rate("twice-stokes", 3.0, D, RHO, 1.225, MU),
           "rates": drag_rate("twice-stokes", np.array([0.0, 3.0, 3e3]), D, RHO, 1.225,
                              MU).tolist(),
           "factors": DRAG_LAWS["twice-stokes"](np.array([1e-3, 1.0, 1e4])).tolist()}}
    for path in ("fused", "per-step"):
        sim = Simulation(cfg)
        out[path + " dt"] = sim.stepper.choose_dt(0.0)
        if path == "fused":
            assert sim.stepper.fused
            sim.run()
        else:
            while not sim.finished:
                sim.step()
        p = sim.p
        out[path] = {{"x": p.x[0].tolist(), "v": p.v[0].tolist(), "steps": sim.state.step,
                     "t": sim.state.time - float(p.t_inject[0]), "status": int(p.status[0])}}
    json.dump(out, open(sys.argv[1], "w"))
''')


def test_a_registered_law_runs_through_every_path(tmp_path):
    """One function and one registry entry: the law reaches the NumPy API, the time step and
    both of the engine's ways of stepping (compiled afresh in a subprocess: about two
    minutes of one core)."""
    script = tmp_path / "twice_stokes.py"
    script.write_text(TWICE_STOKES_RUN.format(MU=MU, RHO=RHO, D=D))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba_cache")}
    done = subprocess.run([sys.executable, str(script), str(tmp_path / "out.json")], env=env,
                          capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads((tmp_path / "out.json").read_text())
    tau = out["tau"]
    assert out["code"] == len(drag_laws.DRAG_LAW_REGISTRY)
    assert out["rate"] == pytest.approx(2.0 / tau, rel=1e-15)
    np.testing.assert_allclose(out["rates"], 2.0 / tau, rtol=1e-15)
    assert out["factors"] == [2.0, 2.0, 2.0]
    # the time step: a fifth of the drag time (run.drag_time_fraction), tau / 2 at this law
    from particle_erosion.config import RunConfig

    fraction = RunConfig().drag_time_fraction
    for path in ("fused", "per-step"):
        assert out[path + " dt"] == pytest.approx(fraction * tau / 2.0, rel=1e-14)
    u, v0, x0 = np.array([10.0, -2.0]), np.array([-5.0, 3.0]), np.array([-1.0e-3, 0.5e-3])
    for path in ("fused", "per-step"):
        run = out[path]
        assert run["status"] == 1 and run["steps"] > 10  # ACTIVE
        t = run["t"]
        dec = np.exp(-2.0 * t / tau)
        np.testing.assert_allclose(run["v"], u + (v0 - u) * dec, rtol=0, atol=1e-11)
        np.testing.assert_allclose(run["x"], x0 + u * t + (v0 - u) * (tau / 2.0) * (1 - dec),
                                   rtol=0, atol=1e-15)
    np.testing.assert_array_equal(out["fused"]["v"], out["per-step"]["v"])
    np.testing.assert_array_equal(out["fused"]["x"], out["per-step"]["x"])
