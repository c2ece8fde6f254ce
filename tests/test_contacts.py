"""DEM contacts (sphdem/bodies/contact.py, materials.py) against analytical mechanics:
restitution and contact time of normal impacts (Hertz 1882; Johnson 1985 eq. 11.24),
Coulomb sliding, rolling on an incline, oblique impacts, conservation laws, the
candidate list against brute force, and a restart that continues bit for bit.

Dry scenes (no fluid) are stepped directly; most use a softer rock than limestone
(E = 1e8 Pa, same restitution and friction), which changes only the contact time."""
import math

import numpy as np
import pytest

from sphdem.bodies.materials import Material, contact_time, damping_for, pair_properties
from sphdem.bodies.shapes import Disk, Sphere
from sphdem.build import build
from sphdem.geometry import Box, Plane, Tank
from sphdem.scene import Fluid, Scene
from sphdem.stepper import Stepper

G = 9.81
SOFT = Material("soft_rock", 1.0e8, 0.35, 2700.0, 0.45, 0.35, 0.0)


def _stepper(scene):
    params, state, info = build(scene)
    return Stepper(params, state), info


def _rows(stepper):
    b = stepper.state.bodies
    return np.flatnonzero(b["rigid"] > 0)


def _impact(dim, partner, material, speed=1.0, radius=0.05):
    """A grain (or two, head on) at `speed` without gravity; returns the relative normal
    speed after / before, the measured contact time and the setup."""
    s = Scene(dim=dim, dp=radius / 4, gravity=(0.0, 0.0, 0.0))
    shape = Disk(radius) if dim == 2 else Sphere(radius)
    s.default_material = material
    if partner == "wall":
        s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0.3, 0.3, -0.1), (0.7, 0.7, 0)), name="floor")
        s.add_grain(shape, material=material, position=(0.5, 0.5, radius * 1.0001),
                    velocity=(0, 0, -speed), name="a")
    else:
        s.add_grain(shape, material=material, position=(0.5, 0.5, 0.5 - radius * 1.0001),
                    velocity=(0, 0, speed), name="a")
        s.add_grain(shape, material=material, position=(0.5, 0.5, 0.5 + radius * 1.0001),
                    velocity=(0, 0, -speed), name="b")
    s.domain = ((0.0, 0.0, -0.1), (1.0, 1.0, 1.0))
    s.velocity_scale = speed
    st, info = _stepper(s)
    dt = info["contact"]["dt_contact"] / 5.0
    st.p.dt_fixed = dt
    rows = _rows(st)
    b = st.state.bodies
    touching = 0
    for _ in range(20000):
        st.step()
        if b["contact_normal_force"][rows[0]] > 0:   # pressed, not merely overlapping
            touching += 1
        elif touching:
            break
    v = b["vel"][rows, 2]
    rel_after = v[0] - (v[1] if partner != "wall" else 0.0)
    rel_before = -speed if partner == "wall" else 2.0 * speed
    return abs(rel_after / rel_before), touching * dt, s, b, rows


@pytest.mark.parametrize("dim,partner", [(3, "wall"), (3, "grain"), (2, "grain"), (2, "wall")])
def test_normal_impact_restitution_and_contact_time(dim, partner):
    e, t_c, s, b, rows = _impact(dim, partner, SOFT)
    assert abs(e / SOFT.restitution - 1) < 0.01, e
    mass = b["mass"][rows[0]]
    radius = 0.05
    mstar, rstar = (mass, radius) if partner == "wall" else (0.5 * mass, 0.5 * radius)
    speed = 1.0 if partner == "wall" else 2.0
    pair = pair_properties(SOFT, SOFT, dim)
    expected = contact_time(pair, mstar, rstar, speed, dim)
    assert abs(t_c / expected - 1) < 0.05, (t_c, expected)


def test_elastic_contact_time_is_hertz():
    """e = 1: the contact time is Hertz's 2.868 (m*^2 / (R* E*^2 v))^(1/5) (Johnson 1985
    eq. 11.24), independently of our own integration of the contact."""
    elastic = Material("elastic", 1.0e8, 0.3, 2500.0, 1.0, 0.3)
    e, t_c, s, b, rows = _impact(3, "grain", elastic)
    assert abs(e - 1.0) < 0.01
    estar = 1.0e8 / (2 * (1 - 0.3 ** 2))
    mstar, rstar = 0.5 * b["mass"][rows[0]], 0.025
    hertz = 2.868 * (mstar ** 2 / (rstar * estar ** 2 * 2.0)) ** 0.2
    assert abs(t_c / hertz - 1) < 0.05, (t_c, hertz)


def test_damping_gives_restitution_exactly():
    """The tabulated damping reproduces e for every law (materials.damping_for)."""
    from sphdem.bodies.materials import _impact as dimensionless
    for law in ("hertz", "linear"):
        for e in (0.2, 0.45, 0.9):
            assert abs(dimensionless(damping_for(e, law), law)[0] - e) < 1e-3


def _floor_scene(dim, gravity, material=SOFT, **grain):
    s = Scene(dim=dim, dp=0.0125, gravity=gravity)
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-0.3, -0.15, -0.1), (0.8, 0.15, 0)), name="floor",
               material=material)
    shape = Disk(0.05) if dim == 2 else Sphere(0.05)
    s.add_grain(shape, material=material, position=(0.0, 0.0, 0.05 * (1 + 1e-6)), name="g",
                **grain)
    s.domain = ((-0.4, -0.2, -0.2), (0.9, 0.2, 0.5))
    s.velocity_scale = 1.0
    return s


def test_locked_block_slides_to_coulomb_distance():
    """A grain that cannot turn, launched at v on a floor, stops after v^2 / (2 mu g)."""
    v0 = 1.0
    s = _floor_scene(3, (0, 0, -G), velocity=(v0, 0, 0), rotation="locked")
    st, info = _stepper(s)
    rows = _rows(st)
    b = st.state.bodies
    while b["vel"][rows[0], 0] > 1e-4 and st.state.time < 1.0:
        st.step()
    distance = b["centre"][rows[0], 0]
    expected = v0 ** 2 / (2 * SOFT.friction * G)
    assert abs(distance / expected - 1) < 0.02, (distance, expected)
    assert abs(b["omega"][rows[0]]).max() < 1e-12


def _down_a_slope(th, material, rolling, t_start, t_end):
    """A sphere released on a floor tilted by th (gravity rotated): the samples (t, v_x,
    omega_y, x) of its centre from t_start to t_end."""
    s = _floor_scene(3, (G * math.sin(th), 0, -G * math.cos(th)), material=material)
    s.rolling_resistance = rolling
    st, info = _stepper(s)
    row = _rows(st)[0]
    b = st.state.bodies
    samples = []
    while st.state.time < t_end:
        st.step()
        if st.state.time > t_start:
            samples.append((st.state.time, b["vel"][row, 0], b["omega"][row, 1],
                            b["centre"][row, 0]))
    return np.array(samples).T


@pytest.mark.parametrize("theta_deg,rolls", [(20.0, True), (60.0, False)])
def test_sphere_on_incline_rolls_or_slips(theta_deg, rolls):
    """Below tan(theta) = 7/2 mu a sphere rolls without slipping at a = 5/7 g sin(theta);
    above it slips at g (sin(theta) - mu cos(theta))."""
    th = math.radians(theta_deg)
    assert (math.tan(th) < 3.5 * SOFT.friction) == rolls
    t, v, w, _ = _down_a_slope(th, SOFT, "none", 0.05, 0.2)
    accel = np.polyfit(t, v, 1)[0]
    expected = (5.0 / 7.0 * G * math.sin(th) if rolls
                else G * (math.sin(th) - SOFT.friction * math.cos(th)))
    assert abs(accel / expected - 1) < 0.02, (accel, expected)
    slip = v - w * 0.05      # contact point speed: v + omega x (0, 0, -r) along x
    if rolls:
        assert np.abs(slip).max() < 0.01 * np.abs(v).max()
    else:
        assert slip[-1] > 0.3 * v[-1]


@pytest.mark.parametrize("ratio", [0.2, 4.0])
def test_oblique_impact(ratio):
    """A sphere hits a wall obliquely (tangential / normal speed `ratio` in units of
    7/2 mu (1 + e), above 1: sliding throughout). The angular momentum about the contact
    point, I omega + m r v_t, is conserved in both regimes; sliding takes exactly
    mu (1 + e) v_n off the tangential speed and spins the sphere up by 5/2 of that / r."""
    vn, mu, e, r = 1.0, SOFT.friction, SOFT.restitution, 0.05
    vt = ratio * 3.5 * mu * (1 + e) * vn
    s = _floor_scene(3, (0, 0, 0), velocity=(vt, 0, -vn))
    s.grains[0].position = (0.0, 0.0, r * 1.0001)
    st, info = _stepper(s)
    st.p.dt_fixed = info["contact"]["dt_contact"]      # sample every contact step
    rows = _rows(st)
    b = st.state.bodies
    m, inertia = b["mass"][rows[0]], b["inertia"][rows[0]][1, 1]
    touched = False
    for _ in range(5000):
        st.step()
        on = b["contact_count"][rows[0]] > 0
        touched |= on
        if touched and not on:
            break
    v_after, w_after = b["vel"][rows[0]], b["omega"][rows[0], 1]
    l_before, l_after = m * r * vt, inertia * w_after + m * r * v_after[0]
    assert abs(l_after / l_before - 1) < 0.01
    assert abs(v_after[2] / (e * vn) - 1) < 0.01
    if ratio > 1:
        assert abs((vt - v_after[0]) / (mu * (1 + e) * vn) - 1) < 0.02
        assert abs(w_after * r / (2.5 * mu * (1 + e) * vn) - 1) < 0.02
    else:
        # sticking: the friction impulse stays below mu J_n and the slip reverses
        assert vt - v_after[0] < mu * (1 + e) * vn
        assert v_after[0] - w_after * r < 0


def test_dry_gas_conserves_momentum_and_finds_every_pair():
    """Disks colliding in a periodic box without walls: total momentum is conserved to
    round-off, and the candidate list holds every pair within reach (brute force)."""
    rng = np.random.default_rng(3)
    s = Scene(dim=2, dp=0.005, gravity=(0, 0, 0))
    s.set_periodic("x", 0.0, 1.0).set_periodic("z", 0.0, 1.0)
    placed = []
    while len(placed) < 60:
        p = rng.uniform(0.05, 0.95, 2)
        r = rng.uniform(0.025, 0.04)
        if all(np.hypot(*(p - q)) > r + rq + 1e-3 for q, rq in placed):
            placed.append((p, r))
    for k, (p, r) in enumerate(placed):
        s.add_grain(Disk(r), material=SOFT, position=(p[0], 0, p[1]),
                    velocity=(*rng.normal(0, 1, 1), 0, *rng.normal(0, 1, 1)), name=f"g{k}")
    s.velocity_scale = 3.0
    st, info = _stepper(s)
    rows = _rows(st)
    b = st.state.bodies
    p0 = (b["mass"][rows, None] * b["vel"][rows]).sum(axis=0)
    collisions = 0
    for _ in range(300):
        st.step()
        collisions = max(collisions, int(b["contact_count"][rows].sum()))
    p1 = (b["mass"][rows, None] * b["vel"][rows]).sum(axis=0)
    scale = (b["mass"][rows, None] * np.abs(b["vel"][rows])).sum()
    assert collisions > 0
    assert np.abs(p1 - p0).max() < 1e-12 * scale
    contacts = st.bodies.contacts
    x = b["centre"][rows][:, [0, 2]]
    d = x[:, None, :] - x[None, :, :]
    d -= np.round(d)                       # periodic unit box
    dist = np.linalg.norm(d, axis=2)
    radii = contacts.radius
    i, j = np.nonzero(np.triu(dist < radii[:, None] + radii[None, :], 1))
    listed = {(a, int(q)) for a in range(len(rows))
              for q in b["pair_partner"][b["pair_start"][a]:b["pair_start"][a + 1]]}
    assert set(zip(i.tolist(), j.tolist())) <= listed


ROLLING_ROCK = Material("rolling_rock", 1.0e8, 0.35, 2700.0, 0.45, 0.35, 0.1)


def _bouncing_tank(t_end, material=SOFT, rolling="none", lubrication="none"):
    # the films' viscosity is the fluid's, though this tank holds no fluid particles
    fluid = Fluid(nu=1e-2) if lubrication != "none" else None
    s = Scene(dim=2, dp=0.01, gravity=(0, 0, -G), fluid=fluid)
    s.add_wall(Tank((0, 0, 0), (0.5, 0, 0.5)), name="tank", material=material)
    for k in range(4):
        s.add_grain(Disk(0.05), material=material,
                    position=(0.08 + 0.11 * k, 0, 0.06 + 0.04 * k),
                    velocity=(0.3 * (-1) ** k, 0, 0), name=f"g{k}")
    s.rolling_resistance = rolling
    s.grain_lubrication = lubrication
    s.t_end, s.output_interval = t_end, 0.05
    return s


def test_a_restart_under_other_squeeze_cutoffs_says_so(tmp_path):
    """The checkpoint records the squeeze cutoffs (grain, wall): the lubricated tank resumed
    with a wall cutoff of 2 dp instead of its 1 dp warns, naming both and the setting that
    continues as it started; resumed as it started, it does not."""
    from sphdem.run import Simulation
    half = Simulation(_bouncing_tank(0.05, lubrication="squeeze"), out=str(tmp_path / "half"),
                      progress=False, write_vtk=False)
    half.run()
    warned = {}
    for label, cutoff in (("same", None), ("other", {"grain": 0.01, "wall": 0.02})):
        s = _bouncing_tank(0.1, lubrication="squeeze")
        s.lubrication_cutoff = cutoff
        rest = Simulation(s, out=str(tmp_path / label), progress=False, write_vtk=False)
        rest.run(restart=str(tmp_path / "half"))
        warned[label] = [w for w in rest.info.get("warnings", []) if "squeeze cutoffs" in w]
    assert warned["same"] == []
    assert len(warned["other"]) == 1
    assert "0.01, 0.02 m" in warned["other"][0] and "0.01, 0.01 m" in warned["other"][0]
    assert "'wall': 0.01" in warned["other"][0]


@pytest.mark.parametrize("variant", ["plain", "old_history", "rolling_spring", "squeeze"])
def test_restart_continues_bit_for_bit(tmp_path, variant):
    """Disks bouncing in a tank under gravity: a run restarted from its checkpoint ends
    in exactly the state of an uninterrupted one, contact histories included; also from
    a checkpoint in the older format whose contacts carry only the tangential spring (3
    history columns: the restart pads the rolling spring), and with elastic-plastic
    rolling resistance, whose springs (grain-grain and grain-wall) are live at the
    checkpoint; and with squeeze films, which the restart must switch on again (the
    lubricated run ends elsewhere than the dry one)."""
    import h5py
    from sphdem.run import Simulation
    old_history = variant == "old_history"

    def scene(t_end):
        if variant == "rolling_spring":
            return _bouncing_tank(t_end, ROLLING_ROCK, "elastic_plastic")
        if variant == "squeeze":
            return _bouncing_tank(t_end, lubrication="squeeze")
        return _bouncing_tank(t_end)

    # the rolling variant stops once a grain-grain spring is live (t = 0.4 s)
    t_half = 0.5 if variant == "rolling_spring" else 0.1
    full = Simulation(scene(2 * t_half), out=str(tmp_path / "full"), progress=False,
                      write_vtk=False)
    full.run()
    half = Simulation(scene(t_half), out=str(tmp_path / "half"), progress=False,
                      write_vtk=False)
    half.run()
    if variant == "rolling_spring":
        live = half.stepper.state.bodies
        assert np.abs(live["wall_xi"][..., 3:]).max() > 0
        assert np.abs(live["pair_xi"][:, 3:]).max() > 0, "no grain-grain rolling spring"
    if old_history:
        with h5py.File(tmp_path / "half" / "checkpoint.h5", "r+") as f:
            for key in ("pair_xi", "wall_xi"):
                xi = f["bodies"][key][...]
                assert not xi[..., 3:].any()
                del f["bodies"][key]
                f["bodies"][key] = xi[..., :3]
    rest = Simulation(scene(2 * t_half), out=str(tmp_path / "rest"), progress=False,
                      write_vtk=False)
    rest.run(restart=str(tmp_path / "half"))
    a, b = full.stepper.state.bodies, rest.stepper.state.bodies
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    if variant != "squeeze":      # the films keep these grains apart at the end
        assert a["contact_count"].sum() > 0
    else:
        dry = Simulation(_bouncing_tank(2 * t_half), out=str(tmp_path / "dry"),
                         progress=False, write_vtk=False)
        dry.run()
        moved = np.abs(dry.stepper.state.bodies["centre"] - b["centre"]).max()
        assert moved > 0.1 * 0.01, f"the films moved the grains by only {moved:.1e} m (dp = 0.01)"


def _static_contact(scene):
    """Build a dry scene and return a function placing the grains (centres, quaternions)
    and giving each grain's contact normal force at that configuration."""
    st, info = _stepper(scene)
    c = st.bodies.contacts
    b = st.state.bodies
    rows = _rows(st)

    def force(centres, quats):
        b["centre"][rows] = centres
        b["quat"][rows] = quats
        b["pair_ref"][:] = np.inf          # rebuild the candidate list
        b["pair_xi"][:] = 0.0
        b["wall_xi"][:] = 0.0
        c.evaluate(0.0, np.zeros((c.wall_kind.size, 3)))
        return b["contact_normal_force"][rows].copy()
    return force, c


def test_levelset_sphere_matches_analytic_hertz():
    """A meshed sphere (icosphere, 2562 vertices) against a plane and against an analytic
    sphere, in 10 random orientations, at overlaps of 1 % and 3 % of R: the level-set
    contact (deepest node refined by a quadratic fit of the depth over the nodes near it)
    gives Hertz's force k delta^(3/2) within 2 %; the deepest node alone is up to 13 % low."""
    import trimesh
    from scipy.spatial.transform import Rotation
    from sphdem.bodies.shapes import MeshGrain
    r = 0.05
    s = Scene(dim=3, dp=r / 4, gravity=(0, 0, 0))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-0.1, -0.1, -0.1), (0.1, 0.1, 0)), name="floor",
               material=SOFT)
    s.add_grain(MeshGrain(trimesh.creation.icosphere(subdivisions=4, radius=r)),
                material=SOFT, position=(0, 0, 0.2), name="mesh")
    s.add_grain(Sphere(r), material=SOFT, position=(0.3, 0, 0.2), name="ball")
    s.domain = ((-0.3, -0.3, -0.2), (0.7, 0.3, 0.5))
    force, c = _static_contact(s)
    estar = pair_properties(SOFT, SOFT, 3)["estar"]
    for delta in (0.01 * r, 0.03 * r):
        for trial in range(10):
            q = Rotation.random(random_state=trial).as_quat()
            quats = np.array([[q[3], q[0], q[1], q[2]], [1, 0, 0, 0]])
            on_plane = force(np.array([[0, 0, r - delta], [0.3, 0, 0.3]]), quats)[0]
            hertz_plane = 4 / 3 * estar * math.sqrt(r) * delta ** 1.5
            assert abs(on_plane / hertz_plane - 1) < 0.02, (delta, trial, on_plane / hertz_plane)
            centres = np.array([[0.2, 0, 0.3], [0.2 + 2 * r - delta, 0, 0.3]])
            pair = force(centres, quats)
            hertz_pair = 4 / 3 * estar * math.sqrt(r / 2) * delta ** 1.5
            assert abs(pair[0] / hertz_pair - 1) < 0.02, (delta, trial, pair[0] / hertz_pair)
            assert pair[1] == pair[0]


@pytest.mark.parametrize("dim", [2, 3])
def test_levelset_block_rests_flat(dim):
    """A meshed cube (3D) or a square polygon (2D) dropped flat on a plane comes to rest:
    the contact carries its weight within 2 %, and it neither tilts nor drifts (the
    contact acts at the depth-weighted centre of its face)."""
    import trimesh
    from sphdem.bodies.shapes import MeshGrain, Polygon
    side = 0.1
    s = Scene(dim=dim, dp=side / 8, gravity=(0, 0, -G))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-0.2, -0.2, -0.1), (0.2, 0.2, 0)), name="floor",
               material=SOFT)
    shape = (MeshGrain(trimesh.creation.box((side, side, side))) if dim == 3 else
             Polygon([(-side / 2, -side / 2), (side / 2, -side / 2), (side / 2, side / 2),
                      (-side / 2, side / 2)]))
    s.add_grain(shape, material=SOFT, position=(0, 0, side / 2 + 1e-3), name="block")
    s.domain = ((-0.3, -0.3, -0.2), (0.3, 0.3, 0.4))
    s.velocity_scale = 1.0
    st, info = _stepper(s)
    rows = _rows(st)
    b = st.state.bodies
    while st.state.time < 0.3:
        st.step()
    weight = b["mass"][rows[0]] * G
    assert abs(b["contact_normal_force"][rows[0]] / weight - 1) < 0.02
    assert np.abs(b["vel"][rows[0]]).max() < 1e-3
    assert abs(b["quat"][rows[0]][0] - 1.0) < 1e-6           # no tilt
    assert abs(b["centre"][rows[0]][0]) < 1e-6


@pytest.mark.parametrize("model", ["constant_torque", "elastic_plastic"])
def test_rolling_resistance_stops_a_rolling_disk(model):
    """Rolling resistance M = mu_r r F_n (constant_torque, and elastic_plastic once its
    spring is mobilised) on a disk rolling without slip decelerates it at 2/3 mu_r g
    (I = m r^2 / 2): it stops after 3 v^2 / (4 mu_r g), and stays stopped."""
    v0, r, mu_r = 0.5, 0.05, 0.05
    rolling = Material("rolling_rock", 1.0e8, 0.35, 2700.0, 0.45, 0.35, mu_r)
    s = _floor_scene(2, (0, 0, -G), material=rolling, velocity=(v0, 0, 0),
                     angular_velocity=(0, v0 / r, 0))
    s.rolling_resistance = model
    st, info = _stepper(s)
    rows = _rows(st)
    b = st.state.bodies
    while b["vel"][rows[0], 0] > 0 and st.state.time < 2.0:
        st.step()
    distance = b["centre"][rows[0], 0]
    expected = 3 * v0 ** 2 / (4 * mu_r * G)
    assert abs(distance / expected - 1) < 0.02, (distance, expected)
    for _ in range(50):
        st.step()
    assert abs(b["centre"][rows[0], 0] - distance) < 1e-3 * r
    assert abs(b["omega"][rows[0], 1]) < 1e-3 * v0 / r


@pytest.mark.parametrize("theta_deg,holds", [(3.0, True), (8.0, False)])
def test_elastic_plastic_rolling_holds_a_sphere_on_a_slope(theta_deg, holds):
    """elastic_plastic rolling resistance (Ai et al. 2011 model C) on a sphere released on
    a slope: below tan(theta) = mu_r the rolling spring holds it (it stops within the
    spring's elastic rocking, mu_r r F_n / k_r of rotation); above, it rolls at
    a = 5/7 g (sin(theta) - mu_r cos(theta)). The constant-torque model reaches the same
    acceleration but cannot hold the sphere: it creeps down the slope."""
    mu_r, r = 0.1, 0.05
    th = math.radians(theta_deg)
    assert (math.tan(th) < mu_r) == holds
    rolling = Material("rolling_rock", 1.0e8, 0.35, 2700.0, 0.45, 0.35, mu_r)
    travel = {}
    for model in ("elastic_plastic", "constant_torque"):
        t, v, _, x = _down_a_slope(th, rolling, model, 0.4, 0.6)
        travel[model] = x[-1] - x[0]
        if model == "elastic_plastic":
            if holds:
                assert abs(x[-1] - x[0]) < 1e-4 * r, x[-1] - x[0]
                assert np.abs(v).max() < 1e-3 * math.sqrt(G * r)
            else:
                accel = np.polyfit(t, v, 1)[0]
                expected = 5.0 / 7.0 * G * (math.sin(th) - mu_r * math.cos(th))
                assert abs(accel / expected - 1) < 0.02, (accel, expected)
    if holds:
        # what the elastic spring adds: the constant torque lets it creep
        assert travel["constant_torque"] > 100 * abs(travel["elastic_plastic"])


def _case(name):
    import os
    from sphdem.case import load_case
    return load_case(os.path.join(os.path.dirname(__file__), "..", "cases", f"{name}.py"))


def test_dry_heap_comes_to_rest(tmp_path):
    """cases/dry_heap_2d.py, small: 60 polydisperse disks released as a column on a
    plane come to rest (kinetic energy below 1e-6 of the potential energy they released)
    as a heap whose angle is reported; all stay on the floor."""
    from sphdem.run import run_case
    summary, sim = run_case(_case("dry_heap_2d"), sets=["n_grains=60", "column_width=10",
                                                         "soften=0.01", "t_end=1.2"],
                            out=str(tmp_path), progress=False)
    assert summary["status"] == "completed"
    assert summary["kinetic_over_released"] < 1e-6
    assert 0.0 < summary["angle_of_repose_deg"] < 45.0
    b = sim.stepper.state.bodies
    rows = np.flatnonzero(b["rigid"] > 0)
    assert (b["centre"][rows, 2] > 0).all()


@pytest.mark.slow
def test_settling_disk_rests_on_the_floor(tmp_path):
    """cases/settling_disk_2d.py at Re = 1 in a short box: the disk falls through the
    viscous fluid onto the floor and comes to rest there without passing into it
    (overlap < 1e-3 a); at rest the contact carries its excess weight plus the fluid's
    residual push (force balance within 1 %)."""
    from sphdem.run import run_case
    summary, sim = run_case(_case("settling_disk_2d"),
                            sets=["Re=1", "H_over_W=1.0", "start_below_top=0.45",
                                  "margin=0.2", "t_visc=0.3", "n_radius=4"],
                            out=str(tmp_path), progress=False)
    g = sim.grains.by_name()["disk"]
    a = summary["case_params"]["a"] if "case_params" in summary else 1e-3
    z, vz = g["centre"][:, 2], g["vel"][:, 2]
    assert z.min() > a * (1 - 1e-3)
    assert abs(z[-1] / a - 1) < 1e-3
    assert abs(vz[-1]) < 1e-6 * summary["reference_velocity"]
    excess = math.pi * a * a * 500.0 * 9.81           # (rho_s - rho0) V g, per unit depth
    balance = g["contact_force"][-1, 2] + g["force"][-1, 2] - excess
    assert abs(balance) < 0.01 * excess


def test_packing_settles_before_the_fluid():
    """pack -> add_packing -> settle_grains: 30 polydisperse disks dropped dry into a tank
    settle (kinetic energy below 1e-6 of the energy released), lie on the floor and on
    each other within the start-overlap tolerance, and the scene then builds with fluid
    around them."""
    from sphdem import Box as FluidBox, Fluid
    from sphdem.bodies.packing import Uniform, pack
    from sphdem.build import OVERLAP_TOLERANCE
    s = Scene(dim=2, dp=0.002, gravity=(0, 0, -G), fluid=Fluid(nu=1e-4))
    s.add_wall(Tank((0, 0, 0), (0.2, 0, 0.3)), name="tank", material=SOFT)
    bed = pack(Box((0.0, 0, 0.02), (0.2, 0, 0.08)), Uniform(0.008, 0.012), 0.3, dim=2,
               seed=2)
    s.add_packing(bed, material=SOFT)
    s.soften_contacts(0.1)
    report = s.settle_grains(t_max=2.0)
    assert report["settled"], report
    x = np.array([g.position for g in s.grains])[:, [0, 2]]
    r = np.array([g.shape.radius for g in s.grains])
    tol = OVERLAP_TOLERANCE * s.dp
    assert (x[:, 1] - r > -tol).all()
    gap = np.linalg.norm(x[:, None] - x[None], axis=2) - r[:, None] - r[None]
    assert gap[np.triu_indices(len(r), 1)].min() > -tol
    assert x[:, 1].max() < 0.08            # they fell
    s.add_fluid(FluidBox((0, 0, 0), (0.2, 0, 0.1)))
    params, state, info = build(s)
    assert info["n_fluid"] > 0 and info["n_grains"] == len(r)


def test_dry_run_that_blows_up_stops_with_a_diagnosis():
    """A dry impact stepped far above the contact time step (dt_fixed = 50 contact steps,
    one sub-step each) goes unstable: the run stops naming the grains, never carrying NaN."""
    from sphdem.stepper import SimulationUnstable
    s = _floor_scene(3, (0, 0, -G), velocity=(0, 0, -3.0))
    st, info = _stepper(s)
    st.bodies.contacts.dt_contact = 50 * info["contact"]["dt_contact"]   # break it
    st.p.dt_fixed = st.bodies.contacts.dt_contact
    with pytest.raises(SimulationUnstable) as exc:
        for _ in range(2000):
            st.step()
    assert exc.value.diagnosis["reason"] in ("nonfinite_grains", "grain_left_domain")
    assert "grain" in str(exc.value)
