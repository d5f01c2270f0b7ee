# Parameters of the com_ik node (nao_com_ik_ros com_ik_node), read at start-up. rate, model and
# hip_yaw_pitch are read-only; the others may be changed while it runs (ros2 param set) and
# take effect at the next tick. `ros2 param describe /com_ik <name>` gives each one's range.
# Units: m, rad, s, Hz. Frame W ("support"): origin at the left ankle joint centre,
# x forward, y left, z up; the right ankle is at (0, -ankle_distance, 0).
# Write floating-point values with a decimal point (ROS parameter types are strict).
com_ik:
  ros__parameters:
    rate: 100.0                   # Hz: solver ticks, joint_commands and ~/com
    model: "v50"                  # NAO version: v33, v40 or v50 (V6 uses v50)
    tolerance: 0.0001             # m: COM error counted as converged
    max_passes_per_tick: 10       # solver passes per tick at most
    time_budget_per_tick: 0.001   # s: no new pass starts after this much of a tick
    hip_yaw_pitch: 0.0            # rad: the fixed shared LHipYawPitch/RHipYawPitch
    ankle_distance: 0.1           # m: initial ankle distance d (until ~/ankle_distance)
    body_roll: 0.0                # rad: initial torso orientation in W, R = Rz(yaw) Ry(pitch) Rx(roll)
    body_pitch: 0.0
    body_yaw: 0.0
    target_com_x: 0.01            # m: initial COM target in W, so the robot stands on start
    target_com_y: -0.05           #    (above the ankle midpoint for ankle_distance 0.1)
    target_com_z: 0.22
    feedback: true                # warm-start the first solve from the measured leg angles and
                                  # report the tracking error; false: ignore measured leg angles
    quaternion_tolerance: 0.01    # |q|^2 - 1 beyond this: orientation rejected (else normalised)
    min_ankle_distance: 0.08      # m: ~/ankle_distance below is rejected (NAO's ~9 cm wide soles would overlap)
    max_ankle_distance: 0.3       # m: ~/ankle_distance above is rejected
    status_rate: 10.0             # Hz: ~/status (also sent at once when it changes)
    feet: "planted"               # planted: feet flat with fixed yaw, torso yaw solved; free: the paper's
    support: "double"             # which feet bear weight: double, left or right (also ~/support)
    other_foot_yaw: 0.0           # rad: planted mode, the other foot's yaw in W
    min_support_margin: 0.0       # m: refuse postures whose COM projection is less than this inside
                                  # the support polygon (-1.0: allow statically unstable postures)
    motion: smooth                # smooth: planned ZMP- and speed-bounded motions, support changes
                                  # sequenced; direct: each command solved as given
    zmp_margin: 0.01              # m: smooth motion's planned ZMP stays this far inside the polygon
    velocity_fraction: 0.5        # smooth motion: leg joints under this fraction of their limits
    max_com_speed: 0.0            # m/s: smooth motion's COM speed bound (0: none)
