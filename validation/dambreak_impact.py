"""The dam break at 100 particles across the column (20,000 fluid particles, automatic c0
= 10 U) run through the impact on the far wall to T = 6: before issue 7 it stopped at
t ~ 0.26 s because one splashing particle exceeded 0.25 c0. Now the Mach excess of the
jet is a warning; the run must complete. Writes report/dambreak_impact.{md,json}.
Resumable: an existing run folder is continued from its checkpoint.

    python validation/dambreak_impact.py [--out validation/runs/dambreak_n100] [--threads 2]

A completed run's small files are kept in validation/archive/ (run_archive.py), so a later
session rebuilds the section without rerunning it.
"""
import argparse
import json
import os

from common import ROOT, archive_run, case, restore_runs, table, write_section
from run_archive import run_relpath
from sphdem.run import run_case

SETS = {"n_width": 100, "T_end": 6.0, "frames": 6}


def main(out, threads):
    archived = run_relpath(out) is not None
    if archived:
        restore_runs(out)
    restart = out if os.path.exists(os.path.join(out, "checkpoint.h5")) else None
    summary_path = os.path.join(out, "summary.json")
    if os.path.exists(summary_path) and json.load(open(summary_path)).get("t_end", 0) > 0.3:
        s = json.load(open(summary_path))
    else:
        s, _ = run_case(case("dambreak_2d"), {} if restart else SETS, out=out, restart=restart,
                        progress=False, threads=threads)
    if archived and s.get("status") == "completed":
        archive_run(out)
    m = s.get("mach", {})
    rows = [["status", s["status"]], ["t_end (s)", s["t_end"]], ["particles", s["n_particles"]],
            ["steps", s["n_steps"]], ["wall seconds", s["wall_seconds"]],
            ["max Mach", m.get("max_mach")], ["steps with Mach > 0.25", m.get("steps_over")],
            ["most particles over at once", m.get("max_particles_over")],
            ["first time over (s)", m.get("first_time")],
            ["front speed error (1.125 in, 2.25 in)",
             ", ".join(f"{v['rel_error']:+.3f}" for v in s.get("front_speed", {}).values())]]
    write_section("dambreak_impact", "## Dam break through the impact, L/dp = 100\n\n"
                  "Before issue 7 this run stopped at t ~ 0.26 s (one splashing particle "
                  "above 0.25 c0). Now a Mach excess in a few particles is a warning.\n\n"
                  + table(["quantity", "value"], rows), s)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "validation", "runs", "dambreak_n100"))
    ap.add_argument("--threads", type=int, default=None)
    a = ap.parse_args()
    main(a.out, a.threads)
