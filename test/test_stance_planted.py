"""Planted feet: each foot's yaw fixed, the torso yaw and HipYawPitch solved."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError
from nao_com_ik_ros.solver.stances.stance_postures import StanceModel, StancePostures
from nao_com_ik_ros.bench.stance_benchmark import random_stance_targets
from scipy.optimize import least_squares

from test_stance_helpers import assert_stance_result

SOLVER = ComIkSolver(model="v50")


def test_issue_example_feet_stay_planted():
    """The issue's example: free feet turn by ~7°; planted, both stay at yaw 0 and the torso
    yaw is solved. Here NAO's LHipRoll limit binds 0.96 mm short (checked against SLSQP)."""
    free = SOLVER.solve(com=(0.01, -0.03, 0.2), torso_rpy=(0.1, 0.25, 0.05), ankle_distance=0.1)
    assert math.degrees(free.foot_yaw[0]) == pytest.approx(6.9, abs=0.05)
    assert math.degrees(free.foot_yaw[1]) == pytest.approx(7.2, abs=0.05)
    r = SOLVER.solve((0.01, -0.03, 0.2), (0.1, 0.25), ankle_distance=0.1, feet="planted")
    assert_stance_result(SOLVER, r, "planted", "double", (0.0, -0.1, 0.0))
    assert r.torso_rpy[:2] == (0.1, 0.25) and r.torso_rpy[2] != 0.0
    assert str(r.status) == "unreachable" and r.binding_joint == "LHipRoll"
    assert r.com_error == pytest.approx(0.96e-3, abs=0.02e-3)


def test_planted_random_targets_by_independent_fk():
    """≥ 500 random reachable planted targets (FK-made): all converge, and FK confirms
    the feet's yaws, flat soles, ankle positions, limits and the COM."""
    targets = random_stance_targets("v50", "planted", 520, seed=11)
    converged = 0
    for t in targets:
        r = SOLVER.solve(t.com, t.torso_rpy, feet="planted", other_ankle=t.spec.other_ankle)
        assert_stance_result(SOLVER, r, "planted", "double", t.spec.other_ankle)
        converged += str(r.status) == "converged"
    assert converged == len(targets)


def test_planted_needs_hip_yaw_pitch_when_pitched():
    """The math finding: with the torso pitched and HipYawPitch held at 0, no planted posture
    reaches a generic COM (5 equations, 4 unknowns); the solver's has HipYawPitch ≠ 0.
    With pitch 0 the planted posture is the paper's with torso yaw 0 and HipYawPitch 0."""
    target, rpy, d = (0.0, -0.055, 0.21), (-0.09, -0.22), 0.12
    r = SOLVER.solve(target, rpy, ankle_distance=d, feet="planted")
    assert str(r.status) == "converged" and abs(r.joint_positions["LHipYawPitch"]) > 5e-3
    sm = StanceModel(SOLVER.model)
    ps = StancePostures(sm, rpy[0], rpy[1], ((0, 0, 0), (0, -d, 0)), (0.0, 0.0), sm.fixed_moment(None), target,
                        0.0)

    def residual(v):  # torso position and yaw; HipYawPitch held at 0
        ev = ps.evaluate((v[0], v[1], v[2], v[3], 0.0))
        return np.array(ps.residual(ev) + list(ps.yaw_error(ev)))
    fit = least_squares(residual, list(r.torso_position) + [r.torso_rpy[2]], xtol=1e-15, ftol=1e-15)
    assert np.abs(fit.fun).max() > 1e-4  # no exact solution with HipYawPitch 0

    flat = SOLVER.solve((0.01, -0.05, 0.2), (0.05, 0.0), feet="planted")
    paper = SOLVER.solve((0.01, -0.05, 0.2), (0.05, 0.0, 0.0), 0.1)
    assert abs(flat.torso_rpy[2]) < 1e-6 and abs(flat.joint_positions["LHipYawPitch"]) < 1e-6
    assert flat.com == pytest.approx(paper.com, abs=1e-3)


def test_planted_with_no_pitch_and_parallel_feet_is_the_free_feet_solve():
    """No torso pitch and parallel feet: at HipYawPitch 0 each foot's yaw is the torso's for
    any hip roll, so the planted stance is the free-feet one with the torso at the feet's yaw
    (0) and is solved as that: the same posture to the bit, reachable or not, warm-started
    alike, reported as a planted result. A stance without posture is refused with a planted
    stance's error naming the field."""
    rng = np.random.default_rng(41)
    statuses = set()
    for i in range(24):
        support = ("double", "left", "right")[i % 3]
        sign = 1.0 if support == "right" else -1.0
        other = (float(rng.uniform(-0.03, 0.03)), sign * float(rng.uniform(0.09, 0.13)),
                 0.0 if support == "double" else float(rng.uniform(0.0, 0.03)))
        com = (float(rng.normal(0.0, 0.02)), sign * 0.05, float(rng.uniform(0.18, 0.33)))
        roll = float(rng.normal(0.0, 0.1))
        kw = {"support": support, "other_ankle": other}
        planted = SOLVER.solve(com, (roll, 0.0), feet="planted", **kw)
        free = SOLVER.solve(com, (roll, 0.0, 0.0), feet="free", **kw)
        assert_stance_result(SOLVER, planted, "planted", support, other)
        assert planted.other_foot_yaw == 0.0 and planted.torso_rpy == (roll, 0.0, 0.0)
        assert planted.status == free.status and planted.joint_positions == free.joint_positions
        np.testing.assert_array_equal(planted.torso_position, free.torso_position)
        statuses.add(str(planted.status))
        moved = (com[0] + 0.004, com[1], com[2] - 0.003)
        warm = SOLVER.solve(moved, (roll, 0.0), initial=planted, feet="planted", **kw)
        assert warm.joint_positions == SOLVER.solve(moved, (roll, 0.0, 0.0), initial=free, feet="free",
                                                    **kw).joint_positions
    assert statuses == {"converged", "unreachable"}
    with pytest.raises(InfeasibleStanceError, match="no planted-feet double-support posture") as refused:
        SOLVER.solve((0.0, -0.2, 0.2), (0.0, 0.0), feet="planted", ankle_distance=0.4)
    assert refused.value.field == "ankle_distance"
    # a torso turned over: each sole's total pitch is π, so the feet point against the torso,
    # whose yaw is then π (the planted path's; the free-feet solve at yaw 0 has no posture)
    other = (-0.024080677093375094, -0.10521126931334637, 0.0)
    over = SOLVER.solve((0.0, -0.054, 0.2), (3.053, 0.0), feet="planted", other_ankle=other)
    assert_stance_result(SOLVER, over, "planted", "double", other)
    assert abs(abs(over.torso_rpy[2]) - math.pi) < 1e-9


def test_planted_other_foot_yaw_and_step():
    r = SOLVER.solve((0.03, -0.05, 0.2), (0.0, 0.15), feet="planted", other_ankle=(0.05, -0.11, 0.0),
                     other_foot_yaw=0.12)
    assert_stance_result(SOLVER, r, "planted", "double", (0.05, -0.11, 0.0), 0.12)
    assert str(r.status) == "converged"


def test_planted_unreachable_is_closest_feasible_and_names_the_binding():
    for com in ((0.0, -0.05, 0.35), (0.2, -0.05, 0.2), (0.0, 0.3, 0.15), (1e6, -1e6, 1e6)):
        r = SOLVER.solve(com, (0.0, 0.2), feet="planted")
        assert_stance_result(SOLVER, r, "planted", "double", (0.0, -0.1, 0.0))
        assert str(r.status) == "unreachable"
        assert r.binding_joint and r.binding_joint in r.reason or "leg" in r.reason
        assert r.error_history == sorted(r.error_history, reverse=True)


def _closest_by_scan(t, com) -> float:
    """The reference for an unreachable planted target: a 1 cm grid of torso positions
    within 12 cm of the target's posture, each completed to the posture holding both feet's
    yaws (the definition of a planted posture), and the closest five feasible ones polished
    by a compass search down to 20 µm. It knows nothing of the solver's search."""
    from nao_com_ik_ros.solver.stances.planted_surface import PostureSurface

    sm = SOLVER.stance_modes.sm
    ps = StancePostures(sm, t.torso_rpy[0], t.torso_rpy[1], t.spec.ankles, t.spec.foot_yaw_targets,
                        sm.fixed_moment(None), com, 0.0)
    surface = PostureSurface(ps)
    c, grid = np.array(t.torso_position), np.arange(-0.12, 0.121, 0.01)
    found = []
    for dx in grid:
        for dy in grid:
            for dz in np.arange(-0.12, 0.05, 0.01):
                ev = surface.at((c[0] + dx, c[1] + dy, c[2] + dz), guess=(t.torso_yaw, 0.0))
                if ev.feasible:
                    found.append((ps.com_error(ev), ev))
    closest = math.inf
    for error, ev in sorted(found, key=lambda f: f[0])[:5]:
        step = 0.005
        while step > 2e-5:
            moved = False
            for k, sign in ((0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1)):
                p = list(ev.p)
                p[k] += sign * step
                trial = surface.at(p, near=ev)
                if trial.feasible and ps.com_error(trial) < error:
                    ev, error, moved = trial, ps.com_error(trial), True
            if not moved:
                step *= 0.5
        closest = min(closest, error)
    return closest


@pytest.mark.parametrize("kind", ["planted", "single"])
def test_planted_unreachable_answers_are_the_closest_feasible_posture(kind):
    """Targets 4 cm–1 m beyond reachable planted ones: the answer within 3 mm of the
    reference scan's closest COM, and at most 0.1 mm farther at the median (the scan's grid
    can miss a thin part of the set, so it may be farther than the answer)."""
    rng = np.random.default_rng(5)
    gaps = []
    for t in random_stance_targets("v50", kind, 8, seed=3):
        direction = rng.normal(size=3)
        com = tuple((np.array(t.com) + direction / np.linalg.norm(direction) * rng.uniform(0.04, 1.0)).tolist())
        r = SOLVER.solve(com, t.torso_rpy, feet="planted", support=t.spec.support, other_ankle=t.spec.other_ankle,
                         other_foot_yaw=t.spec.other_foot_yaw)
        assert_stance_result(SOLVER, r, "planted", t.spec.support, t.spec.other_ankle, t.spec.other_foot_yaw)
        gaps.append(r.com_error - _closest_by_scan(t, com))
    gaps = np.array(gaps)
    print(f"\ngap to the reference: median {np.median(gaps) * 1e3:.3f} mm, max {gaps.max() * 1e3:.3f} mm")
    assert gaps.max() <= 3e-3 and np.median(gaps) <= 1e-4, gaps


def test_planted_torso_rpy_forms_and_warm_start():
    a = SOLVER.solve((0.01, -0.05, 0.2), (0.05, 0.1), feet="planted")
    # the yaw in three values is a guess only: to a tolerance where the COM pins the posture
    # down (at 0.5 mm, postures whose yaws differ by 1e-4 rad both converge), the same answer
    tight = ComIkSolver(model="v50", tolerance=1e-7)
    same = [tight.solve((0.01, -0.05, 0.2), rpy, feet="planted") for rpy in ((0.05, 0.1), (0.05, 0.1, 0.3))]
    assert same[0].torso_rpy[2] == pytest.approx(same[1].torso_rpy[2], abs=1e-5)
    warm = SOLVER.solve((0.012, -0.05, 0.2), (0.05, 0.1), initial=a, feet="planted")
    assert_stance_result(SOLVER, warm, "planted", "double", (0.0, -0.1, 0.0))
    assert warm.iterations <= a.iterations
    by_angles = SOLVER.solve((0.012, -0.05, 0.2), (0.05, 0.1), initial=a.joint_positions, feet="planted")
    assert str(by_angles.status) == "converged"


def test_planted_bad_input_names_the_field():
    cases = [
        (dict(feet="rooted"), "feet"),
        (dict(feet="planted", support="both"), "support"),
        (dict(feet="free", other_foot_yaw=0.1), "other_foot_yaw"),
        (dict(feet="planted", other_foot_yaw=float("nan")), "other_foot_yaw"),
        (dict(feet="planted", other_ankle=(0.0, -0.1, 0.01)), "other_ankle"),
        (dict(feet="planted", other_ankle=(0.0, float("inf"), 0.0)), "other_ankle"),
        (dict(feet="planted", ankle_distance=0.1, other_ankle=(0.0, -0.1, 0.0)), "other_ankle"),
        (dict(feet="planted", ankle_distance=-0.1), "ankle_distance"),
    ]
    for kw, field in cases:
        with pytest.raises(InvalidInputError) as e:
            SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.0), **kw)
        assert e.value.field == field, (kw, e.value)
    with pytest.raises(InvalidInputError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), (0.0,), feet="planted")
    assert e.value.field == "torso_rpy"
    # the shared HipYawPitch turns the feet apart: 2.5 rad is beyond it (proved from the
    # geometry), 1.5 rad is not (a posture with HipYawPitch ≈ 0.74 rad) and must not be refused
    # (the ankles 0.15 m apart: at 0.1 m a foot turned by 1.5 rad overlaps the other sole)
    with pytest.raises(InfeasibleStanceError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.0), feet="planted", other_foot_yaw=2.5, ankle_distance=0.15)
    assert e.value.field == "other_foot_yaw" and "soles overlap" not in str(e.value)
    turned = SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.0), feet="planted", other_foot_yaw=1.5, ankle_distance=0.15)
    assert_stance_result(SOLVER, turned, "planted", "double", (0.0, -0.15, 0.0), 1.5)
    with pytest.raises(InfeasibleStanceError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.0), feet="planted", ankle_distance=0.6)
    assert e.value.field == "ankle_distance"


def test_yaw_conditions_match_the_feet_yaws_and_their_derivatives():
    """The planted completion's closed-form conditions f = (x_P × d)·e_θ*: zero exactly where
    the leg's closed form puts the foot at its target yaw (f ≈ −|k|·sin(yaw − yaw*)), and
    the analytic Jacobian equals central differences."""
    import numpy as np

    from nao_com_ik_ros.solver.stances.planted_surface import PostureSurface

    sm = StanceModel(SOLVER.model)
    rng = np.random.default_rng(0)
    for _ in range(20):
        targets = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3))
        ps = StancePostures(sm, rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3),
                            ((0.0, 0.0, 0.0), (rng.uniform(-0.05, 0.05), -0.1, rng.uniform(0.0, 0.03))),
                            targets, sm.fixed_moment(None), (0.0, 0.0, 0.2), 0.0)
        surface = PostureSurface(ps)
        u = [rng.uniform(-0.03, 0.03), rng.uniform(-0.08, -0.02), rng.uniform(0.2, 0.25),
             rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)]
        f, jac = surface.conditions(u[:3], u[3], u[4])
        ev = ps.evaluate(u)
        for side in range(2):
            error = ev.yaw[side] - targets[side]
            assert np.sign(f[side]) == -np.sign(np.sin(error))
            assert 0.05 < abs(f[side] / np.sin(error)) < 0.3  # |k|: about a leg's length
        for k in range(5):
            a, b = list(u), list(u)
            a[k] += 1e-6
            b[k] -= 1e-6
            fd = (np.array(surface.conditions(a[:3], a[3], a[4])[0])
                  - np.array(surface.conditions(b[:3], b[3], b[4])[0])) / 2e-6
            assert abs(fd[0] - jac[0][k]) < 1e-8 and abs(fd[1] - jac[1][k]) < 1e-8
        solved = surface.complete(u[:3], u[3], u[4])
        if solved is not None:  # where it converges, the closed form's feet hold their yaws
            held = ps.evaluate((*u[:3], *solved))
            assert max(abs(e) for e in ps.yaw_error(held)) < 1e-9



@pytest.mark.parametrize("kind", ["planted", "step", "single"])
def test_linearisation_on_the_planted_surface_matches_central_differences(kind):
    """The constrained search's first-order model in closed form (the legs' derivatives, the
    completion's by implicit differentiation) against central differences of completed
    postures along the surface."""
    from nao_com_ik_ros.solver.stances.planted_space import PlantedSpace, limits
    from nao_com_ik_ros.solver.stances.planted_surface import PostureSurface

    modes = SOLVER.stance_modes
    for t in random_stance_targets("v50", kind, 12, seed=4):
        r = SOLVER.solve(t.com, t.torso_rpy, feet="planted", support=t.spec.support, other_ankle=t.spec.other_ankle,
                         other_foot_yaw=t.spec.other_foot_yaw)
        ps = StancePostures(modes.sm, t.torso_rpy[0], t.torso_rpy[1], t.spec.ankles, t.spec.foot_yaw_targets,
                            modes.sm.fixed_moment(None), t.com, 0.0)
        surface = PostureSurface(ps)
        ev = surface.at(tuple(r.torso_position), guess=(r.torso_rpy[2], r.joint_positions["LHipYawPitch"]))
        lin = PlantedSpace(surface).linearise(ps, ev)
        jc, jg = np.array(lin.jacobian), np.array(lin.gradients)
        for k in range(3):
            plus, minus = list(ev.p), list(ev.p)
            plus[k] += 1e-6
            minus[k] -= 1e-6
            a, b = surface.at(plus, near=ev), surface.at(minus, near=ev)
            dc = (np.array(a.com) - np.array(b.com)) / 2e-6
            dg = (np.array(limits(ps, a)) - np.array(limits(ps, b))) / 2e-6
            assert np.abs(dc - jc[:, k]).max() < 1e-5
            assert np.abs(dg - jg[:, k]).max() < 1e-5 * (1.0 + np.abs(dg).max())


@pytest.mark.parametrize("kind", ["planted", "step", "single"])
def test_hip_yaw_pitch_derivatives_in_closed_form_match_central_differences(kind):
    """∂g/∂h and the COM's ∂X_c/∂h at fixed torso pose (the legs' frames turning with h, the
    pelvis bodies with them), against central differences, h across its range."""
    from nao_com_ik_ros.kinematics.rotations import yaw_turned
    from nao_com_ik_ros.solver.legs.leg_linearisation import linearise_legs
    from nao_com_ik_ros.solver.stances.planted_space import limits

    sm = SOLVER.stance_modes.sm
    rng = np.random.default_rng(6)
    checked = 0
    for t in random_stance_targets("v50", kind, 8, seed=2):
        ps = StancePostures(sm, t.torso_rpy[0], t.torso_rpy[1], t.spec.ankles, t.spec.foot_yaw_targets,
                            sm.fixed_moment(None), t.com, 0.0)
        for h in rng.uniform(-0.5, 0.3, 3):
            u = (*t.torso_position, t.torso_yaw + rng.uniform(-0.2, 0.2), h)
            ev = ps.evaluate(u)
            if ev.legs[0].reach_excess > 0.0 or ev.legs[1].reach_excess > 0.0:
                continue
            _, _, _, _, (dg, dm) = linearise_legs(sm.leg_gradients, ev.frames, ev.p, ev.legs, 1.0 / sm.mass,
                                                  sm.nominal_jacobian, sm.axes)
            plus, minus = ps.evaluate((*u[:4], h + 1e-6)), ps.evaluate((*u[:4], h - 1e-6))
            numeric = (np.array(limits(ps, plus)) - np.array(limits(ps, minus)))[:22] / 2e-6
            assert np.abs(numeric - np.array(dg)).max() < 1e-6 * (1.0 + np.abs(numeric).max())
            _, pa, pb = sm.pelvis_terms
            pelvis = [-math.sin(h) * pa[k] + math.cos(h) * pb[k] for k in range(3)]
            r = yaw_turned(ps.r0, math.cos(u[3]), math.sin(u[3]))
            dc = [(sum(r[3 * k + j] * pelvis[j] for j in range(3)) + dm[k]) / sm.mass for k in range(3)]
            assert np.abs((np.array(plus.com) - np.array(minus.com)) / 2e-6 - dc).max() < 1e-7
            checked += 1
    assert checked >= 12
