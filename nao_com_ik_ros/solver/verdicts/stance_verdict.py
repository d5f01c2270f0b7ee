"""Whether a planted stance has a posture, decided without iterating where it can be.

The answers, cheapest first (``StanceModes._feasible_start`` asks when neither the start
nor the nominal torso position is a posture; ``_blame`` asks for its variants):

1. **impossible, proved**: ``stance_mode_feasibility.StanceGeometry``'s necessary conditions
   fail (the hips' reach first, a few µs; then its cells, 0.05–0.5 ms);
2. **possible, witnessed**: ``stance_witness.PostureSampler`` finds a sample of the legs'
   joint spaces inside every limit, and the exact evaluation there
   (``PostureSurface.at``, which holds both feet's yaws to 1e-7 rad) confirms it.
   That posture is returned: a proof that one exists, and the start the projections use
   when theirs fail;
3. **impossible, sampled**: no proof either way, and the sampler's nearest miss m (the other
   leg's worst limit violation, rad, a leg's reach over a 0.1 m lever; at least the other
   foot's yaw error) is m ≥ :data:`FAR_MISS`; or, after zooming in on the nearest
   samples (``PostureSampler.refine``, :data:`REFINE_LEVELS` levels, each 3× finer), still
   m ≥ :data:`FAR_REFINED`. A posture could still hide in a sliver between the samples, so
   this is a measured check, like the paper mode's (``stance_feasibility``):
   ``stance_refusal_check.refusal_check`` solves 4,000 random requests, half of them absurd,
   and searches every refused stance again (a sampler far denser than any here, then 40
   projection steps from each of its 16 nearest samples and 5 nominal torso heights). With
   the thresholds here (seed 79): of 648 planted refusals not for overlapping soles it
   found a posture for 1 (0.15 %): none of 449 proved, none of 12 sampled, none of 71
   zoomed in, 1 of 116 refused by the projections after an undecided verdict. Lower
   thresholds refused postures: 2 of 216 at FAR_MISS = 0.25; at FAR_REFINED = 0.12, 3 of
   20,000 stances built around a posture (``test_stance_verdict``'s), zoomed misses of
   0.13–0.15 rad.

Anything else is undecided (``Verdict(None, None, near=…)``): the caller projects from
its tries, then from the nearest samples, then takes a closer look (:meth:`closer_look`:
finer grids, zoomed in, and projections from its nearest samples); only
when all of that fails is the stance refused. Over 12,000 random requests (seeds 79–81,
``stance_refusal_check.random_request``) the closer look's planted grid
(:data:`CLOSER_PLANTED`) rescues as many undecided stances (7) as one more than three times
as dense, in a third of the time (7 ms against 20).
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Callable, NamedTuple, Optional, Sequence

from ..stances.planted_surface import YAW_TOLERANCE, PostureSurface
from .stance_mode_feasibility import StanceGeometry
from ..stances.stance_postures import StanceEvaluation, StanceModel, StancePostures
from .stance_feasibility import FAR_MISS, FAR_REFINED, NEAR_STARTS
from .stance_witness import REFINE_LEVELS, Candidate, PostureSampler

# FAR_MISS (rad): a sampler's nearest miss this far from fitting refuses the stance, and
# FAR_REFINED the same after zooming in (measured: module doc); NEAR_STARTS: an undecided
# stance's least violating samples handed back as starts for projections. The free-feet
# check (``stance_feasibility``) looks closer by the same thresholds.
CLOSER_FREE, CLOSER_PLANTED = (17, 13, 9), (9, 7, 5, 20)  #: the closer look's grids (measured: module doc)
CLOSER_STARTS = 10  #: the closer look's least violating grid samples handed back as starts
NEAR_STEPS = 8  #: projection steps from each of those starts


class Verdict(NamedTuple):
    """A witness posture, or why there is none; both None: undecided."""

    posture: Optional[StanceEvaluation]
    impossible: Optional[str]  #: a sentence for the error message
    proved: bool = False  #: the refusal is a proof (else the sampled check)
    near: tuple[Candidate, ...] = ()  #: undecided: the sampler's least violating samples, starts for projections


class StanceVerdicts:
    """The decisions of the module doc for one NAO model (built once per solver)."""

    def __init__(self, sm: StanceModel, geometry: StanceGeometry) -> None:
        self.sm = sm
        self.geometry = geometry
        self.sampler = PostureSampler(sm)
        self.sampler.keep_nearest = NEAR_STARTS
        self._closer: Optional[PostureSampler] = None
        self.far_miss = FAR_MISS  #: rad (attributes so that a test can move them)
        self.far_refined = FAR_REFINED
        self.proofs = True  #: False: no refusal at all (a test's reference: witnesses and projections only)
        #: how often each verdict was reached: "proved", "witness", "sampled", "zoomed", "undecided"
        self.counts: Counter = Counter()

    def decide(self, ps: StancePostures, likely: bool = False, quick: bool = False) -> Verdict:
        """The verdict on ``ps``'s stance (its target and upper body only shape the witness).
        ``likely``: a posture is expected: the sampler first, else the proofs first (the cells
        cost about as much as the samples). ``quick`` (a refused stance's variants, which only
        pick the field the error names): the free-feet samples alone (stances with no pitch
        and parallel feet only, taken as free feet at h = 0), then the cells."""
        verdict = self._quick(ps) if quick else self._decide(ps, likely)
        kind = ("witness" if verdict.posture is not None else "undecided" if verdict.impossible is None else
                "proved" if verdict.proved else "zoomed" if self.sampler.refined else "sampled")
        self.counts[kind] += 1
        return verdict

    def _quick(self, ps: StancePostures) -> Verdict:
        """:meth:`decide` with ``quick``: the hips' proof, a free-feet witness (only where the
        pitch is 0 and the feet parallel: stance_modes' doc), the cells, then for those
        stances the free-feet samples zoomed in on and the sampled check. A proof and a
        witness cannot both exist, so the cells come before the zooming in, which costs more."""
        g = self.geometry
        args = (ps.roll, ps.pitch, ps.ankles, ps.yaw_targets)
        self.sampler.refined = False
        if self.proofs:
            why = g._hips(*args)
            if why is not None:
                return Verdict(None, why, True)
        # no pitch and parallel feet: the free-feet samples (at h = 0, ψ at the feet's yaw)
        # are the whole check, as StanceGeometry.impossible takes them
        as_free = ps.pitch == 0.0 and ps.yaw_targets[0] == ps.yaw_targets[1]
        if as_free:
            found = self._sampled(ps, self.sampler, planted_grid=False)
            if found is not None:
                return Verdict(found, None)
        if self.proofs:
            why = g._cells(*args)
            if why is not None:
                return Verdict(None, why, True)
        if as_free and self.sampler.miss < self.far_miss:
            self.sampler.refined = True
            found = self._checked(ps, self.sampler.refine(REFINE_LEVELS))
            if found is not None:
                return Verdict(found, None)
        if not self.proofs:
            return Verdict(None, None)
        miss, zoomed = self.sampler.miss, self.sampler.refined
        if as_free and miss >= (self.far_refined if zoomed else self.far_miss):
            return Verdict(None, f"no sample of the legs' joint spaces inside their limits comes within "
                                 f"{miss:.3f} rad of fitting both legs" + (" (zoomed in)" if zoomed else ""))
        return Verdict(None, None)

    def _decide(self, ps: StancePostures, likely: bool) -> Verdict:
        g = self.geometry
        args = (ps.roll, ps.pitch, ps.ankles, ps.yaw_targets)
        if self.proofs:
            why = g._hips(*args)
            if why is not None:
                return Verdict(None, why, True)
            if not likely:
                why = g._cells(*args)
                if why is not None:
                    return Verdict(None, why, True)
        found = self.witness(ps, refine_below=self.far_miss)
        if found is not None:
            return Verdict(found, None)
        if not self.proofs:
            return Verdict(None, None, near=tuple(self.sampler.nearest))
        if likely:
            why = g._cells(*args)
            if why is not None:
                return Verdict(None, why, True)
        miss, zoomed = self.sampler.miss, self.sampler.refined
        if miss >= (self.far_refined if zoomed else self.far_miss):
            return Verdict(None, f"no sample of the legs' joint spaces inside their limits comes within "
                                 f"{miss:.3f} rad of fitting both legs" + (" (zoomed in)" if zoomed else ""))
        return Verdict(None, None, near=tuple(self.sampler.nearest))

    def closer_look(self, ps: StancePostures) -> tuple[Optional[StanceEvaluation], tuple[Candidate, ...]]:
        """:meth:`witness` with finer grids (:data:`CLOSER_FREE`, :data:`CLOSER_PLANTED`; an
        undecided stance's last look before it is refused: a few ms), and when it finds none,
        its least violating samples (zoomed in on, then the grid's) as starts for projections.
        The sampler keeps state between calls: one solver is not for several threads at once."""
        if self._closer is None:
            self._closer = PostureSampler(self.sm, CLOSER_FREE, CLOSER_PLANTED)
            self._closer.keep_nearest = CLOSER_STARTS
        found = self.witness(ps, self._closer)
        return found, () if found is not None else tuple(self._closer.nearest)

    def witness(self, ps: StancePostures, sampler: Optional[PostureSampler] = None,
                refine_below: float = math.inf) -> Optional[StanceEvaluation]:
        """A posture of ``ps``'s stance from the sampler, checked exactly; None if none found.
        When the samples miss by less than ``refine_below`` (rad), also from finer samples
        around the nearest ones (``PostureSampler.refine``)."""
        sampler = self.sampler if sampler is None else sampler
        sampler.refined = False
        found = self._sampled(ps, sampler)
        if found is None and sampler.miss < refine_below:
            sampler.refined = True
            found = self._checked(ps, sampler.refine(REFINE_LEVELS))
        return found

    def _checked(self, ps: StancePostures, candidates: list[Candidate]) -> Optional[StanceEvaluation]:
        """The first of ``candidates`` the exact evaluation confirms as a posture, or None."""
        surface = PostureSurface(ps)
        for c in candidates:
            ev = surface.at(c.p, guess=(c.psi, c.hyp))  # (ψ, h) completed from the candidate's
            if ev.feasible:
                return ev
        return None

    def _sampled(self, ps: StancePostures, sampler: PostureSampler,
                 planted_grid: bool = True) -> Optional[StanceEvaluation]:
        """:meth:`witness` from the sampler's grids alone (``planted_grid`` False: only by the
        free-feet shortcut)."""
        yl, yr = ps.yaw_targets
        if ps.pitch == 0.0 and yl == yr:
            # no pitch: each foot's yaw is the torso's for any hip roll at h = 0 (stance_modes'
            # doc), so the free-feet samples with ψ at the feet's yaw are planted postures
            c = sampler.free(ps.roll, 0.0, yl, 0.0, ps.ankles)
            if c is not None:
                ev = ps.evaluate((*c.p, yl, 0.0))
                if ev.feasible and max(abs(e) for e in ps.yaw_error(ev)) <= YAW_TOLERANCE:
                    return ev
        if not planted_grid:
            return None
        return self._checked(ps, sampler.planted(ps.roll, ps.pitch, ps.ankles, ps.yaw_targets))


def project_from(project: Callable[[PostureSurface, StanceEvaluation, int], Optional[StanceEvaluation]],
                 surface: PostureSurface, near: Sequence[Candidate]) -> Optional[StanceEvaluation]:
    """``project`` (``StanceModes.project``, :data:`NEAR_STEPS` steps) from each sampled
    start of ``near``, completed from their (ψ, h); the first posture found."""
    for c in near:
        start = surface.at(c.p, guess=(c.psi, c.hyp))
        found = project(surface, start, NEAR_STEPS)
        if found is not None:
            return found
    return None
