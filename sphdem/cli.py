"""Command line: `sphdem run CASE.py [--set k=v ...] [--out DIR] [--restart DIR]`,
`sphdem models` (the registry)."""
import argparse
import json
import os
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(prog="sphdem", description="SPH-DEM debris-flow solver")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a case file")
    r.add_argument("case", help="path to a case file (cases/*.py)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case parameter (repeatable)")
    r.add_argument("--out", default=None, help="output directory (default runs/<case>)")
    r.add_argument("--restart", default=None, metavar="DIR",
                   help="continue from DIR/checkpoint.h5 (writes into --out, default DIR)")
    r.add_argument("--threads", type=int, default=None,
                   help="numba threads (default: 1 below 20k particles, else all cores)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--params", action="store_true", help="list the case's parameters and exit")
    sub.add_parser("models", help="list the registered models and their references")
    args = ap.parse_args(argv)

    if args.cmd == "models":
        from .models import describe
        print(describe())
        return 0

    from .case import defaults, load_case
    from .geometry import SceneError
    from .run import run_case
    from .stepper import SimulationUnstable
    try:
        module = load_case(args.case)
        if args.params:
            for k, v in module.PARAMS.items():
                d, doc = (v if isinstance(v, tuple) else (v, ""))
                print(f"{k:20s} {d!r:>14}  {doc}")
            return 0
        out = args.out or args.restart or os.path.join("runs", module.CASE_NAME)
        summary, _ = run_case(module, args.set, out=out, restart=args.restart,
                              progress=not args.quiet, threads=args.threads)
    except SceneError as exc:
        print(f"sphdem: error: {exc}", file=sys.stderr)
        return 2
    except SimulationUnstable as exc:
        print(f"sphdem: {exc}", file=sys.stderr)
        print(f"sphdem: diagnosis written to {os.path.join(out, 'summary.json')}", file=sys.stderr)
        return 3
    keys = [k for k in summary if k not in ("build", "params", "timings", "dt_limiters")]
    print(json.dumps({k: summary[k] for k in keys}, indent=1, default=str))
    print(f"output: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
