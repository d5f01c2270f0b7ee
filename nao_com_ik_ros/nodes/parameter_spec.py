"""What each node parameter is, without ROS: description, range, whether it may change.

The settings dataclasses of the nodes (:class:`~.com_ik_controller.ComIkSettings`,
:class:`~.simulated_nao.SimSettings`) declare their fields with :func:`parameter`; the
ROS layer (:mod:`nao_com_ik_ros.ros.parameters`) turns each :class:`ParameterSpec` into
an ``rcl_interfaces/ParameterDescriptor``. ``read_only`` marks the parameters a running
node cannot take on (its timer period, its model); the rest take effect at the next tick.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Iterator, Optional


@dataclass(frozen=True)
class ParameterSpec:
    """A parameter's documentation and limits (the type is that of its default)."""

    description: str
    minimum: Optional[float] = None  #: inclusive lower bound (numbers only)
    maximum: Optional[float] = None  #: inclusive upper bound (numbers only)
    read_only: bool = False  #: True: set at start-up only
    constraints: str = ""  #: further rules, in words (choices, relations to other parameters)


def parameter(default: Any, description: str, *, minimum: Optional[float] = None,
              maximum: Optional[float] = None, read_only: bool = False,
              constraints: str = "") -> Any:
    """A dataclass field holding ``default`` and its :class:`ParameterSpec`."""
    spec = ParameterSpec(description, minimum, maximum, read_only, constraints)
    return dataclasses.field(default=default, metadata={"parameter": spec})


def parameter_specs(settings_class: type) -> Iterator[tuple[str, Any, ParameterSpec]]:
    """(name, default, spec) of every field of a settings dataclass, in declaration order."""
    for f in dataclasses.fields(settings_class):
        yield f.name, f.default, f.metadata.get("parameter", ParameterSpec(""))
