"""setup.py shows the build's progress during `pip install .`: the progress
lines of CMake and make go to the terminal (pip shows a backend's output only
with -v), every line to stdout; and the wheel ships the shipped policies and
a `pathfollow` command."""

import importlib.util
import subprocess
import sys

import pytest


@pytest.fixture(scope="module")
def setup_py(repo):
    spec = importlib.util.spec_from_file_location("pathfollow_setup_py", repo / "setup.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # not __main__: setup() is not run
    return module


FAKE_BUILD = r"""
import sys
print("-- Configuring done")
print("[  3%] Building CXX object CMakeFiles/pathfollow_core.dir/src/a.cc.o", flush=True)
print("warning: something", file=sys.stderr)
print("[ 42%] Building CXX object CMakeFiles/pathfollow_core.dir/src/b.cc.o")
print("[100%] Linking CXX shared module python/pathfollow/_core.so")
sys.exit(int(sys.argv[1]))
"""


def test_progress_lines_reach_the_terminal_and_all_lines_stdout(setup_py, tmp_path, capfdbinary):
    tty = tmp_path / "tty"
    with open(tty, "ab", buffering=0) as terminal:
        setup_py.run_streaming([sys.executable, "-c", FAKE_BUILD, "0"], tmp_path, terminal)
    assert tty.read_bytes().decode().splitlines() == [
        "pathfollow build: [  3%] Building CXX object CMakeFiles/pathfollow_core.dir/src/a.cc.o",
        "pathfollow build: [ 42%] Building CXX object CMakeFiles/pathfollow_core.dir/src/b.cc.o",
        "pathfollow build: [100%] Linking CXX shared module python/pathfollow/_core.so"]
    out = capfdbinary.readouterr().out.decode()
    for line in ("-- Configuring done", "warning: something", "[ 42%] Building CXX object"):
        assert line in out


def test_a_failed_build_fails(setup_py, tmp_path):
    with pytest.raises(subprocess.CalledProcessError):
        setup_py.run_streaming([sys.executable, "-c", FAKE_BUILD, "3"], tmp_path, None)


def test_where_the_progress_goes(setup_py, tmp_path, monkeypatch):
    monkeypatch.setenv("PATHFOLLOW_BUILD_PROGRESS", "0")
    assert setup_py.progress_terminal() is None
    monkeypatch.setenv("PATHFOLLOW_BUILD_PROGRESS", str(tmp_path / "progress.log"))
    with setup_py.progress_terminal() as f:
        f.write(b"x")
    assert (tmp_path / "progress.log").read_bytes() == b"x"
    monkeypatch.setenv("PATHFOLLOW_BUILD_PROGRESS", str(tmp_path / "no" / "such" / "folder"))
    assert setup_py.progress_terminal() is None  # no terminal: no progress, no failure


def test_the_wheel_ships_the_shipped_policies(setup_py, repo, tmp_path, monkeypatch):
    """build_py puts the package's files and models/*/policy.safetensors in
    the wheel's tree (scripts/test_pip_install.sh installs a wheel and loads
    them by name)."""
    from setuptools.dist import Distribution
    monkeypatch.chdir(repo)
    dist = Distribution({"name": "pathfollow", "packages": ["pathfollow"],
                         "package_dir": {"pathfollow": "src/python/pathfollow"}})
    dist.script_name = str(repo / "setup.py")
    cmd = setup_py.BuildPyWithModels(dist)
    cmd.build_lib = str(tmp_path)
    cmd.ensure_finalized()
    cmd.run()
    package = tmp_path / "pathfollow"
    assert (package / "__main__.py").exists() and (package / "_policy.py").exists()
    for name in ("adaptive_mpc", "default", "extended", "robust"):
        shipped = package / "models" / name / "policy.safetensors"
        assert shipped.read_bytes() == (repo / "models" / name / "policy.safetensors").read_bytes(), name
