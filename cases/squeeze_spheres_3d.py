"""The 3D twin of squeeze_disks_2d: two spheres (or a sphere and a wall) squeezing the
fluid between them, the SPH squeeze force against lubrication theory, and the gap below
which the fluid stops resolving it (what grain_lubrication = 'squeeze' makes up for in 3D).

Set-up as squeeze_disks_2d (prescribed approach at V each along x, closed no-slip cubic
box of side `L_over_a` a, no gravity, Re = 2 V a / nu), with spheres of radius a. The box
is smaller (6 a against 12 a): 3D Stokes flow decays away from the pair, and the particle
count grows as its cube.

Reference: the leading term of the squeeze film between two spheres (the Reynolds equation
for the gap g + r^2 / 2a*; a* = a / 2 for equal spheres, a for a sphere and a plane), at
relative speed v (2V for two spheres, V for the wall)
  F_lub = 6 pi mu a*^2 v / g
which holds for g << a* (Cox & Brenner 1967; Jeffrey & Onishi 1984 give the next terms,
of relative order (g / a*) log(a* / g)). summary.json carries the same measures as
squeeze_disks_2d's.

    sphdem run cases/squeeze_spheres_3d.py --out runs/squeeze3d --set partner=wall
"""
import math
import os
import sys

import numpy as np

from sphdem import Box, Fluid, Scene, Tank
from sphdem.bodies import shapes

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import squeeze_disks_2d as planar  # noqa: E402  (the approach, its timing and its measures)

PARAMS = dict(planar.PARAMS, L_over_a=(6.0, "side of the closed cubic box / a"))
CASE_NAME = "squeeze_spheres_3d"


def lubrication_force(gap, astar, mu, v):
    """F_lub (module docstring) at surface gap `gap`, reduced radius astar, relative speed v."""
    return 6.0 * math.pi * mu * astar ** 2 * v / np.asarray(gap)


def build(p):
    geom = dp, a, L, nu, T = planar.geometry(p)
    s = Scene(dim=3, dp=dp, gravity=(0, 0, 0), fluid=Fluid(rho0=planar.RHO0, nu=nu, c0=p["c0"]))
    s.hydrostatic_gravity = (0.0, 0.0, 0.0)
    s.add_fluid(Box((0, 0, 0), (L, L, L)))
    s.add_wall(Tank((0, 0, 0), (L, L, L), closed=True), name="box")
    gap0 = p["gap_start_dp"] * dp
    mid = 0.5 * L
    if p["partner"] == "wall":
        s.add_grain(shapes.Sphere(a), density=planar.RHO0, position=(a + gap0, mid, mid),
                    velocity=(-p["V"], 0, 0), motion="prescribed", name="right")
    else:
        for name, sign in (("left", -1.0), ("right", 1.0)):
            s.add_grain(shapes.Sphere(a), density=planar.RHO0,
                        position=(mid + sign * (a + 0.5 * gap0), mid, mid),
                        velocity=(-sign * p["V"], 0, 0), motion="prescribed", name=name)
    return planar.close_box_run(s, p, geom)


def evaluate(run):
    return planar.squeeze_summary(run, planar.geometry(run.case_params), lubrication_force,
                                  1.0, "leading squeeze-film term of two spheres, 6 pi mu "
                                  "a*^2 (2V) / g, a* = a/2")
