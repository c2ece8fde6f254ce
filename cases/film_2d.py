"""2D uniform viscous film down a slope: a layer of depth h_N on a no-slip bed, periodic
along the slope, gravity rotated by theta (g = g (sin theta, 0, -cos theta)), free surface
on top, started from rest.

Reference: the Nusselt film, u(z) = (g sin(theta)/nu)(h_N z - z^2/2), surface speed
g sin(theta) h_N^2 / (2 nu), Re = u_mean h_N / nu with u_mean = g sin(theta) h_N^2/(3 nu)
(sphdem.analytic.nusselt_film). nu is chosen from Re, theta and h_N. summary.json reports
the surface velocity error and the L-infinity / L2 errors of the layer-averaged profile
(relative to the surface speed) at the end, and the start-up errors are not compared (the
film start-up has no closed form).
"""
import math

import numpy as np

from sphdem import Box, Fluid, Plane, Scene
from sphdem.analytic import layer_profile, nusselt_film, profile_errors

PARAMS = {
    "Re": (1.0, "film Reynolds number u_mean h_N / nu"),
    "theta_deg": (10.0, "slope angle (degrees)"),
    "depth": (0.01, "film depth h_N (m)"),
    "n_depth": (20, "particles across the film (h_N / dp)"),
    "n_length": (12, "particles along the periodic length"),
    "t_visc": (1.5, "end time in units of h_N^2 / nu"),
    "wall": ("mdbc", "bed wall model"),
    "shifting": ("skillen", "shifting model: skillen (time-consistent), lind or none"),
    "integrator": ("symplectic", "time integration scheme: symplectic or verlet"),
    "diffusion": ("fourtakas", "density diffusion model"),
    "g": (9.81, "gravity (m/s^2)"),
    "coefh": (1.0, "h = coefh sqrt(2) dp"),
    "frames": (10, "number of output frames"),
}


def film(p):
    """(g sin theta, nu, surface speed)."""
    th = math.radians(p["theta_deg"])
    ga = p["g"] * math.sin(th)
    # Re = u_mean h / nu = g sin(theta) h^3 / (3 nu^2)
    nu = math.sqrt(ga * p["depth"] ** 3 / (3.0 * p["Re"]))
    return ga, nu, ga * p["depth"] ** 2 / (2.0 * nu)


def build(p):
    hn = p["depth"]
    dp = hn / p["n_depth"]
    lx = p["n_length"] * dp
    th = math.radians(p["theta_deg"])
    ga, nu, us = film(p)
    s = Scene(dim=2, dp=dp, coefh=p["coefh"],
              gravity=(p["g"] * math.sin(th), 0, -p["g"] * math.cos(th)),
              fluid=Fluid(rho0=1000.0, nu=nu))
    s.set_periodic("x", 0.0, lx)
    s.add_fluid(Box((0, 0, 0), (lx, 0, hn)))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (lx, 0, 0)), name="bed", model=p["wall"])
    s.domain = ((0, 0, -hn), (lx, 0, 3 * hn))
    s.velocity_scale = us
    s.length_scale = hn
    s.shifting = p["shifting"]
    s.integrator = p["integrator"]
    s.diffusion = p["diffusion"]
    s.t_end = p["t_visc"] * hn * hn / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 50
    s.add_layer_probe("layers", 0.0, hn, p["n_depth"], axis="z")
    s.add_surface_tracker("surface", lx / 2, width=lx)
    return s


def evaluate(run):
    p = run.case_params
    hn = p["depth"]
    dp = hn / p["n_depth"]
    ga, nu, us = film(p)
    pos = run.fluid("pos")
    zm, um = layer_profile(pos[:, 1], run.fluid("vel")[:, 0], dp)
    inside = zm < hn
    zm, um = zm[inside], um[inside]
    uref = nusselt_film(zm, ga, nu, hn)
    linf, l2 = profile_errors(um, uref, us)
    top = pos[:, 1] > pos[:, 1].max() - 0.5 * dp
    u_top = float(run.fluid("vel")[top, 0].mean())
    u_top_ref = float(nusselt_film(pos[top, 1].mean(), ga, nu, hn))
    return {
        "reference": "Nusselt film u = (g sin(theta)/nu)(h z - z^2/2)",
        "nu": nu, "surface_speed_ref": us,
        "surface_velocity": u_top, "surface_velocity_ref": u_top_ref,
        "surface_velocity_rel_error": (u_top - u_top_ref) / us,
        "linf_error_rel": linf, "l2_error_rel": l2,
        "film_depth": float(pos[:, 1].max() + 0.5 * dp),
        "profile_z": zm.tolist(), "profile_u": um.tolist(), "profile_ref": uref.tolist(),
    }
