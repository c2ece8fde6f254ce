"""Contact pass cost (bodies/contact.py): per sub-step for 1k, 10k and 100k dry spheres
and its scaling with the number of grains; and what sub-cycling costs a fluid step.

  dry     spheres on a jittered cubic lattice in a periodic cube, radii in
          [0.49, 0.51] x the spacing, so most neighbours press (about three contacts per
          sphere); random velocities of 1 cm/s. Timed: Contacts.advance (velocity
          Verlet sub-steps: kicks, drift, walls, pairs, candidate list rebuilds) per
          sub-step, per grain and per contact, by thread count.
  fluid   a 2D tank of water with 25 disks resting on its floor, stepped with contacts
          ('hertz_mindlin', sub-cycled) and without ('none'), interleaved rounds: the
          step time and the sub-steps per step.

    python benchmarks/contacts.py [--part dry|fluid|all] [--grains 1000,10000,100000]
                                  [--threads 1,2]
Writes benchmarks/results/contacts.json.
"""
import argparse
import json
import math
import os
import sys
import time

import numba
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from sphdem.bodies import contact as dem  # noqa: E402
from sphdem.bodies import rigid  # noqa: E402
from sphdem.bodies.materials import material  # noqa: E402
from sphdem.state import State  # noqa: E402


def dry_setup(n, d=0.01, seed=1):
    """A Contacts object over about n pressed spheres in a periodic cube, and its state:
    a cubic lattice of spacing d whose radii are drawn in [0.49, 0.51] d, jittered by
    0.5 % of d, so most neighbours overlap slightly (up to six contacts a sphere)."""
    rng = np.random.default_rng(seed)
    m = max(2, round(n ** (1 / 3)))
    side = m * d
    idx = np.stack(np.meshgrid(*[np.arange(m)] * 3, indexing="ij"), -1).reshape(-1, 3)
    centres = (idx + 0.5) * d + rng.uniform(-0.005, 0.005, idx.shape) * d
    radii = rng.uniform(0.49, 0.51, len(idx)) * d
    ng = radii.size
    mat = material("limestone")
    mass = mat.density * 4 / 3 * math.pi * radii ** 3
    grains = [{"name": f"g{k}", "radius": float(r), "mass": float(m),
               "inertia_scalar": 0.4 * float(m) * float(r) ** 2, "free": True,
               "material": mat} for k, (r, m) in enumerate(zip(radii, mass))]
    setup = dem.contact_setup(grains, [], 3, 0, "none", 20, 1.0)
    table = rigid.new_body_table(ng)
    table["centre"][:] = centres
    table["mass"][:] = mass
    table["inertia"][:] = np.eye(3)[None] * (0.4 * mass * radii ** 2)[:, None, None]
    table["rigid"][:] = 1
    table["free"][:] = 1
    table["vel"][:] = rng.normal(0, 0.01, (ng, 3))
    table["angmom"][:] = rigid.angular_momentum(table["quat"], table["inertia"], table["omega"])
    state = State({"pos": np.zeros((0, 3))}, bodies=table)
    lo, hi = np.zeros(3), np.full(3, side)
    c = dem.Contacts(setup, state, lo, hi, np.ones(3, dtype=np.bool_), 3)
    return c, state, setup


def time_dry(n, threads, substeps=200):
    numba.set_num_threads(threads)
    c, state, setup = dry_setup(n)
    b = state.bodies
    ng = c.ng
    inv_inertia = np.linalg.inv(b["inertia"])
    held = np.zeros((ng, 3))
    moving = np.ones(ng, np.uint8)
    wall = np.zeros((0, 3))
    h = c.dt_contact
    c.evaluate(0.0, wall)
    c.advance(20, h, b["free"], moving, inv_inertia, b["mass"], held, held, wall, wall)  # warm
    builds0 = c.n_builds
    t0 = time.perf_counter()
    c.advance(substeps, h, b["free"], moving, inv_inertia, b["mass"], held, held, wall, wall)
    seconds = (time.perf_counter() - t0) / substeps
    contacts = int(b["contact_count"].sum()) // 2
    return {"grains": ng, "threads": threads, "substep_s": seconds,
            "per_grain_ns": seconds / ng * 1e9,
            "contacts": contacts, "per_contact_ns": seconds / max(contacts, 1) * 1e9,
            "candidate_pairs": int(b["pair_partner"].size),
            "list_rebuilds": c.n_builds - builds0, "dt_contact": h}


def fluid_scene(contacts):
    from sphdem import Box as FBox, Fluid, Scene, Tank
    from sphdem.bodies.shapes import Disk
    dp, r = 0.002, 0.01
    s = Scene(dim=2, dp=dp, gravity=(0, 0, -9.81), fluid=Fluid(nu=1e-4))
    s.add_fluid(FBox((0, 0, 0), (0.6, 0, 0.15)))
    s.add_wall(Tank((0, 0, 0), (0.6, 0, 0.25)), name="tank")
    for k in range(25):
        s.add_grain(Disk(r), material="limestone",
                    position=(0.015 + k * 0.0225, 0, r * (1 + 1e-4)), name=f"g{k}")
    s.contacts = contacts
    s.t_end = 1.0
    return s


def time_fluid(rounds=3, steps=60):
    from sphdem.build import build
    from sphdem.stepper import Stepper
    steppers = {}
    for name in ("hertz_mindlin", "none"):
        params, state, _ = build(fluid_scene(name))
        st = Stepper(params, state)
        for _ in range(5):
            st.step()
        steppers[name] = st
    times = {k: [] for k in steppers}
    for _ in range(rounds):
        for name, st in steppers.items():
            sub0 = st.bodies.contacts.substeps if st.bodies.contacts else 0
            t0 = time.perf_counter()
            for _ in range(steps):
                st.step()
            times[name].append((time.perf_counter() - t0) / steps)
    st = steppers["hertz_mindlin"]
    return {"step_s_contacts": min(times["hertz_mindlin"]), "step_s_none": min(times["none"]),
            "overhead": min(times["hertz_mindlin"]) / min(times["none"]) - 1.0,
            "substeps_per_step": st.bodies.contacts.substeps / st.state.step,
            "dt_sph": st.last_dt, "dt_contact": st.bodies.contacts.dt_contact,
            "n_particles": st.state.n}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--part", default="all", choices=("dry", "fluid", "all"))
    ap.add_argument("--grains", default="1000,10000,100000")
    ap.add_argument("--threads", default="1,2")
    args = ap.parse_args()
    out = {"machine": f"{os.cpu_count()} cores", "dry": [], "fluid": None}
    if args.part in ("dry", "all"):
        for n in (int(x) for x in args.grains.split(",")):
            for t in (int(x) for x in args.threads.split(",")):
                row = time_dry(n, t)
                out["dry"].append(row)
                print(json.dumps(row), flush=True)
    if args.part in ("fluid", "all"):
        numba.set_num_threads(1)
        out["fluid"] = time_fluid()
        print(json.dumps(out["fluid"]))
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with open(os.path.join(HERE, "results", "contacts.json"), "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
