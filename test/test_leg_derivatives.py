"""The closed-form linearisation of the COM and the 22 constraints (``leg_derivatives``,
``TorsoSpace.linearise``) against central differences of the exact closed form."""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers_solver import random_reachable_targets
from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.kinematics.rotations import rpy_entries
from nao_com_ik_ros.solver.stances.sole_overlap import paper_stance_ankles

STEP = 1e-7  # m


@pytest.fixture(scope="module", params=["v40", "v50"])
def solver(request):
    return ComIkSolver(request.param)


def _stance(solver, target):
    return solver.paper.space.stance((0.0, 0.0, 0.0), rpy_entries(*target.torso_rpy),
                                      paper_stance_ankles(target.ankle_distance),
                               solver.paper.zero_pose_moment)


def _central(solver, stance, p, direction):
    """(∂COM/∂direction, ∂g/∂direction) by central differences of the closed form."""
    space = solver.paper.space
    plus = space.evaluate(stance, tuple(p + STEP * direction))
    minus = space.evaluate(stance, tuple(p - STEP * direction))
    com = (np.array(space.com(stance, plus)) - np.array(space.com(stance, minus))) / (2 * STEP)
    g = (np.array(space.values(plus)) - np.array(space.values(minus))) / (2 * STEP)
    return com, g


def test_linearisation_matches_central_differences_inside(solver):
    """Away from full stretch every entry of J and G is the derivative of the closed form."""
    space, checked = solver.paper.space, 0
    for target in random_reachable_targets(40, seed=71, model=solver.model.version):
        stance = _stance(solver, target)
        ev = space.evaluate(stance, tuple(target.torso_position))
        if min(-ev.legs[0].reach_excess, -ev.legs[1].reach_excess) < 2e-3:
            continue  # near full stretch the COM bends like a square root: tested below
        lin = space.linearise(stance, ev, None)
        assert not lin.stretched
        jac, grads = np.array(lin.jacobian), np.array(lin.gradients)
        for k in range(3):
            com, g = _central(solver, stance, np.array(ev.p), np.eye(3)[k])
            np.testing.assert_allclose(jac[:, k], com, rtol=1e-5, atol=1e-6)
            np.testing.assert_allclose(grads[:, k], g, rtol=1e-5, atol=1e-4 * (1.0 + np.abs(g).max()))
        checked += 1
    assert checked >= 20


def test_linearisation_at_full_stretch(solver):
    """With a leg straight: along the reach sphere J and G are the closed form's derivatives,
    along its normal J is the model's nominal one (the closed form's is infinite there)."""
    space, checked = solver.paper.space, 0
    nominal = np.linalg.inv(np.reshape(solver.paper.initial_inverse_jacobian, (3, 3)))
    for target in random_reachable_targets(40, seed=72, model=solver.model.version):
        stance = _stance(solver, target)
        inside = space.evaluate(stance, tuple(target.torso_position))
        frame = stance.frames[0]
        m, q = np.reshape(frame.m, (3, 3)), np.array(frame.q)
        centre = m.T @ q  # the torso position that puts the left hip on its ankle
        # out along the ray from the centre until the left leg is straight
        p0 = np.array(inside.p)
        ray = (p0 - centre) / np.linalg.norm(p0 - centre)
        reach = solver.model.legs.thigh_length + solver.model.legs.tibia_length
        p = centre + ray * (reach - 1e-9)
        ev = space.evaluate(stance, tuple(p))
        if not ev.feasible or -ev.legs[1].reach_excess < 1e-3:
            continue
        lin = space.linearise(stance, ev, nominal)
        assert lin.stretched
        jac, grads = np.array(lin.jacobian), np.array(lin.gradients)
        np.testing.assert_allclose(jac @ ray, nominal @ ray, atol=1e-12)
        tangent = np.cross(ray, [0.0, 0.0, 1.0] if abs(ray[2]) < 0.9 else [1.0, 0.0, 0.0])
        tangent /= np.linalg.norm(tangent)
        # along the sphere: p(a) = centre + R(a)·(p − centre), R turning ray towards tangent
        turn = 1e-6
        on_sphere = [centre + (reach - 1e-9) * (math.cos(a) * ray + math.sin(a) * tangent) for a in (turn, -turn)]
        plus, minus = (space.evaluate(stance, tuple(x)) for x in on_sphere)
        length = 2.0 * (reach - 1e-9) * math.sin(turn)
        com = (np.array(space.com(stance, plus)) - np.array(space.com(stance, minus))) / length
        np.testing.assert_allclose(jac @ tangent, com, rtol=1e-3, atol=1e-4)
        g = (np.array(space.values(plus)) - np.array(space.values(minus))) / length
        smooth = [i for i in range(22) if i not in (2, 12)]  # the straight knee's limits: a √ there
        np.testing.assert_allclose((grads @ tangent)[smooth], g[smooth], rtol=1e-3, atol=1e-3)
        assert np.all(np.isfinite(grads))
        checked += 1
    assert checked >= 10
