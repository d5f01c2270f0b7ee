"""Whether a stance-mode stance has a posture, decided without iterating where it can be.

Three answers, from the fastest:

1. **impossible, proved**: ``stance_mode_feasibility.StanceGeometry``'s necessary conditions
   fail (the hips' reach first, a few µs; then its cells);
2. **possible, witnessed**: ``stance_witness.PostureSampler`` finds a sample of the legs'
   joint spaces inside every limit, and the exact evaluation there (``StancePostures``;
   planted: ``PostureSurface.at``, which holds both feet's yaws to 1e-7 rad) confirms it:
   that posture is returned, a proof that one exists;
3. **impossible, sampled**: no proof either way, and the sampler's nearest miss is farther
   than :data:`FAR_MISS` from fitting. A posture could still hide in a sliver between the
   samples, so this one is a measured check, like the paper mode's
   (``stance_feasibility``): against a thorough search (many starts, many projection
   steps) over thousands of random requests, half of them absurd, see
   ``test/test_stance_verdict.py`` and the README.

Anything else is left undecided (``Verdict(None, None)``) for the caller's projections.
"""
from __future__ import annotations

import weakref
from typing import NamedTuple, Optional

from .planted_surface import YAW_TOLERANCE, PostureSurface
from .stance_mode_feasibility import StanceGeometry
from .stance_postures import StanceEvaluation, StanceModel, StancePostures
from .stance_witness import Candidate, PostureSampler

#: rad: a sampler's nearest miss this far from fitting refuses the stance (measured: module doc)
FAR_MISS = 0.25
CLOSER_FREE, CLOSER_PLANTED = (17, 13, 9), (13, 9, 7, 19)  #: the closer look's grids
NEAR_STARTS = 4  #: an undecided stance's least violating samples handed back as starts for projections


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
        self.far_miss = FAR_MISS  #: rad (an attribute so that a test can switch the sampled check off)
        self.proofs = True  #: False: no refusal at all (a test's reference: witnesses and projections only)

    def decide(self, ps: StancePostures, likely: bool = False) -> Verdict:
        """The verdict on ``ps``'s stance (its target and upper body only shape the witness).
        ``likely``: a posture is expected (a variant of a refused stance): the sampler first,
        else the proofs first (the cells cost about as much as the samples)."""
        g = self.geometry
        args = (ps.roll, ps.pitch, ps.ankles, ps.planted)
        if self.proofs:
            why = g._hips(*args, ps.fixed_yaw, ps.yaw_targets)
            if why is not None:
                return Verdict(None, why, True)
            if not likely:
                why = g._cells(*args, ps.fixed_yaw, ps.fixed_hyp, ps.yaw_targets)
                if why is not None:
                    return Verdict(None, why, True)
        found = self.witness(ps)
        if found is not None:
            return Verdict(found, None)
        if not self.proofs:
            return Verdict(None, None, near=tuple(self.sampler.nearest))
        if likely:
            why = g._cells(*args, ps.fixed_yaw, ps.fixed_hyp, ps.yaw_targets)
            if why is not None:
                return Verdict(None, why, True)
        miss = self.sampler.miss
        if miss >= self.far_miss:
            return Verdict(None, f"no sample of the legs' joint spaces inside their limits comes within "
                                 f"{miss:.3f} rad of fitting both legs")
        return Verdict(None, None, near=tuple(self.sampler.nearest))

    def closer_look(self, ps: StancePostures) -> Optional[StanceEvaluation]:
        """:meth:`witness` with grids twice as fine in every direction (an undecided stance's
        last look before it is refused: several ms)."""
        if self._closer is None:
            self._closer = PostureSampler(self.sm, CLOSER_FREE, CLOSER_PLANTED)
        return self.witness(ps, self._closer)

    def witness(self, ps: StancePostures, sampler: Optional[PostureSampler] = None) -> Optional[StanceEvaluation]:
        """A posture of ``ps``'s stance from the sampler, checked exactly; None if none found."""
        sampler = self.sampler if sampler is None else sampler
        if not ps.planted:
            c = sampler.free(ps.roll, ps.pitch, ps.fixed_yaw, ps.fixed_hyp, ps.ankles)
            if c is None:
                return None
            ev = ps.evaluate(c.p)
            return ev if ev.feasible else None
        yl, yr = ps.yaw_targets
        if ps.pitch == 0.0 and yl == yr:
            # no pitch: each foot's yaw is the torso's for any hip roll at h = 0 (stance_modes'
            # doc), so the free-feet samples with ψ at the feet's yaw are planted postures
            c = sampler.free(ps.roll, 0.0, yl, 0.0, ps.ankles)
            if c is not None:
                ev = ps.evaluate((*c.p, yl, 0.0))
                if ev.feasible and max(abs(e) for e in ps.yaw_error(ev)) <= YAW_TOLERANCE:
                    return ev
        surface = PostureSurface(ps)
        for c in sampler.planted(ps.roll, ps.pitch, ps.ankles, ps.yaw_targets):
            # the chord Jacobian at the candidate, then (ψ, h) completed to hold both yaws there
            ev = surface.at(c.p, guess=surface.calibrate(c.p, c.psi, c.hyp))
            if ev.feasible:
                return ev
        return None


_VERDICTS: "weakref.WeakKeyDictionary[StanceGeometry, StanceVerdicts]" = weakref.WeakKeyDictionary()


def verdicts_for(geometry: StanceGeometry) -> StanceVerdicts:
    """The :class:`StanceVerdicts` of one solver's geometry (built on first use, kept with it)."""
    verdicts = _VERDICTS.get(geometry)
    if verdicts is None:
        verdicts = _VERDICTS[geometry] = StanceVerdicts(geometry.sm, geometry)
    return verdicts
