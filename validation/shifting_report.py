"""Shifting models side by side (issue 7): none, Lind et al. (2012) and the time-consistent
Skillen et al. (2013), on the dam break (L/dp = 20, 40, to T = 4.5, past the impact) and
the viscous film (h/dp = 10, 20): error against the reference, wall seconds, and the
particle-disorder measure of the bulk (the half of the fluid with the most neighbours):
median nearest-neighbour distance / dp (1 on a lattice; pairing lowers it) and the
coefficient of variation of that distance. Writes report/shifting.{md,json} and
report/shifting.png.

    python validation/shifting_report.py [--quick]
"""
import argparse

from common import case, plt, savefig, table, write_section
from sphdem.measures import bulk_spacing
from sphdem.run import run_case

MODELS = ("none", "lind", "skillen")
CASES = {
    # label: case, resolution key, (quick, full) levels, error field, fixed settings
    "dambreak": ("dambreak_2d", "n_width", ((20,), (20, 40)), "front_mean_rel_error",
                 {"T_end": 4.5}),
    "film": ("film_2d", "n_depth", ((10, 20), (10, 20)), "linf_error_rel", {"Re": 1.0}),
}


def main(quick):
    rows = []
    for label, (name, key, levels, field, fixed) in CASES.items():
        for n in levels[0] if quick else levels[1]:
            for model in MODELS:
                s, sim = run_case(case(name), dict(fixed, shifting=model, **{key: n}),
                                  progress=False)
                med, cv = bulk_spacing(sim.stepper.state, sim.params.h, sim.params.dp)
                rows.append({"case": label, "resolution": n, "shifting": model,
                             "error": s.get(field), "wall_seconds": s["wall_seconds"],
                             "median_spacing": med, "spacing_cv": cv, "status": s["status"]})
                print(f"  {label} {key}={n} {model}: error {s.get(field)} spacing {med:.3f} "
                      f"cv {cv:.3f}", flush=True)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for label, marker in (("dambreak", "o"), ("film", "s")):
        for model in MODELS:
            rr = [r for r in rows if r["case"] == label and r["shifting"] == model]
            kw = dict(marker=marker, label=f"{label} {model}")
            axes[0].loglog([r["wall_seconds"] for r in rr], [r["error"] for r in rr], **kw)
            axes[1].plot([r["resolution"] for r in rr], [r["median_spacing"] for r in rr], **kw)
            axes[2].plot([r["resolution"] for r in rr], [r["spacing_cv"] for r in rr], **kw)
    axes[0].set(xlabel="wall seconds", ylabel="error (front mean / film Linf)")
    axes[1].set(xlabel="resolution", ylabel="bulk median spacing / dp")
    axes[2].set(xlabel="resolution", ylabel="bulk spacing CV")
    axes[0].legend(fontsize=6)
    md = ["## Shifting: none, Lind, Skillen\n",
          "Error against the reference (dam break: mean relative front error against Martin "
          "& Moyce, run to T = 4.5; film: Linf of the Nusselt profile), cost, and the bulk "
          "particle disorder (median nearest-neighbour spacing / dp, its coefficient of "
          "variation).\n", f"![shifting]({savefig(fig, 'shifting.png')})\n",
          table(["case", "resolution", "shifting", "error", "wall s", "median spacing / dp",
                 "spacing CV"],
                [[r["case"], r["resolution"], r["shifting"], r["error"], r["wall_seconds"],
                  r["median_spacing"], r["spacing_cv"]] for r in rows])]
    md.append(reading(rows))
    write_section("shifting", "\n".join(md), rows)


def reading(rows):
    """The findings, from this run's rows."""
    def get(label, n, model, key="error"):
        r = [r for r in rows if r["case"] == label and r["resolution"] == n
             and r["shifting"] == model]
        return r[0][key] if r else float("nan")
    db = sorted({r["resolution"] for r in rows if r["case"] == "dambreak"})
    fl = sorted({r["resolution"] for r in rows if r["case"] == "film"})
    per = lambda label, levels, model: " / ".join(f"{100 * get(label, n, model):.2f}"
                                                  for n in levels)
    return (
        "\nReading. Dam break (L/dp " + " / ".join(map(str, db)) + "): the bulk's median "
        "spacing is " + ", ".join(f"{m} " + " / ".join(f"{get('dambreak', n, m, 'median_spacing'):.3f}"
                                                       for n in db) for m in MODELS)
        + " dp (no shifting lets particles pair up), the front error (%) "
        + ", ".join(f"{m} {per('dambreak', db, m)}" for m in MODELS)
        + "; the lowest front error: " + ", ".join(
            f"{min(MODELS, key=lambda m: get('dambreak', n, m))} at L/dp {n}" for n in db)
        + ". The dam break defaults to Skillen: the lowest or within a few tenths of a point "
        "of it, with a bulk ordered between none's and Lind's. Film (h/dp " + " / ".join(map(str, fl)) + ", run to "
        "steady state against its start-up series), Linf (%): "
        + ", ".join(f"{m} {per('film', fl, m)}" for m in MODELS)
        + ". The film starts on a lattice and stays ordered without shifting, so any "
        "shifting only perturbs a steady shear flow: it runs without (its default). An "
        "earlier reading that put Skillen first on the film compared at t = 1.5 h^2/nu, "
        "where the start-up, still 2.5 % short of the steady film, cancelled the shifted "
        "film's excess speed.\n")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args().quick)
