"""PhysicsNao (sim/physics_nao.py): standing, COM tracking, CoP, slips, lifts, falls, reset.

Simulated time, no wall-clock assertions. Skips without ``mujoco``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.model import ALL_JOINT_NAMES, MODEL_VERSIONS, UPPER_BODY_JOINT_NAMES
from nao_com_ik_ros.sim.servo_model import STAND_POSTURE

pytest.importorskip("mujoco")

from nao_com_ik_ros.sim.physics_nao import (ERROR, OK, WARN, PhysicsNao, PhysicsSettings,  # noqa: E402
                                            convex_hull, mujoco_available, polygon_margin)

TICK = 0.01  # s, the node's 100 Hz
UPPER = {n: STAND_POSTURE.get(n, 0.0) for n in UPPER_BODY_JOINT_NAMES}


def _run(sim: PhysicsNao, seconds: float) -> None:
    for _ in range(int(round(seconds / TICK))):
        sim.step(TICK)


def _min_jerk(s: float) -> float:
    return 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5


def _move_com(sim, solver, start, target, duration=1.0, rpy=(0.0, 0.0, 0.0), d=0.1, initial=None,
              watch=None):
    """Command a smooth (minimum-jerk) COM move through the solver at 100 Hz, as com_ik does
    for a ramped target; returns the last result. ``watch(sim)`` runs after every tick."""
    start, target = np.asarray(start, float), np.asarray(target, float)
    result = initial
    n = int(round(duration / TICK))
    for k in range(1, n + 1):
        point = start + _min_jerk(k / n) * (target - start)
        result = solver.solve(com=tuple(point), torso_rpy=rpy, ankle_distance=d, upper_body=UPPER,
                              initial=result)
        sim.set_targets(result.joint_positions)
        sim.step(TICK)
        if watch is not None:
            watch(sim)
    return result


def _status(sim):
    level, message, values = sim.status()
    return level, message, dict(values)


@pytest.fixture(scope="module")
def solver():
    return ComIkSolver(model="v50", tolerance=1e-5)


def test_available_and_settings_are_checked():
    assert mujoco_available()
    for bad in (dict(model="v60"), dict(support="both"), dict(fall_tilt=0.0), dict(timestep=0.004),
                dict(initial_posture="sit"), dict(velocity_scale=0.0), dict(integral_gain=-1.0),
                dict(slip_distance=math.inf)):
        with pytest.raises(InvalidInputError) as info:
            PhysicsSettings(**bad).validate()
        assert info.value.field == next(iter(bad))


def test_polygon_helpers():
    square = convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(square) == 4
    assert polygon_margin(square, (0.5, 0.5)) == pytest.approx(0.5)
    assert polygon_margin(square, (0.5, 0.9)) == pytest.approx(0.1)
    assert polygon_margin(square, (1.5, 0.5)) == pytest.approx(-0.5)
    assert polygon_margin(square, (2.0, 2.0)) == pytest.approx(-math.sqrt(2))
    assert polygon_margin(np.zeros((0, 2)), (0, 0)) == -math.inf


@pytest.mark.parametrize("version", MODEL_VERSIONS)
def test_standing_still_for_ten_seconds(version):
    """10 s simulated in the stand posture: no fall, no slip, COM drift < 1 mm, CoP inside the
    support polygon and on the COM's ground projection at rest."""
    sim = PhysicsNao(PhysicsSettings(model=version))
    com0 = sim.measured_com()
    # W: the left ankle, the right ankle at (0, -0.1, 0), the sole 0.04511 m below
    rot, origin = sim.support_frame()
    right = sim.to_support(sim.mj_data.xpos[sim._ankle["right"]])
    np.testing.assert_allclose(right, (0.0, -0.1, 0.0), atol=1e-9)
    assert origin[2] == pytest.approx(sim.model.legs.foot_height, abs=1e-9)
    worst_cop_margin = math.inf
    for second in range(10):
        _run(sim, 1.0)
        level, message, values = _status(sim)
        assert level == OK, message
        worst_cop_margin = min(worst_cop_margin, sim.cop_margin())
    assert sim.sim_time == pytest.approx(10.0, abs=1e-6)
    drift = np.linalg.norm(sim.measured_com() - com0)
    assert drift < 1e-3, f"COM drifted {drift * 1e3:.3f} mm"
    assert not sim.slips and sim.fallen is None
    left, right_force = sim.foot_forces()
    assert left + right_force == pytest.approx(sim.weight, rel=1e-3)
    assert left == pytest.approx(right_force, rel=0.05)  # the stand is symmetric
    assert worst_cop_margin > 0.03  # well inside the two soles
    cop, projection = sim.cop(), sim.com_projection()
    np.testing.assert_allclose(cop[:2], projection[:2], atol=2e-4)  # at rest they agree
    assert cop[2] == pytest.approx(-sim.model.legs.foot_height, abs=1e-3)  # on the floor
    assert sim.com_margin() > 0.03
    # the joints hold their posture
    np.testing.assert_allclose(sim.joint_positions(), sim.reference.positions, atol=2e-3)
    np.testing.assert_array_equal(sim.servos.positions, sim.joint_positions())
    assert np.abs(sim.joint_velocities()).max() < 0.01


@pytest.mark.parametrize("version", MODEL_VERSIONS)
def test_tracking_com_steps(version):
    """Ramped COM steps (forward, sideways, down, back): after 1 s of settling the measured
    (true) COM is within 0.5 mm of each target, the CoP on its projection."""
    solver = ComIkSolver(model=version, tolerance=1e-5)
    sim = PhysicsNao(PhysicsSettings(model=version))
    _run(sim, 0.5)
    start = sim.measured_com()
    targets = [start + (0.015, 0.0, 0.0), start + (0.015, 0.025, -0.01),
               start + (-0.01, -0.025, -0.02), np.array((0.02, -0.05, 0.21))]
    result = None
    cop_margins = []
    for target in targets:
        result = _move_com(sim, solver, start, target, initial=result,
                           watch=lambda s: cop_margins.append(s.cop_margin()))
        assert result.converged
        _run(sim, 1.0)
        error = np.linalg.norm(sim.measured_com() - target)
        assert error < 5e-4, f"measured COM {error * 1e3:.3f} mm from {target}"
        level, message, _ = _status(sim)
        assert level == OK, message
        np.testing.assert_allclose(sim.cop()[:2], sim.com_projection()[:2], atol=5e-4)
        assert sim.cop_margin() > 0.0
        start = target
    assert not sim.slips
    assert min(cop_margins) > 0.01  # the CoP stays inside the support polygon while moving


def test_com_outside_the_support_polygon_falls_and_reset_stands_it_up(solver):
    """A COM target the IK reaches (status converged) but whose ground projection lies behind
    the heels: the robot falls backwards and the status says so; reset stands it back up."""
    target = (-0.075, -0.05, 0.2)
    result = ComIkSolver(model="v50").solve(com=target, ankle_distance=0.1, upper_body=UPPER)
    assert result.converged  # kinematically fine
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    _run(sim, 0.2)
    heel = min(c[0] for c in sim.support_polygon())
    assert target[0] < heel - 0.01  # the projection is well outside the soles
    _move_com(sim, solver, sim.measured_com(), target, duration=1.5)
    for _ in range(30):
        if sim.fallen:
            break
        _run(sim, 0.1)
    level, message, values = _status(sim)
    assert level == ERROR and message.startswith("fallen"), message
    assert values["fallen"] == "true"
    _run(sim, 1.0)
    assert _status(sim)[0] == ERROR  # a fall is latched
    time_before = sim.sim_time
    sim.reset()
    assert sim.sim_time == pytest.approx(time_before)  # sim time never goes back
    level, message, _ = _status(sim)
    assert level == OK, message
    np.testing.assert_allclose(sim.joint_positions(),
                               [STAND_POSTURE.get(n, 0.0) for n in ALL_JOINT_NAMES], atol=1e-12)
    _run(sim, 2.0)
    level, message, _ = _status(sim)
    assert level == OK, message
    assert sim.com_margin() > 0.03


def test_a_foot_that_leaves_the_ground_is_reported_unless_expected(solver):
    """COM over the left foot, then the right knee bends: the right foot lifts. In double
    support that is a WARN; after set_support("left") it is expected."""
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    _run(sim, 0.2)
    target = (0.015, -0.012, 0.2)
    result = _move_com(sim, solver, sim.measured_com(), target, duration=1.5)
    _run(sim, 0.5)
    assert _status(sim)[0] == OK
    lift = dict(result.joint_positions)
    lift["RHipPitch"] -= 0.25
    lift["RKneePitch"] += 0.5
    lift["RAnklePitch"] -= 0.25
    sim.set_targets(lift)
    _run(sim, 1.0)
    left, right = sim.foot_forces()
    assert right < 0.03 * sim.weight and left > 0.9 * sim.weight
    level, message, values = _status(sim)
    assert level == WARN and "right foot lifted" in message, message
    sim.set_support("left")
    _run(sim, 0.1)
    level, message, values = _status(sim)
    assert level == OK, message
    assert values["support"] == "left"
    assert sim.support_polygon().shape[0] == 4  # the left sole alone
    assert sim.cop_margin() > 0.0


def test_free_yaw_feet_turn_on_the_floor_by_slipping():
    """The paper's free formulation with HipYawPitch −0.3 rad turns the feet ±12° in its
    solution. On the floor a foot can only turn by slipping: the simulation reports the
    slips (WARN), the feet end up turned, and W — the left sole's frame — turns with the
    left foot, so the COM measured in it is off the target by centimetres, while with
    HipYawPitch 0 (feet not turned) the same move tracks without a slip."""
    free = ComIkSolver(model="v50", hip_yaw_pitch=-0.3)
    target = (0.01, -0.05, 0.19)
    result = free.solve(com=target, ankle_distance=0.1, upper_body=UPPER)
    assert result.converged and abs(result.foot_yaw[0] - result.foot_yaw[1]) > math.radians(20)
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    _run(sim, 0.2)
    start = sim.servos.position_dict()
    n = 100
    for k in range(1, n + 1):  # a 1 s ramp from the stand to the free-yaw solution
        s = _min_jerk(k / n)
        sim.set_targets({j: start[j] + s * (result.joint_positions[j] - start[j])
                         for j in result.joint_positions})
        sim.step(TICK)
    level, message, values = _status(sim)
    assert level == WARN and "left foot slipped" in message and "right foot slipped" in message
    _run(sim, 1.0)
    yaw = sim.foot_yaw()
    slipped_yaw = {side: sum(e.yaw for e in sim.slips if e.foot == side) for side in ("left", "right")}
    assert slipped_yaw["left"] > math.radians(5) and slipped_yaw["right"] < -math.radians(5)
    assert yaw["left"] > math.radians(5) and yaw["right"] < -math.radians(5)
    assert np.linalg.norm(sim.measured_com() - np.asarray(target)) > 5e-3
    level, message, values = _status(sim)
    assert float(values["left_foot_yaw_deg"]) == pytest.approx(math.degrees(yaw["left"]), abs=0.01)
    # with the ankle-line frame (W recovered from the two ankles) the COM is on target
    assert np.linalg.norm(sim.measured_com(frame="ankles") - np.asarray(target)) < 1e-3
    # the same target with HipYawPitch 0: the feet stay parallel and nothing slips
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    _run(sim, 0.2)
    _move_com(sim, ComIkSolver(model="v50"), sim.measured_com(), target)
    _run(sim, 1.0)
    assert not sim.slips and max(abs(v) for v in sim.foot_yaw().values()) < math.radians(0.2)


def test_joint_velocity_limit_and_hip_yaw_pitch_one_motor():
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    head = ALL_JOINT_NAMES.index("HeadYaw")
    limit = sim.model.joints["HeadYaw"].velocity
    sim.set_targets({"HeadYaw": 1.0})
    fastest = 0.0
    for _ in range(100):
        sim.step(TICK)
        fastest = max(fastest, abs(sim.joint_velocities()[head]))
    assert fastest < 1.15 * limit
    assert sim.joint_positions()[head] == pytest.approx(1.0, abs=2e-3)
    sim.set_targets({"RHipYawPitch": -0.1})  # either name moves the one motor
    _run(sim, 1.0)
    q = dict(zip(ALL_JOINT_NAMES, sim.joint_positions()))
    assert q["LHipYawPitch"] == pytest.approx(-0.1, abs=2e-3)
    assert q["RHipYawPitch"] == pytest.approx(q["LHipYawPitch"], abs=1e-3)
    efforts = sim.joint_efforts()
    assert efforts[ALL_JOINT_NAMES.index("RHipYawPitch")] == 0.0
    for name, tau in zip(ALL_JOINT_NAMES, efforts):
        assert abs(tau) <= sim.model.joints[name].effort + 1e-9, name


def test_deterministic_and_step_sizes_add_up():
    """Same commands, same trajectory (for sim-time tests); 10 ms ticks and one 1 s step
    reach the same state; nonsense dt does nothing."""
    a, b, c = (PhysicsNao(PhysicsSettings(model="v40")) for _ in range(3))
    for sim in (a, b, c):
        sim.set_targets({"HeadYaw": 0.5, "LShoulderPitch": 1.0})
    _run(a, 1.0)
    _run(b, 1.0)
    c.step(1.0)
    np.testing.assert_array_equal(a.joint_positions(), b.joint_positions())
    np.testing.assert_allclose(c.joint_positions(), a.joint_positions(), atol=1e-9)
    for bad in (0.0, -1.0, math.nan, math.inf):
        c.step(bad)
    assert c.sim_time == pytest.approx(1.0)


def test_support_frames():
    """W is the left sole's frame in double and left support, the right sole's in right
    support; "ankles" is the frame of the two ankles (the same while the feet are
    parallel)."""
    sim = PhysicsNao(PhysicsSettings(model="v50"))
    _run(sim, 0.3)
    left = sim.measured_com()
    np.testing.assert_allclose(sim.measured_com(frame="ankles"), left, atol=1e-4)  # soft contacts: µrad tilts
    sim.set_support("right")
    np.testing.assert_allclose(sim.measured_com(), left + (0.0, 0.1, 0.0), atol=1e-4)
    _, origin = sim.support_frame()
    np.testing.assert_allclose(origin, sim.mj_data.xpos[sim._ankle["right"]])
    sim.set_support("left")
    np.testing.assert_allclose(sim.measured_com(), left, atol=1e-12)
    with pytest.raises(InvalidInputError):
        sim.set_support("both")
    with pytest.raises(InvalidInputError):
        sim.measured_com(frame="world")
    assert PhysicsSettings(com_frame="ankles").com_frame == "ankles"
    with pytest.raises(InvalidInputError):
        PhysicsSettings(com_frame="torso").validate()


@pytest.mark.parametrize("time_constant", [0.03, 0.06])
def test_servos_respond_like_the_kinematic_model(time_constant):
    """A small step (no rate limit): 63 % reached after about the kinematic servo's time
    constant (the reference lag plus the PD's own kv/kp)."""
    from nao_com_ik_ros.model import load_model
    from nao_com_ik_ros.sim.servo_model import ServoModel

    sim = PhysicsNao(PhysicsSettings(model="v50", time_constant=time_constant))
    kinematic = ServoModel(load_model("v50"), time_constant, initial=STAND_POSTURE)
    i = ALL_JOINT_NAMES.index("LShoulderPitch")
    q0 = sim.joint_positions()[i]
    sim.set_targets({"LShoulderPitch": q0 + 0.05})
    kinematic.command({"LShoulderPitch": q0 + 0.05})
    reached = {}
    for k in range(1, 400):
        sim.step(0.001)
        kinematic.step(0.001)
        for key, q in (("physics", sim.joint_positions()[i]), ("kinematic", kinematic.positions[i])):
            if key not in reached and q - q0 >= 0.632 * 0.05:
                reached[key] = k * 1e-3
    assert reached["kinematic"] == pytest.approx(time_constant, abs=1.5e-3)
    assert reached["physics"] == pytest.approx(reached["kinematic"], rel=0.2)
    sim.servos.time_constant = 0.1  # as SimulatedNao.apply_settings does
    assert sim.time_constant == 0.1
    assert sim.reference.time_constant == pytest.approx(0.1 - sim.settings.kv / sim.settings.kp)


def test_issue_example_free_feet_slip_planted_feet_hold():
    """The stance-modes issue's example: the paper's free formulation turns both feet ~7° in
    its solution, so on the floor they slip; the planted solution (torso yaw and HipYawPitch
    solved) reaches the same COM with the feet unturned and nothing slips."""
    target, rpy = (0.01, -0.03, 0.2), (0.1, 0.25, 0.05)
    solver = ComIkSolver(model="v50")
    free = solver.solve(com=target, torso_rpy=rpy, ankle_distance=0.1, upper_body=UPPER)
    planted = solver.solve(com=target, torso_rpy=rpy[:2], feet="planted", other_ankle=(0.0, -0.1, 0.0),
                           upper_body=UPPER)
    assert free.converged and planted.converged
    assert min(abs(y) for y in free.foot_yaw) > math.radians(5)
    outcomes = {}
    for name, result in (("free", free), ("planted", planted)):
        sim = PhysicsNao(PhysicsSettings(model="v50"))
        _run(sim, 0.2)
        start = sim.servos.position_dict()
        n = 300
        for k in range(1, n + 1):  # a 3 s ramp from the stand to the solution
            s = _min_jerk(k / n)
            sim.set_targets({j: start[j] + s * (result.joint_positions[j] - start[j])
                             for j in result.joint_positions})
            sim.step(TICK)
        _run(sim, 1.0)
        outcomes[name] = (list(sim.slips), sim.foot_yaw(), sim.measured_com())
    slips, yaw, _ = outcomes["free"]
    assert slips and max(abs(v) for v in yaw.values()) > math.radians(1)
    slips, yaw, com = outcomes["planted"]
    # the feet do not turn (a millimetre's give under the moving load is not a turn)
    assert all(abs(e.yaw) < math.radians(0.5) for e in slips)
    assert max(abs(v) for v in yaw.values()) < math.radians(0.5)
    assert np.linalg.norm(com - np.asarray(target)) < 0.5e-3
