"""Where methods fail: each failure of METHOD.md section 11 next to its remedy, measured
(the same pairs tests/test_failure_modes.py and tests/test_unstable.py assert).

    python validation/failures.py
"""
from common import run, table, write_section


def main():
    rows = []
    a = run("poiseuille_2d", {"Re": 0.01, "n_gap": 20, "t_visc": 0.2, "dt_viscous": False})
    b = run("poiseuille_2d", {"Re": 0.01, "n_gap": 20, "t_visc": 0.2})
    rows.append(["dt3 off, Poiseuille Re = 0.01, L/dp = 20", "blow-up",
                 a.get("diagnosis", {}).get("message", a["status"])[:160],
                 f"dt3 on: {b['status']}, Linf {b.get('linf_error_rel', float('nan')):.3g}"])
    a = run("poiseuille_2d", {"Re": 1.0, "n_gap": 20, "wall": "dbc"})
    b = run("poiseuille_2d", {"Re": 1.0, "n_gap": 20, "wall": "mdbc"})
    rows.append(["DBC, Poiseuille Re = 1, L/dp = 20", "near-wall velocity error / u_max",
                 f"{a['near_wall_error_rel']:.3g} (Linf {a['linf_error_rel']:.3g})",
                 f"mDBC: {b['near_wall_error_rel']:.3g} (Linf {b['linf_error_rel']:.3g})"])
    a = run("hydrostatic_2d", {"n_depth": 20, "t_end": 0.6, "diffusion": "none"})
    b = run("hydrostatic_2d", {"n_depth": 20, "t_end": 0.6})
    rows.append(["no density diffusion, still tank", "std(P - P_hydro) / rho g H",
                 f"{a['pressure_noise']:.3g}", f"Fourtakas: {b['pressure_noise']:.3g}"])
    a = run("hydrostatic_2d", {"n_depth": 20, "t_end": 0.6, "c0": 8.0, "U": 0.5})
    rows.append(["c0 = 8 m/s < sqrt(gH/delta), still tank", "max |rho/rho0 - 1|",
                 f"{a['density_error_max']:.3g}",
                 f"automatic c0 = {b['build']['c0']:.3g} m/s: {b['density_error_max']:.3g}"])
    a = run("hydrostatic_2d", {"n_depth": 20, "t_end": 0.6, "wall_layers": 1})
    rows.append(["mDBC with 1 wall layer (< 2h), still tank", "leak",
                 a.get("diagnosis", {}).get("message", a["status"])[:160],
                 f"3 layers: {b['status']}, wall force err {b['wall_force_rel_error']:.3g}"])
    md = ["## Where methods fail\n",
          "Each row: the failure, its signature as measured, and the remedy measured the same "
          "way. The shifting failure (particle disorder without shifting, nearest-neighbour "
          "distance CV 0.28 vs 0.21 in the dam break after impact) is asserted in "
          "tests/test_failure_modes.py. Found while measuring: the viscous criterion dt3 "
          "with lambda = 1 is conservative by more than 3x here (Poiseuille at Re = 0.1, "
          "L/dp = 20 runs stable without it); the blow-up needs Re = 0.01.\n",
          table(["set-up", "signature", "measured", "remedy"], rows)]
    write_section("failures", "\n".join(md))


if __name__ == "__main__":
    main()
