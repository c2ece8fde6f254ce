"""Walls whose surface slides while their particles stay in place (conveyor belt, lid),
against walls that move; a moving wall that leaves the domain stops the run."""
import numpy as np
import pytest

from sphdem import Box, Fluid, Plane, Scene, Tank
from sphdem.case import apply_overrides
from sphdem.kinds import FLUID
from sphdem.run import Simulation
from sphdem.stepper import SimulationUnstable


def test_couette_belt_matches_series_and_holds_its_place(case, run_case):
    """Couette driven by a belt: the start-up series as with the translating wall
    (measured at n_gap 20: Linf 0.035 % belt, 0.034 % moving; start-up max 0.80 %), and
    the belt's particles end exactly where they started."""
    sets = {"Re": 1.0, "n_gap": 20, "top": "belt"}
    s, sim = run_case(case("couette_2d"), sets)
    assert s["status"] == "completed"
    assert s["linf_error_rel"] < 0.001
    assert s["startup_max_linf_rel"] < 0.02
    st = sim.stepper.state
    walls = st.by_pid("kind") != FLUID
    module = case("couette_2d")
    start = Simulation(module.build(apply_overrides(module.PARAMS, sets)), progress=False)
    np.testing.assert_array_equal(st.by_pid("pos")[walls],
                                  start.stepper.state.by_pid("pos")[walls])
    # the moving wall gives the same flow: the fluid sees the same surface velocity
    m, _ = run_case(case("couette_2d"), dict(sets, top="moving"))
    assert abs(s["linf_error_rel"] - m["linf_error_rel"]) < 1e-4     # 7e-6 apart


def _cavity(lid, t_end=2.0):
    s = Scene(dim=2, dp=0.005, gravity=(0, 0, 0), fluid=Fluid(rho0=1000.0, nu=1e-3))
    s.add_fluid(Box((0, 0, 0), (0.1, 0, 0.1)))
    s.add_wall(Tank((0, 0, 0), (0.1, 0, 0.1)), name="cavity")
    s.add_wall(Plane((0, 0, 0.1), (0, 0, -1), (0, 0, 0.1), (0.1, 0, 0.1)), name="lid", **lid)
    s.t_end, s.output_interval = t_end, 1.0
    return s


def test_cavity_lid_slides_in_place():
    """Lid-driven cavity at Re = 1 with a sliding lid: completes, the lid stays, the fluid
    under the lid follows it and the flow returns along the bottom."""
    sim = Simulation(_cavity({"surface_velocity": (0.01, 0, 0)}), progress=False)
    lid = sim.stepper.state.arrays["wall_id"] == 1
    before = sim.stepper.state.by_pid("pos")[sim.stepper.state.by_pid("wall_id") == 1]
    sim.run()
    st = sim.stepper.state
    np.testing.assert_array_equal(st.by_pid("pos")[st.by_pid("wall_id") == 1], before)
    assert lid.sum() > 0
    pos, vel = st.arrays["pos"], st.arrays["vel"]
    fluid = st.arrays["kind"] == FLUID
    top = fluid & (pos[:, 1] > 0.09)
    bottom = fluid & (pos[:, 1] < 0.03) & (np.abs(pos[:, 0] - 0.05) < 0.03)
    assert vel[top, 0].mean() > 0.3 * 0.01       # dragged along by the lid
    assert vel[bottom, 0].mean() < 0.0           # the return flow of the vortex


def test_moving_lid_leaving_domain_stops():
    """The same lid given a velocity translates, leaves the domain and is stopped with a
    diagnosis that points to surface_velocity."""
    with pytest.raises(SimulationUnstable, match="surface_velocity") as info:
        Simulation(_cavity({"velocity": (0.01, 0, 0)}, t_end=5.0), progress=False).run()
    d = info.value.diagnosis
    assert d["reason"] == "wall_left_domain" and d["n_particles"] > 0
    assert 1.0 < d["time"] < 5.0
