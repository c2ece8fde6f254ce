"""Where methods fail, measured: each test asserts the failure signature and that the
remedy removes it (METHOD.md section 11). The low-Re blow-up without dt3 is in
test_unstable.py."""
import numpy as np
import pytest

from sphdem.measures import bulk_spacing
from sphdem.stepper import SimulationUnstable


def test_dbc_near_wall_error(case, run_case):
    """Same dp (L/dp = 20, Re = 1): DBC's wall gap spoils the near-wall velocity
    (measured 12.0 % of u_max; asserted > 6 %, half of it), mDBC no-slip does not (0.47 %;
    < 1 %, 2.1x); DBC's Linf is 9.5x mDBC's (asserted > 5x). Failure signatures are
    asserted at about half their measured size, remedies at 2-3x theirs."""
    dbc, _ = run_case(case("poiseuille_2d"), {"n_gap": 20, "wall": "dbc"})
    mdbc, _ = run_case(case("poiseuille_2d"), {"n_gap": 20, "wall": "mdbc"})
    assert dbc["near_wall_error_rel"] > 0.06
    assert mdbc["near_wall_error_rel"] < 0.01
    assert dbc["linf_error_rel"] > 5 * mdbc["linf_error_rel"]


def test_no_density_diffusion_pressure_noise(case, run_case):
    """Still tank: without density diffusion the particle pressures scatter about the
    hydrostatic line by 16 % of rho0 g H at t = 0.6 s; Fourtakas diffusion brings it to
    0.23 %. The scatter is a snapshot at the end and oscillates with it (no diffusion:
    6.2 %, 29 % at t_end = 0.5, 0.7 s; with it 0.87 %, 0.65 %), so the bounds (> 5 %,
    < 1 %, ratio > 20, measured 72) hold over that range rather than at 2-3x of t = 0.6."""
    none, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "diffusion": "none"})
    ddt, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    assert none["pressure_noise"] > 0.05
    assert ddt["pressure_noise"] < 0.01
    assert none["pressure_noise"] > 20 * ddt["pressure_noise"]


def test_c0_too_low_density_error(case, run_case):
    """c0 = 8 m/s passes the Mach check for a declared U = 0.5 m/s but not the body-force
    criterion c0^2 >= g H / delta (22 m/s): the density departs by more than 1 % (the
    fluid is 8 % compressed at the bottom: measured density error 7.5 %, 6.4-6.5 % at
    t_end = 0.5, 0.7 s; asserted > 3 %). The automatic c0 keeps it at 0.48 % (< 1 %, 2.1x)."""
    low, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "c0": 8.0, "U": 0.5})
    auto, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    assert low["density_error_max"] > 0.03
    assert auto["density_error_max"] < 0.01
    assert auto["build"]["c0"] >= np.sqrt(9.81 * 0.5 / 0.01)


def _bulk_spacing(sim):
    """(coefficient of variation, median / dp) of the bulk spacing (sphdem.measures)."""
    median, cv = bulk_spacing(sim.stepper.state, sim.params.h, sim.params.dp)
    return cv, median


def test_no_shifting_disorder(case, run_case):
    """Dam break after the wall impact (T = 4.5), L/dp = 20. Without shifting the bulk
    particles pair up: median nearest-neighbour distance 0.83 dp against the lattice's
    dp (asserted < 0.9 dp) and a spacing scatter 2.4x that with Lind shifting (2.1-2.4x
    under 1e-9 perturbations of L; asserted > 1.5x); with shifting the median is
    0.98-0.99 dp (asserted within 5 % of dp, 3x). The bulk is measured because the
    whole-fluid scatter is dominated by the free surface, where Lind shifting (surface
    particles unshifted) packs the layer below the surface (5th percentile of the
    spacing 0.40 dp at T = 0.2): over the whole fluid the ratio is below 1 for most of
    the run (0.83 at T = 3) and 0.97-1.42 at T = 4.3-4.7, which the earlier 1.2x bound on
    it passed or failed by chance."""
    sets = {"n_width": 20, "T_end": 4.5}
    _, none = run_case(case("dambreak_2d"), dict(sets, shifting="none"))
    _, lind = run_case(case("dambreak_2d"), dict(sets, shifting="lind"))
    cv_none, med_none = _bulk_spacing(none)
    cv_lind, med_lind = _bulk_spacing(lind)
    assert med_none < 0.9
    assert abs(med_lind - 1.0) < 0.05
    assert cv_none > 1.5 * cv_lind


def test_too_few_wall_layers_leak(case, run_case):
    """One wall layer does not cover the kernel support (2h = 2.8 dp): fluid leaks
    through the bed and is stopped as 'left the domain'. The default layers hold it."""
    with pytest.raises(SimulationUnstable, match="left the domain"):
        run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "wall_layers": 1})
    s, sim = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    a = sim.stepper.state.arrays
    assert (a["pos"][a["kind"] == 0][:, 1] < 0).sum() == 0
    assert s["build"]["wall_layers"]["tank"] == 3
