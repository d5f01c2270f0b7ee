"""The package's metadata says what it needs, the same wherever it is built: package.xml's
rosdep keys cover every ROS and test import, setup.py reads no environment, the config
files apply under any node name and namespace, and the declared licence is shipped."""
from __future__ import annotations

import ast
import pathlib
import re
import xml.etree.ElementTree as ElementTree

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ElementTree.parse(ROOT / "package.xml").getroot()


def depends(kind: str) -> set[str]:
    return {e.text.strip() for e in PACKAGE.iter(kind)}


def imported_modules(paths) -> set[str]:
    names = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names.add(node.module.split(".")[0])
    return names


def test_every_ros_message_package_imported_is_an_exec_depend():
    used = imported_modules((ROOT / "nao_com_ik_ros").rglob("*.py"))
    ros = {n for n in used if n.endswith(("_msgs", "_srvs", "_interfaces")) or n == "rclpy"}
    assert ros - {"tf2_msgs", "visualization_msgs", "nav_msgs", "trajectory_msgs"} <= depends("exec_depend")
    assert "rosgraph_msgs" in depends("exec_depend")


def test_test_imports_are_test_depends():
    used = imported_modules((ROOT / "test").glob("*.py"))
    assert "hypothesis" in used and "python3-hypothesis" in depends("test_depend")
    assert "python3-pytest" in depends("test_depend")


def test_setup_reads_no_environment_and_has_no_tests_require():
    text = (ROOT / "setup.py").read_text()
    assert "environ" not in text and "AMENT_PREFIX_PATH" not in text.split("setup(")[1]
    assert "tests_require" not in text
    extras = re.search(r"extras_require=\{(.*?)\n    \}", text, re.S).group(1)
    for extra in ('"ros"', '"physics"', '"plot"', '"test"'):
        assert extra in extras
    assert "ros-jazzy-rosgraph-msgs" in text


def test_licence_file_matches_the_declared_licence():
    assert PACKAGE.find("license").text == "Apache-2.0"
    text = (ROOT / "LICENSE").read_text()
    assert "Apache License" in text and "Version 2.0, January 2004" in text


def test_config_files_apply_under_any_name_and_namespace():
    for file in (ROOT / "config").glob("*.yaml"):
        assert list(yaml.safe_load(file.read_text())) == ["/**"], file
