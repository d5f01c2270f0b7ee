"""The LM step of the paper's section 2: the halving/doubling damping rule, limit clamping,
and the 2-DOF "point this link along V0" problem of eq. 4."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros.kinematics.rotations import axis_angle_matrix
from nao_com_ik_ros.solver.levenberg_marquardt import DampingRule, clamp, levenberg_marquardt


# --------------------------------------------------------------------------- the damping rule

def test_damping_rule_halves_on_accept_and_doubles_on_reject():
    rule = DampingRule(0.5)
    rule.accept()
    assert rule.damping == 0.25
    rule.accept()
    assert rule.damping == 0.125
    rule.reject()
    assert rule.damping == 0.25
    rule.reject()
    rule.reject()
    assert rule.damping == 1.0


def test_damping_rule_saturates():
    rule = DampingRule(1.0, minimum=0.25, maximum=4.0)
    for _ in range(5):
        rule.accept()
    assert rule.damping == 0.25
    for _ in range(10):
        rule.reject()
    assert rule.damping == 4.0


def test_damping_rule_step_is_eq_1():
    """Δθ = −(JᵀJ + λ·s·I)⁻¹ Jᵀ F, with λ scaled by s = tr(JᵀJ)/n; λ → 0 is Gauss–Newton,
    large λ a short step along −JᵀF."""
    rng = np.random.default_rng(0)
    jac, res = rng.normal(size=(4, 3)), rng.normal(size=4)
    jtj = jac.T @ jac
    s = np.trace(jtj) / 3
    for lam in (1e-12, 0.1, 3.0):
        step = DampingRule(lam).step(jac, res)
        np.testing.assert_allclose(step, -np.linalg.solve(jtj + lam * s * np.eye(3), jac.T @ res), rtol=1e-12)
    gauss_newton = -np.linalg.lstsq(jac, res, rcond=None)[0]
    np.testing.assert_allclose(DampingRule(1e-14).step(jac, res), gauss_newton, rtol=1e-9)
    big = DampingRule(1e8).step(jac, res)
    gradient = -(jac.T @ res)
    assert np.dot(big, gradient) / (np.linalg.norm(big) * np.linalg.norm(gradient)) == pytest.approx(1.0, abs=1e-6)


class Recorder:
    """A 1-D residual F(x) = atan(x − c): Gauss–Newton overshoots far from the root, so
    steps get rejected. Records every evaluation (x, the point the step started from)."""

    def __init__(self, c: float = 0.0):
        self.c = c
        self.trials: list[tuple[float, float | None]] = []
        self.current: float | None = None

    def residual(self, x):
        self.trials.append((float(x[0]), self.current))
        return np.array([math.atan(x[0] - self.c)])

    def jacobian(self, x):
        self.current = float(x[0])
        return np.array([[1.0 / (1.0 + (x[0] - self.c) ** 2)]])


def inferred_dampings(rec: Recorder) -> list[tuple[float, bool]]:
    """(λ, accepted) of every LM trial, from the step taken: for 1-D, Δx = −F/(J·(1 + λ))."""
    out = []
    x_kept = rec.trials[0][0]
    f_kept = abs(math.atan(x_kept - rec.c))
    for x, start in rec.trials[1:]:
        assert start == x_kept  # the step starts from the last kept point
        f, j = math.atan(start - rec.c), 1.0 / (1.0 + (start - rec.c) ** 2)
        lam = -f / (j * (x - start)) - 1.0
        accepted = abs(math.atan(x - rec.c)) < f_kept
        out.append((lam, accepted))
        if accepted:
            x_kept, f_kept = x, abs(math.atan(x - rec.c))
    return out


def test_lm_halves_damping_after_an_accepted_step_and_doubles_after_a_rejected_one():
    rec = Recorder()
    result = levenberg_marquardt(rec.residual, rec.jacobian, np.array([3.0]), damping=0.01,
                                 max_steps=60, step_tolerance=1e-14)
    trials = inferred_dampings(rec)
    assert trials[0][0] == pytest.approx(0.01, rel=1e-6)
    assert not trials[0][1], "the first Gauss–Newton step from x = 3 must overshoot"
    assert any(a for _, a in trials) and sum(not a for _, a in trials) >= 2
    for (lam, accepted), (next_lam, _) in zip(trials, trials[1:]):
        expected = lam / 2 if accepted else lam * 2
        if expected > 1e-6:  # tiny λ vanish against the step's rounding
            assert next_lam == pytest.approx(expected, rel=1e-6)
    # the kept points only ever lower ‖F‖, and the root is found
    assert all(b < a for a, b in zip(result.history, result.history[1:]))
    assert abs(result.x[0]) < 1e-9
    assert result.norm == pytest.approx(abs(math.atan(result.x[0])))


def test_rejected_steps_keep_the_iterate():
    rec = Recorder()
    levenberg_marquardt(rec.residual, rec.jacobian, np.array([3.0]), damping=0.01, max_steps=3)
    # three rejected overshoots in a row: every trial started from x0
    assert [start for _, start in rec.trials[1:]] == [3.0, 3.0, 3.0]
    lams = [lam for lam, _ in inferred_dampings(rec)]
    assert lams == pytest.approx([0.01, 0.02, 0.04], rel=1e-6)


def test_lm_stops_when_the_step_is_below_tolerance_and_on_residual_tolerance():
    lin = lambda x: np.array([2.0 * x[0] - 1.0, x[1] + 3.0])  # noqa: E731
    jac = lambda x: np.array([[2.0, 0.0], [0.0, 1.0]])  # noqa: E731
    r = levenberg_marquardt(lin, jac, np.zeros(2), damping=1e-3, step_tolerance=1e-12)
    np.testing.assert_allclose(r.x, [0.5, -3.0], atol=1e-10)
    assert r.stalled or r.norm < 1e-12
    r = levenberg_marquardt(lin, jac, np.zeros(2), damping=1e-3, residual_tolerance=1e-2)
    assert r.norm <= 1e-2 and r.steps <= 3
    calls = []
    r = levenberg_marquardt(lin, jac, np.zeros(2), should_stop=lambda: calls.append(1) or len(calls) > 2)
    assert r.steps == 2


# --------------------------------------------------------------------------- clamping

def test_clamp():
    x = np.array([-2.0, 0.5, 3.0])
    np.testing.assert_array_equal(clamp(x, np.array([-1.0, 0.0, 0.0]), np.array([1.0, 1.0, 2.0])),
                                  [-1.0, 0.5, 2.0])
    np.testing.assert_array_equal(clamp(x, None, None), x)
    np.testing.assert_array_equal(clamp(x, np.full(3, -1.0), None), [-1.0, 0.5, 3.0])
    np.testing.assert_array_equal(clamp(x, None, np.full(3, 1.0)), [-2.0, 0.5, 1.0])


def test_every_iterate_is_clamped_and_the_optimum_sits_on_the_bound():
    """F(x) = x − t with t outside the box: every evaluated point inside [lower, upper], the
    answer on the bound nearest to t."""
    target = np.array([2.0, -5.0, 0.3])
    lower, upper = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    seen = []

    def residual(x):
        seen.append(x.copy())
        return x - target

    r = levenberg_marquardt(residual, lambda x: np.eye(3), np.array([5.0, 5.0, -5.0]),
                            lower=lower, upper=upper, damping=1.0)
    assert len(seen) > 2
    for x in seen:
        assert np.all(x >= lower) and np.all(x <= upper), x
    np.testing.assert_allclose(r.x, [1.0, -1.0, 0.3], atol=1e-9)
    assert r.x[0] == upper[0] and r.x[1] == lower[1]


def test_projection_that_fails_counts_as_a_rejected_step():
    calls = []

    def project(x):
        calls.append(x.copy())
        return None if x[0] > 0.5 else x  # a "feasible set" x ≤ 0.5 that refuses, not clamps

    r = levenberg_marquardt(lambda x: x - 2.0, lambda x: np.eye(1), np.array([0.0]), project=project,
                            damping=1e-3, max_steps=40)
    assert r.x[0] <= 0.5
    assert r.norm < 2.0  # some step toward the target was accepted
    with pytest.raises(ValueError):
        levenberg_marquardt(lambda x: x, lambda x: np.eye(1), np.array([1.0]), project=lambda x: None)


# --------------------------------------------------------------------------- eq. 4

V_ZERO = np.array([0.0, 0.0, 1.0])  # the link along z at α = β = 0
AXIS_A, AXIS_B = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)  # roll then pitch, like the ankle


def pointing(v0):
    """F(α, β) = T_α·T_β·V(0) − V0 and its Jacobian (paper eq. 4)."""
    ka = np.array([[0, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # [x]×
    kb = np.array([[0, 0, 1], [0, 0, 0], [-1, 0, 0]], float)  # [y]×

    def residual(t):
        return axis_angle_matrix(AXIS_A, t[0]) @ axis_angle_matrix(AXIS_B, t[1]) @ V_ZERO - v0

    def jacobian(t):
        ta, tb = axis_angle_matrix(AXIS_A, t[0]), axis_angle_matrix(AXIS_B, t[1])
        return np.column_stack((ka @ ta @ tb @ V_ZERO, ta @ kb @ tb @ V_ZERO))

    return residual, jacobian


def direction(alpha, beta):
    return axis_angle_matrix(AXIS_A, alpha) @ axis_angle_matrix(AXIS_B, beta) @ V_ZERO


def test_pointing_jacobian_is_right():
    residual, jacobian = pointing(direction(0.2, -0.4))
    t, h = np.array([0.3, 0.1]), 1e-6
    numeric = np.column_stack([(residual(t + h * e) - residual(t - h * e)) / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(jacobian(t), numeric, atol=1e-9)


@pytest.mark.parametrize("alpha,beta", [(0.3, -0.5), (-0.7, 0.9), (0.05, 0.02), (1.2, -1.1)])
def test_pointing_problem_converges(alpha, beta):
    residual, jacobian = pointing(direction(alpha, beta))
    r = levenberg_marquardt(residual, jacobian, np.zeros(2), lower=np.full(2, -1.5), upper=np.full(2, 1.5))
    assert r.norm < 1e-10
    np.testing.assert_allclose(r.x, [alpha, beta], atol=1e-8)
    # closed form of eq. 14 for this chain: v = (sin β, −sin α cos β, cos α cos β)
    v = direction(alpha, beta)
    assert math.asin(v[0]) == pytest.approx(r.x[1], abs=1e-8)
    assert math.atan2(-v[1], v[2]) == pytest.approx(r.x[0], abs=1e-8)


def test_pointing_problem_with_a_binding_limit_sits_on_the_bound():
    """The target needs α = 0.6 but α ≤ 0.35: the result has α exactly on the bound, every
    iterate inside, and β the best one for that α (a 1-D search agrees)."""
    target = direction(0.6, 0.4)
    residual, jacobian = pointing(target)
    lower, upper = np.array([-0.4, -1.2]), np.array([0.35, 1.2])
    seen = []

    def recording(t):
        seen.append(t.copy())
        return residual(t)

    r = levenberg_marquardt(recording, jacobian, np.zeros(2), lower=lower, upper=upper)
    for t in seen:
        assert np.all(t >= lower) and np.all(t <= upper)
    assert r.x[0] == upper[0]
    assert r.norm > 1e-3  # unreachable
    betas = np.linspace(-1.2, 1.2, 24001)
    norms = [np.linalg.norm(residual(np.array([upper[0], b]))) for b in betas]
    best = betas[int(np.argmin(norms))]
    assert r.x[1] == pytest.approx(best, abs=2e-4)
    assert r.norm <= min(norms) + 1e-9
    # and no point in the box does better (coarse grid)
    grid = [np.linalg.norm(residual(np.array([a, b])))
            for a in np.linspace(-0.4, 0.35, 31) for b in np.linspace(-1.2, 1.2, 49)]
    assert r.norm <= min(grid) + 1e-9
