"""Particles from shapes: counts match volumes, wall normals point to the mirror image
across the surface (exact shapes), and mesh normals agree with the exact ones."""
import os

import numpy as np
import pytest
import trimesh

from sphdem import Box, Fluid, Mesh, Plane, Scene, Sphere, Tank
from sphdem.build import build
from sphdem.geometry import wall_particles
from sphdem.kinds import FLUID

GEOM = os.path.join(os.path.dirname(__file__), "..", "geometry")


def test_tank_layers_and_corner_normals():
    t = Tank((0, 0, 0), (1, 0, 1)).bind(2)
    dp = 0.05
    p, n = wall_particles(t, dp, 3 * dp, np.zeros(2), [None, None])
    ghost = p + n
    # every ghost lies inside the tank, at the mirror distance
    assert np.all(ghost > 0, axis=1).all() and np.all(ghost[:, 0] < 1)
    depth = -t.signed_distance(p)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 2 * depth, rtol=1e-12)
    # bottom-left corner particle mirrors through the corner point (0, 0)
    i = np.argmin(np.linalg.norm(p - [-0.025, -0.025], axis=1))
    np.testing.assert_allclose(ghost[i], [0.025, 0.025], atol=1e-12)
    # three layers under the bottom
    under = p[(p[:, 0] > 0) & (p[:, 0] < 1)]
    assert sorted(set(np.round(under[under[:, 1] < 0, 1], 6))) == [-0.125, -0.075, -0.025]


def test_mesh_fluid_volume_3d():
    s = Scene(dim=3, dp=0.01)
    s.add_fluid(Mesh(trimesh.creation.icosphere(subdivisions=4, radius=0.1),
                     translate=(0.2, 0.2, 0.2)))
    _, st, info = build(s)
    vol = info["n_fluid"] * 0.01 ** 3
    assert vol == pytest.approx(4 / 3 * np.pi * 0.1 ** 3, rel=0.03)


def test_mesh_wall_normals_match_box():
    """A box given as an STL mesh gives the same wall particles and ghost vectors as the
    exact Box on its faces (nearest-surface-point normals)."""
    dp = 0.01
    exact = Box((0.0, 0.0, 0.0), (0.1, 0.1, 0.2)).bind(3)
    mesh = Mesh(os.path.join(GEOM, "block.stl")).bind(3)
    pe, ne = wall_particles(exact, dp, 2 * dp, np.zeros(3), [None] * 3)
    pm, nm = wall_particles(mesh, dp, 2 * dp, np.zeros(3), [None] * 3)
    assert len(pe) == len(pm)
    oe, om = np.lexsort(pe.T), np.lexsort(pm.T)
    np.testing.assert_allclose(pe[oe], pm[om], atol=1e-9)
    # where the nearest face is unique (not on an edge's bisector) the vectors agree
    q = pe[oe]
    faces = np.sort(np.concatenate([q, [0.1, 0.1, 0.2] - q], axis=1), axis=1)
    ok = faces[:, 1] - faces[:, 0] > 1e-9
    np.testing.assert_allclose(ne[oe][ok], nm[om][ok], atol=1e-5 * dp)  # trimesh ~1e-9 m
    assert ok.mean() > 0.5


def test_periodic_plane_walls_and_fluid():
    s = Scene(dim=2, dp=0.1, gravity=(0, 0, 0), body_force=(1, 0, 0), fluid=Fluid(nu=1.0))
    s.set_periodic("x", 0.0, 1.0)
    s.add_fluid(Box((0, 0, 0), (1, 0, 1)))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (1, 0, 0)), name="bottom")
    _, st, info = build(s)
    assert info["n_fluid"] == 100
    assert info["n_wall"] == 10 * info["wall_layers"]["bottom"]
    wall = st.arrays["kind"] != FLUID
    np.testing.assert_allclose(st.arrays["normal"][wall][:, 0], 0.0)
    np.testing.assert_allclose(st.arrays["normal"][wall][:, 1], -2 * st.arrays["pos"][wall][:, 1])


def test_sphere_obstacle_normals():
    sp = Sphere((0.5, 0, 0.5), 0.2).bind(2)
    p, n = wall_particles(sp, 0.02, 0.06, np.zeros(2), [None, None])
    ghost = p + n
    r_p = np.linalg.norm(p - sp.center, axis=1)
    r_g = np.linalg.norm(ghost - sp.center, axis=1)
    np.testing.assert_allclose(r_g - 0.2, 0.2 - r_p, atol=1e-12)
