"""A loaded policy as a Stable-Baselines3 user calls it, the policies shipped
with the package, and save_policy for an actor trained in Python
(docs/python.md, "Policies" and "Saving a policy")."""

import os
import pathlib

import numpy as np

from . import _core
from ._config import config_args, file_arg

# The models shipped as package data (models/<name>/policy.safetensors of the
# clone); the build copies them beside the package's files.
MODELS_DIR = pathlib.Path(__file__).resolve().parent / "models"


def shipped_models():
    """The names load_policy takes for the shipped policies ("default", ...)."""
    if not MODELS_DIR.is_dir():
        return []
    return sorted(p.parent.name for p in MODELS_DIR.glob("*/policy.safetensors"))


def policy_file(what, file):
    """The file load_policy reads: a shipped model's by its name, else `file`
    as a file name (bytes of the file system's encoding)."""
    if isinstance(file, str) and os.sep not in file and "." not in file and not os.path.exists(file):
        names = shipped_models()
        if file in names:
            return os.fsencode(MODELS_DIR / file / "policy.safetensors")
        raise _core.Error(f"{what} {file!r}: no such file, and not a shipped model "
                          f"({', '.join(names) if names else 'none are installed'})")
    return file_arg(what, file, allow_none=False)


def _call(self, observation):
    """The action for one observation (77 numbers, then the action history
    the policy was trained with, as PathFollowEnv returns them): a (2,)
    float64 array; for a batch (n, width), (n, 2). Stateless: each row is
    acted on alone."""
    return self._act_batch(observation)


def _predict(self, observation, state=None, episode_start=None, deterministic=True):
    """Stable-Baselines3's predict: (action, None); `state` and
    `episode_start` are accepted and ignored (the policy has no recurrent
    state), and the policy is deterministic either way."""
    return self._act_batch(observation), None


_core.Policy.__call__ = _call
_core.Policy.predict = _predict


# The bindings' methods behind Python signatures: a call with a wrong number
# or name of arguments is Python's one-line TypeError, not the bindings'
# "incompatible function arguments", which prints every argument (a whole
# observation array).
def _python_signatures():
    reset, act = _core.Controller.reset, _core.Controller.act
    act_on_observation = _core.Policy.act_on_observation

    def controller_reset(self, env):
        """Resets the controller for a new episode of `env` (a PathFollowEnv or its .core)."""
        return reset(self, env)

    def controller_act(self, env):
        """The (steering, acceleration) action for `env`'s current state."""
        return act(self, env)

    def policy_act_on_observation(self, observation, base_action=None):
        """The action for a raw 77-number observation; the policy remembers its
        own actions since reset as its action history. A residual policy needs
        its base's action (base_action)."""
        return act_on_observation(self, observation, base_action)

    _core.Controller.reset, _core.Controller.act = controller_reset, controller_act
    _core.Policy.act_on_observation = policy_act_on_observation


_python_signatures()


# The actor's tensors (docs/python.md, "Saving a policy"): a state_dict of
# this module layout. PyTorch's BatchNorm1d also keeps num_batches_tracked,
# which the policy does not use.
_UNUSED_BUFFER = "num_batches_tracked"


def _as_array(name, value):
    if hasattr(value, "detach"):  # a torch tensor
        value = value.detach().cpu().numpy()
    try:
        a = np.asarray(value)
    except Exception:
        raise _core.Error(f"save_policy: tensor '{name}' is not an array of numbers") from None
    if a.dtype.kind not in "fiu":
        raise _core.Error(f"save_policy: tensor '{name}' must hold numbers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float32)


def save_policy(file, actor, config=None, overrides=None):
    """Writes `actor` as a policy file that `pathfollow eval --policy`,
    `compare`, `render`, `report`, `--shield` and load_policy drive.

    actor:  a dict {tensor name: array} (numpy arrays or torch tensors) or a
            torch nn.Module (its state_dict) of the documented layout:
            fc1, [bn1], fc2, [bn2], and the heads steer and accel, each fc,
            [bn], out (docs/python.md). Stored as float32.
    config, overrides: the config the actor was trained with (as for
            VectorEnv): its observation scaling, vehicle, action history and
            look-ahead are recorded in the file, its TOML too.
    The file is written atomically by the trainer's own writer."""
    if hasattr(actor, "state_dict") and callable(actor.state_dict):
        actor = actor.state_dict()
    if not hasattr(actor, "items"):
        raise _core.Error("save_policy: actor must be a dict {name: array} or a torch nn.Module, "
                          f"got {type(actor).__name__}")
    names, arrays = [], []
    for name, value in actor.items():
        if not isinstance(name, str):
            raise _core.Error(f"save_policy: a tensor name must be a string, got {type(name).__name__}")
        if name.endswith("." + _UNUSED_BUFFER):
            continue
        names.append(name)
        arrays.append(_as_array(name, value))
    out = file_arg("save_policy: file", file, allow_none=False)
    _core.save_policy(out, names, arrays, *config_args(config, overrides))


def obs_scaling(config=None, overrides=None):
    """The 77 factors a policy file of this config multiplies the
    observation by before its network (train.obs_scale_*, 1 / max steer):
    a float32 array."""
    return _core.obs_scaling(*config_args(config, overrides))
