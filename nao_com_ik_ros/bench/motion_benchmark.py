"""Motion planning figures: planning time per target, duration against T*, and MuJoCo's
verdict on the issue's random step targets (falls, lifts, CoP margin, COM error).

Run: ``python -m nao_com_ik_ros.bench.motion_benchmark [--targets 30] [--seed 3]``.
"""
from __future__ import annotations

import argparse
import math
import platform
import time

import numpy as np

from ..model import UPPER_BODY_JOINT_NAMES
from ..motion import ReferenceState
from ..motion.path_ik import solver_request
from ..motion.support_sequence import plan_stance_change
from ..sim.servo_model import STAND_POSTURE
from ..solver import ComIkSolver
from ..solver.stance_spec import StanceSpec
from ..solver.support_polygon import planted_stance_polygon, signed_distance

UPPER = {n: STAND_POSTURE.get(n, 0.0) for n in UPPER_BODY_JOINT_NAMES}
DOUBLE = StanceSpec("planted", "double", (0.0, -0.1, 0.0), 0.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=30)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--hold", type=float, default=1.0, help="s held at each target")
    args = parser.parse_args(argv)
    from ..sim.physics_nao import PhysicsNao, PhysicsSettings

    solver = ComIkSolver(model="v50", tolerance=1e-5)
    rng = np.random.default_rng(args.seed)
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    sim.step(0.2)
    state, result = ReferenceState.at_rest(sim.measured_com()), None
    plan_times, ratios, durations, bindings, errors = [], [], [], {}, []
    cop_min, lifts, falls = math.inf, 0, 0
    polygon = planted_stance_polygon("double", (0.0, -0.1, 0.0), 0.0, "v50")
    for _ in range(args.targets):
        target = np.array((rng.uniform(-0.02, 0.05), rng.uniform(-0.08, -0.02), rng.uniform(0.175, 0.225)))
        rpy = (rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.15))
        started = time.perf_counter()
        motion = plan_stance_change(solver, state, DOUBLE, DOUBLE, target, rpy, initial=result, upper_body=UPPER)
        plan_times.append(time.perf_counter() - started)
        report = motion.segments[-1].report
        durations.append(motion.duration)
        bindings[report["binding"]] = bindings.get(report["binding"], 0) + 1
        if report["binding"] == "zmp":
            ratios.append(report["ratio_to_t_star"])
        for k in range(1, int(math.ceil((motion.duration + args.hold) / 0.01)) + 1):
            ref = motion.at(k * 0.01)
            result = solver.solve(com=tuple(ref.com), initial=result, upper_body=UPPER, max_iterations=10,
                                  **solver_request(ref.stance, ref.torso_rpy))
            sim.set_targets(result.joint_positions)
            sim.step(0.01)
            cop = sim.cop()
            cop_min = min(cop_min, -math.inf if cop is None else signed_distance(cop[:2], polygon))
            lifts += bool(sim.lifted_feet())
        falls += sim.fallen is not None
        errors.append(float(np.linalg.norm(sim.measured_com() - target)))
        state = motion.segments[-1].end_state()
    ms = np.array(plan_times) * 1e3
    print(f"host: {platform.node()} {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"{args.targets} random step targets (seed {args.seed}), planted double support d = 0.1 m, V5.0")
    print(f"planning time per target: median {np.median(ms):.2f} ms, p99 {np.percentile(ms, 99):.2f} ms, "
          f"max {ms.max():.2f} ms")
    print(f"durations: median {np.median(durations):.3f} s, max {max(durations):.3f} s; bound that set them: "
          + ", ".join(f"{k} {v}" for k, v in sorted(bindings.items())))
    if ratios:
        print(f"T/T* where the ZMP binds ({len(ratios)}): median {np.median(ratios):.2f}, max {max(ratios):.2f}")
    print(f"MuJoCo: falls {falls}, ticks with a weight-bearing foot lifted {lifts}, CoP margin min "
          f"{cop_min * 1e3:.1f} mm, COM error after {args.hold:g} s hold: max {max(errors) * 1e3:.3f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
