"""2D dam break, water column of width L and height 2L (aspect n^2 = 2) released on a dry
bed in a tank.

Reference: Martin & Moyce (1952), Phil. Trans. R. Soc. A 244:312, Fig. 3: surge-front
position Z = x/L against T = t sqrt(2g/L) (cases/reference/dambreak_martin_moyce_1952.csv,
both column widths). summary.json reports the relative front error at every reference
point with Z <= Z_compare. Known bias: the experiment's gate opening delays the early
front, so SPH (like every gate-free model) runs slightly ahead at small T.
"""
import math

import numpy as np

from sphdem import Box, Fluid, Scene, Tank
from sphdem.analytic import martin_moyce

PARAMS = {
    "L": (0.05715, "column width (m); 2.25 in as in Martin & Moyce"),
    "aspect": (2.0, "column height / width"),
    "n_width": (40, "particles across the column width (L / dp)"),
    "tank_length": (5.0, "tank length in units of L"),
    "tank_height": (2.5, "tank wall height in units of L"),
    "T_end": (3.0, "end time in units of sqrt(L / 2g)"),
    "Z_compare": (3.0, "compare with the reference up to this front position Z"),
    "wall": ("mdbc", "wall model: dbc or mdbc"),
    "wall_layers": (0, "wall particle layers; 0 = enough to cover 2h"),
    "viscosity": ("laminar+artificial", "viscosity model"),
    "alpha": (0.01, "artificial viscosity coefficient"),
    "nu": (1e-6, "kinematic viscosity (m^2/s)"),
    "diffusion": ("fourtakas", "density diffusion model"),
    "shifting": ("skillen", "shifting model: skillen (time-consistent), lind or none"),
    "integrator": ("symplectic", "time integration scheme: symplectic or verlet"),
    "coefh": (1.0, "h = coefh sqrt(2) dp"),
    "frames": (20, "number of output frames"),
    "c0": (0.0, "sound speed (m/s); 0 = choose from the scene"),
    "dim": (2, "2, or 3 for the extruded dam break (benchmark)"),
    "width_3d": (1.0, "tank width along y in units of L (3D only)"),
    "g": (9.81, "gravity (m/s^2)"),
}


def build(p):
    L, g = p["L"], p["g"]
    dp = L / p["n_width"]
    dim = int(p["dim"])
    w = p["width_3d"] * L if dim == 3 else 0.0
    s = Scene(dim=dim, dp=dp, coefh=p["coefh"], gravity=(0, 0, -g),
              fluid=Fluid(rho0=1000.0, nu=p["nu"], c0=p["c0"] or None))
    s.add_fluid(Box((0, 0, 0), (L, w, p["aspect"] * L)))
    s.add_wall(Tank((0, 0, 0), (p["tank_length"] * L, w, p["tank_height"] * L)), name="tank",
               model=p["wall"], layers=p["wall_layers"] or None)
    s.viscosity = p["viscosity"]
    s.artificial_alpha = p["alpha"]
    s.diffusion = p["diffusion"]
    s.shifting = p["shifting"]
    s.integrator = p["integrator"]
    s.t_end = p["T_end"] * math.sqrt(L / (2 * g))
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = 0.02 * math.sqrt(L / (2 * g))  # every 0.02 in T
    s.add_front_tracker("front", axis="x")
    return s


def evaluate(run):
    p = run.case_params
    L, g = p["L"], p["g"]
    front = run.probes["front"]
    T = front["t"] * math.sqrt(2 * g / L)
    Z = front["value"] / L
    ref, path = martin_moyce()
    errors = []
    for series, (Tr, Zr) in ref.items():
        for tr, zr in zip(Tr, Zr):
            if zr <= p["Z_compare"] and tr <= T[-1]:
                zs = float(np.interp(tr, T, Z))
                errors.append({"series": series, "T": tr, "Z_ref": zr, "Z_sim": zs,
                               "rel_error": (zs - zr) / zr})
    rel = [abs(e["rel_error"]) for e in errors]
    # front speed dZ/dT over the compared points with T >= 1.5: insensitive to the
    # uncertain time origin (gate opening) of the experiment
    speed = {}
    for series, (Tr, Zr) in ref.items():
        sel = (Tr >= 1.5) & (Zr <= p["Z_compare"]) & (Tr <= T[-1])
        if sel.sum() >= 2:
            ref_slope = np.polyfit(Tr[sel], Zr[sel], 1)[0]
            sim_slope = np.polyfit(Tr[sel], np.interp(Tr[sel], T, Z), 1)[0]
            speed[series] = {"ref": float(ref_slope), "sim": float(sim_slope),
                             "rel_error": float(sim_slope / ref_slope - 1)}
    return {
        "reference": {"source": "Martin & Moyce (1952) Fig. 3, aspect 2", "file": path},
        "front_errors": errors,
        "front_max_rel_error": max(rel) if rel else None,
        "front_mean_rel_error": float(np.mean(rel)) if rel else None,
        "front_speed": speed,
        "front_T": T.tolist(), "front_Z": Z.tolist(),
    }
