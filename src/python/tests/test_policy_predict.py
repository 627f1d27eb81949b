"""A loaded Policy as a Stable-Baselines3 user calls it: policy(obs) and
policy.predict(obs) on one observation or a batch, and their one-line
errors; the shipped policies by name (load_policy("default"))."""

import numpy as np
import pytest

import pathfollow


def episode_observations(policy, overrides=None, steps=40):
    """The observations PathFollowEnv returns along an episode the policy drives."""
    env = pathfollow.PathFollowEnv(overrides=overrides)
    obs, _ = env.reset(options={"path_seed": 10**12 + 3})
    rows = []
    for _ in range(steps):
        rows.append(obs)
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        if terminated or truncated:
            break
    return np.array(rows)


def test_policy_is_callable_and_predicts_like_sb3(repo):
    policy = pathfollow.load_policy(repo / "models" / "default" / "policy.safetensors")
    assert policy.observation_size == 77
    env = pathfollow.PathFollowEnv()
    obs, _ = env.reset(options={"path_seed": 10**12})
    action = policy(obs)
    assert action.shape == (2,) and action.dtype == np.float64
    # The same number as the policy's own act on the same (float32) observation.
    assert np.array_equal(action, policy.act_on_observation(obs.astype(np.float64)))
    predicted, state = policy.predict(obs, deterministic=True)
    assert state is None and np.array_equal(predicted, action)
    assert np.array_equal(policy.predict(obs)[0], action)
    assert np.array_equal(policy.predict(obs, state=None, episode_start=None, deterministic=False)[0], action)
    # A batch gives each row's action, as one call per row does.
    batch = episode_observations(policy)
    assert batch.shape[0] >= 20
    actions = policy(batch)
    assert actions.shape == (len(batch), 2)
    assert np.array_equal(actions, np.array([policy(row) for row in batch]))
    assert np.array_equal(policy.predict(batch)[0], actions)
    assert np.max(np.abs(actions)) > 0.05  # the actions compared are not all zero
    # float64 and float32 observations and lists are all numbers.
    assert np.array_equal(policy(batch[0].tolist()), policy(batch[0].astype(np.float64)))
    assert policy(np.zeros((0, 77))).shape == (0, 2)


def test_a_policy_with_an_action_history_reads_it_from_the_observation(repo):
    """models/robust sees its last 4 actions: policy(obs) takes them from the
    observation PathFollowEnv returns (85 numbers), statelessly, and gives
    the actions of the policy's own history along the episode."""
    robust = pathfollow.load_policy("robust")
    assert robust.action_history == 4 and robust.observation_size == 85
    overrides = {"env.action_history": 4, "env.lookahead_past_end": "extend"}
    batch = episode_observations(robust, overrides)
    assert batch.shape[1] == 85 and np.any(batch[5:, 77:] != 0)
    # The policy's own history (act_on_observation after a reset) gives the same.
    fresh = pathfollow.load_policy("robust")
    env = pathfollow.PathFollowEnv(overrides=overrides)
    env.reset(options={"path_seed": 10**12 + 3})
    fresh.reset(env.core)
    stateful = np.array([fresh.act_on_observation(row[:77]) for row in batch])
    stateless = robust(batch)
    assert np.array_equal(stateless, stateful)
    assert np.array_equal(stateless[::-1], robust(batch[::-1]))  # rows are independent


@pytest.mark.parametrize("bad, message", [
    (np.zeros(5), "policy: the observation must have shape (77,) or (n, 77), got (5,)"),
    (np.zeros((3, 76)), "policy: the observation must have shape (77,) or (n, 77), got (3, 76)"),
    (np.zeros((2, 3, 77)), "policy: the observation must have shape (77,) or (n, 77), got (2, 3, 77)"),
    ("obs", "policy: the observation must be numbers, got str"),
])
def test_a_wrong_observation_is_one_short_line(repo, bad, message):
    policy = pathfollow.load_policy("default")
    for call in (lambda: policy(bad), lambda: policy.predict(bad)):
        with pytest.raises(pathfollow.Error) as e:
            call()
        assert str(e.value) == message


def test_nan_and_wrong_calls_name_no_numbers():
    policy = pathfollow.load_policy("default")
    obs = np.full((4, 77), 0.123456)
    obs[2, 9] = np.nan
    with pytest.raises(pathfollow.Error) as e:
        policy(obs)
    assert str(e.value) == "policy: observation row 2 holds a NaN or an infinity at index 9"
    robust = pathfollow.load_policy("robust")
    with pytest.raises(pathfollow.Error) as e:
        robust(np.zeros(77))
    assert str(e.value) == ("policy: the observation must have shape (85,) or (n, 85) (77 observations and an action "
                            "history of 4), got (77,)")
    for call in (lambda: policy(obs, 1), lambda: policy.predict(obs, None, None, True, 5), lambda: policy(),
                 lambda: policy.act_on_observation(obs[0], 1, 2), lambda: policy.act_on_observation(observation=obs[0], x=1),
                 lambda: policy.act(obs[0], 1), lambda: policy.reset()):
        with pytest.raises(TypeError) as e:
            call()
        assert "\n" not in str(e.value) and "0.123456" not in str(e.value) and len(str(e.value)) < 120


def test_shipped_models_by_name(repo):
    assert pathfollow.shipped_models() == ["adaptive_mpc", "default", "extended", "robust"]
    for name in ("default", "extended", "robust"):
        by_name = pathfollow.load_policy(name)
        by_file = pathfollow.load_policy(repo / "models" / name / "policy.safetensors")
        assert isinstance(by_name, pathfollow.Policy)
        obs = np.linspace(-1, 1, by_name.observation_size)
        assert np.array_equal(by_name(obs), by_file(obs))
    assert isinstance(pathfollow.load_policy("adaptive_mpc"), pathfollow.AdaptiveMpc)
    with pytest.raises(pathfollow.Error) as e:
        pathfollow.load_policy("defualt")
    assert str(e.value) == ("load_policy: file 'defualt': no such file, and not a shipped model "
                            "(adaptive_mpc, default, extended, robust)")
    # A name with a dot or a folder is a file name, as before.
    with pytest.raises(pathfollow.Error, match="missing.safetensors"):
        pathfollow.load_policy("missing.safetensors")
