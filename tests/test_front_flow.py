"""The finite-element reference for the belt surge's tip (validation/front_flow.py): the
steady Navier-Stokes flow inside a given free surface. Checked against what it must give:
the zero-flux film profile u = 3 z - 3 z^2/2 - 1 (depth 1, belt at -1) far from a
vertical nose, zero flux through every section, and, inside the lubrication surface of the
surge, the local zero-flux profile where the surface is nearly flat. Measured (spacing
0.05 h_N): film RMSE 0.048 % of U_b at 3 depths from the nose, 0.061 % at 1.5; flux
5e-4 U_b h_N; in the lubrication surface at Re = 1, 0.01 % at 5 h_N and 0.26 % at 1 h_N."""
import math
import os
import sys

import numpy as np
import pytest

pytest.importorskip("skfem")
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "validation"))
import front_flow  # noqa: E402


def film(z, depth=1.0):
    return 3.0 / depth ** 2 * (depth * z - 0.5 * z * z) - 1.0


def rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_flat_film_behind_a_vertical_nose():
    d, h = np.array([0.0, 0.001, 20.0]), np.array([0.0, 1.0, 1.0])
    basis, u, _ = front_flow.solve(d, h, reynolds=0.0, upstream=8.0, spacing=0.05, picard=0)
    z = (np.arange(50) + 0.5) / 50
    for x, tol in ((-3.0, 1e-3), (-1.5, 1.5e-3)):
        prof = front_flow.profile(basis, u, x, z)
        assert rms(prof, film(z)) < tol, (x, rms(prof, film(z)))
        # zero flux through the section (the inlet's film carries none)
        assert abs(prof.mean()) < 1.5e-3, (x, prof.mean())
    # the surface speed of the film is U_b / 2
    assert abs(front_flow.profile(basis, u, -4.0, np.array([0.999]))[0] - 0.5) < 2e-3


def test_lubrication_surface_keeps_the_zero_flux_profile():
    """Inside the thin-film surface d tan(theta) / h_N = artanh(H) - H (theta = 10 deg) at
    Re = 1: the parallel-flow profile where the surface is flat, within a few per mille
    1 h_N behind the tip."""
    theta = math.radians(10.0)
    H = np.linspace(1e-4, 0.999, 4000)
    d = (np.arctanh(H) - H) / math.tan(theta)
    basis, u, _ = front_flow.solve(d, H, reynolds=1.0, upstream=8.0, spacing=0.05)
    for dist, tol in ((5.0, 1e-3), (1.0, 6e-3)):
        depth = np.interp(dist, d, H)
        z = (np.arange(40) + 0.5) / 40 * depth * 0.98
        prof = front_flow.profile(basis, u, -dist, z)
        assert rms(prof, film(z, depth)) < tol, (dist, rms(prof, film(z, depth)))
