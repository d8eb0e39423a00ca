"""Phase 1: classify an object into a category O (method.md A7).

:func:`classify` computes the object's mesh features, runs the classifier and returns a
:class:`ClassifyResult`; :func:`classify_plan` wraps it in a plan (conventions.md "Plan JSON") with
phase ``classify``. Neither reads nor writes files: the caller loads the object, the scene and the
classifier (:func:`pregrasp_cli.classifier.load_classifier`). Classification has no pose, so the
plan's ``object.pose_initial`` stays null.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from pregrasp_cli.assets import LoadedObject
from pregrasp_cli.classifier import INPUT_NAMES, Classifier
from pregrasp_cli.errors import InputError
from pregrasp_cli.features import object_features
from pregrasp_cli.phases.context import Trial, new_trial_plan


@dataclass(frozen=True)
class ClassifyResult:
    """The outcome of classifying one object.

    ``category`` is the forced category when ``forced``, else the classifier's ``predicted`` one;
    ``probabilities`` are always the classifier's own (they sum to 1 over the categories it was
    trained on). ``features`` are the raw features (:data:`~pregrasp_cli.features.FEATURE_NAMES`),
    ``standardised`` the classifier's standardised inputs by name.
    """

    features: dict[str, float]
    standardised: dict[str, float]
    category: str
    predicted: str
    probabilities: dict[str, float]
    forced: bool
    training: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return {
            "features": dict(self.features),
            "standardised": dict(self.standardised),
            "category": self.category,
            "predicted": self.predicted,
            "probabilities": dict(self.probabilities),
            "forced": self.forced,
            "training": self.training,
        }


def _object_of(trial_or_obj: Trial | LoadedObject) -> LoadedObject:
    if isinstance(trial_or_obj, Trial):
        return trial_or_obj.obj
    if isinstance(trial_or_obj, LoadedObject):
        return trial_or_obj
    raise TypeError(f"expected a Trial or LoadedObject, got {type(trial_or_obj).__name__}")


def check_category(classifier: Classifier, name: str) -> str:
    """``name`` if it is a category of the classifier's database, else InputError naming ``--category``."""
    if name not in classifier.categories:
        raise InputError(
            f"unknown category {name!r} (known: {', '.join(classifier.categories)})",
            file=classifier.database,
            field="--category",
        )
    return name


def check_label(classifier: Classifier, obj: LoadedObject) -> None:
    """InputError naming the sidecar's ``category`` when the object's ground-truth label is not a
    category of the classifier's database (``plan`` and ``bench`` check every object before any trial)."""
    label = obj.spec.category
    if label is not None and label not in classifier.categories:
        from pregrasp_cli.assets import sidecar_path

        raise InputError(f"{label!r} is not a category of the template database (known: "
                         f"{', '.join(classifier.categories)})", file=sidecar_path(obj.spec.mesh), field="category")


def classify(
    trial_or_obj: Trial | LoadedObject,
    classifier: Classifier,
    *,
    force_category: str | None = None,
) -> ClassifyResult:
    """Classify one object (a :class:`Trial` or a :class:`LoadedObject`).

    ``force_category`` overrides the prediction (the forced-misclassification experiment, A10);
    it must be a category of the database.
    """
    obj = _object_of(trial_or_obj)
    if force_category is not None:
        check_category(classifier, force_category)
    try:
        features = object_features(obj.mesh, obj.mass)
    except InputError as exc:
        raise InputError(exc.message, file=exc.file or obj.spec.mesh, field=exc.field) from None
    x = classifier.standardise(features)
    predicted, probabilities = classifier.predict(features)
    return ClassifyResult(
        features=features,
        standardised={name: float(v) for name, v in zip(INPUT_NAMES, x)},
        category=force_category if force_category is not None else predicted,
        predicted=predicted,
        probabilities=probabilities,
        forced=force_category is not None,
        training=classifier.training_info(),
    )


def classify_plan(trial: Trial, classifier: Classifier, *, force_category: str | None = None) -> dict[str, Any]:
    """The ``classify`` plan of one trial: envelope + ``classify`` section + timing + result.

    The sidecar's ``category`` (the ground-truth label that evaluation counts the trial under) must
    be a category of the classifier's database: any other label could never be right.
    """
    check_label(classifier, trial.obj)
    plan = new_trial_plan(trial, "classify", inputs={
        "templates": {"path": classifier.database, "examples_hash": classifier.examples_hash}})
    t0 = time.perf_counter()
    result = classify(trial, classifier, force_category=force_category)
    plan["timings"]["classify"] = time.perf_counter() - t0
    plan["classify"] = result.to_dict()
    p = result.probabilities.get(result.predicted, 0.0)
    if result.forced:
        reason = f"category forced to {result.category} (classifier: {result.predicted}, p={p:.3f})"
    else:
        reason = f"classified as {result.category} (p={p:.3f})"
    plan["result"] = {"success": True, "reason": reason}
    return plan
