"""Reference cases against their references: dam-break front (Martin & Moyce 1952),
still tank (hydrostatics, DBC and mDBC), Poiseuille and Couette profiles at
Re = 0.1, 1, 10, 100 (series solutions), viscous film (Nusselt).

    python validation/cases_report.py            # publication resolution
    python validation/cases_report.py --quick    # coarse, a few minutes
    python validation/cases_report.py --film-only 20   # the film alone, its part replaced
"""
import argparse

import numpy as np

from common import plt, run, savefig, table, write_section


FILM_HEADING = "### Viscous film on a 10 degree slope"


def film_section(n_film):
    s = run("film_2d", {"Re": 1.0, "n_depth": n_film})
    md = [f"{FILM_HEADING}, Re = 1 (h_N/dp = {n_film}, {s['params']['viscosity']}, shifting "
          f"{s['params']['shifting']}, to t = {s['params']['t_visc']:g} h_N^2 / nu)\n",
          table(["surface velocity err / u_s", "Linf / u_s", "L2 / u_s",
                 "Linf against the steady film", "start-up left", "film depth / h_N"],
                [[s["surface_velocity_rel_error"], s["linf_error_rel"], s["l2_error_rel"],
                  s["linf_error_rel_steady"], s["startup_left"], s["film_depth"] / 0.01]])]
    return md, s


def film_only(n_film):
    """Run the film again and replace its part of report/cases.md and cases.json."""
    import json
    import os
    from common import REPORT
    with open(os.path.join(REPORT, "cases.md")) as f:
        text = f.read()
    with open(os.path.join(REPORT, "cases.json")) as f:
        res = json.load(f)
    md, res["film"] = film_section(n_film)
    head = text[:text.index(FILM_HEADING)] if FILM_HEADING in text else text + "\n"
    write_section("cases", head + "\n".join(md), res)


def main(quick):
    n_db, n_hs, n_ch, n_film = (20, 20, 20, 20) if quick else (80, 60, 40, 40)
    res = {}
    md = ["## Reference cases\n"]
    # dam break
    db = run("dambreak_2d", {"n_width": n_db, "T_end": 4.0})
    res["dambreak"] = db
    from sphdem.analytic import martin_moyce
    ref, _ = martin_moyce()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for k, (T, Z) in ref.items():
        ax.plot(T, Z, "o", label=f"Martin & Moyce {k}")
    ax.plot(db["front_T"], db["front_Z"], "-k", label=f"sphdem L/dp={n_db}")
    ax.set(xlabel="T = t sqrt(2g/L)", ylabel="Z = x/L", xlim=(0, 4), ylim=(1, 5))
    ax.legend(fontsize=7)
    md.append(f"### Dam break (L/dp = {n_db})\n\n![dam break]({savefig(fig, 'dambreak_front.png')})\n")
    md.append(table(["series", "T", "Z ref", "Z sim", "rel. error"],
                    [[e["series"], e["T"], e["Z_ref"], e["Z_sim"], e["rel_error"]]
                     for e in db["front_errors"]]))
    md.append("\nFront speed dZ/dT for T >= 1.5 (independent of the experiment's time origin): " +
              ", ".join(f"{k}: sim {v['sim']:.3f} vs {v['ref']:.3f} ({v['rel_error']:+.1%})"
                        for k, v in db["front_speed"].items()) + "\n")
    # still tank
    rows = []
    for wall in ("mdbc", "dbc"):
        s = run("hydrostatic_2d", {"n_depth": n_hs, "t_end": 1.0, "wall": wall})
        res[f"hydrostatic_{wall}"] = s
        rows.append([wall, s["pressure_bottom_rel_error"], s["pressure_mid_rel_error"],
                     s["wall_force_rel_error"], s["pressure_noise"], s["wall_seconds"]])
    md.append(f"### Still tank (H/dp = {n_hs}, t = 1 s)\n")
    md.append(table(["wall", "P deepest layer err", "P mid-depth err", "wall force vs weight",
                     "pressure noise / rho g H", "wall s"], rows))
    # channels
    md.append(f"\n### Poiseuille and Couette (mDBC no-slip, L/dp = {n_ch})\n")
    rows = []
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.4))
    for ci, name in enumerate(("poiseuille_2d", "couette_2d")):
        for re in (0.1, 1.0, 10.0, 100.0):
            s = run(name, {"Re": re, "n_gap": n_ch, "wall": "mdbc"})
            res[f"{name}_Re{re}"] = s
            if s["status"] != "completed":
                rows.append([name, re, "unstable", "", "", s["wall_seconds"]])
                continue
            rows.append([name, re, s["linf_error_rel"], s["l2_error_rel"],
                         s["startup_max_linf_rel"], s["wall_seconds"]])
            z = np.array(s["profile_z"])
            axes[ci].plot(np.array(s["profile_u"]) / s["u_scale"], z, ".", label=f"Re={re:g}")
            axes[ci].plot(np.array(s["profile_ref"]) / s["u_scale"], z, "-k", lw=0.6)
        axes[ci].set(title=name, xlabel="u / u_max", ylabel="z (m)")
        axes[ci].legend(fontsize=7)
    md.append(table(["case", "Re", "Linf / u_max", "L2 / u_max", "start-up max Linf", "wall s"], rows))
    md.append(f"\n![profiles]({savefig(fig, 'channel_profiles.png')})\n")
    film_md, res["film"] = film_section(n_film)
    md += film_md
    write_section("cases", "\n".join(md), res)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--film-only", type=int, metavar="N_DEPTH", default=None,
                    help="run only the film (at h_N/dp = N_DEPTH) and replace its part of "
                         "the report")
    a = ap.parse_args()
    if a.film_only:
        film_only(a.film_only)
    else:
        main(a.quick)
