"""Controllers, policies, the evaluation harness and the trainer from Python
(docs/python.md). All of it runs in C++: a Python callable is measured by the
same harness and metrics as `pathfollow eval`."""

import json
import threading

import numpy as np

from . import _core
from ._config import config_args, file_arg, float_arg, int_arg, text_arg
from ._policy import policy_file
from .env import _path_arrays


def controller_names():
    """The registered classical controllers ("pure_pursuit", "stanley", "mpc")."""
    return list(_core.controller_names())


def make_controller(name, config=None, overrides=None):
    """A registered controller with the settings of its config section."""
    return _core.make_controller(text_arg("make_controller: name", name), *config_args(config, overrides))


def load_policy(file, delay_compensation=0.0, steer_lag=0.0, accel_lag=0.0):
    """A trained policy (.safetensors, e.g. models/default/policy.safetensors),
    or an adaptive MPC's file (models/adaptive_mpc/policy.safetensors; its
    `estimate` is the (dead time, steering lag) it plans with). A shipped
    model by its name: "default", "extended", "robust", "adaptive_mpc"
    (pathfollow.shipped_models()).

    A Policy is called as policy(obs) or policy.predict(obs) (one
    observation or a batch, as Stable-Baselines3's predict).

    delay_compensation, steer_lag, accel_lag [s]: the nominal actuator it is
    told (policy.delay_compensation, policy.steer_lag, policy.accel_lag);
    a residual policy's base controller is told them, an adaptive MPC starts
    from them, another policy acts on the state predicted through the dead
    time."""
    told = (float_arg("load_policy: delay_compensation", delay_compensation),
            float_arg("load_policy: steer_lag", steer_lag), float_arg("load_policy: accel_lag", accel_lag))
    return _core.load_policy(policy_file("load_policy: file", file), *told)


class EvalResult:
    """One evaluation: `metrics` is results.json as a dict (same numbers as
    `pathfollow eval`), `tracks` its per-track rows with each track's
    `episode_return`, `average` its average, `logs[i]` track i's per-step
    log (the columns of track_NN.csv as float64 arrays), `paths[i]` its
    waypoints, `timing` the compute time per step.

    `episode_returns` is each track's return (the sum of the environment's
    reward over the episode, the config's [reward]), `mean_return` and
    `std_return` their mean and standard deviation (numpy's, ddof 0, as
    Stable-Baselines3's evaluate_policy reports them)."""

    def __init__(self, raw):
        self._json = raw["results_json"]
        self.metrics = json.loads(self._json)
        self.controller = self.metrics["controller"]
        self.episode_returns = np.array([t["episode_return"] for t in raw["tracks"]], dtype=np.float64)
        self.tracks = [dict(t, episode_return=float(r)) for t, r in zip(self.metrics["tracks"], self.episode_returns)]
        self.mean_return = float(np.mean(self.episode_returns)) if len(self.episode_returns) else float("nan")
        self.std_return = float(np.std(self.episode_returns)) if len(self.episode_returns) else float("nan")
        self.average = self.metrics["average"]
        self.completed = sum(t["end_reason"] == "path_completed" for t in self.tracks)
        self.logs = [t["log"] for t in raw["tracks"]]
        self.paths = [t["path"] for t in raw["tracks"]]
        self.act_seconds = [t["act_seconds"] for t in raw["tracks"]]
        self.timing = json.loads(raw["timing_json"])
        self.markdown = raw["results_md"]

    def to_json(self):
        """The text of results.json."""
        return self._json

    def tracks_frame(self):
        """The per-track metrics as a pandas DataFrame (one row per track)."""
        import pandas as pd
        return pd.DataFrame(self.tracks)

    def log_frame(self, track=0):
        """Track `track`'s per-step log as a pandas DataFrame."""
        import pandas as pd
        return pd.DataFrame(self.logs[track])

    def __repr__(self):
        a = self.average
        return (f"EvalResult({self.controller}: {self.completed}/{len(self.tracks)} completed, "
                f"avg cte {a['avg_cte']:.3f} m, avg |dv| {a['avg_abs_dv']:.3f} m/s, "
                f"return {self.mean_return:.2f} +- {self.std_return:.2f})")


def evaluate(controller, tracks=None, first_seed=None, path=None, config=None, overrides=None,
             keep_log=True, out=None):
    """Drives `controller` on the test tracks (or on `path`) with the C++
    harness and returns an EvalResult.

    controller: a registered controller name, make_controller(...),
                load_policy(...), or a callable obs -> action (obs as
                PathFollowEnv returns it; a reset() method is called before
                each track; a `name` attribute names it)
    tracks, first_seed: the test tracks (eval.tracks, eval.first_seed)
    path:       a user path instead (CSV file, (N, 3) array, arrays, DataFrame)
    out:        also write results.{json,md,csv}, track logs and config.toml
                there, as `pathfollow eval --out` does
    """
    extra = []
    if tracks is not None:
        extra.append(f"eval.tracks={int_arg('evaluate: tracks', tracks)}")
    if first_seed is not None:
        extra.append(f"eval.first_seed={int_arg('evaluate: first_seed', first_seed)}")
    file, sets = config_args(config, overrides, extra)
    if isinstance(controller, (str, bytes)):
        controller = _core.make_controller(text_arg("evaluate: controller", controller), file, sets)
    path_csv, path_arrays = b"", None
    if path is not None:
        path_arrays = _path_arrays(path)
        if path_arrays is None:
            path_csv = file_arg("evaluate: path", path, allow_none=False)
    raw = _core.evaluate(controller, file, sets, path_csv, path_arrays, bool(keep_log), file_arg("evaluate: out", out))
    return EvalResult(raw)


def train(out, config=None, overrides=None, resume=False, stop_after_episodes=None, quiet=False, callback=None):
    """Runs (or with resume=True continues) a training run in folder `out`,
    as `pathfollow train --no-eval` does; returns its summary as a dict.
    Ctrl-C writes a checkpoint and raises KeyboardInterrupt.

    callback: called on the training thread after each episode with a dict
    {"kind": "episode", and progress.csv's columns} and after each
    validation with {"kind": "validation", validation.csv's columns,
    "mean_return", "mean_steps"} (numbers as int or float). Returning False
    stops the run with a checkpoint (the summary's "finished" is False;
    resume=True continues it); an exception it raises stops the run the same
    way and is raised from train() once the checkpoint is written."""
    file, sets = config_args(config, overrides)
    stop = -1 if stop_after_episodes is None else int_arg("train: stop_after_episodes", stop_after_episodes, 0, 2**31 - 1)
    if callback is not None and not callable(callback):
        raise _core.Error(f"train: callback must be callable, got {type(callback).__name__}")
    return _core.train(file_arg("train: out", out, allow_none=False), file, sets, bool(resume), stop, not quiet,
                       threading.current_thread() is threading.main_thread(), callback)


def import_opendrive(file, road=None, lane=None, start=0.0, length=None, spacing=None, max_lateral_accel=None,
                     speed=None, config=None, overrides=None):
    """The path along a lane of an OpenDRIVE map, as `pathfollow path import`
    writes it: (x, y, v_ref) float64 arrays, which evaluate(path=...) and
    PathFollowEnv.reset(options={"path": ...}) take.

    road:     a road id or a list of linked road ids in driving order
              (default: the first road of the file)
    lane:     the lane id in the first road (default: the rightmost driving
              lane in the road's direction); positive lanes drive against it
    start:    [m] where the path starts, along the lane centre (`--from`)
    length:   [m] its length (default: to the end of the last road)
    spacing, max_lateral_accel: default path.waypoint_spacing and
              path.max_lateral_accel of the config; 0 turns the cap off
    speed:    [m/s] a constant v_ref instead of the map's speed limits
    """
    config_file, sets = config_args(config, overrides)
    what = "import_opendrive"
    if road is None:
        roads = []
    elif isinstance(road, (str, bytes)):
        roads = [text_arg(f"{what}: road", road)]
    elif isinstance(road, (int, np.integer)) and not isinstance(road, (bool, np.bool_)):
        roads = [str(int(road)).encode()]
    else:
        try:
            items = list(road)
        except TypeError:
            raise _core.Error(f"{what}: road must be an id or a list of ids, got {type(road).__name__}") from None
        roads = [text_arg(f"{what}: road", r) if isinstance(r, (str, bytes)) else str(int_arg(f"{what}: road", r)).encode()
                 for r in items]
    # The core takes a negative value for "the config's"; a negative one given
    # here is an error, not the default.
    if spacing is not None and float_arg(f"{what}: spacing", spacing) < 0:
        raise _core.Error(f"{what}: spacing = {spacing}: must be > 0")
    if max_lateral_accel is not None and float_arg(f"{what}: max_lateral_accel", max_lateral_accel) < 0:
        raise _core.Error(f"{what}: max_lateral_accel = {max_lateral_accel}: must be >= 0 (0: no cap)")
    return _core.import_opendrive(file_arg(f"{what}: file", file, allow_none=False), roads,
                                  0 if lane is None else int_arg(f"{what}: lane", lane),
                                  float_arg(f"{what}: start", start),
                                  0.0 if length is None else float_arg(f"{what}: length", length),
                                  -1.0 if spacing is None else float_arg(f"{what}: spacing", spacing),
                                  -1.0 if max_lateral_accel is None else float_arg(f"{what}: max_lateral_accel",
                                                                                    max_lateral_accel),
                                  0.0 if speed is None else float_arg(f"{what}: speed", speed), config_file, sets)
