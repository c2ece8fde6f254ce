"""Plane Poiseuille flow: fluid between plates at z = 0 and z = L, periodic in x (and in y
with --set dim=3, the same channel extruded), driven from rest by a body force F along x.

Reference: the start-up series solution of Morris et al. (1997), eq. 23
(sphdem.analytic.poiseuille), u_max = F L^2 / (8 nu), Re = u_max L / nu. summary.json
reports the L-infinity and L2 errors (relative to u_max) of the layer-averaged velocity
profile against the series at the final time, the same at each sampled time of the
start-up (layer-averaged particle velocities; the Shepard line probe "gap" is also
written, but is biased next to walls), and the wall shear stress against mu du/dz.
"""
import numpy as np

from sphdem import Box, Fluid, Plane, Scene
from sphdem.analytic import layer_profile, poiseuille, profile_errors

PARAMS = {
    "Re": (1.0, "Reynolds number u_max L / nu"),
    "L": (1e-3, "gap between the plates (m)"),
    "nu": (1e-6, "kinematic viscosity (m^2/s)"),
    "n_gap": (20, "particles across the gap (L / dp)"),
    "n_length": (10, "particles along the periodic length"),
    "t_visc": (1.0, "end time in units of L^2 / nu"),
    "wall": ("mdbc", "wall model: dbc or mdbc"),
    "slip": ("noslip", "wall no-slip image: noslip (mirror) or noslip_quadratic"),
    "wall_layers": (0, "wall particle layers; 0 = enough to cover 2h"),
    "shifting": ("none", "shifting model"),
    "integrator": ("symplectic", "time integration scheme: symplectic or verlet"),
    "viscosity": ("laminar", "viscosity model: laminar or laminar_renormalised"),
    "diffusion": ("fourtakas", "density diffusion model"),
    "dt_viscous": (True, "use the viscous time-step criterion dt3"),
    "c0": (0.0, "sound speed (m/s); 0 = choose from the scene"),
    "coefh": (1.0, "h = coefh sqrt(2) dp"),
    "frames": (10, "number of output frames"),
    "dim": (2, "2, or 3 for the plane channel extruded along a periodic y"),
}


def umax(p):
    return p["Re"] * p["nu"] / p["L"]


def force(p):
    return 8.0 * p["nu"] * umax(p) / p["L"] ** 2


def build(p):
    L, nu = p["L"], p["nu"]
    dp = L / p["n_gap"]
    lx = p["n_length"] * dp
    ly = lx if int(p["dim"]) == 3 else 0.0
    s = Scene(dim=int(p["dim"]), dp=dp, coefh=p["coefh"], gravity=(0, 0, 0), body_force=(force(p), 0, 0),
              fluid=Fluid(rho0=1000.0, nu=nu, c0=p["c0"] or None))
    s.set_periodic("x", 0.0, lx)
    if ly:
        s.set_periodic("y", 0.0, ly)
    s.add_fluid(Box((0, 0, 0), (lx, ly, L)))
    layers = p["wall_layers"] or None
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (lx, ly, 0)), name="bottom",
               model=p["wall"], layers=layers, slip=p["slip"])
    s.add_wall(Plane((0, 0, L), (0, 0, -1), (0, 0, L), (lx, ly, L)), name="top",
               model=p["wall"], layers=layers, slip=p["slip"])
    s.velocity_scale = umax(p)
    s.length_scale = L
    s.shifting = p["shifting"]
    s.integrator = p["integrator"]
    s.viscosity = p["viscosity"]
    s.diffusion = p["diffusion"]
    s.dt_viscous = p["dt_viscous"]
    s.t_end = p["t_visc"] * L * L / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 50
    s.add_line_probe("gap", (lx / 2, 0, 0.5 * dp), (lx / 2, 0, L - 0.5 * dp), p["n_gap"])
    s.add_layer_probe("layers", 0.0, L, p["n_gap"], axis="z")
    return s


def channel_report(run, reference, scale):
    """Errors of the layer-averaged profile at the end and of the probe line over time;
    `reference(z, t)` is the series solution."""
    p = run.case_params
    L = p["L"]
    dp = L / p["n_gap"]
    pos = run.fluid("pos")
    zm, um = layer_profile(pos[:, -1], run.fluid("vel")[:, 0], dp)
    t = run.state.time
    uref = reference(zm, t)
    linf, l2 = profile_errors(um, uref, scale)
    layers = run.probes["layers"]
    zl = (np.arange(p["n_gap"]) + 0.5) * dp
    startup = []
    for i, ti in enumerate(layers["t"]):
        if ti <= 0:
            continue
        us = np.array([layers[f"ux_{k}"][i] for k in range(p["n_gap"])])
        startup.append([float(ti), profile_errors(us, reference(zl, ti), scale)[0]])
    err = np.abs(um - uref) / scale
    rho = run.fluid("rho")
    return {
        "linf_error_rel": linf, "l2_error_rel": l2, "u_scale": scale,
        "near_wall_error_rel": float(max(err[0], err[-1])),
        "density_error_max": float(np.abs(rho / 1000.0 - 1.0).max()),
        "profile_z": zm.tolist(), "profile_u": um.tolist(), "profile_ref": uref.tolist(),
        "startup_linf_rel": startup,
        "startup_max_linf_rel": max(e for _, e in startup) if startup else None,
    }


def evaluate(run):
    p = run.case_params
    L, nu, F = p["L"], p["nu"], force(p)
    out = {"reference": "plane Poiseuille start-up series, Morris et al. (1997) eq. 23"}
    out.update(channel_report(run, lambda z, t: poiseuille(z, t, F, nu, L), umax(p)))
    # wall shear stress: force per unit length of wall vs mu du/dz at the wall
    f = run.probes["wall_forces"]
    lx = p["n_length"] * L / p["n_gap"]
    late = f["t"] >= 0.9 * f["t"][-1]
    area = lx * (lx if int(p["dim"]) == 3 else 1.0)
    tau = float(np.mean(f["bottom_Fx"][late])) / area
    tau_ref = 1000.0 * nu * F * L / (2 * nu)  # mu du/dz at z = 0 (steady)
    out.update(wall_shear=tau, wall_shear_ref=tau_ref, wall_shear_rel_error=(tau - tau_ref) / tau_ref)
    return out
