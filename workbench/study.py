"""One study: open (config -> dataset -> splits), run (the staged run -> manifest), reopen.

:class:`Study` is the one place a study file becomes a running study: it reads the config
against the built-in stage registry, loads the dataset (cached in the result store), makes the
shared folds once (:func:`workbench.data.splits.study_splits`) and hands all three to the
domain-free engine (:func:`workbench.engine.runner.run_stages`). The run stores the dataset
and the folds it used and records their keys in the manifest, so :meth:`Study.reopen` (report,
export) gets them back from the store with the stage results — it never reloads the data
source nor remakes the folds.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from workbench import config as config_schema
from workbench.config import StudyConfig
from workbench.data.dataset import Dataset
from workbench.data.sources import load_dataset
from workbench.data.splits import Splits, study_splits
from workbench.engine.fingerprint import code_fingerprint, hash_json, library_versions
from workbench.engine.progress import Progress
from workbench.engine.runner import RunOutcome, default_workdir, load_latest_manifest, plan_stages, run_stages
from workbench.engine.stage import StageSpec
from workbench.engine.store import ResultStore
from workbench.errors import UserError
from workbench.stages import REGISTRY


def parse_study(raw: Any, source: str, registry: Mapping[str, StageSpec] | None = None) -> StudyConfig:
    """:func:`workbench.config.parse_study` with the built-in stages by default."""
    return config_schema.parse_study(raw, source, REGISTRY if registry is None else registry)


def load_study(path: str | Path, registry: Mapping[str, StageSpec] | None = None) -> StudyConfig:
    """Read and validate a study file (the built-in stages unless ``registry`` is given)."""
    return config_schema.load_study(path, REGISTRY if registry is None else registry)


def _rerun(config: StudyConfig) -> str:
    return f"run `workbench run {config.source_path or f'pipelines/{config.name}.yaml'}`"


@dataclass
class Study:
    """A study: its config, the stage registry, the work dir; dataset and folds made on demand, once.

    Parameters
    ----------
    config
        The validated study configuration.
    registry
        Stage name -> stage spec (default: the built-in stages).
    workdir
        Cache and manifest root (default ``$WORKBENCH_HOME`` or ``./.workbench``).
    """

    config: StudyConfig
    registry: Mapping[str, StageSpec] = field(default_factory=lambda: REGISTRY)
    workdir: Path = field(default_factory=default_workdir)
    _dataset: Dataset | None = field(default=None, repr=False)
    _splits: Splits | None = field(default=None, repr=False)

    @classmethod
    def open(cls, path: str | Path, *, registry: Mapping[str, StageSpec] | None = None,
             workdir: str | Path | None = None) -> Study:
        """Read and validate ``path``; nothing is loaded until the dataset is needed."""
        reg = REGISTRY if registry is None else registry
        return cls(load_study(path, reg), reg, Path(workdir) if workdir is not None else default_workdir())

    @property
    def store(self) -> ResultStore:
        return ResultStore(self.workdir / "cache")

    def with_dataset(self, dataset: Dataset | None) -> Study:
        """The same study on a ready dataset (tests hand one in instead of loading the source)."""
        return replace(self, _dataset=dataset, _splits=None)

    @property
    def dataset(self) -> Dataset:
        """The study's dataset (loaded once, from the result store when cached)."""
        if self._dataset is None:
            self._dataset = load_dataset(self.config, store=self.store)
        return self._dataset

    @property
    def splits(self) -> Splits:
        """The study's shared folds (made once from the split config and the seed).

        Read back from the store when a run already made them from the same dataset, split
        config, seed, split code and library versions (:meth:`_splits_made_key`); else made.
        """
        if self._splits is None:
            made = self._stored_splits()
            self._splits = made if made is not None else study_splits(self.config.splits, self.dataset,
                                                                      seed=self.config.seed)
        return self._splits

    def _splits_made_key(self) -> str:
        """Store key of the pointer to the folds made from this study's dataset, split config and seed."""
        versions = {k: v for k, v in library_versions().items() if k != "workbench_source"}
        return hash_json({"made": "splits", "data": self.dataset.fingerprint, "splits": self.config.splits,
                          "seed": self.config.seed, "code": code_fingerprint("workbench.data.splits"),
                          "libraries": versions})

    def _stored_splits(self) -> Splits | None:
        """The folds a run stored for this dataset and split config (see :meth:`_describe`), or None."""
        store = self.store
        try:
            split_key = store.get(self._splits_made_key())
            splits = store.get(split_key)
        except (KeyError, TypeError):
            return None
        return splits if isinstance(splits, Splits) else None

    def run(self, *, only: list[str] | None = None, force: bool = False,
            progress: Progress | None = None) -> RunOutcome:
        """Run the study's stages (cached) and write the manifest; see :func:`run_stages`."""
        progress = progress or Progress()
        plan_stages(self.config, self.registry, only)  # a bad graph or --stages fails before any data is read
        if self._dataset is None:
            with progress.task("load data", total=None):
                self.dataset  # noqa: B018 - load under its progress task
        dataset, splits = self.dataset, self.splits
        return run_stages(self.config, self.registry, dataset, splits, only=only, force=force,
                          workdir=self.workdir, progress=progress, describe=self._describe(dataset, splits))

    def _describe(self, dataset: Dataset, splits: Splits) -> dict[str, Any]:
        """The manifest's data and split entries; the dataset and folds are stored for :meth:`reopen`."""
        store = self.store
        data_key = hash_json({"reopen": "dataset", "data": dataset.fingerprint})
        split_key = hash_json({"reopen": "splits", "data": dataset.fingerprint, "splits": splits.fingerprint})
        if not store.has(data_key):
            # without the raw windows: a report or an export reads the table, never the signals
            store.put(data_key, replace(dataset, windows=None), {"stage": "dataset", "study": self.config.name})
        if not store.has(split_key):
            store.put(split_key, splits, {"stage": "splits", "study": self.config.name})
        made_key = self._splits_made_key()
        if not store.has(made_key):  # the next run reads these folds back instead of making them again
            store.put(made_key, split_key, {"stage": "splits-made", "study": self.config.name})
        return {
            "data": {
                "fingerprint": dataset.fingerprint,
                "source": dataset.source,
                "simulated": dataset.simulated,
                "rows": dataset.n_rows,
                "features": list(dataset.features),
                "classes": list(dataset.classes) if dataset.classes else None,
                "notes": list(dataset.notes),
                "key": data_key,
            },
            "splits": {"protocol": splits.protocol, "folds": len(splits.folds), "fingerprint": splits.fingerprint,
                       "key": split_key},
        }

    def reopen(self) -> ReopenedStudy:
        """The latest run of this study: manifest, stage results, dataset and folds, all from the store.

        Raises
        ------
        UserError
            No run yet, a cached entry is missing (cache cleared), or the run predates stored
            datasets and folds: the message says to run the study (again).
        """
        config, workdir = self.config, self.workdir
        manifest = load_latest_manifest(workdir, config.name)
        if not manifest or not isinstance(manifest.get("stages"), list):
            raise UserError(f"no cached run of study '{config.name}' under {workdir}: {_rerun(config)} first")
        store = self.store
        results: dict[str, Any] = {}
        for rec in manifest["stages"]:
            try:
                results[rec["name"]] = store.get(rec["key"])
            except (KeyError, TypeError):
                raise UserError(
                    f"the cached result of stage '{rec.get('name')}' of study '{config.name}' is missing "
                    f"(was the cache cleared?): {_rerun(config)} again"
                ) from None
        try:
            dataset = store.get((manifest.get("data") or {})["key"])
            splits = store.get((manifest.get("splits") or {})["key"])
        except (KeyError, TypeError):
            raise UserError(
                f"the cached data or folds of study '{config.name}' are missing (cache cleared, or a run by an "
                f"older workbench): {_rerun(config)} again"
            ) from None
        return ReopenedStudy(config=config, manifest=manifest, results=results, dataset=dataset, splits=splits,
                             workdir=workdir)


@dataclass(frozen=True)
class ReopenedStudy:
    """A finished run read back: what a report renders and an export writes, without refitting."""

    config: StudyConfig
    manifest: dict[str, Any]
    results: dict[str, Any]
    dataset: Dataset
    splits: Splits
    workdir: Path

    @property
    def manifest_path(self) -> Path:
        return self.workdir / "runs" / self.config.name / "latest.json"

    @classmethod
    def from_outcome(cls, config: StudyConfig, outcome: RunOutcome, workdir: str | Path | None = None) -> ReopenedStudy:
        """The run just finished, as :meth:`Study.reopen` would read it back, without reading the store again.

        The results are the run's own (each loaded from, or just written to, the store under the
        manifest's keys); the dataset is the run's without its raw windows (what the run stored
        for a report, see :meth:`Study._describe`), the folds the ones the run used. ``run-all``
        renders and exports from it instead of unpickling every result a second and third time.
        """
        ctx = outcome.context
        if ctx is None:
            raise ValueError("the run outcome carries no context (dataset and folds)")
        return cls(config=config, manifest=outcome.manifest, results=dict(outcome.results),
                   dataset=replace(ctx.dataset, windows=None), splits=ctx.splits,
                   workdir=Path(workdir) if workdir is not None else default_workdir())


def run_study(
    config: StudyConfig,
    *,
    registry: Mapping[str, StageSpec] | None = None,
    only: list[str] | None = None,
    force: bool = False,
    workdir: str | Path | None = None,
    progress: Progress | None = None,
    dataset: Dataset | None = None,
) -> RunOutcome:
    """Open ``config`` as a :class:`Study` (on ``dataset`` when given, e.g. in tests) and run it."""
    study = Study(config, REGISTRY if registry is None else registry,
                  Path(workdir) if workdir is not None else default_workdir())
    return study.with_dataset(dataset).run(only=only, force=force, progress=progress)
