"""Level-set grain geometry (sphdem/bodies/levelset.py): the sampler against fields it must
reproduce exactly, the interpolated SDF against the exact one near the surface (stated
tolerances, measured at the default spacing h = min_width / 30), the mesh SDF grid against
trimesh, surface nodes (on the surface, outward unit normals, weights summing to the area
or perimeter), the centre-of-mass frame, the cache."""
import math
import time

import numpy as np
import pytest
import trimesh
from scipy.special import ellipe, ellipeinc, ellipkinc

from sphdem.bodies.levelset import FAR, LevelSet, clear_cache, levelset_of, sample
from sphdem.bodies.shapes import (Disk, Ellipse, Ellipsoid, MeshGrain, Polygon, Sphere,
                                  boulder)
from sphdem.geometry import SceneError

L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]   # concave, centroid off the origin
SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]


def cols(dim):
    return [0, 2] if dim == 2 else [0, 1, 2]


def lift(p, dim):
    """(N, dim) shape-style points -> (N, 3) lab-style 3-vectors."""
    out = np.zeros((len(p), 3))
    out[:, cols(dim)] = p
    return out


def near_surface(shape, h, n, rng, band=2.0):
    """About n random points within `band` spacings of the surface: (p, sd, closest)."""
    lo, hi = shape.bounds()
    got = []
    while sum(len(g[0]) for g in got) < n:
        p = rng.uniform(lo - band * h, hi + band * h, size=(4 * n, shape.dim))
        sd, cp = shape._query(p)
        k = np.abs(sd) < band * h
        got.append((p[k], sd[k], cp[k]))
    return [np.concatenate([g[i] for g in got])[:n] for i in range(3)]


def exact_measure(shape):
    """Perimeter (2D) / surface area (3D), closed forms."""
    if isinstance(shape, Disk):
        return 2 * np.pi * shape.radius
    if isinstance(shape, Sphere):
        return 4 * np.pi * shape.radius ** 2
    if isinstance(shape, Ellipse):
        a, c = shape.axes.max(), shape.axes.min()
        return 4 * a * ellipe(1 - (c / a) ** 2)
    if isinstance(shape, Ellipsoid):                       # Legendre's form, a > b > c
        a, b, c = sorted(shape.axes, reverse=True)
        phi, m = np.arccos(c / a), a * a * (b * b - c * c) / (b * b * (a * a - c * c))
        return 2 * np.pi * c * c + 2 * np.pi * a * b / np.sin(phi) * (
            ellipeinc(phi, m) * np.sin(phi) ** 2 + ellipkinc(phi, m) * np.cos(phi) ** 2)
    if isinstance(shape, Polygon):
        v = shape.vertices
        return np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum()
    return shape.mesh.area


def bumpy_mesh():
    """A concave closed mesh (as in test_shapes): an icosphere with a modulated radius."""
    m = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    v = m.vertices * (1 + 0.25 * np.sin(10 * m.vertices[:, :1]) * np.cos(6 * m.vertices[:, 1:2]))
    return MeshGrain(trimesh.Trimesh(v, m.faces), label="bumpy")


def linear_levelset(dim, a, b, n=(7, 5, 6), h=0.1, origin=(-0.3, -0.2, 0.1)):
    n = np.array(n, np.int64)
    o = np.array(origin, float)
    if dim == 2:
        n[1], o[1] = 1, 0.0
    axes = [o[i] + h * np.arange(n[i]) for i in range(3)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    phi = np.ascontiguousarray(x @ a + b)
    return phi, o, h, n


# --- the sampler --------------------------------------------------------------------------

@pytest.mark.parametrize("dim", [2, 3])
def test_sample_reproduces_linear_fields_and_is_the_interpolant_gradient(dim):
    """A linear phi is reproduced to round-off with its exact gradient, up to the grid's
    far faces; on a random field grad is the derivative of the returned value (central
    differences inside a cell, 1e-6)."""
    rng = np.random.default_rng(1)
    a = np.array([0.3, -0.7, 1.1]) if dim == 3 else np.array([0.3, 0.0, 1.1])
    phi, o, h, n = linear_levelset(dim, a, 0.25)
    hi = o + h * (n - 1)
    top = hi.copy()
    if dim == 2:
        top[1] = 5.0                                       # y is ignored in 2D
    p = rng.uniform(o, top, size=(500, 3))
    p[0] = o + (hi - o) * (1 - 1e-13)                      # the last node (less round-off)
    p[1] = o
    g = np.empty(3)
    for q in p:
        v = sample(phi, o, h, n, dim, q, g)
        lin = q @ a if dim == 3 else q[0] * a[0] + q[2] * a[2]
        assert abs(v - (lin + 0.25)) < 1e-12
        assert np.allclose(g, a, atol=1e-12)
    # a random field: grad = the derivative of the interpolant
    rough = np.ascontiguousarray(rng.normal(size=phi.shape))
    eps = 1e-7
    lo_in, hi_in = o + h, hi - h
    if dim == 2:
        lo_in[1] = hi_in[1] = 0.0
    for q in rng.uniform(lo_in, hi_in, size=(100, 3)):
        frac = (q - o) / h % 1.0
        if np.any(np.minimum(frac, 1 - frac)[cols(dim)] < 1e-3):
            continue                                       # the interpolant kinks at cell faces
        sample(rough, o, h, n, dim, q, g)
        for i in cols(dim):
            e = np.zeros(3)
            e[i] = eps
            fd = (sample(rough, o, h, n, dim, q + e, np.empty(3))
                  - sample(rough, o, h, n, dim, q - e, np.empty(3))) / (2 * eps)
            assert abs(fd - g[i]) < 1e-6 * max(1.0, abs(g[i]))
        if dim == 2:
            assert g[1] == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_sample_outside_the_grid_is_far_with_zero_gradient(dim):
    phi, o, h, n = linear_levelset(dim, np.array([1.0, 1.0, 1.0]), 0.0)
    hi = o + h * (n - 1)
    g = np.full(3, 7.0)
    tiny = 1e-9
    for i in cols(dim):
        for q in (o.copy(), hi.copy()):
            q[i] += -tiny if q[i] == o[i] else tiny
            if dim == 2:
                q[1] = 0.0
            g[:] = 7.0
            assert sample(phi, o, h, n, dim, q, g) == FAR and FAR >= 1e30
            assert np.all(g == 0.0)
    g[:] = 7.0
    assert sample(phi, o, h, n, dim, np.array([np.nan, 0.0, 0.2]), g) == FAR
    assert np.all(g == 0.0)
    if dim == 2:   # the y coordinate is ignored in 2D
        q = np.array([0.01, 0.0, 0.3])
        assert sample(phi, o, h, n, 2, q, g) == sample(phi, o, h, n, 2, q + [0, 5.0, 0], g)


# --- accuracy of the interpolated SDF ---------------------------------------------------

# (shape, max |phi - sd| / h, max ||grad| - 1|) within 2 h of the surface, at the default
# spacing; measured 0.010 / 0.026, 0.029 / 0.041, 0.019 / 0.034, 0.033 / 0.043. The gradient of
# a (bi/tri)linear interpolant is first-order accurate: its norm is off by up to ~h/(2r) per
# axis near the diagonals (r = curvature radius, 15 h for a disk at the default spacing).
SMOOTH = [(Disk(0.3), 0.015, 0.035), (Ellipse(0.5, 0.2), 0.04, 0.05),
          (Sphere(0.3), 0.025, 0.045), (Ellipsoid(0.5, 0.3, 0.2), 0.045, 0.055)]


@pytest.mark.parametrize("shape,tol_phi,tol_grad", SMOOTH,
                         ids=["disk", "ellipse", "sphere", "ellipsoid"])
def test_interpolated_sdf_near_the_surface(shape, tol_phi, tol_grad):
    rng = np.random.default_rng(2)
    ls = levelset_of(shape)
    h = ls.spacing
    assert h == pytest.approx(shape.min_width() / 30)
    p, sd, cp = near_surface(shape, h, 3000, rng)
    phi, grad = ls.evaluate(lift(p, shape.dim) - ls.com)
    err = np.abs(phi - sd) / h
    gnorm = np.linalg.norm(grad, axis=1)
    assert err.max() < tol_phi, err.max()
    assert np.abs(gnorm - 1).max() < tol_grad, np.abs(gnorm - 1).max()
    # direction: first order, a few degrees at the default spacing
    ok = np.abs(sd) > 1e-3 * h
    exact_n = lift((p - cp)[ok] / sd[ok, None], shape.dim)
    cosang = np.einsum("ij,ij->i", grad[ok], exact_n) / gnorm[ok]
    assert np.degrees(np.arccos(np.clip(cosang, -1, 1))).max() < 8.0
    if shape.dim == 2:
        assert np.all(grad[:, 1] == 0)


def test_polygon_exact_away_from_corners_and_kinks():
    """A square's SDF is piecewise linear: the interpolant is exact (1e-9 h) except in cells
    within 2 h of a corner (outside: round) or of an inner diagonal (a kink); there the
    error is under 0.3 h (measured 0.25)."""
    rng = np.random.default_rng(3)
    shape = Polygon(SQUARE)
    ls = levelset_of(shape)
    h = ls.spacing
    p, sd, _ = near_surface(shape, h, 4000, rng)
    phi, grad = ls.evaluate(lift(p, 2) - ls.com)
    err = np.abs(phi - sd) / h
    corner = np.min(np.linalg.norm(p[:, None] - shape.vertices[None], axis=2), axis=1)
    diag = np.minimum(np.abs(p[:, 0] - p[:, 1]), np.abs(p[:, 0] + p[:, 1] - 1)) / math.sqrt(2)
    smooth = (corner > 2 * h) & ((sd > 0) | (diag > 2 * h))
    assert smooth.sum() > 1000
    assert err[smooth].max() < 1e-9
    assert np.abs(np.linalg.norm(grad[smooth], axis=1) - 1).max() < 1e-9
    assert err.max() < 0.3


def test_meshed_sphere_against_the_sphere():
    """MeshGrain(icosphere(4, R)) vs |p| - R within 2 h of the surface: within 0.045 h
    (measured 0.033 h: the facets sit up to 0.017 h inside the sphere, plus interpolation),
    |grad| within 5 % (measured 3.9 %); the mesh SDF grid equals trimesh's to round-off
    near the surface."""
    R = 0.3
    shape = MeshGrain(trimesh.creation.icosphere(subdivisions=4, radius=R))
    ls = levelset_of(shape)
    h = ls.spacing
    rng = np.random.default_rng(4)
    q = rng.normal(size=(4000, 3))
    q *= (R + rng.uniform(-2 * h, 2 * h, size=(4000, 1))) / np.linalg.norm(q, axis=1)[:, None]
    phi, grad = ls.evaluate(q - ls.com)
    err = np.abs(phi - (np.linalg.norm(q, axis=1) - R)) / h
    assert err.max() < 0.045, err.max()
    assert np.abs(np.linalg.norm(grad, axis=1) - 1).max() < 0.05
    assert np.abs(np.linalg.norm(ls.nodes, axis=1) - R).max() < 0.02 * h   # on the facets
    # grid values vs trimesh (exact) at random nodes within the band
    x = ls.grid_points().reshape(-1, 3)
    band = np.flatnonzero(np.abs(ls.phi.reshape(-1)) < 3.5 * h)
    pick = rng.choice(band, 150, replace=False)
    ref = shape.signed_distance(x[pick] + ls.com)
    assert np.abs(ls.phi.reshape(-1)[pick] - ref).max() < 1e-12


@pytest.mark.parametrize("make", [lambda: boulder(1.0, seed=1), bumpy_mesh],
                         ids=["boulder", "concave"])
def test_mesh_grid_against_trimesh(make):
    """Grid values at random nodes vs the MeshGrain's own (trimesh) signed distance: exact
    within 4 h of the surface (1e-12); further away the distance to a real triangle (never
    below the true one) found by sweeping and a local descent, measured exact too (1e-9 h
    asserted); signs all agree. Boulder interpolation: exact in cells where the SDF is one
    face's plane function, under 0.4 h in the cells at edges (measured 0.36)."""
    shape = make()
    ls = levelset_of(shape)
    h = ls.spacing
    rng = np.random.default_rng(5)
    x = ls.grid_points().reshape(-1, 3)
    flat = ls.phi.reshape(-1)
    near = np.flatnonzero(np.abs(flat) < 3.9 * h)
    far = np.flatnonzero(np.abs(flat) > 4.1 * h)
    pick = np.concatenate([rng.choice(near, 150, replace=False),
                           rng.choice(far, min(150, len(far)), replace=False)])
    ref = shape.signed_distance(x[pick] + ls.com)
    got = flat[pick]
    assert np.all(np.sign(got) == np.sign(ref))
    assert np.abs(got[:150] - ref[:150]).max() < 1e-12
    assert np.all(np.abs(got[150:]) >= np.abs(ref[150:]) - 1e-12)
    assert np.abs(got[150:] - ref[150:]).max() < 1e-9 * h
    if shape.source.startswith("boulder"):
        p = rng.uniform(*shape.bounds(), size=(20000, 3))
        sd = shape.signed_distance(p)
        p, sd = p[np.abs(sd) < 2 * h], sd[np.abs(sd) < 2 * h]
        phi, _ = ls.evaluate(p - ls.com)
        # where the exact SDF is one face's plane function at all 8 corners of the cell,
        # the trilinear interpolant is exact
        m = shape.mesh
        nrm = np.asarray(m.face_normals, float)
        off = np.einsum("ij,ij->i", nrm, m.triangles[:, 0]) - nrm @ ls.com
        body = p - ls.com
        face = np.argmax(body @ nrm.T - off, axis=1)
        base = np.floor((body - ls.origin) / h).astype(int)
        corners = base[:, None, :] + np.array([[i, j, k] for i in (0, 1) for j in (0, 1)
                                               for k in (0, 1)])[None]
        cphi = ls.phi[corners[..., 0], corners[..., 1], corners[..., 2]]
        cx = ls.origin + h * corners
        plane = np.einsum("nci,ni->nc", cx, nrm[face]) - off[face][:, None]
        linear = np.all(np.abs(cphi - plane) < 1e-12, axis=1)
        linear &= np.abs(np.einsum("ni,ni->n", body, nrm[face]) - off[face] - sd) < 1e-12
        assert linear.sum() > 500
        assert np.abs(phi - sd)[linear].max() < 1e-9 * h
        assert np.abs(phi - sd).max() < 0.4 * h


# --- surface nodes ----------------------------------------------------------------------

ALL = [Disk(0.3), Ellipse(0.5, 0.2), Polygon(L_SHAPE), Sphere(0.3), Ellipsoid(0.5, 0.3, 0.2),
       boulder(1.0, seed=1), MeshGrain(trimesh.creation.icosphere(subdivisions=3, radius=0.3)),
       bumpy_mesh()]


@pytest.mark.parametrize("shape", ALL, ids=lambda s: s.describe())
def test_nodes_on_the_surface_with_outward_normals_and_weights(shape):
    ls = levelset_of(shape)
    dim = shape.dim
    lo, hi = shape.bounds()
    size = float(np.max(hi - lo))
    body = ls.nodes[:, cols(dim)] + ls.com[cols(dim)]          # back to shape coordinates
    sd = shape.signed_distance(body)
    tol = 1e-6 if isinstance(shape, MeshGrain) else 1e-9
    assert np.abs(sd).max() < tol * size
    n = ls.node_normals
    assert np.abs(np.linalg.norm(n, axis=1) - 1).max() < 1e-12
    if dim == 2:
        assert np.all(ls.nodes[:, 1] == 0) and np.all(n[:, 1] == 0)
    eps = 1e-3 * size
    assert np.all(shape.signed_distance(body + eps * n[:, cols(dim)]) > 0)
    assert np.all(shape.signed_distance(body - eps * n[:, cols(dim)]) < 0)
    assert ls.node_weights.min() > 0
    assert ls.node_weights.sum() == pytest.approx(exact_measure(shape), rel=0.01)
    assert ls.bounding_radius == pytest.approx(np.linalg.norm(ls.nodes, axis=1).max(), rel=2e-3)
    volume = shape.mass_properties(1.0)[0]
    equiv = math.sqrt(volume / np.pi) if dim == 2 else (3 * volume / (4 * np.pi)) ** (1 / 3)
    assert ls.equivalent_radius == pytest.approx(equiv, rel=1e-12)
    # spacing: 2D consecutive nodes at most node_spacing apart; 3D about one node per
    # node_spacing^2 * sqrt(3) / 2 of surface (a triangular lattice of that edge)
    if dim == 2:
        if isinstance(shape, Polygon):
            pass                                            # checked below, edge by edge
        else:
            d = np.linalg.norm(np.roll(ls.nodes, -1, axis=0) - ls.nodes, axis=1)
            assert d.max() <= ls.node_spacing * (1 + 1e-9)
    else:
        per_node = exact_measure(shape) / len(ls.nodes) / (math.sqrt(3) / 2 * ls.node_spacing ** 2)
        assert 0.3 < per_node < 1.5


def test_polygon_keeps_every_corner():
    shape = Polygon(L_SHAPE)
    ls = levelset_of(shape)
    com = shape.mass_properties(1.0)[1]
    assert ls.com[1] == 0 and np.allclose(ls.com[[0, 2]], com)
    nodes = ls.nodes[:, [0, 2]] + com
    for v in shape.vertices:
        assert np.linalg.norm(nodes - v, axis=1).min() < 1e-12
    assert ls.bounding_radius == pytest.approx(np.linalg.norm(shape.vertices - com, axis=1).max())
    # nodes walk the outline: consecutive ones on one edge, at most node_spacing apart
    d = np.linalg.norm(np.roll(nodes, -1, axis=0) - nodes, axis=1)
    assert d.max() <= ls.node_spacing * (1 + 1e-9)
    # a square at a coarse node spacing: just its corners and edge points
    sq = levelset_of(Polygon(SQUARE), node_spacing=0.5)
    assert len(sq.nodes) == 8 and sq.node_weights.sum() == pytest.approx(4.0)
    assert np.allclose(sq.node_weights, 0.5)


# --- frame, cache, errors, speed --------------------------------------------------------

def test_centre_of_mass_frame():
    """A mesh away from its own origin: the level set is centred on its centre of mass."""
    box = trimesh.creation.box(extents=(0.4, 0.6, 0.8))
    box.apply_translation([1.0, -2.0, 0.5])
    shape = MeshGrain(box)
    ls = levelset_of(shape, spacing=0.02)
    assert np.allclose(ls.com, [1.0, -2.0, 0.5])
    g = np.empty(3)
    assert sample(*ls.grid, np.zeros(3), g) == pytest.approx(-0.2, abs=1e-12)
    assert sample(*ls.grid, np.array([0.25, 0.0, 0.0]), g) == pytest.approx(0.05, abs=1e-12)
    assert np.allclose(g, [1.0, 0.0, 0.0], atol=1e-12)
    assert np.allclose(np.abs(ls.nodes).max(axis=0), [0.2, 0.3, 0.4])
    assert ls.bounding_radius == pytest.approx(math.sqrt(0.2 ** 2 + 0.3 ** 2 + 0.4 ** 2))
    # the grid reaches the margin beyond the bounds on every side
    lo, hi = ls.origin, ls.origin + ls.spacing * (ls.shape - 1)
    assert np.all(lo <= np.array([-0.2, -0.3, -0.4]) - 3 * 0.02 + 1e-12)
    assert np.all(hi >= np.array([0.2, 0.3, 0.4]) + 3 * 0.02 - 1e-12)


def test_layout_and_cache():
    clear_cache()
    a = levelset_of(Disk(0.3))
    assert isinstance(a, LevelSet) and a.dim == 2
    assert a.shape.dtype == np.int64 and a.shape[1] == 1 and a.origin[1] == 0
    assert a.phi.dtype == np.float64 and a.phi.flags.c_contiguous
    assert a.phi.shape == tuple(a.shape)
    assert not a.phi.flags.writeable and not a.nodes.flags.writeable
    assert levelset_of(Disk(0.3)) is a                      # same content, another object
    assert levelset_of(Disk(0.3), spacing=a.spacing) is a
    assert levelset_of(Disk(0.3), spacing=0.05) is not a
    assert levelset_of(Disk(0.31)) is not a
    assert levelset_of(Sphere(0.3)) is not a
    b = levelset_of(boulder(1.0, seed=1))
    assert levelset_of(boulder(1.0, seed=1)) is b
    assert levelset_of(boulder(1.0, seed=2)) is not b
    s = levelset_of(Sphere(0.3))
    assert s.dim == 3 and s.phi.shape == tuple(s.shape) and np.all(s.shape > 1)


def test_errors():
    with pytest.raises(SceneError, match="not a grain shape"):
        levelset_of(object())
    with pytest.raises(SceneError, match="spacing"):
        levelset_of(Disk(0.3), spacing=0.0)
    with pytest.raises(SceneError, match="margin"):
        levelset_of(Disk(0.3), margin=-1.0)


def test_build_speed():
    """A boulder and a 642-vertex icosphere build in well under the brief's few seconds
    (measured 0.1 s and 0.2 s on one core once compiled)."""
    levelset_of(boulder(1.0, seed=9), spacing=0.1)            # compile / load the kernels
    for shape in (boulder(1.0, seed=7),
                  MeshGrain(trimesh.creation.icosphere(subdivisions=3, radius=0.3))):
        t = time.perf_counter()
        levelset_of(shape)
        assert time.perf_counter() - t < 5.0
