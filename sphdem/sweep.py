"""Sweeps: a grid of runs of one case on dask.distributed, gathered into one table.

    sphdem sweep CASE.py --set phi=0,0.1,0.2 --set seed=1,2,3 --out DIR
                 [--scheduler ADDRESS] [--workers N] [--threads-per-run T]

Each `--set key=v1,v2,...` is one axis; the grid is their product (a plain `key=v` fixes
a parameter for every run). Run i writes DIR/<key=value_...>/ (summary.json and the rest,
as `sphdem run`), the table DIR/sweep.csv has one row per run: the swept values, status,
wall seconds, particles, and the case's figures of merit (scalars; long ones stay in each
summary.json). A run that fails (bad input, unstable, evaluate() raising) is a row with its
status and message and does not stop the others; re-running the sweep skips runs whose
summary.json says completed. Without --scheduler the runs go to a LocalCluster on this
machine (processes, one per worker; --workers defaults to the cores / threads per run).
A run that was interrupted (its folder holds a checkpoint but no summary.json)
continues from its last checkpoint.
"""
import csv
import itertools
import json
import math
import numbers
import os
import re

from .case import apply_overrides, load_case
from .geometry import SceneError
from .output import atomic_path

BASE_COLUMNS = ("status", "wall_seconds", "n_particles", "n_steps", "message")


def _axes(sets):
    """[(key, [value, ...]), ...] of the --set values."""
    axes = []
    for s in sets or []:
        if "=" not in s:
            raise SceneError(f"--set {s!r}: write it as name=value or name=v1,v2,...")
        key, values = (t.strip() for t in s.split("=", 1))
        axes.append((key, [v.strip() for v in values.split(",") if v.strip()]))
    return axes


def _named(axes, name_keys):
    return [key for key, values in axes if len(values) > 1 or key in name_keys]


def named_keys(sets, name_keys=()):
    """The keys a run's name holds: those swept (more than one value) and name_keys."""
    return _named(_axes(sets), name_keys)


def grid(sets, name_keys=()):
    """[(name, ['k=v', ...]), ...] for the product of the comma-separated --set values; a
    run's name holds `named_keys`, so runs added to a grid later (more seeds at one phi)
    can be named as the grid's."""
    axes = _axes(sets)
    named = _named(axes, name_keys)
    runs = []
    for combo in itertools.product(*[[(k, v) for v in values] for k, values in axes]):
        name = "_".join(f"{k}={v}" for k, v in combo if k in named) or "run"
        runs.append((re.sub(r"[^\w.=+-]", "-", name), [f"{k}={v}" for k, v in combo]))
    return runs


def run_one(case_path, sets, out, threads):
    """One run of the sweep (in a dask worker): returns its table row as a dict."""
    import numba
    from .run import EvaluateFailed, run_case
    from .stepper import SimulationUnstable
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    row = {"message": ""}
    # an interrupted run (its folder has a checkpoint and no summary) continues
    # from its last checkpoint: a long sweep can be spread over several sessions
    interrupted = (os.path.exists(os.path.join(out, "checkpoint.h5"))
                   and not os.path.exists(os.path.join(out, "summary.json")))
    restart = out if interrupted else None
    try:
        summary, sim = run_case(load_case(case_path), sets, out=out, progress=False,
                                threads=threads, restart=restart)
        if restart:
            row["message"] = "resumed from its checkpoint"
        figures = {k: summary[k] for k in sim.figures_of_merit}
    except (SceneError, SimulationUnstable, EvaluateFailed) as exc:
        path = os.path.join(out, "summary.json")
        summary = json.load(open(path)) if os.path.exists(path) else {}
        figures = {}
        row["message"] = str(exc).splitlines()[0][:300]
        summary.setdefault("status", "bad_input" if isinstance(exc, SceneError) else "failed")
    for k in BASE_COLUMNS[:-1]:
        row[k] = summary.get(k)
    row.update({k: v for k, v in figures.items() if _scalar(v)})
    return row


def _scalar(v):
    return v is None or isinstance(v, (str, bool, numbers.Number))


def _completed(out):
    path = os.path.join(out, "summary.json")
    if not os.path.exists(path):
        return None
    summary = json.load(open(path))
    if summary.get("status") != "completed":
        return None
    row = {k: summary.get(k) for k in BASE_COLUMNS[:-1]}
    row["message"] = "reused"
    figures = [k for k in summary if k not in _STANDARD]
    row.update({k: summary[k] for k in figures if _scalar(summary[k])})
    return row


# summary keys every run writes (not figures of merit)
_STANDARD = {"case", "status", "params", "n_particles", "n_fluid", "n_wall", "n_steps", "t_end",
             "wall_seconds", "threads", "first_step_seconds", "particle_steps_per_second",
             "timings", "dt_limiters", "integrator", "force_evaluations", "build", "frames",
             "mach", "warnings", "grains", "diagnosis", "evaluate_error", "evaluate_traceback"}


def sweep(case_path, sets, out, scheduler=None, workers=None, threads=1, progress=True,
          name_keys=()):
    """Runs the grid (skipping completed runs; names as `grid`), writes out/sweep.csv
    (with the rows of earlier sweeps into `out` that this grid does not name), returns
    this grid's rows."""
    module = load_case(case_path)
    runs = grid(sets, name_keys)
    for _, run_sets in runs:                 # bad keys or values fail before any run
        apply_overrides(module.PARAMS, run_sets)
    swept = named_keys(sets, name_keys)
    os.makedirs(out, exist_ok=True)
    rows = {}
    todo = []
    for name, run_sets in runs:
        done = _completed(os.path.join(out, name))
        if done is not None:
            rows[name] = done
        else:
            todo.append((name, run_sets))
    if todo:
        from dask.distributed import Client, LocalCluster, as_completed
        if scheduler:
            client, cluster = Client(scheduler), None
        else:
            n = workers or max(1, (os.cpu_count() or 1) // max(threads, 1))
            cluster = LocalCluster(n_workers=min(n, len(todo)), threads_per_worker=1,
                                   processes=True, dashboard_address=None)
            client = Client(cluster)
        try:
            futures = {client.submit(run_one, module.CASE_PATH, run_sets,
                                     os.path.join(out, name), threads, pure=False): name
                       for name, run_sets in todo}
            bar = None
            if progress:
                from tqdm import tqdm
                bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run",
                           desc=f"sweep {module.CASE_NAME}")
            for fut in as_completed(futures):
                name = futures[fut]
                try:
                    rows[name] = fut.result()
                except Exception as exc:       # a worker that died: a row, not a stop
                    rows[name] = {"status": "error", "message": f"{type(exc).__name__}: {exc}"}
                if bar is not None:
                    bar.update(1)
            if bar is not None:
                bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    table = []
    values = {name: dict(s.split("=", 1) for s in run_sets) for name, run_sets in runs}
    for name, _ in runs:
        row = {"run": name} | {k: values[name].get(k) for k in swept} | rows[name]
        table.append(row)
    path = os.path.join(out, "sweep.csv")
    # rows of earlier sweeps into the folder that this grid does not name stay in the table
    earlier = []
    if os.path.exists(path):
        with open(path, newline="") as f:
            earlier = [r for r in csv.DictReader(f) if r.get("run") not in rows]
    columns = ["run"] + swept + list(BASE_COLUMNS)
    for row in table + earlier:
        columns += [k for k in row if k not in columns]
    tmp = atomic_path(path)
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for row in table:
            w.writerow({k: _cell(row.get(k)) for k in columns})
        for row in earlier:
            w.writerow({k: row.get(k, "") for k in columns})
    os.replace(tmp, path)
    return table


def _cell(v):
    if isinstance(v, float) and math.isfinite(v):
        return f"{v:.6g}"
    return "" if v is None else v
