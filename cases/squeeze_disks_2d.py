"""Two 2D disks (or a disk and a wall) squeezing the fluid between them: the SPH squeeze
force against lubrication theory, and the gap below which the fluid stops resolving it
(what grain_lubrication = 'squeeze' makes up for).

Set-up. `partner` = 'disk': two disks of radius a, prescribed to approach each other
along x at V each (relative speed 2V), in a closed no-slip box of side `L_over_a` a filled
with fluid at rest, no gravity; 'wall': one disk approaching the box's left wall (mDBC,
no-slip) at V, its centre at mid-height. From a surface gap `gap_start_dp` dp to
`gap_end_dp` dp. The viscosity is set by the Reynolds number of the approach,
Re = 2 V a / nu (small: the film is Stokes flow). The fluid's force on the moving disk
(the right one) along x is sampled through the run.

Reference: the leading term of the squeeze film between two cylinders (the Reynolds
equation for the gap g + x^2 / 2a*; a* = a / 2 for equal disks, a for a disk and a
plane), per unit length at relative speed v (2V for two disks, V for the wall)
  F_lub = 3 sqrt(2) pi mu a*^(3/2) g^(-3/2) v
which holds for g << a*; at larger gaps the outer flow adds to it (in a box it depends on
the box: 2D Stokes flow has no free-space drag), so there the SPH force is above F_lub.
Below some gap the SPH fluid can no longer hold the film (fewer than ~2 particles across
it): its force stops growing and saturates while F_lub grows without bound. summary.json:
`saturation_force_over_lub` (the SPH force at the smallest gaps over F_lub there),
`saturation_gap_dp` (the gap where F_lub equals the saturated SPH force), the ratio
F_sph / F_lub at gaps of 0.5-4 dp, and the density excursion in the gap against the
weak compressibility's 1 % (`max_density_rise`), since a gap pressure near rho0 c0^2
would limit the force by compressibility instead of resolution (hence `c0`).

    sphdem run cases/squeeze_disks_2d.py --out runs/squeeze --set n_radius=8
"""
import math

import numpy as np

from sphdem import Box, Fluid, Scene, Tank
from sphdem.bodies import shapes

PARAMS = {
    "n_radius": (4, "particles across the disk radius (a / dp)"),
    "dp": (0.005, "particle spacing (m)"),
    "Re": (0.02, "Reynolds number of the approach 2 V a / nu"),
    "V": (5e-4, "approach speed of each disk (m/s); nu follows from Re"),
    "c0": (0.5, "sound speed (m/s): gap pressure over rho0 c0^2 is reported"),
    "L_over_a": (12.0, "side of the closed box / a"),
    "gap_start_dp": (4.0, "surface gap at t = 0 (dp)"),
    "gap_end_dp": (0.1, "surface gap at the end (dp)"),
    "partner": ("disk", "what the disk approaches: 'disk' (its like) or 'wall'"),
    "samples": (400, "force samples over the run"),
}
CASE_NAME = "squeeze_disks_2d"
RHO0 = 1000.0
GAPS_DP = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0)


def geometry(p):
    dp = p["dp"]
    a = p["n_radius"] * dp
    L = round(p["L_over_a"] * p["n_radius"]) * dp
    nu = 2.0 * p["V"] * a / p["Re"]
    if p["partner"] not in ("disk", "wall"):
        raise ValueError(f"partner={p['partner']!r}: 'disk' or 'wall'")
    T = (p["gap_start_dp"] - p["gap_end_dp"]) * dp / pair(p, a)[1]
    return dp, a, L, nu, T


def lubrication_force(gap, astar, mu, v):
    """F_lub (module docstring) at surface gap `gap`, reduced radius astar, relative speed v."""
    return 3.0 * math.sqrt(2.0) * math.pi * mu * astar ** 1.5 * np.asarray(gap) ** -1.5 * v


def pair(p, a):
    """(a*, relative speed) of the squeezed pair."""
    if p["partner"] == "wall":
        return a, p["V"]
    return 0.5 * a, 2.0 * p["V"]


def build(p):
    dp, a, L, nu, T = geometry(p)
    s = Scene(dim=2, dp=dp, gravity=(0, 0, 0), fluid=Fluid(rho0=RHO0, nu=nu, c0=p["c0"]))
    s.hydrostatic_gravity = (0.0, 0.0, 0.0)
    s.add_fluid(Box((0, 0, 0), (L, 0, L)))
    s.add_wall(Tank((0, 0, 0), (L, 0, L), closed=True), name="box")
    gap0 = p["gap_start_dp"] * dp
    if p["partner"] == "wall":
        s.add_grain(shapes.Disk(a), density=RHO0, position=(a + gap0, 0, 0.5 * L),
                    velocity=(-p["V"], 0, 0), motion="prescribed", name="right")
    else:
        for name, sign in (("left", -1.0), ("right", 1.0)):
            s.add_grain(shapes.Disk(a), density=RHO0,
                        position=(0.5 * L + sign * (a + 0.5 * gap0), 0, 0.5 * L),
                        velocity=(-sign * p["V"], 0, 0), motion="prescribed", name=name)
    return close_box_run(s, p, (dp, a, L, nu, T))


def close_box_run(s, p, geom):
    """The domain around the closed box (2h of room for its walls' particles), the scales
    c0 is chosen from, and the run's length and sampling."""
    dp, a, L, nu, T = geom
    room = math.ceil(2.0 * s.h / dp) * dp + 2.0 * s.h
    across = (-room, L + room) if s.dim == 3 else (0.0, 0.0)
    s.domain = ((-room, across[0], -room), (L + room, across[1], L + room))
    s.velocity_scale = 2.0 * p["V"]
    s.length_scale = a
    s.t_end = T
    s.output_interval = T / 4
    s.probe_interval = T / p["samples"]
    return s


def evaluate(run):
    return squeeze_summary(run, geometry(run.case_params), lubrication_force, 1.5,
                           "leading squeeze-film term of two cylinders, 3 sqrt(2) pi mu "
                           "a*^1.5 g^-1.5 (2V), a* = a/2")


def squeeze_summary(run, geom, law, exponent, reference):
    """summary.json of a squeeze run (this case's or its 3D twin's): the right grain's
    force from the fluid against `law`(gap, a*, mu, v), which grows as gap^-exponent."""
    p = run.case_params
    dp, a, L, nu, T = geom
    mu = RHO0 * nu
    astar, v = pair(p, a)
    g = run.grains["right"]
    t = g["time"]
    gap = p["gap_start_dp"] * dp - v * t
    force = g["force"][:, 0]          # the fluid pushes the right grain to +x
    # leave out the start-up transient (the fluid set in motion over ~a^2 / nu)
    settled = t > min(0.05 * T, 0.5 * a * a / nu)
    gap, force, t = gap[settled], force[settled], t[settled]
    lub = law(gap, astar, mu, v)
    order = np.argsort(gap)
    ratio_at = {f"{x:g}": float(np.interp(x * dp, gap[order], (force / lub)[order]))
                for x in GAPS_DP if gap.min() <= x * dp <= gap.max()}
    smallest = gap < gap.min() + 0.25 * dp
    f_sat = float(force[smallest].mean())
    # law(g_s) = f_sat
    g_sat = (float(law(1.0, astar, mu, v)) / f_sat) ** (1.0 / exponent)
    rho = run.stepper.state.arrays["rho"][run.stepper.state.arrays["kind"] == 0]
    return {
        "reference": reference,
        "nu": nu, "a": a, "astar": astar, "mu": mu, "t_end": T,
        "gap_dp": (gap / dp).tolist(), "force": force.tolist(), "force_lub": lub.tolist(),
        "ratio_at_gap_dp": ratio_at,
        "saturation_force": f_sat,
        "saturation_force_over_mu_v_astar_over_dp": f_sat / (mu * v * astar / dp),
        "saturation_gap_dp": g_sat / dp,
        "smallest_gap_dp": float(gap.min() / dp),
        "saturation_force_over_lub": float(f_sat / law(gap[smallest], astar, mu, v).mean()),
        "max_density_rise": float(rho.max() / RHO0 - 1.0),
    }
