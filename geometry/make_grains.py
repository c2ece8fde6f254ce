"""Makes the example grain shapes of geometry/ (run: python geometry/make_grains.py).

* boulder_1.stl, boulder_2.stl  random convex boulders, seeds 1 and 2, largest extent 1.0
* boulder_3_flat.stl           seed 3, flattened to half height along z (flatness (1, 1, 0.5))
* star_2d.csv                  a concave five-pointed star (2D grain outline), x,z vertices,
                               outer radius 0.5, inner radius 0.2

All are unit-sized in their body frame (centre of mass at the origin for the boulders);
scale them in the case: MeshGrain("geometry/boulder_1.stl", scale=0.01),
Polygon.from_csv("geometry/star_2d.csv", scale=0.01).
"""
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))   # the checkout's sphdem, installed or not
from sphdem.bodies.shapes import boulder  # noqa: E402


def star(n=5, outer=0.5, inner=0.2):
    t = np.pi / 2 + np.pi * np.arange(2 * n) / n       # a tip on +z, counter-clockwise
    r = np.where(np.arange(2 * n) % 2 == 0, outer, inner)
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


if __name__ == "__main__":
    for name, seed, flat in (("boulder_1", 1, (1, 1, 1)), ("boulder_2", 2, (1, 1, 1)),
                             ("boulder_3_flat", 3, (1, 1, 0.5))):
        path = os.path.join(HERE, f"{name}.stl")
        boulder(1.0, seed, flatness=flat).mesh.export(path)
        print("wrote", path)
    path = os.path.join(HERE, "star_2d.csv")
    np.savetxt(path, np.round(star(), 12) + 0.0, delimiter=",", header="x,z", comments="",
               fmt="%.12g")
    print("wrote", path)
