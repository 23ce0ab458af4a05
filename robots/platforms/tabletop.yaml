# yaml-language-server: $schema=../../schemas/platform.schema.json
# The AgileX Piper on a table: world frame on the table top, the arm's base at its origin.
name: tabletop
description: AgileX Piper with an eye-in-hand D435i, bolted to a 1.2 m × 1.2 m table
robot:
  urdf: ../piper/piper.urdf
  self_collision: ../piper/self_collision.yaml
  base_link: base_link
  tip_link: link6
  # The D435i colour optical frame on the flange (same pose as camera_color_optical_frame in
  # the URDF): 57.5 mm behind the flange axis, 47.5 mm forward, image y toward the gripper.
  tip_from_camera:
    xyz: [-0.0575, 0.0, 0.0475]
    rpy: [0.0, 0.0, -1.5707963267948966]
  camera: { width: 640, height: 480, fx: 615.0, fy: 615.0, cx: 320.0, cy: 240.0 }
  postures:
    stowed: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]          # the Piper's rest posture, folded
    observe: [0.0, 1.2, -1.0, 0.0, 0.55, 0.0]       # camera ~37° down, 0.35 m above the table
    survey: [0.0, 0.2, -0.85, 0.0, 1.1, 0.0]        # camera back and up, the whole fixture in view
  start: stowed
world_from_base: { xyz: [0.0, 0.0, 0.0] }
limits:
  velocity_rad_s: [3.0, 3.0, 3.0, 3.0, 3.0, 3.0]
  acceleration_rad_s2: [6.0, 6.0, 6.0, 6.0, 6.0, 6.0]
  scaling: 0.5
scene:
  - name: table
    pose: { xyz: [0.3, 0.0, -0.011] }
    geometry: { box: { size: [1.2, 1.2, 0.02] } }
# What the platform's agent accepts (these are the defaults; `cylrun agent` flags override).
agent:
  max_plan_age_s: 30          # plans older than this are stale
  max_clock_skew_s: 2         # plans stamped further in the future are refused
  max_plan_duration_s: 300    # five minutes
  max_waypoints: 100000       # a 5-minute plan at 200 Hz has 60 000
  max_payload_bytes: 16777216 # 16 MiB, refused unread beyond
