"""Smooth motion through the real nodes (rclpy in process, MuJoCo physics): com_ik plans
each step target, sequences a weight shift, lift and landing, follows a timed path, and
publishes its reference, ZMP and joint trajectory; the simulated robot stays on its feet."""
from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import String

from helpers_motion_loop import Loop
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.solver.support_polygon import planted_stance_polygon, signed_distance

pytest.importorskip("mujoco")

STAND = (0.01, -0.05, 0.22)
OVER_LEFT = (0.01, -0.01, 0.22)


@pytest.fixture(scope="module")
def loop():
    s = Loop()
    yield s
    s.close()


def test_step_targets_are_reached_along_planned_motions_without_a_fall(loop):
    """Six step targets from the random-target distribution, each sent as a step: every one
    is reached (measured COM within 1 mm) with no fall, no lifted foot, the measured CoP
    inside the soles, and the reference and ZMP published in the support frame."""
    p = loop.probe
    rng = np.random.default_rng(11)
    polygon = planted_stance_polygon("double", (0.0, -0.1, 0.0), 0.0, "v50")
    for _ in range(6):
        target = (rng.uniform(-0.02, 0.05), rng.uniform(-0.08, -0.02), rng.uniform(0.175, 0.225))
        loop.cop.clear()
        assert loop.settled_at(target, repeat=lambda: p.pub_target.publish(p.target(target))), \
            (target, p.measured_error(target), p.last_ik_status())
        assert not loop.fallen() and not loop.lifted(), p.sim_status[-1]
        worst = min(signed_distance(c, polygon) for c in loop.cop)
        print(f"target {np.round(target, 3)}: least CoP margin {worst * 1e3:.2f} mm")
        # inside the soles (>= 11 mm here on an idle machine; strictly inside on sim time:
        # test_motion_node_sim_time). On the wall clock a machine too busy to simulate in
        # real time runs the motion faster in simulated time: it may touch an edge, and
        # 0.5 mm beyond one would mean a foot off its place or tipping over
        assert loop.cop and worst > -0.5e-3, (target, worst, loop.cop)
    assert loop.reference and loop.reference[-1].header.frame_id == "support"
    assert loop.zmp and loop.zmp[-1].point.z < -0.04  # on the floor, below W's origin at the ankles
    trajectory = loop.trajectories[-1]
    assert trajectory.joint_names == list(LEG_JOINT_NAMES) and len(trajectory.points) >= 3
    stamps = [pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec for pt in trajectory.points]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    status = p.last_ik_status().values
    assert status["motion"] == "settled" and float(status["time_left_s"]) == 0.0
    p.check_commands_valid()


def test_weight_shift_lift_and_landing_sequenced_by_the_node(loop):
    """One command (support left, the right foot 2 cm up, the COM over the left foot): the
    node shifts the weight with both feet down, then lifts the foot; back to double support
    and the stand: it lands the foot, then moves the COM. No fall."""
    p = loop.probe
    assert loop.settled_at(STAND, repeat=lambda: p.pub_target.publish(p.target(STAND)))

    def lift():
        loop.pub_support.publish(String(data="left"))
        loop.pub_other.publish(p.target((0.0, -0.1, 0.02)))
        p.pub_target.publish(p.target(OVER_LEFT))

    assert loop.settled_at(OVER_LEFT, timeout=8.0, repeat=lift, other_ankle=(0.0, -0.1, 0.02)), p.last_ik_status()
    p.spin(0.3)
    assert loop.sim.sim.support == "left"
    left_force, right_force = loop.sim.sim.foot_forces()
    assert right_force < 1.0, (left_force, right_force)  # the right foot is in the air

    def land():
        loop.pub_support.publish(String(data="double"))
        p.pub_target.publish(p.target(STAND))

    assert loop.settled_at(STAND, timeout=8.0, repeat=land, other_ankle=(0.0, -0.1, 0.0)), p.last_ik_status()
    p.spin(0.3)
    assert loop.sim.sim.support == "double"
    assert p.spin_until(lambda: min(loop.sim.sim.foot_forces()) > 10.0, 2.0), loop.sim.sim.foot_forces()
    assert not loop.fallen()


def test_a_timed_path_is_followed_and_a_too_fast_one_retimed(loop):
    p = loop.probe
    assert loop.settled_at(STAND, repeat=lambda: p.pub_target.publish(p.target(STAND)))

    def path(times, points):
        msg = Path()
        msg.header.frame_id = "support"
        for t, xyz in zip(times, points):
            pose = PoseStamped()
            pose.header.stamp.sec, pose.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = xyz
            pose.pose.orientation.w = 1.0
            msg.poses.append(pose)
        return msg

    points = [(0.02, -0.05, 0.21), (0.02, -0.035, 0.21), (0.01, -0.05, 0.215)]
    plans = loop.ik.controller.follower.plans
    loop.pub_path.publish(path([0.8, 1.6, 2.4], points))
    assert p.spin_until(lambda: loop.ik.controller.follower.plans > plans, 10.0)
    assert loop.ik.controller.follower.motion.segments[0].kind == "path"
    assert loop.settled_at(points[-1], timeout=6.0)
    assert not loop.ik.controller.follower.motion.segments[0].report["retimed"]
    plans = loop.ik.controller.follower.plans
    loop.pub_path.publish(path([0.3, 0.4, 0.5], [(0.04, -0.05, 0.2), (0.0, -0.03, 0.2), STAND]))
    assert p.spin_until(lambda: loop.ik.controller.follower.plans > plans, 10.0), p.last_ik_status()
    path_segment = loop.ik.controller.follower.motion.segments[0]
    assert path_segment.kind == "path" and path_segment.report["retimed"]  # slowed to the bounds
    assert loop.settled_at(STAND, timeout=10.0)
    assert not loop.fallen()
