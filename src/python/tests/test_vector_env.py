"""VectorEnv: the Gymnasium 1.x VectorEnv interface, next-step autoreset,
seeding and errors."""

import numpy as np
import pytest

import pathfollow
from pathfollow import _gym


def test_spaces_and_shapes():
    vec = pathfollow.VectorEnv(8)
    assert vec.num_envs == 8
    assert vec.single_observation_space.shape == (77,) and vec.single_observation_space.dtype == np.float32
    assert vec.single_action_space.shape == (2,)
    assert vec.observation_space.shape == (8, 77) and vec.action_space.shape == (8, 2)
    assert vec.metadata["autoreset_mode"] == _gym.NEXT_STEP
    obs, infos = vec.reset(seed=0)
    assert obs.shape == (8, 77) and obs.dtype == np.float32 and obs in vec.observation_space
    obs, rewards, terms, truncs, infos = vec.step(vec.action_space.sample())
    assert obs.shape == (8, 77) and rewards.dtype == np.float64 and rewards.shape == (8,)
    assert terms.dtype == np.bool_ and truncs.dtype == np.bool_
    for key in ("cte", "v_ref", "s", "progress", "end_reason", "path_seed"):
        assert infos[key].shape == (8,) and infos["_" + key].all()


def test_next_step_autoreset():
    vec = pathfollow.VectorEnv(2)
    vec.reset(seed=3)
    ref = pathfollow.PathFollowEnv()
    ref.reset(seed=3)
    # Environment 0 steers hard and soon leaves the path.
    steps = 0
    while True:
        obs, rewards, terms, truncs, infos = vec.step(np.array([[1.0, 0.0], [0.0, 0.0]]))
        ref.step(np.array([1.0, 0.0]))
        steps += 1
        if terms[0] or truncs[0]:
            break
    assert terms[0] and pathfollow.END_REASONS[infos["end_reason"][0]] == "cte_exceeded"
    last_obs = obs[0].copy()
    assert np.array_equal(last_obs, ref.core.observation())  # the episode's last observation
    # The next step resets environment 0; its action (even NaN) is ignored.
    obs, rewards, terms, truncs, infos = vec.step(np.array([[np.nan, np.nan], [0.0, 0.0]]))
    first_obs, first_info = ref.reset()
    assert np.array_equal(obs[0], first_obs)
    assert rewards[0] == 0.0 and not terms[0] and not truncs[0]
    assert infos["path_seed"][0] == first_info["path_seed"] and infos["progress"][0] == 0.0
    assert infos["end_reason"][0] == 0
    # And environment 0 steps again after that.
    obs, rewards, *_ = vec.step(np.zeros((2, 2)))
    assert rewards[0] != 0.0


def test_seeding():
    a, b = pathfollow.VectorEnv(3), pathfollow.VectorEnv(3)
    obs_a, info_a = a.reset(seed=10)
    obs_b, info_b = b.reset(seed=[10, 11, 12])
    assert np.array_equal(obs_a, obs_b) and np.array_equal(info_a["path_seed"], info_b["path_seed"])
    single = pathfollow.PathFollowEnv()
    assert np.array_equal(single.reset(seed=12)[0], obs_a[2])
    # seed=None continues every environment's stream.
    obs_c, info_c = a.reset()
    assert np.array_equal(info_c["path_seed"][2], single.reset()[1]["path_seed"])
    # Unseeded vectors differ.
    assert not np.array_equal(pathfollow.VectorEnv(3).reset()[1]["path_seed"],
                              pathfollow.VectorEnv(3).reset()[1]["path_seed"])


def test_float32_and_float64_actions_agree_and_are_not_modified():
    a, b = pathfollow.VectorEnv(4), pathfollow.VectorEnv(4)
    a.reset(seed=1)
    b.reset(seed=1)
    actions = np.random.default_rng(1).uniform(-1, 1, size=(4, 2)).astype(np.float32)
    before = actions.copy()
    ra = a.step(actions)
    rb = b.step(actions.astype(np.float64))
    assert np.array_equal(actions, before)
    assert np.array_equal(ra[0], rb[0]) and np.array_equal(ra[1], rb[1])
    # Fortran-ordered and list actions work too.
    a.step(np.asfortranarray(np.zeros((4, 2), dtype=np.float32)))
    a.step([[0.0, 0.0]] * 4)


def test_errors():
    vec = pathfollow.VectorEnv(2)
    with pytest.raises(pathfollow.Error, match="call reset first"):
        vec.step(np.zeros((2, 2)))
    vec.reset(seed=0)
    with pytest.raises(pathfollow.Error, match=r"actions must have shape \(2, 2\), got \(3, 2\)"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(pathfollow.Error, match=r"actions\[1, 0\] is inf"):
        vec.step(np.array([[0.0, 0.0], [np.inf, 0.0]]))
    with pytest.raises(pathfollow.Error, match="num_envs = 0"):
        pathfollow.VectorEnv(0)
    with pytest.raises(pathfollow.Error, match="seed must be"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(pathfollow.Error, match="path_seeds = 0"):
        pathfollow.VectorEnv(2, path_seeds=0)
    with pytest.raises(pathfollow.Error, match="path_seeds = 2000000: must be in"):
        pathfollow.VectorEnv(2, path_seeds=2_000_000)
    with pytest.raises(pathfollow.Error, match="env.cte_terminate"):
        pathfollow.VectorEnv(2, overrides={"env.cte_terminate": 0})
