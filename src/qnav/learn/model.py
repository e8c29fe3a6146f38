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
import math
import os
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from qnav._version import __version__
from qnav.errors import ModelFileError, QnavError
from qnav.fileio.reading import read_bytes
from qnav.fileio.writing import atomic_write_bytes, check_writable
from qnav.learn.config import RunConfig, config_to_dict, run_config_from_dict
from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.network import Network
from qnav.learn.qlearning import TrainConfig, TrainResult
from qnav.learn.table import QTable
from qnav.world.grid import Grid

FORMAT = "qnav-model"
FORMAT_VERSION = 1
_TABLE_ARRAYS = ("q_keys", "q_values", "q_visits")

#: Model files larger than this are refused before reading.
MAX_MODEL_BYTES = 1 << 30
#: The most bytes all of a model's arrays may hold once decompressed (each member's header is
#: checked against this, and against the member's own size, before anything is allocated).
MAX_MODEL_ARRAY_BYTES = 1 << 31
#: The most states a model's Q-table may hold.
MAX_MODEL_STATES = 1 << 26
#: Exclusive upper bound of the keys of each key-packed encoder (``full`` keys depend on the map).
_KEY_BOUNDS = {"paper": 1 << 32, "paper-heading": 1 << 35, "ego": 1 << 32, "ego-near": 1 << 32}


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
        else:  # a model read with a network and saved without: its record of one goes too
            meta.pop(f"{label}_rule", None)
    buf = io.BytesIO()
    np.savez_compressed(
        buf, q_keys=keys, q_values=q, q_visits=visits, metadata=np.array(json.dumps(meta)), **arrays
    )
    return atomic_write_bytes(path, buf.getvalue(), force=force, error=ModelFileError)


#: Models shipped inside the package, by the name that ``builtin:NAME`` gives them, with the
#: file under ``qnav/learn/models/`` and how it was made (docs/method.md, "Presets").
BUILTIN_MODELS = {
    "general": (
        "general.npz",
        "qnav train --preset general --seed 0: the general-purpose policy, trained on generated maps",
    ),
}
BUILTIN_PREFIX = "builtin:"


def builtin_model_path(name: str) -> Path:
    """The file of the shipped model ``name`` (as in ``builtin:NAME``); an unknown name raises
    :class:`ModelFileError` listing the known ones."""
    if name not in BUILTIN_MODELS:
        known = ", ".join(BUILTIN_PREFIX + n for n in BUILTIN_MODELS)
        raise ModelFileError(f"--model: no built-in model {BUILTIN_PREFIX + name!r}; known: {known}")
    return Path(__file__).parent / "models" / BUILTIN_MODELS[name][0]


def load_model(path: str | os.PathLike[str]) -> Model:
    """Read a model written by :func:`save_model`, or a shipped one named ``builtin:NAME``
    (:data:`BUILTIN_MODELS`)."""
    if isinstance(path, str) and path.startswith(BUILTIN_PREFIX):
        path = builtin_model_path(path[len(BUILTIN_PREFIX) :])
    p = Path(path)
    data = read_bytes(p, ModelFileError, MAX_MODEL_BYTES)
    if data.startswith(b"\x93NUMPY"):
        raise ModelFileError(f"{p}: not a qnav model (a single .npy array, not an .npz archive)")
    try:
        _check_members(data, p)
        loaded = np.load(io.BytesIO(data), allow_pickle=False)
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
        TypeError,
        UnicodeDecodeError,
        RecursionError,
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
    if keys.ndim != 1 or q.shape != (len(keys), 7) or visits.shape != q.shape or keys.dtype != np.int64:
        raise ModelFileError(f"{p}: Q-table arrays have inconsistent shapes")
    _check_table(keys, q, visits, meta, settings.train.state.encoder, p)
    table = QTable.from_arrays(keys, q, visits, float(meta.get("q_init", 0.0)))
    nets: dict[str, Network | None] = {}
    for label, prefix in NETWORK_PREFIXES.items():
        rule = meta.get(f"{label}_rule")
        if rule is None:
            nets[label] = None
            continue
        weights = [arrays.get(prefix + suffix) for suffix in ("w1", "b1", "w2", "b2")]
        if any(w is not None and (w.dtype.kind != "f" or not np.isfinite(w).all()) for w in weights):
            raise ModelFileError(f"{p}: {label} network weights must be finite floats")
        try:
            nets[label] = Network.from_arrays(arrays, prefix, str(rule))
        except (KeyError, ValueError, IndexError, TypeError) as exc:
            raise ModelFileError(f"{p}: {label} network weights are missing or malformed ({exc})") from None
        for suffix in ("w1", "b1", "w2", "b2"):
            arrays.pop(prefix + suffix)
    return Model(table, settings.train, meta, arrays, nets["network"], nets["ann"], settings.hybrid)


def _check_members(data: bytes, p: Path) -> None:
    """Refuse an archive whose arrays would be absurd, from the ``.npy`` headers alone.

    Each member's header (shape and dtype) must describe no more bytes than the member holds
    uncompressed, and all of them together at most :data:`MAX_MODEL_ARRAY_BYTES`; object arrays
    are refused. Nothing but the headers is decompressed here.
    """
    total = 0
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        members = archive.infolist()
        if sum(m.file_size for m in members) > MAX_MODEL_ARRAY_BYTES:
            raise ModelFileError(
                f"{p}: archive unpacks to more than the limit of {MAX_MODEL_ARRAY_BYTES} bytes"
            )
        for member in members:
            with archive.open(member) as fh:
                version = np.lib.format.read_magic(fh)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                else:
                    shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
                header = fh.tell()
            if dtype.hasobject:
                raise ModelFileError(f"{p}: member {member.filename} holds Python objects")
            size = math.prod(shape) * dtype.itemsize
            if size > member.file_size - header:
                raise ModelFileError(
                    f"{p}: member {member.filename} claims shape {shape} of {dtype}, more than its "
                    f"{member.file_size} bytes"
                )
            total += size
    if total > MAX_MODEL_ARRAY_BYTES:
        raise ModelFileError(f"{p}: arrays hold more than the limit of {MAX_MODEL_ARRAY_BYTES} bytes")


def key_bound(encoder: str, meta: dict[str, Any]) -> int | None:
    """The exclusive upper bound of a model's state keys, or ``None`` if not known.

    ``full`` keys are ``((goal * cells) + cell) * 8 + heading`` for the training maps' cells.
    """
    if encoder in _KEY_BOUNDS:
        return _KEY_BOUNDS[encoder]
    cells = [
        int(m["width"]) * int(m["height"])
        for m in meta.get("maps") or []
        if isinstance(m, dict) and isinstance(m.get("width"), int) and isinstance(m.get("height"), int)
    ]
    return max(cells) ** 2 * 8 if cells else None


def _check_table(
    keys: np.ndarray, q: np.ndarray, visits: np.ndarray, meta: dict[str, Any], encoder: str, p: Path
) -> None:
    """Refuse a Q-table that would load but plan wrongly: NaN or infinite values, negative
    visit counts, repeated keys, keys outside the encoder's range, too many states."""
    if len(keys) > MAX_MODEL_STATES:
        raise ModelFileError(f"{p}: {len(keys)} states, more than the limit of {MAX_MODEL_STATES}")
    if q.dtype.kind != "f" or not np.isfinite(q).all():
        raise ModelFileError(f"{p}: Q-values must be finite floats (found NaN, infinity or another type)")
    if visits.dtype.kind not in "iu" or (visits < 0).any():
        raise ModelFileError(f"{p}: visit counts must be integers >= 0")
    if len(np.unique(keys)) != len(keys):
        raise ModelFileError(f"{p}: the Q-table holds the same state key twice")
    bound = key_bound(encoder, meta)
    if len(keys) and (int(keys.min()) < 0 or (bound is not None and int(keys.max()) >= bound)):
        raise ModelFileError(
            f"{p}: state keys outside the {encoder} encoder's range 0..{'inf' if bound is None else bound}"
        )
    q_init = meta.get("q_init", 0.0)
    if isinstance(q_init, bool) or not isinstance(q_init, (int, float)) or not math.isfinite(q_init):
        raise ModelFileError(f"{p}: q_init must be a finite number, got {q_init!r}")


def check_model_fits(model: Model, grid: Grid, where: str = "--model") -> None:
    """Refuse to plan on ``grid`` with a ``full``-encoder model keyed on maps of another size.

    A ``full`` key counts cells row by row, so on a map of another size every key names another
    cell: the table would be read as if it were meant for this map, and be wrong.
    """
    if model.config.state.encoder != "full":
        return
    sizes = {(m.get("width"), m.get("height")) for m in model.meta.get("maps") or [] if isinstance(m, dict)}
    if not sizes or (None, None) in sizes:
        raise ModelFileError(f"{where}: a 'full'-encoder model that does not record its map's size")
    if (grid.width, grid.height) not in sizes:
        trained = ", ".join(f"{w}x{h}" for w, h in sorted(sizes, key=str))
        raise ModelFileError(
            f"{where}: the model's 'full' keys are cells of a {trained} map; the map {grid.name} is "
            f"{grid.width}x{grid.height} (train a model on it, or use the paper encoder)"
        )
