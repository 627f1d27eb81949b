#!/usr/bin/python3
"""The learner study of docs/algorithms.md: evaluates training runs of each
algorithm on the 10 test tracks and on 100 validation tracks, prints mean +-
sd tables (markdown) and draws the training curves of all algorithms in one
figure.

usage: /usr/bin/python3 scripts/algorithms_study.py PATHFOLLOW OUT_DIR RUN...
Each RUN is a finished run folder named <algorithm>_s<seed>; OUT_DIR gets
<run>/{test,validation}/ (pathfollow eval results), tables.md and
training_curves.svg / .png.
"""
import csv
import json
import os
import subprocess
import sys
from collections import defaultdict

import numpy as np

VALIDATION_FIRST_SEED = 2_000_000_000_000  # kValidationSeedBase (src/train/trainer.h)


def evaluate(pathfollow, policy, out, tracks=None, first_seed=None):
    if not os.path.exists(os.path.join(out, "results.json")):
        cmd = [pathfollow, "eval", "--policy", policy, "--out", out, "--quiet"]
        if tracks:
            cmd += ["--tracks", str(tracks), "--first-seed", str(first_seed)]
        subprocess.run(cmd, check=True)
    with open(os.path.join(out, "results.json")) as f:
        r = json.load(f)
    tracks = r["tracks"]
    return {
        "completed": sum(t["end_reason"] == "path_completed" for t in tracks),
        "n": len(tracks),
        "avg_cte": np.mean([t["avg_cte"] for t in tracks]),
        "max_cte": np.mean([t["max_cte"] for t in tracks]),
        "worst_max_cte": max(t["max_cte"] for t in tracks),
        "avg_abs_dv": np.mean([t["avg_abs_dv"] for t in tracks]),
        "max_abs_dv": np.mean([t["max_abs_dv"] for t in tracks]),
    }


def ms(values, decimals=3):
    v = np.asarray(values, dtype=float)
    sd = v.std(ddof=1) if len(v) > 1 else 0.0
    return "%.*f ± %.*f" % (decimals, v.mean(), decimals, sd)


def table(rows_by_algo, title):
    keys = ["avg_cte", "max_cte", "worst_max_cte", "avg_abs_dv", "max_abs_dv"]
    out = ["#### " + title, "",
           "| Algorithm | Seeds | Completed | Avg cte [m] | Avg max cte [m] | Worst max cte [m] | Avg \\|Δv\\| [m/s] "
           "| Avg max \\|Δv\\| [m/s] |",
           "|:---|---:|---:|---:|---:|---:|---:|---:|"]
    for algo, rows in rows_by_algo.items():
        completed = ms([r["completed"] for r in rows], 1) + " / %d" % rows[0]["n"]
        out.append("| %s | %d | %s | %s |" % (algo, len(rows), completed, " | ".join(ms([r[k] for r in rows]) for k in keys)))
    return "\n".join(out) + "\n"


def curves(runs, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colors = {"ddpg": "tab:blue", "td3": "tab:orange", "sac": "tab:green"}
    fig, ax = plt.subplots(figsize=(8, 4.5))
    by_algo = defaultdict(list)
    for run in runs:
        with open(os.path.join(run, "progress.csv")) as f:
            rows = list(csv.DictReader(f))
        ep = np.array([int(r["episode"]) for r in rows])
        rps = np.array([float(r["reward_per_step"]) for r in rows])
        k = 50
        smooth = np.convolve(rps, np.ones(k) / k, mode="valid")
        algo = os.path.basename(run.rstrip("/")).split("_s")[0]
        by_algo[algo].append(smooth)
        ax.plot(ep[k - 1:], smooth, color=colors.get(algo, "gray"), alpha=0.35, lw=0.8)
    for algo, series in by_algo.items():
        n = min(len(s) for s in series)
        mean = np.mean([s[:n] for s in series], axis=0)
        ax.plot(np.arange(n) + 49, mean, color=colors.get(algo, "gray"), lw=2, label="%s (mean of %d)" % (algo, len(series)))
    ax.set_xlabel("episode")
    ax.set_ylabel("reward per step (mean of the last 50 episodes)")
    ax.set_title("Training curves, same schedule and hyperparameters")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "training_curves.svg"))
    fig.savefig(os.path.join(out_dir, "training_curves.png"), dpi=110)


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    pathfollow, out_dir, runs = sys.argv[1], sys.argv[2], sys.argv[3:]
    os.makedirs(out_dir, exist_ok=True)
    test, val = defaultdict(list), defaultdict(list)
    for run in runs:
        name = os.path.basename(run.rstrip("/"))
        algo = name.split("_s")[0]
        policy = os.path.join(run, "policy.safetensors")
        test[algo].append(evaluate(pathfollow, policy, os.path.join(out_dir, name, "test")))
        val[algo].append(evaluate(pathfollow, policy, os.path.join(out_dir, name, "validation"), 100,
                                  VALIDATION_FIRST_SEED))
    text = table(test, "The 10 test tracks") + "\n" + table(val, "100 validation tracks (seeds 2e12 ...)")
    with open(os.path.join(out_dir, "tables.md"), "w") as f:
        f.write(text)
    print(text)
    curves(runs, out_dir)


if __name__ == "__main__":
    main()
