# yaml-language-server: $schema=../schemas/mission.schema.json
#
# One mission, two platforms at once: the tabletop Piper inspects the five pipes of the ASTM
# linear-rail fixture in front of it (specs/astm_bottom.yaml), while the Piper on the Unitree A2
# inspects a second rail of five pipes standing in front of the quadruped
# (specs/astm_bottom_a2.yaml). Target ids are per platform: each rail has its pipe_1 … pipe_5.
# The runner dispatches both platforms concurrently, each platform's pipes in order; the
# report has a section per platform
# (reports/astm_fleet/report.json, with each platform's own report, page and images in
# reports/astm_fleet/<platform>/). A platform that is lost fails its own pipes only.
name: astm_fleet
description: Inspect two ASTM linear-rail fixtures at once, one from a tabletop Piper and one from a Piper on a Unitree A2

# Shared by both platforms: the paper's thresholds (§IV-A), and the same 1 cm clearance from the
# fixture as the one-platform missions.
observation:
  axis_max: 0.15 rad            # θ_max
  lateral_max: 5 mm             # e_lat,max
  standoff: { min: 80 mm, desired: 200 mm, max: 380 mm }
  rim_clearance: 2 mm           # r_clear
  visibility_min: 0.85          # V_min
  clearance_min: 10 mm

platforms:
  # The tabletop arm; world frame: the table top. Pipes found in one survey capture.
  - platform: tabletop
    robot: { start: stowed }
    scene:
      - name: rail
        pose: { xyz: [0.62, 0.0, 0.17] }
        geometry: { box: { size: [0.04, 0.60, 0.16] } }
    targets:
      - id: pipe_1                  # faces the robot's base, yawed 22°
        cavity: &astm { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.5489, -0.2196, 0.17], axis: [0.9285, -0.3714, 0.0] }
      - id: pipe_2                  # faces the robot, tilted 20°: the opening looks down
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.5483, -0.12, 0.2112], axis: [0.9397, 0.0, 0.342] }
      - id: pipe_3                  # faces the robot straight on
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.545, 0.0, 0.17], axis: [1.0, 0.0, 0.0] }
      - id: pipe_4                  # tilted 50°: the opening looks up toward the robot
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.5646, 0.12, 0.1621], axis: [0.6428, 0.0, -0.766] }
      - id: pipe_5                  # yawed 22° toward the base, tilted 30°
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.5558, 0.2223, 0.2275], axis: [0.8041, 0.3216, -0.5] }

  # The arm on the A2; world frame: the ground under the trunk. The second rail sits on a post.
  - platform: a2
    robot: { start: stowed }
    scene:
      - name: rail
        pose: { xyz: [0.57, 0.0, 0.692] }
        geometry: { box: { size: [0.04, 0.60, 0.16] } }
      - name: post
        pose: { xyz: [0.59, 0.0, 0.306] }
        geometry: { box: { size: [0.04, 0.04, 0.612] } }
    targets:
      - id: pipe_1                  # faces the robot's base, yawed 22°
        cavity: &astm { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.4989, -0.2196, 0.6920], axis: [0.9285, -0.3714, 0.0] }
      - id: pipe_2                  # faces the robot, tilted 20°: the opening looks down
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.4983, -0.1200, 0.7332], axis: [0.9397, 0.0, 0.342] }
      - id: pipe_3                  # faces the robot straight on
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.4950, 0.0000, 0.6920], axis: [1.0, 0.0, 0.0] }
      - id: pipe_4                  # tilted 50°: the opening looks up toward the robot
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.5146, 0.1200, 0.6841], axis: [0.6428, 0.0, -0.766] }
      - id: pipe_5                  # yawed 22° toward the base, tilted 30°
        cavity: *astm
        source: { capture: { posture: survey } }
        truth: { frame: world, opening: [0.5058, 0.2223, 0.7495], axis: [0.8041, 0.3216, -0.5] }

solver:
  rng_seed: 7
  # Half the seeds around the posture facing the rail as well.
  seed_around: [observe]
