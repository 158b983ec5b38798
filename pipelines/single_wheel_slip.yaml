# Paper 001's model-selection procedure on the built-in simulated single-wheel testbed.
name: single_wheel_slip
description: >
  Model selection for slip classes (low < 30 %, moderate 30-60 %, high >= 60 %) from absolute
  torque and sliding variances of IMU accel-x, pitch rate and accel-z (paper 000 eqs. 23-26),
  following paper 001: EDA, ZeroR/OneR and default-model baselines, filter and wrapper feature
  selection, minimum-leaf tuning of the entropy tree (J48 stand-in) and an Optuna search, paired significance tests, a decision
  with a final test-set evaluation, and error analysis with a 4-class embedding variant.
seed: 0
data:
  source: simulated_single_wheel
  runs: 10
  features: {variance_window: 30, features: [torque_abs, var_accel_x, var_gyro_y, var_accel_z]}
  labels: {edges: [30, 60], names: [low, moderate, high]}
splits:
  protocol: dev_cv_test        # paper 001: 20 % dev, 60 % CV, 20 % untouched test ...
  fractions: [0.2, 0.6, 0.2]
  group: run                   # ... of whole runs (2 dev, 6 CV, 2 test): no test row has a 100 Hz neighbour in
                               # training; the nested_estimate section shows paper 001's row-level split beside it
  n_splits: 3                  # grouped CV folds over the 6 CV runs (train on 4 runs, test on 2) ...
  n_repeats: 10                # ... repeated 10 times with another run assignment for the paired tests
executor: {backend: joblib, n_jobs: -1}
stages:
  calibration: {}             # simulated vs papers 000/001, computed by this run
  eda: {}
  baselines:
    models: [zero_r, one_r, mlp, j48, random_forest, svm]
  filter_selection: {threshold: 0.2}
  wrapper_selection: {model: j48}
  tuning:
    sweep: {model: j48, parameter: min_samples_leaf, values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
    search:
      j48: {model: j48, n_trials: 100}
    inner_folds: 3
  significance: {metric: accuracy}
  decision: {}
  error_analysis: {}
  nested_estimate:             # the honest headline: the whole chain re-run in 5 grouped outer folds
    inner_splits: 3            # lighter inner protocol (the report says so): 3 x 1 grouped inner folds
    inner_repeats: 1           # (the study's own: 3 x 10) and Optuna capped at 10 trials (the study's: 100);
    max_trials: 10             # every choosing step still runs inside every outer fold
report:
  title: "Single-wheel slip: model selection (paper 001 procedure, simulated data)"
