"""The simulated NAO's dynamics, without ROS.

* :mod:`.servo_model` — kinematic position servos (rate-limited first-order lag);
* :mod:`.mujoco_model` — the MJCF text of a NAO built from the package's model data;
* :mod:`.physics_nao` — :class:`~.physics_nao.PhysicsNao`, a MuJoCo rigid-body simulation
  with ground contact and centre of pressure (needs ``mujoco``); its settings
  (:mod:`.physics_settings`), its falls, slips and lifts (:mod:`.physics_events`) and the
  ServoModel-shaped view of its measured joints (:mod:`.measured_servos`);
* :mod:`.benchmark` — its real-time factor (``python -m nao_com_ik_ros.sim.benchmark``).

The node logic on top (JointState commands, problem reporting, the kinematic fallback) is
:mod:`nao_com_ik_ros.nodes.simulated_nao_physics`.

``mujoco`` is imported only inside :func:`~.mujoco_model.compile_model`,
:func:`~.physics_settings.mujoco_available` and :class:`~.physics_nao.PhysicsNao`, so this
package imports without it.
"""
