"""Gymnasium's base classes and spaces when gymnasium is importable, else
minimal stand-ins with the same behaviour for what pathfollow uses
(docs/python.md, "Without gymnasium")."""

import numpy as np

try:
    import gymnasium as _gymnasium
except ImportError:  # not packaged in Debian 12
    _gymnasium = None

HAVE_GYMNASIUM = _gymnasium is not None


def _check_seed(seed):
    if seed is not None and not (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
        raise ValueError(f"seed must be a non-negative integer or None, got {seed!r}")


def _np_random(seed=None):
    """A numpy Generator as gymnasium.utils.seeding.np_random makes it."""
    _check_seed(seed)
    seq = np.random.SeedSequence(None if seed is None else int(seed))
    return np.random.Generator(np.random.PCG64(seq)), seq.entropy


if HAVE_GYMNASIUM:
    Env = _gymnasium.Env
    Box = _gymnasium.spaces.Box
    BaseVectorEnv = _gymnasium.vector.VectorEnv
    from gymnasium.vector.utils import batch_space
    try:
        from gymnasium.vector import AutoresetMode
        NEXT_STEP = AutoresetMode.NEXT_STEP
    except ImportError:  # gymnasium 1.0 names the mode in metadata only
        NEXT_STEP = "NextStep"
else:
    NEXT_STEP = "NextStep"

    class Box:
        """A box of float values: low <= x <= high elementwise, of one shape and dtype."""

        def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
            self.dtype = np.dtype(dtype)
            if shape is None:
                shape = np.shape(low)
            self.shape = tuple(int(n) for n in shape)
            self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
            self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
            self._np_random = None
            if seed is not None:
                self.seed(seed)

        @property
        def np_random(self):
            if self._np_random is None:
                self.seed()
            return self._np_random

        def seed(self, seed=None):
            self._np_random, entropy = _np_random(seed)
            return entropy

        def sample(self):
            """Uniform in a bounded box; normal where a side is unbounded."""
            bounded = np.isfinite(self.low) & np.isfinite(self.high)
            out = self.np_random.normal(size=self.shape)
            out[bounded] = self.np_random.uniform(self.low[bounded], self.high[bounded])
            return out.astype(self.dtype)

        def contains(self, x):
            if not isinstance(x, np.ndarray):
                try:
                    x = np.asarray(x, dtype=self.dtype)
                except (ValueError, TypeError, OverflowError):
                    return False
            return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self.shape
                        and np.all(x >= self.low) and np.all(x <= self.high))

        def __contains__(self, x):
            return self.contains(x)

        def __eq__(self, other):
            return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                    and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

        def __repr__(self):
            return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    def batch_space(space, n):
        reps = (n,) + (1,) * len(space.shape)
        return Box(np.tile(space.low, reps), np.tile(space.high, reps), dtype=space.dtype)

    class _Seeded:
        _np_random = None
        _np_random_seed = None

        @property
        def np_random(self):
            if self._np_random is None:
                self._np_random, self._np_random_seed = _np_random()
            return self._np_random

        @np_random.setter
        def np_random(self, value):
            self._np_random = value
            self._np_random_seed = -1

        @property
        def np_random_seed(self):
            if self._np_random_seed is None:
                self._np_random, self._np_random_seed = _np_random()
            return self._np_random_seed

        @property
        def unwrapped(self):
            return self

        def __enter__(self):
            return self

        def __exit__(self, *args):
            self.close()
            return False

    class Env(_Seeded):
        """gymnasium.Env's contract: reset(seed=...) seeds np_random."""

        metadata = {"render_modes": []}
        render_mode = None
        spec = None

        def reset(self, *, seed=None, options=None):
            if seed is not None:
                self._np_random, self._np_random_seed = _np_random(seed)

        def close(self):
            pass

    class BaseVectorEnv(_Seeded):
        """gymnasium.vector.VectorEnv's contract."""

        metadata = {}
        spec = None
        render_mode = None
        closed = False

        def reset(self, *, seed=None, options=None):
            if seed is not None:
                self._np_random, self._np_random_seed = _np_random(seed)

        def close(self, **kwargs):
            if self.closed:
                return
            self.close_extras(**kwargs)
            self.closed = True

        def close_extras(self, **kwargs):
            pass


def register_with_gymnasium(env_id, entry_point):
    """Registers the environment id with gymnasium (when present), once."""
    if not HAVE_GYMNASIUM:
        return False
    if env_id not in _gymnasium.envs.registry:
        _gymnasium.register(id=env_id, entry_point=entry_point)
    return True
