"""grain_lubrication = 'squeeze' (bodies/contact.py): the squeeze correction's force against
its formula (2D disks and 3D spheres, pairs and walls), its integration in the contact
sub-steps against the closed-form approach of two disks damped by it alone, and, in a
viscous fluid, a heavy disk draining the film under it at the speed lubrication theory
gives, where the SPH fluid alone lets it fall through the unresolved gap."""
import math

import numpy as np
import pytest

from sphdem import Box, Fluid, Plane, Scene, SceneError, Tank
from sphdem.bodies import shapes
from sphdem.build import build
from sphdem.run import Simulation
from sphdem.stepper import Stepper
from test_grains import _tank_with_grain

MU = 1000.0 * 1e-2   # rho0 nu of the fluid below (Pa s)


def squeeze_2d(gap, rstar, cutoff, min_gap=0.01):
    """The 2D correction's coefficient (per unit length), written from the formula."""
    g = max(gap, min_gap * rstar)
    return 3 * math.sqrt(2) * math.pi * MU * rstar ** 1.5 * (g ** -1.5 - cutoff ** -1.5)


def squeeze_3d(gap, rstar, cutoff, min_gap=0.01):
    g = max(gap, min_gap * rstar)
    return 6 * math.pi * MU * rstar ** 2 * (1 / g - 1 / cutoff)


def _dry(dim, cutoff=0.02):
    s = Scene(dim=dim, dp=0.01, gravity=(0, 0, 0), fluid=Fluid(nu=1e-2))
    s.grain_lubrication = "squeeze"
    s.lubrication_cutoff = cutoff
    return s


def _contact_forces(s):
    params, state, info = build(s)
    st = Stepper(params, state)      # evaluates the contacts at t = 0
    b = state.bodies
    return {name: b["contact_force"][params.body_names.index(name)].copy()
            for name in params.body_names}, b, params, info


@pytest.mark.parametrize("dim", [2, 3])
def test_squeeze_force_matches_its_formula(dim):
    """Two free grains (radii 0.04 and 0.06 m) 4 mm apart closing at 0.03 m/s, a third
    5 mm above a floor sinking at 0.01 m/s, one beyond the cutoff: each feels
    -c(g, a*) v_n n (a* = R1 R2 / (R1 + R2) for the pair, R for the floor), equal and
    opposite within the pair, nothing beyond the cutoff; relative error 1e-12."""
    Ball = shapes.Disk if dim == 2 else shapes.Sphere
    formula = squeeze_2d if dim == 2 else squeeze_3d
    s = _dry(dim)
    y = (0, 0.5, 0) if dim == 3 else (0, 0, 0)
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-0.2, 0, 0), (0.9, 1.0, 0)) if dim == 3 else
               Plane((0, 0, 0), (0, 0, 1), (-0.2, 0, 0), (0.9, 0, 0)), name="floor")
    s.add_grain(Ball(0.04), density=2000.0, position=(0.0, y[1], 0.3), velocity=(0.015, 0, 0),
                name="left")
    s.add_grain(Ball(0.06), density=2000.0, position=(0.104, y[1], 0.3),
                velocity=(-0.015, 0, 0), name="right")
    s.add_grain(Ball(0.05), density=2000.0, position=(0.4, y[1], 0.055),
                velocity=(0, 0, -0.01), name="sinking")
    s.add_grain(Ball(0.05), density=2000.0, position=(0.7, y[1], 0.075),
                velocity=(0, 0, -0.01), name="beyond")
    f, _, _, info = _contact_forces(s)
    pair = formula(0.004, 0.024, 0.02) * 0.03
    floor = formula(0.005, 0.05, 0.02) * 0.01
    assert f["left"][0] == pytest.approx(-pair, rel=1e-12)
    assert f["right"][0] == pytest.approx(pair, rel=1e-12)
    assert f["sinking"][2] == pytest.approx(floor, rel=1e-12)
    assert np.abs(f["beyond"]).max() == 0.0
    assert np.abs(f["left"][1:]).max() <= 1e-12 * pair
    assert info["contact"]["lubrication"]["cutoff"] == 0.02


@pytest.mark.parametrize("min_gap,capped", [(0.01, False), (1e-4, True)])
def test_squeeze_force_is_clipped_at_the_min_gap_and_capped(min_gap, capped):
    """Overlapping disks still feel the squeeze force, at its value at min_gap a*; where
    that coefficient exceeds LUB_STEP m* / dt_contact (a roughness of 1e-4 a*), it is
    capped there, so the explicit contact sub-steps stay stable (rel 1e-12)."""
    s = _dry(2)
    s.lubrication_min_gap = min_gap
    s.add_grain(shapes.Disk(0.04), density=2000.0, position=(0.0, 0, 0.3),
                velocity=(0.01, 0, 0), name="left")
    s.add_grain(shapes.Disk(0.04), density=2000.0, position=(0.0799, 0, 0.3), name="right")
    s.domain = ((-0.3, 0, 0), (0.5, 0, 0.6))
    params, state, info = build(s)
    Stepper(params, state)
    lub = state.bodies["lubrication_force"][params.body_names.index("left")]
    assert state.bodies["contact_count"][params.body_names.index("left")] == 1
    mstar = 0.5 * 2000.0 * math.pi * 0.04 ** 2
    cap = 0.25 * mstar / info["contact"]["dt_contact"]
    film = squeeze_2d(-1e-4, 0.02, 0.02, min_gap)
    assert (film > cap) == capped
    assert lub[0] == pytest.approx(-min(film, cap) * 0.01, rel=1e-12)


def test_two_disks_damped_by_the_squeeze_stop_where_the_closed_form_says():
    """Two free disks (R = 0.04 m, 2000 kg/m^3) closing at v0 from the cutoff, no fluid,
    nothing but the correction: m* dv/dg = c(g) gives
    m* (v0 - v) = K (2 g^-1/2 - 2 g_c^-1/2 + g_c^-3/2 (g - g_c)), K = 3 sqrt(2) pi mu a*^1.5;
    the sub-stepped run stops at the gap where v = 0 (within 0.5 %) and
    follows v(g) on the way (within 1 % of v0)."""
    R, rho, cut = 0.04, 2000.0, 0.008
    mstar = 0.5 * rho * math.pi * R * R
    astar = R / 2
    K = 3 * math.sqrt(2) * math.pi * MU * astar ** 1.5

    def lost(g):       # m* (v0 - v(g)) / K
        return 2 * g ** -0.5 - 2 * cut ** -0.5 + cut ** -1.5 * (g - cut)

    g_stop = 0.0015
    v0 = K * lost(g_stop) / mstar
    s = _dry(2, cutoff=cut)
    x0 = -R - 0.5 * cut
    s.add_grain(shapes.Disk(R), density=rho, position=(x0, 0, 0.3), velocity=(v0 / 2, 0, 0),
                name="left")
    s.add_grain(shapes.Disk(R), density=rho, position=(-x0, 0, 0.3), velocity=(-v0 / 2, 0, 0),
                name="right")
    s.domain = ((-0.3, 0, 0), (0.3, 0, 0.6))
    params, state, _ = build(s)
    st = Stepper(params, state)
    b = state.bodies
    i, j = params.body_names.index("left"), params.body_names.index("right")
    seen = []
    for _ in range(20000):
        st.step()
        gap = b["centre"][j, 0] - b["centre"][i, 0] - 2 * R
        v = b["vel"][i, 0] - b["vel"][j, 0]
        seen.append((gap, v))
        if v < 1e-4 * v0:      # a damper stops them exponentially, never reversing
            break
    seen = np.array(seen)
    assert 0 < seen[-1, 1] < 1e-4 * v0, f"not stopped after {len(seen)} steps"
    assert seen[:, 0].min() == pytest.approx(g_stop, rel=5e-3)
    inside = seen[seen[:, 0] < cut]
    expected = v0 - K * np.array([lost(g) for g in inside[:, 0]]) / mstar
    assert np.abs(inside[:, 1] - expected).max() < 0.01 * v0


def test_a_sphere_damped_by_the_wall_film_stops_where_the_closed_form_says():
    """A free sphere (R = 0.04 m, 2000 kg/m^3) approaching a floor at v0 from inside the
    wall's cutoff, far beyond the pairs' (cutoffs {'grain': 0.1 mm, 'wall': 8 mm}), no fluid:
    m dv/dg = c(g) with c = K (1/g - 1/g_c), K = 6 pi mu R^2 (a* = R), gives
    m (v0 - v) = K (ln(g0/g) - (g0 - g)/g_c); the run stops at the gap where v = 0 (within
    0.5 %), so the film is integrated in contact sub-steps out to the wall's cutoff, not
    the pairs' (one sub-step of the fluid's dt there)."""
    R, rho, cut, g0 = 0.04, 2000.0, 0.008, 0.0072
    m = rho * 4.0 / 3.0 * math.pi * R ** 3
    K = 6 * math.pi * MU * R * R

    def lost(g):       # m (v0 - v(g)) / K
        return math.log(g0 / g) - (g0 - g) / cut

    g_stop = 0.0015
    v0 = K * lost(g_stop) / m
    s = _dry(3)
    s.lubrication_cutoff = {"grain": 1e-4, "wall": cut}
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-0.3, -0.3, 0), (0.3, 0.3, 0)), name="floor")
    s.add_grain(shapes.Sphere(R), density=rho, position=(0.0, 0.0, R + g0),
                velocity=(0, 0, -v0), name="ball")
    s.domain = ((-0.3, -0.3, -0.05), (0.3, 0.3, 0.3))
    params, state, _ = build(s)
    st = Stepper(params, state)
    b = state.bodies
    k = params.body_names.index("ball")
    gaps = []
    for _ in range(20000):
        st.step()
        gaps.append(b["centre"][k, 2] - R)
        if -b["vel"][k, 2] < 1e-4 * v0:
            break
    assert -b["vel"][k, 2] < 1e-4 * v0, f"not stopped after {len(gaps)} steps"
    assert min(gaps) == pytest.approx(g_stop, rel=5e-3)


def test_bad_lubrication_input_names_the_fix():
    s = _dry(2)
    s.add_grain(shapes.Disk(0.04), density=2000.0, position=(0.0, 0, 0.3), name="a")
    s.add_grain(shapes.Polygon([[-0.03, -0.02], [0.04, -0.02], [0.0, 0.04]]), density=700.0,
                position=(0.2, 0, 0.3), name="tri")
    s.domain = ((-0.3, 0, 0), (0.5, 0, 0.6))
    with pytest.raises(SceneError, match="disks and spheres"):
        build(s)
    s = _dry(2, cutoff=-1.0)
    s.add_grain(shapes.Disk(0.04), density=2000.0, position=(0.0, 0, 0.3), name="a")
    s.domain = ((-0.3, 0, 0), (0.5, 0, 0.6))
    with pytest.raises(SceneError, match="lubrication_cutoff"):
        build(s)
    s.lubrication_cutoff, s.contacts = None, "none"
    with pytest.raises(SceneError, match="scene.contacts"):
        build(s)
    s.contacts, s.grain_lubrication = "hertz_mindlin", "reynolds"
    with pytest.raises(SceneError, match="grain_lubrication"):
        build(s)


@pytest.mark.slow
def test_a_heavy_disk_drains_the_film_under_it_as_lubrication_says():
    """A free disk (R = 4 dp, twice the fluid's density) released 1 dp above the floor of a
    tank at rest, grain_pressure = 'solid_pairs' (its buoyancy kept across the gap:
    tests/test_grain_gaps.py) and grain_lubrication = 'squeeze'. Under the cutoff the film
    holds the disk's submerged weight F = (rho_s - rho0) g pi R^2, so it sinks at
    v(g) = F g^1.5 / (3 sqrt(2) pi mu R^1.5) (a* = R against a plane). Measured (cutoff
    1 dp): v / v(g) 0.97-1.00 once g < 0.18 dp (t > 0.75 s), 0.62-0.95 on the way down from
    0.7 dp (the outer flow and the SPH part still adjusting); at t = 0.8 s the gap is
    0.16 dp, where 'none' lands it (gap 0) at t = 0.34 s. Bounds: within 6 % under
    0.18 dp, the gap at t = 0.8 s within 0.1-0.2 dp."""
    dp, R = 0.01, 0.04
    s = _tank_with_grain(dp, 2000.0, R + dp)
    s.grain_pressure = "solid_pairs"
    s.grain_lubrication = "squeeze"
    s.t_end, s.output_interval, s.probe_interval = 0.8, 0.4, 0.005
    sim = Simulation(s, progress=False)
    sim.run()
    g = sim.grains.by_name()["g"]
    gap = g["centre"][:, 2] - R
    k = 3 * math.sqrt(2) * math.pi * MU * R ** 1.5
    lubrication = -1000.0 * 9.81 * math.pi * R * R * np.maximum(gap, 0.01 * R) ** 1.5 / k
    thin = gap < 0.18 * dp
    assert thin.sum() > 10
    assert np.abs(g["vel"][thin, 2] / lubrication[thin] - 1.0).max() < 0.06
    assert 0.1 * dp < gap[-1] < 0.2 * dp


@pytest.mark.parametrize("dim,grain_dp,wall_dp", [(2, 1.0, 1.0), (3, 0.5, 1.0)])
def test_the_default_cutoff_is_where_the_fluid_saturates_for_its_partner(dim, grain_dp,
                                                                          wall_dp):
    """With lubrication_cutoff = None the correction starts at the gap under which the SPH
    squeeze force saturates against the partner (validation/report/lubrication.md: g_s =
    0.93-1.38 dp for disks and disk-wall; 0.46-0.50 dp for two spheres, 1.0-1.2 dp for a
    sphere and a wall), so a 3D film between grains is not corrected where the fluid
    still holds it: a sphere pair 0.75 dp apart feels no correction, at 0.4 dp the
    formula's; a sphere 0.75 dp above a floor feels the formula's with the wall's cutoff."""
    Ball = shapes.Disk if dim == 2 else shapes.Sphere
    formula = squeeze_2d if dim == 2 else squeeze_3d
    dp = 0.01
    s = _dry(dim)
    s.lubrication_cutoff = None
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-0.2, -0.5, 0), (1.0, 0.5, 0)) if dim == 3 else
               Plane((0, 0, 0), (0, 0, 1), (-0.2, 0, 0), (1.0, 0, 0)), name="floor")
    for k, gap_dp in enumerate((0.75, 0.4)):
        x = 0.3 * k
        s.add_grain(Ball(0.04), density=2000.0, position=(x, 0, 0.3), velocity=(0.01, 0, 0),
                    name=f"l{k}")
        s.add_grain(Ball(0.04), density=2000.0, position=(x + 0.08 + gap_dp * dp, 0, 0.3),
                    velocity=(-0.01, 0, 0), name=f"r{k}")
    s.add_grain(Ball(0.04), density=2000.0, position=(0.7, 0, 0.04 + 0.75 * dp),
                velocity=(0, 0, -0.01), name="floored")
    f, _, _, info = _contact_forces(s)
    assert info["contact"]["lubrication"]["cutoff"] == pytest.approx(grain_dp * dp)
    assert info["contact"]["lubrication"]["wall_cutoff"] == pytest.approx(wall_dp * dp)
    expected = formula(0.0075, 0.02, grain_dp * dp) * 0.02 if grain_dp > 0.75 else 0.0
    assert f["r0"][0] == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert f["r1"][0] == pytest.approx(formula(0.004, 0.02, grain_dp * dp) * 0.02, rel=1e-12)
    # a wall's a* is the grain's radius
    assert f["floored"][2] == pytest.approx(formula(0.0075, 0.04, wall_dp * dp) * 0.01,
                                            rel=1e-12)


def test_a_cutoff_per_partner_is_taken_and_a_bad_one_is_named():
    """lubrication_cutoff = {'grain': m, 'wall': m} sets each partner's cutoff; a dict
    without both partners, with an unknown key, an infinite gap or a bool is refused with
    a message naming the parameter and what is wrong with it."""
    s = _dry(3)
    s.lubrication_cutoff = {"grain": 0.003, "wall": 0.012}
    s.add_grain(shapes.Sphere(0.04), density=2000.0, position=(0.0, 0, 0.3), name="a")
    s.add_grain(shapes.Sphere(0.04), density=2000.0, position=(0.2, 0, 0.3), name="b")
    s.domain = ((-0.3, -0.3, 0), (0.5, 0.3, 0.6))
    info = build(s)[2]
    assert info["contact"]["lubrication"]["cutoff"] == 0.003
    assert info["contact"]["lubrication"]["wall_cutoff"] == 0.012
    for bad, why in (({"grain": 0.003}, "missing 'wall'"),
                     ({"grains": 0.003, "wall": 0.01}, "unknown 'grains'"),
                     ({"grain": math.inf, "wall": 0.01}, "'grain' is inf"),
                     (True, "'grain' is True")):
        s.lubrication_cutoff = bad
        with pytest.raises(SceneError, match=f"lubrication_cutoff=.*{why}"):
            build(s)
