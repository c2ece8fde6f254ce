"""Mesh walls as contact surfaces: the exact signed distance from a point to a closed
triangle mesh, for the DEM contacts of contact.py (3D scenes).

A lab grid of the mesh's distance would be too coarse for real stiffness (overlaps are
micrometres), so the distance is exact: the closest point on each triangle near the query
(Ericson 2005, Real-Time Collision Detection, section 5.1.5), the triangles found through
a uniform grid of cells in which every triangle is listed in each cell its bounding box
touches. The sign comes from the angle-weighted pseudo-normal of the closest feature
(face, edge or vertex; Baerentzen & Aanaes 2005, IEEE TVCG 11:243), which is exact for a
closed, consistently wound mesh even at edges and corners: positive outside the solid
(the open side), negative inside.

`mesh_wall_arrays(meshes, cell)` builds the flat arrays once per scene; `mesh_distance`
is the numba query. Neither knows about grains or contact laws.
"""
import math

import numpy as np
from numba import njit

BIG = 1e30
MAX_CELLS = 2_000_000


def _pseudo_normals(mesh):
    """(T, 21): per triangle its face normal, the pseudo-normals of its edges AB, BC, CA
    (the sum of the two faces' normals) and of its vertices A, B, C (the incident faces'
    normals weighted by their angle at the vertex), all unit."""
    faces = mesh.faces
    v = mesh.vertices[faces]                          # (T, 3, 3)
    fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    # edges: (AB, BC, CA) of each face, matched to the unique edges
    edges = np.sort(np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1),
                    axis=2).reshape(-1, 2)
    _, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    edge_sum = np.zeros((inverse.max() + 1, 3))
    np.add.at(edge_sum, inverse, np.repeat(fn, 3, axis=0))
    en = edge_sum[inverse].reshape(-1, 3, 3)
    # vertices: angle-weighted
    vert_sum = np.zeros((len(mesh.vertices), 3))
    for k in range(3):
        a, b, c = v[:, k], v[:, (k + 1) % 3], v[:, (k + 2) % 3]
        e1, e2 = b - a, c - a
        cos = (e1 * e2).sum(1) / (np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1))
        np.add.at(vert_sum, faces[:, k], np.arccos(np.clip(cos, -1.0, 1.0))[:, None] * fn)
    vn = vert_sum[faces]
    unit = lambda x: x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-300)
    return np.ascontiguousarray(np.concatenate(
        [fn, unit(en).reshape(-1, 9), unit(vn).reshape(-1, 9)], axis=1))


def mesh_wall_arrays(meshes, cell):
    """Flat arrays of the closed meshes `meshes` (trimesh.Trimesh, outward wound) for
    mesh_distance: triangles (T, 9), pseudo-normals (T, 21), the mesh of each triangle,
    and the cell grid (origin, cell size, cells per axis, CSR start and items). `cell` is
    a hint (the query radius, e.g. the largest grain's); the grid keeps at most
    MAX_CELLS cells."""
    if not meshes:
        return (np.zeros((0, 9)), np.zeros((0, 21)), np.zeros(0, np.int64), np.zeros(3),
                1.0, np.ones(3, np.int64), np.zeros(2, np.int64), np.zeros(0, np.int64))
    tris, normals, owner = [], [], []
    for k, mesh in enumerate(meshes):
        if mesh.volume < 0:                 # wound inward: flip so normals point out
            mesh = mesh.copy()
            mesh.invert()
        tris.append(mesh.vertices[mesh.faces].reshape(-1, 9))
        normals.append(_pseudo_normals(mesh))
        owner.append(np.full(len(mesh.faces), k, np.int64))
    tri = np.ascontiguousarray(np.concatenate(tris))
    pn = np.concatenate(normals)
    tri_mesh = np.concatenate(owner)
    pts = tri.reshape(-1, 3, 3)
    tlo, thi = pts.min(axis=1), pts.max(axis=1)
    lo, hi = tlo.min(axis=0) - 1e-9, thi.max(axis=0) + 1e-9
    size = max(float(cell), 1e-12)
    while np.prod(np.ceil((hi - lo) / size)) > MAX_CELLS:
        size *= 1.5
    n = np.maximum(np.ceil((hi - lo) / size), 1).astype(np.int64)
    c0 = np.clip(np.floor((tlo - lo) / size).astype(np.int64), 0, n - 1)
    c1 = np.clip(np.floor((thi - lo) / size).astype(np.int64), 0, n - 1)
    cells, items = [], []
    for t in range(len(tri)):
        ix, iy, iz = (np.arange(c0[t, d], c1[t, d] + 1) for d in range(3))
        flat = ((ix[:, None, None] * n[1] + iy[None, :, None]) * n[2] + iz[None, None, :]).ravel()
        cells.append(flat)
        items.append(np.full(flat.size, t, np.int64))
    cells, items = np.concatenate(cells), np.concatenate(items)
    order = np.argsort(cells, kind="stable")
    start = np.zeros(int(np.prod(n)) + 1, np.int64)
    np.add.at(start, cells + 1, 1)
    return (tri, pn, tri_mesh, lo, size, n, np.cumsum(start), items[order])


@njit(cache=True, inline="always")
def _closest_on_triangle(p, t, q):
    """Closest point q on triangle t (9: A, B, C) to p; returns the feature: 0 face,
    1 / 2 / 3 edge AB / BC / CA, 4 / 5 / 6 vertex A / B / C (Ericson 2005, 5.1.5)."""
    ab0, ab1, ab2 = t[3] - t[0], t[4] - t[1], t[5] - t[2]
    ac0, ac1, ac2 = t[6] - t[0], t[7] - t[1], t[8] - t[2]
    ap0, ap1, ap2 = p[0] - t[0], p[1] - t[1], p[2] - t[2]
    d1 = ab0 * ap0 + ab1 * ap1 + ab2 * ap2
    d2 = ac0 * ap0 + ac1 * ap1 + ac2 * ap2
    if d1 <= 0.0 and d2 <= 0.0:
        q[0], q[1], q[2] = t[0], t[1], t[2]
        return 4
    bp0, bp1, bp2 = p[0] - t[3], p[1] - t[4], p[2] - t[5]
    d3 = ab0 * bp0 + ab1 * bp1 + ab2 * bp2
    d4 = ac0 * bp0 + ac1 * bp1 + ac2 * bp2
    if d3 >= 0.0 and d4 <= d3:
        q[0], q[1], q[2] = t[3], t[4], t[5]
        return 5
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        q[0], q[1], q[2] = t[0] + v * ab0, t[1] + v * ab1, t[2] + v * ab2
        return 1
    cp0, cp1, cp2 = p[0] - t[6], p[1] - t[7], p[2] - t[8]
    d5 = ab0 * cp0 + ab1 * cp1 + ab2 * cp2
    d6 = ac0 * cp0 + ac1 * cp1 + ac2 * cp2
    if d6 >= 0.0 and d5 <= d6:
        q[0], q[1], q[2] = t[6], t[7], t[8]
        return 6
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        q[0], q[1], q[2] = t[0] + w * ac0, t[1] + w * ac1, t[2] + w * ac2
        return 3
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        q[0] = t[3] + w * (t[6] - t[3])
        q[1] = t[4] + w * (t[7] - t[4])
        q[2] = t[5] + w * (t[8] - t[5])
        return 2
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    q[0] = t[0] + ab0 * v + ac0 * w
    q[1] = t[1] + ab1 * v + ac1 * w
    q[2] = t[2] + ab2 * v + ac2 * w
    return 0


@njit(cache=True)
def mesh_distance(mesh_id, p, reach, grad, tri, pn, tri_mesh, glo, gcell, gn, cstart, citems):
    """Signed distance from p to mesh `mesh_id` (positive outside) and its outward unit
    gradient in grad, over the triangles listed in the cells within `reach` of p; BIG
    when none is there (p is farther than reach from the surface, or off the grid)."""
    lo = np.empty(3, np.int64)
    hi = np.empty(3, np.int64)
    for d in range(3):
        a = int(math.floor((p[d] - reach - glo[d]) / gcell))
        b = int(math.floor((p[d] + reach - glo[d]) / gcell))
        if b < 0 or a >= gn[d]:
            return BIG
        lo[d] = max(a, 0)
        hi[d] = min(b, gn[d] - 1)
    q = np.empty(3)
    best2, best_t, best_f = BIG, -1, 0
    bq0 = bq1 = bq2 = 0.0
    for ix in range(lo[0], hi[0] + 1):
        for iy in range(lo[1], hi[1] + 1):
            for iz in range(lo[2], hi[2] + 1):
                c = (ix * gn[1] + iy) * gn[2] + iz
                for k in range(cstart[c], cstart[c + 1]):
                    t = citems[k]
                    if tri_mesh[t] != mesh_id:
                        continue
                    f = _closest_on_triangle(p, tri[t], q)
                    r2 = (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2
                    if r2 < best2:
                        best2, best_t, best_f = r2, t, f
                        bq0, bq1, bq2 = q[0], q[1], q[2]
    if best_t < 0:
        return BIG
    # the feature's pseudo-normal: face 0:3, edges 3:12, vertices 12:21
    o = 0 if best_f == 0 else (3 * best_f if best_f <= 3 else 12 + 3 * (best_f - 4))
    nrm = pn[best_t]
    e0, e1, e2 = p[0] - bq0, p[1] - bq1, p[2] - bq2
    side = e0 * nrm[o] + e1 * nrm[o + 1] + e2 * nrm[o + 2]
    sign = 1.0 if side >= 0.0 else -1.0
    r = math.sqrt(best2)
    if r > 1e-14:
        grad[0], grad[1], grad[2] = sign * e0 / r, sign * e1 / r, sign * e2 / r
    else:
        grad[0], grad[1], grad[2] = nrm[o], nrm[o + 1], nrm[o + 2]
    return sign * r
