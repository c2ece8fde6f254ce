"""Time per step of one case in one checkout of sphdem, optionally from a checkpoint (a
late state of a run), so that two revisions can be compared interleaved on the same
states: run it alternately with each checkout's path, several rounds.

    python benchmarks/step_time.py --repo /path/to/checkout --case dambreak_dualsphysics_2d \
        [--checkpoint runs/x/checkpoint.h5] [--threads 2] [--steps 40] [--blocks 5]

(issue 6: the DualSPHysics case, early and from its t = 1 s checkpoint, this checkout
against the one before issue 6; benchmarks/README.md.) Prints the median and minimum
ms per step and the wall seconds per simulated second at the current step size. The case
file is read from this checkout's cases/, the package from --repo.
"""
import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repo", default=HERE)
    ap.add_argument("--case", default="dambreak_dualsphysics_2d")
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--blocks", type=int, default=5)
    args = ap.parse_args()
    sys.path.insert(0, args.repo)
    import numba
    import numpy as np
    from sphdem.build import build
    from sphdem.case import apply_overrides, load_case
    from sphdem.output.hdf5 import read_checkpoint
    from sphdem.stepper import Stepper
    module = load_case(os.path.join(HERE, "cases", f"{args.case}.py"))
    params, state, _ = build(module.build(apply_overrides(module.PARAMS, {})))
    numba.set_num_threads(args.threads)
    if args.checkpoint:
        got = read_checkpoint(args.checkpoint)   # older checkouts return no body table
        arrays, t, step = got[:3]
        state.arrays = {k: np.ascontiguousarray(v.astype(state.arrays[k].dtype))
                        for k, v in arrays.items() if k in state.arrays}
        if len(got) > 4 and got[4]:
            state.bodies = got[4]
        state.time, state.step = t, step
    stepper = Stepper(params, state)
    for _ in range(3):
        stepper.step()
    times = []
    for _ in range(args.blocks):
        t0 = time.perf_counter()
        for _ in range(args.steps):
            stepper.step()
        times.append((time.perf_counter() - t0) / args.steps)
    times.sort()
    med = times[len(times) // 2]
    print(f"{args.repo} {'checkpoint' if args.checkpoint else 'start'}: median "
          f"{med * 1e3:.2f} ms/step, min {times[0] * 1e3:.2f} -> "
          f"{med / stepper.last_dt:.0f} s per simulated second")


if __name__ == "__main__":
    main()
