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
    t = st.state.time
    return {"step": best(st.step, repeats), "sort": best(st.sort, repeats),
            "rates": best(lambda: st.rates(t), repeats),
            "mdbc fit": best(lambda: st.mdbc_fit(t), repeats),
            "pair pass": best(st.pair_pass, repeats)}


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
