"""Thirty random step targets through the real nodes on simulation time: com_ik (smooth
motion, the default) plans each step, nao_sim steps MuJoCo faster than real time and
publishes /clock, both nodes on use_sim_time. Every tick of the simulator is checked: no
fall, no weight-bearing foot off the floor (nao_sim's rule: under 3 % of the weight for
50 ms) nor unloaded for a single tick, a sole on the floor, the measured centre of pressure
inside the support polygon; and the measured COM reaches each target within 1 mm inside
its hold time, measured in simulation time. The least CoP margin is printed."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rclpy.parameter import Parameter

from helpers_motion_loop import Loop
from nao_com_ik_ros.kinematics.rotations import rpy_to_quaternion
from nao_com_ik_ros.solver.support_polygon import planted_stance_polygon, signed_distance

pytest.importorskip("mujoco")

TARGETS = 30
HOLD = 2.5  #: s of simulation time from a target's acceptance to the next command
REACHED = 1e-3  #: m, the measured COM this close to the target counts as reached
SIM_TIME = Parameter("use_sim_time", value=True)
POLYGON = planted_stance_polygon("double", (0.0, -0.1, 0.0), 0.0, "v50")  # planted feet, d = 0.1 m


def random_targets(seed: int, count: int) -> list[tuple[tuple[float, float, float], tuple[float, float]]]:
    """(COM m in W, torso (roll, pitch) rad) drawn from the step-target distribution: COM x
    -2..5 cm, y -8..-2 cm, z 17.5..22.5 cm; roll +-0.08, pitch -0.05..0.15 rad."""
    rng = np.random.default_rng(seed)
    return [((rng.uniform(-0.02, 0.05), rng.uniform(-0.08, -0.02), rng.uniform(0.175, 0.225)),
             (rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.15))) for _ in range(count)]


@dataclasses.dataclass
class Hold:
    """What the simulator did, tick by tick, while one target was held."""

    target: tuple[float, float, float]
    commanded_at: float  #: s of simulation time at which com_ik had accepted the target
    reached_after: float | None = None  #: s of simulation time until the COM was within REACHED
    final_error: float = np.inf  #: m, measured COM to target at the end of the hold
    worst_cop_margin: float = np.inf  #: m, signed distance of the CoP to the polygon's edge (> 0 inside)
    worst_cop: tuple = ()  #: (s after the command, CoP m in W, foot forces N) where the margin was least
    unloaded_ticks: int = 0  #: ticks with a foot below nao_sim's lift threshold (both bear weight)
    no_cop_ticks: int = 0  #: ticks with neither sole on the floor
    lifted: tuple[str, ...] = ()  #: feet nao_sim reports lifted (off the floor for its lift_time)
    fallen: str | None = None
    sim_ticks: int = 0  #: nao_sim's ticks during the hold
    ik_ticks: int = 0  #: com_ik's ticks during the hold (fewer: it fell behind the simulator)

    def __str__(self) -> str:
        return ", ".join(f"{f.name}={getattr(self, f.name)}" for f in dataclasses.fields(self))


class SimTimeLoop(Loop):
    """The two nodes on simulation time, ``real_time_factor`` x real time."""

    def __init__(self, real_time_factor: float = 1.5):
        super().__init__(
            # each tick solves to convergence: its wall-clock budget differs from run to run,
            # the outcome must not
            ik_parameters=[SIM_TIME, Parameter("max_passes_per_tick", value=200),
                           Parameter("time_budget_per_tick", value=0.5)],
            # faster than real time with room for com_ik's ticks on a shared 2-core machine
            # (0.0, as fast as possible, outruns com_ik there and it skips ticks)
            sim_parameters=[SIM_TIME, Parameter("publish_clock", value=True), Parameter("physics", value=True),
                            Parameter("real_time_factor", value=real_time_factor)],
            ready_timeout=30.0)
        self._last_tick = -1.0

    def command(self, target, roll_pitch, timeout: float = 10.0) -> float:
        """Send a torso orientation and a COM target as a step; the simulation time at which
        com_ik holds both as its command."""
        p, controller = self.probe, self.ik.controller
        quaternion = rpy_to_quaternion(roll_pitch[0], roll_pitch[1], 0.0)

        def send() -> None:
            p.pub_orientation.publish(p.orientation(quaternion))
            p.pub_target.publish(p.target(target))

        def accepted() -> bool:
            return (np.allclose(controller.target, target)
                    and np.allclose(controller.torso_rpy, (roll_pitch[0], roll_pitch[1], 0.0), atol=1e-9))

        assert p.spin_until(accepted, timeout, repeat=send, every=1.0), (target, p.last_ik_status())
        return self.sim.sim_time

    def hold(self, target, commanded_at: float, wall_timeout: float = 30.0) -> Hold:
        """Spin until HOLD s of simulation time after ``commanded_at``, checking every tick."""
        robot, record = self.sim.sim.physics, Hold(tuple(target), commanded_at)
        limit = robot.settings.lift_fraction * robot.weight

        def tick_checked() -> bool:
            now = self.sim.sim_time
            if now == self._last_tick:
                return False
            self._last_tick = now
            error = float(np.linalg.norm(robot.measured_com() - target))
            if record.reached_after is None and error < REACHED:
                record.reached_after = now - commanded_at
            record.final_error = error
            cop = robot.cop()
            if cop is None:
                record.no_cop_ticks += 1
            else:
                margin = signed_distance(cop[:2], POLYGON)
                if margin < record.worst_cop_margin:
                    record.worst_cop_margin = margin
                    record.worst_cop = (round(now - commanded_at, 3), tuple(np.round(cop[:2], 4)),
                                        tuple(np.round(robot.foot_forces(), 1)))
            record.unloaded_ticks += int(min(robot.foot_forces()) <= limit)
            record.lifted = tuple(sorted(set(record.lifted) | set(robot.lifted_feet())))
            record.fallen = record.fallen or robot.fallen
            record.sim_ticks += 1
            return now >= commanded_at + HOLD

        ik_ticks = len(self.ik.tick_durations)
        assert self.probe.spin_until(tick_checked, wall_timeout, every=1.0), (
            f"simulation time stuck at {self.sim.sim_time:.3f} s")
        record.ik_ticks = len(self.ik.tick_durations) - ik_ticks
        return record


def summary(holds: list[Hold]) -> str:
    return (f"worst CoP margin {min(h.worst_cop_margin for h in holds) * 1e3:.2f} mm, "
            f"worst final COM error {max(h.final_error for h in holds) * 1e3:.3f} mm, "
            f"targets not reached {sum(h.reached_after is None for h in holds)}, "
            f"slowest reach {max(h.reached_after or np.inf for h in holds):.2f} s, "
            f"ticks with a foot unloaded {sum(h.unloaded_ticks for h in holds)}, "
            f"targets with a lifted foot {sum(bool(h.lifted) for h in holds)}, "
            f"falls {sum(h.fallen is not None for h in holds)}, "
            f"com_ik ticks {sum(h.ik_ticks for h in holds)} of {sum(h.sim_ticks for h in holds)} simulator ticks")


def test_thirty_random_step_targets_on_sim_time_are_reached_without_a_fall():
    """Thirty step targets (COM and torso orientation) from the random-target distribution,
    each sent as one step and held 2.5 s of simulation time: no fall, no weight-bearing foot
    off the floor, a sole on the floor at every tick, the measured COM within 1 mm of each
    target before its hold ends and still there at its end."""
    loop = SimTimeLoop()
    try:
        assert loop.probe.spin_until(lambda: loop.sim.sim_time >= 0.5, 20.0)  # standing, settled on the floor
        holds, steps = [], random_targets(seed=17, count=TARGETS)
        for target, roll_pitch in steps:
            holds.append(loop.hold(np.array(target), loop.command(target, roll_pitch)))
            if holds[-1].fallen:
                break
        print(summary(holds))
        for i, (h, (_, roll_pitch)) in enumerate(zip(holds, steps)):
            where = f"target {i}, torso roll/pitch {np.round(roll_pitch, 3)}: {h}"
            assert h.fallen is None, where
            assert not h.lifted and h.no_cop_ticks == 0, where
            assert h.worst_cop_margin > 0.0, where  # inside the soles
            assert h.unloaded_ticks == 0, where
            assert h.reached_after is not None and h.final_error < REACHED, where
        assert len(holds) == TARGETS
        assert loop.probe.last_ik_status().values.get("motion") == "settled"
        loop.probe.check_commands_valid()
    finally:
        loop.close()
