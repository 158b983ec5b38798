# BorealTC with the Rocket-family raw-window candidates (issue #20). Not one of the default studies
# that `make report` runs: MiniRocket on 17.5 k windows x 10 channels x 170 samples in every fold of
# baselines, protocol comparison and the nested estimate did not finish within the time budget of
# the default report on this 2-core machine. Run it with
#   .venv/bin/workbench run pipelines/large/borealtc_rocket.yaml --report
# Cost of one Rocket fit on a fold (~14 k training + ~3.5 k test windows), CPU seconds measured on
# this machine: MiniRocket transform ~2.1 s per 1000 windows (2,016 features; 2.5 s at 10,000), the
# ridge head's leave-one-out choice of penalty 47.9 s with sklearn's RidgeClassifierCV (SVD of the
# 14 k x 2,016 design), 9.6 s with the Gram-matrix RidgeLOOClassifier now used (same choice). The study
# makes ~20 Rocket fits before the nested estimate and ~50 more inside it.
# Measured (session 7, seed 21; protocol_comparison of this file's data and folds, run with
#   workbench run <copy with protocol_comparison.models set> --stages protocol_comparison;
# pooled out-of-fold accuracy, published protocol / leave-runs-out, 5 folds each):
#   gradient boosting on the window features        94.84 % / 84.36 %
#   window features + MiniRocket (2,016 features)   94.12 % / 82.84 %
#   MultiRocket on the raw window (840 kernels)     93.09 % / 83.90 %  (~145-190 s per fit)
#   MiniRocket on the raw window (2,016 features)   93.75 % (fold mean, baselines)
# Issue #20's targets (>= 96 % pooled, >= 88 % leave-runs-out) are not reached by any of them.
# Terrain classification on real proprioceptive logs: BorealTC (Husky A200, boreal-forest terrains;
# LaRocque et al., "Proprioception Is All You Need", IROS 2024; dataset CC0 1.0).
#
# Raw multi-rate runs (IMU 100 Hz, wheel currents/speeds 6.5 Hz) -> 1.7 s windows inside 5 s blocks
# -> per-channel window features -> the staged model selection, with the published protocol
# (5 s blocks in 5 stratified folds, seed 21, pooled out-of-fold accuracy) as the shared splits,
# and protocol_comparison putting the honest leave-runs-out accuracy beside it.
#
# The data are read in place, never copied into the repository. Point the study at another copy
# with the environment variable WORKBENCH_BOREALTC_DIR (it wins over the default path below).
# Run:  .venv/bin/python -m workbench run pipelines/borealtc_terrain.yaml
name: borealtc_terrain_rocket
description: >
  Five-terrain classification (asphalt, flooring, ice, sandy loam, snow) from IMU and wheel
  current/speed windows of the BorealTC Husky logs. Published protocol reproduced as the shared
  folds (block_kfold); leave-runs-out reported beside it.
seed: 21                       # the authors' RANDOM_STATE: block_kfold uses StratifiedKFold(random_state=21)
data:
  source: raw_runs
  path: ${WORKBENCH_BOREALTC_DIR:-../../../shared/data/borealtc}   # relative to this file
  label_from: folder           # ASPHALT/, FLOORING/, ...; MIXED/ has no IMU file and is reported as skipped
  streams:
    imu: {pattern: "imu_{run}.csv", columns: [wx, wy, wz, ax, ay, az], time: time}
    pro: {pattern: "pro_{run}.csv", columns: [velL, velR, curL, curR], time: time}
  align:
    reference: imu             # the 100 Hz IMU grid
    method: linear
    per_stream: {pro: nearest} # hold each 6.5 Hz sample (the authors take pro samples as they are)
  windows:
    length_s: 1.7
    stride_s: 0.1
    per_class_stride: true     # the authors' homogeneous augmentation: similar window counts per class
    block_s: 5.0
  features: [mean, std, skew, kurtosis, rms, min, max, welch_bands, spectral_centroid]
  spectral_streams: [imu]
  bands: [[0, 2], [2, 5], [5, 10], [10, 20], [20, 50]]
  published: ../../data/borealtc/published.csv
splits:
  protocol: block_kfold        # published protocol: stratified 5-fold over 5 s blocks
  group: block
  n_splits: 5
  n_repeats: 1
executor: {backend: joblib, n_jobs: -1}
stages:
  eda: {rows: all, max_fit_rows: 5000}
  baselines:
    models:
      - zero_r
      - one_r
      - naive_bayes
      - j48
      - gradient_boosting
      # Raw-window models (workbench/estimators/rocket.py): MiniRocket on the 10 x 170 window, and
      # the window features concatenated with MiniRocket features; ridge head. 2,016 features
      # (24 x 84) rather than the paper's 10,000 keep the ridge's SVD and the study's cold time small.
      - {name: minirocket, label: "MiniRocket (raw window, 2016)", params: {rocket__n_kernels: 2016}}
      - {name: minirocket_features, label: "window features + MiniRocket (2016)", params: {rocket__n_kernels: 2016}}
  filter_selection: {threshold: 0.2}
  wrapper_selection:
    model: naive_bayes         # cheap subset scorer: SFFS over ~100 window features
    sffs_max_features: 12
  tuning:
    sweep: {model: j48, parameter: min_samples_leaf, values: [1, 2, 5, 10, 20, 50]}
    search:
      j48: {model: j48, n_trials: 20}
    inner_folds: 3
  significance: {metric: accuracy}
  decision: {}
  error_analysis: {}
  nested_estimate:             # the honest headline: the whole chain re-run in 5 outer folds of whole runs
    group: run                 # (inner: 5 grouped folds, as the study's own 5 x 1)
    max_trials: 10             # lighter inner protocol (the report says so): 10 Optuna trials and
    wrapper_max_features: 6    # SFFS up to 6 features inside each outer fold
  protocol_comparison:          # the same models under the published folds and grouped-by-run folds
    honest: group_kfold
    group: run
    n_splits: 5
    models:
      - label: "SVM replica (poly-4, C=100, moments)"   # the authors' model_svm.py settings, fixed a priori
        model: {name: svm_rbf, params: {kernel: poly, degree: 4, gamma: auto, C: 100.0}}
        stats: [mean, std, skew, kurtosis]
        published: SVM
      - label: "SVM rbf (C=1, moments)"                 # scikit-learn's default RBF SVC on the same features
        model: svm_rbf
        stats: [mean, std, skew, kurtosis]
      - label: "gradient boosting (all window features)"
        model: gradient_boosting
      - label: "window features + MiniRocket (2016)"
        model: {name: minirocket_features, label: "window features + MiniRocket (2016)", params: {rocket__n_kernels: 2016}}
report:
  title: "BorealTC terrain classification: published protocol vs leave-runs-out (real data)"
