"""2D stationary viscous surge on a conveyor belt (the paper's first validation,
Lapillonne et al. 2025, supplement Figs. S1-S3).

An inclined channel (slope theta: gravity rotated, g (sin theta, 0, -cos theta), so the
bed is the x axis and downslope is +x), closed upstream by a wall at x = 0, whose bed is
a belt sliding upstream at U_b (a wall with a surface velocity: its particles stay in
place) from `fixed_bed` h_N downstream of that wall. A fixed volume of fluid settles into a surge whose front stands still in the lab
frame. The flux through every section is then zero, so

* the uniform zone has the depth h_N = sqrt(3 nu U_b / (g sin theta)) and the velocity
  u(z) = (g sin theta / nu)(h_N z - z^2/2) - U_b (z normal to the bed);
* lubrication theory (the depth-averaged balance with the hydrostatic pressure normal
  to the bed) gives the front profile dh/dx = tan theta (1 - h_N^2 / h^2), i.e. at a
  distance d behind the tip d tan theta / h_N = artanh(H) - H, H = h / h_N; and the local
  velocity profile u(z) = (3 U_b / h^2)(h z - z^2/2) - U_b (zero flux at depth h).

Re = U_b h_N / nu (the mean speed relative to the belt is U_b). The fluid starts as a
block of the uniform profile; the Fourtakas density diffusion takes the bed-normal
gravity (`set_hydrostatic_normal_to`: the flow is not periodic, the hydrostatic pressure
follows the depth normal to the bed).

summary.json (from the final state; the front over the whole run):
* front_velocity_final (d x_tip/dt / U_b over the last `window` of the run) and
  stationary_time (how long, at the end of the run, the front speed stayed below
  0.05 U_b, from the front tracker smoothed over 2 h_N / U_b);
* uniform_depth, uniform_depth_rel_error against h_N (mean depth over the uniform zone,
  from 4 h_N off the upstream wall to 12 h_N behind the tip);
* profile_rmse_rel: the largest, over the three stations (uniform zone, 5 h_N and 1 h_N
  behind the tip), of the RMS difference between the particles' velocity in slabs of dp
  and the local zero-flux profile, relative to U_b; profile_rmse_by_station. Averaged in
  time: the probe `behind_tip` samples the slabs at the stations (and the depth behind
  the tip) in the tip's frame every probe interval; the profiles are the mean over the
  samples of the stationary period (at least the last `window` of the run), the local
  depth their mean top (`profile_average` says from when and how many samples; the
  profiles and the mean surface behind the tip are kept as `profiles_averaged` and
  `surface_averaged`). A single frame holds ~3 particles a slab at a station, and the
  nose's flow fluctuates from frame to frame: `profile_rmse_last_frame` is the same
  figure from the final state alone, as it was before the probe;
* surface_rel_error: the largest |h - h_lub| / h_N for d > 2 h_N (up to the uniform zone),
  and lubrication_holds_from: the distance from the tip (in h_N) beyond which the error
  stays under 5 % of h_N (at the tip the surface is steep, the pressure is not hydrostatic
  and the lubrication balance does not hold).
"""
import math

import numpy as np

from sphdem import Box, Fluid, Plane, Scene

PARAMS = {
    "Re": (1.0, "Reynolds number U_b h_N / nu"),
    "theta_deg": (10.0, "slope angle (degrees)"),
    "h_N": (0.02, "uniform depth h_N (m)"),
    "n_depth": (10, "particles across h_N (h_N / dp)"),
    "length": (30.0, "initial fluid block length in units of h_N"),
    "room": (15.0, "belt beyond the initial front, in h_N"),
    "fixed_bed": (1.0, "length of motionless bed next to the upstream wall, in h_N"),
    "t_adv": (30.0, "end time in units of h_N / U_b"),
    "window": (0.2, "fraction of the run at its end for the final front velocity"),
    "shifting": ("none", "shifting model"),
    "shifting_surface": ("surface", "particles shifting spares: surface, truncated or band"),
    "shifting_continuity": ("none", "whether the shift counts in the density: none, "
                            "divergence or divergence_taylor (and the velocity)"),
    "viscosity": ("laminar_renormalised", "viscous operator: laminar_renormalised or laminar "
                                          "(Morris / Lo & Shao, the paper's)"),
    "slip": ("noslip", "wall no-slip image: noslip (mirror) or noslip_quadratic"),
    "diffusion": ("fourtakas", "density diffusion model: fourtakas or fourtakas_local (the "
                               "hydrostatic part at the pair's pressure level)"),
    "coefh": (1.0, "smoothing length h = coefh sqrt(2) dp"),
    "g": (9.81, "gravity (m/s^2)"),
    "frames": (10, "number of output frames"),
}
CASE_NAME = "surge_belt_2d"


def flow(p):
    """(g sin theta, nu, U_b) for the case's Re, slope and h_N."""
    ga = p["g"] * math.sin(math.radians(p["theta_deg"]))
    nu = math.sqrt(ga * p["h_N"] ** 3 / (3.0 * p["Re"]))
    return ga, nu, p["Re"] * nu / p["h_N"]


def uniform_profile(z, p):
    ga, nu, ub = flow(p)
    return ga / nu * (p["h_N"] * z - 0.5 * z * z) - ub


def lubrication_depth(d, p):
    """Depth h at a distance d behind the tip: d tan(theta) / h_N = artanh(H) - H."""
    target = np.asarray(d, float) * math.tan(math.radians(p["theta_deg"])) / p["h_N"]
    lo, hi = np.zeros_like(target), np.full_like(target, 1.0 - 1e-15)
    for _ in range(60):     # artanh(H) - H increases monotonically on [0, 1)
        mid = 0.5 * (lo + hi)
        below = np.arctanh(mid) - mid < target
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi) * p["h_N"]


def build(p):
    hn = p["h_N"]
    dp = hn / p["n_depth"]
    ga, nu, ub = flow(p)
    th = math.radians(p["theta_deg"])
    lf = round(p["length"] * p["n_depth"]) * dp
    lbed = lf + round(p["room"] * p["n_depth"]) * dp
    s = Scene(dim=2, dp=dp, coefh=p["coefh"],
              gravity=(p["g"] * math.sin(th), 0, -p["g"] * math.cos(th)),
              fluid=Fluid(rho0=1000.0, nu=nu))
    s.add_fluid(Box((0, 0, 0), (lf, 0, hn)),
                velocity=lambda x: np.stack([uniform_profile(x[:, 2], p), 0 * x[:, 0],
                                             0 * x[:, 0]], axis=1))
    # The upstream wall is thicker than the kernel support and reaches below the bed, and
    # the first `fixed_bed` h_N of bed next to it stand still: where a sliding belt meets
    # the wall the corner is singular (the belt drags the fluid into it), and at
    # h_N/dp = 20 a particle squeezed into the wall there after 5 s (a thin wall, or a belt
    # running on under the wall, leaked sooner). The measures start 4 h_N downstream.
    thick = (math.ceil(2.0 * s.h / dp) + 1) * dp
    fixed = round(p["fixed_bed"] * p["n_depth"]) * dp
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (fixed, 0, 0), (lbed, 0, 0)), name="belt",
               surface_velocity=(-ub, 0, 0), slip=p["slip"])
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (fixed, 0, 0)), name="fixed_bed",
               slip=p["slip"])
    s.add_wall(Box((-thick, 0, -thick), (0, 0, 4 * hn)), name="upstream", slip=p["slip"])
    s.set_hydrostatic_normal_to((0, 0, 1))
    # the surge's own speeds set c0, not the drop along the (endless) slope
    s.velocity_scale = ub
    s.length_scale = hn
    s.domain = ((-thick - dp, 0, -thick - dp), (lbed, 0, 5 * hn))
    s.shifting = p["shifting"]
    s.shifting_surface = p["shifting_surface"]
    s.shifting_continuity = p["shifting_continuity"]
    s.viscosity = p["viscosity"]
    s.diffusion = p["diffusion"]
    s.t_end = p["t_adv"] * hn / ub
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = min(s.t_end / 400, 0.1 * hn / ub)
    s.add_front_tracker("front", axis="x")
    s.add_front_profile_probe("behind_tip", [d * hn for d in station_distances(p).values()],
                              width=3 * dp, layer=dp,
                              n_layers=probe_layers(p),
                              depth_to=0.5 * p["length"] * hn)
    return s


def station_distances(p):
    """The three stations, in h_N behind the tip: the uniform zone (midway between 4 h_N
    off the upstream wall and 12 h_N behind the starting tip), 5 h_N and 1 h_N."""
    return {"uniform": 0.5 * p["length"] + 4.0, "5hN": 5.0, "1hN": 1.0}


def probe_layers(p):
    """Slabs of dp the probe samples at each station: the uniform depth h_N with 30 % to
    spare."""
    return math.ceil(1.3 * p["n_depth"])


def zero_flux_profile(z, h, ub):
    """Lubrication's local profile at depth h, zero flux under a belt at -U_b."""
    return 3.0 * ub / h ** 2 * (h * z - 0.5 * z * z) - ub


def averaged_profiles(run, since):
    """From the `behind_tip` probe, over its samples at t >= since: per station the mean
    top and the slab centres z and mean u of the slabs that held particles in at least
    half the samples; the mean depth behind the tip (bins of 2 dp), and the count."""
    p = run.case_params
    dp = p["h_N"] / p["n_depth"]
    pr = run.probes["behind_tip"]
    keep = pr["t"] >= since
    out = {"samples": int(keep.sum()), "stations": {}}
    n_layers = probe_layers(p)
    for i, key in enumerate(station_distances(p)):
        slabs = np.array([pr[f"u_s{i}_{j}"][keep] for j in range(n_layers)])
        seen = np.isfinite(slabs).sum(axis=1)
        js = np.nonzero(2 * seen >= keep.sum())[0]
        with np.errstate(invalid="ignore"):
            u = np.array([np.nanmean(slabs[j]) for j in js])
        out["stations"][key] = {"depth": float(np.nanmean(pr[f"top_s{i}"][keep])),
                                "z": ((js + 0.5) * dp).tolist(), "u": u.tolist()}
    bins = sorted(int(c.split("_")[1]) for c in pr if c.startswith("depth_"))
    tops = np.array([pr[f"depth_{k}"][keep] for k in bins])
    full = np.isfinite(tops).all(axis=1)
    out["surface"] = {"d": ((np.array(bins)[full] + 0.5) * 2 * dp).tolist(),
                      "h": tops[full].mean(axis=1).tolist()}
    return out


def _columns(x, z, dp, x0, x1):
    """Local depth (top particle + dp/2) in columns 2 dp wide between x0 and x1."""
    edges = np.arange(x0, x1 + 1e-12, 2 * dp)
    centres, depth = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (x >= a) & (x < b)
        if sel.any():
            centres.append(0.5 * (a + b))
            depth.append(z[sel].max() + 0.5 * dp)
    return np.array(centres), np.array(depth)


def evaluate(run):
    p = run.case_params
    hn = p["h_N"]
    dp = hn / p["n_depth"]
    ga, nu, ub = flow(p)
    a = run.state.arrays
    fluid = a["kind"] == 0
    x, z = a["pos"][fluid, 0], a["pos"][fluid, 1]
    u = a["vel"][fluid, 0]
    tip = float(x.max())
    out = {"h_N": hn, "U_b": ub, "nu": nu, "reynolds": p["Re"], "tip": tip / hn}

    # the front over time: speed smoothed over 2 h_N / U_b
    fr = run.probes["front"]
    t, xf = fr["t"], fr["value"]
    span = 2.0 * hn / ub
    speed = np.full(t.size, np.nan)
    for i in range(t.size):
        sel = (t >= t[i] - span) & (t <= t[i])
        if t[i] - t[0] >= span and sel.sum() >= 3:
            speed[i] = np.polyfit(t[sel], xf[sel], 1)[0] / ub
    late = t >= t[-1] * (1.0 - p["window"])
    out["front_velocity_final"] = float(np.polyfit(t[late], xf[late], 1)[0] / ub)
    calm = np.abs(speed) < 0.05
    k = t.size - 1
    while k >= 0 and calm[k]:
        k -= 1
    out["stationary_time"] = float(t[-1] - t[k + 1]) if k + 1 < t.size else 0.0
    out["stationary_time_adv"] = out["stationary_time"] * ub / hn

    # uniform zone depth
    xc, depth = _columns(x, z, dp, 4 * hn, tip - 12 * hn)
    if depth.size:
        out["uniform_depth"] = float(depth.mean())
        out["uniform_depth_rel_error"] = abs(depth.mean() - hn) / hn
    else:
        out["uniform_depth"] = out["uniform_depth_rel_error"] = math.nan

    # velocity profiles at three stations against the local zero-flux profile: the final
    # state alone, then averaged over the stationary period from the probe
    last = {}
    for name, dist in station_distances(p).items():
        sel = np.abs(x - (tip - dist * hn)) < 1.5 * dp
        if sel.sum() < 5:
            last[name] = math.nan
            continue
        h = z[sel].max() + 0.5 * dp
        ref = zero_flux_profile(z[sel], h, ub)
        layers = np.floor(z[sel] / dp).astype(int)
        diff = [np.mean(u[sel][layers == k] - ref[layers == k]) for k in np.unique(layers)]
        last[name] = float(np.sqrt(np.mean(np.square(diff))) / ub)
    out["profile_rmse_last_frame"] = last
    t_end = float(t[-1])
    since = t_end - max(out["stationary_time"], p["window"] * t_end)
    avg = averaged_profiles(run, since)
    rmse = {}
    for name, st in avg["stations"].items():
        zc, um = np.array(st["z"]), np.array(st["u"])
        rmse[name] = (float(np.sqrt(np.mean((um - zero_flux_profile(zc, st["depth"], ub))
                                            ** 2)) / ub) if zc.size >= 3 else math.nan)
    out["profile_rmse_by_station"] = rmse
    out["profile_rmse_rel"] = float(np.nanmax(list(rmse.values())))
    out["profile_average"] = {"from_t_adv": since * ub / hn, "samples": avg["samples"]}
    out["profiles_averaged"] = {k: {"depth": st["depth"] / hn,
                                    "z": (np.array(st["z"]) / hn).tolist(),
                                    "u": (np.array(st["u"]) / ub).tolist()}
                                for k, st in avg["stations"].items()}
    out["surface_averaged"] = {"d_over_hN": (np.array(avg["surface"]["d"]) / hn).tolist(),
                               "h_over_hN": (np.array(avg["surface"]["h"]) / hn).tolist()}

    # free surface against lubrication theory behind the tip
    xc, depth = _columns(x, z, dp, 4 * hn, tip)
    d = tip - xc
    h_lub = lubrication_depth(d, p)
    err = np.abs(depth - h_lub) / hn
    far = d > 2 * hn
    out["surface_rel_error"] = float(err[far].max()) if far.any() else math.nan
    order = np.argsort(d)
    bad = d[order][err[order] >= 0.05]
    out["lubrication_holds_from"] = float(bad.max() / hn) if bad.size else 0.0
    out["surface_profile"] = {"d_over_hN": (d[order] / hn).tolist(),
                              "h_over_hN": (depth[order] / hn).tolist(),
                              "lubrication_over_hN": (h_lub[order] / hn).tolist()}
    return out
