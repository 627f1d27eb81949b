"""pathfollow.PathFollowEnv: one environment with the Gymnasium Env contract
(docs/python.md). Everything it computes comes from the C++ core."""

import os
import threading

import numpy as np

from . import _core
from ._gym import Box, Env
from ._config import config_args, file_arg, int_arg, path_seed_count
from ._render import render_rgb

_UNSEEDED = object()


def _path_arrays(path):
    """(x, y, v_ref) float64 arrays of an (N, 3) array, a 3-tuple of arrays or
    a DataFrame/dict with columns x, y, v_ref; None for a CSV file name."""
    if isinstance(path, (str, bytes, os.PathLike)):
        return None
    try:
        if hasattr(path, "keys") and all(k in path for k in ("x", "y", "v_ref")):
            cols = [path["x"], path["y"], path["v_ref"]]
        elif isinstance(path, (tuple, list)) and len(path) == 3:
            cols = list(path)
        else:
            arr = np.asarray(path, dtype=np.float64)
            if arr.ndim != 2 or arr.shape[1] != 3:
                raise _core.Error(f"path: expected an (N, 3) array of x, y, v_ref rows, got shape {arr.shape}")
            cols = [arr[:, 0], arr[:, 1], arr[:, 2]]
        arrays = tuple(np.ascontiguousarray(np.asarray(c, dtype=np.float64)) for c in cols)
    except (TypeError, ValueError, KeyError) as e:
        if isinstance(e, _core.Error):
            raise
        raise _core.Error(f"path: expected a CSV file name, an (N, 3) array of x, y, v_ref rows, three arrays "
                          f"or a DataFrame with columns x, y, v_ref, got {type(path).__name__}") from None
    if any(a.ndim != 1 for a in arrays):
        raise _core.Error("path: x, y and v_ref must be 1-D arrays of the same length")
    return arrays


class PathFollowEnv(Env):
    """The path-following environment: a car, a reference path, 77 numbers of
    observation, a 2-number action in [-1, 1] (steering, acceleration).

    config:    a TOML config file (as `pathfollow --config`), or None
    overrides: {"section.key": value} or ["section.key=value", ...] (as --set)
    path:      a user path driven by every reset: CSV file name, (N, 3) array
               of x, y, v_ref rows, (x, y, v_ref) arrays or a DataFrame
    render_mode: None or "rgb_array"
    path_seeds: None (every generated episode drives a new training path) or
               K: the paths of seeds 0 .. K-1 only, as VectorEnv(path_seeds=K)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, config=None, overrides=None, path=None, render_mode=None, path_seeds=None):
        if render_mode is not None and not (isinstance(render_mode, str) and render_mode in self.metadata["render_modes"]):
            raise _core.Error(f"render_mode {render_mode!r}: must be None or 'rgb_array'")
        self._core = _core.Env(*config_args(config, overrides), path_seed_count(path_seeds))
        self.metadata = dict(self.metadata, render_fps=round(1.0 / self._core.dt))
        self.render_mode = render_mode
        n = self._core.obs_size
        self.observation_space = Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self.action_space = Box(-1.0, 1.0, shape=(_core.ACTION_SIZE,), dtype=np.float32)
        self._default_path = path
        self._stream_seeded = False
        self._trace = []
        self._started = False
        # One call at a time (docs/reliability.md): a step's observation and
        # info are that step's, whichever threads call.
        self._lock = threading.RLock()

    def reset(self, *, seed=None, options=None):
        """Starts an episode. seed seeds the stream of generated (training)
        paths; options={"path": ...} drives a user path, options={"path_seed": k}
        the generated path of seed k (test track k >= 10**12)."""
        with self._lock:
            return self._reset(seed, options)

    def _reset(self, seed, options):
        if seed is not None:
            seed = int_arg("reset: seed", seed, 0, 2**64 - 1)
        if options is not None and not hasattr(options, "keys"):
            raise _core.Error(f"reset: options must be a dict, got {type(options).__name__}")
        super().reset(seed=seed)
        if seed is not None:
            self._core.seed(int(seed))
            self._stream_seeded = True
        elif not self._stream_seeded:
            self._core.seed(int(self.np_random.integers(0, 2**63)))
            self._stream_seeded = True
        options = options or {}
        unknown = set(options) - {"path", "path_seed"}
        if unknown:
            raise _core.Error(f"reset: unknown option(s) {sorted(unknown)} (known: path, path_seed)")
        path = options.get("path", self._default_path)
        if "path_seed" in options:
            self._core.reset_seed(int_arg("reset: options['path_seed']", options["path_seed"], 0, 2**64 - 1))
        elif path is not None:
            arrays = _path_arrays(path)
            if arrays is None:
                self._core.reset_csv(file_arg("reset: path", path, allow_none=False))
            else:
                self._core.reset_path(*arrays)
        else:
            self._core.reset_generated()
        self._started = True
        if self.render_mode is not None:
            self._trace = [self._core.state()[:2]]
        return self._core.observation(), self._core.info()

    def step(self, action):
        """One step of dt; the action is read as float64 (not modified)."""
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise _core.Error(f"env.step: the action must be 2 numbers (steering, acceleration), "
                              f"got {type(action).__name__}") from None
        if a.shape != (_core.ACTION_SIZE,):
            raise _core.Error(f"env.step: the action must have shape (2,) (steering, acceleration), got {a.shape}")
        with self._lock:
            reward, terminated, truncated = self._core.step(a)
            if self.render_mode is not None:
                self._trace.append(self._core.state()[:2])
            return self._core.observation(), reward, terminated, truncated, self._core.info()

    def render(self):
        """rgb_array: an H x W x 3 uint8 image of the path (grey), the driven
        trace (blue) and the car (red)."""
        if self.render_mode is None:
            return None
        with self._lock:
            if not self._started:
                raise _core.Error("render: no episode has started; call reset first")
            x, y, _, _ = self._core.path()
            return render_rgb(x, y, np.array(self._trace, dtype=np.float64).reshape(-1, 2), self._core.state(),
                              self._core.wheelbase)

    def close(self):
        pass

    # What controllers see and the config, for users and tests.
    @property
    def core(self):
        """The C++ environment (for Controller.act / reset)."""
        return self._core

    @property
    def vehicle_state(self):
        """The true state (x, y, theta, v, delta) [m, m, rad, m/s, rad]."""
        return self._core.state()

    @property
    def path(self):
        """The current path: (x, y, v_ref, s) arrays."""
        return self._core.path()

    def config_toml(self):
        """The resolved config as TOML (as every run folder's config.toml)."""
        return self._core.config_toml()
