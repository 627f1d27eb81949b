"""Misuse of the Python package: calls out of order, wrong types, bytes that
are not UTF-8, and one object used from several threads. Each is a
pathfollow.Error with a message, or serialised (docs/reliability.md, "The
Python package: threads and bad calls"); never a crash or a wrong number.
A case that once crashed the interpreter runs in a subprocess, so a
regression fails this test instead of killing the suite."""

import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

import pathfollow

CLASSICAL = ["pure_pursuit", "stanley", "mpc"]


def run_isolated(code, timeout=120):
    """Runs `code` in a fresh interpreter; returns its stdout. Fails on a
    signal death, a non-zero exit or a timeout, with its stderr."""
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, f"exit {proc.returncode} (negative: killed by signal {-proc.returncode})\n{proc.stderr}"
    return proc.stdout


def test_a_controller_on_an_environment_never_reset_is_an_error(repo):
    # Each used to project onto an empty path: SIGSEGV (classical) or an
    # action computed from no path at all (a policy, the adaptive MPC).
    out = run_isolated(f"""
        import pathfollow
        drivers = [pathfollow.make_controller(n) for n in {CLASSICAL!r}]
        drivers.append(pathfollow.load_policy({str(repo / "models/default/policy.safetensors")!r}))
        drivers.append(pathfollow.load_policy({str(repo / "models/adaptive_mpc/policy.safetensors")!r}))
        for d in drivers:
            for call in (d.reset, d.act):
                env = pathfollow.PathFollowEnv()
                try:
                    call(env.core)
                    print("no error", d.name)
                except pathfollow.Error as e:
                    print(e)
    """)
    lines = out.splitlines()
    assert len(lines) == 2 * (len(CLASSICAL) + 2)
    assert set(lines) == {"env: no episode has started (no path to act on); call reset first"}


def test_a_controller_takes_the_environment_or_its_core():
    env = pathfollow.PathFollowEnv()
    env.reset(options={"path_seed": 10**12})
    stanley = pathfollow.make_controller("stanley")
    stanley.reset(env)
    assert np.array_equal(stanley.act(env), stanley.act(env.core))
    with pytest.raises(pathfollow.Error, match="Controller.act: give the environment .* got str"):
        stanley.act("env")
    with pytest.raises(pathfollow.Error, match="Controller.reset: give the environment .* got NoneType"):
        stanley.reset(None)


def test_render_before_reset_is_an_error():
    # It used to ask numpy for 17.3 TiB (a car drawn at the scale of a
    # zero-size path).
    env = pathfollow.PathFollowEnv(render_mode="rgb_array")
    with pytest.raises(pathfollow.Error, match="render: no episode has started; call reset first"):
        env.render()
    env.reset(seed=0)
    assert env.render().shape == (480, 480, 3)


def test_a_message_with_bytes_that_are_not_utf8_keeps_its_text(tmp_path):
    # A file name that is not UTF-8 used to give pathfollow.Error() with
    # no text at all.
    for name in (b"/nonexistent/\xff\xfe.toml", "/nonexistent/\udcff\udcfe.toml"):
        with pytest.raises(pathfollow.Error) as e:
            pathfollow.PathFollowEnv(config=name)
        assert "/nonexistent/\\xff\\xfe.toml" in str(e.value), str(e.value)
    with pytest.raises(pathfollow.Error) as e:
        pathfollow.PathFollowEnv(overrides=["vehicle.d\udcfft=1"])
    assert "vehicle.d" in str(e.value)
    # A name that is not UTF-8 reaches the file system unchanged.
    csv = tmp_path / "path"
    csv.mkdir()
    bad_name = bytes(csv) + b"/\xff.csv"
    with open(bad_name, "w") as f:
        f.write("x,y,v_ref\n" + "".join(f"{i},0,5\n" for i in range(30)))
    env = pathfollow.PathFollowEnv()
    obs, info = env.reset(options={"path": bad_name})
    assert info["path_seed"] is None and len(env.path[0]) == 30


@pytest.mark.parametrize("call, message", [
    (lambda: pathfollow.VectorEnv(2.7), r"VectorEnv: num_envs = 2.7: must be an integer, got float"),
    (lambda: pathfollow.VectorEnv("2"), r"VectorEnv: num_envs = '2': must be an integer, got str"),
    (lambda: pathfollow.VectorEnv(True), r"VectorEnv: num_envs = True: must be an integer, got bool"),
    (lambda: pathfollow.VectorEnv(-1), r"VectorEnv: num_envs = -1: must be in \[1, 1000000\]"),
    (lambda: pathfollow.VectorEnv(2**40), r"VectorEnv: num_envs = 1099511627776: must be in \[1, 1000000\]"),
    (lambda: pathfollow.VectorEnv(2, path_seeds=2**70), r"path_seeds = 1180591620717411303424: must be in"),
    (lambda: pathfollow.VectorEnv(2).reset(seed=-1), r"VectorEnv.reset: seed = -1: must be in"),
    (lambda: pathfollow.VectorEnv(2).reset(seed=2**64), r"VectorEnv.reset: seed = 18446744073709551616: must be"),
    (lambda: pathfollow.VectorEnv(2).reset(seed="a"), r"VectorEnv.reset: seed must be None, an int or 2"),
    (lambda: pathfollow.VectorEnv(2).step([["a", "b"], ["c", "d"]]), r"VectorEnv.step: actions must be a \(2, 2\)"),
    (lambda: pathfollow.PathFollowEnv(config=3), r"config: expected a file name .* got int"),
    (lambda: pathfollow.PathFollowEnv(overrides=5), r"overrides: expected a dict .* got int"),
    (lambda: pathfollow.PathFollowEnv(overrides=[1]), r"overrides: expected a string, got int"),
    (lambda: pathfollow.PathFollowEnv(overrides={"env.x": [1]}), r"overrides\['env.x'\]: expected a bool"),
    (lambda: pathfollow.PathFollowEnv().reset(seed=2.5), r"reset: seed = 2.5: must be an integer, got float"),
    (lambda: pathfollow.PathFollowEnv().reset(seed=-3), r"reset: seed = -3: must be in"),
    (lambda: pathfollow.PathFollowEnv().reset(options={"path_seed": 1.5}), r"options\['path_seed'\] = 1.5"),
    (lambda: pathfollow.PathFollowEnv().reset(options={"path": [["a", 1, 2]]}), r"path: expected a CSV file"),
    (lambda: pathfollow.PathFollowEnv().reset(options={"path": ([[0]], [[0]], [[0]])}), r"must be 1-D arrays"),
    (lambda: pathfollow.PathFollowEnv().reset(options=[1]), r"reset: options must be a dict, got list"),
    (lambda: pathfollow.PathFollowEnv().step("ab"), r"env.step: the action must be 2 numbers"),
    (lambda: pathfollow.PathFollowEnv().step([0.0, 0.0]), r"env.step: the episode has ended; call reset first"),
    (lambda: pathfollow.evaluate("stanley", tracks=2.5), r"evaluate: tracks = 2.5: must be an integer"),
    (lambda: pathfollow.evaluate("stanley", tracks=-1), r"eval.tracks"),
    (lambda: pathfollow.evaluate("stanley", first_seed="0"), r"evaluate: first_seed = '0': must be an integer"),
    (lambda: pathfollow.evaluate("stanley", out=4), r"evaluate: out: expected a file name"),
    (lambda: pathfollow.evaluate(None), r"evaluate: give a controller, a policy or a callable"),
    (lambda: pathfollow.make_controller(7), r"make_controller: name: expected a string, got int"),
    (lambda: pathfollow.load_policy(None), r"load_policy: file: expected a file name"),
    (lambda: pathfollow.load_policy("p", steer_lag=float("nan")), r"load_policy: steer_lag = nan: must be finite"),
    (lambda: pathfollow.load_policy("p", accel_lag="x"), r"load_policy: accel_lag = 'x': must be a number"),
    (lambda: pathfollow.train(None), r"train: out: expected a file name"),
    (lambda: pathfollow.train("/nonexistent/run", stop_after_episodes=1.5), r"stop_after_episodes = 1.5"),
])
def test_a_wrong_argument_is_an_error_naming_it(call, message):
    # These were accepted (2.7 drove 2 environments, 2.5 tracks 2) or gave
    # the bindings' own TypeError / OverflowError / ValueError.
    with pytest.raises(pathfollow.Error, match=message):
        call()


def test_vector_env_reset_and_step_from_two_threads():
    # Both release the GIL: without a lock this corrupted the heap
    # ("double free or corruption", SIGABRT) in 2 runs of 3, or raised
    # "the episode has ended"; in a subprocess, so that a regression fails.
    out = run_isolated("""
        import threading, time
        import numpy as np
        import pathfollow
        n = 256
        vec = pathfollow.VectorEnv(n)
        vec.reset(seed=0)
        errors = []
        stop = time.time() + 2.0
        def loop(f):
            try:
                while time.time() < stop:
                    f()
            except Exception as e:
                errors.append(repr(e))
        actions = np.full((n, 2), 0.3)
        threads = [threading.Thread(target=loop, args=(lambda: vec.reset(),)),
                   threading.Thread(target=loop, args=(lambda: vec.step(actions),)),
                   threading.Thread(target=loop, args=(lambda: vec._core.step(actions),)),
                   threading.Thread(target=loop, args=(lambda: vec._core.reset(None),))]
        for t in threads: t.start()
        for t in threads: t.join()
        print(errors)
        print(np.isfinite(vec.step(actions)[0]).all())
    """)
    assert out.split("\n")[:2] == ["[]", "True"]


def test_two_threads_stepping_one_vector_env_step_it_in_turn():
    # Two threads stepping used to corrupt the heap or leave it raising
    # "the episode has ended" for good. Serialised, 2 x 300 steps of the
    # same actions are 600 steps, autoresets included.
    out = run_isolated("""
        import threading
        import numpy as np
        import pathfollow
        n, steps = 256, 300
        vec = pathfollow.VectorEnv(n)
        vec.reset(seed=5)
        actions = np.tile([1.0, 0.3], (n, 1))  # ends episodes often
        errors = []
        def stepper():
            try:
                for _ in range(steps):
                    vec.step(actions)
            except Exception as e:
                errors.append(repr(e))
        threads = [threading.Thread(target=stepper) for _ in range(2)]
        for t in threads: t.start()
        for t in threads: t.join()
        ref = pathfollow.VectorEnv(n)
        ref.reset(seed=5)
        for _ in range(2 * steps):
            ref.step(actions)
        print(errors)
        print(np.array_equal(vec.step(actions)[0], ref.step(actions)[0]))
    """)
    assert out.split("\n")[:2] == ["[]", "True"]


def test_one_controller_evaluated_from_several_threads_gives_the_sequential_metrics():
    # evaluate releases the GIL; threads sharing one controller used to
    # interleave its state and silently change the metrics.
    mpc = pathfollow.make_controller("mpc")
    kwargs = dict(tracks=1, overrides={"path.length": 80.0}, keep_log=False)
    expected = pathfollow.evaluate(mpc, **kwargs).tracks
    results = [None] * 4

    def run(i):
        results[i] = pathfollow.evaluate(mpc, **kwargs).tracks

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(results))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == [expected] * len(results)


def test_a_controller_acting_while_another_thread_evaluates_it():
    # Controller.act waits for the evaluation (without the GIL, so the
    # evaluation and other Python threads go on) and then acts; before, the
    # acts changed the MPC's state in the middle of the evaluation.
    mpc = pathfollow.make_controller("mpc")
    kwargs = dict(tracks=1, overrides={"path.length": 80.0}, keep_log=False)
    expected = pathfollow.evaluate(mpc, **kwargs).tracks
    env = pathfollow.PathFollowEnv()
    env.reset(options={"path_seed": 10**12 + 3})
    result = {}
    t = threading.Thread(target=lambda: result.setdefault("r", pathfollow.evaluate(mpc, **kwargs).tracks))
    t.start()
    actions = []
    while t.is_alive() or len(actions) < 20:
        actions.append(mpc.act(env.core))
    t.join()
    assert result["r"] == expected
    assert all(np.all(np.isfinite(a)) for a in actions)


def test_a_step_is_not_cut_by_another_threads_reset():
    # A step's observation and info are that step's: a reset from another
    # thread waits for the step (before, it could come between the step
    # and the reading of its observation, which then was the new episode's
    # first, with s = 0).
    env = pathfollow.PathFollowEnv()
    env.reset(seed=1)
    cut = []
    switch = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as possible

    def stepper():
        for _ in range(20000):
            _, _, terminated, truncated, info = env.step(np.array([0.0, 0.5]))
            if info["s"] == 0.0:
                cut.append(info)
            if terminated or truncated:
                env.reset()

    def resetter():
        for i in range(20000):
            env.reset(seed=i)

    try:
        threads = [threading.Thread(target=stepper), threading.Thread(target=resetter)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(switch)
    assert cut == []


def test_the_interpreter_exits_while_daemon_threads_are_in_cpp():
    # A daemon thread stepping a VectorEnv or evaluating (the GIL released)
    # when the interpreter exits used to abort the process (SIGABRT,
    # "terminate called without an active exception") in 4 runs of 5, or
    # crashed it (SIGSEGV) with threads inside a Python callable: CPython
    # ended them as they took the GIL back inside C++.
    code = """
        import threading, time
        import numpy as np
        import pathfollow
        vec = pathfollow.VectorEnv(256)
        vec.reset(seed=0)
        actions = np.zeros((256, 2))
        def steps():
            while True:
                vec.step(actions)
        mpc = pathfollow.make_controller("mpc")
        env = pathfollow.PathFollowEnv()
        env.reset(seed=0)
        def evaluations():
            while True:
                pathfollow.evaluate(mpc, tracks=1, keep_log=False)
        def acts():  # waits for mpc's lock, held by the evaluations
            while True:
                mpc.act(env)
        def callable_evaluations():
            while True:
                pathfollow.evaluate(lambda obs: np.array([0.0, 0.1]), tracks=1, keep_log=False)
        for f in (steps, steps, evaluations, acts, callable_evaluations, callable_evaluations):
            threading.Thread(target=f, daemon=True).start()
        time.sleep(0.5)
        print("exit")
    """
    for _ in range(3):
        assert run_isolated(code, timeout=60) == "exit\n"
