"""A node's settings dataclass as ROS 2 parameters: declared with descriptors, changeable.

:class:`SettingsParameters` declares every field of a settings dataclass (see
:mod:`nao_com_ik_ros.nodes.parameter_spec`) with an ``rcl_interfaces/ParameterDescriptor``
(description, range, read-only), builds the settings from the values the node was started
with, and keeps them in step with ``ros2 param set``: rclpy checks type, range and
read-only; the on-set callback then validates the whole candidate settings (and whatever
the node's ``check`` adds) and refuses with the reason; the post-set callback hands the
accepted settings to the node's ``apply``.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Generic, List, Optional, TypeVar

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..exceptions import InvalidInputError
from ..nodes.parameter_spec import ParameterSpec, parameter_specs

Settings = TypeVar("Settings")


def descriptor(default: Any, spec: ParameterSpec) -> ParameterDescriptor:
    """The ParameterDescriptor of a parameter whose type is that of ``default``."""
    result = ParameterDescriptor(
        type=Parameter.Type.from_parameter_value(default).value, description=spec.description,
        additional_constraints=spec.constraints, read_only=spec.read_only)
    if spec.minimum is not None and spec.maximum is not None and not isinstance(default, bool):
        if isinstance(default, int):
            result.integer_range = [IntegerRange(from_value=int(spec.minimum),
                                                 to_value=int(spec.maximum), step=1)]
        elif isinstance(default, float):
            result.floating_point_range = [FloatingPointRange(
                from_value=float(spec.minimum), to_value=float(spec.maximum), step=0.0)]
    return result


class SettingsParameters(Generic[Settings]):
    """The parameters of ``node`` that make up a ``settings_class`` instance.

    Start-up: any refused value (wrong type, out of range, failing ``validate()`` or
    ``check``) raises :class:`InvalidInputError` naming the parameter.
    Run time: ``check(candidate)`` may raise InvalidInputError to refuse a change;
    ``apply(settings)`` is called once the change is stored.
    """

    def __init__(self, node: Node, settings_class: type, *,
                 check: Optional[Callable[[Settings], None]] = None,
                 apply: Optional[Callable[[Settings], None]] = None) -> None:
        self._check = check
        self._apply = apply
        self._pending: Optional[Settings] = None
        values = {}
        for name, default, spec in parameter_specs(settings_class):
            try:
                values[name] = node.declare_parameter(name, default, descriptor(default, spec)).value
            except Exception as exc:  # rclpy's own parameter exceptions: type, range
                raise InvalidInputError(name, f"{type(exc).__name__}: {exc}") from exc
        self.names = frozenset(values)
        self.settings: Settings = settings_class(**values)
        self.settings.validate()
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_stored)

    def _on_set(self, parameters: List[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if p.name in self.names}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            candidate = dataclasses.replace(self.settings, **changes)
            candidate.validate()
            if self._check is not None:
                self._check(candidate)
        except InvalidInputError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._pending = candidate
        return SetParametersResult(successful=True)

    def _on_stored(self, parameters: List[Parameter]) -> None:
        if self._pending is None:
            return
        self.settings, self._pending = self._pending, None
        if self._apply is not None:
            self._apply(self.settings)
