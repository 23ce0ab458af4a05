# yaml-language-server: $schema=../schemas/mission.schema.json
#
# The ASTM linear-rail fixture of astm_bottom.yaml, inspected by the Piper on the back of a
# Unitree A2 standing in front of it. World frame: on the ground under the trunk; the rail sits
# on a post so that the pipes are where they are for the tabletop arm, relative to the arm's
# base (which stands 0.522 m above the ground, 5 cm behind the trunk origin).
name: astm_bottom_a2
description: Inspect the bottom of the five pipes of an ASTM linear-rail fixture from a Piper on a Unitree A2
platform: a2

robot:
  start: stowed
# Triggered once: the arm unfolds to the survey posture, captures one image of the rail, finds
# every pipe in it (the simulated platform renders the scene; its segmenter gives each pipe's
# body and rim masks), then visits each pipe. `truth` is the simulation's: where the pipes
# really are. The camera renders it, and the report verifies every view against it, so
# perception error shows in the outcome.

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

# The fixture, in the world frame (the ground). The rail is 600 mm long; each pipe's closed
# end sits on its front face.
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
  # Half the seeds around the survey posture as well: after a failed target the arm may be
  # left far from the next pipe's views.
  seed_around: [survey]
