"""Grain output: per-grain time series in grains.h5 (appended at every probe sample, so
memory does not grow with the run, and trimmed back to the checkpoint on restart), the
grains.csv summary (one row per grain, rewritten with every frame), and the grains'
surfaces as one moving mesh per frame (grains_NNNNN.vtp, listed in grains.pvd), which
ParaView opens with the fluid.

All vectors are lab-frame 3-vectors (x, y, z), also in 2D (y = 0; the rotation is about y).
In 2D, mass, force and torque are per unit depth (kg/m, N/m, N m/m)."""
import csv
import os

import h5py
import numpy as np

from . import atomic_path

# (field, components, SI unit in 3D)
FIELDS = (("centre", 3, "m"), ("quat", 4, ""), ("vel", 3, "m/s"), ("omega", 3, "rad/s"),
          ("force", 3, "N"), ("torque", 3, "N m"))
# with contacts (bodies/contact.py): their force and torque, how many contacts a grain
# has and the sum of their normal forces
CONTACT_FIELDS = (("contact_force", 3, "N"), ("contact_torque", 3, "N m"),
                  ("contact_count", 1, ""), ("contact_normal_force", 1, "N"))


def fields_of(bodies):
    return FIELDS + (CONTACT_FIELDS if "contact_force" in bodies else ())


class GrainRecorder:
    """Samples the grains' rows of the body table (`rows`) into grains.h5 at `path` (or
    into memory when path is None)."""

    def __init__(self, stepper, rows, names, path=None, dim=3):
        self.stepper = stepper
        self.rows = np.asarray(rows, dtype=np.int64)
        self.names = list(names)
        self.path = path
        self.dim = dim
        self.fields = fields_of(stepper.state.bodies)
        self.memory = {"time": []} | {f: [] for f, _, _ in self.fields}

    def sample(self):
        st = self.stepper.state
        b = st.bodies
        values = {f: b[f][self.rows].astype(float).reshape(len(self.rows), k)
                  for f, k, _ in self.fields}
        if self.path is None:
            self.memory["time"].append(st.time)
            for f in values:
                self.memory[f].append(values[f])
            return
        new = not os.path.exists(self.path)
        with h5py.File(self.path, "a") as h:
            if new:
                h.attrs["names"] = np.array(self.names, dtype=h5py.string_dtype())
                h.attrs["dim"] = self.dim
                h.attrs["note"] = ("lab-frame 3-vectors; quat = (w, x, y, z) body -> lab; force "
                                   "and torque (about the centre of mass) are the fluid's, at "
                                   "the last stage of the step; contact_* those of the "
                                   "contacts at the end of the step" +
                                   ("; 2D: per unit depth" if self.dim == 2 else ""))
                h.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8")
                h["time"].attrs["units"] = "s"
            n = h["time"].shape[0]
            self._add_missing(h, n)
            h["time"].resize((n + 1,))
            h["time"][n] = st.time
            for f, _, _ in self.fields:
                h[f].resize(n + 1, axis=0)
                h[f][n] = values[f]

    def _add_missing(self, h, n):
        """Datasets for fields the file lacks (a new file, or one written before contacts
        existed, continued by a restart): NaN for the n samples it already holds."""
        for f, k, unit in self.fields:
            if f in h:
                continue
            d = h.create_dataset(f, shape=(n, len(self.rows), k),
                                 maxshape=(None, len(self.rows), k), dtype="f8",
                                 chunks=(64, len(self.rows), k), fillvalue=np.nan)
            d.attrs["units"] = unit + ("/m" if self.dim == 2 and unit.startswith("N") else "")

    def truncate(self, t_max):
        """Drop samples after t_max (a restart continues from its checkpoint)."""
        if self.path is None or not os.path.exists(self.path):
            return
        with h5py.File(self.path, "a") as h:
            keep = int(np.count_nonzero(h["time"][:] <= t_max * (1 + 1e-12)))
            h["time"].resize((keep,))
            self._add_missing(h, keep)
            for f, _, _ in self.fields:
                h[f].resize(keep, axis=0)

    def series(self):
        """{'time': (n,), field: (n, grains, k)} of everything sampled so far."""
        if self.path is None:
            return {f: np.array(v) for f, v in self.memory.items()}
        if not os.path.exists(self.path):
            return {}
        with h5py.File(self.path, "r") as h:
            return {k: h[k][:] for k in ("time",) + tuple(f for f, _, _ in self.fields)}

    def by_name(self):
        """{grain name: {'time': (n,), field: (n, k)}}."""
        s = self.series()
        if not s:
            return {}
        return {name: {"time": s["time"]} | {f: s[f][:, i] for f, _, _ in self.fields}
                for i, name in enumerate(self.names)}

    def final_state(self):
        """{grain name: {mass, volume, field: list}} from the body table now."""
        b = self.stepper.state.bodies
        out = {}
        for i, name in enumerate(self.names):
            r = self.rows[i]
            out[name] = {"mass": float(b["mass"][r]), "volume": float(b["volume"][r])}
            out[name] |= {f: np.atleast_1d(b[f][r]).astype(float).tolist()
                          for f, _, _ in self.fields}
        return out

    def write_csv(self, path, described):
        """grains.csv: name, shape, motion, mass, volume and the final state."""
        tmp = atomic_path(path)
        state = self.final_state()
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            head = ["name", "shape", "motion", "mass", "volume"]
            for field, k, _ in self.fields:
                head += ([field] if k == 1 else
                         [f"{field}_{c}" for c in (("w", "x", "y", "z") if k == 4 else ("x", "y", "z"))])
            w.writerow(head)
            for name in self.names:
                s = state[name]
                row = [name, *described[name], s["mass"], s["volume"]]
                for field, _, _ in self.fields:
                    row += s[field]
                w.writerow(row)
        os.replace(tmp, path)


class GrainSurfaces:
    """The grains' surface meshes (shape.surface_mesh(), moved to the centre of mass),
    placed by the body table at each frame as one PolyData."""

    def __init__(self, shapes, coms, rows, dim):
        self.rows = np.asarray(rows, dtype=np.int64)
        self.local, self.faces, self.owner = [], [], []
        offset = 0
        for i, (shape, com) in enumerate(zip(shapes, coms)):
            pts, faces = shape.surface_mesh()
            com3 = np.zeros(3)
            com3[[0, 2] if dim == 2 else [0, 1, 2]] = com
            self.local.append(np.asarray(pts, float) - com3)
            faces = np.asarray(faces, dtype=np.int64).copy()
            k, n_cells = 0, 0
            while k < faces.size:          # shift the point indices of each cell
                n = faces[k]
                faces[k + 1:k + 1 + n] += offset
                k += n + 1
                n_cells += 1
            self.faces.append(faces)
            self.owner.append(np.full(n_cells, i, dtype=np.int32))
            offset += len(pts)
        self.faces = np.concatenate(self.faces)
        self.owner = np.concatenate(self.owner)
        self.names_per_point = np.concatenate([np.full(len(p), i, np.int32)
                                               for i, p in enumerate(self.local)])

    def write(self, path, bodies):
        import pyvista as pv
        from ..bodies.rigid import rotations
        rot = np.zeros((len(self.rows), 3, 3))
        rotations(bodies["quat"][self.rows], rot)
        pts, vel = [], []
        for i, r in enumerate(self.rows):
            lab = self.local[i] @ rot[i].T
            pts.append(bodies["centre"][r] + lab)
            vel.append(bodies["vel"][r] + np.cross(bodies["omega"][r], lab))
        mesh = pv.PolyData(np.concatenate(pts), self.faces)
        mesh.cell_data["grain"] = self.owner
        mesh.point_data["grain"] = self.names_per_point
        mesh.point_data["velocity"] = np.concatenate(vel)
        tmp = atomic_path(path)
        mesh.save(tmp, binary=True)
        os.replace(tmp, path)
