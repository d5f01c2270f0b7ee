"""``python -m nao_com_ik_ros plan``: plan a COM motion and print it (``--json``) or draw it
(``--plot``)."""
from __future__ import annotations

import argparse
import json

from .solver.stance_spec import stance_spec


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", choices=("v33", "v40", "v50"), default="v50")
    parser.add_argument("--from", dest="start", nargs=3, type=float, metavar=("X", "Y", "Z"),
                        default=(0.012, -0.05, 0.22), help="start COM (m, W), at rest")
    parser.add_argument("--from-rpy", nargs=2, type=float, default=(0.0, 0.0), metavar=("ROLL", "PITCH"))
    parser.add_argument("--target", nargs=3, type=float, metavar=("X", "Y", "Z"), help="target COM (m, W)")
    parser.add_argument("--rpy", nargs=2, type=float, default=(0.0, 0.0), metavar=("ROLL", "PITCH"),
                        help="target torso roll and pitch (rad; planted feet: the yaw is solved)")
    parser.add_argument("--waypoint", nargs=6, type=float, action="append", metavar=("T", "X", "Y", "Z", "R", "P"),
                        help="a timed waypoint instead of a target (s, m, rad); repeat")
    parser.add_argument("--ankle-distance", type=float, default=0.1, help="m, the stance now")
    parser.add_argument("--support", choices=("double", "left", "right"), default="double",
                        help="the support to go to (a weight shift and lift are sequenced)")
    parser.add_argument("--other-ankle", nargs=3, type=float, metavar=("X", "Y", "Z"),
                        help="the other ankle to go to (m, in the new support's W)")
    parser.add_argument("--zmp-margin", type=float, default=0.01)
    parser.add_argument("--velocity-fraction", type=float, default=0.5)
    parser.add_argument("--max-com-speed", type=float, default=0.0)
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    parser.add_argument("--plot", metavar="FILE.png", help="COM and ZMP from above, joint speeds over time")


def run(args: argparse.Namespace) -> int:
    from .motion.limits import MotionLimits
    from .motion.plan_api import plan_motion

    limits = MotionLimits(zmp_margin=args.zmp_margin, velocity_fraction=args.velocity_fraction,
                          max_com_speed=args.max_com_speed).validate()
    stance = stance_spec("planted", "double", ankle_distance=args.ankle_distance)
    new_stance = stance_spec("planted", args.support, ankle_distance=args.ankle_distance,
                             other_ankle=args.other_ankle)
    waypoints = None
    if args.waypoint:
        waypoints = [(w[0], w[1:4], w[4:6]) for w in args.waypoint]
    plan = plan_motion(args.model, start_com=args.start, start_rpy=args.from_rpy, target=args.target,
                       torso_rpy=args.rpy, waypoints=waypoints, stance=stance, new_stance=new_stance, limits=limits)
    if args.json:
        print(json.dumps(plan.to_json()))
    else:
        print(f"motion of {plan.duration:.3f} s, {len(plan.times)} samples at 100 Hz")
        for s in plan.to_json()["segments"]:
            ratio = f", T/T* {s['ratio_to_t_star']:.2f}" if s["ratio_to_t_star"] else ""
            print(f"  {s['kind']:<5} {s['support']:<6} {s['duration']:.3f} s (set by {s['binding']}{ratio})")
        print(f"min ZMP margin {1e3 * plan.zmp_margin.min():.1f} mm, min static margin "
              f"{1e3 * plan.support_margin.min():.1f} mm, fastest joint "
              f"{(abs(plan.joint_velocities) / plan.velocity_limits).max():.2f} of its limit")
    if args.plot:
        from .visualization.motion_plot import plot_motion_plan

        plot_motion_plan(plan, args.plot, limits.velocity_fraction)
        if not args.json:
            print(f"plot written to {args.plot}")
    return 0
