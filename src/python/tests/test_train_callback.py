"""pathfollow.train(callback=f): f sees each episode's and validation's row;
returning False stops with a checkpoint; an exception in f stops the same way
and is raised from train()."""
import csv
import threading

import pytest

import pathfollow
from conftest import TINY_TRAIN

LONGER = dict(TINY_TRAIN, **{"train.episodes_per_epoch": 6})


def _csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_callback_gets_every_episode_and_validation_row(tmp_path):
    seen = []
    threads = set()

    def f(row):
        threads.add(threading.get_ident())
        seen.append(dict(row))

    s = pathfollow.train(tmp_path / "run", overrides=TINY_TRAIN, quiet=True, callback=f)
    assert s["finished"]
    assert threads == {threading.get_ident()}, "called on the training (calling) thread"
    episodes = [r for r in seen if r["kind"] == "episode"]
    validations = [r for r in seen if r["kind"] == "validation"]
    rows = _csv(tmp_path / "run" / "progress.csv")
    assert len(episodes) == len(rows) == 3
    for got, row in zip(episodes, rows):
        assert set(got) == {"kind", *row}
        assert isinstance(got["episode"], int) and isinstance(got["return"], float)
        assert isinstance(got["end_reason"], str)
        for key, text in row.items():
            assert str(got[key]) == text or got[key] == pytest.approx(float(text)), key
    vrows = _csv(tmp_path / "run" / "validation.csv")
    assert len(validations) == len(vrows) >= 1
    for got, row in zip(validations, vrows):
        assert set(row) <= set(got) and {"mean_return", "mean_steps"} <= set(got)
        assert got["tracks_completed"] == int(row["tracks_completed"])
        assert got["avg_cte"] == pytest.approx(float(row["avg_cte"]))


def test_returning_false_stops_with_a_checkpoint(tmp_path):
    run = tmp_path / "run"
    calls = []

    def stop_after_two(row):
        calls.append(row["kind"])
        if row["kind"] == "episode" and row["episode"] == 1:
            return False
        return None  # anything but False continues

    s = pathfollow.train(run, overrides=LONGER, quiet=True, callback=stop_after_two)
    assert not s["finished"] and s["episodes_done"] == 2 and s["checkpoints_written"] >= 1
    assert calls.count("episode") == 2
    assert len(_csv(run / "progress.csv")) == 2
    s = pathfollow.train(run, resume=True, quiet=True, callback=lambda row: True)
    assert s["finished"] and s["episodes_done"] == 6


class Boom(Exception):
    pass


def test_an_exception_in_the_callback_propagates_after_the_checkpoint(tmp_path):
    run = tmp_path / "run"

    def fail_at_episode_2(row):
        if row["kind"] == "episode" and row["episode"] == 2:
            raise Boom("from the callback")

    with pytest.raises(Boom, match="from the callback"):
        pathfollow.train(run, overrides=LONGER, quiet=True, callback=fail_at_episode_2)
    assert (run / "checkpoint.safetensors").exists()
    assert len(_csv(run / "progress.csv")) == 3
    s = pathfollow.train(run, resume=True, quiet=True)
    assert s["finished"] and s["episodes_done"] == 6


def test_the_gil_is_released_between_callbacks(tmp_path):
    # Another Python thread keeps running while the trainer drives episodes.
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    counts = []
    try:
        pathfollow.train(tmp_path / "run", overrides=LONGER, quiet=True, callback=lambda row: counts.append(len(ticks)))
    finally:
        stop.set()
        t.join()
    assert counts[-1] > counts[0], "the other thread ran during the training"


def test_a_callback_that_is_not_callable_is_an_error(tmp_path):
    with pytest.raises(pathfollow.Error, match="callback must be callable"):
        pathfollow.train(tmp_path / "run", overrides=TINY_TRAIN, quiet=True, callback=3)
