# yaml-language-server: $schema=../schemas/mission.schema.json
# A platform given inline (no file in robots/platforms), with acuity and clearance terms.
name: inline_platform
platform:
  name: bench_arm
  description: a bare Piper on a bench, nothing around it
  robot:
    urdf: ../robots/piper/piper.urdf
    base_link: base_link
    tip_link: link6
    tip_from_camera: { xyz: [-0.0575, 0.0, 0.0475], rpy: [0, 0, -90 deg] }
    postures:
      home: [0, 1.2, -1.0, 0, 0.55, 0]
    start: home
  scene:
    - name: bench
      pose: { xyz: [0.3, 0.0, -0.011] }
      geometry: { box: { size: [1.2, 1.2, 0.02] } }
observation:
  acuity: { gap: 1.8 mm, pixels: 3 }   # resolve a 1.8 mm Landolt-C gap with ≥ 3 px
  clearance_min: 10 mm                 # keep 1 cm from the bench at the inspection state
targets:
  - id: low_pipe
    cavity: { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
    source:
      pose: { frame: world, opening: [0.45, 0.10, 0.12], axis: [0.8, 0.2, -0.5] }
