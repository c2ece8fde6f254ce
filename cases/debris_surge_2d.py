"""2D debris-flow surge with polydisperse boulders (paper's supplement, Fig. S5): a viscous
Newtonian matrix carrying rock boulders down a periodic slope at field scale.

Set-up: a bed (no-slip mDBC plane with contacts) inclined at `slope_deg` (gravity rotated;
x along the bed, z normal to it), periodic in x over L. At t = 0 a slug of depth h0 fills
the first `slug` fraction of L, at rest, with boulders (diameters uniform in
[d_min, d_max] by number, limestone) packed in it to the area fraction `phi`. The slug
collapses into a surge whose front runs down the periodic channel and catches its own tail
within a lap: at the default Reynolds number (above Benjamin-Yih's (5/6) cot(theta), at
which a uniform film is unstable to roll waves) it settles into a travelling surge, one
per period, a roll wave (Zanuttigh & Lamberti 2007 for debris flows).

Measured (`columns` probe of the fluid top, with the tops of the boulders): the flow
height h_max(t) (the highest column, boulders included, as a radar sees it), the surge's
velocity U_f(t) (the shift of the fluid's depth profile over 0.5 s, by cross-correlation:
the celerity of the wave), the front x_f(t) (the steepest descent of the fluid's depth
profile: the bore face), and the Froude number
Fr = U_f / sqrt(g h_max cos(theta)), each as a time series, with mean and spread over the
stationary window [t_avg, t_end]; h_max / its window mean (the paper's Fig. S5); and where
the boulders go: `front_enrichment` = boulder fraction within `head` h0 behind the front /
boulder fraction of the whole flow (1: evenly spread, > 1: a boulder-rich front).

Model references (approximate, of the pure matrix): the mixture's mean velocity against the
Nusselt film of the channel's mean depth (`mean_velocity_uniform`), and the surge celerity
against a roll wave's, u + sqrt(g h cos theta) at its critical point (Dressler 1949; here
with the uniform film's u and h: `celerity_shallow_water`).

Field reference: surges of the Real torrent (Lapillonne et al. 2023, NHESS 23:1241) with
Froude numbers near 1 (one front of 1.8 m at about 3 m/s: Fr ~ 0.7). `froude_uniform` is
the Froude number of the uniform (Nusselt) film of the channel's mean depth, mean speed
g sin(theta) h^2 / (3 nu).
"""
import math

import numpy as np

from sphdem import Box, Fluid, Plane, Scene
from sphdem.bodies.materials import material
from sphdem.bodies.packing import Uniform, pack

PARAMS = {
    "phi": (0.0, "area fraction of boulders in the initial slug"),
    "seed": (1, "seed of the boulder packing"),
    "h0": (2.0, "initial slug depth (m)"),
    "slope_deg": (10.0, "bed slope (degrees)"),
    "nu": (0.18, "kinematic viscosity of the matrix (m^2/s)"),
    "rho": (2000.0, "density of the matrix (kg/m^3)"),
    "d_min": (0.4, "smallest boulder diameter (m)"),
    "d_max": (0.9, "largest boulder diameter (m)"),
    "n_depth": (20, "particles across h0 (h0 / dp)"),
    "L_over_h0": (10.0, "periodic length / h0"),
    "slug": (0.5, "fraction of the period the initial slug fills"),
    "t_end": (40.0, "end time (s)"),
    "t_avg": (20.0, "start of the stationary window (s)"),
    "head": (2.5, "length of the front's head zone, in h0"),
    "material": ("limestone", "boulder material"),
    "friction": (-1.0, "boulder sliding friction (bed and boulders); < 0: the material's "
                       "(limestone: 0.35)"),
    "boulder_density": (-1.0, "boulder density (kg/m^3); < 0: the material's (limestone: "
                              "2700)"),
    "grain_pressure": ("fluid_pairs", "how the fluid's pressure reaches the boulders: "
                                      "'fluid_pairs' or 'solid_pairs' (gaps to the bed and "
                                      "each other under 2h keep their pressure; "
                                      "sphdem models)"),
    "g": (9.81, "gravity (m/s^2)"),
    "frames": (40, "number of output frames"),
}
CASE_NAME = "debris_surge_2d"


def geometry(p):
    dp = p["h0"] / p["n_depth"]
    L = round(p["L_over_h0"] * p["n_depth"]) * dp
    slug = round(p["slug"] * L / dp) * dp
    return dp, L, slug


def uniform_film(p):
    """Mean depth of the channel and the Nusselt film of that depth: (h, mean speed, Fr, Re)."""
    dp, L, slug = geometry(p)
    th = math.radians(p["slope_deg"])
    h = p["h0"] * slug / L
    u = p["g"] * math.sin(th) * h * h / (3.0 * p["nu"])
    return h, u, u / math.sqrt(p["g"] * h * math.cos(th)), u * h / p["nu"]


def packing(p):
    if p["phi"] <= 0:
        return None
    dp, L, slug = geometry(p)
    return pack(Box((0, 0, 0), (slug, 0, p["h0"])), Uniform(p["d_min"], p["d_max"]),
                p["phi"], dim=2, seed=int(p["seed"]), gap=0.5 * dp)


def build(p):
    dp, L, slug = geometry(p)
    th = math.radians(p["slope_deg"])
    h0 = p["h0"]
    s = Scene(dim=2, dp=dp, gravity=(p["g"] * math.sin(th), 0, -p["g"] * math.cos(th)),
              fluid=Fluid(rho0=p["rho"], nu=p["nu"]))
    s.set_periodic("x", 0.0, L)
    s.add_fluid(Box((0, 0, 0), (slug, 0, h0)))
    overrides = {k: p[key] for k, key in (("friction", "friction"),
                                          ("density", "boulder_density")) if p[key] >= 0}
    rock = material(p["material"], **overrides)
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (L, 0, 0)), name="bed", material=rock)
    boulders = packing(p)
    if boulders is not None:
        s.add_packing(boulders, material=rock, name="boulder")
    s.set_hydrostatic_normal_to((0, 0, 1))
    s.grain_pressure = p["grain_pressure"]
    # the surge's speed, not the drop along the endless slope, sets c0: the dam-break
    # front of the slug, 2 sqrt(g h0) (Ritter 1892), is the fastest it gets
    s.velocity_scale = 2.0 * math.sqrt(p["g"] * math.cos(th) * h0)
    s.length_scale = h0
    s.domain = ((0.0, 0, -0.5 * h0), (L, 0, 4.0 * h0))
    s.t_end = p["t_end"]
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = min(0.05, s.t_end / 200)
    s.add_column_probe("columns", 0.0, L, int(round(L / (2 * dp))))
    s.add_momentum_probe("mixture")
    return s


def boulder_radii(run, p):
    """Radius of each grain of run.grains, in its order (grain 'boulderK' is the packing's
    K-th)."""
    radii = packing(p).radii
    return np.array([radii[int(name[len("boulder"):])] for name in run.grains])


def flow_depth(run, p, radii):
    """(t, x of the columns, fluid depth, flow depth (n_t, n_x)): the fluid top, and the
    same with the tops of the boulders (radii in run.grains' order)."""
    dp, L, slug = geometry(p)
    col = run.probes["columns"]
    t = col["t"]
    n = len(col) - 1
    x = (np.arange(n) + 0.5) * L / n
    fluid = np.nan_to_num(np.stack([col[f"top_{i}"] for i in range(n)], axis=1), nan=0.0)
    depth = fluid
    if run.grains:
        for k, g in enumerate(run.grains.values()):
            c = g["centre"][:, [0, 2]]
            r = radii[k]
            # the grain series is sampled with the probes
            dx = x[None, :] - c[:, :1]
            dx -= L * np.round(dx / L)
            inside = np.abs(dx) < r
            top = c[:, 1:2] + np.sqrt(np.clip(r * r - dx * dx, 0.0, None))
            depth = np.where(inside, np.maximum(depth, top[: len(t)]), depth)
    return t, x, fluid, depth


def front_positions(x, depth):
    """The front per sample: the steepest descent of the depth profile (smoothed over
    three columns, cyclic), the bore face of a roll wave or the snout of the slug."""
    smooth = (np.roll(depth, 1, axis=1) + depth + np.roll(depth, -1, axis=1)) / 3.0
    slope = np.roll(smooth, -1, axis=1) - np.roll(smooth, 1, axis=1)
    return x[np.argmin(slope, axis=1)]


def celerity(t, x, depth, L, lag_time=0.5):
    """Speed of the depth profile: the cyclic shift that best maps the profile `lag_time`
    earlier onto the current one (circular cross-correlation by FFT, refined by a
    parabola through the peak), over the time between them; NaN for the first samples.
    Robust to where a boulder or a splash pokes out, unlike tracking one column."""
    n = x.size
    dx = L / n
    lag = max(1, int(round(lag_time / max(np.median(np.diff(t)), 1e-12))))
    spec = np.fft.rfft(depth - depth.mean(axis=1, keepdims=True), axis=1)
    speed = np.full(t.size, np.nan)
    for k in range(lag, t.size):
        corr = np.fft.irfft(spec[k] * np.conj(spec[k - lag]), n)
        j = int(np.argmax(corr))
        a, b, c = corr[j - 1], corr[j], corr[(j + 1) % n]
        frac = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) < 0 else 0.0
        shift = (j + frac) * dx
        if shift > 0.5 * L:
            shift -= L
        speed[k] = shift / (t[k] - t[k - lag])
    return speed


def boulder_enrichment(run, p, radii, t, x, depth, front, window):
    """Mean over the window of (boulder fraction of the head zone / of the whole flow)."""
    if not run.grains:
        return None, None
    dp, L, slug = geometry(p)
    area = math.pi * radii ** 2
    centres = np.stack([g["centre"][: len(t), 0] for g in run.grains.values()], axis=1)
    head = p["head"] * p["h0"]
    dx_col = L / x.size
    ratios, behind = [], []
    for k in np.flatnonzero(window):
        d = (front[k] - centres[k]) % L          # distance of each boulder behind the front
        in_head = d < head
        col_d = (front[k] - x) % L
        flow_head = depth[k][col_d < head].sum() * dx_col
        flow_all = depth[k].sum() * dx_col
        if flow_head <= 0 or flow_all <= 0:
            continue
        ratios.append((area[in_head].sum() / flow_head) / (area.sum() / flow_all))
        behind.append(float(np.average(d, weights=area)) / p["h0"])
    if not ratios:
        return None, None
    return float(np.mean(ratios)), float(np.mean(behind))


def evaluate(run):
    p = run.case_params
    dp, L, slug = geometry(p)
    th = math.radians(p["slope_deg"])
    # the packing is rebuilt once (it is seeded: the same radii as at build)
    radii = boulder_radii(run, p) if run.grains else np.zeros(0)
    t, x, fluid_depth, depth = flow_depth(run, p, radii)
    hmax = depth.max(axis=1)
    front = front_positions(x, fluid_depth)
    uf = celerity(t, x, fluid_depth, L)
    fr = uf / np.sqrt(p["g"] * hmax * math.cos(th))
    window = t >= p["t_avg"]
    if window.sum() < 3:
        window = t >= 0.5 * t[-1]
    u_front = float(np.nanmean(uf[window]))
    h_mean = float(hmax[window].mean())
    enrichment, behind = boulder_enrichment(run, p, radii, t, x, depth, front, window)
    h_u, u_u, fr_u, re_u = uniform_film(p)
    n_boulders = len(run.grains)
    solid = float(np.sum(math.pi * radii ** 2))
    mix = run.probes["mixture"]
    u_mix = float(mix["mixture_ux"][mix["t"] >= t[window][0]].mean())
    # a roll wave's celerity passes its critical point, u + sqrt(g h cos theta) (Dressler
    # 1949); with the uniform film of the mean depth as that point: an estimate, not exact
    c_sw = u_u + math.sqrt(p["g"] * h_u * math.cos(th))
    return {
        "reference": "field: Real torrent surges, Fr ~ 1 (Lapillonne et al. 2023); model: "
                     "Nusselt film of the mean depth",
        "n_boulders": n_boulders, "phi_slug": solid / (slug * p["h0"]),
        "front_velocity": u_front,
        "front_velocity_spread": float(np.nanstd(uf[window])),
        "flow_height": h_mean, "flow_height_spread": float(hmax[window].std()),
        "froude": float(u_front / math.sqrt(p["g"] * h_mean * math.cos(th))),
        "froude_spread": float(np.nanstd(fr[window])),
        "max_height_normalised_range": [float(hmax[window].min() / h_mean),
                                        float(hmax[window].max() / h_mean)],
        "front_enrichment": enrichment, "boulders_behind_front_h0": behind,
        "mean_velocity": u_mix, "mean_velocity_uniform": u_u,
        "celerity_shallow_water": c_sw, "celerity_rel_to_shallow_water": u_front / c_sw - 1.0,
        "mean_depth": h_u, "froude_uniform": fr_u, "reynolds_uniform": re_u,
        "roll_wave_threshold_re": 5.0 / 6.0 / math.tan(th),
        "series_t": t.tolist(), "series_front": front.tolist(),
        "series_front_velocity": uf.tolist(), "series_flow_height": hmax.tolist(),
        "series_froude": fr.tolist(),
    }
