"""Grain packings (sphdem.bodies.packing): no overlap and inside the region (checked here
with scipy's cKDTree and the shapes' own signed distance), the fraction asked for (within
0.005 absolute), reproducible from the seed, the size distribution asked for (by number
for Uniform / LogNormal, by mass for SieveTable), refusals that say how far they got, and
bad input named."""
import math

import numpy as np
import pytest
import trimesh
from scipy import stats
from scipy.spatial import cKDTree

import sphdem.bodies.packing as packing
from sphdem.bodies.packing import (LogNormal, Packing, PackingError, SieveTable, Uniform,
                                   pack)
from sphdem.geometry import Box, Mesh, Sphere

BOX2 = Box((0.0, 0.0, 0.0), (1.0, 0.0, 1.0))
BOX3 = Box((0.0, 0.0, 0.0), (0.5, 0.5, 0.5))
FRACTION_TOL = 0.005        # absolute, on the solid fraction
REL = 1e-12                 # relative round-off allowed on the clearances


def grain_measure(p, dim):
    return np.pi * p.radii ** 2 if dim == 2 else 4.0 / 3.0 * np.pi * p.radii ** 3


def assert_valid(p, region, dim, gap):
    """Every pair at least r_i + r_j + gap apart, every grain at least r + gap inside."""
    c = p.centres[:, [0, 2]] if dim == 2 else p.centres
    if dim == 2:
        assert np.all(p.centres[:, 1] == 0.0)
    r = p.radii
    tree = cKDTree(c)
    pairs = tree.query_pairs(2 * r.max() + gap, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = np.linalg.norm(c[i] - c[j], axis=1)
    assert np.all(d >= (r[i] + r[j] + gap) * (1 - REL)), "overlapping grains"
    sd = region.bind(dim).signed_distance(c)
    scale = np.abs(c).max() + r.max() + gap
    assert np.all(sd <= -(r + gap) + REL * scale), "grain outside the region"


@pytest.mark.parametrize("dim, region, sizes, fraction, gap", [
    (2, BOX2, Uniform(0.02, 0.06), 0.5, 0.002),
    (2, BOX2, LogNormal(0.03, 0.5, 0.01, 0.1), 0.7, 0.0),
    (3, BOX3, LogNormal(0.05, 0.4, 0.03, 0.1), 0.35, 0.002),
    (3, BOX3, Uniform(0.04, 0.08), 0.5, 0.0),
])
def test_no_overlap_and_inside(dim, region, sizes, fraction, gap):
    p = pack(region, sizes, fraction, dim, seed=3, gap=gap)
    assert_valid(p, region, dim, gap)
    assert p.centres.shape == (len(p), 3) and p.radii.shape == (len(p),)
    assert np.all(np.diff(p.radii) <= 0)                      # largest first
    np.testing.assert_array_equal(p.diameters(), 2 * p.radii)


@pytest.mark.parametrize("dim, region, sizes, fraction", [
    (2, BOX2, Uniform(0.02, 0.05), 0.5),
    (3, BOX3, Uniform(0.04, 0.07), 0.35),
    (2, BOX2, Uniform(0.02, 0.05), 0.7),      # beyond random addition: needs relaxation
    (3, BOX3, Uniform(0.04, 0.07), 0.5),      # likewise in 3D
])
def test_fraction_reached(dim, region, sizes, fraction):
    p = pack(region, sizes, fraction, dim, seed=0)
    measure = 1.0 if dim == 2 else 0.125
    assert p.region_measure == pytest.approx(measure, rel=1e-12)  # exact for a Box
    reached = grain_measure(p, dim).sum() / measure
    assert p.fraction == pytest.approx(reached, rel=1e-12)
    assert abs(p.fraction - fraction) <= FRACTION_TOL
    assert p.target == fraction and p.seed == 0
    assert_valid(p, region, dim, 0.0)


def test_dense_targets_need_the_relaxation(monkeypatch):
    """Random sequential addition alone stops short of 0.7 (2D, d_max/d_min = 2.5): with
    the rearrangement switched off the target is refused, with it it is met."""
    monkeypatch.setattr(packing, "_relax", lambda *a: (False, 0, 1.0))
    with pytest.raises(PackingError) as err:
        pack(BOX2, Uniform(0.02, 0.05), 0.7, 2, seed=0)
    assert err.value.reached < 0.7 - FRACTION_TOL


def test_reproducible():
    a = pack(BOX2, Uniform(0.02, 0.05), 0.65, 2, seed=7)
    b = pack(BOX2, Uniform(0.02, 0.05), 0.65, 2, seed=7)
    np.testing.assert_array_equal(a.centres, b.centres)
    np.testing.assert_array_equal(a.radii, b.radii)
    assert a.fraction == b.fraction
    c = pack(BOX2, Uniform(0.02, 0.05), 0.65, 2, seed=8)
    assert a.radii.shape != c.radii.shape or not np.array_equal(a.centres, c.centres)
    a3 = pack(BOX3, Uniform(0.04, 0.07), 0.45, 3, seed=2)
    b3 = pack(BOX3, Uniform(0.04, 0.07), 0.45, 3, seed=2)
    np.testing.assert_array_equal(a3.centres, b3.centres)


def test_uniform_by_number():
    lo, hi = 0.02, 0.05
    p = pack(Box((0, 0, 0), (2, 0, 1)), Uniform(lo, hi), 0.6, 2, seed=4)
    d = p.diameters()
    assert stats.kstest(d, "uniform", args=(lo, hi - lo)).pvalue > 0.01
    assert d.mean() == pytest.approx(0.5 * (lo + hi), rel=0.03)


def test_lognormal_by_number():
    median, sigma, lo, hi = 0.03, 0.5, 0.01, 0.1
    p = pack(Box((0, 0, 0), (2, 0, 1)), LogNormal(median, sigma, lo, hi), 0.5, 2, seed=5)
    a, b = (math.log(lo / median) / sigma, math.log(hi / median) / sigma)
    cdf = stats.truncnorm(a, b, loc=math.log(median), scale=sigma).cdf
    assert stats.kstest(np.log(p.diameters()), cdf).pvalue > 0.01


@pytest.mark.parametrize("dim, region", [(2, Box((0, 0, 0), (2, 0, 1))), (3, BOX3)])
def test_sieve_table_by_mass(dim, region):
    rows = [(0.02, 0.03, 0.2), (0.03, 0.05, 0.3), (0.05, 0.08, 0.5)]
    table = SieveTable(rows)
    p = pack(region, table, 0.5 if dim == 2 else 0.4, dim, seed=6)
    got = table.class_mass_fractions(p.diameters(), dim)
    np.testing.assert_allclose(got, [0.2, 0.3, 0.5], atol=0.03)
    assert_valid(p, region, dim, 0.0)


def test_curved_regions():
    """Regions other than boxes: a disk in 2D (exact measure) and a closed mesh in 3D."""
    disk = Sphere((0.5, 0.0, 0.5), 0.5)
    p = pack(disk, Uniform(0.02, 0.05), 0.6, 2, seed=1, gap=0.003)
    assert p.region_measure == pytest.approx(np.pi * 0.25, rel=1e-12)
    assert abs(p.fraction - 0.6) <= FRACTION_TOL
    assert_valid(p, disk, 2, 0.003)
    mesh = Mesh(trimesh.creation.icosphere(subdivisions=2, radius=0.2))
    q = pack(mesh, Uniform(0.03, 0.05), 0.35, 3, seed=1)
    assert q.region_measure == pytest.approx(mesh.mesh.volume, rel=1e-12)
    assert abs(q.fraction - 0.35) <= FRACTION_TOL
    assert_valid(q, mesh, 3, 0.0)


def test_refuses_impossible_target():
    """0.95 of monodisperse disks is beyond hexagonal packing (0.9069): refused, saying the
    most reached; the packing reaching it is valid."""
    with pytest.raises(PackingError) as err:
        pack(BOX2, Uniform(0.05, 0.05), 0.95, 2, seed=0)
    e = err.value
    msg = str(e)
    assert isinstance(e, ValueError)
    assert "0.95" in msg and "maximum fraction reached" in msg and f"{e.reached:.4f}" in msg
    assert "lower the fraction" in msg
    assert 0.5 < e.reached < 0.9069
    assert isinstance(e.placed, Packing)
    assert e.placed.fraction == pytest.approx(e.reached, rel=1e-12)
    assert_valid(e.placed, BOX2, 2, 0.0)


def test_max_grains():
    with pytest.raises(PackingError, match="max_grains"):
        pack(BOX2, Uniform(0.01, 0.01), 0.5, 2, max_grains=100)


@pytest.mark.parametrize("make, name", [
    (lambda: Uniform(-0.01, 0.02), "d_min"),
    (lambda: Uniform(0.03, 0.02), "d_min"),
    (lambda: LogNormal(0.03, -0.5, 0.01, 0.1), "sigma"),
    (lambda: LogNormal(-0.03, 0.5, 0.01, 0.1), "median"),
    (lambda: LogNormal(0.03, 0.5, 0.01, 0.0), "d_max"),
    (lambda: SieveTable([(0.01, 0.02, 0.5), (0.02, 0.04, 0.4)]), "mass_fraction"),
    (lambda: SieveTable([(0.01, 0.02, 1.2), (0.02, 0.04, -0.2)]), "mass_fraction"),
    (lambda: SieveTable([(-0.01, 0.02, 1.0)]), "d_lo"),
    (lambda: pack(BOX2, Uniform(0.02, 0.04), 0.0, 2), "fraction"),
    (lambda: pack(BOX2, Uniform(0.02, 0.04), 1.0, 2), "fraction"),
    (lambda: pack(BOX2, Uniform(0.02, 0.04), -0.2, 2), "fraction"),
    (lambda: pack(BOX2, Uniform(0.02, 0.04), 0.4, 2, gap=-0.01), "gap"),
    (lambda: pack(BOX2, Uniform(0.02, 0.04), 0.4, 4), "dim"),
    (lambda: pack(BOX2, (0.02, 0.04), 0.4, 2), "sizes"),
    (lambda: pack(BOX2, Uniform(1.1, 1.2), 0.4, 2), "d_min"),
])
def test_bad_input_named(make, name):
    with pytest.raises(ValueError, match=name):
        make()
