"""The shipped general policy, ``builtin:general``: it loads by name, it is what its recipe says,
and the recipe run again on this machine gives it back."""

from __future__ import annotations

import numpy as np
import pytest

from qnav.cli.main import main
from qnav.errors import ModelFileError
from qnav.learn.model import BUILTIN_MODELS, builtin_model_path, load_model
from qnav.learn.presets import preset


def test_builtin_general_loads_and_is_the_general_preset() -> None:
    model = load_model("builtin:general")
    general = preset("general")
    assert model.meta["preset"] == "general" and model.meta["seed"] == 0
    for key, value in general.state.items():
        got = getattr(model.config.state, key)
        assert (tuple(got) if isinstance(got, tuple) else got) == value
    for key, value in general.reward.items():
        assert getattr(model.config.reward, key) == value
    assert model.network is not None  # global-local and the hybrid can drive it
    assert len(model.table) > 1000
    assert builtin_model_path("general").name == BUILTIN_MODELS["general"][0]


def test_an_unknown_builtin_model_is_refused_naming_the_known_ones() -> None:
    with pytest.raises(ModelFileError, match="builtin:general"):
        load_model("builtin:nope")


@pytest.mark.slow
def test_the_recipe_gives_the_shipped_model_back(tmp_path) -> None:
    """``qnav train --preset general --seed 0`` again: the Q-table exactly, the network's weights
    to 1e-6 (the fit's matrix products go through BLAS, whose kernels differ between processors in
    the last bits; the table's training is compiled scalar code, the same everywhere)."""
    out = tmp_path / "general.npz"
    assert main(["-q", "train", "--preset", "general", "--seed", "0", "--out", str(out)]) == 0
    shipped, again = load_model("builtin:general"), load_model(out)
    for a, b in zip(shipped.table.export(), again.table.export(), strict=True):
        np.testing.assert_array_equal(a, b)
    for name in ("w1", "b1", "w2", "b2"):
        np.testing.assert_allclose(
            getattr(shipped.network, name), getattr(again.network, name), rtol=1e-6, atol=1e-9
        )
