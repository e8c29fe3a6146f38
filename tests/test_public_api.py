"""The package root is the public API: every name in ``qnav.__all__`` resolves, lazily, and
``import qnav`` stays cheap (none of numba, matplotlib, Gymnasium or SciPy)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import qnav

HEAVY = ("numba", "matplotlib", "gymnasium", "scipy")


def _fresh(code: str) -> str:
    """``code``'s stdout, run in a fresh interpreter (nothing imported before it)."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout


def test_importing_qnav_loads_no_heavy_dependency_and_no_lazy_module():
    out = _fresh(
        "import json, sys, qnav\n"
        f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('qnav'))))"
    )
    heavy, loaded = (json.loads(line) for line in out.splitlines())
    assert heavy == []
    assert loaded == ["qnav", "qnav._register", "qnav._version", "qnav.errors"]


def test_every_name_in_all_resolves_in_a_fresh_interpreter():
    out = _fresh(
        "import json, qnav\nprint(json.dumps({n: type(getattr(qnav, n)).__name__ for n in qnav.__all__}))"
    )
    kinds = json.loads(out)
    assert set(kinds) == set(qnav.__all__)
    assert kinds["load_map"] == kinds["run_pipeline"] == kinds["make_planner"] == "function"
    assert kinds["Grid"] == kinds["TrainSettings"] == kinds["PlanResult"] == "type"


@pytest.mark.parametrize("name", qnav.__all__)
def test_each_root_name_is_the_object_of_its_home_module(name):
    import importlib

    value = getattr(qnav, name)
    where = qnav._LAZY.get(name)
    if where is None:  # the eager names: the errors and the version
        assert name in vars(qnav)
        return
    module, _, attribute = where.partition(":")
    assert value is getattr(importlib.import_module(module), attribute or name)


def test_all_lists_exactly_the_eager_and_the_lazy_names():
    errors = {"ArgumentError", "InvalidPose", "MapFormatError", "ModelFileError", "QnavError"}
    errors.add("ScenarioError")
    assert set(qnav.__all__) == {"__version__"} | errors | set(qnav._LAZY)
    assert all(issubclass(getattr(qnav, n), qnav.QnavError) for n in errors)
    assert len(qnav.__all__) == len(set(qnav.__all__))
    assert set(qnav.__all__) <= set(dir(qnav))


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        qnav.not_a_name  # noqa: B018
    assert not hasattr(qnav, "evaluate_planners")
