"""Squeeze films the SPH fluid cannot resolve, and the correction grain_lubrication =
'squeeze' adds: writes validation/report/lubrication.{md,json} and lubrication_*.png.

1. Calibration (cases/squeeze_disks_2d.py): two prescribed disks approaching each other,
   and a disk approaching a wall, in a closed box at Re = 0.02; the SPH force against the
   leading lubrication term, at a/dp = 4, 8, 16 and (a/dp = 4) c0 = 0.1, 0.5, 2 m/s:
   where the fluid's force saturates (the gap g_s where lubrication's force equals the
   saturated one), how g_s scales with dp and the pair's reduced radius a*, and whether
   compressibility (c0) or resolution sets it.
2. What the correction gives: the SPH force plus the correction at the cutoff the scene
   uses (build.py: lubrication_cutoff) against the lubrication force, on the same runs
   (the correction is a function of the gap and the approach speed, both prescribed).

Every run goes to validation/runs/lubrication/<name>/ on one thread; a run whose
summary.json exists there (or in validation/archive/) is read, not run again.
--quick: the a/dp = 4 runs only.

    python validation/lubrication.py [--quick] [--report-only]
"""
import argparse
import math
import os
import sys

import numpy as np

from common import ROOT, plt, resumable_run, savefig, table, write_section, completed_runs

sys.path.insert(0, os.path.join(ROOT, "cases"))
from squeeze_disks_2d import lubrication_force  # noqa: E402

from sphdem.build import LUBRICATION_CUTOFF_DP  # noqa: E402


RUNS_DIR = os.path.join(ROOT, "validation", "runs", "lubrication")
# name: (settings, in --quick)
RUNS = {
    "disk_n4_c0.1": ({"n_radius": 4, "c0": 0.1}, True),
    "disk_n4": ({"n_radius": 4}, True),
    "disk_n4_c2": ({"n_radius": 4, "c0": 2.0}, True),
    "disk_n8": ({"n_radius": 8}, False),
    "disk_n16": ({"n_radius": 16}, False),
    "wall_n4": ({"n_radius": 4, "partner": "wall"}, True),
    "wall_n8": ({"n_radius": 8, "partner": "wall"}, False),
}


def run_all(quick, report_only):
    out = {}
    if report_only:
        return {os.path.basename(s["dir"]): s for s in completed_runs(RUNS_DIR)}
    for name, (sets, in_quick) in RUNS.items():
        if quick and not in_quick:
            continue
        out[name] = resumable_run(RUNS_DIR, name, "squeeze_disks_2d", sets)
    return out


def corrected(s):
    """(gap, SPH force + the correction at the scene's default cutoff) of run summary s."""
    p = s["params"]
    dp = p["dp"]
    gap = np.array(s["gap_dp"]) * dp
    cut = LUBRICATION_CUTOFF_DP * dp
    v = 2.0 * p["V"] if p.get("partner", "disk") == "disk" else p["V"]
    g = np.maximum(gap, 0.01 * s["astar"])
    corr = np.where(g < cut, lubrication_force(g, s["astar"], s["mu"], v)
                    - lubrication_force(cut, s["astar"], s["mu"], v), 0.0)
    return gap, np.array(s["force"]) + corr, cut


def report(runs):
    rows, fit = [], []
    for name, s in runs.items():
        p = s["params"]
        dp = p["dp"]
        gap, total, cut = corrected(s)
        lub = np.array(s["force_lub"])
        under = gap < cut
        err = float(np.abs(total[under] / lub[under] - 1).max()) if under.any() else float("nan")
        rows.append([name, p.get("partner", "disk"), p["n_radius"], s["astar"] / dp, p["c0"],
                     s["max_density_rise"], s["ratio_at_gap_dp"].get("1", float("nan")),
                     s["ratio_at_gap_dp"].get("2", float("nan")),
                     s["ratio_at_gap_dp"].get("3", float("nan")), s["saturation_force_over_lub"],
                     s["saturation_gap_dp"], cut / dp, err, s.get("wall_seconds", float("nan"))])
        if p["c0"] == 0.5:
            fit.append((s["astar"] / dp, s["saturation_gap_dp"]))
    text = ["## Squeeze films under the resolution (grain_lubrication)", "",
            "Two disks (or a disk and a wall) prescribed to approach at Re = 0.02 in a closed "
            "box (cases/squeeze_disks_2d.py); F_sph / F_lub is the fluid's force over the "
            "leading squeeze term 3 sqrt(2) pi mu a*^1.5 g^-1.5 v at gaps of 1, 2, 3 dp; "
            "F_sat / F_lub the same at the smallest gaps (0.1-0.35 dp); g_s the gap at "
            "which lubrication's force equals the saturated SPH force; g_c the cutoff the "
            "correction uses (build.LUBRICATION_CUTOFF_DP); the last column the largest "
            "|F_sph + F_corr - F_lub| / F_lub under g_c.", "",
            table(["run", "partner", "a/dp", "a*/dp", "c0 (m/s)", "max rho/rho0 - 1",
                   "F_sph/F_lub @1dp", "@2dp", "@3dp", "F_sat/F_lub", "g_s/dp", "g_c/dp",
                   "max err under g_c", "wall s"], rows), ""]
    if len(fit) >= 2:
        x, y = np.log([f[0] for f in fit]), np.log([f[1] for f in fit])
        slope, icpt = np.polyfit(x, y, 1)
        text += [f"Fit over the c0 = 0.5 runs: g_s / dp = {math.exp(icpt):.3f} (a*/dp)^"
                 f"{slope:.3f}: g_s depends weakly on a*, so the cutoff is a fixed "
                 f"g_c = {LUBRICATION_CUTOFF_DP:g} dp (build.LUBRICATION_CUTOFF_DP).", ""]
    write_section("lubrication", "\n".join(text), {"runs": rows, "fit": fit})
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for name, s in runs.items():
        gap_dp = np.array(s["gap_dp"])
        gap, total, cut = corrected(s)
        lub = np.array(s["force_lub"])
        line, = axes[0].loglog(gap_dp, np.array(s["force"]) / lub, label=name)
        axes[1].loglog(gap_dp, total / lub, color=line.get_color(), label=name)
    for a in axes:
        a.axhline(1.0, color="k", lw=0.8)
        a.set_xlabel("gap / dp")
        a.legend(fontsize=7)
    axes[0].set_ylabel("F_sph / F_lub")
    axes[1].set_ylabel("(F_sph + correction) / F_lub")
    savefig(fig, "lubrication_squeeze.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args()
    report(run_all(a.quick, a.report_only))


if __name__ == "__main__":
    main()
