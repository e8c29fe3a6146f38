"""``import qnav`` registers ``qnav/GridNav-v0`` the way ``import minigrid`` registers MiniGrid's:
by name, without importing the environment module (nor numba, nor Gymnasium itself), and
``gym.make("qnav:qnav/GridNav-v0")`` (Gymnasium's documented way to make a third-party
environment) works. Each check runs in a fresh
interpreter: in this process an earlier test may already have imported and registered everything."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


def _fresh(code: str) -> dict:
    """Run ``code`` in a new interpreter (this one's path) and return the JSON it prints last."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("order", ["qnav, gymnasium as gym", "gymnasium as gym, qnav"])
def test_import_qnav_registers_the_environment_without_loading_it(order):
    """Either import order: qnav first registers as Gymnasium is imported, Gymnasium first at once."""
    out = _fresh(
        f"import json, sys\nimport {order}\n"
        "spec = gym.registry.get('qnav/GridNav-v0')\n"
        "print(json.dumps({'registered': spec is not None, 'entry': spec and spec.entry_point,\n"
        "  'env_module': 'qnav.env.gridnav' in sys.modules, 'numba': 'numba' in sys.modules}))"
    )
    assert out["registered"] and out["entry"] == "qnav.env.gridnav:GridNavEnv"
    assert not out["env_module"] and not out["numba"]


def test_import_qnav_does_not_import_gymnasium_itself():
    """Reading a map needs no Gymnasium (and ``qnav --help`` starts without it): registering
    waits for the program's own ``import gymnasium``, and leaves its loader as it was."""
    out = _fresh(
        "import json, sys, importlib.util\n"
        "import qnav\n"
        "loaded = 'gymnasium' in sys.modules\n"
        "import gymnasium\n"
        "print(json.dumps({'found': importlib.util.find_spec('gymnasium') is not None, 'loaded': loaded,\n"
        "  'loader_patched': 'exec_module' in vars(gymnasium.__loader__),\n"
        "  'finder_left': any(type(f).__module__ == 'qnav._register' for f in sys.meta_path)}))"
    )
    assert out == {"found": True, "loaded": False, "loader_patched": False, "finder_left": False}


def test_registration_is_skipped_quietly_when_gymnasium_is_missing():
    out = _fresh(
        "import json, sys\n"
        "sys.modules['gymnasium'] = None  # as if not installed: find_spec raises, import fails\n"
        "import importlib.util\n"
        "real = importlib.util.find_spec\n"
        "importlib.util.find_spec = lambda name, *a: None if name == 'gymnasium' else real(name, *a)\n"
        "import qnav\n"
        "from qnav._register import register_envs\n"
        "print(json.dumps({'registered': register_envs(), 'map': qnav.load_map('builtin:arena').shape}))"
    )
    assert out["registered"] is False and len(out["map"]) == 2


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["qnav:qnav/GridNav-v0", "qnav/GridNav-v0"])
def test_gym_make_works_in_a_fresh_interpreter(env_id):
    """Made, not stepped: stepping compiles numba (tested in-process by test_gridnav*.py)."""
    out = _fresh(
        "import json, gymnasium as gym\n"
        + ("" if env_id.startswith("qnav:") else "import qnav\n")
        + f"env = gym.make({env_id!r}, map='builtin:four-rooms')\n"
        "from qnav.env import GridNavEnv\n"
        "print(json.dumps({'obs': list(env.observation_space.shape), 'actions': int(env.action_space.n),\n"
        "  'id': env.spec.id, 'ours': isinstance(env.unwrapped, GridNavEnv)}))\n"
        "env.close()"
    )
    assert out == {"obs": [28], "actions": 7, "id": "qnav/GridNav-v0", "ours": True}
