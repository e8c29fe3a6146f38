"""``qnav/GridNav-v0`` as Gymnasium and Stable-Baselines3 users meet it: the mask through
``gym.make``'s wrappers, one mask dtype, the ``human`` window under a non-interactive backend,
the docstring's tables, and MaskablePPO training on a made environment (the ``rl`` extra)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

from qnav.env import ENV_ID, GridNavEnv
from qnav.robot import Action, Heading
from qnav.world.ascii import parse_ascii
from qnav.world.generators.random_field import random_field

ROOM = parse_ascii(
    """
.....
.#...
.....
"""
)


def test_the_mask_is_found_through_the_wrappers_and_has_one_dtype():
    env = gym.make(ENV_ID, map="builtin:four-rooms")
    assert isinstance(env, gym.Wrapper)  # gym.make wraps: attributes are not forwarded
    _, info = env.reset(seed=4)
    by_wrapper = env.get_wrapper_attr("action_masks")()
    by_unwrapped = env.unwrapped.action_masks()
    assert by_wrapper.dtype == by_unwrapped.dtype == info["action_mask"].dtype == np.bool_
    assert by_wrapper.shape == (7,)
    assert np.array_equal(by_wrapper, info["action_mask"]) and np.array_equal(by_unwrapped, by_wrapper)
    for _ in range(40):
        action = int(np.flatnonzero(info["action_mask"])[0])
        _, _, terminated, truncated, info = env.step(action)
        assert np.array_equal(env.get_wrapper_attr("action_masks")(), info["action_mask"])
        if terminated or truncated:
            _, info = env.reset()


def test_human_mode_draws_a_figure_silently_under_agg():
    import matplotlib
    import matplotlib.pyplot as plt

    before = matplotlib.get_backend()
    plt.switch_backend("agg")
    try:
        env = gym.make(ENV_ID, map=ROOM, render_mode="human")
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no "non-interactive, cannot be shown" warning
            env.reset(options={"start": (0, 2), "goal": (4, 0), "heading": Heading.NORTH})
            view = env.unwrapped._human
            assert view is not None and view.figure is not None
            assert not plt.get_fignums()  # drawn without pyplot's global figures
            first = np.asarray(view._image.get_array()).copy()
            assert first.shape == (3 * 12, 5 * 12, 3)
            assert tuple(first[2 * 12, 0]) == (230, 40, 40)  # the robot at (0, 2)
            env.step(Action.FORWARD)  # drawn by step itself
            frame = np.asarray(view._image.get_array())
            assert tuple(frame[1 * 12, 0]) == (230, 40, 40)  # now at (0, 1)
            assert tuple(frame[2 * 12, 0]) == (150, 190, 255)  # its trail
            assert env.render() is None
            env.close()
            assert view.figure is None
    finally:
        plt.switch_backend(before)


def test_the_docstring_has_the_toy_text_sections():
    doc = GridNavEnv.__doc__ or ""
    for heading in (
        "## Description",
        "## Action Space",
        "## Observation Space",
        "## Rewards",
        "## Starting State",
        "## Episode End",
        "## Information",
        "## Arguments",
    ):
        assert heading in doc
    for name in Action:
        assert f"{int(name)}    {name.name.lower()}" in doc  # one row per action


@pytest.mark.slow
def test_maskable_ppo_trains_on_gym_make_with_no_wrapper():
    """The ``rl`` extra: MaskablePPO finds the mask itself on a made (wrapped) environment, and
    a short training run only ever takes actions the SCP allows."""
    torch = pytest.importorskip("torch")
    sb3_contrib = pytest.importorskip("sb3_contrib")
    from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported
    from stable_baselines3.common.env_util import make_vec_env

    grid = random_field(12, 12, 0.2, seed=5, single_component=True)
    env = gym.make(ENV_ID, map=grid)
    assert is_masking_supported(env)
    vec = make_vec_env(ENV_ID, n_envs=2, seed=1, env_kwargs={"map": grid})
    assert get_action_masks(vec).shape == (2, 7)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # on a shared 2-core machine more threads only contend (85 s against 6)
    try:
        model = sb3_contrib.MaskablePPO("MlpPolicy", vec, n_steps=256, batch_size=128, seed=0, device="cpu")
        model.learn(total_timesteps=3000)
    finally:
        torch.set_num_threads(threads)
    assert model.num_timesteps >= 3000
    obs, info = env.reset(seed=7)
    collisions = 0
    for _ in range(200):
        action, _ = model.predict(obs, action_masks=info["action_mask"], deterministic=True)
        assert info["action_mask"][int(action)]
        obs, _, terminated, truncated, info = env.step(int(action))
        collisions += info["collision"]
        if terminated or truncated:
            obs, info = env.reset()
    assert collisions == 0  # the mask is the SCP: no masked agent can collide
