"""Cell-linked-list neighbour search (Monaghan & Lattanzio 1985; Dominguez et al. 2011).

Owns the fixed background grid over the domain, the binning of particles into cells, the
counting sort that reorders every per-particle array by cell (so pair loops read memory
nearly sequentially) and the stencil tables the pair loops walk.

The grid always has three axes (x, y, z); a 2D scene has a single cell along y, so one
loop nest serves both dimensions. Cells are `cutoff / SPLIT` wide (SPLIT = 2): the
stencil is (2 SPLIT + 1) cells per axis, which visits about 30 % fewer candidates than 3
cells of width `cutoff`. Cells are numbered with z fastest, so along z a stencil row is
one contiguous block of particles (a "run"), split in two only across a periodic seam.

Stencil tables (built once per run):
  nbr[ax, i, o], shift[ax, i, o]: neighbour cell coordinate (-1 none) of coordinate i at
      offset o - SPLIT along axis ax = 0 (x) or 1 (y), and its periodic image shift;
  zrun[i, r, 0:2], zshift[i, r], nzrun[i]: the runs (first, last z coordinate) around z
      coordinate i and their shift.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .geometry import SceneError

SPLIT = 2


@dataclass
class Grid:
    lo: np.ndarray          # (dim,) lower corner
    hi: np.ndarray          # (dim,) upper corner
    cell_size: np.ndarray   # (dim,)
    ncell: np.ndarray       # (dim,) int64
    periodic: np.ndarray    # (dim,) bool
    ncell3: np.ndarray      # (3,) cells along x, y, z (1 along y in 2D)
    nbr: np.ndarray         # (2, maxn, 2 SPLIT + 1) int64
    shift: np.ndarray       # (2, maxn, 2 SPLIT + 1) float64
    zrun: np.ndarray        # (nz, 2, 2) int64
    zshift: np.ndarray      # (nz, 2) float64
    nzrun: np.ndarray       # (nz,) int64

    @property
    def ncells(self):
        return int(np.prod(self.ncell))

    @property
    def tables(self):
        """The arrays a pair loop needs, in the order the passes take them."""
        return (self.ncell3, self.nbr, self.shift, self.zrun, self.zshift, self.nzrun)


def make_grid(lo, hi, cutoff, periodic):
    """Grid over [lo, hi] with cells >= cutoff / SPLIT. Periodic axes get an integer
    number of cells spanning [lo, hi) exactly, at least 2 SPLIT + 1 of them so that no
    image is visited twice."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    periodic = np.asarray(periodic, dtype=np.bool_)
    dim = lo.size
    extent = hi - lo
    ncell = np.maximum(np.floor(extent * SPLIT / cutoff).astype(np.int64), 1)
    for k in range(dim):
        if periodic[k] and ncell[k] < 2 * SPLIT + 1:
            raise SceneError(
                f"periodic length along axis {k} is {extent[k]:.4g}, shorter than "
                f"{(2 * SPLIT + 1) / SPLIT:g} x the kernel support ({cutoff:.4g}); "
                f"lengthen the periodic domain or refine dp")
    cell_size = extent / ncell
    if dim == 2:
        ncell3 = np.array([ncell[0], 1, ncell[1]], dtype=np.int64)
        per3 = np.array([periodic[0], False, periodic[1]])
        ext3 = np.array([extent[0], 0.0, extent[1]])
    else:
        ncell3, per3, ext3 = ncell.copy(), periodic.copy(), extent.copy()
    nbr, shift = _axis_tables(ncell3, per3, ext3, 1 if dim == 2 else SPLIT)
    zrun, zshift, nzrun = _z_runs(int(ncell3[2]), bool(per3[2]), float(ext3[2]))
    return Grid(lo, hi, cell_size, ncell, periodic, ncell3, nbr, shift, zrun, zshift, nzrun)


def _axis_tables(ncell3, per3, ext3, ysplit):
    maxn = int(max(ncell3[0], ncell3[1]))
    width = 2 * SPLIT + 1
    nbr = np.full((2, maxn, width), -1, dtype=np.int64)
    shift = np.zeros((2, maxn, width))
    for ax in range(2):
        n = int(ncell3[ax])
        s = SPLIT if ax == 0 else ysplit
        for i in range(n):
            for o in range(-SPLIT, SPLIT + 1):
                if ax == 1 and ysplit == 1:   # 2D: the single y cell is its own neighbour
                    if o == 0:
                        nbr[ax, i, o + SPLIT] = i
                    continue
                if abs(o) > s:
                    continue
                q = i + o
                if 0 <= q < n:
                    nbr[ax, i, o + SPLIT] = q
                elif per3[ax]:
                    nbr[ax, i, o + SPLIT] = q % n
                    # a neighbour across the low seam holds particles near hi: shift down
                    shift[ax, i, o + SPLIT] = -ext3[ax] if q < 0 else ext3[ax]
    return nbr, shift


def _z_runs(nz, periodic, extent):
    zrun = np.zeros((nz, 2, 2), dtype=np.int64)
    zshift = np.zeros((nz, 2))
    nzrun = np.zeros(nz, dtype=np.int64)
    for i in range(nz):
        a, b = i - SPLIT, i + SPLIT
        runs = []
        if periodic:
            if a < 0:
                runs.append((a + nz, nz - 1, -extent))
                a = 0
            if b >= nz:
                runs.append((0, b - nz, extent))
                b = nz - 1
        else:
            a, b = max(a, 0), min(b, nz - 1)
        runs.append((a, b, 0.0))
        for r, (f, l, s) in enumerate(runs):
            zrun[i, r] = (f, l)
            zshift[i, r] = s
        nzrun[i] = len(runs)
    return zrun, zshift, nzrun


@njit(cache=True, inline="always")
def cell_coords(x, y, z, lo_x, lo_y, lo_z, cs_x, cs_y, cs_z, ncell3):
    """(cx, cy, cz) of a point, clamped into the grid (y ignored when ncell3[1] == 1)."""
    cx = int((x - lo_x) / cs_x)
    cz = int((z - lo_z) / cs_z)
    cy = int((y - lo_y) / cs_y) if ncell3[1] > 1 else 0
    cx = min(max(cx, 0), ncell3[0] - 1)
    cy = min(max(cy, 0), ncell3[1] - 1)
    cz = min(max(cz, 0), ncell3[2] - 1)
    return cx, cy, cz


@njit(cache=True, inline="always")
def point_cell(p, lo, cell_size, ncell):
    """Linear cell index of point p (clamped into the grid), z fastest."""
    dim = lo.size
    c = 0
    for k in range(dim):
        ck = int((p[k] - lo[k]) / cell_size[k])
        if ck < 0:
            ck = 0
        elif ck >= ncell[k]:
            ck = ncell[k] - 1
        c = c * ncell[k] + ck
    return c


@njit(cache=True, parallel=True)
def bin_particles(pos, lo, cell_size, ncell, cell_of):
    for i in prange(pos.shape[0]):
        cell_of[i] = point_cell(pos[i], lo, cell_size, ncell)


@njit(cache=True)
def counting_sort(cell_of, ncells, order, cell_start):
    """Stable counting sort: order[new] = old index; cell_start has ncells + 1 entries."""
    cell_start[:] = 0
    n = cell_of.size
    for i in range(n):
        cell_start[cell_of[i] + 1] += 1
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1


@njit(cache=True, parallel=True)
def gather_1d(src, order, dst):
    for i in prange(order.size):
        dst[i] = src[order[i]]


@njit(cache=True, parallel=True)
def gather_2d(src, order, dst):
    m = src.shape[1]
    for i in prange(order.size):
        j = order[i]
        for k in range(m):
            dst[i, k] = src[j, k]


def reorder(arrays, order, buffers):
    """Permute each array of the dict `arrays` by `order` into the same-shaped `buffers`;
    returns (new arrays, old arrays to serve as the next buffers)."""
    out = {}
    spare = {}
    for name, a in arrays.items():
        b = buffers[name]
        if a.ndim == 1:
            gather_1d(a, order, b)
        else:
            gather_2d(a, order, b)
        out[name] = b
        spare[name] = a
    return out, spare


@njit(cache=True)
def pairs_within(pos, points, cutoff, lo, cell_size, cell_start,
                 ncell3, nbr, shift, zrun, zshift, nzrun):
    """All (point i, particle j) closer than cutoff, periodic images included, and the
    image displacement points[i] - (pos[j] + shift). For tests and probes, not the hot
    path; the pair passes walk the same stencil inline."""
    dim = pos.shape[1]
    iz = dim - 1
    cut2 = cutoff * cutoff
    count = 0
    out = np.empty((0, 2), dtype=np.int64)
    disp = np.empty((0, dim))
    for sweep in range(2):
        if sweep == 1:
            out = np.empty((count, 2), dtype=np.int64)
            disp = np.empty((count, dim))
            count = 0
        for i in range(points.shape[0]):
            px = points[i, 0]
            pz = points[i, iz]
            py = points[i, 1] if dim == 3 else 0.0
            cx, cy, cz = cell_coords(px, py, pz, lo[0], lo[1] if dim == 3 else 0.0, lo[iz],
                                     cell_size[0], cell_size[1] if dim == 3 else 1.0,
                                     cell_size[iz], ncell3)
            for ox in range(nbr.shape[2]):
                nx = nbr[0, cx, ox]
                if nx < 0:
                    continue
                for oy in range(nbr.shape[2]):
                    ny = nbr[1, cy, oy]
                    if ny < 0:
                        continue
                    base = (nx * ncell3[1] + ny) * ncell3[2]
                    for r in range(nzrun[cz]):
                        b0 = cell_start[base + zrun[cz, r, 0]]
                        b1 = cell_start[base + zrun[cz, r, 1] + 1]
                        for j in range(b0, b1):
                            dx = px - pos[j, 0] - shift[0, cx, ox]
                            dz = pz - pos[j, iz] - zshift[cz, r]
                            dy = (py - pos[j, 1] - shift[1, cy, oy]) if dim == 3 else 0.0
                            if dx * dx + dy * dy + dz * dz < cut2:
                                if sweep == 1:
                                    out[count, 0] = i
                                    out[count, 1] = j
                                    disp[count, 0] = dx
                                    disp[count, iz] = dz
                                    if dim == 3:
                                        disp[count, 1] = dy
                                count += 1
    return out, disp
