"""Parity: the Python environment, the vector environment and the C++ eval
give the same trajectories, observations and rewards, to the last bit, for
the same seeds and actions."""

import json
import subprocess

import numpy as np

import pathfollow

TEST_SEED = 10**12


class RecordingPolicy:
    """A fixed linear policy of the observation that records what it saw."""

    name = "recording"

    def __init__(self):
        self.observations, self.actions = [], []

    def reset(self):
        self.observations, self.actions = [], []

    def __call__(self, obs):
        heading = np.arctan2(float(obs[7]), float(obs[6]))
        action = np.array([1.5 * heading, -0.3 * float(obs[53])])
        self.observations.append(obs.copy())
        self.actions.append(action)
        return action


def test_env_replays_the_cpp_evaluation_bit_for_bit():
    policy = RecordingPolicy()
    result = pathfollow.evaluate(policy, tracks=1, first_seed=TEST_SEED + 3)
    log = result.logs[0]
    assert len(policy.actions) == result.tracks[0]["steps"] > 50
    env = pathfollow.PathFollowEnv()
    obs, info = env.reset(options={"path_seed": TEST_SEED + 3})
    x, y, v_ref, _ = env.path
    assert np.array_equal(x, result.paths[0]["x"]) and np.array_equal(v_ref, result.paths[0]["v_ref"])
    for k, action in enumerate(policy.actions):
        assert np.array_equal(obs, policy.observations[k]), f"observation of step {k}"
        obs, reward, terminated, truncated, info = env.step(action)
        assert reward == log["reward"][k], f"reward of step {k}"
        assert info["cte"] == log["cte"][k] and info["s"] == log["s"][k]
        state = env.vehicle_state
        assert (state[0], state[1], state[2], state[3], state[4]) == (
            log["x"][k], log["y"][k], log["theta"][k], log["v"][k], log["delta"][k]), f"state of step {k}"
    assert terminated or truncated
    assert info["end_reason"] == result.tracks[0]["end_reason"]


def test_env_replays_a_classical_controller_of_the_cpp_evaluation():
    result = pathfollow.evaluate("stanley", tracks=2)
    env = pathfollow.PathFollowEnv()
    for track, log in zip(result.tracks, result.logs):
        env.reset(options={"path_seed": track["seed"]})
        for k in range(track["steps"]):
            _, reward, *_ = env.step(np.array([log["a0"][k], log["a1"][k]]))
            assert reward == log["reward"][k]
            assert env.vehicle_state[:2] == (log["x"][k], log["y"][k])


def test_vector_env_equals_single_envs_across_autoresets():
    expect_vector_equals_single_envs()


def test_vector_env_with_cached_path_seeds_equals_single_envs():
    seeds = expect_vector_equals_single_envs(path_seeds=5)
    assert seeds and max(seeds) < 5


def expect_vector_equals_single_envs(**kwargs):
    """Drives a VectorEnv(4, **kwargs) and four PathFollowEnv(**kwargs) with
    the same random actions; returns the path seeds driven."""
    n, seed = 4, 77
    vec = pathfollow.VectorEnv(n, **kwargs)
    singles = [pathfollow.PathFollowEnv(**kwargs) for _ in range(n)]
    driven = set()
    obs, infos = vec.reset(seed=seed)
    single_obs = [e.reset(seed=seed + i) for i, e in enumerate(singles)]
    for i in range(n):
        assert np.array_equal(obs[i], single_obs[i][0])
        assert infos["path_seed"][i] == single_obs[i][1]["path_seed"]
    rng = np.random.default_rng(0)
    ended = [False] * n
    resets = 0
    for t in range(300):
        actions = rng.uniform(-1, 1, size=(n, 2)).astype(np.float32)
        obs, rewards, terms, truncs, infos = vec.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
                ended[i] = False
                resets += 1
            else:
                o, r, te, tr, info = env.step(actions[i])
                ended[i] = te or tr
            assert np.array_equal(obs[i], o), f"step {t} env {i}"
            assert (rewards[i], terms[i], truncs[i]) == (r, te, tr)
            assert infos["cte"][i] == info["cte"] and infos["path_seed"][i] == info["path_seed"]
            assert pathfollow.END_REASONS[infos["end_reason"][i]] == info["end_reason"]
            driven.add(info["path_seed"])
    assert resets >= n  # random actions end every environment's episodes
    return driven


def test_python_evaluation_equals_the_cli(cli, tmp_path, repo):
    policy_file = repo / "models" / "default" / "policy.safetensors"
    for args, controller in ((["--controller", "pure_pursuit"], "pure_pursuit"),
                             (["--policy", str(policy_file)], pathfollow.load_policy(policy_file))):
        out = tmp_path / "cli"
        subprocess.run([cli, "eval", *args, "--tracks", "2", "--out", str(out)], check=True,
                       capture_output=True)
        result = pathfollow.evaluate(controller, tracks=2, out=tmp_path / "py")
        # Both record what was evaluated (provenance); only the command line
        # differs (the CLI's argv, this process's sys.argv).
        cli_results = json.loads((out / "results.json").read_text())
        py_results = json.loads(result.to_json())
        assert cli_results["provenance"].pop("command").startswith(cli)
        assert py_results["provenance"].pop("command").startswith("python ")
        assert py_results["provenance"]["pathfollow_version"] == pathfollow.__version__
        # The module computes with the binary's arithmetic (docs/arithmetic.md).
        assert py_results["arithmetic"] == pathfollow.ARITHMETIC == cli_results["arithmetic"]
        assert py_results == cli_results
        assert result.metrics["tracks"] == cli_results["tracks"]
        assert result.metrics["average"] == cli_results["average"]
        for name in ("results.md", "results.csv", "track_01.csv", "track_02_path.csv"):
            assert (tmp_path / "py" / name).read_bytes() == (out / name).read_bytes(), name
        cli_log = np.genfromtxt(out / "track_01.csv", delimiter=",", names=True)
        for column in ("x", "y", "cte", "reward", "a0", "applied_a1"):
            assert np.allclose(cli_log[column], result.logs[0][column], rtol=0, atol=5e-7), column
