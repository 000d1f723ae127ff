"""Embeddings of clips or frames as a table, and their 2-D projection (PCA, t-SNE, UMAP)."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from roadscene2vec.errors import ConfigError, MissingExtraError
from roadscene2vec.explain.inputs import ModelInputs
from roadscene2vec.explain.outputs import run_model

Level = Literal["clip", "frame"]
METHODS = ("pca", "tsne", "umap")
#: Metadata columns of an embedding table; the vector is in columns ``e0 .. e{D-1}``.
META_COLUMNS = ("clip_id", "frame", "label", "risk_mean", "collision", "collision_frame", "scenario")


def _scenario(record: Any) -> str:
    meta = record.metadata or {}
    return str(meta.get("scenario") or record.action or "-")


def embedding_table(inputs: ModelInputs, level: Level = "clip", *, batch_size: int = 16) -> Any:
    """One row per clip (its clip embedding) or per frame graph (the temporal head's input).

    Args:
        inputs: Model and clips (``explain.open_inputs``).
        level: ``"clip"`` or ``"frame"``.
        batch_size: Clips per forward pass.

    Returns:
        A ``pyarrow.Table`` with :data:`META_COLUMNS` (``frame`` is -1 at clip level; ``label``
        1 risky / 0 safe / -1 unrated; ``collision`` 1 / 0 / -1) and float32 ``e0 .. e{D-1}``.

    Raises:
        ConfigError: Unknown level, or clip level with a model that has no clip embedding.
    """
    import pyarrow as pa

    if level not in ("clip", "frame"):
        raise ConfigError(f"--level: expected 'clip' or 'frame', found {level!r}")
    records = inputs.store.records()
    meta: dict[str, list] = {c: [] for c in META_COLUMNS}
    vectors = []
    for out in run_model(inputs.model, inputs.batches(batch_size)):
        record = records[out.clip_id]
        labels = record.labels
        label = -1 if labels.risky is None else int(labels.risky)
        if level == "clip":
            if out.clip_embedding is None:
                raise ConfigError("--level clip: this model (temporal head 'none') has no clip embedding; use --level frame")
            rows, frames = out.clip_embedding[None, :], [-1]
        else:
            rows, frames = out.frame_embeddings, out.frame_index.tolist()
        for frame in frames:
            meta["clip_id"].append(out.clip_id)
            meta["frame"].append(int(frame))
            meta["label"].append(label)
            meta["risk_mean"].append(float("nan") if labels.risk_mean is None else float(labels.risk_mean))
            meta["collision"].append(out.collision)
            meta["collision_frame"].append(out.collision_frame)
            meta["scenario"].append(_scenario(record))
        vectors.append(np.asarray(rows, np.float32))
    matrix = np.concatenate(vectors) if vectors else np.zeros((0, 0), np.float32)
    columns = {k: pa.array(v) for k, v in meta.items()}
    columns.update({f"e{j}": pa.array(matrix[:, j]) for j in range(matrix.shape[1])})
    return pa.table(columns)


def embedding_matrix(table: Any) -> np.ndarray:
    """The ``e0 .. e{D-1}`` columns of an embedding table as float32 ``[M, D]``.

    Raises:
        ConfigError: The table has no embedding column.
    """
    names = sorted((c for c in table.column_names if c[:1] == "e" and c[1:].isdigit()), key=lambda c: int(c[1:]))
    if not names:
        raise ConfigError(f"embedding table: expected columns e0, e1, ...; found {table.column_names[:10]}")
    return np.stack([table.column(c).to_numpy(zero_copy_only=False) for c in names], axis=1).astype(np.float32)


def project(matrix: np.ndarray, method: str = "pca", *, seed: int = 0) -> np.ndarray:
    """2-D projection of ``matrix`` ``[M, D]`` -> ``[M, 2]``.

    Args:
        matrix: Embeddings.
        method: ``"pca"``, ``"tsne"`` (scikit-learn) or ``"umap"`` (the ``umap-learn`` package).
        seed: Random state of t-SNE / UMAP.

    Raises:
        ConfigError: Unknown method or fewer than 3 points.
        MissingExtraError: ``umap`` without ``umap-learn`` installed.
    """
    if method not in METHODS:
        raise ConfigError(f"--method: expected one of {', '.join(METHODS)}, found {method!r}")
    if matrix.shape[0] < 3:
        raise ConfigError(f"embeddings: a projection needs at least 3 rows, found {matrix.shape[0]}")
    if method == "pca":
        from sklearn.decomposition import PCA

        return PCA(n_components=2, random_state=seed).fit_transform(matrix)
    if method == "tsne":
        from sklearn.manifold import TSNE

        perplexity = float(min(30.0, max(1.0, (matrix.shape[0] - 1) / 3)))
        return TSNE(n_components=2, perplexity=perplexity, init="pca", random_state=seed).fit_transform(matrix)
    try:
        import umap
    except ImportError:
        raise MissingExtraError("--method umap needs the umap-learn package: pip install umap-learn "
                                "(or use --method pca / tsne)") from None
    return umap.UMAP(n_components=2, random_state=seed).fit_transform(matrix)
