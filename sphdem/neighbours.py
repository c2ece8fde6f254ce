"""Cell-linked-list neighbour search (Monaghan & Lattanzio 1985; Dominguez et al. 2011).

Owns the fixed background grid over the domain, the counting sort that orders particles
by cell, the one stencil walk every pass shares (`stencil_runs`), the list of solid
particles that have fluid within reach, and the split of a pass's work between threads.

Memory layout. Fluid particles occupy indices [0, n_fluid) and solid particles (walls,
later grains) [n_fluid, n). Each block is sorted by cell on its own and has its own
`cell_start` table (absolute indices), so a fluid particle walks the fluid table and the
solid table, and a solid particle walks the fluid table only: a solid with no fluid in
reach costs a few table look-ups, and solids never meet solids. Solids whose body does
not move keep their order, so their block is sorted once.

The grid always has three axes (x, y, z); a 2D scene has a single cell along y, so one
loop nest serves both dimensions. Cells are `cutoff / SPLIT` wide (SPLIT = 2): the
stencil is (2 SPLIT + 1) cells per axis, which visits about 30 % fewer candidates than 3
cells of width `cutoff`. Cells are numbered with z fastest, so along z a stencil row is
one contiguous block of particles (a "run"), split in two only across a periodic seam.

`Stencil` (a namedtuple the compiled passes take whole):
  lo, cs: (3,) lower grid corner and cell size in x, y, z (y: 0 and 1 in 2D);
  ncell3: cells along x, y, z;
  nbr[ax, i, o], shift[ax, i, o]: neighbour cell coordinate (-1 none) of coordinate i at
      offset o - SPLIT along axis ax = 0 (x) or 1 (y), and its periodic image shift;
  zrun[i, r, 0:2], zshift[i, r], nzrun[i]: the runs (first, last z coordinate) around z
      coordinate i and their shift.
"""
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .geometry import SceneError

SPLIT = 2
MAX_RUNS = (2 * SPLIT + 1) ** 2 * 2   # x columns * y columns * (z runs <= 2)

Stencil = namedtuple("Stencil", "lo cs ncell3 nbr shift zrun zshift nzrun")


@dataclass
class Grid:
    lo: np.ndarray          # (dim,) lower corner
    hi: np.ndarray          # (dim,) upper corner
    cell_size: np.ndarray   # (dim,)
    ncell: np.ndarray       # (dim,) int64
    periodic: np.ndarray    # (dim,) bool
    stencil: Stencil

    @property
    def ncells(self):
        return int(np.prod(self.ncell))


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
        lo3 = np.array([lo[0], 0.0, lo[1]])
        cs3 = np.array([cell_size[0], 1.0, cell_size[1]])
    else:
        ncell3, per3, ext3 = ncell.copy(), periodic.copy(), extent.copy()
        lo3, cs3 = lo.copy(), cell_size.copy()
    nbr, shift = _axis_tables(ncell3, per3, ext3, 1 if dim == 2 else SPLIT)
    zrun, zshift, nzrun = _z_runs(int(ncell3[2]), bool(per3[2]), float(ext3[2]))
    return Grid(lo, hi, cell_size, ncell, periodic,
                Stencil(lo3, cs3, ncell3, nbr, shift, zrun, zshift, nzrun))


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


# -- the shared stencil walk -------------------------------------------------------------

@njit(cache=True, inline="always")
def cell_coords(x, y, z, st):
    """(cx, cy, cz) of a point, clamped into the grid (y ignored when ncell3[1] == 1)."""
    cx = int((x - st.lo[0]) / st.cs[0])
    cz = int((z - st.lo[2]) / st.cs[2])
    cy = int((y - st.lo[1]) / st.cs[1]) if st.ncell3[1] > 1 else 0
    cx = min(max(cx, 0), st.ncell3[0] - 1)
    cy = min(max(cy, 0), st.ncell3[1] - 1)
    cz = min(max(cz, 0), st.ncell3[2] - 1)
    return cx, cy, cz


@njit(cache=True, inline="always")
def stencil_runs(x, y, z, st, cell_lo, cell_hi, run_shift):
    """The stencil around point (x, y, z) as runs of consecutive cells: particles of run r
    are cell_start[cell_lo[r]] .. cell_start[cell_hi[r]] - 1 of either cell table, and
    their image nearest the point is at pos + run_shift[r] (x, y, z). Returns the count.
    The buffers hold MAX_RUNS entries; every pair loop, the mDBC pass, the probes and the
    activity test walk the stencil through this one function."""
    cx, cy, cz = cell_coords(x, y, z, st)
    width = st.nbr.shape[2]
    nr = 0
    for ox in range(width):
        nx = st.nbr[0, cx, ox]
        if nx < 0:
            continue
        sx = st.shift[0, cx, ox]
        for oy in range(width):
            ny = st.nbr[1, cy, oy]
            if ny < 0:
                continue
            sy = st.shift[1, cy, oy]
            base = (nx * st.ncell3[1] + ny) * st.ncell3[2]
            for r in range(st.nzrun[cz]):
                cell_lo[nr] = base + st.zrun[cz, r, 0]
                cell_hi[nr] = base + st.zrun[cz, r, 1] + 1
                run_shift[nr, 0] = sx
                run_shift[nr, 1] = sy
                run_shift[nr, 2] = st.zshift[cz, r]
                nr += 1
    return nr


@njit(cache=True, inline="always")
def run_buffers():
    return (np.empty(MAX_RUNS, np.int64), np.empty(MAX_RUNS, np.int64),
            np.empty((MAX_RUNS, 3)))


@njit(cache=True, inline="always")
def point_xyz(p, dim):
    """(x, y, z) of a row of a (N, dim) array (2D rows are x, z)."""
    if dim == 3:
        return p[0], p[1], p[2]
    return p[0], 0.0, p[1]


@njit(cache=True, inline="always")
def fluid_within(x, y, z, pos, st, fluid_start, reach2, cell_lo, cell_hi, run_shift,
                 divr, below):
    """Whether a fluid particle (any periodic image) lies closer than sqrt(reach2) to
    (x, y, z); with divr given (not None), only those with divr[j] < below count. The
    buffers are run_buffers()'s, reused by the caller."""
    dim = pos.shape[1]
    iz = dim - 1
    nr = stencil_runs(x, y, z, st, cell_lo, cell_hi, run_shift)
    for r in range(nr):
        for j in range(fluid_start[cell_lo[r]], fluid_start[cell_hi[r]]):
            if divr is not None and divr[j] >= below:
                continue
            dx = x - pos[j, 0] - run_shift[r, 0]
            dz = z - pos[j, iz] - run_shift[r, 2]
            dy = (y - pos[j, 1] - run_shift[r, 1]) if dim == 3 else 0.0
            if dx * dx + dy * dy + dz * dz < reach2:
                return True
    return False


# -- sorting -------------------------------------------------------------------------------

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
def bin_particles(pos, first, last, lo, cell_size, ncell, cell_of):
    for i in prange(first, last):
        cell_of[i] = point_cell(pos[i], lo, cell_size, ncell)


@njit(cache=True)
def counting_sort(cell_of, first, last, order, cell_start, fill):
    """Stable counting sort of particles [first, last) by cell: order[first + k] = old
    index of the k-th particle in cell order; cell_start (ncells + 1, absolute indices)
    brackets each cell's particles. `fill` is (ncells,) work space."""
    ncells = fill.size
    cell_start[:] = 0
    for i in range(first, last):
        cell_start[cell_of[i] + 1] += 1
    cell_start[0] = first
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    for c in range(ncells):
        fill[c] = cell_start[c]
    for i in range(first, last):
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


# -- periodic images of one coordinate ----------------------------------------------------

@njit(cache=True, inline="always")
def min_image(d, k, periodic, lo, hi):
    """The separation d along column k, as its nearest periodic image."""
    if periodic[k]:
        length = hi[k] - lo[k]
        if d > 0.5 * length:
            return d - length
        if d < -0.5 * length:
            return d + length
    return d


@njit(cache=True, inline="always")
def wrap_coordinate(x, k, periodic, lo, hi):
    """The coordinate x along column k, wrapped into [lo, hi) if that axis is periodic."""
    if periodic[k]:
        if x >= hi[k]:
            return x - (hi[k] - lo[k])
        if x < lo[k]:
            return x + (hi[k] - lo[k])
    return x


# -- which solids see fluid, and how to split a pass between threads ------------------------

def uniform_bounds(n, nchunks):
    return np.linspace(0, n, nchunks + 1).round().astype(np.int64)


def weighted_bounds(cumulative_work, nchunks):
    """Chunk boundaries over items whose running work total is `cumulative_work`, so that
    each chunk (one per thread) gets the same share of the measured work."""
    n = cumulative_work.size
    if n == 0 or cumulative_work[-1] <= 0:
        return uniform_bounds(n, nchunks)
    targets = cumulative_work[-1] * np.arange(1, nchunks) / nchunks
    inner = np.searchsorted(cumulative_work, targets, side="left") + 1
    return np.concatenate(([0], np.minimum(inner, n), [n])).astype(np.int64)


@njit(cache=True, parallel=True)
def mark_solids_near_fluid(pos, n_fluid, st, fluid_start, reach, bounds, near):
    """near[s] = 1 where solid particle n_fluid + s has a fluid particle (any periodic
    image) closer than `reach`; early exit at the first one found."""
    dim = pos.shape[1]
    reach2 = reach * reach
    for c in prange(bounds.size - 1):
        cell_lo, cell_hi, run_shift = run_buffers()
        for s in range(bounds[c], bounds[c + 1]):
            x, y, z = point_xyz(pos[n_fluid + s], dim)
            near[s] = 1 if fluid_within(x, y, z, pos, st, fluid_start, reach2, cell_lo,
                                        cell_hi, run_shift, None, 0.0) else 0


@njit(cache=True)
def compact_active(near, n_fluid, kind, mdbc_kind, active, active_mdbc):
    """Indices of the solids flagged in `near` (all, and those of kind `mdbc_kind`);
    returns their counts."""
    na = 0
    nm = 0
    for s in range(near.size):
        if near[s]:
            b = n_fluid + s
            active[na] = b
            na += 1
            if kind[b] == mdbc_kind:
                active_mdbc[nm] = b
                nm += 1
    return na, nm


# -- queries for probes and tests ---------------------------------------------------------

@njit(cache=True)
def pairs_within(pos, points, cutoff, st, cell_start):
    """All (point i, particle j) of one cell table closer than cutoff, periodic images
    included, and the image displacement points[i] - (pos[j] + shift). For tests and
    brute-force checks, not the hot path."""
    dim = pos.shape[1]
    iz = dim - 1
    cut2 = cutoff * cutoff
    cell_lo, cell_hi, run_shift = run_buffers()
    count = 0
    out = np.empty((0, 2), dtype=np.int64)
    disp = np.empty((0, dim))
    for sweep in range(2):
        if sweep == 1:
            out = np.empty((count, 2), dtype=np.int64)
            disp = np.empty((count, dim))
            count = 0
        for i in range(points.shape[0]):
            x, y, z = point_xyz(points[i], dim)
            nr = stencil_runs(x, y, z, st, cell_lo, cell_hi, run_shift)
            for r in range(nr):
                for j in range(cell_start[cell_lo[r]], cell_start[cell_hi[r]]):
                    dx = x - pos[j, 0] - run_shift[r, 0]
                    dz = z - pos[j, iz] - run_shift[r, 2]
                    dy = (y - pos[j, 1] - run_shift[r, 1]) if dim == 3 else 0.0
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

