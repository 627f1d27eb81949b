"""Random call sequences on one public object of pathfollow, run by
test_fuzz_stress.py in a subprocess of its own:

    python3 fuzz_calls.py TARGET SEED OPS

First OPS random calls from one thread, then OPS more from three threads at
once on the same objects. Calls are right or wrong in every way a user can
get them wrong: out of order (before reset, after the episode ended, after
close), wrong types, NaN, negative and huge numbers, bytes that are not
UTF-8. The rule checked: every call returns or raises pathfollow.Error (or
the exception a user's own callable raised). Anything else is printed and
the exit status is 3; a crash is a signal death, which the test reports.
"""

import os
import random
import shutil
import sys
import tempfile
import threading
import traceback

import numpy as np

import pathfollow

REPO_MODELS = None  # set from argv by main()
TARGETS = ("env", "vector", "pure_pursuit", "stanley", "mpc", "policy", "adaptive_mpc", "evaluate", "construct")

JUNK = [
    lambda: None, lambda: 0, lambda: -1, lambda: 2.7, lambda: float("nan"), lambda: float("inf"), lambda: 2**70,
    lambda: -2**70, lambda: True, lambda: "x", lambda: b"\xff\xfe", lambda: "\udcff", lambda: [], lambda: [1.0, 2.0],
    lambda: {}, lambda: object(), lambda: np.zeros(2), lambda: np.full(2, np.nan), lambda: np.full(2, 1e308),
    lambda: np.zeros((3, 2)), lambda: np.zeros((4, 2), np.float32), lambda: np.array(["a", "b"]),
    lambda: np.zeros(77), lambda: np.arange(6.0).reshape(2, 3), lambda: np.zeros(2, dtype=object),
    lambda: np.zeros((2, 2))[:, 0], lambda: np.uint64(2**63), lambda: np.int8(-5), lambda: {"x": [0, 1], "y": 1},
]


class UserError(Exception):
    """What the fuzzer's own callables raise (propagates as it is)."""


def junk(rng):
    return rng.choice(JUNK)()


def straight_path(n=30, v=5.0):
    x = np.arange(n, dtype=np.float64)
    return x, np.zeros(n), np.full(n, v)


def a_path(rng):
    return rng.choice([straight_path, lambda: np.column_stack(straight_path(25)), lambda: junk(rng),
                       lambda: (np.arange(3.0), np.zeros(3), np.zeros(3)),
                       lambda: (np.zeros(5), np.zeros(5), np.full(5, 5.0)),
                       lambda: {"x": np.arange(20.0), "y": np.zeros(20), "v_ref": np.full(20, 4.0)}])()


def an_action(rng):
    return rng.choice([lambda: np.array([rng.uniform(-2, 2), rng.uniform(-2, 2)]),
                       lambda: np.float32([0.1, 0.5]), lambda: [0.0, 1.0], lambda: junk(rng)])()


def an_int(rng):
    return rng.choice([lambda: rng.randrange(0, 100), lambda: 10**12 + rng.randrange(10), lambda: junk(rng),
                       lambda: 2**64 - 1, lambda: np.int64(rng.randrange(5))])()


def a_callable(rng):
    kind = rng.randrange(5)

    class Driver:
        name = rng.choice(["fuzz", b"\xff", 3, None])

        def __call__(self, obs):
            if kind == 0:
                return np.array([0.0, 0.2])
            if kind == 1:
                return junk(rng)
            if kind == 2:
                raise UserError("driver")
            if kind == 3:
                return [float("nan"), 0.0]
            return obs[:2]

        def reset(self):
            if kind == 4 and rng.random() < 0.3:
                raise UserError("reset")

    return Driver()


class Fuzz:
    def __init__(self, target, seed):
        self.target = target
        self.rng = random.Random(seed)
        self.failures = []
        self.outcomes = {}
        self.lock = threading.Lock()
        self.models = REPO_MODELS
        self.env = pathfollow.PathFollowEnv(render_mode="rgb_array")
        self.envs = [self.env, pathfollow.PathFollowEnv(path=straight_path(40)), pathfollow.PathFollowEnv()]
        self.vector = pathfollow.VectorEnv(self.rng.choice([1, 3]), path_seeds=self.rng.choice([None, 2]))
        self.tmp = tempfile.mkdtemp(prefix="pf_fuzz_")
        self.driver = None
        if target in ("pure_pursuit", "stanley", "mpc"):
            self.driver = pathfollow.make_controller(target)
        elif target == "policy":
            self.driver = pathfollow.load_policy(f"{self.models}/default/policy.safetensors")
        elif target == "adaptive_mpc":
            self.driver = pathfollow.load_policy(f"{self.models}/adaptive_mpc/policy.safetensors")

    # --- one random operation on each kind of object ---
    def env_op(self, rng):
        env = rng.choice(self.envs)
        op = rng.randrange(9)
        if op == 0:
            env.reset(seed=rng.choice([None, an_int(rng)]))
        elif op == 1:
            env.reset(options={"path_seed": an_int(rng)})
        elif op == 2:
            env.reset(options={"path": a_path(rng)})
        elif op in (3, 4, 5):
            env.step(an_action(rng))
        elif op == 6:
            env.render()
        elif op == 7:
            env.close()
        else:
            _ = env.vehicle_state, env.path, env.config_toml(), env.core.steps, env.core.done

    def vector_op(self, rng):
        op = rng.randrange(5)
        if op == 0:
            self.vector.reset(seed=rng.choice([None, an_int(rng), [1, 2, 3], junk(rng)]))
        elif op in (1, 2):
            n = self.vector.num_envs
            self.vector.step(rng.choice([lambda: np.zeros((n, 2)), lambda: np.full((n, 2), 0.3, np.float32),
                                         lambda: np.full((n, 2), np.nan), lambda: junk(rng)])())
        elif op == 3:
            self.vector.close()
        else:
            self.vector._core.step(np.zeros((self.vector.num_envs, 2)))

    def driver_op(self, rng, driver):
        env = rng.choice(self.envs)
        op = rng.randrange(8)
        arg = rng.choice([env, env.core, env.core, junk(rng)])
        if op == 0:
            driver.reset(arg)
        elif op in (1, 2, 3):
            driver.act(arg)
        elif op == 4:
            pathfollow.evaluate(driver, path=rng.choice([straight_path(30), a_path(rng)]), keep_log=rng.random() < 0.5)
        elif op == 5:
            _ = driver.name
        elif op == 6 and isinstance(driver, pathfollow.Policy):
            base = rng.choice([None, np.zeros(2), junk(rng)])
            _ = driver.base_action, driver.residual_base, driver.action_history
            driver.act_on_observation(rng.choice([np.zeros(77), junk(rng)]), base)
        elif op == 6 and isinstance(driver, pathfollow.AdaptiveMpc):
            _ = driver.estimate
        else:
            self.env_op(rng)

    def evaluate_op(self, rng):
        controller = rng.choice([lambda: rng.choice(["pure_pursuit", "stanley", "nope", b"\xff"]),
                                 lambda: a_callable(rng), lambda: junk(rng)])()
        kwargs = {}
        for key, make in (("tracks", lambda: rng.choice([1, 0, -1, 2.5, "1", junk(rng)])),
                          ("first_seed", lambda: rng.choice([0, -1, 2**64, junk(rng)])),
                          ("path", lambda: a_path(rng)),
                          ("overrides", lambda: rng.choice([{"path.length": 50.0}, ["eval.tracks=1"], junk(rng)])),
                          ("out", lambda: rng.choice([f"{self.tmp}/out{rng.randrange(3)}", "/dev/null/x", junk(rng)]))):
            if rng.random() < 0.5:
                kwargs[key] = make()
        if "path" not in kwargs:
            kwargs["path"] = straight_path(30)
        result = pathfollow.evaluate(controller, **kwargs)
        _ = repr(result), result.to_json(), result.logs

    def construct_op(self, rng):
        op = rng.randrange(6)
        if op == 0:
            pathfollow.PathFollowEnv(config=rng.choice([None, junk(rng)]), overrides=rng.choice([None, junk(rng)]),
                                     path=rng.choice([None, a_path(rng)]), render_mode=rng.choice([None, junk(rng)]),
                                     path_seeds=rng.choice([None, junk(rng)]))
        elif op == 1:
            pathfollow.VectorEnv(rng.choice([junk(rng), 2]), config=rng.choice([None, junk(rng)]),
                                 overrides=rng.choice([None, junk(rng)]), path_seeds=rng.choice([None, junk(rng)]))
        elif op == 2:
            pathfollow.make_controller(rng.choice(pathfollow.controller_names() + [junk(rng)]),
                                       config=rng.choice([None, junk(rng)]), overrides=rng.choice([None, junk(rng)]))
        elif op == 3:
            pathfollow.load_policy(rng.choice([junk(rng), f"{self.models}/default/policy.safetensors"]),
                                   delay_compensation=rng.choice([0.0, junk(rng)]), steer_lag=junk(rng))
        elif op == 4:
            # Never a valid training run: a junk folder or a resume of nothing.
            pathfollow.train(rng.choice([junk(rng), f"{self.tmp}/norun"]), resume=True,
                             stop_after_episodes=rng.choice([None, 1, junk(rng)]), quiet=True)
        else:
            _ = pathfollow.controller_names(), pathfollow.ARITHMETIC, pathfollow.__version__

    def op(self, rng):
        if self.target == "env":
            self.env_op(rng)
        elif self.target == "vector":
            self.vector_op(rng)
        elif self.driver is not None:
            self.driver_op(rng, self.driver)
        elif self.target == "evaluate":
            self.evaluate_op(rng)
        else:
            self.construct_op(rng)

    def count(self, outcome):
        with self.lock:
            self.outcomes[outcome] = self.outcomes.get(outcome, 0) + 1

    def run(self, ops, seed):
        rng = random.Random(seed)
        for _ in range(ops):
            try:
                self.op(rng)
                self.count("returned")
            except (pathfollow.Error, UserError) as e:
                self.count(type(e).__name__)
            except Exception:  # noqa: BLE001 - any other exception is a finding
                with self.lock:
                    self.failures.append(traceback.format_exc())


def main():
    global REPO_MODELS
    target, seed, ops, REPO_MODELS = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    fuzz = Fuzz(target, seed)
    os.chdir(fuzz.tmp)  # where a relative `out` of evaluate writes
    fuzz.run(ops, seed)
    threads = [threading.Thread(target=fuzz.run, args=(max(1, ops // 3), seed * 10 + i)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    os.chdir("/")
    shutil.rmtree(fuzz.tmp, ignore_errors=True)
    print(f"{target} seed {seed}: {dict(sorted(fuzz.outcomes.items()))}, {len(fuzz.failures)} other exceptions")
    for f in fuzz.failures[:5]:
        print(f, file=sys.stderr)
    sys.exit(3 if fuzz.failures else 0)


if __name__ == "__main__":
    main()
