# Paper 002 (Zhurong): multi-output regression of longitudinal and lateral slip, BP vs GA-BP,
# 10 repeated random hold-outs of 66.7/33.3, and path-level validation on the five published sols.
name: rover_multi_output
description: >
  Six-wheel rover slip_x / slip_y from pitch, roll, mean motor current and mean wheel angular
  velocity (20 Hz pose, 1 Hz motor telemetry interpolated onto the 0.05 s grid, fluctuating
  stretches dropped). BP and GA-BP networks (one sigmoid hidden layer, linear outputs) and a random
  forest, compared with the corrected paired t-test over the repetitions; then path-level validation:
  the published Zhurong planning tables checked and recomputed, and simulated re-drives of those
  sols with slip-corrected predicted paths.
seed: 0
data:
  source: simulated_rover
  drives: 12
  distance_range: [1.5, 4.0]
  curvature_range: [-0.1, 0.1]
  align: linear
  max_relative_change: 0.15
splits:
  protocol: repeated_holdout
  test_size: 0.333
  n_repeats: 10
  group: run                   # whole drives held out in each repetition (rows of one drive are autocorrelated)
  stratify: false
stages:
  eda: {}
  multi_output_regression:
    models:
      - {name: bp, label: BP, params: {hidden: 10}}
      - {name: ga_bp, label: GA-BP, params: {hidden: 10, population: 40, generations: 40, eta: [1.0, 1.0]}}
      - {name: random_forest_regressor, label: random forest}
  path_validation: {}
report:
  title: "Six-wheel rover multi-output slip (paper 002 procedure, simulated ground tests)"
