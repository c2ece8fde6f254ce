"""The reference cases at coarse resolution, each against its reference with a stated
tolerance (the validation suite runs them finer)."""
import numpy as np
import pytest


def test_hydrostatic_mdbc(case, run_case):
    """Still tank, H/dp = 20, errors averaged over the last quarter of t = 0.6 s. The
    late-time averages still carry the settling oscillation, so each tolerance is set
    from the values at t_end = 0.5, 0.6 and 0.7 s (measured at 0.6 first)."""
    s, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    # mid-depth: +1.30 % (1.16 %, 0.96 % at 0.5, 0.7 s); issue 2's 2 % target kept (1.5x)
    assert abs(s["pressure_mid_rel_error"]) < 0.02
    # deepest layer: +0.024 % (-0.12 %, -0.23 %); 0.7 % = 3x the largest
    assert abs(s["pressure_bottom_rel_error"]) < 0.007
    # vertical wall force vs the fluid's weight: -0.04 % (-0.18 %, -0.29 %); 0.8 %
    assert abs(s["wall_force_rel_error"]) < 0.008
    # at rest: spurious currents 0.0146 m/s = 0.0066 sqrt(gH) (0.0176, 0.0205 m/s); 1 %
    # of sqrt(gH) = 0.022 m/s kept (1.5x)
    assert s["max_speed"] < 0.01 * np.sqrt(9.81 * 0.5)


def test_hydrostatic_dbc(case, run_case):
    """As test_hydrostatic_mdbc with DBC walls (their gap lifts the fluid)."""
    s, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "wall": "dbc"})
    # mid-depth: +1.33 % (1.83 %, 1.76 % at t_end 0.5, 0.7 s); was 5 %, now 4 % (3x)
    assert abs(s["pressure_mid_rel_error"]) < 0.04
    # wall force vs weight: +0.046 % (0.42 %, 0.36 %); was 3 %, now 1 % (2.4x the largest)
    assert abs(s["wall_force_rel_error"]) < 0.01


DAMBREAK = {"n_width": 20, "T_end": 2.7}   # 1.4k particles, 2.8k steps, ~5 s on one core


def test_dambreak_front_speed(case, run_case):
    """Martin & Moyce (1952): the front speed dZ/dT fitted over the reference points with
    T >= 1.5 and Z <= 3 (summary 'front_speed'), independent of the experiment's time
    origin. The front position itself is not asserted: the experiment's gate delays its
    early front, which a gate-free model does not have (SPH runs 12-16 % ahead at
    T ~ 1.2, as in the literature). Measured at L/dp = 20 with the case's Skillen
    shifting: +1.6 % (series a = 1.125 in) and -0.9 % (2.25 in; with Lind +2.2 % and
    -0.8 %); tolerance 5 % for both (3x). Perturbing L by 1e-9 moves them by < 0.1 %.
    Finer resolutions are chaotic in this measure (the front is the leading particle):
    at L/dp = 40 the same perturbation moves it between +2.6 and +4.7 %, and at L/dp = 80
    two Lind runs of the same physics (round-off apart) gave +5.2 % / +4.2 % and
    +5.6 % / +1.5 %, the Skillen run +5.1 % / +4.9 % (validation/report/convergence.md),
    so the asserted resolution is the coarse, reproducible one."""
    s, _ = run_case(case("dambreak_2d"), DAMBREAK)
    speed = s["front_speed"]
    assert sorted(speed) == ["a1.125in", "a2.25in"]
    for v in speed.values():
        assert abs(v["rel_error"]) < 0.05


def test_dambreak_front_speed_detects_wrong_viscosity(case, run_case):
    """The speed criterion can fail: with nu 1000x water's (1e-3 m^2/s, Re ~ 40) the front
    is measured 17 % / 22 % slow. (nu 100x is not enough: Re ~ 400 is still inertial and
    the speed changes by < 1.5 %; artificial viscosity alpha = 1, 100x, gives -37 %.) The
    old check on the front position does not tell: this wrong run's largest front error
    is 6 %, smaller than the right run's 15 %."""
    s, _ = run_case(case("dambreak_2d"), dict(DAMBREAK, nu=1e-3))
    assert all(v["rel_error"] < -0.10 for v in s["front_speed"].values())


@pytest.mark.parametrize("wall", ["mdbc", "dbc"])
def test_poiseuille(case, run_case, wall):
    """Re = 1, L/dp = 20. mDBC: Linf 1.35 % (was 5 %, now 3 %), start-up Linf 1.37 %
    (5 % -> 3 %), wall shear -0.019 % (2 % -> 0.05 %; steady, so it is the force
    balance with the body force). DBC: Linf 12.8 %, the wall gap's first-order bias
    (halves with dp, validation/report/convergence.md); 15 % kept (1.2x)."""
    s, _ = run_case(case("poiseuille_2d"), {"Re": 1.0, "n_gap": 20, "wall": wall})
    tol = 0.03 if wall == "mdbc" else 0.15
    assert s["linf_error_rel"] < tol
    if wall == "mdbc":
        assert s["startup_max_linf_rel"] < 0.03
        assert abs(s["wall_shear_rel_error"]) < 5e-4


def test_couette(case, run_case):
    """Re = 1, L/dp = 20, mDBC: Linf at t = L^2/nu 0.034 % of V0 (was 5 %, now 0.1 %),
    largest over the start-up 0.80 % (5 % -> 2 %)."""
    s, _ = run_case(case("couette_2d"), {"Re": 1.0, "n_gap": 20})
    assert s["linf_error_rel"] < 1e-3
    assert s["startup_max_linf_rel"] < 0.02


def test_poiseuille_3d_extruded(case, run_case):
    """The same plane channel in 3D (periodic x and y) against the same series, L/dp = 10:
    Linf 2.25 % (5 % kept, 2.2x), wall shear -0.011 % (2 % -> 0.03 %)."""
    s, _ = run_case(case("poiseuille_2d"), {"dim": 3, "n_gap": 10, "n_length": 10})
    assert s["linf_error_rel"] < 0.05
    assert abs(s["wall_shear_rel_error"]) < 3e-4


def test_film_nusselt(case, run_case):
    """Viscous film at Re = 1 on a 10 degree slope, h/dp = 20 (nu from the corrected
    Re formula of the case), at steady state (t_visc = 4) against the start-up series:
    surface speed +0.54 % (issue 3's 1 % target kept, 1.9x), profile Linf 0.53 % (1 %,
    1.9x), film depth -0.10 % of h_N (0.2 %, 2x). The plain Morris operator gives +1.5 %,
    Skillen shifting on top +3.8 % (the start-up's 2.5 % shortfall at the former t_visc =
    1.5 had hidden both)."""
    s, _ = run_case(case("film_2d"), {"Re": 1.0, "n_depth": 20})
    assert abs(s["surface_velocity_rel_error"]) < 0.01
    assert s["linf_error_rel"] < 0.01
    assert abs(s["film_depth"] / 0.01 - 1) < 2e-3
    assert s["startup_left"] < 1e-4          # the run ends at the steady film
