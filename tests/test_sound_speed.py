"""The automatic sound speed (Morris et al. 1997 criteria, METHOD.md section 2) does not
depend on how the scene is oriented: its gravity velocity scale sqrt(2 |g| H) uses the
fluid's drop projected on g, not the bounding box's signed extent (0 at 45 degrees)."""
import math

import numpy as np
import pytest

from sphdem import Box, Fluid, Scene, Tank
from sphdem.build import build, choose_sound_speed

G = 9.81
DP = 0.01


def tilted(deg):
    """Gravity of magnitude G rotated by `deg` from -z towards +x."""
    t = math.radians(deg)
    return np.array([G * math.sin(t), 0.0, -G * math.cos(t)])


def corner_scene(sign=1.0, deg=30.0, dim=2, walls=True):
    """A block in the lower corner of a tank, gravity tilted towards the far wall;
    sign=-1 is its mirror image x -> -x."""
    w = 0.04 if dim == 3 else 0.0
    s = Scene(dim=dim, dp=DP, gravity=tilted(deg) * np.array([sign, 1.0, 1.0]),
              fluid=Fluid(nu=1e-6))
    lo, hi = sorted([0.0, sign * 0.1])
    s.add_fluid(Box((lo, 0, 0), (hi, w, 0.1)))
    if walls:
        tlo, thi = sorted([0.0, sign * 0.5])
        s.add_wall(Tank((tlo, 0, 0), (thi, w, 0.3)), name="tank")
    return s


@pytest.mark.parametrize("dim,walls", [(2, True), (2, False), (3, True)])
def test_mirror_image_same_c0(dim, walls):
    # the lattice is symmetric about the origin, so the mirrored scene is the same
    # particle set mirrored: c0 must agree to round-off
    _, _, a = build(corner_scene(+1.0, dim=dim, walls=walls))
    _, _, b = build(corner_scene(-1.0, dim=dim, walls=walls))
    assert a["c0_reason"] == b["c0_reason"] == "mach"
    assert b["c0"] == pytest.approx(a["c0"], rel=1e-12)
    assert b["height_scale"] == pytest.approx(a["height_scale"], rel=1e-12)


def rotate_xz(points, deg, dim):
    """Rotate scene-column points (x, z in 2D; x, y, z in 3D) by `deg` in the x-z plane."""
    t = math.radians(deg)
    r = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    out = np.array(points, float, copy=True)
    iz = 1 if dim == 2 else 2
    xz = out[:, [0, iz]] @ r.T
    out[:, 0], out[:, iz] = xz[:, 0], xz[:, 1]
    return out


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("deg", [30.0, 45.0])
@pytest.mark.parametrize("tilt", [0.0, 20.0])
def test_rotated_scene_same_c0(dim, deg, tilt):
    # The lattice is axis-aligned, so a rotated Scene does not lay the rotated particles;
    # rotate the built particles, wall surface points and gravity together instead.
    scene = corner_scene(+1.0, deg=tilt, dim=dim)
    params, state, info = build(scene)
    a = state.arrays
    fluid = a["kind"] == 0
    fpos, wsurf = a["pos"][fluid], a["pos"][~fluid] + 0.5 * a["normal"][~fluid]
    g = params.gravity
    periodic = np.zeros(dim, bool)
    body = np.zeros(dim)
    rot = choose_sound_speed(scene, rotate_xz(fpos, deg, dim), rotate_xz(g[None], deg, dim)[0],
                             body, periodic, wall_surface=rotate_xz(wsurf, deg, dim))
    assert info["c0_reason"] == rot["c0_reason"] == "mach"
    assert rot["c0"] == pytest.approx(info["c0"], rel=1e-9)
    assert rot["height_scale"] == pytest.approx(info["height_scale"], rel=1e-9)


def free_block_scene(deg=45.0):
    s = Scene(dim=2, dp=DP, gravity=tilted(deg), fluid=Fluid(nu=1e-6))
    s.add_fluid(Box((0, 0, 0), (0.1, 0, 0.1)))
    return s


def test_45_degrees_free_block_drop():
    # square block, particle centres dp/2 inside each face; along g = (1, -1)/sqrt(2) the
    # centres span ((a - dp) + (a - dp))/sqrt(2); H adds one dp as for an upright column
    # (the old bounding-box estimate |ext . g| was 0 here)
    a = 0.1
    _, _, info = build(free_block_scene())
    drop = 2.0 * (a - DP) / math.sqrt(2.0) + DP
    assert info["height_source"] == "fluid extent along g"
    assert info["height_scale"] == pytest.approx(drop, rel=1e-9)
    assert info["velocity_scale"] == pytest.approx(math.sqrt(2.0 * G * drop), rel=1e-9)
    assert info["c0"] == pytest.approx(10.0 * math.sqrt(2.0 * G * drop), rel=1e-9)


def test_45_degrees_block_slides_to_foot_of_slope():
    # block in the upper corner of the slope a 45-degree gravity makes of the tank floor:
    # it can slide to the tank's far corner (0.5, 0), the lowest wall point along g. H runs
    # from the fluid's top surface (dp/2 above its top particle at (dp/2, b - dp/2)) to it.
    b, foot = 0.1, np.array([0.5, 0.0])
    ghat = np.array([1.0, -1.0]) / math.sqrt(2.0)
    _, _, info = build(corner_scene(+1.0, deg=45.0))
    top_particle = np.array([DP / 2, b - DP / 2])
    drop = (foot - top_particle) @ ghat + DP / 2
    assert info["height_source"] == "fluid top to lowest wall surface along g"
    assert info["height_scale"] == pytest.approx(drop, rel=1e-9)
    assert info["velocity_scale"] == pytest.approx(math.sqrt(2.0 * G * drop), rel=1e-9)


def test_upright_tank_height_is_the_column():
    # axis-aligned gravity: H is the column height itself, the floor adds nothing
    _, _, info = build(corner_scene(+1.0, deg=0.0))
    assert info["height_source"] == "fluid extent along g"
    assert info["height_scale"] == pytest.approx(0.1, rel=1e-12)


def test_45_degrees_domain_headroom():
    # the automatic domain leaves headroom against g of SPLASH_HEADROOM x the fluid's
    # projected extent + 2h, split over x and z at 45 degrees (the bounding-box estimate
    # left only 2h)
    from sphdem.build import SPLASH_HEADROOM
    scene = free_block_scene()
    params, state, info = build(scene)
    pos, h = state.arrays["pos"], scene.h
    room = SPLASH_HEADROOM * 2.0 * (0.1 - DP) / math.sqrt(2.0) + 2.0 * h
    assert info["domain_hi"][1] == pytest.approx(pos[:, 1].max() + 2.0 * h + room / math.sqrt(2.0),
                                                 rel=1e-12)
    assert info["domain_lo"][0] == pytest.approx(pos[:, 0].min() - 2.0 * h - room / math.sqrt(2.0),
                                                 rel=1e-12)
