"""ARFF tables for the live-Weka parity tests of the Weka-faithful estimators (c45, weka_mlp)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_arff(path: Path, X: np.ndarray, y: np.ndarray, classes: tuple[str, ...], relation: str = "t") -> Path:
    """Numeric attributes ``x0..`` and a nominal class in ``classes`` order; floats written exactly (repr)."""
    header = [f"@relation {relation}"] + [f"@attribute x{j} numeric" for j in range(X.shape[1])]
    header += ["@attribute class {" + ",".join(classes) + "}", "@data"]
    rows = [",".join(repr(float(v)) for v in row) + f",{label}" for row, label in zip(X, y, strict=True)]
    path.write_text("\n".join(header + rows) + "\n")
    return path


def read_arff(path: Path) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """``(X, y, classes)`` of a numeric ARFF table whose last attribute is the nominal class."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().upper() == "@DATA") + 1
    nominal = next(line for line in lines[:start] if "{" in line)
    classes = tuple(c.strip() for c in nominal[nominal.index("{") + 1:nominal.index("}")].split(","))
    cells = [line.split(",") for line in lines[start:] if line.strip()]
    return np.array([[float(v) for v in c[:-1]] for c in cells]), np.array([c[-1].strip() for c in cells]), classes


def single_wheel_folds(tmp_path: Path, n_folds: int):
    """The default single-wheel table as ARFF and its first ``n_folds`` folds (10-fold stratified, seed 0).

    Returns ``(X, y, classes, folds)``.
    """
    from sklearn.model_selection import StratifiedKFold

    from workbench.data.export import export_dataset
    from workbench.data.sources import load_dataset
    from workbench.study import load_study

    root = Path(__file__).resolve().parents[2]
    ds = load_dataset(load_study(root / "pipelines" / "single_wheel_slip.yaml"))
    table = export_dataset(ds, tmp_path / "single_wheel.arff", include_group=False, relation="single_wheel_slip")
    X, y, classes = read_arff(table)
    folds = list(StratifiedKFold(n_splits=10, shuffle=True, random_state=0).split(X, y))[:n_folds]
    return X, y, classes, folds
