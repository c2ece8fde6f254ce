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
FIELD = {"near": 1.0, "front_1.8m": 0.7}    # Lapillonne et al. (2023), Real torrent
# what holds the boulders back: phi = 0.2 with their Coulomb friction below tan(10 deg)
# (phi = 0.2): their Coulomb friction below tan(10 deg), none, and boulders as dense as
# the matrix (neutrally buoyant, limestone's friction)
SENSITIVITY_DIR = os.path.join(ROOT, "validation", "runs", "debris_sensitivity")
SENSITIVITY_PHI = 0.2
SENSITIVITY = {"friction_0.1": ("friction=0.1",), "friction_0": ("friction=0",),
               "neutral": ("boulder_density=2000",)}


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
    for v, txt in ((FIELD["near"], "Real torrent, Fr ~ 1"), (FIELD["front_1.8m"], "1.8 m front, Fr ~ 0.7")):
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


def boulders_on_bed(s):
    """Share of the boulder samples in the window whose bottom is within 0.1 dp of the
    bed, and the boulders' mean downslope speed: from grains.h5, kept in the run's
    record.json (archived) since a run's grains.h5 can be over the archive's limit."""
    record = os.path.join(s["dir"], "record.json")
    path = os.path.join(s["dir"], "grains.h5")
    if not os.path.exists(path):
        with open(record) as f:
            r = json.load(f)
        return r["boulders_on_bed"], r["boulder_speed"]
    import h5py

    from common import case
    mod = case("debris_surge_2d")
    p = s["params"]
    with h5py.File(path, "r") as f:
        window = f["time"][:] >= p["t_avg"]
        z = f["centre"][:][window][:, :, 2]
        vx = f["vel"][:][window][:, :, 0]
    radii = mod.packing(p).radii
    on, v = (float(((z - radii[None, :]) < 0.1 * p["h0"] / p["n_depth"]).mean()),
             float(vx.mean()))
    with open(record, "w") as f:
        json.dump({"boulders_on_bed": on, "boulder_speed": v}, f)
    archive_run(s["dir"])
    return on, v


def findings(runs):
    """What the runs show, with their numbers (empty until phi = 0 and one phi > 0 ran)."""
    pure = [s for s in runs if s["params"]["phi"] == 0]
    laden = [s for s in runs if s["params"]["phi"] > 0]
    if not pure or not laden:
        return ""
    p0 = pure[0]
    frs = [s["froude"] for s in laden]
    return (
        f"\nFindings. The matrix alone becomes one roll wave per period (the depth map's "
        f"straight streaks) travelling at {p0['front_velocity']:.2f} m/s, "
        f"{p0['celerity_rel_to_shallow_water']:+.0%} from u + sqrt(g h cos theta) of the "
        f"uniform film (Dressler's critical point), Fr = {p0['froude']:.2f}: above the "
        f"Real torrent's ~1. With boulders the wave does not survive: the flow carries "
        f"many slow humps, Fr = {min(frs):.2f}-{max(frs):.2f}, and the mixture moves at "
        f"{min(s['mean_velocity'] for s in laden) / p0['mean_velocity']:.0%}-"
        f"{max(s['mean_velocity'] for s in laden) / p0['mean_velocity']:.0%} of the pure "
        f"matrix's speed. The field range lies between the two. Why the boulders stall the "
        f"flow here: they are denser than the matrix (2700 against {p0['params']['rho']:.0f} "
        f"kg/m^3) and sit on the bed (share of the window's samples within 0.1 dp of it, "
        f"and mean boulder speed: "
        + ", ".join(f"phi = {s['params']['phi']}: {on:.0%}, {v:.2f} m/s"
                    for s, (on, v) in ((s, boulders_on_bed(s)) for s in laden))
        + f"), where their Coulomb friction (0.35) exceeds tan(theta) "
        f"= {math.tan(math.radians(p0['params']['slope_deg'])):.2f}, so only the fluid's "
        f"drag moves them; and in 2D a boulder is a cylinder across the whole channel, so "
        f"the matrix can pass only over it, not around it: 2D overstates the blocking. The "
        f"matrix viscosity, the boulder density and the bed friction are the case's "
        f"parameters (`--set nu=`, `rho=`, `material=`, `friction=`, `boulder_density=`) "
        f"and were not calibrated to the "
        f"field.\n")


def sensitivity(runs):
    """The friction sensitivity runs against the baseline run of the same phi."""
    sens = [s for name in SENSITIVITY
            for s in completed_runs(os.path.join(SENSITIVITY_DIR, name))]
    base = [s for s in runs if s["params"]["phi"] == SENSITIVITY_PHI]
    if not sens or not base:
        return ""
    rows = []
    for s in [base[0]] + sens:
        mu = s["params"].get("friction", -1.0)
        rho_b = s["params"].get("boulder_density", -1.0)
        on, v = boulders_on_bed(s)
        rows.append([f"{mu:.2f}" if mu >= 0 else "0.35 (limestone)",
                     f"{rho_b:.0f}" if rho_b >= 0 else "2700 (limestone)",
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
            "(runs in validation/runs/debris_sensitivity/): the same slug with the boulders' "
            "Coulomb friction (bed and boulder-boulder) below tan(theta) = "
            f"{math.tan(math.radians(base[0]['params']['slope_deg'])):.2f} or zero, and with "
            f"boulders as dense as the matrix ({base[0]['params']['rho']:.0f} kg/m^3).\n\n"
            + table(["friction", "boulder density", "U_f (m/s)", "h_max (m)", "Fr",
                     "mean velocity (m/s)",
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
           f"m^2/s and rho = {p['rho']} kg/m^3, limestone boulders {p['d_min']}-{p['d_max']} m "
           f"by number, h0/dp = {p['n_depth']}; the window is t = {p['t_avg']}-{p['t_end']} s.\n"
           if p else "No completed run yet.\n"),
        "Field reference: the Real torrent's surges (Lapillonne et al. 2023, NHESS 23:1241) "
        "have Froude numbers near 1, one 1.8 m front at about 3 m/s has Fr ~ 0.7. We compare "
        "the surge's Fr (front velocity over sqrt(g h_max cos theta), h_max the highest column "
        "of the flow with the boulders' tops) with that range; 'Fr uniform' is the Nusselt film "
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
