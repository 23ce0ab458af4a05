# yaml-language-server: $schema=../../schemas/platform.schema.json
# The Piper on the back of a Unitree A2 standing on the ground. World frame: on the ground
# under the trunk, x forward. Trunk and legs from unitree_ros a2_description (numbers only):
# trunk collision about x ∈ [-0.33, 0.39], y ∈ ±0.14, z ∈ [-0.078, 0.13] in the trunk frame,
# standing with the trunk frame 0.42 m above the ground; hips at (±0.259, ±0.075), thighs
# ±0.128 outward, thigh and calf 0.275 m, feet spheres of 32 mm.
name: a2
description: AgileX Piper with an eye-in-hand D435i on a Unitree A2 quadruped, standing
robot:
  urdf: ../piper/piper.urdf
  self_collision: ../piper/self_collision.yaml
  base_link: base_link
  tip_link: link6
  tip_from_camera:
    xyz: [-0.0575, 0.0, 0.0475]
    rpy: [0.0, 0.0, -1.5707963267948966]
  camera: { width: 640, height: 480, fx: 615.0, fy: 615.0, cx: 320.0, cy: 240.0 }
  postures:
    stowed: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    observe: [0.0, 1.2, -1.0, 0.0, 0.55, 0.0]
    survey: [0.0, 0.2, -0.85, 0.0, 1.1, 0.0]
  start: stowed
# The arm's base on a 10 mm plate on the trunk top (z 0.092 in the trunk frame), 5 cm behind
# the trunk origin so the front protrusions stay clear of the shoulder.
world_from_base: { xyz: [-0.05, 0.0, 0.522] }
limits:
  velocity_rad_s: [3.0, 3.0, 3.0, 3.0, 3.0, 3.0]
  acceleration_rad_s2: [6.0, 6.0, 6.0, 6.0, 6.0, 6.0]
  scaling: 0.4   # slower on the legged base: arm motion shakes the trunk
scene:
  - name: trunk
    pose: { xyz: [0.03, 0.0, 0.427] }
    geometry: { box: { size: [0.72, 0.28, 0.17] } }
  - name: trunk_front
    pose: { xyz: [0.32, 0.0, 0.53] }
    geometry: { box: { size: [0.14, 0.20, 0.04] } }
  - name: mount_plate
    pose: { xyz: [-0.05, 0.0, 0.517] }
    geometry: { box: { size: [0.12, 0.12, 0.01] } }
  # Legs, standing: thigh from hip to knee, calf from knee to foot (capsules along local z).
  - name: thigh_fl
    pose: { xyz: [0.162, 0.203, 0.3225], rpy: [0.0, 0.7845, 0.0] }
    geometry: { capsule: { radius: 0.04, length: 0.275 } }
  - name: calf_fl
    pose: { xyz: [0.162, 0.203, 0.129], rpy: [0.0, -0.7845, 0.0] }
    geometry: { capsule: { radius: 0.025, length: 0.275 } }
  - name: foot_fl
    pose: { xyz: [0.259, 0.203, 0.032] }
    geometry: { sphere: { radius: 0.032 } }
  - name: thigh_fr
    pose: { xyz: [0.162, -0.203, 0.3225], rpy: [0.0, 0.7845, 0.0] }
    geometry: { capsule: { radius: 0.04, length: 0.275 } }
  - name: calf_fr
    pose: { xyz: [0.162, -0.203, 0.129], rpy: [0.0, -0.7845, 0.0] }
    geometry: { capsule: { radius: 0.025, length: 0.275 } }
  - name: foot_fr
    pose: { xyz: [0.259, -0.203, 0.032] }
    geometry: { sphere: { radius: 0.032 } }
  - name: thigh_rl
    pose: { xyz: [-0.357, 0.203, 0.3225], rpy: [0.0, 0.7845, 0.0] }
    geometry: { capsule: { radius: 0.04, length: 0.275 } }
  - name: calf_rl
    pose: { xyz: [-0.357, 0.203, 0.129], rpy: [0.0, -0.7845, 0.0] }
    geometry: { capsule: { radius: 0.025, length: 0.275 } }
  - name: foot_rl
    pose: { xyz: [-0.259, 0.203, 0.032] }
    geometry: { sphere: { radius: 0.032 } }
  - name: thigh_rr
    pose: { xyz: [-0.357, -0.203, 0.3225], rpy: [0.0, 0.7845, 0.0] }
    geometry: { capsule: { radius: 0.04, length: 0.275 } }
  - name: calf_rr
    pose: { xyz: [-0.357, -0.203, 0.129], rpy: [0.0, -0.7845, 0.0] }
    geometry: { capsule: { radius: 0.025, length: 0.275 } }
  - name: foot_rr
    pose: { xyz: [-0.259, -0.203, 0.032] }
    geometry: { sphere: { radius: 0.032 } }
  - name: ground
    pose: { xyz: [0.0, 0.0, -0.01] }
    geometry: { box: { size: [4.0, 4.0, 0.02] } }
# What the platform's agent accepts (these are the defaults; `cylrun agent` flags override).
agent:
  max_plan_age_s: 30          # plans older than this are stale
  max_clock_skew_s: 2         # plans stamped further in the future are refused
  max_plan_duration_s: 300    # five minutes
  max_waypoints: 100000       # a 5-minute plan at 200 Hz has 60 000
  max_payload_bytes: 16777216 # 16 MiB, refused unread beyond
