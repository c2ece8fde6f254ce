"""2D Couette flow: fluid between a fixed plate at z = 0 and a plate at z = L that starts
moving at V0 along x at t = 0; periodic in x.

Reference: the Couette start-up series (Morris et al. 1997; sphdem.analytic.couette),
Re = V0 L / nu. summary.json reports the L-infinity and L2 errors (relative to V0) of
the layer-averaged profile at the final time and over the start-up.
"""
import os
import sys

from sphdem import Box, Fluid, Plane, Scene, SceneError
from sphdem.analytic import couette

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from poiseuille_2d import channel_report  # noqa: E402  (one profile measure for both)

PARAMS = {
    "Re": (1.0, "Reynolds number V0 L / nu"),
    "L": (1e-3, "gap between the plates (m)"),
    "nu": (1e-6, "kinematic viscosity (m^2/s)"),
    "n_gap": (20, "particles across the gap (L / dp)"),
    "n_length": (10, "particles along the periodic length"),
    "t_visc": (1.0, "end time in units of L^2 / nu"),
    "wall": ("mdbc", "wall model: dbc or mdbc"),
    "shifting": ("none", "shifting model"),
    "integrator": ("symplectic", "time integration scheme: symplectic or verlet"),
    "viscosity": ("laminar", "viscosity model: laminar or laminar_renormalised"),
    "diffusion": ("fourtakas", "density diffusion model"),
    "c0": (0.0, "sound speed (m/s); 0 = choose from the scene"),
    "coefh": (1.0, "h = coefh sqrt(2) dp"),
    "frames": (10, "number of output frames"),
    "top": ("moving", "top wall: moving (translates along the periodic x) or belt (its "
                      "surface slides at V0, its particles stay in place)"),
}


def v0(p):
    return p["Re"] * p["nu"] / p["L"]


def build(p):
    L, nu = p["L"], p["nu"]
    dp = L / p["n_gap"]
    lx = p["n_length"] * dp
    s = Scene(dim=2, dp=dp, coefh=p["coefh"], gravity=(0, 0, 0),
              fluid=Fluid(rho0=1000.0, nu=nu, c0=p["c0"] or None))
    s.set_periodic("x", 0.0, lx)
    s.add_fluid(Box((0, 0, 0), (lx, 0, L)))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (lx, 0, 0)), name="bottom",
               model=p["wall"])
    if p["top"] not in ("moving", "belt"):
        raise SceneError(f"top={p['top']!r}: use 'moving' or 'belt'")
    motion = {("velocity" if p["top"] == "moving" else "surface_velocity"): (v0(p), 0, 0)}
    s.add_wall(Plane((0, 0, L), (0, 0, -1), (0, 0, L), (lx, 0, L)), name="top",
               model=p["wall"], **motion)
    s.length_scale = L
    s.shifting = p["shifting"]
    s.integrator = p["integrator"]
    s.viscosity = p["viscosity"]
    s.diffusion = p["diffusion"]
    s.t_end = p["t_visc"] * L * L / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 50
    s.add_line_probe("gap", (lx / 2, 0, 0.5 * dp), (lx / 2, 0, L - 0.5 * dp), p["n_gap"])
    s.add_layer_probe("layers", 0.0, L, p["n_gap"], axis="z")
    return s


def evaluate(run):
    p = run.case_params
    out = {"reference": "Couette start-up series (Morris et al. 1997)"}
    out.update(channel_report(run, lambda z, t: couette(z, t, v0(p), p["nu"], p["L"]), v0(p)))
    return out
