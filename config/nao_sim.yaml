# Parameters of the simulated NAO (nao_com_ik_ros nao_sim_driver), read at start-up. Keyed /**
# so they apply to the node under any name or namespace. time_constant, command_extrapolation,
# real_time_factor and status_rate may be changed while it runs (ros2 param set); the others are
# read-only.
/**:
  ros__parameters:
    rate: 100.0                # Hz of simulation time: each tick advances it by 1/rate s
    real_time_factor: 1.0      # simulated s per wall-clock s (0.0: as fast as possible)
    publish_clock: false       # true: publish /clock from simulation time (for use_sim_time:=true)
    model: "v50"               # NAO version: v33, v40 or v50
    time_constant: 0.03        # s: first-order servo lag (0.0: rate limit only)
    command_extrapolation: 0.05  # s: a command with velocities goes on along them while the next is late
    velocity_scale: 1.0        # x the model's joint velocity limits (the servo speed cap)
    initial_posture: "stand"   # "stand" (bent knees, soles flat, arms down) or "zero"
    status_rate: 1.0           # Hz: status on /diagnostics (a change of level is sent at once)
    physics: true              # MuJoCo rigid-body physics (false: kinematic servo model)
    marker_rate: 5.0           # Hz: ~/markers (measured COM, CoP, stick figure, soles; only while subscribed)
    publish_robot_description: true  # the URDF on robot_description (false where robot_state_publisher does)
