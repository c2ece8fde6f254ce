"""What survives the checkout: validation/runs/ (raw runs: frames, checkpoints) is not
committed and is lost with the machine, so the small files the reports read from each
completed run (ARCHIVED) are copied to validation/archive/ (committed), at the same place,
and copied back when a script finds them missing. A report can then be rebuilt, and a
sweep skips the runs it already has, in a later session. A long run that a session must
leave unfinished is carried the same way (`python validation/run_archive.py --carry DIR`:
its checkpoint, frames, probes and grain series), restored where it stopped and
continued; its carried state leaves the archive once it completes."""
import glob
import json
import os
import shutil

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNS_ROOT = os.path.join(ROOT, "validation", "runs")
ARCHIVE = os.path.join(ROOT, "validation", "archive")
REPORT = os.path.join(ROOT, "validation", "report")
ARCHIVED = ("summary.json", "run_info.json", "record.json", "probes/*.csv", "grains.h5")
ARCHIVE_LIMIT = 4_000_000      # bytes: larger files are not kept (say so)
# grains.h5 too: a restart trims it back to the checkpoint and appends, so without it a
# continued run's grain series (and the statistics read from it) would start at the restart
CARRIED = ("checkpoint.h5", "frames/*.h5", "frames.xdmf", "probes/*.csv", "run_info.json",
           "grains.h5")
CARRY_LIMIT = 16_000_000       # bytes a carried file may have


def run_relpath(run_dir):
    """The path of `run_dir` relative to validation/runs/, None for a folder outside it."""
    rel = os.path.relpath(os.path.abspath(run_dir), RUNS_ROOT)
    return None if rel == os.pardir or rel.startswith(os.pardir + os.sep) else rel


def archive_run(run_dir, kept=ARCHIVED):
    """Copy the small files (`kept`, patterns relative to the run: ARCHIVED by default) of
    the completed run in `run_dir` under validation/runs/ to the same place under
    validation/archive/, where missing or older; returns the files copied."""
    rel = run_relpath(run_dir)
    if rel is None:
        raise ValueError(f"archive_run: {run_dir} is not under {RUNS_ROOT}; only "
                         "validation runs are archived")
    dest = os.path.join(ARCHIVE, rel)
    # what was carried while it ran and the completed run does not keep (or keeps over
    # the limit) is state of the unfinished run: it goes
    keeps = {os.path.join(dest, os.path.relpath(src, run_dir))
             for pattern in kept for src in glob.glob(os.path.join(run_dir, pattern))
             if os.path.getsize(src) <= ARCHIVE_LIMIT}
    for pattern in CARRIED:
        for stale in glob.glob(os.path.join(dest, pattern)):
            if stale not in keeps:
                os.remove(stale)
    frames = os.path.join(dest, "frames")
    if os.path.isdir(frames) and not os.listdir(frames):
        os.rmdir(frames)
    return _copy(run_dir, dest, kept, ARCHIVE_LIMIT)


def _copy(run_dir, dest, patterns, limit):
    copied = []
    for pattern in patterns:
        for src in glob.glob(os.path.join(run_dir, pattern)):
            if os.path.getsize(src) > limit:
                print(f"  archive: {src} is over {limit} bytes, not kept", flush=True)
                continue
            dst = os.path.join(dest, os.path.relpath(src, run_dir))
            if os.path.exists(dst) and os.path.getmtime(dst) >= os.path.getmtime(src):
                continue
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            shutil.copy2(src, dst)
            copied.append(dst)
    return copied


def carry_run(run_dir):
    """Keep the state of the unfinished run in `run_dir` (CARRIED: checkpoint, frames,
    probes, the grains' series) in validation/archive/ so that a later session continues
    it; returns the files copied."""
    if os.path.exists(os.path.join(run_dir, "summary.json")):
        raise ValueError(f"carry_run: {run_dir} has completed; archive_run keeps it")
    if not os.path.exists(os.path.join(run_dir, "checkpoint.h5")):
        raise ValueError(f"carry_run: {run_dir} has no checkpoint.h5 to continue from")
    rel = run_relpath(run_dir)
    if rel is None:
        raise ValueError(f"carry_run: {run_dir} is not under {RUNS_ROOT}")
    return _copy(run_dir, os.path.join(ARCHIVE, rel), CARRIED, CARRY_LIMIT)


def restore_runs(folder):
    """Copy back from validation/archive/ the completed runs under `folder` (a run, or a
    folder of runs, under validation/runs/) whose summary.json is missing there, so that
    sweeps skip them and the reports read them; returns the run folders restored."""
    src_root = os.path.join(ARCHIVE, os.path.relpath(folder, RUNS_ROOT))
    restored = []
    for marker in ("summary.json", "checkpoint.h5"):
        for path in glob.glob(os.path.join(src_root, "**", marker), recursive=True):
            src = os.path.dirname(path)
            dst = os.path.normpath(os.path.join(folder, os.path.relpath(src, src_root)))
            # never over a completed run, nor over a run's own later checkpoint
            if os.path.exists(os.path.join(dst, "summary.json")) or (
                    marker == "checkpoint.h5" and os.path.exists(os.path.join(dst, marker))):
                continue
            shutil.copytree(src, dst, dirs_exist_ok=True)
            restored.append(dst)
    if restored:
        print(f"  restored {len(restored)} run(s) of {os.path.relpath(folder, ROOT)} from "
              "validation/archive/", flush=True)
    return restored


def stored_section(name):
    """The committed report/<name>.json ({} if none)."""
    path = os.path.join(REPORT, f"{name}.json")
    if not os.path.exists(path):
        return {}
    with open(path) as f:
        return json.load(f)


def lost_entries(name, data, nested="by_phi"):
    """The entries of report/<name>.json with stats that the new `data` has empty or lacks,
    and within an entry kept, the keys of its `nested` table that the new one lacks (as
    'entry:key')."""
    lost = []
    for k, v in stored_section(name).items():
        if v and not data.get(k):
            lost.append(k)
        elif isinstance(v, dict) and isinstance(v.get(nested), dict):
            have = {round(float(x), 6) for x in (data[k].get(nested) or {})}
            lost += [f"{k}:{x}" for x in v[nested] if round(float(x), 6) not in have]
    return lost


def refuse_to_drop(name, data, allow=False, rerun=""):
    """Stop before a section's rewrite drops entries whose runs are gone: the runs of the
    sweeps made before validation/archive/ existed (2026-12-22) are kept nowhere but in
    the committed report, so rebuilding it without them would erase their figures.
    `data`: the new {entry: stats}; an entry of report/<name>.json with stats that `data`
    has empty or lacks is lost. `allow`: write anyway (the script's --allow-lost)."""
    if allow:
        return
    lost = lost_entries(name, data)
    if lost:
        raise SystemExit(
            f"{name}: the report holds {', '.join(lost)}, whose runs are neither in "
            f"validation/runs/ nor in validation/archive/; rewriting report/{name}.md now "
            f"would drop them. Re-run them first{' (' + rerun + ')' if rerun else ''}, or "
            "pass --allow-lost to write the section without them.")


if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser(description="keep the state of unfinished runs in "
                                 "validation/archive/ (commit it) to continue them later")
    ap.add_argument("--carry", nargs="+", required=True, metavar="RUN_DIR")
    for run_dir in ap.parse_args().carry:
        copied = carry_run(os.path.abspath(run_dir))
        print(f"{run_dir}: {len(copied)} file(s) carried")
