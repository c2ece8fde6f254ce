"""Smoothing kernel: Wendland C2 in 2D and 3D (Wendland 1995; form and constants of
Dominguez et al. 2022, DualSPHysics), plus the resolution conventions that go with it.

All functions are small, pure and compiled; `h` is the smoothing length, support 2h.
"""
import math

from numba import njit


def smoothing_length(dp, coefh, dim):
    """h = coefh * sqrt(dim) * dp (DualSPHysics convention, METHOD.md section 1)."""
    return coefh * math.sqrt(dim) * dp


@njit(cache=True, inline="always")
def wendland_alpha(h, dim):
    """Normalisation: 7/(4 pi h^2) in 2D, 21/(16 pi h^3) in 3D."""
    if dim == 2:
        return 7.0 / (4.0 * math.pi * h * h)
    return 21.0 / (16.0 * math.pi * h * h * h)


@njit(cache=True, inline="always")
def wendland_w(r, h, alpha):
    """W(r) = alpha (1 - q/2)^4 (2q + 1), q = r/h <= 2."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return alpha * t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def wendland_f(r, h, alpha):
    """F(r) = (1/r) dW/dr = -5 alpha / h^2 (1 - q/2)^3, so grad_a W_ab = F r_ab."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return -5.0 * alpha / (h * h) * t * t * t
