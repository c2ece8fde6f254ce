"""Analytical and published references the cases are measured against (METHOD.md
section 10), and the small measurement helpers that compare a run with them."""
import os

import numpy as np


def poiseuille(z, t, force, nu, gap, nterms=200):
    """Plane Poiseuille start-up between plates at z = 0 and z = gap, driven from rest by
    the body force `force` (Morris et al. 1997, eq. 23)."""
    z = np.asarray(z, float)
    u = force * z * (gap - z) / (2.0 * nu)
    if np.isinf(t):
        return u
    for n in range(nterms):
        k = 2 * n + 1
        u -= (4.0 * force * gap ** 2 / (nu * np.pi ** 3 * k ** 3)
              * np.sin(k * np.pi * z / gap) * np.exp(-(k * np.pi) ** 2 * nu * t / gap ** 2))
    return u


def couette(z, t, v0, nu, gap, nterms=400):
    """Couette start-up: plate at z = gap set moving at v0 at t = 0 (Morris et al. 1997)."""
    z = np.asarray(z, float)
    u = v0 * z / gap
    if np.isinf(t):
        return u
    for n in range(1, nterms + 1):
        u += (2.0 * v0 / (n * np.pi) * (-1) ** n * np.sin(n * np.pi * z / gap)
              * np.exp(-nu * n ** 2 * np.pi ** 2 * t / gap ** 2))
    return u


def nusselt_film(z, g_along, nu, depth, t=np.inf):
    """Uniform viscous film of `depth` on a slope (Nusselt): u = (g sin(theta)/nu)(h z - z^2/2);
    at a finite t, its start-up from rest: the free surface is the mid-plane of a plane
    Poiseuille channel 2 depth wide (zero shear there), so the film is that channel's lower
    half (Morris et al. 1997's series). The slowest mode decays as exp(-pi^2 nu t / (4 h^2)):
    at t = 1.5 h^2 / nu the surface is still 2.5 % short of its steady speed."""
    z = np.asarray(z, float)
    if np.isinf(t):
        return g_along / nu * (depth * z - 0.5 * z ** 2)
    return poiseuille(z, t, g_along, nu, 2.0 * depth)


def hydrostatic_pressure(z, rho0, g, height):
    return rho0 * g * (height - np.asarray(z, float))


def martin_moyce(path=None):
    """Martin & Moyce (1952) surge front, aspect 2: dict series -> (T, Z) arrays."""
    if path is None:
        here = os.path.dirname(os.path.abspath(__file__))
        candidates = [os.path.join(here, "..", "cases", "reference", "dambreak_martin_moyce_1952.csv"),
                      os.path.join(here, "..", "..", "shared", "reference", "dambreak_martin_moyce_1952.csv")]
        path = next((c for c in candidates if os.path.exists(c)), candidates[0])
    out = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or line.startswith("series") or not line.strip():
                continue
            s, t, z = line.strip().split(",")
            out.setdefault(s, ([], []))
            out[s][0].append(float(t))
            out[s][1].append(float(z))
    return {k: (np.array(v[0]), np.array(v[1])) for k, v in out.items()}, os.path.abspath(path)


def layer_profile(z, u, dp, z0=0.0):
    """Mean of u over each particle layer [z0 + i dp, z0 + (i+1) dp): returns (z_mid, mean).
    Averaging along the periodic direction removes particle noise, not bias."""
    z = np.asarray(z, float)
    idx = np.floor((z - z0) / dp).astype(int)
    keys = np.unique(idx)
    zm = z0 + (keys + 0.5) * dp
    um = np.array([u[idx == k].mean() for k in keys])
    return zm, um


def profile_errors(u_sim, u_ref, scale):
    """L-infinity and L2 errors of a profile relative to `scale` (e.g. u_max)."""
    e = np.asarray(u_sim) - np.asarray(u_ref)
    return float(np.max(np.abs(e)) / scale), float(np.sqrt(np.mean(e ** 2)) / scale)


def krieger_dougherty(phi, phi_m=0.82, intrinsic=2.0):
    """Relative viscosity (1 - phi/phi_m)^(-[eta] phi_m) (Krieger & Dougherty 1959);
    [eta] = 2 for disks, 2.5 for spheres."""
    return (1.0 - np.asarray(phi, float) / phi_m) ** (-intrinsic * phi_m)


def confined_krieger_dougherty(phi, width_over_d, phi_m=0.82, intrinsic=2.0, n=None):
    """(flux-based, centreline-based) relative viscosity of plane Poiseuille flow of a
    disk suspension (2D) of mean area fraction phi between plates width_over_d diameters
    apart, whose local viscosity is Krieger & Dougherty's at the local area fraction
    phi(y), with the disk centres spread uniformly over [a, W - a]: a disk cannot come
    closer to a plate than its radius a, so phi(y) rises from 0 at the plates over 2a
    (the chord coverage of the centres, scaled to the mean phi). The depleted layers sit
    where the shear is largest, so a flux-based mu_r = Q0/Q falls below the bulk
    value (Vand 1948's wall effect): at W = 10 D, 1.19 / 1.43 / 1.75 / 2.19 / 2.79 at
    phi = 0.1 ... 0.5 against 1.24 / 1.58 / 2.11 / 3.00 / 4.68 in bulk."""
    a = 0.5 / width_over_d            # radius in units of W
    # at least 20 points across a radius (the trapezoid rule's error ~ 1/n^2)
    y = np.linspace(0.0, 1.0, n or max(4001, int(40 * width_over_d) + 1))

    def chord_integral(s):            # int_0^s 2 sqrt(a^2 - t^2) dt, s clipped to [-a, a]
        s = np.clip(s, -a, a)
        return s * np.sqrt(a * a - s * s) + a * a * np.arcsin(s / a)

    cover = chord_integral(y - a) - chord_integral(y - 1.0 + a)
    local = phi * cover / np.trapezoid(cover, y)
    if local.max() >= phi_m:
        raise ValueError(f"phi = {phi} in a {width_over_d} D channel reaches phi_m = {phi_m} "
                         f"locally ({local.max():.3f}); no Krieger-Dougherty viscosity there")
    mu = krieger_dougherty(local, phi_m, intrinsic)
    # tau = G (y - 1/2) with G = 1, mu0 = 1: du/dy = -(y - 1/2) / mu, u(0) = 0
    dudy = -(y - 0.5) / mu
    u = np.concatenate([[0.0], np.cumsum(0.5 * (dudy[1:] + dudy[:-1]) * np.diff(y))])
    flux = np.trapezoid(u, y)
    return float((1.0 / 12.0) / flux), float((1.0 / 8.0) / u.max())
