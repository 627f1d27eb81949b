#!/usr/bin/env python3
"""Reads a pathfollow policy file with numpy alone and runs the actor.

    python3 python/read_policy.py POLICY.safetensors [OBS.csv]

The file is in the safetensors layout: an 8-byte little-endian header length
N, a JSON header of N bytes, then raw little-endian float32 tensors. The
header's "__metadata__" holds "settings" (JSON: actor settings, observation
scaling, vehicle) and "config" (the training run's TOML).

Without OBS.csv it prints the tensors and settings. With OBS.csv (rows of 77
raw observations, SI units, as the environment returns them) it prints one
"steer,accel" action per row, computed here in numpy: the same numbers the
C++ PolicyController gives (the test suite checks this). A policy trained
with an action history (settings "env": {"action_history": k}) also sees
its own last k actions, clipped to [-1, 1], newest first; this script keeps
that history itself, so the rows must be consecutive steps of one episode
from its start (docs/environment.md has the layout). A policy trained with
"env": {"lookahead_past_end": "extend"} expects observations built that way
(an environment with env.lookahead_past_end = "extend").

A residual policy (settings "residual": {"base": ..., "steer": s, "accel": a,
...}, docs/training.md) corrects a classical controller's action: each row
of OBS.csv then holds the 77 observations followed by the base controller's
action (steer, accel) for the same step, as the C++ base computes it
(pathfollow.Policy's base_action); the network sees it after the history,
and the printed action is clip(base + (s, a) * network, -1, 1), the command
sent (which the history remembers).

An adaptive MPC's file ("format": "pathfollow-adaptive-mpc", docs/robustness.md)
holds the actuator estimator, the same network: each row of OBS.csv is then
one window of 4 * window numbers (per step, oldest first: steering command,
measured steering angle / max steer, acceleration command, measured
acceleration / max accel), and the script prints the estimate
"dead_time,steer_lag" in seconds, as the C++ ActuatorEstimator computes it.
"""
import json
import sys

import numpy as np


def load_policy(path):
    with open(path, "rb") as f:
        data = f.read()
    n = int.from_bytes(data[:8], "little")
    header = json.loads(data[8:8 + n])
    meta = header.pop("__metadata__", {})
    base = 8 + n
    tensors = {}
    for name, info in header.items():
        if info["dtype"] != "F32":
            raise ValueError(f"{path}: tensor {name} has dtype {info['dtype']}")
        b, e = info["data_offsets"]
        tensors[name] = np.frombuffer(data[base + b:base + e], dtype="<f4").reshape(info["shape"])
    return tensors, meta


def shift_history(history, action):
    """The last actions, newest first, after `action` (clipped)."""
    if history.size == 0:
        return history
    return np.concatenate([np.clip(action, -1.0, 1.0), history[:-2]])


def scale_observation(obs, scaling):
    obs = np.asarray(obs, dtype=np.float32)
    out = np.empty(77, dtype=np.float32)
    out[:50] = obs[:50] * np.float32(scaling["position"])
    out[50:75] = obs[50:75] * np.float32(scaling["speed"])
    out[75] = obs[75] * np.float32(scaling["v"])
    out[76] = obs[76] * np.float32(scaling["delta"])
    return out


def actor_forward(t, x, batch_norm, eps=1e-5):
    """The actor (docs/training.md) in evaluation mode (running BN statistics)."""
    def linear(prefix, h):
        return t[prefix + ".weight"] @ h + t[prefix + ".bias"]

    def bn(prefix, h):
        if not batch_norm:
            return h
        return (h - t[prefix + ".running_mean"]) / np.sqrt(t[prefix + ".running_var"] + eps) * \
            t[prefix + ".weight"] + t[prefix + ".bias"]

    relu = lambda h: np.maximum(h, 0)
    h = bn("bn1", relu(linear("fc1", x)))
    h = bn("bn2", relu(linear("fc2", h)))
    out = []
    for head in ("steer", "accel"):
        g = bn(head + ".bn", relu(linear(head + ".fc", h)))
        out.append(np.tanh(linear(head + ".out", g))[0])
    return np.array(out)


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    tensors, meta = load_policy(sys.argv[1])
    settings = json.loads(meta["settings"])
    if len(sys.argv) == 2:
        for name, arr in sorted(tensors.items()):
            print(f"{name} {list(arr.shape)}")
        print(json.dumps(settings, indent=2))
        return 0
    obs_rows = np.loadtxt(sys.argv[2], delimiter=",", ndmin=2)
    if meta.get("format") == "pathfollow-adaptive-mpc":
        est = settings["estimator"]
        width = 4 * est["window"]
        if obs_rows.shape[1] != width:
            print(f"{sys.argv[2]}: rows of {obs_rows.shape[1]} numbers; this estimator reads windows of {width}",
                  file=sys.stderr)
            return 2
        for row in obs_rows:
            y = actor_forward(tensors, row.astype(np.float32), False).astype(np.float64)
            frac = np.clip(0.5 * (y + 1.0), 0.0, 1.0)
            print(f"{frac[0] * est['max_delay']:.9g},{frac[1] * est['max_steer_lag']:.9g}")
        return 0
    history = np.zeros(2 * settings.get("env", {}).get("action_history", 0))
    residual = settings.get("residual")
    width = 77 + (2 if residual else 0)
    if obs_rows.shape[1] != width:
        print(f"{sys.argv[2]}: rows of {obs_rows.shape[1]} numbers; this policy needs {width}"
              + (" (77 observations and its base's action)" if residual else ""), file=sys.stderr)
        return 2
    for row in obs_rows:
        parts = [scale_observation(row[:77], settings["obs_scaling"]), history.astype(np.float32)]
        if residual:
            base = row[77:79]
            parts.append(base.astype(np.float32))
        x = np.concatenate(parts)
        a = actor_forward(tensors, x, settings["actor"]["batch_norm"]).astype(np.float64)
        if residual:
            scale = np.array([residual["steer"], residual["accel"]])
            a = np.clip(base + scale * np.clip(a, -1.0, 1.0), -1.0, 1.0)
        history = shift_history(history, a)
        print(f"{a[0]:.9g},{a[1]:.9g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
