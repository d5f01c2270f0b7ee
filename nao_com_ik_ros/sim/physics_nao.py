"""A NAO with physics: MuJoCo rigid-body dynamics, ground contact, centre of pressure, falls.

:class:`PhysicsNao` stands the model of :mod:`.mujoco_model` on a floor and drives its 25
motors like NAO's position servos:

* the commanded positions go through :class:`~.servo_model.ServoModel` (clamped to the
  limits, ``HipYawPitch`` one motor, rate-limited to the joint velocity limits, first-order
  lag ``time_constant`` − kv/kp); its output is the servo reference, which the joints follow
  with the PD's own lag kv/kp — about ``time_constant`` overall, as the kinematic model;
* each motor is a MuJoCo position actuator (stiffness ``kp``, damping ``kv``, torque
  saturation at ±``torque_scale`` × the URDF effort), with a slow integral term
  (``integral_gain``) that removes the static sag a finite stiffness leaves under gravity —
  the joints settle on their reference, as NAO's position-controlled servos do;
* MuJoCo integrates the whole body (free-floating torso, contacts, friction) at
  ``timestep``; :meth:`PhysicsNao.step` advances by any ``dt`` in whole timesteps.

What it measures (all SI; "W" is the support foot's frame):

* W: origin at the support ankle joint centre (the left ankle in double and left support,
  the right ankle in right support), axes those of the support foot (x forward along the
  sole, y to the left, z along the sole normal). With the foot flat on the floor z is
  vertical and W is the support frame; unlike the kinematic simulator it is not
  recovered from the posture, it is where the foot really is;
* :meth:`measured_com` — the true whole-body COM in W;
* :meth:`cop` — the centre of pressure of the sole contact forces on the floor, in W;
  :meth:`foot_forces` the normal force under each sole (N);
* :meth:`support_polygon` / :meth:`com_margin` / :meth:`cop_margin` — the convex hull of the
  loaded soles and the signed distance (m, positive inside) of the COM's ground projection
  and of the CoP to its edge;
* :meth:`status` — ERROR ``fallen`` (latched until :meth:`reset`) when the torso tilts
  past ``fall_tilt`` or anything but a sole touches the floor; WARN when a loaded foot slips
  (its ankle moves ``slip_distance`` or turns ``slip_yaw`` on the floor) or a foot that
  should bear weight lifts (normal force below ``lift_fraction`` of the weight for
  ``lift_time``); OK otherwise.

Needs the ``mujoco`` package (``pip install 'mujoco>=4.0,<5'``, the package's ``[physics]``
extra); :func:`mujoco_available` tells whether it is there. The settings are
:mod:`.physics_settings`, the falls/slips/lifts and the status :mod:`.physics_events`, the
ServoModel-shaped view of the measured joints :mod:`.measured_servos` (all importable from
here too).
"""
from __future__ import annotations

import math
from typing import Mapping, Optional

import numpy as np

from ..exceptions import InvalidInputError
from ..kinematics.forward_kinematics import body_poses
from ..model import ALL_JOINT_NAMES, load_model
from ..solver.support_polygon import convex_hull
from .measured_servos import MeasuredServos
from .mujoco_model import (FLOOR_GEOM, GRAVITY, LEFT_SOLE_GEOM, RIGHT_SOLE_GEOM, ROOT_BODY,
                           actuator_joint_names, mjcf_xml, sole_corners)
from .physics_events import (ERROR, OK, SLIP_HOLD, WARN, FootContact, PhysicsEvents, SlipEvent,
                             polygon_margin, wrap_angle, yaw_of)
from .physics_settings import SUPPORTS, PhysicsSettings, mujoco_available
from .servo_model import POSTURES, CommandOutcome, ServoModel

__all__ = ["PhysicsNao", "PhysicsSettings", "MeasuredServos", "FootContact", "SlipEvent",
           "mujoco_available", "polygon_margin", "convex_hull", "SUPPORTS", "SLIP_HOLD",
           "OK", "WARN", "ERROR"]


class PhysicsNao(PhysicsEvents):
    """A simulated NAO with MuJoCo physics (26 joints, 25 motors, two box soles on a floor).

    Construct, :meth:`set_targets`, :meth:`step`, read :meth:`joint_positions`,
    :meth:`measured_com`, :meth:`cop`, :meth:`status`. JointState-shaped commands, their
    validation and problem reporting are the node layer's:
    :class:`~nao_com_ik_ros.nodes.simulated_nao_physics.PhysicsSimulatedNao`.
    """

    def __init__(self, settings: PhysicsSettings | None = None) -> None:
        import mujoco

        self._mj = mujoco
        self.settings = settings = settings or PhysicsSettings()
        settings.validate()
        self.model = load_model(settings.model)
        self.hardware_id = f"nao_{settings.model}_mujoco"
        self.mj_model = mujoco.MjModel.from_xml_string(mjcf_xml(self.model, settings))
        self.mj_data = mujoco.MjData(self.mj_model)
        m = self.mj_model
        obj = mujoco.mjtObj
        self.names: tuple[str, ...] = ALL_JOINT_NAMES
        self._qadr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, n)]
                               for n in self.names])
        self._vadr = np.array([m.jnt_dofadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, n)]
                               for n in self.names])
        motors = actuator_joint_names(self.model)
        self._act = np.array([mujoco.mj_name2id(m, obj.mjOBJ_ACTUATOR, n) for n in motors])
        index = {n: i for i, n in enumerate(self.names)}
        self._motor_joint = np.array([index[n] for n in motors])  # joint index of each motor
        self._root = mujoco.mj_name2id(m, obj.mjOBJ_BODY, ROOT_BODY)
        self._ankle = {"left": mujoco.mj_name2id(m, obj.mjOBJ_BODY, "LAnkleRoll"),
                       "right": mujoco.mj_name2id(m, obj.mjOBJ_BODY, "RAnkleRoll")}
        self._sole_geom = {mujoco.mj_name2id(m, obj.mjOBJ_GEOM, LEFT_SOLE_GEOM): "left",
                           mujoco.mj_name2id(m, obj.mjOBJ_GEOM, RIGHT_SOLE_GEOM): "right"}
        self._floor = mujoco.mj_name2id(m, obj.mjOBJ_GEOM, FLOOR_GEOM)
        self._corners = {"left": sole_corners(self.model, "L"), "right": sole_corners(self.model, "R")}
        self.weight = self.model.total_mass * GRAVITY
        #: the servo reference generator (commanded targets → rate-limited, lagged reference);
        #: its lag leaves out the PD's own (kv/kp) so that the joints respond with about
        #: ``time_constant`` overall, like the kinematic servo model
        self.reference = ServoModel(self.model, self.reference_time_constant(settings.time_constant),
                                    settings.velocity_scale)
        #: a ServoModel-shaped view whose positions/velocities are the measured ones
        self.servos = MeasuredServos(self)
        self._integral = np.zeros(len(motors))
        self._force6 = np.zeros(6)
        self._time_offset = 0.0
        self.support = settings.support
        self.reset(POSTURES[settings.initial_posture])

    # ----------------------------------------------------------------- state and commands

    def reset(self, posture: Mapping[str, float] | None = None) -> None:
        """Stand the robot back up at rest in ``posture`` (default: the initial posture),
        both soles flat on the floor, the left foot's x axis along the world's x, the ankles'
        midpoint above the world origin. Clears falls, slips and the servo integrators.
        Sim time keeps running (it never goes back)."""
        mj = self._mj
        posture = POSTURES[self.settings.initial_posture] if posture is None else posture
        self._time_offset += self.mj_data.time
        mj.mj_resetData(self.mj_model, self.mj_data)
        self.reference.reset(posture)
        q = self.reference.position_dict()
        poses = body_poses(self.model, q)
        rot_tl, pos_tl = poses["LAnkleRoll"]
        pos_tr = poses["RAnkleRoll"][1]
        rot_wt = rot_tl.T  # the left foot flat and facing +x
        mid = rot_wt @ (0.5 * (pos_tl + pos_tr))
        ankle_height = self.model.legs.foot_height
        pos_wt = np.array([-mid[0], -mid[1], ankle_height - (rot_wt @ pos_tl)[2]])
        data = self.mj_data
        data.qpos[:3] = pos_wt
        quat = np.zeros(4)
        mj.mju_mat2Quat(quat, rot_wt.reshape(-1))
        data.qpos[3:7] = quat
        data.qpos[self._qadr] = self.reference.positions
        data.qvel[:] = 0.0
        self._integral[:] = 0.0
        data.ctrl[self._act] = self.reference.positions[self._motor_joint]
        mj.mj_forward(self.mj_model, data)
        self.fallen: Optional[str] = None
        self.slips: list[SlipEvent] = []
        self._slip_totals = {"left": 0.0, "right": 0.0}
        self._low_since: dict[str, Optional[float]] = {"left": None, "right": None}
        self._contacts = self._read_contacts()
        self._anchors = {side: self._foot_placement(side) for side in ("left", "right")}
        self._initial_foot_yaw = {side: self._anchors[side][1] for side in ("left", "right")}
        self._check_events()

    def reference_time_constant(self, time_constant: float) -> float:
        """The reference lag (s) that makes the joints' overall lag ``time_constant``."""
        return max(0.0, float(time_constant) - self.settings.kv / self.settings.kp)

    def set_time_constant(self, time_constant: float) -> None:
        """Change the servos' overall time constant (s) from the next step on."""
        if not (math.isfinite(time_constant) and time_constant >= 0.0):
            raise InvalidInputError("time_constant", f"must be >= 0 s, got {time_constant}")
        self._time_constant = float(time_constant)
        self.reference.time_constant = self.reference_time_constant(time_constant)

    @property
    def time_constant(self) -> float:
        """The servos' overall time constant (s): reference lag plus the PD's kv/kp."""
        return getattr(self, "_time_constant", self.settings.time_constant)

    def set_targets(self, targets: Mapping[str, float]) -> CommandOutcome:
        """New position targets (rad) for the named joints (known names, finite values);
        clamped to the limits, ``HipYawPitch`` one motor (see :class:`ServoModel`)."""
        return self.reference.command(targets)

    def set_support(self, support: str) -> None:
        """Which feet should bear weight ("double", "left", "right"); also picks W's foot."""
        if support not in SUPPORTS:
            raise InvalidInputError("support", f"unknown support {support!r}; expected one of "
                                               f"{', '.join(SUPPORTS)}")
        self.support = support
        self._low_since = {"left": None, "right": None}

    @property
    def sim_time(self) -> float:
        """Simulated seconds since construction (monotonic across :meth:`reset`)."""
        return self._time_offset + self.mj_data.time

    def step(self, dt: float) -> None:
        """Advance the simulation by ``dt`` seconds (rounded to whole timesteps; the rest
        is carried over to the next call); a dt ≤ 0 or not finite does nothing."""
        if not (dt > 0.0 and math.isfinite(dt)):
            return
        mj, m, data, s = self._mj, self.mj_model, self.mj_data, self.settings
        h = m.opt.timestep
        self._debt = getattr(self, "_debt", 0.0) + dt
        n = int(self._debt / h + 1e-9)
        self._debt -= n * h
        ki = s.integral_gain
        limit = s.integral_limit
        for _ in range(n):
            self.reference.step(h)
            ref = self.reference.positions[self._motor_joint]
            if ki > 0.0:
                self._integral += ki * h * (ref - data.qpos[self._qadr[self._motor_joint]])
                np.clip(self._integral, -limit, limit, out=self._integral)
                data.ctrl[self._act] = ref + self._integral
            else:
                data.ctrl[self._act] = ref
            mj.mj_step(m, data)
        if n:
            self._contacts = self._read_contacts()
            self._check_events()

    # ----------------------------------------------------------------- joints

    def joint_names(self) -> tuple[str, ...]:
        return self.names

    def joint_positions(self) -> np.ndarray:
        """Measured positions (rad) of the 26 joints, in ``joint_names()`` order."""
        return self.mj_data.qpos[self._qadr].copy()

    def joint_velocities(self) -> np.ndarray:
        """Measured velocities (rad/s) of the 26 joints."""
        return self.mj_data.qvel[self._vadr].copy()

    def joint_efforts(self) -> np.ndarray:
        """Motor torques (N·m) of the 26 joints (``RHipYawPitch``: 0, it has no motor)."""
        out = np.zeros(len(self.names))
        out[self._motor_joint] = self.mj_data.actuator_force[self._act]
        return out

    def position_dict(self) -> dict[str, float]:
        return dict(zip(self.names, self.joint_positions().tolist()))

    # ----------------------------------------------------------------- frames and COM

    def support_foot(self) -> str:
        """The foot W is attached to: "right" in right support, else "left"."""
        return "right" if self.support == "right" else "left"

    def support_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """W's axes (3×3, columns) and origin (3,) in the world frame."""
        body = self._ankle[self.support_foot()]
        return self.mj_data.xmat[body].reshape(3, 3).copy(), self.mj_data.xpos[body].copy()

    def ankle_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """W recovered from the two ankles (axes and origin in the world): z the
        mean sole normal, y the horizontal unit vector from the right ankle to the left one,
        x = y × z, origin the left ankle. Independent of how the feet are turned."""
        data = self.mj_data
        left, right = self._ankle["left"], self._ankle["right"]
        z = data.xmat[left].reshape(3, 3)[:, 2] + data.xmat[right].reshape(3, 3)[:, 2]
        z /= np.linalg.norm(z)
        y = data.xpos[left] - data.xpos[right]
        y -= np.dot(y, z) * z
        y /= np.linalg.norm(y)
        return np.column_stack((np.cross(y, z), y, z)), data.xpos[left].copy()

    def _frame(self, frame: Optional[str]) -> tuple[np.ndarray, np.ndarray]:
        frame = frame or self.settings.com_frame
        if frame == "ankles" and self.support == "double":
            return self.ankle_frame()
        if frame not in ("foot", "ankles"):
            raise InvalidInputError("frame", f"unknown frame {frame!r}; expected foot or ankles")
        return self.support_frame()

    def to_support(self, world_point, frame: Optional[str] = None) -> np.ndarray:
        """A world point in W (``frame``: "foot" or "ankles", default ``com_frame``)."""
        rot, origin = self._frame(frame)
        return rot.T @ (np.asarray(world_point, dtype=float) - origin)

    def com_world(self) -> np.ndarray:
        """Whole-body COM (m) in the world frame."""
        return self.mj_data.subtree_com[self._root].copy()

    def measured_com(self, frame: Optional[str] = None) -> np.ndarray:
        """Whole-body COM (m) in W: the support foot's frame (``frame="foot"``, the default
        ``com_frame``) or, in double support, the frame of the two ankles (``"ankles"``)."""
        return self.to_support(self.com_world(), frame)

    def com_projection(self) -> np.ndarray:
        """The COM's vertical projection on the floor, in W (m)."""
        c = self.com_world()
        c[2] = 0.0
        return self.to_support(c)

    def torso_rpy(self) -> tuple[float, float, float]:
        """Torso roll, pitch, yaw (rad) in W (R = Rz·Ry·Rx)."""
        from ..kinematics.rotations import matrix_to_rpy

        rot_w, _ = self._frame(None)
        return matrix_to_rpy(rot_w.T @ self.mj_data.xmat[self._root].reshape(3, 3))

    def torso_tilt(self) -> float:
        """Angle (rad) between the torso's z axis and the world vertical."""
        return math.acos(max(-1.0, min(1.0, float(self.mj_data.xmat[self._root][8]))))

    def foot_yaw(self) -> dict[str, float]:
        """Each foot's yaw on the floor (rad) since the last reset."""
        return {side: wrap_angle(yaw_of(self.mj_data.xmat[self._ankle[side]].reshape(3, 3))
                            - self._initial_foot_yaw[side]) for side in ("left", "right")}

    # ----------------------------------------------------------------- contact

    def _read_contacts(self) -> dict[str, FootContact]:
        mj, m, data = self._mj, self.mj_model, self.mj_data
        force = {"left": 0.0, "right": 0.0}
        moment = {"left": np.zeros(3), "right": np.zeros(3)}
        self._bumps: set[str] = set()
        ncon = data.ncon
        if ncon:
            geoms = data.contact.geom
            for i in range(ncon):
                g1, g2 = int(geoms[i][0]), int(geoms[i][1])
                other = g2 if g1 == self._floor else g1 if g2 == self._floor else None
                if other is None:
                    continue
                side = self._sole_geom.get(other)
                if side is None:
                    self._bumps.add(mj.mj_id2name(m, mj.mjtObj.mjOBJ_GEOM, other) or str(other))
                    continue
                mj.mj_contactForce(m, data, i, self._force6)
                fn = float(self._force6[0])
                if fn > 0.0:
                    force[side] += fn
                    moment[side] += fn * data.contact.pos[i]
        out = {}
        for side in ("left", "right"):
            cop = moment[side] / force[side] if force[side] > 0.0 else None
            if cop is not None:
                cop[2] = 0.0
            out[side] = FootContact(force[side], cop)
        return out

    def foot_forces(self) -> tuple[float, float]:
        """Normal forces (N) under the left and the right sole."""
        return self._contacts["left"].normal_force, self._contacts["right"].normal_force

    def cop(self) -> Optional[np.ndarray]:
        """Centre of pressure of both soles' contact forces on the floor, in W (m); None
        when no sole touches the floor."""
        total = sum(c.normal_force for c in self._contacts.values())
        if total <= 0.0:
            return None
        point = sum(c.normal_force * c.cop for c in self._contacts.values() if c.cop is not None)
        return self.to_support(point / total)

    def loaded_feet(self) -> tuple[str, ...]:
        limit = self.settings.lift_fraction * self.weight
        return tuple(side for side in ("left", "right") if self._contacts[side].normal_force > limit)

    def support_polygon(self, feet: tuple[str, ...] | None = None) -> np.ndarray:
        """Convex hull (k×2, m, W's x–y, counter-clockwise) of the loaded soles (or of
        ``feet``) projected on the floor."""
        feet = self.loaded_feet() if feet is None else feet
        points = []
        for side in feet:
            body = self._ankle[side]
            rot = self.mj_data.xmat[body].reshape(3, 3)
            for corner in self._corners[side]:
                p = self.mj_data.xpos[body] + rot @ corner
                p[2] = 0.0
                points.append(self.to_support(p)[:2])
        return convex_hull(np.array(points).reshape(-1, 2))

    def com_margin(self) -> float:
        """Signed distance (m) of the COM's ground projection to the support polygon's edge."""
        return polygon_margin(self.support_polygon(), self.com_projection()[:2])

    def cop_margin(self) -> float:
        """Signed distance (m) of the CoP to the support polygon's edge (−inf: no contact)."""
        c = self.cop()
        return -math.inf if c is None else polygon_margin(self.support_polygon(), c[:2])
