"""What the nodes draw, without ROS: the simulator's torso pose agrees with its measured COM
(kinematic servos and MuJoCo, every support), the scenes hold what they should, and the
output parameters are checked."""
from __future__ import annotations

import numpy as np
import pytest

from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_torso
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.nodes.output_settings import CommandOutputSettings, MarkerSettings
from nao_com_ik_ros.nodes.scene import com_ik_scene, sim_scene, sim_torso_pose
from nao_com_ik_ros.nodes.simulated_nao import SimSettings
from nao_com_ik_ros.nodes.simulated_nao_physics import make_simulated_nao
from nao_com_ik_ros.nodes.stance_command import StanceCommand

STANCES = (("double", (0.03, -0.1, 0.0)), ("left", (0.0, -0.1, 0.0)), ("right", (0.0, 0.1, 0.0)))


@pytest.mark.parametrize("physics", [False, True], ids=["servos", "mujoco"])
def test_the_torso_pose_puts_the_com_where_the_simulator_measures_it(physics):
    if physics:
        pytest.importorskip("mujoco")
    sim, _ = make_simulated_nao(SimSettings(), physics)
    sim.command(["LKneePitch", "RKneePitch", "LShoulderPitch"], [0.9, 0.9, 0.5])
    # MuJoCo's COM is that of the state before its last step and the contacts keep the
    # body trembling by ~0.1 mm/step: agreement to 0.2 mm there, exact with the servo model
    tolerance = 2e-4 if physics else 1e-12
    for support, other_ankle in STANCES:
        sim.follow_stance(StanceCommand("planted", support, other_ankle, 0.0))
        for _ in range(30):
            sim.step(0.01)
        rotation, origin = sim_torso_pose(sim)
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
        com = rotation @ com_in_torso(sim.model, sim.servos.position_dict()) + origin
        np.testing.assert_allclose(com, sim.measured_com(), atol=tolerance)
        items = {(i.namespace, i.id): i for i in sim_scene(sim)}
        np.testing.assert_allclose(items[("measured_com", 0)].points[0], sim.measured_com())
        assert (("cop", 0) in items) == (physics and sim.cop() is not None)


def test_the_com_ik_scene():
    polygon = np.array([[0.1, 0.05], [-0.06, 0.05], [-0.06, -0.15], [0.1, -0.15]])
    items = {(i.namespace, i.id): i for i in com_ik_scene((0.01, -0.05, 0.2), None, polygon, -0.045)}
    assert set(items) == {("target_com", 0), ("support_polygon", 0)}  # no COM before a solution
    items = {(i.namespace, i.id): i for i in com_ik_scene((0.01, -0.05, 0.2), (0.011, -0.05, 0.2),
                                                          polygon, -0.045, [(0.0, -0.05)])}
    assert items[("commanded_com_ground", 0)].points.tolist() == [[0.011, -0.05, -0.045]]
    strip = items[("support_polygon", 0)]
    assert strip.kind == "line_strip" and len(strip.points) == 5
    np.testing.assert_allclose(strip.points[-1], strip.points[0])
    assert ("planned_zmp", 0) in items and ("planned_zmp", 1) not in items  # one point: no path


def test_output_parameters_are_checked():
    CommandOutputSettings().validate()
    assert CommandOutputSettings().forward_command_joints == LEG_JOINT_NAMES
    for outputs, words in ((("joint_states",), "unknown output"), ((), "at least one"),
                           (("forward_command", "forward_command"), "more than once"),
                           ("joint_state", "list of strings")):
        with pytest.raises(InvalidInputError, match=words) as info:
            CommandOutputSettings(outputs=outputs).validate()
        assert info.value.field == "outputs"
    with pytest.raises(InvalidInputError, match="HeadYaw"):
        CommandOutputSettings(forward_command_joints=("HeadYaw",)).validate()
    for rate in (0.0, -1.0, float("nan"), True):
        with pytest.raises(InvalidInputError, match="marker_rate"):
            MarkerSettings(marker_rate=rate).validate()


def test_what_is_drawn_is_worked_out_without_ros_or_matplotlib():
    import pathlib
    import subprocess
    import sys

    code = ("import sys; import nao_com_ik_ros.nodes.scene, nao_com_ik_ros.nodes.output_settings, "
            "nao_com_ik_ros.model.urdf_export, nao_com_ik_ros.viewers; "
            "loaded = [m for m in ('rclpy', 'visualization_msgs', 'matplotlib') if m in sys.modules]; "
            "assert not loaded, loaded")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=pathlib.Path(__file__).resolve().parents[1])
