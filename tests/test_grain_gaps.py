"""Grains with a gap under 2h to a wall or another grain (fluid/interaction.py, the
grain_pressure models): where the fluid's pressure force on a grain is lost with fluid
pairs alone ('fluid_pairs', the failure), what 'solid_pairs' gives back, and that its
solid-solid pressure pairs act and react exactly (against a brute-force sum) and change
nothing where no other solid is in reach."""
import math

import numpy as np
import pytest

from sphdem import Box, Fluid, Plane, Scene, Tank
from sphdem.bodies import shapes
from sphdem.fluid.interaction import pair_pass
from sphdem.kernels import wendland_alpha, wendland_f
from sphdem.run import Simulation
from test_grains import _tank_with_grain, fixed_disk_buoyancy

R_DP = 4          # the disk's radius in dp (tests/test_grains.py, _tank_with_grain)


@pytest.mark.slow
@pytest.mark.parametrize("gap_dp,low,high", [
    pytest.param(2.0, 0.99, 1.01, marks=pytest.mark.long),
    pytest.param(0.5, 0.2, 0.45, marks=pytest.mark.long), (0.0, -1.5, -1.0)])
def test_buoyancy_is_lost_in_a_gap_to_the_bed_under_2h(gap_dp, low, high):
    """Where the method fails: a fixed disk (R = 4 dp) at `gap_dp` above the floor of a tank
    at rest, grain_pressure = 'fluid_pairs' (the default). The fluid's upward force over
    the Archimedes force rho g A, measured: 0.994 at a gap of 2 dp, 0.82 at 1 dp, 0.33 at
    0.5 dp, -1.07 at 0.1 dp and -1.24 touching. Under ~2h the gap holds no resolved fluid,
    so the pressure that pushes the disk up from below is missing while the fluid above
    still presses down: touching, the fluid pushes it down, as if the floor's pressure were
    missing over 3.8 dp (~R) under it. A grain resting on the bed (the debris surges'
    boulders) is held there by that load and by the friction it brings."""
    dp = 0.01
    ratio = fixed_disk_buoyancy((R_DP + gap_dp) * dp, t_end=1.0, t_from=0.6)
    assert low < ratio < high


@pytest.mark.slow
@pytest.mark.parametrize("gap_dp,low,high", [
    (0.0, 0.82, 0.92), pytest.param(0.5, 0.95, 1.0, marks=pytest.mark.long)])
def test_solid_pairs_keep_the_buoyancy_in_a_gap_to_the_bed(gap_dp, low, high):
    """The same disk with grain_pressure = 'solid_pairs': the floor's particles, with their
    mDBC pressure, push on the disk's across the gap as the missing fluid would. Measured:
    0.872 of Archimedes touching (-1.24 with fluid pairs), 0.978 at 0.5 dp (0.33), 0.986
    at 1 dp (0.82), 1.0053 at 11 dp (the same as fluid pairs: no solid in reach). Touching,
    13 % is still missing: the floor and disk particles next to the contact line whose
    ghost nodes find no fluid carry no pressure. Bounds: +-5 points about the measured."""
    dp = 0.01
    ratio = fixed_disk_buoyancy((R_DP + gap_dp) * dp, t_end=1.0, t_from=0.6,
                                grain_pressure="solid_pairs")
    assert low < ratio < high


@pytest.mark.slow
def test_a_heavy_disk_settles_onto_the_floor_with_solid_pairs():
    """No cushion at rest: a free disk (R = 4 dp) of twice the fluid's density released 1 dp
    above the floor of a tank at rest, grain_pressure = 'solid_pairs', lands on the floor
    (its gap under 0.01 dp over t = 0.5-1 s; measured 1e-6 dp) and keeps its buoyancy
    there: the fluid carries 1.024 of the Archimedes force (0.973 over 1-1.5 s, 0.948
    over 1.5-2 s), the contacts the rest of its weight (with 'fluid_pairs' the fluid
    pushes it down with 1.20 times Archimedes and the contacts carry 3.2). Bounds:
    0.9-1.05 of Archimedes."""
    dp, R = 0.01, 0.04
    s = _tank_with_grain(dp, 2000.0, R + dp)
    s.grain_pressure = "solid_pairs"
    s.t_end, s.output_interval = 1.0, 0.5
    sim = Simulation(s, progress=False)
    sim.run()
    g = sim.grains.by_name()["g"]
    late = g["time"] > 0.5
    archimedes = 1000.0 * 9.81 * math.pi * R * R
    assert np.abs(g["centre"][late, 2] - R).max() < 0.01 * dp
    assert 0.9 < g["force"][late, 2].mean() / archimedes < 1.05
    weight = 2000.0 * 9.81 * math.pi * R * R
    assert (g["force"][late, 2] + g["contact_force"][late, 2]).mean() == pytest.approx(
        weight, rel=0.01)


def _three_disks(periodic):
    """A tank at rest (or a floor under a channel periodic in x) with three fixed disks
    (R = 4 dp): 'a' on the floor, 'b' beside it 0.1 dp away (across the periodic boundary
    in the channel), 'c' in mid-water 11 dp from everything."""
    dp, R, L = 0.01, 0.04, 0.4
    s = Scene(dim=2, dp=dp, fluid=Fluid(nu=1e-2))
    s.add_fluid(Box((0, 0, 0), (L, 0, 0.3)))
    if periodic:
        s.set_periodic("x", 0.0, L)
        s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (L, 0, 0)), name="floor")
        s.domain = ((0.0, 0, -0.05), (L, 0, 0.4))
        xa, xb = 0.02, 0.02 - 2 * R - 0.1 * dp + L
    else:
        s.add_wall(Tank((0, 0, 0), (L, 0, 0.6)), name="tank")
        xa, xb = 0.15, 0.15 + 2 * R + 0.1 * dp
    for name, x, z in (("a", xa, R), ("b", xb, R), ("c", 0.2, R + 0.11 + 2 * R)):
        s.add_grain(shapes.Disk(R), density=2000.0, position=(x, 0, z), name=name,
                    motion="fixed")
    s.grain_pressure = "solid_pairs"
    s.t_end, s.output_interval = 0.02, 0.02
    return s


def _brute_force_solid_pairs(stepper):
    """Per body, the force and torque of the solid-solid pressure pairs summed by plain
    numpy: every grain solid a in the fluid's reach with every solid j of another body in
    reach closer than 2h (the nearest periodic image), -m_a m_j (P_a + P_j) /
    (rho_a rho_j) F(r) r_aj on a's body, with its torque arm_a x f about the body's centre,
    and the opposite on j's where j is a wall's (a grain's j adds its own side)."""
    a = stepper.state.arrays
    p = stepper.p
    s = stepper.n_fluid + np.flatnonzero(stepper.near)
    body = a["wall_id"][s]
    rigid = stepper.state.bodies["rigid"].astype(bool)
    d = a["pos"][s][:, None, :] - a["pos"][s][None, :, :]
    for k in range(p.dim):
        if p.periodic[k]:
            length = p.domain_hi[k] - p.domain_lo[k]
            d[..., k] -= length * np.round(d[..., k] / length)
    r = np.linalg.norm(d, axis=2)
    alpha = wendland_alpha(p.h, p.dim)
    pair = (r < 2.0 * p.h) & (body[:, None] != body[None, :]) & rigid[body][:, None]
    u, v = np.nonzero(pair)
    f_of_r = np.array([wendland_f(float(x), p.h, alpha) for x in r[u, v]])
    mass, press, rho = a["mass"][s], stepper.press[s], a["rho"][s]
    scale = -mass[u] * mass[v] * (press[u] + press[v]) / (rho[u] * rho[v]) * f_of_r
    force = np.zeros((len(u), 3))
    force[:, [0, 2]] = scale[:, None] * d[u, v]
    arm = stepper.arm[s]
    out_f = np.zeros((stepper.n_bodies, 3))
    out_t = np.zeros((stepper.n_bodies, 3))
    np.add.at(out_f, body[u], force)
    np.add.at(out_t, body[u], np.cross(arm[u], force))
    wall = ~rigid[body[v]]
    np.add.at(out_f, body[v][wall], -force[wall])
    np.add.at(out_t, body[v][wall], -np.cross(arm[v][wall], force[wall]))
    return out_f, out_t


@pytest.mark.slow
@pytest.mark.parametrize("periodic", [False, True])
def test_solid_pairs_act_and_react_exactly(periodic):
    """On one state, the forces and torques with 'solid_pairs' less those with
    'fluid_pairs' are the solid-solid pressure pairs: they match the brute-force sum to
    1e-9 of the largest (across a periodic boundary too), the forces sum to zero over the
    bodies (walls and grains) to 1e-12 of it, and the disk with no other solid in reach
    gets none of them (to 1e-12: the two passes may sum its fluid pairs in another
    order)."""
    sim = Simulation(_three_disks(periodic), progress=False)
    sim.run()
    st = sim.stepper
    t = st.state.time
    st.rates(t)
    force, torque = st.state.bodies["force"].copy(), st.state.bodies["torque"].copy()
    expected_f, expected_t = _brute_force_solid_pairs(st)
    st._pair = pair_pass(st.p.variant._replace(grain_pressure="fluid_pairs"))
    st.rates(t)
    exchange = force - st.state.bodies["force"]
    exchange_t = torque - st.state.bodies["torque"]
    scale = np.abs(exchange).max()
    rows = {name: k for k, name in enumerate(st.p.body_names)}
    assert scale > 0.1 * 1000 * 9.81 * math.pi * 0.04 ** 2     # a tenth of a disk's buoyancy
    assert np.abs(exchange - expected_f).max() < 1e-9 * scale
    grains = [rows[n] for n in "abc"]
    assert np.abs(exchange_t - expected_t)[grains].max() < 1e-9 * scale * 0.04
    assert np.abs(exchange.sum(axis=0)).max() < 1e-12 * scale
    assert np.abs(exchange[rows["c"]]).max() < 1e-12 * scale
    # the disk on the floor is pushed up, its neighbour sideways away from it
    assert exchange[rows["a"], 2] > 0
    assert exchange[rows["b"], 0] * (-1 if periodic else 1) > 0


def test_grain_pressure_refuses_what_it_cannot_serve():
    """An unknown model name and a DBC grain (no mDBC fit to read the pressure from) are
    refused at build time, naming the parameter and the fix."""
    from sphdem import SceneError
    from sphdem.build import build

    def scene(model, grain_model):
        s = Scene(dim=2, dp=0.01, fluid=Fluid(nu=1e-2))
        s.add_fluid(Box((0, 0, 0), (0.4, 0, 0.3)))
        s.add_wall(Tank((0, 0, 0), (0.4, 0, 0.6)), name="tank")
        s.add_grain(shapes.Disk(0.04), density=2000.0, position=(0.2, 0, 0.15), name="g",
                    model=grain_model)
        s.grain_pressure = model
        return s

    with pytest.raises(SceneError, match="grain_pressure='solid' is not a known"):
        build(scene("solid", "mdbc"))
    with pytest.raises(SceneError, match="model='dbc': use model='mdbc'"):
        build(scene("solid_pairs", "dbc"))
    build(scene("fluid_pairs", "dbc"))      # the default serves DBC grains as before


@pytest.mark.slow
def test_resuming_under_the_other_grain_pressure_is_reported(tmp_path):
    """A checkpoint records its grain_pressure; a run resumed from it under the other model
    says so in its summary's warnings (as for mdbc_refit, tests/test_mdbc_refit.py)."""
    from test_mdbc_refit import resumed_warnings

    def scene(model, t_end):
        s = _tank_with_grain(0.01, 2000.0, 0.05)
        s.grain_pressure, s.t_end, s.output_interval = model, t_end, 0.01
        return s
    same, other = resumed_warnings(scene, str(tmp_path / "run"), "fluid_pairs",
                                   "solid_pairs")
    assert not [w for w in same if "grain_pressure" in w]
    assert [w for w in other
            if "resumed with grain_pressure='solid_pairs'" in w and "'fluid_pairs'" in w]
