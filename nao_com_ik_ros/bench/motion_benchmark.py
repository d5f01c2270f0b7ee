"""Motion planning figures: planning time per target, duration against T*, MuJoCo's
verdict on random step targets (falls, lifts, CoP margin, COM error), and how far com_ik's
smooth reference lags behind a stream of targets.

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


def stream_lag(period: float, rate: float = 100.0, per_tick: int = 10) -> tuple[float, float]:
    """com_ik's controller (smooth motion, no ROS) on the servo model, commanded ``per_tick``
    targets a tick along an ellipse (10 mm by 15 mm about (0.01, −0.05, 0.21) m) once per
    ``period`` s for three periods: the reference's distance (m) behind the newest target,
    median and max over the last two periods, and the time lag (s) that makes at the speed."""
    from ..model import load_model
    from ..nodes.com_ik_controller import ComIkController, ComIkSettings
    from ..sim.servo_model import ServoModel

    controller = ComIkController(ComIkSettings(rate=rate))
    servos = ServoModel(load_model("v50"), 0.03, initial=STAND_POSTURE)
    controller.start()

    def tick() -> None:
        measured = servos.position_dict()
        controller.measured_joint_state(list(measured), list(measured.values()))
        started = time.perf_counter()
        out = controller.tick(plan=False)  # as the node: the command first, then the planning's share
        if out.joint_positions is not None:
            servos.command(out.joint_positions)
        controller.plan_motion(time.perf_counter() - started, share_of_period=True)
        servos.step(1.0 / rate)

    def on_ellipse(phase: float) -> np.ndarray:
        return np.array((0.01 + 0.01 * math.cos(phase), -0.05 + 0.015 * math.sin(phase), 0.21))

    try:
        controller.command_target("support", tuple(on_ellipse(0.0)))
        for _ in range(int(2 * rate)):
            tick()
        ticks, lags = int(3 * period * rate), []
        for k in range(ticks):
            for j in range(per_tick):
                target = on_ellipse(2 * math.pi * (k * per_tick + j) / (per_tick * rate * period))
                controller.command_target("support", tuple(target))
            tick()
            if k >= ticks // 3:
                lags.append(float(np.linalg.norm(np.asarray(controller.reference.com) - target)))
    finally:
        controller.close()
    speed = 2 * math.pi / period * math.hypot(0.01, 0.015) / math.sqrt(2)  # rms along the ellipse
    return float(np.median(lags)), float(max(lags)), float(np.median(lags)) / speed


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
    for period in (1.0, 2.0, 4.0):
        median, worst, lag = stream_lag(period)
        print(f"a 1 kHz stream of targets round an ellipse in {period:g} s: the reference {median * 1e3:.1f} mm "
              f"behind the newest (max {worst * 1e3:.1f} mm), about {lag * 1e3:.0f} ms at its speed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
