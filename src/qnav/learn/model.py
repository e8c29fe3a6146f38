"""Model files: a trained Q-table (and, later, its network) with what made it.

One ``.npz`` archive read with ``allow_pickle=False``: numeric arrays (``q_keys``, ``q_values``,
``q_visits``, and any extra arrays such as network weights) plus ``metadata``, a JSON text
holding the format name and version, the qnav version, the full configuration, the seed, the
training maps (name, source, SHA-256 of the occupancy) and the training figures.

Writes are atomic and never replace an existing file unless ``force``. A truncated, foreign or
newer-format file is a one-line :class:`~qnav.errors.ModelFileError`.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from qnav import __version__
from qnav.errors import ModelFileError, QnavError
from qnav.fileio import atomic_write_bytes, check_writable
from qnav.learn.config import config_from_dict, config_to_dict
from qnav.learn.qlearning import TrainConfig, TrainResult
from qnav.learn.table import QTable

FORMAT = "qnav-model"
FORMAT_VERSION = 1
_TABLE_ARRAYS = ("q_keys", "q_values", "q_visits")


@dataclass
class Model:
    """A trained model: the Q-table, its configuration and everything recorded about it.

    ``arrays`` holds extra named arrays saved beside the table (e.g. network weights).
    """

    table: QTable
    config: TrainConfig
    meta: dict[str, Any] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def from_training(cls, result: TrainResult) -> Model:
        """The model of a finished training run."""
        meta = {"seed": result.seed, "maps": result.maps, "training": result.summary()}
        return cls(result.table, result.config, meta)


def save_model(model: Model, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write ``model`` to ``path`` (``.npz``), atomically; refuses to overwrite unless ``force``."""
    check_writable(path, force, ModelFileError)
    keys, q, visits = model.table.export()
    meta = {
        **model.meta,
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "qnav_version": __version__,
        "config": config_to_dict(model.config),
        "q_init": model.table.q_init,
        "states": len(keys),
    }
    for name in model.arrays:
        if name in (*_TABLE_ARRAYS, "metadata"):
            raise ModelFileError(f"{path}: extra array name {name!r} is reserved")
    buf = io.BytesIO()
    np.savez_compressed(
        buf, q_keys=keys, q_values=q, q_visits=visits, metadata=np.array(json.dumps(meta)), **model.arrays
    )
    return atomic_write_bytes(path, buf.getvalue(), force=force, error=ModelFileError)


def load_model(path: str | os.PathLike[str]) -> Model:
    """Read a model written by :func:`save_model`."""
    p = Path(path)
    if not p.is_file():
        raise ModelFileError(f"{p}: no such file" if not p.exists() else f"{p}: is not a file")
    try:
        with np.load(p, allow_pickle=False) as archive:
            names = set(archive.files)
            if "metadata" not in names or not set(_TABLE_ARRAYS) <= names:
                raise ModelFileError(f"{p}: not a qnav model (no metadata or Q-table inside)")
            meta = json.loads(str(archive["metadata"]))
            arrays = {name: archive[name] for name in names}
    except QnavError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError, zipfile.LargeZipFile) as exc:
        raise ModelFileError(
            f"{p}: not a readable qnav model (truncated or not an .npz file: {exc})"
        ) from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ModelFileError(
            f"{p}: not a qnav model (format {meta.get('format') if isinstance(meta, dict) else '?'!r})"
        )
    version = meta.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION:
        raise ModelFileError(
            f"{p}: model format version {version} is newer than this qnav reads "
            f"({FORMAT_VERSION}); upgrade qnav"
        )
    try:
        config = config_from_dict(meta["config"], f"{p}: config")
    except (KeyError, QnavError) as exc:
        raise ModelFileError(f"{p}: bad configuration inside: {exc}") from None
    keys, q, visits = (arrays.pop(n) for n in _TABLE_ARRAYS)
    arrays.pop("metadata")
    if q.shape != (len(keys), 7) or visits.shape != q.shape or keys.dtype != np.int64:
        raise ModelFileError(f"{p}: Q-table arrays have inconsistent shapes")
    table = QTable.from_arrays(keys, q, visits, float(meta.get("q_init", 0.0)))
    return Model(table, config, meta, arrays)
