# Paper 000 (Gonzalez et al.): GPR / SVR / KRR slip regression discretised into low < 30 <= moderate < 60 <= high,
# compared with an SVM classifier; the paper's 70/30 hold-out beside the honest leave-runs-out (whole runs held out).
# Any table with a continuous target works: data: {source: table, path: ..., target: slip, task: regression}.
name: regression_vs_classification
description: Regressors vs classifiers on the same slip classes (paper 000), on simulated single-wheel data.
seed: 0
data:
  source: simulated_single_wheel
splits:
  protocol: holdout
  test_size: 0.3
  n_splits: 5
  n_repeats: 2
stages:
  regression_vs_classification:
    regressors:
      - {kind: gpr, label: GPR}
      - {kind: svr, label: SVR, grid: {C: [10.0, 100.0], epsilon: [1.0, 5.0], gamma: [0.5, 2.0]}}
      - {kind: krr, label: KRR, grid: {alpha: [0.01, 0.1], gamma: [0.5, 2.0]}}
    classifiers:
      - {name: svm_rbf, label: SVC}
    kernel: {base: squared_exponential, ard: true, white_noise: true}
    # GPR path by estimated cost (workbench/estimators/gpr_cost.py): exact when all GPR fits are
    # estimated within gpr_exact_budget CPU seconds, else the fast path: a start on 600 random rows
    # (no restarts: the refinement on all rows moves it), then the block composite likelihood of all
    # rows in k-d tree blocks of <= 600 rows, then the exact posterior (bench_gpr.py measures it vs
    # exact GPR). Here exact GPR would take hours; the report says which path and why.
    gpr_path: auto
    gpr_exact_budget: 120
    gpr_subsample: 600
    gpr_restarts: 0
    gpr_hyperparameters: local_blocks
    gpr_block_size: 600
    # The paper's hold-out (random rows, leaky on 100 Hz data) and leave-runs-out (the honest figure); the gap
    # between them is the flattery. repeated_cv (the splits' 5 x 2 folds of the hold-out pool: a second leaky
    # figure: 10 more fits of every model on ~7,000 rows each) is available: add it to this list.
    protocols: [holdout, leave_runs_out]
    runs_splits: 5
    ablation: true
    torque_features: [torque_abs]
    ablation_max_train: 3000
    # max_train_rows (off here): a seeded cap on every fit's training rows, the same for every model.
    # Measured on the hold-out fold (8,803 training rows, 2 workers, machine load ~18): a cap of 4,000
    # cuts the fold's wall time 2.8x (650 -> 231 s) but costs the regressors 0.8-1.2 accuracy points
    # (GPR 80.0 -> 79.2 %, SVR 80.7 -> 79.5 %, KRR 81.0 -> 79.9 %; SVC -0.2), outside a 0.5-point
    # tolerance, so the paper's full training set is kept.
    max_train_rows: null
