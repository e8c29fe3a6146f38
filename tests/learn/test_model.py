"""Model files: a faithful round trip, no silent overwrite, and one-line errors for bad files."""

from __future__ import annotations

import dataclasses
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

from qnav.errors import ModelFileError
from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.model import FORMAT, FORMAT_VERSION, Model, load_model, save_model
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig, TrainResult, train
from qnav.learn.reward import RewardConfig
from qnav.learn.state import StateConfig
from qnav.world.load import load_map

CONFIG = TrainConfig(
    state=StateConfig(encoder="paper-heading", distance_edges=(1.5, 3, 6, 12, 30)),
    reward=RewardConfig(turn_cost=0.5, shaping="difference"),
    learning=QLearningConfig(episodes=300, epsilon=0.3, max_steps=100, q_init=0.5),
)


@pytest.fixture(scope="module")
def trained() -> TrainResult:
    return train(load_map("builtin:paper-20x20"), CONFIG, seed=3)


@pytest.fixture
def saved(trained: TrainResult, tmp_path: Path) -> Path:
    return save_model(Model.from_training(trained), tmp_path / "m.npz")


def test_round_trip(trained: TrainResult, saved: Path):
    model = load_model(saved)
    for a, b in zip(model.table.export(), trained.table.export(), strict=True):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    assert model.config == CONFIG
    assert model.hybrid == HybridConfig()  # trained by Q-learning alone: the defaults
    assert model.table.q_init == 0.5
    grid = load_map("builtin:paper-20x20")
    assert model.meta["maps"] == [
        {
            "name": "paper-20x20",
            "source": "builtin:paper-20x20",
            "sha256": grid.digest(),
            "width": 20,
            "height": 20,
        }
    ]
    assert len(model.meta["maps"][0]["sha256"]) == 64
    assert model.meta["seed"] == 3
    assert model.meta["format"] == FORMAT and model.meta["format_version"] == FORMAT_VERSION
    assert model.meta["states"] == trained.states
    assert model.meta["training"]["episodes"] == trained.episodes
    # The table still answers by key after the trip.
    key = int(trained.table.export()[0][17])
    assert np.array_equal(model.table.values(key), trained.table.values(key))


def test_the_file_needs_no_pickle(saved: Path):
    with np.load(saved, allow_pickle=False) as archive:
        assert set(archive.files) == {"q_keys", "q_values", "q_visits", "metadata"}
        assert archive["metadata"].dtype.kind == "U"
        assert archive["q_keys"].dtype == np.int64 and archive["q_values"].shape[1] == 7
        meta = json.loads(str(archive["metadata"]))
    assert meta["config"]["state"]["encoder"] == "paper-heading"


def test_extra_arrays_round_trip(trained: TrainResult, tmp_path: Path):
    weights = np.arange(12.0).reshape(3, 4)
    model = Model(table=trained.table, config=trained.config, meta={"note": "x"}, arrays={"w1": weights})
    loaded = load_model(save_model(model, tmp_path / "net.npz"))
    assert np.array_equal(loaded.arrays["w1"], weights) and set(loaded.arrays) == {"w1"}
    assert loaded.meta["note"] == "x"
    with pytest.raises(ModelFileError, match="reserved"):
        save_model(
            Model(table=trained.table, config=trained.config, arrays={"q_keys": weights}),
            tmp_path / "bad.npz",
        )
    assert not (tmp_path / "bad.npz").exists()


def test_no_overwrite_without_force(trained: TrainResult, saved: Path):
    before = saved.read_bytes()
    small = train(load_map("builtin:corridor"), TrainConfig(learning=QLearningConfig(episodes=20)), seed=1)
    with pytest.raises(ModelFileError, match="exists") as info:
        save_model(Model.from_training(small), saved)
    assert str(saved) in str(info.value)
    assert saved.read_bytes() == before
    save_model(Model.from_training(small), saved, force=True)
    assert load_model(saved).meta["states"] == small.states != trained.states
    assert [p.name for p in saved.parent.iterdir()] == ["m.npz"]  # no temporary file left behind


def test_the_hybrid_configuration_round_trips_and_old_files_read_with_defaults(
    trained: TrainResult, tmp_path: Path
):
    hybrid = HybridConfig(max_cycles=3, network=NetworkConfig(rule="backprop", hidden=6))
    path = save_model(dataclasses.replace(Model.from_training(trained), hybrid=hybrid), tmp_path / "h.npz")
    model = load_model(path)
    assert model.hybrid == hybrid and model.config == CONFIG
    with np.load(path, allow_pickle=False) as archive:
        meta = json.loads(str(archive["metadata"]))
    assert meta["config"]["network"]["hidden"] == 6 and meta["config"]["hybrid"]["max_cycles"] == 3
    # A file written before [network] and [hybrid] were saved: the defaults.
    old = {k: v for k, v in meta["config"].items() if k in ("state", "reward", "learning")}
    again = load_model(_rewrite(path, tmp_path / "old.npz", config=old))
    assert again.hybrid == HybridConfig() and again.config == CONFIG


def _rewrite(path: Path, target: Path, **changes: object) -> Path:
    """``path`` saved again as ``target`` with some metadata fields changed."""
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    meta = json.loads(str(arrays["metadata"]))
    meta.update(changes)
    arrays["metadata"] = np.array(json.dumps(meta))
    np.savez(target, **arrays)
    return target


def _npy_bytes() -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.arange(5))
    return buf.getvalue()


@pytest.mark.parametrize(
    ("make", "fault"),
    [
        (lambda p, t: t.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]), "truncated or not an .npz"),
        (lambda p, t: t.write_bytes(b""), "truncated or not an .npz"),
        (lambda p, t: t.write_bytes(np.random.default_rng(1).bytes(4000)), "not a readable qnav model"),
        (lambda p, t: np.savez(t, a=np.arange(3), b=np.ones(2)), "no metadata or Q-table"),
        (lambda p, t: t.write_bytes(_npy_bytes()), "not a qnav model"),
        (lambda p, t: _rewrite(p, t, format_version=99), "version 99 is newer"),
        (lambda p, t: _rewrite(p, t, format="something-else"), "format 'something-else'"),
        (lambda p, t: _rewrite(p, t, config={"learning": {"episodes": "many"}}), "episodes"),
        (lambda p, t: t.mkdir(), "is not a file"),
        (lambda p, t: None, "no such file"),
    ],
    ids=[
        "truncated",
        "empty",
        "random-bytes",
        "foreign-npz",
        "npy",
        "version-99",
        "format",
        "config",
        "dir",
        "missing",
    ],
)
def test_bad_model_files_are_one_line_errors(saved: Path, make, fault):
    target = saved.parent / "bad.npz"
    make(saved, target)
    with pytest.raises(ModelFileError, match=re.escape(fault)) as info:
        load_model(target)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(target))


def test_corrupted_compressed_data_is_a_model_file_error(saved: Path):
    data = bytearray(saved.read_bytes())
    for i in range(200, 400):  # inside the first member's compressed bytes
        data[i] ^= 0x55
    target = saved.parent / "corrupt.npz"
    target.write_bytes(bytes(data))
    with pytest.raises(ModelFileError, match=r"corrupt\.npz: not a readable qnav model") as info:
        load_model(target)
    assert "\n" not in str(info.value)
