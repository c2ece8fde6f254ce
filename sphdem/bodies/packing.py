"""Polydisperse grain packings without overlap: seeded, reproducible initial beds of grains.

This module owns the placement of grain *centres and radii* in a region before a run (a
debris-flow bed, a grain-laden column); it knows nothing of grain shapes, masses or the
fluid. Grains are counted as disks in 2D (scenes in the x-z plane) and as spheres in 3D:

    pack(region, sizes, fraction, dim, seed=0, gap=0.0, max_grains=200_000) -> Packing

* `fraction` is the solid fraction of the region: in 2D the AREA fraction, sum(pi r^2) /
  area(region); in 3D the VOLUME fraction, sum(4/3 pi r^3) / volume(region).
* `gap` is the minimum surface-to-surface clearance, between any two grains and between a
  grain and the region boundary: |c_i - c_j| >= r_i + r_j + gap and
  signed_distance(c_i) <= -(r_i + gap) (e.g. one particle spacing, so SPH fluid fits).
* The size distributions: `Uniform` and `LogNormal` give the distribution of diameters BY
  NUMBER (the placed grains are a sample of it); `SieveTable` gives sieve classes BY MASS
  (volume in 3D, area in 2D, i.e. constant density), with diameters uniform by number
  within a class: the grain count of each class is chosen so that its share of the target
  solid measure matches its mass fraction.

Algorithm
---------
1. Region. `region.bind(dim)`. Its measure (area in 2D, volume in 3D) is exact for a `Box`
   (product of extents), a `Sphere` (a disk in 2D), a `Cylinder` and a closed `Mesh`
   (trimesh's volume); for any other shape (e.g. a `Plane`) it is Monte Carlo with the
   seeded generator, 200 000 points in its bounds (relative error about 0.2 % for a region
   filling half its bounds). Every region is cut to its `bounds()`. A `Box` is tested
   exactly in the compiled kernels; any other shape is sampled once on a grid of upper
   bounds of its signed distance sd (1-Lipschitz): exact values on a coarse grid, and on a
   finer one (spacing h, d_min / 2 where the budget allows: 2M evaluations, 100k for a
   `Mesh`, whose distance queries are slow) exact values only in the band near the surface
   where they matter, elsewhere min_c sd(c) + |q - c| over the coarse corners c. A point p
   is taken as inside for a grain of radius r only if min over the corners c of its grid
   cell of value(c) + |p - c| <= -(r + gap), an upper bound of sd(p): the test is
   conservative, and near a curved or oblique wall grains may keep up to about
   h sqrt(dim) / 2 more clearance than `gap`.
2. Sizes. Diameters are drawn from `sizes` with `np.random.default_rng(seed)` until their
   total measure reaches fraction * measure(region) (the count whose total is nearest the
   target is kept), then sorted largest first.
3. Random Sequential Addition (RSA; Widom 1966, J. Chem. Phys. 44, 3888; Feder 1980,
   J. Theor. Biol. 87, 237), largest grains first: each grain tries up to `_TRIES` uniform
   random positions in the region and takes the first one where it overlaps no placed
   grain. Overlaps are found with a uniform cell grid in which every grain is registered in
   all the cells its bounding box (radius + gap/2) touches, so a candidate looks only at
   the grains listed in the cells its own box touches (no O(N^2) search; the cell size is
   chosen from the size distribution).
4. Collective rearrangement, when RSA could not place every grain (dense targets): the
   grains RSA missed are put at their least-overlapping trial position, then Gauss-Seidel
   sweeps push every overlapping pair apart along the line of centres, by the whole
   overlap plus `_SEP` (0.1 %) of the contact distance (the slack speeds convergence up),
   shared in inverse proportion to the grains' measures (r^dim), and project grains back
   into the region, until a sweep finds no overlap at all (the "collective rearrangement"
   of Jodrey & Tory 1985, Phys. Rev. A 32, 2347, in the overlap-removal form of He, Ekere &
   Cai 1999, Phys. Rev. E 60, 7098). If the total overlap stops falling (no 1 % gain over
   `_STALL` sweeps) or `_MAX_SWEEPS` pass, the target is refused; to say how far it got,
   the most overlapped grains are dropped (2 %, then 4 %, 8 %, ... of the solid) and the
   rest relaxed again until valid, and the denser of that and the RSA packing is reported.
5. Verification, independent of the kernels: all pairs closer than r_i + r_j + gap are
   searched with scipy's cKDTree (per size class), and every centre's signed distance is
   evaluated with the shape itself. A packing with an overlap is never returned.

Reachable fractions, measured (Box regions, gap 0, seed 0; 500-2000 grains unless said):
2D monodisperse 0.82 (0.85 refused); 2D polydisperse, Uniform with d_max/d_min = 2.5 or
LogNormal sigma 0.5 over a factor 10, 0.80 (0.82-0.84 refused; with 13k grains 0.70 in
2 s, 0.80 refused when the sweep limit is hit at 0.799); 3D monodisperse 0.58 (0.60
refused); 3D polydisperse (d_max/d_min = 2) 0.55 (0.60 refused). Random addition alone
stops near 0.52 (2D mono), 0.32 (3D mono), 0.45 (3D poly), 0.69-0.76 (2D poly, given many
grains); the rearrangement does the rest. A gap makes every grain take the room of one
gap/2 larger in radius. On refusal `PackingError.reached` is the densest valid packing
this run found (a lower bound of what is possible, usually within a few per cent).
Timing (2-core machine, numba kernels cached): 10k-16k grains, 2D to 0.7 in under 2 s,
3D to 0.5 in 3 s and to 0.55 in 8 s; the first call compiles the kernels (about 5 s,
cached on disk afterwards).

Determinism: everything random comes from `np.random.default_rng(seed)` (the compiled
kernels use a splitmix64 stream seeded from it), the sweeps are sequential, so the same
arguments and seed give identical arrays. The grains of a Packing are ordered largest
first; `centres` are lab 3-vectors (x, y, z) with y = 0 in 2D.
"""
import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.special import ndtr, ndtri

from ..geometry import Box, Cylinder, Mesh, Sphere

_TRIES = 1000            # RSA trial positions per grain
_MAX_SWEEPS = 3000       # relaxation sweeps at most
_STALL = 300             # sweeps without a 1 % fall of the total overlap: refuse
_MC_POINTS = 200_000     # Monte Carlo points for the measure of a non-box region
_SDF_POINTS = 2_000_000  # signed-distance grid points at most (analytic shapes)
_SDF_POINTS_MESH = 100_000
_SEP = 1e-3              # relaxation pushes pairs to (1 + _SEP)(r_i + r_j + gap)


class PackingError(ValueError):
    """The target fraction could not be reached; the message says how far it got and what
    to change. `.reached` is the highest solid fraction reached without overlap and
    `.placed` the Packing reaching it (or None)."""

    def __init__(self, message, reached=None, placed=None):
        super().__init__(message)
        self.reached = reached
        self.placed = placed


# --------------------------------------------------------------------------- distributions

def _diameter(owner, name, value):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}: {name}={value!r} must be a number (a diameter in "
                         f"metres)") from None
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{owner}: {name}={value} must be a finite diameter > 0 (in "
                         f"metres); give a positive {name}")
    return value


def _ordered(owner, d_min, d_max, lo="d_min", hi="d_max"):
    if d_min > d_max:
        raise ValueError(f"{owner}: {lo}={d_min} exceeds {hi}={d_max}; give {lo} <= {hi} "
                         f"(equal for one size)")


def _moment(a, b, k):
    """E[d^k] for d uniform in [a, b]."""
    if b - a <= 1e-15 * b:
        return a ** k
    return (b ** (k + 1) - a ** (k + 1)) / ((k + 1) * (b - a))


def _grain_measure(d, dim):
    r = 0.5 * np.asarray(d, float)
    return np.pi * r ** 2 if dim == 2 else 4.0 / 3.0 * np.pi * r ** 3


def _draw_to(sample, rng, target, dim, max_grains, what):
    """Draw diameters with `sample(rng, n)` until their total measure reaches `target`;
    keep the count whose total is nearest it."""
    parts, total, n, chunk = [], 0.0, 0, 256
    while total < target:
        if n > max_grains:
            raise PackingError(
                f"pack: {what} needs more than max_grains={max_grains} grains to reach the "
                f"target; raise max_grains, use larger grains or a smaller region/fraction")
        d = sample(rng, chunk)
        parts.append(d)
        total += float(_grain_measure(d, dim).sum())
        n += chunk
        chunk = min(2 * chunk, 65536)
    d = np.concatenate(parts)
    cum = np.cumsum(_grain_measure(d, dim))
    k = int(np.searchsorted(cum, target))             # cum[k] >= target
    if k > 0 and target - cum[k - 1] < cum[k] - target:
        k -= 1
    d = d[:k + 1] if cum[k] > 0 and (k > 0 or cum[0] <= 2 * target) else d[:0]
    if d.size > max_grains:
        raise PackingError(
            f"pack: {what} needs {d.size} grains > max_grains={max_grains}; raise "
            f"max_grains, use larger grains or a smaller region/fraction")
    return d


class Uniform:
    """Diameters uniform in [d_min, d_max] BY NUMBER (d_min == d_max: one size)."""

    def __init__(self, d_min, d_max):
        self.d_min = _diameter("Uniform", "d_min", d_min)
        self.d_max = _diameter("Uniform", "d_max", d_max)
        _ordered("Uniform", self.d_min, self.d_max)

    def sample(self, rng, n, dim=3):
        """n diameters (by number; `dim` is unused)."""
        return self.d_min + (self.d_max - self.d_min) * rng.random(int(n))

    def _draw(self, rng, target, dim, max_grains):
        return _draw_to(self.sample, rng, target, dim, max_grains, repr(self))

    def __repr__(self):
        return f"Uniform(d_min={self.d_min}, d_max={self.d_max})"


class LogNormal:
    """ln(d) normal with median `median` and standard deviation `sigma` (of ln d),
    truncated to [d_min, d_max]; BY NUMBER. Sampled by the inverse CDF."""

    def __init__(self, median, sigma, d_min, d_max):
        self.median = _diameter("LogNormal", "median", median)
        try:
            sigma = float(sigma)
        except (TypeError, ValueError):
            raise ValueError(f"LogNormal: sigma={sigma!r} must be a number (the standard "
                             f"deviation of ln d)") from None
        if not np.isfinite(sigma) or sigma <= 0:
            raise ValueError(f"LogNormal: sigma={sigma} must be > 0 (the standard deviation "
                             f"of ln d, e.g. 0.5); for one size use Uniform(d, d)")
        self.sigma = sigma
        self.d_min = _diameter("LogNormal", "d_min", d_min)
        self.d_max = _diameter("LogNormal", "d_max", d_max)
        _ordered("LogNormal", self.d_min, self.d_max)
        a = (math.log(self.d_min) - math.log(self.median)) / sigma
        b = (math.log(self.d_max) - math.log(self.median)) / sigma
        self._flip = a > 0                      # sample the mirror image: keeps precision
        if self._flip:
            a, b = -b, -a
        self._pa, self._pb = float(ndtr(a)), float(ndtr(b))
        if self.d_min < self.d_max and not self._pb - self._pa > 1e-12:
            raise ValueError(f"LogNormal: [d_min, d_max] = [{self.d_min}, {self.d_max}] "
                             f"holds almost none of the distribution (median {self.median}, "
                             f"sigma {sigma}); move the median into the interval or widen it")

    def sample(self, rng, n, dim=3):
        """n diameters (by number; `dim` is unused)."""
        u = rng.random(int(n))
        if self.d_min == self.d_max:
            return np.full(int(n), self.d_min)
        z = ndtri(self._pa + (self._pb - self._pa) * u)
        if self._flip:
            z = -z
        d = self.median * np.exp(self.sigma * z)
        return np.clip(d, self.d_min, self.d_max)

    def _draw(self, rng, target, dim, max_grains):
        return _draw_to(self.sample, rng, target, dim, max_grains, repr(self))

    def __repr__(self):
        return (f"LogNormal(median={self.median}, sigma={self.sigma}, d_min={self.d_min}, "
                f"d_max={self.d_max})")


class SieveTable:
    """Sieve classes: rows (d_lo, d_hi, mass_fraction). The fractions are BY MASS (grain
    volume in 3D, area in 2D: constant density) and sum to 1; within a class diameters are
    uniform by number in [d_lo, d_hi]."""

    def __init__(self, rows):
        try:
            rows = [tuple(row) for row in rows]
        except TypeError:
            raise ValueError("SieveTable: rows must be a list of (d_lo, d_hi, mass_fraction) "
                             "triples") from None
        if not rows:
            raise ValueError("SieveTable: rows is empty; give at least one (d_lo, d_hi, "
                             "mass_fraction) row")
        lo, hi, f = [], [], []
        for k, row in enumerate(rows):
            if len(row) != 3:
                raise ValueError(f"SieveTable: rows[{k}]={row!r} must be a triple (d_lo, "
                                 f"d_hi, mass_fraction)")
            a = _diameter("SieveTable", f"rows[{k}] d_lo", row[0])
            b = _diameter("SieveTable", f"rows[{k}] d_hi", row[1])
            _ordered("SieveTable", a, b, f"rows[{k}] d_lo", f"rows[{k}] d_hi")
            try:
                w = float(row[2])
            except (TypeError, ValueError):
                raise ValueError(f"SieveTable: rows[{k}] mass_fraction={row[2]!r} must be "
                                 f"a number") from None
            if not np.isfinite(w) or w < 0:
                raise ValueError(f"SieveTable: rows[{k}] mass_fraction={w} must be >= 0")
            lo.append(a)
            hi.append(b)
            f.append(w)
        total = sum(f)
        if abs(total - 1.0) > 1e-6:
            raise ValueError(f"SieveTable: the mass_fraction column sums to {total:.9g}, not "
                             f"1 (within 1e-6); normalise it (divide each fraction by "
                             f"{total:.9g})")
        self.lo, self.hi, self.fractions = np.array(lo), np.array(hi), np.array(f)
        self.rows = rows
        self.d_min = float(self.lo.min())
        self.d_max = float(self.hi.max())

    def sample(self, rng, n, dim=3):
        """n diameters, with the classes drawn BY NUMBER in the proportions that give the
        table's mass fractions on average (mass ~ d^dim: dim=3 spheres, dim=2 disks)."""
        mean_m = np.array([_moment(a, b, dim) for a, b in zip(self.lo, self.hi)])
        p = self.fractions / mean_m
        p = p / p.sum()
        k = rng.choice(len(p), size=int(n), p=p)
        return self.lo[k] + (self.hi[k] - self.lo[k]) * rng.random(int(n))

    def _draw(self, rng, target, dim, max_grains):
        out = []
        for k, (a, b, f) in enumerate(zip(self.lo, self.hi, self.fractions)):
            if f == 0:
                continue
            out.append(_draw_to(lambda g, n, a=a, b=b: a + (b - a) * g.random(n), rng,
                                f * target, dim, max_grains, f"{self!r} class {k}"))
        d = np.concatenate(out) if out else np.zeros(0)
        if d.size > max_grains:
            raise PackingError(
                f"pack: {self!r} needs {d.size} grains > max_grains={max_grains}; raise "
                f"max_grains, use larger grains or a smaller region/fraction")
        return d

    def class_mass_fractions(self, diameters, dim=3):
        """Mass fraction of each class in a set of diameters (a grain on a shared class
        limit counts in the first class holding it)."""
        d = np.asarray(diameters, float)
        m = _grain_measure(d, dim)
        out = np.zeros(len(self.lo))
        taken = np.zeros(d.size, bool)
        for k, (a, b) in enumerate(zip(self.lo, self.hi)):
            sel = (d >= a) & (d <= b) & ~taken
            taken |= sel
            out[k] = m[sel].sum()
        return out / max(m.sum(), 1e-300)

    def __repr__(self):
        return f"SieveTable({self.rows!r})"


# --------------------------------------------------------------------------- result

@dataclass
class Packing:
    """Grains placed without overlap, largest first. `centres` (N, 3) lab 3-vectors (y = 0
    in 2D), `radii` (N,), `fraction` the solid fraction reached (area fraction in 2D, volume
    fraction in 3D) of a region of measure `region_measure` (area or volume), `target` the
    fraction asked for, `seed` the seed; `dim` and `gap` as given to `pack`."""
    centres: np.ndarray
    radii: np.ndarray
    fraction: float
    target: float
    region_measure: float
    seed: int
    dim: int = 3
    gap: float = 0.0

    def diameters(self):
        return 2.0 * self.radii

    def __len__(self):
        return int(self.radii.size)


# --------------------------------------------------------------------------- kernels

_GOLD = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)


@njit(cache=True)
def _rand(state):
    """splitmix64 (Steele, Lea & Flood 2014): a float in [0, 1)."""
    state[0] += _GOLD
    z = state[0]
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return (z >> _S11) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _bound(p, dim, mode, blo, bhi, sdf, g0, gh, gn):
    """Upper bound of the region's signed distance at p where it is negative: exact for
    a box (mode 0); mode 1: the shape cut to its bounds box [blo, bhi], the shape's part
    from the grid of signed distances (1e30 off the grid)."""
    m = -1e300
    for a in range(dim):
        m = max(m, blo[a] - p[a], p[a] - bhi[a])
    if mode == 0:
        return m
    i0 = np.zeros(3, np.int64)
    for a in range(dim):
        u = (p[a] - g0[a]) / gh
        if not (u >= 0.0 and u <= gn[a] - 1):
            return 1e30
        i = int(math.floor(u))
        i0[a] = min(i, gn[a] - 2)
    best = 1e300
    for corner in range(1 << dim):
        flat = 0
        d2 = 0.0
        for a in range(dim):
            ia = i0[a] + ((corner >> a) & 1)
            flat = flat * gn[a] + ia
            x = p[a] - (g0[a] + ia * gh)
            d2 += x * x
        v = sdf[flat] + math.sqrt(d2)
        if v < best:
            best = v
    return max(best, m)


@njit(cache=True)
def _gradient(p, dim, sdf, g0, gh, gn, g):
    """Gradient of the multilinear interpolant of the distance grid at p (inside the grid)."""
    i0 = np.zeros(3, np.int64)
    t = np.zeros(3)
    for a in range(dim):
        u = (p[a] - g0[a]) / gh
        i = min(max(int(math.floor(u)), 0), gn[a] - 2)
        i0[a] = i
        t[a] = min(max(u - i, 0.0), 1.0)
    for a in range(3):
        g[a] = 0.0
    for corner in range(1 << dim):
        flat = 0
        for a in range(dim):
            flat = flat * gn[a] + i0[a] + ((corner >> a) & 1)
        v = sdf[flat]
        for a in range(dim):
            w = 1.0
            for b in range(dim):
                bit = (corner >> b) & 1
                if b == a:
                    w *= 1.0 if bit else -1.0
                else:
                    w *= t[b] if bit else 1.0 - t[b]
            g[a] += v * w / gh


@njit(cache=True)
def _project(p, m, dim, mode, blo, bhi, sdf, g0, gh, gn):
    """Move p so that the region bound is <= -m (m = r + gap); True if it is there."""
    for a in range(dim):
        eps = 1e-13 * (abs(blo[a]) + abs(bhi[a]) + m)   # beats rounding of hi - m
        p[a] = min(max(p[a], blo[a] + m + eps), bhi[a] - m - eps)
    if mode == 0:
        return True
    g = np.zeros(3)
    for it in range(40):
        if it > 0:
            for a in range(dim):
                eps = 1e-13 * (abs(blo[a]) + abs(bhi[a]) + m)
                p[a] = min(max(p[a], blo[a] + m + eps), bhi[a] - m - eps)
        b = _bound(p, dim, mode, blo, bhi, sdf, g0, gh, gn)
        if b <= -m:
            return True
        _gradient(p, dim, sdf, g0, gh, gn, g)
        n2 = 0.0
        for a in range(dim):
            n2 += g[a] * g[a]
        if n2 < 1e-24:
            return False
        step = (b + m) * (1.0 + 1e-6) + 1e-9 * gh
        inv = 1.0 / math.sqrt(n2)
        for a in range(dim):
            p[a] -= step * g[a] * inv
    return _bound(p, dim, mode, blo, bhi, sdf, g0, gh, gn) <= -m


@njit(cache=True)
def _cell(x, a, lo, cs, nc):
    k = int(math.floor((x - lo[a]) / cs))
    return min(max(k, 0), nc[a] - 1)


@njit(cache=True)
def _register(i, c, R, lo, cs, nc, head, nxt, who, ne):
    k0 = _cell(c[i, 0] - R, 0, lo, cs, nc)
    k1 = _cell(c[i, 0] + R, 0, lo, cs, nc)
    l0 = _cell(c[i, 1] - R, 1, lo, cs, nc)
    l1 = _cell(c[i, 1] + R, 1, lo, cs, nc)
    m0 = _cell(c[i, 2] - R, 2, lo, cs, nc)
    m1 = _cell(c[i, 2] + R, 2, lo, cs, nc)
    for kx in range(k0, k1 + 1):
        for ky in range(l0, l1 + 1):
            for kz in range(m0, m1 + 1):
                cell = (kx * nc[1] + ky) * nc[2] + kz
                who[ne] = i
                nxt[ne] = head[cell]
                head[cell] = ne
                ne += 1
    return ne


@njit(cache=True)
def _overlap(p, r, gap, c, rad, lo, cs, nc, head, nxt, who, stop):
    """Sum of the overlaps (r + r_j + gap - distance) of a disk/sphere at p with the
    registered grains; stops once it reaches `stop`."""
    R = r + 0.5 * gap
    k0 = _cell(p[0] - R, 0, lo, cs, nc)
    k1 = _cell(p[0] + R, 0, lo, cs, nc)
    l0 = _cell(p[1] - R, 1, lo, cs, nc)
    l1 = _cell(p[1] + R, 1, lo, cs, nc)
    m0 = _cell(p[2] - R, 2, lo, cs, nc)
    m1 = _cell(p[2] + R, 2, lo, cs, nc)
    ov = 0.0
    for kx in range(k0, k1 + 1):
        for ky in range(l0, l1 + 1):
            for kz in range(m0, m1 + 1):
                e = head[(kx * nc[1] + ky) * nc[2] + kz]
                while e != -1:
                    j = who[e]
                    s = r + rad[j] + gap
                    dx = p[0] - c[j, 0]
                    dy = p[1] - c[j, 1]
                    dz = p[2] - c[j, 2]
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 < s * s:
                        ov += s - math.sqrt(d2)
                        if ov >= stop:
                            return ov
                    e = nxt[e]
    return ov


@njit(cache=True)
def _random_point(p, m, dim, slo, shi, state):
    for a in range(dim):
        mm = m + 1e-13 * (abs(slo[a]) + abs(shi[a]) + m)
        p[a] = slo[a] + mm + _rand(state) * (shi[a] - slo[a] - 2.0 * mm)


@njit(cache=True)
def _rsa(rad, gap, dim, tries, mode, blo, bhi, sdf, g0, gh, gn, slo, shi,
         lo, cs, nc, cap, state):
    """Random sequential addition in the given order. Returns the centres (grains not
    placed: their least-overlapping trial, NaN if no trial was inside), and the placed
    mask."""
    n = rad.size
    c = np.zeros((n, 3))
    placed = np.zeros(n, np.bool_)
    head = -np.ones(nc[0] * nc[1] * nc[2], np.int64)
    nxt = np.empty(cap, np.int64)
    who = np.empty(cap, np.int64)
    ne = 0
    p = np.zeros(3)
    for i in range(n):
        r = rad[i]
        m = r + gap
        best = 1e300
        c[i, 0] = np.nan
        for t in range(tries):
            _random_point(p, m, dim, slo, shi, state)
            if mode == 1 and _bound(p, dim, mode, blo, bhi, sdf, g0, gh, gn) > -m:
                continue
            ov = _overlap(p, r, gap, c, rad, lo, cs, nc, head, nxt, who, best)
            if ov < best:
                best = ov
                for a in range(3):
                    c[i, a] = p[a]
            if ov == 0.0:
                placed[i] = True
                ne = _register(i, c, r + 0.5 * gap, lo, cs, nc, head, nxt, who, ne)
                break
    return c, placed


@njit(cache=True)
def _relax(c, rad, gap, dim, mode, blo, bhi, sdf, g0, gh, gn, lo, cs, nc, cap,
           max_sweeps, stall, sep, state):
    """Collective rearrangement: Gauss-Seidel sweeps pushing overlapping pairs apart and
    projecting grains into the region, until a sweep moves nothing. Returns (converged,
    sweeps, total overlap of the last sweep)."""
    n = rad.size
    ncell = nc[0] * nc[1] * nc[2]
    head = -np.ones(ncell, np.int64)
    nxt = np.empty(cap, np.int64)
    who = np.empty(cap, np.int64)
    w = np.empty(n)
    for i in range(n):
        w[i] = rad[i] ** dim
    best = 1e300
    last = 0
    tot = 0.0
    for sweep in range(max_sweeps):
        head[:] = -1
        ne = 0
        for i in range(n):
            ne = _register(i, c, rad[i] + 0.5 * gap, lo, cs, nc, head, nxt, who, ne)
        nov = 0
        tot = 0.0
        for cell in range(ncell):
            kz = cell % nc[2]
            ky = (cell // nc[2]) % nc[1]
            kx = cell // (nc[2] * nc[1])
            e1 = head[cell]
            while e1 != -1:
                i = who[e1]
                Ri = rad[i] + 0.5 * gap
                e2 = nxt[e1]
                while e2 != -1:
                    j = who[e2]
                    e2 = nxt[e2]
                    Rj = rad[j] + 0.5 * gap
                    # the pair belongs to the cell of the low corner of its boxes' overlap
                    if (_cell(max(c[i, 0] - Ri, c[j, 0] - Rj), 0, lo, cs, nc) != kx
                            or _cell(max(c[i, 1] - Ri, c[j, 1] - Rj), 1, lo, cs, nc) != ky
                            or _cell(max(c[i, 2] - Ri, c[j, 2] - Rj), 2, lo, cs, nc) != kz):
                        continue
                    s = Ri + Rj
                    dx = c[j, 0] - c[i, 0]
                    dy = c[j, 1] - c[i, 1]
                    dz = c[j, 2] - c[i, 2]
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 >= s * s:
                        continue
                    nov += 1
                    d = math.sqrt(d2)
                    tot += s - d
                    dn = d
                    if d < 1e-12 * s:                      # coincident: random direction
                        dx = _rand(state) - 0.5
                        dy = _rand(state) - 0.5
                        dz = _rand(state) - 0.5 if dim == 3 else 0.0
                        dn = math.sqrt(dx * dx + dy * dy + dz * dz)
                    delta = s * (1.0 + sep) - d
                    fi = w[j] / (w[i] + w[j]) * delta / dn
                    fj = w[i] / (w[i] + w[j]) * delta / dn
                    c[i, 0] -= fi * dx
                    c[i, 1] -= fi * dy
                    c[i, 2] -= fi * dz
                    c[j, 0] += fj * dx
                    c[j, 1] += fj * dy
                    c[j, 2] += fj * dz
                e1 = nxt[e1]
        nproj = 0
        for i in range(n):
            m = rad[i] + gap
            if _bound(c[i], dim, mode, blo, bhi, sdf, g0, gh, gn) > -m:
                nproj += 1
                _project(c[i], m, dim, mode, blo, bhi, sdf, g0, gh, gn)
        if nov == 0 and nproj == 0:
            return True, sweep + 1, 0.0
        if tot < 0.99 * best:
            best = tot
            last = sweep
        elif sweep - last > stall:
            return False, sweep + 1, tot
    return False, max_sweeps, tot


@njit(cache=True)
def _overlap_sums(c, rad, gap, lo, cs, nc, cap):
    """Each grain's summed overlap (r_i + r_j + gap - distance) with the others."""
    n = rad.size
    ncell = nc[0] * nc[1] * nc[2]
    head = -np.ones(ncell, np.int64)
    nxt = np.empty(cap, np.int64)
    who = np.empty(cap, np.int64)
    ne = 0
    for i in range(n):
        ne = _register(i, c, rad[i] + 0.5 * gap, lo, cs, nc, head, nxt, who, ne)
    ov = np.zeros(n)
    for cell in range(ncell):
        kz = cell % nc[2]
        ky = (cell // nc[2]) % nc[1]
        kx = cell // (nc[2] * nc[1])
        e1 = head[cell]
        while e1 != -1:
            i = who[e1]
            Ri = rad[i] + 0.5 * gap
            e2 = nxt[e1]
            while e2 != -1:
                j = who[e2]
                e2 = nxt[e2]
                Rj = rad[j] + 0.5 * gap
                if (_cell(max(c[i, 0] - Ri, c[j, 0] - Rj), 0, lo, cs, nc) != kx
                        or _cell(max(c[i, 1] - Ri, c[j, 1] - Rj), 1, lo, cs, nc) != ky
                        or _cell(max(c[i, 2] - Ri, c[j, 2] - Rj), 2, lo, cs, nc) != kz):
                    continue
                d2 = ((c[j, 0] - c[i, 0]) ** 2 + (c[j, 1] - c[i, 1]) ** 2
                      + (c[j, 2] - c[i, 2]) ** 2)
                s = Ri + Rj
                if d2 < s * s:
                    o = s - math.sqrt(d2)
                    ov[i] += o
                    ov[j] += o
            e1 = nxt[e1]
    return ov


@njit(cache=True)
def _greedy(c, rad, gap, dim, mode, blo, bhi, sdf, g0, gh, gn, lo, cs, nc, cap):
    """Keep grains in order when inside and clear of those kept: a valid subset."""
    n = rad.size
    keep = np.zeros(n, np.bool_)
    head = -np.ones(nc[0] * nc[1] * nc[2], np.int64)
    nxt = np.empty(cap, np.int64)
    who = np.empty(cap, np.int64)
    ne = 0
    for i in range(n):
        if not (c[i, 0] == c[i, 0]):
            continue
        m = rad[i] + gap
        if _bound(c[i], dim, mode, blo, bhi, sdf, g0, gh, gn) > -m:
            continue
        if _overlap(c[i], rad[i], gap, c, rad, lo, cs, nc, head, nxt, who, 1e-300) > 0.0:
            continue
        keep[i] = True
        ne = _register(i, c, rad[i] + 0.5 * gap, lo, cs, nc, head, nxt, who, ne)
    return keep


# --------------------------------------------------------------------------- driver

def _cell_grid(R, lo, hi, dim, measure):
    """Cell size minimising a cost model of the searches; returns (cs, nc (3,), cap)."""
    ext = np.maximum(hi - lo, 1e-300)
    n = R.size
    best = None
    base = 2.0 * float(np.median(R))
    for k in range(-2, 24):
        cs = base * 1.25 ** k
        if cs > 4.0 * R.max() * 1.25 and best is not None:
            break
        nc = np.maximum(np.ceil(ext / cs).astype(np.int64), 1)
        cells = int(np.prod(nc))
        if cells > 20_000_000:
            continue
        entries = float(((np.floor(2.0 * R / cs) + 2.0) ** dim).sum())
        occupied = max(measure / cs ** dim, 1.0)
        cost = n * 2 ** dim * entries / occupied + entries + 0.05 * cells
        if best is None or cost < best[0]:
            best = (cost, cs, nc, entries)
    if best is None:
        cs = float(ext.max() / 200.0)
        nc = np.maximum(np.ceil(ext / cs).astype(np.int64), 1)
        entries = float(((np.floor(2.0 * R / cs) + 2.0) ** dim).sum())
        best = (0.0, cs, nc, entries)
    _, cs, nc, entries = best
    nc3 = np.ones(3, np.int64)
    nc3[:dim] = nc
    return float(cs), nc3, int(entries) + 8


def _exact_measure(shape, dim):
    """Area/volume of a Box, Sphere (disk), Cylinder or closed Mesh; None otherwise."""
    if isinstance(shape, Box):
        return float(np.prod(shape.hi - shape.lo))
    if isinstance(shape, Sphere):
        return float(np.pi * shape.radius ** 2 if dim == 2 else
                     4.0 / 3.0 * np.pi * shape.radius ** 3)
    if isinstance(shape, Cylinder):
        return float(np.pi * shape.radius ** 2 * shape.length)
    if isinstance(shape, Mesh):
        return float(abs(shape.mesh.volume))
    return None


def _eval_sd(shape, pts):
    return np.concatenate([np.asarray(shape.signed_distance(pts[i:i + 50_000]), float)
                           for i in range(0, len(pts), 50_000)] or [np.zeros(0)])


def _sdf_grid(shape, lo, hi, dim, d_min, reach):
    """Grid of upper bounds of the signed distance (spacing h, wanted d_min / 2). Exact
    values on a coarse grid (a quarter of the budget of evaluations); on the fine grid,
    exact values only where they matter (within h sqrt(dim) outside the surface down to
    `reach` + h sqrt(dim) inside it), elsewhere the Lipschitz bound from the coarse
    corners, min_c sd(c) + |q - c|."""
    budget = _SDF_POINTS_MESH if isinstance(shape, Mesh) else _SDF_POINTS
    ext = hi - lo
    want = 0.5 * d_min
    H = max(want, (float(np.prod(ext)) / (budget / 4)) ** (1.0 / dim))
    while True:
        nC = np.ceil(ext / H - 1e-9).astype(np.int64) + 1
        if np.prod(nC) <= budget / 4:
            break
        H *= 1.05
    axes = [lo[a] + H * np.arange(nC[a]) for a in range(dim)]
    pts = np.stack([g.reshape(-1) for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    coarse = _eval_sd(shape, pts).reshape(nC)
    grid, h, n = coarse, H, nC
    root = math.sqrt(dim)
    for k in range(min(8, math.ceil(H / want - 1e-9)), 1, -1):
        h_f = H / k
        nF = (nC - 1) * k + 1
        if np.prod(nF) > 4_000_000:
            continue
        ic = [np.minimum(np.arange(nF[a]) // k, nC[a] - 2) for a in range(dim)]
        off = [(np.arange(nF[a]) - ic[a] * k) * h_f for a in range(dim)]
        upper = np.full(tuple(nF), np.inf)
        lower = np.full(tuple(nF), -np.inf)
        for corner in range(1 << dim):
            bits = [(corner >> a) & 1 for a in range(dim)]
            v = coarse[np.ix_(*[ic[a] + bits[a] for a in range(dim)])]
            dist2 = 0.0
            for a in range(dim):
                shape_a = [1] * dim
                shape_a[a] = -1
                dist2 = dist2 + ((off[a] - bits[a] * H) ** 2).reshape(shape_a)
            dist = np.sqrt(dist2)
            np.minimum(upper, v + dist, out=upper)
            np.maximum(lower, v - dist, out=lower)
        need = (lower < h_f * root) & (upper > -(reach + h_f * root)) & (upper > lower)
        if need.sum() > budget - coarse.size:
            continue
        idx = np.argwhere(need)
        upper[need] = _eval_sd(shape, lo + h_f * idx)
        grid, h, n = upper, h_f, nF
        break
    gn3 = np.ones(3, np.int64)
    gn3[:dim] = n
    g03 = np.zeros(3)
    g03[:dim] = lo
    return np.ascontiguousarray(grid.reshape(-1)), g03, float(h), gn3


def _class_report(d, keep):
    """'n_placed of n_total' per diameter class (up to 5 classes)."""
    edges = np.unique(np.quantile(d, np.linspace(0, 1, 6)))
    if edges.size < 2:
        return f"d = {d[0]:.4g}: {int(keep.sum())} of {d.size}"
    k = np.clip(np.searchsorted(edges, d, side="right") - 1, 0, edges.size - 2)
    parts = []
    for i in range(edges.size - 1):
        sel = k == i
        parts.append(f"d {edges[i]:.4g}-{edges[i + 1]:.4g}: {int(keep[sel].sum())} of "
                     f"{int(sel.sum())}")
    return "; ".join(parts)


def _verify(centres, radii, gap, shape, dim):
    """Independent check (scipy cKDTree per size class and the shape's signed distance):
    raise if any pair is closer than r_i + r_j + gap or a grain pokes out."""
    from scipy.spatial import cKDTree
    n = radii.size
    if n == 0:
        return
    p = centres[:, [0, 2]] if dim == 2 else centres
    scale = float(np.abs(p).max() + radii.max() + gap + 1e-300)
    tol = 1e-12 * scale
    sd = np.asarray(shape.signed_distance(p), float)
    lo, hi = (np.asarray(v, float).reshape(-1)[:dim] for v in shape.bounds())
    sd = np.maximum(sd, np.max(np.maximum(lo - p, p - hi), axis=1))  # the region is cut
    bad = sd > -(radii + gap) + tol                                  # to its bounds
    if bad.any():
        i = int(np.argmax(sd + radii + gap))
        raise PackingError(f"pack: internal check failed: grain {i} (r={radii[i]:.6g}) "
                           f"reaches {sd[i] + radii[i] + gap:.3g} past the allowed clearance "
                           f"of the boundary; please report this")
    # size classes of radius ratio 2 keep the number of candidate pairs near linear
    cls = np.floor(np.log2(radii / radii.min())).astype(int)
    groups = [np.flatnonzero(cls == k) for k in np.unique(cls)]
    trees = [cKDTree(p[g]) for g in groups]
    for a in range(len(groups)):
        for b in range(a, len(groups)):
            reach = radii[groups[a]].max() + radii[groups[b]].max() + gap
            if a == b:
                pairs = trees[a].query_pairs(reach, output_type="ndarray")
                i, j = groups[a][pairs[:, 0]], groups[a][pairs[:, 1]]
            else:
                m = trees[a].sparse_distance_matrix(trees[b], reach, output_type="ndarray")
                i, j = groups[a][m["i"]], groups[b][m["j"]]
            if i.size == 0:
                continue
            d = np.linalg.norm(p[i] - p[j], axis=1)
            s = radii[i] + radii[j] + gap
            worst = d - s * (1.0 - 1e-12)
            if worst.min() < 0:
                q = int(np.argmin(worst))
                raise PackingError(f"pack: internal check failed: grains {i[q]} and {j[q]} "
                                   f"overlap by {s[q] - d[q]:.3g}; please report this")


def pack(region, sizes, fraction, dim, seed=0, gap=0.0, max_grains=200_000):
    """Pack non-overlapping grains (disks in 2D, spheres in 3D) of the size distribution
    `sizes` (Uniform / LogNormal by number, SieveTable by mass) into `region` (a shape of
    sphdem.geometry, e.g. Box(lo, hi) with 3-vector corners; in 2D the x-z plane) up to the
    solid `fraction` (area fraction in 2D, volume fraction in 3D), with at least `gap`
    between grains and between grains and the region boundary.

    The region's measure (area in 2D, volume in 3D) is exact for a Box, a Sphere (a disk
    in 2D), a Cylinder and a closed Mesh (trimesh's volume); Monte Carlo with 200 000
    seeded points in its bounds for any other shape (e.g. a Plane cut to its extent).
    Random sequential addition, largest first, then collective rearrangement when needed
    (see the module docstring). Returns a `Packing` (largest grain first); raises
    `PackingError` (a ValueError) when the fraction cannot be reached, saying the most that
    was reached and with how many grains of which sizes, and ValueError for bad input.
    The same arguments and seed give identical arrays."""
    if dim not in (2, 3):
        raise ValueError(f"pack: dim={dim!r} must be 2 (x-z plane) or 3")
    try:
        target = float(fraction)
    except (TypeError, ValueError):
        raise ValueError(f"pack: fraction={fraction!r} must be a number in (0, 1)") from None
    if not (0.0 < target < 1.0):
        raise ValueError(f"pack: fraction={fraction} must lie in (0, 1): the solid "
                         f"{'area' if dim == 2 else 'volume'} fraction of the region, e.g. "
                         f"fraction=0.4")
    try:
        gap = float(gap)
    except (TypeError, ValueError):
        raise ValueError(f"pack: gap={gap!r} must be a number >= 0 (metres)") from None
    if not np.isfinite(gap) or gap < 0:
        raise ValueError(f"pack: gap={gap} must be a finite distance >= 0 (metres), e.g. one "
                         f"particle spacing")
    if not all(hasattr(sizes, a) for a in ("_draw", "d_min", "d_max")):
        raise ValueError(f"pack: sizes={sizes!r} must be a Uniform, LogNormal or SieveTable")
    if isinstance(max_grains, bool) or int(max_grains) != max_grains or max_grains < 1:
        raise ValueError(f"pack: max_grains={max_grains!r} must be a positive integer")
    max_grains = int(max_grains)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"pack: seed={seed!r} must be a non-negative integer")
    seed = int(seed)
    if not hasattr(region, "bind"):
        raise ValueError(f"pack: region={region!r} must be a shape of sphdem.geometry, e.g. "
                         f"Box(lo, hi)")
    shape = region.bind(dim)
    lo, hi = (np.asarray(v, float).reshape(-1)[:dim].copy() for v in shape.bounds())
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
        raise ValueError(f"pack: region {region!r} has unbounded or empty bounds "
                         f"{lo.tolist()}..{hi.tolist()}; give a bounded region")
    rng = np.random.default_rng(seed)

    measure = _exact_measure(shape, dim)
    mode = 0 if isinstance(shape, Box) else 1
    if measure is None:
        q = lo + (hi - lo) * rng.random((_MC_POINTS, dim))
        measure = float(np.prod(hi - lo) * (_eval_sd(shape, q) < 0).mean())
        if measure <= 0:
            raise ValueError(f"pack: region {region!r} has no inside (signed distance < 0) "
                             f"in its bounds; a Tank is a solid around its inside: pack "
                             f"Box(lo, hi) of the inside instead")

    smallest_extent = float((hi - lo).min())
    if sizes.d_min + 2 * gap >= smallest_extent:
        raise ValueError(f"pack: the smallest grain (d_min={sizes.d_min}) plus 2 gap="
                         f"{2 * gap} does not fit in the region (smallest extent "
                         f"{smallest_extent:.6g}); use smaller grains or a smaller gap")
    d = sizes._draw(rng, target * measure, dim, max_grains)
    if d.size == 0:
        raise PackingError(f"pack: fraction={target} of a region of "
                           f"{'area' if dim == 2 else 'volume'} {measure:.6g} is less than "
                           f"half a grain of {sizes!r}; raise the fraction or use smaller "
                           f"grains")
    d = d[np.argsort(-d, kind="stable")]
    rad = 0.5 * d
    if rad[0] * 2 + 2 * gap >= smallest_extent:
        raise ValueError(f"pack: the largest grain drawn (d={d[0]:.6g}) plus 2 gap does not "
                         f"fit in the region (smallest extent {smallest_extent:.6g}); lower "
                         f"d_max or the gap")

    blo = np.zeros(3)
    bhi = np.zeros(3)
    blo[:dim], bhi[:dim] = lo, hi
    if mode == 0:
        sdf, g0, gh, gn = np.zeros(1), np.zeros(3), 1.0, np.ones(3, np.int64)
    else:
        sdf, g0, gh, gn = _sdf_grid(shape, lo, hi, dim, float(d.min()), rad[0] + gap)
        deepest = float((sdf - np.sqrt(dim) * gh).min())
        if -deepest < rad[0] + gap:
            raise ValueError(f"pack: the largest grain drawn (d={d[0]:.6g}) plus the gap "
                             f"does not fit inside region {region!r}; lower d_max or the gap")
    R = rad + 0.5 * gap
    cs, nc, cap = _cell_grid(R, lo, hi, dim, measure)
    cell_lo = blo.copy()
    state = np.array([rng.integers(0, 2 ** 63, dtype=np.uint64)], dtype=np.uint64)
    region_args = (mode, blo, bhi, sdf, g0, gh, gn)
    grid_args = (cell_lo, cs, nc, cap)

    c, placed = _rsa(rad, gap, dim, _TRIES, *region_args, blo, bhi, *grid_args, state)
    grain_measure = _grain_measure(d, dim)
    rsa_fraction = float(grain_measure[placed].sum() / measure)
    if not placed.all():
        # grains with no trial inside the region: more tries until one is
        p = np.zeros(3)
        for i in np.flatnonzero(np.isnan(c[:, 0])):
            for _ in range(100_000):
                _random_point(p, rad[i] + gap, dim, blo, bhi, state)
                if _bound(p, dim, *region_args) <= -(rad[i] + gap):
                    c[i] = p
                    break
            else:
                c[i] = 0.5 * (blo + bhi)
                _project(c[i], rad[i] + gap, dim, *region_args)
        rsa_c, rsa_placed = c.copy(), placed
        ok, sweeps, _ = _relax(c, rad, gap, dim, *region_args, *grid_args,
                               _MAX_SWEEPS, _STALL, _SEP, state)
        if not ok:
            keep, c, reached = _most_reached(c, rad, gap, dim, region_args, grid_args,
                                             grain_measure, measure, state)
            if rsa_fraction >= reached:
                keep, c, reached = rsa_placed, rsa_c, rsa_fraction
            best = _finish(c[keep], rad[keep], dim, reached, target, measure, seed, gap,
                           shape)
            what = "area" if dim == 2 else "volume"
            inflated = ""
            if gap > 0:
                eff = float(_grain_measure(d + gap, dim).sum() / measure)
                inflated = (f" (with the gap every grain takes the room of one gap/2 larger "
                            f"in radius: {eff:.3f} of the region for all {d.size} grains)")
            raise PackingError(
                f"pack: target {what} fraction {target} not reachable for {sizes!r} in "
                f"{region!r} with gap={gap}{inflated}: the maximum fraction reached "
                f"without overlap was {reached:.4f}, with {int(keep.sum())} of the {d.size} grains placed "
                f"({_class_report(d, keep)}); random sequential addition alone reached "
                f"{rsa_fraction:.4f} and the relaxation stopped after {sweeps} sweeps. Fix: "
                f"lower the fraction (to about {0.98 * reached:.3f}), use a wider size "
                f"distribution (polydisperse grains pack denser) or a smaller gap",
                reached=reached, placed=best)
    frac = float(grain_measure.sum() / measure)
    return _finish(c, rad, dim, frac, target, measure, seed, gap, shape)


def _most_reached(c, rad, gap, dim, region_args, grid_args, grain_measure, measure, state):
    """After a stalled relaxation: drop the most overlapped grains (2 %, 4 %, 8 %, ... of
    the solid measure) and relax again until a sweep finds no overlap; returns (keep mask,
    centres, fraction) of the densest valid packing found."""
    keep = np.ones(rad.size, bool)
    c = c.copy()
    total = grain_measure.sum()
    share = 0.02
    for _ in range(6):
        idx = np.flatnonzero(keep)
        ov = _overlap_sums(np.ascontiguousarray(c[idx]), rad[idx], gap, *grid_args)
        order = np.argsort(-ov, kind="stable")
        order = order[ov[order] > 0]
        if order.size == 0:
            break
        removed = np.cumsum(grain_measure[idx[order]])
        k = int(np.searchsorted(removed, share * total)) + 1
        keep[idx[order[:k]]] = False
        idx = np.flatnonzero(keep)
        sub = np.ascontiguousarray(c[idx])
        ok, _, _ = _relax(sub, rad[idx], gap, dim, *region_args, *grid_args,
                          _MAX_SWEEPS // 5, _STALL // 2, _SEP, state)
        c[idx] = sub
        if ok:
            return keep, c, float(grain_measure[keep].sum() / measure)
        share *= 2.0
    cg = c.copy()
    cg[~keep] = np.nan
    keep &= _greedy(cg, rad, gap, dim, *region_args, *grid_args)
    return keep, c, float(grain_measure[keep].sum() / measure)


def _finish(c, rad, dim, frac, target, measure, seed, gap, shape):
    centres = np.zeros((rad.size, 3))
    if dim == 2:
        centres[:, 0], centres[:, 2] = c[:, 0], c[:, 1]
    else:
        centres[:] = c
    _verify(centres, rad, gap, shape, dim)
    return Packing(centres=centres, radii=rad.copy(), fraction=frac, target=target,
                   region_measure=measure, seed=seed, dim=dim, gap=gap)
