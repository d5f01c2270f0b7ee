"""What ``com_ik_sim.launch.py`` starts to look at the robot: RViz and robot_state_publisher.

Asked for with the launch arguments ``rviz:=true`` and ``robot_state_publisher:=true``,
each starts only where its ROS package is installed (found in the ament index); where it
is not, the launch goes on and says so (:attr:`ViewerPlan.notes`). While
robot_state_publisher runs it publishes ``robot_description`` itself (from the same URDF),
so the simulator then does not.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

RVIZ_PACKAGE = "rviz2"
RSP_PACKAGE = "robot_state_publisher"
_TRUE, _FALSE = ("true", "1", "yes", "on"), ("false", "0", "no", "off")


def launch_flag(name: str, text: str) -> bool:
    """A boolean launch argument ("true"/"false", any case); anything else is refused."""
    value = str(text).strip().lower()
    if value in _TRUE:
        return True
    if value in _FALSE:
        return False
    raise ValueError(f"launch argument {name}:={text!r}: expected true or false")


def package_installed(package: str) -> bool:
    """True when ``package`` is in the ament index (a sourced ROS 2 install that has it)."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    except ImportError:
        return False
    try:
        get_package_prefix(package)
    except (PackageNotFoundError, OSError):  # OSError: no AMENT_PREFIX_PATH at all
        return False
    return True


@dataclass(frozen=True)
class ViewerPlan:
    """What to start, and what to tell the user about what was asked for and is missing."""

    rviz: bool
    robot_state_publisher: bool
    notes: tuple[str, ...] = ()

    @property
    def simulator_publishes_description(self) -> bool:
        """The simulator latches ``robot_description`` unless robot_state_publisher does."""
        return not self.robot_state_publisher


def plan_viewers(rviz: bool, robot_state_publisher: bool,
                 installed: Callable[[str], bool] = package_installed) -> ViewerPlan:
    """The viewers to start for the requested ones, given which packages are ``installed``."""
    notes = []
    start_rviz = rviz and installed(RVIZ_PACKAGE)
    if rviz and not start_rviz:
        notes.append("rviz:=true but rviz2 is not installed here (it comes with a ROS 2 desktop "
                     "install: apt install ros-jazzy-rviz2); not starting RViz. The scene is on "
                     "/com_ik/markers and /nao_sim/markers, the URDF on /robot_description.")
    start_rsp = robot_state_publisher and installed(RSP_PACKAGE)
    if robot_state_publisher and not start_rsp:
        notes.append("robot_state_publisher:=true but robot_state_publisher is not installed here "
                     "(apt install ros-jazzy-robot-state-publisher); not starting it. The simulator "
                     "still publishes /robot_description and its markers need no TF.")
    if start_rviz and not start_rsp:
        notes.append("RViz without robot_state_publisher: the markers show the robot; the "
                     "RobotModel display needs robot_state_publisher:=true for its link frames.")
    return ViewerPlan(start_rviz, start_rsp, tuple(notes))
