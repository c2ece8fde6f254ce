"""A dry heap: a column of polydisperse disks released on a plane collapses and comes
to rest as a heap; its angle of repose (2D, no fluid).

Set-up. `n_grains` disks, log-normal by number (median `d`, sigma of ln d `sigma`,
truncated to [d_min_ratio, d_max_ratio] x d), are packed without overlap
(sphdem.bodies.packing) at area fraction `fraction` in a column `column_width` d wide,
standing `lift` d above a plane floor, and fall under gravity. The grains are `material`
with the sliding friction `friction` and the rolling friction `rolling_friction`
(constant-torque rolling resistance: rolling disks need it to pile at all, as real
angular grains do through their shape). `soften` < 1 scales the contact stiffness down
for speed (the build warns with the overlap it then allows).

Figures (summary.json):
  angle_of_repose_deg: the mean of the two flanks' angles, each a least-squares line
    through the heap's surface (the top of the highest grain in bins of one median
    diameter) between `fit_low` and `fit_high` of the heap's height;
  angle_left_deg, angle_right_deg, heap_height, heap_base (m), n_on_heap;
  kinetic_over_released: the grains' kinetic energy at the end over the potential energy
    they released (at rest: -> 0), and whether it is below `rest_ratio`.

There is no closed-form angle for a heap of disks; measured 2D values with mu = 0.5 and
rolling friction 0.1 lie between about 20 and 30 degrees (e.g. Zhou et al. 2002 report
heap angles rising with both frictions, which validation would sweep).

    sphdem run cases/dry_heap_2d.py --out runs/heap
"""
import math

import numpy as np

from sphdem import Scene
from sphdem.bodies.materials import material
from sphdem.bodies.packing import LogNormal, pack
from sphdem.geometry import Box, Plane

PARAMS = {
    "n_grains": (300, "number of disks (about)"),
    "d": (0.01, "median diameter (m)"),
    "sigma": (0.3, "sigma of ln d of the log-normal size distribution"),
    "d_min_ratio": (0.6, "smallest diameter / d"),
    "d_max_ratio": (2.0, "largest diameter / d"),
    "fraction": (0.5, "area fraction of the initial column"),
    "column_width": (25.0, "width of the column / d"),
    "lift": (1.0, "gap between the column and the floor / d"),
    "material": ("limestone", "grain and floor material"),
    "friction": (0.5, "sliding friction coefficient"),
    "rolling_friction": (0.1, "rolling friction coefficient mu_r (torque mu_r R* F_n)"),
    "soften": (1.0, "contact stiffness factor (< 1: faster, more overlap; warned)"),
    "t_end": (2.5, "end time (s)"),
    "floor": (12.0, "half-length of the floor in column heights (rolling disks run far)"),
    "seed": (1, "packing seed"),
    "fit_low": (0.15, "flank fit from this fraction of the heap height"),
    "fit_high": (0.85, "... to this fraction"),
    "rest_ratio": (1e-4, "kinetic / released potential energy counted as at rest"),
}
CASE_NAME = "dry_heap_2d"
G = 9.81


def _column(p):
    """The column's box: width column_width d, height for n_grains at the fraction."""
    d = p["d"]
    width = p["column_width"] * d
    mean_area = math.pi / 4 * d * d * math.exp(2 * p["sigma"] ** 2)   # log-normal E[d^2]
    height = p["n_grains"] * mean_area / (p["fraction"] * width)
    z0 = p["lift"] * d
    return Box((-width / 2, 0.0, z0), (width / 2, 0.0, z0 + height)), width, height


def build(p):
    d = p["d"]
    mat = material(p["material"], friction=p["friction"],
                   rolling_friction=p["rolling_friction"])
    region, width, height = _column(p)
    sizes = LogNormal(d, p["sigma"], p["d_min_ratio"] * d, p["d_max_ratio"] * d)
    packing = pack(region, sizes, p["fraction"], dim=2, seed=p["seed"])
    s = Scene(dim=2, dp=p["d_min_ratio"] * d / 4, gravity=(0.0, 0.0, -G))
    s.default_material = mat
    s.rolling_resistance = "constant_torque"
    # a floor long enough for the run-out: a heap spreads a few column heights, but a
    # disk that rolls off it leaves the domain (with mu_r = 0.05 they roll ~1.5 m)
    half = width / 2 + p["floor"] * (height + p["lift"] * d)
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-half, 0, -d), (half, 0, 0)), name="floor")
    s.add_packing(packing, material=mat, name="g")
    if p["soften"] != 1.0:
        s.soften_contacts(p["soften"])
    s.domain = ((-half - d, 0.0, -2 * d), (half + d, 0.0, p["lift"] * d + 2.0 * height))
    s.velocity_scale = math.sqrt(2 * G * (height + p["lift"] * d))
    s.t_end = p["t_end"]
    s.output_interval = p["t_end"] / 10
    s.probe_interval = p["t_end"] / 100
    return s


def heap_angles(x, z, r, bin_width, low, high):
    """(left, right) flank angles (degrees), height and base of a heap of disks at x, z
    with radii r: the surface is the top of the highest disk per bin."""
    lo, hi = float((x - r).min()), float((x + r).max())
    edges = np.arange(lo, hi + bin_width, bin_width)
    idx = np.clip(np.digitize(x, edges) - 1, 0, edges.size - 2)
    top = np.full(edges.size - 1, np.nan)
    for k in range(edges.size - 1):
        here = idx == k
        if here.any():
            top[k] = float((z[here] + r[here]).max())
    mid = 0.5 * (edges[:-1] + edges[1:])
    ok = np.isfinite(top)
    mid, top = mid[ok], top[ok]
    peak = int(np.argmax(top))
    height = float(top[peak])
    angles = []
    for side in (slice(0, peak + 1), slice(peak, None)):
        xs, zs = mid[side], top[side]
        keep = (zs >= low * height) & (zs <= high * height)
        if keep.sum() < 3:
            angles.append(float("nan"))
            continue
        slope = np.polyfit(xs[keep], zs[keep], 1)[0]
        angles.append(math.degrees(math.atan(abs(slope))))
    return angles[0], angles[1], height, float(mid[-1] - mid[0])


def evaluate(run):
    p = run.case_params
    b = run.state.bodies
    rows = np.flatnonzero(b["rigid"] > 0)
    x, z = b["centre"][rows, 0], b["centre"][rows, 2]
    r = run.stepper.bodies.contacts.radius
    # the heap: grains in contact with the floor or other grains, near the column's axis
    on = b["contact_count"][rows] > 0
    left, right, height, base = heap_angles(x[on], z[on], r[on], p["d"], p["fit_low"],
                                            p["fit_high"])
    mass = b["mass"][rows]
    kinetic = 0.5 * float((mass * (b["vel"][rows] ** 2).sum(axis=1)).sum()
                          + np.einsum("bi,bi->", b["omega"][rows], b["angmom"][rows]))
    z0 = np.array([g.position[2] for g in run.scene.grains])
    released = float((mass * G * (z0 - z)).sum())
    ratio = kinetic / released if released > 0 else math.inf
    return {"angle_of_repose_deg": float(np.nanmean([left, right])),
            "angle_left_deg": left, "angle_right_deg": right,
            "heap_height": height, "heap_base": base, "n_grains": int(rows.size),
            "n_on_heap": int(on.sum()), "kinetic_over_released": ratio,
            "at_rest": bool(ratio < p["rest_ratio"]),
            "contact_substeps": int(run.stepper.bodies.contacts.substeps)}
