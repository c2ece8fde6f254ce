"""Mesh walls as contact surfaces (sphdem/bodies/meshwall.py): the exact signed distance
to a closed triangle mesh against trimesh's, and a sphere's contact on a meshed solid
against the same contact on the analytic primitive (Hertz on a plane; the Hertz force
along the normal from the nearest edge)."""
import math

import numpy as np
import pytest
import trimesh

from sphdem.bodies.materials import Material, pair_properties
from sphdem.bodies.meshwall import BIG, mesh_distance, mesh_wall_arrays
from sphdem.bodies.shapes import Sphere
from sphdem.build import build
from sphdem.geometry import Mesh, Plane
from sphdem.scene import Scene
from sphdem.stepper import Stepper

G = 9.81
SOFT = Material("soft_rock", 1.0e8, 0.35, 2700.0, 0.45, 0.35, 0.0)


@pytest.mark.parametrize("mesh", [trimesh.creation.icosphere(2, radius=1.0),
                                  trimesh.creation.box((2.0, 1.0, 0.5)),
                                  trimesh.creation.annulus(0.5, 1.0, 0.6)],
                         ids=["icosphere", "box", "annulus"])
def test_signed_distance_matches_trimesh(mesh):
    """At 2000 random points, inside and out, convex and not: the distance within 1e-8
    and the sign everywhere (the pseudo-normals of Baerentzen & Aanaes 2005 at edges and
    corners); farther than the search reach: BIG."""
    arrays = mesh_wall_arrays([mesh], 0.3)
    pts = np.random.default_rng(0).uniform(-1.3, 1.3, (2000, 3))
    ref = -trimesh.proximity.signed_distance(mesh, pts)       # ours: positive outside
    grad = np.empty(3)
    got = np.array([mesh_distance(0, p, 1.5, grad, *arrays) for p in pts])
    assert np.abs(got - ref).max() < 1e-8
    assert (np.sign(got) == np.sign(ref)).all()
    # the gradient is the unit outward normal: one step along it changes d by the step
    p = np.array([1.2, 0.1, 0.05])
    d = mesh_distance(0, p, 1.5, grad, *arrays)
    assert abs(np.linalg.norm(grad) - 1) < 1e-12
    assert abs(mesh_distance(0, p + 1e-3 * grad, 1.5, np.empty(3), *arrays) - d - 1e-3) < 1e-9
    assert mesh_distance(0, np.array([5.0, 0, 0]), 0.5, grad, *arrays) == BIG


def _dry(scene):
    """The scene built and ready to step: (stepper, state, body row of its one grain,
    build info)."""
    params, state, info = build(scene)
    row = int(np.flatnonzero(state.bodies["rigid"] > 0)[0])
    return Stepper(params, state), state, row, info


def _contact_force(wall_shape, radius=0.05):
    """A dry scene of one sphere and one wall; returns f(centre) -> (|F_n|, F, info): the
    contact force on the sphere placed at `centre`."""
    s = Scene(dim=3, dp=radius / 2, gravity=(0, 0, 0))
    s.add_wall(wall_shape, name="wall", material=SOFT)
    s.add_grain(Sphere(radius), material=SOFT, position=(0.0, 0.0, 0.3), name="ball")
    s.domain = ((-0.4, -0.4, -0.4), (0.4, 0.4, 0.5))
    st, state, row, info = _dry(s)
    c = st.bodies.contacts
    b = state.bodies

    def force(centre):
        b["centre"][row] = centre
        c.evaluate(0.0, np.zeros((c.wall_kind.size, 3)))
        return b["contact_normal_force"][row], b["contact_force"][row].copy(), info
    return force


def _slab():
    """A meshed slab 0.6 x 0.6 x 0.1 whose top face is z = 0 (12 triangles)."""
    slab = trimesh.creation.box((0.6, 0.6, 0.1))
    slab.apply_translation((0, 0, -0.05))
    return slab


def test_sphere_on_meshed_slab_matches_the_plane():
    """A sphere pressed by delta = R/100 onto the top face of a meshed slab, over a face
    and exactly over a diagonal edge of its triangulation: Hertz's force, as on the
    analytic plane, to round-off, along the face normal."""
    r, delta = 0.05, 0.0005
    plane = Plane((0, 0, 0), (0, 0, 1), (-0.3, -0.3, -0.1), (0.3, 0.3, 0))
    f_plane, _, _ = _contact_force(plane)((0.1, 0.05, r - delta))
    hertz = 4 / 3 * pair_properties(SOFT, SOFT, 3)["estar"] * math.sqrt(r) * delta ** 1.5
    assert abs(f_plane / hertz - 1) < 1e-9
    on_slab = _contact_force(Mesh(_slab()))
    for xy in ((0.1, 0.05), (0.0, 0.0), (0.15, -0.15)):   # on a face, a vertex, an edge
        f_mesh, vec, info = on_slab((*xy, r - delta))
        assert abs(f_mesh / f_plane - 1) < 1e-9, (xy, f_mesh, f_plane)
        assert abs(vec[0]) < 1e-9 * f_mesh and abs(vec[1]) < 1e-9 * f_mesh and vec[2] > 0
    assert not any("no contact geometry" in w for w in info["warnings"])


def test_sphere_on_a_meshed_edge_is_pushed_away_from_the_edge():
    """Over the slab's outer edge (its corner line x = 0.3, z = 0), at 45 degrees: the
    force is Hertz's of a sphere on a plane at the distance to the edge, along the line
    from the edge to the centre (the edge pseudo-normal's side, Baerentzen & Aanaes)."""
    r, delta = 0.05, 0.0005
    d = (r - delta) / math.sqrt(2.0)
    f, vec, _ = _contact_force(Mesh(_slab()))((0.3 + d, 0.0, d))
    hertz = 4 / 3 * pair_properties(SOFT, SOFT, 3)["estar"] * math.sqrt(r) * delta ** 1.5
    assert abs(f / hertz - 1) < 1e-9
    direction = vec / np.linalg.norm(vec)
    assert np.abs(direction - np.array([1, 0, 1]) / math.sqrt(2)).max() < 1e-9


def test_sphere_rolls_down_a_meshed_incline():
    """A sphere released on a meshed slab inclined at 20 degrees (below tan = 7/2 mu)
    rolls without slipping at 5/7 g sin(theta), within 2 %, as on the analytic plane."""
    th = math.radians(20.0)
    slab = trimesh.creation.box((1.0, 0.2, 0.1))
    slab.apply_translation((0.4, 0, -0.05))
    s = Scene(dim=3, dp=0.025, gravity=(G * math.sin(th), 0, -G * math.cos(th)))
    s.add_wall(Mesh(slab), name="incline", material=SOFT)
    s.add_grain(Sphere(0.05), material=SOFT, position=(0.0, 0.0, 0.05 * (1 + 1e-6)), name="g")
    s.domain = ((-0.2, -0.2, -0.2), (1.0, 0.2, 0.3))
    s.velocity_scale = 1.0
    st, state, row, _ = _dry(s)
    b = state.bodies
    samples = []
    while state.time < 0.2:
        st.step()
        if state.time > 0.05:
            samples.append((state.time, b["vel"][row, 0], b["omega"][row, 1]))
    t, v, w = np.array(samples).T
    accel = np.polyfit(t, v, 1)[0]
    assert abs(accel / (5.0 / 7.0 * G * math.sin(th)) - 1) < 0.02, accel
    assert np.abs(v - w * 0.05).max() < 0.01 * np.abs(v).max()
    assert abs(b["centre"][row, 2] - 0.05) < 1e-3


def test_meshed_cube_rests_flat_on_a_meshed_slab():
    """A level-set grain (a meshed cube) dropped flat on the meshed slab: its surface
    nodes against the mesh's exact distance carry its weight within 2 %, with no tilt or
    drift (as on the analytic plane, test_contacts.py)."""
    from sphdem.bodies.shapes import MeshGrain
    side = 0.1
    s = Scene(dim=3, dp=side / 8, gravity=(0, 0, -G))
    s.add_wall(Mesh(_slab()), name="slab", material=SOFT)
    s.add_grain(MeshGrain(trimesh.creation.box((side, side, side))), material=SOFT,
                position=(0.013, -0.021, side / 2 + 1e-3), name="block")
    s.domain = ((-0.35, -0.35, -0.2), (0.35, 0.35, 0.4))
    s.velocity_scale = 1.0
    st, state, row, _ = _dry(s)
    b = state.bodies
    while state.time < 0.3:
        st.step()
    assert abs(b["contact_normal_force"][row] / (b["mass"][row] * G) - 1) < 0.02
    assert np.abs(b["vel"][row]).max() < 1e-3
    assert abs(b["quat"][row][0] - 1.0) < 1e-6
    assert abs(b["centre"][row][0] - 0.013) < 1e-6
