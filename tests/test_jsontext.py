"""qnav's JSON is strict JSON: no ``NaN`` or ``Infinity``, whatever the numbers hold."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from qnav.cli.main import main
from qnav.fileio.jsontext import finite_or_none, json_text

leaves = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5)
values = st.recursive(
    leaves, lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=4), kids, max_size=4)
)


def _strict(text: str) -> object:
    def refuse(constant: str) -> None:
        raise AssertionError(f"{constant} in {text!r}")

    return json.loads(text, parse_constant=refuse)


@given(values)
def test_any_value_gives_strict_json_with_its_finite_numbers_kept(value):
    back = _strict(json_text(value, indent=2))
    assert back == json.loads(json.dumps(finite_or_none(value)))


def test_non_finite_floats_and_numpy_scalars_become_null_or_numbers():
    value = {"lo": math.nan, "hi": math.inf, "n": np.float64(1.5), "k": np.int64(3), "t": (1.0, -math.inf)}
    assert _strict(json_text(value)) == {"lo": None, "hi": None, "n": 1.5, "k": 3, "t": [1.0, None]}


def test_a_failed_plan_prints_strict_json(tmp_path, capsys):
    walled = tmp_path / "walled.txt"
    walled.write_text("..#..\n..#..\n..#..\n")  # the goal is behind a wall: no length to give
    args = ["plan", "--map", str(walled), "--start", "0,0", "--goal", "4,0", "--planner", "astar", "--json"]
    code = main(args)
    out = _strict(capsys.readouterr().out)
    assert isinstance(out, dict) and out["success"] is False and out["length"] is None
    assert code in (0, 1)
