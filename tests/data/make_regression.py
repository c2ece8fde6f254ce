"""Writes tests/data/regression.npz: the fluid state (by particle id) after a fixed number
of steps of four small scenes, as computed by the code before the speed work of issue 6
(commit 9a0001b, per-particle stencils over mixed fluid/wall cells). test_regression.py
checks that the optimised passes reproduce these states to round-off.

Regenerate only when the physics changes on purpose, and say so in the commit:
    python tests/data/make_regression.py [--out PATH]
"""
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)

from sphdem.build import build  # noqa: E402
from sphdem.case import apply_overrides, load_case  # noqa: E402
from sphdem.stepper import Stepper  # noqa: E402

# name: (case, overrides, steps) -- together they select every kernel variant of issue 6
SCENES = {
    "dambreak_mdbc_lind": ("dambreak_2d", {"n_width": 12, "shifting": "lind"}, 60),
    "dambreak3d_dbc_art_molteni": ("dambreak_2d", {"dim": 3, "n_width": 6, "width_3d": 0.5,
                                                   "wall": "dbc", "viscosity": "artificial",
                                                   "diffusion": "molteni", "shifting": "none"}, 30),
    "poiseuille_mdbc": ("poiseuille_2d", {"n_gap": 12}, 60),
    "couette_mdbc_moving": ("couette_2d", {"n_gap": 12}, 60),
}


def run_scene(case, sets, steps):
    module = load_case(os.path.join(ROOT, "cases", f"{case}.py"))
    scene = module.build(apply_overrides(module.PARAMS, sets))
    # the stored states fit mDBC at both force evaluations (mdbc_refit = 'step', once per
    # step with the corrector's extrapolation, came later: a different scheme)
    scene.mdbc_refit = "stage"
    params, state, _ = build(scene)
    stepper = Stepper(params, state)
    for _ in range(steps):
        stepper.step()
    fluid = state.by_pid("kind") == 0
    return {"pos": state.by_pid("pos")[fluid], "vel": state.by_pid("vel")[fluid],
            "rho": state.by_pid("rho")[fluid], "time": np.array(state.time)}


def main():
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(HERE, "regression.npz"))
    args = ap.parse_args()
    out = {}
    for name, (case, sets, steps) in SCENES.items():
        for k, v in run_scene(case, sets, steps).items():
            out[f"{name}/{k}"] = v
        print(name, "t =", float(out[f"{name}/time"]))
    np.savez_compressed(args.out, **out)


if __name__ == "__main__":
    main()
