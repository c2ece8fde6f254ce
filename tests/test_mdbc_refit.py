"""mdbc_refit = 'step' (the default: the mDBC fit once per step, extrapolated over the
corrector's half step at the rate between a particle's last two fits) against 'stage' (the
fit at both symplectic evaluations): the same physics to well below the discretisation
error, on a wall set in motion, a splashing free surface and a grain spinning in shear.
Measured differences after 300 / 200 / 300 steps: 1.7e-6 of V0 (Couette start-up),
4.4e-6 of rho0 in any density (dam break), 2.7e-6 of the disk's spin. Without the
extrapolation (the predictor's fit kept as it is, DualSPHysics's MdbcCorrector = 0) the
free-slip plug of test_conservation.py fell 1.3 % behind F t. Tolerances: ~3x those."""
import os

import numpy as np
import pytest

from sphdem.build import build
from sphdem.case import apply_overrides, load_case
from sphdem.stepper import Stepper

CASES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "cases")


def _run(case, sets, steps, refit):
    module = load_case(os.path.join(CASES, f"{case}.py"))
    scene = module.build(apply_overrides(module.PARAMS, sets))
    scene.mdbc_refit = refit
    params, state, _ = build(scene)
    stepper = Stepper(params, state)
    for _ in range(steps):
        stepper.step()
    return stepper


def _both(case, sets, steps):
    once, every = (_run(case, sets, steps, r) for r in ("step", "stage"))
    assert once.force_evaluations == every.force_evaluations == 2 * steps
    return once.state, every.state


def test_couette_start_up_same_with_one_fit_per_step():
    a, b = _both("couette_2d", {"n_gap": 12}, 300)
    fluid = a.by_pid("kind") == 0
    v0 = np.abs(b.by_pid("vel")[fluid]).max()
    assert np.abs(a.by_pid("vel")[fluid] - b.by_pid("vel")[fluid]).max() < 5e-6 * v0


def test_dambreak_density_same_with_one_fit_per_step():
    a, b = _both("dambreak_2d", {"n_width": 12}, 200)
    assert np.abs(a.by_pid("rho") - b.by_pid("rho")).max() < 1.2e-5 * 1000.0


def test_spinning_disk_same_with_one_fit_per_step():
    a, b = _both("disk_in_shear_2d", {"n_radius": 5}, 300)
    wa, wb = a.bodies["omega"][-1, 1], b.bodies["omega"][-1, 1]
    assert wb != 0.0
    assert wa == pytest.approx(wb, rel=8e-6)


def test_restart_from_the_first_frame_is_bit_for_bit():
    """A run's checkpoint of frame 0 already holds the fit at t = 0 (Simulation.run fits
    before writing it); continuing from it must take the same path as the uninterrupted
    run, whose step-1 corrector refits (no fit before t = 0, so no rate yet)."""
    module = load_case(os.path.join(CASES, "couette_2d.py"))
    params, state, _ = build(module.build(apply_overrides(module.PARAMS, {"n_gap": 10})))
    full = Stepper(params, state)
    full.sort()
    full.rates(0.0)                              # as Simulation.run, before frame 0
    frame0 = state.copy()
    for _ in range(20):
        full.step()
    resumed = Stepper(params, frame0)
    resumed.state_replaced()
    resumed.sort()
    resumed.rates(0.0)
    for _ in range(20):
        resumed.step()
    assert resumed.state.time == full.state.time
    for name in ("pos", "vel", "rho"):
        assert np.array_equal(resumed.state.by_pid(name), full.state.by_pid(name)), name


def resumed_warnings(scene, out, first, second):
    """Runs scene(first, t_end=0.01) into `out`, resumes it under `first` to 0.02, then
    under `second` to 0.03; returns the two resumed runs' summary warnings."""
    from sphdem.run import Simulation
    Simulation(scene(first, 0.01), out=out, progress=False).run()
    warnings = []
    for setting, t_end in ((first, 0.02), (second, 0.03)):
        sim = Simulation(scene(setting, t_end), out=out, progress=False)
        sim.run(restart=out)
        warnings.append(sim.summary["warnings"])
    return warnings


def test_resuming_under_the_other_scheme_is_reported(tmp_path):
    """A checkpoint records its mdbc_refit; a run resumed from it under the other one says
    so in its summary's warnings (the schemes agree, but the run is not the one it began)."""
    module = load_case(os.path.join(CASES, "couette_2d.py"))

    def scene(refit, t_end):
        s = module.build(apply_overrides(module.PARAMS, {"n_gap": 10}))
        s.mdbc_refit, s.t_end, s.output_interval = refit, t_end, 0.01
        return s
    same, other = resumed_warnings(scene, str(tmp_path / "run"), "stage", "step")
    assert not [w for w in same if "mdbc_refit" in w]
    assert [w for w in other if "mdbc_refit='step'" in w]
