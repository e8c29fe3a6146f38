"""Model files: a trained Q-table and its networks, with what made them.

One ``.npz`` archive read with ``allow_pickle=False``: numeric arrays (``q_keys``, ``q_values``,
``q_visits``, and any extra arrays such as network weights) plus ``metadata``, a JSON text
holding the format name and version, the qnav version, the full configuration (all five
tables of :mod:`qnav.learn.config`; a file without ``[network]`` or ``[hybrid]`` reads with
their defaults), the seed, the training maps (name, source, SHA-256 of the occupancy) and the
training figures.

Writes are atomic and never replace an existing file unless ``force``. A truncated, foreign or
newer-format file is a one-line :class:`~qnav.errors.ModelFileError`.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from qnav._version import __version__
from qnav.errors import ModelFileError, QnavError
from qnav.fileio import atomic_write_bytes, check_writable
from qnav.learn.config import RunConfig, config_to_dict, run_config_from_dict
from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.network import Network
from qnav.learn.qlearning import TrainConfig, TrainResult
from qnav.learn.table import QTable

FORMAT = "qnav-model"
FORMAT_VERSION = 1
_TABLE_ARRAYS = ("q_keys", "q_values", "q_visits")


#: Model-file prefixes of the two networks: the one trained on the Q-table (the hybrid's) and
#: the one trained on the SCP's goal-seeking rule alone (the ANN-only planner's).
NETWORK_PREFIXES = {"network": "net_", "ann": "ann_"}


@dataclass
class Model:
    """A trained model: the Q-table, its networks, its configuration and what was recorded.

    ``network`` is trained on the converged table (the hybrid planner's); ``ann`` on the SCP's
    goal-seeking rule without Q-learning (the ANN-only planner's). ``arrays`` holds any other
    named arrays saved beside them. ``hybrid`` is the network stage's and hybrid cycles'
    configuration (the defaults for a model trained by Q-learning alone).
    """

    table: QTable
    config: TrainConfig
    meta: dict[str, Any] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    network: Network | None = None
    ann: Network | None = None
    hybrid: HybridConfig = field(default_factory=HybridConfig)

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
        "config": config_to_dict(RunConfig(model.config, model.hybrid)),
        "q_init": model.table.q_init,
        "states": len(keys),
    }
    arrays = dict(model.arrays)
    for name in arrays:
        if name in (*_TABLE_ARRAYS, "metadata") or name.startswith(tuple(NETWORK_PREFIXES.values())):
            raise ModelFileError(f"{path}: extra array name {name!r} is reserved")
    for label, prefix in NETWORK_PREFIXES.items():
        net = getattr(model, label)
        if net is not None:
            arrays.update(net.arrays(prefix))
            meta[f"{label}_rule"] = net.rule
    buf = io.BytesIO()
    np.savez_compressed(
        buf, q_keys=keys, q_values=q, q_visits=visits, metadata=np.array(json.dumps(meta)), **arrays
    )
    return atomic_write_bytes(path, buf.getvalue(), force=force, error=ModelFileError)


def load_model(path: str | os.PathLike[str]) -> Model:
    """Read a model written by :func:`save_model`."""
    p = Path(path)
    if not p.is_file():
        raise ModelFileError(f"{p}: no such file" if not p.exists() else f"{p}: is not a file")
    try:
        loaded = np.load(p, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise ModelFileError(f"{p}: not a qnav model (a single .npy array, not an .npz archive)")
        with loaded as archive:
            names = set(archive.files)
            if "metadata" not in names or not set(_TABLE_ARRAYS) <= names:
                raise ModelFileError(f"{p}: not a qnav model (no metadata or Q-table inside)")
            meta = json.loads(str(archive["metadata"]))
            arrays = {name: archive[name] for name in names}
    except QnavError:
        raise
    except (
        zipfile.BadZipFile,
        zlib.error,
        EOFError,
        OSError,
        ValueError,
        KeyError,
        zipfile.LargeZipFile,
    ) as exc:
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
        settings = run_config_from_dict(meta["config"], f"{p}: config")
    except (KeyError, QnavError) as exc:
        raise ModelFileError(f"{p}: bad configuration inside: {exc}") from None
    keys, q, visits = (arrays.pop(n) for n in _TABLE_ARRAYS)
    arrays.pop("metadata")
    if q.shape != (len(keys), 7) or visits.shape != q.shape or keys.dtype != np.int64:
        raise ModelFileError(f"{p}: Q-table arrays have inconsistent shapes")
    table = QTable.from_arrays(keys, q, visits, float(meta.get("q_init", 0.0)))
    nets: dict[str, Network | None] = {}
    for label, prefix in NETWORK_PREFIXES.items():
        rule = meta.get(f"{label}_rule")
        if rule is None:
            nets[label] = None
            continue
        try:
            nets[label] = Network.from_arrays(arrays, prefix, str(rule))
        except (KeyError, ValueError) as exc:
            raise ModelFileError(f"{p}: {label} network weights are missing or malformed ({exc})") from None
        for suffix in ("w1", "b1", "w2", "b2"):
            arrays.pop(prefix + suffix)
    return Model(table, settings.train, meta, arrays, nets["network"], nets["ann"], settings.hybrid)
