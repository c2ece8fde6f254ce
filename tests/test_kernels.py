"""Wendland C2: normalisation by quadrature, the gradient factor against a finite
difference of W, and the lattice sums (partition of unity, gradient of a linear field)."""
import math

import numpy as np
import pytest
from scipy import integrate

from sphdem.kernels import smoothing_length, wendland_alpha, wendland_f, wendland_w


@pytest.mark.parametrize("dim", [2, 3])
def test_normalisation_quadrature(dim):
    h = 0.37
    a = wendland_alpha(h, dim)
    if dim == 2:
        val, _ = integrate.quad(lambda r: wendland_w(r, h, a) * 2 * math.pi * r, 0, 2 * h)
    else:
        val, _ = integrate.quad(lambda r: wendland_w(r, h, a) * 4 * math.pi * r * r, 0, 2 * h)
    assert val == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_matches_derivative(dim):
    """F(r) r = dW/dr against a central difference of W (step 1e-6 h) at 50 radii in
    (0, 2h). Measured max relative difference 1.0e-8 (the O(eps^2) truncation of the
    difference, largest near r = 0 where dW/dr -> 0), in 2D and 3D; tolerance 3e-8. A
    wrong prefactor of F (e.g. -4 alpha/h^2 instead of -5) is off by 20 %."""
    h = 0.5
    a = wendland_alpha(h, dim)
    r = np.linspace(0.01, 1.99, 50) * h
    eps = 1e-6 * h
    dwdr = np.array([(wendland_w(x + eps, h, a) - wendland_w(x - eps, h, a)) / (2 * eps) for x in r])
    f = np.array([wendland_f(x, h, a) for x in r])
    np.testing.assert_allclose(f * r, dwdr, rtol=3e-8, atol=0)
    assert wendland_w(2 * h, h, a) == 0.0 and wendland_f(2.0001 * h, h, a) == 0.0


def _lattice(dim, n=8):
    """Offsets x_b - x_a of a regular lattice (spacing dp = 0.1) around a at the origin,
    with h = sqrt(dim) dp (coefh = 1, the cases' default) and the kernel constant."""
    dp = 0.1
    h = smoothing_length(dp, 1.0, dim)
    g = np.arange(-n, n + 1) * dp
    pts = np.stack(np.meshgrid(*([g] * dim)), axis=-1).reshape(-1, dim)
    return pts, dp ** dim, h, wendland_alpha(h, dim)


@pytest.mark.parametrize("dim, tol", [(2, 0.015), (3, 0.005)])
def test_lattice_partition_of_unity(dim, tol):
    """sum_b V_b W_ab over a regular lattice at h = sqrt(dim) dp against 1. Measured
    +0.63 % in 2D and +0.18 % in 3D; tolerances 1.5 % and 0.5 %."""
    pts, vol, h, a = _lattice(dim)
    r = np.linalg.norm(pts, axis=1)
    s = sum(wendland_w(x, h, a) for x in r) * vol
    assert s == pytest.approx(1.0, abs=tol)


@pytest.mark.parametrize("dim, tol", [(2, 0.02), (3, 0.006)])
def test_lattice_gradient_of_linear_field(dim, tol):
    """The SPH gradient of the linear field f = x on a lattice,
    <grad f>_a = sum_b V_b (x_b - x_a) (x) grad_a W_ab with grad_a W_ab = F_ab r_ab,
    r_ab = x_a - x_b, is the identity in the continuum limit (integration by parts of the
    normalised kernel), i.e. sum_b V_b F_ab r_ab (x) r_ab = -I. This needs F to be the
    derivative of the normalised W (a symmetric sum such as sum_b V_b F_ab r_ab vanishes
    for any radial function and proves nothing). Measured: diagonal 0.99224 in 2D
    (error 0.78 %) and 0.99746 in 3D (0.25 %), off-diagonal 0 by symmetry; tolerances
    2 % and 0.6 %. A kernel normalised for the other dimension misses by > 10 %."""
    pts, vol, h, a = _lattice(dim)
    r = np.linalg.norm(pts, axis=1)
    f = np.array([wendland_f(x, h, a) for x in r])
    rab = -pts                       # x_a - x_b, a at the origin
    grad_w = f[:, None] * rab        # grad_a W_ab
    m = vol * np.einsum("bi,bj->ij", pts, grad_w)   # sum_b V_b (x_b - x_a)_i (grad_a W)_j
    np.testing.assert_allclose(m, np.eye(dim), rtol=0, atol=tol)
    # the same sum as the brief states it: sum_b V_b F_ab r_ab (x) r_ab = -I
    np.testing.assert_allclose(vol * np.einsum("b,bi,bj->ij", f, rab, rab), -np.eye(dim),
                               rtol=0, atol=tol)
