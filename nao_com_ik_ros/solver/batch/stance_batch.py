"""Many targets in one stance mode: ``solve_batch`` with the stance keywords.

One ``feet`` mode for the whole batch; ``support`` one for all rows or one per row (N
strings: a gait's left and right single supports in one batch); ``other_ankle`` one
position for all rows or one per row ((N, 3)), ``ankle_distances`` and ``other_foot_yaw``
likewise ((N,)).

Free-feet stances, the paper's own and any other, go to the paper's vectorised batch
solver (``paper_batch``), and so do planted rows with no torso pitch and parallel feet, at
the feet's yaw (``StanceModes.free_feet``). Other planted rows: from ``_VECTORISED_FROM`` on,
their free descents run on arrays (``stance_descent``); the rows that do not converge
there, and all rows of a smaller batch, are solved one by one by :class:`StanceModes`
(each what a single solve gives). The batch never fails as a whole for a row's sake: a
row whose stance admits no posture gets the status ``infeasible_stance`` (its reason in
``stance_reasons``), the nominal leg posture and NaN for its COM.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Optional

import numpy as np

from ...exceptions import InfeasibleStanceError, InvalidInputError
from ...kinematics.forward_kinematics import body_poses
from ...kinematics.rotations import rpy_to_matrix
from ...model import LEG_JOINT_NAMES, NaoModel
from ..results.result_types import BatchResult, SolveStatus
from ..stances.stance_postures import NOMINAL_ANKLE_PITCH, NOMINAL_HIP_PITCH, NOMINAL_KNEE
from ..stances.stance_spec import BEARING, SUPPORT_MODES, StanceSpec, one_of, stance_spec
from ..stances.sole_overlap import apart_rows, placement_refusal
from ..stances.support_polygon import stability_margin, support_polygon
from ..stances.validation import finite_array
from .paper_batch import solve_batch, solve_rows
from .stance_descent import Descent, descend

if TYPE_CHECKING:
    from ..modes.paper_mode import PaperMode
    from ..modes.stance_modes import StanceModes
    from ..results.stance_results import StanceResult


@dataclass
class StanceBatchResult(BatchResult):
    """:class:`BatchResult` with each row's stance fields: ``feet``, ``support`` (a string, or
    (N,) strings when given per row),
    ``other_ankle`` (N, 3), ``torso_rpy`` (N, 3; planted: the yaw solved), ``foot_yaw``
    (N, 2) and ``support_margin`` (N,; NaN where the stance is infeasible). Both are worked
    out when first read: by FK for the paper's stance (the vectorised path), else from each
    row's result."""

    feet: str = "free"
    support: Any = "double"
    other_ankle: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    torso_rpy: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    _foot_yaw: Optional[np.ndarray] = field(default=None, repr=False)
    _support_margin: Optional[np.ndarray] = field(default=None, repr=False)
    _model: Optional[NaoModel] = field(default=None, repr=False, compare=False)
    _rows: Optional[dict[int, "StanceResult"]] = field(default=None, repr=False, compare=False)
    _arrays: Optional[tuple] = field(default=None, repr=False, compare=False)  #: rows solved on arrays

    def _worked_out(self) -> None:
        if self._support_margin is None:
            n = len(self.status)
            self._foot_yaw, self._support_margin = np.zeros((n, 2)), np.full(n, np.nan)
            if self._rows is None:
                _paper_margins(self, self.other_ankle, self._model)
            else:
                for i, r in self._rows.items():
                    self._foot_yaw[i], self._support_margin[i] = r.foot_yaw, r.support_margin
                self._rows = None
            if self._arrays is not None:
                rows, yaws, version, spec_of = self._arrays
                for i, yaw in zip(rows.tolist(), yaws):
                    spec = spec_of(i)
                    ankles = dict(zip("LR", spec.ankles))
                    polygon = support_polygon([(side, ankles[side][:2], yaw["LR".index(side)])
                                               for side in spec.bearing], version)
                    self._foot_yaw[i], self._support_margin[i] = yaw, stability_margin(self.com[i], polygon)
                self._arrays = None

    @property
    def foot_yaw(self) -> np.ndarray:
        self._worked_out()
        return self._foot_yaw

    @property
    def support_margin(self) -> np.ndarray:
        self._worked_out()
        return self._support_margin


#: rows from which a batch's free descents run on arrays (below: row by row, numpy's per-call
#: cost outweighs the rows); a row that does not converge there is solved on its own
_VECTORISED_FROM = 16


def _descend_on_arrays(modes: "StanceModes", supports: np.ndarray, other: np.ndarray,
                       other_yaw: np.ndarray, target: np.ndarray, rpy: np.ndarray, done: np.ndarray) -> Descent:
    """The free descents of the rows not ``done`` whose stance passes the checks of geometry
    alone on arrays (ankles within the legs' span, soles proved apart); ``supports`` (N,) each row's."""
    n = len(other)
    on_right = (supports == "right")[:, None]
    left, right = _ankles(supports, other)
    turned = np.broadcast_to(other_yaw, (n,))[:, None]
    t = np.where(on_right, np.concatenate([turned, np.zeros((n, 1))], 1), np.concatenate([np.zeros((n, 1)), turned], 1))
    psi = rpy[:, 2] if rpy.shape[1] == 3 else 0.5 * (t[:, 0] + t[:, 1])
    yaws = (t[:, 0], t[:, 1])
    fit = (_placement_clear(modes.solver, other, (left, right), yaws) & (np.linalg.norm(target, axis=1) <= 1e3)
           & ~done)
    rows = np.flatnonzero(fit)  # the others: StanceModes.solve decides (most are refused)
    psi, t = psi[rows], t[rows]
    ankles = (left[rows], right[rows])
    d = descend(modes.sm, target[rows], rpy[rows, 0], rpy[rows, 1], psi, ankles, t, modes.nominal_h,
                modes.solver.tolerance, modes.solver.max_iterations)
    return d._replace(rows=rows[d.rows])


def _supports(support: Any, n: int) -> np.ndarray:
    """Each row's support (N,), from one for all rows or one per row (each checked)."""
    if isinstance(support, str):
        return np.full(n, one_of("support", support, SUPPORT_MODES))
    try:
        rows = np.asarray(support, dtype=object)
    except (TypeError, ValueError):
        rows = None
    if rows is None or rows.shape != (n,):
        got = f"{len(rows)} values" if rows is not None and rows.ndim == 1 else repr(support)
        raise InvalidInputError("support", f"expected one of {', '.join(SUPPORT_MODES)} or {n} of them (one per row), "
                                           f"got {got}")
    bad = ~np.isin(rows, SUPPORT_MODES)  # numpy strings compare equal to theirs
    if bad.any():
        i = int(np.argmax(bad))
        value = str(rows[i]) if isinstance(rows[i], np.str_) else rows[i]
        raise InvalidInputError("support", f"row {i}: expected one of {', '.join(SUPPORT_MODES)}, got {value!r}")
    return rows.astype(str)


def _other_ankles(feet: str, supports: np.ndarray, ankle_distances: Any, other_ankle: Any,
                  other_foot_yaw: Optional[float], n: int) -> tuple[np.ndarray, StanceSpec]:
    """Each row's other ankle (N, 3), checked as ``stance_spec`` checks one (a bad row raises
    its error; each support's rows by its rules), and the stance of the first row."""
    if other_ankle is not None:
        others = np.asarray(other_ankle, dtype=float)
        others = finite_array("other_ankle", np.broadcast_to(others, (n, 3)) if others.shape == (3,) else others,
                              (n, 3))
        x, y, z = others.T
        # stance_spec's rules on every row: the first row that breaks one raises its error
        bad = (z < 0.0) | ((np.hypot(x, y) < 1e-3) & (z < 0.05)) | ((z != 0.0) & (supports == "double"))
        first = int(np.argmax(bad)) if bad.any() else 0
        spec = stance_spec(feet, str(supports[first]) if n else "double", None,
                           tuple(others[first].tolist()) if n else (0.0, -0.1, 0.0), other_foot_yaw)
        return others, spec
    d = np.broadcast_to(np.asarray(0.1 if ankle_distances is None else ankle_distances, dtype=float), (n,))
    d = finite_array("ankle_distances", d, (n,))
    if (d <= 0).any():
        raise InvalidInputError("ankle_distances", f"must be > 0 (first bad row {int(np.argmax(d <= 0))})")
    spec = stance_spec(feet, str(supports[0]) if n else "double", float(d[0]) if n else 0.1, None, other_foot_yaw)
    return np.stack([np.zeros(n), np.where(supports == "right", d, -d), np.zeros(n)], -1), spec


def _nominal_row() -> list[float]:
    leg = [0.0, 0.0, NOMINAL_HIP_PITCH, NOMINAL_KNEE, NOMINAL_ANKLE_PITCH, 0.0]
    return leg + leg


def solve_stance_batch(solver: "PaperMode", stance_modes: Callable[[], "StanceModes"], coms: Any, torso_rpys: Any,
                       ankle_distances: Any = None, *,
                       feet: str = "free", support: Any = "double", other_ankle: Any = None,
                       other_foot_yaw: Optional[float] = None) -> StanceBatchResult:
    """Solve N targets: ``coms`` (N, 3), ``torso_rpys`` (N, 3) — (N, 2) also in planted mode —
    and either ``ankle_distances`` (N,) or a scalar, or ``other_ankle`` (3,) or (N, 3).
    ``solver`` solves the paper's stance; ``stance_modes()`` gives the solver of the others."""
    target = finite_array("coms", coms, (-1, 3))
    n = len(target)
    rpy = np.asarray(torso_rpys, dtype=float) if torso_rpys is not None else np.zeros((n, 3))
    if rpy.ndim != 2 or rpy.shape[0] != n or rpy.shape[1] not in ((2, 3) if feet == "planted" else (3,)):
        raise InvalidInputError("torso_rpys", f"expected shape (N, 3){' or (N, 2)' if feet == 'planted' else ''}, "
                                              f"got {rpy.shape}")
    rpy = finite_array("torso_rpys", rpy, (n, rpy.shape[1]))
    if other_ankle is not None and ankle_distances is not None:
        raise InvalidInputError("other_ankle", "give either ankle_distances or other_ankle, not both")
    supports = _supports(support, n)
    if other_foot_yaw is not None and np.ndim(other_foot_yaw) == 1:  # one per row
        turned = finite_array("other_foot_yaw", other_foot_yaw, (n,))
        worst = int(np.argmax(np.abs(turned))) if n else 0
        other, spec0 = _other_ankles(feet, supports, ankle_distances, other_ankle,
                                     float(turned[worst]) if n else 0.0, n)  # its checks, on the widest
    else:
        other, spec0 = _other_ankles(feet, supports, ankle_distances, other_ankle, other_foot_yaw, n)
        turned = np.full(n, spec0.other_foot_yaw)
    solved_rpy = np.zeros((n, 3))
    solved_rpy[:, :rpy.shape[1]] = rpy
    support_out = support if isinstance(support, str) else supports  # as given: one, or per row

    def spec_of(i: int) -> StanceSpec:
        return StanceSpec(feet, str(supports[i]), tuple(other[i].tolist()), float(turned[i]))

    if feet == "free":  # the paper's vectorised batch, for its own stance and any other free-feet one
        if np.all(supports == "double") and np.all((other[:, 0] == 0.0) & (other[:, 1] < 0.0)):
            b = solve_batch(solver, target, rpy, -other[:, 1])
        else:
            b = _free_rows(solver, target, rpy, supports, other, spec_of)
        return StanceBatchResult(**{k: getattr(b, k) for k in BatchResult.__dataclass_fields__}, feet=feet,
                                 support=support_out, other_ankle=other, torso_rpy=solved_rpy, _model=solver.model)

    modes = stance_modes()
    joints = np.zeros((n, len(LEG_JOINT_NAMES)))
    com, torso = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    error, passes = np.full(n, np.inf), np.zeros(n, dtype=int)
    status = np.empty(n, dtype=object)
    reasons: dict[int, str] = {}
    rows: dict[int, "StanceResult"] = {}  # their foot yaws and margins are worked out when read
    # no torso pitch and parallel feet: free-feet rows at the feet's yaw (StanceModes.free_feet)
    upright = np.flatnonzero(modes.free_feet(rpy[:, 0], rpy[:, 1], np.zeros(n), turned))
    if len(upright):
        free_rpy = np.zeros((len(upright), 3))
        free_rpy[:, 0] = rpy[upright, 0]
        b = _free_rows(solver, target[upright], free_rpy, supports[upright], other[upright],
                       lambda i: spec_of(int(upright[i])))
        posed = b.status != SolveStatus.INFEASIBLE_STANCE.value
        for i in np.flatnonzero(~posed).tolist():  # as a planted row without posture: nominal legs, NaN COM
            row = int(upright[i])
            status[row], reasons[row], joints[row] = b.status[i], b.stance_reasons[i], _nominal_row()
        upright = upright[posed]
        for out, values in ((joints, b.joint_positions), (com, b.com), (error, b.com_error),
                            (torso, b.torso_position), (passes, b.iterations), (status, b.status)):
            out[upright] = values[posed]
        solved_rpy[upright, 2] = 0.0
    vector = (_descend_on_arrays(modes, supports, other, turned, target, rpy, status != None)  # noqa: E711
              if n - len(upright) >= _VECTORISED_FROM else None)
    if vector is not None and not len(vector.rows):
        vector = None
    if vector is not None:
        d = vector
        joints[d.rows] = np.stack([d.h, *d.postures.legs[0][:5], d.h, *d.postures.legs[1][:5]], -1)
        com[d.rows], error[d.rows], torso[d.rows], passes[d.rows] = d.postures.com, d.error, d.p, d.passes
        status[d.rows] = SolveStatus.CONVERGED.value
        solved_rpy[d.rows, 2] = d.psi
    for i in np.flatnonzero(status == None).tolist():  # noqa: E711 (elementwise)
        try:
            r = modes.solve(target[i].tolist(), rpy[i].tolist(), spec_of(i))
        except InfeasibleStanceError as e:
            status[i] = SolveStatus.INFEASIBLE_STANCE.value
            reasons[i] = str(e)
            joints[i] = _nominal_row()
            continue
        joints[i] = [r.joint_positions[name] for name in LEG_JOINT_NAMES]
        com[i], error[i], torso[i], passes[i] = r.com, r.com_error, r.torso_position, r.iterations
        status[i] = r.status.value
        solved_rpy[i] = r.torso_rpy
        rows[i] = r
    return StanceBatchResult(status=status.astype(str), com_error=error, iterations=passes, joint_positions=joints,
                             joint_names=LEG_JOINT_NAMES, com=com, torso_position=torso, stance_reasons=reasons,
                             feet=feet, support=support_out, other_ankle=other, torso_rpy=solved_rpy, _rows=rows,
                             _arrays=_array_rows(vector, upright, solver.model.version, spec_of))


def _array_rows(vector: Optional[Descent], upright: np.ndarray, version: str, spec_of: Callable) -> Optional[tuple]:
    """The rows solved on arrays and their feet's yaws (the upright ones' held at 0), for
    :class:`StanceBatchResult`'s margins."""
    rows, yaws = [upright], [np.zeros((len(upright), 2))]
    if vector is not None:
        rows.append(vector.rows), yaws.append(vector.postures.yaw)
    rows = np.concatenate(rows)
    return (rows, np.concatenate(yaws), version, spec_of) if len(rows) else None


def _ankles(supports: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) ankles (N, 3) of rows with ``supports`` (N,) and ``other`` ankles (N, 3)."""
    on_right = (supports == "right")[:, None]  # the right foot at W's origin, the left the other
    return np.where(on_right, other, 0.0), np.where(on_right, 0.0, other)


def _placement_clear(solver: "PaperMode", other: np.ndarray, ankles: tuple[np.ndarray, np.ndarray],
                     yaws: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Per row, whether the checks of ``placement_refusal`` pass on arrays (the ankles within
    the legs' span, the soles at ``yaws`` proved apart); a row they do not clear may still
    pass ``placement_refusal`` itself."""
    return ((np.linalg.norm(other, axis=1) <= solver.max_ankle_distance)
            & apart_rows(ankles[0], yaws[0], ankles[1], yaws[1], solver.model.version))


def _free_rows(solver: "PaperMode", target: np.ndarray, rpy: np.ndarray, supports: np.ndarray, other: np.ndarray,
               spec_of: Callable[[int], StanceSpec]) -> BatchResult:
    """Free-feet rows by the paper's batch, the rows refused by their placement alone
    (``placement_refusal``) set aside first: those the checks on arrays do not clear."""
    ankles = _ankles(supports, other)
    clear = _placement_clear(solver, other, ankles, (rpy[:, 2], rpy[:, 2]))
    refused = {}
    for i in np.flatnonzero(~clear).tolist():
        refusal = placement_refusal(spec_of(i), float(rpy[i, 2]), solver.max_ankle_distance, solver.model.version)
        if refusal is not None:
            refused[i] = str(refusal)
    return solve_rows(solver, target, rpy, ankles, spec_of, refused)


def _paper_margins(out: StanceBatchResult, other: np.ndarray, model: NaoModel) -> None:
    """Foot yaws and margins of the rows of the paper's batch (free feet), from each row's
    posture by FK."""
    n = len(out.status)
    supports = np.full(n, out.support) if isinstance(out.support, str) else np.asarray(out.support)
    left, right = _ankles(supports, other)
    for i in range(n):
        if out.status[i] == SolveStatus.INFEASIBLE_STANCE.value:
            continue
        poses = body_poses(model, dict(zip(out.joint_names, out.joint_positions[i])))
        r = rpy_to_matrix(*out.torso_rpy[i])
        yaws = []
        for side in "LR":
            x = r @ poses[side + "AnkleRoll"][0][:, 0]
            yaws.append(float(np.arctan2(x[1], x[0])))
        out._foot_yaw[i] = yaws
        feet = {"L": ("L", left[i][:2], yaws[0]), "R": ("R", right[i][:2], yaws[1])}
        polygon = support_polygon([feet[side] for side in BEARING[str(supports[i])]], model.version)
        out._support_margin[i] = stability_margin(out.com[i], polygon)
