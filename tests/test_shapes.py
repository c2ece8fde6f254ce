"""Grain shapes: exact mass properties against closed forms, signed distance and closest point
against their definitions, boundary particles against a brute-force lattice, input errors."""
import os

import numpy as np
import pytest
import trimesh

from sphdem.bodies.shapes import (Disk, Ellipse, Ellipsoid, MeshGrain, Polygon, Sphere,
                                  boulder, boundary_particles, check_resolvable,
                                  grain_particles, layered_particles)
from sphdem.geometry import SceneError

GEOM = os.path.join(os.path.dirname(__file__), "..", "geometry")
RHO = 2650.0
L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]   # [0,2]x[0,1] + [0,1]x[1,2]


def rect_polygon(w, h, angle, centre):
    c, s = np.cos(angle), np.sin(angle)
    v = np.array([(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)])
    return Polygon(v @ np.array([[c, s], [-s, c]]) + centre)


def bumpy_mesh():
    """A concave closed mesh: an icosphere with its radius modulated (320 faces)."""
    m = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    v = m.vertices * (1 + 0.25 * np.sin(10 * m.vertices[:, :1]) * np.cos(6 * m.vertices[:, 1:2]))
    return MeshGrain(trimesh.Trimesh(v, m.faces), label="bumpy")


def all_shapes():
    return [Disk(0.3), Ellipse(0.5, 0.2), Polygon(L_SHAPE), Sphere(0.3), Ellipsoid(0.5, 0.3, 0.2),
            boulder(1.0, seed=1), MeshGrain(trimesh.creation.box(extents=(0.4, 0.6, 0.8))),
            bumpy_mesh()]


def test_round_and_elliptic_mass_properties():
    """Closed forms, rel 1e-12: disk m = rho pi r^2, J = m r^2/2; ellipse J = m (a^2+c^2)/4;
    sphere I = 2/5 m r^2; ellipsoid I_xx = m (b^2+c^2)/5."""
    r, a, b, c = 0.01, 0.03, 0.02, 0.005
    cases = [(Disk(r), RHO * np.pi * r ** 2, [0.5 * r ** 2] * 3),
             (Ellipse(a, c), RHO * np.pi * a * c, [(a * a + c * c) / 4] * 3),
             (Sphere(r), RHO * 4 / 3 * np.pi * r ** 3, [0.4 * r ** 2] * 3),
             (Ellipsoid(a, b, c), RHO * 4 / 3 * np.pi * a * b * c,
              [(b * b + c * c) / 5, (a * a + c * c) / 5, (a * a + b * b) / 5])]
    for shape, mass, k2 in cases:
        m, com, inertia = shape.mass_properties(RHO)
        assert m == pytest.approx(mass, rel=1e-12)
        assert com.shape == (shape.dim,) and np.all(com == 0)
        np.testing.assert_allclose(inertia, np.diag(k2) * mass, rtol=1e-12, atol=0)


def test_polygon_mass_properties_against_hand_formulas():
    """Square, rotated rectangle and L-shape: area, centroid and polar moment, rel 1e-12."""
    s = 0.2
    m, com, inertia = Polygon([(0, 0), (s, 0), (s, s), (0, s)]).mass_properties(RHO)
    assert m == pytest.approx(RHO * s * s, rel=1e-12)
    np.testing.assert_allclose(com, [s / 2, s / 2], rtol=1e-12)
    np.testing.assert_allclose(inertia, np.eye(3) * RHO * s ** 4 / 6, rtol=1e-12)

    w, h, centre = 0.3, 0.1, np.array([0.7, -0.4])
    m, com, inertia = rect_polygon(w, h, 0.4, centre).mass_properties(RHO)
    assert m == pytest.approx(RHO * w * h, rel=1e-12)
    np.testing.assert_allclose(com, centre, rtol=1e-12)
    assert inertia[1, 1] == pytest.approx(RHO * w * h * (w * w + h * h) / 12, rel=1e-12)

    # L = unit squares at (0.5, 0.5), (1.5, 0.5), (0.5, 1.5): centroid (5/6, 5/6); each square
    # has J = 1/6 about its centre, plus its parallel-axis term
    m, com, inertia = Polygon(L_SHAPE).mass_properties(1.0)
    squares = np.array([(0.5, 0.5), (1.5, 0.5), (0.5, 1.5)])
    j = 3 / 6 + ((squares - 5 / 6) ** 2).sum()
    assert m == pytest.approx(3.0, rel=1e-12)
    np.testing.assert_allclose(com, [5 / 6, 5 / 6], rtol=1e-12)
    np.testing.assert_allclose(np.diag(inertia), [j] * 3, rtol=1e-12)
    assert np.count_nonzero(inertia - np.diag(np.diag(inertia))) == 0


def test_polygon_winding_and_closing_vertex_do_not_matter():
    """Either winding (and a repeated closing vertex) gives the same mass properties, 1e-14."""
    ref = Polygon(L_SHAPE).mass_properties(RHO)
    for v in (L_SHAPE[::-1], L_SHAPE + [L_SHAPE[0]]):
        got = Polygon(v).mass_properties(RHO)
        assert got[0] == pytest.approx(ref[0], rel=1e-14)
        np.testing.assert_allclose(got[1], ref[1], rtol=1e-14)
        np.testing.assert_allclose(got[2], ref[2], rtol=1e-14)


def test_mesh_mass_properties_against_box_and_sphere():
    """Box: exact m = rho abc, I_xx = m (b^2 + c^2)/12 (1e-12); a subdivided icosphere is
    within 1 % of the sphere's 2/5 m r^2; the mesh centre of mass is returned as com."""
    ex = np.array([0.4, 0.6, 0.8])
    box = trimesh.creation.box(extents=ex)
    box.apply_translation((0.1, -0.2, 0.3))
    m, com, inertia = MeshGrain(box).mass_properties(RHO)
    assert m == pytest.approx(RHO * ex.prod(), rel=1e-12)
    np.testing.assert_allclose(com, [0.1, -0.2, 0.3], rtol=1e-12)
    k2 = [(ex[1] ** 2 + ex[2] ** 2), (ex[0] ** 2 + ex[2] ** 2), (ex[0] ** 2 + ex[1] ** 2)]
    np.testing.assert_allclose(inertia, np.diag(k2) * m / 12, rtol=1e-12, atol=1e-12 * m)

    r = 0.05
    m, _, inertia = MeshGrain(trimesh.creation.icosphere(subdivisions=4, radius=r)).mass_properties(RHO)
    exact_m, exact_i = Sphere(r).mass_properties(RHO)[::2]
    assert m == pytest.approx(exact_m, rel=0.01)
    np.testing.assert_allclose(np.diag(inertia), np.diag(exact_i), rtol=0.01)


@pytest.mark.parametrize("shape", all_shapes(), ids=lambda s: s.describe())
def test_inside_set_has_the_mass_properties_area(shape):
    """A fine midpoint grid of sd < 0 has the area/volume of mass_properties (1 %)."""
    lo, hi = shape.bounds()
    n = 400 if shape.dim == 2 else 24 if isinstance(shape, MeshGrain) else 40   # trimesh is slow
    h = (hi - lo) / n
    axes = [lo[k] + (np.arange(n) + 0.5) * h[k] for k in range(shape.dim)]
    p = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    measure = np.count_nonzero(shape.signed_distance(p) < 0) * h.prod()
    assert measure == pytest.approx(shape.mass_properties(1.0)[0], rel=0.01)


@pytest.mark.parametrize("shape", all_shapes(), ids=lambda s: s.describe())
def test_closest_point_on_surface_at_the_signed_distance(shape):
    """|sd(closest)| < 1e-9 size; |p - closest| = |sd(p)| (rel 1e-12); the centre is handled."""
    lo, hi = shape.bounds()
    size = (hi - lo).max()
    rng = np.random.default_rng(0)
    p = lo - 0.3 * size + rng.random((500, shape.dim)) * (hi - lo + 0.6 * size)
    p = np.vstack([p, np.zeros(shape.dim)])
    sd, cp = shape.signed_distance(p), shape.closest_point(p)
    assert np.all(np.isfinite(cp))
    assert np.abs(shape.signed_distance(cp)).max() < 1e-9 * size
    np.testing.assert_allclose(np.linalg.norm(p - cp, axis=1), np.abs(sd), rtol=1e-12, atol=1e-15 * size)


@pytest.mark.parametrize("shape", [Ellipse(0.5, 0.2), Ellipse(0.1, 0.4), Ellipsoid(0.5, 0.3, 0.2),
                                   Ellipsoid(0.2, 0.5, 0.5)], ids=lambda s: s.describe())
def test_ellipse_closest_point_is_the_true_minimiser(shape):
    """p - x is along the surface normal x_i / e_i^2 (sine < 1e-10), and no point of a dense
    boundary sample is nearer than |sd| (by more than the sampling's 1e-5 size)."""
    e = shape.axes
    rng = np.random.default_rng(1)
    p = (rng.random((300, shape.dim)) * 2 - 1) * 1.5 * e
    p[:20] *= 1e-3                                     # near the centre
    p[20:40, -1] = 0.0                                 # on an axis plane
    x = shape.closest_point(p)
    sd = shape.signed_distance(p)
    nrm = x / e ** 2
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    d = p - x
    far = np.linalg.norm(d, axis=1) > 1e-9
    along = (d[far] * nrm[far]).sum(axis=1)
    perp = np.linalg.norm(d[far] - along[:, None] * nrm[far], axis=1)
    assert (perp / np.linalg.norm(d[far], axis=1)).max() < 1e-10
    # brute force on the boundary
    if shape.dim == 2:
        t = np.linspace(0, 2 * np.pi, 200001)
        q = np.stack([e[0] * np.cos(t), e[1] * np.sin(t)], axis=1)
    else:
        u, v = np.meshgrid(np.linspace(0, np.pi, 801), np.linspace(0, 2 * np.pi, 1601))
        q = np.stack([e[0] * np.sin(u) * np.cos(v), e[1] * np.sin(u) * np.sin(v),
                      e[2] * np.cos(u)], axis=-1).reshape(-1, 3)
    from scipy.spatial import cKDTree
    brute = cKDTree(q).query(p)[0]
    tol = 2e-3 * e.max() if shape.dim == 3 else 1e-5 * e.max()
    assert np.all(brute >= np.abs(sd) - 1e-12) and np.all(brute - np.abs(sd) < tol)


def test_ellipse_centre():
    """At the centre the nearest point is the end of the smallest semi-axis, sd = -min axis."""
    np.testing.assert_allclose(Ellipse(0.5, 0.2).closest_point(np.zeros((1, 2))), [[0, 0.2]])
    assert Ellipsoid(0.5, 0.1, 0.3).signed_distance(np.zeros((1, 3)))[0] == pytest.approx(-0.1)
    np.testing.assert_allclose(Ellipsoid(0.5, 0.1, 0.3).closest_point(np.zeros((1, 3))), [[0, 0.1, 0]])


def brute_shell(shape, dp, depth):
    lo, hi = shape.bounds()
    i0, i1 = np.floor(lo / dp) - 1, np.ceil(hi / dp) + 1
    axes = [(np.arange(a, b + 1) + 0.5) * dp for a, b in zip(i0, i1)]
    p = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    sd = shape.signed_distance(p)
    return p[(sd < 0) & (sd >= -depth)]


@pytest.mark.parametrize("shape", all_shapes(), ids=lambda s: s.describe())
def test_grain_particles_shell_and_ghost_vectors(shape):
    """Exactly the lattice points (i + 1/2) dp with -depth <= sd < 0 (checked against the full
    lattice), relative to the com; |normal|/2 = -sd (1e-12); normals point outward (sd grows
    along them, the midpoint is on the surface), and for convex shapes the ghost p + n lies
    outside at the mirror distance (1e-9 size)."""
    lo, hi = shape.bounds()
    size = (hi - lo).max()
    dp = size / (16 if isinstance(shape, MeshGrain) else 25)
    depth = 3 * dp
    off, nrm = grain_particles(shape, dp, depth)
    com = shape.mass_properties(1.0)[1]
    p = off + com
    want = brute_shell(shape, dp, depth)
    assert len(p) == len(want)
    np.testing.assert_allclose(np.unique(np.round(p / dp - 0.5, 6), axis=0),
                               np.unique(np.round(want / dp - 0.5, 6), axis=0), atol=1e-6)
    sd = shape.signed_distance(p)
    assert np.all(sd < 0) and np.all(sd >= -depth)
    half = np.linalg.norm(nrm, axis=1) / 2
    np.testing.assert_allclose(half, -sd, rtol=1e-12, atol=1e-14 * size)
    assert np.abs(shape.signed_distance(p + 0.5 * nrm)).max() < 1e-9 * size
    assert np.all(shape.signed_distance(p + 0.25 * nrm) > sd)
    convex = not isinstance(shape, Polygon) and (not isinstance(shape, MeshGrain) or shape.mesh.is_convex)
    if convex:
        np.testing.assert_allclose(shape.signed_distance(p + nrm), half, atol=1e-9 * size)
    elif isinstance(shape, Polygon):  # the L: at its re-entrant corner a ghost may land on
        assert np.all(shape.signed_distance(p + nrm) >= -1e-12 * size)  # the other edge


def test_disk_particles_fill_a_ring_not_the_area():
    """Count matches the ring area / dp^2 (15 %), far below the disk area / dp^2."""
    r, dp, depth = 1.0, 0.01, 0.03
    off, _ = grain_particles(Disk(r), dp, depth)
    ring = np.pi * (r ** 2 - (r - depth) ** 2) / dp ** 2
    assert len(off) == pytest.approx(ring, rel=0.15)
    assert len(off) < 0.1 * np.pi * r ** 2 / dp ** 2
    assert np.linalg.norm(off, axis=1).min() >= r - depth - 1e-12


@pytest.mark.parametrize("shape", [Disk(0.04), Disk(0.025), Disk(0.027), Sphere(0.04),
                                   Sphere(0.1)],
                         ids=lambda s: s.describe())
def test_layered_particles_tile_the_shell_exactly(shape):
    """Layered disk and sphere particles: their areas (volumes) add up to the shell's
    exactly (1e-12), so the hole the grain makes in the fluid is the shape's own; each
    layer sits at the middle of its shell with |normal| / 2 = its depth and the ghost at
    the mirror point outside; particles of a layer are evenly spread (the layer's centroid
    within 2 % of its radius of the centre)."""
    dp, depth = 0.01, 0.03
    off, nrm, vol = layered_particles(shape, dp, depth)
    a, dim = shape.radius, shape.dim
    r = np.linalg.norm(off, axis=1)
    inner = max(a - 3 * dp, 0.0)
    shell = (np.pi * (a ** 2 - inner ** 2) if dim == 2
             else 4.0 / 3.0 * np.pi * (a ** 3 - inner ** 3))
    assert vol.sum() == pytest.approx(shell, rel=1e-12)
    assert np.all(vol > 0) and np.all(vol < 1.6 * dp ** dim)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1) / 2, a - r, rtol=1e-12)
    np.testing.assert_allclose(shape.signed_distance(off + nrm), a - r, atol=1e-12)
    for radius in np.unique(np.round(r, 12)):
        ring = np.abs(r - radius) < 1e-9
        if radius > 0:
            assert np.linalg.norm(off[ring].mean(axis=0)) < 0.02 * radius
        if radius > 0.5 * dp:      # a full layer (not the core): at its shell's middle
            assert (a - radius) / dp == pytest.approx(round((a - radius) / dp - 0.5) + 0.5)


def test_boundary_particles_layout_by_shape():
    """'layered' applies to disks and spheres; an ellipse keeps the lattice (dp^2 each),
    as does layout='lattice'."""
    dp, depth = 0.01, 0.03
    off, _, vol = boundary_particles(Ellipse(0.1, 0.05), dp, depth, "layered")
    ref, _ = grain_particles(Ellipse(0.1, 0.05), dp, depth)
    np.testing.assert_array_equal(off, ref)
    assert np.all(vol == dp ** 2)
    off, _, vol = boundary_particles(Disk(0.1), dp, depth, "lattice")
    np.testing.assert_array_equal(off, grain_particles(Disk(0.1), dp, depth)[0])


def test_grain_particles_empty_and_lattice_symmetry():
    """A grain smaller than dp has no particle (SceneError); the lattice is symmetric about the
    shape's origin (a sphere's particles are symmetric under x -> -x)."""
    with pytest.raises(SceneError, match="no boundary particle"):
        grain_particles(Disk(0.004), dp=0.01, depth=0.03)
    off, _ = grain_particles(Sphere(0.1), dp=0.01, depth=0.03)
    key = lambda a: np.unique(np.round(a / 0.01, 6), axis=0)
    np.testing.assert_array_equal(key(off), key(off * [-1, 1, 1]))


def test_check_resolvable():
    """Raises below 4 dp across, with the width in dp and the fix; passes at 4 dp."""
    with pytest.raises(SceneError, match=r"only 3\.3 dp across.*at least 4 particles.*dp <= 0\.005"):
        check_resolvable(Disk(0.01), dp=0.006)
    check_resolvable(Disk(0.01), dp=0.005)
    with pytest.raises(SceneError, match="only 2.0 dp across"):
        check_resolvable(Ellipsoid(0.03, 0.02, 0.005), dp=0.005)


def test_min_width():
    """Exact caliper widths (1e-12): rotated rectangle = short side, equilateral triangle =
    its height, L-shape = 2 (its hull fills the notch with a diagonal), box mesh = smallest
    extent, regular tetrahedron = edge / sqrt 2 (the edge-edge case)."""
    assert rect_polygon(0.3, 0.1, 0.7, (1, 2)).min_width() == pytest.approx(0.1, rel=1e-12)
    tri = [(0, 0), (1, 0), (0.5, np.sqrt(3) / 2)]
    assert Polygon(tri).min_width() == pytest.approx(np.sqrt(3) / 2, rel=1e-12)
    assert Polygon(L_SHAPE).min_width() == pytest.approx(2.0, rel=1e-12)
    box = MeshGrain(trimesh.creation.box(extents=(0.4, 0.6, 0.8)))
    assert box.min_width() == pytest.approx(0.4, rel=1e-12)
    tet = trimesh.Trimesh([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)],
                          [(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)])
    tet.fix_normals()
    assert MeshGrain(tet).min_width() == pytest.approx(2.0, rel=1e-12)   # edge 2 sqrt 2
    # a big hull (1280 faces) takes the face-normal bound: >= the true width, within 1 % of 2r
    ball = MeshGrain(trimesh.creation.icosphere(subdivisions=3, radius=0.3)).min_width()
    assert 0.99 * 0.6 < ball <= 0.6


def test_bind_describe_and_surface_mesh():
    """bind accepts its own dim and names the other-dim shape; surface meshes are in pyvista's
    flat face format, 2D outlines in the y = 0 plane."""
    d = Disk(0.01)
    assert d.bind(2) is d and d.describe() == "Disk(radius=0.01)"
    with pytest.raises(SceneError, match="Disk is a 2D grain shape; in a 3D scene use Sphere"):
        d.bind(3)
    with pytest.raises(SceneError, match="in a 2D scene use Polygon"):
        boulder(1.0, 1).bind(2)
    for shape in all_shapes():
        pts, faces = shape.surface_mesh()
        assert pts.shape[1] == 3 and faces.dtype.kind == "i"
        if shape.dim == 2:
            assert faces[0] == len(pts) == len(faces) - 1 and np.all(pts[:, 1] == 0)
            assert np.abs(shape.signed_distance(pts[:, [0, 2]])).max() < 1e-12
        else:
            tri = faces.reshape(-1, 4)
            assert np.all(tri[:, 0] == 3) and tri[:, 1:].max() < len(pts)
            if not isinstance(shape, MeshGrain):
                assert 1000 <= len(tri) <= 2000


def test_bad_input_messages():
    with pytest.raises(SceneError, match="Polygon vertices.*edges 0 and 2 intersect"):
        Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])               # bow tie
    with pytest.raises(SceneError, match="Polygon vertices.*degenerate"):     # collinear
        Polygon([(0, 0), (1, 0), (2, 0)])
    with pytest.raises(SceneError, match="Polygon vertices.*zero-length"):
        Polygon([(0, 0), (1, 0), (1, 0), (0, 1)])
    with pytest.raises(SceneError, match="Polygon vertices"):
        Polygon([(0, 0), (1, 0)])
    with pytest.raises(SceneError, match="Disk radius"):
        Disk(-1.0)
    with pytest.raises(SceneError, match="Ellipsoid b"):
        Ellipsoid(1.0, 0.0, 1.0)
    open_box = trimesh.creation.box()
    open_box.faces = open_box.faces[:-1]
    with pytest.raises(SceneError, match="not watertight.*trimesh.repair"):
        MeshGrain(open_box)


def test_boulder_reproducible_watertight_and_sized():
    """Same seed -> identical mesh; other seed differs; watertight, convex, largest extent =
    size (1e-12), centre of mass at the origin (1e-12 size); flatness squashes z."""
    a, b, c = boulder(0.02, seed=7), boulder(0.02, seed=7), boulder(0.02, seed=8)
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    np.testing.assert_array_equal(a.mesh.faces, b.mesh.faces)
    va, vc = a.mesh.vertices, c.mesh.vertices
    assert va.shape != vc.shape or not np.allclose(va, vc)
    assert a.mesh.is_watertight and a.mesh.is_convex
    assert a.mesh.extents.max() == pytest.approx(0.02, rel=1e-12)
    assert np.abs(a.mass_properties(RHO)[1]).max() < 1e-12 * 0.02
    flat = boulder(1.0, seed=7, flatness=(1, 1, 0.4)).mesh.extents
    assert flat[2] < 0.6 * flat[:2].max()


def test_geometry_files_load():
    """geometry/ boulders are the seeded boulders (volume, float32 STL: 1e-6); the 2D outline
    loads as a concave polygon."""
    for seed, name, flat in ((1, "boulder_1.stl", (1, 1, 1)), (2, "boulder_2.stl", (1, 1, 1)),
                             (3, "boulder_3_flat.stl", (1, 1, 0.5))):
        g = MeshGrain(os.path.join(GEOM, name))
        ref = boulder(1.0, seed, flatness=flat)
        assert g.mass_properties(1.0)[0] == pytest.approx(ref.mass_properties(1.0)[0], rel=1e-6)
    star = Polygon.from_csv(os.path.join(GEOM, "star_2d.csv"))
    from scipy.spatial import ConvexHull
    assert star.mass_properties(1.0)[0] < 0.9 * ConvexHull(star.vertices).volume  # hull area
