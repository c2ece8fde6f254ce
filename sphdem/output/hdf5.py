"""HDF5 output (h5py): one file per frame under frames/, and checkpoint.h5, the complete
state from which `--restart` continues bit for bit (the arrays in their current cell
order, time, step, and the run's own bookkeeping as JSON)."""
import json
import os

import h5py
import numpy as np

from . import atomic_path

FORMAT = "sphdem-checkpoint-1"


def write_frame(path, time, step, arrays, attrs=None):
    tmp = atomic_path(path)
    with h5py.File(tmp, "w") as f:
        f.attrs["time"] = time
        f.attrs["step"] = step
        for k, v in (attrs or {}).items():
            f.attrs[k] = v
        for name, a in arrays.items():
            f.create_dataset(name, data=a, compression="gzip", compression_opts=1)
    os.replace(tmp, path)


def write_checkpoint(path, state, bookkeeping):
    tmp = atomic_path(path)
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["time"] = state.time
        f.attrs["step"] = state.step
        f.attrs["bookkeeping"] = json.dumps(bookkeeping)
        g = f.create_group("arrays")
        for name, a in state.arrays.items():
            g.create_dataset(name, data=a)
    os.replace(tmp, path)


def read_checkpoint(path):
    """Returns (arrays dict, time, step, bookkeeping dict)."""
    if not os.path.exists(path):
        raise FileNotFoundError(f"no checkpoint at {path}: restart needs the DIR of an earlier "
                                f"run that wrote at least one frame")
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"{path} is not an sphdem checkpoint ({FORMAT})")
        arrays = {k: np.array(v) for k, v in f["arrays"].items()}
        return arrays, float(f.attrs["time"]), int(f.attrs["step"]), json.loads(f.attrs["bookkeeping"])
