# yaml-language-server: $schema=../schemas/mission.schema.json
# A target measured in the camera frame at the `observe` posture (as a perception front end
# would report it): 30 cm ahead of the camera, its axis along the optical axis.
name: camera_frame
platform: tabletop
robot:
  start: observe
targets:
  - id: ahead
    cavity: { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
    source:
      pose: { frame: camera, posture: observe, opening: [0.0, 0.0, 0.30], axis: [0, 0, 1] }
    observation:
      standoff: { desired: 150 mm }
