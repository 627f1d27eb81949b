"""make_controller, load_policy, evaluate (controllers, policies, Python
callables, user paths) and train (including Ctrl-C), and their errors."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import pathfollow
from conftest import TINY_TRAIN


def test_controllers_from_the_registry(cli):
    assert pathfollow.controller_names() == ["pure_pursuit", "stanley", "mpc"]
    stanley = pathfollow.make_controller("stanley")
    assert isinstance(stanley, pathfollow.Controller) and stanley.name == "stanley"
    with pytest.raises(pathfollow.Error) as e:
        pathfollow.make_controller("foo")
    cli_run = subprocess.run([cli, "eval", "--controller", "foo"], capture_output=True, text=True)
    assert str(e.value) == "unknown controller 'foo' (known: pure_pursuit, stanley, mpc)"
    assert str(e.value) in cli_run.stderr


def test_a_controller_drives_the_python_env_as_the_harness_does():
    env = pathfollow.PathFollowEnv()
    stanley = pathfollow.make_controller("stanley")
    env.reset(options={"path_seed": 10**12})
    stanley.reset(env.core)
    rewards = []
    while True:
        _, reward, terminated, truncated, info = env.step(stanley.act(env.core))
        rewards.append(reward)
        if terminated or truncated:
            break
    result = pathfollow.evaluate(stanley, tracks=1)
    assert np.array_equal(np.array(rewards), result.logs[0]["reward"])
    assert info["end_reason"] == "path_completed"


def test_policy_file(repo, tmp_path):
    policy = pathfollow.load_policy(repo / "models" / "default" / "policy.safetensors")
    assert isinstance(policy, pathfollow.Policy) and isinstance(policy, pathfollow.Controller)
    assert policy.name == "ddpg" and policy.action_history == 0
    env = pathfollow.PathFollowEnv()
    obs, _ = env.reset(options={"path_seed": 10**12})
    action = policy.act(env.core)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
    # The float32 observation gives the same action up to its rounding.
    assert np.allclose(policy.act_on_observation(obs.astype(np.float64)), action, rtol=0, atol=1e-4)
    with pytest.raises(pathfollow.Error, match="policy: the observation must have shape"):
        policy.act_on_observation(np.zeros(5))
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"\x05\x00\x00\x00\x00\x00\x00\x00{}")
    with pytest.raises(pathfollow.Error, match="bad.safetensors") as e:
        pathfollow.load_policy(bad)
    assert "\n" not in str(e.value)
    with pytest.raises(pathfollow.Error, match="missing.safetensors"):
        pathfollow.load_policy(tmp_path / "missing.safetensors")


def test_adaptive_mpc_file(repo):
    """An adaptive MPC's file loads through load_policy, drives, and reports
    the actuator it plans with; told the Autoware nominal in the Autoware
    world it estimates about that world's dead time and steering lag."""
    mpc = pathfollow.load_policy(repo / "models" / "adaptive_mpc" / "policy.safetensors",
                                 delay_compensation=0.2, steer_lag=0.27, accel_lag=0.1)
    assert isinstance(mpc, pathfollow.AdaptiveMpc) and mpc.name == "mpc+estimator"
    env = pathfollow.PathFollowEnv(overrides=["perturb.action_delay=0.3", "perturb.steer_lag=0.4"])
    env.reset(options={"path_seed": 2 * 10**12 + 101})
    mpc.reset(env.core)
    for _ in range(60):
        _, _, terminated, truncated, _ = env.step(mpc.act(env.core))
        assert not (terminated or truncated)
    delay, lag = mpc.estimate
    assert abs(delay - 0.3) < 0.06 and abs(lag - 0.4) < 0.1, mpc.estimate


def test_evaluate_results_and_logs():
    result = pathfollow.evaluate("pure_pursuit", tracks=3, first_seed=10**12 + 5)
    assert result.controller == "pure_pursuit"
    assert [t["seed"] for t in result.tracks] == [10**12 + 5, 10**12 + 6, 10**12 + 7]
    assert set(result.average) == {"avg_cte", "max_cte", "avg_abs_dv", "max_abs_dv", "completion_pct", "steps"}
    for track, log in zip(result.tracks, result.logs):
        assert len(log["t"]) == track["steps"]
        assert abs(np.mean(log["cte"]) - track["avg_cte"]) < 1e-6
        assert abs(np.max(log["cte"]) - track["max_cte"]) < 1e-6
        assert abs(np.mean(np.abs(log["v"] - log["v_ref"])) - track["avg_abs_dv"]) < 1e-6
    assert set(result.timing) == {"controller", "act_ms_mean", "act_ms_median", "act_ms_max"}
    frame = result.tracks_frame()
    assert list(frame["seed"]) == [10**12 + 5, 10**12 + 6, 10**12 + 7]
    assert "signed_cte" in result.log_frame(1).columns
    assert "pure_pursuit" in repr(result)


def test_evaluate_a_python_callable_and_a_user_path(tmp_path):
    calls = {"reset": 0}

    class Straight:
        name = "straight"

        def reset(self):
            calls["reset"] += 1

        def __call__(self, obs):
            assert obs.dtype == np.float32 and obs.shape == (77,)
            return [0.0, 0.0]

    x = np.arange(0.0, 41.0)
    path = np.stack([x, np.zeros_like(x), np.full_like(x, 4.0)], axis=1)
    result = pathfollow.evaluate(Straight(), path=path)
    assert result.controller == "straight" and calls["reset"] == 1
    assert result.tracks[0]["seed"] == 0 and result.tracks[0]["end_reason"] == "path_completed"
    assert result.average["avg_cte"] == 0.0
    csv = tmp_path / "p.csv"
    csv.write_text("x,y,v_ref\n" + "".join(f"{v},0,4\n" for v in x))
    from_csv = pathfollow.evaluate(Straight(), path=csv)
    assert from_csv.tracks == result.tracks and from_csv.average == result.average
    # The provenance names the path: the file, or "<arrays>" with the hash of
    # the path's CSV form.
    assert from_csv.metrics["provenance"]["path"]["file"] == str(csv)
    assert result.metrics["provenance"]["path"]["file"] == "<arrays>"
    assert result.metrics["provenance"]["controller"] == "straight"
    # A plain function is named after its type.
    assert pathfollow.evaluate(lambda obs: (0.0, 0.0), path=path).controller == "function"


def test_evaluate_resamples_a_path_at_another_spacing():
    # A 50 m-radius circle with waypoints every 5 m: the shipped policy
    # reads the waypoints ahead by index, so it is driven at 1 m, with a warning.
    r = 50.0
    a = np.arange(0, int(2 * np.pi * r / 5.0) + 1) * 5.0 / r
    path = np.stack([r * np.sin(a), r - r * np.cos(a), np.full_like(a, 8.0)], axis=1)
    policy = pathfollow.load_policy("default")
    with pytest.warns(UserWarning, match=r"5 m apart \(median\); resampled to every 1 m"):
        result = pathfollow.evaluate(policy, path=path)
    assert result.tracks[0]["end_reason"] == "path_completed"
    assert result.average["completion_pct"] == 100.0


def test_evaluate_errors():
    with pytest.raises(pathfollow.Error, match="must return 2 numbers"):
        pathfollow.evaluate(lambda obs: np.zeros(3), tracks=1)
    with pytest.raises(pathfollow.Error, match=r"action\[0\] is nan"):
        pathfollow.evaluate(lambda obs: (np.nan, 0.0), tracks=1)

    def boom(obs):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        pathfollow.evaluate(boom, tracks=1)
    with pytest.raises(pathfollow.Error, match="eval.tracks = 0"):
        pathfollow.evaluate("stanley", tracks=0)
    with pytest.raises(pathfollow.Error, match=r"eval.first_seed = 5: must be >= 1000000000000 \(test seeds"):
        pathfollow.evaluate("stanley", first_seed=5)
    with pytest.raises(pathfollow.Error, match="give a controller"):
        pathfollow.evaluate(42)


def test_train_then_resume(tmp_path):
    run = tmp_path / "run"
    s = pathfollow.train(run, overrides=TINY_TRAIN, stop_after_episodes=2, quiet=True)
    assert s["episodes_done"] == 2 and not s["finished"] and (run / "checkpoint.safetensors").exists()
    with pytest.raises(pathfollow.Error, match="config and overrides are not allowed"):
        pathfollow.train(run, overrides=TINY_TRAIN, resume=True)
    s = pathfollow.train(run, resume=True, quiet=True)
    assert s["finished"] and s["episodes_done"] == 3
    assert os.path.exists(s["policy_file"])
    assert pathfollow.evaluate(pathfollow.load_policy(s["policy_file"]), tracks=1).tracks[0]["steps"] > 0
    with pytest.raises(pathfollow.Error, match="no checkpoint.safetensors"):
        pathfollow.train(tmp_path / "none", resume=True)


def test_ctrl_c_in_train_saves_a_checkpoint_and_raises_keyboard_interrupt(tmp_path):
    run = tmp_path / "run"
    overrides = dict(TINY_TRAIN, **{"train.episodes_per_epoch": 100000, "train.initial_explore_episodes": 100000})
    script = textwrap.dedent(f"""
        import sys, pathfollow
        try:
            pathfollow.train({str(run)!r}, overrides={overrides!r}, quiet=True)
        except KeyboardInterrupt as e:
            print("KeyboardInterrupt:", e)
            sys.exit(3)
        sys.exit(0)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=os.environ)
    deadline = time.time() + 60
    while not (run / "config.toml").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # well inside Train
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    assert child.returncode == 3, (out, err)
    assert "checkpoint saved" in out
    assert (run / "checkpoint.safetensors").exists()
    s = pathfollow.train(run, resume=True, stop_after_episodes=1, quiet=True)
    assert s["episodes_done"] > 1
