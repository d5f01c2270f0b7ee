"""A motion as a sequence of segments (COM moves and swing-foot moves), each in its stance.

Every segment is expressed in its own stance's W (the support ankle's frame), so the
reference's frame moves where the support foot changes: :meth:`MotionSequence.at` says
which stance a time belongs to, and what the reference is there.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..solver.stance_spec import StanceSpec
from .com_segment import SegmentSamples
from .state import ReferenceState


@dataclass
class ReferencePoint:
    """The reference at one time: COM (m), its velocity and acceleration, the planned ZMP
    (m, W's ground plane), the torso roll/pitch/yaw (rad), the stance with the other ankle
    where it is then, and the segment it comes from."""

    com: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    zmp: np.ndarray
    torso_rpy: tuple[float, float, float]
    stance: StanceSpec
    segment: int
    time_left: float


class MotionSequence:
    """Segments played one after the other; times in s from the sequence's start."""

    def __init__(self, segments: Sequence) -> None:
        if not segments:
            raise ValueError("a motion needs at least one segment")
        self.segments = list(segments)
        self.starts = np.concatenate([[0.0], np.cumsum([s.duration for s in self.segments])])

    @property
    def duration(self) -> float:
        return float(self.starts[-1])

    def segment_index(self, t: float) -> int:
        return int(min(len(self.segments) - 1, max(0, np.searchsorted(self.starts, t, side="right") - 1)))

    def at(self, t: float) -> ReferencePoint:
        """The reference at time ``t`` (s; held at the end beyond the duration)."""
        i = self.segment_index(t)
        segment = self.segments[i]
        local = min(max(t - self.starts[i], 0.0), segment.duration)
        sample = segment.sample([local])
        stance = segment.stance
        if segment.kind == "swing":
            stance = StanceSpec(stance.feet, stance.support, tuple(float(v) for v in sample.other_ankle[0]),
                                stance.other_foot_yaw)
        return ReferencePoint(sample.com[0], sample.velocity[0], sample.acceleration[0], sample.zmp[0],
                              tuple(float(v) for v in sample.torso_rpy[0]), stance, i,
                              max(0.0, self.duration - t))

    def state_at(self, t: float) -> ReferenceState:
        """The reference state at ``t`` (what a re-plan starts from), in that time's W."""
        i = self.segment_index(t)
        return self.segments[i].state_at(min(max(t - self.starts[i], 0.0), self.segments[i].duration))

    def sample(self, times) -> list[ReferencePoint]:
        return [self.at(float(t)) for t in np.atleast_1d(times)]

    def samples(self, rate: float) -> tuple[np.ndarray, list[SegmentSamples]]:
        """Sample times at ``rate`` (Hz) over the whole motion and each segment's samples."""
        times = np.arange(0.0, self.duration, 1.0 / rate)
        times = np.append(times[times < self.duration - 1e-9], self.duration)  # the end exactly
        out = []
        for i, segment in enumerate(self.segments):
            local = times[(times >= self.starts[i]) & (times < self.starts[i + 1] + (i == len(self.segments) - 1))]
            out.append(segment.sample(np.clip(local - self.starts[i], 0.0, segment.duration)))
        return times, out
