"""Regenerate the README's pictures, docs/images/*.png, from the default run.

    python docs/make_images.py [RESULTS_DIR]

RESULTS_DIR (default ``results/demo``, what ``make demo`` writes) must hold the default
scenario's results; if it holds no ``trajectory.npz`` the default scenario is run into it
first. The script copies one of the run's plots and renders one frame of its animation
(the scene of ``animation.gif``, same view, at a higher resolution) from
``trajectory.npz``:

- docs/images/base.png: the free-floating base's drift and attitude change;
- docs/images/animation_frame.png: the scene at t = 6.5 s.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np

import coopdyn as cd
from coopdyn.cli.run import run_scenario
from coopdyn.cli.scenario import load_scenario
from coopdyn.viz import render_frame

IMAGES = Path(__file__).resolve().parent / "images"
PLOT = "base.png"
FRAME_TIME = 6.5        # s


def main(argv: list[str]) -> int:
    results = Path(argv[0] if argv else "results/demo")
    scenario = load_scenario()                       # the default scenario
    if not (results / "trajectory.npz").exists():
        print(f"{results}: no trajectory.npz; running the default scenario into it")
        run_scenario(scenario, results)
    traj = cd.Trajectory.load(results / "trajectory.npz")
    if traj.meta.get("system") != scenario.system.name or not traj.ok:
        raise SystemExit(f"{results}: not a finished run of the default scenario")
    IMAGES.mkdir(exist_ok=True)
    shutil.copyfile(results / PLOT, IMAGES / PLOT)
    row = int(np.argmin(np.abs(traj.t - FRAME_TIME)))
    render_frame(scenario.system, traj, row, IMAGES / "animation_frame.png", dpi=120,
                 **scenario.spec.outputs.gif.view_kwargs())
    for name in (PLOT, "animation_frame.png"):
        print(f"wrote {IMAGES / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
