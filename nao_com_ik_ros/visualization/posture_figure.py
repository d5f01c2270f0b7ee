"""The solved posture as a stick figure in three views, like the paper's Fig. 3.

Front (y–z, seen from the front), side (x–z, seen from the robot's right) and top
(x–y, seen from above), all in the support frame W in mm and at one common scale.
Drawn: both legs joint by joint (hip, knee, ankle, sole), the torso, neck and head,
both arms (shoulder, elbow, wrist, hand), the feet with their yaw (NAO's 0.16 m × 0.088 m
sole, ``kinematics/sole_outline``), the support polygon (convex hull of the soles that
bear weight: both in double support, the support sole in single support, where the swing
foot is drawn dashed, lifted above the ground when its ankle is), the target and the
achieved COM (with their ground projections). Step stances (one foot ahead) and the
stance modes' solved torso yaw come out of the same FK. For a
result that is not converged the remaining COM error is written on the figure and the
binding joint(s) are marked (a stretched leg is drawn in red).

Positions come from the whole-body forward kinematics of ``result.joint_positions``
placed in W by the torso pose (``result.torso_position``, ``result.torso_rpy``);
:func:`posture_geometry` returns them without drawing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Optional, Union

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon

from ..kinematics.forward_kinematics import body_poses
from ..kinematics.rotations import rpy_to_matrix
from ..kinematics.stick_figure import CHAINS, stick_figure
from ..model.body_shapes import HEAD_RADIUS
from ..model import LEG_JOINT_NAMES, NaoModel
from ..solver import ComIkResult, ComIkSolver
from ..solver.support_polygon import convex_hull
from ._figure import (DPI, STATUS_COLOURS, PathLike, fixed, model_names, new_figure, save,
                      status_name)

#: Where each leg joint is drawn (its joint origin); HipYawPitch/Roll/Pitch share the hip.
JOINT_POINT = {f"{s}{j}": f"{s}{p}" for s in "LR" for j, p in (
    ("HipYawPitch", "Hip"), ("HipRoll", "Hip"), ("HipPitch", "Hip"), ("KneePitch", "Knee"),
    ("AnklePitch", "Ankle"), ("AnkleRoll", "Ankle"))}
LIMIT_TOLERANCE = 1e-4  #: rad: a joint this close to a limit counts as binding
STRETCH_TOLERANCE = 1e-5  #: m: hip–ankle this close to thigh + tibia counts as stretched

LEFT, RIGHT, BODY = "#1f77b4", "#ff7f0e", "#555555"
TARGET, ACHIEVED, BINDING = "#d62728", "#2ca02c", "#d62728"
VIEWS = (("front", 1, 2, "front view (y–z), seen from the front"),
         ("side", 0, 2, "side view (x–z), seen from the right"),
         ("top", 0, 1, "top view (x–y), seen from above"))
AXIS_NAMES = ("x", "y", "z")
AXIS_HINTS = {"x": "x [mm]  (forward →)", "y": "y [mm]  (robot's left →)", "z": "z [mm]  (up)"}


@dataclass
class PostureGeometry:
    """Everything the posture figure draws, in W (m)."""

    points: dict[str, np.ndarray]  #: stick-figure points (stick_figure.POINTS, plus LSole/RSole/Pelvis)
    soles: dict[str, np.ndarray]  #: "L"/"R" -> 4×3 FSR corners (FL, FR, RR, RL)
    foot_forward: dict[str, np.ndarray]  #: "L"/"R" -> the sole's x axis in W (unit; its yaw)
    support_polygon: np.ndarray  #: k×2 convex hull (x, y) of the weight-bearing soles, counter-clockwise
    head_centre: np.ndarray
    com: np.ndarray  #: achieved COM (result.com)
    target: np.ndarray
    ground_z: float  #: the sole plane, −foot_height
    bindings: list[str] = field(default_factory=list)  #: binding joints / "LLeg" / "RLeg"
    joint_positions: dict[str, float] = field(default_factory=dict)  #: all joints drawn (rad)
    bearing: tuple[str, ...] = ("L", "R")  #: the sides whose soles bear weight
    outlines: dict[str, np.ndarray] = field(default_factory=dict)  #: "L"/"R" -> 4×3 sole outline corners


def binding_constraints(model: NaoModel, result: ComIkResult,
                        poses: Optional[dict] = None) -> list[str]:
    """The constraints that hold the result back: ``result.binding_joint`` first, then every
    other leg joint within LIMIT_TOLERANCE of a limit and every fully stretched leg.
    Empty for a converged result."""
    if status_name(result.status) == "converged":
        return []
    names: list[str] = [result.binding_joint] if result.binding_joint else []
    q = result.joint_positions
    for name in LEG_JOINT_NAMES:
        if name.endswith("HipYawPitch"):
            continue  # fixed by the caller, not solved for
        joint = model.joints[name]
        if min(q[name] - joint.lower, joint.upper - q[name]) < LIMIT_TOLERANCE and name not in names:
            names.append(name)
    poses = poses if poses is not None else body_poses(model, q)
    reach = model.legs.thigh_length + model.legs.tibia_length
    for side in "LR":
        hip = poses[f"{side}HipYawPitch"][1]
        ankle = poses[f"{side}AnkleRoll"][1]
        if np.linalg.norm(hip - ankle) > reach - STRETCH_TOLERANCE and f"{side}Leg" not in names:
            names.append(f"{side}Leg")
    return names


def posture_geometry(model: NaoModel, result: ComIkResult,
                     upper_body: Optional[Mapping[str, float]] = None) -> PostureGeometry:
    """The points of ``result``'s posture in W (m): FK of its joint angles (arms and head
    at ``upper_body``, 0 where missing), placed by its torso pose."""
    q = {name: float(v) for name, v in (upper_body or {}).items()}
    q.update({name: float(v) for name, v in result.joint_positions.items()})
    figure = stick_figure(model, q, rpy_to_matrix(*result.torso_rpy), result.torso_position)
    soles = figure.soles
    bearing = tuple(getattr(result, "bearing", ("L", "R")))
    polygon = getattr(result, "support_polygon", None)
    hull = np.asarray(polygon) if polygon is not None else convex_hull(
        np.vstack([soles[side][:, :2] for side in bearing]))
    return PostureGeometry(points=figure.points, soles=soles, foot_forward=figure.foot_forward,
                           support_polygon=hull, head_centre=figure.head_centre,
                           com=np.asarray(result.com, dtype=float),
                           target=np.asarray(result.target, dtype=float),
                           ground_z=-model.legs.foot_height,
                           bindings=binding_constraints(model, result, figure.poses),
                           joint_positions=q, bearing=bearing, outlines=figure.outlines)


# ---------------------------------------------------------------------------- layout

FIG_WIDTH = 10.0  #: in (1000 px)
LEFT_MARGIN, GAP, RIGHT_MARGIN = 0.72, 0.62, 0.12  #: in
BOX_WIDTHS = (2.45, 2.72, 2.72)  #: in, front / side / top
BOX_HEIGHT = 4.0  #: in
HEADER, VIEW_TITLE, X_LABEL, FOOTER = 1.22, 0.32, 0.52, 0.62  #: in


def figure_size(rows: int) -> tuple[float, float]:
    """(width, height) in inches of a posture figure with ``rows`` results."""
    return FIG_WIDTH, rows * (HEADER + VIEW_TITLE + BOX_HEIGHT + X_LABEL) + FOOTER


def _limits(geometries: list[PostureGeometry]) -> tuple[list[tuple[float, float]], float]:
    """Per-axis (x, y, z) mm limits of all views and the common scale (in per mm)."""
    pts = []
    for g in geometries:
        pts += list(g.points.values()) + [g.com, g.target]
        pts += list(g.soles["L"]) + list(g.soles["R"])
        pts += [c for outline in g.outlines.values() for c in outline]
        pts += [g.head_centre + d * HEAD_RADIUS for d in np.vstack([np.eye(3), -np.eye(3)])]
        pts.append(np.array([g.com[0], g.com[1], g.ground_z]))
    pts = np.array(pts) * 1000.0
    margin = 25.0
    lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    lo[2] = min(lo[2], 1000.0 * geometries[0].ground_z - 30.0)
    span = hi - lo
    # the scale at which every view's data fits its box
    scale = min(BOX_WIDTHS[0] / span[1], BOX_HEIGHT / span[2],
                BOX_WIDTHS[1] / span[0], BOX_HEIGHT / span[2],
                BOX_WIDTHS[2] / span[0], BOX_HEIGHT / span[1])
    centre = (lo + hi) / 2.0
    return [(c - s / 2.0, c + s / 2.0) for c, s in zip(centre, span)], scale


def _view_limits(limits, scale, view: int, h: int, v: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """Limits of one view, widened so its box is filled at the common scale."""
    (h0, h1), (v0, v1) = limits[h], limits[v]
    half_w = BOX_WIDTHS[view] / scale / 2.0
    half_h = BOX_HEIGHT / scale / 2.0
    hc, vc = (h0 + h1) / 2.0, (v0 + v1) / 2.0
    if v == 2:  # keep the ground near the bottom of the side and front views
        return (hc - half_w, hc + half_w), (v0, v0 + 2.0 * half_h)
    return (hc - half_w, hc + half_w), (vc - half_h, vc + half_h)


# ---------------------------------------------------------------------------- drawing

def plot_posture(solver: Union[ComIkSolver, NaoModel],
                 results: Union[ComIkResult, Mapping[str, ComIkResult]],
                 path: Optional[PathLike] = None, *,
                 upper_body: Optional[Mapping[str, float]] = None,
                 title: Optional[str] = None) -> Figure:
    """Draw each result's posture (one row of three views per result); save to ``path``.

    ``solver`` is the ComIkSolver (or its NaoModel) that produced the results;
    ``results`` maps labels to results (or is one result); ``upper_body`` gives the arm
    and head angles the results were solved with (0 by default). Returns the figure; in
    the axes with gid ``"<label>:<view>"`` (view front/side/top) the polyline of a chain
    (see CHAINS) has gid ``"chain:<name>"`` and holds the mm coordinates of its points.
    """
    model = solver.model if isinstance(solver, ComIkSolver) else solver
    if isinstance(results, ComIkResult):
        results = {"target": results}
    results = dict(results)
    if not results:
        raise ValueError("plot_posture needs at least one result")
    geometries = {label: posture_geometry(model, r, upper_body) for label, r in results.items()}
    limits, scale = _limits(list(geometries.values()))
    width, height = figure_size(len(results))
    figure = new_figure(width, height)
    row_height = HEADER + VIEW_TITLE + BOX_HEIGHT + X_LABEL
    for row, (label, result) in enumerate(results.items()):
        top = height - row * row_height  # in, from the bottom of the figure
        _draw_header(figure, top, label, result, geometries[label], model.joints, height,
                     title if len(results) == 1 else None,
                     "given angles" if upper_body else "0 rad (arms forward)")
        left = LEFT_MARGIN
        bottom = top - HEADER - VIEW_TITLE - BOX_HEIGHT
        for view, (name, h, v, view_title) in enumerate(VIEWS):
            ax = figure.add_axes([left / width, bottom / height, BOX_WIDTHS[view] / width,
                                  BOX_HEIGHT / height])
            ax.set_gid(f"{label}:{name}")
            (xlim, ylim) = _view_limits(limits, scale, view, h, v)
            _draw_view(ax, name, h, v, geometries[label])
            ax.set_xlim(*xlim)
            ax.set_ylim(*ylim)
            ax.set_aspect("equal", adjustable="box")
            ax.set_title(view_title, fontsize=10.5)
            ax.set_xlabel(AXIS_HINTS[AXIS_NAMES[h]], fontsize=10)
            ax.set_ylabel(AXIS_HINTS[AXIS_NAMES[v]], fontsize=10, labelpad=1)
            ax.tick_params(labelsize=9)
            ax.grid(True, alpha=0.3)
            left += BOX_WIDTHS[view] + GAP
    _draw_legend(figure, any(g.bindings for g in geometries.values()), height)
    save(figure, path)
    return figure


def _draw_header(figure: Figure, top: float, label: str, result: ComIkResult, geometry: PostureGeometry,
                 model_joints, height: float, title: Optional[str], arms: str) -> None:
    status = status_name(result.status)
    colour = STATUS_COLOURS.get(status, "black")
    y = (top - 0.12) / height
    heading = title or f"{label} — {model_names([result])} — {status}"
    figure.text(0.5, y, heading, ha="center", va="top", fontsize=14, fontweight="bold")
    t, c = result.target * 1000.0, result.com * 1000.0
    rpy = ", ".join(fixed(math.degrees(a)) for a in result.torso_rpy)
    yaw = "/".join(fixed(math.degrees(a)) for a in result.foot_yaw)
    line1 = (f"target COM ({', '.join(fixed(v) for v in t)}) mm    achieved COM "
             f"({', '.join(fixed(v) for v in c)}) mm    after {result.iterations} passes")
    stance = _stance_text(result)
    if stance.startswith("ankle distance"):
        line2 = f"torso roll/pitch/yaw ({rpy})°    {stance}    foot yaw L/R {yaw}°    arms, head: {arms}"
    else:  # a stance mode: no room for the arms
        line2 = f"torso rpy ({rpy})°    {stance}    foot yaw L/R {yaw}°"
    figure.text(0.5, y - 0.30 / height, line1, ha="center", va="top", fontsize=10.5)
    figure.text(0.5, y - 0.50 / height, line2, ha="center", va="top", fontsize=10.5)
    error = f"COM error {1000.0 * result.com_error:.2f} mm"
    if status == "converged":
        lines = [f"{error} (converged)"]
    else:
        binding = ", ".join(describe_binding(model_joints, name, result.joint_positions)
                            for name in geometry.bindings)
        lines = [f"remaining {error} — " + (f"binding: {binding}" if binding else status)]
        if len(lines[0]) > 92:
            lines = [f"remaining {error} ({status})", f"binding: {binding}"]
    for k, text in enumerate(lines):
        figure.text(0.5, y - (0.70 + 0.2 * k) / height, text, ha="center", va="top", fontsize=10.5,
                    color="black" if status == "converged" else colour,
                    fontweight="normal" if status == "converged" else "bold")


def _stance_text(result: ComIkResult) -> str:
    """"ankle distance 100 mm" for the paper's stance; the stance mode, the other ankle and
    the static stability margin otherwise (and the margin whenever the result has one)."""
    feet, support = getattr(result, "feet", "free"), getattr(result, "support", "double")
    other = getattr(result, "other_ankle", (0.0, -result.ankle_distance, 0.0))
    margin = getattr(result, "support_margin", None)
    margin_text = f", margin {1000.0 * margin:.0f} mm" if margin is not None else ""
    if feet == "free" and support == "double" and other[0] == 0.0 and other[2] == 0.0:
        return f"ankle distance {1000.0 * result.ankle_distance:.0f} mm{margin_text}"
    where = ", ".join(f"{1000.0 * v:.0f}" for v in other)
    return f"{feet}, {support} support, other ankle ({where}) mm{margin_text}"


def describe_binding(joints, name: str, angles: Mapping[str, float]) -> str:
    """'left leg fully stretched' or 'LAnkleRoll at lower limit (−22.8°)'."""
    if name.endswith("Leg"):
        return f"{'left' if name[0] == 'L' else 'right'} leg fully stretched"
    joint = joints[name]
    value = angles[name]
    upper = abs(joint.upper - value) < abs(value - joint.lower)
    bound = joint.upper if upper else joint.lower
    return f"{name} at {'upper' if upper else 'lower'} limit ({math.degrees(bound):.1f}°)"


def _draw_view(ax, view: str, h: int, v: int, g: PostureGeometry) -> None:
    P = {name: p * 1000.0 for name, p in g.points.items()}
    ground = g.ground_z * 1000.0
    stretched = {name[0] for name in g.bindings if name.endswith("Leg")}
    if view != "top":
        ax.axhspan(ground - 1000.0, ground, color="#d9d2c5", alpha=0.6, zorder=0)
        ax.axhline(ground, color="#8c7b5e", linewidth=1.2, zorder=1)
    else:
        hull = g.support_polygon * 1000.0
        patch = Polygon(hull, closed=True, facecolor="#ffe9a8", edgecolor="#b8860b", linewidth=1.5,
                        linestyle="--", alpha=0.9, zorder=1, label="support polygon")
        patch.set_gid("support_polygon")
        ax.add_patch(patch)
    # feet: the FSR rectangle and the ankle, as one solid shape per view
    for side in "LR":
        colour = LEFT if side == "L" else RIGHT
        corners = g.soles[side] * 1000.0
        swing = side not in g.bearing  # single support: the swing foot, drawn dashed
        style = dict(facecolor=colour, alpha=0.12 if swing else 0.25, edgecolor=colour,
                     linestyle="--" if swing else "-", zorder=2)
        if view == "top":
            sole = Polygon(corners[:, [h, v]], closed=True, linewidth=1.8, **style)
        else:
            shape = np.vstack([corners[:, [h, v]], P[f"{side}Ankle"][[h, v]]])
            sole = Polygon(convex_hull(shape), closed=True, linewidth=1.2, **style)
        sole.set_gid(f"sole:{side}")
        ax.add_patch(sole)
        if view == "top" and side in g.outlines:  # NAO's whole sole, which the support polygon spans
            outline = Polygon(g.outlines[side][:, [h, v]] * 1000.0, closed=True, fill=False, edgecolor=colour,
                              linewidth=1.0, linestyle="--" if swing else "-", alpha=0.8, zorder=2)
            outline.set_gid(f"sole_outline:{side}")
            ax.add_patch(outline)
        if view == "top":  # the foot's forward direction (its yaw), through the sole centre
            centre = corners.mean(axis=0)
            half = 0.5 * float(np.ptp(corners @ g.foot_forward[side]))
            heel, toe = centre - half * g.foot_forward[side], centre + half * g.foot_forward[side]
            arrow = ax.annotate("", xy=toe[[h, v]], xytext=heel[[h, v]], zorder=3,
                                arrowprops=dict(arrowstyle="-|>", color=colour, linewidth=1.5))
            arrow.set_gid(f"foot_forward:{side}")
    # the stick figure
    head = Circle((g.head_centre[h] * 1000.0, g.head_centre[v] * 1000.0), HEAD_RADIUS * 1000.0,
                  facecolor="#eeeeee" if view != "top" else "none", edgecolor=BODY,
                  linewidth=1.5, linestyle="-" if view != "top" else ":", zorder=4)
    head.set_gid("head")
    ax.add_patch(head)
    alpha = 0.55 if view == "top" else 1.0
    for name, chain in CHAINS.items():
        side = name.split()[0]
        colour = LEFT if side == "left" else RIGHT if side == "right" else BODY
        width = 3.0 if "leg" in name else 2.2
        zorder = 6 if side == "right" and view == "side" else 5  # the nearer leg on top
        if "leg" in name and side[0].upper() in stretched:
            colour, width = BINDING, 3.6
        xyz = np.array([P[p] for p in chain])
        (line,) = ax.plot(xyz[:, h], xyz[:, v], color=colour, linewidth=width, alpha=alpha,
                          marker="o", markersize=4.5, markerfacecolor="white",
                          markeredgecolor=colour, solid_capstyle="round", zorder=zorder)
        line.set_gid(f"chain:{name}")
    # COM: target and achieved, with their ground projections
    com, target = g.com * 1000.0, g.target * 1000.0
    if view != "top":
        for p, colour in ((target, TARGET), (com, ACHIEVED)):
            ax.plot([p[h], p[h]], [p[v], ground], color=colour, linestyle=":", linewidth=1.2, zorder=7)
            ax.plot([p[h]], [ground], marker="v", color=colour, markersize=6, zorder=7)
    if float(np.linalg.norm(com - target)) > 0.5:
        ax.plot([target[h], com[h]], [target[v], com[v]], color=TARGET, linewidth=1.2,
                linestyle="--", zorder=7)
    # the target on top, smaller: visible inside the achieved COM's disc when they coincide
    (c_mark,) = ax.plot([com[h]], [com[v]], marker="o", markersize=14, color=ACHIEVED,
                        markeredgecolor="black", markeredgewidth=1.0, linestyle="none", zorder=9)
    c_mark.set_gid("achieved_com")
    (t_mark,) = ax.plot([target[h]], [target[v]], marker="X", markersize=10, color=TARGET,
                        markeredgecolor="white", markeredgewidth=0.8, linestyle="none", zorder=10)
    t_mark.set_gid("target_com")
    # binding joints
    for name in g.bindings:
        where = P[f"{name[0]}Knee"] if name.endswith("Leg") else P[JOINT_POINT[name]]
        (mark,) = ax.plot([where[h]], [where[v]], marker="o", markersize=17, markerfacecolor="none",
                          markeredgecolor=BINDING, markeredgewidth=2.6, linestyle="none", zorder=11)
        mark.set_gid(f"binding:{name}")
        if view == "front":
            text = f"{'left' if name[0] == 'L' else 'right'} leg\nstretched" \
                if name.endswith("Leg") else name
            ax.annotate(text, (where[h], where[v]), xytext=(0, 13), textcoords="offset points",
                        ha="center", va="bottom", fontsize=9, color=BINDING, fontweight="bold",
                        linespacing=1.0, zorder=12,
                        bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none",
                                  alpha=0.8))


def _draw_legend(figure: Figure, with_binding: bool, height: float) -> None:
    handles = [
        Line2D([], [], color=LEFT, linewidth=3, marker="o", markerfacecolor="white",
               label="left leg / arm"),
        Line2D([], [], color=RIGHT, linewidth=3, marker="o", markerfacecolor="white",
               label="right leg / arm"),
        Line2D([], [], color=BODY, linewidth=2.2, label="torso, neck, head"),
        Line2D([], [], marker="X", markersize=10, color=TARGET, markeredgecolor="white",
               linestyle="none", label="target COM"),
        Line2D([], [], marker="o", markersize=11, color=ACHIEVED, markeredgecolor="black",
               linestyle="none", label="achieved COM"),
        Line2D([], [], marker="v", color="0.3", linestyle=":", label="COM on the ground"),
        Patch(facecolor="#999999", alpha=0.35, edgecolor="#555555", label="FSRs / sole (dashed: swing)"),
        Patch(facecolor="#ffe9a8", edgecolor="#b8860b", linestyle="--", label="support polygon"),
    ]
    if with_binding:
        handles.append(Line2D([], [], marker="o", markersize=13, markerfacecolor="none",
                              markeredgecolor=BINDING, markeredgewidth=2.4, linestyle="none",
                              label="binding joint / stretched leg"))
    figure.legend(handles=handles, loc="lower center", ncol=5, fontsize=9.5, frameon=False,
                  bbox_to_anchor=(0.5, 0.0), handlelength=2.2, columnspacing=1.2)


__all__ = ["CHAINS", "DPI", "PostureGeometry", "binding_constraints", "describe_binding",
           "figure_size", "plot_posture", "posture_geometry"]
