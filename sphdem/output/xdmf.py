"""XDMF index of the HDF5 frames: `frames.xdmf` in the output folder, a temporal collection
with one Polyvertex grid per frame whose data items point into the frame files, so
ParaView (its Xdmf reader) opens the HDF5 series directly. It owns only the index; the
frames' contents are hdf5.py's. Geometry is always 3D: 2D frames are indexed through
their pos3 / vel3 datasets, (x, 0, z), as in the VTK output."""
import os
import xml.etree.ElementTree as ET

from . import atomic_path

# frame dataset -> the name ParaView shows (the same names as the .vtp files)
DISPLAY = {"vel": "velocity", "vel3": "velocity", "rho": "density"}
# numpy dtype kind and size -> XDMF NumberType and Precision
NUMBER_TYPES = {"f": "Float", "i": "Int", "u": "UInt"}


def _number_type(dtype_str):
    kind, size = dtype_str[1], int(dtype_str[2:])
    if size == 1:  # XDMF names one-byte integers Char / UChar
        return ("Char" if kind == "i" else "UChar"), 1
    return NUMBER_TYPES[kind], size


def _data_item(parent, h5_file, name, shape, dtype_str):
    number, precision = _number_type(dtype_str)
    item = ET.SubElement(parent, "DataItem", Format="HDF", NumberType=number,
                         Precision=str(precision),
                         Dimensions=" ".join(str(int(d)) for d in shape))
    item.text = f"{h5_file}:/{name}"
    return item


def geometry_dataset(layout):
    """The (N, 3) positions: pos3 in 2D (pos is (N, 2) there), pos in 3D."""
    return "pos3" if "pos3" in layout else "pos"


def write_xdmf(path, entries, layout):
    """entries: list of (time, frame file relative to the folder of `path`); layout:
    {dataset: (shape, dtype string)} as hdf5.write_frame returns it (the particle count
    is fixed during a run, so every frame has this layout)."""
    geometry = geometry_dataset(layout)
    n = int(layout[geometry][0][0])
    root = ET.Element("Xdmf", Version="2.0")
    domain = ET.SubElement(root, "Domain")
    series = ET.SubElement(domain, "Grid", Name="frames", GridType="Collection",
                           CollectionType="Temporal")
    for i, (t, name) in enumerate(entries):
        grid = ET.SubElement(series, "Grid", Name=f"frame_{i:05d}", GridType="Uniform")
        ET.SubElement(grid, "Time", Value=repr(float(t)))
        # one vertex per particle, in row order: no connectivity array needed
        ET.SubElement(grid, "Topology", TopologyType="Polyvertex", NumberOfElements=str(n),
                      NodesPerElement="1")
        geo = ET.SubElement(grid, "Geometry", GeometryType="XYZ")
        _data_item(geo, name, geometry, *layout[geometry])
        for ds, (shape, dtype_str) in layout.items():
            if ds in ("pos", "pos3"):
                continue
            if len(shape) == 1:
                kind = "Scalar"
            elif shape[1] == 3:
                kind = "Vector"
            else:
                continue  # (N, 2) in 2D: not a ParaView vector; its (N, 3) twin is listed
            attr = ET.SubElement(grid, "Attribute", Name=DISPLAY.get(ds, ds),
                                 AttributeType=kind, Center="Node")
            _data_item(attr, name, ds, shape, dtype_str)
    ET.indent(root)
    tmp = atomic_path(path)
    with open(tmp, "wb") as f:
        f.write(b'<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n')
        ET.ElementTree(root).write(f, encoding="utf-8", xml_declaration=False)
        f.write(b"\n")
    os.replace(tmp, path)


def entries_from_frames(directory, count):
    """(time, 'frames/frame_NNNNN.h5') of the first `count` frames in `directory` that
    exist and hold 3D positions: the index of a checkpoint written before frames.xdmf
    was (their bookkeeping has no entries)."""
    import h5py
    entries = []
    for i in range(count):
        name = os.path.join("frames", f"frame_{i:05d}.h5")
        try:
            with h5py.File(os.path.join(directory, name), "r") as f:
                if f["pos"].shape[1] == 3 or "pos3" in f:
                    entries.append((float(f.attrs["time"]), name))
        except (OSError, KeyError):
            continue
    return entries
