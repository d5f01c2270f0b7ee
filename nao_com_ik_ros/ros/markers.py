"""``~/markers``: a node's scene (:mod:`nao_com_ik_ros.nodes.scene`) as visualization_msgs.

:func:`marker_array` turns scene items into one MarkerArray in a fixed frame (``support``),
so RViz with that fixed frame shows it without any TF. :class:`MarkerPublisher` publishes
it at ``marker_rate`` (a parameter it declares, changeable at run time) and builds nothing
while nobody subscribes. Each marker carries a lifetime of a few periods: one that is not
published again (an item gone from the scene, a node stopped) disappears by itself.
"""
from __future__ import annotations

from typing import Callable, Optional, Sequence

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from rclpy.node import Node
from rclpy.qos import QoSProfile
from visualization_msgs.msg import Marker, MarkerArray

from ..nodes.node_support import LogThrottle, call_guarded
from ..nodes.output_settings import MarkerSettings
from ..nodes.scene import SceneItem
from .parameters import SettingsParameters

_TYPES = {"sphere": Marker.SPHERE, "spheres": Marker.SPHERE_LIST,
          "line_strip": Marker.LINE_STRIP, "line_list": Marker.LINE_LIST}
LIFETIME_PERIODS = 3.0  #: a marker lives this many publication periods
MIN_LIFETIME = 0.5  #: s


def _duration(seconds: float) -> Duration:
    whole = int(seconds)
    return Duration(sec=whole, nanosec=int(round((seconds - whole) * 1e9)))


def marker(item: SceneItem, stamp: Time, frame_id: str, lifetime: float) -> Marker:
    """One Marker (action ADD) of ``item``: a sphere at its point, or a sphere list / line
    strip / line list through its points; ``lifetime`` in s."""
    m = Marker(ns=item.namespace, id=int(item.id), type=_TYPES[item.kind], action=Marker.ADD)
    m.header.stamp, m.header.frame_id = stamp, frame_id
    m.pose.orientation.w = 1.0
    m.color.r, m.color.g, m.color.b, m.color.a = (float(c) for c in item.colour)
    m.lifetime = _duration(lifetime)
    size = float(item.size)
    if item.kind == "sphere":
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in item.points[0])
        m.scale.x = m.scale.y = m.scale.z = size
    else:
        m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in item.points]
        m.scale.x = size
        if item.kind == "spheres":
            m.scale.y = m.scale.z = size
    return m


def marker_array(items: Sequence[SceneItem], stamp: Time, frame_id: str, lifetime: float) -> MarkerArray:
    """The MarkerArray of a scene."""
    return MarkerArray(markers=[marker(item, stamp, frame_id, lifetime) for item in items])


class MarkerPublisher:
    """``~/markers`` of ``node``: ``scene()`` in ``frame_id`` at ``marker_rate``."""

    def __init__(self, node: Node, scene: Callable[[], Sequence[SceneItem]],
                 frame_id: str = "support", topic: str = "~/markers") -> None:
        self._node, self._scene, self._frame_id = node, scene, frame_id
        self._throttle = LogThrottle(5.0)
        self.parameters = SettingsParameters(node, MarkerSettings, apply=self._set_rate)
        self.publisher = node.create_publisher(MarkerArray, topic, QoSProfile(depth=1))
        self._timer = None
        self._set_rate(self.parameters.settings)

    @property
    def lifetime(self) -> float:
        """s: how long RViz keeps a marker that is not published again."""
        return max(MIN_LIFETIME, LIFETIME_PERIODS / self.parameters.settings.marker_rate)

    def _set_rate(self, settings: MarkerSettings) -> None:
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
        self._timer = self._node.create_timer(
            1.0 / settings.marker_rate,
            lambda: call_guarded(self._node.get_logger(), self._throttle, "markers", self.publish))

    def publish(self) -> Optional[MarkerArray]:
        """Build and send the scene now if anyone subscribes; returns what was sent."""
        if self.publisher.get_subscription_count() == 0:
            return None
        array = marker_array(self._scene(), self._node.get_clock().now().to_msg(),
                             self._frame_id, self.lifetime)
        self.publisher.publish(array)
        return array
