"""Shared fixtures of the Python tests (run by ctest with PYTHONPATH=<build>/python)."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def cli():
    """The pathfollow binary of the same build."""
    path = os.environ.get("PATHFOLLOW_CLI", str(REPO / "build" / "pathfollow"))
    if not os.path.exists(path):
        pytest.fail(f"the pathfollow binary is not at {path}; set PATHFOLLOW_CLI")
    return path


# Tiny training runs (seconds): the trainer's own tests use the same scale.
TINY_TRAIN = {
    "train.epochs": 1,
    "train.episodes_per_epoch": 3,
    "train.initial_explore_episodes": 2,
    "ddpg.learning_starts": 64,
    "train.validate_every": 2,
    "train.validation_tracks": 2,
    "path.length": 60.0,
}
