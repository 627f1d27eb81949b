"""The Gymnasium Env contract of PathFollowEnv, checked the way gymnasium's
check_env checks it (spaces, reset/step return types, seeding determinism,
options, terminated vs truncated, info keys, render, no mutation of the
action, errors), on the gymnasium base classes when importable and on the
stand-ins otherwise."""

import copy
import subprocess

import numpy as np
import pytest

import pathfollow
from pathfollow import _gym

INFO_KEYS = {"cte", "v_ref", "s", "progress", "end_reason", "path_seed"}


def straight_path(length_m, v_ref):
    x = np.arange(0.0, length_m + 1.0)
    return np.stack([x, np.zeros_like(x), np.full_like(x, v_ref)], axis=1)


def test_is_an_env_with_float32_boxes():
    env = pathfollow.PathFollowEnv()
    assert isinstance(env, _gym.Env)
    assert env.unwrapped is env
    obs_space, act_space = env.observation_space, env.action_space
    assert isinstance(obs_space, _gym.Box) and isinstance(act_space, _gym.Box)
    assert obs_space.shape == (77,) and obs_space.dtype == np.float32
    assert act_space.shape == (2,) and act_space.dtype == np.float32
    assert np.all(act_space.low == -1.0) and np.all(act_space.high == 1.0)
    assert env.metadata["render_modes"] == ["rgb_array"]
    assert env.metadata["render_fps"] == 10  # 1 / vehicle.dt
    assert env.render_mode is None


def test_action_history_lengthens_the_observation():
    env = pathfollow.PathFollowEnv(overrides={"env.action_history": 3})
    assert env.observation_space.shape == (83,)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (83,) and np.all(obs[77:] == 0)
    obs, *_ = env.step(np.array([0.5, -0.25]))
    assert obs[77] == 0.5 and obs[78] == -0.25


def test_reset_returns_obs_in_space_and_info_dict():
    env = pathfollow.PathFollowEnv()
    result = env.reset()
    assert isinstance(result, tuple) and len(result) == 2
    obs, info = result
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs.shape == (77,)
    assert obs in env.observation_space
    assert isinstance(info, dict) and set(info) == INFO_KEYS
    assert info["end_reason"] == "none" and info["cte"] == 0.0 and info["progress"] == 0.0
    assert 0 <= info["path_seed"] < 10**12  # training seeds only


def test_reset_seed_determinism_as_check_env():
    env = pathfollow.PathFollowEnv()
    obs_1, _ = env.reset(seed=123)
    rng_1 = copy.deepcopy(env.unwrapped._np_random)
    obs_2, _ = env.reset()
    obs_3, _ = env.reset(seed=123)
    rng_3 = copy.deepcopy(env.unwrapped._np_random)
    obs_4, _ = env.reset()
    assert np.array_equal(obs_1, obs_3) and np.array_equal(obs_2, obs_4)
    assert not np.array_equal(obs_1, obs_2)  # the next path of the stream
    assert rng_1.bit_generator.state == rng_3.bit_generator.state
    env.reset(seed=456)
    assert env.unwrapped._np_random.bit_generator.state != rng_1.bit_generator.state
    # The same seed in another instance gives the same path and observation.
    other = pathfollow.PathFollowEnv()
    assert np.array_equal(other.reset(seed=123)[0], obs_1)
    assert env.reset(seed=123)[1] == other.reset(seed=123)[1]


def test_unseeded_envs_differ_and_bad_seeds_are_rejected():
    a, b = pathfollow.PathFollowEnv(), pathfollow.PathFollowEnv()
    assert a.reset()[1]["path_seed"] != b.reset()[1]["path_seed"]
    for bad in (-1, 1.5, "3"):
        with pytest.raises((ValueError, Exception)):
            a.reset(seed=bad)


def test_reset_options():
    env = pathfollow.PathFollowEnv()
    env.reset(options={})
    _, info = env.reset(options={"path_seed": 10**12})
    assert info["path_seed"] == 10**12
    _, info = env.reset(options={"path": straight_path(30, 5.0)})
    assert info["path_seed"] is None
    x, y, v_ref, s = env.path
    assert len(x) == 31 and s[-1] == 30.0 and np.all(v_ref == 5.0)
    with pytest.raises(pathfollow.Error, match="unknown option"):
        env.reset(options={"paht": 1})


def test_step_returns_the_five_tuple_and_is_deterministic():
    env = pathfollow.PathFollowEnv()
    env.action_space.seed(123)
    action = env.action_space.sample()
    env.reset(seed=123)
    r0 = env.step(action)
    rng = copy.deepcopy(env.unwrapped._np_random)
    env.reset(seed=123)
    r1 = env.step(action)
    assert env.unwrapped._np_random.bit_generator.state == rng.bit_generator.state
    obs, reward, terminated, truncated, info = r0
    assert obs in env.observation_space and obs.dtype == np.float32
    assert isinstance(reward, float) and np.isfinite(reward)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert truncated is False
    assert isinstance(info, dict) and set(info) == INFO_KEYS
    assert np.array_equal(r0[0], r1[0]) and r0[1:] == r1[1:]


def run_episode(env, policy):
    obs, info = env.reset(options={"path": straight_path(50, 5.0)})
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            return terminated, truncated, info


def test_terminated_is_a_failure_truncated_is_completion_or_time_limit():
    env = pathfollow.PathFollowEnv()
    # Full steering leaves the straight path: cte reaches 2 m, a failure.
    assert run_episode(env, lambda o: np.array([1.0, 0.0])) == (True, False, env.core.info())
    assert env.core.info()["end_reason"] == "cte_exceeded" and env.core.info()["cte"] >= 2.0
    # Braking hard stops the car: a failure.
    terminated, truncated, info = run_episode(env, lambda o: np.array([0.0, -1.0]))
    assert (terminated, truncated, info["end_reason"]) == (True, False, "stopped")
    # Straight ahead at v_ref reaches the end: truncated (the target bootstraps).
    terminated, truncated, info = run_episode(env, lambda o: np.array([0.0, 0.0]))
    assert (terminated, truncated, info["end_reason"], info["progress"]) == (False, True, "path_completed", 1.0)
    # Slightly too slow with no time to spare: the time limit truncates.
    slow = pathfollow.PathFollowEnv(overrides={"env.time_limit_factor": 1.0})
    terminated, truncated, info = run_episode(slow, lambda o: np.array([0.0, -0.02]))
    assert (terminated, truncated, info["end_reason"]) == (False, True, "time_limit")
    assert info["progress"] < 1.0


def test_stepping_an_ended_episode_is_an_error():
    env = pathfollow.PathFollowEnv()
    with pytest.raises(pathfollow.Error, match="call reset first"):
        env.step(np.zeros(2))
    run_episode(env, lambda o: np.array([1.0, 0.0]))
    with pytest.raises(pathfollow.Error, match="the episode has ended; call reset first"):
        env.step(np.zeros(2))


def test_the_passed_action_is_not_modified():
    env = pathfollow.PathFollowEnv()
    env.reset(seed=5)
    for action in (np.array([3.0, -7.0]), np.array([0.9, 0.5], dtype=np.float32), [2.0, 2.0]):
        before = copy.deepcopy(action)
        env.step(action)
        assert np.array_equal(np.asarray(action), np.asarray(before))
        assert type(action) is type(before) and np.asarray(action).dtype == np.asarray(before).dtype


def test_bad_actions_raise_one_line_errors():
    env = pathfollow.PathFollowEnv()
    env.reset(seed=5)
    for bad in (np.zeros(3), np.zeros((1, 2)), 0.5, [[0.1, 0.2]]):
        with pytest.raises(pathfollow.Error, match=r"the action must have shape \(2,\)"):
            env.step(bad)
    with pytest.raises(pathfollow.Error, match=r"action\[1\] is nan; actions must be finite") as e:
        env.step(np.array([0.0, np.nan]))
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError):  # pathfollow.Error is a ValueError
        env.step(np.array([np.inf, 0.0]))


def test_config_errors_carry_the_cli_message(cli, tmp_path):
    with pytest.raises(pathfollow.Error) as e:
        pathfollow.PathFollowEnv(overrides={"vehicle.dt": -1.0})
    cli_run = subprocess.run([cli, "eval", "--controller", "stanley", "--tracks", "1", "--set", "vehicle.dt=-1.0",
                              "--out", str(tmp_path / "e")], capture_output=True, text=True)
    assert cli_run.returncode != 0
    assert str(e.value) in cli_run.stderr
    assert "\n" not in str(e.value) and "vehicle.dt" in str(e.value)
    with pytest.raises(pathfollow.Error, match="unknown key 'vehicle.nope'"):
        pathfollow.PathFollowEnv(overrides=["vehicle.nope=1"])
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("[vehicle]\ndt = 0.1\nwheelbase = -2\n")
    with pytest.raises(pathfollow.Error, match=r"bad.toml:3"):
        pathfollow.PathFollowEnv(config=bad_toml)


def test_bad_paths_raise_errors(tmp_path):
    env = pathfollow.PathFollowEnv()
    with pytest.raises(pathfollow.Error, match="path"):
        env.reset(options={"path": np.zeros((1, 3))})
    with pytest.raises(pathfollow.Error, match="v_ref"):
        env.reset(options={"path": straight_path(10, 0.0)})
    with pytest.raises(pathfollow.Error, match=r"\(N, 3\)"):
        env.reset(options={"path": np.zeros((4, 2))})
    with pytest.raises(pathfollow.Error, match="missing.csv"):
        env.reset(options={"path": tmp_path / "missing.csv"})
    csv = tmp_path / "p.csv"
    csv.write_text("x,y,v_ref\n0,0,5\n1,0,5\n2,0,5\n")
    env.reset(options={"path": csv})
    assert len(env.path[0]) == 3


def test_render_rgb_array():
    env = pathfollow.PathFollowEnv(render_mode="rgb_array")
    env.reset(seed=3)
    stanley = pathfollow.make_controller("stanley")
    stanley.reset(env.core)
    for _ in range(20):
        env.step(stanley.act(env.core))
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    colours = {tuple(c) for c in frame.reshape(-1, 3)}
    assert {(255, 255, 255), (150, 150, 150), (30, 90, 220), (220, 30, 30)} <= colours
    assert pathfollow.PathFollowEnv().render() is None
    with pytest.raises(pathfollow.Error, match="render_mode"):
        pathfollow.PathFollowEnv(render_mode="human")


def test_close_twice_is_allowed():
    env = pathfollow.PathFollowEnv()
    env.close()
    env.close()


@pytest.mark.skipif(not _gym.HAVE_GYMNASIUM, reason="gymnasium is not installed (not packaged in Debian 12)")
def test_gymnasium_make_and_check_env():
    import gymnasium
    from gymnasium.utils.env_checker import check_env
    env = gymnasium.make(pathfollow.ENV_ID)
    check_env(env.unwrapped)
    env.reset(seed=1)
    env.step(env.action_space.sample())
