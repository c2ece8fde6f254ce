"""Throughput of the full time step, by case, integrator and thread count: particle-steps
per second (particles x steps / wall seconds), force evaluations per second (particles x
pair passes / wall seconds) and wall seconds per simulated second, with the split of time
between neighbour search, interaction and integration. JIT warm-up excluded.

Every configuration is built once; then `--repeats` rounds each time a block of `--steps`
steps of every (case, integrator, threads) in turn, so slow and fast minutes of a noisy
machine fall on all of them alike (interleaved repeats); the table gives medians with the
min-max range. Nothing in the test suite asserts a speed.

    python benchmarks/throughput.py                     # the table of benchmarks/README.md
    python benchmarks/throughput.py --cases dsph_dambreak_2d --integrators symplectic verlet
    python benchmarks/throughput.py --cases tank3d_layers3 tank3d_layers6 --threads 2
    python benchmarks/throughput.py --cases surge_2d --integrators symplectic --threads 1 \
        --compare diffusion=fourtakas,fourtakas_local     # two models, interleaved

`--compare KEY=V1,V2,...` builds every configuration once per value of one case parameter
and interleaves them too, then gives each value's median relative to the first's.
"""
import argparse
import datetime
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

_DAM3D = {"dim": 3, "n_width": 25, "width_3d": 1.0}
CASES = {
    # about 100k particles each
    "dambreak_2d": ("dambreak_2d", {"n_width": 215}),
    "dambreak_3d": ("dambreak_2d", _DAM3D),
    # DualSPHysics's 2D dam-break example with its own settings (21,002 particles)
    "dsph_dambreak_2d": ("dambreak_dualsphysics_2d", {}),
    # cost of idle solids: the 3D dam-break tank with 3 and with 6 wall layers
    "tank3d_layers3": ("dambreak_2d", dict(_DAM3D, wall_layers=3)),
    "tank3d_layers6": ("dambreak_2d", dict(_DAM3D, wall_layers=6)),
    # still tank for the mDBC / DBC cost ratio (--set wall=dbc)
    "tank_2d": ("hydrostatic_2d", {"n_depth": 300}),
    # the belt surge at the resolution (15k particles, a sliding mDBC belt)
    "surge_2d": ("surge_belt_2d", {"n_depth": 20}),
}
DEFAULT_CASES = ("dsph_dambreak_2d", "dambreak_2d", "dambreak_3d", "tank3d_layers3",
                 "tank3d_layers6")


class Config:
    def __init__(self, case_key, integrator, extra_sets, label=""):
        name, sets = CASES[case_key]
        self.label = label
        module = load_case(os.path.join(ROOT, "cases", f"{name}.py"))
        self.sets = dict(sets, integrator=integrator, **extra_sets)
        # the integrator is a scene setting; not every case exposes it as a parameter
        params = apply_overrides(module.PARAMS, {k: v for k, v in self.sets.items()
                                                 if k != "integrator" or k in module.PARAMS})
        scene = module.build(params)
        scene.integrator = integrator
        step_params, self.state, self.info = build(scene)
        self.stepper = Stepper(step_params, self.state)
        self.case, self.integrator = case_key, integrator
        self.samples = {}

    def block(self, threads, steps):
        numba.set_num_threads(threads)
        st = self.stepper
        st.timings = {k: 0.0 for k in st.timings}
        evals0, t_sim0 = st.force_evaluations, self.state.time
        t0 = time.perf_counter()
        for _ in range(steps):
            st.step()
        el = time.perf_counter() - t0
        n = self.state.n
        self.samples.setdefault(threads, []).append({
            "particle_steps_per_second": n * steps / el,
            "force_evaluations_per_second": n * (st.force_evaluations - evals0) / el,
            "wall_per_sim_second": el / (self.state.time - t_sim0),
            "split": {k: v / el for k, v in st.timings.items()}})

    def rows(self):
        out = []
        for threads, s in sorted(self.samples.items()):
            def med(key):
                vals = [x[key] for x in s]
                return {"median": statistics.median(vals), "min": min(vals), "max": max(vals)}
            out.append({"case": self.case, "integrator": self.integrator, "threads": threads,
                        "compared": self.label,
                        "n_particles": self.state.n, "n_fluid": self.info["n_fluid"],
                        "particle_steps_per_second": med("particle_steps_per_second"),
                        "force_evaluations_per_second": med("force_evaluations_per_second"),
                        "wall_seconds_per_simulated_second": med("wall_per_sim_second"),
                        "time_split": {k: statistics.median(x["split"][k] for x in s)
                                       for k in s[0]["split"]},
                        "repeats": len(s), "sets": self.sets})
        return out


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=list(DEFAULT_CASES), choices=list(CASES))
    ap.add_argument("--integrators", nargs="+", default=["symplectic", "verlet"],
                    choices=["symplectic", "verlet"])
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--compare", default=None, metavar="KEY=V1,V2",
                    help="one case parameter at each of these values, interleaved")
    ap.add_argument("--json", default=os.path.join(ROOT, "benchmarks", "results", "throughput.json"))
    args = ap.parse_args()
    extra = dict(s.split("=", 1) for s in args.set)
    if args.compare:
        key, values = args.compare.split("=", 1)
        variants = [(f"{key}={v}", dict(extra, **{key: v})) for v in values.split(",")]
    else:
        variants = [("", extra)]
    configs = [Config(c, i, sets, label) for c in args.cases for i in args.integrators
               for label, sets in variants]
    for cfg in configs:            # JIT compilation / cache load, first sort
        for th in args.threads:
            cfg.block(th, 3)
        cfg.samples = {}
    for r in range(args.repeats):
        for cfg in configs:
            for th in args.threads:
                cfg.block(th, args.steps)
        print(f"round {r + 1}/{args.repeats} done", flush=True)
    rows = [row for cfg in configs for row in cfg.rows()]
    print(f"\n{'case':18s} {'integrator':10s} thr {'particles':>9s}  {'M p-steps/s':>18s}  "
          f"{'M p-evals/s':>11s}  {'wall s / sim s':>14s}  split nb/int/integ")
    for r in rows:
        ps, fe = r["particle_steps_per_second"], r["force_evaluations_per_second"]
        ws, sp = r["wall_seconds_per_simulated_second"], r["time_split"]
        print(f"{r['case']:18s} {r['integrator']:10s} {r['threads']:3d} {r['n_particles']:9d}  "
              f"{ps['median'] / 1e6:6.3f} ({ps['min'] / 1e6:.2f}-{ps['max'] / 1e6:.2f})  "
              f"{fe['median'] / 1e6:11.3f}  {ws['median']:14.1f}  "
              f"{sp['neighbours']:.0%}/{sp['interaction']:.0%}/{sp['integration']:.0%}  "
              f"{r['compared']}")
    print()
    if args.compare:
        first = {}
        for r in rows:
            k = (r["case"], r["integrator"], r["threads"])
            first.setdefault(k, r["particle_steps_per_second"]["median"])
            print(f"{' '.join(map(str, k))} {r['compared']}: "
                  f"{r['particle_steps_per_second']['median'] / first[k]:.3f} x the first")
    for cfg in configs:
        s = {r["threads"]: r["particle_steps_per_second"]["median"] for r in cfg.rows()}
        if 1 in s and 2 in s:
            print(f"scaling 1 -> 2 threads {cfg.case} {cfg.integrator}: {s[2] / s[1]:.2f}x")
    os.makedirs(os.path.dirname(args.json), exist_ok=True)
    with open(args.json, "w") as f:
        json.dump({"date": datetime.date.today().isoformat(), "machine": os.uname().nodename,
                   "cpus": os.cpu_count(), "steps": args.steps, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
