"""com_ik's smooth motion without ROS: plans made in slices of the ticks take over without a
jump in the reference, a stream of targets is followed, refusals keep the motion in force."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros.model import load_model
from nao_com_ik_ros.nodes.com_ik_controller import ComIkController, ComIkSettings
from nao_com_ik_ros.sim.servo_model import STAND_POSTURE, ServoModel

TICK = 0.01


class Loop:
    def __init__(self, **settings):
        self.controller = ComIkController(ComIkSettings(**settings))
        self.servos = ServoModel(load_model("v50"), 0.03, initial=STAND_POSTURE)
        self.references, self.accelerations = [], []
        self.controller.start()

    def tick(self):
        pos = self.servos.position_dict()
        self.controller.measured_joint_state(list(pos), list(pos.values()))
        out = self.controller.tick()
        if out.joint_positions is not None:
            self.servos.command(out.joint_positions)
        self.servos.step(TICK)
        ref = self.controller.reference
        if ref is not None:
            self.references.append(np.array(ref.com))
            self.accelerations.append(np.linalg.norm(ref.acceleration))
        return out


@pytest.fixture
def loop():
    s = Loop()
    yield s
    s.controller.close()


def test_a_new_target_mid_motion_takes_over_without_a_jump(loop):
    c = loop.controller
    for _ in range(3):
        loop.tick()
    assert c.command_target("support", (0.04, -0.05, 0.21)) is None
    for _ in range(25):  # mid-way
        loop.tick()
    assert c.follower.moving
    plans = c.follower.plans
    assert c.command_target("support", (-0.01, -0.07, 0.2)) is None
    for _ in range(400):
        loop.tick()
        if c.follower.plans > plans and not c.follower.moving:
            break
    assert c.follower.plans > plans and not c.follower.moving
    np.testing.assert_allclose(loop.references[-1], (-0.01, -0.07, 0.2), atol=1e-9)
    refs = np.array(loop.references)
    second = np.linalg.norm(refs[2:] - 2 * refs[1:-1] + refs[:-2], axis=1) / TICK ** 2
    # the reference's acceleration from its samples never exceeds what the plans command:
    # no jump where a plan takes over
    assert second.max() <= 1.1 * max(loop.accelerations) + 0.05
    out = loop.tick()
    assert "settled" in out.status.message


def test_a_stream_of_targets_is_followed_and_a_refused_one_keeps_the_motion(loop):
    c = loop.controller
    for k in range(300):  # a new target every tick, 10 times as many as the ticks
        for j in range(10):
            phase = 2 * math.pi * (10 * k + j) / 1000.0
            c.command_target("support", (0.01 + 0.01 * math.cos(phase), -0.05 + 0.015 * math.sin(phase), 0.21))
        loop.tick()
    assert c.follower.plans > 10  # followed plan after plan
    last = np.array((0.01 + 0.01 * math.cos(2 * math.pi * 2999 / 1000), -0.05 + 0.015 * math.sin(2 * math.pi * 2999 / 1000),
                     0.21))
    for _ in range(300):
        loop.tick()
        if not c.follower.moving:
            break
    np.testing.assert_allclose(loop.references[-1], last, atol=1e-6)
    goal = c.follower.goal[0].copy()
    assert c.command_target("support", (-0.2, -0.05, 0.2)) is None  # behind the heels
    for _ in range(200):
        out = loop.tick()
        if c.input_error is not None:
            break
    assert c.input_error is not None and "support polygon" in c.input_error.message
    assert "invalid input" in out.status.message or c.input_error is not None
    np.testing.assert_allclose(c.target, goal)  # back to the command the motion in force goes to
    np.testing.assert_allclose(loop.references[-1], goal, atol=1e-6)


def test_the_markers_draw_the_planned_zmp_while_a_motion_runs(loop):
    from nao_com_ik_ros.nodes.scene import controller_scene

    c = loop.controller
    for _ in range(100):
        loop.tick()
        if c.reference is not None and not c.follower.moving:
            break
    assert c.planned_zmp is None  # standing still: nothing planned
    assert c.command_target("support", (0.03, -0.05, 0.21)) is None
    for _ in range(200):
        loop.tick()
        if c.follower.moving and c.reference is not None and c.planned_zmp is not None:
            break
    zmp = c.planned_zmp
    assert zmp is not None and zmp.shape[1] == 2 and len(zmp) >= 2
    np.testing.assert_allclose(zmp[0], c.reference.zmp[:2], atol=1e-9)  # it starts at the ZMP now
    items = {(i.namespace, i.id): i for i in controller_scene(c)}
    assert ("planned_zmp", 0) in items
    for _ in range(400):
        loop.tick()
        if not c.follower.moving:
            break
    assert c.planned_zmp is None
    assert ("planned_zmp", 0) not in {(i.namespace, i.id) for i in controller_scene(c)}


def test_the_reference_advances_by_the_clock_and_the_velocities_follow_it(loop):
    from nao_com_ik_ros.nodes.com_ik_motion import MAX_ADVANCE_TICKS

    c = loop.controller
    for _ in range(3):
        loop.tick()
    assert c.command_target("support", (0.04, -0.05, 0.21)) is None
    for _ in range(200):  # until the motion has taken over (the planning's ticks depend on the machine)
        loop.tick()
        if not c.follower.planning:
            break
    for _ in range(3):
        loop.tick()
    assert c.follower.moving and not c.follower.planning
    now, times, commands = 5.0, [], []
    for step in (0.01, 0.01, 0.03, 1.0, 0.01):  # on time, late by two ticks, held up for 1 s
        now += step
        c.tick(now)
        times.append(c.follower.time)
        commands.append((dict(c.joint_positions), dict(c.joint_velocities)))
    advanced = np.diff(times)
    np.testing.assert_allclose(advanced, [0.01, 0.03, MAX_ADVANCE_TICKS * TICK, 0.01], atol=1e-12)
    (before, _), (after, velocities) = commands[1], commands[2]
    for name, v in velocities.items():  # the tick's velocities span the 0.03 s since the last
        assert v == pytest.approx((after[name] - before[name]) / 0.03, abs=1e-9)
    assert any(abs(v) > 1e-3 for v in velocities.values())


def test_command_velocities_are_zero_for_a_first_tick_or_a_jump():
    from nao_com_ik_ros.model import LEG_JOINT_NAMES
    from nao_com_ik_ros.nodes.com_ik_motion import command_velocities

    model = load_model("v50")
    previous = {n: 0.1 for n in LEG_JOINT_NAMES}
    moved = {n: 0.1 + 0.002 * k for k, n in enumerate(LEG_JOINT_NAMES)}
    assert set(command_velocities(None, moved, 0.01, model).values()) == {0.0}
    velocities = command_velocities(previous, moved, 0.01, model)
    assert velocities == pytest.approx({n: 0.2 * k for k, n in enumerate(LEG_JOINT_NAMES)})
    jump = dict(moved, LKneePitch=0.1 + 1.2 * model.joints["LKneePitch"].velocity * 0.01)
    assert set(command_velocities(previous, jump, 0.01, model).values()) == {0.0}
    assert set(command_velocities(previous, moved, 0.0, model).values()) == {0.0}


def test_a_tick_without_planning_leaves_it_to_plan_motion(loop):
    """The node's order: ``tick(plan=False)`` serves the reference and leaves the planning
    where it is; ``plan_motion`` runs it (a motion then takes over at its time)."""
    c = loop.controller
    for _ in range(400):  # the start-up command, planned in the ticks, to its end
        loop.tick()
        if c.reference is not None and not c.follower.moving:
            break
    assert not c.follower.planning and not c.follower.moving
    assert c.command_target("support", (0.03, -0.05, 0.21)) is None
    plans = c.follower.plans
    for _ in range(20):
        c.tick(plan=False)
    assert c.follower.planning and c.follower.plans == plans  # requested, never run
    for _ in range(200):
        c.tick(plan=False)
        c.plan_motion(0.0, share_of_period=True)
        if c.follower.plans > plans:
            break
    assert c.follower.plans > plans and c.follower.moving
    assert c.follower.goal[0] == pytest.approx((0.03, -0.05, 0.21))
