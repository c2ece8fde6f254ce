"""What grains cost: a 2D periodic channel with a fixed number of fluid particles and 0,
100 or 2000 free, neutrally buoyant disks (5 dp across), stepped in interleaved rounds
(config A, B, C, A, B, C, ...: the 2-core VMs drift by up to 2x over minutes, so
back-to-back blocks are compared, not runs minutes apart).

Reports the time per step, particle-steps per second, and the body pass (force sums,
Newton-Euler, particle placement) per step, by thread count:

    python benchmarks/grains.py [--fluid 100000] [--grains 0 100 2000] [--threads 1 2]
        [--grain-pressure fluid_pairs solid_pairs] [--repo /path/to/other/checkout]

--grain-pressure times each grain scene with each model (solid_pairs: the grains' solids
also visit the solids in reach, sphdem/fluid/interaction.py).

--repo times another checkout's package on the same scenes: run it alternately with this
checkout and with the other, several times, to compare two revisions (benchmarks/README).
"""
import argparse
import math
import os
import sys
import time

if "--repo" in sys.argv:        # before sphdem is imported: the checkout to time
    sys.path.insert(0, os.path.abspath(sys.argv[sys.argv.index("--repo") + 1]))

import numba
import numpy as np

from sphdem import Box, Fluid, Plane, Scene
from sphdem.bodies import shapes
from sphdem.build import build
from sphdem.stepper import Stepper

DP = 1e-3
RADIUS = 2.5 * DP       # 5 dp across: the smallest grain sphdem accepts is 4 dp
PITCH = 7 * DP          # grain lattice spacing: 2 dp gaps at the start


def channel(n_fluid, n_grains, grain_pressure="fluid_pairs"):
    """Periodic channel of height 100 dp whose length keeps ~n_fluid fluid particles
    once the grains have displaced their share."""
    height = 100 * DP
    # a grain displaces its lattice points, slightly more than its area
    displaced = math.pi * RADIUS ** 2 * 1.07
    length = round((n_fluid * DP * DP + n_grains * displaced) / height / DP) * DP
    s = Scene(dim=2, dp=DP, gravity=(0, 0, 0), body_force=(0.5, 0, 0),
              fluid=Fluid(rho0=1000.0, nu=1e-4))
    s.set_periodic("x", 0.0, length)
    s.add_fluid(Box((0, 0, 0), (length, 0, height)))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (length, 0, 0)), name="bottom")
    s.add_wall(Plane((0, 0, height), (0, 0, -1), (0, 0, height), (length, 0, height)),
               name="top")
    rows = int((height - 2 * PITCH) // PITCH)
    cols = int(length // PITCH)
    sites = [(0.5 * PITCH + i * PITCH, 0, 1.5 * PITCH + j * PITCH)
             for i in range(cols) for j in range(rows)]
    if n_grains > len(sites):
        raise SystemExit(f"{n_grains} grains do not fit in the channel ({len(sites)} sites)")
    rng = np.random.default_rng(0)
    for k in rng.choice(len(sites), n_grains, replace=False):
        s.add_grain(shapes.Disk(RADIUS), density=1000.0, position=sites[k])
    s.velocity_scale = 0.05
    s.grain_pressure = grain_pressure
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fluid", type=int, default=100000)
    ap.add_argument("--grains", type=int, nargs="+", default=[0, 100, 2000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=10, help="steps per block")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--grain-pressure", nargs="+", default=["fluid_pairs"])
    ap.add_argument("--repo", default=None, help="checkout whose sphdem is timed")
    args = ap.parse_args()
    import sphdem
    print(f"sphdem from {os.path.dirname(os.path.dirname(sphdem.__file__))}")
    steppers = {}
    for n in args.grains:
        for model in (args.grain_pressure if n else ["fluid_pairs"]):
            params, state, info = build(channel(args.fluid, n, model))
            steppers[n, model] = (Stepper(params, state), info)
            print(f"{n:5d} grains ({model}): {info['n_fluid']} fluid, "
                  f"{info['n_grain_particles']} grain particles, {info['n_particles']} in all",
                  flush=True)
    print("| threads | grains | grain_pressure | fluid | particles | s/step (min of rounds) "
          "| vs 0 grains "
          "| body pass ms/step | neighbours / interaction / integration ms/step "
          "| M particle-steps/s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for threads in args.threads:
        numba.set_num_threads(threads)
        for st, _ in steppers.values():
            for _ in range(3):      # JIT / cache load and first sort out of the clock
                st.step()
        best = {n: math.inf for n in steppers}
        body = {n: math.inf for n in steppers}
        parts = {n: None for n in steppers}
        for _ in range(args.rounds):
            for n, (st, _) in steppers.items():
                before = dict(st.timings)
                t0 = time.perf_counter()
                for _ in range(args.steps):
                    st.step()
                per = (time.perf_counter() - t0) / args.steps
                if per < best[n]:
                    best[n] = per
                    spent = {k: (v - before.get(k, 0.0)) / args.steps
                             for k, v in st.timings.items()}
                    body[n] = spent.get("bodies", 0.0)
                    parts[n] = " / ".join(f"{1e3 * spent[k]:.1f}" for k in
                                          ("neighbours", "interaction", "integration"))
        base = best.get((0, "fluid_pairs"), None)
        for n, (st, info) in steppers.items():
            rel = f"{best[n] / base:.3f}" if base else "-"
            print(f"| {threads} | {n[0]} | {n[1]} | {info['n_fluid']} | {info['n_particles']} | "
                  f"{best[n]:.4f} | {rel} | {1e3 * body[n]:.2f} | {parts[n]} | "
                  f"{info['n_particles'] / best[n] / 1e6:.2f} |", flush=True)


if __name__ == "__main__":
    main()
