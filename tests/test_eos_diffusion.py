"""Tait EOS sound speed; the hydrostatic series of the Fourtakas term; the Fourtakas density diffusion vanishes for a hydrostatic state
under a rotated gravity, where Molteni-Colagrossi does not."""
import math

import numpy as np
import pytest

from sphdem.fluid.diffusion import hydrostatic_density_difference
from sphdem.fluid.eos import density_from_pressure, tait_b, tait_pressure
from sphdem.kinds import FLUID
from sphdem.state import new_state
from sphdem.stepper import StepParams, Stepper


def test_tait_sound_speed():
    """dP/drho at rho0 is c0^2 (B = c0^2 rho0 / gamma, Monaghan 1994), to the central
    difference's O(d^2) error."""
    c0, rho0 = 30.0, 1000.0
    b = tait_b(c0, rho0, 7.0)
    d = 1e-3
    slope = (tait_pressure(rho0 + d, rho0, b, 7.0) - tait_pressure(rho0 - d, rho0, b, 7.0)) / (2 * d)
    assert slope == pytest.approx(c0 ** 2, rel=1e-8)
    assert tait_pressure(1000.0, 1000.0, b, 7.0) == 0.0


@pytest.mark.parametrize("x", [1e-6, -3e-4, 5e-3, -9e-3])
def test_hydrostatic_series_matches_power(x):
    """The series branch (|P/B| < 1e-2) against the exact power."""
    b = 1e5
    exact = 1000.0 * ((1 + x) ** (1 / 7.0) - 1)
    assert hydrostatic_density_difference(x * b, 1000.0, b, 7.0) == pytest.approx(exact, rel=1e-7)


def _ddt_rate(diffusion, theta):
    """drho/dt of a block at rest with the hydrostatic density of gravity rotated by theta."""
    dp = 0.01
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
    N = len(pos)
    state = new_state(pos, np.zeros((N, 2)), rho, np.full(N, rho0 * dp * dp),
                      np.full(N, FLUID, np.int8), np.full(N, -1, np.int32), np.zeros((N, 2)),
                      np.zeros(N, np.uint8))
    # nu > 0 only selects the laminar kernel variant the rest of the suite compiles (it
    # adds nothing to drho); the fluid is at rest
    params = StepParams(dim=2, dp=dp, h=h, rho0=rho0, c0=c0, tait_b=b, gamma=gamma, nu=1e-6,
                        gravity=g, body_force=np.zeros(2), domain_lo=pos.min(0) - 3 * h,
                        domain_hi=pos.max(0) + 3 * h, periodic=np.array([False, False]),
                        delta_phi=0.1, diffusion=diffusion, ddt_gravity=g)
    stepper = Stepper(params, state)
    stepper.sort()
    stepper.rates(0.0)
    pos = state.arrays["pos"]
    top = pos[:, 1] > n * dp - 2 * h
    return stepper.drho, top


@pytest.mark.parametrize("theta", [0.0, 0.3, 1.0])
def test_fourtakas_vanishes_hydrostatic(theta):
    """Where the kernel is truncated (the free surface of the block), the plain density
    difference is first order in h and drives the spurious diffusion of the hydrostatic
    gradient; Fourtakas removes that part, leaving only the second-order residue of the
    pairwise EOS inversion (1-3 % of it here, most at the steepest gravity)."""
    fourtakas, top = _ddt_rate("fourtakas", theta)
    molteni, _ = _ddt_rate("molteni", theta)
    scale = np.abs(molteni[top]).max()
    assert scale > 10.0  # kg/m^3/s: the plain term is large at the surface
    assert np.abs(fourtakas[top]).max() < 0.03 * scale
