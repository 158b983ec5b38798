"""protocol_comparison: pooled OOF accuracy under the shared (block) folds and grouped-by-run folds."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.config import SplitConfig
from workbench.data.dataset import Dataset
from workbench.data.splits import make_splits
from workbench.engine.context import RunContext
from workbench.engine.executor import JoblibExecutor
from workbench.engine.fingerprint import hash_frame
from workbench.errors import ConfigError
from workbench.evaluation import ModelSpec
from workbench.report.model import ReportContext, Table
from workbench.report.sections.protocol_comparison import comparison_frame, info
from workbench.stages.protocol_comparison import (
    STAGE,
    ComparedModel,
    ProtocolComparisonParams,
    honest_splits,
    pooled_accuracy,
    select_features,
)
from workbench.study import parse_study


def _leaky_dataset(seed: int = 0) -> Dataset:
    """Windows whose 'run_id' feature identifies the run: perfect when runs are seen, chance when not.

    3 classes x 4 runs x 4 blocks x 5 windows. ``sig_mean`` carries a weak class signal; ``fp_std``
    is a per-run fingerprint unrelated to the class, which a 1-NN memorises.
    """
    rng = np.random.default_rng(seed)
    rows = []
    block = 0
    for k, c in enumerate("ABC"):
        for r in range(4):
            fp = rng.uniform(0, 100)
            for _ in range(4):
                for _ in range(5):
                    rows.append({"sig_mean": k + rng.normal(0, 3.0), "fp_std": fp + rng.normal(0, 0.01),
                                 "label": c, "run": f"{c}/{r}", "block": block})
                block += 1
    frame = pd.DataFrame(rows)
    frame["label"] = pd.Categorical(frame["label"], categories=list("ABC"))
    frame["t"] = np.arange(len(frame)) * 0.1
    extra = {"published": pd.DataFrame({"model": ["SVM"], "accuracy_pct": [78.04], "source": ["paper"]})}
    return Dataset(frame=frame, features=("sig_mean", "fp_std"), target="label", task="classification",
                   fingerprint=hash_frame(frame), source="toy windows", classes=("A", "B", "C"), group="run",
                   time="t", extra=extra)


def _context(ds: Dataset, tmp_path) -> RunContext:
    split_cfg = SplitConfig(protocol="block_kfold", n_splits=4, n_repeats=1, group="block")
    config = parse_study({"name": "toy", "seed": 3, "data": {"source": "table", "path": "x.csv", "target": "label"},
                          "splits": split_cfg.model_dump()}, "toy.yaml", {})
    splits = make_splits(split_cfg, ds.y, seed=3, groups=ds.frame["block"].to_numpy())
    return RunContext(config=config, dataset=ds, splits=splits, seed=3, executor=JoblibExecutor(1), workdir=tmp_path)


KNN1 = ComparedModel(label="1-NN fingerprint", model=ModelSpec(name="knn", params={"n_neighbors": 1}),
                     features=("fp_std",), published="SVM")
NB = ComparedModel(label="NB signal", model=ModelSpec(name="naive_bayes"), stats=("mean",))


def test_leak_shows_as_a_gap(tmp_path):
    ds = _leaky_dataset()
    ctx = _context(ds, tmp_path)
    res = STAGE(ctx, ProtocolComparisonParams(models=(KNN1, NB), n_splits=4))
    t = res.table.set_index("model")
    # memorising runs: perfect when the run's other blocks are in training, near chance when not
    assert t.loc["1-NN fingerprint", "shared_pct"] == pytest.approx(100.0)
    assert t.loc["1-NN fingerprint", "honest_pct"] < 60.0
    assert t.loc["1-NN fingerprint", "gap_points"] == pytest.approx(
        t.loc["1-NN fingerprint", "shared_pct"] - t.loc["1-NN fingerprint", "honest_pct"])
    assert t.loc["1-NN fingerprint", "published_pct"] == pytest.approx(78.04)
    assert np.isnan(t.loc["NB signal", "published_pct"])
    assert res.features["NB signal"] == ("sig_mean",)
    assert res.shared_protocol == "block_kfold" and res.honest_protocol == "group_kfold"
    assert res.n_groups == 12 and res.honest_folds == 4
    # every row tested once; pooled accuracy equals an independent recount of the OOF predictions
    fs = res.scores["NB signal"]["honest"]
    assert fs.n_test.sum() == ds.n_rows
    codes = pd.Categorical(ds.y, categories=list("ABC")).codes
    assert (fs.oof[0] >= 0).all()
    assert t.loc["NB signal", "honest_pct"] == pytest.approx(100.0 * np.mean(fs.oof[0] == codes))
    assert pooled_accuracy(fs, codes) == pytest.approx(np.mean(fs.oof[0] == codes))
    # per-class recall of the perfect model is 100 everywhere under the shared folds
    pc = res.per_class
    assert (pc[(pc["model"] == "1-NN fingerprint") & (pc["protocol"] == "shared")]["recall_pct"] == 100.0).all()


def test_honest_folds_never_share_a_run(tmp_path):
    from workbench.stages.protocol_comparison import honest_splits

    ds = _leaky_dataset()
    ctx = _context(ds, tmp_path)
    s = honest_splits(ctx, ProtocolComparisonParams(models=(NB,), n_splits=4))
    runs = ds.frame["run"].to_numpy()
    for fo in s.folds:
        assert np.intersect1d(runs[fo.train], runs[fo.test]).size == 0


def test_decision_model_is_added(tmp_path):
    from types import SimpleNamespace

    ds = _leaky_dataset()
    ctx = _context(ds, tmp_path)
    decision = SimpleNamespace(spec=ModelSpec(name="j48"), features=("sig_mean",), chosen="j48")
    res = STAGE(ctx, ProtocolComparisonParams(models=(NB,), n_splits=4), decision=decision)
    assert list(res.table["model"]) == ["NB signal", "decision: j48"]
    assert res.features["decision: j48"] == ("sig_mean",)


def test_feature_selectors_and_errors():
    avail = ("wx_mean", "wx_std", "wx_band_0_2", "curL_kurtosis")
    assert select_features(ComparedModel(label="m", model="svm", stats=("mean", "kurtosis")), avail) == (
        "wx_mean", "curL_kurtosis")
    assert select_features(ComparedModel(label="m", model="svm"), avail) == avail
    with pytest.raises(ConfigError, match="did you mean 'wx_mean'"):
        select_features(ComparedModel(label="m", model="svm", features=("wx_maen",)), avail)
    with pytest.raises(ValueError, match="not both"):
        ComparedModel(label="m", model="svm", features=("wx_mean",), stats=("mean",))
    with pytest.raises(ValueError, match="share the label"):
        ProtocolComparisonParams(models=(NB, NB))
    defaults = ProtocolComparisonParams()
    replica = defaults.models[0]
    assert replica.stats == ("mean", "std", "skew", "kurtosis") and replica.published == "SVM"
    assert replica.model.params == {"kernel": "poly", "degree": 4, "gamma": "auto", "C": 100.0}


def test_section_tables_equal_the_result(tmp_path):
    ds = _leaky_dataset()
    ctx = _context(ds, tmp_path)
    res = STAGE(ctx, ProtocolComparisonParams(models=(KNN1, NB), n_splits=4))
    rc = ReportContext(config=ctx.config, dataset=ds, splits=ctx.splits, manifest={}, results={})
    section = info(res, rc)
    assert section.id == "protocol_comparison"
    main = next(b for b in section.blocks if isinstance(b, Table) and b.title == "Accuracy under both protocols")
    np.testing.assert_allclose(main.frame["block_kfold pooled %"], res.table["shared_pct"])
    np.testing.assert_allclose(main.frame["group_kfold pooled %"], res.table["honest_pct"])
    np.testing.assert_allclose(main.frame["gap (points)"], res.table["gap_points"])
    assert comparison_frame(res)["published %"].iloc[0] == pytest.approx(78.04)
    assert "1-NN fingerprint" in section.summary


def _write_fixture_tree(root, rng):
    """3 terrains x 5 runs of 12 s: IMU 100 Hz (terrain-specific vibration), wheel stream 6.5 Hz."""
    for k, terrain in enumerate(("GRAVEL", "ICE", "SAND")):
        for r in range(5):
            t = np.arange(0, 12.0, 0.01)
            imu = {"time": t}
            for j, c in enumerate(("wx", "wy", "wz", "ax", "ay", "az")):
                imu[c] = (0.5 + k) * np.sin(2 * np.pi * (3 + 4 * k + j) * t + rng.uniform(0, 6)) + rng.normal(0, 1, len(t))
            tp = np.arange(0, 12.2, 1 / 6.5)
            pro = {"time": tp, "velL": 0.2 + 0.01 * rng.normal(size=len(tp)), "velR": 0.2 + 0.01 * rng.normal(size=len(tp)),
                   "curL": 2.0 + k + rng.normal(0, 1, len(tp)), "curR": 2.0 + k + rng.normal(0, 1, len(tp))}
            (root / terrain).mkdir(parents=True, exist_ok=True)
            pd.DataFrame(imu).to_csv(root / terrain / f"imu_{r:02d}.csv", index=False)
            pd.DataFrame(pro).to_csv(root / terrain / f"pro_{r:02d}.csv", index=False)
    (root / "MIXED").mkdir()
    pd.DataFrame({"time": [0.0, 0.2], "velL": [0, 0], "velR": [0, 0], "curL": [0, 0], "curR": [0, 0]}).to_csv(
        root / "MIXED" / "pro_00.csv", index=False)


def test_pipeline_file_end_to_end_on_a_reduced_configuration(tmp_path):
    """pipelines/borealtc_terrain.yaml, its data section pointed at a small fixture tree, fewer stages."""
    from pathlib import Path

    import yaml

    from workbench.stages import REGISTRY
    from workbench.study import run_study

    root = tmp_path / "logs"
    _write_fixture_tree(root, np.random.default_rng(0))
    study = Path(__file__).resolve().parents[2] / "pipelines" / "borealtc_terrain.yaml"
    raw = yaml.safe_load(study.read_text())
    raw["data"]["path"] = str(root)
    raw["data"]["published"] = str(study.parent.parent / "data" / "borealtc" / "published.csv")
    raw["stages"] = {
        "baselines": {"models": ["zero_r", "naive_bayes"]},
        "protocol_comparison": {"n_splits": 3, "models": [
            {"label": "replica", "model": "svm_rbf",
             "stats": ["mean", "std", "skew", "kurtosis"], "published": "SVM"},
            {"label": "nb all", "model": "naive_bayes"}]},
    }
    raw["splits"]["n_splits"] = 3
    config = parse_study(raw, str(study), REGISTRY)
    outcome = run_study(config, workdir=tmp_path / "wb")
    ds = outcome.context.dataset
    assert ds.classes == ("GRAVEL", "ICE", "SAND")
    assert any("MIXED/00: missing stream 'imu'" in n for n in ds.notes)
    assert outcome.context.splits.protocol == "block_kfold"
    blocks = ds.frame["block"].to_numpy()
    for fo in outcome.context.splits.folds:
        assert np.intersect1d(blocks[fo.train], blocks[fo.test]).size == 0
    res = outcome.results["protocol_comparison"]
    assert list(res.table["model"]) == ["replica", "nb all"]
    assert res.table["published_pct"].iloc[0] == pytest.approx(78.04)
    assert (res.table["shared_pct"] > 60).all()


def test_batched_protocols_equal_one_cross_validate_per_model(tmp_path):
    """All models of a protocol go to the executor in one map: each model's scores equal its own call."""
    from workbench.evaluation import cross_validate

    ds = _leaky_dataset()
    ctx = _context(ds, tmp_path)
    res = STAGE(ctx, ProtocolComparisonParams(models=(KNN1, NB), n_splits=4))
    honest = honest_splits(ctx, ProtocolComparisonParams(models=(KNN1, NB), n_splits=4))
    for m in (KNN1, NB):
        for which, splits in (("shared", ctx.splits), ("honest", honest)):
            direct = cross_validate(m.model, ds, splits, seed=ctx.seed, features=res.features[m.label])
            np.testing.assert_array_equal(res.scores[m.label][which].oof, direct.oof)
            for metric, v in direct.metrics.items():
                np.testing.assert_array_equal(res.scores[m.label][which].metrics[metric], v)
