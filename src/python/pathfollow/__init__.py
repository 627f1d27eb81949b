"""pathfollow from Python: the path-following environment (Gymnasium API), a
fast vector environment, the classical controllers, trained policies, the
evaluation harness and the trainer, all running in the C++ core.
See docs/python.md."""

from ._core import __version__, ARITHMETIC, ACTION_SIZE, END_REASONS, LOOKAHEAD_WAYPOINTS, OBS_SIZE, AdaptiveMpc, Controller, Error, Policy
from ._gym import HAVE_GYMNASIUM, register_with_gymnasium
from .api import EvalResult, controller_names, evaluate, import_opendrive, load_policy, make_controller, train
from ._policy import obs_scaling, save_policy, shipped_models
from .env import PathFollowEnv
from .vector import VectorEnv

ENV_ID = "pathfollow/PathFollow-v0"
register_with_gymnasium(ENV_ID, "pathfollow.env:PathFollowEnv")

__all__ = ["PathFollowEnv", "VectorEnv", "make_controller", "load_policy", "save_policy", "shipped_models", "obs_scaling",
           "evaluate", "train", "import_opendrive",
           "controller_names", "EvalResult", "Controller", "Policy", "AdaptiveMpc", "Error", "END_REASONS", "OBS_SIZE",
           "ACTION_SIZE", "LOOKAHEAD_WAYPOINTS", "HAVE_GYMNASIUM", "ENV_ID", "ARITHMETIC"]
