"""The renormalised laminar operator (viscosity='laminar_renormalised'): the Morris sum
scaled per particle by dim / div r is exact for quadratic fields on a lattice, which
removes the 0.8 % lattice shortfall of the plain operator in the bulk (issue 7 target:
Poiseuille and Couette within 0.5 % of u_max at L/dp = 40)."""
import pytest


def test_poiseuille_within_half_a_percent(case, run_case):
    """Re = 1, mDBC, L/dp = 40: Linf 0.26 % measured (plain Morris: 1.09 %)."""
    s, _ = run_case(case("poiseuille_2d"), {"Re": 1.0, "n_gap": 40,
                                             "viscosity": "laminar_renormalised"})
    assert s["linf_error_rel"] < 0.005
    assert s["l2_error_rel"] < 0.005          # measured 0.21 %


def test_renormalised_beats_plain_at_coarse_resolution(case, run_case):
    """L/dp = 20: Linf 0.53 % renormalised against 1.35 % plain (ratio 0.39)."""
    sets = {"Re": 1.0, "n_gap": 20}
    r, _ = run_case(case("poiseuille_2d"), dict(sets, viscosity="laminar_renormalised"))
    p, _ = run_case(case("poiseuille_2d"), dict(sets, viscosity="laminar"))
    assert r["linf_error_rel"] < 0.008
    assert r["linf_error_rel"] < 0.5 * p["linf_error_rel"]


def test_couette_unchanged(case, run_case):
    """A linear profile has no Laplacian to correct: Couette stays at 0.036 % (L/dp 40)."""
    s, _ = run_case(case("couette_2d"), {"Re": 1.0, "n_gap": 40,
                                          "viscosity": "laminar_renormalised"})
    assert s["linf_error_rel"] < 0.001


@pytest.mark.long
def test_poiseuille_re100_with_time_consistent_shifting(case, run_case):
    """Re = 100, L/dp = 20 was 7.4 % off and asymmetric without shifting: the particles
    disorder in the shear (no diffusion 18 %, Lind shifting 2.2 %, Skillen 1.5 %). With
    Skillen shifting and the renormalised operator: 0.52 % measured."""
    s, _ = run_case(case("poiseuille_2d"), {"Re": 100.0, "n_gap": 20, "shifting": "skillen",
                                             "viscosity": "laminar_renormalised"})
    assert s["linf_error_rel"] < 0.01
