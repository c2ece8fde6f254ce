"""Convergence of the viscous channels: Poiseuille and Couette (Re = 1) and the film at
three resolutions, DBC and mDBC, with L-infinity and L2 errors against the series
solutions and the observed order p = log2(e(dp) / e(dp/2)).

    python validation/convergence.py [--quick]
"""
import argparse
import math

from common import plt, run, savefig, table, write_section


def main(quick):
    levels = (10, 20, 40) if quick else (10, 20, 40, 80)
    rows, data = [], {}
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for name, key in (("poiseuille_2d", "n_gap"), ("couette_2d", "n_gap"), ("film_2d", "n_depth")):
        for wall in ("mdbc", "dbc"):
            errs = []
            for n in levels:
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
          table(["case", "wall", "L/dp", "Linf", "order", "L2", "order", "wall s"], rows),
          f"\n![convergence]({savefig(fig, 'convergence.png')})\n"]
    write_section("convergence", "\n".join(md), data)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args().quick)
