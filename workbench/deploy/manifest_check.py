"""A loaded model must agree with the manifest it travels with.

The manifest is what ``predict`` trusts to pick input columns and name outputs; a manifest that
disagrees with its model (an edited manifest re-sealed around another payload, a payload swapped
between artefacts) would silently feed columns in the wrong order or label classes wrongly. So
after loading, :func:`check_agrees` compares what the estimator itself knows -- its type, its
kind, ``n_features_in_``, ``feature_names_in_`` and ``classes_`` -- with the manifest.
"""

from __future__ import annotations

from typing import Any

from workbench.data.labels import LabelSpec
from workbench.errors import ArtefactError


def _last_step(estimator: Any) -> Any:
    steps = getattr(estimator, "steps", None)
    return steps[-1][1] if steps else estimator


def check_agrees(manifest: dict[str, Any], estimator: Any, source: str, *, kind: str | None = None) -> None:
    """Raise :class:`ArtefactError` naming the first field where ``manifest`` and ``estimator`` differ.

    Parameters
    ----------
    manifest : dict
        The verified manifest.
    estimator : fitted estimator
        The deserialised payload.
    source : str
        The artefact file, for the message.
    kind : str, optional
        The estimator's kind as :func:`workbench.deploy.artefact.estimator_kind` computes it.
    """

    def refuse(what: str, stated: Any, found: Any) -> None:
        raise ArtefactError(f"manifest.json disagrees with the model it carries: {what} is {stated!r} in the "
                            f"manifest but {found!r} in the model; the artefact was assembled or edited by hand. "
                            "Nothing was used.", source=source)

    actual_type = f"{type(estimator).__module__}.{type(estimator).__qualname__}"
    if manifest.get("estimator_type") != actual_type:
        refuse("estimator_type", manifest.get("estimator_type"), actual_type)
    if kind is not None and manifest.get("kind") != kind:
        refuse("kind", manifest.get("kind"), kind)
    features = manifest.get("features")
    if not isinstance(features, list) or not features or not all(isinstance(f, str) for f in features):
        refuse("features", features, "a non-empty list of column names")
    n_in = getattr(estimator, "n_features_in_", None)
    if n_in is not None and int(n_in) != len(features):
        refuse("the number of features", len(features), int(n_in))
    names = getattr(estimator, "feature_names_in_", None)
    if names is not None and [str(n) for n in names] != list(features):
        refuse("features", list(features), [str(n) for n in names])
    classes = manifest.get("classes")
    model_classes = getattr(_last_step(estimator), "classes_", None)
    if kind == "classifier" and classes is not None and model_classes is not None:
        # The model may have seen only some of the study's classes; it must not know others.
        found = sorted(str(c) for c in model_classes)
        if not set(found) <= {str(c) for c in classes}:
            refuse("classes", sorted(str(c) for c in classes), found)
    if manifest.get("task") == "classification" and kind in ("regressor", "gpr"):
        # the regressor's class comes from its slip estimate cut by the label spec of classes and edges
        edges = manifest.get("class_edges")
        fits = isinstance(classes, list) and isinstance(edges, list) and len(classes) == len(edges) + 1
        try:
            fits = fits and not LabelSpec.from_classes(classes, edges).embedding
        except ValueError:
            fits = False
        if not fits:
            refuse("classes/class_edges", (classes, edges),
                   "a label spec for a regressor (one more class than strictly increasing edges)")
