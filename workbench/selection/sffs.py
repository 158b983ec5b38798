"""Sequential floating forward selection (SFFS): P. Pudil, J. Novovicova and J. Kittler, "Floating
search methods in feature selection", Pattern Recognition Letters 15(11), 1119-1125, 1994.

The search driver of the wrapper stage: it asks an ``evaluate`` callback to score batches of
subsets and a ``score`` callback for each subset's number, so it runs on any scorer (the
wrapper's is the study's shared folds). scikit-learn's ``SequentialFeatureSelector`` is not
floating and makes its own CV splits; mlxtend (which has SFFS) is not a dependency.
"""

from __future__ import annotations


def sffs(evaluate, candidates: tuple[str, ...], score, max_size: int) -> list[dict]:
    """Sequential floating forward selection (Pudil et al. 1994) over ``candidates``.

    ``evaluate(list_of_subsets)`` scores subsets (batched), ``score(subset)`` returns a number to
    maximise. Subsets are kept in ``candidates`` order. After each inclusion the least useful
    feature is conditionally excluded while that beats the best subset of the smaller size found
    so far; an inclusion that lands below the best known subset of its size continues from that
    best subset instead (the usual guard against cycling). Stops at ``max_size`` features.

    Returns the trace: one dict per step (``action, feature, subset, size, score``).
    """
    order = {f: i for i, f in enumerate(candidates)}

    def canon(fs) -> tuple[str, ...]:
        return tuple(sorted(fs, key=order.__getitem__))

    best_of_size: dict[int, tuple[float, tuple[str, ...]]] = {}
    current: tuple[str, ...] = ()
    trace: list[dict] = []
    guard = 0
    while len(current) < max_size and guard < 10_000:
        guard += 1
        adds = [canon(current + (f,)) for f in candidates if f not in current]
        evaluate(adds)
        scored = [(score(s), -i, s) for i, s in enumerate(adds)]
        sc, _, chosen = max(scored)
        added = next(f for f in chosen if f not in current)
        k = len(chosen)
        if k in best_of_size and best_of_size[k][0] >= sc:
            sc, chosen = best_of_size[k]
            trace.append({"action": "jump", "feature": "", "subset": chosen, "size": k, "score": sc})
            added = None
        else:
            best_of_size[k] = (sc, chosen)
            trace.append({"action": "add", "feature": added, "subset": chosen, "size": k, "score": sc})
        current = chosen
        while len(current) > 2:
            removes = [tuple(f for f in current if f != g) for g in current]
            evaluate(removes)
            scored = [(score(s), -i, s) for i, s in enumerate(removes)]
            sc, _, reduced = max(scored)
            removed = next(f for f in current if f not in reduced)
            k = len(reduced)
            if removed == added or (k in best_of_size and best_of_size[k][0] >= sc):
                break
            best_of_size[k] = (sc, reduced)
            trace.append({"action": "remove", "feature": removed, "subset": reduced, "size": k, "score": sc})
            current, added = reduced, None
    return trace
