"""The solve_ivp reference of particles touching particles and flat walls at once
(wall_cluster_reference.py) against the closed forms it must reproduce: one body on a wall
(contact/analytic.py), a binary collision (contact/pair.py), a head-on three-body chain
(granular.three_body_reference); its energy and momentum books; the ready pressed case."""

from __future__ import annotations

import math

import numpy as np
import pytest

from particle_erosion import wall_cluster_reference as wcr
from particle_erosion.contact.analytic import tangential_displacement
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.pair import (
    PairContactLaw,
    binary_collision,
    head_on_setup,
    pair_force,
)
from particle_erosion.contact.substep import contact_force
from particle_erosion.granular import three_body_reference
from particle_erosion.restitution import ConstantRestitution, GrantTabakoffRestitution
from particle_erosion.verification import observed_order

D = 20e-6
MASS = 2650.0 * math.pi / 6.0 * D**3
PAIR = PairContactLaw(restitution=ConstantRestitution(0.9, 0.9))
PLATE = wcr.FlatWall(point=np.zeros(2), normal=np.array([0.0, 1.0]))


@pytest.mark.parametrize(("closure", "restitution", "angle_deg"), [
    ("mp", ConstantRestitution(0.6, 0.8), 90.0),
    ("mp", ConstantRestitution(0.6, 0.8), 30.0),
    ("cd", ConstantRestitution(0.3, 0.5), 60.0),
    ("mp", GrantTabakoffRestitution(), 20.0),
])
def test_one_body_on_a_wall_recovers_the_closed_form(closure, restitution, angle_deg):
    law = ContactModel(closure=closure, restitution=restitution)
    beta = math.radians(angle_deg)
    v = 10.0 * np.array([[math.cos(beta) if angle_deg < 90.0 else 0.0, -math.sin(beta)]])
    wall = wcr.FlatWall(point=np.array([1e-3, 2e-3]), normal=np.array([0.0, 2.0]))
    x = np.array([[1e-3, 2e-3 + 0.6 * D]])
    res = wcr.integrate(x, v, [MASS], [0.5 * D], [wall], PAIR, law, 5e-6)
    (c,) = res.contacts
    k = c.constants
    e_n = math.exp(-k["psi_n"] * k["duration"])
    assert c.e_n == pytest.approx(e_n, abs=1e-9)
    assert c.e_n == pytest.approx(c.e_n_target, abs=1e-9)
    assert c.t_end - c.t_onset == pytest.approx(k["duration"], rel=1e-9)
    assert c.max_overlap == pytest.approx(k["max_overlap"], rel=1e-9)
    if angle_deg < 90.0:
        _, vt = tangential_displacement(k["duration"], c.v0t, k["psi_t"])
        assert c.e_t == pytest.approx(float(vt) / c.v0t, abs=1e-9)
        assert c.e_t == pytest.approx(c.e_t_target, abs=1e-9)
    else:
        assert math.isnan(c.e_t)


@pytest.mark.parametrize(("da", "db", "rho_b", "offset", "en", "et", "closure"), [
    (20e-6, 20e-6, 2650.0, 0.0, 0.9, 0.9, "mp"),
    (10e-6, 14e-6, 4500.0, 0.5, 0.9, 0.7, "mp"),
    (14e-6, 10e-6, 1300.0, 0.8, 0.5, 0.3, "cd"),
])
def test_two_bodies_without_walls_match_the_binary_collision(da, db, rho_b, offset, en, et,
                                                            closure):
    law = PairContactLaw(closure=closure, restitution=ConstantRestitution(en, et))
    xa, va, xb, vb = head_on_setup(da, db, 10.0, offset)
    ma, mb = 2650.0 * math.pi / 6 * da**3, rho_b * math.pi / 6 * db**3
    ref = binary_collision(xa, va, xb, vb, da, db, ma, mb, law)
    res = wcr.integrate([xa, xb], [va, vb], [ma, mb], [0.5 * da, 0.5 * db], [], law,
                        ContactModel(), 4.0 * ref.t_end)
    (c,) = res.contacts
    assert c.t_onset == pytest.approx(ref.t_onset, rel=1e-9)
    assert c.t_end == pytest.approx(ref.t_end, rel=1e-9)
    assert np.abs(res.v[0] - ref.v_a).max() / 10.0 < 1e-9
    assert np.abs(res.v[1] - ref.v_b).max() / 10.0 < 1e-9
    assert c.e_n == pytest.approx(en, abs=1e-9)
    if offset > 0.0:
        assert c.e_t == pytest.approx(et, abs=1e-9)
    assert c.work_normal + c.work_tangential == pytest.approx(
        ref.work_normal + ref.work_tangential, rel=1e-9)
    assert c.max_overlap == pytest.approx(ref.max_overlap, rel=1e-8)


def test_a_three_body_chain_matches_three_body_reference():
    e = 0.8
    law = PairContactLaw(restitution=ConstantRestitution(e, e))
    x = np.array([0.0, 1.05 * D, 2.1 * D + 0.2e-6])
    v = np.array([2.0, 0.0, -1.0])
    t_end = 30e-6
    ref = three_body_reference(x, v, D, MASS, law, t_end)
    res = wcr.integrate(np.stack([x, np.zeros(3)], axis=1), np.stack([v, np.zeros(3)], axis=1),
                        np.full(3, MASS), np.full(3, 0.5 * D), [], law, ContactModel(), t_end)
    assert np.abs(res.v[:, 0] - ref).max() / 2.0 < 1e-9
    assert np.all(res.v[:, 1] == 0.0)
    # A-B opens, C touches B while A-B is open: a three-body cluster
    first = sorted(res.contacts, key=lambda c: c.t_onset)[:2]
    assert first[1].t_onset < first[0].t_end


def _oblique_three_bodies():
    x = np.array([[0.0, 0.0], [1.3 * D, 0.3 * D], [2.6 * D, -0.2 * D]])
    v = np.array([[3.0, 0.2], [0.0, 0.0], [-2.0, 0.5]])
    m = MASS * np.array([1.0, 1.7, 0.6])
    rad = 0.5 * D * np.array([1.0, 1.2, 0.8])
    return x, v, m, rad


def test_momentum_is_kept_when_no_wall_acts():
    x, v, m, rad = _oblique_three_bodies()
    res = wcr.integrate(x, v, m, rad, [], PAIR, ContactModel(), 20e-6)
    assert len(res.contacts) >= 2
    p0, p1 = (m[:, None] * v).sum(axis=0), (m[:, None] * res.v).sum(axis=0)
    assert np.abs(p1 - p0).max() / np.abs(m[:, None] * v).sum() < 1e-12


@pytest.mark.parametrize("with_wall", [False, True])
def test_the_kinetic_energy_lost_is_the_sum_of_the_works(with_wall):
    x, v, m, rad = _oblique_three_bodies()
    walls = [wcr.FlatWall(point=np.array([0.0, -1.2 * D]), normal=np.array([0.1, 1.0]))]
    law = ContactModel(restitution=ConstantRestitution(0.5, 0.7))
    res = wcr.integrate(x, v, m, rad, walls if with_wall else [], PAIR, law, 20e-6)
    assert any(c.kind == "wall" for c in res.contacts) == with_wall
    lost = wcr.kinetic_energy(m, v) - res.kinetic_energy(m)
    works = sum(c.work_normal + c.work_tangential for c in res.contacts)
    assert lost > 0.0
    assert abs(lost - works) / wcr.kinetic_energy(m, v) < 1e-10


@pytest.mark.parametrize(("slide", "offset"), [(0.0, 0.0), (0.5, 0.3)])
def test_the_pressed_case_presses_b_against_the_plate_while_a_touches_it(slide, offset):
    case = wcr.pressed_against_wall_case(origin=(0.5e-3, 0.1e-3), slide=slide, offset=offset)
    res = case.integrate()
    kinds = [c.kind for c in res.contacts]
    assert kinds == ["pair", "wall"]
    pair, wall = res.contacts
    assert (pair.body, pair.other, wall.body) == (0, 1, 1)
    assert pair.t_onset < wall.t_onset < pair.t_end < res.t
    assert wall.t_end < res.t
    assert np.all(res.v[:, 1] > 0.0)   # both leave the plate
    assert res.v[0, 1] > res.v[1, 1]   # and each other
    # the reference is converged: a looser tolerance changes the velocities far below the
    # engine's errors
    loose = case.integrate(rtol=1e-10)
    assert np.abs(loose.v - res.v).max() / wcr.PRESSED_SPEED_A < 1e-9
    v = wcr.pressed_against_wall_reference(origin=(0.5e-3, 0.1e-3), slide=slide,
                                           offset=offset)
    assert np.array_equal(v, res.v)
    lost = wcr.kinetic_energy(case.mass, case.v0) - res.kinetic_energy(case.mass)
    works = sum(c.work_normal + c.work_tangential for c in res.contacts)
    assert abs(lost - works) / wcr.kinetic_energy(case.mass, case.v0) < 1e-10


def test_the_pressed_case_does_not_depend_on_where_it_is():
    near = wcr.pressed_against_wall_reference()
    far = wcr.pressed_against_wall_reference(origin=(0.7e-3, 0.3e-3))
    assert np.abs(near - far).max() / wcr.PRESSED_SPEED_A < 1e-9


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="touch at t = 0"):
        wcr.integrate([[0.0, 0.0], [0.9 * D, 0.0]], [[1.0, 0.0], [0.0, 0.0]], [MASS, MASS],
                      [0.5 * D, 0.5 * D], [], PAIR, ContactModel(), 1e-6)
    with pytest.raises(ValueError, match="touches wall 0"):
        wcr.integrate([[0.0, 0.4 * D]], [[0.0, -1.0]], [MASS], [0.5 * D], [PLATE], PAIR,
                      ContactModel(), 1e-6)
    with pytest.raises(ValueError, match="'spring-dashpot'"):
        wcr.integrate([[0.0, D]], [[0.0, -1.0]], [MASS], [0.5 * D], [PLATE],
                      PairContactLaw(tangential="coulomb", friction=0.3), ContactModel(), 1e-6)
    with pytest.raises(ValueError, match="offset"):
        wcr.pressed_against_wall_case(offset=1.0)


def test_the_engine_case_has_the_reference_case_settings():
    from particle_erosion import verification as ver
    from particle_erosion.restitution import parse_restitution

    origin = (0.5e-3, 0.1e-3)
    case = wcr.pressed_against_wall_case(origin=origin)
    d = ver.pressed_case_dict(60.0, origin)
    (wall,) = d["walls"]
    (p0, p1) = np.asarray(wall["points"])
    assert p0[1] == p1[1] == case.walls[0].point[1]
    assert np.all((p0[0] < case.x0[:, 0]) & (case.x0[:, 0] < p1[0]))
    lo, hi = np.array([d["domain"]["x"][0], d["domain"]["y"][0]]), np.array(
        [d["domain"]["x"][1], d["domain"]["y"][1]])
    assert np.all((lo < case.x0) & (case.x0 < hi))
    assert d["particles"]["density"] == case.density
    assert d["particles"]["diameter"]["value"] == 2.0 * case.radius[0]
    assert parse_restitution(d["collisions"]["restitution"]) == case.pair_law.restitution
    assert parse_restitution(d["contact"]["restitution"]) == case.wall_law.restitution
    assert d["collisions"]["closure"] == case.pair_law.closure
    assert d["contact"]["closure"] == case.wall_law.closure
    assert d["collisions"]["max_overlap_fraction"] == case.pair_law.max_overlap_fraction
    assert d["contact"]["max_overlap_fraction"] == case.wall_law.max_overlap_fraction
    assert d["contact"]["steps_per_contact"] == 60.0
    assert d["gas"]["model"] == "vacuum" and d["injection"]["parcels"] == 2


def test_the_wall_cluster_check_says_in_one_line_that_the_engine_refuses(monkeypatch):
    from particle_erosion import verification as ver
    from particle_erosion.config import CaseConfig

    def refused(spc, origin):
        d = ver.pressed_case_dict(spc, origin)
        d["injection"]["parcel_rate"] = 5.0   # a parcel weight the pairs always refuse
        return CaseConfig.model_validate(d)

    monkeypatch.setattr(ver, "pressed_case_config", refused)
    (rec,) = ver.CHECKS["wall-cluster-order"].run(True, None)
    assert not rec.passed and math.isnan(rec.measured)
    assert rec.note.startswith("the engine refuses the case: ")
    assert "injection" in rec.note and "\n" not in rec.line()


def _verlet(case: wcr.WallClusterCase, steps_per_contact: float) -> np.ndarray:
    """Velocities at ``case.t_end`` by a plain velocity Verlet written apart from the
    reference (same laws and onset rule, a contact opening in a cluster closed from at least
    the largest speed its open contacts were closed from), its sub-steps ``min t_col / N`` of
    the open contacts, cut by bisection where a contact opens or ends; the dashpots at the
    predicted velocity."""
    x, v = case.x0.copy(), case.v0.copy()
    m, rad, walls = case.mass, case.radius, case.walls
    keys = [("pair", 0, 1)] + [("wall", i, k) for i in range(2) for k in range(len(walls))]
    contacts: dict = {}

    def gap(xx, key):
        kind, a, b = key
        if kind == "wall":
            return float(walls[b].distance(xx[a])) - rad[a]
        r = xx[b] - xx[a]
        along = r @ contacts[key][1] if key in contacts else math.hypot(*r)
        return float(along) - rad[a] - rad[b]

    def acc(xx, vv):
        f = np.zeros((2, 2))
        for (kind, a, b), (c, n, t, anchor) in contacts.items():
            if kind == "pair":
                force = pair_force(c, xx[b] - xx[a], vv[b] - vv[a], anchor, n, t)
                f[b] += force
                f[a] -= force
            else:
                f_n, f_t = contact_force(c["k_n"], c["eta_n"], c["k_t"], c["eta_t"],
                                         rad[a] - walls[b].distance(xx[a]),
                                         (xx[a] - anchor) @ t, vv[a] @ n, vv[a] @ t)
                f[a] += f_n * n + f_t * t
        return f / m[:, None]

    def step(h):
        a0 = acc(x, v)
        vh = v + 0.5 * h * a0
        x1 = x + h * vh
        return x1, vh + 0.5 * h * acc(x1, v + h * a0)

    def crossed(xx):
        return [k for k in keys if (gap(xx, k) > 0.0) == (k in contacts)]

    t = 0.0
    while t < case.t_end * (1.0 - 1e-14):
        h = min([case.t_end / 50.0, case.t_end - t,
                 *(c["t_col"] / steps_per_contact for c, *_ in contacts.values())])
        x1, v1 = step(h)
        if crossed(x1):
            lo = 0.0
            while h - lo > 1e-15 * h:
                mid = 0.5 * (lo + h)
                lo, h = (lo, mid) if crossed(step(mid)[0]) else (mid, h)
            x1, v1 = step(h)
        changed = crossed(x1)
        x, v, t = x1, v1, t + h
        for key in changed:
            kind, a, b = key
            if key in contacts:
                del contacts[key]
                continue
            if kind == "pair":
                r = x[b] - x[a]
                n, w, anchor = r / math.hypot(*r), v[b] - v[a], r.copy()
            else:
                n, w, anchor = walls[b].normal, v[a], x[a].copy()
            tang = np.array([-n[1], n[0]])
            # its cluster: the open contacts linked to its bodies through open contacts
            members, linked = {a, b} if kind == "pair" else {a}, set()
            for _ in range(len(contacts)):
                for other in contacts:
                    ends = {other[1], other[2]} if other[0] == "pair" else {other[1]}
                    if ends & members:
                        linked.add(other)
                        members |= ends
            v_c = max([-(w @ n), *(contacts[o][0]["v_c"] for o in linked)])
            if kind == "pair":
                c = case.pair_law.constants(m[a], m[b], 2 * rad[a], 2 * rad[b], v_c, w @ tang)
            else:
                c = case.wall_law.constants_arrays(m[a], 2 * rad[a], v_c, abs(w @ tang))
            contacts[key] = ({**{q: float(np.asarray(z)) for q, z in c.items()}, "v_c": v_c},
                             n, tang, anchor)
    return v


@pytest.mark.parametrize(("slide", "offset"), [(0.0, 0.0), (0.5, 0.3)])
def test_a_separate_velocity_verlet_converges_to_the_reference_at_second_order(slide, offset):
    case = wcr.pressed_against_wall_case(slide=slide, offset=offset)
    ref = case.integrate().v
    steps = (30.0, 60.0, 120.0)
    errs = [float(np.abs(_verlet(case, n) - ref).max()) / wcr.PRESSED_SPEED_A for n in steps]
    assert observed_order([1.0 / n for n in steps], errs) == pytest.approx(2.0, abs=0.15)
    assert errs[-1] < 2e-5


def test_the_wall_cluster_check_reports_error_and_order_where_the_engine_runs(monkeypatch):
    from particle_erosion import verification as ver
    from particle_erosion.config import CaseConfig, PolylineWall

    def unchecked(spc, origin):   # the case as a user's file gives it, its refusal skipped
        d = ver.pressed_case_dict(spc, origin)
        walls = [PolylineWall(**w) for w in d.pop("walls")]
        return CaseConfig.model_validate(d).model_copy(update={"walls": walls})

    monkeypatch.setattr(ver, "pressed_case_config", unchecked)
    order, error = ver.CHECKS["wall-cluster-order"].run(True, None)
    assert math.isfinite(order.measured) and "errors" in order.note
    assert math.isfinite(error.measured) and error.measured >= 0.0
