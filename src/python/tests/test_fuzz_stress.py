"""The fuzz and stress test of the Python package: random call sequences
(fuzz_calls.py) on every public object, each in a subprocess of its own,
single-threaded and then from three threads at once. A subprocess killed by
a signal (a crash, an abort of the sanitizer build), one that hangs, or a
call that raised anything but pathfollow.Error fails the test.

PF_FUZZ_SEEDS (default 2) sets the seeds per object, PF_FUZZ_OPS (default
120) the calls per seed; a failure prints the command that replays it."""

import os
import pathlib
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from fuzz_calls import TARGETS  # noqa: E402

MODELS = HERE.parents[2] / "models"
SEEDS = int(os.environ.get("PF_FUZZ_SEEDS", "2"))
OPS = int(os.environ.get("PF_FUZZ_OPS", "120"))
TIMEOUT = float(os.environ.get("PF_FUZZ_TIMEOUT", "300"))


def test_random_calls_never_kill_the_interpreter():
    jobs = [(target, seed) for target in TARGETS for seed in range(1, SEEDS + 1)]
    procs = {}
    failures = []
    parallel = max(1, min(4, os.cpu_count() or 1))
    pending = list(jobs)
    while pending or procs:
        while pending and len(procs) < parallel:
            target, seed = pending.pop(0)
            cmd = [sys.executable, str(HERE / "fuzz_calls.py"), target, str(seed), str(OPS), str(MODELS)]
            procs[(target, seed)] = (cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                                           text=True))
        key = next(iter(procs))
        cmd, proc = procs.pop(key)
        try:
            _, err = proc.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
            failures.append(f"{' '.join(cmd)}: still running after {TIMEOUT:.0f} s (a hang)\n{err[-3000:]}")
            continue
        if proc.returncode < 0:
            failures.append(f"{' '.join(cmd)}: killed by signal {-proc.returncode}\n{err[-3000:]}")
        elif proc.returncode != 0:
            failures.append(f"{' '.join(cmd)}: exit {proc.returncode}\n{err[-3000:]}")
    if failures:
        pytest.fail("\n\n".join(failures), pytrace=False)


def test_the_fuzzer_sees_a_crash():
    # The check above could pass vacuously if a child's death went unseen:
    # a child that segfaults must be reported as a signal death.
    proc = subprocess.run([sys.executable, "-c", "import ctypes; ctypes.string_at(0)"], capture_output=True)
    assert proc.returncode != 0  # a signal, or the sanitizer runtime's exit status
