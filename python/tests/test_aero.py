"""The tau models (eq. 8, 9) and the aerodynamic block (eq. 10, 12)."""

import numpy as np
import pytest

import arslrm_rs as ar

R = 0.19
K1 = 6.924
K2 = 0.03782  # m


def ref_ground(z, r):
    return 1.0 / (1.0 - (r / (4.0 * z)) ** 2)


def ref_ceiling(z, r, k1=K1, k2=K2):
    return 1.0 / (1.0 - (1.0 / k1) * (r / (z + k2)) ** 2)


def test_model_notes_values():
    assert round(ar.tau_ceiling(R, R), 3) == 1.112
    assert round(ar.tau_ceiling(R / 2, R), 3) == 1.420
    assert round(ar.tau_ground(R, R), 3) == 1.067
    assert ar.tau_ground(R / 2, R) == pytest.approx(4.0 / 3.0, rel=1e-12)


def test_tau_against_independent_formulas():
    rng = np.random.default_rng(7)
    for _ in range(200):
        r = rng.uniform(0.05, 0.5)
        z = rng.uniform(r / 4 * 1.01, 5.0)
        assert ar.tau_ground(z, r) == pytest.approx(ref_ground(z, r), rel=1e-9)
        k1 = rng.uniform(2.0, 10.0)
        k2 = rng.uniform(0.0, 0.1)
        zc = max(r / np.sqrt(k1) - k2, 0.0)
        z = rng.uniform(zc + 1e-3, 5.0)
        assert ar.tau_ceiling(z, r, k1=k1, k2=k2) == pytest.approx(ref_ceiling(z, r, k1, k2), rel=1e-9)


def test_far_from_surfaces_tau_is_one():
    assert ar.tau_ground(100.0, R) == pytest.approx(1.0, abs=1e-6)
    assert ar.tau_ceiling(100.0, R) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("z", [R / 4, 0.9 * R / 4, 1e-4])
def test_ground_singular_band_is_non_flyable(z):
    with pytest.raises(ValueError, match="non-flyable"):
        ar.tau_ground(z, R)


def test_ceiling_singular_band_is_non_flyable():
    zc = R / np.sqrt(K1) - K2
    assert ar.tau_ceiling(zc * 1.001, R) > 100.0
    with pytest.raises(ValueError, match="non-flyable"):
        ar.tau_ceiling(zc * 0.999, R)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: ar.tau_ground(0.0, R), "z"),
        (lambda: ar.tau_ground(-1.0, R), "z"),
        (lambda: ar.tau_ground(1.0, 0.0), "r"),
        (lambda: ar.tau_ground(float("nan"), R), "z"),
        (lambda: ar.tau_ground(1.0, float("inf")), "r"),
        (lambda: ar.tau_ceiling(0.0, R), "z"),
        (lambda: ar.tau_ceiling(1.0, -R), "r"),
        (lambda: ar.tau_ceiling(1.0, R, k1=0.0), "k1"),
        (lambda: ar.tau_ceiling(1.0, R, k2=-0.1), "k2"),
        (lambda: ar.tau_ceiling(1.0, R, k2=float("nan")), "k2"),
    ],
)
def test_invalid_tau_arguments(call, name):
    with pytest.raises(ValueError, match=rf"^{name} "):
        call()


def test_aero_split_and_apply_follow_eq10_and_eq12():
    rng = np.random.default_rng(3)
    for _ in range(100):
        f3, t2 = rng.uniform(0, 80), rng.uniform(-6, 6)
        tl, tr = rng.uniform(1, 1.5), rng.uniform(1, 1.5)
        d1 = rng.uniform(0.1, 1.0)
        fl, fr = ar.aero_split(f3, t2, d1)
        assert fl == pytest.approx(f3 / 2 + t2 / (2 * d1))
        assert fr == pytest.approx(f3 / 2 - t2 / (2 * d1))
        assert fl + fr == pytest.approx(f3) and d1 * (fl - fr) == pytest.approx(t2)
        g3, g2 = ar.aero_apply(f3, t2, tl, tr, d1)
        assert g3 == pytest.approx(tl * fl + tr * fr, rel=1e-12)
        assert g2 == pytest.approx(d1 * (tl * fl - tr * fr), rel=1e-12, abs=1e-12)
    # Unit tau is the identity; uniform tau scales both.
    assert ar.aero_apply(52.5, 1.0, 1.0, 1.0, 0.41) == pytest.approx((52.5, 1.0))
    assert ar.aero_apply(50.0, 2.0, 1.1, 1.1, 0.41) == pytest.approx((55.0, 2.2))
    # More thrust on the left pitches towards +x.
    assert ar.aero_apply(52.5, 0.0, 1.2, 1.0, 0.41)[1] > 0


def test_aero_block_rejects_bad_numbers():
    with pytest.raises(ValueError, match="d1"):
        ar.aero_split(50.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="tau_l"):
        ar.aero_apply(50.0, 0.0, float("nan"), 1.0, 0.41)
    with pytest.raises(ValueError, match="f3"):
        ar.aero_split(float("inf"), 0.0, 0.41)
