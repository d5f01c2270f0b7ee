"""The facade: backend selection and the names it exports (both backends)."""

from __future__ import annotations

import ast
import os
import subprocess
import sys

import pytest

import nao_com_ik_ros.ros as facade
from nao_com_ik_ros.ros import dds, messages

from ros_testing import ROOT

FACADE_DIR = ROOT / "nao_com_ik_ros" / "ros"
MESSAGE_NAMES = ["Time", "Duration", "Header", "Float64", "Point", "Quaternion", "PointStamped",
                 "QuaternionStamped", "JointState", "KeyValue", "DiagnosticStatus", "DiagnosticArray"]


def _run_python(code: str, **env_overrides: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("NAO_COM_IK_BACKEND", None)
    env.update(env_overrides)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [env.pop("EXTRA_PATH", ""), str(ROOT),
                                                      os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=60)


def test_dds_backend_module_provides_every_facade_name():
    missing = [name for name in facade.__all__ if name not in ("BACKEND", "BACKEND_ENV_VAR")
               and not hasattr(dds, name)]
    assert missing == []


def test_rclpy_backend_module_imports_every_facade_name():
    # Checked statically: rclpy is not installable here, but the names must all be imported.
    tree = ast.parse((FACADE_DIR / "_rclpy_backend.py").read_text())
    imported = {alias.asname or alias.name for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) for alias in node.names}
    modules = {node.module.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert modules <= {"rclpy", "rcl_interfaces"}
    missing = [name for name in facade.__all__ if name not in ("BACKEND", "BACKEND_ENV_VAR")
               and name not in imported]
    assert missing == []


def test_rclpy_messages_branch_imports_every_message_name():
    tree = ast.parse((FACADE_DIR / "messages.py").read_text())
    branch = next(node for node in ast.walk(tree) if isinstance(node, ast.If))
    imported = {alias.name for node in branch.body if isinstance(node, ast.ImportFrom)
                for alias in node.names}
    assert sorted(imported) == sorted(MESSAGE_NAMES)
    assert sorted(messages.__all__) == sorted(MESSAGE_NAMES)


@pytest.mark.skipif(facade.BACKEND != "dds", reason="rclpy is installed and selected")
def test_facade_is_the_dds_backend_here():
    assert facade.Node is dds.Node and facade.init is dds.init
    assert facade.SingleThreadedExecutor is dds.SingleThreadedExecutor
    assert messages.JointState.__idl_typename__ == "sensor_msgs::msg::dds_::JointState_"
    for name in facade.__all__:
        assert hasattr(facade, name), name


def test_environment_variable_forces_the_backend(tmp_path):
    # A stand-in rclpy makes "importable" true without ROS.
    (tmp_path / "rclpy").mkdir()
    (tmp_path / "rclpy" / "__init__.py").write_text("")
    # Load backend.py on its own: the package __init__ would go on to import the real rclpy API.
    code = ("import importlib.util as u; s = u.spec_from_file_location('b', %r); "
            "b = u.module_from_spec(s); s.loader.exec_module(b); print(b.BACKEND)"
            % str(FACADE_DIR / "backend.py"))
    assert _run_python(code, EXTRA_PATH=str(tmp_path)).stdout.strip() == "rclpy"
    assert _run_python(code, EXTRA_PATH=str(tmp_path), NAO_COM_IK_BACKEND="dds").stdout.strip() == "dds"
    assert _run_python(code, EXTRA_PATH=str(tmp_path), NAO_COM_IK_BACKEND="auto").stdout.strip() == "rclpy"


def test_forcing_a_missing_rclpy_or_an_unknown_backend_fails_clearly():
    probe = "import importlib.util, sys; sys.exit(0 if importlib.util.find_spec('rclpy') else 3)"
    if _run_python(probe).returncode == 0:
        pytest.skip("rclpy is installed here")
    forced = _run_python("import nao_com_ik_ros.ros", NAO_COM_IK_BACKEND="rclpy")
    assert forced.returncode != 0 and "NAO_COM_IK_BACKEND=rclpy but rclpy cannot be imported" in forced.stderr
    bogus = _run_python("import nao_com_ik_ros.ros", NAO_COM_IK_BACKEND="zenoh")
    assert bogus.returncode != 0 and "is not a backend" in bogus.stderr
    auto = _run_python("import nao_com_ik_ros.ros as r; print(r.BACKEND)")
    assert auto.stdout.strip() == "dds"
