"""2D debris-flow surges with polydisperse boulders (issue 10 part 3): writes
validation/report/debris.{md,json} and validation/report/debris_*.png.

Runs `cases/debris_surge_2d.py` (a 2 m slug of a viscous matrix, nu = 0.18 m^2/s, on a
10 degree periodic slope 20 m long, limestone boulders 0.4-0.9 m) as a `sphdem sweep` over
the boulder fraction phi = 0, 0.2, 0.4, 0.5 into validation/runs/debris/ (completed runs
are read, interrupted ones continue from their checkpoint). Reports, per phi: the front
velocity, flow height and Froude number with their mean and spread over the stationary
window (t = 20-40 s), h_max over its window mean (the paper's Fig. S5), where the boulders
go, and a space-time diagram of the depth; against the Froude numbers of the Real torrent's
surges (Lapillonne et al. 2023: near 1; a 1.8 m front at about 3 m/s, Fr ~ 0.7).

    python validation/debris.py [--phi 0,0.2,0.4,0.5] [--workers 2] [--report-only]
"""
import argparse
import json
import math
import os

import numpy as np

from common import (ROOT, archive_run, code_version, completed_runs, plt, refuse_to_drop,
                    restore_runs, savefig, table, write_section)

CASE = os.path.join(ROOT, "cases", "debris_surge_2d.py")
RUNS_DIR = os.path.join(ROOT, "validation", "runs", "debris")
# Lapillonne et al. (2023), Real torrent: Froude numbers "near critical", one 1.8 m front
# at about 3 m/s (Fr ~ 0.7, as the issue quotes it); the range the runs are set against
FIELD = {"near": 1.0, "front_1.8m": 0.7}
FIELD_FR = (FIELD["front_1.8m"], FIELD["near"])
# a boulder sample is on the bed when its bottom is this close to it (m: 0.1 dp at h0/dp = 20)
# the fluid's normal force over the boulders' Archimedes force above which they are lifted
LIFTED = 1.1
ON_BED_SHARE = 0.5       # "the boulders sit on the bed" needs at least this share of samples
# what holds the boulders back: phi = 0.2 with their Coulomb friction below tan(10 deg)
# (phi = 0.2): their Coulomb friction below tan(10 deg), none, and boulders as dense as
# the matrix (neutrally buoyant, limestone's friction)
SENSITIVITY_DIR = os.path.join(ROOT, "validation", "runs", "debris_sensitivity")
SENSITIVITY_PHI = 0.2
SENSITIVITY = {"friction_0.1": ("friction=0.1",), "friction_0": ("friction=0",),
               "neutral": ("boulder_density=2000",),
               "solid_pairs": ("grain_pressure=solid_pairs",),
               # is solid_pairs' sub-dp cushion numerical? the same run with a finer dp
               "solid_pairs_n30": ("grain_pressure=solid_pairs", "n_depth=30")}
# the matrix alone at the finer dp of solid_pairs_n30: does the refinement slow the matrix
# too, or only the mixture? (run with --sensitivity, kept out of the sensitivity's table)
MATRIX_RESOLUTION_DIR = os.path.join(ROOT, "validation", "runs", "debris_resolution", "matrix_n30")
MATRIX_RESOLUTION = ("phi=0", "n_depth=30")


def load():
    return sorted(completed_runs(RUNS_DIR), key=lambda s: s["params"]["phi"])


def depth_map(s):
    """(t, x, depth) from the run's columns probe (fluid tops only)."""
    a = np.genfromtxt(os.path.join(s["dir"], "probes", "columns.csv"), delimiter=",", names=True)
    cols = [c for c in a.dtype.names if c.startswith("top_")]
    d = np.nan_to_num(np.stack([a[c] for c in cols], axis=1))
    L = s["params"]["L_over_h0"] * s["params"]["h0"]
    return a["t"], (np.arange(len(cols)) + 0.5) * L / len(cols), d


def figures(runs):
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    for s in runs:
        t = np.array(s["series_t"])
        lab = f"phi = {s['params']['phi']:.1f}"
        ax[0].plot(t, s["series_froude"], lw=0.8, label=lab)
        h = np.array(s["series_flow_height"])
        ax[1].plot(t, h / s["flow_height"], lw=0.8, label=lab)
    for v, txt in ((FIELD["near"], f"Real torrent, Fr ~ {FIELD['near']:g}"),
                   (FIELD["front_1.8m"], f"1.8 m front, Fr ~ {FIELD['front_1.8m']:g}")):
        ax[0].axhline(v, color="k", ls=":", lw=0.8)
        ax[0].text(0.5, v, txt, fontsize=7, va="bottom")
    if runs:
        t_avg = runs[0]["params"]["t_avg"]
        for a in ax:
            a.axvspan(t_avg, runs[0]["params"]["t_end"], color="0.93")
    ax[0].set(xlabel="t (s)", ylabel="Fr = U_f / sqrt(g h cos theta)", ylim=(0, 3),
              title="Froude number of the surge front")
    ax[1].set(xlabel="t (s)", ylabel="h_max / mean over the window",
              title="normalised maximal flow height (Fig. S5)", ylim=(0, 2))
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=8)
    first = savefig(fig, "debris_froude.png")
    fig, axes = plt.subplots(1, max(len(runs), 1), figsize=(3.6 * max(len(runs), 1), 4.2),
                             squeeze=False)
    for a, s in zip(axes[0], runs):
        t, x, d = depth_map(s)
        im = a.pcolormesh(x, t, d, shading="auto", vmin=0, vmax=1.5 * s["params"]["h0"])
        a.set(xlabel="x (m)", ylabel="t (s)", title=f"depth, phi = {s['params']['phi']:.1f}")
    if runs:
        fig.colorbar(im, ax=axes[0][-1], label="fluid depth (m)")
    second = savefig(fig, "debris_depth_map.png")
    return first, second


def submerged_area(radius, centre_z, level):
    """Area of the disk (radius, centre height) below the fluid level, per unit width."""
    y = np.clip(level - centre_z, -radius, radius)      # the level over the centre
    above = radius ** 2 * np.arccos(y / radius) - y * np.sqrt(radius ** 2 - y ** 2)
    return math.pi * radius ** 2 - above


def boulder_record(s):
    """What the findings read of the boulders over the window, from grains.h5 and the
    columns probe, kept in the run's record.json (archived) since a run's grains.h5 can be
    over the archive's limit: the share of samples whose bottom is within 0.1 dp of the
    bed, their mean downslope speed, and their force budget (sums over the boulders,
    window means, N per m of width): along the slope gravity, the fluid and the contacts;
    normal to it the weight, the fluid, the contacts and the Archimedes force of each
    boulder's part under the fluid's surface (the columns probe at its x); and the 5th,
    50th and 95th percentiles of the boulders' gap to the bed, in dp. A record made before
    the budget (the gaps) was kept has none (None)."""
    record = os.path.join(s["dir"], "record.json")
    path = os.path.join(s["dir"], "grains.h5")
    kept = {}
    if os.path.exists(record):
        with open(record) as f:
            kept = json.load(f)
    if not os.path.exists(path) or ("budget" in kept and "bed_gap_dp" in kept):
        return {"boulders_on_bed": kept["boulders_on_bed"], "boulder_speed": kept["boulder_speed"],
                "budget": kept.get("budget"), "bed_gap_dp": kept.get("bed_gap_dp")}
    import h5py

    from common import case
    mod = case("debris_surge_2d")
    p = s["params"]
    with h5py.File(path, "r") as f:
        t = f["time"][:]
        window = t >= p["t_avg"]
        centre = f["centre"][:][window]
        vx = f["vel"][:][window][:, :, 0]
        fluid = f["force"][:][window]
        contact = f["contact_force"][:][window]
    radii = mod.packing(p).radii
    names = sorted(s["grains"], key=lambda k: int(k.replace("boulder", "")))
    mass = np.array([s["grains"][k]["mass"] for k in names])
    z = centre[:, :, 2]
    theta = math.radians(p["slope_deg"])
    g_n, g_t = p["g"] * math.cos(theta), p["g"] * math.sin(theta)
    # the fluid's level over each boulder: the columns probe's sample nearest in time
    tc, xc, top = depth_map(s)
    L = p["L_over_h0"] * p["h0"]
    rows = np.abs(tc[None, :] - t[window][:, None]).argmin(axis=1)
    cols = np.clip((np.mod(centre[:, :, 0], L) / L * len(xc)).astype(int), 0, len(xc) - 1)
    level = top[rows[:, None], cols]
    sub = submerged_area(radii[None, :], z, level)
    dp = p["h0"] / p["n_depth"]
    out = {"boulders_on_bed": float(((z - radii[None, :]) < 0.1 * dp).mean()),
           "boulder_speed": float(vx.mean()),
           "bed_gap_dp": [float(q) for q in np.percentile((z - radii[None, :]) / dp,
                                                          [5, 50, 95])],
           "budget": {
               "gravity_x": float(mass.sum() * g_t),
               "fluid_x": float(fluid[:, :, 0].sum(axis=1).mean()),
               "contact_x": float(contact[:, :, 0].sum(axis=1).mean()),
               "weight_n": float(mass.sum() * g_n),
               "fluid_n": float(fluid[:, :, 2].sum(axis=1).mean()),
               "contact_n": float(contact[:, :, 2].sum(axis=1).mean()),
               "archimedes_submerged": float((p["rho"] * g_n * sub).sum(axis=1).mean()),
               "submerged_share": float(sub.sum() / (math.pi * radii ** 2).sum() / len(sub)),
           }}
    with open(record, "w") as f:
        json.dump(out, f)
    archive_run(s["dir"])
    return out


def boulders_on_bed(s):
    r = boulder_record(s)
    return r["boulders_on_bed"], r["boulder_speed"]


def boulder_properties(p):
    """(density, friction) of the run's boulders: the overrides, else the material's."""
    from sphdem.bodies.materials import material
    m = material(p["material"])
    return (p["boulder_density"] if p.get("boulder_density", -1.0) >= 0 else m.density,
            p["friction"] if p.get("friction", -1.0) >= 0 else m.friction)


def against_field(fr, spread):
    lo, hi = FIELD_FR
    if fr + spread < lo:
        return "below"
    if fr - spread > hi:
        return "above"
    return "within"


def bulk_froude(s):
    """The mixture's mean velocity over sqrt(g h_max cos theta): a Froude number that does
    not depend on what the depth pattern's speed follows."""
    p = s["params"]
    return s["mean_velocity"] / math.sqrt(p["g"] * s["flow_height"]
                                          * math.cos(math.radians(p["slope_deg"])))


def _sensitivity_runs():
    return {name: s for name in SENSITIVITY
            for s in completed_runs(os.path.join(SENSITIVITY_DIR, name))}


def _budget_text(label, s, budget):
    """One run's force budget in words: what drives and resists along the slope, and how
    much of the Archimedes force the fluid supplies normal to it."""
    kn = lambda v: f"{v / 1e3 + 0.0:.1f}".replace("-0.0", "0.0")
    rho_b, mu = boulder_properties(s["params"])
    fx, cx, gx = budget["fluid_x"], budget["contact_x"], budget["gravity_x"]
    support = budget["fluid_n"] / budget["archimedes_submerged"]
    buoyant = budget["weight_n"] - budget["archimedes_submerged"]
    coulomb = abs(cx) / budget["contact_n"] if budget["contact_n"] > 0 else float("nan")
    text = (f"{label}: gravity {kn(gx)}, the fluid {kn(fx)} ("
            + ("drives" if fx > 0.05 * gx else "resists" if fx < -0.05 * gx else "neither")
            + f"), the contacts {kn(cx)} kN/m along the slope"
            + (f" (|tangential| / normal = {coulomb:.2f} against friction {mu:g}"
               + (": sliding at the Coulomb limit" if abs(coulomb - mu) < 0.05 * max(mu, 0.1)
                  else "") + ")" if math.isfinite(coulomb) and mu > 0 else "")
            + f"; normal to it the fluid supplies {support:.0%} of the Archimedes force of "
              f"their part under the surface ({budget['submerged_share']:.0%} of their area), "
              f"so the bed carries {kn(budget['contact_n'])} kN/m against a buoyant weight of "
              f"{kn(buoyant)}")
    return text


def findings(runs):
    """What the runs show, with their numbers (empty until phi = 0 and one phi > 0 ran);
    every verdict is computed from the runs."""
    pure = [s for s in runs if s["params"]["phi"] == 0]
    laden = [s for s in runs if s["params"]["phi"] > 0]
    if not pure or not laden:
        return ""
    p0 = pure[0]
    lo, hi = FIELD_FR
    field = f"the field's {lo:g}-{hi:g}"
    out = []
    # the matrix alone: a wave faster than the fluid (a roll wave where Re is past the
    # threshold), or not
    wave = p0["front_velocity"] > p0["mean_velocity"]
    out.append(
        f"The matrix alone: the depth pattern travels at U_f = {p0['front_velocity']:.2f} m/s, "
        + (f"faster than the fluid ({p0['mean_velocity']:.2f} m/s mean): a wave"
           + (f" (Re = {p0['reynolds_uniform']:.1f}, past the roll-wave threshold "
              f"{p0['roll_wave_threshold_re']:.1f})" if p0["reynolds_uniform"]
              > p0["roll_wave_threshold_re"] else "")
           if wave else f"no faster than the fluid ({p0['mean_velocity']:.2f} m/s mean)")
        + f", {p0['celerity_rel_to_shallow_water']:+.0%} from u + sqrt(g h cos theta) of the "
          f"uniform film (Dressler's critical point); Fr = {p0['froude']:.2f} ± "
          f"{p0['froude_spread']:.2f}, {against_field(p0['froude'], p0['froude_spread'])} "
          f"{field}.")
    out[-1] += _matrix_resolution(p0)
    # with boulders: does U_f follow the boulders rather than a front?
    parts, tracking = [], []
    for s in laden:
        _, v_b = boulders_on_bed(s)
        follows = (s["front_velocity"] < s["mean_velocity"]
                   or abs(s["front_velocity"] - v_b) <= s["front_velocity_spread"] + 0.1 * v_b)
        if follows:
            tracking.append(s)
        parts.append(f"phi = {s['params']['phi']:g}: U_f = {s['front_velocity']:.2f} m/s against "
                     f"the fluid's {s['mean_velocity']:.2f} and the boulders' {v_b:.2f}, "
                     f"Fr = {s['froude']:.2f} ± {s['froude_spread']:.2f} "
                     f"({against_field(s['froude'], s['froude_spread'])} {field})")
    text = "With boulders: " + "; ".join(parts) + "."
    if tracking:
        text += (" At phi = " + ", ".join(f"{s['params']['phi']:g}" for s in tracking)
                 + " the depth pattern moves with the boulders (no faster than the fluid, or "
                   "within its spread of their speed): U_f is the celerity of the humps the "
                   "boulders carry, not of a front, and Fr built on it is no front Froude "
                   "number.")
    bulk = [(s, bulk_froude(s)) for s in pure + laden]
    text += (" The bulk Froude number, the mean velocity over sqrt(g h_max cos theta), which "
             "needs no front: " + ", ".join(
                 f"{b:.2f} at phi = {s['params']['phi']:g}" for s, b in bulk)
             + "; " + ", ".join(f"{against_field(b, 0.0)} {field} at phi = "
                                f"{s['params']['phi']:g}" for s, b in bulk) + ". The mixture "
             f"moves at {min(s['mean_velocity'] for s in laden) / p0['mean_velocity']:.0%}-"
             f"{max(s['mean_velocity'] for s in laden) / p0['mean_velocity']:.0%} of the pure "
             "matrix's speed.")
    out.append(text)
    # what holds the boulders back: the sensitivity runs, and the force budgets
    sens = _sensitivity_runs()
    base = next((s for s in laden if s["params"]["phi"] == SENSITIVITY_PHI), None)
    if sens and base is not None:
        gap = p0["froude"] - base["froude"]
        shares = {name: (s["froude"] - base["froude"]) / gap for name, s in sens.items()}
        text = (f"What holds the flow back (phi = {SENSITIVITY_PHI:g}, the sensitivity runs "
                f"below): of the drop in Fr from the pure matrix's {p0['froude']:.2f} to "
                f"{base['froude']:.2f}, " + ", ".join(
                    f"{_sensitivity_label(sens[name])} recovers {100 * q:.0f} %"
                    for name, q in shares.items()) + ". ")
        big = [name for name, q in shares.items() if q >= 0.5]
        text += ("None of these accounts for most of it."
                 if not big else " and ".join(_sensitivity_label(sens[n]) for n in big)
                 + " accounts for most of it.")
        out.append(text)
    # each run's record read once: the budget, the gaps and the share on the bed
    records = {s["dir"]: boulder_record(s) for s in laden + list(sens.values())}
    budgets = [(s, records[s["dir"]]["budget"]) for s in laden]
    with_budget = [(f"phi = {s['params']['phi']:g}", s, b) for s, b in budgets if b]
    with_budget += [(_sensitivity_label(s), s, records[s["dir"]]["budget"])
                    for s in sens.values() if records[s["dir"]]["budget"]]
    if with_budget:
        text = ("The boulders' force budget over the window (sums over the boulders): "
                + "; ".join(_budget_text(label, s, b) for label, s, b in with_budget) + ".")
        short = [(label, b) for label, _, b in with_budget
                 if b["fluid_n"] < 0.9 * b["archimedes_submerged"]]
        if short:
            text += (" The fluid holds up only "
                     + _span_pct([b["fluid_n"] / b["archimedes_submerged"] for _, b in short])
                     + " of the boulders' Archimedes force ("
                     + ", ".join(label for label, _ in short) + "), so the bed carries what "
                     "the fluid should, and the contacts' friction acts on that load too. A "
                     "boulder on the bed has a gap under it narrower than 2h, where the fluid "
                     "is not resolved (the suspension's failure, validation/report/suspension.md): "
                     "the pressure that would push it up there is missing. That is the "
                     "method's failure, not the field's physics: a fixed disk 4 dp in radius "
                     "in a tank at rest feels 0.99 of its Archimedes force 2 dp above the "
                     "floor, 0.33 at 0.5 dp, and touching it is pushed down with 1.24 times "
                     "it (tests/test_grain_gaps.py, "
                     "test_buoyancy_is_lost_in_a_gap_to_the_bed_under_2h); with "
                     "grain_pressure = solid_pairs, the bed's particles pushing across the "
                     "gap with their mDBC pressure, it feels 0.87 of it touching and 0.98 "
                     "at 0.5 dp (test_solid_pairs_keep_the_buoyancy_in_a_gap_to_the_bed).")
        lifted = [(label, s, b) for label, s, b in with_budget
                  if b["fluid_n"] > LIFTED * b["archimedes_submerged"]]
        if lifted:
            text += " " + _lifted_text(lifted, p0, records)
        out.append(text)
    missing = [f"{s['params']['phi']:g}" for s, b in budgets if not b]
    if missing:
        out.append("No force budget for phi = " + ", ".join(missing) + ": their grains.h5 is "
                   "over the archive's limit and was made before record.json kept the budget "
                   "(a re-run keeps it).")
    on_bed = [(s, records[s["dir"]]["boulders_on_bed"]) for s in laden]
    sit = [f"{s['params']['phi']:g}" for s, q in on_bed if q >= ON_BED_SHARE]
    out.append(
        "Share of the window's boulder samples within 0.1 dp "
        f"({0.1 * p0['params']['h0'] / p0['params']['n_depth']:g} m) of the bed: "
        + ", ".join(f"{q:.0%} at phi = {s['params']['phi']:g}" for s, q in on_bed)
        + (f" (on the bed at phi = {', '.join(sit)})" if sit else "")
        + ". In 2D a boulder is a cylinder across the whole channel, so the matrix can pass "
          "only over it, not around it; that 2D overstates the blocking is a hypothesis these "
          "runs cannot test. The matrix viscosity, the boulder density and the bed friction "
          "are the case's parameters (`--set nu=`, `rho=`, `material=`, `friction=`, "
          "`boulder_density=`) and were not calibrated to the field.")
    return "\nFindings.\n\n" + "\n\n".join(out) + "\n"


def _lifted_text(lifted, pure, records):
    """The runs whose fluid force normal to the bed is more than Archimedes': where the
    boulders ride, what carries them, the mixture's speed against the pure matrix's as an
    effective viscosity (a viscous film's speed goes as 1 / mu) beside Krieger-Dougherty's
    for disks at the placed fraction, and, for solid_pairs runs whose boulders ride under
    one dp off the bed, what is known of that cushion (records: boulder_record by run
    folder)."""
    from sphdem.analytic import krieger_dougherty
    parts, cushion = [], []
    for label, s, b in lifted:
        rec = records[s["dir"]]
        gap = rec.get("bed_gap_dp")
        if gap and gap[1] < 1.0 and grain_pressure(s["params"]) == "solid_pairs":
            cushion.append(label)
        parts.append(f"{label}: the fluid carries {b['fluid_n'] / b['archimedes_submerged']:.0%} "
                     f"of the Archimedes force and the contacts "
                     f"{b['contact_n'] / b['weight_n']:.0%} of the weight; "
                     + (f"the boulders ride {gap[1]:.2f} dp above the bed (median; 5-95 % "
                        f"{gap[0]:.2f}-{gap[2]:.2f} dp), " if gap else "")
                     + f"{rec['boulders_on_bed']:.0%} of the samples within 0.1 dp of it; the "
                     f"mixture moves at {s['mean_velocity']:.2f} m/s, the pure matrix's "
                     f"{pure['mean_velocity']:.2f} over "
                     f"{pure['mean_velocity'] / s['mean_velocity']:.2f}, against "
                     f"Krieger-Dougherty's mu_r = {krieger_dougherty(s['phi_slug']):.2f} at "
                     f"phi = {s['phi_slug']:.2f} (phi_m 0.82)")
    text = "More than Archimedes: " + "; ".join(parts) + "."
    if cushion:
        text += (" With " + ", ".join(cushion) + " the boulders float on a pressure "
                 "cushion thinner than the particle spacing, which the method does not "
                 "resolve; it comes with the flow, since a free disk of twice the fluid's "
                 "density settles onto the floor of a tank at rest with the same model "
                 "(tests/test_grain_gaps.py, test_a_heavy_disk_settles_onto_the_floor_with_"
                 "solid_pairs). Whether a boulder sliding over the bed in this matrix would be "
                 "lifted that much (a cylinder sliding by a wall in Stokes flow feels no lift) "
                 "is not established by these runs.")
        text += _cushion_resolution(lifted, records)
    return text


def _solid_pairs_at_some_dp(s):
    """Whether run `s` is the baseline with grain_pressure = solid_pairs and at most its
    resolution changed: the runs a refinement of the cushion compares."""
    return (grain_pressure(s["params"]) == "solid_pairs"
            and _sensitivity_label(s).split(" and h0/dp")[0] == "grain_pressure = solid_pairs")


def _cushion_resolution(lifted, records):
    """The cushion of the solid_pairs runs that differ only in resolution: its median in dp
    and in metres at each, and whether it scales with dp (numerical) or keeps its size."""
    runs = sorted(((s["params"]["n_depth"], s["params"]["h0"] / s["params"]["n_depth"],
                    records[s["dir"]]["bed_gap_dp"])
                   for _, s, _ in lifted if _solid_pairs_at_some_dp(s)
                   and records[s["dir"]].get("bed_gap_dp")), key=lambda r: r[0])
    if len(runs) < 2:
        return ""
    (n_lo, dp_lo, g_lo), (n_hi, dp_hi, g_hi) = runs[0], runs[-1]
    m_lo, m_hi = g_lo[1] * dp_lo, g_hi[1] * dp_hi
    in_dp, in_m = g_hi[1] / g_lo[1] - 1.0, m_hi / m_lo - 1.0
    verdict = ("it keeps its size in dp and shrinks with the spacing: a numerical cushion, set "
               "by the resolution" if abs(in_dp) < abs(in_m) else
               "it keeps its size in metres as dp shrinks: a cushion the flow sets, not the "
               "spacing")
    return (f" Refined from h0/dp = {n_lo} to {n_hi} (solid_pairs both), the boulders' median "
            f"gap goes from {g_lo[1]:.2f} to {g_hi[1]:.2f} dp ({100 * in_dp:+.0f} %), i.e. "
            f"from {100 * m_lo:.1f} to {100 * m_hi:.1f} cm ({100 * in_m:+.0f} %): {verdict}.")


def _matrix_resolution_runs():
    return completed_runs(MATRIX_RESOLUTION_DIR)


def _matrix_resolution(p0):
    """The matrix alone refined (MATRIX_RESOLUTION) against `p0`, the report's pure matrix:
    its mean velocity, U_f and Fr at both, beside the change of the solid_pairs mixture."""
    fine = _matrix_resolution_runs()
    if not fine:
        return ""
    f = fine[0]
    change = f["mean_velocity"] / p0["mean_velocity"] - 1.0
    mix = sorted(filter(_solid_pairs_at_some_dp, _sensitivity_runs().values()),
                 key=lambda s: s["params"]["n_depth"])
    text = (f" Refined from h0/dp = {p0['params']['n_depth']:g} to {f['params']['n_depth']:g}, "
            f"the matrix alone moves at {f['mean_velocity']:.2f} m/s mean against "
            f"{p0['mean_velocity']:.2f} ({100 * change:+.1f} %), its pattern at U_f = "
            f"{f['front_velocity']:.2f} m/s, Fr = {f['froude']:.2f} ± {f['froude_spread']:.2f}")
    if len(mix) >= 2 and mix[0]["params"]["n_depth"] != mix[-1]["params"]["n_depth"]:
        m_change = mix[-1]["mean_velocity"] / mix[0]["mean_velocity"] - 1.0
        text += (f"; the same refinement changes the mixture's speed (phi = {SENSITIVITY_PHI:g}, "
                 f"solid_pairs) by {100 * m_change:+.1f} %: "
                 + (f"the matrix is resolved at h0/dp = {p0['params']['n_depth']:g} and what "
                    "changes with dp is the boulders' coupling" if abs(change) < 0.25 * abs(m_change) else
                    "the matrix's own flow changes with dp as well"))
    return text + "."


def _span_pct(values):
    lo, hi = f"{min(values):.0%}", f"{max(values):.0%}"
    return lo if lo == hi else f"{lo}-{hi}"


def grain_pressure(p):
    """The run's grain_pressure model (runs before the parameter had the default)."""
    return p.get("grain_pressure", "fluid_pairs")


def _sensitivity_label(s):
    """What the sensitivity run changed against the baseline (the case's defaults), each
    change named."""
    from common import case
    p = s["params"]
    base_n_depth = case("debris_surge_2d").PARAMS["n_depth"][0]
    changes = []
    if grain_pressure(p) != "fluid_pairs":
        changes.append(f"grain_pressure = {grain_pressure(p)}")
    rho_b, mu = boulder_properties(p)
    base_rho, base_mu = boulder_properties({**p, "friction": -1.0, "boulder_density": -1.0})
    if mu != base_mu:
        changes.append(f"friction {mu:g}")
    if rho_b != base_rho:
        changes.append(f"boulders of {rho_b:g} kg/m^3")
    if p["n_depth"] != base_n_depth:
        changes.append(f"h0/dp = {p['n_depth']:g}")
    return " and ".join(changes) or "the baseline"


def sensitivity(runs):
    """The sensitivity runs (friction, density, the grain_pressure model) against the
    baseline run of the same phi."""
    sens = list(_sensitivity_runs().values())
    base = [s for s in runs if s["params"]["phi"] == SENSITIVITY_PHI]
    if not sens or not base:
        return ""
    rows = []
    for s in [base[0]] + sens:
        rho_b, mu = boulder_properties(s["params"])
        mat = s["params"]["material"]
        on, v = boulders_on_bed(s)
        rows.append([grain_pressure(s["params"]), f"{s['params']['n_depth']:g}",
                     f"{mu:.2f}" + ("" if s["params"].get("friction", -1.0) >= 0 else f" ({mat})"),
                     f"{rho_b:.0f}" + ("" if s["params"].get("boulder_density", -1.0) >= 0
                                       else f" ({mat})"),
                     f"{s['front_velocity']:.2f} ± {s['front_velocity_spread']:.2f}",
                     f"{s['flow_height']:.2f}", f"{s['froude']:.2f} ± {s['froude_spread']:.2f}",
                     f"{s['mean_velocity']:.2f}", f"{on:.0%}", f"{v:.2f}"])
    failed = []
    for name in SENSITIVITY:
        path = os.path.join(SENSITIVITY_DIR, name, "run", "summary.json")
        if os.path.exists(path):
            summ = json.load(open(path))
            if summ.get("status") != "completed":
                diag = summ.get("diagnosis") or {}
                failed.append(f"{name}: {summ.get('status')}, "
                              f"{diag.get('message', '(no diagnosis)')}")
    return ("\n### Sensitivity: what holds the boulders back (phi = "
            f"{SENSITIVITY_PHI})\n\n`python validation/debris.py --phi '' --sensitivity` "
            "(runs in validation/runs/debris_sensitivity/): the same slug with one property "
            "of the boulders, or the model of the fluid's pressure on them, changed: "
            + ", ".join(_sensitivity_label(s) for s in sens)
            + " (friction: Coulomb, bed and boulder-boulder; tan(theta) = "
            f"{math.tan(math.radians(base[0]['params']['slope_deg'])):.2f}; the matrix: "
            f"{base[0]['params']['rho']:.0f} kg/m^3).\n\n"
            + table(["grain pressure", "h0/dp", "friction", "boulder density", "U_f (m/s)",
                     "h_max (m)", "Fr", "mean velocity (m/s)",
                     "boulder samples on the bed", "mean boulder speed (m/s)"], rows) + "\n"
            + ("".join(f"\nNot completed: {f}\n" for f in failed) if failed else ""))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--phi", default="0,0.2,0.4,0.5")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--set", action="append", default=[], help="extra case overrides")
    ap.add_argument("--sensitivity", action="store_true",
                    help="also run the friction sensitivity (SENSITIVITY)")
    ap.add_argument("--allow-lost", action="store_true",
                    help="write the section even if it loses runs that are gone")
    args = ap.parse_args()
    if not args.report_only:
        from sphdem.sweep import sweep
        if args.phi:
            restore_runs(RUNS_DIR)
            sweep(CASE, [f"phi={args.phi}"] + args.set, RUNS_DIR, workers=args.workers)
        if args.sensitivity:
            for name, sets in SENSITIVITY.items():
                restore_runs(os.path.join(SENSITIVITY_DIR, name))
                sweep(CASE, [f"phi={SENSITIVITY_PHI}", *sets],
                      os.path.join(SENSITIVITY_DIR, name), workers=args.workers)
            restore_runs(MATRIX_RESOLUTION_DIR)
            sweep(CASE, list(MATRIX_RESOLUTION), MATRIX_RESOLUTION_DIR, workers=args.workers)
    runs = load()
    refuse_to_drop("debris", {f"phi={s['params']['phi']}": s for s in runs}, args.allow_lost,
                   "python validation/debris.py --phi PHI")
    rows = []
    for s in runs:
        rows.append([f"{s['params']['phi']:.1f}", s["n_boulders"], f"{s['phi_slug']:.3f}",
                     f"{s['front_velocity']:.2f} ± {s['front_velocity_spread']:.2f}",
                     f"{s['flow_height']:.2f} ± {s['flow_height_spread']:.2f}",
                     f"{s['froude']:.2f} ± {s['froude_spread']:.2f}",
                     "{:.2f}-{:.2f}".format(*s["max_height_normalised_range"]),
                     "-" if s["front_enrichment"] is None else f"{s['front_enrichment']:.2f}",
                     f"{s['mean_velocity']:.2f}",
                     f"{s['froude_uniform']:.2f}", f"{s['reynolds_uniform']:.1f}",
                     s["n_particles"], f"{s['wall_seconds'] / 60:.1f}"])
    figs = figures(runs)
    p = runs[0]["params"] if runs else {}
    md = [
        "# Debris-flow surges with boulders (2D, field scale)\n",
        f"`python validation/debris.py` (code {code_version()}); `cases/debris_surge_2d.py` "
        "runs in validation/runs/debris/. "
        + (f"A slug {p['h0']} m deep on a {p['slope_deg']} degree periodic slope "
           f"{p['L_over_h0'] * p['h0']:.0f} m long (half of it filled), matrix nu = {p['nu']} "
           f"m^2/s and rho = {p['rho']} kg/m^3, {p['material']} boulders {p['d_min']}-{p['d_max']} m "
           f"by number, h0/dp = {p['n_depth']}; the window is t = {p['t_avg']}-{p['t_end']} s.\n"
           if p else "No completed run yet.\n"),
        "Field reference: the Real torrent's surges (Lapillonne et al. 2023, NHESS 23:1241) "
        "have Froude numbers near 1, one 1.8 m front at about 3 m/s has Fr ~ 0.7 (as the issue "
        f"quotes them). We compare with the range {FIELD_FR[0]:g}-{FIELD_FR[1]:g} the surge's "
        "Fr (the depth pattern's speed U_f over sqrt(g h_max cos theta), h_max the highest "
        "column of the flow with the boulders' tops) and a bulk Fr (the mean velocity over the "
        "same), which does not depend on what U_f follows; 'Fr uniform' is the Nusselt film "
        "of the channel's mean depth (the matrix alone, no surge), Re its Reynolds number "
        "(roll waves need Re > (5/6) cot theta = "
        + (f"{runs[0]['roll_wave_threshold_re']:.1f}" if runs else "-") + "). "
        "'front enrichment': the boulder fraction within 2.5 h0 behind the front over that of "
        "the whole flow (1 = evenly spread).\n",
        table(["phi", "boulders", "phi placed", "U_f (m/s)", "h_max (m)", "Fr", "h_max / mean",
               "front enrichment", "mean velocity (m/s)", "Fr uniform", "Re uniform",
               "particles", "wall min"], rows),
        findings(runs),
        sensitivity(runs),
        f"\n![Froude]({figs[0]})\n", f"![depth]({figs[1]})\n",
    ]
    write_section("debris", "\n".join(md),
                  {f"phi={s['params']['phi']}": {k: v for k, v in s.items()
                                                  if not k.startswith("series_")} for s in runs})


if __name__ == "__main__":
    main()
