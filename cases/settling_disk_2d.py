"""2D disk settling midway between two vertical walls in a very viscous fluid (Re < 1),
in a closed box.

Set-up and why. The disk falls from `start_below_top` gaps below the lid of a closed box
of width W and height `H_over_W` W, no-slip on all four sides. An earlier version used a
column periodic along z with a uniform upward body force on the fluid standing for the
pressure gradient of a tank; it gave a terminal velocity ~45 % above Faxen's with the
mean fluid velocity downward (-1.2e-3 m/s beside the disk's -8.5e-3): with zero net
external force the steady state of a periodic column is the one where the walls take no
net shear, which is not the zero-flux state of a closed tank (there the walls do take part
of the disk's weight), so a net Poiseuille flow develops with the disk. No constant body
force can enforce zero flux, so the column is now closed: its ends hold the flux at zero.

The fluid is written in the dynamic pressure (p - rho0 g.x): gravity g acts on everything
and the body force -g on the fluid cancels it there, so the fluid feels no net force, has no
hydrostatic pressure, and the disk gets gravity plus Archimedes' share of the body force,
(rho_s - rho0) V g (sphdem gives a grain rho0 V f of the body force f). For an
incompressible fluid of uniform density this is exactly the settling problem with gravity;
the weak compressibility then needs no c0 for a hydrostatic column (which would be
c0 > sqrt(g H / 0.01): 18 x the viscous criterion at the defaults, and a smaller g does not
help, since at fixed Re every speed and c0 scale with sqrt(g)). The Fourtakas density
diffusion is told there is no hydrostatic pressure (hydrostatic_gravity = 0). c0 is chosen
by sphdem from scene.velocity_scale = 2 U_ref (the viscous criterion of Morris et al.
1997 decides it at these Re).

Measurement: at Re = 2aU/nu = 0.1 the disk falls about 0.4 W per viscous time W^2/nu,
so the box needs only the fall plus its two end margins. A Stokes disturbance between
walls decays away from the disk like exp(-4.2 z / W) (the first Papkovich-Fadle
eigenvalue), so at `margin` = 1.5 W the ends change the drag by ~0.2 %. U is the mean over
the last `average` fraction of the run, keeping only the samples where the disk's centre
is more than `margin` W from the lid and the floor (from the start at 1.5 W below the lid
that is the whole late part of the run at the defaults); summary.json also gives its
relative drift over that window (`window_velocity_drift`), the distance from the floor at
the end and the mean fluid velocity (in a closed box the displaced flux, upward:
+ pi a^2 U / (W H) = 0.014 U at the defaults; the periodic column had -0.2 U).

Measured (validation/grains.py, one thread on a 2-core VM): U / U_Faxen = 1.061, 1.058,
1.045 at a/dp = 4, 6, 8 (30 s, 2 min, 5.7 min); running to 2 W^2/nu moves a/dp = 4 by
-0.7 %.

Lind et al. (2012) shifting by default: without it the fluid particles next to the moving
disk's surface thin out and rearrange as it falls, and U wanders by +-4 % at a/dp = 4
(drift +7 % over the last quarter of the run; with shifting -3 %, spread 0.8 %).

Reference: the drag per unit length of a cylinder translating midway between two plane
walls at low Re (Faxen 1946, as given by Ben Richou et al. 2004, Chem. Eng. Sci. 59:3215):
  F = lambda mu U, lambda = 4 pi / (-ln k - 0.9157 + 1.7244 k^2 - 1.7302 k^4
                                   + 2.4056 k^6 - 4.5913 k^8),   k = 2a / W < 0.5,
so the terminal velocity is U = (rho_s - rho0) g pi a^2 / (lambda mu). The viscosity is
chosen for a target Reynolds number Re = 2 a U / nu. summary.json: `terminal_velocity`,
`reference_velocity`, `terminal_rel_error`, `reynolds_measured`, `lateral_drift_dp`.

    sphdem run cases/settling_disk_2d.py --out runs/settling --quiet --threads 1
"""
import math

import numpy as np

from sphdem import Fluid, Box, Scene, Tank
from sphdem.bodies import shapes

PARAMS = {
    "n_radius": (4, "particles across the disk radius (a / dp)"),
    "a": (1e-3, "disk radius (m)"),
    "density_ratio": (1.5, "rho_s / rho0"),
    "Re": (0.1, "target Reynolds number 2 a U / nu (sets nu)"),
    "W_over_a": (8.0, "gap between the walls / a (k = 2a / W)"),
    "H_over_W": (3.6, "height of the closed box / gap"),
    "start_below_top": (1.5, "initial depth of the disk's centre below the lid / W"),
    "margin": (1.5, "U is measured only while the centre is this far (/ W) from lid and floor"),
    "t_visc": (1.0, "end time in units of W^2 / nu"),
    "average": (0.25, "fraction of the run at its end over which U is averaged"),
    "g": (9.81, "gravity (m/s^2)"),
    "shifting": ("lind", "shifting model (module docstring: why Lind)"),
    "frames": (10, "number of output frames"),
}
CASE_NAME = "settling_disk_2d"
RHO0 = 1000.0


def faxen_lambda(k):
    """Dimensionless drag F / (mu U) of a cylinder midway between two walls (Faxen 1946)."""
    return 4.0 * math.pi / (-math.log(k) - 0.9157 + 1.7244 * k ** 2 - 1.7302 * k ** 4
                            + 2.4056 * k ** 6 - 4.5913 * k ** 8)


def reference(p):
    """(nu, U): the viscosity giving the target Re, and the Faxen terminal velocity."""
    a, g = p["a"], p["g"]
    lam = faxen_lambda(2.0 / p["W_over_a"])
    excess = (p["density_ratio"] - 1.0) * g * math.pi * a * a   # (rho_s - rho0) g A / rho0
    nu = math.sqrt(2.0 * a * excess / (lam * p["Re"]))
    return nu, excess / (lam * nu)


def geometry(p):
    """(dp, W, H, z0): spacing, gap, box height (whole numbers of dp), start height."""
    dp = p["a"] / p["n_radius"]
    W = round(p["W_over_a"] * p["a"] / dp) * dp
    H = round(p["H_over_W"] * W / dp) * dp
    return dp, W, H, H - p["start_below_top"] * W


def build(p):
    a = p["a"]
    nu, u_ref = reference(p)
    dp, W, H, z0 = geometry(p)
    g = np.array([0.0, 0.0, -p["g"]])
    # dynamic pressure: the body force cancels gravity on the fluid; the disk keeps its
    # weight less Archimedes' share, (rho_s - rho0) V g (module docstring)
    s = Scene(dim=2, dp=dp, gravity=g, body_force=-g, fluid=Fluid(rho0=RHO0, nu=nu))
    s.hydrostatic_gravity = (0.0, 0.0, 0.0)
    s.add_fluid(Box((0, 0, 0), (W, 0, H)))
    s.add_wall(Tank((0, 0, 0), (W, 0, H), closed=True), name="box")
    s.add_grain(shapes.Disk(a), density=p["density_ratio"] * RHO0,
                position=(0.5 * W, 0, z0), name="disk")
    # the neighbour grid: the box and its wall layers (the default adds splash headroom
    # above the fluid, empty in a closed box)
    h = s.h
    room = math.ceil(2.0 * h / dp) * dp + 2.0 * h
    s.domain = ((-room, 0.0, -room), (W + room, 0.0, H + room))
    s.velocity_scale = 2.0 * u_ref
    s.length_scale = a
    s.shifting = p["shifting"]
    s.t_end = p["t_visc"] * W * W / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 400
    s.add_layer_probe("fluid_mean", 0.0, H, 1)
    return s


def evaluate(run):
    p = run.case_params
    nu, u_ref = reference(p)
    dp, W, H, z0 = geometry(p)
    g = run.grains["disk"]
    t, vz, z = g["time"], -g["vel"][:, 2], g["centre"][:, 2]
    late = t >= t[-1] * (1.0 - p["average"])
    inside = (z > p["margin"] * W) & (z < H - p["margin"] * W)
    window = late & inside
    out = {"reference": "Faxen (1946) drag of a cylinder midway between plane walls",
           "k": 2.0 / p["W_over_a"], "faxen_lambda": faxen_lambda(2.0 / p["W_over_a"]),
           "nu": nu, "reference_velocity": u_ref, "window_samples": int(window.sum())}
    if window.sum() < 3:
        # the disk came within `margin` of the floor before the late part of the run:
        # fall back to the late samples, flagged
        window = late
        out["window_warning"] = "fewer than 3 samples beyond the margins; late samples used"
    u = float(vz[window].mean())
    tw = t[window]
    slope = np.polyfit(tw - tw[0], vz[window], 1)[0] if window.sum() > 2 else 0.0
    out.update({
        "terminal_velocity": u,
        "terminal_rel_error": abs(u - u_ref) / u_ref,
        "terminal_signed_error": (u - u_ref) / u_ref,
        "window_t": [float(tw[0]), float(tw[-1])],
        "window_velocity_drift": float(slope * (tw[-1] - tw[0]) / u_ref),
        "velocity_spread_late": float(vz[window].std() / u_ref),
        "reynolds_measured": 2.0 * p["a"] * u / nu,
        "fall_distance_over_W": float((z[0] - z[-1]) / W),
        "floor_distance_end_over_W": float(z[-1] / W),
        "lateral_drift_dp": float(abs(g["centre"][-1, 0] - g["centre"][0, 0]) / dp)})
    fm = run.probes.get("fluid_mean")
    if fm is not None and len(fm["t"]):
        late_f = fm["t"] >= t[-1] * (1.0 - p["average"])
        out["fluid_mean_vz_late_over_U"] = float(np.mean(fm["uz_0"][late_f]) / u_ref)
    return out
