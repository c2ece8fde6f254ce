"""Particle shifting: the Skillen et al. (2013) form moves a particle by -A h |u| dt grad C
(time-consistent: the shift per unit time follows the flow speed, not c0/h as the Lind et
al. (2012) form -A h^2/2 grad C does), with the same cap and free-surface treatment; and
the two free-surface treatments (`Scene.shifting_surface`)."""
import numpy as np
import pytest

from sphdem import Box, Fluid, Plane, Scene
from sphdem import integrate as ig
from sphdem.run import Simulation


def _shift(kind, dt, speed, gradc, divr, a=2.0, h=0.014, cap=1e9):
    pos = np.zeros((3, 2))
    vel = np.tile([speed * 0.6, speed * 0.8], (3, 1))
    bounds = np.array([0, 3])
    if kind == "skillen":
        ig.apply_shifting_velocity(pos, vel, gradc, divr, a * h * dt, 1.5, cap, bounds)
    else:
        ig.apply_shifting(pos, gradc, divr, 0.5 * a * h * h, 1.5, cap, bounds)
    return pos


def test_skillen_displacement_formula_and_time_consistency():
    gradc = np.array([[3.0, -4.0], [10.0, 0.0], [1.0, 1.0]])
    divr = np.array([2.0, 2.0, 1.0])           # the third particle is on the free surface
    dt, speed, a, h = 1e-4, 1.7, 2.0, 0.014
    got = _shift("skillen", dt, speed, gradc, divr, a, h)
    expected = -a * h * speed * dt * gradc
    expected[2] = 0.0                            # surface particles are not shifted
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0)
    # halving dt (doubling c0) halves the Skillen shift per step: the same shift per unit
    # time; the Lind shift per step does not change, so its shift per unit time doubles
    half = _shift("skillen", dt / 2, speed, gradc, divr, a, h)
    np.testing.assert_allclose(half, 0.5 * got, rtol=1e-14)
    lind1 = _shift("lind", dt, speed, gradc, divr, 0.5, h)
    lind2 = _shift("lind", dt / 2, speed, gradc, divr, 0.5, h)
    np.testing.assert_array_equal(lind1, lind2)


def test_skillen_cap():
    gradc = np.array([[1e6, -1e6], [0.0, 0.0], [0.0, 0.0]])
    got = _shift("skillen", 1e-3, 1.0, gradc, np.full(3, 2.0), cap=1e-4)
    np.testing.assert_array_equal(got[0], [-1e-4, 1e-4])


def test_dambreak_with_skillen_shifting(case, run_case):
    """The dam break with Skillen shifting follows the front speed of Martin & Moyce for
    T >= 1.5 as Lind does (measured at n_width 20: Skillen +1.7 % / -0.8 % against the
    1.125 in / 2.25 in series, Lind +2.2 % / -0.8 %; the two speeds differ by 0.5 %)."""
    sets = {"n_width": 20}
    sk, _ = run_case(case("dambreak_2d"), dict(sets, shifting="skillen"))
    li, _ = run_case(case("dambreak_2d"), dict(sets, shifting="lind"))
    assert sk["status"] == li["status"] == "completed"
    for series in sk["front_speed"]:
        assert abs(sk["front_speed"][series]["rel_error"]) < 0.05
        assert sk["front_speed"][series]["sim"] == pytest.approx(
            li["front_speed"][series]["sim"], rel=0.015)


def _lattice_under_a_free_surface(surface, steps=20, n=10, perturb=0.0):
    """A fluid lattice n dp deep at rest on an mDBC bed, periodic in x, no gravity: nothing
    but shifting can move it. Returns (the particles' height / dp at the start, their
    vertical displacement / dp after `steps` steps of Lind shifting), each particle moved
    first by up to +/- `perturb` dp in each direction (seeded). The model switches
    are the dam break's (cases/dambreak_2d.py), whose kernel other tests compile."""
    dp = 1e-4
    lx = 10 * dp
    s = Scene(dim=2, dp=dp, gravity=(0, 0, 0), fluid=Fluid(rho0=1000.0, nu=1e-6))
    s.set_periodic("x", 0.0, lx)
    s.add_fluid(Box((0, 0, 0), (lx, 0, n * dp)))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (lx, 0, 0)), name="bed")
    s.viscosity = "laminar+artificial"
    s.shifting = "lind"
    s.shifting_surface = surface
    s.velocity_scale = 1e-3
    s.length_scale = n * dp
    sim = Simulation(s, progress=False)

    def fluid_by_id():
        a = sim.stepper.state.arrays
        fl = a["kind"] == 0
        return a["pos"][fl][np.argsort(a["pid"][fl])]

    if perturb:
        a = sim.stepper.state.arrays
        fl = a["kind"] == 0
        rng = np.random.default_rng(7)
        a["pos"][fl] += rng.uniform(-perturb * dp, perturb * dp, a["pos"][fl].shape)
        sim.stepper.rates_fresh = False     # the rates of the unperturbed lattice are stale
    start = fluid_by_id()
    for _ in range(steps):
        sim.stepper.step()
    return start[:, 1] / dp, (fluid_by_id() - start)[:, 1] / dp


def test_shifting_surface_treatments_on_a_lattice_at_rest():
    """'surface' (Lind et al. 2012: only the surface particles, div r < 1.5, are spared)
    pushes the layer beneath the surface up into the unshifted one, and the whole column
    follows: after 20 steps the second layer has risen 0.135 dp and the bottom one
    0.0035 dp (measured; asserted > 0.05 and > 1e-3 dp). This is what makes a belt surge's
    front creep forward at +0.24 U_b (validation/report/surge.md). 'truncated' spares every
    particle whose support the surface truncates; the lattice's complete supports have
    grad C = 0, so nothing moves (asserted < 1e-12 dp)."""
    z, dz = _lattice_under_a_free_surface("surface")
    top = z.max()
    assert dz[np.isclose(z, top - 1.0)].min() > 0.05
    assert dz[np.isclose(z, z.min())].min() > 1e-3
    assert np.all(dz[np.isclose(z, top)] >= -1e-12)     # nothing sinks
    _, dz = _lattice_under_a_free_surface("truncated")
    assert np.abs(dz).max() < 1e-12


def test_band_treatment_spares_the_surface_band_of_a_disordered_lattice():
    """On a lattice perturbed by up to 0.1 dp, grad C is set by the disorder everywhere.
    'truncated' spares the two top layers (supports the surface truncates) and shifts the
    third, whose support is complete (measured: up to 0.10 dp in 20 steps; asserted
    > 0.01 dp). 'band' also spares every particle whose support (2h = 2.83 dp) holds a
    surface particle (div r < 1.5): the top three layers stay (asserted < 1e-12 dp) and
    the bulk below is still shifted (measured up to 0.16 dp; asserted > 0.01 dp)."""
    def largest_shift(surface):
        z, dz = _lattice_under_a_free_surface(surface, perturb=0.1, n=14)
        layer = np.rint(z.max() - z)           # 0 = the top layer
        return lambda k: np.abs(dz[layer == k]).max()
    truncated = largest_shift("truncated")
    band = largest_shift("band")
    assert max(truncated(0), truncated(1)) < 1e-12
    assert truncated(2) > 0.01
    assert max(band(0), band(1), band(2)) < 1e-12
    assert band(3) > 0.01


def _perturbed_periodic_box(shifting, continuity, viscosity, perturb, seed, dp=1e-3, n=16,
                            speed=1e-3):
    """A fully periodic box of n x n fluid particles (no surface, no walls, no gravity)
    with `shifting` and `shifting_continuity = continuity`, each particle moved by up to
    +/- `perturb` dp (seeded); its first step computes the rates afresh. Returns the
    Simulation."""
    length = n * dp
    s = Scene(dim=2, dp=dp, gravity=(0, 0, 0), fluid=Fluid(rho0=1000.0, nu=1e-6))
    s.set_periodic("x", 0.0, length)
    s.set_periodic("z", 0.0, length)
    s.add_fluid(Box((0, 0, 0), (length, 0, length)))
    s.viscosity = viscosity
    s.shifting = shifting
    s.shifting_continuity = continuity
    s.velocity_scale = speed
    s.length_scale = length
    sim = Simulation(s, progress=False)
    a = sim.stepper.state.arrays
    rng = np.random.default_rng(seed)
    a["pos"] += rng.uniform(-perturb * dp, perturb * dp, a["pos"].shape)
    sim.stepper.rates_fresh = False     # the rates of the unperturbed lattice are stale
    return sim


def test_shift_counted_in_the_density_follows_the_particles_spacing(perturb=0.05, steps=5):
    """`shifting_continuity = 'divergence'`: a shift changes the density by -rho div(dr),
    so the density follows what the particles' spacing says. On a fully periodic box
    perturbed by up to 0.05 dp (no surface, no walls, no gravity), 5 steps of Lind
    shifting change the summation density sum_j m_j W_ij by about 1 %; the continuity
    density must follow it particle by particle (measured: slope 1.11, correlation 0.998;
    asserted slope 1 within 0.2 and correlation > 0.95). With 'none' the continuity
    density does not move at all (asserted < 1e-12): the shift rearranges the particles
    and no density records it."""
    from scipy.spatial import cKDTree
    from sphdem.kernels import wendland_alpha, wendland_w

    dp, n = 1e-3, 16
    changes = {}
    for mode in ("none", "divergence"):
        st = _perturbed_periodic_box("lind", mode, "laminar+artificial", perturb, 3,
                                     dp, n).stepper
        box = np.array([n * dp, n * dp])

        def by_id():
            a = st.state.arrays             # the sort swaps the arrays each step
            order = np.argsort(a["pid"])
            p = np.mod(a["pos"][order], box)
            tree = cKDTree(p, boxsize=box)
            h = st.p.h
            pairs = tree.sparse_distance_matrix(tree, 2 * h, output_type="coo_matrix")
            w = np.array([wendland_w(r, h, wendland_alpha(h, 2)) for r in pairs.data])
            summed = np.bincount(pairs.row, w * a["mass"][order][pairs.col], len(p))
            summed += a["mass"][order] * wendland_w(0.0, h, wendland_alpha(h, 2))
            return summed, a["rho"][order].copy()

        sum0, rho0 = by_id()
        for _ in range(steps):
            st.step()
        sum1, rho1 = by_id()
        changes[mode] = (sum1 / sum0 - 1, rho1 / rho0 - 1)
    assert np.abs(changes["none"][1]).max() < 1e-12
    d_sum, d_rho = changes["divergence"]
    assert np.std(d_sum) > 1e-3                    # the shift did rearrange the box
    slope = np.sum(d_sum * d_rho) / np.sum(d_sum * d_sum)
    assert abs(slope - 1) < 0.2
    assert np.corrcoef(d_sum, d_rho)[0, 1] > 0.95


def test_taylor_correction_carries_the_velocity_with_the_shift():
    """`shifting_continuity = 'divergence_taylor'` also sets u_i += dr_i . grad u_i, so a
    particle shifted across a shear layer takes the velocity of where it lands. A periodic
    box perturbed by up to 0.1 dp carrying u_x = U sin(2 pi z / L), one step (before the
    density the shift changed acts on the pressure); the rms departure of u_x from
    U sin(2 pi z / L) at each particle's new z, in U: without shifting it is the step's
    own viscous change on the perturbed particles (measured 2.94e-3); Lind shifting with
    'divergence' (no velocity correction) adds dr . grad u (measured 6.62e-3; asserted
    > 1.5 x the unshifted); with the correction it is back to the unshifted one
    (measured 2.97e-3; asserted within 5 % of it)."""
    dp, n, speed = 1e-3, 16, 1e-3
    length = n * dp
    misfit = {}
    for shifting, mode in (("none", "none"), ("lind", "divergence"),
                           ("lind", "divergence_taylor")):
        sim = _perturbed_periodic_box(shifting, mode, "laminar", 0.1, 5, dp, n, speed)
        a = sim.stepper.state.arrays
        a["vel"][:, 0] = speed * np.sin(2 * np.pi * a["pos"][:, 1] / length)
        a["vel"][:, 1] = 0.0
        sim.stepper.step()
        a = sim.stepper.state.arrays        # the sort swapped the arrays
        field = speed * np.sin(2 * np.pi * a["pos"][:, 1] / length)
        misfit[mode] = np.sqrt(np.mean((a["vel"][:, 0] - field) ** 2)) / speed
    assert misfit["divergence"] > 1.5 * misfit["none"]
    assert misfit["divergence_taylor"] == pytest.approx(misfit["none"], rel=0.05)
