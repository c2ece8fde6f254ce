"""Rigid grain shapes in their body frame: geometry, exact mass properties, boundary particles.

This module owns what a grain *is*, not where it is: every shape is defined around its own
origin in body axes (the scene places and rotates it). It answers the queries of
`sphdem.geometry.Shape` with the same conventions (points (m, dim), columns (x, z) in 2D and
(x, y, z) in 3D; `signed_distance` negative inside; `closest_point` on the surface), and
gives the rigid-body data, computed exactly from the shape and the density, never from
particles:

    mass_properties(density) -> (mass, com, inertia)

`com` is in the body frame; `inertia` is a (3, 3) tensor about the centre of mass in body
axes (x, y, z). A 2D grain is a prism of unit depth along y: mass = density * area, and the
only rotation is about y, so inertia[1, 1] = density * integral (x^2 + z^2) dA about the
centroid (the polar moment); the same value is put in inertia[0, 0] and inertia[2, 2] only
so that the tensor is invertible (those entries have no physical meaning in 2D).

`grain_particles` gives the grain's boundary particles (lattice points in a shell of the
given depth under the surface) relative to the centre of mass, with their mDBC ghost vectors
(English et al. 2022); `layered_particles` the same shell for disks and spheres as rings
(shells) that follow the surface, each particle carrying its exact share of the layer's
area (volume); `boundary_particles` picks the layout by name. `check_resolvable` refuses
grains under 4 dp across.

Why layers: the fluid sees a grain through its particles, so the hole the grain makes in
the fluid is the region its particles tile. Lattice points inside a circle tile N dp^2,
not pi a^2 (a disk of radius 4 dp or 8 dp holds 52 or 208 points of the (i + 1/2) dp
lattice: 3.45 % too many), and a submerged disk then feels 3.4 % more buoyancy than
rho g A, whatever the resolution. Rings of the annuli's exact area make the hole the disk:
the same disk feels rho g A within 0.4 % at a/dp = 4 and 8 (tests/test_grains.py).

Sources: polygon area, centroid and second moments by Green's theorem (Steger 1996, "On the
calculation of arbitrary moments of polygons", TR FGBV-96-05, TU Muenchen); point-ellipse
and point-ellipsoid distance by Eberly 2013, "Distance from a point to an ellipse, an
ellipsoid, or a hyperellipsoid" (Geometric Tools), bisection form; solid sphere/ellipsoid
inertia from standard tables; mesh mass properties from trimesh (Eberly, "Polyhedral mass
properties (revisited)").
"""
import numpy as np

from ..geometry import SceneError, Shape

_PARTNER = {"Disk": "Sphere", "Sphere": "Disk", "Ellipse": "Ellipsoid",
            "Ellipsoid": "Ellipse", "Polygon": "MeshGrain", "MeshGrain": "Polygon"}


def _positive(name, value):
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise SceneError(f"{name}={value}: must be a finite number > 0")
    return value


def _faces(*loops):
    """pyvista's flat face format [n, i0, ..., n, ...]."""
    return np.concatenate([np.r_[len(f), f] for f in loops]).astype(np.int64)


class GrainShape(Shape):
    """Common machinery; subclasses implement `_query(p) -> (sd, closest)`."""
    dim = 3

    def _points(self, p):
        return np.asarray(p, dtype=np.float64).reshape(-1, self.dim)

    def signed_distance(self, p):
        return self._query(self._points(p))[0]

    def closest_point(self, p):
        return self._query(self._points(p))[1]

    def bind(self, dim):
        if dim != self.dim:
            kind = type(self).__name__
            raise SceneError(f"{kind} is a {self.dim}D grain shape; in a {dim}D scene use "
                             f"{_PARTNER[kind]}")
        return self

    def _planar_inertia(self, polar):
        # 2D: rotation about y only; polar moment copied to x and z to keep it invertible
        return np.eye(3) * polar

    def _outline(self, x, z):
        pts = np.stack([x, np.zeros_like(x), z], axis=1)
        return pts, _faces(np.arange(len(x)))


# --- disk and sphere --------------------------------------------------------------------

class _Round(GrainShape):
    def __init__(self, radius):
        self.radius = _positive(f"{type(self).__name__} radius", radius)

    def bounds(self):
        return np.full(self.dim, -self.radius), np.full(self.dim, self.radius)

    def _query(self, p):
        r = np.linalg.norm(p, axis=1)
        unit = p / np.where(r == 0, 1.0, r)[:, None]
        unit[r == 0, 0] = 1.0  # the centre: any surface point is nearest; take +x
        return r - self.radius, unit * self.radius

    def min_width(self):
        return 2.0 * self.radius

    def describe(self):
        return f"{type(self).__name__}(radius={self.radius:g})"


class Disk(_Round):
    """Disk of `radius` about the body origin (2D)."""
    name, dim = "disk", 2

    def mass_properties(self, density):
        rho, r = _positive("density", density), self.radius
        mass = rho * np.pi * r ** 2
        return mass, np.zeros(2), self._planar_inertia(0.5 * mass * r ** 2)

    def surface_mesh(self, n=128):
        t = 2 * np.pi * np.arange(n) / n
        return self._outline(self.radius * np.cos(t), self.radius * np.sin(t))


class Sphere(_Round):
    """Sphere of `radius` about the body origin (3D)."""
    name, dim = "sphere", 3

    def mass_properties(self, density):
        rho, r = _positive("density", density), self.radius
        mass = rho * 4.0 / 3.0 * np.pi * r ** 3
        return mass, np.zeros(3), np.eye(3) * 0.4 * mass * r ** 2

    def surface_mesh(self, subdivisions=3):
        import trimesh
        m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=self.radius)
        return np.asarray(m.vertices, float), _faces(*m.faces)


# --- ellipse and ellipsoid --------------------------------------------------------------

def _ellipsoid_closest(e, y):
    """Closest point on sum_i (x_i/e_i)^2 = 1 to each row of y >= 0 (first orthant), semi-axes
    e sorted descending (Eberly 2013, bisection form, any dim; lengths in units of e[-1]).

    The closest point is x_i = e_i^2 y_i / (e_i^2 - 1 + u) with u > 0 the root of
    F(u) = sum_i (e_i y_i / (e_i^2 - 1 + u))^2 - 1. Eberly bisects on s = u - 1; bisecting on
    u itself keeps full relative precision when u is tiny (points near the plane y_n = 0)."""
    m, n = y.shape
    x = np.zeros_like(y)
    if n == 1:
        x[:, 0] = e[0]
        return x
    unit = e[-1]                            # work in units of the smallest semi-axis
    e, y = e / unit, y / unit
    d = e ** 2 - 1.0                        # >= 0, exact for the smallest axis
    pos = y[:, -1] > 0
    if pos.any():                           # one root, bracketed in [z_n, max(1, |e*y|)]
        yp = y[pos]
        num = e * yp
        g = ((yp / e) ** 2).sum(axis=1) - 1.0
        lo = yp[:, -1].copy()
        hi = np.where(g < 0, 1.0, np.linalg.norm(num, axis=1))
        for _ in range(2200):               # halves until lo, hi are adjacent doubles
            u = 0.5 * (lo + hi)
            if np.all((u == lo) | (u == hi)):
                break
            f = ((num / (d + u[:, None])) ** 2).sum(axis=1) - 1.0
            lo = np.where(f >= 0, u, lo)
            hi = np.where(f <= 0, u, hi)
        x[pos] = e ** 2 * yp / (d + u[:, None])
    zero = ~pos
    if zero.any():
        # y_n = 0: the nearest point leaves the plane (x_n > 0) when y is inside the
        # evolute region (u = 0 gives a point on the surface), else it lies in x_n = 0
        yz = y[zero]
        numer, denom = e[:-1] * yz[:, :-1], d[:-1]
        ok = np.all(numer < denom, axis=1)
        xde = np.where(ok[:, None], numer / np.where(denom > 0, denom, 1.0), 0.0)
        discr = 1.0 - (xde ** 2).sum(axis=1)
        ok &= discr > 0
        xz = np.zeros_like(yz)
        xz[ok, :-1] = e[:-1] * xde[ok]
        xz[ok, -1] = np.sqrt(discr[ok])
        if (~ok).any():
            xz[~ok, :-1] = _ellipsoid_closest(e[:-1], yz[~ok, :-1])
        x[zero] = xz
    return x * unit


class _Elliptic(GrainShape):
    def _init(self, names, axes):
        self.axes = np.array([_positive(f"{type(self).__name__} {k}", v)
                              for k, v in zip(names, axes)])
        self._names = names

    def bounds(self):
        return -self.axes.copy(), self.axes.copy()

    def _query(self, p):
        order = np.argsort(-self.axes, kind="stable")   # Eberly needs e descending
        x = np.empty_like(p)
        x[:, order] = _ellipsoid_closest(self.axes[order], np.abs(p[:, order]))
        x = np.copysign(x, p)                           # back to the point's orthant
        inside = ((p / self.axes) ** 2).sum(axis=1) < 1.0
        dist = np.linalg.norm(p - x, axis=1)
        return np.where(inside, -dist, dist), x

    def min_width(self):
        return 2.0 * self.axes.min()

    def describe(self):
        args = ", ".join(f"{k}={v:g}" for k, v in zip(self._names, self.axes))
        return f"{type(self).__name__}({args})"


class Ellipse(_Elliptic):
    """Ellipse with semi-axes `a` along body x and `c` along body z (2D)."""
    name, dim = "ellipse", 2

    def __init__(self, a, c):
        self._init(("a", "c"), (a, c))

    def mass_properties(self, density):
        rho, (a, c) = _positive("density", density), self.axes
        mass = rho * np.pi * a * c
        return mass, np.zeros(2), self._planar_inertia(0.25 * mass * (a * a + c * c))

    def surface_mesh(self, n=128):
        t = 2 * np.pi * np.arange(n) / n
        return self._outline(self.axes[0] * np.cos(t), self.axes[1] * np.sin(t))


class Ellipsoid(_Elliptic):
    """Ellipsoid with semi-axes `a`, `b`, `c` along body x, y, z (3D)."""
    name, dim = "ellipsoid", 3

    def __init__(self, a, b, c):
        self._init(("a", "b", "c"), (a, b, c))

    def mass_properties(self, density):
        rho, (a, b, c) = _positive("density", density), self.axes
        mass = rho * 4.0 / 3.0 * np.pi * a * b * c
        return mass, np.zeros(3), np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 5

    def surface_mesh(self, subdivisions=3):
        import trimesh
        m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
        return np.asarray(m.vertices, float) * self.axes, _faces(*m.faces)


# --- polygon ----------------------------------------------------------------------------

def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _segments_touch(p1, p2, q1, q2):
    """Closed segments p1p2 and q1q2 (arrays (..., 2)) share a point."""
    o1, o2 = _cross(p2 - p1, q1 - p1), _cross(p2 - p1, q2 - p1)
    o3, o4 = _cross(q2 - q1, p1 - q1), _cross(q2 - q1, p2 - q1)
    hit = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    collinear = (o1 == 0) & (o2 == 0)
    # collinear pairs pass the orientation test; they touch only if their spans overlap
    t = p2 - p1
    a, b, c, dd = [np.einsum("...i,...i->...", v, t) for v in (p1, p2, q1, q2)]
    overlap = (np.maximum(c, dd) >= np.minimum(a, b)) & (np.minimum(c, dd) <= np.maximum(a, b))
    return hit & (~collinear | overlap)


def _caliper_width_2d(pts):
    """Minimal width of the convex hull of pts (k, 2): exact (rotating calipers: the minimum
    has one side flush with a hull edge)."""
    from scipy.spatial import ConvexHull
    h = pts[ConvexHull(pts).vertices]
    e = np.roll(h, -1, axis=0) - h
    n = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
    proj = h @ n.T
    return float((proj.max(axis=0) - proj.min(axis=0)).min())


class Polygon(GrainShape):
    """Simple polygon (convex or concave, either winding) with (k, 2) x-z `vertices` in the
    body frame; its centre of mass is the centroid, not necessarily the origin."""
    name, dim = "polygon", 2

    def __init__(self, vertices):
        v = np.array(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.isfinite(v).all():
            raise SceneError(f"Polygon vertices: expected a (k, 2) array of finite x, z "
                             f"with k >= 3, got shape {v.shape}")
        if np.array_equal(v[0], v[-1]):
            v = v[:-1]                                  # closed loop given: drop the repeat
        k = len(v)
        b = np.roll(v, -1, axis=0)                      # edge i runs from v[i] to b[i]
        e = b - v
        if k < 3 or np.any(np.all(e == 0, axis=1)):
            raise SceneError("Polygon vertices: repeated consecutive vertices (zero-length "
                             "edge); remove the duplicates")
        # an edge doubling back onto the previous one (a spike) is degenerate
        e1 = np.roll(e, -1, axis=0)
        spike = (_cross(e, e1) == 0) & (np.einsum("ij,ij->i", e, e1) < 0)
        if spike.any():
            i = int(np.argmax(spike))
            raise SceneError(f"Polygon vertices: the outline doubles back at vertex {(i + 1) % k} "
                             f"(degenerate spike); remove it")
        # non-adjacent edges must not touch (O(k^2), fine for grain outlines)
        i, j = np.triu_indices(k, 2)
        far = ~((i == 0) & (j == k - 1))
        i, j = i[far], j[far]
        bad = _segments_touch(v[i], b[i], v[j], b[j])
        if bad.any():
            raise SceneError(f"Polygon vertices: edges {i[bad][0]} and {j[bad][0]} intersect "
                             f"(the polygon must be simple: no self-intersections)")
        area2 = _cross(v, b).sum()
        if abs(area2) <= 1e-12 * (np.ptp(v, axis=0) ** 2).sum():
            raise SceneError("Polygon vertices: the polygon has zero area (degenerate)")
        self.vertices = v if area2 > 0 else v[::-1].copy()   # store counter-clockwise in x-z

    @classmethod
    def from_csv(cls, path, scale=1.0):
        """Polygon from a CSV of x,z vertices with a header line (geometry/*.csv)."""
        return cls(scale * np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2))

    def bounds(self):
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def _query(self, p, chunk=1 << 16):
        a = self.vertices
        ab = np.roll(a, -1, axis=0) - a
        l2 = (ab ** 2).sum(axis=1)
        sd, cp = np.empty(len(p)), np.empty_like(p)
        step = max(1, chunk // len(a))
        for s in range(0, len(p), step):
            q = p[s:s + step]
            ap = q[:, None, :] - a[None]
            t = np.clip((ap * ab).sum(axis=2) / l2, 0.0, 1.0)
            foot = a + t[..., None] * ab                  # nearest point on every edge
            d2 = ((q[:, None, :] - foot) ** 2).sum(axis=2)
            j = d2.argmin(axis=1)
            rows = np.arange(len(q))
            cp[s:s + step] = foot[rows, j]
            # inside by the crossing number (even-odd rule; the polygon is simple)
            az, bz = a[:, 1], a[:, 1] + ab[:, 1]
            span = (az > q[:, 1:2]) != (bz > q[:, 1:2])
            dz = np.where(ab[:, 1] == 0, 1.0, ab[:, 1])
            xcut = a[:, 0] + (q[:, 1:2] - az) * ab[:, 0] / dz
            inside = (span & (q[:, 0:1] < xcut)).sum(axis=1) % 2 == 1
            dist = np.sqrt(d2[rows, j])
            sd[s:s + step] = np.where(inside, -dist, dist)
        return sd, cp

    def mass_properties(self, density):
        rho = _positive("density", density)
        ref = self.vertices.mean(axis=0)                  # local origin: less cancellation
        x, z = (self.vertices - ref).T
        x1, z1 = np.roll(x, -1), np.roll(z, -1)
        c = x * z1 - x1 * z
        area = c.sum() / 2
        cx = ((x + x1) * c).sum() / (6 * area)
        cz = ((z + z1) * c).sum() / (6 * area)
        # integral (x^2 + z^2) dA about ref (Steger 1996), then parallel axes to the centroid
        polar = ((x * x + x * x1 + x1 * x1 + z * z + z * z1 + z1 * z1) * c).sum() / 12
        polar -= area * (cx * cx + cz * cz)
        mass = rho * area
        return mass, ref + np.array([cx, cz]), self._planar_inertia(rho * polar)

    def min_width(self):
        """Exact minimal caliper width of the convex hull (an upper bound on the thinnest
        part of a concave polygon: a thin arm is not seen)."""
        return _caliper_width_2d(self.vertices)

    def surface_mesh(self):
        return self._outline(self.vertices[:, 0], self.vertices[:, 1])

    def describe(self):
        lo, hi = self.bounds()
        return f"Polygon({len(self.vertices)} vertices, extent={np.round(hi - lo, 6).tolist()})"


# --- triangle meshes --------------------------------------------------------------------

def _caliper_width_3d(hull, max_work=5e7):
    """Minimal width of a convex polyhedron. The minimum is attained along a face normal or
    along the cross product of two edges (Houle & Toussaint 1988), so testing all of them is
    exact; for big hulls (edge pairs x vertices > max_work) only face normals are tested,
    which is an upper bound (tight to the hull's faceting)."""
    v = np.asarray(hull.vertices, float)
    dirs = [np.asarray(hull.face_normals, float)]
    edges = np.asarray(hull.edges_unique)
    ev = v[edges[:, 1]] - v[edges[:, 0]]
    if len(ev) ** 2 / 2 * len(v) <= max_work:
        i, j = np.triu_indices(len(ev), 1)
        n = np.cross(ev[i], ev[j])
        norm = np.linalg.norm(n, axis=1)
        keep = norm > 1e-12 * norm.max()
        dirs.append(n[keep] / norm[keep, None])
    width = np.inf
    for n in dirs:
        for s in range(0, len(n), 4096):
            proj = v @ n[s:s + 4096].T
            width = min(width, float((proj.max(axis=0) - proj.min(axis=0)).min()))
    return width


class MeshGrain(GrainShape):
    """A closed triangle mesh (trimesh.Trimesh, or a path to an STL/OBJ/PLY file) scaled by
    `scale`, in its own coordinates (the body frame); the centre of mass is the mesh's."""
    name, dim = "mesh", 3

    def __init__(self, mesh, scale=1.0, label=None):
        import trimesh
        if isinstance(mesh, (str, bytes)) or hasattr(mesh, "__fspath__"):
            source = str(mesh)
            try:
                mesh = trimesh.load(source, force="mesh")
            except Exception as exc:
                raise SceneError(f"MeshGrain mesh {source!r} could not be read: {exc}") from exc
        elif isinstance(mesh, trimesh.Trimesh):
            source = "<trimesh>"
        else:
            raise SceneError(f"MeshGrain mesh: expected a trimesh.Trimesh or a file path, "
                             f"got {type(mesh).__name__}")
        mesh = mesh.copy()
        scale = _positive("MeshGrain scale", scale)
        if scale != 1.0:
            mesh.apply_scale(scale)
        if not mesh.is_watertight:
            raise SceneError(f"MeshGrain mesh {source} is not watertight (holes or open "
                             f"edges), so its inside, mass and inertia are undefined; close it, "
                             f"e.g. trimesh.repair.fill_holes(mesh) or use mesh.convex_hull")
        if not mesh.is_winding_consistent or mesh.volume <= 0:
            raise SceneError(f"MeshGrain mesh {source}: faces are not consistently wound "
                             f"outward (volume {mesh.volume:g}); fix with "
                             f"trimesh.repair.fix_normals(mesh)")
        self.mesh, self.source, self.scale = mesh, label or source, scale
        # convex (boulders): inside = behind every face plane, far cheaper than ray tests
        self._planes = (np.asarray(mesh.face_normals, float),
                        np.einsum("ij,ij->i", mesh.face_normals, mesh.triangles[:, 0])
                        ) if mesh.is_convex else None

    def bounds(self):
        b = self.mesh.bounds
        return b[0].copy(), b[1].copy()

    def _query(self, p):
        import trimesh
        if len(p) == 0:
            return np.empty(0), p.copy()
        cp, dist, _ = trimesh.proximity.closest_point(self.mesh, p)
        if self._planes is None:
            inside = self.mesh.contains(p)
        else:
            n, off = self._planes
            inside = np.max(p @ n.T - off, axis=1) < 0
        return np.where(inside, -dist, dist), cp

    def mass_properties(self, density):
        import trimesh
        mp = trimesh.triangles.mass_properties(self.mesh.triangles,
                                               density=_positive("density", density))
        return float(mp.mass), np.asarray(mp.center_mass, float), np.asarray(mp.inertia, float)

    def min_width(self):
        """Minimal caliper width of the convex hull: exact for hulls up to a few hundred
        edges, else an upper bound from its face normals; a concave mesh's thin parts are
        not seen."""
        return _caliper_width_3d(self.mesh.convex_hull)

    def surface_mesh(self):
        return np.asarray(self.mesh.vertices, float), _faces(*self.mesh.faces)

    def describe(self):
        s = f", scale={self.scale:g}" if self.scale != 1.0 else ""
        return f"MeshGrain({self.source}, {len(self.mesh.faces)} faces{s})"


def boulder(size, seed, n_points=20, flatness=(1.0, 1.0, 1.0)):
    """A random convex "boulder": the convex hull of `n_points` seeded random points (random
    directions, radii in [0.6, 1]) stretched by `flatness` along x, y, z, scaled so that its
    largest bounding-box extent is `size`, and moved so its centre of mass is the origin.
    The same (size, seed, n_points, flatness) always gives the same mesh."""
    import trimesh
    size = _positive("boulder size", size)
    flat = np.asarray(flatness, float).reshape(-1)
    if flat.size != 3 or np.any(~np.isfinite(flat)) or np.any(flat <= 0):
        raise SceneError(f"boulder flatness={flatness}: expected three factors > 0 (x, y, z)")
    if int(n_points) < 4:
        raise SceneError(f"boulder n_points={n_points}: a solid needs at least 4 points")
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(int(n_points), 3))
    pts = d / np.linalg.norm(d, axis=1)[:, None] * rng.uniform(0.6, 1.0, size=(int(n_points), 1))
    hull = trimesh.convex.convex_hull(pts * flat)
    hull.apply_scale(size / hull.extents.max())
    hull.apply_translation(-hull.center_mass)
    label = f"boulder(size={size:g}, seed={seed}" + (
        f", flatness={flat.tolist()})" if np.any(flat != 1) else ")")
    return MeshGrain(hull, label=label)


# --- boundary particles -----------------------------------------------------------------

def _index_grid(lo, hi):
    """All integer points of the box [lo, hi] (inclusive), (n, dim)."""
    axes = np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(lo, hi)], indexing="ij")
    return np.stack([g.reshape(-1) for g in axes], axis=1)


def grain_particles(shape, dp, depth):
    """Boundary particles of a grain: lattice points (i + 1/2) dp (symmetric about the shape's
    origin) strictly inside the shape (sd < 0) and within `depth` of its surface
    (sd >= -depth). Returns (offsets, normals), both (m, dim) in the body frame: offsets =
    position - centre of mass; normals = 2 (closest_point - p), the vector to the particle's
    ghost node across the surface (mDBC, English et al. 2022).

    The lattice is screened in blocks first: a signed distance is 1-Lipschitz, so a block
    whose centre is further than its half-diagonal from the shell holds no particle; the
    cost is then O(surface x depth) rather than O(volume)."""
    dp = _positive("dp", dp)
    depth = _positive("depth", depth)
    dim = shape.dim
    lo, hi = shape.bounds()
    i0 = np.ceil(lo / dp - 0.5 - 1e-9).astype(int)       # lattice index range covering bounds
    i1 = np.floor(hi / dp - 0.5 + 1e-9).astype(int)
    B = int(np.clip(np.ceil(depth / dp), 2, 16))         # block edge, in lattice points
    j0, j1 = np.floor_divide(i0, B), np.floor_divide(i1, B)
    blocks = _index_grid(j0, j1)
    centres = (blocks * B + B / 2) * dp                  # mean of the block's lattice points
    radius = 0.5 * (B - 1) * dp * np.sqrt(dim)
    sd_c = shape.signed_distance(centres)
    keep = (sd_c < radius) & (sd_c >= -depth - radius)
    local = _index_grid(np.zeros(dim, int), np.full(dim, B - 1))
    idx = (blocks[keep][:, None, :] * B + local[None]).reshape(-1, dim)
    p = (idx + 0.5) * dp
    if len(p):
        sd, cp = shape._query(p) if hasattr(shape, "_query") else (
            shape.signed_distance(p), shape.closest_point(p))
        sel = (sd < 0) & (sd >= -depth)
        p, cp = p[sel], cp[sel]
    if len(p) == 0:
        raise SceneError(f"{shape.describe()}: no boundary particle at dp={dp:g}, "
                         f"depth={depth:g}; the grain is smaller than the particle spacing")
    com = shape.mass_properties(1.0)[1]
    return p - com, 2.0 * (cp - p)


GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


def _sphere_points(n, twist):
    """n nearly uniform unit vectors (a Fibonacci spiral, turned by `twist` radians)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    rho = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = GOLDEN_ANGLE * i + twist
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def layered_particles(shape, dp, depth):
    """Boundary particles of a Disk or Sphere in layers that follow its surface: layer k
    is the shell between depths k dp and (k + 1) dp (the core, where it is reached, the
    last: one particle at the centre, or a ring at half its radius), its particles on the
    sphere (circle) through the shell's middle, as many as
    round(shell measure / dp^dim), equally spaced (2D; staggered by half a spacing from
    layer to layer) or on a Fibonacci spiral (3D), each with the measure shell / count.
    Layers whose middle is deeper than `depth` are left out (the interior pays nothing).
    Returns (offsets, normals, volumes) as `grain_particles`, plus each particle's area
    (2D) or volume (3D)."""
    dp = _positive("dp", dp)
    depth = _positive("depth", depth)
    if not isinstance(shape, _Round):
        raise SceneError(f"{shape.describe()}: layered boundary particles exist for Disk and "
                         f"Sphere; use the lattice layout for other shapes")
    a, dim = shape.radius, shape.dim
    offsets, normals, volumes = [], [], []
    k = 0
    while (k + 0.5) * dp <= depth + 1e-9 * dp and a - k * dp > 1e-6 * dp:
        outer, inner = a - k * dp, max(a - (k + 1) * dp, 0.0)
        if dim == 2:
            measure = np.pi * (outer ** 2 - inner ** 2)
        else:
            measure = 4.0 / 3.0 * np.pi * (outer ** 3 - inner ** 3)
        count = max(int(round(measure / dp ** dim)), 1)
        r = 0.5 * (outer + inner) if count > 1 else 0.0
        if dim == 2:
            t = 2.0 * np.pi * (np.arange(count) + 0.5 * (k % 2)) / count
            unit = np.stack([np.cos(t), np.sin(t)], axis=1)
        else:
            unit = _sphere_points(count, k * GOLDEN_ANGLE) if count > 1 else np.eye(3)[:1]
        offsets.append(r * unit)
        normals.append(2.0 * (a - r) * unit)
        volumes.append(np.full(count, measure / count))
        k += 1
    if not offsets:
        raise SceneError(f"{shape.describe()}: no boundary particle at dp={dp:g}, "
                         f"depth={depth:g}; the grain is smaller than the particle spacing")
    return np.concatenate(offsets), np.concatenate(normals), np.concatenate(volumes)


def boundary_particles(shape, dp, depth, layout="layered"):
    """(offsets, normals, volumes) of a grain's boundary particles: 'layered' for disks
    and spheres (layered_particles), the lattice (grain_particles, each dp^dim) for every
    other shape or with layout='lattice'."""
    if layout == "layered" and isinstance(shape, _Round):
        return layered_particles(shape, dp, depth)
    offsets, normals = grain_particles(shape, dp, depth)
    return offsets, normals, np.full(len(offsets), dp ** shape.dim)


def check_resolvable(shape, dp, min_across=4):
    """Raise SceneError if the grain is under `min_across` particle spacings across."""
    dp = _positive("dp", dp)
    width = shape.min_width()
    if width < min_across * dp:
        raise SceneError(
            f"{shape.describe()} is only {width / dp:.1f} dp across (smallest width "
            f"{width:g}, dp={dp:g}); a no-slip surface needs at least {min_across} particles "
            f"across the grain: use dp <= {width / min_across:g}, or scale the grain up by "
            f"{min_across * dp / width:.3g}x (smallest width >= {min_across * dp:g})")
