"""The target sequence of the ``make run`` demo (``demo_commander``): the stand, a sway, a
crouch, a weight shift, a lift and a landing, a step stance, and the paper's cases A-E
mapped into W (paper input (x, y, z, alpha, beta, gamma, d) mm -> W target
(y, -(x + d), z) mm, yaw = alpha, pitch = -beta, roll = gamma); and the minimum-jerk ramp the
commander streams where a step runs with motion direct."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional


@dataclass(frozen=True)
class DemoTarget:
    """One step of the demo: a COM target in W and the stance, and what should happen."""

    name: str
    com: tuple[float, float, float]  #: m, in W (origin: the support ankle)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: rad (planted feet: the yaw is solved)
    ankle_distance: float = 0.1  #: m, ankles side by side (when ``other_ankle`` is None)
    reachable: bool = True  #: False: the solver should report it unreachable
    note: str = ""
    feet: str = "planted"  #: com_ik's ``feet`` for this step
    support: str = "double"  #: which feet bear weight
    other_ankle: Optional[tuple[float, float, float]] = None  #: m in W, the other (swing) ankle
    #: com_ik's ``motion`` for this step: smooth (com_ik plans the way) or direct (the commander
    #: streams its own minimum-jerk ramp of commands)
    motion: str = "smooth"

    @property
    def other(self) -> tuple[float, float, float]:
        """The other ankle in W (m)."""
        return self.other_ankle if self.other_ankle is not None else (0.0, -self.ankle_distance, 0.0)


STAND = DemoTarget("stand", (0.01, -0.05, 0.22))


def stance_steps() -> list[DemoTarget]:
    """Planted feet: a sway, a crouch, then the right foot lifted 2 cm (com_ik moves the COM over
    the left foot first, both feet bearing weight), carried 4 cm ahead and put down (com_ik
    lands it before moving the COM), lifted again, carried back and put down beside the left."""
    over_left = (0.01, -0.01, 0.22)  # above the left sole
    side, ahead = (0.0, -0.1, 0.0), (0.04, -0.1, 0.0)
    lifted, lifted_ahead = (0.0, -0.1, 0.02), (0.04, -0.1, 0.02)
    return [
        DemoTarget("sway left", (0.01, -0.025, 0.21)),
        DemoTarget("sway right", (0.01, -0.075, 0.21)),
        DemoTarget("crouch", (0.0, -0.05, 0.19)),
        DemoTarget("lift right", over_left, support="left", other_ankle=lifted,
                   note="weight shift, then the right foot 2 cm up"),
        DemoTarget("right ahead", over_left, support="left", other_ankle=lifted_ahead),
        DemoTarget("step stance", (0.03, -0.05, 0.21), other_ankle=ahead,
                   note="landing, then the COM: right foot 4 cm ahead"),
        DemoTarget("right up", over_left, support="left", other_ankle=lifted_ahead),
        DemoTarget("right back", over_left, support="left", other_ankle=lifted),
        DemoTarget("both feet", STAND.com, other_ankle=side, note="landing, then the COM"),
    ]


def demo_targets() -> list[DemoTarget]:
    """The demo sequence: the stand, the stance steps (planted feet, com_ik's smooth motion
    sequencing weight shifts, lifts and landings), then the paper's five cases in the paper's
    own formulation (free feet), back to the stand. Cases D and E set the ankles 0.2 m apart
    with both feet on the floor: a NAO cannot put its weight on one foot that wide, so it
    cannot step there and back; for them the commander streams its own ramp with
    ``motion: direct`` and the feet slide, as with any such command stream."""
    from .solver.paper_cases import PAPER_CASES, paper_to_w

    steps = [DemoTarget("stand", STAND.com, note="initial stand"), *stance_steps(), STAND]
    for name, case in PAPER_CASES.items():
        com, rpy, d = paper_to_w(case)
        paper = "paper (" + ", ".join(f"{v:g}" for v in case) + ")"
        motion = "direct" if d > 0.15 else "smooth"
        if name == "E":
            # back to the stand between the two unreachable cases: their closest postures bind
            # different limits, and the way straight from one to the other jerks the robot
            steps.append(replace(STAND, feet="free", motion="direct"))
        steps.append(DemoTarget(f"paper {name}", com, rpy, d, reachable=name in "ABC", note=paper,
                                feet="free", motion=motion))
    steps.append(replace(STAND, feet="free", motion="direct"))
    steps.append(replace(STAND, note="com_ik's smooth motion again"))
    return steps


def minimum_jerk(tau: float) -> float:
    """0 -> 1 over tau in [0, 1] with zero velocity and acceleration at both ends."""
    t = min(max(tau, 0.0), 1.0)
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


def transition_time(a: DemoTarget, b: DemoTarget, minimum: float) -> float:
    """s to go from ``a`` to ``b``: at least ``minimum`` (0: a step), longer for big changes
    (the COM at <= 5 cm/s, the torso at <= 0.25 rad/s, the feet apart at <= 2 cm/s: the feet
    slide on the floor then, and a real NAO would step instead)."""
    if minimum <= 0.0:
        return 0.0
    return max(minimum, math.dist(a.com, b.com) / 0.05,
               max(abs(x - y) for x, y in zip(a.rpy, b.rpy)) / 0.25,
               abs(a.ankle_distance - b.ankle_distance) / 0.02,
               math.dist(a.other, b.other) / 0.05)


def interpolate(a: DemoTarget, b: DemoTarget, s: float) -> DemoTarget:
    """The command a fraction ``s`` of the way from ``a`` to ``b`` (COM, angles, distance)."""
    def mix(u, v):
        return tuple(x + s * (y - x) for x, y in zip(u, v))

    if a.support != b.support and "right" in (a.support, b.support):
        return b  # W moves to the other ankle: no common frame to interpolate in
    return replace(b, com=mix(a.com, b.com), rpy=mix(a.rpy, b.rpy),
                   ankle_distance=a.ankle_distance + s * (b.ankle_distance - a.ankle_distance),
                   other_ankle=mix(a.other, b.other))
