"""evaluate(...) reports each track's episode return (the sum of the
environment's reward, the config's [reward]) and their mean and standard
deviation, as Stable-Baselines3's evaluate_policy does."""

import json

import numpy as np
import pytest

import pathfollow


def sequential_sum(values):
    total = 0.0
    for v in values:  # the order the environment's steps came in
        total += float(v)
    return total


def test_episode_returns_are_the_sums_of_the_rewards():
    result = pathfollow.evaluate("stanley", tracks=3)
    assert len(result.episode_returns) == 3 and result.episode_returns.dtype == np.float64
    for track, log, ret in zip(result.tracks, result.logs, result.episode_returns):
        assert ret == sequential_sum(log["reward"])
        assert track["episode_return"] == ret
    assert result.mean_return == np.mean(result.episode_returns)
    assert result.std_return == np.std(result.episode_returns)
    assert result.mean_return > 100 and result.std_return > 0
    assert "return" in repr(result)
    assert "episode_return" in result.tracks_frame().columns
    # results.json is as before: the return is Python's, not the file's.
    written = json.loads(result.to_json())
    assert all("episode_return" not in t for t in written["tracks"]) and "episode_return" not in written["average"]
    assert written["tracks"] == result.metrics["tracks"]


def test_returns_follow_the_configs_reward_and_need_no_log():
    plain = pathfollow.evaluate("stanley", tracks=2)
    assert np.array_equal(plain.episode_returns, pathfollow.evaluate("stanley", tracks=2, keep_log=False).episode_returns)
    # Another reward (1 more per step within reward.cte_max): the same
    # driving, another return.
    other = pathfollow.evaluate("stanley", tracks=2, overrides={"reward.base": 2.5})
    assert other.metrics["tracks"] == plain.metrics["tracks"]
    within = np.array([np.sum(log["cte"] <= 0.2) for log in plain.logs])
    assert np.all(within > 50)
    assert np.allclose(other.episode_returns - plain.episode_returns, within, rtol=0, atol=1e-9)


def test_a_callable_and_a_policy_have_returns(repo):
    policy = pathfollow.load_policy(repo / "models" / "default" / "policy.safetensors")
    by_policy = pathfollow.evaluate(policy, tracks=2)
    by_callable = pathfollow.evaluate(lambda obs: policy(obs), tracks=2)
    assert np.allclose(by_policy.episode_returns, by_callable.episode_returns, rtol=1e-3)
    assert np.isfinite(by_policy.mean_return)
