"""pathfollow.VectorEnv: num_envs environments stepped in one C++ call with
the GIL released, with Gymnasium 1.x's VectorEnv interface and its default
next-step autoreset (docs/python.md, "Autoreset")."""

import threading

import numpy as np

from . import _core
from ._config import config_args, int_arg, path_seed_count
from ._gym import NEXT_STEP, BaseVectorEnv, Box, batch_space

_INFO_KEYS = ("cte", "v_ref", "s", "progress", "end_reason", "path_seed")


class VectorEnv(BaseVectorEnv):
    """num_envs independent PathFollowEnvs of one config.

    reset(seed=s) seeds environment i with s + i (as gymnasium's
    SyncVectorEnv does), so environment i drives the same paths as
    PathFollowEnv().reset(seed=s + i). step(actions) takes a (num_envs, 2)
    array and returns observations (num_envs, obs_size) float32, rewards
    float64, terminations and truncations bool, and infos: a dict of arrays
    (cte, v_ref, s, progress, end_reason codes into pathfollow.END_REASONS,
    path_seed), each with its gymnasium "_key" mask (all True).

    Autoreset (next step): an environment whose episode ended in step t is
    reset in step t + 1 instead of stepped; its action there is ignored and
    it reports the new episode's first observation, reward 0, both flags False.

    path_seeds=K: episodes drive the paths of seeds 0 .. K-1 only, each
    generated once and kept in memory (about 13 kB a path); None: a new
    training path every episode, generated as far as the episode drives it
    (docs/environment.md, "Reference paths").
    """

    def __init__(self, num_envs, config=None, overrides=None, path_seeds=None):
        num_envs = int_arg("VectorEnv: num_envs", num_envs, 1, 1_000_000)
        self._core = _core.VectorEnv(num_envs, *config_args(config, overrides), path_seed_count(path_seeds))
        self.num_envs = self._core.num_envs
        self.single_observation_space = Box(-np.inf, np.inf, shape=(self._core.obs_size,), dtype=np.float32)
        self.single_action_space = Box(-1.0, 1.0, shape=(_core.ACTION_SIZE,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {"autoreset_mode": NEXT_STEP, "render_modes": [],
                         "render_fps": round(1.0 / self._core.dt)}
        self._started = False
        # One reset or step at a time (docs/reliability.md); the core's own
        # lock also serialises callers of _core.VectorEnv.
        self._lock = threading.Lock()

    def reset(self, *, seed=None, options=None):
        """seed: None (continue each environment's stream; random seeds the
        first time), an int s (environment i gets s + i) or a list of ints."""
        if options:
            raise _core.Error(f"VectorEnv.reset: options are not supported, got {sorted(options)}")
        with self._lock:
            if seed is None:
                seeds = None if self._started else self.np_random.integers(0, 2**63, size=self.num_envs,
                                                                           dtype=np.uint64)
            elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
                seed = int_arg("VectorEnv.reset: seed", seed, 0, 2**64 - self.num_envs)
                super().reset(seed=seed)
                seeds = np.arange(self.num_envs, dtype=np.uint64) + np.uint64(seed)
            else:
                seeds = np.asarray(seed) if isinstance(seed, (list, tuple, np.ndarray)) else np.zeros(0)
                if seeds.shape != (self.num_envs,) or seeds.dtype.kind not in "iu" or (seeds < 0).any():
                    raise _core.Error(f"VectorEnv.reset: seed must be None, an int or {self.num_envs} "
                                      f"non-negative ints, got {type(seed).__name__}")
                seeds = seeds.astype(np.uint64)
            out = self._core.reset(seeds)
            self._started = True
        return out[0], self._infos(out)

    def step(self, actions):
        """Steps every environment (float32 actions are read as they are,
        others as float64; the array is not modified)."""
        if isinstance(actions, np.ndarray):
            a = actions
        else:
            try:
                a = np.asarray(actions, dtype=np.float64)
            except (TypeError, ValueError):
                raise _core.Error(f"VectorEnv.step: actions must be a ({self.num_envs}, 2) array of numbers, "
                                  f"got {type(actions).__name__}") from None
        with self._lock:
            out = self._core.step(a)
        return out[0], out[1], out[2], out[3], self._infos(out)

    def _infos(self, out):
        # The masks are rows of one new array: separate, writable, and
        # allocated at once (a per-step cost of 256 environments).
        masks = np.ones((len(_INFO_KEYS), self.num_envs), dtype=bool)
        infos = {}
        for key, value, mask in zip(_INFO_KEYS, out[4:], masks):
            infos[key] = value
            infos["_" + key] = mask
        return infos

    def close_extras(self, **kwargs):
        pass

    def __repr__(self):
        return f"pathfollow.VectorEnv(num_envs={self.num_envs})"
