# yaml-language-server: $schema=../schemas/mission.schema.json
#
# specs/astm_bottom.yaml as a real camera would run it: the simulated camera sends the image
# alone, with no masks, and the runner finds every pipe's body and opening in it with the
# learned segmenter shipped in models/ (README, "Segmentation from the RGB image"). Each target
# gets the pipe whose opening is nearest its `expected` opening; perception, planning and
# verification see nothing of the renderer's masks.
name: astm_bottom_segmented
description: The ASTM linear-rail mission perceived from the learned segmenter's masks, not the renderer's
platform: tabletop

robot:
  start: stowed
  # A retry posture: the camera level with the rail, 0.30 m in front of the openings, looking
  # along +x. From the survey posture, high and far back, pipe 2 (its opening looking down) is
  # seen at 43° from above and the segmenter cuts its lit lower wall off; from here, at 30°.
  postures:
    front: [0.0, 1.52, -0.11, 0.0, -1.22, 0.0]

# Each pipe is perceived (§III-C): the arm unfolds to the survey posture and captures one image
# of the rail; every pipe is found in it (the simulated platform renders the scene; the runner
# segments it). A target whose estimate is not confident enough is captured again from
# `retry_postures`, in order. At each pipe's first view the camera looks
# again from close (`second_look`, on by default) and the arm moves again if the closer
# estimate needs it. `truth` is the simulation's: where the pipes really are. The camera
# renders it and the report verifies every view against it, so perception error shows in the
# outcome. specs/astm_bottom_given.yaml is the same fixture with the poses given.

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
  # Beyond the paper: the task's outcome. Success also needs the bottom's chart read down to
  # its 2 mm Landolt C, in the right direction (README, "Reading the chart").
  read: { gap: 2 mm }

# The fixture, in the world frame (the table top). The rail is 600 mm long; each pipe's
# closed end sits on its front face at x = 0.60 m.
scene:
  - name: rail
    pose: { xyz: [0.62, 0.0, 0.17] }
    geometry: { box: { size: [0.04, 0.60, 0.16] } }

targets:
  - id: pipe_1                  # faces the robot's base, yawed 22°
    cavity: &astm { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
    source: { capture: { posture: survey, retry_postures: [front, observe],
                         expected: { frame: world, opening: [0.55, -0.22, 0.17] } } }
    truth:
      frame: world
      opening: [0.5489, -0.2196, 0.17]
      axis: [0.9285, -0.3714, 0.0]
      # One large C beside the 2 mm one the mission reads (the others get a default chart:
      # C's of 3, 2, 1 and 0.5 mm in a row, their directions seeded by the id).
      chart: { landolt: [{ gap: 6 mm, orientation: left, centre: [-7 mm, 0 mm] }, { gap: 2 mm, orientation: up_right, centre: [14 mm, 0 mm] }] }
  - id: pipe_2                  # faces the robot, tilted 20°: the opening looks down
    cavity: *astm
    source: { capture: { posture: survey, retry_postures: [front, observe],
                         expected: { frame: world, opening: [0.55, -0.12, 0.21] } } }
    truth: { frame: world, opening: [0.5483, -0.12, 0.2112], axis: [0.9397, 0.0, 0.342] }
  - id: pipe_3                  # faces the robot straight on
    cavity: *astm
    source: { capture: { posture: survey, retry_postures: [front, observe],
                         expected: { frame: world, opening: [0.55, 0.0, 0.17] } } }
    truth:
      frame: world
      opening: [0.545, 0.0, 0.17]
      axis: [1.0, 0.0, 0.0]
      # The issue's chart: side by side, left to right, in the chart frame (up: world up).
      chart: { landolt: [{ gap: 4 mm, orientation: up_left }, { gap: 2 mm, orientation: right }, { gap: 1 mm, orientation: down }] }
  - id: pipe_4                  # tilted 50°: the opening looks up toward the robot
    cavity: *astm
    source: { capture: { posture: survey, retry_postures: [front, observe],
                         expected: { frame: world, opening: [0.56, 0.12, 0.16] } } }
    truth: { frame: world, opening: [0.5646, 0.12, 0.1621], axis: [0.6428, 0.0, -0.766] }
  - id: pipe_5                  # yawed 22° toward the base, tilted 30°
    cavity: *astm
    source: { capture: { posture: survey, retry_postures: [front, observe],
                         expected: { frame: world, opening: [0.56, 0.22, 0.23] } } }
    truth: { frame: world, opening: [0.5558, 0.2223, 0.2275], axis: [0.8041, 0.3216, -0.5] }

# The simulated camera sends the image alone, as a real one does; the runner segments it with
# the models below (relative to this file; their input sizes are read from the models) and
# tells the pipes apart by each target's `expected` opening: the fixture drawing's positions,
# to the nearest centimetre, within 40 mm.
execution:
  masks: none
perception:
  segmenter:
    body: { path: ../models/body.onnx }
    opening: { path: ../models/opening.onnx }

solver:
  rng_seed: 7
  # Half the seeds around the posture facing the rail as well (the survey posture is far back).
  seed_around: [observe]
