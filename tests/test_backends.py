"""The engine's two ways of stepping, whole steps in one compiled call (``run_steps``) and one
step at a time (``advance``), take the same steps; the compiled calls' buffers and blocks
change no result."""

from __future__ import annotations

import numpy as np
import pytest

from particle_erosion.config import load_run_config
from particle_erosion.simulation import Simulation

COMPARED = ("element", "t_onset", "t_end", "vx_in", "vy_in", "vx_out", "vy_out", "e_n",
            "work_normal", "work_tangential", "max_overlap", "erosion", "steps")


def test_fused_steps_equal_python_steps():
    """The Numba backend's whole-step calls (run without a progress callback) take the same
    steps as the per-step path (Simulation.step with the Numba advance)."""
    cfg, _ = load_run_config("cascade", ["injection.parcels=80", "run.trajectories=5"])
    fused = Simulation(cfg)
    fused.run(max_steps=400)
    steps = Simulation(cfg)
    for _ in range(400):
        if steps.finished:
            break
        steps.step()
    assert fused.state.step == steps.state.step == 400
    assert fused.state.particle_steps == steps.state.particle_steps
    assert fused.state.time == pytest.approx(steps.state.time, rel=1e-12)
    assert fused.state.exits == steps.state.exits
    assert len(fused.events) == len(steps.events) > 20
    a, b = fused.events.columns(), steps.events.columns()
    # the same events; two contacts ending in one step may be recorded in either order
    # (the fused call by contact end, the per-step path by particle)
    oa, ob = (np.lexsort((ev["t_onset"], ev["particle"])) for ev in (a, b))
    a, b = ({c: ev[c][o] for c in COMPARED} for ev, o in ((a, oa), (b, ob)))
    for c in COMPARED:
        np.testing.assert_allclose(a[c].astype(float), b[c].astype(float), rtol=1e-9,
                                   atol=1e-12 * np.nanmax(np.abs(b[c].astype(float))),
                                   err_msg=c)
    np.testing.assert_allclose(fused.p.x, steps.p.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(fused.trajectories), np.array(steps.trajectories),
                               rtol=0, atol=1e-12)


def test_a_compiled_call_grows_its_event_buffer_instead_of_stopping():
    """A fused call given an event buffer far too small for its steps' impacts grows it (the
    impacts of many steps in one call) and records the same events as a normal run; before,
    a call stopped after any step that left less than 4 rows per particle in the domain."""
    cfg, _ = load_run_config("cascade", ["injection.parcels=200", "run.trajectories=0",
                                         "injection.parcel_rate=1e11"])
    ref = Simulation(cfg)
    ref.run(max_steps=300)
    small = Simulation(cfg)
    small.stepper.ev = np.zeros((2, small.stepper.ev.shape[1], 8))  # 16 events, blocks of 8
    calls = []
    fused = small._fused_steps

    def counted(k_max, next_out):
        calls.append(fused(k_max, next_out))
        return calls[-1]

    small._fused_steps = counted
    small.run(max_steps=300)
    assert small.state.step == ref.state.step == 300
    assert len(small.events) == len(ref.events) > 100
    assert small.stepper.ev.shape[0] * small.stepper.ev.shape[2] > 16
    # a call stops for its buffer only once its events pass half of it (then the next call
    # starts with the grown buffer): a few calls of tens of steps each, not one per step
    assert len(calls) <= 4 and min(calls[:-1]) >= 50 and max(calls) >= 100
    a, b = small.events.columns(), ref.events.columns()
    # within a step, events come in slot order, which a call's start resets to id order
    oa = np.lexsort((a["particle"], a["t_onset"]))
    ob = np.lexsort((b["particle"], b["t_onset"]))
    for c in COMPARED:
        np.testing.assert_array_equal(a[c][oa], b[c][ob], err_msg=c)


def test_blocks_of_slots_change_no_result(monkeypatch):
    """A compiled step takes its slots through the phases in blocks (``HOT_BLOCK``): blocks of
    7 slots (dozens per step) and one block for all record the same events, bit for bit, and
    leave the same particles where they were."""
    from particle_erosion.engine import kernels as kn

    cfg, _ = load_run_config("cascade", ["injection.parcels=200", "run.trajectories=0",
                                         "injection.parcel_rate=1e11"])
    runs = {}
    for block in (7, 1 << 30):
        monkeypatch.setattr(kn, "HOT_BLOCK", block)
        sim = Simulation(cfg)
        sim.run(max_steps=300)
        runs[block] = sim
    a, b = (runs[k] for k in runs)
    assert a.state.step == b.state.step == 300
    assert len(a.events) == len(b.events) > 100
    ea, eb = a.events.columns(), b.events.columns()
    for c in ("particle", *COMPARED):
        np.testing.assert_array_equal(ea[c], eb[c], err_msg=c)
    np.testing.assert_array_equal(a.p.x, b.p.x)
    np.testing.assert_array_equal(a.p.status, b.p.status)


def test_centre_moved_inside_a_blade_is_flagged():
    """A particle put inside a closed wall is flagged at the next inside-solid check."""
    cfg, _ = load_run_config("cascade", ["injection.parcels=20", "run.trajectories=0",
                                         "injection.parcel_rate=1e11"])
    sim = Simulation(cfg)
    sim.run(max_steps=3)
    ws = sim.walls.collision
    i = int(sim.active_indices()[0])
    # half a radius under a blade's face, where the section is thick enough
    under = 0.5 * (ws.a + ws.b) - 0.5 * sim.p.radius[i] * ws.normal
    ok = np.flatnonzero(sim.grid.inside_solid(under) & ws.closed[ws.wall_index])
    assert ok.size > 10
    sim.p.x[i] = under[ok[ok.size // 2]]
    sim.p.v[i] = 0.0
    sim.run(max_steps=20)
    assert (i, "centre inside a solid wall") in sim.state.errors
    assert sim.p.status[i] == 4 and sim.ledger().balanced


def test_ctrl_c_waits_for_the_end_of_a_compiled_call():
    """SIGINT inside ``deferred_interrupt`` is raised once the block (a compiled call and its
    bookkeeping) is done, never in between."""
    import os
    import signal

    from particle_erosion.simulation import deferred_interrupt

    done = []
    # a background job (nohup, CI runners) may start with SIGINT ignored: install Python's
    # default handler for the test, as an interactive shell has it
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            with deferred_interrupt():
                os.kill(os.getpid(), signal.SIGINT)
                done.append("rest of the block")
        assert done == ["rest of the block"]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)


def test_a_restitution_table_gives_numpys_interpolated_targets():
    """A user's restitution table (inline): the compiled onset (``engine.numerics._interp``)
    takes the targets NumPy's ``np.interp`` gives at each recorded impact angle."""
    table = {"angle_deg": [0.0, 20.0, 45.0, 90.0], "e_n": [0.95, 0.8, 0.6, 0.5],
             "e_t": [0.99, 0.9, 0.8, 0.7]}
    spec = ("contact.restitution={angle_deg=[0.0, 20.0, 45.0, 90.0], "
            "e_n=[0.95, 0.8, 0.6, 0.5], e_t=[0.99, 0.9, 0.8, 0.7]}")
    cfg, _ = load_run_config("cascade", ["injection.parcels=60", "run.trajectories=0", spec])
    sim = Simulation(cfg)
    sim.run()
    cols = sim.events.columns()
    assert len(cols["particle"]) > 50
    deg = np.degrees(cols["angle"])
    for name in ("e_n", "e_t"):
        want = np.interp(deg, table["angle_deg"], table[name])
        np.testing.assert_allclose(cols[f"{name}_target"], want, rtol=0, atol=1e-12)
    assert np.ptp(cols["e_n_target"]) > 0.05  # the impacts span the table
