"""The quadratic no-slip image of mDBC walls (slip='noslip_quadratic', walls/mdbc.py)
against the mirror image (slip='noslip', English et al. 2022): exact images of quadratic
shear flows, the same image as the mirror's for linear ones, a fit record that the
refresh between fits reproduces, and what it changes in the channel cases."""
import numpy as np
import pytest

from sphdem import Box, Fluid, Plane, Scene
from sphdem.kinds import FLUID
from sphdem.run import Simulation

N_DEPTH = 20


def wall_images(slip, a, b, belt=0.0, dim=2):
    """vel_visc (x) of the active wall particles under a still film whose velocity is
    u = belt + a z + b z^2 over a flat wall sliding at `belt` (z normal to the wall), and
    that quadratic at the wall particles; (z_b, image, quadratic, stepper)."""
    hn, dp = 1.0, 1.0 / N_DEPTH
    ly = 12 * dp if dim == 3 else 0.0
    s = Scene(dim=dim, dp=dp, gravity=(0, 0, -1.0), fluid=Fluid(rho0=1000.0, nu=1e-2))
    s.set_periodic("x", 0.0, 12 * dp)
    if dim == 3:
        s.set_periodic("y", 0.0, ly)
    s.add_fluid(Box((0, 0, 0), (12 * dp, ly, hn)))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (12 * dp, ly, 0)), name="bed",
               slip=slip, surface_velocity=(belt, 0, 0))
    s.domain = ((0, 0, -hn), (12 * dp, ly, 3 * hn))
    s.velocity_scale, s.length_scale, s.t_end, s.output_interval = 1.0, hn, 1.0, 1.0
    st = Simulation(s, progress=False).stepper
    st.sort()
    arr = st.state.arrays
    nf = st.n_fluid
    z = arr["pos"][:nf, dim - 1]
    arr["vel"][:nf, 0] = belt + a * z + b * z * z
    arr["vel"][:nf, 1:] = 0.0
    st.rates(0.0)
    wall = st.active_mdbc[:st.n_active_mdbc]
    zb = arr["pos"][wall, dim - 1]
    return zb, arr["vel_visc"][wall, 0].copy(), belt + a * zb + b * zb * zb, st


def test_quadratic_image_is_exact_for_a_quadratic_shear_flow():
    """u = U + z - 2 z^2 over a belt at U: the quadratic image is the profile continued
    into the wall to round-off (measured 7e-16), where the mirror image 2 U - u(z_g) is
    off by 2 |b| d^2 (2.5e-2 at d = 1.5 dp, 2.2e-3 at 0.5 dp)."""
    for belt in (0.0, -0.3):
        zb, image, exact, _ = wall_images("noslip_quadratic", 1.0, -2.0, belt)
        assert zb.size > 0
        np.testing.assert_allclose(image, exact, rtol=0, atol=1e-12)
        zb, mirror, exact, _ = wall_images("noslip", 1.0, -2.0, belt)
        np.testing.assert_allclose(mirror - exact, -2 * -2.0 * zb ** 2, rtol=0, atol=5e-3)


def test_quadratic_image_is_exact_in_3d():
    """The same flow over a 3D bed (periodic in x and y): exact to round-off too."""
    zb, image, exact, _ = wall_images("noslip_quadratic", 1.0, -2.0, -0.3, dim=3)
    assert zb.size > 0
    np.testing.assert_allclose(image, exact, rtol=0, atol=1e-12)


def test_quadratic_image_equals_the_mirror_for_a_linear_flow():
    """Couette-like u = 0.4 + 2 z over a belt at 0.4: both images are the line continued
    (the mirror of a linear profile is its continuation)."""
    _, quad, exact, _ = wall_images("noslip_quadratic", 2.0, 0.0, 0.4)
    _, mirror, _, _ = wall_images("noslip", 2.0, 0.0, 0.4)
    np.testing.assert_allclose(quad, exact, atol=1e-12)
    np.testing.assert_allclose(mirror, exact, atol=1e-12)


def test_refresh_between_fits_keeps_the_quadratic_image():
    """With mdbc_refit='step' the corrector applies the fit record (4 v_w - u_b for the
    quadratic image): refreshed at the fit's own time and surface velocity it gives the
    fitted image back."""
    _, image, _, st = wall_images("noslip_quadratic", 1.0, -2.0, -0.3)
    a = st.state.arrays
    a["vel_visc"][:] = np.nan
    st.rates(0.0, refit=False)
    wall = st.active_mdbc[:st.n_active_mdbc]
    np.testing.assert_allclose(a["vel_visc"][wall, 0], image, rtol=0, atol=1e-12)


@pytest.mark.parametrize("case_name, sets, key, measured", [
    # the renormalised operator in both: the image's kink was the error left at the wall
    ("poiseuille_2d", {"n_gap": 20, "viscosity": "laminar_renormalised"}, "l2_error_rel",
     (0.00467, 0.00124)),
    ("film_2d", {"n_depth": 10}, "linf_error_rel", (0.00931, 0.00570)),
])
def test_quadratic_image_lowers_the_channel_error(case, run_case, case_name, sets, key,
                                                  measured):
    """Against the start-up series (measured mirror / quadratic): Poiseuille L/dp = 20
    L2 0.47 / 0.12 %, the film h/dp = 10 Linf 0.93 / 0.57 % (at h/dp = 20 0.53 / 0.44 %).
    Each run within 10 % of its measured error, and the quadratic image below the
    mirror's by 30 % at least."""
    errors = []
    for slip, ref in zip(("noslip", "noslip_quadratic"), measured):
        s, _ = run_case(case(case_name), dict(sets, slip=slip))
        assert s["status"] == "completed"
        errors.append(s[key])
        assert abs(s[key] / ref - 1) < 0.1, (slip, s[key])
    assert errors[1] < 0.7 * errors[0]
