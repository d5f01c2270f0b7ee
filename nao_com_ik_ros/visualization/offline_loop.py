"""A closed-loop run without ROS or DDS, on a simulated clock (for tests and quick figures).

The same pieces as ``com_ik_node`` and ``nao_sim_driver``, wired directly: each tick the
controller (:class:`~nao_com_ik_ros.nodes.com_ik_controller.ComIkController`) reads the
simulated robot's joint angles, solves within its per-tick budget and commands the leg
joints; the simulated robot (:class:`~nao_com_ik_ros.nodes.simulated_nao.SimulatedNao`) moves its
servos and reports its measured COM. No matplotlib here.
"""
from __future__ import annotations

from typing import Iterable, Sequence, Union

from ..nodes.com_ik_controller import ComIkController, ComIkSettings
from ..exceptions import InvalidInputError
from ..kinematics.rotations import rpy_to_quaternion
from ..nodes.simulated_nao import SimSettings, SimulatedNao
from .recording import ClosedLoopRecording

#: (name, com (m, W), torso rpy (rad), ankle distance (m)), or an object with those attributes
#: (``name``, ``com``, ``rpy``, ``ankle_distance``, e.g. the demo's DemoTarget).
Target = Union[tuple[str, Sequence[float], Sequence[float], float], object]


def _unpack(target: Target) -> tuple[str, tuple, tuple, float]:
    if isinstance(target, tuple):
        name, com, rpy, d = target
    else:
        name, com, rpy, d = target.name, target.com, target.rpy, target.ankle_distance
    return str(name), tuple(float(v) for v in com), tuple(float(v) for v in rpy), float(d)


def record_closed_loop(targets: Iterable[Target], model: str = "v50", rate: float = 100.0,
                       hold: float = 0.8) -> ClosedLoopRecording:
    """Run each target for ``hold`` s of simulated time at ``rate`` Hz; return the samples.

    Raises :class:`InvalidInputError` when the controller refuses a target.
    """
    now = [0.0]

    def clock() -> float:
        return now[0]

    # each target solved as commanded: the loop shows the solver's per-tick convergence and
    # verdicts (the smooth motion's own figures: motion_plot, rise_figure)
    controller = ComIkController(ComIkSettings(model=model, rate=rate, motion="direct"), clock=clock)
    robot = SimulatedNao(SimSettings(model=model, rate=rate), clock=clock)
    recording = ClosedLoopRecording(
        model=model, source=f"com_ik controller + simulated NAO in one process, {rate:g} Hz, "
                            "simulated clock (no DDS)")
    dt = 1.0 / rate
    names = robot.joint_names()
    for target in targets:
        name, com, rpy, d = _unpack(target)
        recording.steps.append((now[0], name))
        for rejection in (controller.command_ankle_distance(d),
                          controller.command_orientation("support", rpy_to_quaternion(*rpy)),
                          controller.command_target("support", com)):
            if rejection is not None:
                raise InvalidInputError(rejection.field, f"target {name!r}: {rejection.message}")
        for _ in range(max(1, round(hold * rate))):
            positions = robot.servos.position_dict()
            controller.measured_joint_state(names, [positions[n] for n in names])
            out = controller.tick()
            if out.joint_positions is not None:
                robot.command(list(out.joint_positions), list(out.joint_positions.values()))
            robot.step(dt)
            now[0] += dt
            status = dict(out.status.values)
            recording.t.append(now[0])
            recording.target.append(com)
            recording.measured.append(tuple(float(v) for v in robot.measured_com()))
            recording.status_t.append(now[0])
            recording.status_level.append(int(out.status.level))
            recording.status_text.append(status.get("status", ""))
    return recording


__all__ = ["record_closed_loop"]
