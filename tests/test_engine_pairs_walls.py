"""Pair contacts with walls in the engine (engine/pairs.py, docs/pair_contacts.md): a body the
pair phase moved is handed back to the engine's flight where its contact ends, a pair onset
past a body's wall horizon waits, a pair found overlapping opens late (counted); particles
that never meet see the walls as with collisions off; against a solve_ivp of bodies with pair
and wall forces."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from particle_erosion import granular as gr
from particle_erosion.config import CaseConfig
from particle_erosion.contact.pair import PairContactLaw
from particle_erosion.contact.substep import contact_force
from particle_erosion.engine.build import contact_model_of
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.verification import observed_order
from tests.test_engine_pairs import run_on_from_a_checkpoint

D = 20e-6
RHO = 2650.0
WALL_E = "0.6,0.8"
PAIR_E = 0.9


def _plate(collisions: bool = True, fraction: float = 0.25, parcels: int = 2) -> CaseConfig:
    """A flat plate ``y = 0`` (x in [-0.9, 0.9] mm) in a vacuum, open sides, 20 um quartz."""
    return CaseConfig.model_validate({
        "domain": {"x": [-1.0e-3, 1.0e-3], "y": [-0.2e-3, 1.0e-3], "left": "outlet",
                   "right": "outlet", "bottom": "outlet", "top": "outlet"},
        "gas": {"model": "vacuum"},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": [0.0, 0.5e-3], "width": 0.1e-3, "velocity": [0.0, -10.0],
                      "parcels": parcels},
        "contact": {"restitution": WALL_E, "max_overlap_fraction": 0.1},
        "collisions": {"enabled": collisions, "restitution": f"{PAIR_E}",
                       "max_overlap_fraction": 0.1},
        "run": {"diameter_fraction_per_step": fraction, "trajectories": 0},
        "walls": [{"type": "polyline", "name": "plate",
                   "points": [[-0.9e-3, 0.0], [0.9e-3, 0.0]]}],
    })


def _run(cfg, x, v, t_end):
    sim = gr.pair_simulation(cfg, x, v)
    gr.run_to(sim, t_end, t_end)
    return sim


def test_collisions_on_particles_that_never_meet_see_the_walls_as_with_collisions_off():
    x = np.array([[-0.5e-3, 0.2e-3], [0.0, 0.3e-3], [0.5e-3, 0.25e-3]])
    v = np.array([[2.0, -10.0], [0.0, -10.0], [-2.0, -10.0]])
    on = _run(_plate(True, parcels=3), x, v, 80e-6)
    off = _run(_plate(False, parcels=3), x, v, 80e-6)
    a, b = on.events.columns(), off.events.columns()
    assert len(a["t_onset"]) == 3   # each onto the plate once
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name
    assert np.array_equal(on.p.x, off.p.x) and np.array_equal(on.p.v, off.p.v)
    assert len(on.stepper.pairs.table()["t_onset"]) == 0


# -- bodies on a line normal to the plate, against solve_ivp ------------------------------------

def _line_reference(y0, v0, mass, diam, pair_law, wall_law, t_end):
    """``solve_ivp`` (DOP853, rtol 1e-12) of bodies on one vertical line above the plate
    ``y = 0`` with the pair force between neighbours and the plate's spring-dashpot on each,
    constants closed at each onset (the pair law's with ``m*``, the wall model's with the
    body's own mass and diameter) from its normal speed, in a cluster (a contact opening with
    a body in an open contact) at least the largest speed the cluster's open contacts were
    closed from, a contact ending where its overlap is back to zero.
    Returns the final velocities and the (kind, body, t_onset, t_end) of each contact."""
    from scipy.integrate import solve_ivp

    n = len(y0)
    rad = 0.5 * np.asarray(diam)
    pairs = [(k, k + 1) for k in range(n - 1)]   # (lower, upper), sorted by height
    open_c: dict = {}
    done: list = []
    scale = float(rad.min())

    def overlap(key, y):
        if key[0] == "pair":
            i, j = key[1]
            return rad[i] + rad[j] - (y[j] - y[i])
        return rad[key[1]] - y[key[1]]

    def rhs(_t, s):
        y, v = s[:n] * scale, s[n:]
        a = np.zeros(n)
        for key, (c, _) in open_c.items():
            if key[0] == "pair":
                i, j = key[1]
                f_n, _ = contact_force(c["k_n"], c["eta_n"], 0.0, 0.0, overlap(key, y), 0.0,
                                       v[j] - v[i], 0.0)
                a[j] += f_n / mass[j]
                a[i] -= f_n / mass[i]
            else:
                i = key[1]
                f_n, _ = contact_force(c["k_n"], c["eta_n"], 0.0, 0.0, overlap(key, y), 0.0,
                                       v[i], 0.0)
                a[i] += f_n / mass[i]
        return np.concatenate([v / scale, a])

    keys = [("pair", p) for p in pairs] + [("wall", i) for i in range(n)]
    t, s = 0.0, np.concatenate([np.asarray(y0) / scale, np.asarray(v0, dtype=float)])
    while t < t_end:
        events = []
        for key in keys:
            def ev(_t, st, key=key):
                return -overlap(key, st[:n] * scale) / scale if key not in open_c \
                    else overlap(key, st[:n] * scale) / scale
            ev.terminal, ev.direction = True, -1.0
            events.append(ev)
        sol = solve_ivp(rhs, (t, t_end), s, method="DOP853", rtol=1e-12, atol=1e-15,
                        events=events)
        t, s = float(sol.t[-1]), sol.y[:, -1]
        if sol.status != 1:
            break
        hit = next(q for q, te in enumerate(sol.t_events) if len(te))
        key = keys[hit]
        v = s[n:]
        if key in open_c:
            done.append((key[0], key[1], open_c.pop(key)[1], t))
            continue
        # in a cluster (linked to open contacts through their bodies) at least its speed
        members = set(key[1]) if key[0] == "pair" else {key[1]}
        linked, grew = set(), True
        while grew:
            grew = False
            for other in open_c:
                ends = set(other[1]) if other[0] == "pair" else {other[1]}
                if other not in linked and ends & members:
                    linked.add(other)
                    members |= ends
                    grew = True
        floor = max((open_c[other][0]["v_c"] for other in linked), default=0.0)
        if key[0] == "pair":
            i, j = key[1]
            v_c = max(v[i] - v[j], floor)
            c = pair_law.constants(mass[i], mass[j], diam[i], diam[j], v_c, 0.0)
        else:
            i = key[1]
            v_c = max(-v[i], floor)
            c = wall_law.constants_arrays(mass[i], diam[i], v_c, 0.0)
        open_c[key] = ({**{k: float(np.asarray(c[k])) for k in ("k_n", "eta_n")},
                        "v_c": v_c}, t)
    return s[n:], sorted(done, key=lambda r: r[2])


LINE_Y = np.array([0.1e-3, 0.2e-3])   # B (index 0) below A (index 1)
LINE_V = np.array([-2.0, -10.0])
LINE_END = 60e-6


def _line_in_engine(fraction):
    x = np.column_stack([np.zeros(2), LINE_Y])
    v = np.column_stack([np.zeros(2), LINE_V])
    return _run(_plate(True, fraction), x, v, LINE_END)


@pytest.fixture(scope="module")
def line_reference():
    cfg = _plate()
    mass = np.full(2, RHO * math.pi / 6.0 * D**3)
    law = PairContactLaw(closure=cfg.collisions.closure,
                         restitution=ConstantRestitution(PAIR_E, PAIR_E),
                         max_overlap_fraction=0.1)
    return _line_reference(LINE_Y, LINE_V, mass, np.full(2, D), law, contact_model_of(cfg),
                           LINE_END)


@pytest.mark.parametrize("fraction", [0.05, 0.25, 1.0])
def test_a_pair_handed_back_to_the_wall_and_back_against_solve_ivp(fraction, line_reference):
    """A catches B, B (faster now) rebounds from the plate in the engine's flight and meets A
    again, A leaves up, B rebounds once more: two exact binary contacts and two exact wall
    contacts in steps of 1/20 to 1 diameter."""
    v_ref, contacts = line_reference
    assert [c[0] for c in contacts] == ["pair", "wall", "pair", "wall"]
    sim = _line_in_engine(fraction)
    pairs, walls = sim.stepper.pairs.table(), sim.events.columns()
    assert sim.stepper.pairs.late_onsets == 0
    assert len(pairs["t_onset"]) == 2 and not pairs["sub_stepped"].any()
    assert len(walls["t_onset"]) == 2 and np.all(walls["particle"] == 0)
    t_pair = np.column_stack([pairs["t_onset"], pairs["t_end"]])
    t_wall = np.column_stack([walls["t_onset"], walls["t_end"]])
    ref_pair = np.array([c[2:] for c in contacts if c[0] == "pair"])
    ref_wall = np.array([c[2:] for c in contacts if c[0] == "wall"])
    assert np.abs(t_pair - ref_pair).max() <= 1e-9 * LINE_END
    assert np.abs(t_wall - ref_wall).max() <= 1e-9 * LINE_END
    assert np.abs(sim.p.v[:, 1] - v_ref).max() <= 1e-9 * 10.0
    assert np.all(sim.p.v[:, 0] == 0.0)


def test_a_wall_rebound_and_a_pair_contact_in_one_step_open_late_against_a_small_step():
    """Four diameters per step: B's rebound from the plate (the engine's flight) takes it into
    A within one step, unseen by the pair phase; the next step finds the pair overlapping,
    counts it, and opens the binary contact at the onset it missed (back along the straight
    lines): the outcome is the small step's (before, opened with its overlap there, 0.21 of
    the speed off)."""
    small, big = _line_in_engine(0.25), _line_in_engine(4.0)
    assert small.stepper.pairs.late_onsets == 0
    assert big.stepper.pairs.late_onsets == 1
    a, b = small.stepper.pairs.table(), big.stepper.pairs.table()
    assert list(b["sub_stepped"]) == [0, 0]
    for name in ("t_onset", "t_end", "w_out_y", "work_normal", "max_overlap"):
        assert b[name] == pytest.approx(a[name], rel=1e-11), name
    assert np.abs(big.p.v[:, 1] - small.p.v[:, 1]).max() <= 1e-12 * 10.0
    assert np.all(big.p.v[:, 0] == 0.0)


def _cloud(n, seed, centre, rms):
    x, v = gr.granular_gas_state(n, 0.3e-3, D, rms, seed=seed)
    return x - 0.15e-3 + np.asarray(centre), v


def test_pairs_with_the_walls_far_away_keep_the_momentum():
    x, v = _cloud(60, 3, [0.0, 0.6e-3], 2.0)
    sim = gr.pair_simulation(_plate(parcels=60), x, v)
    m = sim.p.mass[:, None]
    p0 = (m * sim.p.v).sum(axis=0)
    for _ in range(60):
        sim.step()
    p1 = (m * sim.p.v).sum(axis=0)
    t = sim.stepper.pairs.table()
    assert len(t["t_onset"]) >= 20 and len(sim.events) == 0
    assert sim.stepper.pairs.late_onsets == 0
    assert np.abs(p1 - p0).max() <= 1e-14 * float((m[:, 0] * np.hypot(*v.T)).sum())


def _jet():
    """40 particles in a loose column falling at 10 m/s onto the plate: rebounds meet the
    particles still coming."""
    rng = np.random.default_rng(11)
    y = 0.03e-3 + 1.3 * D * np.arange(40)
    x = np.column_stack([rng.uniform(-0.3, 0.3, 40) * D, y])
    v = np.column_stack([np.zeros(40), np.full(40, -10.0)])
    return x, v


def test_a_jet_onto_the_plate_resumes_from_a_checkpoint_as_the_whole_run(tmp_path):
    from particle_erosion.io.hdf5 import write_pair_events

    x, v = _jet()

    def fresh():
        return gr.pair_simulation(_plate(parcels=40), x, v)

    whole = fresh()
    for _ in range(160):
        whole.step()
    for _ in range(200):   # on to a step with a wall member open at the checkpoint
        if whole.stepper.pairs.n_w:
            break
        whole.step()
    assert whole.stepper.pairs.n_w == 1
    resumed = run_on_from_a_checkpoint(tmp_path, whole, fresh, 140)
    assert np.array_equal(whole.p.x, resumed.p.x) and np.array_equal(whole.p.v, resumed.p.v)
    a, b = whole.stepper.pairs, resumed.stepper.pairs
    ta, tb = a.table(), b.table()
    assert len(ta["t_onset"]) >= 10 and len(whole.events) >= 50   # pairs and wall impacts
    assert a.late_onsets == 4
    for name in ta:
        assert np.array_equal(ta[name], tb[name]), name
    assert (a.late_onsets, a.near_wall) == (b.late_onsets, b.near_wall)
    wa, wb = whole.events.columns(), resumed.events.columns()
    for name in wa:
        assert np.array_equal(wa[name], wb[name], equal_nan=True), name
    with h5py.File(tmp_path / "r.h5", "w") as f:
        write_pair_events(f, a)
    with h5py.File(tmp_path / "r.h5", "r") as f:
        assert f["pair_events"].attrs["late_onsets"] == a.late_onsets
        assert f["pair_events"].attrs["near_wall"] == a.near_wall


# -- a wall member: B pressed onto the plate by A -----------------------------------------------

PRESS_Y = np.array([0.5 * D + 0.6e-6, 1.5 * D + 1.0e-6])   # B's surface 0.6 um over the plate
PRESS_V = np.array([-1.0, -3.0])                            # A 0.4 um over B, faster
PRESS_END = 20e-6


def _pressed(spc):
    cfg = _plate()
    cfg = cfg.model_copy(update={"contact": cfg.contact.model_copy(
        update={"steps_per_contact": spc})})
    x = np.column_stack([np.zeros(2), PRESS_Y])
    v = np.column_stack([np.zeros(2), PRESS_V])
    return _run(cfg, x, v, PRESS_END)


def test_a_body_pressed_onto_the_plate_is_a_wall_member_second_order_against_solve_ivp():
    """A at 3 m/s reaches B (1 m/s) 0.2 us in; B touches the plate while A still presses on it:
    the binary contact becomes a cluster with a wall member (velocity Verlet with the pair and
    the wall forces), recorded as a wall impact event. Measured against solve_ivp:
    8.5e-4, 2.0e-4, 5.0e-5, 1.2e-5 of A's speed at 15 to 120 steps per contact (order 2.0)."""
    cfg = _plate()
    mass = np.full(2, RHO * math.pi / 6.0 * D**3)
    law = PairContactLaw(closure=cfg.collisions.closure,
                         restitution=ConstantRestitution(PAIR_E, PAIR_E),
                         max_overlap_fraction=0.1)
    v_ref, contacts = _line_reference(PRESS_Y, PRESS_V, mass, np.full(2, D), law,
                                      contact_model_of(cfg), PRESS_END)
    assert [c[0] for c in contacts] == ["pair", "wall"]
    assert contacts[1][2] < contacts[0][3]   # the wall contact begins inside the pair's
    steps = (15.0, 30.0, 60.0, 120.0)
    errs = []
    for spc in steps:
        sim = _pressed(spc)
        pairs, walls = sim.stepper.pairs.table(), sim.events.columns()
        assert list(pairs["sub_stepped"]) == [1] and sim.stepper.pairs.late_onsets == 0
        assert len(walls["t_onset"]) == 1 and walls["particle"][0] == 0
        assert walls["steps"][0] >= 2 * spc / 3   # sub-stepped
        assert walls["t_onset"][0] == pytest.approx(contacts[1][2], rel=1e-9)
        assert walls["t_end"][0] == pytest.approx(contacts[1][3], rel=3.0 / spc**2)
        assert (walls["ny"][0], walls["e_n_target"][0]) == pytest.approx((1.0, 0.6))
        # the works are the energy the contacts removed
        ke0 = 0.5 * mass[0] * (PRESS_V**2).sum()
        ke1 = 0.5 * mass[0] * (sim.p.v**2).sum()
        lost = walls["work_normal"][0] + walls["work_tangential"][0] + pairs["work_normal"][0] \
            + pairs["work_tangential"][0]
        assert lost == pytest.approx(ke0 - ke1, rel=5.0 / spc**2)
        assert np.all(sim.p.v[:, 0] == 0.0)
        errs.append(np.abs(sim.p.v[:, 1] - v_ref).max() / 3.0)
    order = observed_order([1.0 / s for s in steps], errs)
    assert 1.9 <= order <= 2.2, (errs, order)
    assert errs[-1] <= 2e-5


@pytest.mark.parametrize(("slide", "offset"), [(0.0, 0.0), (1.0, 0.3)])
def test_the_pressed_case_against_the_wall_cluster_reference(slide, offset):
    """V12's reference (``wall_cluster_reference``, 2D, branch v12; skipped where it is not
    there yet): the pressed case head-on and oblique (a common slide along the plate, A off
    B's line). Measured: 6.4e-4, 1.7e-4, 4.3e-5, 1.1e-5 (head-on) and 3.8e-4, 9.5e-5, 2.4e-5,
    6.1e-6 (slide 1 m/s, offset 0.3) of A's speed at 15 to 120 steps per contact before the
    cluster floor (the wall member closed from at least the pair contact's speed); with it
    1.4e-4, 3.5e-5, 8.8e-6, 2.2e-6 and 1.5e-4, 3.2e-5, 8.5e-6, 2.2e-6 at 30 to 240 (at 15 the
    oblique case is not yet in the asymptotic range: 6.8e-4, a fit from 15 gives 2.12)."""
    wcr = pytest.importorskip("particle_erosion.wall_cluster_reference")
    case = wcr.pressed_against_wall_case((0.0, 0.0), slide, offset)
    ref = wcr.pressed_against_wall_reference((0.0, 0.0), slide, offset)
    steps = (30.0, 60.0, 120.0, 240.0)
    errs = []
    for spc in steps:
        cfg = _plate()
        cfg = cfg.model_copy(update={"contact": cfg.contact.model_copy(
            update={"steps_per_contact": spc})})
        sim = _run(cfg, case.x0, case.v0, wcr.PRESSED_END_TIME)
        assert len(sim.events) == 1 and sim.stepper.pairs.late_onsets == 0
        errs.append(np.abs(sim.p.v - ref).max() / wcr.PRESSED_SPEED_A)
    order = observed_order([1.0 / s for s in steps], errs)
    assert 1.9 <= order <= 2.1, (errs, order)
    assert errs[-1] <= 2e-5


# -- a dense jet onto the plate (issue 15) ------------------------------------------------------

DENSE_JET_FLOW = 1e-5
"""Mass flow (kg/s) of the dense jet: area fraction 0.14 in a jet 0.2 mm wide at 10 m/s."""


def _dense_jet(parcels: int) -> CaseConfig:
    """``benchmarks/pairs_jet_plate.py``'s jet: 20 um quartz at 10 m/s, 0.2 mm wide, 0.4 mm
    above the plate, at :data:`DENSE_JET_FLOW`."""
    d = _plate(parcels=parcels).model_dump()
    d["injection"].update({"position": [0.0, 0.4e-3], "width": 0.2e-3,
                           "mass_flow_rate": DENSE_JET_FLOW})
    return CaseConfig.model_validate(d)


def test_a_dense_jet_makes_no_energy_in_its_pair_contacts_and_nobody_passes_the_plate():
    """150 particles at area fraction 0.14. Before the cluster onset rule (a contact opening
    in a cluster closed from at least the cluster's speed, measured from where it is found)
    4 pair contacts and 1 wall event made energy and 10 particles passed through the plate;
    with the rule alone 0, 14 and 13: a body touching the plate inside a binary contact was
    taken as leaving it (now a wall member where the contact drives it in), and a wall
    member found overlapping began with spring energy (now measured from where it is found,
    ending clear of the wall), docs/pair_contacts.md."""
    from particle_erosion.simulation import Simulation

    sim = Simulation(_dense_jet(150))
    sim.run()
    tab = sim.stepper.pairs.table()
    assert int(tab["sub_stepped"].sum()) >= 500   # dense: most contacts in clusters
    mass = RHO * math.pi / 6.0 * D**3
    scale = 0.5 * mass * 10.0**2                   # one particle's kinetic energy in
    assert tab["work_normal"].min() >= -1e-12 * scale
    walls = sim.events.columns()
    assert walls["work_normal"].min() >= -1e-12 * scale   # the wall members' too
    assert sim.state.exits.get("bottom", 0) == 0   # out by the bottom: through the plate
    assert not sim.state.errors


def test_a_dense_jet_with_the_closing_speed_floor_keeps_its_pair_overlaps_near_the_limit():
    """The 150 particles of the dense jet with ``collisions.closing_speed`` at the jet's speed
    (10 m/s): every pair contact is closed from at least it, so slow contacts pressed by the
    jet are not soft. Measured: largest pair overlap 0.111 d (limit 0.1 d); without the floor
    1.48 d (a contact opened slow, stiffened by nothing when faster ones joined its
    cluster)."""
    from particle_erosion.simulation import Simulation

    cfg = _dense_jet(150)
    cfg = cfg.model_copy(update={"collisions": cfg.collisions.model_copy(
        update={"closing_speed": 10.0})})
    sim = Simulation(cfg)
    sim.run()
    tab = sim.stepper.pairs.table()
    assert int(tab["sub_stepped"].sum()) >= 500   # dense: most contacts in clusters
    assert tab["max_overlap"].max() <= 0.15 * D
    mass = RHO * math.pi / 6.0 * D**3
    scale = 0.5 * mass * 10.0**2
    assert tab["work_normal"].min() >= -1e-12 * scale
    assert sim.events.columns()["work_normal"].min() >= -1e-12 * scale
    assert sim.state.exits.get("bottom", 0) == 0
    assert not sim.state.errors


def test_the_pressed_case_with_the_floor_against_the_wall_cluster_reference():
    """The pressed case (A at 6 m/s onto B at 2 m/s onto the plate) with pair contacts closed
    from at least 20 m/s, against ``wall_cluster_reference.integrate`` with the same floor
    (the wall member takes it as its cluster's speed): second order (measured 4.1e-4, 8.1e-5,
    2.2e-5 of A's speed at 30, 60, 120 steps per contact), and the floor changes the outcome
    of the three-body contact (by 0.13 of A's speed: a cluster's outcome depends on its
    contacts' stiffness, a binary contact's does not)."""
    from particle_erosion import wall_cluster_reference as wcr

    floor = 20.0
    case = wcr.pressed_against_wall_case((0.0, 0.0), 0.0, 0.0)
    ref = wcr.integrate(case.x0, case.v0, case.mass, case.radius, case.walls, case.pair_law,
                        case.wall_law, case.t_end, closing_speed=floor).v
    free = case.integrate().v
    steps = (30.0, 60.0, 120.0)
    errs = []
    for spc in steps:
        cfg = _plate().model_dump()
        cfg["contact"]["steps_per_contact"] = spc
        cfg["collisions"]["closing_speed"] = floor
        sim = _run(CaseConfig.model_validate(cfg), case.x0, case.v0, wcr.PRESSED_END_TIME)
        assert len(sim.events) >= 1 and sim.stepper.pairs.late_onsets == 0
        errs.append(np.abs(sim.p.v - ref).max() / wcr.PRESSED_SPEED_A)
    order = observed_order([1.0 / s for s in steps], errs)
    assert 1.8 <= order <= 2.2, (errs, order)
    assert errs[-1] <= 5e-5
    assert np.abs(ref - free).max() / wcr.PRESSED_SPEED_A > 10.0 * errs[-1]
