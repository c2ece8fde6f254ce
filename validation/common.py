"""Shared helpers of the validation scripts: run a case, write a Markdown section, plot."""
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPORT = os.path.join(ROOT, "validation", "report")
sys.path.insert(0, ROOT)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401

from sphdem.case import load_case  # noqa: E402
from sphdem.run import run_case  # noqa: E402
from sphdem.stepper import SimulationUnstable  # noqa: E402
from run_archive import ARCHIVED, archive_run, refuse_to_drop, restore_runs  # noqa: E402,F401

_cache = {}


def case(name):
    if name not in _cache:
        _cache[name] = load_case(os.path.join(ROOT, "cases", f"{name}.py"))
    return _cache[name]


def run(name, sets):
    """Run quietly; returns the summary (status 'unstable' with its diagnosis on failure)."""
    t0 = time.perf_counter()
    try:
        s, _ = run_case(case(name), sets, progress=False)
    except SimulationUnstable as exc:
        s = {"status": "unstable", "diagnosis": exc.diagnosis, "wall_seconds": time.perf_counter() - t0}
    print(f"  {name} {sets}: {s['status']} in {s['wall_seconds']:.1f} s", flush=True)
    return s


def resumable_run(runs_dir, name, case_name, sets):
    """The summary of run `name` (+ 'dir', 'reused', and 'written', 'code', 'load_before'
    from its run_info.json): read from runs_dir/name when its summary.json exists, else
    run now on one thread (an unstable run is recorded with its diagnosis), so an
    interrupted validation script resumes where it stopped."""
    out = os.path.join(runs_dir, name)
    path = os.path.join(out, "summary.json")
    restore_runs(out)
    if os.path.exists(path):
        with open(path) as f:
            s = json.load(f)
        print(f"  {name}: kept ({s.get('wall_seconds', float('nan')):.1f} s when run)", flush=True)
        s["reused"] = True
    else:
        os.makedirs(out, exist_ok=True)
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        try:
            s, _ = run_case(case(case_name), dict(sets), out=out, progress=False, threads=1)
        except SimulationUnstable as exc:
            s = {"status": "unstable", "diagnosis": exc.diagnosis,
                 "wall_seconds": time.perf_counter() - t0}
        s["written"] = time.strftime("%Y-%m-%d %H:%M")
        s["code"] = code_version()
        s["load_before"] = load
        with open(os.path.join(out, "run_info.json"), "w") as f:
            json.dump({k: s.get(k) for k in ("written", "code", "load_before")}, f)
        print(f"  {name}: {s['status']} in {s['wall_seconds']:.1f} s", flush=True)
        s["reused"] = False
    info = os.path.join(out, "run_info.json")
    if os.path.exists(info):
        with open(info) as f:
            s.update(json.load(f))
    s["dir"] = out
    archive_run(out)
    return s


def completed_runs(folder, kept=ARCHIVED):
    """The summaries (+ 'dir') of the completed runs of a sweep folder, by run name (those
    kept only in validation/archive/ are restored first; each is archived, the files
    `kept`)."""
    out = []
    restore_runs(folder)
    if not os.path.isdir(folder):
        return out
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name, "summary.json")
        if os.path.exists(path):
            with open(path) as f:
                s = json.load(f)
            if s.get("status") == "completed":
                s["dir"] = os.path.join(folder, name)
                archive_run(s["dir"], kept)
                out.append(s)
    return out


def table(headers, rows):
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for r in rows:
        out.append("| " + " | ".join(_fmt(x) for x in r) + " |")
    return "\n".join(out)


def _fmt(x):
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def write_section(name, text, data=None):
    os.makedirs(REPORT, exist_ok=True)
    with open(os.path.join(REPORT, f"{name}.md"), "w") as f:
        f.write(text.rstrip() + "\n")
    if data is not None:
        with open(os.path.join(REPORT, f"{name}.json"), "w") as f:
            json.dump(data, f, indent=1, default=str)


def savefig(fig, name):
    os.makedirs(REPORT, exist_ok=True)
    fig.tight_layout()
    fig.savefig(os.path.join(REPORT, name), dpi=110)
    plt.close(fig)
    return name


def code_version():
    """The commit the solver ran at, '-dirty' if sphdem/ or cases/ differ from it."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "sphdem", "cases"],
                               cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")
