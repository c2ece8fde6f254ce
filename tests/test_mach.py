"""Mach as a warning, not a stop: a jet of a few fast particles (a splash at impact) is
reported and the run goes on; a Mach excess in more than MACH_STOP_FRACTION of the fluid
for MACH_STOP_STEPS consecutive steps stops it with reason 'mach'."""
import numpy as np
import pytest

from sphdem import Box, Fluid, Scene, Tank
from sphdem.kinds import FLUID
from sphdem.run import Simulation
from sphdem.stepper import MACH_STOP_FRACTION, MACH_STOP_STEPS, MACH_WARN, SimulationUnstable


def _tank(c0=2.0):
    s = Scene(dim=2, dp=0.01, gravity=(0, 0, -9.81), fluid=Fluid(rho0=1000.0, nu=1e-6, c0=c0))
    s.add_fluid(Box((0, 0, 0), (0.2, 0, 0.02)))
    s.add_wall(Tank((0, 0, 0), (0.2, 0, 0.1)), name="tank")
    s.velocity_scale = 0.1
    s.t_end, s.output_interval = 0.02, 0.01
    return s


def _kick(sim, fraction, speed):
    """Give the first `fraction` of the fluid (by particle id) a horizontal speed."""
    a = sim.stepper.state.arrays
    fluid = np.nonzero(a["kind"] == FLUID)[0]
    n = max(1, int(round(fraction * fluid.size)))
    chosen = fluid[np.argsort(a["pid"][fluid])[:n]]
    a["vel"][chosen, 0] = speed
    return n


def test_a_few_fast_particles_are_a_warning():
    sim = Simulation(_tank(), progress=False)
    n = _kick(sim, 0.02, 0.6 * 2.0)          # 2 % of the fluid at Mach 0.6
    s = sim.run()
    assert s["status"] == "completed"
    assert s["mach"]["steps_over"] > MACH_STOP_STEPS    # sustained, but a small fraction
    assert 0 < s["mach"]["max_particles_over"] <= n
    assert s["mach"]["max_mach"] > MACH_WARN
    assert any("0.25 c0" in w for w in s["warnings"])


def test_a_sustained_bulk_excess_stops():
    sim = Simulation(_tank(), progress=False)
    _kick(sim, 0.5, 0.6 * 2.0)               # half of the fluid at Mach 0.6
    with pytest.raises(SimulationUnstable, match="weak compressibility") as info:
        sim.run()
    d = info.value.diagnosis
    assert d["reason"] == "mach"
    assert d["n_particles"] > MACH_STOP_FRACTION * 40
    assert d["step"] >= MACH_STOP_STEPS


def test_dambreak_through_the_impact(case, run_case):
    """L/dp = 30 to T = 6 (t = 0.32 s), past the far-wall impact and its run-up jet: the
    code before issue 7 stopped this run at t = 0.303 s (a jet particle thrown out of the
    automatic domain; at L/dp = 100 it stopped on one particle above 0.25 c0). It must
    complete, with the front speed of Martin & Moyce (T >= 1.5) within 5 %."""
    s, _ = run_case(case("dambreak_2d"), {"n_width": 30, "T_end": 6.0, "frames": 2})
    assert s["status"] == "completed" and s["t_end"] > 0.32
    for series in s["front_speed"].values():
        assert abs(series["rel_error"]) < 0.05
