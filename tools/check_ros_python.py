"""Before a virtualenv is made: can this Python get rclpy (Makefile's first step)?

Exit 0 when a sourced ROS 2 provides rclpy, or when the ROS 2 Jazzy wheels exist for this
interpreter and platform (CPython 3.10-3.12, x86_64 Linux, glibc >= 2.28). Otherwise print
what to do instead and exit 1, so ``make run`` / ``make test`` stop with a clear message
rather than a resolver error.
"""
import os
import platform
import sys

SUPPORTED_PYTHONS = ((3, 10), (3, 11), (3, 12))


def problem() -> str:
    if os.environ.get("AMENT_PREFIX_PATH"):
        try:
            import rclpy  # noqa: F401  (the import is the check)
        except ImportError as exc:
            return (f"a ROS 2 environment is sourced (AMENT_PREFIX_PATH) but {sys.executable} "
                    f"cannot import rclpy ({exc}); use the Python of that ROS 2 install "
                    "(PYTHON=/usr/bin/python3)")
        return ""
    found = []
    if sys.version_info[:2] not in SUPPORTED_PYTHONS:
        found.append(f"Python {platform.python_version()} (the wheels exist for 3.10-3.12; "
                     "choose one with PYTHON=python3.12)")
    if platform.system() != "Linux" or platform.machine() not in ("x86_64", "AMD64"):
        found.append(f"{platform.system()} {platform.machine()} (the wheels are x86_64 Linux only)")
    libc, version = platform.libc_ver()
    if platform.system() == "Linux" and libc == "glibc" and version:
        if tuple(int(v) for v in version.split(".")[:2]) < (2, 28):
            found.append(f"glibc {version} (the wheels need 2.28 or newer)")
    if not found:
        return ""
    return ("the ROS 2 Jazzy wheels (ros-jazzy-rclpy and the message packages) do not install "
            "here: " + "; ".join(found) + ". Source a ROS 2 Jazzy installation instead "
            "(source /opt/ros/jazzy/setup.bash) and run the same make command again: the "
            "virtualenv then uses that ROS 2's rclpy.")


if __name__ == "__main__":
    text = problem()
    if text:
        print(f"nao_com_ik_ros: {text}", file=sys.stderr)
        sys.exit(1)
