#!/usr/bin/env python3
"""One row per controller over every condition of a robustness study.

  scripts/robustness_summary.py RUN/robustness.json [--group GROUP]

Reads the robustness.json that `pathfollow robustness` writes and prints,
per controller (column of its table), over all conditions (or those of one
group): the tracks completed over all episodes, the mean over conditions of
the average cte and of the average |dv|, and the worst max cte of any track.
"""
import argparse
import json
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("file", help="robustness.json of `pathfollow robustness`")
    ap.add_argument("--group", help="only the conditions of this group")
    a = ap.parse_args()
    try:
        with open(a.file, encoding="utf-8") as f:
            study = json.load(f)
        groups = {c["name"]: c["group"] for c in study["conditions"]}
        rows = [r for r in study["results"] if a.group is None or groups[r["condition"]] == a.group]
        controllers = study["controllers"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        sys.exit(f"robustness_summary: {a.file}: not a robustness.json ({e})")
    if not rows:
        sys.exit(f"robustness_summary: {a.file}: no condition in group {a.group!r}")
    print("| controller | completed | mean avg cte [m] | mean avg \\|Δv\\| [m/s] | worst max cte [m] |")
    print("|:---|---:|---:|---:|---:|")
    for name in controllers:
        mine = [r for r in rows if r["controller"] == name]
        done = sum(r["completed"] for r in mine)
        episodes = sum(len(r["tracks"]) for r in mine)
        cte = sum(r["avg_cte"] for r in mine) / len(mine)
        dv = sum(r["avg_abs_dv"] for r in mine) / len(mine)
        worst = max(r["worst_max_cte"] for r in mine)
        print(f"| {name} | {done}/{episodes} | {cte:.3f} | {dv:.3f} | {worst:.3f} |")


if __name__ == "__main__":
    main()
