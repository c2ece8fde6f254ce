"""What a run writes: VTK frames for ParaView, HDF5 frames (with frames.xdmf, their index
for ParaView) and checkpoints, probe time series and the summary. Writers observe the state; they never change it. Every file is
written to a temporary name and renamed into place, so an interrupted run leaves every
earlier file whole."""
import json
import os


def atomic_path(path):
    """Temporary sibling of `path` that keeps its extension (VTK writers check it)."""
    head, tail = os.path.split(path)
    return os.path.join(head, f".part-{os.getpid()}-{tail}")


def write_json(path, data):
    tmp = atomic_path(path)
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2, default=_jsonable)
        f.write("\n")
    os.replace(tmp, path)


def _jsonable(x):
    import numpy as np
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return str(x)
