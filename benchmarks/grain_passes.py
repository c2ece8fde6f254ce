"""Where a grain-laden step goes: the channel of benchmarks/grains.py with G grains, each
pass of a step timed on its own (best of repeats, one process, ms):

    python benchmarks/grain_passes.py [--grains 0 2000] [--threads 1] [--repeats 5]

Prints per scene the whole step, the sort (with the active-solid search), one rates()
evaluation, and inside it the mDBC fit and the pair pass, with the active solid count.
"""
import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numba  # noqa: E402

from grains import channel  # noqa: E402
from sphdem.build import build  # noqa: E402
from sphdem.stepper import Stepper  # noqa: E402


def best(f, repeats):
    m = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        m = min(m, time.perf_counter() - t0)
    return 1e3 * m


def passes(st, repeats):
    a, g, p, b = st.state.arrays, st.grid, st.p, st.state.bodies

    def mdbc():
        st._mdbc(a["pos"], a["vel"], a["vel_visc"], a["mdbc_fit"], st.mdbc_rate,
                 st.state.time, st.n_fluid, a["rho"], a["mass"], a["normal"], a["noslip"],
                 a["wall_id"], st._surface_table, b["centre"], b["omega"], st.active_mdbc,
                 st._chunks(st.n_active_mdbc), st.fluid_start, g.stencil, g.lo, g.hi,
                 g.periodic, p.h, p.rho0)

    def pair():
        st._pair(a["pos"], a["vel"], a["vel_visc"], a["rho"], st.inv_rho, st.press, a["mass"],
                 a["kind"], st.n_fluid, st.active, st._item_chunks(), st.fluid_start,
                 st.solid_start, g.stencil, st._pair_params, st.acc, st.drho, st.gradc,
                 st.divr, a["wall_id"], st.arm, st.body_buf, st.work, st.chunk_max)

    out = {"step": best(st.step, repeats), "sort": best(st.sort, repeats),
           "rates": best(lambda: st.rates(st.state.time), repeats),
           "mdbc fit": best(mdbc, repeats), "pair pass": best(pair, repeats)}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fluid", type=int, default=100000)
    ap.add_argument("--grains", type=int, nargs="+", default=[0, 2000])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    print("| grains | active solids | step | sort | rates | mDBC fit | pair pass |")
    print("|---|---|---|---|---|---|---|")
    for n in args.grains:
        params, state, _ = build(channel(args.fluid, n))
        st = Stepper(params, state)
        for _ in range(3):              # compilation and first sort out of the clock
            st.step()
        t = passes(st, args.repeats)
        print(f"| {n} | {st.n_active} | " + " | ".join(f"{v:.1f}" for v in t.values()) + " |",
              flush=True)


if __name__ == "__main__":
    main()
