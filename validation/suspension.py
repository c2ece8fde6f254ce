"""Effective viscosity of a 2D disk suspension against Krieger-Dougherty (issue 10 part 2):
writes validation/report/suspension.{md,json} and validation/report/suspension_*.png.

Runs `cases/suspension_poiseuille_2d.py` as sweeps (`sphdem.sweep`, dask LocalCluster, one
thread per run) into validation/runs/suspension/<level>/: a run whose summary says
completed is read, an interrupted one continues from its checkpoint, so the report can be
built over several sessions. Levels:

* d6: D = 6 dp, phi = 0.2, 0.4, seed 1, t_visc = 1, and the pure fluid: coarser than the
  issue's 8 dp, the low end of the accuracy-against-cost chart (a third of d8's cost);
* d8: D = 8 dp, phi = 0.1 ... 0.5 x seeds 1, 2, 3, t_visc = 1 (strain ~0.6-1.4), and the
  pure fluid (phi = 0);
* d8_long: d8 at phi = 0.1 ... 0.4 run to t_visc = 4 (strain 2-5, the case's default):
  the long-run figures the target is judged on;
* d16_short: D = 16 dp, phi = 0.2, 0.4, seed 1 at d8's protocol (the resolution study);
* d16: D = 16 dp, phi = 0.2, 0.4, seed 1, t_visc = 4 (as d8_long), and the pure fluid
  (t_visc = 1).

The report: mu_r per phi (mean and spread over seeds, and each run's spread in time)
against Krieger & Dougherty (1959) with phi_m = 0.82 and with phi_m fitted, and Einstein's
1 + 2 phi; mu_r also normalised by the SPH pure-fluid run of the same resolution; the error
against phi and against the gaps under 2h (where lubrication is not resolved); the mixture
velocity over time (stationarity, as the paper's Fig. S4); error against cost.

    python validation/suspension.py [--levels d8,d16] [--workers 2] [--report-only]
"""
import argparse
import math
import os
import re

import numpy as np

from common import (ARCHIVED, REPORT, ROOT, code_version, completed_runs, plt,
                    refuse_to_drop, restore_runs, savefig, table, write_section)
from run_archive import stored_section
from sphdem.analytic import confined_krieger_dougherty, krieger_dougherty

CASE = os.path.join(ROOT, "cases", "suspension_poiseuille_2d.py")
RUNS_DIR = os.path.join(ROOT, "validation", "runs", "suspension")
LEVELS = {
    # the short protocol (t_visc = 1, strain ~0.6-1.4; the case's default is 4)
    "d6": {"n_diameter": 6, "phi": (0.2, 0.4), "seed": (1,), "set": ("t_visc=1",)},
    "d8": {"n_diameter": 8, "phi": (0.1, 0.2, 0.3, 0.4, 0.5), "seed": (1, 2, 3),
           "set": ("t_visc=1",)},
    # at the steady-state length of d8_long (~8 h a run on one thread: spread over
    # sessions, each run continues from its checkpoint); the pure fluid settles by t_visc 1
    # at phi = 0.4 a second and a third packing (seeds 2, 3): the 8 to 16 dp change
    # measured on one packing moved the target's verdict, so it is checked on others
    "d16": {"n_diameter": 16, "phi": (0.2, 0.4), "seed": (1,), "set": ("t_visc=4",),
            "pure_set": ("t_visc=1",), "more_seeds": {0.4: (2, 3)}},
    # the resolution study at d8's protocol (t_visc = 1, seed 1: the packings of d6 and d8
    # scaled), ~2 h a run on one thread; its pure fluid is d16's (t_visc = 1)
    "d16_short": {"n_diameter": 16, "phi": (0.2, 0.4), "seed": (1,), "set": ("t_visc=1",),
                  "pure": "d16"},
    # d8 run four times longer (strain ~2-5 instead of ~0.6-1.4): the short runs are
    # transient at phi >= 0.3 (the sheared microstructure has not formed). Pure fluid: d8's.
    # at phi = 0.4 six more seeds (the target's closest call: over three, and again over
    # five, its margin was within one standard error of the mean)
    "d8_long": {"n_diameter": 8, "phi": (0.1, 0.2, 0.3, 0.4), "seed": (1, 2, 3),
                "set": ("t_visc=4",), "pure": "d8", "more_seeds": {0.4: (4, 5, 6, 7, 8, 9)}},
    # d8_long's seed-1 packings with the gap pressure model: the disks' particles exchange
    # pressure across gaps under 2h (grain_pressure = solid_pairs)
    "d8_solid_pairs": {"n_diameter": 8, "phi": (0.2, 0.4), "seed": (1,),
                       "set": ("t_visc=4", "grain_pressure=solid_pairs"), "pure": "d8"},
    # d8_long's packings with the squeeze film the gaps under ~dp miss
    # (grain_lubrication = squeeze; validation/lubrication.py): phi = 0.2 seed 1, and at
    # phi = 0.4, where d8_long is on the target's bound, seeds 1-3 (seed 1 moved by -1 %
    # and +0.4 % at 0.4 and 0.2, so seeds 4-5 were left: ~30 min a run two at once)
    "d8_lubrication": {"n_diameter": 8, "phi": (0.2, 0.4), "seed": (1,),
                       "set": ("t_visc=4", "grain_lubrication=squeeze"), "pure": "d8",
                       "more_seeds": {0.4: (2, 3)}},
}
PHI_M = 0.82
FIT_UP_TO = 0.4        # the targets (and the fit) stop at phi = 0.4
PHI_M_BOUND = 10.0     # the fits' upper bound on phi_m (a law that barely rises)


def confined(phi, width_over_d=10.0):
    """(flux, centreline) mu_r of KD in the channel, with its wall-depleted layers."""
    return confined_krieger_dougherty(phi, width_over_d, PHI_M, 2.0)


def run_level(level, workers):
    from sphdem.sweep import sweep
    spec = LEVELS[level]
    for folder in (level, f"{spec.get('pure', level)}_pure"):
        restore_runs(os.path.join(RUNS_DIR, folder))
    fixed = [f"n_diameter={spec['n_diameter']}"] + list(spec.get("set", ()))
    sweep(CASE, [f"phi={','.join(map(str, spec['phi']))}",
                 f"seed={','.join(map(str, spec['seed']))}"] + fixed,
          os.path.join(RUNS_DIR, level), workers=workers, progress=True)
    for phi, seeds in spec.get("more_seeds", {}).items():
        sweep(CASE, [f"phi={phi}", f"seed={','.join(map(str, seeds))}"] + fixed,
              os.path.join(RUNS_DIR, level), workers=workers, progress=True,
              name_keys=("phi", "seed"))
    # the pure fluid the level is normalised by (its own, or the level it names), at that
    # level's settings; skipped when complete
    owner = spec.get("pure", level)
    own = LEVELS[owner]
    pure = [f"n_diameter={own['n_diameter']}"] + list(own.get("pure_set", own.get("set", ())))
    sweep(CASE, ["phi=0"] + pure, os.path.join(RUNS_DIR, f"{owner}_pure"), workers=1,
          progress=False)


# the archive keeps what the report and the case's evaluation read: not grains.h5 (3-4 MB
# a run at D = 8 dp, the grains' trajectories, which no figure here uses)
KEPT = tuple(k for k in ARCHIVED if k != "grains.h5")


def load(level):
    """The completed runs of a level: {'pure': summary or None, 'runs': [summary, ...]}."""
    pure = completed_runs(os.path.join(RUNS_DIR, f"{LEVELS[level].get('pure', level)}_pure"),
                          KEPT)
    return {"pure": pure[0] if pure else None,
            "runs": completed_runs(os.path.join(RUNS_DIR, level), KEPT)}


def fit_phi_m(phi, mu):
    """phi_m of Krieger-Dougherty ([eta] = 2) by least squares on log mu_r."""
    from scipy.optimize import minimize_scalar
    phi, mu = np.asarray(phi), np.asarray(mu)
    cost = lambda m: float(((np.log(krieger_dougherty(phi, m)) - np.log(mu)) ** 2).sum())
    return float(minimize_scalar(cost, bounds=(max(phi) + 0.02, PHI_M_BOUND),
                                      method="bounded").x)


def fit_both(phi, mu):
    """([eta], phi_m) of (1 - phi/phi_m)^(-[eta] phi_m) by least squares on log mu_r."""
    from scipy.optimize import least_squares
    phi, mu = np.asarray(phi), np.asarray(mu)

    def resid(x):
        eta, m = x
        return -eta * m * np.log(1.0 - phi / m) - np.log(mu)
    fit = least_squares(resid, (2.0, 0.82), bounds=((0.5, max(phi) + 0.02), (5.0, PHI_M_BOUND)))
    return float(fit.x[0]), float(fit.x[1])


def by_phi(runs, key):
    groups = {}
    for s in runs:
        groups.setdefault(round(s["params"]["phi"], 6), []).append(s[key])
    return {k: np.array(v, float) for k, v in sorted(groups.items())}


def level_section(level, data):
    runs, pure = data["runs"], data["pure"]
    if not runs:
        return f"### {level}: no completed runs yet\n", {}
    u_pure_sph = pure["mean_velocity"] if pure else None
    for s in runs:
        s["mu_r_sph"] = u_pure_sph / s["mean_velocity"] if u_pure_sph else float("nan")
    mu = by_phi(runs, "mu_r")
    mu_sph = by_phi(runs, "mu_r_sph")
    placed = by_phi(runs, "phi_placed")
    fit_sel = [s for s in runs if s["phi_placed"] <= FIT_UP_TO + 0.01]
    enough = len({round(s["phi_placed"], 3) for s in fit_sel}) >= 2
    phi_fit, mu_fit = [s["phi_placed"] for s in fit_sel], [s["mu_r"] for s in fit_sel]
    phi_m_fit = fit_phi_m(phi_fit, mu_fit) if enough else float("nan")
    # two parameters need three fractions at least
    eta_both, phi_m_both = (fit_both(phi_fit, mu_fit)
                            if len({round(p, 3) for p in phi_fit}) >= 3 else (float("nan"),) * 2)
    rows, out = [], {"phi_m_fit": phi_m_fit, "eta_phi_m_fit": (eta_both, phi_m_both),
                     "by_phi": {}}
    for phi in mu:
        ph = float(placed[phi].mean())
        kd = float(krieger_dougherty(ph, PHI_M))
        runs_phi = [s for s in runs if round(s["params"]["phi"], 6) == phi]
        kdc, kdc_umax = confined(ph, runs_phi[0]["params"]["W_over_D"])
        err = (mu[phi].mean() - kd) / kd
        row = {
            "phi_placed": ph, "seeds": len(mu[phi]), "n_grains": runs_phi[0]["n_grains"],
            "mu_r": float(mu[phi].mean()), "mu_r_seed_std": float(mu[phi].std()),
            "mu_r_time_spread": float(np.mean([s["mu_r_spread"] for s in runs_phi])),
            "mu_r_sph_pure": float(mu_sph[phi].mean()),
            "mu_r_umax": float(np.mean([s["mu_r_umax"] for s in runs_phi])),
            "kd": kd, "kd_rel_error": float(err),
            "kd_confined": kdc, "kd_confined_rel_error": float((mu[phi].mean() - kdc) / kdc),
            "kd_confined_umax": kdc_umax,
            "kd_fit": float(krieger_dougherty(ph, phi_m_fit)) if math.isfinite(phi_m_fit) else None,
            "einstein": 1.0 + 2.0 * ph,
            "unresolved_gap_fraction": float(np.mean([s["unresolved_gap_fraction"] for s in runs_phi])),
            "gap_over_dp_mean": float(np.mean([s["gap_over_dp_mean"] for s in runs_phi])),
            "window_drift_rel": float(np.max([s["window_drift_rel"] for s in runs_phi])),
            "strain": float(np.mean([s["strain"] for s in runs_phi])),
            "wall_seconds": float(np.mean([s["wall_seconds"] for s in runs_phi])),
            "n_particles": runs_phi[0]["n_particles"],
        }
        out["by_phi"][phi] = row
        rows.append([f"{ph:.3f}", row["seeds"], row["n_grains"],
                     f"{row['mu_r']:.3f} ± {row['mu_r_seed_std']:.3f}",
                     f"{row['mu_r_time_spread']:.3f}", f"{row['mu_r_sph_pure']:.3f}",
                     f"{row['mu_r_umax']:.3f}", f"{kd:.3f}", f"{100 * err:+.1f} %",
                     f"{kdc:.3f}", f"{100 * row['kd_confined_rel_error']:+.1f} %",
                     f"{kdc_umax:.3f}",
                     f"{row['einstein']:.3f}", f"{row['unresolved_gap_fraction']:.2f}",
                     f"{row['gap_over_dp_mean']:.2f}", f"{row['strain']:.2f}",
                     f"{100 * row['window_drift_rel']:.1f} %", f"{row['wall_seconds']:.0f}"])
    n = LEVELS[level]["n_diameter"]
    extra = ", ".join(LEVELS[level].get("set", ()))
    md = [f"### D = {n} dp ({level}{': ' + extra if extra else ''})\n",
          "Pure fluid (phi = 0): U / U0 = "
          + (f"{pure['mean_velocity'] / pure['mean_velocity_pure']:.4f} (SPH against plane "
             f"Poiseuille; {pure['n_particles']} particles, {pure['wall_seconds']:.0f} s)"
             if pure else "not run yet") + ".\n",
          f"Krieger-Dougherty fitted to the runs up to phi = {FIT_UP_TO} (least squares on "
          f"log mu_r): with [eta] = 2, "
          + ("no fit (the level has runs at one fraction only)" if not math.isfinite(phi_m_fit)
             else f"phi_m reaches the fit's bound {PHI_M_BOUND:g}: mu_r grows slower than KD "
             f"with [eta] = 2 for any phi_m" if phi_m_fit > 0.99 * PHI_M_BOUND else
             f"phi_m = {phi_m_fit:.3f} (against {PHI_M} for random close packing of disks; "
             f"above 1 it is no packing fraction, only a measure of how much slower than "
             f"KD(0.82) mu_r grows)")
          + (f"; with both free, [eta] = {eta_both:.2f}, phi_m = {phi_m_both:.3f}"
             if math.isfinite(eta_both) else "") + ".\n",
          table(["phi", "seeds", "grains", "mu_r (mean ± std over seeds)", "spread in time",
                 "mu_r / SPH pure", "mu_r from u_max", "KD (0.82)", "vs KD",
                 "KD in the channel", "vs it", "KD in the channel, u_max", "Einstein",
                 "gaps < 2h", "mean gap / dp", "strain", "drift", "wall s / run"], rows)]
    return "\n".join(md), out


def _level_rows(stats, level):
    return stats.get(level, ({}, {}))[1].get("by_phi", {})


def _level_runs(stats, level):
    return stats.get(level, ({}, {}))[0].get("runs", [])


def _seed_run(stats, level, phi, seed):
    return next((r for r in _level_runs(stats, level) if round(r["params"]["phi"], 6) == phi
                 and r["params"]["seed"] == seed), None)


def _seed1(stats, level, phi):
    return _seed_run(stats, level, phi, 1)


def _count(n, noun):
    return f"{'one' if n == 1 else n} {noun}{'' if n == 1 else 's'}"


def _pct(x):
    return f"{100 * x + 0.0:+.1f} %".replace("-0.0 %", "+0.0 %")


def _span(values, fmt="{:.1f}"):
    plus = "+" if "+" in fmt else ""
    form = lambda v: re.sub(r"^-(0(\.0*)?)$", plus + r"\1", fmt.format(v))   # no "-0"
    lo, hi = form(min(values)), form(max(values))
    sep = " to " if "+" in fmt else "-"    # "-13 to +6", not "-13-+6"
    return lo if lo == hi else f"{lo}{sep}{hi}"


def _seed_values(stats, level, phi, key="mu_r"):
    return np.array([r[key] for r in _level_runs(stats, level)
                     if round(r["params"]["phi"], 6) == phi], float)


def _seed_sem(values):
    """The standard error of the mean over seeds (nan with one seed)."""
    return float(np.std(values, ddof=1) / math.sqrt(len(values))) if len(values) > 1 else math.nan


def _seed_spread(stats, level, phi):
    """The level's std of mu_r over seeds at phi over their mean (nan with one seed)."""
    v = _seed_values(stats, level, phi)
    return float(v.std() / v.mean()) if len(v) > 1 else math.nan


def _miss_margin(row, sem):
    """' (X points past the bound, ...)' of a fraction whose mean misses the 10 % target,
    with the mean's standard error where it has one."""
    past = abs(row["kd_rel_error"]) - 0.10
    se = sem / row["kd"]
    if not math.isfinite(se):
        return f" ({100 * past:.1f} points past the bound)"
    return (f" ({100 * past:.1f} points past the bound, against a standard error of the mean "
            f"of {100 * se:.1f} %" + (": within one standard error of it" if se > past else "")
            + ")")


def _steady_bullet(stats, long_rows):
    """The long runs against KD: the target verdict over every fraction the level names,
    with the margin against the mean's standard error."""
    spec = LEVELS["d8_long"]
    wanted = [round(phi, 6) for phi in spec["phi"] if phi <= FIT_UP_TO + 1e-9]
    missing = [phi for phi in wanted if phi not in long_rows]
    rows = [long_rows[phi] for phi in wanted if phi in long_rows]
    if not rows:
        return None
    sem = {phi: _seed_sem(_seed_values(stats, "d8_long", phi))
           for phi in wanted if phi in long_rows}
    drift = max(r["window_drift_rel"] for r in rows)
    seed_std = {phi: long_rows[phi]["mu_r_seed_std"] / long_rows[phi]["mu_r"]
                for phi in wanted if phi in long_rows}
    steady = all(long_rows[phi]["window_drift_rel"] <= max(seed_std[phi], 0.02)
                 for phi in seed_std)
    text = ("* **Long runs** (D = 8 dp, t_visc = 4, strain "
            + _span([r["strain"] for r in rows]) + f", seeds {_span([r['seeds'] for r in rows], '{:d}')}"
            " a fraction): mu_r = " + "; ".join(
                f"{r['mu_r']:.3f} ± {r['mu_r_seed_std']:.3f} at phi = {r['phi_placed']:.2f} "
                f"({_pct(r['kd_rel_error'])} from KD)" for r in rows) + ". ")
    missed = [q for q in wanted if q in long_rows and abs(long_rows[q]["kd_rel_error"]) > 0.10]
    if missing:
        text += ("The target cannot be judged yet: phi = " + ", ".join(f"{q:g}" for q in missing)
                 + " not run. ")
    elif missed:
        text += ("Beyond 10 % of Krieger-Dougherty (phi_m = 0.82) at " + ", ".join(
            f"phi = {long_rows[q]['phi_placed']:.2f}" + _miss_margin(long_rows[q], sem[q])
            for q in missed) + ": the issue's target is not met there. ")
    else:
        phi_w = max(sem, key=lambda q: abs(long_rows[q]["kd_rel_error"]))
        worst = long_rows[phi_w]
        margin = 0.10 - abs(worst["kd_rel_error"])
        se = sem[phi_w] / worst["kd"]
        text += (f"The means are within 10 % of Krieger-Dougherty (phi_m = 0.82) at every "
                 f"fraction up to {FIT_UP_TO}: the issue's target is met by the means. The "
                 f"closest call is phi = {worst['phi_placed']:.2f}, {100 * margin:.1f} points "
                 "inside the bound"
                 + ((f", against a standard error of the mean of {100 * se:.1f} %"
                     + (": the bound is within one standard error, more seeds would settle it"
                        if se > margin else "")) if math.isfinite(se) else "") + ". ")
    eta, phi_m = stats["d8_long"][1].get("eta_phi_m_fit", (float("nan"),) * 2)
    if math.isfinite(eta):
        text += (f"Both KD parameters fitted: [eta] = {eta:.2f} (2 for disks), phi_m = "
                 + (f"{phi_m:.3f} (0.82 assumed). " if phi_m < 0.99 * PHI_M_BOUND else
                    f"at the fit's bound {PHI_M_BOUND:g} (no packing fraction). "))
    multi = [phi for phi in seed_std if long_rows[phi]["seeds"] > 1]
    if multi:
        time_spread = {phi: long_rows[phi]["mu_r_time_spread"] / long_rows[phi]["mu_r"]
                       for phi in multi}
        wider = [phi for phi in multi if seed_std[phi] > time_spread[phi]]
        text += ("The seeds differ by " + _span([100 * seed_std[q] for q in multi])
                 + " % (std over seeds), each run in time by "
                 + _span([100 * time_spread[q] for q in multi]) + " %: "
                 + ("the packing, not the time window, sets the spread at "
                    + ("every fraction" if len(wider) == len(multi) else
                       "phi = " + ", ".join(f"{q:g}" for q in wider))
                    + f" ({_span([r['n_grains'] for r in rows], '{:d}')} disks a packing)"
                    if wider else "the time window sets the spread") + "; single seeds lie "
                 + _span([100 * s["kd_rel_error"] for s in _level_runs(stats, "d8_long")
                          if s["phi_placed"] <= FIT_UP_TO + 0.01], "{:+.0f}")
                 + " % from KD. ")
    text += (f"The mean velocity still drifts by up to {100 * drift:.1f} % between the halves "
             "of the window" + (" (within the seeds' spread)" if steady else
                                ": these runs are close to, not at, a steady state") + ".")
    return text


def _strain_bullet(stats, d8):
    """The short runs against the same packings run longer."""
    short = {(round(s["params"]["phi"], 6), s["params"]["seed"]): s
             for s in _level_runs(stats, "d8")}
    gains = {}
    for s in _level_runs(stats, "d8_long"):
        key = (round(s["params"]["phi"], 6), s["params"]["seed"])
        if key in short:
            gains.setdefault(key[0], []).append(s["mu_r"] / short[key]["mu_r"] - 1.0)
    if not gains:
        return None
    gains = dict(sorted(gains.items()))
    mean_gain = [float(np.mean(g)) for g in gains.values()]
    spread = [d8[phi]["mu_r_seed_std"] / d8[phi]["mu_r"] for phi in gains]
    longer = {round(s["params"]["t_visc"] / short[(round(s["params"]["phi"], 6),
                                                      s["params"]["seed"])]["params"]["t_visc"], 2)
              for s in _level_runs(stats, "d8_long")
              if (round(s["params"]["phi"], 6), s["params"]["seed"]) in short}
    factor = "/".join(f"{q:g}" for q in sorted(longer))
    rising = all(g > s for g, s in zip(mean_gain, spread))
    text = (("* **The short runs are not steady**" if rising else "* **Short against long runs**")
            + " (t_visc = 1, strain " + _span([r["strain"] for r in d8.values()])
            + "): mu_r is " + ", ".join(
                f"{_pct(r['kd_rel_error'])} from KD at phi = {r['phi_placed']:.1f}"
                for r in d8.values()) + f". The same packings run {factor} times longer change "
            "by " + ", ".join(f"{100 * g:+.0f} %" for g in mean_gain)
            + " (mean over seeds) at phi = " + ", ".join(f"{phi:g}" for phi in gains) + ", "
            + ("beyond the seeds' spread at every fraction: the viscosity grows while the "
               "sheared microstructure forms"
               + (", the more the denser" if len(mean_gain) > 1
                  and np.all(np.diff(mean_gain) > 0) else "")
               + ", so mu_r at a strain near 1 is a start-up figure, not the suspension's."
               if rising else "not beyond the seeds' spread everywhere (± "
               + _span([100 * s for s in spread]) + " %)."))
    return text


def _resolution_bullet(stats, d8, have_long):
    fine = _level_runs(stats, "d16_short")
    if not fine:
        return None
    parts, moved, shares = [], [], []
    for r16 in sorted(fine, key=lambda r: r["params"]["phi"]):
        phi = round(r16["params"]["phi"], 6)
        chain = [(n, _seed1(stats, lv, phi)) for n, lv in ((6, "d6"), (8, "d8"))]
        chain = [(n, r) for n, r in chain if r is not None] + [(16, r16)]
        gap = lambda r: r.get("unresolved_gap_fraction")
        text = (f"phi = {phi:g}: mu_r " + " / ".join(f"{r['mu_r']:.3f}" for _, r in chain)
                + " at D = " + " / ".join(str(n) for n, _ in chain) + " dp")
        if len(chain) > 1:
            text += " (" + ", ".join(f"{_pct(b['mu_r'] / a['mu_r'] - 1)} from {na} to {nb} dp"
                                     for (na, a), (nb, b) in zip(chain, chain[1:])) + ")"
        if all(gap(r) is not None for _, r in chain):
            text += ", near gaps under 2h " + " / ".join(f"{gap(r):.2f}" for _, r in chain)
        r8 = _seed1(stats, "d8", phi)
        if r8 is not None:
            change = r16["mu_r"] / r8["mu_r"] - 1.0
            if phi in d8 and d8[phi]["seeds"] > 1:
                rel_std = d8[phi]["mu_r_seed_std"] / d8[phi]["mu_r"]
                beyond = abs(change) > rel_std
                text += (f"; the 8 to 16 dp change is {'beyond' if beyond else 'within'}"
                         f" the d8 seeds' spread (± {100 * rel_std:.1f} %)")
                if beyond:
                    moved.append((phi, change))
            if gap(r8) and gap(r16) is not None:
                shares.append(gap(r16) / gap(r8))
            r8_long = _seed1(stats, "d8_long", phi)
            if r8_long is not None:
                by_strain = r8_long["mu_r"] / r8["mu_r"] - 1.0
                text += (f"; the same packing at 8 dp run to t_visc = 4 gives "
                         f"{r8_long['mu_r']:.3f} ({_pct(by_strain)}): the strain changes mu_r "
                         + ("more" if abs(by_strain) > abs(change) else "less")
                         + " than the refinement does")
        parts.append(text)
    text = ("* **Resolution** (seed 1, t_visc = 1, the same packings scaled; `--levels "
            "d16_short`): " + "; ".join(parts) + ".")
    if shares:
        text += (" From 8 to 16 dp the share of near gaps under 2h "
                 + ("falls" if max(shares) < 1 else "changes") + " to "
                 + _span([100 * q for q in shares], "{:.0f}") + " % of its value")
        up = [f"{phi:g}" for phi, c in moved if c > 0]
        down = [f"{phi:g}" for phi, c in moved if c < 0]
        if up or down:
            text += (", and mu_r moves beyond the seeds' spread: "
                     + "; ".join(s for s in (
                         ("up at phi = " + ", ".join(up) + " (where the gaps under 2h, whose "
                          "fluid is not resolved and whose lubrication is missing, held the "
                          "coarse run's dissipation down)") if up else "",
                         ("down at phi = " + ", ".join(down)) if down else "") if s) + ".")
        else:
            text += (", and mu_r stays within the d8 seeds' spread: at this protocol the "
                     "refinement does not show beyond the packing-to-packing scatter.")
    if not _level_rows(stats, "d16"):
        text += (" These runs stop at a strain near 1" + (" (start-up figures, above)"
                                                          if have_long else "")
                 + "; the 16 dp runs to t_visc = 4 are the d16 level, not run yet.")
    return text


def _long_resolution_bullet(stats):
    """d16 (16 dp, t_visc = 4) against d8_long on the same packings scaled (seed by seed):
    the refinement's change against d8_long's seed spread; the 16 dp mean against the
    target where it has several packings; and what the mean change would make of
    d8_long's mean if every packing moved as the refined ones do."""
    fine = _level_runs(stats, "d16")
    long_rows = _level_rows(stats, "d8_long")
    wanted = [round(phi, 6) for phi in LEVELS["d16"]["phi"]]
    by_fraction = {}
    for r16 in fine:
        by_fraction.setdefault(round(r16["params"]["phi"], 6), []).append(r16)
    parts, verdicts, seeds_used = [], [], set()
    for phi, runs16 in sorted(by_fraction.items()):
        pairs = [(r16, _seed_run(stats, "d8_long", phi, r16["params"]["seed"]))
                 for r16 in sorted(runs16, key=lambda r: r["params"]["seed"])]
        pairs = [(a, b) for a, b in pairs if b is not None]
        if not pairs:
            continue
        seeds_used.update(a["params"]["seed"] for a, _ in pairs)
        changes = [a["mu_r"] / b["mu_r"] - 1.0 for a, b in pairs]
        change = float(np.mean(changes))
        slash = lambda f: " / ".join(f(a, b) for a, b in pairs)
        text = (f"phi = {phi:g}"
                + (" (seeds " + slash(lambda a, b: str(a["params"]["seed"])) + ")"
                   if len(pairs) > 1 else "")
                + ": mu_r " + slash(lambda a, b: f"{a['mu_r']:.3f}") + " at 16 dp ("
                + slash(lambda a, b: _pct(a["kd_rel_error"])) + " from KD) against "
                + slash(lambda a, b: f"{b['mu_r']:.3f}") + " at 8 dp ("
                + slash(lambda a, b: _pct(b["kd_rel_error"])) + "), "
                + " / ".join(_pct(c) for c in changes) + " from 8 to 16 dp"
                + (f" (mean {_pct(change)})" if len(pairs) > 1 else ""))
        spread = _seed_spread(stats, "d8_long", phi)
        if math.isfinite(spread):
            beyond = abs(change) > spread
            text += (f", {'beyond' if beyond else 'within'} d8_long's seed spread "
                     f"(± {100 * spread:.1f} %)")
            verdicts.append((phi, beyond, change))
        if all(a.get("unresolved_gap_fraction") is not None and b.get("unresolved_gap_fraction")
               for a, b in pairs):
            text += ("; near gaps under 2h "
                     + slash(lambda a, b: f"{a['unresolved_gap_fraction']:.2f}") + " against "
                     + slash(lambda a, b: f"{b['unresolved_gap_fraction']:.2f}"))
        if all(a.get("window_drift_rel") is not None for a, _ in pairs):
            text += ("; the 16 dp run" + ("s' mean velocities drift" if len(pairs) > 1
                                          else "'s mean velocity drifts") + " by "
                     + slash(lambda a, b: f"{100 * a['window_drift_rel']:.1f}")
                     + " % between the halves of " + ("their windows" if len(pairs) > 1
                                                      else "its window"))
        if len(pairs) > 1:
            values = np.array([a["mu_r"] for a, _ in pairs])
            kd = float(np.mean([a["mu_r"] / (1.0 + a["kd_rel_error"]) for a, _ in pairs]))
            err = values.mean() / kd - 1.0
            text += (f". Over its {len(pairs)} packings the 16 dp mean is {values.mean():.3f} "
                     f"± {_seed_sem(values):.3f} (standard error), {_pct(err)} from KD: "
                     + ("within" if abs(err) <= 0.10 else "beyond")
                     + f" the target's 10 %, measured on {len(pairs)} packings")
        row = long_rows.get(phi)
        if row is not None and row["seeds"] > len(pairs):
            scaled = row["mu_r"] * (1.0 + change)
            err = scaled / row["kd"] - 1.0
            who = (f"seed {pairs[0][0]['params']['seed']} does" if len(pairs) == 1
                   else f"these {len(pairs)} do on average")
            text += (f". Were every packing to move as {who}, d8_long's {row['seeds']}-seed "
                     f"mean {row['mu_r']:.3f} would become {scaled:.3f}, {_pct(err)} from KD, "
                     + ("within" if abs(err) <= 0.10 else "beyond")
                     + f" the target's 10 % (an estimate from {_count(len(pairs), 'packing')}, "
                     "not a measurement)")
        parts.append(text)
    if not parts:
        return None
    missing = [phi for phi in wanted if phi not in by_fraction]
    seeds = sorted(seeds_used)
    text = ("* **Resolution at the long protocol** (d16: D = 16 dp, t_visc = 4, "
            + (f"seed {seeds[0]}, d8_long's seed-{seeds[0]} packing scaled" if len(seeds) == 1
               else "seeds " + ", ".join(map(str, seeds)) + ", d8_long's packings of those "
               "seeds scaled") + "; `--levels d16`): " + "; ".join(parts) + ".")
    moved = [(phi, c) for phi, beyond, c in verdicts if beyond]
    if moved:
        text += (" The refinement moves mu_r beyond the packings' scatter at phi = "
                 + ", ".join(f"{phi:g}" for phi, _ in moved)
                 + ": the 8 dp runs are not resolved there, and their distance from KD "
                 "is in part the resolution's.")
    elif verdicts:
        text += (" The refinement stays within the packings' scatter: resolution does not "
                 "explain the 8 dp runs' distance from KD.")
    if missing:
        text += (" phi = " + ", ".join(f"{phi:g}" for phi in missing)
                 + " at 16 dp has not completed yet.")
    return text


def _channel_bullet(d8, long_rows):
    rows = list(d8.values())
    under = [1.0 - r["kd_confined"] / r["kd"] for r in rows]
    text = ("* **The channel's walls:** the disks cannot come closer to a plate than a "
            "radius, so the local fraction falls to 0 there. The same law applied to that "
            "local fraction (sphdem.analytic.confined_krieger_dougherty, no free parameter) "
            f"lies {_span([100 * u for u in under], '{:.0f}')} % under the bulk law at phi = "
            + ", ".join(f"{r['phi_placed']:.1f}" for r in rows) + ".")
    if not long_rows:
        return text
    longs = list(long_rows.values())
    closer = [r for r in longs if abs(r["kd_confined_rel_error"]) < abs(r["kd_rel_error"])]
    text += (" The long runs are " + ", ".join(_pct(r["kd_confined_rel_error"]) for r in longs)
             + " off it: closer to it than to the bulk law at "
             + (", ".join(f"phi = {r['phi_placed']:.1f}" for r in closer) if closer else
                "no fraction") + ".")
    same = [phi for phi in long_rows if phi in d8]
    worst_short = max(abs(d8[phi]["kd_confined_rel_error"]) for phi in same) if same else None
    worst_long = max(abs(long_rows[phi]["kd_confined_rel_error"]) for phi in same) if same else None
    above = same and all(long_rows[phi]["kd_confined_rel_error"] > 0 for phi in same)
    if same and worst_short <= 0.10 < worst_long and above:
        text += (f" At the same fractions the short runs lie within {100 * worst_short:.0f} % "
                 f"of it and the long ones up to {100 * worst_long:.0f} % above: the short "
                 "runs' agreement with it is a start-up coincidence, and the depleted layer "
                 "lowers the long runs' mu_r less than the local-fraction law says.")
    return text


def _gap_pressure_bullet(stats):
    """d8_solid_pairs against the same seed-1 packings of d8_long (fluid pairs only): what
    exchanging pressure across the gaps under 2h changes in mu_r, against KD and the seed
    spread of d8_long."""
    rows = _level_rows(stats, "d8_solid_pairs")
    parts = []
    for phi, row in rows.items():
        run = _seed1(stats, "d8_solid_pairs", phi)
        base = _seed1(stats, "d8_long", phi)
        if run is None or base is None:
            continue
        change = run["mu_r"] / base["mu_r"] - 1.0
        spread_rel = _seed_spread(stats, "d8_long", phi)
        parts.append(
            f"phi = {phi:g}: mu_r {run['mu_r']:.3f} against {base['mu_r']:.3f} "
            f"({_pct(change)}; {_pct(row['kd_rel_error'])} from KD, "
            f"{_pct(base['mu_r'] / row['kd'] - 1.0)} with fluid pairs)"
            + ((("; the change is within" if abs(change) <= spread_rel else
                 "; the change is beyond") + f" d8_long's seed spread ({100 * spread_rel:.1f} %)")
               if math.isfinite(spread_rel) else "; d8_long has one seed: no spread to judge by")
            + "; gaps under 2h "
            f"{run['unresolved_gap_fraction']:.2f} against {base['unresolved_gap_fraction']:.2f}")
    if not parts:
        return None
    return ("* **Pressure across the gaps under 2h** (d8_solid_pairs: d8_long's seed-1 "
            "packings with grain_pressure = solid_pairs, the disks' particles pushing on each "
            "other's and the walls' with their mDBC pressure where the gap holds no fluid): "
            + "; ".join(parts) + ".")


def _lubrication_bullet(stats):
    """d8_lubrication against d8_long on the same packings (phi, seed): what the squeeze
    film the gaps under ~dp miss changes in mu_r, seed by seed, and the mean against KD."""
    runs = {(round(r["params"]["phi"], 6), r["params"]["seed"]): r
            for r in _level_runs(stats, "d8_lubrication")}
    base = {(round(r["params"]["phi"], 6), r["params"]["seed"]): r
            for r in _level_runs(stats, "d8_long")}
    rows = _level_rows(stats, "d8_lubrication")
    long_rows = _level_rows(stats, "d8_long")
    parts, within = [], []
    for phi in sorted({k[0] for k in runs}):
        pairs = [(runs[k], base[k]) for k in sorted(runs) if k[0] == phi and k in base]
        if not pairs or phi not in rows:
            continue
        change = np.array([a["mu_r"] / b["mu_r"] - 1.0 for a, b in pairs])
        row = rows[phi]
        n = len(pairs)
        same = np.mean([b["mu_r"] for _, b in pairs])
        text = (f"phi = {phi:g} ({n} seed{'s' if n > 1 else ''}): mu_r {row['mu_r']:.3f}, "
                f"{_pct(row['kd_rel_error'])} from KD (fluid pairs alone on the same packings "
                f"{same:.3f}, {_pct(same / row['kd'] - 1.0)})")
        if n > 1:
            sem = _seed_sem(_seed_values(stats, "d8_lubrication", phi)) / row["kd"]
            text += f", standard error of the mean {100 * sem:.1f} %"
        text += (f"; the change seed by seed {_span(100 * change, '{:+.1f}')} % "
                 f"(mean {_pct(change.mean())})")
        rel = _seed_spread(stats, "d8_long", phi)
        if math.isfinite(rel):
            within.append(abs(change.mean()) <= rel and change.mean() <= rel / 2)
            text += ((", within" if abs(change.mean()) <= rel else ", beyond")
                     + f" d8_long's seed spread ({100 * rel:.1f} %)")
        gaps = [(a["unresolved_gap_fraction"], b["unresolved_gap_fraction"]) for a, b in pairs]
        text += (f"; gaps under 2h {np.mean([g[0] for g in gaps]):.2f} against "
                 f"{np.mean([g[1] for g in gaps]):.2f}")
        parts.append(text)
    if not parts:
        return None
    # every change within the seed spread, none raising mu_r by half of it
    verdict = (" The film's dissipation does not show in mu_r above the runs' own scatter: "
               "the shortfall from KD at phi = 0.4 does not come from the unresolved squeeze "
               "films." if within and all(within) else "")
    return ("* **The squeeze film under ~dp** (d8_lubrication: d8_long's packings with "
            "grain_lubrication = squeeze, the leading lubrication term the fluid cannot "
            "resolve added under a 1 dp gap; validation/report/lubrication.md): "
            + "; ".join(parts) + "." + verdict)


def findings(stats):
    """What the runs show, with their numbers (empty until d8 has run); every verdict is
    computed from the runs, none is written in."""
    d8 = _level_rows(stats, "d8")
    if not d8:
        return ""
    long_rows = _level_rows(stats, "d8_long")
    bullets = [_steady_bullet(stats, long_rows) if long_rows else None,
               _strain_bullet(stats, d8) if long_rows else None,
               _resolution_bullet(stats, d8, bool(long_rows)),
               _long_resolution_bullet(stats),
               _channel_bullet(d8, long_rows), _gap_pressure_bullet(stats),
               _lubrication_bullet(stats)]
    beyond = [r for phi, r in d8.items() if r["phi_placed"] > FIT_UP_TO + 0.01
              and phi not in long_rows]
    if long_rows and beyond:
        bullets.append("* **Not covered:** phi = " + ", ".join(
            f"{r['phi_placed']:.1f}" for r in beyond) + " was run only at t_visc = 1 ("
            + ", ".join(f"{_pct(r['kd_rel_error'])} from KD"
                        + (f", {r['unresolved_gap_fraction']:.0%} of the near gaps under 2h"
                           if r.get("unresolved_gap_fraction") is not None else "")
                        for r in beyond)
            + "); past the target's range, its long-run mu_r is not measured.")
    return "\nFindings.\n\n" + "\n\n".join(b for b in bullets if b) + "\n"


def rerun_path():
    return os.path.join(REPORT, "suspension_rerun.md")


def rerun_check(stats):
    """report/suspension_rerun.md: the levels re-run at this code against the figures of the
    committed section, kept while some of its levels' runs are gone (made before
    validation/archive/ existed) and the section cannot be rewritten whole."""
    stored = stored_section("suspension")
    path = os.path.join(REPORT, "suspension.md")
    stamp = None
    if os.path.exists(path):
        with open(path) as f:
            stamp = re.search(r"\(code ([0-9a-f]+(?:-dirty)?)\)", f.read())
    change = lambda new, old: f"{100 * (new / old - 1) + 0.0:+.1f} %".replace("-0.0", "+0.0")
    rows, missing, not_rerun = [], [], []
    for level in LEVELS:
        old, (_, st) = stored.get(level) or {}, stats[level]
        if not old:
            continue
        if not st:
            missing.append(level)
            continue
        new = {round(phi, 6): r for phi, r in st["by_phi"].items()}
        for key, o in sorted(old["by_phi"].items(), key=lambda kv: float(kv[0])):
            r = new.get(round(float(key), 6))
            if r is None:
                not_rerun.append(f"{level} phi = {key}")
                continue
            rows.append([level, f"{r['phi_placed']:.3f}", f"{o['seeds']} / {r['seeds']}",
                         f"{o['mu_r']:.3f} ± {o['mu_r_seed_std']:.3f}",
                         f"{r['mu_r']:.3f} ± {r['mu_r_seed_std']:.3f}",
                         change(r["mu_r"], o["mu_r"]) if r["seeds"] == o["seeds"] else
                         f"{r['seeds']} of {o['seeds']} seeds so far",
                         f"{o['unresolved_gap_fraction']:.2f} / {r['unresolved_gap_fraction']:.2f}",
                         f"{o['n_particles']} / {r['n_particles']}",
                         f"{o['wall_seconds']:.0f} / {r['wall_seconds']:.0f}"])
    if not rows:
        if os.path.exists(rerun_path()):
            os.remove(rerun_path())
        return
    body = [
        "## Suspension: the stored figures re-run at the current code\n",
        f"`python validation/suspension.py --levels LEVEL` (code {code_version()}). The "
        "section above was last written at code "
        + (stamp[1] if stamp else "(not stamped)") + " from runs made at that code or "
        "before, and made before validation/archive/ existed, so they are gone; it is "
        "rewritten only once every level is re-run ("
        + (", ".join(missing) + " not yet" if missing else "all are")
        + (f"; not re-run: {', '.join(not_rerun)}" if not_rerun else "") + "). "
        "Meanwhile each level re-run is compared here with the stored figures: a change "
        "beyond the seeds' spread means the code has moved the physics, not chance.\n",
        table(["level", "phi", "seeds stored / re-run", "mu_r stored", "mu_r re-run",
               "change", "gaps < 2h stored / re-run", "particles stored / re-run",
               "wall s / run stored / re-run"], rows),
        "\nParticles that differ mean the grains are laid out otherwise than when the stored "
        "runs were made (the layered disks and the midpoint lever arm came in at a923303, "
        "after the stored d6 runs and before the stored d8 ones).\n",
    ]
    pure = {lv: stats[lv][0]["pure"] for lv in LEVELS if stats[lv][0]["pure"]
            and "pure" not in LEVELS[lv]}
    if pure:
        body.append("Pure fluid re-run: " + "; ".join(
            f"{lv} U / U0 = {p['mean_velocity'] / p['mean_velocity_pure']:.4f} "
            f"({p['wall_seconds']:.0f} s)" for lv, p in pure.items()) + ".\n")
    write_section("suspension_rerun", "\n".join(body))
    print("wrote", rerun_path())


def plots(levels):
    fig, ax = plt.subplots(1, 4, figsize=(20, 4.4))
    phi = np.linspace(0, 0.55, 100)
    ax[0].plot(phi, krieger_dougherty(phi, PHI_M), "k-", label=f"Krieger-Dougherty, phi_m = {PHI_M}")
    ax[0].plot(phi, 1 + 2 * phi, "k:", label="Einstein 1 + 2 phi")
    phi_c = phi[phi <= 0.5]
    ax[0].plot(phi_c, [confined(q)[0] for q in phi_c], "k-.",
               label="Krieger-Dougherty in the 10 D channel (wall-depleted)")
    marks = {"d6": "v", "d8": "o", "d16": "s"}
    sc = None
    for level, (data, stats) in levels.items():
        if not data["runs"]:
            continue
        m = marks.get(level, "^")
        runs = data["runs"]
        ax[0].plot([s["phi_placed"] for s in runs], [s["mu_r"] for s in runs], m, mfc="none",
                   alpha=0.6, label=f"{level}: each seed")
        rows = stats["by_phi"].values()
        ax[0].errorbar([r["phi_placed"] for r in rows], [r["mu_r"] for r in rows],
                       yerr=[r["mu_r_seed_std"] for r in rows], fmt=m + "-", capsize=3,
                       label=f"{level}: mean ± std")
        if math.isfinite(stats["phi_m_fit"]):
            ax[0].plot(phi, krieger_dougherty(np.minimum(phi, 0.99 * stats["phi_m_fit"]),
                                              stats["phi_m_fit"]), "--", lw=0.8,
                       label=f"KD fit to {level}: phi_m = {stats['phi_m_fit']:.3f}")
        # each run: its error against phi (colour: its share of gaps under 2h) and
        # against its mean near gap
        err = [100 * s["kd_rel_error"] for s in runs]
        sc = ax[1].scatter([s["phi_placed"] for s in runs], err,
                           c=[s["unresolved_gap_fraction"] or 0 for s in runs], marker=m,
                           cmap="viridis", vmin=0, vmax=0.6, s=45, zorder=3, label=level)
        ax[2].scatter([s["gap_over_dp_mean"] for s in runs], err, c=[s["phi_placed"] for s in runs],
                      marker=m, cmap="plasma", vmin=0, vmax=0.5, s=45, zorder=3, label=level)
    # accuracy against cost: per phi, the mean |error| of each level against its
    # particle-steps (machine-independent; wall seconds varied 2x with the load)
    for phi_value in sorted({round(s["params"]["phi"], 6) for d, _ in levels.values()
                             for s in d["runs"]}):
        pts = []
        for level, (data, _) in levels.items():
            sel = [s for s in data["runs"] if round(s["params"]["phi"], 6) == phi_value]
            if sel:
                pts.append((np.mean([s["n_particles"] * s["n_steps"] for s in sel]),
                            100 * abs(np.mean([s["kd_rel_error"] for s in sel])), level))
        pts.sort()
        ax[3].plot([q[0] for q in pts], [q[1] for q in pts], "-o", label=f"phi = {phi_value}")
        for x, y, level in pts:
            ax[3].annotate(level, (x, y), fontsize=7)
    ax[0].set(xlabel="area fraction phi", ylabel="relative viscosity mu_r", ylim=(0.9, None))
    ax[0].legend(fontsize=7)
    for a in ax[1:3]:
        a.axhspan(-10, 10, color="0.92", zorder=0)
        a.set(ylabel="mu_r vs Krieger-Dougherty (%)")
    ax[1].axvline(FIT_UP_TO, color="0.6", lw=0.8)
    ax[1].set(xlabel="area fraction phi", title="failure map (colour: share of near gaps < 2h)")
    if sc is not None:
        fig.colorbar(sc, ax=ax[1])
    ax[2].axvline(2.0 * math.sqrt(2.0), color="0.6", lw=0.8)
    ax[2].set(xlabel="mean near gap / dp (line: 2h)", title="error against the gaps (colour: phi)")
    ax[3].set(xscale="log", xlabel="particle-steps per run", ylabel="|mu_r - KD| / KD (%)",
              title="accuracy against cost (mean over seeds)")
    ax[3].legend(fontsize=7)
    name = savefig(fig, "suspension_viscosity.png")
    # stationarity: the mixture's mean velocity over time, seed 1 of each phi (Fig. S4)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for level, (data, _) in levels.items():
        for s in data["runs"] + ([data["pure"]] if data["pure"] else []):
            if s["params"]["seed"] != 1 and s["params"]["phi"] > 0:
                continue
            path = os.path.join(s["dir"], "probes", "mixture.csv")
            if not os.path.exists(path):
                continue
            a = np.genfromtxt(path, delimiter=",", names=True)
            p = s["params"]
            W = p["W_over_D"] * p["D"]
            ax.plot(a["t"] * p["nu"] / W ** 2, a["mixture_ux"] / s["mean_velocity_pure"],
                    "-" if level == "d8" else "--", lw=1,
                    label=f"{level} phi = {s['phi_placed']:.2f}")
    ax.set(xlabel="t nu / W^2", ylabel="U / U0 (mixture flux / pure fluid's)",
           title="stationarity (seed 1); averaged over the second half")
    ax.legend(fontsize=7, ncol=2)
    return name, savefig(fig, "suspension_stationarity.png")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", default="d6,d8,d16")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--allow-lost", action="store_true",
                    help="write the section even if it loses levels whose runs are gone")
    args = ap.parse_args()
    levels = [lv for lv in args.levels.split(",") if lv]
    if not args.report_only:
        for level in levels:
            run_level(level, args.workers)
    sections, stats = [], {}
    for level in LEVELS:
        data = load(level)
        md, st = level_section(level, data)
        sections.append(md)
        stats[level] = (data, st)
    try:
        refuse_to_drop("suspension", {lv: st for lv, (_, st) in stats.items()},
                       args.allow_lost, "python validation/suspension.py --levels LEVEL")
    except SystemExit:
        rerun_check(stats)       # what the levels re-run so far say of the stored figures
        raise
    if os.path.exists(rerun_path()):    # every level re-run: the section supersedes it
        os.remove(rerun_path())
    figs = plots(stats)
    head = [
        "# Suspension viscosity (2D disks, Krieger-Dougherty)\n",
        f"`python validation/suspension.py` (code {code_version()}); "
        "`cases/suspension_poiseuille_2d.py` as `sphdem sweep` runs in "
        "validation/runs/suspension/. A periodic channel W = 10 D wide and as long, "
        "driven by a body force, Re = 0.8 for the pure fluid; neutrally buoyant limestone "
        "disks (friction 0.35, stiffness x 0.01), random packing; averaged over "
        "the second half of each run (t nu / W^2 = 0.5-1 at t_visc = 1, 2-4 at t_visc = 4). mu_r = U0 / U with U the mixture's mean velocity (flux) "
        "and U0 = f W^2 / (12 nu); 'mu_r / SPH pure' divides by the SPH pure-fluid run "
        "instead. Target (issue 10): within 10 % of Krieger-Dougherty up to phi = 0.4.\n",
        "'gaps < 2h': share of the near-neighbour surface gaps (grain-grain and "
        "grain-wall, those under D) narrower than 2h over the averaging window: there "
        "the fluid between the surfaces is not resolved, lubrication is missing and only "
        "contacts act. 'strain': the mean shear strain of the run (2 u_max t / W), "
        "'drift': the change of U between the two halves of the window.\n",
    ]
    body = "\n".join(head + [sec + "\n" for sec in sections] + [findings(stats)] + [f"![mu_r]({figs[0]})\n", f"![stationarity]({figs[1]})\n"])
    write_section("suspension", body, {lv: st for lv, (_, st) in stats.items()})


if __name__ == "__main__":
    main()
