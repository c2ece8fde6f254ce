"""Accuracy against cost: error against wall time (and particle count) for Poiseuille
(Re = 1), the viscous film (Re = 1) and the dam break, one line per method variant
(DBC / mDBC, coefh, shifting on/off, density diffusion on/off, symplectic / Verlet
integrator), each at several
resolutions. Writes report/accuracy_vs_cost.csv, a PNG per case and marks the Pareto
front (no other run is both cheaper and more accurate).

    python validation/accuracy_vs_cost.py [--quick]
"""
import argparse
import csv
import os

from common import REPORT, plt, run, savefig, table, write_section

VARIANTS = {
    "mdbc": {},
    "dbc": {"wall": "dbc"},
    "coefh1.3": {"coefh": 1.3},
    "shift-toggled": {"shifting": None},   # the case's default, flipped
    "no-ddt": {"diffusion": "none"},
    "verlet": {"integrator": "verlet"},    # one force evaluation per step (issue 6)
    "skillen": {"shifting": "skillen"},    # time-consistent shifting (issue 7)
    "lind": {"shifting": "lind"},
}
CASES = {
    # case, resolution key, levels (quick, full), error field, fixed settings, default shifting
    "poiseuille": ("poiseuille_2d", "n_gap", ((10, 20), (10, 20, 40)), "linf_error_rel", {"Re": 1.0}, "none"),
    "film": ("film_2d", "n_depth", ((10, 20), (10, 20, 40)), "linf_error_rel", {"Re": 1.0}, "none"),
    "dambreak": ("dambreak_2d", "n_width", ((15, 25), (20, 40, 80)), "front_mean_rel_error",
                 {"T_end": 3.0}, "skillen"),
}


def pareto(points):
    """Indices of the points not dominated in (cost, error)."""
    keep = []
    for i, (c, e) in enumerate(points):
        if not any((c2 <= c and e2 <= e) and (c2 < c or e2 < e) for c2, e2 in points):
            keep.append(i)
    return keep


def main(quick):
    rows = []
    md = ["## Accuracy against cost\n",
          "Error (relative Linf of the profile for the channel and the film, mean relative "
          "front error for the dam break) against wall-clock seconds of the run on this "
          "machine; filled markers are on the Pareto front.\n"]
    for label, (name, key, levels, field, fixed, default_shift) in CASES.items():
        lv = levels[0] if quick else levels[1]
        for var, sets in VARIANTS.items():
            sets = dict(sets)
            if "shifting" in sets and sets["shifting"] is None:
                sets["shifting"] = "none" if default_shift != "none" else "skillen"
            for n in lv:
                s = run(name, dict(fixed, **sets, **{key: n}))
                err = s.get(field) if s["status"] == "completed" else None
                rows.append({"case": label, "variant": var, "resolution": n,
                             "n_particles": s.get("n_particles"), "wall_seconds": s["wall_seconds"],
                             "error": err, "status": s["status"]})
        pts = [r for r in rows if r["case"] == label and r["error"] is not None]
        front = set(pareto([(r["wall_seconds"], r["error"]) for r in pts]))
        for i, r in enumerate(pts):
            r["pareto"] = i in front
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
        for var in VARIANTS:
            vr = [r for r in pts if r["variant"] == var]
            if not vr:
                continue
            for ax, xkey in zip(axes, ("wall_seconds", "n_particles")):
                line, = ax.loglog([r[xkey] for r in vr], [r["error"] for r in vr], "-", label=var)
                for r in vr:
                    ax.plot(r[xkey], r["error"], "o", color=line.get_color(),
                            mfc=line.get_color() if r["pareto"] else "none")
        axes[0].set(xlabel="wall seconds", ylabel=field, title=label)
        axes[1].set(xlabel="particles", title=label)
        axes[0].legend(fontsize=7)
        md.append(f"### {label}\n\n![{label}]({savefig(fig, f'accuracy_vs_cost_{label}.png')})\n")
        md.append(table(["variant", "resolution", "particles", "wall s", "error", "Pareto"],
                        [[r["variant"], r["resolution"], r["n_particles"], r["wall_seconds"],
                          r["error"], "yes" if r["pareto"] else ""] for r in pts]))
        failed = [r for r in rows if r["case"] == label and r["error"] is None]
        if failed:
            md.append("\nUnstable: " + ", ".join(f"{r['variant']} at {r['resolution']}" for r in failed))
        md.append("")
    os.makedirs(REPORT, exist_ok=True)
    with open(os.path.join(REPORT, "accuracy_vs_cost.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["case", "variant", "resolution", "n_particles",
                                          "wall_seconds", "error", "status", "pareto"])
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in w.fieldnames})
    write_section("accuracy_vs_cost", "\n".join(md))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args().quick)
