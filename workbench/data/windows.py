"""Moving windows over aligned runs, optionally cut inside fixed-length blocks.

Lengths are given in seconds and turned into samples of the run's grid with
``round(seconds * rate)`` (1.7 s at 100 Hz -> 170 samples; 0.1 s -> 10; 5 s -> 500).

Blocks (``block_s``)
    each run is cut into non-overlapping blocks of ``B`` samples from its first sample; the
    tail shorter than a block is dropped. Every window lies inside one block, so a split that
    keeps blocks whole never puts one sample in both a training and a test window. Block ids
    are integers, unique over the collection, numbered in run order (classes in the
    collection's order, runs by id) and time -- the order in which LaRocque et al. (IROS 2024)
    hand their blocks to ``StratifiedKFold``. Without blocks, a run is one block.

Per-class stride (``per_class_stride``), blocks case -- the authors' ``augment_data``
(``homogeneous=True``), reproduced exactly: with ``W`` the window and ``S`` the base stride
in samples, ``n_base = (B - W) // S`` windows per block for the class with the fewest blocks
``m``; a class with ``b_c`` blocks gets ``n_c = int(n_base * m / b_c)`` windows per block at
stride ``(B - W) // n_c``, starting at the block's first sample. Every class then has about
``n_base * m`` windows. (Note: ``n_base`` is one fewer than the number of windows that fit at
stride ``S``; without ``per_class_stride`` every fitting window is cut: ``(B - W) // S + 1``.)

Per-class stride, no blocks: a class whose runs give ``n_c`` windows at the base stride gets
stride ``max(S, round(S * n_c / min_c n_c))`` -- an approximate balance, since runs differ in
length.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from workbench.errors import ConfigError


@dataclass(frozen=True)
class RunExtent:
    """What windowing needs of a run: its key, label, length in samples and grid rate (Hz)."""

    key: str
    label: str
    n_samples: int
    rate: float


@dataclass(frozen=True)
class WindowTable:
    """Windows of a collection of runs.

    Attributes
    ----------
    frame
        One row per window: ``run`` (run key), ``label``, ``block`` (int, unique over runs),
        ``start`` (first sample, index into the run's grid), ``block_start`` (first sample of
        the window's block).
    length, stride, block
        Window length, base stride and block length in samples (``block`` None: whole runs).
    class_strides
        Stride in samples used for each class.
    windows_per_block
        Windows cut from each block of each class (blocks case), else None.
    blocks_per_class
        Complete blocks of each class.
    """

    frame: pd.DataFrame
    length: int
    stride: int
    block: int | None
    class_strides: dict[str, int]
    windows_per_block: dict[str, int] | None
    blocks_per_class: dict[str, int]

    def counts(self) -> dict[str, int]:
        return {str(k): int(v) for k, v in self.frame.groupby("label", sort=False).size().items()}


def to_samples(seconds: float, rate: float, what: str) -> int:
    """``round(seconds * rate)``, at least 1 sample."""
    n = int(round(seconds * rate))
    if n < 1:
        raise ConfigError(f"data.windows.{what}: {seconds} s is less than one sample at {rate:g} Hz")
    return n


def _common_rate(runs: Sequence[RunExtent]) -> float:
    rates = np.array([r.rate for r in runs], float)
    if np.any(np.abs(rates - rates[0]) > 1e-6 * rates[0]):
        raise ConfigError(
            "data.windows: runs have different grid rates "
            f"({', '.join(f'{r.key} {r.rate:g} Hz' for r in runs[:3])}...); set data.align.rate to resample them"
        )
    return float(rates[0])


def make_windows(runs: Sequence[RunExtent], *, length_s: float, stride_s: float, per_class_stride: bool = False,
                 block_s: float | None = None) -> WindowTable:
    """Cut the windows of ``runs`` (see the module docstring for the rules)."""
    if not runs:
        raise ConfigError("data.windows: no runs to cut windows from")
    rate = _common_rate(runs)
    W = to_samples(length_s, rate, "length_s")
    S = to_samples(stride_s, rate, "stride_s")
    B = to_samples(block_s, rate, "block_s") if block_s is not None else None
    if B is not None and W > B:
        raise ConfigError(f"data.windows: the window ({W} samples) is longer than a block ({B} samples)")
    labels = list(dict.fromkeys(r.label for r in runs))

    # Segments: (run, label, block id, first sample, length).
    segments: list[tuple[str, str, int, int, int]] = []
    for r in runs:
        if B is None:
            if r.n_samples >= W:
                segments.append((r.key, r.label, len(segments), 0, r.n_samples))
        else:
            for b in range(r.n_samples // B):
                segments.append((r.key, r.label, len(segments), b * B, B))
    blocks_per_class = {c: sum(1 for s in segments if s[1] == c) for c in labels}
    empty = [c for c, n in blocks_per_class.items() if n == 0]
    if empty:
        raise ConfigError(
            f"data.windows: class(es) {empty} have no run long enough for one "
            + ("block" if B is not None else "window") + f" ({B or W} samples)"
        )

    per_block: dict[str, int] | None = None
    strides: dict[str, int] = {c: S for c in labels}
    starts_of: dict[str, np.ndarray] = {}
    if B is not None:
        if per_class_stride:
            n_base = (B - W) // S
            if n_base < 1:
                raise ConfigError(f"data.windows: a block of {B} samples holds no stride of {S} after a {W}-sample window")
            fewest = min(blocks_per_class.values())
            per_block = {}
            for c in labels:
                n_c = max(1, int(n_base * fewest / blocks_per_class[c]))
                strides[c] = (B - W) // n_c
                per_block[c] = n_c
                starts_of[c] = strides[c] * np.arange(n_c)
        else:
            base = np.arange(0, B - W + 1, S)
            per_block = {c: len(base) for c in labels}
            starts_of = {c: base for c in labels}
    elif per_class_stride:
        n_c = {c: sum((s[4] - W) // S + 1 for s in segments if s[1] == c) for c in labels}
        fewest = min(n_c.values())
        strides = {c: max(S, int(round(S * n_c[c] / fewest))) for c in labels}

    cols: dict[str, list[np.ndarray]] = {"run": [], "label": [], "block": [], "start": [], "block_start": []}
    for key, label, block, first, n in segments:
        offsets = starts_of[label] if B is not None else np.arange(0, n - W + 1, strides[label])
        k = len(offsets)
        cols["run"].append(np.full(k, key, dtype=object))
        cols["label"].append(np.full(k, label, dtype=object))
        cols["block"].append(np.full(k, block, dtype=np.int64))
        cols["start"].append(first + offsets.astype(np.int64))
        cols["block_start"].append(np.full(k, first, dtype=np.int64))
    frame = pd.DataFrame({k: np.concatenate(v) for k, v in cols.items()})
    return WindowTable(frame, W, S, B, strides, per_block, blocks_per_class)
