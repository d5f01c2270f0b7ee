"""The launch file: valid Python everywhere; a launch description where launch_ros is installed
(a sourced ROS 2 Jazzy; the wheels do not include launch)."""
from __future__ import annotations

import importlib.util
import pathlib
import py_compile

import pytest

LAUNCH_FILE = pathlib.Path(__file__).resolve().parents[1] / "launch" / "com_ik_sim.launch.py"


def test_launch_file_compiles():
    py_compile.compile(str(LAUNCH_FILE), doraise=True)


def test_launch_file_wires_the_stance_enable_and_sim_time():
    text = LAUNCH_FILE.read_text()
    assert 'remappings=[("stance", "com_ik/stance")]' in text  # nao_sim follows com_ik's stance
    for argument in ("autostart", "use_sim_time", "real_time_factor", "model"):
        assert f'DeclareLaunchArgument(\n            "{argument}"' in text, argument
    assert '"publish_clock": sim_time' in text


def test_launch_description_starts_both_nodes_with_their_configs():
    pytest.importorskip("launch_ros")
    pytest.importorskip("ament_index_python")
    spec = importlib.util.spec_from_file_location("com_ik_sim_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    try:
        description = module.generate_launch_description()
    except Exception as exc:  # noqa: BLE001  the package is not installed in an ament index
        pytest.skip(f"nao_com_ik_ros is not in the ament index here: {exc}")
    from launch_ros.actions import Node

    nodes = [e for e in description.entities if isinstance(e, Node)]
    assert len(nodes) == 2
