"""pathfollow.save_policy: an actor trained in Python (numpy arrays, a torch
state_dict or module) as a policy file, written by the trainer's writer, that
load_policy and the C++ commands drive with the numbers of a numpy forward
pass; and its one-line errors."""

import importlib.util
import json
import os
import subprocess

import numpy as np
import pytest

import pathfollow


def read_policy_module(repo):
    """python/read_policy.py: the numpy reader and forward pass of the policy file."""
    spec = importlib.util.spec_from_file_location("read_policy", repo / "python" / "read_policy.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def random_actor(obs_dim=77, hidden=32, head_hidden=16, batch_norm=True, seed=0):
    """The documented layout with torch.nn.Linear's initialisation scale."""
    rng = np.random.default_rng(seed)
    t = {}

    def linear(name, n_in, n_out):
        bound = 1 / np.sqrt(n_in)
        t[name + ".weight"] = rng.uniform(-bound, bound, (n_out, n_in)).astype(np.float32)
        t[name + ".bias"] = rng.uniform(-bound, bound, n_out).astype(np.float32)

    def bn(name, n):
        if batch_norm:
            t[name + ".weight"] = rng.uniform(0.5, 1.5, n).astype(np.float32)
            t[name + ".bias"] = rng.uniform(-0.2, 0.2, n).astype(np.float32)
            t[name + ".running_mean"] = rng.uniform(0.0, 0.5, n).astype(np.float32)
            t[name + ".running_var"] = rng.uniform(0.2, 2.0, n).astype(np.float32)

    linear("fc1", obs_dim, hidden)
    bn("bn1", hidden)
    linear("fc2", hidden, hidden)
    bn("bn2", hidden)
    for head in ("steer", "accel"):
        linear(head + ".fc", hidden, head_hidden)
        bn(head + ".bn", head_hidden)
        linear(head + ".out", head_hidden, 1)
    return t


def observations(n=30):
    """Observations of a real episode (Stanley drives)."""
    env = pathfollow.PathFollowEnv()
    stanley = pathfollow.make_controller("stanley")
    obs, _ = env.reset(options={"path_seed": 10**12 + 1})
    stanley.reset(env.core)
    rows = []
    for _ in range(n):
        rows.append(obs)
        obs, _, terminated, truncated, _ = env.step(stanley.act(env.core))
        if terminated or truncated:
            break
    return np.array(rows)


@pytest.mark.parametrize("batch_norm", [True, False])
def test_saved_numpy_actor_acts_as_its_numpy_forward_pass(repo, tmp_path, batch_norm):
    reader = read_policy_module(repo)
    weights = random_actor(batch_norm=batch_norm)
    file = tmp_path / "actor.safetensors"
    pathfollow.save_policy(file, weights)
    assert sorted(os.listdir(tmp_path)) == ["actor.safetensors"]  # no temporary left behind
    tensors, meta = reader.load_policy(file)
    assert meta["format"] == "pathfollow-policy"
    assert set(tensors) == set(weights)
    for name, w in weights.items():  # stored bit for bit
        assert tensors[name].dtype == np.float32 and np.array_equal(tensors[name], w), name
    settings = json.loads(meta["settings"])
    assert settings["actor"] == {"obs_dim": 77, "hidden": 32, "head_hidden": 16, "batch_norm": batch_norm}
    scale = pathfollow.obs_scaling()
    assert scale[0] == np.float32(settings["obs_scaling"]["position"])
    assert scale[76] == np.float32(settings["obs_scaling"]["delta"])
    policy = pathfollow.load_policy(file)
    obs = observations()
    actions = policy(obs)
    expected = np.array([reader.actor_forward(weights, reader.scale_observation(o, settings["obs_scaling"]), batch_norm)
                         for o in obs], dtype=np.float64)
    # The runtime computes in float32, as numpy does here: they agree to
    # float32's rounding of the sums (not to the bit: the order differs).
    assert np.max(np.abs(actions - expected)) < 5e-7
    assert np.max(np.abs(actions)) > 0.05


def test_the_cli_drives_a_saved_policy_as_python_does(cli, tmp_path):
    file = tmp_path / "actor.safetensors"
    pathfollow.save_policy(file, random_actor(seed=3))
    out = tmp_path / "eval"
    run = subprocess.run([cli, "eval", "--policy", str(file), "--tracks", "2", "--set", "path.length=80",
                          "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    from_cli = json.loads((out / "results.json").read_text())
    from_python = pathfollow.evaluate(pathfollow.load_policy(file), tracks=2, overrides={"path.length": 80.0})
    assert from_cli["tracks"] == from_python.metrics["tracks"]
    assert from_cli["provenance"]["policy"]["file"] == str(file)


def test_save_policy_records_the_config_it_was_trained_with(tmp_path):
    """An actor for an action history of 2 (81 inputs) on the config's vehicle."""
    overrides = {"env.action_history": 2, "vehicle.max_steer_deg": 25.0}
    file = tmp_path / "h2.safetensors"
    pathfollow.save_policy(file, random_actor(obs_dim=81), overrides=overrides)
    policy = pathfollow.load_policy(file)
    assert policy.action_history == 2 and policy.observation_size == 81
    scale = pathfollow.obs_scaling(overrides=overrides)
    assert scale[76] == np.float32(1 / np.deg2rad(25.0))
    env = pathfollow.PathFollowEnv(overrides=overrides)
    obs, _ = env.reset(seed=1)
    assert policy(obs).shape == (2,)
    # The same actor without the history the config asks for: a one-line error.
    with pytest.raises(pathfollow.Error) as e:
        pathfollow.save_policy(tmp_path / "x.safetensors", random_actor(obs_dim=77), overrides=overrides)
    assert str(e.value) == ("save_policy: fc1.weight has 77 inputs, but the config's agent input is 81 "
                            "(77 observations, an action history of 2)")


def test_save_policy_overwrites_atomically(tmp_path):
    file = tmp_path / "p.safetensors"
    pathfollow.save_policy(file, random_actor(seed=1))
    first = file.read_bytes()
    pathfollow.save_policy(file, random_actor(seed=2))
    assert file.read_bytes() != first and sorted(os.listdir(tmp_path)) == ["p.safetensors"]
    # A failed save leaves the file as it was.
    bad = random_actor(seed=5)
    bad["fc2.weight"] = bad["fc2.weight"][:, :5]
    with pytest.raises(pathfollow.Error):
        pathfollow.save_policy(file, bad)
    pathfollow.load_policy(file)
    assert sorted(os.listdir(tmp_path)) == ["p.safetensors"]


def errors(tmp_path, actor, **kwargs):
    with pytest.raises(pathfollow.Error) as e:
        pathfollow.save_policy(tmp_path / "e.safetensors", actor, **kwargs)
    message = str(e.value)
    assert "\n" not in message and len(message) < 200, message
    assert not (tmp_path / "e.safetensors").exists()
    return message


def test_bad_actors_are_one_line_errors(tmp_path):
    good = random_actor()
    wrong_shape = dict(good, **{"fc2.weight": good["fc2.weight"][:, :5]})
    assert "fc2.weight" in errors(tmp_path, wrong_shape)
    missing = {k: v for k, v in good.items() if k != "accel.out.bias"}
    assert "accel.out.bias" in errors(tmp_path, missing)
    extra = dict(good, **{"fc3.weight": np.zeros((2, 2), np.float32)})
    assert "fc3.weight" in errors(tmp_path, extra)
    no_fc1 = {k: v for k, v in good.items() if not k.startswith("fc1.")}
    assert "fc1.weight" in errors(tmp_path, no_fc1)
    huge = dict(good, **{"fc1.bias": np.full(32, 1e6, np.float32)})
    assert "fc1.bias" in errors(tmp_path, huge)
    nan = dict(good, **{"bn1.weight": np.full(32, np.nan, np.float32)})
    assert "bn1.weight" in errors(tmp_path, nan)
    assert errors(tmp_path, dict(good, **{"fc1.bias": ["a"] * 32})) == \
        "save_policy: tensor 'fc1.bias' must hold numbers, got dtype <U1"
    assert "must be a dict" in errors(tmp_path, [1, 2])
    assert "vehicle.dt" in errors(tmp_path, good, overrides={"vehicle.dt": -1.0})


def test_a_torch_actor_saves_as_its_state_dict(repo, tmp_path):
    torch = pytest.importorskip("torch")
    import sys
    dtype = torch.get_default_dtype()
    sys.path.insert(0, str(repo / "tests" / "pytorch"))
    try:
        from ddpg_step_ref import Actor
    finally:
        sys.path.pop(0)
        torch.set_default_dtype(dtype)  # the reference module may compute in float64
    torch.manual_seed(0)
    actor = Actor(77, 32, 16, True).float().eval()
    with torch.no_grad():  # BatchNorm statistics that are not the identity
        for bn in (actor.bn1, actor.bn2, actor.steer.bn, actor.accel.bn):
            bn.running_mean.uniform_(0.0, 0.5)
            bn.running_var.uniform_(0.2, 2.0)
    pathfollow.save_policy(tmp_path / "a.safetensors", actor)
    pathfollow.save_policy(tmp_path / "b.safetensors", actor.state_dict())
    a, b = (pathfollow.load_policy(tmp_path / n) for n in ("a.safetensors", "b.safetensors"))
    obs = observations()
    assert np.array_equal(a(obs), b(obs))
    scaled = torch.from_numpy(obs.astype(np.float32) * pathfollow.obs_scaling())
    with torch.no_grad():
        expected = actor(scaled).double().numpy()
    assert np.max(np.abs(a(obs) - expected)) < 5e-7
