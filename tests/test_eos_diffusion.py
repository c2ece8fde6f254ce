"""Tait EOS round trip; the Fourtakas density diffusion vanishes for a hydrostatic state
under a rotated gravity, where Molteni-Colagrossi does not."""
import math

import numpy as np
import pytest

from sphdem.fluid.diffusion import hydrostatic_density_difference
from sphdem.fluid.eos import density_from_pressure, tait_b, tait_pressure
from sphdem.fluid.interaction import interact
from sphdem.kinds import FLUID
from sphdem.neighbours import bin_particles, counting_sort, make_grid


def test_tait_round_trip():
    b = tait_b(30.0, 1000.0, 7.0)
    rho = np.linspace(950, 1080, 27)
    p = np.array([tait_pressure(r, 1000.0, b, 7.0) for r in rho])
    np.testing.assert_allclose(density_from_pressure(p, 1000.0, b, 7.0), rho, rtol=1e-13)
    assert tait_pressure(1000.0, 1000.0, b, 7.0) == 0.0


@pytest.mark.parametrize("x", [1e-6, -3e-4, 5e-3, -9e-3, 0.05, -0.2])
def test_hydrostatic_series_matches_power(x):
    b = 1e5
    exact = 1000.0 * ((1 + x) ** (1 / 7.0) - 1)
    assert hydrostatic_density_difference(x * b, 1000.0, b, 7.0) == pytest.approx(exact, rel=1e-7)


def _ddt_rate(hydrostatic, theta):
    """drho/dt of a block at rest with the hydrostatic density of gravity rotated by theta."""
    dp, dim = 0.01, 2
    h = math.sqrt(2) * dp
    n = 30
    g = np.array([9.81 * math.sin(theta), -9.81 * math.cos(theta)])
    xs = (np.arange(n) + 0.5) * dp
    pos = np.stack(np.meshgrid(xs, xs, indexing="ij"), -1).reshape(-1, 2)
    rho0, c0, gamma = 1000.0, 20.0, 7.0
    b = tait_b(c0, rho0, gamma)
    down = g / np.linalg.norm(g)
    depth = pos @ down - (pos @ down).min()
    rho = density_from_pressure(rho0 * 9.81 * depth, rho0, b, gamma)
    grid = make_grid(pos.min(0) - 3 * h, pos.max(0) + 3 * h, 2.1 * h, [False, False])
    cell_of = np.zeros(len(pos), np.int64)
    order = np.zeros(len(pos), np.int64)
    start = np.zeros(grid.ncells + 1, np.int64)
    bin_particles(pos, grid.lo, grid.cell_size, grid.ncell, cell_of)
    counting_sort(cell_of, grid.ncells, order, start)
    pos, rho = np.ascontiguousarray(pos[order]), rho[order]
    N = len(pos)
    z2 = np.zeros((N, 2))
    press = np.array([tait_pressure(r, rho0, b, gamma) for r in rho])
    out = [np.zeros((N, 2)), np.zeros(N), np.zeros((N, 2)), np.zeros(N), np.zeros(N)]
    interact(pos, z2, z2.copy(), rho, press, np.full(N, rho0 * dp * dp),
             np.full(N, FLUID, np.int8), grid.lo, grid.cell_size, start, *grid.tables,
             h, rho0, c0, b, gamma, 0.0, 1e-4, 0.0, 0.1, hydrostatic, g, np.zeros(2), g, *out)
    top = pos[:, 1] > n * dp - 2 * h
    return out[1], top


@pytest.mark.parametrize("theta", [0.0, 0.3, 1.0])
def test_fourtakas_vanishes_hydrostatic(theta):
    """Where the kernel is truncated (the free surface of the block), the plain density
    difference is first order in h and drives the spurious diffusion of the hydrostatic
    gradient; Fourtakas removes that part, leaving only the second-order residue of the
    pairwise EOS inversion (1-3 % of it here, most at the steepest gravity)."""
    fourtakas, top = _ddt_rate(True, theta)
    molteni, _ = _ddt_rate(False, theta)
    scale = np.abs(molteni[top]).max()
    assert scale > 10.0  # kg/m^3/s: the plain term is large at the surface
    assert np.abs(fourtakas[top]).max() < 0.03 * scale
