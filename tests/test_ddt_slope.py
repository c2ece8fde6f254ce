"""Issue 7, density diffusion on slopes: `Scene.hydrostatic_gravity` chooses the gravity
whose hydrostatic pressure the Fourtakas term removes. None keeps today's value (gravity
without its periodic components) bit for bit; a bad value is a SceneError naming it; on a
finite film between end walls (cases/slope_film_2d.py) the bed-normal choice removes the
term's along-slope drift, which the full gravity drives in proportion to g sin(theta)."""
import math

import numpy as np
import pytest

from sphdem.build import build
from sphdem.case import defaults
from sphdem.fluid.eos import density_from_pressure
from sphdem.geometry import SceneError
from sphdem.kinds import FLUID
from sphdem.stepper import Stepper


def _params(module, **kw):
    p = defaults(module.PARAMS)
    p.update(kw)
    return p


def test_default_is_todays_ddt_gravity(case):
    """hydrostatic_gravity=None gives build()'s former ddt_gravity, gravity with its
    periodic components zeroed, exactly (the periodic film of film_2d); on that film the
    bed-normal choice is the same vector; on the closed slope film None is the full
    gravity."""
    film = case("film_2d")
    scene = film.build(_params(film, n_depth=8, n_length=4))
    assert scene.hydrostatic_gravity is None
    params, _, _ = build(scene)
    expected = np.where(params.periodic, 0.0, params.gravity)
    assert params.ddt_gravity.dtype == expected.dtype
    assert np.array_equal(params.ddt_gravity, expected)
    assert params.ddt_gravity[0] == 0.0 and params.ddt_gravity[1] == params.gravity[1]
    scene.set_hydrostatic_normal_to((0, 0, 1))
    assert np.allclose(build(scene)[0].ddt_gravity, expected, rtol=0, atol=1e-15)

    slope = case("slope_film_2d")
    params, _, _ = build(slope.build(_params(slope, n_depth=4, hydrostatic="default")))
    assert np.array_equal(params.ddt_gravity, params.gravity)


def test_set_hydrostatic_normal_to():
    """The component of gravity along the (normalised) bed normal, in 3D too."""
    from sphdem import Scene
    th = math.radians(20.0)
    g = 9.81 * np.array([math.sin(th), 0.0, -math.cos(th)])
    s = Scene(dim=3, dp=0.01, gravity=g)
    assert s.set_hydrostatic_normal_to((0, 0, 5)) is s
    assert np.allclose(s.hydrostatic_gravity, (0, 0, -9.81 * math.cos(th)), rtol=0, atol=1e-14)
    n = np.array([-math.sin(th), 0.0, math.cos(th)])      # normal of a bed tilted by theta
    s = Scene(dim=3, dp=0.01, gravity=(0, 0, -9.81)).set_hydrostatic_normal_to(n)
    assert np.allclose(s.hydrostatic_gravity, -9.81 * math.cos(th) * n, rtol=0, atol=1e-14)


@pytest.mark.parametrize("bad", [(0.0, -9.81), (0.0, 0.0, float("nan")),
                                 (0.0, 0.0, float("inf")), "down", (1, 2, 3, 4)])
def test_bad_hydrostatic_gravity(case, bad):
    film = case("film_2d")
    scene = film.build(_params(film, n_depth=8, n_length=4))
    scene.hydrostatic_gravity = bad
    with pytest.raises(SceneError, match="hydrostatic_gravity"):
        build(scene)


@pytest.mark.parametrize("bad", [(0, 0, 0), (0, 1), (0, float("nan"), 1)])
def test_bad_bed_normal(bad):
    from sphdem import Scene
    with pytest.raises(SceneError, match="set_hydrostatic_normal_to"):
        Scene(dim=2, dp=0.01).set_hydrostatic_normal_to(bad)


def _ddt_on_lubrication_state(module, hydrostatic, n_depth=8, theta_deg=10.0,
                              diffusion="fourtakas"):
    """The solver's drho/dt on the film at rest with the bed-normal hydrostatic density
    rho(p = rho0 g cos(theta) (H - z)): with zero velocity it is the density-diffusion term
    alone. Returns (drho of the fluid, x, its V_a, params, case params)."""
    p = _params(module, n_depth=n_depth, theta_deg=theta_deg, hydrostatic=hydrostatic,
                diffusion=diffusion)
    params, state, _ = build(module.build(p))
    a = state.arrays
    f = a["kind"] == FLUID
    gn = p["g"] * math.cos(math.radians(theta_deg))
    a["rho"][f] = density_from_pressure(1000.0 * gn * (p["depth"] - a["pos"][f, 1]), 1000.0,
                                        params.tait_b, params.gamma)
    stepper = Stepper(params, state)
    stepper.sort()
    stepper.rates(0.0)
    a = stepper.state.arrays
    f = a["kind"] == FLUID
    return stepper.drho[f], a["pos"][f, 0], a["mass"][f] / a["rho"][f], params, p


def test_ddt_drift_on_lubrication_state(case):
    """On the lubrication state of the closed film (theta = 10 degrees, 8 particles
    across, 20 H long), in units of the pressure rate rho0 g cos(theta) H per acoustic time
    H/c0. Measured:

    * bed_normal: max |drho/dt| 0.0054 everywhere (the paper's hydrostatic part is the
      density difference from zero pressure, too steep at depth: see the next test; the
      same in the middle and at the end walls), the
      along-slope transport through the middle 0.0000 x delta_phi h g sin(theta) H / c0;
    * gravity: 0.0053 in the middle but 0.0229 within H of the end walls (4.3x), which feed
      a transport of 0.91 x delta_phi h g sin(theta) H / c0 (0.92 at 10 across, 0.95 at
      20: the film's depth less the truncated supports at bed and surface) down the slope.
    """
    mod = case("slope_film_2d")
    out = {}
    for hs in ("bed_normal", "gravity"):
        d, x, vol, params, p = _ddt_on_lubrication_state(mod, hs)
        hn = p["depth"]
        lf = p["length"] * hn
        gn, ga = (p["g"] * f(math.radians(p["theta_deg"])) for f in (math.cos, math.sin))
        unit = params.c0 ** 2 / (1000.0 * gn * hn) * hn / params.c0
        mid = np.abs(x - 0.5 * lf) < 0.25 * lf
        ends = (x < hn) | (x > lf - hn)
        vd = vol * d / 1000.0
        transport = 0.5 * (vd[x > 0.5 * lf].sum() - vd[x <= 0.5 * lf].sum())
        q_full = params.delta_phi * params.h * ga * hn / params.c0
        out[hs] = (np.abs(d[mid]).max() * unit, np.abs(d[ends]).max() * unit,
                   transport / q_full)
    bn, gr = out["bed_normal"], out["gravity"]
    assert bn[0] < 0.012 and bn[1] < 0.012                 # 0.0054 measured
    assert abs(bn[2]) < 0.01                               # 0.0000
    assert gr[0] == pytest.approx(bn[0], rel=0.05)         # middle: the same
    assert gr[1] > 3.0 * bn[1]                             # end walls: 4.3x
    assert 0.8 < gr[2] < 1.0                               # 0.91


def test_slope_film_pressure_and_drift(case, run_case):
    """cases/slope_film_2d.py at 8 particles across (1920 particles, 1671 steps, ~7 s a
    run on one core), Re = 0.5, theta = 10 degrees, 2 viscous times. Measured:

    * pressure RMS error in the middle half, relative to rho0 g cos(theta) H:
      bed_normal 0.01585, gravity 0.01588 (mean 0.0051 with either); near the end walls
      0.0650 and 0.0655. The choice does not show in the pressure (ratio 0.998): the end
      walls feed the spurious density in at ~0.02 rho0 g cos(theta) H per acoustic time,
      and the flow turns it into a change of volume (a creeping film relaxes its pressure
      within acoustic times), so the pressure cannot separate the settings by any factor;
    * the drift does: along-slope transport by the term through the middle, in units of
      delta_phi h g sin(theta) H / c0: gravity 0.68 (0.12 % of the Nusselt flux),
      bed_normal -0.21 (what the film's own density gradient diffuses), 3.3x smaller.
    """
    mod = case("slope_film_2d")
    res = {}
    for hs in ("bed_normal", "gravity"):
        s, _ = run_case(mod, {"n_depth": 8, "hydrostatic": hs})
        assert s["status"] == "completed"
        res[hs] = s
    bn, gr = res["bed_normal"], res["gravity"]
    assert bn["pressure_rms_rel_error"] < 0.03                 # 0.0140 measured
    assert gr["pressure_rms_rel_error"] < 0.04                 # 0.0159
    # bed-normal also starts from the bed-normal hydrostatic density: 12 % lower error
    assert bn["pressure_rms_rel_error"] < 0.95 * gr["pressure_rms_rel_error"]
    assert bn["pressure_rms_rel_error_ends"] < 0.15            # 0.065
    assert abs(bn["pressure_slope_rel"]) < 0.05                # 0.011: no along-slope gradient
    assert 0.45 < gr["ddt_transport_rel_full_gravity"] < 0.95  # 0.68
    assert abs(bn["ddt_transport_rel_full_gravity"]) < 0.4     # -0.21
    assert (gr["ddt_transport_rel_full_gravity"]
            > 2.5 * abs(bn["ddt_transport_rel_full_gravity"]))  # 3.3x
    assert abs(gr["ddt_transport_rel_nusselt"]) < 0.003        # 0.0012: small next to the flow


def test_local_level_hydrostatic_part_is_exact_on_the_tait_state(case):
    """'fourtakas_local' subtracts rho0 g.r_ab / c_ab^2 with the Tait sound speed of the
    pair's mean pressure: on the same exactly hydrostatic state (Tait densities, bed-normal
    gravity, P/B = 0.069 at the bed) its term is zero to the cubic order of the pair's
    pressure step, where the paper's form, the difference between P^H and zero pressure,
    leaves the EOS's change of slope with depth. Measured, in the unit of the test above:
    fourtakas 5.3e-3, fourtakas_local 1.0e-6, everywhere."""
    mod = case("slope_film_2d")
    peak = {}
    for diffusion in ("fourtakas", "fourtakas_local"):
        d, _, _, params, p = _ddt_on_lubrication_state(mod, "bed_normal", diffusion=diffusion)
        gn = p["g"] * math.cos(math.radians(p["theta_deg"]))
        unit = params.c0 ** 2 / (1000.0 * gn * p["depth"]) * p["depth"] / params.c0
        peak[diffusion] = np.abs(d).max() * unit
    assert peak["fourtakas"] > 3e-3                        # 5.3e-3
    assert peak["fourtakas_local"] < 3e-6                  # 1.0e-6


def test_film_lattice_keeps_its_depth_with_the_local_level(case, run_case):
    """The residual the paper's form diffuses is quadratic in depth, and a film turns the
    density it moves into a change of volume: on the periodic film (cases/film_2d.py,
    10 across, Re = 1, to 12 h^2/nu) its top particle layer sinks while the density, and
    the sum of m / rho, stay. Measured: the top layer 0.046 dp below its start with
    'fourtakas', 0.013 dp with 'fourtakas_local' (most of it the first settling; over
    27 h^2/nu the paper's form went on to 0.085 dp from t = 3 h^2/nu, the local one
    0.003 dp); the surface speed error 0.58 % and 0.56 %."""
    mod = case("film_2d")
    drop, surface = {}, {}
    for diffusion in ("fourtakas", "fourtakas_local"):
        s, sim = run_case(mod, {"n_depth": 10, "t_visc": 12.0, "frames": 1,
                                "diffusion": diffusion})
        a = sim.stepper.state.arrays
        dp = sim.stepper.p.dp
        z = a["pos"][a["kind"] == FLUID, -1]
        drop[diffusion] = 9.5 - z[z > 9 * dp].mean() / dp
        surface[diffusion] = s["surface_velocity_rel_error"]
    assert drop["fourtakas"] > 0.03                        # 0.046
    assert drop["fourtakas_local"] < 0.5 * drop["fourtakas"]   # 0.013
    assert abs(surface["fourtakas_local"]) < 0.01          # 0.56 %
