"""2D finite viscous film on a slope, closed by end walls: a layer of depth H and length
L = length x H on a no-slip bed, gravity rotated by theta (g = g (sin theta, 0, -cos theta)),
a tank (bed along x, end walls upstream and downstream) that keeps it from running away,
free surface on top, started from rest. Not periodic: the test case for the direction of
the hydrostatic pressure in the Fourtakas density diffusion (`Scene.hydrostatic_gravity`).

`hydrostatic`: "bed_normal" (scene.set_hydrostatic_normal_to((0, 0, 1)): the Fourtakas
term removes rho0 g cos(theta) n . r_ab) or "gravity" (scene.hydrostatic_gravity =
gravity: it assumes a free surface normal to g and diffuses density along the slope in
proportion to g sin(theta)). "default" leaves it None (here: full gravity, nothing is
periodic).

Reference: thin-film (lubrication) hydrostatics. The film is viscous (Re = u_N H / nu, u_N
the Nusselt mean speed g sin(theta) H^2 / (3 nu)) and creeps: over the run it moves by
~ t_visc Re H and piles up slowly against the downstream wall, while away from the end
walls it stays a film of slowly varying depth whose pressure is hydrostatic normal to the
bed, p = rho0 g cos(theta) (h_local - z), z normal to the bed and h_local the local film
depth from the particles (the top of the fluid in columns 2 dp wide, + dp/2). The initial
density is build()'s: hydrostatic along the full gravity (a free surface normal to g), so
the film first relaxes from that, within a few acoustic times H / c0. summary.json reports,
at the end:

* pressure_rms_rel_error: the RMS of p - p_ref over the fluid in the middle part of the
  film (x within middle/2 x L of the centre, particles below 0.8 h_local: the free-surface
  layer excluded), relative to rho0 g cos(theta) H; pressure_mean_rel_error its mean;
  pressure_rms_rel_error_ends: the same within `ends` x H of the end walls, leaving out
  1 H next to each; pressure_slope_rel: d(p - p_ref)/dx fitted over the middle, in units
  of rho0 g sin(theta) (1: the along-slope gravity turned into a pressure gradient, 0: the
  lubrication film);
* the density-diffusion drift, from the Fourtakas term of the final state with the scene's
  hydrostatic gravity (fluid pairs, as in the solver; `ddt_rate`): ddt_rate_mid and
  ddt_rate_ends, mean |h c0 delta_phi D_a| / rho0 (1/s) in the middle and near the end
  walls; ddt_transport, the volume flux (m^2/s) the term drives down the slope through
  the middle of the film, half the difference of sum V_a D_a / rho0 over the downstream
  and upstream halves, and its ratio to delta_phi h g sin(theta) H / c0 (what full
  gravity gives on a film of uniform depth: the diffusion flux delta_phi h c0 grad rho^H
  across the depth) and to the Nusselt flux;
* depth_upstream / depth_downstream: mean film depth over the upstream and downstream
  thirds, depth_difference_rel their difference over H (mostly the physical pile-up).

Measured (n_depth 10, defaults, see tests/test_ddt_slope.py): the choice moves the
along-slope transport from 0.74 to -0.16 x delta_phi h g sin(theta) H / c0, i.e. from
+0.11 % to -0.02 % of the film's own flux, and leaves the pressure unchanged to 1e-4 of
rho0 g cos(theta) H (RMS error 0.0155 with either): the end walls feed the spurious
density in, and the flow carries it off as a change of volume before it shows as pressure.
"""
import math

import numpy as np
from scipy.spatial import cKDTree

from sphdem import Box, Fluid, Scene, Tank
from sphdem.fluid.eos import tait_pressure
from sphdem.fluid.interaction import HYDROSTATIC_PART
from sphdem.geometry import SceneError
from sphdem.kernels import wendland_alpha

PARAMS = {
    "hydrostatic": ("bed_normal", "hydrostatic gravity of the Fourtakas term: bed_normal, "
                                  "gravity or default (None)"),
    "Re": (0.5, "film Reynolds number u_N H / nu (u_N the Nusselt mean speed)"),
    "theta_deg": (10.0, "slope angle (degrees)"),
    "depth": (0.01, "film depth H (m)"),
    "n_depth": (10, "particles across the film (H / dp)"),
    "length": (20.0, "film length in units of H"),
    "t_visc": (2.0, "end time in units of H^2 / nu"),
    "middle": (0.5, "fraction of the film length, about its centre, where the pressure is "
                    "compared"),
    "ends": (3.0, "width (in H) of the end regions compared, from 1 H off each end wall"),
    "wall": ("mdbc", "wall model"),
    "shifting": ("none", "shifting model"),
    "diffusion": ("fourtakas", "density diffusion model"),
    "delta_phi": (0.1, "density diffusion coefficient"),
    "g": (9.81, "gravity (m/s^2)"),
    "coefh": (1.0, "h = coefh sqrt(2) dp"),
    "frames": (4, "number of output frames"),
}

HYDROSTATIC = ("bed_normal", "gravity", "default")


def film(p):
    """(g sin theta, g cos theta, nu, Nusselt surface speed)."""
    th = math.radians(p["theta_deg"])
    ga, gn = p["g"] * math.sin(th), p["g"] * math.cos(th)
    nu = (ga * p["depth"] ** 3 / (3.0 * p["Re"])) ** 0.5
    return ga, gn, nu, ga * p["depth"] ** 2 / (2.0 * nu)


def build(p):
    if p["hydrostatic"] not in HYDROSTATIC:
        raise SceneError(f"--set hydrostatic={p['hydrostatic']}: use one of "
                         f"{', '.join(HYDROSTATIC)}")
    hn = p["depth"]
    dp = hn / p["n_depth"]
    lf = round(p["length"] * p["n_depth"]) * dp
    th = math.radians(p["theta_deg"])
    ga, gn, nu, us = film(p)
    s = Scene(dim=2, dp=dp, coefh=p["coefh"],
              gravity=(p["g"] * math.sin(th), 0, -p["g"] * math.cos(th)),
              fluid=Fluid(rho0=1000.0, nu=nu))
    s.add_fluid(Box((0, 0, 0), (lf, 0, hn)))
    s.add_wall(Tank((0, 0, 0), (lf, 0, 3 * hn)), name="bed", model=p["wall"])
    if p["hydrostatic"] == "bed_normal":
        s.set_hydrostatic_normal_to((0, 0, 1))
    elif p["hydrostatic"] == "gravity":
        s.hydrostatic_gravity = s.gravity.copy()
    # the creeping film: its own speed and depth set c0 (not the drop along the slope)
    s.velocity_scale = us
    s.length_scale = hn
    s.shifting = p["shifting"]
    s.diffusion = p["diffusion"]
    s.delta_phi = p["delta_phi"]
    s.t_end = p["t_visc"] * hn * hn / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 20
    s.add_surface_tracker("surface_mid", lf / 2, width=4 * dp)
    return s


def local_depth(x, z, dp, lf):
    """Film depth over each particle: the top of the fluid in its column (2 dp wide) + dp/2."""
    ncol = max(int(round(lf / (2 * dp))), 1)
    col = np.clip((x / lf * ncol).astype(int), 0, ncol - 1)
    top = np.full(ncol, -np.inf)
    np.maximum.at(top, col, z)
    return top[col] + 0.5 * dp, top + 0.5 * dp


def ddt_rate(pos, rho, mass, h, c0, rho0, b, gamma, delta_phi, hg):
    """h c0 delta_phi D_a of the Fourtakas term over fluid pairs (METHOD.md section 5, the
    solver's form: eta^2 = 0.01 h^2, the exact EOS inversion)."""
    alpha = wendland_alpha(h, 2)
    i, j = cKDTree(pos).query_pairs(2.0 * h, output_type="ndarray").T
    r = pos[i] - pos[j]
    r2 = (r * r).sum(1)
    q = np.sqrt(r2) / h
    f = -5.0 * alpha / h ** 2 * (1.0 - 0.5 * q) ** 3
    ph = rho0 * (r @ hg)
    w = 2.0 * f * r2 / (r2 + 0.01 * h * h)
    d = np.zeros(len(pos))
    # rho^H_ba is not -rho^H_ab (the EOS inversion is not odd): each side its own
    for a, nb, sign in ((i, j, 1.0), (j, i, -1.0)):
        rho_h = rho0 * ((1.0 + sign * ph / b) ** (1.0 / gamma) - 1.0)
        np.add.at(d, a, (rho[a] - rho[nb] - rho_h) * w * mass[nb] / rho[nb])
    return delta_phi * h * c0 * d


def evaluate(run):
    p = run.case_params
    hn, rho0 = p["depth"], 1000.0
    dp = hn / p["n_depth"]
    lf = round(p["length"] * p["n_depth"]) * dp
    ga, gn, nu, us = film(p)
    prm = run.params
    pos = run.fluid("pos")
    rho = run.fluid("rho")
    x, z = pos[:, 0], pos[:, 1]
    pr = tait_pressure(rho, rho0, prm.tait_b, prm.gamma)
    hloc, tops = local_depth(x, z, dp, lf)
    pref = rho0 * gn * (hloc - z)
    err = (pr - pref) / (rho0 * gn * hn)
    below = z < 0.8 * hloc
    half = 0.5 * p["middle"] * lf
    mid = below & (np.abs(x - 0.5 * lf) <= half)
    ends = below & (((x > hn) & (x < (1 + p["ends"]) * hn))
                    | ((x < lf - hn) & (x > lf - (1 + p["ends"]) * hn)))
    slope = float(np.polyfit(x[mid], pr[mid] - pref[mid], 1)[0]) / (rho0 * ga)
    hg = np.asarray(prm.gravity if prm.ddt_gravity is None else prm.ddt_gravity, float)
    # only the Fourtakas forms subtract a hydrostatic part
    hg = hg if prm.diffusion in HYDROSTATIC_PART else np.zeros(2)
    d = ddt_rate(pos, rho, run.fluid("mass"), prm.h, prm.c0, rho0, prm.tait_b, prm.gamma,
                 prm.delta_phi, hg) / rho0
    near_end = (x < (1 + p["ends"]) * hn) | (x > lf - (1 + p["ends"]) * hn)
    # along-slope transport: half the difference of the downstream and upstream halves'
    # sum V_a D_a (the term's non-conservative second-order residue, mostly at the free
    # surface, falls out); full gravity on a film of uniform depth gives
    # delta_phi h g sin(theta) H / c0, the flux delta_phi h c0 grad rho^H times the depth
    vd = run.fluid("mass") / rho * d
    transport = 0.5 * float(vd[x > 0.5 * lf].sum() - vd[x <= 0.5 * lf].sum())
    q_full = prm.delta_phi * prm.h * ga * hn / prm.c0
    q_nusselt = ga * hn ** 3 / (3.0 * nu)
    ncol = len(tops)
    xc = (np.arange(ncol) + 0.5) * lf / ncol
    up, down = tops[xc < lf / 3].mean(), tops[xc > 2 * lf / 3].mean()
    return {
        "reference": "lubrication hydrostatics p = rho0 g cos(theta) (h_local - z)",
        "hydrostatic": p["hydrostatic"], "ddt_gravity_xz": hg.tolist(), "nu": nu,
        "nusselt_mean_speed": ga * hn * hn / (3 * nu),
        "pressure_rms_rel_error": float(np.sqrt(np.mean(err[mid] ** 2))),
        "pressure_mean_rel_error": float(np.mean(err[mid])),
        "pressure_rms_rel_error_ends": float(np.sqrt(np.mean(err[ends] ** 2))),
        "pressure_slope_rel": slope,
        "ddt_rate_mid": float(np.mean(np.abs(d[mid]))),
        "ddt_rate_ends": float(np.mean(np.abs(d[near_end]))),
        "ddt_transport": transport, "ddt_transport_full_gravity": q_full,
        "ddt_transport_rel_full_gravity": transport / q_full if q_full > 0 else 0.0,
        "ddt_transport_rel_nusselt": transport / q_nusselt,
        "depth_upstream": float(up), "depth_downstream": float(down),
        "depth_difference_rel": float((down - up) / hn),
        "max_speed": float(np.abs(run.fluid("vel")).max()),
    }
