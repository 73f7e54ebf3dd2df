"""Long exact pieces on wall faces (``contact.face_pieces``): the bounds that make them safe,
and what they change in a run (fewer pieces, the same rebounds)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from particle_erosion.config import load_run_config
from particle_erosion.contact.face_pieces import (
    face_piece_time,
    face_rooms,
    half_turn_tangent,
    reversal_time,
)
from particle_erosion.contact.propagator import tangential_propagate
from particle_erosion.simulation import Simulation

RNG = np.random.default_rng(7)


def random_tangential_states(n: int):
    """Tangential oscillators as contacts produce them: ``psi_t`` around 1/t_col, damping
    ``a >= psi_t``, stretch and rate of either sign (rate >= 0: counted ahead)."""
    psi_t = 10.0 ** RNG.uniform(5.5, 7.5, n)
    a = psi_t * (1.0 + RNG.choice([0.0, 1.0], n) * RNG.uniform(0.0, 2.0, n))
    wd0 = RNG.uniform(0.0, 60.0, n)
    w0 = RNG.uniform(-1.0, 1.0, n) * wd0 / psi_t * RNG.uniform(0.0, 1.5, n)
    return w0, wd0, a, psi_t


def test_reversal_time_is_where_the_rate_changes_sign():
    w0, wd0, a, psi_t = random_tangential_states(400)
    t_rev = reversal_time(w0, wd0, a, psi_t)
    finite = np.isfinite(t_rev) & (t_rev > 0.0)
    assert 50 < finite.sum() < 400  # both kinds occur
    _, rate = tangential_propagate(t_rev[finite], w0[finite], wd0[finite], a[finite],
                                   psi_t[finite])
    assert np.all(np.abs(rate) <= 1e-9 * wd0[finite])
    # before it, still moving ahead; where it never comes, never backwards
    _, before = tangential_propagate(0.99 * t_rev[finite], w0[finite], wd0[finite], a[finite],
                                     psi_t[finite])
    assert np.all(before > 0.0)
    never = np.isinf(t_rev)
    ts = np.linspace(0.0, 50.0, 2001)[:, None] / psi_t[never]
    _, r = tangential_propagate(ts, w0[never], wd0[never], a[never], psi_t[never])
    assert np.all(r >= -1e-12 * wd0[never])


def test_reversal_time_of_a_stretch_released_backwards_is_zero():
    t = reversal_time(np.array([1e-6]), np.array([0.0]), np.array([2e6]), np.array([1e6]))
    assert t[0] == 0.0


def test_the_centre_stays_within_its_rooms_for_the_piece_time():
    """Propagated over the allowed time, the displacement never leaves [-behind, ahead]."""
    n = 3000
    w0, wd0, a, psi_t = random_tangential_states(n)
    ahead = RNG.uniform(0.0, 5e-6, n)
    behind = RNG.uniform(0.0, 5e-6, n)
    t = face_piece_time(ahead, behind, w0, wd0, a, psi_t)
    t = np.minimum(t, 20.0 / psi_t)  # inf: follow it for many time constants
    frac = np.linspace(0.0, 1.0, 401)[:, None]
    w, _ = tangential_propagate(frac * t, w0, wd0, a, psi_t)
    disp = w - w0
    assert np.all(disp <= ahead * (1 + 1e-12))
    assert np.all(-disp <= behind * (1 + 1e-12))
    # and the bound is not vacuous: most pieces go at least half way
    w_end, _ = tangential_propagate(t, w0, wd0, a, psi_t)
    limited = np.isfinite(face_piece_time(ahead, behind, w0, wd0, a, psi_t))
    used = np.abs(w_end - w0)[limited] / np.where(w_end >= w0, ahead, behind)[limited]
    assert np.median(used) > 0.5


def test_half_turn_tangent():
    t0 = np.array([[1.0, 0.0]])
    for deg in (0.0, 10.0, 90.0, 170.0):
        b = math.radians(deg)
        t1 = np.array([[math.cos(b), math.sin(b)]])
        assert half_turn_tangent(t0, t1)[0] == pytest.approx(math.tan(b / 2), rel=1e-14,
                                                              abs=1e-15)
    assert np.isinf(half_turn_tangent(t0, -t0))[0]


def polyline(points):
    """A WallSet-like view of one open polyline (what ``face_rooms`` reads)."""
    p = np.asarray(points, dtype=float)
    d = np.diff(p, axis=0)
    length = np.hypot(*d.T)
    n = len(d)
    return SimpleNamespace(a=p[:-1], tangent=d / length[:, None], length=length,
                           prev=np.array([-1, *range(n - 1)]),
                           next=np.array([*range(1, n), -1]))


def test_rooms_reach_a_convex_end_and_stop_short_of_a_concave_one():
    """Segment 1 of a polyline bent 20 deg at both ends: seen from above the bend at its start
    is concave (the neighbour rises towards the centre) and at its end convex."""
    b = math.radians(20.0)
    walls = polyline([[-1.0 * math.cos(b), 1.0 * math.sin(b)], [0.0, 0.0], [2.0, 0.0],
                      [2.0 + math.cos(b), -math.sin(b)]])
    h = 0.3
    x = np.array([[0.5, h]])
    ahead, behind = face_rooms(x, np.array([1]), np.array([1.0]), walls)
    assert ahead[0] == pytest.approx(1.5, abs=1e-14)  # convex end: up to it
    assert behind[0] == pytest.approx(0.5 - h * math.tan(b / 2), abs=1e-14)
    ahead, behind = face_rooms(x, np.array([1]), np.array([-1.0]), walls)
    assert ahead[0] == pytest.approx(0.5 - h * math.tan(b / 2), abs=1e-14)
    # from below, the same bends swap roles
    ahead, behind = face_rooms(np.array([[0.5, -h]]), np.array([1]), np.array([1.0]), walls)
    assert ahead[0] == pytest.approx(1.5 - h * math.tan(b / 2), abs=1e-14)
    assert behind[0] == pytest.approx(0.5, abs=1e-14)


def test_concave_margin_is_where_the_neighbour_becomes_deeper():
    """At the margin the distances to both lines are equal (the bisector)."""
    b = math.radians(30.0)
    walls = polyline([[-math.cos(b), math.sin(b)], [0.0, 0.0], [1.0, 0.0]])
    h = 0.2
    _, behind = face_rooms(np.array([[0.5, h]]), np.array([1]), np.array([1.0]), walls)
    x = np.array([0.5 - behind[0], h])
    t0 = walls.tangent[0]
    d_prev = abs((x - walls.a[0]) @ np.array([-t0[1], t0[0]]))
    assert d_prev == pytest.approx(h, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# in a run
# ---------------------------------------------------------------------------------------------
def test_a_face_hit_takes_few_pieces(tmp_path):
    """An oblique hit on a flat plate: one exact piece per step the contact spans (plus the
    onset's), not ``steps_per_contact``."""
    from tests.test_simulation import make_case

    b = math.radians(30.0)
    vhat = np.array([math.cos(b), -math.sin(b)])
    walls = [{"type": "polyline", "name": "plate", "points": [[-1.4e-3, 0.0], [1.4e-3, 0.0]]}]
    cfg = make_case(walls, np.array([0.0, 25e-6]) - 0.6e-3 * vhat, 76.2 * vhat)
    sim = Simulation(cfg)
    sim.run()
    ev = sim.events.columns()
    assert len(ev["steps"]) == 1
    spans = math.ceil((ev["t_end"][0] - ev["t_onset"][0]) / sim.dt) + 1
    assert 1 <= ev["steps"][0] <= spans + 1 < sim.steps_per_contact
    assert ev["e_n"][0] == pytest.approx(0.6, abs=1e-9)
    assert ev["e_t"][0] == pytest.approx(0.8, abs=1e-9)


def test_with_gravity_pieces_keep_the_collision_time_rule():
    """Gravity's impulse is first order in a piece: under it, face pieces are not longer."""
    from tests.test_simulation import make_case

    walls = [{"type": "polyline", "name": "plate", "points": [[-1.4e-3, 0.0], [1.4e-3, 0.0]]}]
    cfg = make_case(walls, (0.0, 0.3e-3), (0.0, -76.2))
    cfg = cfg.model_copy(update={"gas": cfg.gas.model_copy(update={"gravity": [0.0, -9.81]})})
    sim = Simulation(cfg)
    sim.run()
    ev = sim.events.columns()
    assert ev["steps"][0] >= sim.steps_per_contact


NO_FACE_PIECES_GRAVITY = 1e-9
"""A gravity (m/s^2) that makes every contact forced, so that its pieces are ``t_col /
steps_per_contact`` (no face pieces), with an impulse over a contact (~1e-7 s) of ~1e-16 m/s."""

NO_LEAD = "contact.lead_steps=0"
"""The setting that cuts every contact at each step's end, as a forced contact is cut
(``docs/contact_lead.md``): on a vertex such a cut splits a piece in two, which changes the
rebound at first order in the piece, so the long pieces are compared with the short ones under
it too, leaving the face pieces the only difference."""


def test_cascade_long_face_pieces_as_accurate_as_short_ones():
    """On the cascade, each particle's first impact with long face pieces (the face's exact
    time plus ``t_col / steps_per_contact``) and with pieces of ``t_col / steps_per_contact``
    everywhere (the engine's pieces under a forcing: a gravity of ``NO_FACE_PIECES_GRAVITY``,
    whose impulse over a contact is below 1e-15 of its speed), both against a reference of
    pieces three times shorter: the same elements; the long pieces' errors in the rebound and
    the normal work within 15 % of the short pieces' (their worst within 2 %); the impacts
    that only meet one face the same to round-off; and several times fewer pieces.

    The forcing also cuts the short pieces at every step's end (a forced contact has no
    lead), so in these comparisons the long pieces are cut so too (:data:`NO_LEAD`). With the
    default lead the worst rebound error is 9 % above the short pieces' worst (3.90e-3
    against 3.57e-3) on an impact with no face piece: a contact on the corner of a rotor's
    blunt trailing edge, all on its vertex, whose second piece the step's end cuts short in
    the forced run (with ``NO_LEAD`` both are the same to round-off). Against an independent
    reference (``contact/verlet_reference``, with the onset drag rate, 2 000 sub-steps per
    ``t_col``) it is also the worst, 5.7e-3 / 5.4e-3 of the speed: a first-order vertex error
    (1.8e-3 at ``steps_per_contact = 90``), not a face piece's.

    And in absolute terms, the default run's (with its lead) errors against the reference:
    the rebound velocity within 4e-4 of the impact speed on average and 5e-3 at worst
    (measured 2.97e-4 and 3.90e-3), the normal work within 2.5e-4 of the impact's kinetic
    energy on average and 3e-3 at worst (measured 1.78e-4 and 1.99e-3): margins of 1.3-1.5.
    (Against the independent reference the long pieces' rebound errors are 4.5e-4 and 5.7e-3,
    the reference's own 1.7e-4 and 1.8e-3: about a third, first order in the piece.)
    With the face's time 4x longer the errors are 2.7e-3 / 2.1e-2 and 1.1e-3 / 1.5e-2, with 4x
    its extension (``t_col / steps_per_contact``) 5.9e-4 / 5.9e-3 and 6.3e-4 / 6.9e-3: each of
    the four bounds fails under either, and so do the comparisons of the means and of the
    worst rebound (ratios 6.4 / 5.2 and 2.3 / 1.6). (The normal work's largest *relative*
    error, 0.073, is an impact on a vertex only, whose normal work is 0.5 % of its energy, the
    same with both rules.)"""

    def first_impacts(steps_per_contact, short, lead=True):
        sets = ["injection.parcels=60", "run.trajectories=0",
                f"contact.steps_per_contact={steps_per_contact}"]
        if short:
            sets.append(f"gas.gravity=[0.0, {-NO_FACE_PIECES_GRAVITY}]")
        if not lead:
            sets.append(NO_LEAD)
        cfg, _ = load_run_config("cascade", sets)
        sim = Simulation(cfg)
        sim.run()
        ev = sim.events.columns()
        order = np.lexsort((ev["t_onset"], ev["particle"]))
        first = order[np.r_[True, np.diff(ev["particle"][order]) != 0]]
        return {k: np.asarray(ev[k])[first] for k in ("particle", "element", "vx_out", "vy_out",
                                                      "speed", "steps", "work_normal", "mass")}

    ref = first_impacts(90, short=True)
    run = first_impacts(30, short=False)
    fast = first_impacts(30, short=False, lead=False)
    slow = first_impacts(30, short=True)

    def errors(got):
        np.testing.assert_array_equal(got["particle"], ref["particle"])
        np.testing.assert_array_equal(got["element"], ref["element"])
        dv = np.hypot(got["vx_out"] - ref["vx_out"], got["vy_out"] - ref["vy_out"])
        return dv / ref["speed"], np.abs(got["work_normal"] / ref["work_normal"] - 1.0)

    (dv_run, _), (dv_fast, dw_fast), (dv_slow, dw_slow) = errors(run), errors(fast), errors(slow)
    energy = 0.5 * ref["mass"] * ref["speed"] ** 2
    de_run = np.abs(run["work_normal"] - ref["work_normal"]) / energy
    assert np.mean(dv_run) <= 4e-4 and np.max(dv_run) <= 5e-3, (np.mean(dv_run),
                                                                np.max(dv_run))
    assert np.mean(de_run) <= 2.5e-4 and np.max(de_run) <= 3e-3, (np.mean(de_run),
                                                                 np.max(de_run))
    assert 0.0 < np.mean(dv_fast) <= 1.15 * np.mean(dv_slow)
    assert np.max(dv_fast) <= 1.02 * np.max(dv_slow)
    assert 0.0 < np.mean(dw_fast) <= 1.15 * np.mean(dw_slow)
    assert np.max(dw_fast) <= 1.02 * np.max(dw_slow)
    dv = np.hypot(fast["vx_out"] - slow["vx_out"], fast["vy_out"] - slow["vy_out"])
    assert np.mean(dv / slow["speed"] < 1e-9) > 0.1  # those that only meet one face
    assert np.sum(slow["steps"]) > 3 * np.sum(run["steps"])
