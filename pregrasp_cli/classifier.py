"""The object classifier of method.md A7 / Part C item 13: a small MLP over mesh features.

The classifier is trained on the example objects of the template database (two per category in the
method; categories that users add take part the same way). Training uses scikit-learn's
``MLPClassifier``; prediction is a plain numpy forward pass over the trained weights, which are
JSON-serialisable, so that a trained model can be cached as JSON (never as a pickle) and a cached
model predicts bit for bit what the freshly trained one does.

Inputs (:data:`INPUTS`): ``log`` of the three sorted dimensions, of the mass and of the flatness
(dim_minor / dim_major), plus the share of planar area and the smooth mean curvature (both already
dimensionless), each standardised with the mean and standard deviation of the training set.

Augmentation (:data:`AUGMENTATION`): with two examples per class an MLP has nothing to generalise
from, so every example is copied :data:`JITTER_COPIES` times with each of its three dimensions and its
mass scaled by an independent log-normal factor (sigma :data:`JITTER_LOG_SIGMA`, about +-10 %), and
``planar_share`` and ``mean_curvature`` shifted by normal noise (sigma :data:`JITTER_SHAPE_SIGMA`,
clipped to their ranges); flatness is recomputed from the jittered dimensions. The random generator
and the MLP's ``random_state`` both come from the seed, so a seed gives the same model every time.

Cache: ``user_cache_dir()/"classifier"/<examples_hash>-<seed>.json``. The file holds a fingerprint of
everything the model depends on (the examples' entries and mesh file hashes, the seed, the inputs,
the hyper-parameters and the scikit-learn version); a file whose fingerprint differs, or that does
not parse, is ignored and rewritten. Trained models are also memoised in-process by fingerprint.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pregrasp_cli import assets, constants
from pregrasp_cli.errors import InputError, TemplateError
from pregrasp_cli.features import object_features
from pregrasp_cli.planio import sha256_file, write_text_atomic

#: Classifier inputs: (name, feature of :func:`~pregrasp_cli.features.object_features`, transform).
INPUTS = (
    ("log_dim_major", "dim_major", "log"),
    ("log_dim_middle", "dim_middle", "log"),
    ("log_dim_minor", "dim_minor", "log"),
    ("log_mass", "mass", "log"),
    ("planar_share", "planar_share", "identity"),
    ("mean_curvature", "mean_curvature", "identity"),
    ("log_flatness", "flatness", "log"),
)
INPUT_NAMES = tuple(name for name, _, _ in INPUTS)

HIDDEN_LAYERS = (8,)
ACTIVATION = "relu"
SOLVER = "lbfgs"
L2_ALPHA = 1.0  # strong weight decay: smooth boundaries between 2-example classes
MAX_ITER = 2000
JITTER_COPIES = 30
JITTER_LOG_SIGMA = 0.1
JITTER_SHAPE_SIGMA = 0.05
#: Bumped whenever training or inputs change, so that old cache files are not reused.
MODEL_VERSION = 1
CACHE_FORMAT = "pregrasp.classifier"

AUGMENTATION = {
    "copies_per_example": JITTER_COPIES,
    "dims_and_mass": f"x exp(N(0, {JITTER_LOG_SIGMA}^2)), each independently",
    "planar_share": f"+ N(0, {JITTER_SHAPE_SIGMA}^2), clipped to [0, 1]",
    "mean_curvature": f"+ N(0, {JITTER_SHAPE_SIGMA}^2), clipped to >= 0",
    "flatness": "recomputed from the jittered dimensions",
    "original_kept": True,
}
HYPERPARAMETERS = {
    "model": "sklearn.neural_network.MLPClassifier",
    "hidden_layer_sizes": list(HIDDEN_LAYERS),
    "activation": ACTIVATION,
    "solver": SOLVER,
    "alpha": L2_ALPHA,
    "max_iter": MAX_ITER,
}

_MEMO: dict[str, Classifier] = {}


@dataclass(frozen=True)
class TrainingExample:
    """One example object as the classifier sees it: its features and label."""

    name: str
    category: str
    mesh: str  # absolute path
    mass: float
    sha256: str
    features: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Classifier:
    """A trained MLP: standardisation, weights, and what it was trained from.

    ``coefs[i]`` is the (n_in, n_out) weight matrix of layer i and ``intercepts[i]`` its (n_out,)
    bias; hidden layers use ``activation``, the output layer softmax (or logistic for two classes).
    ``classes`` are the categories it can predict (those with examples), ``categories`` every
    category of the database (a forced category may be any of them).
    """

    classes: tuple[str, ...]
    categories: tuple[str, ...]
    mean: np.ndarray  # (n_inputs,)
    scale: np.ndarray  # (n_inputs,)
    coefs: tuple[np.ndarray, ...]
    intercepts: tuple[np.ndarray, ...]
    examples: tuple[str, ...]
    examples_hash: str
    seed: int
    fingerprint: str
    database: str | None = None
    activation: str = ACTIVATION
    train_seconds: float = 0.0  # 0 when loaded from the cache
    source: str = "trained"  # "trained", "cache" or "memo"

    # ------------------------------------------------------------------ inputs

    @staticmethod
    def inputs(features: dict[str, float]) -> np.ndarray:
        """The (n_inputs,) raw input vector (logs applied) of a feature dict."""
        out = np.empty(len(INPUTS))
        for i, (name, key, transform) in enumerate(INPUTS):
            value = float(features[key])
            if transform == "log":
                if not value > 0:
                    raise InputError(f"must be > 0 for the classifier, got {value}", field=f"features.{key}")
                value = math.log(value)
            out[i] = value
        return out

    def standardise(self, features: dict[str, float]) -> np.ndarray:
        """The (n_inputs,) standardised input vector."""
        return (self.inputs(features) - self.mean) / self.scale

    # ------------------------------------------------------------------ prediction

    def forward(self, x: np.ndarray) -> np.ndarray:
        """Class probabilities, (n, n_classes), for standardised inputs ``x`` (n, n_inputs)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if len(self.classes) == 1:
            return np.ones((len(x), 1))
        h = x
        for w, b in zip(self.coefs[:-1], self.intercepts[:-1]):
            h = h @ w + b
            h = np.maximum(h, 0.0) if self.activation == "relu" else np.tanh(h)
        z = h @ self.coefs[-1] + self.intercepts[-1]
        if len(self.classes) == 2:  # sklearn uses one logistic output unit for two classes
            p1 = 1.0 / (1.0 + np.exp(-z[:, 0]))
            return np.column_stack((1.0 - p1, p1))
        z = z - z.max(axis=1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=1, keepdims=True)

    def predict(self, features: dict[str, float]) -> tuple[str, dict[str, float]]:
        """(category, {category: probability}) for one feature dict; probabilities sum to 1."""
        p = self.forward(self.standardise(features))[0]
        probabilities = {c: float(v) for c, v in zip(self.classes, p)}
        return self.classes[int(np.argmax(p))], probabilities

    def training_info(self) -> dict[str, Any]:
        """What the model was trained from (the ``training`` part of a classify section)."""
        return {
            "examples": list(self.examples),
            "hash": self.examples_hash,
            "seed": self.seed,
            "fingerprint": self.fingerprint,
            "inputs": list(INPUT_NAMES),
            "augmentation": dict(AUGMENTATION),
            "model": dict(HYPERPARAMETERS),
            "untrained_categories": [c for c in self.categories if c not in self.classes],
        }

    # ------------------------------------------------------------------ JSON

    def to_json(self) -> dict[str, Any]:
        return {
            "format": CACHE_FORMAT,
            "model_version": MODEL_VERSION,
            "fingerprint": self.fingerprint,
            "classes": list(self.classes),
            "categories": list(self.categories),
            "inputs": list(INPUT_NAMES),
            "mean": self.mean.tolist(),
            "scale": self.scale.tolist(),
            "coefs": [w.tolist() for w in self.coefs],
            "intercepts": [b.tolist() for b in self.intercepts],
            "activation": self.activation,
            "examples": list(self.examples),
            "examples_hash": self.examples_hash,
            "seed": self.seed,
        }

    @classmethod
    def from_json(cls, data: Any, *, database: str | None = None) -> Classifier:
        """Rebuild from :meth:`to_json` output; ValueError if anything is off."""
        if not isinstance(data, dict) or data.get("format") != CACHE_FORMAT:
            raise ValueError("not a classifier file")
        if data.get("model_version") != MODEL_VERSION or data.get("inputs") != list(INPUT_NAMES):
            raise ValueError("other model version")
        classes = tuple(str(c) for c in data["classes"])
        mean = np.asarray(data["mean"], dtype=float)
        scale = np.asarray(data["scale"], dtype=float)
        coefs = tuple(np.asarray(w, dtype=float) for w in data["coefs"])
        intercepts = tuple(np.asarray(b, dtype=float) for b in data["intercepts"])
        n_in = len(INPUT_NAMES)
        if mean.shape != (n_in,) or scale.shape != (n_in,) or not np.all(scale > 0):
            raise ValueError("bad standardisation")
        if len(classes) > 1:
            if len(coefs) != len(intercepts) or not coefs:
                raise ValueError("bad layers")
            rows = n_in
            for w, b in zip(coefs, intercepts):
                if w.ndim != 2 or w.shape[0] != rows or b.shape != (w.shape[1],):
                    raise ValueError("bad layer shape")
                rows = w.shape[1]
            if rows != (1 if len(classes) == 2 else len(classes)):
                raise ValueError("bad output layer")
        for arr in (mean, scale, *coefs, *intercepts):
            if not np.all(np.isfinite(arr)):
                raise ValueError("non-finite weights")
        if data.get("activation") not in ("relu", "tanh"):
            raise ValueError("unknown activation")
        return cls(
            classes=classes,
            categories=tuple(str(c) for c in data["categories"]),
            mean=mean,
            scale=scale,
            coefs=coefs,
            intercepts=intercepts,
            examples=tuple(str(e) for e in data["examples"]),
            examples_hash=str(data["examples_hash"]),
            seed=int(data["seed"]),
            fingerprint=str(data["fingerprint"]),
            database=database,
            activation=data["activation"],
            source="cache",
        )


# ---------------------------------------------------------------------------------------------
# training
# ---------------------------------------------------------------------------------------------


def resolve_example_mesh(mesh: str) -> Path:
    """An example's mesh path: absolute as given, else relative to ``constants.BUNDLED_OBJECTS``."""
    p = Path(mesh).expanduser()
    return p if p.is_absolute() else constants.BUNDLED_OBJECTS / p


_RAW_KEYS = ("dim_major", "dim_middle", "dim_minor", "mass", "planar_share", "mean_curvature")


def augment(x_raw: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Jittered copies of raw feature rows (see :data:`AUGMENTATION`).

    Parameters
    ----------
    x_raw : (n, 6) float
        Columns dim_major, dim_middle, dim_minor, mass, planar_share, mean_curvature (the order of
        ``_RAW_KEYS``; dims and mass > 0).
    rng : numpy Generator

    Returns
    -------
    (n * JITTER_COPIES, 6) float, the copies (originals not included), example-major order.
    """
    x = np.repeat(np.asarray(x_raw, dtype=float), JITTER_COPIES, axis=0)
    n = len(x)
    x[:, :4] *= np.exp(rng.normal(0.0, JITTER_LOG_SIGMA, (n, 4)))
    x[:, 4] = np.clip(x[:, 4] + rng.normal(0.0, JITTER_SHAPE_SIGMA, n), 0.0, 1.0)
    x[:, 5] = np.clip(x[:, 5] + rng.normal(0.0, JITTER_SHAPE_SIGMA, n), 0.0, None)
    x[:, :3] = -np.sort(-x[:, :3], axis=1)  # keep major >= middle >= minor
    return x


def _raw_row(features: dict[str, float]) -> list[float]:
    return [float(features[k]) for k in _RAW_KEYS]


def _features_of_row(row: np.ndarray) -> dict[str, float]:
    f = dict(zip(_RAW_KEYS, (float(v) for v in row)))
    f["flatness"] = f["dim_minor"] / f["dim_major"]
    return f


def _fit(x: np.ndarray, y: list[str], seed: int):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPClassifier

    model = MLPClassifier(
        hidden_layer_sizes=HIDDEN_LAYERS,
        activation=ACTIVATION,
        solver=SOLVER,
        alpha=L2_ALPHA,
        max_iter=MAX_ITER,
        random_state=seed,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(x, y)
    return model


def train(
    examples: list[TrainingExample],
    categories: list[str] | tuple[str, ...],
    *,
    seed: int = 0,
    examples_hash: str = "",
    fingerprint: str = "",
    database: str | None = None,
) -> Classifier:
    """Train a :class:`Classifier` on examples whose ``features`` are filled in."""
    if not examples:
        raise TemplateError("the template database holds no example objects to train the classifier on (a new "
                            f"--db file starts empty: `pregrasp templates --db FILE import {constants.BUNDLED_TEMPLATES}`"
                            " fills it with the shipped templates)", file=database, field="example_object")
    t0 = time.perf_counter()
    examples = sorted(examples, key=lambda e: (e.category, e.name))
    classes = tuple(sorted({e.category for e in examples}))
    raw = np.array([_raw_row(e.features) for e in examples])
    labels = [e.category for e in examples]
    rng = np.random.default_rng(seed)
    jittered = augment(raw, rng)
    rows = [Classifier.inputs(e.features) for e in examples]
    rows += [Classifier.inputs(_features_of_row(r)) for r in jittered]
    x = np.array(rows)
    y = labels + [lab for lab in labels for _ in range(JITTER_COPIES)]
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale = np.where(scale > 1e-12, scale, 1.0)
    if len(classes) == 1:
        coefs: tuple[np.ndarray, ...] = ()
        intercepts: tuple[np.ndarray, ...] = ()
    else:
        model = _fit((x - mean) / scale, y, seed)
        if tuple(model.classes_) != classes:
            raise AssertionError(f"class order {model.classes_} != {classes}")
        coefs = tuple(np.array(w, dtype=float) for w in model.coefs_)
        intercepts = tuple(np.array(b, dtype=float) for b in model.intercepts_)
    return Classifier(
        classes=classes,
        categories=tuple(sorted(set(categories) | set(classes))),
        mean=mean,
        scale=scale,
        coefs=coefs,
        intercepts=intercepts,
        examples=tuple(e.name for e in examples),
        examples_hash=examples_hash,
        seed=int(seed),
        fingerprint=fingerprint,
        database=database,
        train_seconds=time.perf_counter() - t0,
    )


# ---------------------------------------------------------------------------------------------
# from the template database, with the cache
# ---------------------------------------------------------------------------------------------


def _sklearn_version() -> str:
    """The installed scikit-learn version, without importing it (importing costs ~0.5 s)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("scikit-learn")
    except PackageNotFoundError:  # pragma: no cover - a broken install
        return "unknown"


def _fingerprint(entries: list[dict[str, Any]], categories: list[str], examples_hash: str, seed: int) -> str:
    payload = {
        "model_version": MODEL_VERSION,
        "inputs": [list(i) for i in INPUTS],
        "augmentation": AUGMENTATION,
        "hyperparameters": HYPERPARAMETERS,
        "sklearn": _sklearn_version(),
        "examples_hash": examples_hash,
        "examples": entries,
        "categories": sorted(categories),
        "seed": int(seed),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def cache_path(examples_hash: str, seed: int, cache_dir: str | Path | None = None) -> Path:
    """``<cache_dir>/<examples_hash>-<seed>.json`` (default ``user_cache_dir()/"classifier"``)."""
    folder = Path(cache_dir) if cache_dir is not None else constants.user_cache_dir() / "classifier"
    return folder / f"{examples_hash}-{int(seed)}.json"


def _read_cache(path: Path, fingerprint: str, database: str | None) -> Classifier | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        model = Classifier.from_json(data, database=database)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return model if model.fingerprint == fingerprint else None


def load_classifier(store, seed: int = 0, *, cache: bool = True, cache_dir: str | Path | None = None) -> Classifier:
    """The classifier for the example objects of ``store`` (a :class:`~pregrasp_cli.store.TemplateStore`).

    Reuses an in-process model or the JSON cache when their fingerprint matches; otherwise loads the
    example meshes, computes their features, trains, and writes the cache (a cache that cannot be
    written is skipped). ``cache=False`` always retrains and touches no file.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise InputError(f"must be an integer in [0, 2^32), got {seed!r}", field="seed")
    database = str(getattr(store, "path", "")) or None
    records = store.example_objects()
    categories = [c.name for c in store.categories()]
    examples_hash = store.examples_hash()
    resolved = []
    for rec in records:
        path = resolve_example_mesh(rec.mesh)
        if not path.is_file():
            raise TemplateError(f"mesh of example object {rec.name!r} not found: {path}",
                                file=database, field=f"example_object {rec.name}.mesh")
        resolved.append((rec, path, sha256_file(path)))
    entries = [
        {"name": r.name, "category": r.category, "mass": r.mass, "mesh_sha256": h} for r, _, h in resolved
    ]
    fingerprint = _fingerprint(entries, categories, examples_hash, seed)
    if cache and fingerprint in _MEMO:
        return dataclasses.replace(_MEMO[fingerprint], database=database, source="memo", train_seconds=0.0)
    path = cache_path(examples_hash, seed, cache_dir)
    if cache:
        model = _read_cache(path, fingerprint, database)
        if model is not None:
            _MEMO[fingerprint] = model
            return model
    examples = []
    for rec, mesh_path, digest in resolved:
        try:
            obj = assets.load_object(mesh_path, mass=rec.mass)
            features = object_features(obj.mesh, obj.mass)
        except InputError as exc:
            raise TemplateError(f"cannot use example object {rec.name!r}: {exc}", file=database) from None
        examples.append(TrainingExample(rec.name, rec.category, str(mesh_path), rec.mass, digest, features))
    model = train(examples, categories, seed=seed, examples_hash=examples_hash, fingerprint=fingerprint,
                  database=database)
    if cache:
        _MEMO[fingerprint] = model
        try:
            write_text_atomic(path, json.dumps(model.to_json(), sort_keys=True, allow_nan=False) + "\n")
        except OSError:
            pass  # a read-only cache folder only costs a retrain next time
    return model


def clear_memo() -> None:
    """Forget the in-process models (tests)."""
    _MEMO.clear()
