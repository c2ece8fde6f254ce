"""Probes: time series sampled during a run.

* point / line: SPH (Shepard-normalised) interpolation of velocity and pressure over the
  fluid neighbours of each probe point, f(x) = sum_j V_j f_j W(x - x_j) / sum_j V_j W;
  NaN where no fluid is within the kernel support;
* front: largest coordinate of the fluid along an axis (optionally below a height);
* surface: free-surface height, the largest z of the fluid within a strip around x;
* layers: mean fluid particle velocity in slabs along an axis (for channel profiles);
* wall forces: the force of the fluid on each wall (always recorded).
"""
import csv
import os

import numpy as np

from ..fluid.eos import tait_pressure
from ..kernels import wendland_alpha, wendland_w
from ..kinds import FLUID
from ..neighbours import pairs_within
from . import atomic_path


def interpolate(stepper, points):
    """Shepard interpolation of velocity (M, dim) and pressure (M,) at points (M, dim)."""
    st = stepper.state
    a = st.arrays
    g = stepper.grid
    p = stepper.p
    points = np.ascontiguousarray(points, dtype=np.float64)
    pairs, disp = pairs_within(a["pos"], points, 2.0 * p.h, g.lo, g.cell_size,
                               stepper.cell_start, *g.tables)
    j = pairs[:, 1]
    fluid = a["kind"][j] == FLUID
    pairs, disp, j = pairs[fluid], disp[fluid], j[fluid]
    r = np.sqrt((disp ** 2).sum(axis=1))
    alpha = wendland_alpha(p.h, p.dim)
    w = np.array([wendland_w(x, p.h, alpha) for x in r]) if r.size else np.zeros(0)
    vw = a["mass"][j] / a["rho"][j] * w
    m = points.shape[0]
    den = np.bincount(pairs[:, 0], weights=vw, minlength=m)
    press = np.array([tait_pressure(x, p.rho0, p.tait_b, p.gamma) for x in a["rho"][j]]) \
        if j.size else np.zeros(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        vel = np.stack([np.bincount(pairs[:, 0], weights=vw * a["vel"][j, k], minlength=m)
                        for k in range(p.dim)], axis=1) / den[:, None]
        pr = np.bincount(pairs[:, 0], weights=vw * press, minlength=m) / den
    return vel, pr


class ProbeSet:
    """Samples the scene's probes; `series[name]` is {'columns': [...], 'rows': [...]}."""

    def __init__(self, scene, stepper):
        self.dim = scene.dim
        self.column = scene.axis_index
        self.stepper = stepper
        self.probes = []
        for pr in scene.probes:
            pts = None
            if pr.points is not None:
                pts = pr.points[:, [0, 2]] if self.dim == 2 else pr.points.copy()
            self.probes.append((pr, pts))
        self.wall_names = [w.name for w in scene.walls]
        self.axis_names = ["x", "z"] if self.dim == 2 else ["x", "y", "z"]
        self.series = {}
        for pr, pts in self.probes:
            self.series[pr.name] = {"columns": self._columns(pr, pts), "rows": []}
        if self.wall_names:
            cols = ["t"] + [f"{w}_F{ax}" for w in self.wall_names for ax in self.axis_names]
            self.series["wall_forces"] = {"columns": cols, "rows": []}

    def _columns(self, pr, pts):
        if pr.kind in ("point", "line"):
            cols = ["t"]
            for i in range(len(pts)):
                cols += [f"u{ax}_{i}" for ax in self.axis_names] + [f"p_{i}"]
            return cols
        if pr.kind == "layers":
            cols = ["t"]
            for i in range(pr.options["n"]):
                cols += [f"u{ax}_{i}" for ax in self.axis_names]
            return cols
        return ["t", "value"]

    def sample(self):
        st = self.stepper.state
        a = st.arrays
        t = st.time
        fluid = a["kind"] == FLUID
        for pr, pts in self.probes:
            if pr.kind in ("point", "line"):
                vel, press = interpolate(self.stepper, pts)
                row = [t]
                for i in range(len(pts)):
                    row += vel[i].tolist() + [float(press[i])]
            elif pr.kind == "layers":
                o = pr.options
                x = a["pos"][fluid, self.column(pr.axis)]
                idx = np.floor((x - o["lo"]) / (o["hi"] - o["lo"]) * o["n"]).astype(int)
                ok = (idx >= 0) & (idx < o["n"])
                cnt = np.bincount(idx[ok], minlength=o["n"])[: o["n"]]
                row = [t]
                means = np.stack([np.bincount(idx[ok], weights=a["vel"][fluid][ok, k],
                                              minlength=o["n"])[: o["n"]]
                                  for k in range(self.dim)], axis=1)
                with np.errstate(invalid="ignore", divide="ignore"):
                    means = means / cnt[:, None]
                row += means.reshape(-1).tolist()
            elif pr.kind == "front":
                col = self.column(pr.axis)
                sel = fluid
                if pr.options.get("below") is not None:
                    sel = fluid & (a["pos"][:, -1] < pr.options["below"])
                row = [t, float(a["pos"][sel, col].max()) if sel.any() else float("nan")]
            else:  # surface
                width = pr.options.get("width") or 2.0 * self.stepper.p.dp
                sel = fluid & (np.abs(a["pos"][:, 0] - pts[0, 0]) < 0.5 * width)
                row = [t, float(a["pos"][sel, -1].max()) if sel.any() else float("nan")]
            self.series[pr.name]["rows"].append(row)
        if self.wall_names:
            f = self.stepper.wall_forces()[: len(self.wall_names)]
            self.series["wall_forces"]["rows"].append([t] + f.reshape(-1).tolist())

    def arrays(self):
        """{name: {column: np.ndarray}}."""
        out = {}
        for name, s in self.series.items():
            rows = np.array(s["rows"], dtype=float).reshape(-1, len(s["columns"]))
            out[name] = {c: rows[:, i] for i, c in enumerate(s["columns"])}
        return out

    def write(self, directory):
        os.makedirs(directory, exist_ok=True)
        for name, s in self.series.items():
            path = os.path.join(directory, f"{name}.csv")
            tmp = atomic_path(path)
            with open(tmp, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(s["columns"])
                w.writerows(s["rows"])
            os.replace(tmp, path)
