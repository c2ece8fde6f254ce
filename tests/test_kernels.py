"""Wendland C2: normalisation and gradient, by numerical quadrature."""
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
    h = 0.5
    a = wendland_alpha(h, dim)
    r = np.linspace(0.01, 1.99, 50) * h
    eps = 1e-6 * h
    dwdr = np.array([(wendland_w(x + eps, h, a) - wendland_w(x - eps, h, a)) / (2 * eps) for x in r])
    f = np.array([wendland_f(x, h, a) for x in r])
    np.testing.assert_allclose(f * r, dwdr, rtol=1e-6, atol=1e-9 * abs(dwdr).max())
    assert wendland_w(2 * h, h, a) == 0.0 and wendland_f(2.0001 * h, h, a) == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_lattice_partition_of_unity(dim):
    """sum_b V_b W_ab over a regular lattice is 1 to within 1 % at h = sqrt(dim) dp."""
    dp = 0.1
    h = smoothing_length(dp, 1.0, dim)
    a = wendland_alpha(h, dim)
    n = 8
    g = np.arange(-n, n + 1) * dp
    pts = np.stack(np.meshgrid(*([g] * dim)), axis=-1).reshape(-1, dim)
    r = np.linalg.norm(pts, axis=1)
    s = sum(wendland_w(x, h, a) for x in r) * dp ** dim
    assert s == pytest.approx(1.0, abs=0.01)
    # the gradient sum vanishes by symmetry
    gsum = sum(wendland_f(x, h, a) * p for x, p in zip(r, pts)) * dp ** dim
    assert np.abs(gsum).max() < 1e-12
