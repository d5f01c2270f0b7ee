"""What looking at the robot costs the nodes: building ~/markers, the floating base, the URDF.

    python -m nao_com_ik_ros.bench.view_benchmark [--repeats 2000]

Prints per call (median and p99, ms) the simulator's scene (FK, stick figure, soles) and the
com_ik scene, each turned into a visualization_msgs/MarkerArray, the torso pose in W that
the floating base on /tf is sent from, and writing the URDF. The variants are measured
interleaved in one process, so a busy machine slows them alike.
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def _ms(samples: list[float]) -> str:
    a = 1000.0 * np.asarray(samples)
    return f"median {np.median(a):.3f} ms  p99 {np.percentile(a, 99):.3f} ms"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args(argv)

    from builtin_interfaces.msg import Time

    from ..model import load_model
    from ..model.urdf_export import urdf_from_model
    from ..nodes.com_ik_controller import ComIkController
    from ..nodes.scene import controller_scene, sim_scene, sim_torso_pose
    from ..nodes.simulated_nao import SimulatedNao
    from ..ros.markers import marker_array

    sim = SimulatedNao()
    controller = ComIkController()
    controller.tick()
    stamp = Time()
    cases = {
        "nao_sim scene -> MarkerArray": lambda: marker_array(sim_scene(sim), stamp, "support", 0.6),
        "com_ik scene -> MarkerArray": lambda: marker_array(controller_scene(controller), stamp, "support", 0.6),
        "torso pose in W (floating base)": lambda: sim_torso_pose(sim),
        "URDF of the model (once at start-up)": lambda: urdf_from_model(load_model("v50")),
    }
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeats):
        for name, case in cases.items():
            started = time.perf_counter()
            case()
            samples[name].append(time.perf_counter() - started)
    print(f"view costs per call, {args.repeats} repeats interleaved:")
    for name, values in samples.items():
        print(f"  {name:38s} {_ms(values)}")
    array = marker_array(sim_scene(sim), stamp, "support", 0.6)
    print(f"  nao_sim MarkerArray: {len(array.markers)} markers; com_ik: "
          f"{len(marker_array(controller_scene(controller), stamp, 'support', 0.6).markers)}; "
          f"URDF {len(urdf_from_model(load_model('v50')))} characters")
    controller.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
