"""2D tank at rest: water of depth H in a tank of width W, settling from a hydrostatic
initial density.

Reference: hydrostatics, P = rho0 g (H - z). summary.json reports, averaged over the last
quarter of the run, the pressure at mid-depth and at the deepest fluid layer (z = dp/2)
against rho0 g (H - z), the vertical force of the fluid on the tank against the weight of
the fluid (rho0 g H W per unit width), and the pressure noise (standard deviation of the
particle pressures about the hydrostatic line, in units of rho0 g H).
"""
import numpy as np

from sphdem import Box, Fluid, Scene, Tank
from sphdem.analytic import hydrostatic_pressure
from sphdem.fluid.eos import tait_pressure

PARAMS = {
    "H": (0.5, "water depth (m)"),
    "W": (0.5, "tank width (m)"),
    "n_depth": (30, "particles over the depth (H / dp)"),
    "t_end": (1.0, "end time (s)"),
    "wall": ("mdbc", "wall model: dbc or mdbc"),
    "wall_layers": (0, "wall particle layers; 0 = enough to cover 2h"),
    "diffusion": ("fourtakas", "density diffusion model"),
    "viscosity": ("laminar+artificial", "viscosity model"),
    "alpha": (0.01, "artificial viscosity coefficient"),
    "nu": (1e-6, "kinematic viscosity (m^2/s)"),
    "shifting": ("none", "shifting model"),
    "integrator": ("symplectic", "time integration scheme: symplectic or verlet"),
    "c0": (0.0, "sound speed (m/s); 0 = choose from the scene"),
    "U": (0.0, "velocity scale for c0 (m/s); 0 = sqrt(2 g H)"),
    "coefh": (1.0, "h = coefh sqrt(2) dp"),
    "g": (9.81, "gravity (m/s^2)"),
}


def build(p):
    H, W = p["H"], p["W"]
    s = Scene(dim=2, dp=H / p["n_depth"], coefh=p["coefh"], gravity=(0, 0, -p["g"]),
              fluid=Fluid(rho0=1000.0, nu=p["nu"], c0=p["c0"] or None))
    s.add_fluid(Box((0, 0, 0), (W, 0, H)))
    s.add_wall(Tank((0, 0, 0), (W, 0, 1.25 * H)), name="tank", model=p["wall"],
               layers=p["wall_layers"] or None)
    s.viscosity = p["viscosity"]
    s.artificial_alpha = p["alpha"]
    s.diffusion = p["diffusion"]
    s.shifting = p["shifting"]
    s.integrator = p["integrator"]
    s.velocity_scale = p["U"] or None
    s.t_end = p["t_end"]
    s.output_interval = p["t_end"] / 10
    s.probe_interval = p["t_end"] / 200
    dp = s.dp
    s.add_point_probe("mid", (W / 2, 0, H / 2))
    s.add_point_probe("bottom", (W / 2, 0, dp / 2))
    s.add_surface_tracker("surface", W / 2, width=W / 2)
    return s


def evaluate(run):
    p = run.case_params
    H, W, g, rho0 = p["H"], p["W"], p["g"], 1000.0
    dp = H / p["n_depth"]
    late = lambda series: series["t"] >= 0.75 * series["t"][-1]
    out = {"reference": "hydrostatics P = rho0 g (H - z); weight rho0 g H W"}
    for name, z in (("mid", H / 2), ("bottom", dp / 2)):
        s = run.probes[name]
        pm = float(np.nanmean(s["p_0"][late(s)]))
        pref = float(hydrostatic_pressure(z, rho0, g, H))
        out[f"pressure_{name}"] = pm
        out[f"pressure_{name}_ref"] = pref
        out[f"pressure_{name}_rel_error"] = (pm - pref) / pref
    f = run.probes["wall_forces"]
    fz = float(np.mean(f["tank_Fz"][late(f)]))
    weight = rho0 * g * H * W
    out["wall_force_z"] = fz
    out["weight"] = weight
    out["wall_force_rel_error"] = (-fz - weight) / weight
    z = run.fluid("pos")[:, 1]
    pr = tait_pressure(run.fluid("rho"), rho0, run.params.tait_b, run.params.gamma)
    deep = z < 0.8 * H
    out["pressure_noise"] = float(np.std(pr[deep] - hydrostatic_pressure(z[deep], rho0, g, H))
                                  / (rho0 * g * H))
    out["max_speed"] = float(np.abs(run.fluid("vel")).max())
    out["density_error_max"] = float(np.abs(run.fluid("rho") / rho0 - 1.0).max())
    return out
