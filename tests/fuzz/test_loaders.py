"""Property tests over bytes for every loader: random bytes, and real files mutated (bytes
flipped, inserted, deleted, the file cut short), written to a file and read back.

A loader must return a valid result or raise a :class:`~qnav.errors.QnavError`: never another
exception, never a hang. Each example runs under an alarm of :data:`HANG_SECONDS` (a hang
fails the test instead of stopping the run) and hypothesis's ``deadline``. The run is bounded
(:data:`EXAMPLES` per loader) so the set stays within ``make test``'s budget (about 20 s).
"""

from __future__ import annotations

import functools
import io
import shutil
import signal
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from qnav.bench.suite.schema import load_suite
from qnav.errors import QnavError
from qnav.learn.config import load_run_config
from qnav.learn.model import Model, load_model, save_model
from qnav.learn.qlearning import TrainConfig
from qnav.learn.table import QTable
from qnav.world.ascii import read_ascii
from qnav.world.bag import read_mcap
from qnav.world.grid import Grid
from qnav.world.image import read_image
from qnav.world.load import load_map
from qnav.world.movingai import read_map, read_scen
from qnav.world.pgm import read_pnm
from qnav.world.ros import read_ros

from ..bags import grid_message, write_bag

#: Examples per loader (random bytes and mutations together).
EXAMPLES = 100
#: Seconds one example may take before it counts as a hang.
HANG_SECONDS = 5
DATA = Path(str(resources.files("qnav") / "world" / "data"))

FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=2000,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@contextmanager
def alarm(seconds: int) -> Iterator[None]:
    """Raise :class:`TimeoutError` in this (main) thread after ``seconds``."""

    def fire(signum: int, frame: object) -> None:
        raise TimeoutError(f"loader still running after {seconds} s: a hang")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@st.composite
def mutated(draw: st.DrawFn, seed: bytes) -> bytes:
    """``seed`` with a few random edits: flips, inserted bytes, deleted runs, or cut short."""
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["flip", "insert", "delete", "truncate", "digits", "nest"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[at] = draw(st.integers(0, 255))
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[at : at + draw(st.integers(1, 32))]
        elif op == "truncate":
            del data[at:]
        elif op == "digits":  # a number grown absurd: sizes, counts, shapes
            data[at:at] = draw(st.sampled_from([b"9999999999", b"-1", b"nan", b"1e308", b"0"]))
        elif op == "nest":  # brackets deeper than a recursive parser can follow
            data[at:at] = draw(st.sampled_from([b"[", b"{a: ", b"a = ["])) * 20000
    return bytes(data)


def inputs(seed: bytes, max_size: int = 512) -> st.SearchStrategy[bytes]:
    return st.one_of(st.binary(max_size=max_size), mutated(seed))


def check(loader: Callable[[Path], object], path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` and load it: a result or a QnavError, within the alarm."""
    path.write_bytes(data)
    with alarm(HANG_SECONDS):
        try:
            result = loader(path)
        except QnavError as exc:
            assert str(exc) and "\n" not in str(exc).strip()
            return
    if isinstance(result, Grid):
        assert result.free.dtype == bool and result.free.ndim == 2 and min(result.free.shape) >= 1


@pytest.fixture(scope="module")
def folder() -> Iterator[Path]:
    with tempfile.TemporaryDirectory(prefix="qnav-fuzz-") as name:
        yield Path(name)


def _png() -> bytes:
    buf = io.BytesIO()
    Image.fromarray((np.arange(48).reshape(6, 8) * 5).astype(np.uint8)).save(buf, "PNG")
    return buf.getvalue()


@functools.cache
def _model(compressed: bool = True) -> bytes:
    """A small real model file; uncompressed, its ``.npy`` headers lie open to the mutations."""
    folder = Path(tempfile.mkdtemp(prefix="qnav-fuzz-model-"))
    keys = np.array([3, 17, 40], dtype=np.int64)
    q = np.linspace(-1.0, 1.0, 21).reshape(3, 7)
    table = QTable.from_arrays(keys, q, np.ones((3, 7), dtype=np.int64))
    path = save_model(Model(table, TrainConfig()), folder / "seed.npz", force=True)
    data = path.read_bytes()
    if not compressed:
        buf = io.BytesIO()
        with np.load(path) as archive:
            np.savez(buf, **{name: archive[name] for name in archive.files})
        data = buf.getvalue()
    shutil.rmtree(folder)
    return data


@functools.cache
def _bag(compression: str) -> bytes:
    """A small bag written by the mcap libraries: a 6x5 grid of every kind of cell on /map and a
    Point topic; without CRCs, so that mutations reach the records and the grid's bytes."""
    from mcap.writer import CompressionType

    folder = Path(tempfile.mkdtemp(prefix="qnav-fuzz-bag-"))
    values = np.array([0, 100, -1, 50, 25, 65] * 5, dtype=np.int8).reshape(5, 6)
    message = grid_message(values, resolution=0.1, origin=(1.0, 2.0, 0.5))
    path = write_bag(
        folder / "seed.mcap",
        [("/map", message, 5), ("/map", message, 9)],
        points=[("/odom", 1)],
        compression=CompressionType[compression],
        crcs=False,
    )
    data = path.read_bytes()
    shutil.rmtree(folder)
    return data


MOVINGAI = (DATA / "movingai" / "empty-16-16.map").read_bytes()
SCEN = b"".join((DATA / "movingai" / "empty-16-16-even-10.scen").read_bytes().splitlines(True)[:12])
ROS_YAML = (DATA / "ros" / "TenByTen.yaml").read_bytes()
PGM = (DATA / "ros" / "TenByTen.pgm").read_bytes()
ASCII = (DATA / "ascii" / "corridor.txt").read_bytes()
SUITE = Path(str(resources.files("qnav") / "bench" / "suites" / "smoke.toml")).read_bytes()
CONFIG = (
    b'[state]\nencoder = "paper"\n\n[reward]\ngoal_bonus = 20\n\n[learning]\nepisodes = 30\nepsilon = 0.25\n'
)


@FUZZ
@given(data=inputs(MOVINGAI))
def test_movingai_map(folder: Path, data: bytes) -> None:
    check(read_map, folder / "m.map", data)


@FUZZ
@given(data=inputs(SCEN))
def test_scen(folder: Path, data: bytes) -> None:
    check(read_scen, folder / "s.scen", data)


@FUZZ
@given(data=inputs(ROS_YAML))
def test_ros_yaml(folder: Path, data: bytes) -> None:
    (folder / "TenByTen.pgm").write_bytes(PGM)
    check(read_ros, folder / "r.yaml", data)


@FUZZ
@given(data=inputs(PGM))
def test_pgm(folder: Path, data: bytes) -> None:
    check(read_pnm, folder / "p.pgm", data)


@FUZZ
@given(data=inputs(_png()))
def test_image(folder: Path, data: bytes) -> None:
    check(read_image, folder / "i.png", data)


@FUZZ
@given(data=inputs(ASCII))
def test_ascii(folder: Path, data: bytes) -> None:
    check(read_ascii, folder / "a.txt", data)


@FUZZ
@given(data=st.data())
def test_mcap_bag(folder: Path, data: st.DataObject) -> None:
    check(read_mcap, folder / "b.mcap", data.draw(inputs(_bag("NONE"), max_size=1024)))


@FUZZ
@given(data=st.data())
def test_mcap_bag_compressed(folder: Path, data: st.DataObject) -> None:
    check(read_mcap, folder / "z.mcap", data.draw(mutated(_bag("ZSTD"))))


@FUZZ
@given(data=inputs(MOVINGAI))
def test_sniffed_map_without_suffix(folder: Path, data: bytes) -> None:
    check(lambda p: load_map(str(p)), folder / "nosuffix", data)


@FUZZ
@given(data=st.data())
def test_model(folder: Path, data: st.DataObject) -> None:
    seed = _model()
    check(load_model, folder / "model.npz", data.draw(inputs(seed, max_size=2048)))


@FUZZ
@given(data=st.data())
def test_model_uncompressed(folder: Path, data: st.DataObject) -> None:
    seed = _model(compressed=False)
    check(load_model, folder / "model.npz", data.draw(mutated(seed)))


@FUZZ
@given(data=inputs(SUITE))
def test_suite_toml(folder: Path, data: bytes) -> None:
    check(lambda p: load_suite(str(p)), folder / "suite.toml", data)


@FUZZ
@given(data=inputs(CONFIG))
def test_config_toml(folder: Path, data: bytes) -> None:
    check(load_run_config, folder / "config.toml", data)
