"""Tait equation of state (Monaghan 1994; Batchelor 1967): P = B[(rho/rho0)^gamma - 1],
B = c0^2 rho0 / gamma, and its inverse."""
import numpy as np
from numba import njit, prange


def tait_b(c0, rho0, gamma):
    return c0 * c0 * rho0 / gamma


@njit(cache=True, inline="always")
def tait_pressure(rho, rho0, b, gamma):
    return b * ((rho / rho0) ** gamma - 1.0)


@njit(cache=True, inline="always")
def tait_density(p, rho0, b, gamma):
    return rho0 * (1.0 + p / b) ** (1.0 / gamma)


@njit(cache=True, parallel=True)
def pressure_pass(rho, rho0, b, gamma, n_fluid, active, n_active, press, inv_rho):
    """Pressure and 1/rho of the fluid [0, n_fluid) and of the solids active[:n_active]
    (1/rho once per particle saves a division per pair in the pair pass)."""
    for i in prange(n_fluid + n_active):
        a = np.int64(i) if i < n_fluid else active[i - n_fluid]   # one integer type
        press[a] = tait_pressure(rho[a], rho0, b, gamma)
        inv_rho[a] = 1.0 / rho[a]


def density_from_pressure(p, rho0, b, gamma):
    return rho0 * (1.0 + np.asarray(p) / b) ** (1.0 / gamma)
