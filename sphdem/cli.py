"""Command line: `sphdem run CASE.py [--set k=v ...] [--out DIR] [--restart DIR] [--json]`,
`sphdem sweep CASE.py --set k=v1,v2 ... --out DIR [--scheduler ADDRESS] [--workers N]` (a
grid of runs on dask.distributed, sweep.py), `sphdem models` (the registry). Exit codes: 0 done, 2 bad input (SceneError, restart
problems included), 3 unstable run, 4 the case's evaluate() failed after a completed run."""
import argparse
import json
import numbers
import os
import sys
import traceback

EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_EVALUATE_FAILED = 2, 3, 4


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
    r.add_argument("--json", action="store_true",
                   help="print the whole summary as JSON instead of the short summary")
    sw = sub.add_parser("sweep", help="run a grid of --set values on dask.distributed")
    sw.add_argument("case", help="path to a case file (cases/*.py)")
    sw.add_argument("--set", action="append", default=[], metavar="KEY=V1,V2,...",
                    help="one axis of the grid (repeatable); a single value fixes it")
    sw.add_argument("--out", default=None, help="sweep directory (default runs/<case>_sweep)")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="a running dask scheduler (default: a LocalCluster here)")
    sw.add_argument("--workers", type=int, default=None,
                    help="LocalCluster workers (default: cores / threads per run)")
    sw.add_argument("--threads-per-run", type=int, default=1, help="numba threads of each run")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sub.add_parser("models", help="list the registered models and their references")
    args = ap.parse_args(argv)

    if args.cmd == "sweep":
        return _sweep(args)

    if args.cmd == "models":
        from .models import describe
        print(describe())
        return 0

    from .case import load_case
    from .geometry import SceneError
    from .run import EvaluateFailed, run_case
    from .stepper import SimulationUnstable
    try:
        module = load_case(args.case)
        if args.params:
            for k, v in module.PARAMS.items():
                d, doc = (v if isinstance(v, tuple) else (v, ""))
                print(f"{k:20s} {d!r:>14}  {doc}")
            return 0
        out = args.out or args.restart or os.path.join("runs", module.CASE_NAME)
        summary, sim = run_case(module, args.set, out=out, restart=args.restart,
                                progress=not args.quiet, threads=args.threads)
    except SceneError as exc:
        print(f"sphdem: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationUnstable as exc:
        print(f"sphdem: {exc}", file=sys.stderr)
        print(f"sphdem: diagnosis written to {os.path.join(out, 'summary.json')}", file=sys.stderr)
        return EXIT_UNSTABLE
    except EvaluateFailed as exc:
        # the case's traceback first (where to fix it), the one-line verdict last
        cause = exc.__cause__
        traceback.print_exception(type(cause), cause, cause.__traceback__, file=sys.stderr)
        print(f"sphdem: error: {exc}", file=sys.stderr)
        return EXIT_EVALUATE_FAILED
    if args.json:
        from .output import _jsonable
        print(json.dumps(summary, indent=1, default=_jsonable))
    else:
        print(format_summary(summary, sim.figures_of_merit, out))
    return 0


def _sweep(args):
    from .case import load_case
    from .geometry import SceneError
    from .sweep import sweep
    try:
        out = args.out or os.path.join("runs", load_case(args.case).CASE_NAME + "_sweep")
        rows = sweep(args.case, args.set, out, scheduler=args.scheduler, workers=args.workers,
                     threads=args.threads_per_run, progress=not args.quiet)
    except SceneError as exc:
        print(f"sphdem: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    failed = [r for r in rows if r.get("status") != "completed"]
    print(f"sphdem: sweep of {len(rows)} runs, {len(rows) - len(failed)} completed; table "
          f"{os.path.join(out, 'sweep.csv')}")
    for r in failed:
        print(f"  {r['run']}: {r.get('status')} {r.get('message', '')}", file=sys.stderr)
    return EXIT_UNSTABLE if failed else 0


def _brief(value, width=72):
    """One-line rendering of a summary value; long lists and tables point to the file."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return str(value)
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return f"{float(value):.4g}"
    if isinstance(value, dict):
        text = "{" + ", ".join(f"{k}: {_brief(v, width)}" for k, v in value.items()) + "}"
        return text if len(text) <= width else f"{len(value)} entries (see summary.json)"
    if isinstance(value, (list, tuple)):
        text = "[" + ", ".join(_brief(v, width) for v in value) + "]"
        return text if len(text) <= width else f"{len(value)} values (see summary.json)"
    return str(value)


def format_summary(summary, figures_of_merit, out):
    """The few lines `sphdem run` ends with; `--json` prints the whole summary instead."""
    build = summary.get("build", {})
    rate = summary.get("particle_steps_per_second")
    rate_text = f"{rate / 1e6:.3g} M particle-steps/s, " if rate else ""
    threads = summary.get("threads")
    lines = [
        f"sphdem: {summary.get('case')} {summary.get('status')} at t = {summary['t_end']:.6g} s",
        f"  particles  {summary['n_particles']} ({summary['n_fluid']} fluid, "
        f"{summary['n_wall']} wall), c0 = {build.get('c0', float('nan')):.4g} m/s "
        f"({build.get('c0_reason')})",
        f"  steps      {summary['n_steps']}",
        f"  wall time  {summary['wall_seconds']:.3g} s ({rate_text}{threads} "
        f"thread{'' if threads == 1 else 's'})",
    ]
    if figures_of_merit:
        lines.append("  figures of merit:")
        width = max(len(k) for k in figures_of_merit)
        lines += [f"    {k:{width}s}  {_brief(summary[k])}" for k in figures_of_merit]
    warnings = summary.get("warnings") or []
    for w in [warnings] if isinstance(warnings, str) else warnings:
        lines.append(f"  warning: {w}")
    if out:
        lines.append(f"  output     {out} (summary.json: every figure; vtk/*.pvd for ParaView)")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
