# Parameters of the com_ik node (nao_com_ik_ros com_ik_node), read at start-up. Keyed /** so
# they apply to the node under any name or namespace. The initial_* values are the command at
# start-up (then the command topics set it) and, like rate, model, hip_yaw_pitch and
# autostart, read-only; the others may be changed while it runs (ros2 param set) and take
# effect at the next tick. `ros2 param describe /com_ik <name>` gives each one's range.
# Units: m, rad, s, Hz. Frame W ("support"): origin at the support ankle joint centre (the
# left one in double support), x forward, y left, z up; the right ankle at (0, -d, 0).
# Write floating-point values with a decimal point (ROS parameter types are strict).
/**:
  ros__parameters:
    rate: 100.0                   # Hz: solver ticks, joint_commands and ~/com
    model: "v50"                  # NAO version: v33, v40 or v50 (V6 uses v50)
    tolerance: 0.0001             # m: COM error counted as converged
    max_passes_per_tick: 10       # solver passes per tick at most
    time_budget_per_tick: 0.001   # s: no new pass starts after this much of a tick
    hip_yaw_pitch: 0.0            # rad: the fixed shared LHipYawPitch/RHipYawPitch
    initial_ankle_distance: 0.1   # m: ankle distance d at start-up (then ~/ankle_distance)
    initial_body_roll: 0.0        # rad: torso orientation in W at start-up, R = Rz(yaw) Ry(pitch) Rx(roll)
    initial_body_pitch: 0.0
    initial_body_yaw: 0.0
    initial_target_com_x: 0.01    # m: COM target in W when enabled without a measured posture
    initial_target_com_y: -0.05   #    (above the ankle midpoint for ankle distance 0.1)
    initial_target_com_z: 0.22
    feedback: true                # enable from the measured posture (its COM, its leg angles) and
                                  # report the tracking error; false: ignore measured leg angles
    quaternion_tolerance: 0.01    # |q|^2 - 1 beyond this: orientation rejected (else normalised)
    min_ankle_distance: 0.082     # m: ~/ankle_distance below is rejected (parallel soles overlap below 0.0812)
    max_ankle_distance: 0.3       # m: ~/ankle_distance above is rejected
    status_rate: 10.0             # Hz: status on /diagnostics (a change of level is sent at once)
    feet: "planted"               # planted: feet flat with fixed yaw, torso yaw solved; free: the paper's
    initial_support: "double"     # which feet bear weight at start-up: double, left or right (then ~/support)
    other_foot_yaw: 0.0           # rad: planted mode, the other foot's yaw in W
    min_support_margin: 0.0       # m: refuse postures whose COM projection is less than this inside
                                  # the support polygon (-1.0: allow statically unstable postures)
    motion: smooth                # smooth: planned ZMP- and speed-bounded motions, support changes
                                  # sequenced; direct: each command solved as given
    zmp_margin: 0.01              # m: smooth motion's planned ZMP stays this far inside the polygon
    velocity_fraction: 0.5        # smooth motion: leg joints under this fraction of their limits
    max_com_speed: 0.0            # m/s: smooth motion's COM speed bound (0: none)
    com_path_bounds: retime       # a ~/com_path breaking the bounds: retime (slowed) or reject
    autostart: false              # true: enabled at start-up; false: nothing commanded until ~/enable
    marker_rate: 5.0              # Hz: ~/markers (target, COM, support polygon; only while subscribed)
    outputs: ["joint_state", "joint_trajectory"]      # command outputs: joint_state (joint_commands), forward_command
                                  # (leg_position_controller/commands, Float64MultiArray),
                                  # joint_trajectory (~/joint_trajectory, with the motion planner)
    forward_command_joints: ["LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch",
                             "LAnkleRoll", "RHipYawPitch", "RHipRoll", "RHipPitch", "RKneePitch",
                             "RAnklePitch", "RAnkleRoll"]  # forward_command's order (ros2_controllers.yaml)
