"""ParaView output: one .vtp (VTK XML PolyData) per frame and particle set, and a .pvd
collection per set that lists the frames with their times. 2D scenes are written in the
x-z plane (y = 0)."""
import os
from xml.sax.saxutils import quoteattr

import numpy as np

from . import atomic_path


def to_xyz(a, dim):
    """(N, dim) -> (N, 3) with 2D columns (x, z) placed at x and z."""
    if dim == 3:
        return np.ascontiguousarray(a, dtype=np.float64)
    out = np.zeros((a.shape[0], 3))
    out[:, 0] = a[:, 0]
    out[:, 2] = a[:, 1]
    return out


def write_vtp(path, points, fields):
    import pyvista as pv
    cloud = pv.PolyData(points)
    for name, values in fields.items():
        cloud.point_data[name] = values
    tmp = atomic_path(path)
    cloud.save(tmp, binary=True)
    os.replace(tmp, path)


def write_pvd(path, entries):
    """entries: list of (time, relative file name)."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for t, name in entries:
        lines.append(f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(name)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    tmp = atomic_path(path)
    with open(tmp, "w") as f:
        f.write("\n".join(lines))
    os.replace(tmp, path)
