# An example ros2_control controller configuration for a NAO whose hardware interface exposes
# position command interfaces on the leg joints. com_ik with
#   outputs: ["joint_state", "forward_command"]
# publishes each tick's leg command as std_msgs/Float64MultiArray on
# leg_position_controller/commands, the topic of the controller below, in the order of its
# `joints` list (com_ik's forward_command_joints parameter, whose default is this list).
# Measured joint states come back from the joint_state_broadcaster on joint_states, which
# com_ik reads for its feedback and the arm and head angles.
controller_manager:
  ros__parameters:
    update_rate: 100  # Hz, com_ik's default rate

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

    leg_position_controller:
      type: forward_command_controller/ForwardCommandController

leg_position_controller:
  ros__parameters:
    joints:
      - LHipYawPitch
      - LHipRoll
      - LHipPitch
      - LKneePitch
      - LAnklePitch
      - LAnkleRoll
      - RHipYawPitch
      - RHipRoll
      - RHipPitch
      - RKneePitch
      - RAnklePitch
      - RAnkleRoll
    interface_name: position
