# Large-data mode (issue #11): the single-wheel study on a ~100x larger simulated dataset
# (100 runs x 10x longer: ~1.1 M rows after cleaning at 100 Hz; the overview table gives the count). Opt-in: it lives in pipelines/large/, so
# `make report` (pipelines/*.yaml) does not run it. Run it with
#   .venv/bin/python -m workbench run pipelines/large/single_wheel_large.yaml --report
#
# What is reduced here, and why (every reduction is declared in this file and shown in the report):
# - splits: 5 x 1 CV instead of 10 x 10. One repetition of 5 folds on the CV pool (60 % of the rows, ~640 k); with this
#   many rows the fold-to-fold spread is small, and 100 fits per model would not fit a 2-core budget.
# - svm, mlp, random_forest fit on a seeded random subsample of each training fold
#   (ModelSpec.max_train_rows; the model label says "fit on <= N rows"). Linear SMO is ~O(n^2),
#   the MLP's epochs and a 100-tree forest's memory grow with n; test folds are never subsampled.
#   J48, ZeroR and OneR use every training row.
# - filter_selection computes its statistics on a seeded 200 k-row subsample of the pool
#   (OneR's 10-fold CV and the k-NN mutual information are super-linear); n_rows is reported.
# - EDA's distribution fits subsample (max_fit_rows, as in the default study).
# - tuning: the Optuna search runs 15 trials (the default study: 100); the J48 leaf sweep covers
#   1, 2, 5, 10, 20, 50 (6 values: at ~510 k training rows per fold, leaves of 1-10 rows differ little).
name: single_wheel_large
description: >
  Large-data mode of the single-wheel study: the same procedure on 100x the default data (100 simulated runs of 10x the length), with
  5 x 1 CV and stage-level subsampling for the super-linear learners (declared in the study file).
seed: 0
data:
  source: simulated_single_wheel
  runs: 100
  scale: 10.0
  features: {variance_window: 30, features: [torque_abs, var_accel_x, var_gyro_y, var_accel_z]}
  labels: {edges: [30, 60], names: [low, moderate, high]}
splits:
  protocol: dev_cv_test
  fractions: [0.2, 0.6, 0.2]
  n_splits: 5
  n_repeats: 1
executor: {backend: joblib, n_jobs: -1}
stages:
  eda: {max_fit_rows: 20000, max_points_per_run: 500, max_runs: 20}
  baselines:
    models:
      - zero_r
      - one_r
      - {name: mlp, max_train_rows: 50000}
      - j48
      - {name: random_forest, max_train_rows: 50000}
      - {name: svm, max_train_rows: 20000}
  filter_selection: {threshold: 0.2, max_rows: 200000}
  wrapper_selection: {model: j48}
  tuning:
    sweep: {model: j48, parameter: min_samples_leaf, values: [1, 2, 5, 10, 20, 50]}
    search:
      j48: {model: j48, n_trials: 15}
    inner_folds: 3
  significance: {metric: accuracy}
  decision: {}
  error_analysis: {}
report:
  title: "Single-wheel slip at scale: 100x the default data (large-data mode, 5 x 1 CV, subsampled SVM/MLP/RF)"
