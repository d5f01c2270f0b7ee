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
from .solver.stances.stance_spec import FEET_MODES, SUPPORT_MODES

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
    solve.add_argument("--rpy", nargs="+", type=float, metavar="ANGLE", default=None,
                       help="torso orientation in W (rad), R = Rz·Ry·Rx: ROLL PITCH YAW; with --feet "
                            "planted ROLL PITCH (the yaw is solved); default 0s")
    solve.add_argument("--ankle-distance", type=float, metavar="D", default=None,
                       help="distance between the ankle joints (m): the other ankle at (0, -D, 0) "
                            "((0, +D, 0) with --support right); default 0.1")
    solve.add_argument("--feet", choices=FEET_MODES, default="free",
                       help="free: the paper's (torso yaw given, each foot's yaw an output); planted: "
                            "each foot's yaw fixed (support foot 0, other --other-foot-yaw), torso yaw "
                            "and HipYawPitch solved")
    solve.add_argument("--support", choices=SUPPORT_MODES, default="double",
                       help="double: both soles bear weight, W at the left ankle; left/right: single "
                            "support, W at that ankle, the other foot swings at --other-ankle")
    solve.add_argument("--other-ankle", nargs=3, type=float, metavar=("X", "Y", "Z"), default=None,
                       help="the other ankle in W (m) instead of --ankle-distance: a step stance "
                            "(z = 0) or, in single support, the swing foot (z >= 0)")
    solve.add_argument("--other-foot-yaw", type=float, metavar="A", default=None,
                       help="planted: the other foot's yaw about W's z (rad); default 0")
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
    from .plan_command import add_arguments as plan_arguments

    plan_arguments(sub.add_parser("plan", help="plan a ZMP- and speed-bounded COM motion"))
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
        "feet": getattr(result, "feet", "free"), "support": getattr(result, "support", "double"),
        "other_ankle": [float(v) for v in getattr(result, "other_ankle", (0.0, -result.ankle_distance, 0.0))],
        "other_foot_yaw": getattr(result, "other_foot_yaw", None),
        "support_polygon": [[float(x), float(y)] for x, y in result.support_polygon]
        if hasattr(result, "support_polygon") else None,
        "support_margin": float(result.support_margin) if hasattr(result, "support_margin") else None,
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
    lines.append(f"{'torso yaw':<14}" + "".join(
        f"{_degrees(r.torso_rpy[2]):>{width + 2}.2f}" for r in results.values()))
    if all(hasattr(r, "support_margin") for r in results.values()):
        lines.append(f"{'margin (mm)':<14}" + "".join(
            f"{r.support_margin * 1e3:>{width + 2}.1f}" for r in results.values()))
    return "\n".join(lines)


def format_result(label: str, result: ComIkResult) -> str:
    t = result.target * 1e3
    history = "  ".join(f"{e * 1e3:.3f}" for e in result.error_history)
    return "\n".join([
        f"[{label}] target COM ({t[0]:.1f}, {t[1]:.1f}, {t[2]:.1f}) mm, torso rpy "
        f"({', '.join(f'{_degrees(a, 1):.1f}' for a in result.torso_rpy)})°, ankle distance "
        f"{result.ankle_distance * 1e3:.1f} mm, model {result.model}" + _stance_text(result),
        f"[{label}] status {result.status.value}: {result.reason}",
        f"[{label}] COM error after each pass (mm): {history}",
    ])


def _stance_text(result: ComIkResult) -> str:
    """The stance of a result, for the summary line (nothing for the paper's own stance)."""
    feet, support = getattr(result, "feet", "free"), getattr(result, "support", "double")
    other = getattr(result, "other_ankle", None)
    text = ""
    if feet != "free" or support != "double" or (other is not None and (other[0] != 0.0 or other[2] != 0.0)):
        o = [round(v * 1e3, 1) for v in other]
        text = f", feet {feet}, support {support}, other ankle ({o[0]}, {o[1]}, {o[2]}) mm"
    if hasattr(result, "support_margin"):
        text += f", static stability margin {result.support_margin * 1e3:.1f} mm"
    return text


def _requests(args: argparse.Namespace) -> dict[str, tuple]:
    """label → (com, torso_rpy, stance keywords of :meth:`ComIkSolver.solve`)."""
    if args.paper:
        for flag, value in (("--com", args.com), ("--rpy", args.rpy), ("--ankle-distance", args.ankle_distance),
                            ("--other-ankle", args.other_ankle), ("--other-foot-yaw", args.other_foot_yaw)):
            if value is not None:
                raise InvalidInputError(flag, "the paper's cases fix it: give either it or --paper")
        if args.feet != "free" or args.support != "double":
            raise InvalidInputError("--feet" if args.feet != "free" else "--support",
                                    "the paper's cases are free feet in double support")
        cases = PAPER_CASES if args.paper == "all" else {args.paper: PAPER_CASES[args.paper]}
        return {f"case {k}": (com, rpy, {"ankle_distance": d}) for k, (com, rpy, d) in
                ((k, paper_to_w(c)) for k, c in cases.items())}
    if args.com is None:
        raise InvalidInputError("--com", "required (or use --paper)")
    planted = args.feet == "planted"
    if args.rpy is None:
        rpy = (0.0, 0.0) if planted else (0.0, 0.0, 0.0)
    elif planted and len(args.rpy) != 2:
        raise InvalidInputError("--rpy", f"with --feet planted give ROLL PITCH (the torso yaw is solved), "
                                         f"got {len(args.rpy)} values")
    elif not planted and len(args.rpy) != 3:
        raise InvalidInputError("--rpy", f"give ROLL PITCH YAW, got {len(args.rpy)} values")
    else:
        rpy = tuple(args.rpy)
    if args.ankle_distance is not None and args.other_ankle is not None:
        raise InvalidInputError("--other-ankle", "give either --ankle-distance or --other-ankle")
    stance = {"feet": args.feet, "support": args.support, "other_foot_yaw": args.other_foot_yaw}
    if args.other_ankle is not None:
        stance["other_ankle"] = tuple(args.other_ankle)
    else:
        stance["ankle_distance"] = args.ankle_distance if args.ankle_distance is not None else 0.1
    return {"target": (tuple(args.com), rpy, stance)}


def _solve(args: argparse.Namespace) -> int:
    solver = ComIkSolver(model=args.model, tolerance=args.tolerance,
                         max_iterations=args.max_iterations, hip_yaw_pitch=args.hip_yaw_pitch)
    results = {label: solver.solve(com, rpy, **stance)
               for label, (com, rpy, stance) in _requests(args).items()}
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
        if args.command == "plan":
            from .plan_command import run

            return run(args)
        if args.command == "bench":
            from .bench.solver_benchmark import run_benchmark

            run_benchmark(model=args.model, targets=args.targets, batch=args.batch, seed=args.seed)
            return 0
        return _solve(args)
    except InvalidInputError as error:
        print(f"nao_com_ik: invalid input: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
