"""3D sphere settling at low Reynolds number in a triply periodic cube: a simple cubic array
of settling spheres, compared with Stokes drag corrected for the periodic images.

Set-up and why. A cube of side L = `L_over_a` a, periodic along x, y and z, holds one
sphere of radius a (`n_radius` particles across it) at its centre: the unit cell of a simple
cubic array of spheres of volume fraction phi = (4/3) pi a^3 / L^3. There are no walls, so
there is no wall shear to take momentum (the trouble of a periodic column between walls,
see cases/settling_disk_2d.py): with zero net external force the whole cell's momentum
stays zero and the flow settles to the steady sedimentation of the array. A periodic
column cannot hold a hydrostatic pressure, so a uniform body force on the fluid stands for
the mean pressure gradient of the suspension: f = g (M_fluid + M_sphere) / (M_fluid + rho0 V)
upward (from the fluid mass this resolution actually lays), the sphere gets gravity plus
Archimedes' share rho0 V f (sphdem gives a grain rho0 V f of the body force f), and the net
external force on the cell is zero. A closed cylinder of radius R with the sphere on its
axis (the Haberman & Sayre 1958 wall factor) would need the fall plus two end margins of
1.5 cylinder diameters, about 6 pi R^3 of fluid: 2.4 times this cube's particles at
R = 4a (wall factor 1.98), 7.6 times at R = 5.9a (1.53, the factor of the cube here).

Reference: the drag on each sphere of a simple cubic array in Stokes flow (Hasimoto 1959,
J. Fluid Mech. 5:317, with the higher terms of Sangani & Acrivos 1982, Int. J. Multiphase
Flow 8:343):
  F = 6 pi mu a U K,   1 / K = 1 - 1.7601 c + phi - 1.5593 phi^2 + 3.9799 phi^(8/3)
                                 - 3.0734 phi^(10/3),   c = phi^(1/3),
with U the mean (superficial) velocity of the fluid relative to the spheres; it gives Zick &
Homsy's (1982) K = 2.008 at phi = 0.027 to 0.01 %. F is the buoyant weight
(rho_s - rho0) V g (the weight less the mean pressure gradient of the suspension, which
carries the rest), so the reference is
  U_ref = (rho_s - rho0) (4/3) pi a^3 g / (6 pi mu a K),
and the measured U is the settling velocity relative to the zero-volume-flux frame,
(1 - phi) (U_sphere - <u_fluid>), with <u_fluid> the mean fluid particle velocity (a layer
probe over the cell; momentum conservation makes it -M_sphere U_sphere / M_fluid, also
reported). Defining U as U_sphere - <u_fluid> instead changes it by phi (0.8 % at L = 8a).
The viscosity is chosen for a target Reynolds number Re = 2 a U_ref / nu; c0 is chosen by
sphdem from scene.velocity_scale = 2 U_ref (the viscous criterion of Morris et al. 1997).

Lind et al. (2012) shifting by default: without it the fluid particles within dp of the
moving sphere's surface thin out (20 % fewer by the end at a/dp = 3) and U creeps up
without settling (+2.2 % over the last 40 % of the run; with shifting +0.06 %).

The disturbance of a periodic cell decays like exp(-4 pi^2 nu t / L^2) (the lowest Fourier
mode), time constant 0.025 L^2 / nu; the run lasts `t_visc` L^2 / nu (0.25: ten time
constants) and U is the mean over its last `average` fraction. summary.json:
`terminal_velocity`, `reference_velocity`, `terminal_rel_error`, `hasimoto_K`, `phi`,
`reynolds_measured`, `lateral_drift_dp`.

Measured (validation/grains.py, one thread on a 2-core VM): +3.4 % at a/dp = 3 (13.8k
particles, 70 s), +5.0 % at a/dp = 4 (32.8k particles, 4.4 min).

    sphdem run cases/settling_sphere_3d.py --out runs/sphere --quiet --threads 1
"""
import math

import numpy as np

from sphdem import Box, Fluid, Scene
from sphdem.bodies import shapes

PARAMS = {
    "n_radius": (4, "particles across the sphere radius (a / dp)"),
    "a": (1e-3, "sphere radius (m)"),
    "density_ratio": (1.5, "rho_s / rho0"),
    "Re": (0.1, "target Reynolds number 2 a U / nu (sets nu)"),
    "L_over_a": (8.0, "side of the periodic cube / a"),
    "t_visc": (0.25, "end time in units of L^2 / nu"),
    "average": (0.4, "fraction of the run at its end over which U is averaged"),
    "g": (9.81, "gravity (m/s^2)"),
    "shifting": ("lind", "shifting model (module docstring: why Lind)"),
    "frames": (5, "number of output frames"),
}
CASE_NAME = "settling_sphere_3d"
RHO0 = 1000.0


def hasimoto_k(phi):
    """Drag factor K = F / (6 pi mu a U) of a simple cubic array of spheres (Hasimoto 1959;
    terms to phi^(10/3) from Sangani & Acrivos 1982)."""
    c = phi ** (1.0 / 3.0)
    return 1.0 / (1.0 - 1.7601 * c + phi - 1.5593 * phi ** 2 + 3.9799 * phi ** (8.0 / 3.0)
                  - 3.0734 * phi ** (10.0 / 3.0))


def geometry(p):
    """(dp, L, phi): spacing, cube side (a whole number of dp), volume fraction."""
    dp = p["a"] / p["n_radius"]
    L = round(p["L_over_a"] * p["a"] / dp) * dp
    return dp, L, 4.0 / 3.0 * math.pi * p["a"] ** 3 / L ** 3


def reference(p):
    """(nu, U, K): the viscosity giving the target Re, the reference settling velocity and
    the drag factor of the array."""
    a, g = p["a"], p["g"]
    _, _, phi = geometry(p)
    k = hasimoto_k(phi)
    # U = (rho_r - 1) (2/9) a^2 g / (nu K) and Re = 2 a U / nu
    excess = (p["density_ratio"] - 1.0) * 2.0 / 9.0 * a * a * g / k     # = nu U
    nu = math.sqrt(2.0 * a * excess / p["Re"])
    return nu, excess / nu, k


def build(p):
    from sphdem.build import build as build_scene
    a = p["a"]
    nu, u_ref, _ = reference(p)
    dp, L, _ = geometry(p)
    s = Scene(dim=3, dp=dp, gravity=(0, 0, -p["g"]), fluid=Fluid(rho0=RHO0, nu=nu))
    for axis in "xyz":
        s.set_periodic(axis, 0.0, L)
    s.add_fluid(Box((0, 0, 0), (L, L, L)))
    s.add_grain(shapes.Sphere(a), density=p["density_ratio"] * RHO0,
                position=(0.5 * L, 0.5 * L, 0.5 * L), name="sphere")
    s.velocity_scale = 2.0 * u_ref
    s.length_scale = a
    s.shifting = p["shifting"]
    s.t_end = p["t_visc"] * L * L / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 200
    s.add_layer_probe("fluid_mean", 0.0, L, 1)
    # the body force that takes the whole cell's weight (module docstring), from the fluid
    # mass this resolution actually lays
    _, _, info = build_scene(s)
    fluid_mass = info["n_fluid"] * RHO0 * dp ** 3
    volume = 4.0 / 3.0 * math.pi * a ** 3
    sphere_mass = p["density_ratio"] * RHO0 * volume
    s.body_force = np.array([0.0, 0.0, p["g"] * (fluid_mass + sphere_mass)
                             / (fluid_mass + RHO0 * volume)])
    return s


def evaluate(run):
    p = run.case_params
    nu, u_ref, k = reference(p)
    dp, L, phi = geometry(p)
    g = run.grains["sphere"]
    t, us = g["time"], -g["vel"][:, 2]
    late = t >= t[-1] * (1.0 - p["average"])
    u_sphere = float(us[late].mean())
    fm = run.probes["fluid_mean"]
    late_f = fm["t"] >= t[-1] * (1.0 - p["average"])
    u_fluid = float(-fm["uz_0"][late_f].mean())
    n_fluid = run.info["n_fluid"]
    volume = 4.0 / 3.0 * math.pi * p["a"] ** 3
    u_fluid_momentum = -p["density_ratio"] * volume / (n_fluid * dp ** 3) * u_sphere
    u = (1.0 - phi) * (u_sphere - u_fluid)
    tl = t[late]
    slope = np.polyfit(tl - tl[0], us[late], 1)[0] if late.sum() > 2 else 0.0
    return {"reference": "Stokes drag of a simple cubic array of spheres (Hasimoto 1959, "
                         "Sangani & Acrivos 1982)",
            "phi": phi, "hasimoto_K": k, "nu": nu,
            "stokes_velocity_unbounded": u_ref * k,
            "sphere_velocity": u_sphere, "fluid_mean_velocity": u_fluid,
            "fluid_mean_velocity_momentum": u_fluid_momentum,
            "terminal_velocity": u, "reference_velocity": u_ref,
            "terminal_rel_error": abs(u - u_ref) / u_ref,
            "terminal_signed_error": (u - u_ref) / u_ref,
            "window_velocity_drift": float(slope * (tl[-1] - tl[0]) / u_ref),
            "velocity_spread_late": float(us[late].std() / u_ref),
            "reynolds_measured": 2.0 * p["a"] * u / nu,
            "lateral_drift_dp": float(np.linalg.norm(g["centre"][-1, :2] - g["centre"][0, :2])
                                      / dp)}
