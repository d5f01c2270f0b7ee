"""Regenerate the README's figures: ``python -m nao_com_ik_ros.visualization.make_figures OUTDIR``.

Writes into OUTDIR (``make figures`` uses ``docs/figures``):

- ``convergence_paper_cases.png``: COM error per pass for the paper's cases A–E (Fig. 4);
- ``posture_case_A.png``: case A's posture (reachable);
- ``posture_case_D.png``: case D's posture (unreachable: NAO's ankle-roll limit binds);
- ``posture_single_support.png``: a single-support posture (planted feet, standing on the
  left foot, the right foot lifted 20 mm) with its support polygon;
- ``closed_loop_demo.png``: one pass of the closed-loop demo (``make run --once``): the
  com_ik and nao_sim nodes on rclpy, the robot simulated by MuJoCo. With ``--closed-loop
  offline`` (or when the demo cannot run) the same controller and the kinematic simulated
  robot run in one process on a simulated clock instead, and the figure says so;
- ``closed_loop_support.png``: the same physics run's centre of pressure and COM
  projection against the support polygon (only when the run recorded a CoP).

Solver settings are the CLI's defaults (tolerance 0.5 mm, 50 passes, HipYawPitch 0).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Optional, Sequence

from ..model import MODEL_VERSIONS
from .recording import ClosedLoopRecording
from ..solver import ComIkSolver
from ..solver.paper_cases import PAPER_CASES, paper_to_w

CONVERGENCE = "convergence_paper_cases.png"
POSTURES = {"A": "posture_case_A.png", "D": "posture_case_D.png"}
CLOSED_LOOP = "closed_loop_demo.png"
SINGLE_SUPPORT = "posture_single_support.png"
SUPPORT = "closed_loop_support.png"


def paper_results(model: str = "v50") -> tuple[ComIkSolver, dict]:
    """The solver and its results for the paper's cases A–E (labels "case A" ...)."""
    solver = ComIkSolver(model=model)
    results = {}
    for name, case in PAPER_CASES.items():
        com, rpy, d = paper_to_w(case)
        results[f"case {name}"] = solver.solve(com=com, torso_rpy=rpy, ankle_distance=d)
    return solver, results


def single_support_result(solver: ComIkSolver):
    """Standing on the left foot, the right foot lifted 20 mm, feet planted (yaw 0)."""
    return solver.solve((0.01, -0.01, 0.21), (0.0, 0.05), feet="planted", support="left",
                        other_ankle=(0.0, -0.1, 0.02))


def make_stance_figures(outdir: os.PathLike | str, model: str = "v50") -> list[Path]:
    """Write ``posture_single_support.png`` into ``outdir`` (``main`` calls it after
    :func:`make_figures`); returns its path."""
    from . import plot_posture

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    solver = ComIkSolver(model=model)
    path = out / SINGLE_SUPPORT
    plot_posture(solver, {"single support (left), right foot lifted 20 mm": single_support_result(solver)}, path)
    return [path]


def demo_recording(model: str = "v50"):
    """One pass of the closed-loop demo (``demo_commander --once``); returns its recording."""
    from .. import demo_commander

    recording = ClosedLoopRecording(model=model)
    code = demo_commander.main(["--once", "--model", model], recording=recording)
    if not recording.t:
        raise RuntimeError(f"the demo recorded nothing (exit code {code})")
    if code != 0:
        print(f"make_figures: the demo exited with {code}; plotting what it recorded",
              file=sys.stderr)
    return recording, "make run (demo_commander --once): com_ik + nao_sim nodes on rclpy"


def offline_recording(model: str = "v50"):
    """The demo's targets run in-process on a simulated clock (no middleware)."""
    from ..demo_commander import demo_targets
    from .offline_loop import record_closed_loop

    recording = record_closed_loop(demo_targets(), model=model, hold=0.8)
    return recording, recording.source


def make_figures(outdir: os.PathLike | str, model: str = "v50", closed_loop: str = "demo") -> list[Path]:
    """Write the figures into ``outdir``; returns their paths."""
    from . import plot_closed_loop, plot_convergence, plot_posture

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    solver, results = paper_results(model)
    written = [out / CONVERGENCE]
    plot_convergence(results, written[0], tolerance=solver.tolerance)
    for case, name in POSTURES.items():
        written.append(out / name)
        plot_posture(solver, {f"case {case}": results[f"case {case}"]}, written[-1])
    if closed_loop == "demo":
        try:
            recording, source = demo_recording(model)
        except Exception as exc:  # noqa: BLE001  (no middleware here: still make the figure)
            print(f"make_figures: the demo could not run ({type(exc).__name__}: {exc}); "
                  "using the in-process closed loop instead", file=sys.stderr)
            recording, source = offline_recording(model)
    else:
        recording, source = offline_recording(model)
    written.append(out / CLOSED_LOOP)
    plot_closed_loop(recording, written[-1], model=model, source=source)
    if recording.cop:
        from .support_plot import plot_support

        written.append(out / SUPPORT)
        plot_support(recording, written[-1], model=model)
    return written


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nao_com_ik_ros.visualization.make_figures",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("outdir", nargs="?", default="docs/figures", help="output folder")
    parser.add_argument("--model", choices=MODEL_VERSIONS, default="v50")
    parser.add_argument("--closed-loop", choices=("demo", "offline"), default="demo",
                        help="demo: run the nodes on rclpy as make run does; "
                             "offline: controller and simulated robot in-process")
    args = parser.parse_args(argv)
    for path in make_figures(args.outdir, args.model, args.closed_loop) + make_stance_figures(args.outdir, args.model):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
