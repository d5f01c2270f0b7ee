"""The closed-form leg (paper eq. 9–14) against the plain forward kinematics: round trips on
random feasible leg configurations, the leg's mass moment, reach, scalar vs array ops."""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers_solver import leg_frame_for
from nao_com_ik_ros.kinematics.forward_kinematics import body_poses
from nao_com_ik_ros.kinematics.rotations import axis_angle_matrix
from nao_com_ik_ros.model import load_model
from nao_com_ik_ros.solver.numerics.array_ops import ARRAY, SCALAR
from nao_com_ik_ros.solver.legs.leg_kinematics import SOLVED_SUFFIXES, LegBodies, solve_leg

VERSIONS = ("v33", "v40", "v50")


def rz(a: float) -> np.ndarray:
    return axis_angle_matrix((0.0, 0.0, 1.0), a)


class LegCase:
    """A random leg configuration placed in W with its sole flat: the torso orientation is
    chosen so that the foot's axes in W are Rz(foot_yaw), the torso position so that the
    ankle is at ``ankle_w``."""

    def __init__(self, model, side: str, rng, hip_yaw_pitch: float = 0.0, min_knee: float = 0.02):
        self.model, self.side, self.hip_yaw_pitch = model, side, hip_yaw_pitch
        names = [side + s for s in SOLVED_SUFFIXES]
        self.angles = []
        for name in names:
            j = model.joints[name]
            lo = max(j.lower, min_knee) if name.endswith("KneePitch") else j.lower
            self.angles.append(float(rng.uniform(lo, j.upper)))
        self.joints = dict(zip(names, self.angles))
        self.joints[side + "HipYawPitch"] = hip_yaw_pitch
        poses = body_poses(model, self.joints)
        foot_rot, ankle_t = poses[side + "AnkleRoll"]
        self.foot_yaw = float(rng.uniform(-math.pi, math.pi))
        self.rotation = rz(self.foot_yaw) @ foot_rot.T  # torso T→W
        self.ankle_w = rng.uniform(-0.1, 0.1, 3)
        self.torso_position = self.ankle_w - self.rotation @ ankle_t
        self.hip_t = poses[side + "HipYawPitch"][1]
        self.ankle_t = ankle_t
        # is the configuration on the closed form's branch? knee ≥ 0 (given), the ankle below
        # the hip in the hip-roll frame, and the summed pitch within (−π, π)
        roll_rot = poses[side + "HipRoll"][0]
        v = roll_rot.T @ (ankle_t - self.hip_t)
        roll, pitch, knee, ankle_pitch, _ = self.angles
        self.on_branch = -v[2] > 0.01 and abs(pitch + knee + ankle_pitch) < math.pi - 0.01
        self.bodies = LegBodies.from_model(model, side)
        self.frame = leg_frame_for(self.bodies, self.rotation, self.ankle_w, hip_yaw_pitch)

    def solve(self):
        return solve_leg(self.bodies, self.frame, *self.torso_position.tolist(), SCALAR)

    def fk_moment_w(self) -> np.ndarray:
        """Σ m·(r − hip) of the five bodies below the hip-roll joint, in W axes, by FK."""
        poses = body_poses(self.model, self.joints)
        moment = np.zeros(3)
        for name in self.bodies.names:
            rot, pos = poses[name]
            joint = self.model.joints[name]
            moment += joint.mass * (pos + rot @ np.asarray(joint.com) - self.hip_t)
        return self.rotation @ moment


def placed(model, side, angles, hip_yaw_pitch, rotation, torso_position):
    """Ankle position and axes in W of a leg at ``angles`` with the torso at the given pose."""
    joints = dict(zip([side + s for s in SOLVED_SUFFIXES], angles))
    joints[side + "HipYawPitch"] = hip_yaw_pitch
    rot, pos = body_poses(model, joints)[side + "AnkleRoll"]
    return torso_position + rotation @ pos, rotation @ rot


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("side", "LR")
@pytest.mark.parametrize("hip_yaw_pitch", [0.0, -0.4, 0.3])
def test_round_trip_recovers_the_angles(version, side, hip_yaw_pitch):
    model = load_model(version)
    rng = np.random.default_rng([VERSIONS.index(version), "LR".index(side), int(10 * hip_yaw_pitch) + 10])
    on_branch = 0
    for _ in range(150):
        case = LegCase(model, side, rng, hip_yaw_pitch)
        sol = case.solve()
        assert sol.reach_excess <= 1e-15
        assert sol.reach_excess == pytest.approx(
            np.linalg.norm(case.ankle_t - case.hip_t) - model.legs.thigh_length - model.legs.tibia_length,
            abs=1e-12)
        angles = list(sol[:5])
        # whatever branch: the solution puts the ankle in place and the sole flat, exactly
        ankle, foot = placed(model, side, angles, hip_yaw_pitch, case.rotation, case.torso_position)
        np.testing.assert_allclose(ankle, case.ankle_w, rtol=0, atol=1e-12)
        np.testing.assert_allclose(foot[:, 2], [0.0, 0.0, 1.0], rtol=0, atol=1e-12)
        assert sol.knee >= 0.0
        if case.on_branch:
            on_branch += 1
            np.testing.assert_allclose(angles, case.angles, rtol=0, atol=1e-9)
            yaw = math.atan2(foot[1, 0], foot[0, 0])
            assert abs(math.remainder(yaw - case.foot_yaw, 2 * math.pi)) < 1e-9
    assert on_branch >= 100  # most random configurations are on the branch


@pytest.mark.parametrize("version", VERSIONS)
def test_leg_moment_matches_forward_kinematics(version):
    model = load_model(version)
    rng = np.random.default_rng(31)
    for side in "LR":
        for hyp in (0.0, -0.6):
            for _ in range(60):
                case = LegCase(model, side, rng, hyp)
                if not case.on_branch:
                    continue
                np.testing.assert_allclose(case.solve().moment, case.fk_moment_w(), rtol=0, atol=1e-14)


def test_leg_bodies_from_model():
    model = load_model("v50")
    for side in "LR":
        b = LegBodies.from_model(model, side)
        assert b.names == tuple(side + s for s in SOLVED_SUFFIXES)
        assert b.lower == tuple(model.joints[n].lower for n in b.names)
        assert b.upper == tuple(model.joints[n].upper for n in b.names)
        assert b.moving_mass == pytest.approx(sum(model.joints[n].mass for n in b.names), rel=1e-15)
        np.testing.assert_array_equal(b.hip_origin, model.joints[side + "HipYawPitch"].origin)
        assert (b.thigh, b.tibia) == (model.legs.thigh_length, model.legs.tibia_length)


def test_out_of_reach_reports_the_excess_and_stays_finite():
    model = load_model("v50")
    bodies = LegBodies.from_model(model, "L")
    frame = leg_frame_for(bodies, np.eye(3), np.zeros(3), 0.0)
    reach = model.legs.thigh_length + model.legs.tibia_length
    for height, dx in ((0.4, 0.0), (0.3, 0.1), (0.085 + reach + 1e-3, 0.0), (1e6, 3.0)):
        p = np.array([dx, -0.05, height])  # hip directly above the ankle when dx = 0
        sol = solve_leg(bodies, frame, *p.tolist(), SCALAR)
        distance = np.linalg.norm(np.array([-dx, 0.0, -(height - 0.085)]))
        assert sol.reach_excess == pytest.approx(distance - reach, rel=1e-12)
        assert sol.reach_excess > 0.0
        assert all(math.isfinite(v) for v in sol[:5]) and all(math.isfinite(v) for v in sol.moment)
        assert sol.knee == 0.0
    # exactly at full stretch, straight down: knee 0 and everything zero
    sol = solve_leg(bodies, frame, 0.0, -0.05, 0.085 + reach, SCALAR)
    assert sol.reach_excess == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(list(sol[:5]), [0.0] * 5, atol=1e-7)


@pytest.mark.parametrize("side", "LR")
@pytest.mark.parametrize("hip_yaw_pitch", [0.0, -0.5])
def test_scalar_and_array_ops_agree(side, hip_yaw_pitch):
    model = load_model("v50")
    rng = np.random.default_rng(77)
    cases = [LegCase(model, side, rng, hip_yaw_pitch) for _ in range(200)]
    bodies = cases[0].bodies
    rotations = np.stack([c.rotation for c in cases])
    ankles = np.stack([c.ankle_w for c in cases])
    # some torso positions out of reach, to compare the clipped branch too
    p = np.stack([c.torso_position for c in cases])
    p[::7] += np.array([0.0, 0.0, 0.3])
    frame = leg_frame_for(bodies, rotations, ankles, hip_yaw_pitch)
    batch = solve_leg(bodies, frame, p[:, 0], p[:, 1], p[:, 2], ARRAY)
    for i, c in enumerate(cases):
        single_frame = leg_frame_for(bodies, c.rotation, c.ankle_w, hip_yaw_pitch)
        single = solve_leg(bodies, single_frame, *p[i].tolist(), SCALAR)
        for k in range(6):
            assert batch[k][i] == pytest.approx(single[k], abs=1e-12), (i, single._fields[k])
        np.testing.assert_allclose([m[i] for m in batch.moment], single.moment, rtol=0, atol=1e-14)
        assert all(isinstance(v, float) for v in single[:6])


def test_leg_angles_agree_with_solve_leg():
    """``leg_angles`` (the feasibility checks' closed form) gives solve_leg's angles."""
    from nao_com_ik_ros.solver.numerics.array_ops import ARRAY
    from nao_com_ik_ros.solver.legs.leg_kinematics import leg_angles

    model = load_model("v50")
    rng = np.random.default_rng(3)
    for side in "LR":
        bodies = LegBodies.from_model(model, side)
        frame = leg_frame_for(bodies, _rpy_matrix(0.1, -0.2, 0.3), np.array([0.0, -0.1 if side == "R" else 0.0, 0.0]))
        p = np.array([0.0, -0.05, 0.25]) + rng.uniform(-0.05, 0.05, (50, 3))
        full = solve_leg(bodies, frame, p[:, 0], p[:, 1], p[:, 2], ARRAY)
        lean = leg_angles(bodies, frame, p[:, 0], p[:, 1], p[:, 2], ARRAY)
        for a, b in zip(lean, tuple(full[:6])):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    from nao_com_ik_ros.kinematics.rotations import rpy_to_matrix

    return rpy_to_matrix(roll, pitch, yaw)
