"""Particle shifting: the Skillen et al. (2013) form moves a particle by -A h |u| dt grad C
(time-consistent: the shift per unit time follows the flow speed, not c0/h as the Lind et
al. (2012) form -A h^2/2 grad C does), with the same cap and free-surface treatment."""
import numpy as np
import pytest

from sphdem import integrate as ig


def _shift(kind, dt, speed, gradc, divr, a=2.0, h=0.014, cap=1e9):
    pos = np.zeros((3, 2))
    vel = np.tile([speed * 0.6, speed * 0.8], (3, 1))
    bounds = np.array([0, 3])
    if kind == "skillen":
        ig.apply_shifting_velocity(pos, vel, gradc, divr, a * h * dt, 1.5, cap, bounds)
    else:
        ig.apply_shifting(pos, gradc, divr, 0.5 * a * h * h, 1.5, cap, bounds)
    return pos


def test_skillen_displacement_formula_and_time_consistency():
    gradc = np.array([[3.0, -4.0], [10.0, 0.0], [1.0, 1.0]])
    divr = np.array([2.0, 2.0, 1.0])           # the third particle is on the free surface
    dt, speed, a, h = 1e-4, 1.7, 2.0, 0.014
    got = _shift("skillen", dt, speed, gradc, divr, a, h)
    expected = -a * h * speed * dt * gradc
    expected[2] = 0.0                            # surface particles are not shifted
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0)
    # halving dt (doubling c0) halves the Skillen shift per step: the same shift per unit
    # time; the Lind shift per step does not change, so its shift per unit time doubles
    half = _shift("skillen", dt / 2, speed, gradc, divr, a, h)
    np.testing.assert_allclose(half, 0.5 * got, rtol=1e-14)
    lind1 = _shift("lind", dt, speed, gradc, divr, 0.5, h)
    lind2 = _shift("lind", dt / 2, speed, gradc, divr, 0.5, h)
    np.testing.assert_array_equal(lind1, lind2)


def test_skillen_cap():
    gradc = np.array([[1e6, -1e6], [0.0, 0.0], [0.0, 0.0]])
    got = _shift("skillen", 1e-3, 1.0, gradc, np.full(3, 2.0), cap=1e-4)
    np.testing.assert_array_equal(got[0], [-1e-4, 1e-4])


def test_dambreak_with_skillen_shifting(case, run_case):
    """The dam break with Skillen shifting follows the front speed of Martin & Moyce for
    T >= 1.5 as Lind does (measured at n_width 20: Skillen +1.7 % / -0.8 % against the
    1.125 in / 2.25 in series, Lind +2.2 % / -0.8 %; the two speeds differ by 0.5 %)."""
    sets = {"n_width": 20}
    sk, _ = run_case(case("dambreak_2d"), dict(sets, shifting="skillen"))
    li, _ = run_case(case("dambreak_2d"), dict(sets, shifting="lind"))
    assert sk["status"] == li["status"] == "completed"
    for series in sk["front_speed"]:
        assert abs(sk["front_speed"][series]["rel_error"]) < 0.05
        assert sk["front_speed"][series]["sim"] == pytest.approx(
            li["front_speed"][series]["sim"], rel=0.015)
