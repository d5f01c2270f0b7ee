"""com_ik's diagnostic status, without ROS: its level, message and key-values.

Levels as diagnostic_msgs/DiagnosticStatus has them. Decided in this order:

* ERROR: the solver raised (the last good command is kept), or an input was refused
  within the last :data:`~.com_ik_commands.INPUT_ERROR_HOLD` s (a malformed joint_states:
  :data:`~.com_ik_commands.JOINT_STATE_ERROR_HOLD` s);
* WARN: no solution yet; the served posture statically unstable (COM projection outside
  the support polygon, allowed by a negative ``min_support_margin``); unreachable (served
  the closest feasible posture, naming the binding joint or leg); not yet converged;
* OK: converged.

:func:`status_level` decides the level alone, cheaply, every tick (a change of level is
sent at once); :func:`status_report` formats the whole status, which costs more than a
tick's solve and is done only when the status goes out.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .command_validation import SUPPORT_FRAME

#: The controller these functions read (a ComIkController: not imported, which imports this
#: module; only its public state is read).
Controller = Any

# diagnostic_msgs/DiagnosticStatus levels
OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass(frozen=True)
class StatusReport:
    """The content of com_ik's DiagnosticStatus."""

    level: int
    message: str
    values: tuple[tuple[str, str], ...]


def _fmt(values: Sequence[float], digits: int = 4) -> str:
    return ", ".join(f"{v:.{digits}f}" for v in values)


def status_level(c: Controller) -> int:
    """The level :func:`status_report` would give now, without formatting anything."""
    if c.last_solve_error is not None or c.input_error is not None or c.joint_state_error is not None:
        return ERROR
    if c.last_result is None:
        return WARN
    margin = c.served_margin
    if margin is not None and margin < 0.0:
        return WARN
    return OK if c.solver_status == "converged" else WARN


def status_report(c: Controller, result=None, solve_time: float | None = None) -> StatusReport:
    """The status of controller ``c`` (``result``: this tick's solver result, ``solve_time``:
    s this tick spent solving).

    While a solve is pending the held posture is reported against the command in force:
    status ``max_iterations``, its COM error to the current target, no binding joint or
    reason (those of the last answer may be another command's).
    """
    r = result if result is not None else c.last_result
    values: list[tuple[str, str]] = []
    pending = c.pending_ticks
    request = c.tick_request()
    if solve_time is None:
        solve_time = float(result.solve_time) if result is not None else 0.0
    com_error_mm = 0.0
    if r is not None:
        solver_status = c.solver_status
        held = pending > 0 and c.com is not None
        com_error = float(np.linalg.norm(request.target - c.com)) if held else float(r.com_error)
        com_error_mm = 1000.0 * com_error
        values += [
            ("status", solver_status),
            ("com_error_mm", f"{com_error_mm:.4f}"),
            ("passes", str(int(r.iterations) if result is not None else 0)),
            ("passes_since_command", str(c.passes_since_command)),
            ("pending_ticks", str(pending)),
            ("solve_time_ms", f"{1000.0 * solve_time:.4f}"),
            ("com", _fmt(c.com if c.com is not None else r.com)),
            ("binding_joint", "" if held else (c._unreachable_goal() or r).binding_joint or ""),
            ("reason", "" if held else c.solver_reason or ""),
            ("foot_yaw", _fmt(r.foot_yaw)),
            ("solved_torso_rpy", _fmt(getattr(r, "torso_rpy", request.torso_rpy))),
        ]
        margin = c.served_margin
        if margin is None:
            margin = getattr(r, "support_margin", None)
        if margin is not None:
            values.append(("support_margin_mm", f"{1000.0 * float(margin):.2f}"))
    else:
        solver_status, margin = "none", None
        values.append(("status", solver_status))
    stance = c.stance
    values += [
        ("target", _fmt(c.target)),
        ("frame_id", SUPPORT_FRAME),
        ("torso_rpy", _fmt(c.torso_rpy)),
        ("ankle_distance", f"{c.ankle_distance:.4f}"),
        ("feet", stance.feet),
        ("support", stance.support),
        ("other_ankle", _fmt(stance.other_ankle)),
        ("min_support_margin_mm", f"{1000.0 * c.settings.min_support_margin:.2f}"),
        ("tolerance_mm", f"{1000.0 * c.settings.tolerance:.4f}"),
        ("model", c.settings.model),
    ]
    if c.settings.feedback:
        tracking = c.tracking_error()
        values.append(("tracking_error_rad", "" if tracking is None else f"{tracking:.5f}"))
    if c.ignored_joint_names:
        values.append(("ignored_joint_names", ", ".join(sorted(c.ignored_joint_names))))
    values += c.motion_values()
    rejection = c.input_error or c.joint_state_error
    if rejection is not None:
        values += [("rejected_topic", rejection.topic), ("rejected_field", rejection.field),
                   ("rejected_reason", rejection.message)]

    if c.last_solve_error is not None:
        level, message = ERROR, c.last_solve_error + "; keeping the last good command"
    elif rejection is not None:
        level = ERROR
        message = f"invalid input: {rejection.text}; keeping the previous command"
    elif r is None:
        level, message = WARN, "no solution yet"
    elif margin is not None and margin < 0.0:
        level = WARN
        message = (f"statically unstable: COM projection {-1000.0 * float(margin):.1f} mm outside "
                   f"the support polygon ({solver_status}, COM error {com_error_mm:.3f} mm)")
    elif solver_status == "converged":
        level, message = OK, f"converged: COM error {com_error_mm:.3f} mm"
    elif solver_status == "unreachable":
        level, message = WARN, f"unreachable: {c.solver_reason}"
    else:
        level = WARN
        message = (f"not yet converged: COM error {com_error_mm:.3f} mm after "
                   f"{c.passes_since_command} passes")
    if level < ERROR:
        message += c.motion_message()
    if pending and level == WARN and r is not None:
        message += f"; solving on ({pending} ticks so far), the last posture held"
    return StatusReport(level, message, tuple(values))
