"""Where methods fail, measured: each test asserts the failure signature and that the
remedy removes it (METHOD.md section 11). The low-Re blow-up without dt3 is in
test_unstable.py."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphdem.stepper import SimulationUnstable


def test_dbc_near_wall_error(case, run_case):
    """Same dp (L/dp = 20, Re = 1): DBC's wall gap spoils the near-wall velocity (12 %),
    mDBC no-slip does not (0.5 %)."""
    dbc, _ = run_case(case("poiseuille_2d"), {"n_gap": 20, "wall": "dbc"})
    mdbc, _ = run_case(case("poiseuille_2d"), {"n_gap": 20, "wall": "mdbc"})
    assert dbc["near_wall_error_rel"] > 0.05
    assert mdbc["near_wall_error_rel"] < 0.01
    assert dbc["linf_error_rel"] > 5 * mdbc["linf_error_rel"]


def test_no_density_diffusion_pressure_noise(case, run_case):
    """Still tank: without density diffusion the particle pressures scatter about the
    hydrostatic line by ~16 % of rho0 g H; Fourtakas diffusion brings it under 1 %."""
    none, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "diffusion": "none"})
    ddt, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    assert none["pressure_noise"] > 0.05
    assert ddt["pressure_noise"] < 0.01
    assert none["pressure_noise"] > 20 * ddt["pressure_noise"]


def test_c0_too_low_density_error(case, run_case):
    """c0 = 8 m/s passes the Mach check for a declared U = 0.5 m/s but not the body-force
    criterion c0^2 >= g H / delta (22 m/s): the density departs by more than 1 % (the
    fluid is 8 % compressed at the bottom). The automatic c0 keeps it under 1 %."""
    low, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "c0": 8.0, "U": 0.5})
    auto, _ = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    assert low["density_error_max"] > 0.01
    assert auto["density_error_max"] < 0.01
    assert auto["build"]["c0"] >= np.sqrt(9.81 * 0.5 / 0.01)


def _disorder(sim):
    """Coefficient of variation of the nearest-neighbour distance of the fluid: 0 on a
    lattice; clumps (pairs closing in, the tensile instability) and voids both raise it."""
    a = sim.stepper.state.arrays
    pos = a["pos"][a["kind"] == 0]
    d = cKDTree(pos).query(pos, k=2)[0][:, 1]
    return d.std() / d.mean()


def test_no_shifting_disorder(case, run_case):
    """Dam break after the wall impact (T = 4.5): without shifting the particle
    arrangement is markedly less uniform (measured 0.28 vs 0.21)."""
    sets = {"n_width": 20, "T_end": 4.5}
    _, none = run_case(case("dambreak_2d"), dict(sets, shifting="none"))
    _, lind = run_case(case("dambreak_2d"), dict(sets, shifting="lind"))
    assert _disorder(none) > 1.2 * _disorder(lind)


def test_too_few_wall_layers_leak(case, run_case):
    """One wall layer does not cover the kernel support (2h = 2.8 dp): fluid leaks
    through the bed and is stopped as 'left the domain'. The default layers hold it."""
    with pytest.raises(SimulationUnstable, match="left the domain"):
        run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6, "wall_layers": 1})
    s, sim = run_case(case("hydrostatic_2d"), {"n_depth": 20, "t_end": 0.6})
    a = sim.stepper.state.arrays
    assert (a["pos"][a["kind"] == 0][:, 1] < 0).sum() == 0
    assert s["build"]["wall_layers"]["tank"] == 3
