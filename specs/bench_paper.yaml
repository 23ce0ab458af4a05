# yaml-language-server: $schema=../schemas/mission.schema.json
#
# The paper's simulation comparison (§IV-B, Table I): 100 target configurations, the same
# start state, planner, executor and verification for every strategy; only viewpoint
# generation differs. `cylrun bench specs/bench_paper.yaml`.
name: bench_paper
description: Viewpoint strategies on 100 cylindrical targets, depth 0.40–0.70 m, tilt up to 50°
platform: tabletop
robot:
  postures:
    # q0: the camera 0.47 m above the table, 19 cm in front of the base, looking 29° down.
    bench_start: [0.0, 0.8, -1.2, 0.0, 1.0, 0.0]
  start: bench_start
# The paper's thresholds, fixed for every configuration.
observation:
  axis_max: 0.15 rad
  lateral_max: 5 mm
  standoff: { min: 80 mm, desired: 200 mm, max: 380 mm }
  rim_clearance: 2 mm
  visibility_min: 0.85
# The paper's optimizer settings (also cylrun's defaults).
solver:
  seeds: 48
  seed_radius: 0.35 rad
  max_updates: 300
  step_initial: 0.14 rad
  step_min: 5.0e-4 rad
  candidates: 16
  rng_seed: 1
bench:
  configurations: 100
  seed: 2026
  depth_min: 0.40 m
  depth_max: 0.70 m
  tilt_max: 50 deg
  image_fraction: 0.5
  cavity: { inner_diameter: 50 mm, outer_diameter: 60 mm, length: 55 mm }
  view_samples: 24
  ik_restarts: 80                # the only limit: no wall clock (≈ what 5 ms bought here)
  ik_tolerance: 1.0e-5
  oracle_seeds: 2048             # the collision-aware oracle: seeds over the whole joint range
  cylrun_global_seeds: 8
