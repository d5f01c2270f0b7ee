"""Command line: ``python -m nao_com_ik_ros solve ...`` and ``... bench``.

``solve`` prints the leg joint table in degrees laid out like the paper's Table 1 and
the COM error after each pass, or with ``--json`` one JSON object (SI units). Exit 0
when a result is printed (converged, unreachable or out of passes), 2 on invalid input.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Optional, Sequence

from .exceptions import InvalidInputError
from .model import LEG_JOINT_NAMES, MODEL_VERSIONS
from .solver import ComIkResult, ComIkSolver
from .solver.paper_cases import PAPER_CASES, paper_to_w

PAPER_HELP = (
    "take a paper input (section 5) mapped into W: a paper (x, y, z, α, β, γ, d) in mm is the "
    "W target COM (y, −(x+d), z) mm with yaw=α, pitch=−β, roll=γ and ankle distance d; "
    "'all' solves A–E side by side")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nao_com_ik", description=(
        "Centre-of-mass inverse kinematics for NAO in double support (Wang & Ou). "
        "W: origin at the left ankle, x forward, y left, z up; right ankle at (0, −d, 0)."))
    sub = parser.add_subparsers(dest="command", required=True)
    solve = sub.add_parser("solve", help="solve one COM target (or the paper's cases)")
    solve.add_argument("--com", nargs=3, type=float, metavar=("X", "Y", "Z"),
                       help="target COM in W (m)")
    solve.add_argument("--rpy", nargs=3, type=float, metavar=("ROLL", "PITCH", "YAW"),
                       default=None, help="torso orientation in W (rad), R = Rz·Ry·Rx; default 0 0 0")
    solve.add_argument("--ankle-distance", type=float, metavar="D", default=None,
                       help="distance between the ankle joints (m); default 0.1")
    solve.add_argument("--paper", choices=[*PAPER_CASES, "all"], help=PAPER_HELP)
    solve.add_argument("--model", choices=MODEL_VERSIONS, default="v50", help="NAO version")
    solve.add_argument("--hip-yaw-pitch", type=float, default=0.0, metavar="A",
                       help="fixed HipYawPitch (rad)")
    solve.add_argument("--tolerance", type=float, default=5e-4, metavar="T", help="COM tolerance (m)")
    solve.add_argument("--max-iterations", type=int, default=50, metavar="N", help="pass budget")
    solve.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    solve.add_argument("--plot", metavar="FILE.png",
                       help="write the COM error against passes (log scale) to a PNG")
    solve.add_argument("--figure", metavar="FILE.png",
                       help="write the solved posture (front, side, top views) to a PNG")
    bench = sub.add_parser("bench", help="benchmark the solver on this machine")
    bench.add_argument("--model", choices=MODEL_VERSIONS, default="v40")
    bench.add_argument("--targets", type=int, default=200, help="random reachable targets (single solves)")
    bench.add_argument("--batch", type=int, default=20000, help="targets in the batch run")
    bench.add_argument("--seed", type=int, default=1)
    return parser


def result_to_json(result: ComIkResult) -> dict:
    """The JSON form of a result (SI units)."""
    return {
        "status": result.status.value, "reason": result.reason,
        "iterations": result.iterations, "com_error": result.com_error,
        "com": [float(v) for v in result.com], "error_history": list(result.error_history),
        "joint_positions": dict(result.joint_positions),
        "torso_position": [float(v) for v in result.torso_position],
        "foot_yaw": list(result.foot_yaw), "model": result.model,
        "binding_joint": result.binding_joint, "target": [float(v) for v in result.target],
        "torso_rpy": list(result.torso_rpy), "ankle_distance": result.ankle_distance,
    }


def _degrees(radians: float, digits: int = 2) -> float:
    """Degrees rounded for display, without printing −0.00."""
    return round(math.degrees(radians), digits) + 0.0


def format_table(results: dict[str, ComIkResult]) -> str:
    """Leg angles in degrees, one column per case, rows as in the paper's Table 1."""
    names = list(results)
    width = max(9, *(len(n) for n in names))
    lines = [f"{'joint':<14}" + "".join(f"{n:>{width + 2}}" for n in names)]
    rows = ["HipYawPitch"] + [n for n in LEG_JOINT_NAMES if not n.endswith("HipYawPitch")]
    for row in rows:
        key = "LHipYawPitch" if row == "HipYawPitch" else row
        lines.append(f"{row:<14}" + "".join(
            f"{_degrees(r.joint_positions[key]):>{width + 2}.2f}" for r in results.values()))
    lines.append(f"{'foot yaw L/R':<14}" + "".join(
        f"{'%.1f/%.1f' % tuple(_degrees(v, 1) for v in r.foot_yaw):>{width + 2}}" for r in results.values()))
    return "\n".join(lines)


def format_result(label: str, result: ComIkResult) -> str:
    t = result.target * 1e3
    history = "  ".join(f"{e * 1e3:.3f}" for e in result.error_history)
    return "\n".join([
        f"[{label}] target COM ({t[0]:.1f}, {t[1]:.1f}, {t[2]:.1f}) mm, torso rpy "
        f"({', '.join(f'{_degrees(a, 1):.1f}' for a in result.torso_rpy)})°, ankle distance "
        f"{result.ankle_distance * 1e3:.1f} mm, model {result.model}",
        f"[{label}] status {result.status.value}: {result.reason}",
        f"[{label}] COM error after each pass (mm): {history}",
    ])


def _requests(args: argparse.Namespace) -> dict[str, tuple]:
    if args.paper:
        for flag, value in (("--com", args.com), ("--rpy", args.rpy), ("--ankle-distance", args.ankle_distance)):
            if value is not None:
                raise InvalidInputError(flag, "the paper's cases fix it: give either it or --paper")
        cases = PAPER_CASES if args.paper == "all" else {args.paper: PAPER_CASES[args.paper]}
        return {f"case {k}": paper_to_w(c) for k, c in cases.items()}
    if args.com is None:
        raise InvalidInputError("--com", "required (or use --paper)")
    rpy = tuple(args.rpy) if args.rpy is not None else (0.0, 0.0, 0.0)
    d = args.ankle_distance if args.ankle_distance is not None else 0.1
    return {"target": (tuple(args.com), rpy, d)}


def _solve(args: argparse.Namespace) -> int:
    solver = ComIkSolver(model=args.model, tolerance=args.tolerance,
                         max_iterations=args.max_iterations, hip_yaw_pitch=args.hip_yaw_pitch)
    results = {label: solver.solve(com=com, torso_rpy=rpy, ankle_distance=d)
               for label, (com, rpy, d) in _requests(args).items()}
    if args.json:
        if len(results) == 1:
            print(json.dumps(result_to_json(next(iter(results.values())))))
        else:
            print(json.dumps({label: result_to_json(r) for label, r in results.items()}))
    else:
        print(format_table(results))
        print()
        for label, r in results.items():
            print(format_result(label, r))
    if args.plot or args.figure:
        from . import visualization  # matplotlib only when a figure is asked for

        if args.plot:
            visualization.plot_convergence(results, args.plot, tolerance=solver.tolerance)
        if args.figure:
            visualization.plot_posture(solver, results, args.figure)
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "bench":
            from .benchmark import run_benchmark

            run_benchmark(model=args.model, targets=args.targets, batch=args.batch, seed=args.seed)
            return 0
        return _solve(args)
    except InvalidInputError as error:
        print(f"nao_com_ik: invalid input: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
