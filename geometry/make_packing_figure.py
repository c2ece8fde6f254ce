"""Packs a 2D channel section with log-normal grains and draws it (run: python
geometry/make_packing_figure.py).

* packing_channel_2d.png  Box (0, 0, 0)-(4, 0, 1) m (the x-z plane), grains log-normal by
                          number (median 0.08 m, sigma of ln d 0.5, truncated to
                          [0.03, 0.3] m), area fraction 0.4, gap 0, seed 1: disks to scale,
                          coloured by diameter

Prints the fraction reached and the number of grains.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))   # the checkout's sphdem, installed or not
from sphdem.bodies.packing import LogNormal, pack  # noqa: E402
from sphdem.geometry import Box  # noqa: E402


def main(path=os.path.join(HERE, "packing_channel_2d.png")):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    region = Box((0.0, 0.0, 0.0), (4.0, 0.0, 1.0))
    sizes = LogNormal(median=0.08, sigma=0.5, d_min=0.03, d_max=0.3)
    p = pack(region, sizes, fraction=0.4, dim=2, seed=1)

    fig, ax = plt.subplots(figsize=(10, 3.1), dpi=110)
    disks = PatchCollection([Circle((x, z), r) for (x, _, z), r in zip(p.centres, p.radii)],
                            cmap="viridis", edgecolor="k", linewidth=0.3)
    disks.set_array(p.diameters())
    ax.add_collection(disks)
    ax.add_patch(Rectangle((0, 0), 4, 1, fill=False, edgecolor="0.3", linewidth=1.0))
    ax.set_xlim(-0.05, 4.05)
    ax.set_ylim(-0.05, 1.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"LogNormal(median 0.08 m, sigma 0.5, [0.03, 0.3] m), seed {p.seed}: "
                 f"area fraction {p.fraction:.4f} (target {p.target}), N = {len(p)} grains",
                 fontsize=9)
    fig.colorbar(disks, ax=ax, label="diameter [m]", fraction=0.03, pad=0.01)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    print(f"wrote {path}")
    print(f"fraction reached {p.fraction:.6f} (target {p.target}) with {len(p)} grains, "
          f"d from {p.diameters().min():.4f} to {p.diameters().max():.4f} m")
    return p


if __name__ == "__main__":
    main()
