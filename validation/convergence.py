"""Convergence: the viscous channels and the dam-break front.

* Channels: Poiseuille and Couette (Re = 1) and the film at several resolutions, DBC and
  mDBC, with L-infinity and L2 errors against the series solutions and the observed order
  p = log2(e(dp) / e(dp/2)).
* Dam break (mDBC, the case's defaults): self-convergence of the front Z(T) at
  L/dp = 20, 40, 80, the differences between successive resolutions (max over T of
  |Z_40 - Z_20| and |Z_80 - Z_40|, with the observed order log2 of their ratio), plotted
  with Martin & Moyce (1952). Each resolution's summary is kept as
  report/dambreak_convergence_n<N>.json; a resolution whose file exists is not run again
  (delete the file to rerun it), so the long L/dp = 80 run can be resumed.

The two parts write report/convergence_channels.md (data: convergence.json) and
report/convergence_dambreak.md (data: convergence_dambreak.json); report/convergence.md is
their concatenation (a part not run this time keeps its last fragment).

    python validation/convergence.py [--quick] [--part channels|dambreak|all]
                                     [--rerun film_2d ...]
"""
import argparse
import json
import math
import os
import time

import numpy as np

from common import REPORT, ROOT, code_version, plt, run, savefig, table, write_section

DAMBREAK_T_END = 3.0   # in units of sqrt(L / 2g): the front reaches Z ~ 4 (far wall Z = 5)


CHANNELS = (("poiseuille_2d", "n_gap"), ("couette_2d", "n_gap"), ("film_2d", "n_depth"))


def channels(quick, rerun=None):
    """`rerun`: the cases to run again; the others' summaries are read from the last
    report/convergence.json where it has them (all are run when it does not)."""
    levels = (10, 20, 40) if quick else (10, 20, 40, 80)
    rows, data = [], {}
    stored_path = os.path.join(REPORT, "convergence.json")
    stored = {}
    if rerun is not None and os.path.exists(stored_path):
        with open(stored_path) as f:
            stored = json.load(f)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for name, key in CHANNELS:
        for wall in ("mdbc", "dbc"):
            errs = []
            for n in levels:
                kept = stored.get(f"{name}_{wall}_{n}")
                if rerun is not None and name not in rerun and kept is not None:
                    print(f"  {name} {wall} {n}: kept from {stored_path}")
                    s = kept
                else:
                    s = run(name, {"Re": 1.0, key: n, "wall": wall})
                data[f"{name}_{wall}_{n}"] = s
                errs.append((n, s.get("linf_error_rel", math.nan), s.get("l2_error_rel", math.nan),
                             s["wall_seconds"]))
            for i, (n, linf, l2, w) in enumerate(errs):
                order = "" if i == 0 else f"{math.log2(errs[i - 1][1] / linf):.2f}"
                order2 = "" if i == 0 else f"{math.log2(errs[i - 1][2] / l2):.2f}"
                rows.append([name, wall, n, linf, order, l2, order2, w])
            ax.loglog([e[0] for e in errs], [e[1] for e in errs], "o-", label=f"{name} {wall}")
    ax.set(xlabel="particles across the gap / film", ylabel="Linf / u_max")
    ax.legend(fontsize=6)
    md = ["## Convergence (Re = 1)\n",
          "Each case runs its defaults: Poiseuille and Couette the plain laminar operator "
          "against their start-up series at the run's end; the film the renormalised "
          "operator without shifting, to t = 4 h_N^2 / nu (steady to 5.4e-5), against the "
          "film's start-up series. With mDBC the film's error levels off near 0.5 % from "
          "h_N/dp = 20 on (the plain operator: 1.5 % at every resolution, the lattice "
          "shortfall of the Morris sum at h = sqrt(2) dp, which does not shrink with dp; "
          "the renormalisation is off where the free surface truncates the support).\n",
          table(["case", "wall", "L/dp", "Linf", "order", "L2", "order", "wall s"], rows),
          f"\n![convergence]({savefig(fig, 'convergence.png')})\n"]
    write_section("convergence_channels", "\n".join(md))
    with open(os.path.join(REPORT, "convergence.json"), "w") as f:
        json.dump(data, f, indent=1, default=str)


def dambreak_run(n):
    """The summary of the dam break at L/dp = n: from report/ if there, else run it."""
    path = os.path.join(REPORT, f"dambreak_convergence_n{n}.json")
    if os.path.exists(path):
        with open(path) as f:
            s = json.load(f)
        if s.get("params", {}).get("T_end") == DAMBREAK_T_END:
            print(f"  dambreak_2d n_width={n}: kept {path} ({s['wall_seconds']:.1f} s when run)")
            return s
        print(f"  dambreak_2d n_width={n}: {path} has another T_end; running again")
    s = run("dambreak_2d", {"n_width": n, "T_end": DAMBREAK_T_END})
    if s["status"] != "completed":
        raise RuntimeError(f"dam break at L/dp = {n} did not complete: {s.get('diagnosis')}")
    keep = {k: s[k] for k in ("case", "status", "params", "n_particles", "n_steps", "t_end",
                              "wall_seconds", "threads", "particle_steps_per_second",
                              "front_errors", "front_max_rel_error", "front_mean_rel_error",
                              "front_speed", "front_T", "front_Z")}
    keep["written"] = time.strftime("%Y-%m-%d %H:%M")
    keep["code"] = code_version()
    os.makedirs(REPORT, exist_ok=True)
    with open(path, "w") as f:
        json.dump(keep, f, indent=1)
    return keep


def front_differences(runs):
    """Z(T) of each run on the common grid T = 0, 0.02, ... (the probe interval), and the
    max |Z_fine - Z_coarse| over T (all T, and T >= 1 past the release transient)."""
    t_max = min(r["front_T"][-1] for r in runs)
    grid = np.arange(0.0, t_max + 1e-9, 0.02)
    zs = [np.interp(grid, r["front_T"], r["front_Z"]) for r in runs]
    diffs = []
    for i in range(1, len(runs)):
        d = np.abs(zs[i] - zs[i - 1])
        diffs.append({"coarse": runs[i - 1]["params"]["n_width"], "fine": runs[i]["params"]["n_width"],
                      "max_abs_dZ": float(d.max()), "T_at_max": float(grid[d.argmax()]),
                      "max_abs_dZ_T_ge_1": float(d[grid >= 1.0].max()),
                      "mean_abs_dZ": float(d.mean())})
    return grid, zs, diffs


def dambreak_summary(runs, diffs):
    """One paragraph on what the tables show, from the numbers."""
    shrink = all(diffs[i]["max_abs_dZ"] < diffs[i - 1]["max_abs_dZ"] for i in range(1, len(diffs)))
    text = ("The successive differences " + ("shrink" if shrink else "do not all shrink") +
            ": max |dZ| " + " -> ".join(f"{d['max_abs_dZ']:.3f}" for d in diffs) +
            ", mean |dZ| " + " -> ".join(f"{d['mean_abs_dZ']:.3f}" for d in diffs))
    if len(diffs) > 1:
        text += (f" (observed orders {math.log2(diffs[-2]['max_abs_dZ'] / diffs[-1]['max_abs_dZ']):.2f}"
                 f" and {math.log2(diffs[-2]['mean_abs_dZ'] / diffs[-1]['mean_abs_dZ']):.2f})")
    fine = runs[-1]
    late = all(d["T_at_max"] >= 0.8 * DAMBREAK_T_END for d in diffs)
    text += (". The largest differences are at the latest times, where the front is the "
             "leading particle of a thin tongue" if late else "")
    text += (f". Against Martin & Moyce the front runs "
             f"ahead (the experiment's gate opening delays its early front), by "
             f"{fine['front_mean_rel_error']:.1%} on average at L/dp = {fine['params']['n_width']}; its "
             f"speed for T >= 1.5 is " +
             ", ".join(f"{v['rel_error']:+.1%} ({k})" for k, v in fine["front_speed"].items()) +
             " there. At L/dp >= 40 the front speed is chaotic at the level of a percent or "
             "two: perturbing L by 1e-9 moves it at L/dp = 40 between +2.6 % and +4.7 % "
             "(measured for issue 7), so tests/test_cases.py asserts it at L/dp = 20, where "
             "the same perturbation moves it by < 0.1 %.")
    return text


def dambreak(quick):
    from sphdem.analytic import martin_moyce
    levels = (10, 20, 40) if quick else (20, 40, 80)
    runs = [dambreak_run(n) for n in levels]
    grid, zs, diffs = front_differences(runs)
    ref, _ = martin_moyce()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for k, (T, Z) in ref.items():
        ax.plot(T, Z, "o", mfc="none", label=f"Martin & Moyce {k}")
    for r, z in zip(runs, zs):
        ax.plot(grid, z, "-", lw=1.0, label=f"sphdem L/dp = {r['params']['n_width']}")
    ax.set(xlabel="T = t sqrt(2g/L)", ylabel="Z = x_front / L", xlim=(0, DAMBREAK_T_END),
           ylim=(0.9, 4.5))
    ax.legend(fontsize=7)
    png = savefig(fig, "dambreak_convergence.png")
    rows = [[r["params"]["n_width"], r["n_particles"], r["n_steps"],
             r["front_max_rel_error"], r["front_mean_rel_error"],
             ", ".join(f"{v['rel_error']:+.1%}" for v in r["front_speed"].values()),
             r["wall_seconds"], f"{r.get('written', '?')}, {r.get('code', '?')}"] for r in runs]
    drows = []
    for i, d in enumerate(diffs):
        order = ""
        if i:
            order = f"{math.log2(diffs[i - 1]['max_abs_dZ'] / d['max_abs_dZ']):.2f}"
        drows.append([f"{d['fine']} vs {d['coarse']}", d["max_abs_dZ"], d["T_at_max"],
                      d["max_abs_dZ_T_ge_1"], d["mean_abs_dZ"], order])
    md = [f"## Dam-break front self-convergence (L/dp = {', '.join(map(str, levels))})\n",
          f"`cases/dambreak_2d.py` (mDBC, laminar + artificial viscosity alpha = 0.01, "
          f"Fourtakas diffusion, {_shifting_as_run(runs)}), T_end = {DAMBREAK_T_END}, "
          f"one thread. The front is the largest x of the fluid particles (at T = 0 it is "
          f"L - dp/2, so part of each difference is that dp/2 offset). Differences on the "
          f"probe grid T = 0, 0.02, ...\n",
          table(["L/dp", "particles", "steps", "max rel. err vs M&M (Z <= 3)", "mean rel. err",
                 "front speed T >= 1.5 vs M&M (a1.125, a2.25)", "wall s", "run at, commit"], rows),
          "",
          table(["resolutions", "max abs(dZ)", "at T", "max abs(dZ), T >= 1", "mean abs(dZ)",
                 "order (max)"], drows),
          "\n" + dambreak_summary(runs, diffs) + "\n",
          f"![dam-break front convergence]({png})\n"]
    write_section("convergence_dambreak", "\n".join(md),
                  {"levels": list(levels), "differences": diffs,
                   "runs": {str(r["params"]["n_width"]): {k: r[k] for k in
                            ("n_particles", "n_steps", "wall_seconds", "front_max_rel_error",
                             "front_mean_rel_error", "front_speed")} for r in runs}})


def _shifting_as_run(runs):
    """The shifting the kept runs were made with, and the case's default where it has
    changed since (a kept run is reused while its T_end matches)."""
    from sphdem.case import load_case
    default = load_case(os.path.join(ROOT, "cases", "dambreak_2d.py")).PARAMS["shifting"][0]
    used = sorted({r["params"].get("shifting", "?") for r in runs})
    text = " / ".join(used) + " shifting"
    if used != [default]:
        text += (f" as run; the case's default is now {default}: delete "
                 f"report/dambreak_convergence_n*.json to run them again with it")
    return text


def assemble():
    parts = []
    for name in ("convergence_channels", "convergence_dambreak"):
        path = os.path.join(REPORT, f"{name}.md")
        if os.path.exists(path):
            parts.append(open(path).read().rstrip() + "\n")
    write_section("convergence", "\n".join(parts))


def main(quick, part, rerun=None):
    if part in ("channels", "all"):
        channels(quick, rerun)
    if part in ("dambreak", "all"):
        dambreak(quick)
    assemble()


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--part", choices=("channels", "dambreak", "all"), default="all")
    ap.add_argument("--rerun", nargs="+", choices=[c for c, _ in CHANNELS], default=None,
                    help="channels: run only these cases again, the others read from the "
                         "last convergence.json")
    a = ap.parse_args()
    main(a.quick, a.part, a.rerun)
