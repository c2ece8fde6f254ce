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
