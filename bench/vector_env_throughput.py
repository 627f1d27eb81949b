#!/usr/bin/env python3
"""Environment steps per second of pathfollow.VectorEnv from Python (random
actions, one core), beside the C++ BM_EnvStep of pathfollow_bench.

    PYTHONPATH=build/python /usr/bin/python3 bench/vector_env_throughput.py [--num-envs 256] [--seconds 5]

Reported: steps/s with actions drawn beforehand (the environment alone),
with actions drawn by numpy every step (what a random-action loop costs),
and the time per vector step. docs/python.md has the measured numbers.
"""

import argparse
import os
import pathlib
import re
import subprocess
import time

import numpy as np

import pathfollow


def measure(vec, actions_for_step, seconds):
    """Steps/s and seconds per vector step, in CPU time of this process (the
    machine may be shared; one thread does all the work)."""
    vec.reset(seed=0)
    for k in range(200):  # warm-up: fills a path cache, reaches a steady mix of episode ages
        vec.step(actions_for_step(k))
    steps, t0 = 0, time.process_time()
    while True:
        for _ in range(50):
            vec.step(actions_for_step(steps))
            steps += 1
        elapsed = time.process_time() - t0
        if elapsed >= seconds:
            return steps * vec.num_envs / elapsed, elapsed / steps


def cpp_env_step(build_dir):
    bench = build_dir / "pathfollow_bench"
    if not bench.exists():
        return None
    out = subprocess.run([str(bench), "--benchmark_filter=^BM_EnvStep/"], capture_output=True, text=True).stdout
    m = re.search(r"items_per_second=([\d.]+)([kMG]?)/s", out)
    if not m:
        return None
    return float(m.group(1)) * {"": 1, "k": 1e3, "M": 1e6, "G": 1e9}[m.group(2)]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--path-seeds", type=int, default=1000, help="the cached-path variant's path_seeds")
    p.add_argument("--build-dir", default=os.environ.get("PATHFOLLOW_BUILD", "build"))
    args = p.parse_args()
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, size=(64, args.num_envs, 2)).astype(np.float32)
    for label, kwargs in (("", {}), (f", path_seeds={args.path_seeds}", {"path_seeds": args.path_seeds})):
        vec = pathfollow.VectorEnv(args.num_envs, **kwargs)
        fixed, t_fixed = measure(vec, lambda k: pool[k % len(pool)], args.seconds)
        drawn, t_drawn = measure(vec, lambda k: rng.uniform(-1, 1, size=(args.num_envs, 2)).astype(np.float32),
                                 args.seconds)
        print(f"VectorEnv({args.num_envs}{label}), random actions drawn beforehand: {fixed / 1e6:.2f} M steps/s "
              f"({t_fixed * 1e6:.0f} us per vector step)")
        print(f"VectorEnv({args.num_envs}{label}), random actions drawn each step:  {drawn / 1e6:.2f} M steps/s "
              f"({t_drawn * 1e6:.0f} us per vector step)")
    cpp = cpp_env_step(pathlib.Path(args.build_dir))
    if cpp:
        print(f"C++ BM_EnvStep (one env, a simple controller):      {cpp / 1e6:.2f} M steps/s")


if __name__ == "__main__":
    main()
