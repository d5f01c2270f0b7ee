"""Real-time factor of the MuJoCo NAO (:class:`~.physics_nao.PhysicsNao`) on one core.

    python -m nao_com_ik_ros.bench.sim_benchmark [--seconds 10] [--models v33 v40 v50]

For each model it simulates ``--seconds`` of

* standing still (the stand posture held), and
* a moving COM: a circle of 15 mm radius in x–y at 0.5 Hz, the leg postures
  solved beforehand by :class:`~nao_com_ik_ros.ComIkSolver` at 100 Hz (so only the physics
  is timed); and the same with the solver run inside the loop, as the closed loop does,

advancing in 10 ms ticks (the node's 100 Hz) of 1 ms MuJoCo steps, and prints the
real-time factor (simulated seconds per wall-clock second), the wall time per 10 ms tick
and per MuJoCo step. MuJoCo runs single-threaded: this is one core.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

TICK = 0.01


def _machine() -> str:
    import mujoco

    from .solver_benchmark import machine_description

    return f"{machine_description()}; mujoco {mujoco.__version__}"


def _circle(start: np.ndarray, t: float) -> np.ndarray:
    w = 2 * math.pi * 0.5
    return start + 0.015 * np.array([math.sin(w * t), 1.0 - math.cos(w * t), 0.0]) * min(1.0, t)


def _measure(sim, seconds: float, targets=None, solve=None) -> tuple[float, int]:
    ticks = int(round(seconds / TICK))
    wall = 0.0
    for k in range(ticks):
        t0 = time.perf_counter()
        if solve is not None:
            sim.set_targets(solve(k))
        elif targets is not None:
            sim.set_targets(targets[k])
        sim.step(TICK)
        wall += time.perf_counter() - t0
    return wall, ticks


def run(models=("v33", "v40", "v50"), seconds: float = 10.0) -> list[dict]:
    from .. import ComIkSolver
    from ..model import UPPER_BODY_JOINT_NAMES
    from ..sim.physics_nao import PhysicsNao, PhysicsSettings
    from ..sim.servo_model import STAND_POSTURE

    upper = {n: STAND_POSTURE.get(n, 0.0) for n in UPPER_BODY_JOINT_NAMES}
    rows = []
    for version in models:
        settings = PhysicsSettings(model=version)
        steps_per_tick = int(round(TICK / settings.timestep))
        # standing
        sim = PhysicsNao(settings)
        wall, ticks = _measure(sim, seconds)
        rows.append(dict(model=version, case="standing", seconds=seconds, wall=wall, ticks=ticks,
                         steps=ticks * steps_per_tick, status=sim.status()[1]))
        # moving COM, postures solved beforehand
        solver = ComIkSolver(model=version)
        sim = PhysicsNao(settings)
        start = sim.measured_com()
        result, targets = None, []
        for k in range(int(round(seconds / TICK))):
            result = solver.solve(com=tuple(_circle(start, (k + 1) * TICK)), ankle_distance=0.1,
                                  upper_body=upper, initial=result)
            targets.append(result.joint_positions)
        wall, ticks = _measure(sim, seconds, targets=targets)
        rows.append(dict(model=version, case="moving COM", seconds=seconds, wall=wall, ticks=ticks,
                         steps=ticks * steps_per_tick, status=sim.status()[1]))
        # moving COM with the solver in the loop (what the closed loop costs on one core)
        sim = PhysicsNao(settings)
        state = {"result": None}

        def solve(k: int):
            r = solver.solve(com=tuple(_circle(start, (k + 1) * TICK)), ankle_distance=0.1,
                             upper_body=upper, initial=state["result"])
            state["result"] = r
            return r.joint_positions

        wall, ticks = _measure(sim, seconds, solve=solve)
        rows.append(dict(model=version, case="moving COM + solver", seconds=seconds, wall=wall,
                         ticks=ticks, steps=ticks * steps_per_tick, status=sim.status()[1]))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per case")
    parser.add_argument("--models", nargs="+", default=["v33", "v40", "v50"])
    args = parser.parse_args(argv)
    from ..sim.physics_nao import PhysicsSettings

    timestep = PhysicsSettings().timestep
    print(f"MuJoCo NAO real-time factor, one core: {_machine()}")
    print(f"timestep {timestep * 1e3:g} ms, ticks of {TICK * 1e3:g} ms, {args.seconds:g} s simulated per case")
    print(f"{'model':6} {'case':22} {'RTF':>7} {'ms/tick':>8} {'us/step':>8}  status")
    for row in run(tuple(args.models), args.seconds):
        rtf = row["seconds"] / row["wall"]
        print(f"{row['model']:6} {row['case']:22} {rtf:7.1f} {row['wall'] / row['ticks'] * 1e3:8.3f} "
              f"{row['wall'] / row['steps'] * 1e6:8.1f}  {row['status']}")
    print("RTF: simulated seconds per wall-clock second (> 1: faster than real time)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
