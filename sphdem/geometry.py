"""Shapes and the particles they make.

A shape answers two questions about points in the scene's coordinates (x-z in 2D, x-y-z
in 3D): `signed_distance` (negative inside the solid or region) and `closest_point` (the
nearest point on its surface). From those alone come fluid particles (lattice points
inside a region), wall particles (lattice points inside a solid, down to a depth that
covers the kernel support) and each wall particle's normal, the vector to its ghost node
2 x closest_point - p (English et al. 2022): exact for boxes, tanks, planes, spheres and
cylinders, nearest-surface-point for meshes. In a tank's corner the closest point is the
corner itself, so the ghost is the mirror through the corner point.

Coordinates are always given as 3-vectors (x, y, z); a 2D scene drops y, so the same case
can be extruded to 3D.
"""
import numpy as np


class SceneError(ValueError):
    """Bad input; the message names the parameter and the fix."""


def project(v, dim):
    v = np.asarray(v, dtype=np.float64).reshape(-1)
    if v.size != 3:
        raise SceneError(f"expected a 3-vector (x, y, z), got {v.tolist()}")
    return v[[0, 2]] if dim == 2 else v.copy()


class Shape:
    name = "shape"

    def bind(self, dim):
        """Return a copy working in `dim` dimensions (3-vectors projected)."""
        raise NotImplementedError

    def bounds(self):
        raise NotImplementedError

    def signed_distance(self, p):
        raise NotImplementedError

    def closest_point(self, p):
        raise NotImplementedError

    def generation_bounds(self, depth):
        """Box in which lattice points can belong to the shape's particles."""
        lo, hi = self.bounds()
        return lo - depth, hi + depth

    def __repr__(self):
        return self.describe()

    def describe(self):
        return self.name


def _box_sd(p, lo, hi):
    q = np.maximum(lo - p, p - hi)  # per-axis distance outside (<0 inside); hi may be inf
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    inside = np.minimum(q.max(axis=1), 0.0)
    return outside + inside


def _box_closest(p, lo, hi):
    out = np.clip(p, lo, hi)
    inside = np.all((p > lo) & (p < hi), axis=1)
    if inside.any():
        pi = p[inside]
        d_lo = pi - lo
        d_hi = hi - pi
        d = np.concatenate([d_lo, d_hi], axis=1)
        face = d.argmin(axis=1)
        dim = p.shape[1]
        q = pi.copy()
        rows = np.arange(pi.shape[0])
        axis = face % dim
        q[rows, axis] = np.where(face < dim, lo[axis], hi[axis])
        out[inside] = q
    return out


class Box(Shape):
    """Axis-aligned box [lo, hi]: a fluid region, or a solid wall/obstacle."""
    name = "box"

    def __init__(self, lo, hi):
        self.lo3 = np.asarray(lo, float)
        self.hi3 = np.asarray(hi, float)
        self.lo = self.lo3
        self.hi = self.hi3

    def bind(self, dim):
        b = Box(self.lo3, self.hi3)
        b.lo, b.hi = project(self.lo3, dim), project(self.hi3, dim)
        if np.any(b.hi <= b.lo):
            raise SceneError(f"box lo={self.lo3.tolist()} hi={self.hi3.tolist()}: every "
                             f"component of hi must exceed lo (in 2D y is ignored)")
        return b

    def bounds(self):
        return self.lo, self.hi

    def signed_distance(self, p):
        return _box_sd(p, self.lo, self.hi)

    def closest_point(self, p):
        return _box_closest(p, self.lo, self.hi)

    def describe(self):
        return f"Box(lo={self.lo3.tolist()}, hi={self.hi3.tolist()})"


class Tank(Shape):
    """A container whose inside is the box [lo, hi]; the solid is everything outside it
    (walls of the requested thickness), with the top (+z) open unless closed=True."""
    name = "tank"

    def __init__(self, lo, hi, closed=False):
        self.lo3 = np.asarray(lo, float)
        self.hi3 = np.asarray(hi, float)
        self.closed = closed

    def bind(self, dim):
        t = Tank(self.lo3, self.hi3, self.closed)
        t.inner = Box(self.lo3, self.hi3).bind(dim)
        t.lo, t.hi = t.inner.lo, t.inner.hi
        t.open_hi = t.hi.copy()
        if not self.closed:
            t.open_hi[-1] = np.inf
        return t

    def bounds(self):
        return self.lo, self.hi

    def generation_bounds(self, depth):
        lo = self.lo - depth
        hi = self.hi + depth
        if not self.closed:
            hi[-1] = self.hi[-1]
        return lo, hi

    def signed_distance(self, p):
        return -_box_sd(p, self.lo, self.open_hi)

    def closest_point(self, p):
        return _box_closest(p, self.lo, self.open_hi)

    def describe(self):
        return f"Tank(lo={self.lo3.tolist()}, hi={self.hi3.tolist()}, closed={self.closed})"


class Plane(Shape):
    """Half-space behind the plane through `point` with outward `normal` (the fluid side),
    limited to the box [lo, hi] (its extent)."""
    name = "plane"

    def __init__(self, point, normal, lo, hi):
        self.point3 = np.asarray(point, float)
        self.normal3 = np.asarray(normal, float)
        self.lo3 = np.asarray(lo, float)
        self.hi3 = np.asarray(hi, float)

    def bind(self, dim):
        s = Plane(self.point3, self.normal3, self.lo3, self.hi3)
        s.point = project(self.point3, dim)
        n = project(self.normal3, dim)
        norm = np.linalg.norm(n)
        if norm == 0:
            raise SceneError(f"plane normal {self.normal3.tolist()} has no component in "
                             f"the {'x-z plane' if dim == 2 else 'scene'}")
        s.normal = n / norm
        s.lo, s.hi = project(self.lo3, dim), project(self.hi3, dim)
        return s

    def bounds(self):
        return self.lo, self.hi

    def generation_bounds(self, depth):
        return self.lo - depth * np.abs(self.normal), self.hi + depth * np.abs(self.normal)

    def signed_distance(self, p):
        return (p - self.point) @ self.normal

    def closest_point(self, p):
        return p - np.outer(self.signed_distance(p), self.normal)

    def describe(self):
        return f"Plane(point={self.point3.tolist()}, normal={self.normal3.tolist()})"


class Sphere(Shape):
    """Sphere (a disk in 2D) of `radius` about `center`."""
    name = "sphere"

    def __init__(self, center, radius):
        if radius <= 0:
            raise SceneError(f"sphere radius={radius}: must be > 0")
        self.center3 = np.asarray(center, float)
        self.radius = float(radius)

    def bind(self, dim):
        s = Sphere(self.center3, self.radius)
        s.center = project(self.center3, dim)
        return s

    def bounds(self):
        return self.center - self.radius, self.center + self.radius

    def signed_distance(self, p):
        return np.linalg.norm(p - self.center, axis=1) - self.radius

    def closest_point(self, p):
        d = p - self.center
        r = np.linalg.norm(d, axis=1)
        r = np.where(r == 0, 1.0, r)
        return self.center + d * (self.radius / r)[:, None]

    def describe(self):
        return f"Sphere(center={self.center3.tolist()}, radius={self.radius})"


class Cylinder(Shape):
    """Solid cylinder of `radius` and `length` along the unit `axis` through `center`.
    In 2D the axis must be y and the cylinder is a disk in the x-z plane."""
    name = "cylinder"

    def __init__(self, center, axis, radius, length):
        if radius <= 0 or length <= 0:
            raise SceneError(f"cylinder radius={radius}, length={length}: both must be > 0")
        self.center3 = np.asarray(center, float)
        self.axis3 = np.asarray(axis, float) / np.linalg.norm(axis)
        self.radius = float(radius)
        self.length = float(length)

    def bind(self, dim):
        if dim == 2:
            if abs(abs(self.axis3[1]) - 1.0) > 1e-12:
                raise SceneError("a 2D scene (x-z plane) takes cylinders with axis=(0, 1, 0)")
            return Sphere(self.center3, self.radius).bind(2)
        c = Cylinder(self.center3, self.axis3, self.radius, self.length)
        c.center, c.axis = self.center3, self.axis3
        return c

    def bounds(self):
        ext = self.radius + 0.5 * self.length
        return self.center - ext, self.center + ext

    def _parts(self, p):
        d = p - self.center
        t = d @ self.axis
        radial = d - np.outer(t, self.axis)
        rr = np.linalg.norm(radial, axis=1)
        return t, radial, rr

    def signed_distance(self, p):
        t, _, rr = self._parts(p)
        q = np.stack([rr - self.radius, np.abs(t) - 0.5 * self.length], axis=1)
        return np.minimum(q.max(axis=1), 0) + np.linalg.norm(np.maximum(q, 0), axis=1)

    def closest_point(self, p):
        t, radial, rr = self._parts(p)
        safe = np.where(rr == 0, 1.0, rr)
        unit = radial / safe[:, None]
        half = 0.5 * self.length
        dr = rr - self.radius
        da = np.abs(t) - half
        inside = (dr < 0) & (da < 0)
        # outside: clamp radially and axially; inside: go to the nearer of side or cap
        r_c = np.where(inside & (dr >= da), self.radius, np.minimum(rr, self.radius))
        t_c = np.where(inside & (da > dr), np.sign(t) * half, np.clip(t, -half, half))
        return self.center + np.outer(t_c, self.axis) + unit * r_c[:, None]

    def describe(self):
        return f"Cylinder(center={self.center3.tolist()}, radius={self.radius}, length={self.length})"


class Mesh(Shape):
    """A closed triangle mesh (trimesh.Trimesh or a path to an STL/OBJ/PLY file): a fluid
    region or a solid wall. 3D scenes only. Must be watertight."""
    name = "mesh"

    def __init__(self, mesh, scale=1.0, translate=(0.0, 0.0, 0.0)):
        import trimesh
        if isinstance(mesh, (str, bytes)) or hasattr(mesh, "__fspath__"):
            source = str(mesh)
            try:
                mesh = trimesh.load_mesh(source)
            except Exception as exc:
                raise SceneError(f"mesh file {source!r} could not be read: {exc}") from exc
        else:
            source = "<trimesh>"
        mesh = mesh.copy()
        if scale != 1.0:
            mesh.apply_scale(scale)
        mesh.apply_translation(translate)
        self.mesh = mesh
        self.source = source

    def bind(self, dim):
        if dim != 3:
            raise SceneError(f"mesh {self.source}: meshes need a 3D scene (dim=3); in 2D use "
                             f"boxes, tanks, planes, spheres or cylinders")
        if not self.mesh.is_watertight:
            raise SceneError(f"mesh {self.source} is not watertight (it has holes or open "
                             f"edges); close it, e.g. trimesh.repair.fill_holes(mesh), so its "
                             f"inside is defined")
        return self

    def bounds(self):
        b = self.mesh.bounds
        return b[0].copy(), b[1].copy()

    def signed_distance(self, p):
        import trimesh
        # trimesh is positive inside; ours is negative inside
        return -trimesh.proximity.signed_distance(self.mesh, p)

    def closest_point(self, p):
        import trimesh
        closest, _, _ = trimesh.proximity.closest_point(self.mesh, p)
        return closest

    def describe(self):
        return f"Mesh({self.source}, {len(self.mesh.faces)} faces)"


def lattice(lo, hi, dp, origin, periodic_range=None):
    """Points origin + (i + 1/2) dp inside [lo, hi]; along a periodic axis k, only those in
    periodic_range[k] = (a, b) (which must span an integer number of dp)."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    axes = []
    for k in range(lo.size):
        a, b = lo[k], hi[k]
        if periodic_range is not None and periodic_range[k] is not None:
            a = max(a, periodic_range[k][0])
            b = min(b, periodic_range[k][1])
        i0 = int(np.ceil((a - origin[k]) / dp - 0.5 - 1e-9))
        i1 = int(np.floor((b - origin[k]) / dp - 0.5 + 1e-9))
        pts = origin[k] + (np.arange(i0, i1 + 1) + 0.5) * dp
        if periodic_range is not None and periodic_range[k] is not None:
            pts = pts[(pts >= periodic_range[k][0]) & (pts < periodic_range[k][1])]
        axes.append(pts)
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.reshape(-1) for g in grids], axis=1)


def fill_region(shape, dp, origin, periodic_range):
    lo, hi = shape.bounds()
    p = lattice(lo, hi, dp, origin, periodic_range)
    if p.size == 0:
        return p
    return p[shape.signed_distance(p) < 0.0]


def wall_particles(shape, dp, depth, origin, periodic_range):
    """Lattice points inside the solid, within `depth` of its surface, and their normals
    (vector to the ghost node)."""
    lo, hi = shape.generation_bounds(depth)
    p = lattice(lo, hi, dp, origin, periodic_range)
    if p.size == 0:
        return p, p
    sd = shape.signed_distance(p)
    keep = (sd < 0.0) & (sd >= -depth)
    p = p[keep]
    normal = 2.0 * (shape.closest_point(p) - p)
    return p, normal
