"""A planned motion drawn: the COM and ZMP from above against the support polygon, and the
leg joints' speeds against their bounds over time (``python -m nao_com_ik_ros plan --plot``)."""
from __future__ import annotations

import numpy as np

from ..model import LEG_JOINT_NAMES
from ._figure import PathLike, new_figure, save


def plot_motion_plan(plan, path: PathLike, velocity_fraction: float = 0.5) -> None:
    """Write the figure of a :class:`~nao_com_ik_ros.motion.plan_api.MotionPlan` to ``path``."""
    figure = new_figure(10.0, 4.5)
    top, speeds = figure.add_subplot(1, 2, 1), figure.add_subplot(1, 2, 2)
    for i, polygon in enumerate(plan.polygons):
        closed = np.vstack([polygon, polygon[:1]])
        top.plot(closed[:, 1] * 1e3, closed[:, 0] * 1e3, color="0.5", lw=1.0,
                 label="support polygon" if i == 0 else None)
    top.plot(plan.com[:, 1] * 1e3, plan.com[:, 0] * 1e3, color="#1f77b4", lw=2.0, label="COM")
    top.plot(plan.zmp[:, 1] * 1e3, plan.zmp[:, 0] * 1e3, color="#d62728", lw=1.2, label="planned ZMP")
    top.set_xlabel("y (mm, W)")
    top.set_ylabel("x (mm, W)")
    top.invert_xaxis()  # seen from above, the robot's left on the left
    top.set_aspect("equal", adjustable="datalim")
    top.set_title(f"from above: min ZMP margin {1e3 * plan.zmp_margin.min():.1f} mm")
    top.legend(loc="best", fontsize=8)
    ratio = np.abs(plan.joint_velocities) / plan.velocity_limits[None, :]
    for j, name in enumerate(LEG_JOINT_NAMES):
        if name.startswith("R") and name != "RHipYawPitch":
            speeds.plot(plan.times, ratio[:, j], lw=1.0, label=name)
        elif name.startswith("L") and name != "LHipYawPitch":
            speeds.plot(plan.times, ratio[:, j], lw=1.0, ls="--", label=name)
    speeds.axhline(velocity_fraction, color="k", lw=1.0, ls=":", label="velocity_fraction")
    speeds.set_xlabel("t (s)")
    speeds.set_ylabel("|joint speed| / limit")
    speeds.set_title(f"joint speeds, {plan.duration:.2f} s motion")
    speeds.legend(loc="upper right", fontsize=6, ncol=2)
    figure.tight_layout()
    save(figure, path)
