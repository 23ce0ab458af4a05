# yaml-language-server: $schema=../schemas/mission.schema.json
#
# RoboCup Rescue / ASTM "linear rail inspect": five capped pipes (inner diameter 50 mm, outer
# 60 mm, 55 mm deep) mounted at different heights and orientations on a 600 mm rail in front
# of the tabletop Piper. The arm starts stowed; for each pipe the camera must look into the
# cavity so that at least 85 % of its bottom is visible.
#
# The paper's simulation protocol (§IV-A): every pipe's pose is given (the simulator's ground
# truth), so perception error is removed and only viewpoint generation, planning and execution
# are exercised. specs/astm_bottom.yaml is the same fixture, perceived.
name: astm_bottom_given
description: The ASTM linear-rail fixture with the pipes' poses given (perception bypassed)
platform: tabletop

robot:
  start: stowed
# Triggered once: the arm unfolds to a posture facing the rail, then visits each pipe.
survey: observe

# The paper's thresholds (§IV-A); every target may override any of them.
observation:
  axis_max: 0.15 rad            # θ_max
  lateral_max: 5 mm             # e_lat,max
  standoff: { min: 80 mm, desired: 200 mm, max: 380 mm }
  rim_clearance: 2 mm           # r_clear
  visibility_min: 0.85          # V_min
  # Beyond the paper: keep the arm, gripper and camera 1 cm from the fixture at the inspection
  # state, so the search does not return views whose fingers touch a pipe (more than the
  # planner's 5 mm padding, which grows boxes by up to 5·√3 mm at their corners).
  clearance_min: 10 mm

# The fixture, in the world frame (the table top). The rail is 600 mm long; each pipe's
# closed end sits on its front face at x = 0.60 m.
scene:
  - name: rail
    pose: { xyz: [0.62, 0.0, 0.17] }
    geometry: { box: { size: [0.04, 0.60, 0.16] } }

targets:
  - id: pipe_1                  # faces the robot's base, yawed 22°
    cavity: &astm { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
    source:
      pose: { frame: world, opening: [0.5489, -0.2196, 0.17], axis: [0.9285, -0.3714, 0.0] }
  - id: pipe_2                  # faces the robot, tilted 20°: the opening looks down
    cavity: *astm
    source:
      pose: { frame: world, opening: [0.5483, -0.12, 0.2112], axis: [0.9397, 0.0, 0.342] }
  - id: pipe_3                  # faces the robot straight on
    cavity: *astm
    source:
      pose: { frame: world, opening: [0.545, 0.0, 0.17], axis: [1.0, 0.0, 0.0] }
  - id: pipe_4                  # tilted 50°: the opening looks up toward the robot
    cavity: *astm
    source:
      pose: { frame: world, opening: [0.5646, 0.12, 0.1621], axis: [0.6428, 0.0, -0.766] }
  - id: pipe_5                  # yawed 22° toward the base, tilted 30°
    cavity: *astm
    source:
      pose: { frame: world, opening: [0.5558, 0.2223, 0.2275], axis: [0.8041, 0.3216, -0.5] }

solver:
  rng_seed: 7
  # Half the seeds around the posture facing the rail as well: after a failed target the arm
  # may be left far from the next pipe's views.
  seed_around: [observe]
