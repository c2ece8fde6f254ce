"""Running a scene: build it, step it to t_end, write frames, checkpoints and probes on
schedule, and summarise. A run that goes unstable writes its diagnosis into
summary.json and raises SimulationUnstable; no frame after the last good one is written.

The summary of every run holds n_particles, n_steps, t_end, wall_seconds and
particle_steps_per_second (particles x steps / seconds of stepping, the first step, which
includes JIT compilation or cache loading, excluded), so any run is also a measurement.
"""
import json
import math
import os
import time
from collections import Counter

import numpy as np

from .build import build
from .fluid.eos import tait_pressure
from .kinds import FLUID
from .output import write_json
from .output.hdf5 import read_checkpoint, write_checkpoint, write_frame
from .output.probes import ProbeSet
from .output.vtk import to_xyz, write_pvd, write_vtp
from .stepper import SimulationUnstable, Stepper


class Run:
    """What evaluate(run) sees: the scene, its build info, the final state and probes."""

    def __init__(self, sim):
        self.scene = sim.scene
        self.info = sim.info
        self.params = sim.params
        self.state = sim.stepper.state
        self.stepper = sim.stepper
        self.probes = sim.probes.arrays()
        self.case_params = sim.case_params

    def fluid(self, name):
        a = self.state.arrays
        return a[name][a["kind"] == FLUID]


# Below this many particles a second thread costs more in start-up per pass than it
# saves (measured on the 2-core CI machines: 0.42 vs 0.30 M particle-steps/s at 4.4k).
SERIAL_BELOW = 20000


def choose_threads(n_particles, requested=None):
    import numba
    if requested:
        return int(requested)
    return 1 if n_particles < SERIAL_BELOW else numba.config.NUMBA_NUM_THREADS


class Simulation:
    def __init__(self, scene, out=None, case_name="scene", case_params=None, evaluate=None,
                 progress=True, write_vtk=True, checkpoint=True, threads=None):
        self.scene = scene
        self.out = out
        self.case_name = case_name
        self.case_params = dict(case_params or {})
        self.evaluate = evaluate
        self.progress = progress
        self.write_vtk = write_vtk and out is not None
        self.checkpoint = checkpoint and out is not None
        self.params, state, self.info = build(scene)
        self.stepper = Stepper(self.params, state)
        self.probes = ProbeSet(scene, self.stepper)
        self.frame = 0
        self.pvd = {"fluid": [], "walls": []}
        self.limiters = Counter()
        self.summary = {}
        self.threads = choose_threads(self.stepper.state.n, threads)

    # -- output -------------------------------------------------------------------
    def _fields(self, mask, press):
        a = self.stepper.state.arrays
        p = self.params
        return {"velocity": to_xyz(a["vel"][mask], p.dim), "pressure": press[mask],
                "density": a["rho"][mask], "kind": a["kind"][mask].astype(np.int32),
                "id": a["pid"][mask]}

    def write_frame(self):
        if self.out is None:
            return
        st = self.stepper.state
        a = st.arrays
        frames = os.path.join(self.out, "frames")
        os.makedirs(frames, exist_ok=True)
        fluid = a["kind"] == FLUID
        press = tait_pressure(a["rho"], self.params.rho0, self.params.tait_b, self.params.gamma)
        if self.write_vtk:
            vtk_dir = os.path.join(self.out, "vtk")
            os.makedirs(vtk_dir, exist_ok=True)
            for part, mask in (("fluid", fluid), ("walls", ~fluid)):
                if not mask.any():
                    continue
                name = f"{part}_{self.frame:05d}.vtp"
                fields = self._fields(mask, press)
                if part == "walls":
                    fields["wall_id"] = a["wall_id"][mask]
                    fields["normal"] = to_xyz(a["normal"][mask], self.params.dim)
                write_vtp(os.path.join(vtk_dir, name), to_xyz(a["pos"][mask], self.params.dim),
                          fields)
                self.pvd[part].append((st.time, name))
                write_pvd(os.path.join(vtk_dir, f"{part}.pvd"), self.pvd[part])
        write_frame(os.path.join(frames, f"frame_{self.frame:05d}.h5"), st.time, st.step,
                    {"pos": a["pos"], "vel": a["vel"], "rho": a["rho"], "pressure": press,
                     "kind": a["kind"], "id": a["pid"], "wall_id": a["wall_id"]},
                    {"dim": self.params.dim, "dp": self.params.dp})
        self.probes.write(os.path.join(self.out, "probes"))
        self.frame += 1
        if self.checkpoint:
            write_checkpoint(os.path.join(self.out, "checkpoint.h5"), st, self._bookkeeping())

    def _bookkeeping(self):
        return {"case": self.case_name, "case_params": self.case_params, "frame": self.frame,
                "pvd": self.pvd, "limiters": dict(self.limiters),
                "probes": {k: v["rows"] for k, v in self.probes.series.items()},
                "next_probe": self.next_probe, "next_frame": self.next_frame,
                "n_particles": self.stepper.state.n}

    def _restore(self, directory):
        arrays, t, step, book = read_checkpoint(os.path.join(directory, "checkpoint.h5"))
        st = self.stepper.state
        if arrays["pos"].shape != st.arrays["pos"].shape:
            raise ValueError(f"checkpoint in {directory} has {arrays['pos'].shape[0]} particles in "
                             f"{arrays['pos'].shape[1]}D; this scene builds {st.n} in {st.dim}D: "
                             f"restart with the same case and parameters")
        st.arrays = {k: np.ascontiguousarray(v.astype(st.arrays[k].dtype)) for k, v in arrays.items()}
        st.time, st.step = t, step
        self.frame = book["frame"]
        self.pvd = {k: [tuple(e) for e in v] for k, v in book["pvd"].items()}
        self.limiters = Counter(book["limiters"])
        for k, rows in book["probes"].items():
            if k in self.probes.series:
                self.probes.series[k]["rows"] = rows
        self.next_probe, self.next_frame = book["next_probe"], book["next_frame"]

    # -- the loop -------------------------------------------------------------------
    def run(self, restart=None):
        import numba
        numba.set_num_threads(self.threads)
        sc = self.scene
        st = self.stepper.state
        probe_dt = sc.probe_interval or sc.output_interval / 10.0
        self.next_probe, self.next_frame = 0.0, 0.0
        if self.out:
            os.makedirs(self.out, exist_ok=True)
        if restart:
            self._restore(restart)
        self.stepper.sort()
        self.stepper.rates(st.time)
        if not restart:
            self.probes.sample()
            self.next_probe = probe_dt
            self.next_frame = sc.output_interval
            self.write_frame()
        bar = self._bar(st.time)
        start = time.perf_counter()
        first_step = None
        steps0 = st.step
        status, diagnosis, error = "completed", None, None
        try:
            while st.time < sc.t_end * (1 - 1e-12):
                t_before = st.time
                s0 = time.perf_counter()
                self.stepper.step()
                if first_step is None:
                    first_step = time.perf_counter() - s0
                self.limiters[self.stepper.limiter] += 1
                if st.time >= self.next_probe:
                    self.probes.sample()
                    self.next_probe = probe_dt * (math.floor(st.time / probe_dt + 1e-9) + 1)
                if st.time >= self.next_frame or st.time >= sc.t_end * (1 - 1e-12):
                    # schedule first: the checkpoint written with the frame must hold it
                    self.next_frame = sc.output_interval * (
                        math.floor(st.time / sc.output_interval + 1e-9) + 1)
                    self.write_frame()
                if bar is not None:
                    bar.update(st.time - t_before)
                    if st.step % 20 == 0:
                        el = time.perf_counter() - start
                        bar.set_postfix_str(f"steps/s {(st.step - steps0) / el:.0f} "
                                            f"dt {self.stepper.last_dt:.2e} ({self.stepper.limiter})")
        except SimulationUnstable as exc:
            status, diagnosis, error = "unstable", exc.diagnosis, exc
            diagnosis["message"] = str(exc)
            diagnosis["last_good_frame"] = self.frame - 1
        finally:
            if bar is not None:
                bar.close()
        wall = time.perf_counter() - start
        nsteps = st.step - steps0
        timed = wall - (first_step or 0.0)
        self.summary = {
            "case": self.case_name, "status": status, "params": self.case_params,
            "n_particles": st.n, "n_fluid": self.info["n_fluid"], "n_wall": self.info["n_wall"],
            "n_steps": st.step, "t_end": st.time, "wall_seconds": wall, "threads": self.threads,
            "first_step_seconds": first_step,
            "particle_steps_per_second": st.n * (nsteps - 1) / timed if nsteps > 1 and timed > 0 else None,
            "timings": dict(self.stepper.timings), "dt_limiters": dict(self.limiters),
            "build": self.info, "frames": self.frame,
        }
        if diagnosis is not None:
            self.summary["diagnosis"] = diagnosis
        elif self.evaluate is not None:
            self.summary.update(self.evaluate(Run(self)))
        if self.out:
            write_json(os.path.join(self.out, "summary.json"), self.summary)
        if error is not None:
            raise error
        return self.summary

    def _bar(self, t0):
        if not self.progress:
            return None
        from tqdm import tqdm
        return tqdm(total=self.scene.t_end, initial=t0, unit="s(sim)", desc=self.case_name,
                    bar_format="{desc}: {percentage:3.0f}%|{bar}| t={n:.4g}/{total:.4g} s "
                               "[{elapsed}<{remaining}] {postfix}")


def run_case(module, sets=None, out=None, restart=None, progress=True, base_params=None,
             threads=None):
    """Load-and-run helper shared by the CLI, tests and validation scripts."""
    from .case import apply_overrides
    if restart and base_params is None:
        book = read_checkpoint(os.path.join(restart, "checkpoint.h5"))[3]
        base_params = book["case_params"]
    params = apply_overrides(module.PARAMS, sets or [], base=base_params)
    scene = module.build(params)
    sim = Simulation(scene, out=out, case_name=getattr(module, "CASE_NAME", "case"),
                     case_params=params, evaluate=getattr(module, "evaluate", None),
                     progress=progress, threads=threads)
    return sim.run(restart=restart), sim
