#!/usr/bin/env python3
"""Side-by-side benchmark: our COM IK against the peer IK libraries placo and pink.

Usage: ``make bench-peers`` (builds ``.venv-peers`` with placo 0.10.2, pin-pink 4.4.0 —
both on placo's pin 3.8, so both peers run in one process on identical targets — daqp
and this package, then runs this file; ``ARGS="..."`` passes options), or::

    python tools/compare_peers.py [--targets 200] [--seed 1] [--repeats 3]
        [--max-iterations 50] [--tolerance 5e-4] [--strict 1e-6] [--hyp fixed,tied]
        [--modes soft,hard] [--pink-solver daqp] [--pink-limit-gain 1.0]
        [--libraries ours,placo,pink] [--save-targets F.npz] [--load-targets F.npz]

(``--save-targets``/``--load-targets`` let peers that cannot share a virtualenv run in
separate ones on the same targets.)

The same problem for every library, NAO V4.0, the package's own model data (the URDF of
``model.urdf_export``, root link ``torso``):

* targets: ``bench.solver_benchmark.random_reachable_targets`` (reachable double-support postures made
  by forward kinematics; seed 1 as in ``python -m nao_com_ik_ros bench``), in the support
  frame W (origin at the left ankle joint centre, x forward, z up, right ankle at (0, −d, 0));
* constraints: both ankle frames (``LAnkleRoll_link``/``RAnkleRoll_link``, origin at the
  ankle joint centre) at their W positions, soles flat (the foot's z axis along W's z, yaw
  free), torso orientation R = Rz(yaw)·Ry(pitch)·Rx(roll) of the target, the COM at the
  target within ``--tolerance`` (0.5 mm), joint limits on;
* head and arms at 0 rad, as our solver counts them: the peers get them as fixed joints of
  the URDF (the same masses; no limits to fight, 0 is 2° outside the elbow-roll limits);
* ``HipYawPitch`` is one motor on NAO (LHipYawPitch = RHipYawPitch). ``--hyp fixed``
  freezes both at 0 rad as our solver does (``hip_yaw_pitch=0``): the identical 16-DOF
  problem. ``--hyp tied`` gives the peers the joint as one more DOF with L = R as a hard
  equality — both libraries can tie it exactly (placo: a GearTask configured "hard";
  pink: a JointCouplingTask passed in ``constraints=``); ours cannot use that freedom;
* every peer solve starts from one bent-knee pose: hip pitch −0.45, knee 0.9, ankle pitch
  −0.45 rad, the other leg joints 0, the torso at the target orientation with the hips'
  midpoint above the ankles' midpoint (0, −d/2) at the bent-knee height. Ours starts from
  the same bent-knee legs (``initial=None``), its torso placed by its own eq. 8 first guess.

Peer set-ups (``--modes``):

* ``soft``: every constraint a weighted task. Pink costs (inside the squared norm): ankle
  position 100 /m, ankle orientation [100, 100, 0] /rad about the foot's own x, y, z (so
  the yaw is free; target yaw 0), torso orientation 100 /rad (position cost 0), COM 1 /m.
  Placo weights multiply the squared error, so the same balance is 10⁴ / 10⁴ / 10⁴ / 1
  (PositionTask, AxisAlignTask foot z → W z, OrientationTask, CoMTask).
* ``hard``: ankle positions, sole flatness and torso orientation are equalities of each QP
  (placo: those tasks configured "hard"; pink: the same rows of FrameTasks passed in
  ``constraints=``), the COM the only cost. A hard task of a differential IK holds for the
  linearised step only: each iterate still misses it by the step's second-order error.
* placo: ``KinematicsSolver`` with the floating base free, joint limits on (q + Δq within
  the limits), velocity limits off, its default regularisation (1e-8) and QP (eiquadprog).
  One iteration: ``solver.solve(True)`` + ``robot.update_kinematics()`` + the COM check.
* pink: ``solve_ik(configuration, tasks, dt=1, solver="daqp", damping=1e-12)`` +
  ``configuration.integrate_inplace(v, 1)`` + the COM check; limits
  ``[ConfigurationLimit(model, config_limit_gain=1.0)]``, the same as placo's. Pink's own
  default gain 0.5 lets a step close only half the gap to a limit: the hard mode then has
  no feasible first step on many targets (``--pink-limit-gain 0.5`` shows it), while on
  unreachable targets the soft mode then keeps its feet far closer to their places. The
  velocity limit is left out (at dt = 1 s it cannot bind). quadprog can fail on the
  redundant "tied" problems (their Hessian is only semidefinite at damping 1e-12).

Each solve is timed with ``time.perf_counter`` around everything per target (the start
pose, the targets, the iterations, the COM check after each); the robot models, solvers
and tasks are built once, before timing. Best of ``--repeats`` runs per target for every
library, the libraries interleaved target by target (a change of the machine's load hits
all alike); iterations stop when the COM is within the tolerance, or at ``--max-iterations``.
A second table (``--strict``) makes the peers iterate until, by their own kinematics, both
ankles are also within 1 µm and soles and torso within 1 µrad: output of the quality ours
gives by construction (its ankles and soles are exact, to rounding).

Every final posture is judged by the package's own forward kinematics
(``kinematics.forward_kinematics``), the same judge for all: COM error, ankle position
error, sole tilt, torso orientation error, |LHipYawPitch − RHipYawPitch| and joint-limit
excess. Last, the paper's unreachable case E goes to each library with the whole
iteration budget: how far the feet drift, and our status and reason.

A library that does not load is reported and skipped. Prints figures; asserts nothing.
"""
from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

try:
    import nao_com_ik_ros  # noqa: F401
except ImportError:  # run from a checkout without the package installed
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from nao_com_ik_ros.bench.solver_benchmark import Targets, machine_description, random_reachable_targets
from nao_com_ik_ros.kinematics.forward_kinematics import body_poses, com_in_torso
from nao_com_ik_ros.kinematics.rotations import rpy_to_matrix, rpy_to_quaternion
from nao_com_ik_ros.model import LEG_JOINT_NAMES, UPPER_BODY_JOINT_NAMES, NaoModel
from nao_com_ik_ros.model.urdf_export import link_name, urdf_from_model
from nao_com_ik_ros.solver import ComIkSolver
from nao_com_ik_ros.solver.com_ik_solver import NOMINAL_ANKLE_PITCH, NOMINAL_HIP_PITCH, NOMINAL_KNEE
from nao_com_ik_ros.solver.paper_cases import PAPER_CASES, paper_to_w

MODEL = "v40"
HYP_JOINTS = ("LHipYawPitch", "RHipYawPitch")
ANKLES = ("LAnkleRoll", "RAnkleRoll")
NOMINAL = {"LHipPitch": NOMINAL_HIP_PITCH, "LKneePitch": NOMINAL_KNEE, "LAnklePitch": NOMINAL_ANKLE_PITCH,
           "RHipPitch": NOMINAL_HIP_PITCH, "RKneePitch": NOMINAL_KNEE, "RAnklePitch": NOMINAL_ANKLE_PITCH}

# soft-task balance, as pink costs (placo weights are their squares)
COST_FOOT = 100.0  # per m of ankle position, per rad of sole tilt
COST_TORSO = 100.0  # per rad of torso orientation
COST_COM = 1.0  # per m of COM
PINK_DT = 1.0  # s: Δq = v·dt, so a step is the whole QP displacement
PINK_DAMPING = 1e-12  # pink's default Tikhonov weight


@dataclass
class Problem:
    """One request: COM (m, W), torso rpy (rad), ankle distance (m)."""

    com: np.ndarray
    rpy: tuple[float, float, float]
    d: float
    com_list: list[float]
    rpy_list: list[float]


@dataclass
class Posture:
    """What a library returned: torso pose in W and joint angles (missing joints at 0)."""

    rotation: np.ndarray
    position: np.ndarray
    joints: dict[str, float]


@dataclass
class Outcome:
    iterations: int
    converged: bool
    error: Optional[str] = None  #: exception text, if the library raised


def problems_from(targets: Targets) -> list[Problem]:
    return [Problem(np.array(c, dtype=float), tuple(float(v) for v in r), float(d),
                    [float(v) for v in c], [float(v) for v in r])
            for c, r, d in zip(targets.coms, targets.torso_rpys, targets.ankle_distances)]


def start_torso_position(model: NaoModel, rotation: np.ndarray, d: float) -> np.ndarray:
    """Hips' midpoint above the ankles' midpoint (0, −d/2) at the bent-knee height."""
    legs = model.legs
    height = legs.thigh_length * math.cos(NOMINAL_HIP_PITCH) + legs.tibia_length * math.cos(
        NOMINAL_HIP_PITCH + NOMINAL_KNEE)
    return np.array([0.0, -d / 2.0, height]) - rotation @ np.array([0.0, 0.0, legs.hip_offset_z])


def peer_urdf(model: NaoModel, hyp: str) -> str:
    """The package's URDF with head and arms (and, for ``hyp == "fixed"``, HipYawPitch)
    frozen at 0 rad as fixed joints."""
    root = ET.fromstring(urdf_from_model(model))
    frozen = set(UPPER_BODY_JOINT_NAMES) | (set(HYP_JOINTS) if hyp == "fixed" else set())
    for joint in root.iter("joint"):
        if joint.get("name") in frozen:
            joint.set("type", "fixed")
            for child in list(joint):
                if child.tag in ("axis", "limit"):
                    joint.remove(child)
    return ET.tostring(root, encoding="unicode")


# --------------------------------------------------------------------------- evaluation

def rotation_angle(r: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix, accurate near 0 (acos of the trace is not)."""
    s = math.sqrt((r[2, 1] - r[1, 2]) ** 2 + (r[0, 2] - r[2, 0]) ** 2 + (r[1, 0] - r[0, 1]) ** 2) / 2.0
    return math.atan2(s, (float(r[0, 0] + r[1, 1] + r[2, 2]) - 1.0) / 2.0)


def tilt_angle(r: np.ndarray) -> float:
    """Angle (rad) between a frame's z axis and W's z."""
    return math.atan2(math.hypot(r[0, 2], r[1, 2]), r[2, 2])


def constraints_met(pose: Callable[[str], tuple[np.ndarray, np.ndarray]], links: tuple[str, str],
                    d: float, rotation: np.ndarray, tolerance: float) -> bool:
    """Ankles within ``tolerance`` m of their places, soles and torso within ``tolerance`` rad,
    by the library's own kinematics (``pose(frame)`` → (R, p) in W)."""
    for link, target_y in zip(links, (0.0, -d)):
        r, p = pose(link)
        if math.sqrt(p[0] ** 2 + (p[1] - target_y) ** 2 + p[2] ** 2) > tolerance or tilt_angle(r) > tolerance:
            return False
    return rotation_angle(rotation.T @ pose("torso")[0]) <= tolerance


def evaluate(model: NaoModel, problem: Problem, posture: Posture) -> dict[str, float]:
    """Errors of a posture by the package's own FK (the same judge for every library)."""
    poses = body_poses(model, posture.joints)
    r, p = posture.rotation, posture.position
    targets = (np.zeros(3), np.array([0.0, -problem.d, 0.0]))
    ankle = max(float(np.linalg.norm(p + r @ poses[a][1] - t)) for a, t in zip(ANKLES, targets))
    tilt = max(tilt_angle(r @ poses[a][0]) for a in ANKLES)
    com = p + r @ com_in_torso(model, posture.joints)
    excess = 0.0
    for name in LEG_JOINT_NAMES:
        joint, q = model.joints[name], posture.joints.get(name, 0.0)
        excess = max(excess, joint.lower - q, q - joint.upper)
    return {
        "com": float(np.linalg.norm(com - problem.com)),
        "ankle": ankle,
        "tilt": tilt,
        "torso": rotation_angle(rpy_to_matrix(*problem.rpy).T @ r),
        "hyp": abs(posture.joints.get(HYP_JOINTS[0], 0.0) - posture.joints.get(HYP_JOINTS[1], 0.0)),
        "limit": excess,
    }


# --------------------------------------------------------------------------- runners

class OursRunner:
    label = "ours"

    def __init__(self, model: NaoModel, tolerance: float, cap: int) -> None:
        self.model = model
        self.solver = ComIkSolver(model=MODEL, tolerance=tolerance, max_iterations=cap)
        self.result = None
        self.setup = "ComIkSolver(model='v40', hip_yaw_pitch=0), solve(com, rpy, d), initial=None"

    def solve(self, problem: Problem) -> Outcome:
        self.result = r = self.solver.solve(problem.com_list, problem.rpy_list, problem.d)
        return Outcome(r.iterations, r.converged)

    def posture(self) -> Posture:
        r = self.result
        return Posture(rpy_to_matrix(*r.torso_rpy), np.asarray(r.torso_position, dtype=float),
                       dict(r.joint_positions))


class _PinocchioLayout:
    """Joint angles out of a pinocchio configuration vector [x y z qx qy qz qw, joints]."""

    def __init__(self, names: list[str], nq: int) -> None:
        self.names, self.nq = names, nq

    def posture(self, q: np.ndarray) -> Posture:
        x, y, z, w = (float(v) for v in q[3:7])
        n = math.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x / n, y / n, z / n, w / n
        rotation = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        return Posture(rotation, np.array(q[:3], dtype=float),
                       {name: float(v) for name, v in zip(self.names, q[7:])})


class PlacoRunner:
    def __init__(self, model: NaoModel, hyp: str, mode: str, tolerance: float, cap: int,
                 strict: Optional[float] = None) -> None:
        import placo

        self.model, self.tolerance, self.cap, self.strict = model, tolerance, cap, strict
        self.label = f"placo {placo_version()} {mode}, HYP {hyp}"
        self.links = tuple(link_name(a) for a in ANKLES)
        self.trace: Optional[list[Posture]] = None  #: every iterate, when a list (untimed use only)
        self.robot = robot = placo.RobotWrapper("", placo.Flags.ignore_collisions, peer_urdf(model, hyp))
        self.solver = solver = placo.KinematicsSolver(robot)
        solver.mask_fbase(False)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(False)
        priority = "hard" if mode == "hard" else "soft"
        weight = COST_FOOT ** 2
        ez = np.array([0.0, 0.0, 1.0])
        self.ankle_tasks = []
        for ankle, side in zip(ANKLES, "lr"):
            position = solver.add_position_task(link_name(ankle), np.zeros(3))
            position.configure(f"{side}_ankle", priority, weight)
            flat = solver.add_axisalign_task(link_name(ankle), ez, ez)
            flat.configure(f"{side}_flat", priority, weight)
            self.ankle_tasks.append(position)
        self.torso_task = solver.add_orientation_task("torso", np.eye(3))
        self.torso_task.configure("torso", priority, COST_TORSO ** 2)
        self.com_task = solver.add_com_task(np.zeros(3))
        self.com_task.configure("com", "soft", COST_COM ** 2)
        if hyp == "tied":
            gear = solver.add_gear_task()
            gear.set_gear(HYP_JOINTS[1], HYP_JOINTS[0], 1.0)
            gear.configure("hip_yaw_pitch", "hard", 1.0)
        pm = robot.model
        names = [pm.names[i] for i in range(2, pm.njoints)]
        self.layout = _PinocchioLayout(names, pm.nq)
        self.nominal = np.array([NOMINAL.get(n, 0.0) for n in names])
        self.q = np.zeros(pm.nq)
        self.setup = (f"{mode}: PositionTask + AxisAlignTask (foot z → W z) per ankle "
                      f"{'hard' if mode == 'hard' else f'w={weight:g}'}, OrientationTask torso "
                      f"{'hard' if mode == 'hard' else f'w={COST_TORSO ** 2:g}'}, CoMTask soft w=1"
                      f"{', GearTask RHYP=LHYP hard' if hyp == 'tied' else ''}; floating base free, "
                      f"joint limits on, velocity limits off, regularization "
                      f"{solver.problem.regularization:g}, eiquadprog")

    def solve(self, problem: Problem) -> Outcome:
        robot, solver, tol = self.robot, self.solver, self.tolerance
        rotation = rpy_to_matrix(*problem.rpy)
        q = self.q
        q[:3] = start_torso_position(self.model, rotation, problem.d)
        q[3:7] = rpy_to_quaternion(*problem.rpy)
        q[7:] = self.nominal
        robot.state.q = q
        robot.update_kinematics()
        self.ankle_tasks[1].target_world = np.array([0.0, -problem.d, 0.0])
        self.torso_task.R_world_frame = rotation
        self.com_task.target_world = problem.com
        target, strict = problem.com, self.strict
        i = 0
        try:
            for i in range(1, self.cap + 1):
                solver.solve(True)
                robot.update_kinematics()
                if self.trace is not None:
                    self.trace.append(self.posture())
                if np.linalg.norm(robot.com_world() - target) <= tol and (strict is None or constraints_met(
                        self._pose, self.links, problem.d, rotation, strict)):
                    return Outcome(i, True)
        except Exception as exc:  # placo raises QPError (e.g. infeasible hard constraints)
            return Outcome(i, False, f"{type(exc).__name__}: {exc}")
        return Outcome(self.cap, False)

    def _pose(self, frame: str) -> tuple[np.ndarray, np.ndarray]:
        t = self.robot.get_T_world_frame(frame)
        return t[:3, :3], t[:3, 3]

    def posture(self) -> Posture:
        return self.layout.posture(np.array(self.robot.state.q))


class PinkRunner:
    def __init__(self, model: NaoModel, hyp: str, mode: str, tolerance: float, cap: int,
                 qp_solver: str, limit_gain: float, strict: Optional[float] = None) -> None:
        import pinocchio as pin
        import pink
        import qpsolvers
        from pink.limits import ConfigurationLimit
        from pink.tasks import ComTask, FrameTask, JointCouplingTask

        if qp_solver not in qpsolvers.available_solvers:
            raise ImportError(f"QP solver {qp_solver!r} not installed "
                              f"(available: {', '.join(qpsolvers.available_solvers) or 'none'})")

        class RowsTask(FrameTask):
            """A FrameTask restricted to some rows of its body-frame error, for ``constraints=``."""

            def __init__(self, frame: str, rows: tuple[int, ...]) -> None:
                super().__init__(frame, position_cost=1.0, orientation_cost=1.0)
                self.rows = np.array(rows)

            def compute_error(self, configuration):
                return super().compute_error(configuration)[self.rows]

            def compute_jacobian(self, configuration):
                return super().compute_jacobian(configuration)[self.rows]

        self.pin, self.pink = pin, pink
        self.model, self.tolerance, self.cap, self.qp_solver = model, tolerance, cap, qp_solver
        self.strict = strict
        self.trace: Optional[list[Posture]] = None  #: every iterate, when a list (untimed use only)
        self.label = f"pink {pink.__version__} {mode}, HYP {hyp}"
        self.hard = mode == "hard"
        self.pm = pm = pin.buildModelFromXML(peer_urdf(model, hyp), pin.JointModelFreeFlyer())
        self.data = pm.createData()
        self.configuration = pink.Configuration(pm, self.data, pin.neutral(pm), copy_data=False)
        self.links = tuple(link_name(a) for a in ANKLES)
        if self.hard:
            # body-frame rows: linear x y z, angular x y (the sole's own z is free)
            self.ankle_tasks = [RowsTask(link, (0, 1, 2, 3, 4)) for link in self.links]
            self.torso_task = RowsTask("torso", (3, 4, 5))
        else:
            self.ankle_tasks = [FrameTask(link, position_cost=COST_FOOT,
                                          orientation_cost=[COST_FOOT, COST_FOOT, 0.0])
                                for link in self.links]
            self.torso_task = FrameTask("torso", position_cost=0.0, orientation_cost=COST_TORSO)
        self.com_task = ComTask(cost=COST_COM)
        constraints = []
        if hyp == "tied":
            constraints.append(JointCouplingTask(list(HYP_JOINTS), [1.0, -1.0], cost=1.0,
                                                 configuration=self.configuration))
        if self.hard:
            self.tasks = [self.com_task]
            self.constraints = constraints + self.ankle_tasks + [self.torso_task]
        else:
            self.tasks = self.ankle_tasks + [self.torso_task, self.com_task]
            self.constraints = constraints or None
        self.limits = [ConfigurationLimit(pm, config_limit_gain=limit_gain)]
        names = [pm.names[i] for i in range(2, pm.njoints)]
        self.layout = _PinocchioLayout(names, pm.nq)
        self.nominal = np.array([NOMINAL.get(n, 0.0) for n in names])
        self.q = np.zeros(pm.nq)
        if self.hard:
            what = ("hard (constraints=): ankle position + sole tilt rows, torso orientation rows; "
                    "cost: ComTask 1")
        else:
            what = (f"soft: FrameTask ankles position {COST_FOOT:g}, orientation "
                    f"[{COST_FOOT:g}, {COST_FOOT:g}, 0] (body-frame x, y, z; target yaw 0), torso "
                    f"FrameTask position 0 / orientation {COST_TORSO:g}, ComTask {COST_COM:g}")
        self.setup = (f"{what}{'; JointCouplingTask LHYP−RHYP=0 in constraints=' if hyp == 'tied' else ''}; "
                      f"solve_ik(dt={PINK_DT:g}, damping={PINK_DAMPING:g}, solver={qp_solver}), "
                      f"limits=[ConfigurationLimit(config_limit_gain={limit_gain:g})]")

    def solve(self, problem: Problem) -> Outcome:
        pin, configuration, solve_ik = self.pin, self.configuration, self.pink.solve_ik
        rotation = rpy_to_matrix(*problem.rpy)
        q = self.q
        q[:3] = start_torso_position(self.model, rotation, problem.d)
        q[3:7] = rpy_to_quaternion(*problem.rpy)
        q[7:] = self.nominal
        configuration.update(q)
        targets = (np.zeros(3), np.array([0.0, -problem.d, 0.0]))
        eye = np.eye(3)
        for task, target in zip(self.ankle_tasks, targets):
            task.set_target(pin.SE3(eye, target))
        self.torso_task.set_target(pin.SE3(rotation, np.zeros(3)))
        self.com_task.set_target(problem.com)
        pm, data, tol, target_com, strict = self.pm, self.data, self.tolerance, problem.com, self.strict
        i = 0
        try:
            for i in range(1, self.cap + 1):
                velocity = solve_ik(configuration, self.tasks, PINK_DT, solver=self.qp_solver,
                                    damping=PINK_DAMPING, limits=self.limits, constraints=self.constraints)
                configuration.integrate_inplace(velocity, PINK_DT)
                if self.trace is not None:
                    self.trace.append(self.posture())
                if np.linalg.norm(pin.centerOfMass(pm, data, configuration.q, False) - target_com) <= tol \
                        and (strict is None or constraints_met(self._pose, self.links, problem.d, rotation, strict)):
                    return Outcome(i, True)
        except Exception as exc:  # NoSolutionFound, NotWithinConfigurationLimits, ...
            return Outcome(i, False, f"{type(exc).__name__}: {str(exc).splitlines()[0][:120]}")
        return Outcome(self.cap, False)

    def _pose(self, frame: str) -> tuple[np.ndarray, np.ndarray]:
        t = self.configuration.get_transform_frame_to_world(frame)
        return t.rotation, t.translation

    def posture(self) -> Posture:
        return self.layout.posture(np.array(self.configuration.q))


def placo_version() -> str:
    try:
        from importlib.metadata import version

        return version("placo")
    except Exception:
        return "?"


# --------------------------------------------------------------------------- running

@dataclass
class Row:
    label: str
    setup: str
    iterations: np.ndarray
    seconds: np.ndarray
    converged: np.ndarray
    errors: dict[str, np.ndarray]
    failures: list[str]


def run_all(runners: list, model: NaoModel, problems: list[Problem], repeats: int) -> list[Row]:
    """Every runner on every target, interleaved target by target (so that a change of the
    machine's load hits all libraries alike); best of ``repeats`` timed runs each."""
    clock = time.perf_counter
    for runner in runners:
        runner.solve(problems[0])  # warm-up (first-call costs: allocations, caches)
    data = [{"iterations": [], "seconds": [], "converged": [], "failures": [], "errors": {}} for _ in runners]
    for problem in problems:
        for runner, d in zip(runners, data):
            best = math.inf
            for _ in range(repeats):
                start = clock()
                outcome = runner.solve(problem)
                best = min(best, clock() - start)
            d["iterations"].append(outcome.iterations)
            d["seconds"].append(best)
            d["converged"].append(outcome.converged)
            if outcome.error:
                d["failures"].append(outcome.error)
            for key, value in evaluate(model, problem, runner.posture()).items():
                d["errors"].setdefault(key, []).append(value)
    return [Row(runner.label, runner.setup, np.array(d["iterations"]), np.array(d["seconds"]),
                np.array(d["converged"]), {k: np.array(v) for k, v in d["errors"].items()}, d["failures"])
            for runner, d in zip(runners, data)]


def print_rows(rows: list[Row], count: int) -> None:
    head = (f"{'library':<30} {'conv':>7} {'it med':>6} {'p99':>4} {'max':>4} {'ms med':>7} {'p99':>7} "
            f"{'µs/it':>6} {'COM max':>8} {'ankle max':>9} {'ankle med':>9} {'tilt max':>8} "
            f"{'torso max':>9} {'|ΔHYP|':>7} {'limit':>7}")
    print(head)
    print("-" * len(head))
    for row in rows:
        per_iteration = row.seconds / np.maximum(row.iterations, 1)
        e = row.errors
        print(f"{row.label:<30} {int(row.converged.sum()):>3}/{count:<3} {np.median(row.iterations):>6.0f} "
              f"{np.percentile(row.iterations, 99):>4.0f} {row.iterations.max():>4d} "
              f"{np.median(row.seconds) * 1e3:>7.3f} {np.percentile(row.seconds, 99) * 1e3:>7.3f} "
              f"{np.median(per_iteration) * 1e6:>6.1f} {e['com'].max():>8.1e} {e['ankle'].max():>9.1e} "
              f"{np.median(e['ankle']):>9.1e} {e['tilt'].max():>8.1e} {e['torso'].max():>9.1e} "
              f"{e['hyp'].max():>7.1e} {max(e['limit'].max(), 0.0):>7.1e}")


def unreachable_case(runners: list, model: NaoModel) -> None:
    com, rpy, d = paper_to_w(PAPER_CASES["E"])
    problem = Problem(np.array(com), tuple(rpy), d, list(com), list(rpy))
    print(f"\nunreachable target, the paper's case E in W: COM {tuple(round(c, 4) for c in com)} m, "
          f"rpy {tuple(round(a, 3) for a in rpy)} rad, d {d} m; the full iteration budget; drift = the "
          f"worse ankle's distance from its place (mm), final and the largest over the iterates")
    for runner in runners:
        if isinstance(runner, OursRunner):
            runner.solve(problem)
            r = runner.result
            e = evaluate(model, problem, runner.posture())
            print(f"  {runner.label:<30} {r.iterations:>2} it: COM error {e['com'] * 1e3:6.2f} mm, drift "
                  f"{e['ankle'] * 1e3:.1e} mm, sole tilt {e['tilt']:.0e} rad, torso {e['torso']:.0e} rad")
            print(f"  {'':<30} status {r.status}: {r.reason}")
            continue
        runner.trace = []
        outcome = runner.solve(problem)
        trace, runner.trace = runner.trace, None
        final = evaluate(model, problem, runner.posture())
        history = [evaluate(model, problem, posture) for posture in trace] or [final]
        status = "converged" if outcome.converged else (outcome.error or "not converged")
        print(f"  {runner.label:<30} {outcome.iterations:>2} it: COM error {final['com'] * 1e3:6.2f} mm "
              f"(best iterate {min(h['com'] for h in history) * 1e3:6.2f}), drift {final['ankle'] * 1e3:7.2f} "
              f"mm (max {max(h['ankle'] for h in history) * 1e3:7.2f}), sole tilt {final['tilt']:.1e} rad "
              f"(max {max(h['tilt'] for h in history):.2f}), torso {final['torso']:.0e} rad; {status}")


def build_runners(model: NaoModel, args, libraries: list[str], hyps: list[str], modes: list[str],
                  strict: Optional[float], skipped: dict[str, str]) -> list:
    makers: list[tuple[str, Callable[[], object]]] = []
    if "ours" in libraries and strict is None:
        makers.append(("ours", lambda: OursRunner(model, args.tolerance, args.max_iterations)))
    for hyp in hyps:
        for mode in modes:
            if "placo" in libraries:
                makers.append(("placo", lambda hyp=hyp, mode=mode: PlacoRunner(
                    model, hyp, mode, args.tolerance, args.max_iterations, strict)))
            if "pink" in libraries:
                makers.append(("pink", lambda hyp=hyp, mode=mode: PinkRunner(
                    model, hyp, mode, args.tolerance, args.max_iterations, args.pink_solver,
                    args.pink_limit_gain, strict)))
    runners = []
    for library, make in makers:
        if library in skipped:
            continue
        try:
            runners.append(make())
        except Exception as exc:  # not installed, or does not load here (ImportError, OSError, ...)
            skipped[library] = str(exc)
            print(f"{library}: not available ({type(exc).__name__}: {exc}); skipped")
    return runners


def report_failures(rows: list[Row]) -> None:
    for row in rows:
        if row.failures:
            kinds = sorted(set(f.split(":")[0] for f in row.failures))
            print(f"  {row.label}: {len(row.failures)} solves raised ({', '.join(kinds)}), e.g. "
                  f"{row.failures[0]}")


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3, help="best of N runs per target")
    parser.add_argument("--max-iterations", type=int, default=50)
    parser.add_argument("--tolerance", type=float, default=5e-4, help="COM tolerance (m)")
    parser.add_argument("--strict", type=float, default=1e-6,
                        help="second table: peers also iterate until ankles (m), soles and torso (rad) are "
                             "within this; 0 skips it")
    parser.add_argument("--hyp", default="fixed,tied", help="comma list of: fixed, tied")
    parser.add_argument("--modes", default="soft,hard", help="comma list of: soft, hard")
    parser.add_argument("--pink-solver", default="daqp", help="a qpsolvers backend, e.g. daqp, quadprog, proxqp")
    parser.add_argument("--pink-limit-gain", type=float, default=1.0,
                        help="pink ConfigurationLimit gain (pink's default 0.5; 1.0 = placo's q + dq in limits)")
    parser.add_argument("--libraries", default="ours,placo,pink", help="comma list of: ours, placo, pink")
    parser.add_argument("--save-targets", metavar="NPZ", help="write the targets to this file")
    parser.add_argument("--load-targets", metavar="NPZ", help="read the targets from this file")
    args = parser.parse_args(argv)

    hyps = [h for h in args.hyp.split(",") if h]
    modes = [m for m in args.modes.split(",") if m]
    libraries = [lib for lib in args.libraries.split(",") if lib]
    for value, allowed in ((hyps, {"fixed", "tied"}), (modes, {"soft", "hard"}),
                           (libraries, {"ours", "placo", "pink"})):
        if not set(value) <= allowed:
            parser.error(f"unknown choice in {value}; allowed: {sorted(allowed)}")

    ours_solver = ComIkSolver(model=MODEL, tolerance=args.tolerance, max_iterations=args.max_iterations)
    model = ours_solver.model
    if args.load_targets:
        with np.load(args.load_targets) as f:
            targets = Targets(f["coms"], f["torso_rpys"], f["ankle_distances"], f["joint_positions"])
        source = f"from {args.load_targets}"
    else:
        targets = random_reachable_targets(ours_solver, args.targets, args.seed)
        source = f"seed {args.seed}"
    if args.save_targets:
        np.savez(args.save_targets, coms=targets.coms, torso_rpys=targets.torso_rpys,
                 ankle_distances=targets.ankle_distances, joint_positions=targets.joint_positions)
    problems = problems_from(targets)
    count = len(problems)

    print(f"machine: {machine_description()}")
    print(f"NAO {MODEL}, {count} random reachable targets by FK ({source}), COM tolerance "
          f"{args.tolerance * 1e3:.2f} mm, iteration cap {args.max_iterations}, best of {args.repeats} "
          f"timed runs per target, one process")

    skipped: dict[str, str] = {}
    runners = build_runners(model, args, libraries, hyps, modes, None, skipped)
    print("\nset-ups:")
    for runner in runners:
        print(f"  {runner.label}: {runner.setup}")
    rows = run_all(runners, model, problems, args.repeats)
    legend = ("errors of the final posture by the package's FK: COM (m), ankle position (m), sole tilt "
              "(rad), torso orientation (rad), |LHYP − RHYP| (rad), joint-limit excess (rad)")
    print(f"\n{count} reachable targets, every library stopping when the COM is within "
          f"{args.tolerance * 1e3:.2f} mm; {legend}")
    print_rows(rows, count)
    report_failures(rows)

    if args.strict > 0:
        strict_runners = build_runners(model, args, libraries, hyps, modes, args.strict, skipped)
        if strict_runners:
            strict_rows = run_all(strict_runners, model, problems, args.repeats)
            print(f"\nthe same, the peers iterating until also both ankles within {args.strict:g} m and "
                  f"soles and torso within {args.strict:g} rad by their own kinematics (ours unchanged: "
                  f"exact by construction)")
            print_rows([r for r in rows if r.label == "ours"] + strict_rows, count)
            report_failures(strict_rows)

    unreachable_case(runners, model)
    return 0


if __name__ == "__main__":
    sys.exit(main())
