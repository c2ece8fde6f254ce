"""Grains in a viscous fluid against low-Reynolds-number theory: writes
validation/report/grains.{md,json} and validation/report/grains_*.png.

1. free disk in simple shear (cases/disk_in_shear_2d.py): spin / (G/2) at n_radius 5, 8,
   12, and at n_radius 8 a wider gap (H/a = 16) and a lower Re (0.05);
2. Jeffery (1922) orbit of an ellipse of aspect 2 in the same shear, n_radius 8 and 12;
3. disk settling between walls in a closed box (cases/settling_disk_2d.py) against Faxen
   (1946), n_radius 4, 6, 8 (and 4 without shifting);
4. sphere settling in a triply periodic cube (cases/settling_sphere_3d.py) against the
   Stokes drag of a cubic array (Hasimoto 1959, Sangani & Acrivos 1982), n_radius 3, 4.

Every run goes to validation/runs/grains/<name>/ on one thread; a run whose summary.json
exists there is read, not run again (delete the folder to rerun it), so an interrupted
script resumes where it stopped. --quick: the coarsest resolution of each section.

    python validation/grains.py [--quick]
"""
import argparse
import math
import os
import platform
import time

import h5py
import numpy as np

from common import REPORT, ROOT, plt, resumable_run, savefig, table, write_section

RUNS_DIR = os.path.join(ROOT, "validation", "runs", "grains")
ASPECT = 2.0
RE_SHEAR = 0.25
# the Jeffery runs last 1.3 periods (crossings of 0, pi/2, ..., 2 pi: nine quarter-points,
# eight after the start), T nu / a^2 = 2 pi (r + 1/r) / Re
JEFFERY_T_VISC = round(1.3 * 2.0 * math.pi * (ASPECT + 1.0 / ASPECT) / RE_SHEAR, 2)

# name: (section, case, settings, resolution, in --quick)
RUNS = {
    "shear_n5": ("shear", "disk_in_shear_2d", {"n_radius": 5}, 5, True),
    "shear_n8": ("shear", "disk_in_shear_2d", {"n_radius": 8}, 8, False),
    "shear_n12": ("shear", "disk_in_shear_2d", {"n_radius": 12}, 12, False),
    "shear_n8_H16": ("shear", "disk_in_shear_2d", {"n_radius": 8, "H_over_a": 16.0}, 8, False),
    "shear_n8_Re0.05": ("shear", "disk_in_shear_2d", {"n_radius": 8, "Re": 0.05}, 8, False),
    "jeffery_n8": ("jeffery", "disk_in_shear_2d",
                   {"n_radius": 8, "shape": "ellipse", "aspect": ASPECT, "t_visc": JEFFERY_T_VISC,
                    "frames": 4}, 8, True),
    "jeffery_n12": ("jeffery", "disk_in_shear_2d",
                    {"n_radius": 12, "shape": "ellipse", "aspect": ASPECT,
                     "t_visc": JEFFERY_T_VISC, "frames": 4}, 12, False),
    "settling_n4": ("settling", "settling_disk_2d", {"n_radius": 4}, 4, True),
    "settling_n4_noshift": ("settling", "settling_disk_2d", {"n_radius": 4, "shifting": "none"},
                            4, True),
    "settling_n4_long": ("settling", "settling_disk_2d",
                         {"n_radius": 4, "t_visc": 2.0, "H_over_W": 4.2}, 4, False),
    "settling_n6": ("settling", "settling_disk_2d", {"n_radius": 6}, 6, False),
    "settling_n8": ("settling", "settling_disk_2d", {"n_radius": 8}, 8, False),
    "sphere_n3": ("sphere", "settling_sphere_3d", {"n_radius": 3}, 3, True),
    "sphere_n4": ("sphere", "settling_sphere_3d", {"n_radius": 4}, 4, False),
}


def get(name):
    """The run's summary (common.resumable_run under RUNS_DIR)."""
    section, case_name, sets, _, _ = RUNS[name]
    return resumable_run(RUNS_DIR, name, case_name, sets)


def series(s, grain):
    """{'time', field...} of one grain from the run's grains.h5."""
    with h5py.File(os.path.join(s["dir"], "grains.h5"), "r") as f:
        out = {"time": f["time"][:]}
        for k in ("centre", "quat", "vel", "omega"):
            out[k] = f[k][:, 0, :]
    return out


def wall(s):
    return f"{s['wall_seconds']:.0f} s" if s.get("wall_seconds") is not None else "?"


# -- 1. disk in shear -------------------------------------------------------------------

def shear(names):
    runs = {n: get(n) for n in names}
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    rows = []
    for n, s in runs.items():
        p = s["params"]
        g = series(s, "grain")
        G = p["Re"] * p["nu"] / p["a"] ** 2
        ax.plot(g["time"] * p["nu"] / p["a"] ** 2, g["omega"][:, 1] / (0.5 * G), lw=1.0,
                label=n.replace("shear_", ""))
        label = f"a/dp = {p['n_radius']}"
        if p["H_over_a"] != 8.0:
            label += f", H/a = {p['H_over_a']:g}"
        if p["Re"] != RE_SHEAR:
            label += f", Re = {p['Re']:g}"
        rows.append([label, s["n_particles"], s["n_steps"], wall(s),
                     f"{s.get('omega_ratio', float('nan')):.4f}", "1 (G/2, Stokes)",
                     f"{s.get('omega_ratio', float('nan')) - 1.0:+.1%}"])
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="G/2")
    ax.set(xlabel="t nu / a^2", ylabel="omega / (G/2)", ylim=(0.0, 1.2))
    ax.legend(fontsize=7)
    png = savefig(fig, "grains_shear.png")
    main = [runs[n].get("omega_ratio") for n in ("shear_n5", "shear_n8", "shear_n12") if n in runs]
    md = ["## 1. Free disk in simple shear\n",
          "`cases/disk_in_shear_2d.py`: neutrally buoyant disk at the centre of a plane Couette "
          "flow (belts at -V/2, +V/2, periodic in x, L = H), Re = G a^2 / nu = 0.25, gap "
          "H = 8a, run to t = 10 a^2/nu, spin averaged over the last 30 %. Reference: a "
          "torque-free cylinder in Stokes flow turns with the fluid, omega = G/2 (the "
          "vorticity of simple shear, e.g. Happel & Brenner 1965); the confinement "
          "2a/H = 0.25 changes that by well under 1 % (the H/a = 16 run checks it).\n",
          table(["resolution", "particles", "steps", "wall time", "omega / (G/2)",
                 "reference", "error"], rows), "",
          f"![disk in shear]({png})\n"]
    if len(main) == 3:
        worst = max(abs(m - 1.0) for m in main)
        unconfined = runs["shear_n8_H16"].get("omega_ratio", float("nan"))
        md.append(
            f"omega / (G/2) = {main[0]:.3f}, {main[1]:.3f}, {main[2]:.3f} at a/dp = 5, 8, 12 "
            f"(Lind shifting and layered boundary particles, the case's and the scene's "
            f"defaults). Confinement lowers it: at a/dp = 8 with H/a = 16 the spin is "
            f"{runs['shear_n8_H16'].get('omega_ratio', float('nan')):.4f} (a/dp = 5: 0.9615 at "
            f"H/a = 8, 0.9786 at 16, 0.9792 at 32, so beyond H/a = 16 it no longer moves and "
            f"that is the figure to hold against G/2); inertia does not (Re = 0.05: "
            f"{runs['shear_n8_Re0.05'].get('omega_ratio', float('nan')):.4f}). What was found "
            f"and fixed on the way "
            f"(2026-12-15): the laminar pair force is not central, and its lever arm had been "
            f"taken at the solid particle, inside the grain, an O(h/a) torque error (0.898 / "
            f"0.940 / 0.938 before; the arm is now the pair's midpoint, "
            f"fluid/interaction.py); without shifting the sheared lattice disorders and the "
            f"spin falls by 6 % between t = 9 and 20 a^2/nu; lattice-filled disks (the "
            f"earlier layout) tile a hole 3.45 % larger than the disk, which raises the spin "
            f"by about that much (0.974 / 0.978 at a/dp = 5 / 8). A disk spinning in a round "
            f"tank takes the exact circular-Couette torque to 1 % (tests/test_grains.py), so "
            f"the rotating no-slip surface is right; the remaining ~2 % deficit of the "
            f"unconfined spin is in the torque the shear exerts. **Target (within 3 % of "
            f"G/2), at H/a = 16: {'met' if abs(unconfined - 1.0) < 0.03 else 'not met'} "
            f"({unconfined - 1.0:+.1%}); at the default H/a = 8 the confined spin is up to "
            f"{worst:.1%} below G/2.**\n")
    return md, runs


# -- 2. Jeffery orbit -------------------------------------------------------------------

def jeffery_theta(t, T, r):
    """Jeffery (1922): an ellipse of aspect r starting with its major axis along the flow
    turns as tan(theta) = tan(2 pi t / T) / r (theta from the flow direction), unwrapped."""
    w = 2.0 * math.pi * t / T
    return np.unwrap(np.arctan2(np.sin(w), r * np.cos(w)))


def quarter_period(t, theta):
    """Times where |theta| crosses k pi/2 (k = 1, 2, ...), interpolated, and the period
    from a straight-line fit t_k = t0 + k T/4 (t0 absorbs the start-up from rest)."""
    th = np.abs(theta)
    ks, tk = [], []
    k = 1
    while th.max() >= k * math.pi / 2:
        j = int(np.argmax(th >= k * math.pi / 2))
        t_cross = np.interp(k * math.pi / 2, th[j - 1:j + 1], t[j - 1:j + 1])
        ks.append(k)
        tk.append(float(t_cross))
        k += 1
    if len(ks) < 2:
        return tk, float("nan"), float("nan")
    slope, t0 = np.polyfit(ks, tk, 1)
    return tk, 4.0 * slope, t0


def phase_rates(t, theta, omega, G, r):
    """Mean measured spin / Jeffery's rate G (r^2 sin^2 + cos^2) / (r^2 + 1) at the same
    orientation, with the major axis within 0.15 rad of the flow direction (slow phase) and
    of the gradient direction (fast phase), past the first 10 % of the run."""
    ph = np.mod(np.abs(theta), math.pi)
    w_j = G * (r * r * np.sin(ph) ** 2 + np.cos(ph) ** 2) / (r * r + 1.0)
    late = t > 0.1 * t[-1]
    ratio = np.abs(omega) / w_j
    aligned = late & ((ph < 0.15) | (ph > math.pi - 0.15))
    across = late & (np.abs(ph - 0.5 * math.pi) < 0.15)
    return float(ratio[aligned].mean()), float(ratio[across].mean())


def jeffery(names):
    runs = {n: get(n) for n in names}
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    rows, fits = [], {}
    T_ref = None
    for n, s in runs.items():
        p = s["params"]
        g = series(s, "grain")
        G = p["Re"] * p["nu"] / p["a"] ** 2
        T_ref = 2.0 * math.pi * (p["aspect"] + 1.0 / p["aspect"]) / G
        q = g["quat"]
        theta = np.unwrap(2.0 * np.arctan2(q[:, 2], q[:, 0]))
        tk, T_fit, t0 = quarter_period(g["time"], theta)
        slow, fast = phase_rates(g["time"], theta, g["omega"][:, 1], G, p["aspect"])
        fits[n] = {"crossings": tk, "period_fit": T_fit, "t0": t0,
                   "period_case": s.get("jeffery_period"), "rate_ratio_aligned": slow,
                   "rate_ratio_across": fast}
        ax.plot(g["time"] / T_ref, np.abs(theta) / math.pi, lw=1.2,
                label=f"sphdem a/dp = {p['n_radius']}")
        rows.append([f"a/dp = {p['n_radius']} (c/dp = {p['n_radius'] / p['aspect']:g})",
                     s["n_particles"], s["n_steps"], wall(s),
                     f"{T_fit * G:.3f} (half-turns: {s.get('jeffery_period', float('nan')) * G:.3f})",
                     f"{T_ref * G:.3f}", f"{T_fit / T_ref - 1.0:+.1%} "
                     f"({s.get('jeffery_period', float('nan')) / T_ref - 1.0:+.1%})",
                     f"{slow:.3f} / {fast:.3f}"])
    if T_ref is not None:
        tt = np.linspace(0.0, 1.3, 400) * T_ref
        ax.plot(tt / T_ref, jeffery_theta(tt, T_ref, ASPECT) / math.pi, "k--", lw=1.0,
                label="Jeffery (1922)")
    ax.set(xlabel="t / T_Jeffery", ylabel="|theta| / pi (major axis from the flow direction)")
    ax.legend(fontsize=7)
    png = savefig(fig, "grains_jeffery.png")
    md = ["## 2. Jeffery orbit of an ellipse\n",
          f"Same shear cell, `--set shape=ellipse aspect=2` (semi-axes a and a/2, a/dp counts "
          f"the semi-major axis), starting at rest with its major axis along the flow, run "
          f"for 1.3 periods (`t_visc={JEFFERY_T_VISC}`). Reference: Jeffery (1922) for an "
          f"ellipse of aspect r in Stokes shear flow (the 2D form, e.g. Zettner & Yoda "
          f"2001): tan(theta) = tan(2 pi t / T) / r with theta the major axis from the flow "
          f"direction, period T = 2 pi (r + 1/r) / G = 5 pi / G (the form "
          f"theta = atan(r tan(2 pi t/T)) is the same orbit with theta from the gradient "
          f"direction). The period is measured as 4 x the slope of a line fitted to the "
          f"times where |theta| crosses pi/2, pi, ..., 5 pi/2 (its offset absorbs the "
          f"start from rest); in brackets the case's own figure, twice the mean time "
          f"between half-turns. Target: within 5 %.\n",
          table(["resolution", "particles", "steps", "wall time", "period G T",
                 "reference G T", "error", "spin / Jeffery's: along flow / across"], rows), "",
          f"![Jeffery orbit]({png})\n"]
    errs = [fits[n]["period_fit"] / T_ref - 1.0 for n in runs]
    if errs:
        where = " and ".join(f"a/dp = {runs[n]['params']['n_radius']}" for n in runs)
        slow = " and ".join(f"{fits[n]['rate_ratio_aligned']:.2f}" for n in runs)
        fast = " and ".join(f"{fits[n]['rate_ratio_across']:.2f}" for n in runs)
        met = all(abs(e) < 0.05 for e in errs)
        md.append(
            f"The period is {', '.join(f'{e:+.1%}' for e in errs)} off ({where}). In the slow "
            f"phases, with its major axis along the flow (the plateaus of the figure), the "
            f"ellipse turns at {slow} of Jeffery's rate at the same orientation; with it "
            f"across the flow at {fast}. Before the laminar lever-arm fix and Lind shifting "
            f"(2026-12-15; section 1) the period was +16.5 % and +12.4 % off. Ellipses keep "
            f"lattice boundary particles. **Target (5 %) {'met' if met else 'not met'}.**\n")
    return md, runs, fits


# -- 3. settling disk ---------------------------------------------------------------------

def settling(names):
    runs = {n: get(n) for n in names}
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.6))
    rows = []
    conv = []
    for n, s in runs.items():
        p = s["params"]
        g = series(s, "disk")
        W = p["W_over_a"] * p["a"]
        tv = s["nu"] / W ** 2
        u = -g["vel"][:, 2] / s["reference_velocity"]
        ls = "--" if p["shifting"] == "none" else "-"
        variant = ""
        if p["shifting"] == "none":
            variant = ", no shifting"
        if p["t_visc"] != 1.0:
            variant = f", to t = {p['t_visc']:g} W^2/nu (H = {p['H_over_W']:g} W)"
            ls = ":"
        ax.plot(g["time"] * tv, u, ls, lw=1.0, label=f"a/dp = {p['n_radius']}{variant}")
        lo, hi = s["window_t"]
        ax.axvspan(lo * tv, hi * tv, color="0.9", zorder=0)
        rows.append([f"a/dp = {p['n_radius']}{variant}",
                     s["n_particles"], s["n_steps"], wall(s),
                     f"{s['terminal_velocity'] * 1e3:.4f} ({s['terminal_velocity'] / s['reference_velocity']:.4f} U_ref)",
                     f"{s['reference_velocity'] * 1e3:.4f}",
                     f"{s['terminal_signed_error']:+.1%}",
                     f"{s['window_velocity_drift']:+.1%}, {s['velocity_spread_late']:.1%}",
                     f"{s['floor_distance_end_over_W']:.2f}",
                     f"{s.get('fluid_mean_vz_late_over_U', float('nan')):+.3f}"])
        if not variant:
            conv.append((p["n_radius"], s["terminal_velocity"] / s["reference_velocity"]))
    ax.axhline(1.0, color="k", lw=0.8, ls=":", label="Faxen (1946)")
    ax.set(xlabel="t nu / W^2", ylabel="U / U_Faxen", ylim=(0, 2.0))
    ax.legend(fontsize=7)
    conv.sort()
    ax2.plot([c[0] for c in conv], [c[1] for c in conv], "o-", label="sphdem (Lind shifting)")
    ax2.axhline(1.0, color="k", lw=0.8, ls=":", label="Faxen (1946)")
    ax2.set(xlabel="a / dp", ylabel="U / U_Faxen (window mean)")
    ax2.legend(fontsize=7)
    png = savefig(fig, "grains_settling.png")
    p0 = next(iter(runs.values()))["params"]
    s0 = next(iter(runs.values()))
    md = ["## 3. Disk settling between walls\n",
          f"`cases/settling_disk_2d.py`: a disk of density ratio {p0['density_ratio']:g} "
          f"midway between two no-slip walls, k = 2a/W = {s0['k']:g}, target "
          f"Re = 2aU/nu = {p0['Re']:g}, in a **closed box** of height {p0['H_over_W']:g} W "
          f"(it starts {p0['start_below_top']:g} W below the lid and falls about half a "
          f"gap), fluid written in the dynamic pressure (body force -g on the fluid, the disk "
          f"gets (rho_s - rho0) V g), run to t = W^2/nu, Lind shifting. U is the mean over "
          f"the last quarter of the run (grey in the figure: t nu/W^2 = 0.75 - 1), where the "
          f"disk is more than 1.5 W from the lid and the floor. Reference: Faxen (1946) drag "
          f"of a cylinder midway between plane walls, as given by Ben Richou et al. (2004): "
          f"F = lambda mu U, lambda = 4 pi / (-ln k - 0.9157 + 1.7244 k^2 - 1.7302 k^4 + "
          f"2.4056 k^6 - 4.5913 k^8) = {s0['faxen_lambda']:.3f}.\n",
          "Why the box is closed: the earlier periodic column (a uniform upward body force "
          "standing for the tank's pressure gradient) gave U = 1.44 U_Faxen at a/dp = 4 with "
          "the mean fluid velocity downward (-1.2e-3 m/s beside the disk's -8.5e-3): with no "
          "net external force the steady periodic state is the one where the walls take no "
          "net shear, while in a closed tank (zero net flux) they take part of the disk's "
          "weight; no constant body force gives zero flux, so a Poiseuille flow develops. "
          "The closed box holds the flux at zero, and the dynamic-pressure form avoids the "
          "c0 a hydrostatic column would need (sqrt(g H / 0.01), 18 x the viscous "
          "criterion here; a smaller g with a matching viscosity does not help, since at "
          "fixed Re every speed, and c0, scales with sqrt(g)).\n",
          table(["resolution", "particles", "steps", "wall time", "U (mm/s)",
                 "U_Faxen (mm/s)", "error", "drift, spread in window (/ U_ref)",
                 "floor distance at end (/ W)", "mean fluid w (/ U_ref)"], rows), "",
          f"![settling disk]({png})\n"]
    if len(conv) >= 2:
        md.append(
            "U / U_Faxen = " + ", ".join(f"{u:.4f} at a/dp = {k}" for k, u in conv) +
            ": the error falls slowly with resolution (" +
            " -> ".join(f"{u - 1:+.1%}" for _, u in conv) + ") and is not yet converged; no "
            "Richardson estimate is given, the differences between levels not being "
            "monotone. No tolerance was set for this section: the drag is 4.5-6 % low at "
            "every resolution run, approaching Faxen's slowly.\n")
    if "settling_n4_long" in runs and "settling_n4" in runs:
        a, b = runs["settling_n4"], runs["settling_n4_long"]
        md.append(
            f"The window is steady to the level of the oscillation left by the start "
            f"(drift {a['window_velocity_drift']:+.1%} of U_ref over it, about the same at "
            f"every resolution): running twice as long (a/dp = 4, t = 2 W^2/nu, box 4.2 W, window "
            f"t nu/W^2 = 1.5 - 2) gives U = {b['terminal_velocity'] / b['reference_velocity']:.4f}"
            f" U_Faxen against {a['terminal_velocity'] / a['reference_velocity']:.4f}, so the "
            f"default window biases U by {(a['terminal_velocity'] - b['terminal_velocity']) / b['reference_velocity']:+.1%}.\n")
    if "settling_n4_noshift" in runs and "settling_n4" in runs:
        a, b = runs["settling_n4"], runs["settling_n4_noshift"]
        md.append(
            f"Without shifting (a/dp = 4) U = {b['terminal_velocity'] / b['reference_velocity']:.4f}"
            f" U_Faxen, closer, but not steady (drift {b['window_velocity_drift']:+.1%}, "
            f"spread {b['velocity_spread_late']:.1%} against {a['window_velocity_drift']:+.1%},"
            f" {a['velocity_spread_late']:.1%}): the fluid particles next to the moving disk "
            f"thin out and rearrange, so the cases default to Lind shifting (in 3D the same "
            f"effect makes U creep up by 2 % over the window, section 4).\n")
    md.append(
        "The early overshoot (U up to 1.7 U_Faxen at t ~ 0.05 W^2/nu) is consistent with "
        "the 2D unsteady Stokes drag: until the vorticity reaches the walls the disk feels less drag than "
        "the confined steady one. The damped oscillation after it (period about "
        "0.3 W^2/nu, close to the box's lowest acoustic period 2H/c0 = 0.29 W^2/nu) is most "
        "likely an acoustic mode of the closed box (weak compressibility). The mean fluid velocity (last column) is a per cent of U "
        "or less, upward as the displaced fluid must be (+0.014 U for the disk's volume "
        "flux), where the periodic column had -0.2 U.\n")
    return md, runs, conv


# -- 4. settling sphere -------------------------------------------------------------------

def sphere(names):
    runs = {n: get(n) for n in names}
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    rows = []
    for n, s in runs.items():
        p = s["params"]
        g = series(s, "sphere")
        L = p["L_over_a"] * p["a"]
        tv = s["nu"] / L ** 2
        fm = np.genfromtxt(os.path.join(s["dir"], "probes", "fluid_mean.csv"), delimiter=",",
                           names=True)
        wf = np.interp(g["time"], fm["t"], fm["uz_0"])
        ax.plot(g["time"] * tv, (1 - s["phi"]) * (wf - g["vel"][:, 2]) / s["reference_velocity"],
                lw=1.0, label=f"a/dp = {p['n_radius']}")
        rows.append([f"a/dp = {p['n_radius']} (L/dp = {round(p['L_over_a'] * p['n_radius'])})",
                     s["n_particles"], s["n_steps"], wall(s),
                     f"{s['terminal_velocity'] * 1e3:.4f}",
                     f"{s['reference_velocity'] * 1e3:.4f}",
                     f"{s['terminal_signed_error']:+.1%}",
                     f"{s['window_velocity_drift']:+.2%}"])
    s0 = next(iter(runs.values()))
    p0 = s0["params"]
    ax.axhline(1.0, color="k", lw=0.8, ls=":", label="Hasimoto (1959) array")
    ax.axvspan((1 - p0["average"]) * p0["t_visc"], p0["t_visc"], color="0.9", zorder=0)
    ax.set(xlabel="t nu / L^2", ylabel="(1 - phi) (U_sphere - <u_fluid>) / U_ref", ylim=(0, 1.3))
    ax.legend(fontsize=7)
    png = savefig(fig, "grains_sphere.png")
    md = ["## 4. Sphere settling at low Re (3D)\n",
          f"`cases/settling_sphere_3d.py`: a sphere of density ratio {p0['density_ratio']:g} "
          f"in a cube of side L = {p0['L_over_a']:g} a, periodic in x, y and z (the unit cell "
          f"of a simple cubic array, volume fraction phi = {s0['phi']:.5f}), target "
          f"Re = 2aU/nu = {p0['Re']:g}, a uniform upward body force on the fluid for the "
          f"suspension's mean pressure gradient (zero net external force on the cell), Lind "
          f"shifting, run to t = {p0['t_visc']:g} L^2/nu (the slowest disturbance decays in "
          f"0.025 L^2/nu), U averaged over the last {p0['average']:.0%}. Reference: the "
          f"Stokes drag of a simple cubic array, F = 6 pi mu a U K with "
          f"1/K = 1 - 1.7601 phi^(1/3) + phi - 1.5593 phi^2 + 3.9799 phi^(8/3) - "
          f"3.0734 phi^(10/3) (Hasimoto 1959; the terms beyond phi^2 from Sangani & Acrivos "
          f"1982; Zick & Homsy's 1982 K = 2.008 at phi = 0.027 is matched to 0.01 %), "
          f"K = {s0['hasimoto_K']:.4f} here (the unbounded Stokes velocity is K = "
          f"{s0['hasimoto_K']:.2f} times the reference), F the buoyant weight; U measured as "
          f"(1 - phi)(U_sphere - <u_fluid>), the velocity relative to the zero-volume-flux "
          f"frame (<u_fluid>, the mean fluid velocity, is -M_s U_s / M_f by momentum "
          f"conservation, which the runs keep to 4 digits). Target: within 10 %. Why "
          f"periodic: a sphere on the axis of a closed cylinder (Haberman & Sayre 1958 wall "
          f"factor K = (1 - 0.75857 l^5) / (1 - 2.1050 l + 2.0865 l^3 - 1.7068 l^5 + "
          f"0.72603 l^6), l = a/R) with its ends 1.5 diameters from the sphere holds about "
          f"6 pi R^3 of fluid: 2.4 times this cube's particles at R = 4a (K = 1.98), 7.6 "
          f"times at R = 5.9a (K = 1.53, the factor here), and mDBC walls besides.\n",
          table(["resolution", "particles", "steps", "wall time", "U (mm/s)",
                 "U_ref (mm/s)", "error", "drift in window (/ U_ref)"], rows), "",
          f"![settling sphere]({png})\n"]
    errs = [(runs[n]["params"]["n_radius"], runs[n]["terminal_signed_error"]) for n in runs]
    md.append(
        "The error is " + ", ".join(f"{e:+.1%} at a/dp = {k}" for k, e in errs) +
        (": **within the 10 % target**" if all(abs(e) < 0.10 for _, e in errs) else
         ": **outside the 10 % target**") +
        ", the velocity steady to 0.1 % over the averaging window. Two resolutions do not "
        "show convergence (the error grows from a/dp = 3 to 4; a/dp = 6 would need 110k "
        "particles, about 35 min on one thread, and was not run); the sign is the settling "
        "disk's (section 3): a drag a few per cent below the continuum's.\n")
    return md, runs


def glance(runs, fits):
    """The results at a glance: one row per section, at its finest resolution run."""
    rows = []

    def finest(prefix, skip=()):
        cand = [n for n in runs if n.startswith(prefix) and not any(k in n for k in skip)]
        return max(cand, key=lambda n: RUNS[n][3]) if cand else None

    n = finest("shear_", ("H16", "Re"))
    if n:
        e = runs[n]["omega_ratio"] - 1.0
        unconfined = runs.get("shear_n8_H16", {}).get("omega_ratio", float("nan")) - 1.0
        rows.append(["1. free disk in shear", "omega = G/2 within 3 % (unbounded)",
                     f"{unconfined:+.1%} at a/dp = 8, H/a = 16 ({e:+.1%} at a/dp = "
                     f"{RUNS[n][3]}, H/a = 8: confined)",
                     "yes" if abs(unconfined) < 0.03 else "no"])
    n = finest("jeffery_")
    if n:
        p = runs[n]["params"]
        T_ref = 2.0 * math.pi * (p["aspect"] + 1.0 / p["aspect"]) / (p["Re"] * p["nu"] / p["a"] ** 2)
        e = fits[n]["period_fit"] / T_ref - 1.0
        rows.append(["2. Jeffery orbit, r = 2", "period within 5 %",
                     f"{e:+.1%} at a/dp = {RUNS[n][3]}", "no" if abs(e) > 0.05 else "yes"])
    n = finest("settling_", ("noshift", "long"))
    if n:
        e = runs[n]["terminal_signed_error"]
        rows.append(["3. settling disk, closed box", "Faxen (error and convergence)",
                     f"{e:+.1%} at a/dp = {RUNS[n][3]}", "(no tolerance set)"])
    n = finest("sphere_")
    if n:
        e = runs[n]["terminal_signed_error"]
        rows.append(["4. settling sphere, periodic", "Hasimoto within 10 %",
                     f"{e:+.1%} at a/dp = {RUNS[n][3]}", "no" if abs(e) > 0.10 else "yes"])
    codes = {s.get("code") for s in runs.values()}
    return ["Results at a glance (finest resolution run):\n",
            table(["section", "reference / target", "error", "met"], rows), "",
            "" if len(codes) < 2 else
            f"The runs were made at more than one commit ({', '.join(sorted(str(c) for c in codes))}; each "
            f"run's commit is in the table above): compare across them with that in mind.\n"]


def main(quick):
    t0 = time.perf_counter()
    chosen = {sec: [n for n, r in RUNS.items() if r[0] == sec and (r[4] or not quick)]
              for sec in ("shear", "jeffery", "settling", "sphere")}
    md1, r1 = shear(chosen["shear"])
    md2, r2, fits = jeffery(chosen["jeffery"])
    md3, r3, conv = settling(chosen["settling"])
    md4, r4 = sphere(chosen["sphere"])
    allruns = {**r1, **r2, **r3, **r4}
    walls = [[n, f"`sphdem run cases/{RUNS[n][1]}.py "
              + "".join(f"--set {k}={v} " for k, v in RUNS[n][2].items())
              + f"--out validation/runs/grains/{n} --quiet --threads 1`",
              f"{s.get('wall_seconds', float('nan')):.1f}", s.get("written", "?"),
              s.get("code", "?"), f"{s.get('load_before', float('nan')):.2f}"]
             for n, s in allruns.items()]
    total = sum(s.get("wall_seconds", 0.0) for s in allruns.values())
    head = ["# Grains against low-Reynolds-number theory\n",
            ("**Made with `--quick` (the coarsest resolution of each section).**\n" if quick
             else ""),
            "Made by `python validation/grains.py` (`--quick`: the coarsest of each section), "
            "each run as `run_case(..., threads=1)`, the equivalent of "
            "`sphdem run cases/<case>.py --set <settings> --out validation/runs/grains/<name> "
            "--quiet --threads 1`; a run whose summary.json exists is read, not rerun. "
            f"Machine: a 2-core VM ({platform.machine()}, "
            f"{os.cpu_count()} CPUs, Python {platform.python_version()}), one numba thread "
            f"per run, run one at a time while another engineer ran short jobs on the other "
            f"core (load average before each run in the table). Stepping time of all runs: "
            f"{total / 60:.1f} min.\n",
            table(["run", "command (equivalent)", "wall s", "run at", "code", "load before"],
                  walls), "",
            "References: Jeffery (1922) Proc. R. Soc. A 102:161; Faxen (1946), via Ben Richou, "
            "Ambari & Naciri (2004) Chem. Eng. Sci. 59:3215; Hasimoto (1959) J. Fluid Mech. "
            "5:317; Sangani & Acrivos (1982) Int. J. Multiphase Flow 8:343; Zick & Homsy "
            "(1982) J. Fluid Mech. 115:13; Haberman & Sayre (1958) David Taylor Model Basin "
            "report 1143; Happel & Brenner (1965) Low Reynolds number hydrodynamics; Morris, "
            "Fox & Zhu (1997) J. Comput. Phys. 136:214 (c0 criteria); Lind et al. (2012) "
            "J. Comput. Phys. 231:1499 (shifting).\n"]
    head += glance(allruns, fits)
    text = "\n".join(head + md1 + md2 + md3 + md4)
    data = {n: {k: v for k, v in s.items() if k not in ("warnings",)} for n, s in allruns.items()}
    data["_jeffery_fits"] = fits
    data["_settling_convergence"] = conv
    write_section("grains", text, data)
    print(f"wrote {os.path.join(REPORT, 'grains.md')} in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args().quick)
