# yaml-language-server: $schema=../schemas/mission.schema.json
# The smallest mission: one pipe facing the robot, its opening given in the base frame.
name: minimal
platform: tabletop
targets:
  - id: pipe
    cavity: { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
    source:
      pose: { frame: base, opening: [0.50, 0.0, 0.20], axis: [1, 0, 0] }
