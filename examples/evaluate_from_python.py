#!/usr/bin/env python3
"""Evaluate the shipped policy (models/default) and the classical controllers
from Python, on the test tracks and on a path of your own, with the results
in pandas and the trajectories plotted with matplotlib.

    PYTHONPATH=build/python python3 examples/evaluate_from_python.py --out runs/py_eval
    PYTHONPATH=build/python python3 examples/evaluate_from_python.py --path my_path.csv
"""

import argparse
import pathlib

import matplotlib
matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import pathfollow

REPO = pathlib.Path(__file__).resolve().parents[1]


def s_curve_path():
    """A user path: two opposite 40 m-radius bends at 8 m/s, as a DataFrame."""
    s = np.arange(0.0, 250.0, 1.0)
    curvature = np.where(s < 125.0, 1.0 / 40.0, -1.0 / 40.0) * (s > 20.0)
    heading = np.cumsum(curvature)  # 1 m steps
    x, y = np.cumsum(np.cos(heading)), np.cumsum(np.sin(heading))
    return pd.DataFrame({"x": x - x[0], "y": y - y[0], "v_ref": np.full_like(s, 8.0)})


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", default=str(REPO / "models" / "default" / "policy.safetensors"))
    p.add_argument("--tracks", type=int, default=10)
    p.add_argument("--path", default=None, help="a path CSV (x,y,v_ref); default: an S-curve made here")
    p.add_argument("--out", default="runs/py_eval")
    args = p.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    entrants = {"ddpg": pathfollow.load_policy(args.policy)}
    entrants.update({name: name for name in pathfollow.controller_names()})

    # The test tracks: one row per controller and track, as comparison.csv.
    frames = []
    for label, controller in entrants.items():
        r = pathfollow.evaluate(controller, tracks=args.tracks, keep_log=False)
        frames.append(r.tracks_frame().assign(controller=label))
    tracks = pd.concat(frames, ignore_index=True)
    tracks.to_csv(out / "test_tracks.csv", index=False)
    summary = tracks.groupby("controller", sort=False).agg(
        completed=("end_reason", lambda e: int((e == "path_completed").sum())),
        avg_cte=("avg_cte", "mean"), max_cte=("max_cte", "max"), avg_abs_dv=("avg_abs_dv", "mean"))
    print(f"test tracks ({args.tracks}):\n{summary.to_string(float_format='%.3f')}\n")

    # The user path.
    path = args.path if args.path else s_curve_path()
    fig, (ax_xy, ax_cte) = plt.subplots(1, 2, figsize=(12, 5))
    for label, controller in entrants.items():
        r = pathfollow.evaluate(controller, path=path)
        log = r.log_frame(0)
        if label == "ddpg":
            ax_xy.plot(r.paths[0]["x"], r.paths[0]["y"], color="0.6", lw=4, label="path")
        ax_xy.plot(log["x"], log["y"], lw=1, label=label)
        ax_cte.plot(log["s"], log["signed_cte"], lw=1, label=label)
        t = r.tracks[0]
        print(f"user path, {label:12s}: {t['end_reason']:15s} avg cte {t['avg_cte']:.3f} m, "
              f"max cte {t['max_cte']:.3f} m, avg |dv| {t['avg_abs_dv']:.3f} m/s")
    ax_xy.set(xlabel="x [m]", ylabel="y [m]", title="user path", aspect="equal")
    ax_cte.set(xlabel="s [m]", ylabel="signed cte [m]", title="cross-track error (left +)")
    ax_xy.legend()
    ax_cte.legend()
    fig.tight_layout()
    fig.savefig(out / "user_path.png", dpi=100)
    print(f"wrote {out / 'test_tracks.csv'} and {out / 'user_path.png'}")
    return tracks, summary


if __name__ == "__main__":
    main()
