"""Property tests (hypothesis) over the model's valid inputs, and rejection of invalid ones."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from particle_erosion.contact import closures
from particle_erosion.contact.collision_time import collision_time_elastic
from particle_erosion.contact.model import ContactModel
from particle_erosion.contact.tangential import (
    damping_parameter_lambertw,
    damping_parameter_newton,
    tangential_restitution,
)
from particle_erosion.erosion.grant_tabakoff import (
    EROSION_FORMS,
    NORMAL_IMPACT_ANGLE,
    grant_tabakoff_erosion,
)
from particle_erosion.errors import InputError
from particle_erosion.gas.carrier import vacuum
from particle_erosion.impact import ImpactSetup, simulate_impact
from particle_erosion.particles import Particle
from particle_erosion.restitution import (
    ConstantRestitution,
    GrantTabakoffRestitution,
    parse_restitution,
)

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])

# e in (0, 1]: uniform and log-uniform down to 1e-12 (below that ln e is still fine, but the
# values are of no physical interest), and exactly 1.
restitutions = st.one_of(
    st.floats(min_value=1e-12, max_value=1.0),
    st.floats(min_value=-12.0, max_value=0.0).map(lambda u: 10.0**u),
    st.just(1.0),
)
diameters = st.floats(min_value=1e-7, max_value=1e-3)
speeds = st.floats(min_value=0.1, max_value=1000.0)
# (0, 90] deg; below 1e-3 deg sin(angle) carries no information about the model
angles = st.one_of(st.floats(min_value=1e-3, max_value=90.0), st.just(90.0))
closure_names = st.sampled_from(["cd", "mp"])


def contact_inputs(diameter, speed, angle):
    """Mass (kg), normal speed (m/s) and the paper's elastic t_col (s) of an impact."""
    v0n = speed * math.sin(math.radians(angle))
    return Particle(diameter).mass, v0n, float(collision_time_elastic(0.1 * diameter, v0n))


@SETTINGS
@given(closure=closure_names, e=restitutions, d=diameters, v=speeds, angle=angles)
def test_closure_recovers_target(closure, e, d, v, angle):
    """restitution_of(m, k, eta) equals the target e_N the closure was given."""
    m, _, t_col = contact_inputs(d, v, angle)
    k, eta = closures.normal_constants(closure, m, t_col, e)
    assert float(closures.restitution_of(m, k, eta)) == pytest.approx(e, rel=1e-12)


@SETTINGS
@given(e=restitutions, d=diameters, v=speeds, angle=angles)
def test_mp_duration_at_least_t_col_min(e, d, v, angle):
    """MP contact lasts t_col,min (1 + (ln e/pi)^2) >= t_col,min, which is pi/Omega_n."""
    m, _, t_col = contact_inputs(d, v, angle)
    duration = float(closures.contact_duration("mp", t_col, e))
    assert duration >= t_col
    k, eta = closures.normal_constants("mp", m, t_col, e)
    _, _, omega = closures.oscillator(m, k, eta)
    assert math.pi / float(omega) == pytest.approx(duration, rel=1e-12)


@SETTINGS
@given(e1=restitutions, e2=restitutions, d=diameters, v=speeds, angle=angles)
def test_k_n_monotonic_in_e(e1, e2, d, v, angle):
    """At a fixed t_col, CD's k_n decreases with e_N and MP's k_n increases with e_N."""
    lo, hi = sorted((e1, e2))
    m, _, t_col = contact_inputs(d, v, angle)
    k_cd_lo, _ = closures.normal_constants("cd", m, t_col, lo)
    k_cd_hi, _ = closures.normal_constants("cd", m, t_col, hi)
    k_mp_lo, _ = closures.normal_constants("mp", m, t_col, lo)
    k_mp_hi, _ = closures.normal_constants("mp", m, t_col, hi)
    assert k_cd_lo >= k_cd_hi
    assert k_mp_lo <= k_mp_hi
    if hi > lo * (1.0 + 1e-6):
        assert k_cd_lo > k_cd_hi
        assert k_mp_lo < k_mp_hi


@SETTINGS
@given(e_t=st.one_of(st.floats(min_value=0.0, max_value=1.0, exclude_min=True),
                     st.floats(min_value=-300.0, max_value=0.0).map(lambda u: 10.0**u)))
def test_newton_equals_lambertw(e_t):
    """The paper's Newton-Raphson and the Lambert-W inverse of Eq. (27) agree to 1e-12."""
    x_n = float(damping_parameter_newton(e_t))
    x_w = float(damping_parameter_lambertw(e_t))
    assert x_n == pytest.approx(x_w, rel=1e-12, abs=1e-12)
    assert 0.0 <= x_w <= 1.0  # x < 1 exactly, but 1 - W0(e e_T) rounds to 1 for e_T < 1e-16
    assert float(tangential_restitution(x_w)) == pytest.approx(e_t, rel=1e-12, abs=1e-16)


@SETTINGS
@given(closure=closure_names,
       e_n=st.floats(min_value=-6.0, max_value=0.0).map(lambda u: 10.0**u) | st.just(1.0),
       e_t=st.floats(min_value=-6.0, max_value=0.0).map(lambda u: 10.0**u) | st.just(1.0),
       d=diameters, v=speeds, angle=angles,
       n=st.floats(min_value=-2.0, max_value=2.0).map(lambda u: 10.0**u))
@example(closure="mp", e_n=0.005, e_t=0.005, d=1e-6, v=1000.0, angle=90.0, n=0.01)
@example(closure="cd", e_n=1.0, e_t=1e-6, d=1e-3, v=0.1, angle=1e-3, n=100.0)
def test_exact_integrator_recovers_targets(closure, e_n, e_t, d, v, angle, n):
    """The exact integrator in vacuum recovers e_N and e_T to 1e-9 for random impacts."""
    # e down to 1e-6: the tangential target is a difference, e_T = exp(-x)(1 - x) with x -> 1,
    # so any representation through psi_t carries a relative error eps / e_T; below ~1e-7 a
    # 1e-9 recovery is beyond double precision, whatever the integrator.
    model = ContactModel(closure=closure, restitution=ConstantRestitution(e_n, e_t))
    setup = ImpactSetup(particle=Particle(d), speed=v, angle_deg=angle, model=model,
                        integrator="exact", steps_per_contact=n, gas=vacuum(),
                        injection_distance=4.0 * d / math.sin(math.radians(angle)))
    ev = simulate_impact(setup).event
    assert ev.e_n == pytest.approx(e_n, rel=1e-9)
    if angle == 90.0:
        assert ev.e_t is None
    else:
        assert ev.e_t == pytest.approx(e_t, rel=1e-9)


# speeds for which Eq. (45)'s R_T = 1 - 0.0016 V sin(b) (V in ft/s) lies in [0, 1]
RT_VALID_NORMAL_SPEED = 1.0 / (0.0016 * 3.28084)


@SETTINGS
@given(v=speeds, angle=angles, form=st.sampled_from(EROSION_FORMS))
@example(v=1000.0, angle=45.0, form="paper")
@example(v=1000.0, angle=90.0, form="paper")
def test_grant_tabakoff_erosion_nonnegative(v, angle, form):
    """Grant & Tabakoff erosion is >= 0 wherever R_T is in [0, 1] and for a normal impact at
    any speed (its tangential term is 0, the normal term K3 V_n^4 holds); an oblique impact
    beyond the range is refused."""
    b = math.radians(angle)
    oblique = b < NORMAL_IMPACT_ANGLE
    try:
        eroded = float(grant_tabakoff_erosion(Particle(10e-6).mass, v, b, form))
    except InputError as err:
        assert oblique and v * math.sin(b) > RT_VALID_NORMAL_SPEED
        assert "normal impact speed" in str(err)
        return
    assert not oblique or v * math.sin(b) <= RT_VALID_NORMAL_SPEED
    assert eroded >= 0.0


@SETTINGS
@given(v=speeds, angle=angles, form=st.sampled_from(EROSION_FORMS), d=diameters)
@example(v=265.0, angle=46.0, form="paper", d=1e-3)  # V sin(beta) at the range's edge
def test_erosion_nonnegative_where_rt_valid(v, angle, form, d):
    """Where R_T is in [0, 1], G&T and the work model (exact) give equal erosion >= 0."""
    b = math.radians(angle)
    v = min(v, RT_VALID_NORMAL_SPEED / math.sin(b))
    eroded = float(grant_tabakoff_erosion(Particle(d).mass, v, b, form))
    assert eroded >= 0.0
    model = ContactModel(restitution=GrantTabakoffRestitution())
    setup = ImpactSetup(particle=Particle(d), speed=v, angle_deg=angle, model=model,
                        gas=vacuum(), erosion_form=form,
                        injection_distance=4.0 * d / math.sin(b))
    result = simulate_impact(setup)
    assert result.erosion >= 0.0
    assert result.erosion == pytest.approx(eroded, rel=1e-9, abs=1e-300)


invalid_e = st.one_of(
    st.floats(max_value=0.0),
    st.floats(min_value=1.0, exclude_min=True),
    st.just(math.nan), st.just(math.inf), st.just(-math.inf),
)


@SETTINGS
@given(bad=invalid_e, good=st.floats(min_value=1e-6, max_value=1.0))
def test_invalid_restitution_rejected(bad, good):
    """A restitution target <= 0, > 1 or not finite raises InputError."""
    with pytest.raises(InputError):
        ConstantRestitution(bad, good)
    with pytest.raises(InputError):
        ConstantRestitution(good, bad)
    with pytest.raises(InputError):
        parse_restitution(repr(bad))
    with pytest.raises(InputError):
        parse_restitution(f"{good!r},{bad!r}")


@SETTINGS
@given(d=st.one_of(st.floats(max_value=0.0), st.just(math.nan), st.just(math.inf)))
def test_invalid_diameter_rejected(d):
    """A diameter <= 0 or not finite raises InputError."""
    with pytest.raises(InputError):
        Particle(d)


@SETTINGS
@given(angle=st.one_of(st.floats(max_value=0.0), st.floats(min_value=90.0, exclude_min=True),
                       st.just(math.nan)),
       speed=st.one_of(st.floats(max_value=0.0), st.just(math.nan)))
def test_invalid_impact_rejected(angle, speed):
    """An impact angle outside (0, 90] deg or a speed <= 0 raises InputError."""
    with pytest.raises(InputError):
        ImpactSetup(angle_deg=angle)
    with pytest.raises(InputError):
        ImpactSetup(speed=speed)


def test_invalid_choices_rejected():
    """Unknown closure, overlap rule, solver, integrator or a Verlet N < 1 raise InputError."""
    for kwargs in ({"closure": "hertz"}, {"overlap_rule": "sometimes"},
                   {"tangential_solver": "bisection"}, {"collision_time": -1e-7}):
        with pytest.raises(InputError):
            ContactModel(**kwargs)
    with pytest.raises(InputError):
        ImpactSetup(integrator="rk4")
    with pytest.raises(InputError):
        ImpactSetup(integrator="verlet", steps_per_contact=0.5)
    with pytest.raises(InputError):
        ImpactSetup(steps_per_contact=0.0)
    assert np.isfinite(ImpactSetup(steps_per_contact=0.01).steps_per_contact)
