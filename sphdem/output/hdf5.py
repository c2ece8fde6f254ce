"""HDF5 output (h5py): one file per frame under frames/, and checkpoint.h5, the complete
state from which `--restart` continues bit for bit (the arrays in their current cell
order, time, step, the body table, the stepper's carried arrays (the pair pass's chunk
weights), and the run's own bookkeeping as JSON).

A frame is for reading: its rows are in particle-id order (row i is the same particle in
every frame, whatever the cell sort did), each physical dataset carries its SI unit in
`units`, and the file carries time, step, dim, axes ("x,z" in 2D: the columns of the
(N, 2) arrays; "x,y,z" in 3D), dp, h, c0 and `units`, the units of those scalars (JSON).
2D frames also hold pos3 and vel3, (x, 0, z), the 3D vectors ParaView needs (the XDMF
index, xdmf.py, points at them)."""
import json
import os

import h5py
import numpy as np

from . import atomic_path

FORMAT = "sphdem-checkpoint-1"
# SI units of the frame datasets ("" for counts and labels) and of the file's scalars
UNITS = {"pos": "m", "pos3": "m", "vel": "m/s", "vel3": "m/s", "rho": "kg/m^3",
         "pressure": "Pa", "kind": "", "id": "", "wall_id": ""}
ATTR_UNITS = {"time": "s", "dp": "m", "h": "m", "c0": "m/s", "rho0": "kg/m^3"}


def axis_names(dim):
    """The axes of the columns of (N, dim) arrays: a 2D scene lives in the x-z plane."""
    return ("x", "z") if dim == 2 else ("x", "y", "z")


def write_frame(path, time, step, arrays, attrs):
    """Write one frame: `arrays` (any row order, with the particle ids in arrays['id'])
    sorted by id; attrs must hold dim (and, by convention, dp, h, c0). Returns the layout
    {dataset: (shape, numpy dtype string)}, which is the same for every frame of a run."""
    from .vtk import to_xyz
    dim = int(attrs["dim"])
    order = np.argsort(arrays["id"], kind="stable")   # once per frame, for every array
    data = {name: np.ascontiguousarray(a[order]) for name, a in arrays.items()}
    if dim == 2:
        for name in ("pos", "vel"):
            if name in data:
                data[f"{name}3"] = to_xyz(data[name], 2)
    tmp = atomic_path(path)
    layout = {}
    with h5py.File(tmp, "w") as f:
        f.attrs["time"] = time
        f.attrs["step"] = step
        for k, v in attrs.items():
            f.attrs[k] = v
        f.attrs["axes"] = ",".join(axis_names(dim))
        f.attrs["order"] = "particle id"
        f.attrs["units"] = json.dumps({k: u for k, u in ATTR_UNITS.items() if k in f.attrs})
        for name, a in data.items():
            d = f.create_dataset(name, data=a, compression="gzip", compression_opts=1)
            if name in UNITS:
                d.attrs["units"] = UNITS[name]
            layout[name] = (a.shape, a.dtype.str)
    os.replace(tmp, path)
    return layout


def write_checkpoint(path, state, bookkeeping, carried=None):
    """carried: the stepper's own arrays a bit-for-bit continuation needs (Stepper.carried)."""
    tmp = atomic_path(path)
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["time"] = state.time
        f.attrs["step"] = state.step
        f.attrs["bookkeeping"] = json.dumps(bookkeeping)
        g = f.create_group("arrays")
        for name, a in state.arrays.items():
            g.create_dataset(name, data=a)
        if state.bodies:
            g = f.create_group("bodies")
            for name, a in state.bodies.items():
                g.create_dataset(name, data=a)
        if carried:
            g = f.create_group("stepper")
            for name, a in carried.items():
                g.create_dataset(name, data=a)
    os.replace(tmp, path)


def read_checkpoint(path):
    """Returns (arrays dict, time, step, bookkeeping dict, body table dict, the stepper's
    carried arrays: empty for a checkpoint written before they were kept)."""
    if not os.path.exists(path):
        raise FileNotFoundError(f"no checkpoint at {path}: restart needs the DIR of an earlier "
                                f"run that wrote at least one frame")
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"{path} is not an sphdem checkpoint ({FORMAT})")
        arrays = {k: np.array(v) for k, v in f["arrays"].items()}
        bodies = {k: np.array(v) for k, v in f["bodies"].items()} if "bodies" in f else {}
        _widen_contact_history(bodies)
        carried = {k: np.array(v) for k, v in f["stepper"].items()} if "stepper" in f else {}
        return (arrays, float(f.attrs["time"]), int(f.attrs["step"]),
                json.loads(f.attrs["bookkeeping"]), bodies, carried)


def _widen_contact_history(bodies):
    """Checkpoints written before the rolling spring held 3 history columns per contact
    (the tangential spring); the contact kernels read 6 (contact.HISTORY): pad with a
    rolling spring at rest, so such a run continues."""
    from ..bodies.contact import HISTORY
    for key in ("pair_xi", "wall_xi"):
        xi = bodies.get(key)
        if xi is not None and xi.shape[-1] < HISTORY:
            pad = [(0, 0)] * (xi.ndim - 1) + [(0, HISTORY - xi.shape[-1])]
            bodies[key] = np.pad(xi, pad)
