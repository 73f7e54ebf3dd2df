"""Drag laws: hand-computed values, the Stokes and dilute limits, the relaxation-rate form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from particle_erosion.errors import InputError
from particle_erosion.gas.drag import (
    DRAG_LAWS,
    drag_rate,
    stokes_relaxation_time,
    tenneti_correction,
    wen_yu_correction,
)

MU = 1.81e-5
RHO_F = 1.225
RHO_P = 2650.0
D = 50e-6


def test_all_four_laws_by_name():
    assert set(DRAG_LAWS) == {"stokes", "schiller-naumann", "wen-yu", "tenneti"}


def test_unknown_law_names_the_choices():
    with pytest.raises(InputError, match="tenneti"):
        drag_rate("ergun", 1.0, D, RHO_P, RHO_F, MU)


def test_stokes_rate_is_inverse_relaxation_time():
    tau = RHO_P * D**2 / (18 * MU)
    assert drag_rate("stokes", 3.0, D, RHO_P, RHO_F, MU) == pytest.approx(1 / tau, rel=1e-14)
    # Stokes' force 3 pi mu d w on a sphere of mass rho_p pi d^3 / 6
    m = RHO_P * math.pi * D**3 / 6
    assert m * drag_rate("stokes", 3.0, D, RHO_P, RHO_F, MU) * 3.0 == pytest.approx(
        3 * math.pi * MU * D * 3.0, rel=1e-14)


def test_schiller_naumann_hand_value():
    # Re = 1.225 * 10 * 50e-6 / 1.81e-5 = 33.840; ln = 3.5216, * 0.687 = 2.4194,
    # e^2.4194 = 11.239; f = 1 + 0.15 * 11.239 = 2.6858
    re = RHO_F * 10.0 * D / MU
    assert re == pytest.approx(33.8398, rel=1e-5)
    f = drag_rate("schiller-naumann", 10.0, D, RHO_P, RHO_F, MU) * stokes_relaxation_time(
        D, RHO_P, MU)
    assert f == pytest.approx(2.6858, rel=1e-4)


def test_wen_yu_hand_value():
    # eps 0.8, Re 10: Re_eps = 8, 8^0.687 = 4.173, f_SN = 1.626; 0.8^-2.65 = 1.8064
    assert float(wen_yu_correction(10.0, 0.8)) == pytest.approx(2.9370, rel=1e-4)


def test_wen_yu_from_gidaspow_beta():
    """The rate equals beta V_p / (eps_s m) with Gidaspow's beta (an independent route)."""
    eps, w = 0.7, 4.0
    re_eps = eps * RHO_F * w * D / MU
    cd = 24 / re_eps * (1 + 0.15 * re_eps**0.687)
    beta = 0.75 * cd * (1 - eps) * eps * RHO_F * w / D * eps**-2.65
    rate_expected = beta / ((1 - eps) * RHO_P)  # per particle: beta V_p / eps_s, over m
    assert drag_rate("wen-yu", w, D, RHO_P, RHO_F, MU, eps) == pytest.approx(rate_expected,
                                                                              rel=1e-12)


def test_tenneti_hand_value():
    # phi 0.2, Re 10, Re_m = 8: F_isol/eps^3 = 1.626/0.512 = 3.176; 5.81*0.2/0.512 = 2.2695;
    # 0.48*0.2^(1/3)/0.8^4 = 0.6853; 0.008*8*(0.95 + 0.61*0.008/0.64) = 0.0613; F = 6.1917
    assert float(tenneti_correction(10.0, 0.8)) == pytest.approx(0.8 * 6.1917, rel=1e-4)


def test_tenneti_force_normalisation():
    """f_drag = 3 pi mu d eps_f F w per particle (Tenneti's normalisation)."""
    eps, w = 0.6, 2.0
    re = RHO_F * w * D / MU
    big_f = float(tenneti_correction(re, eps)) / eps
    m = RHO_P * math.pi * D**3 / 6
    force = m * drag_rate("tenneti", w, D, RHO_P, RHO_F, MU, eps) * w
    assert force == pytest.approx(3 * math.pi * MU * D * eps * big_f * w, rel=1e-12)


@pytest.mark.parametrize("law", ["stokes", "schiller-naumann", "wen-yu", "tenneti"])
def test_stokes_limit(law):
    """eps_f -> 1 and Re -> 0: every law tends to Stokes drag, f -> 1."""
    tau = float(stokes_relaxation_time(D, RHO_P, MU))
    for w in (1e-4, 1e-7):
        f = float(drag_rate(law, w, D, RHO_P, RHO_F, MU, 1.0)) * tau
        re = RHO_F * w * D / MU
        assert abs(f - 1.0) <= 0.16 * re**0.687 * (1 + 1e-9)


def test_volume_fraction_limit_at_vanishing_reynolds():
    """eps_f -> 1 at Re -> 0: Wen-Yu approaches 1 like 2.65 phi, Tenneti like its
    0.48 phi^(1/3) term (the slowest); Stokes and Schiller-Naumann do not depend on eps_f."""
    tau = float(stokes_relaxation_time(D, RHO_P, MU))
    for phi in (1e-3, 1e-6, 1e-9):
        f = {law: float(drag_rate(law, 0.0, D, RHO_P, RHO_F, MU, 1.0 - phi)) * tau
             for law in DRAG_LAWS}
        assert f["stokes"] == pytest.approx(1.0, abs=1e-12)
        assert f["schiller-naumann"] == pytest.approx(1.0, abs=1e-12)
        assert (f["wen-yu"] - 1.0) / phi == pytest.approx(2.65, rel=0.01)
        # eps F = eps^-2 + 5.81 phi eps^-2 + 0.48 phi^(1/3) eps^-3 + ...: 1 + 7.81 phi + ...
        tenneti = (f["tenneti"] - 1.0 - 7.81 * phi) / phi ** (1 / 3)
        assert tenneti == pytest.approx(0.48, rel=0.01)


@pytest.mark.parametrize("law", ["wen-yu", "tenneti"])
def test_dilute_limit_is_schiller_naumann(law):
    w = np.array([0.1, 5.0, 50.0, 800.0])  # Re up to above 1000
    sn = drag_rate("schiller-naumann", w, D, RHO_P, RHO_F, MU)
    assert np.allclose(drag_rate(law, w, D, RHO_P, RHO_F, MU, 1.0), sn, rtol=1e-14)


def test_dense_drag_grows_as_the_gas_fraction_falls():
    eps = np.array([1.0, 0.9, 0.7, 0.5])
    for law in ("wen-yu", "tenneti"):
        r = drag_rate(law, 1.0, D, RHO_P, RHO_F, MU, eps)
        assert np.all(np.diff(r) > 0)


def test_default_volume_fraction_keeps_the_old_call():
    a = drag_rate("schiller-naumann", np.array([1.0, 20.0]), D, RHO_P, RHO_F, MU)
    b = drag_rate("schiller-naumann", np.array([1.0, 20.0]), D, RHO_P, RHO_F, MU, 1.0)
    assert np.array_equal(a, b)
    assert DRAG_LAWS["stokes"](np.array([3.0, 4.0])).shape == (2,)


@pytest.mark.parametrize("eps", [0.0, -0.1, 1.2, float("nan")])
def test_bad_volume_fraction(eps):
    with pytest.raises(InputError, match="eps_f"):
        drag_rate("tenneti", 1.0, D, RHO_P, RHO_F, MU, eps)


# -- the scalar path (one particle at a time, as the single-impact integrators call it) -------

def _random_cases(law: str, n: int = 400):
    rng = np.random.default_rng(sorted(DRAG_LAWS).index(law))
    slip = rng.uniform(0.0, 400.0, n)  # Re_p up to ~5000 at 200 um: both regimes
    diameter = rng.uniform(1e-6, 2e-4, n)
    density = rng.uniform(1000.0, 8000.0, n)
    eps = np.where(rng.random(n) < 0.3, 1.0, rng.uniform(0.3, 1.0, n))
    return slip, diameter, density, eps


@pytest.mark.parametrize("law", sorted(DRAG_LAWS))
@pytest.mark.parametrize("with_eps", [False, True])
def test_scalar_path_equals_array_path_bit_for_bit(law, with_eps):
    slip, diameter, density, eps = _random_cases(law)
    re = RHO_F * slip * diameter / MU
    assert re.max() > 1000.0 and re.min() < 1000.0
    extra = (eps,) if with_eps else ()
    rates = drag_rate(law, slip, diameter, density, RHO_F, MU, *extra)
    for i in range(slip.size):
        args = (float(slip[i]), float(diameter[i]), float(density[i]), RHO_F, MU)
        one = drag_rate(law, *args, *((float(eps[i]),) if with_eps else ()))
        assert type(one) is float
        assert one == rates[i], (law, i)  # the same bits, not merely close
        # a 0-d array takes the general path: the same again
        assert one == float(drag_rate(law, *(np.asarray(a) for a in args[:3]), RHO_F, MU,
                                      *((np.asarray(eps[i]),) if with_eps else ())))


def test_scalar_path_builds_no_broadcast(monkeypatch):
    """Floats in, float out, without np.broadcast_to / np.broadcast_shapes (each cost ~25 us,
    ~10^5 calls per validation table)."""
    def refuse(*_args, **_kwargs):
        raise AssertionError("broadcast on the scalar path")

    monkeypatch.setattr(np, "broadcast_to", refuse)
    monkeypatch.setattr(np, "broadcast_shapes", refuse)
    for law in DRAG_LAWS:
        assert drag_rate(law, 3.0, D, RHO_P, RHO_F, MU) > 0.0
        assert drag_rate(law, 3.0, D, RHO_P, RHO_F, MU, 0.8) > 0.0


def test_scalar_eps_keeps_the_array_shape():
    re = np.array([[1.0, 2.0], [3.0, 2000.0]])
    for law, fn in DRAG_LAWS.items():
        assert fn(re, 0.9 if law in ("wen-yu", "tenneti") else 1.0).shape == (2, 2)
    assert DRAG_LAWS["schiller-naumann"](re, np.ones((3, 1, 1))).shape == (3, 2, 2)


@pytest.mark.parametrize("law", ["wen-yu", "tenneti"])
@pytest.mark.parametrize("eps", [0.0, -0.1, 1.2, float("nan"), float("inf")])
def test_scalar_path_refuses_bad_volume_fraction(law, eps):
    with pytest.raises(InputError, match="eps_f"):
        drag_rate(law, 1.0, D, RHO_P, RHO_F, MU, eps)


def test_scalar_path_names_an_unknown_law():
    with pytest.raises(InputError, match="drag_law"):
        drag_rate("ergun", 1.0, D, RHO_P, RHO_F, MU, 0.5)
