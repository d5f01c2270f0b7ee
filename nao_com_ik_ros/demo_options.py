"""The command line of the ``make run`` demo (``python -m nao_com_ik_ros.demo_commander``)."""
from __future__ import annotations

import argparse
from typing import Optional, Sequence

REACHED_MM = 0.5  #: a target counts as reached when the measured COM is this close


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m nao_com_ik_ros.demo_commander",
        description="The closed-loop demo behind make run: COM targets in, the simulated NAO follows.",
        epilog="Paper case mapping: paper (x, y, z, alpha, beta, gamma, d) mm -> "
               "W target (y, -(x + d), z) mm, yaw = alpha, pitch = -beta, roll = gamma.")
    parser.add_argument("--once", action="store_true",
                        help="run the sequence once; exit 0 when every reachable target was reached "
                             f"within {REACHED_MM} mm (and every unreachable one reported), else 1")
    parser.add_argument("--plot", metavar="FILE.png", help="write a time plot of the run")
    parser.add_argument("--external", action="store_true",
                        help="do not start the nodes: command com_ik/nao_sim already running")
    parser.add_argument("--domain-id", type=int, default=None,
                        help="ROS domain id (default: a random one in 1..101; with --external, ROS_DOMAIN_ID)")
    parser.add_argument("--model", default="v50", help="NAO model for the started nodes (v33/v40/v50)")
    parser.add_argument("--timeout", type=float, default=10.0,
                        help="s allowed per target after its transition")
    parser.add_argument("--dwell", type=float, default=0.3, help="s to hold a reached target")
    parser.add_argument("--ramp", type=float, default=0.0,
                        help="s of minimum-jerk transition the commander itself streams from one "
                             "target to the next, at least (longer for big changes), for com_ik with "
                             "motion:=direct; 0 (default): each target sent as it is, com_ik's smooth "
                             "motion plans the way")
    parser.add_argument("--only", metavar="NAMES",
                        help="comma-separated subset of the targets, e.g. 'stand,paper A,paper D'")
    return parser.parse_args(argv)
