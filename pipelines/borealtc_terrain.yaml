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
name: borealtc_terrain
description: >
  Five-terrain classification (asphalt, flooring, ice, sandy loam, snow) from IMU and wheel
  current/speed windows of the BorealTC Husky logs. Published protocol reproduced as the shared
  folds (block_kfold); leave-runs-out reported beside it.
seed: 21                       # the authors' RANDOM_STATE: block_kfold uses StratifiedKFold(random_state=21)
data:
  source: raw_runs
  path: ${WORKBENCH_BOREALTC_DIR:-../../shared/data/borealtc}   # relative to this file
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
  published: ../data/borealtc/published.csv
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
    group: run
    inner_splits: 3            # lighter inner protocol (the report says so): 3 grouped inner folds (the
    max_trials: 5              # study's own: 5 x 1), 5 Optuna trials (the study's: 20) and SFFS up to
    wrapper_max_features: 6    # 6 features (the study's: 12) inside each outer fold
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
report:
  title: "BorealTC terrain classification: published protocol vs leave-runs-out (real data)"
