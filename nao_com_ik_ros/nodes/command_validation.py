"""Validation of the commands and measurements the nodes receive.

Plain Python, no ROS: the nodes pass message fields in and get either clean values
or an :class:`~nao_com_ik_ros.exceptions.InvalidInputError` whose ``field`` names the
offending message field (``target_com.point.x``, ``body_orientation.header.frame_id``,
``joint_states.position`` ...). A rejected message changes nothing in the node.

Rules:

* frame_id: ``""`` or ``"support"`` (W, origin at the support ankle: the left one in
  double and left support, the right one in right support) or ``"r_ankle_support"`` (W's
  axes, origin at the right ankle wherever it is in the stance in force: the other ankle
  in double and left support, (0, −d, 0) with the ankles side by side, a step stance's
  other ankle with its x; W's own origin in right support); any other frame is rejected.
  A point in ``r_ankle_support`` is converted to W with the stance current when it
  arrives. Orientations accept the same frames (both have W's axes, so the quaternion is
  used as is).
* numbers must be finite (NaN and ±inf are rejected).
* quaternions: accepted when |‖q‖² − 1| ≤ ``tolerance`` (default 0.01, tf2's
  normalisation tolerance) and then normalised; a zero or further-off quaternion is
  rejected.
* ankle distance: finite, > 0 and inside [minimum, maximum].
* JointState: ``position`` must have one entry per name; ``velocity`` and ``effort``
  are either empty or one per name; names must be unique and positions finite. Names
  the receiver does not know are returned separately (ignored, with a warning), the
  rest is used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field as dataclass_field
from typing import Collection, Iterable, Sequence

import numpy as np

from ..exceptions import InvalidInputError

SUPPORT_FRAME = "support"
RIGHT_ANKLE_FRAME = "r_ankle_support"
ACCEPTED_FRAMES: tuple[str, ...] = (SUPPORT_FRAME, RIGHT_ANKLE_FRAME)

#: |‖q‖² − 1| above which a quaternion is rejected rather than normalised (tf2's value).
DEFAULT_QUATERNION_TOLERANCE = 0.01


def canonical_frame(frame_id: str, field: str) -> str:
    """``"support"`` or ``"r_ankle_support"``; an empty frame_id means ``support``."""
    frame = str(frame_id).strip().lstrip("/")
    if frame == "":
        return SUPPORT_FRAME
    if frame not in ACCEPTED_FRAMES:
        raise InvalidInputError(
            f"{field}.header.frame_id",
            f"frame {frame_id!r} is not supported; use {SUPPORT_FRAME!r} (or empty) or "
            f"{RIGHT_ANKLE_FRAME!r}")
    return frame


def finite_float(value: object, field: str) -> float:
    """``value`` as a finite float, else InvalidInputError naming ``field``."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(field, f"not a number: {value!r}") from None
    if not math.isfinite(number):
        raise InvalidInputError(field, f"must be finite, got {number}")
    return number


def target_in_support(frame_id: str, point: Sequence[float], right_ankle: Sequence[float],
                      field: str = "target_com") -> np.ndarray:
    """A COM target (x, y, z) given in ``frame_id``, as a point in W (m).

    ``right_ankle``: the right ankle's position in W (m), the origin of ``r_ankle_support``
    (see :attr:`~.stance_command.StanceCommand.right_ankle`); both frames share W's axes.
    """
    frame = canonical_frame(frame_id, field)
    xyz = np.array([finite_float(v, f"{field}.point.{axis}") for v, axis in zip(point, "xyz")])
    if xyz.shape != (3,):
        raise InvalidInputError(f"{field}.point", "needs three coordinates")
    if frame == RIGHT_ANKLE_FRAME:
        xyz += np.asarray(right_ankle, dtype=float)
    return xyz


def orientation_to_rpy(frame_id: str, quaternion: Sequence[float],
                       tolerance: float = DEFAULT_QUATERNION_TOLERANCE,
                       field: str = "body_orientation") -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad, R = Rz·Ry·Rx) of a torso orientation quaternion (x, y, z, w)."""
    from ..kinematics.rotations import quaternion_to_rpy

    canonical_frame(frame_id, field)
    q = [finite_float(v, f"{field}.quaternion.{axis}") for v, axis in zip(quaternion, "xyzw")]
    if len(q) != 4:
        raise InvalidInputError(f"{field}.quaternion", "needs four components (x, y, z, w)")
    norm_sq = sum(c * c for c in q)
    if norm_sq == 0.0:
        raise InvalidInputError(f"{field}.quaternion", "zero quaternion is not a rotation")
    if abs(norm_sq - 1.0) > tolerance:
        raise InvalidInputError(
            f"{field}.quaternion",
            f"not normalised: |q| = {math.sqrt(norm_sq):.6g} (|q|^2 - 1 must be within ±{tolerance:g})")
    norm = math.sqrt(norm_sq)
    return quaternion_to_rpy(*(c / norm for c in q))


def validate_ankle_distance(value: object, minimum: float, maximum: float,
                            field: str = "ankle_distance.data") -> float:
    """A finite ankle distance (m) in [minimum, maximum] (and > 0)."""
    d = finite_float(value, field)
    if d <= 0.0:
        raise InvalidInputError(field, f"must be > 0 m, got {d:g} m")
    if not minimum <= d <= maximum:
        raise InvalidInputError(
            field, f"{d:g} m is outside the accepted range [{minimum:g}, {maximum:g}] m")
    return d


@dataclass(frozen=True)
class JointStateReading:
    """The usable part of a JointState: known joints only."""

    positions: dict[str, float]
    velocities: dict[str, float] = dataclass_field(default_factory=dict)
    unknown_names: tuple[str, ...] = ()


def read_joint_state(names: Iterable[str], positions: Sequence[float],
                     velocities: Sequence[float], efforts: Sequence[float],
                     known_names: Collection[str], field: str = "joint_states",
                     ) -> JointStateReading:
    """Check a JointState's arrays and split its entries into known and unknown joints."""
    names = [str(n) for n in names]
    n = len(names)
    if len(positions) != n:
        raise InvalidInputError(
            f"{field}.position", f"{len(positions)} positions for {n} names (need one per name)")
    for array_name, array in (("velocity", velocities), ("effort", efforts)):
        if len(array) not in (0, n):
            raise InvalidInputError(
                f"{field}.{array_name}",
                f"{len(array)} values for {n} names (need none or one per name)")
    if len(set(names)) != n:
        duplicates = sorted({x for x in names if names.count(x) > 1})
        raise InvalidInputError(f"{field}.name", f"duplicate joint names {duplicates}")
    known: dict[str, float] = {}
    known_velocities: dict[str, float] = {}
    unknown = []
    for i, name in enumerate(names):
        if name not in known_names:
            unknown.append(name)
            continue
        known[name] = finite_float(positions[i], f"{field}.position[{i}] ({name})")
        if len(velocities) == n:
            v = float(velocities[i])
            if math.isfinite(v):
                known_velocities[name] = v
    return JointStateReading(known, known_velocities, tuple(unknown))
