"""Particle-particle contacts inside the ensemble engine (engine/pairs.py, docs/pair_contacts.md):
binary collisions to round-off at any step, against contact/pair.py's closed form and
contact/pair_reference.py's solve_ivp; a three-body contact's order against solve_ivp;
Newton's cradle; Haff's law; the records; collisions off unchanged."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from particle_erosion import granular as gr
from particle_erosion.contact.pair import PairContactLaw, binary_collision, head_on_setup
from particle_erosion.contact.pair_reference import reference_collision
from particle_erosion.particles import ACTIVE
from particle_erosion.restitution import ConstantRestitution
from particle_erosion.verification import observed_order

OPEN = ["domain.left=outlet", "domain.right=outlet", "domain.bottom=outlet",
        "domain.top=outlet"]
CENTRE = np.array([0.5e-3, 0.5e-3])
RHO = 2650.0


def _table_row(sim, k=0):
    t = sim.stepper.pairs.table()
    n = np.array([t["normal_x"][k], t["normal_y"][k]])
    w_in = np.array([t["w_in_x"][k], t["w_in_y"][k]])
    w_out = np.array([t["w_out_x"][k], t["w_out_y"][k]])
    tang = np.array([-n[1], n[0]])
    e_t = (w_out @ tang) / (w_in @ tang) if abs(w_in @ tang) > 0 else math.nan
    return t, (w_out @ n) / -(w_in @ n), e_t


def _binary_in_engine(fraction, da, db, rho_b, offset, en, et, closure="mp"):
    xa, va, xb, vb = head_on_setup(da, db, 10.0, offset)
    ma, mb = RHO * math.pi / 6 * da**3, rho_b * math.pi / 6 * db**3
    sets = [*OPEN, f"collisions.restitution={en},{et}", f"collisions.closure={closure}",
            "collisions.max_overlap_fraction=0.1", f"run.diameter_fraction_per_step={fraction}"]
    sim = gr.pair_simulation("granular_gas", np.array([xa, xb]) + CENTRE,
                             np.array([va, vb]), sets, diameter=np.array([da, db]),
                             mass=np.array([ma, mb]))
    p0 = ma * sim.p.v[0] + mb * sim.p.v[1]
    while not sim.stepper.pairs.events or sim.stepper.pairs.n_c:
        sim.step()
    law = PairContactLaw(closure=closure, restitution=ConstantRestitution(en, et))
    ref = binary_collision(xa, va, xb, vb, da, db, ma, mb, law)
    return sim, ref, p0, ma * sim.p.v[0] + mb * sim.p.v[1]


@pytest.mark.parametrize(("da", "db", "rho_b", "offset", "en", "et", "closure"), [
    (20e-6, 20e-6, RHO, 0.0, 0.9, 0.9, "mp"),
    (10e-6, 14e-6, 1.7 * RHO, 0.5, 0.9, 0.7, "mp"),
    (14e-6, 10e-6, 0.5 * RHO, 0.8, 0.5, 0.3, "cd"),
])
def test_a_binary_collision_in_the_engine_is_exact_at_any_step(da, db, rho_b, offset, en, et,
                                                              closure):
    outs = []
    for fraction in (0.02, 0.25, 2.0):  # steps from ~t_col / 10 to ~10 t_col
        sim, ref, p0, p1 = _binary_in_engine(fraction, da, db, rho_b, offset, en, et, closure)
        t, e_n, e_t = _table_row(sim)
        assert t["sub_stepped"][0] == 0 and len(t["t_onset"]) == 1
        assert abs(e_n - en) <= 1e-13 and abs(e_n - ref.e_n) <= 1e-13
        if offset > 0.0:
            assert abs(e_t - et) <= 1e-13 and abs(e_t - ref.e_t) <= 1e-13
        assert np.abs(p1 - p0).max() <= 1e-15 * np.abs(p0).max()
        assert t["t_onset"][0] == pytest.approx(ref.t_onset, rel=1e-12, abs=1e-20)
        assert t["t_end"][0] == pytest.approx(ref.t_end, rel=1e-12)
        assert t["work_normal"][0] == pytest.approx(ref.work_normal, rel=1e-12)
        assert t["max_overlap"][0] == pytest.approx(ref.max_overlap, rel=1e-12)
        assert (t["e_n_target"][0], t["e_t_target"][0]) == pytest.approx((en, et), rel=1e-15)
        outs.append(sim.p.v.copy())
    # after the contact the velocities do not depend on the step
    for o in outs[1:]:
        assert np.abs(o - outs[0]).max() <= 1e-13 * 10.0


def test_binary_in_the_engine_against_solve_ivp():
    da, db = 10e-6, 14e-6
    sim, _, _, _ = _binary_in_engine(0.25, da, db, 1.7 * RHO, 0.5, 0.9, 0.7)
    _, e_n, e_t = _table_row(sim)
    xa, va, xb, vb = head_on_setup(da, db, 10.0, 0.5)
    law = PairContactLaw(restitution=ConstantRestitution(0.9, 0.7))
    ref = reference_collision(xa, va, xb, vb, da, db, RHO * math.pi / 6 * da**3,
                              1.7 * RHO * math.pi / 6 * db**3, law)
    assert abs(e_n - ref.e_n) <= 1e-10 and abs(e_t - ref.e_t) <= 1e-10


# -- Eq. 14 (collisions.tangential = 'coulomb') and tabled targets in the engine ---------------
TABLE = {"angle_deg": [0.0, 30.0, 60.0, 90.0], "e_n": [0.95, 0.8, 0.6, 0.5],
         "e_t": [0.9, 0.85, 0.7, 0.4]}
TABLE_SET = "collisions.restitution={{angle_deg={}, e_n={}, e_t={}}}".format(
    TABLE["angle_deg"], TABLE["e_n"], TABLE["e_t"])


def _engine_collision(fraction, da, db, rho_b, offset, sets, law):
    """One binary collision in the engine with the ``[collisions]`` settings ``sets``, and
    contact/pair.py's closed form of it under ``law``."""
    xa, va, xb, vb = head_on_setup(da, db, 10.0, offset)
    ma, mb = RHO * math.pi / 6 * da**3, rho_b * math.pi / 6 * db**3
    sim = gr.pair_simulation("granular_gas", np.array([xa, xb]) + CENTRE,
                             np.array([va, vb]),
                             [*OPEN, *sets, f"collisions.closure={law.closure}",
                              f"run.diameter_fraction_per_step={fraction}"],
                             diameter=np.array([da, db]), mass=np.array([ma, mb]))
    p0 = ma * sim.p.v[0] + mb * sim.p.v[1]
    while not sim.stepper.pairs.events or sim.stepper.pairs.n_c:
        sim.step()
    ref = binary_collision(xa, va, xb, vb, da, db, ma, mb, law)
    p1 = ma * sim.p.v[0] + mb * sim.p.v[1]
    return sim, ref, np.abs(p1 - p0).max() / np.abs(p0).max(), (xa, va, xb, vb, ma, mb)


@pytest.mark.parametrize(("da", "db", "rho_b", "offset", "en", "mu", "closure"), [
    (20e-6, 20e-6, RHO, 0.3, 0.9, 0.05, "mp"),    # slides through
    (10e-6, 14e-6, 1.7 * RHO, 0.5, 0.9, 0.3, "mp"),   # nearly stops
    (14e-6, 10e-6, 0.5 * RHO, 0.85, 0.5, 0.1, "cd"),
    (10e-6, 14e-6, 1.7 * RHO, 0.0, 0.7, 0.3, "mp"),   # head-on: no friction
])
def test_eq14_binary_collision_in_the_engine_is_exact_at_any_step(da, db, rho_b, offset, en,
                                                                  mu, closure):
    law = PairContactLaw(closure=closure, restitution=ConstantRestitution(en, en),
                         tangential="coulomb", friction=mu)
    sets = [f"collisions.restitution={en}", "collisions.tangential=coulomb",
            f"collisions.friction_coefficient={mu}"]
    outs = []
    for fraction in (0.02, 0.25, 2.0):
        sim, ref, dp, _ = _engine_collision(fraction, da, db, rho_b, offset, sets, law)
        t, e_n, e_t = _table_row(sim)
        assert t["sub_stepped"][0] == 0 and len(t["t_onset"]) == 1
        assert abs(e_n - en) <= 1e-13 and dp <= 1e-15
        assert abs(t["e_t_target"][0] - ref.e_t_target) <= 1e-13
        if offset > 0.0:
            assert abs(e_t - ref.e_t_target) <= 1e-13 and abs(e_t - ref.e_t) <= 1e-13
        for k, body in ((0, ref.v_a), (1, ref.v_b)):
            assert np.abs(sim.p.v[k] - body).max() <= 1e-13 * 10.0
        assert t["work_normal"][0] == pytest.approx(ref.work_normal, rel=1e-12)
        assert t["work_tangential"][0] == pytest.approx(ref.work_tangential, rel=1e-12,
                                                        abs=1e-30)
        outs.append(sim.p.v.copy())
    for o in outs[1:]:
        assert np.abs(o - outs[0]).max() <= 1e-13 * 10.0


@pytest.mark.parametrize(("offset", "mu"), [(0.2, 0.05), (0.6, 0.1), (0.9, 0.02)])
def test_eq14_without_damping_gives_the_closed_form_e_t(offset, mu):
    # e_N = 1: |F_n| integrates to 2 m* v0n, so e_T = 1 - 2 mu_f v0n / v0t while it slides
    law = PairContactLaw(restitution=ConstantRestitution(1.0, 1.0), tangential="coulomb",
                         friction=mu)
    sets = ["collisions.restitution=1", "collisions.tangential=coulomb",
            f"collisions.friction_coefficient={mu}"]
    sim, ref, dp, _ = _engine_collision(0.25, 20e-6, 20e-6, RHO, offset, sets, law)
    t, e_n, e_t = _table_row(sim)
    n = np.array([t["normal_x"][0], t["normal_y"][0]])
    w_in = np.array([t["w_in_x"][0], t["w_in_y"][0]])
    v0n, v0t = -(w_in @ n), w_in @ np.array([-n[1], n[0]])
    closed = 1.0 - 2.0 * mu * v0n / abs(v0t)
    assert closed > 0.0   # slides through: the case the formula is for
    assert abs(e_n - 1.0) <= 1e-13 and abs(e_t - closed) <= 1e-13 and dp <= 1e-15


def test_eq14_binary_in_the_engine_against_solve_ivp():
    law = PairContactLaw(restitution=ConstantRestitution(0.8, 0.8), tangential="coulomb",
                         friction=0.15)
    sets = ["collisions.restitution=0.8", "collisions.tangential=coulomb",
            "collisions.friction_coefficient=0.15"]
    for offset in (0.4, 0.8):   # sticks, slides
        sim, _, _, (xa, va, xb, vb, ma, mb) = _engine_collision(0.25, 10e-6, 14e-6, 1.7 * RHO,
                                                                offset, sets, law)
        _, e_n, e_t = _table_row(sim)
        ref = reference_collision(xa, va, xb, vb, 10e-6, 14e-6, ma, mb, law)
        assert abs(e_n - ref.e_n) <= 1e-10 and abs(e_t - ref.e_t) <= 1e-10


def _table_targets(beta_deg):
    return (float(np.interp(beta_deg, TABLE["angle_deg"], TABLE["e_n"])),
            float(np.interp(beta_deg, TABLE["angle_deg"], TABLE["e_t"])))


@pytest.mark.parametrize("tangential", ["spring-dashpot", "coulomb"])
def test_a_tabled_pair_target_is_met_at_the_impact_angle(tangential):
    from particle_erosion.restitution import TableRestitution

    model = TableRestitution(tuple(TABLE["angle_deg"]), tuple(TABLE["e_n"]),
                             tuple(TABLE["e_t"]))
    extra = (["collisions.tangential=coulomb", "collisions.friction_coefficient=0.05"]
             if tangential == "coulomb" else [])
    law = PairContactLaw(restitution=model, tangential=tangential,
                         friction=0.05 if extra else 0.0)
    angles = []
    for offset in (0.0, 0.3, 0.6, 0.9):
        for fraction in (0.02, 2.0):
            sim, ref, dp, _ = _engine_collision(fraction, 10e-6, 14e-6, 1.7 * RHO, offset,
                                                [TABLE_SET, *extra], law)
            t, e_n, e_t = _table_row(sim)
            n = np.array([t["normal_x"][0], t["normal_y"][0]])
            w_in = np.array([t["w_in_x"][0], t["w_in_y"][0]])
            # the impact angle: between w and the contact plane at the onset, 90 deg head-on
            beta = math.degrees(math.atan2(-(w_in @ n), abs(w_in @ np.array([-n[1], n[0]]))))
            angles.append(beta)
            en_tab, et_tab = _table_targets(beta)
            assert abs(e_n - en_tab) <= 1e-13 and abs(t["e_n_target"][0] - en_tab) <= 1e-13
            assert abs(e_n - ref.e_n) <= 1e-13 and dp <= 1e-15
            if offset > 0.0:
                assert abs(e_t - ref.e_t) <= 1e-13
                if tangential == "spring-dashpot":
                    assert abs(e_t - et_tab) <= 1e-13
    assert min(angles) < 30.0 < 60.0 < max(angles) == pytest.approx(90.0)


def _oblique_cluster(spc, mu):
    d = 20e-6
    x = np.array([[0.0, -0.2 * d], [1.05 * d, 0.0], [2.1 * d + 0.2e-6, 0.25 * d]]) + CENTRE
    v = np.array([[2.0, 0.3], [0.0, 0.0], [-1.0, -0.2]])
    sets = [*OPEN, "collisions.restitution=0.8", "collisions.max_overlap_fraction=0.1",
            "collisions.tangential=coulomb", f"collisions.friction_coefficient={mu}",
            f"contact.steps_per_contact={spc}"]
    sim = gr.pair_simulation("granular_gas", x, v, sets)
    gr.run_to(sim, 30e-6, 30e-6)
    m = sim.p.mass
    dp = np.abs((m[:, None] * (sim.p.v - v)).sum(axis=0)).max() / (m[0] * 2.0)
    return sim, dp


def test_an_eq14_cluster_is_second_order_and_keeps_the_momentum():
    # A onto B obliquely, C onto B during A-B's contact; with mu_f = 0.2 the B-C contact
    # sticks inside a sub-step at every step size (Eq. 14's stick rule, _stick_test)
    steps = (30.0, 60.0, 120.0, 240.0)
    vs = []
    for spc in steps:
        sim, dp = _oblique_cluster(spc, 0.2)
        assert sim.stepper.pairs.table()["sub_stepped"].tolist() == [1, 1]
        assert dp <= 1e-14
        vs.append(sim.p.v.copy())
    diffs = [np.abs(vs[k] - vs[k + 1]).max() / 2.0 for k in range(len(vs) - 1)]
    order = observed_order([1.0 / s for s in steps[:-1]], diffs)
    assert 1.8 <= order <= 2.2, (diffs, order)


def _three_body(spc, e=0.8):
    d = 20e-6
    x = np.array([[0.0, 0.0], [1.05 * d, 0.0], [2.1 * d + 0.2e-6, 0.0]]) + CENTRE
    v = np.array([[2.0, 0.0], [0.0, 0.0], [-1.0, 0.0]])
    t_end = 30e-6
    sets = [*OPEN, f"collisions.restitution={e}", "collisions.max_overlap_fraction=0.1",
            f"contact.steps_per_contact={spc}"]
    sim = gr.pair_simulation("granular_gas", x, v, sets)
    gr.run_to(sim, t_end, t_end)
    return sim, x, v, d, t_end


def test_a_three_body_contact_is_second_order_against_solve_ivp():
    errs = []
    ref = None
    steps = (30.0, 60.0, 120.0)
    for spc in steps:
        sim, x, v, d, t_end = _three_body(spc)
        if ref is None:
            law = PairContactLaw(restitution=ConstantRestitution(0.8, 0.8))
            ref = gr.three_body_reference(x[:, 0] - CENTRE[0], v[:, 0], d, sim.p.mass[0],
                                          law, t_end)
        t = sim.stepper.pairs.table()
        assert t["sub_stepped"].sum() >= 2   # the cluster's contacts
        m = sim.p.mass
        assert abs((m * sim.p.v[:, 0]).sum() / (m[0] * 1.0) - 1.0) <= 1e-14
        errs.append(np.abs(sim.p.v[:, 0] - ref).max() / 2.0)
    order = observed_order([1.0 / s for s in steps], errs)
    assert 1.8 <= order <= 2.2, (errs, order)
    assert errs[-1] <= 1e-4


def test_newtons_cradle_passes_the_momentum_along():
    e, n, d = 0.9, 5, 20e-6
    gap = 0.5 * d
    x = np.stack([CENTRE[0] + np.arange(n) * (d + gap) - 2.5 * d, np.full(n, CENTRE[1])],
                 axis=1)
    v = np.zeros((n, 2))
    v[0, 0] = 1.0
    sim = gr.pair_simulation("granular_gas", x, v, [*OPEN, f"collisions.restitution={e}",
                                                    "collisions.max_overlap_fraction=0.01"])
    pairs = sim.stepper.pairs
    while not (pairs.events and pairs.table()["particle_b"].max() == n - 1):
        sim.step()
    t = pairs.table()
    # the first pass: each collision a binary one with a body at rest, (1 + e) / 2 passed on
    assert t["sub_stepped"].sum() == 0
    assert list(t["particle_a"]) == list(range(n - 1))
    assert list(t["particle_b"]) == list(range(1, n))
    passed = (1.0 + e) / 2.0
    np.testing.assert_allclose(-t["w_in_x"], passed ** np.arange(n - 1), rtol=1e-14)
    np.testing.assert_allclose(t["w_out_x"] / t["w_in_x"], -e, rtol=1e-14)
    assert sim.p.v[-1, 0] == pytest.approx(gr.cradle_closed_form(n, e), rel=1e-14)
    assert abs(sim.p.v[:, 0].sum() - 1.0) <= 1e-14
    assert np.all(sim.p.v[:, 1] == 0.0)


def _haff_ratios(seed):
    box, d, n = 1e-3, 20e-6, 400
    x, v = gr.granular_gas_state(n, box, d, 1.0, seed=seed)
    sim = gr.pair_simulation("granular_gas", x, v)
    m = sim.p.mass
    phi = n * math.pi * d * d / 4 / box**2
    t0 = gr.granular_temperature(sim.p.v, m)
    tau = gr.haff_time_2d(0.9, n / box**2, d, t0, m[0], phi)
    recs = gr.run_to(sim, tau, tau / 4, lambda s: (s.state.time,
                                                  gr.granular_temperature(s.p.v, m)))
    assert not sim.state.errors
    p = (m[:, None] * sim.p.v).sum(axis=0)
    assert np.abs(p).max() <= 1e-12 * m[0] * 1.0 * n
    return [T / float(gr.haff_temperature(t, t0, tau)) for t, T in recs]


def test_haff_cooling_in_a_periodic_box():
    # T / T_Haff of one gas of 400 disks scatters by +-4 % between seeds (0.96 to 1.06 at
    # tau / 2 over seeds 1-8): the early cooling is checked on the mean of four
    ratios = np.array([_haff_ratios(seed) for seed in (1, 2, 3, 4)])
    assert np.all(np.abs(ratios[:, -1] - 1.0) <= 0.1)
    assert ratios[:, 2].mean() < 1.05


def _brute_force_pairs_reversed(x, idx, reach, lo, hi, periodic):
    """All pairs of ``idx`` closer than ``reach`` (minimum image), by brute force, in the
    reverse of NumPy's order: a candidate search the compiled one shares nothing with."""
    xs = x[idx]
    d = xs[None, :, :] - xs[:, None, :]
    for ax in range(2):
        if periodic[ax]:
            length = hi[ax] - lo[ax]
            d[..., ax] -= length * np.floor(d[..., ax] / length + 0.5)
    a, b = np.nonzero(np.triu(np.sum(d * d, axis=-1) < reach * reach, k=1))
    return idx[a][::-1].copy(), idx[b][::-1].copy()


def fast_box_gas(n: int, phi: float, seed: int) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """``n`` disks of 40 um at 76.2 m/s in random directions in a periodic square box at area
    fraction ``phi`` (the pair benchmark's gas): positions, velocities and the ``--set``
    overrides of the ``granular_gas`` case that make its box, size and law."""
    d, speed = 40e-6, 76.2
    side = math.sqrt(n * math.pi * d * d / 4.0 / phi)
    x, _ = gr.granular_gas_state(n, side, d, 1.0, seed=seed)
    angle = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, n)
    v = speed * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    sets = [f"domain.x=[0.0, {side!r}]", f"domain.y=[0.0, {side!r}]",
            f"particles.diameter.value={d!r}", "collisions.restitution=0.6",
            "collisions.max_overlap_fraction=0.1", "run.diameter_fraction_per_step=0.5"]
    return x, v, sets


@pytest.mark.parametrize("n, phi, steps", [(600, 0.01, 60), (200, 0.15, 30)])
def test_a_run_does_not_depend_on_the_candidate_search(monkeypatch, n, phi, steps):
    """The same run with the compiled cell list and with brute-force candidates in another
    order: the same positions, velocities and pair records, bit for bit (dilute, and dense
    enough for clusters)."""
    x, v, sets = fast_box_gas(n, phi, seed=5)

    def run():
        sim = gr.pair_simulation("granular_gas", x, v, sets)
        for _ in range(steps):
            sim.step()
        return sim.p.x.copy(), sim.p.v.copy(), sim.stepper.pairs.table()

    x0, v0, t0 = run()
    monkeypatch.setattr("particle_erosion.engine.pairs.candidate_pairs_among",
                        _brute_force_pairs_reversed)
    x1, v1, t1 = run()
    assert t0["t_onset"].size > 20 and (phi < 0.1 or t0["sub_stepped"].sum() > 10)
    assert np.array_equal(x0, x1) and np.array_equal(v0, v1)
    assert all(np.array_equal(t0[k], t1[k]) for k in t0)


def test_pair_events_in_run_h5_and_run_case(tmp_path):
    from particle_erosion.api import run_case
    from particle_erosion.engine.pairs import PAIR_EVENT_COLUMNS
    from particle_erosion.io.hdf5 import write_run

    sim, _, _, _ = _binary_in_engine(0.25, 20e-6, 20e-6, RHO, 0.3, 0.9, 0.9)
    write_run(tmp_path / "run.h5", sim, {}, "complete")
    with h5py.File(tmp_path / "run.h5", "r") as f:
        g = f["pair_events"]
        assert [name for name, *_ in PAIR_EVENT_COLUMNS] == sorted(g, key=[
            name for name, *_ in PAIR_EVENT_COLUMNS].index)
        assert g["t_onset"].shape == (1,) and g["t_end"].attrs["units"] == "s"
        assert tuple(g["particle_a"][()]), tuple(g["particle_b"][()]) == ((0,), (1,))
    res = run_case("granular_gas", ["injection.parcels=20", "run.end_time=1e-5"])
    assert set(res.pair_events) == {name for name, *_ in PAIR_EVENT_COLUMNS}
    res = run_case("periodic_box", ["injection.parcels=20", "run.end_time=1e-5"])
    assert res.pair_events == {}


def test_collisions_off_builds_no_pair_phase():
    from particle_erosion.config import load_run_config
    from particle_erosion.simulation import Simulation

    cfg, _ = load_run_config("periodic_box", ["injection.parcels=10"])
    sim = Simulation(cfg)
    assert sim.stepper.pairs is None and sim.stepper.fused
    cfg, _ = load_run_config("granular_gas", ["injection.parcels=10"])
    sim = Simulation(cfg)
    assert sim.stepper.pairs is not None and not sim.stepper.fused


def test_a_body_leaving_by_an_open_side_ends_its_contact_unrecorded():
    d = 20e-6
    x = np.array([[1e-3 - 1.07 * d, 0.5e-3], [1e-3 - 0.05 * d, 0.5e-3]])
    v = np.array([[5.0, 0.0], [0.0, 0.0]])
    sim = gr.pair_simulation("granular_gas", x, v, [*OPEN, "collisions.max_overlap_fraction=0.3"])
    pairs = sim.stepper.pairs
    for _ in range(100):
        sim.step()
        if sim.state.exits["right"]:
            break
    assert pairs.n_c == 1   # the contact is open when b leaves
    sim.step()
    assert sim.p.status[0] == ACTIVE and sim.state.exits["right"] == 1
    assert pairs.n_c == 0 and pairs.dropped == 1 and not pairs.events


def _two_bodies_in_stokes_drag(v0, fraction, e=0.9, d=20e-6):
    """The engine and a solve_ivp of both bodies (Stokes drag always on, the contact's
    constants from its onset): velocities at the end, the drag rate, dt, contact time."""
    from scipy.integrate import solve_ivp

    mu, rho = 1.8e-5, 2650.0
    rate = 18.0 * mu / (rho * d * d)
    x = np.array([[0.5e-3, 0.5e-3], [0.5e-3 + 1.5 * d, 0.5e-3]])
    v = np.array([[v0, 0.0], [0.0, 0.0]])
    t_end = 3.0 * d / v0
    sim = gr.pair_simulation("granular_gas", x, v, [
        *OPEN, "gas.model=stagnant", "gas.drag_law=stokes", "gas.density=1.2",
        f"gas.viscosity={mu}", f"collisions.restitution={e}",
        "collisions.max_overlap_fraction=0.1", f"run.diameter_fraction_per_step={fraction}"])
    gr.run_to(sim, t_end, t_end)
    m = sim.p.mass[0]
    law = PairContactLaw(restitution=ConstantRestitution(e, e))
    c = None

    def rhs(_t, y):
        a = -rate * y[2:]
        if c is not None:
            f = c["k_n"] * (d - (y[1] - y[0])) - c["eta_n"] * (y[3] - y[2])
            a = a + np.array([-f / m, f / m])
        return np.concatenate([y[2:], a])

    def touch(_t, y):
        return (y[1] - y[0]) - d

    touch.terminal = True
    y, t = np.array([x[0, 0], x[1, 0], v0, 0.0]), 0.0
    for _ in range(3):
        touch.direction = -1.0 if c is None else 1.0
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=1e-12, atol=1e-20,
                        events=touch)
        y, t = sol.y[:, -1], sol.t[-1]
        if sol.status == 0:
            break
        c = None if c is not None else {
            k: float(np.asarray(val)) for k, val in
            law.constants(m, m, d, d, y[2] - y[3], 0.0).items()}
    tab = sim.stepper.pairs.table()
    return sim.p.v[:, 0], y[2:], rate, sim.stepper.dt, float(tab["t_end"][0]
                                                             - tab["t_onset"][0])


@pytest.mark.parametrize(("v0", "fraction"), [(10.0, 0.05), (1.0, 0.5)])
def test_drag_is_left_out_only_while_the_pair_phase_moves_the_bodies(v0, fraction):
    v, ref, rate, dt, contact = _two_bodies_in_stokes_drag(v0, fraction)
    err = np.abs(v - ref).max() / v0
    # straight flight from the onset's step start to the contact's end (the bodies are handed
    # back to the engine's flight there): at most the drag over the contact and one step
    assert err <= rate * (contact + dt)


def test_two_way_coupled_gas_with_pair_contacts_keeps_the_momentum():
    from particle_erosion.gas import boundaries as gb
    from particle_erosion.gas.coupled_run import CoupledRun
    from particle_erosion.gas.coupling import gas_momentum
    from particle_erosion.gas.grid import StaggeredGrid
    from particle_erosion.gas.solver import FlowSolver, FluidProperties

    box, rho = 1e-3, 1.2
    x, v = gr.granular_gas_state(300, box, 20e-6, 1.0, seed=5)
    v[:, 0] += 2.0
    sim = gr.pair_simulation("granular_gas", x, v, ["gas.model=stagnant", f"gas.density={rho}",
                                                    "gas.viscosity=1.8e-5"])
    grid = StaggeredGrid(16, 16, 0.0, 0.0, box, box)
    solver = FlowSolver(grid, FluidProperties(rho, 1.8e-5), gb.periodic_box())
    run = CoupledRun(sim, solver, "two-way")

    def total():
        parts = float((sim.plan.weight * sim.p.mass * sim.p.v[:, 0])[sim.p.status == ACTIVE]
                      .sum())
        return parts, float(gas_momentum(grid, solver.u, solver.v, rho, solver.eps)[0])

    run.step()
    p0, g0 = total()
    for _ in range(10):
        run.step()
    p1, g1 = total()
    assert sum(len(e) for e in sim.stepper.pairs.events) > 100
    assert p1 < 0.95 * p0   # the gas took momentum from the particles
    assert abs((p1 + g1) - (p0 + g0)) <= 1e-13 * abs(p0)


def run_on_from_a_checkpoint(tmp_path, whole, fresh, steps: int):
    """Write ``whole``'s checkpoint, run it ``steps`` steps on, and return a ``fresh()`` run
    resumed from that checkpoint and run the same steps."""
    from particle_erosion.io import checkpoint as ckpt

    with h5py.File(tmp_path / "c.h5", "w") as f:
        ckpt.write_group(f, whole.snapshot())
    for _ in range(steps):
        whole.step()
    resumed = fresh()
    with h5py.File(tmp_path / "c.h5", "r") as f:
        resumed.restore(ckpt.read_group(f))
    for _ in range(steps):
        resumed.step()
    return resumed


def test_a_checkpoint_carries_the_open_pair_contacts(tmp_path):
    x, v = gr.granular_gas_state(200, 1e-3, 20e-6, 1.0, seed=7)

    def fresh():
        return gr.pair_simulation("granular_gas", x, v, ["collisions.max_overlap_fraction=0.1"])

    whole = fresh()
    for _ in range(60):
        whole.step()
    assert whole.stepper.pairs.n_c > 0   # contacts open at the checkpoint
    resumed = run_on_from_a_checkpoint(tmp_path, whole, fresh, 60)
    assert np.array_equal(whole.p.x, resumed.p.x) and np.array_equal(whole.p.v, resumed.p.v)
    a, b = whole.stepper.pairs.table(), resumed.stepper.pairs.table()
    assert all(np.array_equal(a[k], b[k]) for k in a) and a["t_onset"].size > 10


def test_the_pair_checks_of_verify_pass_quick():
    from particle_erosion.verification import verify

    lines = []
    assert verify(quick=True, names=["engine-binary-collisions", "newtons-cradle",
                                     "haff-cooling", "cluster-order"], echo=lines.append) == 0
    assert lines[-1].startswith("15 of 15 passed")


# -- the closing-speed floor ([collisions].closing_speed) ---------------------------------------

def _oblique_binary(closing_speed):
    """Two 20 um quartz bodies, 2 m/s apart, offset 0.5 of ``R_a + R_b`` (impact angle 60 deg),
    targets of the impact angle (a table), the floor ``closing_speed`` (m/s)."""
    d = 20e-6
    x = np.array([[0.0, 0.0], [2.0 * d, 0.5 * d]]) + CENTRE
    v = np.array([[2.0, 0.0], [0.0, 0.0]])
    sets = [*OPEN, "collisions.restitution={angle_deg = [0, 90], e_n = [0.5, 0.9], "
            "e_t = [0.7, 0.95]}", "collisions.max_overlap_fraction=0.1",
            f"collisions.closing_speed={closing_speed}"]
    sim = gr.pair_simulation("granular_gas", x, v, sets)
    gr.run_to(sim, 20e-6, 20e-6)
    return sim


def test_the_closing_speed_floor_keeps_a_binary_contacts_restitution():
    """A binary contact closed from the floor (40 m/s, its own ``v0n`` 1.7 m/s) is stiffer and
    shorter, but the closed form recovers the same ``e_N``, ``e_T`` at the same impact angle
    (the targets of a table of the angle: taken at ``atan2(v_c, |v0t|)`` they would not be)."""
    free, floored = _oblique_binary(0.0), _oblique_binary(40.0)
    assert floored.stepper.pairs.law.closing_speed == 40.0
    rows = []
    for sim in (free, floored):
        t, e_n, e_t = _table_row(sim)
        assert t["sub_stepped"].tolist() == [0]
        assert e_n == pytest.approx(t["e_n_target"][0], abs=1e-13)
        assert e_t == pytest.approx(t["e_t_target"][0], abs=1e-13)
        rows.append(t)
    a, b = rows
    assert b["e_n_target"][0] == pytest.approx(a["e_n_target"][0], abs=1e-14)
    assert b["e_t_target"][0] == pytest.approx(a["e_t_target"][0], abs=1e-14)
    assert 0.5 < a["e_n_target"][0] < 0.9         # between the table's ends: the angle matters
    assert np.abs(floored.p.v - free.p.v).max() <= 1e-13 * 2.0
    v0n = -(a["w_in_x"][0] * a["normal_x"][0] + a["w_in_y"][0] * a["normal_y"][0])
    shorter = (b["t_end"][0] - b["t_onset"][0]) / (a["t_end"][0] - a["t_onset"][0])
    assert shorter == pytest.approx(v0n / 40.0, rel=1e-9)   # t_col = pi f d / v_c
    assert b["max_overlap"][0] < 0.1 * a["max_overlap"][0]


def test_a_three_body_cluster_with_the_floor_against_its_reference():
    """The three-body cluster of ``_three_body`` (speeds 2 and 1 m/s) with every contact closed
    from at least 5 m/s, against ``granular.three_body_reference`` with the same floor (its own
    code): second order (measured 1.08e-3, 2.65e-4, 6.6e-5 of the speed at 30, 60, 120 steps
    per contact, order 2.01); the floor changes the outcome (by 0.10 of the speed)."""
    floor = 5.0
    errs = []
    steps = (30.0, 60.0, 120.0)
    law = PairContactLaw(restitution=ConstantRestitution(0.8, 0.8))
    ref = free = None
    for spc in steps:
        d = 20e-6
        x = np.array([[0.0, 0.0], [1.05 * d, 0.0], [2.1 * d + 0.2e-6, 0.0]]) + CENTRE
        v = np.array([[2.0, 0.0], [0.0, 0.0], [-1.0, 0.0]])
        t_end = 30e-6
        sets = [*OPEN, "collisions.restitution=0.8", "collisions.max_overlap_fraction=0.1",
                f"contact.steps_per_contact={spc}", f"collisions.closing_speed={floor}"]
        sim = gr.pair_simulation("granular_gas", x, v, sets)
        gr.run_to(sim, t_end, t_end)
        if ref is None:
            args = (x[:, 0] - CENTRE[0], v[:, 0], d, sim.p.mass[0], law, t_end)
            ref = gr.three_body_reference(*args, closing_speed=floor)
            free = gr.three_body_reference(*args)
        assert sim.stepper.pairs.table()["sub_stepped"].sum() >= 2
        errs.append(np.abs(sim.p.v[:, 0] - ref).max() / 2.0)
    order = observed_order([1.0 / s for s in steps], errs)
    assert 1.8 <= order <= 2.2, (errs, order)
    assert errs[-1] <= 1e-4
    assert np.abs(ref - free).max() / 2.0 > 10.0 * errs[-1]
