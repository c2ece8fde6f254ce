"""2D uniform viscous film down a slope: a layer of depth h_N on a no-slip bed, periodic
along the slope, gravity rotated by theta (g = g (sin theta, 0, -cos theta)), free surface
on top, started from rest.

Reference: the Nusselt film, u(z) = (g sin(theta)/nu)(h_N z - z^2/2), surface speed
g sin(theta) h_N^2 / (2 nu), Re = u_mean h_N / nu with u_mean = g sin(theta) h_N^2/(3 nu)
(sphdem.analytic.nusselt_film), reached from rest as the lower half of a plane Poiseuille
start-up 2 h_N wide (the free surface is its shear-free mid-plane; Morris et al. 1997's
series). nu is chosen from Re, theta and h_N. summary.json reports the surface velocity
error and the L-infinity / L2 errors of the layer-averaged profile (relative to the
surface speed) against that start-up solution at the run's end time (at the default
t_visc = 4 it is within 5.4e-5 of the steady film; at the former 1.5 it was still 2.5 %
short, which hid an SPH film running fast: the former defaults, plain operator and Skillen
shifting, were +2.5 % against the start-up there and +3.8 % at steady state), and the
steady-film errors too.

Defaults, measured at steady state (surface speed error at h_N/dp = 10 / 20 / 40):
laminar_renormalised without shifting +0.95 / +0.54 / +0.49 %; the plain Morris operator
+1.7 / +1.5 / +1.5 % (its lattice shortfall at h = sqrt(2) dp does not shrink with dp);
Skillen shifting on top +5.5 / +3.8 / +2.5 % (plain) and +3.6 / +1.9 / +0.85 %
(renormalised): shifting costs the film accuracy, so it is off here.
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
    "t_visc": (4.0, "end time in units of h_N^2 / nu (start-up within 5.4e-5 of steady)"),
    "wall": ("mdbc", "bed wall model"),
    "slip": ("noslip", "wall no-slip image: noslip (mirror) or noslip_quadratic"),
    "shifting": ("none", "shifting model: none, skillen (time-consistent) or lind"),
    "integrator": ("symplectic", "time integration scheme: symplectic or verlet"),
    "diffusion": ("fourtakas", "density diffusion model"),
    "g": (9.81, "gravity (m/s^2)"),
    "coefh": (1.0, "h = coefh sqrt(2) dp"),
    "viscosity": ("laminar_renormalised", "viscous operator: laminar_renormalised or "
                                          "laminar (Morris / Lo & Shao)"),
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
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (lx, 0, 0)), name="bed", model=p["wall"],
               slip=p["slip"])
    s.domain = ((0, 0, -hn), (lx, 0, 3 * hn))
    s.velocity_scale = us
    s.length_scale = hn
    s.shifting = p["shifting"]
    s.integrator = p["integrator"]
    s.diffusion = p["diffusion"]
    s.viscosity = p["viscosity"]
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
    t = run.state.time
    pos = run.fluid("pos")
    zm, um = layer_profile(pos[:, 1], run.fluid("vel")[:, 0], dp)
    inside = zm < hn
    zm, um = zm[inside], um[inside]
    uref = nusselt_film(zm, ga, nu, hn, t)
    linf, l2 = profile_errors(um, uref, us)
    linf_steady, _ = profile_errors(um, nusselt_film(zm, ga, nu, hn), us)
    top = pos[:, 1] > pos[:, 1].max() - 0.5 * dp
    u_top = float(run.fluid("vel")[top, 0].mean())
    u_top_ref = float(nusselt_film(pos[top, 1].mean(), ga, nu, hn, t))
    return {
        "reference": "Nusselt film u = (g sin(theta)/nu)(h z - z^2/2), started from rest "
                     "(half of a Poiseuille start-up 2 h wide) at the run's end time",
        "nu": nu, "surface_speed_ref": us,
        "surface_velocity": u_top, "surface_velocity_ref": u_top_ref,
        "surface_velocity_rel_error": (u_top - u_top_ref) / us,
        "linf_error_rel": linf, "l2_error_rel": l2,
        "startup_left": float(1.0 - nusselt_film(hn, ga, nu, hn, t) / us),
        "linf_error_rel_steady": linf_steady,
        "film_depth": float(pos[:, 1].max() + 0.5 * dp),
        "profile_z": zm.tolist(), "profile_u": um.tolist(), "profile_ref": uref.tolist(),
    }
