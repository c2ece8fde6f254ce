"""Throughput: particle-steps per second (particles x steps / wall seconds, JIT warm-up
excluded) of the full symplectic step (neighbour sort, two rate evaluations with
continuity + momentum + density diffusion (+ mDBC), integration, shifting), by case and
thread count, with the split of time between neighbour search, interaction and
integration. Medians of --repeats timed blocks (the machines are noisy).

    python benchmarks/throughput.py                      # 2D and 3D dam break, ~100k particles
    python benchmarks/throughput.py --cases tank_2d --threads 2 --set wall=dbc   # vs mdbc
"""
import argparse
import json
import os
import statistics
import sys
import time

import numba

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sphdem.build import build  # noqa: E402
from sphdem.case import apply_overrides, load_case  # noqa: E402
from sphdem.stepper import Stepper  # noqa: E402

CASES = {
    # about 100k particles each
    "dambreak_2d": ("dambreak_2d", {"n_width": 215}),
    "dambreak_3d": ("dambreak_2d", {"dim": 3, "n_width": 25, "width_3d": 1.0}),
    # still tank for the mDBC / DBC cost ratio (--set wall=dbc)
    "tank_2d": ("hydrostatic_2d", {"n_depth": 300}),
}
DEFAULT_CASES = ("dambreak_2d", "dambreak_3d")


def measure(case_key, threads, steps, repeats, extra_sets):
    name, sets = CASES[case_key]
    module = load_case(os.path.join(ROOT, "cases", f"{name}.py"))
    params = apply_overrides(module.PARAMS, dict(sets, **extra_sets))
    scene = module.build(params)
    step_params, state, info = build(scene)
    stepper = Stepper(step_params, state)
    numba.set_num_threads(threads)
    for _ in range(3):          # JIT compilation / cache load and first sort
        stepper.step()
    rates, splits = [], []
    for _ in range(repeats):
        stepper.timings = {k: 0.0 for k in stepper.timings}
        t0 = time.perf_counter()
        for _ in range(steps):
            stepper.step()
        el = time.perf_counter() - t0
        rates.append(state.n * steps / el)
        splits.append({k: v / el for k, v in stepper.timings.items()})
    med = statistics.median(rates)
    split = {k: statistics.median(s[k] for s in splits) for k in splits[0]}
    return {"case": case_key, "threads": threads, "n_particles": state.n,
            "n_fluid": info["n_fluid"], "particle_steps_per_second": med,
            "min": min(rates), "max": max(rates), "repeats": repeats, "steps": steps,
            "time_split": split, "sets": dict(sets, **extra_sets)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=list(DEFAULT_CASES), choices=list(CASES))
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", default=os.path.join(ROOT, "benchmarks", "results", "throughput.json"))
    args = ap.parse_args()
    extra = dict(s.split("=", 1) for s in args.set)
    rows = []
    for case in args.cases:
        for th in args.threads:
            r = measure(case, th, args.steps, args.repeats, extra)
            rows.append(r)
            sp = r["time_split"]
            print(f"{case:12s} threads={th} N={r['n_particles']:7d}  "
                  f"{r['particle_steps_per_second'] / 1e6:6.3f} M particle-steps/s "
                  f"(min {r['min'] / 1e6:.3f}, max {r['max'] / 1e6:.3f})  split: "
                  f"neighbours {sp['neighbours']:.0%}, interaction {sp['interaction']:.0%}, "
                  f"integration {sp['integration']:.0%}", flush=True)
    os.makedirs(os.path.dirname(args.json), exist_ok=True)
    with open(args.json, "w") as f:
        json.dump({"machine": os.uname().nodename, "cpus": os.cpu_count(), "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
