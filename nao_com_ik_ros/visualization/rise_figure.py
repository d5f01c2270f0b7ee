"""MuJoCo's verdict on a 39 mm rise of the COM (0.184 → 0.223 m), commanded directly and
along a planned motion: the feet's normal forces and the CoP's margin over time.

    python -m nao_com_ik_ros.visualization.rise_figure docs/figures/rise_direct_vs_smooth.png
"""
from __future__ import annotations

import sys

import numpy as np

from ._figure import new_figure, save

LOW, HIGH = (0.012, -0.05, 0.184), (0.012, -0.05, 0.223)
TICK = 0.01


def record_rise(smooth: bool, seconds: float = 1.5) -> dict:
    """Crouch at LOW, then rise to HIGH; per tick the time (s), foot forces (N), CoP margin (m)."""
    from ..model import UPPER_BODY_JOINT_NAMES
    from ..motion import ReferenceState
    from ..motion.path_ik import solver_request
    from ..motion.support_sequence import plan_stance_change
    from ..sim.physics_nao import PhysicsNao, PhysicsSettings
    from ..sim.servo_model import STAND_POSTURE
    from ..solver import ComIkSolver
    from ..solver.stance_spec import StanceSpec
    from ..solver.support_polygon import planted_stance_polygon, signed_distance

    upper = {n: STAND_POSTURE.get(n, 0.0) for n in UPPER_BODY_JOINT_NAMES}
    double = StanceSpec("planted", "double", (0.0, -0.1, 0.0), 0.0)
    polygon = planted_stance_polygon("double", (0.0, -0.1, 0.0), 0.0, "v50")
    solver = ComIkSolver(model="v50", tolerance=1e-5)
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    sim.step(0.2)
    result = None

    def play(motion, ticks, record=None):
        nonlocal result
        for k in range(1, ticks + 1):
            ref = motion.at(k * TICK)
            result = solver.solve(com=tuple(ref.com), initial=result, upper_body=upper,
                                  **solver_request(ref.stance, ref.torso_rpy))
            sim.set_targets(result.joint_positions)
            sim.step(TICK)
            if record is not None:
                record(k * TICK)

    crouch = plan_stance_change(solver, ReferenceState.at_rest(sim.measured_com()), double, double, LOW, (0.0, 0.0),
                                upper_body=upper)
    play(crouch, int(crouch.duration / TICK) + 100)
    out = {"t": [], "left": [], "right": [], "cop_margin": [], "fallen": None}

    def record(t):
        left, right = sim.foot_forces()
        cop = sim.cop()
        out["t"].append(t)
        out["left"].append(left)
        out["right"].append(right)
        out["cop_margin"].append(np.nan if cop is None else signed_distance(cop[:2], polygon))
        out["fallen"] = out["fallen"] or sim.fallen

    if smooth:
        rise = plan_stance_change(solver, ReferenceState.at_rest(LOW), double, double, HIGH, (0.0, 0.0),
                                  initial=result, upper_body=upper)
        play(rise, int(seconds / TICK), record)
        out["duration"] = rise.duration
    else:
        sim.set_targets(solver.solve(com=HIGH, upper_body=upper, **solver_request(double, (0.0, 0.0))).joint_positions)
        for k in range(1, int(seconds / TICK) + 1):
            sim.step(TICK)
            record(k * TICK)
    return out


def plot_rise(path, direct: dict, smooth: dict) -> None:
    figure = new_figure(10.0, 5.0)
    forces, margins = figure.add_subplot(2, 1, 1), figure.add_subplot(2, 1, 2, sharex=None)
    for run, style, name in ((direct, "-", "direct"), (smooth, "--", "smooth")):
        t = np.asarray(run["t"])
        forces.plot(t, run["left"], style, color="#1f77b4", label=f"left foot, {name}")
        forces.plot(t, run["right"], style, color="#ff7f0e", label=f"right foot, {name}")
        margins.plot(t, 1e3 * np.asarray(run["cop_margin"]), style, color="k" if name == "smooth" else "#d62728",
                     label=f"CoP margin, {name}")
    forces.set_ylabel("normal force (N)")
    forces.set_title("COM 0.184 → 0.223 m in MuJoCo: commanded directly (feet leave the floor) and along the "
                     f"planned motion ({smooth.get('duration', 0):.2f} s)", fontsize=9)
    forces.legend(loc="upper right", fontsize=7, ncol=2)
    margins.axhline(0.0, color="0.5", lw=0.8)
    margins.set_ylabel("CoP inside the soles (mm)")
    margins.set_xlabel("t (s) after the command")
    margins.legend(loc="lower right", fontsize=7)
    figure.tight_layout()
    save(figure, path)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = argv[0] if argv else "docs/figures/rise_direct_vs_smooth.png"
    direct, smooth = record_rise(False), record_rise(True)
    plot_rise(path, direct, smooth)
    for name, run in (("direct", direct), ("smooth", smooth)):
        off = sum(1 for left, right in zip(run["left"], run["right"]) if min(left, right) < 0.03 * 52.0) * TICK
        print(f"{name}: fallen {run['fallen']}, a foot unloaded (< 3 % of the weight) for {off:.2f} s, "
              f"CoP margin min {1e3 * np.nanmin(run['cop_margin']):.1f} mm")
    print(f"written to {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
