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
3. The same in 3D (cases/squeeze_spheres_3d.py): two spheres, and a sphere and a wall, at
   a/dp = 4 from a 3 dp gap (~25 min a run on one thread), and a sphere and a wall at
   a/dp = 2 and 3 (a* = 2 and 3 dp, 5 and 10 min): where the 3D film (6 pi mu a*^2 v / g)
   saturates against each partner, and whether the partner or a* sets it.

Every run goes to validation/runs/lubrication/<name>/ on one thread; a run whose
summary.json exists there (or in validation/archive/) is read, not run again.
--quick: the 2D a/dp = 4 runs only.

    python validation/lubrication.py [--quick] [--report-only]
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

from common import (ROOT, archive_run, code_version, completed_runs, plt, restore_runs,
                    resumable_run, savefig, table, write_section)

sys.path.insert(0, os.path.join(ROOT, "cases"))
from squeeze_disks_2d import lubrication_force, pair  # noqa: E402
from squeeze_spheres_3d import lubrication_force as lubrication_force_3d  # noqa: E402

from sphdem.build import LUBRICATION_CUTOFF_DP  # noqa: E402


CORRECTED_AT_DP = (0.25, 0.5, 0.75, 1.0)
RUNS_DIR = os.path.join(ROOT, "validation", "runs", "lubrication")
DRAIN_DIR = os.path.join(ROOT, "validation", "runs", "lubrication_drain")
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
# the 3D twins at a/dp = 4 (a* = 2 and 4 dp, as disk_n4 and wall_n4), from 3 dp (not 4:
# the run's cost is its length, and the 2D runs cross below the film under 1.3-1.6 dp)
RUNS_3D = {
    "sphere_n4": {"n_radius": 4, "gap_start_dp": 3.0},
    "sphere_wall_n4": {"n_radius": 4, "partner": "wall", "gap_start_dp": 3.0},
    # a sphere pair at a* = 1.5 dp and a sphere and a wall at a* = 2 and 3 dp: whether g_s
    # follows a* or the partner
    "sphere_n3": {"n_radius": 3, "gap_start_dp": 3.0},
    "sphere_wall_n2": {"n_radius": 2, "partner": "wall", "gap_start_dp": 3.0},
    "sphere_wall_n3": {"n_radius": 3, "partner": "wall", "gap_start_dp": 3.0},
}
CASE_3D = "squeeze_spheres_3d"


def drain(model):
    """A free disk (R = 4 dp, twice the fluid's density) released 1 dp above the floor of a
    tank at rest (tests/test_lubrication.py's scene), grain_pressure = solid_pairs,
    grain_lubrication = `model`, to t = 1 s: its sink speed against the film's
    v(g) = (rho_s - rho0) g pi R^2 g^1.5 / (3 sqrt(2) pi mu R^1.5)."""
    out = os.path.join(DRAIN_DIR, model)
    restore_runs(out)
    path = os.path.join(out, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    from sphdem import Box, Fluid, Scene, Tank
    from sphdem.bodies import shapes
    from sphdem.run import Simulation
    dp, R, nu, W = 0.01, 0.04, 1e-2, 0.4
    s = Scene(dim=2, dp=dp, fluid=Fluid(nu=nu))
    s.add_fluid(Box((0, 0, 0), (W, 0, 0.3)))
    s.add_wall(Tank((0, 0, 0), (W, 0, 0.6)), name="tank")
    s.add_grain(shapes.Disk(R), density=2000.0, position=(W / 2, 0, R + dp), name="g")
    s.grain_pressure, s.grain_lubrication = "solid_pairs", model
    s.t_end, s.output_interval, s.probe_interval = 1.0, 0.5, 0.005
    t0 = time.perf_counter()
    sim = Simulation(s, progress=False, threads=1, write_vtk=False)
    sim.run()
    g = sim.grains.by_name()["g"]
    gap = g["centre"][:, 2] - R
    mu = 1000.0 * nu
    film = -1000.0 * 9.81 * math.pi * R * R * np.maximum(gap, 0.01 * R) ** 1.5 / (
        3.0 * math.sqrt(2.0) * math.pi * mu * R ** 1.5)
    landed = np.flatnonzero(gap < 0.01 * dp)
    summary = {"model": model, "t": g["time"].tolist(), "gap_dp": (gap / dp).tolist(),
               "v": g["vel"][:, 2].tolist(), "v_film": film.tolist(),
               "landing_time": float(g["time"][landed[0]]) if landed.size else None,
               "gap_end_dp": float(gap[-1] / dp), "wall_seconds": time.perf_counter() - t0,
               "code": code_version()}
    os.makedirs(out, exist_ok=True)
    with open(path, "w") as f:
        json.dump(summary, f)
    archive_run(out)
    return summary


def drain_text(runs):
    """The drain's paragraph and figure from the runs of drain()."""
    parts = []
    fig, ax = plt.subplots(figsize=(5, 4))
    for model, d in runs.items():
        gap, v, film = (np.array(d[k]) for k in ("gap_dp", "v", "v_film"))
        ax.loglog(gap[gap > 0.005], (v / film)[gap > 0.005], label=model)
        if d["landing_time"] is not None:
            parts.append(f"with grain_lubrication = '{model}' the disk lands (gap under "
                         f"0.01 dp) at t = {d['landing_time']:.2f} s, falling at up to "
                         f"{np.nanmax((v / film)[(gap > 0.02) & (gap < 0.5)]):.0f} times the "
                         "film's speed")
        else:
            thin = (gap > 0) & (gap < 0.18)
            mid = (gap >= 0.18) & (gap < 0.5)
            r_thin, r_mid = (v / film)[thin], (v / film)[mid]
            parts.append(f"with '{model}' it is at {d['gap_end_dp']:.3f} dp at t = 1 s, "
                         f"sinking at {r_thin.min():.3f}-{r_thin.max():.3f} of the film's "
                         f"speed under 0.18 dp and {r_mid.min():.2f}-{r_mid.max():.2f} of it "
                         "between 0.18 and 0.5 dp (the SPH part's shortfall above the "
                         "cutoff, as in the table)")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("gap / dp")
    ax.set_ylabel("sink speed / film's speed")
    ax.legend()
    savefig(fig, "lubrication_drain.png")
    return ("A heavy disk draining the film under it (R = 4 dp, rho_s = 2 rho0, released 1 dp "
            "above the floor of a tank at rest, grain_pressure = solid_pairs so that its "
            "buoyancy holds across the gap; figure lubrication_drain.png): " + "; ".join(parts)
            + ".")


def run_all(quick, report_only):
    out = {}
    if report_only:
        return {os.path.basename(s["dir"]): s for s in completed_runs(RUNS_DIR)}
    for name, (sets, in_quick) in RUNS.items():
        if quick and not in_quick:
            continue
        out[name] = resumable_run(RUNS_DIR, name, "squeeze_disks_2d", sets)
    for name, sets in ({} if quick else RUNS_3D).items():
        out[name] = resumable_run(RUNS_DIR, name, CASE_3D, sets)
    return out


def is_3d(s):
    return s.get("case") == CASE_3D


def cutoff_partner(s):
    """The key of build.LUBRICATION_CUTOFF_DP the run's pair takes: 'wall' or 'grain'."""
    return "wall" if s["params"].get("partner") == "wall" else "grain"


def corrected(s):
    """(gap, SPH force + the correction at the scene's default cutoff) of run summary s."""
    p = s["params"]
    dp = p["dp"]
    gap = np.array(s["gap_dp"]) * dp
    cut = LUBRICATION_CUTOFF_DP[3 if is_3d(s) else 2][cutoff_partner(s)] * dp
    v = pair(p, s["a"])[1]
    g = np.maximum(gap, 0.01 * s["astar"])
    law = lubrication_force_3d if is_3d(s) else lubrication_force
    corr = np.where(g < cut, law(g, s["astar"], s["mu"], v) - law(cut, s["astar"], s["mu"], v),
                    0.0)
    return gap, np.array(s["force"]) + corr, cut


def _crossing(gap_dp, ratio):
    """The largest gap (dp) under which F_sph / F_lub stays below 1."""
    order = np.argsort(gap_dp)
    g, r = gap_dp[order], ratio[order]
    above = np.flatnonzero(r >= 1.0)
    return float(g[above[0]]) if above.size else float("nan")


def _c0_reading(rows):
    """What the a* = 2 dp disk runs at several c0 say about compressibility."""
    by_c0 = sorted((r[4], r[11], r[5]) for r in rows if r[1] == "disk" and r[3] == 2)
    if len(by_c0) < 2:
        return ""
    (c_lo, g_lo, rho_lo), (c_hi, g_hi, rho_hi) = by_c0[0], by_c0[-1]
    text = (f"From c0 = {c_lo:g} to {c_hi:g} m/s (a* = 2 dp; the density at the end "
            f"{rho_lo:.2%} to {rho_hi:.2%} above rho0) g_s goes from {g_lo:.2f} to "
            f"{g_hi:.2f} dp")
    if g_hi >= g_lo:
        return text + (": it does not fall as the fluid gets stiffer, so the resolution, not "
                       "the compressibility, sets the saturation.")
    return text + ": a stiffer fluid holds the film to smaller gaps, so the compressibility " \
                  "takes part in the saturation."


def _findings(rows):
    """The calibration's reading, from the table's rows (columns as in report)."""
    base = [r for r in rows if r[4] == 0.5]
    col = CORRECTED_COLUMN
    lo = lambda k, rs=base: min(r[k] for r in rs)
    hi = lambda k, rs=base: max(r[k] for r in rs)
    return (f"Findings. The SPH fluid's squeeze force falls below lubrication's under "
            f"g_< = {lo(9):.2f}-{hi(9):.2f} dp (c0 = 0.5; larger for larger a*) and "
            f"saturates under ~1 dp: at the smallest gaps it is {lo(10):.3f}-{hi(10):.3f} of "
            f"the film's force, i.e. the film's force at g_s = {lo(11):.2f}-{hi(11):.2f} dp. "
            + _c0_reading(rows) + " With the correction under g_c = "
            f"{LUBRICATION_CUTOFF_DP[2]['grain']:g} dp the force is {lo(col[0.25]):.3f}-"
            f"{hi(col[0.25]):.3f} of the film's at 0.25 dp and "
            f"{lo(col[0.5]):.3f}-{hi(col[0.5]):.3f} at 0.5 dp, but {lo(col[1.0]):.2f}-"
            f"{hi(col[1.0]):.2f} at the cutoff: between g_c and g_< the SPH part is short of "
            f"the film and the correction does not act (a blend that knew the SPH part per "
            f"pair could close it; the contact sub-steps see only the gap).")


COLUMNS = ["run", "partner", "a/dp", "a*/dp", "c0 (m/s)", "max rho/rho0 - 1",
           "F_sph/F_lub @1dp", "@2dp", "@3dp", "g_</dp", "F_sat/F_lub", "g_s/dp", "g_c/dp",
           "corrected @0.25dp", "@0.5dp", "@0.75dp", "@1dp", "wall s"]
# the row index of the corrected force at each gap of CORRECTED_AT_DP
CORRECTED_COLUMN = {x: COLUMNS.index("corrected @0.25dp") + i
                    for i, x in enumerate(CORRECTED_AT_DP)}


def _row(name, s):
    """A run's row of the calibration table (COLUMNS)."""
    p = s["params"]
    dp = p["dp"]
    gap, total, cut = corrected(s)
    order = np.argsort(gap)
    ratio = (total / np.array(s["force_lub"]))[order]
    at = [float(np.interp(x * dp, gap[order], ratio)) for x in CORRECTED_AT_DP]
    crossing = _crossing(np.array(s["gap_dp"]), np.array(s["force"]) / np.array(s["force_lub"]))
    partner = p.get("partner", "disk")
    if is_3d(s) and partner == "disk":
        partner = "sphere"
    return [name, partner, p["n_radius"], s["astar"] / dp, p["c0"],
            s["max_density_rise"], s["ratio_at_gap_dp"].get("1", float("nan")),
            s["ratio_at_gap_dp"].get("2", float("nan")),
            s["ratio_at_gap_dp"].get("3", float("nan")), crossing,
            s["saturation_force_over_lub"], s["saturation_gap_dp"], cut / dp, *at,
            s.get("wall_seconds", float("nan"))]


def _findings_3d(rows3, rows2):
    """The 3D runs against the 2D ones of the same a* (c0 = 0.5): where the fluid's force
    saturates against a sphere and against a wall, and how each partner's cutoff corrects
    it next to the 2D runs' worst."""
    if not rows3:
        return ("3D (cases/squeeze_spheres_3d.py): not run yet (`python "
                "validation/lubrication.py`, ~30 min a run on one thread).")
    col = CORRECTED_COLUMN
    worst2 = {x: max(abs(r[col[x]] - 1.0) for r in rows2 if r[4] == 0.5) for x in (0.25, 0.5)}
    cut3 = LUBRICATION_CUTOFF_DP[3]
    other = {"wall": "grain", "grain": "wall"}
    parts, gs = [], {}
    for r in rows3:
        key = "wall" if r[1] == "wall" else "grain"
        gs.setdefault(key, []).append((r[3], r[11]))
        mine, theirs = cut3[key], cut3[other[key]]
        # the 1/g film: the correction under cutoff c is F_lub (1 - g/c) for g < c, so the
        # other partner's cutoff moves the corrected ratio at x by x (1/mine - 1/theirs)
        swapped = {x: r[col[x]] + x * (1.0 / mine - 1.0 / theirs) for x in (0.25, 0.5)}
        twin = next((q for q in rows2 if (q[1] == "wall") == (r[1] == "wall") and q[3] == r[3]
                     and q[4] == r[4]), None)
        parts.append(f"{r[0]} (a* = {r[3]:g} dp): below the film under g_< = {r[9]:.2f} dp, "
                     f"saturated at g_s = {r[11]:.2f} dp"
                     + (f" (2D at the same a*: {twin[9]:.2f} and {twin[11]:.2f} dp)" if twin
                        else "")
                     + f"; F_sph / F_lub {r[6]:.2f} at 1 dp and {r[7]:.2f} at 2 dp; corrected "
                     f"under its g_c = {mine:g} dp {r[col[0.25]]:.3f} / {r[col[0.5]]:.3f} of "
                     f"the film at 0.25 / 0.5 dp (under the {theirs:g} dp of the other "
                     f"partner: {swapped[0.25]:.3f} / {swapped[0.5]:.3f})")
    as_good = all(abs(r[col[x]] - 1.0) <= worst2[x] + 1e-9 for r in rows3 for x in worst2)
    reading = ""
    if "wall" in gs and "grain" in gs:
        same = [(a, g, w) for a, g in gs["grain"] for b, w in gs["wall"] if a == b]
        walls = [w for _, w in gs["wall"]]
        reading = (f"Against a wall the fluid saturates at g_s = {min(walls):.2f}-"
                   f"{max(walls):.2f} dp over a* = {min(a for a, _ in gs['wall']):g}-"
                   f"{max(a for a, _ in gs['wall']):g} dp, against a sphere at "
                   + ", ".join(f"{g:.2f} dp (a* = {a:g} dp)" for a, g in gs["grain"])
                   + (f"; at the same a* = {same[0][0]:g} dp the wall's g_s is "
                      f"{same[0][2] / same[0][1]:.1f} times the sphere pair's, so the partner, "
                      "not a*, sets it" if same else "")
                   + ": the 3D cutoff is the partner's own g_s. ")
    return ("3D (spheres, cases/squeeze_spheres_3d.py, film 6 pi mu a*^2 v / g, box 6 a): "
            + "; ".join(parts) + ". " + reading
            + "Above g_s the SPH force is above the leading term, which leaves out the film's "
            "next terms (Jeffrey & Onishi 1984: of relative order (g/a*) log(a*/g)) and the "
            "spheres' own drag in the box: there it is a lower bound, not the reference. "
            + ("Under the partners' cutoffs the 3D film at 0.25 and 0.5 dp is as close to "
               "lubrication as the 2D runs' worst" if as_good else
               "Under the partners' cutoffs the 3D film at 0.25 or 0.5 dp is further from "
               "lubrication than the 2D runs' worst")
            + f" ({100 * worst2[0.25]:.1f} and {100 * worst2[0.5]:.1f} % off). The sphere "
            "pairs span a* = " + "-".join(f"{a:g}" for a in sorted(x for x, _ in
                                                            gs.get("grain", ()))) + " dp only "
            "(a pair at a* = 4 dp, a = 8 dp, would cost ~7 times sphere_n4); the runs at "
            "a/dp = 2 and 3 resolve the sphere coarsely and serve to separate a* from the "
            "partner.")


def report(runs, drains):
    rows, fit, rows3 = [], [], []
    for name, s in runs.items():
        if is_3d(s):
            rows3.append(_row(name, s))
            continue
        rows.append(_row(name, s))
        if s["params"]["c0"] == 0.5:
            fit.append((s["astar"] / s["params"]["dp"], s["saturation_gap_dp"]))
    # the same order however the runs were found: by partner, a/dp, c0
    rows.sort(key=lambda r: (r[1], r[2], r[4]))
    rows3.sort(key=lambda r: (r[1], r[2], r[4]))
    text = ["## Squeeze films under the resolution (grain_lubrication)", "",
            "Two disks (or a disk and a wall) prescribed to approach at Re = 0.02 in a closed "
            "box (cases/squeeze_disks_2d.py); F_sph / F_lub is the fluid's force over the "
            "leading squeeze term 3 sqrt(2) pi mu a*^1.5 g^-1.5 v at gaps of 1, 2, 3 dp, and "
            "g_< the gap under which it stays below 1; F_sat / F_lub the same at the "
            "smallest gaps (0.1-0.35 dp); g_s the gap at which lubrication's force equals "
            "the saturated SPH force; g_c the cutoff the correction uses "
            "(build.LUBRICATION_CUTOFF_DP); then (F_sph + F_corr) / F_lub at 0.25, 0.5, "
            "0.75 and 1 dp (figure: lubrication_squeeze.png). max rho/rho0 - 1 is the "
            "fluid's largest density at the end (the smallest gap): the weak "
            "compressibility's 1 % is exceeded where mu V (nu ~ a at fixed Re) is large.", "",
            table(COLUMNS, rows), ""]
    if len(fit) >= 2:
        x, y = np.log([f[0] for f in fit]), np.log([f[1] for f in fit])
        slope, icpt = np.polyfit(x, y, 1)
        text += [f"Fit over the c0 = 0.5 runs: g_s / dp = {math.exp(icpt):.3f} (a*/dp)^"
                 f"{slope:.3f}: g_s depends weakly on a*, so the cutoff is a fixed "
                 f"g_c = {LUBRICATION_CUTOFF_DP[2]['grain']:g} dp in 2D for both partners "
                 f"(build.LUBRICATION_CUTOFF_DP).", ""]
    text += [_findings(rows), ""]
    if rows3:
        text += ["3D (two spheres, and a sphere and a wall):", "", table(COLUMNS, rows3), ""]
    text += [_findings_3d(rows3, rows), "", drain_text(drains), ""]
    write_section("lubrication", "\n".join(text), {"runs": rows, "runs_3d": rows3, "fit": fit})
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for name, s in runs.items():
        gap_dp = np.array(s["gap_dp"])
        gap, total, cut = corrected(s)
        lub = np.array(s["force_lub"])
        style = "--" if is_3d(s) else "-"
        line, = axes[0].loglog(gap_dp, np.array(s["force"]) / lub, style, label=name)
        axes[1].loglog(gap_dp, total / lub, style, color=line.get_color(), label=name)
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
    report(run_all(a.quick, a.report_only), {m: drain(m) for m in ("none", "squeeze")})


if __name__ == "__main__":
    main()
