"""Level-set geometry of the grain shapes for DEM contacts.

This module owns the *contact geometry* of a grain shape, precomputed once per shape and
shared by every grain of that shape (Kawamoto, Ando, Viggiani & Andrade 2016, "Level set
discrete element method for three-dimensional computations with triaxial case study",
J. Mech. Phys. Solids 91:1-13):

  (a) a signed-distance grid `phi` (negative inside) on a regular grid of `spacing`, and
  (b) surface nodes: points on the surface with their unit outward normals and the surface
      area (3D) or outline length (2D) each node stands for (`node_weights`).

Contact detection (elsewhere) takes the nodes of grain B into the body frame of grain A and
evaluates A's grid there with `sample` (numba, bilinear in 2D / trilinear in 3D, returning
the gradient of that interpolant; FAR = 1e30 and a zero gradient outside the grid).

Frame. Everything here is in the *centre-of-mass body frame*, the frame of the rigid-body
table and of `shapes.grain_particles` offsets: body point = shape point - com, where `com`
is `shape.mass_properties(.)[1]` in the shape's own coordinates. A Polygon's com is its
centroid and a MeshGrain's the mesh's centre of mass (MeshGrain does *not* re-centre its
mesh; `boulder()` does), neither need be the shape origin; Disk, Ellipse, Sphere and
Ellipsoid have com = 0. `LevelSet.com` keeps that shift as a 3-vector:
shape.signed_distance(body point + com) is the shape's exact SDF. A lab point x of a grain
with centre of mass X and rotation R is the body point R^T (x - X). All points and vectors
are lab-style 3-vectors (x, y, z); 2D shapes live in the x-z plane: y = 0 in `origin`,
`nodes`, `node_normals`, the grid has ny = 1, `sample` reads p[0] and p[2] only and sets
grad[1] = 0.

Grid. Node (i, j, k) is at origin + spacing * (i, j, k), phi[i, j, k]; it covers the
shape's bounds plus `margin` on every side. phi at the nodes is exact:
  Disk, Ellipse, Polygon, Sphere, Ellipsoid: the shape's own `signed_distance`;
  MeshGrain: trimesh's proximity query takes ~20 s for a 5120-face mesh on 55k points, so a
    numba closest-triangle transform instead: exact point-triangle distances (Ericson
    2005, "Real-Time Collision Detection", 5.1.5) for every node within 4 spacings of the
    surface (each triangle visits the nodes of its bounding box grown by 4 spacings), signed
    by the angle-weighted pseudo-normal of the closest feature (Baerentzen & Aanaes 2005),
    which is exact; further nodes take the closest triangle of their neighbours (fast
    sweeping in 8 orders, as in Bridson's SDFGen), then walk to closer triangles sharing a
    vertex until none is closer, so their value is always the distance to a real triangle
    (never below the true distance); their sign is that of the connected region of far
    nodes they lie in (a region of nodes all > 4 h from the surface cannot cross it, and
    it takes the sign of a band node next to it). Against trimesh, at 1000 random band
    nodes and 2000 far nodes each of an icosphere(3), icosphere(4), two boulders and a
    concave bumpy sphere: equal to 6e-15 h everywhere, no sign differs.

Nodes. `node_spacing` (default = spacing) is the typical distance between neighbouring
nodes; in 2D consecutive nodes are at most node_spacing apart:
  Disk, Ellipse  equal arcs along the outline (an ellipse's axis ends are nodes);
                 weight = the arc length each;
  Polygon        every vertex plus points splitting each edge evenly; weight = half of the
                 two adjacent pieces; a corner's normal bisects its two edge normals;
  Sphere         Fibonacci sphere, 2/sqrt(3) area / node_spacing^2 nodes, equal weights;
  Ellipsoid      as many Fibonacci points mapped by x = (a u, b v, c w); weight = the map's
                 area Jacobian a b c |D^-1 u| * 4 pi / N (so the spacing varies with the
                 stretch: 1.6x between the ends of the axes of Ellipsoid(0.5, 0.3, 0.2));
  MeshGrain      the vertices of the mesh bisected until no edge exceeds 1.5 node_spacing
                 (every original vertex kept); weight = one third of the adjacent triangle
                 areas (the mesh area exactly); normal = angle-weighted pseudo-normal.
Nodes lie on the surface to round-off (|sd| < 1e-13 x size); weights sum to the perimeter /
area to 1e-15 (Ellipsoid: 2e-9, the Jacobian quadrature; a MeshGrain: its mesh's area).

Accuracy at the default spacing h = min_width / 30, at random points within 2 h of the
surface (e: |sample - exact SDF| / h; g: | |grad| - 1 |; angle between grad and the exact
normal):
  Disk(0.3)                 e 0.010, g 2.6 %, 2.2 deg
  Ellipse(0.5, 0.2)         e 0.029, g 4.1 %, 6.8 deg
  Sphere(0.3)               e 0.019, g 3.4 %, 3.0 deg
  Ellipsoid(0.5, 0.3, 0.2)  e 0.033, g 4.3 %, 4.8 deg
  Polygon (unit square)     0 (1e-14) in cells where the SDF is linear (> 2 h from corners
                            and from the inner diagonals); e 0.25 in the cells at the
                            kinks and round outer corners
  boulder(1, s), s = 1,2,5  0 in cells where the SDF is one face's plane; outside > 2 h from
                            edges e 0.018, g 3.2 %; in the cells at edges e 0.36, g 65 %
  icosphere(4) R = 0.3      vs |p| - R: e 0.033 (the facets sit up to 0.017 h inside the
  (MeshGrain)               sphere), g 3.9 %; icosphere(3): e 0.075, facets 0.068 h inside
The interpolated SDF is second-order accurate (~h^2 / (8 r) for curvature radius r), its
gradient only first-order in norm and direction (up to ~h / (2 r) per axis); normalise grad
for a contact normal. Build times after numba compilation (one core of a shared 2-core
machine): boulder(1, 1) 0.17 s (48x46x48 grid, 5858 nodes), icosphere(3) (642 vertices)
0.23 s (38^3, 2562 nodes), icosphere(4) 0.8 s, Ellipsoid(0.5, 0.3, 0.2) 0.6 s (the Eberly
bisection of shapes.py on 158k nodes), Disk / Sphere / Polygon < 10 ms.

`levelset_of` caches by shape *content* (class and exact parameters; for a mesh, a hash of
its vertices and faces) with the resolved spacing, node_spacing and margin, so grains that
share a shape share one LevelSet: its arrays are read-only. `clear_cache()` empties it.
"""
import hashlib
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..geometry import SceneError
from .shapes import Disk, Ellipse, Ellipsoid, MeshGrain, Polygon, Sphere

FAR = 1e30          # what `sample` returns outside the grid
BAND = 4.0          # mesh SDF: exact closest triangle within BAND spacings of the surface
MESH_EDGE = 1.5     # mesh nodes: edges bisected down to <= MESH_EDGE * node_spacing
SWEEPS = 2          # mesh SDF: rounds of the 8 sweep orders away from the band
_CACHE = {}


@dataclass
class LevelSet:
    """Signed-distance grid and surface nodes of a grain shape, in its centre-of-mass body
    frame (see the module docstring). Pass (phi, origin, spacing, shape, dim) to `sample`."""
    dim: int                  # 2 or 3
    origin: np.ndarray        # (3,) body-frame position of grid node (0, 0, 0); 2D: y = 0
    spacing: float
    shape: np.ndarray         # (3,) int64 (nx, ny, nz); 2D: ny = 1
    phi: np.ndarray           # (nx, ny, nz) float64 C-contiguous, negative inside
    nodes: np.ndarray         # (M, 3) surface nodes, body frame (2D: y = 0)
    node_normals: np.ndarray  # (M, 3) unit outward normals
    node_weights: np.ndarray  # (M,) area (3D) / length (2D) each node stands for
    bounding_radius: float    # farthest surface point from the centre of mass
    equivalent_radius: float  # radius of the sphere (3D) / disk (2D) of the same volume (area)
    com: np.ndarray = None    # (3,) centre of mass in the shape's own coordinates: shape
    #                           point = body point + com
    node_spacing: float = None
    margin: float = None
    description: str = ""

    @property
    def grid(self):
        """(phi, origin, spacing, shape, dim): the first five arguments of `sample`."""
        return self.phi, self.origin, self.spacing, self.shape, self.dim

    def evaluate(self, points):
        """phi (N,) and its gradient (N, 3) at body-frame 3-vectors `points` (N, 3), by
        `sample` (FAR and zero gradient outside the grid)."""
        p = np.ascontiguousarray(np.asarray(points, np.float64).reshape(-1, 3))
        out, grad = np.empty(len(p)), np.empty((len(p), 3))
        _sample_many(self.phi, self.origin, self.spacing, self.shape, self.dim, p, out, grad)
        return out, grad

    def grid_points(self):
        """Body-frame 3-vectors of the grid nodes, shape (nx, ny, nz, 3)."""
        axes = [self.origin[i] + self.spacing * np.arange(self.shape[i]) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)


# --- the sampler ------------------------------------------------------------------------

@njit(cache=True)
def sample(phi, origin, spacing, shape, dim, p, grad):
    """phi at the body-frame 3-vector p by bilinear (dim 2: x and z) or trilinear (dim 3)
    interpolation; grad[:] = the gradient of that interpolant (2D: grad[1] = 0). Outside
    the grid (or p not finite): returns FAR with grad = 0. Allocates nothing."""
    inv = 1.0 / spacing
    fx = (p[0] - origin[0]) * inv
    fz = (p[2] - origin[2]) * inv
    nx = shape[0]
    nz = shape[2]
    if not (fx >= 0.0 and fx <= nx - 1 and fz >= 0.0 and fz <= nz - 1):
        grad[0] = 0.0
        grad[1] = 0.0
        grad[2] = 0.0
        return FAR
    i = int(fx)
    if i > nx - 2:
        i = nx - 2
    k = int(fz)
    if k > nz - 2:
        k = nz - 2
    tx = fx - i
    tz = fz - k
    if dim == 2:
        f00 = phi[i, 0, k]
        f10 = phi[i + 1, 0, k]
        f01 = phi[i, 0, k + 1]
        f11 = phi[i + 1, 0, k + 1]
        a = f00 + (f10 - f00) * tx          # along x at z = k
        b = f01 + (f11 - f01) * tx          # along x at z = k + 1
        grad[0] = ((f10 - f00) * (1.0 - tz) + (f11 - f01) * tz) * inv
        grad[1] = 0.0
        grad[2] = (b - a) * inv
        return a + (b - a) * tz
    fy = (p[1] - origin[1]) * inv
    ny = shape[1]
    if not (fy >= 0.0 and fy <= ny - 1):
        grad[0] = 0.0
        grad[1] = 0.0
        grad[2] = 0.0
        return FAR
    j = int(fy)
    if j > ny - 2:
        j = ny - 2
    ty = fy - j
    c000 = phi[i, j, k]
    c100 = phi[i + 1, j, k]
    c010 = phi[i, j + 1, k]
    c110 = phi[i + 1, j + 1, k]
    c001 = phi[i, j, k + 1]
    c101 = phi[i + 1, j, k + 1]
    c011 = phi[i, j + 1, k + 1]
    c111 = phi[i + 1, j + 1, k + 1]
    # along x
    c00 = c000 + (c100 - c000) * tx
    c10 = c010 + (c110 - c010) * tx
    c01 = c001 + (c101 - c001) * tx
    c11 = c011 + (c111 - c011) * tx
    # along y
    c0 = c00 + (c10 - c00) * ty
    c1 = c01 + (c11 - c01) * ty
    # x-differences interpolated in y, z
    d00 = c100 - c000
    d10 = c110 - c010
    d01 = c101 - c001
    d11 = c111 - c011
    d0 = d00 + (d10 - d00) * ty
    d1 = d01 + (d11 - d01) * ty
    grad[0] = (d0 + (d1 - d0) * tz) * inv
    e0 = c10 - c00                           # y-differences at z = k, z = k + 1
    e1 = c11 - c01
    grad[1] = (e0 + (e1 - e0) * tz) * inv
    grad[2] = (c1 - c0) * inv
    return c0 + (c1 - c0) * tz


@njit(cache=True)
def _sample_many(phi, origin, spacing, shape, dim, pts, out, grad):
    g = np.empty(3)
    for n in range(pts.shape[0]):
        out[n] = sample(phi, origin, spacing, shape, dim, pts[n], g)
        grad[n, 0] = g[0]
        grad[n, 1] = g[1]
        grad[n, 2] = g[2]


# --- exact distance to a triangle mesh --------------------------------------------------

@njit(cache=True)
def _closest_on_triangle(px, py, pz, tri, t, q):
    """Closest point q (3,) on triangle tri[t] (3 vertices x 3) to p; returns (squared
    distance, region): 0 face, 1 + v vertex v, 4 + e edge e = (v_e, v_{e+1 mod 3})
    (Ericson 2005, 5.1.5)."""
    ax, ay, az = tri[t, 0, 0], tri[t, 0, 1], tri[t, 0, 2]
    bx, by, bz = tri[t, 1, 0], tri[t, 1, 1], tri[t, 1, 2]
    cx, cy, cz = tri[t, 2, 0], tri[t, 2, 1], tri[t, 2, 2]
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    region = -1
    if d1 <= 0.0 and d2 <= 0.0:
        q[0], q[1], q[2] = ax, ay, az
        region = 1
    if region < 0:
        bpx, bpy, bpz = px - bx, py - by, pz - bz
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        if d3 >= 0.0 and d4 <= d3:
            q[0], q[1], q[2] = bx, by, bz
            region = 2
        if region < 0:
            vc = d1 * d4 - d3 * d2
            if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
                v = d1 / (d1 - d3)
                q[0], q[1], q[2] = ax + v * abx, ay + v * aby, az + v * abz
                region = 4
            if region < 0:
                cpx, cpy, cpz = px - cx, py - cy, pz - cz
                d5 = abx * cpx + aby * cpy + abz * cpz
                d6 = acx * cpx + acy * cpy + acz * cpz
                if d6 >= 0.0 and d5 <= d6:
                    q[0], q[1], q[2] = cx, cy, cz
                    region = 3
                if region < 0:
                    vb = d5 * d2 - d1 * d6
                    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
                        w = d2 / (d2 - d6)
                        q[0], q[1], q[2] = ax + w * acx, ay + w * acy, az + w * acz
                        region = 6
                    if region < 0:
                        va = d3 * d6 - d5 * d4
                        if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
                            w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
                            q[0] = bx + w * (cx - bx)
                            q[1] = by + w * (cy - by)
                            q[2] = bz + w * (cz - bz)
                            region = 5
                        if region < 0:
                            s = va + vb + vc
                            if s > 0.0:
                                v = vb / s
                                w = vc / s
                                q[0] = ax + abx * v + acx * w
                                q[1] = ay + aby * v + acy * w
                                q[2] = az + abz * v + acz * w
                                region = 0
                            else:            # degenerate triangle: its first vertex
                                q[0], q[1], q[2] = ax, ay, az
                                region = 1
    dx, dy, dz = px - q[0], py - q[1], pz - q[2]
    return dx * dx + dy * dy + dz * dz, region


@njit(cache=True)
def _band_pass(tri, origin, h, n, w, d2, best, reg, cp):
    """Every triangle updates the nodes of its bounding box grown by w: squared distance,
    closest triangle, region and closest point of the nearest triangle so far."""
    q = np.empty(3)
    ny, nz = n[1], n[2]
    lo = np.empty(3, np.int64)
    hi = np.empty(3, np.int64)
    for t in range(tri.shape[0]):
        for a in range(3):
            m0 = min(tri[t, 0, a], tri[t, 1, a], tri[t, 2, a]) - w
            m1 = max(tri[t, 0, a], tri[t, 1, a], tri[t, 2, a]) + w
            lo[a] = max(0, int(math.ceil((m0 - origin[a]) / h)))
            hi[a] = min(n[a] - 1, int(math.floor((m1 - origin[a]) / h)))
        for i in range(lo[0], hi[0] + 1):
            px = origin[0] + i * h
            for j in range(lo[1], hi[1] + 1):
                py = origin[1] + j * h
                for k in range(lo[2], hi[2] + 1):
                    pz = origin[2] + k * h
                    idx = (i * ny + j) * nz + k
                    dd, r = _closest_on_triangle(px, py, pz, tri, t, q)
                    if dd < d2[idx]:
                        d2[idx] = dd
                        best[idx] = t
                        reg[idx] = r
                        cp[idx, 0] = q[0]
                        cp[idx, 1] = q[1]
                        cp[idx, 2] = q[2]


@njit(cache=True)
def _band_sign(origin, h, n, d2, best, reg, cp, w2, face_n, vert_n, edge_n, faces,
               face_edges, sd, band):
    """sd = +-distance for the band nodes (d2 <= w2), sign from the pseudo-normal of the
    closest feature; band[idx] = True there."""
    ny, nz = n[1], n[2]
    for idx in range(d2.shape[0]):
        if d2[idx] > w2:
            continue
        band[idx] = True
        i = idx // (ny * nz)
        j = (idx // nz) % ny
        k = idx % nz
        t = best[idx]
        r = reg[idx]
        if r == 0:
            nrm = face_n[t]
        elif r <= 3:
            nrm = vert_n[faces[t, r - 1]]
        else:
            nrm = edge_n[face_edges[t, r - 4]]
        dot = ((origin[0] + i * h - cp[idx, 0]) * nrm[0]
               + (origin[1] + j * h - cp[idx, 1]) * nrm[1]
               + (origin[2] + k * h - cp[idx, 2]) * nrm[2])
        d = math.sqrt(d2[idx])
        sd[idx] = -d if dot < 0.0 else d


@njit(cache=True)
def _sweep(tri, origin, h, n, band, d2, best, rounds):
    """Closest-triangle transform away from the band (fast sweeping, as in Bridson's SDFGen):
    in each of the 8 sweep orders every non-band node tries the closest triangles of its 7
    upwind neighbours; d2 is always the squared distance to a real triangle."""
    q = np.empty(3)
    nx, ny, nz = n[0], n[1], n[2]
    for _ in range(rounds):
        for order in range(8):
            si = 1 if order & 1 else -1
            sj = 1 if order & 2 else -1
            sk = 1 if order & 4 else -1
            for ii in range(nx):
                i = ii if si > 0 else nx - 1 - ii
                px = origin[0] + i * h
                for jj in range(ny):
                    j = jj if sj > 0 else ny - 1 - jj
                    py = origin[1] + j * h
                    for kk in range(nz):
                        k = kk if sk > 0 else nz - 1 - kk
                        idx = (i * ny + j) * nz + k
                        if band[idx]:
                            continue
                        pz = origin[2] + k * h
                        for c in range(1, 8):
                            a = i - si * (c & 1)
                            b = j - sj * ((c >> 1) & 1)
                            e = k - sk * ((c >> 2) & 1)
                            if a < 0 or a >= nx or b < 0 or b >= ny or e < 0 or e >= nz:
                                continue
                            t = best[(a * ny + b) * nz + e]
                            if t < 0 or t == best[idx]:
                                continue
                            dd, r = _closest_on_triangle(px, py, pz, tri, t, q)
                            if dd < d2[idx]:
                                d2[idx] = dd
                                best[idx] = t


@njit(cache=True)
def _descend(tri, faces, ring_ptr, ring, origin, h, n, band, d2, best):
    """Away from the band: move each node's closest triangle to a closer one sharing a
    vertex with it, until none is closer (a local search on the surface)."""
    q = np.empty(3)
    ny, nz = n[1], n[2]
    for idx in range(d2.shape[0]):
        if band[idx] or best[idx] < 0:
            continue
        px = origin[0] + (idx // (ny * nz)) * h
        py = origin[1] + ((idx // nz) % ny) * h
        pz = origin[2] + (idx % nz) * h
        moved = True
        while moved:
            moved = False
            t0 = best[idx]
            for c in range(3):
                v = faces[t0, c]
                for r in range(ring_ptr[v], ring_ptr[v + 1]):
                    t = ring[r]
                    if t == best[idx]:
                        continue
                    dd, reg = _closest_on_triangle(px, py, pz, tri, t, q)
                    if dd < d2[idx]:
                        d2[idx] = dd
                        best[idx] = t
                        moved = True


def _pseudo_normals(v, f):
    """Face normals, angle-weighted vertex pseudo-normals, edge pseudo-normals (sum of the
    two face normals) and each face's three edges (v_e, v_{e+1}) as unique-edge indices."""
    tri = v[f]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fn /= np.maximum(np.linalg.norm(fn, axis=1), 1e-300)[:, None]
    vn = np.zeros_like(v)
    for c in range(3):
        e1 = tri[:, (c + 1) % 3] - tri[:, c]
        e2 = tri[:, (c + 2) % 3] - tri[:, c]
        cosang = np.einsum("ij,ij->i", e1, e2) / np.maximum(
            np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
        np.add.at(vn, f[:, c], np.arccos(np.clip(cosang, -1.0, 1.0))[:, None] * fn)
    vn /= np.maximum(np.linalg.norm(vn, axis=1), 1e-300)[:, None]
    edges = np.sort(np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    _, inv = np.unique(edges, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    en = np.zeros((inv.max() + 1, 3))
    np.add.at(en, inv, np.repeat(fn, 3, axis=0))
    return fn, vn, en, inv.reshape(-1, 3).astype(np.int64)


def mesh_signed_distance_grid(vertices, faces, origin, spacing, n):
    """Signed distance of a closed, outward-wound triangle mesh at the nodes of the grid
    origin + spacing * (i, j, k), (n[0], n[1], n[2]); see the module docstring for the
    method and its accuracy."""
    from scipy import ndimage
    v = np.ascontiguousarray(vertices, np.float64)
    f = np.ascontiguousarray(faces, np.int64)
    tri = np.ascontiguousarray(v[f])
    origin = np.asarray(origin, np.float64)
    n = np.asarray(n, np.int64)
    h = float(spacing)
    total = int(np.prod(n))
    w = BAND * h
    d2 = np.full(total, np.inf)
    best = np.full(total, -1, np.int64)
    reg = np.zeros(total, np.int64)
    cp = np.zeros((total, 3))
    _band_pass(tri, origin, h, n, w, d2, best, reg, cp)
    fn, vn, en, fe = _pseudo_normals(v, f)
    sd = np.zeros(total)
    band = np.zeros(total, np.bool_)
    _band_sign(origin, h, n, d2, best, reg, cp, w * w, fn, vn, en, f, fe, sd, band)
    far = ~band
    if far.any():
        _sweep(tri, origin, h, n, band, d2, best, SWEEPS)
        order = np.argsort(f.reshape(-1), kind="stable")
        ring = (order // 3).astype(np.int64)            # faces around each vertex
        ring_ptr = np.concatenate([[0], np.cumsum(np.bincount(f.reshape(-1),
                                                              minlength=len(v)))]).astype(np.int64)
        _descend(tri, f, ring_ptr, ring, origin, h, n, band, d2, best)
        dist = np.sqrt(d2[far])
        # sign: a connected region of far nodes (all > w from the surface, w > spacing)
        # cannot cross the surface; it takes the sign of a band node next to it
        far3 = far.reshape(tuple(n))
        labels, nlab = ndimage.label(far3)
        sign_of = np.zeros(nlab + 1)
        sd3 = sd.reshape(tuple(n))
        band3 = band.reshape(tuple(n))
        for ax in range(3):
            for step in (1, -1):
                a = [slice(None)] * 3
                b = [slice(None)] * 3
                a[ax] = slice(0, -1) if step == 1 else slice(1, None)
                b[ax] = slice(1, None) if step == 1 else slice(0, -1)
                hit = far3[tuple(a)] & band3[tuple(b)]
                sign_of[labels[tuple(a)][hit]] = np.sign(sd3[tuple(b)][hit])
        lab = labels.reshape(-1)[far]
        if np.any(sign_of[lab] == 0):
            raise SceneError("level set of a mesh: a region of the grid far from the surface "
                             "touches no band node (the grid is too coarse for the mesh)")
        sd[far] = sign_of[lab] * dist
    return sd.reshape(tuple(n))


# --- surface nodes ----------------------------------------------------------------------

def _nodes_disk(r, ns):
    m = max(8, int(math.ceil(2 * math.pi * r / ns)))
    t = 2 * np.pi * np.arange(m) / m
    nrm = np.stack([np.cos(t), np.zeros(m), np.sin(t)], axis=1)
    return r * nrm, nrm, np.full(m, 2 * np.pi * r / m)


def _nodes_ellipse(a, c, ns):
    # arc length s(t) of (a cos t, c sin t) on a fine grid (Simpson on each piece), inverted
    fine = 1 << 14
    t = np.linspace(0.0, 2 * np.pi, fine + 1)
    speed = lambda u: np.hypot(a * np.sin(u), c * np.cos(u))  # noqa: E731
    piece = (speed(t[:-1]) + 4 * speed(0.5 * (t[:-1] + t[1:])) + speed(t[1:])) * (t[1] - t[0]) / 6
    s = np.concatenate([[0.0], np.cumsum(piece)])
    perimeter = s[-1]
    m = max(8, int(math.ceil(perimeter / ns)))
    m += m % 2                                 # even: both ends of the x axis are nodes
    target = perimeter * np.arange(m) / m
    j = np.clip(np.searchsorted(s, target, side="right") - 1, 0, fine - 1)
    tt = t[j] + (t[j + 1] - t[j]) * (target - s[j]) / (s[j + 1] - s[j])
    for _ in range(2):                         # Newton on s(t) = target (s' = speed)
        st = s[j] + (speed(t[j]) + 4 * speed(0.5 * (t[j] + tt)) + speed(tt)) * (tt - t[j]) / 6
        tt = tt - (st - target) / speed(tt)
    tt[0], tt[m // 2] = 0.0, np.pi             # by symmetry: the ends of the x axis
    if m % 4 == 0:
        tt[m // 4], tt[3 * m // 4] = 0.5 * np.pi, 1.5 * np.pi
    x, z = a * np.cos(tt), c * np.sin(tt)
    nrm = np.stack([x / a ** 2, np.zeros(m), z / c ** 2], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    return np.stack([x, np.zeros(m), z], axis=1), nrm, np.full(m, perimeter / m)


def _nodes_polygon(vert, ns):
    """vert (k, 2) counter-clockwise in (x, z)."""
    b = np.roll(vert, -1, axis=0)
    e = b - vert
    length = np.linalg.norm(e, axis=1)
    out_n = np.stack([e[:, 1], -e[:, 0]], axis=1) / length[:, None]   # CCW: outward right
    pts, nrm, wts = [], [], []
    for i in range(len(vert)):
        m = max(1, int(math.ceil(length[i] / ns)))
        piece = length[i] / m
        prev = (i - 1) % len(vert)
        corner = out_n[i] + out_n[prev]
        cn = np.linalg.norm(corner)
        corner = corner / cn if cn > 1e-12 else out_n[i]
        pts.append(vert[i][None])
        nrm.append(corner[None])
        wts.append([0.5 * (piece + length[prev] / max(1, int(math.ceil(length[prev] / ns))))])
        if m > 1:
            s = np.arange(1, m)[:, None] / m
            pts.append(vert[i] + s * e[i])
            nrm.append(np.repeat(out_n[i][None], m - 1, axis=0))
            wts.append(np.full(m - 1, piece))
    p2, n2 = np.concatenate(pts), np.concatenate(nrm)
    zeros = np.zeros(len(p2))
    return (np.stack([p2[:, 0], zeros, p2[:, 1]], axis=1),
            np.stack([n2[:, 0], zeros, n2[:, 1]], axis=1), np.concatenate(wts))


def _fibonacci(m):
    i = np.arange(m) + 0.5
    z = 1.0 - 2.0 * i / m
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    t = np.pi * (3.0 - math.sqrt(5.0)) * np.arange(m)
    return np.stack([r * np.cos(t), r * np.sin(t), z], axis=1)


def _lattice_count(area, ns):
    """Nodes of a triangular lattice of edge ns covering `area`."""
    return max(12, int(math.ceil(2.0 / math.sqrt(3.0) * area / ns ** 2)))


def _nodes_sphere(r, ns):
    m = _lattice_count(4 * np.pi * r * r, ns)
    u = _fibonacci(m)
    return r * u, u, np.full(m, 4 * np.pi * r * r / m)


def _nodes_ellipsoid(axes, ns):
    def mapped(m):
        u = _fibonacci(m)
        g = u / axes                                 # D^-1 u: the normal's direction
        jac = np.prod(axes) * np.linalg.norm(g, axis=1)  # area Jacobian of u -> D u
        return u * axes, g / np.linalg.norm(g, axis=1)[:, None], jac * 4 * np.pi / m
    area = mapped(1 << 15)[2].sum()
    return mapped(_lattice_count(area, ns))


def _nodes_mesh(v, f, ns):
    from trimesh import remesh
    vv, ff = remesh.subdivide_to_size(v, f, max_edge=MESH_EDGE * ns, max_iter=30)
    vv = np.asarray(vv, np.float64)
    ff = np.asarray(ff, np.int64)
    tri = vv[ff]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    w = np.zeros(len(vv))
    for c in range(3):
        np.add.at(w, ff[:, c], area / 3.0)
    used = w > 0
    _, vn, _, _ = _pseudo_normals(vv, ff)
    return vv[used], vn[used], w[used]


# --- building and caching ---------------------------------------------------------------

def _shape_key(shape):
    if isinstance(shape, (Disk, Sphere)):
        return (type(shape).__name__, float(shape.radius))
    if isinstance(shape, (Ellipse, Ellipsoid)):
        return (type(shape).__name__, tuple(float(a) for a in shape.axes))
    if isinstance(shape, Polygon):
        return ("Polygon", hashlib.sha1(np.ascontiguousarray(shape.vertices).tobytes()).hexdigest())
    if isinstance(shape, MeshGrain):
        hsh = hashlib.sha1(np.ascontiguousarray(shape.mesh.vertices, np.float64).tobytes())
        hsh.update(np.ascontiguousarray(shape.mesh.faces, np.int64).tobytes())
        return ("MeshGrain", hsh.hexdigest())
    raise SceneError(f"levelset_of: {type(shape).__name__} is not a grain shape from "
                     f"sphdem.bodies.shapes (Disk, Ellipse, Polygon, Sphere, Ellipsoid, "
                     f"MeshGrain, boulder())")


def _positive(name, value):
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise SceneError(f"levelset_of {name}={value}: must be a finite number > 0")
    return value


def _readonly(*arrays):
    for a in arrays:
        a.flags.writeable = False


def clear_cache():
    """Forget every cached LevelSet."""
    _CACHE.clear()


def levelset_of(shape, spacing=None, node_spacing=None, margin=None):
    """The LevelSet of a grain shape (cached, shared: do not modify its arrays).

    spacing: grid spacing, default min_width() / 30; node_spacing: largest distance between
    neighbouring surface nodes, default = spacing; margin: how far the grid reaches beyond
    the shape's bounds, default 3 * spacing. Everything is in the centre-of-mass body frame
    (body point = shape point - com)."""
    key0 = _shape_key(shape)
    h = _positive("spacing", spacing if spacing is not None else shape.min_width() / 30.0)
    ns = _positive("node_spacing", node_spacing if node_spacing is not None else h)
    mg = float(margin) if margin is not None else 3.0 * h
    if not np.isfinite(mg) or mg < 0:
        raise SceneError(f"levelset_of margin={margin}: must be a finite number >= 0")
    key = (key0, h, ns, mg)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    ls = _build(shape, h, ns, mg)
    _CACHE[key] = ls
    return ls


def _build(shape, h, ns, mg):
    dim = shape.dim
    cols = [0, 2] if dim == 2 else [0, 1, 2]
    volume, com_d, _ = shape.mass_properties(1.0)
    com = np.zeros(3)
    com[cols] = com_d
    lo, hi = shape.bounds()
    lo3, hi3 = np.zeros(3), np.zeros(3)
    lo3[cols], hi3[cols] = np.asarray(lo, float) - com_d, np.asarray(hi, float) - com_d
    origin = lo3 - mg
    n = np.ones(3, np.int64)
    n[cols] = np.ceil((hi3[cols] - lo3[cols] + 2 * mg) / h - 1e-9).astype(np.int64) + 1
    n = np.maximum(n, 1)
    n[cols] = np.maximum(n[cols], 2)
    if dim == 2:
        origin[1] = 0.0
    axes = [origin[a] + h * np.arange(n[a]) for a in range(3)]
    if isinstance(shape, MeshGrain):
        v = np.asarray(shape.mesh.vertices, np.float64) - com
        f = np.asarray(shape.mesh.faces, np.int64)
        phi = mesh_signed_distance_grid(v, f, origin, h, n)
        nodes, normals, weights = _nodes_mesh(v, f, ns)
        bounding = float(np.linalg.norm(v, axis=1).max())
    else:
        grid = np.stack(np.meshgrid(*[axes[a] for a in cols], indexing="ij"), axis=-1)
        phi = shape.signed_distance(grid.reshape(-1, dim) + com_d).reshape(tuple(n))
        if isinstance(shape, Disk):
            nodes, normals, weights = _nodes_disk(shape.radius, ns)
            bounding = shape.radius
        elif isinstance(shape, Sphere):
            nodes, normals, weights = _nodes_sphere(shape.radius, ns)
            bounding = shape.radius
        elif isinstance(shape, Ellipse):
            nodes, normals, weights = _nodes_ellipse(shape.axes[0], shape.axes[1], ns)
            bounding = float(shape.axes.max())
        elif isinstance(shape, Ellipsoid):
            nodes, normals, weights = _nodes_ellipsoid(shape.axes, ns)
            bounding = float(shape.axes.max())
        else:
            nodes, normals, weights = _nodes_polygon(shape.vertices, ns)
            nodes = nodes - com
            bounding = float(np.linalg.norm(shape.vertices - com_d, axis=1).max())
    equiv = (3.0 * volume / (4.0 * np.pi)) ** (1.0 / 3.0) if dim == 3 else math.sqrt(volume / np.pi)
    ls = LevelSet(dim=dim, origin=origin, spacing=h, shape=n,
                  phi=np.ascontiguousarray(phi, np.float64),
                  nodes=np.ascontiguousarray(nodes, np.float64),
                  node_normals=np.ascontiguousarray(normals, np.float64),
                  node_weights=np.ascontiguousarray(weights, np.float64),
                  bounding_radius=float(bounding), equivalent_radius=float(equiv),
                  com=com, node_spacing=ns, margin=mg, description=shape.describe())
    _readonly(ls.origin, ls.shape, ls.phi, ls.nodes, ls.node_normals, ls.node_weights, ls.com)
    return ls
