"""Effective viscosity of a 2D suspension of disks: a periodic channel between no-slip
plates at z = 0 and z = W, driven from rest by a body force f along x, filled with
neutrally buoyant free disks of diameter D at area fraction phi (random, seeded), at low
Reynolds number (paper's supplement, Fig. S4).

Measure: the mixture's mean velocity U (fluid and grain momentum over their mass: the flux
per unit section), averaged over the last `average` fraction of the run. The run is long
by default (`t_visc` = 4 viscous times W^2 / nu, a shear strain of 2-5): a suspension's
viscosity rises while shear builds its microstructure, so a run to strain ~1 gives a
start-up figure (`--set t_visc=1`, 4x cheaper, for a quick look). The same force
drives a pure fluid at U0 = f W^2 / (12 nu) (plane Poiseuille), so the relative viscosity
is mu_r = U0 / U: the wall stress is rho f W / 2 for both, and a Newtonian mixture of
viscosity mu_r mu would flow at U0 / mu_r. `mu_r_umax` is the same from the centreline
fluid velocity (u_max, as Fig. S4), which a suspension's blunted profile biases low.

References, both for disks ([eta] = 2):
* Krieger & Dougherty (1959): mu_r = (1 - phi/phi_m)^(-[eta] phi_m), phi_m the random close
  packing of disks (`phi_m`, 0.82 by default; the validation fits it too);
* Einstein's dilute limit, 1 + [eta] phi (for disks, the 2D analogue; Brady 1984);
* Krieger-Dougherty in the channel (`mu_r_kd_confined`, `mu_r_umax_kd_confined`): the
  same law applied to the local area fraction, which falls to 0 at the plates because a
  disk centre stays a radius away from them (sphdem.analytic.confined_krieger_dougherty).
  In a 10 D channel those depleted layers, where the shear is largest, put it 4-40 %
  under the bulk law at phi = 0.1-0.5. It models the depletion alone, not the sheared
  microstructure: at phi = 0.3, run to strain 3 (three seeds), mu_r lies 2 % under the
  bulk law and 18 % above this one (validation/report/suspension.md).

Where the method fails (reported, not hidden): a gap under 2h between two grains, or a
grain and a wall, holds no resolved fluid, so its lubrication force is missing and only the
contact model stops the surfaces; `unresolved_gap_fraction` is the share of near-neighbour
gaps under 2h over the averaging window, `gap_over_dp_mean` their mean width.

The packing is random sequential addition then relaxation (sphdem.bodies.packing) in the
box [0, L] x [0, W] with `gap_dp` dp of clearance to the plates and between grains; it does
not wrap across the periodic ends, which start with a thin strip free of grain centres that
the shear smears out. Contacts use limestone (METHOD.md section 9) at the fluid's density,
softened by `contact_softening` (the viscous forces here overlap grains by < 1e-6 D even
then; the build's warning states the overlap an impact would allow).
"""
import math

import numpy as np

from sphdem import Box, Fluid, Plane, Scene
from sphdem.analytic import confined_krieger_dougherty, krieger_dougherty
from sphdem.bodies.materials import material
from sphdem.bodies.packing import Uniform, pack

PARAMS = {
    "phi": (0.2, "area fraction of the disks"),
    "seed": (1, "seed of the random packing"),
    "n_diameter": (8, "particles across a disk diameter (D / dp)"),
    "D": (4e-3, "disk diameter (m)"),
    "W_over_D": (10.0, "channel width (plate gap) / D"),
    "L_over_W": (1.0, "periodic length / W"),
    "Re": (0.8, "Reynolds number of the pure fluid, u_max0 W / nu (the mixture's is lower)"),
    "nu": (1e-3, "kinematic viscosity of the matrix (m^2/s)"),
    "t_visc": (4.0, "end time in units of W^2 / nu: 4 reaches a shear strain of 2-5, where "
               "the sheared microstructure has formed (at 1, strain 0.6-1.4, mu_r is still "
               "rising: runs to 4 read 4-22 % higher at phi = 0.1-0.4); the pure fluid's "
               "start-up has decayed to 0.7 % by 0.5"),
    "average": (0.5, "fraction of the run at its end over which U is averaged"),
    "phi_m": (0.82, "maximum packing fraction in Krieger-Dougherty"),
    "gap_dp": (0.5, "initial clearance between grains and to the plates (dp)"),
    "contact_softening": (0.01, "contact stiffness factor (1 = limestone's)"),
    "friction": (0.35, "grain sliding friction"),
    "grain_pressure": ("fluid_pairs", "how the fluid's pressure reaches the disks: "
                                      "'fluid_pairs' or 'solid_pairs' (gaps under 2h keep "
                                      "their pressure; sphdem models)"),
    "grain_lubrication": ("none", "the squeeze film the unresolved gaps miss: 'none' or "
                                  "'squeeze' (the leading lubrication term under the cutoff; "
                                  "sphdem models)"),
    "frames": (10, "number of output frames"),
}
CASE_NAME = "suspension_poiseuille_2d"
INTRINSIC_VISCOSITY = 2.0      # [eta] of disks


def geometry(p):
    dp = p["D"] / p["n_diameter"]
    W = round(p["W_over_D"] * p["D"] / dp) * dp
    L = round(p["L_over_W"] * W / dp) * dp
    return dp, W, L


def umax0(p):
    return p["Re"] * p["nu"] / geometry(p)[1]


def body_force(p):
    return 8.0 * p["nu"] * umax0(p) / geometry(p)[1] ** 2


def einstein(phi, intrinsic=INTRINSIC_VISCOSITY):
    return 1.0 + intrinsic * np.asarray(phi, float)


def packing(p):
    dp, W, L = geometry(p)
    if p["phi"] <= 0:
        return None
    return pack(Box((0, 0, 0), (L, 0, W)), Uniform(p["D"], p["D"]), p["phi"], dim=2,
                seed=int(p["seed"]), gap=p["gap_dp"] * dp)


def build(p):
    dp, W, L = geometry(p)
    nu = p["nu"]
    s = Scene(dim=2, dp=dp, gravity=(0, 0, 0), body_force=(body_force(p), 0, 0),
              fluid=Fluid(rho0=1000.0, nu=nu))
    s.set_periodic("x", 0.0, L)
    s.add_fluid(Box((0, 0, 0), (L, 0, W)))
    rock = material("limestone", density=1000.0, friction=p["friction"])
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (L, 0, 0)), name="bottom", material=rock)
    s.add_wall(Plane((0, 0, W), (0, 0, -1), (0, 0, W), (L, 0, W)), name="top", material=rock)
    grains = packing(p)
    if grains is not None:
        s.add_packing(grains, material=rock, name="disk")
        if p["contact_softening"] < 1:
            s.soften_contacts(p["contact_softening"])
    s.grain_pressure = p["grain_pressure"]
    s.grain_lubrication = p["grain_lubrication"]
    s.velocity_scale = umax0(p)
    s.length_scale = W
    s.t_end = p["t_visc"] * W * W / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 300
    s.add_momentum_probe("mixture")
    s.add_layer_probe("layers", 0.0, W, int(round(W / dp)), axis="z")
    return s


def _gap_statistics(run, p, late):
    """Surface gaps between near neighbours (pairs closer than D) and to the plates, in dp,
    over the averaging window's samples."""
    dp, W, L = geometry(p)
    grains = list(run.grains.values())
    if not grains:
        return {}
    t = grains[0]["time"]
    window = t >= late
    radius = 0.5 * p["D"]
    gaps = []
    for k in np.flatnonzero(window):
        c = np.array([g["centre"][k] for g in grains])[:, [0, 2]]
        d = c[:, None, :] - c[None, :, :]
        d[..., 0] -= L * np.round(d[..., 0] / L)
        r = np.sqrt((d ** 2).sum(-1))
        i, j = np.triu_indices(len(c), 1)
        pair = r[i, j] - 2 * radius
        wall = np.concatenate([c[:, 1] - radius, W - c[:, 1] - radius])
        g = np.concatenate([pair, wall])
        gaps.append(g[g < p["D"]])
    g = np.concatenate(gaps) / dp if gaps else np.zeros(0)
    h = run.params.h
    return {
        "gap_over_dp_mean": float(g.mean()) if g.size else None,
        "gap_over_dp_min": float(g.min()) if g.size else None,
        "unresolved_gap_fraction": float((g * dp < 2.0 * h).mean()) if g.size else None,
        "gap_histogram_dp": np.histogram(g, bins=np.arange(-0.5, 8.5, 0.5))[0].tolist()
        if g.size else [],
    }


def evaluate(run):
    p = run.case_params
    dp, W, L = geometry(p)
    nu = p["nu"]
    mix = run.probes["mixture"]
    t, u = mix["t"], mix["mixture_ux"]
    late = t[-1] * (1.0 - p["average"])
    window = t >= late
    U0 = body_force(p) * W * W / (12.0 * nu)
    U = float(u[window].mean())
    spread = float(u[window].std())
    layers = run.probes["layers"]
    n = int(round(W / dp))
    centre = [f"ux_{k}" for k in (n // 2 - 1, n // 2)]
    umax_t = 0.5 * (layers[centre[0]] + layers[centre[1]])
    umax = float(umax_t[layers["t"] >= late].mean())
    profile = np.array([np.mean(layers[f"ux_{k}"][layers["t"] >= late]) for k in range(n)])
    # the two halves of the window: a drift between them means not yet stationary
    half = t >= late + 0.5 * (t[-1] - late)
    drift = float(abs(u[half].mean() - u[window & ~half].mean()) / U)
    phi_real = len(run.grains) * math.pi * (0.5 * p["D"]) ** 2 / (W * L)
    kd = float(krieger_dougherty(phi_real, p["phi_m"], INTRINSIC_VISCOSITY))
    kd_confined, kd_confined_umax = confined_krieger_dougherty(
        phi_real, p["W_over_D"], p["phi_m"], INTRINSIC_VISCOSITY)
    mu_r = U0 / U
    strain = 2.0 * U * 1.5 * t[-1] / W     # mean |du/dz| = 2 u_max / W, u_max ~ 1.5 U
    out = {
        "reference": "Krieger & Dougherty (1959), [eta] = 2 (disks), in bulk and with the "
                     "channel's wall-depleted concentration profile "
                     "(analytic.confined_krieger_dougherty); Einstein 1 + 2 phi",
        "phi_placed": phi_real, "n_grains": len(run.grains),
        "mu_r": mu_r, "mu_r_spread": float(mu_r * spread / U),
        "mu_r_umax": umax0(p) / umax,
        "mu_r_kd": kd, "mu_r_einstein": float(einstein(phi_real)),
        "kd_rel_error": (mu_r - kd) / kd,
        "mu_r_kd_confined": kd_confined, "mu_r_umax_kd_confined": kd_confined_umax,
        "kd_confined_rel_error": (mu_r - kd_confined) / kd_confined,
        "mean_velocity": U, "mean_velocity_pure": U0, "u_max": umax, "u_max_pure": umax0(p),
        "window_drift_rel": drift, "strain": strain,
        "reynolds_mixture": umax * W / nu,
        "umax_series": np.stack([layers["t"], umax_t], 1).tolist(),
        "profile_z": ((np.arange(n) + 0.5) * dp).tolist(), "profile_u": profile.tolist(),
    }
    out.update(_gap_statistics(run, p, late))
    return out
