"""The seed service: every seed of a study derived from the study seed and a named stream.

One derivation, ``SeedSequence([study_seed, *words])`` with string words hashed by CRC-32
(stable across runs, processes and machines). A model's seeds are keyed on its *identity* --
the hash of its spec without the display label (:func:`workbench.evaluation.models.model_identity`)
-- so renaming a model's label changes no result.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

#: Bound of the per-fit seeds (scikit-learn's ``random_state`` accepts ``[0, 2**32 - 1]``;
#: kept below ``2**31 - 1`` for libraries that take a signed int).
FIT_SEED_BOUND = 2**31 - 1


def derive_seed(study_seed: int, *stream: int | str) -> int:
    """A 32-bit seed for one named purpose: ``SeedSequence([study_seed, *words]).generate_state(1)[0]``."""
    words = [int(study_seed)] + [s if isinstance(s, int) else zlib.crc32(str(s).encode()) for s in stream]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


@dataclass(frozen=True)
class Seeds:
    """The study's seeds: by purpose (:meth:`stream`) and by model identity (:meth:`model`)."""

    study_seed: int

    def stream(self, *stream: int | str) -> int:
        """A 32-bit seed for a named purpose (``"eda", "fit_rows"``)."""
        return derive_seed(self.study_seed, *stream)

    def rng(self, *stream: int | str) -> np.random.Generator:
        """A generator for a named purpose, independent of every other."""
        return np.random.default_rng(self.stream(*stream))

    def model(self, identity: str, *stream: int | str) -> int:
        """The seed of one fit of the model ``identity`` (its spec hash), e.g. ``fold index``."""
        return derive_seed(self.study_seed, identity, *stream) % FIT_SEED_BOUND
