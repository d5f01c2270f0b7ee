"""The motion planning API and CLI, timed paths, and the joint trajectory of a plan."""
from __future__ import annotations

import json

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, cli
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.motion import MotionRefused, ReferenceState
from nao_com_ik_ros.motion.joint_trajectory import joint_trajectory
from nao_com_ik_ros.motion.plan_api import plan_motion
from nao_com_ik_ros.motion.sequence import MotionSequence
from nao_com_ik_ros.motion.timed_path import plan_timed_path
from nao_com_ik_ros.solver.stance_spec import StanceSpec

DOUBLE = StanceSpec("planted", "double", (0.0, -0.1, 0.0), 0.0)


@pytest.fixture(scope="module")
def solver():
    return ComIkSolver(model="v50")


def test_plan_motion_samples_the_rise_with_batch_joint_angles(solver):
    plan = plan_motion(start_com=(0.012, -0.05, 0.184), target=(0.012, -0.05, 0.223), solver=solver)
    assert plan.joint_positions.shape == (len(plan.times), 12)
    np.testing.assert_allclose(plan.com[0], (0.012, -0.05, 0.184), atol=1e-9)
    np.testing.assert_allclose(plan.com[-1], (0.012, -0.05, 0.223), atol=1e-9)
    assert plan.zmp_margin.min() > 0.05  # straight up: the ZMP stays under the COM
    assert (np.abs(plan.joint_velocities) / plan.velocity_limits).max() <= 0.5 * 1.05
    lower, upper = solver.model.limits(LEG_JOINT_NAMES)
    assert np.all(plan.joint_positions >= lower - 1e-12) and np.all(plan.joint_positions <= upper + 1e-12)


def test_timed_path_is_followed_at_its_times_or_retimed_or_refused(solver):
    start = ReferenceState.at_rest((0.01, -0.05, 0.21))
    coms = [(0.03, -0.05, 0.2), (0.03, -0.03, 0.2), (0.01, -0.05, 0.21)]
    rpys = [(0.0, 0.1), (0.0, 0.0), (0.0, 0.0)]
    slow = plan_timed_path(solver, start, [1.0, 2.0, 3.0], coms, rpys, DOUBLE)
    assert slow.report["stretch"] == 1.0 and slow.duration == pytest.approx(3.0)
    for t, com in zip((1.0, 2.0, 3.0), coms):  # at each waypoint at its time
        np.testing.assert_allclose(slow.sample([t]).com[0], com, atol=1e-9)
    np.testing.assert_allclose(slow.sample([3.0]).velocity[0], 0.0, atol=1e-9)
    fast = plan_timed_path(solver, start, [0.2, 0.4, 0.6], coms, rpys, DOUBLE)
    assert fast.report["retimed"] and fast.duration > 0.6
    with pytest.raises(MotionRefused) as info:
        plan_timed_path(solver, start, [0.2, 0.4, 0.6], coms, rpys, DOUBLE, retime=False)
    assert "pose 0" in str(info.value) and info.value.field == "com_path.poses"
    with pytest.raises(MotionRefused):
        plan_timed_path(solver, start, [1.0, 0.5, 2.0], coms, rpys, DOUBLE)  # times must increase


def test_joint_trajectory_of_a_plan_is_its_ik_samples_in_time():
    # a tight tolerance, so that a solution is one posture (at 0.5 mm, solves from different
    # starts may differ by a few mrad in a deep squat)
    solver = ComIkSolver(model="v50", tolerance=1e-7)
    path = plan_timed_path(solver, ReferenceState.at_rest((0.01, -0.05, 0.21)), [1.0, 2.0],
                           [(0.02, -0.05, 0.2), (0.01, -0.05, 0.21)], [(0.0, 0.0), (0.0, 0.0)], DOUBLE)
    trajectory = joint_trajectory(MotionSequence([path]))
    assert trajectory.names == LEG_JOINT_NAMES
    assert np.all(np.diff(trajectory.times) > 0.0) and trajectory.times[-1] == pytest.approx(path.duration)
    # each point is a solution of the reference at its time
    for t, q in zip(trajectory.times[::3], trajectory.positions[::3]):
        sample = path.sample([t])
        result = solver.solve(com=tuple(sample.com[0]), torso_rpy=tuple(sample.torso_rpy[0][:2]),
                              feet="planted", other_ankle=(0.0, -0.1, 0.0))
        np.testing.assert_allclose(q, [result.joint_positions[n] for n in LEG_JOINT_NAMES], atol=2e-3)


def test_cli_plan_json(capsys):
    code = cli.main(["plan", "--from", "0.01", "-0.05", "0.2", "--target", "0.04", "-0.05", "0.2", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["segments"][0]["binding"] in ("zmp", "joint_speed")
    assert out["samples"][-1]["com"] == pytest.approx([0.04, -0.05, 0.2])
    assert len(out["samples"][0]["joint_positions"]) == 12
    assert cli.main(["plan", "--from", "0.01", "-0.05", "0.2", "--target", "0.3", "-0.05", "0.2"]) == 2
