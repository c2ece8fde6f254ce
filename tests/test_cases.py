"""The reference cases at coarse resolution, each against its reference with a stated
tolerance (the validation suite runs them finer)."""
import numpy as np
import pytest


def test_hydrostatic_mdbc(case, run_case):
    s, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    assert abs(s["pressure_mid_rel_error"]) < 0.02        # issue 2: 2 % at mid-depth
    assert abs(s["pressure_bottom_rel_error"]) < 0.02
    assert abs(s["wall_force_rel_error"]) < 0.01          # weight of the fluid, 1 %
    assert s["max_speed"] < 0.01 * np.sqrt(9.81 * 0.5)   # at rest: spurious currents tiny


def test_hydrostatic_dbc(case, run_case):
    s, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "wall": "dbc"})
    assert abs(s["pressure_mid_rel_error"]) < 0.05        # DBC: the 1.5 h gap lifts the fluid
    assert abs(s["wall_force_rel_error"]) < 0.03


def test_dambreak_front(case, run_case):
    """Martin & Moyce (1952), Z <= 3. The experiment's early front is delayed by the gate
    opening, which a gate-free model does not have: SPH runs 12-16 % ahead at T ~ 1.2
    (as reported in the literature), and the gap closes with time. Asserted: every point
    within 20 %, points with T >= 2 within 10 %, and the front speed dZ/dT from T = 1.5
    (independent of the time origin) within 10 % for both column widths."""
    s, _ = run_case(case("dambreak_2d"), {"n_width": 20, "T_end": 2.7})
    errs = s["front_errors"]
    assert len(errs) >= 6
    assert max(abs(e["rel_error"]) for e in errs) < 0.20
    late = [abs(e["rel_error"]) for e in errs if e["T"] >= 2.0]
    assert late and max(late) < 0.10
    assert len(s["front_speed"]) == 2
    for v in s["front_speed"].values():
        assert abs(v["rel_error"]) < 0.10


@pytest.mark.parametrize("wall", ["mdbc", "dbc"])
def test_poiseuille(case, run_case, wall):
    s, _ = run_case(case("poiseuille_2d"), {"Re": 1.0, "n_gap": 20, "wall": wall})
    tol = 0.05 if wall == "mdbc" else 0.15   # DBC: wall gap, known to need finer dp
    assert s["linf_error_rel"] < tol
    if wall == "mdbc":
        assert s["startup_max_linf_rel"] < 0.05
        assert abs(s["wall_shear_rel_error"]) < 0.02


def test_couette(case, run_case):
    s, _ = run_case(case("couette_2d"), {"Re": 1.0, "n_gap": 20})
    assert s["linf_error_rel"] < 0.05
    assert s["startup_max_linf_rel"] < 0.05


def test_poiseuille_3d_extruded(case, run_case):
    """The same plane channel in 3D (periodic x and y) against the same series."""
    s, _ = run_case(case("poiseuille_2d"), {"dim": 3, "n_gap": 10, "n_length": 10})
    assert s["linf_error_rel"] < 0.05
    assert abs(s["wall_shear_rel_error"]) < 0.02


def test_film_nusselt(case, run_case):
    """Viscous film at Re = 1 on a 10 degree slope (issue 3 targets: surface speed 1 %,
    profile 2 %)."""
    s, _ = run_case(case("film_2d"), {"Re": 1.0, "n_depth": 20})
    assert abs(s["surface_velocity_rel_error"]) < 0.01
    assert s["linf_error_rel"] < 0.02
    assert abs(s["film_depth"] / 0.01 - 1) < 0.01
