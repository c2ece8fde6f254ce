"""Makes the example meshes of geometry/ with trimesh (run: python geometry/make_meshes.py).

* block.stl      a 0.1 x 0.1 x 0.2 m block: a fluid column for the 3D dam break by mesh
* obstacle.stl   a cylinder of radius 0.03 m, height 0.1 m: a solid wall obstacle
"""
import os

import trimesh

HERE = os.path.dirname(os.path.abspath(__file__))


def block():
    m = trimesh.creation.box(extents=(0.1, 0.1, 0.2))
    m.apply_translation((0.05, 0.05, 0.1))
    return m


def obstacle():
    m = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=64)
    m.apply_translation((0.25, 0.05, 0.05))
    return m


if __name__ == "__main__":
    for name, make in (("block", block), ("obstacle", obstacle)):
        path = os.path.join(HERE, f"{name}.stl")
        make().export(path)
        print("wrote", path)
