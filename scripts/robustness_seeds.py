#!/usr/bin/env python3
"""Seed table of a robustness study (docs/robustness.md).

    /usr/bin/python3 scripts/robustness_seeds.py ROBUSTNESS.json GROUP=PREFIX ...

Policies are entrants named "policy:FOLDER" (pathfollow robustness names them
after their folder). Each GROUP=PREFIX collects the policies whose folder
starts with PREFIX (e.g. joint=robustj-s) as the seeds of one configuration.
Prints, per configuration and condition, the tracks completed and the
average cte of every seed, their mean and sample standard deviation, and
for the paper's world the Table I columns with the paper's bar.
"""
import json
import statistics
import sys


def mean_sd(values):
    m = statistics.mean(values)
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{m:.3f} ± {sd:.3f}"


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    study = json.load(open(sys.argv[1]))
    groups = [arg.split("=", 1) for arg in sys.argv[2:]]
    rows = {(r["controller"], r["condition"]): r for r in study["results"]}
    conditions = [c["name"] for c in study["conditions"]]
    for name, prefix in groups:
        members = [c for c in study["controllers"] if c.startswith("policy:" + prefix)]
        if not members:
            print(f"no policy matches {prefix}", file=sys.stderr)
            return 1
        print(f"\n**{name}** ({len(members)} seeds: {', '.join(m[7:] for m in members)})\n")
        print("| condition | completed per seed | avg cte [m] (mean ± sd) | worst max cte [m] | avg \\|Δv\\| [m/s] | avg max \\|Δv\\| [m/s] |")
        print("|:---|:---|---:|---:|---:|---:|")
        for cond in conditions:
            rs = [rows[(m, cond)] for m in members]
            done = " ".join(f"{r['completed']}/{len(r['tracks'])}" for r in rs)
            print(f"| {cond} | {done} | {mean_sd([r['avg_cte'] for r in rs])} | "
                  f"{mean_sd([r['worst_max_cte'] for r in rs])} | {mean_sd([r['avg_abs_dv'] for r in rs])} | "
                  f"{mean_sd([r['avg_max_abs_dv'] for r in rs])} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
